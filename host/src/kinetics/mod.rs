//! Kinetics from IMU frames on the host (the seed's IMC-PGRF method): a musculoskeletal model
//! driven by the hub's segment orientations ([`orientation_ik`]) with its pelvis translation
//! tracked from foot contacts ([`translation`]) and its accelerations fitted to the sensors'
//! measured ones ([`acceleration`]), inverse dynamics, and muscle recruitment in which
//! foot–floor contact actuators ([`contact`]) predict the ground reaction; then joint reaction
//! forces and net moments ([`reaction`]).
//!
//! The same recruitment and reaction code also runs the reference: the model driven by optical
//! kinematics with measured ground reactions (OMC-MGRF), see [`measured`].

pub mod acceleration;
pub mod contact;
pub mod hinge;
pub mod mapping;
pub mod orientation_ik;
pub mod reaction;
pub mod translation;

use stride_msk::analyze::{coordinates_motion, recruitment_layout, AnalyzeOptions, Motion};
use stride_msk::dynamics::{inverse_dynamics, BodyLoad, IdWork};
use stride_msk::external::ExternalLoads;
use stride_msk::kinematics::{body_poses, geometry, Geometry, GeometryWork};
use stride_msk::model::{CoordinateActuator, Model, Xform};
use stride_msk::recruit::{Actuator, ConeForm, DualRecruiter, Recruiter};
use stride_lab::formats::storage::Table;
use contact::{activation, directions, ContactParams, ContactPoint};
use mapping::Mapping;
use nalgebra::{Matrix3, UnitQuaternion, Vector3};
use orientation_ik::{IkSettings, OrientationIk};
use reaction::{body_motion, joint_reactions, JointReaction, ReportedJoint};
use std::path::Path;
use std::time::Instant as Clock;
use stride_core::protocol::{FrameFlags, SegmentFrame};

/// What went wrong.
#[derive(Debug, thiserror::Error)]
pub enum KineticsError {
    #[error("{0}")]
    Input(String),
    #[error("muscle recruitment: {0}")]
    Recruitment(String),
}

/// Options of the host pipeline.
#[derive(Clone, Debug)]
pub struct KineticsOptions {
    /// Zero-phase 3rd-order Butterworth cut-off for the coordinates before differentiation, Hz.
    pub lowpass_hz: Option<f64>,
    pub contact: ContactParams,
    /// Ankle centre above the sole, as a fraction of the foot's length.
    pub ankle_height: f64,
    /// Pelvis residual actuators' limits (the seed: 10 N and 10 N·m).
    pub residual_force: f64,
    pub residual_moment: f64,
    /// The residuals' weight A in the criterion, relative to the muscles' and contacts' 1 (the
    /// seed's criterion: 1, residuals recruited like any actuator of their strength).
    pub residual_weight: f64,
    pub exponent: u32,
    pub cone: ConeForm,
    pub ik: IkSettings,
    /// Seconds of calibrated frames, from the first, averaged for the registration.
    pub calibration_s: f64,
    /// Cross-over of the pelvis translation's fusion (contact tracking below, the pelvis
    /// sensor's acceleration above), Hz; None: tracking alone.
    pub fusion_hz: Option<f64>,
    /// Set the pelvis' translational acceleration so that the model's whole-body linear momentum
    /// changes as the hub's Newton–Euler total force says (the hub's own body model over all 17
    /// sensors). Off by default: with `sensor_accelerations` the model's own bodies already move
    /// as their sensors say, and the hub's force, applied at the model's mass centre, shifts the
    /// split between the feet in double support (on gait2392's walk: ML ρ 0.900 → 0.875,
    /// vertical RMSD 4.7 → 5.3 %BW).
    pub hub_total_force: bool,
    /// Fit the generalised accelerations to the sensors' measured linear and angular
    /// accelerations (see [`acceleration`]) instead of differentiating the coordinates twice.
    pub sensor_accelerations: bool,
    /// Body height, m, for the sensors' nominal places on the segments; None: from the model's
    /// leg length.
    pub height_m: Option<f64>,
    /// Register the pelvis and torso bodies to stride's anatomical segment definitions on the
    /// model's own markers ([`mapping::Mapping::register_to_landmarks`]) instead of taking the
    /// model's default pose for the N-pose (a model without those markers keeps its default
    /// pose). The default: on gait2392's walk it moves the model's mass centre forward as the
    /// plates say (the IMU-driven body with the plates' loads then needs a mean single-support
    /// pitch residual of −3 N·m instead of −21, the reference's own being −13), improving AP,
    /// ML, sagittal moment and hip JRF. With the subtalar fitted its double-support split loads
    /// the leading foot too early (vertical ρ 0.988); with the subtalar held
    /// ([`orientation_ik::IkSettings::hold_subtalar`]) it does not (0.992).
    pub landmark_registration: bool,
    /// Put each model knee's flexion axis on the functional axis the thigh and shank gyros show
    /// ([`hinge::align_knees`], Seel et al. 2014), turning their registrations; None: the
    /// N-pose registration as it is. Off by default: on gait2392's walk the orientation-based
    /// axes raise the hip PD reached with the measured forces (0.924 → 0.943) but lower the
    /// predicted one (0.855 → 0.813: the turned shank turns the ankle axis under the foot); the
    /// gyro criterion raises the predicted one (0.871) but puts the ML RMSD over 2 %BW. Turning
    /// the feet with their shanks ([`hinge::AnkleAlignment::FollowShank`]) recovers part of it
    /// (0.829).
    pub knee_axes: Option<hinge::KneeAxes>,
}

impl Default for KineticsOptions {
    fn default() -> Self {
        Self {
            lowpass_hz: Some(6.0),
            contact: ContactParams::default(),
            ankle_height: contact::ANKLE_HEIGHT,
            residual_force: 10.0,
            residual_moment: 10.0,
            residual_weight: 1.0,
            exponent: 3,
            // The contact actuators make one block of pelvis and both legs whose interior-point
            // solve stalls in the power-cone form on some frames; the SOC form does not.
            cone: ConeForm::Soc,
            ik: IkSettings::default(),
            calibration_s: 0.25,
            fusion_hz: Some(0.5),
            hub_total_force: false,
            sensor_accelerations: true,
            height_m: None,
            landmark_registration: true,
            knee_axes: None,
        }
    }
}

/// Model kinematics fitted to IMU frames.
#[derive(Clone, Debug)]
pub struct ImuKinematics {
    /// Filtered coordinates with speeds and accelerations (model coordinate order).
    pub motion: Motion,
    /// Per fitted frame: RMS orientation error of the fit, rad.
    pub fit_rms: Vec<f64>,
    /// Per mapped segment (mapping order): (segment, RMS orientation error over the frames, rad).
    pub fit_per_segment: Vec<(stride_core::body::Segment, f64)>,
    /// The fit's coordinate indices.
    pub fitted: Vec<usize>,
}

fn rotation(q: stride_core::math::Quat) -> Matrix3<f64> {
    let u = UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        q.w as f64, q.x as f64, q.y as f64, q.z as f64,
    ));
    *u.to_rotation_matrix().matrix()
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
    let calibrated: Vec<&SegmentFrame> = frames
        .iter()
        .filter(|f| f.flags.has(FrameFlags::CALIBRATED))
        .collect();
    let Some(first) = calibrated.first() else {
        return Err(KineticsError::Input(
            "no calibrated frames: the hub was never calibrated in N-pose".into(),
        ));
    };
    if calibrated.len() < 10 {
        return Err(KineticsError::Input(format!(
            "only {} calibrated frames: too short to analyse",
            calibrated.len()
        )));
    }
    // Registration: the mean orientation of each segment over the first calibrated frames.
    let t_cal = first.t.micros;
    let cal_frames: Vec<&&SegmentFrame> = calibrated
        .iter()
        .filter(|f| (f.t.micros - t_cal) as f64 * 1e-6 <= opts.calibration_s)
        .collect();
    let mut cal = Vec::new();
    for s in 0..stride_core::body::SEGMENT_COUNT {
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
    let mut ik = OrientationIk::new(model, mapping.clone(), &cal, opts.ik);
    if let Some(how) = opts.knee_axes {
        // Every calibrated frame (the standing part adds little to either criterion, the
        // walking does).
        let motion: Vec<hinge::SegmentMotion> = calibrated
            .iter()
            .map(|f| {
                f.segments
                    .iter()
                    .map(|s| {
                        let w = s.angular_velocity.v;
                        (
                            rotation(s.orientation.q),
                            Vector3::new(w.x as f64, w.y as f64, w.z as f64),
                        )
                    })
                    .collect()
            })
            .collect();
        warnings.extend(hinge::align_knees(model, &mut ik, &motion, &cal, how));
    }
    let mut tracker =
        translation::Translation::new(model, opts.ankle_height).map_err(KineticsError::Input)?;
    let mut q = model.default_q();
    let mut times = Vec::new();
    let mut rows = Vec::new();
    let mut fit_rms = Vec::new();
    let mut fit_sq = vec![0.0; mapping.targets.len()];
    let mut last_t: Option<u64> = None;
    // Per kept frame: pelvis sensor acceleration and angular velocity, world.
    let mut acc_w: Vec<Vector3<f64>> = Vec::new();
    let mut omega_w: Vec<Vector3<f64>> = Vec::new();
    // The hub's total ground reaction per kept frame (None where it has no estimate).
    let mut hub_force: Vec<Option<Vector3<f64>>> = Vec::new();
    // Per kept frame, per mapping target: the sensor's acceleration and the segment's angular
    // velocity, world.
    let mut target_acc: Vec<Vec<Vector3<f64>>> = Vec::new();
    let mut target_omega: Vec<Vec<Vector3<f64>>> = Vec::new();
    for f in &calibrated {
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
        let acc = f.segments[stride_core::body::Segment::Pelvis.index()]
            .acceleration
            .v;
        let dt = last_t.map_or(0.0, |t0| (f.t.micros - t0) as f64 * 1e-6);
        tracker.update(
            model,
            &mut q,
            Vector3::new(acc.x as f64, acc.y as f64, acc.z as f64),
            dt,
        );
        last_t = Some(f.t.micros);
        let pel = &f.segments[stride_core::body::Segment::Pelvis.index()];
        let w = pel.angular_velocity.v;
        acc_w.push(Vector3::new(acc.x as f64, acc.y as f64, acc.z as f64));
        omega_w.push(measured[0] * Vector3::new(w.x as f64, w.y as f64, w.z as f64));
        let mut total = Vector3::zeros();
        let mut any = false;
        for foot in &f.feet {
            let v = foot.force.v;
            if v.x.is_finite() && v.y.is_finite() && v.z.is_finite() {
                total += Vector3::new(v.x as f64, v.y as f64, v.z as f64);
                any = true;
            }
        }
        hub_force.push(any.then_some(total));
        let v3 = |v: stride_core::math::Vec3| Vector3::new(v.x as f64, v.y as f64, v.z as f64);
        target_acc.push(
            mapping
                .targets
                .iter()
                .map(|t| v3(f.segments[t.segment.index()].acceleration.v))
                .collect(),
        );
        target_omega.push(
            mapping
                .targets
                .iter()
                .map(|t| {
                    let i = t.segment.index();
                    measured[i] * v3(f.segments[i].angular_velocity.v)
                })
                .collect(),
        );
        times.push(time(f));
        rows.push(q.clone());
        fit_rms.push(quality.rms_error);
        for (acc, e) in fit_sq.iter_mut().zip(&quality.per_target) {
            *acc += e * e;
        }
    }
    let height = opts.height_m.unwrap_or_else(|| model_height(model));
    let dims = stride_core::body::Dimensions::from_height(height as f32);
    if let (Some(fc), Some(axes)) = (opts.fusion_hz, tracker.world_axes_coords(model)) {
        fuse_root(
            model, &tracker, axes, &times, &mut rows, &acc_w, &omega_w, fc, &dims,
        );
    } else if opts.fusion_hz.is_some() {
        warnings.push(format!(
            "model {}: its root translation is not along ground's axes; the pelvis translation comes from contact tracking alone",
            model.name
        ));
    }
    let table = Table {
        name: "imu_kinematics".into(),
        in_degrees: false,
        labels: model.coordinates.iter().map(|c| c.name.clone()).collect(),
        time: times,
        rows,
    };
    let frame_times = table.time.clone();
    let mut motion = coordinates_motion(
        model,
        &table,
        Path::new("<IMU frames>"),
        opts.lowpass_hz,
        None,
        None,
        warnings,
    )
    .map_err(|e| KineticsError::Input(e.to_string()))?;
    if opts.sensor_accelerations {
        let sites = acceleration::SensorSites::nominal(model, mapping, &cal, &dims);
        let measured = acceleration::measured_on_grid(
            &frame_times,
            &target_acc,
            &target_omega,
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
            Some(axes) => match_total_force(model, axes, &frame_times, &hub_force, &mut motion),
            None => warnings.push(format!(
                "model {}: its root translation is not along ground's axes; the hub's total force is not used",
                model.name
            )),
        }
    }
    let nfit = fit_rms.len().max(1) as f64;
    let fit_per_segment = mapping
        .targets
        .iter()
        .zip(&fit_sq)
        .map(|(t, s)| (t.segment, (s / nfit).sqrt()))
        .collect();
    Ok(ImuKinematics {
        motion,
        fit_rms,
        fit_per_segment,
        fitted: ik.fitted.clone(),
    })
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
    dims: &stride_core::body::Dimensions,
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
    let mount = dims.sensor_offset(stride_core::body::Segment::Pelvis);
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

/// One foot's ground reaction at one instant (ground frame).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FootReaction {
    pub force: Vector3<f64>,
    /// Centre of pressure on the floor (Y = 0); NaN without load.
    pub cop: Vector3<f64>,
    /// Free moment about the floor normal, N·m.
    pub free_moment: f64,
}

impl FootReaction {
    /// From loads on the foot (force through a point plus a torque, ground frame).
    pub fn from_loads(
        loads: impl Iterator<Item = (Vector3<f64>, Vector3<f64>, Vector3<f64>)>,
    ) -> Self {
        let mut f = Vector3::zeros();
        let mut m = Vector3::zeros();
        for (force, point, torque) in loads {
            f += force;
            m += point.cross(&force) + torque;
        }
        if f.y.abs() < 1.0 {
            return FootReaction {
                force: f,
                cop: Vector3::new(f64::NAN, 0.0, f64::NAN),
                free_moment: 0.0,
            };
        }
        // On the floor plane: m = cop × f + (0, T, 0) with cop.y = 0.
        let cop = Vector3::new(m.z / f.y, 0.0, -m.x / f.y);
        let free = m.y - (cop.z * f.x - cop.x * f.z);
        FootReaction {
            force: f,
            cop,
            free_moment: free,
        }
    }
}

/// The kinetics of a motion.
#[derive(Clone, Debug)]
pub struct Kinetics {
    pub times: Vec<f64>,
    /// Per frame: right (0) and left (1) foot.
    pub feet: Vec<[FootReaction; 2]>,
    pub joints: Vec<String>,
    /// Per frame, per reported joint.
    pub reactions: Vec<Vec<JointReaction>>,
    pub muscle_names: Vec<String>,
    /// Per frame, per muscle, N.
    pub muscle_forces: Vec<Vec<f64>>,
    /// Per frame: the pelvis residuals (N·m or N, as actuated), in the order of
    /// `residual_names`.
    pub residuals: Vec<Vec<f64>>,
    /// Per frame: the recruitment criterion's terms `Σ A |a|^p` summed over the muscles, the
    /// contact actuators and the other (residual) actuators — how the optimum trades them.
    pub criterion: Vec<[f64; 3]>,
    /// Per frame: the pelvis residuals' force and moment magnitudes, N and N·m.
    pub residual_magnitudes: Vec<[f64; 2]>,
    /// The residual actuators' names and the model coordinates they act on, in the order of
    /// `residuals`' rows.
    pub residual_names: Vec<String>,
    pub residual_coordinates: Vec<usize>,
    /// Frames whose recruitment needed residuals beyond their limits or muscles beyond their
    /// strength, or failed.
    pub failures: Vec<(f64, String)>,
    /// The reserve actuators' peak moments over the frames that needed them, N·m, by
    /// coordinate name (only those used), and the times of the frames that needed any.
    pub reserve_peaks: Vec<(String, f64)>,
    pub reserve_times: Vec<f64>,
    /// Wall time per frame of each stage, s (summed over frames).
    pub stage: Stages,
    /// Frames the dual Newton method solved, and frames that needed the conic program.
    pub dual_frames: usize,
    pub conic_frames: usize,
}

/// Summed wall time of the stages, s.
#[derive(Clone, Copy, Debug, Default)]
pub struct Stages {
    pub geometry: f64,
    pub inverse_dynamics: f64,
    pub contacts: f64,
    pub recruitment: f64,
    pub reactions: f64,
}

/// The pelvis residual actuators (on the root joint's coordinates).
fn residual_actuators(
    model: &Model,
    force: f64,
    moment: f64,
    bound: f64,
) -> Vec<CoordinateActuator> {
    let Some(root) = model.joints.iter().find(|j| j.parent_body == 0) else {
        return Vec::new();
    };
    root.coords
        .iter()
        .map(|&c| {
            let k = &model.coordinates[c];
            let f = if k.motion == stride_msk::model::MotionType::Translational {
                force
            } else {
                moment
            };
            CoordinateActuator {
                name: format!("residual_{}", k.name),
                coord: c,
                optimal_force: f,
                min_control: -bound,
                max_control: bound,
            }
        })
        .collect()
}

/// Reserve actuators (OpenSim's term: coordinate actuators that make up what a model's muscles
/// cannot carry), one on every unlocked coordinate below the root that a muscle spans, of
/// [`RESERVE_NM`] each. Their bounds are zero in the recruitment and open to
/// ±[`RESERVE_BOUND`] only in the widened problem of a frame the muscles cannot balance (a model
/// without evertors, as gait2354 is, cannot hold an everting subtalar moment), so they never
/// change a frame the muscles can carry, and a frame that needs them is counted and named.
fn reserve_actuators(model: &Model) -> Vec<CoordinateActuator> {
    let root: Vec<usize> = model
        .joints
        .iter()
        .find(|j| j.parent_body == 0)
        .map(|j| j.coords.clone())
        .unwrap_or_default();
    let mut spanned = vec![false; model.coordinates.len()];
    for m in &model.muscles {
        for &c in &m.spanned {
            spanned[c] = true;
        }
    }
    model
        .coordinates
        .iter()
        .enumerate()
        .filter(|(c, k)| spanned[*c] && !k.locked && !root.contains(c))
        .map(|(c, k)| CoordinateActuator {
            name: format!("{RESERVE_PREFIX}{}", k.name),
            coord: c,
            optimal_force: RESERVE_NM,
            min_control: 0.0,
            max_control: 0.0,
        })
        .collect()
}

/// What a root joint with fewer than six degrees of freedom (a planar model's pelvis: two
/// translations and a tilt) leaves out of the prediction: ground reactions along the missing
/// ones meet no equation of the model's dynamics, so the contact actuators carry whatever costs
/// least there, not a prediction. None for a free root.
fn planar_root_note(model: &Model) -> Option<String> {
    let root = model.joints.iter().find(|j| j.parent_body == 0)?;
    let free = root
        .coords
        .iter()
        .filter(|&&c| !model.coordinates[c].locked)
        .count();
    (free < 6).then(|| {
        format!(
            "model {}: its root joint {} has {free} of six degrees of freedom ({}): the ground \
             reaction's components along the others (a planar model's mediolateral force, \
             frontal and transverse moments) are not predicted",
            model.name,
            root.name,
            root.coords
                .iter()
                .filter(|&&c| !model.coordinates[c].locked)
                .map(|&c| model.coordinates[c].name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        )
    })
}

/// Name prefix of the [`reserve_actuators`].
const RESERVE_PREFIX: &str = "reserve_";
/// A reserve actuator's strength, N·m: small, so that in the widened problem the cubic
/// criterion loads the muscles (up to ten times their strength) before any reserve.
const RESERVE_NM: f64 = 1.0;
/// A reserve's bound in the widened problem, in multiples of [`RESERVE_NM`].
const RESERVE_BOUND: f64 = 1000.0;
/// A reserve moment below which a reserve counts as unused, N·m: the interior-point solver's
/// zero.
const RESERVE_USED_NM: f64 = 1e-3;

/// Coordinates on the chain from ground to `body`.
fn chain(model: &Model, body: usize) -> Vec<usize> {
    let mut out = Vec::new();
    let mut b = body;
    while let Some(j) = model.bodies[b].joint {
        out.extend(model.joints[j].coords.iter().copied());
        b = model.joints[j].parent_body;
    }
    out.sort_unstable();
    out
}

/// Per-frame work of a recruitment run.
struct Problem<'a> {
    model: &'a Model,
    layout_rows: Vec<Option<usize>>,
    acts: Vec<CoordinateActuator>,
    n_muscles: usize,
    /// Contact actuators: (point, direction index, chain coordinates with rows).
    contacts: Vec<(ContactPoint, usize, Vec<usize>)>,
    coeff: Vec<Vec<f64>>,
    rhs: Vec<f64>,
    dual: Option<DualRecruiter>,
    /// The problem with the residuals' bounds widened, for frames the bounded one cannot balance.
    wide_layout: Option<stride_msk::recruit::Layout>,
    dual_wide: Option<DualRecruiter>,
    fallback: Option<Recruiter>,
    /// The widened problem with the reserve actuators opened, for frames not even the widened
    /// one balances.
    reserve_solver: Option<Recruiter>,
    reserve_dual: Option<DualRecruiter>,
    /// The last frame needed the reserves (see [`solve_frame`]).
    reserve_run: bool,
    /// Frames solved by the dual Newton method and by the conic program.
    pub dual_frames: usize,
    pub conic_frames: usize,
    layout: stride_msk::recruit::Layout,
    /// Per actuator `(μ, a₀)` for [`DualRecruiter::prior`]; empty: none.
    prior: Vec<(f64, f64)>,
}

impl<'a> Problem<'a> {
    fn new(
        model: &'a Model,
        points: &[ContactPoint],
        residuals: Vec<CoordinateActuator>,
        exponent: u32,
        contact_exponent: Option<u32>,
        cone: ConeForm,
        warnings: &mut Vec<String>,
    ) -> Self {
        let opts = AnalyzeOptions {
            exponent,
            cone,
            ..AnalyzeOptions::default()
        };
        let (mut layout, row_of, acts) = recruitment_layout(model, &residuals, &opts, warnings);
        let mut contacts = Vec::new();
        for p in points {
            let coords: Vec<usize> = chain(model, p.body)
                .into_iter()
                .filter(|&c| row_of[c].is_some())
                .collect();
            for d in 0..5 {
                layout.actuators.push(Actuator {
                    name: format!(
                        "contact_{}_{}",
                        if p.foot == 0 { "r" } else { "l" },
                        contacts.len()
                    ),
                    coords: coords.iter().filter_map(|&c| row_of[c]).collect(),
                    lower: 0.0,
                    upper: 1.0,
                    weight: 1.0,
                    exponent: contact_exponent,
                });
                contacts.push((*p, d, coords.clone()));
            }
        }
        let coeff = layout
            .actuators
            .iter()
            .map(|a| vec![0.0; a.coords.len()])
            .collect();
        let rhs = vec![0.0; layout.n_rows];
        Self {
            model,
            layout_rows: row_of,
            n_muscles: model.muscles.len(),
            acts,
            contacts,
            coeff,
            rhs,
            dual: None,
            wide_layout: None,
            dual_wide: None,
            fallback: None,
            reserve_solver: None,
            reserve_dual: None,
            reserve_run: false,
            dual_frames: 0,
            conic_frames: 0,
            prior: Vec::new(),
            layout,
        }
    }
}

/// Contact point positions and their Jacobians (ground) at `q`.
struct PointKinematics {
    pos: Vec<Vector3<f64>>,
    /// Per point, per model coordinate: ∂p/∂q.
    jac: Vec<Vec<Vector3<f64>>>,
}

fn point_kinematics(
    model: &Model,
    points: &[ContactPoint],
    coords: &[usize],
    q: &[f64],
    poses: &mut Vec<Xform>,
) -> PointKinematics {
    let nc = model.coordinates.len();
    body_poses(model, q, poses);
    let pos: Vec<Vector3<f64>> = points
        .iter()
        .map(|p| poses[p.body].apply(&p.location))
        .collect();
    let mut jac = vec![vec![Vector3::zeros(); nc]; points.len()];
    let h = 1e-6;
    let mut qq = q.to_vec();
    for &c in coords {
        qq[c] = q[c] + h;
        body_poses(model, &qq, poses);
        let plus: Vec<Vector3<f64>> = points
            .iter()
            .map(|p| poses[p.body].apply(&p.location))
            .collect();
        qq[c] = q[c] - h;
        body_poses(model, &qq, poses);
        for (k, p) in points.iter().enumerate() {
            jac[k][c] = (plus[k] - poses[p.body].apply(&p.location)) / (2.0 * h);
        }
        qq[c] = q[c];
    }
    body_poses(model, q, poses);
    PointKinematics { pos, jac }
}

/// The predicted-GRF run (IMC-PGRF): per frame, inverse dynamics without external loads and a
/// recruitment of muscles, contact actuators and bounded pelvis residuals.
pub fn predict(
    model: &Model,
    motion: &Motion,
    mass_kg: f64,
    opts: &KineticsOptions,
    warnings: &mut Vec<String>,
) -> Result<Kinetics, KineticsError> {
    predict_with_known(model, motion, mass_kg, opts, &[], warnings)
}

/// [`predict`] with generalised forces known to act on the model besides its muscles, contacts
/// and residuals: `known[f][c]` on coordinate `c` in frame `f` (N·m or N, as applied; frames
/// past the end of `known`, and an empty row, get none). The recruitment balances only what
/// they leave of the inverse dynamics. The evaluation uses it to apply a reference run's pelvis
/// residuals and see what the contact model reaches where the model and the plates agree.
pub fn predict_with_known(
    model: &Model,
    motion: &Motion,
    mass_kg: f64,
    opts: &KineticsOptions,
    known: &[Vec<f64>],
    warnings: &mut Vec<String>,
) -> Result<Kinetics, KineticsError> {
    let feet = contact::foot_geometry(model, opts.ankle_height).map_err(KineticsError::Input)?;
    let points = translation::model_sole_points(model, &feet, opts.contact.depth);
    if let Some(note) = planar_root_note(model) {
        warnings.push(note);
    }
    let mut residuals = residual_actuators(model, opts.residual_force, opts.residual_moment, 1.0);
    residuals.extend(reserve_actuators(model));
    let mut prob = Problem::new(
        model,
        &points,
        residuals.clone(),
        opts.exponent,
        opts.contact.exponent,
        opts.cone,
        warnings,
    );
    let nm_na = prob.n_muscles + prob.acts.len();
    for (i, a) in prob.layout.actuators.iter_mut().enumerate() {
        if a.name.starts_with("residual_") {
            a.weight = opts.residual_weight;
        } else if i >= nm_na && !(i - nm_na).is_multiple_of(5) {
            a.weight = opts.contact.edge_weight;
        }
    }
    let joints = reaction::reported_joints(model);
    let strength = opts.contact.strength_bw * mass_kg * model.gravity.norm();
    let dirs = directions(opts.contact.friction);
    let mut all_coords: Vec<usize> = points.iter().flat_map(|p| chain(model, p.body)).collect();
    all_coords.sort_unstable();
    all_coords.dedup();
    let mut out = empty_kinetics(model, &joints);
    (out.residual_names, out.residual_coordinates) = residual_names(&prob);
    let mut gw = GeometryWork::default();
    let mut idw = IdWork::default();
    let mut poses = Vec::new();
    let mut tau = Vec::new();
    let floor = if opts.contact.floor == contact::FloorLevel::Ground {
        vec![0.0; points.len()]
    } else {
        let mut heights = vec![Vec::with_capacity(motion.times.len()); points.len()];
        for q in &motion.q {
            body_poses(model, q, &mut poses);
            for (h, p) in heights.iter_mut().zip(&points) {
                h.push(poses[p.body].apply(&p.location).y);
            }
        }
        let floor = contact::floor_levels(opts.contact.floor, &points, &heights);
        let range = |foot: usize| {
            let v: Vec<f64> = points
                .iter()
                .zip(&floor)
                .filter(|(p, _)| p.foot == foot)
                .map(|(_, f)| f * 1e3)
                .collect();
            let lo = v.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = v.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            format!("{lo:.1}…{hi:.1} mm")
        };
        warnings.push(format!(
            "contact floor ({:?}) from the model's resting heights: right foot {}, left foot {}",
            opts.contact.floor,
            range(0),
            range(1)
        ));
        floor
    };
    // Each contact actuator's force in the previous frame (N), for the continuity term.
    let mut previous: Vec<f64> = Vec::new();
    for f in 0..motion.times.len() {
        let (q, u, a) = (&motion.q[f], &motion.u[f], &motion.a[f]);
        let c0 = Clock::now();
        let mut g = Geometry::default();
        geometry(model, q, &mut gw, &mut g);
        let c1 = Clock::now();
        inverse_dynamics(model, q, u, a, &[], &mut idw, &mut tau);
        if let Some(k) = known.get(f) {
            for (t, g) in tau.iter_mut().zip(k) {
                *t -= g;
            }
        }
        let c2 = Clock::now();
        let pk = point_kinematics(model, &points, &all_coords, q, &mut poses);
        let mut act = vec![0.0; points.len()];
        for (k, _) in points.iter().enumerate() {
            let v: Vector3<f64> = all_coords.iter().map(|&c| pk.jac[k][c] * u[c]).sum();
            let slip = v - opts.contact.floor_velocity;
            act[k] = activation(&opts.contact, pk.pos[k].y - floor[k], slip.norm());
        }
        let act = contact::strength_factors(opts.contact.share, &points, &act);
        fill_muscles_and_actuators(&mut prob, &g, &tau);
        let nm = prob.n_muscles;
        let na = prob.acts.len();
        for (i, (_, d, coords)) in prob.contacts.iter().enumerate() {
            let k = i / 5;
            let col = &mut prob.coeff[nm + na + i];
            for (slot, &c) in coords.iter().enumerate() {
                col[slot] = strength * act[k] * pk.jac[k][c].dot(&dirs[*d]);
            }
        }
        let c3 = Clock::now();
        // Continuity (ContactParams::continuity_s): each contact actuator's activation held
        // towards the force it had in the previous frame, in this frame's strength.
        if let (Some(tau), true) = (opts.contact.continuity_s, f > 0 && !previous.is_empty()) {
            let dt = motion.times[f] - motion.times[f - 1];
            let mu = if dt > 0.0 { (tau / dt).powi(2) } else { 0.0 };
            prob.prior.clear();
            prob.prior.resize(prob.layout.actuators.len(), (0.0, 0.0));
            for (i, &f_prev) in previous.iter().enumerate() {
                let s_now = strength * act[i / 5];
                if s_now > 0.0 {
                    prob.prior[nm + na + i] = (mu, f_prev / s_now);
                }
            }
        }
        let (x, failure) = solve_frame(&mut prob)?;
        if opts.contact.continuity_s.is_some() {
            previous.clear();
            previous
                .extend((0..prob.contacts.len()).map(|i| x[nm + na + i] * strength * act[i / 5]));
        }
        let c4 = Clock::now();
        // Contact forces → per-foot reactions and body loads.
        let mut loads: Vec<BodyLoad> = Vec::new();
        for (i, (p, d, _)) in prob.contacts.iter().enumerate() {
            let k = i / 5;
            let fmag = x[nm + na + i] * strength * act[k];
            if fmag > 0.0 {
                loads.push(BodyLoad {
                    body: p.body,
                    force: dirs[*d] * fmag,
                    point: pk.pos[k],
                    torque: Vector3::zeros(),
                });
            }
        }
        let foot_of = |b: usize| points.iter().find(|p| p.body == b).map_or(0, |p| p.foot);
        let per_foot = [0, 1].map(|side| {
            FootReaction::from_loads(
                loads
                    .iter()
                    .filter(|l| foot_of(l.body) == side)
                    .map(|l| (l.force, l.point, l.torque)),
            )
        });
        let muscle_forces: Vec<f64> = (0..nm)
            .map(|i| x[i] * model.muscles[i].max_isometric_force)
            .collect();
        let bm = body_motion(model, q, u, a);
        let jr = joint_reactions(model, &joints, q, &bm, &muscle_forces, &loads);
        let c5 = Clock::now();
        record(
            &mut out,
            motion.times[f],
            per_foot,
            jr,
            muscle_forces,
            &prob,
            &x,
            failure,
        );
        out.stage.geometry += (c1 - c0).as_secs_f64();
        out.stage.inverse_dynamics += (c2 - c1).as_secs_f64();
        out.stage.contacts += (c3 - c2).as_secs_f64();
        out.stage.recruitment += (c4 - c3).as_secs_f64();
        out.stage.reactions += (c5 - c4).as_secs_f64();
    }
    Ok(out)
}

/// The residual actuators' names, in the problem's order.
fn residual_names(prob: &Problem) -> (Vec<String>, Vec<usize>) {
    prob.acts
        .iter()
        .filter(|a| a.name.starts_with("residual_"))
        .map(|a| (a.name.clone(), a.coord))
        .unzip()
}

fn empty_kinetics(model: &Model, joints: &[ReportedJoint]) -> Kinetics {
    Kinetics {
        times: Vec::new(),
        feet: Vec::new(),
        joints: joints.iter().map(|j| j.name.clone()).collect(),
        reactions: Vec::new(),
        muscle_names: model.muscles.iter().map(|m| m.name.clone()).collect(),
        muscle_forces: Vec::new(),
        residuals: Vec::new(),
        criterion: Vec::new(),
        residual_magnitudes: Vec::new(),
        residual_names: Vec::new(),
        residual_coordinates: Vec::new(),
        failures: Vec::new(),
        reserve_peaks: Vec::new(),
        reserve_times: Vec::new(),
        stage: Stages::default(),
        dual_frames: 0,
        conic_frames: 0,
    }
}

#[allow(clippy::too_many_arguments)]
fn record(
    out: &mut Kinetics,
    t: f64,
    feet: [FootReaction; 2],
    jr: Vec<JointReaction>,
    muscle_forces: Vec<f64>,
    prob: &Problem,
    x: &[f64],
    failure: Option<String>,
) {
    out.times.push(t);
    out.feet.push(feet);
    out.reactions.push(jr);
    out.muscle_forces.push(muscle_forces);
    let nm = prob.n_muscles;
    out.residuals.push(
        prob.acts
            .iter()
            .enumerate()
            .filter(|(_, a)| a.name.starts_with("residual_"))
            .map(|(j, a)| x[nm + j] * a.optimal_force)
            .collect(),
    );
    let mut terms = [0.0; 3];
    let na = prob.acts.len();
    for (i, (a, x)) in prob.layout.actuators.iter().zip(x).enumerate() {
        let kind = if i < nm {
            0
        } else if i < nm + na {
            2
        } else {
            1
        };
        terms[kind] += a.weight * x.abs().powi(a.exponent_in(prob.layout.exponent) as i32);
    }
    out.criterion.push(terms);
    let mut mag = [0.0f64; 2];
    for (j, a) in prob.acts.iter().enumerate() {
        if a.name.starts_with("residual_") {
            let translational = prob.model.coordinates[a.coord].motion
                == stride_msk::model::MotionType::Translational;
            mag[usize::from(!translational)] += (x[nm + j] * a.optimal_force).powi(2);
        }
    }
    out.residual_magnitudes.push(mag.map(f64::sqrt));
    let mut reserved = false;
    for (j, a) in prob.acts.iter().enumerate() {
        let Some(name) = a.name.strip_prefix(RESERVE_PREFIX) else {
            continue;
        };
        let m = (x[nm + j] * a.optimal_force).abs();
        if m > RESERVE_USED_NM {
            reserved = true;
            match out.reserve_peaks.iter_mut().find(|(n, _)| n == name) {
                Some(peak) => peak.1 = peak.1.max(m),
                None => out.reserve_peaks.push((name.to_string(), m)),
            }
        }
    }
    if reserved {
        out.reserve_times.push(t);
    }
    if let Some(f) = failure {
        out.failures.push((t, f));
    }
    out.dual_frames = prob.dual_frames;
    out.conic_frames = prob.conic_frames;
}

fn fill_muscles_and_actuators(prob: &mut Problem, g: &Geometry, tau: &[f64]) {
    let model = prob.model;
    for (i, m) in model.muscles.iter().enumerate() {
        let mut k = 0;
        for (pos, &c) in m.spanned.iter().enumerate() {
            if prob.layout_rows[c].is_some() {
                prob.coeff[i][k] = g.moment_arms[i][pos] * m.max_isometric_force;
                k += 1;
            }
        }
    }
    let nm = prob.n_muscles;
    for (j, act) in prob.acts.iter().enumerate() {
        if !prob.coeff[nm + j].is_empty() {
            prob.coeff[nm + j][0] = act.optimal_force;
        }
    }
    for (c, r) in prob.layout_rows.iter().enumerate() {
        if let Some(r) = r {
            prob.rhs[*r] = tau[c];
        }
    }
}

/// Solves one frame; if the bounded residuals cannot balance it, solves again with their bounds
/// widened a hundredfold (same weight) and reports the frame. Each problem goes to the dual
/// Newton method first (exact, and fast with few rows), and to the conic program only if that
/// does not converge.
fn solve_frame(prob: &mut Problem) -> Result<(Vec<f64>, Option<String>), KineticsError> {
    // The problem with the residuals' bounds widened first: when its optimum keeps them within
    // their limits it is the bounded problem's optimum too. Otherwise the bounded problem is
    // solved; if it cannot be balanced (no convergence), the widened optimum is reported.
    // Widened: residuals to a hundred times their limits, muscles and contacts to ten times
    // their strength (a frame the model's muscles cannot carry then still loads the feet, with
    // the overload visible in the activations, rather than hanging the body on the residuals).
    let wide = prob.wide_layout.get_or_insert_with(|| {
        let mut layout = prob.layout.clone();
        for a in layout.actuators.iter_mut() {
            if a.name.starts_with("residual_") {
                a.lower *= 100.0;
                a.upper *= 100.0;
            } else if a.upper.is_finite() {
                a.upper *= 10.0;
            }
        }
        layout
    });
    let dual_wide = prob
        .dual_wide
        .get_or_insert_with(|| DualRecruiter::new(wide.clone()));
    dual_wide.prior = prob.prior.clone();
    let dw = dual_wide.solve(&prob.coeff, &prob.rhs);
    if dw.converged {
        prob.reserve_run = false;
        let within = prob
            .layout
            .actuators
            .iter()
            .zip(&dw.activations)
            .all(|(a, x)| *x >= a.lower - 1e-9 && *x <= a.upper + 1e-9);
        prob.dual_frames += 1;
        if within {
            return Ok((dw.activations, None));
        }
        let dual = prob.dual.get_or_insert_with(|| {
            let mut d = DualRecruiter::new(prob.layout.clone());
            // Warm-started, a feasible frame converges in about ten iterations; many more mean
            // the bounded residuals cannot balance it.
            d.max_iterations = 30;
            d
        });
        dual.prior = prob.prior.clone();
        let d = dual.solve(&prob.coeff, &prob.rhs);
        if d.converged {
            return Ok((d.activations, None));
        }
        return Ok((
            dw.activations,
            Some("residuals beyond their limits or muscles beyond their strength".to_string()),
        ));
    }
    // Not balanced by the widened problem's dual: the conic program decides whether the
    // widened problem has a solution at all. One that has none leaves a coordinate the
    // muscles cannot move one way (a swing foot's eversion on a model without evertors), and
    // the same problem with the reserves opened is solved instead. Such frames come in runs:
    // while one lasts, the reserves are opened at once, by the dual method.
    let wide = wide.clone();
    if prob.reserve_run {
        if let Some(x) = solve_with_reserves_dual(prob, &wide) {
            return Ok(x);
        }
    }
    prob.conic_frames += 1;
    let s2 = solve_conic(&mut prob.fallback, || wide.clone(), &prob.coeff, &prob.rhs)?;
    if s2.ok {
        prob.reserve_run = false;
        return Ok((
            s2.activations,
            Some("residuals beyond their limits or muscles beyond their strength".to_string()),
        ));
    }
    if let Some(x) = solve_with_reserves_dual(prob, &wide) {
        return Ok(x);
    }
    let s3 = solve_conic(
        &mut prob.reserve_solver,
        || reserve_layout(&wide),
        &prob.coeff,
        &prob.rhs,
    )?;
    prob.reserve_run = s3.ok;
    let msg = if s3.ok {
        RESERVE_MESSAGE.to_string()
    } else {
        format!("recruitment failed: {} ({})", s3.status, s2.status)
    };
    Ok((s3.activations, Some(msg)))
}

/// One frame by the conic program kept in `slot`, built from `layout` on first use.
fn solve_conic(
    slot: &mut Option<Recruiter>,
    layout: impl FnOnce() -> stride_msk::recruit::Layout,
    coeff: &[Vec<f64>],
    rhs: &[f64],
) -> Result<stride_msk::recruit::Solution, KineticsError> {
    let r = match slot {
        Some(r) => r,
        None => slot.insert(
            Recruiter::new(layout(), coeff, rhs)
                .map_err(|e| KineticsError::Recruitment(e.to_string()))?,
        ),
    };
    r.solve(coeff, rhs)
        .map_err(|e| KineticsError::Recruitment(e.to_string()))
}

/// The widened layout with the reserve actuators opened to ±[`RESERVE_BOUND`].
fn reserve_layout(wide: &stride_msk::recruit::Layout) -> stride_msk::recruit::Layout {
    let mut layout = wide.clone();
    for a in layout.actuators.iter_mut() {
        if a.name.starts_with(RESERVE_PREFIX) {
            a.lower = -RESERVE_BOUND;
            a.upper = RESERVE_BOUND;
        }
    }
    layout
}

/// What a frame whose recruitment needed the reserves reports.
const RESERVE_MESSAGE: &str = "the muscles cannot balance it: reserve actuators used";

/// The widened problem with the reserves opened, by the dual method; None if it does not
/// converge. Marks the run of reserve frames as going on if it does.
fn solve_with_reserves_dual(
    prob: &mut Problem,
    wide: &stride_msk::recruit::Layout,
) -> Option<(Vec<f64>, Option<String>)> {
    let dual = prob
        .reserve_dual
        .get_or_insert_with(|| DualRecruiter::new(reserve_layout(wide)));
    dual.prior = prob.prior.clone();
    let d = dual.solve(&prob.coeff, &prob.rhs);
    prob.reserve_run = d.converged;
    d.converged.then(|| {
        prob.dual_frames += 1;
        (d.activations, Some(RESERVE_MESSAGE.to_string()))
    })
}

/// The reference run (OMC-MGRF): the same model with measured ground reactions; pelvis residuals
/// of `residual_strength` (N, N·m) absorb the dynamic inconsistency between motion and plates.
pub fn measured(
    model: &Model,
    motion: &Motion,
    loads: &ExternalLoads,
    residual_strength: f64,
    opts: &KineticsOptions,
    warnings: &mut Vec<String>,
) -> Result<Kinetics, KineticsError> {
    measured_carried(
        model,
        motion,
        loads,
        None,
        residual_strength,
        opts,
        warnings,
    )
}

/// The coordinates of `motion` at time `t`, linear between its frames (clamped at the ends).
fn coordinates_at(motion: &Motion, t: f64, out: &mut Vec<f64>) {
    let times = &motion.times;
    out.clear();
    let i = times.partition_point(|&x| x < t);
    if i == 0 || i >= times.len() {
        let k = if i == 0 { 0 } else { times.len() - 1 };
        out.extend_from_slice(&motion.q[k]);
        return;
    }
    let (ta, tb) = (times[i - 1], times[i]);
    let w = if tb > ta { (t - ta) / (tb - ta) } else { 0.0 };
    out.extend(
        motion.q[i - 1]
            .iter()
            .zip(&motion.q[i])
            .map(|(a, b)| a * (1.0 - w) + b * w),
    );
}

/// [`measured`], with each external load carried by its body from `carrier` (the motion the
/// loads were measured with, e.g. the optical IK) onto `motion`: its point keeps its place in
/// the body's frame, its force and torque their direction in ground (gravity's, which the
/// floor's reaction follows, not a misregistered foot's). With `motion` driven by IMUs this
/// applies the plates' forces where they act on the IMU-driven feet, so the joint reactions
/// that follow show the motion's effect alone, not the feet's misplacement against the
/// plates (which a prediction, whose forces act on the model's own feet, does not have).
/// `None`: the loads as measured, in ground.
pub fn measured_carried(
    model: &Model,
    motion: &Motion,
    loads: &ExternalLoads,
    carrier: Option<&Motion>,
    residual_strength: f64,
    opts: &KineticsOptions,
    warnings: &mut Vec<String>,
) -> Result<Kinetics, KineticsError> {
    let mut carrier_q = Vec::new();
    let mut carrier_poses = Vec::new();
    warnings.extend(loads.uncovered(&motion.times));
    let mut residuals =
        residual_actuators(model, residual_strength, residual_strength, f64::INFINITY);
    residuals.extend(reserve_actuators(model));
    let mut prob = Problem::new(
        model,
        &[],
        residuals.clone(),
        opts.exponent,
        None,
        opts.cone,
        warnings,
    );
    let joints = reaction::reported_joints(model);
    let feet = contact::foot_geometry(model, opts.ankle_height).map_err(KineticsError::Input)?;
    let mut out = empty_kinetics(model, &joints);
    (out.residual_names, out.residual_coordinates) = residual_names(&prob);
    let mut gw = GeometryWork::default();
    let mut idw = IdWork::default();
    let mut poses = Vec::new();
    let mut tau = Vec::new();
    let mut body_loads = Vec::new();
    for f in 0..motion.times.len() {
        let (q, u, a) = (&motion.q[f], &motion.u[f], &motion.a[f]);
        let mut g = Geometry::default();
        geometry(model, q, &mut gw, &mut g);
        body_poses(model, q, &mut poses);
        match carrier {
            None => loads.at(motion.times[f], &poses, &mut body_loads),
            Some(c) => {
                coordinates_at(c, motion.times[f], &mut carrier_q);
                body_poses(model, &carrier_q, &mut carrier_poses);
                loads.at(motion.times[f], &carrier_poses, &mut body_loads);
                for l in body_loads.iter_mut() {
                    let (from, to) = (&carrier_poses[l.body], &poses[l.body]);
                    l.point = to.apply(&from.inverse().apply(&l.point));
                }
            }
        }
        inverse_dynamics(model, q, u, a, &body_loads, &mut idw, &mut tau);
        fill_muscles_and_actuators(&mut prob, &g, &tau);
        let (x, failure) = solve_frame(&mut prob)?;
        let nm = prob.n_muscles;
        let muscle_forces: Vec<f64> = (0..nm)
            .map(|i| x[i] * model.muscles[i].max_isometric_force)
            .collect();
        // A load belongs to the foot whose subtree holds its body.
        let side_of = |b: usize| -> Option<usize> {
            let mut x = b;
            loop {
                if x == feet[0].calcn || Some(x) == feet[0].toes {
                    return Some(0);
                }
                if x == feet[1].calcn || Some(x) == feet[1].toes {
                    return Some(1);
                }
                match model.bodies[x].joint {
                    Some(j) => x = model.joints[j].parent_body,
                    None => return None,
                }
            }
        };
        let per_foot = [0, 1].map(|side| {
            FootReaction::from_loads(
                body_loads
                    .iter()
                    .filter(|l| side_of(l.body) == Some(side))
                    .map(|l| (l.force, l.point, l.torque)),
            )
        });
        let bm = body_motion(model, q, u, a);
        let jr = joint_reactions(model, &joints, q, &bm, &muscle_forces, &body_loads);
        record(
            &mut out,
            motion.times[f],
            per_foot,
            jr,
            muscle_forces,
            &prob,
            &x,
            failure,
        );
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_foots_centre_of_pressure_and_free_moment_follow_from_its_loads() {
        // 600 N at x = 0.1 and 200 N at x = 0.3 (z = 0.05), plus a 2 N·m twist.
        let loads = [
            (
                Vector3::new(10.0, 600.0, 0.0),
                Vector3::new(0.1, 0.0, 0.05),
                Vector3::zeros(),
            ),
            (
                Vector3::new(0.0, 200.0, 5.0),
                Vector3::new(0.3, 0.0, 0.05),
                Vector3::new(0.0, 2.0, 0.0),
            ),
        ];
        let r = FootReaction::from_loads(loads.into_iter());
        assert!((r.force - Vector3::new(10.0, 800.0, 5.0)).norm() < 1e-12);
        assert!((r.cop.x - 0.15).abs() < 1e-12, "{:?}", r.cop);
        assert!((r.cop.z - 0.05).abs() < 1e-12, "{:?}", r.cop);
        // About the COP: the 2 N·m twist plus the tangential forces' moment, 0.5 − 1.5 − (0.5 −
        // 0.75) N·m.
        assert!((r.free_moment - 1.25).abs() < 1e-9, "{}", r.free_moment);
        // No load: no centre of pressure.
        let none = FootReaction::from_loads(std::iter::empty());
        assert!(none.cop.x.is_nan());
    }

    #[test]
    fn contact_points_switch_at_the_seeds_thresholds_or_ramp() {
        let on_off = ContactParams {
            ramp_start: None,
            ..ContactParams::default()
        };
        assert_eq!(activation(&on_off, 0.029, 1.19), 1.0);
        assert_eq!(activation(&on_off, 0.031, 0.1), 0.0);
        assert_eq!(activation(&on_off, 0.0, 1.21), 0.0);
        let ramp = ContactParams {
            ramp_start: Some(0.5),
            ..ContactParams::default()
        };
        assert_eq!(activation(&ramp, 0.01, 0.5), 1.0);
        assert!((activation(&ramp, 0.0225, 0.5) - 0.5).abs() < 1e-12);
        assert!((activation(&ramp, 0.0, 0.9) - 0.5).abs() < 1e-12);
        assert_eq!(activation(&ramp, 0.03, 0.0), 0.0);
    }

    #[test]
    fn the_friction_pyramid_keeps_tangential_force_within_mu_times_normal() {
        let d = directions(0.5);
        assert_eq!(d[0], Vector3::y());
        for v in &d[1..] {
            assert!((v.y - 1.0).abs() < 1e-12);
            assert!(((v.x * v.x + v.z * v.z).sqrt() - 0.5).abs() < 1e-12);
        }
    }
}

#[cfg(test)]
mod criterion_tests {
    use super::*;
    use stride_msk::builtin::{lower_limb, Subject};

    /// The built-in model standing still in its default pose: both soles on the floor.
    fn standing(opts: &KineticsOptions) -> Kinetics {
        let model = lower_limb(&Subject::new(1.75, 70.0));
        let q = model.default_q();
        let zero = vec![0.0; q.len()];
        let n = 3;
        let motion = Motion {
            times: (0..n).map(|k| k as f64 * 0.01).collect(),
            q: vec![q; n],
            u: vec![zero.clone(); n],
            a: vec![zero; n],
        };
        let mass: f64 = model.bodies.iter().map(|b| b.mass).sum();
        let mut warnings = Vec::new();
        predict(&model, &motion, mass, opts, &mut warnings).expect("standing frame")
    }

    #[test]
    fn known_loads_on_the_pelvis_take_their_share_of_the_ground_reaction() {
        // Standing, a known 100 N upward push on the pelvis leaves the feet and the vertical
        // residual 100 N less to carry; without it they carry the whole weight.
        let model = lower_limb(&Subject::new(1.75, 70.0));
        let mass: f64 = model.bodies.iter().map(|b| b.mass).sum();
        let weight = mass * model.gravity.norm();
        let q = model.default_q();
        let zero = vec![0.0; q.len()];
        let motion = Motion {
            times: vec![0.0, 0.01, 0.02],
            q: vec![q; 3],
            u: vec![zero.clone(); 3],
            a: vec![zero.clone(); 3],
        };
        let ty = model
            .coordinates
            .iter()
            .position(|c| c.name == "pelvis_ty")
            .expect("the built-in model's pelvis_ty");
        let mut push = zero;
        push[ty] = 100.0;
        let opts = KineticsOptions::default();
        let mut warnings = Vec::new();
        for (known, expected) in [(vec![], weight), (vec![push; 3], weight - 100.0)] {
            let k = predict_with_known(&model, &motion, mass, &opts, &known, &mut warnings)
                .expect("standing frames");
            let r = k
                .residual_coordinates
                .iter()
                .position(|&c| c == ty)
                .expect("a vertical residual");
            for (feet, res) in k.feet.iter().zip(&k.residuals) {
                let carried = feet[0].force.y + feet[1].force.y + res[r];
                assert!(
                    (carried - expected).abs() < 1e-3 * weight,
                    "carried {carried} N, expected {expected} N"
                );
            }
        }
    }

    #[test]
    fn reserves_carry_what_the_muscles_cannot_and_are_named() {
        // The built-in model in the air (no contacts; the widened pelvis residuals hold it),
        // its right knee left with one muscle and accelerated the way that muscle cannot pull:
        // no recruitment of muscles, contacts and residuals balances the knee, so the reserve
        // carries its moment and says so. Every other frame needs none.
        let mut model = lower_limb(&Subject::new(1.75, 70.0));
        let knee = model
            .coordinate_index("knee_angle_r")
            .expect("knee_angle_r");
        let q = model.default_q();
        let mut g = stride_msk::kinematics::Geometry::default();
        stride_msk::kinematics::geometry(
            &model,
            &q,
            &mut stride_msk::kinematics::GeometryWork::default(),
            &mut g,
        );
        let arm = |i: usize| {
            model.muscles[i]
                .spanned
                .iter()
                .position(|&c| c == knee)
                .map_or(0.0, |k| g.moment_arms[i][k])
        };
        let kept = (0..model.muscles.len())
            .max_by(|&a, &b| arm(a).abs().total_cmp(&arm(b).abs()))
            .expect("muscles");
        let kept_arm = arm(kept);
        let sign = kept_arm.signum();
        let kept_name = model.muscles[kept].name.clone();
        model
            .muscles
            .retain(|m| m.name == kept_name || !m.spanned.contains(&knee));
        let ty = model.coordinate_index("pelvis_ty").expect("pelvis_ty");
        let mut lifted = q.clone();
        lifted[ty] += 0.3;
        let zero = vec![0.0; q.len()];
        let mut against = zero.clone();
        against[knee] = -sign * 100.0;
        let motion = Motion {
            times: vec![0.0, 0.01, 0.02],
            q: vec![lifted; 3],
            u: vec![zero.clone(); 3],
            a: vec![zero.clone(), against, zero],
        };
        let mass: f64 = model.bodies.iter().map(|b| b.mass).sum();
        let mut warnings = Vec::new();
        // The floor at ground's Y = 0 (a floor calibrated from this motion would sit under the
        // lifted feet).
        let opts = KineticsOptions {
            contact: ContactParams {
                floor: contact::FloorLevel::Ground,
                ..ContactParams::default()
            },
            ..KineticsOptions::default()
        };
        let k = predict(&model, &motion, mass, &opts, &mut warnings).expect("frames");
        assert_eq!(k.reserve_times, vec![0.01], "{:?}", k.failures);
        let (name, peak) = k
            .reserve_peaks
            .iter()
            .max_by(|a, b| a.1.total_cmp(&b.1))
            .expect("a reserve used");
        assert_eq!(name, "knee_angle_r");
        // All of the knee's moment: the one muscle can only pull the other way.
        let mut tau = Vec::new();
        stride_msk::dynamics::inverse_dynamics(
            &model,
            &motion.q[1],
            &motion.u[1],
            &motion.a[1],
            &[],
            &mut Default::default(),
            &mut tau,
        );
        assert!(
            tau[knee] * sign < -1.0 && (peak - tau[knee].abs()).abs() < 0.02 * tau[knee].abs(),
            "knee reserve {peak} N·m for a moment of {} N·m",
            tau[knee]
        );
        assert!(
            k.failures
                .iter()
                .any(|(t, m)| *t == 0.01 && m.contains("reserve")),
            "{:?}",
            k.failures
        );
    }

    #[test]
    fn continuity_leaves_a_steady_stance_as_it_is() {
        // Standing still, each frame's optimum is the last one's: holding the contact forces
        // towards their previous values changes nothing, at any time constant.
        let model = lower_limb(&Subject::new(1.75, 70.0));
        let weight: f64 = model.bodies.iter().map(|b| b.mass).sum::<f64>() * model.gravity.norm();
        let seed = standing(&KineticsOptions {
            contact: ContactParams {
                continuity_s: None,
                ..ContactParams::default()
            },
            ..KineticsOptions::default()
        });
        for tau in [0.01, 0.05, 0.5] {
            let held = standing(&KineticsOptions {
                contact: ContactParams {
                    continuity_s: Some(tau),
                    ..ContactParams::default()
                },
                ..KineticsOptions::default()
            });
            for (a, b) in held.feet.iter().flatten().zip(seed.feet.iter().flatten()) {
                assert!(
                    (a.force - b.force).norm() < 1e-6 * weight,
                    "τ {tau}: {a:?} vs {b:?}"
                );
            }
        }
    }

    #[test]
    fn contact_speeds_are_taken_against_the_floors_own_velocity() {
        // The built-in model standing on a belt that carries it backwards at 1.5 m/s (faster
        // than the seed's 1.2 m/s): every sole point moves at the belt's speed in ground.
        let model = lower_limb(&Subject::new(1.75, 70.0));
        let weight: f64 = model.bodies.iter().map(|b| b.mass).sum::<f64>() * model.gravity.norm();
        let [tx, _, _] = translation::root_translation_coords(&model).expect("free pelvis");
        let belt = -1.5;
        let n = 3;
        let mut motion = Motion {
            times: Vec::new(),
            q: Vec::new(),
            u: Vec::new(),
            a: Vec::new(),
        };
        for k in 0..n {
            let t = k as f64 * 0.01;
            let mut q = model.default_q();
            q[tx] += belt * t;
            let mut u = vec![0.0; q.len()];
            u[tx] = belt;
            motion.times.push(t);
            motion.q.push(q);
            motion.u.push(u);
            motion.a.push(vec![0.0; model.default_q().len()]);
        }
        let mass = weight / model.gravity.norm();
        let run = |floor_velocity: Vector3<f64>| {
            let opts = KineticsOptions {
                contact: ContactParams {
                    floor_velocity,
                    ..ContactParams::default()
                },
                ..KineticsOptions::default()
            };
            let mut warnings = Vec::new();
            predict(&model, &motion, mass, &opts, &mut warnings).expect("belt frames")
        };
        let vertical = |k: &Kinetics| k.feet[1][0].force.y + k.feet[1][1].force.y;
        // Against the belt the feet stand still: the floor carries the body.
        let on_belt = run(Vector3::new(belt, 0.0, 0.0));
        assert!(
            (vertical(&on_belt) - weight).abs() < 10.5,
            "{}",
            vertical(&on_belt)
        );
        // Against ground they slip at 1.5 m/s: no point is active and the floor carries nothing.
        let in_ground = run(Vector3::zeros());
        assert!(
            vertical(&in_ground).abs() < 1e-6,
            "{}",
            vertical(&in_ground)
        );
    }

    #[test]
    fn the_contact_criterion_options_reach_the_recruitment_and_keep_the_balance() {
        let model = lower_limb(&Subject::new(1.75, 70.0));
        let weight: f64 = model.bodies.iter().map(|b| b.mass).sum::<f64>() * model.gravity.norm();
        let seed = KineticsOptions::default();
        let quadratic = KineticsOptions {
            contact: ContactParams {
                exponent: Some(2),
                ..ContactParams::default()
            },
            ..KineticsOptions::default()
        };
        let per_foot = KineticsOptions {
            contact: ContactParams {
                share: contact::StrengthShare::Foot,
                ..ContactParams::default()
            },
            ..KineticsOptions::default()
        };
        let heavy_residuals = KineticsOptions {
            residual_weight: 1e3,
            ..KineticsOptions::default()
        };
        let runs = [&seed, &quadratic, &per_foot, &heavy_residuals].map(standing);
        for k in &runs {
            let f = &k.feet[1];
            let total = f[0].force.y + f[1].force.y;
            // The floor carries the body (the residuals hold at most 10 N).
            assert!((total - weight).abs() < 10.5, "{total} vs {weight}");
            // Standing square: each foot about half.
            assert!((f[0].force.y - f[1].force.y).abs() < 0.1 * weight, "{f:?}");
            // The criterion's terms are recorded and positive where used.
            assert!(k.criterion[1][0] > 0.0 && k.criterion[1][1] > 0.0);
        }
        let share = |k: &Kinetics| k.criterion[1][1] / k.criterion[1].iter().sum::<f64>();
        // Contact activations are far below 1: the quadratic term weighs them more than the
        // cubic one, so their share of the criterion grows.
        assert!(
            share(&runs[1]) > 2.0 * share(&runs[0]),
            "{} vs {}",
            share(&runs[1]),
            share(&runs[0])
        );
        // With every point down, sharing the strength per foot changes nothing.
        for (a, b) in runs[0].feet[1].iter().zip(&runs[2].feet[1]) {
            assert!((a.force - b.force).norm() < 1e-6 * weight, "{a:?} {b:?}");
        }
        // Heavier residuals are used less: the legs and the floor take over what the seed's
        // weight left to them (a standing frame needs none).
        let used = |k: &Kinetics| k.residual_magnitudes[1][0] + k.residual_magnitudes[1][1];
        assert!(used(&runs[0]) > 0.0);
        assert!(
            used(&runs[3]) < 0.1 * used(&runs[0]),
            "{} vs {}",
            used(&runs[3]),
            used(&runs[0])
        );
    }
}
