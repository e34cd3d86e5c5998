//! Orientation fusion per sensor (first version): gyro integration with accelerometer tilt and
//! magnetometer heading corrections, in the manner of Mahony et al. (IEEE TAC 53(5), 2008), with
//! a slow gyro-bias integrator, acceleration and magnetic gating, and per-sample `dt`.
//!
//! State is fixed-size and `Copy`; every update is a pure function of the state and the sample.

use crate::imu::{ImuSample, STANDARD_GRAVITY};
use crate::math::{Earth, Quat, Rotation, Sensor, Vec3, Vector};

/// Tuning of [`OrientationFilter`]. Units are given per field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterParams {
    /// Tilt correction gain, rad/s per unit of direction error (time constant ≈ 1/gain s).
    pub k_acc: f32,
    /// Heading correction gain, 1/s.
    pub k_mag: f32,
    /// Gyro-bias integral gain, rad/s² per unit of error.
    pub k_bias: f32,
    /// Samples with | |a| − g | above this (impacts) give no tilt correction, m/s². A softer
    /// gate would bias the tilt: which phases of the gait pass it correlates with their
    /// horizontal acceleration.
    pub acc_reject: f32,
    /// Magnetic gate: readings whose norm differs from the reference by more than this are
    /// rejected as disturbed, µT.
    pub mag_gate: f32,
    /// Correction gains are this many times larger during start-up, for fast convergence
    /// (the bias is not learned then).
    pub startup_boost: f32,
    /// Length of the start-up phase, s.
    pub startup_s: f32,
    /// A time step longer than this is a gap: the state is kept, not integrated, s.
    pub max_dt: f32,
    /// Rest detection: gyro rate below this, rad/s …
    pub rest_gyr: f32,
    /// … and | |a| − g | below this, m/s² …
    pub rest_acc: f32,
    /// … for this long, s, means the sensor is still: the gyro then reads its bias.
    pub rest_time_s: f32,
    /// Time constant of the at-rest bias estimate, s.
    pub rest_bias_tau_s: f32,
}

impl Default for FilterParams {
    fn default() -> Self {
        FilterParams {
            k_acc: 0.05,
            k_mag: 0.3,
            k_bias: 0.005,
            acc_reject: 20.0,
            mag_gate: 8.0,
            startup_boost: 10.0,
            startup_s: 1.0,
            max_dt: 0.1,
            rest_gyr: 0.05,
            rest_acc: 0.3,
            rest_time_s: 1.0,
            rest_bias_tau_s: 0.5,
        }
    }
}

/// Counters of rejected input, per sensor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FilterCounters {
    /// Samples with NaN/Inf values, ignored.
    pub non_finite: u32,
    /// Time steps that were zero, negative or longer than `max_dt`.
    pub time_gaps: u32,
    /// Magnetometer readings rejected as disturbed.
    pub mag_rejected: u32,
}

/// One sensor's orientation estimate: sensor-to-earth (ENU).
#[derive(Clone, Copy, Debug)]
pub struct OrientationFilter {
    params: FilterParams,
    q: Quat,
    bias: Vec3,
    initialised: bool,
    elapsed_s: f32,
    mag_ref_norm: f32,
    mag_disturbed: bool,
    samples_without_mag: u32,
    rest_s: f32,
    pub counters: FilterCounters,
}

impl OrientationFilter {
    pub const fn new(params: FilterParams) -> Self {
        OrientationFilter {
            params,
            q: Quat::IDENTITY,
            bias: Vec3::ZERO,
            initialised: false,
            elapsed_s: 0.0,
            mag_ref_norm: 0.0,
            mag_disturbed: false,
            samples_without_mag: 0,
            rest_s: 0.0,
            counters: FilterCounters {
                non_finite: 0,
                time_gaps: 0,
                mag_rejected: 0,
            },
        }
    }

    pub fn orientation(&self) -> Rotation<Earth, Sensor> {
        Rotation::from_quat_unchecked(self.q)
    }
    pub fn gyro_bias(&self) -> Vector<Sensor> {
        Vector::from_vec3(self.bias)
    }
    pub fn is_initialised(&self) -> bool {
        self.initialised
    }
    pub fn at_rest(&self) -> bool {
        self.rest_s > self.params.rest_time_s
    }
    pub fn mag_disturbed(&self) -> bool {
        self.mag_disturbed
    }

    /// Feeds one sample taken `dt` seconds after the previous one.
    pub fn update(&mut self, s: &ImuSample, dt: f32) {
        if !(s.acc.v.is_finite() && s.gyr.v.is_finite() && s.mag.is_none_or(|m| m.v.is_finite())) {
            self.counters.non_finite += 1;
            return;
        }
        if !self.initialised {
            self.initialise(s);
            return;
        }
        if !(dt > 0.0 && dt <= self.params.max_dt) {
            self.counters.time_gaps += 1;
            return;
        }
        let p = self.params;
        let boost = if self.elapsed_s < p.startup_s {
            p.startup_boost
        } else {
            1.0
        };
        self.elapsed_s += dt;

        // At rest the gyro reads its bias directly.
        let still = s.gyr.v.norm() < p.rest_gyr
            && libm::fabsf(s.acc.v.norm() - STANDARD_GRAVITY) < p.rest_acc;
        self.rest_s = if still { self.rest_s + dt } else { 0.0 };
        if self.rest_s > p.rest_time_s {
            self.bias = self.bias + (s.gyr.v - self.bias).scale(dt / p.rest_bias_tau_s);
        }

        let mut correction = Vec3::ZERO;
        let mut bias_error = Vec3::ZERO;
        let conj = self.q.conj();

        // Tilt: pull the estimated "up" (in sensor axes) towards the measured specific force.
        // The error is linear in the measurement (not normalised per sample): motion
        // acceleration averages out over a gait cycle, but its normalised direction does not.
        if !s.acc_saturated && libm::fabsf(s.acc.v.norm() - STANDARD_GRAVITY) < p.acc_reject {
            let up = conj.rotate(Vec3::new(0.0, 0.0, 1.0));
            let e = s.acc.v.cross(up).scale(1.0 / STANDARD_GRAVITY);
            correction += e.scale(p.k_acc * boost);
            bias_error += e;
        }

        // Heading: rotate about earth up so the field's horizontal part points north.
        if let Some(m) = s.mag {
            let norm = m.v.norm();
            self.mag_disturbed = libm::fabsf(norm - self.mag_ref_norm) > p.mag_gate;
            if self.mag_disturbed {
                self.counters.mag_rejected += 1;
            } else {
                let h = self.q.rotate(m.v);
                let horizontal = libm::sqrtf(h.x * h.x + h.y * h.y);
                if horizontal > 1.0 {
                    let heading_error = libm::atan2f(h.x, h.y);
                    let e = conj.rotate(Vec3::new(0.0, 0.0, heading_error));
                    correction += e.scale(p.k_mag * boost);
                    bias_error += e;
                }
            }
        }

        // No bias learning while the start-up error is large: it would wind the integrator up.
        if self.elapsed_s > p.startup_s && self.rest_s <= p.rest_time_s {
            self.bias = self.bias - bias_error.scale(p.k_bias * dt);
        }
        let w = s.gyr.v - self.bias + correction;
        self.q = (self.q * Quat::from_rotation_vector(w.scale(dt))).normalized();
    }

    /// Gyro rate with the estimated bias removed.
    pub fn corrected_rate(&self, s: &ImuSample) -> Vector<Sensor> {
        Vector::from_vec3(s.gyr.v - self.bias)
    }

    fn initialise(&mut self, s: &ImuSample) {
        let Some(up) = s.acc.v.normalized() else {
            return;
        };
        let mag = match s.mag {
            Some(m) => Some(m.v),
            None if self.samples_without_mag > 20 => None,
            None => {
                self.samples_without_mag += 1;
                return;
            }
        };
        // TRIAD: up from gravity, east ⟂ (field, up), north completes the frame.
        let east = mag
            .and_then(|m| m.cross(up).normalized())
            .or_else(|| Vec3::new(0.0, 1.0, 0.0).cross(up).normalized())
            .or_else(|| Vec3::new(1.0, 0.0, 0.0).cross(up).normalized());
        let Some(east) = east else { return };
        let north = up.cross(east);
        // Rows of R_ES are the earth axes in sensor coordinates.
        self.q = quat_from_rows(east, north, up);
        self.mag_ref_norm = mag.map(|m| m.norm()).unwrap_or(0.0);
        self.initialised = true;
    }
}

/// Quaternion of the rotation matrix with rows `r0, r1, r2` (Shepperd's method).
pub fn quat_from_rows(r0: Vec3, r1: Vec3, r2: Vec3) -> Quat {
    let (m00, m01, m02) = (r0.x, r0.y, r0.z);
    let (m10, m11, m12) = (r1.x, r1.y, r1.z);
    let (m20, m21, m22) = (r2.x, r2.y, r2.z);
    let trace = m00 + m11 + m22;
    let q = if trace > 0.0 {
        let s = 2.0 * libm::sqrtf(1.0 + trace);
        Quat::new(0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s)
    } else if m00 > m11 && m00 > m22 {
        let s = 2.0 * libm::sqrtf(1.0 + m00 - m11 - m22);
        Quat::new((m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s)
    } else if m11 > m22 {
        let s = 2.0 * libm::sqrtf(1.0 + m11 - m00 - m22);
        Quat::new((m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s)
    } else {
        let s = 2.0 * libm::sqrtf(1.0 + m22 - m00 - m11);
        Quat::new((m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s)
    };
    q.normalized()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample_at(q_es: Quat, gyr: Vec3) -> ImuSample {
        // A static sensor: specific force +g up, field (0, 20, -44) µT in ENU.
        let c = q_es.conj();
        ImuSample {
            acc: Vector::from_vec3(c.rotate(Vec3::new(0.0, 0.0, STANDARD_GRAVITY))),
            gyr: Vector::from_vec3(gyr),
            mag: Some(Vector::from_vec3(c.rotate(Vec3::new(0.0, 20.0, -44.0)))),
            acc_saturated: false,
            gyr_saturated: false,
        }
    }

    #[test]
    fn initialises_to_the_true_static_orientation() {
        let truth = Quat::from_rotation_vector(Vec3::new(0.4, -0.3, 1.2));
        let mut f = OrientationFilter::new(FilterParams::default());
        f.update(&sample_at(truth, Vec3::ZERO), 0.001);
        assert!(f.is_initialised());
        assert!((f.orientation().q * truth.conj()).angle().to_degrees() < 0.01);
    }

    #[test]
    fn static_sensor_converges_from_a_wrong_start_and_learns_gyro_bias() {
        let truth = Quat::from_rotation_vector(Vec3::new(-0.2, 0.5, 2.0));
        let bias = Vec3::new(0.01, -0.02, 0.015);
        let mut f = OrientationFilter::new(FilterParams::default());
        f.update(&sample_at(Quat::IDENTITY, Vec3::ZERO), 0.001); // wrong start
                                                                 // 120 s at 1 kHz: the bias loop's slow pole is k_bias / k_mag ≈ 0.07 /s.
        for _ in 0..120_000 {
            f.update(&sample_at(truth, bias), 0.001);
        }
        let err = (f.orientation().q * truth.conj()).angle().to_degrees();
        assert!(err < 0.3, "error {err}°");
        assert!(
            (f.gyro_bias().v - bias).norm() < 0.002,
            "bias {:?}",
            f.gyro_bias()
        );
    }

    #[test]
    fn non_finite_samples_and_gaps_do_not_touch_the_state() {
        let truth = Quat::from_rotation_vector(Vec3::new(0.1, 0.2, 0.3));
        let mut f = OrientationFilter::new(FilterParams::default());
        f.update(&sample_at(truth, Vec3::ZERO), 0.001);
        let before = f.orientation();
        let mut bad = sample_at(truth, Vec3::ZERO);
        bad.gyr = Vector::new(f32::NAN, 0.0, 0.0);
        f.update(&bad, 0.001);
        f.update(&sample_at(truth, Vec3::new(1.0, 0.0, 0.0)), 5.0);
        f.update(&sample_at(truth, Vec3::new(1.0, 0.0, 0.0)), -0.001);
        assert_eq!(f.orientation(), before);
        assert_eq!(f.counters.non_finite, 1);
        assert_eq!(f.counters.time_gaps, 2);
    }
}
