//! The optical reference's kinematics (OMC) on the evaluation's model, as `--reference-ik`
//! says: the trial's IK (on the model it was solved for, or by coordinate name on another),
//! stride's marker IK on the model's own markers, or stride's marker IK with the trial's
//! markers first placed on the model's bodies from the trial's IK pose.

use super::choices::{ReferenceIk, STRIDE_IK_MIN_MARKERS};
use super::imu_run::registered_mapping;
use super::model::ModelSetup;
use super::sampling::nearest;
use super::segment_pose::segment_poses;
use crate::trial::LoadedTrial;
use crate::EvalError;
use std::path::PathBuf;
use stride_host::kinetics::mapping::Mapping;
use stride_host::kinetics::KineticsOptions;
use stride_lab::formats::storage::Table;
use stride_lab::marker_set::SegmentMarkers;
use stride_msk::model::{Model, MotionType};

/// The optical reference's coordinates and where they come from.
pub(crate) struct ReferenceKinematics {
    pub table: Table,
    /// The file they were read from, or the marker file stride's IK solved.
    pub path: PathBuf,
    /// Whether they were solved for this model.
    pub own: bool,
    /// Said in the report.
    pub source: String,
}

/// The reference's kinematics as `choice` says ([`ReferenceIk`]).
pub(crate) fn reference_kinematics(
    trial: &LoadedTrial,
    setup: &ModelSetup,
    choice: ReferenceIk,
    opts: &KineticsOptions,
    warnings: &mut Vec<String>,
) -> Result<ReferenceKinematics, EvalError> {
    let (spec, spec_path, markers) = (&trial.spec, &trial.path, &trial.markers);
    let (model, model_name, trial_model) = (&setup.model, setup.name.as_str(), setup.trial_model);
    let markers_path = spec.markers_path();
    let shared = model
        .markers
        .iter()
        .filter(|m| markers.index(&m.name).is_some())
        .count();
    let ik_path = spec.ik_path();
    let assign = marker_bodies(&trial.segments, model);
    let placeable = ik_path.is_some() && assign.len() >= STRIDE_IK_MIN_MARKERS;
    let source = match choice {
        ReferenceIk::Trial => ReferenceIk::Trial,
        ReferenceIk::Stride => ReferenceIk::Stride,
        ReferenceIk::Placed => ReferenceIk::Placed,
        ReferenceIk::Segments => ReferenceIk::Segments,
        ReferenceIk::Auto if trial_model && ik_path.is_some() => ReferenceIk::Trial,
        ReferenceIk::Auto if shared >= STRIDE_IK_MIN_MARKERS => ReferenceIk::Stride,
        ReferenceIk::Auto if placeable => ReferenceIk::Placed,
        ReferenceIk::Auto if ik_path.is_none() && assign.len() >= STRIDE_IK_MIN_MARKERS => {
            ReferenceIk::Segments
        }
        ReferenceIk::Auto => ReferenceIk::Trial,
    };
    let trial_ik = || -> Result<(PathBuf, Table), EvalError> {
        let path = ik_path.clone().ok_or_else(|| EvalError::NoReferenceIk {
            trial: spec_path.clone(),
            model: model_name.to_string(),
            min: STRIDE_IK_MIN_MARKERS,
            shared,
        })?;
        let table = Table::read(&path)?;
        Ok((path, table))
    };
    if source == ReferenceIk::Trial {
        let (path, table) = trial_ik()?;
        let source = if trial_model {
            format!("the trial's IK {}", path.display())
        } else {
            format!(
                "the trial's IK {} taken by coordinate name (solved for another model; {model_name} carries {shared} of the trial's markers)",
                path.display()
            )
        };
        return Ok(ReferenceKinematics {
            table,
            path,
            own: trial_model,
            source,
        });
    }
    // stride's marker IK: on the model's own markers, or on the trial's markers placed on the
    // model's bodies from the trial's IK pose (coordinates by name).
    let placed_model;
    // The frames the IK solves: all, or (from the rebuilt segments) those they cover, the
    // longest stretch in which every marker they use is seen.
    let mut solved: Option<Vec<usize>> = None;
    let (ik_model, how) = if source == ReferenceIk::Placed {
        let (path, table) = trial_ik()?;
        let q = poses_at(model, &table, &markers.time);
        let seen: Vec<usize> = (0..q.len()).filter(|&k| q[k].is_some()).collect();
        if seen.is_empty() {
            return Err(EvalError::IkOutsideMarkers {
                ik: path,
                markers: markers_path,
                model: model_name.to_string(),
            });
        }
        placed_model = with_placed_markers(model, &assign, markers, &seen, &q);
        let cols: Vec<Option<usize>> = model
            .coordinates
            .iter()
            .map(|c| table.column(&c.name))
            .collect();
        let flipped: Vec<&str> = sign_conventions(model, &table, &cols)
            .iter()
            .zip(&model.coordinates)
            .filter(|(s, _)| **s < 0.0)
            .map(|(_, c)| c.name.as_str())
            .collect();
        let signs = if flipped.is_empty() {
            String::new()
        } else {
            format!(
                "; {} taken with the opposite sign, their values lying outside the model's range",
                flipped.join(", ")
            )
        };
        (
            &placed_model,
            format!(
                "the trial's markers placed on its bodies from the pose of the trial's IK {} ({} frames{signs})",
                path.display(),
                seen.len()
            ),
        )
    } else if source == ReferenceIk::Segments {
        let mapping = registered_mapping(trial, model, opts, warnings)?;
        let q = segment_poses(model, &mapping, &trial.motion, &markers.time);
        let seen: Vec<usize> = (0..q.len()).filter(|&k| q[k].is_some()).collect();
        if seen.is_empty() || assign.len() < STRIDE_IK_MIN_MARKERS {
            return Err(EvalError::NoReferenceIk {
                trial: spec_path.clone(),
                model: model_name.to_string(),
                min: STRIDE_IK_MIN_MARKERS,
                shared: shared.max(assign.len()),
            });
        }
        placed_model = with_placed_markers(model, &assign, markers, &seen, &q);
        solved = Some(seen.clone());
        (
            &placed_model,
            format!(
                "the trial's markers placed on its bodies from the pose of the segments rebuilt from the markers ({} frames)",
                seen.len()
            ),
        )
    } else {
        (model, "its own markers".to_string())
    };
    let (settings, unknown) =
        stride_msk::ik::MarkerIkSettings::from_user(model, &spec.ik.weights, &spec.ik.fixed);
    for name in unknown {
        warnings.push(format!(
            "{}: ik.fixed.{name}: {model_name} has no such coordinate; left free",
            spec_path.display()
        ));
    }
    let (times, frames): (Vec<f64>, Vec<_>) = match &solved {
        Some(keep) => keep
            .iter()
            .map(|&k| (markers.time[k], markers.frames[k].clone()))
            .unzip(),
        None => (markers.time.clone(), markers.frames.clone()),
    };
    let sol = stride_msk::ik::solve(ik_model, &markers.names, &times, &frames, &settings).map_err(
        |source| EvalError::MarkerIk {
            markers: markers_path.clone(),
            model: model_name.to_string(),
            source,
        },
    )?;
    let (rms, worst, worst_name) = sol.summary();
    let source = format!(
        "stride's marker IK of {} on {model_name} ({how}): {} markers, {} frames ({} held: too few markers), marker error RMS {:.1} mm, worst {:.1} mm ({worst_name})",
        markers_path.display(),
        sol.markers.len(),
        sol.rms_m.len(),
        sol.held_frames.len(),
        rms * 1e3,
        worst * 1e3,
    );
    Ok(ReferenceKinematics {
        table: sol.table,
        path: markers_path,
        own: true,
        source,
    })
}

/// `model` with the trial's markers `assign` names placed on its bodies from the poses `q`
/// of the marker frames `seen` ([`stride_msk::ik::place_markers`]).
fn with_placed_markers(
    model: &Model,
    assign: &[(String, usize)],
    markers: &stride_lab::formats::trc::Markers,
    seen: &[usize],
    q: &[Option<Vec<f64>>],
) -> Model {
    let mut m = model.clone();
    m.markers = stride_msk::ik::place_markers(
        model,
        assign,
        &markers.names,
        &seen
            .iter()
            .map(|&k| markers.frames[k].clone())
            .collect::<Vec<_>>(),
        &seen
            .iter()
            .filter_map(|&k| q[k].clone())
            .collect::<Vec<_>>(),
    );
    m
}

/// The trial's markers of the pelvis, trunk, thighs, shanks and feet (its `[segments]`) with
/// the model body each belongs to ([`Mapping::default_for`]); the head's and arms' are left
/// out (the gait models carry them on no body that follows them).
fn marker_bodies(segments: &SegmentMarkers, model: &Model) -> Vec<(String, usize)> {
    use stride_core::body::Segment;
    let Ok(mapping) = Mapping::default_for(model) else {
        return Vec::new();
    };
    let keys = [
        ("pelvis", Segment::Pelvis),
        ("trunk", Segment::Sternum),
        ("right_thigh", Segment::RightUpperLeg),
        ("right_shank", Segment::RightLowerLeg),
        ("right_foot", Segment::RightFoot),
        ("left_thigh", Segment::LeftUpperLeg),
        ("left_shank", Segment::LeftLowerLeg),
        ("left_foot", Segment::LeftFoot),
    ];
    let mut out: Vec<(String, usize)> = Vec::new();
    for (key, segment) in keys {
        let Some(t) = mapping.targets.iter().find(|t| t.segment == segment) else {
            continue;
        };
        for name in &segments.segment_names(key) {
            if !out.iter().any(|(n, _)| n == name) {
                out.push((name.clone(), t.body));
            }
        }
    }
    out
}

/// The model's coordinates per time of `times`, from an IK table's row at that time (within
/// half a row's spacing; coordinates by name, others at their defaults); None where it has no
/// row.
fn poses_at(model: &Model, table: &Table, times: &[f64]) -> Vec<Option<Vec<f64>>> {
    let half = if table.time.len() > 1 {
        0.5 * (table.time[table.time.len() - 1] - table.time[0]) / (table.time.len() - 1) as f64
    } else {
        0.0
    };
    let cols: Vec<Option<usize>> = model
        .coordinates
        .iter()
        .map(|c| table.column(&c.name))
        .collect();
    let signs = sign_conventions(model, table, &cols);
    times
        .iter()
        .map(|&t| {
            if table.time.is_empty() {
                return None;
            }
            let r = nearest(&table.time, t);
            if (table.time[r] - t).abs() > half + 1e-9 {
                return None;
            }
            let mut q = model.default_q();
            for (c, col) in cols.iter().enumerate() {
                if let Some(col) = col {
                    let v = table.rows[r][*col] * signs[c];
                    q[c] = if table.in_degrees
                        && model.coordinates[c].motion == MotionType::Rotational
                    {
                        v.to_radians()
                    } else {
                        v
                    };
                }
            }
            Some(q)
        })
        .collect()
}

/// Per model coordinate, the sign that brings an IK table's column into the model's
/// convention: −1 for a rotational coordinate whose values lie mostly outside the model's
/// range while their negatives lie inside (gait2392 flexes the knee negative, Rajagopal's
/// models positive), else 1.
fn sign_conventions(model: &Model, table: &Table, cols: &[Option<usize>]) -> Vec<f64> {
    model
        .coordinates
        .iter()
        .zip(cols)
        .map(|(c, col)| {
            let Some(col) = col else { return 1.0 };
            if c.motion != MotionType::Rotational || table.rows.is_empty() {
                return 1.0;
            }
            let [lo, hi] = c.range;
            let slack = 5f64.to_radians();
            let inside = |sign: f64| {
                table
                    .rows
                    .iter()
                    .filter(|row| {
                        let v = row[*col] * sign;
                        let v = if table.in_degrees { v.to_radians() } else { v };
                        v >= lo - slack && v <= hi + slack
                    })
                    .count() as f64
                    / table.rows.len() as f64
            };
            if inside(1.0) < 0.5 && inside(-1.0) > 0.9 {
                -1.0
            } else {
                1.0
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ik_poses_are_taken_at_the_nearest_row_within_half_a_step() {
        let model = stride_msk::builtin::lower_limb(&stride_msk::builtin::Subject::new(1.8, 75.0));
        let knee = model.coordinate_index("knee_angle_r").expect("knee");
        let tx = model.coordinate_index("pelvis_tx").expect("tx");
        let table = Table {
            name: "ik".into(),
            in_degrees: true,
            labels: vec![
                "knee_angle_r".into(),
                "pelvis_tx".into(),
                "not_a_coordinate".into(),
            ],
            time: vec![0.0, 0.1],
            rows: vec![vec![-30.0, 1.0, 5.0], vec![-60.0, 1.5, 5.0]],
        };
        let q = poses_at(&model, &table, &[0.0, 0.04, 0.08, 0.3]);
        let at = |k: usize| q[k].as_ref().expect("a pose");
        assert!((at(0)[knee] - (-30.0f64).to_radians()).abs() < 1e-12);
        assert_eq!(at(0)[tx], 1.0, "translations stay in metres");
        assert!((at(1)[knee] - (-30.0f64).to_radians()).abs() < 1e-12);
        assert!((at(2)[knee] - (-60.0f64).to_radians()).abs() < 1e-12);
        assert!(q[3].is_none(), "0.3 s is past the table");
    }

    #[test]
    fn an_ik_flexing_the_knee_the_other_way_is_taken_with_the_models_sign() {
        // The built-in model flexes its knee negative, as gait2392; an IK from a model that
        // flexes it positive (Rajagopal's, range 0–120°) has values outside that range whose
        // negatives lie inside: they are negated. The hip, inside its range either way, keeps
        // its sign.
        let model = stride_msk::builtin::lower_limb(&stride_msk::builtin::Subject::new(1.8, 75.0));
        let knee = model.coordinate_index("knee_angle_r").expect("knee");
        let hip = model.coordinate_index("hip_flexion_r").expect("hip");
        let table = Table {
            name: "ik".into(),
            in_degrees: true,
            labels: vec!["knee_angle_r".into(), "hip_flexion_r".into()],
            time: vec![0.0, 0.1, 0.2],
            rows: vec![vec![5.0, 20.0], vec![40.0, 0.0], vec![65.0, -10.0]],
        };
        let q = poses_at(&model, &table, &[0.0, 0.2]);
        let at = |k: usize| q[k].as_ref().expect("a pose");
        assert!((at(0)[knee] - (-5.0f64).to_radians()).abs() < 1e-12);
        assert!((at(1)[knee] - (-65.0f64).to_radians()).abs() < 1e-12);
        assert!((at(0)[hip] - 20.0f64.to_radians()).abs() < 1e-12);
        assert!((at(1)[hip] - (-10.0f64).to_radians()).abs() < 1e-12);
    }
}
