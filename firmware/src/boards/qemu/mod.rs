//! QEMU's `mps2-an386` machine (Cortex-M4F on the ARM MPS2 FPGA board, AN386 image).
//!
//! The sensor bus is tunnelled to a stride-sim process that runs the 17 simulated nodes
//! ([`tunnel`]), in raw Ethernet frames through the board's LAN9118-compatible controller
//! ([`lan9118`], [`eth_link`]); UART0 carries the stride protocol to and from the host. Memory
//! map, UART and Ethernet addresses follow QEMU's `hw/arm/mps2.c`. [`timer`] counts retired
//! instructions for the benchmarks.

pub mod eth_link;
pub mod lan9118;
pub mod timer;
pub mod tunnel;
mod uart;
pub mod wake;

pub use eth_link::EthLink;
pub use lan9118::Lan9118;
pub use tunnel::{Tunnel, TunnelDelay, TunnelDevice, TunnelError, TunnelProgress};
pub use uart::Uart;

use stride_core::hub::HubIdentity;

/// The board name in `DeviceInfo`.
pub const BOARD: &str = "qemu-mps2-an386";

/// What the hub reports about itself on this board. The in-process run on the host uses the same
/// two strings, so its bytes match the firmware's.
pub const IDENTITY: HubIdentity = HubIdentity {
    firmware_version: crate::FIRMWARE_VERSION,
    board: BOARD,
};

/// Peripheral clock of the MPS2 FPGA images (25 MHz), which QEMU models for the UART baud rate.
pub const PCLK_HZ: u32 = 25_000_000;
