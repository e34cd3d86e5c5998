//! Joint reaction forces and net joint moments from the recruited forces.
//!
//! For a joint whose child subtree is S, Newton–Euler on S (in ground) gives the force the
//! proximal side exerts on S through the joint:
//! `F = Σ_S m (a − g) − F_ext,S − F_mus,S`, where `F_ext,S` are the external loads on S (the
//! ground reaction) and `F_mus,S` the muscles' pull on S (the tension along the path at every path
//! point on S, towards its neighbours). The net joint moment about the joint centre `o`
//! (what muscles and joint structures together carry) is
//! `M = Σ_S [(c − o) × m (a − g) + I α + ω × I ω] − M_ext,S(o)`.
//! Both are expressed in the frame of the joint's long bone (femur for the hip, tibia for knee
//! and ankle): X anterior, Y proximal, Z to the right (OpenSim's convention on both sides, so Z is
//! lateral on the right leg and medial on the left).

#![allow(clippy::needless_range_loop)]

use nalgebra::{Matrix3, Vector3};
use stride_msk::dynamics::BodyLoad;
use stride_msk::kinematics::{body_poses, point_active, point_in_body};
use stride_msk::model::{Model, Xform};

/// Kinematics of every body at one instant (ground frame).
#[derive(Clone, Debug, Default)]
pub struct BodyMotion {
    pub poses: Vec<Xform>,
    /// Angular velocity and acceleration, rad/s, rad/s².
    pub w: Vec<Vector3<f64>>,
    pub dw: Vec<Vector3<f64>>,
    /// Mass-centre position and acceleration.
    pub com: Vec<Vector3<f64>>,
    pub a_com: Vec<Vector3<f64>>,
}

/// Body motion from `q, u, a` by differentiating the pose along the local quadratic path
/// `q(s) = q + u s + ½ a s²` (step `h` s): exact to O(h²).
pub fn body_motion(model: &Model, q: &[f64], u: &[f64], a: &[f64]) -> BodyMotion {
    let h = 1e-3;
    let nb = model.bodies.len();
    let at = |s: f64| {
        let qs: Vec<f64> = (0..q.len())
            .map(|i| q[i] + u[i] * s + 0.5 * a[i] * s * s)
            .collect();
        let mut p = Vec::new();
        body_poses(model, &qs, &mut p);
        p
    };
    let p: Vec<Vec<Xform>> = [-2.0, -1.0, 0.0, 1.0, 2.0]
        .iter()
        .map(|&k| at(k * h))
        .collect();
    let com = |x: &Xform, b: usize| x.apply(&model.bodies[b].com);
    // ω at s from R(s+h) R(s−h)ᵀ.
    let omega = |r1: &Matrix3<f64>, r0: &Matrix3<f64>| {
        super::orientation_ik::rotation_vector(&(r1 * r0.transpose())) / (2.0 * h)
    };
    let mut m = BodyMotion {
        poses: p[2].clone(),
        ..Default::default()
    };
    for b in 0..nb {
        let w0 = omega(&p[3][b].rot, &p[1][b].rot);
        let wp = omega(&p[4][b].rot, &p[2][b].rot);
        let wm = omega(&p[2][b].rot, &p[0][b].rot);
        m.w.push(w0);
        m.dw.push((wp - wm) / (2.0 * h));
        let c0 = com(&p[2][b], b);
        m.com.push(c0);
        m.a_com
            .push((com(&p[3][b], b) - 2.0 * c0 + com(&p[1][b], b)) / (h * h));
    }
    m
}

/// A joint's reaction force on its distal side and its net moment, in the long bone's frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JointReaction {
    /// Force on the distal side, N: [anteroposterior (X), proximodistal (Y), mediolateral (Z)].
    pub force: [f64; 3],
    /// Net moment about the joint centre, N·m: about X (frontal: ab/adduction, eversion),
    /// Y (axial rotation), Z (flexion/extension).
    pub moment: [f64; 3],
    /// Where the force comes from (same frame and components): `force = inertia + ground +
    /// muscles`. Lets an evaluation tell a predicted ground reaction's error from the muscles'.
    pub sources: ForceSources,
}

/// The terms of a joint reaction force, N, in the long bone's frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ForceSources {
    /// `Σ m (a − g)` over the distal subtree: what its motion and weight need.
    pub inertia: [f64; 3],
    /// Minus the external (ground) loads on the subtree.
    pub ground: [f64; 3],
    /// Minus the muscles' pull on the subtree.
    pub muscles: [f64; 3],
}

/// The joints reported: name, the joint's index, and the body whose frame expresses the result.
#[derive(Clone, Debug)]
pub struct ReportedJoint {
    pub name: String,
    pub joint: usize,
    pub frame_body: usize,
    /// Bodies of the distal subtree.
    pub subtree: Vec<bool>,
}

/// Hip, knee and ankle of both sides, found by the joint names of OpenSim's gait models
/// (`hip_r`, `knee_r`, `ankle_r`, …) or else by the bone each carries (`femur_r`, `tibia_r`,
/// `talus_r`); joints a model lacks are left out.
pub fn reported_joints(model: &Model) -> Vec<ReportedJoint> {
    let mut out = Vec::new();
    for side in ["r", "l"] {
        for (name, frame, child) in [
            ("hip", "child", "femur"),
            ("knee", "child", "tibia"),
            ("ankle", "parent", "talus"),
        ] {
            let jname = format!("{name}_{side}");
            // By OpenSim's gait-model name, else by the bone it carries (Rajagopal's knee is
            // `walker_knee_r`).
            let bone = model.body_index(&format!("{child}_{side}"));
            let Some(j) = model
                .joints
                .iter()
                .position(|j| j.name == jname)
                .or_else(|| model.joints.iter().position(|j| Some(j.child_body) == bone))
            else {
                continue;
            };
            let joint = &model.joints[j];
            let frame_body = if frame == "child" {
                joint.child_body
            } else {
                joint.parent_body
            };
            let mut subtree = vec![false; model.bodies.len()];
            for b in 0..model.bodies.len() {
                let mut x = b;
                loop {
                    if x == joint.child_body {
                        subtree[b] = true;
                        break;
                    }
                    match model.bodies[x].joint {
                        Some(jj) => x = model.joints[jj].parent_body,
                        None => break,
                    }
                }
            }
            out.push(ReportedJoint {
                name: jname,
                joint: j,
                frame_body,
                subtree,
            });
        }
    }
    out
}

/// Per muscle, per active path point: (body, point in ground, net pull direction × tension).
fn muscle_point_forces(
    model: &Model,
    q: &[f64],
    poses: &[Xform],
    forces: &[f64],
    out: &mut Vec<(usize, Vector3<f64>, Vector3<f64>)>,
) {
    out.clear();
    for (m, &f) in model.muscles.iter().zip(forces) {
        if f == 0.0 {
            continue;
        }
        let pts: Vec<(usize, Vector3<f64>)> = m
            .points
            .iter()
            .filter(|p| point_active(p, q))
            .map(|p| (p.body, poses[p.body].apply(&point_in_body(p, q))))
            .collect();
        for k in 0..pts.len() {
            let mut pull = Vector3::zeros();
            for nb in [k.wrapping_sub(1), k + 1] {
                if nb < pts.len() {
                    let d = pts[nb].1 - pts[k].1;
                    let n = d.norm();
                    if n > 1e-9 {
                        pull += d / n;
                    }
                }
            }
            out.push((pts[k].0, pts[k].1, pull * f));
        }
    }
}

/// Reactions at the reported joints for one frame.
pub fn joint_reactions(
    model: &Model,
    joints: &[ReportedJoint],
    q: &[f64],
    motion: &BodyMotion,
    muscle_forces: &[f64],
    external: &[BodyLoad],
) -> Vec<JointReaction> {
    let g = model.gravity;
    let mut pulls = Vec::new();
    muscle_point_forces(model, q, &motion.poses, muscle_forces, &mut pulls);
    joints
        .iter()
        .map(|rj| {
            let joint = &model.joints[rj.joint];
            let o = motion.poses[joint.child_body]
                .compose(&joint.child_offset)
                .trans;
            let mut f = Vector3::zeros();
            let mut mo = Vector3::zeros();
            let mut ground = Vector3::zeros();
            let mut muscles = Vector3::zeros();
            for b in 1..model.bodies.len() {
                if !rj.subtree[b] {
                    continue;
                }
                let body = &model.bodies[b];
                let r = motion.poses[b].rot;
                let inertia = r * body.inertia * r.transpose();
                let lin = (motion.a_com[b] - g) * body.mass;
                f += lin;
                mo += (motion.com[b] - o).cross(&lin)
                    + inertia * motion.dw[b]
                    + motion.w[b].cross(&(inertia * motion.w[b]));
            }
            let inertia = f;
            for l in external {
                if rj.subtree[l.body] {
                    ground -= l.force;
                    mo -= (l.point - o).cross(&l.force) + l.torque;
                }
            }
            for (b, _, pull) in &pulls {
                if rj.subtree[*b] {
                    muscles -= pull;
                }
            }
            f += ground + muscles;
            let rt = motion.poses[rj.frame_body].rot.transpose();
            let local = |v: Vector3<f64>| {
                let l = rt * v;
                [l.x, l.y, l.z]
            };
            JointReaction {
                force: local(f),
                moment: local(mo),
                sources: ForceSources {
                    inertia: local(inertia),
                    ground: local(ground),
                    muscles: local(muscles),
                },
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use stride_msk::builtin::{lower_limb, Subject};

    #[test]
    fn a_standing_leg_carries_the_weight_below_each_joint_and_the_floor_load() {
        let model = lower_limb(&Subject::new(1.75, 70.0));
        let joints = reported_joints(&model);
        assert_eq!(joints.len(), 6, "hip, knee, ankle per side");
        let q = model.default_q();
        let zero = vec![0.0; q.len()];
        let motion = body_motion(&model, &q, &zero, &zero);
        let g = model.gravity.norm();
        let below = |rj: &ReportedJoint| -> f64 {
            (0..model.bodies.len())
                .filter(|&b| rj.subtree[b])
                .map(|b| model.bodies[b].mass)
                .sum()
        };
        // No muscles, no floor: each joint holds up what hangs below it.
        let none = vec![0.0; model.muscles.len()];
        let r = joint_reactions(&model, &joints, &q, &motion, &none, &[]);
        for (rj, jr) in joints.iter().zip(&r) {
            let w = below(rj) * g;
            assert!(
                (jr.force[1] - w).abs() < 1e-6 * w.max(1.0),
                "{}: {:?} vs {w}",
                rj.name,
                jr.force
            );
            assert!(
                jr.force[0].abs() < 1e-6 && jr.force[2].abs() < 1e-6,
                "{}",
                rj.name
            );
        }
        // 400 N up under the right calcaneus, 5 cm in front of the ankle: the right ankle is
        // pushed up by it (less the foot's weight) and flexed by its moment.
        let calcn = model.body_index("calcn_r").expect("calcn_r");
        let ankle = joints
            .iter()
            .position(|j| j.name == "ankle_r")
            .expect("ankle_r");
        let joint = &model.joints[joints[ankle].joint];
        let o = motion.poses[joint.child_body]
            .compose(&joint.child_offset)
            .trans;
        let load = stride_msk::dynamics::BodyLoad {
            body: calcn,
            force: nalgebra::Vector3::new(0.0, 400.0, 0.0),
            point: o + nalgebra::Vector3::new(0.05, -0.07, 0.0),
            torque: nalgebra::Vector3::zeros(),
        };
        let r = joint_reactions(&model, &joints, &q, &motion, &none, &[load]);
        let w = below(&joints[ankle]) * g;
        assert!(
            (r[ankle].force[1] - (w - 400.0)).abs() < 1e-6,
            "{:?}",
            r[ankle]
        );
        // The floor's moment about the ankle is 0.05 m × 400 N about +Z; the net joint moment
        // balances it, less the foot's own weight ahead of the ankle.
        let weight_moment: f64 = (0..model.bodies.len())
            .filter(|&b| joints[ankle].subtree[b])
            .map(|b| (motion.com[b].x - o.x) * model.bodies[b].mass * g)
            .sum();
        assert!(
            (r[ankle].moment[2] - (weight_moment - 20.0)).abs() < 1e-6,
            "{:?} vs {}",
            r[ankle].moment,
            weight_moment - 20.0
        );
        // By source: the floor's push is the ground term alone, the weight the inertia term.
        let src = r[ankle].sources;
        assert!((src.ground[1] + 400.0).abs() < 1e-6, "{src:?}");
        assert!((src.inertia[1] - w).abs() < 1e-6, "{src:?}");
        assert!(src.muscles.iter().all(|v| *v == 0.0), "{src:?}");
        // The left leg does not feel it.
        let left = joints
            .iter()
            .position(|j| j.name == "ankle_l")
            .expect("ankle_l");
        let wl = below(&joints[left]) * g;
        assert!((r[left].force[1] - wl).abs() < 1e-6);
        assert!(r[left].sources.ground.iter().all(|v| *v == 0.0));
    }

    #[test]
    fn a_reactions_sources_add_up_to_it_and_muscles_crossing_a_joint_compress_it() {
        let model = lower_limb(&Subject::new(1.75, 70.0));
        let joints = reported_joints(&model);
        let mut q = model.default_q();
        // Some flexion so that paths bend over the joints.
        for (c, k) in model.coordinates.iter().enumerate() {
            if k.name.starts_with("hip_flexion") || k.name.starts_with("knee_angle") {
                q[c] = if k.name.starts_with("knee") {
                    -0.4
                } else {
                    0.3
                };
            }
        }
        let u = vec![0.2; q.len()];
        let a = vec![-1.0; q.len()];
        let motion = body_motion(&model, &q, &u, &a);
        let calcn = model.body_index("calcn_r").expect("calcn_r");
        let load = stride_msk::dynamics::BodyLoad {
            body: calcn,
            force: nalgebra::Vector3::new(50.0, 600.0, -30.0),
            point: motion.poses[calcn].trans,
            torque: nalgebra::Vector3::new(0.0, 2.0, 0.0),
        };
        let none = vec![0.0; model.muscles.len()];
        let active: Vec<f64> = model
            .muscles
            .iter()
            .map(|m| 0.2 * m.max_isometric_force)
            .collect();
        let passive = joint_reactions(&model, &joints, &q, &motion, &none, &[load]);
        let loaded = joint_reactions(&model, &joints, &q, &motion, &active, &[load]);
        for ((rj, p), l) in joints.iter().zip(&passive).zip(&loaded) {
            for k in 0..3 {
                let s = l.sources;
                let sum = s.inertia[k] + s.ground[k] + s.muscles[k];
                assert!((l.force[k] - sum).abs() < 1e-9, "{}: {l:?}", rj.name);
                // Muscles change neither the motion's nor the floor's term.
                assert!((s.inertia[k] - p.sources.inertia[k]).abs() < 1e-9);
                assert!((s.ground[k] - p.sources.ground[k]).abs() < 1e-9);
            }
            // Muscles pull the distal side towards the proximal one: a compressive
            // (negative proximodistal) term, the larger the more muscles cross the joint.
            assert!(
                l.sources.muscles[1] < -100.0,
                "{}: muscles {:?}",
                rj.name,
                l.sources.muscles
            );
        }
    }
}
