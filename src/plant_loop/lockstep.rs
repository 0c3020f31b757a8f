//! Lockstep co-simulation (`sync.mode` lockstep): the plant runs in sim time in control periods of
//! `sync.period_s` (a whole number of steps). Period k covers [t_k, t_k + T): the loop publishes
//! the State at t_k (stamped t_k) and `/clock`, waits for the inputs of period k (an
//! `ActuatorForce` stamped t_k, and with `road` in `sync.inputs` a road sample stamped t_k or
//! later), integrates the period with that force held, and publishes the State at t_{k+1}.
//!
//! What a period integrates depends only on the messages, never on when they came: a force
//! with another stamp is refused (counted), and road samples stamped after t_k wait here until
//! their period (the road over period k is the samples up to t_k, held). If the inputs do not
//! come within `sync.timeout_s` of wall time the loop says so (log, /diagnostics WARN), sends
//! the State again (a controller that started late, or missed it, gets it) and waits on.

use super::health::Histogram;
use super::refusals::Refusal;
use super::{Level, Pace, PlantLoop, Transport, Wake};
use crate::clock::monotonic_ns;
use crate::config::{sync::steps_per_period, PlantSettings, SyncInputs};
use crate::interface::{ns_of, types, RoadProfile};
use std::collections::VecDeque;

/// How long one wait for inputs lasts at most before the loop looks at its commands, new
/// subscribers and the diagnostics clock.
const SLICE_NS: u64 = 20_000_000;
/// Road samples kept ahead of their period, at most.
const MAX_AHEAD: usize = 100_000;

/// What a lockstep run measured (in the exit summary and the benchmark).
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct LockstepStats {
    /// Periods integrated (by the loop's own inputs, not `~/step`).
    pub periods: u64,
    /// Wall time from the first State sent to the last period integrated, s.
    pub wall_s: f64,
    pub periods_per_s: f64,
    /// Wall time from a State sent to the last input of its period, s.
    pub wait_p50_s: f64,
    pub wait_p99_s: f64,
    pub wait_max_s: f64,
    /// Periods that waited longer than `sync.timeout_s`.
    pub stalls: u64,
    /// States sent again (timeouts, and new subscribers while waiting).
    pub resends: u64,
}

/// The gate of a lockstep run: which period waits, for what, and what came.
pub(super) struct Gate {
    needs: SyncInputs,
    timeout_ns: u64,
    /// Stamp (ns) of the State sent last, whose inputs the next period waits for; `None`
    /// until the State of the current time is sent.
    awaited: Option<u64>,
    force: Option<[f64; 2]>,
    /// Stamp of the newest road sample taken (applied, or waiting in `ahead`).
    newest_road_ns: Option<u64>,
    ahead: VecDeque<RoadProfile>,
    /// Monotonic time the awaited State was first sent, and when it is sent again.
    sent_ns: u64,
    resend_at_ns: u64,
    /// Subscribers of the State when it was last sent.
    readers: Option<usize>,
    stalled: bool,
    waits: Histogram,
    first_ns: Option<u64>,
    last_ns: u64,
    stats: LockstepStats,
}

impl Gate {
    pub(super) fn new(s: &PlantSettings) -> Gate {
        Gate {
            needs: s.sync.inputs,
            timeout_ns: (s.sync.timeout_s * 1e9) as u64,
            awaited: None,
            force: None,
            newest_road_ns: None,
            ahead: VecDeque::new(),
            sent_ns: 0,
            resend_at_ns: u64::MAX,
            readers: None,
            stalled: false,
            waits: Histogram::default(),
            first_ns: None,
            last_ns: 0,
            stats: LockstepStats::default(),
        }
    }

    pub(super) fn awaited(&self) -> Option<u64> {
        self.awaited
    }

    /// A State is out and its inputs have not all come.
    pub(super) fn waiting_for_answer(&self) -> bool {
        self.awaited.is_some() && self.force.is_none()
    }

    fn ready(&self) -> bool {
        let Some(a) = self.awaited else { return false };
        (!self.needs.actuator || self.force.is_some()) && (!self.needs.road || self.newest_road_ns.is_some_and(|r| r >= a))
    }

    /// The wait for the awaited State's inputs starts now (after a pause).
    pub(super) fn restart_wait(&mut self) {
        let now = monotonic_ns();
        self.sent_ns = now;
        self.resend_at_ns = now.saturating_add(self.timeout_ns);
    }

    /// A new run from t = 0: nothing sent, nothing came.
    pub(super) fn reset(&mut self) {
        self.awaited = None;
        self.force = None;
        self.newest_road_ns = None;
        self.ahead.clear();
        self.stalled = false;
    }

    /// What the gate waits for, for people: `actuator_force stamped 1.234000 s`.
    fn missing(&self) -> String {
        let t = self.awaited.map_or(0.0, |a| a as f64 * 1e-9);
        let mut m = Vec::new();
        if self.needs.actuator && self.force.is_none() {
            m.push("actuator_force");
        }
        if self.needs.road && !self.newest_road_ns.is_some_and(|r| Some(r) >= self.awaited) {
            m.push("road sample");
        }
        format!("{} stamped {t:.6} s", m.join(" and "))
    }

    pub(super) fn stats(&self) -> LockstepStats {
        let mut s = self.stats.clone();
        s.wall_s = self.first_ns.map_or(0.0, |f| self.last_ns.saturating_sub(f) as f64 * 1e-9);
        s.periods_per_s = if s.wall_s > 0.0 { s.periods as f64 / s.wall_s } else { 0.0 };
        s.wait_p50_s = self.waits.quantile_s(0.5);
        s.wait_p99_s = self.waits.quantile_s(0.99);
        s.wait_max_s = self.waits.max_s();
        s
    }

    /// `/diagnostics` key-values, and the warning of a stalled period.
    pub(super) fn report(&self) -> (Vec<(&'static str, String)>, Option<String>) {
        let s = self.stats();
        let values = vec![
            ("lockstep_periods", s.periods.to_string()),
            ("lockstep_periods_per_s", format!("{:.1}", s.periods_per_s)),
            ("lockstep_wait_p50_s", format!("{:.6e}", s.wait_p50_s)),
            ("lockstep_wait_p99_s", format!("{:.6e}", s.wait_p99_s)),
            ("lockstep_stalls", s.stalls.to_string()),
            ("lockstep_resends", s.resends.to_string()),
            ("lockstep_waiting_for", if self.awaited.is_some() && !self.ready() { self.missing() } else { String::new() }),
        ];
        let warning = self.stalled.then(|| {
            let waited = monotonic_ns().saturating_sub(self.sent_ns) as f64 * 1e-9;
            format!("lockstep stalled: waiting {waited:.1} s for {}", self.missing())
        });
        (values, warning)
    }
}

impl<T: Transport> PlantLoop<T> {
    /// Integration steps per control period, as the settings are now.
    fn period_steps(&self) -> u64 {
        steps_per_period(self.settings.sync.period_s, self.settings.rate_hz).unwrap_or(1)
    }

    /// Integrate `n` steps (one control period). A step that fails is retried (the fault rule
    /// resets the plant to rest after `faults::FAULT_RESET_S` of them), so the period ends at
    /// its time.
    pub(super) fn integrate_period(&mut self, n: u64) {
        let target = self.sim.steps() + n;
        let mut failures = 0u64;
        let limit = 10 * ((super::faults::FAULT_RESET_S / self.sim.dt()).ceil() as u64).max(super::faults::MIN_FAULT_STEPS as u64);
        while self.sim.steps() < target && failures < limit {
            if !self.step() {
                failures += 1;
            }
        }
    }

    /// Publish the State of now (stamped t_k; metrics and /clock with it): period k starts and
    /// waits for its inputs.
    pub(super) fn lockstep_publish(&mut self) {
        let s = self.sim.sample();
        self.publish(&s);
        let stamp_ns = ns_of(&self.stamp(s.t));
        let readers = self.transport.state_readers();
        let now = monotonic_ns();
        let timeout_ns = (self.settings.sync.timeout_s * 1e9) as u64;
        let Some(g) = &mut self.gate else { return };
        g.timeout_ns = timeout_ns;
        g.awaited = Some(stamp_ns);
        g.force = None;
        g.sent_ns = now;
        g.resend_at_ns = now.saturating_add(g.timeout_ns);
        g.readers = readers;
        g.first_ns.get_or_insert(now);
        // Road samples that waited for this period are applied now.
        loop {
            let due = self.gate.as_mut().and_then(|g| match g.ahead.front() {
                Some(m) if ns_of(&m.header.stamp) <= stamp_ns => g.ahead.pop_front(),
                _ => None,
            });
            let Some(m) = due else { break };
            if let Err((why, detail)) = self.accept_road(&m) {
                self.counters.refusals.note(why, || detail);
            }
        }
    }

    /// Send the awaited State again (not recorded again: the recording holds what the plant
    /// computed, once).
    pub(super) fn resend_state(&mut self) {
        let st = self.state_now();
        let err = self.transport.publish_state(st).is_err();
        self.count_publish_errors(err as u64);
        if let Some(g) = &mut self.gate {
            g.stats.resends += 1;
        }
    }

    /// Take every waiting input and sort it into the gate.
    pub(super) fn take_lockstep_inputs(&mut self, look: bool) {
        if !look {
            return;
        }
        let now_ns = ns_of(&self.stamp(self.sim.time()));
        while let Some(m) = self.transport.take_road() {
            self.tap(|n| &n.road, types::ROAD_PROFILE, Some(&m.header.stamp), &m);
            let Some(g) = &mut self.gate else { return };
            let t = ns_of(&m.header.stamp);
            let current = g.awaited.unwrap_or(now_ns);
            if t > current {
                if g.ahead.len() >= MAX_AHEAD {
                    let detail = format!("{MAX_AHEAD} samples already wait for their lockstep period");
                    self.counters.refusals.note(Refusal::RoadQueueFull, || detail);
                } else {
                    g.newest_road_ns = g.newest_road_ns.max(Some(t));
                    g.ahead.push_back(m);
                }
                continue;
            }
            match self.accept_road(&m) {
                Ok(()) => {
                    if let Some(g) = &mut self.gate {
                        g.newest_road_ns = g.newest_road_ns.max(Some(t));
                    }
                }
                Err((why, detail)) => self.counters.refusals.note(why, || detail),
            }
        }
        while let Some(a) = self.transport.take_actuator() {
            self.tap(|n| &n.actuator_force, types::ACTUATOR_FORCE, Some(&a.header.stamp), &a);
            let Some(g) = &self.gate else { return };
            if !g.needs.actuator {
                // Not gated: held from when it came, as in free running.
                self.accept_actuator(&a);
                continue;
            }
            let t = ns_of(&a.header.stamp);
            if g.awaited == Some(t) {
                if self.accept_actuator(&a) {
                    let f = self.actuator;
                    if let Some(g) = &mut self.gate {
                        g.force = Some(f);
                    }
                }
            } else {
                let awaited = g.awaited.map_or("none yet".to_string(), |a| format!("{:.6} s", a as f64 * 1e-9));
                let detail = format!("stamp {:.6} s, the period waiting is {awaited}", t as f64 * 1e-9);
                self.counters.refusals.note(Refusal::ActuatorNotAwaited, || detail);
            }
        }
    }

    /// One turn of a running lockstep loop: send the State that starts the period (if not yet),
    /// wait up to one slice for its inputs, and integrate the period once they are all there.
    pub(super) fn lockstep_tick(&mut self) {
        self.set_pace(Pace::Lockstep);
        if self.gate.as_ref().is_some_and(|g| g.awaited.is_none()) {
            self.lockstep_publish();
        }
        let look = self.transport.inputs_waiting();
        self.take_lockstep_inputs(look);
        if !self.gate.as_ref().is_some_and(Gate::ready) {
            let now = monotonic_ns();
            let Some(g) = &self.gate else { return };
            if now >= g.resend_at_ns {
                self.lockstep_timeout(now);
            }
            let Some(g) = &self.gate else { return };
            let deadline = g.resend_at_ns.min(now + SLICE_NS);
            if self.transport.wait(deadline) == Wake::Input {
                let look = self.transport.inputs_waiting();
                self.take_lockstep_inputs(look);
            } else {
                // A new subscriber of the State (a controller that started after it was sent)
                // gets it now instead of after the timeout.
                let readers = self.transport.state_readers();
                let more = self.gate.as_ref().is_some_and(|g| readers > g.readers);
                if more {
                    self.resend_state();
                }
                if let Some(g) = &mut self.gate {
                    g.readers = readers;
                }
            }
            if !self.gate.as_ref().is_some_and(Gate::ready) {
                return;
            }
        }
        let now = monotonic_ns();
        let n = self.period_steps();
        let Some(g) = &mut self.gate else { return };
        g.waits.push(now.saturating_sub(g.sent_ns));
        let force = g.force.take();
        if std::mem::take(&mut g.stalled) {
            let waited = now.saturating_sub(g.sent_ns) as f64 * 1e-9;
            let t = self.sim.time();
            self.say(Level::Info, format!("lockstep: the inputs of t = {t:.6} s came after {waited:.3} s; running on"));
        }
        match force {
            Some(f) => self.sim.set_actuator(f),
            None => self.sim.set_actuator(self.actuator),
        }
        self.integrate_period(n);
        let done = monotonic_ns();
        if let Some(g) = &mut self.gate {
            g.stats.periods += 1;
            g.last_ns = done;
        }
        self.lockstep_publish();
    }

    /// The inputs did not come within `sync.timeout_s`: say so, send the State again, wait on.
    fn lockstep_timeout(&mut self, now: u64) {
        let Some(g) = &mut self.gate else { return };
        if !g.stalled {
            g.stats.stalls += 1;
        }
        g.stalled = true;
        g.resend_at_ns = now.saturating_add(g.timeout_ns);
        let waited = now.saturating_sub(g.sent_ns) as f64 * 1e-9;
        let text = format!(
            "lockstep: no {} within {waited:.1} s (sync.timeout_s = {} s): the plant waits, its State sent again",
            g.missing(),
            self.settings.sync.timeout_s
        );
        self.say(Level::Warn, text);
        self.resend_state();
    }

    /// The lockstep figures of the run so far (`None` when free running).
    pub fn lockstep_stats(&self) -> Option<LockstepStats> {
        self.gate.as_ref().map(Gate::stats)
    }
}
