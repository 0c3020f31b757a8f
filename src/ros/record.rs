//! The MCAP recorder (`crate::recorder`) as the node's message sink: every message the loop
//! publishes or takes, and the parameter events the loop stamps when a change takes effect.

use super::node::TopicNames;
use super::plant_loop::{Level, LogLine};
use super::sink::{MessageSink, Tapped};
use crate::config::PlantSettings;
use crate::recorder::{resolve_path, schema, ChannelId, Qos, Recorder, RecorderOptions, Topic};
use std::sync::Arc;

/// Start recording the node's topics into `record.path` (or the timestamped default). In sim
/// time with `real_time_factor` 0 nothing is late, so the loop waits for the recorder rather
/// than drop a step; otherwise a full queue drops and counts.
pub fn start(settings: &PlantSettings, names: &TopicNames) -> Arc<Recorder> {
    let topics = vec![
        Topic::new(&names.metrics, schema::METRICS, Qos::DEFAULT),
        Topic::new(&names.state, schema::STATE, Qos::DEFAULT),
        Topic::new(&names.road, schema::ROAD_PROFILE, Qos::DEFAULT),
        Topic::new(&names.actuator_force, schema::ACTUATOR_FORCE, Qos::DEFAULT),
        Topic::new(&names.diagnostics, schema::DIAGNOSTIC_ARRAY, Qos::DEFAULT),
        Topic::new(&names.clock, schema::CLOCK, Qos::DEFAULT),
        // rclcpp offers /parameter_events reliable, keep-last 1000.
        Topic::new(
            &names.parameter_events,
            schema::PARAMETER_EVENT,
            Qos {
                depth: 1000,
                ..Qos::DEFAULT
            },
        ),
    ];
    let mut opts = RecorderOptions::new(resolve_path(&settings.record_path));
    opts.wait_when_full = settings.sim_time && settings.real_time_factor == 0.0;
    // Every type above has a definition, so start cannot fail.
    Arc::new(Recorder::start(opts, topics).expect("recorder topics have definitions"))
}

/// Close the file (summary, CRCs) and say what was recorded.
pub fn finish(rec: Arc<Recorder>) -> LogLine {
    let path = rec.path().display().to_string();
    match Arc::try_unwrap(rec) {
        Ok(r) => {
            let s = r.finish();
            let st = &s.status;
            match &st.error {
                Some(e) => LogLine {
                    level: Level::Error,
                    text: format!("recording {path} failed: {e}"),
                },
                None => LogLine {
                    level: Level::Info,
                    text: format!(
                        "recorded {path}: {} messages, {} dropped (queue full)",
                        st.written, st.dropped_full
                    ),
                },
            }
        }
        // Still shared: the last owner's drop finishes the file.
        Err(_) => LogLine {
            level: Level::Warn,
            text: format!("recording {path} is closed by its last user"),
        },
    }
}

/// Feeds the recorder from the loop: looks the topic up among the registered channels.
pub struct RecorderSink {
    rec: Arc<Recorder>,
    unknown: u64,
}

impl RecorderSink {
    pub fn new(rec: Arc<Recorder>) -> Self {
        RecorderSink { rec, unknown: 0 }
    }

    fn channel(&self, topic: &str) -> Option<ChannelId> {
        self.rec.channel(topic)
    }
}

impl MessageSink for RecorderSink {
    fn offer(&mut self, m: Tapped) {
        let Some(ch) = self.channel(&m.topic) else {
            self.unknown += 1;
            return;
        };
        if m.type_name == schema::PARAMETER_EVENT {
            // Rare, and the analysis needs every one: past the queue bound.
            self.rec
                .record_always(ch, m.log_time_ns, m.publish_time_ns, m.cdr);
        } else {
            self.rec.record(ch, m.log_time_ns, m.publish_time_ns, m.cdr);
        }
    }
    fn dropped(&self) -> u64 {
        let s = self.rec.status();
        s.dropped_full + s.dropped_failed + self.unknown
    }
    fn error(&self) -> Option<String> {
        self.rec.status().error
    }
}
