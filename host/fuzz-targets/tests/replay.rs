//! Every fuzz target over its seeds and deterministic mutations of them, and over every input a
//! fuzzer once crashed it with (`regressions/<target>/`): no panic. Runs on stable Rust inside
//! `cargo test`; libFuzzer's own runs are `cargo xtask fuzz` (a 30-second smoke per target in
//! `cargo xtask test`).

use std::path::PathBuf;
use stride_fuzz_targets::{replay, TARGETS};

/// Mutations per seed: about half a minute for all targets in the test profile.
const PER_SEED: usize = 1000;

fn regressions(name: &str) -> Vec<(String, Vec<u8>)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("regressions")
        .join(name);
    let mut out: Vec<(String, Vec<u8>)> = std::fs::read_dir(&dir)
        .into_iter()
        .flatten()
        .flatten()
        .filter_map(|e| {
            Some((
                e.path().display().to_string(),
                std::fs::read(e.path()).ok()?,
            ))
        })
        .collect();
    out.sort();
    out
}

#[test]
fn every_target_survives_its_seeds_their_mutations_and_past_crashes() {
    // The shared data's seeds must be there in CI (the notice otherwise).
    let shared = stride_lab::testdata::shared_data("");
    for t in &TARGETS {
        let seeds = replay::seeds(t);
        assert!(
            !seeds.is_empty() || shared.is_none(),
            "{}: no seeds",
            t.name
        );
        let runs = replay::replay(t, &seeds, PER_SEED);
        let past = regressions(t.name);
        let again = replay::replay(t, &past, 0);
        eprintln!(
            "{}: {} seeds, {runs} runs; {} past crashes replayed",
            t.name,
            seeds.len(),
            again
        );
    }
}

#[test]
fn a_mutation_is_deterministic_and_changes_its_seed() {
    let seed = b"PathFileType\t4\t(X/Y/Z)\tx.trc\n".to_vec();
    let (mut a, mut b) = (replay::Rng::new(7), replay::Rng::new(7));
    let ma: Vec<Vec<u8>> = (0..50).map(|_| replay::mutate(&seed, &mut a)).collect();
    let mb: Vec<Vec<u8>> = (0..50).map(|_| replay::mutate(&seed, &mut b)).collect();
    assert_eq!(ma, mb);
    assert!(ma.iter().filter(|m| **m != seed).count() > 40);
}

#[test]
fn every_target_has_its_cargo_fuzz_binary_and_no_binary_lacks_a_target() {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../fuzz/fuzz_targets");
    let mut files: Vec<String> = std::fs::read_dir(&dir)
        .expect("fuzz/fuzz_targets")
        .flatten()
        .filter_map(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.strip_suffix(".rs").map(String::from)
        })
        .collect();
    files.sort();
    let mut names: Vec<String> = TARGETS.iter().map(|t| t.name.to_string()).collect();
    names.sort();
    assert_eq!(files, names);
    let manifest = std::fs::read_to_string(dir.join("../Cargo.toml")).expect("fuzz/Cargo.toml");
    for n in &names {
        assert!(
            manifest.contains(&format!("name = \"{n}\"")),
            "{n} not in fuzz/Cargo.toml"
        );
    }
}
