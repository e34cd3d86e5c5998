//! `trial.toml`: one walking trial — its marker and force files, the subject, which markers
//! belong to which segment, and which force columns belong to which foot. Paths are relative to
//! the `trial.toml` file.

use serde::Deserialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What is wrong with a trial description.
#[derive(Debug, thiserror::Error)]
#[error("{}: {message}", path.display())]
pub struct TrialError {
    pub path: PathBuf,
    pub message: String,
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
    pub markers: PathBuf,
    pub forces: PathBuf,
    /// Optical inverse kinematics of the same trial (an OpenSim `.mot`), to compare joint angles.
    pub ik: Option<PathBuf>,
    /// The subject's musculoskeletal model (OpenSim `.osim`), for `stride eval kinetics`.
    pub model: Option<PathBuf>,
    /// The force plates as OpenSim ExternalLoads (`.xml`), applying `forces` to the model's
    /// bodies, for the optical reference of `stride eval kinetics`.
    pub external_loads: Option<PathBuf>,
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

/// The whole trial description.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TrialSpec {
    pub name: String,
    pub subject: Subject,
    pub files: Files,
    pub feet: Feet,
    /// Markers per segment, in the order each segment's frame construction expects (see
    /// [`crate::mocap`]): `pelvis = [right ASIS, left ASIS, sacrum]`, …
    pub segments: BTreeMap<String, Vec<String>>,
    #[serde(default)]
    pub ik: IkSetup,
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
    pub fn load(path: &Path) -> Result<TrialSpec, TrialError> {
        let err = |message: String| TrialError {
            path: path.to_path_buf(),
            message,
        };
        let text = std::fs::read_to_string(path).map_err(|e| err(format!("cannot read: {e}")))?;
        let mut spec: TrialSpec = toml::from_str(&text).map_err(|e| err(e.to_string()))?;
        spec.dir = path.parent().map(Path::to_path_buf).unwrap_or_default();
        if !(spec.subject.mass_kg > 10.0 && spec.subject.mass_kg < 300.0) {
            return Err(err(format!(
                "subject.mass_kg = {} is not a human mass",
                spec.subject.mass_kg
            )));
        }
        for (seg, n) in REQUIRED_SEGMENTS {
            match spec.segments.get(seg) {
                None => return Err(err(format!("segments.{seg} is missing"))),
                Some(m) if m.len() < n => {
                    return Err(err(format!(
                        "segments.{seg} names {} markers, needs at least {n}",
                        m.len()
                    )))
                }
                _ => {}
            }
        }
        if let Some(extra) = spec
            .segments
            .keys()
            .find(|k| !REQUIRED_SEGMENTS.iter().any(|(s, _)| s == k))
        {
            return Err(err(format!(
                "segments.{extra} is not a segment stride knows"
            )));
        }
        if let Some((name, w)) = spec
            .ik
            .weights
            .iter()
            .find(|(_, w)| !(w.is_finite() && **w >= 0.0))
        {
            return Err(err(format!(
                "ik.weights.\"{name}\" = {w}: a weight is a finite number ≥ 0"
            )));
        }
        if let Some((name, v)) = spec.ik.fixed.iter().find(|(_, v)| !v.is_finite()) {
            return Err(err(format!("ik.fixed.{name} = {v} is not a number")));
        }
        Ok(spec)
    }

    pub fn markers_path(&self) -> PathBuf {
        self.dir.join(&self.files.markers)
    }
    pub fn forces_path(&self) -> PathBuf {
        self.dir.join(&self.files.forces)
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
    pub fn segment(&self, key: &str) -> &[String] {
        self.segments.get(key).map(Vec::as_slice).unwrap_or(&[])
    }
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
        assert!(e.message.contains("ik.weights.\"L.Heel\""), "{e}");
        let e = load_with("[ik]\nweight = 1\n").expect_err("unknown key");
        assert!(e.message.contains("weight"), "{e}");
    }
}
