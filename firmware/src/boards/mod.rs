//! Board support: one module per board, each with its drivers and its identity.

pub mod qemu;
