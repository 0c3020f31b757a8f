//! Plant speed: ns per step of each variant, and simulated seconds per wall second of the
//! batch run `half_car simulate --variant ides --duration 100` on the default road.
//! Run: `cargo bench --bench plant`. Prints the median of several repeats (this machine is
//! shared and noisy: compare figures from one run only).

use half_car::physics::{AbsorberKind, HalfCarParams};
use half_car::road::RoadSpec;
use half_car::sim::{self, RunSpec};
use std::time::Instant;

fn median(mut xs: Vec<f64>) -> f64 {
    xs.sort_by(f64::total_cmp);
    xs[xs.len() / 2]
}

fn spec(kind: AbsorberKind) -> RunSpec {
    RunSpec { params: HalfCarParams::defaults(kind), speed: 15.0, road: RoadSpec::study_default(), seed: 1, dt: 1e-3 }
}

fn main() {
    let repeats = 7;
    println!("plant bench: default ISO road (Gq = 64e-6 m^3), v = 15 m/s, step 1 ms, median of {repeats}");
    println!("{:<10} {:>12} {:>22}", "variant", "ns/step", "simulated s / wall s");
    for kind in AbsorberKind::ALL {
        let steps = 100_000u64;
        let ns: Vec<f64> = (0..repeats)
            .map(|_| {
                let mut s = spec(kind).build();
                let t0 = Instant::now();
                for _ in 0..steps {
                    std::hint::black_box(s.step().expect("step"));
                }
                t0.elapsed().as_nanos() as f64 / steps as f64
            })
            .collect();
        let ns = median(ns);
        println!("{:<10} {:>12.1} {:>22.0}", kind.name(), ns, 1e9 / ns * 1e-3);
    }
    // The batch run exactly as `half_car simulate --variant ides --duration 100 --warmup 10`.
    let walls: Vec<f64> = (0..repeats)
        .map(|_| {
            let t0 = Instant::now();
            let r = sim::run_rms(&mut spec(AbsorberKind::Ides).build(), 100.0, 10.0).expect("run");
            std::hint::black_box(r);
            t0.elapsed().as_secs_f64()
        })
        .collect();
    let wall = median(walls);
    println!("simulate --variant ides --duration 100: {:.1} ms wall, {:.0} simulated s per wall s (bar >= 3000)", wall * 1e3, 100.0 / wall);
}
