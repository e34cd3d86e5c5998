//! `fuzz-seeds <dir>`: writes every fuzz target's seeds into `<dir>/<target>/` (the corpus
//! `cargo xtask fuzz` starts libFuzzer from), and each target's past crashes
//! (`regressions/<target>/`) beside them.

use std::path::PathBuf;
use stride_fuzz_targets::{replay, TARGETS};

fn main() -> std::process::ExitCode {
    let Some(dir) = std::env::args().nth(1).map(PathBuf::from) else {
        eprintln!("usage: fuzz-seeds <dir>");
        return std::process::ExitCode::from(2);
    };
    let regressions = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("regressions");
    for t in &TARGETS {
        let out = dir.join(t.name);
        if let Err(e) = std::fs::create_dir_all(&out) {
            eprintln!("fuzz-seeds: {}: {e}", out.display());
            return std::process::ExitCode::from(1);
        }
        let mut seeds = replay::seeds(t);
        for e in std::fs::read_dir(regressions.join(t.name))
            .into_iter()
            .flatten()
            .flatten()
        {
            if let Ok(b) = std::fs::read(e.path()) {
                seeds.push((e.path().display().to_string(), b));
            }
        }
        for (k, (_, bytes)) in seeds.iter().enumerate() {
            if let Err(e) = std::fs::write(out.join(format!("seed-{k:03}")), bytes) {
                eprintln!("fuzz-seeds: {}: {e}", out.display());
                return std::process::ExitCode::from(1);
            }
        }
        println!("fuzz-seeds: {}: {} seeds", t.name, seeds.len());
    }
    std::process::ExitCode::SUCCESS
}
