//! The demo: simulated walking through the hub (in process, or the firmware under QEMU), over the
//! wire protocol, decoded here and compared with the simulation's truth.

use crate::stream::{decode_all, Decoded};
use std::path::Path;
use stride_core::body::{Segment, SEGMENT_COUNT};
use stride_core::imu::STANDARD_GRAVITY_F64;
use stride_core::math::Quat;
use stride_core::protocol::{Contact, DecoderStats, FrameFlags};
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

/// How the hub's kinetics compare with the walker's exact ground reaction.
#[derive(Clone, Debug, PartialEq)]
pub struct KineticsError {
    /// RMS of the total (both feet) force error over steady walking, %BW.
    pub force_rms_bw: f64,
    /// Peak vertical force estimated and true, BW.
    pub peak_vertical: (f64, f64),
    /// Heel strikes seen per foot.
    pub heel_strikes: [usize; 2],
    /// Distance walked by the pelvis, estimated and true, m.
    pub walked: (f64, f64),
    pub frames: usize,
}

/// Compares each frame's GRF (sum of the feet) with the walker's exact ground reaction, averaged
/// over the frame's samples, from `from_s` on.
pub fn kinetics_error(scenario: &Scenario, decoded: &Decoded, from_s: f64) -> KineticsError {
    let imus = scenario.imus();
    let bw = scenario.walker.mass_kg * STANDARD_GRAVITY_F64;
    let (mut e2, mut n, mut peak_est, mut peak_true) = (0.0, 0usize, 0.0f64, 0.0f64);
    let mut strikes = [0usize; 2];
    for w in decoded.frames.windows(2) {
        let (prev, f) = (&w[0], &w[1]);
        for (side, s) in strikes.iter_mut().enumerate() {
            if f.feet[side].contact == Contact::Stance && prev.feet[side].contact == Contact::Swing
            {
                *s += 1;
            }
        }
        if (f.t.micros as f64) < from_s * 1e6 {
            continue;
        }
        let ticks: Vec<u64> = (prev.t.micros / 1000 + 1..=f.t.micros / 1000).collect();
        let truth = ticks
            .iter()
            .map(|&ms| imus.ground_truth_wrench(ms as f64 * 1e-3).0)
            .sum::<nalgebra::Vector3<f64>>()
            / ticks.len().max(1) as f64;
        let est = f.feet[0].force.v + f.feet[1].force.v;
        let d = nalgebra::Vector3::new(est.x as f64, est.y as f64, est.z as f64) - truth;
        e2 += d.norm_squared();
        n += 1;
        peak_est = peak_est.max(est.y as f64 / bw);
        peak_true = peak_true.max(truth.y / bw);
    }
    let walked = match (
        decoded
            .frames
            .iter()
            .find(|f| f.flags.has(FrameFlags::CALIBRATED)),
        decoded.frames.last(),
    ) {
        (Some(a), Some(b)) => {
            let est = (b.pelvis_position.v - a.pelvis_position.v).norm() as f64;
            let (ta, tb) = (
                imus.truth(a.t.micros as f64 * 1e-6),
                imus.truth(b.t.micros as f64 * 1e-6),
            );
            (est, (tb.segments[0].origin - ta.segments[0].origin).norm())
        }
        _ => (f64::NAN, f64::NAN),
    };
    KineticsError {
        force_rms_bw: if n > 0 {
            (e2 / n as f64).sqrt() / bw * 100.0
        } else {
            f64::NAN
        },
        peak_vertical: (peak_est, peak_true),
        heel_strikes: strikes,
        walked,
        frames: n,
    }
}

/// A demo run's results.
pub struct DemoResult {
    pub decoded: Decoded,
    pub stats: DecoderStats,
    pub pending: usize,
    pub error: OrientationError,
    pub kinetics: KineticsError,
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
    // Steady walking: 3 s after the start ramp, once the filters have settled from speeding up.
    let steady = scenario.walker.stand_s + scenario.walker.ramp_s + 3.0;
    let kinetics = kinetics_error(scenario, &decoded, steady);
    Ok(DemoResult {
        kinetics,
        decoded,
        stats,
        pending,
        error,
        stream: bytes,
        ran_on,
    })
}
