//! The 17-sensor body model: which segments carry a sensor and how they are numbered.
//!
//! Sensor `i` sits on segment `i`; the numbering is part of the wire protocol.

/// Number of body-worn sensors (and of segments that carry one).
pub const SEGMENT_COUNT: usize = 17;

/// A body segment that carries a sensor. The discriminant is its index on the wire.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Segment {
    Pelvis = 0,
    /// T8, representing the trunk above L5.
    Sternum = 1,
    Head = 2,
    RightShoulder = 3,
    RightUpperArm = 4,
    RightForearm = 5,
    RightHand = 6,
    LeftShoulder = 7,
    LeftUpperArm = 8,
    LeftForearm = 9,
    LeftHand = 10,
    RightUpperLeg = 11,
    RightLowerLeg = 12,
    RightFoot = 13,
    LeftUpperLeg = 14,
    LeftLowerLeg = 15,
    LeftFoot = 16,
}

impl Segment {
    pub const ALL: [Segment; SEGMENT_COUNT] = [
        Segment::Pelvis,
        Segment::Sternum,
        Segment::Head,
        Segment::RightShoulder,
        Segment::RightUpperArm,
        Segment::RightForearm,
        Segment::RightHand,
        Segment::LeftShoulder,
        Segment::LeftUpperArm,
        Segment::LeftForearm,
        Segment::LeftHand,
        Segment::RightUpperLeg,
        Segment::RightLowerLeg,
        Segment::RightFoot,
        Segment::LeftUpperLeg,
        Segment::LeftLowerLeg,
        Segment::LeftFoot,
    ];

    pub const fn index(self) -> usize {
        self as usize
    }

    /// A thigh, shank or foot.
    pub const fn is_leg(self) -> bool {
        matches!(
            self,
            Segment::RightUpperLeg
                | Segment::RightLowerLeg
                | Segment::RightFoot
                | Segment::LeftUpperLeg
                | Segment::LeftLowerLeg
                | Segment::LeftFoot
        )
    }

    pub fn from_index(i: usize) -> Option<Segment> {
        Segment::ALL.get(i).copied()
    }

    /// Snake-case name, as used in CSV and report column labels.
    pub const fn name(self) -> &'static str {
        match self {
            Segment::Pelvis => "pelvis",
            Segment::Sternum => "sternum",
            Segment::Head => "head",
            Segment::RightShoulder => "right_shoulder",
            Segment::RightUpperArm => "right_upper_arm",
            Segment::RightForearm => "right_forearm",
            Segment::RightHand => "right_hand",
            Segment::LeftShoulder => "left_shoulder",
            Segment::LeftUpperArm => "left_upper_arm",
            Segment::LeftForearm => "left_forearm",
            Segment::LeftHand => "left_hand",
            Segment::RightUpperLeg => "right_upper_leg",
            Segment::RightLowerLeg => "right_lower_leg",
            Segment::RightFoot => "right_foot",
            Segment::LeftUpperLeg => "left_upper_leg",
            Segment::LeftLowerLeg => "left_lower_leg",
            Segment::LeftFoot => "left_foot",
        }
    }
}

/// Body dimensions the hub is told by the host (`SetBodyDimensions`).
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BodyDimensions {
    /// Body height in m.
    pub height_m: f32,
    /// Body mass in kg.
    pub mass_kg: f32,
}

impl Default for BodyDimensions {
    fn default() -> Self {
        BodyDimensions {
            height_m: 1.75,
            mass_kg: 72.0,
        }
    }
}

/// The heights stride takes for a person, m, inclusive: the one range every input (the hub's
/// set-subject command, a trial, the built-in model, an import) is checked against.
pub const HEIGHT_RANGE_M: (f64, f64) = (0.5, 2.5);
/// The masses stride takes for a person, kg, inclusive.
pub const MASS_RANGE_KG: (f64, f64) = (10.0, 300.0);

/// Whether `height_m` is a plausible human height ([`HEIGHT_RANGE_M`]; NaN is not).
pub fn plausible_height(height_m: f64) -> bool {
    (HEIGHT_RANGE_M.0..=HEIGHT_RANGE_M.1).contains(&height_m)
}

/// Whether `mass_kg` is a plausible human mass ([`MASS_RANGE_KG`]; NaN is not).
pub fn plausible_mass(mass_kg: f64) -> bool {
    (MASS_RANGE_KG.0..=MASS_RANGE_KG.1).contains(&mass_kg)
}

impl BodyDimensions {
    /// Plausible human dimensions ([`HEIGHT_RANGE_M`], [`MASS_RANGE_KG`]).
    pub fn is_plausible(&self) -> bool {
        // In f32: the Cortex-M4F has no double-precision FPU, and the bounds are exact in f32.
        let (h, m) = (HEIGHT_RANGE_M, MASS_RANGE_KG);
        (h.0 as f32..=h.1 as f32).contains(&self.height_m)
            && (m.0 as f32..=m.1 as f32).contains(&self.mass_kg)
    }
}

pub mod anthropometry;
pub mod kinematics;
pub mod tracking;

pub use anthropometry::{BodyModel, Dimensions, SegmentInertia};

impl Segment {
    /// The segment this one hangs from in the chain (the pelvis is the root).
    pub const fn parent(self) -> Option<Segment> {
        use Segment::*;
        match self {
            Pelvis => None,
            Sternum => Some(Pelvis),
            Head | RightShoulder | LeftShoulder => Some(Sternum),
            RightUpperArm => Some(RightShoulder),
            RightForearm => Some(RightUpperArm),
            RightHand => Some(RightForearm),
            LeftUpperArm => Some(LeftShoulder),
            LeftForearm => Some(LeftUpperArm),
            LeftHand => Some(LeftForearm),
            RightUpperLeg | LeftUpperLeg => Some(Pelvis),
            RightLowerLeg => Some(RightUpperLeg),
            RightFoot => Some(RightLowerLeg),
            LeftLowerLeg => Some(LeftUpperLeg),
            LeftFoot => Some(LeftLowerLeg),
        }
    }
}

/// Body side.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Side {
    Right = 0,
    Left = 1,
}

impl Side {
    pub const BOTH: [Side; 2] = [Side::Right, Side::Left];
    /// +1 for right (world +Z), −1 for left.
    pub const fn sign(self) -> f32 {
        match self {
            Side::Right => 1.0,
            Side::Left => -1.0,
        }
    }
    pub const fn foot(self) -> Segment {
        match self {
            Side::Right => Segment::RightFoot,
            Side::Left => Segment::LeftFoot,
        }
    }
    pub const fn thigh(self) -> Segment {
        match self {
            Side::Right => Segment::RightUpperLeg,
            Side::Left => Segment::LeftUpperLeg,
        }
    }
    pub const fn shank(self) -> Segment {
        match self {
            Side::Right => Segment::RightLowerLeg,
            Side::Left => Segment::LeftLowerLeg,
        }
    }
    pub const fn name(self) -> &'static str {
        match self {
            Side::Right => "right",
            Side::Left => "left",
        }
    }
}
