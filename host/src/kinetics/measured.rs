//! The reference run (OMC-MGRF): the model driven by a motion with measured ground reactions
//! (force plates) applied as external loads, the same recruitment of muscles and pelvis
//! residuals, and the same joint reactions as the prediction.

use super::actuators::{reserve_actuators, residual_actuators};
use super::contact;
use super::error::KineticsError;
use super::options::KineticsOptions;
use super::output::{empty_kinetics, record, residual_names, FootReaction, Kinetics};
use super::problem::{fill_muscles_and_actuators, Problem};
use super::reaction::{self, body_motion, joint_reactions};
use super::solve::solve_frame;
use stride_msk::analyze::Motion;
use stride_msk::dynamics::{inverse_dynamics, IdWork};
use stride_msk::external::ExternalLoads;
use stride_msk::kinematics::{body_poses, geometry, Geometry, GeometryWork};
use stride_msk::model::Model;

/// The reference run (OMC-MGRF): the same model with measured ground reactions; pelvis residuals
/// of `residual_strength` (N, N·m) absorb the dynamic inconsistency between motion and plates.
pub fn measured(
    model: &Model,
    motion: &Motion,
    loads: &ExternalLoads,
    residual_strength: f64,
    opts: &KineticsOptions,
    warnings: &mut Vec<String>,
) -> Result<Kinetics, KineticsError> {
    measured_carried(
        model,
        motion,
        loads,
        None,
        residual_strength,
        opts,
        warnings,
    )
}

/// The coordinates of `motion` at time `t`, linear between its frames (clamped at the ends).
fn coordinates_at(motion: &Motion, t: f64, out: &mut Vec<f64>) {
    let times = &motion.times;
    out.clear();
    let i = times.partition_point(|&x| x < t);
    if i == 0 || i >= times.len() {
        let k = if i == 0 { 0 } else { times.len() - 1 };
        out.extend_from_slice(&motion.q[k]);
        return;
    }
    let (ta, tb) = (times[i - 1], times[i]);
    let w = if tb > ta { (t - ta) / (tb - ta) } else { 0.0 };
    out.extend(
        motion.q[i - 1]
            .iter()
            .zip(&motion.q[i])
            .map(|(a, b)| a * (1.0 - w) + b * w),
    );
}

/// [`measured`], with each external load carried by its body from `carrier` (the motion the
/// loads were measured with, e.g. the optical IK) onto `motion`: its point keeps its place in
/// the body's frame, its force and torque their direction in ground (gravity's, which the
/// floor's reaction follows, not a misregistered foot's). With `motion` driven by IMUs this
/// applies the plates' forces where they act on the IMU-driven feet, so the joint reactions
/// that follow show the motion's effect alone, not the feet's misplacement against the
/// plates (which a prediction, whose forces act on the model's own feet, does not have).
/// `None`: the loads as measured, in ground.
pub fn measured_carried(
    model: &Model,
    motion: &Motion,
    loads: &ExternalLoads,
    carrier: Option<&Motion>,
    residual_strength: f64,
    opts: &KineticsOptions,
    warnings: &mut Vec<String>,
) -> Result<Kinetics, KineticsError> {
    let mut carrier_q = Vec::new();
    let mut carrier_poses = Vec::new();
    warnings.extend(loads.uncovered(&motion.times));
    let mut residuals =
        residual_actuators(model, residual_strength, residual_strength, f64::INFINITY);
    residuals.extend(reserve_actuators(model));
    let mut prob = Problem::new(
        model,
        &[],
        residuals.clone(),
        opts.exponent,
        None,
        opts.cone,
        warnings,
    );
    let joints = reaction::reported_joints(model);
    let feet = contact::foot_geometry(model, opts.ankle_height)?;
    let mut out = empty_kinetics(model, &joints);
    (out.residual_names, out.residual_coordinates) = residual_names(&prob);
    let mut gw = GeometryWork::default();
    let mut idw = IdWork::default();
    let mut poses = Vec::new();
    let mut tau = Vec::new();
    let mut body_loads = Vec::new();
    for f in 0..motion.times.len() {
        let (q, u, a) = (&motion.q[f], &motion.u[f], &motion.a[f]);
        let mut g = Geometry::default();
        geometry(model, q, &mut gw, &mut g);
        body_poses(model, q, &mut poses);
        match carrier {
            None => loads.at(motion.times[f], &poses, &mut body_loads),
            Some(c) => {
                coordinates_at(c, motion.times[f], &mut carrier_q);
                body_poses(model, &carrier_q, &mut carrier_poses);
                loads.at(motion.times[f], &carrier_poses, &mut body_loads);
                for l in body_loads.iter_mut() {
                    let (from, to) = (&carrier_poses[l.body], &poses[l.body]);
                    l.point = to.apply(&from.inverse().apply(&l.point));
                }
            }
        }
        inverse_dynamics(model, q, u, a, &body_loads, &mut idw, &mut tau);
        fill_muscles_and_actuators(&mut prob, &g, &tau);
        let (x, failure) = solve_frame(&mut prob)?;
        let nm = prob.n_muscles;
        let muscle_forces: Vec<f64> = (0..nm)
            .map(|i| x[i] * model.muscles[i].max_isometric_force)
            .collect();
        // A load belongs to the foot whose subtree holds its body.
        let side_of = |b: usize| -> Option<usize> {
            let mut x = b;
            loop {
                if x == feet[0].calcn || Some(x) == feet[0].toes {
                    return Some(0);
                }
                if x == feet[1].calcn || Some(x) == feet[1].toes {
                    return Some(1);
                }
                match model.bodies[x].joint {
                    Some(j) => x = model.joints[j].parent_body,
                    None => return None,
                }
            }
        };
        let per_foot = [0, 1].map(|side| {
            FootReaction::from_loads(
                body_loads
                    .iter()
                    .filter(|l| side_of(l.body) == Some(side))
                    .map(|l| (l.force, l.point, l.torque)),
            )
        });
        let bm = body_motion(model, q, u, a);
        let jr = joint_reactions(model, &joints, q, &bm, &muscle_forces, &body_loads);
        record(
            &mut out,
            motion.times[f],
            per_foot,
            jr,
            muscle_forces,
            &prob,
            &x,
            failure,
        );
    }
    Ok(out)
}
