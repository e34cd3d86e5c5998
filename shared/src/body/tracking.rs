//! Pelvis translation from foot contacts: while a point of a foot is on the floor it does not
//! move, so the pelvis moves opposite to that point's motion relative to it (a zero-velocity
//! update at every frame of contact); with no point on the floor the pelvis' own acceleration is
//! integrated (strapdown). A slow correction keeps the contact points on the floor (Y = 0).
//! With no point on the floor for longer than a flight phase lasts, the floor is lost (the
//! integration drifted); the lowest slow foot point is then taken for it again, and counted.

use crate::math::Vec3;

/// Tuning of [`PelvisTracker`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackerParams {
    /// A foot point below this height may be in contact, m (Skals et al. 2017: 0.03 m).
    pub contact_height: f32,
    /// … if it moves slower than this, m/s (Skals et al. 2017: 1.2 m/s).
    pub contact_speed: f32,
    /// Rate at which contact points are pulled onto the floor, 1/s.
    pub floor_gain: f32,
    /// Softness of the weighting between contact points by height, m (the lowest carries most).
    pub softness: f32,
    /// With no foot point on the floor for longer than this, the floor is lost: the lowest slow
    /// foot point is taken for it again, s. Longer than any flight phase (running's is about
    /// 0.1–0.15 s), shorter than a step.
    pub max_airborne_s: f32,
}

impl Default for TrackerParams {
    fn default() -> Self {
        TrackerParams {
            contact_height: 0.03,
            contact_speed: 1.2,
            floor_gain: 4.0,
            softness: 0.01,
            max_airborne_s: 0.3,
        }
    }
}

/// What the tracker knows after a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Track {
    /// Pelvis origin, world, m.
    pub position: Vec3,
    /// Pelvis velocity, world, m/s.
    pub velocity: Vec3,
    /// Heel (0) and toe (1) of the right (0) and left (1) foot in contact.
    pub points: [[bool; 2]; 2],
}

impl Track {
    /// A foot with any point on the floor.
    pub fn foot_contact(&self, side: usize) -> bool {
        self.points[side][0] || self.points[side][1]
    }
}

/// The pelvis tracker's state.
#[derive(Clone, Copy, Debug)]
pub struct PelvisTracker {
    params: TrackerParams,
    track: Track,
    prev_rel: Option<[[Vec3; 2]; 2]>,
    /// Time since a foot point was last on the floor, s.
    airborne_s: f32,
    /// Times the floor was lost and taken again.
    reanchored: u32,
}

impl PelvisTracker {
    pub const fn new(params: TrackerParams) -> Self {
        PelvisTracker {
            params,
            track: Track {
                position: Vec3::ZERO,
                velocity: Vec3::ZERO,
                points: [[false; 2]; 2],
            },
            prev_rel: None,
            airborne_s: 0.0,
            reanchored: 0,
        }
    }

    /// Times the floor was lost (no foot point on it for [`TrackerParams::max_airborne_s`]) and
    /// taken again at the lowest slow foot point.
    pub fn reanchored(&self) -> u32 {
        self.reanchored
    }

    pub fn track(&self) -> Track {
        self.track
    }

    /// Starts over: pelvis above the world origin, its lowest foot point on the floor.
    pub fn reset(&mut self, rel: &[[Vec3; 2]; 2]) {
        let lowest = rel
            .iter()
            .flatten()
            .map(|p| p.y)
            .fold(f32::INFINITY, f32::min);
        self.track = Track {
            position: Vec3::new(0.0, -lowest, 0.0),
            velocity: Vec3::ZERO,
            points: [[true; 2]; 2],
        };
        self.prev_rel = Some(*rel);
        self.airborne_s = 0.0;
    }

    /// One frame: `rel` are the foot points relative to the pelvis origin (world axes),
    /// `pelvis_acc` the pelvis' linear acceleration (world, gravity removed), `dt` in s.
    pub fn update(&mut self, rel: &[[Vec3; 2]; 2], pelvis_acc: Vec3, dt: f32) -> Track {
        let Some(prev) = self.prev_rel else {
            self.reset(rel);
            return self.track;
        };
        if !(dt > 0.0 && dt < 0.5 && pelvis_acc.is_finite()) {
            self.prev_rel = Some(*rel);
            return self.track;
        }
        let p = self.params;
        let v_pred = self.track.velocity + pelvis_acc.scale(dt);
        let mut p_pred = self.track.position + v_pred.scale(dt);
        let mut shift = 0.0;
        if self.airborne_s > p.max_airborne_s {
            // Walking never leaves the floor this long: the floor is lost (the pelvis drifted
            // up or down). Take it again where the lowest slow foot point is.
            let mut low = f32::INFINITY;
            for f in 0..2 {
                for j in 0..2 {
                    let d = (rel[f][j] - prev[f][j]).scale(1.0 / dt);
                    if (v_pred + d).norm() < p.contact_speed {
                        low = crate::math::min(low, (p_pred + rel[f][j]).y);
                    }
                }
            }
            if low.is_finite() {
                shift = -low;
                p_pred.y += shift;
                self.airborne_s = 0.0;
                self.reanchored = self.reanchored.wrapping_add(1);
            }
        }
        let mut points = [[false; 2]; 2];
        let mut lowest = f32::INFINITY;
        for f in 0..2 {
            for j in 0..2 {
                let d = (rel[f][j] - prev[f][j]).scale(1.0 / dt);
                let world = p_pred + rel[f][j];
                let speed = (v_pred + d).norm();
                points[f][j] = world.y < p.contact_height && speed < p.contact_speed;
                if points[f][j] {
                    lowest = crate::math::min(lowest, world.y);
                }
            }
        }
        let velocity = if lowest.is_finite() {
            // Contact points stay put: the pelvis moves against their relative motion.
            let (mut wsum, mut v, mut y) = (0.0, Vec3::ZERO, 0.0);
            for f in 0..2 {
                for j in 0..2 {
                    if points[f][j] {
                        let w = libm::expf(-((p_pred + rel[f][j]).y - lowest) / p.softness);
                        wsum += w;
                        v += (prev[f][j] - rel[f][j]).scale(w / dt);
                        y += (p_pred + rel[f][j]).y * w;
                    }
                }
            }
            let mut v = v.scale(1.0 / wsum);
            v.y -= p.floor_gain * (y / wsum);
            v
        } else {
            v_pred
        };
        self.airborne_s = if lowest.is_finite() {
            0.0
        } else {
            self.airborne_s + dt
        };
        self.track = Track {
            position: self.track.position + velocity.scale(dt) + Vec3::new(0.0, shift, 0.0),
            velocity,
            points,
        };
        self.prev_rel = Some(*rel);
        self.track
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feet standing still 0.9 m below the pelvis (heel and toe of both feet).
    const STANDING: [[Vec3; 2]; 2] = [
        [Vec3::new(-0.05, -0.9, 0.1), Vec3::new(0.15, -0.9, 0.1)],
        [Vec3::new(-0.05, -0.9, -0.1), Vec3::new(0.15, -0.9, -0.1)],
    ];

    #[test]
    fn a_tracker_that_has_lost_the_floor_takes_it_again_and_counts_it() {
        let mut t = PelvisTracker::new(TrackerParams::default());
        t.reset(&STANDING);
        let dt = 1.0 / 240.0;
        // An integration gone wrong: the pelvis is thrown 1 m up at rest, so no point is near
        // the floor while the feet stand still.
        t.track.position.y += 1.0;
        let mut first_contact = None;
        for k in 0..240 {
            let track = t.update(&STANDING, Vec3::ZERO, dt);
            if first_contact.is_none() && track.foot_contact(0) {
                first_contact = Some(k as f32 * dt);
            }
        }
        let since = first_contact.expect("the floor is taken again");
        let limit = TrackerParams::default().max_airborne_s;
        assert!(
            since > limit - 2.0 * dt && since < limit + 3.0 * dt,
            "{since} s"
        );
        assert_eq!(t.reanchored(), 1);
        assert!((t.track().position.y - 0.9).abs() < 0.01, "{:?}", t.track());
    }

    #[test]
    fn a_short_flight_is_integrated_not_reanchored() {
        let mut t = PelvisTracker::new(TrackerParams::default());
        t.reset(&STANDING);
        let dt = 1.0 / 240.0;
        // 0.12 s of flight: the feet 5 cm up relative to the pelvis, then back.
        let lifted = STANDING.map(|f| f.map(|p| Vec3::new(p.x, p.y + 0.05, p.z)));
        for _ in 0..29 {
            t.update(&lifted, Vec3::ZERO, dt);
        }
        for _ in 0..60 {
            t.update(&STANDING, Vec3::ZERO, dt);
        }
        assert_eq!(t.reanchored(), 0);
    }
}
