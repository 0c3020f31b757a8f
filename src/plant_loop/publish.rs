//! One step and the messages due at its time: state first (what a controller closing the loop
//! waits for), then metrics and `/clock`; `/diagnostics`; every message copied to the tap.

use super::health::{self, Snapshot, Window, WindowCounts};
use super::{mode_name, publish_index, Level, Pace, PlantLoop, Transport};
use crate::interface::samples::{metrics_msg, state_msg};
use crate::interface::{types, Header, Tapped, Time, TopicNames};
use crate::sim::Sample;
use ros2_interfaces_jazzy_serde::rcl_interfaces::msg::ParameterEvent;
use std::sync::Arc;

/// Steps per recorded `RoadInput` message.
pub(super) const ROAD_INPUT_BLOCK: usize = 100;

impl<T: Transport> PlantLoop<T> {
    /// One integration step and the messages due at its time; false if the plant could not be
    /// integrated (counted, logged once per distinct message, and after `FAULT_RESET_S` of
    /// failing steps the plant is reset to rest: see `faults`).
    pub fn step(&mut self) -> bool {
        match self.sim.step() {
            Ok(s) if super::faults::plausible(&s.state) => {
                self.consecutive_faults = 0;
                self.window.push(&s.indicators);
                if let Some(r) = self.ride.as_mut() {
                    r.push(&s.indicators);
                }
                self.note_road_input(s.t, s.inputs.road);
                self.check_road_file_end(s.t);
                let idx = publish_index(&self.settings, s.t);
                // In lockstep the periods publish (`lockstep_publish`), not the steps.
                if idx != self.last_publish_index && self.gate.is_none() {
                    self.last_publish_index = idx;
                    self.publish(&s);
                }
                true
            }
            Ok(s) => {
                let what = format!("the state left the physical range at t = {:.6} s ({})", s.t, super::faults::describe(&s.state));
                self.fault(what, true);
                false
            }
            Err(e) => {
                let what = format!("integration failed at t = {:.6} s: {e}", self.sim.time());
                self.fault(what, false);
                false
            }
        }
    }

    /// Copy `msg` to the tap, if there is one.
    pub(super) fn tap<M: serde::Serialize>(&mut self, topic: fn(&TopicNames) -> &Arc<str>, type_name: &'static str, stamp: Option<&Time>, msg: &M) {
        if let Some(tap) = &mut self.tap {
            if let Ok(t) = Tapped::encode(topic(&self.names), type_name, stamp, msg) {
                tap.offer(t);
            }
        }
    }

    /// Keep the road heights of a step for the recording (`~/road_input`, blocks of steps).
    pub(super) fn note_road_input(&mut self, t: f64, road: [f64; 2]) {
        if self.tap.is_none() {
            return;
        }
        let has_rear = matches!(&self.sim.road, crate::road::AnyRoad::Profile(p) if p.has_explicit_rear());
        let dt = self.sim.dt();
        let b = &mut self.road_input;
        if !b.front.is_empty() && (b.dt != dt || b.has_rear != has_rear || b.front.len() >= ROAD_INPUT_BLOCK) {
            self.flush_road_input();
        }
        let stamp = self.stamp(t);
        let b = &mut self.road_input;
        if b.front.is_empty() {
            b.header.stamp = stamp;
            (b.dt, b.has_rear) = (dt, has_rear);
        }
        b.front.push(road[0]);
        b.rear.push(road[1]);
    }

    /// Record the road heights kept so far.
    pub(super) fn flush_road_input(&mut self) {
        if self.road_input.front.is_empty() {
            return;
        }
        let block = std::mem::take(&mut self.road_input);
        self.tap(|n| &n.road_input, types::ROAD_INPUT, Some(&block.header.stamp), &block);
        self.road_input.front = Vec::with_capacity(ROAD_INPUT_BLOCK);
        self.road_input.rear = Vec::with_capacity(ROAD_INPUT_BLOCK);
    }

    /// A parameter event goes to the tap only: the parameter server publishes its own on DDS.
    pub(super) fn tap_parameter_event(&mut self, ev: &ParameterEvent) {
        self.tap(|n| &n.parameter_events, types::PARAMETER_EVENT, Some(&ev.stamp), ev);
    }

    pub(super) fn publish(&mut self, s: &Sample) {
        let header = Header { stamp: self.stamp(s.t), frame_id: self.frame_id.clone() };
        let kind = self.settings.params.kind;
        let window_s = self.window.len() as f64 * self.sim.dt();
        let ride = self.ride.as_ref().map(|r| r.summary());
        let m = metrics_msg(s, kind, header.clone(), &self.window.rms(), window_s, ride.as_ref());
        let st = state_msg(s, kind, header);
        let stamp = st.header.stamp.clone();
        // State first: it is what a controller closing the loop waits for (RustDDS sends the
        // writes in order from its event thread).
        let mut errs = 0;
        self.tap(|n| &n.state, types::STATE, Some(&st.header.stamp), &st);
        errs += self.transport.publish_state(st).is_err() as u64;
        self.tap(|n| &n.metrics, types::METRICS, Some(&m.header.stamp), &m);
        errs += self.transport.publish_metrics(m).is_err() as u64;
        errs += self.publish_standard(s, &stamp);
        if self.settings.sim_time {
            // As fast as possible, /clock goes out at most once per wall millisecond: its
            // consumers only follow time, and at 1000x real time every sample would triple the
            // DDS writes. Paced (and driven) sim time publishes it with every metrics message.
            let fast = self.pace == Pace::Fast;
            let now = if fast { crate::clock::monotonic_ns() } else { 0 };
            if !fast || now >= self.last_clock_ns + 1_000_000 {
                self.last_clock_ns = now;
                let c = ros2_interfaces_jazzy_serde::rosgraph_msgs::msg::Clock { clock: stamp.clone() };
                self.tap(|n| &n.clock, types::CLOCK, Some(&c.clock), &c);
                errs += self.transport.publish_clock(stamp).is_err() as u64;
            }
        }
        self.count_publish_errors(errs);
    }

    /// Count `errs` failed writes; some may have met a blocked reader (`blocked_reader.*`):
    /// what the transport says of them goes into the counters, and a wait that ended with
    /// on_timeout stop ends the loop.
    pub(super) fn count_publish_errors(&mut self, errs: u64) {
        // While a topic is given up on, every publication asks: the one that goes through
        // again clears it.
        if errs == 0 && self.counters.blocked_topics.is_empty() {
            return;
        }
        let s = self.transport.take_write_stalls();
        let c = &mut self.counters;
        // A sample given up on a blocked reader is counted once, as blocked_reader_missed.
        c.publish_errors += errs.saturating_sub(s.missed);
        c.blocked_reader_missed += s.missed;
        c.blocked_topics = s.blocked;
        if let Some(why) = s.fatal {
            if c.fatal.is_none() {
                c.fatal = Some(why.clone());
                self.say(Level::Error, why);
            }
        }
    }

    /// Wall-clock mode: stamps are ROS time, i.e. the system clock, while the loop is paced on
    /// CLOCK_MONOTONIC. The two part when the system clock is slewed (NTP: up to 0.5 ms/s) or
    /// stepped, so the mapping sim time -> Unix time is re-read every tick. Otherwise stamps
    /// drift from other nodes' `now()`, and road samples stamped by them would be applied off
    /// their time by as much. The mapping moves only when it is off by more than
    /// `FOLLOW_TOLERANCE_NS`: each reading of the offset has microseconds of noise, and stamps
    /// should stay exact multiples of the period between real corrections.
    pub(super) fn follow_system_clock(&mut self, mono_at_sim_zero: i64) {
        const FOLLOW_TOLERANCE_NS: i64 = 100_000;
        if let Some(offset) = (self.system_clock)() {
            let base = (mono_at_sim_zero + offset).max(0);
            if (base - self.time_base_ns as i64).abs() > FOLLOW_TOLERANCE_NS {
                self.time_base_ns = base as u64;
            }
        }
    }

    /// Publish `/diagnostics` now for the window `w` with what happened in it (a driven plant
    /// passes empty ones).
    pub fn publish_diagnostics(&mut self, w: &mut Window, counts: WindowCounts, drift: Option<f64>, rtf: f64) {
        if self.run_state == super::RunState::Inactive {
            // A managed node publishes nothing while inactive.
            return;
        }
        self.counters.sink_dropped = self.tap.as_ref().map_or(0, |t| t.dropped());
        let sink_error = self.tap.as_ref().and_then(|t| t.error()).unwrap_or_default();
        if sink_error != self.counters.sink_error {
            self.say(Level::Error, format!("recording stopped: {sink_error}"));
            self.counters.sink_error = sink_error;
        }
        let header = Header { stamp: self.stamp(self.sim.time()), frame_id: String::new() };
        let mode = mode_name(&self.settings);
        let snap = Snapshot {
            hardware_id: "half_car_plant",
            name: &format!("{}: plant loop", self.name),
            mode: &mode,
            sim_time: self.sim.time(),
            rate_hz: self.settings.rate_hz,
            drift_s: drift,
            real_time_factor: rtf,
            counters: &self.counters,
            extra: self.control_report(),
        };
        let d = health::report(header, &snap, w, counts);
        self.tap(|n| &n.diagnostics, types::DIAGNOSTIC_ARRAY, Some(&d.header.stamp), &d);
        let err = self.transport.publish_diagnostics(&d).is_err();
        self.count_publish_errors(err as u64);
    }
}
