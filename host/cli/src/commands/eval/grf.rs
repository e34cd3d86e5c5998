//! `stride eval grf`: the hub's GRF&M from a trial's markers against its force plates.

use super::{cli_error, print_notes, report_checks, TrialRun};
use crate::commands::CliError;

/// Ground reaction forces and moments predicted on the hub from virtual IMUs of a marker trial,
/// against its force plates, and joint angles against its optical IK, in the seed's metrics.
///
/// Example:
///   stride eval grf --trial trials/gait2392_subject01_walk1.toml --json grf.json
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct GrfArgs {
    /// The trial, its outputs and the sensors' seed.
    #[command(flatten)]
    pub run: TrialRun,
}

/// Runs `eval grf`: the report, the checks' warnings, the table, the JSON and curves where
/// asked; with `--strict` a warning fails the command.
pub(super) fn run(a: GrfArgs) -> Result<(), CliError> {
    use stride_eval::grf;
    a.run.check_files(None)?;
    let report = grf::evaluate(&a.run.trial, a.run.out.seed).map_err(cli_error)?;
    print_notes(&report.notes);
    report_checks(&report.checks);
    print!("{}", grf::table(&report));
    a.run.out.write(&grf::to_json(&report), &report)?;
    a.run.out.strict(&report.checks)
}
