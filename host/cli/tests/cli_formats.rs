//! `stride import bvh` and `stride convert` on small inputs.

mod common;

use common::{exited, scratch, stride, succeeded};
use std::fmt::Write as _;
use std::path::PathBuf;
use stride_host::recording::Recording;
use stride_lab::formats::storage::Table;

fn tmp(name: &str) -> PathBuf {
    scratch("formats", name)
}

/// A joint: name, parent, offset, end site.
type Joint = (
    &'static str,
    Option<&'static str>,
    [f64; 3],
    Option<[f64; 3]>,
);

/// An MVN-style skeleton (23 segments, Y up, facing +Z so right is −X, cm, arms in T-pose):
/// (joint, parent, offset, end site).
fn skeleton() -> Vec<Joint> {
    let mut j = vec![
        ("Hips", None, [0.0, 0.0, 0.0], None),
        ("Chest", Some("Hips"), [0.0, 10.0, 0.0], None),
        ("Chest2", Some("Chest"), [0.0, 10.0, 0.0], None),
        ("Chest3", Some("Chest2"), [0.0, 10.0, 0.0], None),
        ("Chest4", Some("Chest3"), [0.0, 10.0, 0.0], None),
        ("Neck", Some("Chest4"), [0.0, 20.0, 0.0], None),
        (
            "Head",
            Some("Neck"),
            [0.0, 10.0, 0.0],
            Some([0.0, 20.0, 0.0]),
        ),
    ];
    for (side, s) in [("Right", -1.0), ("Left", 1.0)] {
        let n = |x: &str| -> &'static str { Box::leak(format!("{side}{x}").into_boxed_str()) };
        j.push((n("Collar"), Some("Chest4"), [3.0 * s, 15.0, 0.0], None));
        j.push((n("Shoulder"), Some(n("Collar")), [15.0 * s, 0.0, 0.0], None));
        j.push((n("Elbow"), Some(n("Shoulder")), [30.0 * s, 0.0, 0.0], None));
        j.push((
            n("Wrist"),
            Some(n("Elbow")),
            [25.0 * s, 0.0, 0.0],
            Some([18.0 * s, 0.0, 0.0]),
        ));
        j.push((n("Hip"), Some("Hips"), [9.0 * s, 0.0, 0.0], None));
        j.push((n("Knee"), Some(n("Hip")), [0.0, -45.0, 0.0], None));
        j.push((n("Ankle"), Some(n("Knee")), [0.0, -42.0, 0.0], None));
        j.push((
            n("Toe"),
            Some(n("Ankle")),
            [0.0, -8.0, 15.0],
            Some([0.0, 0.0, 5.0]),
        ));
    }
    j
}

/// The BVH text; `knee(k)` is the right knee's Xrotation (flexion) in frame k, degrees.
fn mvn_bvh(frames: usize, knee: impl Fn(usize) -> f64) -> String {
    let sk = skeleton();
    let mut out = String::from("HIERARCHY\n");
    fn emit(sk: &[Joint], i: usize, depth: usize, out: &mut String) {
        let (name, parent, off, end) = sk[i];
        let pad = "  ".repeat(depth);
        let kind = if parent.is_none() { "ROOT" } else { "JOINT" };
        let _ = writeln!(out, "{pad}{kind} {name}\n{pad}{{");
        let _ = writeln!(out, "{pad}  OFFSET {} {} {}", off[0], off[1], off[2]);
        if parent.is_none() {
            let _ = writeln!(
                out,
                "{pad}  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation"
            );
        } else {
            let _ = writeln!(out, "{pad}  CHANNELS 3 Zrotation Xrotation Yrotation");
        }
        for (c, child) in sk.iter().enumerate() {
            if child.1 == Some(name) {
                emit(sk, c, depth + 1, out);
            }
        }
        if let Some(e) = end {
            let _ = writeln!(
                out,
                "{pad}  End Site\n{pad}  {{\n{pad}    OFFSET {} {} {}\n{pad}  }}",
                e[0], e[1], e[2]
            );
        }
        let _ = writeln!(out, "{pad}}}");
    }
    emit(&sk, 0, 0, &mut out);
    // Channel order follows the hierarchy's depth-first order.
    let mut order = Vec::new();
    fn dfs(sk: &[Joint], i: usize, order: &mut Vec<&'static str>) {
        order.push(Box::leak(sk[i].0.to_string().into_boxed_str()));
        for (c, child) in sk.iter().enumerate() {
            if child.1 == Some(sk[i].0) {
                dfs(sk, c, order);
            }
        }
    }
    dfs(&sk, 0, &mut order);
    let dt = 1.0 / 240.0;
    let _ = writeln!(out, "MOTION\nFrames: {frames}\nFrame Time: {dt:.6}");
    for k in 0..frames {
        let mut row = Vec::new();
        for name in &order {
            if *name == "Hips" {
                // Walking forward (+Z) at 1 m/s, hips 95 cm up.
                row.extend([0.0, 95.0, 100.0 * k as f64 * dt, 0.0, 0.0, 0.0]);
            } else if *name == "RightKnee" {
                row.extend([0.0, knee(k), 0.0]);
            } else {
                row.extend([0.0, 0.0, 0.0]);
            }
        }
        let cells: Vec<String> = row.iter().map(|v| format!("{v:.4}")).collect();
        let _ = writeln!(out, "{}", cells.join(" "));
    }
    out
}

#[test]
fn an_mvn_bvh_imports_to_a_recording_whose_angles_convert_to_opensim() {
    let bvh = tmp("walk.bvh");
    let knee = |k: usize| 30.0 * (1.0 - (k as f64 * 0.05).cos());
    std::fs::write(&bvh, mvn_bvh(120, knee)).expect("write");
    let rec = tmp("walk.rec");
    let out = stride()
        .args(["import", "bvh"])
        .arg(&bvh)
        .arg("-o")
        .arg(&rec)
        .args(["--mass", "70", "--json"])
        .output()
        .expect("runs");
    succeeded(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert_eq!(v["frames"], 120);
    assert!(
        (v["height_m"].as_f64().expect("height") - 1.85).abs() < 1e-6,
        "{v}"
    );
    let r = Recording::open(&rec).expect("reads");
    assert_eq!(r.decoded.frames.len(), 120);
    let dev = r.decoded.device.as_ref().expect("device info");
    assert_eq!(
        (dev.frame_rate_hz, dev.board.as_str()),
        (240, "xsens-mvn-bvh")
    );
    // Frame 0 is the rest pose: trunk and legs aligned with the world; the arms in T-pose with
    // each segment's Y (towards its proximal joint) pointing medially.
    use stride_core::body::Segment;
    for (i, s) in r.decoded.frames[0].segments.iter().enumerate() {
        let name = Segment::ALL[i].name();
        let q = s.orientation.q;
        if name.ends_with("arm") || name.ends_with("hand") {
            let y = q.rotate(stride_core::math::Vec3::new(0.0, 1.0, 0.0));
            let medial = if name.starts_with("right") { -1.0 } else { 1.0 };
            assert!((y.z - medial).abs() < 1e-3, "{name}: Y = {y:?}");
        } else {
            assert!(q.angle().to_degrees() < 0.02, "{name}: {q:?}");
        }
    }
    // Walking forward along the file's +Z is stride's +X.
    let last = r.decoded.frames[119].pelvis_position.v;
    assert!(
        (last.x - 119.0 / 240.0).abs() < 1e-3 && (last.y - 0.95).abs() < 1e-3,
        "{last:?}"
    );

    let mot = tmp("walk.mot");
    let out = stride()
        .arg("convert")
        .arg(&rec)
        .args(["--to", "mot", "-o"])
        .arg(&mot)
        .output()
        .expect("runs");
    succeeded(&out);
    let t = Table::read(&mot).expect("an OpenSim table");
    assert!(t.in_degrees);
    let k = t.column("knee_angle_r").expect("knee_angle_r");
    let l = t.column("knee_angle_l").expect("knee_angle_l");
    for (i, row) in t.rows.iter().enumerate() {
        // Flexion (the ankle moving back) is a negative knee_angle in gait2392's convention.
        assert!(
            (row[k] + knee(i)).abs() < 0.05,
            "frame {i}: {} vs {}",
            row[k],
            -knee(i)
        );
        assert!(row[l].abs() < 0.05);
    }

    let sto = tmp("walk_orientations.sto");
    let out = stride()
        .arg("convert")
        .arg(&rec)
        .args(["--to", "opensense-sto", "--json", "-o"])
        .arg(&sto)
        .output()
        .expect("runs");
    succeeded(&out);
    let text = std::fs::read_to_string(&sto).expect("sto");
    assert!(text.starts_with("DataRate=240.000000\nDataType=Quaternion\nversion=3\n"));
    assert_eq!(text.lines().count(), 6 + 120);

    let csv = tmp("walk.csv");
    let out = stride()
        .arg("convert")
        .arg(&rec)
        .args(["--to", "csv", "-o"])
        .arg(&csv)
        .output()
        .expect("runs");
    succeeded(&out);
    assert_eq!(
        std::fs::read_to_string(&csv).expect("csv").lines().count(),
        1 + 120 * 17
    );
}

#[test]
fn a_bad_bvh_is_refused_naming_its_line_and_a_non_recording_with_exit_3() {
    let bvh = tmp("bad.bvh");
    let text = mvn_bvh(5, |_| 0.0);
    let broken: Vec<String> = text
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 3 {
                "  OFFSET 0 zero 0".to_string()
            } else {
                l.to_string()
            }
        })
        .collect();
    std::fs::write(&bvh, broken.join("\n")).expect("write");
    let out = stride()
        .args(["import", "bvh"])
        .arg(&bvh)
        .arg("-o")
        .arg(tmp("bad.rec"))
        .output()
        .expect("runs");
    let err = exited(&out, 3);
    assert!(
        err.contains("bad.bvh:4:") && err.contains("'zero'"),
        "{err}"
    );

    let notrec = tmp("not.rec");
    std::fs::write(&notrec, b"hello").expect("write");
    let out = stride()
        .arg("convert")
        .arg(&notrec)
        .args(["--to", "mot"])
        .output()
        .expect("runs");
    assert!(exited(&out, 3).contains("not a stride recording"));
}

#[test]
fn a_recording_from_a_newer_stride_is_refused_naming_the_version() {
    let rec = tmp("newer.rec");
    let mut h = stride_host::recording::Header::current();
    h.format += 1;
    std::fs::write(&rec, h.to_bytes()).expect("write");
    let out = stride()
        .arg("convert")
        .arg(&rec)
        .args(["--to", "csv"])
        .output()
        .expect("runs");
    let err = exited(&out, 3);
    assert!(
        err.contains(&format!("format v{}", h.format)) && err.contains("needed"),
        "{err}"
    );
}

#[test]
fn analyze_then_report_a_recording_and_decode_reads_recordings() {
    let rec = tmp("sim.rec");
    let stream = stride_sim::Scenario::walk(8.0, 5).run_in_process();
    stride_host::recording::write_stream(&rec, &stream, 4167, "test").expect("recording");
    let dir = tmp("sim_analysis");
    let _ = std::fs::remove_dir_all(&dir);
    let out = stride()
        .arg("analyze")
        .arg(&rec)
        .arg("--out")
        .arg(&dir)
        .arg("--json")
        .output()
        .expect("runs");
    succeeded(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    for f in [
        "joint_angles.mot",
        "hub_grf.mot",
        "gait_events.csv",
        "metrics.json",
        "session.json",
    ] {
        assert!(dir.join(f).is_file(), "{f}");
    }
    assert!(
        v["feet"]["right"]["stances"].as_u64().expect("stances") >= 2,
        "{v}"
    );
    let grf = Table::read(dir.join("hub_grf.mot")).expect("table");
    assert!(grf.column("1_ground_force_vy").is_some());

    let out = stride()
        .arg("report")
        .arg(&dir)
        .arg("--json")
        .output()
        .expect("runs");
    succeeded(&out);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("json");
    assert!(v["plots"].as_u64().expect("plots") >= 8, "{v}");
    assert!(dir.join("report.html").is_file());

    let empty = tmp("empty_dir");
    std::fs::create_dir_all(&empty).expect("dir");
    let out = stride().arg("report").arg(&empty).output().expect("runs");
    exited(&out, 3);

    let out = stride()
        .arg("decode")
        .arg(&rec)
        .arg("--json")
        .output()
        .expect("runs");
    succeeded(&out);
    let (d, _, _) = stride_host::stream::decode_all(&stream);
    assert!(
        String::from_utf8_lossy(&out.stdout).contains(&format!("\"frames\":{}", d.frames.len()))
    );
}

#[test]
fn every_subcommand_documents_examples_and_exit_codes() {
    for cmd in [
        vec!["live"],
        vec!["record"],
        vec!["convert"],
        vec!["import", "bvh"],
        vec!["analyze"],
        vec!["report"],
        vec!["simulate"],
    ] {
        let out = stride().args(&cmd).arg("--help").output().expect("runs");
        succeeded(&out);
        let help = String::from_utf8_lossy(&out.stdout);
        assert!(
            help.contains("Example") && help.contains("Exit codes"),
            "{cmd:?}: {help}"
        );
    }
}

#[test]
fn a_recording_analysed_with_a_model_that_cannot_be_used_fails_before_writing() {
    let rec = tmp("model_check.rec");
    let _ = std::fs::remove_file(&rec);
    let stream = stride_sim::Scenario::walk(3.0, 5).run_in_process();
    stride_host::recording::write_stream(&rec, &stream, 4167, "test").expect("recording");
    let broken = tmp("broken.osim");
    std::fs::write(
        &broken,
        "<?xml version=\"1.0\"?>\n<OpenSimDocument>\n<Model name=\"m\"\n",
    )
    .expect("write");
    let bodiless = tmp("bodiless.osim");
    std::fs::write(
        &bodiless,
        "<?xml version=\"1.0\"?>\n<OpenSimDocument Version=\"40000\"><Model name=\"m\"><BodySet><objects/></BodySet></Model></OpenSimDocument>\n",
    )
    .expect("write");
    for (model, says) in [(&broken, "broken.osim:"), (&bodiless, "no body named")] {
        let dir = tmp("model_check_out");
        let _ = std::fs::remove_dir_all(&dir);
        let out = stride()
            .arg("analyze")
            .arg(&rec)
            .arg("--model")
            .arg(model)
            .arg("--out")
            .arg(&dir)
            .output()
            .expect("runs");
        let err = exited(&out, 3);
        assert!(err.contains(says), "{err}");
        assert!(
            !dir.exists(),
            "an analysis folder was written for {}",
            model.display()
        );
    }
}
