//! The metrics section: gait parameters per foot, cadence, the agreement with a reference GRF
//! and the analysis' notes (from `metrics.json`).

use crate::summary::{FootMetrics, MeanSd, Metrics};
use maud::{html, Markup};

fn fmt_ms(v: Option<&MeanSd>, digits: usize) -> String {
    match v {
        Some(v) if v.mean.is_finite() && v.sd.is_finite() => {
            format!("{:.digits$} ± {:.digits$}", v.mean, v.sd)
        }
        _ => "–".into(),
    }
}

/// The metrics table and the notes, as HTML.
pub(super) fn metrics_table(m: &Metrics) -> Markup {
    let feet = &m.feet;
    type Value = fn(&FootMetrics) -> Option<&MeanSd>;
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
    let cad = m
        .cadence_steps_per_min
        .map(|c| format!("{c:.1}"))
        .unwrap_or("–".into());
    html! {
        h2 { "Metrics" }
        table {
            tr { th {} th { "right" } th { "left" } }
            tr { td { "full stances" } td { (feet.right.stances) } td { (feet.left.stances) } }
            @for (label, value, d) in rows {
                tr { td { (label) } td { (fmt_ms(value(&feet.right), d)) } td { (fmt_ms(value(&feet.left), d)) } }
            }
            tr {
                td { "peak vertical GRF (" (feet.right.peak_vertical_grf_unit) ")" }
                td { (fmt_ms(feet.right.peak_vertical_grf.as_ref(), 1)) }
                td { (fmt_ms(feet.left.peak_vertical_grf.as_ref(), 1)) }
            }
        }
        p {
            "Cadence " (cad) " steps/min over " (format!("{:.1}", m.duration_s)) " s ("
            (m.calibrated_frames) " calibrated of " (m.frames)
            " frames). Values are mean ± SD across cycles or stances."
        }
        @if let Some(rows) = &m.agreement_with_reference {
            h3 { "Agreement with the reference GRF" }
            table {
                tr {
                    th { "foot" } th { "component" } th { "stances" } th { "ρ" } th {}
                    th { "RMSD" } th { "rRMSD (%)" } th { "magnitude M (%)" } th { "phase P (%)" }
                }
                @for r in rows {
                    tr {
                        td { (r.foot) } td { (r.component) } td { (r.stances) }
                        td { (format!("{:.3}", r.rho)) } td { (r.category) }
                        td { (format!("{:.2} ", r.rmsd)) (r.unit) }
                        td { (format!("{:.1}", r.rrmsd_percent)) }
                        td { (format!("{:.1}", r.magnitude_percent)) }
                        td { (format!("{:.1}", r.phase_percent)) }
                    }
                }
            }
            p.note {
                "ρ averaged through Fisher's z; RMSD, rRMSD (Ren 2008), Sprague–Geers M and P, over each full stance of the reference."
            }
        }
        @for n in &m.notes {
            p.note { "Note: " (n) }
        }
    }
}
