//! The gait sections: joint angles over the gait cycle and the GRF&M per foot over stance,
//! each as mean ± SD across cycles or stances.

use super::svg::{Plot, Series, COLORS};
use super::Section;
use crate::export::GRF_PREFIX;
use crate::session_analysis::CONTACT_THRESHOLD_N;
use stride_lab::formats::storage::Table;
use stride_lab::gait;

pub(super) fn col(t: &Table, name: &str) -> Option<Vec<f64>> {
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

/// Joint angles over the gait cycle, each side over its own cycles (`ev`: stances by foot).
pub(super) fn joint_angles(a: &Table, ev: &[Vec<gait::Stance>; 2]) -> Section {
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
    Section {
        title: "Joint angles over the gait cycle".into(),
        plots,
        note: super::note(
            "ISB joint coordinate systems from the segment orientations; each side over its own \
             cycles (heel strikes from the hub's contact detection); mean ± 1 SD across cycles.",
        ),
    }
}

/// GRF&M per foot over stance: the hub's, the contacts' prediction and the reference's when
/// there, in %BW with a body weight `bw`.
pub(super) fn ground_reactions(
    g: &Table,
    ev: &[Vec<gait::Stance>; 2],
    reference: Option<&Table>,
    predicted: Option<&Table>,
    bw: Option<f64>,
) -> Section {
    let (unit, scale) = match bw {
        Some(b) if b > 0.0 => ("%BW", 100.0 / b),
        _ => ("N", 1.0),
    };
    let ref_st: Vec<Vec<(f64, f64)>> = (0..2)
        .map(|foot| {
            reference
                .as_ref()
                .and_then(|r| col(r, &format!("{}force_vy", GRF_PREFIX[foot])).map(|fy| (r, fy)))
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
    Section {
        title: "Ground reaction forces and moments per foot".into(),
        plots,
        note: super::note(&note),
    }
}
