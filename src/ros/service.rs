//! A ROS 2 service server whose replies wait until they can be delivered.
//!
//! A client finds a service available once its own request writer and reply reader have matched
//! the server's (rclcpp's and rclpy's `wait_for_service`); the server learns of the client's
//! reply reader from the client's announcement, which on a loaded machine can come seconds
//! later. A reply written before that is sent to nobody (volatile) and the client waits for
//! good: seen as "no answer from /half_car/change_state" with both cores busy. As rmw_fastrtps
//! does, a reply waits for the requester's reply reader to match, here without blocking the
//! serving thread: it is held ([`MAX_HELD`] at most) and written when the reader has matched,
//! or after [`REPLY_MATCH_WAIT`] all the same, at the next `receive_request` (every service
//! loop calls it on each wake-up, at least every 100 ms). Once matched, a reply costs a lookup.

use super::graph::Matches;
use super::NodeError;
use ros2_client::dds::rustdds::mio1::{event::Source, Interest, Registry, Token};
use ros2_client::dds::rustdds::GUID;
use ros2_client::service::RmwRequestId;
use ros2_client::{Message, Node, ReadResult, Server, ServiceMapping, ServiceTypeName, WriteResult};
use std::collections::VecDeque;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Longest a reply is held for its requester's reply reader.
pub const REPLY_MATCH_WAIT: Duration = Duration::from_secs(5);
/// Replies held at most per service; past it a reply is written at once.
pub const MAX_HELD: usize = 256;

/// A service server (see the module): `receive_request` and `send_response` as ros2-client's.
pub struct Service<Req: Message, Resp: Message> {
    server: Server<Req, Resp>,
    /// The DDS topic of the replies (`rr/<service>Reply`).
    reply_topic: String,
    matches: Matches,
    /// Replies waiting for their reader, oldest first: (request, reply, requester, until).
    held: Mutex<VecDeque<(RmwRequestId, Resp, GUID, Instant)>>,
}

impl<Req: Message + 'static, Resp: Message + 'static> Service<Req, Resp> {
    /// The service `name` (fully qualified) of type `pkg/srv/ty`, with the request and reply
    /// QoS of `request_depth` and `reply_depth` (reliable, volatile).
    pub fn new(node: &mut Node, matches: &Matches, name: &str, pkg: &str, ty: &str, request_depth: u32, reply_depth: u32) -> Result<Self, NodeError>
    where
        Req: Clone,
    {
        let q = |depth| super::dds_io::qos(crate::interface::Qos { reliable: true, transient_local: false, depth });
        let server = node
            .create_server(ServiceMapping::Enhanced, &super::dds_io::name(name)?, &ServiceTypeName::new(pkg, ty), q(request_depth), q(reply_depth))
            .map_err(|e| NodeError::Dds(format!("cannot create service {name}: {e:?}")))?;
        Ok(Service { server, reply_topic: format!("rr{name}Reply"), matches: matches.clone(), held: Mutex::new(VecDeque::new()) })
    }

    /// The next request, after writing the held replies that can go now.
    pub fn receive_request(&self) -> ReadResult<Option<(RmwRequestId, Req)>> {
        self.write_held();
        self.server.receive_request()
    }

    /// Reply to `id`: written now if its client's reply reader has matched ours (and nothing
    /// of that client is held before it), else held (see the module).
    pub fn send_response(&self, id: RmwRequestId, response: Resp) -> WriteResult<(), ()> {
        let requester = GUID::from(id.writer_gid);
        let mut held = self.held.lock().unwrap_or_else(|p| p.into_inner());
        let queued_before = held.iter().any(|h| h.2.prefix == requester.prefix);
        if held.len() >= MAX_HELD || (!queued_before && self.matches.reply_reader_matched(requester, &self.reply_topic)) {
            drop(held);
            return self.server.send_response(id, response);
        }
        held.push_back((id, response, requester, Instant::now() + REPLY_MATCH_WAIT));
        Ok(())
    }

    /// Write the held replies whose reader has matched or whose time is up, in order per client.
    fn write_held(&self) {
        let mut held = self.held.lock().unwrap_or_else(|p| p.into_inner());
        if held.is_empty() {
            return;
        }
        let now = Instant::now();
        let mut blocked: Vec<GUID> = Vec::new();
        let mut keep = VecDeque::with_capacity(held.len());
        for (id, resp, requester, until) in held.drain(..) {
            let behind = blocked.iter().any(|b| b.prefix == requester.prefix);
            if !behind && (now >= until || self.matches.reply_reader_matched(requester, &self.reply_topic)) {
                let _ = self.server.send_response(id, resp);
            } else {
                blocked.push(requester);
                keep.push_back((id, resp, requester, until));
            }
        }
        *held = keep;
    }
}

impl<Req: Message, Resp: Message> Source for Service<Req, Resp>
where
    Server<Req, Resp>: Source,
{
    fn register(&mut self, registry: &Registry, token: Token, interests: Interest) -> std::io::Result<()> {
        self.server.register(registry, token, interests)
    }
    fn reregister(&mut self, registry: &Registry, token: Token, interests: Interest) -> std::io::Result<()> {
        self.server.reregister(registry, token, interests)
    }
    fn deregister(&mut self, registry: &Registry) -> std::io::Result<()> {
        self.server.deregister(registry)
    }
}
