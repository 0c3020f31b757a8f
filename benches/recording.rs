//! Cost of recording everything at 1 kHz: `State`, `Metrics` and `/clock` at every step, one
//! `/diagnostics` per second and the parameter events, through the real [`Recorder`] (CDR
//! encoding on the caller's thread, zstd chunks on the writer thread).
//! Run: `cargo bench --bench recording`. The plant is simulated beforehand so that only the
//! recording is measured. Two figures:
//! - paced at real time for `PACED_S` wall seconds (the node's case: chunks flushed every
//!   0.5 s): process CPU time / wall time, % of one core (bar <= 5 %);
//! - as fast as possible (sim time, real_time_factor 0): process CPU s per simulated s.

use half_car::config::PlantSettings;
use half_car::recorder::plant::PlantChannels;
use half_car::recorder::{node_topics, Recorder, RecorderOptions};
use half_car::sim::Sample;
use std::time::{Duration, Instant};

const PACED_S: f64 = 10.0;
const FAST_S: f64 = 120.0;

fn cpu(clock: libc::clockid_t) -> f64 {
    let mut ts = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: clock_gettime writes the timespec we pass and nothing else.
    unsafe { libc::clock_gettime(clock, &mut ts) };
    ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9
}

fn samples(settings: &PlantSettings, seconds: f64) -> Vec<Sample> {
    let mut sim = settings.run_spec(None).expect("spec").build();
    let n = (seconds / sim.dt()).round() as usize;
    (0..n).map(|_| sim.step().expect("step")).collect()
}

/// Record `samples`, paced at real time or not; returns (process CPU s, caller-thread CPU s,
/// wall s, bytes, dropped).
fn record(
    settings: &PlantSettings,
    samples: &[Sample],
    paced: bool,
    path: &std::path::Path,
) -> (f64, f64, f64, u64, u64) {
    let mut opts = RecorderOptions::new(path);
    opts.wait_when_full = !paced;
    let (p0, t0, w0) = (
        cpu(libc::CLOCK_PROCESS_CPUTIME_ID),
        cpu(libc::CLOCK_THREAD_CPUTIME_ID),
        Instant::now(),
    );
    let rec = Recorder::start(opts, node_topics()).expect("recorder");
    let mut ch = PlantChannels::new(&rec, settings, "/half_car");
    ch.record_declared(&rec, 0.0, settings, half_car::recorder::now_ns());
    let mut next_diag = 0.0;
    for s in samples {
        if paced {
            if let Some(wait) = Duration::from_secs_f64(s.t).checked_sub(w0.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        ch.record_sample(&rec, s, settings, half_car::recorder::now_ns());
        if s.t >= next_diag {
            ch.record_diagnostics(&rec, s.t, half_car::recorder::now_ns());
            next_diag += 1.0;
        }
    }
    let caller = cpu(libc::CLOCK_THREAD_CPUTIME_ID) - t0;
    let sum = rec.finish();
    assert_eq!(sum.status.error, None);
    let process = cpu(libc::CLOCK_PROCESS_CPUTIME_ID) - p0;
    let bytes = std::fs::metadata(path).map(|m| m.len()).unwrap_or(0);
    (
        process,
        caller,
        w0.elapsed().as_secs_f64(),
        bytes,
        sum.status.dropped_full,
    )
}

fn main() {
    let settings = PlantSettings::default();
    let dir = std::env::temp_dir().join(format!("half_car_rec_bench_{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    println!(
        "recording bench: State + Metrics + /clock at 1 kHz, /diagnostics at 1 Hz, parameter events; zstd level {}",
        half_car::recorder::RecorderOptions::new("x").zstd_level
    );

    let paced = samples(&settings, PACED_S);
    // The pacing alone (a sleep to each 1 ms deadline), which a real-time loop pays anyway.
    let (p0, w0) = (cpu(libc::CLOCK_PROCESS_CPUTIME_ID), Instant::now());
    for s in &paced {
        if let Some(wait) = Duration::from_secs_f64(s.t).checked_sub(w0.elapsed()) {
            std::thread::sleep(wait);
        }
        std::hint::black_box(s);
    }
    let base = (cpu(libc::CLOCK_PROCESS_CPUTIME_ID) - p0) / w0.elapsed().as_secs_f64();
    println!(
        "pacing loop alone (1 kHz sleeps, no recording): {:.2} % of one core",
        100.0 * base
    );
    let (proc_s, caller_s, wall, bytes, dropped) =
        record(&settings, &paced, true, &dir.join("paced.mcap"));
    println!(
        "paced at real time, {PACED_S} s: process CPU {:.3} s over {:.2} s wall = {:.2} % of one core including the pacing, {:.2} % for the recording (bar <= 5 %); caller thread {:.2} %; {:.0} KiB/s on disk; {dropped} dropped",
        proc_s,
        wall,
        100.0 * proc_s / wall,
        100.0 * (proc_s / wall - base),
        100.0 * caller_s / wall,
        bytes as f64 / 1024.0 / PACED_S
    );

    let fast = samples(&settings, FAST_S);
    let (proc_s, caller_s, wall, bytes, dropped) =
        record(&settings, &fast, false, &dir.join("fast.mcap"));
    println!(
        "as fast as possible, {FAST_S} simulated s: {:.2} ms process CPU per simulated s = {:.2} % of a core at real time; caller thread {:.2} ms/s; {:.0} simulated s per wall s; {:.1} MiB, {dropped} dropped",
        1e3 * proc_s / FAST_S,
        100.0 * proc_s / FAST_S,
        1e3 * caller_s / FAST_S,
        FAST_S / wall,
        bytes as f64 / (1 << 20) as f64
    );
    let _ = std::fs::remove_dir_all(&dir);
}
