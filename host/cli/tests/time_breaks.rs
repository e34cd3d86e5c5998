//! Time handled as data (issue 22): two sessions joined after a hub restart, a duplicated frame
//! — `convert` and `analyze` write tables whose time increases, drop the duplicate and count
//! it, and say where the hub's clock did not run on.

mod common;
use common::{scratch, stride, succeeded};
use std::path::PathBuf;
use stride_lab::formats::storage::Table;

fn tmp(name: &str) -> PathBuf {
    scratch("time-breaks", name)
}

/// Two simulated sessions back to back (the second's sequence numbers and hub clock start at
/// 0 again, as after a hub restart joined by `record --append`), the first with one frame
/// sent twice.
fn joined() -> Vec<u8> {
    let first = stride_sim::Scenario::walk(4.0, 5).run_in_process();
    let second = stride_sim::Scenario::walk(4.0, 6).run_in_process();
    // Repeat one whole frame of the first session's middle: its bytes up to a delimiter.
    let mid = first.len() / 2;
    let start = first[..mid]
        .iter()
        .rposition(|&b| b == 0)
        .expect("delimiter")
        + 1;
    let end = start
        + first[start..]
            .iter()
            .position(|&b| b == 0)
            .expect("delimiter")
        + 1;
    let mut s = first[..end].to_vec();
    s.extend_from_slice(&first[start..end]);
    s.extend_from_slice(&first[end..]);
    s.extend_from_slice(&second);
    s
}

fn increasing(t: &[f64]) -> bool {
    t.windows(2).all(|w| w[1] > w[0])
}

#[test]
fn a_restart_and_a_duplicate_give_increasing_time_said_and_counted() {
    let rec = tmp("joined.rec");
    let _ = std::fs::remove_file(&rec);
    stride_host::recording::write_stream(&rec, &joined(), 4167, "test").expect("recording");
    let r = stride_host::recording::Recording::open(&rec).expect("reads");
    assert_eq!(r.stats.out_of_order, 1, "the duplicate");
    assert_eq!(r.stats.restarts, 1);
    assert_eq!(r.decoded.time_breaks.len(), 1);

    let mot = tmp("joined.mot");
    let out = stride()
        .arg("convert")
        .arg(&rec)
        .args(["--to", "mot", "-o"])
        .arg(&mot)
        .output()
        .expect("runs");
    let text = succeeded(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("restarted 1 time"), "{text}{err}");
    assert!(err.contains("1 duplicated"), "{err}");
    let t = Table::read(&mot).expect("table");
    assert!(increasing(&t.time), "convert's time does not increase");
    assert!(t.time.last().copied().unwrap_or(0.0) > 7.0, "both sessions");

    let dir = tmp("analysis");
    let _ = std::fs::remove_dir_all(&dir);
    succeeded(
        &stride()
            .arg("analyze")
            .arg(&rec)
            .arg("--out")
            .arg(&dir)
            .output()
            .expect("runs"),
    );
    for f in ["joint_angles.mot", "hub_grf.mot"] {
        let t = Table::read(dir.join(f)).expect(f);
        assert!(increasing(&t.time), "{f}: time does not increase");
    }
    let session: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("session.json")).expect("json"))
            .expect("valid");
    let integrity = session["integrity"].as_str().unwrap_or_default();
    assert!(
        integrity.contains("restarted") && integrity.contains("duplicated"),
        "{integrity}"
    );
}
