//! Session health: frames, losses and each sensor's state, per second of the session and now.
//! Fed with every decoded message and the host time it arrived; the live status line, the
//! recording summary and the report all read it.

use std::collections::{BTreeMap, VecDeque};
use stride_core::body::{Segment, SEGMENT_COUNT};
use stride_core::protocol::{
    Arrival, DecodeError, DeviceInfo, FrameError, HubMessage, Received, SensorStatus, Status,
};

/// Sensor conditions counted per frame.
pub const CONDITIONS: [(&str, u8); 4] = [
    ("failed", SensorStatus::FAILED),
    ("magnetically disturbed", SensorStatus::MAG_DISTURBED),
    ("saturated", SensorStatus::SATURATED),
    ("stale", SensorStatus::FRESH), // counted when the bit is clear
];

/// One second of the session.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Bin {
    pub frames: u32,
    /// Messages that never arrived (sequence numbers skipped, less the damaged frames in the
    /// gap, which count as corrupt).
    pub lost: u32,
    /// Damaged frames, frames of another schema and malformed ones.
    pub corrupt: u32,
    /// Per sensor, frames in each of [`CONDITIONS`].
    pub sensors: [[u32; 4]; SEGMENT_COUNT],
}

/// Health of a session so far.
#[derive(Clone, Debug, Default)]
pub struct Health {
    /// The seconds of the recorder's clock in which something arrived, by second: as many as
    /// there were such seconds, however far apart their times (a clock that jumps by months
    /// adds one bin, not millions).
    pub bins: BTreeMap<u64, Bin>,
    pub frames: u64,
    pub lost: u64,
    pub corrupt: u64,
    pub schema_mismatch: u64,
    /// Messages whose sequence number was already seen (duplicates, or overtaken): dropped,
    /// counted here and not as frames.
    pub duplicates: u64,
    pub device: Option<DeviceInfo>,
    pub status: Option<Status>,
    pub statuses: u64,
    /// The sensors' bits in the latest frame.
    pub latest: Option<[SensorStatus; SEGMENT_COUNT]>,
    /// Per sensor, frames in each condition over the whole session.
    pub totals: [[u64; 4]; SEGMENT_COUNT],
    recent: VecDeque<u64>,
    last_us: u64,
}

impl Health {
    pub fn new() -> Self {
        Self::default()
    }

    fn bin(&mut self, host_us: u64) -> &mut Bin {
        self.bins.entry(host_us / 1_000_000).or_default()
    }

    /// Accounts for one message (or rejected frame) that arrived at `host_us`.
    pub fn on_message(&mut self, host_us: u64, r: &Result<Received<HubMessage>, DecodeError>) {
        self.last_us = self.last_us.max(host_us);
        match r {
            Err(e) => {
                if matches!(e.kind, FrameError::SchemaMismatch { .. }) {
                    self.schema_mismatch += 1;
                }
                self.corrupt += 1;
                self.bin(host_us).corrupt += 1;
            }
            Ok(rx) => {
                // The protocol decoder's accounting: a gap is lost messages (less the damaged
                // frames in it, counted above), a number already seen a duplicate, dropped.
                match rx.arrival {
                    Arrival::AfterGap { lost } => {
                        self.lost += u64::from(lost);
                        self.bin(host_us).lost += lost;
                    }
                    Arrival::Behind => {
                        self.duplicates += 1;
                        return;
                    }
                    Arrival::InOrder | Arrival::Restart => {}
                }
                match &rx.msg {
                    HubMessage::Frame(f) => {
                        self.frames += 1;
                        self.recent.push_back(host_us);
                        let mut counts = [[0u32; 4]; SEGMENT_COUNT];
                        for (i, s) in f.sensors.iter().enumerate() {
                            for (k, (_, bit)) in CONDITIONS.iter().enumerate() {
                                let on = if *bit == SensorStatus::FRESH {
                                    !s.has(*bit)
                                } else {
                                    s.has(*bit)
                                };
                                if on {
                                    counts[i][k] += 1;
                                    self.totals[i][k] += 1;
                                }
                            }
                        }
                        let b = self.bin(host_us);
                        b.frames += 1;
                        for (acc, c) in b.sensors.iter_mut().zip(counts) {
                            for k in 0..4 {
                                acc[k] += c[k];
                            }
                        }
                        self.latest = Some(f.sensors);
                    }
                    HubMessage::DeviceInfo(d) => self.device = Some(d.clone()),
                    HubMessage::Status(s) => {
                        self.status = Some(s.clone());
                        self.statuses += 1;
                    }
                    HubMessage::Pong { .. } => {}
                }
            }
        }
    }

    /// Frames received in the second up to `now_us`, per second.
    pub fn rate_hz(&mut self, now_us: u64) -> f64 {
        while self
            .recent
            .front()
            .is_some_and(|&t| t + 1_000_000 <= now_us)
        {
            self.recent.pop_front();
        }
        self.recent.len() as f64
    }

    /// Sensors with a problem in the latest frame, named.
    pub fn sensor_problems(&self) -> Vec<String> {
        let Some(latest) = self.latest else {
            return Vec::new();
        };
        let mut out = Vec::new();
        for (i, s) in latest.iter().enumerate() {
            let name = Segment::ALL[i].name();
            if s.has(SensorStatus::FAILED) {
                out.push(format!("{name} failed"));
            } else {
                let mut what = Vec::new();
                if !s.has(SensorStatus::FRESH) {
                    what.push("stale");
                }
                if s.has(SensorStatus::MAG_DISTURBED) {
                    what.push("mag disturbed");
                }
                if s.has(SensorStatus::SATURATED) {
                    what.push("saturated");
                }
                if !what.is_empty() {
                    out.push(format!("{name} {}", what.join("+")));
                }
            }
        }
        out
    }

    /// The one-line live status.
    pub fn line(&mut self, now_us: u64) -> String {
        let rate = self.rate_hz(now_us);
        let mut s = format!(
            "{:6.1} s  {rate:5.1} Hz  frames {}  lost {}  corrupt {}",
            now_us as f64 * 1e-6,
            self.frames,
            self.lost,
            self.corrupt
        );
        if self.schema_mismatch > 0 {
            s += &format!(" ({} of another protocol version)", self.schema_mismatch);
        }
        if self.duplicates > 0 {
            s += &format!("  duplicates {} (dropped)", self.duplicates);
        }
        if self.latest.is_some() {
            let p = self.sensor_problems();
            let bad = p.len();
            s += &format!("  | sensors {}/{SEGMENT_COUNT} ok", SEGMENT_COUNT - bad);
            if bad > 0 {
                let shown: Vec<_> = p.iter().take(3).cloned().collect();
                s += &format!(": {}", shown.join(", "));
                if bad > 3 {
                    s += &format!(" +{} more", bad - 3);
                }
            }
        }
        if let Some(st) = &self.status {
            s += &format!(
                "  | hub {}{}",
                if st.streaming { "streaming" } else { "idle" },
                if st.calibrated {
                    ", calibrated"
                } else {
                    ", not calibrated"
                }
            );
            if st.frames_skipped > 0 {
                s += &format!(", {} frame times skipped", st.frames_skipped);
            }
            if st.supply_mv > 0 {
                s += &format!(", {:.2} V", st.supply_mv as f64 * 1e-3);
            }
        }
        s
    }

    /// The same as JSON.
    pub fn json(&mut self, now_us: u64) -> serde_json::Value {
        let rate = self.rate_hz(now_us);
        let sensors: Vec<_> = Segment::ALL
            .iter()
            .map(|seg| {
                let i = seg.index();
                let mut o = serde_json::Map::new();
                o.insert("segment".into(), seg.name().into());
                if let Some(l) = self.latest {
                    o.insert("bits".into(), l[i].0.into());
                }
                for (k, (name, _)) in CONDITIONS.iter().enumerate() {
                    o.insert(
                        format!("frames_{}", name.replace(' ', "_")),
                        self.totals[i][k].into(),
                    );
                }
                serde_json::Value::Object(o)
            })
            .collect();
        let mut v = serde_json::json!({
            "t_s": now_us as f64 * 1e-6,
            "rate_hz": rate,
            "frames": self.frames,
            "duplicates": self.duplicates,
            "lost": self.lost,
            "corrupt": self.corrupt,
            "schema_mismatch": self.schema_mismatch,
            "statuses": self.statuses,
            "sensors": sensors,
        });
        if let Some(st) = &self.status {
            v["hub"] = serde_json::json!({
                "streaming": st.streaming,
                "calibrated": st.calibrated,
                "frames_sent": st.frames,
                "frames_skipped": st.frames_skipped,
                "sensor_errors": st.sensor_errors.to_vec(),
                "commands_rejected": st.commands_rejected,
                "supply_mv": st.supply_mv,
            });
        }
        v
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use stride_core::protocol::{Decoder, SegmentFrame};

    #[test]
    fn losses_and_sensor_states_land_in_their_second() {
        let mut stream = Vec::new();
        let mut wire = [0u8; stride_core::protocol::MAX_WIRE];
        let mut f = SegmentFrame::default();
        for seq in 0..10u32 {
            f.sensors = [SensorStatus(SensorStatus::FRESH); SEGMENT_COUNT];
            if seq >= 5 {
                f.sensors[4] = SensorStatus(SensorStatus::FAILED);
            }
            if seq == 3 || seq == 7 {
                continue; // never arrives
            }
            let n =
                stride_core::protocol::encode(&HubMessage::Frame(f), seq, &mut wire).expect("fits");
            stream.push((seq, wire[..n].to_vec()));
        }
        let mut h = Health::new();
        let mut d = Decoder::<HubMessage>::new();
        for (seq, bytes) in &stream {
            let us = *seq as u64 * 300_000; // seq 0..3 in second 0, 4..6 in 1, 7..9 in 2
            d.feed_slice(bytes, |r| h.on_message(us, &r));
        }
        assert_eq!((h.frames, h.lost, h.corrupt), (8, 2, 0));
        assert_eq!(h.bins.len(), 3);
        assert_eq!(
            h.bins[&1].lost, 1,
            "seq 3 was due in second 1 (found missing at seq 4)"
        );
        assert_eq!(h.bins[&2].lost, 1);
        assert_eq!(
            h.totals[4][0], 4,
            "frames 5, 6, 8, 9 flag sensor 4 as failed"
        );
        assert_eq!(
            h.sensor_problems(),
            vec!["right_upper_arm failed".to_string()]
        );
        let line = h.line(2_700_000);
        assert!(
            line.contains("lost 2") && line.contains("sensors 16/17 ok"),
            "{line}"
        );
    }

    #[test]
    fn a_clock_that_jumps_by_months_adds_one_second_not_millions() {
        let mut wire = [0u8; stride_core::protocol::MAX_WIRE];
        let mut h = Health::new();
        let mut d = Decoder::<HubMessage>::new();
        let f = SegmentFrame::default();
        for (seq, us) in [
            (0u32, 0u64),
            (1, 1 << 44),
            (2, (1 << 44) + 10),
            (3, u64::MAX),
        ] {
            let n =
                stride_core::protocol::encode(&HubMessage::Frame(f), seq, &mut wire).expect("fits");
            d.feed_slice(&wire[..n], |r| h.on_message(us, &r));
        }
        assert_eq!(h.frames, 4);
        let seconds: Vec<u64> = h.bins.keys().copied().collect();
        assert_eq!(
            seconds,
            vec![0, (1 << 44) / 1_000_000, u64::MAX / 1_000_000]
        );
        assert_eq!(h.bins[&((1 << 44) / 1_000_000)].frames, 2);
    }
}
