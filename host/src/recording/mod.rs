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
//!
//! - [`format`]: the header, the tags and how a record is framed;
//! - [`writer`]: [`Writer`] (live recording, appending after a cut) and [`write_stream`];
//! - [`reader`]: [`scan`] and [`Recording`], a file read back and decoded;
//! - [`error`]: [`RecordingError`], why a file could not be opened or appended to.

pub mod error;
pub mod format;
pub mod reader;
pub mod writer;

pub use error::RecordingError;
pub use format::{
    Header, IndexEntry, Tag, FORMAT_VERSION, HEADER_LEN, INDEX_EVERY, MAGIC, MAX_WIRE_BYTES,
};
pub use reader::{scan, Damage, RawRecord, Recording, Scan};
pub use writer::{write_stream, Writer};

// The tests record a simulated hub's stream.
#[cfg(all(test, feature = "sim"))]
mod tests;
