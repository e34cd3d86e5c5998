//! Seeds for every target, and a replay of each target over its seeds and deterministic
//! mutations of them — what `cargo test` runs on stable Rust (libFuzzer needs nightly; `cargo
//! xtask fuzz` runs that), and where every crash a fuzzer found is kept as a regression input.
//!
//! Seeds: inputs stride makes itself (a simulated hub's stream and its recording, a small BVH,
//! the repository's trial files) and the shared data folder's files of the target's kinds (read
//! in place, never copied into the repository).

use super::Target;
use std::path::{Path, PathBuf};

/// A seed file is used up to this size (libFuzzer mutates small inputs best).
pub const SEED_MAX_BYTES: usize = 2 << 20;

/// Seeds from the shared data folder per target, smallest first.
pub const SHARED_SEEDS_PER_TARGET: usize = 6;

/// The repository's root.
fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `target`'s seeds, named: the ones stride makes, the repository's, and the shared data's
/// files with the target's extensions (none where the folder is missing).
pub fn seeds(target: &Target) -> Vec<(String, Vec<u8>)> {
    let mut out = made(target.name);
    let mut files = Vec::new();
    for dir in [repo().join("trials"), repo().join("../shared/data")] {
        collect(&dir, target.seeds, &mut files, 0);
    }
    files.sort_by_key(|(len, p)| (*len, p.clone()));
    let mut shared = 0;
    for (len, p) in files {
        let in_repo = p.starts_with(repo().join("trials"));
        if len as usize > SEED_MAX_BYTES || (!in_repo && shared >= SHARED_SEEDS_PER_TARGET) {
            continue;
        }
        if let Ok(bytes) = std::fs::read(&p) {
            shared += usize::from(!in_repo);
            out.push((p.display().to_string(), bytes));
        }
    }
    out
}

/// Files under `dir` (to a depth of 6) whose extension is one of `exts`, with their sizes.
fn collect(dir: &Path, exts: &[&str], out: &mut Vec<(u64, PathBuf)>, depth: usize) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        let Ok(meta) = e.metadata() else { continue };
        if meta.is_dir() && depth < 6 {
            collect(&p, exts, out, depth + 1);
        } else if meta.is_file()
            && p.extension()
                .and_then(|x| x.to_str())
                .is_some_and(|x| exts.iter().any(|e| x.eq_ignore_ascii_case(e)))
        {
            out.push((meta.len(), p));
        }
    }
}

/// The seeds stride makes itself for `name`.
fn made(name: &str) -> Vec<(String, Vec<u8>)> {
    match name {
        "stream_decoder" => vec![
            ("simulated stream, 40 messages".into(), short(&sim_stream())),
            ("simulated stream".into(), sim_stream()),
        ],
        "recording" => [short(&sim_stream()), sim_stream()]
            .iter()
            .filter_map(|s| recording_of(s))
            .enumerate()
            .map(|(k, b)| (format!("simulated recording {k}"), b))
            .collect(),
        "bvh" => vec![("two joints".into(), TWO_JOINTS.as_bytes().to_vec())],
        "mvnx" => vec![("two sensors, three frames".into(), MVNX.as_bytes().to_vec())],
        _ => Vec::new(),
    }
}

/// The first 40 messages of a stream (small inputs fuzz fastest).
fn short(stream: &[u8]) -> Vec<u8> {
    let end = stream
        .iter()
        .enumerate()
        .filter(|(_, &b)| b == 0)
        .nth(39)
        .map_or(stream.len(), |(i, _)| i + 1);
    stream[..end].to_vec()
}

/// A stream as a recording file's bytes.
fn recording_of(stream: &[u8]) -> Option<Vec<u8>> {
    let path = std::env::temp_dir().join(format!(
        "stride-fuzz-seed-{}-{}.rec",
        std::process::id(),
        stream.len()
    ));
    let _ = std::fs::remove_file(&path);
    let made = stride_host::recording::write_stream(&path, stream, 4167, "seed")
        .ok()
        .and_then(|_| std::fs::read(&path).ok());
    let _ = std::fs::remove_file(&path);
    made
}

/// A second of the simulated walker through the hub.
fn sim_stream() -> Vec<u8> {
    stride_sim::Scenario::walk(1.0, 1).run_in_process()
}

const TWO_JOINTS: &str = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation\n  JOINT RightHip\n  {\n    OFFSET -10 0 0\n    CHANNELS 3 Zrotation Xrotation Yrotation\n    End Site\n    {\n      OFFSET 0 -40 0\n    }\n  }\n}\nMOTION\nFrames: 2\nFrame Time: 0.0166667\n0 90 0 0 0 0 10 20 30\n1 90 0 5 0 0 15 25 35\n";

const MVNX: &str = "<?xml version=\"1.0\"?>\n<mvnx version=\"4\"><subject frameRate=\"100\"><segments><segment label=\"Pelvis\"/></segments><sensors><sensor label=\"Pelvis\"/><sensor label=\"T8\"/></sensors><frames><frame type=\"tpose\"><orientation>1 0 0 0</orientation></frame><frame time=\"0\" index=\"0\" type=\"normal\"><orientation>1 0 0 0</orientation><sensorFreeAcceleration>0 0 0 1 0 0</sensorFreeAcceleration><sensorMagneticField>0.3 0 -0.4 0 0.3 -0.4</sensorMagneticField><sensorOrientation>1 0 0 0 0.7071 0 0 0.7071</sensorOrientation></frame><frame time=\"10\" index=\"1\" type=\"normal\"><orientation>1 0 0 0</orientation><sensorFreeAcceleration>0 0 0 1 0 0</sensorFreeAcceleration><sensorMagneticField>0.3 0 -0.4 0 0.3 -0.4</sensorMagneticField><sensorOrientation>1 0 0 0 0.7071 0 0 0.7071</sensorOrientation></frame></frames></subject></mvnx>\n";

/// A small, fast, deterministic generator (xorshift64*).
pub struct Rng(u64);

impl Rng {
    /// A generator started from `seed` (0 is taken as 1).
    pub fn new(seed: u64) -> Rng {
        Rng(seed.max(1))
    }
    /// The next number.
    pub fn next_u64(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next_u64() % n.max(1) as u64) as usize
    }
}

/// Values that break readers: extremes, specials, huge counts, deep nesting.
const TOKENS: [&[u8]; 16] = [
    b"0",
    b"-1",
    b"nan",
    b"inf",
    b"1e308",
    b"1e-300",
    b"18446744073709551615",
    b"4294967296",
    b"\x00",
    b"\xff\xff\xff\xff",
    b"<a><a><a><a>",
    b"[[[[[[[[",
    b"\n\n\n",
    b"\t\t\t",
    b"\"",
    b"{",
];

/// One mutation of `seed`: a few of bit flips, byte changes, inserted tokens or random bytes,
/// deleted or duplicated stretches, and a cut.
pub fn mutate(seed: &[u8], rng: &mut Rng) -> Vec<u8> {
    let mut v = seed.to_vec();
    for _ in 0..1 + rng.below(4) {
        let at = rng.below(v.len() + 1);
        match rng.below(7) {
            0 if !v.is_empty() => {
                let i = at.min(v.len() - 1);
                v[i] ^= 1 << rng.below(8);
            }
            1 if !v.is_empty() => {
                let i = at.min(v.len() - 1);
                v[i] = [0, 0xff, 0x7f, 0x80, b'<', b'\n'][rng.below(6)];
            }
            2 => {
                let t = TOKENS[rng.below(TOKENS.len())];
                v.splice(at..at, t.iter().copied());
            }
            3 => {
                let n = 1 + rng.below(16);
                let bytes: Vec<u8> = (0..n).map(|_| rng.next_u64() as u8).collect();
                v.splice(at..at, bytes);
            }
            4 if !v.is_empty() => {
                let end = (at + 1 + rng.below(64)).min(v.len());
                v.drain(at.min(end)..end);
            }
            5 if !v.is_empty() => {
                let end = (at + 1 + rng.below(64)).min(v.len());
                let piece = v[at.min(end)..end].to_vec();
                v.splice(end..end, piece);
            }
            _ => v.truncate(at),
        }
    }
    v
}

/// Runs `target` on each seed and `per_seed` mutations of each. A panic is reported with the
/// input that caused it, written to the temporary folder for `cargo xtask fuzz --replay`.
/// Returns the number of runs.
pub fn replay(target: &Target, seeds: &[(String, Vec<u8>)], per_seed: usize) -> usize {
    let mut rng = Rng::new(0x5eed ^ target.name.len() as u64);
    let mut runs = 0;
    for (name, seed) in seeds {
        for k in 0..=per_seed {
            let input = if k == 0 {
                seed.clone()
            } else {
                mutate(seed, &mut rng)
            };
            let result = std::panic::catch_unwind(|| (target.run)(&input));
            runs += 1;
            if result.is_err() {
                let path = std::env::temp_dir().join(format!(
                    "stride-fuzz-{}-crash-{}-{k}",
                    target.name,
                    std::process::id()
                ));
                let _ = std::fs::write(&path, &input);
                panic!(
                    "{}: mutation {k} of seed {name} panics; the input is in {}",
                    target.name,
                    path.display()
                );
            }
        }
    }
    runs
}
