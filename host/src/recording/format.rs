//! The file layout: the header ([`Header`]), the record tags ([`Tag`]) and their limits, index
//! entries, and how a record is framed (tag, length, body, CRC-32).

use crc::{Crc, CRC_32_ISO_HDLC};
use std::path::Path;
use stride_core::protocol::{Channel, HostMessage, HubMessage, PROTOCOL_VERSION};

use super::RecordingError;

/// This layout's version.
pub const FORMAT_VERSION: u16 = 1;
pub const MAGIC: [u8; 8] = *b"STRIDREC";
pub const HEADER_LEN: usize = 20;
/// Segment frames per index record (one second at 240 Hz).
pub const INDEX_EVERY: usize = 240;
/// Bytes of one `WIRE` record's stream data at most: a run without a delimiter is cut here (the
/// decoder rejects anything this long as too long anyway).
pub const MAX_WIRE_BYTES: usize = 4096;
/// The largest record body any tag may have; anything longer is damage.
pub(super) const MAX_BODY: usize = 1 << 16;

pub(super) const CRC32: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// Record tags.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Tag {
    Wire = 1,
    Sent = 2,
    Index = 3,
    Note = 4,
    End = 5,
}

impl Tag {
    pub(super) fn from_u8(b: u8) -> Option<Tag> {
        Some(match b {
            1 => Tag::Wire,
            2 => Tag::Sent,
            3 => Tag::Index,
            4 => Tag::Note,
            5 => Tag::End,
            _ => return None,
        })
    }
    pub(super) fn max_body(self) -> usize {
        match self {
            Tag::Wire | Tag::Sent => 8 + MAX_WIRE_BYTES,
            Tag::Index => 8 + 20 * INDEX_EVERY * 2,
            Tag::Note => MAX_BODY,
            Tag::End => 8,
        }
    }
}

/// Where a segment frame's `WIRE` record is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct IndexEntry {
    /// Byte offset of the record in the file.
    pub offset: u64,
    pub seq: u32,
    /// The frame's hub time, µs.
    pub t_us: u64,
}

/// The file header.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Header {
    pub format: u16,
    pub protocol: u8,
    pub hub_key: u16,
    pub host_key: u16,
}

impl Header {
    /// This stride's header.
    pub fn current() -> Header {
        Header {
            format: FORMAT_VERSION,
            protocol: PROTOCOL_VERSION,
            hub_key: HubMessage::KEY,
            host_key: HostMessage::KEY,
        }
    }

    pub fn to_bytes(self) -> [u8; HEADER_LEN] {
        let mut b = [0u8; HEADER_LEN];
        b[..8].copy_from_slice(&MAGIC);
        b[8..10].copy_from_slice(&self.format.to_le_bytes());
        b[10] = self.protocol;
        b[12..14].copy_from_slice(&self.hub_key.to_le_bytes());
        b[14..16].copy_from_slice(&self.host_key.to_le_bytes());
        let crc = CRC32.checksum(&b[..16]);
        b[16..20].copy_from_slice(&crc.to_le_bytes());
        b
    }

    /// Parses and checks a header against what this stride reads.
    pub fn parse(b: &[u8], path: &Path) -> Result<Header, RecordingError> {
        let path = path.to_path_buf();
        if b.len() < 8 || b[..8] != MAGIC {
            return Err(RecordingError::NotARecording { path });
        }
        if b.len() < HEADER_LEN || CRC32.checksum(&b[..16]) != le32(&b[16..20]) {
            return Err(RecordingError::DamagedHeader { path });
        }
        let h = Header {
            format: u16::from_le_bytes([b[8], b[9]]),
            protocol: b[10],
            hub_key: u16::from_le_bytes([b[12], b[13]]),
            host_key: u16::from_le_bytes([b[14], b[15]]),
        };
        if h.format > FORMAT_VERSION {
            return Err(RecordingError::NewerFormat {
                path,
                found: h.format,
                supported: FORMAT_VERSION,
            });
        }
        if h.protocol > PROTOCOL_VERSION {
            return Err(RecordingError::NewerProtocol {
                path,
                found: h.protocol,
                supported: PROTOCOL_VERSION,
            });
        }
        if h.hub_key != HubMessage::KEY {
            return Err(RecordingError::OtherSchema {
                path,
                protocol: h.protocol,
                found: h.hub_key,
                expected: HubMessage::KEY,
            });
        }
        Ok(h)
    }
}

pub(super) fn le32(b: &[u8]) -> u32 {
    u32::from_le_bytes([b[0], b[1], b[2], b[3]])
}
pub(super) fn le64(b: &[u8]) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[..8]);
    u64::from_le_bytes(a)
}

/// Appends one record to `out`.
pub(super) fn push_record(out: &mut Vec<u8>, tag: Tag, body: &[u8]) {
    let start = out.len();
    out.push(tag as u8);
    out.extend_from_slice(&(body.len() as u32).to_le_bytes());
    out.extend_from_slice(body);
    let crc = CRC32.checksum(&out[start..]);
    out.extend_from_slice(&crc.to_le_bytes());
}

pub(super) fn timed_body(host_us: u64, bytes: &[u8]) -> Vec<u8> {
    let mut b = Vec::with_capacity(8 + bytes.len());
    b.extend_from_slice(&host_us.to_le_bytes());
    b.extend_from_slice(bytes);
    b
}
