//! Sensor-to-segment calibration from the motion itself, for a leg's thigh and shank sensors
//! whose placement is not known (a sensor strapped over a muscle, at an angle nobody
//! measured): each sensor's flexion axis, the sign that makes the two axes agree, and each
//! segment's sagittal inclination and the knee's flexion from them.
//!
//! - **Flexion axis.** In walking the thigh and shank turn mostly about the knee's flexion
//!   axis, which is horizontal: the principal axis of the sensor's angular rates, made
//!   perpendicular to the sensor's mean up direction (the segment's mean long axis). Tried
//!   against Seel et al.'s gyroscope joint-axis fit (Sensors 14(4):6891, 2014), which needs
//!   richer motion than a few strides give: on kineticstoolkit's two-second walk its thigh axes
//!   came out 35–60° off horizontal and the knee's ρ was lower on every pair.
//! - **Sign.** One sensor cannot tell its axis' left from its right (the physics is mirror
//!   symmetric); a leg can. The shank swings as the thigh does, a fraction of a cycle later:
//!   their sagittal rates, cross-correlated over lags within ±[`COUPLING_LAG_S`], peak
//!   positive — the shank's axis is turned round where the strongest peak is negative. (On
//!   kineticstoolkit's walk this told all eight thigh–shank pairs right with a margin of 0.2–0.4
//!   in ρ; the inclinations' zero-lag correlation, tried first, failed on two.) The knee then
//!   flexes one way only: its flexion curve has the long tail of the swing peak (positive
//!   skew); both axes are turned round where it does not.
//! - **Zero.** With a standing period at the start (every sensor still for
//!   [`STANDING_MIN_S`]) each inclination is zero there, the segment's long axis along gravity
//!   (an N-pose or quiet stance). Without one, the sensor's angle on the segment in the sagittal
//!   plane cannot be observed from walking: the inclinations and the knee are given about their
//!   means over the recording, and the notes say so.

use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use stride_lab::formats::imu::ImuSeries;

/// A standing period: this long with every rate below [`STILL_RAD_S`], s.
pub const STANDING_MIN_S: f64 = 1.0;
/// The rate below which a sensor is still, rad/s (the hub's rest detection's threshold order).
pub const STILL_RAD_S: f64 = 0.2;
/// The lags over which the thigh's and shank's sagittal rates are cross-correlated for their
/// relative sign, s (about a quarter of a gait cycle).
pub const COUPLING_LAG_S: f64 = 0.25;

/// One sensor's calibration in the sagittal plane.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SagittalAxis {
    /// The flexion axis in the sensor frame (unit), signed so the inclination is positive
    /// when the segment's proximal end tilts forward.
    pub axis: [f64; 3],
    /// The direction in the sensor frame that is up at zero inclination.
    pub zero_up: [f64; 3],
}

/// A leg calibrated from its thigh and shank sensors.
#[derive(Clone, Debug)]
pub struct Leg {
    /// The sensors' names.
    pub thigh_sensor: String,
    pub shank_sensor: String,
    pub thigh: SagittalAxis,
    pub shank: SagittalAxis,
    /// The frames' times (both sensors' series share them), s.
    pub time_s: Vec<f64>,
    /// Sagittal inclination of each segment (its proximal end forward positive), degrees.
    pub thigh_deg: Vec<f64>,
    pub shank_deg: Vec<f64>,
    /// Knee flexion (shank inclination − thigh inclination), degrees.
    pub knee_deg: Vec<f64>,
    /// Whether the angles are absolute (zero in a standing period) or about their means.
    pub absolute: bool,
    pub notes: Vec<String>,
}

/// What stops the calibration.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FunctionalError {
    #[error("sensor {0}: no orientation (fuse it first)")]
    NoOrientation(String),
    #[error("sensor {0}: no angular rates")]
    NoRates(String),
    #[error("sensors {0} and {1} are not on one clock")]
    Clocks(String, String),
    #[error("sensor {0}: too little rotation to find a flexion axis")]
    Still(String),
}

type V = Vector3<f64>;

fn v(a: [f64; 3]) -> V {
    V::new(a[0], a[1], a[2])
}

/// Up (the earth's z) in the sensor frame at each sample.
fn ups(s: &ImuSeries) -> Result<Vec<V>, FunctionalError> {
    let q = s
        .orientation
        .as_ref()
        .ok_or_else(|| FunctionalError::NoOrientation(s.sensor.clone()))?;
    Ok(q.iter()
        .map(|q| {
            let r =
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]));
            r.inverse() * V::z()
        })
        .collect())
}

/// The samples of a standing period at the start, if every one of `series` is still there.
fn standing(series: &[&ImuSeries]) -> Option<std::ops::Range<usize>> {
    let s0 = series[0];
    let n = s0.time_s.len();
    let still = |k: usize| {
        series.iter().all(|s| {
            s.gyr
                .as_ref()
                .and_then(|g| g.get(k))
                .is_some_and(|w| v(*w).norm() < STILL_RAD_S)
        })
    };
    let end = (0..n).find(|&k| !still(k)).unwrap_or(n);
    (end > 0 && s0.time_s[end - 1] - s0.time_s[0] >= STANDING_MIN_S).then_some(0..end)
}

/// A sensor's flexion axis (unit, sensor frame; its sign arbitrary): the principal axis of its
/// rates, perpendicular to its mean up. The series must carry orientations and rates.
pub fn flexion_axis_of(s: &ImuSeries) -> Result<[f64; 3], FunctionalError> {
    let j = flexion_axis(s, &ups(s)?)?;
    Ok([j.x, j.y, j.z])
}

/// The sensor's rate about `axis` at each sample, rad/s.
pub fn sagittal_rate(s: &ImuSeries, axis: [f64; 3]) -> Vec<f64> {
    s.gyr
        .iter()
        .flatten()
        .map(|w| v(*w).dot(&v(axis)))
        .collect()
}

/// The extreme of the cross-correlation of `a` and `b` over shifts within `max_shift`
/// samples (the one of larger magnitude, with its sign): how two segments of a leg swing
/// together.
pub fn coupling(a: &[f64], b: &[f64], max_shift: usize) -> f64 {
    let n = a.len().min(b.len());
    let mut extreme = 0.0f64;
    for shift in 0..=2 * max_shift {
        let d = shift as isize - max_shift as isize;
        let (ra, rb) = if d >= 0 {
            (0..n - d as usize, d as usize..n)
        } else {
            ((-d) as usize..n, 0..n - (-d) as usize)
        };
        if ra.len() < n / 2 {
            continue;
        }
        let rho = pearson(&a[ra], &b[rb]);
        if rho.is_finite() && rho.abs() > extreme.abs() {
            extreme = rho;
        }
    }
    extreme
}

/// The flexion axis: the principal axis of the rates, perpendicular to the mean up.
fn flexion_axis(s: &ImuSeries, up: &[V]) -> Result<V, FunctionalError> {
    let g = s
        .gyr
        .as_ref()
        .ok_or_else(|| FunctionalError::NoRates(s.sensor.clone()))?;
    let scatter: Matrix3<f64> = g.iter().map(|w| v(*w) * v(*w).transpose()).sum();
    let eig = scatter.symmetric_eigen();
    let (i, _) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .ok_or_else(|| FunctionalError::Still(s.sensor.clone()))?;
    let mean_up = up.iter().sum::<V>().normalize();
    let j: V = eig.eigenvectors.column(i).into_owned();
    let j = j - mean_up * j.dot(&mean_up);
    let turns = j.norm() > 1e-6 && eig.eigenvalues[i] > 1e-9;
    if !turns {
        return Err(FunctionalError::Still(s.sensor.clone()));
    }
    Ok(j.normalize())
}

/// The inclination of `up` about `axis` from `zero`, degrees.
fn inclination(up: &[V], axis: &V, zero: &V) -> Vec<f64> {
    let r = (zero - axis * zero.dot(axis)).normalize();
    up.iter()
        .map(|u| {
            let p = u - axis * u.dot(axis);
            r.cross(&p).dot(axis).atan2(r.dot(&p)).to_degrees()
        })
        .collect()
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    stride_lab::metrics::pearson(a, b)
}

/// Bowley's quartile skewness on the 10th and 90th percentiles: positive when the upper tail
/// is the longer, and (unlike the third moment) not swayed by a few wild samples.
fn skewness(x: &[f64]) -> f64 {
    let mut s: Vec<f64> = x.iter().copied().filter(|v| v.is_finite()).collect();
    if s.len() < 3 {
        return 0.0;
    }
    s.sort_by(f64::total_cmp);
    let q = |p: f64| s[((s.len() - 1) as f64 * p).round() as usize];
    let (lo, mid, hi) = (q(0.1), q(0.5), q(0.9));
    if hi > lo {
        (hi + lo - 2.0 * mid) / (hi - lo)
    } else {
        0.0
    }
}

/// Calibrates a leg from its thigh and shank sensors' fused series (one clock: the replay's
/// frames, [`super::replay::fuse`]).
pub fn calibrate_leg(thigh: &ImuSeries, shank: &ImuSeries) -> Result<Leg, FunctionalError> {
    if thigh.time_s != shank.time_s {
        return Err(FunctionalError::Clocks(
            thigh.sensor.clone(),
            shank.sensor.clone(),
        ));
    }
    let (up_t, up_s) = (ups(thigh)?, ups(shank)?);
    let (mut j_t, mut j_s) = (flexion_axis(thigh, &up_t)?, flexion_axis(shank, &up_s)?);
    let mut notes = Vec::new();
    let stand = standing(&[thigh, shank]);
    let zero = |up: &[V]| -> V {
        let span = stand.clone().unwrap_or(0..up.len());
        up[span].iter().sum::<V>().normalize()
    };
    let (z_t, z_s) = (zero(&up_t), zero(&up_s));
    let angles = |up: &[V], j: &V, z: &V| {
        let a = inclination(up, j, z);
        match &stand {
            Some(_) => a,
            None => {
                let m = mean(&a);
                a.iter().map(|x| x - m).collect()
            }
        }
    };
    let mut th_t = angles(&up_t, &j_t, &z_t);
    let mut th_s = angles(&up_s, &j_s, &z_s);
    let dt = (thigh.time_s[thigh.time_s.len() - 1] - thigh.time_s[0])
        / (thigh.time_s.len().max(2) - 1) as f64;
    let max_shift = ((COUPLING_LAG_S / dt).round() as usize).min(thigh.time_s.len() / 4);
    let rho = coupling(
        &sagittal_rate(thigh, [j_t.x, j_t.y, j_t.z]),
        &sagittal_rate(shank, [j_s.x, j_s.y, j_s.z]),
        max_shift,
    );
    if rho < 0.0 {
        j_s = -j_s;
        th_s.iter_mut().for_each(|x| *x = -*x);
    }
    let mut knee: Vec<f64> = th_s.iter().zip(&th_t).map(|(s, t)| s - t).collect();
    let skew = skewness(&knee);
    if skew < 0.0 {
        j_t = -j_t;
        j_s = -j_s;
        for x in th_t
            .iter_mut()
            .chain(th_s.iter_mut())
            .chain(knee.iter_mut())
        {
            *x = -*x;
        }
    }
    notes.push(format!(
        "{} / {}: flexion axes from the rates (perpendicular to the mean up), signed so the segments swing together (their sagittal rates' strongest correlation within ±{COUPLING_LAG_S} s, ρ {:.2}) and the knee's curve has its swing tail up (skewness {:.2})",
        thigh.sensor,
        shank.sensor,
        rho.abs(),
        skew.abs()
    ));
    match &stand {
        Some(r) => notes.push(format!(
            "zero inclination: the standing period of the first {:.2} s",
            thigh.time_s[r.end - 1] - thigh.time_s[0]
        )),
        None => notes.push(
            "no standing period at the start: the sensors' angles on their segments cannot be seen from walking, so inclinations and knee flexion are about their means over the recording".into(),
        ),
    }
    let arr = |x: V| [x.x, x.y, x.z];
    Ok(Leg {
        thigh_sensor: thigh.sensor.clone(),
        shank_sensor: shank.sensor.clone(),
        thigh: SagittalAxis {
            axis: arr(j_t),
            zero_up: arr(z_t),
        },
        shank: SagittalAxis {
            axis: arr(j_s),
            zero_up: arr(z_s),
        },
        time_s: thigh.time_s.clone(),
        thigh_deg: th_t,
        shank_deg: th_s,
        knee_deg: knee,
        absolute: stand.is_some(),
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// A leg walking in the sagittal plane (world x forward, z up, y left): thigh and shank
    /// inclinations (proximal end forward positive) as gait-like curves, sensors mounted at
    /// arbitrary angles, optionally after a standing second.
    fn walk(
        stand_s: f64,
        mount_t: UnitQuaternion<f64>,
        mount_s: UnitQuaternion<f64>,
    ) -> (ImuSeries, ImuSeries, Vec<f64>) {
        let rate = 100.0;
        let n = ((stand_s + 4.0) * rate) as usize;
        let time: Vec<f64> = (0..n).map(|k| k as f64 / rate).collect();
        let phase = |t: f64| 2.0 * std::f64::consts::PI * (t - stand_s).max(0.0) / 1.1;
        // Thigh: ±20° sinusoid; shank: lags it, plus a sharp swing peak (positive knee skew).
        let thigh = |t: f64| {
            if t < stand_s {
                0.0
            } else {
                -20.0 * phase(t).sin()
            }
        };
        let knee = |t: f64| {
            if t < stand_s {
                0.0
            } else {
                let p = phase(t).rem_euclid(2.0 * std::f64::consts::PI);
                5.0 + 55.0 * (-((p - 4.2) / 0.6).powi(2)).exp()
                    + 12.0 * (-((p - 1.0) / 0.5).powi(2)).exp()
            }
        };
        let make = |name: &str, incl: &dyn Fn(f64) -> f64, mount: UnitQuaternion<f64>| {
            let mut s = ImuSeries::new(Path::new("t"), name.into());
            s.rate_hz = rate;
            s.time_s = time.clone();
            // Proximal end forward = rotation about −y (left) by the inclination... about +y
            // takes up (z) toward forward (x): a forward tilt of the long axis is +y.
            let seg = |t: f64| UnitQuaternion::from_axis_angle(&V::y_axis(), incl(t).to_radians());
            let q: Vec<UnitQuaternion<f64>> = time.iter().map(|&t| seg(t) * mount).collect();
            s.orientation = Some(q.iter().map(|q| [q.w, q.i, q.j, q.k]).collect());
            s.gyr = Some(
                (0..n)
                    .map(|k| {
                        let (a, b) = (q[k.saturating_sub(1)], q[(k + 1).min(n - 1)]);
                        let d = a.inverse() * b;
                        let w = d.scaled_axis()
                            / (time[(k + 1).min(n - 1)] - time[k.saturating_sub(1)]);
                        [w.x, w.y, w.z]
                    })
                    .collect(),
            );
            s
        };
        let shank_incl = move |t: f64| thigh(t) + knee(t);
        let truth: Vec<f64> = time.iter().map(|&t| knee(t)).collect();
        (
            make("thigh", &thigh, mount_t),
            make("shank", &shank_incl, mount_s),
            truth,
        )
    }

    #[test]
    fn the_knee_is_found_whatever_way_the_sensors_are_strapped_on() {
        let mounts = [
            (UnitQuaternion::identity(), UnitQuaternion::identity()),
            (
                UnitQuaternion::from_euler_angles(0.3, -1.2, 2.0),
                UnitQuaternion::from_euler_angles(3.0, 0.4, -0.7),
            ),
            (
                UnitQuaternion::from_euler_angles(-2.5, 0.2, 0.9),
                UnitQuaternion::from_euler_angles(0.1, 1.4, 3.1),
            ),
        ];
        for (i, (mt, ms)) in mounts.into_iter().enumerate() {
            // Walking only: the knee about its mean.
            let (t, s, truth) = walk(0.0, mt, ms);
            let leg = calibrate_leg(&t, &s).expect("calibrates");
            assert!(!leg.absolute);
            let m = mean(&truth);
            let err = leg
                .knee_deg
                .iter()
                .zip(&truth)
                .map(|(a, b)| (a - (b - m)).abs())
                .fold(0.0, f64::max);
            assert!(err < 0.5, "mount {i}: knee off by {err}°");
            // After a standing second: absolute, the segments' inclinations too.
            let (t, s, truth) = walk(1.5, mt, ms);
            let leg = calibrate_leg(&t, &s).expect("calibrates");
            assert!(leg.absolute, "mount {i}: {:?}", leg.notes);
            let err = leg
                .knee_deg
                .iter()
                .zip(&truth)
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max);
            assert!(
                err < 0.5,
                "mount {i}: standing calibration, knee off by {err}°"
            );
            let thigh_peak = leg.thigh_deg.iter().fold(f64::MIN, |a, b| a.max(*b));
            assert!(
                (thigh_peak - 20.0).abs() < 0.5,
                "mount {i}: thigh peak {thigh_peak}"
            );
        }
    }

    #[test]
    fn what_the_calibration_needs_is_said() {
        let (t, mut s, _) = walk(0.0, UnitQuaternion::identity(), UnitQuaternion::identity());
        s.time_s[3] += 1e-3;
        assert!(matches!(
            calibrate_leg(&t, &s),
            Err(FunctionalError::Clocks(..))
        ));
        let (t, mut s, _) = walk(0.0, UnitQuaternion::identity(), UnitQuaternion::identity());
        s.orientation = None;
        let e = calibrate_leg(&t, &s).unwrap_err().to_string();
        assert!(e.contains("shank") && e.contains("no orientation"), "{e}");
        let (mut t, s, _) = walk(0.0, UnitQuaternion::identity(), UnitQuaternion::identity());
        t.gyr = Some(vec![[0.0; 3]; t.time_s.len()]);
        assert!(matches!(
            calibrate_leg(&t, &s),
            Err(FunctionalError::Still(_))
        ));
    }
}
