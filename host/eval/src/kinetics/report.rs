//! The evaluation's report: the seed's components (GRF&M, JRF&M, joint angles), the runs'
//! facts and the diagnostics, assembled from the runs.

use super::angles::CoordinateOffset;
use super::cop::{CopAgainstCarried, CopAlongFoot};
use super::diagnostics::Diagnostics;
use super::double_support::DoubleSupportSplit;
use super::evaluation::Evaluation;
use super::events::EventTiming;
use super::pd_breakdown::PdBreakdown;
use super::residuals::ReserveUse;
use crate::checks::Checks;
use crate::grf::component::{Component, GrfReport};
use nalgebra::Vector3;
use stride_host::kinetics::Kinetics;

/// The evaluation's results: the components (GRF&M, JRF&M, joint angles) and run facts.
pub struct KineticsReport {
    pub report: GrfReport,
    pub model: String,
    pub frames: usize,
    /// Frames of the recording (not the synthetic lead-in) whose recruitment needed residuals
    /// beyond 10 N / 10 N·m, and the recording's frames.
    pub residual_frames: usize,
    pub trial_frames: usize,
    /// Reserve actuators used where the model's muscles cannot balance a coordinate (none on a
    /// model whose muscles move every coordinate both ways): per run, the frames that needed
    /// them and each reserve's peak moment (N·m) — [prediction, reference run].
    pub reserves: [ReserveUse; 2],
    /// Over the recording's frames: the shares of the recruitment criterion taken by the
    /// muscles, the contact actuators and the pelvis residuals, and the residuals' RMS force
    /// and moment (N, N·m: whether the bounded residuals act as cheap helpers).
    pub criterion_share: [f64; 3],
    pub residual_rms: (f64, f64),
    /// Per residual actuator: (name, RMS over the recording, N or N·m).
    pub residual_each: Vec<(String, f64)>,
    /// Per pelvis residual, its mean over single support ([`single_support_residuals`](super::single_support_residuals)): the
    /// prediction's, the reference run's, and the IMU-driven motion's with the plates carried
    /// by its feet (empty without that run): how far each motion's balance is from the plates.
    pub single_support_residuals: Vec<(String, f64)>,
    pub reference_single_support_residuals: Vec<(String, f64)>,
    pub carried_single_support_residuals: Vec<(String, f64)>,
    /// The split between the feet in double support against the plates.
    pub double_support: DoubleSupportSplit,
    /// Mean orientation-fit RMS error, degrees.
    pub fit_error_deg: f64,
    /// Wall time per frame of the whole host pipeline (orientation fit, filtering, acceleration
    /// fit, geometry,
    /// inverse dynamics, contacts, recruitment, reactions), ms, single thread.
    pub ms_per_frame: f64,
    pub stage_ms: [(&'static str, f64); 6],
    pub warnings: Vec<String>,
    /// Gait events against the plates' (20 N).
    pub events: Vec<EventTiming>,
    /// Per joint: its proximodistal reaction force taken apart by source.
    pub pd_breakdown: Vec<PdBreakdown>,
    /// The joints' proximodistal forces from the IMU-driven motion (with the optical pelvis
    /// translation) and the *measured* forces against OMC-MGRF: the ceiling the motion sets for
    /// any ground reaction prediction. Empty where the model's root does not translate along
    /// ground's axes.
    pub ceiling: Vec<(&'static str, stride_lab::metrics::Agreement)>,
    /// The coordinates the ceiling run took from the optical IK besides the pelvis translation
    /// ([`evaluate_with`](super::evaluate_with)).
    pub ceiling_optical: Vec<String>,
    /// Each joint's proximodistal force from the IMU-driven motion (its own pelvis
    /// translation) with the plates' loads carried by the feet from the optical motion
    /// ([`stride_host::kinetics::measured_carried`]) against OMC-MGRF: what the motion allows a
    /// prediction whose ground reaction were exact on the model's own feet.
    pub ceiling_carried: Vec<(&'static str, stride_lab::metrics::Agreement)>,
    /// The contact model on the optical IK's motion (the seed's OMC-PGRF) against OMC-MGRF:
    /// the six ground reaction components over stance, then each joint's proximodistal force.
    /// What the prediction loses on exact kinematics, apart from what the IMU-driven motion
    /// loses ([`Self::ceiling_carried`] is the converse: exact loads on the IMU motion).
    pub optical_predicted: Vec<(&'static str, stride_lab::metrics::Agreement)>,
    /// The same run with the reference run's pelvis residuals applied to the model as known
    /// loads: what the plates and the model's dynamics disagree on, which no prediction from
    /// motion alone can know, put back. Against [`Self::optical_predicted`] it splits what the
    /// contact model loses from what the data's own inconsistency costs.
    pub optical_predicted_consistent: Vec<(&'static str, stride_lab::metrics::Agreement)>,
    /// The floor velocity that run took its contact speeds against
    /// ([`floor_velocity_from_stances`](super::floor_velocity_from_stances)), m/s in ground.
    pub optical_floor_velocity: Vector3<f64>,
    /// Whether the reference's kinematics were solved for this model: the trial's IK on its
    /// `[files] model`, or stride's marker IK. The trial's IK taken by coordinate name onto
    /// another model places the feet only approximately, which the contact prediction on that
    /// motion feels most.
    pub ik_model: bool,
    /// Where the reference's kinematics came from ([`ReferenceIk`](super::ReferenceIk)), as printed.
    pub reference_kinematics: String,
    /// The predicted centres of pressure against the carried plates' (None without that run).
    pub cop_carried: Option<CopAgainstCarried>,
    /// The centre of pressure's travel along the feet against the carried plates' (None
    /// without that run).
    pub cop_along: Option<CopAlongFoot>,
    /// The same for the contact model on the optical motion (OMC-PGRF) against the plates on
    /// that motion's feet.
    pub optical_cop_along: Option<CopAlongFoot>,
    /// Every rotational coordinate the IMU-driven fit moves and the optical IK has: the mean
    /// and RMS of (IMC − OMC) and ρ over the recording, degrees. A systematic offset (a
    /// segment's registration, the model's default pose) shows in the mean.
    pub coordinate_offsets: Vec<CoordinateOffset>,
    /// (name, time, IMC, OMC) series for plotting.
    pub predicted: Kinetics,
    pub reference: Kinetics,
}

impl Evaluation<'_> {
    /// The report of the runs: their `components`, the diagnostics `d`, the `checks` on the
    /// prediction, the ceiling run's
    /// coordinates from the optical IK as asked (`ceiling_optical`). The warnings are the two
    /// motions' (IMU-driven, then reference), then the two runs' kinetics', then the
    /// diagnostics'.
    pub(crate) fn into_report(
        self,
        components: Vec<Component>,
        d: Diagnostics,
        checks: Checks,
        ceiling_optical: &[String],
    ) -> KineticsReport {
        let (imc, reference) = (self.imc, self.reference);
        let predicted = imc.predicted;
        let nf = predicted.times.len().max(1) as f64;
        let st = predicted.stage;
        let fit_rms = &imc.kinematics.fit_rms;
        let fit_error_deg = fit_rms.iter().sum::<f64>() / fit_rms.len().max(1) as f64 * 180.0
            / std::f64::consts::PI;
        let warnings = [
            imc.motion_warnings,
            reference.motion_warnings,
            imc.kinetics_warnings,
            reference.kinetics_warnings,
            d.warnings,
        ]
        .concat();
        let [single_support_residuals, reference_single_support_residuals, carried_single_support_residuals] =
            d.single_support;
        let r = d.recruitment;
        KineticsReport {
            report: GrfReport {
                trial: self.trial.spec.name.clone(),
                height_m: self.trial.motion.height_m,
                mass_kg: self.trial.spec.subject.mass_kg,
                stances: self.stance.len(),
                components,
                notes: self
                    .trial
                    .notes
                    .iter()
                    .chain([&self.setup.loads_source])
                    .cloned()
                    .collect(),
                checks,
            },
            model: self.setup.name.clone(),
            frames: predicted.times.len(),
            residual_frames: r.residual_frames,
            trial_frames: r.trial_frames,
            reserves: r.reserves,
            criterion_share: r.criterion_share,
            residual_rms: r.residual_rms,
            residual_each: r.residual_each,
            single_support_residuals,
            reference_single_support_residuals,
            carried_single_support_residuals,
            double_support: d.double_support,
            fit_error_deg,
            ms_per_frame: imc.wall_s / nf * 1e3,
            stage_ms: [
                (
                    "orientation fit, filtering, acceleration fit",
                    imc.fit_s / nf * 1e3,
                ),
                ("geometry", st.geometry / nf * 1e3),
                ("inverse dynamics", st.inverse_dynamics / nf * 1e3),
                ("contacts", st.contacts / nf * 1e3),
                ("recruitment", st.recruitment / nf * 1e3),
                ("reactions", st.reactions / nf * 1e3),
            ],
            warnings,
            events: d.events,
            pd_breakdown: d.pd_breakdown,
            ceiling: d.ceiling,
            ceiling_optical: ceiling_optical.to_vec(),
            ceiling_carried: d.ceiling_carried,
            optical_predicted: d.optical.predicted,
            optical_predicted_consistent: d.optical.consistent,
            optical_floor_velocity: d.optical.floor_velocity,
            ik_model: reference.kinematics.own,
            reference_kinematics: reference.kinematics.source,
            cop_carried: d.cop_carried,
            cop_along: d.cop_along,
            optical_cop_along: d.optical.cop_along,
            coordinate_offsets: d.coordinate_offsets,
            predicted,
            reference: reference.kinetics,
        }
    }
}
