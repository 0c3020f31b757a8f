//! Commands a running loop takes between its steps, on the channel its parameter changes come
//! on: pause and resume (also the lifecycle's deactivate and activate), a step of whole control
//! periods with given or held forces (gym style), and a reset to t = 0. Each carries a
//! [`Reply`], answered on the loop's thread when it is done, or refused with the reason.

use super::io::Retune;
use super::{publish_index, window_len, Level, PlantLoop, Transport};
use crate::config::{sync::steps_per_period, Affects, RoadSource};
use crate::interface::control::ResetEvent;
use crate::interface::samples::state_msg;
use crate::interface::{types, ActuatorForce, Header, State};
use crate::metrics::WindowRms;
use crate::physics::{HalfCarState, Ix};
use std::sync::mpsc::{channel, Receiver};

/// Most periods one `~/step` may ask for (a call must end; ask again for more).
pub const MAX_STEP_PERIODS: u32 = 1_000_000;

const INACTIVE: &str = "the node is inactive (lifecycle): activate it first (~/change_state activate)";

/// What the loop is asked to do between steps.
pub enum Command {
    /// A change of parameters (from the parameter services).
    Retune(Retune),
    /// Stop advancing. `lifecycle`: the managed node's deactivate, which also publishes
    /// nothing (not even /diagnostics) until activated.
    Pause { lifecycle: bool, reply: Reply },
    /// Advance again. `lifecycle`: the managed node's activate (the only way out of inactive).
    Resume { lifecycle: bool, reply: Reply },
    /// Advance a paused plant by `periods` control periods of `sync.period_s`.
    Step { periods: u32, forces: Forces, reply: Reply },
    /// Back to t = 0 on the same road, from rest or from `state`.
    Reset { state: Option<HalfCarState>, reply: Reply },
    /// Check the parameters as they are now (the managed node's configure).
    Validate { reply: Reply },
}

impl From<Retune> for Command {
    fn from(r: Retune) -> Command {
        Command::Retune(r)
    }
}

/// A command done: what happened, and the State it left the plant in.
#[derive(Clone, Debug, PartialEq)]
pub struct Done {
    pub message: String,
    pub state: State,
}

/// The answer to a command: done, or refused with the reason (nothing changed).
pub type Answer = Result<Done, String>;

/// Where the answer to a command goes: called once, on the loop's thread (it must not block).
pub struct Reply(Box<dyn FnOnce(Answer) + Send>);

impl Reply {
    pub fn new(f: impl FnOnce(Answer) + Send + 'static) -> Reply {
        Reply(Box::new(f))
    }

    /// A reply whose answer is read from the returned channel.
    pub fn channel() -> (Reply, Receiver<Answer>) {
        let (tx, rx) = channel();
        (Reply::new(move |a| drop(tx.send(a))), rx)
    }

    fn send(self, a: Answer) {
        (self.0)(a)
    }
}

/// Whether the loop advances.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RunState {
    Running,
    /// Paused (`~/pause`): no steps; commands, inputs and /diagnostics go on.
    Paused,
    /// The managed node's inactive state: paused and publishing nothing.
    Inactive,
}

/// The forces of a step, per period.
#[derive(Clone, Debug, PartialEq)]
pub enum Forces {
    /// The force the plant holds now, for every period.
    Held,
    /// One force for every period.
    All([f64; 2]),
    /// One force per period.
    Each(Vec<[f64; 2]>),
}

impl Forces {
    /// The forces of a `Step` request's lists, or why they cannot be used.
    pub fn from_lists(periods: u32, front: &[f64], rear: &[f64]) -> Result<Forces, String> {
        if front.len() != rear.len() {
            return Err(format!("front_force has {} entries and rear_force {}: give both the same number", front.len(), rear.len()));
        }
        for (name, list) in [("front_force", front), ("rear_force", rear)] {
            if let Some((i, x)) = list.iter().enumerate().find(|(_, x)| !x.is_finite()) {
                return Err(format!("{name}[{i}] = {x} is not a finite force (N)"));
            }
        }
        match front.len() {
            0 => Ok(Forces::Held),
            1 => Ok(Forces::All([front[0], rear[0]])),
            n if n == periods as usize => Ok(Forces::Each(front.iter().zip(rear).map(|(f, r)| [*f, *r]).collect())),
            n => Err(format!(
                "front_force and rear_force have {n} entries for {periods} periods: give one per period, one for all periods, or none to keep the force the plant holds"
            )),
        }
    }

    fn at(&self, k: usize) -> Option<[f64; 2]> {
        match self {
            Forces::Held => None,
            Forces::All(f) => Some(*f),
            Forces::Each(v) => v.get(k).copied(),
        }
    }
}

/// Why a state cannot be reset to, if it cannot.
fn check_state(x: &HalfCarState, has_node: bool) -> Result<(), String> {
    if let Some((i, v)) = x.iter().enumerate().find(|(_, v)| !v.is_finite()) {
        return Err(format!("state coordinate {i} = {v} is not finite"));
    }
    if !super::faults::plausible(x) {
        return Err(format!(
            "the state is outside the physical range ({}; positions at most {} m, velocities {} m/s)",
            super::faults::describe(x),
            super::faults::MAX_POSITION,
            super::faults::MAX_VELOCITY
        ));
    }
    if !has_node && [Ix::ZBF, Ix::ZBR, Ix::VBF, Ix::VBR].iter().any(|i| x[*i] != 0.0) {
        return Err("absorber 'original' has no absorber nodes: front_node_z, rear_node_z, front_node_vz and rear_node_vz must be 0".into());
    }
    Ok(())
}

impl<T: Transport> PlantLoop<T> {
    pub fn run_state(&self) -> RunState {
        self.run_state
    }

    /// Start (or go on) in `state`: a managed node's loop starts inactive.
    pub fn set_run_state(&mut self, state: RunState) {
        self.run_state = state;
    }

    /// Act on a command; true when the pace must start afresh (resumed, reset, or a change
    /// of rate or real-time factor).
    pub(super) fn command(&mut self, c: Command) -> bool {
        match c {
            Command::Retune(r) => {
                let repace = r.change.affects.intersects(Affects::PACE);
                self.apply(r);
                repace
            }
            Command::Pause { lifecycle, reply } => {
                reply.send(self.pause(lifecycle));
                false
            }
            Command::Resume { lifecycle, reply } => {
                let answer = self.resume(lifecycle);
                let resumed = answer.is_ok();
                reply.send(answer);
                resumed
            }
            Command::Step { periods, forces, reply } => {
                reply.send(self.step_periods(periods, &forces));
                false
            }
            Command::Validate { reply } => {
                let answer = match self.settings.validate() {
                    Ok(()) => self.done("the parameters are valid".into()),
                    Err(e) => Err(format!("invalid parameters: {e}")),
                };
                reply.send(answer);
                false
            }
            Command::Reset { state, reply } => {
                let answer = self.reset(state);
                let done = answer.is_ok();
                reply.send(answer);
                done
            }
        }
    }

    /// `/diagnostics` key-values of the run state (and lockstep), and a warning if stalled.
    pub(super) fn control_report(&self) -> (Vec<(&'static str, String)>, Option<String>) {
        let state = match self.run_state {
            RunState::Running => "running",
            RunState::Paused => "paused",
            RunState::Inactive => "inactive",
        };
        let mut values = vec![("run_state", state.to_string()), ("resets", self.resets.to_string())];
        let mut warning = None;
        if let Some(g) = &self.gate {
            let (v, w) = g.report();
            values.extend(v);
            warning = w;
        }
        (values, warning)
    }

    /// The State of now, as `~/state` carries it.
    pub(super) fn state_now(&self) -> State {
        let s = self.sim.sample();
        state_msg(&s, self.settings.params.kind, Header { stamp: self.stamp(s.t), frame_id: self.frame_id.clone() })
    }

    fn done(&self, message: String) -> Answer {
        Ok(Done { message, state: self.state_now() })
    }

    fn pause(&mut self, lifecycle: bool) -> Answer {
        let t = self.sim.time();
        match (self.run_state, lifecycle) {
            (RunState::Inactive, false) => return Err(INACTIVE.into()),
            (RunState::Paused, false) => return self.done(format!("already paused at t = {t:.6} s")),
            _ => {}
        }
        self.run_state = if lifecycle { RunState::Inactive } else { RunState::Paused };
        self.say(Level::Info, format!("{} at t = {t:.6} s", if lifecycle { "inactive (lifecycle): paused, publishing nothing" } else { "paused" }));
        self.done(format!("paused at t = {t:.6} s"))
    }

    fn resume(&mut self, lifecycle: bool) -> Answer {
        let t = self.sim.time();
        match (self.run_state, lifecycle) {
            (RunState::Inactive, false) => return Err(INACTIVE.into()),
            (RunState::Running, _) => return self.done(format!("already running at t = {t:.6} s")),
            _ => {}
        }
        self.run_state = RunState::Running;
        if let Some(g) = &mut self.gate {
            // The wait for the inputs of the State sent before the pause starts again now, with
            // that State sent again: a controller that let it pass while the plant was paused
            // (or missed it) answers at once instead of after sync.timeout_s.
            g.restart_wait();
            if g.waiting_for_answer() {
                self.resend_state();
            }
        }
        self.say(Level::Info, format!("running again from t = {t:.6} s"));
        self.done(format!("running from t = {t:.6} s"))
    }

    /// Hold force `f` (saturated to `actuator.max_force`, counted) over the next steps.
    pub(super) fn hold(&mut self, f: [f64; 2]) {
        self.accept_actuator(&ActuatorForce { header: Header::default(), front: f[0], rear: f[1] });
        self.sim.set_actuator(self.actuator);
    }

    fn step_periods(&mut self, periods: u32, forces: &Forces) -> Answer {
        match self.run_state {
            RunState::Running => return Err("the plant is running: call ~/pause first (~/step advances a paused plant)".into()),
            RunState::Inactive => return Err(INACTIVE.into()),
            RunState::Paused => {}
        }
        if !self.settings.sim_time {
            return Err("~/step needs sim time: on the wall clock (use_sim_time false) simulated time follows the wall clock".into());
        }
        if periods > MAX_STEP_PERIODS {
            return Err(format!("periods = {periods}: at most {MAX_STEP_PERIODS} per call"));
        }
        let (period, rate) = (self.settings.sync.period_s, self.settings.rate_hz);
        let Some(n) = steps_per_period(period, rate) else {
            return Err(format!("sync.period_s = {period} s is not a whole number of integration steps of 1/rate_hz = {} s", 1.0 / rate));
        };
        if periods > 0 && self.gate.as_ref().is_some_and(|g| g.awaited().is_none()) {
            // The State the first period starts from goes out first, as in a lockstep run.
            self.lockstep_publish();
        }
        let mut done = 0;
        for k in 0..periods as usize {
            if self.stop_time_reached() {
                break;
            }
            let f = forces.at(k).unwrap_or(self.actuator);
            self.hold(f);
            self.integrate_period(n);
            if self.gate.is_some() {
                self.lockstep_publish();
            }
            done += 1;
        }
        let why = if done < periods { " (stop_after_s reached)" } else { "" };
        self.done(format!("advanced {done} periods of {period} s to t = {:.6} s{why}", self.sim.time()))
    }

    fn reset(&mut self, state: Option<HalfCarState>) -> Answer {
        if let Some(x) = &state {
            check_state(x, self.settings.params.kind.has_node())?;
        }
        let sim = super::road::initial_simulation(&self.settings, self.road_samples.clone()).map_err(|e| format!("cannot rebuild the road: {e}"))?;
        let previous_time = self.sim.time();
        self.flush_road_input();
        self.sim = sim;
        if let Some(x) = state {
            self.sim.set_state(x);
        }
        self.window = WindowRms::new(window_len(&self.settings));
        // The ride figures too (their filters and windows): a reset is a new run.
        self.ride = super::ride_window(&self.settings);
        self.last_publish_index = publish_index(&self.settings, 0.0);
        self.actuator = [0.0; 2];
        self.actuator_time = None;
        self.topic_road_fresh = self.settings.road.source == RoadSource::Topic;
        self.consecutive_faults = 0;
        self.standard.restart();
        self.resets += 1;
        if !self.settings.sim_time {
            // Simulated time 0 is now (the run loop re-follows the system clock from here).
            self.time_base_ns = crate::clock::wall_ns();
        }
        let ev = ResetEvent {
            header: Header { stamp: self.stamp(0.0), frame_id: String::new() },
            previous_time,
            count: self.resets,
            from_rest: state.is_none(),
        };
        self.tap(|n| &n.reset_event, types::RESET_EVENT, Some(&ev.header.stamp), &ev);
        let s = self.sim.sample();
        self.note_road_input(s.t, s.inputs.road);
        self.share_clock();
        if let Some(g) = &mut self.gate {
            g.reset();
        }
        if self.gate.is_some() && self.run_state != RunState::Inactive {
            // A lockstep run starts again with the State at t = 0.
            self.lockstep_publish();
        }
        let from = if state.is_some() { "the given state" } else { "rest" };
        self.say(Level::Info, format!("reset to t = 0 from {from} (was t = {previous_time:.6} s; reset {})", self.resets));
        self.done(format!("reset to t = 0 from {from} (was t = {previous_time:.6} s)"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_force_lists_are_checked_with_the_reason() {
        assert_eq!(Forces::from_lists(3, &[], &[]), Ok(Forces::Held));
        assert_eq!(Forces::from_lists(3, &[1.0], &[2.0]), Ok(Forces::All([1.0, 2.0])));
        assert_eq!(Forces::from_lists(2, &[1.0, 3.0], &[2.0, 4.0]), Ok(Forces::Each(vec![[1.0, 2.0], [3.0, 4.0]])));
        let e = Forces::from_lists(3, &[1.0, 2.0], &[1.0, 2.0]).unwrap_err();
        assert!(e.contains("2 entries for 3 periods"), "{e}");
        let e = Forces::from_lists(1, &[1.0], &[]).unwrap_err();
        assert!(e.contains("the same number"), "{e}");
        let e = Forces::from_lists(1, &[1.0], &[f64::NAN]).unwrap_err();
        assert!(e.contains("rear_force[0] = NaN"), "{e}");
    }

    #[test]
    fn reset_states_are_checked() {
        let mut x = [0.0; crate::physics::N_STATES];
        assert!(check_state(&x, true).is_ok());
        x[Ix::VBF] = 0.1;
        assert!(check_state(&x, true).is_ok());
        assert!(check_state(&x, false).unwrap_err().contains("no absorber nodes"));
        x[0] = f64::INFINITY;
        assert!(check_state(&x, true).unwrap_err().contains("not finite"));
        x[0] = 1e5;
        assert!(check_state(&x, true).unwrap_err().contains("physical range"));
    }
}
