//! Where the loop hands a copy of every message it publishes or receives (the MCAP recorder of
//! issue 3 plugs in here). The loop only ever calls [`MessageSink::offer`], which must not block:
//! [`ChannelSink`] does a `try_send` into a bounded channel and counts what it had to drop.

use std::sync::mpsc::{sync_channel, Receiver, SyncSender, TrySendError};

/// One message as it went over the wire.
#[derive(Clone, Debug, PartialEq)]
pub struct Tapped {
    /// Fully resolved topic name, e.g. `/half_car/metrics`.
    pub topic: String,
    /// ROS type name, e.g. `half_car_msgs/msg/Metrics`.
    pub type_name: &'static str,
    /// When the node sent or received it, ns since the Unix epoch (wall clock).
    pub log_time_ns: u64,
    /// The message's own time (header stamp, or log time when it has none), ns.
    pub publish_time_ns: u64,
    /// CDR with its 4-byte encapsulation header.
    pub cdr: Vec<u8>,
}

/// A consumer of tapped messages. Called on the integration thread: must return at once.
pub trait MessageSink: Send {
    fn offer(&mut self, msg: Tapped);
    /// Messages it could not take so far (reported in /diagnostics).
    fn dropped(&self) -> u64 {
        0
    }
}

/// A bounded channel to a consumer thread; full means dropped, never blocked.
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
