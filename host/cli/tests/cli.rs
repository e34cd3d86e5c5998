//! The `stride` binary on small inputs.

mod common;

use common::{exited, scratch, stride, succeeded};
use std::path::PathBuf;

fn tmp(name: &str) -> PathBuf {
    scratch("cli", name)
}

#[test]
fn decode_summarises_a_stream_as_json_and_writes_csv() {
    let stream = tmp("walk.bin");
    let mut bytes = stride_sim::Scenario::walk(3.0, 2).run_in_process();
    bytes.truncate(bytes.len() - 5); // a cut cable: the last frame is incomplete
    std::fs::write(&stream, &bytes).expect("write");
    let csv = tmp("walk.csv");
    let out = stride()
        .arg("decode")
        .arg(&stream)
        .arg("--csv")
        .arg(&csv)
        .arg("--json")
        .output()
        .expect("runs");
    succeeded(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    assert!(text.contains("\"frames\":720"), "{text}");
    assert!(
        text.contains("\"lost\":0") && text.contains("\"corrupt\":0"),
        "{text}"
    );
    assert!(text.contains("\"truncated_tail_bytes\":"), "{text}");
    assert!(
        !text.contains("\"truncated_tail_bytes\":0"),
        "the cut frame is reported: {text}"
    );
    let rows = std::fs::read_to_string(&csv).expect("csv");
    assert!(rows.starts_with(stride_host::segments_csv::HEADER));
    assert_eq!(rows.lines().count(), 1 + 720 * 17);
}

#[test]
fn decode_rejects_a_file_that_is_not_a_stride_stream() {
    let path = tmp("noise.bin");
    std::fs::write(&path, b"this is not a stride stream\0at all\0").expect("write");
    let out = stride().arg("decode").arg(&path).output().expect("runs");
    let err = exited(&out, 3);
    assert!(
        err.contains("noise.bin") && err.contains("no valid stride message"),
        "{err}"
    );
}

#[test]
fn decode_refuses_an_empty_file_a_bare_header_and_garbage_writing_nothing() {
    let empty = tmp("empty.bin");
    std::fs::write(&empty, b"").expect("write");
    let header_only = tmp("header.rec");
    std::fs::write(&header_only, b"STRIDREC").expect("write");
    let garbage = tmp("garbage.bin");
    let mut x: u32 = 7;
    let bytes: Vec<u8> = (0..1 << 20)
        .map(|_| {
            x = x.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
            (x >> 24) as u8
        })
        .collect();
    std::fs::write(&garbage, bytes).expect("write");
    for (path, says) in [
        (&empty, "empty"),
        (&header_only, "header"),
        (&garbage, "no valid stride message"),
    ] {
        let csv = tmp("out.csv");
        let _ = std::fs::remove_file(&csv);
        let out = stride()
            .arg("decode")
            .arg(path)
            .arg("--csv")
            .arg(&csv)
            .output()
            .expect("runs");
        let err = exited(&out, 3);
        let name = path.file_name().unwrap_or_default().to_string_lossy();
        assert!(err.contains(&*name) && err.contains(says), "{err}");
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(!csv.exists(), "{name}: a CSV was written");
    }
}

#[test]
fn decode_names_a_missing_file() {
    let out = stride()
        .args(["decode", "/nonexistent/capture.bin"])
        .output()
        .expect("runs");
    assert!(exited(&out, 1).contains("/nonexistent/capture.bin"));
}

#[test]
fn demo_writes_segments_csv_and_prints_the_summary() {
    let dir = tmp("demo");
    let out = stride()
        .args(["demo", "--seconds", "4"])
        .arg("--out")
        .arg(&dir)
        .output()
        .expect("runs");
    succeeded(&out);
    let text = String::from_utf8_lossy(&out.stdout);
    for needle in [
        "frames received   960",
        "lost / corrupt    0 / 0",
        "bytes per frame   375.0",
        "orientation error",
        "pelvis tracked",
    ] {
        assert!(text.contains(needle), "missing {needle:?} in {text}");
    }
    assert!(dir.join("segments.csv").is_file());
}

#[test]
fn analyze_reports_malformed_input_with_file_and_line() {
    let osim = tmp("bad.osim");
    std::fs::write(&osim, "<?xml version=\"1.0\"?>\n<OpenSimDocument Version=\"40000\">\n<Model name=\"x\">\n<JointSet><objects>\n<HingeJoint name=\"h\"/>\n</objects></JointSet></Model></OpenSimDocument>\n").expect("write");
    let mot = tmp("q.mot");
    std::fs::write(
        &mot,
        "Coordinates\nversion=1\ninDegrees=yes\nendheader\ntime\tq\n0\t1\n0.01\tx\n",
    )
    .expect("write");
    let out = stride()
        .args(["analyze", "--model"])
        .arg(&osim)
        .arg("--coordinates")
        .arg(&mot)
        .arg("--out")
        .arg(tmp("out"))
        .output()
        .expect("runs");
    let err = exited(&out, 3);
    assert!(
        err.contains("bad.osim:5:") && err.contains("HingeJoint"),
        "{err}"
    );
    // A well-formed model with a broken coordinates file: the .mot's line is named.
    let good = tmp("pin.osim");
    std::fs::write(&good, "<OpenSimDocument Version=\"40000\"><Model name=\"x\"><BodySet><objects><Body name=\"b\"><mass>1</mass><mass_center>0 -1 0</mass_center><inertia>0 0 0 0 0 0</inertia></Body></objects></BodySet><JointSet><objects><PinJoint name=\"p\"><socket_parent_frame>/ground</socket_parent_frame><socket_child_frame>/bodyset/b</socket_child_frame><coordinates><Coordinate name=\"q\"/></coordinates></PinJoint></objects></JointSet></Model></OpenSimDocument>").expect("write");
    let out = stride()
        .args(["analyze", "--model"])
        .arg(&good)
        .arg("--coordinates")
        .arg(&mot)
        .arg("--out")
        .arg(tmp("out"))
        .output()
        .expect("runs");
    let err = exited(&out, 3);
    assert!(err.contains("q.mot:7:") && err.contains("'x'"), "{err}");
}

#[test]
fn an_input_that_cannot_be_read_exits_1_and_one_that_is_malformed_exits_3() {
    // A folder where a file should be cannot be read: an I/O failure, not invalid data.
    let folder = tmp("a_folder");
    std::fs::create_dir_all(&folder).expect("dir");
    let out = stride()
        .args(["eval", "grf", "--trial"])
        .arg(&folder)
        .output()
        .expect("runs");
    assert!(exited(&out, 1).contains("a_folder"));
    let bad = tmp("bad_trial.toml");
    std::fs::write(&bad, "name = [\n").expect("write");
    let out = stride()
        .args(["eval", "grf", "--trial"])
        .arg(&bad)
        .output()
        .expect("runs");
    assert!(exited(&out, 3).contains("bad_trial.toml:"));
    let mot = tmp("q_for_folder.mot");
    std::fs::write(
        &mot,
        "Coordinates\nversion=1\ninDegrees=yes\nendheader\ntime\tq\n0\t1\n",
    )
    .expect("write");
    let out = stride()
        .args(["analyze", "--model"])
        .arg(&folder)
        .arg("--coordinates")
        .arg(&mot)
        .arg("--out")
        .arg(tmp("folder_out"))
        .output()
        .expect("runs");
    assert!(exited(&out, 1).contains("a_folder"));
}

#[test]
fn a_model_with_nothing_to_move_or_a_file_of_another_model_is_refused_not_analysed() {
    let bodiless = tmp("bodiless.osim");
    std::fs::write(&bodiless, "<OpenSimDocument Version=\"40000\"><Model name=\"m\"><BodySet><objects/></BodySet></Model></OpenSimDocument>").expect("write");
    let pin = tmp("pin_only.osim");
    std::fs::write(&pin, "<OpenSimDocument Version=\"40000\"><Model name=\"x\"><BodySet><objects><Body name=\"b\"><mass>1</mass><mass_center>0 -1 0</mass_center><inertia>0 0 0 0 0 0</inertia></Body></objects></BodySet><JointSet><objects><PinJoint name=\"p\"><socket_parent_frame>/ground</socket_parent_frame><socket_child_frame>/bodyset/b</socket_child_frame><coordinates><Coordinate name=\"q\"/></coordinates></PinJoint></objects></JointSet></Model></OpenSimDocument>").expect("write");
    let other = tmp("other_model.mot");
    std::fs::write(
        &other,
        "Coordinates\nversion=1\ninDegrees=yes\nendheader\ntime\tknee_angle_r\n0\t1\n0.01\t2\n0.02\t3\n",
    )
    .expect("write");
    for (model, says) in [(&bodiless, "no coordinates"), (&pin, "no column is one of")] {
        let dir = tmp("refused_out");
        let _ = std::fs::remove_dir_all(&dir);
        let out = stride()
            .args(["analyze", "--model"])
            .arg(model)
            .arg("--coordinates")
            .arg(&other)
            .arg("--out")
            .arg(&dir)
            .output()
            .expect("runs");
        assert!(exited(&out, 3).contains(says));
        assert!(!dir.exists(), "nothing written");
    }
}
