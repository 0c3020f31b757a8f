//! The writer thread: owns the MCAP file, drains the queue, finishes chunks on time, and on
//! finish writes the `rosbag2` metadata record and the summary. The first I/O error puts the
//! recorder in its error state; the caller is never stopped by it.

use super::metadata;
use super::options::{RecorderOptions, Topic};
use super::queue::Queue;
use std::collections::BTreeMap;
use std::fs::File;
use std::io::{BufWriter, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// What the caller and the writer thread share: counters and the error.
#[derive(Default)]
pub(super) struct Shared {
    pub(super) written: AtomicU64,
    pub(super) dropped_full: AtomicU64,
    pub(super) dropped_failed: AtomicU64,
    pub(super) flushes: AtomicU64,
    /// Files begun (parts of a split recording; 1 otherwise).
    pub(super) parts: AtomicU64,
    /// Bytes handed to the current file so far.
    part_bytes: AtomicU64,
    /// The file being written (the last part of a split recording).
    pub(super) current: Mutex<PathBuf>,
    pub(super) error: Mutex<Option<String>>,
    /// `error` is set (read for every message: no lock).
    has_error: AtomicBool,
}

impl Shared {
    pub(super) fn fail(&self, what: String) {
        let mut e = self.error.lock().unwrap_or_else(|p| p.into_inner());
        if e.is_none() {
            *e = Some(what);
        }
        self.has_error.store(true, Ordering::Release);
    }
    pub(super) fn failed(&self) -> bool {
        self.has_error.load(Ordering::Acquire)
    }
    pub(super) fn current_path(&self) -> PathBuf {
        self.current.lock().unwrap_or_else(|p| p.into_inner()).clone()
    }
    fn begin_part(&self, path: &Path) {
        *self.current.lock().unwrap_or_else(|p| p.into_inner()) = path.to_path_buf();
        self.part_bytes.store(0, Ordering::Relaxed);
        self.parts.fetch_add(1, Ordering::Relaxed);
    }
}

/// The file under the MCAP writer (fail-safe: see below). The first I/O error puts the recorder in its error state;
/// from then on writes are discarded (positions still advance), so the `mcap` writer never sees
/// an error mid-record (after one it cannot even be dropped safely) and the caller goes on.
struct FailSafeFile {
    file: File,
    shared: Arc<Shared>,
    path: PathBuf,
    /// Logical position and length once failed.
    pos: u64,
    len: u64,
    failed: bool,
}

impl FailSafeFile {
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

impl Write for FailSafeFile {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        if !self.failed {
            match self.file.write(buf) {
                Ok(n) => {
                    self.shared.part_bytes.fetch_add(n as u64, Ordering::Relaxed);
                    return Ok(n);
                }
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

impl Seek for FailSafeFile {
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

type McapWriter = mcap::Writer<BufWriter<FailSafeFile>>;

/// Create the recording file: its folders, then the file itself, which must not exist yet (a
/// recording is never overwritten; two recorders given one path cannot both get it). An
/// existing character device (`/dev/null`, `/dev/full`) is opened as it is. Done by the
/// caller's thread, so that an existing file stops a node before it runs.
pub(super) fn create_file(path: &Path) -> Result<File, CreateError> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| CreateError::Other(format!("cannot create folder {}: {e}", dir.display())))?;
    }
    match std::fs::OpenOptions::new().write(true).create_new(true).open(path) {
        Ok(f) => Ok(f),
        Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => {
            use std::os::unix::fs::FileTypeExt;
            match std::fs::metadata(path) {
                Ok(m) if m.file_type().is_char_device() => std::fs::OpenOptions::new()
                    .write(true)
                    .open(path)
                    .map_err(|e| CreateError::Other(format!("cannot create recording {}: {e}", path.display()))),
                _ => Err(CreateError::Exists),
            }
        }
        Err(e) => Err(CreateError::Other(format!("cannot create recording {}: {e}", path.display()))),
    }
}

/// Why [`create_file`] failed.
pub(super) enum CreateError {
    /// A file (or anything but a character device) is there already.
    Exists,
    /// Reported through the recorder's error state, as every later I/O error is.
    Other(String),
}

/// An open part: the MCAP writer, the channel ids, and what the part holds so far (for its
/// rosbag2 metadata).
struct Part {
    path: PathBuf,
    writer: McapWriter,
    channel_ids: Vec<u16>,
    counts: Vec<u64>,
    /// First and last log time, ns (`u64::MAX`, 0: no message yet).
    first: u64,
    last: u64,
    /// First log time of the part's own messages (not the repeated ones), ns: where its span
    /// is measured from (`u64::MAX`: none yet).
    own_first: u64,
}

impl Part {
    fn write(&mut self, channel: usize, header: mcap::records::MessageHeader, data: &[u8]) -> Result<(), String> {
        let header = mcap::records::MessageHeader { channel_id: self.channel_ids[channel], ..header };
        self.writer.write_to_known_channel(&header, data).map_err(|e| io_error(&self.path, e))?;
        self.counts[channel] += 1;
        self.first = self.first.min(header.log_time);
        self.last = self.last.max(header.log_time);
        Ok(())
    }
}

/// The messages of the topics repeated at the start of every later part
/// ([`Topic::repeat_in_parts`]), as written: (channel, header, bytes). At most
/// [`REPEAT_MAX_BYTES`]: past it the repeat stops for good (parts from then on begin without
/// those messages, so they read as parts whose parameters are unknown, never as wrong ones).
#[derive(Default)]
struct Repeated {
    messages: Vec<(usize, mcap::records::MessageHeader, Vec<u8>)>,
    bytes: usize,
    given_up: bool,
}

/// 16 MiB: about 100,000 parameter changes.
const REPEAT_MAX_BYTES: usize = 16 << 20;

impl Repeated {
    fn keep(&mut self, channel: usize, header: &mcap::records::MessageHeader, data: &[u8]) {
        if self.given_up {
            return;
        }
        if self.bytes + data.len() > REPEAT_MAX_BYTES {
            *self = Repeated { given_up: true, ..Default::default() };
            return;
        }
        self.bytes += data.len();
        self.messages.push((channel, *header, data.to_vec()));
    }
}

fn open(
    opts: &RecorderOptions,
    path: &Path,
    file: File,
    topics: &[Topic],
    schemas: &[String],
    shared: &Arc<Shared>,
) -> Result<Part, String> {
    shared.begin_part(path);
    let sink = FailSafeFile {
        file,
        shared: shared.clone(),
        path: path.to_path_buf(),
        pos: 0,
        len: 0,
        failed: false,
    };
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .library(concat!("half_car ", env!("CARGO_PKG_VERSION")))
        .compression(Some(mcap::Compression::Zstd))
        // The crate takes the level as u32 and hands it to zstd as i32 (`as i32`): a negative
        // (fast) level goes through this cast unchanged.
        .compression_level(opts.zstd_level as u32)
        // Compress on this (low-priority) thread: the crate's default starts a zstd worker per
        // core, and their bursts at each chunk flush took both cores from the plant loop.
        .compression_threads(0)
        .chunk_size(Some(opts.chunk_size))
        // Build each chunk in memory and write it whole once finished. Written in place, a chunk
        // starts with a length placeholder (2^64-1) filled in at its end, so a killed recorder
        // left a final record no reader can skip; now a cut file ends after its last whole
        // chunk (or inside one whose length is right).
        .disable_seeking(true)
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
    Ok(Part { path: path.to_path_buf(), writer: w, channel_ids: ids, counts: vec![0; topics.len()], first: u64::MAX, last: 0, own_first: u64::MAX })
}

fn io_error(path: &Path, e: mcap::McapError) -> String {
    format!("cannot write recording {}: {e}", path.display())
}

/// How long the writer sleeps when nothing is queued and no flush is due, at most: a paced
/// loop never wakes it (it writes what came each period); one as fast as possible does once
/// enough is queued (`queue`).
const POLL: Duration = Duration::from_millis(20);

/// Tells the callers when the writer thread ends, however it ends (a panic too): nobody waits
/// for room any more.
struct GoneOnDrop<'a>(&'a Queue);

impl Drop for GoneOnDrop<'_> {
    fn drop(&mut self) {
        self.0.writer_gone();
    }
}

/// The writer thread. Returns the message count per topic.
pub(super) fn writer_thread(
    opts: &RecorderOptions,
    file: Result<File, String>,
    topics: &[Topic],
    schemas: &[String],
    queue: &Queue,
    shared: &Arc<Shared>,
) -> Vec<u64> {
    let _gone = GoneOnDrop(queue);
    let mut niced = false;
    let mut counts = vec![0u64; topics.len()];
    let mut part_index = 0;
    let first_path = opts.split.part_path(&opts.path, 0);
    let mut opened = match file.and_then(|f| open(opts, &first_path, f, topics, schemas, shared)) {
        Ok(p) => Some(p),
        Err(e) => {
            shared.fail(e);
            None
        }
    };
    let mut repeated = Repeated::default();
    let mut next_flush = Instant::now() + opts.flush_period;
    let mut dirty = false;
    let mut taken = Vec::new();
    loop {
        let wait = next_flush.saturating_duration_since(Instant::now()).min(POLL);
        let took = queue.take(&mut taken, wait);
        if took.paced && !niced {
            // A paced loop records: below it and DDS, nice 10 for this thread (Linux per-thread
            // nice); the queue absorbs the delay, a loop waiting for a CPU would not. Not
            // before: a lossless caller waits for this thread, and at nice 10 on a busy machine
            // it waited for the other processes as well (one way: an unprivileged thread
            // cannot come back to nice 0).
            // SAFETY: setpriority on this thread's own id; a failure leaves the priority as is.
            unsafe { libc::setpriority(libc::PRIO_PROCESS, libc::gettid() as libc::id_t, 10) };
            niced = true;
        }
        for batch in &taken {
            let mut written = 0;
            for (m, data) in batch.iter() {
                // Once the file failed, stop writing (the sink discards whatever the writer still has).
                if shared.failed() {
                    opened = None;
                }
                let bytes = shared.part_bytes.load(Ordering::Relaxed);
                if opened.as_ref().is_some_and(|p| opts.split.ends_before(p.own_first, m.log_time, bytes)) {
                    part_index += 1;
                    let next = opts.split.part_path(&opts.path, part_index);
                    opened = next_part(opened.take(), &next, &repeated, opts, topics, schemas, shared);
                    dirty = false;
                }
                let Some(p) = opened.as_mut() else {
                    shared.dropped_failed.fetch_add(1, Ordering::Relaxed);
                    continue;
                };
                let header = mcap::records::MessageHeader {
                    channel_id: 0, // the part's own id: `Part::write`
                    sequence: counts[m.channel] as u32,
                    log_time: m.log_time,
                    publish_time: m.publish_time,
                };
                match p.write(m.channel, header, data) {
                    Ok(()) => {
                        counts[m.channel] += 1;
                        p.own_first = p.own_first.min(m.log_time);
                        written += 1;
                        if opts.split.is_on() && topics[m.channel].repeat_in_parts {
                            repeated.keep(m.channel, &header, data);
                        }
                    }
                    Err(e) => {
                        shared.fail(e);
                        shared.dropped_failed.fetch_add(1, Ordering::Relaxed);
                    }
                }
            }
            dirty |= written > 0;
            shared.written.fetch_add(written, Ordering::Relaxed);
        }
        if Instant::now() >= next_flush {
            if let (Some(p), true) = (opened.as_mut(), dirty) {
                // Finishing the chunk makes everything so far readable after a crash.
                match p.writer.flush() {
                    Ok(()) if !shared.failed() => {
                        shared.flushes.fetch_add(1, Ordering::Relaxed);
                    }
                    Ok(()) => {}
                    Err(e) => shared.fail(io_error(&p.path, e)),
                }
                dirty = false;
            }
            next_flush = Instant::now() + opts.flush_period;
        }
        if took.closed {
            break;
        }
    }
    if shared.failed() {
        opened = None;
    }
    if let Some(p) = opened {
        finish_part(p, topics, shared);
    }
    counts
}

/// Finish the part `done` and begin the one at `next` with the `repeated` messages; `None`
/// (the error state) if `next` cannot be created (it exists: never overwritten).
fn next_part(
    done: Option<Part>,
    next: &Path,
    repeated: &Repeated,
    opts: &RecorderOptions,
    topics: &[Topic],
    schemas: &[String],
    shared: &Arc<Shared>,
) -> Option<Part> {
    if let Some(p) = done {
        finish_part(p, topics, shared);
        // Its chunk index (about 200 bytes a chunk) is free now: ask for it to go back to the
        // OS before the next part's allocations land among the freed pages.
        crate::heap::request();
    }
    let file = match create_file(next) {
        Ok(f) => Ok(f),
        Err(CreateError::Exists) => Err(format!(
            "cannot begin the next part of the recording: {} exists already (a recording is never overwritten)",
            next.display()
        )),
        Err(CreateError::Other(e)) => Err(e),
    };
    let part = file.and_then(|f| open(opts, next, f, topics, schemas, shared)).and_then(|mut p| {
        for (channel, header, data) in &repeated.messages {
            p.write(*channel, *header, data)?;
        }
        Ok(p)
    });
    match part {
        Ok(p) => Some(p),
        Err(e) => {
            shared.fail(e);
            None
        }
    }
}

/// Write the part's rosbag2 metadata and summary, and sync the file.
fn finish_part(mut p: Part, topics: &[Topic], shared: &Shared) {
    if let Err(e) = close(&mut p, topics) {
        shared.fail(e);
    }
    match p.writer.into_inner().into_inner() {
        Ok(sink) if !sink.failed => {
            if let Err(e) = sink.file.sync_all() {
                shared.fail(format!("cannot sync recording {}: {e}", p.path.display()));
            }
        }
        Ok(_) => {}
        Err(e) => shared.fail(format!("cannot write recording {}: {}", p.path.display(), e.error())),
    }
}

fn close(p: &mut Part, topics: &[Topic]) -> Result<(), String> {
    let file_name = p
        .path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let stats: Vec<metadata::TopicStats> = topics
        .iter()
        .zip(&p.counts)
        .map(|(t, &count)| metadata::TopicStats {
            name: &t.name,
            type_name: t.type_name,
            qos: t.qos,
            count,
        })
        .collect();
    let start = if p.first == u64::MAX { 0 } else { p.first };
    let yaml = metadata::serialized_metadata(&file_name, start, p.last.max(start), &stats);
    let meta = mcap::records::Metadata {
        name: "rosbag2".into(),
        metadata: BTreeMap::from([("serialized_metadata".to_string(), yaml)]),
    };
    p.writer.write_metadata(&meta).map_err(|e| io_error(&p.path, e))?;
    p.writer.finish().map_err(|e| io_error(&p.path, e))?;
    Ok(())
}
