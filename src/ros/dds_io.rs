//! The loop's transport on DDS (ros2-client): publishers of metrics, state, `/clock`,
//! `/diagnostics` and the standard interfaces, subscriptions of road and actuator force, and the wait that wakes on them.

use super::input_wait::InputWaiter;
use crate::interface::{ActuatorForce, Metrics, RoadProfile, State, Time};
use super::write_wait::{self, Attempt, Blocked, WriteWait};
use crate::config::BlockedReaderSettings;
use crate::interface::TopicNames;
use crate::plant_loop::{sleep_to_deadline, Level, LogLine, PublishFailed, Transport, Undecodable, Wake, WriteStalls};
use std::sync::mpsc::Sender;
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
    /// ros2_control's topic-based interface: its state topic (`ros2_control`).
    pub robot_joint_states: Option<Publisher<JointState>>,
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

/// The loop's publishers in sim time as fast as possible: [`loop_qos`] with a history of
/// 1000 instead of 10. (In lockstep they are [`loop_qos`]: in both, a full window is waited
/// out by [`Writes::write`], bounded by `blocked_reader.timeout_s`, never inside RustDDS,
/// whose wait cannot be reported or ended.) (RustDDS's reliable send window, the unacknowledged samples it admits,
/// is its resource limit, 8192 by default, not the history depth: vendor/rustdds
/// `dds/pubsub.rs`. The depth is what a late repair can still resend.)
pub fn fast_lossless_qos() -> QosProfile {
    loop_qos().history(History::KeepLast { depth: 1000 })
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
    /// ros2_control's topic-based interface: its effort commands (`ros2_control`).
    joint_commands: Option<Subscription<JointState>>,
    standard: StandardPublishers,
    /// Wakes the loop when `road` or `actuator_force` has a message; `None` if it could not
    /// be set up (then inputs are taken at the next tick).
    waiter: Option<InputWaiter>,
    /// The waiter saw an input since the loop last looked.
    input_signalled: bool,
    listeners: Listeners,
    writes: Writes,
    names: TopicNames,
    /// Samples taken that could not be decoded, since the loop last asked.
    undecodable: Undecodable,
}

/// How the writes go: wait for a full window or drop, and what a wait met.
struct Writes {
    wait: WriteWait,
    /// Writes wait for room until written, timed out (`blocked_reader.*`) or this is set
    /// (lockstep, sim time as fast as possible); `None`: a full window drops the sample.
    wait_until: Option<Arc<AtomicBool>>,
    /// The loop is where nothing is late (the pace is as fast as possible, or lockstep): only
    /// then are the writes of `wait_until` waited out.
    lossless: bool,
    /// Where the reports of a wait go (the node's log), once set.
    log: Option<Sender<LogLine>>,
    /// The loop's newest `/diagnostics`: repeated with the report of a wait, so that
    /// `/diagnostics` says why the plant stands while its loop waits.
    last_diagnostics: Option<DiagnosticArray>,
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
    robot_joint_states: bool,
}

impl Listeners {
    const RECHECK_NS: u64 = 20_000_000;

    fn everyone() -> Listeners {
        Listeners { matches: None, next_check_ns: 0, metrics: true, state: true, clock: true, diagnostics: true, tf: true, imu: true, joint_states: true, robot_joint_states: true }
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
        joint_commands: Option<Subscription<JointState>>,
        standard: StandardPublishers,
        names: TopicNames,
        blocked_reader: BlockedReaderSettings,
    ) -> DdsIo {
        DdsIo {
            metrics,
            state,
            clock,
            diagnostics,
            road,
            actuator,
            joint_commands,
            standard,
            waiter: None,
            input_signalled: false,
            listeners: Listeners::everyone(),
            undecodable: Undecodable::default(),
            writes: Writes { wait: WriteWait::new(blocked_reader), wait_until: None, lossless: true, log: None, last_diagnostics: None },
            names,
        }
    }

    /// Say on `log` (the node's log) when a write waits for a blocked reader.
    pub fn report_to(&mut self, log: Sender<LogLine>) {
        self.writes.log = Some(log);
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
        l.robot_joint_states = s.robot_joint_states.as_ref().is_some_and(|p| m.count(p.guid()) > 0);
    }

    /// Let the loop's wait end on the arrival of a road sample or an actuator force.
    pub fn wake_on_inputs(&mut self) -> std::io::Result<()> {
        let mut w = InputWaiter::new()?;
        w.add_input(&mut self.road)?;
        w.add_input(&mut self.actuator)?;
        if let Some(c) = &mut self.joint_commands {
            w.add_input(c)?;
        }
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
        if self.writes.wait_until.is_none() {
            return;
        }
        self.listeners.next_check_ns = 0;
        self.refresh_listeners();
        let l = &self.listeners;
        if l.metrics || l.state || l.clock || l.diagnostics || l.tf || l.imu || l.joint_states || l.robot_joint_states {
            std::thread::sleep(LINGER);
        }
    }

    /// Writes wait for room instead of dropping (lockstep), until `stop` is set.
    pub fn writes_wait(&mut self, stop: Arc<AtomicBool>) {
        self.writes.wait_until = Some(stop);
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

impl Writes {
    /// Write `m` on `topic` if someone listens (see [`Listeners`]). A full window is waited out
    /// while the loop is lossless (see [`WriteWait`]), reported on the log and on
    /// `/diagnostics` (through `diagnostics`, one attempt) while it lasts; otherwise dropped.
    fn write<T: serde::Serialize>(
        &mut self,
        p: &Publisher<T>,
        topic: &str,
        listened: bool,
        m: T,
        diagnostics: &Publisher<DiagnosticArray>,
        matches: Option<&Matches>,
    ) -> Result<(), PublishFailed> {
        if !listened {
            return Ok(());
        }
        let wait = self.lossless && self.wait_until.is_some();
        // Borrowed, not cloned: this runs for every write of the loop.
        let stop_flag = self.wait_until.as_deref();
        let stop = || stop_flag.is_some_and(|s| s.load(Ordering::Relaxed));
        let attempt = |m: T| match p.publish(m) {
            Ok(()) => Attempt::Written,
            Err(WriteError::WouldBlock { data }) => Attempt::Full(data),
            Err(e) => Attempt::Failed(e.to_string()),
        };
        let (log, last, policy) = (&self.log, &self.last_diagnostics, *self.wait.policy());
        let mut say = |level, text: String| {
            if let Some(l) = log {
                let _ = l.send(LogLine { level, text });
            }
        };
        let mut report = |b: &Blocked| {
            let text = write_wait::describe(b, matches.map(|m| m.count(p.guid())), &policy);
            if let (Some(d), false) = (last, p.guid() == diagnostics.guid()) {
                // One attempt: a reader that blocks `/diagnostics` too gets the log line only.
                let _ = diagnostics.publish(crate::plant_loop::health::while_blocked(d, &text));
            }
            if let Some(l) = log {
                let _ = l.send(LogLine { level: Level::Warn, text });
            }
        };
        self.wait.write(topic, m, wait, &stop, attempt, &mut report, &mut say)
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
        let m_ = self.listeners.matches.as_ref();
        self.writes.write(&self.metrics, &self.names.metrics, self.listeners.metrics, m, &self.diagnostics, m_)
    }
    fn publish_state(&mut self, s: State) -> Result<(), PublishFailed> {
        // Every publication starts with the state: the place to re-read who listens.
        self.refresh_listeners();
        let m_ = self.listeners.matches.as_ref();
        self.writes.write(&self.state, &self.names.state, self.listeners.state, s, &self.diagnostics, m_)
    }
    fn publish_clock(&mut self, t: Time) -> Result<(), PublishFailed> {
        let m_ = self.listeners.matches.as_ref();
        match &self.clock {
            Some(c) => self.writes.write(c, &self.names.clock, self.listeners.clock, Clock { clock: t }, &self.diagnostics, m_),
            None => Ok(()),
        }
    }
    fn publish_diagnostics(&mut self, d: &DiagnosticArray) -> Result<(), PublishFailed> {
        self.refresh_listeners();
        self.writes.last_diagnostics = Some(d.clone());
        let m_ = self.listeners.matches.as_ref();
        self.writes.write(&self.diagnostics, &self.names.diagnostics, self.listeners.diagnostics, d.clone(), &self.diagnostics, m_)
    }
    fn publish_standard(&mut self, m: Standard<'_>) -> Result<(), PublishFailed> {
        let (s, l, n, d, w) = (&self.standard, &self.listeners, &self.names, &self.diagnostics, &mut self.writes);
        let m_ = l.matches.as_ref();
        match m {
            Standard::Tf(m) => s.tf.as_ref().map_or(Ok(()), |p| w.write(p, &n.tf, l.tf, m.clone(), d, m_)),
            Standard::TfStatic(m) => s.tf_static.as_ref().map_or(Ok(()), |p| w.write(p, &n.tf_static, true, m.clone(), d, m_)),
            Standard::Imu(m) => s.imu.as_ref().map_or(Ok(()), |p| w.write(p, &n.imu, l.imu, m.clone(), d, m_)),
            Standard::JointStates(m) => {
                let a = s.joint_states.as_ref().map_or(Ok(()), |p| w.write(p, &n.joint_states, l.joint_states, m.clone(), d, m_));
                let b = s.robot_joint_states.as_ref().map_or(Ok(()), |p| w.write(p, &n.robot_joint_states, l.robot_joint_states, m.clone(), d, m_));
                a.and(b)
            }
            Standard::RobotDescription(t) => {
                s.robot_description.as_ref().map_or(Ok(()), |p| w.write(p, &n.robot_description, true, StringMsg { data: t.to_string() }, d, m_))
            }
        }
    }
    fn set_lossless(&mut self, lossless: bool) {
        // Paced after a change of real_time_factor: a full window drops the sample again.
        self.writes.lossless = lossless;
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
        if let Some(a) = take_decoded(&self.actuator, &mut u.actuator, &mut u.example) {
            return Some(a);
        }
        // ros2_control's effort commands, as the actuator forces they ask for; one that does
        // not name the suspension joints is refused as undecodable (counted, its reason kept).
        let commands = self.joint_commands.as_ref()?;
        for _ in 0..MAX_SKIPPED_PER_TAKE {
            let m = take_decoded(commands, &mut u.actuator, &mut u.example)?;
            match crate::interface::standard::actuator_command(&m) {
                Ok(a) => return Some(a),
                Err(why) => {
                    u.actuator += 1;
                    u.example.get_or_insert(format!("{}: {why}", self.names.robot_joint_commands));
                }
            }
        }
        None
    }
    fn take_undecodable(&mut self) -> Undecodable {
        std::mem::take(&mut self.undecodable)
    }
    fn take_write_stalls(&mut self) -> WriteStalls {
        self.writes.wait.take_stalls()
    }
}
