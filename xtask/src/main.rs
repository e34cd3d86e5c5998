//! stride's build tasks.
//!
//! - `cargo xtask test`: every check CI runs, ending with one line `N passed, N failed`.
//! - `cargo xtask demo [--qemu | --in-process] [--seconds S]`: simulated walking → the hub
//!   (the firmware under QEMU when available, else in process) → `stride record` → `stride
//!   analyze` → `stride report`, ending with the report's path. `--live-check`: `stride live`
//!   against the simulated hub instead, printing the frame rate it kept up with and the losses.
//! - `cargo xtask bench [--json <file>]`: the orientation filters' cost on the Cortex-M4F
//!   (instructions per update under QEMU `-icount shift=0`, state bytes), the whole hub loop's
//!   instructions per 240 Hz output frame (17 nodes read through the real drivers from
//!   in-firmware fake parts, fusion, body, GRF, encode; `firmware/src/bin/bench_frame.rs`), the
//!   flash and static RAM of the STM32F405 board's release image (llvm-size), and the wall
//!   clock per simulated second of the firmware under QEMU against the simulated bus
//!   (`stride bench qemu`).
//! - `cargo xtask profile [--top N] [bin]`: retired instructions per function of a firmware
//!   binary under QEMU (`bench_frame` by default), exact, from QEMU's block log.

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};
use std::time::Instant;

mod profile;

const THUMB: &str = "thumbv7em-none-eabihf";

fn root() -> PathBuf {
    // xtask lives in <root>/xtask.
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

fn firmware_elf() -> PathBuf {
    root()
        .join("firmware/target")
        .join(THUMB)
        .join("release/qemu")
}

/// The real board's binary (the release build with its feature).
fn board_elf() -> PathBuf {
    root()
        .join("firmware/target")
        .join(THUMB)
        .join("release/stm32f405")
}

/// Cargo arguments that build the real board's firmware (from `firmware/`).
const BOARD_BUILD: [&str; 6] = [
    "build",
    "--release",
    "--features",
    "board-stm32f405",
    "--bin",
    "stm32f405",
];

/// `llvm-size` from the toolchain's llvm-tools component.
fn llvm_size() -> Result<PathBuf, String> {
    llvm_tool("llvm-size")
}

/// A tool of the toolchain's llvm-tools component (`llvm-size`, `llvm-objdump`).
fn llvm_tool(name: &str) -> Result<PathBuf, String> {
    let out = |args: &[&str]| {
        Command::new("rustc")
            .current_dir(root())
            .args(args)
            .output()
            .map_err(|e| format!("cannot run rustc: {e}"))
            .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
    };
    let sysroot = out(&["--print", "sysroot"])?;
    let version = out(&["-vV"])?;
    let Some(host) = version.lines().find_map(|l| l.strip_prefix("host: ")) else {
        return Err("rustc -vV names no host".into());
    };
    let path = Path::new(sysroot.trim())
        .join("lib/rustlib")
        .join(host.trim())
        .join("bin")
        .join(name);
    if path.exists() {
        Ok(path)
    } else {
        Err(format!(
            "{} not found; add the component with `rustup component add llvm-tools`",
            path.display()
        ))
    }
}

/// Flash and static RAM of a Cortex-M image, bytes, from `llvm-size -A`: flash holds every
/// allocated section below 0x2000_0000 plus the initial values of `.data`; RAM every section
/// from 0x2000_0000 on (`.data`, `.bss`, `.uninit`).
fn image_size(elf: &Path) -> Result<(u64, u64), String> {
    let tool = llvm_size()?;
    let out = Command::new(&tool)
        .arg("-A")
        .arg(elf)
        .output()
        .map_err(|e| format!("cannot run {}: {e}", tool.display()))?;
    if !out.status.success() {
        return Err(format!(
            "llvm-size failed on {}: {}",
            elf.display(),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let (mut flash, mut ram) = (0u64, 0u64);
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        let [name, size, addr] = f.as_slice() else {
            continue;
        };
        let (Ok(size), Ok(addr)) = (size.parse::<u64>(), addr.parse::<u64>()) else {
            continue;
        };
        if !name.starts_with('.') || addr == 0 || size == 0 {
            continue;
        }
        if addr >= 0x2000_0000 {
            ram += size;
            if *name == ".data" {
                flash += size;
            }
        } else {
            flash += size;
        }
    }
    Ok((flash, ram))
}

/// Tally of checks: test counts from cargo's summaries, one each for builds and lints.
#[derive(Default)]
struct Tally {
    passed: u64,
    failed: u64,
    failures: Vec<String>,
}

impl Tally {
    fn check(&mut self, name: &str, ok: bool) {
        if ok {
            self.passed += 1;
            println!("xtask: ok      {name}");
        } else {
            self.failed += 1;
            self.failures.push(name.to_string());
            println!("xtask: FAILED  {name}");
        }
    }
}

/// Runs a command, echoing its output; returns (success, captured stdout+stderr lines).
/// Builds the `stride` binary (release) in `root`'s target folder.
fn build_stride(root: &Path) -> bool {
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

fn run(name: &str, cmd: &mut Command) -> (bool, Vec<String>) {
    println!("\nxtask: == {name}: {:?}", cmd);
    let start = Instant::now();
    cmd.stdout(Stdio::piped()).stderr(Stdio::piped());
    let mut child = match cmd.spawn() {
        Ok(c) => c,
        Err(e) => {
            println!("xtask: cannot start {name}: {e}");
            return (false, Vec::new());
        }
    };
    let stderr = child.stderr.take();
    let err_thread = std::thread::spawn(move || {
        let mut lines = Vec::new();
        if let Some(e) = stderr {
            for line in BufReader::new(e).lines().map_while(Result::ok) {
                eprintln!("{line}");
                lines.push(line);
            }
        }
        lines
    });
    let mut lines = Vec::new();
    if let Some(o) = child.stdout.take() {
        for line in BufReader::new(o).lines().map_while(Result::ok) {
            println!("{line}");
            lines.push(line);
        }
    }
    lines.extend(err_thread.join().unwrap_or_default());
    let ok = child.wait().map(|s| s.success()).unwrap_or(false);
    println!("xtask: {name} took {:.1} s", start.elapsed().as_secs_f64());
    (ok, lines)
}

/// Adds cargo test's `test result:` counts. A run that failed with no failing test counted (a
/// build error, a crash) counts as one failure, and so does a run that ran no test binary.
fn count_tests(t: &mut Tally, name: &str, ok: bool, lines: &[String]) {
    let (mut passed, mut failed, mut summaries) = (0, 0, 0);
    for l in lines {
        let Some(rest) = l.trim().strip_prefix("test result: ") else {
            continue;
        };
        summaries += 1;
        for part in rest.split(';') {
            let words: Vec<&str> = part.split_whitespace().collect();
            // "ok. 20 passed" / "FAILED. 1 passed" / "2 failed"
            if let [.., n, kind] = words.as_slice() {
                let n: u64 = n.parse().unwrap_or(0);
                match *kind {
                    "passed" => passed += n,
                    "failed" => failed += n,
                    _ => {}
                }
            }
        }
    }
    for l in lines {
        if let Some(test) = l
            .strip_prefix("test ")
            .and_then(|r| r.strip_suffix(" ... FAILED"))
        {
            t.failures.push(format!("{name}: {test}"));
        }
    }
    if summaries == 0 || (!ok && failed == 0) {
        failed += 1;
        t.failures.push(format!("{name}: did not build or run"));
    }
    t.passed += passed;
    t.failed += failed;
    println!("xtask: {name}: {passed} passed, {failed} failed");
}

fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| o.stdout.starts_with(b"0"))
        .unwrap_or(false)
}

fn have_qemu() -> bool {
    Command::new("qemu-system-arm")
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
}

/// Makes sure qemu-system-arm is there: installs it with apt-get when running as root.
fn ensure_qemu() -> Result<(), String> {
    if have_qemu() {
        return Ok(());
    }
    if !is_root() {
        return Err("qemu-system-arm is not installed; install it with `sudo apt-get install qemu-system-arm` and run again".into());
    }
    println!("xtask: qemu-system-arm missing; installing it with apt-get");
    let update = Command::new("apt-get").args(["update", "-qq"]).status();
    let install = Command::new("apt-get")
        .args([
            "install",
            "-y",
            "-qq",
            "--no-install-recommends",
            "qemu-system-arm",
        ])
        .env("DEBIAN_FRONTEND", "noninteractive")
        .status();
    match (update, install) {
        (Ok(_), Ok(s)) if s.success() && have_qemu() => Ok(()),
        _ => Err("apt-get could not install qemu-system-arm".into()),
    }
}

fn test() -> ExitCode {
    let start = Instant::now();
    let root = root();
    let mut t = Tally::default();

    let (ok, lines) = run(
        "host workspace tests",
        cargo()
            .current_dir(&root)
            .args(["test", "--workspace", "--no-fail-fast"]),
    );
    count_tests(&mut t, "host workspace tests", ok, &lines);

    let (ok, _) = run(
        "stride-core for thumbv7em-none-eabihf without allocator or std",
        cargo().current_dir(root.join("xtask/core-check")).args([
            "build",
            "--release",
            "--target",
            THUMB,
        ]),
    );
    t.check(
        "stride-core builds for thumbv7em-none-eabihf with no allocator",
        ok,
    );

    let fw = root.join("firmware");
    let (fw_ok, _) = run(
        "firmware release build",
        cargo().current_dir(&fw).args(["build", "--release"]),
    );
    t.check("firmware release build", fw_ok);

    let (ok, _) = run(
        "STM32F405 board release build",
        cargo().current_dir(&fw).args(BOARD_BUILD),
    );
    t.check("STM32F405 board release build", ok);
    if ok {
        match image_size(&board_elf()) {
            Ok((flash, ram)) => println!(
                "xtask: STM32F405 image: flash {flash} bytes ({:.1} KiB), static RAM {ram} bytes ({:.1} KiB)",
                flash as f64 / 1024.0,
                ram as f64 / 1024.0
            ),
            Err(e) => println!("xtask: {e}"),
        }
    }

    let (ok, lines) = run(
        "firmware app logic on the host",
        cargo()
            .current_dir(&fw)
            .args(["test", "--lib", "--target", "x86_64-unknown-linux-gnu"]),
    );
    count_tests(&mut t, "firmware app logic on the host", ok, &lines);

    match ensure_qemu() {
        Err(e) => {
            println!("xtask: {e}");
            t.check("QEMU available for the firmware tests", false);
        }
        Ok(()) if fw_ok => {
            let (ok, lines) = run(
                "firmware under QEMU",
                cargo()
                    .current_dir(&root)
                    .env("STRIDE_FIRMWARE_ELF", firmware_elf())
                    .args([
                        "test",
                        "--release",
                        "-p",
                        "stride-tests",
                        "--test",
                        "qemu",
                        "--",
                        "--ignored",
                        "--test-threads",
                        "1",
                    ]),
            );
            count_tests(&mut t, "firmware under QEMU", ok, &lines);
        }
        Ok(()) => t.check("firmware under QEMU (firmware did not build)", false),
    }

    let (ok, _) = run(
        "clippy (workspace)",
        cargo().current_dir(&root).args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
        ]),
    );
    t.check("clippy, workspace, warnings denied", ok);
    let (ok, _) = run(
        "clippy (firmware)",
        cargo()
            .current_dir(&fw)
            .args(["clippy", "--release", "--", "-D", "warnings"]),
    );
    t.check("clippy, firmware, warnings denied", ok);
    let (ok, _) = run(
        "clippy (STM32F405 board)",
        cargo().current_dir(&fw).args([
            "clippy",
            "--release",
            "--features",
            "board-stm32f405",
            "--bin",
            "stm32f405",
            "--",
            "-D",
            "warnings",
        ]),
    );
    t.check("clippy, STM32F405 board, warnings denied", ok);

    println!(
        "\nxtask: finished in {:.0} s",
        start.elapsed().as_secs_f64()
    );
    for f in &t.failures {
        println!("xtask: failed: {f}");
    }
    println!("{} passed, {} failed", t.passed, t.failed);
    if t.failed == 0 {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

fn demo(args: &[String]) -> ExitCode {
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
        None => have_qemu(),
    };
    let firmware = if qemu {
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
fn serve(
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
fn live_check_run(stride: &Path, firmware: Option<&Path>, seconds: &str) -> ExitCode {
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

/// Runs the firmware binary `bin` under QEMU mps2-an386 with `-icount shift=0` (one retired
/// instruction per nanosecond of virtual time): its output lines.
fn run_counted(root: &Path, bin: &str) -> (bool, Vec<String>) {
    run(&format!("{bin} under QEMU"), &mut counted_qemu(root, bin))
}

/// QEMU running firmware binary `bin` (release) with one instruction per nanosecond of virtual
/// time and semihosting for its output and exit code.
fn counted_qemu(root: &Path, bin: &str) -> Command {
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
struct FrameCost {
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
fn frame_cost(lines: &[String]) -> Result<FrameCost, String> {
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
const BENCH_FILTERS: [&str; 4] = ["stride-9d", "stride-6d", "vqf-9d", "vqf-6d"];

/// `key=value` fields of a `bench ...` line.
fn bench_fields(line: &str) -> Vec<(&str, &str)> {
    line.split_whitespace()
        .skip(1)
        .filter_map(|f| f.split_once('='))
        .collect()
}

/// Builds `firmware/src/bin/bench.rs`, runs it under QEMU with `-icount shift=0` (one
/// instruction per nanosecond of virtual time), prints the table and optionally writes the JSON.
fn bench(args: &[String]) -> ExitCode {
    let json = match args {
        [] => None,
        [flag, file] if flag == "--json" => Some(PathBuf::from(file)),
        _ => {
            eprintln!("xtask bench: use [--json <file>]");
            return ExitCode::from(2);
        }
    };
    if let Err(e) = ensure_qemu() {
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

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("test") => test(),
        Some("demo") => demo(&args[1..]),
        Some("bench") => bench(&args[1..]),
        Some("profile") => profile::profile(&args[1..]),
        _ => {
            eprintln!(
                "usage: cargo xtask test | cargo xtask demo [--qemu | --in-process] [--seconds S] [--live-check] | \
                 cargo xtask bench [--json <file>] | cargo xtask profile [--top N] [bin]"
            );
            ExitCode::from(2)
        }
    }
}
