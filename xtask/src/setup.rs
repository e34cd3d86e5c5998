//! What the tasks need on the machine, added before they build: the toolchain's target and
//! components (rustup, which on some machines does not install what `rust-toolchain.toml`
//! names by itself), and the system packages for QEMU and the report's browser (apt-get, as
//! root). Each step says what it adds.

use crate::images::{root, THUMB};
use std::process::{Command, Stdio};

/// The toolchain components the tasks use: llvm-tools (`llvm-size`, `llvm-objdump` for the
/// image sizes and the profile), clippy (the lint checks), rustfmt.
const COMPONENTS: [&str; 3] = ["llvm-tools", "clippy", "rustfmt"];

pub(crate) fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .map(|o| o.stdout.starts_with(b"0"))
        .unwrap_or(false)
}

/// `rustup <args>` in the repository (so its toolchain file applies): stdout, or None when
/// rustup is not there or fails.
fn rustup(args: &[&str]) -> Option<String> {
    let out = Command::new("rustup")
        .current_dir(root())
        .args(args)
        .stderr(Stdio::null())
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).into_owned())
}

/// Adds the thumbv7em-none-eabihf target and the components the tasks use to the pinned
/// toolchain where rustup lacks them. Without rustup (a toolchain installed another way) it
/// says so and goes on: the builds then name what is missing.
pub(crate) fn ensure_toolchain() -> Result<(), String> {
    let Some(targets) = rustup(&["target", "list", "--installed"]) else {
        println!(
            "xtask: rustup not found; the toolchain must already have {THUMB} and {COMPONENTS:?}"
        );
        return Ok(());
    };
    if !targets.lines().any(|l| l.trim() == THUMB) {
        println!("xtask: the toolchain lacks the {THUMB} target; adding it (rustup target add)");
        if rustup(&["target", "add", THUMB]).is_none() {
            return Err(format!("`rustup target add {THUMB}` failed"));
        }
    }
    let installed = rustup(&["component", "list", "--installed"]).unwrap_or_default();
    // Installed components are listed with their host triple: `clippy-x86_64-unknown-linux-gnu`.
    let missing: Vec<&str> = COMPONENTS
        .into_iter()
        .filter(|c| {
            !installed
                .lines()
                .any(|l| l.trim() == *c || l.trim().starts_with(&format!("{c}-")))
        })
        .collect();
    if !missing.is_empty() {
        println!("xtask: the toolchain lacks {missing:?}; adding them (rustup component add)");
        let mut args = vec!["component", "add"];
        args.extend(&missing);
        if rustup(&args).is_none() {
            return Err(format!(
                "`rustup component add {}` failed",
                missing.join(" ")
            ));
        }
    }
    Ok(())
}

/// Whether `program --version` runs.
fn runs(program: &str) -> bool {
    Command::new(program)
        .arg("--version")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .map(|s| s.success())
        .unwrap_or(false)
}

pub(crate) fn have_qemu() -> bool {
    runs("qemu-system-arm")
}

/// A headless browser for the report's rendering test.
pub(crate) fn have_chromium() -> bool {
    ["chromium", "chromium-browser", "google-chrome"]
        .into_iter()
        .any(runs)
}

/// Installs Debian package `package` with apt-get (root only); `present` checks it afterwards.
fn apt_install(package: &str, present: fn() -> bool) -> Result<(), String> {
    if !is_root() {
        return Err(format!(
            "{package} is not installed; install it with `sudo apt-get install {package}` and run again"
        ));
    }
    println!("xtask: {package} missing; installing it with apt-get");
    let update = Command::new("apt-get").args(["update", "-qq"]).status();
    let install = Command::new("apt-get")
        .args(["install", "-y", "-qq", "--no-install-recommends", package])
        .env("DEBIAN_FRONTEND", "noninteractive")
        .status();
    match (update, install) {
        (Ok(_), Ok(s)) if s.success() && present() => Ok(()),
        _ => Err(format!("apt-get could not install {package}")),
    }
}

/// Makes sure qemu-system-arm is there: installs it with apt-get when running as root.
pub(crate) fn ensure_qemu() -> Result<(), String> {
    if have_qemu() {
        return Ok(());
    }
    apt_install("qemu-system-arm", have_qemu)
}

/// Makes sure a headless Chromium is there for the report's rendering test.
pub(crate) fn ensure_chromium() -> Result<(), String> {
    if have_chromium() {
        return Ok(());
    }
    apt_install("chromium", have_chromium)
}
