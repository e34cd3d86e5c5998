//! Fixed-size integers on the wire, and the quantisation from SI values to them.
//!
//! postcard writes integers as varints, whose worst case (3 bytes for an `i16`) would break the
//! 384-byte frame budget, so quantised values travel as fixed little-endian bytes.
//! A value that is not finite travels as the integer's minimum ("not available") and comes back
//! as NaN; finite values outside the range saturate.

use crate::math::Quat;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// A 16-bit signed quantity, 2 bytes little-endian on the wire.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fx16(pub i16);
/// A 32-bit signed quantity, 4 bytes little-endian on the wire.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fx32(pub i32);
/// A 64-bit unsigned quantity, 8 bytes little-endian on the wire.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fxu64(pub u64);

macro_rules! fixed_le {
    ($t:ident, $inner:ty, $n:expr) => {
        impl Serialize for $t {
            fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                self.0.to_le_bytes().serialize(s)
            }
        }
        impl<'de> Deserialize<'de> for $t {
            fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                <[u8; $n]>::deserialize(d).map(|b| $t(<$inner>::from_le_bytes(b)))
            }
        }
    };
}
fixed_le!(Fx16, i16, 2);
fixed_le!(Fx32, i32, 4);
fixed_le!(Fxu64, u64, 8);

/// `x` (|x| ≤ 2²²) rounded to the nearest integer, halves to even (IEEE 754's default, libm's
/// `rintf`): adding and taking away 1.5·2²³ leaves no fraction bits, so the FPU's own rounding
/// does it in two additions. The hub quantises some 150 values a frame; the same f32 operations
/// give the same integers on the host.
fn round_even(x: f32) -> i32 {
    const SHIFT: f32 = 12_582_912.0; // 1.5 · 2²³
    ((x + SHIFT) - SHIFT) as i32
}

/// Quantises `x` to steps of `step`; NaN/Inf become `i16::MIN` (not available).
pub fn q16(x: f32, step: f32) -> Fx16 {
    let r = x / step;
    // One comparison on the usual path (NaN fails it too): the rounded value is within ±32767.
    if libm::fabsf(r) <= 32_767.0 {
        return Fx16(round_even(r) as i16);
    }
    Fx16(if !x.is_finite() {
        i16::MIN
    } else if r > 0.0 {
        i16::MAX
    } else {
        i16::MIN + 1
    })
}

/// Inverse of [`q16`]; `i16::MIN` gives NaN.
pub fn dq16(v: Fx16, step: f32) -> f32 {
    if v.0 == i16::MIN {
        f32::NAN
    } else {
        v.0 as f32 * step
    }
}

/// Quantises `x` to steps of `step` in 32 bits; NaN/Inf become `i32::MIN`.
pub fn q32(x: f32, step: f32) -> Fx32 {
    if !x.is_finite() {
        return Fx32(i32::MIN);
    }
    let r = x / step;
    if libm::fabsf(r) <= 4_194_304.0 {
        // Within ±2²² (±419 m at 0.1 mm): the FPU's rounding, as `q16`.
        return Fx32(round_even(r));
    }
    let r = libm::rintf(r);
    // f32 cannot hold i32::MAX exactly; 2^31 - 128 is the largest f32 below it.
    Fx32(if r >= 2_147_483_520.0 {
        2_147_483_520
    } else if r <= -2_147_483_520.0 {
        -2_147_483_520
    } else {
        r as i32
    })
}

/// Inverse of [`q32`]; `i32::MIN` gives NaN.
pub fn dq32(v: Fx32, step: f32) -> f32 {
    if v.0 == i32::MIN {
        f32::NAN
    } else {
        (v.0 as f64 * step as f64) as f32
    }
}

pub fn q16x3(v: [f32; 3], step: f32) -> [Fx16; 3] {
    [q16(v[0], step), q16(v[1], step), q16(v[2], step)]
}
pub fn dq16x3(v: [Fx16; 3], step: f32) -> [f32; 3] {
    [dq16(v[0], step), dq16(v[1], step), dq16(v[2], step)]
}

/// A unit quaternion in 6 bytes: "smallest three". The largest component is dropped (made
/// positive, its index in 2 bits); the other three, each within ±1/√2, take 15 bits each.
/// Worst-case rotation error about 0.005° (each component off by at most half of √2/32767).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PackedQuat(pub [u8; 6]);

const QMAX: f32 = 32767.0;
const INV_SQRT2: f32 = core::f32::consts::FRAC_1_SQRT_2;
const SQRT2: f32 = core::f32::consts::SQRT_2;

impl PackedQuat {
    pub fn pack(q: Quat) -> PackedQuat {
        // A unit quaternion to within 10⁻⁵ packs as it is (its normalised form differs by far
        // less than a step); others are normalised first.
        let n2 = q.dot(q);
        let q = if libm::fabsf(n2 - 1.0) < 1e-5 {
            q
        } else {
            q.normalized()
        };
        let c = q.to_array();
        let a = c.map(libm::fabsf);
        // The first of the largest, by a tournament (fewer branches than a scan).
        let (i01, a01) = if a[1] > a[0] { (1, a[1]) } else { (0, a[0]) };
        let (i23, a23) = if a[3] > a[2] { (3, a[3]) } else { (2, a[2]) };
        let largest = if a23 > a01 { i23 } else { i01 };
        // The largest made positive; the others, each within ±1/√2 of it, onto [0, QMAX]:
        // y = (c·sign + 1/√2)/√2 · QMAX, as one multiply-add.
        let gain = if c[largest] < 0.0 {
            -QMAX / SQRT2
        } else {
            QMAX / SQRT2
        };
        const OTHERS: [[usize; 3]; 4] = [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]];
        // Bits 0–1 the index, then the three components, 15 bits each: 47 bits, in a u32 and a
        // u16 (64-bit shifts are several instructions each on the hub).
        let u = OTHERS[largest].map(|i| {
            let y = c[i] * gain + QMAX * 0.5;
            // Clamped to [0, QMAX] (rounding error can leave it a hair outside), then through
            // u32: f32 → u64 is a library call on the hub.
            if y <= 0.0 {
                0
            } else if y >= QMAX {
                QMAX as u32
            } else {
                round_even(y) as u32
            }
        });
        let lo = (largest as u32 | u[0] << 2 | u[1] << 17).to_le_bytes();
        let hi = (u[2] as u16).to_le_bytes();
        PackedQuat([lo[0], lo[1], lo[2], lo[3], hi[0], hi[1]])
    }

    pub fn unpack(self) -> Quat {
        let b = self.0;
        let bits = u64::from_le_bytes([b[0], b[1], b[2], b[3], b[4], b[5], 0, 0]);
        let largest = (bits & 3) as usize;
        let mut c = [0.0f32; 4];
        let mut shift = 2;
        let mut sum = 0.0;
        for (i, ci) in c.iter_mut().enumerate() {
            if i == largest {
                continue;
            }
            let u = ((bits >> shift) & 0x7fff) as f32;
            *ci = u / QMAX * SQRT2 - INV_SQRT2;
            sum += *ci * *ci;
            shift += 15;
        }
        c[largest] = crate::math::sqrt(if sum < 1.0 { 1.0 - sum } else { 0.0 });
        Quat::from_array(c).normalized()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Vec3;

    #[test]
    fn quantising_rounds_as_rintf() {
        let step = 0.1f32;
        let mut x = -3300.0f32;
        while x < 3300.0 {
            for v in [x, x + 0.05, x - 0.05, libm::nextafterf(x + 0.05, 0.0)] {
                let r = libm::rintf(v / step);
                let want = r.clamp((i16::MIN + 1) as f32, i16::MAX as f32) as i16;
                assert_eq!(q16(v, step), Fx16(want), "{v}");
            }
            x += 0.731;
        }
        for v in [
            -0.5f32,
            0.5,
            -1.5,
            2.5,
            0.49999997,
            -0.49999997,
            32_766.5,
            -32_766.5,
            32_767.4,
            -32_767.4,
            32_767.5,
            -32_767.5,
        ] {
            let want = libm::rintf(v).clamp((i16::MIN + 1) as f32, i16::MAX as f32) as i16;
            assert_eq!(q16(v, 1.0), Fx16(want), "{v}");
        }
    }

    #[test]
    fn rounding_is_rintf_through_the_range() {
        // Every half and its neighbours: where the ties rule shows.
        for k in -8_388_608i32..=8_388_608 {
            let x = k as f32 * 0.5;
            for v in [
                x,
                libm::nextafterf(x, f32::INFINITY),
                libm::nextafterf(x, -f32::INFINITY),
            ] {
                assert_eq!(round_even(v), libm::rintf(v) as i32, "{v}");
            }
        }
    }

    #[test]
    fn positions_round_as_rintf_on_both_sides_of_the_fast_range() {
        for base in [0.0f32, 4_194_300.0, -4_194_300.0, 9_000_000.0, -9_000_000.0] {
            for k in -40..40 {
                let v = base + k as f32 * 0.25;
                assert_eq!(q32(v, 1.0), Fx32(libm::rintf(v) as i32), "{v}");
            }
        }
    }

    #[test]
    fn sentinel_and_saturation() {
        assert_eq!(q16(f32::NAN, 0.1), Fx16(i16::MIN));
        assert!(dq16(Fx16(i16::MIN), 0.1).is_nan());
        assert_eq!(q16(1e9, 0.1), Fx16(i16::MAX));
        assert_eq!(q16(-1e9, 0.1), Fx16(i16::MIN + 1));
        assert_eq!(q32(f32::INFINITY, 1.0), Fx32(i32::MIN));
        assert_eq!(q32(-3.0e10, 1.0), Fx32(-2_147_483_520));
    }

    #[test]
    fn packed_quaternion_error_is_below_a_hundredth_degree() {
        let axes = [
            Vec3::new(1.0, 0.0, 0.0),
            Vec3::new(0.3, -0.8, 0.52),
            Vec3::new(0.0, 0.0, 1.0),
        ];
        for axis in axes {
            let axis = axis.normalized().unwrap_or(Vec3::new(1.0, 0.0, 0.0));
            for k in 0..64 {
                let q = Quat::from_axis_angle(axis, k as f32 * 0.1);
                let back = PackedQuat::pack(q).unpack();
                let err = (back * q.conj()).angle().to_degrees();
                assert!(err < 0.01, "error {err}° at k={k}");
                // Not unit: packed as its unit form (within a step), whatever the scale.
                for scale in [0.5f32, 1.0 + 3e-5, 2.0] {
                    let s = Quat::new(q.w * scale, q.x * scale, q.y * scale, q.z * scale);
                    let back = PackedQuat::pack(s).unpack();
                    let err = (back * q.conj()).angle().to_degrees();
                    assert!(err < 0.01, "error {err}° at k={k}, scale {scale}");
                }
            }
        }
    }
}
