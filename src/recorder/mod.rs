//! Recording to MCAP in the rosbag2 conventions, off the caller's thread, and reading it back.
//!
//! The caller (the plant loop's tap, a batch tool) hands `(channel, log_time, publish_time,
//! CDR bytes)` to [`Recorder::record`], which never blocks: the message goes into a bounded
//! queue, or is counted as dropped when the queue is full. A writer thread owns the file: zstd
//! chunks, message indexes, statistics and CRCs (the `mcap` crate's defaults), a chunk finished
//! and the file flushed at least every `flush_period` (so a SIGKILL loses at most that much),
//! and on [`Recorder::finish`] a `rosbag2` metadata record plus the summary. An unwritable path
//! or a full disk puts the recorder in an error state ([`RecorderStatus::error`]) that the
//! caller can log and report; it never stops the caller.
//!
//! - [`handle`]: the caller's side (queue, status); [`options`]: topics and options.
//! - `writer`: the writer thread and the fail-safe file under it.
//! - [`tap`]: the recorder as the plant loop's tap, on the plant's topics.
//! - [`reader`]: reading recordings back, streaming and verified (counts, completeness,
//!   decoded messages); `mcap_stream`: the bounded record reader under it.
//! - [`schema`], [`metadata`]: ros2msg schemas, QoS and rosbag2 metadata.
//! - [`paths`]: default file names.

pub mod handle;
mod mcap_records;
mod mcap_stream;
mod queue;
pub mod metadata;
pub mod options;
pub mod paths;
pub mod reader;
pub mod schema;
pub mod tap;
mod writer;

pub use handle::{ChannelId, Recorder, RecorderError, RecorderStatus, RecordingTotals};
pub use options::{RecorderOptions, Split, Topic};
pub use metadata::Qos;
pub use paths::{default_path, resolve_path, utc_civil};
pub use reader::{read, stream, Decode, ReadError, ReadOptions, Recording, Stop, StopKind};
pub use tap::{finish, record_topics, Finished, RecorderTap};
