//! Reading a recording back: [`scan`] splits a file's bytes into intact records (reporting
//! damage and a cut tail), [`Recording`] decodes them as the live decoder did.

use super::format::{le32, le64, Header, IndexEntry, Tag, CRC32, HEADER_LEN};
use super::RecordingError;
use crate::stream::{Decoded, StreamDecoder};
use std::io::Read;
use std::path::{Path, PathBuf};
use stride_core::protocol::{Decoder, DecoderStats, HostMessage};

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
    /// The rest of the file from here was not searched: damage so dense with record-like
    /// bytes that searching it would take more than [`SEARCH_WORK_PER_BYTE`] checksummed bytes
    /// per byte of file (a crafted file; real damage is searched through in one pass).
    pub unsearched: Option<Damage>,
}

/// How many bytes the search for intact records after damage may checksum, per byte of file
/// (plus [`SEARCH_WORK_MIN`]): every offset in damage is a candidate, and a candidate whose tag
/// and length look right costs its whole body's CRC, so a crafted file could otherwise make the
/// search quadratic in its size.
pub const SEARCH_WORK_PER_BYTE: usize = 16;
/// The search's allowance whatever the file's size.
pub const SEARCH_WORK_MIN: usize = 16 << 20;

/// What a candidate record at `at` would cost to check: its length and CRC (0 where its tag or
/// length already rule it out).
fn candidate_cost(b: &[u8], at: usize) -> usize {
    match b.get(at).copied().and_then(Tag::from_u8) {
        Some(tag) if at + 5 <= b.len() => {
            let len = le32(&b[at + 1..at + 5]) as usize;
            if len > tag.max_body() || at + 9 + len > b.len() {
                0
            } else {
                9 + len
            }
        }
        _ => 0,
    }
}

/// The record at `at`, if one is complete and intact there. `Err(true)`: it runs past the end.
pub(super) fn record_at(b: &[u8], at: usize) -> Result<RawRecord<'_>, bool> {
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
    let mut work = SEARCH_WORK_PER_BYTE
        .saturating_mul(b.len())
        .saturating_add(SEARCH_WORK_MIN);
    while at < b.len() {
        match record_at(b, at) {
            Ok(r) => {
                at += 9 + r.body.len();
                s.good_len = at as u64;
                s.records.push(r);
            }
            Err(_) => {
                // Look for the next intact record; none means the rest is one cut tail; the
                // work allowance spent, the rest is left unsearched, and said so.
                let mut spent = false;
                let next = (at + 1..b.len()).find(|&p| {
                    let cost = candidate_cost(b, p);
                    if cost > work {
                        spent = true;
                        return true;
                    }
                    work -= cost;
                    cost > 0 && record_at(b, p).is_ok()
                });
                if spent {
                    s.unsearched = Some(Damage {
                        offset: at as u64,
                        bytes: (b.len() - at) as u64,
                    });
                    break;
                }
                match next {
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
    pub(super) last_index: Option<u64>,
    /// Hub → host stream bytes recorded.
    pub stream_bytes: u64,
    pub damaged: Vec<Damage>,
    pub truncated_tail: Option<Damage>,
    /// The file's rest, from a damaged stretch on, that was not searched ([`Scan::unsearched`]).
    pub unsearched: Option<Damage>,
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
            unsearched: s.unsearched,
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
        if self.stats.out_of_order > 0 {
            s += &format!(
                "; {} duplicated or out-of-order messages dropped",
                self.stats.out_of_order
            );
        }
        if !self.decoded.time_breaks.is_empty() {
            s += "; ";
            s += &crate::stream::describe_time_breaks(&self.decoded.time_breaks);
        }
        if let Some(u) = &self.unsearched {
            s += &format!(
                "; from byte {} on, {} bytes not searched: damaged too densely with record-like bytes (a crafted or badly corrupted file)",
                u.offset, u.bytes
            );
        } else if let Some(t) = &self.truncated_tail {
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
