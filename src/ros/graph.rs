//! What ros2-client's node spinner would track for us, without its flaw: `Spinner::spin`
//! always subscribes `/clock` as `builtin_interfaces/msg/Time`, so every node that ran it put a
//! second type on `/clock` and `ros2 topic echo /clock` refused ("more than one type"). The
//! node calls `Node::spinner()` (that publishes the node's entities, so it is on the graph) but
//! never spins it; this watcher follows the DDS participant's status events instead and keeps
//! which remote readers matched each of our writers (for "publish only if someone listens"),
//! and says when a subscriber's QoS cannot match ours.

use super::NodeError;
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::dds::rustdds::{DomainParticipantStatusEvent, StatusEvented, GUID};
use ros2_client::{Context, Node};
use std::collections::{BTreeMap, BTreeSet};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::Duration;

/// Remote readers matched to each local writer, and the topics of the remote service reply
/// readers (for `service::Service`).
#[derive(Clone, Debug, Default)]
pub struct Matches(Arc<Mutex<MatchTable>>);

#[derive(Debug, Default)]
struct MatchTable {
    readers_of: BTreeMap<GUID, BTreeSet<GUID>>,
    /// Remote readers of service replies (`rr/...`) and their topic.
    reply_readers: BTreeMap<GUID, String>,
}

impl MatchTable {
    fn reply_reader_matched(&self, requester: GUID, reply_topic: &str) -> bool {
        self.readers_of
            .values()
            .flatten()
            .any(|r| r.prefix == requester.prefix && self.reply_readers.get(r).is_some_and(|t| t == reply_topic))
    }

    fn apply(&mut self, ev: &DomainParticipantStatusEvent) {
        match ev {
            DomainParticipantStatusEvent::ReaderDetected { reader } => self.detected(reader.guid, &reader.topic_name),
            DomainParticipantStatusEvent::RemoteReaderMatched { local_writer, remote_reader } => {
                self.readers_of.entry(*local_writer).or_default().insert(*remote_reader);
            }
            DomainParticipantStatusEvent::ReaderLost { guid, .. } => self.lost(*guid),
            _ => {}
        }
    }

    fn detected(&mut self, reader: GUID, topic: &str) {
        if topic.starts_with("rr/") {
            self.reply_readers.insert(reader, topic.to_string());
        }
    }

    fn lost(&mut self, reader: GUID) {
        for readers in self.readers_of.values_mut() {
            readers.remove(&reader);
        }
        self.reply_readers.remove(&reader);
    }
}

impl Matches {
    /// Readers matched to `writer` now.
    pub fn count(&self, writer: GUID) -> usize {
        self.0.lock().map(|m| m.readers_of.get(&writer).map_or(0, BTreeSet::len)).unwrap_or(0)
    }

    /// Whether a reader on the reply topic `reply_topic` in the participant of `requester` (a
    /// client's request writer) has matched one of our writers (the service's reply writer: the
    /// only one of ours on that topic).
    pub fn reply_reader_matched(&self, requester: GUID, reply_topic: &str) -> bool {
        self.0.lock().map(|m| m.reply_reader_matched(requester, reply_topic)).unwrap_or(true)
    }

    fn apply(&self, ev: &DomainParticipantStatusEvent) {
        if let Ok(mut m) = self.0.lock() {
            m.apply(ev);
        }
    }
}

/// Put `node` on the graph: publishes its entities (ros_discovery_info); the spinner itself is
/// not run.
pub fn announce(node: &mut Node) -> Result<(), NodeError> {
    drop(node.spinner().map_err(|e| NodeError::Dds(format!("cannot announce the node: {e:?}")))?);
    Ok(())
}

/// The watcher thread.
pub struct GraphWatcher {
    matches: Matches,
    stop: Arc<AtomicBool>,
    thread: Option<JoinHandle<()>>,
}

impl GraphWatcher {
    /// Put `node` on the graph and follow the matches of `context`'s participant. `warn` gets
    /// a line for every subscriber whose QoS is incompatible with one of our writers.
    pub fn start(context: &Context, node: &mut Node, warn: impl Fn(String) + Send + 'static) -> Result<GraphWatcher, NodeError> {
        announce(node)?;
        Self::follow(context, warn)
    }

    /// Follow the matches of `context`'s participant, before the node is on the graph: started
    /// before the node's services are made, it sees every remote reader of their replies.
    pub fn follow(context: &Context, warn: impl Fn(String) + Send + 'static) -> Result<GraphWatcher, NodeError> {
        let matches = Matches::default();
        let stop = Arc::new(AtomicBool::new(false));
        let (m, s) = (matches.clone(), Arc::clone(&stop));
        let participant = context.domain_participant();
        let thread = std::thread::Builder::new()
            .name("graph".into())
            .spawn(move || {
                let mut listener = participant.status_listener();
                let mut poll = match Poll::new() {
                    Ok(p) => p,
                    Err(e) => return warn(format!("graph watcher: {e}")),
                };
                if let Err(e) = poll.registry().register(listener.as_status_source_mio1(), Token(0), Interest::READABLE) {
                    return warn(format!("graph watcher: {e}"));
                }
                let mut events = Events::with_capacity(4);
                while !s.load(Ordering::Relaxed) {
                    let _ = poll.poll(&mut events, Some(Duration::from_millis(100)));
                    while let Some(ev) = listener.try_recv_status() {
                        if let DomainParticipantStatusEvent::RemoteReaderQosIncompatible { requested_qos, offered_qos, .. } = &ev {
                            warn(format!(
                                "a subscriber's QoS cannot match a topic of this node (requested {requested_qos:?}, offered {offered_qos:?})"
                            ));
                        }
                        m.apply(&ev);
                    }
                }
            })
            .map_err(|cause| NodeError::Io { what: "cannot start the graph watcher thread", cause })?;
        Ok(GraphWatcher { matches, stop, thread: Some(thread) })
    }

    pub fn matches(&self) -> Matches {
        self.matches.clone()
    }

    /// Stop following the graph (before the node leaves it).
    pub fn stop(mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(t) = self.thread.take() {
            let _ = t.join();
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn guid(participant: u8, entity: u8) -> GUID {
        let mut b = [0u8; 16];
        b[0] = participant;
        b[15] = entity;
        GUID::from_bytes(b)
    }

    #[test]
    fn a_reply_is_deliverable_once_its_clients_reply_reader_has_matched() {
        let mut m = MatchTable::default();
        let (client_request_writer, client_reply_reader, other_reader) = (guid(7, 1), guid(7, 2), guid(9, 2));
        let (our_reply_writer, our_state_writer) = (guid(1, 3), guid(1, 4));
        let topic = "rr/half_car/change_stateReply";
        assert!(!m.reply_reader_matched(client_request_writer, topic));
        // Another participant's reader of the same replies, and the client's reader of another
        // topic: still not deliverable to this client.
        m.detected(other_reader, topic);
        m.readers_of.entry(our_reply_writer).or_default().insert(other_reader);
        m.readers_of.entry(our_state_writer).or_default().insert(guid(7, 5));
        m.detected(guid(7, 5), "rt/half_car/state");
        assert!(!m.reply_reader_matched(client_request_writer, topic));
        // Detected but not yet matched: not yet.
        m.detected(client_reply_reader, topic);
        assert!(!m.reply_reader_matched(client_request_writer, topic));
        m.readers_of.entry(our_reply_writer).or_default().insert(client_reply_reader);
        assert!(m.reply_reader_matched(client_request_writer, topic));
        assert!(!m.reply_reader_matched(client_request_writer, "rr/half_car/get_stateReply"));
        m.lost(client_reply_reader);
        assert!(!m.reply_reader_matched(client_request_writer, topic));
    }
}
