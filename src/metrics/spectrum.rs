//! Spectra of sampled signals: Welch power and cross spectral densities, the H1 transfer
//! (transmissibility) estimate and coherence.
//!
//! Welch's method as `scipy.signal.welch` / `csd` / `coherence` do it with their defaults and a
//! given `nperseg`: segments of `nperseg` samples overlapping by `nperseg / 2` (only whole
//! segments), each with its mean removed ("constant" detrend) and multiplied by the periodic Hann
//! window `w[n] = 0.5 - 0.5 cos(2 pi n / nperseg)`, FFT `X_m[k]`, averaged over the `M` segments:
//!
//! `Pxy[k] = c / M * sum_m conj(X_m[k]) Y_m[k]`, `c = 1 / (fs sum w^2)` (density, unit^2/Hz),
//!
//! one-sided: bins `k = 0 ..= nperseg/2` at `f = k fs / nperseg`, every bin doubled except DC
//! and (even `nperseg`) Nyquist, so that `sum_k Pxx[k] df` is the (window-weighted) mean square.
//! Then (Bendat & Piersol, *Random Data*, ch. 9):
//! - H1 estimate of the transfer from `x` to `y`: `H1 = Pxy / Pxx` (complex: magnitude and
//!   phase; unbiased by noise on the output `y`);
//! - coherence `gamma^2 = |Pxy|^2 / (Pxx Pyy)`, 1 for a noise-free linear relation.
//!
//! `Welch::overlapping` sets another overlap (e.g. 75 %, `3 nperseg / 4`).
//!
//! Leakage-corrected H1 (`Welch::transfer_corrected`): for a segment, the Hann-windowed output
//! spectrum is `Yw(f) = int H(f') X(f') W(f - f') df'`; expanding `H` about `f` gives
//! `Yw = H Xw + sum_n H^(n)/n! (j/2 pi)^n X_{w^(n)}`, the input under the window's derivatives.
//! Every derivative of the Hann window is a multiple of the sine window `sin(2 pi n / N)` or the
//! cosine window `cos(2 pi n / N)`, so `Yw = H Xw + A Xs + B Xc` holds exactly with two unknowns
//! per bin. Least squares over the segments (3 complex unknowns per bin) gives `H` free of the
//! window's smoothing of `H`, which plain H1 suffers where the phase of `H` turns quickly
//! (group delay of lightly damped modes, pure delays): for a noise-free system plain H1 is low by
//! about `(1 - gamma^2)/2` where the coherence loss is leakage. With output noise it is an H1
//! (unbiased by noise on `y`) with two extra regressors, so it needs more segments than plain H1
//! for the same variance. The coherence it reports is the ordinary one (Hann sums).
//!
//! The FFT is `rustfft`. Batch use only: a call allocates its result and scratch space.

use rustfft::num_complex::Complex;
use rustfft::{Fft, FftPlanner};
use std::f64::consts::PI;
use std::sync::Arc;

type C64 = Complex<f64>;

/// A refused spectrum request: what was wrong and what is allowed.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SpectrumError {
    #[error("sampling rate fs = {0} is not allowed: expected a finite rate > 0 Hz")]
    Rate(f64),
    #[error("nperseg = {0} is not allowed: expected at least 4 samples per segment")]
    SegmentLength(usize),
    #[error("signal of {len} samples is too short: expected at least nperseg = {nperseg}")]
    TooShort { len: usize, nperseg: usize },
    #[error("signals of {x} and {y} samples: expected the same length")]
    LengthMismatch { x: usize, y: usize },
    #[error("overlap of {noverlap} samples is not allowed: expected 0 <= noverlap < nperseg = {nperseg}")]
    Overlap { noverlap: usize, nperseg: usize },
    #[error("{segments} segments are too few for the leakage-corrected H1: expected at least {needed} (a longer signal, shorter segments or more overlap)")]
    TooFewSegments { segments: usize, needed: usize },
}

/// A one-sided spectral density on the Welch frequency grid.
#[derive(Clone, Debug, PartialEq)]
pub struct Spectrum<T> {
    /// Bin frequencies `k fs / nperseg`, Hz.
    pub freqs: Vec<f64>,
    /// Density per bin, unit^2/Hz.
    pub values: Vec<T>,
    /// Segments averaged.
    pub segments: usize,
}

/// H1 transfer estimate and coherence from `x` (input) to `y` (output).
#[derive(Clone, Debug, PartialEq)]
pub struct Transfer {
    pub freqs: Vec<f64>,
    /// `Pxy / Pxx` (0 where `Pxx` is 0).
    pub h1: Vec<C64>,
    /// `|Pxy|^2 / (Pxx Pyy)` (0 where either density is 0).
    pub coherence: Vec<f64>,
    pub segments: usize,
}

impl Transfer {
    /// `|H1|` per bin.
    pub fn magnitude(&self) -> Vec<f64> {
        self.h1.iter().map(|h| h.norm()).collect()
    }

    /// Phase of H1 per bin, rad in (-pi, pi].
    pub fn phase(&self) -> Vec<f64> {
        self.h1.iter().map(|h| h.arg()).collect()
    }
}

/// Welch estimator for one sampling rate and segment length.
#[derive(Clone)]
pub struct Welch {
    fs: f64,
    nperseg: usize,
    /// Samples from one segment's start to the next's (`nperseg - noverlap`).
    step: usize,
    window: Vec<f64>,
    scale: f64,
    fft: Arc<dyn Fft<f64>>,
}

impl std::fmt::Debug for Welch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Welch").field("fs", &self.fs).field("nperseg", &self.nperseg).field("step", &self.step).finish()
    }
}

impl Welch {
    pub fn new(fs: f64, nperseg: usize) -> Result<Self, SpectrumError> {
        if !(fs.is_finite() && fs > 0.0) {
            return Err(SpectrumError::Rate(fs));
        }
        if nperseg < 4 {
            return Err(SpectrumError::SegmentLength(nperseg));
        }
        let window: Vec<f64> = (0..nperseg).map(|n| 0.5 - 0.5 * (2.0 * PI * n as f64 / nperseg as f64).cos()).collect();
        let scale = 1.0 / (fs * window.iter().map(|w| w * w).sum::<f64>());
        let fft = FftPlanner::new().plan_fft_forward(nperseg);
        Ok(Welch { fs, nperseg, step: nperseg - nperseg / 2, window, scale, fft })
    }

    /// The same estimator with `noverlap` samples shared by consecutive segments (default
    /// `nperseg / 2`).
    pub fn overlapping(mut self, noverlap: usize) -> Result<Self, SpectrumError> {
        if noverlap >= self.nperseg {
            return Err(SpectrumError::Overlap { noverlap, nperseg: self.nperseg });
        }
        self.step = self.nperseg - noverlap;
        Ok(self)
    }

    /// Number of whole segments in a signal of `len` samples.
    pub fn segments(&self, len: usize) -> usize {
        if len < self.nperseg { 0 } else { (len - self.nperseg) / self.step + 1 }
    }

    pub fn nperseg(&self) -> usize {
        self.nperseg
    }

    /// Bin spacing `fs / nperseg`, Hz.
    pub fn resolution(&self) -> f64 {
        self.fs / self.nperseg as f64
    }

    /// One-sided bin frequencies, Hz.
    pub fn frequencies(&self) -> Vec<f64> {
        (0..=self.nperseg / 2).map(|k| k as f64 * self.resolution()).collect()
    }

    /// Power spectral density of `x`, unit^2/Hz.
    pub fn psd(&self, x: &[f64]) -> Result<Spectrum<f64>, SpectrumError> {
        let (sums, m) = self.averaged(x, None)?;
        Ok(Spectrum { freqs: self.frequencies(), values: sums.xx, segments: m })
    }

    /// Cross spectral density `Pxy` (`conj(X) Y`, as scipy), unit_x unit_y / Hz.
    pub fn csd(&self, x: &[f64], y: &[f64]) -> Result<Spectrum<C64>, SpectrumError> {
        let (sums, m) = self.averaged(x, Some(y))?;
        Ok(Spectrum { freqs: self.frequencies(), values: sums.xy, segments: m })
    }

    /// H1 estimate and coherence of the transfer from `x` to `y`.
    pub fn transfer(&self, x: &[f64], y: &[f64]) -> Result<Transfer, SpectrumError> {
        let (s, m) = self.averaged(x, Some(y))?;
        let h1 = s.xy.iter().zip(&s.xx).map(|(pxy, &pxx)| if pxx > 0.0 { pxy / pxx } else { C64::from(0.0) }).collect();
        Ok(Transfer { freqs: self.frequencies(), h1, coherence: s.coherence(), segments: m })
    }

    /// Leakage-corrected H1 (module doc) and the ordinary coherence, from `x` to `y`.
    pub fn transfer_corrected(&self, x: &[f64], y: &[f64]) -> Result<Transfer, SpectrumError> {
        let n = self.nperseg;
        let bins = n / 2 + 1;
        // Enough segments that the 3 unknowns per bin are overdetermined twice over.
        let needed = 6;
        if y.len() == x.len() && x.len() >= n && self.segments(x.len()) < needed {
            return Err(SpectrumError::TooFewSegments { segments: self.segments(x.len()), needed });
        }
        let extra: Vec<Vec<f64>> = [f64::sin, f64::cos].iter().map(|g| (0..n).map(|i| g(2.0 * PI * i as f64 / n as f64)).collect()).collect();
        // Normal equations per bin: G = sum a^H a, r = sum a^H Yw, a = [Xw, Xs, Xc].
        let mut g = vec![[[C64::from(0.0); 3]; 3]; bins];
        let mut r = vec![[C64::from(0.0); 3]; bins];
        let (sums, m) = self.averaged_with(x, Some(y), &extra, |k, bx, by, ex| {
            let a = [bx, ex[0], ex[1]];
            for i in 0..3 {
                r[k][i] += a[i].conj() * by;
                for j in 0..3 {
                    g[k][i][j] += a[i].conj() * a[j];
                }
            }
        })?;
        let h1 = (0..bins).map(|k| solve3(g[k], r[k]).map_or(C64::from(0.0), |h| h[0])).collect();
        Ok(Transfer { freqs: self.frequencies(), h1, coherence: sums.coherence(), segments: m })
    }

    /// Segment-averaged, scaled, one-sided `Pxx` (and `Pyy`, `Pxy` when `y` is given).
    fn averaged(&self, x: &[f64], y: Option<&[f64]>) -> Result<(Sums, usize), SpectrumError> {
        self.averaged_with(x, y, &[], |_, _, _, _| {})
    }

    /// As `averaged`, and `each(bin, Xw, Yw, X under each of the `extra` windows)` for every
    /// segment and bin (`Yw` 0 without `y`).
    fn averaged_with(&self, x: &[f64], y: Option<&[f64]>, extra: &[Vec<f64>], mut each: impl FnMut(usize, C64, C64, &[C64]),
    ) -> Result<(Sums, usize), SpectrumError> {
        let n = self.nperseg;
        if let Some(y) = y {
            if y.len() != x.len() {
                return Err(SpectrumError::LengthMismatch { x: x.len(), y: y.len() });
            }
        }
        if x.len() < n {
            return Err(SpectrumError::TooShort { len: x.len(), nperseg: n });
        }
        let segments = self.segments(x.len());
        let bins = n / 2 + 1;
        let mut sums = Sums { xx: vec![0.0; bins], yy: vec![0.0; bins], xy: vec![C64::from(0.0); bins] };
        let mut bx = vec![C64::from(0.0); n];
        let mut by = vec![C64::from(0.0); n];
        let mut be = vec![vec![C64::from(0.0); n]; extra.len()];
        let mut ek = vec![C64::from(0.0); extra.len()];
        let mut scratch = vec![C64::from(0.0); self.fft.get_inplace_scratch_len()];
        for m in 0..segments {
            let lo = m * self.step;
            self.windowed(&x[lo..lo + n], &self.window, &mut bx);
            self.fft.process_with_scratch(&mut bx, &mut scratch);
            for (w, b) in extra.iter().zip(be.iter_mut()) {
                self.windowed(&x[lo..lo + n], w, b);
                self.fft.process_with_scratch(b, &mut scratch);
            }
            match y {
                None => sums.xx.iter_mut().zip(&bx).for_each(|(a, v)| *a += v.norm_sqr()),
                Some(y) => {
                    self.windowed(&y[lo..lo + n], &self.window, &mut by);
                    self.fft.process_with_scratch(&mut by, &mut scratch);
                    for k in 0..bins {
                        sums.xx[k] += bx[k].norm_sqr();
                        sums.yy[k] += by[k].norm_sqr();
                        sums.xy[k] += bx[k].conj() * by[k];
                        if !extra.is_empty() {
                            ek.iter_mut().zip(&be).for_each(|(e, b)| *e = b[k]);
                            each(k, bx[k], by[k], &ek);
                        }
                    }
                }
            }
        }
        // one-sided: double all but DC and (even n) Nyquist
        let last_single = if n % 2 == 0 { bins - 1 } else { bins };
        for k in 0..bins {
            let c = self.scale / segments as f64 * if k == 0 || k == last_single { 1.0 } else { 2.0 };
            sums.xx[k] *= c;
            sums.yy[k] *= c;
            sums.xy[k] *= c;
        }
        Ok((sums, segments))
    }

    /// Mean-removed copy of a segment under `window`.
    fn windowed(&self, seg: &[f64], window: &[f64], out: &mut [C64]) {
        let mean = seg.iter().sum::<f64>() / seg.len() as f64;
        for ((o, &v), &w) in out.iter_mut().zip(seg).zip(window) {
            *o = C64::new((v - mean) * w, 0.0);
        }
    }
}

struct Sums {
    xx: Vec<f64>,
    yy: Vec<f64>,
    xy: Vec<C64>,
}

impl Sums {
    /// `|Pxy|^2 / (Pxx Pyy)` per bin, 0 where either density is 0.
    fn coherence(&self) -> Vec<f64> {
        self.xy
            .iter()
            .zip(self.xx.iter().zip(&self.yy))
            .map(|(pxy, (&pxx, &pyy))| if pxx > 0.0 && pyy > 0.0 { pxy.norm_sqr() / (pxx * pyy) } else { 0.0 })
            .collect()
    }
}

/// Solve the Hermitian 3 x 3 system `g h = r` (Gaussian elimination, partial pivoting); `None`
/// when singular (e.g. a bin without input power).
fn solve3(mut g: [[C64; 3]; 3], mut r: [C64; 3]) -> Option<[C64; 3]> {
    let scale = (0..3).map(|i| g[i][i].norm()).fold(0.0, f64::max);
    for c in 0..3 {
        let p = (c..3).max_by(|&a, &b| g[a][c].norm().total_cmp(&g[b][c].norm()))?;
        if !(g[p][c].norm() > 1e-13 * scale) {
            return None;
        }
        g.swap(c, p);
        r.swap(c, p);
        for row in c + 1..3 {
            let f = g[row][c] / g[c][c];
            for k in c..3 {
                let v = g[c][k];
                g[row][k] -= f * v;
            }
            let v = r[c];
            r[row] -= f * v;
        }
    }
    let mut h = [C64::from(0.0); 3];
    for c in (0..3).rev() {
        let s: C64 = (c + 1..3).map(|k| g[c][k] * h[k]).sum();
        h[c] = (r[c] - s) / g[c][c];
    }
    Some(h)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::metrics::iso2631::{Weighting, WeightingFilter};
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    fn noise(n: usize, sigma: f64, seed: u64) -> Vec<f64> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let d = Normal::new(0.0, sigma).unwrap();
        (0..n).map(|_| d.sample(&mut rng)).collect()
    }

    /// Parseval: the PSD of white noise integrates to its variance. The Welch integral is a
    /// window-weighted mean square of the mean-removed segments; against the sample variance the
    /// difference is sampling noise, about sqrt(2/N) times the averaging loss of the window
    /// (~0.6 % for N = 2^17): tolerance 2 %. The level is flat at 2 sigma^2 / fs.
    #[test]
    fn white_noise_psd_integrates_to_its_variance() {
        let (fs, sigma) = (1000.0, 1.7);
        let x = noise(1 << 17, sigma, 5);
        let var = x.iter().map(|v| v * v).sum::<f64>() / x.len() as f64 - (x.iter().sum::<f64>() / x.len() as f64).powi(2);
        let w = Welch::new(fs, 256).unwrap();
        let p = w.psd(&x).unwrap();
        assert_eq!(p.segments, (x.len() - 128) / 128);
        let integral: f64 = p.values.iter().sum::<f64>() * w.resolution();
        assert!((integral / var - 1.0).abs() < 0.02, "{integral} vs {var}");
        let level = 2.0 * sigma * sigma / fs;
        let mid: f64 = p.values[10..118].iter().sum::<f64>() / 108.0;
        assert!((mid / level - 1.0).abs() < 0.02, "{mid} vs {level}");
    }

    /// A bin-centred sine: the periodic Hann window puts all of its power in the peak bin and its
    /// two neighbours, so their integral is A^2/2 to rounding; the peak is at f0.
    #[test]
    fn sine_gives_a_peak_of_its_power() {
        let (fs, nperseg, a) = (1000.0, 1024usize, 0.8);
        let f0 = 50.0 * fs / nperseg as f64;
        let x: Vec<f64> = (0..20_000).map(|k| a * (2.0 * PI * f0 * k as f64 / fs + 0.3).sin()).collect();
        let w = Welch::new(fs, nperseg).unwrap();
        let p = w.psd(&x).unwrap();
        let peak = (0..p.values.len()).max_by(|&i, &j| p.values[i].total_cmp(&p.values[j])).unwrap();
        assert_eq!(peak, 50);
        let power: f64 = p.values[49..=51].iter().sum::<f64>() * w.resolution();
        assert!((power / (a * a / 2.0) - 1.0).abs() < 1e-9, "{power}");
        // off-bin sine: leakage, but +/- 4 bins still hold A^2/2 within 1 %
        let f1 = 50.37 * fs / nperseg as f64;
        let x: Vec<f64> = (0..20_000).map(|k| a * (2.0 * PI * f1 * k as f64 / fs).sin()).collect();
        let p = w.psd(&x).unwrap();
        let power: f64 = p.values[46..=54].iter().sum::<f64>() * w.resolution();
        assert!((power / (a * a / 2.0) - 1.0).abs() < 0.01, "{power}");
    }

    /// H1 of a digital filter driven by white noise equals the filter's own frequency response
    /// where the coherence exceeds 0.95: the Wk weighting at 1 kHz, 1-80 Hz.
    #[test]
    fn h1_of_the_wk_filter_is_its_response() {
        let fs = 1000.0;
        let x = noise(1 << 20, 1.0, 11);
        let mut f = WeightingFilter::new(Weighting::Wk, fs).unwrap();
        let y: Vec<f64> = x.iter().map(|&v| f.step(v)).collect();
        let w = Welch::new(fs, 8192).unwrap();
        let t = w.transfer(&x, &y).unwrap();
        let mut checked = 0;
        for (k, &fr) in t.freqs.iter().enumerate() {
            if !(1.0..=80.0).contains(&fr) || t.coherence[k] <= 0.95 {
                continue;
            }
            let want = f.response(fr);
            let err = (t.h1[k] / want - 1.0).norm();
            assert!(err < 0.03, "{fr} Hz: H1 {} vs {} (coherence {})", t.h1[k], want, t.coherence[k]);
            checked += 1;
        }
        assert!(checked > 600, "only {checked} bins checked");
    }

    /// A known FIR with independent noise added to the output: H1 stays the FIR response
    /// (H1 is unbiased by output noise) and the coherence is |H|^2 Sxx / (|H|^2 Sxx + Snn).
    #[test]
    fn h1_and_coherence_with_output_noise() {
        let fs = 200.0;
        let n = 1 << 18;
        let x = noise(n, 1.0, 21);
        let e = noise(n, 0.5, 22);
        let b = [0.5, 0.3, 0.0, -0.2];
        let y: Vec<f64> = (0..n).map(|i| (0..4).filter(|&j| j <= i).map(|j| b[j] * x[i - j]).sum::<f64>() + e[i]).collect();
        let w = Welch::new(fs, 512).unwrap();
        let t = w.transfer(&x, &y).unwrap();
        for (k, &fr) in t.freqs.iter().enumerate().skip(2) {
            let u = C64::from_polar(1.0, -2.0 * PI * fr / fs);
            let h = (0..4).map(|j| b[j] * u.powi(j as i32)).sum::<C64>();
            let g2 = h.norm_sqr() / (h.norm_sqr() + 0.25);
            assert!((t.coherence[k] - g2).abs() < 0.05, "{fr}: coherence {} vs {g2}", t.coherence[k]);
            if g2 > 0.5 {
                assert!((t.h1[k] - h).norm() < 0.08 * h.norm().max(0.2), "{fr}: {} vs {h}", t.h1[k]);
            }
        }
        // csd agrees with transfer's numerator
        let pxy = w.csd(&x, &y).unwrap();
        let pxx = w.psd(&x).unwrap();
        for k in 0..pxy.values.len() {
            assert!((pxy.values[k] / pxx.values[k] - t.h1[k]).norm() < 1e-9 * t.h1[k].norm().max(1.0));
        }
    }

    /// A pure delay of D samples, 10 % of the segment: plain H1 is low by the Hann window's
    /// autocorrelation `R(D)/R(0)` (leakage, 6.3 %), the corrected H1 is `e^{-j w D}` (within
    /// 0.9 % measured).
    #[test]
    fn corrected_h1_of_a_delay_is_the_delay() {
        let (fs, n, d) = (1000.0, 1024usize, 102usize);
        let x = noise(1 << 18, 1.0, 31);
        let y: Vec<f64> = (0..x.len()).map(|i| if i >= d { x[i - d] } else { 0.0 }).collect();
        let w = Welch::new(fs, n).unwrap().overlapping(3 * n / 4).unwrap();
        let (plain, fixed) = (w.transfer(&x, &y).unwrap(), w.transfer_corrected(&x, &y).unwrap());
        let r = |lag: usize| (0..n - lag).map(|i| w.window[i] * w.window[i + lag]).sum::<f64>();
        let bias = r(d) / r(0);
        for (k, &fr) in fixed.freqs.iter().enumerate().filter(|(_, f)| (10.0..=450.0).contains(*f)) {
            let want = C64::from_polar(1.0, -2.0 * PI * fr * d as f64 / fs);
            // What remains is random: the delayed output holds input from before the segment.
            assert!((fixed.h1[k] - want).norm() < 0.015, "{fr} Hz: corrected H1 {} vs {want}", fixed.h1[k]);
            assert!((plain.h1[k].norm() / bias - 1.0).abs() < 0.01, "{fr} Hz: plain |H1| {} vs R(D)/R(0) {bias}", plain.h1[k].norm());
        }
        assert!(bias < 0.95, "the delay must make plain H1 visibly low: {bias}");
        let few = Welch::new(fs, n).unwrap();
        assert_eq!(few.transfer_corrected(&x[..3 * n], &y[..3 * n]).unwrap_err(), SpectrumError::TooFewSegments { segments: 5, needed: 6 });
        assert_eq!(Welch::new(fs, n).unwrap().overlapping(n).unwrap_err(), SpectrumError::Overlap { noverlap: n, nperseg: n });
    }

    #[test]
    fn bad_requests_are_refused() {
        assert_eq!(Welch::new(0.0, 256).unwrap_err(), SpectrumError::Rate(0.0));
        assert_eq!(Welch::new(100.0, 2).unwrap_err(), SpectrumError::SegmentLength(2));
        let w = Welch::new(100.0, 64).unwrap();
        assert_eq!(w.psd(&[0.0; 10]).unwrap_err(), SpectrumError::TooShort { len: 10, nperseg: 64 });
        assert_eq!(w.transfer(&[0.0; 100], &[0.0; 99]).unwrap_err(), SpectrumError::LengthMismatch { x: 100, y: 99 });
        assert!(w.psd(&[0.0; 10]).unwrap_err().to_string().contains("at least nperseg = 64"));
    }
}
