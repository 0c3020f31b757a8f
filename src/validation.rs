//! The validation vocabulary every parameterised module shares: allowed ranges with units,
//! and the errors that name what was refused and what is allowed. A leaf: it imports nothing
//! of the crate, so the model (physics, road, ...) and every layer above can use it.

use std::fmt;

/// A closed interval of allowed values with its unit, for messages and ROS descriptors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Range {
    pub min: f64,
    pub max: f64,
    pub unit: &'static str,
}

impl Range {
    pub const fn new(min: f64, max: f64, unit: &'static str) -> Self {
        Range { min, max, unit }
    }

    /// Check `value` against the range, naming `name` in the error.
    pub fn check(&self, name: &str, value: f64) -> Result<(), ParamError> {
        if !value.is_finite() {
            return Err(ParamError::new(name, value, format!("a finite number in {self}")));
        }
        if value < self.min || value > self.max {
            return Err(ParamError::new(name, value, self.to_string()));
        }
        Ok(())
    }

    /// [`Range::check`], where 0 is allowed as well (it means "off").
    pub fn check_or_zero(&self, name: &str, value: f64) -> Result<(), ParamError> {
        if value == 0.0 {
            return Ok(());
        }
        self.check(name, value)
            .map_err(|_| ParamError::new(name, value, format!("0 (off) or a number in {self}")))
    }

    /// Whether `value` lies in the range (finite and within the bounds).
    pub fn contains(&self, value: f64) -> bool {
        value.is_finite() && value >= self.min && value <= self.max
    }
}

impl fmt::Display for Range {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "[{}, {}] {}", self.min, self.max, self.unit)
    }
}

/// A refused parameter value: which parameter, what value, what is allowed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{name} = {value} is not allowed: expected {allowed}")]
pub struct ParamError {
    pub name: String,
    pub value: f64,
    pub allowed: String,
}

impl ParamError {
    pub fn new(name: &str, value: f64, allowed: impl Into<String>) -> Self {
        ParamError { name: name.to_string(), value, allowed: allowed.into() }
    }
}

/// A name that is not one of a fixed set (an absorber kind, a road source, an SDOF type).
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} '{got}': allowed are {}", allowed.join(", "))]
pub struct ChoiceError {
    /// What was being named, e.g. `absorber`, `road source`.
    pub what: &'static str,
    pub got: String,
    pub allowed: &'static [&'static str],
}

impl ChoiceError {
    pub fn new(what: &'static str, got: &str, allowed: &'static [&'static str]) -> Self {
        ChoiceError { what, got: got.to_string(), allowed }
    }
}

/// The names of a choice parameter's variants, written once: `NAMES` (in declaration order),
/// `name()`, `Display`, and a `FromStr` that takes each name or alias in any ASCII case and
/// refuses anything else with a [`ChoiceError`] listing the names.
///
/// ```
/// #[derive(Clone, Copy, Debug, PartialEq)]
/// enum Side { Front, Rear }
/// half_car::named_choice!(Side, "side", { Front => "front" | "f", Rear => "rear" });
/// assert_eq!("F".parse::<Side>().unwrap(), Side::Front);
/// assert_eq!(Side::NAMES, ["front", "rear"]);
/// assert_eq!("up".parse::<Side>().unwrap_err().to_string(), "unknown side 'up': allowed are front, rear");
/// ```
#[macro_export]
macro_rules! named_choice {
    ($ty:ident, $what:literal, { $($variant:ident => $name:literal $(| $alias:literal)*),+ $(,)? }) => {
        impl $ty {
            /// Names, in the order the variants are declared.
            pub const NAMES: [&'static str; [$($name),+].len()] = [$($name),+];

            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name,)+
                }
            }
        }

        impl ::std::fmt::Display for $ty {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str(self.name())
            }
        }

        impl ::std::str::FromStr for $ty {
            type Err = $crate::validation::ChoiceError;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                $(
                    if s.eq_ignore_ascii_case($name) $(|| s.eq_ignore_ascii_case($alias))* {
                        return Ok($ty::$variant);
                    }
                )+
                Err($crate::validation::ChoiceError::new($what, s, &$ty::NAMES))
            }
        }
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn messages_name_the_value_and_what_is_allowed() {
        let r = Range::new(0.1, 5000.0, "kg");
        assert_eq!(r.check("front.b", -1.0).unwrap_err().to_string(), "front.b = -1 is not allowed: expected [0.1, 5000] kg");
        assert!(r.check("front.b", f64::NAN).unwrap_err().to_string().contains("a finite number in [0.1, 5000] kg"));
        assert!(r.check("front.b", 200.0).is_ok() && r.contains(0.1) && !r.contains(f64::INFINITY));
        let e = ChoiceError::new("absorber", "magic", &["original", "ines", "ides"]);
        assert_eq!(e.to_string(), "unknown absorber 'magic': allowed are original, ines, ides");
    }
}
