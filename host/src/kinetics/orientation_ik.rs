//! Model coordinates from measured segment orientations, frame by frame (as OpenSim's OpenSense
//! IMU inverse kinematics does): weighted least squares over the mapped bodies' orientation
//! errors, solved by damped Gauss–Newton warm-started from the previous frame.
//!
//! Registration: in the calibration pose the model is taken to stand in its default pose, so each
//! measured segment's constant offset to its body is `R_off = R_meas(cal)ᵀ · R_body(q_default)`
//! (OpenSense's assumption). A frame's target for the body is then `R_meas(t) · R_off`.
//!
//! The error of one body is the rotation vector of `R_body(q)ᵀ R_target` (radians, body frame),
//! weighted by the mapping's weight; the fitted coordinates are the unlocked rotational ones on the
//! chains from ground to the mapped bodies. The pelvis translation is not fitted here (orientations
//! say nothing about it): see [`super::translation`].

use super::mapping::Mapping;
use nalgebra::{DMatrix, DVector, Matrix3, Rotation3};
use stride_msk::kinematics::body_poses;
use stride_msk::model::{Model, MotionType, Xform};

/// Solver settings.
#[derive(Clone, Copy, Debug)]
pub struct IkSettings {
    /// Gauss–Newton iterations at most per frame.
    pub max_iterations: usize,
    /// Stop when the largest coordinate step is below this (rad).
    pub tolerance: f64,
    /// Weight of staying near the previous frame's solution (1/rad²-scaled like the errors):
    /// keeps coordinates the orientations do not observe well from wandering.
    pub smoothness: f64,
    /// Weight of a thigh's or shank's orientation error about the body's long axis (towards its
    /// distal joint), relative to the other two axes' 1 (OpenSense: 1, one weight per sensor).
    /// A limb's rotation about its own long axis is where a skin-mounted sensor's soft-tissue
    /// artefact and its registration are least certain — thigh and shank cluster rotations
    /// about the long axis are several times those about the other axes (Leardini et al. 2005,
    /// *Gait Posture* 21:212–225) — and with a one-degree-of-freedom knee a thigh's and a
    /// shank's disagreeing long-axis turns can only be met by turning the hip.
    pub limb_axial_weight: f64,
    /// Hold each foot's joint below the ankle (the joint that carries `calcn_*`: gait2392's
    /// subtalar) at the model's default value instead of fitting it. The default: an N-pose
    /// cannot tell the subtalar's set from the ankle's, and the fitted one carries the foot
    /// sensor's roll into where the leg stands over its foot (on subject01 walk1 the fitted left
    /// subtalar reads 9.6° off the trial's IK, which itself holds it, and puts the left knee
    /// about 2 cm off in the frontal plane: its frontal moment with the plates' own loads falls
    /// from the reference's 22–30 N·m to 7–12). Held, with landmark registration, the hip
    /// proximodistal ρ rises 0.911 → 0.932 (sensor seeds 2, 3: 0.942 / 0.941), the built-in
    /// model's 0.861 → 0.906 and gait10dof18musc's 0.805 → 0.920; the ankle's flexion angle
    /// against the IK falls 0.954 → 0.900 in ρ (2.1 → 2.9° RMSD), as the ankle now takes the
    /// foot's whole turn.
    pub hold_subtalar: bool,
}

impl Default for IkSettings {
    fn default() -> Self {
        Self {
            max_iterations: 12,
            tolerance: 1e-7,
            smoothness: 1e-4,
            limb_axial_weight: 1.0,
            hold_subtalar: true,
        }
    }
}

/// The fit's per-body offsets and which coordinates it moves.
#[derive(Clone, Debug)]
pub struct OrientationIk {
    mapping: Mapping,
    /// Per target: `R_off` (segment → body).
    offsets: Vec<Matrix3<f64>>,
    /// Per target: the body's long axis (unit, body frame) and `√limb_axial_weight − 1`, for
    /// thighs and shanks; None for the others.
    long_axes: Vec<Option<(nalgebra::Vector3<f64>, f64)>>,
    /// Fitted coordinate indices.
    pub fitted: Vec<usize>,
    settings: IkSettings,
    poses: Vec<Xform>,
}

/// Per-frame fit quality.
#[derive(Clone, Debug, Default)]
pub struct FitQuality {
    /// RMS of the bodies' orientation errors, rad.
    pub rms_error: f64,
    /// Each target's orientation error, rad (mapping order).
    pub per_target: Vec<f64>,
    pub iterations: usize,
}

/// The rotation vector of `r`, robust near the identity (where `acos` of the trace loses it):
/// the angle from `atan2(|v|, (tr − 1)/2)` with `v` the skew part.
pub fn rotation_vector(r: &Matrix3<f64>) -> nalgebra::Vector3<f64> {
    let v = nalgebra::Vector3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    ) * 0.5;
    let s = v.norm();
    let c = 0.5 * (r.trace() - 1.0);
    if s < 1e-12 {
        return v;
    }
    if c < -0.999 {
        // Near a half turn the skew part vanishes: nalgebra's eigen-based extraction.
        return Rotation3::from_matrix(r).scaled_axis();
    }
    v * (s.atan2(c) / s)
}

/// A body's long axis in its own frame: towards the farthest body jointed to it as a child, in
/// the default pose (a femur's tibia, a tibia's foot; joints whose translation is a function
/// of their coordinates, as gait2392's knee, included); None for a body without a child away
/// from its origin.
pub fn long_axis(model: &Model, body: usize) -> Option<nalgebra::Vector3<f64>> {
    let mut poses = Vec::new();
    body_poses(model, &model.default_q(), &mut poses);
    let me = &poses[body];
    model
        .joints
        .iter()
        .filter(|j| j.parent_body == body)
        .map(|j| me.rot.transpose() * (poses[j.child_body].trans - me.trans))
        .max_by(|a, b| a.norm().total_cmp(&b.norm()))
        .filter(|v| v.norm() > 1e-6)
        .map(|v| v.normalize())
}

/// The rotation about `up` alone that keeps `r`'s heading (its X axis projected on the floor),
/// or the identity when X is vertical.
fn upright(r: &Matrix3<f64>, up: &nalgebra::Vector3<f64>) -> Matrix3<f64> {
    let x = r.column(0).into_owned();
    let xh = x - up * up.dot(&x);
    if xh.norm() < 1e-9 {
        return Matrix3::identity();
    }
    let xh = xh.normalize();
    let z = xh.cross(up);
    Matrix3::from_columns(&[xh, *up, z])
}

impl OrientationIk {
    /// `calibration`: the measured segment-to-world orientations (indexed by segment) during the
    /// calibration pose, in which the model stands in its default pose.
    pub fn new(
        model: &Model,
        mapping: Mapping,
        calibration: &[Matrix3<f64>],
        settings: IkSettings,
    ) -> Self {
        let q0 = model.default_q();
        let mut poses = Vec::new();
        body_poses(model, &q0, &mut poses);
        let up = -model.gravity.normalize();
        let offsets = mapping
            .targets
            .iter()
            .map(|t| {
                // The body's orientation in the N-pose: where the model's landmarks define the
                // segment, the segment stands upright with the default pose's heading;
                // otherwise the default pose is the N-pose.
                let npose = match &t.segment_in_body {
                    Some(c) => upright(&(poses[t.body].rot * c), &up) * c.transpose(),
                    None => poses[t.body].rot,
                };
                calibration[t.segment.index()].transpose() * npose
            })
            .collect();
        // Coordinates on the chains from ground to the mapped bodies.
        let mut on_chain = vec![false; model.coordinates.len()];
        for t in &mapping.targets {
            let mut b = t.body;
            while let Some(j) = model.bodies[b].joint {
                for &c in &model.joints[j].coords {
                    on_chain[c] = true;
                }
                b = model.joints[j].parent_body;
            }
        }
        let gain = settings.limb_axial_weight.max(0.0).sqrt() - 1.0;
        let long_axes = mapping
            .targets
            .iter()
            .map(|t| {
                use stride_core::body::Segment as S;
                let limb = matches!(
                    t.segment,
                    S::RightUpperLeg | S::LeftUpperLeg | S::RightLowerLeg | S::LeftLowerLeg
                );
                (limb && gain != 0.0)
                    .then(|| long_axis(model, t.body).map(|a| (a, gain)))
                    .flatten()
            })
            .collect();
        let mut held = vec![false; model.coordinates.len()];
        if settings.hold_subtalar {
            for side in ["r", "l"] {
                let Some(calcn) = model.body_index(&format!("calcn_{side}")) else {
                    continue;
                };
                if let Some(j) = model.bodies[calcn].joint {
                    for &c in &model.joints[j].coords {
                        held[c] = true;
                    }
                }
            }
        }
        let fitted = (0..model.coordinates.len())
            .filter(|&c| {
                let k = &model.coordinates[c];
                on_chain[c] && !k.locked && !held[c] && k.motion == MotionType::Rotational
            })
            .collect();
        Self {
            mapping,
            offsets,
            long_axes,
            fitted,
            settings,
            poses,
        }
    }

    /// Target `k`'s registration `R_off` (body frame → segment frame).
    pub fn registration(&self, k: usize) -> &Matrix3<f64> {
        &self.offsets[k]
    }

    pub fn mapping(&self) -> &Mapping {
        &self.mapping
    }

    /// Turns target `k`'s body within its segment by `r` (a rotation in the segment's frame):
    /// `R_off ← r · R_off`, e.g. to put a model's hinge on a functional axis
    /// ([`super::hinge`]).
    pub fn rotate_registration(&mut self, k: usize, r: &Matrix3<f64>) {
        self.offsets[k] = r * self.offsets[k];
    }

    fn residual(&mut self, model: &Model, q: &[f64], measured: &[Matrix3<f64>], out: &mut [f64]) {
        body_poses(model, q, &mut self.poses);
        for (k, t) in self.mapping.targets.iter().enumerate() {
            let target = measured[t.segment.index()] * self.offsets[k];
            let mut e = rotation_vector(&(self.poses[t.body].rot.transpose() * target));
            if let Some((a, gain)) = &self.long_axes[k] {
                e += a * (gain * a.dot(&e));
            }
            let w = t.weight.sqrt();
            for i in 0..3 {
                out[3 * k + i] = w * e[i];
            }
        }
    }

    /// Fits `q` (warm start in, solution out) to one frame's segment-to-world orientations.
    pub fn solve(&mut self, model: &Model, measured: &[Matrix3<f64>], q: &mut [f64]) -> FitQuality {
        let nr = 3 * self.mapping.targets.len();
        let nf = self.fitted.len();
        let prior: Vec<f64> = self.fitted.iter().map(|&c| q[c]).collect();
        let mut r = vec![0.0; nr];
        let mut rp = vec![0.0; nr];
        let mut rm = vec![0.0; nr];
        let mut jac = DMatrix::<f64>::zeros(nr, nf);
        let mut iterations = 0;
        let h = 1e-6;
        for _ in 0..self.settings.max_iterations {
            iterations += 1;
            self.residual(model, q, measured, &mut r);
            for (col, &c) in self.fitted.clone().iter().enumerate() {
                let v = q[c];
                q[c] = v + h;
                self.residual(model, q, measured, &mut rp);
                q[c] = v - h;
                self.residual(model, q, measured, &mut rm);
                q[c] = v;
                for i in 0..nr {
                    jac[(i, col)] = (rp[i] - rm[i]) / (2.0 * h);
                }
            }
            let rv = DVector::from_column_slice(&r);
            let mut normal = jac.transpose() * &jac;
            let mut rhs = -(jac.transpose() * rv);
            let s = self.settings.smoothness;
            for (col, &c) in self.fitted.iter().enumerate() {
                normal[(col, col)] += s + 1e-9;
                rhs[col] -= s * (q[c] - prior[col]);
            }
            // Clamped coordinates at a bound that the step would push past it are held there
            // and the step solved again without them (an active set), so the others take up
            // what the held ones cannot give — rather than the step being cut off after it
            // was solved with them free (on OpenSense's Xsens walk the right knee at full
            // extension otherwise leaves the hip and ankle 1–4.6° off the optimum in 9 % of
            // the frames).
            let mut held = vec![false; nf];
            let mut step = None;
            for _ in 0..=nf {
                let mut a = normal.clone();
                let mut b = rhs.clone();
                for col in (0..nf).filter(|&col| held[col]) {
                    a.row_mut(col).fill(0.0);
                    a.column_mut(col).fill(0.0);
                    a[(col, col)] = 1.0;
                    b[col] = 0.0;
                }
                let Some(d) = a.cholesky().map(|ch| ch.solve(&b)) else {
                    break;
                };
                let mut more = false;
                for (col, &c) in self.fitted.iter().enumerate() {
                    let k = &model.coordinates[c];
                    let pushes_out = (q[c] <= k.range[0] && d[col] < 0.0)
                        || (q[c] >= k.range[1] && d[col] > 0.0);
                    if k.clamped && !held[col] && pushes_out {
                        held[col] = true;
                        more = true;
                    }
                }
                step = Some(d);
                if !more {
                    break;
                }
            }
            let Some(step) = step else {
                break;
            };
            let mut largest: f64 = 0.0;
            for (col, &c) in self.fitted.iter().enumerate() {
                let mut v = q[c] + step[col];
                let k = &model.coordinates[c];
                if k.clamped {
                    v = v.clamp(k.range[0], k.range[1]);
                }
                largest = largest.max((v - q[c]).abs());
                q[c] = v;
            }
            if largest < self.settings.tolerance {
                break;
            }
        }
        let n = self.mapping.targets.len().max(1) as f64;
        // Each body's whole orientation error, unweighted (the residual carries the weights).
        body_poses(model, q, &mut self.poses);
        let per_target: Vec<f64> = self
            .mapping
            .targets
            .iter()
            .enumerate()
            .map(|(k, t)| {
                let target = measured[t.segment.index()] * self.offsets[k];
                rotation_vector(&(self.poses[t.body].rot.transpose() * target)).norm()
            })
            .collect();
        let ss: f64 = per_target.iter().map(|e| e * e).sum();
        FitQuality {
            rms_error: (ss / n).sqrt(),
            per_target,
            iterations,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinetics::mapping::Mapping;
    use stride_msk::builtin::{lower_limb, Subject};

    /// The mapped bodies' orientations at `q`, indexed by segment (identity elsewhere).
    fn segment_orientations(model: &Model, mapping: &Mapping, q: &[f64]) -> Vec<Matrix3<f64>> {
        let mut poses = Vec::new();
        body_poses(model, q, &mut poses);
        let mut out = vec![Matrix3::identity(); stride_core::body::SEGMENT_COUNT];
        for t in &mapping.targets {
            out[t.segment.index()] = poses[t.body].rot;
        }
        out
    }

    #[test]
    fn a_coordinate_held_at_its_bound_leaves_the_others_at_their_optimum() {
        // Data that hyperextend the right knee past its range (and flex the hip, turn the
        // ankle): with the knee clamped, the hip and ankle must come out as with the knee
        // locked at the bound, where the fit is a plain least-squares problem.
        let mut model = lower_limb(&Subject::new(1.75, 70.0));
        let mapping = Mapping::default_for(&model).expect("maps");
        let q0 = model.default_q();
        let cal = segment_orientations(&model, &mapping, &q0);
        let knee = model.coordinate_index("knee_angle_r").expect("knee");
        let mut q_true = q0.clone();
        for (name, v) in [("hip_flexion_r", 0.4), ("ankle_angle_r", 0.2)] {
            q_true[model.coordinate_index(name).expect(name)] = v;
        }
        let bound = model.coordinates[knee].range[1];
        q_true[knee] = bound + 0.15;
        let measured = segment_orientations(&model, &mapping, &q_true);
        let settings = IkSettings {
            smoothness: 0.0,
            max_iterations: 40,
            tolerance: 1e-12,
            ..IkSettings::default()
        };
        let solve = |model: &Model| {
            let mut ik = OrientationIk::new(model, mapping.clone(), &cal, settings);
            let mut q = q0.clone();
            q[knee] = bound;
            ik.solve(model, &measured, &mut q);
            q
        };
        model.coordinates[knee].clamped = true;
        let clamped = solve(&model);
        model.coordinates[knee].locked = true;
        let locked = solve(&model);
        assert!((clamped[knee] - bound).abs() < 1e-12, "held at its bound");
        for name in [
            "hip_flexion_r",
            "hip_adduction_r",
            "hip_rotation_r",
            "ankle_angle_r",
        ] {
            let c = model.coordinate_index(name).expect(name);
            assert!(
                (clamped[c] - locked[c]).abs() < 1e-6,
                "{name}: {} clamped vs {} at the optimum",
                clamped[c],
                locked[c]
            );
        }
    }

    #[test]
    fn a_thighs_axial_twist_moves_the_hip_less_when_the_long_axis_weighs_less() {
        let model = lower_limb(&Subject::new(1.75, 70.0));
        let mapping = Mapping::default_for(&model).expect("maps");
        let femur = model.body_index("femur_r").expect("femur");
        // The femur's long axis runs from hip to knee: mostly along the body's −Y.
        let axis = long_axis(&model, femur).expect("a child below");
        assert!(axis.y < -0.95, "{axis:?}");
        let q0 = model.default_q();
        let cal = segment_orientations(&model, &mapping, &q0);
        let mut poses = Vec::new();
        // Stance-like pose with the knee bent, so the shank's direction shows the hip's rotation.
        let mut q_true = q0.clone();
        for (name, v) in [("hip_flexion_r", 0.3), ("knee_angle_r", -0.7)] {
            q_true[model.coordinate_index(name).expect(name)] = v;
        }
        body_poses(&model, &q_true, &mut poses);
        let mut measured = segment_orientations(&model, &mapping, &q_true);
        // The thigh sensor turns 10° about the bone on the skin.
        let thigh = stride_core::body::Segment::RightUpperLeg.index();
        let twist = stride_msk::model::axis_rotation(&axis, 10f64.to_radians());
        measured[thigh] = poses[femur].rot * twist * poses[femur].rot.transpose() * measured[thigh];
        let rotation = model
            .coordinate_index("hip_rotation_r")
            .expect("hip rotation");
        let fit = |w: f64| {
            let settings = IkSettings {
                limb_axial_weight: w,
                ..IkSettings::default()
            };
            let mut ik = OrientationIk::new(&model, mapping.clone(), &cal, settings);
            let mut q = q0.clone();
            let quality = ik.solve(&model, &measured, &mut q);
            (q[rotation].to_degrees().abs(), quality)
        };
        let (seed, q_seed) = fit(1.0);
        let (light, q_light) = fit(0.01);
        // With equal weights the hip turns by a good part of the twist; discounting the limb's
        // axial error leaves it close to the truth (0).
        assert!(seed > 2.0, "{seed}°");
        assert!(light < 0.3 * seed, "{light}° vs {seed}°");
        // The reported error is the whole, unweighted one: the twist is still there to see.
        assert!(q_light.per_target.iter().cloned().fold(0.0, f64::max) > q_seed.rms_error);
    }

    #[test]
    fn recovers_the_joint_angles_that_made_the_orientations() {
        let model = lower_limb(&Subject::new(1.75, 70.0));
        let mapping = Mapping::default_for(&model).expect("maps");
        let q0 = model.default_q();
        // Calibration: the segments in the model's default pose.
        let cal = segment_orientations(&model, &mapping, &q0);
        let mut ik = OrientationIk::new(&model, mapping.clone(), &cal, IkSettings::default());
        // A mid-swing-like pose.
        let mut q_true = q0.clone();
        for (name, v) in [
            ("pelvis_tilt", -0.1),
            ("pelvis_list", 0.05),
            ("pelvis_rotation", 0.2),
            ("hip_flexion_r", 0.5),
            ("hip_adduction_r", -0.08),
            ("hip_rotation_r", 0.1),
            ("knee_angle_r", -0.9),
            ("ankle_angle_r", 0.15),
            ("hip_flexion_l", -0.2),
            ("knee_angle_l", -0.2),
            ("ankle_angle_l", -0.1),
            ("lumbar_extension", -0.05),
        ] {
            let c = model.coordinate_index(name).expect(name);
            q_true[c] = v;
        }
        let measured = segment_orientations(&model, &mapping, &q_true);
        let mut q = q0.clone();
        let quality = ik.solve(&model, &measured, &mut q);
        assert!(quality.rms_error < 1e-4, "{quality:?}");
        for &c in &ik.fitted {
            assert!(
                (q[c] - q_true[c]).abs() < 1e-3,
                "{}: {} vs {}",
                model.coordinates[c].name,
                q[c],
                q_true[c]
            );
        }
        // Translations are not the orientation fit's business.
        let tx = model.coordinate_index("pelvis_tx").expect("tx");
        assert!(!ik.fitted.contains(&tx));
    }

    #[test]
    fn the_rotation_vector_is_exact_near_identity_and_a_half_turn() {
        for angle in [1e-9, 1e-4, 0.5, 3.0, std::f64::consts::PI - 1e-6] {
            let axis = nalgebra::Unit::new_normalize(nalgebra::Vector3::new(0.3, -0.5, 0.8));
            let r = *Rotation3::from_axis_angle(&axis, angle).matrix();
            let v = rotation_vector(&r);
            assert!(
                (v.norm() - angle).abs() < 1e-6 * angle.max(1e-3),
                "{angle}: {}",
                v.norm()
            );
            assert!((v.normalize() - *axis).norm() < 1e-5, "{angle}");
        }
    }

    #[test]
    fn landmark_registration_stands_the_segments_upright_in_the_n_pose() {
        use crate::kinetics::mapping::Landmarks;
        use stride_lab::landmarks::{lumbar_point, pelvis_frame};
        use stride_msk::model::Marker;
        let height = 1.75;
        let mut model = lower_limb(&Subject::new(height, 70.0));
        let q0 = model.default_q();
        let mut poses = Vec::new();
        body_poses(&model, &q0, &mut poses);
        let pelvis = model.body_index("pelvis").expect("pelvis");
        let torso = model.body_index("torso").expect("torso");
        let rz = |deg: f64| {
            *Rotation3::from_axis_angle(&nalgebra::Vector3::z_axis(), deg.to_radians()).matrix()
        };
        // Markers placed so that stride's pelvis frame is the pelvis body pitched by 4° and its
        // trunk frame the torso pitched by −9° (the torso's frame behind the trunk line).
        let (a, b) = (4.0, -9.0);
        let pose = |body: usize| poses[body];
        let d = pose(pelvis).rot * rz(a);
        let o = pose(pelvis).trans;
        let world = [
            o + d * nalgebra::Vector3::new(0.0, 0.0, 0.12),
            o + d * nalgebra::Vector3::new(0.0, 0.0, -0.12),
            o + d * nalgebra::Vector3::new(-0.15, 0.0, 0.0),
        ];
        let (pr, hips) = pelvis_frame(world[0], world[1], world[2]);
        let dims = stride_core::body::Dimensions::from_height(height as f32);
        let lumbar = lumbar_point(pr, (hips[0] + hips[1]) * 0.5, &dims);
        let e = pose(torso).rot * rz(b);
        let acromia = [
            lumbar + e * nalgebra::Vector3::new(0.0, 0.45, 0.17),
            lumbar + e * nalgebra::Vector3::new(0.0, 0.45, -0.17),
        ];
        let mut add = |name: &str, body: usize, p: nalgebra::Vector3<f64>| {
            let x = pose(body);
            model.markers.push(Marker {
                name: name.into(),
                body,
                location: x.rot.transpose() * (p - x.trans),
            });
        };
        add("RASI", pelvis, world[0]);
        add("LASI", pelvis, world[1]);
        add("SACR", pelvis, world[2]);
        add("RSHO", torso, acromia[0]);
        add("LSHO", torso, acromia[1]);
        let mut mapping = Mapping::default_for(&model).expect("maps");
        let landmarks = Landmarks {
            pelvis: Some(["RASI".into(), "LASI".into(), "SACR".into()]),
            shoulders: Some(["RSHO".into(), "LSHO".into()]),
        };
        let notes = mapping.register_to_landmarks(&model, &landmarks, height);
        assert_eq!(notes.len(), 2, "{notes:?}");
        for (seg, body, angle) in [
            (stride_core::body::Segment::Pelvis, pelvis, a),
            (stride_core::body::Segment::Sternum, torso, b),
        ] {
            let t = mapping
                .targets
                .iter()
                .find(|t| t.segment == seg)
                .expect("target");
            assert_eq!(t.body, body);
            let c = t.segment_in_body.expect("registered");
            assert!((c - rz(angle)).norm() < 1e-9, "{seg:?}: {c}");
        }
        // N-pose: every segment upright (the calibration), and measured so. The fit then
        // stands the pelvis and trunk frames upright, so the bodies lean by the offsets.
        let cal = vec![Matrix3::identity(); stride_core::body::SEGMENT_COUNT];
        let mut ik = OrientationIk::new(&model, mapping, &cal, IkSettings::default());
        let mut q = q0.clone();
        ik.solve(&model, &cal, &mut q);
        body_poses(&model, &q, &mut poses);
        for (body, angle) in [(pelvis, a), (torso, b)] {
            let err = rotation_vector(&(poses[body].rot * rz(angle))).norm();
            assert!(err < 1e-3, "{}: {err} rad off", model.bodies[body].name);
        }
        // Without markers nothing is registered and the default pose stays the N-pose.
        let bare = lower_limb(&Subject::new(height, 70.0));
        let mut plain = Mapping::default_for(&bare).expect("maps");
        let notes = plain.register_to_landmarks(&bare, &landmarks, height);
        assert!(notes[0].contains("lacks marker"), "{notes:?}");
        assert!(plain.targets.iter().all(|t| t.segment_in_body.is_none()));
    }
}
