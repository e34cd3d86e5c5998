//! Agreement of the hub's GRF with a reference GRF (force plates) over the reference's stances.

use super::{unit, AnalysisError, Folder, CONTACT_THRESHOLD_N};
use crate::export::GRF_PREFIX;
use crate::summary::Agreement;
use std::path::Path;
use stride_lab::formats::storage::Table;
use stride_lab::gait;
use stride_lab::metrics::{agreement, category, resample};

/// Agreement of the hub's GRF with a reference (force plates) over each of the reference's
/// full stances inside the recording; copies the reference into the folder.
pub(super) fn reference_agreement(
    r: &Path,
    grf: &Table,
    bw: f64,
    folder: &mut Folder,
    notes: &mut Vec<String>,
) -> Result<Vec<Agreement>, AnalysisError> {
    let t = &grf.time;
    let table = Table::read(r)?;
    folder.write("reference_grf.mot", |p| {
        let mut from = std::fs::File::open(r)?;
        stride_lab::atomic::write(p, |w| std::io::copy(&mut from, w).map(|_| ()))
    })?;
    let mut rows = Vec::new();
    let norm = |v: f64| if bw.is_finite() { v / bw * 100.0 } else { v };
    for (foot, name) in [(0, "right"), (1, "left")] {
        let col = |k: &str, tb: &Table| tb.column(&format!("{}force_v{k}", GRF_PREFIX[foot]));
        let (Some(ry), Some(_)) = (col("y", &table), col("y", grf)) else {
            notes.push(format!(
                "{}: no {}force_vy column for the {name} foot",
                r.display(),
                GRF_PREFIX[foot]
            ));
            continue;
        };
        let ref_st =
            gait::stances_from_force(&table.time, &table.column_values(ry), CONTACT_THRESHOLD_N);
        let inside: Vec<(f64, f64)> = ref_st
            .iter()
            .map(|s| (s.heel_strike, s.toe_off))
            .filter(|(a, b)| *a >= t[0] && *b <= t[t.len() - 1])
            .collect();
        for (comp, k) in [
            ("vertical", "y"),
            ("anteroposterior", "x"),
            ("mediolateral", "z"),
        ] {
            let (Some(rc), Some(hc)) = (col(k, &table), col(k, grf)) else {
                continue;
            };
            let (rv, hv) = (table.column_values(rc), grf.column_values(hc));
            let pairs: Vec<(Vec<f64>, Vec<f64>)> = inside
                .iter()
                .map(|&(a, b)| {
                    (
                        resample(&table.time, &rv, a, b, 101)
                            .into_iter()
                            .map(norm)
                            .collect(),
                        resample(t, &hv, a, b, 101).into_iter().map(norm).collect(),
                    )
                })
                .collect();
            if pairs.is_empty() {
                continue;
            }
            let ag = agreement(&pairs);
            rows.push(Agreement {
                category: category(ag.rho).into(),
                component: comp.into(),
                foot: name.into(),
                magnitude_percent: ag.magnitude,
                phase_percent: ag.phase,
                rho: ag.rho,
                rmsd: ag.rmsd,
                rrmsd_percent: ag.rrmsd,
                stances: ag.curves,
                unit: unit(bw).into(),
            });
        }
    }
    if rows.is_empty() {
        notes.push(format!(
            "{}: no full stance of the reference lies inside the recording",
            r.display()
        ));
    }
    Ok(rows)
}
