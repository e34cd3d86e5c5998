//! `stride report`: one self-contained HTML page (inline SVG and CSS, no network) from an
//! analysis folder — joint angles over the gait cycle, GRF&M per foot over stance (mean ± SD,
//! the reference when given), the kinetics files that are there (inverse dynamics, muscle
//! forces, joint reaction forces, predicted GRF&M), the metrics table, sensor health and data
//! loss over the session. What is absent is listed, not guessed.

pub mod svg;

use crate::export::GRF_PREFIX;
use stride_lab::gait;
use stride_lab::formats::storage::Table;
use crate::session_analysis::CONTACT_THRESHOLD_N;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use svg::{esc, Plot, Series, COLORS};

/// The files a report looks for, and what each holds.
pub const KNOWN: [(&str, &str); 9] = [
    ("joint_angles.mot", "joint angles"),
    ("hub_grf.mot", "the hub's GRF&M per foot"),
    ("gait_events.csv", "gait events"),
    ("metrics.json", "metrics"),
    ("session.json", "session health"),
    ("reference_grf.mot", "reference GRF (force plates)"),
    ("inverse_dynamics.sto", "joint moments (inverse dynamics)"),
    ("muscle_forces.sto", "muscle forces"),
    (
        "predicted_grf.mot",
        "GRF&M predicted by the foot contact actuators",
    ),
];

/// A finished report.
pub struct Report {
    pub html: String,
    pub plots: usize,
    /// Known inputs that were not in the folder.
    pub missing: Vec<String>,
    /// Inputs that could not be read (file: why).
    pub unreadable: Vec<String>,
}

fn read_table(dir: &Path, name: &str, unreadable: &mut Vec<String>) -> Option<Table> {
    let p = dir.join(name);
    if !p.is_file() {
        return None;
    }
    match Table::read(&p) {
        Ok(t) => Some(t),
        Err(e) => {
            unreadable.push(e.to_string());
            None
        }
    }
}

fn read_json(dir: &Path, name: &str, unreadable: &mut Vec<String>) -> Option<serde_json::Value> {
    let p = dir.join(name);
    let text = std::fs::read_to_string(&p).ok()?;
    match serde_json::from_str(&text) {
        Ok(v) => Some(v),
        Err(e) => {
            unreadable.push(format!("{}:{}: {e}", p.display(), e.line()));
            None
        }
    }
}

/// Gait events by foot (0 right, 1 left) from gait_events.csv.
fn read_events(dir: &Path, unreadable: &mut Vec<String>) -> Option<[Vec<gait::Stance>; 2]> {
    let p = dir.join("gait_events.csv");
    let text = std::fs::read_to_string(&p).ok()?;
    let mut out = [Vec::new(), Vec::new()];
    for (i, line) in text.lines().enumerate().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let parsed = match f.as_slice() {
            [foot, hs, to] => match (hs.trim().parse::<f64>(), to.trim().parse::<f64>()) {
                (Ok(h), Ok(t)) => match *foot {
                    "right" => Some((0, h, t)),
                    "left" => Some((1, h, t)),
                    _ => None,
                },
                _ => None,
            },
            _ => None,
        };
        match parsed {
            Some((k, h, t)) => out[k].push(gait::Stance {
                heel_strike: h,
                toe_off: t,
            }),
            None => {
                unreadable.push(format!(
                    "{}:{}: expected 'right|left,heel_strike_s,toe_off_s', found '{line}'",
                    p.display(),
                    i + 1
                ));
                return None;
            }
        }
    }
    Some(out)
}

fn col(t: &Table, name: &str) -> Option<Vec<f64>> {
    t.column(name).map(|c| t.column_values(c))
}

fn pct() -> Vec<f64> {
    (0..101).map(|i| i as f64).collect()
}

/// Mean ± SD of `y` over `intervals` as a series, if any interval fits.
fn normalised_series(
    name: &str,
    t: &[f64],
    y: &[f64],
    intervals: &[(f64, f64)],
    color: &'static str,
) -> Option<Series> {
    let curves = gait::normalised(t, y, intervals);
    let (m, sd) = gait::mean_sd(&curves)?;
    let mut s = Series::new(format!("{name} (n = {})", curves.len()), pct(), m, color);
    s.band = Some(sd);
    Some(s)
}

fn time_series_plot(id: &str, title: &str, t: &Table, cols: &[usize], unit: &str) -> Plot {
    Plot {
        id: id.into(),
        title: title.into(),
        x_label: "time (s)".into(),
        y_label: unit.into(),
        series: cols
            .iter()
            .enumerate()
            .map(|(k, &c)| {
                Series::new(
                    t.labels[c].clone(),
                    t.time.clone(),
                    t.column_values(c),
                    COLORS[k % COLORS.len()],
                )
            })
            .collect(),
    }
}

/// Builds the report from the files in `dir`.
pub fn build(dir: &Path) -> Report {
    let mut unreadable = Vec::new();
    let metrics = read_json(dir, "metrics.json", &mut unreadable);
    let session = read_json(dir, "session.json", &mut unreadable);
    let angles = read_table(dir, "joint_angles.mot", &mut unreadable);
    let grf = read_table(dir, "hub_grf.mot", &mut unreadable);
    let reference = read_table(dir, "reference_grf.mot", &mut unreadable);
    let predicted = read_table(dir, "predicted_grf.mot", &mut unreadable);
    let events = read_events(dir, &mut unreadable);
    let mut missing: Vec<String> = KNOWN
        .iter()
        .filter(|(f, _)| !dir.join(f).is_file())
        .map(|(f, what)| format!("{f} ({what})"))
        .collect();
    let mass = metrics.as_ref().and_then(|m| m["body"]["mass_kg"].as_f64());
    let bw = mass.map(|m| m * crate::session_analysis::GRAVITY);
    let mut sections: Vec<(String, Vec<Plot>, String)> = Vec::new();

    // Joint angles over the gait cycle.
    if let (Some(a), Some(ev)) = (&angles, &events) {
        let cyc = [gait::cycles(&ev[0]), gait::cycles(&ev[1])];
        let mut plots = Vec::new();
        for (id, title, r, l, sign) in [
            (
                "hip-flexion",
                "Hip flexion (+) / extension",
                "hip_flexion_r",
                "hip_flexion_l",
                1.0,
            ),
            (
                "hip-adduction",
                "Hip adduction (+) / abduction",
                "hip_adduction_r",
                "hip_adduction_l",
                1.0,
            ),
            (
                "knee-flexion",
                "Knee flexion (+)",
                "knee_angle_r",
                "knee_angle_l",
                -1.0,
            ),
            (
                "ankle",
                "Ankle dorsiflexion (+) / plantarflexion",
                "ankle_angle_r",
                "ankle_angle_l",
                1.0,
            ),
        ] {
            let mut series = Vec::new();
            for (k, (c, side)) in [(r, "right"), (l, "left")].iter().enumerate() {
                if let Some(y) = col(a, c) {
                    let y: Vec<f64> = y.iter().map(|v| v * sign).collect();
                    if let Some(s) = normalised_series(side, &a.time, &y, &cyc[k], COLORS[k]) {
                        series.push(s);
                    }
                }
            }
            plots.push(Plot {
                id: id.into(),
                title: title.into(),
                x_label: "gait cycle (%, heel strike to heel strike)".into(),
                y_label: "angle (°)".into(),
                series,
            });
        }
        sections.push((
            "Joint angles over the gait cycle".into(),
            plots,
            "ISB joint coordinate systems from the segment orientations; each side over its own \
             cycles (heel strikes from the hub's contact detection); mean ± 1 SD across cycles."
                .into(),
        ));
    }

    // GRF&M per foot over stance.
    if let (Some(g), Some(ev)) = (&grf, &events) {
        let (unit, scale) = match bw {
            Some(b) if b > 0.0 => ("%BW", 100.0 / b),
            _ => ("N", 1.0),
        };
        let ref_st: Vec<Vec<(f64, f64)>> = (0..2)
            .map(|foot| {
                reference
                    .as_ref()
                    .and_then(|r| {
                        col(r, &format!("{}force_vy", GRF_PREFIX[foot])).map(|fy| (r, fy))
                    })
                    .map(|(r, fy)| {
                        gait::stances_from_force(&r.time, &fy, CONTACT_THRESHOLD_N)
                            .iter()
                            .map(|s| (s.heel_strike, s.toe_off))
                            .collect()
                    })
                    .unwrap_or_default()
            })
            .collect();
        let mut plots = Vec::new();
        for (id, title, key, yunit, sc) in [
            (
                "grf-vertical",
                "Vertical ground reaction force",
                "force_vy",
                unit,
                scale,
            ),
            (
                "grf-ap",
                "Anteroposterior GRF (+ forward)",
                "force_vx",
                unit,
                scale,
            ),
            (
                "grf-ml",
                "Mediolateral GRF (+ right)",
                "force_vz",
                unit,
                scale,
            ),
            (
                "grm-free",
                "Free moment (about vertical)",
                "torque_y",
                "N·m",
                1.0,
            ),
        ] {
            let mut series = Vec::new();
            for (foot, side) in [(0, "right"), (1, "left")] {
                let st: Vec<(f64, f64)> = ev[foot]
                    .iter()
                    .map(|s| (s.heel_strike, s.toe_off))
                    .collect();
                if let Some(y) = col(g, &format!("{}{key}", GRF_PREFIX[foot])) {
                    let y: Vec<f64> = y.iter().map(|v| v * sc).collect();
                    if let Some(s) =
                        normalised_series(&format!("{side}, hub"), &g.time, &y, &st, COLORS[foot])
                    {
                        series.push(s);
                    }
                }
                if let Some(p) = &predicted {
                    if let Some(y) = col(p, &format!("{}{key}", GRF_PREFIX[foot])) {
                        let y: Vec<f64> = y.iter().map(|v| v * sc).collect();
                        if let Some(s) = normalised_series(
                            &format!("{side}, predicted by contacts"),
                            &p.time,
                            &y,
                            &st,
                            COLORS[(foot + 4) % COLORS.len()],
                        ) {
                            series.push(s);
                        }
                    }
                }
                if let Some(r) = &reference {
                    if let Some(y) = col(r, &format!("{}{key}", GRF_PREFIX[foot])) {
                        let y: Vec<f64> = y.iter().map(|v| v * sc).collect();
                        if let Some(mut s) = normalised_series(
                            &format!("{side}, reference"),
                            &r.time,
                            &y,
                            &ref_st[foot],
                            COLORS[foot + 2],
                        ) {
                            s.dashed = true;
                            series.push(s);
                        }
                    }
                }
            }
            plots.push(Plot {
                id: id.into(),
                title: title.into(),
                x_label: "stance (%, heel strike to toe off)".into(),
                y_label: format!(
                    "{} ({yunit})",
                    if key.starts_with("torque") {
                        "moment"
                    } else {
                        "force"
                    }
                ),
                series,
            });
        }
        let mut note = String::from(
            "The hub's estimate per foot (whole-body Newton–Euler, split between the feet), over \
             each full stance; mean ± 1 SD across stances.",
        );
        if reference.is_some() {
            note += " Dashed: the reference (its own stances, vertical force above 20 N).";
        } else {
            note += " No reference was given (stride analyze --reference <grf.mot>).";
        }
        sections.push((
            "Ground reaction forces and moments per foot".into(),
            plots,
            note,
        ));
    }

    // Kinetics from the host pipeline, when present.
    let mut kin = Vec::new();
    if let Some(t) = read_table(dir, "inverse_dynamics.sto", &mut unreadable) {
        let mut cols: Vec<usize> = (0..t.labels.len())
            .filter(|&c| {
                let l = &t.labels[c];
                (l.contains("hip_flexion") || l.contains("knee_angle") || l.contains("ankle_angle"))
                    && l.ends_with("moment")
            })
            .collect();
        if cols.is_empty() {
            cols = (0..t.labels.len().min(6)).collect();
        }
        kin.push(time_series_plot(
            "inverse-dynamics",
            "Joint moments (inverse dynamics)",
            &t,
            &cols,
            "moment (N·m)",
        ));
    }
    if let Some(t) = read_table(dir, "muscle_forces.sto", &mut unreadable) {
        let mut by_peak: Vec<(usize, f64)> = (0..t.labels.len())
            .filter(|&c| !t.labels[c].starts_with("reserve") && !t.labels[c].contains("residual"))
            .map(|c| (c, t.column_values(c).iter().cloned().fold(0.0, f64::max)))
            .collect();
        by_peak.sort_by(|a, b| b.1.total_cmp(&a.1));
        let cols: Vec<usize> = by_peak.iter().take(8).map(|p| p.0).collect();
        kin.push(time_series_plot(
            "muscle-forces",
            "Muscle forces (the 8 largest)",
            &t,
            &cols,
            "force (N)",
        ));
    }
    let mut extra: Vec<PathBuf> = std::fs::read_dir(dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    extra.sort();
    let (mut saw_jrf, mut saw_pgrf) = (false, false);
    for p in &extra {
        let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
        let is_jrf =
            name.contains("reaction") && (name.ends_with(".sto") || name.ends_with(".mot"));
        let is_pgrf = name.contains("predicted") && name.contains("grf");
        if !(is_jrf || is_pgrf) {
            continue;
        }
        saw_jrf |= is_jrf;
        saw_pgrf |= is_pgrf;
        if let Some(t) = read_table(dir, name, &mut unreadable) {
            let cols: Vec<usize> = (0..t.labels.len().min(9)).collect();
            let title = if is_jrf {
                "Joint reaction forces and moments"
            } else {
                "Predicted GRF&M"
            };
            kin.push(time_series_plot(
                &name.replace('.', "-"),
                &format!("{title} ({name})"),
                &t,
                &cols,
                "force (N) / moment (N·m)",
            ));
        }
    }
    if !saw_jrf {
        missing.push("*reaction*.sto (joint reaction forces and moments)".into());
    }
    if !saw_pgrf {
        missing.push("*predicted*grf*.sto (GRF&M predicted by the musculoskeletal model)".into());
    }
    if !kin.is_empty() {
        sections.push((
            "Kinetics (host musculoskeletal analysis)".into(),
            kin,
            "From stride analyze's OpenSim-format outputs in this folder.".into(),
        ));
    }

    // Session health.
    if let Some(s) = &session {
        if let Some(rows) = s["per_second"]["rows"].as_array() {
            let t: Vec<f64> = (0..rows.len()).map(|i| i as f64 + 0.5).collect();
            let get = |k: usize| -> Vec<f64> {
                rows.iter()
                    .map(|r| r[k].as_f64().unwrap_or(f64::NAN))
                    .collect()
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
            let mut table = String::from(
                "<table><tr><th>segment</th><th>failed</th><th>magnetically disturbed</th><th>saturated</th><th>stale</th></tr>",
            );
            for r in s["sensors"].as_array().cloned().unwrap_or_default() {
                let cell = |k: &str| {
                    let n = r[k].as_u64().unwrap_or(0);
                    format!("<td class=\"{}\">{n}</td>", if n > 0 { "warn" } else { "" })
                };
                let _ = write!(
                    table,
                    "<tr><td>{}</td>{}{}{}{}</tr>",
                    esc(r["segment"].as_str().unwrap_or("?")),
                    cell("failed"),
                    cell("mag_disturbed"),
                    cell("saturated"),
                    cell("stale")
                );
            }
            table +=
                "</table><p class=\"note\">Frames in which each sensor was flagged by the hub.</p>";
            let summary = format!(
                "{} frames, {} lost, {} corrupt, {} of another protocol version. {}",
                s["frames"],
                s["lost"],
                s["corrupt"],
                s["schema_mismatch"],
                esc(s["integrity"].as_str().unwrap_or(""))
            );
            sections.push((
                "Sensor health and data loss".into(),
                vec![rate, loss],
                format!("<p>{summary}</p>{table}"),
            ));
        }
    }

    // Assemble.
    let mut plots = 0;
    let mut body = String::new();
    let _ = write!(
        body,
        "<h1>stride report</h1><p class=\"meta\">{}</p>",
        esc(&dir.display().to_string())
    );
    if let Some(s) = &session {
        let dev = &s["device"];
        let _ = write!(
            body,
            "<p>Recording <code>{}</code>; hub {} firmware {} (protocol v{}), {} Hz frames.</p>",
            esc(s["recording"].as_str().unwrap_or("?")),
            esc(dev["board"].as_str().unwrap_or("unknown")),
            esc(dev["firmware"].as_str().unwrap_or("?")),
            dev["protocol"],
            dev["frame_rate_hz"]
        );
    }
    if let Some(m) = &metrics {
        body += &metrics_table(m);
    }
    for (title, ps, note) in &sections {
        let _ = write!(body, "<h2>{}</h2>", esc(title));
        if note.starts_with('<') {
            body += note;
        } else {
            let _ = write!(body, "<p class=\"note\">{}</p>", esc(note));
        }
        body += "<div class=\"plots\">";
        for p in ps {
            match p.svg() {
                Some(svg) => {
                    plots += 1;
                    body += &svg;
                }
                None => {
                    let _ = write!(
                        body,
                        "<p class=\"empty\">{}: no complete cycle or stance to show.</p>",
                        esc(&p.title)
                    );
                }
            }
        }
        body += "</div>";
    }
    body += "<h2>Not in this folder</h2>";
    if missing.is_empty() && unreadable.is_empty() {
        body += "<p>Everything the report looks for was there.</p>";
    } else {
        body += "<ul>";
        for m in &missing {
            let _ = write!(body, "<li>{} — not shown</li>", esc(m));
        }
        for u in &unreadable {
            let _ = write!(body, "<li class=\"warn\">could not read: {}</li>", esc(u));
        }
        body += "</ul>";
    }
    let html = format!(
        r#"<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>stride report</title>
<meta name="viewport" content="width=device-width, initial-scale=1">
<style>
body{{font-family:system-ui,-apple-system,"Segoe UI",sans-serif;margin:24px auto;max-width:1400px;color:#222;padding:0 16px}}
h1{{font-size:24px}} h2{{font-size:19px;margin-top:32px;border-bottom:1px solid #ccc}}
.plots{{display:flex;flex-wrap:wrap;gap:12px}} svg.plot{{background:#fff;border:1px solid #ddd}}
svg .title{{font-size:14px;font-weight:600}} svg .tick{{font-size:11px;fill:#444}} svg .axis{{font-size:12px}}
svg .legend{{font-size:11px}} svg .grid{{stroke:#eee}} svg .frame{{fill:none;stroke:#888}}
table{{border-collapse:collapse;margin:8px 0}} td,th{{border:1px solid #ccc;padding:3px 8px;text-align:right}}
td:first-child,th:first-child{{text-align:left}} .warn{{color:#b00;font-weight:600}} .note,.meta{{color:#555;font-size:13px}}
</style>
<script>
// Self-check for headless rendering: any script error, console error or empty plot is reported
// in <body data-check>.
(function(){{
  function fail(m){{ if(document.body) document.body.setAttribute('data-check','error: '+m); window.__strideError=m; }}
  window.onerror=function(m){{ fail(String(m)); }};
  var ce=console.error; console.error=function(){{ fail(Array.prototype.join.call(arguments,' ')); ce.apply(console,arguments); }};
  window.addEventListener('load',function(){{
    if(window.__strideError){{ fail(window.__strideError); return; }}
    var empty=[]; var svgs=document.querySelectorAll('svg.plot');
    svgs.forEach(function(s){{ var n=0; s.querySelectorAll('path.series').forEach(function(p){{ if((p.getAttribute('d')||'').split('L').length>2 && p.getTotalLength()>0) n++; }}); if(!n) empty.push(s.id); }});
    document.body.setAttribute('data-check', empty.length ? 'empty plots: '+empty.join(' ') : 'ok '+svgs.length+' plots');
  }});
}})();
</script>
</head><body>
{body}
</body></html>
"#
    );
    Report {
        html,
        plots,
        missing,
        unreadable,
    }
}

fn fmt_ms(v: &serde_json::Value, digits: usize) -> String {
    match (v["mean"].as_f64(), v["sd"].as_f64()) {
        (Some(m), Some(s)) => format!("{m:.digits$} ± {s:.digits$}"),
        _ => "–".into(),
    }
}

fn metrics_table(m: &serde_json::Value) -> String {
    let mut o =
        String::from("<h2>Metrics</h2><table><tr><th></th><th>right</th><th>left</th></tr>");
    let feet = &m["feet"];
    let unit = feet["right"]["peak_vertical_grf_unit"]
        .as_str()
        .unwrap_or("");
    for (label, key, d) in [
        ("full stances", "stances", 0),
        ("stride time (s)", "stride_time_s", 3),
        ("stance (% of cycle)", "stance_percent_of_cycle", 1),
        ("knee flexion range (°)", "knee_flexion_rom_deg", 1),
    ] {
        let cell = |f: &str| {
            let v = &feet[f][key];
            if v.is_number() {
                v.to_string()
            } else {
                fmt_ms(v, d)
            }
        };
        let _ = write!(
            o,
            "<tr><td>{label}</td><td>{}</td><td>{}</td></tr>",
            cell("right"),
            cell("left")
        );
    }
    let _ = write!(
        o,
        "<tr><td>peak vertical GRF ({})</td><td>{}</td><td>{}</td></tr>",
        esc(unit),
        fmt_ms(&feet["right"]["peak_vertical_grf"], 1),
        fmt_ms(&feet["left"]["peak_vertical_grf"], 1)
    );
    let cad = m["cadence_steps_per_min"]
        .as_f64()
        .map(|c| format!("{c:.1}"))
        .unwrap_or("–".into());
    let _ = write!(
        o,
        "</table><p>Cadence {cad} steps/min over {:.1} s ({} calibrated of {} frames). Values are mean ± SD across cycles or stances.</p>",
        m["duration_s"].as_f64().unwrap_or(f64::NAN),
        m["calibrated_frames"],
        m["frames"]
    );
    if let Some(rows) = m["agreement_with_reference"].as_array() {
        o += "<h3>Agreement with the reference GRF</h3><table><tr><th>foot</th><th>component</th><th>stances</th><th>ρ</th><th></th><th>RMSD</th><th>rRMSD (%)</th><th>magnitude M (%)</th><th>phase P (%)</th></tr>";
        for r in rows {
            let _ = write!(
                o,
                "<tr><td>{}</td><td>{}</td><td>{}</td><td>{:.3}</td><td>{}</td><td>{:.2} {}</td><td>{:.1}</td><td>{:.1}</td><td>{:.1}</td></tr>",
                esc(r["foot"].as_str().unwrap_or("")),
                esc(r["component"].as_str().unwrap_or("")),
                r["stances"],
                r["rho"].as_f64().unwrap_or(f64::NAN),
                esc(r["category"].as_str().unwrap_or("")),
                r["rmsd"].as_f64().unwrap_or(f64::NAN),
                esc(r["unit"].as_str().unwrap_or("")),
                r["rrmsd_percent"].as_f64().unwrap_or(f64::NAN),
                r["magnitude_percent"].as_f64().unwrap_or(f64::NAN),
                r["phase_percent"].as_f64().unwrap_or(f64::NAN),
            );
        }
        o += "</table><p class=\"note\">ρ averaged through Fisher's z; RMSD, rRMSD (Ren 2008), Sprague–Geers M and P, over each full stance of the reference.</p>";
    }
    if let Some(notes) = m["notes"].as_array() {
        for n in notes {
            let _ = write!(
                o,
                "<p class=\"note\">Note: {}</p>",
                esc(n.as_str().unwrap_or(""))
            );
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table(labels: &[&str]) -> Table {
        let time: Vec<f64> = (0..50).map(|i| i as f64 * 0.01).collect();
        Table {
            name: "test".into(),
            in_degrees: false,
            labels: labels.iter().map(|s| s.to_string()).collect(),
            rows: time
                .iter()
                .map(|t| {
                    labels
                        .iter()
                        .enumerate()
                        .map(|(k, _)| (t * 6.0 + k as f64).sin())
                        .collect()
                })
                .collect(),
            time,
        }
    }

    #[test]
    fn kinetics_files_are_plotted_when_present_and_listed_when_absent() {
        let dir = std::env::temp_dir().join(format!("stride-report-unit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        let r = build(&dir);
        assert_eq!(r.plots, 0);
        assert!(r
            .missing
            .iter()
            .any(|m| m.starts_with("inverse_dynamics.sto")));
        assert!(r.missing.iter().any(|m| m.contains("reaction")));
        table(&[
            "hip_flexion_r_moment",
            "knee_angle_r_moment",
            "pelvis_tx_force",
        ])
        .write(dir.join("inverse_dynamics.sto"))
        .expect("write");
        table(&["ankle_r_force_ap", "knee_r_force_pd"])
            .write(dir.join("joint_reaction_forces.sto"))
            .expect("write");
        std::fs::write(dir.join("muscle_forces.sto"), "not a table").expect("write");
        let r = build(&dir);
        assert_eq!(r.plots, 2, "inverse dynamics and joint reaction forces");
        assert!(r.html.contains("id=\"inverse-dynamics\"") && r.html.contains("knee_r_force_pd"));
        assert!(
            !r.html.contains(">pelvis_tx_force<"),
            "only the hip, knee and ankle moments"
        );
        assert!(!r.missing.iter().any(|m| m.contains("reaction")));
        assert_eq!(r.unreadable.len(), 1, "{:?}", r.unreadable);
        assert!(r.unreadable[0].contains("muscle_forces.sto"));
    }
}
