//! Driver for the MPS2 board's Ethernet controller, an SMSC LAN9220 that QEMU models as its
//! software-compatible LAN9118 (`hw/net/lan9118.c`), at 0x4020_0000: raw Ethernet frames in and
//! out through the controller's FIFOs, polled, no IP stack.
//!
//! Register facts from the SMSC LAN9118 datasheet (rev. 1.5, § 5): the FIFO ports are RX data at
//! 0x00, TX data at 0x20, RX status at 0x40; ID_REV 0x50 (0x0118 or 0x9220 in the top half),
//! BYTE_TEST 0x64 reads 0x8765_4321; HW_CFG 0x74 bit 0 soft reset (self-clearing); PMT_CTRL
//! 0x84 bit 0 READY; TX_CFG 0x70 bit 1 TX_ON, bit 2 TXSAO (let the TX status FIFO overrun: the
//! statuses are not read); RX_FIFO_INF 0x7C bits 23:16 RX statuses waiting; TX_FIFO_INF 0x80
//! bits 15:0 free TX data bytes; MAC registers through MAC_CSR_CMD 0xA4 (bit 31 busy, bit 30
//! read, bits 7:0 index) and MAC_CSR_DATA 0xA8: MAC_CR 1 (bit 2 RXEN, bit 3 TXEN, bit 20 full
//! duplex), ADDRH 2 and ADDRL 3 (the address little-endian). A TX buffer is command A (bit 13
//! first segment, bit 12 last segment, bits 10:0 bytes) and command B (bits 31:16 tag, bits
//! 10:0 frame length), then the bytes little-endian in 32-bit words. An RX status word has the
//! frame length including its 4-byte FCS in bits 29:16 and the error summary in bit 15; the
//! frame's words follow in the RX data FIFO, FCS included. IRQ_CFG 0x54 (bit 8 enable, bit 4
//! active high, bit 0 push-pull), INT_STS 0x58 (write one to clear), INT_EN 0x5C, FIFO_INT
//! 0x68 (bits 7:0 the RX status level): bit 3 RSFL flags more RX statuses than that level.
//!
//! Each [`Lan9118`] owns its register block; the accesses below are sound because of that.

#![allow(unsafe_code)]

use core::ptr::{read_volatile, write_volatile};
use core::sync::atomic::{AtomicBool, Ordering};

/// Base address of the Ethernet controller on `mps2-an386`.
pub const BASE: usize = 0x4020_0000;
/// Largest frame without FCS (a 1500-byte payload and the 14-byte header).
pub const MAX_FRAME: usize = 1514;
/// The shortest frame the wire carries without FCS; shorter ones are padded by the controller.
pub const MIN_FRAME: usize = 60;

const RX_DATA: usize = 0x00;
const TX_DATA: usize = 0x20;
const RX_STATUS: usize = 0x40;
const ID_REV: usize = 0x50;
const BYTE_TEST: usize = 0x64;
const TX_CFG: usize = 0x70;
const HW_CFG: usize = 0x74;
const RX_FIFO_INF: usize = 0x7C;
const TX_FIFO_INF: usize = 0x80;
const PMT_CTRL: usize = 0x84;
const MAC_CSR_CMD: usize = 0xA4;
const MAC_CSR_DATA: usize = 0xA8;
const IRQ_CFG: usize = 0x54;
const INT_STS: usize = 0x58;
const INT_EN: usize = 0x5C;
const FIFO_INT: usize = 0x68;

const BYTE_TEST_VALUE: u32 = 0x8765_4321;
const HW_CFG_SRST: u32 = 1 << 0;
const PMT_READY: u32 = 1 << 0;
const TX_ON: u32 = 1 << 1;
const TXSAO: u32 = 1 << 2;
const CSR_BUSY: u32 = 1 << 31;
const CSR_READ: u32 = 1 << 30;
const MAC_CR: u32 = 1;
const MAC_ADDRH: u32 = 2;
const MAC_ADDRL: u32 = 3;
const MAC_CR_RXEN: u32 = 1 << 2;
const MAC_CR_TXEN: u32 = 1 << 3;
const MAC_CR_FDPX: u32 = 1 << 20;
const TX_FIRST: u32 = 1 << 13;
const TX_LAST: u32 = 1 << 12;
const RX_ERROR: u32 = 1 << 15;
/// IRQ_CFG: the line enabled, active high, push-pull.
const IRQ_EN_HIGH_PUSH_PULL: u32 = (1 << 8) | (1 << 4) | (1 << 0);
/// INT_STS / INT_EN: RX status FIFO level (more statuses than FIFO_INT's low byte).
const RSFL: u32 = 1 << 3;
/// Polls of a self-clearing bit before the controller counts as not answering.
const SPIN_LIMIT: u32 = 100_000;

/// What went wrong bringing the controller up.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InitError {
    /// BYTE_TEST did not read 0x8765_4321: no controller, or the bus is misconfigured.
    ByteTest(u32),
    /// ID_REV names a different chip.
    Id(u32),
    /// The controller did not come out of reset or finish a MAC register access.
    Timeout,
}

/// A received frame that could not be taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum RxError {
    /// The controller flagged the frame (CRC, length or collision error); it was dropped.
    Damaged,
    /// The frame is longer than the buffer; it was dropped.
    TooLong(usize),
}

/// The Ethernet controller.
pub struct Lan9118 {
    base: usize,
}

static TAKEN: AtomicBool = AtomicBool::new(false);

impl Lan9118 {
    /// Resets the controller, sets its MAC address and switches TX and RX on; `None` on every
    /// call after the first, so the register block has exactly one owner.
    pub fn take(mac: [u8; 6]) -> Option<Result<Lan9118, InitError>> {
        if TAKEN.swap(true, Ordering::AcqRel) {
            return None;
        }
        let mut eth = Lan9118 { base: BASE };
        Some(eth.init(mac).map(|()| eth))
    }

    fn read_reg(&self, offset: usize) -> u32 {
        // SAFETY: `base` is the controller's register block (set only in `take`), `offset` one
        // of the register offsets above, so the address is a valid, aligned, always-mapped MMIO
        // register. Reads of the FIFO ports pop the FIFO, which is the intent; this value is
        // the block's only owner.
        unsafe { read_volatile((self.base + offset) as *const u32) }
    }

    fn write_reg(&mut self, offset: usize, value: u32) {
        // SAFETY: as in `read_reg`; writing a controller register cannot affect memory the
        // program uses, and `&mut self` keeps the single owner's accesses in order.
        unsafe { write_volatile((self.base + offset) as *mut u32, value) }
    }

    fn wait_clear(&self, offset: usize, bit: u32) -> Result<(), InitError> {
        for _ in 0..SPIN_LIMIT {
            if self.read_reg(offset) & bit == 0 {
                return Ok(());
            }
        }
        Err(InitError::Timeout)
    }

    fn mac_write(&mut self, index: u32, value: u32) -> Result<(), InitError> {
        self.wait_clear(MAC_CSR_CMD, CSR_BUSY)?;
        self.write_reg(MAC_CSR_DATA, value);
        self.write_reg(MAC_CSR_CMD, CSR_BUSY | index);
        self.wait_clear(MAC_CSR_CMD, CSR_BUSY)
    }

    fn mac_read(&mut self, index: u32) -> Result<u32, InitError> {
        self.wait_clear(MAC_CSR_CMD, CSR_BUSY)?;
        self.write_reg(MAC_CSR_CMD, CSR_BUSY | CSR_READ | index);
        self.wait_clear(MAC_CSR_CMD, CSR_BUSY)?;
        Ok(self.read_reg(MAC_CSR_DATA))
    }

    fn init(&mut self, mac: [u8; 6]) -> Result<(), InitError> {
        let test = self.read_reg(BYTE_TEST);
        if test != BYTE_TEST_VALUE {
            return Err(InitError::ByteTest(test));
        }
        let id = self.read_reg(ID_REV);
        if !matches!(id >> 16, 0x0118 | 0x9220) {
            return Err(InitError::Id(id));
        }
        self.write_reg(HW_CFG, HW_CFG_SRST);
        self.wait_clear(HW_CFG, HW_CFG_SRST)?;
        // READY is set once the controller can be accessed after the reset.
        for _ in 0..SPIN_LIMIT {
            if self.read_reg(PMT_CTRL) & PMT_READY != 0 {
                break;
            }
        }
        if self.read_reg(PMT_CTRL) & PMT_READY == 0 {
            return Err(InitError::Timeout);
        }
        let [a0, a1, a2, a3, a4, a5] = mac.map(u32::from);
        self.mac_write(MAC_ADDRL, a0 | a1 << 8 | a2 << 16 | a3 << 24)?;
        self.mac_write(MAC_ADDRH, a4 | a5 << 8)?;
        // Unicast to this address (and broadcast) only: not promiscuous.
        self.mac_write(MAC_CR, MAC_CR_TXEN | MAC_CR_RXEN | MAC_CR_FDPX)?;
        let _ = self.mac_read(MAC_CR)?;
        self.write_reg(TX_CFG, TX_ON | TXSAO);
        // A frame's status arriving raises the line (for `wake`; the interrupt stays masked).
        self.write_reg(FIFO_INT, 0);
        self.write_reg(INT_EN, RSFL);
        self.write_reg(IRQ_CFG, IRQ_EN_HIGH_PUSH_PULL);
        Ok(())
    }

    /// Sends one frame (header included, FCS added by the controller), padded to the minimum
    /// length; waits for room in the TX FIFO. Frames longer than [`MAX_FRAME`] are cut.
    pub fn send(&mut self, frame: &[u8]) {
        let frame = &frame[..frame.len().min(MAX_FRAME)];
        let len = frame.len().max(MIN_FRAME);
        // Command words and data, rounded up to whole words.
        let need = (len as u32).div_ceil(4) * 4 + 8;
        while self.read_reg(TX_FIFO_INF) & 0xFFFF < need {
            core::hint::spin_loop();
        }
        self.write_reg(TX_DATA, TX_FIRST | TX_LAST | len as u32);
        self.write_reg(TX_DATA, len as u32);
        let mut word = [0u8; 4];
        for i in (0..len).step_by(4) {
            for (k, b) in word.iter_mut().enumerate() {
                *b = frame.get(i + k).copied().unwrap_or(0);
            }
            self.write_reg(TX_DATA, u32::from_le_bytes(word));
        }
    }

    /// Clears the receive event ([`super::wake`]): the flag and the line's pending bit.
    pub fn clear_rx_event(&mut self) {
        self.write_reg(INT_STS, RSFL);
        super::wake::clear(super::wake::ETHERNET);
    }

    /// True when a received frame is waiting.
    pub fn rx_ready(&self) -> bool {
        (self.read_reg(RX_FIFO_INF) >> 16) & 0xFF != 0
    }

    /// The next received frame (without FCS) into `buf`, if one is waiting; never blocks.
    pub fn try_receive(&mut self, buf: &mut [u8]) -> Option<Result<usize, RxError>> {
        if !self.rx_ready() {
            return None;
        }
        let status = self.read_reg(RX_STATUS);
        let with_fcs = ((status >> 16) & 0x3FFF) as usize;
        let words = with_fcs.div_ceil(4);
        let len = with_fcs.saturating_sub(4);
        let fits = len <= buf.len();
        for w in 0..words {
            let bytes = self.read_reg(RX_DATA).to_le_bytes();
            if fits {
                for (k, &b) in bytes.iter().enumerate() {
                    if let Some(slot) = buf.get_mut(w * 4 + k).filter(|_| w * 4 + k < len) {
                        *slot = b;
                    }
                }
            }
        }
        Some(if status & RX_ERROR != 0 {
            Err(RxError::Damaged)
        } else if !fits {
            Err(RxError::TooLong(len))
        } else {
            Ok(len)
        })
    }
}
