//! The model both runs drive: `--model` (a file, or `builtin`), else the trial's, else stride's
//! built-in lower-limb model scaled to the subject; and the trial's external loads on it.

use crate::trial::LoadedTrial;
use crate::EvalError;
use std::path::{Path, PathBuf};
use stride_msk::external::ExternalLoads;
use stride_msk::model::Model;

/// The model, what it is called in the report, and the trial's measured loads applied to it.
pub(crate) struct ModelSetup {
    pub model: Model,
    /// Its file, or "built-in lower-limb model".
    pub name: String,
    /// Whether it is the trial's own `[files] model` (the one its IK was solved for).
    pub trial_model: bool,
    /// The trial's measured loads on the model: its `[files] external_loads`, else the plates
    /// as given to the feet ([`super::plate_loads`]).
    pub loads: ExternalLoads,
    /// Where the loads came from, said with the trial's notes.
    pub loads_source: String,
}

impl ModelSetup {
    /// The model for `trial`, `model_path` overriding the trial's, with the trial's external
    /// loads, or its plates' where it names none.
    pub(crate) fn choose(
        trial: &LoadedTrial,
        model_path: Option<&Path>,
    ) -> Result<ModelSetup, EvalError> {
        let spec = &trial.spec;
        let chosen: Option<PathBuf> = model_path
            .map(Path::to_path_buf)
            .or_else(|| spec.model_path());
        let (model, name) = match &chosen {
            Some(p) if p.as_os_str() != "builtin" => {
                (Model::from_file(p)?, p.display().to_string())
            }
            // The height from the trial (or its head marker, as the virtual IMUs use).
            _ => (
                stride_msk::builtin::lower_limb(&stride_msk::builtin::Subject::new(
                    trial.motion.height_m,
                    spec.subject.mass_kg,
                )),
                "built-in lower-limb model".to_string(),
            ),
        };
        let trial_model = chosen.is_some() && chosen == spec.model_path();
        let (loads, loads_source) = match spec.external_loads_path() {
            Some(path) => (
                ExternalLoads::from_file(&path, &model)?,
                format!("the reference's measured loads: {}", path.display()),
            ),
            None => super::plate_loads::from_plates(trial, &model)?,
        };
        Ok(ModelSetup {
            model,
            name,
            trial_model,
            loads,
            loads_source,
        })
    }

    /// The model coordinates `names` names (`--ceiling-optical`), as indices; an error naming
    /// one the model lacks.
    pub(crate) fn coordinates(&self, names: &[String]) -> Result<Vec<usize>, EvalError> {
        names
            .iter()
            .map(|n| {
                self.model
                    .coordinate_index(n)
                    .ok_or_else(|| EvalError::UnknownCoordinate {
                        coordinate: n.clone(),
                        model: self.name.clone(),
                    })
            })
            .collect()
    }
}
