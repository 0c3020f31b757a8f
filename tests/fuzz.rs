//! Mutation fuzzing of every reader of outside input: the road CSV, the YAML parameter file,
//! the MCAP recording (bit flips, cuts, garbage lengths, absurd chunk headers, CRC-valid
//! garbage inside chunks) and the CDR decoder of the plant's messages. Valid inputs made here
//! are mutated by a seeded generator (ChaCha8: case `i` of a target is always the same input).
//! Each case must return (no panic, no abort) within 1 s (slower counts as a hang), and the
//! readers' own promises are checked where they are sharp (a single flipped bit is never read
//! as a complete recording; a cut recording reads as cut, a prefix of the original).
//!
//! `FUZZ_CASES` cases per target (default 500: a few seconds in all with `--release`). The long
//! run, figures printed per target:
//! `FUZZ_CASES=10000 cargo test --release --test fuzz -- --nocapture --test-threads 1`.
//! A failing case is written to `target/fuzz-failures/` and named in the panic; each one found
//! becomes a named regression test below.

use half_car::config::table::{self, ParamValue};
use half_car::config::{yaml, PlantSettings};
use half_car::interface::{cdr, parameters, ActuatorForce, Metrics, RoadProfile, State};
use half_car::io::road_csv;
use half_car::recorder::reader::{read_bytes, read_bytes_with, ReadOptions};
use half_car::recorder::{Recording, StopKind};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use ros2_interfaces_jazzy_serde::rcl_interfaces::msg::ParameterEvent;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{mpsc, Arc, OnceLock};
use std::time::{Duration, Instant};

fn cases() -> u64 {
    std::env::var("FUZZ_CASES").ok().and_then(|v| v.parse().ok()).unwrap_or(500)
}

/// A case slower than this is a hang; one still running after `GIVE_UP` ends the test.
const HANG: Duration = Duration::from_secs(1);
const GIVE_UP: Duration = Duration::from_secs(20);

fn save(name: &str, i: u64, bytes: &[u8]) -> String {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("../fuzz-failures");
    let _ = std::fs::create_dir_all(&dir);
    let p = dir.join(format!("{name}-{i}.bin"));
    let _ = std::fs::write(&p, bytes);
    p.display().to_string()
}

/// Run `cases()` cases of `target` on inputs from `make(case rng)`, on a worker thread watched
/// for hangs; print the figures; fail on any panic, hang or broken promise.
fn fuzz(name: &'static str, make: fn(&mut ChaCha8Rng) -> Vec<u8>, target: fn(&[u8])) {
    let n = cases();
    let tag = name.bytes().fold(0xcbf2_9ce4_8422_2325u64, |h, c| (h ^ u64::from(c)).wrapping_mul(0x100_0000_01b3));
    let seed = move |i: u64| ChaCha8Rng::seed_from_u64(tag ^ i.wrapping_mul(0x9e37_79b9_7f4a_7c15));
    let current = Arc::new(AtomicU64::new(u64::MAX));
    let started = Arc::new(OnceLock::<Instant>::new());
    let (tx, rx) = mpsc::channel();
    let (cur, st) = (current.clone(), started.clone());
    let worker = std::thread::spawn(move || {
        let _ = st.set(Instant::now());
        let mut failures = Vec::new();
        let mut slowest = (Duration::ZERO, 0);
        for i in 0..n {
            let input = make(&mut seed(i));
            cur.store(i, Ordering::Relaxed);
            let t = Instant::now();
            let r = catch_unwind(AssertUnwindSafe(|| target(&input)));
            let dt = t.elapsed();
            if dt > slowest.0 {
                slowest = (dt, i);
            }
            if let Err(e) = r {
                let why = e.downcast_ref::<String>().cloned().or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string())).unwrap_or_default();
                failures.push(format!("case {i} panicked ({why}): {}", save(name, i, &input)));
            } else if dt > HANG {
                failures.push(format!("case {i} took {dt:?} (a hang): {}", save(name, i, &input)));
            }
        }
        let _ = tx.send((failures, slowest));
    });
    let t0 = Instant::now();
    let mut last = (u64::MAX, Instant::now());
    let (failures, slowest) = loop {
        match rx.recv_timeout(Duration::from_millis(200)) {
            Ok(r) => break r,
            Err(mpsc::RecvTimeoutError::Timeout) => {
                let i = current.load(Ordering::Relaxed);
                if i != last.0 {
                    last = (i, Instant::now());
                } else if last.1.elapsed() > GIVE_UP {
                    let input = make(&mut seed(i));
                    panic!("{name}: case {i} still running after {GIVE_UP:?} (a hang): {}", save(name, i, &input));
                }
            }
            Err(mpsc::RecvTimeoutError::Disconnected) => panic!("{name}: the fuzz worker died"),
        }
    };
    worker.join().unwrap();
    let secs = t0.elapsed().as_secs_f64();
    let hangs = failures.iter().filter(|f| f.contains("a hang")).count();
    println!(
        "fuzz {name}: {n} cases in {secs:.2} s = {:.0} cases/s; {} crashes/broken promises, {hangs} hangs (> {HANG:?}); slowest case {} took {:.1} ms",
        n as f64 / secs,
        failures.len() - hangs,
        slowest.1,
        slowest.0.as_secs_f64() * 1e3
    );
    assert!(failures.is_empty(), "{name}:\n{}", failures.join("\n"));
}

/// Interesting integers for length and size fields.
fn interesting(rng: &mut ChaCha8Rng, near: u64) -> u64 {
    match rng.gen_range(0..10) {
        0 => 0,
        1 => u64::MAX,
        2 => 1 << 63,
        3 => 100_000_000,
        4 => 0x2020_2020_2020_2078,
        5 => u64::from(u32::MAX),
        6 => near.wrapping_add(rng.gen_range(1..64)),
        7 => near.saturating_sub(rng.gen_range(1..64)),
        8 => rng.gen_range(0..1 << 20),
        _ => rng.gen(),
    }
}

/// 1 to 4 byte-level mutations: bit flips, byte sets, 8-byte integers, cuts, deletions,
/// duplications, and tokens inserted (for the text formats).
fn mutate(input: &[u8], tokens: &[&str], rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut b = input.to_vec();
    for _ in 0..rng.gen_range(1..=4) {
        if b.is_empty() {
            b.push(rng.gen());
        }
        let at = rng.gen_range(0..b.len());
        match rng.gen_range(0..9) {
            0 | 1 => b[at] ^= 1 << rng.gen_range(0..8),
            2 => b[at] = [0, 0xff, 0x7f, 0x80, b'\n', b','][rng.gen_range(0..6)],
            3 if b.len() >= 8 => {
                let at = rng.gen_range(0..=b.len() - 8);
                let v = interesting(rng, b.len() as u64);
                b[at..at + 8].copy_from_slice(&v.to_le_bytes());
            }
            4 => b.truncate(at),
            5 => {
                let end = (at + rng.gen_range(1..64)).min(b.len());
                b.drain(at..end);
            }
            6 => {
                let end = (at + rng.gen_range(1..256)).min(b.len());
                let piece = b[at..end].to_vec();
                let to = rng.gen_range(0..=b.len());
                b.splice(to..to, piece);
            }
            _ if !tokens.is_empty() => {
                let t = tokens[rng.gen_range(0..tokens.len())];
                b.splice(at..at, t.bytes());
            }
            _ => b[at] = rng.gen(),
        }
    }
    b
}

// ---- road CSV ----

fn csv_seed() -> &'static [String] {
    static S: OnceLock<Vec<String>> = OnceLock::new();
    S.get_or_init(|| {
        let t: Vec<f64> = (0..50).map(|i| i as f64 * 0.01).collect();
        let z: Vec<f64> = t.iter().map(|t| 0.01 * (6.0 * t).sin()).collect();
        let with_rear = road_csv::write_road_csv(&half_car::road::RoadSamples { t: t.clone(), zf: z.clone(), zr: Some(z.clone()) });
        let front_only = road_csv::write_road_csv(&half_car::road::RoadSamples { t, zf: z, zr: None });
        vec![with_rear, front_only, "# comment\nzf, t, other\n0.0, 0, x\n0.1, 0.5, y\n".into()]
    })
}

fn make_csv(rng: &mut ChaCha8Rng) -> Vec<u8> {
    let s = &csv_seed()[rng.gen_range(0..csv_seed().len())];
    mutate(s.as_bytes(), &["nan", "inf", "-inf", "1e309", "-0", ",", "\n", "#", "t", "zf", "zr", "1e-320", " ", "\r\n"], rng)
}

fn check_csv(b: &[u8]) {
    if let Ok(r) = road_csv::parse_road_csv(&String::from_utf8_lossy(b)) {
        // What it accepts is a usable road: finite values, strictly increasing times.
        assert_eq!(r.t.len(), r.zf.len());
        assert!(r.zr.as_ref().map_or(true, |v| v.len() == r.t.len()));
        assert!(r.t.iter().chain(&r.zf).chain(r.zr.iter().flatten()).all(|v| v.is_finite()));
        assert!(r.t.windows(2).all(|w| w[0] < w[1]), "times not increasing");
    }
}

#[test]
fn fuzz_road_csv() {
    fuzz("road_csv", make_csv, check_csv);
}

// ---- YAML parameter files ----

fn yaml_seed() -> &'static [String] {
    static S: OnceLock<Vec<String>> = OnceLock::new();
    S.get_or_init(|| {
        let s = PlantSettings::default();
        let all: Vec<(String, ParamValue)> = table::PARAMS.iter().map(|d| (d.name.to_string(), (d.get)(&s))).collect();
        vec![
            yaml::write_params_file("half_car", &all, "written by the fuzz test"),
            "/**:\n  ros__parameters:\n    absorber: ines\n    front:\n      b: 150.0\n      k: 18000\n/car1/half_car:\n  ros__parameters:\n    road: {source: file, file: 'x.csv'}\n".into(),
        ]
    })
}

fn make_yaml(rng: &mut ChaCha8Rng) -> Vec<u8> {
    let s = &yaml_seed()[rng.gen_range(0..yaml_seed().len())];
    mutate(s.as_bytes(), &["&a ", "*a", "!!binary ", "{", "}", "[", "]", "- ", ": ", "\t", "\n  ", "'", "\"", "~", "? ", "1e400", "0x1F", ".nan", "<<: *a", "---\n", "%YAML 1.2\n"], rng)
}

fn check_yaml(b: &[u8]) {
    let text = String::from_utf8_lossy(b);
    for fqn in ["/half_car", "/car1/half_car"] {
        let _ = yaml::parse_params_file(&text, fqn, |_| true);
        let _ = yaml::parse_params_file(&text, fqn, |n| n.len() % 2 == 0);
    }
}

#[test]
fn fuzz_yaml_params_file() {
    fuzz("yaml_params", make_yaml, check_yaml);
}

// ---- CDR of the plant's messages ----

fn cdr_seed() -> &'static [Vec<u8>] {
    static S: OnceLock<Vec<Vec<u8>>> = OnceLock::new();
    S.get_or_init(|| {
        let mut st = State { absorber: "ides".into(), body_z: 0.01, substeps: 2, ..State::default() };
        st.header.frame_id = "base_link".into();
        let me = Metrics { absorber: "ines".into(), body_vertical_accel: 0.3, rms_window: 5.0, ..Metrics::default() };
        let ro = RoadProfile { front: 0.01, rear: -0.02, has_rear: true, ..RoadProfile::default() };
        let af = ActuatorForce { front: 10.0, rear: -5.0, ..ActuatorForce::default() };
        let s = PlantSettings::default();
        let ev = parameters::event("/half_car", half_car::interface::stamp(1.5), parameters::all(&s), Vec::new());
        // Round trips first: decode(encode(m)) == m.
        assert_eq!(cdr::decode::<State>(&cdr::encode(&st).unwrap()).unwrap(), st);
        assert_eq!(cdr::decode::<Metrics>(&cdr::encode(&me).unwrap()).unwrap(), me);
        assert_eq!(cdr::decode::<RoadProfile>(&cdr::encode(&ro).unwrap()).unwrap(), ro);
        assert_eq!(cdr::decode::<ActuatorForce>(&cdr::encode(&af).unwrap()).unwrap(), af);
        assert_eq!(cdr::decode::<ParameterEvent>(&cdr::encode(&ev).unwrap()).unwrap(), ev);
        vec![cdr::encode(&st).unwrap(), cdr::encode(&me).unwrap(), cdr::encode(&ro).unwrap(), cdr::encode(&af).unwrap(), cdr::encode(&ev).unwrap()]
    })
}

fn make_cdr(rng: &mut ChaCha8Rng) -> Vec<u8> {
    let s = &cdr_seed()[rng.gen_range(0..cdr_seed().len())];
    mutate(s, &[], rng)
}

fn check_cdr(b: &[u8]) {
    let _ = cdr::decode::<State>(b);
    let _ = cdr::decode::<Metrics>(b);
    let _ = cdr::decode::<RoadProfile>(b);
    let _ = cdr::decode::<ActuatorForce>(b);
    let _ = cdr::decode::<ParameterEvent>(b);
}

#[test]
fn fuzz_cdr_decoder() {
    fuzz("cdr", make_cdr, check_cdr);
}

// ---- MCAP recordings ----

/// A small valid recording (0.4 s of every step in 8 KiB chunks, with a parameter change),
/// made by the command line, and what it reads as.
fn mcap_seed() -> &'static (Vec<u8>, Recording) {
    static S: OnceLock<(Vec<u8>, Recording)> = OnceLock::new();
    S.get_or_init(|| {
        let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fuzz_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("seed.mcap");
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_half_car"))
            .args(["record-demo", "--out", p.to_str().unwrap(), "--duration", "0.4", "--chunk-size", "8192", "--set", "0.2:front.b=150.0"])
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        let b = std::fs::read(&p).unwrap();
        let r = read_bytes(&b).unwrap();
        assert!(r.complete && r.states.len() == 400 && r.parameter_events.len() == 2);
        (b, r)
    })
}

/// Top-level records (offset, opcode), walked on the valid seed.
fn seed_records() -> &'static [(usize, u8)] {
    static S: OnceLock<Vec<(usize, u8)>> = OnceLock::new();
    S.get_or_init(|| {
        let b = &mcap_seed().0;
        let mut out = Vec::new();
        let mut i = 8;
        while i + 9 <= b.len() && b[i] != 0x02 {
            out.push((i, b[i]));
            i += 9 + u64::from_le_bytes(b[i + 1..i + 9].try_into().unwrap()) as usize;
        }
        out
    })
}

/// The states read must be the first ones of the valid file, intact.
fn assert_prefix(r: &Recording) {
    let full = &mcap_seed().1;
    assert!(r.states.len() <= full.states.len());
    for (a, b) in r.states.iter().zip(&full.states) {
        assert_eq!(a.msg, b.msg, "a state read differs from the file's");
    }
}

fn make_mcap_mutated(rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut b = mutate(&mcap_seed().0, &[], rng);
    // Half the cases read without CRC checks (the salvage path reaches more of the parser).
    b.push(rng.gen_range(0..2));
    b
}

fn check_mcap_mutated(b: &[u8]) {
    let (data, verify) = b.split_at(b.len() - 1);
    let _ = read_bytes_with(data, &mut ReadOptions { verify_crc: verify[0] == 1, ..Default::default() });
}

#[test]
fn fuzz_mcap_mutations() {
    fuzz("mcap_mutations", make_mcap_mutated, check_mcap_mutated);
}

fn make_mcap_flip(rng: &mut ChaCha8Rng) -> Vec<u8> {
    let mut b = mcap_seed().0.clone();
    let at = rng.gen_range(0..b.len());
    b[at] ^= 1 << rng.gen_range(0..8);
    b
}

fn check_mcap_flip(b: &[u8]) {
    // One flipped bit anywhere is caught (by a CRC, the magic, or the structure) and reported
    // as damage (the file still ends in its magic: it was finished), never as a cut.
    if let Ok(r) = read_bytes(b) {
        assert!(!r.complete, "a flipped bit read as a complete recording");
        assert_eq!(r.stopped_at.as_ref().map(|s| s.kind), Some(StopKind::Damaged), "{:?}", r.stopped_at);
        assert_prefix(&r);
    }
}

#[test]
fn fuzz_mcap_single_bit_flips() {
    fuzz("mcap_bit_flips", make_mcap_flip, check_mcap_flip);
}

fn make_mcap_cut(rng: &mut ChaCha8Rng) -> Vec<u8> {
    let b = &mcap_seed().0;
    b[..rng.gen_range(0..b.len())].to_vec()
}

fn check_mcap_cut(b: &[u8]) {
    match read_bytes(b) {
        Err(_) => assert!(b.len() < 8, "a cut file of {} bytes refused", b.len()),
        Ok(r) => {
            assert!(!r.complete);
            // Cut before the footer: a cut; in the footer or its magic: a cut too.
            assert_eq!(r.stopped_at.as_ref().map(|s| s.kind), Some(StopKind::Cut), "{:?}", r.stopped_at);
            assert_prefix(&r);
        }
    }
}

#[test]
fn fuzz_mcap_cuts() {
    fuzz("mcap_cuts", make_mcap_cut, check_mcap_cut);
}

fn make_mcap_fields(rng: &mut ChaCha8Rng) -> Vec<u8> {
    // A record's length, or a chunk header's sizes, CRC or compression name, set to an
    // absurd or nearby value.
    let mut b = mcap_seed().0.clone();
    for _ in 0..rng.gen_range(1..=2) {
        let (at, op) = seed_records()[rng.gen_range(0..seed_records().len())];
        let field = if op == 0x06 { [1, 9 + 16, 9 + 24, 9 + 28, 9 + 36][rng.gen_range(0..5)] } else { 1 };
        let v = interesting(rng, 0);
        let w = if field == 9 + 24 || field == 9 + 28 { 4 } else { 8 };
        b[at + field..at + field + w].copy_from_slice(&v.to_le_bytes()[..w]);
    }
    b.push(rng.gen_range(0..2));
    b
}

#[test]
fn fuzz_mcap_record_and_chunk_fields() {
    fuzz("mcap_fields", make_mcap_fields, check_mcap_mutated);
}

fn make_mcap_inner(rng: &mut ChaCha8Rng) -> Vec<u8> {
    // Garbage inside a chunk, recompressed and with a matching CRC: it reaches the records'
    // parser and the CDR decoder with every check passed.
    let b = &mcap_seed().0;
    let chunks: Vec<usize> = seed_records().iter().filter(|r| r.1 == 0x06).map(|r| r.0).collect();
    let at = chunks[rng.gen_range(0..chunks.len())];
    let len = u64::from_le_bytes(b[at + 1..at + 9].try_into().unwrap()) as usize;
    let data = at + 9 + 44; // times, sizes, CRC, the compression name "zstd", compressed size
    assert_eq!(&b[at + 9 + 32..at + 9 + 36], b"zstd");
    let raw = zstd::decode_all(&b[data..at + 9 + len]).unwrap();
    let mut bad = mutate(&raw, &[], rng);
    if bad == raw {
        // Mutations can cancel out (the same bit flipped twice): make one that sticks.
        bad[0] ^= 0x80;
    }
    let packed = zstd::encode_all(&bad[..], 1).unwrap();
    let mut out = b[..at].to_vec();
    let body_len = 44 + packed.len();
    out.push(0x06);
    out.extend_from_slice(&(body_len as u64).to_le_bytes());
    out.extend_from_slice(&b[at + 9..at + 9 + 16]);
    out.extend_from_slice(&(bad.len() as u64).to_le_bytes());
    out.extend_from_slice(&crc32fast::hash(&bad).to_le_bytes());
    out.extend_from_slice(&4u32.to_le_bytes());
    out.extend_from_slice(b"zstd");
    out.extend_from_slice(&(packed.len() as u64).to_le_bytes());
    out.extend_from_slice(&packed);
    out.extend_from_slice(&b[at + 9 + len..]);
    out
}

fn check_mcap_inner(b: &[u8]) {
    // The data section CRC no longer matches: the read must stop there, or earlier.
    let r = read_bytes(b).expect("still an MCAP file");
    assert!(!r.complete);
    let r = read_bytes_with(b, &mut ReadOptions { verify_crc: false, ..Default::default() }).unwrap();
    let _ = r.problem();
}

#[test]
fn fuzz_mcap_garbage_inside_valid_chunks() {
    fuzz("mcap_inner", make_mcap_inner, check_mcap_inner);
}
