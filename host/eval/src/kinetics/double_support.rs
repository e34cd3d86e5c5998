//! How the prediction splits the load between the feet in double support, against the plates,
//! and what it puts on the foot the plates see in the air.

use super::evaluation::Evaluation;
use super::sampling::nearest;
use nalgebra::Vector3;

/// How the predicted load is split between the feet in double support (both plates over
/// 20 N), against the plates: per foot — trailing (its COP behind the other's on the plates)
/// and leading — the mean and RMS error of its vertical force (%BW), and the mean error of its
/// centre of pressure along ground's X relative to the whole-body one (m; positive: in front
/// of where the plates put it; relative, so the IMU-driven model's placement on the floor does
/// not enter).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DoubleSupportSplit {
    pub samples: usize,
    /// [trailing, leading]: (mean error, RMS error) of the vertical force, %BW.
    pub vertical: [(f64, f64); 2],
    /// [trailing, leading]: mean COP error along ground's X, m.
    pub cop_ap: [f64; 2],
    /// In single support (one plate over 20 N, the other under): the mean vertical force the
    /// prediction puts on the foot the plates see in the air, %BW, and the samples.
    pub swing_load: f64,
    pub single_samples: usize,
}

/// [`DoubleSupportSplit`] from the plates (`plate_t`, per foot force and COP) and the prediction
/// (`pred_t`, per frame per foot force and COP), each plate sample compared with the nearest
/// predicted frame (none beyond half a frame outside the prediction's span).
pub fn double_support_split(
    plate_t: &[f64],
    plate_f: &[Vec<Vector3<f64>>; 2],
    plate_p: &[Vec<Vector3<f64>>; 2],
    pred_t: &[f64],
    pred: &[[(Vector3<f64>, Vector3<f64>); 2]],
    bw: f64,
) -> DoubleSupportSplit {
    let mut out = DoubleSupportSplit::default();
    if pred_t.len() < 2 {
        return out;
    }
    let dt = (pred_t[pred_t.len() - 1] - pred_t[0]) / (pred_t.len() - 1) as f64;
    let mut sums = [[0.0f64; 3]; 2];
    let mut swing = 0.0;
    for (i, &t) in plate_t.iter().enumerate() {
        if t < pred_t[0] - 0.5 * dt || t > pred_t[pred_t.len() - 1] + 0.5 * dt {
            continue;
        }
        let (f0, f1) = (plate_f[0][i], plate_f[1][i]);
        let k = nearest(pred_t, t);
        if (f0.y > 20.0) != (f1.y > 20.0) {
            let air = usize::from(f0.y > 20.0);
            swing += pred[k][air].0.y / bw * 100.0;
            out.single_samples += 1;
            continue;
        }
        if f0.y <= 20.0 {
            continue;
        }
        let trailing = usize::from(plate_p[1][i].x < plate_p[0][i].x);
        let whole = |f: [f64; 2], x: [f64; 2]| (f[0] * x[0] + f[1] * x[1]) / (f[0] + f[1]);
        let plate_cop = whole([f0.y, f1.y], [plate_p[0][i].x, plate_p[1][i].x]);
        let [(pf0, pp0), (pf1, pp1)] = pred[k];
        let loaded = |f: Vector3<f64>, p: Vector3<f64>| f.y > 1.0 && p.x.is_finite();
        let pred_cop =
            (loaded(pf0, pp0) && loaded(pf1, pp1)).then(|| whole([pf0.y, pf1.y], [pp0.x, pp1.x]));
        for (role, foot) in [(0, trailing), (1, 1 - trailing)] {
            let (pf, pp) = pred[k][foot];
            let e = (pf.y - plate_f[foot][i].y) / bw * 100.0;
            sums[role][0] += e;
            sums[role][1] += e * e;
            // A foot the prediction leaves unloaded has no COP: it counts as on the plates'.
            sums[role][2] +=
                pred_cop.map_or(0.0, |c| (pp.x - c) - (plate_p[foot][i].x - plate_cop));
        }
        out.samples += 1;
    }
    if out.samples > 0 {
        let n = out.samples as f64;
        out.vertical = sums.map(|r| (r[0] / n, (r[1] / n).sqrt()));
        out.cop_ap = sums.map(|r| r[2] / n);
    }
    if out.single_samples > 0 {
        out.swing_load = swing / out.single_samples as f64;
    }
    out
}
impl Evaluation<'_> {
    /// The prediction's [`DoubleSupportSplit`] against the plates.
    pub(crate) fn double_support(&self) -> DoubleSupportSplit {
        let (forces, predicted) = (&self.trial.plates, &self.imc.predicted);
        let pred_feet: Vec<[(Vector3<f64>, Vector3<f64>); 2]> = predicted
            .feet
            .iter()
            .map(|f| [(f[0].force, f[0].cop), (f[1].force, f[1].cop)])
            .collect();
        double_support_split(
            &forces.t,
            &forces.f,
            &forces.p,
            &predicted.times,
            &pred_feet,
            self.bw,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn double_support_split_compares_each_foot_in_its_role() {
        let bw = 700.0;
        // Plates at 100 Hz over 0–1 s: the right foot (0) in front at x = 0.5, the left (1)
        // behind at 0; both loaded over 0.2–0.4 s only, the left lifted (10 N) after.
        let plate_t: Vec<f64> = (0..=100).map(|k| k as f64 * 0.01).collect();
        let load = |t: f64, side: usize| {
            if side == 0 || (0.2..0.4).contains(&t) {
                300.0
            } else {
                10.0
            }
        };
        let plate_f = [0, 1].map(|s| {
            plate_t
                .iter()
                .map(|&t| Vector3::new(0.0, load(t, s), 0.0))
                .collect::<Vec<_>>()
        });
        let plate_p = [0.5, 0.0].map(|x| vec![Vector3::new(x, 0.0, 0.0); plate_t.len()]);
        // Predicted at 250 Hz over 0.1–0.9 s, on a floor 1 m further on: the trailing (left)
        // foot 10 %BW light with its COP 5 cm behind, the leading foot 10 %BW heavy, COP 2 cm
        // ahead. Whole-body COP: plates (300·0.5)/600 = 0.25; predicted
        // (370·1.52 + 230·0.95)/600 = 1.30167, i.e. 1.05167 on the plates' floor.
        let pred_t: Vec<f64> = (25..=225).map(|k| k as f64 * 0.004).collect();
        let pred: Vec<[(Vector3<f64>, Vector3<f64>); 2]> = pred_t
            .iter()
            .map(|_| {
                [
                    (Vector3::new(0.0, 370.0, 0.0), Vector3::new(1.52, 0.0, 0.0)),
                    (Vector3::new(0.0, 230.0, 0.0), Vector3::new(0.95, 0.0, 0.0)),
                ]
            })
            .collect();
        let s = double_support_split(&plate_t, &plate_f, &plate_p, &pred_t, &pred, bw);
        assert_eq!(s.samples, 20);
        // Single support over 0.1–0.2 and 0.4–0.9 s (within the prediction): the left foot,
        // in the air on the plates, carries 230 N in the prediction.
        assert_eq!(s.single_samples, 61);
        assert!((s.swing_load - 230.0 / bw * 100.0).abs() < 1e-9, "{s:?}");
        assert!((s.vertical[0].0 + 10.0).abs() < 1e-9 && (s.vertical[0].1 - 10.0).abs() < 1e-9);
        assert!((s.vertical[1].0 - 10.0).abs() < 1e-9);
        let shift = (370.0 * 1.52 + 230.0 * 0.95) / 600.0 - 0.25;
        assert!(
            (s.cop_ap[0] - (-0.05 - (shift - 1.0))).abs() < 1e-12,
            "{s:?}"
        );
        assert!(
            (s.cop_ap[1] - (0.02 - (shift - 1.0))).abs() < 1e-12,
            "{s:?}"
        );
        // No prediction: nothing compared.
        let none = double_support_split(&plate_t, &plate_f, &plate_p, &[], &[], bw);
        assert_eq!(none.samples, 0);
    }
}
