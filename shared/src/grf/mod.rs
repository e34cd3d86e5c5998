//! Ground reaction forces and moments on the hub: whole-body Newton–Euler from the segments'
//! motion, gait events from the feet's contacts, and the split between the feet in double
//! support by the smooth transition assumption (Ren, Jones & Howard, *J. Biomech.* 41(12):
//! 2750–2759, 2008), as in Karatsidis et al. (2017).
//!
//! With g the gravity vector and P a point on the floor below the pelvis:
//! `F = Σ mᵢ (aᵢ − g)`, `M_P = Σ [(cᵢ − P) × mᵢ (aᵢ − g) + Iᵢ αᵢ + ωᵢ × (Iᵢ ωᵢ)]`, `Iᵢ = Rᵢ Jᵢ Rᵢᵀ`.
//! Each COM's acceleration comes from its sensor's: `aᵢ = a_s + α × r + ω × (ω × r)` (r from the
//! sensor to the COM). On the floor (Y = 0), `M_P = (COP − P) × F + T ŷ` gives the centre of
//! pressure and the free moment T. Work per frame is fixed: 17 segments, two feet.

use crate::body::{BodyModel, Segment, Side, SEGMENT_COUNT};
use crate::imu::STANDARD_GRAVITY;
use crate::math::Vector;
use crate::math::{Mat3, Quat, Vec3};
use crate::protocol::{Contact, FootLoad};
use crate::time::Instant;

/// Tuning of [`GrfEstimator`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GrfParams {
    /// Double-support duration assumed before one has been measured, s.
    pub initial_double_support_s: f32,
    /// Measured double supports outside this range are ignored, s.
    pub double_support_range_s: (f32, f32),
    /// Below this vertical force there is no centre of pressure, N.
    pub min_vertical_n: f32,
}

impl Default for GrfParams {
    fn default() -> Self {
        // About 12 % of a 1.1 s gait cycle (Perry & Burnfield 2010: 10–12 % per double support).
        GrfParams {
            initial_double_support_s: 0.13,
            double_support_range_s: (0.03, 0.6),
            min_vertical_n: 20.0,
        }
    }
}

/// The kinematics the estimator needs for one frame, all in the world frame.
pub struct BodyState<'a> {
    pub t: Instant,
    /// Segment-to-world orientations.
    pub orientation: &'a [Quat; SEGMENT_COUNT],
    /// Angular velocities in each segment's frame, rad/s.
    pub angular_velocity: &'a [Vec3; SEGMENT_COUNT],
    /// Angular accelerations in each segment's frame, rad/s² (from the gyros at the sample
    /// rate; the estimator differences the angular velocities when this is all zero).
    pub angular_acceleration: &'a [Vec3; SEGMENT_COUNT],
    /// Linear acceleration of each segment's sensor, gravity removed, m/s².
    pub sensor_acceleration: &'a [Vec3; SEGMENT_COUNT],
    /// Segment origins, m.
    pub origins: &'a [Vec3; SEGMENT_COUNT],
    /// Right (0) and left (1) foot on the floor.
    pub foot_contact: [bool; 2],
    /// Heel and toe of each foot, world, m, and which of them are on the floor.
    pub foot_points: [[Vec3; 2]; 2],
    pub point_contact: [[bool; 2]; 2],
}

/// Total ground reaction about a floor point.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Wrench {
    pub force: Vec3,
    pub moment: Vec3,
    /// The point the moment is about (on the floor), m.
    pub point: Vec3,
}

/// Whole-body Newton–Euler: the ground's total force and moment about `point`; `alpha` the
/// angular accelerations in each segment's frame, rad/s².
pub fn newton_euler(
    model: &BodyModel,
    s: &BodyState,
    alpha: &[Vec3; SEGMENT_COUNT],
    point: Vec3,
) -> Wrench {
    let g_up = Vec3::new(0.0, STANDARD_GRAVITY, 0.0); // −g
    let (mut force, mut moment) = (Vec3::ZERO, Vec3::ZERO);
    for seg in Segment::ALL {
        let i = seg.index();
        let inertia = &model.segments[i];
        if inertia.mass <= 0.0 {
            continue;
        }
        // Five rotations by the segment's orientation: as a matrix.
        let q = Mat3::from_quat(s.orientation[i]);
        let w = q.rotate(s.angular_velocity[i]);
        let r = q.rotate(inertia.com_from_sensor);
        let a = s.sensor_acceleration[i] + q.rotate(alpha[i]).cross(r) + w.cross(w.cross(r));
        let c = s.origins[i] + q.rotate(inertia.com);
        let f = (a + g_up).scale(inertia.mass);
        force += f;
        // Iα and ω × Iω, computed in segment axes where J is diagonal.
        let j = inertia.inertia;
        let mul = |v: Vec3| Vec3::new(j.x * v.x, j.y * v.y, j.z * v.z);
        let w_s = s.angular_velocity[i];
        let local = mul(alpha[i]) + w_s.cross(mul(w_s));
        moment += (c - point).cross(f) + q.rotate(local);
    }
    Wrench {
        force,
        moment,
        point,
    }
}

/// Centre of pressure on the floor (X, Z relative to the wrench's point) and free moment.
pub fn centre_of_pressure(w: &Wrench, min_vertical: f32) -> Option<([f32; 2], f32)> {
    let (f, m) = (w.force, w.moment);
    // NaN compares false: no COP for a NaN force either.
    if f.y.partial_cmp(&min_vertical) != Some(core::cmp::Ordering::Greater) {
        return None;
    }
    let x = m.z / f.y;
    let z = -m.x / f.y;
    let free = m.y - (z * f.x - x * f.z);
    Some(([x, z], free))
}

/// The trailing foot's share in double support at time `t` after the leading foot's heel
/// strike, for a double support lasting `t_ds`: `(vertical, mediolateral and moments, AP)`.
pub fn smooth_transition(t: f32, t_ds: f32) -> (f32, f32) {
    let x = crate::math::clamp(t / t_ds, 0.0, 1.0);
    let f = libm::expf(-(2.0 * x) * (2.0 * x) * (2.0 * x));
    let k1 = libm::expf(4.0 / 9.0);
    let k2 = 0.5 * libm::expf(-4.0 / 3.0);
    let u = 2.0 * (x - 1.0 / 3.0);
    let f_ap = k1 * libm::expf(-u * u) - 2.0 * k2 * x;
    (f, crate::math::clamp(f_ap, 0.0, 1.0))
}

/// Gait events and the split, per frame.
#[derive(Clone, Copy, Debug)]
pub struct GrfEstimator {
    params: GrfParams,
    prev: Option<(Instant, [Vec3; SEGMENT_COUNT])>,
    contact: [bool; 2],
    heel_strike: [Option<Instant>; 2],
    double_support: Option<(Side, Instant)>,
    t_ds: f32,
    /// Heel strikes seen per foot.
    pub heel_strikes: [u32; 2],
}

/// One frame's result.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GrfOutput {
    pub total: Wrench,
    /// Right (0) and left (1).
    pub feet: [FootLoad; 2],
}

impl GrfEstimator {
    pub const fn new(params: GrfParams) -> Self {
        GrfEstimator {
            t_ds: params.initial_double_support_s,
            params,
            prev: None,
            contact: [false; 2],
            heel_strike: [None; 2],
            double_support: None,
            heel_strikes: [0; 2],
        }
    }

    /// The double-support duration used for the split, s.
    pub fn double_support_s(&self) -> f32 {
        self.t_ds
    }

    pub fn update(&mut self, model: &BodyModel, s: &BodyState) -> GrfOutput {
        // Angular accelerations (segment frames): given (from the gyros), or by differencing the
        // world angular velocities between frames. Those are kept only while needed: after
        // given ones, the first frame without has none.
        let given = s
            .angular_acceleration
            .iter()
            .any(|a| a.norm_squared() > 0.0);
        let differenced: [Vec3; SEGMENT_COUNT];
        let alpha = if given {
            self.prev = None;
            s.angular_acceleration
        } else {
            let w_world: [Vec3; SEGMENT_COUNT] =
                core::array::from_fn(|i| s.orientation[i].rotate(s.angular_velocity[i]));
            let dt_us = self
                .prev
                .and_then(|(t0, _)| s.t.since(t0))
                .filter(|&us| us > 0 && us < 100_000);
            let alpha = core::array::from_fn(|i| match (self.prev, dt_us) {
                (Some((_, w0)), Some(us)) => s.orientation[i]
                    .conj()
                    .rotate((w_world[i] - w0[i]).scale(1e6 / us as f32)),
                _ => Vec3::ZERO,
            });
            self.prev = Some((s.t, w_world));
            differenced = alpha;
            &differenced
        };

        let pelvis = s.origins[Segment::Pelvis.index()];
        let point = Vec3::new(pelvis.x, 0.0, pelvis.z);
        let total = newton_euler(model, s, alpha, point);
        self.events(s.t, s.foot_contact);
        let share = self.shares(s.t);
        let ap_force = self.anteroposterior(model, s, &total, &share);
        let cops = self.double_support_cops(s, &total, &share, point);
        let mut feet = [FootLoad::default(); 2];
        for side in Side::BOTH {
            let k = side as usize;
            let (vert, _) = share[k];
            let wrench = Wrench {
                force: Vec3::new(ap_force[k], total.force.y * vert, total.force.z * vert),
                moment: total.moment.scale(vert),
                point,
            };
            let (mut cop, mut free) = match centre_of_pressure(&wrench, self.params.min_vertical_n)
            {
                Some((c, t)) => (c, t),
                None => ([f32::NAN; 2], f32::NAN),
            };
            if let (Some(c), Some((_, t_total))) = (
                cops[k],
                centre_of_pressure(&total, self.params.min_vertical_n),
            ) {
                if vert > 0.0 {
                    cop = c;
                    free = t_total * vert;
                }
            }
            feet[k] = FootLoad {
                force: Vector::from_vec3(wrench.force),
                cop,
                free_moment: free,
                contact: if s.foot_contact[k] {
                    Contact::Stance
                } else {
                    Contact::Swing
                },
            };
        }
        GrfOutput { total, feet }
    }

    /// Each foot's centre of pressure in double support (relative to `point`): at its own
    /// contact points, all shifted by one offset so that their average weighted by the vertical
    /// shares is the Newton–Euler centre of pressure (the total moment is kept). `None` outside
    /// double support, where the split of the total moment already gives it.
    fn double_support_cops(
        &self,
        s: &BodyState,
        total: &Wrench,
        share: &[(f32, f32); 2],
        point: Vec3,
    ) -> [Option<[f32; 2]>; 2] {
        if !(self.contact == [true, true] && self.double_support.is_some()) {
            return [None; 2];
        }
        let Some((cop_total, _)) = centre_of_pressure(total, self.params.min_vertical_n) else {
            return [None; 2];
        };
        let mut contact = [[0.0f32; 2]; 2];
        for (c, (points, on)) in contact
            .iter_mut()
            .zip(s.foot_points.iter().zip(s.point_contact.iter()))
        {
            let (mut x, mut z, mut n) = (0.0, 0.0, 0.0);
            for (p, _) in points.iter().zip(on.iter()).filter(|(_, on)| **on) {
                x += p.x - point.x;
                z += p.z - point.z;
                n += 1.0;
            }
            if n == 0.0 {
                return [None; 2];
            }
            *c = [x / n, z / n];
        }
        let w = [share[0].0, share[1].0];
        let sum = w[0] + w[1];
        if sum.is_nan() || sum <= 0.0 {
            return [None; 2];
        }
        let shift = [
            cop_total[0] - (w[0] * contact[0][0] + w[1] * contact[1][0]) / sum,
            cop_total[1] - (w[0] * contact[0][1] + w[1] * contact[1][1]) / sum,
        ];
        [0, 1].map(|k| Some([contact[k][0] + shift[0], contact[k][1] + shift[1]]))
    }

    /// Each foot's anteroposterior force. In single support the stance foot takes it all. In
    /// double support the leading foot brakes while the trailing one pushes, which a split of
    /// the total cannot give: each foot's force is first pointed from its contact towards the
    /// whole-body COM (an inverted pendulum per foot, with Ren's vertical shares), and what
    /// that leaves of the total is split by Ren's anteroposterior shares. The sum stays the
    /// Newton–Euler total.
    fn anteroposterior(
        &self,
        model: &BodyModel,
        s: &BodyState,
        total: &Wrench,
        share: &[(f32, f32); 2],
    ) -> [f32; 2] {
        let split = [total.force.x * share[0].1, total.force.x * share[1].1];
        if !(self.contact == [true, true] && self.double_support.is_some()) {
            return split;
        }
        let (mut com, mut mass) = (Vec3::ZERO, 0.0);
        for i in 0..SEGMENT_COUNT {
            let m = model.segments[i].mass;
            com += (s.origins[i] + s.orientation[i].rotate(model.segments[i].com)).scale(m);
            mass += m;
        }
        let com = com.scale(1.0 / mass);
        if com.y.is_nan() || com.y <= 0.2 {
            return split;
        }
        let mut pendulum = [0.0f32; 2];
        for k in 0..2 {
            let (mut x, mut n) = (0.0, 0.0);
            for j in 0..2 {
                if s.point_contact[k][j] {
                    x += s.foot_points[k][j].x;
                    n += 1.0;
                }
            }
            if n == 0.0 {
                return split;
            }
            pendulum[k] = total.force.y * share[k].0 * (com.x - x / n) / com.y;
        }
        let rest = total.force.x - pendulum[0] - pendulum[1];
        [
            pendulum[0] + rest * share[0].1,
            pendulum[1] + rest * share[1].1,
        ]
    }

    fn events(&mut self, t: Instant, contact: [bool; 2]) {
        for side in Side::BOTH {
            let k = side as usize;
            if contact[k] && !self.contact[k] {
                self.heel_strike[k] = Some(t);
                self.heel_strikes[k] = self.heel_strikes[k].wrapping_add(1);
                // A double support starts when the other foot was already down.
                let other = 1 - k;
                if contact[other] && self.contact[other] {
                    self.double_support = Some((side, t));
                }
            }
        }
        // A double support ends when either foot leaves: that duration is the next one's guess.
        if let Some((_, start)) = self.double_support {
            if !(contact[0] && contact[1]) {
                if let Some(us) = t.since(start) {
                    let d = crate::time::seconds(us);
                    let (lo, hi) = self.params.double_support_range_s;
                    if d >= lo && d <= hi {
                        self.t_ds = d;
                    }
                }
                self.double_support = None;
            }
        }
        self.contact = contact;
    }

    /// `(vertical, AP)` shares of the right and left foot.
    fn shares(&self, t: Instant) -> [(f32, f32); 2] {
        match (self.contact, self.double_support) {
            ([true, true], Some((leading, start))) => {
                let dt = crate::time::seconds(t.since(start).unwrap_or(0));
                let (f, f_ap) = smooth_transition(dt, self.t_ds);
                let mut s = [(0.0, 0.0); 2];
                s[leading as usize] = (1.0 - f, 1.0 - f_ap);
                s[1 - leading as usize] = (f, f_ap);
                s
            }
            // Both down without a heel strike seen (standing): share equally.
            ([true, true], None) => [(0.5, 0.5); 2],
            ([true, false], _) => [(1.0, 1.0), (0.0, 0.0)],
            ([false, true], _) => [(0.0, 0.0), (1.0, 1.0)],
            ([false, false], _) => [(0.0, 0.0); 2],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_smooth_transition_hands_over_completely() {
        let (f0, a0) = smooth_transition(0.0, 0.12);
        let (f1, a1) = smooth_transition(0.12, 0.12);
        assert!((f0 - 1.0).abs() < 1e-6 && (a0 - 1.0).abs() < 1e-5);
        assert!(f1 < 1e-3 && a1.abs() < 1e-5);
        // Monotone in vertical.
        let mut last = 2.0;
        for k in 0..=24 {
            let (f, _) = smooth_transition(k as f32 * 0.005, 0.12);
            assert!(f <= last);
            last = f;
        }
    }

    #[test]
    fn a_body_standing_still_weighs_its_mass_with_the_cop_under_its_com() {
        let model = BodyModel::from_height_mass(1.75, 70.0);
        let q = [Quat::IDENTITY; SEGMENT_COUNT];
        let zero = [Vec3::ZERO; SEGMENT_COUNT];
        let origins = crate::body::kinematics::origins(
            &model.dims,
            &q,
            Vec3::new(0.3, model.dims.hip_height(), 0.0),
        );
        let s = BodyState {
            t: Instant::ZERO,
            orientation: &q,
            angular_velocity: &zero,
            angular_acceleration: &zero,
            sensor_acceleration: &zero,
            origins: &origins,
            foot_contact: [true, true],
            foot_points: [[Vec3::ZERO; 2]; 2],
            point_contact: [[true; 2]; 2],
        };
        let mut est = GrfEstimator::new(GrfParams::default());
        let out = est.update(&model, &s);
        assert!((out.total.force.y - 70.0 * STANDARD_GRAVITY).abs() < 0.01);
        assert!(out.total.force.x.abs() < 1e-4 && out.total.force.z.abs() < 1e-4);
        let coms = crate::body::kinematics::com_positions(&model, &q, &origins);
        let com_x: f32 = coms
            .iter()
            .zip(model.segments.iter())
            .map(|(c, s)| c.x * s.mass)
            .sum::<f32>()
            / 70.0;
        let (cop, free) = centre_of_pressure(&out.total, 20.0).unwrap_or(([f32::NAN; 2], f32::NAN));
        assert!(
            (cop[0] + 0.3 - com_x).abs() < 1e-4,
            "COP {cop:?} vs COM x {com_x}"
        );
        assert!(cop[1].abs() < 1e-4 && free.abs() < 1e-4);
        for foot in out.feet {
            assert!((foot.force.v.y - 35.0 * STANDARD_GRAVITY).abs() < 0.01);
            assert_eq!(foot.contact, Contact::Stance);
        }
    }
}
