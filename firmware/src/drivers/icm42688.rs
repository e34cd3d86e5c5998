//! TDK InvenSense ICM-42688-P over SPI: identity, soft reset, FIFO configuration with
//! timestamped 16-byte packets, and FIFO reads in as few transactions as possible.
//!
//! The register map, bit fields and the ±16 g / ±2000 °/s at 1 kHz setting it writes are
//! stride-core's [`stride_core::sensors::icm42688`] (datasheet DS-000347 rev. 1.8, §§ 6, 9,
//! 13–14), the same setting `ImuScale::ICM42688_MMC5983` converts with. How the driver uses
//! them: bursts auto-increment except on FIFO_DATA; INT_STATUS (clear-on-read), FIFO_COUNTH/L
//! and FIFO_DATA are consecutive, so one burst from INT_STATUS reads status, count and FIFO
//! bytes; FIFO packet 3 = header 0x68 (accel, gyro, ODR timestamp), accel and gyro X/Y/Z
//! big-endian, temperature byte, 16-bit timestamp; -32768 marks an invalid sample; after a soft
//! reset the part answers again after 1 ms; PWR_MGMT0, GYRO_CONFIG0, ACCEL_CONFIG0 are
//! consecutive and written in one burst.

use super::{identity_kind, ErrorKind, SensorError, SensorSpi};
use embedded_hal_async::spi::Operation;
use stride_core::sensors::icm42688::reg::{
    DEVICE_CONFIG, FIFO_CONFIG, FIFO_CONFIG1, FIFO_DATA, INTF_CONFIG0, INT_STATUS, PWR_MGMT0,
    SIGNAL_PATH_RESET, TMST_CONFIG, WHO_AM_I,
};
use stride_core::sensors::icm42688::{
    self as map, reg, HEADER_PACKET3, INT_FIFO_FULL, PACKET3_ACCEL, PACKET3_GYRO, PACKET3_TEMP,
    PACKET3_TIMESTAMP, SPI_READ as READ,
};

/// WHO_AM_I of the part.
pub const WHO_AM_I_VALUE: u8 = map::WHO_AM_I_VALUE;
/// FIFO capacity in bytes.
pub const FIFO_BYTES: u16 = map::FIFO_BYTES;
/// Bytes of one packet 3.
pub const PACKET_BYTES: usize = map::PACKET3_BYTES;
/// Packets one read takes at most; the rest wait for the next read.
pub const MAX_PACKETS: usize = 8;
/// Scratch bytes a read needs.
pub const SCRATCH_BYTES: usize = HEAD + PACKET_BYTES * MAX_PACKETS;
/// Wait after a soft reset before the part answers, ns (datasheet: 1 ms).
pub const RESET_NS: u32 = map::SOFT_RESET_NS;

/// FIFO_CONFIG: stream-to-FIFO mode.
const FIFO_MODE_STREAM: u8 = map::HUB_FIFO_CONFIG;
/// FIFO_CONFIG1: accelerometer, gyroscope and temperature in the FIFO (packet 3).
const FIFO_PACKET3: u8 = map::HUB_FIFO_CONFIG1;
/// PWR_MGMT0: gyroscope and accelerometer in low-noise mode.
const SENSORS_LOW_NOISE: u8 = map::HUB_PWR_MGMT0;
/// GYRO_CONFIG0: ±2000 °/s at 1 kHz (the range `ImuScale::ICM42688_MMC5983` is computed from).
const GYRO_CONFIG: u8 = map::HUB_GYRO_CONFIG0;
/// ACCEL_CONFIG0: ±16 g at 1 kHz (the range `ImuScale::ICM42688_MMC5983` is computed from).
const ACCEL_CONFIG: u8 = map::HUB_ACCEL_CONFIG0;
/// INTF_CONFIG0: FIFO count and sensor data big-endian, count in bytes.
const INTF_BIG_ENDIAN: u8 = map::HUB_INTF_CONFIG0;
/// TMST_CONFIG: timestamps on, 1 µs resolution, absolute (not delta).
const TMST_1US: u8 = map::HUB_TMST_CONFIG;
// The configuration burst writes PWR_MGMT0 and the two that follow it.
const _: () = assert!(reg::GYRO_CONFIG0 == PWR_MGMT0 + 1 && reg::ACCEL_CONFIG0 == PWR_MGMT0 + 2);
/// The three bytes before FIFO_DATA in a FIFO read burst: status, count high, count low.
const HEAD: usize = map::FIFO_HEAD_BYTES;

/// Errors of the ICM-42688-P driver.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error<E> {
    /// The SPI transfer failed.
    Spi(E),
    /// WHO_AM_I read this instead of 0x47.
    Identity(u8),
    /// A configuration register read back wrong: (register, value read).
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

/// One FIFO packet 3, decoded.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Packet {
    /// Accelerometer counts, X/Y/Z.
    pub acc: [i16; 3],
    /// Gyroscope counts, X/Y/Z.
    pub gyr: [i16; 3],
    /// Temperature byte: °C = t / 2.07 + 25.
    pub temp: i8,
    /// The part's own 16-bit timestamp, µs of its clock.
    pub timestamp: u16,
}

/// What one FIFO read found.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FifoRead {
    /// Valid packets written to the output, oldest first.
    pub packets: usize,
    /// Packets dropped because their header or data were invalid.
    pub corrupt: u8,
    /// The FIFO had overflowed: its content is not contiguous; flush it.
    pub overflow: bool,
    /// Bytes the FIFO held at the read.
    pub count: u16,
}

/// The driver.
pub struct Icm42688<S> {
    spi: S,
}

impl<S: SensorSpi> Icm42688<S> {
    /// The driver on its SPI device.
    pub fn new(spi: S) -> Self {
        Icm42688 { spi }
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
        self.read(WHO_AM_I, &mut id).await?;
        if id[0] != WHO_AM_I_VALUE {
            return Err(Error::Identity(id[0]));
        }
        Ok(())
    }

    /// Starts a soft reset; the part answers again after [`RESET_NS`].
    pub async fn soft_reset(&mut self) -> Result<(), Error<S::Error>> {
        self.write(DEVICE_CONFIG, map::SOFT_RESET_CONFIG).await
    }

    /// After a reset: checks the identity, sets the FIFO to timestamped packets in stream mode,
    /// ±16 g / ±2000 °/s at 1 kHz, and switches both sensors on; reads the settings back.
    pub async fn configure(&mut self) -> Result<(), Error<S::Error>> {
        self.probe().await?;
        self.write(INTF_CONFIG0, INTF_BIG_ENDIAN).await?;
        self.write(TMST_CONFIG, TMST_1US).await?;
        self.write(FIFO_CONFIG1, FIFO_PACKET3).await?;
        self.write(FIFO_CONFIG, FIFO_MODE_STREAM).await?;
        // GYRO_CONFIG0 and ACCEL_CONFIG0 follow PWR_MGMT0: one burst sets all three, the
        // sensors last within it (0x4E is written first but the part samples from the next
        // ODR tick, with the ranges set by then).
        self.spi
            .write(&[PWR_MGMT0, SENSORS_LOW_NOISE, GYRO_CONFIG, ACCEL_CONFIG])
            .await
            .map_err(Error::Spi)?;
        let mut back = [0u8; 3];
        self.read(PWR_MGMT0, &mut back).await?;
        for (i, (&got, want)) in back
            .iter()
            .zip([SENSORS_LOW_NOISE, GYRO_CONFIG, ACCEL_CONFIG])
            .enumerate()
        {
            if got != want {
                return Err(Error::Config(PWR_MGMT0 + i as u8, got));
            }
        }
        let mut fifo = [0u8];
        self.read(FIFO_CONFIG1, &mut fifo).await?;
        if fifo[0] != FIFO_PACKET3 {
            return Err(Error::Config(FIFO_CONFIG1, fifo[0]));
        }
        Ok(())
    }

    /// Empties the FIFO (after an overflow).
    pub async fn flush_fifo(&mut self) -> Result<(), Error<S::Error>> {
        self.write(SIGNAL_PATH_RESET, map::FIFO_FLUSH).await
    }

    /// Reads status, count and up to `out.len()` packets: one transaction when at most one
    /// packet is waiting (it is read speculatively with the count), two otherwise.
    pub async fn read_fifo(
        &mut self,
        scratch: &mut [u8; SCRATCH_BYTES],
        out: &mut [Packet],
    ) -> Result<FifoRead, Error<S::Error>> {
        self.read(INT_STATUS, &mut scratch[..HEAD + PACKET_BYTES])
            .await?;
        let (read, waiting) = match fifo_head(scratch, out.len()) {
            Head::Done(read) => return Ok(read),
            Head::Packets(read, waiting) => (read, waiting),
        };
        if waiting > 1 {
            self.read(
                FIFO_DATA,
                &mut scratch[HEAD + PACKET_BYTES..HEAD + PACKET_BYTES * waiting],
            )
            .await?;
        }
        Ok(fifo_packets(scratch, waiting, out, read))
    }

    /// [`Icm42688::read_fifo`] done at once, on a device that can (`S::IMMEDIATE`); else `None`.
    pub fn read_fifo_now(
        &mut self,
        scratch: &mut [u8; SCRATCH_BYTES],
        out: &mut [Packet],
    ) -> Option<Result<FifoRead, Error<S::Error>>> {
        let mut read_now = |reg: u8, buf: &mut [u8]| {
            self.spi
                .transaction_now(&mut [Operation::Write(&[READ | reg]), Operation::Read(buf)])
                .map(|r| r.map_err(Error::Spi))
        };
        if let Err(e) = read_now(INT_STATUS, &mut scratch[..HEAD + PACKET_BYTES])? {
            return Some(Err(e));
        }
        let (read, waiting) = match fifo_head(scratch, out.len()) {
            Head::Done(read) => return Some(Ok(read)),
            Head::Packets(read, waiting) => (read, waiting),
        };
        if waiting > 1 {
            let rest = &mut scratch[HEAD + PACKET_BYTES..HEAD + PACKET_BYTES * waiting];
            if let Err(e) = read_now(FIFO_DATA, rest)? {
                return Some(Err(e));
            }
        }
        Some(Ok(fifo_packets(scratch, waiting, out, read)))
    }
}

/// What the first transfer of a FIFO read (status, count, the first packet) says.
enum Head {
    /// Nothing more to read: overflow, or no packet.
    Done(FifoRead),
    /// This many packets (≥ 1) to parse, the first already in the scratch.
    Packets(FifoRead, usize),
}

fn fifo_head(scratch: &[u8; SCRATCH_BYTES], room: usize) -> Head {
    let status = scratch[0];
    let count = u16::from_be_bytes([scratch[1], scratch[2]]);
    let mut read = FifoRead {
        count,
        ..FifoRead::default()
    };
    if status & INT_FIFO_FULL != 0 || count >= FIFO_BYTES {
        read.overflow = true;
        return Head::Done(read);
    }
    let waiting = (usize::from(count) / PACKET_BYTES)
        .min(MAX_PACKETS)
        .min(room);
    if waiting == 0 {
        Head::Done(read)
    } else {
        Head::Packets(read, waiting)
    }
}

/// The `waiting` packets in the scratch into `out`; corrupt ones counted.
fn fifo_packets(
    scratch: &[u8; SCRATCH_BYTES],
    waiting: usize,
    out: &mut [Packet],
    mut read: FifoRead,
) -> FifoRead {
    let (packets, _) = scratch[HEAD..].as_chunks::<PACKET_BYTES>();
    for p in packets.iter().take(waiting) {
        match parse(p) {
            Some(packet) => {
                if let Some(slot) = out.get_mut(read.packets) {
                    *slot = packet;
                    read.packets += 1;
                }
            }
            None => read.corrupt = read.corrupt.saturating_add(1),
        }
    }
    read
}

/// [`map::INVALID_COUNT`] in both halves of a word.
const INVALID_PAIR: u32 = (map::INVALID_COUNT as u16 as u32) * 0x0001_0001;

/// A packet 3, if its header is and its data are valid.
fn parse(p: &[u8; PACKET_BYTES]) -> Option<Packet> {
    if p[0] != HEADER_PACKET3 {
        return None;
    }
    // The six big-endian counts as three words: a load and a byte reverse each on the hub.
    let word = |i: usize| u32::from_be_bytes([p[i], p[i + 1], p[i + 2], p[i + 3]]);
    let (a, g, x) = (
        word(PACKET3_ACCEL),
        word(PACKET3_ACCEL + 4),
        word(PACKET3_GYRO + 2),
    );
    let (hi, lo) = (|w: u32| (w >> 16) as i16, |w: u32| w as i16);
    // −32768 (0x8000) in any count marks invalid data: a half-word that is zero once 0x8000 is
    // taken off (the zero-lane test, no branch per count).
    let zero_half = |w: u32| {
        let v = w ^ INVALID_PAIR;
        v.wrapping_sub(0x0001_0001) & !v & 0x8000_8000 != 0
    };
    if zero_half(a) | zero_half(g) | zero_half(x) {
        return None;
    }
    Some(Packet {
        acc: [hi(a), lo(a), hi(g)],
        gyr: [lo(g), hi(x), lo(x)],
        temp: p[PACKET3_TEMP] as i8,
        timestamp: u16::from_be_bytes([p[PACKET3_TIMESTAMP], p[PACKET3_TIMESTAMP + 1]]),
    })
}
