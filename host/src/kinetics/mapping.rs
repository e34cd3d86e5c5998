//! Which model body each measured segment drives, and how much it counts in the orientation fit.
//!
//! A mapping file is TOML, one entry per stride segment that drives a body:
//!
//! ```toml
//! [segments]
//! pelvis = { body = "pelvis", weight = 1.0 }
//! right_upper_leg = { body = "femur_r" }      # weight defaults to 1
//! ```
//!
//! Segment names are stride's (`pelvis`, `sternum`, `head`, `right_upper_leg`, `right_lower_leg`,
//! `right_foot`, … as in [`stride_core::body::Segment::name`]). Without a file, [`Mapping::default_for`]
//! uses the body names that gait2392 and stride's built-in model share.

use nalgebra::{Matrix3, Vector3};
use std::path::Path;
use stride_core::body::Segment;
use stride_msk::kinematics::body_poses;
use stride_msk::model::Model;

/// One measured segment driving one body.
#[derive(Clone, Debug, PartialEq)]
pub struct Target {
    pub segment: Segment,
    pub body: usize,
    pub weight: f64,
    /// The stride segment's frame in the body's frame, where the model's own landmarks define it
    /// ([`Mapping::register_to_landmarks`]); `None`: the model's default pose is taken as the
    /// N-pose for this body.
    pub segment_in_body: Option<Matrix3<f64>>,
}

/// The model markers that locate stride's anatomical segment definitions (as the trial's
/// `[segments]` name them): pelvis `[right ASIS, left ASIS, sacrum]`, trunk
/// `[right acromion, left acromion]`.
#[derive(Clone, Debug, Default)]
pub struct Landmarks {
    pub pelvis: Option<[String; 3]>,
    pub shoulders: Option<[String; 2]>,
}

/// The segment-to-body mapping of an orientation fit.
#[derive(Clone, Debug, PartialEq)]
pub struct Mapping {
    pub targets: Vec<Target>,
}

/// What was wrong with a mapping.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum MappingError {
    /// [`Mapping::default_for`] found no pelvis body to map.
    #[error("model {model} has no body named \"pelvis\": give a segment mapping file")]
    NoPelvis { model: String },
    #[error("{file}:{line}: not valid TOML: {message}")]
    Toml {
        file: String,
        line: usize,
        message: String,
    },
    #[error("{file}: no [segments] table")]
    NoSegments { file: String },
    #[error("{file}: [segments] {segment}: not a stride segment name")]
    UnknownSegment { file: String, segment: String },
    #[error("{file}: [segments] {segment}: needs body = \"…\"")]
    NoBodyGiven { file: String, segment: String },
    #[error("{file}: [segments] {segment}: the model has no body {body:?}")]
    NoSuchBody {
        file: String,
        segment: String,
        body: String,
    },
    #[error("{file}: [segments] {segment}: weight must be a number ≥ 0")]
    BadWeight { file: String, segment: String },
    #[error("{file}: [segments] is empty")]
    Empty { file: String },
    #[error("{file}: {source}")]
    Io {
        file: String,
        source: std::io::Error,
    },
}

/// Segment names as mapping files spell them.
pub fn segment_by_name(name: &str) -> Option<Segment> {
    Segment::ALL.into_iter().find(|s| s.name() == name)
}

impl Mapping {
    /// The lower-limb and trunk bodies of OpenSim's gait models (gait2392, gait2354, Rajagopal)
    /// and of stride's built-in model, where the model has them: sternum → torso, thighs → femur,
    /// shanks → tibia, feet → calcn. Errors if the model has none of them.
    pub fn default_for(model: &Model) -> Result<Self, MappingError> {
        let pairs = [
            (Segment::Pelvis, "pelvis"),
            (Segment::Sternum, "torso"),
            (Segment::RightUpperLeg, "femur_r"),
            (Segment::RightLowerLeg, "tibia_r"),
            (Segment::RightFoot, "calcn_r"),
            (Segment::LeftUpperLeg, "femur_l"),
            (Segment::LeftLowerLeg, "tibia_l"),
            (Segment::LeftFoot, "calcn_l"),
        ];
        let targets: Vec<Target> = pairs
            .iter()
            .filter_map(|&(segment, body)| {
                model.body_index(body).map(|b| Target {
                    segment,
                    body: b,
                    weight: 1.0,
                    segment_in_body: None,
                })
            })
            .collect();
        if targets.iter().all(|t| t.segment != Segment::Pelvis) {
            return Err(MappingError::NoPelvis {
                model: model.name.clone(),
            });
        }
        Ok(Mapping { targets })
    }

    /// Registers the pelvis and trunk bodies to stride's segment definitions (DESIGN.md; the
    /// same functions that define them from a trial's markers) evaluated on the model's own
    /// markers in its default pose. A model's body frames need not coincide with stride's
    /// segments: gait2392's torso frame sits at its back joint, behind stride's lumbosacral
    /// point, so taking the torso frame for the trunk in the N-pose would register the model's
    /// trunk some 10° too far back. `height_m` sets stride's pelvis height (lumbosacral point).
    /// Returns what was registered, or why not (markers missing).
    pub fn register_to_landmarks(
        &mut self,
        model: &Model,
        landmarks: &Landmarks,
        height_m: f64,
    ) -> Vec<String> {
        use stride_lab::landmarks::{lumbar_point, pelvis_frame, trunk_frame};
        let mut notes = Vec::new();
        let mut poses = Vec::new();
        body_poses(model, &model.default_q(), &mut poses);
        let at = |name: &str| -> Option<Vector3<f64>> {
            let m = model.marker(name)?;
            let p = &poses[m.body];
            Some(p.rot * m.location + p.trans)
        };
        let missing = |names: &[String]| -> String {
            names
                .iter()
                .filter(|n| model.marker(n).is_none())
                .cloned()
                .collect::<Vec<_>>()
                .join(", ")
        };
        let Some(names) = &landmarks.pelvis else {
            return notes;
        };
        let (Some(ra), Some(la), Some(sa)) = (at(&names[0]), at(&names[1]), at(&names[2])) else {
            notes.push(format!(
                "model {} lacks marker(s) {}: its body frames are taken as stride's segments",
                model.name,
                missing(names)
            ));
            return notes;
        };
        let (pelvis, hips) = pelvis_frame(ra, la, sa);
        let origin = (hips[0] + hips[1]) * 0.5;
        let dims = stride_core::body::Dimensions::from_height(height_m as f32);
        let lumbar = lumbar_point(pelvis, origin, &dims);
        let mut frames: Vec<(Segment, Matrix3<f64>)> =
            vec![(Segment::Pelvis, *pelvis.to_rotation_matrix().matrix())];
        if let Some(sh) = &landmarks.shoulders {
            match (at(&sh[0]), at(&sh[1])) {
                (Some(r), Some(l)) => frames.push((
                    Segment::Sternum,
                    *trunk_frame(lumbar, r, l).to_rotation_matrix().matrix(),
                )),
                _ => notes.push(format!(
                    "model {} lacks marker(s) {}: its trunk body frame is taken as stride's trunk",
                    model.name,
                    missing(sh)
                )),
            }
        }
        for (segment, world) in frames {
            if let Some(t) = self.targets.iter_mut().find(|t| t.segment == segment) {
                let c = poses[t.body].rot.transpose() * world;
                let angle = super::orientation_ik::rotation_vector(&c)
                    .norm()
                    .to_degrees();
                notes.push(format!(
                    "{} registered to stride's {} from the model's markers ({angle:.1}° from the body frame)",
                    model.bodies[t.body].name,
                    segment.name()
                ));
                t.segment_in_body = Some(c);
            }
        }
        notes
    }

    pub fn from_file(path: &Path, model: &Model) -> Result<Self, MappingError> {
        let text = std::fs::read_to_string(path).map_err(|source| MappingError::Io {
            file: path.display().to_string(),
            source,
        })?;
        Self::parse(&text, &path.display().to_string(), model)
    }

    pub fn parse(text: &str, file: &str, model: &Model) -> Result<Self, MappingError> {
        let file = || file.to_string();
        let value: toml::Table = text.parse().map_err(|e: toml::de::Error| {
            let at = e.span().map_or(0, |s| s.start);
            MappingError::Toml {
                file: file(),
                line: stride_lab::formats::position::line_column(text, at).0,
                message: e.message().to_string(),
            }
        })?;
        let Some(segments) = value.get("segments").and_then(|v| v.as_table()) else {
            return Err(MappingError::NoSegments { file: file() });
        };
        let mut targets = Vec::new();
        for (name, entry) in segments {
            let segment = || name.clone();
            let segment_id = segment_by_name(name).ok_or_else(|| MappingError::UnknownSegment {
                file: file(),
                segment: segment(),
            })?;
            let body_name = entry.get("body").and_then(|b| b.as_str()).ok_or_else(|| {
                MappingError::NoBodyGiven {
                    file: file(),
                    segment: segment(),
                }
            })?;
            let body = model
                .body_index(body_name)
                .ok_or_else(|| MappingError::NoSuchBody {
                    file: file(),
                    segment: segment(),
                    body: body_name.to_string(),
                })?;
            let weight = match entry.get("weight") {
                None => 1.0,
                Some(w) => w
                    .as_float()
                    .or_else(|| w.as_integer().map(|i| i as f64))
                    .filter(|w| w.is_finite() && *w >= 0.0)
                    .ok_or_else(|| MappingError::BadWeight {
                        file: file(),
                        segment: segment(),
                    })?,
            };
            targets.push(Target {
                segment: segment_id,
                body,
                weight,
                segment_in_body: None,
            });
        }
        if targets.is_empty() {
            return Err(MappingError::Empty { file: file() });
        }
        targets.sort_by_key(|t| t.segment.index());
        Ok(Mapping { targets })
    }
}
