//! The sensor-bus tunnel of the QEMU board: the hub's SPI transactions go to a stride-sim
//! process that runs the simulated parts, one request and one response per transaction; the
//! simulator also owns time (it answers `Now` and hands out ticks).
//!
//! The messages travel in raw Ethernet frames through the board's Ethernet controller (v1 used
//! its second UART, at a QEMU main-loop round per byte): [`ETHERTYPE`], between [`HUB_MAC`] and
//! [`SIM_MAC`], a 2-byte big-endian length, then the messages' wire frames. The hub sends the
//! transactions its 17 nodes are waiting on together, in one frame, and the simulator answers
//! every request of a frame, in order, in one reply.
//!
//! A transaction travels as its operations, not as a byte per clock: a FIFO read is a one-byte
//! write and a read length out, only the bytes read back. The simulator replays the same
//! operations on its bus, in the order they were sent, so the parts see the byte stream a wired
//! bus would carry.

use super::{Channel, EncodeError};
use serde::{Deserialize, Serialize};

/// EtherType of the tunnel's frames when it runs over the board's Ethernet controller (IEEE
/// 802 local experimental EtherType 1).
pub const ETHERTYPE: u16 = 0x88B5;
/// The hub's MAC address on the tunnel (locally administered).
pub const HUB_MAC: [u8; 6] = [0x02, 0x53, 0x54, 0x52, 0x00, 0x01];
/// The simulator's MAC address on the tunnel (locally administered).
pub const SIM_MAC: [u8; 6] = [0x02, 0x53, 0x54, 0x52, 0x00, 0x02];

/// Bytes one write-carrying operation holds (longer writes are split into several).
pub const OP_BYTES: usize = 32;
/// Operations per transaction.
pub const MAX_OPS: usize = 8;
/// Bytes read back per transaction.
pub const MAX_MISO: usize = 192;

/// One SPI operation inside a transaction (embedded-hal's `Operation`, on the wire).
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BusOp {
    /// Clock these bytes out, ignore what comes back.
    Write(heapless::Vec<u8, OP_BYTES>),
    /// Clock this many zero bytes out, return what comes back.
    Read(u16),
    /// Clock these bytes out (then zeros up to `read` bytes), return `read` bytes.
    Transfer(heapless::Vec<u8, OP_BYTES>, u16),
    /// Clock these bytes out and return as many.
    InPlace(heapless::Vec<u8, OP_BYTES>),
    /// Wait inside the transaction (chip select held), ns.
    Delay(u32),
}

/// Hub → simulator.
// The transaction dominates, and without an allocator there is nothing to box it in.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BusRequest {
    /// One transaction with `device` (node × 2, + 1 for the magnetometer).
    Transaction {
        device: u8,
        ops: heapless::Vec<BusOp, MAX_OPS>,
    },
    /// Wait outside any transaction, ns (answered by nothing: the link is ordered).
    Delay(u32),
    /// What time is it? (answered by `Time`)
    Now,
    /// Ready for the next 1 kHz tick (answered by `Tick` or `End`).
    Ready,
}

/// Simulator → hub.
#[allow(clippy::large_enum_variant)] // as above
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum BusResponse {
    /// The transaction went through: the bytes its reads returned, in order.
    Miso(heapless::Vec<u8, MAX_MISO>),
    /// The transaction failed on the bus.
    Failed,
    /// Simulation time, µs.
    Time(u64),
    /// Run the tick of this time, µs.
    Tick(u64),
    /// The run is over: send a last status and stop.
    End,
}

impl Channel for BusRequest {
    const KEY: u16 = super::schema_key(
        "stride bus tunnel v2 hub->sim: Transaction{device u8,ops<=8x{Write bytes<=32|Read u16|\
         Transfer bytes<=32 u16|InPlace bytes<=32|Delay u32}} | Delay u32 | Now | Ready",
    );
    fn encode_body(&self, buf: &mut [u8]) -> Result<usize, EncodeError> {
        super::postcard_body(self, buf)
    }
    fn decode_body(buf: &[u8]) -> Result<Self, postcard::Error> {
        postcard::from_bytes(buf)
    }
}

impl Channel for BusResponse {
    const KEY: u16 = super::schema_key(
        "stride bus tunnel v2 sim->hub: Miso bytes<=192 | Failed | Time u64 | Tick u64 | End",
    );
    fn encode_body(&self, buf: &mut [u8]) -> Result<usize, EncodeError> {
        super::postcard_body(self, buf)
    }
    fn decode_body(buf: &[u8]) -> Result<Self, postcard::Error> {
        postcard::from_bytes(buf)
    }
}
