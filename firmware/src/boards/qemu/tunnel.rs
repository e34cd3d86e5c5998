//! The QEMU board's sensor bus: every SPI transaction goes over the link to the stride-sim process
//! that runs the simulated parts ([`stride_core::protocol::bus`]), one request and one response
//! each; the simulator also owns time (`Now`, `Tick`).
//!
//! Transactions are queued, not sent one by one: while the sampler's nodes run side by side
//! ([`crate::transfers`]) each node's next transaction waits in the link's buffer, and when all
//! nodes wait, [`Tunnel::progress`] sends them together (one Ethernet frame) and takes the
//! answers in order. A round trip costs the same for one transaction or seventeen, so a tick
//! takes one or a few instead of one per transaction. The simulator still runs each
//! transaction as the driver issued it, in the order sent.
//!
//! Generic over an `embedded-io` port, so host tests can run it over buffers.

use core::cell::RefCell;
use core::task::Poll;
use embedded_hal::delay::DelayNs;
use embedded_hal::spi::Operation;
use embedded_io::{Read, ReadReady, Write};
use stride_core::body::SEGMENT_COUNT;
use stride_core::protocol::bus::{BusOp, BusRequest, BusResponse, MAX_OPS, OP_BYTES};
use stride_core::protocol::{encode, Decoder, MAX_WIRE};

use crate::transfers::Progress;

/// A tunnelled transaction that failed.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TunnelError {
    /// The simulated bus reports a failed transfer.
    Bus,
    /// The transaction has more operations than a request carries.
    TooLarge,
    /// The link delivered something other than this transaction's answer.
    Link,
    /// More transactions waiting than the tunnel holds (more than one per part).
    Busy,
}

/// Transactions that can wait at once: one per part.
const SLOTS: usize = 2 * SEGMENT_COUNT;

/// Where a queued transaction is.
#[allow(clippy::large_enum_variant)] // a fixed table of them; nothing to box into
enum Slot {
    Free,
    /// Sent (in the port's buffer), not yet answered.
    Waiting,
    Answered(BusResponse),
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
    slots: [Slot; SLOTS],
    /// The slots of the transactions sent and not yet answered, in the order sent.
    waiting: heapless::Vec<u8, SLOTS>,
    /// Responses that were not what a request waited for, or did not decode.
    pub link_errors: u32,
    /// Transactions tunnelled.
    pub transactions: u32,
    /// Round trips that carried transactions (each one message out, the answers back).
    pub rounds: u32,
}

impl<P: Read + ReadReady + Write> Tunnel<P> {
    /// The tunnel over `port`.
    pub fn new(port: P) -> Self {
        Tunnel {
            port,
            decoder: Decoder::new(),
            seq: 0,
            slots: core::array::from_fn(|_| Slot::Free),
            waiting: heapless::Vec::new(),
            link_errors: 0,
            transactions: 0,
            rounds: 0,
        }
    }

    /// The port the tunnel runs over.
    pub fn port(&self) -> &P {
        &self.port
    }

    /// The port, given back.
    pub fn into_port(self) -> P {
        self.port
    }

    /// The port, mutable (e.g. to clear its receive event).
    pub fn port_mut(&mut self) -> &mut P {
        &mut self.port
    }

    /// Puts a request in the port's buffer (a port error counts as a link error: the answer
    /// will not come).
    fn write(&mut self, req: &BusRequest) {
        let mut wire = [0u8; MAX_WIRE];
        match encode(req, self.seq, &mut wire) {
            Ok(n) => {
                self.seq = self.seq.wrapping_add(1);
                if self.port.write_all(&wire[..n]).is_err() {
                    self.link_errors = self.link_errors.wrapping_add(1);
                }
            }
            Err(_) => self.link_errors = self.link_errors.wrapping_add(1),
        }
    }

    /// Sends a request now, after the answers to any queued transactions (which would
    /// otherwise come first and be taken for its own).
    pub fn send(&mut self, req: &BusRequest) {
        self.progress();
        self.write(req);
        if self.port.flush().is_err() {
            self.link_errors = self.link_errors.wrapping_add(1);
        }
    }

    /// Queues a transaction with `device`; its answer is there for [`Tunnel::take`] after the
    /// next [`Tunnel::progress`]. Returns its slot.
    pub fn queue(
        &mut self,
        device: u8,
        ops: heapless::Vec<BusOp, MAX_OPS>,
    ) -> Result<usize, TunnelError> {
        let slot = self
            .slots
            .iter()
            .position(|s| matches!(s, Slot::Free))
            .ok_or(TunnelError::Busy)?;
        self.waiting
            .push(slot as u8)
            .map_err(|_| TunnelError::Busy)?;
        self.slots[slot] = Slot::Waiting;
        self.transactions = self.transactions.wrapping_add(1);
        self.write(&BusRequest::Transaction { device, ops });
        Ok(slot)
    }

    /// The answer to the transaction in `slot`, once it has come (the slot is free again).
    pub fn take(&mut self, slot: usize) -> Option<BusResponse> {
        match self.slots.get_mut(slot)? {
            s @ Slot::Answered(_) => match core::mem::replace(s, Slot::Free) {
                Slot::Answered(r) => Some(r),
                _ => None,
            },
            _ => None,
        }
    }

    /// Sends the queued transactions in one go and waits for their answers; false if none was
    /// queued.
    pub fn progress(&mut self) -> bool {
        if self.waiting.is_empty() {
            return false;
        }
        if self.port.flush().is_err() {
            self.link_errors = self.link_errors.wrapping_add(1);
        }
        self.rounds = self.rounds.wrapping_add(1);
        let waiting = core::mem::take(&mut self.waiting);
        for &slot in &waiting {
            let r = self.receive();
            self.slots[usize::from(slot)] = Slot::Answered(r);
        }
        true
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

    /// Waits for the next response (the port decides how: [`super::EthLink`] polls a while,
    /// then sleeps).
    pub fn receive(&mut self) -> BusResponse {
        loop {
            let mut b = [0u8];
            if !matches!(self.port.read(&mut b), Ok(1)) {
                continue;
            }
            match self.decoder.feed(b[0]) {
                None => {}
                Some(Ok(r)) => return r.msg,
                Some(Err(_)) => self.link_errors = self.link_errors.wrapping_add(1),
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

// Transfers wait for the tunnel's round trip: only async.
impl<P: Read + ReadReady + Write> crate::drivers::SensorSpi for TunnelDevice<'_, P> {
    const IMMEDIATE: bool = false;
    fn transaction_now(&mut self, _: &mut [Operation<'_, u8>]) -> Option<Result<(), TunnelError>> {
        None
    }
}

impl<P: Read + ReadReady + Write> embedded_hal_async::spi::SpiDevice<u8> for TunnelDevice<'_, P> {
    /// Queues the transaction and waits until [`Tunnel::progress`] has brought its answer.
    async fn transaction(
        &mut self,
        operations: &mut [Operation<'_, u8>],
    ) -> Result<(), TunnelError> {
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
        let slot = self.tunnel.borrow_mut().queue(self.device, ops)?;
        let reply = core::future::poll_fn(|_| match self.tunnel.borrow_mut().take(slot) {
            Some(r) => Poll::Ready(r),
            None => Poll::Pending,
        })
        .await;
        let mut t = self.tunnel.borrow_mut();
        let miso = match reply {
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

/// The board's [`Progress`]: sends the transactions the nodes wait on.
pub struct TunnelProgress<'a, P>(pub &'a RefCell<Tunnel<P>>);

impl<P: Read + ReadReady + Write> Progress for TunnelProgress<'_, P> {
    fn progress(&mut self) -> bool {
        self.0.borrow_mut().progress()
    }
}

/// Delays outside transactions: the simulator's clock moves on.
pub struct TunnelDelay<'a, P>(pub &'a RefCell<Tunnel<P>>);

impl<P: Read + ReadReady + Write> DelayNs for TunnelDelay<'_, P> {
    fn delay_ns(&mut self, ns: u32) {
        self.0.borrow_mut().send(&BusRequest::Delay(ns));
    }
}
