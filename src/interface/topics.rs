//! The plant's topics: names, types and offered QoS, defined once for the transport (which
//! creates publishers and subscriptions from them) and the recorder (which makes channels).

use super::types;
use std::sync::Arc;

/// QoS a topic is offered with (the parts that differ between topics).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Qos {
    pub reliable: bool,
    pub transient_local: bool,
    pub depth: u32,
}

impl Qos {
    /// rclcpp's default: reliable, volatile, keep last 10.
    pub const DEFAULT: Qos = Qos { reliable: true, transient_local: false, depth: 10 };
    /// Sensor-style streams: best effort, volatile, keep last 5.
    pub const SENSOR: Qos = Qos { reliable: false, transient_local: false, depth: 5 };
    /// Latched topics: reliable, transient local, keep last 1.
    pub const LATCHED: Qos = Qos { reliable: true, transient_local: true, depth: 1 };
    /// `/tf` as tf2_ros's broadcaster offers it: reliable, volatile, keep last 100.
    pub const TF: Qos = Qos { reliable: true, transient_local: false, depth: 100 };
    /// `/parameter_events` as rclcpp offers it: reliable, volatile, keep last 1000.
    pub const PARAMETER_EVENTS: Qos = Qos { reliable: true, transient_local: false, depth: 1000 };
}

/// Which way a topic goes, seen from the plant.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Direction {
    Published,
    Subscribed,
}

/// One topic of the plant, resolved.
#[derive(Clone, Debug, PartialEq)]
pub struct TopicSpec {
    pub name: Arc<str>,
    pub type_name: &'static str,
    pub qos: Qos,
    pub direction: Direction,
}

/// The plant's topic names after resolution and remapping (shared with every tapped message:
/// no allocation per message).
#[derive(Clone, Debug, PartialEq)]
pub struct TopicNames {
    pub metrics: Arc<str>,
    pub state: Arc<str>,
    pub road: Arc<str>,
    pub actuator_force: Arc<str>,
    pub diagnostics: Arc<str>,
    pub clock: Arc<str>,
    pub parameter_events: Arc<str>,
    /// The road the plant was driven by, every step (recorded only, not published).
    pub road_input: Arc<str>,
    /// Where the run starts again at t = 0 (`~/reset`; recorded only, not published).
    pub reset_event: Arc<str>,
    /// The standard interfaces (`interface::standard`).
    pub tf: Arc<str>,
    pub tf_static: Arc<str>,
    pub imu: Arc<str>,
    pub joint_states: Arc<str>,
    pub robot_description: Arc<str>,
    /// ros2_control's topic-based hardware interface (`ros2_control`): its state topic (the
    /// `~/joint_states` message) and its command topic (effort per suspension joint). Not
    /// recorded apart: a command is recorded as the `~/actuator_force` it became.
    pub robot_joint_states: Arc<str>,
    pub robot_joint_commands: Arc<str>,
}

impl TopicNames {
    /// The plant's topic names before resolution, as `resolve` receives them.
    pub const UNRESOLVED: [&'static str; 15] = [
        "~/metrics", "~/state", "~/road", "~/actuator_force", "/diagnostics", "/clock", "~/road_input", "~/reset_event",
        "/tf", "/tf_static", "~/imu", "~/joint_states", "robot_description", "/robot_joint_states", "/robot_joint_commands",
    ];

    /// The names as the plant writes them (`~/metrics` is the node's own, `/diagnostics`,
    /// `/clock` and `/tf` are global, `robot_description` is the namespace's, as
    /// robot_state_publisher has it), each passed through `resolve` (the ROS name resolution
    /// and remap rules, or any other naming). `/parameter_events` is never remapped.
    pub fn resolve(resolve: impl Fn(&str) -> String) -> TopicNames {
        TopicNames {
            metrics: resolve(Self::UNRESOLVED[0]).into(),
            state: resolve(Self::UNRESOLVED[1]).into(),
            road: resolve(Self::UNRESOLVED[2]).into(),
            actuator_force: resolve(Self::UNRESOLVED[3]).into(),
            diagnostics: resolve(Self::UNRESOLVED[4]).into(),
            clock: resolve(Self::UNRESOLVED[5]).into(),
            parameter_events: "/parameter_events".into(),
            road_input: resolve(Self::UNRESOLVED[6]).into(),
            reset_event: resolve(Self::UNRESOLVED[7]).into(),
            tf: resolve(Self::UNRESOLVED[8]).into(),
            tf_static: resolve(Self::UNRESOLVED[9]).into(),
            imu: resolve(Self::UNRESOLVED[10]).into(),
            joint_states: resolve(Self::UNRESOLVED[11]).into(),
            robot_description: resolve(Self::UNRESOLVED[12]).into(),
            robot_joint_states: resolve(Self::UNRESOLVED[13]).into(),
            robot_joint_commands: resolve(Self::UNRESOLVED[14]).into(),
        }
    }


    /// Two of the node's topics remapped onto one name (with `ros2_control` false its two
    /// topics do not count): the unresolved names and the one they share. A remap such as
    /// `/robot_joint_states:=/robot_joint_commands` would feed the plant its own joint states
    /// as commands, and two types on one name break every reader of it.
    pub fn collision(&self, ros2_control: bool) -> Option<(&'static str, &'static str, Arc<str>)> {
        let all = [
            &self.metrics, &self.state, &self.road, &self.actuator_force, &self.diagnostics, &self.clock, &self.road_input,
            &self.reset_event, &self.tf, &self.tf_static, &self.imu, &self.joint_states, &self.robot_description,
            &self.robot_joint_states, &self.robot_joint_commands,
        ];
        let n = if ros2_control { all.len() } else { all.len() - 2 };
        for i in 0..n {
            for j in i + 1..n {
                if all[i] == all[j] {
                    return Some((Self::UNRESOLVED[i], Self::UNRESOLVED[j], Arc::clone(all[i])));
                }
            }
        }
        None
    }

    /// Every topic with its type, QoS and direction, in a fixed order.
    pub fn specs(&self) -> Vec<TopicSpec> {
        use Direction::*;
        let spec = |name: &Arc<str>, type_name, qos, direction| TopicSpec { name: Arc::clone(name), type_name, qos, direction };
        vec![
            spec(&self.metrics, types::METRICS, Qos::DEFAULT, Published),
            spec(&self.state, types::STATE, Qos::DEFAULT, Published),
            spec(&self.road, types::ROAD_PROFILE, Qos::DEFAULT, Subscribed),
            spec(&self.actuator_force, types::ACTUATOR_FORCE, Qos::DEFAULT, Subscribed),
            spec(&self.diagnostics, types::DIAGNOSTIC_ARRAY, Qos::DEFAULT, Published),
            spec(&self.clock, types::CLOCK, Qos::DEFAULT, Published),
            spec(&self.parameter_events, types::PARAMETER_EVENT, Qos::PARAMETER_EVENTS, Published),
            spec(&self.road_input, types::ROAD_INPUT, Qos::DEFAULT, Published),
            spec(&self.reset_event, types::RESET_EVENT, Qos::DEFAULT, Published),
            spec(&self.tf, types::TF_MESSAGE, Qos::TF, Published),
            spec(&self.tf_static, types::TF_MESSAGE, Qos::LATCHED, Published),
            spec(&self.imu, types::IMU, Qos::DEFAULT, Published),
            spec(&self.joint_states, types::JOINT_STATE, Qos::DEFAULT, Published),
            spec(&self.robot_description, types::STRING, Qos::LATCHED, Published),
        ]
    }
}
