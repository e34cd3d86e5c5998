//! A synthetic walker: documented joint-angle curves over the gait cycle drive a 17-segment
//! kinematic chain; the pelvis path follows from keeping the stance foot on the floor.
//!
//! Everything is a smooth function of time, evaluated in `f64`, so velocities and accelerations
//! come from central differences to better than 1e-6 of their size.
//!
//! World frame W (as in stride): X anterior (walking direction), Y up, Z right; floor at Y = 0.
//! Segment frames (ISB): X anterior, Y along the segment towards proximal, Z right.
//!
//! Joint-angle curves (degrees, phase φ ∈ [0, 1) from right heel strike), shaped after the
//! normal adult walking averages in Winter, *Biomechanics and Motor Control of Human Movement*
//! (4th ed., 2009), ch. 4, and Perry & Burnfield, *Gait Analysis* (2010):
//! - hip flexion: 8 + 18 cos 2π(φ − 0.95) + 3 cos 4π(φ − 0.1) — about +28° at terminal swing,
//!   −10° at terminal stance;
//! - knee flexion: 5 + 13 b(φ; 0.15, 0.07) + 57 b(φ; 0.68, 0.14) — the loading-response bump
//!   and the swing peak near 60° (b: a periodic Gaussian bump of given centre and width);
//! - ankle dorsiflexion: 2 − 7 b(0.06, 0.04) + 10 b(0.43, 0.12) − 22 b(0.58, 0.06) — plantar
//!   flexion after heel strike, dorsiflexion in mid/terminal stance, push-off;
//! - hip adduction 4 cos 2π(φ − 0.12) (stance), hip internal rotation 4 cos 2π(φ − 0.05);
//! - pelvis: anterior tilt 2 cos 4π(φ − 0.1) about the standing posture (the static tilt is
//!   part of the segment's anatomical frame, so N-pose stays aligned with the world),
//!   obliquity 4 cos 2π(φ − 0.2) (right side up in right stance), rotation 5 cos 2π φ (right
//!   side forward at right heel strike);
//! - trunk counter-rotation −0.6 × pelvis rotation, forward lean 4°;
//! - shoulder flexion −0.5 × (same-side hip flexion − 10) (arms swing opposite to the legs),
//!   elbow flexion 20 + 8 cos 2π(φ − 0.9).
//!
//! The left side follows the same curves half a cycle later. Support: right foot alone for
//! φ ∈ [0.1, 0.5], left alone for [0.6, 1.0], hand-overs in the double supports between.
//!
//! Segment lengths and joint positions are stride-core's body model ([`Dimensions`]), scaled
//! from height.

use nalgebra::{UnitQuaternion, Vector3};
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
    /// Standing in N-pose at the start, s.
    pub stand_s: f64,
    /// Ramp from standing to full walking, s.
    pub ramp_s: f64,
}

impl Default for WalkerParams {
    fn default() -> Self {
        // 1.14 s per cycle: 105 steps/min, a normal self-selected cadence.
        WalkerParams {
            height_m: 1.75,
            mass_kg: 72.0,
            cycle_s: 1.14,
            stand_s: 2.0,
            ramp_s: 1.5,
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

/// Periodic Gaussian bump centred at `c` with width `w` (both in cycles).
fn bump(phi: f64, c: f64, w: f64) -> f64 {
    let mut d = (phi - c).rem_euclid(1.0);
    if d > 0.5 {
        d -= 1.0;
    }
    (-0.5 * (d / w).powi(2)).exp()
}

fn cos2pi(x: f64) -> f64 {
    (2.0 * PI * x).cos()
}

/// Joint angles (radians) of one side at phase `phi` (from that side's heel strike).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LegAngles {
    pub hip_flexion: f64,
    pub hip_adduction: f64,
    pub hip_rotation: f64,
    pub knee_flexion: f64,
    pub ankle_dorsiflexion: f64,
    pub shoulder_flexion: f64,
    pub elbow_flexion: f64,
}

pub fn leg_angles(phi: f64) -> LegAngles {
    let d = PI / 180.0;
    let hip = 8.0 + 18.0 * cos2pi(phi - 0.95) + 3.0 * (4.0 * PI * (phi - 0.1)).cos();
    LegAngles {
        hip_flexion: hip * d,
        hip_adduction: 4.0 * cos2pi(phi - 0.12) * d,
        hip_rotation: 4.0 * cos2pi(phi - 0.05) * d,
        knee_flexion: (5.0 + 13.0 * bump(phi, 0.15, 0.07) + 57.0 * bump(phi, 0.68, 0.14)) * d,
        ankle_dorsiflexion: (2.0 - 7.0 * bump(phi, 0.06, 0.04) + 10.0 * bump(phi, 0.43, 0.12)
            - 22.0 * bump(phi, 0.58, 0.06))
            * d,
        shoulder_flexion: -0.5 * (hip - 10.0) * d,
        elbow_flexion: (20.0 + 8.0 * cos2pi(phi - 0.9)) * d,
    }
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

/// Smooth minimum (log-sum-exp) of two values with softness `s`: never above the smaller.
fn soft_min(a: f64, b: f64, s: f64) -> f64 {
    let m = a.min(b);
    m - s * ((-(a - m) / s).exp() + (-(b - m) / s).exp()).ln()
}

/// Smooth step from 0 to 1 over [0, 1].
fn smoothstep(x: f64) -> f64 {
    let x = x.clamp(0.0, 1.0);
    x * x * x * (x * (6.0 * x - 15.0) + 10.0)
}

/// The walker. Poses are pure functions of time.
#[derive(Clone, Debug)]
pub struct Walker {
    pub params: WalkerParams,
    pub dims: Dimensions,
    /// Fourier coefficients of the pelvis' forward position minus its mean progression,
    /// per cycle: (cos, sin) pairs for harmonics 1..=N.
    forward: Vec<(f64, f64)>,
    /// The same for the pelvis' sideways sway (zero mean).
    lateral: Vec<(f64, f64)>,
    /// Mean forward speed at full gait, m/s.
    speed: f64,
}

/// Fourier coefficients (cos, sin) of harmonics 1..=FORWARD_HARMONICS of samples over a cycle.
fn fourier(samples: &[f64]) -> Vec<(f64, f64)> {
    let n = samples.len() as f64;
    (1..=FORWARD_HARMONICS)
        .map(|h| {
            let (mut c, mut s) = (0.0, 0.0);
            for (k, v) in samples.iter().enumerate() {
                let a = 2.0 * PI * h as f64 * k as f64 / n;
                c += v * a.cos();
                s += v * a.sin();
            }
            (2.0 * c / n, 2.0 * s / n)
        })
        .collect()
}

fn eval_fourier(coef: &[(f64, f64)], phi: f64) -> f64 {
    coef.iter()
        .enumerate()
        .map(|(i, (c, s))| {
            let a = 2.0 * PI * (i + 1) as f64 * phi;
            c * a.cos() + s * a.sin()
        })
        .sum()
}

/// Softness of the hand-over of support height between the feet (m): the pelvis settles onto
/// the new stance foot over about this much of its descent.
const SUPPORT_SOFTNESS: f64 = 0.012;

/// Harmonics kept in the pelvis' horizontal motion.
const FORWARD_HARMONICS: usize = 24;
/// Softness of the "lowest point of the feet" (m): smooths the switch between contact points.
const CONTACT_SOFTNESS: f64 = 0.004;

impl Walker {
    pub fn new(params: WalkerParams) -> Self {
        let dims = Dimensions::from_height(params.height_m as f32);
        let mut w = Walker {
            params,
            dims,
            forward: Vec::new(),
            lateral: Vec::new(),
            speed: 0.0,
        };
        w.fit_forward_motion();
        w
    }

    pub fn speed(&self) -> f64 {
        self.speed
    }

    /// Gait amplitude in [0, 1]: 0 standing, 1 walking.
    pub fn amplitude(&self, t: f64) -> f64 {
        smoothstep((t - self.params.stand_s) / self.params.ramp_s)
    }

    /// Phase of the right leg's gait cycle at time t.
    pub fn phase(&self, t: f64) -> f64 {
        ((t - self.params.stand_s) / self.params.cycle_s).rem_euclid(1.0)
    }

    /// Heel and toe points of the foot, foot frame.
    fn foot_points(&self) -> [V3; 2] {
        self.dims.foot_points().map(v64)
    }

    /// Poses relative to a pelvis at the origin (no translation), with gait amplitude `amp`.
    /// Orientations come from the joint-angle curves; positions follow through stride-core's
    /// chain (each child's origin at its joint offset in the parent's frame).
    fn relative_poses(&self, phi: f64, amp: f64) -> [SegmentPose; SEGMENT_COUNT] {
        let (tilt, obliquity, rotation) = pelvis_angles(phi);
        // Anterior tilt is a negative rotation about Z (X towards −Y).
        let r_pelvis = ry(amp * rotation) * rx(amp * obliquity) * rz(-amp * tilt);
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
        for side in Side::BOTH {
            let leg_phi = match side {
                Side::Right => phi,
                Side::Left => (phi + 0.5).rem_euclid(1.0),
            };
            let a = leg_angles(leg_phi);
            let sg = side.sign() as f64;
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
            // Arm swing follows the same-side hip, opposite in sign.
            let r_ua = r_trunk * rz(amp * a.shoulder_flexion);
            let r_fa = r_ua * rz(amp * a.elbow_flexion);
            r[upper_arm.index()] = r_ua;
            r[forearm.index()] = r_fa;
            r[hand.index()] = r_fa;
            // Adduction is about X; for the right leg (+Z side) adduction moves the knee towards
            // −Z, a negative rotation about X; mirrored on the left. Internal rotation about Y
            // likewise.
            let r_th = r_pelvis
                * rz(amp * a.hip_flexion)
                * rx(-sg * amp * a.hip_adduction)
                * ry(sg * amp * a.hip_rotation);
            let r_sh = r_th * rz(-amp * a.knee_flexion);
            r[side.thigh().index()] = r_th;
            r[side.shank().index()] = r_sh;
            r[side.foot().index()] = r_sh * rz(amp * a.ankle_dorsiflexion);
        }
        let mut poses = [SegmentPose {
            origin: V3::zeros(),
            rotation: Q::identity(),
        }; SEGMENT_COUNT];
        for s in Segment::ALL {
            let origin = match s.parent() {
                None => V3::zeros(),
                Some(p) => poses[p.index()].origin + r[p.index()] * v64(self.dims.joint_offset(s)),
            };
            poses[s.index()] = SegmentPose {
                origin,
                rotation: r[s.index()],
            };
        }
        poses
    }

    /// Share of the body carried by the right foot at right-leg phase `phi`: 1 in right single
    /// support, 0 in left single support, a smooth hand-over in the two double supports
    /// (φ ∈ [0, 0.1] and [0.5, 0.6], as in normal walking: 60 % stance, 40 % swing).
    pub fn right_share(phi: f64) -> f64 {
        if phi < 0.1 {
            smoothstep(phi / 0.1)
        } else if phi < 0.5 {
            1.0
        } else if phi < 0.6 {
            1.0 - smoothstep((phi - 0.5) / 0.1)
        } else {
            0.0
        }
    }

    /// One foot's heel and toe relative to the pelvis, with their soft-minimum weights (the
    /// heel carries after heel strike, the toe at push-off).
    fn foot_points_weighted(&self, pose: &SegmentPose) -> [(V3, f64); 2] {
        let pts = self
            .foot_points()
            .map(|fp| pose.origin + pose.rotation * fp);
        let min = pts[0].y.min(pts[1].y);
        let w = pts.map(|p| (-(p.y - min) / CONTACT_SOFTNESS).exp());
        let sum = w[0] + w[1];
        [(pts[0], w[0] / sum), (pts[1], w[1] / sum)]
    }

    /// One foot's contact height (a soft minimum of heel and toe, never above the lower) and
    /// forward position (weighted) relative to the pelvis.
    fn foot_contact(&self, pose: &SegmentPose) -> (f64, f64) {
        let p = self.foot_points_weighted(pose);
        (
            soft_min(p[0].0.y, p[1].0.y, CONTACT_SOFTNESS),
            p[0].1 * p[0].0.x + p[1].1 * p[1].0.x,
        )
    }

    /// Height and forward position of the support, relative to the pelvis. The height is a
    /// soft minimum of the two feet's contact heights (smooth, and never letting a foot go
    /// below the floor); the forward position weights the feet by their share of support.
    fn contact(&self, poses: &[SegmentPose; SEGMENT_COUNT], phi: f64) -> (f64, f64) {
        let r = self.foot_contact(&poses[Segment::RightFoot.index()]);
        let l = self.foot_contact(&poses[Segment::LeftFoot.index()]);
        let w = Self::right_share(phi);
        (
            soft_min(r.0, l.0, SUPPORT_SOFTNESS),
            w * r.1 + (1.0 - w) * l.1,
        )
    }

    /// Fits the pelvis' forward motion over one cycle so the support does not slide:
    /// ẋ_pelvis = −Σ wᵢ ẋᵢ (contact points relative to the pelvis), integrated over the cycle,
    /// then kept as a Fourier series.
    fn fit_forward_motion(&mut self) {
        let n = 4000;
        let mut x = vec![0.0; n + 1];
        let mut z = vec![0.0; n + 1];
        // The foot rolls: what must not slide is the material point in contact, so increments
        // are of each point's position with the weights held, not of the weighted average.
        let mut prev: Option<[[(V3, f64); 2]; 2]> = None;
        for k in 0..=n {
            let phi = k as f64 / n as f64;
            let poses = self.relative_poses(phi, 1.0);
            let feet = [
                self.foot_points_weighted(&poses[Segment::RightFoot.index()]),
                self.foot_points_weighted(&poses[Segment::LeftFoot.index()]),
            ];
            if let Some(p) = prev {
                let share = [Self::right_share(phi), 1.0 - Self::right_share(phi)];
                let mut d = V3::zeros();
                for f in 0..2 {
                    for j in 0..2 {
                        d += (feet[f][j].0 - p[f][j].0) * (share[f] * feet[f][j].1);
                    }
                }
                x[k] = x[k - 1] - d.x;
                z[k] = z[k - 1] - d.z;
            }
            prev = Some(feet);
        }
        let stride = x[n];
        self.speed = stride / self.params.cycle_s;
        // Sideways, a full cycle returns to the start by symmetry; remove any residue linearly.
        let drift = z[n];
        let zs: Vec<f64> = (0..=n)
            .map(|k| z[k] - drift * k as f64 / n as f64)
            .collect();
        let xs: Vec<f64> = (0..=n)
            .map(|k| x[k] - stride * k as f64 / n as f64)
            .collect();
        self.forward = fourier(&xs[..n]);
        self.lateral = fourier(&zs[..n]);
    }

    fn forward_position(&self, t: f64) -> f64 {
        // Mean progression integrates the amplitude ramp; the periodic part scales with it.
        let p = &self.params;
        let tw = (t - p.stand_s).max(0.0);
        // ∫ smoothstep = x⁶ − 3x⁵ + 2.5x⁴ on [0, 1] (0.5 at x = 1).
        let x = (tw / p.ramp_s).min(1.0);
        let ramp_integral = p.ramp_s * x.powi(4) * (x * x - 3.0 * x + 2.5);
        let mean = self.speed * (ramp_integral + (tw - p.ramp_s).max(0.0));
        mean + self.amplitude(t) * eval_fourier(&self.forward, self.phase(t))
    }

    /// World poses of all 17 segments at time `t` (s).
    pub fn poses(&self, t: f64) -> [SegmentPose; SEGMENT_COUNT] {
        let amp = self.amplitude(t);
        let phi = self.phase(t);
        let mut poses = self.relative_poses(phi, amp);
        let (contact_y, _) = self.contact(&poses, phi);
        let sway = amp * eval_fourier(&self.lateral, phi);
        let offset = V3::new(self.forward_position(t), -contact_y, sway);
        for p in poses.iter_mut() {
            p.origin += offset;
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
            assert!(p.rotation.angle() < 1e-12);
        }
        let pelvis = poses[Segment::Pelvis.index()].origin;
        // Standing on both flat feet, the soft contact floats them by about a centimetre.
        assert!(
            (pelvis.y - w.dims.hip_height() as f64).abs() < 0.015,
            "hip height {}",
            pelvis.y
        );
    }

    #[test]
    fn walks_at_a_plausible_speed_with_the_stance_foot_still() {
        let p = WalkerParams::default();
        let w = Walker::new(p);
        // 1.75 m tall at 105 steps/min: about 1.2–1.5 m/s.
        assert!(w.speed() > 1.1 && w.speed() < 1.6, "speed {}", w.speed());
        // At mid-stance (φ = 0.3) the right foot's point on the floor does not slide.
        let t = p.stand_s + 4.3 * p.cycle_s;
        assert!(w.amplitude(t) == 1.0 && (w.phase(t) - 0.3).abs() < 1e-9);
        let h = 1e-3;
        let foot = Segment::RightFoot.index();
        let (a, b) = (w.poses(t)[foot], w.poses(t + h)[foot]);
        let weighted = w.foot_points_weighted(&a);
        let v: V3 = w
            .foot_points()
            .iter()
            .zip(weighted.iter())
            .map(|(fp, (pa, wt))| (b.origin + b.rotation * fp - pa) * (*wt / h))
            .sum();
        let slide = (v.x * v.x + v.z * v.z).sqrt();
        assert!(
            slide < 0.03 && v.y.abs() < 0.1,
            "stance contact slides at {slide} m/s ({v:?})"
        );
        // In mid-swing (φ = 0.8) the foot moves at two to three times walking speed.
        let t = t + 0.5 * p.cycle_s;
        let a = w.poses(t)[foot].origin;
        let b = w.poses(t + 0.01)[foot].origin;
        let v = (b - a).norm() / 0.01;
        assert!(v > 1.5, "swing foot speed {v} m/s");
    }

    #[test]
    fn feet_stay_on_the_floor_and_the_pelvis_moves_smoothly() {
        let w = Walker::new(WalkerParams::default());
        for k in 0..2000 {
            let t = k as f64 * 0.005;
            let poses = w.poses(t);
            for foot in [Segment::RightFoot, Segment::LeftFoot] {
                let p = poses[foot.index()];
                for fp in w.foot_points() {
                    let y = (p.origin + p.rotation * fp).y;
                    assert!(y > -1e-9, "foot at {y} m at t={t}");
                }
            }
        }
        // No jumps: the pelvis' acceleration stays within what walking produces; settling onto
        // the new stance foot at heel strike peaks near 2 g.
        let h = 1e-3;
        for k in 1..12_000 {
            let t = k as f64 * h;
            let p = |t: f64| w.poses(t)[Segment::Pelvis.index()].origin;
            let a = (p(t + h) - 2.0 * p(t) + p(t - h)) / (h * h);
            assert!(
                a.norm() < 25.0,
                "pelvis acceleration {} m/s² at t={t}",
                a.norm()
            );
        }
    }
}
