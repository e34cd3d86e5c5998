//! Which sensor is on which segment. OpenSense names a sensor by the model frame it rides
//! (`pelvis_imu`, `femur_r_imu`): the body before `_imu`, in OpenSim's gait models' names, is
//! taken to stride's segment; stride's own segment names (`right_upper_leg`) are taken as they
//! are.

use stride_core::body::Segment;
use stride_lab::formats::imu::ImuSeries;

/// A sensor's samples and the segment it is on.
#[derive(Clone, Debug)]
pub struct Placed {
    pub segment: Segment,
    pub series: ImuSeries,
}

/// The segment a model frame (`pelvis_imu`, `calcn_r_imu`), a stride segment name
/// (`right_upper_leg`) or an Xsens MVN segment label (`RightUpperLeg`, `T8`) stands for.
pub fn segment_of_frame(frame: &str) -> Option<Segment> {
    let name = frame.trim();
    if let Some(s) = Segment::ALL.into_iter().find(|s| s.name() == name) {
        return Some(s);
    }
    // MVN's labels are stride's names in CamelCase; its sensor on the sternum rides T8.
    if name == "T8" {
        return Some(Segment::Sternum);
    }
    if name.starts_with(|c: char| c.is_ascii_uppercase()) && !name.contains('_') {
        let mut snake = String::new();
        for (i, c) in name.chars().enumerate() {
            if c.is_ascii_uppercase() && i > 0 {
                snake.push('_');
            }
            snake.push(c.to_ascii_lowercase());
        }
        if let Some(s) = Segment::ALL.into_iter().find(|s| s.name() == snake) {
            return Some(s);
        }
    }
    let body = name.strip_suffix("_imu").unwrap_or(name);
    use Segment::*;
    Some(match body {
        "pelvis" => Pelvis,
        "torso" | "thorax" | "trunk" => Sternum,
        "head" | "skull" => Head,
        "femur_r" => RightUpperLeg,
        "femur_l" => LeftUpperLeg,
        "tibia_r" | "shank_r" => RightLowerLeg,
        "tibia_l" | "shank_l" => LeftLowerLeg,
        "calcn_r" | "talus_r" | "foot_r" => RightFoot,
        "calcn_l" | "talus_l" | "foot_l" => LeftFoot,
        "scapula_r" | "clavicle_r" => RightShoulder,
        "scapula_l" | "clavicle_l" => LeftShoulder,
        "humerus_r" => RightUpperArm,
        "humerus_l" => LeftUpperArm,
        "radius_r" | "ulna_r" => RightForearm,
        "radius_l" | "ulna_l" => LeftForearm,
        "hand_r" => RightHand,
        "hand_l" => LeftHand,
        _ => return None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opensense_frames_and_stride_names_give_segments() {
        assert_eq!(segment_of_frame("pelvis_imu"), Some(Segment::Pelvis));
        assert_eq!(segment_of_frame("calcn_l_imu"), Some(Segment::LeftFoot));
        assert_eq!(segment_of_frame("torso_imu"), Some(Segment::Sternum));
        assert_eq!(
            segment_of_frame("right_lower_leg"),
            Some(Segment::RightLowerLeg)
        );
        assert_eq!(segment_of_frame("wing_imu"), None);
        assert_eq!(
            segment_of_frame("RightUpperLeg"),
            Some(Segment::RightUpperLeg)
        );
        assert_eq!(segment_of_frame("T8"), Some(Segment::Sternum));
        assert_eq!(segment_of_frame("Pelvis"), Some(Segment::Pelvis));
        assert_eq!(segment_of_frame("RightToe"), None);
    }
}
