//! `cargo xtask soak [--hours H] [--qemu-hours Q]`: long runs, measured, not tested (not in
//! CI). `stride record` from the simulated hub in process for H simulated hours (6 by default),
//! unpaced, then from the hub firmware under QEMU for Q hours (1; 0 skips it): the recorder's
//! resident memory over the run (from /proc), its growth per simulated hour, and the frames,
//! losses and damage the recording holds (`stride decode --json`).

use crate::demo::{build_stride, serve};
use crate::images::{firmware_elf, root};
use crate::process::{cargo, run};
use std::path::Path;
use std::process::{Command, ExitCode, Stdio};
use std::time::{Duration, Instant};

/// One reading of the recorder: wall seconds, its resident memory (kB), the file's bytes.
struct Sample {
    wall_s: f64,
    rss_kb: u64,
    bytes: u64,
}

/// `VmRSS` of process `pid`, kB.
fn rss_kb(pid: u32) -> Option<u64> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))
        .and_then(|v| v.split_whitespace().next())
        .and_then(|v| v.parse().ok())
}

/// Records `hours` of the simulated hub (in process, or `firmware` under QEMU) and prints what
/// was measured; false when a step failed.
fn soak_one(stride: &Path, firmware: Option<&Path>, hours: f64, name: &str) -> bool {
    let seconds = (hours * 3600.0).round().max(10.0);
    let out = root().join("out/soak");
    let _ = std::fs::create_dir_all(&out);
    let rec = out.join(format!("{name}.rec"));
    let _ = std::fs::remove_file(&rec);
    println!("\nxtask soak: {name}: {seconds} simulated seconds, unpaced");
    let Some((mut sim, addr)) = serve(stride, firmware, &seconds.to_string(), true) else {
        return false;
    };
    let mut recorder = match Command::new(stride)
        .args(["record", "--tcp", &addr])
        .arg(&rec)
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
    {
        Ok(c) => c,
        Err(e) => {
            println!("xtask soak: cannot start stride record: {e}");
            let _ = sim.kill();
            return false;
        }
    };
    let start = Instant::now();
    let mut samples = Vec::new();
    let status = loop {
        if let Ok(Some(s)) = recorder.try_wait() {
            break s;
        }
        if let Some(kb) = rss_kb(recorder.id()).filter(|&kb| kb > 0) {
            samples.push(Sample {
                wall_s: start.elapsed().as_secs_f64(),
                rss_kb: kb,
                bytes: std::fs::metadata(&rec).map_or(0, |m| m.len()),
            });
        }
        std::thread::sleep(Duration::from_secs(2));
    };
    let _ = sim.wait();
    let wall = start.elapsed().as_secs_f64();
    let total = std::fs::metadata(&rec).map_or(0, |m| m.len()).max(1);
    // Simulated time at a sample: the share of the recording written by then.
    let sim_h = |s: &Sample| hours * s.bytes as f64 / total as f64;
    println!("  simulated h   wall s    RSS MB   recording MB");
    let step = (samples.len() / 20).max(1);
    for s in samples.iter().step_by(step) {
        println!(
            "  {:>11.2} {:>8.0} {:>9.1} {:>14.1}",
            sim_h(s),
            s.wall_s,
            s.rss_kb as f64 / 1024.0,
            s.bytes as f64 / 1e6
        );
    }
    // Growth after the first tenth (start-up allocations), per simulated hour.
    let settled = samples.iter().find(|s| sim_h(s) >= hours * 0.1);
    let last = samples.last();
    if let (Some(a), Some(b)) = (settled, last) {
        let dh = (sim_h(b) - sim_h(a)).max(1e-9);
        println!(
            "  RSS {:.1} MB → {:.1} MB: {:+.2} MB per simulated hour (goal ≤ 1 MB)",
            a.rss_kb as f64 / 1024.0,
            b.rss_kb as f64 / 1024.0,
            (b.rss_kb as f64 - a.rss_kb as f64) / 1024.0 / dh
        );
    }
    println!(
        "  {wall:.0} s of wall clock for {hours} simulated hours ({:.1}× real time); stride record {}",
        hours * 3600.0 / wall.max(1e-9),
        if status.success() { "ended cleanly" } else { "FAILED" }
    );
    let decoded = Command::new(stride)
        .args(["decode", "--json"])
        .arg(&rec)
        .output();
    match decoded {
        Ok(o) => println!(
            "  the recording: {}",
            String::from_utf8_lossy(&o.stdout).trim()
        ),
        Err(e) => println!("  cannot decode the recording: {e}"),
    }
    status.success()
}

pub(crate) fn soak(args: &[String]) -> ExitCode {
    let (mut hours, mut qemu_hours) = (6.0f64, 1.0f64);
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let value = it.next().and_then(|v| v.parse::<f64>().ok());
        match (a.as_str(), value) {
            ("--hours", Some(h)) if h.is_finite() && h > 0.0 && h <= 168.0 => hours = h,
            ("--qemu-hours", Some(h)) if h.is_finite() && (0.0..=168.0).contains(&h) => {
                qemu_hours = h
            }
            _ => {
                eprintln!("usage: cargo xtask soak [--hours H (0–168, default 6)] [--qemu-hours Q (0–168, default 1)]");
                return ExitCode::from(2);
            }
        }
    }
    let root = root();
    if !build_stride(&root) {
        return ExitCode::FAILURE;
    }
    let stride = root.join("target/release/stride");
    let mut ok = soak_one(&stride, None, hours, "in-process");
    if qemu_hours > 0.0 {
        let (built, _) = run(
            "firmware release build",
            cargo()
                .current_dir(root.join("firmware"))
                .args(["build", "--release"]),
        );
        ok &= built && soak_one(&stride, Some(&firmware_elf()), qemu_hours, "qemu");
    }
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
