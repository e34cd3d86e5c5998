//! `stride bench analyze …`: timing figures for the musculoskeletal analysis; `stride bench
//! qemu`: how fast the hub firmware runs under QEMU against the simulated sensor bus; `stride
//! bench opensense` ([`super::bench_opensense`]): stride's orientation fit against OpenSense's;
//! `stride bench replay` ([`super::bench_replay`]): raw samples through the hub's fusion (not
//! tests).

use super::analyze::{run_analysis, Args as AnalyzeArgs};
use super::{values, CliError};
use std::path::PathBuf;

/// Benchmarks.
#[derive(clap::Args, Debug)]
pub struct Args {
    #[command(subcommand)]
    pub what: What,
}

#[derive(clap::Subcommand, Debug)]
pub enum What {
    /// Time `stride analyze` (its options; --out is not written): per-frame stage times on one
    /// thread, and the whole run on --threads, against OpenSim's timings if given.
    Analyze(Box<BenchAnalyze>),
    /// Run the hub firmware under QEMU on a simulated walk as fast as it goes (no pacing, as the
    /// QEMU tests run it): wall-clock time per simulated second while it ticks, and the bus
    /// tunnel's round trips.
    ///
    /// Example: stride bench qemu --firmware firmware/target/thumbv7em-none-eabihf/release/qemu
    #[cfg(feature = "sim")]
    Qemu(BenchQemu),
    /// Time stride's orientation fit of an OpenSense folder against OpenSense's own IMU IK of
    /// the same frames, side by side (OpenSense through OpenSim's Python bindings, where
    /// installed).
    ///
    /// Example: stride bench opensense ../shared/data/real/opensense_xsens_walk --runs 3
    #[cfg(feature = "eval")]
    Opensense(super::bench_opensense::BenchOpenSense),
    /// Time the replay of raw IMU samples through the hub's fusion in process (what `stride
    /// import imu` and `stride eval imu` run), against real time.
    ///
    /// Example: stride bench replay --sensors 17 --rate 1000 --seconds 60
    Replay(super::bench_replay::BenchReplay),
}

#[cfg(feature = "sim")]
#[derive(clap::Args, Debug)]
pub struct BenchQemu {
    /// The firmware image (`cargo build --release` in firmware/).
    #[arg(
        long,
        default_value = "firmware/target/thumbv7em-none-eabihf/release/qemu"
    )]
    pub firmware: PathBuf,
    /// Seconds of simulated walking (1 s standing first).
    #[arg(long, default_value_t = 10.0, value_parser = values::bench_walk_s)]
    pub seconds: f64,
    /// Repetitions (the best is reported).
    #[arg(long, default_value_t = 3, value_parser = values::repeat)]
    pub repeat: usize,
    /// Print the figures as JSON.
    #[arg(long)]
    pub json: bool,
}

/// `stride bench qemu`.
#[cfg(feature = "sim")]
fn bench_qemu(b: &BenchQemu) -> Result<(), CliError> {
    let scenario = stride_sim::Scenario::walk_after(1.0, b.seconds, 5);
    // Generous: a broken tunnel fails on its own idle timeout long before.
    let timeout = std::time::Duration::from_secs_f64(120.0 + 60.0 * b.seconds);
    let mut best: Option<stride_sim::qemu::QemuRun> = None;
    for _ in 0..b.repeat.max(1) {
        let run = stride_sim::qemu::run(&b.firmware, &scenario, timeout)
            .map_err(|e| CliError::Failed(e.to_string()))?;
        if run.link_errors != 0 {
            return Err(CliError::Failed(format!(
                "{} corrupt tunnel messages; console: {}",
                run.link_errors,
                run.console.trim()
            )));
        }
        let better = |r: &stride_sim::qemu::QemuRun, than: &stride_sim::qemu::QemuRun| {
            r.tunnel.ticking < than.tunnel.ticking
        };
        if best.as_ref().is_none_or(|x| better(&run, x)) {
            best = Some(run);
        }
    }
    let Some(run) = best else { return Ok(()) };
    let t = run.tunnel;
    let per_s = t.wall_per_simulated_s().unwrap_or(f64::NAN);
    let ticks = t.ticks.max(1) as f64;
    if b.json {
        println!(
            "{}",
            serde_json::json!({
                "seconds": b.seconds,
                "repeat": b.repeat.max(1),
                "ticks": t.ticks,
                "ticking_wall_s": t.ticking.as_secs_f64(),
                "wall_s_per_simulated_s": per_s,
                "run_wall_s": run.wall.as_secs_f64(),
                "transactions": run.transactions,
                "frames_from_firmware": t.frames,
            })
        );
    } else {
        println!(
            "stride bench qemu: {} s walk, best of {}",
            b.seconds,
            b.repeat.max(1)
        );
        println!(
            "  ticking: {} ticks in {:.2} s of wall clock = {per_s:.3} s per simulated second ({:.2}× real time)",
            t.ticks,
            t.ticking.as_secs_f64(),
            1.0 / per_s
        );
        println!(
            "  bus tunnel: {} transactions ({:.1} per tick) in {} frames from the firmware ({:.2} round trips per tick, the tick's own included)",
            run.transactions,
            run.transactions as f64 / ticks,
            t.frames,
            t.frames as f64 / ticks
        );
        println!(
            "  whole run with QEMU's start and the firmware's boot: {:.2} s",
            run.wall.as_secs_f64()
        );
    }
    Ok(())
}

#[derive(clap::Args, Debug)]
pub struct BenchAnalyze {
    #[command(flatten)]
    pub analyze: AnalyzeArgs,
    /// Repetitions (the best is reported).
    #[arg(long, default_value_t = 5, value_parser = values::repeat)]
    pub repeat: usize,
    /// OpenSim's timings.json (keys id_ik and so_ik_p3_nophys, field wall_run_s) to compare with.
    #[arg(long)]
    pub opensim_timings: Option<PathBuf>,
}

fn json_number(text: &str, object: &str, key: &str) -> Option<f64> {
    let start = text.find(&format!("\"{object}\""))?;
    let rest = &text[start..];
    let end = rest.find('}').unwrap_or(rest.len());
    let obj = &rest[..end];
    let k = obj.find(&format!("\"{key}\""))?;
    let after = obj[k..].split_once(':')?.1.trim_start();
    let num: String = after
        .chars()
        .take_while(|c| c.is_ascii_digit() || matches!(c, '.' | 'e' | 'E' | '-' | '+'))
        .collect();
    num.parse().ok()
}

pub fn run(a: Args) -> Result<(), CliError> {
    let b = match a.what {
        What::Analyze(b) => *b,
        #[cfg(feature = "sim")]
        What::Qemu(q) => return bench_qemu(&q),
        #[cfg(feature = "eval")]
        What::Opensense(o) => return super::bench_opensense::run(&o),
        What::Replay(r) => return super::bench_replay::run(&r),
    };
    let reps = b.repeat.max(1);
    let mut best1 = None::<(f64, f64, f64, f64, usize)>;
    let mut best_n = f64::INFINITY;
    let mut iters = 0;
    for _ in 0..reps {
        let one = run_analysis(&b.analyze, 1)?;
        let r = &one.results;
        let n = r.times.len();
        iters = r.solver_iterations;
        let cand = (
            1e3 * r.stage.kinematics / n as f64,
            1e3 * r.stage.inverse_dynamics / n as f64,
            1e3 * r.stage.recruitment / n as f64,
            r.total_s,
            n,
        );
        if best1.is_none_or(|x| cand.3 < x.3) {
            best1 = Some(cand);
        }
        let t = std::time::Instant::now();
        let many = run_analysis(&b.analyze, b.analyze.threads)?;
        let _ = many;
        best_n = best_n.min(t.elapsed().as_secs_f64());
    }
    let Some((k, id, rec, total1, n)) = best1 else {
        return Ok(());
    };
    println!("stride bench analyze: {n} frames, best of {reps}");
    println!("  single thread, per frame: kinematics {k:.3} ms, inverse dynamics {id:.3} ms, recruitment {rec:.3} ms ({:.1} interior-point iterations)", iters as f64 / n as f64);
    println!(
        "  whole analysis (analysis only, 1 thread): {:.3} s",
        total1
    );
    println!(
        "  whole run incl. reading inputs, {} thread(s): {:.3} s",
        b.analyze.threads, best_n
    );
    if let Some(p) = &b.opensim_timings {
        let text = std::fs::read_to_string(p)
            .map_err(|e| CliError::Failed(format!("cannot read {}: {e}", p.display())))?;
        let id_s = json_number(&text, "id_ik", "wall_run_s");
        let so_s = json_number(&text, "so_ik_p3_nophys", "wall_run_s");
        let so_ms = json_number(&text, "so_ik_p3_nophys", "time_per_frame_ms");
        if let (Some(id_s), Some(so_s)) = (id_s, so_s) {
            println!(
                "  OpenSim 4.6 ID + SO (p=3, constant strength): {:.3} s → stride {:.0}× faster",
                id_s + so_s,
                (id_s + so_s) / best_n
            );
        }
        if let Some(so_ms) = so_ms {
            println!(
                "  OpenSim SO per frame {so_ms:.1} ms vs stride recruitment {rec:.3} ms → {:.0}×",
                so_ms / rec
            );
        }
    }
    Ok(())
}
