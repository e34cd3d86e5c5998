//! Exports of segment frames in the formats other tools read: OpenSense orientation `.sto`
//! (OpenSim's IMU tools), joint angles as an OpenSim `.mot`, the hub's GRF&M as an OpenSim
//! external-loads `.mot`.
//!
//! stride's world frame is OpenSim's ground (X anterior, Y up, Z right), so nothing is rotated:
//! in OpenSense, set `sensor_to_opensim_rotations` to 0 0 0 (its default −90° about X is for
//! Z-up exports).

use std::io::Write;
use stride_core::body::kinematics::{leg_angles, zxy_angles};
use stride_core::body::{Segment, Side, SEGMENT_COUNT};
use stride_core::math::Quat;
use stride_core::protocol::{FrameFlags, SegmentFrame};
use stride_lab::formats::storage::Table;

/// How IMU columns are named in an OpenSense file.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImuNames {
    /// `<OpenSim body>_imu` for OpenSim's full-body models (pelvis, torso, femur_r, tibia_r,
    /// calcn_r, humerus_r, radius_r, hand_r, …), so OpenSense places each IMU on its body.
    OpenSim,
    /// `<stride segment>_imu` (pelvis_imu, right_upper_leg_imu, …).
    Stride,
}

/// The OpenSim body (Rajagopal 2015 / gait2392 naming) a segment's IMU sits on.
pub fn opensim_body(s: Segment) -> &'static str {
    use Segment::*;
    match s {
        Pelvis => "pelvis",
        Sternum => "torso",
        Head => "head",
        RightShoulder => "clavicle_r",
        RightUpperArm => "humerus_r",
        RightForearm => "radius_r",
        RightHand => "hand_r",
        LeftShoulder => "clavicle_l",
        LeftUpperArm => "humerus_l",
        LeftForearm => "radius_l",
        LeftHand => "hand_l",
        RightUpperLeg => "femur_r",
        RightLowerLeg => "tibia_r",
        RightFoot => "calcn_r",
        LeftUpperLeg => "femur_l",
        LeftLowerLeg => "tibia_l",
        LeftFoot => "calcn_l",
    }
}

/// The frames after N-pose calibration (before it, orientations are sensor-to-earth).
pub fn calibrated(frames: &[SegmentFrame]) -> Vec<&SegmentFrame> {
    frames
        .iter()
        .filter(|f| f.flags.has(FrameFlags::CALIBRATED))
        .collect()
}

/// Hub time, s (kept absolute so exports line up with each other and with the recording).
fn time_s(f: &SegmentFrame) -> f64 {
    f.t.micros as f64 * 1e-6
}

/// Writes an OpenSense orientations file: a header with `DataRate`, `DataType=Quaternion`,
/// `version=3`, `OpenSimVersion`, `endheader`; then `time` and one tab-separated column per IMU
/// whose cells are `w,x,y,z` (segment-to-ground). Times are the hub's.
pub fn write_opensense_sto(
    out: &mut impl Write,
    frames: &[&SegmentFrame],
    rate_hz: f64,
    names: ImuNames,
) -> std::io::Result<()> {
    writeln!(out, "DataRate={rate_hz:.6}")?;
    writeln!(out, "DataType=Quaternion")?;
    writeln!(out, "version=3")?;
    writeln!(out, "OpenSimVersion=4.5")?;
    writeln!(out, "endheader")?;
    write!(out, "time")?;
    for s in Segment::ALL {
        match names {
            ImuNames::OpenSim => write!(out, "\t{}_imu", opensim_body(s))?,
            ImuNames::Stride => write!(out, "\t{}_imu", s.name())?,
        }
    }
    writeln!(out)?;
    for f in frames {
        write!(out, "{:.6}", time_s(f))?;
        for s in &f.segments {
            let q = s.orientation.q;
            write!(out, "\t{:.8},{:.8},{:.8},{:.8}", q.w, q.x, q.y, q.z)?;
        }
        writeln!(out)?;
    }
    out.flush()
}

/// Labels of [`joint_angles`], OpenSim's gait2392 coordinate names.
pub const ANGLE_LABELS: [&str; 19] = [
    "pelvis_tilt",
    "pelvis_list",
    "pelvis_rotation",
    "pelvis_tx",
    "pelvis_ty",
    "pelvis_tz",
    "hip_flexion_r",
    "hip_adduction_r",
    "hip_rotation_r",
    "knee_angle_r",
    "ankle_angle_r",
    "hip_flexion_l",
    "hip_adduction_l",
    "hip_rotation_l",
    "knee_angle_l",
    "ankle_angle_l",
    "lumbar_extension",
    "lumbar_bending",
    "lumbar_rotation",
];

/// Joint angles (degrees; pelvis translations in m) with OpenSim's gait2392 labels and sign
/// conventions (knee_angle negative in flexion), from segment-to-world orientations by the ISB
/// joint coordinate systems (Z–X–Y Cardan sequence, Wu et al. 2002; Grood & Suntay 1983).
pub fn joint_angles(frames: &[&SegmentFrame]) -> Table {
    let deg = |r: f32| (r as f64).to_degrees();
    let rows = frames
        .iter()
        .map(|f| {
            let q: [Quat; SEGMENT_COUNT] = core::array::from_fn(|i| f.segments[i].orientation.q);
            let (tilt, list, rot) = zxy_angles(q[Segment::Pelvis.index()]);
            let (ext, bend, lrot) =
                zxy_angles(q[Segment::Pelvis.index()].conj() * q[Segment::Sternum.index()]);
            let p = f.pelvis_position.v;
            let mut r = vec![
                deg(tilt),
                deg(list),
                deg(rot),
                p.x as f64,
                p.y as f64,
                p.z as f64,
            ];
            for side in [Side::Right, Side::Left] {
                let a = leg_angles(&q, side);
                r.extend([
                    deg(a.hip_flexion),
                    deg(a.hip_adduction),
                    deg(a.hip_rotation),
                    -deg(a.knee_flexion),
                    deg(a.ankle_dorsiflexion),
                ]);
            }
            r.extend([deg(ext), deg(bend), deg(lrot)]);
            r
        })
        .collect();
    Table {
        name: "Coordinates".into(),
        in_degrees: true,
        labels: ANGLE_LABELS.iter().map(|s| s.to_string()).collect(),
        time: frames.iter().map(|f| time_s(f)).collect(),
        rows,
    }
}

/// Column prefixes of each foot in [`hub_grf`], as OpenSim's example external loads name them.
pub const GRF_PREFIX: [&str; 2] = ["ground_", "1_ground_"];

/// The hub's per-foot ground reaction force (N), centre of pressure (m, on the floor, world
/// frame) and free moment (N·m about Y) as an OpenSim external-loads table: right foot
/// `ground_force_v{x,y,z}`, `ground_force_p{x,y,z}`, `ground_torque_{x,y,z}`, left foot the same
/// with a `1_` prefix. A foot without an estimate reads 0 (OpenSim reads no NaN).
pub fn hub_grf(frames: &[&SegmentFrame]) -> Table {
    let mut labels = Vec::new();
    for p in GRF_PREFIX {
        for k in [
            "force_vx", "force_vy", "force_vz", "force_px", "force_py", "force_pz", "torque_x",
            "torque_y", "torque_z",
        ] {
            labels.push(format!("{p}{k}"));
        }
    }
    let z = |v: f32| if v.is_finite() { v as f64 } else { 0.0 };
    let rows = frames
        .iter()
        .map(|f| {
            let p = f.pelvis_position.v;
            let mut r = Vec::with_capacity(18);
            for foot in &f.feet {
                let fv = foot.force.v;
                r.extend([z(fv.x), z(fv.y), z(fv.z)]);
                r.extend([z(p.x + foot.cop[0]), 0.0, z(p.z + foot.cop[1])]);
                r.extend([0.0, z(foot.free_moment), 0.0]);
            }
            r
        })
        .collect();
    Table {
        name: "ExternalLoads".into(),
        in_degrees: false,
        labels,
        time: frames.iter().map(|f| time_s(f)).collect(),
        rows,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use stride_core::math::{Rotation, Vec3};

    fn frame_with(knee_flexion_deg: f32) -> SegmentFrame {
        let mut f = SegmentFrame {
            flags: FrameFlags(FrameFlags::CALIBRATED),
            ..Default::default()
        };
        // Shank rotated about the right-pointing Z: negative for knee flexion (the ankle goes back).
        let q = Quat::from_axis_angle(Vec3::new(0.0, 0.0, 1.0), -knee_flexion_deg.to_radians());
        f.segments[Segment::RightLowerLeg.index()].orientation = Rotation::from_quat(q);
        f.segments[Segment::RightFoot.index()].orientation = Rotation::from_quat(q);
        f
    }

    #[test]
    fn knee_flexion_reads_as_a_negative_knee_angle_as_in_gait2392() {
        let f = frame_with(30.0);
        let t = joint_angles(&[&f]);
        let k = t.column("knee_angle_r").expect("column");
        assert!((t.rows[0][k] + 30.0).abs() < 1e-3, "{}", t.rows[0][k]);
        let a = t.column("ankle_angle_r").expect("column");
        assert!(t.rows[0][a].abs() < 1e-3);
        assert!(t.rows[0][t.column("knee_angle_l").expect("l")].abs() < 1e-3);
    }

    #[test]
    fn opensense_file_has_the_header_and_one_quaternion_cell_per_imu() {
        let f = frame_with(10.0);
        let mut out = Vec::new();
        write_opensense_sto(&mut out, &[&f, &f], 240.0, ImuNames::OpenSim).expect("vec");
        let text = String::from_utf8(out).expect("utf8");
        let lines: Vec<&str> = text.lines().collect();
        assert_eq!(lines[0], "DataRate=240.000000");
        assert_eq!(lines[1], "DataType=Quaternion");
        assert_eq!(lines[4], "endheader");
        let cols: Vec<&str> = lines[5].split('\t').collect();
        assert_eq!(cols.len(), 18);
        assert!(cols.contains(&"tibia_r_imu") && cols.contains(&"calcn_l_imu"));
        let cells: Vec<&str> = lines[6].split('\t').collect();
        let tibia = cols.iter().position(|c| *c == "tibia_r_imu").expect("col");
        let q: Vec<f32> = cells[tibia]
            .split(',')
            .map(|v| v.parse().expect("number"))
            .collect();
        assert_eq!(q.len(), 4);
        assert!((q[0] - (5f32.to_radians()).cos()).abs() < 1e-6);
    }
}
