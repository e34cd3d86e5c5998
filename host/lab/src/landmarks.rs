//! Anatomical landmarks and segment frames from markers, as stride defines its segments (ISB:
//! X anterior, Y proximal, Z right): the pelvis from the ASIS and sacrum with the hip joint
//! centres by Bell et al.'s regression (*J. Biomech.* 23(6):617–621, 1990: 19 % posterior,
//! 30 % inferior, 36 % lateral of the ASIS breadth), the lumbosacral point and the trunk from
//! the acromia, technical frames of marker clusters, and functional joint centres by SCoRE
//! (Ehrig et al., *J. Biomech.* 39(15):2798–2809, 2006). The simulator's marker-driven motion
//! and the host's model registration use these same definitions.

use nalgebra::{DMatrix, DVector, Matrix3, Rotation3, UnitQuaternion, Vector3};
use stride_core::body::Dimensions;

/// A point or direction in metres, f64.
pub type V3 = Vector3<f64>;
/// A rotation, f64.
pub type Q = UnitQuaternion<f64>;

/// `v` normalised; the X axis where `v` has no direction.
pub fn unit(v: V3) -> V3 {
    v.try_normalize(1e-12).unwrap_or(V3::x())
}

/// A right-handed rotation from a primary axis `y` (kept exactly) and an approximate `z`.
pub fn frame_yz(y: V3, z: V3) -> Q {
    let y = unit(y);
    let x = unit(y.cross(&z));
    let z = x.cross(&y);
    Q::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        x, y, z,
    ])))
}

/// stride's pelvis segment from the right and left ASIS and the sacrum (all world): X from the
/// sacrum to the mid-ASIS in the plane normal to Z, Z from left to right ASIS; and the right and
/// left hip joint centres, regressed from the ASIS width.
/// The segment's origin is the hips' midpoint.
pub fn pelvis_frame(r_asis: V3, l_asis: V3, sacrum: V3) -> (Q, [V3; 2]) {
    let z = unit(r_asis - l_asis);
    let mid = (r_asis + l_asis) * 0.5;
    let r = frame_xz(mid - sacrum - z * (mid - sacrum).dot(&z), z);
    let w = (r_asis - l_asis).norm();
    let hip = |side: f64| mid + r * V3::new(-0.19 * w, -0.30 * w, side * 0.36 * w);
    (r, [hip(1.0), hip(-1.0)])
}

/// The lumbosacral point (the trunk segment's origin): the pelvis height above the hips' midpoint
/// along the pelvis' Y axis.
pub fn lumbar_point(pelvis: Q, pelvis_origin: V3, dims: &Dimensions) -> V3 {
    pelvis_origin + pelvis * V3::new(0.0, dims.pelvis_height as f64, 0.0)
}

/// stride's trunk segment: Y from the lumbosacral point to the mid-acromion, Z towards the right
/// acromion.
pub fn trunk_frame(lumbar: V3, r_acromion: V3, l_acromion: V3) -> Q {
    frame_yz(
        (r_acromion + l_acromion) * 0.5 - lumbar,
        r_acromion - l_acromion,
    )
}

/// A right-handed rotation from a primary axis `x` (kept exactly) and an approximate `z`.
pub fn frame_xz(x: V3, z: V3) -> Q {
    let x = unit(x);
    let y = unit(z.cross(&x));
    let z = x.cross(&y);
    Q::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
        x, y, z,
    ])))
}

/// A technical frame from three markers (origin at the first).
pub fn cluster(p: &[V3]) -> (V3, Q) {
    let x = unit(p[1] - p[0]);
    let z = unit(x.cross(&(p[2] - p[0])));
    let y = z.cross(&x);
    (
        p[0],
        Q::from_rotation_matrix(&Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[
            x, y, z,
        ]))),
    )
}

/// SCoRE: the joint centre as the point fixed in both clusters, least squares over frames. The
/// minimum-norm correction from `prior` resolves a hinge's freedom along its axis.
pub fn score(a: &[(V3, Q)], b: &[(V3, Q)], prior: V3) -> V3 {
    let n = a.len();
    let mut m = DMatrix::<f64>::zeros(3 * n, 6);
    let mut r = DVector::<f64>::zeros(3 * n);
    // Unknowns: the centre in each cluster's frame, as a correction of the prior's.
    let pa0 = a[0].1.inverse() * (prior - a[0].0);
    let pb0 = b[0].1.inverse() * (prior - b[0].0);
    for k in 0..n {
        let ra = a[k].1.to_rotation_matrix();
        let rb = b[k].1.to_rotation_matrix();
        let resid = (b[k].0 + rb * pb0) - (a[k].0 + ra * pa0);
        for i in 0..3 {
            for j in 0..3 {
                m[(3 * k + i, j)] = ra[(i, j)];
                m[(3 * k + i, 3 + j)] = -rb[(i, j)];
            }
            r[3 * k + i] = resid[i];
        }
    }
    let sol = m
        .svd(true, true)
        .solve(&r, 1e-6)
        .unwrap_or_else(|_| DVector::zeros(6));
    let ca = pa0 + V3::new(sol[0], sol[1], sol[2]);
    // The centre in the world at frame 0, as seen by cluster a.
    a[0].0 + a[0].1 * ca
}
