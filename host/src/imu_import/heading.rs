//! The heading between sensors that have none in common: each sensor fused without a
//! magnetometer (6D) keeps a heading of its own, and a standing pose cannot relate them (every
//! heading fits it). The gait can: the body moves as one, so each sensor's horizontal
//! acceleration, low-passed to the body's own rhythm, points the way the heading sensor's does.
//! The rotation about up that best carries one onto the other (a least-squares fit in the
//! horizontal plane, closed form: `ψ = atan2(Σ a × b, Σ a · b)`) is the sensor's heading
//! relative to the heading sensor. That holds well for the trunk, which moves with the pelvis,
//! and roughly for the thighs; a shank's and a foot's own swing dominate their acceleration.
//!
//! For the legs the joints say more: a thigh, shank or foot turns mostly about its flexion
//! axis, which stands lateral — along the world's right — in the calibration pose. That fixes
//! the sensor's heading up to a half turn ([`flexion_heading`]); the half turn is the one under
//! which the segment swings with its parent (their lateral rates' strongest correlation
//! within ±[`super::functional::COUPLING_LAG_S`] positive), the thigh's parent being the
//! acceleration fit's choice.

use nalgebra::{UnitQuaternion, Vector3};

/// The moving average that keeps the body's rhythm (steps at about 2 Hz) and takes out a
/// segment's own swing and impacts, s.
pub const SMOOTHING_S: f64 = 0.25;

type V = Vector3<f64>;

/// The horizontal part of each sample's free acceleration in the sensor's global frame:
/// `R·f − g·up` with `up` removed, moving-averaged over `window` samples.
fn horizontal(orientation: &[UnitQuaternion<f64>], acc: &[V], up: &V, window: usize) -> Vec<V> {
    let g = stride_core::imu::STANDARD_GRAVITY_F64;
    let raw: Vec<V> = orientation
        .iter()
        .zip(acc)
        .map(|(q, f)| {
            let a = q * f - up * g;
            a - up * a.dot(up)
        })
        .collect();
    let w = window.max(1);
    let mut out = Vec::with_capacity(raw.len());
    let mut sum = V::zeros();
    for k in 0..raw.len() {
        sum += raw[k];
        if k >= w {
            sum -= raw[k - w];
        }
        out.push(sum / (k + 1).min(w) as f64);
    }
    out
}

/// The rotation about `up` (radians, right-handed) that carries sensor `a`'s global frame onto
/// sensor `b`'s, from their orientations and specific forces over `samples`, with the
/// correlation of the fit (the share of the two accelerations' product the rotation explains,
/// 0–1). `None` where either has no horizontal acceleration there.
pub fn relative_heading(
    a: (&[UnitQuaternion<f64>], &[V]),
    b: (&[UnitQuaternion<f64>], &[V]),
    up: [f64; 3],
    samples: std::ops::Range<usize>,
    rate_hz: f64,
) -> Option<(f64, f64)> {
    let up = V::from(up).normalize();
    let window = (SMOOTHING_S * rate_hz).round() as usize;
    let ha = horizontal(a.0, a.1, &up, window);
    let hb = horizontal(b.0, b.1, &up, window);
    let (mut cross, mut dot, mut norms) = (0.0, 0.0, 0.0);
    for k in samples.filter(|&k| k < ha.len() && k < hb.len()) {
        cross += ha[k].cross(&hb[k]).dot(&up);
        dot += ha[k].dot(&hb[k]);
        norms += ha[k].norm() * hb[k].norm();
    }
    (norms > 0.0).then(|| (cross.atan2(dot), (cross * cross + dot * dot).sqrt() / norms))
}

/// The headings (radians about `up`) that turn a sensor's flexion axis `axis` (sensor frame),
/// at its calibration orientation `cal` (sensor → its global frame), onto `lateral` (the
/// world's right in the heading sensor's global frame): two, a half turn apart. `None` when
/// the axis stands within 10° of vertical there.
pub fn flexion_heading(
    axis: [f64; 3],
    cal: &UnitQuaternion<f64>,
    lateral: V,
    up: [f64; 3],
) -> Option<[f64; 2]> {
    let up = V::from(up).normalize();
    let a = cal * V::from(axis);
    let a = a - up * a.dot(&up);
    let l = lateral - up * lateral.dot(&up);
    if a.norm() < 10f64.to_radians().sin() || l.norm() < 1e-6 {
        return None;
    }
    let psi = a.cross(&l).dot(&up).atan2(a.dot(&l));
    Some([psi, psi + std::f64::consts::PI])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_sensor_with_a_heading_of_its_own_is_turned_onto_the_other() {
        // Both feel the same horizontal acceleration (a walk's fore-aft and side sway); b's
        // global frame is a's turned by 1.1 rad about up (z), and b sits tilted on its segment.
        let up = V::z();
        let n = 1000;
        let rate = 100.0;
        let psi = 1.1;
        let turn = UnitQuaternion::from_axis_angle(&V::z_axis(), psi);
        let tilt = UnitQuaternion::from_euler_angles(0.3, -0.2, 0.7);
        let mut qa = Vec::new();
        let mut fa = Vec::new();
        let mut qb = Vec::new();
        let mut fb = Vec::new();
        for k in 0..n {
            let t = k as f64 / rate;
            let world = V::new(
                1.5 * (2.0 * std::f64::consts::PI * 1.8 * t).sin(),
                0.6 * (std::f64::consts::PI * 1.8 * t).sin(),
                0.0,
            );
            let specific = world + up * stride_core::imu::STANDARD_GRAVITY_F64;
            qa.push(UnitQuaternion::identity());
            fa.push(specific);
            // b's orientation in its own global frame (turned by −ψ from a's), tilted.
            let q = turn.inverse() * tilt;
            qb.push(q);
            fb.push(q.inverse() * (turn.inverse() * specific));
        }
        let (got, fit) =
            relative_heading((&qb, &fb), (&qa, &fa), [0.0, 0.0, 1.0], 0..n, rate).expect("fits");
        assert!((got - psi).abs() < 1e-6, "{got}");
        assert!(fit > 0.999, "{fit}");
        // No horizontal motion: no heading.
        let still = vec![up * stride_core::imu::STANDARD_GRAVITY_F64; n];
        assert_eq!(
            relative_heading((&qa, &still), (&qa, &still), [0.0, 0.0, 1.0], 0..n, rate),
            None
        );
    }
}
