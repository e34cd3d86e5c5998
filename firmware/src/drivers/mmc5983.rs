//! MEMSIC MMC5983MA magnetometer over SPI: identity, software reset, continuous measurement
//! at 100 Hz with automatic set/reset, and polled 18-bit readout.
//!
//! The register map, bit fields and the 100 Hz setting it writes are stride-core's
//! [`stride_core::sensors::mmc5983`] (datasheet MMC5983MA rev. A). How the driver uses them:
//! bursts auto-increment, so one read from Xout0 takes the three axes' 18-bit offset-binary
//! codes (null field 131072, 16384 counts/G) through XYZout2; Status bit 0 Meas_M_Done is
//! cleared by writing 1; Internal Control 1 bit 7 SW_RST (10 ms); Internal Control 0 Auto_SR_en,
//! Internal Control 1 bandwidth 100 Hz (8 ms per measurement), Internal Control 2 continuous mode
//! at 100 Hz.

use super::{identity_kind, ErrorKind, SensorError, SensorSpi};
use embedded_hal_async::spi::Operation;
use stride_core::sensors::mmc5983::reg::{CONTROL0, CONTROL1, CONTROL2, PRODUCT_ID, STATUS, XOUT0};
use stride_core::sensors::mmc5983::{
    self as map, MEAS_M_DONE, OUT0_SHIFT, OUT1_SHIFT, SHIFT_18_TO_16, SPI_READ as READ, SW_RST,
    XYZOUT2_MASK, XYZOUT2_SHIFT, XYZ_BYTES,
};

/// The product ID of the part.
pub const PRODUCT_ID_VALUE: u8 = map::PRODUCT_ID_VALUE;
/// Wait after a software reset, ns (datasheet: 10 ms).
pub const RESET_NS: u32 = map::SW_RESET_NS;
/// Automatic set/reset.
const AUTO_SR: u8 = map::HUB_CONTROL0;
/// Bandwidth 100 Hz (8 ms measurements).
const BW_100HZ: u8 = map::HUB_CONTROL1;
/// Continuous mode at 100 Hz.
const CONTINUOUS_100HZ: u8 = map::HUB_CONTROL2;

/// Errors of the MMC5983MA driver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error<E> {
    /// The SPI transfer failed.
    Spi(E),
    /// The product ID read this instead of 0x30.
    Identity(u8),
    /// A control register read back wrong: (register, value read).
    Config(u8, u8),
}

impl<E: core::fmt::Debug> SensorError for Error<E> {
    fn kind(&self) -> ErrorKind {
        match self {
            Error::Spi(_) => ErrorKind::Bus,
            Error::Identity(id) => identity_kind(*id),
            Error::Config(..) => ErrorKind::NotConfigured,
        }
    }
}

/// What a poll gives: a new measurement (16-bit counts per axis) or none yet.
pub type Poll<E> = Result<Option<[u16; 3]>, Error<E>>;

/// The driver.
pub struct Mmc5983<S> {
    spi: S,
}

impl<S: SensorSpi> Mmc5983<S> {
    /// The driver on its SPI device.
    pub fn new(spi: S) -> Self {
        Mmc5983 { spi }
    }

    async fn write(&mut self, reg: u8, value: u8) -> Result<(), Error<S::Error>> {
        self.spi.write(&[reg, value]).await.map_err(Error::Spi)
    }

    async fn read(&mut self, reg: u8, out: &mut [u8]) -> Result<(), Error<S::Error>> {
        self.spi
            .transaction(&mut [Operation::Write(&[READ | reg]), Operation::Read(out)])
            .await
            .map_err(Error::Spi)
    }

    /// Checks the identity.
    pub async fn probe(&mut self) -> Result<(), Error<S::Error>> {
        let mut id = [0u8];
        self.read(PRODUCT_ID, &mut id).await?;
        if id[0] != PRODUCT_ID_VALUE {
            return Err(Error::Identity(id[0]));
        }
        Ok(())
    }

    /// Starts a software reset; the part answers again after [`RESET_NS`].
    pub async fn soft_reset(&mut self) -> Result<(), Error<S::Error>> {
        self.write(CONTROL1, SW_RST).await
    }

    /// After a reset: 100 Hz bandwidth, automatic set/reset, continuous mode at 100 Hz.
    pub async fn configure(&mut self) -> Result<(), Error<S::Error>> {
        self.probe().await?;
        self.write(CONTROL0, AUTO_SR).await?;
        self.write(CONTROL1, BW_100HZ).await?;
        self.write(CONTROL2, CONTINUOUS_100HZ).await?;
        let mut back = [0u8; 2];
        self.read(CONTROL1, &mut back).await?;
        if back != [BW_100HZ, CONTINUOUS_100HZ] {
            let (reg, got) = if back[0] != BW_100HZ {
                (CONTROL1, back[0])
            } else {
                (CONTROL2, back[1])
            };
            return Err(Error::Config(reg, got));
        }
        Ok(())
    }

    /// A new measurement if one is done, as 16-bit counts (the top 16 of the 18 bits, the
    /// scale of stride-core's `ImuScale::ICM42688_MMC5983`).
    pub async fn poll(&mut self) -> Poll<S::Error> {
        let mut status = [0u8];
        self.read(STATUS, &mut status).await?;
        if status[0] & MEAS_M_DONE == 0 {
            return Ok(None);
        }
        let mut out = [0u8; XYZ_BYTES];
        self.read(XOUT0, &mut out).await?;
        self.write(STATUS, MEAS_M_DONE).await?;
        Ok(Some(counts(&out)))
    }

    /// [`Mmc5983::poll`] done at once, on a device that can (`S::IMMEDIATE`); else `None`.
    pub fn poll_now(&mut self) -> Option<Poll<S::Error>> {
        let mut now = |ops: &mut [Operation<'_, u8>]| {
            self.spi.transaction_now(ops).map(|r| r.map_err(Error::Spi))
        };
        let mut status = [0u8];
        let status_op = &mut [
            Operation::Write(&[READ | STATUS]),
            Operation::Read(&mut status),
        ];
        if let Err(e) = now(status_op)? {
            return Some(Err(e));
        }
        if status[0] & MEAS_M_DONE == 0 {
            return Some(Ok(None));
        }
        let mut out = [0u8; XYZ_BYTES];
        let data_op = &mut [Operation::Write(&[READ | XOUT0]), Operation::Read(&mut out)];
        if let Err(e) = now(data_op)? {
            return Some(Err(e));
        }
        if let Err(e) = now(&mut [Operation::Write(&[STATUS, MEAS_M_DONE])])? {
            return Some(Err(e));
        }
        Some(Ok(Some(counts(&out))))
    }
}

/// The data registers (X, Y, Z high and low bytes, then the two low bits of each) as the top
/// 16 of each axis' 18 bits.
fn counts(out: &[u8; XYZ_BYTES]) -> [u16; 3] {
    let code = |i: usize, shift: u32| {
        (u32::from(out[2 * i]) << OUT0_SHIFT)
            | (u32::from(out[2 * i + 1]) << OUT1_SHIFT)
            | ((u32::from(out[XYZ_BYTES - 1]) >> shift) & u32::from(XYZOUT2_MASK))
    };
    let [x, y, z] = XYZOUT2_SHIFT;
    [code(0, x), code(1, y), code(2, z)].map(|c| (c >> SHIFT_18_TO_16) as u16)
}
