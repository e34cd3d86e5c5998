//! The IMU channels of a real C3D: kineticstoolkit's walk (../shared/data/real/
//! kineticstoolkit_walk), eight Delsys Trigno sensors stored by Vicon Nexus as analog channels
//! at 2000 Hz beside 248 other channels, with no units. Its README gives what the file holds:
//! sensors 1–8 carry acc and gyro, 9–16 are zero, the magnetometers are all zero, acc in m/s²
//! (sensor Y along gravity), gyro in rad/s, about 148 Hz interpolated to 2000 Hz.

use stride_lab::formats::imu::c3d_imu;

#[test]
fn delsys_sensors_in_a_nexus_c3d_are_found_with_their_units() {
    let Some(dir) = stride_lab::testdata::shared_data("real/kineticstoolkit_walk") else {
        return;
    };
    let imus = c3d_imu::read(&dir.join("walk.c3d")).expect("reads the IMUs");
    let names: Vec<&str> = imus.iter().map(|s| s.sensor.as_str()).collect();
    assert_eq!(
        names,
        (1..=8).map(|n| format!("Sensor {n}")).collect::<Vec<_>>(),
        "sensors 1–8, in order"
    );
    let notes = imus[0].notes.join("; ");
    assert!(notes.contains("9, 10, 11, 12, 13, 14, 15, 16"), "{notes}");
    for s in &imus {
        assert_eq!(s.rate_hz, 2000.0);
        assert_eq!(s.time_s.len(), 4420);
        assert!(
            (s.time_s[0] - 1.52).abs() < 1e-9,
            "{}: t0 {}",
            s.sensor,
            s.time_s[0]
        );
        assert!(
            s.mag.is_none(),
            "{}: the zero magnetometer is left out",
            s.sensor
        );
        let notes = s.notes.join("; ");
        assert!(
            notes.contains("accelerations in m/s²"),
            "{}: {notes}",
            s.sensor
        );
        assert!(
            notes.contains("angular rates in rad/s"),
            "{}: {notes}",
            s.sensor
        );
        let native: f64 = notes
            .split("sampled at about ")
            .nth(1)
            .and_then(|r| r.split(' ').next())
            .and_then(|v| v.parse().ok())
            .unwrap_or_else(|| panic!("{}: no native rate in {notes}", s.sensor));
        assert!(
            (140.0..=156.0).contains(&native),
            "{}: {native} Hz",
            s.sensor
        );
        // Gravity along the sensor's −Y on average (README: mean Y −9.2 to −10.1).
        let acc = s.acc.as_ref().expect("acc");
        let mean_y = acc.iter().map(|a| a[1]).sum::<f64>() / acc.len() as f64;
        assert!(
            (-10.3..=-9.0).contains(&mean_y),
            "{}: mean y {mean_y}",
            s.sensor
        );
        let peak = s
            .gyr
            .as_ref()
            .expect("gyro")
            .iter()
            .map(|w| (w[0] * w[0] + w[1] * w[1] + w[2] * w[2]).sqrt())
            .fold(0.0, f64::max);
        assert!(
            (4.0..=9.0).contains(&peak),
            "{}: peak {peak} rad/s",
            s.sensor
        );
    }
}

#[test]
fn the_labs_own_model_angles_are_kept_in_degrees() {
    let Some(dir) = stride_lab::testdata::shared_data("real/kineticstoolkit_walk") else {
        return;
    };
    let rec = stride_lab::formats::c3d::read_c3d(&dir.join("walk.c3d")).expect("reads");
    let knee = rec.angles.get("LKneeAngles").expect("CGM2.1 knee angles");
    assert_eq!(knee.len(), rec.markers.time.len());
    let flex: Vec<f64> = knee.iter().flatten().map(|a| a[0]).collect();
    let (lo, hi) = flex
        .iter()
        .fold((f64::MAX, f64::MIN), |(l, h), v| (l.min(*v), h.max(*v)));
    // A walking knee in degrees: least flexion 10–15°, swing peak 55–70° (the file's own
    // values; in metres they would be a thousandth of that).
    assert!(
        (5.0..20.0).contains(&lo) && (50.0..75.0).contains(&hi),
        "{lo}..{hi}"
    );
    assert!(rec.angles.get("RHipAngles").is_some());
}
