//! `stride eval corpus`: `eval grf` and `eval kinetics` on every trial of a folder, in one
//! table with the median and worst figures; a failing trial is reported and counted, and the
//! command's exit code says so once every trial has run.

use super::kinetics::KineticsPipeline;
use super::{cli_error, is_failure, strict_error, trial_inputs, write_curves, write_json, Outputs};
use crate::commands::paths::Files;
use crate::commands::CliError;
use std::path::{Path, PathBuf};
use stride_eval::corpus::{self, Corpus, CorpusOptions, Eval, TrialOutcome};

/// `eval grf` and `eval kinetics` (with their defaults, or the options given) on every trial
/// file (*.toml) of a folder, in name order: one table, a row per trial × evaluation and a
/// column per component (ρ / RMSD), with each evaluation's median and worst (lowest ρ, highest
/// RMSD, naming the trial). A trial that fails is a row with its error and counted; the exit
/// code is then that of the failures (1 when one could not read or write a file, else 3), once
/// every trial has run. --strict also fails (3) on any check's warning.
///
/// Examples:
///   stride eval corpus trials --json corpus.json
///   stride eval corpus trials --evals grf --strict
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct CorpusArgs {
    /// The folder of trial descriptions (*.toml).
    pub folder: PathBuf,
    /// The evaluations to run on each trial, comma-separated, in this order.
    #[arg(long, value_enum, value_delimiter = ',', default_values_t = [EvalArg::Grf, EvalArg::Kinetics])]
    pub evals: Vec<EvalArg>,
    /// Take the trial files in the folder's subfolders too.
    #[arg(long)]
    pub recursive: bool,
    /// The JSON (each trial's evaluations in their own commands' JSON, the errors, the
    /// warnings, the median and worst), the curves (into <folder>/<trial>/<eval>/), the seed,
    /// --strict.
    #[command(flatten)]
    pub out: Outputs,
    /// `eval kinetics`' model and pipeline options, for every trial.
    #[command(flatten)]
    pub pipeline: KineticsPipeline,
}

/// `--evals`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum EvalArg {
    Grf,
    Kinetics,
}

/// Runs the corpus, saying each trial's outcome on stderr as it finishes; then the table, the
/// JSON and curves where asked, and the exit code of the failures and (with --strict) the
/// warnings.
pub(super) fn run(a: CorpusArgs) -> Result<(), CliError> {
    let (kinetics, choices) = a.pipeline.options()?;
    check_files(&a)?;
    let mut evals = Vec::new();
    for e in &a.evals {
        let e = match e {
            EvalArg::Grf => Eval::Grf,
            EvalArg::Kinetics => Eval::Kinetics,
        };
        if !evals.contains(&e) {
            evals.push(e);
        }
    }
    let opts = CorpusOptions {
        evals,
        seed: a.out.seed,
        recursive: a.recursive,
        model: a.pipeline.model.clone(),
        kinetics,
        choices,
    };
    let corpus = corpus::run(&a.folder, &opts, |i, n, t| {
        eprintln!(
            "eval corpus: [{}/{n}] {}: {}",
            i + 1,
            t.name,
            progress(&opts.evals, t)
        );
    })
    .map_err(cli_error)?;
    print!("{}", corpus::table(&corpus));
    if let Some(path) = &a.out.json {
        write_json(path, &corpus::to_json(&corpus))?;
    }
    if let Some(dir) = &a.out.write_curves {
        for t in &corpus.trials {
            for &eval in &corpus.evals {
                if let Some(f) = t.figures(eval) {
                    let folder = dir
                        .join(Path::new(&t.name).with_extension(""))
                        .join(eval.name());
                    write_curves(&f.report, &folder)?;
                }
            }
        }
    }
    exit(&corpus, a.out.strict)
}

/// Refuses outputs that are the corpus's trial files, the files they name, or `--model` (see
/// [`crate::commands::paths`]); a folder that cannot be listed is left to the run to report.
fn check_files(a: &CorpusArgs) -> Result<(), CliError> {
    let trials = corpus::trial_files(&a.folder, a.recursive).unwrap_or_default();
    let files = trials
        .iter()
        .fold(Files::new(), |f, t| trial_inputs(f, t))
        .input_opt("--model", a.pipeline.model_file());
    a.out.add_to_files(files, true).check()
}

/// A trial's outcome in a few words: each evaluation passed, failed, or warned.
fn progress(evals: &[Eval], t: &TrialOutcome) -> String {
    evals
        .iter()
        .map(|&e| {
            let what = match (t.figures(e), t.error(e)) {
                (Some(f), _) if !f.checks().warnings.is_empty() => "passed with warnings",
                (Some(_), _) => "passed",
                _ => "failed",
            };
            format!("{} {what}", e.name())
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// The corpus's result as the CLI's: the failed trials (named, with their evaluations) as a
/// failure when any could not read or write a file and as invalid data otherwise; else, with
/// `strict`, the warnings.
fn exit(corpus: &Corpus, strict: bool) -> Result<(), CliError> {
    let failed: Vec<String> = corpus
        .trials
        .iter()
        .filter(|t| !t.passed())
        .map(|t| {
            let evals: Vec<&str> = corpus
                .evals
                .iter()
                .filter(|&&e| t.error(e).is_some())
                .map(|e| e.name())
                .collect();
            format!("{} ({})", t.name, evals.join(", "))
        })
        .collect();
    if !failed.is_empty() {
        let message = format!(
            "eval corpus: {} of {} trials failed: {}",
            failed.len(),
            corpus.trials.len(),
            failed.join(", ")
        );
        return Err(if corpus.errors().any(|(_, _, e)| is_failure(e)) {
            CliError::Failed(message)
        } else {
            CliError::InvalidData(message)
        });
    }
    strict_error(
        strict,
        corpus.checks().flat_map(|(t, eval, c)| {
            c.warnings
                .iter()
                .map(move |w| format!("{} {}: {w}", t.name, eval.name()))
        }),
    )
}
