//! The fixed-rate loop of the node: integrates the plant on absolute deadlines (no drift), a late
//! tick integrates every step it missed and counts the overruns; wall-clock mode, or sim time
//! paced by `real_time_factor` (0: as fast as possible) with `/clock`.
//!
//! Transport-free: messages go through [`PlantIo`] (DDS in `node.rs`), settings arrive on a
//! channel, log lines leave on one. Nothing here blocks except the deadline sleep.

use super::diagnostics::{self, Counters, Histogram, Snapshot, Window};
use crate::config::{PlantSettings, RoadSource};
use crate::interface::{ActuatorForce, Header, Metrics, RoadProfile, State, Time};
use crate::metrics::WindowRms;
use crate::road::{AnyRoad, ProfileRoad, RoadSamples, RoadSpec};
use crate::sim::{Sample, Simulation};
use ros2_interfaces_jazzy_serde::diagnostic_msgs::msg::DiagnosticArray;
use ros2_interfaces_jazzy_serde::rcl_interfaces::msg::ParameterEvent;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, Sender};
use std::sync::Arc;

// ---------------------------------------------------------------------------------------------
// Clock and pacing

/// CLOCK_MONOTONIC, ns.
pub fn monotonic_ns() -> u64 {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: valid pointer to a timespec; CLOCK_MONOTONIC always exists on Linux.
    unsafe { libc::clock_gettime(libc::CLOCK_MONOTONIC, &mut ts) };
    ts.tv_sec as u64 * 1_000_000_000 + ts.tv_nsec as u64
}

/// Wall clock (Unix epoch), ns.
pub fn wall_ns() -> u64 {
    std::time::SystemTime::now().duration_since(std::time::UNIX_EPOCH).map(|d| d.as_nanos() as u64).unwrap_or(0)
}

/// CLOCK_REALTIME minus CLOCK_MONOTONIC now, ns, or `None` if the reads were more than 20 us
/// apart (preempted between them: the figure would be off by that much).
pub fn realtime_offset_ns() -> Option<i64> {
    let before = monotonic_ns();
    let wall = wall_ns();
    let after = monotonic_ns();
    (after - before < 20_000).then(|| wall as i64 - (before + (after - before) / 2) as i64)
}

/// Sleep until an absolute CLOCK_MONOTONIC time (no relative-sleep drift); at once if it passed.
fn sleep_until(deadline_ns: u64) {
    if monotonic_ns() >= deadline_ns {
        return;
    }
    let ts = libc::timespec { tv_sec: (deadline_ns / 1_000_000_000) as _, tv_nsec: (deadline_ns % 1_000_000_000) as _ };
    // SAFETY: valid timespec; EINTR just repeats the same absolute sleep.
    while unsafe { libc::clock_nanosleep(libc::CLOCK_MONOTONIC, libc::TIMER_ABSTIME, &ts, std::ptr::null_mut()) }
        == libc::EINTR
    {}
}

/// Sleep until `deadline_ns`: the wait of a transport that does not watch its inputs.
pub fn sleep_to_deadline(deadline_ns: u64) -> Wake {
    sleep_until(deadline_ns);
    Wake::Deadline
}

/// Ask the kernel not to coalesce this thread's timers (default slack is 50 us).
pub fn tight_timer_slack() {
    // SAFETY: PR_SET_TIMERSLACK takes an integer; it only affects the calling thread.
    unsafe { libc::prctl(libc::PR_SET_TIMERSLACK, 1 as libc::c_ulong) };
}

/// One wake-up of the pacer.
#[derive(Clone, Copy, Debug)]
pub struct Tick {
    /// Index of the newest deadline that has passed (deadline k = start + k period).
    pub index: u64,
    /// How late the wake-up was after its deadline, ns.
    pub lateness_ns: u64,
    /// Deadlines that passed while this tick was late (0 on time).
    pub missed: u64,
    /// Monotonic time of the wake-up, ns.
    pub now_ns: u64,
}

/// Absolute-deadline pacer: deadline k is `start + round(k period)`, so rounding never
/// accumulates. The node's loop and the benchmark's bare floor loop both use this.
#[derive(Clone, Debug)]
pub struct Pacer {
    start_ns: u64,
    period_ns: f64,
    next: u64,
}

impl Pacer {
    pub fn new(period_s: f64, start_ns: u64) -> Pacer {
        Pacer { start_ns, period_ns: period_s * 1e9, next: 1 }
    }

    pub fn start_ns(&self) -> u64 {
        self.start_ns
    }

    pub fn deadline(&self, k: u64) -> u64 {
        self.start_ns + (k as f64 * self.period_ns).round() as u64
    }

    /// Index of the next deadline to wait for.
    pub fn next_index(&self) -> u64 {
        self.next
    }

    /// The next deadline to wait for, CLOCK_MONOTONIC ns.
    pub fn next_deadline(&self) -> u64 {
        self.deadline(self.next)
    }

    /// Sleep to the next deadline; if it has already passed, return at once and report how
    /// many further deadlines passed too.
    pub fn wait(&mut self) -> Tick {
        sleep_until(self.next_deadline());
        self.tick()
    }

    /// The wake-up at the next deadline, once it has passed (however the caller waited).
    pub fn tick(&mut self) -> Tick {
        let d = self.next_deadline();
        let now = monotonic_ns();
        let passed = ((now.saturating_sub(self.start_ns)) as f64 / self.period_ns).floor() as u64;
        let index = passed.max(self.next);
        let tick = Tick { index, lateness_ns: now.saturating_sub(d), missed: index - self.next, now_ns: now };
        self.next = index + 1;
        tick
    }
}

// ---------------------------------------------------------------------------------------------
// Interfaces of the loop

/// Why a wait of the loop ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Wake {
    /// The deadline has passed.
    Deadline,
    /// A road or actuator message is waiting (the deadline may not have passed).
    Input,
}

/// The loop's view of the transport. Nothing but [`PlantIo::wait`] may block.
pub trait PlantIo {
    /// Wait until `deadline_ns` (CLOCK_MONOTONIC) has passed, or return [`Wake::Input`] before
    /// it as soon as an input message is waiting. This default only sleeps.
    fn wait(&mut self, deadline_ns: u64) -> Wake {
        sleep_to_deadline(deadline_ns)
    }
    fn publish_metrics(&mut self, m: Metrics) -> Result<(), String>;
    fn publish_state(&mut self, s: State) -> Result<(), String>;
    fn publish_clock(&mut self, t: Time) -> Result<(), String>;
    fn publish_diagnostics(&mut self, d: &DiagnosticArray) -> Result<(), String>;
    /// May an input be waiting? False only when the transport's [`PlantIo::wait`] knows none
    /// arrived since the last call (it saves the reader look-ups of a tick without input); the
    /// loop asks only after waits. Default: always look.
    fn inputs_waiting(&mut self) -> bool {
        true
    }
    fn take_road(&mut self) -> Option<RoadProfile>;
    fn take_actuator(&mut self) -> Option<ActuatorForce>;
    /// Messages a recorder sink had to drop so far.
    fn sink_dropped(&self) -> u64 {
        0
    }
    /// Hand a parameter event to the recorder sink only (the parameter thread publishes its
    /// own on DDS). The loop stamps it with the time the change took effect: samples after it
    /// ran with the new values, which is what `half_car analyze` splits segments on.
    fn record_parameter_event(&mut self, _ev: &ParameterEvent) {}
    /// Why the recorder sink stopped, if it did (an unwritable path, a full disk).
    fn sink_error(&self) -> Option<String> {
        None
    }
}

/// A validated change of settings, with the road already built when road.* or speed changed
/// (file reads and generator set-up happen on the parameter thread, not here).
pub struct Retune {
    pub settings: PlantSettings,
    pub road: Option<AnyRoad>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Level {
    Info,
    Warn,
    Error,
}

/// A log line for the main thread to write to stderr and /rosout.
pub struct LogLine {
    pub level: Level,
    pub text: String,
}

/// The loop's clocks as other threads see them (relaxed: a tick old at most).
#[derive(Debug, Default)]
pub struct SharedClock {
    /// ROS time of the newest step, ns (Unix time in wall-clock mode, sim time otherwise).
    pub ros_ns: AtomicU64,
    /// Simulated time of the newest step, ns.
    pub sim_ns: AtomicU64,
}

/// Generate a freshly built road up to time `t` in 10 s pieces, so a generator that starts at
/// t = 0 (the same road as a run from the start with this seed) prunes as it goes. Done on the
/// parameter thread; the loop then only adds the last few steps.
pub fn catch_up(road: &mut AnyRoad, t: f64) {
    use crate::road::Road;
    let mut x = 0.0;
    while x < t {
        x = (x + 10.0).min(t);
        road.prepare(x);
    }
}

/// Does a change from `old` to `new` need a new road?
pub fn road_changed(old: &PlantSettings, new: &PlantSettings) -> bool {
    old.road != new.road || old.speed != new.speed
}

/// The road of `settings`; `profile` holds the samples of the `file` source.
pub fn build_road(settings: &PlantSettings, profile: Option<Arc<RoadSamples>>) -> Result<AnyRoad, String> {
    let wheelbase = settings.params.vehicle.wheelbase();
    if settings.road.source == RoadSource::Topic {
        return Ok(AnyRoad::Profile(ProfileRoad::streaming(crate::road::wheelbase_delay(wheelbase, settings.speed), false)));
    }
    let spec = match (settings.generated_road(), profile) {
        (Some(r), _) => r,
        (None, Some(p)) => RoadSpec::Profile(p),
        (None, None) => return Err(format!("road.source '{}' needs road samples", settings.road.source)),
    };
    Ok(spec.build(wheelbase, settings.speed, settings.dt(), settings.seed()))
}

/// The simulation the node starts with: exactly what `RunSpec::build` gives `half_car simulate`
/// for the same settings (same samples), or a streaming road for `road.source = topic`.
pub fn initial_simulation(settings: &PlantSettings, profile: Option<Arc<RoadSamples>>) -> Result<Simulation<AnyRoad>, String> {
    if settings.road.source == RoadSource::Topic {
        return Ok(Simulation::new(settings.params, build_road(settings, None)?, settings.dt()));
    }
    Ok(settings.run_spec(profile)?.build())
}

/// What the loop measured, for the exit summary and the benchmark.
#[derive(Clone, Debug, serde::Serialize)]
pub struct Summary {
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
}

// ---------------------------------------------------------------------------------------------
// The loop

pub struct PlantLoop<I: PlantIo> {
    pub settings: PlantSettings,
    sim: Simulation<AnyRoad>,
    io: I,
    window: WindowRms,
    /// Stamps are `time_base_ns + sim time`: 0 in sim time; in wall-clock mode the Unix time of
    /// sim time 0 as the system clock has it now (re-read every tick, see `follow_system_clock`).
    time_base_ns: u64,
    /// CLOCK_REALTIME - CLOCK_MONOTONIC (tests replace it to step the system clock).
    system_clock: fn() -> Option<i64>,
    frame_id: String,
    name: String,
    /// Index `floor(t publish_rate_hz)` of the last publication: one message per index change.
    last_publish_index: u64,
    actuator: [f64; 2],
    actuator_time: Option<f64>,
    topic_road_fresh: bool,
    counters: Counters,
    log: Sender<LogLine>,
    /// Monotonic time of the last /clock in as-fast-as-possible mode, ns.
    last_clock_ns: u64,
    /// The node's clocks, for other threads (parameter-event stamps, road catch-up).
    clock: Arc<SharedClock>,
}

/// Where the pacing restarted (rate or real-time-factor change).
struct Segment {
    pacer: Option<Pacer>,
    steps0: u64,
    sim_t0: f64,
    wall0_ns: u64,
    rtf: f64,
}

impl<I: PlantIo> PlantLoop<I> {
    pub fn new(settings: PlantSettings, sim: Simulation<AnyRoad>, io: I, name: &str, log: Sender<LogLine>) -> Self {
        let window = WindowRms::new(window_len(&settings));
        let topic_road_fresh = settings.road.source == RoadSource::Topic;
        let last_publish_index = publish_index(&settings, sim.time());
        let wall_mode = !settings.sim_time;
        PlantLoop {
            settings,
            sim,
            io,
            window,
            time_base_ns: 0,
            system_clock: realtime_offset_ns,
            frame_id: "base_link".into(),
            name: name.to_string(),
            last_publish_index,
            actuator: [0.0; 2],
            actuator_time: None,
            topic_road_fresh,
            counters: Counters::default(),
            log,
            last_clock_ns: 0,
            // Until the loop starts: Unix time in wall-clock mode, 0 in sim time.
            clock: Arc::new(SharedClock { ros_ns: AtomicU64::new(if wall_mode { wall_ns() } else { 0 }), sim_ns: AtomicU64::new(0) }),
        }
    }

    /// The node's clocks, updated every tick.
    pub fn clock(&self) -> Arc<SharedClock> {
        Arc::clone(&self.clock)
    }

    /// The transport (to finish setting it up before the loop runs).
    pub fn io_mut(&mut self) -> &mut I {
        &mut self.io
    }

    pub fn simulation(&self) -> &Simulation<AnyRoad> {
        &self.sim
    }

    fn say(&self, level: Level, text: String) {
        let _ = self.log.send(LogLine { level, text });
    }

    fn stamp(&self, t: f64) -> Time {
        let ns = self.time_base_ns + (t * 1e9).round() as u64;
        Time { sec: (ns / 1_000_000_000) as i32, nanosec: (ns % 1_000_000_000) as u32 }
    }

    /// A message stamp as simulated time.
    fn sim_time_of(&self, stamp: &Time) -> f64 {
        let ns = stamp.sec as i128 * 1_000_000_000 + stamp.nanosec as i128 - self.time_base_ns as i128;
        ns as f64 * 1e-9
    }

    fn apply(&mut self, r: Retune) {
        let old = std::mem::replace(&mut self.settings, r.settings);
        let changed = super::params::changed(&old, &self.settings);
        if !changed.is_empty() {
            let ev = super::params::event(&self.name, self.stamp(self.sim.time()), Vec::new(), changed);
            self.io.record_parameter_event(&ev);
        }
        let new = &self.settings;
        if old.params != new.params {
            self.sim.set_params(new.params);
        }
        if old.rate_hz != new.rate_hz {
            self.sim.set_dt(new.dt());
        }
        if old.publish_rate_hz != new.publish_rate_hz {
            self.last_publish_index = publish_index(new, self.sim.time());
        }
        if old.rate_hz != new.rate_hz || old.rms_window_s != new.rms_window_s {
            self.window.resize(window_len(new));
        }
        if let Some(mut road) = r.road {
            use crate::road::Road;
            road.prepare(self.sim.time());
            self.sim.road = road;
            self.topic_road_fresh = new.road.source == RoadSource::Topic;
        }
    }

    /// Take every waiting road sample and actuator force (if `look`: the transport may know
    /// there are none); true if one was accepted. Applies the actuator timeout either way.
    fn take_inputs(&mut self, look: bool) -> bool {
        let mut accepted = false;
        while let Some(m) = if look { self.io.take_road() } else { None } {
            if self.settings.road.source != RoadSource::Topic {
                self.counters.road_ignored_not_topic += 1;
                continue;
            }
            if !(m.front.is_finite() && (!m.has_rear || m.rear.is_finite())) {
                self.counters.road_rejected_nonfinite += 1;
                continue;
            }
            let t = self.sim_time_of(&m.header.stamp);
            if self.topic_road_fresh {
                // The first sample decides whether the rear is given or the delayed front.
                self.topic_road_fresh = false;
                let delay = crate::road::wheelbase_delay(self.settings.params.vehicle.wheelbase(), self.settings.speed);
                self.sim.road = AnyRoad::Profile(ProfileRoad::streaming(delay, m.has_rear));
            }
            let ok = match &mut self.sim.road {
                AnyRoad::Profile(p) => p.push(t, m.front, m.has_rear.then_some(m.rear)),
                _ => false,
            };
            if ok {
                accepted = true;
            } else {
                self.counters.road_rejected_out_of_order += 1;
            }
        }
        while let Some(a) = if look { self.io.take_actuator() } else { None } {
            if !(a.front.is_finite() && a.rear.is_finite()) {
                self.counters.actuator_rejected_nonfinite += 1;
                continue;
            }
            self.actuator = [a.front, a.rear];
            self.actuator_time = Some(self.sim.time());
            accepted = true;
        }
        let timeout = self.settings.actuator_timeout_s;
        let expired = match self.actuator_time {
            None => true,
            Some(t0) => timeout > 0.0 && self.sim.time() - t0 > timeout,
        };
        self.sim.set_actuator(if expired { [0.0; 2] } else { self.actuator });
        accepted
    }

    /// One integration step, and the messages due at its time.
    fn step_once(&mut self) -> bool {
        match self.sim.step() {
            Ok(s) => {
                self.window.push(&s.indicators);
                let idx = publish_index(&self.settings, s.t);
                if idx != self.last_publish_index {
                    self.last_publish_index = idx;
                    self.publish(&s);
                }
                true
            }
            Err(e) => {
                self.counters.integration_faults += 1;
                let msg = format!("integration failed at t = {:.6} s: {e}", self.sim.time());
                if self.counters.last_fault != msg {
                    self.say(Level::Error, msg.clone());
                }
                self.counters.last_fault = msg;
                false
            }
        }
    }

    fn publish(&mut self, s: &Sample) {
        use crate::recorder::messages::{metrics_msg, state_msg};
        let header = Header { stamp: self.stamp(s.t), frame_id: self.frame_id.clone() };
        let kind = self.settings.params.kind;
        let window_s = self.window.len() as f64 * self.sim.dt();
        let m = metrics_msg(s, kind, header.clone(), &self.window.rms(), window_s);
        let st = state_msg(s, kind, header);
        let stamp = st.header.stamp.clone();
        // State first: it is what a controller closing the loop waits for (RustDDS sends the
        // writes in order from its event thread).
        let mut errs = 0;
        errs += self.io.publish_state(st).is_err() as u64;
        errs += self.io.publish_metrics(m).is_err() as u64;
        if self.settings.sim_time {
            // As fast as possible, /clock goes out at most once per wall millisecond: its
            // consumers only follow time, and at 1000x real time every sample would triple the
            // DDS writes. Paced sim time publishes it with every metrics message.
            let fast = self.settings.real_time_factor == 0.0;
            let now = if fast { monotonic_ns() } else { 0 };
            if !fast || now >= self.last_clock_ns + 1_000_000 {
                self.last_clock_ns = now;
                errs += self.io.publish_clock(stamp).is_err() as u64;
            }
        }
        self.counters.publish_errors += errs;
    }

    /// Wall-clock mode: stamps are ROS time, i.e. the system clock, while the loop is paced on
    /// CLOCK_MONOTONIC. The two part when the system clock is slewed (NTP: up to 0.5 ms/s) or
    /// stepped, so the mapping sim time -> Unix time is re-read every tick. Otherwise stamps
    /// drift from other nodes' `now()`, and road samples stamped by them would be applied off
    /// their time by as much. The mapping moves only when it is off by more than
    /// `FOLLOW_TOLERANCE_NS`: each reading of the offset has microseconds of noise, and stamps
    /// should stay exact multiples of the period between real corrections.
    fn follow_system_clock(&mut self, seg: &Segment) {
        const FOLLOW_TOLERANCE_NS: i64 = 100_000;
        if let Some(offset) = (self.system_clock)() {
            let mono_at_sim_zero = seg.wall0_ns as i64 - (seg.sim_t0 * 1e9).round() as i64;
            let base = (mono_at_sim_zero + offset).max(0);
            if (base - self.time_base_ns as i64).abs() > FOLLOW_TOLERANCE_NS {
                self.time_base_ns = base as u64;
            }
        }
    }

    /// Has the run reached `stop_after_s` (0: never)?
    fn stop_time_reached(&self) -> bool {
        let stop_after = self.settings.stop_after_s;
        stop_after > 0.0 && self.sim.time() >= stop_after - 0.5 * self.sim.dt()
    }

    fn segment(&self, now_ns: u64) -> Segment {
        let s = &self.settings;
        let rtf = if s.sim_time { s.real_time_factor } else { 1.0 };
        let pacer = (rtf > 0.0).then(|| Pacer::new(s.dt() / rtf, now_ns));
        Segment { pacer, steps0: self.sim.steps(), sim_t0: self.sim.time(), wall0_ns: now_ns, rtf }
    }

    /// Run until `stop` is set or `stop_after_s` of simulated time have passed.
    pub fn run(&mut self, retunes: &Receiver<Retune>, stop: &AtomicBool) -> Summary {
        tight_timer_slack();
        let start_ns = monotonic_ns();
        let mut seg = self.segment(start_ns);
        if !self.settings.sim_time {
            // Fallback if the offset cannot be read cleanly; integer ns (f64 loses ~256 ns here).
            self.time_base_ns = wall_ns().saturating_sub((self.sim.time() * 1e9).round() as u64);
            self.follow_system_clock(&seg);
        }
        self.clock.ros_ns.store(self.time_base_ns, Ordering::Relaxed);
        let declared = super::params::event(&self.name, self.stamp(self.sim.time()), super::params::all(&self.settings), Vec::new());
        self.io.record_parameter_event(&declared);
        let mut hist = Histogram::default();
        let mut diag_window = Window::default();
        let mut last_wake: Option<u64> = None;
        let mut next_diag = start_ns + 1_000_000_000;
        let mut next_status = start_ns + secs_ns(self.settings.status_period_s);
        let (mut diag_overruns0, mut diag_rejected0) = (0, 0);
        let (mut rtf_sim0, mut rtf_wall0) = (self.sim.time(), start_ns);
        let mut measured_rtf = 0.0;
        let mut last_drift = None;
        self.publish_diagnostics_now(&mut diag_window, 0, 0, None, 0.0);
        loop {
            if stop.load(Ordering::Relaxed) {
                break;
            }
            if self.stop_time_reached() {
                break;
            }
            let now = match &mut seg.pacer {
                Some(p) => {
                    // An input accepted before the deadline runs the step due at that deadline at
                    // once (never more than that one step ahead of the pace): a road sample or a
                    // force reaches `state` without waiting for the tick. Its messages carry the
                    // step's own time, at most one period ahead of the clock.
                    let deadline = p.next_deadline();
                    let due = seg.steps0 + p.next_index();
                    while self.io.wait(deadline) == Wake::Input {
                        let look = self.io.inputs_waiting();
                        if self.take_inputs(look) && self.sim.steps() + 1 == due && !self.stop_time_reached() {
                            self.counters.early_steps += 1;
                            self.step_once();
                        }
                    }
                    let tick = p.tick();
                    hist.push(tick.lateness_ns);
                    diag_window.push(tick.lateness_ns, last_wake.map(|w| tick.now_ns - w));
                    last_wake = Some(tick.now_ns);
                    self.counters.ticks += 1;
                    self.counters.overruns += tick.missed;
                    let mut changed = false;
                    while let Ok(r) = retunes.try_recv() {
                        let (rate, rtf) = (self.settings.rate_hz, self.settings.real_time_factor);
                        self.apply(r);
                        changed |= rate != self.settings.rate_hz || rtf != self.settings.real_time_factor;
                    }
                    // A new step or pace re-bases the deadlines here (this tick is tick 0 of them).
                    let index = if changed {
                        seg = self.segment(tick.now_ns);
                        last_wake = None;
                        0
                    } else {
                        tick.index
                    };
                    if !self.settings.sim_time {
                        self.follow_system_clock(&seg);
                    }
                    let look = self.io.inputs_waiting();
                    self.take_inputs(look);
                    let target = seg.steps0 + index;
                    while self.sim.steps() < target {
                        if !self.step_once() {
                            break;
                        }
                        if self.stop_time_reached() {
                            break;
                        }
                    }
                    let drift = (self.sim.time() - seg.sim_t0) - (tick.now_ns - seg.wall0_ns) as f64 * 1e-9 * seg.rtf;
                    last_drift = Some(drift);
                    monotonic_ns()
                }
                None => {
                    // As fast as possible: inputs and retunes every 64 steps.
                    while let Ok(r) = retunes.try_recv() {
                        let rtf = self.settings.real_time_factor;
                        self.apply(r);
                        if rtf != self.settings.real_time_factor {
                            seg = self.segment(monotonic_ns());
                        }
                    }
                    self.take_inputs(true);
                    for _ in 0..64 {
                        if !self.step_once() {
                            break;
                        }
                        if self.stop_time_reached() {
                            break;
                        }
                    }
                    self.counters.ticks += 1;
                    last_drift = None;
                    monotonic_ns()
                }
            };
            let sim_ns = (self.sim.time() * 1e9).round() as u64;
            self.clock.sim_ns.store(sim_ns, Ordering::Relaxed);
            self.clock.ros_ns.store(self.time_base_ns + sim_ns, Ordering::Relaxed);
            if now >= next_diag {
                let wall = (now - rtf_wall0) as f64 * 1e-9;
                measured_rtf = (self.sim.time() - rtf_sim0) / wall;
                rtf_sim0 = self.sim.time();
                rtf_wall0 = now;
                let c = &self.counters;
                let rejected = c.road_rejected_nonfinite + c.road_rejected_out_of_order + c.actuator_rejected_nonfinite;
                let overruns = c.overruns;
                self.publish_diagnostics_now(&mut diag_window, overruns - diag_overruns0, rejected - diag_rejected0, last_drift, measured_rtf);
                diag_overruns0 = overruns;
                diag_rejected0 = rejected;
                next_diag = now + 1_000_000_000;
            }
            if self.settings.status_period_s > 0.0 && now >= next_status {
                self.say(
                    Level::Info,
                    format!(
                        "t = {:.3} s, real-time factor {:.3}, body accel RMS {:.4} m/s^2 over {:.2} s, overruns {}",
                        self.sim.time(),
                        measured_rtf,
                        self.window.rms().bva,
                        self.window.len() as f64 * self.sim.dt(),
                        self.counters.overruns
                    ),
                );
                next_status = now + secs_ns(self.settings.status_period_s);
            }
        }
        let end = monotonic_ns();
        let c = &self.counters;
        let wall = (end - start_ns) as f64 * 1e-9;
        Summary {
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
            road_rejected: c.road_rejected_nonfinite + c.road_rejected_out_of_order,
            publish_errors: c.publish_errors,
        }
    }

    fn publish_diagnostics_now(&mut self, w: &mut Window, overruns: u64, rejected: u64, drift: Option<f64>, rtf: f64) {
        self.counters.sink_dropped = self.io.sink_dropped();
        let sink_error = self.io.sink_error().unwrap_or_default();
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
        };
        let d = diagnostics::report(header, &snap, w, overruns, rejected);
        if self.io.publish_diagnostics(&d).is_err() {
            self.counters.publish_errors += 1;
        }
    }
}

/// Publication slot of time `t`; the tolerance keeps `k/publish_rate_hz` in slot k despite rounding.
fn publish_index(s: &PlantSettings, t: f64) -> u64 {
    (t * s.publish_rate_hz + 1e-6).floor() as u64
}

fn secs_ns(s: f64) -> u64 {
    (s.max(0.0) * 1e9) as u64
}

fn window_len(s: &PlantSettings) -> usize {
    (s.rms_window_s * s.rate_hz).round().max(1.0) as usize
}

fn mode_name(s: &PlantSettings) -> String {
    match (s.sim_time, s.real_time_factor) {
        (false, _) => "wall clock".into(),
        (true, r) if r == 0.0 => "sim time, as fast as possible".into(),
        (true, r) => format!("sim time x{r}"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::run_rms;
    use std::sync::mpsc::channel;

    #[derive(Default)]
    struct FakeIo {
        metrics: Vec<Metrics>,
        states: Vec<State>,
        clocks: Vec<Time>,
        road: Vec<RoadProfile>,
        actuator: Vec<ActuatorForce>,
        /// (states published, road sample that arrives in the first wait after that many)
        arrivals: Vec<(usize, RoadProfile)>,
        /// (deadline, states published so far) at each wait call
        waits: Vec<(u64, usize)>,
        /// Indices of the wait calls that delivered an arrival.
        delivered: Vec<usize>,
    }

    impl PlantIo for FakeIo {
        fn wait(&mut self, deadline_ns: u64) -> Wake {
            // Keyed to the plant's progress, not to call counts: a late tick (a loaded machine)
            // merges deadlines and would shift every call index after it.
            let call = self.waits.len();
            self.waits.push((deadline_ns, self.states.len()));
            if let Some(i) = self.arrivals.iter().position(|(n, _)| self.states.len() >= *n) {
                let (_, m) = self.arrivals.remove(i);
                self.road.push(m);
                self.delivered.push(call);
                return Wake::Input;
            }
            sleep_to_deadline(deadline_ns)
        }
        fn publish_metrics(&mut self, m: Metrics) -> Result<(), String> {
            self.metrics.push(m);
            Ok(())
        }
        fn publish_state(&mut self, s: State) -> Result<(), String> {
            self.states.push(s);
            Ok(())
        }
        fn publish_clock(&mut self, t: Time) -> Result<(), String> {
            self.clocks.push(t);
            Ok(())
        }
        fn publish_diagnostics(&mut self, _: &DiagnosticArray) -> Result<(), String> {
            Ok(())
        }
        fn take_road(&mut self) -> Option<RoadProfile> {
            self.road.pop()
        }
        fn take_actuator(&mut self) -> Option<ActuatorForce> {
            self.actuator.pop()
        }
    }

    fn fast(stop_after: f64) -> PlantSettings {
        PlantSettings { sim_time: true, real_time_factor: 0.0, stop_after_s: stop_after, status_period_s: 0.0, ..Default::default() }
    }

    #[test]
    fn sim_time_run_equals_the_batch_run_sample_for_sample() {
        // Independent truth: the batch tools' run_rms on RunSpec::build of the same settings.
        let s = fast(20.0);
        let mut reference = s.run_spec(None).unwrap().build();
        let want = run_rms(&mut reference, 20.0, 0.0).unwrap();
        let (log, _rx) = channel();
        let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), FakeIo::default(), "t", log);
        let (_tx, rx) = channel();
        let sum = lp.run(&rx, &AtomicBool::new(false));
        assert_eq!(sum.steps, 20_000);
        assert_eq!(lp.simulation().state(), reference.state());
        // 100 Hz of 20 s, stamped in sim time; /clock at most once per wall millisecond.
        assert_eq!(lp.io.metrics.len(), 2000);
        assert!(!lp.io.clocks.is_empty() && lp.io.clocks.len() <= 2000);
        assert_eq!(crate::interface::seconds(&lp.io.metrics[1999].header.stamp), 20.0);
        let last = lp.io.metrics.last().unwrap();
        // The 5 s window RMS is bounded by the whole-run RMS scale (same signal).
        assert!(last.body_vertical_accel_rms > 0.2 * want.rms.bva && last.body_vertical_accel_rms < 5.0 * want.rms.bva);
        assert!((last.rms_window - 5.0).abs() < 1e-9);
    }

    #[test]
    fn bad_road_samples_are_refused_and_counted() {
        let mut s = fast(0.01);
        s.road.source = RoadSource::Topic;
        let (log, _rx) = channel();
        let mut io = FakeIo::default();
        let mk = |t: f64, z: f64| RoadProfile { header: Header { stamp: crate::interface::stamp(t), frame_id: String::new() }, front: z, rear: 0.0, has_rear: false };
        // pop() takes from the back: order of arrival is reversed here.
        io.road = vec![mk(0.002, 0.05), mk(0.001, f64::NAN), mk(0.003, 0.01), mk(0.0, 0.01)];
        let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), io, "t", log);
        let (_tx, rx) = channel();
        let sum = lp.run(&rx, &AtomicBool::new(false));
        assert_eq!(lp.counters.road_rejected_nonfinite, 1);
        assert_eq!(lp.counters.road_rejected_out_of_order, 1);
        assert_eq!(sum.road_rejected, 2);
        // Holds the newest accepted sample (0.01 m at 3 ms) at 10 ms.
        assert_eq!(lp.io.states.last().unwrap().front_road_z, 0.01);
    }

    #[test]
    fn an_input_before_the_deadline_runs_that_step_at_once_and_only_that_one() {
        // Paced sim time, 1 kHz, road from the topic, a state per step.
        let mut s = fast(0.01);
        s.real_time_factor = 1.0;
        s.road.source = RoadSource::Topic;
        s.publish_rate_hz = 1000.0;
        let (log, _rx) = channel();
        let mk = |t: f64, z: f64| RoadProfile { header: Header { stamp: crate::interface::stamp(t), frame_id: String::new() }, front: z, rear: 0.0, has_rear: false };
        // A sample arrives while the loop waits with 3 steps done, a second one in the next wait
        // (both stamped in the plant's past: the newest one holds).
        let io = FakeIo { arrivals: vec![(3, mk(0.0001, 0.02)), (3, mk(0.0002, 0.03))], ..Default::default() };
        let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), io, "t", log);
        let (_tx, rx) = channel();
        let sum = lp.run(&rx, &AtomicBool::new(false));
        let (w, d) = (&lp.io.waits, &lp.io.delivered);
        assert_eq!(sum.steps, 10);
        let (a, b) = (d[0], d[1]);
        assert_eq!(b, a + 1, "{w:?}");
        let done = w[a].1;
        // The first sample ran the step due at that deadline inside the wait ...
        assert_eq!((w[b].0, w[b].1), (w[a].0, done + 1), "{w:?}");
        // ... the second one, in the same period, did not run another (one step ahead at most).
        assert_eq!((w[b + 1].0, w[b + 1].1), (w[a].0, done + 1), "{w:?}");
        assert_eq!(lp.counters.early_steps, 1);
        let st = &lp.io.states;
        assert_eq!(crate::interface::seconds(&st[done].header.stamp), (done + 1) as f64 * 0.001);
        assert_eq!(st[done].front_road_z, 0.02);
        assert_eq!(st[done + 1].front_road_z, 0.03);
        assert_eq!(st.len(), 10);
    }

    #[test]
    fn wall_clock_stamps_follow_a_step_of_the_system_clock() {
        use std::sync::atomic::AtomicU64;
        static READS: AtomicU64 = AtomicU64::new(0);
        // The system clock steps 50 ms ahead after 100 reads (about 0.1 s into the run).
        fn stepping_clock() -> Option<i64> {
            let jump = if READS.fetch_add(1, Ordering::Relaxed) >= 100 { 50_000_000 } else { 0 };
            realtime_offset_ns().map(|o| o + jump)
        }
        let mut s = fast(0.3);
        s.sim_time = false;
        s.publish_rate_hz = 1000.0;
        s.road.source = RoadSource::Topic;
        let (log, _rx) = channel();
        let start_wall = wall_ns();
        let at = |ns: u64| Time { sec: (ns / 1_000_000_000) as i32, nanosec: (ns % 1_000_000_000) as u32 };
        let sample = |ns: u64, z: f64| RoadProfile { header: Header { stamp: at(ns), frame_id: String::new() }, front: z, rear: 0.0, has_rear: false };
        // Road samples from a sender on the same system clock: 0.01 m stamped 0.05 s into the
        // run, before the step; 0.04 m stamped 0.2 s into it on the stepped clock, arriving then
        // (after 50 and 200 published states).
        let io = FakeIo {
            arrivals: vec![(50, sample(start_wall + 50_000_000, 0.01)), (200, sample(start_wall + 250_000_000, 0.04))],
            ..Default::default()
        };
        let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), io, "t", log);
        lp.system_clock = stepping_clock;
        let (_tx, rx) = channel();
        lp.run(&rx, &AtomicBool::new(false));
        let ns = |st: &State| st.header.stamp.sec as i64 * 1_000_000_000 + st.header.stamp.nanosec as i64;
        let st = &lp.io.states;
        assert_eq!(st.len(), 300);
        // First stamp: the system clock at the start, plus the first step.
        assert!((ns(&st[0]) - start_wall as i64 - 1_000_000).abs() < 5_000_000, "{}", ns(&st[0]) - start_wall as i64);
        // Steps 1 ms apart but one, which carries the 50 ms step of the clock.
        let d: Vec<i64> = st.windows(2).map(|w| ns(&w[1]) - ns(&w[0])).collect();
        let jumps: Vec<&i64> = d.iter().filter(|x| (**x - 1_000_000).abs() > 100_000).collect();
        assert_eq!(jumps.len(), 1, "{jumps:?}");
        assert!((jumps[0] - 51_000_000).abs() < 100_000, "{jumps:?}");
        // The second sample applies from about when it arrived. On a time base fixed at the start
        // it would lie 50 ms in the plant's future: ~50 states interpolated towards it.
        let between = st.iter().filter(|x| x.front_road_z > 0.01 && x.front_road_z < 0.04).count();
        assert!(between <= 5, "{between} states between the samples");
        assert_eq!(st.last().unwrap().front_road_z, 0.04);
    }

    #[test]
    fn actuator_force_is_applied_then_times_out() {
        let mut s = fast(0.5);
        s.road.source = RoadSource::Harmonic;
        s.road.amplitude = 0.0;
        s.actuator_timeout_s = 0.1;
        let (log, _rx) = channel();
        let mut io = FakeIo::default();
        io.actuator = vec![ActuatorForce { header: Header::default(), front: 1000.0, rear: 1000.0 }];
        let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), io, "t", log);
        let (_tx, rx) = channel();
        lp.run(&rx, &AtomicBool::new(false));
        let st = &lp.io.states;
        // Taken before the first 64-step batch; applied until 0.1 s, zero after.
        assert_eq!(st[5].front_actuator_force, 1000.0);
        assert_eq!(st.last().unwrap().front_actuator_force, 0.0);
        // Pushing the suspension apart lifts the body on a flat road.
        assert!(st[10].body_z > 0.0, "{}", st[10].body_z);
    }

    #[test]
    fn rate_change_mid_run_keeps_time_continuous() {
        // Paced sim time at 50x; the retune (1000 -> 500 Hz) is applied at the first tick.
        let mut s = fast(0.6);
        s.real_time_factor = 50.0;
        let (log, _rx) = channel();
        let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), FakeIo::default(), "t", log);
        let (tx, rx) = channel();
        let mut next = s.clone();
        next.rate_hz = 500.0;
        tx.send(Retune { settings: next, road: None }).unwrap();
        let sum = lp.run(&rx, &AtomicBool::new(false));
        assert_eq!(sum.rate_hz, 500.0);
        assert!((sum.sim_time_s - 0.6).abs() < 1e-9, "{}", sum.sim_time_s);
        let t: Vec<f64> = lp.io.metrics.iter().map(|m| crate::interface::seconds(&m.header.stamp)).collect();
        assert_eq!(t.len(), 60);
        assert!(t.windows(2).all(|w| (w[1] - w[0] - 0.01).abs() < 1e-6), "{t:?}");
    }

    #[test]
    fn road_built_mid_run_is_the_road_of_a_run_from_the_start() {
        use crate::road::Road;
        let s = PlantSettings::default();
        // Truth: the road as a run prepares it, step by step from t = 0.
        let mut a = build_road(&s, None).unwrap();
        for k in 1..=100_000u64 {
            a.prepare(k as f64 * 1e-3);
        }
        let mut b = build_road(&s, None).unwrap();
        catch_up(&mut b, 99.99);
        b.prepare(100.0);
        for t in [99.999, 100.0] {
            assert_eq!(a.heights(t), b.heights(t), "t = {t}");
        }
    }

    #[test]
    fn pacer_deadlines_do_not_drift() {
        let p = Pacer::new(1.0 / 3000.0, 0);
        assert_eq!(p.deadline(3_000_000), 1_000_000_000_000);
        let mut p = Pacer::new(0.001, monotonic_ns());
        let mut last = 0;
        for _ in 0..20 {
            let t = p.wait();
            assert!(t.index > last);
            last = t.index;
        }
    }
}
