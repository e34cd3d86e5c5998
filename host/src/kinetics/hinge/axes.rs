//! Functional hinge axes from gyroscopes or orientations ([`estimate_axes`],
//! [`estimate_axes_from_orientations`]), a model's own hinge axes ([`model_axes`]) and the
//! heading turn between two axes ([`heading_correction`]).

use nalgebra::{Matrix3, Matrix4, Rotation3, Unit, Vector3, Vector4};
use stride_msk::kinematics::body_poses;
use stride_msk::model::{Model, MotionType};

/// The functional axes of one hinge, each in its segment's frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HingeAxes {
    /// Unit axis in the proximal segment's frame.
    pub proximal: Vector3<f64>,
    /// Unit axis in the distal segment's frame.
    pub distal: Vector3<f64>,
    /// How far the data are from a hinge on these axes: from gyros the RMS of
    /// `‖ω1 × j1‖ − ‖ω2 × j2‖`, rad/s; from orientations the RMS angle between `j1` and the
    /// distal axis carried into the proximal frame, rad.
    pub residual: f64,
    /// How much the hinge moved: from gyros the RMS of `|ω2| − |ω1|` (rad/s, a lower bound of
    /// the flexion rate's); from orientations `1 − |mean e^{iθ}|` of the flexion angles θ.
    pub motion: f64,
    pub samples: usize,
}

/// Why no axis could be estimated.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum HingeError {
    #[error(
        "{given} angular velocity samples for the proximal segment but {other} for the distal"
    )]
    Lengths { given: usize, other: usize },
    #[error("only {0} finite angular velocity samples: at least 50 are needed")]
    TooFewSamples(usize),
    #[error(
        "the segments hardly moved against each other ({0:.3} rad/s RMS): no hinge axis to see"
    )]
    NoMotion(f64),
    #[error("the initial axes are not finite, non-zero vectors")]
    BadInitial,
    #[error("the segments hardly turned against each other (1 − |mean e^(iθ)| = {0:.4}): no hinge axis to see")]
    NoFlexion(f64),
}

/// Two unit vectors spanning the plane perpendicular to unit `j`.
fn tangent_basis(j: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if j.x.abs() < 0.6 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let a = j.cross(&helper).normalize();
    (a, j.cross(&a))
}

/// `‖g × j‖` and its gradient with respect to `j` (for unit `j`: `(|g|² j − (g·j) g)/‖g × j‖`).
fn norm_cross(g: &Vector3<f64>, j: &Vector3<f64>) -> (f64, Vector3<f64>) {
    let n = g.cross(j).norm();
    if n < 1e-12 {
        return (0.0, Vector3::zeros());
    }
    (n, (j * g.norm_squared() - g * g.dot(j)) / n)
}

fn cost(w1: &[Vector3<f64>], w2: &[Vector3<f64>], j1: &Vector3<f64>, j2: &Vector3<f64>) -> f64 {
    w1.iter()
        .zip(w2)
        .map(|(a, b)| {
            let e = a.cross(j1).norm() - b.cross(j2).norm();
            e * e
        })
        .sum()
}

/// Estimates a hinge's axes from the proximal and distal segments' angular velocities, each in
/// its own segment's frame (rad/s, sample by sample at the same instants). `initial`: the
/// model's axes in the two frames, the starting point and the sign convention.
pub fn estimate_axes(
    proximal_rate: &[Vector3<f64>],
    distal_rate: &[Vector3<f64>],
    initial: (Vector3<f64>, Vector3<f64>),
) -> Result<HingeAxes, HingeError> {
    if proximal_rate.len() != distal_rate.len() {
        return Err(HingeError::Lengths {
            given: proximal_rate.len(),
            other: distal_rate.len(),
        });
    }
    let (i1, i2) = initial;
    if !(i1.iter().chain(i2.iter()).all(|v| v.is_finite()) && i1.norm() > 0.0 && i2.norm() > 0.0) {
        return Err(HingeError::BadInitial);
    }
    let (mut w1, mut w2) = (Vec::new(), Vec::new());
    for (a, b) in proximal_rate.iter().zip(distal_rate) {
        if a.iter().chain(b.iter()).all(|v| v.is_finite()) {
            w1.push(*a);
            w2.push(*b);
        }
    }
    let n = w1.len();
    if n < 50 {
        return Err(HingeError::TooFewSamples(n));
    }
    // How much the hinge moved: the relative rate's magnitude does not depend on the frames'
    // alignment, only on |ω2| − |ω1|'s spread... so use the difference of magnitudes' partner,
    // the flexion rate bound: | |ω2| − |ω1| | ≤ |θ̇|. Its RMS is a lower bound of the flexion
    // rate's; below 0.05 rad/s (3°/s) the criterion is flat.
    let rel = (w1
        .iter()
        .zip(&w2)
        .map(|(a, b)| (b.norm() - a.norm()).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt();
    if rel < 0.05 {
        return Err(HingeError::NoMotion(rel));
    }
    let (mut j1, mut j2) = (i1.normalize(), i2.normalize());
    let mut c = cost(&w1, &w2, &j1, &j2);
    let mut lambda = 1e-3;
    for _ in 0..100 {
        let (a1, b1) = tangent_basis(&j1);
        let (a2, b2) = tangent_basis(&j2);
        let mut normal = Matrix4::<f64>::zeros();
        let mut rhs = Vector4::<f64>::zeros();
        for (g1, g2) in w1.iter().zip(&w2) {
            let (n1, d1) = norm_cross(g1, &j1);
            let (n2, d2) = norm_cross(g2, &j2);
            let e = n1 - n2;
            let row = Vector4::new(d1.dot(&a1), d1.dot(&b1), -d2.dot(&a2), -d2.dot(&b2));
            normal += row * row.transpose();
            rhs -= row * e;
        }
        let mut improved = false;
        for _ in 0..20 {
            let mut damped = normal;
            for k in 0..4 {
                damped[(k, k)] += lambda * (normal[(k, k)] + 1e-12);
            }
            let Some(step) = damped.cholesky().map(|ch| ch.solve(&rhs)) else {
                lambda *= 10.0;
                continue;
            };
            let t1 = (j1 + a1 * step[0] + b1 * step[1]).normalize();
            let t2 = (j2 + a2 * step[2] + b2 * step[3]).normalize();
            let ct = cost(&w1, &w2, &t1, &t2);
            if ct < c {
                let moved = step.norm();
                j1 = t1;
                j2 = t2;
                c = ct;
                lambda = (lambda * 0.3).max(1e-9);
                improved = moved > 1e-9;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    // The criterion is blind to each axis' sign: keep the model's.
    if j1.dot(&i1) < 0.0 {
        j1 = -j1;
    }
    if j2.dot(&i2) < 0.0 {
        j2 = -j2;
    }
    Ok(HingeAxes {
        proximal: j1,
        distal: j2,
        residual: (c / n as f64).sqrt(),
        motion: rel,
        samples: n,
    })
}

/// Estimates a hinge's axes from the distal segment's orientation in the proximal one's frame
/// (`relative`: `R_pᵀ R_d` per sample). For a hinge `R = Rot(j1, θ) R0` with `R0 j2 = j1`, so
/// `Σ j1ᵀ R j2` is largest (= n) on the true axes: they are the first singular vectors of `Σ R`
/// (whose other two singular values are `|Σ e^{iθ}|`). The orientation counterpart of
/// [`estimate_axes`]: it weighs every sample by its angle, not by its rate, so the slow, large
/// flexion of stance and swing fixes the axis rather than the fast, small turns about the long
/// axes that dominate the gyro criterion in walking. `initial` sets the signs.
pub fn estimate_axes_from_orientations(
    relative: &[Matrix3<f64>],
    initial: (Vector3<f64>, Vector3<f64>),
) -> Result<HingeAxes, HingeError> {
    let (i1, i2) = initial;
    if !(i1.iter().chain(i2.iter()).all(|v| v.is_finite()) && i1.norm() > 0.0 && i2.norm() > 0.0) {
        return Err(HingeError::BadInitial);
    }
    let good: Vec<&Matrix3<f64>> = relative
        .iter()
        .filter(|r| r.iter().all(|v| v.is_finite()))
        .collect();
    let n = good.len();
    if n < 50 {
        return Err(HingeError::TooFewSamples(n));
    }
    let sum: Matrix3<f64> = good.iter().copied().sum();
    let svd = sum.svd(true, true);
    let (Some(u), Some(v_t)) = (svd.u, svd.v_t) else {
        return Err(HingeError::NoFlexion(0.0));
    };
    let mut order = [0usize, 1, 2];
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let (s1, s2) = (svd.singular_values[order[0]], svd.singular_values[order[1]]);
    let motion = (s1 - s2) / n as f64;
    if motion < 5e-3 {
        return Err(HingeError::NoFlexion(motion));
    }
    let mut j1 = u.column(order[0]).into_owned();
    let mut j2 = v_t.row(order[0]).transpose();
    // The pair comes with one sign (j1ᵀ M j2 > 0): flip both to the model's.
    if j1.dot(&i1) < 0.0 {
        j1 = -j1;
        j2 = -j2;
    }
    let residual = (good
        .iter()
        .map(|r| (*r * j2).angle(&j1).powi(2))
        .sum::<f64>()
        / n as f64)
        .sqrt();
    Ok(HingeAxes {
        proximal: j1,
        distal: j2,
        residual,
        motion,
        samples: n,
    })
}

/// A model's hinge between two bodies in its default pose: the unlocked rotational coordinate on
/// the chain from `distal` up to `proximal` whose axis lies closest to the proximal body's Z
/// (ISB: the flexion axis), and that axis in each body's frame. Found by differentiating the
/// bodies' relative orientation, so coupled and spline-driven joints (gait2392's knee) count
/// as they move. None if `proximal` is not an ancestor of `distal` or nothing rotates between.
pub fn model_axes(
    model: &Model,
    proximal: usize,
    distal: usize,
) -> Option<(usize, Vector3<f64>, Vector3<f64>)> {
    let mut coords = Vec::new();
    let mut b = distal;
    while b != proximal {
        let j = model.bodies[b].joint?;
        coords.extend(model.joints[j].coords.iter().copied());
        b = model.joints[j].parent_body;
    }
    let q0 = model.default_q();
    let mut poses = Vec::new();
    let mut relative = |q: &[f64]| {
        body_poses(model, q, &mut poses);
        poses[proximal].rot.transpose() * poses[distal].rot
    };
    let r0 = relative(&q0);
    let h = 1e-5;
    let mut best: Option<(usize, Vector3<f64>, f64)> = None;
    for c in coords {
        let k = &model.coordinates[c];
        if k.locked || k.motion != MotionType::Rotational {
            continue;
        }
        let mut q = q0.clone();
        q[c] = q0[c] + h;
        let plus = relative(&q);
        q[c] = q0[c] - h;
        let minus = relative(&q);
        // R(q + h) R(q − h)ᵀ ≈ exp(2h [a]×), a in the proximal frame.
        let a = crate::kinetics::orientation_ik::rotation_vector(&(plus * minus.transpose()))
            / (2.0 * h);
        if a.norm() < 1e-6 {
            continue;
        }
        let a = a.normalize();
        let score = a.z.abs();
        if best.as_ref().is_none_or(|b| score > b.2) {
            best = Some((c, a, score));
        }
    }
    best.map(|(c, a, _)| (c, a, r0.transpose() * a))
}

/// The rotation about unit `long` that turns `from`'s component perpendicular to `long` onto
/// `to`'s (identity where either is nearly along `long`). Both vectors in the same frame.
pub fn heading_correction(
    long: &Vector3<f64>,
    from: &Vector3<f64>,
    to: &Vector3<f64>,
) -> Matrix3<f64> {
    let u = long.normalize();
    let fp = from - u * u.dot(from);
    let tp = to - u * u.dot(to);
    if fp.norm() < 1e-6 || tp.norm() < 1e-6 {
        return Matrix3::identity();
    }
    let angle = fp.cross(&tp).dot(&u).atan2(fp.dot(&tp));
    *Rotation3::from_axis_angle(&Unit::new_unchecked(u), angle).matrix()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rot(axis: Vector3<f64>, angle: f64) -> Matrix3<f64> {
        *Rotation3::from_axis_angle(&Unit::new_normalize(axis), angle).matrix()
    }

    /// A walking-like hinge: the proximal segment swings and turns in 3D, the distal one
    /// follows through a hinge about `j1` (proximal frame) = `R_pd · j2` (distal frame, `R_pd` the
    /// distal frame's orientation at zero flexion), gyro noise added.
    fn synthetic(
        j1: Vector3<f64>,
        j2: Vector3<f64>,
        noise: f64,
        seed: u64,
    ) -> (Vec<Vector3<f64>>, Vec<Vector3<f64>>) {
        let (j1, j2) = (j1.normalize(), j2.normalize());
        // Zero-flexion relative orientation taking j2 onto j1, plus a twist about j1.
        let r0 = *Rotation3::rotation_between(&j2, &j1)
            .expect("not opposite")
            .matrix()
            * rot(j2, 0.4);
        let r_pd0 = rot(j1, 0.0) * r0;
        // xorshift64*: uniform in [0, 1), seeded (the host crate has no rand).
        let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1;
        let mut uniform = move || {
            state ^= state >> 12;
            state ^= state << 25;
            state ^= state >> 27;
            (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
        };
        let (dt, f) = (1.0 / 240.0, 1.0);
        let (mut w1, mut w2) = (Vec::new(), Vec::new());
        for k in 0..1200 {
            let t = k as f64 * dt;
            let ph = 2.0 * std::f64::consts::PI * f * t;
            // Proximal angular velocity in its frame: flexion-like swing plus smaller turns.
            let g1 = Vector3::new(
                0.3 * (2.0 * ph).sin(),
                0.5 * (ph + 0.7).cos(),
                2.5 * ph.cos(),
            );
            // Knee flexion 0…60° twice per cycle-ish.
            let theta = 0.5 * (1.0 - (ph + 1.0).cos()) + 0.3 * (2.0 * ph).sin().max(0.0);
            let theta_dot = 2.0
                * std::f64::consts::PI
                * f
                * (0.5 * (ph + 1.0).sin()
                    + if (2.0 * ph).sin() > 0.0 {
                        0.6 * (2.0 * ph).cos()
                    } else {
                        0.0
                    });
            let r_pd = rot(j1, theta) * r_pd0;
            // ω2 (distal frame) = R_pdᵀ (ω1 + θ̇ j1).
            let g2 = r_pd.transpose() * (g1 + j1 * theta_dot);
            let mut n = || Vector3::new(uniform(), uniform(), uniform());
            w1.push(g1 + (n() - Vector3::repeat(0.5)) * 2.0 * noise);
            w2.push(g2 + (n() - Vector3::repeat(0.5)) * 2.0 * noise);
        }
        (w1, w2)
    }

    #[test]
    fn recovers_a_known_hinge_axis_from_noisy_gyros() {
        // The true axes: 16° and 9° off the frames' Z, started from Z in both.
        let j1 = rot(Vector3::y(), 16f64.to_radians())
            * rot(Vector3::x(), 4f64.to_radians())
            * Vector3::z();
        let j2 = rot(Vector3::y(), -9f64.to_radians()) * Vector3::z();
        for seed in [1, 2, 3] {
            // 0.05 rad/s uniform noise (about a 3°/s gyro after fusion).
            let (w1, w2) = synthetic(j1, j2, 0.05, seed);
            let est = estimate_axes(&w1, &w2, (Vector3::z(), Vector3::z())).expect("estimates");
            let e1 = est.proximal.angle(&j1).to_degrees();
            let e2 = est.distal.angle(&j2).to_degrees();
            assert!(e1 < 1.0 && e2 < 1.0, "seed {seed}: {e1:.2}° / {e2:.2}° off");
            assert!(est.residual < 0.05, "{est:?}");
            // Started from the axes' negatives, the signs follow the start.
            let neg = estimate_axes(&w1, &w2, (-Vector3::z(), -Vector3::z())).expect("estimates");
            assert!(neg.proximal.angle(&-j1).to_degrees() < 1.0, "{neg:?}");
        }
    }

    #[test]
    fn a_still_or_rigid_pair_has_no_axis_to_estimate() {
        let w: Vec<Vector3<f64>> = (0..200)
            .map(|k| Vector3::new(0.0, 0.0, (k as f64 * 0.1).sin()))
            .collect();
        // Rigidly joined: the same rates in both frames.
        match estimate_axes(&w, &w, (Vector3::z(), Vector3::z())) {
            Err(HingeError::NoMotion(_)) => {}
            other => panic!("{other:?}"),
        }
        assert_eq!(
            estimate_axes(&w[..10], &w[..10], (Vector3::z(), Vector3::z())),
            Err(HingeError::TooFewSamples(10))
        );
        assert!(matches!(
            estimate_axes(&w, &w[..20], (Vector3::z(), Vector3::z())),
            Err(HingeError::Lengths { .. })
        ));
        assert_eq!(
            estimate_axes(&w, &w, (Vector3::zeros(), Vector3::z())),
            Err(HingeError::BadInitial)
        );
    }

    #[test]
    fn the_heading_correction_turns_about_the_long_axis_only() {
        let long = Vector3::new(0.05, 1.0, -0.02).normalize();
        let from = Vector3::z();
        let to = rot(long, 0.3) * Vector3::new(0.0, 0.2, 1.0).normalize();
        let r = heading_correction(&long, &from, &to);
        // A rotation about `long`…
        assert!((r * long - long).norm() < 1e-12);
        assert!((r.transpose() * r - Matrix3::identity()).norm() < 1e-12);
        // …that lines the perpendicular parts up.
        let perp = |v: Vector3<f64>| (v - long * long.dot(&v)).normalize();
        assert!((perp(r * from) - perp(to)).norm() < 1e-9);
        // Along the long axis there is no heading to correct.
        assert_eq!(heading_correction(&long, &long, &to), Matrix3::identity());
    }

    #[test]
    fn recovers_a_hinge_axis_from_orientations() {
        let j1 = rot(Vector3::y(), 16f64.to_radians()) * Vector3::z();
        let j2 = rot(Vector3::y(), -9f64.to_radians())
            * rot(Vector3::x(), 3f64.to_radians())
            * Vector3::z();
        let r0 = *Rotation3::rotation_between(&j2, &j1)
            .expect("axes")
            .matrix();
        let rel: Vec<Matrix3<f64>> = (0..400)
            .map(|k| {
                let ph = k as f64 * 0.03;
                // Flexion 0–60° plus 2° of non-hinge wobble about the distal long axis.
                let theta = 0.5 * (1.0 - ph.cos());
                rot(j1, theta) * r0 * rot(Vector3::y(), 0.035 * (3.0 * ph).sin())
            })
            .collect();
        let est =
            estimate_axes_from_orientations(&rel, (Vector3::z(), Vector3::z())).expect("estimates");
        let (e1, e2) = (
            est.proximal.angle(&j1).to_degrees(),
            est.distal.angle(&j2).to_degrees(),
        );
        assert!(e1 < 1.0 && e2 < 1.0, "{e1:.2}° / {e2:.2}°: {est:?}");
        // No flexion: nothing to estimate.
        let still = vec![r0; 100];
        assert!(matches!(
            estimate_axes_from_orientations(&still, (Vector3::z(), Vector3::z())),
            Err(HingeError::NoFlexion(_))
        ));
    }

    #[test]
    fn the_model_hinge_is_the_knee_flexion_axis() {
        use stride_msk::builtin::{lower_limb, Subject};
        let model = lower_limb(&Subject::new(1.75, 70.0));
        let (femur, tibia) = (
            model.body_index("femur_r").expect("femur"),
            model.body_index("tibia_r").expect("tibia"),
        );
        let (c, a1, a2) = model_axes(&model, femur, tibia).expect("a hinge");
        assert_eq!(model.coordinates[c].name, "knee_angle_r");
        // Flexion about the femur's lateral axis, and the same line seen from the tibia.
        assert!(a1.z.abs() > 0.99, "{a1}");
        let mut poses = Vec::new();
        body_poses(&model, &model.default_q(), &mut poses);
        let rel = poses[femur].rot.transpose() * poses[tibia].rot;
        assert!((rel * a2 - a1).norm() < 1e-6);
        // Not an ancestor: no hinge.
        let pelvis = model.body_index("pelvis").expect("pelvis");
        assert!(model_axes(&model, tibia, pelvis).is_none());
    }
}
