//! `stride record`: a lossless recording of a hub session.

use super::live::{session, summary, CommandArgs, SourceArgs};
use super::CliError;
use std::path::PathBuf;
use stride_host::recording::Writer;

/// Record a hub session to a file, losslessly.
///
/// The file holds every byte as received (damaged frames included), the
/// commands sent, an index and the device info, in CRC-checked records. A cut cable, a full disk
/// or a kill leaves a readable file (at most the record being written is lost); the file can be
/// read while it grows. Shows the same status line as `stride live`.
///
/// Examples:
///   stride record --port /dev/ttyACM0 --height 1.80 --mass 75 --calibrate 1 walk.rec
///   stride record --tcp 127.0.0.1:4000 --seconds 60 --json walk.rec
///   stride record --tcp 127.0.0.1:4000 --no-start --append walk.rec
///
/// Exit codes: 0 recorded (ended by Ctrl-C, --seconds, q, or the hub closing the stream); 1 the
/// connection or the file failed (the file exists already: use --append); 2 bad usage; 3 the
/// peer sent nothing decodable.
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    #[command(flatten)]
    pub source: SourceArgs,
    #[command(flatten)]
    pub commands: CommandArgs,
    /// Add to an existing recording (a cut at its end is trimmed first).
    #[arg(long)]
    pub append: bool,
    /// Status as one JSON object per second on stdout, and a JSON summary at the end.
    #[arg(long)]
    pub json: bool,
    /// The recording to write.
    pub file: PathBuf,
}

pub fn run(a: Args) -> Result<(), CliError> {
    let source = a.source.source();
    let mut w = if a.append {
        Writer::append(&a.file)
    } else {
        Writer::create(&a.file)
    }
    .map_err(|e| CliError::Failed(e.to_string()))?;
    let result = session(&source, &a.commands, &mut w, a.json, "recorded");
    // Whatever happened, close the file properly: everything received stays.
    let end_us = result
        .as_ref()
        .map(|s| (s.seconds * 1e6) as u64)
        .unwrap_or(0);
    let frames = w.frames();
    let file = w
        .finish(end_us)
        .map_err(|e| CliError::Failed(format!("{}: {e}", a.file.display())))?;
    let _ = file.sync_all();
    if result.is_err() && !a.append && frames == 0 {
        // Nothing was recorded (the connection failed): leave no empty file behind.
        let _ = std::fs::remove_file(&a.file);
    }
    let mut s = result?;
    summary(&mut s, &source, a.json, Some(&a.file))
}
