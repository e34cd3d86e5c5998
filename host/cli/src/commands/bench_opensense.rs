//! `stride bench opensense FOLDER`: stride's orientation fit of an OpenSense folder (as `eval
//! imu --opensense` does it) against OpenSense's own IMU IK of the same frames, both timed
//! here, side by side: OpenSense through OpenSim's Python bindings
//! (`host/scripts/opensense_ik_time.py`; `pip install opensim`), where they are installed.

use super::{values, CliError};
use std::path::PathBuf;
use std::process::Command;

/// Time stride's and OpenSense's orientation fit of an OpenSense folder, side by side.
///
/// Example: stride bench opensense ../shared/data/real/opensense_xsens_walk --runs 3
#[derive(clap::Args, Debug)]
pub struct BenchOpenSense {
    /// The OpenSense folder (as `stride eval imu --opensense` reads it).
    pub folder: PathBuf,
    /// Runs of each (the fastest and the median are reported).
    #[arg(long, default_value_t = 3, value_parser = values::repeat)]
    pub runs: usize,
    /// The Python with OpenSim's bindings (`pip install opensim`).
    #[arg(long, default_value = "python3")]
    pub python: String,
    /// The script that runs OpenSense's IK.
    #[arg(long, default_value = "host/scripts/opensense_ik_time.py")]
    pub script: PathBuf,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// `stride bench opensense`.
pub fn run(b: &BenchOpenSense) -> Result<(), CliError> {
    let mut ours = Vec::new();
    let mut frames = 0;
    for _ in 0..b.runs {
        let r = stride_eval::imu::evaluate_opensense(&b.folder, None)
            .map_err(|e| CliError::from_error(&e))?;
        frames = r.frames;
        ours.push(r.stride_s);
    }
    let best = ours.iter().copied().fold(f64::INFINITY, f64::min);
    println!(
        "stride bench opensense: {frames} frames of {}",
        b.folder.display()
    );
    println!(
        "  stride's fit: fastest {best:.3} s, median {:.3} s of {} runs ({:.2} ms per frame, one thread)",
        median(&mut ours),
        b.runs,
        best / frames.max(1) as f64 * 1e3
    );
    let scratch =
        std::env::temp_dir().join(format!("stride-bench-opensense-{}", std::process::id()));
    let out = Command::new(&b.python)
        .arg(&b.script)
        .arg(&b.folder)
        .arg(&scratch)
        .arg(b.runs.to_string())
        .env("OMP_NUM_THREADS", "1")
        .output();
    let _ = std::fs::remove_dir_all(&scratch);
    let result = match out {
        Ok(o) if o.status.success() => {
            let text = String::from_utf8_lossy(&o.stdout);
            let line = text
                .lines()
                .rev()
                .find(|l| l.starts_with('{'))
                .unwrap_or("");
            serde_json::from_str::<serde_json::Value>(line)
                .map_err(|e| format!("its output is not the JSON line expected ({e})"))
        }
        Ok(o) => Err(format!(
            "it failed: {}",
            String::from_utf8_lossy(&o.stderr)
                .lines()
                .rev()
                .find(|l| !l.trim().is_empty())
                .unwrap_or("")
        )),
        Err(e) => Err(format!("{} could not be started: {e}", b.python)),
    };
    match result {
        Ok(v) => {
            let mut wall: Vec<f64> = v["wall_s"]
                .as_array()
                .map(|a| a.iter().filter_map(|x| x.as_f64()).collect())
                .unwrap_or_default();
            if wall.is_empty() {
                println!("  OpenSense: no timings in its output");
                return Ok(());
            }
            let fastest = wall.iter().copied().fold(f64::INFINITY, f64::min);
            println!(
                "  OpenSense's IK ({}): fastest {fastest:.3} s, median {:.3} s of {} runs, {} frames",
                v["opensim"].as_str().unwrap_or("OpenSim"),
                median(&mut wall),
                wall.len(),
                v["frames"]
            );
            println!(
                "  stride {:.1}× faster (fastest against fastest)",
                fastest / best
            );
        }
        Err(why) => println!(
            "  OpenSense not run: {} {} {why} (install OpenSim's bindings: pip install opensim)",
            b.python,
            b.script.display()
        ),
    }
    Ok(())
}
