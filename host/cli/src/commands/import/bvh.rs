//! `stride import bvh`: an Xsens MVN BVH export as a stride recording.

use super::super::paths::Files;
use super::super::{values, CliError};
use std::path::PathBuf;
use stride_core::body::{BodyDimensions, HEIGHT_RANGE_M, MASS_RANGE_KG};
use stride_core::protocol::{DeviceInfo, PROTOCOL_VERSION};
use stride_lab::formats::bvh::{self, Bvh};

/// Import an Xsens MVN BVH export (23-segment skeleton, typically 240 Hz) as a recording of
/// stride's 17 segment orientations, so the same convert/analyze/report apply.
///
/// Mapping (MVN joint → stride segment): Hips → pelvis, Chest4 (T8) → sternum, Head → head,
/// Right/LeftCollar → shoulder, Right/LeftShoulder → upper arm, Right/LeftElbow → forearm,
/// Right/LeftWrist → hand, Right/LeftHip → upper leg, Right/LeftKnee → lower leg,
/// Right/LeftAnkle → foot. L5, L3, T12, neck and toes are left out. Up is the file's +Y, right
/// is the left-to-right hip direction of the rest pose. There is no GRF in BVH.
///
/// Examples:
///   stride import bvh walk_mvn.bvh -o walk.rec --mass 72
///   stride import bvh walk_mvn.bvh -o walk.rec --units m --json
///
/// Exit codes: 0 imported; 1 a file could not be read or written (the output exists already);
/// 2 bad usage; 3 the BVH is not valid or not an MVN skeleton (the message names the line).
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct BvhArgs {
    /// The BVH file.
    pub file: PathBuf,
    /// The recording to write (must not exist).
    #[arg(short, long)]
    pub output: PathBuf,
    /// Length unit of the file: cm (MVN's), m, mm or in.
    #[arg(long, default_value = "cm", value_parser = ["cm", "m", "mm", "in"])]
    pub units: String,
    /// Body mass, kg (BVH does not hold it; needed for kinetics).
    #[arg(long, value_parser = values::mass_kg_f32)]
    pub mass: Option<f32>,
    /// Body height, m (default: from the skeleton's rest pose).
    #[arg(long, value_parser = values::height_m_f32)]
    pub height: Option<f32>,
    /// Print a JSON summary.
    #[arg(long)]
    pub json: bool,
}

pub fn run(a: BvhArgs) -> Result<(), CliError> {
    let unit = match a.units.as_str() {
        "m" => 1.0,
        "mm" => 1e-3,
        "in" => 0.0254,
        _ => 1e-2,
    };
    Files::new()
        .input("the BVH file", &a.file)
        .output("-o", &a.output)
        .check()?;
    if !a.file.is_file() {
        return Err(CliError::Failed(format!(
            "{}: no such file",
            a.file.display()
        )));
    }
    let b = Bvh::read(&a.file).map_err(|e| CliError::InvalidData(e.to_string()))?;
    let imp =
        bvh::to_frames(&b, &a.file, unit).map_err(|e| CliError::InvalidData(e.to_string()))?;
    let height = a.height.unwrap_or(imp.height_m as f32);
    let body = BodyDimensions {
        height_m: height,
        mass_kg: a.mass.unwrap_or(f32::NAN),
    };
    if let Some(m) = a.mass {
        if !body.is_plausible() {
            return Err(CliError::Failed(format!(
                "height {height:.2} m / mass {m} kg is not a human body ({}–{} m, {}–{} kg); \
                 check --units or give --height",
                HEIGHT_RANGE_M.0, HEIGHT_RANGE_M.1, MASS_RANGE_KG.0, MASS_RANGE_KG.1
            )));
        }
    }
    let rate = imp.rate_hz.round().clamp(1.0, 65535.0) as u16;
    let info = DeviceInfo {
        firmware_version: heapless::String::try_from("bvh import").unwrap_or_default(),
        board: heapless::String::try_from("xsens-mvn-bvh").unwrap_or_default(),
        protocol_version: PROTOCOL_VERSION,
        sample_rate_hz: rate,
        frame_rate_hz: rate,
        body,
        sensors_present: (1 << stride_core::body::SEGMENT_COUNT) - 1,
    };
    let note = format!(
        "imported from {} (Xsens MVN BVH, {} joints, {} frames at {:.2} Hz, unit {})",
        a.file.display(),
        b.joints.len(),
        imp.frames.len(),
        imp.rate_hz,
        a.units
    );
    super::write_recording(&a.output, info, &imp.frames, imp.rate_hz, &note)?;
    if a.json {
        println!(
            "{}",
            serde_json::json!({
                "input": a.file.display().to_string(),
                "output": a.output.display().to_string(),
                "joints": b.joints.len(),
                "frames": imp.frames.len(),
                "rate_hz": imp.rate_hz,
                "height_m": height,
                "mass_kg": a.mass,
            })
        );
    } else {
        println!(
            "wrote {}: {} frames at {:.2} Hz from {} joints; height {:.2} m{}",
            a.output.display(),
            imp.frames.len(),
            imp.rate_hz,
            b.joints.len(),
            height,
            if a.mass.is_none() {
                "; mass unknown (give --mass for kinetics)"
            } else {
                ""
            }
        );
    }
    Ok(())
}
