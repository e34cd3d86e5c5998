//! `stride eval`: evaluations against reference data.

use super::CliError;
use crate::eval::broad::BroadError;
use crate::eval::orientation::{evaluate, table};
use std::path::PathBuf;

/// Evaluate stride against reference data.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

#[derive(clap::Subcommand, Debug)]
pub enum What {
    Orientation(OrientationArgs),
}

/// Orientation filters on BROAD: stride 9D/6D against VQF (vqf-rs, default parameters).
///
/// Example:
///   stride eval orientation --broad ../shared/data/broad --json broad.json
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct OrientationArgs {
    /// Folder with the BROAD trials (.mat) and trials.json.
    #[arg(long)]
    pub broad: PathBuf,
    /// Write the summary as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write each filter's estimate per trial as <trial>.<filter>.csv (w,x,y,z) into this folder.
    #[arg(long)]
    pub write_estimates: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<(), CliError> {
    match a.what {
        What::Orientation(o) => orientation(o),
    }
}

fn orientation(a: OrientationArgs) -> Result<(), CliError> {
    let report = evaluate(&a.broad, a.write_estimates.as_deref()).map_err(|e| match e {
        BroadError::Io { .. } => CliError::Failed(e.to_string()),
        BroadError::Invalid { .. } => CliError::InvalidData(e.to_string()),
    })?;
    print!("{}", table(&report));
    if let Some(path) = &a.json {
        let text = serde_json::to_string_pretty(&report.to_json())
            .map_err(|e| CliError::Failed(format!("encoding JSON: {e}")))?;
        std::fs::write(path, text + "\n")
            .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", path.display())))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
