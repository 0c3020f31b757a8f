//! The `half_car` batch command line as a user drives it.

use std::process::Command;

fn half_car(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_half_car")).args(args).output().expect("run half_car")
}

fn json(args: &[&str]) -> serde_json::Value {
    let out = half_car(args);
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

#[test]
fn simulate_json_has_the_six_rms_keys_and_settings() {
    let j = json(&["simulate", "--variant", "ides", "--duration", "5", "--warmup", "1", "--json"]);
    for k in ["bva_rms", "bpa_rms", "sdf_rms", "sdr_rms", "dtlf_rms", "dtlr_rms"] {
        let v = j[k].as_f64().unwrap_or_else(|| panic!("{k} missing"));
        assert!(v > 0.0 && v.is_finite(), "{k} = {v}");
    }
    assert_eq!(j["variant"], "ides");
    assert_eq!(j["samples"], 4000);
    assert_eq!(j["seed"], 1);
}

#[test]
fn simulate_reads_the_nodes_params_file_and_flags_override_it() {
    let dir = std::env::temp_dir().join(format!("half_car_cli_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("p.yaml");
    std::fs::write(&p, "half_car:\n  ros__parameters:\n    absorber: ines\n    speed: 20.0\n    front:\n      b: 100.0\n").unwrap();
    let ps = p.to_str().unwrap();
    let j = json(&["simulate", "--params", ps, "--duration", "2", "--warmup", "1", "--json"]);
    assert_eq!(j["variant"], "ines");
    assert_eq!(j["speed"], 20.0);
    assert_eq!(j["params"]["front"]["b"], 100.0);
    let j = json(&["simulate", "--params", ps, "--speed", "5", "--duration", "2", "--warmup", "1", "--json"]);
    assert_eq!(j["speed"], 5.0);
    std::fs::write(&p, "half_car:\n  ros__parameters:\n    front.b: -3.0\n").unwrap();
    let out = half_car(&["simulate", "--params", ps, "--duration", "2", "--warmup", "1"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("front.b") && err.contains("-3"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn malformed_road_csv_is_refused_with_line_and_reason() {
    let dir = std::env::temp_dir().join(format!("half_car_csv_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join("r.csv");
    std::fs::write(&p, "t,zf\n0,0\n0.5,0.01\n0.4,0.02\n").unwrap();
    let out = half_car(&["simulate", "--road", &format!("csv:{}", p.display()), "--duration", "0.4", "--warmup", "0"]);
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("line 4") && err.contains("strictly increase"), "{err}");
    std::fs::write(&p, "t,zf\n0,0\n1,0.01\n").unwrap();
    let out = half_car(&["simulate", "--road", &format!("csv:{}", p.display()), "--duration", "5", "--warmup", "0"]);
    assert!(String::from_utf8_lossy(&out.stderr).contains("longer than the road file"));
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn bad_road_and_window_arguments_say_what_is_allowed() {
    for (args, needle) in [
        (vec!["simulate", "--road", "iso:Z"], "A to H"),
        (vec!["simulate", "--road", "harmonic:0.04"], "AMPLITUDE@FREQUENCY"),
        (vec!["simulate", "--warmup", "200"], "--warmup"),
        (vec!["simulate", "--speed", "0"], "speed"),
    ] {
        let out = half_car(&args);
        assert!(!out.status.success(), "{args:?} accepted");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn compare_is_identical_across_reruns_and_has_every_comparison() {
    let args = ["compare", "--seeds", "3", "--duration", "20", "--warmup", "2", "--json"];
    let a = half_car(&args);
    let b = half_car(&args);
    assert!(a.status.success());
    assert_eq!(a.stdout, b.stdout, "same seeds must give identical output");
    let j: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    for c in ["ides_vs_original", "ides_vs_ines", "ines_vs_original"] {
        for k in ["bva", "bpa", "sdf", "sdr", "dtlf", "dtlr"] {
            assert!(j["percent_change"][c][k]["mean"].as_f64().unwrap().is_finite(), "{c}.{k}");
        }
    }
    // The comparison is on the same roads: IDES vs original from the per-variant RMS of one seed.
    let one = json(&["compare", "--seeds", "1", "--duration", "20", "--warmup", "2", "--json"]);
    let ides = json(&["simulate", "--variant", "ides", "--duration", "20", "--warmup", "2", "--json"]);
    let orig = json(&["simulate", "--variant", "original", "--duration", "20", "--warmup", "2", "--json"]);
    let pct = 100.0 * (ides["bva_rms"].as_f64().unwrap() / orig["bva_rms"].as_f64().unwrap() - 1.0);
    let got = one["percent_change"]["ides_vs_original"]["bva"]["mean"].as_f64().unwrap();
    assert!((pct - got).abs() < 1e-9, "{pct} vs {got}");
}

#[test]
fn every_subcommand_has_help() {
    let out = half_car(&["--help"]);
    let text = String::from_utf8_lossy(&out.stdout).to_string();
    let subs: Vec<String> = text
        .lines()
        .skip_while(|l| !l.starts_with("Commands:"))
        .skip(1)
        .take_while(|l| l.starts_with("  "))
        .filter_map(|l| l.split_whitespace().next().map(str::to_string))
        .filter(|s| s != "help")
        .collect();
    assert!(subs.len() >= 2, "{text}");
    for s in subs {
        let out = half_car(&[&s, "--help"]);
        assert!(out.status.success() && out.stdout.len() > 100, "{s} --help");
    }
}

// `half_car optimize` / `report`: reruns are bit-identical, and the tuned file, re-simulated by
// `half_car simulate --params`, gives the printed figures.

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
