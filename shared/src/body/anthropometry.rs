//! Segment lengths, masses, centres of mass and inertia, scaled from body height and mass.
//!
//! Geometry: each segment's origin is its proximal joint (the pelvis' origin is the midpoint of
//! the hip joint centres). In N-pose every segment frame is aligned with the world (X anterior,
//! Y up, Z right), arms hanging, so `joint_offset` (the child's origin in its parent's frame)
//! and the COM positions are fixed vectors.
//!
//! Lengths: fractions of body height H after Winter, *Biomechanics and Motor Control of Human
//! Movement*, 4th ed. (2009), Fig. 4.1 — thigh 0.245 H, shank 0.246 H, ankle height 0.039 H,
//! foot 0.152 H, shoulder height 0.818 H, shoulder width 0.259 H, upper arm 0.186 H, forearm
//! 0.146 H, hand 0.108 H; hip joint centres 0.10 H apart (about half the hip breadth, 0.191 H).
//! Mass fractions and COM positions: Winter (2009), Table 4.1 (the trunk is thorax + abdomen,
//! 0.355 of body mass; the shoulder girdle segments carry no mass of their own). Radii of
//! gyration about the COM for all three axes, as fractions of segment length: de Leva, *J.
//! Biomech.* 29(9):1223–1230 (1996), Table 4 (male).

use super::{Segment, SEGMENT_COUNT};
use crate::math::Vec3;

/// Measured body dimensions, m. Any left at zero is scaled from height.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MeasuredDimensions {
    pub foot_length: f32,
    /// Floor to the hip joint centre (about the greater trochanter).
    pub hip_height: f32,
    /// Floor to the knee joint centre.
    pub knee_height: f32,
    /// Floor to the ankle joint centre (lateral malleolus).
    pub ankle_height: f32,
    /// Between the hip joint centres.
    pub hip_width: f32,
    /// Between the shoulder joint centres.
    pub shoulder_width: f32,
}

/// Segment lengths, m.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dimensions {
    pub height: f32,
    pub hip_width: f32,
    pub thigh: f32,
    pub shank: f32,
    pub ankle_height: f32,
    pub foot_length: f32,
    /// Hip joint centres to the lumbosacral joint (trunk origin), vertical.
    pub pelvis_height: f32,
    /// Lumbosacral joint to C7 (shoulder level).
    pub trunk: f32,
    /// C7 to the vertex.
    pub head: f32,
    pub shoulder_width: f32,
    pub upper_arm: f32,
    pub forearm: f32,
    pub hand: f32,
}

impl Dimensions {
    pub fn from_height(h: f32) -> Self {
        let hip_height = (0.245 + 0.246 + 0.039) * h;
        let pelvis_height = 0.07 * h;
        Dimensions {
            height: h,
            hip_width: 0.10 * h,
            thigh: 0.245 * h,
            shank: 0.246 * h,
            ankle_height: 0.039 * h,
            foot_length: 0.152 * h,
            pelvis_height,
            trunk: 0.818 * h - hip_height - pelvis_height,
            head: 0.182 * h,
            shoulder_width: 0.259 * h,
            upper_arm: 0.186 * h,
            forearm: 0.146 * h,
            hand: 0.108 * h,
        }
    }

    /// Height-scaled dimensions with the measured ones put in.
    pub fn measured(h: f32, m: &MeasuredDimensions) -> Self {
        let mut d = Dimensions::from_height(h);
        let shoulder = d.hip_height() + d.pelvis_height + d.trunk;
        let pos = |v: f32| v.is_finite() && v > 0.0;
        if pos(m.foot_length) {
            d.foot_length = m.foot_length;
        }
        if pos(m.ankle_height) {
            d.ankle_height = m.ankle_height;
        }
        if pos(m.knee_height) && m.knee_height > d.ankle_height {
            d.shank = m.knee_height - d.ankle_height;
        }
        if pos(m.hip_height) && m.hip_height > d.ankle_height + d.shank {
            d.thigh = m.hip_height - d.ankle_height - d.shank;
        }
        // Shoulder height stays 0.818 H: the trunk takes up any change below it.
        d.trunk = shoulder - d.hip_height() - d.pelvis_height;
        if pos(m.hip_width) {
            d.hip_width = m.hip_width;
        }
        if pos(m.shoulder_width) {
            d.shoulder_width = m.shoulder_width;
        }
        d
    }

    /// Standing height of the hip joint centres.
    pub fn hip_height(&self) -> f32 {
        self.thigh + self.shank + self.ankle_height
    }

    /// Heel and toe contact points of a foot, in its frame.
    pub fn foot_points(&self) -> [Vec3; 2] {
        [
            Vec3::new(-0.22 * self.foot_length, -self.ankle_height, 0.0),
            Vec3::new(0.78 * self.foot_length, -self.ankle_height, 0.0),
        ]
    }

    /// The child segment's origin (proximal joint) in its parent's frame.
    pub fn joint_offset(&self, s: Segment) -> Vec3 {
        use Segment::*;
        let side = |s: Segment| match s {
            RightShoulder | RightUpperLeg => 1.0,
            _ => -1.0,
        };
        match s {
            Pelvis => Vec3::ZERO,
            Sternum => Vec3::new(0.0, self.pelvis_height, 0.0),
            Head | RightShoulder | LeftShoulder => Vec3::new(0.0, self.trunk, 0.0),
            RightUpperArm | LeftUpperArm => {
                let z = if s == RightUpperArm { 0.5 } else { -0.5 };
                Vec3::new(0.0, 0.0, z * self.shoulder_width)
            }
            RightForearm | LeftForearm => Vec3::new(0.0, -self.upper_arm, 0.0),
            RightHand | LeftHand => Vec3::new(0.0, -self.forearm, 0.0),
            RightUpperLeg | LeftUpperLeg => Vec3::new(0.0, 0.0, side(s) * 0.5 * self.hip_width),
            RightLowerLeg | LeftLowerLeg => Vec3::new(0.0, -self.thigh, 0.0),
            RightFoot | LeftFoot => Vec3::new(0.0, -self.shank, 0.0),
        }
    }

    /// Nominal sensor position on each segment (segment frame, from its origin), as an inertial
    /// suit places them: sacrum, chest, forehead, scapulae, lateral upper arm, forearm and hand,
    /// lateral thigh, front of the shank, top of the foot.
    pub fn sensor_offset(&self, s: Segment) -> Vec3 {
        use Segment::*;
        let side = match s {
            RightShoulder | RightUpperArm | RightForearm | RightHand | RightUpperLeg => 1.0,
            _ => -1.0,
        };
        match s {
            Pelvis => Vec3::new(-0.12, 0.05, 0.0),
            Sternum => Vec3::new(0.10, 0.6 * self.trunk, 0.0),
            Head => Vec3::new(0.09, 0.55 * self.head, 0.0),
            RightShoulder | LeftShoulder => Vec3::new(-0.08, -0.03, side * 0.08),
            RightUpperArm | LeftUpperArm => Vec3::new(0.0, -0.4 * self.upper_arm, side * 0.05),
            RightForearm | LeftForearm => Vec3::new(0.0, -0.7 * self.forearm, side * 0.035),
            RightHand | LeftHand => Vec3::new(0.0, -0.4 * self.hand, side * 0.025),
            RightUpperLeg | LeftUpperLeg => Vec3::new(0.0, -0.5 * self.thigh, side * 0.08),
            RightLowerLeg | LeftLowerLeg => Vec3::new(0.04, -0.4 * self.shank, 0.0),
            RightFoot | LeftFoot => Vec3::new(0.07, -0.02, 0.0),
        }
    }

    /// Segment length used for the COM fraction and radii of gyration.
    fn length(&self, s: Segment) -> f32 {
        use Segment::*;
        match s {
            Pelvis => self.pelvis_height,
            Sternum => self.trunk,
            Head => self.head,
            RightShoulder | LeftShoulder => 0.5 * self.shoulder_width,
            RightUpperArm | LeftUpperArm => self.upper_arm,
            RightForearm | LeftForearm => self.forearm,
            RightHand | LeftHand => self.hand,
            RightUpperLeg | LeftUpperLeg => self.thigh,
            RightLowerLeg | LeftLowerLeg => self.shank,
            RightFoot | LeftFoot => self.foot_length,
        }
    }
}

/// Mass properties of one segment.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SegmentInertia {
    /// kg.
    pub mass: f32,
    /// COM in the segment frame, from its origin, m.
    pub com: Vec3,
    /// Principal moments of inertia about the COM along the segment axes (X, Y, Z), kg·m².
    pub inertia: Vec3,
    /// The COM from the segment's nominal sensor mount ([`Dimensions::sensor_offset`]), segment
    /// frame, m: the lever of the sensor's acceleration, kept so the hub need not rebuild it at
    /// every frame.
    pub com_from_sensor: Vec3,
}

/// Winter (2009) Table 4.1 mass fraction and COM fraction from the proximal end, and de Leva
/// (1996) radii of gyration (sagittal = about Z, transverse = about X, longitudinal = about Y).
struct Table {
    mass: f32,
    com: f32,
    r_x: f32,
    r_y: f32,
    r_z: f32,
}

fn table(s: Segment) -> Table {
    use Segment::*;
    let t = |mass, com, r_x, r_y, r_z| Table {
        mass,
        com,
        r_x,
        r_y,
        r_z,
    };
    match s {
        // Pelvis: COM 0.105 of the way down from the lumbosacral joint to the hips.
        Pelvis => t(0.142, 0.105, 0.372, 0.191, 0.347),
        // Trunk (thorax + abdomen), COM ~0.55 of L5–C7 from below (de Leva trunk, 44.9 % from C7).
        Sternum => t(0.355, 0.551, 0.347, 0.191, 0.372),
        Head => t(0.081, 0.50, 0.376, 0.312, 0.362),
        RightShoulder | LeftShoulder => t(0.0, 0.5, 0.0, 0.0, 0.0),
        RightUpperArm | LeftUpperArm => t(0.028, 0.436, 0.269, 0.158, 0.285),
        RightForearm | LeftForearm => t(0.016, 0.430, 0.265, 0.121, 0.276),
        RightHand | LeftHand => t(0.006, 0.506, 0.513, 0.401, 0.628),
        RightUpperLeg | LeftUpperLeg => t(0.100, 0.433, 0.329, 0.149, 0.329),
        RightLowerLeg | LeftLowerLeg => t(0.0465, 0.433, 0.249, 0.103, 0.255),
        // Foot: along its length, radii about X (longitudinal for the foot) and Y.
        RightFoot | LeftFoot => t(0.0145, 0.50, 0.124, 0.245, 0.257),
    }
}

/// The body: dimensions and every segment's mass properties.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BodyModel {
    pub dims: Dimensions,
    pub mass: f32,
    pub segments: [SegmentInertia; SEGMENT_COUNT],
    /// Each segment's origin in its parent's frame ([`Dimensions::joint_offset`]).
    pub joint_offsets: [Vec3; SEGMENT_COUNT],
}

impl BodyModel {
    pub fn new(dims: Dimensions, mass: f32) -> Self {
        let mut segments = [SegmentInertia::default(); SEGMENT_COUNT];
        for s in Segment::ALL {
            let t = table(s);
            let l = dims.length(s);
            let m = t.mass * mass;
            let com = match s {
                Segment::Pelvis => Vec3::new(0.0, (1.0 - t.com) * dims.pelvis_height, 0.0),
                Segment::Sternum | Segment::Head => Vec3::new(0.0, t.com * l, 0.0),
                Segment::RightShoulder | Segment::LeftShoulder => Vec3::ZERO,
                Segment::RightFoot | Segment::LeftFoot => {
                    // Between the heel and the toe, half way up the ankle height.
                    let p = dims.foot_points();
                    Vec3::new(
                        p[0].x + t.com * (p[1].x - p[0].x),
                        -0.5 * dims.ankle_height,
                        0.0,
                    )
                }
                _ => Vec3::new(0.0, -t.com * l, 0.0),
            };
            let sq = |r: f32| m * (r * l) * (r * l);
            segments[s.index()] = SegmentInertia {
                mass: m,
                com,
                inertia: Vec3::new(sq(t.r_x), sq(t.r_y), sq(t.r_z)),
                com_from_sensor: com - dims.sensor_offset(s),
            };
        }
        BodyModel {
            dims,
            mass,
            segments,
            joint_offsets: Segment::ALL.map(|s| dims.joint_offset(s)),
        }
    }

    pub fn from_height_mass(height: f32, mass: f32) -> Self {
        BodyModel::new(Dimensions::from_height(height), mass)
    }

    /// Total mass of the segments (equals the body mass).
    pub fn total_mass(&self) -> f32 {
        self.segments.iter().map(|s| s.mass).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn masses_add_up_and_the_n_pose_stands_on_the_floor() {
        let b = BodyModel::from_height_mass(1.8, 80.0);
        assert!((b.total_mass() - 80.0).abs() < 1e-3, "{}", b.total_mass());
        let d = b.dims;
        // Shoulder level 0.818 H above the floor.
        let shoulder = d.hip_height() + d.pelvis_height + d.trunk;
        assert!((shoulder - 0.818 * 1.8).abs() < 1e-5);
        // Whole-body COM in N-pose near 0.55–0.58 H (Winter: about 0.56 H).
        let mut p = [Vec3::ZERO; SEGMENT_COUNT];
        let mut com = Vec3::ZERO;
        for s in Segment::ALL {
            let parent =
                s.parent()
                    .map(|q| p[q.index()])
                    .unwrap_or(Vec3::new(0.0, d.hip_height(), 0.0));
            p[s.index()] = parent + d.joint_offset(s);
            com += (p[s.index()] + b.segments[s.index()].com).scale(b.segments[s.index()].mass);
        }
        let h = com.y / 80.0 / 1.8;
        assert!((0.53..0.60).contains(&h), "COM at {h} H");
        assert!(com.x.abs() < 0.05 * 80.0 && com.z.abs() < 1e-3);
    }

    #[test]
    fn measured_dimensions_override_the_scaled_ones() {
        let m = MeasuredDimensions {
            foot_length: 0.27,
            hip_height: 0.95,
            knee_height: 0.5,
            ankle_height: 0.08,
            ..Default::default()
        };
        let d = Dimensions::measured(1.75, &m);
        assert_eq!(d.foot_length, 0.27);
        assert!((d.hip_height() - 0.95).abs() < 1e-6);
        assert!((d.ankle_height + d.shank - 0.5).abs() < 1e-6);
        // Shoulder height is kept: the trunk absorbs the change.
        let s0 = Dimensions::from_height(1.75);
        let sh = |d: &Dimensions| d.hip_height() + d.pelvis_height + d.trunk;
        assert!((sh(&d) - sh(&s0)).abs() < 1e-5);
    }
}
