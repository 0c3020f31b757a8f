//! `half_car report`: the study's comparison (Figs. 9-11, Tables 5-6 analogue). At each speed
//! the IDES and the INES are tuned by the GA on the training seed(s) (--seed ... --seed+T-1),
//! then original, untuned IDES (model section 3 values), tuned IDES and tuned INES are simulated on the
//! training seeds and on held-out seeds (the N after them): a table and a grouped bar chart,
//! the ride figures (model section 12) of each row, and with `--csv` one row per speed, row,
//! seed set and seed (the RMS and the ride figures).

use super::common::{self, PlantArgs};
use super::compare_ride;
use super::optimize::TuneArgs;
use half_car::metrics::Indicators;
use half_car::tuning::{self, Goal, SuspensionProblem};
use half_car::physics::{AbsorberKind, HalfCarParams};
use half_car::sim;
use crate::plot::{self, Chart, Series, Style};
use anyhow::{anyhow, bail, Result};
use clap::Args;

#[derive(Args, Debug)]
pub struct ReportArgs {
    /// Speeds, m/s (each tuned separately).
    #[arg(long, value_delimiter = ',', num_args = 1.., default_value = "5,15,35")]
    pub speeds: Vec<f64>,
    /// Training road seeds: the GA scores every candidate on --seed ... --seed+T-1 (mean L,
    /// constraints on each). 1 is the study's setup (one road realisation).
    #[arg(long, default_value_t = 1)]
    pub train_seeds: u64,
    /// Held-out road seeds for evaluation only: the N seeds after the training seeds.
    #[arg(long, default_value_t = 10)]
    pub seeds: u64,
    #[command(flatten)]
    pub plant: PlantArgs,
    #[command(flatten)]
    pub tune: TuneArgs,
    /// --plot: grouped bar chart of held-out mean RMS per indicator.
    #[command(flatten)]
    pub out: common::OutputArgs,
}

const ROWS: [&str; 4] = ["original", "untuned IDES", "tuned IDES", "tuned INES"];

/// One row (variant) at one speed.
struct Row {
    params: HalfCarParams,
    /// RMS on each training seed.
    train: Vec<Indicators>,
    train_objective: Vec<f64>,
    /// RMS on each held-out seed.
    held_out: Vec<Indicators>,
    held_out_objective: Vec<f64>,
    /// % change vs original on each held-out seed.
    change: Vec<Indicators>,
    /// The batch runs on each training and held-out seed, for the ride figures (model section 12).
    train_runs: Vec<sim::RunRms>,
    held_out_runs: Vec<sim::RunRms>,
}

impl Row {
    /// Mean L on the held-out seeds (on the training seeds when there are none): above 1 the
    /// row is worse than the original suspension on those roads.
    fn judged_objective(&self) -> f64 {
        let xs = if self.held_out_objective.is_empty() { &self.train_objective } else { &self.held_out_objective };
        xs.iter().sum::<f64>() / xs.len() as f64
    }

    fn worse_than_original(&self) -> bool {
        self.judged_objective() > 1.0
    }
}

struct SpeedBlock {
    speed: f64,
    rows: Vec<Row>,
    evaluations: [usize; 2],
}

pub fn run(a: &ReportArgs) -> Result<()> {
    if a.speeds.is_empty() {
        bail!("--speeds needs at least one speed");
    }
    a.out.check("report", true, true)?;
    half_car::sim::lanes::Mode::try_from_env().map_err(|e| anyhow!(e))?;
    let (settings, profile) = common::load_settings(&a.plant, Some("ides"))?;
    common::check_window(a.tune.duration, a.tune.warmup, profile.as_deref())?;
    let base = common::run_spec(&settings, profile.clone())?;
    if a.train_seeds == 0 {
        bail!("--train-seeds must be at least 1");
    }
    let train: Vec<u64> = (0..a.train_seeds).map(|i| base.seed + i).collect();
    let held_out: Vec<u64> = (0..a.seeds).map(|i| base.seed + a.train_seeds + i).collect();
    let ga_settings = a.tune.ga_settings(base.seed);
    let started = std::time::Instant::now();
    let mut blocks = Vec::new();
    for &speed in &a.speeds {
        let mut tuned = Vec::new();
        let mut evaluations = [0; 2];
        for (k, kind) in [AbsorberKind::Ides, AbsorberKind::Ines].into_iter().enumerate() {
            let (s, _) = common::load_settings(&a.plant, Some(kind.name()))?;
            let setup = tune_args_for(&a.tune, kind).setup(&s, base.with_params(s.params), vec![speed], train.clone())?;
            let bar = common::progress_bar(ga_settings.generations as u64, &format!("{kind} at {speed} m/s"), "gen");
            let t = tuning::tune(setup, &ga_settings, |g| bar.set_position(g.generation as u64)).map_err(|e| anyhow!(e));
            bar.finish_and_clear();
            let t = t?;
            evaluations[k] = t.ga.evaluations;
            tuned.push(t.assessment.params);
        }
        // Every row is scored by the same problem machinery on training + held-out seeds.
        let mut all_seeds = train.clone();
        all_seeds.extend(&held_out);
        let nt = train.len();
        let untuned = settings.params;
        let variants = [untuned, untuned, tuned[0], tuned[1]];
        let mut rows = Vec::new();
        for (i, params) in variants.into_iter().enumerate() {
            let mut s = settings.clone();
            s.params = params;
            let setup = tune_args_for(&a.tune, params.kind).setup(&s, base.with_params(params), vec![speed], all_seeds.clone())?;
            let problem = SuspensionProblem::new(setup, Goal::WeightedSum).map_err(|e| anyhow!(e))?;
            let asses = problem.assess(&params).map_err(|e| anyhow!(e))?;
            let rms = |sc: &tuning::ScenarioResult| if i == 0 { sc.rms0 } else { sc.rms };
            let objective = |sc: &tuning::ScenarioResult| if i == 0 { 1.0 } else { sc.objective };
            let (first, rest) = asses.scenarios.split_at(nt);
            let row_params = if i == 0 { HalfCarParams { kind: AbsorberKind::Original, ..params } } else { params };
            let specs: Vec<sim::RunSpec> = all_seeds.iter().map(|&seed| sim::RunSpec { seed, speed, ..base.with_params(row_params) }).collect();
            let mut runs = sim::lanes::run_rms_batch(&specs, a.tune.duration, a.tune.warmup)
                .into_iter()
                .zip(&all_seeds)
                .map(|(r, seed)| r.map_err(|e| anyhow!("{} at {speed} m/s, seed {seed}: {e}", ROWS[i])))
                .collect::<Result<Vec<_>>>()?;
            let held_out_runs = runs.split_off(nt);
            rows.push(Row {
                train_runs: runs,
                held_out_runs,
                params: row_params,
                train: first.iter().map(rms).collect(),
                train_objective: first.iter().map(objective).collect(),
                held_out: rest.iter().map(rms).collect(),
                held_out_objective: rest.iter().map(objective).collect(),
                change: rest.iter().map(|sc| rms(sc).zip_with(&sc.rms0, |x, y| 100.0 * (x / y - 1.0))).collect(),
            });
        }
        for (label, r) in ROWS.iter().zip(&rows).skip(1) {
            if r.worse_than_original() {
                let roads = if a.seeds > 0 { "held-out" } else { "training" };
                eprintln!(
                    "half_car: warning: {label} at {speed} m/s is worse than the original on the {roads} roads (mean L = {:.4} > 1){}",
                    r.judged_objective(),
                    if label.starts_with("tuned") { ": the tuning does not carry over; more --train-seeds or a longer --duration help" } else { "" }
                );
            }
        }
        blocks.push(SpeedBlock { speed, rows, evaluations });
    }
    let wall = started.elapsed().as_secs_f64();
    if let Some(path) = &a.out.csv {
        let mut rows: Vec<(Vec<String>, &sim::RunRms)> = Vec::new();
        for b in &blocks {
            for (label, r) in ROWS.iter().zip(&b.rows) {
                for (set, runs, seeds) in [("train", &r.train_runs, &train), ("held_out", &r.held_out_runs, &held_out)] {
                    rows.extend(runs.iter().zip(seeds.iter()).map(|(run, seed)| (vec![format!("{:?}", b.speed), label.to_string(), set.to_string(), seed.to_string()], run)));
                }
            }
        }
        common::OutputArgs::write(path, &common::runs_csv(&["speed", "row", "set", "seed"], &rows))?;
    }
    if let Some(path) = &a.out.plot {
        plot::draw(path, &bar_charts(&blocks, a.seeds > 0))?;
        common::OutputArgs::wrote(path);
    }
    let stats = |xs: &[f64]| if xs.is_empty() { (f64::NAN, f64::NAN) } else { common::mean_std(xs) };
    let column = |v: &[Indicators], j: usize| v.iter().map(|i| i.to_array()[j]).collect::<Vec<f64>>();
    if a.out.json {
        let blocks_json: Vec<serde_json::Value> = blocks
            .iter()
            .map(|b| {
                let rows: serde_json::Map<String, serde_json::Value> = ROWS
                    .iter()
                    .zip(&b.rows)
                    .map(|(label, r)| {
                        let ms = |v: &[Indicators]| -> serde_json::Value {
                            Indicators::NAMES
                                .iter()
                                .enumerate()
                                .map(|(j, n)| {
                                    let (m, s) = stats(&column(v, j));
                                    (n.to_string(), serde_json::json!({"mean": m, "std": s}))
                                })
                                .collect::<serde_json::Map<_, _>>()
                                .into()
                        };
                        let (lm, ls) = stats(&r.held_out_objective);
                        let (tm, ts) = stats(&r.train_objective);
                        (
                            label.to_string(),
                            serde_json::json!({
                                "params": r.params,
                                "train": {"rms": ms(&r.train), "objective": {"mean": tm, "std": ts}, "ride": compare_ride::stats_json(&r.train_runs)},
                                "held_out": {"rms": ms(&r.held_out), "percent_change_vs_original": ms(&r.change),
                                             "objective": {"mean": lm, "std": ls}, "ride": compare_ride::stats_json(&r.held_out_runs)},
                                "worse_than_original": r.worse_than_original(),
                            }),
                        )
                    })
                    .collect();
                serde_json::json!({"speed": b.speed, "ga_evaluations": {"ides": b.evaluations[0], "ines": b.evaluations[1]}, "rows": rows})
            })
            .collect();
        let out = serde_json::json!({
            "road": base.road.describe(),
            "train_seeds": train,
            "held_out_seeds": held_out,
            "duration": a.tune.duration,
            "warmup": a.tune.warmup,
            "ga": {"population": ga_settings.population, "generations": ga_settings.generations, "seed": ga_settings.seed},
            "wall_s": wall,
            "speeds": blocks_json,
        });
        println!("{out}");
        return Ok(());
    }
    println!(
        "road {} | tuned on seeds {:?} | held-out seeds {:?} | {} s runs, RMS over t > {} s | GA pop {} gens {} seed {} | {:.1} s wall",
        base.road.describe(),
        train,
        held_out,
        a.tune.duration,
        a.tune.warmup,
        ga_settings.population,
        ga_settings.generations,
        ga_settings.seed,
        wall
    );
    for b in &blocks {
        println!("\n== {} m/s (GA evaluations: IDES {}, INES {})", b.speed, b.evaluations[0], b.evaluations[1]);
        println!("{:<13} {:>24}   absorber front | rear (b kg, kb, cb)", "", "L train | held-out");
        for (label, r) in ROWS.iter().zip(&b.rows) {
            let (lm, ls) = stats(&r.held_out_objective);
            let abs = if r.params.kind.has_node() {
                format!(
                    "{:.1} {:.4e} {:.4e} | {:.1} {:.4e} {:.4e}",
                    r.params.front.b, r.params.front.kb, r.params.front.cb, r.params.rear.b, r.params.rear.kb, r.params.rear.cb
                )
            } else {
                "-".into()
            };
            let (tm, _) = stats(&r.train_objective);
            let flag = if r.worse_than_original() { "   <- worse than the original (L > 1)" } else { "" };
            println!("{label:<13} {:>24}   {abs}{flag}", format!("{tm:.4} | {lm:.4} +- {ls:.4}"));
        }
        print!("{:<13}", "RMS train");
        for (n, u) in Indicators::NAMES.iter().zip(Indicators::UNITS) {
            print!("{:>24}", format!("{} [{}]", n.to_uppercase(), u));
        }
        println!();
        for (label, r) in ROWS.iter().zip(&b.rows) {
            print!("{label:<13}");
            for j in 0..6 {
                print!("{:>24}", format!("{:.5e}", stats(&column(&r.train, j)).0));
            }
            println!();
        }
        if a.seeds > 0 {
            println!("{:<13}", "% vs original, held-out mean +- std");
            for (label, r) in ROWS.iter().zip(&b.rows).skip(1) {
                print!("{label:<13}");
                for j in 0..6 {
                    let (m, s) = stats(&column(&r.change, j));
                    print!("{:>24}", format!("{m:+.2} +- {s:.2} %"));
                }
                println!();
            }
        }
        let judged = |r: &Row| if a.seeds > 0 { compare_ride::stats_of(&r.held_out_runs) } else { compare_ride::stats_of(&r.train_runs) };
        let stats: Vec<compare_ride::Stats> = b.rows.iter().map(judged).collect();
        let cols: Vec<(String, &compare_ride::Stats, bool)> = ROWS.iter().zip(&stats).map(|(l, st)| (l.to_string(), st, false)).collect();
        compare_ride::print_columns(if a.seeds > 0 { "ride, held-out mean +- std" } else { "ride, training mean +- std" }, &cols);
    }
    Ok(())
}

/// The kb and cb bound flags are in IDES units; the INES is tuned in its default box.
fn tune_args_for(t: &TuneArgs, kind: AbsorberKind) -> TuneArgs {
    match kind {
        AbsorberKind::Ines => TuneArgs { kb_bounds: None, cb_bounds: None, ..t.clone() },
        _ => t.clone(),
    }
}

/// One panel per indicator: held-out mean RMS (training mean when there is none) per speed
/// (a categorical axis: the speeds are cases, not a scale), one bar per variant, error bars of
/// one standard deviation over the seeds; one legend for the figure.
fn bar_charts(blocks: &[SpeedBlock], held_out: bool) -> plot::Figure {
    fn set(r: &Row, held_out: bool) -> &[Indicators] {
        if held_out { &r.held_out } else { &r.train }
    }
    let n = blocks.first().map_or(0, |b| set(&b.rows[0], held_out).len());
    let charts = (0..6)
        .map(|j| {
            let mut c = Chart::new(
                format!("{}: {}", Indicators::NAMES[j].to_uppercase(), Indicators::LABELS[j]),
                "speed",
                format!("RMS {} [{}]", Indicators::NAMES[j].to_uppercase(), Indicators::UNITS[j]),
            );
            c.categories = blocks.iter().map(|b| format!("{} m/s", b.speed)).collect();
            for k in 0..ROWS.len() {
                let stats: Vec<(f64, f64)> = blocks
                    .iter()
                    .map(|b| common::mean_std(&set(&b.rows[k], held_out).iter().map(|i| i.to_array()[j]).collect::<Vec<f64>>()))
                    .collect();
                let pts = stats.iter().enumerate().map(|(i, s)| (i as f64, s.0)).collect();
                let mut series = Series::new("", pts, Style::Bars, k);
                if n > 1 {
                    series = series.with_errors(stats.iter().map(|s| s.1).collect());
                }
                c = c.with(series);
            }
            c
        })
        .collect();
    let which = if held_out { "held-out" } else { "training" };
    let title = if n > 1 {
        format!("RMS over {n} {which} road seeds: bars = mean, error bars = \u{b1}1 standard deviation")
    } else {
        format!("RMS on {n} {which} road seed")
    };
    let legend = ROWS.iter().enumerate().map(|(k, l)| Series::key(*l, Style::Bars, k)).collect();
    plot::Figure::new(charts, 3, (330.0, 250.0))
        .titled(title)
        .with_legend(legend)
}
