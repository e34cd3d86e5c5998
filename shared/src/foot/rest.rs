//! Zero-velocity detection for a foot-worn sensor: a sample is quiet when the angular rate is
//! small and the specific force is gravity alone (magnitude within a margin of g), and the foot
//! is at rest once enough quiet samples follow each other — a magnitude detector in the spirit
//! of Skog et al.'s stance hypothesis tests (*IEEE TBME* 57(11):2657–2666, 2010), with fixed
//! thresholds instead of a noise model.

use crate::imu::STANDARD_GRAVITY;
use crate::math::Vec3;

/// Thresholds of [`RestDetector`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RestParams {
    /// Angular rate below which the foot may rest, rad/s (flat-foot roll in stance stays
    /// under 35 °/s; a swinging foot turns at hundreds).
    pub gyro_rad_s: f32,
    /// Largest difference of the specific force's magnitude from g at rest, m/s².
    pub acc_m_s2: f32,
    /// Quiet time before the foot counts as at rest, s (a walking foot-flat lasts 0.1–0.3 s).
    pub min_s: f32,
}

impl Default for RestParams {
    fn default() -> Self {
        RestParams {
            gyro_rad_s: 0.7,
            acc_m_s2: 2.0,
            min_s: 0.05,
        }
    }
}

/// Counts quiet samples.
#[derive(Clone, Copy, Debug)]
pub struct RestDetector {
    params: RestParams,
    quiet_s: f32,
}

impl RestDetector {
    pub const fn new(params: RestParams) -> Self {
        RestDetector {
            params,
            quiet_s: 0.0,
        }
    }

    /// Whether this sample is quiet (rate and specific force as at rest).
    pub fn quiet(&self, acc: Vec3, gyr: Vec3) -> bool {
        let p = self.params;
        gyr.norm() < p.gyro_rad_s && libm::fabsf(acc.norm() - STANDARD_GRAVITY) < p.acc_m_s2
    }

    /// One sample lasting `dt`: how long the foot has been quiet, s (0 after a sample that is
    /// not).
    pub fn push(&mut self, acc: Vec3, gyr: Vec3, dt: f32) -> f32 {
        self.quiet_s = if self.quiet(acc, gyr) {
            self.quiet_s + dt
        } else {
            0.0
        };
        self.quiet_s
    }

    /// Whether the quiet time reached makes a rest.
    pub fn at_rest(&self) -> bool {
        self.quiet_s >= self.params.min_s
    }
}
