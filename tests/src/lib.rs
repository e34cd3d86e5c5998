//! End-to-end tests across the stride crates: simulated sensors through the hub's code, over the
//! wire protocol, into the host — in process, and on the firmware under QEMU (`tests/qemu.rs`,
//! run by `cargo xtask test`).
//!
//! Tests that need ../shared/data look for it with [`shared_data`]; with `CI=true` a missing folder
//! fails them, otherwise they skip with a notice.

use std::path::PathBuf;

/// The project's shared data folder, if present (see [`stride_lab::testdata::shared_data`]).
pub fn shared_data() -> Option<PathBuf> {
    stride_lab::testdata::shared_data("")
}

pub mod sensor_run;
