//! The ROS graph of `half_car_node`: node, topics and QoS, the parameter services thread, the
//! spinner, and the shutdown that takes the node off the graph at once.
//!
//! Threads: the integration loop (owns the plant, publishes and takes messages: DDS writes are
//! queued to RustDDS's own event thread, takes read its cache, neither waits on the network);
//! the parameter thread (serves the six services, validates, publishes /parameter_events,
//! builds new roads incl. file reads); the spinner (discovery); main (signals, log lines).

use super::args::RosArgs;
use super::input_wait::InputWaiter;
use super::params;
use super::plant_loop::{self, Level, LogLine, PlantIo, PlantLoop, Retune, Summary, Wake};
use super::sink::{MessageSink, Tapped};
use crate::config::table::{self, Typing};
use crate::config::{PlantSettings, RoadSource};
use crate::interface::{ActuatorForce, Metrics, RoadProfile, State, Time};
use crate::road::RoadSamples;
use anyhow::{anyhow, Context as _, Result};
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use ros2_client::log::LogLevel;
use ros2_client::qos::{Durability, History, WhenFull};
use ros2_client::rosout::RosoutRaw;
use ros2_client::{
    Context, ContextOptions, Message, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher, QosProfile,
    Server, ServiceMapping, ServiceTypeName, Subscription,
};
use ros2_interfaces_jazzy_serde::diagnostic_msgs::msg::DiagnosticArray;
use ros2_interfaces_jazzy_serde::rcl_interfaces::msg::{ParameterEvent, SetParametersResult};
use ros2_interfaces_jazzy_serde::rcl_interfaces::srv::*;
use ros2_interfaces_jazzy_serde::rosgraph_msgs::msg::Clock;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{channel, Sender};
use std::sync::Arc;
use std::time::Duration;

impl Message for Metrics {}
impl Message for State {}
impl Message for RoadProfile {}
impl Message for ActuatorForce {}

/// Every topic and service of the node: reliable, keep-last 10, volatile (rclpy's default, so
/// `ros2 topic echo` and rclpy subscribers match without options).
pub fn default_qos() -> QosProfile {
    QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 })
}

/// The loop's publishers: the same QoS, but a write never waits. A reliable reader that falls
/// so far behind that the writer's send window is full (e.g. rclpy against a plant running
/// 1000x real time) loses that sample, counted in /diagnostics `publish_errors`, instead of
/// stalling the integration for up to 100 ms per write (ros2-client's default `WhenFull`).
pub fn loop_qos() -> QosProfile {
    default_qos().reliability_reliable(WhenFull::Fail)
}

/// `/parameter_events` as rclcpp offers it: reliable, keep-last 1000.
fn parameter_events_qos() -> QosProfile {
    default_qos().history(History::KeepLast { depth: 1000 })
}

/// The node's topic names after resolution and remapping (shared with every tapped message).
#[derive(Clone, Debug)]
pub struct TopicNames {
    pub metrics: Arc<str>,
    pub state: Arc<str>,
    pub road: Arc<str>,
    pub actuator_force: Arc<str>,
    pub diagnostics: Arc<str>,
    pub clock: Arc<str>,
    pub parameter_events: Arc<str>,
}

impl TopicNames {
    pub fn resolve(a: &RosArgs) -> TopicNames {
        TopicNames {
            metrics: a.resolve("~/metrics").into(),
            state: a.resolve("~/state").into(),
            road: a.resolve("~/road").into(),
            actuator_force: a.resolve("~/actuator_force").into(),
            diagnostics: a.resolve("/diagnostics").into(),
            clock: a.resolve("/clock").into(),
            parameter_events: "/parameter_events".into(),
        }
    }
}

fn name(full: &str) -> Result<Name> {
    Name::parse(full).map_err(|e| anyhow!("topic name '{full}' is not valid: {e:?}"))
}

/// The DDS side of the loop: publishers, subscriptions and the optional recorder sink.
pub struct DdsIo {
    metrics: Publisher<Metrics>,
    state: Publisher<State>,
    clock: Publisher<Clock>,
    diagnostics: Publisher<DiagnosticArray>,
    road: Subscription<RoadProfile>,
    actuator: Subscription<ActuatorForce>,
    names: TopicNames,
    sink: Option<Box<dyn MessageSink>>,
    /// Wakes the loop when `road` or `actuator_force` has a message; `None` if it could not
    /// be set up (then inputs are taken at the next tick).
    waiter: Option<InputWaiter>,
    /// The waiter saw an input since the loop last looked.
    input_signalled: bool,
    listeners: Listeners,
}

/// Which of the loop's publishers have a matched subscription. A write that nobody can receive
/// is skipped (the ROS idiom `if (pub->get_subscription_count() > 0) pub->publish(...)`): with
/// volatile durability a reader that matches later would not get it anyway, and the recorder
/// sink still gets every message. Re-read every 20 ms from ros2-client's discovery data; until
/// the node is attached every write goes out.
struct Listeners {
    node: Option<Arc<Node>>,
    next_check_ns: u64,
    metrics: bool,
    state: bool,
    clock: bool,
    diagnostics: bool,
}

impl Listeners {
    const RECHECK_NS: u64 = 20_000_000;

    fn everyone() -> Listeners {
        Listeners { node: None, next_check_ns: 0, metrics: true, state: true, clock: true, diagnostics: true }
    }
}

impl DdsIo {
    /// Skip writes to topics nobody subscribes, as `node`'s discovery sees them.
    pub fn attach(&mut self, node: Arc<Node>) {
        self.listeners.node = Some(node);
        self.listeners.next_check_ns = 0;
    }

    fn refresh_listeners(&mut self) {
        let now = plant_loop::monotonic_ns();
        let l = &mut self.listeners;
        let Some(node) = &l.node else {
            return;
        };
        if now < l.next_check_ns {
            return;
        }
        l.next_check_ns = now + Listeners::RECHECK_NS;
        l.metrics = self.metrics.get_subscription_count(node) > 0;
        l.state = self.state.get_subscription_count(node) > 0;
        l.clock = self.clock.get_subscription_count(node) > 0;
        l.diagnostics = self.diagnostics.get_subscription_count(node) > 0;
    }

    /// Let the loop's wait end on the arrival of a road sample or an actuator force.
    fn wake_on_inputs(&mut self) -> std::io::Result<()> {
        let mut w = InputWaiter::new()?;
        w.add_input(&mut self.road)?;
        w.add_input(&mut self.actuator)?;
        self.waiter = Some(w);
        Ok(())
    }

    fn tap<T: serde::Serialize>(&mut self, topic: fn(&TopicNames) -> &Arc<str>, type_name: &'static str, stamp: Option<&Time>, msg: &T) {
        if let Some(sink) = &mut self.sink {
            if let Some(t) = Tapped::encode(topic(&self.names), type_name, stamp, msg) {
                sink.offer(t);
            }
        }
    }
}

/// Write `m` if someone listens (see [`Listeners`]).
fn write<T: serde::Serialize>(p: &Publisher<T>, listened: bool, m: T) -> Result<(), String> {
    if !listened {
        return Ok(());
    }
    p.publish(m).map_err(|e| format!("{e}"))
}

impl PlantIo for DdsIo {
    fn wait(&mut self, deadline_ns: u64) -> Wake {
        match &mut self.waiter {
            Some(w) => {
                let wake = w.wait(deadline_ns);
                self.input_signalled |= wake == Wake::Input;
                wake
            }
            None => plant_loop::sleep_to_deadline(deadline_ns),
        }
    }
    fn publish_metrics(&mut self, m: Metrics) -> Result<(), String> {
        self.tap(|n| &n.metrics, "half_car_msgs/msg/Metrics", Some(&m.header.stamp), &m);
        write(&self.metrics, self.listeners.metrics, m)
    }
    fn publish_state(&mut self, s: State) -> Result<(), String> {
        // Every publication starts with the state: the place to re-read who listens.
        self.refresh_listeners();
        self.tap(|n| &n.state, "half_car_msgs/msg/State", Some(&s.header.stamp), &s);
        write(&self.state, self.listeners.state, s)
    }
    fn publish_clock(&mut self, t: Time) -> Result<(), String> {
        let c = Clock { clock: t };
        self.tap(|n| &n.clock, "rosgraph_msgs/msg/Clock", Some(&c.clock), &c);
        write(&self.clock, self.listeners.clock, c)
    }
    fn publish_diagnostics(&mut self, d: &DiagnosticArray) -> Result<(), String> {
        self.refresh_listeners();
        self.tap(|n| &n.diagnostics, "diagnostic_msgs/msg/DiagnosticArray", Some(&d.header.stamp), d);
        write(&self.diagnostics, self.listeners.diagnostics, d.clone())
    }
    fn inputs_waiting(&mut self) -> bool {
        // Without a (working) waiter always look.
        self.waiter.as_ref().is_none_or(|w| w.is_blind()) || std::mem::take(&mut self.input_signalled)
    }
    fn take_road(&mut self) -> Option<RoadProfile> {
        let (m, _) = self.road.take().ok().flatten()?;
        self.tap(|n| &n.road, "half_car_msgs/msg/RoadProfile", Some(&m.header.stamp), &m);
        Some(m)
    }
    fn take_actuator(&mut self) -> Option<ActuatorForce> {
        let (m, _) = self.actuator.take().ok().flatten()?;
        self.tap(|n| &n.actuator_force, "half_car_msgs/msg/ActuatorForce", Some(&m.header.stamp), &m);
        Some(m)
    }
    fn sink_dropped(&self) -> u64 {
        self.sink.as_ref().map_or(0, |s| s.dropped())
    }
    fn record_parameter_event(&mut self, ev: &ParameterEvent) {
        self.tap(|n| &n.parameter_events, "rcl_interfaces/msg/ParameterEvent", Some(&ev.stamp), ev);
    }
    fn sink_error(&self) -> Option<String> {
        self.sink.as_ref().and_then(|s| s.error())
    }
}

/// The six parameter services and the event publisher, on their own thread.
struct ParamServer {
    describe: Server<DescribeParametersRequest, DescribeParametersResponse>,
    get_types: Server<GetParameterTypesRequest, GetParameterTypesResponse>,
    get: Server<GetParametersRequest, GetParametersResponse>,
    list: Server<ListParametersRequest, ListParametersResponse>,
    set: Server<SetParametersRequest, SetParametersResponse>,
    set_atomic: Server<SetParametersAtomicallyRequest, SetParametersAtomicallyResponse>,
    events: Publisher<ParameterEvent>,
    fqn: String,
    settings: PlantSettings,
    retunes: Sender<Retune>,
    log: Sender<LogLine>,
    /// The loop's clocks: event stamps, and the time a new road must catch up to.
    clock: Arc<plant_loop::SharedClock>,
}

fn create_server<Req, Resp>(node: &mut Node, fqn: &str, srv: &str, ty: &str) -> Result<Server<Req, Resp>>
where
    Req: Message + Clone + 'static,
    Resp: Message + 'static,
{
    node.create_server(
        ServiceMapping::Enhanced,
        &name(&format!("{fqn}/{srv}"))?,
        &ServiceTypeName::new("rcl_interfaces", ty),
        default_qos(),
        default_qos(),
    )
    .map_err(|e| anyhow!("cannot create service {fqn}/{srv}: {e:?}"))
}

impl ParamServer {
    fn stamp(&self) -> Time {
        let ns = self.clock.ros_ns.load(Ordering::Relaxed);
        Time { sec: (ns / 1_000_000_000) as i32, nanosec: (ns % 1_000_000_000) as u32 }
    }

    fn announce(&self, new: Vec<ros2_interfaces_jazzy_serde::rcl_interfaces::msg::Parameter>, changed: Vec<ros2_interfaces_jazzy_serde::rcl_interfaces::msg::Parameter>) {
        if new.is_empty() && changed.is_empty() {
            return;
        }
        let ev = params::event(&self.fqn, self.stamp(), new, changed);
        let _ = self.events.publish(ev);
    }

    /// Validate, build the road if needed, hand the change to the loop and announce it.
    fn commit(&mut self, next: PlantSettings) -> Result<(), String> {
        if next == self.settings {
            return Ok(());
        }
        let road = if plant_loop::road_changed(&self.settings, &next) {
            let profile = load_profile(&next).map_err(|e| e.to_string())?;
            let mut road = plant_loop::build_road(&next, profile)?;
            plant_loop::catch_up(&mut road, self.clock.sim_ns.load(Ordering::Relaxed) as f64 * 1e-9);
            Some(road)
        } else {
            None
        };
        let changed = params::changed(&self.settings, &next);
        let names: Vec<String> = changed.iter().map(|p| format!("{} = {}", p.name, show(&p.value))).collect();
        self.settings = next.clone();
        let _ = self.retunes.send(Retune { settings: next, road });
        let _ = self.log.send(LogLine { level: Level::Info, text: format!("parameters set: {}", names.join(", ")) });
        self.announce(Vec::new(), changed);
        Ok(())
    }

    fn serve(&mut self) {
        while let Ok(Some((id, req))) = self.describe.receive_request() {
            let descriptors = req.names.iter().map(|n| params::describe(n)).collect();
            let _ = self.describe.send_response(id, DescribeParametersResponse { descriptors });
        }
        while let Ok(Some((id, req))) = self.get_types.receive_request() {
            let types = req.names.iter().map(|n| params::get_type(n)).collect();
            let _ = self.get_types.send_response(id, GetParameterTypesResponse { types });
        }
        while let Ok(Some((id, req))) = self.get.receive_request() {
            let values = req.names.iter().map(|n| params::get(&self.settings, n)).collect();
            let _ = self.get.send_response(id, GetParametersResponse { values });
        }
        while let Ok(Some((id, req))) = self.list.receive_request() {
            let _ = self.list.send_response(id, ListParametersResponse { result: params::list(&req.prefixes, req.depth) });
        }
        while let Ok(Some((id, req))) = self.set.receive_request() {
            let (next, mut results) = params::set_each(&self.settings, &req.parameters);
            if let Err(reason) = self.commit(next) {
                // The road of the accepted ones could not be built: nothing changes.
                results = results.iter().map(|_| SetParametersResult { successful: false, reason: reason.clone() }).collect();
            }
            self.log_refusals(&results);
            let _ = self.set.send_response(id, SetParametersResponse { results });
        }
        while let Ok(Some((id, req))) = self.set_atomic.receive_request() {
            let result = match params::set_atomically(&self.settings, &req.parameters).and_then(|n| self.commit(n)) {
                Ok(()) => SetParametersResult { successful: true, reason: String::new() },
                Err(reason) => SetParametersResult { successful: false, reason },
            };
            self.log_refusals(std::slice::from_ref(&result));
            let _ = self.set_atomic.send_response(id, SetParametersAtomicallyResponse { result });
        }
    }

    fn log_refusals(&self, results: &[SetParametersResult]) {
        for r in results.iter().filter(|r| !r.successful) {
            let _ = self.log.send(LogLine { level: Level::Warn, text: format!("parameter set refused: {}", r.reason) });
        }
    }

    fn run(mut self, stop: Arc<AtomicBool>) {
        let mut poll = match Poll::new() {
            Ok(p) => p,
            Err(e) => {
                let _ = self.log.send(LogLine { level: Level::Error, text: format!("parameter services: {e}") });
                return;
            }
        };
        let reg = poll.registry();
        let _ = reg.register(&mut self.describe, Token(0), Interest::READABLE);
        let _ = reg.register(&mut self.get_types, Token(1), Interest::READABLE);
        let _ = reg.register(&mut self.get, Token(2), Interest::READABLE);
        let _ = reg.register(&mut self.list, Token(3), Interest::READABLE);
        let _ = reg.register(&mut self.set, Token(4), Interest::READABLE);
        let _ = reg.register(&mut self.set_atomic, Token(5), Interest::READABLE);
        let mut events = Events::with_capacity(16);
        while !stop.load(Ordering::Relaxed) {
            let _ = poll.poll(&mut events, Some(Duration::from_millis(100)));
            // Edge-triggered: answer everything that is queued on any wake-up.
            self.serve();
        }
    }
}

fn show(v: &ros2_interfaces_jazzy_serde::rcl_interfaces::msg::ParameterValue) -> String {
    params::from_ros("", v).map(|p| p.to_string()).unwrap_or_default()
}

/// Samples of the `file` road source (read here, never on the loop thread).
pub fn load_profile(s: &PlantSettings) -> Result<Option<Arc<RoadSamples>>> {
    if s.road.source != RoadSource::File {
        return Ok(None);
    }
    if s.road.file.is_empty() {
        return Err(anyhow!("road.source is 'file' but road.file is empty: set road.file to a CSV with columns t, zf[, zr]"));
    }
    Ok(Some(Arc::new(crate::io::load_road_file(Path::new(&s.road.file))?)))
}

/// Settings from the embedded defaults and the command line (files, then `-p`, in order).
pub fn settings_from_args(a: &RosArgs) -> Result<PlantSettings> {
    table::apply(&PlantSettings::default(), &a.params, Typing::Lenient, false).map_err(|e| anyhow!("{e}"))
}

fn domain_id() -> Result<u16> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(s) if s.trim().is_empty() => Ok(0),
        Ok(s) => s
            .trim()
            .parse::<u16>()
            .ok()
            .filter(|d| *d <= 232)
            .ok_or_else(|| anyhow!("ROS_DOMAIN_ID='{s}' is not a domain id: allowed are integers 0..=232")),
    }
}

/// Options for embedding (the recorder, tests): where copies of the messages go.
#[derive(Default)]
pub struct NodeExtras {
    /// Every message the loop publishes or receives (metrics, state, clock, diagnostics, road,
    /// actuator_force) and the parameter events, stamped when they took effect; called on the
    /// integration thread.
    pub sink: Option<Box<dyn MessageSink>>,
}

/// Run the node until SIGINT/SIGTERM or `stop_after_s`; returns the loop's summary.
pub fn run(args: &RosArgs, extras: NodeExtras) -> Result<Summary> {
    let settings = settings_from_args(args)?;
    let profile = load_profile(&settings)?;
    let sim = plant_loop::initial_simulation(&settings, profile).map_err(|e| anyhow!(e))?;
    let names = TopicNames::resolve(args);
    let fqn = args.fully_qualified_name();

    let stop = stop_on_signals()?;

    // The recorder (record.enabled) unless the embedder brought its own sink.
    let recorder = match (&extras.sink, settings.record_enabled) {
        (None, true) => Some(super::record::start(&settings, &names)),
        _ => None,
    };
    let sink = extras.sink.or_else(|| recorder.as_ref().map(|r| Box::new(super::record::RecorderSink::new(r.clone())) as Box<dyn MessageSink>));

    let (context, mut node) = create_node(args)?;

    let t_metrics = topic(&node, &names.metrics, "half_car_msgs", "Metrics")?;
    let t_state = topic(&node, &names.state, "half_car_msgs", "State")?;
    let t_road = topic(&node, &names.road, "half_car_msgs", "RoadProfile")?;
    let t_act = topic(&node, &names.actuator_force, "half_car_msgs", "ActuatorForce")?;
    let t_diag = topic(&node, &names.diagnostics, "diagnostic_msgs", "DiagnosticArray")?;
    let t_clock = topic(&node, &names.clock, "rosgraph_msgs", "Clock")?;
    let pe = |e| anyhow!("cannot create publisher: {e:?}");
    let se = |e| anyhow!("cannot create subscription: {e:?}");
    let mut io = DdsIo {
        metrics: node.create_publisher(&t_metrics, Some(loop_qos())).map_err(pe)?,
        state: node.create_publisher(&t_state, Some(loop_qos())).map_err(pe)?,
        clock: node.create_publisher(&t_clock, Some(loop_qos())).map_err(pe)?,
        diagnostics: node.create_publisher(&t_diag, Some(loop_qos())).map_err(pe)?,
        road: node.create_subscription(&t_road, None).map_err(se)?,
        actuator: node.create_subscription(&t_act, None).map_err(se)?,
        names: names.clone(),
        sink,
        waiter: None,
        input_signalled: false,
        listeners: Listeners::everyone(),
    };
    let wake_error = io.wake_on_inputs().err();

    let (retune_tx, retune_rx) = channel::<Retune>();
    let (log_tx, log_rx) = channel::<LogLine>();
    let mut plant = PlantLoop::new(settings.clone(), sim, io, &fqn, log_tx.clone());
    let events_topic = context.get_parameter_events_topic();
    let params = ParamServer {
        describe: create_server(&mut node, &fqn, "describe_parameters", "DescribeParameters")?,
        get_types: create_server(&mut node, &fqn, "get_parameter_types", "GetParameterTypes")?,
        get: create_server(&mut node, &fqn, "get_parameters", "GetParameters")?,
        list: create_server(&mut node, &fqn, "list_parameters", "ListParameters")?,
        set: create_server(&mut node, &fqn, "set_parameters", "SetParameters")?,
        set_atomic: create_server(&mut node, &fqn, "set_parameters_atomically", "SetParametersAtomically")?,
        events: node.create_publisher(&events_topic, Some(parameter_events_qos())).map_err(pe)?,
        fqn: fqn.clone(),
        settings: settings.clone(),
        retunes: retune_tx,
        log: log_tx.clone(),
        clock: plant.clock(),
    };
    params.announce(params::all(&settings), Vec::new());

    let spin_thread = spawn_spinner(&mut node)?;
    // Shared from here on: the loop asks it who subscribes; it comes back whole at the end.
    let node = Arc::new(node);
    plant.io_mut().attach(Arc::clone(&node));
    let param_stop = Arc::new(AtomicBool::new(false));
    let param_thread = {
        let s = Arc::clone(&param_stop);
        std::thread::Builder::new().name("parameters".into()).spawn(move || params.run(s)).context("cannot start the parameter thread")?
    };
    let loop_stop = Arc::clone(&stop);
    let loop_thread = std::thread::Builder::new()
        .name("plant_loop".into())
        .spawn(move || plant.run(&retune_rx, &loop_stop))
        .context("cannot start the plant loop thread")?;
    drop(log_tx);

    let rosout = node.logging_handle();
    let base = args.node_name.clone();
    let emit = |l: LogLine| {
        let (tag, lvl) = match l.level {
            Level::Info => ("INFO", LogLevel::Info),
            Level::Warn => ("WARN", LogLevel::Warn),
            Level::Error => ("ERROR", LogLevel::Error),
        };
        eprintln!("[{tag}] [{base}]: {}", l.text);
        rosout.rosout_raw(ros2_client::builtin_interfaces::Time::now(), lvl, &base, &l.text, file!(), "half_car_node", line!());
    };
    emit(LogLine {
        level: Level::Info,
        text: format!(
            "{fqn} started: absorber {}, road {}, {} Hz integration, {} Hz publishing, {}; topics {} {} {} {}",
            settings.params.kind.name(),
            settings.road.source,
            settings.rate_hz,
            settings.publish_rate_hz,
            if settings.sim_time { format!("sim time (real_time_factor {})", settings.real_time_factor) } else { "wall clock".into() },
            names.metrics,
            names.state,
            names.road,
            names.actuator_force
        ),
    });
    if let Some(e) = wake_error {
        emit(LogLine { level: Level::Warn, text: format!("inputs are taken at the next tick only (cannot wait on them: {e})") });
    }
    // Main thread: relay log lines until the loop ends (signal or stop_after_s).
    while !loop_thread.is_finished() {
        if let Ok(l) = log_rx.recv_timeout(Duration::from_millis(50)) {
            emit(l);
        }
    }
    stop.store(true, Ordering::Relaxed);
    let summary = loop_thread.join().map_err(|_| anyhow!("the plant loop panicked"))?;
    for l in log_rx.try_iter() {
        emit(l);
    }
    param_stop.store(true, Ordering::Relaxed);
    let _ = param_thread.join();
    if let Some(r) = recorder {
        emit(super::record::finish(r));
    }
    drop(rosout);
    // The loop thread has ended, and its copy with it.
    let node = Arc::try_unwrap(node).map_err(|_| anyhow!("the node is still shared at exit"))?;
    leave_graph(context, node, spin_thread);
    Ok(summary)
}

/// A set flag once SIGINT or SIGTERM arrives.
pub fn stop_on_signals() -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&stop)).context("cannot install signal handlers")?;
    }
    Ok(stop)
}

/// The DDS participant on `ROS_DOMAIN_ID` (ros2-client ignores the variable) and the node named
/// by the command line, with our own parameter services instead of the crate's.
pub fn create_node(args: &RosArgs) -> Result<(Context, Node)> {
    let fqn = args.fully_qualified_name();
    let context = Context::with_options(ContextOptions::new().domain_id(domain_id()?))
        .map_err(|e| anyhow!("cannot create the DDS participant: {e:?}"))?;
    let node = context
        .new_node(
            NodeName::new(&args.namespace, &args.node_name).map_err(|e| anyhow!("node name {fqn}: {e:?}"))?,
            NodeOptions::new().enable_rosout(true).start_parameter_services(false),
        )
        .map_err(|e| anyhow!("cannot create node {fqn}: {e:?}"))?;
    Ok((context, node))
}

/// Run the node's discovery spinner on its own thread.
pub fn spawn_spinner(node: &mut Node) -> Result<std::thread::JoinHandle<()>> {
    let spinner = node.spinner().map_err(|e| anyhow!("cannot create the spinner: {e:?}"))?;
    std::thread::Builder::new()
        .name("spinner".into())
        .spawn(move || {
            let _ = futures::executor::block_on(spinner.spin());
        })
        .context("cannot start the spinner thread")
}

/// Leave the graph now: stop discovery, then drop the node and the participant, which
/// announces their end (otherwise peers keep a ghost until the ~50 s lease runs out).
pub fn leave_graph(context: Context, node: Node, spinner: std::thread::JoinHandle<()>) {
    node.stop_spinner();
    let _ = spinner.join();
    drop(node);
    drop(context);
}

/// Create a topic by its resolved name.
pub fn topic(node: &Node, full_name: &str, pkg: &str, ty: &str) -> Result<ros2_client::dds::rustdds::Topic> {
    node.create_topic(&name(full_name)?, MessageTypeName::new(pkg, ty), &default_qos())
        .map_err(|e| anyhow!("topic {full_name}: {e:?}"))
}
