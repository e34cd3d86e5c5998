//! `cargo xtask bench`: the hub's cost on the Cortex-M4F under QEMU with `-icount shift=0`
//! (instructions per filter update and per output frame), the board image's flash and RAM, and
//! the firmware's wall clock per simulated second.

use crate::demo::build_stride;
use crate::images::{board_elf, firmware_elf, image_size, root, BOARD_BUILD, THUMB};
use crate::process::{cargo, run};
use crate::setup::{ensure_qemu, ensure_toolchain};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// Runs the firmware binary `bin` under QEMU mps2-an386 with `-icount shift=0` (one retired
/// instruction per nanosecond of virtual time): its output lines.
pub(crate) fn run_counted(root: &Path, bin: &str) -> (bool, Vec<String>) {
    run(&format!("{bin} under QEMU"), &mut counted_qemu(root, bin))
}

/// QEMU running firmware binary `bin` (release) with one instruction per nanosecond of virtual
/// time and semihosting for its output and exit code.
pub(crate) fn counted_qemu(root: &Path, bin: &str) -> Command {
    let elf = root
        .join("firmware/target")
        .join(THUMB)
        .join("release")
        .join(bin);
    let mut cmd = Command::new("qemu-system-arm");
    cmd.args(["-machine", "mps2-an386", "-cpu", "cortex-m4", "-nographic"])
        .args([
            "-monitor",
            "none",
            "-semihosting-config",
            "enable=on,target=native",
        ])
        .args(["-icount", "shift=0", "-kernel"])
        .arg(&elf);
    cmd
}

/// The whole hub loop's cost per output frame, from `bench_frame`'s lines.
pub(crate) struct FrameCost {
    per_frame: u64,
    min: u64,
    max: u64,
    frames: u64,
    fake_per_tick: u64,
    /// (name, instructions per frame) of the breakdown run.
    parts: Vec<(&'static str, u64)>,
}

/// Parses and checks `bench_frame`'s output: every node running, the hub calibrated and
/// streaming, and the fakes' replay issued exactly the transactions the loop did (else the
/// subtraction would not match what was measured).
pub(crate) fn frame_cost(lines: &[String]) -> Result<FrameCost, String> {
    if !lines.iter().any(|l| l == "bench frame done") {
        return Err("bench_frame did not finish".into());
    }
    let find = |prefix: &str| {
        lines
            .iter()
            .find(|l| l.starts_with(prefix))
            .ok_or_else(|| format!("bench_frame printed no `{}` line", prefix.trim_end()))
    };
    let num = |line: &str, key: &str| -> Result<u64, String> {
        bench_fields(line)
            .iter()
            .find(|(k, _)| *k == key)
            .and_then(|(_, v)| v.parse().ok())
            .ok_or_else(|| format!("bench_frame: no number `{key}` in {line:?}"))
    };
    let head = find("bench frame ")?;
    let failed = bench_fields(head)
        .iter()
        .find(|(k, _)| *k == "failed")
        .map(|(_, v)| v.to_string())
        .unwrap_or_default();
    if failed != "0x0" {
        return Err(format!(
            "bench_frame: nodes failed (mask {failed}): {head:?}"
        ));
    }
    if num(head, "calibrated")? != 1 || num(head, "streaming")? != 1 {
        return Err(format!(
            "bench_frame: the hub was not calibrated and streaming: {head:?}"
        ));
    }
    let (tx, replay) = (
        num(head, "transactions")?,
        num(head, "replay_transactions")?,
    );
    if tx != replay {
        return Err(format!(
            "bench_frame: the fakes' replay issued {replay} transactions, the loop {tx}: their cost cannot be removed"
        ));
    }
    let parts_line = find("bench frame-breakdown ")?;
    let mut parts = Vec::new();
    for key in [
        "sampler",
        "fusion_ingest",
        "fusion_frame",
        "body_grf",
        "encode",
    ] {
        parts.push((key, num(parts_line, key)?));
    }
    Ok(FrameCost {
        per_frame: num(head, "per_frame")?,
        min: num(head, "min")?,
        max: num(head, "max")?,
        frames: num(head, "frames")?,
        fake_per_tick: num(head, "fake_per_tick")?,
        parts,
    })
}

/// The filters in the bench's output, in table order.
pub(crate) const BENCH_FILTERS: [&str; 4] = ["stride-9d", "stride-6d", "vqf-9d", "vqf-6d"];

/// `key=value` fields of a `bench ...` line.
pub(crate) fn bench_fields(line: &str) -> Vec<(&str, &str)> {
    line.split_whitespace()
        .skip(1)
        .filter_map(|f| f.split_once('='))
        .collect()
}

/// Builds `firmware/src/bin/bench.rs`, runs it under QEMU with `-icount shift=0` (one
/// instruction per nanosecond of virtual time), prints the table and optionally writes the JSON.
pub(crate) fn bench(args: &[String]) -> ExitCode {
    let json = match args {
        [] => None,
        [flag, file] if flag == "--json" => Some(PathBuf::from(file)),
        _ => {
            eprintln!("xtask bench: use [--json <file>]");
            return ExitCode::from(2);
        }
    };
    if let Err(e) = ensure_toolchain().and_then(|()| ensure_qemu()) {
        eprintln!("xtask bench: {e}");
        return ExitCode::FAILURE;
    }
    let root = root();
    let (ok, _) = run(
        "firmware bench build",
        cargo().current_dir(root.join("firmware")).args([
            "build",
            "--release",
            "--bin",
            "bench",
            "--bin",
            "bench_frame",
            "--bin",
            "qemu",
        ]),
    );
    if !ok {
        return ExitCode::FAILURE;
    }
    let (ok, lines) = run_counted(&root, "bench");
    if !ok || !lines.iter().any(|l| l == "bench done") {
        eprintln!("xtask bench: the bench did not finish");
        return ExitCode::FAILURE;
    }
    // filter -> (instructions per update, state bytes, final error)
    let mut rows: Vec<(String, u64, u64, String)> = Vec::new();
    for l in lines.iter().filter(|l| l.starts_with("bench ")) {
        let f = bench_fields(l);
        let get = |k: &str| f.iter().find(|(key, _)| *key == k).map(|(_, v)| *v);
        if l.starts_with("bench calib ") {
            let (e, m) = (get("expected"), get("measured"));
            let (Some(e), Some(m)) = (
                e.and_then(|v| v.parse::<f64>().ok()),
                m.and_then(|v| v.parse::<f64>().ok()),
            ) else {
                eprintln!("xtask bench: malformed line {l:?}");
                return ExitCode::FAILURE;
            };
            println!(
                "xtask bench: counter check: {m} measured / {e} known instructions = {:.5}",
                m / e
            );
            if (m / e - 1.0).abs() > 0.001 {
                eprintln!("xtask bench: the instruction counter is off by more than 0.1 %");
                return ExitCode::FAILURE;
            }
        } else if let Some(name) = get("filter") {
            let n = get("per_update").and_then(|v| v.parse().ok());
            let b = get("state_bytes").and_then(|v| v.parse().ok());
            let (Some(n), Some(b)) = (n, b) else {
                eprintln!("xtask bench: malformed line {l:?}");
                return ExitCode::FAILURE;
            };
            rows.push((
                name.to_string(),
                n,
                b,
                get("err_deg").unwrap_or("?").to_string(),
            ));
        }
    }
    let row = |name: &str| rows.iter().find(|r| r.0 == name);
    if let Some(missing) = BENCH_FILTERS.iter().find(|f| row(f).is_none()) {
        eprintln!("xtask bench: no figure for {missing}");
        return ExitCode::FAILURE;
    }
    println!("\nfilter      instructions/update  state bytes  final error °");
    for name in BENCH_FILTERS {
        let (_, n, b, e) = row(name).expect("checked above");
        println!("{name:<11} {n:>19}  {b:>11}  {e:>13}");
    }
    let ratio =
        |a: &str, b: &str| row(a).expect("checked").1 as f64 / row(b).expect("checked").1 as f64;
    println!(
        "stride/vqf  9D {:.3}, 6D {:.3} (instructions per update)",
        ratio("stride-9d", "vqf-9d"),
        ratio("stride-6d", "vqf-6d")
    );
    let (ok, lines) = run_counted(&root, "bench_frame");
    let frame = match frame_cost(&lines) {
        Ok(f) if ok => f,
        Ok(_) => {
            eprintln!("xtask bench: bench_frame failed");
            return ExitCode::FAILURE;
        }
        Err(e) => {
            eprintln!("xtask bench: {e}");
            return ExitCode::FAILURE;
        }
    };
    println!(
        "\nhub loop, per 240 Hz frame (Cortex-M4F, QEMU -icount shift=0)   instructions   goal"
    );
    println!(
        "whole loop (17 nodes at 1 kHz, fusion, body, GRF, encode)   {:>14}  {:>6}",
        frame.per_frame, 66_000
    );
    println!(
        "  single frames: min {} / max {} over {} frames",
        frame.min, frame.max, frame.frames
    );
    let named: u64 = frame.parts.iter().map(|p| p.1).sum();
    for (name, n) in &frame.parts {
        let label = match *name {
            "sampler" => "sampler + drivers (17 FIFOs, magnetometers)",
            "fusion_ingest" => "fusion: per-sample strapdown (1 kHz)",
            "fusion_frame" => "fusion: filter updates + frame build",
            "body_grf" => "body kinematics + GRF",
            _ => "frame encode (quantise, CRC, COBS)",
        };
        println!("  {label:<48} {n:>10}");
    }
    println!(
        "  {:<48} {:>10}",
        "hub/app around them (rest)",
        frame.per_frame.saturating_sub(named)
    );
    println!(
        "  (fake sensor parts' own cost removed: {} instructions per tick, measured by replaying the loop's transactions)",
        frame.fake_per_tick
    );
    // The real board's image: flash and static RAM (goals: 128 KiB, 64 KiB).
    let (ok, _) = run(
        "STM32F405 board release build",
        cargo().current_dir(root.join("firmware")).args(BOARD_BUILD),
    );
    if !ok {
        return ExitCode::FAILURE;
    }
    let (flash, ram) = match image_size(&board_elf()) {
        Ok(s) => s,
        Err(e) => {
            eprintln!("xtask bench: {e}");
            return ExitCode::FAILURE;
        }
    };
    println!("\nfirmware (STM32F405, release)   bytes      KiB   goal KiB");
    println!(
        "flash                      {flash:>9} {:>8.1} {:>10}",
        flash as f64 / 1024.0,
        128
    );
    println!(
        "static RAM                 {ram:>9} {:>8.1} {:>10}",
        ram as f64 / 1024.0,
        64
    );
    // The firmware under QEMU against the simulated bus, unpaced: wall clock per simulated
    // second (below 1 is faster than real time; `stride simulate --firmware` paces it to 1).
    let ok = build_stride(&root);
    let qemu_figures = Command::new(root.join("target/release/stride"))
        .current_dir(&root)
        .args([
            "bench",
            "qemu",
            "--seconds",
            "10",
            "--repeat",
            "3",
            "--json",
        ])
        .arg("--firmware")
        .arg(firmware_elf())
        .output();
    let qemu_json = match qemu_figures {
        Ok(o) if ok && o.status.success() => String::from_utf8_lossy(&o.stdout).trim().to_string(),
        Ok(o) => {
            eprintln!(
                "xtask bench: stride bench qemu failed: {}",
                String::from_utf8_lossy(&o.stderr)
            );
            return ExitCode::FAILURE;
        }
        Err(e) => {
            eprintln!("xtask bench: cannot run stride bench qemu: {e}");
            return ExitCode::FAILURE;
        }
    };
    let field = |k: &str| -> f64 {
        qemu_json
            .split(&format!("\"{k}\":"))
            .nth(1)
            .and_then(|r| r.split([',', '}']).next())
            .and_then(|v| v.trim().parse().ok())
            .unwrap_or(f64::NAN)
    };
    let per_s = field("wall_s_per_simulated_s");
    println!(
        "\nfirmware under QEMU, unpaced (10 s walk, best of 3)   wall s per simulated s   goal"
    );
    println!(
        "17 nodes through the bus tunnel, 1 kHz ticks, 240 Hz frames   {per_s:>10.3}   ≤ 1 ({:.2}× real time; {:.2} round trips per tick)",
        1.0 / per_s,
        field("frames_from_firmware") / field("ticks")
    );
    if let Some(path) = json {
        let obj = |field: fn(&(String, u64, u64, String)) -> u64| {
            let items: Vec<String> = BENCH_FILTERS
                .iter()
                .map(|name| format!("\"{name}\": {}", field(row(name).expect("checked"))))
                .collect();
            format!("{{{}}}", items.join(", "))
        };
        let text = format!(
            "{{\"fusion\": {{\"instructions_per_update\": {}, \"state_bytes\": {}}}, \
             \"firmware\": {{\"flash_bytes\": {flash}, \"ram_bytes\": {ram}, \
             \"instructions_per_frame\": {}}}, \"qemu\": {qemu_json}}}\n",
            obj(|r| r.1),
            obj(|r| r.2),
            frame.per_frame
        );
        if let Err(e) = std::fs::write(&path, text) {
            eprintln!("xtask bench: cannot write {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
        println!("xtask bench: wrote {}", path.display());
    }
    ExitCode::SUCCESS
}
