//! `stride eval imu --opensense <folder>`: stride's orientation fit against OpenSense's on an
//! OpenSense folder — its Xsens exports and settings (`XsensDataReaderSettings`, `IMUPlacer`,
//! `IMUInverseKinematicsTool`), on the model the placer names — done as OpenSense does it, so
//! that the two fits differ only in how they solve:
//!
//! - the sensors' orientations turned into OpenSim's ground by `sensor_to_opensim_rotations`
//!   (space-fixed XYZ) and the heading correction (the base IMU's heading axis turned about
//!   ground Y onto ground X in the calibration frame);
//! - the calibration on the first frame, with the model in its default pose (each IMU's offset
//!   `R_body(q₀)ᵀ·R_sensor(0)`);
//! - per frame of the IK's time range, the coordinates that best match every IMU's orientation
//!   (stride's Gauss–Newton fit, [`stride_host::kinetics::orientation_ik`], all IMUs weighted
//!   alike); the pelvis translation held, as OpenSense holds it.
//!
//! Compared with OpenSense's results where the folder has them (`reference/IKResults`: the
//! coordinates, and the orientation errors per IMU), and timed: the fit alone, one thread.

use crate::EvalError;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use std::path::{Path, PathBuf};
use std::time::Instant;
use stride_core::body::{Segment, SEGMENT_COUNT};
use stride_host::imu_import::segment_of_frame;
use stride_host::kinetics::mapping::{Mapping, Target};
use stride_host::kinetics::orientation_ik::{IkSettings, OrientationIk};
use stride_lab::formats::imu::{xsens_folder, ImuSeries};
use stride_lab::formats::storage::Table;
use stride_msk::model::{Model, MotionType};
use stride_msk::opensense::{ImuIkSettings, PlacerSettings, XsensMappings};

/// One coordinate of stride's fit against OpenSense's.
#[derive(Clone, Debug, PartialEq)]
pub struct CoordinateAgreement {
    pub name: String,
    /// RMS of the difference over the window, degrees (rotations, a whole turn apart counted
    /// as equal) or metres.
    pub rms: f64,
    /// Mean difference, stride − OpenSense.
    pub mean: f64,
    pub rotational: bool,
}

/// One IMU's orientation error (the angle between its measured orientation and the one the
/// fitted model gives it), mean over the window, degrees.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuError {
    /// The model frame (`pelvis_imu`).
    pub imu: String,
    pub stride_deg: f64,
    /// OpenSense's, from its `_orientationErrors.sto`.
    pub opensense_deg: Option<f64>,
}

/// The evaluation's figures.
#[derive(Clone, Debug)]
pub struct OpenSenseReport {
    pub folder: PathBuf,
    /// The model file.
    pub model: PathBuf,
    /// The IK's time range, s, and the frames in it.
    pub window: (f64, f64),
    pub frames: usize,
    /// The heading correction, degrees about ground Y.
    pub heading_deg: f64,
    /// stride's coordinates over the window (OpenSim `.mot` layout, degrees).
    pub coordinates: Table,
    /// Against OpenSense's, where the folder has them.
    pub agreement: Vec<CoordinateAgreement>,
    pub imu_errors: Vec<ImuError>,
    /// stride's fit of the window, wall clock, s.
    pub stride_s: f64,
    /// OpenSense's IK of the same window as the folder's `timings.json` records it, s.
    pub opensense_s: Option<f64>,
    /// Where the reference came from, and what was assumed.
    pub notes: Vec<String>,
}

/// The folder's OpenSim settings documents, by their root element.
struct Settings {
    mappings: XsensMappings,
    placer: PlacerSettings,
    /// The IK tool's time range.
    window: Option<(f64, f64)>,
}

fn problem(folder: &Path, message: impl Into<String>) -> EvalError {
    EvalError::ImuReference {
        folder: folder.to_path_buf(),
        message: message.into(),
    }
}

fn settings(folder: &Path) -> Result<Settings, EvalError> {
    let entries = std::fs::read_dir(folder).map_err(|source| EvalError::Folder {
        path: folder.to_path_buf(),
        source,
    })?;
    let mut xml: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("xml")))
        .collect();
    xml.sort();
    let holds = |p: &Path, tag: &str| {
        std::fs::read_to_string(p).is_ok_and(|s| s.contains(&format!("<{tag}")))
    };
    let find = |tag: &str| {
        xml.iter()
            .find(|p| holds(p, tag))
            .cloned()
            .ok_or_else(|| problem(folder, format!("no .xml holding <{tag}>")))
    };
    let mappings = XsensMappings::from_file(&find("XsensDataReaderSettings")?)?;
    let placer = PlacerSettings::from_file(&find("IMUPlacer")?)?;
    let window = match xml.iter().find(|p| holds(p, "IMUInverseKinematicsTool")) {
        Some(p) => ImuIkSettings::from_file(p)?.time_range,
        None => None,
    };
    Ok(Settings {
        mappings,
        placer,
        window,
    })
}

fn quat(q: [f64; 4]) -> UnitQuaternion<f64> {
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// Runs the evaluation on `folder`; `model` overrides the placer's model file.
pub fn evaluate_opensense(
    folder: &Path,
    model: Option<&Path>,
) -> Result<OpenSenseReport, EvalError> {
    let s = settings(folder)?;
    let model_path =
        match model {
            Some(m) => m.to_path_buf(),
            None => s.placer.model_file.clone().ok_or_else(|| {
                problem(folder, "the IMUPlacer names no <model_file>; give --model")
            })?,
        };
    let model = Model::from_file(&model_path)?;
    let data_dir = [folder.join("IMUData"), folder.to_path_buf()]
        .into_iter()
        .find(|d| d.is_dir() && xsens_folder::read(d, Some(&s.mappings.trial_prefix)).is_ok())
        .unwrap_or_else(|| folder.join("IMUData"));
    let series = xsens_folder::read(&data_dir, Some(&s.mappings.trial_prefix))?;
    let mut notes = Vec::new();
    // Each mapped IMU's samples, its model frame and body.
    struct Imu<'a> {
        frame: String,
        body: usize,
        segment: Segment,
        series: &'a ImuSeries,
    }
    let mut imus: Vec<Imu> = Vec::new();
    for (name, frame) in &s.mappings.sensors {
        let id = name.trim_start_matches('_');
        let Some(series) = series.iter().find(|x| x.sensor == id) else {
            return Err(problem(
                folder,
                format!("no export for sensor {name} ({frame})"),
            ));
        };
        let body_name = frame.strip_suffix("_imu").unwrap_or(frame);
        let body = model.body_index(body_name).ok_or_else(|| {
            problem(
                folder,
                format!("{frame}: model {} has no body '{body_name}'", model.name),
            )
        })?;
        let segment = segment_of_frame(frame)
            .ok_or_else(|| problem(folder, format!("{frame}: no stride segment stands for it")))?;
        if imus.iter().any(|i| i.segment == segment) {
            return Err(problem(
                folder,
                format!("two IMUs on the {}", segment.name()),
            ));
        }
        if series.orientation.is_none() {
            return Err(problem(
                folder,
                format!("sensor {name}: no orientation columns"),
            ));
        }
        imus.push(Imu {
            frame: frame.clone(),
            body,
            segment,
            series,
        });
    }
    // OpenSim's older reader: row k of every file is the same instant, up to the shortest.
    let rows = imus
        .iter()
        .map(|i| i.series.time_s.len())
        .min()
        .unwrap_or(0);
    let rate = imus[0].series.rate_hz;
    if imus.iter().any(|i| (i.series.rate_hz - rate).abs() > 1e-9) {
        return Err(problem(folder, "the IMUs run at different rates"));
    }
    let longest = imus
        .iter()
        .map(|i| i.series.time_s.len())
        .max()
        .unwrap_or(0);
    if longest > rows {
        notes.push(format!(
            "the exports differ in length ({rows}–{longest} rows): read up to the shortest, row by row, as OpenSim's reader did before 4.6"
        ));
    }
    let (t0, t1) = s.window.unwrap_or((0.0, (rows - 1) as f64 / rate));
    let window: Vec<usize> = (0..rows)
        .filter(|&k| {
            let t = k as f64 / rate;
            t >= t0 - 1e-9 && t <= t1 + 1e-9
        })
        .collect();
    if window.is_empty() {
        return Err(problem(
            folder,
            format!("no frame in the time range {t0}–{t1} s"),
        ));
    }
    // Into ground: sensor_to_opensim (space-fixed XYZ: Rz·Ry·Rx), then the heading.
    let to_opensim = s.placer.to_opensim();
    // OpenSense's heading correction: the angle between the base body's X axis in ground
    // (default pose) and the base IMU's heading axis in the calibration frame, from their dot
    // product, signed by their cross product's Y (OpenSenseUtilities::computeHeadingCorrection;
    // the axis is not levelled first, so a tilted IMU axis shifts it).
    let mut poses0 = Vec::new();
    stride_msk::kinematics::body_poses(&model, &model.default_q(), &mut poses0);
    let heading_deg = match (&s.placer.base_imu, s.placer.heading_axis) {
        (base, Some(axis)) if !base.is_empty() => {
            let i = imus
                .iter()
                .find(|i| i.frame == *base)
                .ok_or_else(|| problem(folder, format!("the base IMU {base} is not mapped")))?;
            let q0 = to_opensim
                * quat(
                    i.series
                        .orientation
                        .as_ref()
                        .map_or([1.0, 0.0, 0.0, 0.0], |o| o[0]),
                );
            let mut v = Vector3::zeros();
            v[axis.index] = axis.sign;
            let h = q0 * v;
            let x = poses0[i.body].rot * Vector3::x();
            let angle = x.dot(&h).clamp(-1.0, 1.0).acos();
            let sign = if x.cross(&h).y > 0.0 { -1.0 } else { 1.0 };
            (sign * angle).to_degrees()
        }
        _ => 0.0,
    };
    // As OpenSense: the heading correction turns the calibration frame only (where each IMU's
    // offset on its body is found); the IK then fits the data as they are, so the model's
    // pelvis turns with the subject's heading in the lab.
    let heading = UnitQuaternion::from_axis_angle(&Vector3::y_axis(), heading_deg.to_radians());
    let ground = |i: &Imu, k: usize, turn: &UnitQuaternion<f64>| -> Matrix3<f64> {
        let q = i
            .series
            .orientation
            .as_ref()
            .map_or([1.0, 0.0, 0.0, 0.0], |o| o[k]);
        *(turn * to_opensim * quat(q)).to_rotation_matrix().matrix()
    };
    let measured_with = |k: usize, turn: &UnitQuaternion<f64>| -> Vec<Matrix3<f64>> {
        let mut m = vec![Matrix3::identity(); SEGMENT_COUNT];
        for i in &imus {
            m[i.segment.index()] = ground(i, k, turn);
        }
        m
    };
    let measured_at = |k: usize| measured_with(k, &UnitQuaternion::identity());
    let mapping = Mapping {
        targets: imus
            .iter()
            .map(|i| Target {
                segment: i.segment,
                body: i.body,
                weight: 1.0,
                segment_in_body: None,
            })
            .collect(),
    };
    // The calibration: the first frame, the model in its default pose.
    let calibration = measured_with(0, &heading);
    // OpenSense's objective: every IMU's squared orientation error, nothing else (no pull
    // towards the previous frame, which the hub's fit keeps for coordinates sensors see
    // poorly).
    // Converged to a millionth of a radian, as OpenSim's IK solver's default accuracy (1e-6).
    let settings = IkSettings {
        hold_subtalar: false,
        smoothness: 0.0,
        tolerance: 1e-6,
        ..IkSettings::default()
    };
    let start = Instant::now();
    let mut ik = OrientationIk::new(&model, mapping, &calibration, settings);
    let mut q = model.default_q();
    let mut rows_out = Vec::with_capacity(window.len());
    let mut errors = vec![0.0; imus.len()];
    for (n, &k) in window.iter().enumerate() {
        let measured = measured_at(k);
        // The first frame starts from the default pose: let it converge.
        let passes = if n == 0 { 20 } else { 1 };
        let mut fit = ik.solve(&model, &measured, &mut q);
        for _ in 1..passes {
            if fit.iterations < settings.max_iterations {
                break;
            }
            fit = ik.solve(&model, &measured, &mut q);
        }
        for (e, f) in errors.iter_mut().zip(&fit.per_target) {
            *e += f;
        }
        rows_out.push(q.clone());
    }
    let stride_s = start.elapsed().as_secs_f64();
    let coordinates = Table {
        name: "stride orientation fit".into(),
        in_degrees: true,
        labels: model.coordinates.iter().map(|c| c.name.clone()).collect(),
        time: window.iter().map(|&k| k as f64 / rate).collect(),
        rows: rows_out.iter().map(|q| model.in_file_units(q)).collect(),
    };
    let stride_errors: Vec<f64> = errors
        .iter()
        .map(|e| (e / window.len() as f64).to_degrees())
        .collect();
    let reference_dir = folder.join("reference/IKResults");
    let (agreement, opensense_errors) = if reference_dir.is_dir() {
        notes.push(format!("OpenSense's results: {}", reference_dir.display()));
        compare(&reference_dir, &coordinates, &model, &ik.fitted)?
    } else {
        notes.push(format!(
            "no OpenSense results to compare with ({} is absent)",
            reference_dir.display()
        ));
        (Vec::new(), Vec::new())
    };
    let imu_errors = imus
        .iter()
        .zip(&stride_errors)
        .map(|(i, &e)| ImuError {
            imu: i.frame.clone(),
            stride_deg: e,
            opensense_deg: opensense_errors
                .iter()
                .find(|(name, _)| *name == i.frame)
                .map(|(_, v)| *v),
        })
        .collect();
    let opensense_s = opensense_timing(&folder.join("reference/timings.json"));
    if opensense_s.is_some() {
        notes.push("OpenSense's time: the fastest of its IK runs on this window as reference/timings.json records them (OpenSim 4.6, one core)".into());
    }
    Ok(OpenSenseReport {
        folder: folder.to_path_buf(),
        model: model_path,
        window: (t0, t1),
        frames: window.len(),
        heading_deg,
        coordinates,
        agreement,
        imu_errors,
        stride_s,
        opensense_s,
        notes,
    })
}

/// The coordinates' agreement, and OpenSense's mean orientation error per IMU (degrees).
type Compared = (Vec<CoordinateAgreement>, Vec<(String, f64)>);

/// stride's coordinates against OpenSense's `.mot` in `dir`, and OpenSense's mean orientation
/// error per IMU from its `_orientationErrors.sto` (degrees).
fn compare(
    dir: &Path,
    ours: &Table,
    model: &Model,
    fitted: &[usize],
) -> Result<Compared, EvalError> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(dir)
        .map_err(|source| EvalError::Folder {
            path: dir.to_path_buf(),
            source,
        })?
        .flatten()
        .map(|e| e.path())
        .collect();
    files.sort();
    let ik = files
        .iter()
        .find(|p| p.extension().is_some_and(|e| e == "mot"))
        .ok_or_else(|| problem(dir, "no .mot of OpenSense's IK"))?;
    let reference = Table::read(ik)?;
    let mut agreement = Vec::new();
    // The coordinates the fit moves (unlocked rotations on the IMUs' chains), and those that
    // follow them (a coupled coordinate such as Rajagopal's knee_angle_r_beta): the others
    // (arms without an IMU, locked joints, the held translation) carry no information.
    let moved: Vec<usize> = (0..model.coordinates.len())
        .filter(|c| {
            fitted.contains(c)
                || ours
                    .rows
                    .windows(2)
                    .any(|w| (w[0][*c] - w[1][*c]).abs() > 1e-9)
        })
        .collect();
    for (c, coord) in model.coordinates.iter().enumerate() {
        if !moved.contains(&c) {
            continue;
        }
        let Some(rc) = reference.column(&coord.name) else {
            continue;
        };
        let rotational = coord.motion == MotionType::Rotational;
        let (mut ss, mut sum, mut n) = (0.0, 0.0, 0usize);
        for (t, row) in ours.time.iter().zip(&ours.rows) {
            let k = crate::kinetics::sampling::nearest(&reference.time, *t);
            if (reference.time[k] - t).abs() > 1e-6 {
                continue;
            }
            let mut d = row[c] - reference.rows[k][rc];
            if rotational {
                d = (d + 180.0).rem_euclid(360.0) - 180.0;
            }
            ss += d * d;
            sum += d;
            n += 1;
        }
        if n > 0 {
            agreement.push(CoordinateAgreement {
                name: coord.name.clone(),
                rms: (ss / n as f64).sqrt(),
                mean: sum / n as f64,
                rotational,
            });
        }
    }
    let errors = match files
        .iter()
        .find(|p| p.to_string_lossy().ends_with("_orientationErrors.sto"))
    {
        Some(p) => {
            let t = Table::read(p)?;
            let mut out = Vec::new();
            for (c, label) in t.labels.iter().enumerate() {
                let values = t.column_values(c);
                let mean = values.iter().sum::<f64>() / values.len().max(1) as f64;
                out.push((label.clone(), mean.to_degrees()));
            }
            out
        }
        None => Vec::new(),
    };
    Ok((agreement, errors))
}

/// `ik_example_window.wall_s_min` of a timings file, where there is one.
fn opensense_timing(path: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(path).ok()?;
    let v: serde_json::Value = serde_json::from_str(&text).ok()?;
    v.get("ik_example_window")?.get("wall_s_min")?.as_f64()
}
