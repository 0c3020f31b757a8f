//! Cost of the streaming comfort and road-holding figures per integration step (the live node
//! pushes one sample per step at 1 kHz), and of a Welch transfer estimate of a 100 s run.
//! Run: `cargo bench --bench comfort`. Prints the median of several repeats (shared machine).

use half_car::metrics::comfort::{ComfortAccumulator, ComfortSettings};
use half_car::metrics::ride::RideAccumulator;
use half_car::metrics::road_holding::RoadHoldingAccumulator;
use half_car::metrics::spectrum::Welch;
use half_car::metrics::stream::StreamSettings;
use half_car::metrics::Indicators;
use half_car::physics::VehicleParams;
use std::hint::black_box;
use std::time::Instant;

/// The node's default window: rms_window_s = 5 s at rate_hz = 1 kHz (params/default.yaml).
const LIVE_WINDOW_SAMPLES: usize = 5000;

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn main() {
    let v = VehicleParams::default();
    let dt = 1e-3;
    let n = 1_000_000u64;
    let sample = |k: u64| {
        let t = k as f64 * dt;
        Indicators { bva: (7.0 * t).sin(), bpa: 0.3 * (11.0 * t).cos(), dtlf: 300.0 * (5.0 * t).sin(), dtlr: -200.0 * (3.0 * t).sin(), ..Default::default() }
    };
    // The median over 7 runs of the cost of one push (signal generation included) into an
    // accumulator made fresh for each run.
    let ns_per_push = |push: &mut dyn FnMut(u64), runs: usize| -> f64 {
        median((0..runs)
            .map(|_| {
                let t0 = Instant::now();
                for k in 0..n {
                    push(k);
                }
                t0.elapsed().as_secs_f64() * 1e9 / n as f64
            })
            .collect())
    };
    let mut comfort = ComfortAccumulator::new(v.lf, v.lr, &ComfortSettings::new(dt, 2.0)).unwrap();
    let comfort_ns = ns_per_push(&mut |k| comfort.push(black_box(&sample(k))), 7);
    black_box(comfort.summary());
    let mut road = RoadHoldingAccumulator::new(v.static_wheel_loads(), &StreamSettings::period(dt, 2.0)).unwrap();
    let road_ns = ns_per_push(&mut |k| road.push(black_box(&sample(k))), 7);
    black_box(road.summary());
    // What the live node adds to each step: both, over its sliding window (rms_window_s of
    // the default parameters at 1 kHz).
    let mut live = RideAccumulator::new(&v.ride_geometry(), &StreamSettings::sliding(dt, LIVE_WINDOW_SAMPLES)).unwrap();
    let live_ns = ns_per_push(&mut |k| live.push(black_box(&sample(k))), 7);
    black_box(live.summary());
    let signal_ns = ns_per_push(&mut |k| {
        black_box(sample(k));
    }, 7);
    println!("comfort bench: 1 kHz, median of 7 runs of {n} pushes (signal generation included)");
    println!("signal generation alone       {signal_ns:8.1} ns/step");
    println!("ComfortAccumulator::push      {comfort_ns:8.1} ns/step");
    println!("RoadHoldingAccumulator::push  {road_ns:8.1} ns/step");
    println!("RideAccumulator::push, sliding {LIVE_WINDOW_SAMPLES} samples (the node's per-step cost)  {live_ns:8.1} ns/step");
    let x: Vec<f64> = (0..100_000).map(|k| sample(k).bva).collect();
    let y: Vec<f64> = (0..100_000).map(|k| sample(k).bpa).collect();
    let w = Welch::new(1000.0, 4096).unwrap();
    let welch: Vec<f64> = (0..7)
        .map(|_| {
            let t0 = Instant::now();
            black_box(w.transfer(&x, &y).unwrap());
            t0.elapsed().as_secs_f64() * 1e3
        })
        .collect();
    println!("Welch::transfer, 100 s at 1 kHz, nperseg 4096  {:8.2} ms", median(welch));
}
