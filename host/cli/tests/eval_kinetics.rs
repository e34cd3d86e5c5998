//! `stride eval kinetics` on OpenSim's gait2392 walk (../shared/data): the IMU-driven model with
//! contact-predicted GRF&M against the optical model with force plates.

use std::path::PathBuf;

fn trial() -> Option<PathBuf> {
    stride_lab::testdata::shared_data("opensim/gait2392")?;
    Some(stride_lab::testdata::repo_root().join("trials/gait2392_subject01_walk1.toml"))
}

/// The trial written to a scratch folder as `name`, its paths made absolute and the lines
/// starting with `drop` left out.
fn trial_without(trial: &std::path::Path, drop: &str, name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stride-kin-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let root = trial.parent().expect("dir").display().to_string();
    let edited: String = std::fs::read_to_string(trial)
        .expect("reads")
        .lines()
        .filter(|l| !l.starts_with(drop))
        .map(|l| l.replace("\"../../", &format!("\"{root}/../../")))
        .collect::<Vec<_>>()
        .join("\n");
    let path = dir.join(name);
    std::fs::write(&path, edited).expect("writes");
    path
}

/// A component's agreement in a report (GRF&M, joint angles and reactions alike).
fn component(
    r: &stride_eval::kinetics::KineticsReport,
    name: &str,
) -> stride_lab::metrics::Agreement {
    r.report
        .components
        .iter()
        .find(|c| c.name == name)
        .map(|c| c.agreement)
        .unwrap_or_else(|| panic!("no component {name}"))
}

#[test]
fn imu_driven_kinetics_on_subject01_walk1_meet_the_issues_goals() {
    let Some(trial) = trial() else { return };
    let opts = stride_host::kinetics::KineticsOptions::default();
    let r = stride_eval::kinetics::evaluate(&trial, None, 1, &opts).expect("evaluates");
    let get = |name: &str| component(&r, name);
    assert_eq!(r.report.stances, 2);
    // The checks stay quiet: both feet carry their stances, standing on the contact floor, and
    // the plates carry the subject's weight over their two full gait cycles.
    let checks = &r.report.checks;
    assert!(checks.warnings.is_empty(), "{:?}", checks.warnings);
    assert!(checks.not_checked.is_empty(), "{:?}", checks.not_checked);
    assert_eq!(r.predicted.sole_clearance.len(), r.predicted.times.len());
    let v = get("grf_vertical");
    assert!(v.rho >= 0.99 && v.rmsd <= 6.0, "vertical {v:?}");
    let ap = get("grf_ap");
    assert!(ap.rho >= 0.95 && ap.rmsd <= 4.0, "AP {ap:?}");
    let ml = get("grf_ml");
    assert!(ml.rho >= 0.85 && ml.rmsd <= 2.0, "ML {ml:?}");
    let sag = get("grm_sagittal");
    assert!(sag.rho >= 0.95, "sagittal GRM {sag:?}");
    let knee = get("knee_force_pd");
    assert!(knee.rho >= 0.93, "knee proximodistal {knee:?}");
    let hip = get("hip_force_pd");
    assert!(hip.rho >= 0.93, "hip proximodistal {hip:?}");
    // Every joint component is there and compared over both stances.
    for name in [
        "ankle_force_ap",
        "ankle_moment_plantar_flexion",
        "knee_moment_flexion",
        "hip_moment_external_rotation",
    ] {
        assert_eq!(get(name).curves, 2, "{name}");
    }
    // The joint angles within the seed's RMSD; the ankle's ρ below the hip's and knee's, as
    // it takes the foot's whole turn with the subtalar held.
    for (name, rho, rmsd) in [("hip_flexion", 0.99, 5.7), ("ankle_flexion", 0.88, 4.1)] {
        let a = get(name);
        assert!(a.rho >= rho && a.rmsd <= rmsd, "{name} {a:?}");
    }
    // The knee's RMSD sits at the seed's 4.4° and moves with the sensors' noise: seeds 1–7 read
    // 4.42, 4.35, 4.53, 4.58, 4.56, 4.57, 4.52° (mean 4.50; before the walk-in's joins were
    // made smooth and it was lengthened to 10 s: 4.47, 4.44, 4.22, 4.23, 4.58, 4.81, 4.21, mean
    // 4.42). Most of it is a constant offset (knee_angle_r +3.4°, knee_angle_l +5.3° against the
    // optical IK): the N-pose registration takes the model's default pose for the calibration
    // pose, as OpenSense does. So the test holds the knee at the seed's figure within that noise
    // (the mean of seeds 1–3 within 0.1° of 4.4°), each ρ ≥ 0.99; docs/results/kinetics.md
    // gives the seven seeds.
    let knees: Vec<_> = [2, 3]
        .iter()
        .map(|&seed| {
            let r = stride_eval::kinetics::evaluate(&trial, None, seed, &opts).expect("evaluates");
            component(&r, "knee_flexion")
        })
        .chain([get("knee_flexion")])
        .collect();
    let mean = knees.iter().map(|a| a.rmsd).sum::<f64>() / knees.len() as f64;
    assert!(
        mean <= 4.5 && knees.iter().all(|a| a.rho >= 0.99),
        "knee flexion over three seeds: mean RMSD {mean:.2}, {knees:?}"
    );
    // With the seed's on/off activation the predicted load reaches the landing heel before
    // the plates see it (the heel is slower than 1.2 m/s some 20 ms before contact, on the
    // markers too), and leaves the trailing toes after; the signed means say which way.
    let by_force = r
        .events
        .iter()
        .find(|e| e.source == "predicted force")
        .expect("events from the predicted force");
    assert_eq!(by_force.stances, 2);
    assert!(
        by_force.heel_strike_bias_ms < -5.0 && by_force.toe_off_bias_ms > 0.0,
        "{by_force:?}"
    );
    assert!(by_force.heel_strike_bias_ms.abs() <= by_force.heel_strike_ms + 1e-9);
    // On the model's own feet the trailing foot's predicted centre of pressure lies behind the
    // plates' (pulled back towards its ankle), the leading foot's in front.
    let cop = r.cop_carried.expect("the carried plates' run");
    assert!(cop.frames.iter().all(|&n| n > 50), "{cop:?}");
    assert!(
        cop.phases[1][0] < -0.02 && cop.phases[2][0] > 0.0,
        "{cop:?}"
    );
    assert!(
        cop.phases.iter().all(|p| p[1] < 0.1 && p[3] < 0.1),
        "{cop:?}"
    );
    // In single support the reference run needs a pitching residual the prediction does not:
    // the model's own balance is off the plates' (subject01: −13 N·m against ±2).
    let tilt = |v: &[(String, f64)]| {
        v.iter()
            .find(|(n, _)| n == "pelvis_tilt")
            .map(|(_, x)| *x)
            .expect("pelvis_tilt residual")
    };
    let (p_tilt, r_tilt) = (
        tilt(&r.single_support_residuals),
        tilt(&r.reference_single_support_residuals),
    );
    assert!(r_tilt < -8.0 && p_tilt.abs() < 5.0, "{p_tilt} / {r_tilt}");
    // The IMU-driven motion with the plates carried by its feet: registered from the N-pose
    // alone its torso leans back and its balance is further off the plates than the
    // reference's; registering the pelvis and torso to the model's markers (the default)
    // brings it within a third of that.
    let lr_tilt = tilt(&r.carried_single_support_residuals);
    let mut n_pose = opts.clone();
    n_pose.landmark_registration = false;
    let np = stride_eval::kinetics::evaluate(&trial, None, 1, &n_pose).expect("evaluates");
    let c_tilt = tilt(&np.carried_single_support_residuals);
    assert!(c_tilt < r_tilt, "{c_tilt} against the reference's {r_tilt}");
    assert!(
        lr_tilt.abs() < c_tilt.abs() / 3.0,
        "{lr_tilt} with landmark registration, {c_tilt} without"
    );
    // Along the foot the plates' centre of pressure rolls from the heel to the forefoot; the
    // prediction's stays within the sole and shorter at the front (what limits the hip).
    let along = r.cop_along.expect("the carried plates' run");
    assert!(along.frames > 400, "{along:?}");
    assert!(
        along.carried[0] < 0.1 && along.carried[2] > 0.8,
        "the plates' roll-over: {along:?}"
    );
    assert!(
        along.predicted.windows(2).all(|w| w[0] <= w[1])
            && along.predicted[0] > 0.0
            && along.predicted[2] < along.carried[2],
        "{along:?}"
    );
    // The same contact model on the optical motion (OMC-PGRF) reaches the seed's own
    // optical-driven figures (vertical 0.99 / 5.9 %BW, AP 0.96 / 3.7 %BW) and its hip PD is
    // closer to the reference than the IMU-driven one: the motion's share of the error.
    let optical = |name: &str| {
        r.optical_predicted
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, a)| *a)
            .expect(name)
    };
    assert_eq!(r.optical_predicted.len(), 9, "{:?}", r.optical_predicted);
    // subject01 walks on a treadmill: the optical stance feet ride its belt backwards, and
    // that run takes its contact speeds against it.
    assert!(r.ik_model, "the trial's own model");
    let belt = r.optical_floor_velocity;
    assert!(
        belt.x < -0.9 && belt.x > -1.4 && belt.z.abs() < 0.1,
        "{belt:?}"
    );
    let ov = optical("grf_vertical");
    assert!(ov.rho >= 0.985 && ov.rmsd <= 5.9, "optical vertical {ov:?}");
    let oap = optical("grf_ap");
    assert!(oap.rho >= 0.96 && oap.rmsd <= 3.7, "optical AP {oap:?}");
    assert!(
        optical("hip_force_pd").rho >= 0.9,
        "{:?}",
        r.optical_predicted
    );
    // The contact forces held continuous across frames (the default, over the 6 Hz filter's
    // time constant) against the seed's per-frame criterion: the hand-over between the feet
    // follows the plates more closely, on the IMU motion and the optical one alike.
    let mut per_frame = stride_host::kinetics::KineticsOptions::default();
    assert!(per_frame.contact.continuity_s.is_some());
    per_frame.contact.continuity_s = None;
    let c = stride_eval::kinetics::evaluate(&trial, None, 1, &per_frame).expect("evaluates");
    for name in ["grf_ap", "grf_vertical", "knee_force_pd", "hip_force_pd"] {
        let (held, seed) = (get(name), component(&c, name));
        assert!(
            held.rho > seed.rho && held.rmsd < seed.rmsd,
            "{name}: {held:?} vs {seed:?}"
        );
    }
    let seed_optical = c
        .optical_predicted
        .iter()
        .find(|(n, _)| *n == "hip_force_pd")
        .map(|(_, a)| *a)
        .expect("optical hip");
    assert!(optical("hip_force_pd").rho > seed_optical.rho);
    // With the reference run's pelvis residuals applied as known loads, the contact model on
    // the optical motion comes much closer on the hip and the ML force: most of what it loses
    // there is the plates' disagreement with the model's dynamics, not the contact model.
    let consistent = |name: &str| {
        r.optical_predicted_consistent
            .iter()
            .find(|(n, _)| *n == name)
            .map(|(_, a)| *a)
            .expect(name)
    };
    assert_eq!(r.optical_predicted_consistent.len(), 9);
    for name in ["hip_force_pd", "grf_ml"] {
        assert!(
            consistent(name).rho > optical(name).rho + 0.02,
            "{name}: {:?} vs {:?}",
            consistent(name),
            optical(name)
        );
    }
    // The bounded residuals balance most of the trial; the rest is reported, not hidden. (With
    // the subtalar held, the foot's roll goes to the hip, and a fifth of the frames need more
    // than 10 N / 10 N·m, mostly in the frontal plane: with it fitted, a twentieth.)
    assert!(
        r.residual_frames < r.trial_frames / 4,
        "{} of {}",
        r.residual_frames,
        r.trial_frames
    );
    assert!(r.predicted.failures.len() >= r.residual_frames);
    // The joint forces taken apart: the predicted ground reaction's own term follows the plates'
    // closely at every joint and the motion's term is small, so what is left of the hip's error
    // is in the recruited muscles (both stances, every phase reported).
    let joints: Vec<&str> = r.pd_breakdown.iter().map(|b| b.joint).collect();
    assert_eq!(joints, ["ankle", "knee", "hip"]);
    for b in &r.pd_breakdown {
        let [(_, inertia), (_, ground), (_, muscles)] = &b.sources;
        assert_eq!((inertia.curves, ground.curves, muscles.curves), (2, 2, 2));
        assert!(
            ground.rho >= 0.98 && ground.rmsd <= 8.0,
            "{}: ground {ground:?}",
            b.joint
        );
        assert!(inertia.rmsd <= 2.0, "{}: inertia {inertia:?}", b.joint);
        assert!(muscles.rmsd > ground.rmsd, "{}: {b:?}", b.joint);
        assert!(
            b.rmsd_double.is_finite() && b.rmsd_single.is_finite(),
            "{b:?}"
        );
        // The reference in place of the prediction over any one phase brings the joint closer
        // to it: each phase carries part of the error (in ρ too at the hip, whose error is
        // spread over all three; the ankle's terminal double support is right in shape).
        let own = get(&format!("{}_force_pd", b.joint));
        for (phase, a) in &b.with_reference {
            assert!(
                a.rmsd < own.rmsd && (b.joint != "hip" || a.rho > own.rho),
                "{} {phase}: {a:?} vs {own:?}",
                b.joint
            );
        }
    }
}

#[test]
fn the_built_in_model_driven_by_the_imus_beats_the_seeds_predicted_ground_reaction() {
    let Some(trial) = trial() else { return };
    let opts = stride_host::kinetics::KineticsOptions::default();
    let builtin = std::path::Path::new("builtin");
    let r = stride_eval::kinetics::evaluate(&trial, Some(builtin), 1, &opts).expect("evaluates");
    assert_eq!(r.model, "built-in lower-limb model");
    // The optical IK was solved for gait2392 and the built-in model carries no markers: the
    // reference is stride's IK with the trial's markers placed on the model's bodies.
    assert!(
        r.ik_model
            && r.reference_kinematics
                .contains("markers placed on its bodies"),
        "{}",
        r.reference_kinematics
    );
    let get = |name: &str| component(&r, name);
    // The seed's IMC-PGRF figures (Karatsidis et al., Table 2): vertical 0.97 / 9.3 %BW, AP
    // 0.91 / 5.5, ML 0.80 / 2.1, sagittal GRM 0.91.
    let v = get("grf_vertical");
    assert!(v.rho >= 0.97 && v.rmsd <= 9.3, "vertical {v:?}");
    let ap = get("grf_ap");
    assert!(ap.rho >= 0.91 && ap.rmsd <= 5.5, "AP {ap:?}");
    let ml = get("grf_ml");
    assert!(ml.rho >= 0.80 && ml.rmsd <= 2.1, "ML {ml:?}");
    assert!(get("grm_sagittal").rho >= 0.91);
    // Against the gait2392 IK borrowed by coordinate name, whose feet miss the plates on this
    // model, the ankle's and knee's reactions agree far less: the placed markers put the
    // reference's feet where the plates are.
    let choices = stride_eval::kinetics::EvalChoices {
        reference_ik: stride_eval::kinetics::ReferenceIk::Trial,
        ..Default::default()
    };
    let borrowed = stride_eval::kinetics::evaluate_with(&trial, Some(builtin), 1, &opts, &choices)
        .expect("evaluates");
    assert!(!borrowed.ik_model);
    for name in ["ankle_force_pd", "knee_force_pd"] {
        let (placed, by_name) = (get(name), component(&borrowed, name));
        assert!(
            placed.rho > by_name.rho,
            "{name}: {placed:?} vs {by_name:?}"
        );
    }
    assert!(
        r.residual_frames < r.trial_frames / 10,
        "{} of {}",
        r.residual_frames,
        r.trial_frames
    );
}

#[test]
fn without_external_loads_the_plates_given_to_the_feet_load_the_same_bodies_alike() {
    // subject01's ExternalLoads puts its two force sets on calcn_r and calcn_l, in ground; the
    // plates as the trial's [feet] give them to the feet must load the model the same way (the
    // loads a C3D trial's reference run gets, having no ExternalLoads file).
    let Some(trial) = trial() else { return };
    let path = trial_without(&trial, "external_loads", "no_loads.toml");
    let loaded = stride_eval::trial::LoadedTrial::load(&path).expect("loads");
    let model = stride_msk::model::Model::from_file(
        trial
            .parent()
            .expect("dir")
            .join("../../shared/data/opensim/gait2392/subject01_simbody.osim"),
    )
    .expect("model");
    let (plates, note) =
        stride_eval::kinetics::plate_loads::from_plates(&loaded, &model).expect("plate loads");
    assert!(note.contains("calcn_r and calcn_l"), "{note}");
    let file = stride_msk::external::ExternalLoads::from_file(
        trial
            .parent()
            .expect("dir")
            .join("../../shared/data/opensim/gait2392/subject01_walk1_grf.xml"),
        &model,
    )
    .expect("external loads");
    let mut poses = Vec::new();
    stride_msk::kinematics::body_poses(&model, &model.default_q(), &mut poses);
    let (mut a, mut b) = (Vec::new(), Vec::new());
    let mut loaded_frames = 0;
    for k in 0..200 {
        let t = 0.5 + k as f64 * 0.0075;
        plates.at(t, &poses, &mut a);
        file.at(t, &poses, &mut b);
        assert_eq!(a.len(), 2, "{t}");
        for load in &a {
            let other = b.iter().find(|l| l.body == load.body).expect("same bodies");
            assert!((load.force - other.force).norm() < 1e-6, "{t}: force");
            // Where the foot is loaded, the point and free moment are the file's; unloaded, the
            // point is held (the file's own there is arbitrary) and the force is near zero.
            if load.force.y > 50.0 {
                loaded_frames += 1;
                assert!((load.point - other.point).norm() < 1e-6, "{t}: point");
                // The plates' free moment is about the vertical; the file's few tenths of a
                // newton-metre about the horizontal axes are not carried.
                assert!(
                    (load.torque.y - other.torque.y).abs() < 1e-6,
                    "{t}: free moment"
                );
                assert!(load.torque.x == 0.0 && load.torque.z == 0.0);
                assert!(other.torque.xz().norm() < 2.0, "{t}: {}", other.torque);
            }
        }
    }
    assert!(loaded_frames > 150, "{loaded_frames} loaded frames");
}

#[test]
fn the_ceiling_with_every_coordinate_from_the_optical_ik_is_the_reference() {
    let Some(trial) = trial() else { return };
    let opts = stride_host::kinetics::KineticsOptions::default();
    // Every coordinate of gait2392 the IK moves: the ceiling run is then the optical run
    // itself (up to the IK's resampling onto the IMU frames' times).
    let all: Vec<String> = [
        "pelvis_tilt",
        "pelvis_list",
        "pelvis_rotation",
        "lumbar_extension",
        "lumbar_bending",
        "lumbar_rotation",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain(["r", "l"].iter().flat_map(|side| {
        [
            "hip_flexion",
            "hip_adduction",
            "hip_rotation",
            "knee_angle",
            "ankle_angle",
        ]
        .iter()
        .chain(["subtalar_angle"].iter())
        .map(move |c| format!("{c}_{side}"))
    }))
    .collect();
    let choices = stride_eval::kinetics::EvalChoices {
        ceiling_optical: all.clone(),
        ..Default::default()
    };
    let r =
        stride_eval::kinetics::evaluate_with(&trial, None, 1, &opts, &choices).expect("evaluates");
    assert_eq!(r.ceiling_optical, all);
    // The loads carried by the IMU-driven feet: every joint compared.
    assert_eq!(r.ceiling_carried.len(), 3, "{:?}", r.ceiling_carried);
    for (name, a) in &r.ceiling {
        assert!(a.rho > 0.999 && a.rmsd < 5.0, "{name} {a:?}");
    }
    // The fit's offsets to the optical IK are listed per coordinate, both runs' own.
    let tilt = r
        .coordinate_offsets
        .iter()
        .find(|c| c.name == "pelvis_tilt")
        .expect("pelvis_tilt compared");
    assert!(tilt.rms >= tilt.mean.abs() && tilt.rms > 0.0, "{tilt:?}");
    assert!(r
        .coordinate_offsets
        .iter()
        .all(|c| !c.name.starts_with("pelvis_t") || c.name == "pelvis_tilt"));
    let err = match stride_eval::kinetics::evaluate_with(
        &trial,
        None,
        1,
        &opts,
        &stride_eval::kinetics::EvalChoices {
            ceiling_optical: vec!["knee_angle_x".to_string()],
            ..Default::default()
        },
    ) {
        Ok(_) => panic!("accepted an unknown coordinate"),
        Err(e) => e,
    };
    assert!(
        matches!(&err, stride_eval::EvalError::UnknownCoordinate { coordinate, .. } if coordinate == "knee_angle_x"),
        "{err:?}"
    );
    assert!(err.to_string().contains("knee_angle_x"), "{err}");
}

#[test]
fn contact_criterion_options_out_of_range_are_refused_naming_the_option() {
    for (option, value) in [
        ("--contact-exponent", "4"),
        ("--contact-strength", "0"),
        ("--residual-weight", "-1"),
        ("--friction-edge-weight", "inf"),
        ("--contact-speed", "0"),
        ("--limb-axial-weight", "-1"),
        ("--contact-continuity", "0"),
    ] {
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_stride"))
            .args(["eval", "kinetics", "--trial", "no_such_trial.toml"])
            .arg(format!("{option}={value}"))
            .output()
            .expect("runs stride");
        let err = String::from_utf8_lossy(&out.stderr);
        // Bad usage, refused before the trial is looked for.
        assert_eq!(out.status.code(), Some(2), "{option}={value}: {err}");
        assert!(
            err.contains(option) && err.contains(&format!("\"{value}\" is not")),
            "{option}={value}: {err}"
        );
    }
}

#[test]
fn loads_carried_by_the_feet_follow_a_moved_body_and_loads_in_ground_do_not() {
    let Some(trial) = trial() else { return };
    use stride_host::kinetics::{measured, measured_carried, KineticsOptions};
    // Mid-stance of the right foot and the double support after it (0.9–1.3 s).
    let (model, loads, motion) = optical_motion_with_loads(&trial, 0.9, 1.3);
    let mut warnings = Vec::new();
    // The whole body 0.4 m further forward and 0.1 m higher.
    let mut moved = motion.clone();
    let tx = model.coordinate_index("pelvis_tx").expect("tx");
    let ty = model.coordinate_index("pelvis_ty").expect("ty");
    for q in &mut moved.q {
        q[tx] += 0.4;
        q[ty] += 0.1;
    }
    let opts = KineticsOptions::default();
    let hip_pd = |k: &stride_host::kinetics::Kinetics| -> Vec<f64> {
        let j = k.joints.iter().position(|n| n == "hip_r").expect("hip_r");
        k.reactions.iter().map(|r| r[j].force[1]).collect()
    };
    let base =
        hip_pd(&measured(&model, &motion, &loads, 1000.0, &opts, &mut warnings).expect("runs"));
    // The loads carried from the motion they were measured with onto `on`.
    let mut carried_onto = |on| {
        hip_pd(
            &measured_carried(
                &model,
                on,
                &loads,
                Some(&motion),
                1000.0,
                &opts,
                &mut warnings,
            )
            .expect("runs"),
        )
    };
    let (same, carried) = (carried_onto(&motion), carried_onto(&moved));
    let in_ground =
        hip_pd(&measured(&model, &moved, &loads, 1000.0, &opts, &mut warnings).expect("runs"));
    let worst = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0f64, f64::max)
    };
    let bw = 72.6 * stride_core::imu::STANDARD_GRAVITY_F64;
    assert!(worst(&base, &same) < 1e-6 * bw, "{}", worst(&base, &same));
    assert!(
        worst(&base, &carried) < 0.01 * bw,
        "{}",
        worst(&base, &carried)
    );
    // Left in ground, the plates' forces act 0.4 m behind the moved feet.
    assert!(
        worst(&base, &in_ground) > 0.5 * bw,
        "{}",
        worst(&base, &in_ground)
    );
}

#[test]
fn frames_beyond_the_plates_data_get_no_load_and_a_warning() {
    let Some(trial) = trial() else { return };
    use stride_host::kinetics::{measured, KineticsOptions};
    // 2.3–2.8 s: the last of the plates' data and beyond it.
    let (model, loads, motion) = optical_motion_with_loads(&trial, 2.3, 2.8);
    // subject01's plates file runs 0–2.5 s, its IK 0.5–4 s.
    assert_eq!(loads.time_range, (0.0, 2.5));
    let beyond = motion.times.iter().filter(|&&t| t > 2.5 + 1e-6).count();
    assert!(
        beyond > 10 && beyond < motion.times.len(),
        "{}",
        motion.times.len()
    );
    let mut warnings = Vec::new();
    let k = measured(
        &model,
        &motion,
        &loads,
        1000.0,
        &KineticsOptions::default(),
        &mut warnings,
    )
    .expect("reference run");
    let note = warnings
        .iter()
        .find(|w| w.contains("the external loads cover 0.000–2.500 s"))
        .unwrap_or_else(|| panic!("no warning for the uncovered frames: {warnings:?}"));
    assert!(
        note.contains(&format!("{beyond} of the motion's {}", motion.times.len())),
        "{note}"
    );
    // Beyond the data no foot is loaded (a spline's extrapolation would give tens of kN);
    // within it the plates' forces stay those of a walk (under 2 BW per foot).
    let weight = 72.6 * 9.81;
    for (t, feet) in k.times.iter().zip(&k.feet) {
        let f = [feet[0].force.norm(), feet[1].force.norm()];
        if *t > 2.5 + 1e-6 {
            assert!(f[0] < 1e-9 && f[1] < 1e-9, "t {t}: {f:?}");
        } else {
            assert!(f[0] < 2.0 * weight && f[1] < 2.0 * weight, "t {t}: {f:?}");
        }
    }
}

/// The trial's model, its plates as ExternalLoads and its optical IK (6 Hz) between `from` and
/// `to` seconds.
fn optical_motion_with_loads(
    trial: &std::path::Path,
    from: f64,
    to: f64,
) -> (
    stride_msk::model::Model,
    stride_msk::external::ExternalLoads,
    stride_msk::analyze::Motion,
) {
    let spec = stride_lab::trial::TrialSpec::load(trial).expect("trial");
    let model =
        stride_msk::model::Model::from_file(spec.model_path().expect("model")).expect("model");
    let loads = stride_msk::external::ExternalLoads::from_file(
        spec.external_loads_path().expect("loads"),
        &model,
    )
    .expect("loads");
    let ik_path = spec.ik_path().expect("ik");
    let ik = stride_lab::formats::storage::Table::read(&ik_path).expect("ik");
    let mut warnings = Vec::new();
    let full = stride_msk::analyze::coordinates_motion(
        &model,
        &ik,
        &ik_path,
        Some(6.0),
        None,
        None,
        &mut warnings,
    )
    .expect("motion");
    let keep: Vec<usize> = (0..full.times.len())
        .filter(|&k| (from..=to).contains(&full.times[k]))
        .collect();
    let pick = |v: &Vec<Vec<f64>>| keep.iter().map(|&k| v[k].clone()).collect::<Vec<_>>();
    let motion = stride_msk::analyze::Motion {
        times: keep.iter().map(|&k| full.times[k]).collect(),
        q: pick(&full.q),
        u: pick(&full.u),
        a: pick(&full.a),
    };
    (model, loads, motion)
}

#[test]
fn the_command_writes_the_json_the_readme_names() {
    let Some(trial) = trial() else { return };
    let dir = std::env::temp_dir().join(format!("stride-kin-json-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let path = dir.join("kinetics.json");
    // --strict: no check warns on subject01 walk1.
    let out = std::process::Command::new(env!("CARGO_BIN_EXE_stride"))
        .args(["eval", "kinetics", "--strict", "--trial"])
        .arg(&trial)
        .arg("--json")
        .arg(&path)
        .output()
        .expect("runs stride");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        !String::from_utf8_lossy(&out.stderr).contains("note:"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("COP along the foot")
            && stdout.contains("residuals' mean in single support"),
        "{stdout}"
    );
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&path).expect("json")).expect("parses");
    // eval grf's shape, with the joints' components added.
    for name in [
        "grf_vertical",
        "grf_ap",
        "hip_force_pd",
        "knee_force_pd",
        "ankle_moment_plantar_flexion",
    ] {
        let rho = json["components"][name]["rho"].as_f64();
        assert!(rho.is_some_and(|r| r > 0.0 && r <= 1.0), "{name}: {rho:?}");
    }
    let along = &json["cop_along_foot"];
    let pct = |key: &str| -> Vec<f64> {
        along[key]
            .as_array()
            .map(|a| a.iter().filter_map(|v| v.as_f64()).collect())
            .unwrap_or_default()
    };
    assert_eq!(pct("percentiles"), vec![5.0, 50.0, 95.0]);
    for key in ["carried", "predicted"] {
        let v = pct(key);
        assert!(v.len() == 3 && v[0] < v[1] && v[1] < v[2], "{key}: {v:?}");
    }
    let hip = json["optical_predicted_consistent"]["hip_force_pd"]["rho"].as_f64();
    assert!(hip.is_some_and(|r| r > 0.0 && r <= 1.0), "{hip:?}");
    assert!(json["optical_cop_along_foot"]["frames"]
        .as_u64()
        .is_some_and(|n| n > 50));
    assert!(
        json["warnings"].is_null() && json["not_checked"].is_null(),
        "{json}"
    );
    let tilt = json["single_support_residuals"]["reference"]["pelvis_tilt"].as_f64();
    assert!(tilt.is_some_and(|t| t < 0.0), "{tilt:?}");
    assert!(json["single_support_residuals"]["predicted"]["pelvis_tx"].is_number());
    assert!(json["single_support_residuals"]["carried"]["pelvis_tilt"].is_number());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_reference_can_stand_on_strides_own_marker_ik() {
    // On the trial's own model, stride's marker IK (the trial's [ik] setup) in place of
    // OpenSim's gives a reference solved for the model, and joint reactions close to those
    // against OpenSim's IK: the solver, not the reference's source, is what changed.
    let Some(trial) = trial() else { return };
    let opts = stride_host::kinetics::KineticsOptions::default();
    let choices = stride_eval::kinetics::EvalChoices {
        reference_ik: stride_eval::kinetics::ReferenceIk::Stride,
        ..Default::default()
    };
    let own =
        stride_eval::kinetics::evaluate_with(&trial, None, 1, &opts, &choices).expect("evaluates");
    assert!(
        own.reference_kinematics.starts_with("stride's marker IK") && own.ik_model,
        "{}",
        own.reference_kinematics
    );
    let opensim = stride_eval::kinetics::evaluate(&trial, None, 1, &opts).expect("evaluates");
    assert!(opensim.reference_kinematics.starts_with("the trial's IK"));
    for name in [
        "knee_flexion",
        "hip_flexion",
        "knee_force_pd",
        "hip_force_pd",
    ] {
        let (a, b) = (component(&own, name), component(&opensim, name));
        assert!(
            (a.rho - b.rho).abs() < 0.03,
            "{name}: {a:?} against stride's IK, {b:?} against OpenSim's"
        );
    }
    // The built-in model carries none of the trial's markers: asking for stride's IK on it
    // says so.
    let err = match stride_eval::kinetics::evaluate_with(
        &trial,
        Some(std::path::Path::new("builtin")),
        1,
        &opts,
        &choices,
    ) {
        Ok(_) => panic!("solved an IK without markers"),
        Err(e) => e,
    };
    // The marker IK's own error is kept as the source.
    assert!(
        matches!(
            &err,
            stride_eval::EvalError::MarkerIk {
                source: stride_msk::ik::MarkerIkError::TooFewMarkers(0),
                ..
            }
        ),
        "{err:?}"
    );
    let err = err.to_string();
    assert!(err.contains("share only 0 markers"), "{err}");
    // A trial without its own IK file gets stride's IK on a model that carries its markers.
    let path = trial_without(&trial, "ik = ", "no_ik.toml");
    let r = stride_eval::kinetics::evaluate(&path, None, 1, &opts).expect("evaluates");
    assert!(
        r.reference_kinematics.starts_with("stride's marker IK"),
        "{}",
        r.reference_kinematics
    );
    let _ = std::fs::remove_file(&path);
}

/// subject01's gait2392 model with its pelvis made planar, as OpenSim's gait10dof18musc is:
/// pelvis_list, pelvis_rotation and pelvis_tz taken out of the root joint.
fn planar_model(dir: &std::path::Path) -> PathBuf {
    let source = stride_lab::testdata::repo_root()
        .join("../shared/data/opensim/gait2392/subject01_simbody.osim");
    let mut text = std::fs::read_to_string(&source).expect("reads the model");
    for name in ["pelvis_list", "pelvis_rotation", "pelvis_tz"] {
        let open = format!("<Coordinate name=\"{name}\">");
        let start = text.find(&open).expect("the coordinate");
        let end = start + text[start..].find("</Coordinate>").expect("its end") + 13;
        text.replace_range(start..end, "");
        text = text.replace(
            &format!("<coordinates>{name}</coordinates>"),
            "<coordinates></coordinates>",
        );
    }
    let path = dir.join("subject01_planar_pelvis.osim");
    std::fs::write(&path, text).expect("writes the model");
    path
}

#[test]
fn a_model_with_a_planar_pelvis_is_driven_and_says_what_it_cannot_predict() {
    // Two root translations and a tilt: the pelvis follows the tracked position in its plane,
    // the sagittal ground reaction is predicted as on the free model, and the report says the
    // out-of-plane components are not predictions.
    let Some(trial) = trial() else { return };
    let dir = std::env::temp_dir().join(format!("stride-planar-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let model = planar_model(&dir);
    let opts = stride_host::kinetics::KineticsOptions::default();
    let r = stride_eval::kinetics::evaluate(&trial, Some(&model), 1, &opts)
        .expect("evaluates a planar model");
    let v = component(&r, "grf_vertical");
    assert!(v.rho >= 0.97 && v.rmsd <= 8.0, "vertical {v:?}");
    let ap = component(&r, "grf_ap");
    assert!(ap.rho >= 0.95, "AP {ap:?}");
    let sag = component(&r, "grm_sagittal");
    assert!(sag.rho >= 0.95, "sagittal GRM {sag:?}");
    let knee = component(&r, "knee_force_pd");
    assert!(knee.rho >= 0.85, "knee proximodistal {knee:?}");
    assert!(
        r.warnings
            .iter()
            .any(|w| w.contains("3 of six degrees of freedom") && w.contains("not predicted")),
        "{:?}",
        r.warnings
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_model_whose_muscles_cannot_evert_the_foot_is_balanced_by_named_reserves() {
    // gait2392 without its evertors (the peronei and extensor digitorum), as OpenSim's
    // gait2354 is: no muscle recruitment balances an everting subtalar moment, so reserve
    // actuators carry it in those frames, and the report names them, while the ground reaction
    // is still predicted as on the whole model.
    let Some(trial) = trial() else { return };
    let dir = std::env::temp_dir().join(format!("stride-noevert-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("tmp");
    let source = stride_lab::testdata::repo_root()
        .join("../shared/data/opensim/gait2392/subject01_simbody.osim");
    let mut text = std::fs::read_to_string(&source).expect("reads the model");
    for muscle in ["per_brev", "per_long", "per_tert", "ext_dig"] {
        for side in ["r", "l"] {
            let open = format!("<Thelen2003Muscle name=\"{muscle}_{side}\">");
            let start = text.find(&open).expect("the muscle");
            let close = "</Thelen2003Muscle>";
            let end = start + text[start..].find(close).expect("its end") + close.len();
            text.replace_range(start..end, "");
        }
    }
    let model = dir.join("subject01_without_evertors.osim");
    std::fs::write(&model, text).expect("writes the model");
    let opts = stride_host::kinetics::KineticsOptions::default();
    let r = stride_eval::kinetics::evaluate(&trial, Some(&model), 1, &opts).expect("evaluates");
    let v = component(&r, "grf_vertical");
    assert!(v.rho >= 0.98 && v.rmsd <= 6.0, "vertical {v:?}");
    let knee = component(&r, "knee_force_pd");
    assert!(knee.rho >= 0.9, "knee proximodistal {knee:?}");
    for (run, used) in ["prediction", "reference"].iter().zip(&r.reserves) {
        assert!(used.frames > 0, "{run}: no reserves");
        assert!(
            used.peaks
                .iter()
                .take(3)
                .any(|(n, _)| n.starts_with("subtalar")),
            "{run}: {:?}",
            used.peaks
        );
    }
    let table = stride_eval::kinetics::table(&r);
    assert!(table.contains("reserve actuators"), "{table}");
    let _ = std::fs::remove_dir_all(&dir);
}
