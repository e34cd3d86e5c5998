//! Marker-based inverse kinematics, the problem OpenSim's IK tool solves: per frame, the model
//! coordinates `q` that minimise `Σ wᵢ ‖xᵢ(q) − mᵢ‖²` over the model's markers `xᵢ` and the
//! measured ones `mᵢ` of the same name. Damped Gauss–Newton (Levenberg–Marquardt) with
//! central-difference Jacobians, warm-started from the previous frame; clamped coordinates stay
//! within their ranges (OpenSim's IK bounds them too), locked ones at their default values. A
//! marker missing in a frame is left out of that frame.
//!
//! The evaluation uses it for the optical reference on a model the trial's own IK was not
//! solved for, so that reference stands on that model's feet.

use super::kinematics::body_poses;
use super::model::{Model, MotionType, Xform};
use nalgebra::{DMatrix, DVector, Vector3};
use stride_lab::formats::storage::Table;

/// Solver settings.
#[derive(Clone, Debug)]
pub struct MarkerIkSettings {
    /// Weight per marker name; markers not named weigh 1 (OpenSim's IK task default).
    pub weights: Vec<(String, f64)>,
    /// Coordinates held at a value (model units: rad or m) instead of fitted, as a lab locks
    /// those its markers cannot resolve (OpenSim's example locks the subtalar joints).
    pub fixed: Vec<(String, f64)>,
    /// Gauss–Newton iterations per frame (the first frame gets ten times as many: it starts
    /// from the default pose).
    pub max_iterations: usize,
    /// Convergence: the largest coordinate step, rad or m.
    pub step_tolerance: f64,
}

impl Default for MarkerIkSettings {
    fn default() -> Self {
        Self {
            weights: Vec::new(),
            fixed: Vec::new(),
            max_iterations: 50,
            step_tolerance: 1e-7,
        }
    }
}

impl MarkerIkSettings {
    /// Settings from marker weights and held values as a user gives them (a trial's `[ik]`
    /// tables, the command line): held rotations in degrees, translations in metres. Also
    /// returns the held coordinates `model` does not have, left out.
    pub fn from_user<'a>(
        model: &Model,
        weights: impl IntoIterator<Item = (&'a String, &'a f64)>,
        fixed: impl IntoIterator<Item = (&'a String, &'a f64)>,
    ) -> (Self, Vec<String>) {
        let mut unknown = Vec::new();
        let mut held = Vec::new();
        for (name, &v) in fixed {
            match model.coordinate_index(name) {
                Some(c) if model.coordinates[c].motion == MotionType::Rotational => {
                    held.push((name.clone(), v.to_radians()))
                }
                Some(_) => held.push((name.clone(), v)),
                None => unknown.push(name.clone()),
            }
        }
        let settings = Self {
            weights: weights.into_iter().map(|(n, w)| (n.clone(), *w)).collect(),
            fixed: held,
            ..Default::default()
        };
        (settings, unknown)
    }
}

/// What went wrong.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MarkerIkError {
    #[error("the model and the marker data share only {0} markers; IK needs at least 4")]
    TooFewMarkers(usize),
    #[error("frame {frame} ({time:.3} s) sees only {seen} of the shared markers: the IK needs at least 4 to start from")]
    FrameTooSparse {
        frame: usize,
        time: f64,
        seen: usize,
    },
    #[error("no coordinate {0} in the model to hold")]
    UnknownCoordinate(String),
    #[error("marker data: {0} times but {1} frames")]
    Shape(usize, usize),
}

/// The solution: coordinates per frame (an OpenSim `.mot`-style table, rotations in degrees)
/// and how well the markers fit.
#[derive(Clone, Debug)]
pub struct MarkerIkSolution {
    pub table: Table,
    /// The markers used (in both the model and the data).
    pub markers: Vec<String>,
    /// The model's markers the data lack, and the data's markers the model lacks.
    pub unmatched: Vec<String>,
    /// Per frame: weighted RMS and largest marker error, m, and the worst marker's name (NaN
    /// in a held frame).
    pub rms_m: Vec<f64>,
    pub max_m: Vec<(f64, String)>,
    /// Frames that saw fewer than four of the shared markers and hold the previous frame's
    /// pose.
    pub held_frames: Vec<usize>,
}

impl MarkerIkSolution {
    /// Over the frames solved (held ones aside): the RMS of the frames' weighted marker
    /// errors, m, and the largest single marker error with its marker's name.
    pub fn summary(&self) -> (f64, f64, &str) {
        let solved: Vec<f64> = self
            .rms_m
            .iter()
            .copied()
            .filter(|e| e.is_finite())
            .collect();
        let rms = (solved.iter().map(|e| e * e).sum::<f64>() / solved.len().max(1) as f64).sqrt();
        let (worst, name) =
            self.max_m
                .iter()
                .filter(|(e, _)| e.is_finite())
                .fold(
                    (0.0, ""),
                    |w, (e, m)| if *e > w.0 { (*e, m.as_str()) } else { w },
                );
        (rms, worst, name)
    }
}

/// Solves the IK of `frames` (`frames[k][m]`: data marker `names[m]` at `times[k]`, metres in
/// ground; `None` where it was not seen).
pub fn solve(
    model: &Model,
    names: &[String],
    times: &[f64],
    frames: &[Vec<Option<Vector3<f64>>>],
    settings: &MarkerIkSettings,
) -> Result<MarkerIkSolution, MarkerIkError> {
    if times.len() != frames.len() {
        return Err(MarkerIkError::Shape(times.len(), frames.len()));
    }
    // (model marker, data column, weight) for every shared name.
    let pairs: Vec<(usize, usize, f64)> = model
        .markers
        .iter()
        .enumerate()
        .filter_map(|(i, m)| {
            let col = names.iter().position(|n| *n == m.name)?;
            let w = settings
                .weights
                .iter()
                .find(|(n, _)| *n == m.name)
                .map_or(1.0, |(_, w)| *w);
            (w > 0.0).then_some((i, col, w))
        })
        .collect();
    if pairs.len() < 4 {
        return Err(MarkerIkError::TooFewMarkers(pairs.len()));
    }
    let mut unmatched: Vec<String> = model
        .markers
        .iter()
        .filter(|m| !names.contains(&m.name))
        .map(|m| m.name.clone())
        .collect();
    unmatched.extend(names.iter().filter(|n| model.marker(n).is_none()).cloned());
    let mut q = model.default_q();
    let mut held = vec![false; q.len()];
    for (name, v) in &settings.fixed {
        let c = model
            .coordinate_index(name)
            .ok_or_else(|| MarkerIkError::UnknownCoordinate(name.clone()))?;
        q[c] = *v;
        held[c] = true;
    }
    let free: Vec<usize> = (0..model.coordinates.len())
        .filter(|&c| !model.coordinates[c].locked && !held[c])
        .collect();
    let mut poses: Vec<Xform> = Vec::new();
    let mut rows = Vec::with_capacity(frames.len());
    let (mut rms_m, mut max_m) = (Vec::new(), Vec::new());
    let mut held_frames = Vec::new();
    for (k, frame) in frames.iter().enumerate() {
        let seen: Vec<(usize, Vector3<f64>, f64)> = pairs
            .iter()
            .filter_map(|&(i, col, w)| frame.get(col).copied().flatten().map(|m| (i, m, w)))
            .filter(|(_, m, _)| m.iter().all(|v| v.is_finite()))
            .collect();
        if seen.len() < 4 {
            // Too few markers to pose the model: the first frame has no pose to hold, a later
            // one holds the previous frame's (reported, not hidden).
            let Some(last) = rows.last().cloned() else {
                return Err(MarkerIkError::FrameTooSparse {
                    frame: k,
                    time: times[k],
                    seen: seen.len(),
                });
            };
            held_frames.push(k);
            rms_m.push(f64::NAN);
            max_m.push((f64::NAN, String::new()));
            rows.push(last);
            continue;
        }
        if k == 0 {
            place_root(model, &seen, &mut q, &mut poses);
        }
        let iterations = if k == 0 {
            10 * settings.max_iterations
        } else {
            settings.max_iterations
        };
        fit_frame(
            model, &free, &seen, &mut q, &mut poses, iterations, settings,
        );
        let (rms, worst, name) = errors(model, &seen, &q, &mut poses);
        rms_m.push(rms);
        max_m.push((worst, model.markers[name].name.clone()));
        rows.push(model.in_file_units(&q));
    }
    Ok(MarkerIkSolution {
        table: Table {
            name: "Coordinates".into(),
            in_degrees: true,
            labels: model.coordinates.iter().map(|c| c.name.clone()).collect(),
            time: times.to_vec(),
            rows,
        },
        markers: pairs
            .iter()
            .map(|&(i, _, _)| model.markers[i].name.clone())
            .collect(),
        unmatched,
        rms_m,
        max_m,
        held_frames,
    })
}

/// Markers placed on a model's bodies from data, as OpenSim's marker placer does from a static
/// trial, here over a motion: each `(name, body)` of `assign` at the mean, over the frames that
/// see it, of its measured position in that body's frame as the pose `q[k]` of frame `k` puts
/// the body. `frames[k][m]` is data marker `names[m]`; markers never seen are left out.
pub fn place_markers(
    model: &Model,
    assign: &[(String, usize)],
    names: &[String],
    frames: &[Vec<Option<Vector3<f64>>>],
    q: &[Vec<f64>],
) -> Vec<super::model::Marker> {
    let mut sums = vec![(Vector3::zeros(), 0usize); assign.len()];
    let mut poses = Vec::new();
    for (frame, qk) in frames.iter().zip(q) {
        body_poses(model, qk, &mut poses);
        for ((name, body), (sum, n)) in assign.iter().zip(sums.iter_mut()) {
            let Some(col) = names.iter().position(|m| m == name) else {
                continue;
            };
            if let Some(x) = frame.get(col).copied().flatten() {
                *sum += poses[*body].inverse().apply(&x);
                *n += 1;
            }
        }
    }
    assign
        .iter()
        .zip(sums)
        .filter(|(_, (_, n))| *n > 0)
        .map(|((name, body), (sum, n))| super::model::Marker {
            name: name.clone(),
            body: *body,
            location: sum / n as f64,
        })
        .collect()
}

fn marker_position(model: &Model, poses: &[Xform], i: usize) -> Vector3<f64> {
    let m = &model.markers[i];
    poses[m.body].apply(&m.location)
}

/// Moves the root joint's translations (where it has them along ground's axes) so the markers'
/// weighted centroid meets the data's: the first frame then starts near its solution.
fn place_root(
    model: &Model,
    seen: &[(usize, Vector3<f64>, f64)],
    q: &mut [f64],
    poses: &mut Vec<Xform>,
) {
    let Some(axes) = super::model::root_translation_axes(model) else {
        return;
    };
    body_poses(model, q, poses);
    let total: f64 = seen.iter().map(|s| s.2).sum();
    let offset: Vector3<f64> = seen
        .iter()
        .map(|&(i, m, w)| (m - marker_position(model, poses, i)) * w)
        .sum::<Vector3<f64>>()
        / total;
    for (k, c) in axes.iter().enumerate() {
        if let Some(&c) = c.as_ref().filter(|&&c| !model.coordinates[c].locked) {
            q[c] += offset[k];
        }
    }
}

fn cost(model: &Model, seen: &[(usize, Vector3<f64>, f64)], poses: &[Xform]) -> f64 {
    seen.iter()
        .map(|&(i, m, w)| w * (marker_position(model, poses, i) - m).norm_squared())
        .sum()
}

fn clamp(model: &Model, q: &mut [f64]) {
    for (v, c) in q.iter_mut().zip(&model.coordinates) {
        if c.clamped && c.range[0] <= c.range[1] {
            *v = v.clamp(c.range[0], c.range[1]);
        }
    }
}

#[allow(clippy::too_many_arguments)]
fn fit_frame(
    model: &Model,
    free: &[usize],
    seen: &[(usize, Vector3<f64>, f64)],
    q: &mut [f64],
    poses: &mut Vec<Xform>,
    iterations: usize,
    settings: &MarkerIkSettings,
) {
    let (n, m) = (free.len(), 3 * seen.len());
    let h = 1e-6;
    let mut jac = DMatrix::<f64>::zeros(m, n);
    let mut r = DVector::<f64>::zeros(m);
    let mut lambda = 1e-3;
    body_poses(model, q, poses);
    let mut current = cost(model, seen, poses);
    let mut trial = q.to_vec();
    for _ in 0..iterations {
        // Residuals (weighted) and their Jacobian by central differences.
        for (row, &(i, target, w)) in seen.iter().enumerate() {
            let e = (marker_position(model, poses, i) - target) * w.sqrt();
            r.fixed_rows_mut::<3>(3 * row).copy_from(&e);
        }
        for (col, &c) in free.iter().enumerate() {
            let q0 = q[c];
            q[c] = q0 + h;
            body_poses(model, q, poses);
            let plus: Vec<Vector3<f64>> = seen
                .iter()
                .map(|s| marker_position(model, poses, s.0))
                .collect();
            q[c] = q0 - h;
            body_poses(model, q, poses);
            for (row, s) in seen.iter().enumerate() {
                let d = (plus[row] - marker_position(model, poses, s.0)) * (s.2.sqrt() / (2.0 * h));
                jac.fixed_view_mut::<3, 1>(3 * row, col).copy_from(&d);
            }
            q[c] = q0;
        }
        let jtj = jac.transpose() * &jac;
        let jtr = jac.transpose() * &r;
        // Levenberg–Marquardt: raise the damping until a step lowers the cost.
        let mut accepted = None;
        for _ in 0..12 {
            let mut a = jtj.clone();
            for d in 0..n {
                a[(d, d)] += lambda * (jtj[(d, d)] + 1e-9);
            }
            let Some(chol) = a.cholesky() else {
                lambda *= 10.0;
                continue;
            };
            let step = chol.solve(&(-&jtr));
            trial.copy_from_slice(q);
            for (col, &c) in free.iter().enumerate() {
                trial[c] += step[col];
            }
            clamp(model, &mut trial);
            body_poses(model, &trial, poses);
            let c_new = cost(model, seen, poses);
            if c_new <= current {
                let moved = free
                    .iter()
                    .map(|&c| (trial[c] - q[c]).abs())
                    .fold(0.0, f64::max);
                accepted = Some((c_new, moved));
                break;
            }
            lambda *= 10.0;
        }
        let Some((c_new, moved)) = accepted else {
            body_poses(model, q, poses);
            break;
        };
        q.copy_from_slice(&trial);
        current = c_new;
        lambda = (lambda * 0.1).max(1e-9);
        if moved < settings.step_tolerance {
            break;
        }
    }
    body_poses(model, q, poses);
}

/// Weighted RMS and largest marker error, and the worst marker (model index).
fn errors(
    model: &Model,
    seen: &[(usize, Vector3<f64>, f64)],
    q: &[f64],
    poses: &mut Vec<Xform>,
) -> (f64, f64, usize) {
    body_poses(model, q, poses);
    let total: f64 = seen.iter().map(|s| s.2).sum();
    let mut worst = (0.0, seen[0].0);
    let mut sum = 0.0;
    for &(i, target, w) in seen {
        let e = (marker_position(model, poses, i) - target).norm();
        sum += w * e * e;
        if e > worst.0 {
            worst = (e, i);
        }
    }
    ((sum / total).sqrt(), worst.0, worst.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::{lower_limb, Subject};
    use crate::model::Marker;

    /// The built-in model with markers on its bodies (three per body, off its axes).
    fn marked() -> Model {
        let mut model = lower_limb(&Subject::new(1.75, 70.0));
        let offsets = [
            Vector3::new(0.05, 0.02, 0.03),
            Vector3::new(-0.04, -0.08, 0.05),
            Vector3::new(0.02, -0.15, -0.06),
        ];
        for b in 1..model.bodies.len() {
            for (k, o) in offsets.iter().enumerate() {
                model.markers.push(Marker {
                    name: format!("{}_{k}", model.bodies[b].name),
                    body: b,
                    location: *o,
                });
            }
        }
        model
    }

    fn observe(model: &Model, q: &[f64]) -> (Vec<String>, Vec<Option<Vector3<f64>>>) {
        let mut poses = Vec::new();
        body_poses(model, q, &mut poses);
        let names = model.markers.iter().map(|m| m.name.clone()).collect();
        let frame = (0..model.markers.len())
            .map(|i| Some(marker_position(model, &poses, i)))
            .collect();
        (names, frame)
    }

    #[test]
    fn recovers_the_pose_that_made_the_markers() {
        let model = marked();
        let mut truth = model.default_q();
        let set = |q: &mut Vec<f64>, name: &str, v: f64| {
            let c = model.coordinate_index(name).expect(name);
            q[c] = v;
        };
        set(&mut truth, "pelvis_tx", 1.2);
        set(&mut truth, "pelvis_tz", -0.3);
        set(&mut truth, "pelvis_rotation", 0.2);
        set(&mut truth, "hip_flexion_r", 0.4);
        set(&mut truth, "knee_angle_r", -0.6);
        set(&mut truth, "hip_adduction_l", -0.1);
        set(&mut truth, "ankle_angle_l", 0.15);
        let (names, frame) = observe(&model, &truth);
        // Two frames: the second a small step on, warm-started from the first.
        let mut second = truth.clone();
        set(&mut second, "hip_flexion_r", 0.45);
        let (_, frame2) = observe(&model, &second);
        let sol = solve(
            &model,
            &names,
            &[0.0, 0.01],
            &[frame, frame2],
            &MarkerIkSettings::default(),
        )
        .expect("solves");
        for (row, q) in sol.table.rows.iter().zip([&truth, &second]) {
            for (c, coord) in model.coordinates.iter().enumerate() {
                let want = if coord.motion == MotionType::Rotational {
                    q[c].to_degrees()
                } else {
                    q[c]
                };
                assert!(
                    (row[c] - want).abs() < 1e-3,
                    "{}: {} vs {want}",
                    coord.name,
                    row[c]
                );
            }
        }
        assert!(sol.rms_m.iter().all(|&e| e < 1e-6), "{:?}", sol.rms_m);
    }

    #[test]
    fn markers_placed_from_poses_sit_where_they_were_made() {
        // Markers made on the model in two poses, placed back from those poses, land at their
        // own locations; one never seen is left out.
        let model = marked();
        let mut q2 = model.default_q();
        q2[model.coordinate_index("knee_angle_r").expect("knee")] = -0.5;
        let poses = [model.default_q(), q2];
        let (names, f1) = observe(&model, &poses[0]);
        let (_, f2) = observe(&model, &poses[1]);
        let mut assign: Vec<(String, usize)> = model
            .markers
            .iter()
            .map(|m| (m.name.clone(), m.body))
            .collect();
        assign.push(("unseen".into(), 1));
        let placed = place_markers(&model, &assign, &names, &[f1, f2], &poses);
        assert_eq!(placed.len(), model.markers.len());
        for (p, m) in placed.iter().zip(&model.markers) {
            assert_eq!((p.name.as_str(), p.body), (m.name.as_str(), m.body));
            assert!((p.location - m.location).norm() < 1e-9, "{}", m.name);
        }
    }

    #[test]
    fn a_missing_marker_is_left_out_and_too_few_is_an_error() {
        let model = marked();
        let (names, mut frame) = observe(&model, &model.default_q());
        frame[0] = None;
        let sol = solve(
            &model,
            &names,
            &[0.0],
            &[frame.clone()],
            &Default::default(),
        )
        .expect("one marker missing");
        assert!(sol.rms_m[0] < 1e-6);
        let full = frame.clone();
        for f in frame.iter_mut().skip(3) {
            *f = None;
        }
        // A later frame that sees too few holds the pose before it; a first one cannot.
        let sol = solve(
            &model,
            &names,
            &[0.0, 0.01],
            &[full, frame.clone()],
            &Default::default(),
        )
        .expect("holds");
        assert_eq!(sol.held_frames, vec![1]);
        assert_eq!(sol.table.rows[1], sol.table.rows[0]);
        assert!(sol.rms_m[1].is_nan() && sol.summary().0 < 1e-6);
        assert!(matches!(
            solve(&model, &names, &[0.0], &[frame], &Default::default()),
            Err(MarkerIkError::FrameTooSparse {
                frame: 0,
                seen: 2,
                ..
            })
        ));
        let other: Vec<String> = names.iter().map(|n| format!("x{n}")).collect();
        let (_, frame) = observe(&model, &model.default_q());
        assert_eq!(
            solve(&model, &other, &[0.0], &[frame], &Default::default()).err(),
            Some(MarkerIkError::TooFewMarkers(0))
        );
    }
}
