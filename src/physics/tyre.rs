//! Tyre contact (docs/model.md section 2 and the unilateral-tyre section): the study's tyre is a
//! linear spring that never leaves the road; the unilateral tyre carries no load once the
//! wheel has left it.
//!
//! In coordinates about static equilibrium the tyre term of the wheel equation is
//! `Ft = kt (zu - zr)` (linear). The contact force is the static wheel load minus it,
//! `N = F_static - Ft`; a road can only push, so the unilateral tyre has `N >= 0`:
//! `Ft = min(kt (zu - zr), F_static)`, with `F_static = (mu + ms_i) g` (the axle's static
//! share, docs/model.md section 8). While a wheel is off the road it is pulled down by its
//! weight and the suspension's static preload, `F_static` together.

use serde::{Deserialize, Serialize};

/// How the tyre meets the road.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TyreContact {
    /// The study's tyre: a linear spring, always in contact (it pulls the wheel down when the
    /// dynamic load exceeds the static one).
    #[default]
    Linear,
    /// No tension: a lifted wheel carries no load.
    Unilateral,
}

crate::named_choice!(TyreContact, "tyre.contact", { Linear => "linear", Unilateral => "unilateral" });

/// The tyre term `Ft` of the wheel equation for a tyre spring force `kt (zu - zr)` and the
/// largest value the contact allows (`F_static`, or infinity for the linear tyre). Written as a
/// select so that the lane kernel can do the same in vector registers, with the same bits; a NaN
/// force stays NaN.
#[inline(always)]
pub fn tyre_term(spring: f64, cap: f64) -> f64 {
    if cap < spring { cap } else { spring }
}

/// Potential energy stored in the tyre (and, once lifted, the work of the static load) at a
/// deflection `d = zu - zr` about equilibrium, J: `kt d^2 / 2` up to the lift point
/// `d0 = cap / kt`, then rising linearly with slope `cap`.
pub fn tyre_potential(kt: f64, d: f64, cap: f64) -> f64 {
    let d0 = cap / kt;
    if d <= d0 { 0.5 * kt * d * d } else { 0.5 * kt * d0 * d0 + cap * (d - d0) }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse_and_bad_ones_are_refused() {
        for c in [TyreContact::Linear, TyreContact::Unilateral] {
            assert_eq!(c.name().parse::<TyreContact>().unwrap(), c);
        }
        let e = "sticky".parse::<TyreContact>().unwrap_err().to_string();
        assert!(e.contains("tyre.contact") && e.contains("linear, unilateral"), "{e}");
    }

    /// The potential is the integral of the tyre term: its difference quotient is the force on
    /// both sides of the lift point, and the linear tyre (infinite cap) is `kt d^2 / 2`.
    #[test]
    fn potential_is_the_integral_of_the_force() {
        let (kt, cap) = (2e5, 4000.0);
        for d in [-0.05, -0.001, 0.0, 0.01, 0.0199, 0.0201, 0.03, 0.2] {
            let h = 1e-7;
            let slope = (tyre_potential(kt, d + h, cap) - tyre_potential(kt, d - h, cap)) / (2.0 * h);
            assert!((slope - tyre_term(kt * d, cap)).abs() < 1e-3, "{d}: {slope} vs {}", tyre_term(kt * d, cap));
            assert_eq!(tyre_potential(kt, d, f64::INFINITY), 0.5 * kt * d * d);
        }
        assert_eq!(tyre_term(f64::NAN, cap).to_bits(), f64::NAN.to_bits());
        assert_eq!(tyre_term(1e9, f64::INFINITY), 1e9);
    }
}
