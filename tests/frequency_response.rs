//! Harmonic balance, continuation and stability against independent truths: the exact
//! transfer function of the linear variant, finite differences of the model, long time-domain
//! runs, and the series-commutation identity of SPEC 7.

use half_car::frequency_response::continuation::{self, ContinuationOptions, Problem};
use half_car::frequency_response::hbm::{Basis, FirstHarmonic, HalfCarHarmonic, HarmonicSystem, Hbm};
use half_car::frequency_response::linear::{transfer_response, LinearParts, POS};
use half_car::frequency_response::{self as fr, reference, sdof, HalfCarProblem};
use half_car::physics::sdof::{SdofParams, SdofType};
use half_car::physics::{AbsorberKind, HalfCar, HalfCarInputs, HalfCarParams, N_STATES};
use std::f64::consts::PI;

fn plant(kind: AbsorberKind) -> HalfCar {
    HalfCar::new(HalfCarParams::defaults(kind))
}

fn max_abs(v: impl IntoIterator<Item = f64>) -> f64 {
    v.into_iter().fold(0.0, |m, x| m.max(x.abs()))
}

#[test]
fn original_hbm_equals_its_transfer_function() {
    let sys = HalfCarHarmonic::new(plant(AbsorberKind::Original), 0.04, 15.0);
    let opts = ContinuationOptions::default();
    for f in [0.3, 1.0, 1.3, 4.0, 9.7, 17.0] {
        let omega = 2.0 * PI * f;
        let x = transfer_response(&sys.parts, 1.0, omega, sys.delay);
        let exact: Vec<f64> = (0..4).flat_map(|c| [x[POS[c]].re, -x[POS[c]].im]).collect();
        let scale = max_abs(exact.iter().cloned());
        // Closed-form first harmonic.
        let closed = FirstHarmonic { sys: sys.clone() };
        let mut y = vec![0.0; closed.dim()];
        continuation::solve_fixed(&closed, &mut y, f, &opts).unwrap();
        let err = max_abs(y.iter().zip(&exact).map(|(a, b)| a - b));
        assert!(err < 1e-9 * scale, "closed form at {f} Hz: error {err:e}");
        // AFT with harmonics 0..3: the first harmonic is the transfer function, the rest vanish.
        let aft = Hbm::new(sys.clone(), Basis::new(3, false));
        let mut y = vec![0.0; aft.dim()];
        continuation::solve_fixed(&aft, &mut y, f, &opts).unwrap();
        let nb = aft.basis.len();
        let i1 = aft.basis.first();
        for c in 0..4 {
            for m in 0..nb {
                let want = if m == i1 { exact[2 * c] } else if m == i1 + 1 { exact[2 * c + 1] } else { 0.0 };
                let err = (y[c * nb + m] - want).abs();
                assert!(err < 1e-9 * scale, "AFT at {f} Hz, coordinate {c}, function {m}: error {err:e}");
            }
        }
    }
}

#[test]
fn transfer_function_matches_a_long_time_domain_run() {
    // Independent of the frequency-domain algebra: integrate the linear variant to steady state.
    let sys = HalfCarHarmonic::new(plant(AbsorberKind::Original), 0.04, 15.0);
    for f in [1.2, 8.0] {
        let zero = Basis::new(1, true);
        let r = reference::steady_state(&sys, (&zero, &[0.0; 8]), f, 500.0).unwrap();
        let x = transfer_response(&sys.parts, 0.04, 2.0 * PI * f, sys.delay);
        for c in 0..4 {
            let rel = (x[POS[c]].norm() - r.coords[c]).abs() / r.coords[c];
            assert!(rel < 1e-6, "{f} Hz coordinate {c}: relative difference {rel:e}");
        }
    }
}

#[test]
fn analytic_jacobian_matches_finite_differences_of_the_model() {
    for kind in [AbsorberKind::Ides, AbsorberKind::Ines] {
        let p = plant(kind);
        let parts = LinearParts::of(&p);
        let x: [f64; N_STATES] = std::array::from_fn(|i| 0.03 * ((i as f64 * 1.7).sin() + 0.2 * i as f64 - 0.9) * if i >= 4 { 5.0 } else { 1.0 });
        let u = HalfCarInputs { road: [0.01, -0.02], actuator: [0.0; 2] };
        let j = parts.jacobian(&p, &x);
        for c in 0..N_STATES {
            let h = 1e-6;
            let (mut xp, mut xm) = (x, x);
            xp[c] += h;
            xm[c] -= h;
            let (dp, dm) = (p.derivatives(&xp, &u), p.derivatives(&xm, &u));
            for r in 0..N_STATES {
                let fd = (dp[r] - dm[r]) / (2.0 * h);
                assert!((fd - j[r][c]).abs() < 1e-5 * (1.0 + fd.abs()), "{kind}: d{r}/dx{c} analytic {} fd {fd}", j[r][c]);
            }
        }
    }
}

#[test]
fn closed_form_first_harmonic_equals_aft_with_one_harmonic() {
    // AFT evaluates the model's branch law in time; the closed form uses SPEC 6's describing
    // functions. For the cubic laws with 8 samples both are exact: they must agree.
    for kind in [AbsorberKind::Ides, AbsorberKind::Ines] {
        let sys = HalfCarHarmonic::new(plant(kind), 0.04, 15.0);
        let closed = FirstHarmonic { sys: sys.clone() };
        let aft = Hbm::new(sys, Basis::new(1, true));
        let n = closed.dim();
        let y: Vec<f64> = (0..n).map(|i| 0.8 * (i as f64 * 0.77).cos() + 0.3).collect();
        let (mut r1, mut r2) = (vec![0.0; n], vec![0.0; n]);
        let (mut j1, mut j2) = (vec![0.0; n * n], vec![0.0; n * n]);
        for f in [0.7, 2.3, 11.0] {
            closed.jacobian(&y, f, &mut r1, &mut j1);
            aft.jacobian(&y, f, &mut r2, &mut j2);
            let scale = max_abs(r2.iter().cloned()).max(max_abs(j2.iter().cloned()));
            assert!(max_abs(r1.iter().zip(&r2).map(|(a, b)| a - b)) < 1e-11 * scale, "{kind} residual at {f} Hz");
            assert!(max_abs(j1.iter().zip(&j2).map(|(a, b)| a - b)) < 1e-11 * scale, "{kind} Jacobian at {f} Hz");
        }
    }
}

#[test]
fn hbm_with_five_harmonics_agrees_with_time_domain_within_0_1_percent() {
    let params = HalfCarParams::defaults(AbsorberKind::Ides);
    let freqs = [1.0, 5.0, 10.0];
    let h1 = fr::half_car_at(params, 15.0, 0.04, 1, 0.1, &freqs).unwrap();
    let h5 = fr::half_car_at(params, 15.0, 0.04, 5, 0.1, &freqs).unwrap();
    let sys = HalfCarHarmonic::new(HalfCar::new(params), 0.04, 15.0);
    let basis1 = Basis::new(1, true);
    let mut worst1 = 0.0f64;
    for (k, &f) in freqs.iter().enumerate() {
        let td = reference::steady_state(&sys, (&basis1, &h1[k].2), f, 3000.0).unwrap();
        for c in 0..6 {
            let rel5 = (h5[k].0[c] - td.coords[c]).abs() / td.coords[c];
            assert!(rel5 < 1e-3, "{f} Hz coordinate {c}: H = 5 off by {rel5:e}");
            worst1 = worst1.max((h1[k].0[c] - td.coords[c]).abs() / td.coords[c]);
        }
        for j in 0..6 {
            let rel5 = (h5[k].1[j] - td.indicators[j]).abs() / td.indicators[j];
            assert!(rel5 < 1e-3, "{f} Hz indicator {j}: H = 5 off by {rel5:e}");
        }
    }
    // The check can fail: the first harmonic alone is visibly off at these frequencies.
    assert!(worst1 > 1e-2, "first harmonic alone unexpectedly within {worst1:e}");
}

/// INES (SPEC 3 defaults: kb = 1e6 N/m^3, cb = 1e3 N s/m), v = 15 m/s, A = 0.085 m, H = 5:
/// the cubic spring folds the response near 2.50-2.53 Hz; at 2.517 Hz three periodic
/// solutions coexist. (The first harmonic alone predicts a much larger loop reaching 4.78 Hz,
/// which the time domain does not show: an artefact of the truncation.)
#[test]
fn continuation_passes_the_ines_folds_and_finds_the_coexisting_solutions() {
    let params = HalfCarParams::defaults(AbsorberKind::Ines);
    let opts = fr::SweepOptions { stability: true, harmonics: 5, ..Default::default() };
    let sw = fr::sweep_half_car(params, 15.0, 0.085, &opts, |_| {}).unwrap();
    let folds = sw.folds();
    assert!(folds.len() >= 2, "expected a fold pair, found {folds:?}");
    assert!(folds.iter().all(|f| (2.45..2.6).contains(f)), "folds {folds:?}");
    assert_eq!(sw.points.last().unwrap().f_hz, 20.0, "branch lost before 20 Hz");
    // Every point solves the balance.
    let sys = HalfCarHarmonic::new(HalfCar::new(params), 0.085, 15.0);
    let prob = HalfCarProblem::new(sys.clone(), 5, false);
    let basis = prob.basis();
    let mut r = vec![0.0; prob.dim()];
    for p in &sw.points {
        prob.residual(&p.coeffs, p.f_hz, &mut r);
        assert!(max_abs(r.iter().cloned()) < 1e-6, "residual at {} Hz", p.f_hz);
    }
    // Three crossings of 3.5 Hz: lower and upper stable, middle unstable.
    let f = 0.5 * (folds[0] + folds[1]);
    let mut sols: Vec<(f64, bool, Vec<f64>)> = Vec::new();
    for w in sw.points.windows(2) {
        if (w[0].f_hz - f) * (w[1].f_hz - f) <= 0.0 && w[0].f_hz != w[1].f_hz {
            let s = (f - w[0].f_hz) / (w[1].f_hz - w[0].f_hz);
            let mut y: Vec<f64> = w[0].coeffs.iter().zip(&w[1].coeffs).map(|(a, b)| a + s * (b - a)).collect();
            continuation::solve_fixed(&prob, &mut y, f, &ContinuationOptions::default()).unwrap();
            let fl = fr::half_car_stability(&sys, &basis, &y, f).unwrap();
            // Size of the solution: norm of all first-harmonic coefficients.
            let amp = y.iter().map(|v| v * v).sum::<f64>().sqrt();
            sols.push((amp, fl.stable, y));
        }
    }
    assert_eq!(sols.len(), 3, "crossings of {f} Hz: {:?}", sols.iter().map(|s| s.0).collect::<Vec<_>>());
    let mut order: Vec<usize> = (0..3).collect();
    order.sort_by(|&a, &b| sols[a].0.total_cmp(&sols[b].0));
    assert!(sols[order[0]].1 && sols[order[2]].1 && !sols[order[1]].1, "stability {:?}", sols.iter().map(|s| (s.0, s.1)).collect::<Vec<_>>());
    // Time domain from the two stable solutions stays on two different periodic responses.
    let b1 = basis.clone();
    let lo = reference::steady_state(&sys, (&b1, &sols[order[0]].2), f, 3000.0).unwrap();
    let hi = reference::steady_state(&sys, (&b1, &sols[order[2]].2), f, 3000.0).unwrap();
    let nb = basis.len();
    let amps = |y: &[f64]| -> Vec<f64> { (0..6).map(|c| 0.085 * y[nb * c].hypot(y[nb * c + 1])).collect() };
    for (td, y) in [(&lo, &sols[order[0]].2), (&hi, &sols[order[2]].2)] {
        for (c, hb) in amps(y).into_iter().enumerate() {
            assert!((td.coords[c] - hb).abs() < 1e-3 * hb, "coordinate {c}: time domain {} vs HBM {hb}", td.coords[c]);
        }
    }
    let gap = max_abs(lo.coords.iter().zip(&hi.coords).map(|(a, b)| (a - b) / b));
    assert!(gap > 1e-2, "the two stable responses should differ: {:?} vs {:?}", lo.coords, hi.coords);
}

#[test]
fn sdof_series_twins_have_identical_responses_in_the_frequency_domain() {
    let p = SdofParams::default();
    let opts = fr::SweepOptions { from: 0.1, to: 5.0, harmonics: 3, stability: false, ..Default::default() };
    for kind in [SdofType::I, SdofType::III] {
        let a = sdof::sweep(kind, p, 0.08, &opts).unwrap();
        let d = sdof::twin_difference(&a, p, 0.08, 3).unwrap();
        assert!(d < 1e-8, "type {kind} vs its twin: {d:e}");
    }
    // ... while I and III genuinely differ (the check can fail).
    let i = sdof::sweep(SdofType::I, p, 0.08, &opts).unwrap();
    let iii = sdof::sweep(SdofType::III, p, 0.08, &opts).unwrap();
    assert!((i.peak().1 - iii.peak().1).abs() > 1e-3 * i.peak().1);
}

#[test]
fn sdof_aft_jacobian_default_is_consistent() {
    // The SDOF uses the trait's finite-difference Jacobian: check it against a coarser one.
    let sys = sdof::SdofHarmonic { model: half_car::physics::sdof::Sdof::new(SdofType::IV, SdofParams::default()), amplitude: 0.08 };
    let (q, v) = ([0.05, 0.02], [0.1, -0.3]);
    let (mut jq, mut jv) = ([0.0; 4], [0.0; 4]);
    sys.accel_jacobian(&q, &v, 6.0, 0.4, &mut jq, &mut jv);
    let mut a0 = [0.0; 2];
    let mut a1 = [0.0; 2];
    sys.accel(&q, &v, 6.0, 0.4, &mut a0);
    sys.accel(&[q[0], q[1] + 1e-7], &v, 6.0, 0.4, &mut a1);
    for r in 0..2 {
        let fd = (a1[r] - a0[r]) / 1e-7;
        assert!((fd - jq[r * 2 + 1]).abs() < 1e-4 * (1.0 + fd.abs()));
    }
}
