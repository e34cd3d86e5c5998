//! A synthetic walker: a smooth pelvis path, footprints on the floor and feet that roll over
//! them, with the legs solved by inverse kinematics, so the stance foot never slides and the
//! body's centre of mass moves as in normal walking.
//!
//! Everything is a smooth function of time, evaluated in `f64`, so velocities and accelerations
//! come from central differences to better than 1e-6 of their size.
//!
//! World frame W (as in stride): X anterior (walking direction), Y up, Z right; floor at Y = 0.
//! Segment frames (ISB): X anterior, Y along the segment towards proximal, Z right.
//!
//! The gait (phase φ ∈ [0, 1) from right heel strike; the left side half a cycle later), after
//! normal adult walking in Winter, *Biomechanics and Motor Control of Human Movement* (4th ed.,
//! 2009), ch. 4, and Perry & Burnfield, *Gait Analysis* (2nd ed., 2010):
//! - stance 60 % of the cycle, double supports φ ∈ [0, 0.1] and [0.5, 0.6];
//! - pelvis: mean speed v = stride / cycle with a stride of 0.75 H; forward oscillation
//!   0.01 sin 4π(φ − 0.05) m (fastest in double support), vertical −0.02 (1 + cos 4π(φ − 0.05)) m
//!   (lowest in double support, highest in mid-stance), sideways 0.02 sin 2π(φ − 0.05) m
//!   towards the stance foot; tilt 2 cos 4π(φ − 0.1)°, obliquity 4 cos 2π(φ − 0.2)° (right up
//!   in right stance), rotation 5 cos 2πφ° (right side forward at right heel strike);
//! - foot: heel rocker (pitch +20° → 0 about the heel, φ 0–0.08), flat foot (0.08–0.35),
//!   forefoot rocker (0 → −35° about the toe, 0.35–0.6); in swing the ankle follows a
//!   minimum-jerk path to the next footprint, lifted 0.03 H·64 s³(1 − s)³, the pitch turning
//!   back from −35° to +20°;
//! - legs: hip–knee–ankle by two-link inverse kinematics, the knee forward, in the plane of the
//!   leg and the pelvis' forward direction;
//! - trunk counter-rotation −0.6 × pelvis rotation, forward lean 4°; shoulder flexion
//!   −0.5 × (same-side thigh pitch) (arms swing opposite to the legs), elbow flexion
//!   20 + 8 cos 2π(φ − 0.9)°.
//!
//! Standing in N-pose first, then a smooth ramp (`amplitude` 0 → 1) into the gait: every
//! excursion and the step length scale with it, so the first steps are short.
//! Segment lengths and joint positions are stride-core's body model ([`Dimensions`]).

use nalgebra::{Matrix3, Rotation3, UnitQuaternion, Vector3};
use std::f64::consts::PI;
use stride_core::body::{Dimensions, Segment, Side, SEGMENT_COUNT};

pub type V3 = Vector3<f64>;
pub type Q = UnitQuaternion<f64>;

/// Walking parameters.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WalkerParams {
    /// Body height, m.
    pub height_m: f64,
    /// Body mass, kg.
    pub mass_kg: f64,
    /// Gait cycle duration (two steps), s.
    pub cycle_s: f64,
    /// Stride length (two steps) as a fraction of height.
    pub stride_per_height: f64,
    /// Standing in N-pose at the start, s.
    pub stand_s: f64,
    /// Ramp from standing to full walking, s.
    pub ramp_s: f64,
}

impl Default for WalkerParams {
    fn default() -> Self {
        // 1.1 s per cycle (109 steps/min) and a stride of 0.75 H: 1.19 m/s at 1.75 m, a normal
        // self-selected walk.
        WalkerParams {
            height_m: 1.75,
            mass_kg: 72.0,
            cycle_s: 1.1,
            stride_per_height: 0.75,
            stand_s: 2.0,
            ramp_s: 3.0,
        }
    }
}

/// One segment's pose in the world frame.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SegmentPose {
    /// World position of the segment's origin (its proximal joint), m.
    pub origin: V3,
    /// Segment-to-world rotation.
    pub rotation: Q,
}

/// A stride-core vector as f64.
pub fn v64(v: stride_core::math::Vec3) -> V3 {
    V3::new(v.x as f64, v.y as f64, v.z as f64)
}

fn cos2pi(x: f64) -> f64 {
    (2.0 * PI * x).cos()
}
fn sin2pi(x: f64) -> f64 {
    (2.0 * PI * x).sin()
}

/// Pelvis angles (tilt, obliquity, rotation), radians, at right-side phase `phi`.
pub fn pelvis_angles(phi: f64) -> (f64, f64, f64) {
    let d = PI / 180.0;
    (
        2.0 * (4.0 * PI * (phi - 0.1)).cos() * d,
        4.0 * cos2pi(phi - 0.2) * d,
        5.0 * cos2pi(phi) * d,
    )
}

fn rx(a: f64) -> Q {
    Q::from_axis_angle(&V3::x_axis(), a)
}
fn ry(a: f64) -> Q {
    Q::from_axis_angle(&V3::y_axis(), a)
}
fn rz(a: f64) -> Q {
    Q::from_axis_angle(&V3::z_axis(), a)
}

/// Smooth step from 0 to 1 over [0, 1] (zero velocity and acceleration at both ends).
fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * x * (x * (6.0 * x - 15.0) + 10.0)
}

/// ∫₀ˣ smoothstep = x⁶ − 3x⁵ + 2.5x⁴ on [0, 1].
fn smoothstep_integral(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x.powi(4) * (x * x - 3.0 * x + 2.5)
}

/// Rotation whose columns are the given frame axes (world coordinates).
fn from_axes(x: V3, y: V3, z: V3) -> Q {
    Q::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        x, y, z,
    ])))
}

const HEEL_STRIKE_PITCH: f64 = 20.0 * PI / 180.0;
const TOE_OFF_PITCH: f64 = -35.0 * PI / 180.0;
const FOOT_FLAT: f64 = 0.08;
const HEEL_OFF: f64 = 0.35;
const TOE_OFF: f64 = 0.6;

/// The walker. Poses are pure functions of time.
#[derive(Clone, Debug)]
pub struct Walker {
    pub params: WalkerParams,
    pub dims: Dimensions,
    /// Pelvis height in the gait (the legs reach at most 99 % of their length).
    walk_height: f64,
    /// Heel strike: how far ahead of the pelvis the heel lands, m.
    reach: f64,
}

impl Walker {
    pub fn new(params: WalkerParams) -> Self {
        let dims = Dimensions::from_height(params.height_m as f32);
        let stride = params.stride_per_height * params.height_m;
        let mut w = Walker {
            params,
            dims,
            walk_height: dims.hip_height() as f64,
            reach: 0.0,
        };
        // Where the heel lands ahead of the pelvis: the choice that lets the pelvis ride
        // highest (the legs straightest) over the cycle — a coarse grid, then golden section.
        let height_at = |w: &mut Walker, reach: f64| {
            w.reach = reach;
            w.fit_height()
        };
        let grid: Vec<f64> = (0..=16)
            .map(|k| (0.1 + 0.35 * k as f64 / 16.0) * stride)
            .collect();
        let best =
            grid.iter()
                .map(|&r| (r, height_at(&mut w, r)))
                .fold(
                    (grid[0], f64::MIN),
                    |acc, x| if x.1 > acc.1 { x } else { acc },
                );
        let step = 0.35 * stride / 16.0;
        let (mut a, mut b) = (best.0 - step, best.0 + step);
        let g = 0.5 * (5f64.sqrt() - 1.0);
        for _ in 0..20 {
            let (c, d) = (b - g * (b - a), a + g * (b - a));
            if height_at(&mut w, c) > height_at(&mut w, d) {
                b = d;
            } else {
                a = c;
            }
        }
        w.reach = 0.5 * (a + b);
        w.walk_height = w.fit_height();
        w
    }

    /// Mean walking speed at full gait, m/s.
    pub fn speed(&self) -> f64 {
        self.params.stride_per_height * self.params.height_m / self.params.cycle_s
    }

    /// Gait amplitude in [0, 1]: 0 standing, 1 walking.
    pub fn amplitude(&self, t: f64) -> f64 {
        smoothstep((t - self.params.stand_s) / self.params.ramp_s)
    }

    /// Phase of the right leg's gait cycle at time t.
    pub fn phase(&self, t: f64) -> f64 {
        ((t - self.params.stand_s) / self.params.cycle_s).rem_euclid(1.0)
    }

    /// Distance walked by the pelvis' mean motion, m.
    fn progression(&self, t: f64) -> f64 {
        let p = &self.params;
        let tw = (t - p.stand_s).max(0.0);
        self.speed() * (p.ramp_s * smoothstep_integral(tw / p.ramp_s) + (tw - p.ramp_s).max(0.0))
    }

    /// Heel and toe points of the foot, foot frame.
    fn foot_points(&self) -> [V3; 2] {
        self.dims.foot_points().map(v64)
    }

    /// Pelvis origin and orientation at time t, for pelvis height `height`.
    fn pelvis(&self, t: f64, height: f64) -> (V3, Q) {
        let amp = self.amplitude(t);
        let phi = self.phase(t);
        let stand = self.dims.hip_height() as f64;
        // The pelvis lowers to its walking height over the first half of the ramp, before the
        // steps lengthen (so the legs can always reach); g ~ amp³ at the start keeps the knees'
        // bending out of the straight N-pose smooth.
        let y0 = stand + smoothstep(2.0 * amp) * (height - stand);
        let x = self.progression(t) + amp * 0.01 * (4.0 * PI * (phi - 0.05)).sin();
        // Never above y0, so the straight legs of the N-pose are never over-stretched.
        let y = y0 - amp * 0.02 * (1.0 + (4.0 * PI * (phi - 0.05)).cos());
        let z = amp * 0.02 * sin2pi(phi - 0.05);
        let (tilt, obliquity, rotation) = pelvis_angles(phi);
        // Anterior tilt is a negative rotation about Z (X towards −Y).
        let r = ry(amp * rotation) * rx(amp * obliquity) * rz(-amp * tilt);
        (V3::new(x, y, z), r)
    }

    /// The ankle position and foot orientation of `side` at time t.
    fn foot(&self, t: f64, side: Side) -> (V3, Q) {
        let p = &self.params;
        let offset = match side {
            Side::Right => 0.0,
            Side::Left => 0.5,
        };
        let cycles = (t - p.stand_s) / p.cycle_s - offset;
        let k = cycles.floor();
        let phi = cycles - k;
        let t_hs = p.stand_s + (k + offset) * p.cycle_s;
        let z = side.sign() as f64 * 0.5 * self.dims.hip_width as f64;
        let [heel, toe] = self.foot_points();
        // The footprint of the cycle starting at `t0`: where the heel lands (standing, the
        // ankle is under the hip).
        let footprint = |t0: f64| {
            V3::new(
                self.progression(t0) + self.amplitude(t0) * self.reach + heel.x,
                0.0,
                z,
            )
        };
        // Ankle and pitch during stance of the cycle starting at `t0`, at phase `ph`.
        let stance = |t0: f64, ph: f64| -> (V3, f64) {
            let h = footprint(t0);
            let toe_print = h + (toe - heel);
            // The amplitude of the whole stance is that at its heel strike, so the foot comes to
            // rest at toe-off even while the gait ramps up.
            let amp = self.amplitude(t0);
            if ph < FOOT_FLAT {
                let pitch = amp * HEEL_STRIKE_PITCH * (1.0 - smoothstep(ph / FOOT_FLAT));
                (h - rz(pitch) * heel, pitch)
            } else if ph < HEEL_OFF {
                (h - heel, 0.0)
            } else {
                let pitch =
                    amp * TOE_OFF_PITCH * smoothstep((ph - HEEL_OFF) / (TOE_OFF - HEEL_OFF));
                (toe_print - rz(pitch) * toe, pitch)
            }
        };
        if phi < TOE_OFF {
            let (ankle, pitch) = stance(t_hs, phi);
            return (ankle, rz(pitch));
        }
        // Swing: from this cycle's toe-off to the next heel strike.
        let s = (phi - TOE_OFF) / (1.0 - TOE_OFF);
        let (a0, p0) = stance(t_hs, TOE_OFF);
        let (a1, p1) = stance(t_hs + p.cycle_s, 0.0);
        let m = smoothstep(s);
        let lift = self.amplitude(t) * 0.03 * p.height_m * 64.0 * (s * (1.0 - s)).powi(3);
        let ankle = a0 + (a1 - a0) * m + V3::new(0.0, lift, 0.0);
        (ankle, rz(p0 + (p1 - p0) * m))
    }

    /// Knee position for a hip and an ankle: two-link inverse kinematics, the knee forward.
    /// Returns the knee and the leg plane's normal (pointing right).
    fn knee(&self, hip: V3, ankle: V3, forward: V3) -> (V3, V3) {
        let (l1, l2) = (self.dims.thigh as f64, self.dims.shank as f64);
        let along = ankle - hip;
        let d = along.norm().min(l1 + l2);
        let u = along / along.norm().max(1e-9);
        let n = u.cross(&forward).try_normalize(1e-9).unwrap_or(V3::z());
        let cos_b = ((l1 * l1 + d * d - l2 * l2) / (2.0 * l1 * d)).clamp(-1.0, 1.0);
        let b = cos_b.acos();
        (hip + (u * b.cos() + n.cross(&u) * b.sin()) * l1, n)
    }

    /// Largest hip-to-ankle distance from the time the pelvis has lowered (half of the
    /// ramp's amplitude) to two cycles after the ramp, at pelvis height `height`, as a fraction
    /// of the leg length.
    fn max_reach(&self, height: f64) -> f64 {
        let leg = (self.dims.thigh + self.dims.shank) as f64;
        let p = &self.params;
        let span = p.ramp_s + 2.0 * p.cycle_s;
        let mut worst: f64 = 0.0;
        for k in 0..1000 {
            let t = p.stand_s + span * k as f64 / 1000.0;
            if self.amplitude(t) < 0.5 {
                continue;
            }
            let (pelvis, r) = self.pelvis(t, height);
            for side in Side::BOTH {
                let hip = pelvis + r * v64(self.dims.joint_offset(side.thigh()));
                let (ankle, _) = self.foot(t, side);
                worst = worst.max((ankle - hip).norm() / leg);
            }
        }
        worst
    }

    /// The pelvis height at which the legs reach at most 99 % of their length.
    fn fit_height(&self) -> f64 {
        let (mut lo, mut hi) = (
            0.5 * self.dims.hip_height() as f64,
            self.dims.hip_height() as f64,
        );
        for _ in 0..40 {
            let mid = 0.5 * (lo + hi);
            if self.max_reach(mid) > 0.99 {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        lo
    }

    /// World poses of all 17 segments at time `t` (s).
    pub fn poses(&self, t: f64) -> [SegmentPose; SEGMENT_COUNT] {
        let amp = self.amplitude(t);
        let phi = self.phase(t);
        let (pelvis, r_pelvis) = self.pelvis(t, self.walk_height);
        let (_, _, rotation) = pelvis_angles(phi);
        let r_trunk = ry(-0.6 * amp * rotation) * rz(-amp * 4f64.to_radians());
        let mut r = [Q::identity(); SEGMENT_COUNT];
        r[Segment::Pelvis.index()] = r_pelvis;
        for s in [
            Segment::Sternum,
            Segment::Head,
            Segment::RightShoulder,
            Segment::LeftShoulder,
        ] {
            r[s.index()] = r_trunk;
        }
        let forward = r_pelvis * V3::x();
        let mut poses = [SegmentPose {
            origin: V3::zeros(),
            rotation: Q::identity(),
        }; SEGMENT_COUNT];
        let mut thigh_pitch = [0.0; 2];
        for side in Side::BOTH {
            let hip = pelvis + r_pelvis * v64(self.dims.joint_offset(side.thigh()));
            let (ankle, r_foot) = self.foot(t, side);
            let (knee, n) = self.knee(hip, ankle, forward);
            let y_th = (hip - knee).normalize();
            let y_sh = (knee - ankle).normalize();
            let z_th = (n - y_th * n.dot(&y_th)).normalize();
            let z_sh = (n - y_sh * n.dot(&y_sh)).normalize();
            r[side.thigh().index()] = from_axes(y_th.cross(&z_th), y_th, z_th);
            r[side.shank().index()] = from_axes(y_sh.cross(&z_sh), y_sh, z_sh);
            r[side.foot().index()] = r_foot;
            thigh_pitch[side as usize] = (-y_th.x).atan2(y_th.y);
        }
        for side in Side::BOTH {
            let leg_phi = match side {
                Side::Right => phi,
                Side::Left => (phi + 0.5).rem_euclid(1.0),
            };
            let (upper_arm, forearm, hand) = match side {
                Side::Right => (
                    Segment::RightUpperArm,
                    Segment::RightForearm,
                    Segment::RightHand,
                ),
                Side::Left => (
                    Segment::LeftUpperArm,
                    Segment::LeftForearm,
                    Segment::LeftHand,
                ),
            };
            // Arm swing opposite to the same-side thigh.
            let r_ua = r_trunk * rz(-0.5 * thigh_pitch[side as usize]);
            let r_fa = r_ua * rz(amp * (20.0 + 8.0 * cos2pi(leg_phi - 0.9)).to_radians());
            r[upper_arm.index()] = r_ua;
            r[forearm.index()] = r_fa;
            r[hand.index()] = r_fa;
        }
        for s in Segment::ALL {
            let origin = match s.parent() {
                None => pelvis,
                Some(p) => poses[p.index()].origin + r[p.index()] * v64(self.dims.joint_offset(s)),
            };
            poses[s.index()] = SegmentPose {
                origin,
                rotation: r[s.index()],
            };
        }
        poses
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stands_in_n_pose_with_segments_aligned_to_the_world() {
        let w = Walker::new(WalkerParams::default());
        let poses = w.poses(0.5);
        for p in poses {
            assert!(p.rotation.angle() < 1e-6, "{:?}", p.rotation);
        }
        let pelvis = poses[Segment::Pelvis.index()].origin;
        assert!(
            (pelvis.y - w.dims.hip_height() as f64).abs() < 1e-9,
            "hip height {}",
            pelvis.y
        );
    }

    fn contact_points(w: &Walker, t: f64, side: Side) -> [V3; 2] {
        let p = w.poses(t)[side.foot().index()];
        w.foot_points().map(|fp| p.origin + p.rotation * fp)
    }

    #[test]
    fn walks_at_a_normal_speed_and_the_stance_foot_rolls_without_sliding() {
        let p = WalkerParams::default();
        let w = Walker::new(p);
        assert!(w.speed() > 1.1 && w.speed() < 1.5, "speed {}", w.speed());
        let t0 = p.stand_s + 4.0 * p.cycle_s;
        // Heel fixed in the heel rocker and flat foot, toe fixed in the forefoot rocker.
        let still = |a: f64, b: f64, point: usize| {
            let first = contact_points(&w, t0 + a * p.cycle_s, Side::Right)[point];
            for k in 0..=10 {
                let ph = a + (b - a) * k as f64 / 10.0;
                let q = contact_points(&w, t0 + ph * p.cycle_s, Side::Right)[point];
                assert!(
                    (q - first).norm() < 1e-9 && q.y.abs() < 1e-9,
                    "point {point} moved at φ={ph}"
                );
            }
        };
        still(0.0, HEEL_OFF, 0);
        still(FOOT_FLAT, TOE_OFF, 1);
        // In mid-swing the foot moves at two to three times walking speed.
        let a = w.poses(t0 + 0.8 * p.cycle_s)[Segment::RightFoot.index()].origin;
        let b = w.poses(t0 + 0.8 * p.cycle_s + 0.01)[Segment::RightFoot.index()].origin;
        assert!((b - a).norm() / 0.01 > 2.0 * w.speed() * 0.8);
    }

    #[test]
    fn knees_flex_as_in_walking_and_the_feet_stay_above_the_floor() {
        let p = WalkerParams::default();
        let w = Walker::new(p);
        let t0 = p.stand_s + 4.0 * p.cycle_s;
        let (mut stance_max, mut swing_max) = (0.0f64, 0.0f64);
        for k in 0..200 {
            let ph = k as f64 / 200.0;
            let poses = w.poses(t0 + ph * p.cycle_s);
            let rel = poses[Segment::RightUpperLeg.index()].rotation.inverse()
                * poses[Segment::RightLowerLeg.index()].rotation;
            let knee = rel.angle().to_degrees();
            if ph < TOE_OFF {
                stance_max = stance_max.max(knee)
            } else {
                swing_max = swing_max.max(knee)
            }
        }
        // Crouched (the IK keeps the legs below 99 % of full reach, and a knee hinge is all
        // the walker has to shorten the leg): up to 60° in stance, where people reach 20°.
        assert!(
            (10.0..60.0).contains(&stance_max),
            "stance knee {stance_max}°"
        );
        assert!((35.0..75.0).contains(&swing_max), "swing knee {swing_max}°");
        for k in 0..3000 {
            let t = k as f64 * 0.004;
            for side in Side::BOTH {
                for q in contact_points(&w, t, side) {
                    assert!(q.y > -1e-9, "{side:?} foot at {} m at t={t}", q.y);
                }
            }
        }
    }

    #[test]
    fn the_legs_always_reach_the_feet() {
        let w = Walker::new(WalkerParams::default());
        let leg = (w.dims.thigh + w.dims.shank) as f64;
        for k in 0..4000 {
            let t = k as f64 * 0.0025;
            let (pelvis, r) = w.pelvis(t, w.walk_height);
            for side in Side::BOTH {
                let hip = pelvis + r * v64(w.dims.joint_offset(side.thigh()));
                let d = (w.foot(t, side).0 - hip).norm();
                assert!(
                    d <= leg * (1.0 + 1e-12),
                    "{side:?} leg over-stretched ({:.4} of its length) at t={t}",
                    d / leg
                );
                // The chain puts the foot where the foot path says.
                let chain = w.poses(t)[side.foot().index()].origin;
                assert!((chain - w.foot(t, side).0).norm() < 1e-9);
            }
        }
    }

    #[test]
    fn the_pelvis_moves_smoothly() {
        let w = Walker::new(WalkerParams::default());
        let h = 1e-3;
        let p = |t: f64| w.poses(t)[Segment::Pelvis.index()].origin;
        for k in 1..10_000 {
            let t = k as f64 * h;
            let a = (p(t + h) - 2.0 * p(t) + p(t - h)) / (h * h);
            // Normal walking: about ±3 m/s² vertically, ±1.5 m/s² forwards.
            assert!(
                a.norm() < 5.0,
                "pelvis acceleration {} m/s² at t={t}",
                a.norm()
            );
        }
    }
}
