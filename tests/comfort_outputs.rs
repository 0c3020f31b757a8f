//! The ride figures (`metrics::ride::RideSummary::NAMES`) in the outputs that lacked them:
//! `simulate --csv`, `compare --csv`, and `report` (text, `--json`, `--csv`). Each CSV row must
//! equal `simulate --json` of the same run (variant, seed, speed, window), an independent
//! path (one run against the batch of many), figure by figure.

use half_car::metrics::ride::RideSummary;
use half_car::metrics::Indicators;
use std::collections::HashMap;
use std::process::Command;

fn half_car(args: &[&str]) -> String {
    let out = Command::new(env!("CARGO_BIN_EXE_half_car")).args(args).output().unwrap();
    assert!(out.status.success(), "{args:?}: {}", String::from_utf8_lossy(&out.stderr));
    String::from_utf8(out.stdout).unwrap()
}

/// Every key a CSV row must have: the six `<name>_rms` and the ride figures.
fn keys() -> Vec<String> {
    Indicators::NAMES.iter().map(|n| format!("{n}_rms")).chain(RideSummary::NAMES.iter().map(|n| n.to_string())).collect()
}

/// Rows of a CSV file as column name -> cell.
fn csv(path: &std::path::Path) -> Vec<HashMap<String, String>> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<String> = lines.next().unwrap().split(',').map(str::to_string).collect();
    for k in keys() {
        assert!(header.contains(&k), "{}: no column {k} in {header:?}", path.display());
    }
    lines.map(|l| header.iter().cloned().zip(l.split(',').map(str::to_string)).collect()).collect()
}

/// The row's figures equal `simulate --json` of that run.
fn matches_simulate(row: &HashMap<String, String>, variant: &str, seed: &str, speed: &str, duration: &str, warmup: &str) {
    let sim: serde_json::Value = serde_json::from_str(&half_car(&["simulate", "--variant", variant, "--seed", seed, "--speed", speed, "--duration", duration, "--warmup", warmup, "--json"])).unwrap();
    for k in keys() {
        let cell: f64 = row[&k].parse().unwrap_or_else(|_| panic!("{k} = '{}' is not a number", row[&k]));
        let want = sim[&k].as_f64().unwrap();
        assert!((cell - want).abs() <= 1e-12 * want.abs(), "{variant} seed {seed}: {k} CSV {cell} vs simulate {want}");
    }
}

#[test]
fn simulate_compare_and_report_write_the_ride_figures() {
    let dir = std::env::temp_dir().join(format!("half_car_comfort_outputs_{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = |n: &str| dir.join(n).to_str().unwrap().to_string();

    half_car(&["simulate", "--variant", "ides", "--seed", "3", "--duration", "10", "--warmup", "2", "--csv", &p("sim.csv")]);
    let rows = csv(&dir.join("sim.csv"));
    assert_eq!(rows.len(), 1);
    assert_eq!((rows[0]["variant"].as_str(), rows[0]["seed"].as_str()), ("ides", "3"));
    matches_simulate(&rows[0], "ides", "3", "15", "10", "2");

    half_car(&["compare", "--seeds", "2", "--seed", "5", "--duration", "10", "--warmup", "2", "--csv", &p("cmp.csv")]);
    let rows = csv(&dir.join("cmp.csv"));
    assert_eq!(rows.len(), 6, "2 seeds x 3 variants");
    let row = rows.iter().find(|r| r["seed"] == "6" && r["variant"] == "ines").expect("seed 6, ines");
    matches_simulate(row, "ines", "6", "15", "10", "2");

    let ga = ["report", "--speeds", "15", "--train-seeds", "1", "--seeds", "1", "--pop", "4", "--gens", "1", "--duration", "4", "--warmup", "1"];
    let text = half_car(&[&ga[..], &["--csv", &p("report.csv")]].concat());
    for n in RideSummary::NAMES {
        assert!(text.lines().any(|l| l.starts_with(&format!("{n} ["))), "report text lacks the {n} row:\n{text}");
    }
    let rows = csv(&dir.join("report.csv"));
    assert_eq!(rows.len(), 8, "4 rows x (1 training + 1 held-out seed)");
    let row = rows.iter().find(|r| r["row"] == "original" && r["set"] == "held_out").expect("original, held-out");
    assert_eq!(row["seed"], "2");
    matches_simulate(row, "original", "2", "15", "4", "1");
    let json: serde_json::Value = serde_json::from_str(&half_car(&[&ga[..], &["--json"]].concat())).unwrap();
    for label in ["original", "untuned IDES", "tuned IDES", "tuned INES"] {
        for set in ["train", "held_out"] {
            for n in RideSummary::NAMES {
                let v = &json["speeds"][0]["rows"][label][set]["ride"][n]["mean"];
                assert!(v.as_f64().is_some_and(f64::is_finite), "report --json {label}.{set}.ride.{n}.mean = {v}");
            }
        }
    }
    let orig = &json["speeds"][0]["rows"]["original"]["held_out"]["ride"]["bva_wk_rms"]["mean"];
    assert_eq!(orig.as_f64().unwrap().to_string(), row["bva_wk_rms"].parse::<f64>().unwrap().to_string(), "report JSON and CSV agree");
    std::fs::remove_dir_all(&dir).ok();
}
