//! A time-stamped, linearly interpolated sample track: the delay line of SPEC 4 and the store
//! of every sampled road (generated, from a file, or from a topic).

use std::cell::Cell;
use std::collections::VecDeque;

/// Samples `(t, z)` with strictly increasing `t`. Queries interpolate linearly, hold the first
/// value before the first sample and the last value after the last. Each query site keeps its
/// own cursor, so monotone queries (the plant's time, and the rear's delayed time) cost O(1).
#[derive(Clone, Debug, Default)]
pub struct SampleTrack {
    samples: VecDeque<(f64, f64)>,
    /// Number of samples pruned from the front: cursors are absolute indices.
    pruned: usize,
}

/// A query site's position in a track (absolute sample index).
#[derive(Clone, Debug, Default)]
pub struct Cursor(Cell<usize>);

impl SampleTrack {
    pub fn new() -> Self {
        Self::default()
    }

    pub fn from_samples(t: &[f64], z: &[f64]) -> Self {
        SampleTrack { samples: t.iter().copied().zip(z.iter().copied()).collect(), pruned: 0 }
    }

    pub fn len(&self) -> usize {
        self.samples.len()
    }

    pub fn is_empty(&self) -> bool {
        self.samples.is_empty()
    }

    /// Time of the newest sample.
    pub fn last_time(&self) -> Option<f64> {
        self.samples.back().map(|s| s.0)
    }

    pub fn first_time(&self) -> Option<f64> {
        self.samples.front().map(|s| s.0)
    }

    /// Append a sample; refused (returns false) unless `t` is after the newest sample.
    pub fn push(&mut self, t: f64, z: f64) -> bool {
        if let Some(last) = self.last_time() {
            if !(t > last) {
                return false;
            }
        }
        self.samples.push_back((t, z));
        true
    }

    /// Drop samples no query will need: all but the last one at or before `t`.
    pub fn prune_before(&mut self, t: f64) {
        while self.samples.len() >= 2 && self.samples[1].0 <= t {
            self.samples.pop_front();
            self.pruned += 1;
        }
    }

    /// Height at `t`, moving `cursor` to the segment that holds it.
    #[inline]
    pub fn value_at(&self, t: f64, cursor: &Cursor) -> f64 {
        let n = self.samples.len();
        if n < 2 {
            return self.samples.front().map_or(0.0, |s| s.1);
        }
        // Fast path: the cursor's segment, or the next one (monotone queries).
        let i = cursor.0.get().saturating_sub(self.pruned).min(n - 2);
        for j in [i, i + 1] {
            if j + 1 < n {
                let (ta, za) = self.samples[j];
                let (tb, zb) = self.samples[j + 1];
                if ta <= t && t < tb {
                    cursor.0.set(j + self.pruned);
                    return za + (zb - za) * (t - ta) / (tb - ta);
                }
            }
        }
        self.value_at_slow(t, cursor)
    }

    fn value_at_slow(&self, t: f64, cursor: &Cursor) -> f64 {
        let n = self.samples.len();
        let (t0, z0) = self.samples[0];
        let (tn, zn) = self.samples[n - 1];
        if t <= t0 {
            return z0;
        }
        if t >= tn {
            return zn;
        }
        // Segment i: samples[i].t <= t < samples[i+1].t, by bisection.
        let (mut lo, mut hi) = (0, n - 1);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if self.samples[mid].0 <= t {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        cursor.0.set(lo + self.pruned);
        let (ta, za) = self.samples[lo];
        let (tb, zb) = self.samples[lo + 1];
        za + (zb - za) * (t - ta) / (tb - ta)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolates_holds_and_prunes() {
        let mut tr = SampleTrack::new();
        for k in 0..10 {
            assert!(tr.push(k as f64, (k * k) as f64));
        }
        assert!(!tr.push(9.0, 0.0), "non-increasing time must be refused");
        let c = Cursor::default();
        assert_eq!(tr.value_at(-1.0, &c), 0.0);
        assert_eq!(tr.value_at(2.5, &c), 6.5);
        assert_eq!(tr.value_at(1.5, &c), 2.5, "backwards query");
        assert_eq!(tr.value_at(20.0, &c), 81.0);
        tr.prune_before(4.2);
        assert_eq!(tr.first_time(), Some(4.0));
        assert_eq!(tr.value_at(4.5, &c), 20.5);
        assert_eq!(tr.value_at(8.5, &c), 72.5);
    }
}
