//! Writing a recording: [`Writer`] appends whole records as bytes arrive (and indexes the
//! frames), [`write_stream`] records a whole stream at once.

use super::format::{
    push_record, timed_body, Header, IndexEntry, Tag, HEADER_LEN, INDEX_EVERY, MAX_BODY,
    MAX_WIRE_BYTES,
};
use super::{Recording, RecordingError};
use std::io::{Seek, SeekFrom, Write};
use std::path::Path;
use stride_core::protocol::{DecodeError, Decoder, HubMessage, Received};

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
            // A record ends with a message: idle delimiters, damaged frames and garbage are
            // kept byte for byte but gathered into the next record (up to MAX_WIRE_BYTES), so
            // a flood of them costs their bytes, not a 17-byte record each.
            if matches!(r, Some(Ok(_))) || self.partial.len() >= MAX_WIRE_BYTES {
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
                    ..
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
                format: rec.header.format,
                protocol: rec.header.protocol,
            });
        }
        if let Some(u) = rec.unsearched {
            return Err(RecordingError::CannotAppendUnsearched {
                path: path.to_path_buf(),
                offset: u.offset,
                bytes: u.bytes,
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

/// Writes a whole stream of hub → host bytes as a recording (for imports and the demo): the
/// frames are split and indexed as a live recorder would, every byte kept. `path` must not
/// exist; the recording appears whole or not at all ([`stride_lab::atomic::create_new`]).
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
    let mut frames = 0;
    stride_lab::atomic::create_new(path, |out| {
        frames = record_stream(out, stream, frame_period_us, note)?;
        Ok(())
    })
    .map_err(io)?;
    Ok(frames)
}

/// [`write_stream`]'s records into `out`; the segment frames recorded.
fn record_stream(
    out: &mut impl Write,
    stream: &[u8],
    frame_period_us: u64,
    note: &str,
) -> std::io::Result<u64> {
    let mut w = Writer::new(out)?;
    w.note(note, 0)?;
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
            })?;
            start = i + 1;
        }
    }
    if start < stream.len() {
        w.received(&stream[start..], host_us, |_| {})?;
    }
    let frames = w.frames();
    w.finish(host_us)?.flush()?;
    Ok(frames)
}
