//! TDK InvenSense ICM-42688-P over SPI: identity, soft reset, FIFO configuration with
//! timestamped 16-byte packets, and FIFO reads in as few transactions as possible.
//!
//! Register facts from the datasheet (DS-000347 rev. 1.8, §§ 6, 13–14): SPI read bit 0x80,
//! bursts auto-increment except on FIFO_DATA; WHO_AM_I 0x75 = 0x47; DEVICE_CONFIG 0x11 bit 0
//! soft reset (wait 1 ms); INT_STATUS 0x2D clear-on-read, FIFO_COUNTH/L 0x2E/0x2F and
//! FIFO_DATA 0x30 are consecutive, so one burst from 0x2D reads status, count and FIFO bytes;
//! FIFO packet 3 = header 0x68 (accel, gyro, ODR timestamp), accel and gyro X/Y/Z big-endian,
//! temperature byte, 16-bit timestamp; -32768 marks an invalid sample; PWR_MGMT0 0x4E = 0x0F
//! puts both sensors in low-noise mode (no register write for 200 µs after); GYRO_CONFIG0
//! 0x4F / ACCEL_CONFIG0 0x50 = 0x06: ±2000 °/s / ±16 g at 1 kHz, the scale stride-core's
//! `ImuScale::ICM42688_MMC5983` assumes.

use super::{identity_kind, ErrorKind, SensorError, SensorSpi};
use embedded_hal_async::spi::Operation;

const READ: u8 = 0x80;
const DEVICE_CONFIG: u8 = 0x11;
const FIFO_CONFIG: u8 = 0x16;
const INT_STATUS: u8 = 0x2D;
const FIFO_DATA: u8 = 0x30;
const SIGNAL_PATH_RESET: u8 = 0x4B;
const INTF_CONFIG0: u8 = 0x4C;
const PWR_MGMT0: u8 = 0x4E;
const TMST_CONFIG: u8 = 0x54;
const FIFO_CONFIG1: u8 = 0x5F;
const WHO_AM_I: u8 = 0x75;

/// WHO_AM_I of the part.
pub const WHO_AM_I_VALUE: u8 = 0x47;
/// FIFO capacity in bytes.
pub const FIFO_BYTES: u16 = 2048;
/// Bytes of one packet 3.
pub const PACKET_BYTES: usize = 16;
/// Packets one read takes at most; the rest wait for the next read.
pub const MAX_PACKETS: usize = 8;
/// Scratch bytes a read needs.
pub const SCRATCH_BYTES: usize = 3 + PACKET_BYTES * MAX_PACKETS;
/// Wait after a soft reset before the part answers, ns (datasheet: 1 ms).
pub const RESET_NS: u32 = 1_000_000;

const HEADER_PACKET3: u8 = 0x68;
const INT_FIFO_FULL: u8 = 1 << 1;
/// FIFO_CONFIG: stream-to-FIFO mode.
const FIFO_MODE_STREAM: u8 = 0b01 << 6;
/// FIFO_CONFIG1: accelerometer, gyroscope and temperature in the FIFO (packet 3).
const FIFO_PACKET3: u8 = 0x07;
/// PWR_MGMT0: gyroscope and accelerometer in low-noise mode.
const SENSORS_LOW_NOISE: u8 = 0x0F;
/// GYRO_CONFIG0 and ACCEL_CONFIG0: widest range, 1 kHz.
const FS_WIDEST_1KHZ: u8 = 0x06;
/// INTF_CONFIG0: FIFO count and sensor data big-endian, count in bytes.
const INTF_BIG_ENDIAN: u8 = 0x30;
/// TMST_CONFIG: timestamps on, 1 µs resolution, absolute (not delta).
const TMST_1US: u8 = 0x21;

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
        self.write(DEVICE_CONFIG, 0x01).await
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
            .write(&[PWR_MGMT0, SENSORS_LOW_NOISE, FS_WIDEST_1KHZ, FS_WIDEST_1KHZ])
            .await
            .map_err(Error::Spi)?;
        let mut back = [0u8; 3];
        self.read(PWR_MGMT0, &mut back).await?;
        for (i, (&got, want)) in back
            .iter()
            .zip([SENSORS_LOW_NOISE, FS_WIDEST_1KHZ, FS_WIDEST_1KHZ])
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
        self.write(SIGNAL_PATH_RESET, 1 << 1).await
    }

    /// Reads status, count and up to `out.len()` packets: one transaction when at most one
    /// packet is waiting (it is read speculatively with the count), two otherwise.
    pub async fn read_fifo(
        &mut self,
        scratch: &mut [u8; SCRATCH_BYTES],
        out: &mut [Packet],
    ) -> Result<FifoRead, Error<S::Error>> {
        self.read(INT_STATUS, &mut scratch[..3 + PACKET_BYTES])
            .await?;
        let (read, waiting) = match fifo_head(scratch, out.len()) {
            Head::Done(read) => return Ok(read),
            Head::Packets(read, waiting) => (read, waiting),
        };
        if waiting > 1 {
            self.read(
                FIFO_DATA,
                &mut scratch[3 + PACKET_BYTES..3 + PACKET_BYTES * waiting],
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
        if let Err(e) = read_now(INT_STATUS, &mut scratch[..3 + PACKET_BYTES])? {
            return Some(Err(e));
        }
        let (read, waiting) = match fifo_head(scratch, out.len()) {
            Head::Done(read) => return Some(Ok(read)),
            Head::Packets(read, waiting) => (read, waiting),
        };
        if waiting > 1 {
            let rest = &mut scratch[3 + PACKET_BYTES..3 + PACKET_BYTES * waiting];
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
    let (packets, _) = scratch[3..].as_chunks::<PACKET_BYTES>();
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

/// A packet 3, if its header is and its data are valid.
fn parse(p: &[u8; PACKET_BYTES]) -> Option<Packet> {
    if p[0] != HEADER_PACKET3 {
        return None;
    }
    // The six big-endian counts as three words: a load and a byte reverse each on the hub.
    let word = |i: usize| u32::from_be_bytes([p[i], p[i + 1], p[i + 2], p[i + 3]]);
    let (a, g, x) = (word(1), word(5), word(9));
    let (hi, lo) = (|w: u32| (w >> 16) as i16, |w: u32| w as i16);
    // −32768 (0x8000) in any count marks invalid data: a half-word that is zero once 0x8000 is
    // taken off (the zero-lane test, no branch per count).
    let zero_half = |w: u32| {
        let v = w ^ 0x8000_8000;
        v.wrapping_sub(0x0001_0001) & !v & 0x8000_8000 != 0
    };
    if zero_half(a) | zero_half(g) | zero_half(x) {
        return None;
    }
    Some(Packet {
        acc: [hi(a), lo(a), hi(g)],
        gyr: [lo(g), hi(x), lo(x)],
        temp: p[13] as i8,
        timestamp: u16::from_be_bytes([p[14], p[15]]),
    })
}
