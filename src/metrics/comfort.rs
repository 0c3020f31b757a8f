//! Ride comfort figures of ISO 2631-1:1997 from frequency-weighted acceleration.
//!
//! For one weighted signal `a_w(t)` over the counted samples (duration `T`), [`VibrationStats`]
//! gives:
//! - weighted RMS `a_w = sqrt(1/T int a_w^2 dt)` (6.1, the basic evaluation method);
//! - running RMS with linear integration over `tau` (6.3.1):
//!   `a_w(t0) = sqrt(1/tau int_{t0-tau}^{t0} a_w^2 dt)`, the signal taken as zero before the first
//!   counted sample, and its maximum, the maximum transient vibration value MTVV (6.3.1, `tau`
//!   = 1 s recommended);
//! - fourth-power vibration dose value `VDV = (int a_w^4 dt)^(1/4)` (6.3.2), m/s^1.75 (rad/s^1.75
//!   for a rotational signal);
//! - peak `max |a_w|` and crest factor `peak / a_w` (6.2.1).
//!
//! Integrals are sums over samples times `dt` (the samples are the plant's own steps).
//! [`VibrationSummary::ratios`] gives the two ratios with which 6.3 decides whether the basic
//! method suffices (MTVV/a_w above 1.5 or VDV/(a_w T^(1/4)) above 1.75 call for the additional
//! figures).
//!
//! [`ComfortAccumulator`] feeds the body accelerations of the half-car (docs/model.md section 5:
//! `zs''`, `phi''`) through the weightings: Wk for vertical signals, We for pitch, both at the
//! seat surface (ISO 2631-1 6.4 and 8.2). The seat points are the body
//! corners above the axles, `a_z = zs'' - lf phi''` (front) and `zs'' + lr phi''` (rear), REP 103
//! (docs/model.md section 1). ISO 2631-1 8.2.3 combines axes into a vibration total value
//! `a_v = sqrt(sum (k_i a_wi)^2)` (6.5) with, for comfort on the seat surface, the rotational
//! multiplying factor `k = 0.40 m/rad` for pitch (r_y) and `k = 1` for vertical (z):
//! [`ComfortSummary::front_total`] and [`ComfortSummary::rear_total`] are that value for each seat
//! point from its vertical and the body's pitch. Lateral and roll axes do not exist in a half-car,
//! so the value covers two of the standard's axes (z, r_y) only.
//!
//! Windows: the running RMS is the sliding value for a live display (like `WindowRms`, over the
//! last `tau` seconds); every other figure is over a measurement period that starts after the
//! warm-up and again at each [`ComfortAccumulator::reset_statistics`]. A reset keeps the filter
//! state and the running-RMS window, which describe the signal, not the period.

use super::iso2631::{Weighting, WeightingFilter};
use super::stream::{SlidingMax, SlidingSum, SpanSums, StreamSettings, WarmupGate};
use super::Indicators;
use crate::validation::{ParamError, Range};
use serde::Serialize;

/// Multiplying factor for pitch (rotation about y) on the seat surface, comfort (ISO 2631-1 8.2.3).
pub const K_PITCH_SEAT: f64 = 0.40;
/// Running-RMS integration times accepted, s (ISO 2631-1 6.3.1 recommends 1 s).
pub const TAU: Range = Range::new(1e-3, 3600.0, "s");
/// Seat-point distances from the centre of mass accepted, m.
pub const ARM: Range = Range::new(0.0, 100.0, "m");

/// ISO 2631-1 statistics of one frequency-weighted signal sampled at a fixed step, over a
/// measurement period or a sliding window (see [`super::stream`]).
#[derive(Clone, Debug)]
pub struct VibrationStats {
    dt: f64,
    tau_samples: usize,
    /// `[a^2, a^4]` over the span.
    sums: SpanSums<2>,
    /// Largest `|a|` over the span.
    peak: SlidingMax,
    /// The 1 s running window (over the signal, whatever the span) and its largest sum over
    /// the span.
    running: SlidingSum,
    max_running_sq: SlidingMax,
}

/// The figures of one weighted signal over a measurement period.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct VibrationSummary {
    /// Weighted RMS `a_w`, m/s^2 (rad/s^2).
    pub rms: f64,
    /// Running RMS at the last sample (over the last `tau`), m/s^2.
    pub running_rms: f64,
    /// Maximum transient vibration value (largest running RMS), m/s^2.
    pub mtvv: f64,
    /// Vibration dose value, m/s^1.75 (rad/s^1.75).
    pub vdv: f64,
    /// Largest `|a_w|`, m/s^2.
    pub peak: f64,
    /// `peak / rms` (0 before any signal).
    pub crest_factor: f64,
    /// Counted duration `samples * dt`, s.
    pub duration: f64,
    pub samples: u64,
}

impl VibrationSummary {
    /// `(MTVV / a_w, VDV / (a_w T^(1/4)))`, ISO 2631-1 6.3 (limits 1.5 and 1.75); zeros before
    /// any signal.
    pub fn ratios(&self) -> (f64, f64) {
        if self.rms > 0.0 {
            (self.mtvv / self.rms, self.vdv / (self.rms * self.duration.powf(0.25)))
        } else {
            (0.0, 0.0)
        }
    }
}

impl VibrationStats {
    /// Statistics over every sample (a measurement period) at step `dt` with running-RMS
    /// integration time `tau` (rounded to whole steps).
    pub fn new(dt: f64, tau: f64) -> Result<Self, ParamError> {
        Self::over(dt, tau, None)
    }

    /// Over a span: `window: None` a measurement period, `Some(n)` the last `n` samples.
    pub fn over(dt: f64, tau: f64, window: Option<usize>) -> Result<Self, ParamError> {
        super::stream::DT.check("dt", dt)?;
        TAU.check("tau", tau)?;
        let tau_samples = ((tau / dt).round() as usize).max(1);
        Ok(VibrationStats {
            dt,
            tau_samples,
            sums: SpanSums::new(window),
            peak: SlidingMax::new(window),
            running: SlidingSum::new(tau_samples),
            max_running_sq: SlidingMax::new(window),
        })
    }

    /// Add one weighted sample.
    #[inline]
    pub fn push(&mut self, a: f64) {
        let sq = a * a;
        self.sums.push([sq, sq * sq]);
        self.peak.push(a.abs());
        self.running.push(sq);
        self.max_running_sq.push(self.running.sum());
    }

    /// Start a new measurement period; the running-RMS window carries on.
    pub fn reset(&mut self) {
        self.sums.clear();
        self.peak.clear();
        self.max_running_sq.clear();
    }

    /// A new sliding-window length in samples (keeps the newest; no effect on a period).
    pub fn resize(&mut self, n: usize) {
        self.sums.resize(n);
        self.peak.resize(n);
        self.max_running_sq.resize(n);
    }

    pub fn summary(&self) -> VibrationSummary {
        let count = self.sums.count();
        let [sum_sq, sum_4] = self.sums.sums();
        let rms = (sum_sq.max(0.0) / count.max(1) as f64).sqrt();
        let mean_sq_running = |s: f64| (s.max(0.0) / self.tau_samples as f64).sqrt();
        let peak = self.peak.get();
        VibrationSummary {
            rms,
            running_rms: mean_sq_running(self.running.sum()),
            mtvv: mean_sq_running(self.max_running_sq.get()),
            vdv: (sum_4.max(0.0) * self.dt).powf(0.25),
            peak,
            crest_factor: if rms > 0.0 { peak / rms } else { 0.0 },
            duration: count as f64 * self.dt,
            samples: count,
        }
    }
}

/// Settings of [`ComfortAccumulator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ComfortSettings {
    pub stream: StreamSettings,
    /// Running-RMS integration time, s (ISO 2631-1 6.3.1: 1 s).
    pub tau: f64,
}

impl ComfortSettings {
    /// The ISO 2631-1 defaults: `tau = 1 s`.
    pub fn new(dt: f64, warmup: f64) -> Self {
        ComfortSettings { stream: StreamSettings::period(dt, warmup), tau: 1.0 }
    }
}

/// The comfort figures of a run or a measurement period.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct ComfortSummary {
    /// Wk-weighted body vertical acceleration `zs''` at the centre of mass, m/s^2.
    pub bounce: VibrationSummary,
    /// We-weighted body pitch acceleration `phi''`, rad/s^2.
    pub pitch: VibrationSummary,
    /// Wk-weighted vertical acceleration of the front body corner `zs'' - lf phi''`, m/s^2.
    pub front_seat: VibrationSummary,
    /// Wk-weighted vertical acceleration of the rear body corner `zs'' + lr phi''`, m/s^2.
    pub rear_seat: VibrationSummary,
    /// Vibration total value of the front seat point, `sqrt(a_wz^2 + (0.40 a_w,pitch)^2)`, m/s^2.
    pub front_total: f64,
    /// Same for the rear seat point, m/s^2.
    pub rear_total: f64,
}

/// Vibration total value `sqrt(sum (k_i a_wi)^2)` of weighted RMS values with their multiplying
/// factors (ISO 2631-1 6.5).
pub fn vibration_total_value(components: &[(f64, f64)]) -> f64 {
    components.iter().map(|(k, a)| (k * a).powi(2)).sum::<f64>().sqrt()
}

/// Streaming ISO 2631-1 comfort figures of the half-car body: push the raw (unweighted) body
/// accelerations once per step; it weights them and accumulates (see the module doc).
#[derive(Clone, Debug)]
pub struct ComfortAccumulator {
    gate: WarmupGate,
    lf: f64,
    lr: f64,
    /// Wk of the bounce, We of the pitch, Wk of the pitch. The weightings are linear, so the
    /// corners' Wk-weighted `zs'' -/+ l phi''` are the same sums of the weighted signals: three
    /// filters serve the four figures.
    filters: [WeightingFilter; 3],
    /// bounce, pitch, front corner, rear corner
    stats: [VibrationStats; 4],
}

impl ComfortAccumulator {
    /// The seat points are at `lf` ahead of and `lr` behind the centre of mass, m
    /// (docs/model.md section 1).
    pub fn new(lf: f64, lr: f64, settings: &ComfortSettings) -> Result<Self, ParamError> {
        settings.stream.validate()?;
        ARM.check("lf", lf)?;
        ARM.check("lr", lr)?;
        let fs = 1.0 / settings.stream.dt;
        let wk = WeightingFilter::new(Weighting::Wk, fs)?;
        let we = WeightingFilter::new(Weighting::We, fs)?;
        let st = VibrationStats::over(settings.stream.dt, settings.tau, settings.stream.window)?;
        Ok(ComfortAccumulator {
            gate: WarmupGate::new(&settings.stream),
            lf,
            lr,
            filters: [wk.clone(), we, wk],
            stats: [st.clone(), st.clone(), st.clone(), st],
        })
    }

    /// One step of the plant's indicators (uses `bva = zs''` and `bpa = phi''`).
    #[inline]
    pub fn push(&mut self, s: &Indicators) {
        self.push_accelerations(s.bva, s.bpa);
    }

    /// One step of body accelerations: bounce `zs''` (m/s^2) and pitch `phi''` (rad/s^2).
    #[inline]
    pub fn push_accelerations(&mut self, zs_dd: f64, phi_dd: f64) {
        let [wk, we, wk_pitch] = &mut self.filters;
        let (zs_wk, phi_we, phi_wk) = (wk.step(zs_dd), we.step(phi_dd), wk_pitch.step(phi_dd));
        if self.gate.admit() {
            let weighted = [zs_wk, phi_we, zs_wk - self.lf * phi_wk, zs_wk + self.lr * phi_wk];
            for (st, a) in self.stats.iter_mut().zip(weighted) {
                st.push(a);
            }
        }
    }

    /// Start a new measurement period (filters and running windows carry on).
    pub fn reset_statistics(&mut self) {
        self.stats.iter_mut().for_each(VibrationStats::reset);
    }

    /// A new sliding-window length in samples, keeping the newest (no effect on a period).
    pub fn resize(&mut self, n: usize) {
        self.stats.iter_mut().for_each(|s| s.resize(n));
    }

    pub fn summary(&self) -> ComfortSummary {
        let [bounce, pitch, front_seat, rear_seat] = self.stats.each_ref().map(VibrationStats::summary);
        let total = |seat: &VibrationSummary| vibration_total_value(&[(1.0, seat.rms), (K_PITCH_SEAT, pitch.rms)]);
        ComfortSummary { front_total: total(&front_seat), rear_total: total(&rear_seat), bounce, pitch, front_seat, rear_seat }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The study vehicle's arms (docs/model.md section 3).
    const LF: f64 = 1.3;
    const LR: f64 = 1.5;

    fn stats_of(signal: impl Iterator<Item = f64>, dt: f64) -> VibrationSummary {
        let mut s = VibrationStats::new(dt, 1.0).unwrap();
        signal.for_each(|a| s.push(a));
        s.summary()
    }

    /// A sine of amplitude A over a whole number of periods: RMS A/sqrt2, crest sqrt2,
    /// VDV = (3/8 A^4 T)^(1/4), MTVV = A/sqrt2 (every 1 s window holds whole periods).
    #[test]
    fn sine_figures_match_closed_forms() {
        let (dt, a, f, t): (f64, f64, f64, f64) = (1e-3, 0.7, 4.0, 30.0);
        let n = (t / dt).round() as usize;
        let s = stats_of((0..n).map(|k| a * (2.0 * PI * f * (k as f64 + 0.25) * dt).sin()), dt);
        let close = |x: f64, y: f64, tol: f64| assert!((x / y - 1.0).abs() < tol, "{x} vs {y}");
        close(s.rms, a / 2f64.sqrt(), 1e-12);
        close(s.vdv, (3.0 / 8.0 * a.powi(4) * t).powf(0.25), 1e-12);
        close(s.mtvv, a / 2f64.sqrt(), 1e-9);
        close(s.running_rms, a / 2f64.sqrt(), 1e-9);
        // sampled sine: the peak sample is within (2 pi f dt)^2/2 of A
        close(s.crest_factor, 2f64.sqrt(), 4e-4);
        close(s.duration, t, 1e-12);
        let (r1, r2) = s.ratios();
        close(r1, 1.0, 1e-9);
        close(r2, (3.0f64 / 2.0).powf(0.25), 1e-9); // (3/8)^(1/4) / (1/2)^(1/2) = (3/2)^(1/4)
    }

    /// A 3 s burst in 20 s of silence: MTVV is the burst RMS, a_w the RMS over the whole period.
    #[test]
    fn burst_mtvv_is_burst_rms() {
        let dt = 1e-3;
        let burst = |k: usize| {
            let t = k as f64 * dt;
            if (5.0..8.0).contains(&t) { 2.0 * (2.0 * PI * 5.0 * t).sin() } else { 0.0 }
        };
        let s = stats_of((0..20_000).map(burst), dt);
        assert!((s.mtvv / 2f64.sqrt() - 1.0).abs() < 1e-9, "{}", s.mtvv);
        assert!((s.rms - 2.0 * (3.0f64 / 20.0 / 2.0).sqrt()).abs() < 1e-9, "{}", s.rms);
        assert!(s.ratios().0 > 1.5); // transient: 6.3 calls for MTVV
        assert_eq!(s.running_rms, 0.0); // the last second is silent
    }

    /// A single half-second pulse: MTVV = sqrt(0.5 s * A^2 / 1 s) with tau = 1 s.
    #[test]
    fn short_pulse_mtvv_uses_the_whole_tau() {
        let dt = 1e-3;
        let s = stats_of((0..5000).map(|k| if (1000..1500).contains(&k) { 3.0 } else { 0.0 }), dt);
        assert!((s.mtvv - 3.0 * 0.5f64.sqrt()).abs() < 1e-9, "{}", s.mtvv);
        assert!((s.vdv - (81.0f64 * 0.5).powf(0.25)).abs() < 1e-12);
        assert!((s.peak - 3.0).abs() < 1e-15);
    }

    #[test]
    fn reset_starts_a_new_period_and_keeps_the_running_window() {
        let mut s = VibrationStats::new(1e-3, 1.0).unwrap();
        (0..2000).for_each(|_| s.push(1.0));
        s.reset();
        (0..500).for_each(|_| s.push(0.0));
        let m = s.summary();
        assert_eq!((m.rms, m.peak, m.samples), (0.0, 0.0, 500));
        // running window: 500 ones and 500 zeros -> sqrt(0.5); MTVV since reset too
        assert!((m.running_rms - 0.5f64.sqrt()).abs() < 1e-12);
        assert!((m.mtvv - (999.0f64 / 1000.0).sqrt()).abs() < 1e-12);
    }

    /// Over a sliding window of n samples every figure is the direct formula on the last n
    /// samples; the running RMS (1 s) runs over the signal, and MTVV is its largest value at the
    /// samples in the window.
    #[test]
    fn sliding_window_figures_are_the_direct_formulas_on_the_last_samples() {
        let (dt, n) = (1e-3, 2500usize);
        let a: Vec<f64> = (0..9000).map(|k| (k as f64 * 0.031).sin() * (1.0 + 2.0 * ((k / 1700) % 2) as f64)).collect();
        let mut s = VibrationStats::over(dt, 1.0, Some(n)).unwrap();
        a.iter().for_each(|&x| s.push(x));
        let m = s.summary();
        let tail = &a[a.len() - n..];
        let sq: f64 = tail.iter().map(|x| x * x).sum();
        let close = |x: f64, y: f64| assert!((x / y - 1.0).abs() < 1e-9, "{x} vs {y}");
        close(m.rms, (sq / n as f64).sqrt());
        close(m.vdv, (tail.iter().map(|x| x.powi(4)).sum::<f64>() * dt).powf(0.25));
        close(m.peak, tail.iter().fold(0.0, |p, x| p.max(x.abs())));
        let running = |k: usize| (a[k + 1 - 1000..=k].iter().map(|x| x * x).sum::<f64>() / 1000.0).sqrt();
        close(m.mtvv, (a.len() - n..a.len()).map(running).fold(0.0, f64::max));
        close(m.running_rms, running(a.len() - 1));
        assert_eq!(m.samples, n as u64);
        close(m.duration, n as f64 * dt);
    }

    #[test]
    fn bad_settings_are_refused_by_name() {
        let mut set = ComfortSettings::new(1e-3, 0.0);
        set.tau = 0.0;
        assert_eq!(ComfortAccumulator::new(LF, LR, &set).unwrap_err().name, "tau");
        assert_eq!(ComfortAccumulator::new(LF, LR, &ComfortSettings::new(1.0, 0.0)).unwrap_err().name, "dt");
        assert_eq!(ComfortAccumulator::new(f64::NAN, LR, &ComfortSettings::new(1e-3, 0.0)).unwrap_err().name, "lf");
    }

    /// The accumulator against the same pieces put together by hand: a pitch-only motion
    /// phi'' = P sin(w t) gives corner accelerations -lf phi'' and +lr phi'', so the seat a_w are
    /// lf and lr times the Wk-weighted pitch RMS, and the bounce a_w is zero; warm-up samples are
    /// filtered but not counted.
    #[test]
    fn accumulator_seat_points_and_warmup() {
        let (dt, warmup, f0, p) = (1e-3, 20.0, 2.0, 0.5);
        let mut acc = ComfortAccumulator::new(LF, LR, &ComfortSettings::new(dt, warmup)).unwrap();
        let mut wk = WeightingFilter::new(Weighting::Wk, 1.0 / dt).unwrap();
        let mut we = WeightingFilter::new(Weighting::We, 1.0 / dt).unwrap();
        let (mut sk, mut se, mut n) = (0.0, 0.0, 0u64);
        for k in 1..=40_000u64 {
            let phi_dd = p * (2.0 * PI * f0 * k as f64 * dt).sin();
            acc.push(&Indicators { bpa: phi_dd, ..Default::default() });
            let (yk, ye) = (wk.step(phi_dd), we.step(phi_dd));
            if k as f64 * dt > warmup + 1e-9 {
                sk += yk * yk;
                se += ye * ye;
                n += 1;
            }
        }
        let s = acc.summary();
        let (rk, re) = ((sk / n as f64).sqrt(), (se / n as f64).sqrt());
        assert_eq!(s.pitch.samples, 20_000);
        assert_eq!(s.pitch.samples, n);
        assert!(s.bounce.rms == 0.0);
        assert!((s.pitch.rms / re - 1.0).abs() < 1e-12);
        assert!((s.front_seat.rms / (LF * rk) - 1.0).abs() < 1e-12);
        assert!((s.rear_seat.rms / (LR * rk) - 1.0).abs() < 1e-12);
        // steady sine: weighted RMS = |W(f)| P / sqrt2
        assert!((s.pitch.rms / (Weighting::We.magnitude(f0) * p / 2f64.sqrt()) - 1.0).abs() < 1e-3);
        let tot = ((LF * rk).powi(2) + (K_PITCH_SEAT * re).powi(2)).sqrt();
        assert!((s.front_total / tot - 1.0).abs() < 1e-12);
    }
}
