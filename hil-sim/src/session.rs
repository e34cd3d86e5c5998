//! A recorded scenario for the hub: the host's commands, then the sample sets of a walk. The same
//! scenario runs in process (the stride-core hub called directly) or on the firmware under QEMU
//! ([`crate::qemu`]), and must give the same bytes.

use crate::imu::{SimConfig, VirtualImus};
use crate::walker::{Walker, WalkerParams};
use stride_core::body::BodyDimensions;
use stride_core::hub::{Hub, HubIdentity};
use stride_core::imu::SampleSet;
use stride_core::pipeline::PipelineConfig;
use stride_core::protocol::HostMessage;
use stride_core::time::Instant;

/// The identity the QEMU firmware reports; the in-process hub uses the same so bytes match.
pub const QEMU_IDENTITY: HubIdentity = HubIdentity {
    firmware_version: "0.1.0",
    board: "qemu-mps2-an386",
};

/// What to simulate.
#[derive(Clone, Debug, PartialEq)]
pub struct Scenario {
    pub walker: WalkerParams,
    pub sim: SimConfig,
    /// Duration of the sample stream, s.
    pub seconds: f64,
    /// Commands sent before the samples (the last should be `Start`).
    pub commands: Vec<HostMessage>,
}

impl Scenario {
    /// A walk of `seconds`: the subject stands in N-pose for 2 s (calibrated over 1.0–1.5 s,
    /// once the filters have converged), then starts walking.
    pub fn walk(seconds: f64, seed: u64) -> Scenario {
        Scenario::walk_after(2.0, seconds, seed)
    }

    /// A walk of `seconds` that starts after `stand_s` of standing in N-pose; calibration
    /// covers the middle of the standing time.
    pub fn walk_after(stand_s: f64, seconds: f64, seed: u64) -> Scenario {
        let walker = WalkerParams {
            stand_s,
            ..WalkerParams::default()
        };
        let start_us = (stand_s * 0.5e6) as u64;
        let window_us = (stand_s * 0.25e6) as u32;
        Scenario {
            walker,
            sim: SimConfig {
                seed,
                ..SimConfig::default()
            },
            seconds,
            commands: vec![
                HostMessage::SetBodyDimensions(BodyDimensions {
                    height_m: walker.height_m as f32,
                    mass_kg: walker.mass_kg as f32,
                }),
                HostMessage::Calibrate {
                    start_us,
                    window_us,
                },
                HostMessage::Start,
            ],
        }
    }

    /// Number of sample ticks.
    pub fn ticks(&self) -> u64 {
        (self.seconds * self.sim.rate_hz as f64).round() as u64
    }

    pub fn imus(&self) -> VirtualImus {
        VirtualImus::new(Walker::new(self.walker), self.sim)
    }

    /// The sample sets, in order.
    pub fn sample_sets(&self) -> impl Iterator<Item = SampleSet> {
        let mut imus = self.imus();
        (0..self.ticks()).map(move |k| imus.sample(k).0)
    }

    /// Runs the scenario through the stride-core hub in this process: the hub → host bytes.
    pub fn run_in_process(&self) -> Vec<u8> {
        let mut out = Vec::new();
        let mut emit = |b: &[u8]| out.extend_from_slice(b);
        let mut hub = Hub::new(QEMU_IDENTITY, PipelineConfig::default());
        hub.boot(&mut emit);
        for cmd in &self.commands {
            hub.on_command(*cmd, Instant::ZERO, &mut emit);
        }
        for set in self.sample_sets() {
            hub.on_samples(&set, &mut emit);
        }
        hub.on_end(&mut emit);
        out
    }
}
