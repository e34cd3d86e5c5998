//! The messages of protocol v1, as the hub and the host see them (SI values), and their
//! quantised wire form.

use super::quantize::{dq16, dq16x3, dq32, q16, q16x3, q32, Fx16, Fx32, Fxu64, PackedQuat};
use super::EncodeError;
use crate::body::{BodyDimensions, SEGMENT_COUNT};
use crate::math::{Rotation, Segment, Vector, World};
use crate::time::Instant;
use serde::{Deserialize, Serialize};

/// Resolution of each quantised quantity (one count).
pub mod resolution {
    /// Angular velocity: 0.1 °/s, in rad/s (range ±3276 °/s).
    pub const ANGULAR_VELOCITY: f32 = 0.1 * core::f32::consts::PI / 180.0;
    /// Acceleration: 0.005 m/s² (range ±163 m/s², beyond ±16 g).
    pub const ACCELERATION: f32 = 0.005;
    /// Force: 0.5 N (range ±16 kN).
    pub const FORCE: f32 = 0.5;
    /// Centre of pressure, relative to the pelvis' horizontal position: 1 mm (range ±32 m).
    pub const COP: f32 = 0.001;
    /// Free moment: 0.01 N·m (range ±327 N·m).
    pub const FREE_MOMENT: f32 = 0.01;
    /// Pelvis position: 0.1 mm (range ±214 km).
    pub const POSITION: f32 = 1e-4;
    /// Worst-case orientation error of the packed quaternion, degrees.
    pub const ORIENTATION_DEG: f32 = 0.005;
}

/// One segment's kinematics in a frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SegmentState {
    /// Segment-to-world orientation.
    pub orientation: Rotation<World, Segment>,
    /// Angular velocity in the segment's frame, rad/s.
    pub angular_velocity: Vector<Segment>,
    /// Linear acceleration (gravity removed) of the segment's sensor, world frame, m/s².
    pub acceleration: Vector<World>,
}

/// Foot contact state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u8)]
pub enum Contact {
    /// No estimate (not calibrated, or no contact detector running).
    #[default]
    Unknown = 0,
    Swing = 1,
    Stance = 2,
}

impl Contact {
    fn from_u8(v: u8) -> Contact {
        match v {
            1 => Contact::Swing,
            2 => Contact::Stance,
            _ => Contact::Unknown,
        }
    }
}

/// One foot's ground reaction force and moment estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FootLoad {
    /// Ground reaction force on the foot, world frame, N (NaN: no estimate).
    pub force: Vector<World>,
    /// Centre of pressure on the floor (world X, Z) relative to the pelvis' X, Z, m.
    pub cop: [f32; 2],
    /// Free moment about the floor normal (world Y), N·m.
    pub free_moment: f32,
    pub contact: Contact,
}

impl Default for FootLoad {
    fn default() -> Self {
        FootLoad {
            force: Vector::new(f32::NAN, f32::NAN, f32::NAN),
            cop: [f32::NAN; 2],
            free_moment: f32::NAN,
            contact: Contact::Unknown,
        }
    }
}

/// Per-sensor status bits, carried in every frame (4 bits per sensor on the wire).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct SensorStatus(pub u8);

impl SensorStatus {
    /// The sensor delivered at least one valid sample since the previous frame.
    pub const FRESH: u8 = 1;
    /// A sample since the previous frame was at full scale (accelerometer or gyroscope).
    pub const SATURATED: u8 = 2;
    /// The magnetometer reading is being rejected as disturbed.
    pub const MAG_DISTURBED: u8 = 4;
    /// The sensor has failed or is absent (no sample for longer than the hold-off).
    pub const FAILED: u8 = 8;

    pub fn has(self, bit: u8) -> bool {
        self.0 & bit != 0
    }
}

/// Frame-level flags.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameFlags(pub u8);

impl FrameFlags {
    /// N-pose calibration done: orientations are segment-to-world; otherwise sensor-to-earth.
    pub const CALIBRATED: u8 = 1;
    /// At least one frame time was skipped before this one (a gap in the samples).
    pub const AFTER_GAP: u8 = 2;

    pub fn has(self, bit: u8) -> bool {
        self.0 & bit != 0
    }
}

/// A 240 Hz segment frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SegmentFrame {
    pub t: Instant,
    pub flags: FrameFlags,
    pub segments: [SegmentState; SEGMENT_COUNT],
    /// Pelvis position in the world frame, m (NaN: not tracked).
    pub pelvis_position: Vector<World>,
    /// Right foot (0) and left foot (1).
    pub feet: [FootLoad; 2],
    pub sensors: [SensorStatus; SEGMENT_COUNT],
}

/// Sent once after boot and on request: what the hub is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DeviceInfo {
    pub firmware_version: heapless::String<24>,
    pub board: heapless::String<16>,
    pub protocol_version: u8,
    pub sample_rate_hz: u16,
    pub frame_rate_hz: u16,
    pub body: BodyDimensions,
    /// Bit `i`: sensor `i` answered at start-up.
    pub sensors_present: u32,
}

/// Health and counters, sent once a second while streaming and in reply to `Ping`.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Status {
    pub t_us: u64,
    pub streaming: bool,
    pub calibrated: bool,
    /// Sample sets ingested.
    pub sample_sets: u32,
    /// Frames sent.
    pub frames: u32,
    /// Frame times skipped because no samples arrived for them.
    pub frames_skipped: u32,
    /// Samples rejected per sensor (absent, non-finite, or out of order).
    pub sensor_errors: [u16; SEGMENT_COUNT],
    /// Failed bus transfers per sensor (reported by the sensor drivers; 0 without a bus).
    pub bus_errors: [u16; SEGMENT_COUNT],
    /// Other sensor faults the drivers detected, per sensor: lost (unplugged, no answer),
    /// wrong part, FIFO overflow, corrupt packet, stuck output.
    pub sensor_faults: [u16; SEGMENT_COUNT],
    /// Successful re-initialisations of a failed sensor, per sensor.
    pub sensor_reinits: [u16; SEGMENT_COUNT],
    pub commands: u16,
    pub commands_rejected: u16,
    /// Supply voltage in mV, 0 when the board cannot measure it.
    pub supply_mv: u16,
}

/// Hub → host.
// Frames dominate the stream, and without an allocator there is nothing to box them in.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum HubMessage {
    DeviceInfo(DeviceInfo),
    Frame(SegmentFrame),
    Status(Status),
    Pong { token: u32 },
}

/// Host → hub.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub enum HostMessage {
    /// Start streaming frames.
    Start,
    /// Stop streaming.
    Stop,
    /// The subject stands in N-pose from hub time `start_us` for `window_us`: calibrate on it.
    /// A start in the past means "now".
    Calibrate {
        start_us: u64,
        window_us: u32,
    },
    SetBodyDimensions(BodyDimensions),
    /// Asks for a `Pong` with the same token (and a `Status`).
    Ping {
        token: u32,
    },
}

// ---- wire form ----

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct WireSegment {
    q: PackedQuat,
    w: [Fx16; 3],
    a: [Fx16; 3],
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct WireFoot {
    force: [Fx16; 3],
    cop: [Fx16; 2],
    free_moment: Fx16,
    contact: u8,
}

#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub(crate) struct WireFrame {
    t_us: Fxu64,
    flags: u8,
    segments: [WireSegment; SEGMENT_COUNT],
    pelvis: [Fx32; 3],
    feet: [WireFoot; 2],
    /// Two sensors per byte, sensor `2k` in the low nibble.
    sensors: [u8; SEGMENT_COUNT.div_ceil(2)],
}

#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub(crate) enum HubWire {
    DeviceInfo(DeviceInfo),
    Frame(WireFrame),
    Status(Status),
    Pong { token: u32 },
}

/// [`HubWire`] by reference, for encoding: the same variants in the same order, so the same
/// bytes, without copying a frame (or cloning the strings) on the way.
#[derive(Serialize)]
pub(crate) enum HubWireRef<'a> {
    DeviceInfo(&'a DeviceInfo),
    // Never built: `frame_body` writes its bytes; here for the variants' indices.
    #[allow(dead_code)]
    Frame(&'a WireFrame),
    Status(&'a Status),
    Pong {
        token: u32,
    },
}

use resolution as res;

/// Postcard's tag of [`HubWireRef::Frame`]: its variant index as a varint, one byte below 128.
const FRAME_VARIANT: u8 = 1;
/// The bytes of a frame's body (tag included): every field has a fixed size.
pub(crate) const FRAME_BODY: usize =
    1 + 8 + 1 + SEGMENT_COUNT * 18 + 3 * 4 + 2 * 13 + SEGMENT_COUNT.div_ceil(2);

/// A segment frame's body in `buf`, the bytes postcard gives for `HubWireRef::Frame` (tested),
/// quantised straight into place: the hub sends 240 a second, and serde's generic path costs it
/// some 7 000 instructions a frame against a few hundred.
pub(crate) fn frame_body(f: &SegmentFrame, buf: &mut [u8]) -> Result<usize, EncodeError> {
    let out: &mut [u8; FRAME_BODY] = buf
        .get_mut(..FRAME_BODY)
        .and_then(|b| b.try_into().ok())
        .ok_or(EncodeError::BufferTooSmall)?;
    // Constant offsets into fixed-size chunks: the compiler checks them, the hub does not.
    #[inline(always)]
    fn put(dst: &mut [u8], at: usize, v: Fx16) {
        dst[at..at + 2].copy_from_slice(&v.0.to_le_bytes());
    }
    #[inline(always)]
    fn put3(dst: &mut [u8], at: usize, v: [Fx16; 3]) {
        put(dst, at, v[0]);
        put(dst, at + 2, v[1]);
        put(dst, at + 4, v[2]);
    }
    let (head, rest) = out.split_at_mut(10);
    head[0] = FRAME_VARIANT;
    head[1..9].copy_from_slice(&f.t.micros.to_le_bytes());
    head[9] = f.flags.0;
    let (segments, rest) = rest.split_at_mut(SEGMENT_COUNT * 18);
    for (d, s) in segments.as_chunks_mut::<18>().0.iter_mut().zip(&f.segments) {
        d[0..6].copy_from_slice(&PackedQuat::pack(s.orientation.q).0);
        put3(
            d,
            6,
            q16x3(s.angular_velocity.to_array(), res::ANGULAR_VELOCITY),
        );
        put3(d, 12, q16x3(s.acceleration.to_array(), res::ACCELERATION));
    }
    let (pelvis, rest) = rest.split_at_mut(12);
    let p = f.pelvis_position.v;
    for (d, x) in pelvis
        .as_chunks_mut::<4>()
        .0
        .iter_mut()
        .zip([p.x, p.y, p.z])
    {
        *d = q32(x, res::POSITION).0.to_le_bytes();
    }
    let (feet, sensors) = rest.split_at_mut(2 * 13);
    for (d, foot) in feet.as_chunks_mut::<13>().0.iter_mut().zip(&f.feet) {
        put3(d, 0, q16x3(foot.force.to_array(), res::FORCE));
        put(d, 6, q16(foot.cop[0], res::COP));
        put(d, 8, q16(foot.cop[1], res::COP));
        put(d, 10, q16(foot.free_moment, res::FREE_MOMENT));
        d[12] = foot.contact as u8;
    }
    // Two sensors a byte, the even one in the low nibble (the last byte: one sensor).
    for (k, d) in sensors.iter_mut().enumerate() {
        let lo = f.sensors[2 * k].0 & 0x0f;
        let hi = f.sensors.get(2 * k + 1).map_or(0, |s| s.0 & 0x0f);
        *d = lo | hi << 4;
    }
    Ok(FRAME_BODY)
}

impl WireFrame {
    /// The frame's wire form, as [`frame_body`] writes it (the tests compare them).
    #[cfg(test)]
    pub(crate) fn from_frame(f: &SegmentFrame) -> WireFrame {
        let mut w = WireFrame {
            t_us: Fxu64(f.t.micros),
            flags: f.flags.0,
            pelvis: [
                q32(f.pelvis_position.v.x, res::POSITION),
                q32(f.pelvis_position.v.y, res::POSITION),
                q32(f.pelvis_position.v.z, res::POSITION),
            ],
            ..Default::default()
        };
        for (ws, s) in w.segments.iter_mut().zip(f.segments.iter()) {
            *ws = WireSegment {
                q: PackedQuat::pack(s.orientation.q),
                w: q16x3(s.angular_velocity.to_array(), res::ANGULAR_VELOCITY),
                a: q16x3(s.acceleration.to_array(), res::ACCELERATION),
            };
        }
        for (wf, foot) in w.feet.iter_mut().zip(f.feet.iter()) {
            *wf = WireFoot {
                force: q16x3(foot.force.to_array(), res::FORCE),
                cop: [q16(foot.cop[0], res::COP), q16(foot.cop[1], res::COP)],
                free_moment: q16(foot.free_moment, res::FREE_MOMENT),
                contact: foot.contact as u8,
            };
        }
        for (i, s) in f.sensors.iter().enumerate() {
            w.sensors[i / 2] |= (s.0 & 0x0f) << (4 * (i % 2));
        }
        w
    }

    pub(crate) fn to_frame(self) -> SegmentFrame {
        let mut f = SegmentFrame {
            t: Instant::from_micros(self.t_us.0),
            flags: FrameFlags(self.flags),
            pelvis_position: Vector::new(
                dq32(self.pelvis[0], res::POSITION),
                dq32(self.pelvis[1], res::POSITION),
                dq32(self.pelvis[2], res::POSITION),
            ),
            ..Default::default()
        };
        for (s, ws) in f.segments.iter_mut().zip(self.segments.iter()) {
            *s = SegmentState {
                orientation: Rotation::from_quat_unchecked(ws.q.unpack()),
                angular_velocity: Vector::from_array(dq16x3(ws.w, res::ANGULAR_VELOCITY)),
                acceleration: Vector::from_array(dq16x3(ws.a, res::ACCELERATION)),
            };
        }
        for (foot, wf) in f.feet.iter_mut().zip(self.feet.iter()) {
            *foot = FootLoad {
                force: Vector::from_array(dq16x3(wf.force, res::FORCE)),
                cop: [dq16(wf.cop[0], res::COP), dq16(wf.cop[1], res::COP)],
                free_moment: dq16(wf.free_moment, res::FREE_MOMENT),
                contact: Contact::from_u8(wf.contact),
            };
        }
        for (i, s) in f.sensors.iter_mut().enumerate() {
            *s = SensorStatus((self.sensors[i / 2] >> (4 * (i % 2))) & 0x0f);
        }
        f
    }
}

impl HubMessage {
    /// The message's wire body into `buf` (postcard); its length.
    /// The message's body: postcard of its wire form (frames written by [`frame_body`], to the
    /// same bytes).
    pub(crate) fn encode_wire(&self, buf: &mut [u8]) -> Result<usize, EncodeError> {
        let wire = match self {
            HubMessage::DeviceInfo(d) => HubWireRef::DeviceInfo(d),
            HubMessage::Frame(f) => return frame_body(f, buf),
            HubMessage::Status(s) => HubWireRef::Status(s),
            HubMessage::Pong { token } => HubWireRef::Pong { token: *token },
        };
        super::postcard_body(&wire, buf)
    }
    #[cfg(test)]
    pub(crate) fn to_wire(&self) -> HubWire {
        match self {
            HubMessage::DeviceInfo(d) => HubWire::DeviceInfo(d.clone()),
            HubMessage::Frame(f) => HubWire::Frame(WireFrame::from_frame(f)),
            HubMessage::Status(s) => HubWire::Status(s.clone()),
            HubMessage::Pong { token } => HubWire::Pong { token: *token },
        }
    }
    pub(crate) fn from_wire(w: HubWire) -> HubMessage {
        match w {
            HubWire::DeviceInfo(d) => HubMessage::DeviceInfo(d),
            HubWire::Frame(f) => HubMessage::Frame(f.to_frame()),
            HubWire::Status(s) => HubMessage::Status(s),
            HubWire::Pong { token } => HubMessage::Pong { token },
        }
    }
}
