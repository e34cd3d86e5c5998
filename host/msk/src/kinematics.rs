//! Forward kinematics, muscle-tendon lengths and moment arms.
//!
//! Moment arms are `r = −∂L/∂q` (the generalised force per newton of tension; Sherman, Seth &
//! Delp 2013, "What is a moment arm?", ASME IDETC), through the whole coupled chain: the joint's
//! spatial transform functions (e.g. the knee's spline-driven translations) and the moving path
//! points move with the coordinate. They are computed by central differences (step 1e-6) with the
//! set of active conditional points held at that of the unperturbed pose, as OpenSim's
//! moment-arm solver does with the path of the current state.

use super::model::{axis_rotation, Joint, Model, PathPoint, PointKind, Xform};
use nalgebra::{Matrix3, Vector3};

/// The transform `X_FM(q)` across a joint.
pub fn joint_transform(j: &Joint, q: &[f64]) -> Xform {
    let mut rot = Matrix3::identity();
    for a in &j.axes[..3] {
        let th = a.func.value(a.coord.map_or(0.0, |c| q[c]));
        if th != 0.0 {
            rot *= axis_rotation(&a.axis, th);
        }
    }
    let mut trans = Vector3::zeros();
    for a in &j.axes[3..] {
        let s = a.func.value(a.coord.map_or(0.0, |c| q[c]));
        trans += a.axis * s;
    }
    Xform { rot, trans }
}

/// Pose of every body in ground (index 0 = ground = identity).
pub fn body_poses(model: &Model, q: &[f64], out: &mut Vec<Xform>) {
    out.clear();
    out.resize(model.bodies.len(), Xform::identity());
    for &ji in &model.tree_order {
        let j = &model.joints[ji];
        let x_gf = out[j.parent_body].compose(&j.parent_offset);
        let x_gm = x_gf.compose(&joint_transform(j, q));
        out[j.child_body] = x_gm.compose(&j.child_offset.inverse());
    }
}

/// Location of a path point in its body frame.
pub fn point_in_body(p: &PathPoint, q: &[f64]) -> Vector3<f64> {
    let loc = match &p.kind {
        PointKind::Moving { loc } => Vector3::new(
            loc[0].0.value(loc[0].1.map_or(0.0, |c| q[c])),
            loc[1].0.value(loc[1].1.map_or(0.0, |c| q[c])),
            loc[2].0.value(loc[2].1.map_or(0.0, |c| q[c])),
        ),
        _ => p.location,
    };
    p.frame.apply(&loc)
}

/// Is the point part of the path at `q`?
pub fn point_active(p: &PathPoint, q: &[f64]) -> bool {
    match &p.kind {
        PointKind::Conditional { coord, range } => q[*coord] >= range[0] && q[*coord] <= range[1],
        _ => true,
    }
}

/// Length of a path through its points with the given active flags.
pub fn path_length(points: &[PathPoint], active: &[bool], poses: &[Xform], q: &[f64]) -> f64 {
    let mut len = 0.0;
    let mut prev: Option<Vector3<f64>> = None;
    for (p, &on) in points.iter().zip(active) {
        if !on {
            continue;
        }
        let g = poses[p.body].apply(&point_in_body(p, q));
        if let Some(pr) = prev {
            len += (g - pr).norm();
        }
        prev = Some(g);
    }
    len
}

/// Muscle-tendon lengths and moment arms at one pose.
#[derive(Clone, Debug, Default)]
pub struct Geometry {
    /// Per muscle.
    pub lengths: Vec<f64>,
    /// Per muscle, per entry of its `spanned` coordinates.
    pub moment_arms: Vec<Vec<f64>>,
}

/// Reusable buffers for [`geometry`].
#[derive(Default)]
pub struct GeometryWork {
    poses: Vec<Xform>,
    active: Vec<Vec<bool>>,
    qp: Vec<f64>,
    plus: Vec<f64>,
}

pub const MOMENT_ARM_STEP: f64 = 1e-6;

/// Lengths and moment arms of every muscle at `q`.
pub fn geometry(model: &Model, q: &[f64], work: &mut GeometryWork, out: &mut Geometry) {
    let nm = model.muscles.len();
    body_poses(model, q, &mut work.poses);
    work.active.resize(nm, Vec::new());
    out.lengths.resize(nm, 0.0);
    out.moment_arms.resize(nm, Vec::new());
    for (i, m) in model.muscles.iter().enumerate() {
        work.active[i].clear();
        work.active[i].extend(m.points.iter().map(|p| point_active(p, q)));
        out.lengths[i] = path_length(&m.points, &work.active[i], &work.poses, q);
        out.moment_arms[i].clear();
        out.moment_arms[i].resize(m.spanned.len(), 0.0);
    }
    let h = MOMENT_ARM_STEP;
    work.qp.clear();
    work.qp.extend_from_slice(q);
    work.plus.resize(nm, 0.0);
    #[allow(clippy::needless_range_loop)]
    for k in 0..model.coordinates.len() {
        if !model.muscles.iter().any(|m| m.spanned.contains(&k)) {
            continue;
        }
        work.qp[k] = q[k] + h;
        body_poses(model, &work.qp, &mut work.poses);
        for (i, m) in model.muscles.iter().enumerate() {
            if m.spanned.contains(&k) {
                work.plus[i] = path_length(&m.points, &work.active[i], &work.poses, &work.qp);
            }
        }
        work.qp[k] = q[k] - h;
        body_poses(model, &work.qp, &mut work.poses);
        for (i, m) in model.muscles.iter().enumerate() {
            if let Some(pos) = m.spanned.iter().position(|&c| c == k) {
                let minus = path_length(&m.points, &work.active[i], &work.poses, &work.qp);
                out.moment_arms[i][pos] = -(work.plus[i] - minus) / (2.0 * h);
            }
        }
        work.qp[k] = q[k];
    }
}
