//! The built-in lower-limb model: structure and scaling, the `.osim` round trip, joint strength
//! capacities, inverse dynamics + recruitment on a synthetic gait, and its moment arms against
//! gait2392's (when ../shared/data is present).

use nalgebra::Vector3;
use stride_msk::analyze::{recruitment_layout, AnalyzeOptions};
use stride_msk::builtin::{compare, lower_limb, writer, MeasuredDimensions, Subject};
use stride_msk::dynamics::{inverse_dynamics, BodyLoad, IdWork};
use stride_msk::kinematics::{body_poses, geometry, joint_transform, Geometry, GeometryWork};
use stride_msk::model::{CoordinateActuator, PointKind};
use stride_msk::recruit::Recruiter;
use stride_msk::Model;

fn subject() -> Subject {
    Subject::new(1.80, 72.6)
}

#[test]
fn model_has_the_opensim_names_and_35_paths_per_leg() {
    let m = lower_limb(&subject());
    for b in [
        "pelvis", "femur_r", "tibia_r", "talus_r", "calcn_r", "toes_r", "femur_l", "tibia_l",
        "talus_l", "calcn_l", "toes_l", "torso",
    ] {
        assert!(m.body_index(b).is_some(), "body {b}");
    }
    for c in [
        "pelvis_tilt",
        "pelvis_list",
        "pelvis_rotation",
        "pelvis_tx",
        "pelvis_ty",
        "pelvis_tz",
        "hip_flexion_r",
        "hip_adduction_r",
        "hip_rotation_r",
        "knee_angle_r",
        "ankle_angle_r",
        "subtalar_angle_r",
        "mtp_angle_r",
        "hip_flexion_l",
        "knee_angle_l",
        "ankle_angle_l",
        "lumbar_extension",
        "lumbar_bending",
        "lumbar_rotation",
    ] {
        assert!(m.coordinate_index(c).is_some(), "coordinate {c}");
    }
    for side in ["_r", "_l"] {
        let n = m.muscles.iter().filter(|x| x.name.ends_with(side)).count();
        assert!(n >= 35, "{n} muscles on {side}");
    }
    let total: f64 = m.bodies.iter().map(|b| b.mass).sum();
    assert!((total - 72.6).abs() < 0.01, "total mass {total}");
    assert_eq!(m.actuators.len(), 3);
    // Standing: the sole (ankle height below the ankle) touches the floor at pelvis_ty default.
    let mut poses = Vec::new();
    body_poses(&m, &m.default_q(), &mut poses);
    let talus = m.body_index("talus_r").unwrap();
    let ankle_y = poses[talus].trans.y;
    assert!((ankle_y - 0.039 * 1.80).abs() < 1e-3, "ankle at {ankle_y}");
}

#[test]
fn scaling_follows_height_mass_and_measured_dimensions() {
    let a = lower_limb(&Subject::new(1.60, 60.0));
    let b = lower_limb(&Subject::new(1.90, 90.0));
    let knee = |m: &Model| {
        let j = &m.joints[m.bodies[m.body_index("tibia_r").unwrap()].joint.unwrap()];
        -j.parent_offset.trans.y
    };
    assert!((knee(&b) / knee(&a) - 1.90 / 1.60).abs() < 1e-4);
    let f0 = |m: &Model, n: &str| {
        m.muscles
            .iter()
            .find(|x| x.name == n)
            .unwrap()
            .max_isometric_force
    };
    assert!((f0(&b, "soleus_r") / f0(&a, "soleus_r") - 1.5).abs() < 1e-9);
    // Measured hip and knee heights set the thigh.
    let mut s = Subject::new(1.75, 70.0);
    s.dims = MeasuredDimensions {
        hip_height: 0.95,
        knee_height: 0.50,
        ankle_height: 0.07,
        ..Default::default()
    };
    let m = lower_limb(&s);
    assert!((knee(&m) - 0.45).abs() < 1e-4, "thigh {}", knee(&m));
    assert!(Subject::new(3.0, 70.0).check().is_err());
    assert!(Subject::new(1.7, 5.0).check().is_err());
}

/// Poses spanning the joints' ranges (model coordinate order).
fn poses(m: &Model) -> Vec<Vec<f64>> {
    let mut out = vec![m.default_q()];
    let set = |q: &mut Vec<f64>, n: &str, v: f64| {
        let i = m.coordinate_index(n).unwrap();
        q[i] = v;
    };
    for (k, s) in [(0.3, 1.0), (-0.2, 0.5), (0.9, -0.7)] {
        let mut q = m.default_q();
        for side in ["r", "l"] {
            set(&mut q, &format!("hip_flexion_{side}"), k * s);
            set(&mut q, &format!("hip_adduction_{side}"), 0.1 * s);
            set(&mut q, &format!("hip_rotation_{side}"), -0.15 * s);
            set(&mut q, &format!("knee_angle_{side}"), -1.2 * k.abs());
            set(&mut q, &format!("ankle_angle_{side}"), 0.2 * s);
            set(&mut q, &format!("subtalar_angle_{side}"), 0.1 * k);
            set(&mut q, &format!("mtp_angle_{side}"), 0.3 * k);
        }
        set(&mut q, "lumbar_extension", -0.2 * s);
        set(&mut q, "pelvis_tilt", 0.1 * k);
        out.push(q);
    }
    out
}

#[test]
fn osim_round_trip_gives_the_same_model() {
    let m = lower_limb(&subject());
    let text = writer::to_osim(&m, "test").expect("write");
    let r = Model::parse(&text, "builtin.osim").expect("read back");
    assert!(r.warnings.is_empty(), "{:?}", r.warnings);
    assert_eq!(r.bodies.len(), m.bodies.len());
    for (a, b) in m.bodies.iter().zip(&r.bodies) {
        assert_eq!(a.name, b.name);
        assert_eq!(a.mass, b.mass);
        assert_eq!(a.com, b.com);
        assert_eq!(a.inertia, b.inertia);
        assert_eq!(a.joint, b.joint);
    }
    assert_eq!(r.tree_order, m.tree_order);
    for (a, b) in m.coordinates.iter().zip(&r.coordinates) {
        assert_eq!(
            (&a.name, a.joint, a.range, a.default_value, a.motion),
            (&b.name, b.joint, b.range, b.default_value, b.motion)
        );
    }
    let qs = poses(&m);
    for (a, b) in m.joints.iter().zip(&r.joints) {
        assert_eq!(
            (&a.name, a.parent_body, a.child_body, &a.coords),
            (&b.name, b.parent_body, b.child_body, &b.coords)
        );
        assert!((a.parent_offset.trans - b.parent_offset.trans).norm() < 1e-15);
        assert!((a.parent_offset.rot - b.parent_offset.rot).norm() < 1e-12);
        for q in &qs {
            let (x, y) = (joint_transform(a, q), joint_transform(b, q));
            assert!(
                (x.trans - y.trans).norm() < 1e-14 && (x.rot - y.rot).norm() < 1e-12,
                "{}",
                a.name
            );
        }
    }
    assert_eq!(r.muscles.len(), m.muscles.len());
    for (a, b) in m.muscles.iter().zip(&r.muscles) {
        assert_eq!(
            (&a.name, a.max_isometric_force, &a.spanned),
            (&b.name, b.max_isometric_force, &b.spanned)
        );
        assert_eq!(a.points.len(), b.points.len());
        for (p, s) in a.points.iter().zip(&b.points) {
            assert_eq!((&p.name, p.body), (&s.name, s.body));
            assert!(matches!(
                (&p.kind, &s.kind),
                (PointKind::Fixed, PointKind::Fixed)
                    | (PointKind::Moving { .. }, PointKind::Moving { .. })
                    | (PointKind::Conditional { .. }, PointKind::Conditional { .. })
            ));
            if matches!(p.kind, PointKind::Fixed) {
                assert_eq!(p.location, s.location, "{}", p.name);
            }
        }
    }
    assert_eq!(r.actuators.len(), m.actuators.len());
    for (a, b) in m.actuators.iter().zip(&r.actuators) {
        assert_eq!(
            (
                &a.name,
                a.coord,
                a.optimal_force,
                a.min_control,
                a.max_control
            ),
            (
                &b.name,
                b.coord,
                b.optimal_force,
                b.min_control,
                b.max_control
            )
        );
    }
    let (mut w, mut ga, mut gb) = (
        GeometryWork::default(),
        Geometry::default(),
        Geometry::default(),
    );
    for q in &qs {
        geometry(&m, q, &mut w, &mut ga);
        geometry(&r, q, &mut w, &mut gb);
        for i in 0..m.muscles.len() {
            assert!((ga.lengths[i] - gb.lengths[i]).abs() < 1e-12);
            for (x, y) in ga.moment_arms[i].iter().zip(&gb.moment_arms[i]) {
                assert!((x - y).abs() < 1e-8, "{} {x} {y}", m.muscles[i].name);
            }
        }
    }
}

/// Σ max(r,0)·F0 and Σ min(r,0)·F0 about coordinate `c` at `q`.
fn capacity(m: &Model, q: &[f64], c: &str) -> (f64, f64) {
    let ci = m.coordinate_index(c).unwrap();
    let mut g = Geometry::default();
    geometry(m, q, &mut GeometryWork::default(), &mut g);
    let (mut pos, mut neg) = (0.0, 0.0);
    for (i, mu) in m.muscles.iter().enumerate() {
        if let Some(k) = mu.spanned.iter().position(|&x| x == ci) {
            let t = g.moment_arms[i][k] * mu.max_isometric_force;
            if t > 0.0 {
                pos += t
            } else {
                neg += t
            }
        }
    }
    (pos, neg)
}

#[test]
fn joint_capacities_have_the_right_sign_and_a_plausible_size() {
    let m = lower_limb(&subject());
    let mut q = m.default_q();
    // A mid-range posture: hip 20° flexed, knee 30° flexed, ankle neutral.
    q[m.coordinate_index("hip_flexion_r").unwrap()] = 0.35;
    q[m.coordinate_index("knee_angle_r").unwrap()] = -0.52;
    // Positive coordinate direction: hip flexion, knee extension, ankle dorsiflexion.
    // Isometric strength of adults (e.g. Anderson et al. 2007, J. Biomech. 40:3105) is
    // about 100–250 N·m for hip flexion, 150–400 hip extension, 150–300 knee extension,
    // 80–180 knee flexion, 100–250 plantarflexion and 30–60 dorsiflexion; a model's summed
    // F0 × r with every muscle at full activation is of that order, and not 10× off.
    let cases = [
        ("hip_flexion_r", (50.0, 600.0), (150.0, 900.0)),
        ("knee_angle_r", (120.0, 700.0), (60.0, 500.0)),
        ("ankle_angle_r", (25.0, 250.0), (120.0, 700.0)),
    ];
    for (c, (plo, phi), (nlo, nhi)) in cases {
        let (p, n) = capacity(&m, &q, c);
        assert!(p > plo && p < phi, "{c}: positive capacity {p:.0} N·m");
        assert!(-n > nlo && -n < nhi, "{c}: negative capacity {n:.0} N·m");
    }
    // The iliopsoas stays a hip flexor from 30° of extension to 90° of flexion (its tendon
    // leaves the femoral head in flexion).
    let hc = m.coordinate_index("hip_flexion_r").unwrap();
    let mut g = Geometry::default();
    for name in ["iliacus_r", "psoas_r"] {
        let i = m.muscles.iter().position(|x| x.name == name).unwrap();
        let k = m.muscles[i].spanned.iter().position(|&x| x == hc).unwrap();
        for deg in [-30.0, 0.0, 30.0, 60.0, 90.0] {
            let mut qh = m.default_q();
            qh[hc] = f64::to_radians(deg);
            geometry(&m, &qh, &mut GeometryWork::default(), &mut g);
            let r = g.moment_arms[i][k];
            assert!(r > 0.01 && r < 0.06, "{name} at {deg}°: {r}");
        }
    }
    // The quadriceps keep a knee-extension moment arm of 2–6 cm through gait's flexion range.
    let vl = m
        .muscles
        .iter()
        .position(|x| x.name == "vas_lat_r")
        .unwrap();
    let kc = m.coordinate_index("knee_angle_r").unwrap();
    let mut g = Geometry::default();
    for deg in [0.0, 20.0, 40.0, 60.0, 80.0] {
        q[kc] = -f64::to_radians(deg);
        geometry(&m, &q, &mut GeometryWork::default(), &mut g);
        let k = m.muscles[vl].spanned.iter().position(|&x| x == kc).unwrap();
        let r = g.moment_arms[vl][k];
        assert!(r > 0.02 && r < 0.06, "vastus lateralis at {deg}°: {r}");
    }
}

/// A gait-like motion (1 s cycle, 1.3 m/s): coordinates, speeds, accelerations.
fn gait(m: &Model, t: f64) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let w = 2.0 * std::f64::consts::PI;
    let mut q = m.default_q();
    let h0 = q[m.coordinate_index("pelvis_ty").unwrap()];
    let mut u = vec![0.0; q.len()];
    let mut a = vec![0.0; q.len()];
    let mut set = |n: &str, c: f64, amp: f64, ph: f64, f: f64| {
        let i = m.coordinate_index(n).unwrap();
        let x = f * w * t + ph;
        q[i] = c + amp * x.sin();
        u[i] = amp * f * w * x.cos();
        a[i] = -amp * (f * w).powi(2) * x.sin();
    };
    for (side, ph) in [("r", 0.0), ("l", std::f64::consts::PI)] {
        set(&format!("hip_flexion_{side}"), 0.15, 0.4, ph, 1.0);
        // Knee nearly straight in stance (hip extending), flexed in swing.
        set(
            &format!("knee_angle_{side}"),
            -0.55,
            0.5,
            ph - std::f64::consts::FRAC_PI_2,
            1.0,
        );
        set(&format!("ankle_angle_{side}"), 0.0, 0.15, ph - 0.6, 1.0);
        set(&format!("hip_adduction_{side}"), 0.0, 0.05, ph, 1.0);
    }
    set("pelvis_ty", h0 - 0.04, 0.015, 0.0, 2.0);
    set("pelvis_tilt", 0.05, 0.03, 0.0, 2.0);
    set("lumbar_extension", -0.05, 0.03, 0.5, 2.0);
    let tx = m.coordinate_index("pelvis_tx").unwrap();
    q[tx] = 1.3 * t;
    u[tx] = 1.3;
    (q, u, a)
}

#[test]
fn inverse_dynamics_and_recruitment_are_feasible_on_a_synthetic_gait() {
    let m = lower_limb(&subject());
    // Residual actuators at the pelvis (as OpenSim's SO setups add them).
    let residuals: Vec<CoordinateActuator> = [
        "pelvis_tilt",
        "pelvis_list",
        "pelvis_rotation",
        "pelvis_tx",
        "pelvis_ty",
        "pelvis_tz",
    ]
    .iter()
    .map(|c| CoordinateActuator {
        name: format!("{c}_residual"),
        coord: m.coordinate_index(c).unwrap(),
        optimal_force: 1000.0,
        min_control: f64::NEG_INFINITY,
        max_control: f64::INFINITY,
    })
    .collect();
    let mut warnings = Vec::new();
    let opts = AnalyzeOptions::default();
    let (layout, row_of, acts) = recruitment_layout(&m, &residuals, &opts, &mut warnings);
    assert!(warnings.is_empty(), "{warnings:?}");
    let nm = m.muscles.len();
    let (mut gw, mut idw, mut g) = (
        GeometryWork::default(),
        IdWork::default(),
        Geometry::default(),
    );
    let mut poses = Vec::new();
    let mut recruiter: Option<Recruiter> = None;
    let trans = ["pelvis_tx", "pelvis_ty", "pelvis_tz"].map(|c| m.coordinate_index(c).unwrap());
    let mut peak_knee = 0.0f64;
    for f in 0..40 {
        let t = f as f64 / 40.0;
        let (q, u, a) = gait(&m, t);
        // The ground reaction acts at the stance foot (the one whose hip extends) and points at
        // the body's mass centre, as in walking; the pelvis' forward and sideways accelerations
        // are set so that the whole body's required force is exactly that (ID is per instant:
        // the accelerations need not integrate to the positions).
        let right = (0.25..0.75).contains(&t);
        let foot = m
            .body_index(if right { "calcn_r" } else { "calcn_l" })
            .unwrap();
        body_poses(&m, &q, &mut poses);
        let point = poses[foot].apply(&Vector3::new(0.06, -0.04, 0.0));
        let total: f64 = m.bodies.iter().map(|b| b.mass).sum();
        let com = m
            .bodies
            .iter()
            .enumerate()
            .skip(1)
            .map(|(i, b)| poses[i].apply(&b.com) * b.mass)
            .sum::<Vector3<f64>>()
            / total;
        let mut a = a;
        let mut tau = Vec::new();
        let mut required = |a: &[f64], tau: &mut Vec<f64>| {
            inverse_dynamics(&m, &q, &u, a, &[], &mut idw, tau);
            Vector3::new(tau[trans[0]], tau[trans[1]], tau[trans[2]])
        };
        let f0 = required(&a, &mut tau);
        for (axis, c) in [(0usize, trans[0]), (2, trans[2])] {
            let k = (com[axis] - point[axis]) / (com.y - point.y);
            let mut a1 = a.clone();
            a1[c] += 1.0;
            let f1 = required(&a1, &mut tau);
            let (d, dy) = (f1[axis] - f0[axis], f1.y - f0.y);
            a[c] += (k * f0.y - f0[axis]) / (d - k * dy);
        }
        let force = required(&a, &mut tau);
        assert!(
            force.y > 0.5 * 72.6 * 9.8 && force.y < 1.5 * 72.6 * 9.8,
            "vertical {}",
            force.y
        );
        let load = BodyLoad {
            body: foot,
            force,
            point,
            torque: Vector3::zeros(),
        };
        inverse_dynamics(&m, &q, &u, &a, &[load], &mut idw, &mut tau);
        for &c in &trans {
            assert!(tau[c].abs() < 1e-6, "pelvis force residual {}", tau[c]);
        }
        for c in ["pelvis_tilt", "pelvis_list", "pelvis_rotation"] {
            let r = tau[m.coordinate_index(c).unwrap()];
            assert!(r.abs() < 100.0, "frame {f}: {c} residual {r:.1} N·m");
        }
        peak_knee = peak_knee.max(tau[m.coordinate_index("knee_angle_r").unwrap()].abs());
        geometry(&m, &q, &mut gw, &mut g);
        let mut coeff: Vec<Vec<f64>> = layout
            .actuators
            .iter()
            .map(|a| vec![0.0; a.coords.len()])
            .collect();
        for (i, mu) in m.muscles.iter().enumerate() {
            let mut k = 0;
            for (pos, &c) in mu.spanned.iter().enumerate() {
                if row_of[c].is_some() {
                    coeff[i][k] = g.moment_arms[i][pos] * mu.max_isometric_force;
                    k += 1;
                }
            }
        }
        for (j, act) in acts.iter().enumerate() {
            coeff[nm + j][0] = act.optimal_force;
        }
        let mut rhs = vec![0.0; layout.n_rows];
        for (c, r) in row_of.iter().enumerate() {
            if let Some(r) = r {
                rhs[*r] = tau[c];
            }
        }
        let rec = recruiter.get_or_insert_with(|| {
            Recruiter::new(layout.clone(), &coeff, &rhs).expect("recruiter")
        });
        let s = rec.solve(&coeff, &rhs).expect("solve");
        if !s.ok {
            for (c, r) in row_of.iter().enumerate() {
                if let Some(r) = r {
                    let (mut p, mut n) = (0.0, 0.0);
                    for (i, act) in layout.actuators.iter().enumerate().take(nm) {
                        for (k, &rr) in act.coords.iter().enumerate() {
                            if rr == *r {
                                let v = coeff[i][k];
                                if v > 0.0 {
                                    p += v
                                } else {
                                    n += v
                                }
                            }
                        }
                    }
                    eprintln!(
                        "{} tau {:.1} cap +{:.1} {:.1}",
                        m.coordinates[c].name, rhs[*r], p, n
                    );
                }
            }
        }
        assert!(s.ok, "frame {f}: {}", s.status);
        // Equilibrium holds and the muscles carry the legs' joints within their bounds.
        let mut sum = vec![0.0; layout.n_rows];
        for (i, act) in layout.actuators.iter().enumerate() {
            for (k, &r) in act.coords.iter().enumerate() {
                sum[r] += coeff[i][k] * s.activations[i];
            }
        }
        for r in 0..layout.n_rows {
            assert!(
                (sum[r] - rhs[r]).abs() < 1e-3 * (1.0 + rhs[r].abs()),
                "frame {f} row {r}: {} vs {}",
                sum[r],
                rhs[r]
            );
        }
        for (i, a) in s.activations[..nm].iter().enumerate() {
            assert!(
                *a >= 0.01 - 1e-6 && *a <= 1.0 + 1e-6,
                "{}: {a}",
                m.muscles[i].name
            );
        }
        let lumbar = &s.activations[nm..nm + 3];
        assert!(lumbar.iter().all(|a| a.abs() < 1.0), "lumbar {lumbar:?}");
    }
    assert!(
        peak_knee > 20.0,
        "the stance loads must load the knee (peak {peak_knee:.1} N·m)"
    );
}

#[test]
fn moment_arms_compare_with_gait2392() {
    let Some(d) = stride_lab::testdata::shared_data("opensim/gait2392") else {
        return;
    };
    let m = lower_limb(&subject());
    let c = compare::compare(&m, &d.join("reference/geometry")).expect("compare");
    assert_eq!(c.frames, 91);
    for (coord, rms, n) in &c.joints {
        eprintln!("{coord}: {rms:.1} mm over {n}");
        assert!(*n > 500, "{coord}: {n} samples");
        // Different anatomy, same muscles: within 2 cm RMS per joint.
        assert!(*rms < 20.0, "{coord}: {rms:.1} mm");
    }
    for g in &c.groups {
        assert!(
            g.mean_reference_mm * g.mean_builtin_mm > 0.0,
            "{} {}: opposite sign",
            g.coordinate,
            g.group
        );
        let ratio = g.mean_builtin_mm / g.mean_reference_mm;
        assert!(
            ratio > 0.5 && ratio < 2.0,
            "{} {}: {ratio:.2}",
            g.coordinate,
            g.group
        );
    }
    // A reference folder that is not one is a clear error.
    let e = compare::compare(&m, &d).unwrap_err().to_string();
    assert!(e.contains("q_ik.csv"), "{e}");
}

#[test]
fn cli_writes_a_model_that_reads_back_and_rejects_bad_subjects() {
    let dir = std::env::temp_dir().join(format!("stride-model-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    let out = dir.join("builtin.osim");
    let run = std::process::Command::new(env!("CARGO_BIN_EXE_stride"))
        .args([
            "model",
            "builtin",
            "--height",
            "1.72",
            "--mass",
            "65",
            "--foot-length",
            "0.26",
            "-o",
        ])
        .arg(&out)
        .output()
        .expect("runs");
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let m = Model::from_file(&out).expect("reads back");
    let mut s = Subject::new(1.72, 65.0);
    s.dims.foot_length = 0.26;
    let built = lower_limb(&s);
    assert_eq!(m.muscles.len(), built.muscles.len());
    let toes = |m: &Model| {
        m.joints[m.bodies[m.body_index("toes_r").unwrap()].joint.unwrap()]
            .parent_offset
            .trans
    };
    assert_eq!(toes(&m), toes(&built));
    let bad = std::process::Command::new(env!("CARGO_BIN_EXE_stride"))
        .args(["model", "builtin", "--height", "17.2", "--mass", "65", "-o"])
        .arg(&out)
        .output()
        .expect("runs");
    assert_eq!(bad.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&bad.stderr).contains("\"17.2\" is not a body height"),
        "{}",
        String::from_utf8_lossy(&bad.stderr)
    );
}
