//! IMU samples: the raw register counts a node delivers, their scale, and SI samples.
//!
//! The parts assumed are the ICM-42688-P (6-axis, ±16 g, ±2000 °/s, 16-bit) and the MMC5983MA
//! magnetometer (16-bit output mode, ±8 G). Conversion from counts to SI lives here, in one place,
//! so the firmware and the in-process run convert identically; its factors are computed from the
//! full-scale settings in [`crate::sensors`], the ones the firmware's drivers write.

use crate::body::SEGMENT_COUNT;
use crate::math::{Sensor, Vector};
use crate::sensors::{icm42688, mmc5983};
use crate::time::Instant;
use serde::{Deserialize, Serialize};

/// Standard gravity, m/s² (CGPM 1901): the one definition, for the host's f64 arithmetic (body
/// weight, %BW, the simulated sensors' noise in g).
pub const STANDARD_GRAVITY_F64: f64 = 9.80665;
/// Standard gravity, m/s², in the hub's f32: sensor scale factors, gravity in the body model.
pub const STANDARD_GRAVITY: f32 = STANDARD_GRAVITY_F64 as f32;

/// One node's raw reading at one tick.
///
/// Word-aligned: the hub copies 17 of these every tick, and at the fields' own 2-byte alignment
/// the compiler copies them with a byte-wise library `memcpy` (≈ 150 instructions each on the
/// Cortex-M4) instead of five word moves.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[repr(align(4))]
pub struct RawImuSample {
    /// Accelerometer counts, sensor axes.
    pub acc: [i16; 3],
    /// Gyroscope counts, sensor axes.
    pub gyr: [i16; 3],
    /// Magnetometer counts (unsigned, offset binary as the MMC5983MA delivers them), when a new
    /// measurement came at this tick (the magnetometer runs slower than the IMU).
    pub mag: Option<[u16; 3]>,
}

/// Scale factors from counts to SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuScale {
    /// m/s² per accelerometer count.
    pub acc_per_count: f32,
    /// rad/s per gyroscope count.
    pub gyr_per_count: f32,
    /// µT per magnetometer count.
    pub mag_per_count: f32,
    /// Magnetometer count that means zero field.
    pub mag_zero: u16,
}

impl ImuScale {
    /// ICM-42688-P at the hub's ranges ([`icm42688::HUB_ACCEL_FS`], ±16 g, 2048 LSB/g;
    /// [`icm42688::HUB_GYRO_FS`], ±2000 °/s, 16.4 LSB/(°/s); datasheet DS-000347 Tables 1–2);
    /// MMC5983MA read as 16 bits: 4096 counts/G, null field at 32768 (datasheet rev. A).
    pub const ICM42688_MMC5983: ImuScale = ImuScale {
        acc_per_count: icm42688::HUB_ACCEL_FS.m_per_s2_per_count(),
        gyr_per_count: icm42688::HUB_GYRO_FS.rad_per_s_per_count(),
        mag_per_count: mmc5983::MICROTESLA_PER_COUNT_16,
        mag_zero: mmc5983::NULL_FIELD_16,
    };

    /// Accelerometer counts in m/s².
    pub fn acc(&self, c: [i16; 3]) -> Vector<Sensor> {
        scaled(c, self.acc_per_count)
    }
    /// Gyroscope counts in rad/s.
    pub fn gyr(&self, c: [i16; 3]) -> Vector<Sensor> {
        scaled(c, self.gyr_per_count)
    }
    /// Magnetometer counts in µT.
    pub fn mag(&self, c: [u16; 3]) -> Vector<Sensor> {
        let m = |c: u16| (c as i32 - self.mag_zero as i32) as f32 * self.mag_per_count;
        Vector::new(m(c[0]), m(c[1]), m(c[2]))
    }

    /// Accelerometer full scale in m/s².
    pub fn acc_full_scale(&self) -> f32 {
        self.acc_per_count * 32768.0
    }
    /// Gyroscope full scale in rad/s.
    pub fn gyr_full_scale(&self) -> f32 {
        self.gyr_per_count * 32768.0
    }
}

/// A reading in SI units, sensor axes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImuSample {
    /// Specific force, m/s² (gravity included: a sensor at rest reads +g upwards).
    pub acc: Vector<Sensor>,
    /// Angular rate, rad/s.
    pub gyr: Vector<Sensor>,
    /// Magnetic field, µT, when a new one was measured.
    pub mag: Option<Vector<Sensor>>,
    /// An accelerometer axis is at full scale.
    pub acc_saturated: bool,
    /// A gyroscope axis is at full scale.
    pub gyr_saturated: bool,
}

pub(crate) fn scaled(c: [i16; 3], k: f32) -> Vector<Sensor> {
    Vector::new(c[0] as f32 * k, c[1] as f32 * k, c[2] as f32 * k)
}

/// An axis of `c` is at the converter's rail (full scale).
pub fn at_rail(c: [i16; 3]) -> bool {
    // 0x7FFF and 0x8000 are the two bit patterns just below 0x7FFF + 2; without branches (the
    // hub tests six axes a sample, and short-circuiting costs it a branch each).
    let rail = |c: i16| (c as u16).wrapping_sub(0x7FFF) <= 1;
    rail(c[0]) | rail(c[1]) | rail(c[2])
}

/// Every axis of `c` within half the converter's scale (|count| < 16384, and −16384): then no
/// axis is at a rail nor at a range test of half scale or more ([`CountRange::from_half_scale`]).
/// The hub screens each sample with this, a few instructions an axis, before the exact tests.
pub fn within_half_scale(c: [i16; 3]) -> bool {
    // c + 2¹⁴ is in [0, 2¹⁵) exactly for c in [−2¹⁴, 2¹⁴): no bit from 15 up in any axis.
    let s = |c: i16| (i32::from(c) + 0x4000) as u32;
    (s(c[0]) | s(c[1]) | s(c[2])) < 0x8000
}

/// A range test on scaled readings (|count · per_count| ≥ range on some axis) done on the counts:
/// the hub tests every sample, and the count comparison is exactly the same test, since
/// scaling by a positive factor is monotonic and symmetric in floating point.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct CountRange {
    /// The smallest count magnitude that reaches the range (above 32768: never).
    limit: u32,
}

impl CountRange {
    pub fn new(range: f32, per_count: f32) -> CountRange {
        let reaches = |n: u32| n as f32 * per_count >= range;
        if !(range > 0.0 && per_count > 0.0 && range.is_finite() && per_count.is_finite()) {
            // Nothing sensible to compare with: the float test decides (0 or NaN ranges).
            return CountRange {
                limit: if reaches(0) { 0 } else { u32::MAX },
            };
        }
        // Near range / per_count, then to the exact smallest magnitude that passes.
        let guess = range / per_count;
        let mut n = if guess < 40_000.0 {
            guess as u32
        } else {
            40_000
        };
        while n > 0 && reaches(n - 1) {
            n -= 1;
        }
        while !reaches(n) && n <= 32_768 {
            n += 1;
        }
        CountRange { limit: n }
    }

    /// No count within half scale reaches the range ([`within_half_scale`] screens for it).
    pub fn from_half_scale(&self) -> bool {
        self.limit > 16_384
    }

    /// Some axis of `c` reaches the range.
    pub fn reached(&self, c: [i16; 3]) -> bool {
        // The largest magnitude against the limit: one comparison (a limit above 32768 is
        // never reached).
        let m = c[0]
            .unsigned_abs()
            .max(c[1].unsigned_abs())
            .max(c[2].unsigned_abs());
        u32::from(m) >= self.limit
    }
}

impl ImuSample {
    pub fn from_raw(raw: &RawImuSample, scale: &ImuScale) -> ImuSample {
        ImuSample {
            acc: scale.acc(raw.acc),
            gyr: scale.gyr(raw.gyr),
            mag: raw.mag.map(|c| scale.mag(c)),
            acc_saturated: at_rail(raw.acc),
            gyr_saturated: at_rail(raw.gyr),
        }
    }
}

/// The readings of all nodes at one 1 kHz tick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct SampleSet {
    /// Hub time of the tick.
    pub t_us: u64,
    /// Bit `i` set: node `i` delivered `raw[i]` at this tick.
    pub present: u32,
    pub raw: [RawImuSample; SEGMENT_COUNT],
}

impl SampleSet {
    pub fn time(&self) -> Instant {
        Instant::from_micros(self.t_us)
    }
    pub fn is_present(&self, i: usize) -> bool {
        i < SEGMENT_COUNT && self.present & (1 << i) != 0
    }
    pub fn get(&self, i: usize) -> Option<&RawImuSample> {
        if self.is_present(i) {
            self.raw.get(i)
        } else {
            None
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hubs_gravity_is_the_nearest_f32_to_the_standard_value() {
        // Derived from the f64 definition; the hub's arithmetic must see the same bits as the
        // f32 literal it was written with before.
        assert_eq!(STANDARD_GRAVITY.to_bits(), 9.806_65_f32.to_bits());
    }

    #[test]
    fn the_count_range_test_is_the_scaled_one_for_every_count() {
        let icm = ImuScale::ICM42688_MMC5983;
        let deg = core::f32::consts::PI / 180.0;
        for (range, k) in [
            (16.0 * STANDARD_GRAVITY, icm.acc_per_count),
            (2000.0 * deg, icm.gyr_per_count),
            (1000.0 * deg, icm.gyr_per_count),
            (8.0 * STANDARD_GRAVITY, icm.acc_per_count),
            (3.0, 0.1),
            (12.345, 0.0123),
            (1e-3, 1.0),
            (0.0, 0.01),
            (1e9, 0.01),
        ] {
            let r = CountRange::new(range, k);
            for c in i16::MIN..=i16::MAX {
                let scaled = libm::fabsf(c as f32 * k) >= range;
                for axis in 0..3 {
                    // The count on one axis, a smaller one on the others.
                    let mut v = [c / 2; 3];
                    v[axis] = c;
                    assert_eq!(
                        r.reached(v),
                        scaled,
                        "count {c} on axis {axis}, range {range}, k {k}"
                    );
                }
            }
        }
    }

    #[test]
    fn the_half_scale_screen_passes_exactly_the_counts_within_half_scale() {
        let icm = ImuScale::ICM42688_MMC5983;
        let ranges = [
            CountRange::new(16.0 * STANDARD_GRAVITY, icm.acc_per_count),
            CountRange::new(8.0 * STANDARD_GRAVITY + 0.01, icm.acc_per_count),
        ];
        assert!(ranges.iter().all(|r| r.from_half_scale()));
        assert!(!CountRange::new(8.0 * STANDARD_GRAVITY, icm.acc_per_count).from_half_scale());
        for c in i16::MIN..=i16::MAX {
            for axis in 0..3 {
                let mut v = [-16_384, 16_383, 0];
                v[axis] = c;
                let inside = (-16_384..16_384).contains(&c);
                assert_eq!(within_half_scale(v), inside, "{c} on axis {axis}");
                if inside {
                    // What the screen lets through is neither at a rail nor in range.
                    assert!(!at_rail(v) && ranges.iter().all(|r| !r.reached(v)), "{c}");
                }
            }
        }
    }

    #[test]
    fn rails_are_the_two_extreme_counts_on_any_axis() {
        for c in i16::MIN..=i16::MAX {
            for axis in 0..3 {
                let mut v = [1000; 3];
                v[axis] = c;
                assert_eq!(
                    at_rail(v),
                    c == i16::MIN || c == i16::MAX,
                    "{c} on axis {axis}"
                );
            }
        }
    }

    #[test]
    fn the_hub_scale_is_bit_for_bit_the_datasheet_figures() {
        let icm = ImuScale::ICM42688_MMC5983;
        let deg = core::f32::consts::PI / 180.0;
        assert_eq!(
            icm.acc_per_count.to_bits(),
            (STANDARD_GRAVITY / 2048.0).to_bits()
        );
        assert_eq!(icm.gyr_per_count.to_bits(), (deg / 16.4).to_bits());
        assert_eq!(icm.mag_per_count.to_bits(), (100.0f32 / 4096.0).to_bits());
        assert_eq!(icm.mag_zero, 32768);
    }

    #[test]
    fn one_g_reads_as_standard_gravity() {
        let raw = RawImuSample {
            acc: [0, 0, 2048],
            ..Default::default()
        };
        let s = ImuSample::from_raw(&raw, &ImuScale::ICM42688_MMC5983);
        assert!((s.acc.v.z - STANDARD_GRAVITY).abs() < 1e-6);
        assert!(!s.acc_saturated);
        assert!(s.mag.is_none());
    }

    #[test]
    fn rails_flag_saturation() {
        let raw = RawImuSample {
            gyr: [0, i16::MAX, 0],
            mag: Some([32768 + 4096, 32768, 0]),
            ..Default::default()
        };
        let s = ImuSample::from_raw(&raw, &ImuScale::ICM42688_MMC5983);
        assert!(s.gyr_saturated);
        let m = s.mag.map(|m| m.to_array()).unwrap_or_default();
        assert!((m[0] - 100.0).abs() < 1e-4 && m[1] == 0.0 && (m[2] + 800.0).abs() < 1e-3);
    }
}
