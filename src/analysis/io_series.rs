//! The road input and the indicators of a recording, sample by sample, for the
//! transmissibility (docs/comfort.md): the front road height from the per-step `road_input`
//! channel at the stamp of each `State`, and the indicators recomputed from that State as
//! `analyze` does ([`Analyzer`], with the parameters of `/parameter_events`). Streamed: memory
//! is the two series.

use super::rms::Analyzer;
use super::AnalysisError;
use crate::config::PlantSettings;
use crate::metrics::Indicators;
use crate::recorder::reader::{self, Decode, Message, ReadError, ReadOptions, Recording};
use std::path::Path;

/// Input and output series on the State samples' uniform grid.
#[derive(Clone, Debug)]
pub struct IoSeries {
    /// Stamps of the samples, s.
    pub t: Vec<f64>,
    /// Front road height at each sample, m.
    pub road: Vec<f64>,
    pub outputs: Vec<Indicators>,
    /// Sample spacing, s.
    pub dt: f64,
    /// The recorded configuration (one throughout).
    pub settings: PlantSettings,
}

/// Why a recording gives no transmissibility.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum SeriesError {
    #[error(transparent)]
    Analysis(#[from] AnalysisError),
    #[error("the recording has no road_input messages (half_car_msgs/msg/RoadInput, the road of every step): the road input is unknown; record with a node or record-demo that writes the road_input channel")]
    NoRoadInput,
    #[error("no road_input step at the State stamp t = {t} s (the road input must cover every State sample)")]
    NoRoadAt { t: f64 },
    #[error("State samples are not evenly spaced: {gap} s at t = {t} s against {dt} s before (a spectrum needs one sampling rate)")]
    Uneven { t: f64, gap: f64, dt: f64 },
    #[error("parameters change at t = {t} s ({what}): the transmissibility needs one configuration; choose a window before or after with --warmup/--duration")]
    ParameterChange { t: f64, what: String },
    #[error("{0} State samples in the window: at least 2 are needed")]
    TooFew(usize),
}

/// The series of the recording at `path` with `warmup < t <= duration` (stamps relative to the
/// first sample, as `analyze --from --to`), read as a stream with `opts` (its `decode` is set
/// here). A damaged or cut file gives the series up to where reading stopped
/// (`recording.stopped_at`).
pub fn io_series_of_file(path: &Path, warmup: Option<f64>, duration: Option<f64>, opts: &mut ReadOptions) -> Result<(Recording, Result<IoSeries, SeriesError>), ReadError> {
    opts.decode = Decode { states: true, metrics: false, roads: false, road_inputs: true, parameter_events: true, diagnostics: false };
    let mut road: Vec<(f64, f64)> = Vec::new();
    let mut a = Analyzer::new(warmup, duration).keeping_samples();
    let mut recording = reader::stream(path, opts, &mut |m| feed(&mut a, &mut road, m))?;
    if a.needs_second_pass() {
        road.clear();
        a = Analyzer::with_timeline(a.timeline().clone(), warmup, duration).keeping_samples();
        recording = reader::stream(path, opts, &mut |m| feed(&mut a, &mut road, m))?;
    }
    let samples = a.take_state_samples();
    let result = a.finish().map_err(SeriesError::from).and_then(|an| {
        let (first, rest) = an.epochs.split_first().ok_or(SeriesError::Analysis(AnalysisError::NoParameters))?;
        let t_last = samples.last().map_or(f64::NEG_INFINITY, |s| s.0);
        let t_first = samples.first().map_or(f64::INFINITY, |s| s.0);
        if let Some(e) = rest.iter().find(|e| e.t >= t_first && e.t < t_last) {
            let what = e.changes.iter().map(|(n, v)| format!("{n} = {v}")).collect::<Vec<_>>().join(", ");
            return Err(SeriesError::ParameterChange { t: e.t, what });
        }
        pair(&road, &samples, first.settings.clone())
    });
    Ok((recording, result))
}

fn feed(a: &mut Analyzer, road: &mut Vec<(f64, f64)>, m: Message) {
    match m {
        Message::State(s) => a.state(&s.msg),
        Message::ParameterEvent(e) => a.event(&e.msg),
        Message::RoadInput(b) => road.extend(b.msg.steps().map(|(t, zf, _)| (t, zf))),
        Message::Metrics(_) | Message::Diagnostics(_) | Message::Road(_) => {}
    }
}

/// The road height at each State stamp (a road_input step within a thousandth of a step of
/// it), and the check that the States are evenly spaced.
fn pair(road: &[(f64, f64)], samples: &[(f64, Indicators)], settings: PlantSettings) -> Result<IoSeries, SeriesError> {
    if road.is_empty() {
        return Err(SeriesError::NoRoadInput);
    }
    if samples.len() < 2 {
        return Err(SeriesError::TooFew(samples.len()));
    }
    let dt = samples[1].0 - samples[0].0;
    let step = road.windows(2).map(|w| w[1].0 - w[0].0).fold(f64::INFINITY, f64::min);
    let tol = 1e-3 * step.min(dt);
    let mut out = IoSeries { t: Vec::new(), road: Vec::new(), outputs: Vec::new(), dt, settings };
    for (i, &(t, ind)) in samples.iter().enumerate() {
        if i > 0 {
            let gap = t - samples[i - 1].0;
            if (gap - dt).abs() > 1e-3 * dt {
                return Err(SeriesError::Uneven { t, gap, dt });
            }
        }
        let k = road.partition_point(|r| r.0 < t - tol);
        let Some(&(_, z)) = road.get(k).filter(|r| (r.0 - t).abs() <= tol) else {
            return Err(SeriesError::NoRoadAt { t });
        };
        out.t.push(t);
        out.road.push(z);
        out.outputs.push(ind);
    }
    Ok(out)
}
