//! `stride import imu` on a real recording: OpenSense's example (8 Xsens MTw, standing then
//! walking with turns; `../shared/data/real/opensense_xsens_walk`) imported with OpenSense's
//! own mapping and placer files, analysed by `stride analyze`, and its joint angles compared
//! with OpenSense's IMU IK of the same data on its own model (OpenSim 4.6, the dataset's
//! `reference/IKResults_full_trial`).

mod common;
use common::{exited, scratch, stride, succeeded};
use stride_lab::formats::storage::Table;

/// ρ and RMSD (degrees) of `ours` against `reference` over `t0..t1`, `sign` bringing ours
/// into the reference's convention.
fn agreement(
    ours: &Table,
    reference: &Table,
    column: &str,
    sign: f64,
    (t0, t1): (f64, f64),
) -> (f64, f64) {
    let (a, b) = (
        ours.column(column).expect(column),
        reference.column(column).expect(column),
    );
    let (mut x, mut y) = (Vec::new(), Vec::new());
    for (t, row) in reference.time.iter().zip(&reference.rows) {
        if *t < t0 || *t > t1 {
            continue;
        }
        // The nearest frame: the two clocks' times differ in the last digits.
        let k = ours
            .time
            .partition_point(|&s| s < *t)
            .min(ours.time.len() - 1);
        let k = if k > 0 && (ours.time[k - 1] - t).abs() < (ours.time[k] - t).abs() {
            k - 1
        } else {
            k
        };
        assert!((ours.time[k] - t).abs() < 1e-6, "no frame at {t}");
        x.push(ours.rows[k][a] * sign);
        y.push(row[b]);
    }
    let n = x.len() as f64;
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let cov: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let vx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
    let vy: f64 = y.iter().map(|b| (b - my) * (b - my)).sum();
    let rmsd = (x
        .iter()
        .zip(&y)
        .map(|(a, b)| (a - b) * (a - b))
        .sum::<f64>()
        / n)
        .sqrt();
    (cov / (vx * vy).sqrt(), rmsd)
}

/// `stride analyze` on the recording `rec` (into `out`), and its hip, knee and ankle flexion
/// against OpenSense's IMU IK of the same walk (5–24 s): ρ ≥ 0.97 and RMSD ≤ 4° each. The
/// built-in model flexes its knee negative, Rajagopal's positive.
fn analysis_follows_opensense(dir: &std::path::Path, rec: &std::path::Path, out: &std::path::Path) {
    succeeded(
        &stride()
            .arg("analyze")
            .arg(rec)
            .arg("--out")
            .arg(out)
            .output()
            .expect("runs"),
    );
    let ours = Table::read(out.join("model_coordinates.mot")).expect("coordinates");
    let reference = Table::read(
        dir.join("reference/IKResults_full_trial/ik_MT_012005D6_009-001_orientations.mot"),
    )
    .expect("OpenSense IK");
    for (column, sign) in [
        ("hip_flexion_r", 1.0),
        ("hip_flexion_l", 1.0),
        ("knee_angle_r", -1.0),
        ("knee_angle_l", -1.0),
        ("ankle_angle_r", 1.0),
        ("ankle_angle_l", 1.0),
    ] {
        let (rho, rmsd) = agreement(&ours, &reference, column, sign, (5.0, 24.0));
        assert!(
            rho >= 0.97 && rmsd <= 4.0,
            "{}: {column}: ρ {rho:.3}, RMSD {rmsd:.2}°",
            rec.display()
        );
    }
}

/// `stride import imu SOURCE [extra] --placer … --height 1.8 --mass 75.3` into a fresh
/// recording `<name>.rec`; its stdout, the recording and an analysis folder for it.
fn import_with_placer(
    dir: &std::path::Path,
    source: &std::path::Path,
    extra: &[&std::ffi::OsStr],
    name: &str,
) -> (String, std::path::PathBuf, std::path::PathBuf) {
    let rec = scratch("import-imu", &format!("{name}.rec"));
    let out = scratch("import-imu", &format!("{name}-analysis"));
    let _ = std::fs::remove_file(&rec);
    let _ = std::fs::remove_dir_all(&out);
    let imported = succeeded(
        &stride()
            .args(["import", "imu"])
            .arg(source)
            .args(extra)
            .arg("--placer")
            .arg(dir.join("myIMUPlacer_Setup.xml"))
            .args(["--height", "1.8", "--mass", "75.3", "-o"])
            .arg(&rec)
            .output()
            .expect("runs"),
    );
    (imported, rec, out)
}

#[test]
fn an_xsens_walk_imports_and_its_joint_angles_follow_opensense() {
    let Some(dir) = stride_lab::testdata::shared_data("real/opensense_xsens_walk") else {
        return;
    };
    let rec = scratch("import-imu", "xsens.rec");
    let out = scratch("import-imu", "analysis");
    let _ = std::fs::remove_dir_all(&out);
    let run = stride()
        .args(["import", "imu"])
        .arg(dir.join("IMUData"))
        .arg("--mapping")
        .arg(dir.join("myIMUMappings.xml"))
        .arg("--placer")
        .arg(dir.join("myIMUPlacer_Setup.xml"))
        .args(["--height", "1.8", "--mass", "75.3", "-o"])
        .arg(&rec)
        .output()
        .expect("runs");
    let imported = succeeded(&run);
    // The sensors are where the mapping says: no warning that the legs look swapped.
    let warned = String::from_utf8_lossy(&run.stderr);
    assert!(!warned.contains("swapped"), "{warned}");
    // The unequal files are cut to the span they share, and it is said.
    assert!(
        imported.contains("2432 frames at 100.00 Hz from 8 sensors"),
        "{imported}"
    );
    assert!(
        imported.contains("samples outside the span every sensor covers"),
        "{imported}"
    );
    assert!(
        imported.contains("no gyroscope in the source"),
        "{imported}"
    );
    analysis_follows_opensense(&dir, &rec, &out);
}

#[test]
fn shank_sensors_given_to_the_wrong_legs_are_a_warning() {
    let Some(dir) = stride_lab::testdata::shared_data("real/opensense_xsens_walk") else {
        return;
    };
    let rec = scratch("import-imu", "swapped.rec");
    let _ = std::fs::remove_file(&rec);
    let out = stride()
        .args(["import", "imu"])
        .arg(dir.join("IMUData"))
        .arg("--mapping")
        .arg(dir.join("myIMUMappings.xml"))
        .arg("--placer")
        .arg(dir.join("myIMUPlacer_Setup.xml"))
        // The mapping's tibia_r_imu and tibia_l_imu, each given to the other leg.
        .args([
            "--sensor",
            "00B4227D=tibia_l_imu",
            "--sensor",
            "00B421ED=tibia_r_imu",
        ])
        .args(["--height", "1.8", "-o"])
        .arg(&rec)
        .output()
        .expect("runs");
    succeeded(&out);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("right_lower_leg swings with the left_upper_leg")
            && err.contains("left_lower_leg swings with the right_upper_leg"),
        "{err}"
    );
}

#[test]
fn an_import_without_segments_or_heading_or_with_a_damaged_file_says_what_is_missing() {
    let Some(dir) = stride_lab::testdata::shared_data("real/opensense_xsens_walk") else {
        return;
    };
    let rec = scratch("import-imu", "refused.rec");
    let run = |extra: &[&str]| {
        stride()
            .args(["import", "imu"])
            .arg(dir.join("IMUData"))
            .args(extra)
            .args(["--height", "1.8", "-o"])
            .arg(&rec)
            .output()
            .expect("runs")
    };
    let err = exited(&run(&["--heading", "pelvis:z"]), 2);
    assert!(
        err.contains("--mapping") && err.contains("--sensor"),
        "{err}"
    );
    let mapping = dir.join("myIMUMappings.xml").display().to_string();
    let err = exited(&run(&["--mapping", &mapping]), 2);
    assert!(
        err.contains("--heading") && err.contains("--placer"),
        "{err}"
    );
    let err = exited(
        &run(&["--sensor", "00B42279=wing", "--heading", "pelvis:z"]),
        2,
    );
    assert!(err.contains("\"wing\""), "{err}");
    let err = exited(
        &run(&["--sensor", "FFFFFFFF=pelvis", "--heading", "pelvis:z"]),
        2,
    );
    assert!(err.contains("FFFFFFFF"), "{err}");
    assert!(!rec.exists());
    // A damaged export: the file and line are named, exit 3.
    let bad = scratch("import-imu", "bad");
    let _ = std::fs::remove_dir_all(&bad);
    std::fs::create_dir_all(&bad).expect("dir");
    let good = std::fs::read_to_string(dir.join("IMUData/MT_012005D6_009-001_00B42279.txt"))
        .expect("reads");
    let damaged: Vec<String> = good
        .lines()
        .enumerate()
        .map(|(i, l)| {
            if i == 20 {
                l.replace("\t9.", "\t9,")
            } else {
                l.to_string()
            }
        })
        .collect();
    std::fs::write(bad.join("MT_x_00B42279.txt"), damaged.join("\n")).expect("writes");
    let out = stride()
        .args(["import", "imu"])
        .arg(&bad)
        .args([
            "--sensor",
            "00B42279=pelvis",
            "--heading",
            "pelvis:z",
            "--height",
            "1.8",
            "-o",
        ])
        .arg(&rec)
        .output()
        .expect("runs");
    let err = exited(&out, 3);
    assert!(
        err.contains("MT_x_00B42279.txt:21") && err.contains("Acc_X"),
        "{err}"
    );
}

#[test]
fn opensenses_orientations_file_imports_to_the_same_segments_as_the_exports() {
    // The dataset's reference/…_orientations.sto is what OpenSim's XsensDataReader made of the
    // same exports (cut to 2432 rows): imported with the placer's rotation (its Z up), its
    // segments must stand as the exports' import stands them, to the quaternions' rounding.
    let Some(dir) = stride_lab::testdata::shared_data("real/opensense_xsens_walk") else {
        return;
    };
    let import =
        |source: std::path::PathBuf, options: &[(&str, std::path::PathBuf)], name: &str| {
            let rec = scratch("import-imu", name);
            let mut cmd = stride();
            cmd.args(["import", "imu"]).arg(source);
            for (flag, path) in options {
                cmd.arg(flag).arg(path);
            }
            succeeded(
                &cmd.args(["--height", "1.8", "-o"])
                    .arg(&rec)
                    .output()
                    .expect("runs"),
            );
            stride_host::recording::Recording::open(&rec).expect("reads")
        };
    let placer = ("--placer", dir.join("myIMUPlacer_Setup.xml"));
    let mapping = ("--mapping", dir.join("myIMUMappings.xml"));
    let exports = import(
        dir.join("IMUData"),
        &[mapping, placer.clone()],
        "exports.rec",
    );
    let sto = import(
        dir.join("reference/MT_012005D6_009-001_orientations.sto"),
        &[placer],
        "sto.rec",
    );
    let (a, b) = (&exports.decoded.frames, &sto.decoded.frames);
    assert_eq!(a.len(), b.len());
    let mut worst = 0.0f32;
    for (fa, fb) in a.iter().zip(b) {
        for s in [0usize, 11, 12, 13, 14, 15, 16, 1] {
            let d = fa.segments[s]
                .orientation
                .angle_to(fb.segments[s].orientation);
            worst = worst.max(d);
        }
    }
    assert!(worst < 2e-3, "segments differ by up to {worst} rad");
}

/// OpenSense's walk as a system that exports raw samples would give it: each sensor's
/// accelerometer (real) and a gyroscope made from the Xsens orientations' sample-to-sample
/// rotation (the exports have none), in one CSV with a sensor map — imported through the hub's
/// own fusion (6D, no magnetometer) instead of Xsens' orientations.
#[test]
fn raw_samples_import_through_the_hubs_fusion_and_follow_opensense() {
    let Some(dir) = stride_lab::testdata::shared_data("real/opensense_xsens_walk") else {
        return;
    };
    let series = stride_lab::formats::imu::xsens_folder::read(&dir.join("IMUData"), None)
        .expect("reads the exports");
    let mappings = stride_msk::opensense::XsensMappings::from_file(&dir.join("myIMUMappings.xml"))
        .expect("mapping");
    let frame_of = |id: &str| {
        mappings
            .sensors
            .iter()
            .find(|(name, _)| name.trim_start_matches('_') == id)
            .map(|(_, f)| f.clone())
            .unwrap_or_else(|| panic!("no frame for {id}"))
    };
    // One time base: the span every file covers, at 100 Hz.
    let t0 = series.iter().map(|s| s.time_s[0]).fold(f64::MIN, f64::max);
    let t1 = series
        .iter()
        .map(|s| s.time_s[s.time_s.len() - 1])
        .fold(f64::MAX, f64::min);
    let n = ((t1 - t0) * 100.0).floor() as usize;
    let mut header = vec!["time".to_string()];
    let mut columns: Vec<Vec<f64>> = vec![(0..n).map(|k| t0 + k as f64 / 100.0).collect()];
    let mut map = String::from("time = \"time\"\ntime_unit = \"s\"\n");
    for s in &series {
        let frame = frame_of(&s.sensor);
        let k0 = s.time_s.partition_point(|t| *t < t0 - 1e-6);
        let q = s.orientation.as_ref().expect("orientations");
        let acc = s.acc.as_ref().expect("acc");
        let rot = |k: usize| {
            nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                q[k][0], q[k][1], q[k][2], q[k][3],
            ))
        };
        let mut cols: Vec<Vec<f64>> = vec![Vec::new(); 6];
        for (k, f) in acc.iter().enumerate().skip(k0).take(n) {
            let (a, b) = (k.saturating_sub(1).max(k0), (k + 1).min(k0 + n - 1));
            let w = (rot(a).inverse() * rot(b)).scaled_axis() / ((b - a) as f64 / 100.0);
            for i in 0..3 {
                cols[i].push(f[i]);
                cols[3 + i].push(w[i]);
            }
        }
        for (c, name) in cols
            .into_iter()
            .zip(["acc_x", "acc_y", "acc_z", "gyr_x", "gyr_y", "gyr_z"])
        {
            header.push(format!("{frame}/{name}"));
            columns.push(c);
        }
        map += &format!(
            "[sensors.{frame}]\nacc = [\"{frame}/acc_x\", \"{frame}/acc_y\", \"{frame}/acc_z\"]\nacc_unit = \"m/s2\"\ngyr = [\"{frame}/gyr_x\", \"{frame}/gyr_y\", \"{frame}/gyr_z\"]\ngyr_unit = \"rad/s\"\n"
        );
    }
    let mut csv = header.join(",") + "\n";
    for k in 0..n {
        let row: Vec<String> = columns.iter().map(|c| format!("{:.6}", c[k])).collect();
        csv += &(row.join(",") + "\n");
    }
    let csv_path = scratch("import-imu", "raw.csv");
    let map_path = scratch("import-imu", "raw_map.toml");
    std::fs::write(&csv_path, csv).expect("writes the CSV");
    std::fs::write(&map_path, map).expect("writes the map");
    let (imported, rec, out) = import_with_placer(
        &dir,
        &csv_path,
        &["--map".as_ref(), map_path.as_os_str()],
        "raw",
    );
    assert!(
        imported.contains("fused by the hub's filter")
            && imported.contains("0 of 8 sensors with a magnetometer"),
        "{imported}"
    );
    // Without a magnetometer each sensor's heading comes from the gait, every one of them.
    assert_eq!(
        imported.matches("heading from the gait").count(),
        7,
        "{imported}"
    );
    analysis_follows_opensense(&dir, &rec, &out);
}

/// OpenSense's walk written as an Xsens MVN export (`.mvnx`: each sensor's orientation and free
/// acceleration per frame, the sensors named by their segments, MVN's calibration poses first)
/// imports through the MVNX reader to the same joint angles as the MT Manager exports.
#[test]
fn an_mvnx_export_of_the_walk_imports_and_follows_opensense() {
    let Some(dir) = stride_lab::testdata::shared_data("real/opensense_xsens_walk") else {
        return;
    };
    let series = stride_lab::formats::imu::xsens_folder::read(&dir.join("IMUData"), None)
        .expect("reads the exports");
    let mappings = stride_msk::opensense::XsensMappings::from_file(&dir.join("myIMUMappings.xml"))
        .expect("mapping");
    let mvn_label = |id: &str| {
        let frame = &mappings
            .sensors
            .iter()
            .find(|(name, _)| name.trim_start_matches('_') == id)
            .expect("mapped")
            .1;
        match frame.as_str() {
            "pelvis_imu" => "Pelvis",
            "torso_imu" => "T8",
            "femur_r_imu" => "RightUpperLeg",
            "tibia_r_imu" => "RightLowerLeg",
            "calcn_r_imu" => "RightFoot",
            "femur_l_imu" => "LeftUpperLeg",
            "tibia_l_imu" => "LeftLowerLeg",
            "calcn_l_imu" => "LeftFoot",
            other => panic!("{other}"),
        }
    };
    let t0 = series.iter().map(|s| s.time_s[0]).fold(f64::MIN, f64::max);
    let t1 = series
        .iter()
        .map(|s| s.time_s[s.time_s.len() - 1])
        .fold(f64::MAX, f64::min);
    let n = ((t1 - t0) * 100.0).floor() as usize;
    let mut xml = String::from(
        "<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n<mvnx version=\"4\">\n<subject label=\"opensense\" frameRate=\"100\">\n<sensors>\n",
    );
    for s in &series {
        xml += &format!("<sensor label=\"{}\"/>\n", mvn_label(&s.sensor));
    }
    xml += "</sensors>\n<frames>\n<frame time=\"0\" index=\"\" type=\"identity\"></frame>\n";
    for k in 0..n {
        let (mut q, mut a) = (String::new(), String::new());
        for s in &series {
            let j = s.time_s.partition_point(|t| *t < t0 - 1e-6) + k;
            let o = s.orientation.as_ref().expect("orientation")[j];
            let r = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                o[0], o[1], o[2], o[3],
            ));
            let f = s.acc.as_ref().expect("acc")[j];
            let free = r * nalgebra::Vector3::new(f[0], f[1], f[2])
                - nalgebra::Vector3::new(0.0, 0.0, 9.80665);
            q += &format!("{} {} {} {} ", o[0], o[1], o[2], o[3]);
            a += &format!("{} {} {} ", free.x, free.y, free.z);
        }
        xml += &format!(
            "<frame time=\"{}\" index=\"{k}\" type=\"normal\">\n<sensorFreeAcceleration>{a}</sensorFreeAcceleration>\n<sensorOrientation>{q}</sensorOrientation>\n</frame>\n",
            k * 10
        );
    }
    xml += "</frames>\n</subject>\n</mvnx>\n";
    let path = scratch("import-imu", "walk.mvnx");
    std::fs::write(&path, xml).expect("writes the MVNX");
    let (imported, rec, out) = import_with_placer(&dir, &path, &[], "mvnx");
    assert!(imported.contains("from 8 sensors"), "{imported}");
    assert!(!imported.contains("fused by the hub"), "{imported}");
    analysis_follows_opensense(&dir, &rec, &out);
}

/// `stride eval imu --trial … --json`: the components as `eval kinetics` names them, what the
/// sensor set cannot estimate listed apart (never zeros), the placements and the clock.
#[test]
fn eval_imu_trial_writes_the_json_the_issue_names() {
    if stride_lab::testdata::shared_data("real/kineticstoolkit_walk").is_none() {
        return;
    }
    let json = scratch("import-imu", "kt.json");
    let _ = std::fs::remove_file(&json);
    succeeded(
        &stride()
            .args(["eval", "imu", "--trial"])
            .arg(stride_lab::testdata::repo_root().join("trials/kineticstoolkit_walk.toml"))
            .arg("--json")
            .arg(&json)
            .output()
            .expect("runs"),
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).expect("written")).expect("JSON");
    let rho = v["components"]["knee_flexion"]["rho"]
        .as_f64()
        .expect("knee ρ");
    assert!(rho >= 0.95, "{rho}");
    assert!(
        v["components"].get("grf_vertical").is_none(),
        "absent, not zero"
    );
    assert!(v["not_estimated"]["grf_vertical"].is_string());
    assert_eq!(v["placements"].as_array().map(Vec::len), Some(8));
    let offset = v["time_offset_s"].as_f64().expect("offset");
    assert!((0.14..=0.16).contains(&offset), "{offset}");
}
