//! `half_car_node`: the half-car plant as a ROS 2 node. See docs/ros_node.md.
//! Usage: half_car_node [--ros-args -p name:=value --params-file F.yaml -r __ns:=/car1 ...]

use half_car::ros::{args, node};

fn main() {
    if let Some(e) = half_car::heap::reexec_without_thread_cache() {
        eprintln!("half_car_node: warning: cannot restart with {} ({e}): running with glibc's thread caches", half_car::heap::NO_THREAD_CACHE);
    }
    let argv: Vec<String> = std::env::args().skip(1).collect();
    if argv.iter().take_while(|a| *a != "--ros-args").any(|a| a == "-h" || a == "--help") {
        println!("{}", HELP);
        return;
    }
    if argv.iter().take_while(|a| *a != "--ros-args").any(|a| a == "-V" || a == "--version") {
        println!("half_car_node {}", env!("CARGO_PKG_VERSION"));
        return;
    }
    if argv.first().map(String::as_str) == Some("--params-table") {
        print!("{}", half_car::interface::parameters::markdown_table());
        return;
    }
    let result = args::parse(&argv, "half_car", node::declares).map_err(anyhow::Error::from).and_then(|a| {
        if let Some(extra) = a.other.first() {
            anyhow::bail!("unexpected argument '{extra}': node options go after --ros-args (see --help)");
        }
        Ok(node::run(&a, node::NodeExtras::default())?)
    });
    match result {
        Ok(summary) => {
            eprintln!("half_car_node: {}", summary.describe());
            eprintln!("half_car_node summary: {}", serde_json::to_string(&summary).unwrap_or_default());
            if let Some(e) = &summary.error {
                // The recording is closed by now (the node finished it before returning).
                eprintln!("half_car_node: error: {e}");
                std::process::exit(1);
            }
        }
        Err(e) => {
            eprintln!("half_car_node: error: {e:#}");
            std::process::exit(2);
        }
    }
}

const HELP: &str = "half_car_node: half-car suspension plant (IDES/INES energy sinks) as a ROS 2 node

Usage: half_car_node [--ros-args ARGS...]
       half_car_node --help | --version | --params-table

ROS arguments (as rclcpp takes them):
  -p NAME:=VALUE          set a parameter (e.g. -p absorber:=ines -p front.b:=150.0; a double
                          needs its decimal point: 150 is an integer)
  --params-file FILE      ROS 2 parameter YAML (e.g. params/ides.yaml; relative to the working
                          folder). Names of a /** section the node does not declare are
                          ignored with an info line, as rclcpp does; a named section refuses them
  -r __ns:=/NS            namespace;  -r __node:=NAME  node name (default half_car)
  --log-level LEVEL       accepted (launch files pass it) and ignored: the node logs info and up
  -r 'FROM:=TO'           remap a topic (e.g. -r '~/road:=/road': quote it, or the shell
                          expands ~ into your home folder and the rule matches nothing)
Environment: ROS_DOMAIN_ID (default 0).
Topics: ~/metrics, ~/state, ~/imu, ~/joint_states, /tf, /tf_static, robot_description, /diagnostics,
/clock (sim time) published; ~/road, ~/actuator_force subscribed; with ros2_control true,
/robot_joint_states published and /robot_joint_commands subscribed (docs/ros_node.md).
half_car_node --params-table prints the parameter table (markdown) of docs/ros_node.md.
On exit a one-line JSON summary of the loop timing is printed to stderr.";
