//! Time-domain reference for the harmonic balance (the study's Fig. 5 check): integrate the
//! model on the exact harmonic road until the response is periodic, then take the first
//! harmonic over one whole period.
//!
//! Accuracy: `STEPS_PER_PERIOD = 256` outer steps per forcing period (RK4, sub-stepped further
//! by `integrate::advance` wherever a fast mode needs it). At the forcing frequency
//! `w h = 2 pi/256 = 0.025`, so RK4's relative error on the driven response is of order
//! `(w h)^4/120 ~ 3e-9`; the projection on whole periods of uniformly spaced samples is exact
//! for every harmonic below 255. Transients are integrated out until their geometric estimate of
//! what is left falls below `1e-8` of the amplitude. Together: far below the 0.1 % bar.

use super::hbm::HalfCarHarmonic;
use super::{first_harmonic_amplitudes, state_at_zero};
use crate::integrate;
use crate::physics::N_STATES;
use std::f64::consts::PI;

pub const STEPS_PER_PERIOD: usize = 256;
/// Relative size of the remaining transient at which the response counts as periodic.
pub const SETTLE_TOL: f64 = 1e-8;
/// Relative period-to-period change that is rounding, not transient.
const ROUNDING_FLOOR: f64 = 1e-11;

/// Steady state of the half-car found by time integration.
#[derive(Clone, Debug, PartialEq)]
pub struct TimeDomainResult {
    pub f_hz: f64,
    pub coords: Vec<f64>,
    pub indicators: [f64; 6],
    /// Simulated time until the response was periodic, s.
    pub settled_after: f64,
}

/// First-harmonic coefficients `(C, S)` of each coordinate over one period integrated from
/// `x`, which is advanced by that period.
fn one_period(sys: &HalfCarHarmonic, x: &mut [f64; N_STATES], t0: f64, omega: f64, nc: usize) -> Result<(Vec<f64>, Vec<f64>), String> {
    let ode = sys.plant.driven_by(|t| sys.inputs(omega, omega * t));
    let h = 2.0 * PI / omega / STEPS_PER_PERIOD as f64;
    let (mut c, mut s) = (vec![0.0; nc], vec![0.0; nc]);
    for k in 0..STEPS_PER_PERIOD {
        let th = 2.0 * PI * k as f64 / STEPS_PER_PERIOD as f64;
        let (sn, cs) = th.sin_cos();
        for j in 0..nc {
            let q = x[super::linear::POS[j]];
            c[j] += 2.0 / STEPS_PER_PERIOD as f64 * q * cs;
            s[j] += 2.0 / STEPS_PER_PERIOD as f64 * q * sn;
        }
        integrate::advance(&ode, t0 + k as f64 * h, x, h).map_err(|e| e.to_string())?;
    }
    Ok((c, s))
}

/// Integrate from the harmonic state `(basis, y)` (e.g. a first-harmonic solution, which only
/// shortens the transient) until periodic, at most `max_time` s. Each period starts at phase 0.
pub fn steady_state(
    sys: &HalfCarHarmonic,
    start: (&super::hbm::Basis, &[f64]),
    f_hz: f64,
    max_time: f64,
) -> Result<TimeDomainResult, String> {
    let omega = 2.0 * PI * f_hz;
    let period = 1.0 / f_hz;
    let nc = super::hbm::HarmonicSystem::n_coords(sys);
    let (q, v) = state_at_zero(start.0, start.1, nc, sys.amplitude, omega);
    let mut x = sys.state(&q, &v);
    let mut t = 0.0;
    let mut prev: Option<Vec<f64>> = None;
    let mut prev_change: Option<f64> = None;
    let mut periods = 0u64;
    // A transient beating against the forcing can look settled for a period or two: require
    // the criterion on several consecutive periods.
    let mut settled = 0;
    while t < max_time {
        let (c, s) = one_period(sys, &mut x, t, omega, nc)?;
        periods += 1;
        t = periods as f64 * period;
        let cur: Vec<f64> = c.iter().chain(&s).cloned().collect();
        let size = cur.iter().fold(0.0f64, |m, v| m.max(v.abs())).max(1e-300);
        if let Some(p) = &prev {
            let change = cur.iter().zip(p).fold(0.0f64, |m, (a, b)| m.max((a - b).abs())) / size;
            if let Some(pc) = prev_change {
                // Geometric tail of a decaying transient: remaining ~ change * rho / (1 - rho).
                let rho = (change / pc.max(1e-300)).min(0.999_999);
                // Below ROUNDING_FLOOR the period-to-period change is rounding noise, whose ratio
                // says nothing about a transient.
                let remaining = if change < ROUNDING_FLOOR { 0.0 } else { change * rho / (1.0 - rho) };
                settled = if remaining < SETTLE_TOL && change < SETTLE_TOL { settled + 1 } else { 0 };
                if settled >= 5 {
                    let (coords, indicators) = first_harmonic_amplitudes(sys, &c, &s, omega);
                    return Ok(TimeDomainResult { f_hz, coords, indicators, settled_after: t });
                }
            }
            prev_change = Some(change);
        }
        prev = Some(cur);
    }
    Err(format!("the response at {f_hz} Hz did not settle to a periodic one within {max_time} s"))
}
