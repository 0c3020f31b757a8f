//! Recording a running plant: the per-step messages (`State`, `Metrics`, `/clock`) and the
//! parameter events, on the channels of [`super::node_topics`]. The node and the batch driver
//! both go through this, so their recordings have the same shape.

use super::messages::{header, metrics_msg, state_msg};
use super::{schema, ChannelId, Recorder};
use crate::config::PlantSettings;
use crate::interface::{stamp, Time};
use crate::metrics::WindowRms;
use crate::ros::params::{all, event};
use crate::sim::Sample;
use ros2_interfaces_jazzy_serde::diagnostic_msgs::msg::{
    DiagnosticArray, DiagnosticStatus, KeyValue,
};
use ros2_interfaces_jazzy_serde::rcl_interfaces::msg::ParameterEvent;
use ros2_interfaces_jazzy_serde::rosgraph_msgs::msg::Clock;

/// The channels a plant records on, plus the sliding RMS its `Metrics` carry.
pub struct PlantChannels {
    state: Option<ChannelId>,
    metrics: Option<ChannelId>,
    clock: Option<ChannelId>,
    params: Option<ChannelId>,
    diagnostics: Option<ChannelId>,
    window: WindowRms,
    window_s: f64,
    pub frame_id: String,
    pub node: String,
}

fn by_type(rec: &Recorder, type_name: &str) -> Option<ChannelId> {
    rec.topics()
        .iter()
        .position(|t| t.type_name == type_name)
        .map(ChannelId)
}

impl PlantChannels {
    /// Channels found by type among the recorder's topics (a missing one is not recorded).
    pub fn new(rec: &Recorder, settings: &PlantSettings, node: &str) -> Self {
        PlantChannels {
            state: by_type(rec, schema::STATE),
            metrics: by_type(rec, schema::METRICS),
            clock: by_type(rec, schema::CLOCK),
            params: by_type(rec, schema::PARAMETER_EVENT),
            diagnostics: by_type(rec, schema::DIAGNOSTIC_ARRAY),
            window: WindowRms::new((settings.rms_window_s * settings.rate_hz).round() as usize),
            window_s: settings.rms_window_s,
            frame_id: "base_link".into(),
            node: node.to_string(),
        }
    }

    /// Follow a change of `rms_window_s` or `rate_hz`.
    pub fn retune(&mut self, settings: &PlantSettings) {
        self.window
            .resize((settings.rms_window_s * settings.rate_hz).round() as usize);
        self.window_s = settings.rms_window_s;
    }

    /// One step: `State`, `Metrics` and `/clock`, logged at `log_time` (ns) and published
    /// at the sample's simulated time.
    pub fn record_sample(
        &mut self,
        rec: &Recorder,
        s: &Sample,
        settings: &PlantSettings,
        log_time: u64,
    ) {
        let kind = settings.params.kind;
        let pub_time = ns(&stamp(s.t));
        self.window.push(&s.indicators);
        if let Some(ch) = self.state {
            rec.record_msg(
                ch,
                log_time,
                pub_time,
                &state_msg(s, kind, header(s.t, &self.frame_id)),
            );
        }
        if let Some(ch) = self.metrics {
            rec.record_msg(
                ch,
                log_time,
                pub_time,
                &metrics_msg(
                    s,
                    kind,
                    header(s.t, &self.frame_id),
                    &self.window.rms(),
                    self.window_s,
                ),
            );
        }
        if let Some(ch) = self.clock {
            rec.record_msg(ch, log_time, pub_time, &Clock { clock: stamp(s.t) });
        }
    }

    /// A parameter event (as published on `/parameter_events`).
    pub fn record_event(&self, rec: &Recorder, ev: &ParameterEvent, log_time: u64) {
        if let Some(ch) = self.params {
            if let Some(bytes) = rec.encode(ch, ev) {
                rec.record_always(ch, log_time, ns(&ev.stamp), bytes);
            }
        }
    }

    /// The start-up event declaring every parameter at simulated time `t`.
    pub fn record_declared(&self, rec: &Recorder, t: f64, settings: &PlantSettings, log_time: u64) {
        self.record_event(
            rec,
            &event(&self.node, stamp(t), all(settings), Vec::new()),
            log_time,
        );
    }

    /// An accepted change at simulated time `t`: every parameter whose value differs between
    /// `old` and `new`, as the node reports it (`ros::params::changed`).
    pub fn record_changed(
        &self,
        rec: &Recorder,
        t: f64,
        old: &PlantSettings,
        new: &PlantSettings,
        log_time: u64,
    ) {
        let changed = crate::ros::params::changed(old, new);
        if !changed.is_empty() {
            self.record_event(
                rec,
                &event(&self.node, stamp(t), Vec::new(), changed),
                log_time,
            );
        }
    }

    /// The recorder's own health as a `/diagnostics` entry (level OK, WARN on drops, ERROR on
    /// failure).
    pub fn record_diagnostics(&self, rec: &Recorder, t: f64, log_time: u64) {
        let Some(ch) = self.diagnostics else { return };
        let st = rec.status();
        let (level, message) = match (&st.error, st.dropped_full) {
            (Some(e), _) => (DiagnosticStatus::ERROR, e.clone()),
            (None, 0) => (DiagnosticStatus::OK, "recording".to_string()),
            (None, d) => (
                DiagnosticStatus::WARN,
                format!("{d} messages dropped (queue full)"),
            ),
        };
        let kv = |k: &str, v: String| KeyValue {
            key: k.into(),
            value: v,
        };
        let msg = DiagnosticArray {
            header: crate::interface::Header {
                stamp: stamp(t),
                frame_id: String::new(),
            },
            status: vec![DiagnosticStatus {
                level,
                name: format!("{}: recorder", self.node.trim_start_matches('/')),
                message,
                hardware_id: String::new(),
                values: vec![
                    kv("path", st.path.display().to_string()),
                    kv("written", st.written.to_string()),
                    kv("dropped_queue_full", st.dropped_full.to_string()),
                    kv("dropped_write_failed", st.dropped_failed.to_string()),
                ],
            }],
        };
        rec.record_msg(ch, log_time, ns(&stamp(t)), &msg);
    }
}

/// A ROS time as ns.
pub fn ns(t: &Time) -> u64 {
    t.sec.max(0) as u64 * 1_000_000_000 + t.nanosec as u64
}
