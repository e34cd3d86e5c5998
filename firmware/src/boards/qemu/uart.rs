//! Driver for the CMSDK APB UART (ARM DDI0479C, chapter 4) as QEMU models it
//! (`hw/char/cmsdk-apb-uart.c`): one byte of buffer each way, polled; the receive flag wakes
//! a sleeping wait ([`super::wake`]).
//!
//! UART0, the stride protocol's port, is handed out once by [`Uart::take_uart0`]; the [`Uart`]
//! owns its register block, which is what makes the volatile accesses below sound. (The bus
//! tunnel left UART1 for the Ethernet controller, [`super::lan9118`]: a byte through QEMU's
//! UART model costs a round of its main loop, about 30 µs on a small host.)
//!
//! QEMU behaviour worth knowing:
//! - Writing `DATA` while `STATE.TXFULL` is set *replaces* the pending byte (QEMU flags an
//!   overrun), so every write waits for `TXFULL` to clear. `TXFULL` stays set while QEMU's
//!   character backend (a TCP socket here) cannot take the byte, which gives back-pressure.
//! - Bytes only arrive while `CTRL.RX_EN` is set and `RXFULL` is clear; QEMU holds the rest in
//!   its backend, so nothing is lost while the firmware is busy, and reading `DATA` lets the next
//!   byte in.
//! - A `BAUDDIV` below 16 is invalid; QEMU logs a guest error when TX is enabled with it.

#![allow(unsafe_code)]

use core::convert::Infallible;
use core::ptr::{read_volatile, write_volatile};
use core::sync::atomic::{AtomicBool, Ordering};

/// Base address of UART0 (the stride protocol to the host).
pub const UART0_BASE: usize = 0x4000_4000;

/// Baud rate the UARTs are set to. QEMU does not pace bytes by it, but a real CMSDK UART would.
pub const BAUD: u32 = 115_200;

// Register offsets, in bytes.
const DATA: usize = 0x00;
const STATE: usize = 0x04;
const CTRL: usize = 0x08;
const INTSTATUS: usize = 0x0C;
const BAUDDIV: usize = 0x10;

const STATE_TX_FULL: u32 = 1 << 0;
const STATE_RX_FULL: u32 = 1 << 1;
const STATE_TX_OVERRUN: u32 = 1 << 2;
const STATE_RX_OVERRUN: u32 = 1 << 3;
const CTRL_TX_EN: u32 = 1 << 0;
const CTRL_RX_EN: u32 = 1 << 1;
const CTRL_RX_INTEN: u32 = 1 << 3;
const INT_RX: u32 = 1 << 1;
/// The smallest divider the UART accepts.
const BAUDDIV_MIN: u32 = 16;

/// One CMSDK APB UART, configured for polled 8-bit transfer with TX and RX enabled.
pub struct Uart {
    base: usize,
}

static TAKEN: AtomicBool = AtomicBool::new(false);

impl Uart {
    /// Initialises UART0 at 0x4000_4000 (the stride protocol: hub → host frames, host → hub
    /// commands) and returns it; `None` on every call after the first, so the register block
    /// has exactly one owner.
    pub fn take_uart0() -> Option<Uart> {
        if TAKEN.swap(true, Ordering::AcqRel) {
            return None;
        }
        let mut uart = Uart { base: UART0_BASE };
        uart.init((super::PCLK_HZ / BAUD).max(BAUDDIV_MIN));
        Some(uart)
    }

    fn read_reg(&self, offset: usize) -> u32 {
        // SAFETY: `base` is one of the board's UART register blocks (set only in `take_uart0`),
        // `offset` is one of the register offsets above, so the address is a valid, aligned,
        // always-mapped MMIO register. Register reads have no side effect beyond the device's
        // own (a `DATA` read pops the received byte), and this `Uart` is the block's only owner.
        unsafe { read_volatile((self.base + offset) as *const u32) }
    }

    fn write_reg(&mut self, offset: usize, value: u32) {
        // SAFETY: as in `read_reg`; writing a UART register cannot affect memory the program
        // uses, and `&mut self` keeps the single owner's accesses in order.
        unsafe { write_volatile((self.base + offset) as *mut u32, value) }
    }

    /// Sets the divider with the UART disabled, clears stale flags, then enables TX and RX
    /// and the receive interrupt flag (for [`super::wake`]; the interrupt itself stays masked).
    fn init(&mut self, bauddiv: u32) {
        self.write_reg(CTRL, 0);
        self.write_reg(BAUDDIV, bauddiv);
        // Overrun flags and interrupt status are write-one-to-clear.
        self.write_reg(STATE, STATE_TX_OVERRUN | STATE_RX_OVERRUN);
        self.write_reg(INTSTATUS, 0xF);
        self.write_reg(CTRL, CTRL_TX_EN | CTRL_RX_EN | CTRL_RX_INTEN);
    }

    fn state(&self) -> u32 {
        self.read_reg(STATE)
    }

    /// Clears the receive event ([`super::wake`]): the flag and the line's pending bit.
    pub fn clear_rx_event(&mut self) {
        self.write_reg(INTSTATUS, INT_RX);
        super::wake::clear(super::wake::UART0_RX);
    }

    /// A received byte, if one is waiting; never blocks.
    pub fn try_read_byte(&mut self) -> Option<u8> {
        if self.state() & STATE_RX_FULL == 0 {
            return None;
        }
        Some((self.read_reg(DATA) & 0xFF) as u8)
    }

    /// Sends one byte, waiting until the transmit buffer is free.
    pub fn write_byte(&mut self, byte: u8) {
        while !self.tx_ready() {
            core::hint::spin_loop();
        }
        self.write_reg(DATA, u32::from(byte));
    }

    /// True when the transmit buffer can take a byte.
    pub fn tx_ready(&self) -> bool {
        self.state() & STATE_TX_FULL == 0
    }

    /// True when a received byte is waiting.
    pub fn rx_ready(&self) -> bool {
        self.state() & STATE_RX_FULL != 0
    }
}

impl embedded_io::ErrorType for Uart {
    type Error = Infallible;
}

impl embedded_io::ReadReady for Uart {
    fn read_ready(&mut self) -> Result<bool, Infallible> {
        Ok(self.rx_ready())
    }
}

impl embedded_io::Read for Uart {
    /// Blocks until at least one byte is there, then takes what is waiting, up to `buf.len()`.
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Infallible> {
        if buf.is_empty() {
            return Ok(0);
        }
        let mut n = 0;
        while n == 0 {
            for slot in buf.iter_mut() {
                match self.try_read_byte() {
                    Some(b) => {
                        *slot = b;
                        n += 1;
                    }
                    None => break,
                }
            }
        }
        Ok(n)
    }
}

impl embedded_io::WriteReady for Uart {
    fn write_ready(&mut self) -> Result<bool, Infallible> {
        Ok(self.tx_ready())
    }
}

impl embedded_io::Write for Uart {
    /// Blocks until the whole buffer has been handed to the UART.
    fn write(&mut self, buf: &[u8]) -> Result<usize, Infallible> {
        for &b in buf {
            self.write_byte(b);
        }
        Ok(buf.len())
    }

    /// Waits until the last byte has left the transmit buffer.
    fn flush(&mut self) -> Result<(), Infallible> {
        while !self.tx_ready() {
            core::hint::spin_loop();
        }
        Ok(())
    }
}
