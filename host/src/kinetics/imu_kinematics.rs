//! Model kinematics from the hub's calibrated frames: the N-pose registration, the orientation
//! fit per frame ([`super::orientation_ik`]) with the pelvis translation tracked from foot
//! contacts ([`super::translation`]) and fused with the pelvis sensor's acceleration, then the
//! filtered motion with accelerations fitted to the sensors' ([`super::acceleration`]).

use super::error::KineticsError;
use super::hinge;
use super::mapping::Mapping;
use super::options::KineticsOptions;
use super::orientation_ik::OrientationIk;
use super::{acceleration, reaction, translation};
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use std::path::Path;
use stride_core::body::{Dimensions, Segment, SEGMENT_COUNT};
use stride_core::protocol::{FrameFlags, SegmentFrame};
use stride_lab::formats::storage::Table;
use stride_msk::analyze::{coordinates_motion, Motion};
use stride_msk::kinematics::body_poses;
use stride_msk::model::Model;

/// Model kinematics fitted to IMU frames.
#[derive(Clone, Debug)]
pub struct ImuKinematics {
    /// Filtered coordinates with speeds and accelerations (model coordinate order).
    pub motion: Motion,
    /// Per fitted frame: RMS orientation error of the fit, rad.
    pub fit_rms: Vec<f64>,
    /// Per mapped segment (mapping order): (segment, RMS orientation error over the frames, rad).
    pub fit_per_segment: Vec<(Segment, f64)>,
    /// The fit's coordinate indices.
    pub fitted: Vec<usize>,
}

fn rotation(q: stride_core::math::Quat) -> Matrix3<f64> {
    let u = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        q.w as f64, q.x as f64, q.y as f64, q.z as f64,
    ));
    *u.to_rotation_matrix().matrix()
}

fn vector(v: stride_core::math::Vec3) -> Vector3<f64> {
    Vector3::new(v.x as f64, v.y as f64, v.z as f64)
}

/// Fits the model to calibrated frames. `time` maps a frame to the time written in the motion
/// (e.g. the trial's clock); frames before calibration are skipped.
pub fn kinematics_from_frames(
    model: &Model,
    mapping: &Mapping,
    frames: &[SegmentFrame],
    time: &dyn Fn(&SegmentFrame) -> f64,
    opts: &KineticsOptions,
    warnings: &mut Vec<String>,
) -> Result<ImuKinematics, KineticsError> {
    let calibrated = calibrated_frames(frames)?;
    let cal = registration(&calibrated, opts.calibration_s);
    let mut ik = OrientationIk::new(model, mapping.clone(), &cal, opts.ik);
    if let Some(how) = opts.knee_axes {
        warnings.extend(align_knees(model, &mut ik, &calibrated, &cal, how));
    }
    let mut tracker = translation::Translation::new(model, opts.ankle_height)?;
    let mut fit = fit_frames(
        model,
        mapping,
        &calibrated,
        time,
        &mut ik,
        &mut tracker,
        warnings,
    );
    let height = opts.height_m.unwrap_or_else(|| model_height(model));
    let dims = Dimensions::from_height(height as f32);
    if let (Some(fc), Some(axes)) = (opts.fusion_hz, tracker.world_axes_coords(model)) {
        fuse_root(
            model,
            &tracker,
            axes,
            &fit.times,
            &mut fit.rows,
            &fit.acc_w,
            &fit.omega_w,
            fc,
            &dims,
        );
    } else if opts.fusion_hz.is_some() {
        warnings.push(format!(
            "model {}: its root translation is not along ground's axes; the pelvis translation comes from contact tracking alone",
            model.name
        ));
    }
    let frame_times = fit.times.clone();
    let mut motion = filtered_motion(model, &mut fit, opts.lowpass_hz, warnings)?;
    if opts.sensor_accelerations {
        let sites = acceleration::SensorSites::nominal(model, mapping, &cal, &dims);
        let measured = acceleration::measured_on_grid(
            &frame_times,
            &fit.target_acc,
            &fit.target_omega,
            &motion.times,
            opts.lowpass_hz,
        );
        let mut coords = ik.fitted.clone();
        if let Some(axes) = tracker.world_axes_coords(model) {
            coords.extend(axes.iter().flatten());
        }
        acceleration::AccelerationFit {
            sites,
            coords,
            regularisation: 1e-3,
        }
        .motion(model, &mut motion, &measured);
    }
    if opts.hub_total_force {
        match tracker.world_axes_coords(model) {
            Some(axes) => match_total_force(model, axes, &frame_times, &fit.hub_force, &mut motion),
            None => warnings.push(format!(
                "model {}: its root translation is not along ground's axes; the hub's total force is not used",
                model.name
            )),
        }
    }
    let nfit = fit.fit_rms.len().max(1) as f64;
    let fit_per_segment = mapping
        .targets
        .iter()
        .zip(&fit.fit_sq)
        .map(|(t, s)| (t.segment, (s / nfit).sqrt()))
        .collect();
    Ok(ImuKinematics {
        motion,
        fit_rms: fit.fit_rms,
        fit_per_segment,
        fitted: ik.fitted.clone(),
    })
}

/// The frames after the hub's N-pose calibration; at least ten.
fn calibrated_frames(frames: &[SegmentFrame]) -> Result<Vec<&SegmentFrame>, KineticsError> {
    let calibrated: Vec<&SegmentFrame> = frames
        .iter()
        .filter(|f| f.flags.has(FrameFlags::CALIBRATED))
        .collect();
    if calibrated.is_empty() {
        return Err(KineticsError::NotCalibrated);
    }
    if calibrated.len() < 10 {
        return Err(KineticsError::TooShort {
            frames: calibrated.len(),
        });
    }
    Ok(calibrated)
}

/// Registration: the mean orientation of each segment over the first `calibration_s` seconds
/// of calibrated frames (by segment).
fn registration(calibrated: &[&SegmentFrame], calibration_s: f64) -> Vec<Matrix3<f64>> {
    let t_cal = calibrated[0].t.micros;
    let cal_frames: Vec<&&SegmentFrame> = calibrated
        .iter()
        .filter(|f| (f.t.micros - t_cal) as f64 * 1e-6 <= calibration_s)
        .collect();
    let mut cal = Vec::new();
    for s in 0..SEGMENT_COUNT {
        let q0 = cal_frames[0].segments[s].orientation.q;
        let mut acc = nalgebra::Vector4::zeros();
        for f in &cal_frames {
            let q = f.segments[s].orientation.q;
            let v = nalgebra::Vector4::new(q.w as f64, q.x as f64, q.y as f64, q.z as f64);
            let sign = if v.dot(&nalgebra::Vector4::new(
                q0.w as f64,
                q0.x as f64,
                q0.y as f64,
                q0.z as f64,
            )) < 0.0
            {
                -1.0
            } else {
                1.0
            };
            acc += v * sign;
        }
        let n = acc.norm().max(1e-12);
        cal.push(rotation(stride_core::math::Quat {
            w: (acc[0] / n) as f32,
            x: (acc[1] / n) as f32,
            y: (acc[2] / n) as f32,
            z: (acc[3] / n) as f32,
        }));
    }
    cal
}

/// Puts the knees on their functional axes ([`hinge::align_knees`]) from every calibrated frame
/// (the standing part adds little to either criterion, the walking does).
fn align_knees(
    model: &Model,
    ik: &mut OrientationIk,
    calibrated: &[&SegmentFrame],
    cal: &[Matrix3<f64>],
    how: hinge::KneeAxes,
) -> Vec<String> {
    let motion: Vec<hinge::SegmentMotion> = calibrated
        .iter()
        .map(|f| {
            f.segments
                .iter()
                .map(|s| (rotation(s.orientation.q), vector(s.angular_velocity.v)))
                .collect()
        })
        .collect();
    hinge::align_knees(model, ik, &motion, cal, how)
}

/// What the per-frame fit kept: the coordinates and what the sensors measured, per kept frame.
struct FrameFit {
    times: Vec<f64>,
    /// The fitted coordinates (model order).
    rows: Vec<Vec<f64>>,
    fit_rms: Vec<f64>,
    /// Per mapping target: the sum of its squared orientation errors.
    fit_sq: Vec<f64>,
    /// The pelvis sensor's acceleration and angular velocity, world.
    acc_w: Vec<Vector3<f64>>,
    omega_w: Vec<Vector3<f64>>,
    /// The hub's total ground reaction (None where it has no estimate).
    hub_force: Vec<Option<Vector3<f64>>>,
    /// Per mapping target: the sensor's acceleration and the segment's angular velocity, world.
    target_acc: Vec<Vec<Vector3<f64>>>,
    target_omega: Vec<Vec<Vector3<f64>>>,
}

/// The orientation fit and the contact tracking, frame by frame; frames out of order or with
/// non-finite orientations are skipped with a warning.
fn fit_frames(
    model: &Model,
    mapping: &Mapping,
    calibrated: &[&SegmentFrame],
    time: &dyn Fn(&SegmentFrame) -> f64,
    ik: &mut OrientationIk,
    tracker: &mut translation::Translation,
    warnings: &mut Vec<String>,
) -> FrameFit {
    let mut q = model.default_q();
    let mut fit = FrameFit {
        times: Vec::new(),
        rows: Vec::new(),
        fit_rms: Vec::new(),
        fit_sq: vec![0.0; mapping.targets.len()],
        acc_w: Vec::new(),
        omega_w: Vec::new(),
        hub_force: Vec::new(),
        target_acc: Vec::new(),
        target_omega: Vec::new(),
    };
    let mut last_t: Option<u64> = None;
    for f in calibrated {
        if let Some(t0) = last_t {
            if f.t.micros <= t0 {
                warnings.push(format!(
                    "frame at {} µs is not after the previous one: skipped",
                    f.t.micros
                ));
                continue;
            }
        }
        let measured: Vec<Matrix3<f64>> = f
            .segments
            .iter()
            .map(|s| rotation(s.orientation.q))
            .collect();
        if measured.iter().any(|m| m.iter().any(|v| !v.is_finite())) {
            warnings.push(format!(
                "frame at {} µs has non-finite orientations: skipped",
                f.t.micros
            ));
            continue;
        }
        let quality = ik.solve(model, &measured, &mut q);
        let acc = f.segments[Segment::Pelvis.index()].acceleration.v;
        let dt = last_t.map_or(0.0, |t0| (f.t.micros - t0) as f64 * 1e-6);
        tracker.update(model, &mut q, vector(acc), dt);
        last_t = Some(f.t.micros);
        let pel = &f.segments[Segment::Pelvis.index()];
        fit.acc_w.push(vector(acc));
        fit.omega_w
            .push(measured[0] * vector(pel.angular_velocity.v));
        let mut total = Vector3::zeros();
        let mut any = false;
        for foot in &f.feet {
            let v = foot.force.v;
            if v.x.is_finite() && v.y.is_finite() && v.z.is_finite() {
                total += vector(v);
                any = true;
            }
        }
        fit.hub_force.push(any.then_some(total));
        fit.target_acc.push(
            mapping
                .targets
                .iter()
                .map(|t| vector(f.segments[t.segment.index()].acceleration.v))
                .collect(),
        );
        fit.target_omega.push(
            mapping
                .targets
                .iter()
                .map(|t| {
                    let i = t.segment.index();
                    measured[i] * vector(f.segments[i].angular_velocity.v)
                })
                .collect(),
        );
        fit.times.push(time(f));
        fit.rows.push(q.clone());
        fit.fit_rms.push(quality.rms_error);
        for (acc, e) in fit.fit_sq.iter_mut().zip(&quality.per_target) {
            *acc += e * e;
        }
    }
    fit
}

/// The fitted coordinates low-passed and differentiated (as OpenSim processes a coordinates
/// file), leaving `fit.rows` empty.
fn filtered_motion(
    model: &Model,
    fit: &mut FrameFit,
    lowpass_hz: Option<f64>,
    warnings: &mut Vec<String>,
) -> Result<Motion, KineticsError> {
    let table = Table {
        name: "imu_kinematics".into(),
        in_degrees: false,
        labels: model.coordinates.iter().map(|c| c.name.clone()).collect(),
        time: std::mem::take(&mut fit.times),
        rows: std::mem::take(&mut fit.rows),
    };
    Ok(coordinates_motion(
        model,
        &table,
        Path::new("<IMU frames>"),
        lowpass_hz,
        None,
        None,
        warnings,
    )?)
}

/// A body height for a model from its leg: hip-to-ankle over stride's anthropometric fraction
/// of height (thigh 0.245 H + shank 0.246 H, Winter 2009).
fn model_height(model: &Model) -> f64 {
    let mut poses = Vec::new();
    body_poses(model, &model.default_q(), &mut poses);
    let centre = |name: &str| {
        model
            .joints
            .iter()
            .find(|j| j.name == name)
            .map(|j| poses[j.child_body].compose(&j.child_offset).trans)
    };
    match (centre("hip_r"), centre("ankle_r")) {
        (Some(h), Some(a)) if (h - a).norm() > 0.3 => (h - a).norm() / (0.245 + 0.246),
        _ => 1.75,
    }
}

/// Shifts the root's translational accelerations so that `Σ m (a − g)` over the model's bodies
/// equals the hub's total ground reaction at each frame (interpolated onto the motion's times):
/// the translation acts on every body alike, so `Δa = (F_hub − F_model) / M`.
fn match_total_force(
    model: &Model,
    axes: [Option<usize>; 3],
    frame_times: &[f64],
    hub: &[Option<Vector3<f64>>],
    motion: &mut Motion,
) {
    let mass: f64 = model.bodies.iter().map(|b| b.mass).sum();
    if mass <= 0.0 || frame_times.len() < 2 {
        return;
    }
    let known: Vec<(f64, Vector3<f64>)> = frame_times
        .iter()
        .zip(hub)
        .filter_map(|(&t, f)| f.map(|f| (t, f)))
        .collect();
    if known.len() < 2 {
        return;
    }
    let kt: Vec<f64> = known.iter().map(|k| k.0).collect();
    let comp: Vec<Vec<f64>> = (0..3)
        .map(|c| known.iter().map(|k| k.1[c]).collect())
        .collect();
    for f in 0..motion.times.len() {
        let t = motion.times[f];
        if t < kt[0] || t > kt[kt.len() - 1] {
            continue;
        }
        let target: Vec<f64> = comp
            .iter()
            .map(|c| stride_lab::metrics::resample(&kt, c, t, t, 1)[0])
            .collect();
        let bm = reaction::body_motion(model, &motion.q[f], &motion.u[f], &motion.a[f]);
        let mut total = Vector3::zeros();
        for (b, body) in model.bodies.iter().enumerate().skip(1) {
            total += (bm.a_com[b] - model.gravity) * body.mass;
        }
        for (k, c) in axes.iter().enumerate() {
            if let Some(&c) = c.as_ref() {
                motion.a[f][c] += (target[k] - total[k]) / mass;
            }
        }
    }
}

/// Replaces the root translation of `rows` by its fusion with the pelvis sensor's acceleration
/// (see [`translation::fuse_position`]), moved from the sensor to the pelvis origin with the
/// measured angular velocity: `a_o = a_s − α × r − ω × (ω × r)`.
#[allow(clippy::too_many_arguments)]
fn fuse_root(
    model: &Model,
    tracker: &translation::Translation,
    axes: [Option<usize>; 3],
    times: &[f64],
    rows: &mut [Vec<f64>],
    acc: &[Vector3<f64>],
    omega: &[Vector3<f64>],
    fc: f64,
    dims: &Dimensions,
) {
    let n = rows.len();
    if n < 8 {
        return;
    }
    let dt = (times[n - 1] - times[0]) / (n - 1) as f64;
    let pelvis = tracker.pelvis_body();
    // The sensor in the model's pelvis frame: stride's nominal sacral mount relative to the hip
    // midpoint (the hub's pelvis origin), and the hip midpoint in the model.
    let hips: Vec<Vector3<f64>> = model
        .joints
        .iter()
        .filter(|j| j.parent_body == pelvis && j.name.starts_with("hip"))
        .map(|j| j.parent_offset.trans)
        .collect();
    let mid = if hips.is_empty() {
        Vector3::zeros()
    } else {
        hips.iter().sum::<Vector3<f64>>() / hips.len() as f64
    };
    let mount = dims.sensor_offset(Segment::Pelvis);
    let r_local = mid + Vector3::new(mount.x as f64, mount.y as f64, mount.z as f64);
    let mut poses = Vec::new();
    let mut a_origin = vec![[0.0; 3]; n];
    for i in 0..n {
        body_poses(model, &rows[i], &mut poses);
        let r = poses[pelvis].rot * r_local;
        let (i0, i1) = (i.saturating_sub(1), (i + 1).min(n - 1));
        let alpha = (omega[i1] - omega[i0]) / (dt * (i1 - i0).max(1) as f64);
        let w = omega[i];
        let a = acc[i] - alpha.cross(&r) - w.cross(&w.cross(&r));
        a_origin[i] = [a.x, a.y, a.z];
    }
    for (k, c) in axes.iter().enumerate() {
        let Some(&c) = c.as_ref() else { continue };
        let x: Vec<f64> = rows.iter().map(|r| r[c]).collect();
        let am: Vec<f64> = a_origin.iter().map(|a| a[k]).collect();
        let fused = translation::fuse_position(dt, &x, &am, fc);
        for (r, v) in rows.iter_mut().zip(fused) {
            r[c] = v;
        }
    }
}
