//! `stride eval orientation`: the hub's orientation filter against VQF on BROAD.

use super::{cli_error, write_json};
use crate::commands::paths::Files;
use crate::commands::{values, CliError};
use std::path::PathBuf;
use stride_eval::orientation::{evaluate, table, SensorDelay};

/// Orientation filters on BROAD: stride 9D/6D against VQF (vqf-rs, default parameters), every
/// filter with the same latency correction and without it.
///
/// Example:
///   stride eval orientation --broad ../shared/data/broad --json broad.json
///   stride eval orientation --broad ../shared/data/broad --sensor-delay-ms 0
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
    /// The latency correction given to every filter alike, ms (each filter's estimate carried
    /// that far ahead along its bias-corrected rate; 0: none). Default: each trial's own, as
    /// its data show it. The table also gives every filter without it.
    #[arg(long, value_name = "MS", value_parser = values::latency_ms)]
    pub sensor_delay_ms: Option<f64>,
    /// Also cross-validate the filter's tuning: leave one group of trials out (by motion and
    /// disturbance type), choose among the defaults and each tuned parameter halved and doubled
    /// on the other groups, score on the group held out (about 30 s).
    #[arg(long)]
    pub cross_validate: bool,
}

/// Runs `eval orientation`: the table, and the JSON where asked.
pub(super) fn run(a: OrientationArgs) -> Result<(), CliError> {
    Files::new()
        .inputs_in("the BROAD folder's", &a.broad)
        .output_opt("--json", a.json.as_ref())
        .outputs_named_later(
            "--write-estimates",
            a.write_estimates.as_deref(),
            "csv",
            false,
        )
        .check()?;
    let delay = match a.sensor_delay_ms {
        Some(ms) => SensorDelay::Fixed(ms * 1e-3),
        None => SensorDelay::Measured,
    };
    let report = evaluate(&a.broad, a.write_estimates.as_deref(), delay).map_err(cli_error)?;
    print!("{}", table(&report));
    let mut json = report.to_json();
    if a.cross_validate {
        let cv = stride_eval::tuning::cross_validate(&a.broad).map_err(cli_error)?;
        print!("{}", cv.table());
        json["cross_validation"] = cv.to_json();
    }
    if let Some(path) = &a.json {
        write_json(path, &json)?;
    }
    Ok(())
}
