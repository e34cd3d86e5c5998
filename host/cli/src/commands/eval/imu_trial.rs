//! `stride eval imu --trial trial.toml`: a lab trial's real IMUs through the hub's fusion
//! against its markers and the lab's own model angles ([`stride_eval::imu::trial`]).

use super::super::CliError;
use super::{cli_error, print_notes, write_json};
use std::path::Path;
use stride_eval::imu::TrialImuReport;
use stride_lab::metrics::Agreement;

pub fn run(trial: &Path, json: Option<&Path>) -> Result<(), CliError> {
    let r = stride_eval::imu::evaluate_trial_imus(trial).map_err(cli_error)?;
    print_notes(&r.notes);
    for w in &r.warnings {
        eprintln!("warning: {}: {w}", r.trial);
    }
    println!("real IMUs of {} (through the hub's fusion):", r.trial);
    println!(
        "  sensor        placed on (given)                  fits best          |ρ| rate lag ms"
    );
    for p in &r.placements {
        println!(
            "  {:<13} {:<18} {:<15} {:<18} {:6.3} {:8.1}",
            p.sensor,
            p.segment.name(),
            p.given
                .map_or("(from markers)".to_string(), |g| format!("({})", g.name())),
            p.best.name(),
            p.rho,
            p.lag_s * 1e3
        );
    }
    println!(
        "  time offset applied: {:.1} ms{}",
        r.time_offset_s * 1e3,
        r.inclination_lag_s.map_or(String::new(), |l| format!(
            " (the inclinations agree best at {:.1} ms)",
            l * 1e3
        ))
    );
    let rel = if r.absolute {
        ""
    } else {
        ", mean difference out"
    };
    println!("  segment inclination (sagittal) against the markers' segment{rel}:");
    for i in &r.inclinations {
        println!(
            "    {:<13} {:<16} ρ {:6.3}  RMSD {:5.2}°  offset {:+6.1}°",
            i.sensor,
            i.segment.name(),
            i.rho,
            i.rmsd_deg,
            i.offset_deg
        );
    }
    println!("  knee flexion against {}{rel}:", r.knee_reference);
    for k in &r.knees {
        println!(
            "    {:<5} thigh {:<10} shank {:<10} ρ {:6.3}  RMSD {:5.2}°  offset {:+6.1}°",
            k.side.name(),
            k.thigh,
            k.shank,
            k.rho,
            k.rmsd_deg,
            k.offset_deg
        );
    }
    for (name, a) in &r.components {
        println!(
            "  {name:<18} ρ {:6.3}  RMSD {:5.2}°  ({} curves)",
            a.rho, a.rmsd, a.curves
        );
    }
    for (c, why) in &r.not_estimated {
        println!("  {c:<18} not estimated: {why}");
    }
    if let Some(path) = json {
        write_json(path, &report_json(&r))?;
    }
    Ok(())
}

fn agreement_json(a: &Agreement) -> serde_json::Value {
    serde_json::json!({"rho": a.rho, "rmsd": a.rmsd, "curves": a.curves})
}

/// The report as JSON: `components.<name>.{rho, rmsd}` as `eval kinetics` names them
/// (`knee_flexion`, `thigh_inclination`, `shank_inclination`), the placements, the time offset.
fn report_json(r: &TrialImuReport) -> serde_json::Value {
    serde_json::json!({
        "trial": r.trial,
        "components": r.components.iter().map(|(k, a)| (k.clone(), agreement_json(a))).collect::<serde_json::Map<_, _>>(),
        "absolute": r.absolute,
        "not_estimated": r.not_estimated.iter().map(|(c, why)| (c.clone(), serde_json::json!(why))).collect::<serde_json::Map<_, _>>(),
        "time_offset_s": r.time_offset_s,
        "inclination_lag_s": r.inclination_lag_s,
        "placements": r.placements.iter().map(|p| serde_json::json!({
            "sensor": p.sensor, "segment": p.segment.name(), "given": p.given.map(|g| g.name()),
            "best": p.best.name(), "rho": p.rho, "lag_s": p.lag_s,
        })).collect::<Vec<_>>(),
        "inclinations": r.inclinations.iter().map(|i| serde_json::json!({
            "sensor": i.sensor, "segment": i.segment.name(), "rho": i.rho, "rmsd_deg": i.rmsd_deg, "offset_deg": i.offset_deg,
        })).collect::<Vec<_>>(),
        "knees": r.knees.iter().map(|k| serde_json::json!({
            "side": k.side.name(), "thigh": k.thigh, "shank": k.shank, "rho": k.rho, "rmsd_deg": k.rmsd_deg, "offset_deg": k.offset_deg,
        })).collect::<Vec<_>>(),
        "knee_reference": r.knee_reference,
        "notes": r.notes,
        "warnings": r.warnings,
    })
}
