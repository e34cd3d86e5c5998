//! `cargo xtask test`: every check CI runs, ending with one line `N passed, N failed`.

use crate::images::{board_elf, firmware_elf, image_size, root, BOARD_BUILD, THUMB};
use crate::process::{cargo, count_tests, run, Tally};
use crate::setup::{ensure_chromium, ensure_qemu, ensure_toolchain};
use std::process::ExitCode;
use std::time::Instant;

/// Crates and what they must not depend on without their default features.
const BOUNDARIES: [(&str, &[&str]); 3] = [
    (
        "stride-host",
        &["stride-sim", "stride-eval", "vqf-rs", "matfile"],
    ),
    (
        "stride-msk",
        &["stride-sim", "stride-host", "vqf-rs", "matfile"],
    ),
    ("stride-lab", &["stride-sim", "stride-msk", "matfile"]),
];

pub(crate) fn test() -> ExitCode {
    let start = Instant::now();
    let root = root();
    let mut t = Tally::default();

    // What the checks need, added before anything builds.
    match ensure_toolchain() {
        Ok(()) => t.check(
            "toolchain: the thumbv7em target, llvm-tools, clippy, rustfmt",
            true,
        ),
        Err(e) => {
            println!("xtask: {e}");
            t.check(
                "toolchain: the thumbv7em target, llvm-tools, clippy, rustfmt",
                false,
            );
        }
    }
    if let Err(e) = ensure_chromium() {
        println!("xtask: {e}; the report's rendering test skips without it (fails with CI=true)");
    }

    let (ok, lines) = run(
        "host workspace tests",
        cargo()
            .current_dir(&root)
            .args(["test", "--workspace", "--no-fail-fast"]),
    );
    count_tests(&mut t, "host workspace tests", ok, &lines);
    // `missing_docs` is warned, not denied (workspace lints): say how many are left.
    let undocumented = lines
        .iter()
        .filter(|l| l.starts_with("warning: missing documentation for"))
        .count();
    println!("xtask: missing docs: {undocumented} public items undocumented in the library crates");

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

    // The crate map's boundaries (ARCHITECTURE.md): the product's library takes neither the
    // simulator nor the evaluation's dependencies unless asked to.
    for (krate, banned) in BOUNDARIES {
        let (ok, lines) = run(
            &format!("dependencies of {krate} without default features"),
            cargo().current_dir(&root).args([
                "tree",
                "-p",
                krate,
                "--no-default-features",
                "--prefix",
                "none",
            ]),
        );
        let found: Vec<&str> = banned
            .iter()
            .copied()
            .filter(|b| {
                lines
                    .iter()
                    .any(|l| l.split_whitespace().next() == Some(*b))
            })
            .collect();
        if !found.is_empty() {
            println!("xtask: {krate} depends on {found:?}");
        }
        t.check(
            &format!("{krate} without default features uses none of {banned:?}"),
            ok && found.is_empty(),
        );
    }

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

    crate::fuzz::smoke(&mut t);

    let (ok, _) = run(
        "rustfmt (workspace)",
        cargo().current_dir(&root).args(["fmt", "--all", "--check"]),
    );
    t.check("rustfmt, workspace, no diff", ok);
    let (ok, _) = run(
        "rustfmt (firmware)",
        cargo().current_dir(&fw).args(["fmt", "--check"]),
    );
    t.check("rustfmt, firmware, no diff", ok);

    let (ok, _) = run(
        "clippy (workspace)",
        cargo().current_dir(&root).args([
            "clippy",
            "--workspace",
            "--all-targets",
            "--",
            "-D",
            "warnings",
            // Warned by the workspace lints and counted above, not denied.
            "-A",
            "missing_docs",
        ]),
    );
    t.check("clippy, workspace, warnings denied", ok);
    let (ok, _) = run(
        "clippy (firmware)",
        cargo().current_dir(&fw).args([
            "clippy",
            "--release",
            "--",
            "-D",
            "warnings",
            "-A",
            "missing_docs",
        ]),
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
            "-A",
            "missing_docs",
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
