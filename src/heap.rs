//! Freed heap memory handed back to the OS (glibc's `malloc_trim`): once a period, and soon
//! after a layer that has just freed much of it asks ([`request`]; the recorder does when a
//! part of a recording ends). Large blocks kept out of the arenas ([`pin_mmap_threshold`]), and
//! glibc's per-thread caches turned off ([`reexec_without_thread_cache`]).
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

/// The glibc tunable that turns the per-thread caches (tcache) off.
pub const NO_THREAD_CACHE: &str = "glibc.malloc.tcache_count=0";

/// The `GLIBC_TUNABLES` value to run with: `current` with [`NO_THREAD_CACHE`] added, or `None`
/// when `current` sets the tcache count itself (the user's choice stands; `...tcache_count=7`
/// is glibc's default).
pub fn tunables_without_thread_cache(current: Option<&str>) -> Option<String> {
    let current = current.map(str::trim).filter(|c| !c.is_empty());
    match current {
        Some(c) if c.split(':').any(|t| t.trim().starts_with("glibc.malloc.tcache_count=")) => None,
        Some(c) => Some(format!("{c}:{NO_THREAD_CACHE}")),
        None => Some(NO_THREAD_CACHE.to_string()),
    }
}

/// Run the process with glibc's per-thread caches off. glibc reads its tunables only when a
/// program starts, so this re-executes the program once (`/proc/self/exe`: the same PID,
/// arguments and environment, plus [`NO_THREAD_CACHE`] in `GLIBC_TUNABLES`). Call it first in
/// `main`, before any thread exists. It returns only when nothing is to be done (the tunable is
/// set, or `GLIBC_TUNABLES` is not text) or the exec failed (the error; the process goes on
/// with the caches).
///
/// Why, measured: in 13 min soaks (1 kHz, recording in 600 s parts, a subscriber) the node
/// grew +383 KiB from minute 1 with the caches off and +0.88 MiB with them (docs/ros_node.md,
/// "Soak"). The likely reason, not traced: a thread's cache keeps up to 7 freed chunks of each
/// small size and hands them out again last-in first-out, whichever arena they came from, so
/// small allocations that live long (a recording part's chunk index, about 300 bytes a chunk,
/// two chunks a second; DDS bookkeeping) land among the holes of short-lived ones and keep
/// their pages resident.
#[cfg(all(target_os = "linux", target_env = "gnu"))]
pub fn reexec_without_thread_cache() -> Option<std::io::Error> {
    use std::os::unix::process::CommandExt;
    // Never twice: the loader parses GLIBC_TUNABLES in place (Debian's glibc 2.36 writes a NUL
    // at each ':' of the original string), so a glibc that handed the program that string would hide the
    // tunable this added, and the program would re-execute for ever.
    if std::env::var_os(REEXECUTED).is_some() {
        std::env::remove_var(REEXECUTED);
        return None;
    }
    let current = std::env::var_os("GLIBC_TUNABLES");
    let current = match &current {
        Some(c) => Some(c.to_str()?),
        None => None,
    };
    let tunables = tunables_without_thread_cache(current)?;
    let mut args = std::env::args_os();
    let argv0 = args.next()?;
    let mut again = std::process::Command::new("/proc/self/exe");
    again.arg0(argv0).args(args).env("GLIBC_TUNABLES", tunables).env(REEXECUTED, "1");
    Some(again.exec())
}

/// Set for the re-executed program only (it removes it at once).
#[cfg(all(target_os = "linux", target_env = "gnu"))]
const REEXECUTED: &str = "HALF_CAR_REEXECUTED";

#[cfg(not(all(target_os = "linux", target_env = "gnu")))]
pub fn reexec_without_thread_cache() -> Option<std::io::Error> {
    None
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
    fn the_thread_cache_tunable_is_added_unless_the_user_set_it() {
        assert_eq!(tunables_without_thread_cache(None).as_deref(), Some(NO_THREAD_CACHE));
        assert_eq!(tunables_without_thread_cache(Some(" ")).as_deref(), Some(NO_THREAD_CACHE));
        assert_eq!(
            tunables_without_thread_cache(Some("glibc.malloc.arena_max=2")).as_deref(),
            Some("glibc.malloc.arena_max=2:glibc.malloc.tcache_count=0")
        );
        assert_eq!(tunables_without_thread_cache(Some("glibc.malloc.tcache_count=7")), None);
        assert_eq!(tunables_without_thread_cache(Some("glibc.malloc.arena_max=2:glibc.malloc.tcache_count=0")), None);
        // Another tcache tunable is not the count: the count is still added.
        assert_eq!(
            tunables_without_thread_cache(Some("glibc.malloc.tcache_max=64")).as_deref(),
            Some("glibc.malloc.tcache_max=64:glibc.malloc.tcache_count=0")
        );
    }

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
