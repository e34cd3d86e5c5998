//! `stride eval kinetics`: IMU-driven kinetics against the optical reference with measured
//! forces; its pipeline options are shared with `eval corpus`.

use super::{cli_error, print_notes, report_checks, TrialRun};
use crate::commands::{values, CliError};
use std::path::PathBuf;
use stride_eval::kinetics::EvalChoices;
use stride_host::kinetics::KineticsOptions;

/// The seed's validation on a marker trial with force plates: an IMU-driven musculoskeletal
/// model with GRF&M predicted by foot contact actuators (IMC-PGRF, stride) against the same model
/// driven by the optical IK with the measured forces (OMC-MGRF); joint angles, GRF&M, joint
/// reaction forces and net moments in the seed's three tables.
///
/// Example:
///   stride eval kinetics --trial trials/gait2392_subject01_walk1.toml --json kinetics.json
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct KineticsArgs {
    /// The trial, its outputs and the sensors' seed (kinetics needs the trial's [files] ik and
    /// external_loads; the JSON has the shape of `stride eval grf`'s).
    #[command(flatten)]
    pub run: TrialRun,
    /// The model and the pipeline's options.
    #[command(flatten)]
    pub pipeline: KineticsPipeline,
}

/// `eval kinetics`' model and pipeline options (shared with `eval corpus`): each default is the
/// pipeline's own.
#[derive(clap::Args, Debug)]
pub struct KineticsPipeline {
    /// The musculoskeletal model: an .osim file, or `builtin` for stride's lower-limb model scaled
    /// to the subject; default: the trial's [files] model, else the built-in one.
    #[arg(long)]
    pub model: Option<PathBuf>,
    /// Low-pass cut-off for the fitted coordinates before differentiation, Hz.
    #[arg(long, default_value_t = 6.0, value_parser = values::cutoff_hz)]
    pub lowpass_hz: f64,
    /// Contact activation with linear ramps starting at this fraction of the thresholds, e.g.
    /// 0.5 (default: on/off, as in the seed).
    #[arg(long, value_parser = values::ramp_fraction)]
    pub contact_ramp: Option<f64>,
    /// Continuity of the contact forces across frames: a time constant in seconds, e.g. 0.05,
    /// each contact actuator held towards its previous frame's force; `off`: the seed's
    /// per-frame criterion. Default: the low-pass filter's time constant, 1 / (2π · lowpass).
    #[arg(long, value_parser = values::time_constant_or_off)]
    pub contact_continuity: Option<values::TimeConstant>,
    /// Differentiate the fitted coordinates twice for the accelerations instead of fitting them
    /// to the sensors' measured accelerations.
    #[arg(long)]
    pub differentiated_accelerations: bool,
    /// Drive the model's whole-body linear momentum by the hub's Newton–Euler total force.
    #[arg(long)]
    pub hub_total_force: bool,
    /// Weight of the thighs' and shanks' orientation errors about their long axes in the
    /// orientation fit, relative to the other axes' 1 (OpenSense: 1). Below 1 the fit trusts a
    /// limb sensor's axial turn less, where soft tissue and registration err most.
    #[arg(long, default_value_t = 1.0, value_parser = values::weight)]
    pub limb_axial_weight: f64,
    /// Fit the feet's subtalar joints to the foot and shank sensors instead of holding them at
    /// the model's default (the default holds them, as the trial's own IK does on gait2392)
    #[arg(long)]
    pub fit_subtalar: bool,
    /// Take the model's default pose for the N-pose of every body instead of registering the
    /// pelvis and torso to stride's segment definitions on the model's markers (those the
    /// trial's [segments] pelvis and trunk name; the default where the model has them)
    #[arg(long)]
    pub n_pose_registration: bool,
    /// Where the optical reference's kinematics come from: `auto` (the trial's IK on the model
    /// it was solved for, stride's marker IK on another model that carries the trial's
    /// markers, `placed` on one without), `trial` (the trial's IK .mot, coordinates by name),
    /// `stride` (stride's marker IK on the model's own markers, with the trial's [ik] weights
    /// and held coordinates) or `placed` (the same with the trial's markers first placed on
    /// the model's bodies from the trial's IK pose) or `segments` (placed from the pose of the
    /// segments rebuilt from the markers, for a trial with no IK; `auto` takes it there).
    #[arg(long, value_enum, default_value_t = ReferenceIkArg::Auto)]
    pub reference_ik: ReferenceIkArg,
    /// Diagnostic: take these model coordinates (comma-separated) of the ceiling run (the
    /// IMU-driven motion with the measured forces) from the optical IK, to see which
    /// coordinates' errors limit the joint reactions.
    #[arg(long, value_delimiter = ',')]
    pub ceiling_optical: Vec<String>,
    /// Put the model's knee flexion axes on the functional axes estimated from the thigh and
    /// shank `orientations` or `gyroscopes` (Seel et al. 2014); `off` keeps the N-pose
    /// registration.
    #[arg(long, value_enum, default_value_t = KneeAxes::Off)]
    pub knee_axes: KneeAxes,
    /// How a functional knee axis turns the thigh and shank registrations: about the segments'
    /// long axes (`heading`, the direction an N-pose leaves open) or by the smallest rotation
    /// (`full`).
    #[arg(long, value_enum, default_value_t = KneeAxisTurn::Heading)]
    pub knee_axis_turn: KneeAxisTurn,
    /// With --knee-axes: what the feet's registrations do when their shanks turn: `off` (stay
    /// as the N-pose left them), `follow` (turn with the shank, so the model's ankle stays in
    /// its default pose in the N-pose) or `orientations` (turn about the foot's vertical onto
    /// the functional ankle axis from the shank and foot orientations).
    #[arg(long, value_enum, default_value_t = AnkleAxes::Off)]
    pub ankle_axes: AnkleAxes,
    /// What the contact points' heights are measured from: the resting heights the model's own
    /// points show over the trial — one `trial` floor (the default), one per `foot`, or one per
    /// `point` — or `ground`, ground's plane Y = 0 (the seed).
    #[arg(long, value_enum, default_value_t = ContactFloor::Trial)]
    pub contact_floor: ContactFloor,
    /// Contact activation height above the floor, m (the seed: 0.03).
    #[arg(long, default_value_t = 0.03, value_parser = values::contact_height_m)]
    pub contact_height: f64,
    /// Contact activation speed, m/s (the seed: 1.2).
    #[arg(long, default_value_t = 1.2, value_parser = values::contact_speed_m_s)]
    pub contact_speed: f64,
    /// Strength of each contact actuator as a fraction of body weight.
    #[arg(long, default_value_t = 0.3, value_parser = values::body_weights)]
    pub contact_strength: f64,
    /// How a foot's contact strength is shared: each `point` its own, times its activation (the
    /// seed), or each `foot` the strength of all its points, shared among the active ones.
    #[arg(long, value_enum, default_value_t = ContactShare::Point)]
    pub contact_share: ContactShare,
    /// The contact actuators' exponent in the recruitment criterion (2 or 3; default: the
    /// muscles' 3).
    #[arg(long, value_parser = values::exponent)]
    pub contact_exponent: Option<u32>,
    /// Weight of the pelvis residual actuators in the recruitment criterion (muscles and
    /// contacts: 1).
    #[arg(long, default_value_t = 1.0, value_parser = values::positive_weight)]
    pub residual_weight: f64,
    /// Weight of the friction-pyramid edge actuators in the criterion (the normal one's: 1).
    #[arg(long, default_value_t = 1.0, value_parser = values::positive_weight)]
    pub friction_edge_weight: f64,
}

/// `--reference-ik`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceIkArg {
    Auto,
    Trial,
    Stride,
    Placed,
    Segments,
}

/// `--contact-share`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactShare {
    Point,
    Foot,
}

/// `--contact-floor`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactFloor {
    Ground,
    Trial,
    Foot,
    Point,
}

/// `--ankle-axes`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum AnkleAxes {
    Off,
    Follow,
    Orientations,
}

/// `--knee-axes`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum KneeAxes {
    Off,
    Orientations,
    Gyroscopes,
}

/// `--knee-axis-turn`.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum KneeAxisTurn {
    Heading,
    Full,
}

impl KineticsPipeline {
    /// `--model` when it names a file (not `builtin`).
    pub(super) fn model_file(&self) -> Option<&std::path::Path> {
        self.model.as_deref().filter(|m| m.as_os_str() != "builtin")
    }

    /// The pipeline's options and the evaluation's choices these arguments ask for (each value
    /// in its range already, by its value parser); options that contradict each other are
    /// invalid data naming them.
    pub(super) fn options(&self) -> Result<(KineticsOptions, EvalChoices), CliError> {
        use stride_eval::kinetics;
        let mut opts = stride_host::kinetics::KineticsOptions {
            lowpass_hz: Some(self.lowpass_hz),
            ..Default::default()
        };
        // Each value is within its range already (the value parsers of crate::commands::values).
        opts.contact.continuity_s = match self.contact_continuity {
            Some(values::TimeConstant::Off) => None,
            Some(values::TimeConstant::Seconds(tau)) => Some(tau),
            None => Some(1.0 / (2.0 * std::f64::consts::PI * self.lowpass_hz)),
        };
        opts.contact.ramp_start = self.contact_ramp;
        opts.contact.floor = {
            use stride_host::kinetics::contact::FloorLevel;
            match self.contact_floor {
                ContactFloor::Ground => FloorLevel::Ground,
                ContactFloor::Trial => FloorLevel::Trial,
                ContactFloor::Foot => FloorLevel::Foot,
                ContactFloor::Point => FloorLevel::Point,
            }
        };
        opts.contact.strength_bw = self.contact_strength;
        opts.contact.height = self.contact_height;
        opts.contact.speed = self.contact_speed;
        opts.contact.share = match self.contact_share {
            ContactShare::Point => stride_host::kinetics::contact::StrengthShare::Point,
            ContactShare::Foot => stride_host::kinetics::contact::StrengthShare::Foot,
        };
        opts.contact.exponent = self.contact_exponent;
        opts.residual_weight = self.residual_weight;
        opts.contact.edge_weight = self.friction_edge_weight;
        opts.hub_total_force = self.hub_total_force;
        opts.landmark_registration = !self.n_pose_registration;
        opts.ik.limb_axial_weight = self.limb_axial_weight;
        opts.ik.hold_subtalar = !self.fit_subtalar;
        {
            use stride_host::kinetics::hinge::{AnkleAlignment, AxisSource, KneeAxisAlignment};
            let alignment = match self.knee_axis_turn {
                KneeAxisTurn::Heading => KneeAxisAlignment::Heading,
                KneeAxisTurn::Full => KneeAxisAlignment::Full,
            };
            let source = match self.knee_axes {
                KneeAxes::Off => None,
                KneeAxes::Orientations => Some(AxisSource::Orientations),
                KneeAxes::Gyroscopes => Some(AxisSource::Gyroscopes),
            };
            let ankle = match self.ankle_axes {
                AnkleAxes::Off => AnkleAlignment::Off,
                AnkleAxes::Follow => AnkleAlignment::FollowShank,
                AnkleAxes::Orientations => AnkleAlignment::Orientations,
            };
            if source.is_none() && ankle != AnkleAlignment::Off {
                return Err(CliError::InvalidData(
                    "--ankle-axes aligns the feet to turned shanks: it needs --knee-axes".into(),
                ));
            }
            opts.knee_axes = source.map(|source| stride_host::kinetics::hinge::KneeAxes {
                source,
                alignment,
                ankle,
            });
        }
        opts.sensor_accelerations = !self.differentiated_accelerations;
        let choices = kinetics::EvalChoices {
            ceiling_optical: self.ceiling_optical.clone(),
            reference_ik: match self.reference_ik {
                ReferenceIkArg::Auto => kinetics::ReferenceIk::Auto,
                ReferenceIkArg::Trial => kinetics::ReferenceIk::Trial,
                ReferenceIkArg::Stride => kinetics::ReferenceIk::Stride,
                ReferenceIkArg::Placed => kinetics::ReferenceIk::Placed,
                ReferenceIkArg::Segments => kinetics::ReferenceIk::Segments,
            },
        };
        Ok((opts, choices))
    }
}

/// Runs `eval kinetics`: the report, its pipeline's notes and the checks' warnings, the table,
/// the JSON and curves where asked; with `--strict` a warning fails the command.
pub(super) fn run(a: KineticsArgs) -> Result<(), CliError> {
    let (opts, choices) = a.pipeline.options()?;
    let run = &a.run;
    run.check_files(a.pipeline.model_file())?;
    let report = stride_eval::kinetics::evaluate_with(
        &run.trial,
        a.pipeline.model.as_deref(),
        run.out.seed,
        &opts,
        &choices,
    )
    .map_err(cli_error)?;
    print_notes(&report.report.notes);
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    let checks = &report.report.checks;
    report_checks(checks);
    print!("{}", stride_eval::kinetics::table(&report));
    run.out
        .write(&stride_eval::kinetics::to_json(&report), &report.report)?;
    run.out.strict(checks)
}
