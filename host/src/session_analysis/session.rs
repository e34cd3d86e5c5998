//! The recording's health and provenance as `session.json` ([`Session`]).

use crate::recording::Recording;
use crate::summary::{self, PerSecond, SensorTotals, Session, PER_SECOND_COLUMNS};
use stride_core::body::Segment;

/// The recording's health and provenance, for the report (`session.json`).
pub fn session_summary(rec: &Recording) -> Session {
    let h = &rec.health;
    let rows = h
        .bins
        .iter()
        .map(|(&second, b)| {
            let flagged: u32 = b.sensors.iter().map(|s| s[0] + s[1] + s[2] + s[3]).sum();
            let counts = [b.frames, b.lost, b.corrupt, flagged].map(u64::from);
            [second].into_iter().chain(counts).collect()
        })
        .collect();
    let sensors = Segment::ALL
        .iter()
        .map(|s| {
            let t = h.totals[s.index()];
            SensorTotals {
                failed: t[0],
                mag_disturbed: t[1],
                saturated: t[2],
                segment: s.name().into(),
                stale: t[3],
            }
        })
        .collect();
    Session {
        corrupt: rec.stats.corrupt,
        device: rec.decoded.device.as_ref().map(|d| summary::Device {
            board: d.board.as_str().into(),
            firmware: d.firmware_version.as_str().into(),
            frame_rate_hz: d.frame_rate_hz,
            protocol: d.protocol_version,
            sample_rate_hz: d.sample_rate_hz,
            sensors_present: d.sensors_present,
        }),
        ended_cleanly: rec.ended_cleanly,
        frames: rec.decoded.frames.len(),
        integrity: rec.describe_integrity(),
        lost: rec.stats.lost,
        notes: rec.notes.iter().map(|(_, n)| n.clone()).collect(),
        per_second: PerSecond {
            columns: PER_SECOND_COLUMNS.map(String::from).to_vec(),
            rows,
        },
        recording: rec.path.display().to_string(),
        schema_mismatch: rec.stats.schema_mismatch,
        sensors,
    }
}
