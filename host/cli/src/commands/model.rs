//! `stride model`: the built-in lower-limb model — write it as `.osim`, compare its moment arms.

use super::paths::Files;
use super::{values, CliError};
use std::path::PathBuf;
use stride_msk::builtin::{compare, lower_limb, writer, MeasuredDimensions, Subject};

/// The built-in lower-limb musculoskeletal model.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

#[derive(clap::Subcommand, Debug)]
pub enum What {
    Builtin(BuiltinArgs),
    CompareMomentArms(CompareArgs),
}

/// The subject the model is scaled to.
#[derive(clap::Args, Debug, Clone)]
pub struct SubjectArgs {
    /// Body height, m.
    #[arg(long, value_parser = values::height_m)]
    pub height: f64,
    /// Body mass, kg.
    #[arg(long, value_parser = values::mass_kg)]
    pub mass: f64,
    /// Foot length, m (else scaled from height).
    #[arg(long, value_parser = values::body_length_m)]
    pub foot_length: Option<f64>,
    /// Floor to the hip joint centre, m.
    #[arg(long, value_parser = values::body_length_m)]
    pub hip_height: Option<f64>,
    /// Floor to the knee joint centre, m.
    #[arg(long, value_parser = values::body_length_m)]
    pub knee_height: Option<f64>,
    /// Floor to the ankle joint centre, m.
    #[arg(long, value_parser = values::body_length_m)]
    pub ankle_height: Option<f64>,
    /// Between the hip joint centres, m.
    #[arg(long, value_parser = values::body_length_m)]
    pub hip_width: Option<f64>,
}

impl SubjectArgs {
    fn subject(&self) -> Result<Subject, CliError> {
        let f = |v: Option<f64>| v.unwrap_or(0.0) as f32;
        let s = Subject {
            height_m: self.height,
            mass_kg: self.mass,
            dims: MeasuredDimensions {
                foot_length: f(self.foot_length),
                hip_height: f(self.hip_height),
                knee_height: f(self.knee_height),
                ankle_height: f(self.ankle_height),
                hip_width: f(self.hip_width),
                shoulder_width: 0.0,
            },
        };
        s.check()
            .map_err(|e| CliError::Failed(format!("subject: {e}")))?;
        Ok(s)
    }
}

/// Writes the built-in model scaled to a subject as an OpenSim 4.0 `.osim` file.
///
/// Example:
///   stride model builtin --height 1.80 --mass 72.6 -o builtin.osim
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct BuiltinArgs {
    #[command(flatten)]
    pub subject: SubjectArgs,
    /// Output `.osim` file.
    #[arg(short, long)]
    pub output: PathBuf,
}

/// Hip, knee and ankle flexion moment arms of the built-in model against a reference model's
/// (an OpenSim geometry folder: q_ik.csv, moment_arms.csv, muscles.csv), per muscle and per group.
///
/// Example (gait2392 subject01: 72.6 kg; 1.80 m from the Top.Head marker of its walk1 .trc):
///   stride model compare-moment-arms --reference ../shared/data/opensim/gait2392/reference/geometry --height 1.80 --mass 72.6
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct CompareArgs {
    /// Reference geometry folder.
    #[arg(long)]
    pub reference: PathBuf,
    #[command(flatten)]
    pub subject: SubjectArgs,
    /// Write the comparison as JSON to this file.
    #[arg(long)]
    pub json: Option<PathBuf>,
}

pub fn run(a: Args) -> Result<(), CliError> {
    match a.what {
        What::Builtin(b) => {
            let s = b.subject.subject()?;
            let m = lower_limb(&s);
            let credits = format!(
                "stride built-in lower-limb model, scaled to {} m, {} kg (stride {})",
                s.height_m,
                s.mass_kg,
                env!("CARGO_PKG_VERSION")
            );
            let text = writer::to_osim(&m, &credits)
                .map_err(|e| CliError::Failed(format!("{}: {e}", b.output.display())))?;
            stride_lab::atomic::write_bytes(&b.output, text)
                .map_err(|e| CliError::Failed(format!("{}: {e}", b.output.display())))?;
            println!(
                "wrote {}: {} bodies, {} coordinates, {} muscles, {} actuators",
                b.output.display(),
                m.bodies.len() - 1,
                m.coordinates.len(),
                m.muscles.len(),
                m.actuators.len()
            );
            Ok(())
        }
        What::CompareMomentArms(c) => {
            Files::new()
                .inputs_in("the --reference folder's", &c.reference)
                .output_opt("--json", c.json.as_ref())
                .check()?;
            let s = c.subject.subject()?;
            let m = lower_limb(&s);
            let r = compare::compare(&m, &c.reference).map_err(|e| match e {
                compare::CompareError::Format { .. } => CliError::InvalidData(e.to_string()),
                _ => CliError::Failed(e.to_string()),
            })?;
            println!(
                "moment arms, built-in ({} m, {} kg) vs reference, {} poses; RMS differences in mm",
                s.height_m, s.mass_kg, r.frames
            );
            println!("{:<16} {:>9} {:>8}", "coordinate", "RMS mm", "samples");
            for (c, rms, n) in &r.joints {
                println!("{c:<16} {rms:>9.1} {n:>8}");
            }
            println!(
                "\n{:<16} {:<15} {:>8} {:>9} {:>9} {:>10} {:>10}",
                "coordinate", "group", "RMS mm", "ref mm", "built mm", "ref N·m", "built N·m"
            );
            for g in &r.groups {
                println!(
                    "{:<16} {:<15} {:>8.1} {:>9.1} {:>9.1} {:>10.1} {:>10.1}",
                    g.coordinate,
                    g.group,
                    g.rms_mm,
                    g.mean_reference_mm,
                    g.mean_builtin_mm,
                    g.capacity_reference_nm,
                    g.capacity_builtin_nm
                );
            }
            println!(
                "\n{:<14} {:<16} {:>8} {:>9} {:>9}",
                "muscle", "coordinate", "RMS mm", "ref mm", "built mm"
            );
            for d in r.muscles.iter().filter(|d| d.coordinate.ends_with("_r")) {
                println!(
                    "{:<14} {:<16} {:>8.1} {:>9.1} {:>9.1}",
                    d.muscle, d.coordinate, d.rms_mm, d.mean_reference_mm, d.mean_builtin_mm
                );
            }
            if let Some(j) = &c.json {
                let text = serde_json::to_string_pretty(&r.to_json())
                    .map_err(|e| CliError::Failed(e.to_string()))?;
                stride_lab::atomic::write_bytes(j, text)
                    .map_err(|e| CliError::Failed(format!("{}: {e}", j.display())))?;
            }
            Ok(())
        }
    }
}
