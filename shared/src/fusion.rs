//! Orientation fusion per sensor: strapdown integration and a 9D/6D orientation filter.
//!
//! # Structure
//!
//! The filter follows the structure of VQF (D. Laidig, T. Seel, "VQF: Highly accurate IMU
//! orientation estimation with bias estimation and magnetic disturbance rejection", Information
//! Fusion 91, 2023, doi:10.1016/j.inffus.2022.10.014), with its own implementation and a
//! different magnetometer and bias logic:
//!
//! - `q_gyr` (sensor → an almost-inertial frame I) integrates the bias-corrected gyro;
//! - the specific force is rotated into I and low-pass filtered there (second-order, critically
//!   damped → Butterworth); in I gravity is constant while motion acceleration integrates to a
//!   bounded velocity, so the filtered vector is gravity. `q_acc` (I → E6, a rotation about a
//!   horizontal axis) turns it to vertical: `q_6d = q_acc ⊗ q_gyr` is the 6D (magnetometer-free)
//!   orientation, exact in inclination, with an arbitrary heading;
//! - `δ` is the heading offset E6 → E (ENU) from the magnetometer: `q_9d = q_z(δ) ⊗ q_6d`,
//!   corrected by a first-order low-pass of the heading error;
//! - the gyro bias is learned at rest (low-passed gyro) and in motion from the rotation the
//!   inclination correction applies (and, when the field is clean, the heading correction),
//!   expressed in sensor axes: a PI structure around the complementary filter;
//! - magnetic disturbance: a reading is clean when its norm and dip angle match the reference
//!   field *and* its heading agrees with the gyro-propagated heading; only readings clean for a
//!   while correct heading. A field that is consistently different in norm/dip while the sensor
//!   moves is accepted as the new reference; a heading that consistently disagrees while norm/dip
//!   match is accepted after a while (recovery from gyro drift).
//!
//! Start-up: the first sample initialises the orientation (TRIAD from gravity and the field);
//! until `tau_acc` (resp. `tau_mag`) has elapsed the low-passes are running means, so the estimate
//! converges as fast as the data allow without a start-up transient of the filter itself.
//!
//! Every update is a pure function of the state and the sample; the state is fixed-size and
//! `Copy`. All arithmetic is `f32`, every transcendental through `libm`.

use crate::imu::{ImuSample, STANDARD_GRAVITY};
use crate::math::{
    clamp, max, min, sin_cos, sqrt, Earth, Mat3, Quat, Rotation, Sensor, Vec3, Vector,
};

const DEG: f32 = core::f32::consts::PI / 180.0;

/// Tuning of [`OrientationFilter`]: one set for all sensors and recordings. Units per field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FilterParams {
    /// Time constant of the second-order low-pass of the specific force in the inertial frame, s
    /// (cut-off `√2/(2π·tau_acc)` Hz as in VQF). Larger trusts the gyro more.
    pub tau_acc: f32,
    /// Time constant of the first-order heading correction from the magnetometer, s.
    pub tau_mag: f32,
    /// Time constant of gyro-bias learning from the inclination correction in motion, s
    /// (the bias integrates the correction rate divided by this).
    pub tau_bias_motion: f32,
    /// Time constant of bias learning from the heading correction (clean field only), s;
    /// `0` disables it.
    pub tau_bias_mag: f32,
    /// Largest gyro bias expected, rad/s (estimates are clipped to it; rest needs a low-passed
    /// rate below it).
    pub bias_clip: f32,
    /// Rest detection: time constant of the low-passes the readings are compared with, s.
    pub rest_tau: f32,
    /// Rest: largest deviation of the gyro from its low-pass, rad/s.
    pub rest_gyr: f32,
    /// Rest: largest deviation of the specific force from its low-pass, m/s².
    pub rest_acc: f32,
    /// Rest: the deviations must stay below the thresholds this long, s.
    pub rest_min_s: f32,
    /// Time constant of the at-rest bias estimate (low-pass of the low-passed gyro), s.
    pub rest_bias_tau: f32,
    /// Time constant of the magnetometer pre-filter (in the 6D earth frame), s.
    pub mag_current_tau: f32,
    /// Disturbance: largest relative deviation of the field norm from the reference, 1.
    pub mag_norm_th: f32,
    /// Disturbance: largest deviation of the dip angle from the reference, rad.
    pub mag_dip_th: f32,
    /// Disturbance: largest deviation of the field's heading from the filter's heading, rad.
    pub mag_heading_th: f32,
    /// Growth of the heading test's threshold while heading goes uncorrected (the gyro's
    /// heading drift allowed for), rad/s; corrections shrink it again as they shrink the error.
    pub mag_heading_drift: f32,
    /// A reading must be clean this long before it corrects heading, s.
    pub mag_min_clean_s: f32,
    /// Time constant of the reference norm/dip following the clean field, s.
    pub mag_ref_tau: f32,
    /// A field of another norm/dip, stable while moving, becomes the reference after this, s.
    pub mag_new_s: f32,
    /// … counting only while the gyro rate exceeds this, rad/s.
    pub mag_new_min_gyr: f32,
    /// A heading that disagrees while norm and dip match is accepted after this, s (moving).
    pub mag_heading_recover_s: f32,
    /// A time step longer than this is a gap: nothing is integrated and the low-passes restart
    /// (the bias and the field reference are kept), s.
    pub max_dt: f32,
    /// Specific force above this on any axis is over-range: no inclination correction, m/s².
    pub acc_range: f32,
    /// Rate above this on any axis is over-range (saturated): integrated, but no bias
    /// learning or rest for this sample, rad/s.
    pub gyr_range: f32,
    /// Field norms above this are over-range and ignored, µT.
    pub mag_range: f32,
    /// Latency of the sensor's gyro and accelerometer samples behind their time stamps (the
    /// group delay of the sensor's digital low-pass, plus any transport delay not in the time
    /// stamp), s. A property of the sensor and its configuration, not a tuning: `0` for point
    /// samples taken at the time stamp. See [`OrientationFilter::orientation`].
    pub sensor_delay: f32,
}

impl Default for FilterParams {
    /// One set for all sensors and recordings. The VQF-derived structure's time constants start
    /// from VQF's published defaults (tau_acc 3 s, tau_mag 9 s, rest 1.5 s / 2 °/s / 0.5 m/s²,
    /// norm 10 % / dip 10 °, new field after 20 s above 20 °/s; Laidig & Seel 2023, Table 1);
    /// the values below were then chosen on BROAD as one global set (mean over its trials,
    /// never per trial) and rounded.
    fn default() -> Self {
        FilterParams {
            tau_acc: 3.0,
            tau_mag: 12.0,
            tau_bias_motion: 10.0,
            tau_bias_mag: 0.0,
            bias_clip: 2.0 * DEG,
            rest_tau: 0.5,
            rest_gyr: 0.5 * DEG,
            rest_acc: 0.25,
            rest_min_s: 3.0,
            rest_bias_tau: 5.0,
            mag_current_tau: 0.025,
            mag_norm_th: 0.2,
            mag_dip_th: 7.0 * DEG,
            mag_heading_th: 40.0 * DEG,
            mag_heading_drift: 1.4 * DEG,
            mag_min_clean_s: 0.35,
            mag_ref_tau: 30.0,
            mag_new_s: 20.0,
            mag_new_min_gyr: 20.0 * DEG,
            mag_heading_recover_s: 20.0,
            max_dt: 0.1,
            acc_range: 16.0 * STANDARD_GRAVITY,
            gyr_range: 2000.0 * DEG,
            mag_range: 800.0,
            sensor_delay: 0.0,
        }
    }
}

/// Counters of rejected or suspicious input, per sensor.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FilterCounters {
    /// Samples with NaN/Inf accelerometer or gyro values, ignored.
    pub non_finite: u32,
    /// Time steps that were zero, negative or longer than `max_dt`.
    pub time_gaps: u32,
    /// Magnetometer readings rejected as disturbed (or non-finite, or over-range).
    pub mag_rejected: u32,
    /// Samples with an over-range or saturated accelerometer (no inclination correction).
    pub acc_over_range: u32,
    /// Samples with an over-range or saturated gyro (integrated, no bias learning).
    pub gyr_saturated: u32,
}

/// Orientation and velocity increments over an interval, from [`Strapdown`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Increment {
    /// Orientation of the sensor at the end relative to the start: `q_{S0 S1}`.
    pub dq: Quat,
    /// ∫ specific force dt in the sensor frame at the start, m/s.
    pub dv: Vec3,
    /// ∫ angular rate dt, the sum of the samples' rotation vectors (for rest detection), rad.
    pub dtheta: Vec3,
    /// Length of the interval, s.
    pub dt: f32,
    /// The last sample's rotation vector (rad) and time step (s): the estimate at the end of
    /// the interval is propagated to its time stamp with its rate ([`Increment::last_gyr`]).
    pub last_dtheta: Vec3,
    pub last_dt: f32,
    /// Samples integrated.
    pub samples: u32,
    /// A sample in the interval had a saturated/over-range gyro.
    pub gyr_saturated: bool,
    /// A sample in the interval had a saturated/over-range accelerometer.
    pub acc_saturated: bool,
}

impl Increment {
    pub const ZERO: Increment = Increment {
        dq: Quat::IDENTITY,
        dv: Vec3::ZERO,
        dtheta: Vec3::ZERO,
        dt: 0.0,
        last_dtheta: Vec3::ZERO,
        last_dt: 0.0,
        samples: 0,
        gyr_saturated: false,
        acc_saturated: false,
    };

    /// The last sample's rate, rad/s (not finite without samples).
    pub fn last_gyr(&self) -> Vec3 {
        self.last_dtheta.scale(1.0 / self.last_dt)
    }
}

impl Default for Increment {
    fn default() -> Self {
        Increment::ZERO
    }
}

/// Strapdown integration (SDI) at the sensor rate: accumulates gyro and accelerometer samples
/// into an orientation and a velocity increment, taken at the output rate.
///
/// Per sample only sums (the coning and sculling algorithm, Savage, "Strapdown inertial
/// navigation integration algorithm design", J. Guid. Control Dyn. 21(1), 1998): the rotation
/// vector α = ΣΔθ with the coning term β = Σ ½ α × Δθ, and the velocity increment in the start
/// frame, each sample's ΔV turned by the rotation to its midpoint to second order. The sums are
/// folded into the exact increment (quaternion product) when the rotation since the last fold
/// reaches [`FOLD_RAD`], and at `take`: the error per fold is of third order, < 3·10⁻⁵ of the
/// velocity increment, whatever the interval's length. A hub integrates some 70 samples a frame;
/// a quaternion product per sample would cost it twice as much.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Strapdown {
    /// Folded so far.
    acc: Increment,
    /// Since the last fold, in the frame where it began: rotation vector, coning term and
    /// velocity increment.
    alpha: Vec3,
    beta: Vec3,
    v: Vec3,
    /// The sums hold what came since the last fold; false right after a fold or a take, when
    /// the next sample starts them afresh (writing them, where clearing them would be a
    /// library `memset` on the hub).
    live: bool,
    /// Something was folded since the last take (else the fold is the increment itself).
    folded: bool,
}

/// Rotation since the last fold at which the sums are folded, rad.
pub const FOLD_RAD: f32 = 0.05;

impl Strapdown {
    pub const fn new() -> Self {
        Strapdown {
            acc: Increment::ZERO,
            alpha: Vec3::ZERO,
            beta: Vec3::ZERO,
            v: Vec3::ZERO,
            live: false,
            folded: false,
        }
    }

    /// Adds one sample (rad/s, m/s²) covering `dt` s. Non-finite samples or steps are ignored
    /// and reported with `false`.
    pub fn push(
        &mut self,
        gyr: Vec3,
        acc: Vec3,
        dt: f32,
        gyr_saturated: bool,
        acc_saturated: bool,
    ) -> bool {
        if !(gyr.is_finite() && acc.is_finite() && dt.is_finite() && dt > 0.0) {
            return false;
        }
        self.integrate(
            gyr.scale(dt),
            acc.scale(dt),
            dt,
            gyr_saturated,
            acc_saturated,
        );
        true
    }

    /// [`Strapdown::push`] for a sample the caller knows to be finite, as its rotation vector
    /// `d_theta` (rad) and velocity increment `d_v` (m/s) over a finite `dt > 0` (the hub's,
    /// from integer counts scaled once by scale × dt). Inlined: the hub calls it 70 times a
    /// frame, and the call passes the vectors through memory.
    #[inline(always)]
    pub fn integrate(
        &mut self,
        d_theta: Vec3,
        d_v: Vec3,
        dt: f32,
        gyr_saturated: bool,
        acc_saturated: bool,
    ) {
        // The sample's specific force acts at its midpoint, turned by m from the fold's frame:
        // exp([m×]) ΔV to second order. The first sample since a fold (or take) starts the
        // sums (alpha 0: m is half its own rotation); a branch the hub predicts well, cheaper
        // than multiplying the sums by 0 or 1.
        if self.live {
            let alpha = self.alpha;
            let m = alpha + d_theta.scale(0.5);
            let m_v = m.cross(d_v);
            self.v = self.v + d_v + m_v + m.cross(m_v).scale(0.5);
            self.beta += alpha.cross(d_theta).scale(0.5);
            self.alpha = alpha + d_theta;
        } else {
            let m = d_theta.scale(0.5);
            let m_v = m.cross(d_v);
            self.v = d_v + m_v + m.cross(m_v).scale(0.5);
            self.beta = Vec3::ZERO;
            self.alpha = d_theta;
            self.live = true;
        }
        let a = &mut self.acc;
        // Likewise the increment's sums after a take (`samples` 0).
        if a.samples == 0 {
            a.dtheta = d_theta;
            a.dt = dt;
            a.gyr_saturated = gyr_saturated;
            a.acc_saturated = acc_saturated;
        } else {
            a.dtheta += d_theta;
            a.dt += dt;
            a.gyr_saturated |= gyr_saturated;
            a.acc_saturated |= acc_saturated;
        }
        a.last_dtheta = d_theta;
        a.last_dt = dt;
        a.samples += 1;
        if self.alpha.norm_squared() >= FOLD_RAD * FOLD_RAD {
            self.fold();
        }
    }

    /// The sums since the last fold into the increment (which has samples).
    fn fold(&mut self) {
        let a = &mut self.acc;
        let turn = Quat::from_rotation_vector(self.alpha + self.beta);
        if self.folded {
            a.dv += a.dq.rotate(self.v);
            // Both unit: their product needs only the drift of rounding taken off.
            a.dq = (a.dq * turn).renormalized();
        } else {
            // The usual case at a take, one fold per frame: the sums are the increment.
            a.dv = self.v;
            a.dq = turn;
            self.folded = true;
        }
        self.live = false;
    }

    /// Adds one sample covering `dt` s with the filter's guards: the driver's saturation flags
    /// or a reading at the configured range mark the interval saturated. `false` (nothing
    /// added) for a non-finite sample or step.
    pub fn push_sample(&mut self, s: &ImuSample, dt: f32, p: &FilterParams) -> bool {
        let (gyr, acc) = (s.gyr.v, s.acc.v);
        let gyr_sat = s.gyr_saturated || reaches(gyr, p.gyr_range);
        let acc_sat = s.acc_saturated || reaches(acc, p.acc_range);
        self.push(gyr, acc, dt, gyr_sat, acc_sat)
    }

    /// The increments so far, without resetting.
    pub fn peek(&self) -> Increment {
        let mut folded = *self;
        folded.take()
    }

    /// The increments since the last `take`, and a reset.
    pub fn take(&mut self) -> Increment {
        self.take_with(|inc| *inc)
    }

    /// The increments so far, in place (the sums since the last fold folded in: exact, the
    /// interval goes on).
    pub fn settle(&mut self) -> &Increment {
        if self.acc.samples == 0 {
            return &Increment::ZERO;
        }
        if self.live {
            self.fold();
        }
        &self.acc
    }

    /// The rotation so far (`settle().dq`, to rounding), without folding: the sums go on. The
    /// hub asks for it at each magnetometer reading, ten times a frame, where a fold each time
    /// would cost it more than the reading.
    pub fn turn_so_far(&self) -> Quat {
        let a = &self.acc;
        match (a.samples, self.live, self.folded) {
            (0, _, _) => Quat::IDENTITY,
            (_, false, _) => a.dq,
            (_, true, false) => Quat::from_rotation_vector(self.alpha + self.beta),
            (_, true, true) => a.dq * Quat::from_rotation_vector(self.alpha + self.beta),
        }
    }

    /// [`Strapdown::take`] without moving the increments: `use_it` gets them in place (the hub
    /// takes 17 per frame, and each copy is a library `memcpy` there).
    pub fn take_with<R>(&mut self, use_it: impl FnOnce(&Increment) -> R) -> R {
        if self.acc.samples == 0 {
            return use_it(&Increment::ZERO);
        }
        if self.live {
            self.fold();
        }
        let r = use_it(&self.acc);
        // The next sample starts everything afresh (see `live`).
        self.acc.samples = 0;
        self.folded = false;
        self.live = false;
        r
    }
}

/// A magnetometer reading relative to the reference field.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct MagState {
    /// Pre-filtered field in the 6D earth frame, µT.
    current: Vec3,
    /// Reference norm (µT) and dip (rad); norm 0 until known.
    ref_norm: f32,
    ref_dip: f32,
    /// Candidate new reference while the field differs from the reference.
    cand_norm: f32,
    cand_dip: f32,
    cand_s: f32,
    /// Time the reading has been clean, s.
    clean_s: f32,
    /// Time norm/dip matched while the heading did not, s.
    recover_s: f32,
    /// Heading accepted without the heading test until it agrees again.
    recovering: bool,
    /// Time since the previous field reading (the magnetometer may run slower), s.
    since_s: f32,
    /// Time since the heading low-pass (re)started, s.
    heading_s: f32,
    /// Heading uncertainty allowed for by the heading test: grows by `mag_heading_drift`, shrinks
    /// with every correction as the error does, rad.
    heading_unc: f32,
    disturbed: bool,
}

/// One sensor's orientation estimate, sensor-to-earth (ENU). See the module documentation.
#[derive(Clone, Copy, Debug)]
pub struct OrientationFilter {
    params: FilterParams,
    /// Sensor → almost-inertial frame.
    q_gyr: Quat,
    /// Inclination correction I → E6.
    q_acc: Quat,
    /// Heading offset E6 → E, rad, and its rotation about z (kept with it, as the orientation
    /// is read several times per update).
    delta: f32,
    q_delta: Quat,
    /// The state's orientation, sensor → earth (`q_delta · q_acc · q_gyr`, normalised), kept
    /// by `update_increment` (the hub reads it twice per frame and sensor); `None` after a
    /// per-sample `update`, which would spend more keeping it than its readers save.
    q_state: Option<Quat>,
    bias: Vec3,
    /// Specific force in I, low-passed (value and rate), m/s² and m/s³.
    acc_lp: Vec3,
    acc_lp_rate: Vec3,
    /// The sensor → I rotation matrix (columns), low-passed like the specific force (value and
    /// rate): the inclination correction reacts to a bias through this lagged rotation.
    rot_lp: [Vec3; 3],
    rot_lp_rate: [Vec3; 3],
    /// Time since the inclination low-pass (re)started, s.
    acc_s: f32,
    /// Rest detection low-passes.
    rest_gyr_lp: Vec3,
    rest_acc_lp: Vec3,
    rest_s: f32,
    mag: MagState,
    /// The last sample's bias-corrected rate, rad/s, and how far the state lags that sample's
    /// time stamp, s (see [`OrientationFilter::orientation`]).
    rate: Vec3,
    lead: f32,
    initialised: bool,
    samples_without_mag: u32,
    pub counters: FilterCounters,
}

/// `x` wrapped to (−π, π].
fn wrap(x: f32) -> f32 {
    use core::f32::consts::PI;
    // The filter's angles are sums of two wrapped ones: one step, without a division.
    if x > PI && x <= 3.0 * PI {
        return x - 2.0 * PI;
    }
    if x <= -PI && x > -3.0 * PI {
        return x + 2.0 * PI;
    }
    if x > -PI && x <= PI {
        return x;
    }
    let mut y = libm::fmodf(x + PI, 2.0 * PI);
    if y < 0.0 {
        y += 2.0 * PI;
    }
    y - PI
}

fn clip(v: Vec3, m: f32) -> Vec3 {
    Vec3::new(clamp(v.x, -m, m), clamp(v.y, -m, m), clamp(v.z, -m, m))
}

fn max_abs(v: Vec3) -> f32 {
    max(max(libm::fabsf(v.x), libm::fabsf(v.y)), libm::fabsf(v.z))
}

/// Whether any component reaches `range` in magnitude (cheaper than `max_abs` per sample).
fn reaches(v: Vec3, range: f32) -> bool {
    libm::fabsf(v.x) >= range || libm::fabsf(v.y) >= range || libm::fabsf(v.z) >= range
}

/// Rotation about earth z by `angle` rad.
fn quat_z(angle: f32) -> Quat {
    let h = 0.5 * angle;
    let (s, c) = sin_cos(h);
    Quat::new(c, 0.0, 0.0, s)
}

impl OrientationFilter {
    pub const fn new(params: FilterParams) -> Self {
        OrientationFilter {
            params,
            q_gyr: Quat::IDENTITY,
            q_acc: Quat::IDENTITY,
            delta: 0.0,
            q_delta: Quat::IDENTITY,
            q_state: Some(Quat::IDENTITY),
            bias: Vec3::ZERO,
            acc_lp: Vec3::ZERO,
            acc_lp_rate: Vec3::ZERO,
            rot_lp: [Vec3::ZERO; 3],
            rot_lp_rate: [Vec3::ZERO; 3],
            acc_s: 0.0,
            rest_gyr_lp: Vec3::ZERO,
            rest_acc_lp: Vec3::ZERO,
            rest_s: 0.0,
            mag: MagState {
                current: Vec3::ZERO,
                ref_norm: 0.0,
                ref_dip: 0.0,
                cand_norm: 0.0,
                cand_dip: 0.0,
                cand_s: 0.0,
                clean_s: 0.0,
                recover_s: 0.0,
                recovering: false,
                since_s: 0.0,
                heading_s: 0.0,
                heading_unc: 0.0,
                disturbed: false,
            },
            rate: Vec3::ZERO,
            lead: 0.0,
            initialised: false,
            samples_without_mag: 0,
            counters: FilterCounters {
                non_finite: 0,
                time_gaps: 0,
                mag_rejected: 0,
                acc_over_range: 0,
                gyr_saturated: 0,
            },
        }
    }

    pub fn params(&self) -> &FilterParams {
        &self.params
    }
    /// The 9D orientation at the last sample's time stamp (the 6D one until a magnetometer
    /// reading arrived).
    ///
    /// The state integrates each rate sample over the interval before it, which for a point
    /// sample at the time stamp puts the state `dt/2` ahead of it; a sensor whose samples lag
    /// their time stamps by `sensor_delay` puts it `sensor_delay − dt/2` behind. The estimate is
    /// propagated over that lead along the last bias-corrected rate (first order: the angle is
    /// a few mrad). The state itself is not changed by it.
    pub fn orientation(&self) -> Rotation<Earth, Sensor> {
        Rotation::from_quat_unchecked(self.at_stamp(self.state_quat()))
    }
    /// The magnetometer-free orientation at the last sample's time stamp: exact inclination,
    /// heading of its own.
    pub fn orientation_6d(&self) -> Rotation<Earth, Sensor> {
        Rotation::from_quat_unchecked(self.at_stamp(self.quat_6d()))
    }
    fn at_stamp(&self, q: Quat) -> Quat {
        let h = self.rate.scale(0.5 * self.lead);
        (q * Quat::new(1.0, h.x, h.y, h.z)).normalized()
    }
    /// The filter's state: the orientation at the end of the last integrated interval, not
    /// propagated to the time stamp. A [`Strapdown`] interval started now starts from it.
    /// The orientation at the end of `inc` (its last sample's time stamp), the state turned by
    /// the bias-corrected increment with no correction: `update_increment` then `orientation`
    /// but for the corrections, which can then run every few frames.
    pub fn predict(&self, inc: &Increment) -> Rotation<Earth, Sensor> {
        let b = self.bias.scale(-0.5 * inc.dt);
        let q = self.state_quat() * (inc.dq * Quat::new(1.0, b.x, b.y, b.z));
        let lead = self.params.sensor_delay - 0.5 * inc.last_dt;
        let h = (inc.last_gyr() - self.bias).scale(0.5 * lead);
        Rotation::from_quat_unchecked((q * Quat::new(1.0, h.x, h.y, h.z)).normalized())
    }
    pub fn state_orientation(&self) -> Rotation<Earth, Sensor> {
        Rotation::from_quat_unchecked(self.state_quat())
    }
    fn state_quat(&self) -> Quat {
        self.q_state
            .unwrap_or_else(|| (self.q_delta * self.quat_6d()).normalized())
    }
    fn set_delta(&mut self, delta: f32) {
        self.delta = delta;
        self.q_delta = quat_z(delta);
    }
    fn quat_6d(&self) -> Quat {
        (self.q_acc * self.q_gyr).normalized()
    }
    pub fn gyro_bias(&self) -> Vector<Sensor> {
        Vector::from_vec3(self.bias)
    }
    pub fn is_initialised(&self) -> bool {
        self.initialised
    }
    pub fn at_rest(&self) -> bool {
        self.rest_s >= self.params.rest_min_s
    }
    pub fn mag_disturbed(&self) -> bool {
        self.mag.disturbed
    }
    /// Heading offset E6 → E, rad.
    pub fn heading_offset(&self) -> f32 {
        self.delta
    }

    /// Gyro rate with the estimated bias removed.
    pub fn corrected_rate(&self, s: &ImuSample) -> Vector<Sensor> {
        Vector::from_vec3(s.gyr.v - self.bias)
    }

    /// Feeds one sample taken `dt` seconds after the previous one.
    pub fn update(&mut self, s: &ImuSample, dt: f32) {
        let (gyr, acc) = (s.gyr.v, s.acc.v);
        if !(acc.is_finite() && gyr.is_finite()) {
            self.counters.non_finite += 1;
            return;
        }
        let mag = self.check_mag(s.mag.map(|m| m.v));
        if !self.initialised {
            self.initialise(acc, mag);
            return;
        }
        if !(dt > 0.0 && dt <= self.params.max_dt) {
            self.gap(dt);
            return;
        }
        let gyr_sat = s.gyr_saturated || reaches(gyr, self.params.gyr_range);
        let acc_sat = s.acc_saturated || reaches(acc, self.params.acc_range);
        // One-sample increment: the bias removed before integration.
        let dq = Quat::from_rotation_vector((gyr - self.bias).scale(dt));
        self.step(dq, gyr, acc, mag, dt, gyr_sat, acc_sat);
        self.rate = gyr - self.bias;
        self.lead = self.params.sensor_delay - 0.5 * dt;
    }

    /// Feeds the increments of a [`Strapdown`] interval (the filter then runs at the output
    /// rate) and the magnetometer reading at its end, if any.
    pub fn update_increment(&mut self, inc: &Increment, mag: Option<Vector<Sensor>>) {
        if !(inc.dq.is_finite() && inc.dv.is_finite() && inc.dtheta.is_finite()) {
            self.counters.non_finite += 1;
            return;
        }
        let mag = self.check_mag(mag.map(|m| m.v));
        if inc.samples == 0 {
            return;
        }
        let inv = 1.0 / inc.dt;
        // Mean specific force in the start frame; mean rate.
        let acc = inc.dv.scale(inv);
        let gyr = inc.dtheta.scale(inv);
        if !self.initialised {
            self.initialise(acc, mag);
            return;
        }
        if !(inc.dt > 0.0 && inc.dt <= self.params.max_dt) {
            self.gap(inc.dt);
            return;
        }
        let b = self.bias.scale(-0.5 * inc.dt);
        let dq = (inc.dq * Quat::new(1.0, b.x, b.y, b.z)).normalized();
        let gyr_sat = inc.gyr_saturated || reaches(gyr, self.params.gyr_range);
        let acc_sat = inc.acc_saturated || reaches(acc, self.params.acc_range);
        // The step turns the specific force into I with the orientation at the interval's end,
        // as a sample's is measured there: the mean force, which is in the start frame, is
        // expressed in the end frame first (else the rotation during the interval tilts it).
        let acc = inc.dq.conj().rotate(acc);
        self.step(dq, gyr, acc, mag, inc.dt, gyr_sat, acc_sat);
        self.q_state = Some(self.state_quat());
        let last_gyr = inc.last_gyr();
        if last_gyr.is_finite() && inc.last_dt.is_finite() {
            self.rate = last_gyr - self.bias;
            self.lead = self.params.sensor_delay - 0.5 * inc.last_dt;
        }
    }

    /// A usable field reading, or `None` (counted when it was given but unusable).
    fn check_mag(&mut self, mag: Option<Vec3>) -> Option<Vec3> {
        let m = mag?;
        let n = m.norm();
        if m.is_finite() && n > 1e-3 && n < self.params.mag_range {
            Some(m)
        } else {
            self.counters.mag_rejected += 1;
            None
        }
    }

    fn gap(&mut self, dt: f32) {
        self.counters.time_gaps += 1;
        if dt > self.params.max_dt {
            // The last rate is stale: report the state as it is.
            self.rate = Vec3::ZERO;
            // Motion was missed: restart the low-passes (running means again), keep bias and
            // field reference, forget rest.
            self.acc_s = 0.0;
            self.mag.heading_s = 0.0;
            self.mag.clean_s = 0.0;
            self.rest_s = 0.0;
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        dq: Quat,
        gyr: Vec3,
        acc: Vec3,
        mag: Option<Vec3>,
        dt: f32,
        gyr_sat: bool,
        acc_sat: bool,
    ) {
        let p = self.params;
        if gyr_sat {
            self.counters.gyr_saturated += 1;
        }
        if acc_sat {
            self.counters.acc_over_range += 1;
        }

        // Rest detection on the raw readings against their low-passes.
        let kr = min(dt / p.rest_tau, 1.0);
        self.rest_gyr_lp += (gyr - self.rest_gyr_lp).scale(kr);
        self.rest_acc_lp += (acc - self.rest_acc_lp).scale(kr);
        let still = !gyr_sat
            && !acc_sat
            && (gyr - self.rest_gyr_lp).norm_squared() < p.rest_gyr * p.rest_gyr
            && (acc - self.rest_acc_lp).norm_squared() < p.rest_acc * p.rest_acc
            && max_abs(self.rest_gyr_lp) < p.bias_clip;
        self.rest_s = if still { self.rest_s + dt } else { 0.0 };
        let at_rest = self.rest_s >= p.rest_min_s;
        if at_rest {
            let k = min(dt / p.rest_bias_tau, 1.0);
            self.bias = clip(
                self.bias + (self.rest_gyr_lp - self.bias).scale(k),
                p.bias_clip,
            );
        }

        // Strapdown.
        self.q_gyr = (self.q_gyr * dq).normalized();

        // Inclination: low-pass the specific force in I, turn it vertical.
        if !acc_sat {
            // R_IS once; its columns are the sensor axes in I.
            let [r0, r1, r2] = Mat3::from_quat(self.q_gyr).rows;
            let a_i = Vec3::new(r0.dot(acc), r1.dot(acc), r2.dot(acc));
            let cols = [
                Vec3::new(r0.x, r1.x, r2.x),
                Vec3::new(r0.y, r1.y, r2.y),
                Vec3::new(r0.z, r1.z, r2.z),
            ];
            self.acc_s += dt;
            if self.acc_s < p.tau_acc {
                // Start-up: running mean, then the low-pass continues from it.
                let k = min(dt / self.acc_s, 1.0);
                self.acc_lp += (a_i - self.acc_lp).scale(k);
                self.acc_lp_rate = Vec3::ZERO;
                for (c, x) in self.rot_lp.iter_mut().zip(cols) {
                    *c += (x - *c).scale(k);
                }
                self.rot_lp_rate = [Vec3::ZERO; 3];
            } else {
                // y'' + 2ζω y' + ω² y = ω² x, ζ = 1/√2, ω = √2/τ; semi-implicit Euler.
                let w = core::f32::consts::SQRT_2 / p.tau_acc;
                let (kx, kv) = (w * w * dt, core::f32::consts::SQRT_2 * w * dt);
                let lp2 = |y: &mut Vec3, v: &mut Vec3, x: Vec3| {
                    *v += (x - *y).scale(kx) - v.scale(kv);
                    *y += v.scale(dt);
                };
                lp2(&mut self.acc_lp, &mut self.acc_lp_rate, a_i);
                for ((y, v), x) in self.rot_lp.iter_mut().zip(&mut self.rot_lp_rate).zip(cols) {
                    lp2(y, v, x);
                }
            }
            if let Some(up) = self.q_acc.rotate(self.acc_lp).normalized() {
                // The rotation about a horizontal axis taking `up` to +z.
                let qw = sqrt(0.5 * max(1.0 + up.z, 0.0));
                let corr = if qw > 1e-6 {
                    let s = 0.5 / qw;
                    Quat::new(qw, up.y * s, -up.x * s, 0.0)
                } else {
                    Quat::new(0.0, 1.0, 0.0, 0.0)
                };
                self.q_acc = (corr * self.q_acc).normalized();
                // Bias in motion: a bias error e (sensor axes) turns the filtered gravity by
                // LP(R_IS)·e·dt, which the correction undoes; so e ≈ −LP(R_IS)ᵀ r_I / dt
                // (VQF's idea of using the low-passed rotation, Laidig & Seel 2023, Sec. 3.2).
                if !at_rest && !gyr_sat && p.tau_bias_motion > 0.0 && self.acc_s >= p.tau_acc {
                    let r_i = self.q_acc.conj().rotate(corr.vector().scale(2.0));
                    let [c0, c1, c2] = self.rot_lp;
                    let e = Vec3::new(c0.dot(r_i), c1.dot(r_i), c2.dot(r_i));
                    self.bias = clip(self.bias - e.scale(1.0 / p.tau_bias_motion), p.bias_clip);
                }
            }
        }

        // Heading, over the time since the previous field reading.
        self.mag.since_s += dt;
        match mag {
            Some(m) => {
                let dt_mag = min(self.mag.since_s, p.max_dt);
                self.mag.since_s = 0.0;
                self.heading(m, dt_mag, at_rest || gyr_sat);
            }
            None if self.mag.since_s > p.max_dt => self.mag.disturbed = false,
            None => {}
        }
        self.q_state = None;
    }

    fn heading(&mut self, m: Vec3, dt: f32, no_bias: bool) {
        let p = self.params;
        let q6 = self.quat_6d();
        let m_e = q6.rotate(m);
        let st = &mut self.mag;
        if p.mag_current_tau > 0.0 && st.current != Vec3::ZERO {
            let k = min(dt / p.mag_current_tau, 1.0);
            st.current += (m_e - st.current).scale(k);
        } else {
            st.current = m_e;
        }
        let c = st.current;
        let norm = c.norm();
        let horizontal = sqrt(c.x * c.x + c.y * c.y);
        let dip = libm::atan2f(-c.z, horizontal);
        if st.ref_norm <= 0.0 {
            st.ref_norm = norm;
            st.ref_dip = dip;
        }
        let nd_ok = libm::fabsf(norm - st.ref_norm) < p.mag_norm_th * st.ref_norm
            && libm::fabsf(dip - st.ref_dip) < p.mag_dip_th;
        let moving = self.rest_gyr_lp.norm_squared() > p.mag_new_min_gyr * p.mag_new_min_gyr;

        // A different field, stable in norm and dip while moving, becomes the reference.
        if nd_ok {
            st.cand_s = 0.0;
        } else {
            let same = st.cand_norm > 0.0
                && libm::fabsf(norm - st.cand_norm) < p.mag_norm_th * st.cand_norm
                && libm::fabsf(dip - st.cand_dip) < p.mag_dip_th;
            if same {
                let k = min(dt / p.mag_ref_tau, 1.0);
                st.cand_norm += (norm - st.cand_norm) * k;
                st.cand_dip += (dip - st.cand_dip) * k;
                if moving {
                    st.cand_s += dt;
                }
            } else {
                st.cand_norm = norm;
                st.cand_dip = dip;
                st.cand_s = 0.0;
            }
            if st.cand_s >= p.mag_new_s {
                st.ref_norm = st.cand_norm;
                st.ref_dip = st.cand_dip;
                st.cand_s = 0.0;
                st.recovering = true;
            }
        }

        let heading_known = st.heading_s > 0.0;
        let err = if horizontal > 1e-3 {
            wrap(libm::atan2f(c.x, c.y) - self.delta)
        } else {
            0.0
        };
        st.heading_unc = min(
            st.heading_unc + p.mag_heading_drift * dt,
            core::f32::consts::PI,
        );
        let h_th = p.mag_heading_th + st.heading_unc;
        let h_ok = !heading_known || st.recovering || libm::fabsf(err) < h_th;
        if nd_ok && !h_ok {
            if moving {
                st.recover_s += dt;
            }
            if st.recover_s >= p.mag_heading_recover_s {
                st.recovering = true;
            }
        } else if !nd_ok {
            // Leaky: short norm/dip outliers do not restart the count.
            st.recover_s = max(st.recover_s - dt, 0.0);
        } else {
            st.recover_s = 0.0;
        }
        if st.recovering && libm::fabsf(err) < 0.5 * p.mag_heading_th {
            st.recovering = false;
        }
        let clean = nd_ok && h_ok && horizontal > 1e-3;
        st.clean_s = if clean { st.clean_s + dt } else { 0.0 };
        st.disturbed = !clean || (heading_known && st.clean_s < p.mag_min_clean_s);
        if st.disturbed {
            self.counters.mag_rejected += 1;
            return;
        }
        let kr = min(dt / p.mag_ref_tau, 1.0);
        st.ref_norm += (norm - st.ref_norm) * kr;
        st.ref_dip += (dip - st.ref_dip) * kr;
        st.heading_s += dt;
        let k = if st.heading_s < p.tau_mag {
            min(dt / st.heading_s, 1.0)
        } else {
            dt / p.tau_mag
        };
        let d = err * k;
        st.heading_unc *= 1.0 - k;
        let settled = st.heading_s >= p.tau_mag;
        self.set_delta(wrap(self.delta + d));
        if !no_bias && p.tau_bias_mag > 0.0 && settled {
            // The heading correction about earth z, in sensor axes (q_z(δ) commutes with it).
            let r_s = q6.conj().rotate(Vec3::new(0.0, 0.0, d));
            self.bias = clip(self.bias - r_s.scale(1.0 / p.tau_bias_mag), p.bias_clip);
        }
    }

    fn initialise(&mut self, acc: Vec3, mag: Option<Vec3>) {
        let Some(up) = acc.normalized() else {
            return;
        };
        let mag = match mag {
            Some(m) => Some(m),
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
        // Rows of R_ES are the earth axes in sensor coordinates; I starts as E.
        self.q_gyr = quat_from_rows(east, north, up);
        self.q_acc = Quat::IDENTITY;
        self.set_delta(0.0);
        self.acc_lp = Vec3::new(0.0, 0.0, acc.norm());
        self.acc_lp_rate = Vec3::ZERO;
        self.acc_s = 0.0;
        self.rest_gyr_lp = Vec3::ZERO;
        self.rest_acc_lp = acc;
        self.rate = Vec3::ZERO;
        self.initialised = true;
        self.q_state = None;
    }
}

/// Quaternion of the rotation matrix with rows `r0, r1, r2` (Shepperd's method).
pub fn quat_from_rows(r0: Vec3, r1: Vec3, r2: Vec3) -> Quat {
    let (m00, m01, m02) = (r0.x, r0.y, r0.z);
    let (m10, m11, m12) = (r1.x, r1.y, r1.z);
    let (m20, m21, m22) = (r2.x, r2.y, r2.z);
    let trace = m00 + m11 + m22;
    let q = if trace > 0.0 {
        let s = 2.0 * sqrt(1.0 + trace);
        Quat::new(0.25 * s, (m21 - m12) / s, (m02 - m20) / s, (m10 - m01) / s)
    } else if m00 > m11 && m00 > m22 {
        let s = 2.0 * sqrt(1.0 + m00 - m11 - m22);
        Quat::new((m21 - m12) / s, 0.25 * s, (m01 + m10) / s, (m02 + m20) / s)
    } else if m11 > m22 {
        let s = 2.0 * sqrt(1.0 + m11 - m00 - m22);
        Quat::new((m02 - m20) / s, (m01 + m10) / s, 0.25 * s, (m12 + m21) / s)
    } else {
        let s = 2.0 * sqrt(1.0 + m22 - m00 - m11);
        Quat::new((m10 - m01) / s, (m02 + m20) / s, (m12 + m21) / s, 0.25 * s)
    };
    q.normalized()
}

#[cfg(test)]
mod tests;
