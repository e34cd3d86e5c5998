//! `trial.toml`: one walking trial — its files (a C3D, or a marker file and a force file), the
//! subject, and optionally which markers belong to which segment, which force columns belong to
//! which foot and the lab's axes. What the file leaves out is detected from the recording and
//! said as assumed. Paths are relative to the `trial.toml` file.

use crate::lab_frame::{Axis, LabGiven};
use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What is wrong with a trial description (or with the trial's data it describes), naming the
/// `trial.toml`: `file: message`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrialError {
    /// The file could not be read at all.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// Neither a C3D nor a marker file, or both.
    #[error("{}: [files] needs either c3d = \"…\" or markers = \"…\" (with forces = \"…\"), not {found}", path.display())]
    Files { path: PathBuf, found: &'static str },
    /// A `[lab]` entry that is not an axis.
    #[error("{}: {source}", path.display())]
    Lab {
        path: PathBuf,
        #[source]
        source: crate::lab_frame::LabFrameError,
    },
    /// Not valid TOML, or not the fields a trial has; `offset` is the byte range's start, `line`
    /// and `column` (1-based) where it is. One line: the parser's message, without its snippet
    /// (which repeats the whole line, however long).
    #[error("{}{}: {}", path.display(), at_line(*line, *column, *offset), source.message().trim().replace('\n', "; "))]
    Toml {
        path: PathBuf,
        offset: Option<usize>,
        line: Option<usize>,
        column: Option<usize>,
        #[source]
        source: Box<toml::de::Error>,
    },
    /// `subject.mass_kg` outside 10–300 kg.
    #[error("{}: subject.mass_kg = {mass_kg} is not a human mass", path.display())]
    Mass { path: PathBuf, mass_kg: f64 },
    /// A segment of [`REQUIRED_SEGMENTS`] not mapped.
    #[error("{}: segments.{segment} is missing", path.display())]
    MissingSegment { path: PathBuf, segment: String },
    /// A segment mapped to fewer markers than its frame needs.
    #[error("{}: segments.{segment} names {found} markers, needs at least {needed}", path.display())]
    TooFewMarkers {
        path: PathBuf,
        segment: String,
        found: usize,
        needed: usize,
    },
    /// A segment key that is not one of [`REQUIRED_SEGMENTS`].
    #[error("{}: segments.{segment} is not a segment stride knows", path.display())]
    UnknownSegment { path: PathBuf, segment: String },
    /// A marker's IK weight that is negative or not finite.
    #[error("{}: ik.weights.\"{marker}\" = {weight}: a weight is a finite number ≥ 0", path.display())]
    IkWeight {
        path: PathBuf,
        marker: String,
        weight: f64,
    },
    /// A held coordinate's value that is not a number.
    #[error("{}: ik.fixed.{coordinate} = {value} is not a number", path.display())]
    IkFixed {
        path: PathBuf,
        coordinate: String,
        value: f64,
    },
    /// The trial's data do not hold what the description says (a marker missing from the
    /// marker file, a subject the markers do not fit).
    #[error("{}: {message}", path.display())]
    Invalid { path: PathBuf, message: String },
}

/// `:line:column (byte offset)` where known, for a message.
fn at_line(line: Option<usize>, column: Option<usize>, offset: Option<usize>) -> String {
    match (line, column, offset) {
        (Some(l), Some(c), Some(o)) => format!(":{l}:{c} (byte {o})"),
        _ => String::new(),
    }
}

impl TrialError {
    /// What the trial's data (described by the `trial.toml` at `path`) do not satisfy.
    pub fn invalid(path: &Path, message: impl Into<String>) -> Self {
        Self::Invalid {
            path: path.to_path_buf(),
            message: message.into(),
        }
    }

    /// The `trial.toml` the error is about.
    pub fn path(&self) -> &Path {
        match self {
            Self::Read { path, .. }
            | Self::Toml { path, .. }
            | Self::Files { path, .. }
            | Self::Lab { path, .. }
            | Self::Mass { path, .. }
            | Self::MissingSegment { path, .. }
            | Self::TooFewMarkers { path, .. }
            | Self::UnknownSegment { path, .. }
            | Self::IkWeight { path, .. }
            | Self::IkFixed { path, .. }
            | Self::Invalid { path, .. } => path,
        }
    }
}

/// The force-file columns of one foot: prefixes completed by `x`, `y`, `z`.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct FootColumns {
    /// Force prefix, e.g. `ground_force_v` for `ground_force_vx/vy/vz`.
    pub force: String,
    /// Centre-of-pressure prefix, e.g. `ground_force_p`.
    pub point: String,
    /// Torque prefix, e.g. `ground_torque_` (the free moment is its y).
    pub torque: String,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Subject {
    pub mass_kg: f64,
    /// Body height, m; absent: from the highest head marker (`segments.head`'s last marker).
    pub height_m: Option<f64>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Files {
    /// A C3D holding the markers and the force plates (instead of `markers` and `forces`).
    pub c3d: Option<PathBuf>,
    /// The marker file (`.trc` or `.c3d`).
    pub markers: Option<PathBuf>,
    /// The force file (an OpenSim `.mot`), by the columns of `[feet]`.
    pub forces: Option<PathBuf>,
    /// Optical inverse kinematics of the same trial (an OpenSim `.mot`), to compare joint angles.
    pub ik: Option<PathBuf>,
    /// The subject's musculoskeletal model (OpenSim `.osim`), for `stride eval kinetics`.
    pub model: Option<PathBuf>,
    /// The force plates as OpenSim ExternalLoads (`.xml`), applying `forces` to the model's
    /// bodies, for the optical reference of `stride eval kinetics`.
    pub external_loads: Option<PathBuf>,
}

/// The trial's real IMUs: where their samples are and, optionally, which sensor is on which
/// segment (absent: found from the markers, by which segment each sensor's rotation matches).
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Imus {
    /// The recording: a C3D with IMU channels, a folder of Xsens exports, or a CSV with `map`;
    /// absent: the trial's `c3d`.
    pub source: Option<PathBuf>,
    /// A CSV source's sensor map.
    pub map: Option<PathBuf>,
    /// Sensor name → segment (`"Sensor 1" = "left_shank"`): checked against the markers.
    #[serde(default)]
    pub sensors: BTreeMap<String, String>,
}

#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Feet {
    pub right: FootColumns,
    pub left: FootColumns,
}

/// How stride's own marker IK treats this trial's markers, where it solves one (`stride eval
/// kinetics` on a model the trial's IK was not solved for). Both tables are optional.
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IkSetup {
    /// Weight per marker name (OpenSim's IK task weights; markers not named weigh 1).
    #[serde(default)]
    pub weights: BTreeMap<String, f64>,
    /// Coordinates held at a value instead of fitted (degrees for rotations, metres for
    /// translations), as a lab locks those its markers cannot resolve.
    #[serde(default)]
    pub fixed: BTreeMap<String, f64>,
}

/// The lab's axes and floor (`[lab]`), each detected where absent
/// ([`crate::lab_frame::LabFrame::detect`]).
#[derive(Clone, Debug, Default, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Lab {
    /// The lab axis pointing up: `+Z`, `+Y`, ….
    pub vertical: Option<String>,
    /// The lab axis the subject walks along: `+X`, `-X`, `+Y`, ….
    pub forward: Option<String>,
    /// The floor's height along the vertical, m.
    pub floor_m: Option<f64>,
}

/// The whole trial description.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TrialSpec {
    pub name: String,
    pub subject: Subject,
    pub files: Files,
    /// The force file's columns per foot; absent for a C3D (the plates are assigned to the
    /// feet by their centre of pressure).
    pub feet: Option<Feet>,
    /// Markers per segment, in the order each segment's frame construction expects
    /// ([`crate::marker_set::explicit`]): `pelvis = [right ASIS, left ASIS, sacrum]`, …;
    /// absent: recognised from the labels ([`crate::marker_set::recognise`]).
    pub segments: Option<BTreeMap<String, Vec<String>>>,
    #[serde(default)]
    pub lab: Lab,
    #[serde(default)]
    pub ik: IkSetup,
    /// Real IMUs recorded with the trial (`stride eval imu --trial`).
    pub imus: Option<Imus>,
    /// Folder of the `trial.toml`; file paths are relative to it.
    #[serde(skip)]
    pub dir: PathBuf,
}

/// The segment keys a trial must map, and how many markers each needs at least.
pub const REQUIRED_SEGMENTS: [(&str, usize); 15] = [
    ("pelvis", 3),
    ("trunk", 3),
    ("head", 3),
    ("right_thigh", 3),
    ("right_shank", 3),
    ("right_foot", 4),
    ("left_thigh", 3),
    ("left_shank", 3),
    ("left_foot", 4),
    ("right_upper_arm", 2),
    ("right_forearm", 3),
    ("left_upper_arm", 2),
    ("left_forearm", 3),
    ("right_shoulder", 1),
    ("left_shoulder", 1),
];

impl TrialSpec {
    /// Reads and checks the trial file at `path`.
    pub fn load(path: &Path) -> Result<TrialSpec, TrialError> {
        let text = std::fs::read_to_string(path).map_err(|source| TrialError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    /// Reads and checks a trial file's text; `path` names it in errors and places the files it
    /// names.
    pub fn parse(text: &str, path: &Path) -> Result<TrialSpec, TrialError> {
        let file = || path.to_path_buf();
        let mut spec: TrialSpec = toml::from_str(text).map_err(|source| {
            let offset = source.span().map(|r| r.start.min(text.len()));
            let at = offset.map(|o| crate::formats::position::line_column(text, o));
            TrialError::Toml {
                path: file(),
                offset,
                line: at.map(|a| a.0),
                column: at.map(|a| a.1),
                source: Box::new(source),
            }
        })?;
        spec.dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        if !stride_core::body::plausible_mass(spec.subject.mass_kg) {
            return Err(TrialError::Mass {
                path: file(),
                mass_kg: spec.subject.mass_kg,
            });
        }
        match (&spec.files.c3d, &spec.files.markers, &spec.files.forces) {
            (Some(_), None, None) | (None, Some(_), _) => {}
            (None, None, _) => {
                return Err(TrialError::Files {
                    path: file(),
                    found: "neither",
                })
            }
            (Some(_), _, _) => {
                return Err(TrialError::Files {
                    path: file(),
                    found: "a c3d with a markers or forces file",
                })
            }
        }
        spec.lab_given().map_err(|source| TrialError::Lab {
            path: file(),
            source,
        })?;
        if let Some(segments) = &spec.segments {
            check_segments(segments, path)?;
        }
        if let Some((name, w)) = spec
            .ik
            .weights
            .iter()
            .find(|(_, w)| !(w.is_finite() && **w >= 0.0))
        {
            return Err(TrialError::IkWeight {
                path: file(),
                marker: name.clone(),
                weight: *w,
            });
        }
        if let Some((name, v)) = spec.ik.fixed.iter().find(|(_, v)| !v.is_finite()) {
            return Err(TrialError::IkFixed {
                path: file(),
                coordinate: name.clone(),
                value: *v,
            });
        }
        Ok(spec)
    }

    /// The file the markers are read from: the C3D, or `markers`.
    pub fn markers_path(&self) -> PathBuf {
        match (&self.files.c3d, &self.files.markers) {
            (Some(c3d), _) => self.dir.join(c3d),
            (None, Some(m)) => self.dir.join(m),
            (None, None) => self.dir.clone(),
        }
    }
    /// The file the ground reaction forces are read from: the C3D, or `forces` (None: a trial
    /// without force data).
    pub fn forces_path(&self) -> Option<PathBuf> {
        match (&self.files.c3d, &self.files.forces) {
            (Some(c3d), _) => Some(self.dir.join(c3d)),
            (None, f) => f.as_ref().map(|f| self.dir.join(f)),
        }
    }
    /// The `[lab]` table read as axes.
    pub fn lab_given(&self) -> Result<LabGiven, crate::lab_frame::LabFrameError> {
        let axis = |option: &'static str, v: &Option<String>| {
            v.as_deref().map(|v| Axis::parse(option, v)).transpose()
        };
        Ok(LabGiven {
            vertical: axis("vertical", &self.lab.vertical)?,
            forward: axis("forward", &self.lab.forward)?,
            floor_m: self.lab.floor_m,
        })
    }
    /// The IMU recording's path, where the trial has IMUs.
    pub fn imu_source_path(&self) -> Option<PathBuf> {
        let imus = self.imus.as_ref()?;
        let source = imus.source.as_ref().or(self.files.c3d.as_ref())?;
        Some(self.dir.join(source))
    }

    pub fn ik_path(&self) -> Option<PathBuf> {
        self.files.ik.as_ref().map(|p| self.dir.join(p))
    }
    pub fn model_path(&self) -> Option<PathBuf> {
        self.files.model.as_ref().map(|p| self.dir.join(p))
    }
    pub fn external_loads_path(&self) -> Option<PathBuf> {
        self.files.external_loads.as_ref().map(|p| self.dir.join(p))
    }
}

/// A trial's explicit `[segments]` table: every segment of [`REQUIRED_SEGMENTS`] with at least
/// its markers, and no other.
fn check_segments(segments: &BTreeMap<String, Vec<String>>, path: &Path) -> Result<(), TrialError> {
    let file = || path.to_path_buf();
    for (seg, n) in REQUIRED_SEGMENTS {
        match segments.get(seg) {
            None => {
                return Err(TrialError::MissingSegment {
                    path: file(),
                    segment: seg.to_string(),
                })
            }
            Some(m) if m.len() < n => {
                return Err(TrialError::TooFewMarkers {
                    path: file(),
                    segment: seg.to_string(),
                    found: m.len(),
                    needed: n,
                })
            }
            _ => {}
        }
    }
    if let Some(extra) = segments
        .keys()
        .find(|k| !REQUIRED_SEGMENTS.iter().any(|(s, _)| s == k))
    {
        return Err(TrialError::UnknownSegment {
            path: file(),
            segment: extra.clone(),
        });
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A complete trial description with `extra` appended, loaded from a temporary file.
    fn load_with(extra: &str) -> Result<TrialSpec, TrialError> {
        let mut text = String::from(
            "name = \"t\"\n[subject]\nmass_kg = 70.0\n[files]\nmarkers = \"m.trc\"\nforces = \"f.mot\"\n\
             [feet.right]\nforce = \"a\"\npoint = \"b\"\ntorque = \"c\"\n\
             [feet.left]\nforce = \"d\"\npoint = \"e\"\ntorque = \"f\"\n[segments]\n",
        );
        for (seg, n) in REQUIRED_SEGMENTS {
            let names: Vec<String> = (0..n).map(|k| format!("\"{seg}{k}\"")).collect();
            text += &format!("{seg} = [{}]\n", names.join(", "));
        }
        text += extra;
        let dir = std::env::temp_dir().join(format!(
            "stride-trial-{}-{}",
            std::process::id(),
            extra.len()
        ));
        std::fs::create_dir_all(&dir).expect("temp dir");
        let path = dir.join("trial.toml");
        std::fs::write(&path, text).expect("write");
        let spec = TrialSpec::load(&path);
        let _ = std::fs::remove_dir_all(&dir);
        spec
    }

    #[test]
    fn the_ik_setup_is_optional_and_read_when_given() {
        let plain = load_with("").expect("loads");
        assert_eq!(plain.ik, IkSetup::default());
        let spec =
            load_with("[ik.weights]\n\"R.ASIS\" = 10.0\n[ik.fixed]\nsubtalar_angle_r = 5.04\n")
                .expect("loads");
        assert_eq!(spec.ik.weights.get("R.ASIS"), Some(&10.0));
        assert_eq!(spec.ik.fixed.get("subtalar_angle_r"), Some(&5.04));
    }

    #[test]
    fn a_negative_ik_weight_names_the_marker() {
        let e = load_with("[ik.weights]\n\"L.Heel\" = -1.0\n").expect_err("refused");
        assert!(e.to_string().contains("ik.weights.\"L.Heel\""), "{e}");
        assert!(
            matches!(&e, TrialError::IkWeight { marker, .. } if marker == "L.Heel"),
            "{e:?}"
        );
        let e = load_with("[ik]\nweight = 1\n").expect_err("unknown key");
        assert!(
            matches!(
                &e,
                TrialError::Toml {
                    offset: Some(_),
                    ..
                }
            ) && e.to_string().contains("weight"),
            "{e}"
        );
        // One line naming where, however long the line (a 20,000-deep array).
        let deep = format!("v = {}{}\n", "[".repeat(20_000), "]".repeat(20_000));
        let e = load_with(&deep).expect_err("too deep");
        let msg = e.to_string();
        assert!(msg.lines().count() == 1 && msg.len() < 300, "{msg}");
        assert!(msg.contains("(byte "), "{msg}");
    }
}
