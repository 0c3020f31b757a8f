//! `half_car record-demo` (hidden): drive the plant with the batch loop and record every step
//! through the real [`Recorder`], as the node does. Used by the recording tests (SIGTERM,
//! SIGKILL, determinism) and to make sample recordings without ROS.

use super::common::{self, PlantArgs};
use crate::config::table::{self, Typing};
use crate::config::ParamValue;
use crate::recorder::plant::PlantChannels;
use crate::recorder::{node_topics, now_ns, resolve_path, Recorder, RecorderOptions};
use anyhow::{anyhow, bail, Result};
use clap::Args;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

#[derive(Args, Debug)]
pub struct RecordDemoArgs {
    /// Recording file [default: record.path, or recordings/half_car_<UTC>.mcap].
    #[arg(long, value_name = "FILE.mcap")]
    pub out: Option<PathBuf>,
    /// Half-car variant: original, ines or ides.
    #[arg(long, value_parser = ["original", "ines", "ides"])]
    pub variant: Option<String>,
    /// Simulated duration, s.
    #[arg(long, default_value_t = 10.0)]
    pub duration: f64,
    /// Simulated seconds per wall second; 0 runs as fast as possible.
    #[arg(long, default_value_t = 0.0)]
    pub real_time_factor: f64,
    /// Change parameters during the run: `T:name=value` (simulated time T, s), repeatable.
    #[arg(long = "set", value_name = "T:NAME=VALUE")]
    pub set: Vec<String>,
    /// Longest time between chunk flushes, s.
    #[arg(long, default_value_t = 0.5)]
    pub flush_period: f64,
    #[command(flatten)]
    pub plant: PlantArgs,
}

fn parse_set(s: &str) -> Result<(f64, String, ParamValue)> {
    let err = || anyhow!("--set '{s}': write T:NAME=VALUE, e.g. 20:front.b=150");
    let (t, rest) = s.split_once(':').ok_or_else(err)?;
    let (name, value) = rest.split_once('=').ok_or_else(err)?;
    let t: f64 = t.trim().parse().map_err(|_| err())?;
    Ok((
        t,
        name.trim().to_string(),
        ParamValue::parse_cli(value.trim()),
    ))
}

pub fn run(a: &RecordDemoArgs) -> Result<()> {
    let (mut settings, profile) = common::load_settings(&a.plant, a.variant.as_deref())?;
    common::check_window(a.duration, 0.0, profile.as_deref())?;
    if !(a.real_time_factor.is_finite() && a.real_time_factor >= 0.0) {
        bail!("--real-time-factor {} must be >= 0", a.real_time_factor);
    }
    if !(a.flush_period.is_finite() && a.flush_period > 0.0 && a.flush_period <= 1.0) {
        bail!("--flush-period {} must be in (0, 1] s", a.flush_period);
    }
    let mut sets = a
        .set
        .iter()
        .map(|s| parse_set(s))
        .collect::<Result<Vec<_>>>()?;
    sets.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut sim = common::run_spec(&settings, profile)?.build();
    let path = a
        .out
        .clone()
        .unwrap_or_else(|| resolve_path(&settings.record_path));
    let mut opts = RecorderOptions::new(&path);
    opts.flush_period = Duration::from_secs_f64(a.flush_period);
    // As fast as possible on simulated time: the loop waits for the recorder, nothing drops.
    opts.wait_when_full = a.real_time_factor == 0.0;
    let rec = Recorder::start(opts, node_topics()).map_err(|e| anyhow!(e))?;
    let mut ch = PlantChannels::new(&rec, &settings, "/half_car");
    let stop = Arc::new(AtomicBool::new(false));
    for sig in [signal_hook::consts::SIGTERM, signal_hook::consts::SIGINT] {
        signal_hook::flag::register(sig, stop.clone())?;
    }
    eprintln!("recording {}", path.display());
    ch.record_declared(&rec, 0.0, &settings, now_ns());
    let total = (a.duration / sim.dt()).round() as u64;
    let started = Instant::now();
    let mut next_diag = 0.0;
    let mut pending = sets.into_iter().peekable();
    while sim.steps() < total && !stop.load(Ordering::Relaxed) {
        // Changes due at the current time apply to the next step (samples with t > T).
        let mut changes = Vec::new();
        while let Some((_, n, v)) = pending.next_if(|(t, _, _)| *t <= sim.time() + 0.5 * sim.dt()) {
            changes.push((n, v));
        }
        if !changes.is_empty() {
            let next = table::apply(&settings, &changes, Typing::Lenient, true)
                .map_err(|e| anyhow!("--set at t = {} s: {e}", sim.time()))?;
            ch.record_changed(&rec, sim.time(), &settings, &next, now_ns());
            settings = next;
            sim.set_params(settings.params);
            ch.retune(&settings);
        }
        let s = sim.step().map_err(|e| anyhow!("simulation failed: {e}"))?;
        if a.real_time_factor > 0.0 {
            let due = Duration::from_secs_f64(s.t / a.real_time_factor);
            if let Some(wait) = due.checked_sub(started.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        ch.record_sample(&rec, &s, &settings, now_ns());
        if s.t >= next_diag {
            ch.record_diagnostics(&rec, s.t, now_ns());
            next_diag += 1.0;
        }
    }
    let summary = rec.finish();
    let st = &summary.status;
    let counts: serde_json::Map<String, serde_json::Value> = summary
        .counts
        .iter()
        .map(|(t, c)| (t.clone(), serde_json::json!(c)))
        .collect();
    println!(
        "{}",
        serde_json::json!({
            "path": path.display().to_string(), "steps": sim.steps(), "t_end": sim.time(),
            "interrupted": stop.load(Ordering::Relaxed), "written": st.written, "dropped_full": st.dropped_full,
            "dropped_failed": st.dropped_failed, "flushes": st.flushes, "error": st.error, "counts": counts,
            "wall_s": started.elapsed().as_secs_f64(),
        })
    );
    if let Some(e) = &st.error {
        bail!("recording failed: {e}");
    }
    Ok(())
}
