//! The kinetics section: the host pipeline's OpenSim-format outputs in the folder (inverse
//! dynamics, muscle forces, joint reaction forces and moments, predicted GRF&M) as time series.

use super::inputs::read_table;
use super::svg::{Plot, Series, COLORS};
use super::Section;
use std::path::{Path, PathBuf};
use stride_lab::formats::storage::Table;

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

/// The kinetics files in `dir` as plots; those looked for and absent are added to `missing`,
/// those that cannot be read to `unreadable`. None if there are none.
pub(super) fn kinetics(
    dir: &Path,
    missing: &mut Vec<String>,
    unreadable: &mut Vec<String>,
) -> Option<Section> {
    let mut kin = Vec::new();
    if let Some(t) = read_table(dir, "inverse_dynamics.sto", unreadable) {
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
    if let Some(t) = read_table(dir, "muscle_forces.sto", unreadable) {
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
        if let Some(t) = read_table(dir, name, unreadable) {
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
    if kin.is_empty() {
        return None;
    }
    Some(Section {
        title: "Kinetics (host musculoskeletal analysis)".into(),
        plots: kin,
        note: super::note("From stride analyze's OpenSim-format outputs in this folder."),
    })
}
