//! Hostile values for the numeric options: on every subcommand that has them, a value that is
//! not a finite number in the option's range is bad usage (exit 2) naming the option and its
//! unit, refused before any work — no panic, no file written.

mod common;

use common::{scratch, stride};
use std::path::PathBuf;

/// Values that no positive quantity takes.
const NOT_POSITIVE: &[&str] = &["nan", "NaN", "inf", "-inf", "-1", "0", "1e300", "", "x"];
/// Values that no quantity at least 0 takes.
const NOT_NON_NEGATIVE: &[&str] = &["nan", "inf", "-inf", "-1", "-1e-9", "1e300", "", "x"];
/// Values that no fraction below 1 takes.
const NOT_BELOW_ONE: &[&str] = &["nan", "inf", "-1", "1", "1e300", ""];
/// Values that no count from 1 takes.
const NOT_A_COUNT: &[&str] = &["nan", "inf", "-1", "0", "1.5", "1e300", "", "x"];
/// Values that no whole number takes.
const NOT_WHOLE: &[&str] = &["nan", "-1", "1.5", "1e300", "", "x"];
/// NAME=W texts with no weight in them.
const NOT_A_WEIGHT_PAIR: &[&str] = &["A=nan", "A=inf", "A=-1", "A=1e300", "A=", "A", "=1", ""];
/// COORD=VALUE texts with no coordinate value in them.
const NOT_A_COORDINATE_PAIR: &[&str] = &[
    "knee_angle_r=nan",
    "knee_angle_r=inf",
    "knee_angle_r=1e308",
    "knee_angle_r=-1e300",
    "knee_angle_r=400",
    "knee_angle_r=",
    "knee_angle_r",
    "",
];

/// A command with a numeric option: its arguments before the option (every other one it needs,
/// the option itself left out), the files it would write, the option, the unit its refusal
/// names, and values it must refuse.
struct Case {
    args: Vec<String>,
    writes: Vec<PathBuf>,
    option: &'static str,
    unit: &'static str,
    bad: &'static [&'static str],
}

/// The paths these cases name: inputs that do not exist (a command that got past its options
/// would fail on them, exit 1, not 2) and outputs that must not appear.
struct Paths {
    input: String,
    out: PathBuf,
}

impl Paths {
    /// The paths of the test `test`.
    fn new(test: &str) -> Self {
        Paths {
            input: scratch("bad-options", &format!("{test}_no_such_input"))
                .display()
                .to_string(),
            out: scratch("bad-options", &format!("{test}_out")),
        }
    }

    /// `args` (with `{in}` and `{out}` put in) for `option`, writing `writes` (`{out}` or none).
    fn case(
        &self,
        args: &[&str],
        option: &'static str,
        unit: &'static str,
        bad: &'static [&'static str],
    ) -> Case {
        let out = self.out.display().to_string();
        Case {
            args: args
                .iter()
                .map(|a| a.replace("{in}", &self.input).replace("{out}", &out))
                .collect(),
            writes: if args.iter().any(|a| a.contains("{out}")) {
                vec![self.out.clone()]
            } else {
                Vec::new()
            },
            option,
            unit,
            bad,
        }
    }
}

/// Runs `c` with each of its bad values; every failure found, one line each.
fn refusals(c: &Case) -> Vec<String> {
    let mut failed = Vec::new();
    for value in c.bad {
        let arg = format!("{}={value}", c.option);
        let out = stride()
            .args(&c.args)
            .arg(&arg)
            .output()
            .expect("runs stride");
        let err = String::from_utf8_lossy(&out.stderr);
        let what = format!("stride {} {arg}", c.args.join(" "));
        if out.status.code() != Some(2) {
            failed.push(format!("{what}: exit {:?}: {err}", out.status.code()));
        }
        if !err.contains(c.option) || !err.contains(c.unit) {
            failed.push(format!(
                "{what}: does not name {} and {}: {err}",
                c.option, c.unit
            ));
        }
        // A NAME=VALUE's refusal quotes its value, when it has a name.
        let given = value
            .split_once('=')
            .filter(|(name, _)| !name.is_empty())
            .map_or(*value, |(_, v)| v);
        if !err.contains(&format!("{given:?}")) {
            failed.push(format!("{what}: does not say what was given: {err}"));
        }
        if err.contains("panicked") {
            failed.push(format!("{what}: panicked: {err}"));
        }
        for w in &c.writes {
            if w.exists() {
                failed.push(format!("{what}: wrote {}", w.display()));
            }
        }
    }
    failed
}

/// Asserts every case refuses every one of its bad values.
fn all_refused(cases: &[Case]) {
    let failed: Vec<String> = cases.iter().flat_map(refusals).collect();
    assert!(failed.is_empty(), "{}", failed.join("\n"));
}

#[test]
fn live_and_record_refuse_bad_durations_rates_and_bodies() {
    let p = Paths::new("session");
    let mut cases = Vec::new();
    for (cmd, file) in [("live", None), ("record", Some("{out}"))] {
        let mut base = vec![cmd, "--tcp", "127.0.0.1:9"];
        base.extend(file);
        let with = |more: &[&'static str]| [base.clone(), more.to_vec()].concat();
        cases.extend([
            p.case(&base, "--seconds", "seconds", NOT_POSITIVE),
            p.case(&base, "--calibrate", "seconds", NOT_POSITIVE),
            p.case(&base, "--baud", "bits per second", NOT_A_COUNT),
            p.case(&with(&["--mass", "70"]), "--height", "metres", NOT_POSITIVE),
            p.case(
                &with(&["--height", "1.8"]),
                "--mass",
                "kilograms",
                NOT_POSITIVE,
            ),
        ]);
    }
    all_refused(&cases);
}

#[test]
fn analyze_and_bench_analyze_refuse_bad_cut_offs_times_fractions_and_counts() {
    let p = Paths::new("analyze");
    let mut cases = Vec::new();
    for cmd in [&["analyze"][..], &["bench", "analyze"][..]] {
        let base: Vec<&str> = [
            cmd,
            &["--model", "{in}", "--coordinates", "{in}", "--out", "{out}"],
        ]
        .concat();
        cases.extend([
            p.case(&base, "--lowpass-hz", "hertz", NOT_POSITIVE),
            p.case(&base, "--start", "seconds", NOT_NON_NEGATIVE),
            p.case(&base, "--end", "seconds", NOT_NON_NEGATIVE),
            p.case(&base, "--min-activation", "a fraction", NOT_BELOW_ONE),
            p.case(&base, "--threads", "whole number of threads", NOT_A_COUNT),
            p.case(&base, "--exponent", "whole number", NOT_A_COUNT),
        ]);
        if cmd.len() == 2 {
            cases.push(p.case(&base, "--repeat", "whole number of runs", NOT_A_COUNT));
        }
    }
    all_refused(&cases);
}

#[test]
fn ik_refuses_bad_weights_and_held_values() {
    let p = Paths::new("ik");
    let base = ["ik", "--model", "{in}", "--markers", "{in}", "-o", "{out}"];
    all_refused(&[
        p.case(&base, "--weight", "the others' 1", NOT_A_WEIGHT_PAIR),
        p.case(&base, "--fixed", "degrees", NOT_A_COORDINATE_PAIR),
    ]);
}

#[test]
fn import_bvh_and_the_builtin_model_refuse_bad_bodies_and_lengths() {
    let p = Paths::new("body");
    let bvh = ["import", "bvh", "{in}", "-o", "{out}"];
    let builtin = ["model", "builtin", "-o", "{out}"];
    let with = |more: &[&'static str]| [&builtin[..], more].concat();
    let compare = [
        "model",
        "compare-moment-arms",
        "--reference",
        "{in}",
        "--height",
        "1.8",
        "--mass",
        "70",
        "--json",
        "{out}",
    ];
    all_refused(&[
        p.case(&bvh, "--height", "metres", NOT_POSITIVE),
        p.case(&bvh, "--mass", "kilograms", NOT_POSITIVE),
        p.case(&with(&["--mass", "70"]), "--height", "metres", NOT_POSITIVE),
        p.case(
            &with(&["--height", "1.8"]),
            "--mass",
            "kilograms",
            NOT_POSITIVE,
        ),
        p.case(
            &with(&["--height", "1.8", "--mass", "70"]),
            "--foot-length",
            "metres",
            NOT_POSITIVE,
        ),
        p.case(&compare, "--hip-width", "metres", NOT_POSITIVE),
        p.case(&compare, "--knee-height", "metres", NOT_POSITIVE),
    ]);
}

#[test]
fn the_simulated_hub_and_its_benchmark_refuse_bad_durations_seeds_and_counts() {
    let p = Paths::new("sim");
    let demo = ["demo", "--out", "{out}"];
    let simulate = ["simulate", "--serve", "127.0.0.1:0"];
    let qemu = ["bench", "qemu", "--firmware", "{in}"];
    all_refused(&[
        p.case(&demo, "--seconds", "seconds", NOT_POSITIVE),
        p.case(&demo, "--seed", "whole number", NOT_WHOLE),
        p.case(&simulate, "--seconds", "seconds", NOT_POSITIVE),
        p.case(&simulate, "--seed", "whole number", NOT_WHOLE),
        p.case(&qemu, "--seconds", "seconds", NOT_POSITIVE),
        p.case(&qemu, "--repeat", "whole number of runs", NOT_A_COUNT),
    ]);
}

#[test]
fn the_evaluations_refuse_bad_pipeline_options_and_seeds() {
    let p = Paths::new("eval");
    let grf = ["eval", "grf", "--trial", "{in}", "--json", "{out}"];
    let kinetics = ["eval", "kinetics", "--trial", "{in}", "--json", "{out}"];
    let corpus = ["eval", "corpus", "{in}", "--json", "{out}"];
    all_refused(&[
        p.case(&grf, "--seed", "whole number", NOT_WHOLE),
        p.case(&kinetics, "--seed", "whole number", NOT_WHOLE),
        p.case(&kinetics, "--lowpass-hz", "hertz", NOT_POSITIVE),
        p.case(&kinetics, "--contact-height", "metres", NOT_POSITIVE),
        p.case(
            &kinetics,
            "--contact-speed",
            "metres per second",
            NOT_POSITIVE,
        ),
        p.case(
            &kinetics,
            "--contact-strength",
            "body weights",
            NOT_POSITIVE,
        ),
        p.case(&kinetics, "--contact-ramp", "a fraction", NOT_BELOW_ONE),
        p.case(&kinetics, "--contact-continuity", "seconds", NOT_POSITIVE),
        p.case(&kinetics, "--contact-exponent", "whole number", NOT_A_COUNT),
        p.case(
            &kinetics,
            "--limb-axial-weight",
            "the others' 1",
            NOT_NON_NEGATIVE,
        ),
        p.case(
            &kinetics,
            "--residual-weight",
            "the others' 1",
            NOT_POSITIVE,
        ),
        p.case(
            &kinetics,
            "--friction-edge-weight",
            "the others' 1",
            NOT_POSITIVE,
        ),
        p.case(&corpus, "--lowpass-hz", "hertz", NOT_POSITIVE),
        p.case(&corpus, "--seed", "whole number", NOT_WHOLE),
    ]);
}

#[test]
fn values_at_the_ends_of_their_ranges_get_past_the_options() {
    // The same commands with values in range fail later, on the inputs that do not exist
    // (exit 1 or 3), not on the options: the parsers refuse only what is out of range.
    let p = Paths::new("in_range");
    for (args, option) in [
        (
            &[
                "analyze",
                "--model",
                "{in}",
                "--coordinates",
                "{in}",
                "--out",
                "{out}",
            ][..],
            "--start=0",
        ),
        (
            &[
                "analyze",
                "--model",
                "{in}",
                "--coordinates",
                "{in}",
                "--out",
                "{out}",
            ][..],
            "--threads=256",
        ),
        (
            &["import", "bvh", "{in}", "-o", "{out}"][..],
            "--height=2.5",
        ),
        (
            &["ik", "--model", "{in}", "--markers", "{in}"][..],
            "--fixed=knee_angle_r=-360",
        ),
        (
            &["eval", "kinetics", "--trial", "{in}"][..],
            "--contact-continuity=off",
        ),
    ] {
        let c = p.case(args, "", "", &[]);
        let out = stride()
            .args(&c.args)
            .arg(option)
            .output()
            .expect("runs stride");
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            matches!(out.status.code(), Some(1 | 3)),
            "{option}: exit {:?}: {err}",
            out.status.code()
        );
        assert!(!err.contains("panicked"), "{option}: {err}");
    }
}
