//! `stride eval imu --trial`: kineticstoolkit's walk (`trials/kineticstoolkit_walk.toml`,
//! ../shared/data/real/kineticstoolkit_walk) — eight Delsys Trigno sensors inside the C3D, no
//! placement stated, the IMUs' clock about 150 ms behind the markers' (its README: found by
//! correlating each gyroscope with the CGM segments; sensors 1 and 3 on the left shank, 2 and 4
//! on the right shank, 5 and 7 on the left thigh, 6 and 8 on the right thigh) — through the
//! hub's fusion, placed and synchronised from the markers, calibrated from walking.

use stride_core::body::Segment;
use stride_eval::imu::evaluate_trial_imus;
use stride_lab::testdata::{repo_root, shared_data};

const PLACEMENT: [(&str, Segment); 8] = [
    ("Sensor 1", Segment::LeftLowerLeg),
    ("Sensor 2", Segment::RightLowerLeg),
    ("Sensor 3", Segment::LeftLowerLeg),
    ("Sensor 4", Segment::RightLowerLeg),
    ("Sensor 5", Segment::LeftUpperLeg),
    ("Sensor 6", Segment::RightUpperLeg),
    ("Sensor 7", Segment::LeftUpperLeg),
    ("Sensor 8", Segment::RightUpperLeg),
];

#[test]
fn delsys_sensors_are_placed_synchronised_and_give_the_cgm_knee() {
    if shared_data("real/kineticstoolkit_walk").is_none() {
        return;
    }
    let r = evaluate_trial_imus(&repo_root().join("trials/kineticstoolkit_walk.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let placed: Vec<(&str, Segment)> = r
        .placements
        .iter()
        .map(|p| (p.sensor.as_str(), p.segment))
        .collect();
    assert_eq!(
        placed, PLACEMENT,
        "each sensor on the segment its README finds"
    );
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    // The README's offset, from an independent reading of the same file: about 150 ms.
    assert!(
        (0.140..=0.160).contains(&r.time_offset_s),
        "offset {} s",
        r.time_offset_s
    );
    assert!(!r.absolute, "the file has no standing period");
    // Thighs and shanks only: no hip, ankle or ground reaction, said, not zeroed.
    let missing: Vec<&str> = r.not_estimated.iter().map(|(c, _)| c.as_str()).collect();
    assert_eq!(
        missing,
        [
            "hip_flexion",
            "ankle_flexion",
            "grf_vertical",
            "grf_ap",
            "grf_ml"
        ]
    );
    assert!(r.components.keys().all(|k| !missing.contains(&k.as_str())));
    assert_eq!(r.knees.len(), 8, "two thigh × two shank sensors per leg");
    // Measured (session 15): knee ρ 0.928–0.971 per pair, 0.956 over all; RMSD 3.4–6.4° with
    // the trial's mean knee flexion (28–30°) taken out.
    for k in &r.knees {
        assert!(
            k.rho >= 0.9 && k.rmsd_deg <= 7.0,
            "{} knee, thigh {} shank {}: ρ {} RMSD {}",
            k.side.name(),
            k.thigh,
            k.shank,
            k.rho,
            k.rmsd_deg
        );
    }
    let knee = r.components["knee_flexion"];
    assert!(knee.rho >= 0.95 && knee.rmsd <= 5.0, "{knee:?}");
    for i in &r.inclinations {
        assert!(
            i.rho >= 0.85,
            "{} on {}: ρ {}",
            i.sensor,
            i.segment.name(),
            i.rho
        );
    }
}

#[test]
fn a_sensor_given_to_the_wrong_segment_is_a_warning() {
    let Some(data) = shared_data("real/kineticstoolkit_walk") else {
        return;
    };
    let scratch = std::env::temp_dir().join(format!("stride-imu-trial-{}", std::process::id()));
    std::fs::create_dir_all(&scratch).expect("scratch");
    let trial = scratch.join("swapped.toml");
    std::fs::write(
        &trial,
        format!(
            "name = \"swapped\"\n[subject]\nmass_kg = 73.4\n[files]\nc3d = {:?}\n[imus.sensors]\n\"Sensor 1\" = \"right_shank\"\n\"Sensor 5\" = \"left_thigh\"\n",
            data.join("walk.c3d")
        ),
    )
    .expect("writes");
    let r = evaluate_trial_imus(&trial);
    let _ = std::fs::remove_dir_all(&scratch);
    let r = r.unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.placements[0].segment, Segment::RightLowerLeg, "as given");
    assert_eq!(r.placements[0].best, Segment::LeftLowerLeg);
    assert!(
        r.warnings.len() == 1 && r.warnings[0].contains("Sensor 1"),
        "{:?}",
        r.warnings
    );
}
