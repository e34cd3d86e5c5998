//! The stances the plates see and the per-stance curves compared over them: the six ground
//! reaction components in %BW and %BW·BH, each stance resampled to 101 points. Shared by
//! `eval grf` and `eval kinetics`.

use super::plates::Plates;
use nalgebra::Vector3;
use stride_lab::metrics::resample;

/// The six ground reaction components in ground's axes: forces X, Y, Z then moments X, Y, Z.
pub(crate) const GROUND_COMPONENTS: [&str; 6] = [
    "grf_ap",
    "grf_vertical",
    "grf_ml",
    "grm_frontal",
    "grm_transverse",
    "grm_sagittal",
];

/// A force and moment as the six components' units: %BW and %BW·BH.
pub(crate) fn percent_bw(f: Vector3<f64>, m: Vector3<f64>, bw: f64, bwbh: f64) -> [f64; 6] {
    [
        f.x / bw,
        f.y / bw,
        f.z / bw,
        m.x / bwbh,
        m.y / bwbh,
        m.z / bwbh,
    ]
    .map(|v| v * 100.0)
}

/// One foot's plate samples over a stance `(side, t0, t1)`: their times and the six components
/// ([`percent_bw`]), the moments about the floor point under `pelvis_at(t)`.
pub(crate) fn plate_stance(
    forces: &Plates,
    (side, t0, t1): (usize, f64, f64),
    pelvis_at: impl Fn(f64) -> Vector3<f64>,
    bw: f64,
    bwbh: f64,
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut series: Vec<Vec<f64>> = vec![Vec::new(); 6];
    let mut times = Vec::new();
    for i in 0..forces.t.len() {
        let t = forces.t[i];
        if t < t0 || t > t1 {
            continue;
        }
        let pelvis = pelvis_at(t);
        let f = forces.f[side][i];
        let m = (forces.p[side][i] - Vector3::new(pelvis.x, 0.0, pelvis.z)).cross(&f)
            + Vector3::new(0.0, forces.ty[side][i], 0.0);
        for (s, v) in series.iter_mut().zip(percent_bw(f, m, bw, bwbh)) {
            s.push(v);
        }
        times.push(t);
    }
    (times, series)
}

/// Full stances (heel strike to toe-off) of each foot from the plates: vertical force above
/// `threshold` N, starting and ending inside the recording.
pub(crate) fn stances(forces: &Plates, threshold: f64) -> Vec<(usize, f64, f64)> {
    let mut out = Vec::new();
    for side in 0..2 {
        let fy: Vec<f64> = forces.f[side].iter().map(|v| v.y).collect();
        let mut start = None;
        for i in 1..fy.len() {
            if fy[i] > threshold && fy[i - 1] <= threshold {
                start = Some(i);
            }
            if fy[i] <= threshold && fy[i - 1] > threshold {
                if let Some(s) = start.take() {
                    out.push((side, forces.t[s], forces.t[i]));
                }
            }
        }
    }
    out
}

/// Appends one stance's measured and predicted component series, each resampled to 0–100 % of
/// the stance (101 points), to `curves`; a stance with fewer than 10 samples on either side is
/// left out.
pub(crate) fn push_stance_curves(
    curves: &mut [Vec<(Vec<f64>, Vec<f64>)>],
    measured: (&[f64], &[Vec<f64>]),
    predicted: (&[f64], &[Vec<f64>]),
    (t0, t1): (f64, f64),
) {
    if measured.0.len() < 10 || predicted.0.len() < 10 {
        return;
    }
    for (c, curve) in curves.iter_mut().enumerate() {
        curve.push((
            resample(measured.0, &measured.1[c], t0, t1, 101),
            resample(predicted.0, &predicted.1[c], t0, t1, 101),
        ));
    }
}
