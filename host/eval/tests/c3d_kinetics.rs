//! `eval kinetics` on a C3D walk that brings no IK and no ExternalLoads file (OpenSim's
//! walking5 as a minimal trial file): the reference run's kinematics are stride's marker IK on
//! the built-in model with the trial's markers placed from the segments rebuilt from them, and
//! its measured loads are the plates as given to the feet.

use stride_eval::kinetics::{evaluate_trial, EvalChoices};
use stride_eval::trial::LoadedTrial;
use stride_lab::testdata::{repo_root, shared_data};

#[test]
fn a_c3d_walk_without_ik_or_external_loads_gets_a_reference_from_its_markers_and_plates() {
    if shared_data("real/opensim_core_walking_c3d").is_none() {
        return;
    }
    let trial = LoadedTrial::load(&repo_root().join("trials/opensim_walking5.toml"))
        .unwrap_or_else(|e| panic!("{e}"));
    let opts = stride_host::kinetics::KineticsOptions::default();
    let r = evaluate_trial(&trial, None, 1, &opts, &EvalChoices::default())
        .unwrap_or_else(|e| panic!("{e}"));
    assert!(
        r.reference_kinematics.contains(
            "placed on its bodies from the pose of the segments rebuilt from the markers"
        ),
        "{}",
        r.reference_kinematics
    );
    // "marker error RMS 6.9 mm": the placed markers fit the motion they were placed from.
    let rms: f64 = r
        .reference_kinematics
        .split("marker error RMS ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .and_then(|s| s.parse().ok())
        .expect("the IK's marker error");
    assert!(rms < 10.0, "marker error RMS {rms} mm");
    assert!(
        r.report
            .notes
            .iter()
            .any(|n| n.contains("the plates as given to the feet, applied to calcn_r and calcn_l")),
        "{:?}",
        r.report.notes
    );
    // The IMU-driven model's joint angles against the reference's (issue 19's median goal).
    for name in ["hip_flexion", "knee_flexion", "ankle_flexion"] {
        let c = r
            .report
            .components
            .iter()
            .find(|c| c.name == name)
            .expect(name);
        assert!(
            c.agreement.rho >= 0.95 && c.agreement.rmsd <= 4.0,
            "{name}: {:?}",
            c.agreement
        );
    }
    // The reference's loads are the plates compared against: with its residuals put back, the
    // contact model on the optical motion gives the plates' vertical force again. Loads put on
    // the wrong foot, at the wrong time or in another frame would not.
    let (_, v) = r
        .optical_predicted_consistent
        .iter()
        .find(|(n, _)| *n == "grf_vertical")
        .expect("grf_vertical");
    assert!(v.rho >= 0.98 && v.rmsd <= 6.0, "{v:?}");
}
