//! Tests of the loop with scripted transports.

use super::*;
use crate::clock::wall_ns;
use crate::config::table::{self, Typing};
use crate::config::ParamValue;
use crate::interface::{ActuatorForce, Header, Metrics, RoadProfile, State, Time};
use crate::sim::run_rms;
use ros2_interfaces_jazzy_serde::diagnostic_msgs::msg::DiagnosticArray;
use std::sync::atomic::AtomicBool;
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
    /// Level of every /diagnostics status.
    levels: Vec<u8>,
}

impl Transport for FakeIo {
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
    fn publish_metrics(&mut self, m: Metrics) -> Result<(), PublishFailed> {
        self.metrics.push(m);
        Ok(())
    }
    fn publish_state(&mut self, s: State) -> Result<(), PublishFailed> {
        self.states.push(s);
        Ok(())
    }
    fn publish_clock(&mut self, t: Time) -> Result<(), PublishFailed> {
        self.clocks.push(t);
        Ok(())
    }
    fn publish_diagnostics(&mut self, d: &DiagnosticArray) -> Result<(), PublishFailed> {
        self.levels.extend(d.status.iter().map(|s| s.level));
        Ok(())
    }
    fn take_road(&mut self) -> Option<RoadProfile> {
        self.road.pop()
    }
    fn take_actuator(&mut self) -> Option<ActuatorForce> {
        self.actuator.pop()
    }
}

fn names() -> TopicNames {
    TopicNames::resolve(|n| n.replace('~', "/t"))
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
    let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), FakeIo::default(), names(), "t", log);
    let (_tx, rx) = channel();
    let sum = lp.run(&rx, &AtomicBool::new(false));
    assert_eq!(sum.steps, 20_000);
    assert_eq!(lp.simulation().state(), reference.state());
    // 100 Hz of 20 s, stamped in sim time; /clock at most once per wall millisecond.
    assert_eq!(lp.transport.metrics.len(), 2000);
    assert!(!lp.transport.clocks.is_empty() && lp.transport.clocks.len() <= 2000);
    assert_eq!(crate::interface::seconds(&lp.transport.metrics[1999].header.stamp), 20.0);
    let last = lp.transport.metrics.last().unwrap();
    // The 5 s window RMS is bounded by the whole-run RMS scale (same signal).
    assert!(last.body_vertical_accel_rms > 0.2 * want.rms.bva && last.body_vertical_accel_rms < 5.0 * want.rms.bva);
    assert!((last.rms_window - 5.0).abs() < 1e-9);
}

/// The ride fields of `Metrics` are the figures of the last `rms_window_s` of samples (a
/// sliding window beside the windowed RMS), field by field in `RideSummary::NAMES` order.
#[test]
fn metrics_carry_the_ride_figures_of_the_window() {
    use crate::metrics::ride::{RideAccumulator, RideSummary};
    let s = fast(8.0);
    let mut reference = s.run_spec(None).unwrap().build();
    let n = (s.rms_window_s * s.rate_hz).round() as usize;
    let mut want = RideAccumulator::new(&s.params.vehicle.ride_geometry(), &crate::metrics::stream::StreamSettings::sliding(s.dt(), n)).unwrap();
    for _ in 0..8000 {
        want.push(&reference.step().unwrap().indicators);
    }
    let (log, _rx) = channel();
    let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), FakeIo::default(), names(), "t", log);
    let (_tx, rx) = channel();
    lp.run(&rx, &AtomicBool::new(false));
    let m = serde_json::to_value(lp.transport.metrics.last().unwrap()).unwrap();
    for (name, v) in RideSummary::NAMES.iter().zip(want.summary().values()) {
        assert_eq!(m[name].as_f64(), Some(v), "{name}");
    }
    assert!(m["bva_wk_rms"].as_f64().unwrap() > 0.0);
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
    let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), io, names(), "t", log);
    let (_tx, rx) = channel();
    let sum = lp.run(&rx, &AtomicBool::new(false));
    use crate::plant_loop::refusals::Refusal;
    assert_eq!(lp.counters.refusals.total(Refusal::RoadNonFinite), 1);
    assert_eq!(lp.counters.refusals.total(Refusal::RoadOutOfOrder), 1);
    assert_eq!(sum.road_rejected, 2);
    // Holds the newest accepted sample (0.01 m at 3 ms) at 10 ms.
    assert_eq!(lp.transport.states.last().unwrap().front_road_z, 0.01);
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
    let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), io, names(), "t", log);
    let (_tx, rx) = channel();
    let sum = lp.run(&rx, &AtomicBool::new(false));
    let (w, d) = (&lp.transport.waits, &lp.transport.delivered);
    assert_eq!(sum.steps, 10);
    let (a, b) = (d[0], d[1]);
    assert_eq!(b, a + 1, "{w:?}");
    let done = w[a].1;
    // The first sample ran the step due at that deadline inside the wait ...
    assert_eq!((w[b].0, w[b].1), (w[a].0, done + 1), "{w:?}");
    // ... the second one, in the same period, did not run another (one step ahead at most).
    assert_eq!((w[b + 1].0, w[b + 1].1), (w[a].0, done + 1), "{w:?}");
    assert_eq!(lp.counters.early_steps, 1);
    let st = &lp.transport.states;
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
    let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), io, names(), "t", log);
    lp.system_clock = stepping_clock;
    let (_tx, rx) = channel();
    lp.run(&rx, &AtomicBool::new(false));
    let ns = |st: &State| st.header.stamp.sec as i64 * 1_000_000_000 + st.header.stamp.nanosec as i64;
    let st = &lp.transport.states;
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
    let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), io, names(), "t", log);
    let (_tx, rx) = channel();
    lp.run(&rx, &AtomicBool::new(false));
    let st = &lp.transport.states;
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
    let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), FakeIo::default(), names(), "t", log);
    let (tx, rx) = channel();
    let change = table::change(&s, &[("rate_hz".into(), ParamValue::Double(500.0))], Typing::Strict, true).unwrap();
    tx.send(Command::Retune(Retune { change, road: None, samples: None })).unwrap();
    let sum = lp.run(&rx, &AtomicBool::new(false));
    assert_eq!(sum.rate_hz, 500.0);
    assert!((sum.sim_time_s - 0.6).abs() < 1e-9, "{}", sum.sim_time_s);
    let t: Vec<f64> = lp.transport.metrics.iter().map(|m| crate::interface::seconds(&m.header.stamp)).collect();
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

fn road_at(t: f64, z: f64) -> RoadProfile {
    RoadProfile { header: Header { stamp: crate::interface::stamp(t), frame_id: String::new() }, front: z, rear: 0.0, has_rear: false }
}

/// A driven plant on the topic road, `steps` steps, the inputs in `road` taken before each
/// step in order (arrival order = slice order).
fn drive_topic(settings: PlantSettings, road: Vec<(u64, RoadProfile)>, steps: u64) -> PlantLoop<FakeIo> {
    let mut s = settings;
    s.road.source = RoadSource::Topic;
    s.publish_rate_hz = s.rate_hz;
    let (log, _rx) = channel();
    let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), FakeIo::default(), names(), "t", log);
    let mut road = road.into_iter().peekable();
    for k in 0..steps {
        while let Some((_, m)) = road.next_if(|(at, _)| *at <= k) {
            lp.transport.road.insert(0, m);
        }
        lp.take_inputs(true);
        assert!(lp.step());
    }
    lp
}

#[test]
fn unstamped_road_samples_all_apply_at_their_arrival() {
    // `ros2 topic pub ... "{front: 0.02}"` sends a zero stamp: each one applies from when it
    // arrives; before, only the first was taken and the rest counted as out of order.
    let samples: Vec<(u64, RoadProfile)> = (0..5).map(|k| (10 * k, road_at(0.0, 0.01 * (k + 1) as f64))).collect();
    let lp = drive_topic(fast(0.0), samples, 60);
    use super::refusals::Refusal;
    assert_eq!(lp.counters.refusals.all(), 0);
    let st = &lp.transport.states;
    // The height reaches each new value once it arrived (held after the newest sample).
    for k in 0..5u64 {
        let z = st[(10 * k + 9) as usize].front_road_z;
        assert!((z - 0.01 * (k + 1) as f64).abs() < 1e-12, "step {}: {z}", 10 * k + 9);
    }
    assert_eq!(lp.counters.refusals.total(Refusal::RoadOutOfOrder), 0);
}

#[test]
fn a_future_stamp_is_refused_and_does_not_block_later_samples() {
    use super::refusals::Refusal;
    let samples = vec![(0, road_at(0.001, 0.01)), (2, road_at(3600.0, 0.5)), (4, road_at(0.005, 0.02)), (6, road_at(0.007, 0.03))];
    let lp = drive_topic(fast(0.0), samples, 20);
    assert_eq!(lp.counters.refusals.total(Refusal::RoadFuture), 1);
    assert_eq!(lp.counters.refusals.road_rejected(), 1);
    assert_eq!(lp.transport.states.last().unwrap().front_road_z, 0.03);
}

#[test]
fn implausible_road_samples_are_refused_with_their_kind() {
    use super::refusals::Refusal;
    let mut rear = road_at(0.004, 0.01);
    rear.has_rear = true;
    let stale = road_at(0.0, 0.0);
    let mut bad_ns = road_at(0.006, 0.01);
    bad_ns.header.stamp.nanosec = 2_000_000_000;
    let samples = vec![
        (0, road_at(0.001, 0.01)),
        (2, road_at(0.002, 1e12)),
        (3, rear),
        (4, bad_ns),
        (5, road_at(0.004, 0.02)),
    ];
    let mut s = fast(0.0);
    s.limits.max_age_s = 0.002;
    let mut lp = drive_topic(s, samples, 3000);
    let c = &lp.counters.refusals;
    assert_eq!(c.total(Refusal::RoadTooHigh), 1);
    assert_eq!(c.total(Refusal::RoadRearChanged), 1);
    assert_eq!(c.total(Refusal::RoadBadStamp), 1);
    // And one stamped far in the plant's past (t = 0 is unstamped: take a real stamp).
    let _ = stale;
    let mut old = road_at(0.5, 0.0);
    old.header.stamp = crate::interface::stamp(0.5);
    lp.transport.road.push(old);
    lp.take_inputs(true);
    assert_eq!(lp.counters.refusals.total(Refusal::RoadStale), 1);
    let line = lp.counters.refusals.report(1.0).unwrap();
    assert!(line.contains("road_rejected_too_high") && line.contains("1.000e12 m"), "{line}");
    assert!(lp.transport.states.iter().all(|st| st.front_road_z.abs() <= 0.02), "a refused height reached the plant");
}

#[test]
fn a_huge_actuator_force_is_saturated_and_the_plant_runs_on() {
    use super::refusals::Refusal;
    let mut s = fast(0.5);
    s.road.source = RoadSource::Harmonic;
    s.road.amplitude = 0.0;
    s.actuator_timeout_s = 0.0;
    let (log, _rx) = channel();
    let mut io = FakeIo::default();
    io.actuator = vec![ActuatorForce { header: Header::default(), front: 1e12, rear: -1e300 }];
    let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), io, names(), "t", log);
    let (_tx, rx) = channel();
    let sum = lp.run(&rx, &AtomicBool::new(false));
    assert_eq!(sum.steps, 500, "simulated time must not freeze");
    assert_eq!(lp.counters.refusals.total(Refusal::ActuatorSaturated), 1);
    let last = lp.transport.states.last().unwrap();
    assert_eq!((last.front_actuator_force, last.rear_actuator_force), (1e4, -1e4));
    assert!(last.body_z.is_finite() && last.body_z.abs() < 1.0, "{}", last.body_z);
    assert_eq!(lp.counters.integration_faults, 0);
}

#[test]
fn a_diverged_plant_is_reset_to_rest_and_runs_on() {
    let mut s = fast(0.0);
    s.road.source = RoadSource::Harmonic;
    s.road.amplitude = 0.0;
    s.publish_rate_hz = s.rate_hz;
    let (log, rx_log) = channel();
    let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), FakeIo::default(), names(), "t", log);
    for _ in 0..10 {
        assert!(lp.step());
    }
    // A state no suspension is in (finite: the integrator alone would carry on with it).
    let mut x = *lp.sim.state();
    x[0] = 1e17;
    lp.sim.set_state(x);
    assert!(!lp.step(), "the step that finds the state out of range fails");
    assert_eq!(lp.counters.plant_resets, 1);
    assert_eq!(*lp.sim.state(), [0.0; crate::physics::N_STATES]);
    for _ in 0..10 {
        assert!(lp.step());
    }
    // A state that is not finite cannot be retried either: reset at once.
    lp.sim.set_state([f64::NAN; crate::physics::N_STATES]);
    assert!(!lp.step());
    assert_eq!(lp.counters.plant_resets, 2);
    assert!(lp.step());
    // A step that fails from a state in range is retried; after 0.1 s of them (100 steps at
    // 1 kHz) the plant is reset.
    for k in 1..100 {
        lp.fault(format!("failure {k}"), false);
        assert_eq!(lp.counters.plant_resets, 2, "reset after {k} failures");
    }
    lp.fault("failure 100".into(), false);
    assert_eq!(lp.counters.plant_resets, 3);
    let errors: Vec<String> = rx_log.try_iter().filter(|l| l.level == Level::Error).map(|l| l.text).collect();
    assert!(errors.iter().filter(|t| t.contains("reset to rest")).count() == 3, "{errors:?}");
    // /diagnostics: ERROR for the window of the faults, OK again after a healthy window.
    let mut w = super::health::Window::default();
    let before = lp.counters.clone();
    lp.publish_diagnostics(&mut w, super::health::WindowCounts { faults: 1, resets: 1, ..Default::default() }, None, 0.0);
    lp.publish_diagnostics(&mut w, super::health::WindowCounts::between(&before, &lp.counters), None, 0.0);
    assert_eq!(lp.transport.levels, vec![2, 0]);
}

#[test]
fn a_stall_of_the_loop_is_not_followed_by_a_burst_of_steps() {
    // Paced at 100 Hz; the transport's wait stalls 0.5 s once, after 50 states: the plant must
    // not then run the 50 missed steps in one burst (it skips them and counts them). Only lower
    // bounds on wall time are asserted, which a loaded machine cannot break: the 100 states after
    // the stall take at least 0.5 s of pacing, where a burst would take microseconds. And the
    // pace starts afresh on the step grid: simulated time keeps up with the new pace (a drift
    // of one whole period, -10 ms, stayed after every stall once).
    struct Stalling {
        io: FakeIo,
        stalled_at: Option<std::time::Instant>,
        paced_s: Option<f64>,
        stop: std::sync::Arc<AtomicBool>,
    }
    impl Transport for Stalling {
        fn wait(&mut self, deadline_ns: u64) -> Wake {
            let n = self.io.states.len();
            // At or past: a late tick publishes several states between two waits.
            if self.stalled_at.is_none() && n >= 50 {
                std::thread::sleep(std::time::Duration::from_millis(500));
                self.stalled_at = Some(std::time::Instant::now());
            }
            if let (Some(t0), None, true) = (self.stalled_at, self.paced_s, n >= 150) {
                self.paced_s = Some(t0.elapsed().as_secs_f64());
                self.stop.store(true, Ordering::Relaxed);
            }
            self.io.wait(deadline_ns)
        }
        fn publish_state(&mut self, s: State) -> Result<(), PublishFailed> {
            self.io.publish_state(s)
        }
    }
    let mut s = fast(0.0);
    s.real_time_factor = 1.0;
    s.rate_hz = 100.0;
    s.publish_rate_hz = s.rate_hz;
    let (log, _rx) = channel();
    let stop = std::sync::Arc::new(AtomicBool::new(false));
    let io = Stalling { io: FakeIo::default(), stalled_at: None, paced_s: None, stop: std::sync::Arc::clone(&stop) };
    let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), io, names(), "t", log);
    let (_tx, rx) = channel();
    let sum = lp.run(&rx, &stop);
    let paced_s = lp.transport_mut().paced_s.expect("the loop stopped before 150 states");
    assert!(lp.counters.skipped_steps >= 40, "skipped {}", lp.counters.skipped_steps);
    assert!(paced_s >= 0.5, "100 states {paced_s} s after the stall: a burst");
    // The drift is read at the wake-up, so it is minus that wake-up's lateness (well under half
    // a period) when the plant is on its pace, one period less when it lags a step.
    let drift = sum.drift_s.expect("a paced run has a drift");
    assert!(drift > -0.5 / s.rate_hz && drift < 0.5 / s.rate_hz, "drift {drift} s after the stall");
}

#[test]
fn a_file_road_shorter_than_the_run_is_said_once_and_kept_in_diagnostics() {
    // A 0.05 s file driven for 0.2 s: one WARN naming the end time, the end in the counters.
    let profile = std::sync::Arc::new(crate::road::RoadSamples { t: vec![0.0, 0.025, 0.05], zf: vec![0.0, 0.01, 0.02], zr: None });
    let mut s = fast(0.0);
    s.road.source = RoadSource::File;
    let (log, rx) = channel();
    let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, Some(profile)).unwrap(), FakeIo::default(), names(), "t", log);
    for _ in 0..200 {
        assert!(lp.step());
        if lp.simulation().time() < 0.05 - 1e-9 {
            assert_eq!(lp.counters.road_file_ended_at_s, None, "before the end, at t = {}", lp.simulation().time());
        }
    }
    assert_eq!(lp.counters.road_file_ended_at_s, Some(0.05));
    let warnings: Vec<String> = rx.try_iter().filter(|l| l.level == Level::Warn).map(|l| l.text).collect();
    assert_eq!(warnings.len(), 1, "{warnings:?}");
    assert!(warnings[0].contains("road file ended at t = 0.05 s"), "{}", warnings[0]);
}

/// A reset is a new run: after `~/reset` the ride figures (ISO 2631 filters, their windows) and
/// the RMS window hold only the samples since, as a fresh plant's do (issue 25).
#[test]
fn after_a_reset_the_ride_figures_are_a_fresh_plants() {
    let run = |before_reset: Option<f64>| {
        let s = fast(before_reset.unwrap_or(3.0));
        let (log, _rx) = channel();
        let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), FakeIo::default(), names(), "t", log);
        let (_tx, rx) = channel();
        lp.run(&rx, &AtomicBool::new(false));
        if before_reset.is_some() {
            let (done_tx, done_rx) = channel();
            lp.command(Command::Reset { state: None, reply: Reply::new(move |a| drop(done_tx.send(a.is_ok()))) });
            assert_eq!(done_rx.recv(), Ok(true));
            lp.settings.stop_after_s = 3.0;
            lp.run(&rx, &AtomicBool::new(false));
        }
        (lp.ride.as_ref().map(|r| r.summary()), lp.window.rms(), lp.transport.metrics.last().cloned())
    };
    let fresh = run(None);
    let reset = run(Some(7.0));
    assert!(fresh.0.is_some_and(|r| r.comfort.bounce.rms > 0.0), "{:?}", fresh.0);
    assert_eq!(reset.0, fresh.0, "ride figures after a reset");
    assert_eq!(reset.1, fresh.1, "RMS window after a reset");
    let (a, b) = (serde_json::to_value(reset.2.unwrap()).unwrap(), serde_json::to_value(fresh.2.unwrap()).unwrap());
    assert_eq!(a, b, "the last Metrics of 3 s after a reset and of a fresh 3 s run");
}
