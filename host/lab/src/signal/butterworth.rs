//! Zero-phase Butterworth low-pass filters, each designed by the bilinear transform with
//! pre-warping (`ω_a = tan(π f_c T)`) and run forwards and then backwards:
//!
//! - [`lowpass2`]: 2nd order with reflected padding and a steady-state start, the seed study's
//!   marker filter (Karatsidis et al.: 6 Hz, forward and backward);
//! - [`lowpass_iir`]: 3rd order as OpenSim's `Signal::LowpassIIR` runs it (its first three
//!   outputs copy the input), after [`pad`] as OpenSim's `Signal::Pad` pads
//!   (opensim-core 4.x, `InverseDynamicsTool::run`, `Storage::pad`, `Storage::lowpassIIR`).

/// Zero-phase 2nd-order Butterworth low-pass (forward and backward), on an evenly sampled signal.
pub fn lowpass2(x: &[f64], cutoff_hz: f64, rate_hz: f64) -> Vec<f64> {
    if x.len() < 4 {
        return x.to_vec();
    }
    // Bilinear transform with pre-warping.
    let k = (std::f64::consts::PI * cutoff_hz / rate_hz).tan();
    let q = std::f64::consts::SQRT_2;
    let norm = 1.0 / (1.0 + q * k + k * k);
    let b = [k * k * norm, 2.0 * k * k * norm, k * k * norm];
    let a = [2.0 * (k * k - 1.0) * norm, (1.0 - q * k + k * k) * norm];
    let pass = |x: &[f64]| -> Vec<f64> {
        let mut y = vec![0.0; x.len()];
        // Start from steady state at the first value, so the ends do not ring.
        let (mut x1, mut x2, mut y1, mut y2) = (x[0], x[0], x[0], x[0]);
        for (i, &xi) in x.iter().enumerate() {
            let yi = b[0] * xi + b[1] * x1 + b[2] * x2 - a[0] * y1 - a[1] * y2;
            y[i] = yi;
            x2 = x1;
            x1 = xi;
            y2 = y1;
            y1 = yi;
        }
        y
    };
    // Pad by reflection to tame the edges.
    let n = x.len().min(30);
    let mut padded: Vec<f64> = (1..=n)
        .rev()
        .map(|i| 2.0 * x[0] - x[i.min(x.len() - 1)])
        .collect();
    padded.extend_from_slice(x);
    padded.extend((1..=n).map(|i| 2.0 * x[x.len() - 1] - x[x.len() - 1 - i.min(x.len() - 1)]));
    let mut y = pass(&padded);
    y.reverse();
    let mut y = pass(&y);
    y.reverse();
    y[n..n + x.len()].to_vec()
}

/// Reflect-and-negate padding by `pad` samples at each end.
pub fn pad(x: &[f64], pad: usize) -> Vec<f64> {
    let n = x.len();
    let pad = pad.min(n.saturating_sub(1));
    let mut out = Vec::with_capacity(n + 2 * pad);
    for i in 0..pad {
        out.push(2.0 * x[0] - x[pad - i]);
    }
    out.extend_from_slice(x);
    for i in 0..pad {
        out.push(2.0 * x[n - 1] - x[n - 2 - i]);
    }
    out
}

/// Coefficients (b numerator, a denominator with a[0] = 1) of the 3rd-order Butterworth low-pass
/// for sample interval `dt` and cut-off `fc` (Hz).
pub fn butter3(dt: f64, fc: f64) -> ([f64; 4], [f64; 4]) {
    let fc = fc.min(0.49 / dt);
    let wa = (std::f64::consts::PI * fc * dt).tan();
    let (w2, w3) = (wa * wa, wa * wa * wa);
    let den = (1.0 + wa) * (1.0 + wa + w2);
    let b = [w3 / den, 3.0 * w3 / den, 3.0 * w3 / den, w3 / den];
    let a = [
        1.0,
        (3.0 * w3 + 2.0 * w2 - 2.0 * wa - 3.0) / den,
        (3.0 * w3 - 2.0 * w2 - 2.0 * wa + 3.0) / den,
        (wa - 1.0) * (w2 - wa + 1.0) / den,
    ];
    (b, a)
}

fn iir_pass(b: &[f64; 4], a: &[f64; 4], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    let mut y = vec![0.0; n];
    let k = n.min(3);
    y[..k].copy_from_slice(&x[..k]);
    for i in 3..n {
        y[i] = b[0] * x[i] + b[1] * x[i - 1] + b[2] * x[i - 2] + b[3] * x[i - 3]
            - a[1] * y[i - 1]
            - a[2] * y[i - 2]
            - a[3] * y[i - 3];
    }
    y
}

/// Zero-phase (forward–backward) 3rd-order Butterworth low-pass.
pub fn lowpass_iir(x: &[f64], dt: f64, fc: f64) -> Vec<f64> {
    let (b, a) = butter3(dt, fc);
    let mut y = iir_pass(&b, &a, x);
    y.reverse();
    let mut z = iir_pass(&b, &a, &y);
    z.reverse();
    z
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn butterworth_gain_at_cutoff_is_half_power_per_pass() {
        // |H(f_c)| = 1/√2 for one pass: check with a long sine after the transient.
        let (dt, fc) = (1.0 / 60.0, 6.0);
        let x: Vec<f64> = (0..6000)
            .map(|i| (2.0 * std::f64::consts::PI * fc * i as f64 * dt).sin())
            .collect();
        let (b, a) = butter3(dt, fc);
        let y = iir_pass(&b, &a, &x);
        let amp = y[3000..].iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!((amp - 0.5f64.sqrt()).abs() < 0.01, "{amp}");
        // DC gain 1.
        assert!(((b.iter().sum::<f64>()) / (a.iter().sum::<f64>()) - 1.0).abs() < 1e-12);
        let p = pad(&[1.0, 2.0, 4.0], 2);
        assert_eq!(p, vec![-2.0, 0.0, 1.0, 2.0, 4.0, 6.0, 7.0]);
    }
}
