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
    Grf(GrfArgs),
}

/// Ground reaction forces and moments predicted on the hub from virtual IMUs of a marker trial,
/// against its force plates, and joint angles against its optical IK, in the seed's metrics.
///
/// Example:
///   stride eval grf --trial trials/gait2392_subject01_walk1.toml --json grf.json
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct GrfArgs {
    /// The trial description (trial.toml).
    #[arg(long)]
    pub trial: PathBuf,
    /// Write the summary as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the measured and predicted curves as CSV into this folder.
    #[arg(long)]
    pub write_curves: Option<PathBuf>,
    /// Seed of the virtual sensors' noise and bias.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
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
        What::Grf(g) => grf(g),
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

fn grf(a: GrfArgs) -> Result<(), CliError> {
    use crate::eval::grf;
    let report =
        grf::evaluate(&a.trial, a.seed).map_err(|e| CliError::InvalidData(e.to_string()))?;
    print!("{}", grf::table(&report));
    if let Some(path) = &a.json {
        let text = serde_json::to_string_pretty(&grf::to_json(&report))
            .map_err(|e| CliError::Failed(format!("encoding JSON: {e}")))?;
        std::fs::write(path, text + "\n")
            .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", path.display())))?;
        println!("wrote {}", path.display());
    }
    if let Some(dir) = &a.write_curves {
        let files = grf::write_curves(&report, dir).map_err(|e| {
            CliError::Failed(format!("cannot write curves to {}: {e}", dir.display()))
        })?;
        println!("wrote {} curve files to {}", files.len(), dir.display());
    }
    Ok(())
}
