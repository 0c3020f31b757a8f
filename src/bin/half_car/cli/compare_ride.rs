//! The ride figures of `half_car compare` (model section 12): per variant, mean and standard
//! deviation over the seeds of each flat figure (`RideSummary::NAMES`), and the % changes of the
//! same three comparisons as the RMS table. A figure a run did not give, or a change from zero
//! (no lift in either), is left out (`null`, `-`).

use super::common;
use half_car::metrics::ride::{RideSummary, N_RIDE};
use half_car::physics::AbsorberKind;
use half_car::sim::RunRms;

pub type Stats = [Option<(f64, f64)>; N_RIDE];

pub struct RideStats {
    per_variant: Vec<(AbsorberKind, Stats)>,
    changes: Vec<(&'static str, Stats)>,
}

/// Mean and std of `f(seed)` over the seeds where every value exists.
fn stats(n: usize, f: impl Fn(usize) -> Option<f64>) -> Option<(f64, f64)> {
    let xs: Option<Vec<f64>> = (0..n).map(f).collect();
    xs.map(|xs| common::mean_std(&xs))
}

impl RideStats {
    /// `runs` in the order of `compare`: seed-major, the variants of `AbsorberKind::ALL` within.
    pub fn new(runs: &[RunRms], seeds: usize, comparisons: &[(&'static str, AbsorberKind, AbsorberKind)]) -> Self {
        let value = |s: usize, k: AbsorberKind, j: usize| -> Option<f64> {
            let ix = AbsorberKind::ALL.iter().position(|x| *x == k).unwrap_or(0);
            runs[s * AbsorberKind::ALL.len() + ix].ride.map(|r| r.values()[j])
        };
        let per_variant = AbsorberKind::ALL.iter().map(|&k| (k, std::array::from_fn(|j| stats(seeds, |s| value(s, k, j))))).collect();
        let changes = comparisons
            .iter()
            .map(|&(label, num, den)| {
                let st = std::array::from_fn(|j| stats(seeds, |s| Some(100.0 * (value(s, num, j)? / value(s, den, j)? - 1.0)).filter(|x| x.is_finite())));
                (label, st)
            })
            .collect();
        RideStats { per_variant, changes }
    }

    fn obj(st: &Stats) -> serde_json::Value {
        RideSummary::NAMES
            .iter()
            .zip(st)
            .map(|(n, v)| (n.to_string(), v.map_or(serde_json::Value::Null, |(m, s)| serde_json::json!({"mean": m, "std": s}))))
            .collect::<serde_json::Map<_, _>>()
            .into()
    }

    pub fn json_per_variant(&self) -> serde_json::Value {
        self.per_variant.iter().map(|(k, st)| (k.name().to_string(), Self::obj(st))).collect::<serde_json::Map<_, _>>().into()
    }

    pub fn json_changes(&self) -> serde_json::Value {
        self.changes.iter().map(|(l, st)| (l.to_string(), Self::obj(st))).collect::<serde_json::Map<_, _>>().into()
    }

    /// One row per figure: the variants' mean +- std, then the % changes.
    pub fn print(&self) {
        let mut cols: Vec<(String, &Stats, bool)> = self.per_variant.iter().map(|(k, st)| (k.name().to_string(), st, false)).collect();
        cols.extend(self.changes.iter().map(|(l, st)| (format!("% {}", l.replace('_', " ")), st, true)));
        print_columns("ride (model section 12)", &cols);
    }
}

/// Mean and std of each ride figure over `runs` (a figure any run lacks is `None`).
pub fn stats_of(runs: &[RunRms]) -> Stats {
    std::array::from_fn(|j| stats(runs.len(), |s| runs[s].ride.map(|r| r.values()[j])))
}

/// [`stats_of`] as `{name: {mean, std}}` (`null` where missing).
pub fn stats_json(runs: &[RunRms]) -> serde_json::Value {
    RideStats::obj(&stats_of(runs))
}

/// A table with one row per figure and a column per `(header, stats, is a % change)`.
pub fn print_columns(title: &str, cols: &[(String, &Stats, bool)]) {
    println!();
    print!("{title:<34}");
    for (h, _, pct) in cols {
        if *pct { print!("{h:>22}") } else { print!("{h:>24}") }
    }
    println!();
    let cell = |v: &Option<(f64, f64)>, pct: bool| match (v, pct) {
        (None, _) => "-".to_string(),
        (Some((m, s)), false) => format!("{m:.4e} +- {s:.1e}"),
        (Some((m, s)), true) => format!("{m:+.2} +- {s:.2}"),
    };
    for j in 0..N_RIDE {
        print!("{:<34}", format!("{} [{}]", RideSummary::NAMES[j], RideSummary::UNITS[j]));
        for (_, st, pct) in cols {
            if *pct { print!("{:>22}", cell(&st[j], true)) } else { print!("{:>24}", cell(&st[j], false)) }
        }
        println!();
    }
}
