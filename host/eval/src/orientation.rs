//! Orientation filters side by side on BROAD: stride 9D/6D (stride-core's fusion) and the peer VQF
//! (the `vqf-rs` crate, default parameters, f64), on the same samples with per-sample `dt`.

use super::metric::{conj, mul, normalize, trial_error, TrialError, Q};
use crate::EvalError;
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use stride_core::fusion::{FilterParams, OrientationFilter};
use stride_core::imu::ImuSample;
use stride_core::math::Vector;
use stride_lab::formats::broad::{read_groups, read_trial, trial_files, Trial, TrialGroups};

/// The filters compared, in report order.
pub const FILTERS: [&str; 4] = ["stride-9d", "stride-6d", "vqf-9d", "vqf-6d"];

/// Whether a filter is 6D (no magnetometer, so no absolute heading).
pub fn is_6d(filter: &str) -> bool {
    filter.ends_with("-6d")
}

/// One orientation estimator fed sample by sample.
pub trait Estimator {
    /// Feeds one sample taken `dt` s after the previous one; returns the sensor-to-ENU estimate.
    fn update(&mut self, gyr: [f64; 3], acc: [f64; 3], mag: Option<[f64; 3]>, dt: f64) -> Q;
}

/// Latency of BROAD's IMU samples behind the reference's time base, s: the `sensor_delay` of
/// [`FilterParams`] for this sensor (a property of the recording, like its sampling rate; the
/// filter's tuning is `FilterParams::default()`). Measured as a sensor characteristic, not by
/// scoring filters: regressing the optical angular rate (from `opt_quat` over ±5 samples) on the
/// gyro and the angular acceleration gives, in every one of the 22 trials, the gyro lagging by
/// 3.8–4.1 ms when its samples are read as point samples (see [`sensor_latency`]); a typical MEMS
/// gyro's low-pass group delay. VQF, run as published, does not compensate it.
pub const BROAD_SENSOR_DELAY_S: f32 = 0.004;

/// The filter parameters for BROAD: the default tuning and BROAD's sensor latency.
pub fn broad_params() -> FilterParams {
    params_with_delay(f64::from(BROAD_SENSOR_DELAY_S))
}

/// The default tuning with a sensor latency of `delay_s`.
fn params_with_delay(delay_s: f64) -> FilterParams {
    FilterParams {
        sensor_delay: delay_s as f32,
        ..FilterParams::default()
    }
}

/// The latency correction every filter is given (`--sensor-delay-ms`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum SensorDelay {
    /// Each trial's own, as its data show ([`sensor_latency`]); none where it cannot be
    /// measured.
    #[default]
    Measured,
    /// The same for every trial, s (`0`: none).
    Fixed(f64),
}

/// How late a trial's gyro samples are against its reference, s, read as point samples at their
/// time stamps: the `sensor_delay` the data show. Per axis `j`, the reference's mean rate over
/// `[t_{i−5}, t_{i+5}]` (from `opt_quat`) is fitted by least squares as
/// `Σ_k A_jk·ḡ_k + b_j + c·α_j`, with `ḡ` the mean of the gyro samples `i−5 … i+4` (centroid
/// `t_i − dt/2`), `A` a scale/misalignment matrix, `b` a bias and `α` the gyro's angular
/// acceleration; a lag `d` makes `c = d + dt/2`. `None` without enough valid samples.
pub fn sensor_latency(trial: &Trial) -> Option<f64> {
    use nalgebra::{SMatrix, SVector};
    const K: usize = 5;
    let dt = 1.0 / trial.sampling_rate;
    if !(dt.is_finite() && dt > 0.0) || trial.len() < 2 * K + 100 {
        return None;
    }
    let mut ata = SMatrix::<f64, 13, 13>::zeros();
    let mut aty = SVector::<f64, 13>::zeros();
    let mut rows = 0usize;
    for i in K..trial.len() - K {
        let (Some(a), Some(b)) = (
            normalize(trial.opt_quat[i - K]),
            normalize(trial.opt_quat[i + K]),
        ) else {
            continue;
        };
        let w = rotation_vector(mul(conj(a), b)).map(|v| v / (2 * K) as f64 / dt);
        let mut g = [0.0; 3];
        for s in &trial.gyr[i - K..i + K] {
            for c in 0..3 {
                g[c] += s[c] / (2 * K) as f64;
            }
        }
        let (g0, g1) = (trial.gyr[i - K], trial.gyr[i + K]);
        if !(w
            .iter()
            .chain(&g)
            .chain(&g0)
            .chain(&g1)
            .all(|v| v.is_finite()))
        {
            continue;
        }
        for j in 0..3 {
            let mut x = SVector::<f64, 13>::zeros();
            for k in 0..3 {
                x[3 * j + k] = g[k];
            }
            x[9 + j] = 1.0;
            x[12] = (g1[j] - g0[j]) / (2 * K) as f64 / dt;
            ata += x * x.transpose();
            aty += x * w[j];
        }
        rows += 1;
    }
    if rows < 100 {
        return None;
    }
    let sol = ata.lu().solve(&aty)?;
    Some(sol[12] - 0.5 * dt).filter(|d| d.is_finite())
}

/// The rotation vector of a unit quaternion, rad.
fn rotation_vector(q: Q) -> [f64; 3] {
    let q = if q[0] < 0.0 { q.map(|v| -v) } else { q };
    let s = (q[1] * q[1] + q[2] * q[2] + q[3] * q[3]).sqrt();
    if s < 1e-12 {
        return [2.0 * q[1], 2.0 * q[2], 2.0 * q[3]];
    }
    let angle = 2.0 * s.atan2(q[0]);
    [q[1] / s * angle, q[2] / s * angle, q[3] / s * angle]
}

/// stride-core's filter.
pub struct Stride {
    f: OrientationFilter,
    use_mag: bool,
}

impl Stride {
    pub fn new(use_mag: bool) -> Self {
        Stride::with_params(broad_params(), use_mag)
    }
    pub fn with_params(params: FilterParams, use_mag: bool) -> Self {
        Stride {
            f: OrientationFilter::new(params),
            use_mag,
        }
    }
    pub fn filter(&self) -> &OrientationFilter {
        &self.f
    }
}

fn v32(a: [f64; 3]) -> [f32; 3] {
    a.map(|v| v as f32)
}

impl Estimator for Stride {
    fn update(&mut self, gyr: [f64; 3], acc: [f64; 3], mag: Option<[f64; 3]>, dt: f64) -> Q {
        let s = ImuSample {
            acc: Vector::from_array(v32(acc)),
            gyr: Vector::from_array(v32(gyr)),
            mag: if self.use_mag {
                mag.map(|m| Vector::from_array(v32(m)))
            } else {
                None
            },
            acc_saturated: false,
            gyr_saturated: false,
        };
        self.f.update(&s, dt as f32);
        self.f.orientation().q.to_array().map(|v| v as f64)
    }
}

/// VQF via `vqf-rs` with its default parameters; with a sensor latency, its estimate is carried
/// that far ahead along the last gyro sample less VQF's bias estimate (body frame) — the
/// correction stride's filter makes itself ([`FilterParams::sensor_delay`]).
pub struct Vqf {
    f: vqf_rs::VQF,
    use_mag: bool,
    delay_s: f64,
}

impl Vqf {
    pub fn new(nominal_dt: f64, use_mag: bool) -> Self {
        Vqf::with_delay(nominal_dt, use_mag, 0.0)
    }
    /// VQF whose estimate is carried `delay_s` ahead.
    pub fn with_delay(nominal_dt: f64, use_mag: bool, delay_s: f64) -> Self {
        Vqf {
            f: vqf_rs::VQF::new(nominal_dt, None, None, None),
            use_mag,
            delay_s,
        }
    }
}

impl Estimator for Vqf {
    fn update(&mut self, gyr: [f64; 3], acc: [f64; 3], mag: Option<[f64; 3]>, dt: f64) -> Q {
        self.f.update_gyr_with_ts(gyr, dt);
        self.f.update_acc(acc);
        let q = if self.use_mag {
            if let Some(m) = mag {
                self.f.update_mag(m);
            }
            self.f.quat_9d()
        } else {
            self.f.quat_6d()
        };
        let q = [q.0, q.1, q.2, q.3];
        if self.delay_s == 0.0 {
            return q;
        }
        let (bias, _) = self.f.bias_estimate();
        let turn = [0, 1, 2].map(|k| (gyr[k] - bias[k]) * self.delay_s);
        mul(q, from_rotation_vector(turn))
    }
}

/// The unit quaternion of a rotation vector, rad.
fn from_rotation_vector(v: [f64; 3]) -> Q {
    let angle = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt();
    if angle < 1e-12 {
        return [1.0, 0.5 * v[0], 0.5 * v[1], 0.5 * v[2]];
    }
    let (s, c) = (0.5 * angle).sin_cos();
    [c, v[0] / angle * s, v[1] / angle * s, v[2] / angle * s]
}

/// A new estimator by name, with BROAD's sensor latency for stride and none for VQF (each as
/// published).
pub fn estimator(filter: &str, nominal_dt: f64) -> Option<Box<dyn Estimator>> {
    Some(match filter {
        "stride-9d" => Box::new(Stride::new(true)),
        "stride-6d" => Box::new(Stride::new(false)),
        "vqf-9d" => Box::new(Vqf::new(nominal_dt, true)),
        "vqf-6d" => Box::new(Vqf::new(nominal_dt, false)),
        _ => return None,
    })
}

/// A new estimator by name, every one given the sensor latency `delay_s`.
pub fn estimator_with_delay(
    filter: &str,
    nominal_dt: f64,
    delay_s: f64,
) -> Option<Box<dyn Estimator>> {
    let stride = |mag| -> Box<dyn Estimator> {
        Box::new(Stride::with_params(params_with_delay(delay_s), mag))
    };
    Some(match filter {
        "stride-9d" => stride(true),
        "stride-6d" => stride(false),
        "vqf-9d" => Box::new(Vqf::with_delay(nominal_dt, true, delay_s)),
        "vqf-6d" => Box::new(Vqf::with_delay(nominal_dt, false, delay_s)),
        _ => return None,
    })
}

/// Runs one filter over a trial, given the sensor latency `delay_s`; one estimate per sample.
pub fn run_filter(filter: &str, trial: &Trial, delay_s: f64) -> Vec<Q> {
    let dt = 1.0 / trial.sampling_rate;
    match estimator_with_delay(filter, dt, delay_s) {
        Some(mut f) => run(f.as_mut(), trial),
        None => vec![[f64::NAN; 4]; trial.len()],
    }
}

/// Runs an estimator over a trial; one estimate per sample.
pub fn run(f: &mut dyn Estimator, trial: &Trial) -> Vec<Q> {
    let dt = 1.0 / trial.sampling_rate;
    (0..trial.len())
        .map(|i| f.update(trial.gyr[i], trial.acc[i], Some(trial.mag[i]), dt))
        .collect()
}

/// Mean of trial errors (unweighted).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mean {
    pub total: f64,
    pub heading: f64,
    pub inclination: f64,
    pub trials: usize,
}

fn mean<'a>(errs: impl Iterator<Item = &'a TrialError>) -> Mean {
    let (mut t, mut h, mut i, mut n) = (0.0, 0.0, 0.0, 0);
    for e in errs {
        t += e.total;
        h += e.heading;
        i += e.inclination;
        n += 1;
    }
    let d = n.max(1) as f64;
    Mean {
        total: t / d,
        heading: h / d,
        inclination: i / d,
        trials: n,
    }
}

/// Filter → trial → error.
pub type Errors = BTreeMap<String, BTreeMap<String, TrialError>>;

/// The evaluation's result.
#[derive(Clone, Debug, Default)]
pub struct Report {
    /// Filter → trial → error, every filter given the latency correction.
    pub trials: Errors,
    /// The same without it.
    pub trials_without_delay: Errors,
    /// Group order and membership, from trials.json.
    pub groups: TrialGroups,
    /// Trial → the sensor latency its data show ([`sensor_latency`]), s.
    pub latency: BTreeMap<String, f64>,
    /// Trial → the latency correction every filter was given, s.
    pub delay: BTreeMap<String, f64>,
    /// What was asked for.
    pub delay_choice: SensorDelay,
}

fn filter_mean(errors: &Errors, filter: &str) -> Mean {
    mean(errors.get(filter).into_iter().flat_map(|t| t.values()))
}

fn filter_group_mean(errors: &Errors, groups: &TrialGroups, filter: &str, group: &str) -> Mean {
    let gs = &groups.trials;
    mean(
        errors
            .get(filter)
            .into_iter()
            .flat_map(|t| t.iter())
            .filter(|(name, _)| gs.get(*name).is_some_and(|g| g.iter().any(|x| x == group)))
            .map(|(_, e)| e),
    )
}

impl Report {
    /// Mean over the trials, with the latency correction.
    pub fn mean(&self, filter: &str) -> Mean {
        filter_mean(&self.trials, filter)
    }
    /// Mean over the trials of `group` that were evaluated, with the latency correction.
    pub fn group_mean(&self, filter: &str, group: &str) -> Mean {
        filter_group_mean(&self.trials, &self.groups, filter, group)
    }
    /// Mean over the trials, without the latency correction.
    pub fn mean_without_delay(&self, filter: &str) -> Mean {
        filter_mean(&self.trials_without_delay, filter)
    }
    /// Mean over the trials of `group`, without the latency correction.
    pub fn group_mean_without_delay(&self, filter: &str, group: &str) -> Mean {
        filter_group_mean(&self.trials_without_delay, &self.groups, filter, group)
    }

    /// The JSON summary: `filters` with the latency correction (today's names), the same
    /// without it in `filters_without_delay`, and the correction used.
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::{json, Map, Value};
        let e3 = |t: f64, h: f64, i: f64| json!({"total": t, "heading": h, "inclination": i});
        let filters = |errors: &Errors| {
            let mut filters = Map::new();
            for f in FILTERS {
                let m = filter_mean(errors, f);
                let mut groups = Map::new();
                for g in &self.groups.groups {
                    let gm = filter_group_mean(errors, &self.groups, f, g);
                    if gm.trials > 0 {
                        groups.insert(g.clone(), e3(gm.total, gm.heading, gm.inclination));
                    }
                }
                let mut trials = Map::new();
                for (name, e) in errors.get(f).into_iter().flatten() {
                    trials.insert(name.clone(), e3(e.total, e.heading, e.inclination));
                }
                filters.insert(
                    f.to_string(),
                    json!({
                        "mean": e3(m.total, m.heading, m.inclination),
                        "groups": Value::Object(groups),
                        "trials": Value::Object(trials),
                    }),
                );
            }
            Value::Object(filters)
        };
        let ms = |m: &BTreeMap<String, f64>| -> Map<String, Value> {
            m.iter().map(|(t, d)| (t.clone(), json!(d * 1e3))).collect()
        };
        let asked = match self.delay_choice {
            SensorDelay::Measured => json!("measured"),
            SensorDelay::Fixed(d) => json!(d * 1e3),
        };
        json!({
            "sensor_latency_ms": {
                "asked": asked,
                "used_per_trial": Value::Object(ms(&self.delay)),
                "estimated_per_trial": Value::Object(ms(&self.latency)),
            },
            "metric": "BROAD: RMSE in degrees over samples with movement and a valid reference; q_err = q_est ⊗ q_ref⁻¹ in the earth frame; unweighted means over trials",
            "note_6d": "6D filters (stride-6d, vqf-6d): total and heading are after removing one constant heading offset per trial (circular mean of the heading error over the scored samples)",
            "note_delay": "filters: every filter given the same latency correction (its estimate carried ahead by the latency along its bias-corrected rate); filters_without_delay: none",
            "filters": filters(&self.trials),
            "filters_without_delay": filters(&self.trials_without_delay),
        })
    }
}

/// Evaluates every trial in `dir` (with `dir/trials.json`), every filter with the latency
/// correction `delay` and without; optionally writes the estimates (with it).
pub fn evaluate(
    dir: &Path,
    write_estimates: Option<&Path>,
    delay: SensorDelay,
) -> Result<Report, EvalError> {
    let groups = read_groups(&dir.join("trials.json"))?;
    let files = trial_files(dir)?;
    if let Some(out) = write_estimates {
        std::fs::create_dir_all(out).map_err(|source| EvalError::Io {
            path: out.to_path_buf(),
            source,
        })?;
    }
    type One = Result<TrialResult, EvalError>;
    let results: Vec<One> =
        crate::parallel::map(&files, |path| evaluate_trial(path, write_estimates, delay));
    let mut report = Report {
        groups,
        delay_choice: delay,
        ..Default::default()
    };
    for r in results {
        let r = r?;
        if let Some(d) = r.latency {
            report.latency.insert(r.trial.clone(), d);
        }
        report.delay.insert(r.trial.clone(), r.delay_s);
        for (f, with, without) in r.errors {
            report
                .trials
                .entry(f.clone())
                .or_default()
                .insert(r.trial.clone(), with);
            report
                .trials_without_delay
                .entry(f)
                .or_default()
                .insert(r.trial.clone(), without);
        }
    }
    Ok(report)
}

/// One trial's result.
struct TrialResult {
    trial: String,
    /// Each filter's error with the latency correction and without.
    errors: Vec<(String, TrialError, TrialError)>,
    /// The sensor latency its data show, s.
    latency: Option<f64>,
    /// The correction given, s.
    delay_s: f64,
}

fn evaluate_trial(
    path: &Path,
    write_estimates: Option<&Path>,
    delay: SensorDelay,
) -> Result<TrialResult, EvalError> {
    let trial = read_trial(path)?;
    let latency = sensor_latency(&trial);
    let delay_s = match delay {
        SensorDelay::Measured => latency.unwrap_or(0.0),
        SensorDelay::Fixed(d) => d,
    };
    let score = |est: &[Q], f: &str| trial_error(est, &trial.opt_quat, &trial.movement, is_6d(f));
    let mut errors = Vec::new();
    for f in FILTERS {
        let est = run_filter(f, &trial, delay_s);
        let without = if delay_s == 0.0 {
            score(&est, f)
        } else {
            score(&run_filter(f, &trial, 0.0), f)
        };
        errors.push((f.to_string(), score(&est, f), without));
        if let Some(dir) = write_estimates {
            let out: PathBuf = dir.join(format!("{}.{f}.csv", trial.name));
            write_csv(&out, &est).map_err(|source| EvalError::Io {
                path: out.clone(),
                source,
            })?;
        }
    }
    Ok(TrialResult {
        trial: trial.name,
        errors,
        latency,
        delay_s,
    })
}

/// Writes a filter's estimate as `w,x,y,z` rows, atomically.
fn write_csv(path: &Path, est: &[Q]) -> std::io::Result<()> {
    stride_lab::atomic::write(path, |w| {
        writeln!(w, "w,x,y,z")?;
        for q in est {
            writeln!(w, "{},{},{},{}", q[0], q[1], q[2], q[3])?;
        }
        Ok(())
    })
}

/// The table printed by `stride eval orientation`.
pub fn table(r: &Report) -> String {
    use std::fmt::Write;
    let mut s = String::new();
    let names: Vec<&String> = r
        .trials
        .values()
        .next()
        .map(|t| t.keys().collect())
        .unwrap_or_default();
    let _ = writeln!(
        s,
        "BROAD orientation RMSE in degrees, total / heading / inclination ({} trials)",
        names.len()
    );
    let _ = writeln!(
        s,
        "6D filters: total and heading after removing one constant heading offset per trial."
    );
    let _ = write!(s, "{:<46}", "trial");
    for f in FILTERS {
        let _ = write!(s, " {f:>20}");
    }
    let _ = writeln!(s);
    let cell = |t: f64, h: f64, i: f64| format!("{t:6.2} {h:6.2} {i:6.2}");
    for n in &names {
        let _ = write!(s, "{n:<46}");
        for f in FILTERS {
            let e = r.trials.get(f).and_then(|t| t.get(*n));
            let c = e.map_or(String::from("—"), |e| {
                cell(e.total, e.heading, e.inclination)
            });
            let _ = write!(s, " {c:>20}");
        }
        let _ = writeln!(s);
    }
    for g in &r.groups.groups {
        if r.group_mean(FILTERS[0], g).trials == 0 {
            continue;
        }
        let _ = write!(s, "{:<46}", format!("[{g}]"));
        for f in FILTERS {
            let m = r.group_mean(f, g);
            let _ = write!(s, " {:>20}", cell(m.total, m.heading, m.inclination));
        }
        let _ = writeln!(s);
    }
    let _ = write!(s, "{:<46}", "mean");
    for f in FILTERS {
        let m = r.mean(f);
        let _ = write!(s, " {:>20}", cell(m.total, m.heading, m.inclination));
    }
    let _ = writeln!(s);
    let delays: Vec<f64> = r.delay.values().map(|d| d * 1e3).collect();
    let given = match r.delay_choice {
        SensorDelay::Measured => {
            let (lo, hi) = range(&delays);
            format!("each trial's own latency as its data show it, {lo:.2}–{hi:.2} ms (none where it cannot be measured)")
        }
        SensorDelay::Fixed(d) => format!("{:.2} ms", d * 1e3),
    };
    let _ = writeln!(
        s,
        "Every filter above is given the same latency correction, its estimate carried ahead along its bias-corrected rate by {given}."
    );
    let _ = writeln!(s, "Without it (0 ms), and the difference it makes:");
    let _ = write!(s, "{:<46}", "");
    for f in FILTERS {
        let _ = write!(s, " {f:>20}");
    }
    let _ = writeln!(s);
    let rows: Vec<(String, Option<&String>)> = r
        .groups
        .groups
        .iter()
        .filter(|g| r.group_mean(FILTERS[0], g).trials > 0)
        .map(|g| (format!("[{g}]"), Some(g)))
        .chain([("mean".to_string(), None)])
        .collect();
    for (label, g) in rows {
        let _ = write!(s, "{label:<46}");
        for f in FILTERS {
            let m = match g {
                Some(g) => r.group_mean_without_delay(f, g),
                None => r.mean_without_delay(f),
            };
            let _ = write!(s, " {:>20}", cell(m.total, m.heading, m.inclination));
        }
        let _ = writeln!(s);
    }
    let _ = write!(s, "{:<46}", "mean, with − without");
    for f in FILTERS {
        let (a, b) = (r.mean(f), r.mean_without_delay(f));
        let _ = write!(
            s,
            " {:>20}",
            cell(
                a.total - b.total,
                a.heading - b.heading,
                a.inclination - b.inclination
            )
        );
    }
    let _ = writeln!(s);
    let lat: Vec<f64> = r.latency.values().map(|d| d * 1e3).collect();
    if !lat.is_empty() {
        let (lo, hi) = range(&lat);
        let _ = writeln!(
            s,
            "Sensor latency the data show (gyro vs reference rate): mean {:.2} ms, {lo:.2}–{hi:.2} ms over {} trials.",
            lat.iter().sum::<f64>() / lat.len() as f64,
            lat.len(),
        );
    }
    s
}

/// The smallest and largest of `v`.
fn range(v: &[f64]) -> (f64, f64) {
    v.iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &d| {
            (a.min(d), b.max(d))
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn axis(a: usize, angle: f64) -> Q {
        let mut q = [(0.5 * angle).cos(), 0.0, 0.0, 0.0];
        q[1 + a] = (0.5 * angle).sin();
        q
    }

    /// A sensor swinging about two axes; its body rate by central differences.
    fn pose(t: f64) -> Q {
        mul(
            axis(2, 1.2 * (2.1 * t).sin()),
            axis(0, 0.8 * (3.3 * t + 0.4).sin()),
        )
    }
    fn body_rate(t: f64) -> [f64; 3] {
        let h = 1e-5;
        rotation_vector(mul(conj(pose(t - 0.5 * h)), pose(t + 0.5 * h))).map(|v| v / h)
    }

    fn synthetic(delay: f64, bias: [f64; 3]) -> Trial {
        let rate = 285.714;
        let n = 5_000;
        let t = |i: usize| i as f64 / rate;
        Trial {
            name: "synthetic".into(),
            gyr: (0..n)
                .map(|i| {
                    let w = body_rate(t(i) - delay);
                    [w[0] + bias[0], w[1] + bias[1], w[2] + bias[2]]
                })
                .collect(),
            acc: vec![[0.0, 0.0, 9.81]; n],
            mag: vec![[0.0, 20.0, -44.0]; n],
            opt_quat: (0..n)
                .map(|i| {
                    if i % 97 == 0 {
                        [f64::NAN; 4]
                    } else {
                        pose(t(i))
                    }
                })
                .collect(),
            movement: vec![true; n],
            sampling_rate: rate,
        }
    }

    #[test]
    fn the_sensor_latency_is_recovered_from_the_reference() {
        for delay in [0.0, 0.004, -0.002] {
            let d = sensor_latency(&synthetic(delay, [0.01, -0.02, 0.005])).unwrap_or(f64::NAN);
            assert!((d - delay).abs() < 2e-4, "{delay} s estimated as {d} s");
        }
        let mut short = synthetic(0.0, [0.0; 3]);
        short.gyr.truncate(50);
        assert_eq!(sensor_latency(&short), None);
    }
}
