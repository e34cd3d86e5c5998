//! `stride report`: the HTML report of an analysis folder.

use super::paths::Files;
use super::CliError;
use std::path::PathBuf;

/// Write the HTML report of an analysis folder.
///
/// One self-contained page (inline SVG, no network) of a `stride analyze` output folder: joint
/// angles over the gait cycle, GRF&M per foot over stance (mean ± SD; the
/// reference when analysed with --reference), joint moments, muscle forces, joint reaction and
/// predicted GRF&M files when present, the metrics table, sensor health and data loss over the
/// session. Files that are absent are listed in the report.
///
/// Examples:
///   stride analyze walk.rec --out results/ && stride report results/
///   stride report results/ -o walk_report.html --json
///
/// Exit codes: 0 written; 1 the folder or the output could not be read or written; 2 bad
/// usage; 3 the folder holds no stride analysis output.
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// The analysis folder (stride analyze --out).
    pub dir: PathBuf,
    /// The HTML file to write (default: <dir>/report.html).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Print a JSON summary.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> Result<(), CliError> {
    if !a.dir.is_dir() {
        return Err(CliError::Failed(format!(
            "{}: no such folder",
            a.dir.display()
        )));
    }
    let out = a
        .output
        .clone()
        .unwrap_or_else(|| a.dir.join("report.html"));
    // Every file of the folder but the reports is something the report may read.
    let mut files = Files::new();
    for e in std::fs::read_dir(&a.dir).into_iter().flatten().flatten() {
        let p = e.path();
        if p.is_file() && p.extension().is_none_or(|x| x != "html") {
            files = files.input("the analysis folder's", p);
        }
    }
    files.output("-o", &out).check()?;
    let r = stride_host::report::build(&a.dir);
    if r.missing.len() == stride_host::report::KNOWN.len() + 2 {
        return Err(CliError::InvalidData(format!(
            "{}: no stride analysis output in it (run `stride analyze <recording> --out {}` first)",
            a.dir.display(),
            a.dir.display()
        )));
    }
    for u in &r.unreadable {
        eprintln!("stride: warning: could not read {u}");
    }
    stride_lab::atomic::write_bytes(&out, &r.html)
        .map_err(|e| CliError::Failed(format!("writing {}: {e}", out.display())))?;
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "report": out.display().to_string(),
                "plots": r.plots,
                "missing": r.missing,
                "unreadable": r.unreadable,
            })
        );
    } else {
        println!("{}", out.display());
    }
    Ok(())
}
