//! What to record and how: the topics (name, type, offered QoS) and the recorder's options.

use crate::interface::Qos;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A topic to record: name, full type name (`pkg/msg/Type`, see [`schema::TYPES`]), QoS.
#[derive(Clone, Debug, PartialEq)]
pub struct Topic {
    pub name: String,
    pub type_name: &'static str,
    pub qos: Qos,
    /// In a split recording, every part after the first begins with this topic's messages of
    /// the parts before it (their own times), so that each part reads alone: the parameter
    /// events, whose first one holds every value and the others the changes.
    pub repeat_in_parts: bool,
}

impl Topic {
    /// A topic; parameter events are repeated in later parts ([`Topic::repeat_in_parts`]).
    pub fn new(name: &str, type_name: &'static str, qos: Qos) -> Self {
        Topic {
            name: name.to_string(),
            type_name,
            qos,
            repeat_in_parts: type_name == crate::interface::types::PARAMETER_EVENT,
        }
    }
}

impl From<&crate::interface::TopicSpec> for Topic {
    fn from(t: &crate::interface::TopicSpec) -> Self {
        Topic::new(&t.name, t.type_name, t.qos)
    }
}

/// How to record.
#[derive(Clone, Debug)]
pub struct RecorderOptions {
    pub path: PathBuf,
    /// Messages the queue holds before new ones are dropped.
    pub queue: usize,
    /// Longest time between chunk flushes (durability bound after SIGKILL).
    pub flush_period: Duration,
    /// Target uncompressed chunk size, bytes.
    pub chunk_size: u64,
    /// zstd level of the chunks; negative levels are zstd's fast ones (see docs/recording.md).
    pub zstd_level: i32,
    /// Lossless mode: when the queue is full, [`Recorder::record`] waits for room instead of
    /// dropping. For runs on simulated time as fast as possible (`real_time_factor` 0), where
    /// nothing is late and every step must be on file; never for a real-time loop.
    pub wait_when_full: bool,
    /// When the file exists: refuse (a path the user named: never overwrite a recording), or
    /// number it (`name_1.mcap`, ...: a default name that two plants happened to share).
    pub number_if_exists: bool,
    /// Bounded files: the recording as parts of at most this span or size (none by default).
    pub split: Split,
}

/// A recording in parts, as rosbag2's `max_bag_duration` / `max_bag_size`: each part is a
/// whole recording of its own (every channel, the rosbag2 metadata of its messages, summary),
/// named `<stem>_<part, 4 digits>.mcap` beside `path`. Bounded files bound the writer's memory
/// too: the `mcap` writer keeps a chunk index of every chunk of its file until the file is
/// finished (about 200 bytes a chunk, a chunk every `flush_period`: 1.4 MiB an hour).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Split {
    /// Longest span of log times in one part, ns (a message at or past it starts the next
    /// part); 0: no limit.
    pub max_duration_ns: u64,
    /// Largest part on disk, bytes: a part is finished once it has reached this size (checked
    /// as chunks are written, so a part passes it by less than a chunk); 0: no limit.
    pub max_bytes: u64,
}

impl Split {
    pub fn is_on(&self) -> bool {
        self.max_duration_ns > 0 || self.max_bytes > 0
    }

    /// The file of part `index` of a recording at `path`: `path` itself when not split.
    pub fn part_path(&self, path: &Path, index: u64) -> PathBuf {
        if !self.is_on() {
            return path.to_path_buf();
        }
        let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
        path.with_file_name(format!("{stem}_{index:04}.mcap"))
    }

    /// Whether a part whose first message was logged at `first` (ns; `u64::MAX`: none yet)
    /// and that holds `bytes` on disk ends before a message logged at `next`. A part holds
    /// at least one message.
    pub fn ends_before(&self, first: u64, next: u64, bytes: u64) -> bool {
        first != u64::MAX
            && ((self.max_duration_ns > 0 && next.saturating_sub(first) >= self.max_duration_ns)
                || (self.max_bytes > 0 && bytes >= self.max_bytes))
    }
}

impl RecorderOptions {
    pub fn new(path: impl Into<PathBuf>) -> Self {
        RecorderOptions {
            path: path.into(),
            queue: 16_384,
            flush_period: Duration::from_millis(500),
            chunk_size: 4 << 20,
            // zstd's fast level -3 (what libmcap, rosbag2's MCAP writer, calls `Fast`): about
            // half the compression time of level 1 for files ~5 % larger (docs/recording.md).
            zstd_level: -3,
            wait_when_full: false,
            number_if_exists: false,
            split: Split::default(),
        }
    }

    /// A node's recording: into `record_path`, or a new default name of node `fqn` when that
    /// is empty (numbered if it exists: see [`RecorderOptions::number_if_exists`]).
    pub fn for_node(record_path: &str, fqn: &str, split: Split) -> Self {
        let mut opts = RecorderOptions::new(super::paths::resolve_path(record_path, fqn));
        opts.number_if_exists = record_path.is_empty();
        opts.split = split;
        opts
    }
}

