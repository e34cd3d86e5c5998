//! `stride eval`: evaluations against reference data, one file per subcommand, and what they
//! share: the trial and outputs arguments, the JSON writer, the checks' report and `--strict`,
//! and how an evaluation's error becomes an exit code.
//!
//! - [`orientation`]: `eval orientation`, the orientation filter on BROAD.
//! - [`grf`]: `eval grf`, the hub's GRF&M against a trial's plates.
//! - [`kinetics`]: `eval kinetics`, IMU-driven kinetics against the optical reference (its
//!   pipeline options shared with `eval corpus`).
//! - [`corpus`]: `eval corpus`, `grf` and `kinetics` on every trial of a folder.
//! - [`imu`]: `eval imu`, real IMU recordings against their references (`--opensense`).

pub mod corpus;
pub mod grf;
pub mod imu;
mod imu_trial;
pub mod kinetics;
pub mod orientation;

use super::paths::Files;
use super::{values, CliError};
use std::path::{Path, PathBuf};
use stride_eval::checks::Checks;
use stride_eval::EvalError;
use stride_lab::formats::broad::BroadError;

/// Evaluate stride against reference data.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

#[derive(clap::Subcommand, Debug)]
pub enum What {
    Orientation(orientation::OrientationArgs),
    Grf(grf::GrfArgs),
    Kinetics(kinetics::KineticsArgs),
    Corpus(corpus::CorpusArgs),
    Imu(imu::ImuArgs),
}

/// What `eval grf` and `eval kinetics` share: the trial, and [`Outputs`].
#[derive(clap::Args, Debug)]
pub struct TrialRun {
    /// The trial description (trial.toml).
    #[arg(long)]
    pub trial: PathBuf,
    /// Where the outputs go, the seed, --strict.
    #[command(flatten)]
    pub out: Outputs,
}

/// What `eval grf`, `eval kinetics` and `eval corpus` share: where their outputs go, the
/// sensors' seed, and whether a check's warning fails the command.
#[derive(clap::Args, Debug)]
pub struct Outputs {
    /// Write the summary as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Write the measured and predicted curves as CSV into this folder.
    #[arg(long)]
    pub write_curves: Option<PathBuf>,
    /// Seed of the virtual sensors' noise and bias.
    #[arg(long, default_value_t = 1, value_parser = values::seed)]
    pub seed: u64,
    /// Fail (exit code 3) when a check warns: a prediction of nothing, a foot that never
    /// loads, a contact floor far from the stance feet, a body weight the plates contradict.
    /// The table and the files are written first.
    #[arg(long)]
    pub strict: bool,
}

impl TrialRun {
    /// Refuses outputs that are the trial's files or `model` (see [`crate::commands::paths`]).
    fn check_files(&self, model: Option<&Path>) -> Result<(), CliError> {
        let files = trial_inputs(Files::new(), &self.trial).input_opt("--model", model);
        self.out.add_to(files).check()
    }
}

/// `files` with the trial file `trial` and the files it names (markers or C3D, forces, IK,
/// model, external loads); a trial that cannot be read adds only itself (the evaluation says
/// what is wrong with it when it reads it).
fn trial_inputs(files: Files, trial: &Path) -> Files {
    let files = files.input("the trial", trial);
    let Ok(spec) = stride_lab::TrialSpec::load(trial) else {
        return files;
    };
    let named = [
        Some(spec.markers_path()),
        spec.forces_path(),
        spec.ik_path(),
        spec.model_path(),
        spec.external_loads_path(),
    ];
    named
        .into_iter()
        .flatten()
        .filter(|p| p.is_file())
        .fold(files, |f, p| {
            f.input(format!("{}'s file", trial.display()), p)
        })
}

impl Outputs {
    /// `files` with these outputs: `--json`, and the curves' `*.csv` in `--write-curves`
    /// (`recursive`: in subfolders of it, as `eval corpus` writes them).
    fn add_to_files(&self, files: Files, recursive: bool) -> Files {
        files
            .output_opt("--json", self.json.as_ref())
            .outputs_named_later(
                "--write-curves",
                self.write_curves.as_deref(),
                "csv",
                recursive,
            )
    }

    /// [`Outputs::add_to_files`] for one trial's curves.
    fn add_to(&self, files: Files) -> Files {
        self.add_to_files(files, false)
    }

    /// Writes the summary to `--json` and the curves to `--write-curves`, where given.
    fn write(
        &self,
        json: &serde_json::Value,
        report: &stride_eval::grf::GrfReport,
    ) -> Result<(), CliError> {
        if let Some(path) = &self.json {
            write_json(path, json)?;
        }
        if let Some(dir) = &self.write_curves {
            write_curves(report, dir)?;
        }
        Ok(())
    }

    /// With `--strict`, the checks' warnings as an error (invalid data) naming each.
    fn strict(&self, checks: &Checks) -> Result<(), CliError> {
        strict_error(self.strict, checks.warnings.iter().map(|w| w.to_string()))
    }
}

/// With `strict`, `warnings` (if any) as an error (invalid data) naming each.
fn strict_error(strict: bool, warnings: impl Iterator<Item = String>) -> Result<(), CliError> {
    let warnings: Vec<String> = warnings.collect();
    if !strict || warnings.is_empty() {
        return Ok(());
    }
    Err(CliError::InvalidData(format!(
        "--strict: {} check{} warned: {}",
        warnings.len(),
        if warnings.len() == 1 { "" } else { "s" },
        warnings.join("; ")
    )))
}

/// Prints the checks' warnings and what they could not check, to stderr.
/// What was detected or assumed about a trial, one line each.
fn print_notes(notes: &[String]) {
    for n in notes {
        println!("assumed: {n}");
    }
}

fn report_checks(checks: &Checks) {
    for w in &checks.warnings {
        eprintln!("warning: {w}");
    }
    for n in &checks.not_checked {
        eprintln!("note: {n}");
    }
}

/// Writes `report`'s curves into `dir` and says so.
fn write_curves(report: &stride_eval::grf::GrfReport, dir: &Path) -> Result<(), CliError> {
    let files = stride_eval::grf::write_curves(report, dir).map_err(|e| curves_error(e, dir))?;
    println!("wrote {} curve files to {}", files.len(), dir.display());
    Ok(())
}

/// Writes `value` as pretty JSON to `path` and says so.
fn write_json(path: &Path, value: &serde_json::Value) -> Result<(), CliError> {
    let text = serde_json::to_string_pretty(value)
        .map_err(|e| CliError::Failed(format!("encoding JSON: {e}")))?;
    stride_lab::atomic::write_bytes(path, text + "\n")
        .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", path.display())))?;
    println!("wrote {}", path.display());
    Ok(())
}

/// An evaluation's error as the CLI's: what it could not write (or, for BROAD or a corpus
/// folder, read at all) is a failure; input it could not read or use is invalid data.
fn cli_error(e: EvalError) -> CliError {
    if is_failure(&e) {
        CliError::Failed(e.to_string())
    } else {
        CliError::from_error(&e)
    }
}

/// Whether [`cli_error`] makes `e` a failure (exit code 1) rather than invalid data (3).
fn is_failure(e: &EvalError) -> bool {
    matches!(
        e,
        EvalError::Io { .. } | EvalError::Folder { .. } | EvalError::Broad(BroadError::Io { .. })
    )
}

/// [`cli_error`] for `--write-curves` into `dir`, the folder named.
fn curves_error(e: EvalError, dir: &Path) -> CliError {
    match e {
        EvalError::Io { source, .. } => CliError::Failed(format!(
            "cannot write curves to {}: {source}",
            dir.display()
        )),
        e => cli_error(e),
    }
}

pub fn run(a: Args) -> Result<(), CliError> {
    match a.what {
        What::Orientation(o) => orientation::run(o),
        What::Grf(g) => grf::run(g),
        What::Kinetics(k) => kinetics::run(k),
        What::Corpus(c) => corpus::run(c),
        What::Imu(i) => imu::run(i),
    }
}
