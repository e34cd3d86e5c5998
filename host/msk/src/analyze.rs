//! The whole analysis of a trial: OpenSim's coordinate processing, kinematics and muscle geometry,
//! inverse dynamics and muscle recruitment, frame-parallel over threads.

use super::dynamics::{inverse_dynamics, BodyLoad, IdWork};
use super::error::OsimError;
use super::external::ExternalLoads;
use super::function::CubicSpline;
use super::kinematics::{body_poses, geometry, Geometry, GeometryWork};
use super::model::{CoordinateActuator, Model, MotionType, Xform};
use super::osim::xml::{line_of, parse_document, read_text};
use super::recruit::{Actuator, ConeForm, Layout, Recruiter};
use std::path::Path;
use std::time::Instant;
use stride_lab::formats::storage::{coordinate_label, Table};
use stride_lab::signal::{lowpass_iir, pad, quintic_derivatives};

/// Coordinates, speeds and accelerations at the analysed frames (model coordinate order, SI).
#[derive(Clone, Debug)]
pub struct Motion {
    pub times: Vec<f64>,
    pub q: Vec<Vec<f64>>,
    pub u: Vec<Vec<f64>>,
    pub a: Vec<Vec<f64>>,
}

/// OpenSim's processing of a coordinates file for ID/SO (see [`stride_lab::signal`]): degrees to
/// radians for rotational coordinates if `inDegrees=yes`, optional padding + zero-phase low-pass,
/// quintic-spline derivatives; frames are the samples in `[start, end]`.
/// Coordinates missing from the file take their default value (as OpenSim does), with a warning.
pub fn coordinates_motion(
    model: &Model,
    table: &Table,
    file: &Path,
    lowpass_hz: Option<f64>,
    start: Option<f64>,
    end: Option<f64>,
    warnings: &mut Vec<String>,
) -> Result<Motion, OsimError> {
    let n = table.time.len();
    if n < 2 {
        return Err(OsimError::new(file, None, "needs at least 2 rows"));
    }
    // Uniform time grid (resampled with natural cubic splines if it is not; OpenSim resamples too).
    let (t0, t1) = (table.time[0], table.time[n - 1]);
    let dt_mean = (t1 - t0) / (n - 1) as f64;
    let uniform = table
        .time
        .windows(2)
        .all(|w| ((w[1] - w[0]) - dt_mean).abs() <= 1e-3 * dt_mean);
    let (times, cols): (Vec<f64>, Vec<Vec<f64>>) = if uniform {
        (
            table.time.clone(),
            (0..table.labels.len())
                .map(|c| table.column_values(c))
                .collect(),
        )
    } else {
        let dt = table
            .time
            .windows(2)
            .map(|w| w[1] - w[0])
            .fold(f64::INFINITY, f64::min);
        let m = ((t1 - t0) / dt).floor() as usize + 1;
        if m > 1_000_000 {
            return Err(OsimError::new(
                file,
                None,
                "time steps too uneven to resample",
            ));
        }
        warnings.push(format!(
            "{}: non-uniform sampling, resampled at {dt} s",
            file.display()
        ));
        let ts: Vec<f64> = (0..m).map(|i| t0 + i as f64 * dt).collect();
        let mut cols = Vec::new();
        for c in 0..table.labels.len() {
            let s = CubicSpline::natural(table.time.clone(), table.column_values(c)).map_err(
                |source| OsimError::Spline {
                    file: file.to_path_buf(),
                    line: None,
                    context: String::new(),
                    source,
                },
            )?;
            cols.push(ts.iter().map(|&t| s.eval(t).0).collect());
        }
        (ts, cols)
    };
    let n = times.len();
    let dt = (times[n - 1] - times[0]) / (n - 1) as f64;
    if let Some(fc) = lowpass_hz {
        if !(fc > 0.0 && fc.is_finite()) {
            return Err(OsimError::new(
                file,
                None,
                format!("low-pass cut-off {fc} Hz must be positive"),
            ));
        }
    }
    let padn = if lowpass_hz.is_some() { n / 2 } else { 0 };
    let nc = model.coordinates.len();
    let frames: Vec<usize> = (0..n)
        .filter(|&i| {
            start.is_none_or(|s| times[i] >= s - 1e-9) && end.is_none_or(|e| times[i] <= e + 1e-9)
        })
        .collect();
    if frames.is_empty() {
        return Err(OsimError::new(
            file,
            None,
            format!(
                "no samples between {:?} and {:?} s (file covers {} to {} s)",
                start,
                end,
                times[0],
                times[n - 1]
            ),
        ));
    }
    let mut q = vec![vec![0.0; nc]; frames.len()];
    let mut u = q.clone();
    let mut a = q.clone();
    for (ci, c) in model.coordinates.iter().enumerate() {
        let col = table
            .labels
            .iter()
            .position(|l| coordinate_label(l) == c.name);
        let Some(col) = col else {
            warnings.push(format!(
                "{}: no column for coordinate {}; using its default value {}",
                file.display(),
                c.name,
                c.default_value
            ));
            for qf in q.iter_mut() {
                qf[ci] = c.default_value;
            }
            continue;
        };
        let scale = if table.in_degrees && c.motion == MotionType::Rotational {
            std::f64::consts::PI / 180.0
        } else {
            1.0
        };
        let x: Vec<f64> = cols[col].iter().map(|v| v * scale).collect();
        if x.iter().any(|v| !v.is_finite()) {
            return Err(OsimError::new(
                file,
                None,
                format!("column {} has non-finite values", table.labels[col]),
            ));
        }
        let y = match lowpass_hz {
            Some(fc) => lowpass_iir(&pad(&x, padn), dt, fc),
            None => x,
        };
        let (d1, d2) = quintic_derivatives(&y, dt);
        for (f, &i) in frames.iter().enumerate() {
            q[f][ci] = y[i + padn];
            u[f][ci] = d1[i + padn];
            a[f][ci] = d2[i + padn];
        }
    }
    Ok(Motion {
        times: frames.iter().map(|&i| times[i]).collect(),
        q,
        u,
        a,
    })
}

/// Reads the CoordinateActuators of an OpenSim ForceSet file (residual or reserve actuators).
pub fn read_coordinate_actuators(
    path: &Path,
    model: &Model,
) -> Result<Vec<CoordinateActuator>, OsimError> {
    let src = read_text(path)?;
    let doc = parse_document(&src, path)?;
    let line = |n: roxmltree::Node| Some(line_of(&doc, n));
    let set = doc
        .descendants()
        .find(|n| n.has_tag_name("ForceSet"))
        .ok_or_else(|| OsimError::new(path, None, "no <ForceSet>"))?;
    let objects = set
        .children()
        .find(|c| c.has_tag_name("objects"))
        .ok_or_else(|| OsimError::new(path, line(set), "<ForceSet> has no <objects>"))?;
    let get = |n: roxmltree::Node, t: &str| {
        n.children()
            .find(|c| c.has_tag_name(t))
            .and_then(|c| c.text())
            .map(str::trim)
            .unwrap_or("")
            .to_string()
    };
    let mut out = Vec::new();
    for f in objects.children().filter(|c| c.is_element()) {
        if !f.has_tag_name("CoordinateActuator") {
            return Err(OsimError::new(
                path,
                line(f),
                format!(
                    "unsupported actuator <{}> (only CoordinateActuator)",
                    f.tag_name().name()
                ),
            ));
        }
        let name = f.attribute("name").unwrap_or("").to_string();
        let cn = get(f, "coordinate");
        let coord = model
            .coordinate_index(cn.rsplit('/').next().unwrap_or(""))
            .ok_or_else(|| {
                OsimError::new(
                    path,
                    line(f),
                    format!("{name}: the model has no coordinate '{cn}'"),
                )
            })?;
        let num = |t: &str, d: f64| -> Result<f64, OsimError> {
            let s = get(f, t);
            if s.is_empty() {
                return Ok(d);
            }
            stride_lab::formats::number::parse_f64(&s).ok_or_else(|| {
                OsimError::new(
                    path,
                    line(f),
                    format!("{name}: <{t}> '{s}' is not a number"),
                )
            })
        };
        let (optimal_force, min_control, max_control) = (
            num("optimal_force", 1.0)?,
            num("min_control", f64::NEG_INFINITY)?,
            num("max_control", f64::INFINITY)?,
        );
        out.push(CoordinateActuator {
            name,
            coord,
            optimal_force,
            min_control,
            max_control,
        });
    }
    Ok(out)
}

#[derive(Clone, Debug)]
pub struct AnalyzeOptions {
    pub exponent: u32,
    /// Overrides the muscles' min_control.
    pub min_activation: Option<f64>,
    /// Forces are activation × max isometric force (OpenSim's `use_muscle_physiology = false`).
    pub constant_strength: bool,
    pub threads: usize,
    /// Skip muscle recruitment (inverse dynamics only).
    pub recruit: bool,
    /// How the p = 3 criterion is written as cones.
    pub cone: ConeForm,
}

impl Default for AnalyzeOptions {
    fn default() -> Self {
        Self {
            exponent: 3,
            min_activation: None,
            constant_strength: true,
            threads: 1,
            recruit: true,
            cone: ConeForm::Power,
        }
    }
}

/// Summed wall time of each stage over all frames (seconds).
#[derive(Clone, Debug, Default)]
pub struct StageTimes {
    pub kinematics: f64,
    pub inverse_dynamics: f64,
    pub recruitment: f64,
}

#[derive(Clone, Debug)]
pub struct Results {
    pub times: Vec<f64>,
    /// Per frame, model coordinate order.
    pub tau: Vec<Vec<f64>>,
    pub geometry: Vec<Geometry>,
    /// Muscles then coordinate actuators.
    pub actuator_names: Vec<String>,
    pub actuator_strength: Vec<f64>,
    pub activations: Vec<Vec<f64>>,
    pub failures: Vec<(f64, String)>,
    pub stage: StageTimes,
    pub total_s: f64,
    pub solver_iterations: u64,
}

/// The layout of the recruitment problem: rows for the unlocked coordinates with an actuator.
pub fn recruitment_layout(
    model: &Model,
    extra: &[CoordinateActuator],
    opts: &AnalyzeOptions,
    warnings: &mut Vec<String>,
) -> (Layout, Vec<Option<usize>>, Vec<CoordinateActuator>) {
    let nc = model.coordinates.len();
    let mut acts: Vec<CoordinateActuator> = model.actuators.clone();
    acts.extend_from_slice(extra);
    let mut has = vec![false; nc];
    for m in &model.muscles {
        for &c in &m.spanned {
            has[c] = true;
        }
    }
    for a in &acts {
        has[a.coord] = true;
    }
    let mut row_of = vec![None; nc];
    let mut n_rows = 0;
    for c in 0..nc {
        if model.coordinates[c].locked {
            continue;
        }
        if has[c] {
            row_of[c] = Some(n_rows);
            n_rows += 1;
        } else {
            warnings.push(format!(
                "coordinate {} has no muscle or actuator: its generalised force is left unbalanced",
                model.coordinates[c].name
            ));
        }
    }
    let mut actuators = Vec::new();
    for m in &model.muscles {
        actuators.push(Actuator {
            name: m.name.clone(),
            coords: m.spanned.iter().filter_map(|&c| row_of[c]).collect(),
            lower: opts.min_activation.unwrap_or(m.min_control),
            upper: m.max_control.min(1.0),
            weight: 1.0,
            exponent: None,
        });
    }
    for a in &acts {
        actuators.push(Actuator {
            name: a.name.clone(),
            coords: row_of[a.coord].into_iter().collect(),
            lower: a.min_control,
            upper: a.max_control,
            weight: 1.0,
            exponent: None,
        });
    }
    (
        Layout {
            n_rows,
            actuators,
            exponent: opts.exponent,
            cone: opts.cone,
        },
        row_of,
        acts,
    )
}

struct FrameOut {
    tau: Vec<f64>,
    geometry: Geometry,
    activations: Vec<f64>,
    failure: Option<String>,
    iterations: u32,
}

/// Runs the analysis over all frames of `motion`.
pub fn analyze(
    model: &Model,
    motion: &Motion,
    loads: Option<&ExternalLoads>,
    extra_actuators: &[CoordinateActuator],
    opts: &AnalyzeOptions,
    warnings: &mut Vec<String>,
) -> Result<Results, String> {
    let start = Instant::now();
    let (layout, row_of, acts) = recruitment_layout(model, extra_actuators, opts, warnings);
    if !opts.constant_strength {
        warnings.push("force-length-velocity muscle physiology is not modelled yet: muscle strengths are their max isometric forces (as --constant-strength)".into());
    }
    if let Some(l) = loads {
        warnings.extend(l.uncovered(&motion.times));
    }
    let nf = motion.times.len();
    let threads = opts.threads.clamp(1, nf.max(1));
    let chunk = nf.div_ceil(threads);
    let nm = model.muscles.len();
    let run_chunk = |lo: usize, hi: usize| -> (Vec<FrameOut>, StageTimes, Option<String>) {
        let mut times = StageTimes::default();
        let mut gw = GeometryWork::default();
        let mut idw = IdWork::default();
        let mut poses: Vec<Xform> = Vec::new();
        let mut body_loads: Vec<BodyLoad> = Vec::new();
        let mut recruiter: Option<Recruiter> = None;
        let mut out = Vec::with_capacity(hi - lo);
        let mut coeff: Vec<Vec<f64>> = layout
            .actuators
            .iter()
            .map(|a| vec![0.0; a.coords.len()])
            .collect();
        let mut rhs = vec![0.0; layout.n_rows];
        for f in lo..hi {
            let (q, u, a) = (&motion.q[f], &motion.u[f], &motion.a[f]);
            let t0 = Instant::now();
            let mut g = Geometry::default();
            geometry(model, q, &mut gw, &mut g);
            let t1 = Instant::now();
            body_loads.clear();
            if let Some(l) = loads {
                body_poses(model, q, &mut poses);
                l.at(motion.times[f], &poses, &mut body_loads);
            }
            let mut tau = Vec::new();
            inverse_dynamics(model, q, u, a, &body_loads, &mut idw, &mut tau);
            let t2 = Instant::now();
            let mut activations = Vec::new();
            let mut failure = None;
            let mut iterations = 0;
            if opts.recruit {
                for (i, m) in model.muscles.iter().enumerate() {
                    let strength = m.max_isometric_force;
                    let mut k = 0;
                    for (pos, &c) in m.spanned.iter().enumerate() {
                        if row_of[c].is_some() {
                            coeff[i][k] = g.moment_arms[i][pos] * strength;
                            k += 1;
                        }
                    }
                }
                for (j, act) in acts.iter().enumerate() {
                    if !coeff[nm + j].is_empty() {
                        coeff[nm + j][0] = act.optimal_force;
                    }
                }
                for (c, r) in row_of.iter().enumerate() {
                    if let Some(r) = r {
                        rhs[*r] = tau[c];
                    }
                }
                if recruiter.is_none() {
                    match Recruiter::new(layout.clone(), &coeff, &rhs) {
                        Ok(r) => recruiter = Some(r),
                        Err(e) => return (out, times, Some(e)),
                    }
                }
                if let Some(r) = recruiter.as_mut() {
                    match r.solve(&coeff, &rhs) {
                        Ok(s) => {
                            if !s.ok {
                                failure = Some(s.status.clone());
                            }
                            activations = s.activations;
                            iterations = r.last_iterations;
                        }
                        Err(e) => return (out, times, Some(e)),
                    }
                }
            }
            let t3 = Instant::now();
            times.kinematics += (t1 - t0).as_secs_f64();
            times.inverse_dynamics += (t2 - t1).as_secs_f64();
            times.recruitment += (t3 - t2).as_secs_f64();
            out.push(FrameOut {
                tau,
                geometry: g,
                activations,
                failure,
                iterations,
            });
        }
        (out, times, None)
    };
    let parts: Vec<(Vec<FrameOut>, StageTimes, Option<String>)> = if threads == 1 {
        vec![run_chunk(0, nf)]
    } else {
        std::thread::scope(|s| {
            let hs: Vec<_> = (0..threads)
                .map(|t| {
                    let (lo, hi) = (t * chunk, ((t + 1) * chunk).min(nf));
                    let rc = &run_chunk;
                    s.spawn(move || rc(lo, hi))
                })
                .collect();
            hs.into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| {
                        (
                            Vec::new(),
                            StageTimes::default(),
                            Some("a worker thread panicked".into()),
                        )
                    })
                })
                .collect()
        })
    };
    let mut res = Results {
        times: motion.times.clone(),
        tau: Vec::with_capacity(nf),
        geometry: Vec::with_capacity(nf),
        actuator_names: layout.actuators.iter().map(|a| a.name.clone()).collect(),
        actuator_strength: model
            .muscles
            .iter()
            .map(|m| m.max_isometric_force)
            .chain(acts.iter().map(|a| a.optimal_force))
            .collect(),
        activations: Vec::with_capacity(nf),
        failures: Vec::new(),
        stage: StageTimes::default(),
        total_s: 0.0,
        solver_iterations: 0,
    };
    for (frames, st, err) in parts {
        if let Some(e) = err {
            return Err(e);
        }
        res.stage.kinematics += st.kinematics;
        res.stage.inverse_dynamics += st.inverse_dynamics;
        res.stage.recruitment += st.recruitment;
        for fo in frames {
            if let Some(fail) = fo.failure {
                res.failures.push((motion.times[res.tau.len()], fail));
            }
            res.solver_iterations += fo.iterations as u64;
            res.tau.push(fo.tau);
            res.geometry.push(fo.geometry);
            res.activations.push(fo.activations);
        }
    }
    res.total_s = start.elapsed().as_secs_f64();
    Ok(res)
}
