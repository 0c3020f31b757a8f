//! Parameters as `rcl_interfaces` messages: what `/parameter_events` carries. The node publishes
//! these events; the recorder writes them; the analysis reads the run's parameters back.

use crate::config::{ParamValue, PlantSettings, PARAMS};
use crate::interface::Time;
pub use ros2_interfaces_jazzy_serde::rcl_interfaces::msg::{
    Parameter, ParameterEvent, ParameterValue,
};

// rcl_interfaces/msg/ParameterType constants.
pub const PARAMETER_NOT_SET: u8 = 0;
pub const PARAMETER_BOOL: u8 = 1;
pub const PARAMETER_INTEGER: u8 = 2;
pub const PARAMETER_DOUBLE: u8 = 3;
pub const PARAMETER_STRING: u8 = 4;

pub fn to_ros(name: &str, value: &ParamValue) -> Parameter {
    let mut v = ParameterValue::default();
    match value {
        ParamValue::Bool(b) => {
            v.type_ = PARAMETER_BOOL;
            v.bool_value = *b;
        }
        ParamValue::Integer(i) => {
            v.type_ = PARAMETER_INTEGER;
            v.integer_value = *i;
        }
        ParamValue::Double(d) => {
            v.type_ = PARAMETER_DOUBLE;
            v.double_value = *d;
        }
        ParamValue::String(s) => {
            v.type_ = PARAMETER_STRING;
            v.string_value = s.clone();
        }
    }
    Parameter {
        name: name.to_string(),
        value: v,
    }
}

/// The value of a ROS parameter, or an error for types this plant has none of.
pub fn from_ros(p: &Parameter) -> Result<ParamValue, String> {
    let v = &p.value;
    Ok(match v.type_ {
        PARAMETER_BOOL => ParamValue::Bool(v.bool_value),
        PARAMETER_INTEGER => ParamValue::Integer(v.integer_value),
        PARAMETER_DOUBLE => ParamValue::Double(v.double_value),
        PARAMETER_STRING => ParamValue::String(v.string_value.clone()),
        t => return Err(format!("parameter '{}' has type {t}, which no half_car parameter has (allowed: bool 1, integer 2, double 3, string 4)", p.name)),
    })
}

/// Every parameter of `settings` as `new_parameters`: the event a node emits when it declares
/// its parameters at start.
pub fn declared_event(stamp: Time, node: &str, settings: &PlantSettings) -> ParameterEvent {
    ParameterEvent {
        stamp,
        node: node.to_string(),
        new_parameters: PARAMS
            .iter()
            .map(|p| to_ros(p.name, &(p.get)(settings)))
            .collect(),
        ..Default::default()
    }
}

/// An accepted batch of changes as `changed_parameters`.
pub fn changed_event(stamp: Time, node: &str, changes: &[(String, ParamValue)]) -> ParameterEvent {
    ParameterEvent {
        stamp,
        node: node.to_string(),
        changed_parameters: changes.iter().map(|(n, v)| to_ros(n, v)).collect(),
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn values_round_trip() {
        for v in [
            ParamValue::Bool(true),
            ParamValue::Integer(-7),
            ParamValue::Double(0.125),
            ParamValue::String("ides".into()),
        ] {
            assert_eq!(from_ros(&to_ros("x", &v)).unwrap(), v);
        }
        let mut p = to_ros("x", &ParamValue::Bool(true));
        p.value.type_ = 9;
        assert!(from_ros(&p).unwrap_err().contains("'x'"));
    }
}
