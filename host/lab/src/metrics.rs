//! Agreement between a measured curve m and a computed one c, as in the seed study (Karatsidis
//! et al.): Pearson's ρ (averaged across curves through Fisher's z), RMSD, relative RMSD
//! (Ren et al., *J. Biomech.* 41(12), 2008: RMSD over the mean of the two ranges), and Sprague &
//! Geers' magnitude and phase errors (*Eng. Comput.* 20(4), 2003) with ψ_xy = Σ x y.

/// Pearson's correlation coefficient; NaN for fewer than 3 points or a flat curve.
pub fn pearson(m: &[f64], c: &[f64]) -> f64 {
    let n = m.len().min(c.len());
    if n < 3 {
        return f64::NAN;
    }
    let (mm, mc) = (
        m[..n].iter().sum::<f64>() / n as f64,
        c[..n].iter().sum::<f64>() / n as f64,
    );
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for i in 0..n {
        let (dx, dy) = (m[i] - mm, c[i] - mc);
        sxy += dx * dy;
        sxx += dx * dx;
        syy += dy * dy;
    }
    sxy / (sxx * syy).sqrt()
}

/// Mean of correlation coefficients through Fisher's z: tanh(mean(atanh ρ)).
pub fn fisher_mean(rhos: &[f64]) -> f64 {
    let z: Vec<f64> = rhos
        .iter()
        .filter(|r| r.is_finite())
        .map(|r| r.clamp(-0.999_999, 0.999_999).atanh())
        .collect();
    if z.is_empty() {
        return f64::NAN;
    }
    (z.iter().sum::<f64>() / z.len() as f64).tanh()
}

pub fn rmsd(m: &[f64], c: &[f64]) -> f64 {
    let n = m.len().min(c.len());
    if n == 0 {
        return f64::NAN;
    }
    (m.iter().zip(c).map(|(a, b)| (a - b) * (a - b)).sum::<f64>() / n as f64).sqrt()
}

fn range(x: &[f64]) -> f64 {
    let (lo, hi) = x
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), &v| {
            (lo.min(v), hi.max(v))
        });
    hi - lo
}

/// RMSD relative to the mean range of the two curves, %; NaN where both are constant (a
/// coordinate both motions hold), which have no range to be relative to.
pub fn rrmsd(m: &[f64], c: &[f64]) -> f64 {
    let mean_range = 0.5 * (range(m) + range(c));
    let scale = m.iter().chain(c).fold(0.0f64, |a, v| a.max(v.abs()));
    if mean_range <= 1e-6 * (1.0 + scale) {
        return f64::NAN;
    }
    rmsd(m, c) / mean_range * 100.0
}

/// Sprague & Geers magnitude (M) and phase (P) errors, %.
pub fn sprague_geers(m: &[f64], c: &[f64]) -> (f64, f64) {
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    let (mm, cc, mc) = (dot(m, m), dot(c, c), dot(m, c));
    let mag = (cc / mm).sqrt() - 1.0;
    let phase = (mc / (mm * cc).sqrt()).clamp(-1.0, 1.0).acos() / std::f64::consts::PI;
    (mag * 100.0, phase * 100.0)
}

/// Taylor's categories for ρ.
pub fn category(rho: f64) -> &'static str {
    if rho <= 0.35 {
        "weak"
    } else if rho <= 0.67 {
        "moderate"
    } else if rho <= 0.90 {
        "strong"
    } else {
        "excellent"
    }
}

/// `y(t)` resampled at `n` even points over [t0, t1] by linear interpolation (t increasing).
pub fn resample(t: &[f64], y: &[f64], t0: f64, t1: f64, n: usize) -> Vec<f64> {
    (0..n)
        .map(|k| {
            let x = t0 + (t1 - t0) * k as f64 / (n - 1).max(1) as f64;
            let i = t
                .partition_point(|&ti| ti < x)
                .clamp(1, t.len().saturating_sub(1).max(1));
            let (ta, tb) = (t[i - 1], t[i]);
            let w = if tb > ta {
                ((x - ta) / (tb - ta)).clamp(0.0, 1.0)
            } else {
                0.0
            };
            y[i - 1] * (1.0 - w) + y[i] * w
        })
        .collect()
}

/// Metrics of a set of curve pairs, averaged as in the seed (ρ through Fisher's z).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Agreement {
    pub rho: f64,
    pub rmsd: f64,
    pub rrmsd: f64,
    pub magnitude: f64,
    pub phase: f64,
    pub curves: usize,
}

pub fn agreement(pairs: &[(Vec<f64>, Vec<f64>)]) -> Agreement {
    let n = pairs.len().max(1) as f64;
    let mean =
        |f: &dyn Fn(&[f64], &[f64]) -> f64| pairs.iter().map(|(m, c)| f(m, c)).sum::<f64>() / n;
    let rhos: Vec<f64> = pairs.iter().map(|(m, c)| pearson(m, c)).collect();
    Agreement {
        rho: fisher_mean(&rhos),
        rmsd: mean(&|m, c| rmsd(m, c)),
        rrmsd: mean(&|m, c| rrmsd(m, c)),
        magnitude: mean(&|m, c| sprague_geers(m, c).0),
        phase: mean(&|m, c| sprague_geers(m, c).1),
        curves: pairs.len(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_constant_curves_have_no_relative_rmsd() {
        let (a, b) = (vec![0.3; 50], vec![0.1; 50]);
        assert!(rrmsd(&a, &b).is_nan());
        assert!((rmsd(&a, &b) - 0.2).abs() < 1e-12);
        let ramp: Vec<f64> = (0..50).map(|i| i as f64 * 0.01).collect();
        assert!(rrmsd(&a, &ramp).is_finite());
    }

    #[test]
    fn identical_curves_agree_perfectly_and_shifted_ones_do_not() {
        let m: Vec<f64> = (0..101).map(|i| (i as f64 * 0.0628).sin()).collect();
        let (mag, ph) = sprague_geers(&m, &m);
        assert!(
            (pearson(&m, &m) - 1.0).abs() < 1e-12
                && rmsd(&m, &m) == 0.0
                && mag.abs() < 1e-9
                && ph.abs() < 1e-6
        );
        // Twice the magnitude: M = +100 %, no phase error.
        let c: Vec<f64> = m.iter().map(|v| 2.0 * v).collect();
        let (mag, ph) = sprague_geers(&m, &c);
        assert!((mag - 100.0).abs() < 1e-9 && ph.abs() < 1e-6);
        // A quarter-period shift of a sine: ρ near 0, P near 50 %.
        let q: Vec<f64> = (0..101)
            .map(|i| (i as f64 * 0.0628 + std::f64::consts::FRAC_PI_2).sin())
            .collect();
        assert!(pearson(&m, &q).abs() < 0.1);
        assert!((sprague_geers(&m, &q).1 - 50.0).abs() < 5.0);
        // rRMSD: an offset of 0.1 on curves of range 2 is 5 %.
        let o: Vec<f64> = m.iter().map(|v| v + 0.1).collect();
        assert!((rrmsd(&m, &o) - 5.0).abs() < 0.05);
    }

    #[test]
    fn fisher_averaging_and_categories() {
        let r = fisher_mean(&[0.9, 0.99]);
        assert!(r > 0.9 && r < 0.99 && r > 0.945, "{r}");
        assert_eq!(category(0.3), "weak");
        assert_eq!(category(0.5), "moderate");
        assert_eq!(category(0.8), "strong");
        assert_eq!(category(0.95), "excellent");
    }

    #[test]
    fn resampling_is_linear() {
        let t = [0.0, 1.0, 2.0];
        let y = [0.0, 10.0, 0.0];
        assert_eq!(
            resample(&t, &y, 0.0, 2.0, 5),
            vec![0.0, 5.0, 10.0, 5.0, 0.0]
        );
    }
}
