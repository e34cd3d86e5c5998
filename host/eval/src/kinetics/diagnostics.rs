//! What the seed's tables do not show but explain them: the ceilings the motion sets, the
//! contact model on the optical motion, the centre of pressure, the proximodistal forces by
//! source and phase, the fit's coordinate offsets, gait events and the recruitment's helpers.

use super::angles::CoordinateOffset;
use super::cop::{CopAgainstCarried, CopAlongFoot};
use super::double_support::DoubleSupportSplit;
use super::evaluation::Evaluation;
use super::events::EventTiming;
use super::optical::OpticalPrediction;
use super::pd_breakdown::PdBreakdown;
use super::residuals::RecruitmentUse;
use crate::EvalError;
use stride_lab::metrics::Agreement;

/// The diagnostics of one evaluation, as [`super::KineticsReport`] gives them.
pub(crate) struct Diagnostics {
    pub ceiling: Vec<(&'static str, Agreement)>,
    pub ceiling_carried: Vec<(&'static str, Agreement)>,
    pub optical: OpticalPrediction,
    pub cop_carried: Option<CopAgainstCarried>,
    pub cop_along: Option<CopAlongFoot>,
    pub pd_breakdown: Vec<PdBreakdown>,
    pub coordinate_offsets: Vec<CoordinateOffset>,
    pub events: Vec<EventTiming>,
    pub recruitment: RecruitmentUse,
    /// The pelvis residuals' means in single support: predicted, reference run, carried.
    pub single_support: [Vec<(String, f64)>; 3],
    pub double_support: DoubleSupportSplit,
    pub warnings: Vec<String>,
}

impl Evaluation<'_> {
    /// Runs the diagnostics, `ceiling_optical` the model coordinates the ceiling run takes from
    /// the optical IK.
    pub(crate) fn diagnose(&self, ceiling_optical: &[usize]) -> Result<Diagnostics, EvalError> {
        let ceilings = self.ceiling_runs(ceiling_optical);
        let agreements = |k: &Option<_>| {
            k.as_ref()
                .map(|k| self.pd_agreements(k))
                .unwrap_or_default()
        };
        let carried = ceilings.carried.as_ref();
        let mut warnings = Vec::new();
        Ok(Diagnostics {
            ceiling: agreements(&ceilings.optical_translation),
            ceiling_carried: agreements(&ceilings.carried),
            optical: self.optical_prediction(&mut warnings),
            cop_carried: carried.map(|c| self.cop_against(c)),
            cop_along: carried.and_then(|c| self.cop_along(c)),
            pd_breakdown: self.pd_breakdown(),
            coordinate_offsets: self.coordinate_offsets(),
            events: self.gait_events()?,
            recruitment: self.recruitment_use(),
            single_support: self.single_support_residuals(carried),
            double_support: self.double_support(),
            warnings,
        })
    }
}
