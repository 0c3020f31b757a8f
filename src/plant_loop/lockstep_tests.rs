//! Tests of lockstep co-simulation and the loop's commands, with a scripted controller as the
//! transport. The truth for a lockstep run is `sim::drive_periods` of a fresh simulation with
//! the same forces, and the control law the test applies itself.

use super::*;
use crate::config::table::{self, Typing};
use crate::config::ParamValue;
use crate::interface::samples::state_of;
use crate::interface::{ns_of, stamp, ActuatorForce, Header, RoadProfile, State};
use crate::physics::HalfCar;
use ros2_interfaces_jazzy_serde::diagnostic_msgs::msg::DiagnosticArray;
use std::collections::VecDeque;
use std::sync::atomic::AtomicBool;
use std::sync::mpsc::channel;
use std::time::{Duration, Instant};

/// An answer and when it may be taken: after `waits` more waits and not before `at`.
struct Pending {
    waits: usize,
    at: Instant,
    msg: ActuatorForce,
}

type Answerer = Box<dyn FnMut(usize, &State) -> Vec<(usize, Duration, ActuatorForce)> + Send>;

/// A controller on the other side of the transport: every State the loop sends is answered as
/// `answer(k, state)` says (k counts the States sent, re-sent ones included).
struct Controller {
    answer: Answerer,
    sent: Vec<State>,
    pending: Vec<Pending>,
    forces: VecDeque<ActuatorForce>,
    road: VecDeque<RoadProfile>,
    /// Road samples to deliver at the first wait after the State of their stamp is sent.
    road_at_state: VecDeque<RoadProfile>,
    late_road: Vec<(usize, RoadProfile)>,
    levels: Vec<(u8, String)>,
}

impl Controller {
    fn new(answer: Answerer) -> Controller {
        Controller {
            answer,
            sent: Vec::new(),
            pending: Vec::new(),
            forces: VecDeque::new(),
            road: VecDeque::new(),
            road_at_state: VecDeque::new(),
            late_road: Vec::new(),
            levels: Vec::new(),
        }
    }

    /// Move the answers that are due to the reader's queue; true if one moved.
    fn deliver(&mut self) -> bool {
        let now = Instant::now();
        let mut moved = false;
        let mut keep = Vec::new();
        for mut p in self.pending.drain(..) {
            if p.waits == 0 && now >= p.at {
                self.forces.push_back(p.msg);
                moved = true;
            } else {
                p.waits = p.waits.saturating_sub(1);
                keep.push(p);
            }
        }
        self.pending = keep;
        for (waits, r) in std::mem::take(&mut self.late_road) {
            if waits == 0 {
                self.road.push_back(r);
                moved = true;
            } else {
                self.late_road.push((waits - 1, r));
            }
        }
        moved
    }
}

impl Transport for Controller {
    fn wait(&mut self, deadline_ns: u64) -> Wake {
        if self.deliver() {
            return Wake::Input;
        }
        // Not past the deadline, and not past the next answer's time.
        let next = self.pending.iter().map(|p| p.at).min();
        match next {
            Some(at) if at.saturating_duration_since(Instant::now()) < Duration::from_nanos(deadline_ns.saturating_sub(crate::clock::monotonic_ns())) => {
                std::thread::sleep(at.saturating_duration_since(Instant::now()));
                if self.deliver() {
                    return Wake::Input;
                }
                Wake::Deadline
            }
            _ => sleep_to_deadline(deadline_ns),
        }
    }
    fn publish_state(&mut self, s: State) -> Result<(), PublishFailed> {
        let k = self.sent.len();
        let now = Instant::now();
        for (waits, after, msg) in (self.answer)(k, &s) {
            self.pending.push(Pending { waits, at: now + after, msg });
        }
        while self.road_at_state.front().is_some_and(|r| ns_of(&r.header.stamp) <= ns_of(&s.header.stamp)) {
            let r = self.road_at_state.pop_front().unwrap();
            self.late_road.push((1, r));
        }
        self.sent.push(s);
        self.deliver();
        Ok(())
    }
    fn publish_diagnostics(&mut self, d: &DiagnosticArray) -> Result<(), PublishFailed> {
        self.levels.extend(d.status.iter().map(|s| (s.level, s.message.clone())));
        Ok(())
    }
    fn take_road(&mut self) -> Option<RoadProfile> {
        self.road.pop_front()
    }
    fn take_actuator(&mut self) -> Option<ActuatorForce> {
        self.forces.pop_front()
    }
}

fn names() -> TopicNames {
    TopicNames::resolve(|n| n.replace('~', "/t"))
}

/// Lockstep settings as a user gives them (`sync.mode lockstep` implies sim time).
fn lockstep(extra: &[(&str, ParamValue)]) -> PlantSettings {
    let mut p: Vec<(String, ParamValue)> = vec![
        ("sync.mode".into(), ParamValue::String("lockstep".into())),
        ("status_period_s".into(), ParamValue::Double(0.0)),
        ("record.enabled".into(), ParamValue::Bool(false)),
    ];
    p.extend(extra.iter().map(|(n, v)| (n.to_string(), v.clone())));
    table::apply(&PlantSettings::default(), &p, Typing::Strict, false).unwrap()
}

/// The sky-hook law on a State: -c (corner velocity), clamped.
fn skyhook(plant: &HalfCar, s: &State) -> [f64; 2] {
    let (x, _) = state_of(s);
    [0, 1].map(|i| (-2000.0 * plant.corner(&x, i).1).clamp(-3000.0, 3000.0))
}

fn answer_with(s: &State, f: [f64; 2]) -> ActuatorForce {
    ActuatorForce { header: s.header.clone(), front: f[0], rear: f[1] }
}

fn run(settings: &PlantSettings, io: Controller) -> PlantLoop<Controller> {
    let (log, _rx) = channel();
    let mut lp = PlantLoop::new(settings.clone(), initial_simulation(settings, None).unwrap(), io, names(), "t", log);
    let (_tx, rx) = channel::<Command>();
    lp.run(&rx, &AtomicBool::new(false));
    lp
}

/// The States a run sent, each stamp once (a State sent again is the same message).
fn distinct(states: &[State]) -> Vec<State> {
    let mut out: Vec<State> = Vec::new();
    for s in states {
        if out.last().is_some_and(|l| l.header.stamp == s.header.stamp) {
            assert_eq!(out.last(), Some(s), "a State sent again differs");
            continue;
        }
        out.push(s.clone());
    }
    out
}

fn bits(s: &State) -> Vec<u64> {
    let (x, u) = state_of(s);
    x.iter().chain(&u.road).chain(&u.actuator).map(|v| v.to_bits()).collect()
}

#[test]
fn each_period_runs_with_the_answer_to_its_state_as_a_direct_drive_does() {
    let s = lockstep(&[("stop_after_s", ParamValue::Double(0.3)), ("sync.period_s", ParamValue::Double(0.003))]);
    assert!(s.sim_time, "lockstep implies sim time");
    let plant = HalfCar::new(s.params);
    let lp = run(&s, Controller::new(Box::new(move |_, st| vec![(0, Duration::ZERO, answer_with(st, skyhook(&plant, st)))])));
    let states = &lp.transport.sent;
    // t_0 .. t_100 in periods of 3 ms, each once, stamped exactly.
    assert_eq!(states.len(), 101);
    for (k, st) in states.iter().enumerate() {
        assert_eq!(ns_of(&st.header.stamp), 3_000_000 * k as u64, "State {k}");
    }
    // Period k ran with the law applied to State k (State k+1 carries the force it held).
    let plant = HalfCar::new(s.params);
    for k in 0..100 {
        let want = skyhook(&plant, &states[k]);
        assert_eq!([states[k + 1].front_actuator_force, states[k + 1].rear_actuator_force], want, "period {k}");
    }
    assert!(states[50].front_actuator_force != 0.0);
    // Independent truth: a fresh simulation driven period by period with those forces.
    let forces: Vec<[f64; 2]> = states[1..].iter().map(|st| [st.front_actuator_force, st.rear_actuator_force]).collect();
    let mut sim = s.run_spec(None).unwrap().build();
    let mut boundary = Vec::new();
    let mut n = 0;
    crate::sim::drive_periods(&mut sim, 3, &forces, |smp| {
        n += 1;
        if n % 3 == 0 {
            boundary.push(crate::interface::samples::state_msg(smp, s.params.kind, Header { stamp: stamp(smp.t), frame_id: "base_link".into() }));
        }
    })
    .unwrap();
    for (k, want) in boundary.iter().enumerate() {
        assert_eq!(bits(&states[k + 1]), bits(want), "State {} differs from the direct drive", k + 1);
    }
    let st = lp.lockstep_stats().unwrap();
    assert_eq!((st.periods, st.stalls), (100, 0));
    assert_eq!(lp.counters.refusals.all(), 0);
}

#[test]
fn late_repeated_and_misstamped_answers_give_the_same_run() {
    let s = lockstep(&[("stop_after_s", ParamValue::Double(0.1))]);
    let plant = HalfCar::new(s.params);
    let clean = run(&s, Controller::new(Box::new(move |_, st| vec![(0, Duration::ZERO, answer_with(st, skyhook(&plant, st)))])));
    let plant = HalfCar::new(s.params);
    let messy = run(
        &s,
        Controller::new(Box::new(move |k, st| {
            let f = skyhook(&plant, st);
            let mut wrong = answer_with(st, [9999.0, -9999.0]);
            wrong.header.stamp = stamp(crate::interface::seconds(&st.header.stamp) + 0.0005);
            match k % 3 {
                // Late by a few waits, after an answer with another stamp.
                0 => vec![(0, Duration::ZERO, wrong), (2, Duration::ZERO, answer_with(st, f))],
                // Answered twice: the second comes while the next period waits.
                1 => vec![(0, Duration::ZERO, answer_with(st, f)), (1, Duration::ZERO, answer_with(st, [1.0, 1.0]))],
                _ => vec![(1, Duration::ZERO, answer_with(st, f))],
            }
        })),
    );
    let (a, b) = (distinct(&clean.transport.sent), distinct(&messy.transport.sent));
    assert_eq!(a.len(), 101);
    assert_eq!(a.iter().map(bits).collect::<Vec<_>>(), b.iter().map(bits).collect::<Vec<_>>());
    let refused = messy.counters.refusals.total(super::refusals::Refusal::ActuatorNotAwaited);
    assert!(refused >= 60, "misstamped and repeated answers are refused: {refused}");
}

#[test]
fn road_samples_apply_in_their_period_however_early_they_come() {
    let s = lockstep(&[
        ("stop_after_s", ParamValue::Double(0.05)),
        ("road.source", ParamValue::String("topic".into())),
        ("sync.inputs", ParamValue::String("actuator,road".into())),
    ]);
    let z = |k: u64| 0.01 * (k as f64 * 0.3).sin();
    let samples: Vec<RoadProfile> = (0..=50u64)
        .map(|k| RoadProfile { header: Header { stamp: stamp(k as f64 * 1e-3), frame_id: String::new() }, front: z(k), rear: 0.0, has_rear: false })
        .collect();
    let answer = || -> Answerer { Box::new(|_, st: &State| vec![(0, Duration::ZERO, answer_with(st, [10.0, -10.0]))]) };
    // All samples there before the run starts, or each only after its State is out.
    let mut early = Controller::new(answer());
    early.road = samples.iter().cloned().collect();
    let mut just_in_time = Controller::new(answer());
    just_in_time.road_at_state = samples.iter().cloned().collect();
    let (a, b) = (run(&s, early), run(&s, just_in_time));
    assert_eq!(a.transport.sent.len(), 51);
    assert_eq!(a.transport.sent.iter().map(bits).collect::<Vec<_>>(), b.transport.sent.iter().map(bits).collect::<Vec<_>>());
    // The road over period k is the sample of t_k, held: State k+1 shows it.
    for k in 0..50 {
        assert_eq!(a.transport.sent[k + 1].front_road_z, z(k as u64), "period {k}");
    }
    assert_eq!(a.counters.refusals.all(), 0);
    // Without the road in sync.inputs the periods do not wait for it: a period runs before its
    // late sample came (so the checks above can fail).
    let s2 = lockstep(&[("stop_after_s", ParamValue::Double(0.05)), ("road.source", ParamValue::String("topic".into()))]);
    let mut c = Controller::new(answer());
    c.road_at_state = samples.iter().cloned().collect();
    let ungated = run(&s2, c);
    assert_ne!(ungated.transport.sent.iter().map(bits).collect::<Vec<_>>(), a.transport.sent.iter().map(bits).collect::<Vec<_>>());
}

#[test]
fn a_missing_answer_is_reported_the_state_sent_again_and_the_run_goes_on() {
    let s = lockstep(&[("stop_after_s", ParamValue::Double(0.01)), ("sync.timeout_s", ParamValue::Double(0.3))]);
    let plant = HalfCar::new(s.params);
    // The first State is not answered; its second sending is, 1 s later (1.3 s after the
    // first: the stall spans a /diagnostics window); the sendings after it are not.
    let c = Controller::new(Box::new(move |k, st| match (k, ns_of(&st.header.stamp)) {
        (1, 0) => vec![(0, Duration::from_millis(1000), answer_with(st, skyhook(&plant, st)))],
        (_, 0) => vec![],
        _ => vec![(0, Duration::ZERO, answer_with(st, skyhook(&plant, st)))],
    }));
    let (log, rx_log) = channel();
    let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), c, names(), "t", log);
    let (_tx, rx) = channel::<Command>();
    let started = Instant::now();
    lp.run(&rx, &AtomicBool::new(false));
    assert!(started.elapsed() >= Duration::from_millis(1200));
    let sent = &lp.transport.sent;
    // Sent at t = 0, again at each timeout (0.3, 0.6, 0.9, 1.2 s), then t_1 .. t_10.
    assert_eq!(ns_of(&sent[1].header.stamp), 0);
    assert_eq!(distinct(sent).len(), 11);
    let st = lp.lockstep_stats().unwrap();
    assert_eq!(st.stalls, 1);
    assert!(st.resends >= 3, "{st:?}");
    let lines: Vec<String> = rx_log.try_iter().map(|l| l.text).collect();
    assert!(lines.iter().any(|l| l.contains("no actuator_force stamped 0.000000 s within")), "{lines:?}");
    assert!(lines.iter().any(|l| l.contains("came after")), "{lines:?}");
    let warn = lp.transport.levels.iter().find(|(l, _)| *l == 1).map(|(_, m)| m.clone()).unwrap_or_default();
    assert!(warn.contains("lockstep stalled") && warn.contains("actuator_force stamped 0.000000 s"), "{:?}", lp.transport.levels);
}

fn ask(tx: &std::sync::mpsc::Sender<Command>, make: impl FnOnce(Reply) -> Command) -> Answer {
    let (reply, answer) = Reply::channel();
    tx.send(make(reply)).unwrap();
    answer.recv_timeout(Duration::from_secs(10)).expect("no answer")
}

#[test]
fn pause_step_reset_and_resume_answer_and_refuse_as_documented() {
    let s = lockstep(&[]);
    let plant = HalfCar::new(s.params);
    // The controller answers while the plant runs; from the pause on the test's steps are the
    // only source of forces (an answer taken between two steps would change the held force,
    // at a moment that depends on the threads' timing).
    let answering = std::sync::Arc::new(AtomicBool::new(true));
    let on = answering.clone();
    let c = Controller::new(Box::new(move |_, st| {
        if on.load(Ordering::SeqCst) { vec![(0, Duration::ZERO, answer_with(st, skyhook(&plant, st)))] } else { vec![] }
    }));
    let (log, _rx) = channel();
    let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), c, names(), "t", log);
    let (tx, rx) = channel::<Command>();
    let stop = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let (lp, stop) = (&mut lp, &stop);
        let h = scope.spawn(move || lp.run(&rx, stop));
        // A failed assertion below must end the loop too, or the scope waits for it for ever.
        struct StopOnDrop<'a>(&'a AtomicBool);
        impl Drop for StopOnDrop<'_> {
            fn drop(&mut self) {
                self.0.store(true, Ordering::Relaxed);
            }
        }
        let _stop_on_panic = StopOnDrop(stop);
        std::thread::sleep(Duration::from_millis(50));
        let e = ask(&tx, |reply| Command::Step { periods: 1, forces: Forces::Held, reply }).unwrap_err();
        assert!(e.contains("~/pause first"), "{e}");
        answering.store(false, Ordering::SeqCst);
        let paused = ask(&tx, |reply| Command::Pause { lifecycle: false, reply }).unwrap();
        let t0 = crate::interface::seconds(&paused.state.header.stamp);
        assert!(t0 > 0.0, "it ran before the pause");
        assert!(ask(&tx, |reply| Command::Pause { lifecycle: false, reply }).unwrap().message.contains("already paused"));
        // Three periods with one force each: the State at the end carries the last one, 3 ms on.
        let forces = Forces::Each(vec![[100.0, 0.0], [200.0, 0.0], [300.0, -5.0]]);
        let done = ask(&tx, |reply| Command::Step { periods: 3, forces, reply }).unwrap();
        assert!((crate::interface::seconds(&done.state.header.stamp) - t0 - 0.003).abs() < 1e-9, "{}", done.message);
        assert_eq!((done.state.front_actuator_force, done.state.rear_actuator_force), (300.0, -5.0));
        // Held: the force stays.
        let done = ask(&tx, |reply| Command::Step { periods: 2, forces: Forces::Held, reply }).unwrap();
        assert_eq!(done.state.front_actuator_force, 300.0);
        // A force beyond actuator.max_force is saturated.
        let done = ask(&tx, |reply| Command::Step { periods: 1, forces: Forces::All([1e9, 0.0]), reply }).unwrap();
        assert_eq!(done.state.front_actuator_force, 1e4);
        let e = ask(&tx, |reply| Command::Step { periods: MAX_STEP_PERIODS + 1, forces: Forces::Held, reply }).unwrap_err();
        assert!(e.contains("at most"), "{e}");
        // Reset: t = 0, from rest, then from a given state; refused for an absurd one.
        let r = ask(&tx, |reply| Command::Reset { state: None, reply }).unwrap();
        assert_eq!((ns_of(&r.state.header.stamp), r.state.body_z, r.state.front_actuator_force), (0, 0.0, 0.0));
        let mut x = [0.0; crate::physics::N_STATES];
        x[0] = 0.05;
        let r = ask(&tx, |reply| Command::Reset { state: Some(x), reply }).unwrap();
        assert_eq!((ns_of(&r.state.header.stamp), r.state.body_z), (0, 0.05));
        x[0] = 5e3;
        assert!(ask(&tx, |reply| Command::Reset { state: Some(x), reply }).unwrap_err().contains("physical range"));
        // The reset run equals a fresh run from that state: step it and compare.
        let done = ask(&tx, |reply| Command::Step { periods: 10, forces: Forces::All([50.0, 50.0]), reply }).unwrap();
        let mut fresh = s.run_spec(None).unwrap().build();
        x[0] = 0.05;
        fresh.set_state(x);
        crate::sim::drive_periods(&mut fresh, 1, &[[50.0, 50.0]; 10], |_| {}).unwrap();
        assert_eq!(state_of(&done.state).0, *fresh.state());
        answering.store(true, Ordering::SeqCst);
        let r = ask(&tx, |reply| Command::Resume { lifecycle: false, reply }).unwrap();
        assert!(r.message.contains("running"), "{}", r.message);
        std::thread::sleep(Duration::from_millis(50));
        assert!(ask(&tx, |reply| Command::Resume { lifecycle: false, reply }).unwrap().message.contains("already running"));
        stop.store(true, Ordering::Relaxed);
        h.join().unwrap();
    });
    assert_eq!(lp.resets, 2);
    // The run after the resume went on from the stepped state: stamps from 0.010 s on.
    let last = lp.transport.sent.last().unwrap();
    assert!(crate::interface::seconds(&last.header.stamp) > 0.010);
}

#[test]
fn an_inactive_loop_publishes_nothing_until_activated_and_refuses_steps() {
    // Free running in sim time, paced (so that it runs a while), as a managed node starts it.
    let s = PlantSettings { sim_time: true, real_time_factor: 1.0, status_period_s: 0.0, publish_rate_hz: 1000.0, ..Default::default() };
    let (log, _rx) = channel();
    let c = Controller::new(Box::new(|_, _| vec![]));
    let mut lp = PlantLoop::new(s.clone(), initial_simulation(&s, None).unwrap(), c, names(), "t", log);
    lp.set_run_state(RunState::Inactive);
    let (tx, rx) = channel::<Command>();
    let stop = AtomicBool::new(false);
    std::thread::scope(|scope| {
        let (lp, stop) = (&mut lp, &stop);
        let h = scope.spawn(move || lp.run(&rx, stop));
        std::thread::sleep(Duration::from_millis(1300));
        for e in [
            ask(&tx, |reply| Command::Step { periods: 1, forces: Forces::Held, reply }).unwrap_err(),
            ask(&tx, |reply| Command::Resume { lifecycle: false, reply }).unwrap_err(),
            ask(&tx, |reply| Command::Pause { lifecycle: false, reply }).unwrap_err(),
        ] {
            assert!(e.contains("inactive"), "{e}");
        }
        let r = ask(&tx, |reply| Command::Resume { lifecycle: true, reply }).unwrap();
        assert_eq!(ns_of(&r.state.header.stamp), 0, "no time passed while inactive");
        std::thread::sleep(Duration::from_millis(300));
        // Deactivated again: the state is kept.
        let p = ask(&tx, |reply| Command::Pause { lifecycle: true, reply }).unwrap();
        assert!(crate::interface::seconds(&p.state.header.stamp) > 0.1);
        stop.store(true, Ordering::Relaxed);
        h.join().unwrap();
    });
    // Nothing (not even /diagnostics) before the activation: every State is after it.
    let sent = &lp.transport.sent;
    assert!(sent.len() > 100, "{}", sent.len());
    assert_eq!(ns_of(&sent[0].header.stamp), 1_000_000);
    assert!(lp.transport.levels.len() <= 2, "diagnostics only while active: {:?}", lp.transport.levels);
}
