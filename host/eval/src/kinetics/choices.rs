//! The evaluation's own choices beyond the host pipeline's options: where the optical
//! reference's kinematics come from, and which coordinates the ceiling run takes from it.

/// Where the optical reference's kinematics come from (`--reference-ik`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ReferenceIk {
    /// The trial's IK on the model it was solved for; on another model that carries at least
    /// [`STRIDE_IK_MIN_MARKERS`] of the trial's markers, stride's marker IK on that model (so
    /// the reference stands on that model's feet); on one that does not, `Placed`; the trial's
    /// IK by coordinate name where neither can be done but the trial has an IK; without one
    /// (a C3D walk), `Segments`.
    #[default]
    Auto,
    /// The trial's IK `.mot`, on any model (coordinates taken by name).
    Trial,
    /// stride's marker IK ([`stride_msk::ik`]) of the trial's markers on the model's own
    /// markers, with the trial's `[ik]` weights and held coordinates.
    Stride,
    /// stride's marker IK with the trial's markers placed on the model's bodies first
    /// ([`stride_msk::ik::place_markers`], from the trial's IK pose taken by coordinate name):
    /// for a model without the trial's markers, such as the built-in one.
    Placed,
    /// stride's marker IK with the trial's markers placed on the model's bodies from the pose
    /// the segments rebuilt from the markers give ([`super::segment_pose`]): for a trial with
    /// no IK of its own.
    Segments,
}

/// The fewest shared markers for which `Auto` solves its own IK: three per segment of a
/// pelvis, two thighs and two shanks, the feet and trunk aside.
pub const STRIDE_IK_MIN_MARKERS: usize = 12;

/// The evaluation's own choices beyond the host pipeline's options.
#[derive(Clone, Debug, Default)]
pub struct EvalChoices {
    /// Model coordinates of the ceiling run taken from the optical IK (a diagnostic: which
    /// coordinates' errors hold the joint reactions back). A name the model lacks is an error.
    pub ceiling_optical: Vec<String>,
    pub reference_ik: ReferenceIk,
}
