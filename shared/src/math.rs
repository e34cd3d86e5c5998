//! Small 3-vector and quaternion types, with frames in the type.
//!
//! Why not nalgebra here: its `f32` transcendental functions resolve to `std` on the host and to
//! `libm` on the target, and the hub's frames must be byte-identical on both. Every function below
//! calls `libm` explicitly, so host tests check the arithmetic the hub runs.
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
        libm::sqrtf(self.norm_squared())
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
        self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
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
        libm::sqrtf(self.dot(self))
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
        self.w.is_finite() && self.x.is_finite() && self.y.is_finite() && self.z.is_finite()
    }
    /// Rotation by `angle` radians about the unit `axis`.
    pub fn from_axis_angle(axis: Vec3, angle: f32) -> Quat {
        let h = 0.5 * angle;
        let s = libm::sinf(h);
        Quat::new(libm::cosf(h), axis.x * s, axis.y * s, axis.z * s)
    }
    /// Rotation by the rotation vector `v` (axis × angle, rad).
    pub fn from_rotation_vector(v: Vec3) -> Quat {
        let angle = v.norm();
        if angle < 1e-6 {
            // Second-order series keeps tiny increments accurate without dividing by ~0.
            let h = v.scale(0.5);
            return Quat::new(1.0 - 0.5 * h.norm_squared(), h.x, h.y, h.z).normalized();
        }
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
    fn rotation_vector_round_trip() {
        let v = Vec3::new(0.3, -1.2, 0.7);
        let q = Quat::from_rotation_vector(v);
        let back = q.to_rotation_vector();
        assert!((back - v).norm() < 1e-5, "{back:?}");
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
