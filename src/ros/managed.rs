//! The managed (lifecycle) node of `lifecycle` true: the `lifecycle_msgs` services
//! `~/change_state`, `~/get_state`, `~/get_available_states`, `~/get_available_transitions`,
//! `~/get_transition_graph` and the `~/transition_event` topic, over the state machine of
//! `interface::lifecycle`. What the transitions do:
//! - configure: the parameters as they are then are validated (by the loop) and the recorder
//!   (`record.enabled`) is opened; the node is then inactive (publishers exist, nothing is
//!   published, the loop paused);
//! - activate / deactivate: the loop runs / pauses (its state is kept);
//! - cleanup: the recording is finished and the plant goes back to t = 0 (unconfigured);
//! - shutdown (from any primary state): the recording is finished, the loop stays inactive
//!   (finalized; the process ends on SIGINT/SIGTERM as ever).
//!
//! One transition at a time: while one is in its transition state no other can be asked for.

use super::loop_handle::{LoopHandle, Pending, DEPTH};
use super::graph::Matches;
use super::service::Service;
use super::NodeError;
use crate::interface::lifecycle::{self as lc, Edge, Outcome, StateId};
use crate::interface::{Tap, Tapped, TopicNames};
use crate::plant_loop::{Command, Level, LogLine};
use crate::recorder::{self, Finished, Recorder, RecorderOptions, RecorderTap};
use ros2_client::dds::rustdds::mio1::{Interest, Poll, Token};
use ros2_client::service::RmwRequestId;
use ros2_client::{MessageTypeName, Node, Publisher};
use ros2_interfaces_jazzy_serde::lifecycle_msgs::msg::TransitionEvent;
use ros2_interfaces_jazzy_serde::lifecycle_msgs::srv::*;
use std::sync::mpsc::Sender;
use std::sync::{Arc, Mutex};

/// The recorder's place in the loop while the node is managed: empty until configure opens a
/// recording, emptied when cleanup or shutdown finishes it.
#[derive(Clone, Default)]
pub struct RecorderSlot(Arc<Mutex<Slot>>);

#[derive(Default)]
struct Slot {
    tap: Option<RecorderTap>,
    /// What the loop last asked for (applied to the tap of the next recording too).
    lossless: Option<bool>,
}

impl RecorderSlot {
    fn with<R>(&self, f: impl FnOnce(&mut Slot) -> R) -> R {
        f(&mut self.0.lock().unwrap_or_else(|e| e.into_inner()))
    }
}

impl Tap for RecorderSlot {
    fn offer(&mut self, m: Tapped) {
        self.with(|s| {
            if let Some(t) = &mut s.tap {
                t.offer(m)
            }
        })
    }
    fn dropped(&self) -> u64 {
        self.with(|s| s.tap.as_ref().map_or(0, |t| t.dropped()))
    }
    fn error(&self) -> Option<String> {
        self.with(|s| s.tap.as_ref().and_then(|t| t.error()))
    }
    fn set_lossless(&mut self, lossless: bool) {
        self.with(|s| {
            s.lossless = Some(lossless);
            if let Some(t) = &mut s.tap {
                t.set_lossless(lossless);
            }
        })
    }
}

/// How configure opens a recording (`None`: `record.enabled` false, or the embedder's own tap).
pub struct RecordingPlan {
    pub slot: RecorderSlot,
    pub path: String,
    pub split: recorder::Split,
    pub fqn: String,
    pub names: TopicNames,
}

/// A transition whose work waits for the loop.
struct InProgress {
    id: RmwRequestId,
    pending: Pending,
}

pub struct Managed {
    change: Service<ChangeStateRequest, ChangeStateResponse>,
    get_state: Service<GetStateRequest, GetStateResponse>,
    states: Service<GetAvailableStatesRequest, GetAvailableStatesResponse>,
    transitions: Service<GetAvailableTransitionsRequest, GetAvailableTransitionsResponse>,
    /// Of type `GetAvailableTransitions`, as in rcl_lifecycle (there is no GetTransitionGraph).
    graph: Service<GetAvailableTransitionsRequest, GetAvailableTransitionsResponse>,
    events: Publisher<TransitionEvent>,
    state: StateId,
    in_progress: Option<InProgress>,
    plan: Option<RecordingPlan>,
    open: Option<Arc<Recorder>>,
    log: Sender<LogLine>,
}

impl Managed {
    pub fn new(node: &mut Node, matches: &Matches, fqn: &str, plan: Option<RecordingPlan>, log: Sender<LogLine>) -> Result<Managed, NodeError> {
        let name = format!("{fqn}/transition_event");
        let t = node
            .create_topic(&super::dds_io::name(&name)?, MessageTypeName::new("lifecycle_msgs", "TransitionEvent"), &super::dds_io::default_qos())
            .map_err(|e| NodeError::Dds(format!("topic {name}: {e:?}")))?;
        let events = node
            .create_publisher(&t, Some(super::dds_io::default_qos()))
            .map_err(|e| NodeError::Dds(format!("cannot create publisher: {e:?}")))?;
        let srv = |name: &str| format!("{fqn}/{name}");
        Ok(Managed {
            change: Service::new(node, matches, &srv("change_state"), "lifecycle_msgs", "ChangeState", DEPTH, DEPTH)?,
            get_state: Service::new(node, matches, &srv("get_state"), "lifecycle_msgs", "GetState", DEPTH, DEPTH)?,
            states: Service::new(node, matches, &srv("get_available_states"), "lifecycle_msgs", "GetAvailableStates", DEPTH, DEPTH)?,
            transitions: Service::new(node, matches, &srv("get_available_transitions"), "lifecycle_msgs", "GetAvailableTransitions", DEPTH, DEPTH)?,
            graph: Service::new(node, matches, &srv("get_transition_graph"), "lifecycle_msgs", "GetAvailableTransitions", DEPTH, DEPTH)?,
            events,
            state: lc::UNCONFIGURED,
            in_progress: None,
            plan,
            open: None,
            log,
        })
    }

    pub fn register(&mut self, poll: &Poll, first: usize) {
        let reg = poll.registry();
        let _ = reg.register(&mut self.change, Token(first), Interest::READABLE);
        let _ = reg.register(&mut self.get_state, Token(first + 1), Interest::READABLE);
        let _ = reg.register(&mut self.states, Token(first + 2), Interest::READABLE);
        let _ = reg.register(&mut self.transitions, Token(first + 3), Interest::READABLE);
        let _ = reg.register(&mut self.graph, Token(first + 4), Interest::READABLE);
    }

    /// A transition waits for the loop.
    pub fn busy(&self) -> bool {
        self.in_progress.is_some()
    }

    fn say(&self, level: Level, text: String) {
        let _ = self.log.send(LogLine { level, text });
    }

    pub fn serve(&mut self, handle: &LoopHandle) {
        while let Ok(Some((id, _))) = self.get_state.receive_request() {
            let _ = self.get_state.send_response(id, GetStateResponse { current_state: lc::state_msg(self.state) });
        }
        while let Ok(Some((id, _))) = self.states.receive_request() {
            let _ = self.states.send_response(id, GetAvailableStatesResponse { available_states: lc::states() });
        }
        while let Ok(Some((id, _))) = self.transitions.receive_request() {
            let _ = self.transitions.send_response(id, GetAvailableTransitionsResponse { available_transitions: lc::available(self.state) });
        }
        while let Ok(Some((id, _))) = self.graph.receive_request() {
            let _ = self.graph.send_response(id, GetAvailableTransitionsResponse { available_transitions: lc::graph() });
        }
        if let Some(p) = &self.in_progress {
            if let Some(answer) = p.pending.poll() {
                let id = self.in_progress.take().map(|p| p.id);
                let outcome = match answer {
                    Ok(_) => self.after_loop(),
                    Err(why) => {
                        self.say(Level::Warn, format!("lifecycle: {} failed: {why}", lc::label_of(self.state)));
                        Outcome::Failure
                    }
                };
                if let Some(id) = id {
                    self.complete(id, outcome, handle);
                }
            }
        }
        // One at a time: requests that come during a transition wait their turn in the reader.
        while self.in_progress.is_none() {
            let Ok(Some((id, req))) = self.change.receive_request() else { break };
            match lc::requested(self.state, req.transition.id, &req.transition.label) {
                Some(edge) => self.start(id, edge, handle),
                None => {
                    let t = &req.transition;
                    self.say(
                        Level::Warn,
                        format!(
                            "lifecycle: no transition {} (id {}) from {}: available are {}",
                            t.label,
                            t.id,
                            lc::label_of(self.state),
                            lc::available(self.state).iter().map(|d| d.transition.label.clone()).collect::<Vec<_>>().join(", ")
                        ),
                    );
                    let _ = self.change.send_response(id, ChangeStateResponse { success: false });
                }
            }
        }
    }

    fn publish(&self, e: &Edge) {
        let _ = self.events.publish(lc::event(e, crate::clock::wall_ns()));
    }

    /// Enter the transition state of `edge` and start its work.
    fn start(&mut self, id: RmwRequestId, edge: Edge, handle: &LoopHandle) {
        self.publish(&edge);
        self.state = edge.goal;
        let sent = match edge.goal {
            lc::CONFIGURING => handle.send(|reply| Command::Validate { reply }),
            lc::ACTIVATING => handle.send(|reply| Command::Resume { lifecycle: true, reply }),
            lc::DEACTIVATING => handle.send(|reply| Command::Pause { lifecycle: true, reply }),
            lc::CLEANING_UP => {
                self.finish_recording();
                handle.send(|reply| Command::Reset { state: None, reply })
            }
            _ => {
                self.finish_recording();
                handle.send(|reply| Command::Pause { lifecycle: true, reply })
            }
        };
        match sent {
            Ok(pending) => self.in_progress = Some(InProgress { id, pending }),
            Err(why) => {
                self.say(Level::Error, format!("lifecycle: {}: {why}", lc::label_of(self.state)));
                self.complete(id, Outcome::Error, handle);
            }
        }
    }

    /// The loop did its part of the transition in progress: the node's part now.
    fn after_loop(&mut self) -> Outcome {
        if self.state != lc::CONFIGURING {
            return Outcome::Success;
        }
        match self.open_recording() {
            Ok(()) => Outcome::Success,
            Err(why) => {
                self.say(Level::Error, format!("lifecycle: configure failed: {why}"));
                Outcome::Failure
            }
        }
    }

    /// Leave the transition state by the edge of `outcome`, and answer the caller.
    fn complete(&mut self, id: RmwRequestId, outcome: Outcome, handle: &LoopHandle) {
        let from = self.state;
        if let Some(e) = lc::completion(from, outcome) {
            self.publish(&e);
            self.state = e.goal;
        }
        if self.state == lc::ERROR_PROCESSING {
            // The error handling: recording finished, plant inactive; back to unconfigured.
            self.finish_recording();
            let _ = handle.send(|reply| Command::Pause { lifecycle: true, reply });
            if let Some(e) = lc::completion(lc::ERROR_PROCESSING, Outcome::Success) {
                self.publish(&e);
                self.state = e.goal;
            }
        }
        self.say(Level::Info, format!("lifecycle: {} -> {}", lc::label_of(from), lc::label_of(self.state)));
        let _ = self.change.send_response(id, ChangeStateResponse { success: outcome == Outcome::Success });
    }

    fn open_recording(&mut self) -> Result<(), String> {
        let Some(plan) = &self.plan else { return Ok(()) };
        if self.open.is_some() {
            return Ok(());
        }
        let opts = RecorderOptions::for_node(&plan.path, &plan.fqn, plan.split);
        let rec = recorder::record_topics(opts, &plan.names).map_err(|e| e.to_string())?;
        plan.slot.with(|s| {
            let mut tap = RecorderTap::new(Arc::clone(&rec));
            if let Some(l) = s.lossless {
                tap.set_lossless(l);
            }
            s.tap = Some(tap);
        });
        self.say(Level::Info, format!("recording to {}", rec.path().display()));
        self.open = Some(rec);
        Ok(())
    }

    /// Take the recording out of the loop and close it (the summary said in the log).
    fn finish_recording(&mut self) {
        if let Some(line) = self.take_recording().map(|r| finished_line(recorder::finish(r))) {
            let _ = self.log.send(line);
        }
    }

    fn take_recording(&mut self) -> Option<Arc<Recorder>> {
        if let Some(plan) = &self.plan {
            plan.slot.with(|s| s.tap = None);
        }
        self.open.take()
    }

    /// The recording still open when the node ends.
    pub fn into_recording(mut self) -> Option<Arc<Recorder>> {
        self.take_recording()
    }
}

/// What the log says of a recording closed.
pub fn finished_line(f: Finished) -> LogLine {
    match f {
        Finished::Closed(totals) => match &totals.status.error {
            None => LogLine {
                level: Level::Info,
                text: format!(
                    "recorded {}{}: {} messages, {} dropped (queue full)",
                    totals.status.path.display(),
                    match totals.status.parts {
                        1 => String::new(),
                        n => format!(" (the last of {n} parts)"),
                    },
                    totals.status.written,
                    totals.status.dropped_full
                ),
            },
            Some(e) => LogLine { level: Level::Error, text: format!("recording {} failed: {e}", totals.status.path.display()) },
        },
        Finished::Shared { path } => {
            LogLine { level: Level::Warn, text: format!("recording {} is closed by its last user", path.display()) }
        }
    }
}
