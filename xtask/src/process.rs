//! Running the steps: a command with its output echoed and kept, and the tally of checks that
//! ends in `N passed, N failed`.

use std::io::{BufRead, BufReader};
use std::process::{Command, Stdio};
use std::time::Instant;

/// Tally of checks: test counts from cargo's summaries, one each for builds and lints.
#[derive(Default)]
pub(crate) struct Tally {
    pub(crate) passed: u64,
    pub(crate) failed: u64,
    pub(crate) failures: Vec<String>,
}

impl Tally {
    pub(crate) fn check(&mut self, name: &str, ok: bool) {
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
pub(crate) fn run(name: &str, cmd: &mut Command) -> (bool, Vec<String>) {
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
pub(crate) fn count_tests(t: &mut Tally, name: &str, ok: bool, lines: &[String]) {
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

pub(crate) fn cargo() -> Command {
    Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()))
}
