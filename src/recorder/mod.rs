//! Recording to MCAP in the rosbag2 conventions (ROS-NOTES 5), off the caller's thread.
//!
//! The caller (the node's loop, a batch tool) hands `(channel, log_time, publish_time, CDR
//! bytes)` to [`Recorder::record`], which never blocks: the message goes into a bounded queue,
//! or is counted as dropped when the queue is full. A writer thread owns the file: zstd chunks,
//! message indexes, statistics and CRCs (the `mcap` crate's defaults), a chunk finished and the
//! file flushed at least every `flush_period` (so a SIGKILL loses at most that much), and on
//! [`Recorder::finish`] a `rosbag2` metadata record plus the summary. An unwritable path or a
//! full disk puts the recorder in an error state ([`RecorderStatus::error`]) that the caller
//! can log and report; it never stops the caller.

pub mod messages;
pub mod metadata;
pub mod plant;
pub mod schema;

pub use metadata::Qos;

use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::mpsc::{self, Sender, TryRecvError};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant, SystemTime};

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

/// What the half_car node publishes and receives, under their default names.
pub fn node_topics() -> Vec<Topic> {
    use schema::*;
    vec![
        Topic::new("/metrics", METRICS, Qos::DEFAULT),
        Topic::new("/state", STATE, Qos::DEFAULT),
        Topic::new("/road", ROAD_PROFILE, Qos::DEFAULT),
        Topic::new("/actuator_force", ACTUATOR_FORCE, Qos::DEFAULT),
        Topic::new("/diagnostics", DIAGNOSTIC_ARRAY, Qos::DEFAULT),
        Topic::new("/clock", CLOCK, Qos::DEFAULT),
        Topic::new("/parameter_events", PARAMETER_EVENT, Qos::DEFAULT),
    ]
}

/// UTC calendar time of `secs` since the Unix epoch: (year, month, day, hour, minute, second).
pub fn utc_civil(secs: u64) -> (i64, u32, u32, u32, u32, u32) {
    let (days, rem) = (secs / 86_400, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days as i64 + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = (doy - (153 * mp + 2) / 5 + 1) as u32;
    let m = if mp < 10 { mp + 3 } else { mp - 9 } as u32;
    let y = yoe + era * 400 + i64::from(m <= 2);
    (
        y,
        m,
        d,
        (rem / 3600) as u32,
        (rem / 60 % 60) as u32,
        (rem % 60) as u32,
    )
}

/// The default recording file: `recordings/half_car_<UTC yyyymmddThhmmssZ>.mcap`.
pub fn default_path(now: SystemTime) -> PathBuf {
    let secs = now
        .duration_since(SystemTime::UNIX_EPOCH)
        .map(|d| d.as_secs())
        .unwrap_or(0);
    let (y, m, d, hh, mm, ss) = utc_civil(secs);
    PathBuf::from(format!(
        "recordings/half_car_{y:04}{m:02}{d:02}T{hh:02}{mm:02}{ss:02}Z.mcap"
    ))
}

/// `record.path` as a file: empty means [`default_path`] now.
pub fn resolve_path(record_path: &str) -> PathBuf {
    if record_path.is_empty() {
        default_path(SystemTime::now())
    } else {
        PathBuf::from(record_path)
    }
}

/// Nanoseconds since the Unix epoch now (wall clock), the log time of a received message.
pub fn now_ns() -> u64 {
    SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0)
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
    pub zstd_level: u32,
    /// Lossless mode: when the queue is full, [`Recorder::record`] waits for room instead of
    /// dropping. For runs on simulated time as fast as possible (`real_time_factor` 0), where
    /// nothing is late and every step must be on file; never for a real-time loop.
    pub wait_when_full: bool,
}

impl RecorderOptions {
    pub fn new(path: impl Into<PathBuf>) -> Self {
        RecorderOptions {
            path: path.into(),
            queue: 16_384,
            flush_period: Duration::from_millis(500),
            chunk_size: 4 << 20,
            zstd_level: 1,
            wait_when_full: false,
        }
    }
}

/// Index of a registered topic (in the order given to [`Recorder::start`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ChannelId(pub usize);

/// A snapshot of the recorder's health, for logs and `/diagnostics`.
#[derive(Clone, Debug, PartialEq)]
pub struct RecorderStatus {
    pub path: PathBuf,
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
pub struct RecordSummary {
    pub status: RecorderStatus,
    /// Messages per topic, in registration order.
    pub counts: Vec<(String, u64)>,
}

#[derive(Default)]
struct Shared {
    /// Messages queued and not yet taken by the writer (the queue bound is on this).
    pending: AtomicUsize,
    written: AtomicU64,
    dropped_full: AtomicU64,
    dropped_failed: AtomicU64,
    flushes: AtomicU64,
    error: Mutex<Option<String>>,
}

impl Shared {
    fn fail(&self, what: String) {
        let mut e = self.error.lock().unwrap_or_else(|p| p.into_inner());
        if e.is_none() {
            *e = Some(what);
        }
    }
    fn failed(&self) -> bool {
        self.error.lock().map(|e| e.is_some()).unwrap_or(true)
    }
}

enum Cmd {
    Msg {
        channel: usize,
        log_time: u64,
        publish_time: u64,
        data: Vec<u8>,
    },
    Finish,
}

/// The recorder: a queue in front of a writer thread that owns the MCAP file.
pub struct Recorder {
    tx: Sender<Cmd>,
    queue: usize,
    wait_when_full: bool,
    shared: Arc<Shared>,
    thread: Option<JoinHandle<Vec<u64>>>,
    path: PathBuf,
    topics: Vec<Topic>,
}

impl Recorder {
    /// Start recording `topics` into `opts.path` (parent folders are created). Fails only for a
    /// topic whose type has no known definition; file errors show in [`Recorder::status`].
    pub fn start(opts: RecorderOptions, topics: Vec<Topic>) -> Result<Recorder, String> {
        let schemas = topics
            .iter()
            .map(|t| schema::ros2msg_schema(t.type_name))
            .collect::<Result<Vec<_>, _>>()?;
        // An unbounded channel with the bound kept by `pending`, so that rare messages that
        // must not be lost (parameter events) can always get in.
        let (tx, rx) = mpsc::channel();
        let (queue, wait_when_full) = (opts.queue.max(1), opts.wait_when_full);
        let shared = Arc::new(Shared::default());
        let (sh, tp, path) = (shared.clone(), topics.clone(), opts.path.clone());
        let thread = std::thread::Builder::new()
            .name("mcap-recorder".into())
            .spawn(move || writer_thread(&opts, &tp, &schemas, rx, &sh))
            .map_err(|e| format!("cannot start the recorder thread: {e}"))?;
        Ok(Recorder {
            tx,
            queue,
            wait_when_full,
            shared,
            thread: Some(thread),
            path,
            topics,
        })
    }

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
        if self.shared.pending.load(Ordering::Acquire) >= self.queue {
            if !self.wait_when_full {
                self.shared.dropped_full.fetch_add(1, Ordering::Relaxed);
                return false;
            }
            while self.shared.pending.load(Ordering::Acquire) >= self.queue && !self.shared.failed()
            {
                std::thread::sleep(Duration::from_micros(50));
            }
        }
        self.record_always(ch, log_time, pub_time, data)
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
        let (channel, publish_time) = (ch, pub_time);
        if channel.0 >= self.topics.len() || self.shared.failed() {
            self.shared.dropped_failed.fetch_add(1, Ordering::Relaxed);
            return false;
        }
        self.shared.pending.fetch_add(1, Ordering::AcqRel);
        if self
            .tx
            .send(Cmd::Msg {
                channel: channel.0,
                log_time,
                publish_time,
                data,
            })
            .is_err()
        {
            self.shared.pending.fetch_sub(1, Ordering::AcqRel);
            self.shared.dropped_failed.fetch_add(1, Ordering::Relaxed);
            return false;
        }
        true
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
            path: self.path.clone(),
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
    pub fn finish(mut self) -> RecordSummary {
        self.stop()
    }

    fn stop(&mut self) -> RecordSummary {
        // A blocking send: Finish must get in behind whatever is queued.
        let _ = self.tx.send(Cmd::Finish);
        let counts = self
            .thread
            .take()
            .and_then(|t| t.join().ok())
            .unwrap_or_default();
        RecordSummary {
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

/// The file under the MCAP writer. The first I/O error puts the recorder in its error state;
/// from then on writes are discarded (positions still advance), so the `mcap` writer never sees
/// an error mid-record (after one it cannot even be dropped safely) and the caller goes on.
struct Sink {
    file: File,
    shared: Arc<Shared>,
    path: PathBuf,
    /// Logical position and length once failed.
    pos: u64,
    len: u64,
    failed: bool,
}

impl Sink {
    fn failure(&mut self, what: &str, e: std::io::Error) {
        if !self.failed {
            self.failed = true;
            if let Ok(p) = self.file.stream_position() {
                self.pos = p;
                self.len = p;
            }
            self.shared.fail(format!(
                "cannot {what} recording {}: {e}",
                self.path.display()
            ));
        }
    }
}

impl Write for Sink {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if !self.failed {
            match self.file.write(buf) {
                Ok(n) => return Ok(n),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => return Err(e),
                Err(e) => self.failure("write", e),
            }
        }
        self.pos += buf.len() as u64;
        self.len = self.len.max(self.pos);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        if !self.failed {
            if let Err(e) = self.file.flush() {
                self.failure("write", e);
            }
        }
        Ok(())
    }
}

impl Seek for Sink {
    fn seek(&mut self, to: SeekFrom) -> std::io::Result<u64> {
        if !self.failed {
            match self.file.seek(to) {
                Ok(p) => return Ok(p),
                Err(e) => self.failure("seek in", e),
            }
        }
        self.pos = match to {
            SeekFrom::Start(p) => p,
            SeekFrom::Current(d) => self.pos.saturating_add_signed(d),
            SeekFrom::End(d) => self.len.saturating_add_signed(d),
        };
        Ok(self.pos)
    }
}

type McapWriter = mcap::Writer<BufWriter<Sink>>;

fn open(
    opts: &RecorderOptions,
    topics: &[Topic],
    schemas: &[String],
    shared: &Arc<Shared>,
) -> Result<(McapWriter, Vec<u16>), String> {
    let path = &opts.path;
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)
            .map_err(|e| format!("cannot create folder {}: {e}", dir.display()))?;
    }
    let file = File::create(path)
        .map_err(|e| format!("cannot create recording {}: {e}", path.display()))?;
    let sink = Sink {
        file,
        shared: shared.clone(),
        path: path.clone(),
        pos: 0,
        len: 0,
        failed: false,
    };
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .library(concat!("half_car ", env!("CARGO_PKG_VERSION")))
        .compression(Some(mcap::Compression::Zstd))
        .compression_level(opts.zstd_level)
        // Compress on this (low-priority) thread: the crate's default starts a zstd worker per
        // core, and their bursts at each chunk flush took both cores from the plant loop.
        .compression_threads(0)
        .chunk_size(Some(opts.chunk_size))
        .create(BufWriter::with_capacity(1 << 16, sink))
        .map_err(|e| io_error(path, e))?;
    let mut ids = Vec::with_capacity(topics.len());
    for (t, s) in topics.iter().zip(schemas) {
        let schema = w
            .add_schema(t.type_name, "ros2msg", s.as_bytes())
            .map_err(|e| io_error(path, e))?;
        let meta = BTreeMap::from([(
            "offered_qos_profiles".to_string(),
            metadata::qos_yaml(&t.qos),
        )]);
        ids.push(
            w.add_channel(schema, &t.name, "cdr", &meta)
                .map_err(|e| io_error(path, e))?,
        );
    }
    w.flush().map_err(|e| io_error(path, e))?;
    Ok((w, ids))
}

fn io_error(path: &Path, e: mcap::McapError) -> String {
    format!("cannot write recording {}: {e}", path.display())
}

/// How often the writer thread looks at the queue when it is empty. Each look is a wake-up
/// (the producer never wakes it: it only queues); 20 ms is 200 messages at the node's 1 kHz
/// publishing and 4000 as fast as possible, far below the queue bound.
const POLL: Duration = Duration::from_millis(20);

/// The writer thread. Returns the message count per topic.
fn writer_thread(
    opts: &RecorderOptions,
    topics: &[Topic],
    schemas: &[String],
    rx: mpsc::Receiver<Cmd>,
    shared: &Arc<Shared>,
) -> Vec<u64> {
    // Below the plant loop and DDS: nice 10 for this thread (Linux per-thread nice). The queue
    // absorbs the delay; a loop waiting for a CPU would not.
    // SAFETY: setpriority on this thread's own id; a failure leaves the default priority.
    unsafe { libc::setpriority(libc::PRIO_PROCESS, libc::gettid() as libc::id_t, 10) };
    let mut counts = vec![0u64; topics.len()];
    let mut opened = match open(opts, topics, schemas, shared) {
        Ok(w) => Some(w),
        Err(e) => {
            shared.fail(e);
            None
        }
    };
    let (mut first, mut last) = (u64::MAX, 0u64);
    let mut next_flush = Instant::now() + opts.flush_period;
    let mut dirty = false;
    loop {
        // Once the file failed, stop writing (the sink discards whatever the writer still has).
        if shared.failed() {
            opened = None;
        }
        // Drain what is queued, then sleep a poll period: a sender never has to wake this
        // thread (a wake-up per message would cost more than writing the message).
        let cmd = match rx.try_recv() {
            Ok(c) => Some(c),
            Err(TryRecvError::Empty) => {
                let wait = next_flush
                    .saturating_duration_since(Instant::now())
                    .min(POLL);
                std::thread::sleep(wait);
                None
            }
            Err(TryRecvError::Disconnected) => Some(Cmd::Finish),
        };
        match cmd {
            Some(Cmd::Msg {
                channel,
                log_time,
                publish_time,
                data,
            }) => {
                shared.pending.fetch_sub(1, Ordering::AcqRel);
                let Some((w, ids)) = opened.as_mut() else {
                    shared.dropped_failed.fetch_add(1, Ordering::Relaxed);
                    continue;
                };
                let header = mcap::records::MessageHeader {
                    channel_id: ids[channel],
                    sequence: counts[channel] as u32,
                    log_time,
                    publish_time,
                };
                match w.write_to_known_channel(&header, &data) {
                    Ok(()) => {
                        counts[channel] += 1;
                        first = first.min(log_time);
                        last = last.max(log_time);
                        dirty = true;
                        shared.written.fetch_add(1, Ordering::Relaxed);
                    }
                    Err(e) => {
                        shared.fail(io_error(&opts.path, e));
                        shared.dropped_failed.fetch_add(1, Ordering::Relaxed);
                    }
                }
            }
            Some(Cmd::Finish) => break,
            None => {}
        }
        if Instant::now() >= next_flush {
            if let (Some((w, _)), true) = (opened.as_mut(), dirty) {
                // Finishing the chunk makes everything so far readable after a crash.
                match w.flush() {
                    Ok(()) if !shared.failed() => {
                        shared.flushes.fetch_add(1, Ordering::Relaxed);
                    }
                    Ok(()) => {}
                    Err(e) => shared.fail(io_error(&opts.path, e)),
                }
                dirty = false;
            }
            next_flush = Instant::now() + opts.flush_period;
        }
    }
    if shared.failed() {
        opened = None;
    }
    if let Some((mut w, _)) = opened {
        if let Err(e) = close(&mut w, opts, topics, &counts, first, last) {
            shared.fail(e);
        }
        match w.into_inner().into_inner() {
            Ok(sink) if !sink.failed => {
                if let Err(e) = sink.file.sync_all() {
                    shared.fail(format!(
                        "cannot sync recording {}: {e}",
                        opts.path.display()
                    ));
                }
            }
            Ok(_) => {}
            Err(e) => shared.fail(format!(
                "cannot write recording {}: {}",
                opts.path.display(),
                e.error()
            )),
        }
    }
    counts
}

fn close(
    w: &mut McapWriter,
    opts: &RecorderOptions,
    topics: &[Topic],
    counts: &[u64],
    first: u64,
    last: u64,
) -> Result<(), String> {
    let file_name = opts
        .path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stats: Vec<metadata::TopicStats> = topics
        .iter()
        .zip(counts)
        .map(|(t, &count)| metadata::TopicStats {
            name: &t.name,
            type_name: t.type_name,
            qos: t.qos,
            count,
        })
        .collect();
    let start = if first == u64::MAX { 0 } else { first };
    let yaml = metadata::serialized_metadata(&file_name, start, last.max(start), &stats);
    let meta = mcap::records::Metadata {
        name: "rosbag2".into(),
        metadata: BTreeMap::from([("serialized_metadata".to_string(), yaml)]),
    };
    w.write_metadata(&meta)
        .map_err(|e| io_error(&opts.path, e))?;
    w.finish().map_err(|e| io_error(&opts.path, e))?;
    Ok(())
}
