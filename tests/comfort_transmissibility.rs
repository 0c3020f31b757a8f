//! Transmissibility of the original (linear) variant from a 100 s random-road run, leakage-
//! corrected Welch H1 (`frequency_response::transmissibility::estimate`), against the closed-form
//! transfer function of the same configuration (model section 6.1, rear path delayed by
//! (lf + lr)/v): within 3 % in magnitude between 1 and 10 Hz where the coherence exceeds 0.95,
//! all six outputs.

use half_car::frequency_response::transmissibility::{closed_form, estimate, segment_length};
use half_car::metrics::Indicators;
use half_car::physics::{AbsorberKind, HalfCarParams};
use half_car::road::RoadSpec;
use half_car::sim::RunSpec;

/// Coherence above which a bin is compared (the ordinary Welch coherence, Hann, 75 % overlap).
/// The run is noise-free: coherence below 1 is leakage (the body modes' group delay, up to
/// 0.84 s, and the rear path's 0.19 s against 8.2 s segments; deepest at the notches where the
/// front and rear paths cancel). Plain H1 is low there by about (1 - g^2)/2 plus a random part:
/// 8 % at coherence 0.95 before the correction (docs/comfort.md).
const COH: f64 = 0.95;

fn run(speed: f64, seed: u64) -> (RunSpec, Vec<f64>, Vec<Indicators>) {
    let spec = RunSpec { params: HalfCarParams::defaults(AbsorberKind::Original), speed, road: RoadSpec::study_default(), seed, dt: 1e-3 };
    let mut sim = spec.build();
    let (mut road, mut out) = (Vec::new(), Vec::new());
    for _ in 0..100_000 {
        let s = sim.step().unwrap();
        road.push(s.inputs.road[0]);
        out.push(s.indicators);
    }
    (spec, road, out)
}

#[test]
fn random_road_h1_matches_the_closed_form_for_the_original_variant() {
    for (speed, seed) in [(15.0, 1), (35.0, 2)] {
        let (spec, road, out) = run(speed, seed);
        let delay = spec.params.vehicle.wheelbase() / spec.speed;
        let nperseg = segment_length(&spec.params, spec.speed, 1000.0);
        let est = estimate(&road, &out, 1000.0, nperseg).unwrap();
        for (j, t) in est.iter().enumerate() {
            let (mut checked, mut worst, mut worst99) = (0, 0.0f64, 0.0f64);
            for (k, &f) in t.freqs.iter().enumerate().filter(|(_, f)| **f >= 1.0 && **f <= 10.0) {
                if t.coherence[k] <= COH {
                    continue;
                }
                let (re, im) = closed_form(&spec.params, f, delay)[j];
                let want = re.hypot(im);
                let err = (t.h1[k].norm() / want - 1.0).abs();
                worst = worst.max(err);
                if t.coherence[k] > 0.99 {
                    worst99 = worst99.max(err);
                }
                assert!(err < 0.03, "{speed} m/s, {} at {f:.3} Hz: |H1| {} vs closed form {want} (coherence {})", Indicators::NAMES[j], t.h1[k].norm(), t.coherence[k]);
                checked += 1;
            }
            // Enough of the 74 bins in 1-10 Hz must be coherent, else the test checks little.
            assert!(checked >= 45, "{speed} m/s, {}: only {checked} coherent bins in 1-10 Hz", Indicators::NAMES[j]);
            eprintln!("{speed} m/s, nperseg {nperseg}, {}: {checked} bins, worst |H1| error {:.2} % (coherence > 0.95), {:.2} % (> 0.99)", Indicators::NAMES[j], 100.0 * worst, 100.0 * worst99);
        }
    }
}
