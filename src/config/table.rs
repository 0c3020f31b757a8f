//! The parameter table: every named parameter with its type, description, range and
//! mutability, and one getter/setter each. Changes are applied as a batch and validated
//! together, so a refused batch leaves the settings as they were.

use super::settings::{limits as run_limits, PlantSettings, RoadSource};
use crate::physics::params::limits as phys;
use crate::physics::{AbsorberKind, Range};
use crate::road::iso8608::limits as road_limits;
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

impl fmt::Display for ParamValue {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParamValue::Bool(b) => write!(f, "{b}"),
            ParamValue::Integer(i) => write!(f, "{i}"),
            ParamValue::Double(d) => write!(f, "{d:?}"),
            ParamValue::String(s) => write!(f, "'{s}'"),
        }
    }
}

/// Why a parameter change was refused.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SetError {
    #[error("unknown parameter '{0}'")]
    Unknown(String),
    #[error("parameter '{name}' is a {expected}, got a {got} ({value})")]
    WrongType { name: String, expected: &'static str, got: &'static str, value: String },
    #[error("parameter '{0}' is read-only while the node runs")]
    ReadOnly(String),
    #[error("{0}")]
    Invalid(String),
}

type Getter = fn(&PlantSettings) -> ParamValue;
type Setter = fn(&mut PlantSettings, &ParamValue) -> Result<(), String>;

/// One named parameter.
pub struct ParamDef {
    pub name: &'static str,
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
}

fn as_f64(v: &ParamValue) -> Result<f64, String> {
    match v {
        ParamValue::Double(d) => Ok(*d),
        // Files and `-p` write 200 for 200.0; accepted there, converted exactly.
        ParamValue::Integer(i) => Ok(*i as f64),
        other => Err(format!("expected a double, got {}", other.type_of().name())),
    }
}

fn as_i64(v: &ParamValue) -> Result<i64, String> {
    match v {
        ParamValue::Integer(i) => Ok(*i),
        other => Err(format!("expected an integer, got {}", other.type_of().name())),
    }
}

fn as_bool(v: &ParamValue) -> Result<bool, String> {
    match v {
        ParamValue::Bool(b) => Ok(*b),
        other => Err(format!("expected a bool, got {}", other.type_of().name())),
    }
}

fn as_str(v: &ParamValue) -> Result<String, String> {
    match v {
        ParamValue::String(s) => Ok(s.clone()),
        other => Err(format!("expected a string, got {}", other.type_of().name())),
    }
}

macro_rules! double {
    ($name:literal, $desc:literal, $range:expr, $ro:expr, |$s:ident| $place:expr) => {
        ParamDef {
            name: $name,
            ty: ParamType::Double,
            description: $desc,
            range: Some($range),
            choices: &[],
            read_only: $ro,
            get: |$s| ParamValue::Double($place),
            set: |$s, v| {
                $place = as_f64(v)?;
                Ok(())
            },
        }
    };
}

macro_rules! boolean {
    ($name:literal, $desc:literal, $ro:expr, |$s:ident| $place:expr) => {
        ParamDef {
            name: $name,
            ty: ParamType::Bool,
            description: $desc,
            range: None,
            choices: &[],
            read_only: $ro,
            get: |$s| ParamValue::Bool($place),
            set: |$s, v| {
                $place = as_bool(v)?;
                Ok(())
            },
        }
    };
}

const KB_ANY: Range = Range::new(0.0, 1e10, "N/m (IDES) or N/m^3 (INES)");
const CB_ANY: Range = Range::new(0.0, 1e8, "N s/m^3 (IDES) or N s/m (INES)");

/// Every parameter, in the order `ros2 param list` shows them (sorted by name).
pub static PARAMS: &[ParamDef] = &[
    ParamDef {
        name: "absorber",
        ty: ParamType::String,
        description: "Absorber variant: original (no absorber), ines (inerter + cubic spring + linear damper) or ides (inerter + linear spring + displacement-modulated damper). Switching it alone resets kb and cb of both axles to the new kind's defaults (their units differ); set them in the same atomic request to choose others.",
        range: None,
        choices: &["original", "ines", "ides"],
        read_only: false,
        get: |s| ParamValue::String(s.params.kind.name().to_string()),
        set: |s, v| {
            let kind: AbsorberKind = as_str(v)?.parse()?;
            if kind != s.params.kind {
                let d = kind.default_params();
                for a in [&mut s.params.front, &mut s.params.rear] {
                    a.kb = d.kb;
                    a.cb = d.cb;
                }
                s.params.kind = kind;
            }
            Ok(())
        },
    },
    double!("actuator_timeout_s", "Actuator force falls back to zero when no ActuatorForce arrived for this long, s (0: hold forever).", run_limits::ACTUATOR_TIMEOUT_S, false, |s| s.actuator_timeout_s),
    double!("front.b", "Front absorber inertance b, kg (SPEC 3 default 200).", phys::B, false, |s| s.params.front.b),
    double!("front.c", "Front suspension damping cf, N s/m.", phys::C, true, |s| s.params.vehicle.front.c),
    double!("front.cb", "Front absorber damping cb: IDES D^2-modulated, N s/m^3, range [0, 1e8]; INES linear, N s/m, range [0, 1e5].", CB_ANY, false, |s| s.params.front.cb),
    double!("front.k", "Front suspension stiffness kf, N/m.", phys::K, true, |s| s.params.vehicle.front.k),
    double!("front.kb", "Front absorber stiffness kb: IDES linear, N/m, range [0, 1e6]; INES cubic, N/m^3, range [0, 1e10].", KB_ANY, false, |s| s.params.front.kb),
    double!("front.kt", "Front tire stiffness ktf, N/m.", phys::KT, true, |s| s.params.vehicle.front.kt),
    double!("front.mu", "Front unsprung mass muf, kg.", phys::MU, true, |s| s.params.vehicle.front.mu),
    double!("publish_rate_hz", "Rate of metrics and state messages, Hz (at most rate_hz).", run_limits::PUBLISH_RATE_HZ, false, |s| s.publish_rate_hz),
    double!("rate_hz", "Integration rate of the fixed-step loop, Hz (step 1/rate_hz).", run_limits::RATE_HZ, false, |s| s.rate_hz),
    double!("real_time_factor", "In sim time: simulated seconds per wall second; 0 runs as fast as possible.", run_limits::REAL_TIME_FACTOR, false, |s| s.real_time_factor),
    double!("rear.b", "Rear absorber inertance b, kg (SPEC 3 default 200).", phys::B, false, |s| s.params.rear.b),
    double!("rear.c", "Rear suspension damping cr, N s/m.", phys::C, true, |s| s.params.vehicle.rear.c),
    double!("rear.cb", "Rear absorber damping cb: IDES D^2-modulated, N s/m^3, range [0, 1e8]; INES linear, N s/m, range [0, 1e5].", CB_ANY, false, |s| s.params.rear.cb),
    double!("rear.k", "Rear suspension stiffness kr, N/m.", phys::K, true, |s| s.params.vehicle.rear.k),
    double!("rear.kb", "Rear absorber stiffness kb: IDES linear, N/m, range [0, 1e6]; INES cubic, N/m^3, range [0, 1e10].", KB_ANY, false, |s| s.params.rear.kb),
    double!("rear.kt", "Rear tire stiffness ktr, N/m.", phys::KT, true, |s| s.params.vehicle.rear.kt),
    double!("rear.mu", "Rear unsprung mass mur, kg.", phys::MU, true, |s| s.params.vehicle.rear.mu),
    boolean!("record.enabled", "Record everything published and received to MCAP.", true, |s| s.record_enabled),
    ParamDef {
        name: "record.path",
        ty: ParamType::String,
        description: "MCAP file to record to; empty: recordings/half_car_<UTC time>.mcap.",
        range: None,
        choices: &[],
        read_only: true,
        get: |s| ParamValue::String(s.record_path.clone()),
        set: |s, v| {
            s.record_path = as_str(v)?;
            Ok(())
        },
    },
    double!("rms_window_s", "Length of the sliding RMS window in metrics, s.", run_limits::RMS_WINDOW_S, false, |s| s.rms_window_s),
    double!("road.amplitude", "Harmonic road amplitude A, m.", run_limits::AMPLITUDE, false, |s| s.road.amplitude),
    ParamDef {
        name: "road.file",
        ty: ParamType::String,
        description: "Road file replayed when road.source is file: a CSV (columns t [s], zf [m], optional zr [m]) or an MCAP recording of this node (its road channel).",
        range: None,
        choices: &[],
        read_only: false,
        get: |s| ParamValue::String(s.road.file.clone()),
        set: |s, v| {
            s.road.file = as_str(v)?;
            Ok(())
        },
    },
    double!("road.frequency", "Harmonic road frequency, Hz.", run_limits::FREQUENCY, false, |s| s.road.frequency),
    double!("road.gq_n0", "ISO 8608 roughness Gq(n0) at n0 = 0.1 1/m, m^3. Class geometric means (1e-6 m^3): A 16, B 64, C 256, D 1024, E 4096, F 16384, G 65536, H 262144. Default 64e-6 is the study's value, which it calls class C but is the class B mean.", road_limits::GQ_N0, false, |s| s.road.gq_n0),
    double!("road.n_min", "Lower cut-off spatial frequency n_min of the ISO 8608 shaping filter, 1/m.", road_limits::N_MIN, false, |s| s.road.n_min),
    ParamDef {
        name: "road.seed",
        ty: ParamType::Integer,
        description: "Seed of the random road; the same seed, speed and rate give the same road.",
        range: Some(run_limits::SEED),
        choices: &[],
        read_only: false,
        get: |s| ParamValue::Integer(s.road.seed),
        set: |s, v| {
            s.road.seed = as_i64(v)?;
            Ok(())
        },
    },
    ParamDef {
        name: "road.source",
        ty: ParamType::String,
        description: "Road source: iso8608 (generated random road), harmonic (A cos(2 pi f t)), topic (RoadProfile messages on the road topic) or file (replay road.file).",
        range: None,
        choices: &RoadSource::NAMES,
        read_only: false,
        get: |s| ParamValue::String(s.road.source.name().to_string()),
        set: |s, v| {
            s.road.source = as_str(v)?.parse()?;
            Ok(())
        },
    },
    boolean!("sim_time", "Run on simulated time and publish /clock (paced by real_time_factor) instead of following the wall clock.", true, |s| s.sim_time),
    double!("speed", "Vehicle speed v, m/s: sets the rear-wheel delay (lf+lr)/v and the ISO road spectrum.", road_limits::SPEED, false, |s| s.speed),
    double!("status_period_s", "Period of the one-line status on stderr and /rosout, s (0: off).", run_limits::STATUS_PERIOD_S, false, |s| s.status_period_s),
    double!("stop_after_s", "Stop the node after this much simulated time, s (0: run until stopped).", run_limits::STOP_AFTER_S, true, |s| s.stop_after_s),
    double!("vehicle.g", "Gravity g, m/s^2 (static loads only).", phys::G, true, |s| s.params.vehicle.g),
    double!("vehicle.i_phi", "Body pitch inertia I_phi, kg m^2.", phys::I_PHI, true, |s| s.params.vehicle.i_phi),
    double!("vehicle.lf", "Centre of mass to front axle lf, m.", phys::ARM, true, |s| s.params.vehicle.lf),
    double!("vehicle.lr", "Centre of mass to rear axle lr, m.", phys::ARM, true, |s| s.params.vehicle.lr),
    double!("vehicle.ms", "Sprung (body) mass ms, kg.", phys::MS, true, |s| s.params.vehicle.ms),
];

/// Look a parameter up by name.
pub fn find(name: &str) -> Option<&'static ParamDef> {
    PARAMS.iter().find(|p| p.name == name)
}

/// How strictly types are matched.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Typing {
    /// Files and `-p`: an integer is accepted for a double.
    Lenient,
    /// `ros2 param set`: the type must match, as in rclcpp.
    Strict,
}

/// Apply `changes` to a copy of `current` and validate the result. On success the new
/// settings are returned; on failure `current` is untouched and the error says which
/// parameter failed and why. `running` refuses read-only parameters.
pub fn apply(
    current: &PlantSettings,
    changes: &[(String, ParamValue)],
    typing: Typing,
    running: bool,
) -> Result<PlantSettings, SetError> {
    let mut next = current.clone();
    // `absorber` first, so that kb/cb given in the same batch win over its defaults.
    let mut ordered: Vec<&(String, ParamValue)> = changes.iter().collect();
    ordered.sort_by_key(|(n, _)| n != "absorber");
    for (name, value) in ordered {
        let def = find(name).ok_or_else(|| SetError::Unknown(name.clone()))?;
        if running && def.read_only {
            return Err(SetError::ReadOnly(name.clone()));
        }
        let type_ok = value.type_of() == def.ty
            || (typing == Typing::Lenient && def.ty == ParamType::Double && value.type_of() == ParamType::Integer);
        if !type_ok {
            return Err(SetError::WrongType {
                name: name.clone(),
                expected: def.ty.name(),
                got: value.type_of().name(),
                value: value.to_string(),
            });
        }
        if let (ParamType::Double, Some(r), Ok(x)) = (def.ty, def.range, as_f64(value)) {
            r.check(name, x).map_err(|e| SetError::Invalid(e.to_string()))?;
        }
        (def.set)(&mut next, value).map_err(|e| SetError::Invalid(format!("{name}: {e}")))?;
    }
    next.validate().map_err(|e| SetError::Invalid(e.to_string()))?;
    Ok(next)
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
        let s = PlantSettings::default();
        for p in PARAMS {
            let v = (p.get)(&s);
            assert_eq!(v.type_of(), p.ty, "{}", p.name);
            let back = apply(&s, &[(p.name.to_string(), v.clone())], Typing::Strict, false)
                .unwrap_or_else(|e| panic!("{}: {e}", p.name));
            assert_eq!((p.get)(&back), v, "{}", p.name);
        }
    }
}
