//! ROS 2 parameter files (`--params-file`): the node and `half_car simulate --params` read the
//! same YAML, and `half_car optimize --out` writes it.
//!
//! ```yaml
//! half_car:            # node name, or /** for every node, or /ns/half_car
//!   ros__parameters:
//!     absorber: ides
//!     front:
//!       b: 200.0       # nested maps flatten to front.b
//! ```

use super::table::ParamValue;
use serde_yaml::Value;

/// A parameter file that could not be read as one.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum YamlError {
    #[error("not valid YAML: {0}")]
    Syntax(String),
    #[error("found {0} where a parameter file has a map of node names (or /**), each to a 'ros__parameters' map")]
    NotAMap(&'static str),
    #[error("node names in a parameter file must be strings")]
    NodeName,
    #[error("section '{0}' has no 'ros__parameters' map")]
    NoParameters(String),
    #[error("no section for node '{fqn}' (expected '{node}', '{fqn}' or '/**')")]
    NoSection { fqn: String, node: String },
    #[error("parameter names must be strings (under {0})")]
    ParamName(String),
    #[error("'ros__parameters' must be a map")]
    ParametersNotAMap,
    #[error("parameter '{0}': only bool, integer, double and string values are supported")]
    ValueType(String),
}

/// What a parameter file gives one node.
#[derive(Clone, Debug, PartialEq)]
pub struct FileParams {
    /// The parameters, flattened to dotted names, each once, in first-seen order.
    pub params: Vec<(String, ParamValue)>,
    /// Names that only a `/**` section gave and the node does not declare: ignored, as rclcpp
    /// ignores them (one file serves every node of a launch); a named section refuses them.
    pub ignored: Vec<String>,
}

/// What a YAML document is, for a refusal that says what was found.
fn kind_of(v: &Value) -> &'static str {
    match v {
        Value::Null => "an empty document",
        Value::Bool(_) => "a boolean",
        Value::Number(_) => "a number",
        Value::String(_) => "a string",
        Value::Sequence(_) => "a list",
        Value::Mapping(_) => "a map",
        Value::Tagged(_) => "a tagged value",
    }
}

/// Parameters for `node_fqn` (e.g. `/half_car` or `/car1/half_car`) from a parameter file's
/// text, flattened to dotted names. Every section that matches the node is applied, in the
/// order of the file, later ones winning, as rcl does: the fully qualified name, patterns of it
/// (`*` one name token, `**` any number: `/**`, `/*`, `/**/half_car`), and the bare node name
/// (in any namespace). `declared` says which names the node has, for the names of sections
/// meant for every node (those whose last token is a wildcard): the names it lacks are left
/// out there, as rclcpp leaves them out, and refused later everywhere else.
pub fn parse_params_file(text: &str, node_fqn: &str, declared: impl Fn(&str) -> bool) -> Result<FileParams, YamlError> {
    let doc: Value = serde_yaml::from_str(text).map_err(|e| YamlError::Syntax(e.to_string()))?;
    let top = doc.as_mapping().ok_or(YamlError::NotAMap(kind_of(&doc)))?;
    let node_name = node_fqn.rsplit('/').next().unwrap_or(node_fqn);
    let fqn = if node_fqn.starts_with('/') { node_fqn.to_string() } else { format!("/{node_fqn}") };
    let tokens: Vec<&str> = fqn.split('/').filter(|t| !t.is_empty()).collect();
    // rank 0: for every node (a wildcard last), 1: for this one.
    let rank = |key: &str| -> Option<u8> {
        let pattern: Vec<&str> = key.split('/').filter(|t| !t.is_empty()).collect();
        let for_all = matches!(pattern.last(), Some(&"*") | Some(&"**"));
        if key == node_name {
            Some(1)
        } else if glob_matches(&pattern, &tokens) {
            Some(if for_all { 0 } else { 1 })
        } else {
            None
        }
    };
    let mut sections: Vec<(u8, &Value)> = Vec::new();
    for (k, v) in top {
        let key = k.as_str().ok_or(YamlError::NodeName)?;
        if let Some(r) = rank(key) {
            let params = v.get("ros__parameters").ok_or_else(|| YamlError::NoParameters(key.to_string()))?;
            sections.push((r, params));
        }
    }
    if sections.is_empty() {
        return Err(YamlError::NoSection { fqn, node: node_name.to_string() });
    }
    // Later sections win: keep the last value of each name, in first-seen order, with whether
    // a named section gave it.
    let mut merged: Vec<(String, ParamValue, bool)> = Vec::new();
    for (rank, params) in sections {
        let mut out = Vec::new();
        flatten("", params, &mut out)?;
        for (n, v) in out {
            match merged.iter_mut().find(|(m, _, _)| *m == n) {
                Some(slot) => (slot.1, slot.2) = (v, slot.2 || rank > 0),
                None => merged.push((n, v, rank > 0)),
            }
        }
    }
    let (kept, ignored): (Vec<_>, Vec<_>) = merged.into_iter().partition(|(n, _, named)| *named || declared(n));
    Ok(FileParams {
        params: kept.into_iter().map(|(n, v, _)| (n, v)).collect(),
        ignored: ignored.into_iter().map(|(n, _, _)| n).collect(),
    })
}

/// Whether name tokens match a pattern's: `*` is one token, `**` any number (none too).
fn glob_matches(pattern: &[&str], name: &[&str]) -> bool {
    match (pattern.first(), name.first()) {
        (None, None) => true,
        (Some(&"**"), _) => glob_matches(&pattern[1..], name) || (!name.is_empty() && glob_matches(pattern, &name[1..])),
        (Some(&"*"), Some(_)) => glob_matches(&pattern[1..], &name[1..]),
        (Some(p), Some(n)) if p == n => glob_matches(&pattern[1..], &name[1..]),
        _ => false,
    }
}

fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, ParamValue)>) -> Result<(), YamlError> {
    let name = |k: &str| if prefix.is_empty() { k.to_string() } else { format!("{prefix}.{k}") };
    match v {
        Value::Mapping(m) => {
            for (k, v) in m {
                let at = if prefix.is_empty() { "the top of ros__parameters".to_string() } else { format!("'{prefix}'") };
                let key = k.as_str().ok_or(YamlError::ParamName(at))?;
                match v {
                    Value::Mapping(_) => flatten(&name(key), v, out)?,
                    scalar => out.push((name(key), scalar_value(&name(key), scalar)?)),
                }
            }
            Ok(())
        }
        _ => Err(YamlError::ParametersNotAMap),
    }
}

fn scalar_value(name: &str, v: &Value) -> Result<ParamValue, YamlError> {
    Ok(match v {
        Value::Bool(b) => ParamValue::Bool(*b),
        Value::Number(n) if n.is_i64() => ParamValue::Integer(n.as_i64().unwrap_or(0)),
        Value::Number(n) => ParamValue::Double(n.as_f64().unwrap_or(f64::NAN)),
        Value::String(s) => ParamValue::String(s.clone()),
        _ => return Err(YamlError::ValueType(name.to_string())),
    })
}

/// Write parameters as a ROS 2 parameter file for `node_name` (used by the optimiser).
pub fn write_params_file(node_name: &str, params: &[(String, ParamValue)], comment: &str) -> String {
    let mut s = String::new();
    for line in comment.lines() {
        s.push_str(&format!("# {line}\n"));
    }
    s.push_str(&format!("{node_name}:\n  ros__parameters:\n"));
    for (n, v) in params {
        let text = match v {
            ParamValue::Bool(b) => b.to_string(),
            ParamValue::Integer(i) => i.to_string(),
            // `{:?}` keeps a decimal point (200.0) so ROS reads a double, and round-trips exactly.
            ParamValue::Double(d) => format!("{d:?}"),
            ParamValue::String(t) => format!("'{}'", t.replace('\'', "''")),
        };
        s.push_str(&format!("    {n}: {text}\n"));
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flattens_merges_and_round_trips() {
        let text = "/**:\n  ros__parameters:\n    speed: 10\n    front: {b: 1.5}\nhalf_car:\n  ros__parameters:\n    speed: 20.0\n    absorber: ines\nother:\n  ros__parameters:\n    speed: 99.0\n";
        let p = parse_params_file(text, "/half_car", |_| true).unwrap().params;
        assert_eq!(
            p,
            vec![
                ("speed".to_string(), ParamValue::Double(20.0)),
                ("front.b".to_string(), ParamValue::Double(1.5)),
                ("absorber".to_string(), ParamValue::String("ines".into())),
            ]
        );
        let written = write_params_file("half_car", &p, "test");
        assert_eq!(parse_params_file(&written, "/half_car", |_| true).unwrap().params, p);
        assert!(parse_params_file("other:\n  ros__parameters: {}\n", "/half_car", |_| true).is_err());
    }

    #[test]
    fn a_wildcard_section_may_carry_other_nodes_names_a_named_one_may_not() {
        let declared = |n: &str| n == "speed";
        let text = "/**:\n  ros__parameters:\n    speed: 10.0\n    c_sky: 2000.0\n    shared: {x: 1}\n";
        let p = parse_params_file(text, "/half_car", declared).unwrap();
        assert_eq!(p.params, vec![("speed".to_string(), ParamValue::Double(10.0))]);
        assert_eq!(p.ignored, vec!["c_sky".to_string(), "shared.x".to_string()]);
        // The same name in the node's own section is kept (and refused later, as unknown).
        let text = "/**:\n  ros__parameters:\n    c_sky: 1.0\nhalf_car:\n  ros__parameters:\n    c_sky: 2.0\n";
        let p = parse_params_file(text, "/half_car", declared).unwrap();
        assert_eq!((p.params, p.ignored), (vec![("c_sky".to_string(), ParamValue::Double(2.0))], vec![]));
    }

    #[test]
    fn sections_apply_in_the_order_of_the_file_and_patterns_match_as_rcl_has_them() {
        let speed = |text: &str, fqn: &str| match parse_params_file(text, fqn, |_| true) {
            Ok(p) => p.params.iter().find(|(n, _)| n == "speed").map(|(_, v)| v.clone()),
            Err(e) => panic!("{e}"),
        };
        let s = |x: &str, v: f64| format!("{x}:\n  ros__parameters:\n    speed: {v:?}\n");
        // Later wins, whatever the section's kind (rcl's order).
        assert_eq!(speed(&(s("half_car", 23.0) + &s("/**", 24.0)), "/half_car"), Some(ParamValue::Double(24.0)));
        assert_eq!(speed(&(s("/half_car", 22.0) + &s("half_car", 23.0)), "/half_car"), Some(ParamValue::Double(23.0)));
        // Patterns: * is one token, ** any number.
        assert_eq!(speed(&s("/*", 1.0), "/half_car"), Some(ParamValue::Double(1.0)));
        assert!(parse_params_file(&s("/*", 1.0), "/car1/half_car", |_| true).is_err());
        assert_eq!(speed(&s("/*/half_car", 2.0), "/car1/half_car"), Some(ParamValue::Double(2.0)));
        assert_eq!(speed(&s("/**/half_car", 3.0), "/a/b/half_car"), Some(ParamValue::Double(3.0)));
        assert!(parse_params_file(&s("/**/other", 3.0), "/a/b/half_car", |_| true).is_err());
        // A named pattern refuses what the node lacks; one for every node leaves it out.
        let p = parse_params_file("/**/half_car:\n  ros__parameters:\n    c_sky: 1.0\n", "/half_car", |n| n == "speed").unwrap();
        assert_eq!(p.params.len(), 1);
        let p = parse_params_file("/*:\n  ros__parameters:\n    c_sky: 1.0\n", "/half_car", |n| n == "speed").unwrap();
        assert_eq!((p.params.len(), p.ignored.len()), (0, 1));
    }

    #[test]
    fn a_file_that_is_no_map_says_once_what_it_found() {
        for (text, found) in [("", "an empty document"), ("- a\n- b\n", "a list"), ("hello\n", "a string")] {
            let e = parse_params_file(text, "/half_car", |_| true).unwrap_err().to_string();
            assert!(e.starts_with(&format!("found {found} where")), "{e}");
            assert_eq!(e.matches("map of node names").count(), 1, "{e}");
        }
    }
}
