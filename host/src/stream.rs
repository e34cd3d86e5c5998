//! Decoding a hub's byte stream into messages, with every lost or damaged frame counted.

use stride_core::protocol::{
    Arrival, DecodeError, Decoder, DecoderStats, DeviceInfo, FrameError, HubMessage, Received,
    SegmentFrame, Status,
};
use stride_core::time::Instant;

/// Everything decoded from a stream so far.
#[derive(Debug, Default)]
pub struct Decoded {
    pub device: Option<DeviceInfo>,
    pub frames: Vec<SegmentFrame>,
    pub statuses: Vec<Status>,
    pub pongs: Vec<u32>,
    /// Rejected frames, in order (kept in full: each names its byte offset).
    pub errors: Vec<DecodeError>,
    /// Wire size of each segment frame received, bytes.
    pub frame_bytes: Vec<usize>,
    /// Where the hub's clock did not run on — a restart, or a clock that went back — and
    /// `frames` start a new stretch of the session, its times shifted to follow the last
    /// frame's by one frame period (so frame times always increase). Empty: one stretch.
    pub time_breaks: Vec<TimeBreak>,
}

/// A place where the hub's clock did not run on, and what was done about it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TimeBreak {
    /// The first frame (index into `frames`) of the new stretch.
    pub frame: usize,
    /// Why: the hub restarted (its sequence numbers went back to 0), or its clock went back.
    pub cause: TimeBreakCause,
    /// The hub time the frame carried, µs.
    pub hub_us: u64,
    /// What was added to the hub times from this frame on, µs (to the next break).
    pub shift_us: u64,
}

/// Why the hub's clock did not run on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimeBreakCause {
    /// Its sequence numbers restarted at 0 (a reset or a power cycle; two sessions appended).
    HubRestart,
    /// A frame in sequence whose time is not after the one before.
    ClockBack,
}

/// The frame period assumed across a break until the stream shows its own, µs (240 Hz).
const DEFAULT_PERIOD_US: u64 = 4167;

/// A streaming decoder of hub → host bytes.
#[derive(Default)]
pub struct StreamDecoder {
    inner: Decoder<HubMessage>,
    out: Decoded,
    frame_start: u64,
    /// Added to every hub time since the last break.
    shift_us: u64,
    /// The last frame's time (shifted), and the last interval between two frames.
    last_us: Option<u64>,
    period_us: u64,
    /// The hub restarted (a message numbered 0 after others) and no frame has come since.
    restarted: bool,
}

impl StreamDecoder {
    pub fn new() -> Self {
        Self::default()
    }

    /// Feeds bytes; returns how many messages completed.
    pub fn feed(&mut self, bytes: &[u8]) -> usize {
        self.feed_each(bytes, |_| {})
    }

    /// Feeds bytes, showing each completed message (or rejected frame) to `f` first.
    pub fn feed_each(
        &mut self,
        bytes: &[u8],
        mut f: impl FnMut(&Result<Received<HubMessage>, DecodeError>),
    ) -> usize {
        let mut n = 0;
        for &b in bytes {
            let Some(r) = self.inner.feed(b) else {
                continue;
            };
            f(&r);
            let end = self.inner.stats().bytes;
            let size = (end - self.frame_start) as usize;
            self.frame_start = end;
            n += 1;
            if let Ok(rx) = &r {
                self.restarted |= rx.arrival == Arrival::Restart;
            }
            match r {
                Ok(rx) => match rx.msg {
                    HubMessage::DeviceInfo(d) => self.out.device = Some(d),
                    // A message already seen is dropped (the decoder counts it as out of order).
                    HubMessage::Frame(_) if rx.arrival == Arrival::Behind => {}
                    HubMessage::Frame(mut f) => {
                        let restarted = std::mem::take(&mut self.restarted);
                        f.t = self.session_time(f.t, restarted);
                        self.out.frames.push(f);
                        self.out.frame_bytes.push(size);
                    }
                    HubMessage::Status(s) => self.out.statuses.push(s),
                    HubMessage::Pong { token } => self.out.pongs.push(token),
                },
                Err(e) => self.out.errors.push(e),
            }
        }
        n
    }

    pub fn stats(&self) -> DecoderStats {
        self.inner.stats()
    }

    /// A frame's hub time `t` as session time: shifted past the last frame where the hub
    /// restarted or its clock went back, the break recorded.
    fn session_time(&mut self, t: Instant, restart: bool) -> Instant {
        let hub_us = t.micros;
        let mut at = hub_us.saturating_add(self.shift_us);
        if let Some(last) = self.last_us {
            if restart || at <= last {
                if at <= last {
                    let period = if self.period_us > 0 {
                        self.period_us
                    } else {
                        self.out
                            .device
                            .as_ref()
                            .filter(|d| d.frame_rate_hz > 0)
                            .map_or(DEFAULT_PERIOD_US, |d| {
                                1_000_000 / u64::from(d.frame_rate_hz)
                            })
                    };
                    self.shift_us = last.saturating_add(period).saturating_sub(hub_us);
                    at = hub_us.saturating_add(self.shift_us);
                }
                self.out.time_breaks.push(TimeBreak {
                    frame: self.out.frames.len(),
                    cause: if restart {
                        TimeBreakCause::HubRestart
                    } else {
                        TimeBreakCause::ClockBack
                    },
                    hub_us,
                    shift_us: self.shift_us,
                });
            } else {
                self.period_us = at - last;
            }
        }
        self.last_us = Some(at);
        Instant::from_micros(at)
    }

    /// Bytes of an unfinished frame at the end of the stream.
    pub fn pending(&self) -> usize {
        self.inner.pending()
    }

    pub fn decoded(&self) -> &Decoded {
        &self.out
    }

    pub fn finish(self) -> (Decoded, DecoderStats, usize) {
        let pending = self.inner.pending();
        (self.out, self.inner.stats(), pending)
    }
}

/// Decodes a whole stream at once.
pub fn decode_all(bytes: &[u8]) -> (Decoded, DecoderStats, usize) {
    let mut d = StreamDecoder::new();
    d.feed(bytes);
    d.finish()
}

/// A one-paragraph account of a stream's health.
pub fn describe_losses(stats: &DecoderStats, pending: usize) -> String {
    let mut s = format!(
        "{} messages, {} lost, {} corrupt, {} of another schema, {} malformed",
        stats.ok, stats.lost, stats.corrupt, stats.schema_mismatch, stats.malformed
    );
    if stats.out_of_order > 0 {
        s += &format!(
            ", {} duplicated or out of order (dropped)",
            stats.out_of_order
        );
    }
    if stats.restarts > 0 {
        s += &format!(", {} hub restarts", stats.restarts);
    }
    if pending > 0 {
        s += &format!(", {pending} bytes of a truncated frame at the end");
    }
    s
}

/// One sentence on where the hub's clock did not run on and how the times were made to; empty
/// when it always did.
pub fn describe_time_breaks(breaks: &[TimeBreak]) -> String {
    if breaks.is_empty() {
        return String::new();
    }
    let restarts = breaks
        .iter()
        .filter(|b| b.cause == TimeBreakCause::HubRestart)
        .count();
    let back = breaks.len() - restarts;
    let mut what = Vec::new();
    if restarts > 0 {
        what.push(format!("the hub restarted {restarts} time(s)"));
    }
    if back > 0 {
        what.push(format!("its clock went back {back} time(s)"));
    }
    let first = breaks[0];
    format!(
        "{} (first at frame {}, hub time {:.3} s): each later stretch's times were shifted to follow the frame before it by one frame period, so the session's time increases",
        what.join(" and "),
        first.frame,
        first.hub_us as f64 * 1e-6
    )
}

/// Whether a stream's schema errors mean the peer speaks another protocol version.
pub fn schema_error(errors: &[DecodeError]) -> Option<&DecodeError> {
    errors
        .iter()
        .find(|e| matches!(e.kind, FrameError::SchemaMismatch { .. }))
}

#[cfg(test)]
mod tests {
    use super::*;
    use stride_core::protocol::{encode, MAX_WIRE};

    /// Frames with these (sequence number, hub time in ms).
    fn stream(frames: &[(u32, u64)]) -> Vec<u8> {
        let mut out = Vec::new();
        let mut wire = [0u8; MAX_WIRE];
        for &(seq, ms) in frames {
            let f = SegmentFrame {
                t: Instant::from_micros(ms * 1000),
                ..Default::default()
            };
            let n = encode(&HubMessage::Frame(f), seq, &mut wire).expect("fits");
            out.extend_from_slice(&wire[..n]);
        }
        out
    }

    fn times_ms(d: &Decoded) -> Vec<u64> {
        d.frames.iter().map(|f| f.t.micros / 1000).collect()
    }

    #[test]
    fn duplicates_are_dropped_and_counted_and_time_always_increases() {
        // A duplicate (seq 2 again), a restart (seq 0 at hub time 0), and a clock that goes
        // back without a restart (seq 7 at 5 ms).
        let s = stream(&[
            (0, 100),
            (1, 110),
            (2, 120),
            (2, 120),
            (3, 130),
            (0, 0),
            (1, 10),
            (2, 20),
            (7, 5),
            (8, 15),
        ]);
        let (d, stats, _) = decode_all(&s);
        assert_eq!(stats.out_of_order, 1);
        assert_eq!(stats.restarts, 1);
        assert_eq!(d.frames.len(), 9, "the duplicate dropped");
        // After the restart the times follow 130 ms by the last interval (10 ms); after the
        // clock went back, 160 ms by 10 ms again.
        assert_eq!(
            times_ms(&d),
            vec![100, 110, 120, 130, 140, 150, 160, 170, 180]
        );
        assert!(d.frames.windows(2).all(|w| w[1].t.micros > w[0].t.micros));
        assert_eq!(
            d.time_breaks,
            vec![
                TimeBreak {
                    frame: 4,
                    cause: TimeBreakCause::HubRestart,
                    hub_us: 0,
                    shift_us: 140_000,
                },
                TimeBreak {
                    frame: 7,
                    cause: TimeBreakCause::ClockBack,
                    hub_us: 5_000,
                    shift_us: 165_000,
                },
            ]
        );
        let text = describe_time_breaks(&d.time_breaks);
        assert!(
            text.contains("restarted 1 time") && text.contains("went back 1 time"),
            "{text}"
        );
        assert!(describe_losses(&stats, 0).contains("1 duplicated or out of order (dropped)"));
        // A stream whose clock runs on has no breaks.
        let (d, _, _) = decode_all(&stream(&[(0, 0), (1, 4), (2, 8)]));
        assert!(d.time_breaks.is_empty());
        assert_eq!(describe_time_breaks(&d.time_breaks), "");
    }
}
