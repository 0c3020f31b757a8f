//! The node's parameter services on their own thread: all six `rcl_interfaces` services
//! (ros2-client's built-in ones have no descriptors) and `/parameter_events`, answering with
//! the parameter vocabulary of `interface::parameters` over the parameter table. An accepted
//! change is made ready for the loop here (a new road built and caught up) and sent to it as a
//! `Retune`.
//!
//! Every request gets an answer: the services keep up to `SERVICE_DEPTH` replies
//! (a burst of a thousand sets is answered whole); sets that must wait are queued up to
//! `MAX_QUEUED_SETS` and refused beyond, with the reason; a request the DDS reader dropped
//! unread is refused as lost (`param_tally`); a request naming more than
//! `MAX_NAMES` parameters is refused, and so is a reply larger than `MAX_REPLY_BYTES` (answered
//! empty, or a set's reasons shortened): a larger one would not be delivered. A road file
//! is loaded on a thread of its own within `files.load_timeout_s`: meanwhile gets, lists and
//! describes are answered, and sets wait their turn.

use super::param_tally::Tally;
use super::NodeError;
use crate::config::{Affects, Change, PlantSettings, RoadSource};
use crate::road::RoadSamples;
use crate::interface::{parameters, time_of_ns, Time};
use crate::plant_loop::{Command, Level, LogLine, Retune, SharedClock};
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use super::graph::Matches;
use super::service::Service;
use ros2_client::{Message, Node, Publisher};
use ros2_interfaces_jazzy_serde::rcl_interfaces::msg::{Parameter, ParameterEvent, SetParametersResult};
use ros2_interfaces_jazzy_serde::rcl_interfaces::srv::*;
use std::sync::atomic::{AtomicBool, Ordering};
use std::collections::VecDeque;
use std::sync::mpsc::{Receiver, Sender};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Replies each service keeps (reliable): a burst up to this is answered whole.
const SERVICE_DEPTH: u32 = 1024;
/// Requests each service's reader keeps. RustDDS keeps max(64, this) received samples, taken
/// or not, and drops the oldest beyond that, read or not: it bounds memory (1 MiB requests:
/// 1024 held 1 GiB) and how far the thread may fall behind a burst. Sets are moved to a queue
/// of their own before each one is worked out; requests lost all the same are counted and said
/// in the log (`Tally`).
const REQUEST_DEPTH: u32 = 32;
/// Sets waiting to be worked out (behind a burst, or while a road file loads), at most, and
/// their size in all (CDR bytes): a flood of 1 MiB sets must not queue a GiB.
const MAX_QUEUED_SETS: usize = 1024;
const MAX_QUEUED_BYTES: usize = 32 << 20;
/// Names (or parameters) one request may carry.
const MAX_NAMES: usize = 256;
/// Largest reply sent, CDR bytes: rclpy (Fast DDS) clients were measured to receive replies of
/// 54 KB from this node and to lose those of 72 KB (and their next ones) without a word.
const MAX_REPLY_BYTES: usize = 60_000;

/// Why a set request was refused (the text is the reason the client sees).
#[derive(Debug, thiserror::Error)]
enum CommitError {
    #[error(transparent)]
    Request(#[from] parameters::ParameterError),
    #[error(transparent)]
    Profile(#[from] crate::io::ProfileError),
    #[error(transparent)]
    Road(#[from] crate::config::NeedsSamples),
    #[error("road.file took longer than files.load_timeout_s = {0} s to load: nothing changed")]
    Timeout(f64),
    #[error("a request may name at most {MAX_NAMES} parameters (this one names {0})")]
    TooMany(usize),
    #[error("the parameter server lost this request unread (a burst of more than {} requests came before it could take them): nothing changed, send it again", REQUEST_DEPTH.max(64))]
    Lost,
    #[error("the parameter server is busy: {MAX_QUEUED_SETS} sets (or {MAX_QUEUED_BYTES} bytes of them) are waiting; nothing changed, try again")]
    Busy,
}

type SetId = ros2_client::service::RmwRequestId;

/// A set request, as received.
enum SetRequest {
    Each(SetId, Vec<Parameter>),
    Atomic(SetId, Vec<Parameter>),
}

/// A set whose road file loads on a thread of its own.
struct Loading {
    request: SetRequest,
    change: Change,
    /// Results of a non-atomic set, as they were before the file (the file decides the rest).
    results: Vec<SetParametersResult>,
    done: Receiver<Result<Option<Arc<RoadSamples>>, crate::io::ProfileError>>,
    deadline: Instant,
    timeout_s: f64,
}

/// The six parameter services and the event publisher.
pub struct ParamServer {
    describe: Service<DescribeParametersRequest, DescribeParametersResponse>,
    get_types: Service<GetParameterTypesRequest, GetParameterTypesResponse>,
    get: Service<GetParametersRequest, GetParametersResponse>,
    list: Service<ListParametersRequest, ListParametersResponse>,
    set: Service<SetParametersRequest, SetParametersResponse>,
    set_atomic: Service<SetParametersAtomicallyRequest, SetParametersAtomicallyResponse>,
    events: Publisher<ParameterEvent>,
    fqn: String,
    settings: PlantSettings,
    retunes: Sender<Command>,
    log: Sender<LogLine>,
    /// The loop's clocks: event stamps, and the time a new road must catch up to.
    clock: Arc<SharedClock>,
    /// Sets waiting (in arrival order) to be worked out, and their size (CDR bytes) in all.
    queued: VecDeque<(SetRequest, usize)>,
    queued_bytes: usize,
    loading: Option<Loading>,
    /// Requests taken, answered and lost (said in the log).
    tally: Tally,
    /// Requests lost that the log has told of, and when (at most every 10 s).
    lost_told: (u64, Instant),
}

impl ParamServer {
    /// The services of node `fqn` on `node`, publishing events on `events`.
    pub fn new(
        node: &mut Node,
        matches: &Matches,
        fqn: &str,
        events: Publisher<ParameterEvent>,
        settings: PlantSettings,
        retunes: Sender<Command>,
        log: Sender<LogLine>,
        clock: Arc<SharedClock>,
    ) -> Result<ParamServer, NodeError> {
        Ok(ParamServer {
            describe: Service::new(node, matches, &format!("{fqn}/describe_parameters"), "rcl_interfaces", "DescribeParameters", REQUEST_DEPTH, SERVICE_DEPTH)?,
            get_types: Service::new(node, matches, &format!("{fqn}/get_parameter_types"), "rcl_interfaces", "GetParameterTypes", REQUEST_DEPTH, SERVICE_DEPTH)?,
            get: Service::new(node, matches, &format!("{fqn}/get_parameters"), "rcl_interfaces", "GetParameters", REQUEST_DEPTH, SERVICE_DEPTH)?,
            list: Service::new(node, matches, &format!("{fqn}/list_parameters"), "rcl_interfaces", "ListParameters", REQUEST_DEPTH, SERVICE_DEPTH)?,
            set: Service::new(node, matches, &format!("{fqn}/set_parameters"), "rcl_interfaces", "SetParameters", REQUEST_DEPTH, SERVICE_DEPTH)?,
            set_atomic: Service::new(node, matches, &format!("{fqn}/set_parameters_atomically"), "rcl_interfaces", "SetParametersAtomically", REQUEST_DEPTH, SERVICE_DEPTH)?,
            events,
            fqn: fqn.to_string(),
            settings,
            retunes,
            log,
            clock,
            queued: VecDeque::new(),
            queued_bytes: 0,
            loading: None,
            tally: Tally::default(),
            lost_told: (0, Instant::now()),
        })
    }

    fn stamp(&self) -> Time {
        time_of_ns(self.clock.ros_ns.load(Ordering::Relaxed))
    }

    fn say(&self, level: Level, text: String) {
        let _ = self.log.send(LogLine { level, text });
    }

    /// Publish a parameter event (nothing when both lists are empty).
    pub fn announce(&self, new: Vec<Parameter>, changed: Vec<Parameter>) {
        if new.is_empty() && changed.is_empty() {
            return;
        }
        let ev = parameters::event(&self.fqn, self.stamp(), new, changed);
        let _ = self.events.publish(ev);
    }

    /// Hand an accepted change (its road file, if any, already read) to the loop and announce it.
    fn commit(&mut self, change: Change, profile: Option<Arc<RoadSamples>>) -> Result<(), CommitError> {
        if change.is_empty() {
            return Ok(());
        }
        let now_s = self.clock.sim_ns.load(Ordering::Relaxed) as f64 * 1e-9;
        let retune = Retune::new(change, profile, now_s)?;
        let changed = parameters::changed(&retune.change);
        let text = format!("parameters set: {}", retune.change.describe());
        self.settings = retune.change.settings.clone();
        let _ = self.retunes.send(Command::Retune(retune));
        self.say(Level::Info, text);
        self.announce(Vec::new(), changed);
        Ok(())
    }

    /// Work out a set: refuse it, commit it at once, or start loading its road file.
    fn start_set(&mut self, request: SetRequest) {
        let (params, atomic) = match &request {
            SetRequest::Each(_, p) => (p, false),
            SetRequest::Atomic(_, p) => (p, true),
        };
        if params.len() > MAX_NAMES {
            let n = params.len();
            return self.reply(request, Vec::new(), Err(CommitError::TooMany(n)));
        }
        let (change, results) = if atomic {
            match parameters::set_atomically(&self.settings, params) {
                Ok(c) => (c, Vec::new()),
                Err(e) => return self.reply(request, Vec::new(), Err(e.into())),
            }
        } else {
            parameters::set_each(&self.settings, params)
        };
        let needs_file = change.affects.intersects(Affects::ROAD) && change.settings.road.source == RoadSource::File;
        if !needs_file {
            let outcome = self.commit(change, None);
            return self.reply(request, results, outcome);
        }
        // Off this thread, with a time limit: a slow or hostile file must not stop the services.
        let (tx, done) = std::sync::mpsc::channel();
        let settings = change.settings.clone();
        let spawned = std::thread::Builder::new().name("road-file".into()).spawn(move || {
            let _ = tx.send(crate::io::road_profile(&settings));
        });
        if let Err(e) = spawned {
            self.say(Level::Error, format!("cannot start a thread to load road.file: {e}"));
        }
        let timeout_s = change.settings.files.load_timeout_s;
        let deadline = Instant::now() + Duration::from_secs_f64(timeout_s);
        self.loading = Some(Loading { request, change, results, done, deadline, timeout_s });
    }

    /// Finish the loading set, if its file is read or its time is up.
    fn poll_loading(&mut self) {
        let Some(l) = &self.loading else { return };
        let outcome = match l.done.try_recv() {
            Ok(r) => Some(r.map_err(CommitError::from)),
            Err(std::sync::mpsc::TryRecvError::Empty) if Instant::now() < l.deadline => None,
            Err(_) => Some(Err(CommitError::Timeout(l.timeout_s))),
        };
        let Some(outcome) = outcome else { return };
        let Some(l) = self.loading.take() else { return };
        let committed = outcome.and_then(|profile| self.commit(l.change, profile));
        self.reply(l.request, l.results, committed);
    }

    /// Answer a set: its per-parameter results, all made failures if the change as a whole was
    /// refused (nothing changed then).
    fn reply(&mut self, request: SetRequest, mut results: Vec<SetParametersResult>, outcome: Result<(), CommitError>) {
        let refused = |reason: &str| SetParametersResult { successful: false, reason: reason.to_string() };
        match request {
            SetRequest::Each(id, params) => {
                if results.len() != params.len() {
                    results = params.iter().map(|_| SetParametersResult { successful: true, reason: String::new() }).collect();
                }
                if let Err(e) = outcome {
                    let reason = e.to_string();
                    results = results.iter().map(|_| refused(&reason)).collect();
                }
                self.log_refusals(&results);
                if !fits(&SetParametersResponse { results: results.clone() }) {
                    // Each result keeps whether it succeeded; its reason is cut to a share of the limit.
                    let share = MAX_REPLY_BYTES / (2 * results.len().max(1));
                    for r in &mut results {
                        r.reason = shortened(&r.reason, share);
                    }
                }
                let sent = self.set.send_response(id, SetParametersResponse { results });
                self.tally.sent(&sent);
            }
            SetRequest::Atomic(id, _) => {
                let result = match outcome {
                    Ok(()) => SetParametersResult { successful: true, reason: String::new() },
                    Err(e) => refused(&e.to_string()),
                };
                self.log_refusals(std::slice::from_ref(&result));
                let sent = self.set_atomic.send_response(id, SetParametersAtomicallyResponse { result });
                self.tally.sent(&sent);
            }
        }
    }

    fn serve(&mut self) {
        while let Ok(Some((id, req))) = self.describe.receive_request() {
            answer_lost(&self.describe, &mut self.tally, &id, Default::default);
            let descriptors = if self.small(req.names.len(), "describe_parameters") { req.names.iter().map(|n| parameters::describe(n)).collect() } else { Vec::new() };
            let reply = self.fitting("describe_parameters", DescribeParametersResponse { descriptors }, Default::default());
            let sent = self.describe.send_response(id, reply);
            self.tally.sent(&sent);
        }
        while let Ok(Some((id, req))) = self.get_types.receive_request() {
            answer_lost(&self.get_types, &mut self.tally, &id, Default::default);
            let types = if self.small(req.names.len(), "get_parameter_types") { req.names.iter().map(|n| parameters::get_type(n)).collect() } else { Vec::new() };
            let sent = self.get_types.send_response(id, GetParameterTypesResponse { types });
            self.tally.sent(&sent);
        }
        while let Ok(Some((id, req))) = self.get.receive_request() {
            answer_lost(&self.get, &mut self.tally, &id, Default::default);
            let values = if self.small(req.names.len(), "get_parameters") { req.names.iter().map(|n| parameters::get(&self.settings, n)).collect() } else { Vec::new() };
            let reply = self.fitting("get_parameters", GetParametersResponse { values }, Default::default());
            let sent = self.get.send_response(id, reply);
            self.tally.sent(&sent);
        }
        while let Ok(Some((id, req))) = self.list.receive_request() {
            answer_lost(&self.list, &mut self.tally, &id, Default::default);
            let result = if self.small(req.prefixes.len(), "list_parameters") { parameters::list(&req.prefixes, req.depth) } else { Default::default() };
            let sent = self.list.send_response(id, ListParametersResponse { result });
            self.tally.sent(&sent);
        }
        // Sets in arrival order; they wait while a road file loads. The readers are emptied
        // into the queue again before each set is worked out: the reader keeps only a few dozen
        // requests (see `REQUEST_DEPTH`), and a burst that arrived while the first part of it
        // was being answered pushed requests out unread (14 to 210 of a burst of 1000 lost).
        self.take_sets();
        self.poll_loading();
        while self.loading.is_none() {
            let Some((r, bytes)) = self.queued.pop_front() else { break };
            self.queued_bytes -= bytes;
            self.start_set(r);
            self.take_sets();
        }
    }

    /// Queue every set request the two readers hold.
    fn take_sets(&mut self) {
        let lost = || SetParametersResult { successful: false, reason: CommitError::Lost.to_string() };
        while let Ok(Some((id, req))) = self.set.receive_request() {
            answer_lost(&self.set, &mut self.tally, &id, || SetParametersResponse { results: vec![lost()] });
            self.queue_set(SetRequest::Each(id, req.parameters));
        }
        while let Ok(Some((id, req))) = self.set_atomic.receive_request() {
            answer_lost(&self.set_atomic, &mut self.tally, &id, || SetParametersAtomicallyResponse { result: lost() });
            self.queue_set(SetRequest::Atomic(id, req.parameters));
        }
    }

    fn queue_set(&mut self, r: SetRequest) {
        let params = match &r {
            SetRequest::Each(_, p) | SetRequest::Atomic(_, p) => p,
        };
        let bytes = crate::interface::cdr::encode(params).map_or(usize::MAX, |b| b.len());
        if self.queued.len() >= MAX_QUEUED_SETS || bytes > MAX_QUEUED_BYTES - self.queued_bytes {
            self.reply(r, Vec::new(), Err(CommitError::Busy));
        } else {
            self.queued_bytes += bytes;
            self.queued.push_back((r, bytes));
        }
    }

    /// A request small enough to answer; a larger one is answered empty and logged.
    fn small(&self, names: usize, service: &str) -> bool {
        if names > MAX_NAMES {
            self.say(Level::Warn, format!("{service} with {names} names refused (at most {MAX_NAMES}): answered empty"));
        }
        names <= MAX_NAMES
    }

    /// `reply` if it is small enough to be delivered, else `empty` (logged).
    fn fitting<T: serde::Serialize>(&self, service: &str, reply: T, empty: T) -> T {
        if fits(&reply) {
            return reply;
        }
        self.say(Level::Warn, format!("{service}: the reply would exceed {MAX_REPLY_BYTES} bytes: answered empty"));
        empty
    }

    fn log_refusals(&self, results: &[SetParametersResult]) {
        for r in results.iter().filter(|r| !r.successful) {
            self.say(Level::Warn, format!("parameter set refused: {}", r.reason));
        }
    }

    /// Serve until `stop` is set.
    pub fn run(mut self, stop: Arc<AtomicBool>) {
        let mut poll = match Poll::new() {
            Ok(p) => p,
            Err(e) => {
                self.say(Level::Error, format!("parameter services: {e}"));
                return;
            }
        };
        let reg = poll.registry();
        let _ = reg.register(&mut self.describe, Token(0), Interest::READABLE);
        let _ = reg.register(&mut self.get_types, Token(1), Interest::READABLE);
        let _ = reg.register(&mut self.get, Token(2), Interest::READABLE);
        let _ = reg.register(&mut self.list, Token(3), Interest::READABLE);
        let _ = reg.register(&mut self.set, Token(4), Interest::READABLE);
        let _ = reg.register(&mut self.set_atomic, Token(5), Interest::READABLE);
        let mut events = Events::with_capacity(16);
        while !stop.load(Ordering::Relaxed) {
            // While a road file loads, look for its end often.
            let wait = if self.loading.is_some() { 10 } else { 100 };
            let _ = poll.poll(&mut events, Some(Duration::from_millis(wait)));
            // Edge-triggered: answer everything that is queued on any wake-up.
            self.serve();
            let (told, at) = self.lost_told;
            if self.tally.lost > told && (told == 0 || at.elapsed() >= Duration::from_secs(10)) {
                self.lost_told = (self.tally.lost, Instant::now());
                self.say(Level::Warn, format!("parameter services: {} requests in all were lost before they were taken (a burst larger than the reader keeps): refused", self.tally.lost));
            }
        }
        self.say(Level::Info, self.tally.describe());
    }
}

/// Answer the requests of `id`'s client that were lost before it (see `Tally`) with `refusal`
/// (a set: refused with `CommitError::Lost`; the others: answered empty).
fn answer_lost<Req: Message + 'static, Resp: Message + 'static>(server: &Service<Req, Resp>, tally: &mut Tally, id: &SetId, refusal: impl Fn() -> Resp) {
    for lost in tally.took(id) {
        let sent = server.send_response(lost, refusal());
        tally.sent(&sent);
    }
}

/// Whether a reply is small enough to be delivered.
fn fits<T: serde::Serialize>(reply: &T) -> bool {
    crate::interface::cdr::encode(reply).map_or(false, |b| b.len() <= MAX_REPLY_BYTES)
}

/// At most `max` characters of `text`, marked when cut.
fn shortened(text: &str, max: usize) -> String {
    if text.chars().count() <= max {
        return text.to_string();
    }
    let mut s: String = text.chars().take(max.saturating_sub(3)).collect();
    s.push_str("...");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn large_replies_do_not_fit_and_reasons_are_cut_to_their_share() {
        let describe = |n: usize| DescribeParametersResponse { descriptors: vec![parameters::describe("road.gq_n0"); n] };
        // The size of one descriptor, encoded, times the count: one fits, 256 do not.
        let one = crate::interface::cdr::encode(&describe(1)).unwrap().len();
        assert!(one < MAX_REPLY_BYTES && 256 * one > MAX_REPLY_BYTES, "{one}");
        assert!(fits(&describe(1)) && !fits(&describe(256)));
        assert_eq!(shortened("abcdef", 6), "abcdef");
        assert_eq!(shortened("abcdefg", 6), "abc...");
        assert_eq!(shortened("é".repeat(10).as_str(), 5).chars().count(), 5);
    }
}
