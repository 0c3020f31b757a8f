//! The services that drive the loop from outside, on their own thread: `~/step` and `~/reset`
//! (`half_car_msgs/srv`), `~/pause` and `~/resume` (`std_srvs/srv/Trigger`), and with
//! `lifecycle` the managed-node services ([`super::managed`]). A request is checked here (what
//! can be judged without the plant), sent to the loop as a [`Command`], and answered when the
//! loop's [`Answer`] comes back: done with the State it left, or refused with the reason.
//! Calls are answered in any order they finish; none waits for another.

use super::loop_handle::{LoopHandle, Pending, DEPTH};
use super::managed::Managed;
use super::graph::Matches;
use super::service::Service;
use super::NodeError;
use crate::interface::control::{ResetRequest, ResetResponse, StepRequest, StepResponse};
use crate::interface::samples::state_of;
use crate::plant_loop::{Answer, Command, Forces};
use crate::recorder::Recorder;
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::service::RmwRequestId;
use ros2_client::{Message, Node};
use ros2_interfaces_jazzy_serde::std_srvs::srv::{TriggerRequest, TriggerResponse};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

impl Message for StepRequest {}
impl Message for StepResponse {}
impl Message for ResetRequest {}
impl Message for ResetResponse {}

/// Which call a pending answer goes to.
enum Call {
    Step(RmwRequestId),
    Reset(RmwRequestId),
    Pause(RmwRequestId),
    Resume(RmwRequestId),
}

/// The four control services, the managed-node services when `lifecycle`, and the calls
/// waiting for the loop.
pub struct ControlServices {
    step: Service<StepRequest, StepResponse>,
    reset: Service<ResetRequest, ResetResponse>,
    pause: Service<TriggerRequest, TriggerResponse>,
    resume: Service<TriggerRequest, TriggerResponse>,
    managed: Option<Managed>,
    handle: LoopHandle,
    waiting: Vec<(Call, Pending)>,
}

/// What a `~/step` request asks for, or why it cannot be done (judged without the plant: the
/// loop refuses what depends on its state, e.g. a running plant).
pub fn step_command(req: &StepRequest) -> Result<(u32, Forces), String> {
    if req.periods == 0 {
        return Err("periods = 0: ask for 1 or more periods (the State of now is on ~/state)".into());
    }
    if req.periods > crate::plant_loop::MAX_STEP_PERIODS {
        return Err(format!("periods = {}: at most {} per call", req.periods, crate::plant_loop::MAX_STEP_PERIODS));
    }
    Forces::from_lists(req.periods, &req.front_force, &req.rear_force).map(|f| (req.periods, f))
}

impl ControlServices {
    pub fn new(node: &mut Node, matches: &Matches, fqn: &str, handle: LoopHandle, managed: Option<Managed>) -> Result<ControlServices, NodeError> {
        Ok(ControlServices {
            step: Service::new(node, matches, &format!("{fqn}/step"), "half_car_msgs", "Step", DEPTH, DEPTH)?,
            reset: Service::new(node, matches, &format!("{fqn}/reset"), "half_car_msgs", "Reset", DEPTH, DEPTH)?,
            pause: Service::new(node, matches, &format!("{fqn}/pause"), "std_srvs", "Trigger", DEPTH, DEPTH)?,
            resume: Service::new(node, matches, &format!("{fqn}/resume"), "std_srvs", "Trigger", DEPTH, DEPTH)?,
            managed,
            handle,
            waiting: Vec::new(),
        })
    }

    fn serve(&mut self) {
        while let Ok(Some((id, req))) = self.step.receive_request() {
            let sent = step_command(&req).and_then(|(periods, forces)| self.handle.send(|reply| Command::Step { periods, forces, reply }));
            self.wait_or_answer(Call::Step(id), sent);
        }
        while let Ok(Some((id, req))) = self.reset.receive_request() {
            let state = req.from_state.then(|| state_of(&req.state).0);
            let sent = self.handle.send(|reply| Command::Reset { state, reply });
            self.wait_or_answer(Call::Reset(id), sent);
        }
        while let Ok(Some((id, _))) = self.pause.receive_request() {
            let sent = self.handle.send(|reply| Command::Pause { lifecycle: false, reply });
            self.wait_or_answer(Call::Pause(id), sent);
        }
        while let Ok(Some((id, _))) = self.resume.receive_request() {
            let sent = self.handle.send(|reply| Command::Resume { lifecycle: false, reply });
            self.wait_or_answer(Call::Resume(id), sent);
        }
        let mut still = Vec::new();
        for (call, p) in std::mem::take(&mut self.waiting) {
            match p.poll() {
                Some(a) => self.answer(call, a),
                None => still.push((call, p)),
            }
        }
        self.waiting = still;
        if let Some(m) = &mut self.managed {
            m.serve(&self.handle);
        }
    }

    fn wait_or_answer(&mut self, call: Call, sent: Result<Pending, String>) {
        match sent {
            Ok(p) => self.waiting.push((call, p)),
            Err(why) => self.answer(call, Err(why)),
        }
    }

    fn answer(&self, call: Call, a: Answer) {
        let (success, message, state) = match a {
            Ok(d) => (true, d.message, d.state),
            Err(why) => (false, why, Default::default()),
        };
        // A client that left cannot be answered: nothing to do about it.
        let _ = match call {
            Call::Step(id) => self.step.send_response(id, StepResponse { success, message, state }),
            Call::Reset(id) => self.reset.send_response(id, ResetResponse { success, message, state }),
            Call::Pause(id) => self.pause.send_response(id, TriggerResponse { success, message }),
            Call::Resume(id) => self.resume.send_response(id, TriggerResponse { success, message }),
        };
    }

    /// Serve until `stop`; returns the recording a managed node still has open (to be finished
    /// by the caller, as the recorder of an unmanaged node).
    pub fn run(mut self, stop: Arc<AtomicBool>) -> Option<Arc<Recorder>> {
        let mut poll = Poll::new().ok();
        if let Some(p) = &mut poll {
            let reg = p.registry();
            let _ = reg.register(&mut self.step, Token(0), Interest::READABLE);
            let _ = reg.register(&mut self.reset, Token(1), Interest::READABLE);
            let _ = reg.register(&mut self.pause, Token(2), Interest::READABLE);
            let _ = reg.register(&mut self.resume, Token(3), Interest::READABLE);
            if let Some(m) = &mut self.managed {
                m.register(p, 10);
            }
        }
        let mut events = Events::with_capacity(16);
        while !stop.load(Ordering::Relaxed) {
            // Answers from the loop come on a channel, not a socket: look often while some wait.
            let busy = !self.waiting.is_empty() || self.managed.as_ref().is_some_and(Managed::busy);
            let wait = Duration::from_millis(if busy { 1 } else { 50 });
            match &mut poll {
                Some(p) => drop(p.poll(&mut events, Some(wait))),
                None => std::thread::sleep(wait),
            }
            // Edge-triggered: answer everything that is queued on any wake-up.
            self.serve();
        }
        self.managed.and_then(Managed::into_recording)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_requests_are_judged_with_the_reason() {
        let r = |periods, front: &[f64], rear: &[f64]| StepRequest { periods, front_force: front.to_vec(), rear_force: rear.to_vec() };
        assert!(step_command(&r(0, &[], &[])).unwrap_err().contains("periods = 0"));
        let too_many = crate::plant_loop::MAX_STEP_PERIODS + 1;
        assert!(step_command(&r(too_many, &[], &[])).unwrap_err().contains("at most"));
        assert!(step_command(&r(3, &[1.0, 2.0], &[1.0, 2.0])).unwrap_err().contains("2 entries for 3 periods"));
        assert_eq!(step_command(&r(3, &[], &[])), Ok((3, Forces::Held)));
        assert_eq!(step_command(&r(2, &[1.0], &[-1.0])), Ok((2, Forces::All([1.0, -1.0]))));
    }
}
