//! Knee (and ankle) alignment: the thigh, shank and foot registrations of an orientation fit
//! turned so that the model's hinges lie on the functional axes the segments' motion shows
//! ([`align_knees`]), with its options ([`KneeAxes`]).

use super::axes::{estimate_axes, estimate_axes_from_orientations, heading_correction, model_axes};
use crate::kinetics::orientation_ik::{rotation_vector, OrientationIk};
use nalgebra::{Matrix3, Rotation3, Vector3};
use stride_core::body::Segment;
use stride_msk::model::Model;

/// How a functional knee axis changes the thigh and shank registrations.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum KneeAxisAlignment {
    /// Turn each segment's registration about its long axis (the N-pose's blind direction).
    Heading,
    /// The smallest rotation that puts the model's axis on the functional one.
    Full,
}

/// What the functional knee axis is estimated from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AxisSource {
    /// The segments' angular velocities ([`estimate_axes`], Seel et al. 2014).
    Gyroscopes,
    /// The segments' orientations ([`estimate_axes_from_orientations`]).
    Orientations,
}

/// What becomes of each foot's registration when the knee alignment turns its shank.
///
/// The model's ankle axis is fixed in the shank body (gait2392's is oblique, 10° from the
/// tibia's Z in the transverse plane): turning the shank's registration turns that axis under a
/// foot whose registration stayed as the N-pose left it, and the fit then bends the subtalar
/// joint to reconcile them.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnkleAlignment {
    /// The foot's registration stays as the N-pose left it.
    Off,
    /// The foot's registration turns with its shank's: in the N-pose both bodies' targets turn
    /// by the same world rotation, so the model's ankle and subtalar stay in their default pose
    /// there (the foot's sole stays level: the shank's turn is about its long axis, which
    /// stands vertical in the N-pose).
    FollowShank,
    /// The foot's registration turns about the foot's vertical axis so that the model's ankle
    /// axis lies, seen from above, along the functional one estimated from the shank's and
    /// foot's relative orientations ([`estimate_axes_from_orientations`]), after the knee's turn.
    Orientations,
}

/// Functional knee axes: where from, how they turn the registrations, and what the feet do.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct KneeAxes {
    pub source: AxisSource,
    pub alignment: KneeAxisAlignment,
    pub ankle: AnkleAlignment,
}

/// Per frame, per stride segment: the segment-to-world orientation and the angular velocity
/// in the segment's frame.
pub type SegmentMotion = Vec<(Matrix3<f64>, Vector3<f64>)>;

/// Puts each knee of the model on the functional axis estimated from the thigh's and shank's
/// motion (`frames`), by turning their registrations in `ik`, and the feet as `how.ankle` says
/// (`calibration`: the segments' measured orientations in the N-pose, by segment). Returns one
/// note per knee and foot: the correction or why none.
pub fn align_knees(
    model: &Model,
    ik: &mut OrientationIk,
    frames: &[SegmentMotion],
    calibration: &[Matrix3<f64>],
    how: KneeAxes,
) -> Vec<String> {
    let alignment = how.alignment;
    let mut notes = Vec::new();
    for (thigh, shank, foot) in [
        (
            Segment::RightUpperLeg,
            Segment::RightLowerLeg,
            Segment::RightFoot,
        ),
        (
            Segment::LeftUpperLeg,
            Segment::LeftLowerLeg,
            Segment::LeftFoot,
        ),
    ] {
        let targets = &ik.mapping().targets;
        let (Some(kt), Some(ks)) = (
            targets.iter().position(|t| t.segment == thigh),
            targets.iter().position(|t| t.segment == shank),
        ) else {
            continue;
        };
        let (bt, bs) = (targets[kt].body, targets[ks].body);
        let Some((coord, axis_thigh, axis_shank)) = model_axes(model, bt, bs) else {
            notes.push(format!(
                "{} → {}: no rotational coordinate between the bodies: knee axis not aligned",
                model.bodies[bt].name, model.bodies[bs].name
            ));
            continue;
        };
        let a1 = ik.registration(kt) * axis_thigh;
        let a2 = ik.registration(ks) * axis_shank;
        let name = &model.coordinates[coord].name;
        let estimate = match how.source {
            AxisSource::Gyroscopes => {
                let w1: Vec<Vector3<f64>> = frames.iter().map(|f| f[thigh.index()].1).collect();
                let w2: Vec<Vector3<f64>> = frames.iter().map(|f| f[shank.index()].1).collect();
                estimate_axes(&w1, &w2, (a1, a2))
            }
            AxisSource::Orientations => {
                let rel: Vec<Matrix3<f64>> = frames
                    .iter()
                    .map(|f| f[thigh.index()].0.transpose() * f[shank.index()].0)
                    .collect();
                estimate_axes_from_orientations(&rel, (a1, a2))
            }
        };
        let (source, unit) = match how.source {
            AxisSource::Gyroscopes => ("gyroscopes, Seel et al. 2014", "rad/s"),
            AxisSource::Orientations => ("orientations", "rad"),
        };
        match estimate {
            Err(e) => notes.push(format!("{name}: knee axis not aligned: {e}")),
            Ok(axes) => {
                let turn = |from: &Vector3<f64>, to: &Vector3<f64>| match alignment {
                    KneeAxisAlignment::Heading => heading_correction(&Vector3::y(), from, to),
                    KneeAxisAlignment::Full => Rotation3::rotation_between(from, to)
                        .map_or(Matrix3::identity(), |r| *r.matrix()),
                };
                let (r1, r2) = (turn(&a1, &axes.proximal), turn(&a2, &axes.distal));
                let deg = |r: &Matrix3<f64>| rotation_vector(r).norm().to_degrees();
                notes.push(format!(
                    "{name}: functional axis ({source}, {} samples, residual {:.3} {unit}) {:.1}° from the model's in the {}, {:.1}° in the {}: registrations turned {:.1}° / {:.1}°",
                    axes.samples,
                    axes.residual,
                    a1.angle(&axes.proximal).to_degrees(),
                    thigh.name(),
                    a2.angle(&axes.distal).to_degrees(),
                    shank.name(),
                    deg(&r1),
                    deg(&r2),
                ));
                ik.rotate_registration(kt, &r1);
                ik.rotate_registration(ks, &r2);
                if let Some(note) = align_foot(
                    model,
                    ik,
                    frames,
                    calibration,
                    (shank, foot),
                    &r2,
                    how.ankle,
                ) {
                    notes.push(note);
                }
            }
        }
    }
    notes
}

/// The foot's part of [`align_knees`] once `shank`'s registration has turned by `shank_turn`
/// (a rotation in the shank's frame).
fn align_foot(
    model: &Model,
    ik: &mut OrientationIk,
    frames: &[SegmentMotion],
    calibration: &[Matrix3<f64>],
    (shank, foot): (Segment, Segment),
    shank_turn: &Matrix3<f64>,
    how: AnkleAlignment,
) -> Option<String> {
    if how == AnkleAlignment::Off {
        return None;
    }
    let targets = &ik.mapping().targets;
    let ks = targets.iter().position(|t| t.segment == shank)?;
    let kf = targets.iter().position(|t| t.segment == foot)?;
    let (bs, bf) = (targets[ks].body, targets[kf].body);
    let (cs, cf) = (
        calibration.get(shank.index())?,
        calibration.get(foot.index())?,
    );
    let deg = |r: &Matrix3<f64>| rotation_vector(r).norm().to_degrees();
    let turn = match how {
        AnkleAlignment::Off => return None,
        AnkleAlignment::FollowShank => {
            // The shank's turn in the world in the N-pose, seen in the foot's frame there.
            let world = cs * shank_turn * cs.transpose();
            let r = cf.transpose() * world * cf;
            ik.rotate_registration(kf, &r);
            return Some(format!(
                "{}: registration turned {:.1}° with the {}",
                foot.name(),
                deg(&r),
                shank.name()
            ));
        }
        AnkleAlignment::Orientations => {
            let Some((coord, axis_shank, axis_foot)) = model_axes(model, bs, bf) else {
                return Some(format!(
                    "{} → {}: no rotational coordinate between the bodies: ankle axis not aligned",
                    model.bodies[bs].name, model.bodies[bf].name
                ));
            };
            let a1 = ik.registration(ks) * axis_shank;
            let a2 = ik.registration(kf) * axis_foot;
            let rel: Vec<Matrix3<f64>> = frames
                .iter()
                .map(|f| f[shank.index()].0.transpose() * f[foot.index()].0)
                .collect();
            let name = &model.coordinates[coord].name;
            match estimate_axes_from_orientations(&rel, (a1, a2)) {
                Err(e) => return Some(format!("{name}: ankle axis not aligned: {e}")),
                Ok(axes) => {
                    let r = heading_correction(&Vector3::y(), &a2, &axes.distal);
                    let note = format!(
                        "{name}: functional axis (orientations, {} samples, residual {:.3} rad) {:.1}° from the model's in the {}, {:.1}° in the {}: foot registration turned {:.1}°",
                        axes.samples,
                        axes.residual,
                        a1.angle(&axes.proximal).to_degrees(),
                        shank.name(),
                        a2.angle(&axes.distal).to_degrees(),
                        foot.name(),
                        deg(&r)
                    );
                    (r, note)
                }
            }
        }
    };
    ik.rotate_registration(kf, &turn.0);
    Some(turn.1)
}

#[cfg(test)]
mod tests {
    use super::*;
    use stride_msk::kinematics::body_poses;

    /// A walk of the built-in model (2.5 strides at 100 Hz) whose subject stood in the N-pose
    /// with the right leg turned in by 12° (hip rotation), foot and all; the registration takes
    /// the model's default pose for it. Returns the model, the mapping (the right foot left out
    /// unless `with_foot`), the N-pose orientations, the walk's coordinates, and per frame the
    /// segments' orientations and their motion.
    #[allow(clippy::type_complexity)]
    fn walk_with_a_leg_turned_in_the_n_pose(
        with_foot: bool,
    ) -> (
        Model,
        crate::kinetics::mapping::Mapping,
        Vec<Matrix3<f64>>,
        Vec<Vec<f64>>,
        Vec<Vec<Matrix3<f64>>>,
        Vec<SegmentMotion>,
    ) {
        use crate::kinetics::mapping::Mapping;
        use stride_core::body::SEGMENT_COUNT;
        use stride_msk::builtin::{lower_limb, Subject};
        let model = lower_limb(&Subject::new(1.75, 70.0));
        let mut mapping = Mapping::default_for(&model).expect("maps");
        if !with_foot {
            mapping.targets.retain(|t| t.segment != Segment::RightFoot);
        }
        let coord = |n: &str| model.coordinate_index(n).expect(n);
        let q0 = model.default_q();
        let segments_at = |q: &[f64]| {
            let mut poses = Vec::new();
            body_poses(&model, q, &mut poses);
            let mut r = vec![Matrix3::identity(); SEGMENT_COUNT];
            for t in &mapping.targets {
                r[t.segment.index()] = poses[t.body].rot;
            }
            r
        };
        let mut q_cal = q0.clone();
        q_cal[coord("hip_rotation_r")] = 12f64.to_radians();
        let cal = segments_at(&q_cal);
        let (dt, n) = (0.01, 250);
        let walk: Vec<Vec<f64>> = (0..=n)
            .map(|k| {
                let ph = 2.0 * std::f64::consts::PI * k as f64 * dt;
                let mut q = q0.clone();
                for (name, v) in [
                    ("pelvis_rotation", 0.1 * ph.sin()),
                    ("pelvis_list", 0.05 * (2.0 * ph + 0.3).sin()),
                    ("pelvis_tilt", 0.04 * (2.0 * ph).cos()),
                    ("hip_flexion_r", 0.1 + 0.4 * ph.sin()),
                    ("hip_adduction_r", 0.05 * (ph + 0.5).sin()),
                    (
                        "hip_rotation_r",
                        12f64.to_radians() + 0.06 * (2.0 * ph).sin(),
                    ),
                    ("knee_angle_r", -0.55 * (1.0 - (ph + 1.2).cos())),
                    ("ankle_angle_r", 0.2 * (ph + 2.0).sin()),
                    ("subtalar_angle_r", 0.08 * (ph + 0.4).sin()),
                ] {
                    q[coord(name)] = v;
                }
                q
            })
            .collect();
        let orientations: Vec<Vec<Matrix3<f64>>> = walk.iter().map(|q| segments_at(q)).collect();
        let frames: Vec<SegmentMotion> = (0..n)
            .map(|k| {
                (0..SEGMENT_COUNT)
                    .map(|s| {
                        let (a, b) = (orientations[k][s], orientations[k + 1][s]);
                        let w =
                            crate::kinetics::orientation_ik::rotation_vector(&(a.transpose() * b))
                                / dt;
                        (a, w)
                    })
                    .collect()
            })
            .collect();
        (model, mapping, cal, walk, orientations, frames)
    }

    /// Worst error over the walk of each named coordinate, degrees.
    fn worst_errors(
        model: &Model,
        ik: &mut OrientationIk,
        walk: &[Vec<f64>],
        orientations: &[Vec<Matrix3<f64>>],
        names: &[&str],
    ) -> Vec<f64> {
        let mut q = model.default_q();
        let cs: Vec<usize> = names
            .iter()
            .map(|n| model.coordinate_index(n).expect(n))
            .collect();
        let mut worst = vec![0f64; cs.len()];
        for (k, truth) in walk.iter().enumerate().take(orientations.len() - 1) {
            ik.solve(model, &orientations[k], &mut q);
            for (w, &c) in worst.iter_mut().zip(&cs) {
                *w = w.max((q[c] - truth[c]).abs().to_degrees());
            }
        }
        worst
    }

    /// Aligning the knee recovers the walk's hip rotation, which the N-pose registration gets
    /// wrong (the foot, turned with the leg, left out: see the next test).
    #[test]
    fn aligning_the_knee_removes_a_leg_turned_in_the_n_pose() {
        use crate::kinetics::orientation_ik::IkSettings;
        let (model, mapping, cal, walk, orientations, frames) =
            walk_with_a_leg_turned_in_the_n_pose(false);
        let plain = worst_errors(
            &model,
            &mut OrientationIk::new(&model, mapping.clone(), &cal, IkSettings::default()),
            &walk,
            &orientations,
            &["hip_rotation_r"],
        )[0];
        assert!(
            plain > 8.0,
            "the N-pose registration should be off: {plain:.2}°"
        );
        for source in [AxisSource::Orientations, AxisSource::Gyroscopes] {
            let mut ik = OrientationIk::new(&model, mapping.clone(), &cal, IkSettings::default());
            let notes = align_knees(
                &model,
                &mut ik,
                &frames,
                &cal,
                KneeAxes {
                    source,
                    alignment: KneeAxisAlignment::Heading,
                    ankle: AnkleAlignment::Off,
                },
            );
            assert!(
                notes[0].starts_with("knee_angle_r: functional axis"),
                "{notes:?}"
            );
            let aligned =
                worst_errors(&model, &mut ik, &walk, &orientations, &["hip_rotation_r"])[0];
            assert!(aligned < 0.5, "{source:?}: {aligned:.2}° ({notes:?})");
        }
    }

    /// With the foot fitted too, a shank turned without its foot leaves the model's ankle and
    /// subtalar to make up the turn; turned with the shank, the foot needs none of it.
    #[test]
    fn a_foot_turned_with_its_shank_keeps_the_ankle_and_subtalar_right() {
        use crate::kinetics::orientation_ik::IkSettings;
        let (model, mapping, cal, walk, orientations, frames) =
            walk_with_a_leg_turned_in_the_n_pose(true);
        let names = ["hip_rotation_r", "subtalar_angle_r", "ankle_angle_r"];
        let settings = IkSettings {
            hold_subtalar: false,
            ..IkSettings::default()
        };
        let run = |ankle: AnkleAlignment| {
            let mut ik = OrientationIk::new(&model, mapping.clone(), &cal, settings);
            let notes = align_knees(
                &model,
                &mut ik,
                &frames,
                &cal,
                KneeAxes {
                    source: AxisSource::Orientations,
                    alignment: KneeAxisAlignment::Heading,
                    ankle,
                },
            );
            (
                worst_errors(&model, &mut ik, &walk, &orientations, &names),
                notes,
            )
        };
        let (off, _) = run(AnkleAlignment::Off);
        assert!(
            off[0] > 2.0 || off[1] > 2.0,
            "the unturned foot should pull the fit: {off:?}"
        );
        let (follow, notes) = run(AnkleAlignment::FollowShank);
        assert!(
            notes
                .iter()
                .any(|n| n.starts_with("right_foot: registration turned")),
            "{notes:?}"
        );
        for (name, e) in names.iter().zip(&follow) {
            assert!(*e < 0.5, "{name}: {e:.2}° ({follow:?}, {notes:?})");
        }
    }
}
