//! `stride import`: other systems' recordings as stride recordings, so the same `convert`,
//! `analyze` and `report` apply.
//!
//! - [`bvh`]: Xsens MVN BVH exports (segment kinematics);
//! - [`imu`]: real IMU recordings (Xsens MT Manager exports), sensors given to segments.

pub mod bvh;
pub mod imu;

use super::CliError;
use std::path::Path;
use stride_core::protocol::{encode, DeviceInfo, HubMessage, SegmentFrame, MAX_WIRE};

#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub format: Format,
}

#[derive(clap::Subcommand, Debug)]
pub enum Format {
    Bvh(bvh::BvhArgs),
    Imu(imu::ImuArgs),
}

pub fn run(a: Args) -> Result<(), CliError> {
    match a.format {
        Format::Bvh(b) => bvh::run(b),
        Format::Imu(i) => imu::run(i),
    }
}

/// Writes `frames` after `info` as a stride recording at `output`, as `stride record` would
/// have recorded them from a hub, with `note` in its header.
pub(crate) fn write_recording(
    output: &Path,
    info: DeviceInfo,
    frames: &[SegmentFrame],
    rate_hz: f64,
    note: &str,
) -> Result<(), CliError> {
    let mut stream = Vec::with_capacity(frames.len() * 380);
    let mut wire = [0u8; MAX_WIRE];
    let msgs = std::iter::once(HubMessage::DeviceInfo(info))
        .chain(frames.iter().map(|f| HubMessage::Frame(*f)));
    for (seq, m) in msgs.enumerate() {
        let n = encode(&m, seq as u32, &mut wire)
            .map_err(|e| CliError::Failed(format!("encoding frame {seq}: {e}")))?;
        stream.extend_from_slice(&wire[..n]);
    }
    let period = (1e6 / rate_hz).round() as u64;
    stride_host::recording::write_stream(output, &stream, period, note)
        .map_err(|e| CliError::Failed(e.to_string()))?;
    Ok(())
}
