//! Gait events and curves normalised to the gait cycle or to stance, mean ± SD across steps.

use crate::metrics::resample;

/// One foot's stance: heel strike and toe off, s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stance {
    pub heel_strike: f64,
    pub toe_off: f64,
}

/// Full stances from a per-sample contact flag: each begins after swing and ends before swing
/// (a stance cut by the start or end of the data is left out).
pub fn stances(t: &[f64], contact: &[bool]) -> Vec<Stance> {
    let mut out = Vec::new();
    let mut start = None;
    for i in 1..t.len().min(contact.len()) {
        match (contact[i - 1], contact[i]) {
            (false, true) => start = Some(t[i]),
            (true, false) => {
                if let Some(hs) = start.take() {
                    out.push(Stance {
                        heel_strike: hs,
                        toe_off: t[i],
                    });
                }
            }
            _ => {}
        }
    }
    out
}

/// Stances from a vertical force: contact while above `threshold` (N), as force plates do.
pub fn stances_from_force(t: &[f64], fy: &[f64], threshold: f64) -> Vec<Stance> {
    let c: Vec<bool> = fy.iter().map(|&f| f > threshold).collect();
    stances(t, &c)
}

/// Stances from foot kinematics: the foot's lowest point below `height` m and slower than
/// `speed` m/s.
pub fn stances_from_kinematics(
    t: &[f64],
    lowest_height: &[f64],
    lowest_speed: &[f64],
    height: f64,
    speed: f64,
) -> Vec<Stance> {
    let c: Vec<bool> = lowest_height
        .iter()
        .zip(lowest_speed)
        .map(|(&h, &v)| h < height && v < speed)
        .collect();
    stances(t, &c)
}

/// Each reference stance with the predicted stance overlapping it most (if any overlaps).
fn partners<'a>(reference: &'a [Stance], predicted: &'a [Stance]) -> Vec<(&'a Stance, &'a Stance)> {
    reference
        .iter()
        .filter_map(|r| {
            predicted
                .iter()
                .map(|p| {
                    (
                        r.toe_off.min(p.toe_off) - r.heel_strike.max(p.heel_strike),
                        p,
                    )
                })
                .filter(|o| o.0 > 0.0)
                .max_by(|a, b| a.0.total_cmp(&b.0))
                .map(|(_, p)| (r, p))
        })
        .collect()
}

/// Timing of predicted events against reference ones: for each reference stance, the predicted
/// stance overlapping it most; the mean absolute heel-strike and toe-off differences, s, and how
/// many reference stances found a partner.
pub fn event_timing(reference: &[Stance], predicted: &[Stance]) -> (f64, f64, usize) {
    let (hs, to, n) = event_differences(reference, predicted, f64::abs);
    (hs, to, n)
}

/// As [`event_timing`], the mean *signed* differences (predicted − reference, s): negative
/// heel strikes are early, positive toe-offs late — whether a prediction hands the load over
/// too soon or too late, which the absolute means cannot tell.
pub fn event_bias(reference: &[Stance], predicted: &[Stance]) -> (f64, f64, usize) {
    event_differences(reference, predicted, |d| d)
}

fn event_differences(
    reference: &[Stance],
    predicted: &[Stance],
    measure: impl Fn(f64) -> f64,
) -> (f64, f64, usize) {
    let pairs = partners(reference, predicted);
    if pairs.is_empty() {
        return (f64::NAN, f64::NAN, 0);
    }
    let n = pairs.len() as f64;
    let hs: f64 = pairs
        .iter()
        .map(|(r, p)| measure(p.heel_strike - r.heel_strike))
        .sum();
    let to: f64 = pairs
        .iter()
        .map(|(r, p)| measure(p.toe_off - r.toe_off))
        .sum();
    (hs / n, to / n, pairs.len())
}

/// Gait cycles (heel strike to the next heel strike of the same foot).
pub fn cycles(st: &[Stance]) -> Vec<(f64, f64)> {
    st.windows(2)
        .map(|w| (w[0].heel_strike, w[1].heel_strike))
        .collect()
}

/// `y(t)` over each interval, resampled at 101 points (0–100 %), for intervals inside the data.
pub fn normalised(t: &[f64], y: &[f64], intervals: &[(f64, f64)]) -> Vec<Vec<f64>> {
    let (Some(&first), Some(&last)) = (t.first(), t.last()) else {
        return Vec::new();
    };
    intervals
        .iter()
        .filter(|(a, b)| *a >= first && *b <= last && b > a)
        .map(|&(a, b)| resample(t, y, a, b, 101))
        .collect()
}

/// Mean and standard deviation across curves, point by point.
pub fn mean_sd(curves: &[Vec<f64>]) -> Option<(Vec<f64>, Vec<f64>)> {
    let n = curves.first()?.len();
    let k = curves.len() as f64;
    let mean: Vec<f64> = (0..n)
        .map(|i| curves.iter().map(|c| c[i]).sum::<f64>() / k)
        .collect();
    let sd = (0..n)
        .map(|i| {
            if curves.len() < 2 {
                0.0
            } else {
                (curves.iter().map(|c| (c[i] - mean[i]).powi(2)).sum::<f64>() / (k - 1.0)).sqrt()
            }
        })
        .collect();
    Some((mean, sd))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stances_cut_by_the_ends_are_left_out() {
        let t: Vec<f64> = (0..10).map(|i| i as f64).collect();
        let c = [
            true, true, false, true, true, false, false, true, true, false,
        ];
        let s = stances(&t, &c);
        assert_eq!(
            s,
            vec![
                Stance {
                    heel_strike: 3.0,
                    toe_off: 5.0
                },
                Stance {
                    heel_strike: 7.0,
                    toe_off: 9.0
                }
            ]
        );
        assert_eq!(cycles(&s), vec![(3.0, 7.0)]);
    }

    #[test]
    fn mean_and_sd_across_curves() {
        let (m, sd) = mean_sd(&[vec![1.0, 2.0], vec![3.0, 2.0]]).expect("curves");
        assert_eq!(m, vec![2.0, 2.0]);
        assert!((sd[0] - 2f64.sqrt()).abs() < 1e-12 && sd[1] == 0.0);
        let t = [0.0, 1.0, 2.0, 3.0];
        let y = [0.0, 1.0, 2.0, 3.0];
        let n = normalised(&t, &y, &[(1.0, 3.0), (2.0, 5.0)]);
        assert_eq!(n.len(), 1, "the interval past the data is left out");
        assert!((n[0][50] - 2.0).abs() < 1e-12);
    }

    #[test]
    fn stances_from_kinematics_and_their_timing_against_the_plates() {
        let t: Vec<f64> = (0..300).map(|i| i as f64 * 0.01).collect();
        let force: Vec<f64> = t
            .iter()
            .map(|&x| {
                if (0.5..1.1).contains(&x) || (1.8..2.4).contains(&x) || x >= 2.9 {
                    700.0
                } else {
                    0.0
                }
            })
            .collect();
        let plates = stances_from_force(&t, &force, 20.0);
        assert_eq!(plates.len(), 2, "the stance cut by the end is left out");
        // The foot down 20 ms late and up 30 ms early.
        let h: Vec<f64> = t
            .iter()
            .map(|&x| {
                if (0.52..1.07).contains(&x) || (1.82..2.37).contains(&x) {
                    0.0
                } else {
                    0.1
                }
            })
            .collect();
        let slow = vec![0.1; t.len()];
        let kin = stances_from_kinematics(&t, &h, &slow, 0.03, 1.2);
        assert_eq!(kin.len(), 2);
        let (hs, to, n) = event_timing(&plates, &kin);
        assert_eq!(n, 2);
        assert!(
            (hs - 0.02).abs() < 1e-6 && (to - 0.03).abs() < 1e-6,
            "{hs} {to}"
        );
        // Signed: down 20 ms late (+), up 30 ms early (−).
        let (hs, to, _) = event_bias(&plates, &kin);
        assert!(
            (hs - 0.02).abs() < 1e-6 && (to + 0.03).abs() < 1e-6,
            "{hs} {to}"
        );
        assert!((event_bias(&kin, &plates).0 + 0.02).abs() < 1e-6);
        assert!(event_bias(&plates, &[]).0.is_nan());
        // A fast foot is not down however low.
        let fast = vec![2.0; t.len()];
        assert!(stances_from_kinematics(&t, &h, &fast, 0.03, 1.2).is_empty());
        assert_eq!(event_timing(&plates, &[]).2, 0);
    }
}
