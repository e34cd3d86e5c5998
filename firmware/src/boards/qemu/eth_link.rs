//! The bus tunnel's byte stream carried in raw Ethernet frames: what is written goes out as one
//! frame per [`Write::flush`] (or per full frame), what arrives is read back byte by byte. The
//! tunnel's own framing (COBS, CRC) rides inside, so the link is only a faster pipe than a UART.
//!
//! Frame: destination, source, EtherType [`bus::ETHERTYPE`], payload length (u16 big-endian),
//! payload; shorter frames are padded, which the length field makes harmless.

use super::lan9118::{Lan9118, MAX_FRAME};
use core::convert::Infallible;
use embedded_io::{ErrorType, Read, ReadReady, Write};
use stride_core::protocol::bus;

const HEADER: usize = 16;
/// Payload bytes one frame carries.
pub const PAYLOAD: usize = MAX_FRAME - HEADER;

/// The tunnel's link over the Ethernet controller.
pub struct EthLink {
    eth: Lan9118,
    tx: [u8; MAX_FRAME],
    tx_len: usize,
    rx: [u8; MAX_FRAME],
    rx_pos: usize,
    rx_end: usize,
    /// Frames dropped: damaged, too long, not for this link.
    pub dropped: u32,
    /// Waits for a frame that polling did not end and that slept.
    pub sleeps: u32,
}

impl EthLink {
    /// Clears the receive event, before looking for input and sleeping ([`super::wake`]).
    pub fn clear_rx_event(&mut self) {
        self.eth.clear_rx_event();
    }

    /// The link over `eth`, from [`bus::HUB_MAC`] to [`bus::SIM_MAC`].
    pub fn new(eth: Lan9118) -> Self {
        let mut tx = [0u8; MAX_FRAME];
        tx[..6].copy_from_slice(&bus::SIM_MAC);
        tx[6..12].copy_from_slice(&bus::HUB_MAC);
        tx[12..14].copy_from_slice(&bus::ETHERTYPE.to_be_bytes());
        EthLink {
            eth,
            tx,
            tx_len: 0,
            rx: [0; MAX_FRAME],
            rx_pos: 0,
            rx_end: 0,
            dropped: 0,
            sleeps: 0,
        }
    }

    fn send_frame(&mut self) {
        if self.tx_len == 0 {
            return;
        }
        self.tx[14..16].copy_from_slice(&(self.tx_len as u16).to_be_bytes());
        let n = HEADER + self.tx_len;
        self.eth.send(&self.tx[..n]);
        self.tx_len = 0;
    }

    /// Takes the next frame for this link if one is waiting; true if there are bytes to read.
    fn fill(&mut self) -> bool {
        while self.rx_pos == self.rx_end {
            let n = match self.eth.try_receive(&mut self.rx) {
                None => return false,
                Some(Ok(n)) => n,
                Some(Err(_)) => {
                    self.dropped = self.dropped.wrapping_add(1);
                    continue;
                }
            };
            let ours = n >= HEADER
                && self.rx[..6] == bus::HUB_MAC
                && self.rx[12..14] == bus::ETHERTYPE.to_be_bytes();
            let len = usize::from(u16::from_be_bytes([self.rx[14], self.rx[15]]));
            if !ours || HEADER + len > n {
                self.dropped = self.dropped.wrapping_add(1);
                continue;
            }
            self.rx_pos = HEADER;
            self.rx_end = HEADER + len;
        }
        true
    }
}

impl ErrorType for EthLink {
    type Error = Infallible;
}

impl ReadReady for EthLink {
    fn read_ready(&mut self) -> Result<bool, Infallible> {
        Ok(self.fill())
    }
}

impl Read for EthLink {
    /// Blocks until at least one byte is there, then takes what is waiting, up to `buf.len()`.
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Infallible> {
        if buf.is_empty() {
            return Ok(0);
        }
        // An answer usually comes within the polling; a longer wait sleeps ([`super::wake`]).
        let mut polls = 0u32;
        while !self.fill() {
            polls += 1;
            if polls < super::wake::SPIN_POLLS {
                core::hint::spin_loop();
                continue;
            }
            self.eth.clear_rx_event();
            if self.fill() {
                break;
            }
            self.sleeps = self.sleeps.wrapping_add(1);
            super::wake::sleep(super::wake::bit(super::wake::ETHERNET));
        }
        let n = buf.len().min(self.rx_end - self.rx_pos);
        buf[..n].copy_from_slice(&self.rx[self.rx_pos..self.rx_pos + n]);
        self.rx_pos += n;
        Ok(n)
    }
}

impl Write for EthLink {
    /// Queues the bytes; a full frame goes out at once, the rest at [`Write::flush`].
    fn write(&mut self, buf: &[u8]) -> Result<usize, Infallible> {
        for chunk in buf.chunks(PAYLOAD) {
            if self.tx_len + chunk.len() > PAYLOAD {
                self.send_frame();
            }
            self.tx[HEADER + self.tx_len..HEADER + self.tx_len + chunk.len()]
                .copy_from_slice(chunk);
            self.tx_len += chunk.len();
        }
        Ok(buf.len())
    }

    /// Sends what is queued as one frame.
    fn flush(&mut self) -> Result<(), Infallible> {
        self.send_frame();
        Ok(())
    }
}
