//! The free-running loop of the node: paced on absolute deadlines (wall clock, or sim time at
//! a real-time factor) or as fast as possible, until stopped; and what it measured.

use super::control::{Command, RunState};
use super::health::{Histogram, Window, WindowCounts};
use super::{mode_name, secs_ns, Level, Pace, PlantLoop, Transport, Wake};
use crate::clock::{monotonic_ns, tight_timer_slack, wall_ns, Pacer};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError};

/// What the loop measured, for the exit summary and the benchmark.
#[derive(Clone, Debug, serde::Serialize)]
pub struct LoopStats {
    pub mode: String,
    pub rate_hz: f64,
    pub steps: u64,
    pub sim_time_s: f64,
    pub wall_time_s: f64,
    pub real_time_factor: f64,
    pub ticks: u64,
    pub lateness_p50_s: f64,
    pub lateness_p99_s: f64,
    pub lateness_max_s: f64,
    pub late_over_1ms_fraction: f64,
    pub overruns: u64,
    /// Simulated time minus paced wall time since the last re-pacing, s (paced modes).
    pub drift_s: Option<f64>,
    pub integration_faults: u64,
    pub road_rejected: u64,
    pub publish_errors: u64,
    /// Lockstep runs only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lockstep: Option<super::LockstepStats>,
    /// Why the loop ended before it was asked to (`blocked_reader.on_timeout` stop).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
}

impl LoopStats {
    /// One line for people: rounded, with units.
    pub fn describe(&self) -> String {
        let us = |s: f64| format!("{:.0} us", s * 1e6);
        let drift = self.drift_s.map_or(String::new(), |d| format!(", drift {:.3} ms", d * 1e3));
        format!(
            "{}: {:.3} s simulated in {:.3} s ({:.2}x real time), {} steps; lateness p50 {}, p99 {}, max {}; {} late deadlines ({:.2} % of {} ticks){drift}; {} integration faults, {} road samples refused, {} publish errors",
            self.mode,
            self.sim_time_s,
            self.wall_time_s,
            self.real_time_factor,
            self.steps,
            us(self.lateness_p50_s),
            us(self.lateness_p99_s),
            us(self.lateness_max_s),
            self.overruns,
            100.0 * self.overruns as f64 / (self.overruns + self.ticks).max(1) as f64,
            self.ticks,
            self.integration_faults,
            self.road_rejected,
            self.publish_errors
        )
    }
}

/// Most steps one tick integrates to catch up before the pace is started afresh: 0.1 s.
fn max_burst(dt: f64) -> u64 {
    ((0.1 / dt).ceil() as u64).max(1)
}

/// Where the pacing (re)started: at a start, or a change of rate or real-time factor.
struct PaceEpoch {
    /// `None`: as fast as possible.
    pacer: Option<Pacer>,
    steps0: u64,
    sim_t0: f64,
    mono0_ns: u64,
    rtf: f64,
}

impl PaceEpoch {
    /// CLOCK_MONOTONIC time of simulated time 0 on this epoch's pace, ns.
    fn mono_at_sim_zero(&self) -> i64 {
        self.mono0_ns as i64 - (self.sim_t0 * 1e9).round() as i64
    }
}

impl<T: Transport> PlantLoop<T> {
    fn pace_epoch(&self, now_ns: u64) -> PaceEpoch {
        let s = &self.settings;
        let rtf = if s.sim_time { s.real_time_factor } else { 1.0 };
        let pacer = (rtf > 0.0).then(|| Pacer::new(s.dt() / rtf, now_ns));
        PaceEpoch { pacer, steps0: self.sim.steps(), sim_t0: self.sim.time(), mono0_ns: now_ns, rtf }
    }

    /// Act on every waiting command (changes of parameters among them); true if one changed
    /// the pace (rate or real-time factor, a resume, a reset).
    fn apply_waiting(&mut self, commands: &Receiver<Command>) -> bool {
        let mut repace = false;
        while let Ok(c) = commands.try_recv() {
            repace |= self.command(c);
        }
        repace
    }

    /// Paused (or inactive): no steps. Commands are served as they come (a step, a reset, a
    /// resume) and inputs are taken; true when the pace must start afresh.
    fn wait_paused(&mut self, commands: &Receiver<Command>) -> bool {
        let mut repace = match commands.recv_timeout(std::time::Duration::from_millis(50)) {
            Ok(c) => self.command(c),
            Err(RecvTimeoutError::Timeout) => false,
            Err(RecvTimeoutError::Disconnected) => {
                std::thread::sleep(std::time::Duration::from_millis(50));
                false
            }
        };
        repace |= self.apply_waiting(commands);
        if self.gate.is_some() {
            self.take_lockstep_inputs(true);
        } else {
            self.take_inputs(true);
        }
        repace
    }

    /// Run until `stop` is set or `stop_after_s` of simulated time have passed, acting on the
    /// commands that come on `retunes` (changes of parameters, pause, step, reset, ...).
    pub fn run(&mut self, retunes: &Receiver<Command>, stop: &AtomicBool) -> LoopStats {
        tight_timer_slack();
        let start_ns = monotonic_ns();
        let mut epoch = self.pace_epoch(start_ns);
        if !self.settings.sim_time {
            // Fallback if the offset cannot be read cleanly; integer ns (f64 loses ~256 ns here).
            self.time_base_ns = wall_ns().saturating_sub((self.sim.time() * 1e9).round() as u64);
            self.follow_system_clock(epoch.mono_at_sim_zero());
        }
        self.clock.ros_ns.store(self.time_base_ns, Ordering::Relaxed);
        self.declare();
        let mut hist = Histogram::default();
        let mut diag_window = Window::default();
        let mut last_wake: Option<u64> = None;
        let mut next_diag = start_ns + 1_000_000_000;
        let mut next_status = start_ns + secs_ns(self.settings.status_period_s);
        let (mut status_ticks0, mut status_overruns0) = (0u64, 0u64);
        let mut window_start = self.counters.clone();
        let (mut rtf_sim0, mut rtf_wall0) = (self.sim.time(), start_ns);
        let mut measured_rtf = 0.0;
        let mut last_drift = None;
        self.publish_diagnostics(&mut diag_window, WindowCounts::default(), None, 0.0);
        loop {
            if stop.load(Ordering::Relaxed) || self.stop_time_reached() || self.counters.fatal.is_some() {
                break;
            }
            let now = if self.run_state != RunState::Running {
                if self.wait_paused(retunes) {
                    epoch = self.pace_epoch(monotonic_ns());
                    last_wake = None;
                    if !self.settings.sim_time {
                        self.follow_system_clock(epoch.mono_at_sim_zero());
                    }
                }
                last_drift = None;
                monotonic_ns()
            } else if self.gate.is_some() {
                // Lockstep: the pace is the controller's; commands between the periods.
                self.apply_waiting(retunes);
                if self.run_state == RunState::Running {
                    self.lockstep_tick();
                }
                last_drift = None;
                monotonic_ns()
            } else {
                match &mut epoch.pacer {
                Some(p) => {
                    self.set_pace(Pace::Paced);
                    // An input accepted before the deadline runs the step due at that deadline at
                    // once (never more than that one step ahead of the pace): a road sample or a
                    // force reaches `state` without waiting for the tick. Its messages carry the
                    // step's own time, at most one period ahead of the clock.
                    let deadline = p.next_deadline();
                    let due = epoch.steps0 + p.next_index();
                    while self.transport.wait(deadline) == Wake::Input {
                        let look = self.transport.inputs_waiting();
                        if self.take_inputs(look) && self.sim.steps() + 1 == due && !self.stop_time_reached() {
                            self.counters.early_steps += 1;
                            self.step();
                        }
                    }
                    let tick = p.tick();
                    hist.push(tick.lateness_ns);
                    diag_window.push(tick.lateness_ns, last_wake.map(|w| tick.now_ns - w));
                    last_wake = Some(tick.now_ns);
                    self.counters.ticks += 1;
                    self.counters.overruns += tick.missed;
                    // A new step or pace re-bases the deadlines here (this tick is tick 0 of them).
                    let index = if self.apply_waiting(retunes) {
                        epoch = self.pace_epoch(tick.now_ns);
                        last_wake = None;
                        0
                    } else {
                        tick.index
                    };
                    if !self.settings.sim_time {
                        self.follow_system_clock(epoch.mono_at_sim_zero());
                    }
                    let look = self.transport.inputs_waiting();
                    self.take_inputs(look);
                    // Paused by a command of this tick: no steps.
                    let mut target = if self.run_state == RunState::Running { epoch.steps0 + index } else { self.sim.steps() };
                    // Far behind (the process was stopped, or the plant was reset after faults):
                    // start the pace afresh instead of a burst of catch-up steps that would flood
                    // subscribers; the steps left out are counted.
                    let behind = target.saturating_sub(self.sim.steps());
                    if self.rebase_pace || behind > max_burst(self.sim.dt()) {
                        self.counters.skipped_steps += behind;
                        self.rebase_pace = false;
                        // This tick is tick 0 of the new pace, as after a command: its first
                        // step is due one period on. (Taking one step now on a pacer that
                        // starts now had the plant a period behind its pace from then on.)
                        epoch = self.pace_epoch(tick.now_ns);
                        target = epoch.steps0;
                        last_wake = None;
                        if !self.settings.sim_time {
                            self.follow_system_clock(epoch.mono_at_sim_zero());
                        }
                    }
                    while self.sim.steps() < target {
                        if !self.step() || self.stop_time_reached() {
                            break;
                        }
                    }
                    let drift = (self.sim.time() - epoch.sim_t0) - (tick.now_ns - epoch.mono0_ns) as f64 * 1e-9 * epoch.rtf;
                    last_drift = Some(drift);
                    monotonic_ns()
                }
                None => {
                    self.set_pace(Pace::Fast);
                    // As fast as possible: inputs and changes every 64 steps.
                    if self.apply_waiting(retunes) {
                        epoch = self.pace_epoch(monotonic_ns());
                    }
                    self.take_inputs(true);
                    let batch = if self.run_state == RunState::Running { 64 } else { 0 };
                    for _ in 0..batch {
                        if !self.step() || self.stop_time_reached() || self.counters.fatal.is_some() {
                            break;
                        }
                    }
                    self.counters.ticks += 1;
                    last_drift = None;
                    monotonic_ns()
                }
                }
            };
            self.share_clock();
            if now >= next_diag {
                let wall = (now - rtf_wall0) as f64 * 1e-9;
                measured_rtf = (self.sim.time() - rtf_sim0) / wall;
                rtf_sim0 = self.sim.time();
                rtf_wall0 = now;
                self.counters.sink_dropped = self.tap.as_ref().map_or(0, |t| t.dropped());
                let counts = WindowCounts::between(&window_start, &self.counters);
                if let Some(line) = self.counters.refusals.report(1.0) {
                    self.say(Level::Warn, line);
                }
                if counts.dropped > 0 {
                    self.say(Level::Error, format!("the recorder lost {} messages in the last second (its queue was full): the recording is incomplete", counts.dropped));
                }
                self.publish_diagnostics(&mut diag_window, counts, last_drift, measured_rtf);
                window_start = self.counters.clone();
                next_diag = now + 1_000_000_000;
            }
            if self.settings.status_period_s > 0.0 && now >= next_status {
                // Late deadlines against all deadlines of the period: a few in thousands is the
                // machine's noise; past 1 % the plant is not keeping its rate (a warning).
                let c = &self.counters;
                let (late, ticks) = (c.overruns - status_overruns0, c.ticks - status_ticks0);
                let share = 100.0 * late as f64 / (late + ticks).max(1) as f64;
                let pace = match epoch.pacer {
                    Some(_) => format!(", {late} of {} deadlines late ({share:.2} %)", late + ticks),
                    None => String::new(),
                };
                self.say(
                    if share > 1.0 { Level::Warn } else { Level::Info },
                    format!(
                        "t = {:.3} s, real-time factor {:.3}, body accel RMS {:.4} m/s^2 over {:.2} s{pace}",
                        self.sim.time(),
                        measured_rtf,
                        self.window.rms().bva,
                        self.window.len() as f64 * self.sim.dt(),
                    ),
                );
                (status_ticks0, status_overruns0) = (c.ticks, c.overruns);
                next_status = now + secs_ns(self.settings.status_period_s);
            }
        }
        let end = monotonic_ns();
        let c = &self.counters;
        let wall = (end - start_ns) as f64 * 1e-9;
        LoopStats {
            mode: mode_name(&self.settings),
            rate_hz: self.settings.rate_hz,
            steps: self.sim.steps(),
            sim_time_s: self.sim.time(),
            wall_time_s: wall,
            real_time_factor: self.sim.time() / wall,
            ticks: c.ticks,
            lateness_p50_s: hist.quantile_s(0.5),
            lateness_p99_s: hist.quantile_s(0.99),
            lateness_max_s: hist.max_s(),
            late_over_1ms_fraction: hist.fraction_above(1e-3),
            overruns: c.overruns,
            drift_s: last_drift,
            integration_faults: c.integration_faults,
            road_rejected: c.refusals.road_rejected(),
            publish_errors: c.publish_errors,
            lockstep: self.lockstep_stats(),
            error: c.fatal.clone(),
        }
    }
}
