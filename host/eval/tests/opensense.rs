//! `stride eval imu --opensense` on OpenSense's own example (8 Xsens MTw, the Rajagopal model;
//! `../shared/data/real/opensense_xsens_walk` with OpenSim 4.6's results in `reference/`):
//! stride's orientation fit, done as OpenSense does it, against OpenSense's.

use stride_eval::imu::evaluate_opensense;
use stride_lab::testdata::shared_data;

#[test]
fn strides_fit_of_the_opensense_example_matches_opensenses_own() {
    let Some(dir) = shared_data("real/opensense_xsens_walk") else {
        return;
    };
    let r = evaluate_opensense(&dir, None).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.frames, 776, "the IK setup's 7.25–15 s at 100 Hz");
    // The heading correction OpenSense's IMUPlacer logged for the same data.
    let log = std::fs::read_to_string(dir.join("reference/imuplacer_log.txt")).expect("log");
    let logged: f64 = log
        .split("Heading correction computed to be ")
        .nth(1)
        .and_then(|s| s.split_whitespace().next())
        .and_then(|s| s.parse().ok())
        .expect("the logged heading");
    // (Its orientations went through a quaternion file first: a few 1e-5° apart.)
    assert!(
        (r.heading_deg - logged).abs() < 1e-3,
        "{} vs {logged}",
        r.heading_deg
    );
    // Issue 20's goals: hip, knee and ankle flexion within 2° RMS, every other coordinate the
    // IMUs move within 4°.
    assert!(r.agreement.len() >= 16, "{:?}", r.agreement);
    for c in &r.agreement {
        let flexion = ["hip_flexion", "knee_angle", "ankle_angle"]
            .iter()
            .any(|p| c.name.starts_with(p));
        let limit = if flexion { 2.0 } else { 4.0 };
        assert!(c.rms <= limit, "{}: {:.3}° RMS", c.name, c.rms);
    }
    // And no IMU fitted worse than OpenSense fits it, on average over the IMUs.
    let ours: f64 = r.imu_errors.iter().map(|e| e.stride_deg).sum::<f64>();
    let theirs: f64 = r
        .imu_errors
        .iter()
        .map(|e| e.opensense_deg.expect("OpenSense's error"))
        .sum::<f64>();
    assert_eq!(r.imu_errors.len(), 8);
    assert!(
        ours <= theirs + 1e-9,
        "stride {:.3}° vs OpenSense {:.3}° mean",
        ours / 8.0,
        theirs / 8.0
    );
}

#[test]
fn a_folder_without_opensense_settings_is_refused_naming_what_is_missing() {
    let dir = std::env::temp_dir().join(format!("stride-opensense-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let e = evaluate_opensense(&dir, None)
        .expect_err("empty folder")
        .to_string();
    let _ = std::fs::remove_dir_all(&dir);
    assert!(e.contains("XsensDataReaderSettings"), "{e}");
}
