//! Offline analysis of MCAP recordings: read every channel back, rebuild the run's parameters
//! from its `/parameter_events`, and compute the RMS of the six indicators (SPEC 5) over a
//! time window and per segment between parameter changes.
//!
//! The indicators are recomputed from the recorded `State` samples with the model
//! ([`HalfCar::derivatives`] and [`HalfCar::indicators`], the same calls the loop makes), so
//! a recording of every step reproduces [`crate::sim::run_rms`] bit for bit. Without parameter
//! events the instantaneous values of the `Metrics` messages are used instead.

use crate::config::table::{self, Typing};
use crate::config::{ParamValue, PlantSettings};
use crate::interface::{self, cdr, Metrics, RoadProfile, State};
use crate::metrics::{Indicators, RunningRms};
use crate::physics::HalfCar;
use crate::recorder::messages::state_of;
use crate::recorder::schema;
use crate::road::RoadSamples;
use crate::ros::params;
use anyhow::{anyhow, bail, Result};
use ros2_interfaces_jazzy_serde::rcl_interfaces::msg::ParameterEvent;
use std::collections::BTreeMap;
use std::path::Path;

/// A message with its record times (ns since the epoch) and its decoded value.
#[derive(Clone, Debug)]
pub struct Stamped<T> {
    pub log_time: u64,
    pub publish_time: u64,
    pub msg: T,
}

/// One channel as `ros2 bag info` lists it.
#[derive(Clone, Debug, PartialEq)]
pub struct ChannelInfo {
    pub id: u16,
    pub topic: String,
    pub type_name: String,
    pub encoding: String,
    pub count: u64,
    /// First and last log time, ns (0 when empty).
    pub first: u64,
    pub last: u64,
    pub qos: Option<String>,
}

/// Everything read from one recording.
#[derive(Clone, Debug, Default)]
pub struct Recording {
    pub channels: Vec<ChannelInfo>,
    /// Summary and footer present (the file was finished).
    pub complete: bool,
    /// Why reading stopped early (a file cut off by a crash), if it did.
    pub truncated: Option<String>,
    pub profile: String,
    pub library: String,
    pub rosbag2_metadata: Option<String>,
    pub size_bytes: u64,
    pub states: Vec<Stamped<State>>,
    pub metrics: Vec<Stamped<Metrics>>,
    pub roads: Vec<Stamped<RoadProfile>>,
    pub parameter_events: Vec<Stamped<ParameterEvent>>,
}

impl Recording {
    pub fn message_count(&self) -> u64 {
        self.channels.iter().map(|c| c.count).sum()
    }

    /// First and last log time over all channels, ns.
    pub fn time_span(&self) -> Option<(u64, u64)> {
        let used = self.channels.iter().filter(|c| c.count > 0);
        let first = used.clone().map(|c| c.first).min()?;
        Some((first, used.map(|c| c.last).max()?))
    }
}

fn decode<T: serde::de::DeserializeOwned>(
    m: &mcap::Message,
    out: &mut Vec<Stamped<T>>,
) -> Result<()> {
    let msg = cdr::decode::<T>(&m.data).map_err(|e| {
        anyhow!(
            "{} message #{} at log time {} ns: {e}",
            m.channel.topic,
            m.sequence,
            m.log_time
        )
    })?;
    out.push(Stamped {
        log_time: m.log_time,
        publish_time: m.publish_time,
        msg,
    });
    Ok(())
}

/// Read a recording. A file cut off by a crash is read up to its last complete chunk
/// ([`Recording::truncated`] says so); a file that is no MCAP at all is an error.
pub fn read(path: &Path) -> Result<Recording> {
    let bytes = std::fs::read(path)
        .map_err(|e| anyhow!("cannot read recording {}: {e}", path.display()))?;
    read_bytes(&bytes).map_err(|e| anyhow!("recording {}: {e}", path.display()))
}

pub fn read_bytes(bytes: &[u8]) -> Result<Recording> {
    if !bytes.starts_with(b"\x89MCAP0\r\n") {
        bail!("not an MCAP file (it does not start with the MCAP magic bytes)");
    }
    let mut rec = Recording {
        size_bytes: bytes.len() as u64,
        ..Default::default()
    };
    let mut channels: BTreeMap<u16, ChannelInfo> = BTreeMap::new();
    let summary = mcap::read::Summary::read(bytes).ok().flatten();
    rec.complete = summary.is_some();
    if let Some(s) = &summary {
        for c in s.channels.values() {
            channels.insert(c.id, channel_info(c));
        }
        for idx in &s.metadata_indexes {
            if idx.name == "rosbag2" {
                if let Ok(m) = mcap::read::metadata(bytes, idx) {
                    rec.rosbag2_metadata = m.metadata.get("serialized_metadata").cloned();
                }
            }
        }
    }
    for record in mcap::read::LinearReader::new_with_options(
        bytes,
        mcap::read::Options::IgnoreEndMagic.into(),
    )
    .map_err(|e| anyhow!("not an MCAP file: {e}"))?
    {
        match record {
            Ok(mcap::records::Record::Header(h)) => {
                rec.profile = h.profile;
                rec.library = h.library;
                break;
            }
            Ok(_) => {}
            Err(_) => break,
        }
    }
    let stream =
        mcap::MessageStream::new_with_options(bytes, mcap::read::Options::IgnoreEndMagic.into())
            .map_err(|e| anyhow!("not an MCAP file: {e}"))?;
    for m in stream {
        let m = match m {
            Ok(m) => m,
            Err(e) => {
                rec.truncated = Some(e.to_string());
                break;
            }
        };
        let info = channels
            .entry(m.channel.id)
            .or_insert_with(|| channel_info(&m.channel));
        if info.count == 0 {
            info.first = m.log_time;
        }
        info.count += 1;
        info.first = info.first.min(m.log_time);
        info.last = info.last.max(m.log_time);
        if m.channel.message_encoding != "cdr" {
            continue;
        }
        match info.type_name.as_str() {
            schema::STATE => decode(&m, &mut rec.states)?,
            schema::METRICS => decode(&m, &mut rec.metrics)?,
            schema::ROAD_PROFILE => decode(&m, &mut rec.roads)?,
            schema::PARAMETER_EVENT => decode(&m, &mut rec.parameter_events)?,
            _ => {}
        }
    }
    if rec.truncated.is_none() && !rec.complete {
        rec.truncated = Some("the file has no summary (recording not finished)".into());
    }
    rec.channels = channels.into_values().collect();
    Ok(rec)
}

fn channel_info(c: &mcap::Channel) -> ChannelInfo {
    ChannelInfo {
        id: c.id,
        topic: c.topic.clone(),
        type_name: c
            .schema
            .as_ref()
            .map(|s| s.name.clone())
            .unwrap_or_default(),
        encoding: c.message_encoding.clone(),
        count: 0,
        first: 0,
        last: 0,
        qos: c.metadata.get("offered_qos_profiles").cloned(),
    }
}

/// The parameters in force from `t` on (samples with stamp > `t`).
#[derive(Clone, Debug)]
pub struct ParamEpoch {
    pub t: f64,
    pub settings: PlantSettings,
    /// What changed at `t` (all parameters for the first epoch).
    pub changes: Vec<(String, ParamValue)>,
}

/// The run's parameters over time, from its `/parameter_events`: the first event that declares
/// `absorber` sets the node and the initial values; later events of that node change them.
pub fn parameter_timeline(rec: &Recording) -> Result<Vec<ParamEpoch>> {
    let mut epochs: Vec<ParamEpoch> = Vec::new();
    let mut node: Option<&str> = None;
    for ev in &rec.parameter_events {
        let e = &ev.msg;
        let t = interface::seconds(&e.stamp);
        let list: Vec<(String, ParamValue)> = match node {
            None if e.new_parameters.iter().any(|p| p.name == "absorber") => {
                node = Some(e.node.as_str());
                e.new_parameters
                    .iter()
                    .map(|p| Ok((p.name.clone(), params::from_ros(&p.name, &p.value)?)))
                    .collect::<Result<_, String>>()
            }
            Some(n) if n == e.node => e
                .new_parameters
                .iter()
                .chain(&e.changed_parameters)
                .map(|p| Ok((p.name.clone(), params::from_ros(&p.name, &p.value)?)))
                .collect::<Result<_, String>>(),
            _ => continue,
        }
        .map_err(|e| anyhow!("parameter event at t = {t} s: {e}"))?;
        let base = epochs
            .last()
            .map(|p| p.settings.clone())
            .unwrap_or_default();
        // Unknown names (other nodes' extras) are skipped, not fatal.
        let known: Vec<_> = list
            .into_iter()
            .filter(|(n, _)| table::find(n).is_some())
            .collect();
        let settings = table::apply(&base, &known, Typing::Lenient, false).map_err(|err| {
            anyhow!("parameter event at t = {t} s was refused by the model: {err}")
        })?;
        epochs.push(ParamEpoch {
            t,
            settings,
            changes: known,
        });
    }
    Ok(epochs)
}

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
    /// `(t, indicators)` of every sample in the window, for plots.
    pub series: Vec<(f64, Indicators)>,
    /// Stamps are wall-clock: times are shown relative to `t0` (s).
    pub t0: f64,
}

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

/// Stamps beyond this are wall-clock time, not simulated time from 0.
const WALL_CLOCK_STAMP_S: f64 = 1e6;

/// RMS of the six indicators over samples with `from < t <= to` (all when `None`), overall and
/// per parameter segment.
pub fn analyze(rec: &Recording, from: Option<f64>, to: Option<f64>) -> Result<Analysis> {
    let epochs = parameter_timeline(rec)?;
    let (source, samples): (Source, Vec<(f64, Indicators, usize)>) = if !epochs.is_empty()
        && !rec.states.is_empty()
    {
        let mut out = Vec::with_capacity(rec.states.len());
        let mut k = 0;
        let mut plant = HalfCar::new(epochs[0].settings.params);
        for s in &rec.states {
            let t = interface::seconds(&s.msg.header.stamp);
            while k + 1 < epochs.len() && t > epochs[k + 1].t {
                k += 1;
                plant = HalfCar::new(epochs[k].settings.params);
            }
            if s.msg.absorber != plant.kind().name() {
                bail!(
                    "state at t = {t} s is of absorber '{}' but the recorded parameters say '{}'",
                    s.msg.absorber,
                    plant.kind().name()
                );
            }
            let (x, u) = state_of(&s.msg);
            let dx = plant.derivatives(&x, &u);
            out.push((t, plant.indicators(&x, &dx, &u), k));
        }
        (Source::State, out)
    } else if !rec.metrics.is_empty() {
        let seg = |t: f64| epochs.iter().rposition(|e| t > e.t).unwrap_or(0);
        let out = rec
            .metrics
            .iter()
            .map(|m| {
                let t = interface::seconds(&m.msg.header.stamp);
                let ind = crate::recorder::messages::metrics_indicators(&m.msg);
                (t, ind, seg(t))
            })
            .collect();
        (Source::Metrics, out)
    } else if rec.states.is_empty() {
        bail!("the recording has neither State nor Metrics messages: nothing to analyse");
    } else {
        bail!("the recording has State messages but no parameter events (rcl_interfaces/msg/ParameterEvent declaring 'absorber') and no Metrics: the indicators cannot be computed");
    };
    let t0 = match samples.first() {
        Some((t, _, _)) if *t > WALL_CLOCK_STAMP_S => *t,
        _ => 0.0,
    };
    let lo = from.map(|f| f + t0).unwrap_or(f64::NEG_INFINITY);
    let hi = to.map(|f| f + t0).unwrap_or(f64::INFINITY);
    if lo >= hi {
        bail!(
            "--from {} must be before --to {}",
            from.unwrap_or(f64::NEG_INFINITY),
            to.unwrap_or(f64::INFINITY)
        );
    }
    let n_seg = epochs.len().max(1);
    let mut overall = Acc::default();
    let mut segs: Vec<Acc> = (0..n_seg).map(|_| Acc::default()).collect();
    let mut series = Vec::new();
    for (t, ind, k) in &samples {
        if *t > lo && *t <= hi {
            overall.push(*t - t0, ind);
            segs[*k].push(*t - t0, ind);
            series.push((*t - t0, *ind));
        }
    }
    if overall.rms.count() == 0 {
        bail!(
            "no samples in the window ({}, {}] s",
            from.map_or("start".into(), |f| f.to_string()),
            to.map_or("end".into(), |f| f.to_string())
        );
    }
    let segments = segs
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
        overall: overall.result(),
        segments,
        epochs,
        series,
        t0,
    })
}

/// The road a recording drove over, for replay (`road.source file`): the heights under both
/// wheels from its `State` messages (what the plant saw), or else from its `RoadProfile`
/// messages. Times are the message stamps, relative to the first when they are wall-clock.
pub fn road_samples(rec: &Recording) -> Result<RoadSamples> {
    let mut pts: Vec<(f64, f64, Option<f64>)> = if !rec.states.is_empty() {
        rec.states
            .iter()
            .map(|s| {
                (
                    interface::seconds(&s.msg.header.stamp),
                    s.msg.front_road_z,
                    Some(s.msg.rear_road_z),
                )
            })
            .collect()
    } else if !rec.roads.is_empty() {
        rec.roads
            .iter()
            .map(|r| {
                (
                    interface::seconds(&r.msg.header.stamp),
                    r.msg.front,
                    r.msg.has_rear.then_some(r.msg.rear),
                )
            })
            .collect()
    } else {
        bail!("the recording has no State or RoadProfile messages: no road to replay");
    };
    if let Some(&(t, _, _)) = pts.first().filter(|p| p.0 > WALL_CLOCK_STAMP_S) {
        pts.iter_mut().for_each(|p| p.0 -= t);
    }
    let explicit_rear = pts.iter().all(|p| p.2.is_some());
    let mut out = RoadSamples {
        zr: explicit_rear.then(Vec::new),
        ..Default::default()
    };
    for (t, zf, zr) in pts {
        // Keep strictly increasing times (a repeated stamp adds nothing).
        if out.t.last().is_some_and(|&last| t <= last) {
            continue;
        }
        out.t.push(t);
        out.zf.push(zf);
        if let (Some(v), Some(z)) = (out.zr.as_mut(), zr) {
            v.push(z);
        }
    }
    if out.t.len() < 2 {
        bail!(
            "the recording has {} road sample(s): at least 2 are needed to replay",
            out.t.len()
        );
    }
    Ok(out)
}
