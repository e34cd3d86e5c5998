//! Joint angles: the IMU-driven fit's model coordinates against the optical IK over the
//! recording, as the seed's joint-angle rows and as each fitted coordinate's offset.

use super::evaluation::Evaluation;
use super::seed::{seed, ANGLES};
use crate::grf::component::Component;
use stride_lab::formats::storage::Table;
use stride_lab::metrics::{agreement, resample};
use stride_msk::model::{Model, MotionType};

impl Evaluation<'_> {
    /// The seed's joint angles ([`ANGLES`]) of the fitted coordinates against the optical IK,
    /// both sides pooled, over their common time at 100 Hz; angles neither side of the model
    /// has as a rotational coordinate in the IK are left out.
    pub(crate) fn angle_components(&self) -> Vec<Component> {
        let (model, imc) = (&self.setup.model, &self.imc.kinematics);
        let ik = &self.reference.kinematics.table;
        let mut components = Vec::new();
        // Joint angles: fitted coordinates against the optical IK.
        let scale = if ik.in_degrees {
            1.0
        } else {
            180.0 / std::f64::consts::PI
        };
        for (name, coord, sign) in ANGLES {
            let mut pairs = Vec::new();
            for suffix in ["_r", "_l"] {
                let label = format!("{coord}{suffix}");
                let (Some(col), Some(ci)) = (ik.column(&label), model.coordinate_index(&label))
                else {
                    continue;
                };
                if model.coordinates[ci].motion != MotionType::Rotational {
                    continue;
                }
                let t0 = ik.time[0].max(imc.motion.times[0]);
                let t1 =
                    ik.time[ik.time.len() - 1].min(imc.motion.times[imc.motion.times.len() - 1]);
                if t1 <= t0 {
                    continue;
                }
                let meas: Vec<f64> = ik
                    .column_values(col)
                    .iter()
                    .map(|v| v * scale * sign)
                    .collect();
                let pred: Vec<f64> = imc
                    .motion
                    .q
                    .iter()
                    .map(|q| q[ci].to_degrees() * sign)
                    .collect();
                let n = ((t1 - t0) * 100.0) as usize + 1;
                pairs.push((
                    resample(&ik.time, &meas, t0, t1, n),
                    resample(&imc.motion.times, &pred, t0, t1, n),
                ));
            }
            if pairs.is_empty() {
                continue;
            }
            components.push(Component {
                name,
                unit: "deg",
                agreement: agreement(&pairs),
                curves: pairs,
                seed: seed(name),
            });
        }
        components
    }

    /// The [`CoordinateOffset`] of every coordinate the fit moves.
    pub(crate) fn coordinate_offsets(&self) -> Vec<CoordinateOffset> {
        let imc = &self.imc.kinematics;
        coordinate_offsets(
            &self.setup.model,
            &imc.fitted,
            &imc.motion.times,
            &imc.motion.q,
            &self.reference.kinematics.table,
        )
    }
}

/// One coordinate of the IMU-driven fit against the optical IK over the recording, degrees.
#[derive(Clone, Debug, PartialEq)]
pub struct CoordinateOffset {
    pub name: String,
    pub mean: f64,
    pub rms: f64,
    pub rho: f64,
}

/// [`CoordinateOffset`] of each of `coords` (model coordinate indices) between the fitted
/// coordinates (`times`, `q`, rad) and the optical IK table (`ik`, degrees or radians as it
/// says), over their common time at 100 Hz; coordinates the table lacks are left out.
pub fn coordinate_offsets(
    model: &Model,
    coords: &[usize],
    times: &[f64],
    q: &[Vec<f64>],
    ik: &Table,
) -> Vec<CoordinateOffset> {
    let mut out = Vec::new();
    if times.len() < 2 || ik.time.len() < 2 {
        return out;
    }
    let t0 = ik.time[0].max(times[0]);
    let t1 = ik.time[ik.time.len() - 1].min(times[times.len() - 1]);
    if t1 <= t0 {
        return out;
    }
    let scale = if ik.in_degrees {
        1.0
    } else {
        180.0 / std::f64::consts::PI
    };
    let n = ((t1 - t0) * 100.0) as usize + 1;
    for &c in coords {
        let name = &model.coordinates[c].name;
        let Some(col) = ik.column(name) else {
            continue;
        };
        let meas: Vec<f64> = ik.column_values(col).iter().map(|v| v * scale).collect();
        let pred: Vec<f64> = q.iter().map(|r| r[c].to_degrees()).collect();
        let m = resample(&ik.time, &meas, t0, t1, n);
        let p = resample(times, &pred, t0, t1, n);
        let d: Vec<f64> = p.iter().zip(&m).map(|(a, b)| a - b).collect();
        let mean = d.iter().sum::<f64>() / n as f64;
        let rms = (d.iter().map(|e| e * e).sum::<f64>() / n as f64).sqrt();
        out.push(CoordinateOffset {
            name: name.clone(),
            mean,
            rms,
            rho: stride_lab::metrics::pearson(&m, &p),
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn coordinate_offsets_give_the_fits_mean_error_rms_and_correlation() {
        let model = stride_msk::builtin::lower_limb(&stride_msk::builtin::Subject::new(1.8, 75.0));
        let hip = model.coordinate_index("hip_flexion_r").expect("hip");
        let knee = model.coordinate_index("knee_angle_r").expect("knee");
        let ankle = model.coordinate_index("ankle_angle_r").expect("ankle");
        // Fitted at 200 Hz over 0–2 s: the hip 3° above the IK's throughout, the knee equal,
        // the ankle's sign reversed.
        let times: Vec<f64> = (0..=400).map(|k| k as f64 * 0.005).collect();
        let wave = |t: f64| 20.0 * (2.0 * std::f64::consts::PI * t).sin();
        let q: Vec<Vec<f64>> = times
            .iter()
            .map(|&t| {
                let mut row = model.default_q();
                row[hip] = (wave(t) + 3.0).to_radians();
                row[knee] = wave(t).to_radians();
                row[ankle] = -wave(t).to_radians();
                row
            })
            .collect();
        // The IK at 60 Hz over 0.5–1.5 s, without the ankle's column, in degrees or radians.
        for in_degrees in [true, false] {
            let scale = if in_degrees { 1.0 } else { 1f64.to_radians() };
            let ik_t: Vec<f64> = (0..=60).map(|k| 0.5 + k as f64 / 60.0).collect();
            let ik = Table {
                name: "ik".into(),
                in_degrees,
                labels: vec!["hip_flexion_r".into(), "knee_angle_r".into()],
                rows: ik_t
                    .iter()
                    .map(|&t| vec![wave(t) * scale, wave(t) * scale])
                    .collect(),
                time: ik_t,
            };
            let out = coordinate_offsets(&model, &[hip, knee, ankle], &times, &q, &ik);
            assert_eq!(out.len(), 2, "{out:?}");
            assert_eq!(out[0].name, "hip_flexion_r");
            // Linear resampling of a 1 Hz wave at 100 Hz: within 0.05° of the exact offsets.
            assert!((out[0].mean - 3.0).abs() < 0.05, "{out:?}");
            assert!((out[0].rms - 3.0).abs() < 0.05, "{out:?}");
            assert!(out[0].rho > 0.999, "{out:?}");
            assert!(out[1].mean.abs() < 0.05 && out[1].rms < 0.05, "{out:?}");
        }
        // No overlap in time: nothing compared.
        let late = Table {
            name: "ik".into(),
            in_degrees: true,
            labels: vec!["hip_flexion_r".into()],
            rows: vec![vec![0.0], vec![0.0]],
            time: vec![5.0, 6.0],
        };
        assert!(coordinate_offsets(&model, &[hip], &times, &q, &late).is_empty());
    }
}
