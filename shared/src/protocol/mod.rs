//! Wire protocol v1: postcard messages in COBS frames with a CRC-32, a schema key and a
//! sequence number.
//!
//! A frame on the wire is `COBS(payload ‖ crc32(payload)) ‖ 0x00`, where
//! `payload = key (u16 LE) ‖ seq (u32 LE) ‖ postcard(message)`. Each direction (hub → host,
//! host → hub, and the simulator's sensor link) is a [`Channel`] with its own schema key, so a
//! peer speaking another schema or another channel is reported, never mis-parsed. Sequence numbers
//! count every message of a channel from 0; the [`Decoder`] counts gaps as lost frames.
//!
//! Layers, as in smoltcp: [`quantize`] (fixed-size wire integers), [`messages`] (what is said),
//! this module (framing and the streaming decoder), [`link`] (ready-made samples from the
//! simulator), [`bus`] (the QEMU board's SPI tunnel to the simulated sensors); these two, the
//! QEMU harness's channels, only with the feature `qemu-harness`.

#[cfg(feature = "qemu-harness")]
pub mod bus;
#[cfg(feature = "qemu-harness")]
pub mod link;
pub mod messages;
pub mod quantize;

pub use messages::{
    resolution, Contact, DeviceInfo, FootLoad, FrameFlags, HostMessage, HubMessage, SegmentFrame,
    SegmentState, SensorStatus, Status,
};

use crc::{Crc, CRC_32_ISO_HDLC};

/// Protocol version carried in `DeviceInfo`.
pub const PROTOCOL_VERSION: u8 = 1;

/// Largest payload (key, sequence number and message, before CRC and COBS) of any channel.
pub const MAX_PAYLOAD: usize = 1024;
/// Largest frame on the wire for a payload of [`MAX_PAYLOAD`] bytes.
pub const MAX_WIRE: usize = cobs::max_encoding_length(MAX_PAYLOAD + 4) + 1;

const HEADER: usize = 6;
const CRC_LEN: usize = 4;
const CRC32: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// The wire size of a segment frame: every field is fixed-size, so this is exact before COBS.
pub const SEGMENT_FRAME_PAYLOAD: usize = HEADER + messages::FRAME_BODY;
/// The most bytes a segment frame takes on the wire, COBS overhead and delimiter included.
pub const SEGMENT_FRAME_MAX_WIRE: usize =
    cobs::max_encoding_length(SEGMENT_FRAME_PAYLOAD + CRC_LEN) + 1;
const _: () = assert!(
    SEGMENT_FRAME_MAX_WIRE <= 384,
    "a segment frame must fit 384 bytes"
);

/// FNV-1a over a text, folded to 16 bits: the schema key of a channel's layout description.
pub const fn schema_key(text: &str) -> u16 {
    let b = text.as_bytes();
    let mut h: u32 = 0x811c_9dc5;
    let mut i = 0;
    while i < b.len() {
        h ^= b[i] as u32;
        h = h.wrapping_mul(0x0100_0193);
        i += 1;
    }
    ((h >> 16) ^ (h & 0xffff)) as u16
}

/// A direction of the protocol: its schema key and how its messages map to postcard.
pub trait Channel: Sized {
    /// Schema key; change the layout text and the key changes.
    const KEY: u16;
    fn encode_body(&self, buf: &mut [u8]) -> Result<usize, EncodeError>;
    fn decode_body(buf: &[u8]) -> Result<Self, postcard::Error>;
}

impl Channel for HubMessage {
    const KEY: u16 = schema_key(
        "stride hub->host v1: DeviceInfo{fw str24,board str16,proto u8,sample u16,frame u16,\
         body{h f32,m f32},present u32} | Frame{t u64le,flags u8,17x{quat smallest3 6B,\
         w 3xi16le 0.1deg/s,a 3xi16le 5mm/s2},pelvis 3xi32le 0.1mm,2x{F 3xi16le 0.5N,\
         cop 2xi16le 1mm,Mfree i16le 0.01Nm,contact u8},status 9B nibbles} | Status{t u64,\
         streaming,calibrated,sets u32,frames u32,skipped u32,errors 17xu16,\
         bus errors 17xu16,faults 17xu16,reinits 17xu16,cmds u16,\
         rejected u16,supply u16} | Pong{token u32}",
    );
    fn encode_body(&self, buf: &mut [u8]) -> Result<usize, EncodeError> {
        self.encode_wire(buf)
    }
    fn decode_body(buf: &[u8]) -> Result<Self, postcard::Error> {
        postcard::from_bytes(buf).map(HubMessage::from_wire)
    }
}

impl Channel for HostMessage {
    const KEY: u16 = schema_key(
        "stride host->hub v1: Start | Stop | Calibrate{start u64,window u32} | \
         SetBodyDimensions{h f32,m f32} | Ping{token u32}",
    );
    fn encode_body(&self, buf: &mut [u8]) -> Result<usize, EncodeError> {
        postcard_body(self, buf)
    }
    fn decode_body(buf: &[u8]) -> Result<Self, postcard::Error> {
        postcard::from_bytes(buf)
    }
}

/// A channel message's body as postcard bytes in `buf`; its length.
pub(crate) fn postcard_body<T: serde::Serialize>(
    msg: &T,
    buf: &mut [u8],
) -> Result<usize, EncodeError> {
    postcard::to_slice(msg, buf)
        .map(|s| s.len())
        .map_err(|_| EncodeError::BufferTooSmall)
}

/// Why a message could not be encoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EncodeError {
    /// The output (or the scratch payload) buffer is too small.
    BufferTooSmall,
}

impl core::fmt::Display for EncodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EncodeError::BufferTooSmall => f.write_str("output buffer too small for the frame"),
        }
    }
}

/// Encodes `msg` with sequence number `seq` into `out` as one complete wire frame (delimiter
/// included). Returns the number of bytes written.
pub fn encode<M: Channel>(msg: &M, seq: u32, out: &mut [u8]) -> Result<usize, EncodeError> {
    let mut payload = [0u8; MAX_PAYLOAD + CRC_LEN];
    frame_wire(M::KEY, seq, &mut payload, out, |body| msg.encode_body(body))
}

/// The sender's buffers, kept between messages: a hub sending 240 frames a second would
/// otherwise clear two kilobytes of stack for each.
pub struct Encoder {
    payload: [u8; MAX_PAYLOAD + CRC_LEN],
    wire: [u8; MAX_WIRE],
}

impl Default for Encoder {
    fn default() -> Self {
        Encoder::new()
    }
}

impl Encoder {
    pub const fn new() -> Self {
        Encoder {
            payload: [0; MAX_PAYLOAD + CRC_LEN],
            wire: [0; MAX_WIRE],
        }
    }

    /// [`encode`] into the encoder's buffer: the wire bytes.
    pub fn encode<M: Channel>(&mut self, msg: &M, seq: u32) -> Result<&[u8], EncodeError> {
        let n = frame_wire(M::KEY, seq, &mut self.payload, &mut self.wire, |body| {
            msg.encode_body(body)
        })?;
        Ok(&self.wire[..n])
    }

    /// The bytes of `HubMessage::Frame(*frame)`, without moving the frame into a message.
    pub fn encode_frame(&mut self, frame: &SegmentFrame, seq: u32) -> Result<&[u8], EncodeError> {
        // Built where it goes: the payload and CRC one byte into the wire buffer, then COBS in
        // place (the general path copies it out and back only for a block of 254 non-zero bytes).
        const LEN: usize = SEGMENT_FRAME_PAYLOAD + CRC_LEN;
        let wire: &mut [u8; LEN + 2] = (&mut self.wire[..LEN + 2])
            .try_into()
            .map_err(|_| EncodeError::BufferTooSmall)?;
        wire[1..3].copy_from_slice(&HubMessage::KEY.to_le_bytes());
        wire[3..7].copy_from_slice(&seq.to_le_bytes());
        messages::frame_body(frame, &mut wire[1 + HEADER..1 + SEGMENT_FRAME_PAYLOAD])?;
        let crc = CRC32.checksum(&wire[1..1 + SEGMENT_FRAME_PAYLOAD]);
        wire[1 + SEGMENT_FRAME_PAYLOAD..1 + LEN].copy_from_slice(&crc.to_le_bytes());
        let n = cobs_in_place(&mut self.wire, LEN, &mut self.payload);
        self.wire[n] = 0;
        Ok(&self.wire[..n + 1])
    }
}

/// COBS of `buf[1..=len]` into `buf` (which holds `cobs::max_encoding_length(len)` bytes,
/// `buf[0]` free); the encoded length. The same bytes as [`cobs_encode`] (tested). While no
/// block is full (254 non-zero bytes in a row), each zero becomes the distance to the next and
/// `buf[0]` the distance to the first: nothing moves, one pass of a compare a byte. A full
/// block needs an extra code byte: the zeros are put back and the data goes through `scratch`.
fn cobs_in_place(buf: &mut [u8], len: usize, scratch: &mut [u8]) -> usize {
    let (Some(data), Some(copy)) = (buf.get_mut(..len + 1), scratch.get_mut(..len)) else {
        return 0;
    };
    // The position of the code byte of the open block (0, or the zero that ended the last).
    let mut code_at = 0;
    let mut full = false;
    for j in 1..len + 1 {
        if data[j] == 0 {
            let d = j - code_at;
            if d > 254 {
                full = true;
                break;
            }
            data[code_at] = d as u8;
            code_at = j;
        }
    }
    let d = len + 1 - code_at;
    if !full && d <= 254 {
        data[code_at] = d as u8;
        return len + 1;
    }
    // Undo: follow the codes from buf[0] to the open block, zeroing each (buf[code_at] is still
    // the data's zero).
    let mut at = 0;
    while at < code_at {
        let next = at + usize::from(data[at]);
        if at > 0 {
            data[at] = 0;
        }
        at = next;
    }
    copy.copy_from_slice(&data[1..]);
    cobs_encode(copy, buf)
}

/// Header, the body `write_body` puts in, CRC, COBS and the delimiter: `payload` is scratch,
/// the wire frame goes to `out`; its length.
fn frame_wire(
    key: u16,
    seq: u32,
    payload: &mut [u8; MAX_PAYLOAD + CRC_LEN],
    out: &mut [u8],
    write_body: impl FnOnce(&mut [u8]) -> Result<usize, EncodeError>,
) -> Result<usize, EncodeError> {
    payload[0..2].copy_from_slice(&key.to_le_bytes());
    payload[2..6].copy_from_slice(&seq.to_le_bytes());
    let body = write_body(&mut payload[HEADER..MAX_PAYLOAD])?;
    let n = HEADER + body;
    let crc = CRC32.checksum(&payload[..n]);
    payload[n..n + CRC_LEN].copy_from_slice(&crc.to_le_bytes());
    let len = n + CRC_LEN;
    if out.len() < cobs::max_encoding_length(len) + 1 {
        return Err(EncodeError::BufferTooSmall);
    }
    let written = cobs_encode(&payload[..len], out);
    out[written] = 0;
    Ok(written + 1)
}

/// COBS-encodes `src` into `out`, which holds at least `cobs::max_encoding_length(src.len())`
/// bytes; the length written. The same bytes as `cobs::encode` (tested), whose byte-at-a-time
/// state machine costs the hub some 15 instructions a byte, three times this loop.
fn cobs_encode(src: &[u8], out: &mut [u8]) -> usize {
    // Each block: a code byte (1 + the non-zero bytes after it), then those bytes; a zero in
    // the input ends a block, and so does a run of 254 non-zero bytes.
    let mut code_at = 0;
    let mut code = 1u8;
    let mut w = 1;
    // The open block follows a full one: at the end of the input it is not written (no zero
    // follows a full block).
    let mut after_full = false;
    for &b in src {
        if b != 0 {
            out[w] = b;
            w += 1;
            code += 1;
            if code != 0xFF {
                continue;
            }
        }
        after_full = code == 0xFF;
        out[code_at] = code;
        code_at = w;
        w += 1;
        code = 1;
    }
    if code == 1 && after_full {
        return w - 1;
    }
    out[code_at] = code;
    w
}

/// Why a delimited frame was rejected.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// Longer than the decoder's buffer before a delimiter came.
    TooLong,
    /// Not valid COBS.
    Cobs,
    /// Shorter than a header and CRC.
    TooShort,
    /// The CRC does not match.
    Crc,
    /// A valid frame of another schema (another version, or another channel).
    SchemaMismatch { found: u16, expected: u16 },
    /// CRC and key are right but the message does not parse: a bug on one side.
    Malformed,
}

/// A rejected frame and where in the stream it ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct DecodeError {
    pub kind: FrameError,
    /// Byte offset in the stream of the delimiter that ended the frame.
    pub offset: u64,
}

impl core::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let at = self.offset;
        match self.kind {
            FrameError::TooLong => {
                write!(f, "frame ending at byte {at} is too long (no delimiter)")
            }
            FrameError::Cobs => write!(f, "frame ending at byte {at} is not valid COBS"),
            FrameError::TooShort => write!(f, "frame ending at byte {at} is too short"),
            FrameError::Crc => write!(f, "frame ending at byte {at} fails its CRC"),
            FrameError::SchemaMismatch { found, expected } => write!(
                f,
                "frame ending at byte {at} has schema key {found:#06x}, expected {expected:#06x}: \
                 the peer speaks another protocol version"
            ),
            FrameError::Malformed => write!(
                f,
                "frame ending at byte {at} has a valid CRC but does not parse"
            ),
        }
    }
}

/// A good message with its sequence number, and where that number put it.
#[derive(Clone, Debug, PartialEq)]
pub struct Received<M> {
    pub seq: u32,
    pub msg: M,
    pub arrival: Arrival,
}

/// Where a good message's sequence number put it in the channel's sequence.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Arrival {
    /// The first message seen, or the one after the last.
    InOrder,
    /// After a jump forward: `lost` messages never arrived (the numbers skipped, less the
    /// damaged frames rejected since the last good message, which arrived but were unreadable).
    AfterGap { lost: u32 },
    /// Sequence number 0 after others: the peer restarted.
    Restart,
    /// A number at or before one already seen: a duplicate, or a message overtaken. Receivers
    /// drop it (counted as `out_of_order`).
    Behind,
}

/// What a decoder has seen so far. Every byte and frame is accounted for.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DecoderStats {
    /// Bytes fed.
    pub bytes: u64,
    /// Messages decoded.
    pub ok: u64,
    /// Messages that never arrived: sequence numbers skipped, less the damaged frames rejected
    /// in the gap (those arrived, and are counted once, as `corrupt` or `malformed`).
    pub lost: u64,
    /// Delimited frames rejected as damaged (COBS, length or CRC).
    pub corrupt: u64,
    /// Frames of another schema.
    pub schema_mismatch: u64,
    /// Frames with a good CRC that did not parse.
    pub malformed: u64,
    /// Messages whose sequence number went backwards (duplicates or reordering).
    pub out_of_order: u64,
    /// Times the peer restarted its sequence at 0.
    pub restarts: u64,
}

/// Streaming decoder for one channel, with an `N`-byte frame buffer and no allocation.
pub struct Decoder<M, const N: usize = MAX_WIRE> {
    buf: [u8; N],
    len: usize,
    overflow: bool,
    next_seq: Option<u32>,
    stats: DecoderStats,
    /// Damaged frames (corrupt or malformed) rejected since the last good message: they hold
    /// the numbers a gap skips.
    damaged_since_good: u64,
    _m: core::marker::PhantomData<M>,
}

impl<M: Channel, const N: usize> Default for Decoder<M, N> {
    fn default() -> Self {
        Self::new()
    }
}

impl<M: Channel, const N: usize> Decoder<M, N> {
    pub const fn new() -> Self {
        Decoder {
            buf: [0; N],
            len: 0,
            overflow: false,
            next_seq: None,
            stats: DecoderStats {
                bytes: 0,
                ok: 0,
                lost: 0,
                corrupt: 0,
                schema_mismatch: 0,
                malformed: 0,
                out_of_order: 0,
                restarts: 0,
            },
            damaged_since_good: 0,
            _m: core::marker::PhantomData,
        }
    }

    pub fn stats(&self) -> DecoderStats {
        self.stats
    }

    /// Bytes buffered of a frame not yet delimited (a truncated tail, at the end of a stream).
    pub fn pending(&self) -> usize {
        self.len
    }

    /// Feeds one byte; a delimiter completes a frame and gives its result.
    pub fn feed(&mut self, byte: u8) -> Option<Result<Received<M>, DecodeError>> {
        let offset = self.stats.bytes;
        self.stats.bytes += 1;
        if byte != 0 {
            if self.len < N {
                self.buf[self.len] = byte;
                self.len += 1;
            } else {
                self.overflow = true;
            }
            return None;
        }
        if self.len == 0 && !self.overflow {
            return None; // idle delimiter
        }
        let result = self.finish().map_err(|kind| DecodeError { kind, offset });
        match &result {
            Err(DecodeError {
                kind: FrameError::SchemaMismatch { .. },
                ..
            }) => self.stats.schema_mismatch += 1,
            Err(DecodeError {
                kind: FrameError::Malformed,
                ..
            }) => {
                self.stats.malformed += 1;
                self.damaged_since_good += 1;
            }
            Err(_) => {
                self.stats.corrupt += 1;
                self.damaged_since_good += 1;
            }
            Ok(_) => self.stats.ok += 1,
        }
        let result = result.map(|mut r| {
            r.arrival = self.account_seq(r.seq);
            r
        });
        self.len = 0;
        self.overflow = false;
        Some(result)
    }

    /// Feeds a slice, handing each completed frame's result to `f`.
    pub fn feed_slice(
        &mut self,
        bytes: &[u8],
        mut f: impl FnMut(Result<Received<M>, DecodeError>),
    ) {
        for &b in bytes {
            if let Some(r) = self.feed(b) {
                f(r);
            }
        }
    }

    fn finish(&mut self) -> Result<Received<M>, FrameError> {
        if self.overflow {
            return Err(FrameError::TooLong);
        }
        let n = cobs::decode_in_place(&mut self.buf[..self.len]).map_err(|_| FrameError::Cobs)?;
        if n < HEADER + CRC_LEN {
            return Err(FrameError::TooShort);
        }
        let (payload, crc) = self.buf[..n].split_at(n - CRC_LEN);
        let crc = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
        if CRC32.checksum(payload) != crc {
            return Err(FrameError::Crc);
        }
        let key = u16::from_le_bytes([payload[0], payload[1]]);
        if key != M::KEY {
            return Err(FrameError::SchemaMismatch {
                found: key,
                expected: M::KEY,
            });
        }
        let seq = u32::from_le_bytes([payload[2], payload[3], payload[4], payload[5]]);
        let msg = M::decode_body(&payload[HEADER..]).map_err(|_| FrameError::Malformed)?;
        Ok(Received {
            seq,
            msg,
            arrival: Arrival::InOrder,
        })
    }

    fn account_seq(&mut self, seq: u32) -> Arrival {
        let damaged = core::mem::take(&mut self.damaged_since_good);
        let mut arrival = Arrival::InOrder;
        if let Some(expected) = self.next_seq {
            let gap = seq.wrapping_sub(expected);
            if seq == 0 && expected != 0 {
                self.stats.restarts += 1;
                arrival = Arrival::Restart;
            } else if gap >= 1 << 31 {
                self.stats.out_of_order += 1;
                return Arrival::Behind; // keep expecting the newer number
            } else if gap > 0 {
                let lost = (gap as u64).saturating_sub(damaged);
                self.stats.lost += lost;
                arrival = Arrival::AfterGap { lost: lost as u32 };
            }
        } else if seq != 0 {
            // Joined a running stream: what came before was not ours to lose.
        }
        self.next_seq = Some(seq.wrapping_add(1));
        arrival
    }
}

#[cfg(test)]
mod tests;
