//! A lossless write that meets a reader who does not take its samples. RustDDS's reliable
//! writer admits a sample only while its send window (the samples its slowest reliable reader
//! has not acknowledged) has room, so one stopped subscriber (`kill -STOP` on a
//! `ros2 topic echo`) holds every write of that topic, for every reader. Lossless writes
//! (lockstep, sim time as fast as possible) wait for room here, in short sleeps (the writers
//! never block inside RustDDS: their QoS fails at once), so that the wait can be reported after
//! [`REPORT_AFTER`] and ended after `blocked_reader.timeout_s` as `blocked_reader.on_timeout`
//! says (docs/ros_node.md, "Blocked readers").

use crate::config::{BlockedReaderSettings, OnBlockedReader};
use crate::plant_loop::{PublishFailed, WriteStalls};
use std::time::{Duration, Instant};

/// A wait this long is reported (log, /diagnostics), and again every [`REPORT_EVERY`] after
/// that (0.5 s, 2.5 s, 4.5 s, ...).
pub const REPORT_AFTER: Duration = Duration::from_millis(500);
pub const REPORT_EVERY: Duration = Duration::from_secs(2);
/// The sleeps between attempts grow from the first to the last: room comes with the readers'
/// acknowledgments, in bursts (a heartbeat's answer), so a millisecond costs nothing.
const FIRST_SLEEP: Duration = Duration::from_micros(50);
const LONGEST_SLEEP: Duration = Duration::from_millis(1);

/// One attempt at a write.
pub enum Attempt<M> {
    Written,
    /// The window is full: the sample comes back.
    Full(M),
    Failed(String),
}

/// What a wait is, for its report.
pub struct Blocked<'a> {
    pub topic: &'a str,
    pub waited: Duration,
}

/// The writes' patience, and what it met since the loop last asked.
pub struct WriteWait {
    policy: BlockedReaderSettings,
    /// Topics whose writer gave up waiting (on_timeout continue), with the samples not sent since.
    given_up: Vec<(String, u64)>,
    stalls: WriteStalls,
    /// A wait ended with on_timeout stop (the loop was told, and the stall taken since).
    stopping: bool,
}

impl WriteWait {
    pub fn new(policy: BlockedReaderSettings) -> WriteWait {
        WriteWait { policy, given_up: Vec::new(), stalls: WriteStalls::default(), stopping: false }
    }

    pub fn policy(&self) -> &BlockedReaderSettings {
        &self.policy
    }

    /// What was met since the last call.
    pub fn take_stalls(&mut self) -> WriteStalls {
        self.stalls.blocked = self.given_up.iter().map(|(t, _)| t.clone()).collect();
        std::mem::take(&mut self.stalls)
    }

    /// Write `m` on `topic` with `attempt`. With `wait` (the loop is lossless) a full window is
    /// waited out until written, `stop()`, or the policy's timeout; `report` is called after
    /// [`REPORT_AFTER`] of waiting and every [`REPORT_EVERY`] after, and `log` gets the lines
    /// that say what happened. Without `wait` a full window drops the sample.
    pub fn write<M>(
        &mut self,
        topic: &str,
        m: M,
        wait: bool,
        stop: &dyn Fn() -> bool,
        mut attempt: impl FnMut(M) -> Attempt<M>,
        report: &mut dyn FnMut(&Blocked),
        log: &mut dyn FnMut(crate::plant_loop::Level, String),
    ) -> Result<(), PublishFailed> {
        use crate::plant_loop::Level;
        if let Some(i) = self.given_up.iter().position(|(t, _)| t == topic) {
            // Given up on: one attempt, no wait, until the readers take samples again.
            return match attempt(m) {
                Attempt::Written => {
                    let (_, missed) = self.given_up.swap_remove(i);
                    log(Level::Info, format!("the readers of {topic} take samples again; {missed} samples were not sent while one of them did not"));
                    Ok(())
                }
                Attempt::Full(_) => {
                    self.given_up[i].1 += 1;
                    self.stalls.missed += 1;
                    Err(PublishFailed(format!("{topic}: a reader does not take its samples (blocked_reader.on_timeout continue): not sent")))
                }
                Attempt::Failed(e) => Err(PublishFailed(e)),
            };
        }
        // The node is stopping (on_timeout stop): no write waits again on its way out.
        let wait = wait && self.stalls.fatal.is_none() && !self.stopping;
        let mut m = m;
        let mut since: Option<Instant> = None;
        let mut next_report = REPORT_AFTER;
        let mut sleep = FIRST_SLEEP;
        loop {
            m = match attempt(m) {
                Attempt::Written => {
                    if let Some(s) = since.filter(|_| next_report > REPORT_AFTER) {
                        log(Level::Info, format!("the readers of {topic} take samples again after {:.1} s; the plant goes on", s.elapsed().as_secs_f64()));
                    }
                    return Ok(());
                }
                Attempt::Failed(e) => return Err(PublishFailed(e)),
                Attempt::Full(m) if wait && !stop() => m,
                Attempt::Full(_) => return Err(PublishFailed(format!("{topic}: a reader's window is full: sample dropped"))),
            };
            let start = *since.get_or_insert_with(Instant::now);
            let waited = start.elapsed();
            if waited >= next_report {
                report(&Blocked { topic, waited });
                next_report += REPORT_EVERY;
            }
            if waited.as_secs_f64() >= self.policy.timeout_s {
                return Err(self.time_out(topic, waited, log));
            }
            std::thread::sleep(sleep);
            sleep = (sleep * 2).min(LONGEST_SLEEP);
        }
    }

    fn time_out(&mut self, topic: &str, waited: Duration, log: &mut dyn FnMut(crate::plant_loop::Level, String)) -> PublishFailed {
        use crate::plant_loop::Level;
        let head = format!("a reader of {topic} has taken no sample for {:.1} s (blocked_reader.timeout_s {})", waited.as_secs_f64(), self.policy.timeout_s);
        match self.policy.on_timeout {
            OnBlockedReader::Continue => {
                log(
                    Level::Warn,
                    format!("{head}: the plant goes on without waiting for it; until it reads again (or leaves), the samples of {topic} are not sent and are counted as blocked_reader_missed"),
                );
                self.given_up.push((topic.to_string(), 1));
                self.stalls.missed += 1;
                PublishFailed(format!("{topic}: given up on a blocked reader"))
            }
            OnBlockedReader::Stop => {
                let why = format!("{head}: the node stops (blocked_reader.on_timeout stop)");
                self.stalls.fatal.get_or_insert_with(|| why.clone());
                self.stopping = true;
                PublishFailed(why)
            }
        }
    }
}

/// The sentence of a report while a write waits.
pub fn describe(b: &Blocked, readers: Option<usize>, policy: &BlockedReaderSettings) -> String {
    let readers = readers.map_or(String::new(), |n| format!(" ({n} matched)"));
    let then = match policy.on_timeout {
        OnBlockedReader::Continue => "then goes on without it",
        OnBlockedReader::Stop => "then stops",
    };
    format!(
        "the plant has waited {:.1} s to write {}: a reliable reader{readers} does not take its samples (a stopped or stalled subscriber?); it waits up to blocked_reader.timeout_s = {} s, {then}",
        b.waited.as_secs_f64(),
        b.topic,
        policy.timeout_s
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant_loop::Level;
    use std::cell::Cell;

    fn policy(timeout_s: f64, on_timeout: OnBlockedReader) -> BlockedReaderSettings {
        BlockedReaderSettings { timeout_s, on_timeout }
    }

    /// A writer whose window has room after `full_for` attempts.
    fn attempts(full_for: usize) -> (Cell<usize>, impl Fn(&Cell<usize>, u32) -> Attempt<u32>) {
        (Cell::new(0), move |n: &Cell<usize>, m| {
            n.set(n.get() + 1);
            if n.get() > full_for {
                Attempt::Written
            } else {
                Attempt::Full(m)
            }
        })
    }

    #[test]
    fn a_short_wait_writes_without_a_report() {
        let mut w = WriteWait::new(policy(5.0, OnBlockedReader::Continue));
        let (n, f) = attempts(3);
        let (mut reports, mut lines) = (0, Vec::new());
        let r = w.write("/s", 7, true, &|| false, |m| f(&n, m), &mut |_| reports += 1, &mut |l, t| lines.push((l, t)));
        assert!(r.is_ok());
        assert_eq!((n.get(), reports), (4, 0));
        assert!(lines.is_empty(), "{lines:?}");
        assert_eq!(w.take_stalls(), WriteStalls::default());
    }

    #[test]
    fn without_wait_a_full_window_drops_at_once() {
        let mut w = WriteWait::new(policy(5.0, OnBlockedReader::Continue));
        let (n, f) = attempts(1);
        assert!(w.write("/s", 7, false, &|| false, |m| f(&n, m), &mut |_| (), &mut |_, _| ()).is_err());
        assert_eq!(n.get(), 1);
        assert_eq!(w.take_stalls(), WriteStalls::default(), "a paced drop is not a blocked reader");
    }

    #[test]
    fn a_blocked_reader_is_reported_then_given_up_then_counted_until_it_reads() {
        let mut w = WriteWait::new(policy(0.7, OnBlockedReader::Continue));
        let (mut reports, mut lines) = (Vec::new(), Vec::new());
        let t0 = Instant::now();
        let r = w.write("/s", 7, true, &|| false, |m| Attempt::Full(m), &mut |b| reports.push(b.waited), &mut |l, t| lines.push((l, t)));
        assert!(r.is_err());
        assert!(t0.elapsed() >= Duration::from_millis(700), "the wait lasts the timeout");
        assert_eq!(reports.len(), 1, "reported once, after {REPORT_AFTER:?}");
        assert!(reports[0] >= REPORT_AFTER);
        assert_eq!(lines.len(), 1);
        assert!(lines[0].0 == Level::Warn && lines[0].1.contains("/s") && lines[0].1.contains("goes on"), "{lines:?}");
        // Given up: the next writes try once, without waiting, and count what is missed.
        let t1 = Instant::now();
        for _ in 0..3 {
            assert!(w.write("/s", 7, true, &|| false, |m| Attempt::Full(m), &mut |_| panic!("no wait"), &mut |_, _| ()).is_err());
        }
        assert!(t1.elapsed() < Duration::from_millis(500), "no write waits once given up");
        // Another topic still waits (and here writes).
        let (n, f) = attempts(2);
        assert!(w.write("/m", 1, true, &|| false, |m| f(&n, m), &mut |_| (), &mut |_, _| ()).is_ok());
        let s = w.take_stalls();
        assert_eq!((s.missed, s.blocked, s.fatal), (4, vec!["/s".to_string()], None));
        // The reader reads again: written, said once (the 4 not sent: the one given up at the
        // timeout and 3 after it), no longer given up.
        let mut lines = Vec::new();
        assert!(w.write("/s", 7, true, &|| false, |_| Attempt::Written, &mut |_| (), &mut |l, t| lines.push((l, t))).is_ok());
        assert!(lines.len() == 1 && lines[0].1.contains("4 samples were not sent"), "{lines:?}");
        assert_eq!(w.take_stalls(), WriteStalls::default());
    }

    #[test]
    fn on_timeout_stop_is_fatal() {
        let mut w = WriteWait::new(policy(0.2, OnBlockedReader::Stop));
        let r = w.write("/s", 7, true, &|| false, |m| Attempt::Full(m), &mut |_| (), &mut |_, _| ());
        let s = w.take_stalls();
        assert!(r.is_err());
        assert!(s.fatal.as_deref().is_some_and(|f| f.contains("/s") && f.contains("stops")), "{s:?}");
        // On its way out no write waits again (the loop's last publications, the recording's end).
        let t = Instant::now();
        for topic in ["/s", "/m"] {
            let r = w.write(topic, 7, true, &|| false, |m| Attempt::Full(m), &mut |_| panic!("no wait, no report"), &mut |_, _| ());
            assert!(r.is_err());
        }
        assert!(t.elapsed() < Duration::from_millis(150), "{:?}", t.elapsed());
    }

    #[test]
    fn a_stop_ends_the_wait() {
        let mut w = WriteWait::new(policy(3600.0, OnBlockedReader::Continue));
        let tries = Cell::new(0);
        let stop = || tries.get() >= 5;
        let r = w.write("/s", 7, true, &stop, |m| {
            tries.set(tries.get() + 1);
            Attempt::Full(m)
        }, &mut |_| (), &mut |_, _| ());
        assert!(r.is_err());
        assert_eq!(tries.get(), 5);
    }

    #[test]
    fn the_report_says_topic_bound_and_action() {
        let b = Blocked { topic: "/car/half_car/state", waited: Duration::from_millis(600) };
        let t = describe(&b, Some(2), &policy(5.0, OnBlockedReader::Stop));
        assert!(t.contains("/car/half_car/state") && t.contains("0.6 s") && t.contains("2 matched") && t.contains("5 s") && t.contains("stops"), "{t}");
    }
}
