//! Outputs that would replace inputs (issue 22): `convert v.rec -o v.rec`, `decode v.rec --csv
//! v.rec`, `report d -o d/metrics.json`, `ik --markers w.trc -o w.trc`, the same file under
//! another name (`./`, a link) — each refused as bad usage (exit 2) naming the output and the
//! input, before any work, the input left byte for byte as it was and no temporary file left.

mod common;
use common::{exited, scratch, stride, succeeded};
use std::path::{Path, PathBuf};

/// `name` in the test's own folder (the tests run side by side, each writing files).
fn tmp(test: &str, name: &str) -> PathBuf {
    let dir = scratch("overwrite", test);
    std::fs::create_dir_all(&dir).expect("folder");
    dir.join(name)
}

/// A short simulated recording.
fn recording(test: &str, name: &str) -> PathBuf {
    let rec = tmp(test, name);
    let _ = std::fs::remove_file(&rec);
    let stream = stride_sim::Scenario::walk(2.0, 3).run_in_process();
    stride_host::recording::write_stream(&rec, &stream, 4167, "test").expect("recording");
    rec
}

/// Runs `args`, expects exit 2 naming `input`, and checks that `input` is unchanged and that no
/// temporary file was left beside it.
fn refused(args: &[&std::ffi::OsStr], input: &Path) {
    let before = std::fs::read(input).expect("input");
    let out = stride().args(args).output().expect("runs");
    let err = exited(&out, 2);
    let name = input.file_name().unwrap_or_default().to_string_lossy();
    assert!(err.contains(&*name), "{err}");
    assert!(err.contains("would overwrite"), "{err}");
    assert_eq!(err.trim().lines().count(), 1, "one line: {err}");
    assert_eq!(
        std::fs::read(input).expect("input"),
        before,
        "{} changed",
        input.display()
    );
    let dir = input.parent().expect("folder");
    let left: Vec<_> = std::fs::read_dir(dir)
        .expect("folder")
        .flatten()
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp-"))
        .collect();
    assert!(left.is_empty(), "temporary files left: {left:?}");
}

fn os(s: &str) -> &std::ffi::OsStr {
    s.as_ref()
}

#[test]
fn convert_and_decode_refuse_to_write_over_the_recording() {
    let rec = recording("convert", "v.rec");
    let r = rec.as_os_str();
    refused(
        &[os("convert"), r, os("--to"), os("csv"), os("-o"), r],
        &rec,
    );
    // The same file by another spelling.
    let dotted = rec
        .parent()
        .expect("folder")
        .join(".")
        .join(rec.file_name().expect("name"));
    refused(
        &[
            os("convert"),
            r,
            os("--to"),
            os("mot"),
            os("-o"),
            dotted.as_os_str(),
        ],
        &rec,
    );
    refused(&[os("decode"), r, os("--csv"), r], &rec);
    #[cfg(unix)]
    {
        let link = tmp("convert", "link-to-v.rec");
        let _ = std::fs::remove_file(&link);
        std::os::unix::fs::symlink(&rec, &link).expect("link");
        refused(
            &[
                os("convert"),
                r,
                os("--to"),
                os("csv"),
                os("-o"),
                link.as_os_str(),
            ],
            &rec,
        );
    }
    // An output of its own is written.
    let csv = tmp("convert", "v.csv");
    let out = stride()
        .arg("convert")
        .arg(&rec)
        .args(["--to", "csv", "-o"])
        .arg(&csv)
        .output()
        .expect("runs");
    succeeded(&out);
    assert!(std::fs::metadata(&csv).is_ok_and(|m| m.len() > 0));
}

#[test]
fn report_refuses_to_write_over_the_analysis_it_reads() {
    let rec = recording("report", "a.rec");
    let dir = tmp("report", "analysis");
    let _ = std::fs::remove_dir_all(&dir);
    let out = stride()
        .arg("analyze")
        .arg(&rec)
        .arg("--out")
        .arg(&dir)
        .output()
        .expect("runs");
    succeeded(&out);
    let metrics = dir.join("metrics.json");
    refused(
        &[os("report"), dir.as_os_str(), os("-o"), metrics.as_os_str()],
        &metrics,
    );
    // Its own report.html, written again over the last one, is not an input.
    for _ in 0..2 {
        succeeded(&stride().arg("report").arg(&dir).output().expect("runs"));
    }
    assert!(dir.join("report.html").is_file());
}

#[test]
fn ik_refuses_to_write_over_its_markers() {
    // The check comes before any file is read, so any two files will do.
    let trc = tmp("ik", "w.trc");
    let model = tmp("ik", "m.osim");
    std::fs::write(&trc, "not read\n").expect("write");
    std::fs::write(&model, "not read\n").expect("write");
    let t = trc.as_os_str();
    refused(
        &[
            os("ik"),
            os("--model"),
            model.as_os_str(),
            os("--markers"),
            t,
            os("-o"),
            t,
        ],
        &trc,
    );
    refused(
        &[
            os("ik"),
            os("--model"),
            model.as_os_str(),
            os("--markers"),
            t,
            os("-o"),
            model.as_os_str(),
        ],
        &model,
    );
}

#[test]
fn a_reused_analysis_folder_is_cleared_of_the_last_analysis_or_refused() {
    let first = recording("reuse", "first.rec");
    let second = recording("reuse", "second.rec");
    let dir = tmp("reuse", "analysis");
    let _ = std::fs::remove_dir_all(&dir);
    let analyze = |rec: &Path, force: bool| {
        let mut c = stride();
        c.arg("analyze").arg(rec).arg("--out").arg(&dir);
        if force {
            c.arg("--force");
        }
        c.output().expect("runs")
    };
    succeeded(&analyze(&first, false));
    succeeded(&stride().arg("report").arg(&dir).output().expect("runs"));
    let manifest: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("manifest.json")).expect("a manifest"),
    )
    .expect("JSON");
    assert!(manifest["inputs"][0]["path"]
        .as_str()
        .is_some_and(|p| p.ends_with("first.rec")));
    assert!(manifest["files"]
        .as_array()
        .is_some_and(|f| f.iter().any(|x| x == "joint_angles.mot")));

    // The same folder for another recording: the old files and the old report go first.
    let out = analyze(&second, false);
    succeeded(&out);
    assert!(String::from_utf8_lossy(&out.stderr).contains("replaced"));
    assert!(!dir.join("report.html").exists(), "the old report is gone");
    let session = std::fs::read_to_string(dir.join("session.json")).expect("session");
    assert!(session.contains("second.rec") && !session.contains("first.rec"));

    // A file of an output's name that no manifest lists (joint moments from elsewhere) is
    // not taken for ours: refused (bad usage), kept, and replaced only with --force.
    std::fs::write(dir.join("inverse_dynamics.sto"), "someone else's").expect("write");
    let err = exited(&analyze(&first, false), 2);
    assert!(
        err.contains("inverse_dynamics.sto") && err.contains("--force"),
        "{err}"
    );
    assert!(dir.join("inverse_dynamics.sto").is_file());
    succeeded(&analyze(&first, true));
    assert!(!dir.join("inverse_dynamics.sto").exists());
}
