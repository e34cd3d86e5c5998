//! C3D motion-capture files, parsed with the `c3dio` crate (biomechanics-foundation), into SI
//! units in the file's own lab axes (no rotation to another frame: that is the caller's).
//!
//! - `file`: the file loaded once (c3dio's parse, truncation checked);
//! - `records`: the parameter records c3dio 0.8 reads but does not hand on (event times,
//!   TYPE-4 calibration matrices, wide channel numbers);
//! - `points`: marker trajectories in metres, gaps where the residual is negative;
//! - [`analog`]: analog channels in physical units, on the markers' clock;
//! - [`plates`]: force plates (TYPE 1–4): ground reaction, centre of pressure and free moment
//!   in the lab; [`offsets`]: their unloaded offsets;
//! - [`angles`]: the joint angles a lab's own model stored as points (POINT:ANGLES);
//! - [`events`]: the EVENT group (foot strikes, foot offs);
//! - [`subject`]: subject name, marker set, mass, height, software;
//! - [`error`]: what can be wrong, and where.

pub mod analog;
pub mod angles;
pub mod error;
pub mod events;
mod file;
pub mod offsets;
pub mod plates;
mod points;
mod records;
pub mod subject;

pub use analog::AnalogChannels;
pub use angles::ModelAngles;
pub use error::C3dError;
pub use events::GaitEvent;
pub use plates::{ForcePlate, PlateOptions, PlateType, COP_MIN_FORCE_N};
pub use subject::SubjectParameters;

use crate::formats::trc::Markers;
use std::path::{Path, PathBuf};

/// Everything stride reads from a C3D file.
#[derive(Debug, Clone)]
pub struct C3dRecording {
    pub markers: Markers,
    pub analog: AnalogChannels,
    pub plates: Vec<ForcePlate>,
    /// In time order.
    pub events: Vec<GaitEvent>,
    pub subject: SubjectParameters,
    /// The lab's own model's joint angles, where the file stores them.
    pub angles: ModelAngles,
    pub path: PathBuf,
}

/// Reads a C3D file: markers, analog channels, force plates (offsets removed as
/// [`PlateOptions::default`] says), events and subject parameters.
pub fn read_c3d(path: &Path) -> Result<C3dRecording, C3dError> {
    read_c3d_with(path, PlateOptions::default())
}

/// [`read_c3d`] with the plates read as `options` say.
pub fn read_c3d_with(path: &Path, options: PlateOptions) -> Result<C3dRecording, C3dError> {
    from_file(file::load(path)?, options)
}

/// [`read_c3d_with`] on a C3D file's bytes; `path` names it in errors.
pub fn parse_c3d(
    path: &Path,
    bytes: &[u8],
    options: PlateOptions,
) -> Result<C3dRecording, C3dError> {
    from_file(file::from_bytes(path, bytes)?, options)
}

fn from_file(file: file::C3dFile, options: PlateOptions) -> Result<C3dRecording, C3dError> {
    let path = file.path.as_path();
    let (c3d, records) = (&file.c3d, &file.records);
    let markers = points::markers(path, c3d)?;
    let analog = analog::channels(path, c3d)?;
    let length_m = points::length_scale(path, c3d)?;
    let plates = plates::plates(path, c3d, records, &analog, length_m, options)?;
    let events = events::events(path, c3d, records)?;
    let subject = subject::subject(c3d);
    let angles = angles::angles(c3d, records);
    Ok(C3dRecording {
        angles,
        markers,
        analog,
        plates,
        events,
        subject,
        path: path.to_path_buf(),
    })
}

/// Reads the marker trajectories of a C3D file (and nothing else, so a plate the file
/// describes badly does not stop its markers being read).
pub fn read_markers(path: &Path) -> Result<Markers, C3dError> {
    let file = file::load(path)?;
    points::markers(path, &file.c3d)
}
