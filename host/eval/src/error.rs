//! What can go wrong in an evaluation: the input that could not be read or used, with the error
//! that said so kept as the source.

use std::path::PathBuf;
use stride_lab::formats::broad::BroadError;

/// What went wrong in `stride eval orientation`, `grf`, `kinetics` or `corpus`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum EvalError {
    /// The trial description (`trial.toml`), or the segment motion its markers give.
    #[error(transparent)]
    Trial(#[from] stride_lab::TrialError),
    /// The trial's marker file (`.trc` or `.c3d`).
    #[error(transparent)]
    Markers(#[from] stride_lab::formats::markers::MarkerFileError),
    /// A storage file (`.mot`, `.sto`): the force plates or the optical IK.
    #[error(transparent)]
    Storage(#[from] stride_lab::FormatError),
    /// OpenSim input: the model, the external loads, the reference's coordinates on the model.
    #[error(transparent)]
    Osim(#[from] stride_msk::OsimError),
    /// The host pipeline's kinetics (IMU-driven or the reference run).
    #[error(transparent)]
    Kinetics(#[from] stride_host::kinetics::KineticsError),
    /// A BROAD trial or its folder.
    #[error(transparent)]
    Broad(#[from] BroadError),
    /// An IMU export.
    #[error(transparent)]
    ImuFile(#[from] stride_lab::formats::imu::ImuFileError),
    /// A folder or file of `eval imu` (an OpenSense folder, a stride reference) that does not
    /// hold what the evaluation needs.
    #[error("{}: {message}", folder.display())]
    ImuReference {
        /// The folder.
        folder: PathBuf,
        /// What is missing or wrong.
        message: String,
    },
    /// The model cannot be mapped onto stride's segments (stride-host says why).
    #[error(transparent)]
    Mapping(#[from] stride_host::kinetics::mapping::MappingError),
    /// The model has no feet to place the contacts on (stride-host says why).
    #[error(transparent)]
    FootGeometry(#[from] stride_host::kinetics::contact::FootGeometryError),
    /// The force file lacks a column the trial's `[feet]` names.
    /// A force file without `[feet]` in a trial whose loads need them.
    #[error("{}: the trial names no [feet] columns for this force file", path.display())]
    NoFeet { path: PathBuf },
    /// A trial with no force data (neither a C3D nor `forces`).
    #[error("{}: the trial has no force data ([files] c3d or forces)", trial.display())]
    NoForces { trial: PathBuf },
    #[error(transparent)]
    C3d(#[from] stride_lab::formats::c3d::C3dError),
    /// The marker file's labels give no segment stride needs.
    #[error("{}: {}: {source}", trial.display(), markers.display())]
    MarkerSet {
        trial: PathBuf,
        markers: PathBuf,
        #[source]
        source: stride_lab::marker_set::RecogniseError,
    },
    /// The lab's axes cannot be found (or contradict each other).
    #[error("{}: {}: {source}", trial.display(), markers.display())]
    LabFrame {
        trial: PathBuf,
        markers: PathBuf,
        #[source]
        source: stride_lab::lab_frame::LabFrameError,
    },
    /// The markers give no segment motion.
    #[error("{}: {}: {source}", trial.display(), markers.display())]
    Motion {
        trial: PathBuf,
        markers: PathBuf,
        #[source]
        source: stride_sim::mocap::MocapError,
    },
    #[error("{}: no column {column:?} (named in the trial's [feet])", path.display())]
    ForceColumn {
        /// The force file.
        path: PathBuf,
        /// The column missing.
        column: String,
    },
    /// The optical IK lacks a joint angle's column.
    #[error("{}: no column {column}", path.display())]
    IkColumn {
        /// The IK file.
        path: PathBuf,
        /// The column missing.
        column: String,
    },
    /// The plates show no stance starting and ending inside the recording.
    #[error("{}: no complete stance (vertical force rising above and falling below {threshold_n} N) in the force file", path.display())]
    NoStance {
        /// The force file.
        path: PathBuf,
        /// The vertical force over which a foot counts as loaded, N.
        threshold_n: f64,
    },
    /// The plates' stances all lie outside the time the markers cover, or are left out.
    #[error("{}: none of the plates' {found} stance(s) is a clean one inside the {start:.2}–{end:.2} s the markers cover{left_out}: check that the markers' and the force file's times overlap", path.display())]
    NoCleanStance {
        /// The force file.
        path: PathBuf,
        /// Stances the plates show.
        found: usize,
        /// The recording time the marker motion covers, s.
        start: f64,
        end: f64,
        /// `" (n left out: …)"` where stances were left out, else empty.
        left_out: String,
    },
    /// The model has no body for a foot's plate loads.
    #[error("model {model}: no body is mapped to the {side} foot, so the plates' loads have nowhere to act")]
    NoFootBody {
        /// The model's name.
        model: String,
        /// "right" or "left".
        side: &'static str,
    },
    /// The plates' loads could not be splined for the reference run.
    #[error("{}: the plates' {what}: {source}", trial.display())]
    PlateLoads {
        /// The trial description.
        trial: PathBuf,
        /// Which foot's force, centre of pressure or free moment.
        what: String,
        /// What the spline said.
        source: stride_msk::function::SplineError,
    },
    /// The trial names no IK and the model carries too few of its markers for stride's own.
    #[error("{}: the optical reference needs [files] ik = \"….mot\", or a model carrying at least {min} of the trial's markers for stride's own IK ({model} carries {shared})", trial.display())]
    NoReferenceIk {
        /// The trial description.
        trial: PathBuf,
        /// The model's name as the report gives it.
        model: String,
        /// The fewest shared markers stride's IK is solved on.
        min: usize,
        /// The trial's markers the model carries.
        shared: usize,
    },
    /// A coordinate asked for the ceiling run (`--ceiling-optical`) the model lacks.
    #[error("--ceiling-optical {coordinate}: model {model} has no such coordinate")]
    UnknownCoordinate {
        /// The name asked for.
        coordinate: String,
        /// The model's name as the report gives it.
        model: String,
    },
    /// The trial's IK covers none of the marker frames, so its markers cannot be placed.
    #[error("{}: covers none of the times of {}, so the trial's markers cannot be placed on {model}", ik.display(), markers.display())]
    IkOutsideMarkers {
        /// The trial's IK file.
        ik: PathBuf,
        /// The trial's marker file.
        markers: PathBuf,
        /// The model's name as the report gives it.
        model: String,
    },
    /// stride's marker IK of the trial's markers failed.
    #[error("{}: stride's marker IK on {model}: {source}", markers.display())]
    MarkerIk {
        /// The trial's marker file.
        markers: PathBuf,
        /// The model's name as the report gives it.
        model: String,
        /// What the IK said.
        source: stride_msk::ik::MarkerIkError,
    },
    /// A folder the evaluation reads: a corpus's trials (`eval corpus`).
    #[error("cannot read the folder {}: {source}", path.display())]
    Folder {
        /// The folder.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
    /// A corpus folder holds no trial description.
    #[error("{}: no trial files (*.toml){}", path.display(), if *recursive { " in it or its subfolders" } else { " (--recursive looks in its subfolders)" })]
    NoTrials {
        /// The folder.
        path: PathBuf,
        /// Whether its subfolders were searched too.
        recursive: bool,
    },
    /// A file or folder the evaluation writes.
    #[error("cannot write {}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// What the system said.
        source: std::io::Error,
    },
}
