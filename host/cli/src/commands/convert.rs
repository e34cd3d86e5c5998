//! `stride convert`: a recording to the formats other tools read.

use super::paths::Files;
use super::CliError;
use std::path::PathBuf;
use stride_host::export::{self, ImuNames};
use stride_host::recording::Recording;
use stride_lab::atomic;

/// Convert a recording (or an import) for other tools.
///
/// Formats:
///   opensense-sto  OpenSim's IMU orientations file (OpenSense: IMU Placer / IMU IK): DataRate,
///                  DataType=Quaternion, one `<body>_imu` column of w,x,y,z per IMU. stride's
///                  world is OpenSim's ground (X forward, Y up, Z right): set OpenSense's
///                  sensor_to_opensim_rotations to 0 0 0.
///   mot            joint angles in degrees with gait2392's coordinate names (inDegrees=yes;
///                  pelvis translations in m)
///   grf-mot        the hub's per-foot GRF, centre of pressure and free moment, with OpenSim's
///                  external-loads column names (ground_force_v*, 1_ground_force_v*, …)
///   csv            every frame and segment: time, quaternion, angular velocity, acceleration
///
/// The OpenSim formats hold the frames after N-pose calibration; csv holds every frame.
///
/// Examples:
///   stride convert walk.rec --to opensense-sto -o walk_orientations.sto
///   stride convert walk.rec --to mot
///   stride convert walk.rec --to csv --json
///
/// Exit codes: 0 written; 1 a file could not be read or written; 2 bad usage; 3 the recording
/// is not valid (another version, damaged header, no frames).
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// The recording.
    pub recording: PathBuf,
    /// Output format.
    #[arg(long, value_parser = ["opensense-sto", "mot", "grf-mot", "csv"])]
    pub to: String,
    /// Output file (default: the recording's name with .sto, .mot, _grf.mot or .csv).
    #[arg(short, long)]
    pub output: Option<PathBuf>,
    /// IMU column names in opensense-sto: `opensim` (<body>_imu) or `stride` (<segment>_imu).
    #[arg(long, default_value = "opensim", value_parser = ["opensim", "stride"])]
    pub imu_names: String,
    /// Print a JSON summary.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: Args) -> Result<(), CliError> {
    let output = a.output.clone().unwrap_or_else(|| default_output(&a));
    Files::new()
        .input("the recording", &a.recording)
        .output(
            if a.output.is_some() {
                "-o"
            } else {
                "the default output"
            },
            &output,
        )
        .check()?;
    let rec = Recording::open(&a.recording).map_err(|e| match e {
        stride_host::recording::RecordingError::Io { .. } => CliError::Failed(e.to_string()),
        _ => CliError::InvalidData(e.to_string()),
    })?;
    for w in integrity_warnings(&rec) {
        eprintln!("stride: warning: {w}");
    }
    let frames = &rec.decoded.frames;
    if frames.is_empty() {
        return Err(CliError::InvalidData(format!(
            "{}: no segment frames in the recording ({})",
            a.recording.display(),
            rec.describe_integrity()
        )));
    }
    let cal = export::calibrated(frames);
    if a.to != "csv" && cal.is_empty() {
        return Err(CliError::InvalidData(format!(
            "{}: none of its {} frames is calibrated (no N-pose calibration was done): \
             orientations are sensor-to-earth; use --to csv",
            a.recording.display(),
            frames.len()
        )));
    }
    let rate = frame_rate(&rec);
    let werr = |e: std::io::Error| CliError::Failed(format!("writing {}: {e}", output.display()));
    let rows = match a.to.as_str() {
        "opensense-sto" => {
            let names = if a.imu_names == "stride" {
                ImuNames::Stride
            } else {
                ImuNames::OpenSim
            };
            atomic::write(&output, |w| {
                export::write_opensense_sto(w, &cal, rate, names)
            })
            .map_err(werr)?;
            cal.len()
        }
        "mot" => {
            export::joint_angles(&cal).write(&output).map_err(werr)?;
            cal.len()
        }
        "grf-mot" => {
            export::hub_grf(&cal).write(&output).map_err(werr)?;
            cal.len()
        }
        _ => {
            atomic::write(&output, |w| stride_host::segments_csv::write(w, frames))
                .map_err(werr)?;
            frames.len()
        }
    };
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "recording": a.recording.display().to_string(),
                "output": output.display().to_string(),
                "format": a.to,
                "frames": rows,
                "frames_in_recording": frames.len(),
                "rate_hz": rate,
                "lost": rec.stats.lost,
                "corrupt": rec.stats.corrupt,
            })
        );
    } else {
        println!(
            "wrote {} ({} frames at {rate:.1} Hz{})",
            output.display(),
            rows,
            if rows < frames.len() {
                format!("; {} uncalibrated frames left out", frames.len() - rows)
            } else {
                String::new()
            }
        );
    }
    Ok(())
}

/// The output when `-o` is not given: the recording's name with the format's ending.
fn default_output(a: &Args) -> PathBuf {
    let s = a.recording.with_extension("").display().to_string();
    PathBuf::from(match a.to.as_str() {
        "opensense-sto" => format!("{s}_orientations.sto"),
        "mot" => format!("{s}_angles.mot"),
        "grf-mot" => format!("{s}_grf.mot"),
        _ => format!("{s}.csv"),
    })
}

/// What a reader should know about a recording's completeness.
pub fn integrity_warnings(rec: &Recording) -> Vec<String> {
    let mut w = Vec::new();
    let p = rec.path.display();
    if rec.truncated_tail.is_some()
        || !rec.damaged.is_empty()
        || rec.unsearched.is_some()
        || rec.stats.out_of_order > 0
        || !rec.decoded.time_breaks.is_empty()
    {
        w.push(format!("{p}: {}", rec.describe_integrity()));
    }
    if rec.stats.lost > 0 || rec.stats.corrupt > 0 {
        w.push(format!(
            "{p}: {}",
            stride_host::stream::describe_losses(&rec.stats, rec.pending)
        ));
    }
    w
}

/// The frame rate: the device's, else from the frames' times.
pub fn frame_rate(rec: &Recording) -> f64 {
    if let Some(d) = &rec.decoded.device {
        if d.frame_rate_hz > 0 {
            return d.frame_rate_hz as f64;
        }
    }
    let f = &rec.decoded.frames;
    if f.len() >= 2 {
        let span = (f[f.len() - 1].t.micros - f[0].t.micros) as f64 * 1e-6;
        if span > 0.0 {
            return (f.len() - 1) as f64 / span;
        }
    }
    240.0
}
