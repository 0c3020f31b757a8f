//! `half_car optimize`: GA tuning of the IDES / INES (model section 8), or with `--pareto` the NSGA-II
//! front of (BVA ratio, BPA ratio) under the same constraints.

use super::common::{self, PlantArgs};
use half_car::config::table;
use half_car::config::{yaml, ParamValue, PlantSettings, RoadSource};
use half_car::metrics::Indicators;
use half_car::tuning::{self, AbsorberBounds, Assessment, Interval, TuningSetup, CONSTRAINED};
use half_car::optimize::{Control, GenerationStats, Settings, Termination};
use crate::plot::{self, Chart, Series, Style};
use anyhow::{anyhow, bail, Result};
use clap::Args;
use std::path::{Path, PathBuf};

/// GA and problem options shared by `optimize` and `report`.
#[derive(Args, Debug, Clone)]
pub struct TuneArgs {
    /// Population size.
    #[arg(long, default_value_t = 50)]
    pub pop: usize,
    /// Generations, counting the initial random population (pop * gens points proposed).
    #[arg(long, default_value_t = 30)]
    pub gens: usize,
    /// Individuals copied unchanged into the next generation.
    #[arg(long, default_value_t = 2)]
    pub elites: usize,
    /// SBX crossover probability per pair.
    #[arg(long, default_value_t = 0.9)]
    pub crossover: f64,
    /// Polynomial mutation probability per variable [default: 1/6].
    #[arg(long)]
    pub mutation: Option<f64>,
    /// GA seed [default: the road seed].
    #[arg(long)]
    pub ga_seed: Option<u64>,
    /// Simulated time per evaluation, s (the study's Fig. 11 road is 10 s long).
    #[arg(long, default_value_t = 10.0)]
    pub duration: f64,
    /// Samples with t <= warmup are left out of the RMS, s. 2 s lets the start-from-rest
    /// transient (body modes decay by e in about 0.7 s) die out; see docs/optimization.md.
    #[arg(long, default_value_t = 2.0)]
    pub warmup: f64,
    /// Weight of the BPA ratio in L.
    #[arg(long, default_value_t = 0.5)]
    pub w_bpa: f64,
    /// Weight of the BVA ratio in L.
    #[arg(long, default_value_t = 0.5)]
    pub w_bva: f64,
    /// Suspension working space Smax, m (constraint RMS(SD) <= Smax/3).
    #[arg(long, default_value_t = 0.1)]
    pub smax: f64,
    /// What L measures of the body: rms (the study's raw RMS) or iso2631 (ISO 2631-1 weighted
    /// RMS, Wk for BVA and We for BPA; model section 12). The constraints are the same.
    #[arg(long, default_value = "rms", value_parser = ["rms", "iso2631"])]
    pub objective: String,
    /// Bounds of b, kg, as LO,HI [default: 1,200].
    #[arg(long, value_name = "LO,HI")]
    pub b_bounds: Option<String>,
    /// Bounds of kb as LO,HI, in N/m (IDES) or N/m^3 (INES) [default: 2000,3000 or 1e5,1e8].
    #[arg(long, value_name = "LO,HI")]
    pub kb_bounds: Option<String>,
    /// Bounds of cb as LO,HI, in N s/m^3 (IDES) or N s/m (INES) [default: 1e5,1e7 or 50,5000].
    #[arg(long, value_name = "LO,HI")]
    pub cb_bounds: Option<String>,
}

impl TuneArgs {
    pub fn ga_settings(&self, road_seed: u64) -> Settings {
        Settings {
            population: self.pop,
            generations: self.gens,
            elites: self.elites,
            crossover_prob: self.crossover,
            mutation_prob: self.mutation,
            seed: self.ga_seed.unwrap_or(road_seed),
            ..Settings::default()
        }
    }

    /// The problem around `settings` (its absorber kind, vehicle, road), at `speeds` on `seeds`.
    pub fn setup(&self, settings: &PlantSettings, base: half_car::sim::RunSpec, speeds: Vec<f64>, seeds: Vec<u64>) -> Result<TuningSetup> {
        let kind = settings.params.kind;
        let d = AbsorberBounds::defaults(kind);
        let bounds = AbsorberBounds {
            b: parse_interval("--b-bounds", self.b_bounds.as_deref(), d.b)?,
            kb: parse_interval("--kb-bounds", self.kb_bounds.as_deref(), d.kb)?,
            cb: parse_interval("--cb-bounds", self.cb_bounds.as_deref(), d.cb)?,
        };
        let mut s = TuningSetup::new(base, self.duration, self.warmup);
        s.speeds = speeds;
        s.seeds = seeds;
        s.w_bpa = self.w_bpa;
        s.w_bva = self.w_bva;
        s.smax = self.smax;
        s.measure = self.objective.parse().map_err(|e| anyhow!("--objective: {e}"))?;
        s.bounds = bounds;
        s.validate().map_err(|e| anyhow!(e))?;
        Ok(s)
    }
}

fn parse_interval(flag: &str, text: Option<&str>, default: Interval) -> Result<Interval> {
    let Some(t) = text else { return Ok(default) };
    let parts: Vec<&str> = t.split(',').collect();
    let num = |s: &str| s.trim().parse::<f64>().ok().filter(|v| v.is_finite());
    match parts.as_slice() {
        [lo, hi] => match (num(lo), num(hi)) {
            (Some(lo), Some(hi)) if lo < hi => Ok(Interval::new(lo, hi)),
            _ => bail!("{flag} '{t}': write LO,HI with finite numbers LO < HI, e.g. 2000,3000"),
        },
        _ => bail!("{flag} '{t}': write LO,HI, e.g. 2000,3000"),
    }
}

#[derive(Args, Debug)]
pub struct OptimizeArgs {
    /// Absorber to tune.
    #[arg(long, default_value = "ides", value_parser = ["ides", "ines"])]
    pub variant: String,
    /// Tune for several speeds at once (m/s, comma separated): L averaged over them, every
    /// constraint at every speed. Default: --speed.
    #[arg(long, value_delimiter = ',', num_args = 1..)]
    pub speeds: Option<Vec<f64>>,
    /// Number of training road seeds: --seed, --seed+1, ... (common random numbers).
    #[arg(long, default_value_t = 1)]
    pub train_seeds: u64,
    #[command(flatten)]
    pub plant: PlantArgs,
    #[command(flatten)]
    pub tune: TuneArgs,
    /// Write the optimum as a ROS 2 parameter file (node half_car).
    #[arg(long, value_name = "FILE.yaml")]
    pub out: Option<PathBuf>,
    /// --plot: best and mean L per generation (with --pareto: the front); --csv: the
    /// per-generation statistics (with --pareto: the front).
    #[command(flatten)]
    pub output: common::OutputArgs,
    /// Also compute the NSGA-II front of (RMS BVA ratio, RMS BPA ratio), started from the GA's
    /// final population; --plot then draws the front with the weighted-sum optimum marked,
    /// --csv writes the front.
    #[arg(long)]
    pub pareto: bool,
}

/// The observer of a GA run: the progress bar, and Ctrl-C (SIGINT) ends the run after the
/// current generation with the best so far (the result says so).
fn tick(bar: &indicatif::ProgressBar) -> impl FnMut(&GenerationStats) -> Control + '_ {
    let interrupted = interrupt_flag();
    move |g| {
        bar.set_position(g.generation as u64);
        bar.set_message(format!("best {:.5}  feasible {}", g.best, g.feasible));
        if interrupted.load(std::sync::atomic::Ordering::Relaxed) {
            Control::Stop
        } else {
            Control::Continue
        }
    }
}

/// Set once SIGINT arrives (registered once per process).
pub fn interrupt_flag() -> std::sync::Arc<std::sync::atomic::AtomicBool> {
    static FLAG: std::sync::OnceLock<std::sync::Arc<std::sync::atomic::AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let f = std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false));
        let _ = signal_hook::flag::register(signal_hook::consts::SIGINT, std::sync::Arc::clone(&f));
        f
    })
    .clone()
}

/// A line saying a run was stopped early, if it was.
pub fn termination_note(what: &str, t: Termination, generations: usize) -> Option<String> {
    match t {
        Termination::Generations => None,
        Termination::Stopped { generation } => {
            Some(format!("{what} interrupted after generation {generation} of {generations}: the result is the best so far"))
        }
    }
}

/// Parameter names the tuned file carries besides the absorber: what the run depends on.
fn file_names(source: RoadSource) -> Vec<&'static str> {
    let mut names = vec![
        "absorber", "front.b", "front.kb", "front.cb", "rear.b", "rear.kb", "rear.cb", "speed", "rate_hz", "road.source",
    ];
    names.extend(match source {
        RoadSource::Iso8608 => &["road.gq_n0", "road.n_min", "road.seed"][..],
        RoadSource::Harmonic => &["road.amplitude", "road.frequency"][..],
        RoadSource::File | RoadSource::Topic => &["road.file"][..],
    });
    names.extend([
        "tyre.contact", "vehicle.ms", "vehicle.i_phi", "vehicle.lf", "vehicle.lr", "vehicle.g", "front.k", "front.c", "front.kt", "front.mu",
        "rear.k", "rear.c", "rear.kt", "rear.mu",
    ]);
    names
}

/// The settings' values for the tuned parameter file, read through the parameter table: every
/// run-time parameter the run depends on, and a read-only one only where it differs from the
/// default. So `ros2 param load` applies the whole file to a running node of default vehicle,
/// and `--params-file` at start reproduces the run in every case.
pub fn file_entries(settings: &PlantSettings) -> Vec<(String, ParamValue)> {
    let defaults = PlantSettings::default();
    file_names(settings.road.source)
        .into_iter()
        .filter_map(|n| table::find(n).map(|d| (n, d)))
        .filter(|(_, d)| !d.read_only || (d.get)(settings) != (d.get)(&defaults))
        .map(|(n, d)| (n.to_string(), (d.get)(settings)))
        .collect()
}

/// Settings with the tuned absorber, at the first scenario's speed and seed.
fn tuned_settings(settings: &PlantSettings, a: &Assessment) -> Result<PlantSettings> {
    let mut s = settings.clone();
    s.params = a.params;
    s.speed = a.scenarios[0].speed;
    s.road.seed = i64::try_from(a.scenarios[0].seed).map_err(|_| anyhow!("seed too large"))?;
    s.validate().map_err(|e| anyhow!("tuned parameters: {e}"))?;
    Ok(s)
}

pub fn run(a: &OptimizeArgs) -> Result<()> {
    if a.train_seeds == 0 {
        bail!("--train-seeds must be at least 1");
    }
    a.output.check("optimize", true, true)?;
    half_car::sim::lanes::Mode::try_from_env().map_err(|e| anyhow!(e))?;
    if let Some(p) = &a.out {
        common::writable("--out", p)?;
    }
    let (settings, profile) = common::load_settings(&a.plant, Some(&a.variant))?;
    common::check_window(a.tune.duration, a.tune.warmup, profile.as_deref())?;
    let base = common::run_spec(&settings, profile)?;
    let speeds = a.speeds.clone().unwrap_or_else(|| vec![settings.speed]);
    let seeds: Vec<u64> = (0..a.train_seeds).map(|i| base.seed + i).collect();
    let setup = a.tune.setup(&settings, base, speeds, seeds)?;
    let ga_settings = a.tune.ga_settings(setup.seeds[0]);

    let started = std::time::Instant::now();
    let bar = common::progress_bar(ga_settings.generations as u64, &format!("GA {}", a.variant), "gen");
    let tuned = tuning::tune(setup.clone(), &ga_settings, tick(&bar)).map_err(|e| anyhow!(e));
    bar.finish_and_clear();
    let tuned = tuned?;
    let ga_wall = started.elapsed().as_secs_f64();
    let interrupted = termination_note("GA", tuned.ga.termination, ga_settings.generations);
    if let Some(n) = &interrupted {
        eprintln!("half_car: warning: {n}");
    }
    let front = if a.pareto && interrupted.is_none() {
        let bar = common::progress_bar(ga_settings.generations as u64, "NSGA-II", "gen");
        // Start from the GA's final population: the front then contains or dominates the
        // weighted-sum optimum (NSGA-II alone, with the same budget, converges less).
        let start: Vec<Vec<f64>> = tuned.ga.population.iter().map(|i| i.x.clone()).collect();
        let f = tuning::pareto(setup.clone(), &ga_settings, &start, tick(&bar)).map_err(|e| anyhow!(e));
        bar.finish_and_clear();
        Some(f?)
    } else {
        None
    };
    let best = &tuned.assessment;
    let on_bounds = tuning::on_bounds(&setup.bounds, &best.params);
    for h in &on_bounds {
        eprintln!("half_car: warning: {}", h.describe());
    }
    let out_settings = tuned_settings(&settings, best)?;

    if let Some(path) = &a.out {
        let comment = format!(
            "half_car optimize: tuned {} (model section 8), L = {:.6} (mean over {} scenario(s): speeds {:?} m/s, seeds {:?}),\n\
             {} s per evaluation, RMS over t > {} s; GA pop {} gens {} seed {}.\n\
             Check: half_car simulate --params {} --duration {} --warmup {} --json\n\
             Run-time parameters only (ros2 param load applies them to a running node), plus any\n\
             read-only (vehicle) value that differs from the default: give those at start with\n\
             --ros-args --params-file.",
            a.variant,
            best.objective,
            best.scenarios.len(),
            setup.speeds,
            setup.seeds,
            setup.duration,
            setup.warmup,
            ga_settings.population,
            ga_settings.generations,
            ga_settings.seed,
            path.display(),
            setup.duration,
            setup.warmup
        );
        let text = yaml::write_params_file("half_car", &file_entries(&out_settings), &comment);
        common::OutputArgs::write(path, &text)?;
    }
    if let Some(path) = &a.output.csv {
        match &front {
            Some(f) => write_front_csv(path, &f.points)?,
            None => write_history_csv(path, &tuned.ga.history)?,
        }
    }
    if let Some(path) = &a.output.plot {
        let chart = match &front {
            Some(f) => front_chart(&f.points, best),
            None => convergence_chart(&tuned.ga.history),
        };
        plot::draw(path, &plot::Figure::new(vec![chart], 1, (560.0, 380.0)))?;
        common::OutputArgs::wrote(path);
    }

    if a.output.json {
        let mut out = serde_json::json!({
            "variant": a.variant,
            "road": setup.run.road.describe(),
            "speeds": setup.speeds,
            "seeds": setup.seeds,
            "duration": setup.duration,
            "warmup": setup.warmup,
            "rate_hz": settings.rate_hz,
            "weights": {"bpa": setup.w_bpa, "bva": setup.w_bva},
            "smax": setup.smax,
            "objective_measure": setup.measure.name(),
            "limits": CONSTRAINED.iter().zip(setup.limits()).map(|(n, l)| (format!("{n}_rms"), serde_json::json!(l))).collect::<serde_json::Map<_, _>>(),
            "bounds": setup.bounds,
            "ga": {"population": ga_settings.population, "generations": ga_settings.generations, "elites": ga_settings.elites,
                   "seed": ga_settings.seed, "evaluations": tuned.ga.evaluations, "wall_s": ga_wall,
                   "termination": tuned.ga.termination, "failed_evaluations": tuned.ga.failures},
            "history": tuned.ga.history,
            "optimum": assessment_json(best),
            "on_bounds": on_bounds,
        });
        if let Some(f) = &front {
            out["pareto"] = serde_json::json!({
                "evaluations": f.nsga2.evaluations,
                "front": f.points.iter().map(assessment_json).collect::<Vec<_>>(),
            });
        }
        println!("{out}");
        return Ok(());
    }
    println!(
        "tuned {} | road {} | speeds {:?} m/s | seeds {:?} | {} s per evaluation, RMS over t > {} s",
        a.variant,
        setup.run.road.describe(),
        setup.speeds,
        setup.seeds,
        setup.duration,
        setup.warmup
    );
    println!(
        "GA pop {} gens {} seed {}: {} evaluations in {:.2} s wall",
        ga_settings.population, ga_settings.generations, ga_settings.seed, tuned.ga.evaluations, ga_wall
    );
    print_assessment(best);
    for h in &on_bounds {
        println!("  on a bound: {}", h.describe());
    }
    if let Some(f) = &front {
        println!("\nPareto front (NSGA-II, {} evaluations): {} points", f.nsga2.evaluations, f.points.len());
        println!("{:>10} {:>10} {:>10}   b_f kb_f cb_f | b_r kb_r cb_r", "BVA ratio", "BPA ratio", "L");
        for p in &f.points {
            println!(
                "{:>10.5} {:>10.5} {:>10.5}   {}",
                p.bva_ratio,
                p.bpa_ratio,
                p.objective,
                absorber_text(&p.params)
            );
        }
    }
    Ok(())
}

fn absorber_text(p: &half_car::physics::HalfCarParams) -> String {
    format!(
        "{:.4} {:.2} {:.5e} | {:.4} {:.2} {:.5e}",
        p.front.b, p.front.kb, p.front.cb, p.rear.b, p.rear.kb, p.rear.cb
    )
}

/// Print an optimum: parameters, per-scenario RMS and ratios, constraint margins.
pub fn print_assessment(a: &Assessment) {
    let k = a.params.kind;
    println!("optimum ({k}): L = {:.6}  (BVA ratio {:.5}, BPA ratio {:.5})", a.objective, a.bva_ratio, a.bpa_ratio);
    for (axle, p) in [("front", a.params.front), ("rear", a.params.rear)] {
        println!("  {axle:<5} b = {:.6} kg, kb = {:.6e} {}, cb = {:.6e} {}", p.b, p.kb, k.kb_unit(), p.cb, k.cb_unit());
    }
    for sc in &a.scenarios {
        println!("  speed {} m/s, seed {}: L = {:.6}", sc.speed, sc.seed, sc.objective);
        println!("    {:<6} {:>14} {:>14} {:>9} {:>12}", "RMS", "tuned", "original", "change", "margin");
        for (j, ((n, u), (r, r0))) in Indicators::NAMES
            .iter()
            .zip(Indicators::UNITS)
            .zip(sc.rms.to_array().into_iter().zip(sc.rms0.to_array()))
            .enumerate()
        {
            let margin = if j >= 2 { format!("{:+.1}%", 100.0 * sc.margins[j - 2]) } else { String::new() };
            println!("    {:<6} {:>14.6e} {:>14.6e} {:>8.2}% {:>12}  {u}", n.to_uppercase(), r, r0, 100.0 * (r / r0 - 1.0), margin);
        }
    }
    println!("  margin = 1 - RMS/limit (>= 0: constraint met); total violation {}", a.violation);
}

pub fn assessment_json(a: &Assessment) -> serde_json::Value {
    serde_json::json!({
        "params": a.params,
        "objective": a.objective,
        "bva_ratio": a.bva_ratio,
        "bpa_ratio": a.bpa_ratio,
        "violation": a.violation,
        "scenarios": a.scenarios.iter().map(|s| {
            let mut o = serde_json::json!({
                "speed": s.speed, "seed": s.seed, "objective": s.objective,
                "rms": common::rms_json(&s.rms), "rms_original": common::rms_json(&s.rms0),
                "ratio": s.ratio,
                "margins": CONSTRAINED.iter().zip(s.margins).map(|(n, m)| (n.to_string(), serde_json::json!(m))).collect::<serde_json::Map<_, _>>(),
            });
            o["feasible"] = serde_json::json!(s.margins.iter().all(|m| *m >= 0.0));
            o
        }).collect::<Vec<_>>(),
    })
}

fn write_history_csv(path: &Path, history: &[GenerationStats]) -> Result<()> {
    let mut s = String::from("generation,best_L,mean_L,feasible,min_violation,evaluations\n");
    for g in history {
        s.push_str(&format!("{},{:?},{:?},{},{:?},{}\n", g.generation, g.best, g.mean, g.feasible, g.min_violation, g.evaluations));
    }
    common::OutputArgs::write(path, &s)
}

fn write_front_csv(path: &Path, front: &[Assessment]) -> Result<()> {
    let mut s = String::from("bva_ratio,bpa_ratio,L,b_f,kb_f,cb_f,b_r,kb_r,cb_r\n");
    for p in front {
        let (f, r) = (p.params.front, p.params.rear);
        s.push_str(&format!(
            "{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?},{:?}\n",
            p.bva_ratio, p.bpa_ratio, p.objective, f.b, f.kb, f.cb, r.b, r.kb, r.cb
        ));
    }
    common::OutputArgs::write(path, &s)
}

fn convergence_chart(history: &[GenerationStats]) -> Chart {
    let pts = |f: fn(&GenerationStats) -> f64| history.iter().map(|g| (g.generation as f64, f(g))).collect::<Vec<_>>();
    Chart::new("GA convergence: L = 0.5 BPA/BPA\u{2080} + 0.5 BVA/BVA\u{2080} (1 = original)", "generation", "objective L [-]")
        .with(Series::new("best", pts(|g| g.best), Style::Line, 0))
        .with(Series::new("population mean (feasible)", pts(|g| g.mean), Style::Dashed, 1))
}

fn front_chart(front: &[Assessment], best: &Assessment) -> Chart {
    Chart::new("Pareto front (NSGA-II), RMS relative to the original suspension", "BVA / BVA of original [-]", "BPA / BPA of original [-]")
        .with(Series::new("front", front.iter().map(|p| (p.bva_ratio, p.bpa_ratio)).collect(), Style::Points, 0))
        .with(Series::new(
            format!("weighted-sum optimum, L = {:.4}", best.objective),
            vec![(best.bva_ratio, best.bpa_ratio)],
            Style::Markers,
            1,
        ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use half_car::physics::{AbsorberKind, AbsorberParams};

    #[test]
    fn tuned_file_loads_back_into_the_same_parameters() {
        // Awkward values (many digits, a changed vehicle, the INES kind) must survive exactly.
        let mut s = PlantSettings::default();
        s.params.kind = AbsorberKind::Ines;
        s.params.front = AbsorberParams { b: 123.456789012345, kb: 3.3333333333333335e7, cb: 987.6543210987654 };
        s.params.rear = AbsorberParams { b: 1.0000000000000002, kb: 1e5, cb: 4999.999999999999 };
        s.params.vehicle.ms = 701.25;
        s.params.vehicle.front.c = 1234.5;
        s.speed = 35.0;
        s.road.seed = 42;
        s.road.gq_n0 = 256e-6;
        let text = yaml::write_params_file("half_car", &file_entries(&s), "test\nsecond line");
        let back = common::settings_from_params_text(&text).unwrap();
        assert_eq!(back.params, s.params);
        assert_eq!((back.speed, back.road.seed, back.road.gq_n0, back.rate_hz), (35.0, 42, 256e-6, s.rate_hz));
        // Every name is a table parameter (a typo would silently drop it), and the entries are
        // those names less the read-only ones at their default (here all but ms and front.c).
        assert!(file_names(s.road.source).iter().all(|n| table::find(n).is_some()));
        let read_only_at_default = file_names(s.road.source)
            .iter()
            .filter(|n| table::find(n).unwrap().read_only && !["vehicle.ms", "front.c"].contains(n))
            .count();
        assert_eq!(file_entries(&s).len(), file_names(s.road.source).len() - read_only_at_default);
        // The ROS node's own loader (`half_car_node --ros-args --params-file`) agrees.
        let path = std::env::temp_dir().join(format!("half_car_tuned_{}.yaml", std::process::id()));
        std::fs::write(&path, &text).unwrap();
        let ros_args = ["--ros-args".to_string(), "--params-file".to_string(), path.display().to_string()];
        let a = half_car::ros::args::parse(&ros_args, "half_car", half_car::ros::node::declares).unwrap();
        let node_settings = half_car::ros::node::settings_from_args(&a).unwrap();
        std::fs::remove_file(&path).ok();
        assert_eq!(node_settings.params, s.params);
        assert_eq!((node_settings.speed, node_settings.road.seed), (35.0, 42));
    }

    #[test]
    fn tuned_file_resimulated_gives_the_printed_figures() {
        // Tune briefly, write the file, load it as `simulate --params` does, run it and the
        // original afresh: the RMS values and L must be the ones the tuning reported.
        let settings = PlantSettings::default();
        let base = settings.run_spec(None).unwrap();
        let mut setup = TuningSetup::new(base, 3.0, 1.0);
        setup.bounds = AbsorberBounds::defaults(half_car::physics::AbsorberKind::Ides);
        let ga = Settings { population: 8, generations: 3, seed: 4, ..Settings::default() };
        let tuned = tuning::tune(setup, &ga, |_| {}).unwrap().assessment;
        let text = yaml::write_params_file("half_car", &file_entries(&tuned_settings(&settings, &tuned).unwrap()), "t");
        let loaded = common::settings_from_params_text(&text).unwrap();
        let spec = loaded.run_spec(None).unwrap();
        let rms = half_car::sim::run_rms(&mut spec.build(), 3.0, 1.0).unwrap().rms;
        let mut orig = spec.params;
        orig.kind = AbsorberKind::Original;
        let rms0 = half_car::sim::run_rms(&mut spec.with_params(orig).build(), 3.0, 1.0).unwrap().rms;
        let sc = &tuned.scenarios[0];
        assert_eq!(rms, sc.rms);
        assert_eq!(rms0, sc.rms0);
        let l = 0.5 * rms.bpa / rms0.bpa + 0.5 * rms.bva / rms0.bva;
        assert!((l / tuned.objective - 1.0).abs() < 1e-12, "{l} vs {}", tuned.objective);
    }

    #[test]
    fn bounds_flags_are_checked() {
        let d = Interval::new(1.0, 2.0);
        assert_eq!(parse_interval("--kb-bounds", Some("2000, 3000"), d).unwrap(), Interval::new(2000.0, 3000.0));
        assert_eq!(parse_interval("--kb-bounds", None, d).unwrap(), d);
        for bad in ["3000,2000", "1", "a,b", "1,2,3", "nan,2"] {
            let e = parse_interval("--kb-bounds", Some(bad), d).unwrap_err().to_string();
            assert!(e.contains("--kb-bounds"), "{bad}: {e}");
        }
    }
}
