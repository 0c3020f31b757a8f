//! RMS of the six indicators (model section 5) from a recording, over a time window and per
//! segment of constant parameters. The indicators are recomputed from the recorded `State`
//! samples with the model ([`HalfCar::derivatives`] and [`HalfCar::indicators`], the calls the
//! loop makes), so a recording of every step reproduces `sim::run_rms` bit for bit. Without
//! parameter events the instantaneous values of the `Metrics` messages are used instead.
//!
//! [`Analyzer`] takes the messages one at a time, in file order, so a recording is analysed as
//! it streams (`analysis::analyze_file`); [`analyze`] feeds it a recording read whole.

use super::timeline::{parameter_timeline, ParamEpoch, Timeline};
use super::AnalysisError;
use crate::config::ParamValue;
use crate::interface::samples::{metrics_indicators, state_of};
use crate::interface::{self, Metrics, State};
use crate::metrics::ride::{RideAccumulator, RideSummary};
use crate::metrics::stream::StreamSettings;
use crate::metrics::{Indicators, RunningRms};
use crate::physics::{HalfCar, VehicleParams};
use crate::recorder::reader::Recording;
use ros2_interfaces_jazzy_serde::diagnostic_msgs::msg::DiagnosticArray;
use ros2_interfaces_jazzy_serde::rcl_interfaces::msg::ParameterEvent;

/// Where the indicators came from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Source {
    /// Recomputed from `State` and the recorded parameters with the model.
    State,
    /// The instantaneous values of `Metrics`.
    Metrics,
}

/// RMS over a set of samples.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct WindowResult {
    pub rms: Indicators,
    pub samples: u64,
    /// First and last sample time in the window, s.
    pub t_first: f64,
    pub t_last: f64,
}

/// One stretch of constant parameters.
#[derive(Clone, Debug)]
pub struct Segment {
    /// Samples with `start < t <= end` belong to it.
    pub start: f64,
    pub end: f64,
    pub changes: Vec<(String, ParamValue)>,
    pub absorber: String,
    pub result: WindowResult,
}

#[derive(Clone, Debug)]
pub struct Analysis {
    pub source: Source,
    pub overall: WindowResult,
    pub segments: Vec<Segment>,
    pub epochs: Vec<ParamEpoch>,
    /// `(t, indicators)` of samples in the window, for plots: every sample up to
    /// 2 x [`SERIES_POINTS`], else every 2^k-th (between `SERIES_POINTS` and twice that many).
    pub series: Vec<(f64, Indicators)>,
    /// Stamps are wall-clock: times are shown relative to `t0` (s).
    pub t0: f64,
    /// The plant's `file` road ended at this simulated time and its last heights were held
    /// after it (from the node's /diagnostics), if it did.
    pub road_file_ended_at_s: Option<f64>,
    /// Ride figures (model section 12) over the window, from the recorded samples at their own
    /// rate (the step of the first two), with the first segment's vehicle; `None` with fewer
    /// than two samples, no recorded parameters or a rate the weighting filters refuse.
    pub ride: Option<RideSummary>,
}

/// The plot series keeps at least this many points of a long window (and at most twice).
pub const SERIES_POINTS: usize = 20_000;

#[derive(Default)]
struct Acc {
    rms: RunningRms,
    first: Option<f64>,
    last: f64,
}

impl Acc {
    fn push(&mut self, t: f64, ind: &Indicators) {
        self.rms.push(ind);
        self.first.get_or_insert(t);
        self.last = t;
    }
    fn result(&self) -> WindowResult {
        WindowResult {
            rms: self.rms.rms(),
            samples: self.rms.count(),
            t_first: self.first.unwrap_or(f64::NAN),
            t_last: self.last,
        }
    }
}

/// The samples of one source (State or Metrics) in the window: overall, per segment, and the
/// thinned plot series. Times are shown relative to `t0`, fixed by the first sample.
#[derive(Default)]
struct SourceAcc {
    seen: u64,
    t0: Option<f64>,
    overall: Acc,
    segs: Vec<Acc>,
    series: Vec<(f64, Indicators)>,
    /// The first in-window sample, then the ride accumulator built at the second.
    first: Option<Indicators>,
    ride: Option<RideAccumulator>,
    /// Keep every `stride`-th in-window sample in `series`; `in_window` counts them all.
    stride: u64,
    in_window: u64,
    error: Option<AnalysisError>,
    /// Every in-window sample at its own stamp, when kept ([`Analyzer::keeping_samples`]).
    all: Option<Vec<(f64, Indicators)>>,
}

impl SourceAcc {
    fn t0(&self) -> f64 {
        self.t0.unwrap_or(0.0)
    }
    fn bounds(&self, from: Option<f64>, to: Option<f64>) -> (f64, f64) {
        let t0 = self.t0();
        (from.map(|f| f + t0).unwrap_or(f64::NEG_INFINITY), to.map(|f| f + t0).unwrap_or(f64::INFINITY))
    }
    fn push(&mut self, t: f64, ind: Indicators, k: usize, from: Option<f64>, to: Option<f64>, vehicle: Option<&VehicleParams>) {
        if self.t0.is_none() {
            self.t0 = Some(if t > interface::time::WALL_CLOCK_STAMP_S { t } else { 0.0 });
        }
        let (lo, hi) = self.bounds(from, to);
        if !(t > lo && t <= hi) {
            return;
        }
        if let Some(all) = self.all.as_mut() {
            all.push((t, ind));
        }
        let t0 = self.t0();
        match (self.first, self.ride.as_mut(), vehicle) {
            (_, Some(r), _) => r.push(&ind),
            (None, None, _) if self.overall.rms.count() == 0 => self.first = Some(ind),
            (Some(first), None, Some(v)) => {
                let dt = t - t0 - self.overall.last;
                self.ride = RideAccumulator::new(&v.ride_geometry(), &StreamSettings::period(dt, 0.0)).ok();
                if let Some(r) = self.ride.as_mut() {
                    r.push(&first);
                    r.push(&ind);
                }
            }
            _ => {}
        }
        self.overall.push(t - t0, &ind);
        if self.segs.len() <= k {
            self.segs.resize_with(k + 1, Acc::default);
        }
        self.segs[k].push(t - t0, &ind);
        let stride = self.stride.max(1);
        if self.in_window % stride == 0 {
            self.series.push((t - t0, ind));
            if self.series.len() >= 2 * SERIES_POINTS {
                // Halve: keep the points at even multiples of the stride.
                let mut i = 0;
                self.series.retain(|_| {
                    i += 1;
                    i % 2 == 1
                });
                self.stride = 2 * stride;
            }
        }
        self.in_window += 1;
    }
}

/// The analysis of a recording fed message by message in file order.
///
/// Parameter events are recorded when they take effect, before the samples they govern, so one
/// pass is enough: each sample is matched with the epochs known so far. An event that governs
/// samples already taken (stamped before one of them, or a first event after states) makes
/// [`Analyzer::needs_second_pass`] true: feed the file again to
/// [`Analyzer::with_timeline`] of [`Analyzer::timeline`], which knows every epoch up front.
pub struct Analyzer {
    from: Option<f64>,
    to: Option<f64>,
    timeline: Timeline,
    /// Epochs given up front: events are ignored.
    fixed: bool,
    reordered: bool,
    /// Latest sample time taken, and whether a state came before any epoch.
    max_t: f64,
    early_state: bool,
    plant: Option<(usize, HalfCar)>,
    state: SourceAcc,
    metrics: SourceAcc,
    failed: Option<AnalysisError>,
    road_file_ended_at_s: Option<f64>,
}

impl Analyzer {
    /// Samples with `from < t <= to` (all when `None`).
    pub fn new(from: Option<f64>, to: Option<f64>) -> Analyzer {
        Analyzer {
            from,
            to,
            timeline: Timeline::default(),
            fixed: false,
            reordered: false,
            max_t: f64::NEG_INFINITY,
            early_state: false,
            plant: None,
            state: SourceAcc::default(),
            metrics: SourceAcc::default(),
            failed: None,
            road_file_ended_at_s: None,
        }
    }

    /// With every epoch known up front (the events of the file are then ignored).
    pub fn with_timeline(timeline: Timeline, from: Option<f64>, to: Option<f64>) -> Analyzer {
        Analyzer { timeline, fixed: true, ..Analyzer::new(from, to) }
    }

    /// Also keep every in-window State sample (stamp, indicators), for [`Analyzer::take_state_samples`].
    pub fn keeping_samples(mut self) -> Analyzer {
        self.state.all = Some(Vec::new());
        self
    }

    /// The State samples kept so far (empty unless [`Analyzer::keeping_samples`]).
    pub fn take_state_samples(&mut self) -> Vec<(f64, Indicators)> {
        self.state.all.as_mut().map(std::mem::take).unwrap_or_default()
    }

    pub fn needs_second_pass(&self) -> bool {
        self.reordered && self.failed.is_none()
    }

    pub fn timeline(&self) -> &Timeline {
        &self.timeline
    }

    pub fn event(&mut self, e: &ParameterEvent) {
        if self.fixed || self.failed.is_some() {
            return;
        }
        let had = self.timeline.epochs.len();
        match self.timeline.push(e) {
            Ok(true) => {
                let t = self.timeline.epochs[had].t;
                if t < self.max_t || (had == 0 && self.early_state) {
                    self.reordered = true;
                }
            }
            Ok(false) => {}
            Err(err) => self.failed = Some(err),
        }
    }

    pub fn state(&mut self, s: &State) {
        let acc = &mut self.state;
        acc.seen += 1;
        let epochs = &self.timeline.epochs;
        if self.failed.is_some() || acc.error.is_some() {
            return;
        }
        let t = interface::seconds(&s.header.stamp);
        self.max_t = self.max_t.max(t);
        if epochs.is_empty() {
            self.early_state = true;
            return;
        }
        let (k, plant) = self.plant.get_or_insert_with(|| (0, HalfCar::new(epochs[0].settings.params)));
        while *k + 1 < epochs.len() && t > epochs[*k + 1].t {
            *k += 1;
            *plant = HalfCar::new(epochs[*k].settings.params);
        }
        if s.absorber != plant.kind().name() {
            acc.error = Some(AnalysisError::AbsorberMismatch { t, state: s.absorber.clone(), recorded: plant.kind().name() });
            return;
        }
        let (x, u) = state_of(s);
        let dx = plant.derivatives(&x, &u);
        let ind = plant.indicators(&x, &dx, &u);
        acc.push(t, ind, *k, self.from, self.to, Some(&epochs[0].settings.params.vehicle));
    }

    /// The node's /diagnostics: notes when a `file` road ran out (key `road_file_ended_at_s`).
    pub fn diagnostics(&mut self, d: &DiagnosticArray) {
        if self.road_file_ended_at_s.is_some() {
            return;
        }
        let value = d.status.iter().flat_map(|s| &s.values).find(|kv| kv.key == "road_file_ended_at_s");
        self.road_file_ended_at_s = value.and_then(|kv| kv.value.parse().ok());
    }

    pub fn metrics(&mut self, m: &Metrics) {
        self.metrics.seen += 1;
        if self.failed.is_some() {
            return;
        }
        let t = interface::seconds(&m.header.stamp);
        self.max_t = self.max_t.max(t);
        let k = self.timeline.epochs.iter().rposition(|e| t > e.t).unwrap_or(0);
        let vehicle = self.timeline.epochs.first().map(|e| e.settings.params.vehicle);
        self.metrics.push(t, metrics_indicators(m), k, self.from, self.to, vehicle.as_ref());
    }

    /// The RMS overall and per segment, from the State samples when the recording has both
    /// parameter events and states, else from the Metrics.
    pub fn finish(self) -> Result<Analysis, AnalysisError> {
        if let Some(e) = self.failed {
            return Err(e);
        }
        let epochs = self.timeline.epochs;
        let (source, acc) = if !epochs.is_empty() && self.state.seen > 0 {
            (Source::State, self.state)
        } else if self.metrics.seen > 0 {
            (Source::Metrics, self.metrics)
        } else if self.state.seen == 0 {
            return Err(AnalysisError::Nothing);
        } else {
            return Err(AnalysisError::NoParameters);
        };
        if let Some(e) = acc.error {
            return Err(e);
        }
        let (lo, hi) = acc.bounds(self.from, self.to);
        if lo >= hi {
            return Err(AnalysisError::Window { from: self.from.unwrap_or(f64::NEG_INFINITY), to: self.to.unwrap_or(f64::INFINITY) });
        }
        if acc.overall.rms.count() == 0 {
            return Err(AnalysisError::Empty {
                from: self.from.map_or("start".into(), |f| f.to_string()),
                to: self.to.map_or("end".into(), |f| f.to_string()),
            });
        }
        let t0 = acc.t0();
        let segments = acc
            .segs
            .iter()
            .enumerate()
            .filter(|(_, a)| a.rms.count() > 0)
            .map(|(k, a)| Segment {
                start: epochs.get(k).map_or(f64::NEG_INFINITY, |e| e.t - t0),
                end: epochs.get(k + 1).map_or(f64::INFINITY, |e| e.t - t0),
                changes: epochs.get(k).map(|e| e.changes.clone()).unwrap_or_default(),
                absorber: epochs
                    .get(k)
                    .map(|e| e.settings.params.kind.name().to_string())
                    .unwrap_or_default(),
                result: a.result(),
            })
            .collect();
        Ok(Analysis {
            source,
            overall: acc.overall.result(),
            segments,
            epochs,
            series: acc.series,
            t0,
            road_file_ended_at_s: self.road_file_ended_at_s,
            ride: acc.ride.as_ref().map(|r| r.summary()),
        })
    }
}

/// RMS of the six indicators over samples with `from < t <= to` (all when `None`), overall and
/// per parameter segment, of a recording read whole.
pub fn analyze(rec: &Recording, from: Option<f64>, to: Option<f64>) -> Result<Analysis, AnalysisError> {
    let timeline = Timeline::of(parameter_timeline(rec)?);
    let mut a = Analyzer::with_timeline(timeline, from, to);
    rec.states.iter().for_each(|s| a.state(&s.msg));
    rec.metrics.iter().for_each(|m| a.metrics(&m.msg));
    rec.diagnostics.iter().for_each(|d| a.diagnostics(&d.msg));
    a.finish()
}
