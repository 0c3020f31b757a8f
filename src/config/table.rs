//! The parameter table: every named parameter with its type, description, range, mutability
//! and what a change of it affects, and one getter/setter each. Changes are applied as a batch
//! and validated together, so a refused batch leaves the settings as they were; an accepted
//! batch is a [`Change`] that carries what changed, computed once, to whoever applies it.

use super::settings::PlantSettings;
use crate::validation::{ChoiceError, ParamError, Range};
use std::fmt;

/// Parameter types, as ROS 2 knows them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ParamType {
    Bool,
    Integer,
    Double,
    String,
}

impl ParamType {
    pub fn name(self) -> &'static str {
        match self {
            ParamType::Bool => "bool",
            ParamType::Integer => "integer",
            ParamType::Double => "double",
            ParamType::String => "string",
        }
    }
}

/// A parameter value.
#[derive(Clone, Debug, PartialEq)]
pub enum ParamValue {
    Bool(bool),
    Integer(i64),
    Double(f64),
    String(String),
}

impl ParamValue {
    pub fn type_of(&self) -> ParamType {
        match self {
            ParamValue::Bool(_) => ParamType::Bool,
            ParamValue::Integer(_) => ParamType::Integer,
            ParamValue::Double(_) => ParamType::Double,
            ParamValue::String(_) => ParamType::String,
        }
    }

    /// Parse a command-line value the way `-p name:=value` does (YAML scalar rules).
    pub fn parse_cli(text: &str) -> ParamValue {
        match serde_yaml::from_str::<serde_yaml::Value>(text) {
            Ok(serde_yaml::Value::Bool(b)) => ParamValue::Bool(b),
            Ok(serde_yaml::Value::Number(n)) if n.is_i64() => ParamValue::Integer(n.as_i64().unwrap_or(0)),
            Ok(serde_yaml::Value::Number(n)) => ParamValue::Double(n.as_f64().unwrap_or(f64::NAN)),
            Ok(serde_yaml::Value::String(s)) => ParamValue::String(s),
            _ => ParamValue::String(text.to_string()),
        }
    }
}

/// Strings longer than this are cut in messages and logs (a value can be megabytes long).
const SHOWN_CHARS: usize = 120;

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Integer(i) => write!(f, "{i}"),
            ParamValue::Double(d) => write!(f, "{d:?}"),
            ParamValue::String(s) if s.chars().count() > SHOWN_CHARS => {
                let head: String = s.chars().take(SHOWN_CHARS).collect();
                write!(f, "'{head}...' ({} characters)", s.chars().count())
            }
            ParamValue::String(s) => write!(f, "'{s}'"),
        }
    }
}

/// `a` or `an` before a type name.
fn article(word: &str) -> &'static str {
    if word.starts_with(['a', 'e', 'i', 'o', 'u']) {
        "an"
    } else {
        "a"
    }
}

/// How to write `value` as the `expected` type, when it is plainly meant as one: `150` for a
/// double is `150.0`; `'1e6'` (which YAML, and so `ros2 param set`, reads as a string) is
/// `1.0e+6`.
fn type_hint(expected: ParamType, value: &ParamValue) -> String {
    match (expected, value) {
        (ParamType::Double, ParamValue::Integer(i)) => format!(": write {i}.0"),
        (ParamType::Double, ParamValue::String(t)) if t.trim().parse::<f64>().is_ok_and(f64::is_finite) => {
            let t = t.trim().to_ascii_lowercase();
            let written = match t.split_once('e') {
                Some((m, e)) => {
                    let m = if m.contains('.') { m.to_string() } else { format!("{m}.0") };
                    let e = if e.starts_with(['+', '-']) { e.to_string() } else { format!("+{e}") };
                    format!("{m}e{e}")
                }
                None if t.contains('.') => t.clone(),
                None => format!("{t}.0"),
            };
            format!(": write {written} (YAML reads a number without a decimal point, or with an unsigned exponent, as text)")
        }
        (ParamType::Integer, ParamValue::Double(x)) if x.fract() == 0.0 && x.abs() < 9e15 => format!(": write {}", *x as i64),
        (ParamType::Bool, ParamValue::String(t)) if matches!(t.as_str(), "True" | "False" | "TRUE" | "FALSE") => {
            format!(": write {}", t.to_ascii_lowercase())
        }
        _ => String::new(),
    }
}

/// Why a parameter change was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SetError {
    #[error("unknown parameter '{0}'")]
    Unknown(String),
    #[error("unknown parameter '{old}': it is now called '{new}'{}", nested_hint(new))]
    Renamed { old: String, new: &'static str },
    #[error("parameter '{name}' is {} {expected}, got {} {got} ({value}){hint}", article(expected), article(got))]
    WrongType { name: String, expected: &'static str, got: &'static str, value: String, hint: String },
    #[error("parameter '{0}' is read-only while the node runs")]
    ReadOnly(String),
    #[error("{0}")]
    Invalid(Invalid),
}

/// A value of the right type that is not allowed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum Invalid {
    /// Outside its range, or inconsistent with another (e.g. `publish_rate_hz > rate_hz`).
    #[error(transparent)]
    Range(#[from] ParamError),
    /// Not one of the parameter's choices.
    #[error("{name}: {source}")]
    Choice { name: String, source: ChoiceError },
    /// An integer out of its range (compared exactly, not as a double).
    #[error("{name} = {value} is not allowed: expected {allowed}")]
    IntegerRange { name: String, value: i64, allowed: String },
    /// A string longer than the parameter allows.
    #[error("{name} is {len} characters long: at most {max} are allowed")]
    TooLong { name: String, len: usize, max: usize },
    /// Values that cannot go together (e.g. lockstep on the wall clock).
    #[error("{0}")]
    Conflict(String),
}

impl From<ParamError> for SetError {
    fn from(e: ParamError) -> Self {
        SetError::Invalid(Invalid::Range(e))
    }
}

/// What a change of a parameter affects in a running plant: the loop acts on these flags
/// instead of comparing old and new settings (the model is rapier's `RigidBodyChanges`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Affects(u8);

impl Affects {
    /// Read afresh where it is used (timeouts, status period, recording options).
    pub const NONE: Affects = Affects(0);
    /// The plant's parameters (`HalfCarParams`): absorber, vehicle.
    pub const PLANT: Affects = Affects(1);
    /// The integration step (`rate_hz`).
    pub const STEP: Affects = Affects(2);
    /// The publication rate.
    pub const PUBLISH: Affects = Affects(4);
    /// The pace of the loop (`real_time_factor`, clock mode).
    pub const PACE: Affects = Affects(8);
    /// The road: it is rebuilt (`road.*`, `speed`).
    pub const ROAD: Affects = Affects(16);
    /// The sliding RMS window.
    pub const WINDOW: Affects = Affects(32);

    /// Both sets of flags (`const`, for the table).
    pub const fn with(self, o: Affects) -> Affects {
        Affects(self.0 | o.0)
    }

    /// Whether every flag of `other` is set here.
    pub fn contains(self, other: Affects) -> bool {
        other.0 != 0 && self.0 & other.0 == other.0
    }

    /// Whether any flag of `other` is set here.
    pub fn intersects(self, other: Affects) -> bool {
        self.0 & other.0 != 0
    }

    pub fn is_empty(self) -> bool {
        self.0 == 0
    }
}

impl std::ops::BitOr for Affects {
    type Output = Affects;
    fn bitor(self, o: Affects) -> Affects {
        Affects(self.0 | o.0)
    }
}

impl std::ops::BitOrAssign for Affects {
    fn bitor_assign(&mut self, o: Affects) {
        self.0 |= o.0;
    }
}

/// An accepted change of settings, with what it changed: computed once by [`change`] and
/// carried to the loop, the parameter event and the log.
#[derive(Clone, Debug, PartialEq)]
pub struct Change {
    /// The settings after the change (validated).
    pub settings: PlantSettings,
    /// Every parameter whose value differs from before, including those the change implied
    /// (kb/cb reset by switching `absorber`), with its new value, in table order.
    pub changed: Vec<(&'static str, ParamValue)>,
    /// The union of what the changed parameters affect.
    pub affects: Affects,
}

impl Change {
    /// Nothing changed.
    pub fn is_empty(&self) -> bool {
        self.changed.is_empty()
    }

    /// `name = value, ...` of the changed parameters, for logs.
    pub fn describe(&self) -> String {
        self.changed.iter().map(|(n, v)| format!("{n} = {v}")).collect::<Vec<_>>().join(", ")
    }

    /// The change between two settings (e.g. the declaration at start: from nothing to all).
    pub fn between(old: &PlantSettings, new: &PlantSettings) -> Change {
        let mut affects = Affects::NONE;
        let changed = PARAMS
            .iter()
            .filter_map(|d| {
                let v = (d.get)(new);
                ((d.get)(old) != v).then(|| {
                    affects |= d.affects;
                    (d.name, v)
                })
            })
            .collect();
        Change { settings: new.clone(), changed, affects }
    }
}

type Getter = fn(&PlantSettings) -> ParamValue;

/// How a parameter is written, by type: the table checks the type before it calls one.
#[derive(Clone, Copy)]
pub enum Setter {
    Bool(fn(&mut PlantSettings, bool)),
    Integer(fn(&mut PlantSettings, i64)),
    Double(fn(&mut PlantSettings, f64)),
    /// Strings may name one of a set of choices.
    Str(fn(&mut PlantSettings, &str) -> Result<(), ChoiceError>),
}

/// One named parameter.
pub struct ParamDef {
    pub name: &'static str,
    /// What a change of it affects in a running plant.
    pub affects: Affects,
    pub ty: ParamType,
    pub description: &'static str,
    /// Allowed range (numeric parameters). For `kb`/`cb` it spans both absorber kinds; the
    /// kind-specific range is checked on every change and stated in the description.
    pub range: Option<Range>,
    /// Allowed strings (string parameters with a fixed set).
    pub choices: &'static [&'static str],
    /// Fixed once the node runs (vehicle parameters, clock mode).
    pub read_only: bool,
    pub get: Getter,
    pub set: Setter,
}

impl ParamDef {
    /// Human description with range and choices, as `ros2 param describe` should show it.
    pub fn long_description(&self) -> String {
        let mut s = self.description.to_string();
        if let Some(r) = self.range {
            s.push_str(&format!(" Range {r}."));
        }
        if !self.choices.is_empty() {
            s.push_str(&format!(" One of: {}.", self.choices.join(", ")));
        }
        s
    }

    /// Longest string this parameter takes (paths: `PATH_MAX`); `ros2 param describe` shows it.
    pub fn max_len(&self) -> Option<usize> {
        (self.ty == ParamType::String).then_some(MAX_STRING_LEN)
    }

    /// Write `value` (already of this parameter's type, or an integer for a double).
    fn write(&self, s: &mut PlantSettings, value: &ParamValue) -> Result<(), SetError> {
        let choice = |source| SetError::Invalid(Invalid::Choice { name: self.name.to_string(), source });
        match (self.set, value) {
            (Setter::Bool(f), ParamValue::Bool(b)) => f(s, *b),
            (Setter::Integer(f), ParamValue::Integer(i)) => f(s, *i),
            (Setter::Double(f), ParamValue::Double(x)) => f(s, *x),
            // Files and `-p` write 200 for 200.0; accepted there, converted exactly.
            (Setter::Double(f), ParamValue::Integer(i)) => f(s, *i as f64),
            (Setter::Str(f), ParamValue::String(t)) => f(s, t).map_err(choice)?,
            _ => return Err(self.wrong_type(value)),
        }
        Ok(())
    }

    fn wrong_type(&self, value: &ParamValue) -> SetError {
        SetError::WrongType {
            name: self.name.to_string(),
            expected: self.ty.name(),
            got: value.type_of().name(),
            value: value.to_string(),
            hint: type_hint(self.ty, value),
        }
    }
}

/// Longest string parameter, characters (Linux `PATH_MAX`).
pub const MAX_STRING_LEN: usize = 4096;

pub use super::definitions::{PARAMS, RENAMED};

/// Look a parameter up by name.
pub fn find(name: &str) -> Option<&'static ParamDef> {
    PARAMS.iter().find(|p| p.name == name)
}

/// How a parameter file writes a dotted name (`sync.mode` is `sync: {mode: ...}`), for hints.
fn nested_hint(name: &str) -> String {
    match name.split_once('.') {
        Some((a, b)) => format!(" (in a parameter file: {a}: {{{b}: ...}})"),
        None => String::new(),
    }
}

/// The name a renamed parameter has now (`sync` -> `sync.mode`), for reading old recordings.
pub fn new_name(old: &str) -> Option<&'static str> {
    RENAMED.iter().find(|(o, _)| *o == old).map(|(_, new)| *new)
}

/// The refusal of a name that is no parameter: with the new name where it was renamed.
pub fn unknown(name: &str) -> SetError {
    match new_name(name) {
        Some(new) => SetError::Renamed { old: name.to_string(), new },
        None => SetError::Unknown(name.to_string()),
    }
}

/// How strictly types are matched.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Typing {
    /// Every input from a user (`-p`, parameter files, `ros2 param set`, the tools' flags): the
    /// type must match, as rclcpp has it (`150` is an integer: write `150.0`), with a hint.
    Strict,
    /// Replaying a recording's own parameter events: an integer is taken for a double
    /// (converted exactly), so recordings of older versions still read.
    Lenient,
}

/// Apply `changes` to a copy of `current` and validate the result: the new settings with what
/// changed, or the error saying which parameter failed and why (`current` is untouched).
/// `running` refuses read-only parameters.
pub fn change(
    current: &PlantSettings,
    changes: &[(String, ParamValue)],
    typing: Typing,
    running: bool,
) -> Result<Change, SetError> {
    let mut next = current.clone();
    // `absorber` first, so that kb/cb given in the same batch win over its defaults.
    let mut ordered: Vec<&(String, ParamValue)> = changes.iter().collect();
    ordered.sort_by_key(|(n, _)| n != "absorber");
    for (name, value) in ordered {
        let def = find(name).ok_or_else(|| unknown(name))?;
        let type_ok = value.type_of() == def.ty
            || (typing == Typing::Lenient && def.ty == ParamType::Double && value.type_of() == ParamType::Integer);
        if !type_ok {
            return Err(def.wrong_type(value));
        }
        if running && def.read_only {
            // Setting it to the value it has is no change (so loading a parameter file of the
            // same vehicle at run time succeeds); any other value is refused.
            if (def.get)(&next) == *value {
                continue;
            }
            return Err(SetError::ReadOnly(name.clone()));
        }
        if let (Some(max), ParamValue::String(t)) = (def.max_len(), value) {
            let len = t.chars().count();
            if len > max {
                return Err(SetError::Invalid(Invalid::TooLong { name: name.clone(), len, max }));
            }
        }
        if let (ParamType::Integer, Some(r), ParamValue::Integer(i)) = (def.ty, def.range, value) {
            // Exactly, in integers: 2^53 + 1 is not 2^53.
            if (*i as i128) < r.min as i128 || (*i as i128) > r.max as i128 {
                return Err(SetError::Invalid(Invalid::IntegerRange { name: name.clone(), value: *i, allowed: r.to_string() }));
            }
        }
        if let (ParamType::Double, Some(r)) = (def.ty, def.range) {
            let x = match value {
                ParamValue::Double(x) => *x,
                ParamValue::Integer(i) => *i as f64,
                _ => f64::NAN,
            };
            r.check(name, x)?;
        }
        def.write(&mut next, value)?;
    }
    next.validate()?;
    next.check_sync().map_err(|e| SetError::Invalid(Invalid::Conflict(e)))?;
    next.standard.check_frame_prefix().map_err(|e| SetError::Invalid(Invalid::Conflict(e)))?;
    Ok(Change::between(current, &next))
}

/// [`change`] when only the new settings matter (files, command lines, replayed events).
pub fn apply(
    current: &PlantSettings,
    changes: &[(String, ParamValue)],
    typing: Typing,
    running: bool,
) -> Result<PlantSettings, SetError> {
    change(current, changes, typing, running).map(|c| c.settings)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_is_sorted_unique_and_round_trips() {
        let names: Vec<_> = PARAMS.iter().map(|p| p.name).collect();
        let mut sorted = names.clone();
        sorted.sort();
        sorted.dedup();
        assert_eq!(names, sorted, "PARAMS must be sorted by name without duplicates");
        // Nested YAML (`ros2 param dump`, parameter files) cannot hold a name that is also the
        // prefix of another: `sync` beside `sync.period_s`.
        for a in &names {
            for b in &names {
                assert!(!b.starts_with(&format!("{a}.")), "'{a}' is the prefix of '{b}'");
            }
        }
        for (old, new) in RENAMED {
            assert!(find(old).is_none() && find(new).is_some(), "{old} -> {new}");
            let e = apply(&PlantSettings::default(), &[(old.to_string(), ParamValue::Bool(true))], Typing::Strict, false).unwrap_err();
            assert!(e.to_string().contains(&format!("now called '{new}'")), "{e}");
        }
        let s = PlantSettings::default();
        for p in PARAMS {
            let v = (p.get)(&s);
            assert_eq!(v.type_of(), p.ty, "{}", p.name);
            let back = apply(&s, &[(p.name.to_string(), v.clone())], Typing::Strict, false)
                .unwrap_or_else(|e| panic!("{}: {e}", p.name));
            assert_eq!((p.get)(&back), v, "{}", p.name);
        }
    }

    #[test]
    fn a_change_carries_what_changed_and_what_it_affects() {
        let s = PlantSettings::default();
        let set = |n: &str, v: ParamValue| change(&s, &[(n.to_string(), v)], Typing::Strict, true).unwrap();
        let c = set("front.b", ParamValue::Double(150.0));
        assert_eq!(c.changed, vec![("front.b", ParamValue::Double(150.0))]);
        assert!(c.affects.contains(Affects::PLANT) && !c.affects.intersects(Affects::ROAD | Affects::STEP));
        // Implied changes are carried too: switching the absorber resets kb and cb.
        let c = set("absorber", ParamValue::String("ines".into()));
        let names: Vec<&str> = c.changed.iter().map(|(n, _)| *n).collect();
        assert_eq!(names, vec!["absorber", "front.cb", "front.kb", "rear.cb", "rear.kb"]);
        let c = set("rate_hz", ParamValue::Double(500.0));
        assert!(c.affects.contains(Affects::STEP) && c.affects.contains(Affects::PACE) && c.affects.contains(Affects::WINDOW));
        assert!(set("speed", ParamValue::Double(20.0)).affects.contains(Affects::ROAD));
        // Setting a parameter to its current value changes nothing.
        assert!(set("front.b", ParamValue::Double(200.0)).is_empty());
        // Every parameter that can change while running affects something, or is read where it is used.
        for d in PARAMS {
            let named_none = [
                "actuator.max_force",
                "actuator_timeout_s",
                "blocked_reader.on_timeout",
                "blocked_reader.timeout_s",
                "files.load_timeout_s",
                "files.max_bytes",
                "files.roots",
                "frame_prefix",
                "lifecycle",
                "publish.imu",
                "publish.joint_states",
                "publish.robot_description",
                "publish.tf",
                "record.enabled",
                "record.max_bytes",
                "record.max_duration_s",
                "record.path",
                "road.max_age_s",
                "road.max_height",
                "road.max_lead_s",
                "road.max_slope",
                "ros2_control",
                "rt.lock_memory",
                "rt.priority",
                "status_period_s",
                "stop_after_s",
                "sync.inputs",
                "sync.timeout_s",
            ];
            assert_eq!(d.affects.is_empty(), named_none.contains(&d.name), "{}", d.name);
        }
    }
}
