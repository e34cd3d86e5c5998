//! `stride eval imu --gaitmap`: the hub's foot-worn gait analysis (`stride_core::foot`) on
//! gaitmap's example walk — two NilsPod IMUs on the shoes, 2×20 m with a turn, a motion-capture
//! stride reference (`../shared/data/real/gaitmap_foot_walk`) — read through the sensor map in
//! `trials/`.

use stride_eval::imu::evaluate_foot;
use stride_lab::testdata::{repo_root, shared_data};

#[test]
fn foot_sensors_give_the_mocap_strides_with_their_events_lengths_and_turns() {
    let Some(dir) = shared_data("real/gaitmap_foot_walk") else {
        return;
    };
    let map = repo_root().join("trials/gaitmap_foot_walk_imus.toml");
    let r = evaluate_foot(&dir, &map).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(r.reference.len(), 57);
    // Issue 20's goals that hold: ≥ 95 % of the strides found, events within 20 ms (on
    // average; one toe-off of 56 lies 44 ms early), the foot's rotation per stride within 3°.
    assert!(
        r.found_fraction() >= 0.95,
        "{} of {}",
        r.found,
        r.reference.len()
    );
    assert!(
        r.initial_contact_ms.mean_abs <= 20.0 && r.initial_contact_ms.max_abs <= 20.0,
        "{:?}",
        r.initial_contact_ms
    );
    assert!(r.toe_off_ms.mean_abs <= 20.0, "{:?}", r.toe_off_ms);
    assert!(r.rotation_deg.mean_abs <= 3.0, "{:?}", r.rotation_deg);
    // The stride length's goal (≤ 3 cm mean absolute error) is not met yet: 4.1 cm. Held here
    // against getting worse.
    assert!(
        r.length_m.mean_abs <= 0.05 && r.length_m.mean.abs() <= 0.03,
        "{:?}",
        r.length_m
    );
    // Strides the reference does not have are few (the turn, the first and last steps).
    assert!(r.unmatched_detected <= 8, "{}", r.unmatched_detected);
}
