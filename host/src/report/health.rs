//! The session health section: frames, losses and sensor flags per second of the recorder's
//! clock, and each sensor's flagged frames (from `session.json`).

use super::svg::{Plot, Series, COLORS};
use super::Section;
use crate::summary::{Session, PER_SECOND_COLUMNS};
use maud::html;

/// Sensor health and data loss over the session.
pub(super) fn session_health(s: &Session) -> Section {
    let ps = &s.per_second;
    let t: Vec<f64> = (0..ps.rows.len())
        .map(|i| ps.second(i) as f64 + 0.5)
        .collect();
    // A column the file lacks is drawn as nothing, not as zeros.
    let get = |k: usize| -> Vec<f64> {
        ps.values(PER_SECOND_COLUMNS[k + 1])
            .map(|v| v.into_iter().map(|x| x as f64).collect())
            .unwrap_or_else(|| vec![f64::NAN; ps.rows.len()])
    };
    let rate = Plot {
        id: "frame-rate".into(),
        title: "Frames received per second".into(),
        x_label: "session time (s, recorder clock)".into(),
        y_label: "frames per second (Hz)".into(),
        series: vec![Series::new("frames", t.clone(), get(0), COLORS[0])],
    };
    let mut lost = Series::new("lost", t.clone(), get(1), COLORS[1]);
    lost.dashed = false;
    let loss = Plot {
        id: "data-loss".into(),
        title: "Data loss and sensor flags per second".into(),
        x_label: "session time (s, recorder clock)".into(),
        y_label: "count per second".into(),
        series: vec![
            lost,
            Series::new("corrupt frames", t.clone(), get(2), COLORS[3]),
            Series::new("sensor flags (all sensors)", t, get(3), COLORS[4]),
        ],
    };
    let summary = format!(
        "{} frames, {} lost, {} corrupt, {} of another protocol version. {}",
        s.frames, s.lost, s.corrupt, s.schema_mismatch, s.integrity
    );
    let cell = |n: u64| {
        html! { td class=[(n > 0).then_some("warn")] { (n) } }
    };
    let note = html! {
        p { (summary) }
        table {
            tr {
                th { "segment" } th { "failed" } th { "magnetically disturbed" }
                th { "saturated" } th { "stale" }
            }
            @for r in &s.sensors {
                tr {
                    td { (r.segment) }
                    (cell(r.failed)) (cell(r.mag_disturbed)) (cell(r.saturated)) (cell(r.stale))
                }
            }
        }
        p.note { "Frames in which each sensor was flagged by the hub." }
    };
    Section {
        title: "Sensor health and data loss".into(),
        plots: vec![rate, loss],
        note,
    }
}
