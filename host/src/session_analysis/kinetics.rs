//! The host's musculoskeletal kinetics of a recording ([`crate::kinetics`]) as the OpenSim
//! tables the analysis writes: fitted coordinates, muscle forces, joint reactions, predicted
//! GRF&M.

use crate::export::GRF_PREFIX;
use crate::kinetics::mapping::{Mapping, MappingError};
use crate::kinetics::{imu_kinetics, KineticsError, KineticsOptions};
use std::path::Path;
use stride_core::body::BodyDimensions;
use stride_core::protocol::SegmentFrame;
use stride_lab::formats::storage::Table;
use stride_msk::OsimError;

/// Why there are no kinetics for a recording (shown in the summary and the report).
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum KineticsUnavailable {
    #[error("kinetics: {0}")]
    Model(#[from] OsimError),
    #[error("kinetics: {0}")]
    Mapping(#[from] MappingError),
    #[error("kinetics: {0}")]
    Unusable(#[from] ModelUnusable),
    #[error("kinetics: {0}")]
    Run(#[from] KineticsError),
}

/// OpenSim tables to write: (file name, table).
pub type Tables = Vec<(String, Table)>;

/// What the host's musculoskeletal pipeline produced for a recording.
pub enum Kinetics {
    /// OpenSim tables to write (file name, table): inverse dynamics, muscle forces, joint
    /// reaction forces, predicted GRF&M; and what the run warned of — frames the recruitment
    /// could not balance within its limits, counted, and the pipeline's warnings.
    Tables(Tables, Vec<String>),
    /// Why there is nothing.
    NotAvailable(KineticsUnavailable),
}

/// Kinetics from the recording's calibrated frames with the host pipeline
/// ([`crate::kinetics`]): the model (`model`, else stride's built-in lower-limb model scaled to
/// the recorded body) fitted to the segment orientations, inverse dynamics, muscle recruitment
/// with foot contact actuators (predicted GRF&M) and joint reaction forces. Writes the fitted
/// coordinates, muscle forces, joint reactions and the predicted GRF&M as OpenSim tables.
/// A model the user gave is loaded and checked first, by [`load_model`].
pub fn kinetics_from_frames(
    frames: &[&SegmentFrame],
    body: &BodyDimensions,
    model: Option<&UserModel>,
) -> Kinetics {
    match kinetics_tables(frames, body, model) {
        Ok((tables, notes)) => Kinetics::Tables(tables, notes),
        Err(why) => Kinetics::NotAvailable(why),
    }
}

/// A model the user gave for a recording's kinetics, read and mapped onto stride's segments.
pub struct UserModel {
    pub model: stride_msk::model::Model,
    pub mapping: Mapping,
}

/// Reads the model at `path` and maps it onto stride's segments: a model the user asked for
/// that cannot be used is an error (its file and line), not a note after the rest is written.
pub fn load_model(path: &Path) -> Result<UserModel, KineticsUnavailable> {
    let model = stride_msk::model::Model::from_file(path)?;
    let mapping = Mapping::default_for(&model).map_err(|e| ModelUnusable {
        path: path.to_path_buf(),
        source: e,
    })?;
    Ok(UserModel { model, mapping })
}

/// A model that reads but cannot be mapped onto stride's segments.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct ModelUnusable {
    pub path: std::path::PathBuf,
    #[source]
    pub source: MappingError,
}

fn kinetics_tables(
    frames: &[&SegmentFrame],
    body: &BodyDimensions,
    user: Option<&UserModel>,
) -> Result<(Tables, Vec<String>), KineticsUnavailable> {
    let builtin;
    let (model, mapping) = match user {
        Some(u) => (&u.model, u.mapping.clone()),
        None => {
            builtin = stride_msk::builtin::lower_limb(&stride_msk::builtin::Subject::new(
                body.height_m as f64,
                body.mass_kg as f64,
            ));
            (&builtin, Mapping::default_for(&builtin)?)
        }
    };
    let owned: Vec<SegmentFrame> = frames.iter().map(|f| **f).collect();
    let opts = KineticsOptions {
        height_m: (body.height_m > 0.0).then_some(body.height_m as f64),
        ..KineticsOptions::default()
    };
    let mut warnings = Vec::new();
    let time = |f: &SegmentFrame| f.t.micros as f64 * 1e-6;
    let (kin, k) = imu_kinetics(
        model,
        &mapping,
        &owned,
        &time,
        body.mass_kg as f64,
        &opts,
        &mut warnings,
    )?;
    let table = |name: &str, labels: Vec<String>, rows: Vec<Vec<f64>>, deg: bool| Table {
        name: name.into(),
        in_degrees: deg,
        labels,
        time: k.times.clone(),
        rows,
    };
    let coords = Table {
        name: "Coordinates".into(),
        in_degrees: true,
        labels: model.coordinates.iter().map(|c| c.name.clone()).collect(),
        time: kin.motion.times.clone(),
        rows: kin
            .motion
            .q
            .iter()
            .map(|q| {
                q.iter()
                    .zip(&model.coordinates)
                    .map(|(v, c)| {
                        if c.motion == stride_msk::model::MotionType::Rotational {
                            v.to_degrees()
                        } else {
                            *v
                        }
                    })
                    .collect()
            })
            .collect(),
    };
    let mut jr_labels = Vec::new();
    for j in &k.joints {
        for c in [
            "force_ap", "force_pd", "force_ml", "moment_x", "moment_y", "moment_z",
        ] {
            jr_labels.push(format!("{j}_{c}"));
        }
    }
    let jr_rows = k
        .reactions
        .iter()
        .map(|r| {
            r.iter()
                .flat_map(|j| j.force.into_iter().chain(j.moment))
                .collect()
        })
        .collect();
    let mut grf_labels = Vec::new();
    for p in GRF_PREFIX {
        for c in [
            "force_vx", "force_vy", "force_vz", "force_px", "force_py", "force_pz", "torque_x",
            "torque_y", "torque_z",
        ] {
            grf_labels.push(format!("{p}{c}"));
        }
    }
    let grf_rows = k
        .feet
        .iter()
        .map(|feet| {
            feet.iter()
                .flat_map(|f| {
                    let cop = if f.cop.x.is_finite() {
                        f.cop
                    } else {
                        nalgebra::Vector3::zeros()
                    };
                    [
                        f.force.x,
                        f.force.y,
                        f.force.z,
                        cop.x,
                        cop.y,
                        cop.z,
                        0.0,
                        f.free_moment,
                        0.0,
                    ]
                })
                .collect()
        })
        .collect();
    // Frames the recruitment could not balance within its limits: counted and said, the first
    // named (their forces are the best it found) — before, they went unsaid.
    let mut notes: Vec<String> = warnings
        .into_iter()
        .map(|w| format!("kinetics: {w}"))
        .collect();
    if let Some((t, why)) = k.failures.first() {
        notes.push(format!(
            "kinetics: {} of {} frames ({:.1} %) not balanced within the muscles' strength and the residuals' limits (first at {t:.3} s: {why}); their forces are the best the recruitment found",
            k.failures.len(),
            k.times.len(),
            100.0 * k.failures.len() as f64 / k.times.len().max(1) as f64
        ));
    }
    let tables = vec![
        ("model_coordinates.mot".into(), coords),
        (
            "muscle_forces.sto".into(),
            table(
                "MuscleForces",
                k.muscle_names.clone(),
                k.muscle_forces.clone(),
                false,
            ),
        ),
        (
            "joint_reactions.sto".into(),
            table("JointReactions", jr_labels, jr_rows, false),
        ),
        (
            "predicted_grf.mot".into(),
            table("PredictedGRF", grf_labels, grf_rows, false),
        ),
    ];
    Ok((tables, notes))
}

#[cfg(all(test, feature = "sim"))]
mod tests {
    use super::*;

    #[test]
    fn the_notes_count_the_frames_the_recruitment_could_not_balance() {
        let s = stride_sim::Scenario::walk(3.0, 5).run_in_process();
        let (d, _, _) = crate::stream::decode_all(&s);
        let cal = crate::export::calibrated(&d.frames);
        let body = d.device.as_ref().map(|x| x.body).expect("device info");
        let Kinetics::Tables(tables, notes) = kinetics_from_frames(&cal, &body, None) else {
            panic!("no kinetics");
        };
        let frames = tables
            .iter()
            .find(|(n, _)| n == "muscle_forces.sto")
            .map(|(_, t)| t.time.len())
            .expect("muscle forces");
        // Every note is the pipeline's; a count of unbalanced frames names the frames it is of.
        assert!(
            notes.iter().all(|n| n.starts_with("kinetics: ")),
            "{notes:?}"
        );
        for n in notes.iter().filter(|n| n.contains("not balanced")) {
            let of: usize = n
                .split(" of ")
                .nth(1)
                .and_then(|r| r.split_whitespace().next())
                .and_then(|v| v.parse().ok())
                .expect("a count");
            assert_eq!(of, frames, "{n}");
        }
    }
}
