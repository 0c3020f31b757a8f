//! Freed heap memory handed back to the OS (glibc's `malloc_trim`): once a period, and soon
//! after a layer that has just freed much of it asks ([`request`]; the recorder does when a
//! part of a recording ends). And large blocks kept out of the arenas ([`pin_mmap_threshold`]).
//!
//! glibc keeps the pages of freed chunks resident in its arenas: a long run's resident memory
//! then creeps with fragmentation (each recording part's chunk index and buffers are freed when
//! it ends, the holes stay) although the memory in use does not. In a soak, one `malloc_trim(0)`
//! after 14 min took the node's RSS from 21.2 to 17.4 MiB while the bytes in use stayed at
//! 11.7 MB (docs/ros_node.md, "Soak"). The main thread calls it: it holds no lock the loop
//! waits for and is not niced (a trim holds each arena's lock in turn; a preempted low-priority
//! holder would keep the loop's allocations waiting).

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Blocks of at least this size are mapped on their own and unmapped when freed.
pub const MMAP_THRESHOLD: usize = 256 << 10;

/// Keep glibc's mmap threshold at [`MMAP_THRESHOLD`] for the life of the process (a process-wide
/// setting: call it once, at start). By default glibc raises the threshold to the size of any
/// mapped block that is freed (up to 32 MiB). Once the first recording part's 4 MiB chunk buffer
/// was freed, the zstd workspaces that the mcap writer makes and frees for every chunk (twice a
/// second) came from the recorder's arena instead, and their pages stayed resident: a step of
/// +0.47 to +0.62 MiB at the first part's end in the soaks. Setting the threshold explicitly
/// turns the adjustment off.
pub fn pin_mmap_threshold() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: mallopt only changes the allocator's tunable; a refusal (0) leaves it as it was.
    unsafe {
        libc::mallopt(libc::M_MMAP_THRESHOLD, MMAP_THRESHOLD as libc::c_int);
    }
}

static REQUESTED: AtomicBool = AtomicBool::new(false);

/// Ask for a trim at the next [`HeapTrim::tick`] (within 50 ms in the node), e.g. after
/// freeing a finished part's index: before new allocations land among the freed pages.
pub fn request() {
    REQUESTED.store(true, Ordering::Relaxed);
}

/// How often: rarely enough that its arena locks (well under a millisecond) are not seen in
/// the loop's lateness, often enough that memory freed anywhere goes back within a minute.
pub const PERIOD: Duration = Duration::from_secs(60);

/// Trims once per period, or when [`request`]ed, as [`HeapTrim::tick`] is called.
pub struct HeapTrim {
    next: Instant,
}

impl HeapTrim {
    pub fn new(now: Instant) -> Self {
        HeapTrim { next: now + PERIOD }
    }

    /// Trim if a period has passed since the last trim or a trim was requested; true if it did.
    pub fn tick(&mut self, now: Instant) -> bool {
        let requested = REQUESTED.swap(false, Ordering::Relaxed);
        self.tick_with(now, requested)
    }

    /// [`HeapTrim::tick`] with the request given (the tests' way: the flag is process-wide).
    fn tick_with(&mut self, now: Instant, requested: bool) -> bool {
        if now < self.next && !requested {
            return false;
        }
        self.next = now + PERIOD;
        trim();
        true
    }
}

#[cfg(all(target_os = "linux", target_env = "gnu"))]
fn trim() {
    // SAFETY: malloc_trim has no preconditions; it only releases free memory.
    unsafe { libc::malloc_trim(0) };
}

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
fn trim() {}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn trims_once_per_period() {
        let t0 = Instant::now();
        let mut h = HeapTrim::new(t0);
        assert!(!h.tick_with(t0, false));
        assert!(!h.tick_with(t0 + PERIOD - Duration::from_millis(1), false));
        assert!(h.tick_with(t0 + PERIOD, false));
        assert!(!h.tick_with(t0 + PERIOD + Duration::from_secs(1), false));
        assert!(h.tick_with(t0 + 2 * PERIOD + Duration::from_secs(1), false));
        // A request trims at the next tick, once, and starts the period afresh.
        let t1 = t0 + 2 * PERIOD + Duration::from_secs(2);
        assert!(h.tick_with(t1, true));
        assert!(!h.tick_with(t1, false));
        assert!(!h.tick_with(t1 + PERIOD - Duration::from_millis(1), false));
    }
}
