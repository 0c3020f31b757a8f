//! Pieces shared by the streaming accumulators ([`super::comfort`], [`super::road_holding`]):
//! their settings (fixed step, warm-up exclusion, the span the statistics cover), a
//! fixed-length sliding sum, sums and maxima over a span.
//!
//! The accumulators are fed one sample per integration step (the live node) or a whole run (the
//! batch tools); both count the same samples as `sim::run_rms`: with samples numbered
//! k = 1, 2, ... at `t = k dt`, the statistics take those with `t > warmup`, i.e.
//! `k > round(warmup / dt)`. Filters keep running through the warm-up.
//!
//! Span: a batch run counts every sample after the warm-up (a measurement period, until a
//! reset); the live node shows the last `n` samples (a sliding window, as its windowed RMS).
//! [`SpanSums`] and [`SlidingMax`] are the two kinds of statistic over either span; the window
//! keeps what it needs of its samples (allocated once) and forgets what leaves it.

use crate::validation::{ParamError, Range};

/// Steps the accumulators accept, s (the plant's rates, 10 Hz to 20 kHz).
pub const DT: Range = Range::new(5e-5, 0.1, "s");
/// Warm-up lengths accepted, s.
pub const WARMUP: Range = Range::new(0.0, 1e7, "s");

/// Sampling of a stream of samples, the part left out at its start and the span of the
/// statistics.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StreamSettings {
    /// Fixed step between samples, s.
    pub dt: f64,
    /// Samples with `t <= warmup` (s, from the first sample's `t = dt`) are filtered but not counted.
    pub warmup: f64,
    /// `Some(n)`: statistics over the last `n` counted samples (a sliding window, `n >= 1`);
    /// `None`: over every counted sample since the start or the last reset.
    pub window: Option<usize>,
}

impl StreamSettings {
    /// A measurement period: every sample after `warmup`.
    pub fn period(dt: f64, warmup: f64) -> Self {
        StreamSettings { dt, warmup, window: None }
    }

    /// A sliding window of the last `samples` samples, no warm-up.
    pub fn sliding(dt: f64, samples: usize) -> Self {
        StreamSettings { dt, warmup: 0.0, window: Some(samples) }
    }

    pub fn validate(&self) -> Result<(), ParamError> {
        DT.check("dt", self.dt)?;
        WARMUP.check("warmup", self.warmup)?;
        if self.window == Some(0) {
            return Err(ParamError::new("window", 0.0, "at least 1 sample"));
        }
        Ok(())
    }
}

/// Counts samples and says which ones are past the warm-up (see the module doc).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WarmupGate {
    skip: u64,
    seen: u64,
}

impl WarmupGate {
    pub fn new(s: &StreamSettings) -> Self {
        WarmupGate { skip: (s.warmup / s.dt).round() as u64, seen: 0 }
    }

    /// Register one more sample; true if it is counted.
    #[inline]
    pub fn admit(&mut self) -> bool {
        self.seen += 1;
        self.seen > self.skip
    }

    /// Samples seen so far, warm-up included.
    pub fn seen(&self) -> u64 {
        self.seen
    }
}

/// Sum of the last `len` values pushed (values before the first push count as zero).
///
/// Keeps a running sum and subtracts what leaves the window; the sum is rebuilt from the window
/// every `len` pushes so rounding cannot accumulate (the same scheme as `WindowRms`). The
/// buffer is allocated once: `push` allocates nothing.
#[derive(Clone, Debug)]
pub struct SlidingSum {
    buf: Vec<f64>,
    head: usize,
    sum: f64,
    since_rebuild: usize,
}

impl SlidingSum {
    pub fn new(len: usize) -> Self {
        SlidingSum { buf: vec![0.0; len.max(1)], head: 0, sum: 0.0, since_rebuild: 0 }
    }

    #[inline]
    pub fn push(&mut self, v: f64) {
        self.sum += v - self.buf[self.head];
        self.buf[self.head] = v;
        self.head += 1;
        if self.head == self.buf.len() {
            self.head = 0;
        }
        self.since_rebuild += 1;
        if self.since_rebuild >= self.buf.len() {
            self.sum = self.buf.iter().sum();
            self.since_rebuild = 0;
        }
    }

    pub fn sum(&self) -> f64 {
        self.sum
    }

    pub fn clear(&mut self) {
        self.buf.iter_mut().for_each(|v| *v = 0.0);
        self.sum = 0.0;
        self.head = 0;
        self.since_rebuild = 0;
    }
}

/// Sums of `K` per-sample values over a span: every sample since the start or [`SpanSums::clear`]
/// (`window: None`), or the last `n` samples (`Some(n)`: the samples are kept in a ring
/// allocated once, what leaves is subtracted, and the sums are rebuilt every `n` pushes so
/// rounding cannot accumulate).
#[derive(Clone, Debug)]
pub struct SpanSums<const K: usize> {
    window: Option<usize>,
    /// The window's samples, oldest at `head` once it is full (empty for a period).
    ring: Vec<[f64; K]>,
    head: usize,
    sums: [f64; K],
    count: u64,
    since_rebuild: usize,
}

impl<const K: usize> SpanSums<K> {
    pub fn new(window: Option<usize>) -> Self {
        let window = window.map(|n| n.max(1));
        let ring = window.map_or_else(Vec::new, Vec::with_capacity);
        SpanSums { window, ring, head: 0, sums: [0.0; K], count: 0, since_rebuild: 0 }
    }

    #[inline]
    pub fn push(&mut self, v: [f64; K]) {
        for (s, x) in self.sums.iter_mut().zip(v) {
            *s += x;
        }
        let Some(n) = self.window else {
            self.count += 1;
            return;
        };
        if self.ring.len() < n {
            self.ring.push(v);
        } else {
            let old = std::mem::replace(&mut self.ring[self.head], v);
            for (s, x) in self.sums.iter_mut().zip(old) {
                *s -= x;
            }
            self.head += 1;
            if self.head == n {
                self.head = 0;
            }
        }
        self.count = self.ring.len() as u64;
        self.since_rebuild += 1;
        if self.since_rebuild >= n {
            self.rebuild();
        }
    }

    fn rebuild(&mut self) {
        self.sums = [0.0; K];
        for v in &self.ring {
            for (s, x) in self.sums.iter_mut().zip(v) {
                *s += x;
            }
        }
        self.since_rebuild = 0;
    }

    /// The window's samples, oldest first.
    fn in_order(&self) -> impl Iterator<Item = &[f64; K]> {
        self.ring[self.head..].iter().chain(&self.ring[..self.head])
    }

    /// The sums over the span.
    pub fn sums(&self) -> [f64; K] {
        self.sums
    }

    /// Samples in the span.
    pub fn count(&self) -> u64 {
        self.count
    }

    /// A new window length, keeping the newest samples (a window only).
    pub fn resize(&mut self, n: usize) {
        if self.window.is_none() {
            return;
        }
        let n = n.max(1);
        let skip = self.ring.len().saturating_sub(n);
        let mut ring = Vec::with_capacity(n);
        ring.extend(self.in_order().skip(skip).copied());
        *self = SpanSums { window: Some(n), ring, head: 0, sums: [0.0; K], count: 0, since_rebuild: 0 };
        self.count = self.ring.len() as u64;
        self.rebuild();
    }

    pub fn clear(&mut self) {
        self.ring.clear();
        self.head = 0;
        self.sums = [0.0; K];
        self.count = 0;
        self.since_rebuild = 0;
    }
}

/// Largest of the non-negative values pushed over a span (0 before any): since the start or
/// [`SlidingMax::clear`] (`window: None`), or over the last `n` pushes (`Some(n)`).
///
/// The window is the van Herk / Gil-Werman scheme: pushes fill blocks of `n`; the window is
/// the tail of the last full block and the head of the one being filled, so its maximum is the
/// larger of the last block's suffix maximum (computed once when the block fills) and the
/// running maximum of the new one. A push is a store and a comparison (plus, amortised, one
/// more for the suffixes), a read is O(1): the live node reads at every Metrics message, and
/// a monotonic queue cost it 30-40 ns per push and signal.
#[derive(Clone, Debug)]
pub struct SlidingMax {
    window: Option<usize>,
    /// The block being filled (its first `fill` entries) and the last full block, raw.
    current: Vec<f64>,
    last: Vec<f64>,
    /// `suffix[j] = max(last[j..])`.
    suffix: Vec<f64>,
    fill: usize,
    /// Largest of `current[..fill]`, or of everything pushed for a period.
    max: f64,
}

impl SlidingMax {
    pub fn new(window: Option<usize>) -> Self {
        let window = window.map(|n| n.max(1));
        let n = window.unwrap_or(0);
        SlidingMax { window, current: vec![0.0; n], last: vec![0.0; n], suffix: vec![0.0; n], fill: 0, max: 0.0 }
    }

    #[inline]
    pub fn push(&mut self, v: f64) {
        self.max = self.max.max(v);
        let Some(n) = self.window else { return };
        self.current[self.fill] = v;
        self.fill += 1;
        if self.fill == n {
            std::mem::swap(&mut self.current, &mut self.last);
            let mut m = 0.0f64;
            for (s, &x) in self.suffix.iter_mut().zip(&self.last).rev() {
                m = m.max(x);
                *s = m;
            }
            self.fill = 0;
            self.max = 0.0;
        }
    }

    pub fn get(&self) -> f64 {
        match self.window {
            None => self.max,
            // The last n pushes: last[fill..] and current[..fill]. Before a block is full
            // (or after a clear) the suffixes are zeros, which a maximum of non-negative
            // values ignores.
            Some(_) => self.max.max(self.suffix[self.fill]),
        }
    }

    /// A new window length over the newest pushes (a window only; pushes already forgotten do
    /// not come back when it grows).
    pub fn resize(&mut self, n: usize) {
        let Some(old) = self.window else { return };
        let newest: Vec<f64> = self.last[self.fill..].iter().chain(&self.current[..self.fill]).copied().collect();
        *self = SlidingMax::new(Some(n));
        newest[old - old.min(n.max(1))..].iter().for_each(|&v| self.push(v));
    }

    pub fn clear(&mut self) {
        for v in self.current.iter_mut().chain(&mut self.last).chain(&mut self.suffix) {
            *v = 0.0;
        }
        self.max = 0.0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sliding_sum_matches_direct_sum() {
        let mut s = SlidingSum::new(37);
        let v: Vec<f64> = (0..1000).map(|k| ((k as f64) * 0.77).sin() * 1e3 + 1e-3 * k as f64).collect();
        for (k, &x) in v.iter().enumerate() {
            s.push(x);
            let lo = (k + 1).saturating_sub(37);
            let direct: f64 = v[lo..=k].iter().sum();
            assert!((s.sum() - direct).abs() <= 1e-9 * direct.abs().max(1.0), "{k}: {} vs {direct}", s.sum());
        }
    }

    #[test]
    fn gate_counts_like_run_rms() {
        // run_rms: first counted step index = round(warmup/dt) + 1
        let s = StreamSettings::period(1e-3, 0.0104);
        let mut g = WarmupGate::new(&s);
        let first = (1..100).find(|_| g.admit()).unwrap();
        assert_eq!(first, 11);
        let mut g0 = WarmupGate::new(&StreamSettings::period(1e-3, 0.0));
        assert!(g0.admit());
    }

    #[test]
    fn bad_settings_are_refused_by_name() {
        let e = StreamSettings::period(0.0, 0.0).validate().unwrap_err();
        assert_eq!(e.name, "dt");
        let e = StreamSettings::period(1e-3, -1.0).validate().unwrap_err();
        assert_eq!(e.name, "warmup");
        let e = StreamSettings::sliding(1e-3, 0).validate().unwrap_err();
        assert_eq!(e.name, "window");
    }

    /// The block scheme of the sliding maximum at window lengths around and across the block
    /// size, with clears at points that fall inside blocks, against the direct maximum.
    #[test]
    fn sliding_max_matches_direct_maximum_across_blocks_and_clears() {
        let v: Vec<f64> = (0..4000u64).map(|k| ((k as f64 * 0.0137).sin() + 0.3 * (k as f64 * 0.71).sin()).abs() + (k % 13) as f64 * 1e-3).collect();
        for n in [1usize, 2, 63, 64, 65, 127, 200, 1000, 5000] {
            let mut m = SlidingMax::new(Some(n));
            let mut since = 0;
            for (k, &x) in v.iter().enumerate() {
                if k % 937 == 500 {
                    m.clear();
                    since = k;
                    assert_eq!(m.get(), 0.0);
                }
                m.push(x);
                let lo = (k + 1).saturating_sub(n).max(since);
                assert_eq!(m.get(), v[lo..=k].iter().copied().fold(0.0, f64::max), "n {n}, push {k}");
            }
        }
    }

    /// Both spans against direct sums and maxima of a signal, with a resize in the middle.
    #[test]
    fn span_sums_and_sliding_max_match_direct_computation() {
        let v: Vec<f64> = (0..3000).map(|k| ((k as f64) * 0.123).sin().abs() * (1.0 + (k % 97) as f64)).collect();
        let mut all = SpanSums::<2>::new(None);
        let mut all_max = SlidingMax::new(None);
        let mut win = SpanSums::<2>::new(Some(50));
        let mut win_max = SlidingMax::new(Some(50));
        let mut n = 50;
        for (k, &x) in v.iter().enumerate() {
            if k == 1500 {
                n = 20;
                win.resize(n);
                win_max.resize(n);
            }
            if k == 2200 {
                n = 300; // grows: the window fills up again from the 20 it kept
                win.resize(n);
                win_max.resize(n);
            }
            all.push([x, x * x]);
            all_max.push(x);
            win.push([x, x * x]);
            win_max.push(x);
            let kept = if k >= 2200 { (k + 1 - 2200 + 20).min(n) } else { (k + 1).min(n) };
            let tail = &v[k + 1 - kept..=k];
            let direct = [tail.iter().sum::<f64>(), tail.iter().map(|x| x * x).sum::<f64>()];
            for j in 0..2 {
                assert!((win.sums()[j] - direct[j]).abs() <= 1e-9 * direct[j].max(1.0), "{k}: {:?} vs {direct:?}", win.sums());
            }
            assert_eq!(win.count(), kept as u64);
            assert_eq!(win_max.get(), tail.iter().copied().fold(0.0, f64::max), "{k}");
        }
        assert_eq!(all.count(), 3000);
        assert!((all.sums()[0] - v.iter().sum::<f64>()).abs() < 1e-9 * all.sums()[0]);
        assert_eq!(all_max.get(), v.iter().copied().fold(0.0, f64::max));
        win.clear();
        win_max.clear();
        assert_eq!((win.count(), win.sums(), win_max.get()), (0, [0.0; 2], 0.0));
    }
}
