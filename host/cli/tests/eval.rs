//! `stride eval orientation` on the real BROAD trials (when ../shared/data is present) and on
//! broken input.

mod common;

use common::{exited, stride, succeeded};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stride-eval-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir
}

/// ../shared/data/broad; with CI=true a missing folder fails the test, otherwise it is skipped.
fn broad() -> Option<PathBuf> {
    stride_lab::testdata::shared_data("broad")
}

#[test]
fn stride_beats_vqf_on_broad() {
    let Some(dir) = broad() else { return };
    let out_dir = tmp("broad");
    let json = out_dir.join("broad.json");
    let est = out_dir.join("estimates");
    let out = stride()
        .args(["eval", "orientation", "--broad"])
        .arg(&dir)
        .arg("--json")
        .arg(&json)
        .arg("--write-estimates")
        .arg(&est)
        .arg("--cross-validate")
        .output()
        .expect("runs");
    succeeded(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(
        text.contains("removing one constant heading offset"),
        "{text}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json")).expect("valid JSON");
    let mean = |f: &str, k: &str| v["filters"][f]["mean"][k].as_f64().unwrap_or(f64::NAN);
    let without = |f: &str, k: &str| {
        v["filters_without_delay"][f]["mean"][k]
            .as_f64()
            .unwrap_or(f64::NAN)
    };
    // The peer as published (no latency correction), measured with the Python vqf package by
    // the project: 2.45° / 0.67°. Our run of vqf-rs must agree (this validates the metric).
    assert!(
        (without("vqf-9d", "total") - 2.45).abs() < 0.05,
        "vqf-9d {}",
        without("vqf-9d", "total")
    );
    assert!((without("vqf-9d", "inclination") - 0.67).abs() < 0.02);
    // The latency correction is given to VQF as to stride: it helps both.
    for f in ["stride-9d", "vqf-9d", "vqf-6d"] {
        assert!(
            mean(f, "total") < without(f, "total"),
            "{f}: {} with the correction, {} without",
            mean(f, "total"),
            without(f, "total")
        );
    }
    // The goals, like for like (every filter with the same correction): issue 21's.
    assert!(
        mean("stride-9d", "total") <= 2.0,
        "stride-9d total {}",
        mean("stride-9d", "total")
    );
    assert!(mean("stride-9d", "inclination") < mean("vqf-9d", "inclination"));
    assert!(mean("stride-6d", "inclination") < mean("vqf-6d", "inclination"));
    for f in ["stride-9d", "stride-6d"] {
        assert!(
            mean(f, "inclination") <= 0.5,
            "{f} inclination {}",
            mean(f, "inclination")
        );
    }
    // By default each trial's correction is the latency its data show (3.8–4.1 ms on BROAD).
    let lat = v["sensor_latency_ms"]["estimated_per_trial"]
        .as_object()
        .expect("latency per trial");
    assert_eq!(lat.len(), 22);
    assert_eq!(v["sensor_latency_ms"]["asked"], "measured");
    for (name, d) in lat {
        let d = d.as_f64().unwrap_or(f64::NAN);
        let used = v["sensor_latency_ms"]["used_per_trial"][name]
            .as_f64()
            .unwrap_or(f64::NAN);
        assert_eq!(d, used, "{name}");
        assert!((3.5..4.5).contains(&d), "{name}: {d} ms");
    }
    let trials = v["filters"]["stride-9d"]["trials"]
        .as_object()
        .expect("trials");
    assert_eq!(trials.len(), 22);
    for (name, e) in trials {
        let ours = e["total"].as_f64().unwrap_or(f64::NAN);
        let peer = v["filters"]["vqf-9d"]["trials"][name]["total"]
            .as_f64()
            .unwrap_or(f64::NAN);
        assert!(
            ours <= peer + 0.3,
            "{name}: stride {ours:.2}° vs VQF {peer:.2}°"
        );
    }
    assert!(v["filters"]["stride-9d"]["groups"]["attached_magnet"]["total"].is_number());
    // Held out (leave one group out): every trial scored once, by a tuning chosen without its
    // group, and the goals hold there too.
    let cv = &v["cross_validation"];
    let folds = cv["folds"].as_array().expect("folds");
    assert_eq!(folds.len(), 12);
    let scored: usize = folds
        .iter()
        .map(|f| f["trials"].as_array().map_or(0, Vec::len))
        .sum();
    assert_eq!(scored, 22);
    let held = |k: &str| cv["held_out"][k].as_f64().unwrap_or(f64::NAN);
    assert!(held("total_9d") <= 2.0, "held out {}", held("total_9d"));
    assert!(
        held("inclination_9d") <= 0.5,
        "held out {}",
        held("inclination_9d")
    );
    assert!(
        held("inclination_6d") <= 0.5,
        "held out {}",
        held("inclination_6d")
    );
    assert!(cv["candidates"].as_array().is_some_and(|c| c.len() == 22));
    // Estimates: one row per sample, header w,x,y,z.
    let csv =
        std::fs::read_to_string(est.join("24_disturbed_tapping_A.stride-9d.csv")).expect("csv");
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some("w,x,y,z"));
    let row: Vec<f64> = lines
        .next()
        .unwrap_or_default()
        .split(',')
        .map(|x| x.parse().unwrap_or(f64::NAN))
        .collect();
    assert_eq!(row.len(), 4);
    assert!((row.iter().map(|x| x * x).sum::<f64>() - 1.0).abs() < 1e-4);
    for f in ["stride-6d", "vqf-9d", "vqf-6d"] {
        assert!(est
            .join(format!("24_disturbed_tapping_A.{f}.csv"))
            .is_file());
    }
    let _ = std::fs::remove_dir_all(&out_dir);
}

#[test]
fn a_fixed_sensor_delay_is_given_to_every_filter_and_zero_is_none() {
    let Some(dir) = broad() else { return };
    let out_dir = tmp("broad-delay");
    let run = |ms: &str| -> serde_json::Value {
        let json = out_dir.join(format!("broad-{ms}.json"));
        let out = stride()
            .args(["eval", "orientation", "--broad"])
            .arg(&dir)
            .args(["--sensor-delay-ms", ms, "--json"])
            .arg(&json)
            .output()
            .expect("runs");
        succeeded(&out);
        serde_json::from_str(&std::fs::read_to_string(&json).expect("json")).expect("valid JSON")
    };
    let none = run("0");
    for f in ["stride-9d", "stride-6d", "vqf-9d", "vqf-6d"] {
        assert_eq!(
            none["filters"][f]["mean"], none["filters_without_delay"][f]["mean"],
            "{f}"
        );
    }
    let fixed = run("4");
    for d in fixed["sensor_latency_ms"]["used_per_trial"]
        .as_object()
        .expect("per trial")
        .values()
    {
        assert_eq!(d.as_f64(), Some(4.0));
    }
    // VQF with the correction differs from VQF without it.
    assert_ne!(
        fixed["filters"]["vqf-9d"]["mean"],
        fixed["filters_without_delay"]["vqf-9d"]["mean"]
    );
    for bad in ["-1", "nan", "1e9"] {
        let out = stride()
            .args(["eval", "orientation", "--broad"])
            .arg(&dir)
            .arg(format!("--sensor-delay-ms={bad}"))
            .output()
            .expect("runs");
        let err = exited(&out, 2);
        assert!(
            err.contains("--sensor-delay-ms") && err.contains("milliseconds"),
            "{err}"
        );
    }
    let _ = std::fs::remove_dir_all(&out_dir);
}

#[test]
fn a_malformed_mat_file_is_named_with_exit_code_3() {
    let dir = tmp("malformed");
    std::fs::write(dir.join("trials.json"), r#"{"groups": [], "trials": {}}"#).expect("write");
    std::fs::write(
        dir.join("bad_trial.mat"),
        b"MATLAB 5.0 MAT-file, but then nothing useful",
    )
    .expect("write");
    let out = stride()
        .args(["eval", "orientation", "--broad"])
        .arg(&dir)
        .output()
        .expect("runs");
    let err = exited(&out, 3);
    assert!(
        err.contains("bad_trial.mat") && err.contains("not a readable MATLAB v5 file"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn missing_folder_or_trials_json_are_named_with_exit_code_1() {
    let out = stride()
        .args(["eval", "orientation", "--broad", "/nonexistent/broad"])
        .output()
        .expect("runs");
    assert!(exited(&out, 1).contains("/nonexistent/broad/trials.json"));

    let dir = tmp("nojson");
    std::fs::write(dir.join("x.mat"), b"").expect("write");
    let out = stride()
        .args(["eval", "orientation", "--broad"])
        .arg(&dir)
        .output()
        .expect("runs");
    assert!(exited(&out, 1).contains("trials.json"));
    // Malformed trials.json: invalid data.
    std::fs::write(dir.join("trials.json"), b"{ not json").expect("write");
    let out = stride()
        .args(["eval", "orientation", "--broad"])
        .arg(&dir)
        .output()
        .expect("runs");
    assert!(exited(&out, 3).contains("trials.json"));
    let _ = std::fs::remove_dir_all(&dir);
}
