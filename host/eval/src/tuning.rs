//! The orientation filter's tuning, cross-validated on BROAD: leave one group out, the groups
//! being the trials' motion and disturbance type (the trial name without its number and its
//! take), the candidates the defaults and each tuned parameter halved and doubled.
//!
//! For each group, the candidate with the lowest stride-9D mean total error on the *other*
//! groups' trials is chosen and scored on the group's own: the held-out figure. Set beside the
//! defaults' figure on the same trials (the defaults were chosen on all of them, so theirs is a
//! fitted figure), it says how much of the defaults' lead is fitted to these trials. Every
//! filter run is given the trial's own sensor latency, as `eval orientation` does by default.

use super::metric::{trial_error, TrialError};
use super::orientation::{run, sensor_latency, Stride};
use crate::EvalError;
use std::collections::BTreeMap;
use std::path::Path;
use stride_core::fusion::FilterParams;
use stride_lab::formats::broad::{read_trial, trial_files, Trial};

/// One candidate tuning.
#[derive(Clone, Debug)]
pub struct Candidate {
    /// `defaults`, or the parameter changed and its value, e.g. `tau_acc=6`.
    pub name: String,
    /// The filter's parameters under it.
    pub params: FilterParams,
}

/// The defaults and, for each parameter the defaults chose on BROAD, that parameter halved and
/// doubled (the gyro-bias learning in motion also switched off).
pub fn candidates() -> Vec<Candidate> {
    let d = FilterParams::default();
    let deg = 180.0 / core::f32::consts::PI;
    type Field = fn(&mut FilterParams) -> &mut f32;
    // (name, field, the unit's scale for printing)
    let tuned: [(&str, Field, f32); 10] = [
        ("tau_acc", |p| &mut p.tau_acc, 1.0),
        ("tau_mag", |p| &mut p.tau_mag, 1.0),
        ("tau_bias_motion", |p| &mut p.tau_bias_motion, 1.0),
        ("rest_gyr_deg_s", |p| &mut p.rest_gyr, deg),
        ("rest_acc", |p| &mut p.rest_acc, 1.0),
        ("rest_min_s", |p| &mut p.rest_min_s, 1.0),
        ("mag_norm_th", |p| &mut p.mag_norm_th, 1.0),
        ("mag_dip_th_deg", |p| &mut p.mag_dip_th, deg),
        ("mag_heading_th_deg", |p| &mut p.mag_heading_th, deg),
        ("mag_min_clean_s", |p| &mut p.mag_min_clean_s, 1.0),
    ];
    let mut out = vec![Candidate {
        name: "defaults".into(),
        params: d,
    }];
    for (name, field, scale) in tuned {
        for factor in [0.5, 2.0] {
            let mut p = d;
            *field(&mut p) *= factor;
            let shown = *field(&mut p) * scale;
            out.push(Candidate {
                name: format!("{name}={shown:.3}"),
                params: p,
            });
        }
    }
    let mut off = d;
    off.tau_bias_motion = 0.0;
    out.push(Candidate {
        name: "tau_bias_motion=off".into(),
        params: off,
    });
    out
}

/// A trial's group: its name without the leading number and the trailing take
/// (`24_disturbed_tapping_A` → `disturbed_tapping`, `32_disturbed_attached_magnet_1cm` →
/// `disturbed_attached_magnet`).
pub fn group_of(trial: &str) -> String {
    let mut parts: Vec<&str> = trial.split('_').collect();
    if parts
        .first()
        .is_some_and(|p| p.chars().all(|c| c.is_ascii_digit()))
    {
        parts.remove(0);
    }
    let take = |p: &str| {
        (p.len() == 1 && p.chars().all(|c| c.is_ascii_uppercase()))
            || (p.ends_with("cm") && p[..p.len() - 2].chars().all(|c| c.is_ascii_digit()))
    };
    if parts.len() > 1 && parts.last().is_some_and(|p| take(p)) {
        parts.pop();
    }
    parts.join("_")
}

/// Stride 9D's and 6D's error on one trial under one candidate.
#[derive(Clone, Copy, Debug)]
pub struct Scores {
    /// 9D (with the magnetometer).
    pub nine: TrialError,
    /// 6D.
    pub six: TrialError,
}

/// One fold: a group held out.
#[derive(Clone, Debug)]
pub struct Fold {
    /// The group's name (`disturbed_attached_magnet`).
    pub group: String,
    /// Its trials.
    pub trials: Vec<String>,
    /// The candidate the other groups chose.
    pub chosen: String,
    /// The chosen candidate's mean errors on the group (9D total, 9D inclination, 6D
    /// inclination), and the defaults'.
    pub held_out: [f64; 3],
    /// The defaults' on the group.
    pub defaults: [f64; 3],
}

/// The cross-validation's result.
#[derive(Clone, Debug)]
pub struct CrossValidation {
    /// The candidates' names, the defaults first.
    pub candidates: Vec<String>,
    /// One per group.
    pub folds: Vec<Fold>,
    /// Over every trial (each scored by the candidate chosen without its group): 9D total,
    /// 9D inclination, 6D inclination; the same for the defaults.
    pub held_out: [f64; 3],
    /// The defaults' over every trial.
    pub defaults: [f64; 3],
    /// The candidate best on all trials (fitted) and its figures.
    pub fitted: (String, [f64; 3]),
}

/// Runs every candidate on every trial of `dir` and cross-validates the choice.
pub fn cross_validate(dir: &Path) -> Result<CrossValidation, EvalError> {
    let files = trial_files(dir)?;
    let trials: Vec<Trial> = files
        .iter()
        .map(|p| read_trial(p).map_err(EvalError::from))
        .collect::<Result<_, _>>()?;
    let cands = candidates();
    let scores = score_all(&trials, &cands);
    let names: Vec<String> = trials.iter().map(|t| t.name.clone()).collect();
    Ok(choose(&names, &cands, &scores))
}

/// Every candidate's scores on every trial: `[candidate][trial]`, on up to four threads.
fn score_all(trials: &[Trial], cands: &[Candidate]) -> Vec<Vec<Scores>> {
    let latency: Vec<f64> = trials
        .iter()
        .map(|t| sensor_latency(t).unwrap_or(0.0))
        .collect();
    let jobs: Vec<(usize, usize)> = (0..cands.len())
        .flat_map(|c| (0..trials.len()).map(move |t| (c, t)))
        .collect();
    let done: Vec<((usize, usize), Scores)> = crate::parallel::map(&jobs, |&(c, t)| {
        let trial = &trials[t];
        let params = FilterParams {
            sensor_delay: latency[t] as f32,
            ..cands[c].params
        };
        let score = |mag: bool| {
            let est = run(&mut Stride::with_params(params, mag), trial);
            trial_error(&est, &trial.opt_quat, &trial.movement, !mag)
        };
        (
            (c, t),
            Scores {
                nine: score(true),
                six: score(false),
            },
        )
    });
    let blank = TrialError {
        total: f64::NAN,
        heading: f64::NAN,
        inclination: f64::NAN,
        samples: 0,
    };
    let mut table = vec![
        vec![
            Scores {
                nine: blank,
                six: blank
            };
            trials.len()
        ];
        cands.len()
    ];
    for ((c, t), s) in done {
        table[c][t] = s;
    }
    table
}

/// The three figures of candidate `c` over the trials `of`: means of 9D total, 9D inclination,
/// 6D inclination.
fn figures(scores: &[Vec<Scores>], c: usize, of: &[usize]) -> [f64; 3] {
    let n = of.len().max(1) as f64;
    let sum = |f: &dyn Fn(&Scores) -> f64| of.iter().map(|&t| f(&scores[c][t])).sum::<f64>() / n;
    [
        sum(&|s| s.nine.total),
        sum(&|s| s.nine.inclination),
        sum(&|s| s.six.inclination),
    ]
}

/// The candidate with the lowest 9D mean total over `of` (the defaults on a tie).
fn best(scores: &[Vec<Scores>], of: &[usize]) -> usize {
    (0..scores.len())
        .min_by(|&a, &b| figures(scores, a, of)[0].total_cmp(&figures(scores, b, of)[0]))
        .unwrap_or(0)
}

/// Leave one group out over `scores[candidate][trial]` of the trials `names`.
pub fn choose(names: &[String], cands: &[Candidate], scores: &[Vec<Scores>]) -> CrossValidation {
    let mut groups: BTreeMap<String, Vec<usize>> = BTreeMap::new();
    for (t, n) in names.iter().enumerate() {
        groups.entry(group_of(n)).or_default().push(t);
    }
    let all: Vec<usize> = (0..names.len()).collect();
    let mut chosen_for = vec![0usize; names.len()];
    let folds = groups
        .iter()
        .map(|(group, members)| {
            let rest: Vec<usize> = all
                .iter()
                .copied()
                .filter(|t| !members.contains(t))
                .collect();
            let c = best(scores, &rest);
            for &t in members {
                chosen_for[t] = c;
            }
            Fold {
                group: group.clone(),
                trials: members.iter().map(|&t| names[t].clone()).collect(),
                chosen: cands[c].name.clone(),
                held_out: figures(scores, c, members),
                defaults: figures(scores, 0, members),
            }
        })
        .collect();
    let n = names.len().max(1) as f64;
    let mut held_out = [0.0; 3];
    for (t, &c) in chosen_for.iter().enumerate() {
        let f = figures(scores, c, &[t]);
        for k in 0..3 {
            held_out[k] += f[k] / n;
        }
    }
    let fitted = best(scores, &all);
    CrossValidation {
        candidates: cands.iter().map(|c| c.name.clone()).collect(),
        folds,
        held_out,
        defaults: figures(scores, 0, &all),
        fitted: (cands[fitted].name.clone(), figures(scores, fitted, &all)),
    }
}

impl CrossValidation {
    /// The table `eval orientation --cross-validate` prints.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = writeln!(
            s,
            "Cross-validated tuning (leave one group out over {} groups by trial name; {} candidates: the defaults and each tuned parameter halved and doubled; chosen by stride-9d mean total on the other groups)",
            self.folds.len(),
            self.candidates.len()
        );
        let _ = writeln!(
            s,
            "{:<40} {:>6}  {:<28} {:>24} {:>24}",
            "held-out group",
            "trials",
            "chosen by the others",
            "held out: 9D tot/inc, 6D inc",
            "defaults on it"
        );
        let cell = |f: &[f64; 3]| format!("{:.2} / {:.2}, {:.2}", f[0], f[1], f[2]);
        for f in &self.folds {
            let _ = writeln!(
                s,
                "{:<40} {:>6}  {:<28} {:>24} {:>24}",
                f.group,
                f.trials.len(),
                f.chosen,
                cell(&f.held_out),
                cell(&f.defaults)
            );
        }
        let _ = writeln!(
            s,
            "{:<76} {:>24} {:>24}",
            "mean over the trials",
            cell(&self.held_out),
            cell(&self.defaults)
        );
        let _ = writeln!(
            s,
            "Fitted on every trial, the best candidate is {} ({}); the defaults' figure is fitted too (they were chosen on these trials).",
            self.fitted.0,
            cell(&self.fitted.1)
        );
        s
    }

    /// The JSON summary.
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::json;
        let f3 = |f: &[f64; 3]| json!({"total_9d": f[0], "inclination_9d": f[1], "inclination_6d": f[2]});
        json!({
            "method": "leave one group out; groups by trial name without number and take; candidates: the defaults and each tuned parameter halved and doubled; chosen by stride-9d mean total on the other groups",
            "candidates": self.candidates,
            "folds": self.folds.iter().map(|f| json!({
                "group": f.group,
                "trials": f.trials,
                "chosen": f.chosen,
                "held_out": f3(&f.held_out),
                "defaults": f3(&f.defaults),
            })).collect::<Vec<_>>(),
            "held_out": f3(&self.held_out),
            "defaults": f3(&self.defaults),
            "fitted": {"candidate": self.fitted.0, "figures": f3(&self.fitted.1)},
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn groups_are_the_names_without_number_and_take() {
        assert_eq!(group_of("24_disturbed_tapping_A"), "disturbed_tapping");
        assert_eq!(
            group_of("05_undisturbed_slow_rotation_with_breaks_B"),
            "undisturbed_slow_rotation_with_breaks"
        );
        assert_eq!(
            group_of("32_disturbed_attached_magnet_1cm"),
            "disturbed_attached_magnet"
        );
        assert_eq!(group_of("plain"), "plain");
    }

    fn err(total: f64) -> TrialError {
        TrialError {
            total,
            heading: total,
            inclination: total / 2.0,
            samples: 1,
        }
    }

    #[test]
    fn each_group_is_scored_by_what_the_other_groups_chose() {
        // Three groups of one trial each. c1 is best only on "a"; c2 on "b" and "c" together.
        let names: Vec<String> = ["1_a_A", "2_b_A", "3_c_A"].map(String::from).to_vec();
        let cands: Vec<Candidate> = (0..3)
            .map(|k| Candidate {
                name: format!("c{k}"),
                params: FilterParams::default(),
            })
            .collect();
        let s = |v: [f64; 3]| {
            v.map(|x| Scores {
                nine: err(x),
                six: err(x),
            })
            .to_vec()
        };
        let scores = vec![s([2.0, 2.0, 2.0]), s([0.5, 3.0, 3.2]), s([2.6, 1.0, 0.9])];
        let cv = choose(&names, &cands, &scores);
        let fold = |g: &str| cv.folds.iter().find(|f| f.group == g).expect("fold");
        // Held out "a": on b, c the others choose c2 (0.95), which scores 2.6 on "a".
        assert_eq!(fold("a").chosen, "c2");
        assert_eq!(fold("a").held_out[0], 2.6);
        // Held out "b": c2 (1.75) over c1 (1.85); held out "c": c1 (1.75) over c2 (1.8).
        assert_eq!(fold("b").chosen, "c2");
        assert_eq!(fold("c").chosen, "c1");
        assert_eq!(fold("c").held_out[0], 3.2);
        // Fitted on all, c2 (1.5) wins; held out, the choice scores (2.6 + 1.0 + 3.2) / 3,
        // worse than the defaults' 2.0: the fitted lead does not hold.
        assert_eq!(cv.fitted.0, "c2");
        assert!((cv.fitted.1[0] - 1.5).abs() < 1e-12);
        assert!((cv.held_out[0] - 6.8 / 3.0).abs() < 1e-12);
        assert_eq!(cv.defaults[0], 2.0);
        assert_eq!(cv.held_out[1], cv.held_out[0] / 2.0);
    }

    #[test]
    fn the_candidates_are_the_defaults_and_each_parameter_halved_and_doubled() {
        let c = candidates();
        assert_eq!(c[0].name, "defaults");
        assert_eq!(c[0].params, FilterParams::default());
        assert_eq!(c.len(), 1 + 2 * 10 + 1);
        let halved = c
            .iter()
            .find(|c| c.name.starts_with("tau_acc="))
            .expect("tau_acc");
        assert_eq!(halved.params.tau_acc, 0.5 * FilterParams::default().tau_acc);
        assert!(c.iter().any(|c| c.params.tau_bias_motion == 0.0));
    }
}
