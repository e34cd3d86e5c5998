//! Reading a run's series at other times: the nearest sample, and linear interpolation of
//! vectors and of one coordinate.

use nalgebra::Vector3;
use stride_lab::metrics::resample;

/// The index of the time in the non-empty, ascending `times` nearest to `t`.
pub(crate) fn nearest(times: &[f64], t: f64) -> usize {
    let k = times.partition_point(|x| *x < t).min(times.len() - 1);
    if k > 0 && (t - times[k - 1]).abs() < (times[k] - t).abs() {
        k - 1
    } else {
        k
    }
}

/// Row `t`'s value of column `c`, linear between the rows around `t` (clamped at the ends).
pub(crate) fn interp_scalar(times: &[f64], rows: &[Vec<f64>], c: usize, t: f64) -> f64 {
    let i = times.partition_point(|&x| x < t);
    if i == 0 {
        return rows[0][c];
    }
    if i >= times.len() {
        return rows[times.len() - 1][c];
    }
    let (ta, tb) = (times[i - 1], times[i]);
    let w = if tb > ta { (t - ta) / (tb - ta) } else { 0.0 };
    rows[i - 1][c] * (1.0 - w) + rows[i][c] * w
}

/// `v` (one vector per time of `t`) at `x`, linear between samples.
pub(crate) fn interp(t: &[f64], v: &[Vector3<f64>], x: f64) -> Vector3<f64> {
    let cols: Vec<Vec<f64>> = (0..3).map(|k| v.iter().map(|p| p[k]).collect()).collect();
    let r: Vec<f64> = cols.iter().map(|c| resample(t, c, x, x, 1)[0]).collect();
    Vector3::new(r[0], r[1], r[2])
}
