//! `stride ik`: marker inverse kinematics of a `.trc` or `.c3d` on an OpenSim model.

use super::paths::Files;
use super::{values, CliError};
use std::path::{Path, PathBuf};
use stride_msk::ik::{solve, MarkerIkSettings};
use stride_msk::Model;

/// Marker inverse kinematics of a .trc or .c3d on an OpenSim model, written as a .mot.
///
/// What OpenSim's IK tool solves: per frame, the model coordinates that bring the model's
/// markers nearest the measured ones of the same name, weighted least squares, warm-started;
/// written as an OpenSim coordinates file (degrees). A frame that sees fewer than four of the
/// shared markers holds the pose before it, and is counted.
///
/// Marker weights and held coordinates come from a trial's [ik] tables (`--trial`) or
/// `--weight NAME=W` / `--fixed COORD=VALUE` (degrees, or m); unnamed markers weigh 1.
///
/// Examples:
///   stride ik --model subject.osim --markers walk.trc -o walk_ik.mot --marker-errors errors.sto
///   stride ik --model subject.osim --trial walk.toml --weight R.ASIS=10 --fixed subtalar_angle_r=5
///
/// Exit codes: 0 written; 1 a file could not be read or written; 2 bad usage; 3 the IK cannot
/// be solved on these data (too few shared markers, a first frame without enough of them).
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// The OpenSim model (.osim) with its markers.
    #[arg(long)]
    pub model: PathBuf,
    /// The marker file (.trc or .c3d); default: the trial's [files] markers.
    #[arg(long)]
    pub markers: Option<PathBuf>,
    /// A trial description (trial.toml) for its markers and its [ik] weights and held
    /// coordinates.
    #[arg(long)]
    pub trial: Option<PathBuf>,
    /// A marker's weight, NAME=W (repeatable; after the trial's).
    #[arg(long, value_parser = values::marker_weight)]
    pub weight: Vec<(String, f64)>,
    /// A coordinate held at a value, COORD=VALUE in degrees or m (repeatable; after the
    /// trial's).
    #[arg(long, value_parser = values::held_coordinate)]
    pub fixed: Vec<(String, f64)>,
    /// Output file (default: the marker file's name with _ik.mot).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// Also write each frame's marker errors (weighted RMS and largest, m; NaN where a frame
    /// held the pose before it) as a .sto, as OpenSim's IK tool reports them.
    #[arg(long)]
    pub marker_errors: Option<PathBuf>,
    /// Print a JSON summary.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> Result<(), CliError> {
    let spec = match &a.trial {
        Some(p) => Some(
            stride_lab::trial::TrialSpec::load(p)
                .map_err(|e| CliError::InvalidData(e.to_string()))?,
        ),
        None => None,
    };
    let markers_path = match (&a.markers, &spec) {
        (Some(p), _) => p.clone(),
        (None, Some(s)) => s.markers_path(),
        (None, None) => {
            return Err(CliError::Failed(
                "stride ik needs --markers FILE.trc (or .c3d) or --trial trial.toml".into(),
            ))
        }
    };
    let out = a
        .output
        .clone()
        .unwrap_or_else(|| default_output(&markers_path));
    Files::new()
        .input("--model", &a.model)
        .input("--markers", &markers_path)
        .input_opt("--trial", a.trial.as_ref())
        .output(
            if a.output.is_some() {
                "-o"
            } else {
                "the default output"
            },
            &out,
        )
        .output_opt("--marker-errors", a.marker_errors.as_ref())
        .check()?;
    let model = Model::from_file(&a.model).map_err(|e| CliError::Failed(e.to_string()))?;
    let markers = stride_lab::formats::markers::read_markers(&markers_path)
        .map_err(|e| CliError::InvalidData(e.to_string()))?;
    // The trial's [ik] tables, then the options over them.
    let mut weights = std::collections::BTreeMap::new();
    let mut fixed = std::collections::BTreeMap::new();
    if let Some(s) = &spec {
        weights.extend(s.ik.weights.clone());
        fixed.extend(s.ik.fixed.clone());
    }
    weights.extend(a.weight.iter().cloned());
    fixed.extend(a.fixed.iter().cloned());
    let (settings, unknown) = MarkerIkSettings::from_user(&model, &weights, &fixed);
    if let Some(n) = unknown.first() {
        return Err(CliError::Failed(format!(
            "held coordinate {n}: {} has no such coordinate",
            a.model.display()
        )));
    }
    let sol = solve(
        &model,
        &markers.names,
        &markers.time,
        &markers.frames,
        &settings,
    )
    .map_err(|e| CliError::InvalidData(format!("{}: {e}", markers_path.display())))?;
    sol.table
        .write(&out)
        .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", out.display())))?;
    if let Some(path) = &a.marker_errors {
        let errors = stride_lab::formats::storage::Table {
            name: "marker_errors".into(),
            in_degrees: false,
            labels: vec!["marker_error_RMS".into(), "marker_error_max".into()],
            time: sol.table.time.clone(),
            rows: sol
                .rms_m
                .iter()
                .zip(&sol.max_m)
                .map(|(r, (m, _))| vec![*r, *m])
                .collect(),
        };
        errors
            .write(path)
            .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", path.display())))?;
    }
    let (rms, worst, worst_name) = sol.summary();
    if a.json {
        let summary = serde_json::json!({
            "output": out.display().to_string(),
            "frames": sol.rms_m.len(),
            "held_frames": sol.held_frames.len(),
            "markers": sol.markers,
            "unmatched_markers": sol.unmatched,
            "marker_error_rms_m": rms,
            "marker_error_max_m": worst,
            "worst_marker": worst_name,
        });
        println!("{summary}");
    } else {
        println!(
            "stride ik: {} frames ({} held: too few markers), {} markers ({} unmatched), marker error RMS {:.1} mm, worst {:.1} mm ({worst_name}); wrote {}",
            sol.rms_m.len(),
            sol.held_frames.len(),
            sol.markers.len(),
            sol.unmatched.len(),
            rms * 1e3,
            worst * 1e3,
            out.display()
        );
    }
    Ok(())
}

/// The output when `-o` is not given: the marker file's name with `_ik.mot`.
fn default_output(markers: &Path) -> PathBuf {
    let stem = markers
        .file_stem()
        .map(|s| s.to_string_lossy().to_string())
        .unwrap_or_else(|| "markers".into());
    markers.with_file_name(format!("{stem}_ik.mot"))
}
