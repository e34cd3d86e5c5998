//! The simulator's sensor link: sample sets from a stride-sim process to the hub under QEMU,
//! over the second UART, framed like the protocol but with a schema key of its own.

use super::{Channel, EncodeError};
use crate::imu::SampleSet;
use serde::{Deserialize, Serialize};

/// stride-sim → hub (QEMU board only).
#[allow(clippy::large_enum_variant)] // no allocator to box the sample set in
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum LinkMessage {
    /// The readings of all nodes at one tick.
    Samples(SampleSet),
    /// No more samples: the hub sends a last `Status` and stops.
    End,
}

impl Channel for LinkMessage {
    const KEY: u16 = super::schema_key(
        "stride sim link v1: Samples{t u64,present u32,17x{acc 3xi16,gyr 3xi16,mag option 3xu16}} | End",
    );
    fn encode_body(&self, buf: &mut [u8]) -> Result<usize, EncodeError> {
        super::postcard_body(self, buf)
    }
    fn decode_body(buf: &[u8]) -> Result<Self, postcard::Error> {
        postcard::from_bytes(buf)
    }
}
