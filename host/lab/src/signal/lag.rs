//! The time offset between two recordings of the same motion on different clocks (IMUs and
//! markers, say): the lag at which one signal correlates best with the other, searched on a
//! grid and refined by a parabola through the best grid point and its neighbours.

use crate::metrics::pearson;

/// The best lag and the correlation there.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lag {
    /// `signal(t + lag_s)` matches `reference(t)`: a positive lag means the signal's clock runs
    /// behind (its events come later), s.
    pub lag_s: f64,
    /// Pearson's ρ at the best grid lag.
    pub rho: f64,
    /// Reference samples the correlation used there.
    pub samples: usize,
}

/// Linear interpolation of `(t, v)` samples at `x` (`None` outside them).
fn at(t: &[f64], v: &[f64], x: f64) -> Option<f64> {
    let k = t.partition_point(|&s| s <= x);
    if k == 0 || k >= t.len() {
        return (t.last() == Some(&x)).then(|| v[v.len() - 1]);
    }
    let (t0, t1) = (t[k - 1], t[k]);
    let f = if t1 > t0 { (x - t0) / (t1 - t0) } else { 0.0 };
    Some(v[k - 1] + f * (v[k] - v[k - 1]))
}

/// The correlation of `reference` (at `t_ref`) with `signal` (at `t_sig`, interpolated) shifted
/// by `lag_s`, over the reference samples the shifted signal covers, with their number; `None`
/// with fewer than `min_samples` (at least 3) or no defined correlation.
pub fn correlation_at(
    t_ref: &[f64],
    reference: &[f64],
    t_sig: &[f64],
    signal: &[f64],
    lag_s: f64,
    min_samples: usize,
) -> Option<(f64, usize)> {
    let (mut a, mut b) = (Vec::new(), Vec::new());
    for (t, r) in t_ref.iter().zip(reference) {
        if let Some(s) = at(t_sig, signal, t + lag_s) {
            a.push(*r);
            b.push(s);
        }
    }
    if a.len() < min_samples.max(3) {
        return None;
    }
    let rho = pearson(&a, &b);
    rho.is_finite().then_some((rho, a.len()))
}

/// The vertex of the parabola through `(−step, l)`, `(0, c)`, `(step, r)`, as an offset from the
/// middle point (0 where the points do not bend down).
pub fn parabola_peak(l: f64, c: f64, r: f64, step: f64) -> f64 {
    let bend = l + r - 2.0 * c;
    if bend < 0.0 {
        step * 0.5 * (l - r) / bend
    } else {
        0.0
    }
}

/// The lag in `[min_s, max_s]` (on a `step_s` grid) that maximises the correlation of
/// `reference` (at times `t_ref`) with `signal` (at times `t_sig`, interpolated), over the
/// reference samples the shifted signal covers; at least `min_samples` of them. `None` when no
/// lag has that many, or a correlation is not defined (a constant signal).
pub fn best_lag(
    t_ref: &[f64],
    reference: &[f64],
    t_sig: &[f64],
    signal: &[f64],
    (min_s, max_s): (f64, f64),
    step_s: f64,
    min_samples: usize,
) -> Option<Lag> {
    if !(step_s > 0.0 && max_s >= min_s) || t_sig.len() < 2 {
        return None;
    }
    let steps = ((max_s - min_s) / step_s).round() as usize;
    let rho_at = |lag: f64| correlation_at(t_ref, reference, t_sig, signal, lag, min_samples);
    let grid: Vec<(f64, Option<(f64, usize)>)> = (0..=steps)
        .map(|i| {
            let lag = min_s + i as f64 * step_s;
            (lag, rho_at(lag))
        })
        .collect();
    let (best, lag, rho, samples) = grid
        .iter()
        .enumerate()
        .filter_map(|(i, (lag, r))| r.map(|(rho, n)| (i, *lag, rho, n)))
        .max_by(|a, b| a.2.total_cmp(&b.2))?;
    // A parabola through the neighbours puts the peak between grid points.
    let neighbour = |i: Option<usize>| i.and_then(|i| grid.get(i)).and_then(|g| g.1).map(|v| v.0);
    let lag_s = match (neighbour(best.checked_sub(1)), neighbour(Some(best + 1))) {
        (Some(l), Some(r)) => lag + parabola_peak(l, rho, r, step_s),
        _ => lag,
    };
    Some(Lag {
        lag_s,
        rho,
        samples,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_signal_on_a_late_clock_is_found_at_its_lag() {
        // A gait-like signal at 100 Hz; the same at 148 Hz, 0.153 s late.
        let f = |t: f64| (t * 6.0).sin() + 0.4 * (t * 13.0 + 1.0).sin();
        let t_ref: Vec<f64> = (0..220).map(|k| 1.52 + k as f64 / 100.0).collect();
        let reference: Vec<f64> = t_ref.iter().map(|&t| f(t)).collect();
        let t_sig: Vec<f64> = (0..400).map(|k| 1.4 + k as f64 / 148.0).collect();
        let signal: Vec<f64> = t_sig.iter().map(|&t| f(t - 0.153)).collect();
        let lag =
            best_lag(&t_ref, &reference, &t_sig, &signal, (-0.3, 0.3), 0.01, 50).expect("a lag");
        assert!((lag.lag_s - 0.153).abs() < 0.002, "{lag:?}");
        assert!(lag.rho > 0.99, "{lag:?}");
        // A constant has no lag.
        let flat = vec![1.0; t_sig.len()];
        assert_eq!(
            best_lag(&t_ref, &reference, &t_sig, &flat, (-0.3, 0.3), 0.01, 50),
            None
        );
        // Too few samples overlap.
        assert_eq!(
            best_lag(
                &t_ref,
                &reference,
                &t_sig[..20],
                &signal[..20],
                (0.0, 0.1),
                0.01,
                50
            ),
            None
        );
    }
}
