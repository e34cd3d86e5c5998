//! Small 3-vector and quaternion types, with frames in the type.
//!
//! Why not nalgebra here: its `f32` transcendental functions resolve to `std` on the host and to
//! `libm` on the target, and the hub's frames must be byte-identical on both. Every function below
//! calls [`sqrt`], [`sin_cos`] or `libm` explicitly, so host tests check the arithmetic the hub
//! runs.
//!
//! Frames are zero-sized marker types. `Vector<F>` is a vector expressed in frame `F`;
//! `Rotation<A, B>` (`q_AB`) rotates vectors from frame `B` to frame `A`, so
//! `Rotation<A, B> * Rotation<B, C> = Rotation<A, C>` and mixing frames does not compile.

use core::marker::PhantomData;
use core::ops::{Add, AddAssign, Mul, Neg, Sub};

/// A sensor's own axes (the IMU's package frame).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sensor;
/// A body segment's anatomical frame (ISB: X anterior, Y proximal/superior, Z right).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Segment;
/// The earth frame used by fusion: ENU (x east, y north, z up).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Earth;
/// The world/lab frame for kinetics: X anterior (walking direction at calibration), Y up, Z right.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct World;

/// √x, correctly rounded (IEEE 754), so the same bits on every target. On the Cortex-M4F it is
/// the FPU's `vsqrt.f32` (one instruction, 14 cycles); libm's `sqrtf` there is an integer
/// routine of some fifty instructions, and the fusion takes several square roots per sample.
#[inline]
pub fn sqrt(x: f32) -> f32 {
    #[cfg(all(target_arch = "arm", target_abi = "eabihf"))]
    {
        let bits: u32;
        // SAFETY: saves s0 on the stack, takes the root there and restores it, so no register
        // the compiler uses changes; it touches no Rust-visible memory or flags. (The value
        // travels through core registers because rustc's `sreg` operands need the `vfp2`
        // target feature, which it does not infer from the hard-float target.) Invalid input
        // gives the default NaN, as libm does.
        #[allow(unsafe_code)]
        unsafe {
            core::arch::asm!(
                "vpush {{s0}}",
                "vmov s0, {x}",
                "vsqrt.f32 s0, s0",
                "vmov {r}, s0",
                "vpop {{s0}}",
                x = in(reg) x.to_bits(),
                r = lateout(reg) bits,
                options(pure, nomem, preserves_flags)
            );
        }
        f32::from_bits(bits)
    }
    #[cfg(not(all(target_arch = "arm", target_abi = "eabihf")))]
    {
        libm::sqrtf(x)
    }
}

/// The smaller of `a` and `b`, by one comparison: `f32::min` is a library call (`fminf`) on the
/// hub. As with `f32::min`, a NaN `a` gives `b` (a NaN `b` is passed through).
#[inline]
pub fn min(a: f32, b: f32) -> f32 {
    if a < b {
        a
    } else {
        b
    }
}

/// The larger of `a` and `b`; as [`min`].
#[inline]
pub fn max(a: f32, b: f32) -> f32 {
    if a > b {
        a
    } else {
        b
    }
}

/// `x` limited to [`lo`, `hi`] (NaN stays NaN). Not `f32::clamp`: that one asserts `lo ≤ hi`
/// with a message that formats floats, which alone brings some 20 KB of float formatting into
/// the firmware.
#[inline]
pub fn clamp(x: f32, lo: f32, hi: f32) -> f32 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// (sin x, cos x) in single precision only, within 2 ulp of the true values for |x| ≤ 64 rad.
///
/// Why not libm's `sinf`/`cosf`: they evaluate their kernels in `f64`, which the Cortex-M4F
/// has no hardware for (about a thousand instructions per call in soft-float); the hub takes
/// several per sensor and frame. Here: reduction by π/2 in three parts (the first two with
/// short mantissas, so `k·part` is exact for |k| < 128), then the Taylor series of sin and cos
/// on |r| ≤ π/4 to the x¹¹ and x¹² terms, whose first omitted terms are below 2·10⁻⁹. Larger
/// or non-finite arguments go to libm.
pub fn sin_cos(x: f32) -> (f32, f32) {
    if x.is_nan() || libm::fabsf(x) > 64.0 {
        return (libm::sinf(x), libm::cosf(x));
    }
    // π/2 = P1 + P2 + P3 (1.570770263671875, 2.6063062250614166e-5, 6.077094383272197e-11):
    // P1 and P2 hold 16 significant bits each.
    const P1: f32 = f32::from_bits(0x3fc9_0f00);
    const P2: f32 = f32::from_bits(0x37da_a200);
    const P3: f32 = f32::from_bits(0x2e85_a300);
    let kf = x * core::f32::consts::FRAC_2_PI;
    let k = (if kf < 0.0 { kf - 0.5 } else { kf + 0.5 }) as i32;
    let kf = k as f32;
    let r = ((x - kf * P1) - kf * P2) - kf * P3;
    let r2 = r * r;
    let s = r + r
        * r2
        * (-1.0 / 6.0
            + r2 * (1.0 / 120.0
                + r2 * (-1.0 / 5040.0 + r2 * (1.0 / 362_880.0 - r2 * (1.0 / 39_916_800.0)))));
    let c = 1.0
        + r2 * (-0.5
            + r2 * (1.0 / 24.0
                + r2 * (-1.0 / 720.0 + r2 * (1.0 / 40_320.0 - r2 * (1.0 / 3_628_800.0)))));
    match k & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

/// A plain 3-vector without a frame, for internal arithmetic.
#[derive(Clone, Copy, Debug, PartialEq, Default)]
pub struct Vec3 {
    pub x: f32,
    pub y: f32,
    pub z: f32,
}

impl Vec3 {
    pub const ZERO: Vec3 = Vec3 {
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };
    pub const fn new(x: f32, y: f32, z: f32) -> Self {
        Vec3 { x, y, z }
    }
    pub const fn from_array(a: [f32; 3]) -> Self {
        Vec3 {
            x: a[0],
            y: a[1],
            z: a[2],
        }
    }
    pub const fn to_array(self) -> [f32; 3] {
        [self.x, self.y, self.z]
    }
    pub fn dot(self, o: Vec3) -> f32 {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    pub fn cross(self, o: Vec3) -> Vec3 {
        Vec3::new(
            self.y * o.z - self.z * o.y,
            self.z * o.x - self.x * o.z,
            self.x * o.y - self.y * o.x,
        )
    }
    pub fn norm_squared(self) -> f32 {
        self.dot(self)
    }
    pub fn norm(self) -> f32 {
        sqrt(self.norm_squared())
    }
    pub fn scale(self, s: f32) -> Vec3 {
        Vec3::new(self.x * s, self.y * s, self.z * s)
    }
    /// The unit vector, or `None` for a (near-)zero or non-finite vector.
    pub fn normalized(self) -> Option<Vec3> {
        let n = self.norm();
        if n > 1e-12 && n.is_finite() {
            Some(self.scale(1.0 / n))
        } else {
            None
        }
    }
    pub fn is_finite(self) -> bool {
        // x·0 is ±0 for finite x and NaN for ±∞ or NaN: one comparison instead of three
        // bit tests (the hub checks every sample).
        self.x * 0.0 + self.y * 0.0 + self.z * 0.0 == 0.0
    }
}

impl Add for Vec3 {
    type Output = Vec3;
    fn add(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x + o.x, self.y + o.y, self.z + o.z)
    }
}
impl AddAssign for Vec3 {
    fn add_assign(&mut self, o: Vec3) {
        *self = *self + o;
    }
}
impl Sub for Vec3 {
    type Output = Vec3;
    fn sub(self, o: Vec3) -> Vec3 {
        Vec3::new(self.x - o.x, self.y - o.y, self.z - o.z)
    }
}
impl Neg for Vec3 {
    type Output = Vec3;
    fn neg(self) -> Vec3 {
        Vec3::new(-self.x, -self.y, -self.z)
    }
}

/// A plain quaternion (w, x, y, z), Hamilton convention.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Quat {
    pub w: f32,
    pub x: f32,
    pub y: f32,
    pub z: f32,
}

impl Default for Quat {
    fn default() -> Self {
        Quat::IDENTITY
    }
}

impl Quat {
    pub const IDENTITY: Quat = Quat {
        w: 1.0,
        x: 0.0,
        y: 0.0,
        z: 0.0,
    };
    pub const fn new(w: f32, x: f32, y: f32, z: f32) -> Self {
        Quat { w, x, y, z }
    }
    pub const fn from_array(a: [f32; 4]) -> Self {
        Quat {
            w: a[0],
            x: a[1],
            y: a[2],
            z: a[3],
        }
    }
    pub const fn to_array(self) -> [f32; 4] {
        [self.w, self.x, self.y, self.z]
    }
    pub fn vector(self) -> Vec3 {
        Vec3::new(self.x, self.y, self.z)
    }
    pub fn conj(self) -> Quat {
        Quat::new(self.w, -self.x, -self.y, -self.z)
    }
    pub fn dot(self, o: Quat) -> f32 {
        self.w * o.w + self.x * o.x + self.y * o.y + self.z * o.z
    }
    pub fn norm(self) -> f32 {
        sqrt(self.dot(self))
    }
    /// Back to unit norm for a quaternion already within 10⁻³ of it (a product of unit ones):
    /// one Newton step for 1/|q|, no square root or division; the norm's error left is 1.5
    /// times the drift squared (2·10⁻⁶ from a drift of 10⁻³, nothing from a product's 10⁻⁷).
    pub fn renormalized(self) -> Quat {
        let k = 1.5 - 0.5 * self.dot(self);
        Quat::new(self.w * k, self.x * k, self.y * k, self.z * k)
    }
    /// Unit quaternion with non-negative w; identity if the input is degenerate.
    pub fn normalized(self) -> Quat {
        let n = self.norm();
        if !(n > 1e-12 && n.is_finite()) {
            return Quat::IDENTITY;
        }
        let s = if self.w < 0.0 { -1.0 / n } else { 1.0 / n };
        Quat::new(self.w * s, self.x * s, self.y * s, self.z * s)
    }
    pub fn is_finite(self) -> bool {
        // As `Vec3::is_finite`.
        self.w * 0.0 + self.x * 0.0 + self.y * 0.0 + self.z * 0.0 == 0.0
    }
    /// Rotation by `angle` radians about the unit `axis`.
    pub fn from_axis_angle(axis: Vec3, angle: f32) -> Quat {
        let h = 0.5 * angle;
        let (s, c) = sin_cos(h);
        Quat::new(c, axis.x * s, axis.y * s, axis.z * s)
    }
    /// Rotation by the rotation vector `v` (axis × angle, rad).
    pub fn from_rotation_vector(v: Vec3) -> Quat {
        let h = v.scale(0.5);
        let h2 = h.norm_squared();
        if h2 < 0.01 {
            // Half angle below 0.1 rad (every gyro sample at 1 kHz, up to 11 000 °/s): the
            // series of cos h and sin h / h in h², no square root, division or reduction; the
            // first omitted terms are below 3·10⁻¹⁰.
            let c = 1.0 + h2 * (-0.5 + h2 * (1.0 / 24.0 - h2 * (1.0 / 720.0)));
            let sinc = 1.0 + h2 * (-1.0 / 6.0 + h2 * (1.0 / 120.0 - h2 * (1.0 / 5040.0)));
            return Quat::new(c, h.x * sinc, h.y * sinc, h.z * sinc);
        }
        let angle = 2.0 * sqrt(h2);
        Quat::from_axis_angle(v.scale(1.0 / angle), angle)
    }
    /// The rotation vector (axis × angle, rad) of this rotation, angle in [0, π].
    pub fn to_rotation_vector(self) -> Vec3 {
        let q = self.normalized();
        let s = q.vector().norm();
        if s < 1e-7 {
            return q.vector().scale(2.0);
        }
        let angle = 2.0 * libm::atan2f(s, q.w);
        q.vector().scale(angle / s)
    }
    /// Rotation angle in radians, in [0, π].
    pub fn angle(self) -> f32 {
        let q = self.normalized();
        2.0 * libm::atan2f(q.vector().norm(), libm::fabsf(q.w))
    }
    /// Rotation matrix, rows first: `m[r][c]`.
    pub fn matrix(self) -> [[f32; 3]; 3] {
        let (w, x, y, z) = (self.w, self.x, self.y, self.z);
        [
            [
                1.0 - 2.0 * (y * y + z * z),
                2.0 * (x * y - w * z),
                2.0 * (x * z + w * y),
            ],
            [
                2.0 * (x * y + w * z),
                1.0 - 2.0 * (x * x + z * z),
                2.0 * (y * z - w * x),
            ],
            [
                2.0 * (x * z - w * y),
                2.0 * (y * z + w * x),
                1.0 - 2.0 * (x * x + y * y),
            ],
        ]
    }
    pub fn rotate(self, v: Vec3) -> Vec3 {
        // v' = v + 2w(u × v) + 2u × (u × v), u the vector part.
        let u = self.vector();
        let t = u.cross(v).scale(2.0);
        v + t.scale(self.w) + u.cross(t)
    }
}

/// A rotation as a matrix (rows): a quaternion applied to a vector costs about twice the
/// matrix's nine products, so for a rotation used several times the matrix is cheaper.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mat3 {
    pub rows: [Vec3; 3],
}

impl Mat3 {
    pub fn from_quat(q: Quat) -> Mat3 {
        Mat3 {
            rows: q.matrix().map(Vec3::from_array),
        }
    }
    /// `M v`: as `q.rotate(v)`.
    pub fn rotate(&self, v: Vec3) -> Vec3 {
        let [r0, r1, r2] = self.rows;
        Vec3::new(r0.dot(v), r1.dot(v), r2.dot(v))
    }
    /// `Mᵀ v`: as `q.conj().rotate(v)`.
    pub fn rotate_back(&self, v: Vec3) -> Vec3 {
        let [r0, r1, r2] = self.rows;
        r0.scale(v.x) + r1.scale(v.y) + r2.scale(v.z)
    }
}

impl Mul for Quat {
    type Output = Quat;
    fn mul(self, o: Quat) -> Quat {
        Quat::new(
            self.w * o.w - self.x * o.x - self.y * o.y - self.z * o.z,
            self.w * o.x + self.x * o.w + self.y * o.z - self.z * o.y,
            self.w * o.y - self.x * o.z + self.y * o.w + self.z * o.x,
            self.w * o.z + self.x * o.y - self.y * o.x + self.z * o.w,
        )
    }
}

/// A vector expressed in frame `F`.
pub struct Vector<F> {
    pub v: Vec3,
    _frame: PhantomData<F>,
}

impl<F> Clone for Vector<F> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<F> Copy for Vector<F> {}
impl<F> PartialEq for Vector<F> {
    fn eq(&self, o: &Self) -> bool {
        self.v == o.v
    }
}
impl<F> core::fmt::Debug for Vector<F> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "Vector{:?}", self.v.to_array())
    }
}
impl<F> Default for Vector<F> {
    fn default() -> Self {
        Vector::ZERO
    }
}

impl<F> Vector<F> {
    pub const ZERO: Vector<F> = Vector {
        v: Vec3::ZERO,
        _frame: PhantomData,
    };
    pub const fn new(x: f32, y: f32, z: f32) -> Self {
        Vector {
            v: Vec3::new(x, y, z),
            _frame: PhantomData,
        }
    }
    pub const fn from_vec3(v: Vec3) -> Self {
        Vector {
            v,
            _frame: PhantomData,
        }
    }
    pub const fn from_array(a: [f32; 3]) -> Self {
        Vector::from_vec3(Vec3::from_array(a))
    }
    pub const fn to_array(self) -> [f32; 3] {
        self.v.to_array()
    }
    pub fn norm(self) -> f32 {
        self.v.norm()
    }
    pub fn scale(self, s: f32) -> Self {
        Vector::from_vec3(self.v.scale(s))
    }
}

impl<F> Add for Vector<F> {
    type Output = Vector<F>;
    fn add(self, o: Self) -> Self {
        Vector::from_vec3(self.v + o.v)
    }
}
impl<F> Sub for Vector<F> {
    type Output = Vector<F>;
    fn sub(self, o: Self) -> Self {
        Vector::from_vec3(self.v - o.v)
    }
}

/// `q_AB`: rotates vectors from frame `B` into frame `A`.
pub struct Rotation<A, B> {
    pub q: Quat,
    _frames: PhantomData<(A, B)>,
}

impl<A, B> Clone for Rotation<A, B> {
    fn clone(&self) -> Self {
        *self
    }
}
impl<A, B> Copy for Rotation<A, B> {}
impl<A, B> PartialEq for Rotation<A, B> {
    fn eq(&self, o: &Self) -> bool {
        self.q == o.q
    }
}
impl<A, B> core::fmt::Debug for Rotation<A, B> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        write!(f, "Rotation{:?}", self.q.to_array())
    }
}
impl<A, B> Default for Rotation<A, B> {
    fn default() -> Self {
        Rotation::IDENTITY
    }
}

impl<A, B> Rotation<A, B> {
    pub const IDENTITY: Rotation<A, B> = Rotation {
        q: Quat::IDENTITY,
        _frames: PhantomData,
    };
    /// Wraps a quaternion, normalised.
    pub fn from_quat(q: Quat) -> Self {
        Rotation {
            q: q.normalized(),
            _frames: PhantomData,
        }
    }
    /// Wraps a quaternion as it is (the caller keeps it unit).
    pub const fn from_quat_unchecked(q: Quat) -> Self {
        Rotation {
            q,
            _frames: PhantomData,
        }
    }
    /// The same quaternion between other frames, for where two frames coincide by definition
    /// (in N-pose calibration each segment frame is the world frame).
    pub const fn reframe<C, D>(self) -> Rotation<C, D> {
        Rotation {
            q: self.q,
            _frames: PhantomData,
        }
    }
    pub fn inverse(self) -> Rotation<B, A> {
        Rotation {
            q: self.q.conj(),
            _frames: PhantomData,
        }
    }
    pub fn rotate(self, v: Vector<B>) -> Vector<A> {
        Vector::from_vec3(self.q.rotate(v.v))
    }
    /// Angle in radians between two rotations of the same frames.
    pub fn angle_to(self, o: Rotation<A, B>) -> f32 {
        (self.q * o.q.conj()).angle()
    }
}

impl<A, B, C> Mul<Rotation<B, C>> for Rotation<A, B> {
    type Output = Rotation<A, C>;
    fn mul(self, o: Rotation<B, C>) -> Rotation<A, C> {
        Rotation {
            q: self.q * o.q,
            _frames: PhantomData,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_agrees_with_libm_to_two_ulp() {
        // Every 1/1000 rad over the fast range, and the quadrant boundaries' neighbours.
        let ulp = |v: f32| f32::EPSILON * libm::fabsf(v).max(f32::MIN_POSITIVE);
        let mut worst = 0.0f32;
        let mut x = -64.0f32;
        while x <= 64.0 {
            let (s, c) = sin_cos(x);
            for (got, want) in [(s, libm::sin(x as f64)), (c, libm::cos(x as f64))] {
                let err = libm::fabs(got as f64 - want) as f32;
                // Relative near ±1, absolute (one ulp of 1) near the zeros.
                worst = worst.max(err / ulp(want as f32).max(f32::EPSILON * 0.5));
            }
            x += 1e-3;
        }
        assert!(worst <= 2.0, "worst error {worst} ulp");
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(1e3);
        assert_eq!((s, c), (libm::sinf(1e3), libm::cosf(1e3)));
        assert!(sin_cos(f32::NAN).0.is_nan());
    }

    #[test]
    fn sqrt_is_correctly_rounded() {
        for x in [0.0f32, 1e-30, 0.5, 2.0, 3.0, 1e10, f32::MAX] {
            assert_eq!(sqrt(x), libm::sqrtf(x));
            let r = sqrt(x) as f64;
            assert!(libm::fabs(r * r - x as f64) <= (x as f64) * f32::EPSILON as f64);
        }
        assert!(sqrt(-1.0).is_nan());
    }

    #[test]
    fn rotation_vector_round_trip() {
        let v = Vec3::new(0.3, -1.2, 0.7);
        let q = Quat::from_rotation_vector(v);
        let back = q.to_rotation_vector();
        assert!((back - v).norm() < 1e-5, "{back:?}");
    }

    #[test]
    fn rotation_vector_series_and_closed_form_agree() {
        // Either side of the switch to the series, and tiny angles.
        for angle in [1e-9f32, 1e-4, 0.05, 0.199, 0.2, 0.201, 1.0, 3.0] {
            let axis = Vec3::new(0.48, -0.6, 0.64);
            let q = Quat::from_rotation_vector(axis.scale(angle));
            let (s, c) = (libm::sin(0.5 * angle as f64), libm::cos(0.5 * angle as f64));
            let want = [c, 0.48 * s, -0.6 * s, 0.64 * s];
            for (got, want) in q.to_array().into_iter().zip(want) {
                assert!(libm::fabs(got as f64 - want) < 2e-7, "{angle}: {q:?}");
            }
        }
    }

    #[test]
    fn renormalising_takes_a_small_drift_off_exactly() {
        let q = Quat::from_rotation_vector(Vec3::new(0.4, -0.6, 0.9));
        for drift in [-1e-3f32, -1e-5, -1e-7, 0.0, 1e-7, 1e-5, 1e-3] {
            let k = 1.0 + drift;
            let p = Quat::new(q.w * k, q.x * k, q.y * k, q.z * k);
            let r = p.renormalized();
            // A quadratic step: the norm's error goes as the drift squared.
            let left = (r.norm() - 1.0).abs();
            assert!(left < 3e-7 + 1.6 * drift * drift, "drift {drift}: {left}");
            assert!((r.normalized() * q.conj()).angle() < 1e-6, "drift {drift}");
        }
    }

    #[test]
    fn the_matrix_rotates_as_the_quaternion_both_ways() {
        for k in 0..50 {
            let a = k as f32 * 0.37;
            let q = Quat::from_axis_angle(
                Vec3::new(libm::sinf(a), 0.3, libm::cosf(2.0 * a))
                    .normalized()
                    .unwrap_or(Vec3::new(0.0, 0.0, 1.0)),
                a,
            );
            let m = Mat3::from_quat(q);
            let v = Vec3::new(1.5, -0.25, 2.0 - a);
            assert!((m.rotate(v) - q.rotate(v)).norm() < 1e-5, "{k}");
            assert!((m.rotate_back(v) - q.conj().rotate(v)).norm() < 1e-5, "{k}");
        }
    }

    #[test]
    fn rotate_matches_sandwich_product() {
        let q = Quat::from_axis_angle(Vec3::new(0.0, 0.0, 1.0), core::f32::consts::FRAC_PI_2);
        let r = q.rotate(Vec3::new(1.0, 0.0, 0.0));
        assert!((r - Vec3::new(0.0, 1.0, 0.0)).norm() < 1e-6);
        let p = q * Quat::new(0.0, 1.0, 0.0, 0.0) * q.conj();
        assert!((p.vector() - r).norm() < 1e-6);
    }

    #[test]
    fn angle_of_composed_rotations() {
        let a = Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), 0.25);
        let b = Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), 0.5);
        assert!(((a * b).angle() - 0.75).abs() < 1e-6);
    }
}
