//! `cargo xtask demo`: simulated walking → the hub → `stride record` → `analyze` → `report`;
//! `--live-check`: `stride live` against the simulated hub.

use crate::images::{firmware_elf, root};
use crate::process::{cargo, run};
use crate::setup::{ensure_qemu, ensure_toolchain};
use std::io::{BufRead, BufReader};
use std::path::Path;
use std::process::{Command, ExitCode, Stdio};
use std::time::Instant;

/// Builds the `stride` binary (release) in `root`'s target folder.
pub(crate) fn build_stride(root: &Path) -> bool {
    let (ok, _) = run(
        "stride release build",
        cargo().current_dir(root).args([
            "build",
            "--release",
            "-p",
            "stride-cli",
            "--bin",
            "stride",
        ]),
    );
    ok
}

pub(crate) fn demo(args: &[String]) -> ExitCode {
    let root = root();
    let mut mode = None; // Some(true): QEMU, Some(false): in process, None: QEMU when available
    let mut seconds: Option<String> = None;
    let mut live_check = false;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--qemu" => mode = Some(true),
            "--in-process" => mode = Some(false),
            "--live-check" => live_check = true,
            "--seconds" => match it.next() {
                Some(s) => seconds = Some(s.clone()),
                None => {
                    eprintln!("xtask demo: --seconds needs a value");
                    return ExitCode::from(2);
                }
            },
            other => {
                eprintln!(
                    "xtask demo: unknown argument {other}; use [--qemu | --in-process] [--seconds S] [--live-check]"
                );
                return ExitCode::from(2);
            }
        }
    }
    let ok = build_stride(&root);
    if !ok {
        return ExitCode::FAILURE;
    }
    let stride = root.join("target/release/stride");
    let qemu = match mode {
        Some(false) => false,
        Some(true) => {
            if let Err(e) = ensure_qemu() {
                eprintln!("xtask demo: {e}");
                return ExitCode::FAILURE;
            }
            true
        }
        // The firmware under QEMU when it can be had (installed as root), else in process.
        None => match ensure_qemu() {
            Ok(()) => true,
            Err(e) => {
                println!("xtask demo: {e}");
                false
            }
        },
    };
    let firmware = if qemu {
        if let Err(e) = ensure_toolchain() {
            println!("xtask demo: {e}");
        }
        let (ok, _) = run(
            "firmware release build",
            cargo()
                .current_dir(root.join("firmware"))
                .args(["build", "--release"]),
        );
        if !ok {
            if mode == Some(true) {
                return ExitCode::FAILURE;
            }
            println!("xtask demo: the firmware did not build; running the hub in process");
            None
        } else {
            Some(firmware_elf())
        }
    } else {
        if mode.is_none() {
            println!("xtask demo: qemu-system-arm not found; running the hub in process (install it for the firmware under QEMU)");
        }
        None
    };
    // 2 s N-pose, 3 s start, 15 s walking. Under QEMU the firmware runs faster than real time
    // (`stride bench qemu`), so the recording takes about as long as the walk.
    let seconds = seconds.unwrap_or_else(|| "20".into());
    if live_check {
        return live_check_run(&stride, firmware.as_deref(), &seconds);
    }
    let out = root.join("out/demo");
    let rec = out.join("walk.rec");
    let analysis = out.join("analysis");
    let _ = std::fs::create_dir_all(&out);
    let _ = std::fs::remove_file(&rec);
    let _ = std::fs::remove_dir_all(&analysis);

    // 1. The in-process chain against the simulation's truth (quick).
    println!("\nxtask demo: 1/4 simulated walking through the hub, compared with the truth");
    let truth_ok = Command::new(&stride)
        .args(["demo", "--seconds", &seconds, "--out"])
        .arg(&out)
        .status()
        .is_ok_and(|s| s.success());
    if !truth_ok {
        return ExitCode::FAILURE;
    }
    // 2. A simulated hub on a TCP port, recorded as a user would record a real one.
    println!(
        "\nxtask demo: 2/4 stride record from a simulated hub ({})",
        if firmware.is_some() {
            "the firmware under QEMU"
        } else {
            "in process"
        }
    );
    let Some((mut sim, addr)) = serve(&stride, firmware.as_deref(), &seconds, true) else {
        return ExitCode::FAILURE;
    };
    let rec_ok = Command::new(&stride)
        .args(["record", "--tcp", &addr])
        .arg(&rec)
        .status()
        .is_ok_and(|s| s.success());
    let _ = sim.wait();
    if !rec_ok {
        return ExitCode::FAILURE;
    }
    println!("\nxtask demo: 3/4 stride analyze");
    let an_ok = Command::new(&stride)
        .arg("analyze")
        .arg(&rec)
        .arg("--out")
        .arg(&analysis)
        .status()
        .is_ok_and(|s| s.success());
    if !an_ok {
        return ExitCode::FAILURE;
    }
    println!("\nxtask demo: 4/4 stride report");
    match Command::new(&stride).arg("report").arg(&analysis).output() {
        Ok(o) if o.status.success() => {
            let path = String::from_utf8_lossy(&o.stdout).trim().to_string();
            println!("\nreport: {path}");
            ExitCode::SUCCESS
        }
        Ok(o) => {
            eprintln!("{}", String::from_utf8_lossy(&o.stderr));
            ExitCode::FAILURE
        }
        Err(e) => {
            eprintln!("xtask demo: cannot run stride report: {e}");
            ExitCode::FAILURE
        }
    }
}

/// Starts `stride simulate --serve 127.0.0.1:0`; returns it and the address it serves.
pub(crate) fn serve(
    stride: &Path,
    firmware: Option<&Path>,
    seconds: &str,
    fast: bool,
) -> Option<(std::process::Child, String)> {
    let mut cmd = Command::new(stride);
    cmd.args(["simulate", "--serve", "127.0.0.1:0", "--seconds", seconds]);
    if let Some(elf) = firmware {
        cmd.arg("--firmware").arg(elf);
    }
    if fast {
        cmd.arg("--fast");
    }
    let mut child = match cmd.stdout(Stdio::piped()).spawn() {
        Ok(c) => c,
        Err(e) => {
            eprintln!("xtask demo: cannot start stride simulate: {e}");
            return None;
        }
    };
    let mut lines = BufReader::new(child.stdout.take()?).lines();
    let first = lines.next()?.ok()?;
    let Some(addr) = first.strip_prefix("serving on ").map(str::to_string) else {
        eprintln!("xtask demo: stride simulate said {first:?}");
        let _ = child.kill();
        return None;
    };
    // Keep echoing what the simulator says (its summary at the end).
    std::thread::spawn(move || {
        for l in lines.map_while(Result::ok) {
            println!("  simulator: {l}");
        }
    });
    Some((child, addr))
}

/// `stride live --tcp` against the simulated hub for `seconds`: prints the frame rate it kept
/// up with and the losses (the 240 Hz check; a measurement, not a test).
pub(crate) fn live_check_run(stride: &Path, firmware: Option<&Path>, seconds: &str) -> ExitCode {
    // Real time for the in-process hub: 240 frames per second of wall clock.
    let Some((mut sim, addr)) = serve(stride, firmware, seconds, false) else {
        return ExitCode::FAILURE;
    };
    let start = Instant::now();
    let out = Command::new(stride)
        .args(["live", "--tcp", &addr, "--json"])
        .stderr(Stdio::inherit())
        .output();
    let wall = start.elapsed().as_secs_f64();
    let _ = sim.wait();
    let Ok(out) = out else {
        eprintln!("xtask demo: cannot run stride live");
        return ExitCode::FAILURE;
    };
    let text = String::from_utf8_lossy(&out.stdout);
    let Some(summary) = text.lines().last() else {
        eprintln!("xtask demo: stride live printed nothing");
        return ExitCode::FAILURE;
    };
    // Pull the figures out of the summary without a JSON dependency in xtask.
    let field = |k: &str| -> String {
        summary
            .split(&format!("\"{k}\":"))
            .nth(1)
            .map(|r| r.split([',', '}']).next().unwrap_or("").to_string())
            .unwrap_or_default()
    };
    let frames: f64 = field("frames").parse().unwrap_or(0.0);
    println!(
        "\nxtask demo --live-check ({}): {} frames in {wall:.1} s of wall clock = {:.1} Hz; lost {}, corrupt {}; per-second rate seen live: last {} Hz",
        if firmware.is_some() { "firmware under QEMU" } else { "hub in process, real time" },
        frames,
        frames / wall,
        field("lost"),
        field("corrupt"),
        field("rate_hz"),
    );
    if out.status.success() {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}
