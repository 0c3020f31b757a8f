//! The definition of every named parameter: type, what a change of it affects, description,
//! range or choices, whether it is read-only while running, and its getter/setter.

use super::settings::{limits as run_limits, OnBlockedReader, RoadSource};
use super::sync::{limits as sync_limits, SyncInputs, SyncMode};
use super::table::{Affects, ParamDef, ParamType, ParamValue, Setter};
use crate::physics::params::limits as phys;
use crate::physics::{AbsorberKind, TyreContact};
use crate::road::iso8608::limits as road_limits;
use crate::validation::Range;

macro_rules! double {
    ($name:literal, $affects:expr, $desc:literal, $range:expr, $ro:expr, |$s:ident| $place:expr) => {
        ParamDef {
            name: $name,
            affects: $affects,
            ty: ParamType::Double,
            description: $desc,
            range: Some($range),
            choices: &[],
            read_only: $ro,
            get: |$s| ParamValue::Double($place),
            set: Setter::Double(|$s, x| $place = x),
        }
    };
}

macro_rules! boolean {
    ($name:literal, $affects:expr, $desc:literal, $ro:expr, |$s:ident| $place:expr) => {
        ParamDef {
            name: $name,
            affects: $affects,
            ty: ParamType::Bool,
            description: $desc,
            range: None,
            choices: &[],
            read_only: $ro,
            get: |$s| ParamValue::Bool($place),
            set: Setter::Bool(|$s, b| $place = b),
        }
    };
}

const KB_ANY: Range = Range::new(0.0, 1e10, "N/m (IDES) or N/m^3 (INES)");
// The descriptors of the split sizes include 0 (off); `PlantSettings::validate` refuses what lies
// between 0 and the lower bound.
const RECORD_MAX_DURATION_S_ANY: Range = Range::new(0.0, run_limits::RECORD_MAX_DURATION_S.max, "s");
const RECORD_MAX_BYTES_ANY: Range = Range::new(0.0, run_limits::RECORD_MAX_BYTES.max, "bytes");
const CB_ANY: Range = Range::new(0.0, 1e8, "N s/m^3 (IDES) or N s/m (INES)");

/// Names that are no longer parameters, with the one to write instead: `sync` became `sync.mode`
/// because no name may be the prefix of another (`sync` beside `sync.period_s` cannot be written
/// as nested YAML, so `ros2 param dump` failed on it); `sim_time` became `use_sim_time`, the name
/// every ROS node declares (one name, not two for one setting).
pub static RENAMED: &[(&str, &str)] = &[("sim_time", "use_sim_time"), ("sync", "sync.mode")];

/// Every parameter, in the order `ros2 param list` shows them (sorted by name).
pub static PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "absorber",
        affects: Affects::PLANT,
        ty: ParamType::String,
        description: "Absorber variant: original (no absorber), ines (inerter + cubic spring + linear damper) or ides (inerter + linear spring + displacement-modulated damper). Switching it alone resets kb and cb of both axles to the new kind's defaults (their units differ); set them in the same atomic request to choose others.",
        range: None,
        choices: &["original", "ines", "ides"],
        read_only: false,
        get: |s| ParamValue::String(s.params.kind.name().to_string()),
        set: Setter::Str(|s, v| {
            let kind: AbsorberKind = v.parse()?;
            if kind != s.params.kind {
                let d = kind.default_params();
                for a in [&mut s.params.front, &mut s.params.rear] {
                    a.kb = d.kb;
                    a.cb = d.cb;
                }
                s.params.kind = kind;
            }
            Ok(())
        }),
    },
    double!("actuator.max_force", Affects::NONE, "Largest actuator force per axle, N: a larger command is saturated to it (and counted as actuator_saturated).", run_limits::MAX_ACTUATOR_FORCE, false, |s| s.limits.max_actuator_force),
    double!("actuator_timeout_s", Affects::NONE, "Actuator force falls back to zero when no ActuatorForce arrived for this long of simulated time, s (0: hold forever); each timeout is counted (actuator_timed_out), logged and makes /diagnostics WARN. The default suits command streams of 10 Hz and faster (2.5 periods at 10 Hz).", run_limits::ACTUATOR_TIMEOUT_S, false, |s| s.actuator_timeout_s),
    ParamDef {
        name: "blocked_reader.on_timeout",
        affects: Affects::NONE,
        ty: ParamType::String,
        description: "What a write does after waiting blocked_reader.timeout_s: continue (it gives the sample up and writes on without waiting, counting what that topic's readers miss as blocked_reader_missed, until they take samples again) or stop (the node stops with an error, its recording closed).",
        range: None,
        choices: &OnBlockedReader::NAMES,
        read_only: true,
        get: |s| ParamValue::String(s.blocked_reader.on_timeout.name().to_string()),
        set: Setter::Str(|s, v| {
            s.blocked_reader.on_timeout = v.parse()?;
            Ok(())
        }),
    },
    double!("blocked_reader.timeout_s", Affects::NONE, "Longest wall time a lossless write (lockstep, or use_sim_time with real_time_factor 0) waits for a reliable reader that does not take its samples (a stopped or stalled subscriber), s; after 0.5 s the wait is reported on the log and /diagnostics, naming the topic. Then blocked_reader.on_timeout decides.", run_limits::BLOCKED_READER_TIMEOUT_S, true, |s| s.blocked_reader.timeout_s),
    ParamDef {
        name: "files.load_timeout_s",
        affects: Affects::NONE,
        ty: ParamType::Double,
        description: "Longest a road file may take to load (on its own thread), s; a slower one is refused.",
        range: Some(run_limits::LOAD_TIMEOUT_S),
        choices: &[],
        read_only: true,
        get: |s| ParamValue::Double(s.files.load_timeout_s),
        set: Setter::Double(|s, x| s.files.load_timeout_s = x),
    },
    ParamDef {
        name: "files.max_bytes",
        affects: Affects::NONE,
        ty: ParamType::Integer,
        description: "Largest file the node reads (road.file), bytes.",
        range: Some(run_limits::FILE_MAX_BYTES),
        choices: &[],
        read_only: true,
        get: |s| ParamValue::Integer(s.files.max_bytes),
        set: Setter::Integer(|s, i| s.files.max_bytes = i),
    },
    ParamDef {
        name: "files.roots",
        affects: Affects::NONE,
        ty: ParamType::String,
        description: "Folders, colon separated, under which road.file may name a file (relative ones from the node's working folder). Only regular files are read; a file outside them, absent or not a regular file gets one and the same refusal.",
        range: None,
        choices: &[],
        read_only: true,
        get: |s| ParamValue::String(s.files.roots.clone()),
        set: Setter::Str(|s, v| {
            s.files.roots = v.to_string();
            Ok(())
        }),
    },
    ParamDef {
        name: "frame_prefix",
        affects: Affects::NONE,
        ty: ParamType::String,
        description: "Prefix of every tf frame the plant publishes (odom, base_link, imu_link, front_wheel, ...), so that several plants share one tf tree: names each ended by /, e.g. car1/ or fleet/car1/; empty: the namespace's (/car1 gives car1/, the root none).",
        range: None,
        choices: &[],
        read_only: true,
        get: |s| ParamValue::String(s.standard.frame_prefix.clone()),
        set: Setter::Str(|s, v| {
            s.standard.frame_prefix = v.to_string();
            Ok(())
        }),
    },
    double!("front.b", Affects::PLANT, "Front absorber inertance b, kg (docs/model.md section 3 default 200).", phys::B, false, |s| s.params.front.b),
    double!("front.c", Affects::PLANT, "Front suspension damping cf, N s/m.", phys::C, true, |s| s.params.vehicle.front.c),
    double!("front.cb", Affects::PLANT, "Front absorber damping cb: IDES D^2-modulated, N s/m^3, range [0, 1e8]; INES linear, N s/m, range [0, 1e5].", CB_ANY, false, |s| s.params.front.cb),
    double!("front.k", Affects::PLANT, "Front suspension stiffness kf, N/m.", phys::K, true, |s| s.params.vehicle.front.k),
    double!("front.kb", Affects::PLANT, "Front absorber stiffness kb: IDES linear, N/m, range [0, 1e6]; INES cubic, N/m^3, range [0, 1e10].", KB_ANY, false, |s| s.params.front.kb),
    double!("front.kt", Affects::PLANT, "Front tire stiffness ktf, N/m.", phys::KT, true, |s| s.params.vehicle.front.kt),
    double!("front.mu", Affects::PLANT, "Front unsprung mass muf, kg.", phys::MU, true, |s| s.params.vehicle.front.mu),
    boolean!("lifecycle", Affects::NONE, "Run as a managed (lifecycle) node: start unconfigured, publish nothing until ~/change_state activates it (configure, activate, deactivate, cleanup, shutdown; lifecycle_msgs services ~/change_state, ~/get_state, ~/get_available_states, ~/get_available_transitions, ~/get_transition_graph, topic ~/transition_event).", true, |s| s.lifecycle),
    boolean!("publish.imu", Affects::NONE, "Publish sensor_msgs/Imu on ~/imu: an ideal IMU at the body's centre of mass (REP 145).", true, |s| s.standard.imu),
    boolean!("publish.joint_states", Affects::NONE, "Publish sensor_msgs/JointState on ~/joint_states: the suspension, absorber and tyre joints of the URDF.", true, |s| s.standard.joint_states),
    boolean!("publish.robot_description", Affects::NONE, "Publish the URDF of the half-car on robot_description (std_msgs/String, transient local), as robot_state_publisher does.", true, |s| s.standard.robot_description),
    boolean!("publish.tf", Affects::NONE, "Publish the tf tree: /tf (odom -> base_link, the wheels, absorber nodes and contact points) and /tf_static (base_link -> imu_link).", true, |s| s.standard.tf),
    double!("publish_rate_hz", Affects::PUBLISH, "Rate of metrics and state messages, Hz (at most rate_hz).", run_limits::PUBLISH_RATE_HZ, false, |s| s.publish_rate_hz),
    double!("rate_hz", Affects::STEP.with(Affects::PACE).with(Affects::WINDOW), "Integration rate of the fixed-step loop, Hz (step 1/rate_hz).", run_limits::RATE_HZ, false, |s| s.rate_hz),
    double!("real_time_factor", Affects::PACE, "In sim time: simulated seconds per wall second; 0 runs as fast as possible.", run_limits::REAL_TIME_FACTOR, false, |s| s.real_time_factor),
    double!("rear.b", Affects::PLANT, "Rear absorber inertance b, kg (docs/model.md section 3 default 200).", phys::B, false, |s| s.params.rear.b),
    double!("rear.c", Affects::PLANT, "Rear suspension damping cr, N s/m.", phys::C, true, |s| s.params.vehicle.rear.c),
    double!("rear.cb", Affects::PLANT, "Rear absorber damping cb: IDES D^2-modulated, N s/m^3, range [0, 1e8]; INES linear, N s/m, range [0, 1e5].", CB_ANY, false, |s| s.params.rear.cb),
    double!("rear.k", Affects::PLANT, "Rear suspension stiffness kr, N/m.", phys::K, true, |s| s.params.vehicle.rear.k),
    double!("rear.kb", Affects::PLANT, "Rear absorber stiffness kb: IDES linear, N/m, range [0, 1e6]; INES cubic, N/m^3, range [0, 1e10].", KB_ANY, false, |s| s.params.rear.kb),
    double!("rear.kt", Affects::PLANT, "Rear tire stiffness ktr, N/m.", phys::KT, true, |s| s.params.vehicle.rear.kt),
    double!("rear.mu", Affects::PLANT, "Rear unsprung mass mur, kg.", phys::MU, true, |s| s.params.vehicle.rear.mu),
    boolean!("record.enabled", Affects::NONE, "Record everything published and received to MCAP.", true, |s| s.record_enabled),
    ParamDef {
        name: "record.max_bytes",
        affects: Affects::NONE,
        ty: ParamType::Integer,
        description: "Split the recording into parts of about this size at most (a part passes it by less than a chunk), each a whole recording named <record.path stem>_NNNN.mcap; 0: one file. bytes, 0 or [1048576, 1099511627776].",
        range: Some(RECORD_MAX_BYTES_ANY),
        choices: &[],
        read_only: true,
        get: |s| ParamValue::Integer(s.record_max_bytes),
        set: Setter::Integer(|s, i| s.record_max_bytes = i),
    },
    double!("record.max_duration_s", Affects::NONE, "Split the recording into parts of at most this long (wall time), each a whole recording named <record.path stem>_NNNN.mcap; 0: one file. s, 0 or [1, 1e7].", RECORD_MAX_DURATION_S_ANY, true, |s| s.record_max_duration_s),
    ParamDef {
        name: "record.path",
        affects: Affects::NONE,
        ty: ParamType::String,
        description: "MCAP file to record to; empty: recordings/<namespace>_<node>_<UTC time>_<pid>.mcap. Never overwritten: a file that exists stops the node.",
        range: None,
        choices: &[],
        read_only: true,
        get: |s| ParamValue::String(s.record_path.clone()),
        set: Setter::Str(|s, v| {
            s.record_path = v.to_string();
            Ok(())
        }),
    },
    double!("rms_window_s", Affects::WINDOW, "Length of the sliding RMS window in metrics, s.", run_limits::RMS_WINDOW_S, false, |s| s.rms_window_s),
    double!("road.amplitude", Affects::ROAD, "Harmonic road amplitude A, m.", run_limits::AMPLITUDE, false, |s| s.road.amplitude),
    ParamDef {
        name: "road.file",
        affects: Affects::ROAD,
        ty: ParamType::String,
        description: "Road file replayed when road.source is file: a CSV (columns t [s], zf [m], optional zr [m]) or an MCAP recording of this node (its road channel).",
        range: None,
        choices: &[],
        read_only: false,
        get: |s| ParamValue::String(s.road.file.clone()),
        set: Setter::Str(|s, v| {
            s.road.file = v.to_string();
            Ok(())
        }),
    },
    double!("road.frequency", Affects::ROAD, "Harmonic road frequency, Hz.", run_limits::FREQUENCY, false, |s| s.road.frequency),
    double!("road.gq_n0", Affects::ROAD, "ISO 8608 roughness Gq(n0) at n0 = 0.1 1/m, m^3. Class geometric means (1e-6 m^3): A 16, B 64, C 256, D 1024, E 4096, F 16384, G 65536, H 262144. Default 64e-6 is the study's value, which it calls class C but is the class B mean.", road_limits::GQ_N0, false, |s| s.road.gq_n0),
    double!("road.max_age_s", Affects::NONE, "A road sample stamped more than this before the plant's time is refused (stale), s.", run_limits::MAX_AGE_S, false, |s| s.limits.max_age_s),
    double!("road.max_height", Affects::NONE, "Largest road height from equilibrium a road sample may carry, m; higher ones are refused.", run_limits::MAX_ROAD_HEIGHT, false, |s| s.limits.max_road_height),
    double!("road.max_lead_s", Affects::NONE, "A road sample stamped more than this after the plant's time is refused (future), s.", run_limits::MAX_LEAD_S, false, |s| s.limits.max_lead_s),
    double!("road.max_slope", Affects::NONE, "Largest road slope between consecutive road samples, |dz|/(speed dt); steeper ones are refused. A plausibility bound, not smoothness: a kerb is a step, and white-noise roads sampled finely are locally steep.", run_limits::MAX_ROAD_SLOPE, false, |s| s.limits.max_road_slope),
    double!("road.n_min", Affects::ROAD, "Lower cut-off spatial frequency n_min of the ISO 8608 shaping filter, 1/m.", road_limits::N_MIN, false, |s| s.road.n_min),
    ParamDef {
        name: "road.seed",
        affects: Affects::ROAD,
        ty: ParamType::Integer,
        description: "Seed of the random road; the same seed, speed and rate give the same road.",
        range: Some(run_limits::SEED),
        choices: &[],
        read_only: false,
        get: |s| ParamValue::Integer(s.road.seed),
        set: Setter::Integer(|s, v| s.road.seed = v),
    },
    ParamDef {
        name: "road.source",
        affects: Affects::ROAD,
        ty: ParamType::String,
        description: "Road source: iso8608 (generated random road), harmonic (A cos(2 pi f t)), topic (RoadProfile messages on the road topic) or file (replay road.file).",
        range: None,
        choices: &RoadSource::NAMES,
        read_only: false,
        get: |s| ParamValue::String(s.road.source.name().to_string()),
        set: Setter::Str(|s, v| {
            s.road.source = v.parse()?;
            Ok(())
        }),
    },
    boolean!("ros2_control", Affects::NONE, "Serve ros2_control's topic-based hardware interface (joint_state_topic_hardware_interface/JointStateTopicSystem): the joint states of ~/joint_states also on /robot_joint_states, and effort commands for front_suspension and rear_suspension taken from /robot_joint_commands as actuator forces (the limits, timeout and lockstep stamping of ~/actuator_force); the URDF gets the matching <ros2_control> block. Both topics are the interface's defaults and remappable.", true, |s| s.standard.ros2_control),
    boolean!("rt.lock_memory", Affects::NONE, "Lock every page of the node in memory (mlockall of present and future pages) so the loop never waits on a page fault; needs CAP_IPC_LOCK or a large enough RLIMIT_MEMLOCK. If the OS refuses, the node says so and runs unlocked.", true, |s| s.rt.lock_memory),
    ParamDef {
        name: "rt.priority",
        affects: Affects::NONE,
        ty: ParamType::Integer,
        description: "Real-time priority of the loop thread: 1-99 runs it SCHED_FIFO at that priority (needs CAP_SYS_NICE or RLIMIT_RTPRIO at least this); 0: the default scheduler. If the OS refuses, the node says so and runs at normal priority.",
        range: Some(run_limits::RT_PRIORITY),
        choices: &[],
        read_only: true,
        get: |s| ParamValue::Integer(s.rt.priority),
        set: Setter::Integer(|s, v| s.rt.priority = v),
    },
    double!("speed", Affects::ROAD, "Vehicle speed v, m/s: sets the rear-wheel delay (lf+lr)/v and the ISO road spectrum.", road_limits::SPEED, false, |s| s.speed),
    double!("status_period_s", Affects::NONE, "Period of the one-line status on stderr and /rosout, s (0: off).", run_limits::STATUS_PERIOD_S, false, |s| s.status_period_s),
    double!("stop_after_s", Affects::NONE, "Stop the node after this much simulated time, s (0: run until stopped).", run_limits::STOP_AFTER_S, true, |s| s.stop_after_s),
    ParamDef {
        name: "sync.inputs",
        affects: Affects::NONE,
        ty: ParamType::String,
        description: "What a lockstep period waits for, comma separated: actuator (an ActuatorForce stamped with the period's start) and/or road (a road sample stamped at or after it; needs road.source topic).",
        range: None,
        choices: &SyncInputs::NAMES,
        read_only: true,
        get: |s| ParamValue::String(s.sync.inputs.name().to_string()),
        set: Setter::Str(|s, v| {
            s.sync.inputs = v.parse()?;
            Ok(())
        }),
    },
    ParamDef {
        name: "sync.mode",
        affects: Affects::PACE,
        ty: ParamType::String,
        description: "free: paced on the wall clock or sim time, inputs applied when they arrive; lockstep: sim time in control periods of sync.period_s, each published as a State stamped with its start and integrated once the inputs of sync.inputs, stamped with that start, came (a controller in the loop; no message is dropped). Setting lockstep sets use_sim_time true. Formerly sync, a name now refused with this one as the hint.",
        range: None,
        choices: &SyncMode::NAMES,
        read_only: true,
        get: |s| ParamValue::String(s.sync.mode.name().to_string()),
        set: Setter::Str(|s, v| {
            s.sync.mode = v.parse()?;
            if s.sync.mode == SyncMode::Lockstep {
                s.sim_time = true;
            }
            Ok(())
        }),
    },
    double!("sync.period_s", Affects::PACE, "Control period in lockstep, s: a whole number of integration steps (1/rate_hz); also the period of ~/step.", sync_limits::PERIOD_S, true, |s| s.sync.period_s),
    double!("sync.timeout_s", Affects::NONE, "Wall time a lockstep period waits for its inputs before it says so (log, /diagnostics WARN) and sends its State again; it goes on waiting, s.", sync_limits::TIMEOUT_S, false, |s| s.sync.timeout_s),
    ParamDef {
        name: "tyre.contact",
        affects: Affects::PLANT,
        ty: ParamType::String,
        description: "Tyre contact: linear (the study's tyre, always in contact: it pulls on the wheel when the dynamic load exceeds the static one) or unilateral (a lifted wheel carries no load; docs/model.md section 2.8).",
        range: None,
        choices: &TyreContact::NAMES,
        read_only: false,
        get: |s| ParamValue::String(s.params.vehicle.tyre.name().to_string()),
        set: Setter::Str(|s, v| {
            s.params.vehicle.tyre = v.parse()?;
            Ok(())
        }),
    },
    boolean!("use_sim_time", Affects::PACE, "Run on simulated time and publish it on /clock (paced by real_time_factor) instead of following the wall clock: the plant is the graph's clock source, so the other nodes of a launch take use_sim_time true too. Declared as rclcpp declares it on every node; formerly sim_time, a name now refused with this one as the hint.", true, |s| s.sim_time),
    double!("vehicle.g", Affects::PLANT, "Gravity g, m/s^2 (static wheel loads: GA constraints, road-holding figures, the unilateral tyre).", phys::G, true, |s| s.params.vehicle.g),
    double!("vehicle.i_phi", Affects::PLANT, "Body pitch inertia I_phi, kg m^2.", phys::I_PHI, true, |s| s.params.vehicle.i_phi),
    double!("vehicle.lf", Affects::PLANT.with(Affects::ROAD), "Centre of mass to front axle lf, m.", phys::ARM, true, |s| s.params.vehicle.lf),
    double!("vehicle.lr", Affects::PLANT.with(Affects::ROAD), "Centre of mass to rear axle lr, m.", phys::ARM, true, |s| s.params.vehicle.lr),
    double!("vehicle.ms", Affects::PLANT, "Sprung (body) mass ms, kg.", phys::MS, true, |s| s.params.vehicle.ms),
];

