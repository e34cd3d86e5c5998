//! `stride report`: one self-contained HTML page (inline SVG and CSS, no network) from an
//! analysis folder — joint angles over the gait cycle, GRF&M per foot over stance (mean ± SD,
//! the reference when given), the kinetics files that are there (inverse dynamics, muscle
//! forces, joint reaction forces, predicted GRF&M), the metrics table, sensor health and data
//! loss over the session. What is absent is listed, not guessed.
//!
//! - [`inputs`]: the folder's files as read, the summary through [`crate::summary`];
//! - [`gait`]: the joint angle and GRF&M sections;
//! - [`kinetics`]: the kinetics files' section;
//! - [`health`]: the session health section;
//! - [`metrics`]: the metrics table;
//! - [`page`]: the HTML page around them;
//! - [`svg`]: the plots.

mod gait;
mod health;
mod inputs;
mod kinetics;
mod metrics;
mod page;
pub mod svg;

use inputs::Inputs;
use std::path::Path;
use svg::Plot;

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

/// One section of the page: its title, its plots and a note.
struct Section {
    title: String,
    plots: Vec<Plot>,
    note: maud::Markup,
}

/// A section's note: one paragraph of text.
fn note(text: &str) -> maud::Markup {
    maud::html! { p.note { (text) } }
}

/// Builds the report from the files in `dir`.
pub fn build(dir: &Path) -> Report {
    let mut unreadable = Vec::new();
    let inputs = Inputs::read(dir, &mut unreadable);
    let mut missing: Vec<String> = KNOWN
        .iter()
        .filter(|(f, _)| !dir.join(f).is_file())
        .map(|(f, what)| format!("{f} ({what})"))
        .collect();
    let mut sections = Vec::new();
    if let (Some(a), Some(ev)) = (&inputs.angles, &inputs.events) {
        sections.push(gait::joint_angles(a, ev));
    }
    if let (Some(g), Some(ev)) = (&inputs.grf, &inputs.events) {
        sections.push(gait::ground_reactions(
            g,
            ev,
            inputs.reference.as_ref(),
            inputs.predicted.as_ref(),
            inputs.body_weight(),
        ));
    }
    sections.extend(kinetics::kinetics(dir, &mut missing, &mut unreadable));
    if let Some(s) = &inputs.session {
        sections.push(health::session_health(s));
    }
    let (html, plots) = page::page(
        dir,
        inputs.session.as_ref(),
        inputs.metrics.as_ref(),
        &sections,
        &missing,
        &unreadable,
    );
    Report {
        html,
        plots,
        missing,
        unreadable,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use stride_lab::formats::storage::Table;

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
