//! Transmissibility from the road height under the front wheel to the six indicators of model
//! section 5: the closed form of the linear model (the original variant's transfer function,
//! model section 6.1), and its estimate from a random-road run by leakage-corrected Welch H1 with coherence
//! (`metrics::spectrum`). For the original variant the two must agree where the coherence is
//! high; for IDES/INES the closed form is the model with the branch forces removed, and the
//! difference is the absorber's (nonlinear) contribution.
//!
//! The rear wheel sees the front's road `delay = (lf + lr)/v` later (model section 4.3), so the
//! transfer from the front road height includes the rear path: `H = H_f + H_r e^{-j w delay}`.

use super::linear::{road_phasors, transfer_response, LinearParts};
use crate::metrics::spectrum::{SpectrumError, Transfer, Welch};
use crate::metrics::Indicators;
use crate::physics::{HalfCar, HalfCarInputs, HalfCarParams, TyreContact, N_STATES};

/// Indicator phasors per metre of front road height at `f_hz` (units of each indicator per m).
/// The indicators are linear in state, derivative and road for the linear tyre, so the phasor is
/// the model's own `indicators` of the real part plus j times that of the imaginary part.
pub fn closed_form(params: &HalfCarParams, f_hz: f64, delay: f64) -> [(f64, f64); 6] {
    let mut p = *params;
    p.vehicle.tyre = TyreContact::Linear;
    let plant = HalfCar::new(p);
    let parts = LinearParts::of(&plant);
    let omega = 2.0 * std::f64::consts::PI * f_hz;
    let x = transfer_response(&parts, 1.0, omega, delay);
    let u = road_phasors(1.0, omega, delay);
    // dX = j w X on the active states (the rest stay 0).
    let part = |f: &dyn Fn(nalgebra::Complex<f64>) -> f64| {
        let xs: [f64; N_STATES] = std::array::from_fn(|i| f(x[i]));
        let dx: [f64; N_STATES] = std::array::from_fn(|i| f(x[i] * nalgebra::Complex::new(0.0, omega)));
        let inputs = HalfCarInputs { road: [f(u[0]), f(u[1])], actuator: [0.0; 2] };
        plant.indicators(&xs, &dx, &inputs).to_array()
    };
    let (re, im) = (part(&|c| c.re), part(&|c| c.im));
    std::array::from_fn(|j| (re[j], im[j]))
}

/// Decay times of the slowest mode the segment must hold, beside the rear delay: the impulse
/// response is down to `e^-8` (3e-4) within a segment.
pub const DECAY_TIMES_PER_SEGMENT: f64 = 8.0;

/// Slowest decay time of the linear model (branch forces removed, as `closed_form`), s:
/// `1 / min(-Re(lambda))` over the eigenvalues of its state matrix.
pub fn slowest_decay(params: &HalfCarParams) -> f64 {
    let parts = LinearParts::of(&HalfCar::new(*params));
    let n = parts.n_states;
    let m = nalgebra::DMatrix::from_fn(n, n, |r, c| parts.l[r][c]);
    let rate = m.complex_eigenvalues().iter().map(|e| -e.re).fold(f64::INFINITY, f64::min);
    1.0 / rate
}

/// Welch segment length, samples at `fs`, for the transmissibility at `speed`: the next power of
/// two above `DECAY_TIMES_PER_SEGMENT` slowest decay times plus the rear delay `(lf + lr)/v`
/// (8192 at 1 kHz for the original variant: decay 0.84 s, delay 0.19 s at 15 m/s).
pub fn segment_length(params: &HalfCarParams, speed: f64, fs: f64) -> usize {
    let span = DECAY_TIMES_PER_SEGMENT * slowest_decay(params) + params.vehicle.wheelbase() / speed;
    ((span * fs).ceil() as usize).next_power_of_two().max(4)
}

/// Leakage-corrected Welch H1 (`metrics::spectrum::Welch::transfer_corrected`) and coherence from
/// the front road height `road` to each indicator series (`outputs` sample by sample, as long as
/// `road`), at the sampling rate `fs`: Hann segments of `nperseg`, 75 % overlap. Plain H1 is
/// biased low by the window's smoothing of `H` where its phase turns fast (the body modes' group
/// delay, up to 0.84 s, and the rear path's 0.19 s; docs/comfort.md).
pub fn estimate(road: &[f64], outputs: &[Indicators], fs: f64, nperseg: usize) -> Result<Vec<Transfer>, SpectrumError> {
    let welch = Welch::new(fs, nperseg)?.overlapping(3 * nperseg / 4)?;
    (0..6)
        .map(|j| {
            let y: Vec<f64> = outputs.iter().map(|s| s.to_array()[j]).collect();
            welch.transfer_corrected(road, &y)
        })
        .collect()
}
