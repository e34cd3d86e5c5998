//! `stride import imu`: a real IMU recording (a folder of Xsens MT Manager exports) as a
//! stride recording: each sensor given to a segment (an OpenSense mapping file or `--sensor`),
//! the world's heading from a sensor axis (an OpenSense IMUPlacer file or `--heading`), the
//! segments calibrated on the first seconds' N-pose, as the hub would
//! ([`stride_host::imu_import`]).

use super::super::paths::Files;
use super::super::{values, CliError};
use std::path::{Path, PathBuf};
use stride_core::body::{BodyDimensions, Segment, HEIGHT_RANGE_M, MASS_RANGE_KG};
use stride_core::protocol::{DeviceInfo, PROTOCOL_VERSION};
use stride_host::imu_import::{
    frames_from_orientations, fuse, segment_of_frame, Heading, ImportOptions, Placed,
};
use stride_lab::formats::imu::{c3d_imu, csv_map, mvnx, opensense_sto, xsens_folder};
use stride_msk::opensense::{Axis, PlacerSettings, XsensMappings};

/// Import a real IMU recording: a folder of Xsens MT Manager text exports of one trial (one
/// `<trial>_<sensor>.txt` per sensor), an OpenSense orientations file (`*_orientations.sto`,
/// one IMU frame per column; orientations only, so the segments' accelerations are left zero),
/// the IMU channels of a C3D (`Sensor 3 Acc.ACCX3`, `Sensor 3 Gyro.GYROX3`…, as Vicon Nexus
/// stores Delsys Trigno sensors), a CSV with a sensor map (--map: each sensor's columns and
/// units), or an Xsens MVN export (.mvnx: each sensor's orientation, free acceleration and
/// field; its sensors named by their segments).
///
/// A source without an orientation of its own (or any, with --fuse) goes through the hub's own
/// fusion at its own rate; without a magnetometer each sensor's heading is found from the gait.
///
/// Each sensor is given to a segment by an OpenSense XsensDataReaderSettings file (`--mapping`:
/// the trial prefix and each sensor's model frame, `pelvis_imu`, `femur_r_imu`, `calcn_l_imu`…)
/// or by `--sensor ID=SEGMENT` (a model frame or a stride segment name: pelvis, sternum,
/// right_upper_leg, right_lower_leg, right_foot, …); sensors named so (an OpenSense file's
/// columns, a sensor map's or an MVNX's names) need neither. A pelvis sensor is needed; segments
/// without a sensor move with their nearest sensed parent.
///
/// The subject stands in an N-pose for the first --calibrate seconds; which way they face is
/// a sensor axis: an OpenSense IMUPlacer file's base IMU and base_heading_axis (`--placer`), or
/// `--heading SEGMENT:AXIS` (e.g. pelvis:z, pelvis:-x). Up in the sources' global frame:
/// what the placer's sensor_to_opensim_rotations turn onto OpenSim's Y, else --up (Xsens'
/// global frame, the default, is Z up).
///
/// Examples:
///   stride import imu IMUData --mapping myIMUMappings.xml --placer myIMUPlacer_Setup.xml \
///       --height 1.80 --mass 75 -o walk.rec
///   stride import imu IMUData --sensor 00B42279=pelvis --sensor 00B4227C=right_upper_leg \
///       --heading pelvis:z --height 1.8 -o walk.rec
///   stride import imu walk.csv --map walk_map.toml --heading pelvis:-z --height 1.7 -o walk.rec
///   stride import imu walk.mvnx --heading pelvis:x --height 1.7 -o walk.rec
///
/// Exit codes: 0 imported; 1 a file could not be read or written (the output exists already);
/// 2 bad usage (a sensor or heading that cannot be used); 3 a file is not valid IMU data (the
/// message names the file and line).
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct ImuArgs {
    /// The folder of MT Manager exports, an OpenSense orientations .sto, a C3D with IMU
    /// channels, a CSV (with --map), or an Xsens MVN export (.mvnx).
    pub source: PathBuf,
    /// The sensor map of a CSV source (TOML: each sensor's columns and units).
    #[arg(long)]
    pub map: Option<PathBuf>,
    /// Fuse the raw acc/gyro(/mag) samples with the hub's filter even where the source brings
    /// its own orientation (sources without one are always fused so).
    #[arg(long)]
    pub fuse: bool,
    /// The recording to write (must not exist).
    #[arg(short, long)]
    pub output: PathBuf,
    /// OpenSense's XsensDataReaderSettings (myIMUMappings.xml): trial prefix and sensor frames.
    #[arg(long)]
    pub mapping: Option<PathBuf>,
    /// A sensor's segment, ID=SEGMENT (repeatable; over the mapping file's).
    #[arg(long = "sensor", value_name = "ID=SEGMENT")]
    pub sensors: Vec<String>,
    /// OpenSense's IMUPlacer setup: the base IMU and its heading axis.
    #[arg(long)]
    pub placer: Option<PathBuf>,
    /// The sensor axis the subject faces along in the N-pose, SEGMENT:AXIS (over --placer's).
    #[arg(long)]
    pub heading: Option<String>,
    /// Up in the sources' global frame, where no --placer says it: x, y, z (or -x …).
    #[arg(long, default_value = "z")]
    pub up: String,
    /// The N-pose at the start, s.
    #[arg(long, default_value = "1.0", value_parser = values::calibration_s)]
    pub calibrate: f64,
    /// The trial's file prefix, where the folder holds several (default: the mapping's).
    #[arg(long)]
    pub trial: Option<String>,
    /// Body height, m (the body model's dimensions).
    #[arg(long, value_parser = values::height_m_f32)]
    pub height: f32,
    /// Body mass, kg (needed for kinetics).
    #[arg(long, value_parser = values::mass_kg_f32)]
    pub mass: Option<f32>,
    /// Print a JSON summary.
    #[arg(long)]
    pub json: bool,
}

/// The sensors' segments: the mapping file's, then `--sensor`'s.
fn placements(
    a: &ImuArgs,
    mappings: Option<&XsensMappings>,
) -> Result<Vec<(String, Segment, String)>, CliError> {
    let mut out: Vec<(String, Segment, String)> = Vec::new();
    let mut put = |id: String, frame: &str, from: String| -> Result<(), CliError> {
        let segment = segment_of_frame(frame).ok_or_else(|| {
            CliError::Usage(format!(
                "{from}: {frame:?} is no segment stride knows (a model frame such as pelvis_imu or femur_r_imu, or one of {})",
                Segment::ALL.map(|s| s.name()).join(", ")
            ))
        })?;
        out.retain(|(i, _, _)| *i != id);
        out.push((id, segment, from));
        Ok(())
    };
    if let Some(m) = mappings {
        for (name, frame) in &m.sensors {
            let id = name.trim_start_matches('_').to_string();
            put(
                id,
                frame,
                format!(
                    "--mapping {}",
                    a.mapping.as_deref().unwrap_or(Path::new("")).display()
                ),
            )?;
        }
    }
    for s in &a.sensors {
        let (id, seg) = s.split_once('=').ok_or_else(|| {
            CliError::Usage(format!("--sensor {s:?}: ID=SEGMENT, e.g. 00B42279=pelvis"))
        })?;
        put(id.trim().to_string(), seg, format!("--sensor {s}"))?;
    }
    Ok(out)
}

/// Up in the sources' global frame: the placer's sensor_to_opensim_rotations (space-fixed XYZ,
/// `R = Rz·Ry·Rx`) turn it onto OpenSim's +Y; else `--up`.
fn global_up(a: &ImuArgs, placer: Option<&PlacerSettings>) -> Result<[f64; 3], CliError> {
    if let Some(p) = placer {
        return Ok(p.global_up());
    }
    let axis = Axis::parse(&a.up)
        .ok_or_else(|| CliError::Usage(format!("--up {:?}: one of x, -x, y, -y, z, -z", a.up)))?;
    let mut up = [0.0; 3];
    up[axis.index] = axis.sign;
    Ok(up)
}

/// The heading: `--heading`, else the placer file's base IMU and axis.
fn heading(a: &ImuArgs, placer: Option<&PlacerSettings>) -> Result<Heading, CliError> {
    let (segment, axis, from) = match (&a.heading, placer) {
        (Some(h), _) => {
            let (seg, axis) = h.split_once(':').ok_or_else(|| {
                CliError::Usage(format!("--heading {h:?}: SEGMENT:AXIS, e.g. pelvis:z"))
            })?;
            (seg.to_string(), axis.to_string(), format!("--heading {h}"))
        }
        (None, Some(p)) if !p.base_imu.is_empty() && p.heading_axis.is_some() => {
            let ax = p.heading_axis.unwrap_or(Axis { index: 2, sign: 1.0 });
            let axis = format!("{}{}", if ax.sign < 0.0 { "-" } else { "" }, ["x", "y", "z"][ax.index]);
            (p.base_imu.clone(), axis, "--placer's base_imu_label and base_heading_axis".to_string())
        }
        _ => {
            return Err(CliError::Usage(
                "which way the subject faces: give --heading SEGMENT:AXIS (the sensor axis that points forward in the N-pose, e.g. pelvis:z) or --placer with a base IMU and heading axis".into(),
            ))
        }
    };
    let segment = segment_of_frame(&segment)
        .ok_or_else(|| CliError::Usage(format!("{from}: {segment:?} is no segment")))?;
    let axis = Axis::parse(&axis).ok_or_else(|| {
        CliError::Usage(format!("{from}: axis {axis:?}: one of x, -x, y, -y, z, -z"))
    })?;
    Ok(Heading {
        segment,
        axis: axis.index,
        sign: axis.sign,
    })
}

/// What kind of recording the source is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Source {
    /// A folder of Xsens MT Manager exports.
    XsensFolder,
    /// An OpenSense orientations file.
    Sto,
    /// IMU channels among a C3D file's analog channels.
    C3d,
    /// A CSV with a sensor map.
    Csv,
    /// An Xsens MVN export.
    Mvnx,
}

impl Source {
    fn of(path: &Path) -> Source {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase);
        match ext.as_deref() {
            Some("sto") => Source::Sto,
            Some("c3d") => Source::C3d,
            Some("csv") => Source::Csv,
            Some("mvnx") => Source::Mvnx,
            _ => Source::XsensFolder,
        }
    }

    /// How the recording names it, and how the notes do.
    fn board(self) -> &'static str {
        match self {
            Source::XsensFolder => "xsens-mt-export",
            Source::Sto => "opensense-sto",
            Source::C3d => "c3d-imu",
            Source::Csv => "csv-imu",
            Source::Mvnx => "xsens-mvnx",
        }
    }
    fn described(self) -> &'static str {
        match self {
            Source::XsensFolder => "Xsens MT Manager exports",
            Source::Sto => "an OpenSense orientations file",
            Source::C3d => "a C3D's IMU channels",
            Source::Csv => "a CSV with a sensor map",
            Source::Mvnx => "an Xsens MVN export",
        }
    }
}

pub fn run(a: ImuArgs) -> Result<(), CliError> {
    let source = Source::of(&a.source);
    let files = match source {
        Source::XsensFolder => Files::new().inputs_in("the IMU folder", &a.source),
        Source::Sto => Files::new().input("the orientations file", &a.source),
        Source::C3d => Files::new().input("the C3D file", &a.source),
        Source::Csv => Files::new().input("the CSV file", &a.source),
        Source::Mvnx => Files::new().input("the MVNX file", &a.source),
    };
    files
        .input_opt("--mapping", a.mapping.as_ref())
        .input_opt("--placer", a.placer.as_ref())
        .input_opt("--map", a.map.as_ref())
        .output("-o", &a.output)
        .check()?;
    if source == Source::XsensFolder && !a.source.is_dir() {
        return Err(CliError::Failed(format!(
            "{}: not a folder (of MT Manager exports), an orientations .sto, a .c3d, a .csv nor a .mvnx",
            a.source.display()
        )));
    }
    let mappings = a
        .mapping
        .as_deref()
        .map(XsensMappings::from_file)
        .transpose()
        .map_err(|e| CliError::from_error(&e))?;
    let placer = a
        .placer
        .as_deref()
        .map(PlacerSettings::from_file)
        .transpose()
        .map_err(|e| CliError::from_error(&e))?;
    let mut places = placements(&a, mappings.as_ref())?;
    let heading = heading(&a, placer.as_ref())?;
    let read_error = |e: stride_lab::formats::imu::ImuFileError| CliError::from_error(&e);
    let series = match source {
        Source::Sto => opensense_sto::read(&a.source).map_err(read_error)?,
        Source::C3d => c3d_imu::read(&a.source).map_err(read_error)?,
        Source::Mvnx => mvnx::read(&a.source).map_err(read_error)?.sensors,
        Source::Csv => {
            let map = a.map.as_deref().ok_or_else(|| {
                CliError::Usage(format!(
                    "{}: a CSV needs --map (the sensor map: each sensor's columns and units)",
                    a.source.display()
                ))
            })?;
            csv_map::read(&a.source, map).map_err(read_error)?
        }
        Source::XsensFolder => {
            let prefix = a.trial.clone().or_else(|| {
                mappings
                    .as_ref()
                    .map(|m| m.trial_prefix.clone())
                    .filter(|p| !p.is_empty())
            });
            xsens_folder::read(&a.source, prefix.as_deref()).map_err(read_error)?
        }
    };
    // Sensors named by model frames or segments (an OpenSense file's columns, a sensor map's
    // names) are their own mapping.
    if places.is_empty() {
        for s in &series {
            match segment_of_frame(&s.sensor) {
                Some(segment) => places.push((s.sensor.clone(), segment, "its name".into())),
                None if matches!(source, Source::Sto | Source::Csv | Source::Mvnx) => {
                    return Err(CliError::Usage(format!(
                        "{}: sensor {:?} is no segment stride knows; give --sensor {}=SEGMENT",
                        a.source.display(),
                        s.sensor,
                        s.sensor
                    )))
                }
                None => {}
            }
        }
    }
    if places.is_empty() {
        return Err(CliError::Usage(
            "which sensor is on which segment: give --mapping (OpenSense's myIMUMappings.xml) or --sensor ID=SEGMENT".into(),
        ));
    }
    let mut placed = Vec::new();
    let mut unmapped = Vec::new();
    for s in series {
        match places.iter().find(|(id, _, _)| *id == s.sensor) {
            Some((_, segment, _)) => placed.push(Placed {
                segment: *segment,
                series: s,
            }),
            None => unmapped.push(s.sensor.clone()),
        }
    }
    let found: Vec<&str> = placed.iter().map(|p| p.series.sensor.as_str()).collect();
    let missing: Vec<String> = places
        .iter()
        .filter(|(id, _, _)| !found.contains(&id.as_str()))
        .map(|(id, seg, from)| format!("{id} ({}, {from})", seg.name()))
        .collect();
    if !missing.is_empty() {
        return Err(CliError::Usage(format!(
            "{}: no export for sensor(s) {}; the folder has {}",
            a.source.display(),
            missing.join(", "),
            if found.is_empty() && unmapped.is_empty() {
                "none of the trial".to_string()
            } else {
                [
                    found.iter().map(|s| s.to_string()).collect::<Vec<_>>(),
                    unmapped.clone(),
                ]
                .concat()
                .join(", ")
            }
        )));
    }
    // Sources without an orientation of their own (or all, with --fuse) through the hub's
    // filter: their orientations are then in the fusion's earth frame, z up.
    let fused = a.fuse || placed.iter().any(|p| p.series.orientation.is_none());
    let mut fusion_notes = Vec::new();
    let mut origin_s = None;
    let global_up = if fused {
        let raw: Vec<_> = placed.iter().map(|p| p.series.clone()).collect();
        // The recording's clock stays the source's: zero at the first sample all share.
        origin_s = Some(
            raw.iter()
                .map(|s| s.time_s.first().copied().unwrap_or(f64::NAN))
                .fold(f64::NEG_INFINITY, f64::max),
        );
        let f = fuse(&raw).map_err(|e| CliError::Usage(format!("{}: {e}", a.source.display())))?;
        for (p, s) in placed.iter_mut().zip(f.series) {
            p.series = s;
        }
        fusion_notes = f.notes;
        if a.placer.is_some() || a.up != "z" {
            fusion_notes.push("--up / the placer's rotations are for the source's own orientations: the hub's fusion has z up".into());
        }
        [0.0, 0.0, 1.0]
    } else {
        global_up(&a, placer.as_ref())?
    };
    // The hub's fusion gives a common (magnetic) heading only where every sensor has a
    // magnetometer.
    let common_heading = !fused || placed.iter().all(|p| p.series.mag.is_some());
    let opts = ImportOptions {
        calibrate_s: a.calibrate,
        heading,
        global_up,
        common_heading,
        origin_s,
    };
    let imp =
        frames_from_orientations(&placed, &opts).map_err(|e| CliError::Usage(e.to_string()))?;
    let body = BodyDimensions {
        height_m: a.height,
        mass_kg: a.mass.unwrap_or(f32::NAN),
    };
    if a.mass.is_some() && !body.is_plausible() {
        return Err(CliError::Usage(format!(
            "height {} m / mass {} kg is not a human body ({}–{} m, {}–{} kg)",
            a.height,
            body.mass_kg,
            HEIGHT_RANGE_M.0,
            HEIGHT_RANGE_M.1,
            MASS_RANGE_KG.0,
            MASS_RANGE_KG.1
        )));
    }
    let rate = imp.rate_hz.round().clamp(1.0, 65535.0) as u16;
    let info = DeviceInfo {
        firmware_version: heapless::String::try_from("imu import").unwrap_or_default(),
        board: heapless::String::try_from(source.board()).unwrap_or_default(),
        protocol_version: PROTOCOL_VERSION,
        sample_rate_hz: rate,
        frame_rate_hz: rate,
        body,
        sensors_present: imp.sensed,
    };
    let mut notes: Vec<String> = placed
        .iter()
        .flat_map(|p| {
            p.series
                .notes
                .iter()
                .map(move |n| format!("sensor {}: {n}", p.series.sensor))
        })
        .collect();
    notes.extend(fusion_notes);
    notes.extend(imp.notes.iter().cloned());
    if !unmapped.is_empty() {
        notes.push(format!(
            "sensor(s) {} in the folder given no segment: left out",
            unmapped.join(", ")
        ));
    }
    let note = format!(
        "imported from {} ({}, {} sensors, {} frames at {:.2} Hz)",
        a.source.display(),
        source.described(),
        placed.len(),
        imp.frames.len(),
        imp.rate_hz
    );
    super::write_recording(&a.output, info, &imp.frames, imp.rate_hz, &note)?;
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "input": a.source.display().to_string(),
                "output": a.output.display().to_string(),
                "sensors": placed.iter().map(|p| serde_json::json!({"sensor": p.series.sensor, "segment": p.segment.name(), "samples": p.series.time_s.len(), "rate_hz": p.series.rate_hz})).collect::<Vec<_>>(),
                "frames": imp.frames.len(),
                "rate_hz": imp.rate_hz,
                "height_m": a.height,
                "mass_kg": a.mass,
                "notes": notes,
                "warnings": imp.warnings,
            })
        );
    } else {
        for n in &notes {
            println!("assumed: {n}");
        }
        for w in &imp.warnings {
            eprintln!("warning: {}: {w}", a.source.display());
        }
        println!(
            "wrote {}: {} frames at {:.2} Hz from {} sensors{}",
            a.output.display(),
            imp.frames.len(),
            imp.rate_hz,
            placed.len(),
            if a.mass.is_none() {
                "; mass unknown (give --mass for kinetics)"
            } else {
                ""
            }
        );
    }
    Ok(())
}
