//! The recorder's handle: the caller's side of the queue in front of the writer thread.

use super::options::{RecorderOptions, Topic};
use super::schema;
use super::queue::{Push, Pushed, Queue};
use super::writer::{create_file, writer_thread, CreateError, Shared};
use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::thread::JoinHandle;

/// Why a recorder could not start (file errors come later, in [`RecorderStatus::error`]).
#[derive(Debug, thiserror::Error)]
pub enum RecorderError {
    #[error(transparent)]
    UnknownType(#[from] schema::UnknownType),
    #[error("cannot start the recorder thread: {0}")]
    Thread(std::io::Error),
    #[error("the recording {0} exists already: a recording is never overwritten; choose another record.path, or leave it empty for a new name")]
    Exists(String),
}

/// Index of a registered topic (in the order given to [`Recorder::start`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChannelId(pub usize);

/// A snapshot of the recorder's health, for logs and `/diagnostics`.
#[derive(Clone, Debug, PartialEq)]
pub struct RecorderStatus {
    /// The file being written: the last part of a split recording.
    pub path: PathBuf,
    /// Files begun: 1, or the parts of a split recording so far.
    pub parts: u64,
    /// Messages written to the file so far.
    pub written: u64,
    /// Messages dropped because the queue was full.
    pub dropped_full: u64,
    /// Messages dropped because the file could not be written.
    pub dropped_failed: u64,
    /// Chunk flushes so far.
    pub flushes: u64,
    /// Why recording stopped, if it did (unwritable path, full disk, ...).
    pub error: Option<String>,
}

/// What a finished recording holds.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordingTotals {
    pub status: RecorderStatus,
    /// Messages per topic, in registration order.
    pub counts: Vec<(String, u64)>,
}

/// The recorder: a queue in front of a writer thread that owns the MCAP file.
pub struct Recorder {
    queue: Arc<Queue>,
    wait_when_full: bool,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<Vec<u64>>>,
    path: PathBuf,
    topics: Vec<Topic>,
}

impl Recorder {
    /// Start recording `topics` into `opts.path` (parent folders are created). Fails for a file
    /// that exists already (never overwritten) and for a topic whose type has no known
    /// definition; other file errors (an unwritable folder, a full disk) put the recorder in its
    /// error state ([`Recorder::status`]) and the caller goes on.
    pub fn start(opts: RecorderOptions, topics: Vec<Topic>) -> Result<Recorder, RecorderError> {
        let schemas = topics
            .iter()
            .map(|t| schema::ros2msg_schema(t.type_name))
            .collect::<Result<Vec<_>, _>>()?;
        // Bounded by `opts.queue` messages, except for rare ones that must not be lost
        // (parameter events), which always get in.
        let queue = Arc::new(Queue::new(opts.queue));
        let wait_when_full = opts.wait_when_full;
        let shared = Arc::new(Shared::default());
        let mut opts = opts;
        // The first file: `path`, or its part 0 when split.
        let mut file = create_file(&opts.split.part_path(&opts.path, 0));
        if opts.number_if_exists {
            let base = opts.path.clone();
            for n in 1..1000 {
                if !matches!(file, Err(CreateError::Exists)) {
                    break;
                }
                let stem = base.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_default();
                opts.path = base.with_file_name(format!("{stem}_{n}.mcap"));
                file = create_file(&opts.split.part_path(&opts.path, 0));
            }
        }
        let path = opts.split.part_path(&opts.path, 0);
        let file = match file {
            Ok(f) => Ok(f),
            Err(CreateError::Exists) => return Err(RecorderError::Exists(path.display().to_string())),
            Err(CreateError::Other(e)) => Err(e),
        };
        *shared.current.lock().unwrap_or_else(|p| p.into_inner()) = path.clone();
        let (sh, tp, q) = (shared.clone(), topics.clone(), Arc::clone(&queue));
        let thread = std::thread::Builder::new()
            .name("mcap-recorder".into())
            .spawn(move || writer_thread(&opts, file, &tp, &schemas, &q, &sh))
            .map_err(RecorderError::Thread)?;
        Ok(Recorder {
            queue,
            wait_when_full,
            shared,
            thread: Some(thread),
            path,
            topics,
        })
    }

    /// The (first) file: `opts.path`, or its part 0 when split (the current part is in
    /// [`Recorder::status`]).
    pub fn path(&self) -> &Path {
        &self.path
    }

    pub fn topics(&self) -> &[Topic] {
        &self.topics
    }

    /// The channel of a topic name.
    pub fn channel(&self, topic: &str) -> Option<ChannelId> {
        self.topics
            .iter()
            .position(|t| t.name == topic)
            .map(ChannelId)
    }

    /// Queue one CDR message. Never blocks (unless [`RecorderOptions::wait_when_full`]);
    /// returns false if it was dropped (queue full or recorder failed).
    pub fn record(&self, ch: ChannelId, log_time: u64, pub_time: u64, data: Vec<u8>) -> bool {
        self.record_with(ch, log_time, pub_time, data, self.wait_when_full)
    }

    /// [`Recorder::record`], waiting for room when the queue is full if `wait` (else dropping).
    pub fn record_with(&self, ch: ChannelId, log_time: u64, pub_time: u64, data: Vec<u8>, wait: bool) -> bool {
        self.record_bytes(ch, log_time, pub_time, &data, wait)
    }

    /// [`Recorder::record_with`] for borrowed bytes: they are copied into the queue's buffer,
    /// so a caller that owns them keeps (and reuses or frees) them on its own thread.
    pub fn record_bytes(&self, ch: ChannelId, log_time: u64, pub_time: u64, data: &[u8], wait: bool) -> bool {
        self.push(ch, log_time, pub_time, data, if wait { Push::WaitIfFull } else { Push::DropIfFull })
    }

    /// Queue a rare message that must not be lost (a parameter event) past the queue bound.
    /// Never blocks.
    pub fn record_always(
        &self,
        ch: ChannelId,
        log_time: u64,
        pub_time: u64,
        data: Vec<u8>,
    ) -> bool {
        self.push(ch, log_time, pub_time, &data, Push::Always)
    }

    fn push(&self, ch: ChannelId, log_time: u64, pub_time: u64, data: &[u8], how: Push) -> bool {
        if ch.0 >= self.topics.len() || self.shared.failed() {
            self.shared.dropped_failed.fetch_add(1, Ordering::Relaxed);
            return false;
        }
        match self.queue.push(ch.0, log_time, pub_time, data, how) {
            Pushed::Queued => true,
            Pushed::Full => {
                self.shared.dropped_full.fetch_add(1, Ordering::Relaxed);
                false
            }
            Pushed::Gone => {
                self.shared.dropped_failed.fetch_add(1, Ordering::Relaxed);
                false
            }
        }
    }

    /// Encode `msg` as CDR and queue it ([`Recorder::record`]).
    pub fn record_msg<T: serde::Serialize>(
        &self,
        channel: ChannelId,
        log_time: u64,
        publish_time: u64,
        msg: &T,
    ) -> bool {
        self.encode(channel, msg)
            .is_some_and(|b| self.record(channel, log_time, publish_time, b))
    }

    /// `msg` as CDR for `channel`; an encoding failure puts the recorder in its error state.
    pub fn encode<T: serde::Serialize>(&self, channel: ChannelId, msg: &T) -> Option<Vec<u8>> {
        crate::interface::cdr::encode(msg)
            .map_err(|e| {
                self.shared.fail(format!(
                    "cannot encode a message for {}: {e}",
                    self.topic_name(channel)
                ))
            })
            .ok()
    }

    fn topic_name(&self, channel: ChannelId) -> &str {
        self.topics
            .get(channel.0)
            .map(|t| t.name.as_str())
            .unwrap_or("?")
    }

    pub fn status(&self) -> RecorderStatus {
        let s = &self.shared;
        RecorderStatus {
            path: s.current_path(),
            parts: s.parts.load(Ordering::Relaxed).max(1),
            written: s.written.load(Ordering::Relaxed),
            dropped_full: s.dropped_full.load(Ordering::Relaxed),
            dropped_failed: s.dropped_failed.load(Ordering::Relaxed),
            flushes: s.flushes.load(Ordering::Relaxed),
            error: s
                .error
                .lock()
                .map(|e| e.clone())
                .unwrap_or_else(|p| p.into_inner().clone()),
        }
    }

    /// Write everything queued, the metadata and the summary, and close the file. Blocks until
    /// the writer thread is done (call it on stop, not in the loop).
    pub fn finish(mut self) -> RecordingTotals {
        self.stop()
    }

    fn stop(&mut self) -> RecordingTotals {
        // The writer takes whatever is queued, then finishes the file.
        self.queue.close();
        let counts = self
            .thread
            .take()
            .and_then(|t| t.join().ok())
            .unwrap_or_default();
        RecordingTotals {
            status: self.status(),
            counts: self
                .topics
                .iter()
                .zip(counts.iter().chain(std::iter::repeat(&0)))
                .map(|(t, c)| (t.name.clone(), *c))
                .collect(),
        }
    }
}

impl Drop for Recorder {
    fn drop(&mut self) {
        if self.thread.is_some() {
            self.stop();
        }
    }
}

