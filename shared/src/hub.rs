//! The hub's application logic above the pipeline: commands, streaming state, sequence numbers
//! and status reports. Board code does only I/O: it hands sample sets and host messages in and
//! writes out the bytes this module emits. The firmware and the in-process run share it, so the
//! same inputs give the same bytes.

use crate::body::{BodyDimensions, SEGMENT_COUNT};
use crate::imu::SampleSet;
use crate::pipeline::{Pipeline, PipelineConfig};
use crate::protocol::{self, DeviceInfo, Encoder, HostMessage, HubMessage, Status};
use crate::time::Instant;

/// What the hub says about itself in `DeviceInfo`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HubIdentity {
    pub firmware_version: &'static str,
    pub board: &'static str,
}

/// Frames between periodic `Status` messages while streaming (1 s at 240 Hz).
pub const STATUS_EVERY_FRAMES: u32 = 240;

/// What the sensor drivers report about the sensors (all zero where there is no bus, as in
/// runs fed with ready-made samples).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SensorHealth {
    /// Bit `i`: sensor `i` is failed or absent.
    pub failed: u32,
    /// Failed bus transfers per sensor.
    pub bus_errors: [u16; SEGMENT_COUNT],
    /// Other detected faults per sensor (lost, wrong part, overflow, corrupt data, stuck).
    pub faults: [u16; SEGMENT_COUNT],
    /// Successful re-initialisations per sensor.
    pub reinits: [u16; SEGMENT_COUNT],
}

/// The hub: pipeline plus protocol state.
pub struct Hub {
    identity: HubIdentity,
    pipeline: Pipeline,
    seq: u32,
    streaming: bool,
    body: BodyDimensions,
    sensors_present: u32,
    commands: u16,
    commands_rejected: u16,
    frames_since_status: u32,
    last_t: Instant,
    encode_failures: u32,
    health: SensorHealth,
    encoder: Encoder,
}

impl Hub {
    pub fn new(identity: HubIdentity, cfg: PipelineConfig) -> Self {
        Hub {
            identity,
            pipeline: Pipeline::new(cfg),
            encoder: Encoder::new(),
            seq: 0,
            streaming: false,
            body: BodyDimensions::default(),
            sensors_present: (1 << SEGMENT_COUNT) - 1,
            commands: 0,
            commands_rejected: 0,
            frames_since_status: 0,
            last_t: Instant::ZERO,
            encode_failures: 0,
            health: SensorHealth::default(),
        }
    }

    pub fn pipeline(&self) -> &Pipeline {
        &self.pipeline
    }
    pub fn is_streaming(&self) -> bool {
        self.streaming
    }
    /// Messages that could not be encoded (a bug if ever non-zero; counted, never a panic).
    pub fn encode_failures(&self) -> u32 {
        self.encode_failures
    }

    /// Records which sensors answered at start-up (bit `i` for sensor `i`).
    pub fn set_sensors_present(&mut self, mask: u32) {
        self.sensors_present = mask & ((1 << SEGMENT_COUNT) - 1);
    }

    /// Samples at `t` give a frame: the drivers' report is due (see `set_sensor_health`).
    pub fn frame_due(&self, t: Instant) -> bool {
        self.pipeline.frame_due(t)
    }

    /// A frame is due at `t` and a status message goes with it: the drivers' whole report is
    /// needed then; at other frames only which sensors failed ([`Hub::set_failed_sensors`]).
    pub fn status_due(&self, t: Instant) -> bool {
        self.frame_due(t) && self.streaming && self.frames_since_status + 1 >= STATUS_EVERY_FRAMES
    }

    /// Which sensors failed (bit `i`: sensor `i`), flagged from the next frame on; the rest of
    /// the report as it was.
    pub fn set_failed_sensors(&mut self, failed: u32) {
        self.health.failed = failed;
        self.pipeline.set_failed(failed);
    }

    /// The drivers' latest report; failed sensors are flagged from the next frame on. The hub
    /// reads it at frames and status messages only, so a caller may give it just before those
    /// ([`Hub::frame_due`], commands, the end) rather than at every tick.
    pub fn set_sensor_health(&mut self, health: &SensorHealth) {
        self.health = *health;
        self.pipeline.set_failed(health.failed);
    }

    fn send(&mut self, msg: &HubMessage, emit: &mut impl FnMut(&[u8])) {
        let sent = self.encoder.encode(msg, self.seq);
        Self::sent(sent, &mut self.seq, &mut self.encode_failures, emit);
    }

    /// Emits an encoded message and counts it (a free function of the fields: a frame is sent
    /// while the pipeline lends it).
    fn sent(
        sent: Result<&[u8], protocol::EncodeError>,
        seq: &mut u32,
        failures: &mut u32,
        emit: &mut impl FnMut(&[u8]),
    ) {
        match sent {
            Ok(bytes) => {
                *seq = seq.wrapping_add(1);
                emit(bytes);
            }
            Err(_) => *failures = failures.wrapping_add(1),
        }
    }

    pub fn device_info(&self) -> DeviceInfo {
        let mut fw = heapless::String::new();
        let mut board = heapless::String::new();
        // Truncation keeps the message valid; identities are short by construction.
        for c in self.identity.firmware_version.chars() {
            if fw.push(c).is_err() {
                break;
            }
        }
        for c in self.identity.board.chars() {
            if board.push(c).is_err() {
                break;
            }
        }
        DeviceInfo {
            firmware_version: fw,
            board,
            protocol_version: protocol::PROTOCOL_VERSION,
            sample_rate_hz: 1000,
            frame_rate_hz: self.pipeline.config().frame_rate_hz as u16,
            body: self.body,
            sensors_present: self.sensors_present,
        }
    }

    pub fn status(&self) -> Status {
        let c = self.pipeline.counters();
        Status {
            t_us: self.last_t.micros,
            streaming: self.streaming,
            calibrated: self.pipeline.is_calibrated(),
            sample_sets: c.sample_sets,
            frames: c.frames,
            frames_skipped: c.frames_skipped,
            sensor_errors: c.sensor_errors,
            bus_errors: self.health.bus_errors,
            sensor_faults: self.health.faults,
            sensor_reinits: self.health.reinits,
            commands: self.commands,
            commands_rejected: self.commands_rejected,
            supply_mv: 0,
        }
    }

    /// Announces the hub after boot.
    pub fn boot(&mut self, emit: &mut impl FnMut(&[u8])) {
        let info = HubMessage::DeviceInfo(self.device_info());
        self.send(&info, emit);
    }

    /// Handles one host command received at hub time `now`.
    pub fn on_command(&mut self, cmd: HostMessage, now: Instant, emit: &mut impl FnMut(&[u8])) {
        self.commands = self.commands.wrapping_add(1);
        match cmd {
            HostMessage::Start => self.streaming = true,
            HostMessage::Stop => self.streaming = false,
            HostMessage::Calibrate {
                start_us,
                window_us,
            } => {
                let start = Instant::from_micros(start_us.max(now.micros));
                self.pipeline.calibrate(start, window_us);
            }
            HostMessage::SetBodyDimensions(b) => {
                if b.is_plausible() {
                    self.body = b;
                    self.pipeline.set_body(b);
                    let info = HubMessage::DeviceInfo(self.device_info());
                    self.send(&info, emit);
                } else {
                    self.commands_rejected = self.commands_rejected.wrapping_add(1);
                }
            }
            HostMessage::Ping { token } => self.send(&HubMessage::Pong { token }, emit),
        }
        let status = HubMessage::Status(self.status());
        self.send(&status, emit);
    }

    /// Counts a command frame that could not be decoded.
    pub fn on_bad_command(&mut self) {
        self.commands_rejected = self.commands_rejected.wrapping_add(1);
    }

    /// Ingests one tick's samples; emits a frame when one is due and streaming is on.
    pub fn on_samples(&mut self, set: &SampleSet, emit: &mut impl FnMut(&[u8])) {
        self.last_t = set.time();
        let Some(frame) = self.pipeline.push(set) else {
            return;
        };
        if !self.streaming {
            return;
        }
        let sent = self.encoder.encode_frame(frame, self.seq);
        Self::sent(sent, &mut self.seq, &mut self.encode_failures, emit);
        self.frames_since_status += 1;
        if self.frames_since_status >= STATUS_EVERY_FRAMES {
            self.frames_since_status = 0;
            let status = HubMessage::Status(self.status());
            self.send(&status, emit);
        }
    }

    /// The sample stream ended: a last status.
    pub fn on_end(&mut self, emit: &mut impl FnMut(&[u8])) {
        let status = HubMessage::Status(self.status());
        self.send(&status, emit);
    }
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::imu::RawImuSample;
    use crate::protocol::Decoder;

    #[test]
    fn a_status_is_due_exactly_at_the_frames_that_carry_one() {
        let identity = HubIdentity {
            firmware_version: "0.1.0",
            board: "test",
        };
        let mut hub = Hub::new(identity, PipelineConfig::default());
        let mut out = std::vec::Vec::new();
        hub.on_command(HostMessage::Start, Instant::ZERO, &mut |b| {
            out.extend_from_slice(b)
        });
        let mut decoder = Decoder::<HubMessage, { protocol::MAX_WIRE }>::new();
        let (mut due_frames, mut status_frames) = (0, 0);
        // Every sensor at rest, 1 g up, for 3 s of 1 kHz ticks.
        let raw = RawImuSample {
            acc: [0, 0, 2048],
            ..Default::default()
        };
        for ms in 1..=3000u64 {
            let t = Instant::from_millis(ms);
            let set = SampleSet {
                t_us: t.micros,
                present: (1 << SEGMENT_COUNT) - 1,
                raw: [raw; SEGMENT_COUNT],
            };
            let (frame_due, status_due) = (hub.frame_due(t), hub.status_due(t));
            assert!(
                frame_due || !status_due,
                "a status without a frame at {ms} ms"
            );
            out.clear();
            hub.on_samples(&set, &mut |b| out.extend_from_slice(b));
            let statuses = out
                .iter()
                .filter_map(|&b| decoder.feed(b))
                .filter(|r| matches!(r, Ok(m) if matches!(m.msg, HubMessage::Status(_))))
                .count();
            assert_eq!(statuses, usize::from(status_due), "at {ms} ms");
            due_frames += usize::from(status_due);
            status_frames += statuses;
        }
        // 720 frames in 3 s: a status with every 240th.
        assert_eq!((due_frames, status_frames), (3, 3));
    }
}
