//! The model's pose from the segments rebuilt from the trial's markers, for a trial with no IK
//! of its own (a C3D walk): the segments' orientations fitted with the IMU run's own orientation
//! fit ([`stride_host::kinetics::orientation_ik`]) and mapping — registered on the synthetic
//! N-pose the rebuilt motion starts from, so that both runs read the segments alike — and the
//! model's hip joint centres put on the rebuilt ones (the rebuilt pelvis' origin is their
//! midpoint). [`super::reference_ik`] places the trial's markers on the model's bodies from
//! these poses and solves its marker IK on them, so the reference still stands on the markers.

use nalgebra::{DMatrix, DVector, Matrix3, Vector3};
use stride_core::body::{Segment, SEGMENT_COUNT};
use stride_host::kinetics::mapping::Mapping;
use stride_host::kinetics::orientation_ik::{IkSettings, OrientationIk};
use stride_msk::kinematics::body_poses;
use stride_msk::model::{Model, MotionType, Xform};
use stride_sim::imu::Motion;
use stride_sim::mocap::MarkerMotion;

/// The model's coordinates at each recording time of `times` that the rebuilt motion covers
/// (None elsewhere), fitted to the rebuilt segments by `mapping`.
pub(crate) fn segment_poses(
    model: &Model,
    mapping: &Mapping,
    motion: &MarkerMotion,
    times: &[f64],
) -> Vec<Option<Vec<f64>>> {
    let rotations = |t_sim: f64| -> [Matrix3<f64>; SEGMENT_COUNT] {
        motion
            .poses(t_sim)
            .map(|p| *p.rotation.to_rotation_matrix().matrix())
    };
    // The rebuilt motion stands in the N-pose at its start, as the virtual IMUs calibrate.
    let calibration = rotations(0.0);
    let mut ik = OrientationIk::new(model, mapping.clone(), &calibration, IkSettings::default());
    let hips = Hips::new(model, mapping);
    let (start, end) = motion.recording_span();
    let mut q = model.default_q();
    let mut poses = Vec::new();
    times
        .iter()
        .map(|&t| {
            if !(t >= start - 1e-9 && t <= end + 1e-9) {
                return None;
            }
            let t_sim = motion.sim_time(t);
            ik.solve(model, &rotations(t_sim), &mut q);
            if let Some(h) = &hips {
                let rebuilt = motion.poses(t_sim);
                let target = [Segment::RightUpperLeg, Segment::LeftUpperLeg]
                    .map(|s| rebuilt[s.index()].origin);
                h.place(model, &mut q, (target[0] + target[1]) * 0.5, &mut poses);
            }
            Some(q.clone())
        })
        .collect()
}

/// The model's root translation that puts its hip joint centres (the thigh bodies' origins)
/// where the rebuilt thighs start.
struct Hips {
    /// The thigh bodies, right and left.
    thighs: [usize; 2],
    /// The root joint's translational coordinates.
    coords: Vec<usize>,
}

impl Hips {
    /// None where the mapping has no thigh or the model's root does not translate.
    fn new(model: &Model, mapping: &Mapping) -> Option<Hips> {
        let body = |s: Segment| {
            mapping
                .targets
                .iter()
                .find(|t| t.segment == s)
                .map(|t| t.body)
        };
        let thighs = [body(Segment::RightUpperLeg)?, body(Segment::LeftUpperLeg)?];
        let coords: Vec<usize> = (0..model.coordinates.len())
            .filter(|&c| {
                let k = &model.coordinates[c];
                k.motion == MotionType::Translational && !k.locked
            })
            .filter(|&c| {
                model
                    .joints
                    .iter()
                    .any(|j| j.coords.contains(&c) && j.parent_body == 0)
            })
            .collect();
        (!coords.is_empty()).then_some(Hips { thighs, coords })
    }

    fn midpoint(&self, model: &Model, q: &[f64], poses: &mut Vec<Xform>) -> Vector3<f64> {
        body_poses(model, q, poses);
        (poses[self.thighs[0]].trans + poses[self.thighs[1]].trans) * 0.5
    }

    /// Sets the translation so that the hips' midpoint lies at `target`: least squares over
    /// the translation's effect on it (one step: a root translation moves every body alike).
    fn place(&self, model: &Model, q: &mut [f64], target: Vector3<f64>, poses: &mut Vec<Xform>) {
        let here = self.midpoint(model, q, poses);
        let mut jac = DMatrix::<f64>::zeros(3, self.coords.len());
        for (j, &c) in self.coords.iter().enumerate() {
            let keep = q[c];
            q[c] = keep + 1.0;
            let moved = self.midpoint(model, q, poses);
            q[c] = keep;
            for i in 0..3 {
                jac[(i, j)] = moved[i] - here[i];
            }
        }
        let miss = DVector::from_column_slice((target - here).as_slice());
        if let Ok(step) = jac.svd(true, true).solve(&miss, 1e-9) {
            for (j, &c) in self.coords.iter().enumerate() {
                q[c] += step[j];
            }
        }
    }
}
