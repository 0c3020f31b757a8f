//! A recording split into parts (`Split`, the node's `record.max_duration_s` and
//! `record.max_bytes`): every part is a whole recording that reads back complete on its own,
//! and the parts together hold every message once, in order.

use half_car::interface::messages::State;
use half_car::recorder::{self, Qos, Recorder, RecorderOptions, Split, Topic};
use std::path::{Path, PathBuf};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("half_car_split_test_{}_{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir.join("run.mcap")
}

fn topics() -> Vec<Topic> {
    vec![
        Topic::new("/half_car/state", recorder::schema::STATE, Qos::DEFAULT),
        Topic::new("/half_car/state_copy", recorder::schema::STATE, Qos::DEFAULT),
    ]
}

/// The parts beside `path`, in order (and nothing else there).
fn parts(path: &Path) -> Vec<PathBuf> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(path.parent().unwrap()).unwrap().map(|e| e.unwrap().path()).collect();
    v.sort();
    v
}

/// Record `n` States on two channels, one every `dt_ns` of log time; `body_z` numbers them,
/// `absorber` pads them to about `pad` bytes (hex digits of a counter: zstd cannot shrink much).
fn record(opts: RecorderOptions, n: u64, dt_ns: u64, pad: usize) -> recorder::RecordingTotals {
    let rec = Recorder::start(opts, topics()).unwrap();
    let (a, b) = (rec.channel("/half_car/state").unwrap(), rec.channel("/half_car/state_copy").unwrap());
    let mut x = 0x9e37_79b9_7f4a_7c15u64;
    for i in 0..n {
        let mut s = State { body_z: i as f64, ..Default::default() };
        while s.absorber.len() < pad {
            x ^= x << 13;
            x ^= x >> 7;
            x ^= x << 17;
            s.absorber.push_str(&format!("{x:016x}"));
        }
        let t = 1_000_000_000 + i * dt_ns;
        // Refused only once the recorder has failed (counted in its status).
        rec.record_msg(if i % 2 == 0 { a } else { b }, t, t, &s);
    }
    rec.finish()
}

/// Every part read alone: complete (summary, CRCs), rosbag2 metadata naming the part and its
/// own count; returns (log time, body_z) of every message, part by part.
fn read_parts(files: &[PathBuf]) -> Vec<Vec<(u64, f64)>> {
    files
        .iter()
        .map(|f| {
            let mut msgs = Vec::new();
            let mut on = |m: recorder::reader::Message| {
                if let recorder::reader::Message::State(s) = m {
                    msgs.push((s.log_time, s.msg.body_z));
                }
            };
            let r = recorder::stream(f, &mut Default::default(), &mut on).unwrap();
            assert!(r.complete && r.crc_checked && r.problem().is_none(), "{}: {:?}", f.display(), r.problem());
            let meta = r.rosbag2_metadata.as_deref().expect("rosbag2 metadata in every part");
            let name = f.file_name().unwrap().to_string_lossy();
            assert!(meta.contains(&*name), "{name}: the metadata names the part:\n{meta}");
            assert!(meta.contains(&format!("message_count: {}", r.message_count())), "{name}: the part's own count:\n{meta}");
            assert_eq!(r.message_count(), msgs.len() as u64);
            msgs
        })
        .collect()
}

#[test]
fn parts_by_duration_hold_every_message_once_and_each_reads_alone() {
    let path = tmp("duration");
    let mut o = RecorderOptions::new(&path);
    o.split = Split { max_duration_ns: 2_000_000_000, max_bytes: 0 };
    // 10 s of log time at 1 kHz: parts [0, 2) s, [2, 4) s, ... exactly.
    let totals = record(o, 10_000, 1_000_000, 0);
    assert_eq!(totals.status.error, None);
    assert_eq!(totals.status.parts, 5);
    let files = parts(&path);
    let names: Vec<String> = files.iter().map(|f| f.file_name().unwrap().to_string_lossy().into_owned()).collect();
    assert_eq!(names, ["run_0000.mcap", "run_0001.mcap", "run_0002.mcap", "run_0003.mcap", "run_0004.mcap"]);
    assert_eq!(totals.status.path, files[4], "the status names the part being written");
    let per_part = read_parts(&files);
    for (k, msgs) in per_part.iter().enumerate() {
        assert_eq!(msgs.len(), 2000, "part {k}");
        let (first, last) = (msgs[0].0, msgs[msgs.len() - 1].0);
        assert_eq!(first, 1_000_000_000 + k as u64 * 2_000_000_000, "part {k} begins on its boundary");
        assert!(last - first < 2_000_000_000, "part {k} spans {} ns", last - first);
    }
    let all: Vec<f64> = per_part.iter().flatten().map(|m| m.1).collect();
    assert_eq!(all, (0..10_000).map(|i| i as f64).collect::<Vec<_>>(), "every message once, in order");
    let sum: u64 = totals.counts.iter().map(|c| c.1).sum();
    assert_eq!((sum, totals.status.written), (10_000, 10_000));
}

#[test]
fn parts_by_size_stay_near_the_limit() {
    let path = tmp("bytes");
    let mut o = RecorderOptions::new(&path);
    let max_bytes = 256 << 10;
    o.split = Split { max_duration_ns: 0, max_bytes };
    o.chunk_size = 16 << 10;
    let totals = record(o, 4000, 1_000_000, 1000);
    assert_eq!(totals.status.error, None);
    let files = parts(&path);
    assert!(files.len() >= 8, "{} parts of ~4 MB", files.len());
    assert_eq!(totals.status.parts, files.len() as u64);
    for f in &files[..files.len() - 1] {
        let size = std::fs::metadata(f).unwrap().len();
        // Reached the limit, and passed it by less than a chunk, the 64 KiB write buffer and the
        // summary.
        assert!(size >= max_bytes && size < max_bytes + (16 << 10) + (64 << 10) + (16 << 10), "{}: {size} bytes", f.display());
    }
    let all: Vec<f64> = read_parts(&files).iter().flatten().map(|m| m.1).collect();
    assert_eq!(all, (0..4000).map(|i| i as f64).collect::<Vec<_>>());
}

#[test]
fn without_a_split_the_file_is_the_path_itself() {
    let path = tmp("none");
    let totals = record(RecorderOptions::new(&path), 100, 1_000_000_000, 0);
    assert_eq!((totals.status.parts, &totals.status.path), (1, &path));
    assert_eq!(parts(&path), [path.clone()]);
    assert_eq!(read_parts(&[path]).concat().len(), 100);
}

#[test]
fn a_part_that_exists_already_is_never_overwritten() {
    let path = tmp("exists");
    let next = path.with_file_name("run_0001.mcap");
    std::fs::write(&next, b"someone else's").unwrap();
    let mut o = RecorderOptions::new(&path);
    o.split = Split { max_duration_ns: 1_000_000_000, max_bytes: 0 };
    let totals = record(o, 30, 100_000_000, 0);
    let err = totals.status.error.expect("the clash is an error");
    assert!(err.contains("run_0001.mcap") && err.contains("exists already"), "{err}");
    assert_eq!(std::fs::read(&next).unwrap(), b"someone else's");
    // The first part is whole; the messages after it are counted as lost, not silently gone.
    assert_eq!(read_parts(&[path.with_file_name("run_0000.mcap")]).concat().len(), 10);
    assert_eq!(totals.status.written, 10);
    assert_eq!(totals.status.dropped_failed, 20);
}
