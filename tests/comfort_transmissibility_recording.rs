//! `half_car transmissibility --recording`: the transmissibility of a recording made by the
//! record path (`record-demo`, the node's own loop and recorder) of the original variant equals
//! that of the batch run of the same seed (same road, same states: |H1|, phase and coherence
//! within 1e-9 relative), and a recording without the per-step road_input channel is refused
//! with a reason naming it.

use half_car::interface::types;
use half_car::recorder::{self, Qos, Recorder, RecorderOptions, Topic};
use std::process::Command;

fn half_car(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_half_car")).args(args).output().unwrap()
}

fn json(args: &[&str]) -> serde_json::Value {
    let out = half_car(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn array(v: &serde_json::Value) -> Vec<f64> {
    v.as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect()
}

#[test]
fn a_recording_gives_the_batch_runs_transmissibility() {
    let dir = std::env::temp_dir().join(format!("half_car_tr_rec_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let rec = dir.join("run.mcap");
    let out = half_car(&["record-demo", "--variant", "original", "--seed", "4", "--duration", "40", "--out", rec.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let batch = json(&["transmissibility", "--variant", "original", "--seed", "4", "--duration", "40", "--warmup", "0", "--json"]);
    let from_rec = json(&["transmissibility", "--recording", rec.to_str().unwrap(), "--warmup", "0", "--duration", "40", "--json"]);
    assert_eq!(from_rec["source"], "recording");
    assert_eq!(from_rec["segments"], batch["segments"]);
    assert_eq!(from_rec["nperseg"], batch["nperseg"]);
    assert_eq!(array(&from_rec["f_hz"]), array(&batch["f_hz"]));
    for name in half_car::metrics::Indicators::NAMES {
        for field in ["h1_mag", "h1_phase", "coherence", "closed_mag"] {
            let (a, b) = (array(&from_rec["outputs"][name][field]), array(&batch["outputs"][name][field]));
            assert_eq!(a.len(), b.len());
            for (x, y) in a.iter().zip(&b) {
                assert!((x - y).abs() <= 1e-9 * y.abs().max(1e-12), "{name}.{field}: recording {x} vs batch {y}");
            }
        }
    }

    // The same recording without its road_input channel: States and parameter events only.
    let full = recorder::read(&rec).unwrap();
    let bare = dir.join("no_road_input.mcap");
    let topics = vec![Topic::new("/state", types::STATE, Qos::DEFAULT), Topic::new("/parameter_events", types::PARAMETER_EVENT, Qos::DEFAULT)];
    let r = Recorder::start(RecorderOptions { wait_when_full: true, ..RecorderOptions::new(&bare) }, topics).unwrap();
    let (state, events) = (r.channel("/state").unwrap(), r.channel("/parameter_events").unwrap());
    for e in &full.parameter_events {
        assert!(r.record_msg(events, e.log_time, e.publish_time, &e.msg));
    }
    for s in &full.states {
        assert!(r.record_msg(state, s.log_time, s.publish_time, &s.msg));
    }
    r.finish();
    let out = half_car(&["transmissibility", "--recording", bare.to_str().unwrap(), "--json"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("no road_input messages") && err.contains("no_road_input.mcap"), "{err}");
    // And --variant is not taken with a recording (its own parameters are used).
    let out = half_car(&["transmissibility", "--recording", rec.to_str().unwrap(), "--variant", "ides"]);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("recording's own parameters"));
    std::fs::remove_dir_all(&dir).ok();
}
