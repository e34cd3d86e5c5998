//! `stride demo`: simulated walking through the hub's code, over the wire protocol, into the host.

use super::paths::Files;
use super::{values, CliError};
use std::path::PathBuf;
use stride_host::demo;
use stride_host::stream::describe_losses;
use stride_lab::atomic;
use stride_sim::Scenario;

/// Run simulated walking through the chain and compare with the simulation's truth.
///
/// Examples:
///   stride demo
///   stride demo --seconds 60 --firmware firmware/target/thumbv7em-none-eabihf/release/qemu
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    /// Seconds of simulated time (2 s standing in N-pose, then walking).
    #[arg(long, default_value_t = 20.0, value_parser = values::simulated_s)]
    pub seconds: f64,
    /// Seed of the sensors' noise and bias.
    #[arg(long, default_value_t = 1, value_parser = values::seed)]
    pub seed: u64,
    /// Run the hub firmware image under QEMU instead of in process.
    #[arg(long)]
    pub firmware: Option<PathBuf>,
    /// Output folder.
    #[arg(long, default_value = "out/demo")]
    pub out: PathBuf,
}

pub fn run(a: Args) -> Result<(), CliError> {
    let (csv, stream_path) = outputs(&a.out);
    Files::new()
        .input_opt("--firmware", a.firmware.as_ref())
        .output("--out", &csv)
        .output("--out", &stream_path)
        .check()?;
    let scenario = Scenario::walk(a.seconds, a.seed);
    let r =
        demo::run(&scenario, a.firmware.as_deref()).map_err(|e| CliError::Failed(e.to_string()))?;
    std::fs::create_dir_all(&a.out)
        .map_err(|e| CliError::Failed(format!("cannot create {}: {e}", a.out.display())))?;
    atomic::write(&csv, |w| {
        stride_host::segments_csv::write(w, &r.decoded.frames)
    })
    .map_err(|e| CliError::Failed(format!("writing {}: {e}", csv.display())))?;
    atomic::write_bytes(&stream_path, &r.stream)
        .map_err(|e| CliError::Failed(format!("writing {}: {e}", stream_path.display())))?;
    let frames = r.decoded.frames.len();
    let fb = &r.decoded.frame_bytes;
    let (min_b, max_b) = (
        fb.iter().min().copied().unwrap_or(0),
        fb.iter().max().copied().unwrap_or(0),
    );
    let mean_b = if frames > 0 {
        fb.iter().sum::<usize>() as f64 / frames as f64
    } else {
        0.0
    };
    println!(
        "stride demo: {:.0} s of simulated walking, 17 IMUs at 1 kHz, hub {}",
        a.seconds, r.ran_on
    );
    println!(
        "  frames received   {frames} ({:.1} Hz)",
        frames as f64 / a.seconds
    );
    println!("  lost / corrupt    {} / {}", r.stats.lost, r.stats.corrupt);
    println!(
        "  stream            {}",
        describe_losses(&r.stats, r.pending)
    );
    println!("  bytes per frame   {mean_b:.1} mean, {min_b}–{max_b} (budget 384)");
    println!(
        "  orientation error {:.2}° mean over {} calibrated frames (worst segment {:.2}°, {})",
        r.error.mean_deg,
        r.error.frames,
        r.error
            .per_segment_deg
            .iter()
            .cloned()
            .fold(f64::NAN, f64::max),
        stride_core::body::Segment::ALL[r
            .error
            .per_segment_deg
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(i, _)| i)
            .unwrap_or(0)]
        .name()
    );
    let k = &r.kinetics;
    println!(
        "  pelvis tracked    {:.1} m walked (truth {:.1} m); heel strikes right {}, left {}",
        k.walked.0, k.walked.1, k.heel_strikes[0], k.heel_strikes[1]
    );
    if k.frames > 0 {
        println!(
            "  GRF on the hub    total force off by {:.2} %BW RMS over {} steady frames; peak vertical {:.2} BW (walker {:.2})",
            k.force_rms_bw, k.frames, k.peak_vertical.0, k.peak_vertical.1
        );
    }
    println!(
        "  wrote             {} and {}",
        csv.display(),
        stream_path.display()
    );
    Ok(())
}

/// The files the demo writes into `out`: the segment frames and the hub's byte stream.
fn outputs(out: &std::path::Path) -> (PathBuf, PathBuf) {
    (out.join("segments.csv"), out.join("stream.bin"))
}
