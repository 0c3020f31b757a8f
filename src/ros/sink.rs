//! Where the loop hands a copy of every message it publishes or receives (the MCAP recorder of
//! issue 3 plugs in here). The loop only ever calls [`MessageSink::offer`], which must not block:
//! [`ChannelSink`] does a `try_send` into a bounded channel and counts what it had to drop.

use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};
use std::sync::Arc;

/// One message as it went over the wire.
#[derive(Clone, Debug, PartialEq)]
pub struct Tapped {
    /// Fully resolved topic name, e.g. `/half_car/metrics` (shared: no allocation per message).
    pub topic: Arc<str>,
    /// ROS type name, e.g. `half_car_msgs/msg/Metrics`.
    pub type_name: &'static str,
    /// When the node sent or received it, ns since the Unix epoch (wall clock).
    pub log_time_ns: u64,
    /// The message's own time (header stamp, or log time when it has none), ns.
    pub publish_time_ns: u64,
    /// CDR with its 4-byte encapsulation header.
    pub cdr: Vec<u8>,
}

impl Tapped {
    /// `msg` as sent now on `topic`; its publish time is `stamp` (or now, without one).
    pub fn encode<T: serde::Serialize>(topic: &Arc<str>, type_name: &'static str, stamp: Option<&crate::interface::Time>, msg: &T) -> Option<Tapped> {
        let log_time_ns = super::plant_loop::wall_ns();
        let publish_time_ns = stamp.map_or(log_time_ns, |t| t.sec.max(0) as u64 * 1_000_000_000 + t.nanosec as u64);
        let cdr = crate::interface::cdr::encode(msg).ok()?;
        Some(Tapped { topic: Arc::clone(topic), type_name, log_time_ns, publish_time_ns, cdr })
    }
}

/// A consumer of tapped messages. Called on the integration thread: must return at once.
pub trait MessageSink: Send {
    fn offer(&mut self, msg: Tapped);
    /// Messages it could not take so far (reported in /diagnostics).
    fn dropped(&self) -> u64 {
        0
    }
    /// Why it stopped taking messages, if it did (reported in /diagnostics and the log).
    fn error(&self) -> Option<String> {
        None
    }
}

/// A bounded channel to a consumer thread; full means dropped, never blocked. Clones feed the
/// same channel (one for the loop, one for the parameter thread), each counting its drops.
#[derive(Clone)]
pub struct ChannelSink {
    tx: SyncSender<Tapped>,
    dropped: u64,
}

impl ChannelSink {
    pub fn new(capacity: usize) -> (ChannelSink, Receiver<Tapped>) {
        let (tx, rx) = sync_channel(capacity);
        (ChannelSink { tx, dropped: 0 }, rx)
    }
}

impl MessageSink for ChannelSink {
    fn offer(&mut self, msg: Tapped) {
        match self.tx.try_send(msg) {
            Ok(()) => {}
            Err(TrySendError::Full(_)) | Err(TrySendError::Disconnected(_)) => self.dropped += 1,
        }
    }
    fn dropped(&self) -> u64 {
        self.dropped
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tapped_carries_the_cdr_and_the_stamp() {
        use crate::interface::{cdr, stamp, ActuatorForce, Header};
        let m = ActuatorForce { header: Header { stamp: stamp(12.5), frame_id: "base_link".into() }, front: 1.0, rear: -2.0 };
        let t = Tapped::encode(&"/half_car/actuator_force".into(), "half_car_msgs/msg/ActuatorForce", Some(&m.header.stamp), &m).unwrap();
        assert_eq!(t.publish_time_ns, 12_500_000_000);
        assert!(t.log_time_ns > 1_600_000_000_000_000_000, "wall clock in ns");
        assert_eq!(cdr::decode::<ActuatorForce>(&t.cdr).unwrap(), m);
    }

    #[test]
    fn full_channel_drops_and_counts_instead_of_blocking() {
        let (mut sink, rx) = ChannelSink::new(2);
        let m = Tapped { topic: "/t".into(), type_name: "x/msg/Y", log_time_ns: 1, publish_time_ns: 1, cdr: vec![0, 1, 0, 0] };
        for _ in 0..5 {
            sink.offer(m.clone());
        }
        assert_eq!(sink.dropped(), 3);
        assert_eq!(rx.try_iter().count(), 2);
    }
}
