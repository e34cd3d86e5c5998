//! What can go wrong in the host pipeline ([`KineticsError`]).

use super::contact::FootGeometryError;
use super::translation::TranslationError;
use stride_msk::OsimError;

/// Why the host pipeline could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum KineticsError {
    /// No frame carries the hub's calibrated flag.
    #[error("no calibrated frames: the hub was never calibrated in N-pose")]
    NotCalibrated,
    /// Fewer calibrated frames than a fit needs.
    #[error("only {frames} calibrated frames: too short to analyse")]
    TooShort { frames: usize },
    /// The model's feet (the contact points' and the pelvis tracking's bodies).
    #[error(transparent)]
    Foot(#[from] FootGeometryError),
    /// The model's root cannot carry the pelvis translation.
    #[error(transparent)]
    Translation(#[from] TranslationError),
    /// The fitted coordinates could not be filtered and differentiated.
    #[error(transparent)]
    Motion(#[from] OsimError),
    /// The conic recruitment program could not be set up or solved.
    #[error("muscle recruitment: {0}")]
    Recruitment(#[from] stride_msk::recruit::RecruitError),
}
