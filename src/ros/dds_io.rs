//! The loop's transport on DDS (ros2-client): publishers of metrics, state, `/clock`,
//! `/diagnostics` and the standard interfaces, subscriptions of road and actuator force, and the wait that wakes on them.

use super::input_wait::InputWaiter;
use crate::interface::{ActuatorForce, Metrics, RoadProfile, State, Time};
use crate::plant_loop::{sleep_to_deadline, PublishFailed, Transport, Undecodable, Wake};
use ros2_client::qos::{Durability, History, WhenFull};
use super::graph::Matches;
use ros2_client::{Message, Name, Publisher, QosProfile, Subscription, WriteError};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use ros2_interfaces_jazzy_serde::diagnostic_msgs::msg::DiagnosticArray;
use ros2_interfaces_jazzy_serde::rosgraph_msgs::msg::Clock;
use ros2_interfaces_jazzy_serde::sensor_msgs::msg::{Imu, JointState};
use ros2_interfaces_jazzy_serde::std_msgs::msg::String as StringMsg;
use ros2_interfaces_jazzy_serde::tf2_msgs::msg::TFMessage;
use crate::plant_loop::Standard;

/// The publishers of the standard interfaces that are switched on (`publish.*`).
#[derive(Default)]
pub struct StandardPublishers {
    pub tf: Option<Publisher<TFMessage>>,
    /// Transient local: written once, whoever listens (a late joiner gets it).
    pub tf_static: Option<Publisher<TFMessage>>,
    pub imu: Option<Publisher<Imu>>,
    pub joint_states: Option<Publisher<JointState>>,
    /// Transient local, as `tf_static`.
    pub robot_description: Option<Publisher<StringMsg>>,
}

impl Message for Metrics {}
impl Message for State {}
impl Message for RoadProfile {}
impl Message for ActuatorForce {}

/// A QoS of `interface::Qos` (the one definition of the plant's topics) for ros2-client; the
/// writer waits up to ros2-client's default when a reliable reader's window is full.
pub fn qos(q: crate::interface::Qos) -> QosProfile {
    let p = QosProfile::publisher_default();
    let p = if q.reliable { p.reliability_reliable(WhenFull::DEFAULT) } else { p.reliability_best_effort() };
    p.durability(if q.transient_local { Durability::TransientLocal } else { Durability::Volatile })
        .history(History::KeepLast { depth: q.depth as usize })
}

/// A ROS name (topic or service) as DDS takes it.
pub fn name(full: &str) -> Result<Name, super::NodeError> {
    Name::parse(full).map_err(|e| super::NodeError::Dds(format!("topic name '{full}' is not valid: {e:?}")))
}

/// Every topic and service of the node: reliable, keep-last 10, volatile (rclpy's default, so
/// `ros2 topic echo` and rclpy subscribers match without options).
pub fn default_qos() -> QosProfile {
    qos(crate::interface::Qos::DEFAULT)
}

/// The loop's publishers: the same QoS, but a write never waits. A reliable reader that falls
/// so far behind that the writer's send window is full (e.g. rclpy against a plant running
/// 1000x real time) loses that sample, counted in /diagnostics `publish_errors`, instead of
/// stalling the integration for up to 100 ms per write (ros2-client's default `WhenFull`).
pub fn loop_qos() -> QosProfile {
    default_qos().reliability_reliable(WhenFull::Fail)
}

/// The loop's publishers in lockstep: a write to a reader whose window is full waits (in
/// slices of 100 ms, see [`DdsIo::writes_wait`]) instead of dropping the sample: nothing is
/// late in lockstep, and a controller must get every State.
pub fn lockstep_qos() -> QosProfile {
    default_qos().reliability_reliable(WhenFull::Wait(std::time::Duration::from_millis(100)))
}

/// The loop's publishers in sim time as fast as possible: [`lockstep_qos`] with a history
/// (so a send window: RustDDS's reliable writer admits that many unacknowledged samples) of
/// 1000 instead of 10. With a window of 10 the loop waited for an acknowledgment every 10
/// samples, and a keep-last rclpy reader acknowledged about every 0.2 s: 50 States/s.
pub fn fast_lossless_qos() -> QosProfile {
    lockstep_qos().history(History::KeepLast { depth: 1000 })
}

/// The DDS side of the loop.
pub struct DdsIo {
    pub(super) metrics: Publisher<Metrics>,
    pub(super) state: Publisher<State>,
    /// Only in sim time: in wall-clock mode the node does not advertise `/clock` at all.
    pub(super) clock: Option<Publisher<Clock>>,
    pub(super) diagnostics: Publisher<DiagnosticArray>,
    pub(super) road: Subscription<RoadProfile>,
    pub(super) actuator: Subscription<ActuatorForce>,
    standard: StandardPublishers,
    /// Wakes the loop when `road` or `actuator_force` has a message; `None` if it could not
    /// be set up (then inputs are taken at the next tick).
    waiter: Option<InputWaiter>,
    /// The waiter saw an input since the loop last looked.
    input_signalled: bool,
    listeners: Listeners,
    /// Writes wait for room until written or this is set (lockstep, sim time as fast as
    /// possible); `None`: a full window drops the sample.
    wait_until: Option<Arc<AtomicBool>>,
    /// The loop is where nothing is late (the pace is as fast as possible, or lockstep): only
    /// then are the writes of `wait_until` waited out.
    lossless: bool,
    /// Samples taken that could not be decoded, since the loop last asked.
    undecodable: Undecodable,
}

/// Which of the loop's publishers have a matched subscription. A write that nobody can receive
/// is skipped (the ROS idiom `if (pub->get_subscription_count() > 0) pub->publish(...)`): with
/// volatile durability a reader that matches later would not get it anyway, and the recorder
/// still gets every message (the loop taps before it writes). Re-read every 20 ms from the
/// graph watcher's matches; until it is attached every write goes out.
struct Listeners {
    matches: Option<Matches>,
    next_check_ns: u64,
    metrics: bool,
    state: bool,
    clock: bool,
    diagnostics: bool,
    /// `/tf`, `~/imu`, `~/joint_states`.
    tf: bool,
    imu: bool,
    joint_states: bool,
}

impl Listeners {
    const RECHECK_NS: u64 = 20_000_000;

    fn everyone() -> Listeners {
        Listeners { matches: None, next_check_ns: 0, metrics: true, state: true, clock: true, diagnostics: true, tf: true, imu: true, joint_states: true }
    }
}

impl DdsIo {
    pub fn new(
        metrics: Publisher<Metrics>,
        state: Publisher<State>,
        clock: Option<Publisher<Clock>>,
        diagnostics: Publisher<DiagnosticArray>,
        road: Subscription<RoadProfile>,
        actuator: Subscription<ActuatorForce>,
        standard: StandardPublishers,
    ) -> DdsIo {
        DdsIo {
            metrics,
            state,
            clock,
            diagnostics,
            road,
            actuator,
            standard,
            waiter: None,
            input_signalled: false,
            listeners: Listeners::everyone(),
            undecodable: Undecodable::default(),
            wait_until: None,
            lossless: true,
        }
    }

    /// The flag writes wait on: set while they may wait ([`DdsIo::writes_wait`], and the loop
    /// is lossless).
    fn waiting(&self) -> Option<&AtomicBool> {
        self.wait_until.as_deref().filter(|_| self.lossless)
    }

    /// Skip writes to topics nobody subscribes, as the graph watcher sees them.
    pub fn attach(&mut self, matches: Matches) {
        self.listeners.matches = Some(matches);
        self.listeners.next_check_ns = 0;
    }

    fn refresh_listeners(&mut self) {
        let now = crate::clock::monotonic_ns();
        let l = &mut self.listeners;
        let Some(m) = &l.matches else {
            return;
        };
        if now < l.next_check_ns {
            return;
        }
        l.next_check_ns = now + Listeners::RECHECK_NS;
        l.metrics = m.count(self.metrics.guid()) > 0;
        l.state = m.count(self.state.guid()) > 0;
        l.clock = self.clock.as_ref().is_some_and(|c| m.count(c.guid()) > 0);
        l.diagnostics = m.count(self.diagnostics.guid()) > 0;
        let s = &self.standard;
        l.tf = s.tf.as_ref().is_some_and(|p| m.count(p.guid()) > 0);
        l.imu = s.imu.as_ref().is_some_and(|p| m.count(p.guid()) > 0);
        l.joint_states = s.joint_states.as_ref().is_some_and(|p| m.count(p.guid()) > 0);
    }

    /// Let the loop's wait end on the arrival of a road sample or an actuator force.
    pub fn wake_on_inputs(&mut self) -> std::io::Result<()> {
        let mut w = InputWaiter::new()?;
        w.add_input(&mut self.road)?;
        w.add_input(&mut self.actuator)?;
        self.waiter = Some(w);
        Ok(())
    }

    /// A call that ends the loop's current wait (so that it sees a command at once), if the
    /// loop waits on its inputs (`wake_on_inputs`).
    pub fn nudger(&mut self) -> Option<Nudge> {
        let waker = self.waiter.as_mut()?.waker().ok()?;
        Some(Arc::new(move || drop(waker.wake())))
    }

    /// Before the writers go (the loop ended), give the samples written last the time to be
    /// acknowledged: a dropped RustDDS writer leaves at once, and whatever its readers had not
    /// acknowledged yet is lost to them (the last ~3 % of a fast 20 s run here). Only where
    /// writes wait (lossless) and someone listens; ros2-client does not expose the writer's
    /// wait for acknowledgments, so this waits a bounded `LINGER`. The unacknowledged samples
    /// are at most one send window, but a window written in a burst overflows the socket
    /// buffers, and what was lost is repaired only on the reader's answer to a heartbeat (every
    /// 100 ms while samples are unacknowledged): with 0.5 s, 1 run in 3 of 2000 States at 16x
    /// real time lost its last 3-20 % on a loaded machine (`test_sim_time_lossless.py`).
    pub fn linger(&mut self) {
        const LINGER: std::time::Duration = std::time::Duration::from_secs(2);
        if self.wait_until.is_none() {
            return;
        }
        self.listeners.next_check_ns = 0;
        self.refresh_listeners();
        let l = &self.listeners;
        if l.metrics || l.state || l.clock || l.diagnostics || l.tf || l.imu || l.joint_states {
            std::thread::sleep(LINGER);
        }
    }

    /// Writes wait for room instead of dropping (lockstep), until `stop` is set.
    pub fn writes_wait(&mut self, stop: Arc<AtomicBool>) {
        self.wait_until = Some(stop);
    }
}

/// Ends the loop's wait: what the services call after they sent the loop a command.
pub type Nudge = Arc<dyn Fn() + Send + Sync>;

/// Most undecodable samples one take passes over before it gives the tick back.
const MAX_SKIPPED_PER_TAKE: usize = 1000;

/// The next sample of `sub` that decodes. One that does not is consumed by the reader (RustDDS
/// moves its read position on, error or not): it is counted in `count`, its reason kept as the
/// example, and the next one taken, so that one bad sample does not hold back the good ones
/// behind it until the next tick.
fn take_decoded<M: 'static>(sub: &Subscription<M>, count: &mut u64, example: &mut Option<String>) -> Option<M>
where
    M: serde::de::DeserializeOwned,
{
    for _ in 0..MAX_SKIPPED_PER_TAKE {
        match sub.take() {
            Ok(m) => return m.map(|(m, _)| m),
            Err(ros2_client::ReadError::Deserialization { reason }) => {
                *count += 1;
                // Bounded: the reason names the topic and the decoder's complaint, not the bytes.
                example.get_or_insert_with(|| reason.chars().take(200).collect());
            }
            Err(_) => return None,
        }
    }
    None
}

/// Write `m` if someone listens (see [`Listeners`]); with `wait_until`, a full window is
/// waited out (slice after slice) until the write goes or the flag is set.
fn write<T: serde::Serialize>(p: &Publisher<T>, listened: bool, m: T, wait_until: Option<&AtomicBool>) -> Result<(), PublishFailed> {
    if !listened {
        return Ok(());
    }
    let mut m = m;
    loop {
        match p.publish(m) {
            Ok(()) => return Ok(()),
            Err(WriteError::WouldBlock { data }) if wait_until.is_some_and(|stop| !stop.load(Ordering::Relaxed)) => m = data,
            Err(e) => return Err(PublishFailed(e.to_string())),
        }
    }
}

impl Transport for DdsIo {
    fn wait(&mut self, deadline_ns: u64) -> Wake {
        match &mut self.waiter {
            Some(w) => {
                let wake = w.wait(deadline_ns);
                self.input_signalled |= wake == Wake::Input;
                wake
            }
            None => sleep_to_deadline(deadline_ns),
        }
    }
    fn publish_metrics(&mut self, m: Metrics) -> Result<(), PublishFailed> {
        write(&self.metrics, self.listeners.metrics, m, self.waiting())
    }
    fn publish_state(&mut self, s: State) -> Result<(), PublishFailed> {
        // Every publication starts with the state: the place to re-read who listens.
        self.refresh_listeners();
        write(&self.state, self.listeners.state, s, self.waiting())
    }
    fn publish_clock(&mut self, t: Time) -> Result<(), PublishFailed> {
        match &self.clock {
            Some(c) => write(c, self.listeners.clock, Clock { clock: t }, self.waiting()),
            None => Ok(()),
        }
    }
    fn publish_diagnostics(&mut self, d: &DiagnosticArray) -> Result<(), PublishFailed> {
        self.refresh_listeners();
        write(&self.diagnostics, self.listeners.diagnostics, d.clone(), self.waiting())
    }
    fn publish_standard(&mut self, m: Standard<'_>) -> Result<(), PublishFailed> {
        let (s, l, wait) = (&self.standard, &self.listeners, self.waiting());
        match m {
            Standard::Tf(m) => s.tf.as_ref().map_or(Ok(()), |p| write(p, l.tf, m.clone(), wait)),
            Standard::TfStatic(m) => s.tf_static.as_ref().map_or(Ok(()), |p| write(p, true, m.clone(), wait)),
            Standard::Imu(m) => s.imu.as_ref().map_or(Ok(()), |p| write(p, l.imu, m.clone(), wait)),
            Standard::JointStates(m) => s.joint_states.as_ref().map_or(Ok(()), |p| write(p, l.joint_states, m.clone(), wait)),
            Standard::RobotDescription(t) => {
                s.robot_description.as_ref().map_or(Ok(()), |p| write(p, true, StringMsg { data: t.to_string() }, wait))
            }
        }
    }
    fn set_lossless(&mut self, lossless: bool) {
        // Paced after a change of real_time_factor: a full window drops the sample again (a
        // writer made to wait still blocks up to its QoS's 100 ms once before it does).
        self.lossless = lossless;
    }
    fn state_readers(&mut self) -> Option<usize> {
        let n = self.listeners.matches.as_ref().map(|m| m.count(self.state.guid()));
        // A reader seen here is written to at once (lockstep sends it the awaited State), not
        // after the next re-read of who listens.
        self.listeners.state |= n.is_some_and(|n| n > 0);
        n
    }
    fn inputs_waiting(&mut self) -> bool {
        // Without a (working) waiter always look.
        self.waiter.as_ref().is_none_or(|w| w.is_blind()) || std::mem::take(&mut self.input_signalled)
    }
    fn take_road(&mut self) -> Option<RoadProfile> {
        let u = &mut self.undecodable;
        take_decoded(&self.road, &mut u.road, &mut u.example)
    }
    fn take_actuator(&mut self) -> Option<ActuatorForce> {
        let u = &mut self.undecodable;
        take_decoded(&self.actuator, &mut u.actuator, &mut u.example)
    }
    fn take_undecodable(&mut self) -> Undecodable {
        std::mem::take(&mut self.undecodable)
    }
}
