//! The JSON summary of `eval kinetics`: `eval grf`'s shape ([`crate::grf::to_json`]) with the
//! runs' facts and the diagnostics added.

use super::cop::{CopAlongFoot, COP_ALONG_PERCENTILES, COP_PHASES};
use super::report::KineticsReport;
use super::residuals::ReserveUse;

/// The report as JSON: `{"trial", "stances", "components": {…}, "model", "frames", …}`.
pub fn to_json(report: &KineticsReport) -> serde_json::Value {
    let mut json = crate::grf::to_json(&report.report);
    json["model"] = serde_json::json!(report.model);
    json["frames"] = serde_json::json!(report.frames);
    json["residual_frames"] = serde_json::json!(report.residual_frames);
    json["trial_frames"] = serde_json::json!(report.trial_frames);
    let reserves = |u: &ReserveUse| {
        serde_json::json!({
            "frames": u.frames,
            "peak_nm": u.peaks.iter().map(|(n, m)| (n.clone(), serde_json::json!(m))).collect::<serde_json::Map<_, _>>(),
        })
    };
    json["reserves"] = serde_json::json!({
        "predicted": reserves(&report.reserves[0]),
        "reference": reserves(&report.reserves[1]),
    });
    json["ms_per_frame"] = serde_json::json!(report.ms_per_frame);
    json["events"] = serde_json::json!(report
        .events
        .iter()
        .map(|e| serde_json::json!({"source": e.source, "heel_strike_ms": e.heel_strike_ms, "toe_off_ms": e.toe_off_ms, "heel_strike_bias_ms": e.heel_strike_bias_ms, "toe_off_bias_ms": e.toe_off_bias_ms, "stances": e.stances}))
        .collect::<Vec<_>>());
    json["pd_breakdown"] = serde_json::json!(report
        .pd_breakdown
        .iter()
        .map(|b| {
            let mut o = serde_json::json!({
                "joint": b.joint,
                "rmsd_double_support": b.rmsd_double,
                "rmsd_single_support": b.rmsd_single,
            });
            for (name, a) in &b.sources {
                o[*name] = serde_json::json!({"rho": a.rho, "rmsd": a.rmsd});
            }
            o["with_reference"] = serde_json::json!(b
                .with_reference
                .iter()
                .map(|(phase, a)| (
                    phase.replace(' ', "_"),
                    serde_json::json!({"rho": a.rho, "rmsd": a.rmsd})
                ))
                .collect::<serde_json::Map<_, _>>());
            o
        })
        .collect::<Vec<_>>());
    json["coordinate_offsets"] = serde_json::json!(report
        .coordinate_offsets
        .iter()
        .map(|c| (
            c.name.clone(),
            serde_json::json!({"mean_deg": c.mean, "rms_deg": c.rms, "rho": c.rho})
        ))
        .collect::<serde_json::Map<_, _>>());
    if let Some(c) = &report.cop_carried {
        json["cop_against_carried"] = serde_json::json!(COP_PHASES
            .iter()
            .zip(c.phases.iter().zip(&c.frames))
            .map(|(name, (p, n))| (
                name.replace(' ', "_"),
                serde_json::json!({"forward_mean_m": p[0], "forward_rms_m": p[1], "lateral_mean_m": p[2], "lateral_rms_m": p[3], "frames": n})
            ))
            .collect::<serde_json::Map<_, _>>());
    }
    let named = |v: &[(String, f64)]| {
        serde_json::Value::Object(
            v.iter()
                .map(|(n, x)| (n.clone(), serde_json::json!(x)))
                .collect(),
        )
    };
    json["single_support_residuals"] = serde_json::json!({
        "predicted": named(&report.single_support_residuals),
        "reference": named(&report.reference_single_support_residuals),
        "carried": named(&report.carried_single_support_residuals),
    });
    let along_json = |c: &CopAlongFoot| {
        serde_json::json!({
            "percentiles": COP_ALONG_PERCENTILES,
            "carried": c.carried,
            "predicted": c.predicted,
            "frames": c.frames,
        })
    };
    if let Some(c) = &report.cop_along {
        json["cop_along_foot"] = along_json(c);
    }
    if let Some(c) = &report.optical_cop_along {
        json["optical_cop_along_foot"] = along_json(c);
    }
    // A ceiling's components as {name: {rho, rmsd}}.
    let ceiling_json = |c: &[(&str, stride_lab::metrics::Agreement)]| {
        serde_json::Value::Object(
            c.iter()
                .map(|(name, a)| {
                    (
                        name.to_string(),
                        serde_json::json!({"rho": a.rho, "rmsd": a.rmsd}),
                    )
                })
                .collect(),
        )
    };
    json["ceiling_carried"] = ceiling_json(&report.ceiling_carried);
    json["ceiling"] = ceiling_json(&report.ceiling);
    json["optical_predicted"] = ceiling_json(&report.optical_predicted);
    json["optical_predicted_consistent"] = ceiling_json(&report.optical_predicted_consistent);
    let v = report.optical_floor_velocity;
    json["optical_floor_velocity_m_s"] = serde_json::json!([v.x, v.y, v.z]);
    json["optical_ik_model"] = serde_json::json!(report.ik_model);
    json["reference_kinematics"] = serde_json::json!(report.reference_kinematics);
    json
}
