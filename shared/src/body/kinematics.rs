//! Segment kinematics from orientations: joint centres and COM positions through the chain from
//! the pelvis, and joint angles in ISB joint coordinate systems.

use super::anthropometry::{BodyModel, Dimensions};
use super::{Segment, Side, SEGMENT_COUNT};
use crate::math::{Quat, Vec3};

/// World positions of every segment's origin (proximal joint), given segment-to-world
/// orientations and the pelvis origin.
pub fn origins(
    dims: &Dimensions,
    orientation: &[Quat; SEGMENT_COUNT],
    pelvis: Vec3,
) -> [Vec3; SEGMENT_COUNT] {
    origins_from(
        &Segment::ALL.map(|s| dims.joint_offset(s)),
        orientation,
        pelvis,
    )
}

/// [`origins`] with each segment's joint offset given ([`BodyModel::joint_offsets`], kept by the
/// hub rather than rebuilt at every frame).
pub fn origins_from(
    joint_offsets: &[Vec3; SEGMENT_COUNT],
    orientation: &[Quat; SEGMENT_COUNT],
    pelvis: Vec3,
) -> [Vec3; SEGMENT_COUNT] {
    let mut p = [Vec3::ZERO; SEGMENT_COUNT];
    // Segment::ALL lists parents before children.
    for s in Segment::ALL {
        p[s.index()] = match s.parent() {
            None => pelvis,
            Some(parent) => {
                p[parent.index()] + orientation[parent.index()].rotate(joint_offsets[s.index()])
            }
        };
    }
    p
}

/// World positions of every segment's COM.
pub fn com_positions(
    model: &BodyModel,
    orientation: &[Quat; SEGMENT_COUNT],
    origins: &[Vec3; SEGMENT_COUNT],
) -> [Vec3; SEGMENT_COUNT] {
    let mut c = [Vec3::ZERO; SEGMENT_COUNT];
    for i in 0..SEGMENT_COUNT {
        c[i] = origins[i] + orientation[i].rotate(model.segments[i].com);
    }
    c
}

/// Heel and toe of each foot relative to the pelvis origin, world axes: `[side][heel, toe]`.
pub fn foot_points_relative(
    dims: &Dimensions,
    orientation: &[Quat; SEGMENT_COUNT],
    origins: &[Vec3; SEGMENT_COUNT],
) -> [[Vec3; 2]; 2] {
    let pelvis = origins[Segment::Pelvis.index()];
    let pts = dims.foot_points();
    Side::BOTH.map(|side| {
        let f = side.foot().index();
        pts.map(|p| origins[f] + orientation[f].rotate(p) - pelvis)
    })
}

/// Cardan angles (a, b, c) of `R = Rz(a) Rx(b) Ry(c)`: the ISB sequence for the lower limb
/// (flexion about the proximal Z, ab/adduction about the floating X, rotation about the distal
/// Y; Grood & Suntay 1983 for the knee; Wu et al. 2002).
pub fn zxy_angles(r: Quat) -> (f32, f32, f32) {
    let m = r.matrix();
    let b = libm::asinf(crate::math::clamp(m[2][1], -1.0, 1.0));
    let c = libm::atan2f(-m[2][0], m[2][2]);
    let a = libm::atan2f(-m[0][1], m[1][1]);
    (a, b, c)
}

/// Lower-limb joint angles of one side, radians.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LegAngles {
    /// Hip flexion (+) / extension.
    pub hip_flexion: f32,
    /// Hip adduction (+) / abduction.
    pub hip_adduction: f32,
    /// Hip internal (+) / external rotation.
    pub hip_rotation: f32,
    /// Knee flexion (+).
    pub knee_flexion: f32,
    /// Ankle dorsiflexion (+) / plantar flexion.
    pub ankle_dorsiflexion: f32,
}

/// Joint angles of one side from segment-to-world orientations.
pub fn leg_angles(orientation: &[Quat; SEGMENT_COUNT], side: Side) -> LegAngles {
    let rel = |parent: Segment, child: Segment| {
        orientation[parent.index()].conj() * orientation[child.index()]
    };
    let (hf, ha, hr) = zxy_angles(rel(Segment::Pelvis, side.thigh()));
    let (kf, _, _) = zxy_angles(rel(side.thigh(), side.shank()));
    let (af, _, _) = zxy_angles(rel(side.shank(), side.foot()));
    // The right leg's Z points laterally: adduction is a negative rotation about X there,
    // internal rotation a positive one about Y; mirrored on the left.
    let s = side.sign();
    LegAngles {
        hip_flexion: hf,
        hip_adduction: -s * ha,
        hip_rotation: s * hr,
        knee_flexion: -kf,
        ankle_dorsiflexion: af,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cardan_angles_round_trip() {
        let (a, b, c) = (0.4f32, -0.2f32, 0.3f32);
        let r = Quat::from_axis_angle(Vec3::new(0.0, 0.0, 1.0), a)
            * Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), b)
            * Quat::from_axis_angle(Vec3::new(0.0, 1.0, 0.0), c);
        let (x, y, z) = zxy_angles(r);
        assert!((x - a).abs() < 1e-5 && (y - b).abs() < 1e-5 && (z - c).abs() < 1e-5);
    }

    #[test]
    fn a_flexed_knee_puts_the_ankle_behind_and_reads_as_flexion() {
        let model = BodyModel::from_height_mass(1.75, 70.0);
        let mut q = [Quat::IDENTITY; SEGMENT_COUNT];
        let flex = 0.5f32;
        let back = Quat::from_axis_angle(Vec3::new(0.0, 0.0, 1.0), -flex);
        for s in [Segment::RightLowerLeg, Segment::RightFoot] {
            q[s.index()] = back;
        }
        let p = origins(&model.dims, &q, Vec3::new(0.0, 1.0, 0.0));
        let ankle = p[Segment::RightFoot.index()];
        let knee = p[Segment::RightLowerLeg.index()];
        assert!(ankle.x < knee.x - 0.1, "ankle behind the knee");
        let a = leg_angles(&q, Side::Right);
        assert!(
            (a.knee_flexion - flex).abs() < 1e-5
                && a.ankle_dorsiflexion.abs() < 1e-5
                && a.hip_flexion.abs() < 1e-6
        );
        assert!(
            (p[Segment::RightUpperLeg.index()].z - 0.0875).abs() < 1e-6,
            "right hip on +Z"
        );
    }
}
