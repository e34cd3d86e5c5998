//! The QEMU board's sensor bus: every SPI transaction goes over the link to the stride-sim process
//! that runs the simulated parts ([`stride_core::protocol::bus`]), one request and one response
//! each; the simulator also owns time (`Now`, `Tick`).
//!
//! Generic over an `embedded-io` port, so host tests can run it over buffers.

use core::cell::RefCell;
use embedded_hal::delay::DelayNs;
use embedded_hal::spi::{Operation, SpiDevice};
use embedded_io::{Read, ReadReady, Write};
use stride_core::protocol::bus::{BusOp, BusRequest, BusResponse, MAX_OPS, OP_BYTES};
use stride_core::protocol::{encode, Decoder, MAX_WIRE};

/// A tunnelled transaction that failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TunnelError {
    /// The simulated bus reports a failed transfer.
    Bus,
    /// The transaction has more operations than a request carries.
    TooLarge,
    /// The link delivered something other than this transaction's answer.
    Link,
}

impl embedded_hal::spi::Error for TunnelError {
    fn kind(&self) -> embedded_hal::spi::ErrorKind {
        embedded_hal::spi::ErrorKind::Other
    }
}

/// The link to the simulator.
pub struct Tunnel<P> {
    port: P,
    decoder: Decoder<BusResponse>,
    seq: u32,
    /// Responses that were not what a request waited for, or did not decode.
    pub link_errors: u32,
    /// Transactions tunnelled.
    pub transactions: u32,
}

impl<P: Read + ReadReady + Write> Tunnel<P> {
    /// The tunnel over `port`.
    pub fn new(port: P) -> Self {
        Tunnel {
            port,
            decoder: Decoder::new(),
            seq: 0,
            link_errors: 0,
            transactions: 0,
        }
    }

    /// The port the tunnel runs over.
    pub fn port(&self) -> &P {
        &self.port
    }

    /// Sends a request (a port error counts as a link error: the answer will not come).
    pub fn send(&mut self, req: &BusRequest) {
        let mut wire = [0u8; MAX_WIRE];
        match encode(req, self.seq, &mut wire) {
            Ok(n) => {
                self.seq = self.seq.wrapping_add(1);
                if self.port.write_all(&wire[..n]).is_err() || self.port.flush().is_err() {
                    self.link_errors = self.link_errors.wrapping_add(1);
                }
            }
            Err(_) => self.link_errors = self.link_errors.wrapping_add(1),
        }
    }

    /// A response if one has fully arrived; never blocks.
    pub fn try_receive(&mut self) -> Option<BusResponse> {
        loop {
            match self.port.read_ready() {
                Ok(true) => {}
                _ => return None,
            }
            let mut b = [0u8];
            match self.port.read(&mut b) {
                Ok(1) => {}
                _ => return None,
            }
            match self.decoder.feed(b[0]) {
                None => {}
                Some(Ok(r)) => return Some(r.msg),
                Some(Err(_)) => self.link_errors = self.link_errors.wrapping_add(1),
            }
        }
    }

    /// Waits for the next response.
    pub fn receive(&mut self) -> BusResponse {
        loop {
            if let Some(r) = self.try_receive() {
                return r;
            }
        }
    }

    /// The simulator's time, µs.
    pub fn now_us(&mut self) -> u64 {
        self.send(&BusRequest::Now);
        loop {
            match self.receive() {
                BusResponse::Time(t) => return t,
                _ => self.link_errors = self.link_errors.wrapping_add(1),
            }
        }
    }
}

/// One part on the tunnelled bus.
pub struct TunnelDevice<'a, P> {
    tunnel: &'a RefCell<Tunnel<P>>,
    device: u8,
}

impl<'a, P> TunnelDevice<'a, P> {
    /// Node `node`'s IMU (`mag` false) or magnetometer.
    pub fn new(tunnel: &'a RefCell<Tunnel<P>>, node: usize, mag: bool) -> Self {
        TunnelDevice {
            tunnel,
            device: (node * 2 + usize::from(mag)) as u8,
        }
    }
}

impl<P> embedded_hal::spi::ErrorType for TunnelDevice<'_, P> {
    type Error = TunnelError;
}

fn chunk(bytes: &[u8]) -> heapless::Vec<u8, OP_BYTES> {
    let mut v = heapless::Vec::new();
    // Callers pass at most OP_BYTES.
    let _ = v.extend_from_slice(&bytes[..bytes.len().min(OP_BYTES)]);
    v
}

impl<P: Read + ReadReady + Write> SpiDevice<u8> for TunnelDevice<'_, P> {
    fn transaction(&mut self, operations: &mut [Operation<'_, u8>]) -> Result<(), TunnelError> {
        let mut ops = heapless::Vec::<BusOp, MAX_OPS>::new();
        let mut push = |op| ops.push(op).map_err(|_| TunnelError::TooLarge);
        for op in operations.iter() {
            match op {
                Operation::Write(w) => {
                    for c in w.chunks(OP_BYTES) {
                        push(BusOp::Write(chunk(c)))?;
                    }
                }
                Operation::Read(r) => push(BusOp::Read(r.len() as u16))?,
                Operation::Transfer(r, w) => {
                    if w.len() > OP_BYTES {
                        return Err(TunnelError::TooLarge);
                    }
                    push(BusOp::Transfer(chunk(w), r.len() as u16))?;
                }
                Operation::TransferInPlace(b) => {
                    for c in b.chunks(OP_BYTES) {
                        push(BusOp::InPlace(chunk(c)))?;
                    }
                }
                Operation::DelayNs(ns) => push(BusOp::Delay(*ns))?,
            }
        }
        let mut t = self.tunnel.borrow_mut();
        t.transactions = t.transactions.wrapping_add(1);
        t.send(&BusRequest::Transaction {
            device: self.device,
            ops,
        });
        let miso = match t.receive() {
            BusResponse::Miso(m) => m,
            BusResponse::Failed => return Err(TunnelError::Bus),
            _ => {
                t.link_errors = t.link_errors.wrapping_add(1);
                return Err(TunnelError::Link);
            }
        };
        let mut at = 0;
        for op in operations.iter_mut() {
            let dst: &mut [u8] = match op {
                Operation::Read(r) => r,
                Operation::Transfer(r, _) => r,
                Operation::TransferInPlace(b) => b,
                _ => continue,
            };
            let Some(src) = miso.get(at..at + dst.len()) else {
                t.link_errors = t.link_errors.wrapping_add(1);
                return Err(TunnelError::Link);
            };
            dst.copy_from_slice(src);
            at += dst.len();
        }
        Ok(())
    }
}

/// Delays outside transactions: the simulator's clock moves on.
pub struct TunnelDelay<'a, P>(pub &'a RefCell<Tunnel<P>>);

impl<P: Read + ReadReady + Write> DelayNs for TunnelDelay<'_, P> {
    fn delay_ns(&mut self, ns: u32) {
        self.0.borrow_mut().send(&BusRequest::Delay(ns));
    }
}
