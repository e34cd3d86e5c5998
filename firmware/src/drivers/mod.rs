//! Sensor drivers over embedded-hal-async 1.0 `SpiDevice`, written for this hub.
//!
//! Async so that the sampler can have all 17 nodes' transfers under way at once and a board
//! can run them as it is able: several buses side by side with DMA, or the QEMU board's tunnel,
//! which carries every transfer the nodes are waiting on in one message. A board whose
//! transfers complete at once (a blocking bus, the simulator in process) wraps its blocking
//! `SpiDevice`s in [`Blocking`].
//!
//! Each driver has its own error type; [`SensorError::kind`] maps it to the shared
//! [`ErrorKind`], as embedded-hal does for its bus errors, so the health monitor treats every
//! part alike.

pub mod icm42688;
pub mod mmc5983;

use embedded_hal::spi::{ErrorType, Operation};

/// A blocking embedded-hal `SpiDevice` as an async one whose transfers are done when first
/// polled: the async drivers on a blocking bus, in the same order as blocking drivers would
/// issue them.
#[derive(Debug)]
pub struct Blocking<S>(pub S);

impl<S: ErrorType> ErrorType for Blocking<S> {
    type Error = S::Error;
}

/// An SPI device as the sensor drivers take it: async, and for a device whose transfers finish
/// when issued ([`Blocking`]) also synchronous. The sampler's per-tick reads then skip the
/// futures, which cost the hub a few hundred instructions per node and tick.
pub trait SensorSpi: embedded_hal_async::spi::SpiDevice {
    /// [`SensorSpi::transaction_now`] always does the transaction.
    const IMMEDIATE: bool;
    /// The transaction, done before returning, if the device can (`IMMEDIATE`); else `None`
    /// and nothing is done.
    fn transaction_now(&mut self, ops: &mut [Operation<'_, u8>])
        -> Option<Result<(), Self::Error>>;
}

impl<S: embedded_hal::spi::SpiDevice> SensorSpi for Blocking<S> {
    const IMMEDIATE: bool = true;
    fn transaction_now(&mut self, ops: &mut [Operation<'_, u8>]) -> Option<Result<(), S::Error>> {
        Some(self.0.transaction(ops))
    }
}

impl<S: embedded_hal::spi::SpiDevice> embedded_hal_async::spi::SpiDevice for Blocking<S> {
    async fn transaction(&mut self, operations: &mut [Operation<'_, u8>]) -> Result<(), S::Error> {
        self.0.transaction(operations)
    }

    // The blocking device's own, one level of future less than the provided ones.
    async fn read(&mut self, words: &mut [u8]) -> Result<(), S::Error> {
        self.0.read(words)
    }

    async fn write(&mut self, words: &[u8]) -> Result<(), S::Error> {
        self.0.write(words)
    }
}

/// What kind of failure a driver error is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ErrorKind {
    /// The SPI transfer itself failed.
    Bus,
    /// Nothing answers: the identity register reads 0x00 or 0xFF (unplugged, open line).
    NoDevice,
    /// Something answers with the wrong identity (a different part fitted).
    WrongDevice,
    /// The part did not take its configuration (read back differs).
    NotConfigured,
}

/// A driver error that can say what kind it is.
pub trait SensorError: core::fmt::Debug {
    /// The shared kind of this error.
    fn kind(&self) -> ErrorKind;
}

/// The kind an identity byte means when it is not the expected one.
pub(crate) fn identity_kind(id: u8) -> ErrorKind {
    match id {
        0x00 | 0xFF => ErrorKind::NoDevice,
        _ => ErrorKind::WrongDevice,
    }
}
