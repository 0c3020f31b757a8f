//! The live plant loop: integrates the plant on absolute deadlines (no drift; a late tick
//! integrates every step it missed and counts the overruns), in wall-clock mode or in sim time
//! paced by `real_time_factor` (0: as fast as possible) with `/clock`; takes road and actuator
//! inputs as they arrive, publishes state and metrics, reports its health, and copies every
//! message to a tap (the recorder).
//!
//! Transport-free: messages go through a [`Transport`] (DDS in `ros::dds_io`, or `()` for a
//! plant nobody talks to), changes arrive as [`Retune`]s on a channel, log lines leave on one.
//! Nothing here blocks except the transport's deadline wait. The same loop runs scripted
//! (`apply`, `step`: recordings of simulated runs, tests, benches) and live (`run`: the node).
//!
//! - [`io`]: the narrow hooks (transport, changes, log lines, shared clocks).
//! - [`road`]: the roads of a running plant.
//! - `inputs`: taking and validating road samples and actuator forces.
//! - `publish`: one step and the messages due at its time.
//! - `run`: pacing, the two free-running modes, the exit statistics.
//! - [`health`]: lateness statistics, counters and `/diagnostics`.

mod control;
mod faults;
pub mod health;
mod inputs;
mod lockstep;
#[cfg(test)]
mod lockstep_tests;
pub mod refusals;
pub mod io;
mod publish;
mod standard;
pub mod road;
mod run;
#[cfg(test)]
mod tests;

pub use io::{sleep_to_deadline, Level, LogLine, PublishFailed, Retune, SharedClock, Standard, Transport, Undecodable, Wake, WriteStalls};
pub use road::{build_road, catch_up, initial_simulation};
pub use run::LoopStats;
pub use control::{Answer, Command, Done, Forces, Reply, RunState, MAX_STEP_PERIODS};
pub use lockstep::LockstepStats;

use crate::clock::{realtime_offset_ns, wall_ns};
use crate::config::{Affects, PlantSettings, RoadSource, SyncMode};
use crate::interface::{parameters, RoadInput, Tap, Time, TopicNames};
use crate::metrics::ride::RideAccumulator;
use crate::metrics::stream::StreamSettings;
use crate::metrics::WindowRms;
use crate::road::{AnyRoad, Road, RoadSamples};
use crate::sim::Simulation;
use health::Counters;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::mpsc::Sender;
use std::sync::Arc;

/// How the loop is being driven, which decides what a publication includes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Pace {
    /// Step by step by its owner (`step`): every publication goes out whole.
    Driven,
    /// Paced on deadlines (wall clock, or sim time at a real-time factor).
    Paced,
    /// Sim time as fast as possible: `/clock` is thinned to once per wall millisecond.
    Fast,
    /// Lockstep with a controller: every publication whole, nothing late.
    Lockstep,
}

pub struct PlantLoop<T: Transport> {
    settings: PlantSettings,
    sim: Simulation<AnyRoad>,
    transport: T,
    /// Where a copy of every message goes (the recorder), if anywhere.
    tap: Option<Box<dyn Tap>>,
    names: TopicNames,
    window: WindowRms,
    /// ISO 2631-1 comfort and road holding over the same window (model section 12).
    ride: Option<RideAccumulator>,
    /// Stamps are `time_base_ns + sim time`: 0 in sim time; in wall-clock mode the Unix time of
    /// sim time 0 as the system clock has it now (re-read every tick, see `follow_system_clock`).
    time_base_ns: u64,
    /// CLOCK_REALTIME - CLOCK_MONOTONIC (tests replace it to step the system clock).
    system_clock: fn() -> Option<i64>,
    frame_id: String,
    /// The node's fully qualified name (parameter events, diagnostics).
    name: String,
    /// Index `floor(t publish_rate_hz)` of the last publication: one message per index change.
    last_publish_index: u64,
    actuator: [f64; 2],
    actuator_time: Option<f64>,
    topic_road_fresh: bool,
    counters: Counters,
    log: Sender<LogLine>,
    pace: Pace,
    /// Road heights of the steps not yet recorded (`~/road_input`).
    road_input: RoadInput,
    /// Steps in a row that could not be integrated (see `faults`).
    consecutive_faults: u32,
    /// The pace must start afresh at the next tick (after a reset: no catch-up burst).
    rebase_pace: bool,
    /// Monotonic time of the last /clock in as-fast-as-possible mode, ns.
    last_clock_ns: u64,
    /// The node's clocks, for other threads (parameter-event stamps, road catch-up).
    clock: Arc<SharedClock>,
    /// Running, paused, or inactive (a managed node): see `control`.
    run_state: RunState,
    /// The lockstep gate, when `sync` is lockstep.
    gate: Option<lockstep::Gate>,
    /// Samples of a `file` road, to build it again from t = 0 on a reset.
    road_samples: Option<Arc<RoadSamples>>,
    /// Resets (`~/reset`) so far.
    resets: u32,
    /// The standard interfaces' frames and what they carry between publications.
    standard: standard::StandardOut,
}

impl<T: Transport> PlantLoop<T> {
    /// A loop over `sim` (built from `settings`, e.g. by [`initial_simulation`]) that speaks on
    /// `names` through `transport` as node `name`.
    pub fn new(settings: PlantSettings, sim: Simulation<AnyRoad>, transport: T, names: TopicNames, name: &str, log: Sender<LogLine>) -> Self {
        let window = WindowRms::new(window_len(&settings));
        let ride = ride_window(&settings);
        let topic_road_fresh = settings.road.source == RoadSource::Topic;
        let last_publish_index = publish_index(&settings, sim.time());
        let wall_mode = !settings.sim_time;
        let gate = (settings.sync.mode == SyncMode::Lockstep).then(|| lockstep::Gate::new(&settings));
        let settings_standard_prefix = settings.standard.frame_prefix.clone();
        PlantLoop {
            settings,
            sim,
            transport,
            tap: None,
            names,
            window,
            ride,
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
            pace: Pace::Driven,
            road_input: RoadInput::default(),
            consecutive_faults: 0,
            rebase_pace: false,
            last_clock_ns: 0,
            // Until the loop starts: Unix time in wall-clock mode, 0 in sim time.
            clock: Arc::new(SharedClock { ros_ns: AtomicU64::new(if wall_mode { wall_ns() } else { 0 }), sim_ns: AtomicU64::new(0) }),
            run_state: RunState::Running,
            gate,
            road_samples: None,
            resets: 0,
            standard: standard::StandardOut::new(&settings_standard_prefix, name),
        }
    }

    /// The samples of the `file` road the loop was built with (a reset builds the road again).
    pub fn set_road_samples(&mut self, samples: Option<Arc<RoadSamples>>) {
        self.road_samples = samples;
    }

    /// Share the clocks in `clock` (those of a node that outlives this loop) from now on.
    pub fn use_clock(&mut self, clock: Arc<SharedClock>) {
        clock.ros_ns.store(self.clock.ros_ns.load(Ordering::Relaxed), Ordering::Relaxed);
        clock.sim_ns.store(self.clock.sim_ns.load(Ordering::Relaxed), Ordering::Relaxed);
        self.clock = clock;
    }

    /// Copy every message published or taken, and every parameter event, to `tap`.
    pub fn set_tap(&mut self, tap: Box<dyn Tap>) {
        self.tap = Some(tap);
    }

    /// The node's clocks, updated every tick.
    pub fn clock(&self) -> Arc<SharedClock> {
        Arc::clone(&self.clock)
    }

    /// The transport (to finish setting it up before the loop runs).
    pub fn transport_mut(&mut self) -> &mut T {
        &mut self.transport
    }

    pub fn settings(&self) -> &PlantSettings {
        &self.settings
    }

    pub fn simulation(&self) -> &Simulation<AnyRoad> {
        &self.sim
    }

    pub fn counters(&self) -> &Counters {
        &self.counters
    }

    fn say(&self, level: Level, text: String) {
        let _ = self.log.send(LogLine { level, text });
    }

    fn stamp(&self, t: f64) -> Time {
        crate::interface::time_of_ns(self.time_base_ns + (t * 1e9).round() as u64)
    }

    /// A message stamp as simulated time.
    fn sim_time_of(&self, stamp: &Time) -> f64 {
        (crate::interface::time::signed_ns_of(stamp) - self.time_base_ns as i128) as f64 * 1e-9
    }

    /// Record the start-up parameter event (every parameter, as declared) at the current time,
    /// and the road height there (the first sample of `~/road_input`).
    pub fn declare(&mut self) {
        let ev = parameters::event(&self.name, self.stamp(self.sim.time()), parameters::all(&self.settings), Vec::new());
        self.tap_parameter_event(&ev);
        let s = self.sim.sample();
        self.note_road_input(s.t, s.inputs.road);
    }

    /// Apply a change now: the steps from here on run with it. Recorded as a parameter event
    /// stamped now (samples after it ran with the new values: what `analyze` splits on).
    pub fn apply(&mut self, r: Retune) {
        let Retune { change, road, samples } = r;
        if !change.is_empty() {
            let ev = parameters::event(&self.name, self.stamp(self.sim.time()), Vec::new(), parameters::changed(&change));
            self.tap_parameter_event(&ev);
        }
        let a = change.affects;
        if a.intersects(Affects::ROAD | Affects::STEP) {
            // The recorded road goes on in a new block from here.
            self.flush_road_input();
        }
        let old = std::mem::replace(&mut self.settings, change.settings);
        let new = &self.settings;
        if a.intersects(Affects::PLANT) {
            self.sim.set_params(new.params);
            if new.params.kind != old.params.kind {
                // Absorber joints come or go: robot_description is published again.
                self.standard.description_stale();
            }
        }
        if a.intersects(Affects::STEP) {
            self.sim.set_dt(new.dt());
        }
        if a.intersects(Affects::PUBLISH) {
            self.last_publish_index = publish_index(new, self.sim.time());
        }
        if a.intersects(Affects::WINDOW) {
            self.window.resize(window_len(new));
        }
        // The weighting filters are built for one step and the figures for one vehicle: a new
        // step or vehicle starts them afresh (an absorber retune keeps them going).
        let geometry = |s: &PlantSettings| (s.params.vehicle.ride_geometry(), s.dt().to_bits());
        if a.intersects(Affects::PLANT | Affects::STEP) && geometry(&old) != geometry(new) {
            self.ride = ride_window(new);
        } else if a.intersects(Affects::WINDOW) {
            if let Some(r) = self.ride.as_mut() {
                r.resize(window_len(new));
            }
        }
        if let Some(mut road) = road {
            self.road_samples = samples;
            road.prepare(self.sim.time());
            self.sim.road = road;
            self.counters.road_file_ended_at_s = None;
            self.topic_road_fresh = new.road.source == RoadSource::Topic;
        }
    }

    /// Has the run reached `stop_after_s` (0: never)?
    fn stop_time_reached(&self) -> bool {
        let stop_after = self.settings.stop_after_s;
        stop_after > 0.0 && self.sim.time() >= stop_after - 0.5 * self.sim.dt()
    }

    /// Note how the loop is driven; a recording tap waits for room (loses nothing) only where
    /// nothing is late: in sim time as fast as possible.
    fn set_pace(&mut self, pace: Pace) {
        if self.pace != pace {
            self.pace = pace;
            let lossless = matches!(pace, Pace::Fast | Pace::Lockstep);
            if let Some(t) = &mut self.tap {
                t.set_lossless(lossless);
            }
            self.transport.set_lossless(lossless);
        }
    }

    /// Publish the clocks of the newest step for other threads.
    fn share_clock(&self) {
        let sim_ns = (self.sim.time() * 1e9).round() as u64;
        self.clock.sim_ns.store(sim_ns, Ordering::Relaxed);
        self.clock.ros_ns.store(self.time_base_ns + sim_ns, Ordering::Relaxed);
    }
}

impl<T: Transport> Drop for PlantLoop<T> {
    /// The last road heights reach the recording before the tap goes.
    fn drop(&mut self) {
        self.flush_road_input();
    }
}

/// Publication slot of time `t`; the tolerance keeps `k/publish_rate_hz` in slot k despite rounding.
fn publish_index(s: &PlantSettings, t: f64) -> u64 {
    (t * s.publish_rate_hz + 1e-6).floor() as u64
}

fn secs_ns(s: f64) -> u64 {
    (s.max(0.0) * 1e9) as u64
}

/// The ride figures' sliding window (`None` if the accumulators refuse the settings).
fn ride_window(s: &PlantSettings) -> Option<RideAccumulator> {
    RideAccumulator::new(&s.params.vehicle.ride_geometry(), &StreamSettings::sliding(s.dt(), window_len(s))).ok()
}

fn window_len(s: &PlantSettings) -> usize {
    (s.rms_window_s * s.rate_hz).round().max(1.0) as usize
}

fn mode_name(s: &PlantSettings) -> String {
    if s.sync.mode == SyncMode::Lockstep {
        return format!("sim time, lockstep in {} s periods", s.sync.period_s);
    }
    match (s.sim_time, s.real_time_factor) {
        (false, _) => "wall clock".into(),
        (true, r) if r == 0.0 => "sim time, as fast as possible".into(),
        (true, r) => format!("sim time x{r}"),
    }
}
