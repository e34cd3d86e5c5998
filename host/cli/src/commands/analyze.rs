//! `stride analyze`: musculoskeletal analysis of a trial with an OpenSim model — inverse dynamics
//! and muscle recruitment, writing OpenSim-compatible results.

use super::paths::Files;
use super::{values, CliError};
use std::io::Write;
use std::path::{Path, PathBuf};
use stride_lab::atomic;
use stride_lab::formats::storage::Table;
use stride_msk::analyze::{
    analyze, coordinates_motion, read_coordinate_actuators, AnalyzeOptions, Results,
};
use stride_msk::external::ExternalLoads;
use stride_msk::model::MotionType;
use stride_msk::recruit::ConeForm;
use stride_msk::Model;

/// Analyse a trial with an OpenSim model, or a stride recording.
///
/// Inverse dynamics and muscle recruitment of a trial with an OpenSim model.
///
/// Reproduces OpenSim's Inverse Dynamics tool (coordinates low-passed as OpenSim does) and Static
/// Optimization (min Σ (f/F0)^p with residual/reserve actuators in the objective).
///
/// Or analyse a stride recording: joint angles (joint_angles.mot, gait2392 names), the hub's
/// GRF&M per foot (hub_grf.mot), gait events and parameters, session health, and agreement with
/// a reference GRF (--reference, an OpenSim .mot with ground_force_v* / 1_ground_force_v*
/// columns, compared over each of its full stances); `stride report <out>` shows them.
///
/// Examples:
///   stride analyze --model subject01.osim --coordinates walk1_ik.mot \
///     --external-loads walk1_grf.xml --lowpass-hz 6 --start 0.5 --end 2.0 \
///     --constant-strength --residuals residuals.xml --out results/
///   stride analyze walk.rec --reference walk_grf.mot --out results/ --json
///
/// Exit codes: 0 analysed; 1 a file could not be read or written, or bad options; 2 bad usage;
/// 3 the input is not valid (model, table or recording; the message names file and line),
/// or recruitment failed at some frames.
#[derive(clap::Args, Debug, Clone)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// A stride recording to analyse.
    pub recording: Option<PathBuf>,
    /// The OpenSim model (.osim, OpenSim 4.x).
    #[arg(long, required_unless_present = "recording")]
    pub model: Option<PathBuf>,
    /// Reference ground reaction forces (OpenSim .mot, e.g. force plates) for a recording.
    #[arg(long, requires = "recording")]
    pub reference: Option<PathBuf>,
    /// Print a JSON summary (recordings).
    #[arg(long)]
    pub json: bool,
    /// Generalised coordinates (.mot/.sto; degrees or radians per its inDegrees header).
    #[arg(long, required_unless_present = "recording")]
    pub coordinates: Option<PathBuf>,
    /// ExternalLoads .xml (its data file is relative to it).
    #[arg(long)]
    pub external_loads: Option<PathBuf>,
    /// Low-pass cut-off for the coordinates, Hz (OpenSim's lowpass_cutoff_frequency_for_coordinates).
    #[arg(long, value_parser = values::cutoff_hz)]
    pub lowpass_hz: Option<f64>,
    /// First time to analyse (s).
    #[arg(long, value_parser = values::time_s)]
    pub start: Option<f64>,
    /// Last time to analyse (s).
    #[arg(long, value_parser = values::time_s)]
    pub end: Option<f64>,
    /// Exponent p of the criterion Σ (f/F0)^p: 2 or 3.
    #[arg(long, default_value_t = 3, value_parser = values::exponent)]
    pub exponent: u32,
    /// Minimum muscle activation (default: each muscle's min_control).
    #[arg(long, value_parser = values::activation)]
    pub min_activation: Option<f64>,
    /// Muscle force = activation × max isometric force (OpenSim's use_muscle_physiology=false).
    #[arg(long)]
    pub constant_strength: bool,
    /// Residual/reserve CoordinateActuators (an OpenSim ForceSet .xml).
    #[arg(long)]
    pub residuals: Option<PathBuf>,
    /// Cones for the p = 3 criterion: `power` (t ≥ a³ as a power cone) or `soc` (two rotated
    /// second-order cones; the same optimum, faster).
    #[arg(long, default_value = "power", value_parser = ["power", "soc"])]
    pub cone: String,
    /// Worker threads (frames are split between them).
    #[arg(long, default_value_t = 1, value_parser = values::threads)]
    pub threads: usize,
    /// Output folder. A folder an earlier analysis wrote (its manifest.json says so) is cleared
    /// of that analysis's files first; one holding files of stride's output names without a
    /// manifest is refused.
    #[arg(long)]
    pub out: PathBuf,
    /// Replace files of stride's output names in an --out folder that has no manifest.json.
    #[arg(long)]
    pub force: bool,
}

/// Everything read and computed for one analysis.
pub struct Analysis {
    pub model: Model,
    pub results: Results,
    pub warnings: Vec<String>,
}

fn invalid(e: impl std::error::Error + 'static) -> CliError {
    CliError::from_error(&e)
}

/// Reads the inputs and runs the analysis (no output written).
pub fn run_analysis(a: &Args, threads: usize) -> Result<Analysis, CliError> {
    if let Some(r) = &a.recording {
        return Err(CliError::Failed(format!(
            "{}: a recording is analysed by `stride analyze <recording> --out <dir>`; this needs --coordinates",
            r.display()
        )));
    }
    let model_path = a
        .model
        .as_ref()
        .ok_or_else(|| CliError::Failed("--model is required".into()))?;
    let coords = a
        .coordinates
        .as_ref()
        .ok_or_else(|| CliError::Failed("--coordinates is required".into()))?;
    for p in [
        Some(model_path),
        Some(coords),
        a.external_loads.as_ref(),
        a.residuals.as_ref(),
    ]
    .into_iter()
    .flatten()
    {
        if !p.is_file() {
            return Err(CliError::Failed(format!("{}: no such file", p.display())));
        }
    }
    if let (Some(s), Some(e)) = (a.start, a.end) {
        if s > e {
            return Err(CliError::Failed(format!("--start {s} is after --end {e}")));
        }
    }
    let model = Model::from_file(model_path).map_err(invalid)?;
    let mut warnings = model.warnings.clone();
    let table = Table::read(coords).map_err(invalid)?;
    let motion = coordinates_motion(
        &model,
        &table,
        coords,
        a.lowpass_hz,
        a.start,
        a.end,
        &mut warnings,
    )
    .map_err(invalid)?;
    let loads = match &a.external_loads {
        Some(p) => Some(ExternalLoads::from_file(p, &model).map_err(invalid)?),
        None => None,
    };
    let residuals = match &a.residuals {
        Some(p) => read_coordinate_actuators(p, &model).map_err(invalid)?,
        None => Vec::new(),
    };
    let opts = AnalyzeOptions {
        exponent: a.exponent,
        min_activation: a.min_activation,
        constant_strength: a.constant_strength,
        threads: threads.max(1),
        recruit: !model.muscles.is_empty() || !model.actuators.is_empty() || !residuals.is_empty(),
        cone: if a.cone == "soc" {
            ConeForm::Soc
        } else {
            ConeForm::Power
        },
    };
    let results = analyze(
        &model,
        &motion,
        loads.as_ref(),
        &residuals,
        &opts,
        &mut warnings,
    )
    .map_err(|e| CliError::Failed(e.to_string()))?;
    Ok(Analysis {
        model,
        results,
        warnings,
    })
}

/// Analyses a recording into `a.out`, with a progress bar.
pub fn run_recording(a: &Args, path: &Path) -> Result<(), CliError> {
    use stride_host::recording::{Recording, RecordingError};
    // What it reads, once: checked against what it writes, and listed in the manifest.
    let inputs = [
        ("the recording", Some(path)),
        ("--model", a.model.as_deref()),
        ("--reference", a.reference.as_deref()),
    ];
    check_out(&a.out, &inputs)?;
    for p in [a.model.as_ref(), a.reference.as_ref()]
        .into_iter()
        .flatten()
    {
        if !p.is_file() {
            return Err(CliError::Failed(format!("{}: no such file", p.display())));
        }
    }
    let bar = indicatif::ProgressBar::new(1);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{msg:>14} [{bar:40}] {pos}/{len} {elapsed}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    bar.set_message("reading");
    let rec = Recording::open(path).map_err(|e| match e {
        RecordingError::Io { .. } => CliError::Failed(e.to_string()),
        _ => CliError::InvalidData(e.to_string()),
    })?;
    // A model asked for is read and mapped before anything is written.
    let model = match &a.model {
        Some(p) => Some(
            stride_host::session_analysis::load_model(p).map_err(|e| match e {
                stride_host::session_analysis::KineticsUnavailable::Model(
                    stride_msk::OsimError::Read { .. },
                ) => CliError::Failed(e.to_string()),
                _ => CliError::InvalidData(e.to_string()),
            })?,
        ),
        None => None,
    };
    for w in super::convert::integrity_warnings(&rec) {
        bar.suspend(|| eprintln!("stride: warning: {w}"));
    }
    prepare_out(&a.out, a.force)?;
    let mut progress = |done: u64, total: u64, stage: &str| {
        bar.set_length(total);
        bar.set_position(done);
        bar.set_message(stage.to_string());
    };
    let outs = stride_host::session_analysis::analyze(
        &rec,
        &a.out,
        a.reference.as_deref(),
        model.as_ref(),
        &mut progress,
    )
    // Every analysis error has always exited 3 (the recording's data), writes included.
    .map_err(|e| CliError::InvalidData(e.to_string()))?;
    manifest(&a.out, "analyze (a recording)", &inputs, &outs.written)?;
    bar.finish_and_clear();
    if a.json {
        let mut v = serde_json::to_value(&outs.metrics)
            .map_err(|e| CliError::Failed(format!("the summary as JSON: {e}")))?;
        v["written"] = outs
            .written
            .iter()
            .map(|p| p.display().to_string())
            .collect::<Vec<_>>()
            .into();
        println!("{v}");
    } else {
        println!(
            "stride analyze: {} frames ({} calibrated) from {}; wrote {} files to {}",
            rec.decoded.frames.len(),
            outs.metrics.calibrated_frames,
            path.display(),
            outs.written.len(),
            a.out.display()
        );
        for n in &outs.notes {
            println!("  note: {n}");
        }
    }
    Ok(())
}

/// Readies the --out folder: created, or cleared of the analysis its manifest lists; one with
/// files of stride's names and no manifest is bad usage without --force.
fn prepare_out(out: &Path, force: bool) -> Result<(), CliError> {
    use stride_host::analysis_folder::{prepare, FolderError};
    match prepare(out, force) {
        Ok(removed) => {
            if !removed.is_empty() {
                eprintln!(
                    "stride: {}: the last analysis's {} replaced",
                    out.display(),
                    removed.join(", ")
                );
            }
            Ok(())
        }
        Err(e @ (FolderError::NotOurs { .. } | FolderError::NotAFolder { .. })) => {
            Err(CliError::Usage(e.to_string()))
        }
        Err(e) => Err(CliError::Failed(e.to_string())),
    }
}

/// Refuses an --out folder whose outputs would overwrite one of `inputs`.
fn check_out(out: &Path, inputs: &[(&str, Option<&Path>)]) -> Result<(), CliError> {
    inputs
        .iter()
        .fold(Files::new(), |f, (what, p)| f.input_opt(*what, *p))
        .outputs_in("--out", out, stride_host::analysis_folder::OUTPUTS)
        .check()
}

/// Writes the folder's manifest.
fn manifest(
    out: &Path,
    command: &str,
    inputs: &[(&str, Option<&Path>)],
    written: &[PathBuf],
) -> Result<(), CliError> {
    let given: Vec<(&str, &Path)> = inputs
        .iter()
        .filter_map(|(w, p)| p.map(|p| (*w, p)))
        .collect();
    stride_host::analysis_folder::write_manifest(out, command, &given, written)
        .map_err(|e| CliError::Failed(format!("writing {}: {e}", out.display())))
}

pub fn run(a: Args) -> Result<(), CliError> {
    if let Some(r) = a.recording.clone() {
        if a.coordinates.is_none() {
            return run_recording(&a, &r);
        }
    }
    let inputs = [
        ("--model", a.model.as_deref()),
        ("--coordinates", a.coordinates.as_deref()),
        ("--external-loads", a.external_loads.as_deref()),
        ("--residuals", a.residuals.as_deref()),
    ];
    check_out(&a.out, &inputs)?;
    let an = run_analysis(&a, a.threads)?;
    for w in &an.warnings {
        eprintln!("stride: warning: {w}");
    }
    prepare_out(&a.out, a.force)?;
    let written = write_outputs(&an, &a.out)
        .map_err(|e| CliError::Failed(format!("writing {}: {e}", a.out.display())))?;
    manifest(&a.out, "analyze (a trial)", &inputs, &written)?;
    let r = &an.results;
    let n = r.times.len();
    for failure in &r.failures {
        eprintln!("stride: warning: {failure}");
    }
    println!(
        "stride analyze: {} frames, {} coordinates, {} muscles; per frame {:.3} ms kinematics, {:.3} ms inverse dynamics, {:.3} ms recruitment; total {:.3} s; wrote {}",
        n,
        an.model.coordinates.len(),
        an.model.muscles.len(),
        1e3 * r.stage.kinematics / n as f64,
        1e3 * r.stage.inverse_dynamics / n as f64,
        1e3 * r.stage.recruitment / n as f64,
        r.total_s,
        a.out.display()
    );
    if !r.failures.is_empty() {
        return Err(CliError::InvalidData(format!(
            "recruitment failed at {} of {n} frames (see warnings)",
            r.failures.len()
        )));
    }
    Ok(())
}

/// Writes inverse_dynamics.sto, muscle_forces.sto, activations.sto, moment_arms.csv, mt_length.csv
/// and timing.json; returns the files written.
pub fn write_outputs(an: &Analysis, out: &Path) -> std::io::Result<Vec<PathBuf>> {
    let mut written = Vec::new();
    let mut file = |name: &str| {
        let p = out.join(name);
        written.push(p.clone());
        p
    };
    let (m, r) = (&an.model, &an.results);
    let order = m.coordinates_in_tree_order();
    let labels = order
        .iter()
        .map(|&c| {
            let co = &m.coordinates[c];
            format!(
                "{}_{}",
                co.name,
                if co.motion == MotionType::Rotational {
                    "moment"
                } else {
                    "force"
                }
            )
        })
        .collect();
    Table {
        name: "Inverse Dynamics Generalized Forces".into(),
        in_degrees: false,
        labels,
        time: r.times.clone(),
        rows: r
            .tau
            .iter()
            .map(|t| order.iter().map(|&c| t[c]).collect())
            .collect(),
    }
    .write(file("inverse_dynamics.sto"))?;
    if r.activations.first().is_some_and(|a| !a.is_empty()) {
        Table {
            name: "Static Optimization".into(),
            in_degrees: false,
            labels: r.actuator_names.clone(),
            time: r.times.clone(),
            rows: r.activations.clone(),
        }
        .write(file("activations.sto"))?;
        Table {
            name: "ModelForces".into(),
            in_degrees: false,
            labels: r.actuator_names.clone(),
            time: r.times.clone(),
            rows: r
                .activations
                .iter()
                .map(|a| {
                    a.iter()
                        .zip(&r.actuator_strength)
                        .map(|(x, n)| x * n)
                        .collect()
                })
                .collect(),
        }
        .write(file("muscle_forces.sto"))?;
    }
    atomic::write(file("moment_arms.csv"), |w| {
        writeln!(w, "time,muscle,coordinate,moment_arm_m")?;
        for (t, g) in r.times.iter().zip(&r.geometry) {
            for (i, mu) in m.muscles.iter().enumerate() {
                for (k, &c) in mu.spanned.iter().enumerate() {
                    writeln!(
                        w,
                        "{t:.6},{},{},{:.9e}",
                        mu.name, m.coordinates[c].name, g.moment_arms[i][k]
                    )?;
                }
            }
        }
        Ok(())
    })?;
    atomic::write(file("mt_length.csv"), |w| {
        write!(w, "time")?;
        for mu in &m.muscles {
            write!(w, ",{}", mu.name)?;
        }
        writeln!(w)?;
        for (t, g) in r.times.iter().zip(&r.geometry) {
            write!(w, "{t:.6}")?;
            for l in &g.lengths {
                write!(w, ",{l:.9}")?;
            }
            writeln!(w)?;
        }
        Ok(())
    })?;
    let n = r.times.len().max(1) as f64;
    atomic::write_bytes(
        file("timing.json"),
        format!(
            "{{\"frames\": {}, \"per_frame_ms\": {{\"kinematics\": {:.6}, \"inverse_dynamics\": {:.6}, \"recruitment\": {:.6}}}, \"total_s\": {:.6}}}\n",
            r.times.len(),
            1e3 * r.stage.kinematics / n,
            1e3 * r.stage.inverse_dynamics / n,
            1e3 * r.stage.recruitment / n,
            r.total_s
        ),
    )?;
    Ok(written)
}
