//! The hub on the trial's virtual IMUs, in process: calibration on the synthetic N-pose,
//! fusion, body, GRF, and the frames it streams decoded.

use crate::trial::LoadedTrial;
use stride_core::body::BodyDimensions;
use stride_core::hub::Hub;
use stride_core::pipeline::PipelineConfig;
use stride_core::protocol::{HostMessage, SegmentFrame};
use stride_core::time::Instant;
use stride_host::stream::decode_all;
use stride_sim::mocap::STAND_S;
use stride_sim::{SimConfig, VirtualImus};

/// Runs the trial's virtual IMUs (noise and bias from `seed`) through the hub in process;
/// returns the decoded frames.
pub fn run_hub(trial: &LoadedTrial, seed: u64) -> Vec<SegmentFrame> {
    let motion = &trial.motion;
    let end = motion.end();
    let height = motion.height_m;
    let mut imus = VirtualImus::new(
        motion.clone(),
        SimConfig {
            seed,
            ..SimConfig::default()
        },
    );
    let mut out = Vec::new();
    let mut emit = |b: &[u8]| out.extend_from_slice(b);
    let mut hub = Hub::new(
        stride_sim::session::QEMU_IDENTITY,
        PipelineConfig::default(),
    );
    let commands = [
        HostMessage::SetBodyDimensions(BodyDimensions {
            height_m: height as f32,
            mass_kg: trial.spec.subject.mass_kg as f32,
        }),
        // Calibrate in the middle of the synthetic N-pose, after the filters have converged.
        HostMessage::Calibrate {
            start_us: (0.5 * STAND_S * 1e6) as u64,
            window_us: (0.4 * STAND_S * 1e6) as u32,
        },
        HostMessage::Start,
    ];
    for c in commands {
        hub.on_command(c, Instant::ZERO, &mut emit);
    }
    let ticks = (end * 1000.0) as u64;
    for k in 0..ticks {
        let (set, _) = imus.sample(k);
        hub.on_samples(&set, &mut emit);
    }
    let (decoded, _, _) = decode_all(&out);
    decoded.frames
}
