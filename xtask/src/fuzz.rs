//! `cargo xtask fuzz [--minutes N] [--target T]`: libFuzzer (cargo-fuzz, on nightly Rust) on
//! each target of `host/fuzz-targets` — the stream decoder, the recording reader, BVH, `.trc`,
//! `.mot`/`.sto`, `.osim` (every XML input), trial files, C3D — started from seeds stride makes
//! and the shared data's files (written to `target/fuzz-corpus/`, never into the repository).
//! Prints each target's executions, their rate and any crash; a crash's input is left in
//! `fuzz/artifacts/<target>/`, to be kept in `host/fuzz-targets/regressions/<target>/` (the
//! stable replay in `cargo test` runs every input there).
//!
//! `cargo xtask test` runs [`smoke`]: 30 seconds per target, when nightly Rust and cargo-fuzz
//! are on the machine.

use crate::images::root;
use crate::process::{cargo, run, Tally};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode, Stdio};

/// The targets: one `fuzz/fuzz_targets/<name>.rs` each (host/fuzz-targets' test checks that they
/// are the ones it lists), in name order.
fn targets() -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(root().join("fuzz/fuzz_targets"))
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            let name = e.file_name().to_string_lossy().into_owned();
            name.strip_suffix(".rs").map(String::from)
        })
        .collect();
    names.sort();
    names
}

/// Each input may take this long (the 20 s for any run of stride) …
const INPUT_TIMEOUT_S: u32 = 20;
/// … and this much memory (MB).
const RSS_LIMIT_MB: u32 = 2048;
/// Inputs are mutated up to this size.
const MAX_LEN: u32 = 1 << 20;

/// What one target's run gave.
struct Outcome {
    executions: u64,
    seconds: u64,
    crashed: bool,
}

/// Whether nightly Rust and cargo-fuzz are on the machine; why not where they are not.
fn available() -> Result<(), String> {
    let ok = |c: &mut Command| {
        c.stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
    };
    if !ok(Command::new("rustup").args(["run", "nightly", "rustc", "--version"])) {
        return Err("no nightly toolchain (`rustup toolchain install nightly`)".into());
    }
    if !ok(Command::new("cargo").args(["+nightly", "fuzz", "--version"])) {
        return Err("cargo-fuzz is not installed (`cargo install cargo-fuzz`)".into());
    }
    Ok(())
}

/// Where `cargo xtask fuzz` keeps its corpus, grown run after run.
fn campaign_corpus() -> PathBuf {
    root().join("target/fuzz-corpus")
}

/// The smoke's corpus: the seeds alone, written afresh each time.
fn smoke_corpus() -> PathBuf {
    root().join("target/fuzz-smoke")
}

/// The smoke's libFuzzer seed. Fixed, so that from the same seeds (written afresh) a machine
/// as fast as this one runs the same inputs: a crash the smoke finds on CI is found here too,
/// and a smoke that passed here does not fail there by chance.
const SMOKE_SEED: u32 = 1;

/// Writes the seeds into `<corpus>/<target>/`.
fn prepare_corpus(corpus: &Path) -> bool {
    let (ok, _) = run(
        "fuzz seeds",
        cargo().current_dir(root()).args([
            "run",
            "--release",
            "-p",
            "stride-fuzz-targets",
            "--bin",
            "fuzz-seeds",
            "--",
            &corpus.display().to_string(),
        ]),
    );
    ok
}

/// Runs libFuzzer on `target` for `seconds`, from the corpus in `corpus/<target>` (which it
/// grows), with libFuzzer's random `seed` (0: a new one each run).
fn fuzz_one(corpus: &Path, target: &str, seconds: u64, seed: u32) -> Outcome {
    let corpus = corpus.join(target);
    let (ok, lines) = run(
        &format!("fuzz {target} for {seconds} s"),
        Command::new("cargo").current_dir(root()).args([
            "+nightly",
            "fuzz",
            "run",
            target,
            &corpus.display().to_string(),
            "--",
            &format!("-max_total_time={seconds}"),
            &format!("-seed={seed}"),
            &format!("-timeout={INPUT_TIMEOUT_S}"),
            &format!("-rss_limit_mb={RSS_LIMIT_MB}"),
            &format!("-max_len={MAX_LEN}"),
            "-print_final_stats=1",
        ]),
    );
    // libFuzzer's last words: "Done 1234567 runs in 31 second(s)".
    let done = lines.iter().rev().find_map(|l| {
        let w: Vec<&str> = l.split_whitespace().collect();
        match w.as_slice() {
            ["Done", runs, "runs", "in", secs, ..] => {
                Some((runs.parse().ok()?, secs.parse().ok()?))
            }
            _ => None,
        }
    });
    let (executions, secs) = done.unwrap_or((0, 0));
    if !ok || done.is_none() {
        // What libFuzzer said of the crash, again, where a log's tail will show it.
        for l in lines.iter().filter(|l| {
            l.starts_with("panic:") || l.starts_with("SUMMARY:") || l.contains("Test unit written")
        }) {
            println!("xtask: fuzz {target}: {l}");
        }
    }
    Outcome {
        executions,
        seconds: secs,
        crashed: !ok || done.is_none(),
    }
}

/// `cargo xtask fuzz [--minutes N] [--target T]`.
pub(crate) fn fuzz(args: &[String]) -> ExitCode {
    let all = targets();
    let mut minutes = 1.0f64;
    let mut only: Option<String> = None;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        match a.as_str() {
            "--minutes" => {
                match it.next().and_then(|v| v.parse::<f64>().ok()) {
                    Some(m) if m.is_finite() && m > 0.0 && m <= 7.0 * 24.0 * 60.0 => minutes = m,
                    _ => {
                        eprintln!("xtask fuzz: --minutes needs a number of minutes, above 0 and up to a week");
                        return ExitCode::from(2);
                    }
                }
            }
            "--target" => match it.next() {
                Some(t) if all.contains(t) => only = Some(t.clone()),
                _ => {
                    eprintln!("xtask fuzz: --target is one of {}", all.join(", "));
                    return ExitCode::from(2);
                }
            },
            other => {
                eprintln!("xtask fuzz: unknown argument {other:?} (--minutes N, --target T)");
                return ExitCode::from(2);
            }
        }
    }
    if let Err(e) = available() {
        eprintln!("xtask fuzz: {e}");
        return ExitCode::FAILURE;
    }
    if !prepare_corpus(&campaign_corpus()) {
        return ExitCode::FAILURE;
    }
    let seconds = (minutes * 60.0).round().max(1.0) as u64;
    let mut crashed = Vec::new();
    let mut table = Vec::new();
    for t in all.iter().filter(|t| only.as_ref().is_none_or(|o| o == *t)) {
        let o = fuzz_one(&campaign_corpus(), t, seconds, 0);
        if o.crashed {
            crashed.push(t.as_str());
        }
        table.push((t.as_str(), o));
    }
    println!("\ntarget            executions   seconds   per second   result");
    for (t, o) in &table {
        println!(
            "{t:<16} {:>11} {:>9} {:>12.0}   {}",
            o.executions,
            o.seconds,
            o.executions as f64 / o.seconds.max(1) as f64,
            if o.crashed {
                "CRASH (input in fuzz/artifacts/)"
            } else {
                "no crash"
            }
        );
    }
    if crashed.is_empty() {
        ExitCode::SUCCESS
    } else {
        println!("xtask fuzz: crashed: {}", crashed.join(", "));
        ExitCode::FAILURE
    }
}

/// `cargo xtask test`'s fuzz smoke: 30 s per target; skipped, with a notice, where nightly Rust
/// or cargo-fuzz is not on the machine (the stable replay of the same targets ran in the
/// workspace tests).
pub(crate) fn smoke(t: &mut Tally) {
    if let Err(e) = available() {
        println!("xtask: fuzz smoke skipped: {e}; the stable replay of every target ran in the workspace tests");
        return;
    }
    let corpus = smoke_corpus();
    // A corpus grown by an earlier run would make this run another one than CI's.
    if let Err(e) = std::fs::remove_dir_all(&corpus) {
        if e.kind() != std::io::ErrorKind::NotFound {
            println!("xtask: cannot clear {}: {e}", corpus.display());
            t.check("fuzz smoke corpus cleared", false);
            return;
        }
    }
    if !prepare_corpus(&corpus) {
        t.check("fuzz seeds written", false);
        return;
    }
    for target in targets() {
        let o = fuzz_one(&corpus, &target, 30, SMOKE_SEED);
        println!(
            "xtask: fuzz {target}: {} executions in {} s",
            o.executions, o.seconds
        );
        t.check(&format!("fuzz smoke, 30 s: {target}, no crash"), !o.crashed);
    }
}
