//! Virtual IMUs: each of the 17 sensors on its segment, with the signals a real node would
//! deliver — specific force, angular rate and magnetic field in its own axes, as raw counts of
//! an ICM-42688-P (±16 g, ±2000 °/s) and an MMC5983MA (16-bit), with a seeded noise/bias model.

use crate::walker::{v64, SegmentPose, Walker, Q, V3};

/// Something that moves the 17 segments: the synthetic walker, or motion from markers.
pub trait Motion {
    /// World poses of the segments at time `t`, s.
    fn poses(&self, t: f64) -> [SegmentPose; SEGMENT_COUNT];
    /// Segment dimensions the sensors are placed by (the hub's body model).
    fn dims(&self) -> Dimensions;
    /// Body mass, kg.
    fn mass_kg(&self) -> f64;
}

impl Motion for Walker {
    fn poses(&self, t: f64) -> [SegmentPose; SEGMENT_COUNT] {
        Walker::poses(self, t)
    }
    fn dims(&self) -> Dimensions {
        self.dims
    }
    fn mass_kg(&self) -> f64 {
        self.params.mass_kg
    }
}
use nalgebra::{Matrix3, Rotation3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use stride_core::body::{BodyModel, Dimensions};
use stride_core::body::{Segment, SEGMENT_COUNT};
use stride_core::imu::STANDARD_GRAVITY_F64;
use stride_core::imu::{ImuScale, RawImuSample, SampleSet, STANDARD_GRAVITY};
use stride_core::pipeline::PELVIS_SENSOR_MOUNT;

/// Where a sensor sits on its segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mount {
    /// Sensor position from the segment origin, segment frame, m.
    pub offset: V3,
    /// Segment-from-sensor rotation.
    pub rotation: Q,
}

/// Segment-from-sensor rotation with the sensor's x and z axes given in segment coordinates.
fn axes(x: V3, z: V3) -> Q {
    let y = z.cross(&x);
    Q::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        x, y, z,
    ])))
}

/// Nominal placements, like an inertial suit's: at stride-core's nominal sensor positions, the
/// sensor's z axis out of the skin, x along the segment (or forward on the feet).
pub fn nominal_mounts(d: &Dimensions) -> [Mount; SEGMENT_COUNT] {
    let x = V3::x();
    let y = V3::y();
    let z = V3::z();
    let p = PELVIS_SENSOR_MOUNT.q;
    let pelvis_rot = Q::from_quaternion(nalgebra::Quaternion::new(
        p.w as f64, p.x as f64, p.y as f64, p.z as f64,
    ));
    Segment::ALL.map(|s| {
        use Segment::*;
        let lateral = if matches!(s, RightUpperArm | RightForearm | RightHand | RightUpperLeg) {
            z
        } else {
            -z
        };
        let rotation = match s {
            Pelvis => pelvis_rot,
            Sternum | Head | RightLowerLeg | LeftLowerLeg => axes(y, x),
            RightShoulder | LeftShoulder => axes(y, -x),
            RightFoot | LeftFoot => axes(x, y),
            _ => axes(y, lateral),
        };
        Mount {
            offset: v64(d.sensor_offset(s)),
            rotation,
        }
    })
}

/// Sensor noise and bias, per node.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseModel {
    /// Gyroscope rate noise density, rad/s/√Hz.
    pub gyr_density: f64,
    /// Accelerometer noise density, m/s²/√Hz.
    pub acc_density: f64,
    /// Noise bandwidth of the sensors' output filter, Hz.
    pub bandwidth_hz: f64,
    /// Constant gyro offset per axis, uniform within ±this, rad/s.
    pub gyr_bias: f64,
    /// Constant accelerometer offset per axis, uniform within ±this, m/s².
    pub acc_bias: f64,
    /// Magnetometer RMS noise per axis, µT.
    pub mag_noise: f64,
    /// Mounting misalignment of each non-pelvis sensor, uniform within ±this per axis, rad.
    pub misalignment: f64,
}

impl NoiseModel {
    /// ICM-42688-P, datasheet DS-000347 rev 1.8, Table 1–2: gyro rate noise 2.8 mdps/√Hz,
    /// accelerometer 70 µg/√Hz, with the UI filter's 258 Hz bandwidth at 1 kHz ODR. Offsets
    /// are what remains after the hub's at-rest calibration: ±0.2 °/s and ±5 mg (the raw
    /// datasheet tolerances, ±0.5 °/s and ±20 mg, are removed by it). MMC5983MA: 0.4 mG RMS
    /// (0.04 µT). Mounting within ±3°.
    pub const ICM42688_P: NoiseModel = NoiseModel {
        gyr_density: 2.8e-3 * std::f64::consts::PI / 180.0,
        acc_density: 70e-6 * STANDARD_GRAVITY_F64,
        bandwidth_hz: 258.0,
        gyr_bias: 0.2 * std::f64::consts::PI / 180.0,
        acc_bias: 5e-3 * STANDARD_GRAVITY_F64,
        mag_noise: 0.04,
        misalignment: 3.0 * std::f64::consts::PI / 180.0,
    };
    /// Perfect sensors, perfectly mounted (quantisation remains).
    pub const NONE: NoiseModel = NoiseModel {
        gyr_density: 0.0,
        acc_density: 0.0,
        bandwidth_hz: 0.0,
        gyr_bias: 0.0,
        acc_bias: 0.0,
        mag_noise: 0.0,
        misalignment: 0.0,
    };
}

/// Simulation settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SimConfig {
    pub seed: u64,
    pub noise: NoiseModel,
    /// Walking direction, degrees east of north.
    pub heading_deg: f64,
    /// Earth's field in ENU, µT (default: central Europe, 48 µT at 66° inclination).
    pub field_enu: V3,
    /// Sample rate, Hz.
    pub rate_hz: u32,
    /// Magnetometer output rate, Hz.
    pub mag_rate_hz: u32,
}

impl Default for SimConfig {
    fn default() -> Self {
        SimConfig {
            seed: 1,
            noise: NoiseModel::ICM42688_P,
            heading_deg: 30.0,
            field_enu: V3::new(0.0, 19.6, -44.1),
            rate_hz: 1000,
            mag_rate_hz: 100,
        }
    }
}

/// Ground truth at one sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Truth {
    pub t: f64,
    /// Segment poses in the world frame.
    pub segments: [SegmentPose; SEGMENT_COUNT],
    /// Sensor-to-ENU orientations.
    pub sensor_enu: [Q; SEGMENT_COUNT],
    /// Sensor angular rate in its own axes, rad/s.
    pub sensor_rate: [V3; SEGMENT_COUNT],
    /// Sensor linear acceleration in the world frame, m/s².
    pub sensor_acc_world: [V3; SEGMENT_COUNT],
}

/// The 17 virtual sensors on a moving body (the walker by default).
pub struct VirtualImus<M: Motion = Walker> {
    pub motion: M,
    pub config: SimConfig,
    pub mounts: [Mount; SEGMENT_COUNT],
    /// ENU-from-world rotation (the walking heading).
    pub enu_from_world: Q,
    gyr_bias: [V3; SEGMENT_COUNT],
    acc_bias: [V3; SEGMENT_COUNT],
    rng: ChaCha8Rng,
    scale: ImuScale,
}

const DIFF_H: f64 = 5e-4;

fn to_counts(v: f64, per_count: f64) -> i16 {
    (v / per_count)
        .round()
        .clamp(i16::MIN as f64, i16::MAX as f64) as i16
}

impl<M: Motion> VirtualImus<M> {
    pub fn new(motion: M, config: SimConfig) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(config.seed);
        let mut mounts = nominal_mounts(&motion.dims());
        let n = config.noise;
        let uniform3 = |r: &mut ChaCha8Rng, a: f64| {
            if a == 0.0 {
                V3::zeros()
            } else {
                V3::new(
                    r.random_range(-a..a),
                    r.random_range(-a..a),
                    r.random_range(-a..a),
                )
            }
        };
        let mut gyr_bias = [V3::zeros(); SEGMENT_COUNT];
        let mut acc_bias = [V3::zeros(); SEGMENT_COUNT];
        for i in 0..SEGMENT_COUNT {
            gyr_bias[i] = uniform3(&mut rng, n.gyr_bias);
            acc_bias[i] = uniform3(&mut rng, n.acc_bias);
            let tilt = uniform3(&mut rng, n.misalignment);
            // The pelvis mounting fixes the world heading at calibration: keep it nominal.
            if i != Segment::Pelvis.index() {
                mounts[i].rotation *= Q::from_scaled_axis(tilt);
            }
        }
        // World X (walking direction) at `heading` east of north, Y up, Z = X × Y.
        let h = config.heading_deg.to_radians();
        let xw = V3::new(h.sin(), h.cos(), 0.0);
        let yw = V3::z();
        let zw = xw.cross(&yw);
        let enu_from_world =
            Q::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
                xw, yw, zw,
            ])));
        VirtualImus {
            motion,
            config,
            mounts,
            enu_from_world,
            gyr_bias,
            acc_bias,
            rng,
            scale: ImuScale::ICM42688_MMC5983,
        }
    }

    fn sensor_pose(&self, poses: &[SegmentPose; SEGMENT_COUNT], i: usize) -> (V3, Q) {
        let p = poses[i];
        let m = self.mounts[i];
        (p.origin + p.rotation * m.offset, p.rotation * m.rotation)
    }

    /// Noise-free truth at time `t`.
    pub fn truth(&self, t: f64) -> Truth {
        let before = self.motion.poses(t - DIFF_H);
        let now = self.motion.poses(t);
        let after = self.motion.poses(t + DIFF_H);
        let mut truth = Truth {
            t,
            segments: now,
            sensor_enu: [Q::identity(); SEGMENT_COUNT],
            sensor_rate: [V3::zeros(); SEGMENT_COUNT],
            sensor_acc_world: [V3::zeros(); SEGMENT_COUNT],
        };
        for i in 0..SEGMENT_COUNT {
            let (p0, q0) = self.sensor_pose(&before, i);
            let (p1, q1) = self.sensor_pose(&now, i);
            let (p2, q2) = self.sensor_pose(&after, i);
            truth.sensor_acc_world[i] = (p2 - 2.0 * p1 + p0) / (DIFF_H * DIFF_H);
            truth.sensor_rate[i] = (q0.inverse() * q2).scaled_axis() / (2.0 * DIFF_H);
            truth.sensor_enu[i] = self.enu_from_world * q1;
        }
        truth
    }

    /// The body model matching the motion (its dimensions and mass).
    pub fn body_model(&self) -> BodyModel {
        BodyModel::new(self.motion.dims(), self.motion.mass_kg() as f32)
    }

    /// The walker's true total external (ground) force and moment at time `t`, the moment about
    /// the floor point below the pelvis: `F = Σ m (a − g)`,
    /// `M = Σ (c − P) × m (a − g) + I α + ω × I ω`, from the segments' exact motion.
    pub fn ground_truth_wrench(&self, t: f64) -> (V3, V3, V3) {
        let model = self.body_model();
        let h = DIFF_H;
        let poses = [
            self.motion.poses(t - h),
            self.motion.poses(t),
            self.motion.poses(t + h),
        ];
        let g_up = V3::new(0.0, STANDARD_GRAVITY as f64, 0.0);
        let pelvis = poses[1][Segment::Pelvis.index()].origin;
        let point = V3::new(pelvis.x, 0.0, pelvis.z);
        let (mut force, mut moment) = (V3::zeros(), V3::zeros());
        for seg in Segment::ALL {
            let i = seg.index();
            let inertia = model.segments[i];
            let m = inertia.mass as f64;
            if m <= 0.0 {
                continue;
            }
            let com = v64(inertia.com);
            let c = poses.map(|p| p[i].origin + p[i].rotation * com);
            let a = (c[2] - 2.0 * c[1] + c[0]) / (h * h);
            let f = (a + g_up) * m;
            // Angular velocity (world) at t ± h/2 by differencing, then α.
            let r = poses.map(|p| p[i].rotation);
            let w_a = r[0] * ((r[0].inverse() * r[1]).scaled_axis() / h);
            let w_b = r[1] * ((r[1].inverse() * r[2]).scaled_axis() / h);
            let w = (w_a + w_b) * 0.5;
            let alpha = (w_b - w_a) / h;
            let j = v64(inertia.inertia);
            let ws = r[1].inverse() * w;
            let als = r[1].inverse() * alpha;
            let iw = V3::new(j.x * ws.x, j.y * ws.y, j.z * ws.z);
            let ia = V3::new(j.x * als.x, j.y * als.y, j.z * als.z);
            force += f;
            moment += (c[1] - point).cross(&f) + r[1] * (ia + ws.cross(&iw));
        }
        (force, moment, point)
    }

    /// The sample set of tick `k` (time k / rate) and its truth.
    pub fn sample(&mut self, k: u64) -> (SampleSet, Truth) {
        let t = k as f64 / self.config.rate_hz as f64;
        let truth = self.truth(t);
        let n = self.config.noise;
        let gyr_sigma = n.gyr_density * n.bandwidth_hz.sqrt();
        let acc_sigma = n.acc_density * n.bandwidth_hz.sqrt();
        let mag_every = (self.config.rate_hz / self.config.mag_rate_hz.max(1)).max(1) as u64;
        let mag_fresh = k.is_multiple_of(mag_every);
        let g_world = V3::new(0.0, -STANDARD_GRAVITY as f64, 0.0);
        let mut set = SampleSet {
            t_us: k * 1_000_000 / self.config.rate_hz as u64,
            present: (1 << SEGMENT_COUNT) - 1,
            raw: [RawImuSample::default(); SEGMENT_COUNT],
        };
        for i in 0..SEGMENT_COUNT {
            let q_ws = self.enu_from_world.inverse() * truth.sensor_enu[i];
            let f = q_ws.inverse() * (truth.sensor_acc_world[i] - g_world)
                + self.acc_bias[i]
                + self.gauss3(acc_sigma);
            let w = truth.sensor_rate[i] + self.gyr_bias[i] + self.gauss3(gyr_sigma);
            let m =
                truth.sensor_enu[i].inverse() * self.config.field_enu + self.gauss3(n.mag_noise);
            let s = &self.scale;
            let mag = |v: f64| {
                ((v / s.mag_per_count as f64).round() + s.mag_zero as f64)
                    .clamp(0.0, u16::MAX as f64) as u16
            };
            set.raw[i] = RawImuSample {
                acc: [0, 1, 2].map(|a| to_counts(f[a], s.acc_per_count as f64)),
                gyr: [0, 1, 2].map(|a| to_counts(w[a], s.gyr_per_count as f64)),
                mag: mag_fresh.then(|| [mag(m.x), mag(m.y), mag(m.z)]),
            };
        }
        (set, truth)
    }

    fn gauss3(&mut self, sigma: f64) -> V3 {
        if sigma <= 0.0 {
            return V3::zeros();
        }
        match Normal::new(0.0, sigma) {
            Ok(d) => V3::new(
                d.sample(&mut self.rng),
                d.sample(&mut self.rng),
                d.sample(&mut self.rng),
            ),
            Err(_) => V3::zeros(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::walker::WalkerParams;

    #[test]
    fn a_standing_sensor_reads_gravity_and_earth_field() {
        let mut imus = VirtualImus::new(
            Walker::new(WalkerParams::default()),
            SimConfig {
                noise: NoiseModel::NONE,
                ..Default::default()
            },
        );
        let (set, truth) = imus.sample(500);
        let s = stride_core::imu::ImuSample::from_raw(
            &set.raw[Segment::Sternum.index()],
            &ImuScale::ICM42688_MMC5983,
        );
        assert!(
            (s.acc.norm() - STANDARD_GRAVITY).abs() < 0.01,
            "{:?}",
            s.acc
        );
        assert!(s.gyr.norm() < 0.002);
        let m = s.mag.map(|m| m.norm()).unwrap_or(0.0);
        assert!((m - 48.26).abs() < 0.1, "field {m}");
        // The sternum sensor's z axis points forward (world X): its reading of "up" lies on its x.
        assert!(s.acc.v.x > 9.7, "{:?}", s.acc);
        assert!(truth.sensor_rate.iter().all(|w| w.norm() < 1e-9));
    }

    #[test]
    fn same_seed_same_samples() {
        let mk = || VirtualImus::new(Walker::new(WalkerParams::default()), SimConfig::default());
        let (mut a, mut b) = (mk(), mk());
        for k in [0, 1, 2500, 4000] {
            assert_eq!(a.sample(k).0, b.sample(k).0);
        }
    }
}
