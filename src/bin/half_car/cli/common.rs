//! Options and helpers shared by the subcommands.

use half_car::config::table::{self, Typing};
use half_car::config::{yaml, ParamValue, PlantSettings};
use half_car::metrics::ride::RideSummary;
use half_car::metrics::Indicators;
use half_car::road::iso8608::IsoClass;
use half_car::road::RoadSamples;
use half_car::sim::RunSpec;
use anyhow::{anyhow, bail, Context, Result};
use clap::Args;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A road chosen on the command line.
#[derive(Clone, Debug, PartialEq)]
pub enum RoadArg {
    /// `iso:C`: ISO 8608 class geometric mean.
    IsoClass(IsoClass),
    /// `gq:64e-6`: explicit `Gq(n0)`, m^3.
    Gq(f64),
    /// `harmonic:0.04@1.5`: amplitude m @ frequency Hz.
    Harmonic { amplitude: f64, frequency: f64 },
    /// `csv:PATH`.
    Csv(PathBuf),
}

pub const ROAD_HELP: &str = "Road: iso:A..H (ISO 8608 class geometric mean), gq:64e-6 (Gq(n0) in m^3), harmonic:0.04@1.5 (amplitude m @ frequency Hz) or csv:PATH (columns t, zf[, zr]) / file:REC.mcap (the road of a recording). Default: gq:64e-6, the study's road (which it calls class C; it is the class B mean)";

impl std::str::FromStr for RoadArg {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        let (kind, rest) = s.split_once(':').ok_or_else(|| format!("road '{s}' has no kind: {ROAD_HELP}"))?;
        let num = |t: &str, what: &str| -> Result<f64, String> {
            t.trim().parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(|| format!("{what} '{t}' in road '{s}' is not a number"))
        };
        match kind {
            "iso" => IsoClass::parse(rest)
                .map(RoadArg::IsoClass)
                .ok_or_else(|| format!("ISO 8608 class '{rest}' unknown: allowed are A to H")),
            "gq" => Ok(RoadArg::Gq(num(rest, "Gq(n0)")?)),
            "harmonic" => {
                let (a, f) = rest.split_once('@').ok_or_else(|| format!("harmonic road '{s}': write harmonic:AMPLITUDE@FREQUENCY, e.g. harmonic:0.04@1.5"))?;
                Ok(RoadArg::Harmonic { amplitude: num(a, "amplitude")?, frequency: num(f, "frequency")? })
            }
            // `file:` reads the same way; a `.mcap` recording replays its recorded road.
            "csv" | "file" if !rest.is_empty() => Ok(RoadArg::Csv(PathBuf::from(rest))),
            _ => Err(format!("road '{s}' not understood: {ROAD_HELP}")),
        }
    }
}

/// Options describing one plant run (shared by simulate, compare, optimize, ...).
#[derive(Args, Debug, Clone)]
pub struct PlantArgs {
    /// ROS 2 parameter file (the node's --params-file format); flags given here override it.
    #[arg(long, value_name = "FILE.yaml")]
    pub params: Option<PathBuf>,
    /// Vehicle speed, m/s [default: 15, or the params file's].
    #[arg(long)]
    pub speed: Option<f64>,
    #[arg(long, help = ROAD_HELP)]
    pub road: Option<RoadArg>,
    /// Road seed [default: 1, or the params file's].
    #[arg(long)]
    pub seed: Option<u64>,
    /// Integration rate, Hz (step 1/rate) [default: 1000, as the node].
    #[arg(long)]
    pub rate_hz: Option<f64>,
}

/// Settings from defaults, then the params file, then the flags; plus the road samples of a
/// CSV road. `variant` (an absorber name) is applied like a `-p absorber:=...`.
pub fn load_settings(args: &PlantArgs, variant: Option<&str>) -> Result<(PlantSettings, Option<Arc<RoadSamples>>)> {
    let base = match &args.params {
        Some(path) => {
            let text = std::fs::read_to_string(path).with_context(|| format!("cannot read params file {}", path.display()))?;
            settings_from_params_text(&text).with_context(|| format!("params file {}", path.display()))?
        }
        None => PlantSettings::default(),
    };
    let mut flags: Vec<(String, ParamValue)> = Vec::new();
    let mut set = |n: &str, v: ParamValue| flags.push((n.to_string(), v));
    if let Some(v) = variant {
        set("absorber", ParamValue::String(v.to_string()));
    }
    if let Some(v) = args.speed {
        set("speed", ParamValue::Double(v));
    }
    if let Some(v) = args.seed {
        set("road.seed", ParamValue::Integer(i64::try_from(v).map_err(|_| anyhow!("--seed {v} is too large"))?));
    }
    if let Some(v) = args.rate_hz {
        set("rate_hz", ParamValue::Double(v));
        if base.publish_rate_hz > v {
            set("publish_rate_hz", ParamValue::Double(v));
        }
    }
    let mut profile = None;
    match &args.road {
        None => {}
        Some(RoadArg::IsoClass(c)) => {
            set("road.source", ParamValue::String("iso8608".into()));
            set("road.gq_n0", ParamValue::Double(c.gq_n0()));
        }
        Some(RoadArg::Gq(g)) => {
            set("road.source", ParamValue::String("iso8608".into()));
            set("road.gq_n0", ParamValue::Double(*g));
        }
        Some(RoadArg::Harmonic { amplitude, frequency }) => {
            set("road.source", ParamValue::String("harmonic".into()));
            set("road.amplitude", ParamValue::Double(*amplitude));
            set("road.frequency", ParamValue::Double(*frequency));
        }
        Some(RoadArg::Csv(p)) => {
            set("road.source", ParamValue::String("file".into()));
            set("road.file", ParamValue::String(p.display().to_string()));
        }
    }
    let settings = table::apply(&base, &flags, Typing::Strict, false).map_err(|e| anyhow!("{e}"))?;
    if settings.road.source == half_car::config::RoadSource::File {
        if settings.road.file.is_empty() {
            bail!("road.source is 'file' but road.file is empty");
        }
        profile = Some(Arc::new(half_car::io::load_road_file(Path::new(&settings.road.file))?));
    }
    if settings.road.source == half_car::config::RoadSource::Topic {
        bail!("road.source 'topic' needs the ROS node; use --road csv:PATH to drive a recorded road offline");
    }
    Ok((settings, profile))
}

/// Settings from the defaults and a parameter file's text (section of node `/half_car`).
pub fn settings_from_params_text(text: &str) -> Result<PlantSettings> {
    let file = yaml::parse_params_file(text, "/half_car", |n| table::find(n).is_some()).map_err(|e| anyhow!(e))?;
    for n in &file.ignored {
        eprintln!("half_car: note: ignoring '{n}' of the file's /** section: not a parameter of the plant");
    }
    table::apply(&PlantSettings::default(), &file.params, Typing::Strict, false).map_err(|e| anyhow!("{e}"))
}

/// The run spec of loaded settings.
pub fn run_spec(settings: &PlantSettings, profile: Option<Arc<RoadSamples>>) -> Result<RunSpec> {
    settings.run_spec(profile).map_err(|e| anyhow!(e))
}

/// The time window of a batch run as given on the command line: RMS over samples with
/// `warmup < t <= duration`. `resolve` fills the defaults.
#[derive(Args, Debug, Clone, Copy)]
pub struct RunWindow {
    /// Simulated duration of each run, s [default: 100, or the length of the road file].
    #[arg(long)]
    pub duration: Option<f64>,
    /// Samples with t <= warmup are left out of the RMS, s [default: 10, or half the
    /// duration when that is 10 s or less].
    #[arg(long)]
    pub warmup: Option<f64>,
}

/// A checked run window, s.
#[derive(Debug, Clone, Copy)]
pub struct Window {
    pub duration: f64,
    pub warmup: f64,
}

impl RunWindow {
    pub const DEFAULT_DURATION_S: f64 = 100.0;
    pub const DEFAULT_WARMUP_S: f64 = 10.0;

    /// Fill the defaults and check the window against the road it drives over. A road file
    /// sets the default duration to its own length (said on stderr), so `--road csv:FILE` runs
    /// over the whole file without asking for its length.
    pub fn resolve(&self, profile: Option<&RoadSamples>) -> Result<Window> {
        let duration = match (self.duration, profile) {
            (Some(d), _) => d,
            (None, Some(p)) => {
                let d = p.end_time();
                eprintln!("duration {d} s: the length of the road file (--duration to change)");
                d
            }
            (None, None) => Self::DEFAULT_DURATION_S,
        };
        let warmup = self.warmup.unwrap_or(if duration > Self::DEFAULT_WARMUP_S { Self::DEFAULT_WARMUP_S } else { duration / 2.0 });
        check_window(duration, warmup, profile)?;
        Ok(Window { duration, warmup })
    }
}

/// Check a run window against the road it drives over.
pub fn check_window(duration: f64, warmup: f64, profile: Option<&RoadSamples>) -> Result<()> {
    if !(duration.is_finite() && duration > 0.0) {
        bail!("--duration {duration} must be a positive number of seconds");
    }
    if !(warmup.is_finite() && warmup >= 0.0 && warmup < duration) {
        bail!("--warmup {warmup} must be in [0, duration = {duration}) s");
    }
    if let Some(p) = profile {
        if duration > p.end_time() + 1e-9 {
            bail!("--duration {duration} s is longer than the road file ({} s): give at most that, or leave --duration out to run over the whole file", p.end_time());
        }
    }
    Ok(())
}

/// RMS values as a JSON object with `<name>_rms` keys.
pub fn rms_json(rms: &Indicators) -> serde_json::Map<String, serde_json::Value> {
    Indicators::NAMES
        .iter()
        .zip(rms.to_array())
        .map(|(n, v)| (format!("{n}_rms"), serde_json::json!(v)))
        .collect()
}

/// Ride figures (model section 12) as JSON `<flat name>: value` entries (`null` when the run
/// had none: a step outside what the weighting filters accept).
pub fn ride_json(ride: Option<&RideSummary>) -> serde_json::Map<String, serde_json::Value> {
    let values = ride.map(|r| r.values());
    RideSummary::NAMES.iter().enumerate().map(|(j, n)| (n.to_string(), serde_json::json!(values.map(|v| v[j])))).collect()
}

/// CSV of batch runs: the `lead` columns, then `<name>_rms` of the six indicators and the ride
/// figures by their flat names (`RideSummary::NAMES`; empty cells where a run has none), one
/// row per run.
pub fn runs_csv(lead: &[&str], rows: &[(Vec<String>, &half_car::sim::RunRms)]) -> String {
    let mut s = lead.join(",");
    Indicators::NAMES.iter().for_each(|n| s.push_str(&format!(",{n}_rms")));
    RideSummary::NAMES.iter().for_each(|n| s.push_str(&format!(",{n}")));
    s.push('\n');
    for (cells, run) in rows {
        s.push_str(&cells.join(","));
        run.rms.to_array().iter().for_each(|v| s.push_str(&format!(",{v:?}")));
        match &run.ride {
            Some(r) => r.values().iter().for_each(|v| s.push_str(&format!(",{v:?}"))),
            None => RideSummary::NAMES.iter().for_each(|_| s.push(',')),
        }
        s.push('\n');
    }
    s
}

/// Ride figures as text lines under the RMS table (label, value, unit, flat name).
pub fn print_ride(ride: Option<&RideSummary>) {
    let Some(r) = ride else {
        println!("  (no ride figures: the step is outside what the weighting filters accept)");
        return;
    };
    println!("ride (ISO 2631-1 comfort, road holding; model section 12):");
    for (((label, unit), name), v) in RideSummary::LABELS.iter().zip(RideSummary::UNITS).zip(RideSummary::NAMES).zip(r.values()) {
        println!("  {label:<30} {v:>14.6e} {unit:<9} {name}");
    }
}

/// Mean and sample standard deviation.
pub fn mean_std(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = if xs.len() > 1 { xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0) } else { 0.0 };
    (mean, var.sqrt())
}

/// Where results go besides the text on stdout: the output flags every command shares. The
/// paths are checked before any work is done, and every file written is named on stderr.
#[derive(Args, Debug, Clone, Default)]
#[command(next_help_heading = "Output")]
pub struct OutputArgs {
    /// Print one JSON object on stdout instead of text.
    #[arg(long)]
    pub json: bool,
    /// Also write the results as CSV (the command's help says what the rows are).
    #[arg(long, value_name = "FILE.csv")]
    pub csv: Option<PathBuf>,
    /// Also plot the results (.png or .svg, by extension).
    #[arg(long, value_name = "FILE.png|svg")]
    pub plot: Option<PathBuf>,
}

impl OutputArgs {
    /// Refuse a format the command does not write, a plot file that is neither .png nor .svg,
    /// and a path that cannot be written, before any work is done.
    pub fn check(&self, command: &str, csv: bool, plot: bool) -> Result<()> {
        for (flag, path, supported) in [("--csv", &self.csv, csv), ("--plot", &self.plot, plot)] {
            let Some(p) = path else { continue };
            if !supported {
                bail!("{command} does not write {flag} output");
            }
            writable(flag, p)?;
        }
        if let Some(p) = &self.plot {
            let ext = p.extension().and_then(|e| e.to_str()).unwrap_or("").to_ascii_lowercase();
            if ext != "png" && ext != "svg" {
                bail!("--plot {}: the file must end in .png or .svg", p.display());
            }
        }
        Ok(())
    }

    /// Say that `path` was written.
    pub fn wrote(path: &Path) {
        eprintln!("wrote {}", path.display());
    }

    /// Write `text` to `path` and say so.
    pub fn write(path: &Path, text: &str) -> Result<()> {
        std::fs::write(path, text).with_context(|| format!("cannot write {}", path.display()))?;
        Self::wrote(path);
        Ok(())
    }
}

/// Whether `path` can be written: its folder exists and is writable, and the file, if it
/// exists, is a writable regular file.
pub fn writable(flag: &str, path: &Path) -> Result<()> {
    let dir = match path.parent().filter(|d| !d.as_os_str().is_empty()) {
        Some(d) => d.to_path_buf(),
        None => PathBuf::from("."),
    };
    if !dir.is_dir() {
        bail!("{flag} {}: the folder {} does not exist", path.display(), dir.display());
    }
    let access = |p: &Path| {
        let c = std::ffi::CString::new(p.as_os_str().as_encoded_bytes()).ok();
        // SAFETY: access() reads a NUL-terminated path and touches nothing else.
        c.is_some_and(|c| unsafe { libc::access(c.as_ptr(), libc::W_OK) } == 0)
    };
    if !access(&dir) {
        bail!("{flag} {}: the folder {} is not writable", path.display(), dir.display());
    }
    if path.exists() && !(path.is_file() && access(path)) {
        bail!("{flag} {}: not a writable file", path.display());
    }
    Ok(())
}

/// A progress bar on stderr over `total` `unit`s, labelled `what` (indicatif hides it when
/// stderr is not a terminal, so logs and pipes stay clean). An empty unit shows no count, only
/// the bar and the message.
pub fn progress_bar(total: u64, what: &str, unit: &str) -> indicatif::ProgressBar {
    let bar = indicatif::ProgressBar::new(total);
    let count = if unit.is_empty() { String::new() } else { format!(" {{pos}}/{{len}} {unit}") };
    let template = format!("{{prefix}} [{{bar:30}}]{count}  {{msg}}  ({{elapsed}})");
    bar.set_style(
        indicatif::ProgressStyle::with_template(&template)
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_prefix(what.to_string());
    bar
}
