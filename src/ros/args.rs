//! The ROS 2 command line as rclcpp nodes take it (ros2-client parses none of it):
//! `--ros-args -p name:=value --params-file F.yaml -r __ns:=/car1 -r __node:=name -r from:=to`,
//! plus name resolution (`~/x`, relative, absolute) and remapping of topic names.

use crate::config::{yaml, ParamValue};

/// A command line the node cannot take; the text says what to write instead.
#[derive(Debug, thiserror::Error)]
pub enum ArgsError {
    #[error("{0} needs a value")]
    MissingValue(String),
    #[error("-p '{0}': write -p name:=value, e.g. -p front.b:=150.0")]
    ParamSyntax(String),
    #[error("-p '{0}': empty parameter name")]
    EmptyParamName(String),
    #[error("-r '{0}': write -r from:=to, e.g. -r __ns:=/car1")]
    RemapSyntax(String),
    #[error("-r '{0}': empty name")]
    EmptyRemap(String),
    #[error("-r {rule}: '{token}' is not a valid name token (letters, digits, single underscores; not starting with a digit)")]
    BadToken { rule: String, token: String },
    #[error("unknown ROS argument '{0}': allowed are -p name:=value, --params-file FILE, -r from:=to (incl. __ns, __node), --log-level LEVEL")]
    Unknown(String),
    #[error("--params-file {path}: {cause}")]
    ParamsFileIo { path: String, cause: std::io::Error },
    // `reason`, not `source`: the text says it once (a source would be printed again after it).
    #[error("--params-file {path}: {reason}")]
    ParamsFile { path: String, reason: yaml::YamlError },
    #[error("-r: the remaps put the node's topics {a} and {b} on one name, {name}: each topic of the node needs a name of its own")]
    TopicsCollide { a: &'static str, b: &'static str, name: String },
}

/// What the command line asked for.
#[derive(Clone, Debug, PartialEq)]
pub struct RosArgs {
    /// Node base name (`__node`), default given by the caller.
    pub node_name: String,
    /// Node namespace (`__ns`), absolute, `/` by default.
    pub namespace: String,
    /// Parameter overrides in the order given: each params file's entries, then `-p` values,
    /// as they appeared on the line (later ones win).
    pub params: Vec<(String, ParamValue)>,
    /// Topic remaps `from:=to`, as written (resolved when a name is looked up).
    pub remaps: Vec<(String, String)>,
    /// Arguments outside `--ros-args ... --` (the node's own).
    pub other: Vec<String>,
    /// What the parameter files' `/**` sections gave that the node does not declare, ignored as
    /// rclcpp ignores it: one line each for the node's log.
    pub ignored: Vec<String>,
    /// Parameter files with no section for this node: skipped, as rclcpp skips them (one file
    /// may serve a whole launch), and said at WARN (a misspelt node name is the usual cause).
    pub warnings: Vec<String>,
}

enum ParamSource {
    File(String),
    Override(String, ParamValue),
}

/// Parse `args` (without the program name). Parameter files are read here (the node's
/// fully qualified name selects their sections), so errors name the file; `declared` says
/// which parameter names the node has (for the names of `/**` sections).
pub fn parse(args: &[String], default_node: &str, declared: impl Fn(&str) -> bool) -> Result<RosArgs, ArgsError> {
    let mut out = RosArgs {
        node_name: default_node.to_string(),
        namespace: "/".to_string(),
        params: Vec::new(),
        remaps: Vec::new(),
        other: Vec::new(),
        ignored: Vec::new(),
        warnings: Vec::new(),
    };
    let mut sources: Vec<ParamSource> = Vec::new();
    let mut in_ros = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        if !in_ros {
            if a == "--ros-args" {
                in_ros = true;
            } else {
                out.other.push(a.clone());
            }
            continue;
        }
        let mut value_of = |flag: &str| it.next().cloned().ok_or_else(|| ArgsError::MissingValue(flag.to_string()));
        match a.as_str() {
            "--" => in_ros = false,
            "--ros-args" => {}
            "-p" | "--param" => {
                let v = value_of(a)?;
                let (name, text) = v.split_once(":=").ok_or_else(|| ArgsError::ParamSyntax(v.clone()))?;
                if name.is_empty() {
                    return Err(ArgsError::EmptyParamName(v.clone()));
                }
                sources.push(ParamSource::Override(name.to_string(), ParamValue::parse_cli(text)));
            }
            "--params-file" => sources.push(ParamSource::File(value_of(a)?)),
            "-r" | "--remap" => {
                let v = value_of(a)?;
                let (from, to) = v.split_once(":=").ok_or_else(|| ArgsError::RemapSyntax(v.clone()))?;
                // `nodename:from:=to` applies the rule to one node only.
                let from = match from.split_once(':') {
                    Some((node, rest)) if node == default_node || node == out.node_name => rest,
                    Some(_) => continue,
                    None => from,
                };
                match from {
                    "__ns" => out.namespace = normalize_namespace(to)?,
                    "__node" | "__name" => {
                        check_token(to).map_err(|token| ArgsError::BadToken { rule: format!("__node:={to}"), token })?;
                        out.node_name = to.to_string();
                    }
                    _ if from.is_empty() || to.is_empty() => return Err(ArgsError::EmptyRemap(v.clone())),
                    _ => out.remaps.push((from.to_string(), to.to_string())),
                }
            }
            // Accepted for compatibility with launch tools; logging goes to stderr and /rosout.
            "--log-level" | "--log-config-file" | "-e" | "--enclave" => {
                value_of(a)?;
            }
            "--enable-rosout-logs" | "--disable-rosout-logs" | "--enable-stdout-logs" | "--disable-stdout-logs"
            | "--enable-external-lib-logs" | "--disable-external-lib-logs" => {}
            other => return Err(ArgsError::Unknown(other.to_string())),
        }
    }
    let fqn = out.fully_qualified_name();
    for s in sources {
        match s {
            ParamSource::Override(n, v) => out.params.push((n, v)),
            ParamSource::File(given) => {
                let path = shown_path(&given);
                let text = read_params_file(&given).map_err(|cause| ArgsError::ParamsFileIo { path: path.clone(), cause })?;
                let p = match yaml::parse_params_file(&text, &fqn, &declared) {
                    Err(reason @ yaml::YamlError::NoSection { .. }) => {
                        out.warnings.push(format!("--params-file {path}: {reason}: nothing taken from it"));
                        continue;
                    }
                    other => other.map_err(|reason| ArgsError::ParamsFile { path: path.clone(), reason })?,
                };
                out.params.extend(p.params);
                if !p.ignored.is_empty() {
                    // One line per file, however many (a launch-wide file may hold thousands).
                    const SHOWN: usize = 10;
                    let names: Vec<String> = p.ignored.iter().take(SHOWN).map(|n| format!("'{n}'")).collect();
                    let more = if p.ignored.len() > SHOWN { format!(" and {} more", p.ignored.len() - SHOWN) } else { String::new() };
                    let what = if p.ignored.len() == 1 { "parameter" } else { "parameters" };
                    out.ignored.push(format!(
                        "{what} {}{more} of the /** section of {path}: not this node's, ignored",
                        names.join(", ")
                    ));
                }
            }
        }
    }
    Ok(out)
}

/// Largest parameter file read, bytes: a parameter file is a few kB; this bounds what a wrong
/// path (a log, a device) can cost before it is refused.
pub const PARAMS_FILE_MAX_BYTES: u64 = 16 << 20;

/// A parameter file's text: a regular file (not a FIFO or device, which could block or never
/// end) of at most [`PARAMS_FILE_MAX_BYTES`].
fn read_params_file(path: &str) -> std::io::Result<String> {
    use std::io::{Error, ErrorKind, Read};
    let f = std::fs::File::open(path)?;
    let meta = f.metadata()?;
    if !meta.is_file() {
        return Err(Error::new(ErrorKind::InvalidInput, "not a regular file (a parameter file is a YAML file)"));
    }
    let mut text = String::new();
    f.take(PARAMS_FILE_MAX_BYTES + 1).read_to_string(&mut text)?;
    if text.len() as u64 > PARAMS_FILE_MAX_BYTES {
        return Err(Error::new(ErrorKind::InvalidData, format!("larger than {PARAMS_FILE_MAX_BYTES} bytes, the most a parameter file may be")));
    }
    Ok(text)
}

/// A path as given, and where a relative one was looked for (the working folder it is relative to).
fn shown_path(given: &str) -> String {
    match std::env::current_dir() {
        Ok(dir) if std::path::Path::new(given).is_relative() => format!("{given} (in {})", dir.display()),
        _ => given.to_string(),
    }
}

/// A valid name token, or the token back as the error.
fn check_token(t: &str) -> Result<(), String> {
    let ok_start = t.chars().next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_');
    if !ok_start || !t.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') || t.contains("__") {
        return Err(t.to_string());
    }
    Ok(())
}

fn normalize_namespace(ns: &str) -> Result<String, ArgsError> {
    let body = ns.trim_start_matches('/').trim_end_matches('/');
    if body.is_empty() {
        return Ok("/".into());
    }
    for tok in body.split('/') {
        check_token(tok).map_err(|token| ArgsError::BadToken { rule: format!("__ns:={ns}"), token })?;
    }
    Ok(format!("/{body}"))
}

impl RosArgs {
    /// `/ns/node`.
    pub fn fully_qualified_name(&self) -> String {
        if self.namespace == "/" {
            format!("/{}", self.node_name)
        } else {
            format!("{}/{}", self.namespace, self.node_name)
        }
    }

    /// Resolve a name as rcl does (`~/x` in the node's name, `x` in its namespace, `/x` as is),
    /// then apply the first remap rule whose resolved `from` matches.
    pub fn resolve(&self, name: &str) -> String {
        let resolved = self.expand(name);
        for (from, to) in &self.remaps {
            if self.expand(from) == resolved {
                return self.expand(to);
            }
        }
        resolved
    }

    /// A warning for every remap rule that matches none of `names` (the node's topics before
    /// resolution): such a rule does nothing, and is most often a shell that expanded an
    /// unquoted `~` into a home folder.
    pub fn unmatched_remaps(&self, names: &[&str]) -> Vec<String> {
        let resolved: Vec<String> = names.iter().map(|n| self.expand(n)).collect();
        let home = std::env::var("HOME").unwrap_or_default();
        self.remaps
            .iter()
            .filter(|(from, _)| !resolved.contains(&self.expand(from)))
            .map(|(from, to)| {
                let shell = if !home.is_empty() && from.starts_with(&home) {
                    format!(" It starts with your home folder {home}: the shell expanded an unquoted ~; quote the rule, e.g. -r '~/road:=/road_profile'.")
                } else {
                    String::new()
                };
                format!(
                    "remap rule {from}:={to} matches none of this node's topics ({}) and does nothing.{shell}",
                    resolved.join(", ")
                )
            })
            .collect()
    }

    fn expand(&self, name: &str) -> String {
        let fqn = self.fully_qualified_name();
        if name == "~" {
            fqn
        } else if let Some(rest) = name.strip_prefix("~/") {
            format!("{fqn}/{rest}")
        } else if name.starts_with('/') {
            name.to_string()
        } else if self.namespace == "/" {
            format!("/{name}")
        } else {
            format!("{}/{name}", self.namespace)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn v(s: &[&str]) -> Vec<String> {
        s.iter().map(|x| x.to_string()).collect()
    }

    #[test]
    fn parses_like_rclcpp() {
        let dir = std::env::temp_dir().join(format!("half_car_args_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("p.yaml");
        std::fs::write(&f, "/car1/plant:\n  ros__parameters:\n    speed: 20.0\n    front: {b: 100.0}\nplant:\n  ros__parameters:\n    speed: 10.0\n").unwrap();
        let a = parse(
            &v(&[
                "--verbose", "--ros-args", "-r", "__ns:=/car1", "-r", "__node:=plant", "--params-file", f.to_str().unwrap(),
                "-p", "front.b:=150", "-p", "absorber:=ines", "-r", "~/metrics:=/m", "-r", "road:=/shared/road", "--",
                "tail",
            ]),
            "half_car",
            |_| true,
        )
        .unwrap();
        assert_eq!(a.fully_qualified_name(), "/car1/plant");
        assert_eq!(a.other, v(&["--verbose", "tail"]));
        // File first (its sections in the file's order, the later winning: the bare name's
        // speed), then -p in order.
        assert_eq!(
            a.params,
            vec![
                ("speed".into(), ParamValue::Double(10.0)),
                ("front.b".into(), ParamValue::Double(100.0)),
                ("front.b".into(), ParamValue::Integer(150)),
                ("absorber".into(), ParamValue::String("ines".into())),
            ]
        );
        assert_eq!(a.resolve("~/metrics"), "/m");
        assert_eq!(a.resolve("~/state"), "/car1/plant/state");
        assert_eq!(a.resolve("road"), "/shared/road");
        assert_eq!(a.resolve("/diagnostics"), "/diagnostics");
        assert_eq!(a.resolve("diagnostics"), "/car1/diagnostics");
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn a_remap_that_matches_nothing_is_named_with_the_likely_cause() {
        let home = std::env::var("HOME").unwrap_or_else(|_| "/root".into());
        let a = parse(&v(&["--ros-args", "-r", &format!("{home}/road:=/road_profile"), "-r", "~/state:=/s"]), "half_car", |_| true).unwrap();
        let w = a.unmatched_remaps(&["~/state", "~/road"]);
        assert_eq!(w.len(), 1, "{w:?}");
        assert!(w[0].contains("unquoted ~") && w[0].contains("/half_car/road"), "{}", w[0]);
        assert_eq!(a.resolve("~/state"), "/s");
    }

    #[test]
    fn refuses_bad_arguments_with_the_reason() {
        let e = parse(&v(&["--ros-args", "-p", "front.b=150"]), "half_car", |_| true).unwrap_err().to_string();
        assert!(e.contains("name:=value"), "{e}");
        let e = parse(&v(&["--ros-args", "-r", "__ns:=/1bad"]), "half_car", |_| true).unwrap_err().to_string();
        assert!(e.contains("not a valid name"), "{e}");
        let e = parse(&v(&["--ros-args", "--bogus"]), "half_car", |_| true).unwrap_err().to_string();
        assert!(e.contains("unknown ROS argument '--bogus'"), "{e}");
        let e = parse(&v(&["--ros-args", "--params-file", "/nonexistent.yaml"]), "half_car", |_| true).unwrap_err().to_string();
        assert!(e.contains("/nonexistent.yaml"), "{e}");
        // A file with no section for this node is skipped with a warning (rclcpp skips it).
        let dir = std::env::temp_dir().join(format!("half_car_args_nosection_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("other.yaml");
        std::fs::write(&f, "other_node:\n  ros__parameters:\n    speed: 20.0\n").unwrap();
        let a = parse(&v(&["--ros-args", "--params-file", f.to_str().unwrap(), "-p", "speed:=3.0"]), "half_car", |_| true).unwrap();
        assert_eq!(a.params, vec![("speed".into(), ParamValue::Double(3.0))]);
        assert!(a.warnings.len() == 1 && a.warnings[0].contains("no section for node '/half_car'"), "{:?}", a.warnings);
        std::fs::remove_dir_all(&dir).ok();
        let a = parse(&v(&["--ros-args", "-r", "__ns:=/"]), "half_car", |_| true).unwrap();
        assert_eq!(a.fully_qualified_name(), "/half_car");
        assert_eq!(a.resolve("~/metrics"), "/half_car/metrics");
    }
}
