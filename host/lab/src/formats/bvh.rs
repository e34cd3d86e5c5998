//! Xsens MVN BVH exports: the hierarchy (joints, offsets, channel orders) and the motion, turned
//! into stride segment frames so existing Xsens data goes through the same analysis.
//!
//! BVH: each joint's rotation channels compose in the order listed (`Zrotation Xrotation
//! Yrotation` gives `R = Rz·Rx·Ry`), a child's position is `p_parent + R_parent·(offset +
//! translation channels)`, the rest pose is all channels zero. MVN exports are Y-up, in cm.
//!
//! MVN's 23 segments map onto stride's 17 by the joint at each segment's proximal end (a BVH
//! joint's rotation is that of the segment that starts there):
//!
//! | stride | MVN BVH joint | | stride | MVN BVH joint |
//! |---|---|---|---|---|
//! | pelvis | Hips | | right/left upper leg | RightHip / LeftHip |
//! | sternum (T8) | Chest4 (T8) | | right/left lower leg | RightKnee / LeftKnee |
//! | head | Head | | right/left foot | RightAnkle / LeftAnkle |
//! | right/left shoulder | RightCollar / LeftCollar | | right/left upper arm | RightShoulder / LeftShoulder |
//! | right/left forearm | RightElbow / LeftElbow | | right/left hand | RightWrist / LeftWrist |
//!
//! Chest (L5), Chest2 (L3), Chest3 (T12), Neck and the toes have no stride segment and are left
//! out (their motion still moves their children). The world axes come from the file: up is +Y,
//! right is the direction from the left to the right hip in the rest pose, forward is up × right;
//! they become stride's X forward, Y up, Z right. Segment frames are ISB: the pelvis, trunk,
//! head, shoulders and feet are aligned with the world in the rest pose; each limb segment's Y
//! points along its bone towards the proximal joint (so a T-pose rest gives the same angles as
//! an N-pose). Angular velocity and acceleration (of the bone's midpoint) are central
//! differences; GRF is not in BVH and is left without an estimate.

use nalgebra::{UnitQuaternion, Vector3};
use std::path::{Path, PathBuf};
use stride_core::body::{Segment, SEGMENT_COUNT};
use stride_core::math::{Quat, Rotation, Vector};
use stride_core::protocol::{FootLoad, FrameFlags, SegmentFrame, SegmentState, SensorStatus};
use stride_core::time::Instant;

/// The deepest joint hierarchy read (an MVN skeleton is 10 deep, with fingers 13): deeper is
/// refused, so a crafted file cannot exhaust the reader's stack.
pub const MAX_DEPTH: usize = 64;
/// The most joints a hierarchy may have (MVN's with fingers: 53).
pub const MAX_JOINTS: usize = 1024;
/// The frame times read, in seconds (10 kHz to 1 Hz): outside, the file's time is not a motion
/// capture's.
pub const FRAME_TIME_S: core::ops::RangeInclusive<f64> = 1e-4..=1.0;

/// A BVH error, naming the file and line: `file:line: message` (line 0: the file as a whole).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BvhError {
    /// The file could not be read at all.
    #[error("{}:0: cannot read: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// The hierarchy or the motion is malformed at (1-based) `line`.
    #[error("{}:{line}: {message}", path.display())]
    Syntax {
        path: PathBuf,
        line: usize,
        message: String,
    },
    /// A well-formed file whose skeleton or motion stride cannot map onto its segments (not an
    /// Xsens MVN skeleton, too few frames).
    #[error("{}:0: {message}", path.display())]
    Skeleton { path: PathBuf, message: String },
}

impl BvhError {
    /// The file the error is in.
    pub fn path(&self) -> &Path {
        match self {
            Self::Read { path, .. } | Self::Syntax { path, .. } | Self::Skeleton { path, .. } => {
                path
            }
        }
    }

    /// The 1-based line the error is at; 0 for the file as a whole.
    pub fn line(&self) -> usize {
        match self {
            Self::Syntax { line, .. } => *line,
            Self::Read { .. } | Self::Skeleton { .. } => 0,
        }
    }
}

/// A syntax error in `path` at `line`.
fn syntax(path: &Path, line: usize, message: impl Into<String>) -> BvhError {
    BvhError::Syntax {
        path: path.to_path_buf(),
        line,
        message: message.into(),
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Channel {
    Xposition,
    Yposition,
    Zposition,
    Xrotation,
    Yrotation,
    Zrotation,
}

#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    pub parent: Option<usize>,
    pub offset: Vector3<f64>,
    pub channels: Vec<Channel>,
    /// Index of this joint's first channel in a motion row.
    pub first_channel: usize,
    /// The end site's offset, for a joint without children.
    pub end_site: Option<Vector3<f64>>,
    pub children: Vec<usize>,
}

#[derive(Clone, Debug)]
pub struct Bvh {
    pub joints: Vec<Joint>,
    pub frame_time: f64,
    /// One row of channel values per frame.
    pub frames: Vec<Vec<f64>>,
}

struct Tokens<'a> {
    toks: Vec<(usize, &'a str)>,
    at: usize,
    path: &'a Path,
}

impl<'a> Tokens<'a> {
    fn err(&self, line: usize, msg: impl Into<String>) -> BvhError {
        syntax(self.path, line, msg)
    }
    fn line(&self) -> usize {
        self.toks
            .get(self.at)
            .or(self.toks.last())
            .map(|t| t.0)
            .unwrap_or(0)
    }
    fn next(&mut self, what: &str) -> Result<(usize, &'a str), BvhError> {
        let t = self.toks.get(self.at).copied().ok_or_else(|| {
            self.err(
                self.line(),
                format!("the file ends where {what} was expected"),
            )
        })?;
        self.at += 1;
        Ok(t)
    }
    fn expect(&mut self, word: &str) -> Result<usize, BvhError> {
        let (l, t) = self.next(&format!("'{word}'"))?;
        if t != word {
            return Err(self.err(l, format!("expected '{word}', found '{t}'")));
        }
        Ok(l)
    }
    fn number(&mut self, what: &str) -> Result<f64, BvhError> {
        let (l, t) = self.next(what)?;
        t.parse::<f64>()
            .ok()
            .filter(|v| v.is_finite())
            .ok_or_else(|| self.err(l, format!("{what}: '{t}' is not a number")))
    }
    fn vec3(&mut self, what: &str) -> Result<Vector3<f64>, BvhError> {
        Ok(Vector3::new(
            self.number(what)?,
            self.number(what)?,
            self.number(what)?,
        ))
    }
}

impl Bvh {
    pub fn read(path: &Path) -> Result<Bvh, BvhError> {
        let text = std::fs::read_to_string(path).map_err(|source| BvhError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Bvh::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Bvh, BvhError> {
        let mut lines = text.lines().enumerate().map(|(i, l)| (i + 1, l));
        // The hierarchy is read as tokens up to MOTION; the motion line by line.
        let mut toks = Vec::new();
        let mut motion_line = None;
        for (n, l) in lines.by_ref() {
            if l.trim() == "MOTION" {
                motion_line = Some(n);
                break;
            }
            toks.extend(l.split_whitespace().map(|t| (n, t)));
        }
        let mut t = Tokens { toks, at: 0, path };
        t.expect("HIERARCHY")?;
        let mut joints = Vec::new();
        let (l, root) = t.next("ROOT")?;
        if root != "ROOT" {
            return Err(t.err(l, format!("expected 'ROOT', found '{root}'")));
        }
        let mut channels = 0usize;
        parse_joint(&mut t, &mut joints, None, &mut channels, 1)?;
        if t.at < t.toks.len() {
            let (l, w) = t.toks[t.at];
            return Err(t.err(
                l,
                format!("unexpected '{w}' after the hierarchy (one ROOT only)"),
            ));
        }
        let Some(ml) = motion_line else {
            return Err(t.err(t.line(), "no MOTION section"));
        };
        let err = |line: usize, msg: String| syntax(path, line, msg);
        let mut header = |key: &str| -> Result<(usize, String), BvhError> {
            for (n, l) in lines.by_ref() {
                if l.trim().is_empty() {
                    continue;
                }
                return match l.trim().strip_prefix(key) {
                    Some(v) => Ok((n, v.trim().to_string())),
                    None => Err(err(n, format!("expected '{key}', found '{}'", l.trim()))),
                };
            }
            Err(err(ml, format!("'{key}' missing after MOTION")))
        };
        let (nl, n) = header("Frames:")?;
        let n: usize = n
            .parse()
            .map_err(|_| err(nl, format!("frame count '{n}' is not a whole number")))?;
        let (tl, ft) = header("Frame Time:")?;
        let frame_time: f64 = ft
            .parse()
            .ok()
            .filter(|v: &f64| v.is_finite() && *v > 0.0)
            .ok_or_else(|| err(tl, format!("frame time '{ft}' is not a positive number")))?;
        if !FRAME_TIME_S.contains(&frame_time) {
            return Err(err(
                tl,
                format!(
                    "frame time {frame_time} s is outside {}–{} s (10 kHz to 1 Hz)",
                    FRAME_TIME_S.start(),
                    FRAME_TIME_S.end()
                ),
            ));
        }
        // No more frames than the rest of the file can hold (a value takes at least 2 bytes),
        // whatever `Frames:` declares.
        let mut frames = Vec::with_capacity(n.min(text.len() / (2 * channels.max(1)) + 1));
        let mut last = tl;
        for (ln, l) in lines {
            last = ln;
            if l.trim().is_empty() {
                continue;
            }
            let row: Vec<f64> = l
                .split_whitespace()
                .enumerate()
                .map(|(k, v)| {
                    v.parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| err(ln, format!("value {} ('{v}') is not a number", k + 1)))
                })
                .collect::<Result<_, _>>()?;
            if row.len() != channels {
                return Err(err(
                    ln,
                    format!(
                        "frame {} has {} values; the hierarchy has {channels} channels",
                        frames.len() + 1,
                        row.len()
                    ),
                ));
            }
            frames.push(row);
        }
        if frames.len() != n {
            return Err(err(
                last,
                format!(
                    "'Frames: {n}' but {} frames follow (a truncated export?)",
                    frames.len()
                ),
            ));
        }
        Ok(Bvh {
            joints,
            frame_time,
            frames,
        })
    }

    pub fn joint(&self, name: &str) -> Option<usize> {
        self.joints.iter().position(|j| j.name == name)
    }

    /// Each joint's global orientation and position in frame `row` (BVH axes, file units).
    pub fn pose(&self, row: &[f64]) -> Vec<(UnitQuaternion<f64>, Vector3<f64>)> {
        let mut out: Vec<(UnitQuaternion<f64>, Vector3<f64>)> =
            Vec::with_capacity(self.joints.len());
        for j in &self.joints {
            let mut r = UnitQuaternion::identity();
            let mut tr = Vector3::zeros();
            for (k, c) in j.channels.iter().enumerate() {
                let v = row.get(j.first_channel + k).copied().unwrap_or(0.0);
                match c {
                    Channel::Xposition => tr.x += v,
                    Channel::Yposition => tr.y += v,
                    Channel::Zposition => tr.z += v,
                    Channel::Xrotation => {
                        r *= UnitQuaternion::from_axis_angle(&Vector3::x_axis(), v.to_radians())
                    }
                    Channel::Yrotation => {
                        r *= UnitQuaternion::from_axis_angle(&Vector3::y_axis(), v.to_radians())
                    }
                    Channel::Zrotation => {
                        r *= UnitQuaternion::from_axis_angle(&Vector3::z_axis(), v.to_radians())
                    }
                }
            }
            let local = j.offset + tr;
            out.push(match j.parent {
                None => (r, local),
                Some(p) => {
                    let (rp, pp) = out[p];
                    (rp * r, pp + rp * local)
                }
            });
        }
        out
    }
}

fn parse_joint(
    t: &mut Tokens,
    joints: &mut Vec<Joint>,
    parent: Option<usize>,
    channels: &mut usize,
    depth: usize,
) -> Result<usize, BvhError> {
    let (l, name) = t.next("a joint name")?;
    if name == "{" {
        return Err(t.err(l, "a joint needs a name before '{'"));
    }
    if depth > MAX_DEPTH {
        return Err(t.err(
            l,
            format!("joint '{name}' is nested {depth} deep; stride reads hierarchies up to {MAX_DEPTH} deep"),
        ));
    }
    if joints.len() >= MAX_JOINTS {
        return Err(t.err(
            l,
            format!(
                "joint '{name}' is joint {}; stride reads hierarchies of up to {MAX_JOINTS} joints",
                joints.len() + 1
            ),
        ));
    }
    if joints.iter().any(|j: &Joint| j.name == name) {
        return Err(t.err(l, format!("joint '{name}' appears twice")));
    }
    let idx = joints.len();
    joints.push(Joint {
        name: name.to_string(),
        parent,
        offset: Vector3::zeros(),
        channels: Vec::new(),
        first_channel: *channels,
        end_site: None,
        children: Vec::new(),
    });
    if let Some(p) = parent {
        joints[p].children.push(idx);
    }
    t.expect("{")?;
    loop {
        let (l, w) = t.next("'}' closing joint")?;
        match w {
            "OFFSET" => joints[idx].offset = t.vec3("OFFSET")?,
            "CHANNELS" => {
                let n = t.number("channel count")?;
                if !(0.0..=6.0).contains(&n) || n.fract() != 0.0 {
                    return Err(t.err(l, format!("CHANNELS {n}: 0 to 6 channels per joint")));
                }
                joints[idx].first_channel = *channels;
                for _ in 0..n as usize {
                    let (cl, c) = t.next("a channel name")?;
                    let ch = match c {
                        "Xposition" => Channel::Xposition,
                        "Yposition" => Channel::Yposition,
                        "Zposition" => Channel::Zposition,
                        "Xrotation" => Channel::Xrotation,
                        "Yrotation" => Channel::Yrotation,
                        "Zrotation" => Channel::Zrotation,
                        other => {
                            return Err(
                                t.err(cl, format!("unknown channel '{other}' in joint '{name}'"))
                            )
                        }
                    };
                    joints[idx].channels.push(ch);
                }
                *channels += n as usize;
            }
            "JOINT" => {
                parse_joint(t, joints, Some(idx), channels, depth + 1)?;
            }
            "End" => {
                t.expect("Site")?;
                t.expect("{")?;
                t.expect("OFFSET")?;
                joints[idx].end_site = Some(t.vec3("End Site OFFSET")?);
                t.expect("}")?;
            }
            "}" => return Ok(idx),
            other => {
                return Err(t.err(l, format!("unexpected '{other}' in joint '{name}'")));
            }
        }
    }
}

/// The MVN BVH joint for each stride segment (see the module's table).
pub const MVN_JOINTS: [(Segment, &str); SEGMENT_COUNT] = [
    (Segment::Pelvis, "Hips"),
    (Segment::Sternum, "Chest4"),
    (Segment::Head, "Head"),
    (Segment::RightShoulder, "RightCollar"),
    (Segment::RightUpperArm, "RightShoulder"),
    (Segment::RightForearm, "RightElbow"),
    (Segment::RightHand, "RightWrist"),
    (Segment::LeftShoulder, "LeftCollar"),
    (Segment::LeftUpperArm, "LeftShoulder"),
    (Segment::LeftForearm, "LeftElbow"),
    (Segment::LeftHand, "LeftWrist"),
    (Segment::RightUpperLeg, "RightHip"),
    (Segment::RightLowerLeg, "RightKnee"),
    (Segment::RightFoot, "RightAnkle"),
    (Segment::LeftUpperLeg, "LeftHip"),
    (Segment::LeftLowerLeg, "LeftKnee"),
    (Segment::LeftFoot, "LeftAnkle"),
];

fn is_limb(s: Segment) -> bool {
    use Segment::*;
    matches!(
        s,
        RightUpperArm
            | RightForearm
            | RightHand
            | LeftUpperArm
            | LeftForearm
            | LeftHand
            | RightUpperLeg
            | RightLowerLeg
            | LeftUpperLeg
            | LeftLowerLeg
    )
}

/// The imported motion.
pub struct Imported {
    pub frames: Vec<SegmentFrame>,
    pub rate_hz: f64,
    /// Standing height from the rest pose (top of the head to the lowest foot point), m.
    pub height_m: f64,
}

/// Maps a BVH onto stride's segments; `unit_m` is the file's length unit in metres (MVN: 0.01).
pub fn to_frames(bvh: &Bvh, path: &Path, unit_m: f64) -> Result<Imported, BvhError> {
    let err = |message: String| BvhError::Skeleton {
        path: path.to_path_buf(),
        message,
    };
    let mut idx = [0usize; SEGMENT_COUNT];
    for (seg, name) in MVN_JOINTS {
        idx[seg.index()] = bvh.joint(name).ok_or_else(|| {
            let names: Vec<&str> = bvh.joints.iter().map(|j| j.name.as_str()).collect();
            err(format!(
                "no joint '{name}' (stride's {}): not an Xsens MVN skeleton? joints: {}",
                seg.name(),
                names.join(" ")
            ))
        })?;
    }
    if bvh.frames.len() < 3 {
        return Err(err(format!(
            "{} frames: at least 3 are needed to differentiate",
            bvh.frames.len()
        )));
    }
    let rest = bvh.pose(&vec![0.0; bvh.frames[0].len()]);
    // World axes from the rest pose.
    let up = Vector3::y();
    let hips =
        rest[idx[Segment::RightUpperLeg.index()]].1 - rest[idx[Segment::LeftUpperLeg.index()]].1;
    let right = (hips - up * hips.dot(&up))
        .try_normalize(1e-9)
        .ok_or_else(|| {
            err("the hips coincide in the rest pose: cannot tell right from left".into())
        })?;
    let fwd = up.cross(&right);
    let r_wb = UnitQuaternion::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(
        nalgebra::Matrix3::from_rows(&[fwd.transpose(), up.transpose(), right.transpose()]),
    ));
    // Where each segment's bone goes (to its first child or end site), and its rest alignment.
    let distal = |j: usize, pose: &[(UnitQuaternion<f64>, Vector3<f64>)]| -> Vector3<f64> {
        let jt = &bvh.joints[j];
        match (jt.children.first(), jt.end_site) {
            (Some(&c), _) => pose[c].1,
            (None, Some(e)) => pose[j].1 + pose[j].0 * e,
            (None, None) => pose[j].1,
        }
    };
    let mut r_bs = [UnitQuaternion::identity(); SEGMENT_COUNT];
    for seg in Segment::ALL {
        let j = idx[seg.index()];
        let aligned = r_wb.inverse();
        r_bs[seg.index()] = if is_limb(seg) {
            let bone = distal(j, &rest) - rest[j].1;
            match (-bone).try_normalize(1e-9) {
                Some(y) => {
                    UnitQuaternion::rotation_between(&up, &y)
                        // A bone straight up at rest (arms raised): half a turn about forward.
                        .unwrap_or_else(|| {
                            UnitQuaternion::from_axis_angle(
                                &nalgebra::Unit::new_normalize(fwd),
                                std::f64::consts::PI,
                            )
                        })
                        * aligned
                }
                None => aligned,
            }
        } else {
            aligned
        };
    }
    let lowest = Segment::ALL
        .iter()
        .map(|s| {
            distal(idx[s.index()], &rest)
                .y
                .min(rest[idx[s.index()]].1.y)
        })
        .fold(f64::INFINITY, f64::min);
    let head = idx[Segment::Head.index()];
    let top = distal(head, &rest).y.max(rest[head].1.y);
    let height_m = (top - lowest) * unit_m;

    let dt = bvh.frame_time;
    let poses: Vec<_> = bvh.frames.iter().map(|r| bvh.pose(r)).collect();
    let orient = |k: usize, s: Segment| r_wb * poses[k][idx[s.index()]].0 * r_bs[s.index()];
    let midpoint = |k: usize, s: Segment| {
        let j = idx[s.index()];
        r_wb * ((poses[k][j].1 + distal(j, &poses[k])) * 0.5 * unit_m)
    };
    let n = poses.len();
    let mut frames = Vec::with_capacity(n);
    for (k, pose) in poses.iter().enumerate() {
        let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
        let mut f = SegmentFrame {
            t: Instant::from_micros((k as f64 * dt * 1e6).round() as u64),
            flags: FrameFlags(FrameFlags::CALIBRATED),
            feet: [FootLoad::default(); 2],
            sensors: [SensorStatus(SensorStatus::FRESH); SEGMENT_COUNT],
            ..Default::default()
        };
        for s in Segment::ALL {
            let q = orient(k, s);
            // Angular velocity in the segment frame: q_a⁻¹ q_b is the body-fixed increment.
            let w = (orient(a, s).inverse() * orient(b, s)).scaled_axis() / ((b - a) as f64 * dt);
            // Acceleration of the bone's midpoint (central difference; edges repeat the next).
            let (c0, c1, c2) = match k {
                0 => (0, 1, 2),
                _ if k == n - 1 => (n - 3, n - 2, n - 1),
                _ => (k - 1, k, k + 1),
            };
            let acc = (midpoint(c2, s) - midpoint(c1, s) * 2.0 + midpoint(c0, s)) / (dt * dt);
            f.segments[s.index()] = SegmentState {
                orientation: Rotation::from_quat(Quat::new(
                    q.w as f32, q.i as f32, q.j as f32, q.k as f32,
                )),
                angular_velocity: Vector::new(w.x as f32, w.y as f32, w.z as f32),
                acceleration: Vector::new(acc.x as f32, acc.y as f32, acc.z as f32),
            };
        }
        let p = r_wb * (pose[idx[0]].1 * unit_m);
        f.pelvis_position = Vector::new(p.x as f32, p.y as f32, p.z as f32);
        frames.push(f);
    }
    Ok(Imported {
        frames,
        rate_hz: 1.0 / dt,
        height_m,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const TWO_JOINTS: &str = "HIERARCHY
ROOT Base
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Arm
  {
    OFFSET 0 10 0
    CHANNELS 3 Yrotation Xrotation Zrotation
    End Site
    {
      OFFSET 0 5 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.05
1 2 3 10 20 30 40 50 60
0 0 0 0 0 0 0 0 0
";

    #[test]
    fn rotations_compose_in_the_order_the_channels_are_listed() {
        let b = Bvh::parse(TWO_JOINTS, Path::new("t.bvh")).expect("parses");
        assert_eq!(b.joints.len(), 2);
        assert_eq!(b.frames.len(), 2);
        let p = b.pose(&b.frames[0]);
        let r = |axis: Vector3<f64>, deg: f64| {
            UnitQuaternion::from_axis_angle(&nalgebra::Unit::new_normalize(axis), deg.to_radians())
        };
        let root = r(Vector3::z(), 10.0) * r(Vector3::x(), 20.0) * r(Vector3::y(), 30.0);
        let arm = r(Vector3::y(), 40.0) * r(Vector3::x(), 50.0) * r(Vector3::z(), 60.0);
        assert!(p[0].0.angle_to(&root) < 1e-12);
        assert!(p[1].0.angle_to(&(root * arm)) < 1e-12);
        let expected = Vector3::new(1.0, 2.0, 3.0) + root * Vector3::new(0.0, 10.0, 0.0);
        assert!((p[1].1 - expected).norm() < 1e-12);
    }

    #[test]
    fn errors_name_the_line() {
        let bad_number = TWO_JOINTS.replace("OFFSET 0 10 0", "OFFSET 0 ten 0");
        let e = Bvh::parse(&bad_number, Path::new("a.bvh"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("a.bvh:8:") && e.contains("'ten'"), "{e}");
        let short_row = TWO_JOINTS.replace("1 2 3 10 20 30 40 50 60", "1 2 3 10 20 30 40 50");
        let e = Bvh::parse(&short_row, Path::new("b.bvh"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("b.bvh:19:") && e.contains("8 values"), "{e}");
        let truncated = TWO_JOINTS.replace("Frames: 2", "Frames: 3");
        let e = Bvh::parse(&truncated, Path::new("c.bvh"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("truncated"), "{e}");
        let channel = TWO_JOINTS.replace("Yrotation Xrotation", "Wrotation Xrotation");
        let e = Bvh::parse(&channel, Path::new("d.bvh"))
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("d.bvh:9:") && e.contains("Wrotation"), "{e}");
        let b = Bvh::parse(TWO_JOINTS, Path::new("e.bvh")).expect("parses");
        let e = to_frames(&b, Path::new("e.bvh"), 0.01)
            .err()
            .expect("not MVN")
            .to_string();
        assert!(e.contains("no joint 'Hips'"), "{e}");
        assert!(matches!(
            Bvh::parse(&bad_number, Path::new("a.bvh")),
            Err(BvhError::Syntax { line: 8, .. })
        ));
        assert!(matches!(
            to_frames(&b, Path::new("e.bvh"), 0.01),
            Err(BvhError::Skeleton { .. })
        ));
    }

    /// A hierarchy `depth` joints deep, each joint the only child of the one before.
    fn nested(depth: usize) -> String {
        let mut s = String::from("HIERARCHY\nROOT J0\n{\nOFFSET 0 0 0\nCHANNELS 0\n");
        for k in 1..depth {
            s += &format!("JOINT J{k}\n{{\nOFFSET 0 1 0\nCHANNELS 0\n");
        }
        s += &"}\n".repeat(depth);
        s + "MOTION\nFrames: 0\nFrame Time: 0.01\n"
    }

    #[test]
    fn sizes_and_depths_from_the_file_are_bounded() {
        // A hierarchy at the limit reads; one deeper (20,000 deep once overflowed the stack) is
        // refused at the joint that goes past it.
        assert!(Bvh::parse(&nested(MAX_DEPTH), Path::new("ok.bvh")).is_ok());
        let e = Bvh::parse(&nested(20_000), Path::new("deep.bvh"))
            .unwrap_err()
            .to_string();
        let line = 6 + 4 * (MAX_DEPTH - 1); // the joint one too deep: J64
        assert!(
            e.starts_with(&format!("deep.bvh:{line}:")) && e.contains("64 deep"),
            "{e}"
        );
        // Joints side by side: no more than MAX_JOINTS.
        let mut wide = String::from("HIERARCHY\nROOT R\n{\nOFFSET 0 0 0\nCHANNELS 0\n");
        for k in 0..2 * MAX_JOINTS {
            wide += &format!("JOINT J{k}\n{{\nOFFSET 0 1 0\nCHANNELS 0\n}}\n");
        }
        wide += "}\nMOTION\nFrames: 0\nFrame Time: 0.01\n";
        let e = Bvh::parse(&wide, Path::new("wide.bvh"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("up to 1024 joints"), "{e}");
        // A frame count no file could hold is not allocated: the file is refused as truncated.
        let huge = TWO_JOINTS.replace("Frames: 2", "Frames: 18446744073709551615");
        let e = Bvh::parse(&huge, Path::new("huge.bvh"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("but 2 frames follow"), "{e}");
        // A frame time outside 10 kHz..1 Hz is refused at its line.
        for ft in ["1e6", "2", "1e-300", "0.00001"] {
            let bad = TWO_JOINTS.replace("Frame Time: 0.05", &format!("Frame Time: {ft}"));
            let e = Bvh::parse(&bad, Path::new("ft.bvh"))
                .unwrap_err()
                .to_string();
            assert!(
                e.starts_with("ft.bvh:18:") && e.contains("outside"),
                "{ft}: {e}"
            );
        }
    }
}
