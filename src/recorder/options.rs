//! What to record and how: the topics (name, type, offered QoS) and the recorder's options.

use crate::interface::Qos;
use std::path::PathBuf;
use std::time::Duration;

/// A topic to record: name, full type name (`pkg/msg/Type`, see [`schema::TYPES`]), QoS.
#[derive(Clone, Debug, PartialEq)]
pub struct Topic {
    pub name: String,
    pub type_name: &'static str,
    pub qos: Qos,
}

impl Topic {
    pub fn new(name: &str, type_name: &'static str, qos: Qos) -> Self {
        Topic {
            name: name.to_string(),
            type_name,
            qos,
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
        }
    }
}

