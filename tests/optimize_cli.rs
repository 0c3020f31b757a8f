//! `half_car optimize` / `report` as a user drives them: reruns are bit-identical, and the
//! tuned file, re-simulated by `half_car simulate --params`, gives the printed figures.

use std::process::Command;

fn half_car(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_half_car")).args(args).output().expect("run half_car")
}

fn json(args: &[&str]) -> serde_json::Value {
    let out = half_car(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

const SMALL: [&str; 10] = ["--pop", "8", "--gens", "3", "--duration", "3", "--warmup", "1", "--speed", "20"];

#[test]
fn optimize_is_reproducible_and_its_file_resimulates_to_the_printed_values() {
    let dir = std::env::temp_dir().join(format!("half_car_opt_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (ya, yb) = (dir.join("a.yaml"), dir.join("b.yaml"));
    let (ya_s, yb_s) = (ya.display().to_string(), yb.display().to_string());
    let run = |out: &str| {
        let mut args = vec!["optimize", "--variant", "ides", "--seed", "3", "--json", "--out", out];
        args.extend(SMALL);
        let mut j = json(&args);
        j["ga"].as_object_mut().unwrap().remove("wall_s");
        j
    };
    let (a, b) = (run(&ya_s), run(&yb_s));
    assert_eq!(a, b, "same seed, same result");
    let text = |p: &std::path::Path| std::fs::read_to_string(p).unwrap().lines().filter(|l| !l.starts_with('#')).collect::<Vec<_>>().join("\n");
    assert_eq!(text(&ya), text(&yb));

    let sc = &a["optimum"]["scenarios"][0];
    let tuned = json(&["simulate", "--params", &ya_s, "--duration", "3", "--warmup", "1", "--json"]);
    let orig = json(&["simulate", "--params", &ya_s, "--variant", "original", "--duration", "3", "--warmup", "1", "--json"]);
    for k in ["bva", "bpa", "sdf", "sdr", "dtlf", "dtlr"] {
        let key = format!("{k}_rms");
        assert_eq!(tuned[&key], sc["rms"][&key], "{k}");
        assert_eq!(orig[&key], sc["rms_original"][&key], "{k}");
    }
    let l = 0.5 * tuned["bpa_rms"].as_f64().unwrap() / orig["bpa_rms"].as_f64().unwrap()
        + 0.5 * tuned["bva_rms"].as_f64().unwrap() / orig["bva_rms"].as_f64().unwrap();
    let printed = a["optimum"]["objective"].as_f64().unwrap();
    assert!((l / printed - 1.0).abs() < 1e-12, "L {l} vs printed {printed}");
    assert_eq!(tuned["speed"], 20.0);
    assert_eq!(tuned["seed"], 3);
    assert_eq!(sc["feasible"], true);
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn optimize_refuses_bad_bounds_and_report_runs_small() {
    let out = half_car(&["optimize", "--cb-bounds", "1e5,1e9"]);
    assert!(!out.status.success());
    assert!(String::from_utf8_lossy(&out.stderr).contains("cb"));
    let mut args = vec!["report", "--speeds", "20", "--seeds", "2", "--json"];
    args.extend(SMALL.iter().filter(|a| !a.starts_with("--speed") && **a != "20"));
    let j = json(&args);
    let rows = &j["speeds"][0]["rows"];
    for r in ["original", "untuned IDES", "tuned IDES", "tuned INES"] {
        assert!(rows[r]["held_out"]["objective"]["mean"].as_f64().unwrap().is_finite(), "{r}");
    }
    assert_eq!(j["held_out_seeds"], serde_json::json!([2, 3]));
}
