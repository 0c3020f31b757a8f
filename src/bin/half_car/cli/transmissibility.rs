//! `half_car transmissibility`: one random-road run (or a recording, `--recording`), leakage-
//! corrected Welch H1 and coherence from the road height
//! under the front wheel to each of the six indicators, beside the closed-form transfer function
//! of the same configuration (the linear model, rear path delayed; docs/comfort.md, docs/model.md
//! section 6.1). For the original variant they agree where the coherence is high; for IDES/INES
//! the closed form leaves out the absorber branch, and the difference is what it does.

use super::common::{self, PlantArgs, RunWindow};
use super::reading::{self, ReadArgs};
use crate::plot::{self, Chart, Series, Style};
use half_car::analysis::io_series::io_series_of_file;
use half_car::frequency_response::transmissibility::{closed_form, estimate, segment_length};
use half_car::metrics::spectrum::Transfer;
use half_car::metrics::Indicators;
use half_car::physics::HalfCarParams;
use anyhow::{anyhow, bail, Result};
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Debug)]
pub struct TransmissibilityArgs {
    /// Half-car variant: original, ines or ides [default: ides, or the params file's].
    #[arg(long, value_parser = ["original", "ines", "ides"])]
    pub variant: Option<String>,
    /// Welch segment length, samples [default: the next power of two above 8 slowest decay
    /// times plus the rear delay: 8192 at 1 kHz for the defaults]. Hann, 75 % overlap.
    #[arg(long)]
    pub nperseg: Option<usize>,
    /// Frequencies reported, Hz, as LO,HI.
    #[arg(long, default_value = "0.5,20")]
    pub band: String,
    /// Estimate from this recording instead of a run: the road input from its per-step
    /// road_input channel, the outputs recomputed from its State samples with its recorded
    /// parameters (as `analyze`); --warmup/--duration select warmup < t <= duration of its
    /// samples (all by default); the plant flags are not used.
    #[arg(long, value_name = "FILE.mcap")]
    pub recording: Option<PathBuf>,
    #[command(flatten)]
    pub read: ReadArgs,
    #[command(flatten)]
    pub window: RunWindow,
    #[command(flatten)]
    pub plant: PlantArgs,
    #[command(flatten)]
    pub out: common::OutputArgs,
}

/// The input and output series and the configuration they came from.
struct Data {
    road: Vec<f64>,
    out: Vec<Indicators>,
    fs: f64,
    params: HalfCarParams,
    speed: f64,
    road_desc: String,
    seed: Option<u64>,
    duration: f64,
    warmup: f64,
}

/// Coherence above which bins are judged (text) and plotted (the H1 points).
const COH: [f64; 2] = [0.95, 0.99];

/// CSV rows: one per frequency bin, `f_hz` then for each indicator `|H1|`, phase [rad],
/// coherence and the closed form's magnitude and phase.
pub fn run(a: &TransmissibilityArgs) -> Result<()> {
    a.out.check("transmissibility", true, true)?;
    let band: Vec<f64> = a.band.split(',').map(|s| s.trim().parse::<f64>()).collect::<Result<_, _>>().map_err(|_| anyhow!("--band {}: expected LO,HI in Hz", a.band))?;
    let [lo, hi] = band[..] else { return Err(anyhow!("--band {}: expected LO,HI in Hz", a.band)) };
    if !(lo >= 0.0 && lo < hi) {
        return Err(anyhow!("--band {lo},{hi}: need 0 <= LO < HI"));
    }
    let (d, recording) = match &a.recording {
        Some(path) => {
            let (d, rec) = from_recording(a, path)?;
            (d, Some((path, rec)))
        }
        None => (from_run(a)?, None),
    };
    let nperseg = a.nperseg.unwrap_or_else(|| segment_length(&d.params, d.speed, d.fs));
    let delay = d.params.vehicle.wheelbase() / d.speed;
    let est = estimate(&d.road, &d.out, d.fs, nperseg).map_err(|e| anyhow!("--nperseg {nperseg}: {e}"))?;
    let bins: Vec<usize> = (0..est[0].freqs.len()).filter(|&k| est[0].freqs[k] >= lo && est[0].freqs[k] <= hi).collect();
    let closed: Vec<[(f64, f64); 6]> = bins.iter().map(|&k| closed_form(&d.params, est[0].freqs[k], delay)).collect();
    if let Some(path) = &a.out.csv {
        let mut s = String::from("f_hz");
        for n in Indicators::NAMES {
            s.push_str(&format!(",{n}_h1_mag,{n}_h1_phase,{n}_coherence,{n}_closed_mag,{n}_closed_phase"));
        }
        s.push('\n');
        for (b, &k) in bins.iter().enumerate() {
            s.push_str(&format!("{:?}", est[0].freqs[k]));
            for j in 0..6 {
                let (re, im) = closed[b][j];
                s.push_str(&format!(",{:?},{:?},{:?},{:?},{:?}", est[j].h1[k].norm(), est[j].h1[k].arg(), est[j].coherence[k], re.hypot(im), im.atan2(re)));
            }
            s.push('\n');
        }
        common::OutputArgs::write(path, &s)?;
    }
    if let Some(path) = &a.out.plot {
        plot::draw(path, &figure(&est, &bins, &closed, d.params.kind.name(), &d.road_desc, d.speed))?;
        common::OutputArgs::wrote(path);
    }
    // Worst |H1|/closed form - 1 over the bins with coherence above `c`.
    let worst = |j: usize, c: f64| bins.iter().enumerate().filter(|(_, &k)| est[j].coherence[k] > c).map(|(b, &k)| (est[j].h1[k].norm() / closed[b][j].0.hypot(closed[b][j].1) - 1.0).abs()).fold(0.0, f64::max);
    if a.out.json {
        let outputs: serde_json::Map<String, serde_json::Value> = (0..6)
            .map(|j| {
                let col = |f: &dyn Fn(usize, usize) -> f64| bins.iter().enumerate().map(|(b, &k)| f(b, k)).collect::<Vec<f64>>();
                (Indicators::NAMES[j].to_string(), serde_json::json!({
                    "unit": format!("{}/m", Indicators::UNITS[j]),
                    "h1_mag": col(&|_, k| est[j].h1[k].norm()),
                    "h1_phase": col(&|_, k| est[j].h1[k].arg()),
                    "coherence": col(&|_, k| est[j].coherence[k]),
                    "closed_mag": col(&|b, _| closed[b][j].0.hypot(closed[b][j].1)),
                    "closed_phase": col(&|b, _| closed[b][j].1.atan2(closed[b][j].0)),
                    "worst_error_coherence_095": worst(j, COH[0]),
                    "worst_error_coherence_099": worst(j, COH[1]),
                }))
            })
            .collect();
        let f: Vec<f64> = bins.iter().map(|&k| est[0].freqs[k]).collect();
        let mut obj = serde_json::json!({
            "variant": d.params.kind.name(), "speed": d.speed, "road": d.road_desc, "seed": d.seed,
            "duration": d.duration, "warmup": d.warmup, "nperseg": nperseg, "overlap": 0.75, "segments": est[0].segments,
            "estimator": "leakage-corrected H1 (Hann, sine and cosine windows)",
            "source": if recording.is_some() { "recording" } else { "run" },
            "input": "front road height zrf [m]", "f_hz": f, "outputs": outputs,
        });
        if let (Some((_, rec)), Some(o)) = (&recording, obj.as_object_mut()) {
            reading::json_fields(rec, o);
        }
        println!("{obj}");
    } else {
        println!("leakage-corrected H1 from the front road height, {} segments of {nperseg} samples (75 % overlap); worst |H1|/closed-form - 1 where coherence > 0.95 | > 0.99:", est[0].segments);
        for j in 0..6 {
            println!("  {:<5} {:>8.2} % {:>8.2} %", Indicators::NAMES[j], 100.0 * worst(j, COH[0]), 100.0 * worst(j, COH[1]));
        }
    }
    match recording {
        Some((path, rec)) => reading::verdict(path, &rec, "estimating from", true),
        None => Ok(()),
    }
}

/// One random-road run of the configured variant.
fn from_run(a: &TransmissibilityArgs) -> Result<Data> {
    let (settings, profile) = common::load_settings(&a.plant, a.variant.as_deref())?;
    let window = a.window.resolve(profile.as_deref())?;
    let spec = common::run_spec(&settings, profile)?;
    let mut sim = spec.build();
    let (mut road, mut out) = (Vec::new(), Vec::new());
    let steps = (window.duration / spec.dt).round() as u64;
    let skip = (window.warmup / spec.dt).round() as u64;
    for k in 1..=steps {
        let s = sim.step().map_err(|e| anyhow!("simulation failed: {e}"))?;
        if k > skip {
            road.push(s.inputs.road[0]);
            out.push(s.indicators);
        }
    }
    Ok(Data { road, out, fs: 1.0 / spec.dt, params: spec.params, speed: spec.speed, road_desc: spec.road.describe(), seed: Some(spec.seed), duration: window.duration, warmup: window.warmup })
}

/// The series of a recording (`analysis::io_series`), with its configuration.
fn from_recording(a: &TransmissibilityArgs, path: &std::path::Path) -> Result<(Data, half_car::recorder::Recording)> {
    if a.variant.is_some() {
        bail!("--variant with --recording: the recording's own parameters are used");
    }
    let (rec, series) = reading::with_progress(&a.read, "reading", |opts| io_series_of_file(path, a.window.warmup, a.window.duration, opts))?;
    let s = match series {
        Ok(s) => s,
        Err(e) => {
            return match reading::verdict(path, &rec, "estimating from", false) {
                Err(damaged) => Err(damaged.context(format!("{}: no transmissibility: {e}", path.display()))),
                Ok(()) => Err(anyhow!("{}: no transmissibility: {e}", path.display())),
            }
        }
    };
    let (first, last) = (s.t[0], s.t[s.t.len() - 1]);
    let d = Data {
        fs: 1.0 / s.dt,
        params: s.settings.params,
        speed: s.settings.speed,
        road_desc: format!("recorded road of {}", path.file_name().map_or(String::new(), |n| n.to_string_lossy().into_owned())),
        seed: None,
        duration: last,
        warmup: first - s.dt,
        road: s.road,
        out: s.outputs,
    };
    Ok((d, rec))
}

fn figure(est: &[Transfer], bins: &[usize], closed: &[[(f64, f64); 6]], variant: &str, road: &str, speed: f64) -> plot::Figure {
    let f = |k: usize| est[0].freqs[k];
    let magnitude = |j: usize| {
        // Every third bin: all of them (0.12 Hz apart) would hide the closed form under them.
        let h1 = bins.iter().step_by(3).filter(|&&k| est[j].coherence[k] > COH[0]).map(|&k| (f(k), est[j].h1[k].norm())).collect();
        let cf = bins.iter().enumerate().map(|(b, &k)| (f(k), closed[b][j].0.hypot(closed[b][j].1))).collect();
        let mut c = Chart::new(Indicators::LABELS[j], "frequency [Hz]", format!("|H| [{}/m]", Indicators::UNITS[j]))
            .with(Series::new("", h1, Style::Markers, 1))
            .with(Series::new("", cf, Style::Line, 0).with_width(1.5));
        c.log_y = true;
        c
    };
    let coherence = |j: usize| {
        let g = bins.iter().map(|&k| (f(k), est[j].coherence[k])).collect();
        let bar = bins.iter().map(|&k| (f(k), COH[0])).collect();
        Chart::new(format!("coherence: {}", Indicators::LABELS[j]), "frequency [Hz]", "coherence [-]")
            .with(Series::new("", bar, Style::Dashed, plot::GREY))
            .with(Series::new("", g, Style::Line, 2))
    };
    // Rows of three: magnitudes, then their coherences.
    let charts = [0, 3].into_iter().flat_map(|r| (r..r + 3).map(magnitude).chain((r..r + 3).map(coherence)).collect::<Vec<_>>()).collect();
    plot::Figure::new(charts, 3, (330.0, 230.0))
        .titled(format!("Transmissibility from the front road height: {variant}, {road}, {speed} m/s"))
        .with_legend(vec![
            Series::key("closed form (linear model)", Style::Line, 0),
            Series::key("leakage-corrected H1, every 3rd bin with coherence > 0.95", Style::Markers, 1),
            Series::key("coherence", Style::Line, 2),
            Series::key("coherence 0.95", Style::Dashed, plot::GREY),
        ])
}
