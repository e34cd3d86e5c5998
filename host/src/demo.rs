//! The demo: simulated walking through the hub (in process, or the firmware under QEMU), over the
//! wire protocol, decoded here and compared with the simulation's truth.

use crate::stream::{decode_all, Decoded};
use std::path::Path;
use stride_core::body::{Segment, SEGMENT_COUNT};
use stride_core::math::Quat;
use stride_core::protocol::{DecoderStats, FrameFlags};
use stride_sim::Scenario;

/// How the frames compare with the truth.
#[derive(Clone, Debug, PartialEq)]
pub struct OrientationError {
    /// Mean over calibrated frames and segments, degrees.
    pub mean_deg: f64,
    /// Mean per segment, degrees.
    pub per_segment_deg: [f64; SEGMENT_COUNT],
    /// Frames compared.
    pub frames: usize,
}

/// Compares each calibrated frame's segment orientations with the walker's true
/// segment-to-world orientations at the frame's time.
pub fn orientation_error(scenario: &Scenario, decoded: &Decoded) -> OrientationError {
    let imus = scenario.imus();
    let mut sum = [0.0f64; SEGMENT_COUNT];
    let mut n = 0usize;
    for f in decoded
        .frames
        .iter()
        .filter(|f| f.flags.has(FrameFlags::CALIBRATED))
    {
        let truth = imus.truth(f.t.micros as f64 * 1e-6);
        for seg in Segment::ALL {
            let q = truth.segments[seg.index()].rotation.quaternion();
            let t = Quat::new(q.w as f32, q.i as f32, q.j as f32, q.k as f32);
            let est = f.segments[seg.index()].orientation.q;
            sum[seg.index()] += ((est * t.conj()).angle() as f64).to_degrees();
        }
        n += 1;
    }
    let per_segment_deg = sum.map(|s| if n > 0 { s / n as f64 } else { f64::NAN });
    let mean_deg = per_segment_deg.iter().sum::<f64>() / SEGMENT_COUNT as f64;
    OrientationError {
        mean_deg,
        per_segment_deg,
        frames: n,
    }
}

/// A demo run's results.
pub struct DemoResult {
    pub decoded: Decoded,
    pub stats: DecoderStats,
    pub pending: usize,
    pub error: OrientationError,
    /// The raw hub → host stream.
    pub stream: Vec<u8>,
    /// "firmware under QEMU" or "in process".
    pub ran_on: String,
}

/// Runs the scenario on the firmware if `firmware` is given, else in process.
pub fn run(
    scenario: &Scenario,
    firmware: Option<&Path>,
) -> Result<DemoResult, stride_sim::qemu::QemuError> {
    let (bytes, ran_on) = match firmware {
        Some(elf) => {
            let run = stride_sim::qemu::run(elf, scenario, std::time::Duration::from_secs(600))?;
            (
                run.stream,
                format!("firmware under QEMU ({:.1} s wall)", run.wall.as_secs_f64()),
            )
        }
        None => (scenario.run_in_process(), "in process".to_string()),
    };
    let (decoded, stats, pending) = decode_all(&bytes);
    let error = orientation_error(scenario, &decoded);
    Ok(DemoResult {
        decoded,
        stats,
        pending,
        error,
        stream: bytes,
        ran_on,
    })
}
