//! `half_car simulate`: one run, RMS of the six indicators over (warmup, duration]; `--csv`
//! writes one row (variant, speed, seed, the RMS and the ride figures).

use super::common::{self, PlantArgs, RunWindow};
use half_car::metrics::Indicators;
use half_car::sim;
use anyhow::{anyhow, Result};
use clap::Args;

#[derive(Args, Debug)]
pub struct SimulateArgs {
    /// Half-car variant: original, ines or ides [default: ides, or the params file's].
    #[arg(long, value_parser = ["original", "ines", "ides"])]
    pub variant: Option<String>,
    #[command(flatten)]
    pub window: RunWindow,
    #[command(flatten)]
    pub plant: PlantArgs,
    #[command(flatten)]
    pub out: common::OutputArgs,
    /// Drive the plant by these forces instead (`front,rear` N per control period of
    /// sync.period_s) and print the State at every period boundary as JSON lines.
    #[arg(long, value_name = "FILE.csv")]
    pub forces: Option<std::path::PathBuf>,
}

pub fn run(a: &SimulateArgs) -> Result<()> {
    if let Some(f) = &a.forces {
        return super::simulate_forces::run(&a.plant, a.variant.as_deref(), f);
    }
    a.out.check("simulate", true, false)?;
    let (settings, profile) = common::load_settings(&a.plant, a.variant.as_deref())?;
    let window = a.window.resolve(profile.as_deref())?;
    let spec = common::run_spec(&settings, profile)?;
    let started = std::time::Instant::now();
    let summary = sim::run_rms(&mut spec.build(), window.duration, window.warmup).map_err(|e| anyhow!("simulation failed: {e}"))?;
    let wall = started.elapsed().as_secs_f64();
    if let Some(path) = &a.out.csv {
        let lead = vec![settings.params.kind.name().to_string(), format!("{:?}", settings.speed), spec.seed.to_string()];
        common::OutputArgs::write(path, &common::runs_csv(&["variant", "speed", "seed"], &[(lead, &summary)]))?;
    }
    if a.out.json {
        let mut obj = common::rms_json(&summary.rms);
        obj.extend(common::ride_json(summary.ride.as_ref()));
        obj.insert("variant".into(), serde_json::json!(settings.params.kind.name()));
        obj.insert("speed".into(), serde_json::json!(settings.speed));
        obj.insert("road".into(), serde_json::json!(spec.road.describe()));
        obj.insert("seed".into(), serde_json::json!(spec.seed));
        obj.insert("rate_hz".into(), serde_json::json!(settings.rate_hz));
        obj.insert("duration".into(), serde_json::json!(window.duration));
        obj.insert("warmup".into(), serde_json::json!(window.warmup));
        obj.insert("samples".into(), serde_json::json!(summary.samples));
        obj.insert("params".into(), serde_json::to_value(settings.params)?);
        obj.insert("wall_s".into(), serde_json::json!(wall));
        println!("{}", serde_json::Value::Object(obj));
    } else {
        println!(
            "variant {} | speed {} m/s | road {} | seed {} | step {} s | RMS over ({}, {}] s, {} samples",
            settings.params.kind, settings.speed, spec.road.describe(), spec.seed, spec.dt, window.warmup, window.duration, summary.samples
        );
        for ((label, unit), v) in Indicators::LABELS.iter().zip(Indicators::UNITS).zip(summary.rms.to_array()) {
            println!("  {label:<30} {v:>14.6e} {unit}");
        }
        common::print_ride(summary.ride.as_ref());
        eprintln!("({:.0} simulated s per wall s)", window.duration / wall.max(1e-9));
    }
    Ok(())
}
