//! `half_car compare`: original, INES and IDES on identical road realisations over several
//! seeds; RMS per variant and % changes as mean +- std (the study's Table 4, model section 9).
//! `--csv` writes one row per seed and variant (the RMS and the ride figures).

use super::common::{self, PlantArgs, RunWindow};
use half_car::metrics::Indicators;
use half_car::physics::AbsorberKind;
use half_car::sim;
use anyhow::{anyhow, Result};
use clap::Args;

#[derive(Args, Debug)]
pub struct CompareArgs {
    /// Number of road seeds; seeds are seed, seed+1, ... (--seed, default 1).
    #[arg(long, default_value_t = 20)]
    pub seeds: u64,
    #[command(flatten)]
    pub window: RunWindow,
    #[command(flatten)]
    pub plant: PlantArgs,
    #[command(flatten)]
    pub out: common::OutputArgs,
}

/// The three comparisons of model section 9, as (label, numerator, denominator).
pub(super) const COMPARISONS: [(&str, AbsorberKind, AbsorberKind); 3] = [
    ("ides_vs_original", AbsorberKind::Ides, AbsorberKind::Original),
    ("ides_vs_ines", AbsorberKind::Ides, AbsorberKind::Ines),
    ("ines_vs_original", AbsorberKind::Ines, AbsorberKind::Original),
];

pub fn run(a: &CompareArgs) -> Result<()> {
    if a.seeds == 0 {
        return Err(anyhow!("--seeds must be at least 1"));
    }
    a.out.check("compare", true, false)?;
    sim::lanes::Mode::try_from_env().map_err(|e| anyhow!(e))?;
    let (settings, profile) = common::load_settings(&a.plant, None)?;
    let window = a.window.resolve(profile.as_deref())?;
    let base = common::run_spec(&settings, profile)?;
    let first_seed = base.seed;
    // Every variant keeps the absorber values of the params file when it is of that kind.
    let params_for = |kind: AbsorberKind| {
        if kind == settings.params.kind {
            settings.params
        } else {
            let mut p = half_car::physics::HalfCarParams::defaults(kind);
            p.vehicle = settings.params.vehicle;
            p
        }
    };
    let jobs: Vec<(u64, AbsorberKind)> = (0..a.seeds)
        .flat_map(|i| AbsorberKind::ALL.into_iter().map(move |k| (first_seed + i, k)))
        .collect();
    // All runs in one batch: the variants on one seed share its road.
    let specs: Vec<sim::RunSpec> = jobs.iter().map(|&(seed, kind)| sim::RunSpec { seed, ..base.with_params(params_for(kind)) }).collect();
    let runs: Vec<sim::RunRms> = sim::lanes::run_rms_batch(&specs, window.duration, window.warmup)
        .into_iter()
        .zip(&jobs)
        .map(|(r, &(seed, kind))| r.map_err(|e| anyhow!("{kind} seed {seed}: {e}")))
        .collect::<Result<_>>()?;
    if let Some(path) = &a.out.csv {
        let rows: Vec<(Vec<String>, &sim::RunRms)> = jobs.iter().zip(&runs).map(|(&(seed, kind), r)| (vec![seed.to_string(), kind.name().to_string()], r)).collect();
        common::OutputArgs::write(path, &common::runs_csv(&["seed", "variant"], &rows))?;
    }
    let results: Vec<Indicators> = runs.iter().map(|r| r.rms).collect();
    let ride = super::compare_ride::RideStats::new(&runs, a.seeds as usize, &COMPARISONS);
    let rms_of = |seed_ix: usize, kind: AbsorberKind| {
        results[seed_ix * 3 + AbsorberKind::ALL.iter().position(|k| *k == kind).unwrap_or(0)]
    };
    let n = a.seeds as usize;
    // Per variant: mean and std of each RMS over seeds.
    let per_variant: Vec<(AbsorberKind, [(f64, f64); 6])> = AbsorberKind::ALL
        .iter()
        .map(|&k| {
            let stats = std::array::from_fn(|j| {
                let xs: Vec<f64> = (0..n).map(|s| rms_of(s, k).to_array()[j]).collect();
                common::mean_std(&xs)
            });
            (k, stats)
        })
        .collect();
    // Per comparison: % change on each seed, then mean and std.
    let changes: Vec<(&str, [(f64, f64); 6])> = COMPARISONS
        .iter()
        .map(|&(label, num, den)| {
            let stats = std::array::from_fn(|j| {
                let xs: Vec<f64> =
                    (0..n).map(|s| 100.0 * (rms_of(s, num).to_array()[j] / rms_of(s, den).to_array()[j] - 1.0)).collect();
                common::mean_std(&xs)
            });
            (label, stats)
        })
        .collect();
    if a.out.json {
        let stat_obj = |stats: &[(f64, f64); 6]| -> serde_json::Value {
            Indicators::NAMES
                .iter()
                .zip(stats)
                .map(|(n, (m, s))| (n.to_string(), serde_json::json!({"mean": m, "std": s})))
                .collect::<serde_json::Map<_, _>>()
                .into()
        };
        let out = serde_json::json!({
            "speed": settings.speed,
            "road": base.road.describe(),
            "seeds": (first_seed..first_seed + a.seeds).collect::<Vec<_>>(),
            "duration": window.duration,
            "warmup": window.warmup,
            "rate_hz": settings.rate_hz,
            "rms": per_variant.iter().map(|(k, s)| (k.name().to_string(), stat_obj(s))).collect::<serde_json::Map<_, _>>(),
            "percent_change": changes.iter().map(|(l, s)| (l.to_string(), stat_obj(s))).collect::<serde_json::Map<_, _>>(),
            "ride": ride.json_per_variant(),
            "ride_percent_change": ride.json_changes(),
        });
        println!("{out}");
        return Ok(());
    }
    println!(
        "speed {} m/s | road {} | seeds {}..={} | RMS over ({}, {}] s | mean +- std over seeds",
        settings.speed,
        base.road.describe(),
        first_seed,
        first_seed + a.seeds - 1,
        window.warmup,
        window.duration
    );
    print!("{:<22}", "RMS");
    for (n, u) in Indicators::NAMES.iter().zip(Indicators::UNITS) {
        print!("{:>24}", format!("{} [{}]", n.to_uppercase(), u));
    }
    println!();
    for (k, stats) in &per_variant {
        print!("{:<22}", k.name());
        for (m, s) in stats {
            print!("{:>24}", format!("{m:.5e} +- {s:.1e}"));
        }
        println!();
    }
    println!();
    print!("{:<22}", "% change");
    for n in Indicators::NAMES {
        print!("{:>24}", n.to_uppercase());
    }
    println!();
    for (label, stats) in &changes {
        print!("{:<22}", label.replace('_', " "));
        for (m, s) in stats {
            print!("{:>24}", format!("{m:+.2} +- {s:.2} %"));
        }
        println!();
    }
    ride.print();
    Ok(())
}
