//! The queue between the recorder's callers and its writer thread. A message is copied into the
//! newest batch (one buffer of CDR bytes and one of headers, both reused once written), under
//! one short lock and with no allocation of its own; the writer takes every batch at once, so
//! it works on them while the caller fills the next ones (the two run side by side on two
//! cores). Nobody polls: a caller that must wait for room (lossless) sleeps on a condition
//! variable until the writer takes the queue; the writer sleeps until its flush is due or
//! until enough is queued to be worth a wake-up (a paced loop never wakes it: it writes what
//! came every poll period).

use std::collections::VecDeque;
use std::sync::{Condvar, Mutex, MutexGuard};
use std::time::Duration;

/// One queued message: its header and where its bytes lie in the batch's buffer.
pub(super) struct Msg {
    pub(super) channel: usize,
    pub(super) log_time: u64,
    pub(super) publish_time: u64,
    start: usize,
    end: usize,
}

/// Messages in the order they came, their bytes back to back.
#[derive(Default)]
pub(super) struct Batch {
    bytes: Vec<u8>,
    msgs: Vec<Msg>,
}

impl Batch {
    pub(super) fn iter(&self) -> impl Iterator<Item = (&Msg, &[u8])> {
        self.msgs.iter().map(|m| (m, &self.bytes[m.start..m.end]))
    }
    #[cfg(test)]
    pub(super) fn len(&self) -> usize {
        self.msgs.len()
    }
}

/// A batch takes messages until it holds this many bytes (then a new one is started): the
/// writer's hand-over unit when it is busy.
const BATCH_BYTES: usize = 256 << 10;
/// Spare batches kept for reuse (more are freed). A paced loop's writer takes one batch a poll
/// period and hands it back at the next: two are in use, a third covers the hand-over.
const SPARES: usize = 4;
/// A spare keeps at most this much room for bytes (and for 1024 headers): the 1 kHz soak's
/// recording takes about 105 messages a second (State and Metrics of 19 and 28 fields), a few
/// messages a poll period of the writer. A batch grown larger in a backlog is freed when written:
/// kept, every backlog's batches stayed allocated in the arena of the thread that pushed them
/// (the plant loop's), a high-water mark that only rose.
const SPARE_BYTES: usize = 64 << 10;
const SPARE_MSGS: usize = 1024;

/// What a caller does when the queue holds its bound.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(super) enum Push {
    /// Drop the message (a paced loop must not wait).
    DropIfFull,
    /// Wait for the writer to take the queue (nothing is late: lossless).
    WaitIfFull,
    /// Queue it past the bound (rare messages that must not be lost).
    Always,
}

#[derive(Debug, PartialEq, Eq)]
pub(super) enum Pushed {
    Queued,
    Full,
    /// The writer is gone (finished, or its thread ended): nothing is taken any more.
    Gone,
}

/// What [`Queue::take`] saw.
pub(super) struct Took {
    /// The queue is closed and `taken` holds the last messages.
    pub(super) closed: bool,
    /// Some message was pushed with [`Push::DropIfFull`] so far: a paced loop records, and the
    /// writer must not take a core from it.
    pub(super) paced: bool,
}

#[derive(Default)]
struct Inner {
    /// Batches not yet taken by the writer, oldest first; the last one is being filled.
    batches: VecDeque<Batch>,
    spare: Vec<Batch>,
    /// Messages in `batches` (the bound is on this).
    pending: usize,
    writer_idle: bool,
    callers_waiting: bool,
    /// No more messages will come (finish).
    closed: bool,
    /// A caller has dropped on a full queue: a paced loop is recording (see `Took::paced`).
    paced: bool,
    /// The writer thread ended.
    gone: bool,
}

pub(super) struct Queue {
    inner: Mutex<Inner>,
    /// The writer waits on this for work.
    work: Condvar,
    /// Callers wait on this for room.
    room: Condvar,
    bound: usize,
    /// Wake an idle writer once this many messages are queued.
    wake_at: usize,
}

impl Queue {
    pub(super) fn new(bound: usize) -> Queue {
        let bound = bound.max(1);
        Queue { inner: Mutex::default(), work: Condvar::new(), room: Condvar::new(), bound, wake_at: (bound / 16).max(1) }
    }

    fn lock(&self) -> MutexGuard<'_, Inner> {
        self.inner.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Copy one message into the queue.
    pub(super) fn push(&self, channel: usize, log_time: u64, publish_time: u64, data: &[u8], how: Push) -> Pushed {
        let mut q = self.lock();
        if q.gone || q.closed {
            return Pushed::Gone;
        }
        q.paced |= how == Push::DropIfFull;
        if how != Push::Always && q.pending >= self.bound {
            if how == Push::DropIfFull {
                return Pushed::Full;
            }
            while q.pending >= self.bound && !q.gone {
                q.callers_waiting = true;
                q = self.room.wait(q).unwrap_or_else(|p| p.into_inner());
            }
            if q.gone {
                return Pushed::Gone;
            }
        }
        if q.batches.back().is_none_or(|b| b.bytes.len() >= BATCH_BYTES) {
            let b = q.spare.pop().unwrap_or_default();
            q.batches.push_back(b);
        }
        let b = q.batches.back_mut().expect("a batch was just ensured");
        let start = b.bytes.len();
        b.bytes.extend_from_slice(data);
        b.msgs.push(Msg { channel, log_time, publish_time, start, end: b.bytes.len() });
        q.pending += 1;
        if q.writer_idle && (q.pending >= self.wake_at || how == Push::Always) {
            q.writer_idle = false;
            self.work.notify_one();
        }
        Pushed::Queued
    }

    /// The writer's side: hand back the batches it wrote (`taken`, emptied for reuse) and take
    /// every queued one into it, waiting up to `timeout` if there is none.
    pub(super) fn take(&self, taken: &mut Vec<Batch>, timeout: Duration) -> Took {
        // Emptied (and oversized ones freed) before the lock: the callers wait for it.
        taken.retain(|b| b.bytes.capacity() <= SPARE_BYTES && b.msgs.capacity() <= SPARE_MSGS);
        taken.truncate(SPARES);
        for b in taken.iter_mut() {
            b.bytes.clear();
            b.msgs.clear();
        }
        let mut q = self.lock();
        for b in taken.drain(..) {
            if q.spare.len() < SPARES {
                q.spare.push(b);
            }
        }
        if q.batches.is_empty() && !q.closed && !timeout.is_zero() {
            q.writer_idle = true;
            q = self.work.wait_timeout(q, timeout).unwrap_or_else(|p| p.into_inner()).0;
            q.writer_idle = false;
        }
        taken.extend(q.batches.drain(..));
        q.pending = 0;
        if std::mem::take(&mut q.callers_waiting) {
            self.room.notify_all();
        }
        Took { closed: q.closed, paced: q.paced }
    }

    /// No more messages: the writer takes what is queued and ends.
    pub(super) fn close(&self) {
        self.lock().closed = true;
        self.work.notify_one();
    }

    /// The writer thread ended (also by a panic): callers stop waiting and queueing.
    pub(super) fn writer_gone(&self) {
        let mut q = self.lock();
        q.gone = true;
        q.batches.clear();
        q.pending = 0;
        self.room.notify_all();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::Arc;

    #[test]
    fn messages_come_out_in_order_with_their_bytes() {
        let q = Queue::new(1000);
        let mut sent = Vec::new();
        for i in 0..5000u64 {
            // Sizes around the batch size too, so that batches are closed and started.
            let data = vec![(i % 251) as u8; (i as usize * 37) % 300 + if i % 1000 == 0 { BATCH_BYTES } else { 0 }];
            assert_eq!(q.push((i % 3) as usize, i, i + 1, &data, Push::Always), Pushed::Queued);
            sent.push(((i % 3) as usize, i, data));
        }
        let mut taken = Vec::new();
        q.close();
        assert!(q.take(&mut taken, Duration::ZERO).closed);
        assert!(taken.len() > 1, "several batches");
        let got: Vec<(usize, u64, Vec<u8>)> = taken.iter().flat_map(|b| b.iter()).map(|(m, d)| {
            assert_eq!(m.publish_time, m.log_time + 1);
            (m.channel, m.log_time, d.to_vec())
        }).collect();
        assert!(got == sent, "{} of {} messages, or not as sent", got.len(), sent.len());
        assert_eq!(q.push(0, 0, 0, b"x", Push::Always), Pushed::Gone, "closed");
    }

    #[test]
    fn a_backlog_leaves_no_more_spare_room_than_a_paced_loop_uses() {
        let q = Queue::new(1 << 20);
        let msg = [7u8; 200];
        let mut taken = Vec::new();
        // A backlog of 4 MB: 16 full batches and more, taken at once and handed back.
        for i in 0..20_000u64 {
            q.push(0, i, i, &msg, Push::DropIfFull);
        }
        q.take(&mut taken, Duration::ZERO);
        assert!(taken.len() >= 15, "{} batches", taken.len());
        q.take(&mut taken, Duration::ZERO);
        let inner = q.lock();
        assert!(inner.spare.len() <= SPARES, "{} spares", inner.spare.len());
        let room: usize = inner.spare.iter().map(|b| b.bytes.capacity() + b.msgs.capacity() * std::mem::size_of::<Msg>()).sum();
        assert!(room <= SPARES * (SPARE_BYTES + SPARE_MSGS * std::mem::size_of::<Msg>()), "{room} bytes kept");
        drop(inner);
        // A paced loop's hand-over (a few KB a period) still reuses its batches.
        for i in 0..30u64 {
            q.push(0, i, i, &msg, Push::DropIfFull);
        }
        q.take(&mut taken, Duration::ZERO);
        q.take(&mut taken, Duration::ZERO);
        assert!(!q.lock().spare.is_empty(), "a small batch is kept for reuse");
    }

    #[test]
    fn the_bound_drops_or_waits_for_the_writer() {
        let q = Arc::new(Queue::new(4));
        for i in 0..4 {
            assert_eq!(q.push(0, i, i, b"ab", Push::DropIfFull), Pushed::Queued);
        }
        assert_eq!(q.push(0, 9, 9, b"ab", Push::DropIfFull), Pushed::Full);
        assert_eq!(q.push(0, 9, 9, b"ab", Push::Always), Pushed::Queued, "past the bound");
        // A waiting caller gets in once the writer takes the queue; none is lost.
        let writer = {
            let q = Arc::clone(&q);
            std::thread::spawn(move || {
                let (mut taken, mut n) = (Vec::new(), 0);
                loop {
                    let took = q.take(&mut taken, Duration::from_millis(5));
                    n += taken.iter().map(Batch::len).sum::<usize>();
                    if took.closed {
                        return n;
                    }
                }
            })
        };
        for i in 0..10_000 {
            assert_eq!(q.push(0, i, i, b"abc", Push::WaitIfFull), Pushed::Queued);
        }
        q.close();
        assert_eq!(writer.join().unwrap(), 4 + 1 + 10_000);
    }

    #[test]
    fn a_caller_waiting_for_room_is_released_when_the_writer_is_gone() {
        let q = Arc::new(Queue::new(1));
        assert_eq!(q.push(0, 0, 0, b"a", Push::WaitIfFull), Pushed::Queued);
        let gone = {
            let q = Arc::clone(&q);
            std::thread::spawn(move || {
                std::thread::sleep(Duration::from_millis(50));
                q.writer_gone();
            })
        };
        assert_eq!(q.push(0, 1, 1, b"b", Push::WaitIfFull), Pushed::Gone);
        gone.join().unwrap();
    }
}
