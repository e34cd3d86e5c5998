//! The firmware's build products: where the images are, and their flash and RAM from the
//! toolchain's llvm-tools.

use std::path::{Path, PathBuf};
use std::process::Command;

pub(crate) const THUMB: &str = "thumbv7em-none-eabihf";

pub(crate) fn root() -> PathBuf {
    // xtask lives in <root>/xtask.
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."))
}

pub(crate) fn firmware_elf() -> PathBuf {
    root()
        .join("firmware/target")
        .join(THUMB)
        .join("release/qemu")
}

/// The real board's binary (the release build with its feature).
pub(crate) fn board_elf() -> PathBuf {
    root()
        .join("firmware/target")
        .join(THUMB)
        .join("release/stm32f405")
}

/// Cargo arguments that build the real board's firmware (from `firmware/`).
pub(crate) const BOARD_BUILD: [&str; 6] = [
    "build",
    "--release",
    "--features",
    "board-stm32f405",
    "--bin",
    "stm32f405",
];

/// `llvm-size` from the toolchain's llvm-tools component.
pub(crate) fn llvm_size() -> Result<PathBuf, String> {
    llvm_tool("llvm-size")
}

/// A tool of the toolchain's llvm-tools component (`llvm-size`, `llvm-objdump`).
pub(crate) fn llvm_tool(name: &str) -> Result<PathBuf, String> {
    let out = |args: &[&str]| {
        Command::new("rustc")
            .current_dir(root())
            .args(args)
            .output()
            .map_err(|e| format!("cannot run rustc: {e}"))
            .map(|o| String::from_utf8_lossy(&o.stdout).into_owned())
    };
    let sysroot = out(&["--print", "sysroot"])?;
    let version = out(&["-vV"])?;
    let Some(host) = version.lines().find_map(|l| l.strip_prefix("host: ")) else {
        return Err("rustc -vV names no host".into());
    };
    let path = Path::new(sysroot.trim())
        .join("lib/rustlib")
        .join(host.trim())
        .join("bin")
        .join(name);
    if path.exists() {
        Ok(path)
    } else {
        Err(format!(
            "{} not found; add the component with `rustup component add llvm-tools`",
            path.display()
        ))
    }
}

/// Flash and static RAM of a Cortex-M image, bytes, from `llvm-size -A`: flash holds every
/// allocated section below 0x2000_0000 plus the initial values of `.data`; RAM every section
/// from 0x2000_0000 on (`.data`, `.bss`, `.uninit`).
pub(crate) fn image_size(elf: &Path) -> Result<(u64, u64), String> {
    let tool = llvm_size()?;
    let out = Command::new(&tool)
        .arg("-A")
        .arg(elf)
        .output()
        .map_err(|e| format!("cannot run {}: {e}", tool.display()))?;
    if !out.status.success() {
        return Err(format!(
            "llvm-size failed on {}: {}",
            elf.display(),
            String::from_utf8_lossy(&out.stderr)
        ));
    }
    let (mut flash, mut ram) = (0u64, 0u64);
    for line in String::from_utf8_lossy(&out.stdout).lines() {
        let f: Vec<&str> = line.split_whitespace().collect();
        let [name, size, addr] = f.as_slice() else {
            continue;
        };
        let (Ok(size), Ok(addr)) = (size.parse::<u64>(), addr.parse::<u64>()) else {
            continue;
        };
        if !name.starts_with('.') || addr == 0 || size == 0 {
            continue;
        }
        if addr >= 0x2000_0000 {
            ram += size;
            if *name == ".data" {
                flash += size;
            }
        } else {
            flash += size;
        }
    }
    Ok((flash, ram))
}
