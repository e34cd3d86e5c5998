//! The seed's three tables as text, stride's figures beside the seed's IMC-PGRF ones, with the
//! runs' facts above them and the diagnostics below.

use super::cop::COP_PHASES;
use super::pd_breakdown::PHASES;
use super::report::KineticsReport;
use super::residuals::ReserveUse;
use crate::grf::component::Component;
use crate::grf::table::{cell, component_row};

/// The seed's three tables, stride's figures beside the seed's IMC-PGRF ones.
pub fn table(r: &KineticsReport) -> String {
    let rep = &r.report;
    let mut s = format!(
        "trial {} ({:.2} m, {:.1} kg), {} full stances; model {}\n\
         IMC-PGRF (stride: IMU-driven model, GRF&M predicted by contact actuators) vs OMC-MGRF \
         (optical IK + force plates)\n\
         reference kinematics: {}\n\
         {} frames, orientation fit {:.2}° RMS; {} of the recording's {} frames needed residuals over 10 N / 10 N·m\n",
        rep.trial,
        rep.height_m,
        rep.mass_kg,
        rep.stances,
        r.model,
        r.reference_kinematics,
        r.frames,
        r.fit_error_deg,
        r.residual_frames,
        r.trial_frames
    );
    s += &format!(
        "recruitment criterion: muscles {:.0} %, contacts {:.0} %, pelvis residuals {:.0} %; \
         residuals RMS {:.1} N / {:.1} N·m\n",
        r.criterion_share[0] * 100.0,
        r.criterion_share[1] * 100.0,
        r.criterion_share[2] * 100.0,
        r.residual_rms.0,
        r.residual_rms.1
    );
    if r.reserves.iter().any(|u| u.frames > 0) {
        // The cubic criterion spreads a little over every reserve once they are open: the
        // largest few say which coordinate the muscles cannot carry.
        let one = |u: &ReserveUse| {
            let mut peaks: Vec<String> = u
                .peaks
                .iter()
                .take(3)
                .map(|(n, m)| format!("{n} up to {m:.1} N·m"))
                .collect();
            if u.peaks.len() > 3 {
                peaks.push(format!("{} more", u.peaks.len() - 3));
            }
            if u.frames == 0 {
                "none".to_string()
            } else {
                format!("{} frames ({})", u.frames, peaks.join(", "))
            }
        };
        s += &format!(
            "reserve actuators, where the model's muscles cannot balance a coordinate: prediction {}; reference run {}\n",
            one(&r.reserves[0]),
            one(&r.reserves[1])
        );
    }
    if !r.residual_each.is_empty() {
        let each: Vec<String> = r
            .residual_each
            .iter()
            .map(|(n, v)| format!("{n} {v:.1}"))
            .collect();
        s += &format!("residuals RMS per coordinate: {}\n", each.join(", "));
    }
    if !r.single_support_residuals.is_empty() && !r.reference_single_support_residuals.is_empty() {
        let each: Vec<String> = r
            .single_support_residuals
            .iter()
            .zip(&r.reference_single_support_residuals)
            .enumerate()
            .map(
                |(i, ((n, p), (_, m)))| match r.carried_single_support_residuals.get(i) {
                    Some((_, c)) => format!("{n} {p:+.1} / {m:+.1} / {c:+.1}"),
                    None => format!("{n} {p:+.1} / {m:+.1}"),
                },
            )
            .collect();
        s += &format!(
            "residuals' mean in single support, N·m and N, predicted / reference run{} (each motion's balance against the plates): {}\n",
            if r.carried_single_support_residuals.is_empty() {
                ""
            } else {
                " / IMU-driven motion with the plates carried"
            },
            each.join(", ")
        );
    }
    let ds = &r.double_support;
    s += &format!(
        "double support ({} plate samples), predicted − plates: trailing foot vertical {:+.1} %BW \
         mean / {:.1} RMS, COP {:+.1} cm; leading foot {:+.1} / {:.1} %BW, COP {:+.1} cm; \
         single support: {:.1} %BW on the foot in the air\n",
        ds.samples,
        ds.vertical[0].0,
        ds.vertical[0].1,
        ds.cop_ap[0] * 100.0,
        ds.vertical[1].0,
        ds.vertical[1].1,
        ds.cop_ap[1] * 100.0,
        ds.swing_load
    );
    let header = format!(
        "{:<30} {:>7} {:>9} {:>8} {:>8} {:>8}   {:>13}\n",
        "component", "ρ", "RMSD", "rRMSD %", "M %", "P %", "seed ρ / RMSD"
    );
    let row = |c: &Component| component_row(c, 30);
    for e in &r.events {
        s += &format!(
            "gait events from {}: heel strike ±{:.0} ms (mean {:+.0}), toe off ±{:.0} ms (mean {:+.0}) vs the plates ({} stances)\n",
            e.source, e.heel_strike_ms, e.heel_strike_bias_ms, e.toe_off_ms, e.toe_off_bias_ms, e.stances
        );
    }
    s += "\nJoint angles (model coordinates, over the recording)\n";
    s += &header;
    for c in rep.components.iter().filter(|c| c.unit == "deg") {
        s += &row(c);
    }
    if !r.coordinate_offsets.is_empty() {
        s += "fitted coordinates − optical IK (mean / RMS / ρ, deg): ";
        s += &r
            .coordinate_offsets
            .iter()
            .map(|c| format!("{} {:+.1} / {:.1} / {:.2}", c.name, c.mean, c.rms, c.rho))
            .collect::<Vec<_>>()
            .join(", ");
        s += "\n";
    }
    s += "\nGround reaction forces and moments (over stance)\n";
    s += &header;
    for c in rep.components.iter().filter(|c| c.name.starts_with("gr")) {
        s += &row(c);
    }
    s += "\nJoint reaction forces and net moments (over stance of the same side)\n";
    s += &header;
    for c in rep
        .components
        .iter()
        .filter(|c| c.unit != "deg" && !c.name.starts_with("gr"))
    {
        s += &row(c);
    }
    if !r.pd_breakdown.is_empty() {
        s += "\nProximodistal joint reaction force by source (ρ / RMSD %BW; total RMSD in double / single support)\n";
        s += &format!(
            "{:<8} {:>16} {:>16} {:>16} {:>16}\n",
            "joint", "inertia", "ground", "muscles", "double / single"
        );
        for b in &r.pd_breakdown {
            s += &format!("{:<8}", b.joint);
            for (_, a) in &b.sources {
                s += &format!(" {:>8.3} / {:>5.1}", a.rho, a.rmsd);
            }
            s += &format!(" {:>8.1} / {:>5.1}\n", b.rmsd_double, b.rmsd_single);
        }
        s += "ρ with the reference in place of the prediction over one phase (";
        s += &PHASES.join(" / ");
        s += "): ";
        s += &r
            .pd_breakdown
            .iter()
            .map(|b| {
                let w = b.with_reference.map(|(_, a)| format!("{:.3}", a.rho));
                format!("{} {}", b.joint, w.join(" / "))
            })
            .collect::<Vec<_>>()
            .join(", ");
        s += "\n";
    }
    if !r.ceiling.is_empty() {
        s += "\nCeiling set by the motion (IMU-driven model, optical pelvis translation";
        if !r.ceiling_optical.is_empty() {
            s += &format!(" and optical {}", r.ceiling_optical.join(", "));
        }
        s += ", measured forces): ";
        s += &agreements_line(&r.ceiling);
        s += "\n";
    }
    if !r.ceiling_carried.is_empty() {
        s += "Ceiling with the plates' loads carried by the IMU-driven feet (own pelvis translation): ";
        s += &agreements_line(&r.ceiling_carried);
        s += "\n";
    }
    if !r.optical_predicted.is_empty() {
        let v = r.optical_floor_velocity;
        s += &format!(
            "The contact model on the optical IK's motion (OMC-PGRF; contact speeds against the floor's velocity from the stance feet, {:+.2} m/s forward, {:+.2} lateral; the seed's: grf_vertical 0.99 / 5.9 %BW, grf_ap 0.96 / 3.7{}): ",
            v.x,
            v.z,
            if r.ik_model {
                ""
            } else {
                "; the reference's IK was solved for another model, so on this one its feet stand only approximately"
            }
        );
        s += &agreements_line(&r.optical_predicted);
        s += "\n";
    }
    if !r.optical_predicted_consistent.is_empty() {
        s += "The same with the reference run's pelvis residuals applied as known loads (where the plates and the model's dynamics disagree; no prediction from motion alone knows it): ";
        s += &agreements_line(&r.optical_predicted_consistent);
        s += "\n";
    }
    if let Some(c) = &r.cop_along {
        let p = |v: &[f64; 3]| v.map(|x| format!("{x:.2}")).join(" / ");
        s += &format!(
            "COP along the foot (heel 0 → toe tip 1; 5th / 50th / 95th percentile over {} loaded foot frames): carried plates {}, predicted {}",
            c.frames,
            p(&c.carried),
            p(&c.predicted)
        );
        if let Some(o) = &r.optical_cop_along {
            s += &format!(
                "; on the optical motion ({} frames): plates {}, predicted {}",
                o.frames,
                p(&o.carried),
                p(&o.predicted)
            );
        }
        s += "\n";
    }
    if let Some(c) = &r.cop_carried {
        s += "predicted COP − the carried plates' (both on the model's feet; mean / RMS, cm, forward and lateral): ";
        s += &COP_PHASES
            .iter()
            .zip(c.phases.iter().zip(&c.frames))
            .map(|(name, (p, n))| {
                format!(
                    "{name} {:+.1} / {:.1} forward, {:+.1} / {:.1} lateral ({n} frames)",
                    p[0] * 100.0,
                    p[1] * 100.0,
                    p[2] * 100.0,
                    p[3] * 100.0
                )
            })
            .collect::<Vec<_>>()
            .join("; ");
        s += "\n";
    }
    s += &format!(
        "\nhost pipeline {:.2} ms per frame ({})\n",
        r.ms_per_frame,
        r.stage_ms
            .iter()
            .map(|(n, v)| format!("{n} {v:.2}"))
            .collect::<Vec<_>>()
            .join(", ")
    );
    s
}

/// "name ρ / RMSD unit, …" for a ceiling's components (moments in %BW·BH, forces in %BW).
fn agreements_line(components: &[(&str, stride_lab::metrics::Agreement)]) -> String {
    components
        .iter()
        .map(|(n, a)| {
            let unit = if n.starts_with("grm") {
                "%BW·BH"
            } else {
                "%BW"
            };
            format!("{n} {} / {:.1} {unit}", cell(a.rho, 3), a.rmsd)
        })
        .collect::<Vec<_>>()
        .join(", ")
}
