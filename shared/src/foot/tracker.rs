//! One foot's strides from its sensor, sample by sample:
//!
//! - **Orientation**: the gyroscope integrated (strapdown), levelled on gravity while the foot
//!   rests; set from gravity at the first rest (the heading is the sensor's own).
//! - **Zero-velocity updates**: at each rest's still instant (its smallest angular rate,
//!   [`super::rest`]) the velocity is known to be zero; the specific force, turned into the
//!   world and less gravity, is integrated twice throughout, and the velocity the integration
//!   shows at the next still instant is drift, taken out linearly over the stride — for a
//!   displacement that needs no buffer, `d = ∫v dt − v_end·T/2` — as the foot-mounted
//!   pedestrian dead reckoning literature does (Foxlin, *IEEE CG&A* 25(6), 2005). A second
//!   integrator, restarted at each new stillest sample of a rest, carries the next stride.
//! - **Gait events** from the rate about the foot's mediolateral axis (plantarflexion positive):
//!   toe-off at its peak before the swing (the foot rotates fastest as it leaves the floor),
//!   initial contact where it crosses zero upwards after the swing (the dorsiflexed foot
//!   starts to roll onto the floor).
//! - **Strides** run from a rest's still instant (its smallest angular rate) to the next's, as
//!   foot-IMU stride segmentation takes them, and are given when the second rest ends (when its
//!   still instant is known). A motion between rests with no swing in it (no toe-off and
//!   contact: a shuffle or a weight shift while standing) is not a stride.

use super::rest::{RestDetector, RestParams};
use crate::imu::STANDARD_GRAVITY;
use crate::math::{Quat, Vec3};

/// Rate about the mediolateral axis past which the foot is swinging, rad/s (a walking swing
/// turns the foot at 200–400 °/s; 1.5 rad/s is 86 °/s).
const SWING_RAD_S: f32 = 1.5;
/// Rate at which a resting foot's orientation is levelled on gravity, 1/s.
const LEVEL_GAIN: f32 = 2.0;

/// One stride of one foot.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stride {
    /// The still instants of the rests it runs between, s (the tracker's clock).
    pub start_s: f32,
    pub end_s: f32,
    /// Toe-off and initial contact of this stride's swing, s (NaN where not seen).
    pub toe_off_s: f32,
    pub initial_contact_s: f32,
    /// The previous stride's initial contact, s (NaN for the first).
    pub previous_contact_s: f32,
    /// The foot's displacement from rest to rest, world frame (Y up, the sensor's heading), m.
    pub displacement: Vec3,
    /// Its horizontal length, m.
    pub length_m: f32,
    /// The turn about the vertical from rest to rest, rad (positive counter-clockwise seen
    /// from above).
    pub turn_rad: f32,
    /// The whole rotation from rest to rest, rad.
    pub rotation_rad: f32,
    /// The swing's duration with no rest between toe-off and contact, s.
    pub motion_s: f32,
}

impl Stride {
    /// Initial contact to initial contact, s (NaN where either is missing).
    pub fn stride_time_s(&self) -> f32 {
        self.initial_contact_s - self.previous_contact_s
    }
    /// Toe-off to initial contact, s.
    pub fn swing_s(&self) -> f32 {
        self.initial_contact_s - self.toe_off_s
    }
    /// The previous initial contact to this toe-off, s.
    pub fn stance_s(&self) -> f32 {
        self.toe_off_s - self.previous_contact_s
    }
}

/// Where the swing's events stand.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Phase {
    /// Before the swing: following the plantarflexion peak.
    PreSwing,
    /// In the swing: waiting for the upward zero crossing.
    Swing,
    /// Contact found.
    Landed,
}

/// A motion closed at a rest, given as a stride when that rest ends.
#[derive(Clone, Copy, Debug)]
struct Closed {
    displacement: Vec3,
    toe_off_s: f32,
    initial_contact_s: f32,
    previous_contact_s: f32,
    motion_s: f32,
}

/// One foot's tracker.
#[derive(Clone, Copy, Debug)]
pub struct FootTracker {
    rest: RestDetector,
    /// The sensor axis pointing to the subject's left (plantarflexion is positive about it).
    left: Vec3,
    /// This sample's time, s.
    t: f32,
    /// Sensor → world, once a rest has set it.
    q: Option<Quat>,
    at_rest: bool,
    /// Since the last rest's still instant: velocity and position (not yet corrected).
    v: Vec3,
    p: Vec3,
    /// Since the current rest's stillest sample so far.
    v_next: Vec3,
    p_next: Vec3,
    /// At the current rest's stillest sample: time, and `v`, `p` there.
    at_still: (f32, Vec3, Vec3),
    /// The current rest's stillest sample: its rate, time and orientation.
    still: (f32, f32, Quat),
    /// The previous rest's still instant and orientation.
    previous_rest: Option<(f32, Quat)>,
    closed: Option<Closed>,
    phase: Phase,
    peak: (f32, f32),
    toe_off_s: f32,
    initial_contact_s: f32,
    last_rate: (f32, f32),
    last_contact_s: f32,
}

impl FootTracker {
    /// `left`: the sensor axis that points to the subject's left (unit; for a foot frame with
    /// X forward, Y up, Z right it is −Z).
    pub fn new(left: Vec3, params: RestParams) -> Self {
        FootTracker {
            rest: RestDetector::new(params),
            left,
            t: 0.0,
            q: None,
            at_rest: false,
            v: Vec3::ZERO,
            p: Vec3::ZERO,
            v_next: Vec3::ZERO,
            p_next: Vec3::ZERO,
            at_still: (0.0, Vec3::ZERO, Vec3::ZERO),
            still: (f32::INFINITY, 0.0, Quat::IDENTITY),
            previous_rest: None,
            closed: None,
            phase: Phase::PreSwing,
            peak: (f32::NEG_INFINITY, f32::NAN),
            toe_off_s: f32::NAN,
            initial_contact_s: f32::NAN,
            last_rate: (f32::NAN, f32::NAN),
            last_contact_s: f32::NAN,
        }
    }

    /// Whether the foot rests now.
    pub fn at_rest(&self) -> bool {
        self.at_rest
    }

    /// One sample: specific force `acc` (m/s², gravity included) and rate `gyr` (rad/s), both
    /// in the sensor frame, lasting `dt` s. A stride when one ends with this sample.
    pub fn push(&mut self, acc: Vec3, gyr: Vec3, dt: f32) -> Option<Stride> {
        if !(dt > 0.0 && acc.is_finite() && gyr.is_finite()) {
            return None;
        }
        let quiet_s = self.rest.push(acc, gyr, dt);
        let out = self.step(acc, gyr, dt, quiet_s);
        self.t += dt;
        out
    }

    fn step(&mut self, acc: Vec3, gyr: Vec3, dt: f32, quiet_s: f32) -> Option<Stride> {
        let Some(q) = self.q else {
            if self.rest.at_rest() {
                self.q = Some(level(acc));
                self.begin_rest();
            }
            return None;
        };
        let rate = gyr;
        // The sample's specific force is turned by the orientation halfway through it (at
        // 600 °/s and 200 Hz the foot turns 3° per sample, which at heel strike's 5 g would
        // put 2.5 m/s² into the wrong axis).
        let q_mid = q * Quat::from_rotation_vector(rate.scale(0.5 * dt));
        let mut q = (q * Quat::from_rotation_vector(rate.scale(dt))).renormalized();
        // Integrated throughout, rests included: from the last still instant, and from the
        // current rest's stillest sample so far (where the next stride will start).
        let a = q_mid.rotate(acc) - Vec3::new(0.0, STANDARD_GRAVITY, 0.0);
        for (v, p) in [
            (&mut self.v, &mut self.p),
            (&mut self.v_next, &mut self.p_next),
        ] {
            let before = *v;
            *v += a.scale(dt);
            *p += (before + *v).scale(0.5 * dt);
        }
        let mut out = None;
        if self.at_rest {
            if quiet_s > 0.0 {
                q = levelled(q, acc, LEVEL_GAIN * dt);
                if gyr.norm() < self.still.0 {
                    // The stillest sample yet: the stride ends here, the next one starts here.
                    self.still = (gyr.norm(), self.t, q);
                    self.at_still = (self.t, self.v, self.p);
                    self.v_next = Vec3::ZERO;
                    self.p_next = Vec3::ZERO;
                }
                self.q = Some(q);
                return None;
            }
            // The rest ends: the stride that ended in it is whole.
            out = self.whole_stride();
            self.previous_rest = Some((self.still.1, self.still.2));
            self.at_rest = false;
            self.v = self.v_next;
            self.p = self.p_next;
            self.phase = Phase::PreSwing;
            self.peak = (f32::NEG_INFINITY, f32::NAN);
            self.toe_off_s = f32::NAN;
            self.initial_contact_s = f32::NAN;
            self.last_rate = (f32::NAN, f32::NAN);
        }
        self.events(rate.dot(self.left));
        self.q = Some(q);
        if self.rest.at_rest() {
            self.closed = Some(Closed {
                displacement: Vec3::ZERO,
                toe_off_s: self.toe_off_s,
                initial_contact_s: self.initial_contact_s,
                previous_contact_s: self.last_contact_s,
                motion_s: 0.0,
            });
            if self.initial_contact_s.is_finite() {
                self.last_contact_s = self.initial_contact_s;
            }
            self.begin_rest();
        }
        out
    }

    /// The end of the samples: the stride that ended in the rest the foot is in, if any (its
    /// still instant the stillest sample so far).
    pub fn finish(&mut self) -> Option<Stride> {
        if !self.at_rest {
            return None;
        }
        let out = self.whole_stride();
        self.previous_rest = Some((self.still.1, self.still.2));
        out
    }

    /// The motion closed at the current rest as a stride, from the previous rest's still
    /// instant to this one's.
    fn whole_stride(&mut self) -> Option<Stride> {
        let (_, still_t, still_q) = self.still;
        let c = self.closed.take()?;
        // A motion without a swing (a shuffle, a weight shift while standing) is no stride.
        if !(c.toe_off_s.is_finite() && c.initial_contact_s.is_finite()) {
            return None;
        }
        let (start_t, start_q) = self.previous_rest?;
        // At the still instant the velocity is zero: what the integration shows there is
        // drift, taken out linearly over the stride.
        let (t_end, v_end, p_end) = self.at_still;
        let span = crate::math::max(t_end - start_t, 1e-3);
        let c = Closed {
            displacement: p_end - v_end.scale(0.5 * span),
            motion_s: span,
            ..c
        };
        let r = still_q * start_q.conj();
        Some(Stride {
            start_s: start_t,
            end_s: still_t,
            toe_off_s: c.toe_off_s,
            initial_contact_s: c.initial_contact_s,
            previous_contact_s: c.previous_contact_s,
            displacement: c.displacement,
            length_m: crate::math::sqrt(
                c.displacement.x * c.displacement.x + c.displacement.z * c.displacement.z,
            ),
            turn_rad: wrap(2.0 * libm::atan2f(r.y, r.w)),
            rotation_rad: r.angle(),
            motion_s: c.motion_s,
        })
    }

    fn begin_rest(&mut self) {
        self.at_rest = true;
        self.v_next = Vec3::ZERO;
        self.p_next = Vec3::ZERO;
        self.at_still = (self.t, self.v, self.p);
        self.still = (f32::INFINITY, self.t, self.q.unwrap_or(Quat::IDENTITY));
    }

    /// The swing's events from the mediolateral rate `s` at this sample.
    fn events(&mut self, s: f32) {
        let t = self.t;
        match self.phase {
            Phase::PreSwing => {
                if s > self.peak.0 {
                    self.peak = (s, t);
                }
                if s < -SWING_RAD_S && self.peak.0 > 0.0 {
                    self.toe_off_s = self.peak.1;
                    self.phase = Phase::Swing;
                }
            }
            Phase::Swing => {
                let (t0, s0) = self.last_rate;
                if s0 < 0.0 && s >= 0.0 {
                    // Interpolated between the two samples.
                    self.initial_contact_s = t0 + (t - t0) * (-s0 / (s - s0));
                    self.phase = Phase::Landed;
                }
            }
            Phase::Landed => {}
        }
        self.last_rate = (t, s);
    }
}

/// The rotation that takes the specific force at rest (`acc`, sensor frame) onto world up.
fn level(acc: Vec3) -> Quat {
    let a = acc.normalized().unwrap_or(Vec3::new(0.0, 1.0, 0.0));
    let up = Vec3::new(0.0, 1.0, 0.0);
    let axis = a.cross(up);
    let s = axis.norm();
    let c = a.dot(up);
    if s < 1e-6 {
        return if c > 0.0 {
            Quat::IDENTITY
        } else {
            Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), core::f32::consts::PI)
        };
    }
    Quat::from_axis_angle(axis.scale(1.0 / s), libm::atan2f(s, c))
}

/// `q` turned a fraction `k` of the way that brings `acc` onto world up.
fn levelled(q: Quat, acc: Vec3, k: f32) -> Quat {
    let Some(up_seen) = q.rotate(acc).normalized() else {
        return q;
    };
    let up = Vec3::new(0.0, 1.0, 0.0);
    let axis = up_seen.cross(up);
    let angle = libm::atan2f(axis.norm(), up_seen.dot(up));
    match axis.normalized() {
        Some(u) => (Quat::from_axis_angle(u, angle * crate::math::min(k, 1.0)) * q).renormalized(),
        None => q,
    }
}

/// An angle in (−π, π].
fn wrap(a: f32) -> f32 {
    let tau = 2.0 * core::f32::consts::PI;
    let mut a = a % tau;
    if a > core::f32::consts::PI {
        a -= tau;
    } else if a <= -core::f32::consts::PI {
        a += tau;
    }
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A foot that stands, then steps `length` forward (+X) in 0.6 s of smooth motion with a
    /// heel-to-toe roll, and stands again, `steps` times; sensor frame = foot frame (X
    /// forward, Y up, Z right), samples at `rate`.
    fn walk(steps: usize, length: f32, rate: f32) -> (heapless::Vec<(Vec3, Vec3), 1024>, f32) {
        let dt = 1.0 / rate;
        let mut out = heapless::Vec::new();
        let stand = (0.4 * rate) as usize;
        let swing = (0.6 * rate) as usize;
        for _ in 0..steps {
            for _ in 0..stand {
                let _ = out.push((Vec3::new(0.0, STANDARD_GRAVITY, 0.0), Vec3::ZERO));
            }
            for k in 0..swing {
                let u = (k as f32 + 0.5) / swing as f32;
                let w = 2.0 * core::f32::consts::PI * u;
                // Forward: x(u) = L (u − sin(2πu)/2π) → a = L (2π) sin(2πu) / T².
                let t_sw = swing as f32 * dt;
                let ax = length * 2.0 * core::f32::consts::PI * libm::sinf(w) / (t_sw * t_sw);
                // Pitch: plantarflexion (about left = −Z) first, then dorsiflexion, net zero:
                // rate = A sin(2πu) about −Z, tiny angles so the specific force stays forward.
                // Pitch rate about left: a short plantarflexion push (8 rad/s peak, the first
                // fifth), then a long dorsiflexion (2 rad/s) that brings the foot back level.
                let (a, b) = (8.0f32, 2.0f32);
                let pi = core::f32::consts::PI;
                let (rate_ml, pitch) = if u < 0.2 {
                    let x = pi * u / 0.2;
                    (
                        a * libm::sinf(x),
                        a * 0.2 * t_sw / pi * (1.0 - libm::cosf(x)),
                    )
                } else {
                    let x = pi * (u - 0.2) / 0.8;
                    let top = a * 0.2 * t_sw / pi * 2.0;
                    (
                        -b * libm::sinf(x),
                        top - b * 0.8 * t_sw / pi * (1.0 - libm::cosf(x)),
                    )
                };
                let _ = w;
                let r = Quat::from_axis_angle(Vec3::new(0.0, 0.0, -1.0), pitch);
                let f = r.conj().rotate(Vec3::new(ax, STANDARD_GRAVITY, 0.0));
                let _ = out.push((f, Vec3::new(0.0, 0.0, -rate_ml)));
            }
        }
        for _ in 0..stand {
            let _ = out.push((Vec3::new(0.0, STANDARD_GRAVITY, 0.0), Vec3::ZERO));
        }
        (out, dt)
    }

    #[test]
    fn steps_give_strides_of_their_length_between_still_instants() {
        let (samples, dt) = walk(4, 1.3, 200.0);
        let mut t = FootTracker::new(Vec3::new(0.0, 0.0, -1.0), RestParams::default());
        let mut strides: heapless::Vec<Stride, 8> = samples
            .iter()
            .filter_map(|&(a, g)| t.push(a, g, dt))
            .collect();
        // The last rest never ends: its stride comes with the end of the samples.
        assert_eq!(strides.len(), 3);
        let _ = strides.push(t.finish().expect("the last stride"));
        assert!(t.finish().is_none(), "given once");
        // Four steps: the first rest opens the first; each later rest closes one.
        assert_eq!(strides.len(), 4, "{strides:?}");
        for s in &strides {
            assert!((s.length_m - 1.3).abs() < 0.05, "{s:?}");
            assert!(s.turn_rad.abs() < 0.01 && s.rotation_rad < 0.05, "{s:?}");
            assert!((s.end_s - s.start_s - 1.0).abs() < 0.1, "{s:?}");
            // Toe-off at the plantarflexion peak (a tenth into the motion), contact where the
            // rate turns upward after the dorsiflexion (the motion's end): 0.54 s.
            assert!((s.swing_s() - 0.54).abs() < 0.02, "{s:?}");
        }
        assert!(strides[0].previous_contact_s.is_nan());
        assert!(
            (strides[1].stride_time_s() - 1.0).abs() < 0.02,
            "{:?}",
            strides[1]
        );
    }

    #[test]
    fn damaged_samples_are_skipped_and_a_still_foot_gives_no_stride() {
        let mut t = FootTracker::new(Vec3::new(0.0, 0.0, -1.0), RestParams::default());
        let g = Vec3::new(0.0, STANDARD_GRAVITY, 0.0);
        for _ in 0..1000 {
            assert!(t.push(g, Vec3::ZERO, 0.005).is_none());
            assert!(t
                .push(Vec3::new(f32::NAN, 0.0, 0.0), Vec3::ZERO, 0.005)
                .is_none());
            assert!(t.push(g, Vec3::ZERO, f32::NAN).is_none());
        }
        assert!(t.at_rest());
    }
}
