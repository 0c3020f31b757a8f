//! ros2msg schemas for MCAP channels (rosbag2's convention): a type's .msg text followed, for
//! every dependency (depth first, once each), by a line of 80 `=`, `MSG: pkg/Type` and that
//! text. The standard texts are Jazzy's, written out here (or in `standard_msgs/`, as the
//! packages ship them) so that no ROS install is needed.

use crate::interface::definitions;

/// One message type: its full name (`pkg/msg/Type`), its own .msg text, and the types its
/// fields use (full names, in order of appearance).
pub struct MsgType {
    pub name: &'static str,
    pub text: &'static str,
    pub deps: &'static [&'static str],
}

pub use crate::interface::types::*;

const TIME_MSG: &str = "\
# This message communicates ROS Time defined here:
# https://design.ros2.org/articles/clock_and_time.html

# The seconds component, valid over all int32 values.
int32 sec

# The nanoseconds component, valid in the range [0, 1e9), to be added to the seconds component.
# e.g.
# The time -1.7 seconds is represented as {sec: -2, nanosec: 3e8}
# The time 1.7 seconds is represented as {sec: 1, nanosec: 7e8}
uint32 nanosec
";

const HEADER_MSG: &str = "\
# Standard metadata for higher-level stamped data types.
# This is generally used to communicate timestamped data
# in a particular coordinate frame.

# Two-integer timestamp that is expressed as seconds and nanoseconds.
builtin_interfaces/Time stamp

# Transform frame with which this data is associated.
string frame_id
";

const DIAGNOSTIC_ARRAY_MSG: &str = "\
# This message is used to send diagnostic information about the state of the robot.
std_msgs/Header header # for timestamp
DiagnosticStatus[] status # an array of components being reported on
";

const DIAGNOSTIC_STATUS_MSG: &str = "\
# This message holds the status of an individual component of the robot.

# Possible levels of operations.
byte OK=0
byte WARN=1
byte ERROR=2
byte STALE=3

# Level of operation enumerated above.
byte level
# A description of the test/component reporting.
string name
# A description of the status.
string message
# A hardware unique string.
string hardware_id
# An array of values associated with the status.
KeyValue[] values
";

const KEY_VALUE_MSG: &str = "\
# What to label this value when viewing.
string key
# A value to track over time.
string value
";

const CLOCK_MSG: &str = "\
# This message communicates the current time.
#
# For more information, see https://design.ros2.org/articles/clock_and_time.html.
builtin_interfaces/Time clock
";

const PARAMETER_EVENT_MSG: &str = "\
# This message contains a parameter event.
# Because the parameter event was an atomic update, a specific parameter name
# can only be in one of the three sets.

# The time stamp when this parameter event occurred.
builtin_interfaces/Time stamp

# Fully qualified ROS path to node.
string node

# New parameters that have been set for this node.
Parameter[] new_parameters

# Parameters that have been changed during this event.
Parameter[] changed_parameters

# Parameters that have been deleted during this event.
Parameter[] deleted_parameters
";

const PARAMETER_MSG: &str = "\
# This is the message to communicate a parameter. It is an open struct with an enum in
# the descriptor to select which value is active.

# The full name of the parameter.
string name

# The parameter's value which can be one of several types, see
# `ParameterValue.msg` and `ParameterType.msg`.
ParameterValue value
";

const PARAMETER_VALUE_MSG: &str = "\
# Used to determine which of the next *_value fields are set.
# ParameterType.PARAMETER_NOT_SET indicates that the parameter was not set
# (if gotten) or is uninitialized.
# Values are enumerated in `ParameterType.msg`.

# The type of this parameter, which corresponds to the appropriate field below.
uint8 type

# \"Variant\" style storage of the parameter value. Only the value corresponding
# the type field will have meaning.

# Boolean value, can be either true or false.
bool bool_value

# Integer value ranging from -9,223,372,036,854,775,808 to
# 9,223,372,036,854,775,807.
int64 integer_value

# A double precision floating point value following IEEE 754.
float64 double_value

# A textual value with no practical length limit.
string string_value

# An array of bytes, used for non-textual information.
byte[] byte_array_value

# An array of boolean values.
bool[] bool_array_value

# An array of 64-bit integer values.
int64[] integer_array_value

# An array of 64-bit floating point values.
float64[] double_array_value

# An array of string values.
string[] string_array_value
";

/// Every type the node records.
pub const TYPES: &[MsgType] = &[
    MsgType {
        name: TIME,
        text: TIME_MSG,
        deps: &[],
    },
    MsgType {
        name: HEADER,
        text: HEADER_MSG,
        deps: &[TIME],
    },
    MsgType {
        name: METRICS,
        text: definitions::METRICS,
        deps: &[HEADER],
    },
    MsgType {
        name: STATE,
        text: definitions::STATE,
        deps: &[HEADER],
    },
    MsgType {
        name: ROAD_PROFILE,
        text: definitions::ROAD_PROFILE,
        deps: &[HEADER],
    },
    MsgType {
        name: ACTUATOR_FORCE,
        text: definitions::ACTUATOR_FORCE,
        deps: &[HEADER],
    },
    MsgType {
        name: ROAD_INPUT,
        text: definitions::ROAD_INPUT,
        deps: &[HEADER],
    },
    MsgType {
        name: RESET_EVENT,
        text: crate::interface::control::definitions::RESET_EVENT,
        deps: &[HEADER],
    },
    MsgType {
        name: DIAGNOSTIC_ARRAY,
        text: DIAGNOSTIC_ARRAY_MSG,
        deps: &[HEADER, DIAGNOSTIC_STATUS],
    },
    MsgType {
        name: DIAGNOSTIC_STATUS,
        text: DIAGNOSTIC_STATUS_MSG,
        deps: &[KEY_VALUE],
    },
    MsgType {
        name: KEY_VALUE,
        text: KEY_VALUE_MSG,
        deps: &[],
    },
    MsgType {
        name: CLOCK,
        text: CLOCK_MSG,
        deps: &[TIME],
    },
    MsgType {
        name: PARAMETER_EVENT,
        text: PARAMETER_EVENT_MSG,
        deps: &[TIME, PARAMETER],
    },
    MsgType {
        name: PARAMETER,
        text: PARAMETER_MSG,
        deps: &[PARAMETER_VALUE],
    },
    MsgType {
        name: PARAMETER_VALUE,
        text: PARAMETER_VALUE_MSG,
        deps: &[],
    },
    MsgType {
        name: TF_MESSAGE,
        text: include_str!("standard_msgs/tf2_msgs/TFMessage.msg"),
        deps: &[TRANSFORM_STAMPED],
    },
    MsgType {
        name: TRANSFORM_STAMPED,
        text: include_str!("standard_msgs/geometry_msgs/TransformStamped.msg"),
        deps: &[HEADER, TRANSFORM],
    },
    MsgType {
        name: TRANSFORM,
        text: include_str!("standard_msgs/geometry_msgs/Transform.msg"),
        deps: &[VECTOR3, QUATERNION],
    },
    MsgType {
        name: VECTOR3,
        text: include_str!("standard_msgs/geometry_msgs/Vector3.msg"),
        deps: &[],
    },
    MsgType {
        name: QUATERNION,
        text: include_str!("standard_msgs/geometry_msgs/Quaternion.msg"),
        deps: &[],
    },
    MsgType {
        name: IMU,
        text: include_str!("standard_msgs/sensor_msgs/Imu.msg"),
        deps: &[HEADER, QUATERNION, VECTOR3],
    },
    MsgType {
        name: JOINT_STATE,
        text: include_str!("standard_msgs/sensor_msgs/JointState.msg"),
        deps: &[HEADER],
    },
    MsgType {
        name: STRING,
        text: include_str!("standard_msgs/std_msgs/String.msg"),
        deps: &[],
    },
];

pub fn find(name: &str) -> Option<&'static MsgType> {
    TYPES.iter().find(|t| t.name == name)
}

/// `pkg/msg/Type` -> `pkg/Type`, the form of `MSG:` lines.
fn short_name(full: &str) -> String {
    full.replacen("/msg/", "/", 1)
}

/// The ros2msg schema of `name` with all its dependencies, or an error naming the type.
/// A type with no message definition here.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("no message definition for '{name}': known are {}", TYPES.iter().map(|t| t.name).collect::<Vec<_>>().join(", "))]
pub struct UnknownType {
    pub name: String,
}

pub fn ros2msg_schema(name: &str) -> Result<String, UnknownType> {
    let root = find(name).ok_or_else(|| UnknownType { name: name.to_string() })?;
    let mut out = root.text.trim_end().to_string();
    out.push('\n');
    let mut seen = vec![root.name];
    fn visit(t: &MsgType, seen: &mut Vec<&'static str>, out: &mut String) {
        for &d in t.deps {
            if seen.contains(&d) {
                continue;
            }
            seen.push(d);
            let dep = find(d).expect("dependency listed in TYPES");
            out.push_str(&"=".repeat(80));
            out.push_str(&format!("\nMSG: {}\n", short_name(d)));
            out.push_str(dep.text.trim_end());
            out.push('\n');
            visit(dep, seen, out);
        }
    }
    visit(root, &mut seen, &mut out);
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Field types of a .msg text that are messages (not primitives), as full names.
    fn message_field_types(pkg: &str, text: &str) -> Vec<String> {
        const PRIMITIVES: &[&str] = &[
            "bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16", "uint16",
            "int32", "uint32", "int64", "uint64", "string", "wstring",
        ];
        let mut out = Vec::new();
        for line in text.lines() {
            let line = line.split('#').next().unwrap_or("").trim();
            let Some(ty) = line.split_whitespace().next() else {
                continue;
            };
            let base = ty.split('[').next().unwrap_or(ty);
            let base = base.split("<=").next().unwrap_or(base);
            if PRIMITIVES.contains(&base) {
                continue;
            }
            let full = match base.split_once('/') {
                Some((p, t)) => format!("{p}/msg/{t}"),
                None => format!("{pkg}/msg/{base}"),
            };
            if !out.contains(&full) {
                out.push(full);
            }
        }
        out
    }

    #[test]
    fn declared_dependencies_match_the_field_types() {
        for t in TYPES {
            let pkg = t.name.split('/').next().unwrap();
            let found = message_field_types(pkg, t.text);
            let declared: Vec<String> = t.deps.iter().map(|s| s.to_string()).collect();
            assert_eq!(found, declared, "dependencies of {}", t.name);
        }
    }

    #[test]
    fn schema_lists_each_dependency_once_depth_first() {
        let s = ros2msg_schema(DIAGNOSTIC_ARRAY).unwrap();
        let msg_lines: Vec<&str> = s.lines().filter(|l| l.starts_with("MSG: ")).collect();
        assert_eq!(
            msg_lines,
            [
                "MSG: std_msgs/Header",
                "MSG: builtin_interfaces/Time",
                "MSG: diagnostic_msgs/DiagnosticStatus",
                "MSG: diagnostic_msgs/KeyValue"
            ]
        );
        let sep = "=".repeat(80);
        assert_eq!(s.lines().filter(|l| *l == sep).count(), 4);
        let p = ros2msg_schema(PARAMETER_EVENT).unwrap();
        assert!(p.contains("MSG: rcl_interfaces/ParameterValue\n"));
        assert!(ros2msg_schema("foo/msg/Bar")
            .unwrap_err()
            .to_string()
            .contains("foo/msg/Bar"));
    }
}
