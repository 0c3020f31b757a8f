//! Stability of a periodic solution by its Floquet multipliers: the eigenvalues of the
//! monodromy matrix, built column by column from one period of time integration of the
//! model itself (central differences of the flow map, integrated with the project's sub-stepped
//! RK4). The periodic state comes from the harmonic balance; its truncation error shifts the
//! multipliers by far less than the margin that decides stability here.

use crate::integrate::{self, IntegrationError, OdeSystem};
use nalgebra::DMatrix;

/// Floquet multipliers of the first `active` states (the rest are inert padding, e.g. the
/// absent absorber nodes of the original variant).
#[derive(Clone, Debug, PartialEq)]
pub struct Floquet {
    /// Largest multiplier modulus.
    pub max_modulus: f64,
    /// Stable when every multiplier lies inside the unit circle (with a margin for the
    /// finite-difference and truncation error).
    pub stable: bool,
}

/// Threshold above 1 on |mu| from which a solution is called unstable.
pub const UNSTABLE_MARGIN: f64 = 1e-4;

/// Outer steps per period; `integrate::advance` sub-steps each as the system's rate needs.
const STEPS_PER_PERIOD: usize = 128;

fn flow<const N: usize, S: OdeSystem<N>>(sys: &S, x0: &[f64; N], period: f64) -> Result<[f64; N], IntegrationError> {
    let h = period / STEPS_PER_PERIOD as f64;
    let mut x = *x0;
    for k in 0..STEPS_PER_PERIOD {
        integrate::advance(sys, k as f64 * h, &mut x, h)?;
    }
    Ok(x)
}

/// Monodromy over `[0, period]` from `x0` (the state of the periodic solution at `t = 0`),
/// restricted to the first `active` states; `scale` sets the perturbation size.
pub fn floquet<const N: usize, S: OdeSystem<N>>(
    sys: &S,
    x0: &[f64; N],
    period: f64,
    active: usize,
    scale: f64,
) -> Result<Floquet, IntegrationError> {
    let mut m = DMatrix::zeros(active, active);
    for j in 0..active {
        let eps = 1e-6 * (scale + x0[j].abs());
        let (mut xp, mut xm) = (*x0, *x0);
        xp[j] += eps;
        xm[j] -= eps;
        let (fp, fm) = (flow(sys, &xp, period)?, flow(sys, &xm, period)?);
        for i in 0..active {
            m[(i, j)] = (fp[i] - fm[i]) / (2.0 * eps);
        }
    }
    let max_modulus = m.complex_eigenvalues().iter().fold(0.0f64, |a, z| a.max(z.norm()));
    Ok(Floquet { max_modulus, stable: max_modulus < 1.0 + UNSTABLE_MARGIN })
}
