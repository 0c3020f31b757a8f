//! The recorder as the plant loop's tap: every message the loop publishes or takes, and the
//! parameter events the loop stamps when a change takes effect, on the channels of the plant's
//! topics (`interface::TopicNames::specs`).

use super::handle::{ChannelId, Recorder, RecorderError, RecordingTotals};
use super::options::{RecorderOptions, Topic};
use crate::interface::{types, Tap, Tapped, TopicNames};
use std::path::PathBuf;
use std::sync::Arc;

/// Start recording the plant's topics with `opts` (path, queue, flush period, lossless).
/// Fails only for a file that exists already (every topic type has a definition).
pub fn record_topics(opts: RecorderOptions, names: &TopicNames) -> Result<Arc<Recorder>, RecorderError> {
    let topics: Vec<Topic> = names.specs().iter().map(Topic::from).collect();
    Recorder::start(opts, topics).map(Arc::new)
}

/// How a recording ended.
#[derive(Debug)]
pub enum Finished {
    /// Closed (summary and CRCs written unless `status.error` says why not).
    Closed(RecordingTotals),
    /// Still shared: the last owner's drop finishes the file.
    Shared { path: PathBuf },
}

/// Close the file (summary, CRCs) once nobody else holds the recorder.
pub fn finish(rec: Arc<Recorder>) -> Finished {
    let path = rec.path().to_path_buf();
    match Arc::try_unwrap(rec) {
        Ok(r) => Finished::Closed(r.finish()),
        Err(_) => Finished::Shared { path },
    }
}

/// Feeds the recorder from the loop: looks the topic up among the registered channels.
pub struct RecorderTap {
    rec: Arc<Recorder>,
    /// Topic names seen so far and their channels, found by pointer (the loop's names are
    /// shared `Arc<str>`s): no string comparison per message.
    known: Vec<(Arc<str>, ChannelId)>,
    unknown: u64,
    /// Wait for room when the queue is full (the loop says when: nothing is late).
    lossless: bool,
}

impl RecorderTap {
    /// A tap that starts lossless (a plant driven step by step); the node's loop makes it drop
    /// (and report) instead while it is paced.
    pub fn new(rec: Arc<Recorder>) -> Self {
        RecorderTap { rec, known: Vec::new(), unknown: 0, lossless: true }
    }

    fn channel(&mut self, topic: &Arc<str>) -> Option<ChannelId> {
        if let Some((_, ch)) = self.known.iter().find(|(t, _)| Arc::ptr_eq(t, topic)) {
            return Some(*ch);
        }
        let ch = self.rec.channel(topic)?;
        if self.known.len() < 64 {
            self.known.push((Arc::clone(topic), ch));
        }
        Some(ch)
    }
}

impl Tap for RecorderTap {
    fn offer(&mut self, m: Tapped) {
        let Some(ch) = self.channel(&m.topic) else {
            self.unknown += 1;
            return;
        };
        if m.type_name == types::PARAMETER_EVENT {
            // Rare, and the analysis needs every one: past the queue bound.
            self.rec.record_always(ch, m.log_time_ns, m.publish_time_ns, m.cdr);
        } else {
            // Copied into the queue: the loop's buffer is freed here, on the loop's thread.
            self.rec.record_bytes(ch, m.log_time_ns, m.publish_time_ns, &m.cdr, self.lossless);
        }
    }
    fn set_lossless(&mut self, lossless: bool) {
        self.lossless = lossless;
    }
    fn dropped(&self) -> u64 {
        let s = self.rec.status();
        s.dropped_full + s.dropped_failed + self.unknown
    }
    fn error(&self) -> Option<String> {
        self.rec.status().error
    }
}
