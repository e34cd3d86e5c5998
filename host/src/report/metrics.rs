//! The metrics section: gait parameters per foot, cadence, the agreement with a reference GRF
//! and the analysis' notes (from `metrics.json`).

use super::svg::esc;
use crate::summary::{FootMetrics, MeanSd, Metrics};
use std::fmt::Write;

fn fmt_ms(v: Option<&MeanSd>, digits: usize) -> String {
    match v {
        Some(v) if v.mean.is_finite() && v.sd.is_finite() => {
            format!("{:.digits$} ± {:.digits$}", v.mean, v.sd)
        }
        _ => "–".into(),
    }
}

/// The metrics table and the notes, as HTML.
pub(super) fn metrics_table(m: &Metrics) -> String {
    let mut o =
        String::from("<h2>Metrics</h2><table><tr><th></th><th>right</th><th>left</th></tr>");
    let feet = &m.feet;
    let unit = &feet.right.peak_vertical_grf_unit;
    type Value = fn(&FootMetrics) -> Option<&MeanSd>;
    let _ = write!(
        o,
        "<tr><td>full stances</td><td>{}</td><td>{}</td></tr>",
        feet.right.stances, feet.left.stances
    );
    let rows: [(&str, Value, usize); 3] = [
        ("stride time (s)", |f| f.stride_time_s.as_ref(), 3),
        (
            "stance (% of cycle)",
            |f| f.stance_percent_of_cycle.as_ref(),
            1,
        ),
        (
            "knee flexion range (°)",
            |f| f.knee_flexion_rom_deg.as_ref(),
            1,
        ),
    ];
    for (label, value, d) in rows {
        let _ = write!(
            o,
            "<tr><td>{label}</td><td>{}</td><td>{}</td></tr>",
            fmt_ms(value(&feet.right), d),
            fmt_ms(value(&feet.left), d)
        );
    }
    let _ = write!(
        o,
        "<tr><td>peak vertical GRF ({})</td><td>{}</td><td>{}</td></tr>",
        esc(unit),
        fmt_ms(feet.right.peak_vertical_grf.as_ref(), 1),
        fmt_ms(feet.left.peak_vertical_grf.as_ref(), 1)
    );
    let cad = m
        .cadence_steps_per_min
        .map(|c| format!("{c:.1}"))
        .unwrap_or("–".into());
    let _ = write!(
        o,
        "</table><p>Cadence {cad} steps/min over {:.1} s ({} calibrated of {} frames). Values are mean ± SD across cycles or stances.</p>",
        m.duration_s,
        m.calibrated_frames,
        m.frames
    );
    if let Some(rows) = &m.agreement_with_reference {
        o += "<h3>Agreement with the reference GRF</h3><table><tr><th>foot</th><th>component</th><th>stances</th><th>ρ</th><th></th><th>RMSD</th><th>rRMSD (%)</th><th>magnitude M (%)</th><th>phase P (%)</th></tr>";
        for r in rows {
            let _ = write!(
                o,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{}</td><td>{:.2} {}</td><td>{:.1}</td><td>{:.1}</td><td>{:.1}</td></tr>",
                esc(&r.foot),
                esc(&r.component),
                r.stances,
                r.rho,
                esc(&r.category),
                r.rmsd,
                esc(&r.unit),
                r.rrmsd_percent,
                r.magnitude_percent,
                r.phase_percent,
            );
        }
        o += "</table><p class=\"note\">ρ averaged through Fisher's z; RMSD, rRMSD (Ren 2008), Sprague–Geers M and P, over each full stance of the reference.</p>";
    }
    for n in &m.notes {
        let _ = write!(o, "<p class=\"note\">Note: {}</p>", esc(n));
    }
    o
}
