//! Why a recording could not be opened, created or appended to ([`RecordingError`]).

use super::format::{FORMAT_VERSION, HEADER_LEN};
use std::path::PathBuf;
use stride_core::protocol::PROTOCOL_VERSION;

/// Why a recording could not be opened.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum RecordingError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a stride recording (no 'STRIDREC' header at byte 0)")]
    NotARecording { path: PathBuf },
    #[error("{path}: the header (bytes 0–{}) is damaged: its CRC does not match", HEADER_LEN - 1)]
    DamagedHeader { path: PathBuf },
    #[error(
        "{path}: recording format v{found} is newer than this stride reads (up to v{supported}); \
         a stride that reads recording format v{found} is needed"
    )]
    NewerFormat {
        path: PathBuf,
        found: u16,
        supported: u16,
    },
    #[error(
        "{path}: recorded with wire protocol v{found}, this stride speaks v{supported}; \
         a stride that speaks protocol v{found} is needed"
    )]
    NewerProtocol {
        path: PathBuf,
        found: u8,
        supported: u8,
    },
    #[error(
        "{path}: recorded with protocol v{protocol} but schema key {found:#06x} (this stride's is \
         {expected:#06x}): a stride built from the same protocol schema is needed"
    )]
    OtherSchema {
        path: PathBuf,
        protocol: u8,
        found: u16,
        expected: u16,
    },
    #[error(
        "{path}: cannot append: it was written as format v{format} protocol v{protocol}; this \
         stride writes v{} / v{}",
        FORMAT_VERSION,
        PROTOCOL_VERSION
    )]
    CannotAppend {
        path: PathBuf,
        format: u16,
        protocol: u8,
    },
    #[error(
        "{path}: cannot append: from byte {offset} on, {bytes} bytes could not be searched for \
         records (too densely damaged); appending would cut them off"
    )]
    CannotAppendUnsearched {
        path: PathBuf,
        offset: u64,
        bytes: u64,
    },
}
