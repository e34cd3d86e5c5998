//! End-to-end tests across the stride crates: simulated sensors through the hub's code, over the
//! wire protocol, into the host — in process, and on the firmware under QEMU (`tests/qemu.rs`,
//! run by `cargo xtask test`).
//!
//! Tests that need ../shared/data look for it with [`shared_data`]; with `CI=true` a missing folder
//! fails them, otherwise they skip with a notice.

use std::path::PathBuf;

/// The project's shared data folder, if present. Panics under CI when it is missing.
pub fn shared_data() -> Option<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data");
    if dir.is_dir() {
        return Some(dir);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!(
            "CI=true but the shared data folder {} is missing",
            dir.display()
        );
    }
    eprintln!("notice: {} not found; skipping", dir.display());
    None
}
