//! Generalised accelerations from the sensors' measured accelerations.
//!
//! The orientation fit gives the coordinates; differentiating them twice gives accelerations
//! that carry every compromise the fit makes (a one-degree-of-freedom knee cannot follow what the
//! thigh and shank sensors say, and the error moves with the gait cycle). The sensors measure the
//! segments' accelerations directly — linear (the accelerometer, gravity removed) and angular
//! (the gyroscope's rate, differentiated) — and the dynamics need nothing else from the motion
//! but `q, u, a`. So, frame by frame, with `q` and `u` kept from the fit, the accelerations `a`
//! of the fitted coordinates are chosen to make the mapped bodies move as their sensors say, in
//! the metric of the inertial loads (Gibbs–Appell's acceleration energy):
//!
//! `min Σ_b [ m_b |a_b(a) − â_b|² + (α_b(a) − α̂_b)ᵀ I_b (α_b(a) − α̂_b) ] + Σ_c λ_c (a_c − a_c,diff)²`
//!
//! where `a_b(a) = J_b a + J̇_b u` is the mass centre's acceleration (linear in `a`), `α_b` the
//! angular acceleration, `â_b = a_s + α̂ × r + ω̂ × (ω̂ × r)` the sensor's acceleration moved to
//! the body's mass centre (`r` from the sensor to it) and `I_b` the inertia about it in ground.
//! Weighting by mass and inertia makes the fit match the inertial forces and moments, which are
//! what inverse dynamics and the predicted ground reaction depend on; the small λ keeps
//! coordinates that no sensor sees at their differentiated value.

use super::mapping::Mapping;
use super::orientation_ik::rotation_vector;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use stride_core::body::{Dimensions, Segment};
use stride_msk::analyze::Motion;
use stride_msk::kinematics::body_poses;
use stride_msk::model::{Model, MotionType, Xform};

/// Where each mapped segment's sensor sits on its model body.
#[derive(Clone, Debug)]
pub struct SensorSites {
    /// Per mapping target: the body and the sensor's location in its frame, m.
    pub sites: Vec<(usize, Vector3<f64>)>,
}

/// The joint centre a segment's frame starts at, in ground at `poses`: the most proximal joint
/// between the body and its nearest mapped ancestor (the hip for the thigh, the knee for the
/// shank, the ankle for the foot); for the root body, the midpoint of the joints to the mapped
/// upper legs (the hips, stride's pelvis origin).
fn segment_origin(
    model: &Model,
    mapping: &Mapping,
    k: usize,
    poses: &[Xform],
) -> Option<Vector3<f64>> {
    let mapped: Vec<usize> = mapping.targets.iter().map(|t| t.body).collect();
    let joint_centre = |j: usize| {
        let jt = &model.joints[j];
        poses[jt.child_body].compose(&jt.child_offset).trans
    };
    // The proximal joint of a body: walk up until the parent is mapped or ground.
    let proximal = |body: usize| -> Option<usize> {
        let mut b = body;
        let mut last = None;
        while let Some(j) = model.bodies[b].joint {
            last = Some(j);
            b = model.joints[j].parent_body;
            if b == 0 || mapped.contains(&b) {
                break;
            }
        }
        last
    };
    let t = &mapping.targets[k];
    let j = proximal(t.body)?;
    if model.joints[j].parent_body != 0 {
        return Some(joint_centre(j));
    }
    // The root: the hips are the upper legs' proximal joints.
    let hips: Vec<Vector3<f64>> = mapping
        .targets
        .iter()
        .filter(|u| matches!(u.segment, Segment::RightUpperLeg | Segment::LeftUpperLeg))
        .filter_map(|u| proximal(u.body))
        .map(joint_centre)
        .collect();
    if hips.is_empty() {
        return Some(poses[t.body].trans);
    }
    Some(hips.iter().sum::<Vector3<f64>>() / hips.len() as f64)
}

impl SensorSites {
    /// Sensors at stride's nominal mounts ([`Dimensions::sensor_offset`], in the segment frame
    /// from its proximal joint), placed on the model in its default pose with the segment
    /// orientations of the calibration (`calibration`, indexed by segment).
    pub fn nominal(
        model: &Model,
        mapping: &Mapping,
        calibration: &[Matrix3<f64>],
        dims: &Dimensions,
    ) -> Self {
        let mut poses = Vec::new();
        body_poses(model, &model.default_q(), &mut poses);
        let sites = (0..mapping.targets.len())
            .map(|k| {
                let t = &mapping.targets[k];
                let origin =
                    segment_origin(model, mapping, k, &poses).unwrap_or(poses[t.body].trans);
                let o = dims.sensor_offset(t.segment);
                let s = origin
                    + calibration[t.segment.index()]
                        * Vector3::new(o.x as f64, o.y as f64, o.z as f64);
                (t.body, poses[t.body].inverse().apply(&s))
            })
            .collect();
        SensorSites { sites }
    }
}

/// One frame's measurements per mapping target, ground frame: the sensor's acceleration
/// (gravity removed), the segment's angular velocity and angular acceleration.
#[derive(Clone, Copy, Debug, Default)]
pub struct Measured {
    pub acc: Vector3<f64>,
    pub omega: Vector3<f64>,
    pub alpha: Vector3<f64>,
}

/// Work buffers of [`fit_frame`].
#[derive(Default)]
pub struct FitWork {
    poses: Vec<Xform>,
    path: [Vec<Xform>; 5],
    qq: Vec<f64>,
}

/// The fit: where the sensors are, which coordinates' accelerations it sets, and λ relative to
/// the model's mass (translations) and to mass × 0.1 m² (rotations).
#[derive(Clone, Debug)]
pub struct AccelerationFit {
    pub sites: SensorSites,
    pub coords: Vec<usize>,
    pub regularisation: f64,
}

impl AccelerationFit {
    /// Replaces `a[c]` for the fit's coordinates at one frame by the sensors' least-squares
    /// accelerations (the others, and `q`, `u`, are kept).
    pub fn frame(
        &self,
        model: &Model,
        q: &[f64],
        u: &[f64],
        a: &mut [f64],
        measured: &[Measured],
        w: &mut FitWork,
    ) {
        fit_frame(model, self, q, u, a, measured, w)
    }

    /// Fits every frame of `motion`; `measured[f]` holds frame f's measurements per target.
    pub fn motion(&self, model: &Model, motion: &mut Motion, measured: &[Vec<Measured>]) {
        let mut w = FitWork::default();
        for (f, m) in measured.iter().enumerate().take(motion.times.len()) {
            fit_frame(
                model,
                self,
                &motion.q[f],
                &motion.u[f],
                &mut motion.a[f],
                m,
                &mut w,
            );
        }
    }
}

fn fit_frame(
    model: &Model,
    fit: &AccelerationFit,
    q: &[f64],
    u: &[f64],
    a: &mut [f64],
    measured: &[Measured],
    w: &mut FitWork,
) {
    let (sites, coords, regularisation) = (&fit.sites, &fit.coords[..], fit.regularisation);
    let n = coords.len();
    if n == 0 {
        return;
    }
    let nb = sites.sites.len();
    body_poses(model, q, &mut w.poses);
    let com = |p: &[Xform], b: usize| p[b].apply(&model.bodies[b].com);
    // Bias terms: the bodies' accelerations along q + u s + ½ a₀ s², a₀ = a with the fitted
    // coordinates' accelerations zeroed.
    let mut a0 = a.to_vec();
    for &c in coords {
        a0[c] = 0.0;
    }
    let h = 1e-3;
    for (k, s) in [-2.0, -1.0, 0.0, 1.0, 2.0].iter().enumerate() {
        let t = s * h;
        w.qq.clear();
        w.qq.extend((0..q.len()).map(|i| q[i] + u[i] * t + 0.5 * a0[i] * t * t));
        body_poses(model, &w.qq, &mut w.path[k]);
    }
    let omega =
        |r1: &Matrix3<f64>, r0: &Matrix3<f64>| rotation_vector(&(r1 * r0.transpose())) / (2.0 * h);
    let mut b_lin = Vec::with_capacity(nb);
    let mut b_ang = Vec::with_capacity(nb);
    for &(b, _) in &sites.sites {
        let p = &w.path;
        b_lin.push((com(&p[3], b) - 2.0 * com(&p[2], b) + com(&p[1], b)) / (h * h));
        let wp = omega(&p[4][b].rot, &p[2][b].rot);
        let wm = omega(&p[2][b].rot, &p[0][b].rot);
        b_ang.push((wp - wm) / (2.0 * h));
    }
    // Jacobians of the mass centres and of the bodies' rotations (ground frame).
    let mut j_lin = vec![vec![Vector3::zeros(); n]; nb];
    let mut j_ang = vec![vec![Vector3::zeros(); n]; nb];
    let dq = 1e-6;
    w.qq.clear();
    w.qq.extend_from_slice(q);
    let mut minus = Vec::new();
    for (col, &c) in coords.iter().enumerate() {
        w.qq[c] = q[c] - dq;
        body_poses(model, &w.qq, &mut minus);
        w.qq[c] = q[c] + dq;
        body_poses(model, &w.qq, &mut w.path[0]);
        w.qq[c] = q[c];
        for (i, &(b, _)) in sites.sites.iter().enumerate() {
            j_lin[i][col] = (com(&w.path[0], b) - com(&minus, b)) / (2.0 * dq);
            j_ang[i][col] =
                rotation_vector(&(w.path[0][b].rot * minus[b].rot.transpose())) / (2.0 * dq);
        }
    }
    // Normal equations.
    let mut normal = DMatrix::<f64>::zeros(n, n);
    let mut rhs = DVector::<f64>::zeros(n);
    for (i, &(b, site)) in sites.sites.iter().enumerate() {
        let m = &measured[i];
        if !(m.acc.iter().chain(m.omega.iter()).chain(m.alpha.iter())).all(|v| v.is_finite()) {
            continue;
        }
        let body = &model.bodies[b];
        let pose = &w.poses[b];
        let r = com(&w.poses, b) - pose.apply(&site);
        let a_hat = m.acc + m.alpha.cross(&r) + m.omega.cross(&m.omega.cross(&r));
        let inertia = pose.rot * body.inertia * pose.rot.transpose();
        let e_lin = a_hat - b_lin[i];
        let e_ang = m.alpha - b_ang[i];
        for x in 0..n {
            let ix = inertia * j_ang[i][x];
            rhs[x] += body.mass * j_lin[i][x].dot(&e_lin) + ix.dot(&e_ang);
            for y in x..n {
                let v = body.mass * j_lin[i][x].dot(&j_lin[i][y]) + ix.dot(&j_ang[i][y]);
                normal[(x, y)] += v;
                if y != x {
                    normal[(y, x)] += v;
                }
            }
        }
    }
    let total: f64 = model.bodies.iter().map(|b| b.mass).sum();
    for (col, &c) in coords.iter().enumerate() {
        let lambda = regularisation
            * total
            * match model.coordinates[c].motion {
                MotionType::Translational => 1.0,
                MotionType::Rotational => 0.01,
            };
        normal[(col, col)] += lambda;
        rhs[col] += lambda * a[c];
    }
    if let Some(ch) = normal.cholesky() {
        let x = ch.solve(&rhs);
        for (col, &c) in coords.iter().enumerate() {
            a[c] = x[col];
        }
    }
}

/// The measurements on the motion's time grid: each series resampled from the frames' times,
/// low-passed like the coordinates (zero-phase 3rd-order Butterworth at `lowpass_hz`, padded
/// by reflection, none if `None`), and the angular velocity differentiated (quintic spline) for
/// the angular acceleration. `acc[f][k]`, `omega[f][k]`: frame f, target k, ground frame.
pub fn measured_on_grid(
    frame_times: &[f64],
    acc: &[Vec<Vector3<f64>>],
    omega: &[Vec<Vector3<f64>>],
    grid: &[f64],
    lowpass_hz: Option<f64>,
) -> Vec<Vec<Measured>> {
    use stride_lab::signal::{lowpass_iir, pad, quintic_derivatives};
    let n = grid.len();
    let targets = acc.first().map_or(0, |a| a.len());
    let mut out = vec![vec![Measured::default(); targets]; n];
    if n < 4 || frame_times.len() < 2 {
        return out;
    }
    let dt = (grid[n - 1] - grid[0]) / (n - 1) as f64;
    let smooth = |series: Vec<f64>| -> Vec<f64> {
        let x = stride_lab::metrics::resample(frame_times, &series, grid[0], grid[n - 1], n);
        match lowpass_hz {
            Some(fc) => {
                let padn = n / 2;
                let y = lowpass_iir(&pad(&x, padn), dt, fc);
                y[padn..padn + n].to_vec()
            }
            None => x,
        }
    };
    for k in 0..targets {
        for axis in 0..3 {
            let a = smooth(acc.iter().map(|f| f[k][axis]).collect());
            let w = smooth(omega.iter().map(|f| f[k][axis]).collect());
            let (dw, _) = quintic_derivatives(&w, dt);
            for f in 0..n {
                out[f][k].acc[axis] = a[f];
                out[f][k].omega[axis] = w[f];
                out[f][k].alpha[axis] = dw[f];
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kinetics::reaction::body_motion;
    use stride_msk::builtin::{lower_limb, Subject};

    /// What ideal sensors at `sites` measure when the model moves with `q, u, a`.
    fn ideal(model: &Model, sites: &SensorSites, q: &[f64], u: &[f64], a: &[f64]) -> Vec<Measured> {
        let bm = body_motion(model, q, u, a);
        sites
            .sites
            .iter()
            .map(|&(b, site)| {
                let r = bm.poses[b].apply(&site) - bm.com[b];
                let (w, dw) = (bm.w[b], bm.dw[b]);
                Measured {
                    acc: bm.a_com[b] + dw.cross(&r) + w.cross(&w.cross(&r)),
                    omega: w,
                    alpha: dw,
                }
            })
            .collect()
    }

    struct Case {
        model: Model,
        mapping: Mapping,
        fit: AccelerationFit,
        q: Vec<f64>,
        u: Vec<f64>,
        a: Vec<f64>,
    }

    fn setup(regularisation: f64) -> Case {
        let model = lower_limb(&Subject::new(1.75, 70.0));
        let mapping = Mapping::default_for(&model).expect("maps");
        let cal = vec![Matrix3::identity(); stride_core::body::SEGMENT_COUNT];
        let sites = SensorSites::nominal(&model, &mapping, &cal, &Dimensions::from_height(1.75));
        let ik = super::super::orientation_ik::OrientationIk::new(
            &model,
            mapping.clone(),
            &cal,
            Default::default(),
        );
        let mut coords = ik.fitted.clone();
        for name in ["pelvis_tx", "pelvis_ty", "pelvis_tz"] {
            coords.push(model.coordinate_index(name).expect(name));
        }
        // Mid-stance-like pose, moving, with accelerations of gait's size.
        let mut q = model.default_q();
        let mut u = vec![0.0; q.len()];
        let mut a = vec![0.0; q.len()];
        for (name, qv, uv, av) in [
            ("pelvis_tilt", -0.1, 0.3, 2.0),
            ("pelvis_list", 0.05, -0.4, 5.0),
            ("pelvis_rotation", 0.1, 0.5, -3.0),
            ("pelvis_tx", 0.3, 1.2, 0.8),
            ("pelvis_ty", 0.95, 0.1, -1.5),
            ("pelvis_tz", 0.02, -0.1, 0.6),
            ("hip_flexion_r", 0.4, -2.0, -10.0),
            ("hip_adduction_r", -0.05, 0.3, 6.0),
            ("hip_rotation_r", 0.05, 0.2, -4.0),
            ("knee_angle_r", -0.3, -1.0, 30.0),
            ("ankle_angle_r", 0.1, 1.5, -20.0),
            ("hip_flexion_l", -0.2, 1.5, 8.0),
            ("knee_angle_l", -1.0, 4.0, -40.0),
            ("lumbar_extension", -0.05, 0.2, 1.0),
        ] {
            let c = model.coordinate_index(name).expect(name);
            q[c] = qv;
            u[c] = uv;
            a[c] = av;
        }
        Case {
            model,
            mapping,
            fit: AccelerationFit {
                sites,
                coords,
                regularisation,
            },
            q,
            u,
            a,
        }
    }

    #[test]
    fn ideal_sensors_give_back_the_accelerations_that_moved_the_model() {
        let Case {
            model,
            fit,
            q,
            u,
            a: a_true,
            ..
        } = setup(1e-9);
        let measured = ideal(&model, &fit.sites, &q, &u, &a_true);
        let coords = fit.coords.clone();
        // Start from accelerations that are all wrong.
        let mut a: Vec<f64> = a_true.iter().map(|v| 0.5 * v - 3.0).collect();
        for c in 0..a.len() {
            if !coords.contains(&c) {
                a[c] = a_true[c];
            }
        }
        let mut w = FitWork::default();
        fit.frame(&model, &q, &u, &mut a, &measured, &mut w);
        for &c in &coords {
            assert!(
                (a[c] - a_true[c]).abs() < 0.02 * (1.0 + a_true[c].abs()),
                "{}: {} vs {}",
                model.coordinates[c].name,
                a[c],
                a_true[c]
            );
        }
    }

    #[test]
    fn a_segment_without_a_usable_sensor_keeps_its_differentiated_acceleration() {
        let Case {
            model,
            mapping,
            fit,
            q,
            u,
            a: a_true,
        } = setup(1e-3);
        let mut measured = ideal(&model, &fit.sites, &q, &u, &a_true);
        // The right foot's sensor is lost: its ankle is seen by nothing else.
        let k = mapping
            .targets
            .iter()
            .position(|t| t.segment == Segment::RightFoot)
            .expect("right foot");
        measured[k].acc = Vector3::new(f64::NAN, 0.0, 0.0);
        let ankle = model.coordinate_index("ankle_angle_r").expect("ankle");
        let mut a = a_true.clone();
        a[ankle] = -7.0;
        let mut w = FitWork::default();
        fit.frame(&model, &q, &u, &mut a, &measured, &mut w);
        assert!((a[ankle] + 7.0).abs() < 1e-3, "{}", a[ankle]);
        let knee = model.coordinate_index("knee_angle_r").expect("knee");
        assert!((a[knee] - a_true[knee]).abs() < 0.5, "{}", a[knee]);
    }

    #[test]
    fn measured_series_are_resampled_filtered_and_differentiated() {
        // 240 Hz frames with jitter, a 6 Hz grid filter: a slow sine passes, its derivative
        // is the angular acceleration.
        let times: Vec<f64> = (0..480)
            .map(|i| i as f64 / 240.0 + if i % 3 == 0 { 1e-4 } else { 0.0 })
            .collect();
        let f = 1.0;
        let omega: Vec<Vec<Vector3<f64>>> = times
            .iter()
            .map(|&t| {
                vec![Vector3::new(
                    (2.0 * std::f64::consts::PI * f * t).sin(),
                    0.0,
                    1.0,
                )]
            })
            .collect();
        let acc: Vec<Vec<Vector3<f64>>> = times
            .iter()
            .map(|_| vec![Vector3::new(0.0, 2.0, 0.0)])
            .collect();
        let grid: Vec<f64> = (0..400).map(|i| 0.1 + i as f64 * 0.004).collect();
        let m = measured_on_grid(&times, &acc, &omega, &grid, Some(6.0));
        for (g, row) in grid.iter().zip(&m).skip(20).take(360) {
            let w = 2.0 * std::f64::consts::PI * f;
            assert!((row[0].omega.x - (w * g).sin()).abs() < 0.02, "{g}");
            assert!(
                (row[0].alpha.x - w * (w * g).cos()).abs() < 0.15,
                "{g}: {}",
                row[0].alpha.x
            );
            assert!((row[0].omega.z - 1.0).abs() < 1e-6 && row[0].alpha.z.abs() < 1e-3);
            assert!((row[0].acc.y - 2.0).abs() < 1e-6);
        }
    }
}
