//! `stride eval imu --opensense <folder>`: stride's orientation fit against OpenSense's on an
//! OpenSense folder ([`stride_eval::imu::opensense`]).

use super::super::paths::Files;
use super::super::CliError;
use super::{cli_error, print_notes, write_json};
use std::path::PathBuf;
use stride_eval::imu::{evaluate_opensense, OpenSenseReport};

/// Real IMU recordings through stride against the references they come with.
///
/// --opensense FOLDER: an OpenSense folder (the Xsens exports, in FOLDER or FOLDER/IMUData, and
/// OpenSense's settings: the XsensDataReaderSettings, IMUPlacer and IMUInverseKinematicsTool
/// .xml files). stride fits the model the placer names to the IMUs' orientations as OpenSense
/// does (the same rotation into OpenSim's ground, heading correction and calibration on the
/// first frame, over the IK's time range) and compares its coordinates and each IMU's
/// orientation error with OpenSense's results in FOLDER/reference/IKResults, where present.
///
/// --gaitmap FOLDER --map MAP: foot-worn sensors (gaitmap's example data layout: imu_sample.csv
/// read through the sensor map MAP, whose sensors are left_foot and right_foot with their
/// left_axis, against stride_events_sample.csv, position_sample.csv and orientation_sample.csv
/// from motion capture): the hub's foot-worn gait analysis — strides found, gait events, stride
/// length, the foot's rotation per stride.
///
/// --trial TRIAL: a trial file whose [imus] section names the IMU recording (a C3D's IMU
/// channels — by default the trial's own C3D —, Xsens exports or a CSV with its map) and
/// optionally each sensor's segment. Every sensor is fused by the hub's filter at the
/// recording's rate; its segment and the IMUs' time offset are found from the markers (a
/// given segment is checked); each leg's thigh and shank sensors are calibrated from the
/// walking itself; their sagittal inclinations and knee flexion are compared with the markers'
/// segments and the lab's own model's knee angles (CGM / Plug-in Gait, in the C3D).
///
/// Examples:
///   stride eval imu --trial trials/kineticstoolkit_walk.toml
///   stride eval imu --opensense ../shared/data/real/opensense_xsens_walk
///   stride eval imu --opensense OpenSenseExample --out stride_ik/ --json opensense.json
///   stride eval imu --gaitmap ../shared/data/real/gaitmap_foot_walk --map trials/gaitmap_foot_walk_imus.toml
///
/// Exit codes: 0 done; 1 a file could not be written; 2 bad usage; 3 the folder's files are
/// not valid (the message names the file).
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
#[command(group(clap::ArgGroup::new("source").required(true).args(["opensense", "gaitmap", "trial"])))]
pub struct ImuArgs {
    /// A trial file with an [imus] section (the IMU recording, optionally each sensor's
    /// segment).
    #[arg(long)]
    pub trial: Option<PathBuf>,
    /// An OpenSense folder.
    #[arg(long)]
    pub opensense: Option<PathBuf>,
    /// A folder of foot-worn sensor data with a stride reference (gaitmap's layout).
    #[arg(long, requires = "map")]
    pub gaitmap: Option<PathBuf>,
    /// The sensor map of --gaitmap's CSV (TOML).
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// With --gaitmap: write every stride found as CSV (one row per stride and foot).
    #[arg(long, requires = "gaitmap")]
    pub strides: Option<PathBuf>,
    /// The model (default: the IMUPlacer's model_file).
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Write stride's coordinates as an OpenSim .mot (degrees) into this folder.
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the summary as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// The `.mot` `--out` gets.
const MOT: &str = "stride_orientation_fit.mot";

pub fn run(a: ImuArgs) -> Result<(), CliError> {
    Files::new()
        .input_opt("--model", a.model.as_ref())
        .input_opt("--map", a.map.as_ref())
        .output_opt("--json", a.json.as_ref())
        .output_opt("--strides", a.strides.as_ref())
        .output_opt("--out", a.out.as_ref().map(|d| d.join(MOT)))
        .check()?;
    if let Some(trial) = &a.trial {
        Files::new().input("--trial", trial).check()?;
        return super::imu_trial::run(trial, a.json.as_deref());
    }
    if let (Some(folder), Some(map)) = (&a.gaitmap, &a.map) {
        return run_foot(folder, map, a.json.as_deref(), a.strides.as_deref());
    }
    let Some(folder) = &a.opensense else {
        return Err(CliError::Usage(
            "give --opensense FOLDER, --gaitmap FOLDER --map MAP or --trial TRIAL".into(),
        ));
    };
    let r = evaluate_opensense(folder, a.model.as_deref()).map_err(cli_error)?;
    print_notes(&r.notes);
    print!("{}", table(&r));
    if let Some(dir) = &a.out {
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::Failed(format!("cannot create {}: {e}", dir.display())))?;
        let path = dir.join(MOT);
        r.coordinates
            .write(&path)
            .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", path.display())))?;
        println!("wrote {}", path.display());
    }
    if let Some(path) = &a.json {
        write_json(path, &to_json(&r))?;
    }
    Ok(())
}

/// The report as text.
fn table(r: &OpenSenseReport) -> String {
    let mut s = format!(
        "OpenSense folder {}: model {}, {} frames {:.2}–{:.2} s, heading correction {:.3}° about ground Y\n",
        r.folder.display(),
        r.model.display(),
        r.frames,
        r.window.0,
        r.window.1,
        r.heading_deg
    );
    if !r.agreement.is_empty() {
        s += "\ncoordinate                 stride − OpenSense: RMS     mean\n";
        for c in &r.agreement {
            let unit = if c.rotational { "°" } else { " m" };
            s += &format!(
                "{:<26} {:>18.3}{unit} {:>+8.3}{unit}\n",
                c.name, c.rms, c.mean
            );
        }
    }
    s += "\nIMU orientation error, mean over the frames (°)   stride   OpenSense\n";
    for e in &r.imu_errors {
        s += &format!(
            "{:<46} {:>8.2}   {}\n",
            e.imu,
            e.stride_deg,
            e.opensense_deg
                .map_or("n/a".to_string(), |v| format!("{v:8.2}"))
        );
    }
    let mean = |f: &dyn Fn(&stride_eval::imu::ImuError) -> Option<f64>| {
        let v: Vec<f64> = r.imu_errors.iter().filter_map(f).collect();
        (v.len() == r.imu_errors.len() && !v.is_empty())
            .then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    s += &format!(
        "{:<46} {:>8.2}   {}\n",
        "all IMUs",
        mean(&|e| Some(e.stride_deg)).unwrap_or(f64::NAN),
        mean(&|e| e.opensense_deg).map_or("n/a".to_string(), |v| format!("{v:8.2}"))
    );
    s += &format!(
        "\nfit time: stride {:.3} s ({:.2} ms per frame, one thread){}\n",
        r.stride_s,
        r.stride_s / r.frames.max(1) as f64 * 1e3,
        match r.opensense_s {
            Some(o) => format!(
                "; OpenSense {o:.2} s as recorded: {:.0}× faster",
                o / r.stride_s
            ),
            None => String::new(),
        }
    );
    s
}

/// The report as JSON: `coordinates.<name>.rms_deg` (or `rms_m`), `orientation_error_deg.<imu>`,
/// `timing.stride_s`, `timing.opensense_s`.
fn to_json(r: &OpenSenseReport) -> serde_json::Value {
    let coordinates: serde_json::Map<String, serde_json::Value> = r
        .agreement
        .iter()
        .map(|c| {
            let (rms, mean) = if c.rotational {
                ("rms_deg", "mean_deg")
            } else {
                ("rms_m", "mean_m")
            };
            (
                c.name.clone(),
                serde_json::json!({ rms: c.rms, mean: c.mean }),
            )
        })
        .collect();
    let errors: serde_json::Map<String, serde_json::Value> = r
        .imu_errors
        .iter()
        .map(|e| (e.imu.clone(), serde_json::json!(e.stride_deg)))
        .collect();
    let opensense_errors: serde_json::Map<String, serde_json::Value> = r
        .imu_errors
        .iter()
        .filter_map(|e| Some((e.imu.clone(), serde_json::json!(e.opensense_deg?))))
        .collect();
    serde_json::json!({
        "folder": r.folder.display().to_string(),
        "model": r.model.display().to_string(),
        "window_s": [r.window.0, r.window.1],
        "frames": r.frames,
        "heading_deg": r.heading_deg,
        "coordinates": coordinates,
        "orientation_error_deg": errors,
        "opensense_orientation_error_deg": opensense_errors,
        "timing": { "stride_s": r.stride_s, "opensense_s": r.opensense_s },
        "notes": r.notes,
    })
}

/// `--gaitmap`: the foot-worn analysis against the stride reference.
fn run_foot(
    folder: &std::path::Path,
    map: &std::path::Path,
    json: Option<&std::path::Path>,
    strides_csv: Option<&std::path::Path>,
) -> Result<(), CliError> {
    let r = stride_eval::imu::evaluate_foot(folder, map).map_err(cli_error)?;
    if let Some(path) = strides_csv {
        let mut text = String::from("foot,start_s,end_s,toe_off_s,initial_contact_s,length_m,rise_m,turn_deg,rotation_deg,stride_time_s,stance_s,swing_s\n");
        for (foot, strides) in &r.strides {
            for s in strides {
                text += &format!(
                    "{foot},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.2},{:.2},{:.4},{:.4},{:.4}\n",
                    s.start_s,
                    s.end_s,
                    s.toe_off_s,
                    s.initial_contact_s,
                    s.length_m,
                    s.displacement.y,
                    s.turn_rad.to_degrees(),
                    s.rotation_rad.to_degrees(),
                    s.stride_time_s(),
                    s.stance_s(),
                    s.swing_s()
                );
            }
        }
        stride_lab::atomic::write_bytes(path, text)
            .map_err(|e| CliError::Failed(format!("cannot write {}: {e}", path.display())))?;
        println!("wrote {}", path.display());
    }
    print_notes(&r.notes);
    let detected: usize = r.strides.values().map(Vec::len).sum();
    println!(
        "foot-worn strides of {}: {} of the reference's {} found ({:.1} %), {} detected ({} matching none)",
        r.folder.display(),
        r.found,
        r.reference.len(),
        100.0 * r.found_fraction(),
        detected,
        r.unmatched_detected
    );
    let row = |name: &str, e: &stride_eval::imu::Errors, unit: &str| {
        println!(
            "  {name:<34} mean {:+8.3} {unit}, mean |error| {:8.3} {unit}, largest {:8.3} {unit} ({} strides)",
            e.mean, e.mean_abs, e.max_abs, e.n
        );
    };
    row("initial contact", &r.initial_contact_ms, "ms");
    row("toe-off", &r.toe_off_ms, "ms");
    row("stride length", &r.length_m, "m");
    row("rotation from rest to rest", &r.rotation_deg, "°");
    if let Some(path) = json {
        let e = |e: &stride_eval::imu::Errors| serde_json::json!({"n": e.n, "mean": e.mean, "mean_abs": e.mean_abs, "max_abs": e.max_abs});
        write_json(
            path,
            &serde_json::json!({
                "folder": r.folder.display().to_string(),
                "strides": {
                    "reference": r.reference.len(),
                    "found": r.found,
                    "found_fraction": r.found_fraction(),
                    "detected": detected,
                    "unmatched_detected": r.unmatched_detected,
                    "event_error_ms": {"initial_contact": e(&r.initial_contact_ms), "toe_off": e(&r.toe_off_ms)},
                    "length_mae_m": r.length_m.mean_abs,
                    "length_error_m": e(&r.length_m),
                    "orientation_change_error_deg": e(&r.rotation_deg),
                },
                "notes": r.notes,
            }),
        )?;
    }
    Ok(())
}
