//! stride's marker IK (`osim::ik`) on gait2392 subject01 walk1 against the trial's own IK
//! (OpenSim's, `subject01_walk1_ik.mot`), with the trial's `[ik]` weights and held
//! coordinates; and the `stride ik` command. Without the data the data tests skip with a
//! notice, unless CI=true, where they fail.

mod common;

use nalgebra::Vector3;
use stride_lab::formats::storage::Table;
use stride_msk::ik::{solve, MarkerIkSettings};
use stride_msk::kinematics::body_poses;
use stride_msk::model::MotionType;
use stride_msk::Model;

/// The weighted squared marker error of pose `q` (model units) over one frame.
fn weighted_cost(
    model: &Model,
    settings: &MarkerIkSettings,
    names: &[String],
    frame: &[Option<Vector3<f64>>],
    q: &[f64],
) -> f64 {
    let mut poses = Vec::new();
    body_poses(model, q, &mut poses);
    model
        .markers
        .iter()
        .filter_map(|m| {
            let col = names.iter().position(|n| *n == m.name)?;
            let x = frame[col]?;
            let w = settings
                .weights
                .iter()
                .find(|(n, _)| *n == m.name)
                .map_or(1.0, |(_, w)| *w);
            Some(w * (poses[m.body].apply(&m.location) - x).norm_squared())
        })
        .sum()
}

/// A table row in model units (radians for rotations).
fn row_q(model: &Model, table: &Table, row: usize) -> Vec<f64> {
    let mut q = model.default_q();
    for (c, coord) in model.coordinates.iter().enumerate() {
        if let Some(col) = table.column(&coord.name) {
            let v = table.rows[row][col];
            q[c] = if coord.motion == MotionType::Rotational && table.in_degrees {
                v.to_radians()
            } else {
                v
            };
        }
    }
    q
}

#[test]
fn marker_ik_follows_opensims_ik_of_the_same_trial() {
    let Some(d) = stride_lab::testdata::shared_data("opensim/gait2392") else {
        return;
    };
    let trial = stride_lab::testdata::repo_root().join("trials/gait2392_subject01_walk1.toml");
    let spec = stride_lab::trial::TrialSpec::load(&trial).expect("trial");
    let model = Model::from_file(d.join("subject01_simbody.osim")).expect("model");
    let markers =
        stride_lab::formats::trc::Markers::read(&d.join("subject01_walk1.trc")).expect("trc");
    let reference = Table::read(d.join("subject01_walk1_ik.mot")).expect("ik");
    let (settings, unknown) = MarkerIkSettings::from_user(&model, &spec.ik.weights, &spec.ik.fixed);
    assert!(unknown.is_empty(), "{unknown:?}");
    let sol = solve(
        &model,
        &markers.names,
        &markers.time,
        &markers.frames,
        &settings,
    )
    .expect("solves");
    assert_eq!(sol.markers.len(), 31, "{:?}", sol.markers);
    let mean_rms = sol.rms_m.iter().sum::<f64>() / sol.rms_m.len() as f64;
    println!(
        "marker IK: {} markers, {} frames, weighted marker error RMS {:.1} mm mean",
        sol.markers.len(),
        sol.rms_m.len(),
        mean_rms * 1e3
    );
    // Frames both cover, by time.
    let matched: Vec<(usize, usize)> = (0..markers.time.len())
        .filter_map(|k| {
            let t = markers.time[k];
            let r = reference.time.iter().position(|&x| (x - t).abs() < 1e-3)?;
            Some((k, r))
        })
        .collect();
    assert!(matched.len() > 100, "{} frames matched", matched.len());
    // The solver reaches at least OpenSim's optimum of the same criterion in every frame
    // (OpenSim's own marker weights are not in the data; under these weights its pose is a
    // feasible point, not the optimum).
    let mut better = 0;
    for &(k, r) in &matched {
        let ours = weighted_cost(
            &model,
            &settings,
            &markers.names,
            &markers.frames[k],
            &row_q(&model, &sol.table, k),
        );
        let theirs = weighted_cost(
            &model,
            &settings,
            &markers.names,
            &markers.frames[k],
            &row_q(&model, &reference, r),
        );
        assert!(
            ours <= theirs * 1.0001,
            "frame {k}: {ours} vs OpenSim's {theirs}"
        );
        better += usize::from(ours < theirs);
    }
    println!(
        "lower criterion than OpenSim's pose in {better} of {} frames",
        matched.len()
    );
    // And it lands close to OpenSim's: the pelvis and hip flexion within 1.5°, the knees within
    // 3°, every coordinate within 5° RMS, the pelvis position within 5 mm.
    for (c, coord) in model.coordinates.iter().enumerate() {
        let Some(rc) = reference.column(&coord.name) else {
            continue;
        };
        if coord.locked {
            continue;
        }
        let d: Vec<f64> = matched
            .iter()
            .map(|&(k, r)| sol.table.rows[k][c] - reference.rows[r][rc])
            .collect();
        let rms = (d.iter().map(|x| x * x).sum::<f64>() / d.len() as f64).sqrt();
        let rotational = coord.motion == MotionType::Rotational;
        println!(
            "{:<20} RMS difference {rms:.3} {}",
            coord.name,
            if rotational { "deg" } else { "m" }
        );
        let limit = if !rotational {
            0.005
        } else if ["pelvis_tilt", "pelvis_list", "hip_flexion"]
            .iter()
            .any(|p| coord.name.starts_with(p))
        {
            1.5
        } else if coord.name.starts_with("knee_angle") {
            3.0
        } else {
            5.0
        };
        assert!(rms < limit, "{}: {rms:.3} against {limit}", coord.name);
    }
}

#[test]
fn stride_ik_writes_a_coordinates_file_and_names_what_it_cannot_solve() {
    // Without markers on the model: exit 3, saying how many it shares.
    let osim = common::scratch("ik", "builtin.osim");
    common::succeeded(
        &common::stride()
            .args(["model", "builtin", "--height", "1.75", "--mass", "70", "-o"])
            .arg(&osim)
            .output()
            .expect("runs"),
    );
    let trc = common::scratch("ik", "one.trc");
    std::fs::write(
        &trc,
        "PathFileType\t4\t(X/Y/Z)\tone.trc\n\
         DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\tOrigDataRate\tOrigDataStartFrame\tOrigNumFrames\n\
         100\t100\t4\t1\tm\t100\t1\t4\n\
         Frame#\tTime\tA\t\t\n\
         \t\tX1\tY1\tZ1\n\
         \n\
         1\t0.00\t0.1\t1.0\t0.0\n\
         2\t0.01\t0.1\t1.0\t0.0\n\
         3\t0.02\t0.1\t1.0\t0.0\n\
         4\t0.03\t0.1\t1.0\t0.0\n",
    )
    .expect("write");
    let out = common::stride()
        .arg("ik")
        .arg("--model")
        .arg(&osim)
        .arg("--markers")
        .arg(&trc)
        .output()
        .expect("runs");
    let err = common::exited(&out, 3);
    assert!(err.contains("share only 0 markers"), "{err}");
    // A weight that is not a number is bad usage.
    let out = common::stride()
        .args(["ik", "--model"])
        .arg(&osim)
        .arg("--markers")
        .arg(&trc)
        .args(["--weight", "A=heavy"])
        .output()
        .expect("runs");
    let err = common::exited(&out, 2);
    assert!(err.contains("A: \"heavy\" is not a weight"), "{err}");

    let Some(d) = stride_lab::testdata::shared_data("opensim/gait2392") else {
        return;
    };
    let mot = common::scratch("ik", "walk_ik.mot");
    let errors = common::scratch("ik", "walk_marker_errors.sto");
    let out = common::stride()
        .arg("ik")
        .arg("--model")
        .arg(d.join("subject01_simbody.osim"))
        .arg("--trial")
        .arg(stride_lab::testdata::repo_root().join("trials/gait2392_subject01_walk1.toml"))
        .arg("-o")
        .arg(&mot)
        .arg("--marker-errors")
        .arg(&errors)
        .arg("--json")
        .output()
        .expect("runs");
    let summary: serde_json::Value =
        serde_json::from_str(&common::succeeded(&out)).expect("json summary");
    assert_eq!(summary["frames"].as_u64(), Some(151), "{summary}");
    let rms = summary["marker_error_rms_m"].as_f64().expect("rms");
    assert!(rms > 0.001 && rms < 0.02, "{summary}");
    let table = Table::read(&mot).expect("the written .mot reads back");
    assert_eq!(table.rows.len(), 151);
    assert!(table.in_degrees && table.column("knee_angle_r").is_some());
    let errors = Table::read(&errors).expect("the marker errors read back");
    let (rms_col, max_col) = (
        errors.column("marker_error_RMS").expect("RMS column"),
        errors.column("marker_error_max").expect("max column"),
    );
    assert_eq!(errors.rows.len(), 151);
    assert!(errors
        .rows
        .iter()
        .all(|r| r[rms_col] > 0.0 && r[rms_col] <= r[max_col] && r[max_col] < 0.2));
}
