//! `half_car_node` assembled: the DDS participant and node, the loop on its transport and the
//! recorder tap, the parameter thread, the spinner, and the shutdown that takes the node off
//! the graph at once.
//!
//! Threads: the integration loop (owns the plant, publishes and takes messages: DDS writes are
//! queued to RustDDS's own event thread, takes read its cache, neither waits on the network);
//! the parameter thread (serves the six services, validates, publishes /parameter_events,
//! builds new roads incl. file reads); the spinner (discovery); main (signals, log lines,
//! freed memory back to the OS).

use super::args::RosArgs;
use super::dds_io::{self, DdsIo};
use super::control_services::ControlServices;
use super::loop_handle::LoopHandle;
use super::managed::{finished_line, Managed, RecorderSlot, RecordingPlan};
use super::param_server::ParamServer;
use super::NodeError;
use crate::config::table::{self, Typing};
use crate::config::{PlantSettings, SyncMode};
use crate::interface::{parameters, types, Tap, TopicNames};
use crate::plant_loop::{self, Level, LogLine, LoopStats, PlantLoop, RunState};
use crate::recorder::{self, RecorderOptions, RecorderTap};
use ros2_client::log::LogLevel;
use ros2_client::rosout::RosoutRaw;
use super::dds_io::name;
use super::graph::GraphWatcher;
use crate::heap::HeapTrim;
use ros2_client::{Context, ContextOptions, MessageTypeName, Node, NodeName, NodeOptions};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::channel;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Whether the plant declares a parameter of this name (for the `/**` sections of files). A
/// renamed one counts: an old file's `sync` is refused with its new name, not left out unseen.
pub fn declares(name: &str) -> bool {
    table::find(name).is_some() || table::new_name(name).is_some()
}

/// Settings from the embedded defaults and the command line (files, then `-p`, in order).
pub fn settings_from_args(a: &RosArgs) -> Result<PlantSettings, NodeError> {
    Ok(table::apply(&PlantSettings::default(), &a.params, Typing::Strict, false)?)
}

fn domain_id() -> Result<u16, NodeError> {
    match std::env::var("ROS_DOMAIN_ID") {
        Err(_) => Ok(0),
        Ok(s) if s.trim().is_empty() => Ok(0),
        Ok(s) => s.trim().parse::<u16>().ok().filter(|d| *d <= 232).ok_or(NodeError::DomainId(s)),
    }
}

/// Options for embedding (tests, other recorders): where copies of the messages go.
#[derive(Default)]
pub struct NodeExtras {
    /// Every message the loop publishes or receives (metrics, state, clock, diagnostics, road,
    /// actuator_force) and the parameter events, stamped when they took effect; called on the
    /// integration thread. Replaces the recorder of `record.enabled`.
    pub tap: Option<Box<dyn Tap>>,
}

/// The node's topic names: resolved and remapped as the command line says.
pub fn topic_names(a: &RosArgs) -> TopicNames {
    TopicNames::resolve(|n| a.resolve(n))
}

/// Run the node until SIGINT/SIGTERM or `stop_after_s`; returns what the loop measured.
pub fn run(args: &RosArgs, extras: NodeExtras) -> Result<LoopStats, NodeError> {
    crate::heap::pin_mmap_threshold();
    let settings = settings_from_args(args)?;
    let profile = crate::io::road_profile(&settings)?;
    let sim = plant_loop::initial_simulation(&settings, profile)?;
    let names = topic_names(args);
    if let Some((a, b, name)) = names.collision(settings.standard.ros2_control) {
        return Err(NodeError::Args(super::args::ArgsError::TopicsCollide { a, b, name: name.to_string() }));
    }
    let fqn = args.fully_qualified_name();

    let stop = stop_on_signals()?;
    // Before the threads and buffers are made: with MCL_FUTURE they are locked as they come.
    let locked = super::rt::lock_memory(&settings.rt);

    // The recorder (record.enabled) unless the embedder brought its own tap. In sim time as
    // fast as possible nothing is late: the loop waits for the recorder rather than drop.
    // A managed node opens its recording at configure, into the slot (see `managed`).
    let managed = settings.lifecycle;
    let slot = (managed && extras.tap.is_none() && settings.record_enabled).then(RecorderSlot::default);
    let recorder = match (&extras.tap, settings.record_enabled) {
        (None, true) if !managed => {
            // The loop makes the tap lossless in sim time as fast as possible (nothing is late
            // there), also after a change of real_time_factor at run time.
            let opts = RecorderOptions::for_node(&settings.record_path, &fqn, record_split(&settings));
            Some(recorder::record_topics(opts, &names)?)
        }
        _ => None,
    };
    let tap = extras.tap.or_else(|| recorder.as_ref().map(|r| Box::new(RecorderTap::new(Arc::clone(r))) as Box<dyn Tap>));
    let tap = tap.or_else(|| slot.clone().map(|s| Box::new(s) as Box<dyn Tap>));

    let (context, mut node) = create_node(args)?;

    let pe = |e| NodeError::Dds(format!("cannot create publisher: {e:?}"));
    let se = |e| NodeError::Dds(format!("cannot create subscription: {e:?}"));
    let t_metrics = topic(&node, &names.metrics, types::METRICS)?;
    let t_state = topic(&node, &names.state, types::STATE)?;
    let t_road = topic(&node, &names.road, types::ROAD_PROFILE)?;
    let t_act = topic(&node, &names.actuator_force, types::ACTUATOR_FORCE)?;
    let t_diag = topic(&node, &names.diagnostics, types::DIAGNOSTIC_ARRAY)?;
    let lockstep = settings.sync.mode == SyncMode::Lockstep;
    // Nothing is late in lockstep, nor in sim time as fast as possible: there a reliable
    // reader's full window is waited out (every message arrives), elsewhere it drops the sample.
    // Chosen at start (the QoS is the writers'); `DdsIo::set_lossless` follows later changes of
    // real_time_factor (see docs/ros_node.md, "Sim time").
    let lossless = lockstep || (settings.sim_time && settings.real_time_factor == 0.0);
    let lq = || if lossless && !lockstep { dds_io::fast_lossless_qos() } else { dds_io::loop_qos() };
    let standard = {
        let on = &settings.standard;
        let latched = dds_io::qos(crate::interface::Qos::LATCHED);
        let tf_qos = lq().history(ros2_client::qos::History::KeepLast { depth: 100 });
        dds_io::StandardPublishers {
            tf: optional_publisher(&mut node, on.tf, &names.tf, types::TF_MESSAGE, tf_qos)?,
            tf_static: optional_publisher(&mut node, on.tf, &names.tf_static, types::TF_MESSAGE, latched.clone())?,
            imu: optional_publisher(&mut node, on.imu, &names.imu, types::IMU, lq())?,
            joint_states: optional_publisher(&mut node, on.joint_states, &names.joint_states, types::JOINT_STATE, lq())?,
            robot_description: optional_publisher(&mut node, on.robot_description, &names.robot_description, types::STRING, latched)?,
            robot_joint_states: optional_publisher(&mut node, on.ros2_control, &names.robot_joint_states, types::JOINT_STATE, lq())?,
        }
    };
    let mut io = DdsIo::new(
        node.create_publisher(&t_metrics, Some(lq())).map_err(pe)?,
        node.create_publisher(&t_state, Some(lq())).map_err(pe)?,
        match settings.sim_time {
            true => Some(node.create_publisher(&topic(&node, &names.clock, types::CLOCK)?, Some(lq())).map_err(pe)?),
            false => None,
        },
        node.create_publisher(&t_diag, Some(lq())).map_err(pe)?,
        node.create_subscription(&t_road, None).map_err(se)?,
        node.create_subscription(&t_act, None).map_err(se)?,
        match settings.standard.ros2_control {
            true => Some(node.create_subscription(&topic(&node, &names.robot_joint_commands, types::JOINT_STATE)?, None).map_err(se)?),
            false => None,
        },
        standard,
        names.clone(),
        settings.blocked_reader,
    );
    let wake_error = io.wake_on_inputs().err();
    let nudge = io.nudger();
    if lossless {
        io.writes_wait(Arc::clone(&stop));
    }

    let (retune_tx, retune_rx) = channel::<plant_loop::Command>();
    let (log_tx, log_rx) = channel::<LogLine>();
    io.report_to(log_tx.clone());
    let mut plant = PlantLoop::new(settings.clone(), sim, io, names.clone(), &fqn, log_tx.clone());
    if let Some(t) = tap {
        plant.set_tap(t);
    }
    if managed {
        plant.set_run_state(RunState::Inactive);
    }
    let events_topic = context.get_parameter_events_topic();
    let events = node
        .create_publisher(&events_topic, Some(dds_io::qos(crate::interface::Qos::PARAMETER_EVENTS)))
        .map_err(pe)?;
    let graph = {
        let log = log_tx.clone();
        GraphWatcher::follow(&context, move |text| {
            let _ = log.send(LogLine { level: Level::Warn, text });
        })?
    };
    let matches = graph.matches();
    let handle = LoopHandle::new(retune_tx.clone(), nudge);
    let params = ParamServer::new(&mut node, &matches, &fqn, events, settings.clone(), retune_tx, log_tx.clone(), plant.clock())?;
    let lifecycle = match managed {
        true => {
            let plan = slot.map(|slot| RecordingPlan { slot, path: settings.record_path.clone(), split: record_split(&settings), fqn: fqn.clone(), names: names.clone() });
            Some(Managed::new(&mut node, &matches, &fqn, plan, log_tx.clone())?)
        }
        false => None,
    };
    let control = ControlServices::new(&mut node, &matches, &fqn, handle, lifecycle)?;
    params.announce(parameters::all(&settings), Vec::new());

    super::graph::announce(&mut node)?;
    plant.transport_mut().attach(matches);
    let param_stop = Arc::new(AtomicBool::new(false));
    let param_thread = {
        let s = Arc::clone(&param_stop);
        std::thread::Builder::new()
            .name("parameters".into())
            .spawn(move || params.run(s))
            .map_err(|cause| NodeError::Io { what: "cannot start the parameter thread", cause })?
    };
    let control_thread = {
        let s = Arc::clone(&param_stop);
        std::thread::Builder::new()
            .name("control".into())
            .spawn(move || control.run(s))
            .map_err(|cause| NodeError::Io { what: "cannot start the control services thread", cause })?
    };
    let loop_stop = Arc::clone(&stop);
    let (rt_priority, rt_log) = (settings.rt.priority, log_tx.clone());
    let loop_thread = std::thread::Builder::new()
        .name("plant_loop".into())
        .spawn(move || {
            if let Some(o) = super::rt::set_loop_priority(rt_priority) {
                let _ = rt_log.send(LogLine { level: if o.applied { Level::Info } else { Level::Warn }, text: o.text });
            }
            drop(rt_log);
            let stats = plant.run(&retune_rx, &loop_stop);
            plant.transport_mut().linger();
            stats
        })
        .map_err(|cause| NodeError::Io { what: "cannot start the plant loop thread", cause })?;
    drop(log_tx);

    let rosout = node.logging_handle();
    // The logger name as rclcpp forms it: `car1.half_car` for /car1/half_car.
    let base = fqn.trim_start_matches('/').replace('/', ".");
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
            match (lockstep, settings.sim_time) {
                (true, _) => format!("sim time in lockstep (sync.period_s {} s)", settings.sync.period_s),
                (false, true) => format!("sim time (real_time_factor {})", settings.real_time_factor),
                (false, false) => "wall clock".into(),
            },
            names.metrics,
            names.state,
            names.road,
            names.actuator_force
        ),
    });
    if let Some(r) = &recorder {
        emit(LogLine { level: Level::Info, text: format!("recording to {}", r.path().display()) });
    }
    if settings.standard.ros2_control {
        emit(LogLine {
            level: Level::Info,
            text: format!(
                "ros2_control topic-based interface ({}): joint states on {}, effort commands for {} and {} from {}",
                crate::interface::standard::ROS2_CONTROL_PLUGIN,
                names.robot_joint_states,
                crate::interface::standard::SUSPENSION_JOINTS[0],
                crate::interface::standard::SUSPENSION_JOINTS[1],
                names.robot_joint_commands
            ),
        });
    }
    if let Some(o) = locked {
        emit(LogLine { level: if o.applied { Level::Info } else { Level::Warn }, text: o.text });
    }
    for text in &args.ignored {
        emit(LogLine { level: Level::Info, text: text.clone() });
    }
    for text in &args.warnings {
        emit(LogLine { level: Level::Warn, text: text.clone() });
    }
    for w in args.unmatched_remaps(&TopicNames::UNRESOLVED) {
        emit(LogLine { level: Level::Warn, text: w });
    }
    if let Some(e) = wake_error {
        emit(LogLine { level: Level::Warn, text: format!("inputs are taken at the next tick only (cannot wait on them: {e})") });
    }
    // Main thread: relay log lines until the loop ends (signal or stop_after_s), and give
    // freed memory back to the OS now and then.
    let mut heap_trim = HeapTrim::new(Instant::now());
    while !loop_thread.is_finished() {
        if let Ok(l) = log_rx.recv_timeout(Duration::from_millis(50)) {
            emit(l);
        }
        heap_trim.tick(Instant::now());
    }
    stop.store(true, Ordering::Relaxed);
    let stats = loop_thread.join().map_err(|_| NodeError::Panicked)?;
    for l in log_rx.try_iter() {
        emit(l);
    }
    param_stop.store(true, Ordering::Relaxed);
    let _ = param_thread.join();
    let still_open = control_thread.join().ok().flatten();
    for l in log_rx.try_iter() {
        emit(l);
    }
    if let Some(r) = recorder.or(still_open) {
        emit(finished_line(recorder::finish(r)));
    }
    drop(rosout);
    leave_graph(context, node, graph);
    Ok(stats)
}

/// A set flag once SIGINT, SIGTERM or SIGHUP arrives.
pub fn stop_on_signals() -> Result<Arc<AtomicBool>, NodeError> {
    let stop = Arc::new(AtomicBool::new(false));
    // SIGHUP too: a closed terminal or a dropped SSH session stops the node as Ctrl-C does,
    // with its recording finished.
    for sig in [signal_hook::consts::SIGINT, signal_hook::consts::SIGTERM, signal_hook::consts::SIGHUP] {
        signal_hook::flag::register(sig, Arc::clone(&stop)).map_err(|cause| NodeError::Io { what: "cannot install signal handlers", cause })?;
    }
    Ok(stop)
}

/// The DDS participant on `ROS_DOMAIN_ID` (ros2-client ignores the variable) and the node named
/// by the command line, with our own parameter services instead of the crate's.
pub fn create_node(args: &RosArgs) -> Result<(Context, Node), NodeError> {
    let fqn = args.fully_qualified_name();
    let context = Context::with_options(ContextOptions::new().domain_id(domain_id()?))
        .map_err(|e| NodeError::Dds(format!("cannot create the DDS participant: {e:?}")))?;
    let node = context
        .new_node(
            NodeName::new(&args.namespace, &args.node_name).map_err(|e| NodeError::Dds(format!("node name {fqn}: {e:?}")))?,
            NodeOptions::new().enable_rosout(true).start_parameter_services(false),
        )
        .map_err(|e| NodeError::Dds(format!("cannot create node {fqn}: {e:?}")))?;
    Ok((context, node))
}

/// Leave the graph now: stop following it, then drop the node and the participant, which
/// announces their end (otherwise peers keep a ghost until the ~50 s lease runs out).
pub fn leave_graph(context: Context, node: Node, graph: GraphWatcher) {
    graph.stop();
    drop(node);
    drop(context);
}

/// A publisher of `name` if `on` (a standard interface switched on by `publish.*`).
fn optional_publisher<M: ros2_client::Message>(node: &mut Node, on: bool, name: &str, type_name: &'static str, q: ros2_client::QosProfile) -> Result<Option<ros2_client::Publisher<M>>, NodeError> {
    if !on {
        return Ok(None);
    }
    let t = topic(node, name, type_name)?;
    let p = node.create_publisher(&t, Some(q)).map_err(|e| NodeError::Dds(format!("cannot create publisher {name}: {e:?}")))?;
    Ok(Some(p))
}

/// Create a topic by its resolved name and full type name (`pkg/msg/Type`).
pub fn topic(node: &Node, full_name: &str, type_name: &str) -> Result<ros2_client::dds::rustdds::Topic, NodeError> {
    let (pkg, ty) = types::split(type_name);
    node.create_topic(&name(full_name)?, MessageTypeName::new(pkg, ty), &dds_io::default_qos())
        .map_err(|e| NodeError::Dds(format!("topic {full_name}: {e:?}")))
}

/// The recording's parts (`record.max_duration_s`, `record.max_bytes`).
fn record_split(s: &PlantSettings) -> recorder::Split {
    recorder::Split { max_duration_ns: (s.record_max_duration_s * 1e9) as u64, max_bytes: s.record_max_bytes.max(0) as u64 }
}
