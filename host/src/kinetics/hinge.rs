//! Functional hinge axes from gyroscopes, and the registration that puts a model's hinge on them.
//!
//! An N-pose fixes each leg segment's inclination well (standing, its long axis is vertical)
//! but not its heading about that axis: a thigh sensor's frame may be turned a few degrees, or
//! a marker-defined thigh frame may carry its lateral axis from a moment when the thigh was
//! rotated. A model knee with one flexion axis then flexes about the wrong line and the
//! orientation fit trades the error into hip rotation and ab/adduction.
//!
//! The knee's functional axis follows from the two segments' angular velocities alone (Seel,
//! Raisch & Schauer, "IMU-based joint angle measurement for gait analysis", *Sensors* 14(4):
//! 6891–6909, 2014): for a hinge with axis `j1` in the proximal segment's frame and `j2` in the
//! distal one's, the angular velocity components perpendicular to the axis are the same
//! vector in both segments, so `‖ω1 × j1‖ = ‖ω2 × j2‖` at every instant, whatever the
//! segments' orientations. The axes minimise `Σ (‖ω1 × j1‖ − ‖ω2 × j2‖)²` over a stretch of
//! walking; solved here by damped Gauss–Newton on the two unit spheres, started from the
//! model's own axes (which also fixes the sign the criterion leaves open).
//!
//! [`heading_correction`] then turns a segment's registration about its long axis so that the
//! model's axis lies, seen from above the long axis, along the functional one.

use super::orientation_ik::OrientationIk;
use stride_msk::kinematics::body_poses;
use stride_msk::model::{Model, MotionType};
use nalgebra::{Matrix3, Matrix4, Rotation3, Unit, Vector3, Vector4};
use stride_core::body::Segment;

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
        let a = super::orientation_ik::rotation_vector(&(plus * minus.transpose())) / (2.0 * h);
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

/// How a functional knee axis changes the thigh and shank registrations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KneeAxisAlignment {
    /// Turn each segment's registration about its long axis (the N-pose's blind direction).
    Heading,
    /// The smallest rotation that puts the model's axis on the functional one.
    Full,
}

/// What the functional knee axis is estimated from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AxisSource {
    /// The segments' angular velocities ([`estimate_axes`], Seel et al. 2014).
    Gyroscopes,
    /// The segments' orientations ([`estimate_axes_from_orientations`]).
    Orientations,
}

/// What becomes of each foot's registration when the knee alignment turns its shank.
///
/// The model's ankle axis is fixed in the shank body (gait2392's is oblique, 10° from the
/// tibia's Z in the transverse plane): turning the shank's registration turns that axis under a
/// foot whose registration stayed as the N-pose left it, and the fit then bends the subtalar
/// joint to reconcile them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnkleAlignment {
    /// The foot's registration stays as the N-pose left it.
    Off,
    /// The foot's registration turns with its shank's: in the N-pose both bodies' targets turn
    /// by the same world rotation, so the model's ankle and subtalar stay in their default pose
    /// there (the foot's sole stays level: the shank's turn is about its long axis, which
    /// stands vertical in the N-pose).
    FollowShank,
    /// The foot's registration turns about the foot's vertical axis so that the model's ankle
    /// axis lies, seen from above, along the functional one estimated from the shank's and
    /// foot's relative orientations ([`estimate_axes_from_orientations`]), after the knee's turn.
    Orientations,
}

/// Functional knee axes: where from, how they turn the registrations, and what the feet do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KneeAxes {
    pub source: AxisSource,
    pub alignment: KneeAxisAlignment,
    pub ankle: AnkleAlignment,
}

/// Per frame, per stride segment: the segment-to-world orientation and the angular velocity
/// in the segment's frame.
pub type SegmentMotion = Vec<(Matrix3<f64>, Vector3<f64>)>;

/// Puts each knee of the model on the functional axis estimated from the thigh's and shank's
/// motion (`frames`), by turning their registrations in `ik`, and the feet as `how.ankle` says
/// (`calibration`: the segments' measured orientations in the N-pose, by segment). Returns one
/// note per knee and foot: the correction or why none.
pub fn align_knees(
    model: &Model,
    ik: &mut OrientationIk,
    frames: &[SegmentMotion],
    calibration: &[Matrix3<f64>],
    how: KneeAxes,
) -> Vec<String> {
    let alignment = how.alignment;
    let mut notes = Vec::new();
    for (thigh, shank, foot) in [
        (
            Segment::RightUpperLeg,
            Segment::RightLowerLeg,
            Segment::RightFoot,
        ),
        (
            Segment::LeftUpperLeg,
            Segment::LeftLowerLeg,
            Segment::LeftFoot,
        ),
    ] {
        let targets = &ik.mapping().targets;
        let (Some(kt), Some(ks)) = (
            targets.iter().position(|t| t.segment == thigh),
            targets.iter().position(|t| t.segment == shank),
        ) else {
            continue;
        };
        let (bt, bs) = (targets[kt].body, targets[ks].body);
        let Some((coord, axis_thigh, axis_shank)) = model_axes(model, bt, bs) else {
            notes.push(format!(
                "{} → {}: no rotational coordinate between the bodies: knee axis not aligned",
                model.bodies[bt].name, model.bodies[bs].name
            ));
            continue;
        };
        let a1 = ik.registration(kt) * axis_thigh;
        let a2 = ik.registration(ks) * axis_shank;
        let name = &model.coordinates[coord].name;
        let estimate = match how.source {
            AxisSource::Gyroscopes => {
                let w1: Vec<Vector3<f64>> = frames.iter().map(|f| f[thigh.index()].1).collect();
                let w2: Vec<Vector3<f64>> = frames.iter().map(|f| f[shank.index()].1).collect();
                estimate_axes(&w1, &w2, (a1, a2))
            }
            AxisSource::Orientations => {
                let rel: Vec<Matrix3<f64>> = frames
                    .iter()
                    .map(|f| f[thigh.index()].0.transpose() * f[shank.index()].0)
                    .collect();
                estimate_axes_from_orientations(&rel, (a1, a2))
            }
        };
        let (source, unit) = match how.source {
            AxisSource::Gyroscopes => ("gyroscopes, Seel et al. 2014", "rad/s"),
            AxisSource::Orientations => ("orientations", "rad"),
        };
        match estimate {
            Err(e) => notes.push(format!("{name}: knee axis not aligned: {e}")),
            Ok(axes) => {
                let turn = |from: &Vector3<f64>, to: &Vector3<f64>| match alignment {
                    KneeAxisAlignment::Heading => heading_correction(&Vector3::y(), from, to),
                    KneeAxisAlignment::Full => Rotation3::rotation_between(from, to)
                        .map_or(Matrix3::identity(), |r| *r.matrix()),
                };
                let (r1, r2) = (turn(&a1, &axes.proximal), turn(&a2, &axes.distal));
                let deg = |r: &Matrix3<f64>| {
                    super::orientation_ik::rotation_vector(r)
                        .norm()
                        .to_degrees()
                };
                notes.push(format!(
                    "{name}: functional axis ({source}, {} samples, residual {:.3} {unit}) {:.1}° from the model's in the {}, {:.1}° in the {}: registrations turned {:.1}° / {:.1}°",
                    axes.samples,
                    axes.residual,
                    a1.angle(&axes.proximal).to_degrees(),
                    thigh.name(),
                    a2.angle(&axes.distal).to_degrees(),
                    shank.name(),
                    deg(&r1),
                    deg(&r2),
                ));
                ik.rotate_registration(kt, &r1);
                ik.rotate_registration(ks, &r2);
                if let Some(note) = align_foot(
                    model,
                    ik,
                    frames,
                    calibration,
                    (shank, foot),
                    &r2,
                    how.ankle,
                ) {
                    notes.push(note);
                }
            }
        }
    }
    notes
}

/// The foot's part of [`align_knees`] once `shank`'s registration has turned by `shank_turn`
/// (a rotation in the shank's frame).
fn align_foot(
    model: &Model,
    ik: &mut OrientationIk,
    frames: &[SegmentMotion],
    calibration: &[Matrix3<f64>],
    (shank, foot): (Segment, Segment),
    shank_turn: &Matrix3<f64>,
    how: AnkleAlignment,
) -> Option<String> {
    if how == AnkleAlignment::Off {
        return None;
    }
    let targets = &ik.mapping().targets;
    let ks = targets.iter().position(|t| t.segment == shank)?;
    let kf = targets.iter().position(|t| t.segment == foot)?;
    let (bs, bf) = (targets[ks].body, targets[kf].body);
    let (cs, cf) = (
        calibration.get(shank.index())?,
        calibration.get(foot.index())?,
    );
    let deg = |r: &Matrix3<f64>| {
        super::orientation_ik::rotation_vector(r)
            .norm()
            .to_degrees()
    };
    let turn = match how {
        AnkleAlignment::Off => return None,
        AnkleAlignment::FollowShank => {
            // The shank's turn in the world in the N-pose, seen in the foot's frame there.
            let world = cs * shank_turn * cs.transpose();
            let r = cf.transpose() * world * cf;
            ik.rotate_registration(kf, &r);
            return Some(format!(
                "{}: registration turned {:.1}° with the {}",
                foot.name(),
                deg(&r),
                shank.name()
            ));
        }
        AnkleAlignment::Orientations => {
            let Some((coord, axis_shank, axis_foot)) = model_axes(model, bs, bf) else {
                return Some(format!(
                    "{} → {}: no rotational coordinate between the bodies: ankle axis not aligned",
                    model.bodies[bs].name, model.bodies[bf].name
                ));
            };
            let a1 = ik.registration(ks) * axis_shank;
            let a2 = ik.registration(kf) * axis_foot;
            let rel: Vec<Matrix3<f64>> = frames
                .iter()
                .map(|f| f[shank.index()].0.transpose() * f[foot.index()].0)
                .collect();
            let name = &model.coordinates[coord].name;
            match estimate_axes_from_orientations(&rel, (a1, a2)) {
                Err(e) => return Some(format!("{name}: ankle axis not aligned: {e}")),
                Ok(axes) => {
                    let r = heading_correction(&Vector3::y(), &a2, &axes.distal);
                    let note = format!(
                        "{name}: functional axis (orientations, {} samples, residual {:.3} rad) {:.1}° from the model's in the {}, {:.1}° in the {}: foot registration turned {:.1}°",
                        axes.samples,
                        axes.residual,
                        a1.angle(&axes.proximal).to_degrees(),
                        shank.name(),
                        a2.angle(&axes.distal).to_degrees(),
                        foot.name(),
                        deg(&r)
                    );
                    (r, note)
                }
            }
        }
    };
    ik.rotate_registration(kf, &turn.0);
    Some(turn.1)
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

    /// A walk of the built-in model (2.5 strides at 100 Hz) whose subject stood in the N-pose
    /// with the right leg turned in by 12° (hip rotation), foot and all; the registration takes
    /// the model's default pose for it. Returns the model, the mapping (the right foot left out
    /// unless `with_foot`), the N-pose orientations, the walk's coordinates, and per frame the
    /// segments' orientations and their motion.
    #[allow(clippy::type_complexity)]
    fn walk_with_a_leg_turned_in_the_n_pose(
        with_foot: bool,
    ) -> (
        Model,
        crate::kinetics::mapping::Mapping,
        Vec<Matrix3<f64>>,
        Vec<Vec<f64>>,
        Vec<Vec<Matrix3<f64>>>,
        Vec<SegmentMotion>,
    ) {
        use stride_msk::builtin::{lower_limb, Subject};
        use crate::kinetics::mapping::Mapping;
        use stride_core::body::SEGMENT_COUNT;
        let model = lower_limb(&Subject::new(1.75, 70.0));
        let mut mapping = Mapping::default_for(&model).expect("maps");
        if !with_foot {
            mapping.targets.retain(|t| t.segment != Segment::RightFoot);
        }
        let coord = |n: &str| model.coordinate_index(n).expect(n);
        let q0 = model.default_q();
        let segments_at = |q: &[f64]| {
            let mut poses = Vec::new();
            body_poses(&model, q, &mut poses);
            let mut r = vec![Matrix3::identity(); SEGMENT_COUNT];
            for t in &mapping.targets {
                r[t.segment.index()] = poses[t.body].rot;
            }
            r
        };
        let mut q_cal = q0.clone();
        q_cal[coord("hip_rotation_r")] = 12f64.to_radians();
        let cal = segments_at(&q_cal);
        let (dt, n) = (0.01, 250);
        let walk: Vec<Vec<f64>> = (0..=n)
            .map(|k| {
                let ph = 2.0 * std::f64::consts::PI * k as f64 * dt;
                let mut q = q0.clone();
                for (name, v) in [
                    ("pelvis_rotation", 0.1 * ph.sin()),
                    ("pelvis_list", 0.05 * (2.0 * ph + 0.3).sin()),
                    ("pelvis_tilt", 0.04 * (2.0 * ph).cos()),
                    ("hip_flexion_r", 0.1 + 0.4 * ph.sin()),
                    ("hip_adduction_r", 0.05 * (ph + 0.5).sin()),
                    (
                        "hip_rotation_r",
                        12f64.to_radians() + 0.06 * (2.0 * ph).sin(),
                    ),
                    ("knee_angle_r", -0.55 * (1.0 - (ph + 1.2).cos())),
                    ("ankle_angle_r", 0.2 * (ph + 2.0).sin()),
                    ("subtalar_angle_r", 0.08 * (ph + 0.4).sin()),
                ] {
                    q[coord(name)] = v;
                }
                q
            })
            .collect();
        let orientations: Vec<Vec<Matrix3<f64>>> = walk.iter().map(|q| segments_at(q)).collect();
        let frames: Vec<SegmentMotion> = (0..n)
            .map(|k| {
                (0..SEGMENT_COUNT)
                    .map(|s| {
                        let (a, b) = (orientations[k][s], orientations[k + 1][s]);
                        let w =
                            crate::kinetics::orientation_ik::rotation_vector(&(a.transpose() * b))
                                / dt;
                        (a, w)
                    })
                    .collect()
            })
            .collect();
        (model, mapping, cal, walk, orientations, frames)
    }

    /// Worst error over the walk of each named coordinate, degrees.
    fn worst_errors(
        model: &Model,
        ik: &mut OrientationIk,
        walk: &[Vec<f64>],
        orientations: &[Vec<Matrix3<f64>>],
        names: &[&str],
    ) -> Vec<f64> {
        let mut q = model.default_q();
        let cs: Vec<usize> = names
            .iter()
            .map(|n| model.coordinate_index(n).expect(n))
            .collect();
        let mut worst = vec![0f64; cs.len()];
        for (k, truth) in walk.iter().enumerate().take(orientations.len() - 1) {
            ik.solve(model, &orientations[k], &mut q);
            for (w, &c) in worst.iter_mut().zip(&cs) {
                *w = w.max((q[c] - truth[c]).abs().to_degrees());
            }
        }
        worst
    }

    /// Aligning the knee recovers the walk's hip rotation, which the N-pose registration gets
    /// wrong (the foot, turned with the leg, left out: see the next test).
    #[test]
    fn aligning_the_knee_removes_a_leg_turned_in_the_n_pose() {
        use crate::kinetics::orientation_ik::IkSettings;
        let (model, mapping, cal, walk, orientations, frames) =
            walk_with_a_leg_turned_in_the_n_pose(false);
        let plain = worst_errors(
            &model,
            &mut OrientationIk::new(&model, mapping.clone(), &cal, IkSettings::default()),
            &walk,
            &orientations,
            &["hip_rotation_r"],
        )[0];
        assert!(
            plain > 8.0,
            "the N-pose registration should be off: {plain:.2}°"
        );
        for source in [AxisSource::Orientations, AxisSource::Gyroscopes] {
            let mut ik = OrientationIk::new(&model, mapping.clone(), &cal, IkSettings::default());
            let notes = align_knees(
                &model,
                &mut ik,
                &frames,
                &cal,
                KneeAxes {
                    source,
                    alignment: KneeAxisAlignment::Heading,
                    ankle: AnkleAlignment::Off,
                },
            );
            assert!(
                notes[0].starts_with("knee_angle_r: functional axis"),
                "{notes:?}"
            );
            let aligned =
                worst_errors(&model, &mut ik, &walk, &orientations, &["hip_rotation_r"])[0];
            assert!(aligned < 0.5, "{source:?}: {aligned:.2}° ({notes:?})");
        }
    }

    /// With the foot fitted too, a shank turned without its foot leaves the model's ankle and
    /// subtalar to make up the turn; turned with the shank, the foot needs none of it.
    #[test]
    fn a_foot_turned_with_its_shank_keeps_the_ankle_and_subtalar_right() {
        use crate::kinetics::orientation_ik::IkSettings;
        let (model, mapping, cal, walk, orientations, frames) =
            walk_with_a_leg_turned_in_the_n_pose(true);
        let names = ["hip_rotation_r", "subtalar_angle_r", "ankle_angle_r"];
        let settings = IkSettings {
            hold_subtalar: false,
            ..IkSettings::default()
        };
        let run = |ankle: AnkleAlignment| {
            let mut ik = OrientationIk::new(&model, mapping.clone(), &cal, settings);
            let notes = align_knees(
                &model,
                &mut ik,
                &frames,
                &cal,
                KneeAxes {
                    source: AxisSource::Orientations,
                    alignment: KneeAxisAlignment::Heading,
                    ankle,
                },
            );
            (
                worst_errors(&model, &mut ik, &walk, &orientations, &names),
                notes,
            )
        };
        let (off, _) = run(AnkleAlignment::Off);
        assert!(
            off[0] > 2.0 || off[1] > 2.0,
            "the unturned foot should pull the fit: {off:?}"
        );
        let (follow, notes) = run(AnkleAlignment::FollowShank);
        assert!(
            notes
                .iter()
                .any(|n| n.starts_with("right_foot: registration turned")),
            "{notes:?}"
        );
        for (name, e) in names.iter().zip(&follow) {
            assert!(*e < 0.5, "{name}: {e:.2}° ({follow:?}, {notes:?})");
        }
    }
}
