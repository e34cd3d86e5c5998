//! The stride hub's firmware.
//!
//! Split in two so the logic can be tested without a board:
//!
//! - [`app`]: the application loop around [`stride_core::hub::Hub`] — command decoding, the
//!   sensor link, what is written back. Board-agnostic, generic over `embedded-io` byte ports, so
//!   host tests drive it with buffers.
//! - [`sensor_app`]: the loop on a board with sensors: [`sampler`] reads the 17 nodes through
//!   the [`drivers`] at 1 kHz, all nodes side by side ([`transfers`]), watches their health and
//!   re-initialises failed ones; the
//!   [`watchdog`] is fed each tick; [`panic_record`] is what a panic leaves for the next boot.
//! - [`boards`]: one module per board with its drivers and its [`HubIdentity`]; the only place
//!   with `unsafe` (register access).
//!
//! The binaries in `src/bin/` only wire a board to the app and define what a panic does.
//!
//! Build from this folder (`cargo build --release`; `.cargo/config.toml` picks the target).
//! The library also builds for the host, where its tests run:
//! `cargo test --lib --target x86_64-unknown-linux-gnu`.
//!
//! [`HubIdentity`]: stride_core::hub::HubIdentity

#![cfg_attr(not(test), no_std)]
#![deny(unsafe_code)]
#![warn(missing_docs)]

pub mod app;
pub mod boards;
pub mod drivers;
pub mod panic_record;
pub mod sampler;
pub mod sensor_app;
pub mod transfers;
pub mod watchdog;

/// The firmware version every board reports in `DeviceInfo` (the crate version).
pub const FIRMWARE_VERSION: &str = env!("CARGO_PKG_VERSION");
