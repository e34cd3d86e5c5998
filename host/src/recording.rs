//! Recordings: the hub's byte stream exactly as it arrived, in self-checking records that survive
//! a cut cable, a full disk or a kill.
//!
//! ```text
//! header   "STRIDREC" | format u16 LE | protocol u8 | 0 u8 | hub key u16 LE | host key u16 LE | crc32 u32 LE
//! record   tag u8 | len u32 LE | body (len bytes) | crc32(tag ‖ len ‖ body) u32 LE
//! ```
//! Records (all integers little-endian, times the recorder's clock in µs since it started):
//! - `WIRE` (1): `host_us u64 ‖ bytes`: hub → host bytes as received, up to and including one
//!   frame delimiter (the last record of a stream that ended mid-frame has none). Concatenating
//!   every `WIRE` record gives the received stream byte for byte, garbage and damaged frames
//!   included, so decoding a recording reproduces what the live decoder saw.
//! - `SENT` (2): `host_us u64 ‖ bytes`: a host → hub wire frame the recorder sent.
//! - `INDEX` (3): `previous index offset u64 (u64::MAX: none) ‖ n × (offset u64, seq u32, t_us u64)`:
//!   where each segment frame's `WIRE` record starts, written every [`INDEX_EVERY`] frames.
//! - `NOTE` (4): `host_us u64 ‖ UTF-8 text` (where the data came from, what was done).
//! - `END` (5): `host_us u64`: the recorder closed the file.
//!
//! Every write appends whole records with one `write` call, so a file cut at any byte is a valid
//! recording followed by at most one partial record: the reader reports that tail (its offset and
//! length) and keeps everything before it. A damaged record in the middle (a bad sector) is
//! skipped up to the next record whose CRC holds, and reported. The file is readable while it
//! grows: the record being written is just a partial tail.
//!
//! Versions: `format` is this layout's version; `protocol` and the keys are the wire protocol's.
//! A reader refuses a newer format or protocol with the version it would need.

use crate::stream::{Decoded, StreamDecoder};
use crc::{Crc, CRC_32_ISO_HDLC};
use std::io::{Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use stride_core::protocol::{
    Channel, DecodeError, Decoder, DecoderStats, HostMessage, HubMessage, Received,
    PROTOCOL_VERSION,
};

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
const MAX_BODY: usize = 1 << 16;

const CRC32: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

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
    fn from_u8(b: u8) -> Option<Tag> {
        Some(match b {
            1 => Tag::Wire,
            2 => Tag::Sent,
            3 => Tag::Index,
            4 => Tag::Note,
            5 => Tag::End,
            _ => return None,
        })
    }
    fn max_body(self) -> usize {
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

/// Why a recording could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum RecordingError {
    #[error("{path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    #[error("{path}: not a stride recording (no 'STRIDREC' header at byte 0)")]
    NotARecording { path: PathBuf },
    #[error("{path}: the header (bytes 0–{}) is damaged: its CRC does not match", HEADER_LEN - 1)]
    DamagedHeader { path: PathBuf },
    #[error(
        "{path}: recording format v{found} is newer than this stride reads (up to v{supported}); \
         a stride that reads recording format v{found} is needed"
    )]
    NewerFormat {
        path: PathBuf,
        found: u16,
        supported: u16,
    },
    #[error(
        "{path}: recorded with wire protocol v{found}, this stride speaks v{supported}; \
         a stride that speaks protocol v{found} is needed"
    )]
    NewerProtocol {
        path: PathBuf,
        found: u8,
        supported: u8,
    },
    #[error(
        "{path}: recorded with protocol v{protocol} but schema key {found:#06x} (this stride's is \
         {expected:#06x}): a stride built from the same protocol schema is needed"
    )]
    OtherSchema {
        path: PathBuf,
        protocol: u8,
        found: u16,
        expected: u16,
    },
    #[error("{path}: cannot append: {why}")]
    CannotAppend { path: PathBuf, why: String },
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

fn le32(b: &[u8]) -> u32 {
    u32::from_le_bytes([b[0], b[1], b[2], b[3]])
}
fn le64(b: &[u8]) -> u64 {
    let mut a = [0u8; 8];
    a.copy_from_slice(&b[..8]);
    u64::from_le_bytes(a)
}

/// Appends one record to `out`.
fn push_record(out: &mut Vec<u8>, tag: Tag, body: &[u8]) {
    let start = out.len();
    out.push(tag as u8);
    out.extend_from_slice(&(body.len() as u32).to_le_bytes());
    out.extend_from_slice(body);
    let crc = CRC32.checksum(&out[start..]);
    out.extend_from_slice(&crc.to_le_bytes());
}

fn timed_body(host_us: u64, bytes: &[u8]) -> Vec<u8> {
    let mut b = Vec::with_capacity(8 + bytes.len());
    b.extend_from_slice(&host_us.to_le_bytes());
    b.extend_from_slice(bytes);
    b
}

/// Writes a recording. Each call appends whole records in one `write_all`.
pub struct Writer<W: Write> {
    out: W,
    /// Bytes written so far (the offset of the next record).
    offset: u64,
    /// Received bytes of a frame whose delimiter has not come yet.
    partial: Vec<u8>,
    partial_us: u64,
    decoder: Decoder<HubMessage>,
    unindexed: Vec<IndexEntry>,
    last_index: Option<u64>,
    frames: u64,
}

impl<W: Write> Writer<W> {
    /// Starts a new recording on `out` (writes the header).
    pub fn new(mut out: W) -> std::io::Result<Self> {
        out.write_all(&Header::current().to_bytes())?;
        Ok(Writer {
            out,
            offset: HEADER_LEN as u64,
            partial: Vec::new(),
            partial_us: 0,
            decoder: Decoder::new(),
            unindexed: Vec::new(),
            last_index: None,
            frames: 0,
        })
    }

    /// Segment frames recorded.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Bytes written.
    pub fn bytes_written(&self) -> u64 {
        self.offset
    }

    pub fn get_ref(&self) -> &W {
        &self.out
    }

    fn write(&mut self, buf: &[u8]) -> std::io::Result<()> {
        self.out.write_all(buf)?;
        self.offset += buf.len() as u64;
        Ok(())
    }

    /// Records bytes received from the hub at `host_us`, and hands each frame they complete to
    /// `on_message` as the live decoder sees it.
    pub fn received(
        &mut self,
        bytes: &[u8],
        host_us: u64,
        mut on_message: impl FnMut(&Result<Received<HubMessage>, DecodeError>),
    ) -> std::io::Result<()> {
        let mut buf = Vec::new();
        let mut offset = self.offset;
        for &b in bytes {
            if self.partial.is_empty() {
                self.partial_us = host_us;
            }
            self.partial.push(b);
            let r = self.decoder.feed(b);
            if b == 0 || self.partial.len() >= MAX_WIRE_BYTES {
                let start = buf.len();
                push_record(
                    &mut buf,
                    Tag::Wire,
                    &timed_body(self.partial_us, &self.partial),
                );
                self.partial.clear();
                if let Some(Ok(Received {
                    seq,
                    msg: HubMessage::Frame(f),
                })) = &r
                {
                    self.frames += 1;
                    self.unindexed.push(IndexEntry {
                        offset,
                        seq: *seq,
                        t_us: f.t.micros,
                    });
                }
                offset += (buf.len() - start) as u64;
                if self.unindexed.len() >= INDEX_EVERY {
                    offset += self.index_record(&mut buf, offset);
                }
            }
            if let Some(r) = &r {
                on_message(r);
            }
        }
        if !buf.is_empty() {
            self.write(&buf)?;
        }
        Ok(())
    }

    fn index_record(&mut self, buf: &mut Vec<u8>, at: u64) -> u64 {
        let mut body = Vec::with_capacity(8 + 20 * self.unindexed.len());
        body.extend_from_slice(&self.last_index.unwrap_or(u64::MAX).to_le_bytes());
        for e in self.unindexed.drain(..) {
            body.extend_from_slice(&e.offset.to_le_bytes());
            body.extend_from_slice(&e.seq.to_le_bytes());
            body.extend_from_slice(&e.t_us.to_le_bytes());
        }
        let start = buf.len();
        push_record(buf, Tag::Index, &body);
        self.last_index = Some(at);
        (buf.len() - start) as u64
    }

    /// Records a host → hub frame that was sent at `host_us`.
    pub fn sent(&mut self, wire: &[u8], host_us: u64) -> std::io::Result<()> {
        let mut buf = Vec::new();
        push_record(&mut buf, Tag::Sent, &timed_body(host_us, wire));
        self.write(&buf)
    }

    /// Records a note.
    pub fn note(&mut self, text: &str, host_us: u64) -> std::io::Result<()> {
        let mut t = text.as_bytes();
        if t.len() > MAX_BODY - 8 {
            t = &t[..MAX_BODY - 8];
        }
        let mut buf = Vec::new();
        push_record(&mut buf, Tag::Note, &timed_body(host_us, t));
        self.write(&buf)
    }

    /// Ends the recording: the bytes of an unfinished frame, the last index and an `END` record.
    pub fn finish(mut self, host_us: u64) -> std::io::Result<W> {
        let mut buf = Vec::new();
        if !self.partial.is_empty() {
            push_record(
                &mut buf,
                Tag::Wire,
                &timed_body(self.partial_us, &self.partial),
            );
            self.partial.clear();
        }
        if !self.unindexed.is_empty() {
            let at = self.offset + buf.len() as u64;
            self.index_record(&mut buf, at);
        }
        push_record(&mut buf, Tag::End, &host_us.to_le_bytes());
        self.write(&buf)?;
        self.out.flush()?;
        Ok(self.out)
    }
}

impl Writer<std::fs::File> {
    /// Creates `path` (it must not exist: a recording is never overwritten by accident).
    pub fn create(path: &Path) -> Result<Self, RecordingError> {
        let io = |source| RecordingError::Io {
            path: path.to_path_buf(),
            source,
        };
        let f = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .map_err(io)?;
        Writer::new(f).map_err(io)
    }

    /// Opens an existing recording to add to it: a partial record at its end (a cut) is removed
    /// first, and an `END` record is allowed to be followed by more.
    pub fn append(path: &Path) -> Result<Self, RecordingError> {
        let rec = Recording::open(path)?;
        if rec.header != Header::current() {
            return Err(RecordingError::CannotAppend {
                path: path.to_path_buf(),
                why: format!(
                    "it was written as format v{} protocol v{}; this stride writes v{FORMAT_VERSION} / v{PROTOCOL_VERSION}",
                    rec.header.format, rec.header.protocol
                ),
            });
        }
        let io = |source| RecordingError::Io {
            path: path.to_path_buf(),
            source,
        };
        let mut f = std::fs::OpenOptions::new()
            .write(true)
            .open(path)
            .map_err(io)?;
        f.set_len(rec.good_len).map_err(io)?;
        f.seek(SeekFrom::End(0)).map_err(io)?;
        Ok(Writer {
            out: f,
            offset: rec.good_len,
            partial: Vec::new(),
            partial_us: 0,
            decoder: Decoder::new(),
            unindexed: Vec::new(),
            last_index: rec.last_index,
            frames: rec.decoded.frames.len() as u64,
        })
    }
}

/// A record as read back.
#[derive(Clone, Debug, PartialEq)]
pub struct RawRecord<'a> {
    pub offset: u64,
    pub tag: Tag,
    pub body: &'a [u8],
}

/// A stretch of the file that was skipped.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Damage {
    /// Byte offset of the first byte skipped.
    pub offset: u64,
    pub bytes: u64,
}

/// The records of a recording's bytes (after the header), with what had to be skipped.
#[derive(Debug, Default)]
pub struct Scan<'a> {
    pub records: Vec<RawRecord<'a>>,
    /// Damaged stretches in the middle, each followed by a good record.
    pub damaged: Vec<Damage>,
    /// A partial or damaged record at the end (a cut, or the record still being written).
    pub truncated_tail: Option<Damage>,
    /// Bytes up to the end of the last good record.
    pub good_len: u64,
}

/// The record at `at`, if one is complete and intact there. `Err(true)`: it runs past the end.
fn record_at(b: &[u8], at: usize) -> Result<RawRecord<'_>, bool> {
    if at + 5 > b.len() {
        return Err(true);
    }
    let tag = Tag::from_u8(b[at]).ok_or(false)?;
    let len = le32(&b[at + 1..at + 5]) as usize;
    if len > tag.max_body() {
        return Err(false);
    }
    let end = at + 5 + len + 4;
    if end > b.len() {
        return Err(true);
    }
    if CRC32.checksum(&b[at..at + 5 + len]) != le32(&b[end - 4..end]) {
        return Err(false);
    }
    Ok(RawRecord {
        offset: at as u64,
        tag,
        body: &b[at + 5..at + 5 + len],
    })
}

/// Splits a whole file's bytes (header included) into records.
pub fn scan(b: &[u8]) -> Scan<'_> {
    let mut s = Scan {
        good_len: HEADER_LEN.min(b.len()) as u64,
        ..Default::default()
    };
    let mut at = HEADER_LEN;
    while at < b.len() {
        match record_at(b, at) {
            Ok(r) => {
                at += 9 + r.body.len();
                s.good_len = at as u64;
                s.records.push(r);
            }
            Err(_) => {
                // Look for the next intact record; none means the rest is one cut tail.
                match (at + 1..b.len()).find(|&p| record_at(b, p).is_ok()) {
                    Some(p) => {
                        s.damaged.push(Damage {
                            offset: at as u64,
                            bytes: (p - at) as u64,
                        });
                        at = p;
                    }
                    None => {
                        s.truncated_tail = Some(Damage {
                            offset: at as u64,
                            bytes: (b.len() - at) as u64,
                        });
                        break;
                    }
                }
            }
        }
    }
    s
}

/// A recording, decoded.
#[derive(Debug)]
pub struct Recording {
    pub path: PathBuf,
    pub header: Header,
    /// Everything the hub sent, decoded as the live decoder did.
    pub decoded: Decoded,
    pub stats: DecoderStats,
    /// Bytes of an unfinished frame at the end of the stream.
    pub pending: usize,
    /// The recorder's clock (µs) when each segment frame's bytes arrived.
    pub frame_host_us: Vec<u64>,
    /// Frames, losses and sensor states per second of the recorder's clock.
    pub health: crate::health::Health,
    /// Commands the recorder sent, with their times.
    pub sent: Vec<(u64, HostMessage)>,
    pub notes: Vec<(u64, String)>,
    pub index: Vec<IndexEntry>,
    last_index: Option<u64>,
    /// Hub → host stream bytes recorded.
    pub stream_bytes: u64,
    pub damaged: Vec<Damage>,
    pub truncated_tail: Option<Damage>,
    /// The recorder closed the file (an `END` record is the last one).
    pub ended_cleanly: bool,
    /// File length up to the end of the last good record.
    pub good_len: u64,
}

impl Recording {
    /// Reads a recording file (which may still be growing).
    pub fn open(path: &Path) -> Result<Recording, RecordingError> {
        let mut bytes = Vec::new();
        std::fs::File::open(path)
            .and_then(|mut f| f.read_to_end(&mut bytes))
            .map_err(|source| RecordingError::Io {
                path: path.to_path_buf(),
                source,
            })?;
        Recording::from_bytes(&bytes, path)
    }

    /// Reads a recording from its bytes; `path` names it in messages.
    pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<Recording, RecordingError> {
        let header = Header::parse(bytes, path)?;
        let s = scan(bytes);
        let mut d = StreamDecoder::new();
        let mut host = Decoder::<HostMessage>::new();
        let mut rec = Recording {
            path: path.to_path_buf(),
            header,
            decoded: Decoded::default(),
            stats: DecoderStats::default(),
            pending: 0,
            frame_host_us: Vec::new(),
            health: crate::health::Health::new(),
            sent: Vec::new(),
            notes: Vec::new(),
            index: Vec::new(),
            last_index: None,
            stream_bytes: 0,
            damaged: s.damaged.clone(),
            truncated_tail: s.truncated_tail,
            ended_cleanly: s.records.last().is_some_and(|r| r.tag == Tag::End),
            good_len: s.good_len,
        };
        for r in &s.records {
            let timed = || (le64(r.body), &r.body[8.min(r.body.len())..]);
            match r.tag {
                Tag::Wire if r.body.len() >= 8 => {
                    let (us, data) = timed();
                    let before = d.decoded().frames.len();
                    let health = &mut rec.health;
                    d.feed_each(data, |m| health.on_message(us, m));
                    rec.stream_bytes += data.len() as u64;
                    for _ in before..d.decoded().frames.len() {
                        rec.frame_host_us.push(us);
                    }
                }
                Tag::Sent if r.body.len() >= 8 => {
                    let (us, data) = timed();
                    host.feed_slice(data, |m| {
                        if let Ok(m) = m {
                            rec.sent.push((us, m.msg));
                        }
                    });
                }
                Tag::Note if r.body.len() >= 8 => {
                    let (us, data) = timed();
                    rec.notes
                        .push((us, String::from_utf8_lossy(data).into_owned()));
                }
                Tag::Index if r.body.len() >= 8 && (r.body.len() - 8) % 20 == 0 => {
                    rec.last_index = Some(r.offset);
                    for e in r.body[8..].chunks_exact(20) {
                        rec.index.push(IndexEntry {
                            offset: le64(e),
                            seq: le32(&e[8..12]),
                            t_us: le64(&e[12..20]),
                        });
                    }
                }
                _ => {}
            }
        }
        let (decoded, stats, pending) = d.finish();
        rec.decoded = decoded;
        rec.stats = stats;
        rec.pending = pending;
        Ok(rec)
    }

    /// The recorded hub → host stream, byte for byte.
    pub fn stream(bytes: &[u8]) -> Vec<u8> {
        let mut out = Vec::new();
        for r in scan(bytes).records {
            if r.tag == Tag::Wire && r.body.len() >= 8 {
                out.extend_from_slice(&r.body[8..]);
            }
        }
        out
    }

    /// One line on what the file held and what had to be skipped.
    pub fn describe_integrity(&self) -> String {
        let mut s = format!(
            "{} bytes of stream in {} bytes of file",
            self.stream_bytes, self.good_len
        );
        for d in &self.damaged {
            s += &format!("; {} damaged bytes skipped at byte {}", d.bytes, d.offset);
        }
        if let Some(t) = &self.truncated_tail {
            s += &format!(
                "; cut at byte {}: the last {} bytes (an incomplete record) dropped",
                t.offset, t.bytes
            );
        } else if !self.ended_cleanly {
            s += "; no end record (the recorder did not close it, or it is still recording)";
        }
        s
    }
}

/// Writes a whole stream of hub → host bytes as a recording (for imports and the demo): the
/// frames are split and indexed as a live recorder would, every byte kept.
pub fn write_stream(
    path: &Path,
    stream: &[u8],
    frame_period_us: u64,
    note: &str,
) -> Result<u64, RecordingError> {
    let io = |source| RecordingError::Io {
        path: path.to_path_buf(),
        source,
    };
    let f = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(path)
        .map_err(io)?;
    let mut w = Writer::new(std::io::BufWriter::new(f)).map_err(io)?;
    w.note(note, 0).map_err(io)?;
    // Host times as if received live: each frame's bytes when it was due.
    let mut host_us = 0u64;
    let mut start = 0;
    for (i, &b) in stream.iter().enumerate() {
        if b == 0 {
            w.received(&stream[start..=i], host_us, |r| {
                if let Ok(Received {
                    msg: HubMessage::Frame(_),
                    ..
                }) = r
                {
                    host_us += frame_period_us;
                }
            })
            .map_err(io)?;
            start = i + 1;
        }
    }
    if start < stream.len() {
        w.received(&stream[start..], host_us, |_| {}).map_err(io)?;
    }
    let frames = w.frames();
    let mut f = w.finish(host_us).map_err(io)?;
    f.flush().map_err(io)?;
    Ok(frames)
}

// The tests record a simulated hub's stream.
#[cfg(all(test, feature = "sim"))]
mod tests {
    use super::*;

    /// Frames as text: NaN (no estimate yet) compares equal to NaN.
    fn same(
        a: &[stride_core::protocol::SegmentFrame],
        b: &[stride_core::protocol::SegmentFrame],
    ) -> bool {
        format!("{a:?}") == format!("{b:?}")
    }

    fn stream(seconds: f64) -> Vec<u8> {
        stride_sim::Scenario::walk_after(0.5, seconds, 3).run_in_process()
    }

    fn record(bytes: &[u8], chunk: usize) -> Vec<u8> {
        let mut w = Writer::new(Vec::new()).expect("vec");
        for (k, c) in bytes.chunks(chunk).enumerate() {
            w.received(c, k as u64 * 100, |_| {}).expect("vec");
        }
        w.finish(1).expect("vec")
    }

    #[test]
    fn a_recording_holds_the_stream_byte_for_byte_and_decodes_like_it() {
        let s = stream(1.2);
        // Chunks that split frames anywhere, as reads from a port do.
        let file = record(&s, 97);
        assert_eq!(Recording::stream(&file), s);
        let rec = Recording::from_bytes(&file, Path::new("t.rec")).expect("reads");
        let (d, stats, _) = crate::stream::decode_all(&s);
        assert!(same(&rec.decoded.frames, &d.frames));
        assert_eq!(rec.stats, stats);
        assert!(rec.decoded.device.is_some());
        assert!(rec.ended_cleanly && rec.truncated_tail.is_none());
        assert_eq!(rec.frame_host_us.len(), d.frames.len());
        // The index names every frame's record, in order, with its time.
        assert_eq!(rec.index.len(), d.frames.len());
        for (e, f) in rec.index.iter().zip(&d.frames) {
            assert_eq!(e.t_us, f.t.micros);
            let r = record_at(&file, e.offset as usize).expect("a record at the index offset");
            assert_eq!(r.tag, Tag::Wire);
        }
    }

    #[test]
    fn a_cut_anywhere_in_the_last_frame_loses_only_that_frame() {
        let s = stream(0.8);
        let mut w = Writer::new(Vec::new()).expect("vec");
        w.received(&s, 0, |_| {}).expect("vec");
        let file = w.out; // no END: the recorder was killed after the last frame
        let full = Recording::from_bytes(&file, Path::new("t.rec")).expect("reads");
        let n = full.decoded.frames.len();
        assert!(n > 100);
        // The last record holding a segment frame (the hub's final Status comes after it).
        let last_rec = scan(&file)
            .records
            .into_iter()
            .filter(|r| r.tag == Tag::Wire)
            .rfind(|r| {
                let mut d = Decoder::<HubMessage>::new();
                let mut frame = false;
                d.feed_slice(&r.body[8..], |m| {
                    frame |= matches!(
                        m,
                        Ok(Received {
                            msg: HubMessage::Frame(_),
                            ..
                        })
                    )
                });
                frame
            })
            .expect("a frame record");
        let last = last_rec.offset as usize;
        let last_end = last + 9 + last_rec.body.len();
        for cut in last..last_end {
            let rec = Recording::from_bytes(&file[..cut], Path::new("t.rec")).expect("reads");
            assert_eq!(rec.decoded.frames.len(), n - 1, "cut at byte {cut}");
            assert!(same(&rec.decoded.frames, &full.decoded.frames[..n - 1]));
            assert_eq!(rec.stats.corrupt, 0, "cut at byte {cut}");
            match rec.truncated_tail {
                None => assert_eq!(cut, last, "only a cut on the boundary leaves no tail"),
                Some(t) => {
                    assert_eq!(t.offset as usize, last);
                    assert_eq!(t.bytes as usize, cut - last);
                }
            }
        }
    }

    #[test]
    fn a_damaged_record_in_the_middle_is_skipped_and_reported() {
        let s = stream(0.6);
        let mut file = record(&s, 4096);
        let full = Recording::from_bytes(&file, Path::new("t.rec")).expect("reads");
        let e = full.index[50];
        file[e.offset as usize + 40] ^= 0x55;
        let rec = Recording::from_bytes(&file, Path::new("t.rec")).expect("reads");
        assert_eq!(rec.damaged.len(), 1);
        assert_eq!(rec.damaged[0].offset, e.offset);
        assert_eq!(rec.decoded.frames.len(), full.decoded.frames.len() - 1);
        assert_eq!(rec.stats.lost, 1, "the skipped frame counts as lost");
        assert!(rec.describe_integrity().contains("damaged bytes skipped"));
    }

    #[test]
    fn a_newer_format_or_protocol_is_refused_naming_the_version_needed() {
        let mut h = Header::current();
        h.format = FORMAT_VERSION + 1;
        let e = Header::parse(&h.to_bytes(), Path::new("new.rec")).unwrap_err();
        let msg = e.to_string();
        assert!(
            msg.contains("new.rec") && msg.contains(&format!("format v{}", FORMAT_VERSION + 1)),
            "{msg}"
        );
        let mut h = Header::current();
        h.protocol = PROTOCOL_VERSION + 1;
        let msg = Header::parse(&h.to_bytes(), Path::new("p.rec"))
            .unwrap_err()
            .to_string();
        assert!(
            msg.contains(&format!("protocol v{}", PROTOCOL_VERSION + 1)),
            "{msg}"
        );
        let msg = Header::parse(b"STRIDREC\x01\x00", Path::new("short.rec"))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("damaged"), "{msg}");
        let msg = Header::parse(b"hello world, this is no recording", Path::new("x"))
            .unwrap_err()
            .to_string();
        assert!(msg.contains("not a stride recording"), "{msg}");
    }

    #[test]
    fn appending_after_a_cut_drops_the_partial_record_and_goes_on() {
        let dir = std::env::temp_dir().join(format!("stride-rec-{}", std::process::id()));
        std::fs::create_dir_all(&dir).expect("dir");
        let path = dir.join("append.rec");
        let _ = std::fs::remove_file(&path);
        let s = stream(0.6);
        // Split at a frame boundary: the first recorder wrote every byte it received.
        let half = s[s.len() / 2..]
            .iter()
            .position(|&b| b == 0)
            .expect("a delimiter")
            + s.len() / 2
            + 1;
        let mut w = Writer::create(&path).expect("create");
        w.received(&s[..half], 0, |_| {}).expect("write");
        drop(w);
        // A kill mid-record: a few bytes of a record that never completed.
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&path)
            .expect("open");
        f.write_all(&[1, 200, 0]).expect("write");
        drop(f);
        let mut w = Writer::append(&path).expect("append");
        w.received(&s[half..], 1, |_| {}).expect("write");
        w.finish(2).expect("finish");
        let rec = Recording::open(&path).expect("reads");
        let (d, _, _) = crate::stream::decode_all(&s);
        assert!(rec.truncated_tail.is_none() && rec.damaged.is_empty());
        assert!(same(&rec.decoded.frames, &d.frames));
        assert!(rec.ended_cleanly);
    }
}
