//! Full ROS type names (`pkg/msg/Type`) of every message the plant speaks: the one definition
//! the transport, the recorder's schemas and the readers use.

pub const TIME: &str = "builtin_interfaces/msg/Time";
pub const HEADER: &str = "std_msgs/msg/Header";
pub const METRICS: &str = "half_car_msgs/msg/Metrics";
pub const STATE: &str = "half_car_msgs/msg/State";
pub const ROAD_PROFILE: &str = "half_car_msgs/msg/RoadProfile";
pub const ACTUATOR_FORCE: &str = "half_car_msgs/msg/ActuatorForce";
pub const ROAD_INPUT: &str = "half_car_msgs/msg/RoadInput";
pub const RESET_EVENT: &str = "half_car_msgs/msg/ResetEvent";
pub const DIAGNOSTIC_ARRAY: &str = "diagnostic_msgs/msg/DiagnosticArray";
pub const DIAGNOSTIC_STATUS: &str = "diagnostic_msgs/msg/DiagnosticStatus";
pub const KEY_VALUE: &str = "diagnostic_msgs/msg/KeyValue";
pub const CLOCK: &str = "rosgraph_msgs/msg/Clock";
pub const PARAMETER_EVENT: &str = "rcl_interfaces/msg/ParameterEvent";
pub const PARAMETER: &str = "rcl_interfaces/msg/Parameter";
pub const PARAMETER_VALUE: &str = "rcl_interfaces/msg/ParameterValue";
pub const TF_MESSAGE: &str = "tf2_msgs/msg/TFMessage";
pub const TRANSFORM_STAMPED: &str = "geometry_msgs/msg/TransformStamped";
pub const TRANSFORM: &str = "geometry_msgs/msg/Transform";
pub const VECTOR3: &str = "geometry_msgs/msg/Vector3";
pub const QUATERNION: &str = "geometry_msgs/msg/Quaternion";
pub const IMU: &str = "sensor_msgs/msg/Imu";
pub const JOINT_STATE: &str = "sensor_msgs/msg/JointState";
pub const STRING: &str = "std_msgs/msg/String";

/// `pkg/msg/Type` as `(pkg, Type)`, the form DDS type names are built from.
pub fn split(full: &str) -> (&str, &str) {
    let (pkg, rest) = full.split_once('/').unwrap_or(("", full));
    (pkg, rest.rsplit('/').next().unwrap_or(rest))
}

#[cfg(test)]
mod tests {
    #[test]
    fn split_takes_package_and_type() {
        assert_eq!(super::split(super::METRICS), ("half_car_msgs", "Metrics"));
        assert_eq!(super::split(super::CLOCK), ("rosgraph_msgs", "Clock"));
    }
}
