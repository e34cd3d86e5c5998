//! The gait part of an analysis: joint angles, the hub's stances and gait events, and each
//! foot's gait parameters.

use super::{unit, AnalysisError};
use crate::export::{self, GRF_PREFIX};
use crate::summary::{FootMetrics, MeanSd};
use stride_core::protocol::{Contact, SegmentFrame};
use stride_lab::formats::storage::Table;
use stride_lab::gait::{self, Stance};

/// One foot's stances from the hub's contact states.
pub fn hub_stances(frames: &[&SegmentFrame], foot: usize) -> Vec<Stance> {
    let t: Vec<f64> = frames.iter().map(|f| f.t.micros as f64 * 1e-6).collect();
    let c: Vec<bool> = frames
        .iter()
        .map(|f| f.feet[foot].contact == Contact::Stance)
        .collect();
    gait::stances(&t, &c)
}

/// Joint angles, in chunks so long recordings show progress.
pub(super) fn joint_angles(
    cal: &[&SegmentFrame],
    total: u64,
    progress: &mut dyn FnMut(u64, u64, &str),
) -> Table {
    let mut angles = export::joint_angles(&[]);
    for (k, chunk) in cal.chunks(2400).enumerate() {
        let t = export::joint_angles(chunk);
        angles.time.extend(t.time);
        angles.rows.extend(t.rows);
        progress((k * 2400 + chunk.len()) as u64, total, "joint angles");
    }
    angles
}

/// `gait_events.csv`: each foot's heel strikes and toe offs.
pub(super) fn gait_events_csv(st: &[Vec<Stance>; 2]) -> String {
    let mut csv = String::from("foot,heel_strike_s,toe_off_s\n");
    for (foot, name) in [(0, "right"), (1, "left")] {
        for s in &st[foot] {
            csv += &format!("{name},{:.6},{:.6}\n", s.heel_strike, s.toe_off);
        }
    }
    csv
}

/// One foot's gait parameters over its stances `st`: stride time, stance as a share of the
/// cycle, peak vertical GRF (%BW with a body weight `bw`, else N), knee flexion range.
pub(super) fn foot_metrics(
    st: &[Stance],
    foot: usize,
    grf: &Table,
    angles: &Table,
    bw: f64,
) -> Result<FootMetrics, AnalysisError> {
    let t = &grf.time;
    let cyc = gait::cycles(st);
    let stride: Vec<f64> = cyc.iter().map(|(a, b)| b - a).collect();
    let stance_pct: Vec<f64> = st
        .windows(2)
        .map(|w| (w[0].toe_off - w[0].heel_strike) / (w[1].heel_strike - w[0].heel_strike) * 100.0)
        .collect();
    let fy_col = grf
        .column(&format!("{}force_vy", GRF_PREFIX[foot]))
        .ok_or(AnalysisError::MissingColumn("vertical force"))?;
    let fy = grf.column_values(fy_col);
    let peaks: Vec<f64> = st
        .iter()
        .filter_map(|s| {
            t.iter()
                .zip(&fy)
                .filter(|(ti, _)| **ti >= s.heel_strike && **ti <= s.toe_off)
                .map(|(_, f)| *f)
                .reduce(f64::max)
        })
        .map(|f| if bw.is_finite() { f / bw * 100.0 } else { f })
        .collect();
    let knee = angles
        .column(if foot == 0 {
            "knee_angle_r"
        } else {
            "knee_angle_l"
        })
        .ok_or(AnalysisError::MissingColumn("knee"))?;
    let kv = angles.column_values(knee);
    let rom: Vec<f64> = gait::normalised(&angles.time, &kv, &cyc)
        .iter()
        .map(|c| {
            let (lo, hi) = c
                .iter()
                .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
            hi - lo
        })
        .collect();
    Ok(FootMetrics {
        knee_flexion_rom_deg: MeanSd::of(&rom),
        peak_vertical_grf: MeanSd::of(&peaks),
        peak_vertical_grf_unit: unit(bw).into(),
        stance_percent_of_cycle: MeanSd::of(&stance_pct),
        stances: st.len(),
        stride_time_s: MeanSd::of(&stride),
    })
}
