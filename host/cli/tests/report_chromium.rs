//! `stride analyze <recording>` → `stride report`, rendered in headless Chromium: the page must
//! load without a script or console error and every plot must have drawn lines. Needs Debian's
//! `chromium` (installed by .ci/run); with CI=true a missing browser fails the test, otherwise
//! it is skipped with a notice.

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use stride_host::recording::{write_stream, Recording};

fn tmp(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("stride-report-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("temp dir");
    dir.join(name)
}

fn chromium() -> Option<String> {
    for c in ["chromium", "chromium-browser", "google-chrome"] {
        if Command::new(c)
            .arg("--version")
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .status()
            .is_ok_and(|s| s.success())
        {
            return Some(c.to_string());
        }
    }
    None
}

/// Runs headless Chromium on `page` with `extra` arguments; (stdout, stderr).
fn run_chromium(exe: &str, page: &Path, extra: &[String]) -> (String, String) {
    let profile = tmp(&format!("profile-{}", extra.len()));
    let (out_path, err_path) = (tmp("chromium.out"), tmp("chromium.err"));
    let _ = std::fs::remove_dir_all(&profile);
    std::fs::create_dir_all(&profile).expect("profile dir");
    let mut child = Command::new(exe)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-quic",
            "--no-first-run",
            "--disable-background-networking",
            "--disable-component-update",
            "--disable-sync",
            "--enable-logging=stderr",
            "--v=0",
            "--virtual-time-budget=10000",
        ])
        .arg(format!("--user-data-dir={}", profile.display()))
        .args(extra)
        .arg(format!("file://{}", page.display()))
        // To files, not pipes: the DOM is larger than a pipe holds until we read it.
        .stdout(std::fs::File::create(&out_path).expect("stdout file"))
        .stderr(std::fs::File::create(&err_path).expect("stderr file"))
        .spawn()
        .expect("chromium starts");
    let deadline = Instant::now() + Duration::from_secs(120);
    loop {
        if child.try_wait().expect("wait").is_some() {
            break;
        }
        if Instant::now() > deadline {
            let _ = child.kill();
            panic!("chromium did not finish within 120 s");
        }
        std::thread::sleep(Duration::from_millis(100));
    }
    (
        std::fs::read_to_string(&out_path).unwrap_or_default(),
        std::fs::read_to_string(&err_path).unwrap_or_default(),
    )
}

/// The page's self-check verdict (`<body data-check="…">`).
fn verdict(dom: &str) -> String {
    dom.split("data-check=\"")
        .nth(1)
        .and_then(|r| r.split('"').next())
        .unwrap_or("no verdict (the page's script did not run)")
        .to_string()
}

#[test]
fn the_report_renders_in_headless_chromium_with_every_plot_drawn() {
    let Some(exe) = chromium() else {
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!("chromium is not installed (CI=true): .ci/run installs it with apt-get");
        }
        eprintln!("notice: chromium not installed; skipping the report rendering test");
        return;
    };
    // A recording of 10 s of simulated walking, analysed with a reference GRF.
    let rec_path = tmp("walk.rec");
    let _ = std::fs::remove_file(&rec_path);
    let stream = stride_sim::Scenario::walk(10.0, 7).run_in_process();
    write_stream(&rec_path, &stream, 4167, "test").expect("recording");
    let rec = Recording::open(&rec_path).expect("reads");
    let out = tmp("analysis");
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).expect("dir");
    // The reference: the hub's own estimate, 5 % lower, as a force-plate file would hold it.
    let cal = stride_host::export::calibrated(&rec.decoded.frames);
    let mut reference = stride_host::export::hub_grf(&cal);
    for r in &mut reference.rows {
        for v in r.iter_mut() {
            *v *= 0.95;
        }
    }
    let ref_path = tmp("reference_grf.mot");
    reference.write(&ref_path).expect("reference");
    stride_host::session_analysis::analyze(&rec, &out, Some(&ref_path), None, &mut |_, _, _| {})
        .expect("analysis");
    let metrics: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("metrics.json")).expect("metrics"))
            .expect("json");
    let rows = metrics["agreement_with_reference"]
        .as_array()
        .expect("agreement rows");
    assert!(!rows.is_empty());
    for r in rows {
        // A scaling keeps the shape: ρ = 1; the hub is 1/0.95 of the reference: M = +5.26 %.
        assert!(r["rho"].as_f64().expect("rho") > 0.999, "{r}");
        let m = (1.0 / 0.95 - 1.0) * 100.0;
        assert!(
            (r["magnitude_percent"].as_f64().expect("M") - m).abs() < 0.05,
            "{r}"
        );
    }

    let report = out.join("report.html");
    let o = Command::new(env!("CARGO_BIN_EXE_stride"))
        .arg("report")
        .arg(&out)
        .arg("--json")
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).expect("json");
    let plots = v["plots"].as_u64().expect("plots");
    assert_eq!(
        plots, 13,
        "4 joint angle, 4 GRF&M, 3 kinetics (muscle forces, joint reactions) and 2 health plots: {v}"
    );
    let html = std::fs::read_to_string(&report).expect("html");
    // Self-contained: nothing fetched (the only URL is SVG's namespace name).
    assert!(!html.contains("src=") && !html.contains("<link") && !html.contains("href=\"http"));
    assert!(
        html.contains("inverse_dynamics.sto (joint moments"),
        "absent files are listed"
    );

    let (dom, log) = run_chromium(&exe, &report, &["--dump-dom".into()]);
    assert_eq!(
        verdict(&dom),
        format!("ok {plots} plots"),
        "chromium log: {log}"
    );
    assert!(!log.contains("Uncaught"), "{log}");
    let shot = tmp("report.png");
    let _ = std::fs::remove_file(&shot);
    let (_, log) = run_chromium(
        &exe,
        &report,
        &[
            format!("--screenshot={}", shot.display()),
            "--window-size=1400,2400".into(),
        ],
    );
    let png = std::fs::read(&shot).unwrap_or_else(|_| panic!("no screenshot; chromium: {log}"));
    assert!(
        png.starts_with(b"\x89PNG") && png.len() > 20_000,
        "{} bytes",
        png.len()
    );

    // The check can fail: the same page with one plot's lines removed is caught.
    let first = html.find("<svg").expect("a plot");
    let end = first + html[first..].find("</svg>").expect("its end");
    let broken = format!(
        "{}{}{}",
        &html[..first],
        html[first..end].replace(r#"class="series" d="M"#, r#"class="series" d="X"#),
        &html[end..]
    );
    let broken_path = tmp("broken.html");
    std::fs::write(&broken_path, broken).expect("write");
    let (dom, _) = run_chromium(&exe, &broken_path, &["--dump-dom".into()]);
    assert!(
        verdict(&dom).starts_with("empty plots: hip-flexion"),
        "{}",
        verdict(&dom)
    );
}

/// Sets the page's root attribute `data-pwned` if it ever runs: as a script element, as an
/// event handler, and breaking out of an attribute or a `<code>`/`<title>` element first.
const PAYLOAD: &str = "\"'></code></title><script>document.documentElement.setAttribute('data-pwned','script')</script><img src=x onerror=\"document.documentElement.setAttribute('data-pwned','img')\">";

#[test]
fn hostile_strings_in_every_field_run_no_script_in_the_report() {
    let Some(exe) = chromium() else {
        if std::env::var("CI").is_ok_and(|v| v == "true") {
            panic!("chromium is not installed (CI=true): .ci/run installs it with apt-get");
        }
        eprintln!("notice: chromium not installed; skipping the hostile report test");
        return;
    };
    let rec_path = tmp("hostile.rec");
    let _ = std::fs::remove_file(&rec_path);
    let stream = stride_sim::Scenario::walk(6.0, 8).run_in_process();
    write_stream(&rec_path, &stream, 4167, "test").expect("recording");
    let rec = Recording::open(&rec_path).expect("reads");
    let out = tmp("hostile");
    let _ = std::fs::remove_dir_all(&out);
    std::fs::create_dir_all(&out).expect("dir");
    stride_host::session_analysis::analyze(&rec, &out, None, None, &mut |_, _, _| {})
        .expect("analysis");
    // Every string field of session.json and metrics.json a crafted recording or a hand
    // edit could fill, a table's column labels, and a file's name.
    let edit = |name: &str, f: &dyn Fn(&mut serde_json::Value)| {
        let path = out.join(name);
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&path).expect(name)).expect("json");
        f(&mut v);
        std::fs::write(&path, v.to_string()).expect("write");
    };
    edit("session.json", &|v| {
        v["recording"] = PAYLOAD.into();
        v["integrity"] = PAYLOAD.into();
        v["notes"] = vec![PAYLOAD].into();
        v["device"]["board"] = PAYLOAD.into();
        v["device"]["firmware"] = PAYLOAD.into();
        for s in v["sensors"].as_array_mut().expect("sensors") {
            s["segment"] = PAYLOAD.into();
        }
    });
    edit("metrics.json", &|v| {
        v["notes"] = vec![PAYLOAD].into();
        v["feet"]["right"]["peak_vertical_grf_unit"] = PAYLOAD.into();
    });
    let time: Vec<f64> = (0..50).map(|i| i as f64 * 0.02).collect();
    stride_lab::formats::storage::Table {
        name: PAYLOAD.into(),
        in_degrees: false,
        labels: vec![
            format!("hip_flexion_r_moment{PAYLOAD}"),
            format!("knee_angle_r_moment{PAYLOAD}"),
        ],
        rows: time.iter().map(|t| vec![t.sin(), t.cos()]).collect(),
        time,
    }
    .write(out.join("inverse_dynamics.sto"))
    .expect("table");
    std::fs::write(out.join("<b>bold_reaction.sto"), "not a table").expect("write");

    let o = Command::new(env!("CARGO_BIN_EXE_stride"))
        .arg("report")
        .arg(&out)
        .output()
        .expect("runs");
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let report = out.join("report.html");
    let html = std::fs::read_to_string(&report).expect("html");
    // The payload is shown as text, escaped, wherever it went.
    assert!(!html.contains("<script>document"), "unescaped payload");
    assert!(
        html.contains("&lt;script&gt;document"),
        "the payload shown as text"
    );
    assert!(html.contains("&lt;b&gt;bold_reaction.sto"));
    assert!(html.contains("Content-Security-Policy"));
    let (dom, log) = run_chromium(&exe, &report, &["--dump-dom".into()]);
    assert!(
        !dom.contains("data-pwned=\""),
        "an injected script ran: {log}"
    );
    assert!(verdict(&dom).starts_with("ok "), "{}: {log}", verdict(&dom));

    // Should a value ever reach the page unescaped, the Content-Security-Policy stops it: the
    // same page with a script and an event handler put in raw runs neither, while the page's
    // own self-check (allowed by its hash) still runs.
    let raw = html.replacen(
        "<h1>",
        "<script>document.documentElement.setAttribute('data-pwned','raw')</script><img src=x onerror=\"document.documentElement.setAttribute('data-pwned','raw-img')\"><h1>",
        1,
    );
    let raw_path = tmp("raw.html");
    std::fs::write(&raw_path, raw).expect("write");
    let (dom, log) = run_chromium(&exe, &raw_path, &["--dump-dom".into()]);
    assert!(
        !dom.contains("data-pwned=\""),
        "the policy let a script run: {log}"
    );
    assert!(
        verdict(&dom).starts_with("ok "),
        "the page's own script is blocked too: {}",
        verdict(&dom)
    );
}
