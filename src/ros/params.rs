//! The node's parameters, served by our own code (ros2-client's built-in services have no
//! descriptors, ROS-NOTES 4): the six rcl_interfaces services and `/parameter_events`, backed
//! by `config::PARAMS` and validated by `config::table::apply` (the model's own checks).

use crate::config::table::{self, Typing};
use crate::config::{ParamType, ParamValue, PlantSettings, PARAMS};
use ros2_interfaces_jazzy_serde::rcl_interfaces::msg::{
    FloatingPointRange, IntegerRange, ListParametersResult, Parameter, ParameterDescriptor, ParameterEvent,
    ParameterType, ParameterValue as RosValue, SetParametersResult,
};

/// A parameter value as rcl_interfaces carries it.
pub fn to_ros(v: &ParamValue) -> RosValue {
    let mut r = RosValue::default();
    match v {
        ParamValue::Bool(b) => {
            r.type_ = ParameterType::PARAMETER_BOOL;
            r.bool_value = *b;
        }
        ParamValue::Integer(i) => {
            r.type_ = ParameterType::PARAMETER_INTEGER;
            r.integer_value = *i;
        }
        ParamValue::Double(d) => {
            r.type_ = ParameterType::PARAMETER_DOUBLE;
            r.double_value = *d;
        }
        ParamValue::String(s) => {
            r.type_ = ParameterType::PARAMETER_STRING;
            r.string_value = s.clone();
        }
    }
    r
}

/// An rcl_interfaces value as ours; arrays and "not set" are not parameters of this node.
pub fn from_ros(name: &str, v: &RosValue) -> Result<ParamValue, String> {
    Ok(match v.type_ {
        ParameterType::PARAMETER_BOOL => ParamValue::Bool(v.bool_value),
        ParameterType::PARAMETER_INTEGER => ParamValue::Integer(v.integer_value),
        ParameterType::PARAMETER_DOUBLE => ParamValue::Double(v.double_value),
        ParameterType::PARAMETER_STRING => ParamValue::String(v.string_value.clone()),
        ParameterType::PARAMETER_NOT_SET => {
            return Err(format!("parameter '{name}' cannot be undeclared: every parameter of this node is fixed"))
        }
        t => return Err(format!("parameter '{name}': array values (type {t}) are not supported; use bool, integer, double or string")),
    })
}

fn type_code(t: ParamType) -> u8 {
    match t {
        ParamType::Bool => ParameterType::PARAMETER_BOOL,
        ParamType::Integer => ParameterType::PARAMETER_INTEGER,
        ParamType::Double => ParameterType::PARAMETER_DOUBLE,
        ParamType::String => ParameterType::PARAMETER_STRING,
    }
}

/// The descriptor `ros2 param describe` shows: type, description, range, choices, read-only.
pub fn describe(name: &str) -> ParameterDescriptor {
    let Some(def) = table::find(name) else {
        return ParameterDescriptor { name: name.to_string(), ..Default::default() };
    };
    let mut d = ParameterDescriptor {
        name: name.to_string(),
        type_: type_code(def.ty),
        description: def.long_description(),
        read_only: def.read_only,
        ..Default::default()
    };
    if !def.choices.is_empty() {
        d.additional_constraints = format!("one of: {}", def.choices.join(", "));
    }
    if let Some(r) = def.range {
        match def.ty {
            ParamType::Double => {
                d.floating_point_range = vec![FloatingPointRange { from_value: r.min, to_value: r.max, step: 0.0 }]
            }
            ParamType::Integer => {
                d.integer_range = vec![IntegerRange { from_value: r.min as i64, to_value: r.max as i64, step: 1 }]
            }
            _ => {}
        }
        if !r.unit.is_empty() {
            let unit = format!("unit: {}", r.unit);
            d.additional_constraints =
                if d.additional_constraints.is_empty() { unit } else { format!("{}; {unit}", d.additional_constraints) };
        }
    }
    d
}

/// Value of `name`, or a "not set" value for an unknown name (as rclcpp answers).
pub fn get(settings: &PlantSettings, name: &str) -> RosValue {
    table::find(name).map(|d| to_ros(&(d.get)(settings))).unwrap_or_default()
}

pub fn get_type(name: &str) -> u8 {
    table::find(name).map(|d| type_code(d.ty)).unwrap_or(ParameterType::PARAMETER_NOT_SET)
}

/// `list_parameters` with rclcpp's prefix and depth rules (depth 0: recursive; depth n: names
/// with fewer than n dots below the prefix).
pub fn list(prefixes: &[String], depth: u64) -> ListParametersResult {
    let mut names = Vec::new();
    let mut found_prefixes: Vec<String> = Vec::new();
    for p in PARAMS {
        let n = p.name;
        let below = |prefix: &str| -> Option<usize> {
            if prefix.is_empty() {
                Some(n.matches('.').count())
            } else if n == prefix {
                Some(0)
            } else {
                n.strip_prefix(prefix).and_then(|r| r.strip_prefix('.')).map(|r| r.matches('.').count())
            }
        };
        let dots = if prefixes.is_empty() { below("") } else { prefixes.iter().filter_map(|pr| below(pr)).min() };
        let Some(dots) = dots else { continue };
        if depth != 0 && dots as u64 >= depth {
            continue;
        }
        names.push(n.to_string());
        if let Some((pre, _)) = n.rsplit_once('.') {
            if !found_prefixes.iter().any(|x| x == pre) {
                found_prefixes.push(pre.to_string());
            }
        }
    }
    ListParametersResult { names, prefixes: found_prefixes }
}

/// Apply one batch atomically: the new settings, or the reason nothing changed.
pub fn set_atomically(current: &PlantSettings, params: &[Parameter]) -> Result<PlantSettings, String> {
    let mut changes = Vec::with_capacity(params.len());
    for p in params {
        changes.push((p.name.clone(), from_ros(&p.name, &p.value)?));
    }
    table::apply(current, &changes, Typing::Strict, true).map_err(|e| e.to_string())
}

/// `set_parameters` (not atomic): each parameter on its own, in order; one result each.
pub fn set_each(current: &PlantSettings, params: &[Parameter]) -> (PlantSettings, Vec<SetParametersResult>) {
    let mut s = current.clone();
    let mut results = Vec::with_capacity(params.len());
    for p in params {
        match set_atomically(&s, std::slice::from_ref(p)) {
            Ok(next) => {
                s = next;
                results.push(SetParametersResult { successful: true, reason: String::new() });
            }
            Err(reason) => results.push(SetParametersResult { successful: false, reason }),
        }
    }
    (s, results)
}

/// Every parameter whose value differs between `old` and `new` (including those a change
/// implied, e.g. kb/cb reset by switching `absorber`), as `/parameter_events` reports them.
pub fn changed(old: &PlantSettings, new: &PlantSettings) -> Vec<Parameter> {
    PARAMS
        .iter()
        .filter_map(|d| {
            let v = (d.get)(new);
            ((d.get)(old) != v).then(|| Parameter { name: d.name.to_string(), value: to_ros(&v) })
        })
        .collect()
}

/// All parameters, as declared at start (`new_parameters` of the first event).
pub fn all(settings: &PlantSettings) -> Vec<Parameter> {
    PARAMS.iter().map(|d| Parameter { name: d.name.to_string(), value: to_ros(&(d.get)(settings)) }).collect()
}

pub fn event(node_fqn: &str, stamp: crate::interface::Time, new: Vec<Parameter>, changed: Vec<Parameter>) -> ParameterEvent {
    ParameterEvent {
        stamp: ros2_interfaces_jazzy_serde::builtin_interfaces::msg::Time { sec: stamp.sec, nanosec: stamp.nanosec },
        node: node_fqn.to_string(),
        new_parameters: new,
        changed_parameters: changed,
        deleted_parameters: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn p(name: &str, v: ParamValue) -> Parameter {
        Parameter { name: name.into(), value: to_ros(&v) }
    }

    #[test]
    fn describe_carries_table_range_and_description() {
        for def in PARAMS {
            let d = describe(def.name);
            assert_eq!(d.type_, type_code(def.ty), "{}", def.name);
            assert!(d.description.starts_with(def.description), "{}", def.name);
            assert_eq!(d.read_only, def.read_only, "{}", def.name);
            if let (ParamType::Double, Some(r)) = (def.ty, def.range) {
                assert_eq!(d.floating_point_range[0].from_value, r.min, "{}", def.name);
                assert_eq!(d.floating_point_range[0].to_value, r.max, "{}", def.name);
            }
        }
        assert!(describe("absorber").additional_constraints.contains("ides"));
        assert_eq!(describe("nope").type_, ParameterType::PARAMETER_NOT_SET);
    }

    #[test]
    fn sets_are_atomic_and_reasons_name_the_problem() {
        let s = PlantSettings::default();
        let ok = set_atomically(&s, &[p("front.b", ParamValue::Double(150.0)), p("speed", ParamValue::Double(20.0))]).unwrap();
        assert_eq!((ok.params.front.b, ok.speed), (150.0, 20.0));
        for (batch, needle) in [
            (vec![p("front.b", ParamValue::Double(150.0)), p("front.b", ParamValue::Double(-1.0))], "front.b"),
            (vec![p("front.b", ParamValue::Double(f64::NAN))], "finite"),
            (vec![p("front.b", ParamValue::Integer(150))], "double"),
            (vec![p("nope", ParamValue::Double(1.0))], "unknown parameter 'nope'"),
            (vec![p("vehicle.ms", ParamValue::Double(700.0))], "read-only"),
            (vec![p("absorber", ParamValue::String("magic".into()))], "magic"),
        ] {
            let e = set_atomically(&s, &batch).unwrap_err();
            assert!(e.contains(needle), "{e} lacks {needle}");
        }
        // Not atomic: the good one lands, the bad one is refused with its reason.
        let (next, res) = set_each(&s, &[p("front.b", ParamValue::Double(150.0)), p("rear.b", ParamValue::Double(-5.0))]);
        assert_eq!(next.params.front.b, 150.0);
        assert_eq!(next.params.rear.b, s.params.rear.b);
        assert!(res[0].successful && !res[1].successful && res[1].reason.contains("rear.b"));
    }

    #[test]
    fn switching_absorber_announces_implied_changes() {
        let s = PlantSettings::default();
        let n = set_atomically(&s, &[p("absorber", ParamValue::String("ines".into()))]).unwrap();
        let names: Vec<_> = changed(&s, &n).into_iter().map(|p| p.name).collect();
        for want in ["absorber", "front.kb", "front.cb", "rear.kb", "rear.cb"] {
            assert!(names.iter().any(|x| x == want), "{want} missing from {names:?}");
        }
    }

    #[test]
    fn list_follows_prefix_and_depth() {
        let all = list(&[], 0);
        assert_eq!(all.names.len(), PARAMS.len());
        let top = list(&[], 1);
        assert!(top.names.iter().all(|n| !n.contains('.')) && top.names.iter().any(|n| n == "absorber"));
        let front = list(&["front".into()], 0);
        assert!(front.names.iter().all(|n| n.starts_with("front.")) && front.names.len() == 7, "{:?}", front.names);
    }
}
