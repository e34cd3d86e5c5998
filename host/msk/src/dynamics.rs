//! Inverse dynamics in generalised coordinates: a recursive Newton–Euler pass (Featherstone,
//! *Rigid Body Dynamics Algorithms*, 2008, ch. 5; Luh, Walker & Paul 1980) with vectors in ground.
//!
//! Each joint's motion comes from its spatial transform (see [`super::model`]): with
//! `R_FM = R(θ1,a1)R(θ2,a2)R(θ3,a3)` and `t = Σ s_i a_i` in F, the partial angular velocity of
//! coordinate k (a column of the joint's motion subspace) is `Σ_i ∂θ_i/∂q_k · g_i` with
//! `g_i = R(θ1,a1)…R(θ_{i−1},a_{i−1}) a_i`, and the partial linear velocity is `Σ_i ∂s_i/∂q_k a_i`.
//! The velocity-product terms follow by differentiating these in time (the functions' second
//! derivatives give the coupled-knee terms). The backward pass sums, per subtree, the force and the
//! moment about the ground origin needed to produce the bodies' motion against gravity and the
//! external loads; `τ_k` is that wrench projected on coordinate k's partial velocities.
//! No mass matrix is formed.

use super::model::{axis_rotation, Model, Xform};
use nalgebra::{Matrix3, Vector3};

/// An external load on a body, in ground: force through `point`, plus a free `torque`.
#[derive(Clone, Copy, Debug)]
pub struct BodyLoad {
    pub body: usize,
    pub force: Vector3<f64>,
    pub point: Vector3<f64>,
    pub torque: Vector3<f64>,
}

#[derive(Clone, Copy, Debug)]
struct BodyState {
    x: Xform,
    w: Vector3<f64>,
    dw: Vector3<f64>,
    v: Vector3<f64>,
    a: Vector3<f64>,
}

impl Default for BodyState {
    fn default() -> Self {
        Self {
            x: Xform::identity(),
            w: Vector3::zeros(),
            dw: Vector3::zeros(),
            v: Vector3::zeros(),
            a: Vector3::zeros(),
        }
    }
}

/// Reusable buffers for [`inverse_dynamics`].
#[derive(Default)]
pub struct IdWork {
    states: Vec<BodyState>,
    /// Per joint: per joint coordinate, (ω_k, v_k at the ground origin) in ground.
    partials: Vec<Vec<(Vector3<f64>, Vector3<f64>)>>,
    force: Vec<Vector3<f64>>,
    moment: Vec<Vector3<f64>>,
}

/// Generalised forces `τ` (model coordinate order) for `q`, `u = q̇`, `a = q̈` and external loads.
pub fn inverse_dynamics(
    model: &Model,
    q: &[f64],
    u: &[f64],
    a: &[f64],
    loads: &[BodyLoad],
    work: &mut IdWork,
    tau: &mut Vec<f64>,
) {
    let nb = model.bodies.len();
    work.states.clear();
    work.states.resize(nb, BodyState::default());
    work.partials.resize(model.joints.len(), Vec::new());
    for &ji in &model.tree_order {
        let j = &model.joints[ji];
        let p = work.states[j.parent_body];
        // Parent frame F, fixed in the parent body.
        let x_gf = p.x.compose(&j.parent_offset);
        let d_pf = x_gf.trans - p.x.trans;
        let v_f = p.v + p.w.cross(&d_pf);
        let a_f = p.a + p.dw.cross(&d_pf) + p.w.cross(&p.w.cross(&d_pf));

        // Across the joint, in F.
        let mut cum = Matrix3::identity();
        let mut w_rel = Vector3::zeros();
        let mut dw_rel = Vector3::zeros();
        let parts = &mut work.partials[ji];
        parts.clear();
        parts.resize(j.coords.len(), (Vector3::zeros(), Vector3::zeros()));
        for ax in &j.axes[..3] {
            let (qc, uc, ac) = ax.coord.map_or((0.0, 0.0, 0.0), |c| (q[c], u[c], a[c]));
            let (th, d1, d2) = ax.func.eval(qc);
            let g = cum * ax.axis;
            let thd = d1 * uc;
            let thdd = d2 * uc * uc + d1 * ac;
            dw_rel += g * thdd + w_rel.cross(&g) * thd;
            w_rel += g * thd;
            if let Some(c) = ax.coord {
                if let Some(k) = j.coords.iter().position(|&x| x == c) {
                    parts[k].0 += g * d1;
                }
            }
            if th != 0.0 {
                cum *= axis_rotation(&ax.axis, th);
            }
        }
        let mut t = Vector3::zeros();
        let mut v_rel = Vector3::zeros();
        let mut a_rel = Vector3::zeros();
        for ax in &j.axes[3..] {
            let (qc, uc, ac) = ax.coord.map_or((0.0, 0.0, 0.0), |c| (q[c], u[c], a[c]));
            let (s, d1, d2) = ax.func.eval(qc);
            t += ax.axis * s;
            v_rel += ax.axis * (d1 * uc);
            a_rel += ax.axis * (d2 * uc * uc + d1 * ac);
            if let Some(c) = ax.coord {
                if let Some(k) = j.coords.iter().position(|&x| x == c) {
                    parts[k].1 += ax.axis * d1;
                }
            }
        }
        let r_gf = x_gf.rot;
        let x_gm = Xform {
            rot: r_gf * cum,
            trans: x_gf.trans + r_gf * t,
        };
        let d = r_gf * t;
        let w_rel_g = r_gf * w_rel;
        let v_rel_g = r_gf * v_rel;
        let w_m = p.w + w_rel_g;
        let dw_m = p.dw + r_gf * dw_rel + p.w.cross(&w_rel_g);
        let v_m = v_f + p.w.cross(&d) + v_rel_g;
        let a_m = a_f
            + p.dw.cross(&d)
            + p.w.cross(&p.w.cross(&d))
            + 2.0 * p.w.cross(&v_rel_g)
            + r_gf * a_rel;
        // Partial velocities in ground, linear part at the ground origin.
        for pk in parts.iter_mut() {
            let wk = r_gf * pk.0;
            let vk = r_gf * pk.1 + wk.cross(&(-x_gm.trans));
            *pk = (wk, vk);
        }
        // The child body, fixed to M.
        let x_gb = x_gm.compose(&j.child_offset.inverse());
        let e = x_gb.trans - x_gm.trans;
        work.states[j.child_body] = BodyState {
            x: x_gb,
            w: w_m,
            dw: dw_m,
            v: v_m + w_m.cross(&e),
            a: a_m + dw_m.cross(&e) + w_m.cross(&w_m.cross(&e)),
        };
    }

    // Per body: the force and the moment about the ground origin it needs.
    work.force.clear();
    work.force.resize(nb, Vector3::zeros());
    work.moment.clear();
    work.moment.resize(nb, Vector3::zeros());
    for (bi, b) in model.bodies.iter().enumerate().skip(1) {
        if b.joint.is_none() {
            continue;
        }
        let s = &work.states[bi];
        let r = s.x.rot * b.com;
        let c = s.x.trans + r;
        let a_c = s.a + s.dw.cross(&r) + s.w.cross(&s.w.cross(&r));
        let i_g = s.x.rot * b.inertia * s.x.rot.transpose();
        let f = b.mass * (a_c - model.gravity);
        work.force[bi] = f;
        work.moment[bi] = i_g * s.dw + s.w.cross(&(i_g * s.w)) + c.cross(&f);
    }
    for l in loads {
        work.force[l.body] -= l.force;
        work.moment[l.body] -= l.point.cross(&l.force) + l.torque;
    }
    // Subtree sums, leaves first; project on each coordinate.
    tau.clear();
    tau.resize(model.coordinates.len(), 0.0);
    for &ji in model.tree_order.iter().rev() {
        let j = &model.joints[ji];
        let (f, m) = (work.force[j.child_body], work.moment[j.child_body]);
        // Summed: a coordinate that a coupler constraint carries into another joint (a patella
        // following the knee) moves both joints' subtrees.
        for (k, &c) in j.coords.iter().enumerate() {
            let (wk, vk) = work.partials[ji][k];
            tau[c] += wk.dot(&m) + vk.dot(&f);
        }
        work.force[j.parent_body] += f;
        work.moment[j.parent_body] += m;
    }
}
