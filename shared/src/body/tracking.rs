//! Pelvis translation from foot contacts: while a point of a foot is on the floor it does not
//! move, so the pelvis moves opposite to that point's motion relative to it (a zero-velocity
//! update at every frame of contact); with no point on the floor the pelvis' own acceleration is
//! integrated (strapdown). A slow correction keeps the contact points on the floor (Y = 0).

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
}

impl Default for TrackerParams {
    fn default() -> Self {
        TrackerParams {
            contact_height: 0.03,
            contact_speed: 1.2,
            floor_gain: 4.0,
            softness: 0.01,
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
        }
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
        let p_pred = self.track.position + v_pred.scale(dt);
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
        self.track = Track {
            position: self.track.position + velocity.scale(dt),
            velocity,
            points,
        };
        self.prev_rel = Some(*rel);
        self.track
    }
}
