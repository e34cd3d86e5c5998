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
//! - `cargo xtask fuzz [--minutes N] [--target T]`: libFuzzer (cargo-fuzz, nightly) on every
//!   reader of a file or stream, N minutes per target (1 by default); executions, rate, crashes.
//! - `cargo xtask soak [--hours H] [--qemu-hours Q]`: `stride record` from the simulated hub
//!   for H simulated hours unpaced (6), then from the firmware under QEMU (1): the recorder's
//!   memory over the run and what the recording holds (not in CI).
//! - `cargo xtask profile [--top N] [bin]`: retired instructions per function of a firmware
//!   binary under QEMU (`bench_frame` by default), exact, from QEMU's block log.

mod bench;
mod demo;
mod fuzz;
mod images;
mod process;
mod profile;
mod setup;
mod soak;
mod test;

use std::process::ExitCode;

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match args.first().map(String::as_str) {
        Some("test") => test::test(),
        Some("demo") => demo::demo(&args[1..]),
        Some("bench") => bench::bench(&args[1..]),
        Some("profile") => profile::profile(&args[1..]),
        Some("fuzz") => fuzz::fuzz(&args[1..]),
        Some("soak") => soak::soak(&args[1..]),
        _ => {
            eprintln!(
                "usage: cargo xtask test | cargo xtask demo [--qemu | --in-process] [--seconds S] [--live-check] | \
                 cargo xtask bench [--json <file>] | cargo xtask profile [--top N] [bin] | \
                 cargo xtask fuzz [--minutes N] [--target T] | cargo xtask soak [--hours H] [--qemu-hours Q]"
            );
            ExitCode::from(2)
        }
    }
}
