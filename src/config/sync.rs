//! How the plant keeps time with the nodes around it (`sync.*`): free running (on the wall clock
//! or sim time, inputs taken when they come) or in lockstep with a controller (sim time in
//! control periods, each integrated only once its inputs, stamped with the period's start, came).

use crate::validation::{ChoiceError, ParamError, Range};
use std::str::FromStr;

/// `sync.mode`: free running or in lockstep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SyncMode {
    /// Paced on the wall clock or sim time; inputs are applied when they arrive.
    Free,
    /// Sim time in periods of `sync.period_s`; period k is integrated with the inputs stamped
    /// with its start.
    Lockstep,
}

crate::named_choice!(SyncMode, "sync mode", { Free => "free", Lockstep => "lockstep" });

/// `sync.inputs`: what a lockstep period waits for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SyncInputs {
    /// An `ActuatorForce` stamped with the period's start.
    pub actuator: bool,
    /// A road sample stamped at (or after) the period's start (needs `road.source` topic).
    pub road: bool,
}

impl SyncInputs {
    /// The values `sync.inputs` takes (comma separated, in any order).
    pub const NAMES: [&'static str; 3] = ["actuator", "road", "actuator,road"];

    pub fn name(self) -> &'static str {
        match (self.actuator, self.road) {
            (true, true) => "actuator,road",
            (false, true) => "road",
            _ => "actuator",
        }
    }
}

impl FromStr for SyncInputs {
    type Err = ChoiceError;
    fn from_str(s: &str) -> Result<Self, ChoiceError> {
        let mut out = SyncInputs { actuator: false, road: false };
        for item in s.split(',').map(str::trim) {
            match item {
                "actuator" if !out.actuator => out.actuator = true,
                "road" if !out.road => out.road = true,
                _ => return Err(ChoiceError::new("sync input list", s, &SyncInputs::NAMES)),
            }
        }
        Ok(out)
    }
}

/// The `sync.*` settings.
#[derive(Clone, Debug, PartialEq)]
pub struct SyncSettings {
    pub mode: SyncMode,
    /// Control period in lockstep, s: a whole number of integration steps.
    pub period_s: f64,
    pub inputs: SyncInputs,
    /// Wall time a lockstep period waits for its inputs before it says it is stalled, s.
    pub timeout_s: f64,
}

impl Default for SyncSettings {
    fn default() -> Self {
        SyncSettings { mode: SyncMode::Free, period_s: 0.001, inputs: SyncInputs { actuator: true, road: false }, timeout_s: 1.0 }
    }
}

pub mod limits {
    use super::Range;
    pub const PERIOD_S: Range = Range::new(1e-4, 10.0, "s");
    pub const TIMEOUT_S: Range = Range::new(0.001, 3600.0, "s");
}

/// Integration steps in a control period of `period_s` at `rate_hz`, if it is a whole number.
pub fn steps_per_period(period_s: f64, rate_hz: f64) -> Option<u64> {
    let n = period_s * rate_hz;
    let whole = n.round();
    (whole >= 1.0 && (n - whole).abs() <= 1e-6 * whole).then_some(whole as u64)
}

impl SyncSettings {
    /// The ranges, and a lockstep period of whole steps.
    pub fn validate(&self, rate_hz: f64) -> Result<(), ParamError> {
        limits::PERIOD_S.check("sync.period_s", self.period_s)?;
        limits::TIMEOUT_S.check("sync.timeout_s", self.timeout_s)?;
        if self.mode == SyncMode::Lockstep && steps_per_period(self.period_s, rate_hz).is_none() {
            return Err(ParamError::new(
                "sync.period_s",
                self.period_s,
                format!("a whole number of integration steps of 1/rate_hz = {} s in lockstep", 1.0 / rate_hz),
            ));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn periods_are_whole_numbers_of_steps() {
        assert_eq!(steps_per_period(0.001, 1000.0), Some(1));
        assert_eq!(steps_per_period(0.01, 1000.0), Some(10));
        assert_eq!(steps_per_period(0.001, 3000.0), Some(3));
        assert_eq!(steps_per_period(0.0015, 1000.0), None);
        assert_eq!(steps_per_period(0.0001, 1000.0), None, "less than one step");
        let mut s = SyncSettings { mode: SyncMode::Lockstep, ..Default::default() };
        s.period_s = 0.0025;
        let e = s.validate(1000.0).unwrap_err().to_string();
        assert!(e.contains("sync.period_s = 0.0025") && e.contains("whole number"), "{e}");
        s.mode = SyncMode::Free;
        assert!(s.validate(1000.0).is_ok(), "free running does not step in periods");
    }

    use crate::config::PlantSettings;

    #[test]
    fn lockstep_implies_sim_time_and_refuses_what_it_cannot_run_with() {
        use crate::config::table::{apply, Typing};
        use crate::config::ParamValue::{Bool, Double, String as Str};
        let set = |p: &[(&str, crate::config::ParamValue)]| {
            let p: Vec<(std::string::String, crate::config::ParamValue)> = p.iter().map(|(n, v)| (n.to_string(), v.clone())).collect();
            apply(&PlantSettings::default(), &p, Typing::Strict, false)
        };
        let lockstep = || ("sync.mode", Str("lockstep".into()));
        let s = set(&[lockstep()]).unwrap();
        assert!(s.sim_time && s.sync.mode == SyncMode::Lockstep);
        let e = set(&[lockstep(), ("use_sim_time", Bool(false))]).unwrap_err().to_string();
        assert!(e.contains("runs in sim time"), "{e}");
        let e = set(&[lockstep(), ("sync.inputs", Str("road".into()))]).unwrap_err().to_string();
        assert!(e.contains("road.source = topic"), "{e}");
        assert!(set(&[lockstep(), ("sync.inputs", Str("road".into())), ("road.source", Str("topic".into()))]).is_ok());
        let e = set(&[lockstep(), ("rate_hz", Double(300.0))]).unwrap_err().to_string();
        assert!(e.contains("whole number"), "{e}");
        let e = set(&[("sync.mode", Str("fast".into()))]).unwrap_err().to_string();
        assert!(e.contains("free, lockstep"), "{e}");
    }

    #[test]
    fn input_lists_parse_in_any_order_and_refuse_the_rest() {
        assert_eq!("road, actuator".parse::<SyncInputs>().unwrap(), SyncInputs { actuator: true, road: true });
        assert_eq!("road".parse::<SyncInputs>().unwrap().name(), "road");
        for bad in ["", "actuator,actuator", "force", "road,"] {
            let e = bad.parse::<SyncInputs>().unwrap_err().to_string();
            assert!(e.contains("actuator,road"), "{bad}: {e}");
        }
    }
}
