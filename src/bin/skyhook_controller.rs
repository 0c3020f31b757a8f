//! `skyhook_controller`: a small example controller for the closed loop. Subscribes the plant's
//! `state`, publishes `actuator_force` = -c_sky x (absolute vertical velocity of the body corner
//! above each axle), clamped to +-max_force: the classic sky-hook damper.
//!
//! Usage: skyhook_controller [--ros-args -p c_sky:=2000.0 -p max_force:=3000.0
//!        -r /half_car/state:=/car1/half_car/state ...]; see HELP.

use anyhow::{anyhow, bail, Result};
use half_car::config::{table, ParamValue, PlantSettings};
use half_car::interface::{types, ActuatorForce, Header, State};
use half_car::physics::{HalfCar, Ix, N_STATES};
use half_car::ros::graph::GraphWatcher;
use half_car::ros::{args, node};
use ros2_client::dds::rustdds::mio1::{Events, Interest, Poll, Token};
use std::sync::atomic::Ordering;
use std::time::Duration;

fn main() {
    let argv: Vec<String> = std::env::args().skip(1).collect();
    if let Err(e) = run(&argv) {
        eprintln!("skyhook_controller: error: {e:#}");
        std::process::exit(2);
    }
}

fn run(argv: &[String]) -> Result<()> {
    if argv.iter().take_while(|a| *a != "--ros-args").any(|a| a == "-h" || a == "--help") {
        println!("{HELP}");
        return Ok(());
    }
    if argv.iter().take_while(|a| *a != "--ros-args").any(|a| a == "-V" || a == "--version") {
        println!("skyhook_controller {}", env!("CARGO_PKG_VERSION"));
        return Ok(());
    }
    let declared = |n: &str| matches!(n, "c_sky" | "max_force" | "use_sim_time") || n.starts_with("vehicle.");
    let a = args::parse(argv, "skyhook_controller", declared)?;
    if let Some(extra) = a.other.first() {
        bail!("unexpected argument '{extra}': parameters and remaps go after --ros-args (see --help)");
    }
    // The logger name as rclcpp forms it: `car1.skyhook_controller` for /car1/skyhook_controller.
    let logger = a.fully_qualified_name().trim_start_matches('/').replace('/', ".");
    for line in &a.ignored {
        eprintln!("[INFO] [{logger}]: {line}");
    }
    for line in &a.warnings {
        eprintln!("[WARN] [{logger}]: {line}");
    }
    let (mut c_sky, mut max_force) = (2000.0, 3000.0);
    // Vehicle geometry as the plant has it (vehicle.* parameters may be given here too).
    let mut plant_params: Vec<(String, ParamValue)> = Vec::new();
    for (n, v) in &a.params {
        // Its stamps are the plant's (each command answers a State), so it keeps time with the
        // plant on either clock: use_sim_time is taken (launch files give it to every node).
        if n == "use_sim_time" {
            if !matches!(v, ParamValue::Bool(_)) {
                bail!("parameter 'use_sim_time' is a bool, got {v}");
            }
            continue;
        }
        let x = match v {
            ParamValue::Double(x) => *x,
            // As the plant (and rclcpp): a double parameter takes a double.
            ParamValue::Integer(i) => bail!("parameter '{n}' is a double, got an integer ({i}): write {i}.0"),
            _ => bail!("parameter '{n}' is a double, got {v}"),
        };
        match n.as_str() {
            "c_sky" if x.is_finite() && x >= 0.0 => c_sky = x,
            "max_force" if x.is_finite() && x > 0.0 => max_force = x,
            "c_sky" | "max_force" => bail!("{n} = {x} is not allowed: c_sky >= 0, max_force > 0 (finite)"),
            _ if n.starts_with("vehicle.") => plant_params.push((n.clone(), v.clone())),
            _ => bail!("unknown parameter '{n}': allowed are c_sky [N s/m], max_force [N], use_sim_time, vehicle.lf, vehicle.lr [m]"),
        }
    }
    let settings = table::apply(&PlantSettings::default(), &plant_params, table::Typing::Strict, false).map_err(|e| anyhow!("{e}"))?;
    let plant = HalfCar::new(settings.params);

    let stop = node::stop_on_signals()?;
    let (context, mut ros_node) = node::create_node(&a)?;
    // Relative names: in a namespace (-r __ns:=/car1, a launch file's namespace) it finds the
    // plant of that namespace, /car1/half_car/state.
    let state_name = a.resolve("half_car/state");
    let force_name = a.resolve("half_car/actuator_force");
    let t_state = node::topic(&ros_node, &state_name, types::STATE)?;
    let t_force = node::topic(&ros_node, &force_name, types::ACTUATOR_FORCE)?;
    let mut sub = ros_node.create_subscription::<State>(&t_state, None).map_err(|e| anyhow!("{e:?}"))?;
    let publisher = ros_node.create_publisher::<ActuatorForce>(&t_force, None).map_err(|e| anyhow!("{e:?}"))?;
    let graph = GraphWatcher::start(&context, &mut ros_node, |w| eprintln!("[WARN] {w}"))?;
    eprintln!("[INFO] [{logger}]: c_sky {c_sky} N s/m, max {max_force} N: {state_name} -> {force_name}");

    let mut poll = Poll::new()?;
    poll.registry().register(&mut sub, Token(0), Interest::READABLE)?;
    let mut events = Events::with_capacity(8);
    let mut sent = 0u64;
    while !stop.load(Ordering::Relaxed) {
        let _ = poll.poll(&mut events, Some(Duration::from_millis(100)));
        while let Ok(Some((s, _))) = sub.take() {
            let mut x = [0.0; N_STATES];
            x[Ix::ZS] = s.body_z;
            x[Ix::PHI] = s.body_pitch;
            x[Ix::VZS] = s.body_vz;
            x[Ix::VPHI] = s.body_pitch_rate;
            // Corner kinematics from the model (one copy of the geometry).
            let force = |i: usize| (-c_sky * plant.corner(&x, i).1).clamp(-max_force, max_force);
            let cmd = ActuatorForce { header: Header { stamp: s.header.stamp.clone(), frame_id: s.header.frame_id.clone() }, front: force(0), rear: force(1) };
            if publisher.publish(cmd).is_ok() {
                sent += 1;
            }
        }
    }
    eprintln!("[INFO] [{logger}]: stopping after {sent} commands");
    drop(publisher);
    drop(sub);
    node::leave_graph(context, ros_node, graph);
    Ok(())
}

const HELP: &str = "skyhook_controller: example sky-hook controller for half_car_node's closed loop

Usage: skyhook_controller [--ros-args ARGS...]

Subscribes the plant's State and answers each with an ActuatorForce stamped as that State:
-c_sky times the absolute vertical velocity of the body above each axle, clamped to +-max_force.

ROS arguments (as rclcpp takes them):
  -p c_sky:=2000.0        sky-hook gain, N s/m (>= 0; default 2000.0)
  -p max_force:=3000.0    force limit per axle, N (> 0; default 3000.0)
  -p vehicle.lf:=1.2 ...  the plant's geometry, if it is not the default vehicle
  -p use_sim_time:=true   accepted (launch files pass it): commands carry the State's stamps
  --params-file FILE      ROS 2 parameter YAML (its /** section may hold other nodes' names)
  --log-level LEVEL       accepted (launch files pass it) and ignored
  -r __ns:=/NS  -r __node:=NAME
Topics: half_car/state in, half_car/actuator_force out, relative to the namespace (at the root
/half_car/state and /half_car/actuator_force); remap them as resolved names, e.g.
  -r /half_car/state:=/car1/plant/state -r /half_car/actuator_force:=/car1/plant/actuator_force
Environment: ROS_DOMAIN_ID (default 0).";
