//! TDK InvenSense ICM-42688-P: user bank 0 register map, bit fields, FIFO packet 3 layout, reset
//! and start-up times, full-scale ranges with their sensitivities, and the hub's setting.
//!
//! Every fact is from the datasheet, TDK InvenSense ICM-42688-P DS-000347 rev. 1.8: the SPI
//! protocol (§ 9), the FIFO and its packets (§ 6), the user bank 0 register map and descriptions
//! (§§ 13–14), sensitivities and start-up times (Tables 1 and 2). The hub's setting
//! ([`HUB_ACCEL_FS`], [`HUB_GYRO_FS`], [`HUB_ODR`] and the register values built from them) is
//! what the firmware's driver writes and what
//! [`ImuScale::ICM42688_MMC5983`](crate::imu::ImuScale::ICM42688_MMC5983) converts with.

use crate::imu::STANDARD_GRAVITY;

// ---- SPI (§ 9) ----------------------------------------------------------------------------

/// First byte of an SPI transaction: bit 7 set reads, clear writes. A burst auto-increments the
/// address, except on [`reg::FIFO_DATA`], where it keeps popping the FIFO (§ 9, § 6).
pub const SPI_READ: u8 = 0x80;
/// The register address in the first byte: bits 6:0.
pub const SPI_ADDRESS: u8 = 0x7F;

/// Register addresses in user bank 0 (§ 13, register map; § 14, descriptions).
pub mod reg {
    /// DEVICE_CONFIG: bit 0 soft reset ([`super::SOFT_RESET_CONFIG`]).
    pub const DEVICE_CONFIG: u8 = 0x11;
    /// FIFO_CONFIG: bits 7:6 FIFO mode ([`super::FIFO_MODE_SHIFT`]).
    pub const FIFO_CONFIG: u8 = 0x16;
    /// TEMP_DATA1 (high byte), TEMP_DATA0 follows at 0x1E.
    pub const TEMP_DATA1: u8 = 0x1D;
    /// ACCEL_DATA_X1: the accelerometer's X, Y, Z (high byte first) from here to 0x24.
    pub const ACCEL_DATA_X1: u8 = 0x1F;
    /// GYRO_DATA_X1: the gyroscope's X, Y, Z (high byte first) from here to 0x2A.
    pub const GYRO_DATA_X1: u8 = 0x25;
    /// INT_STATUS, cleared on read ([`super::INT_RESET_DONE`] …).
    pub const INT_STATUS: u8 = 0x2D;
    /// FIFO_COUNTH: FIFO count, high byte (bytes, by INTF_CONFIG0's count setting).
    pub const FIFO_COUNTH: u8 = 0x2E;
    /// FIFO_COUNTL: FIFO count, low byte; reading FIFO_COUNTH latches both.
    pub const FIFO_COUNTL: u8 = 0x2F;
    /// FIFO_DATA: each read pops the FIFO's next byte.
    pub const FIFO_DATA: u8 = 0x30;
    /// SIGNAL_PATH_RESET: bit 1 FIFO flush, bit 2 timestamp strobe.
    pub const SIGNAL_PATH_RESET: u8 = 0x4B;
    /// INTF_CONFIG0: FIFO count and sensor data endianness.
    pub const INTF_CONFIG0: u8 = 0x4C;
    /// INTF_CONFIG1: clock selection and RTC (reset [`super::INTF_CONFIG1_RESET`]).
    pub const INTF_CONFIG1: u8 = 0x4D;
    /// PWR_MGMT0: bits 3:2 gyroscope mode, bits 1:0 accelerometer mode.
    pub const PWR_MGMT0: u8 = 0x4E;
    /// GYRO_CONFIG0: bits 7:5 full scale, bits 3:0 ODR.
    pub const GYRO_CONFIG0: u8 = 0x4F;
    /// ACCEL_CONFIG0: bits 7:5 full scale, bits 3:0 ODR.
    pub const ACCEL_CONFIG0: u8 = 0x50;
    /// TMST_CONFIG: timestamp enable, resolution, delta mode.
    pub const TMST_CONFIG: u8 = 0x54;
    /// FIFO_CONFIG1: which sensors go into the FIFO.
    pub const FIFO_CONFIG1: u8 = 0x5F;
    /// WHO_AM_I: reads [`super::WHO_AM_I_VALUE`].
    pub const WHO_AM_I: u8 = 0x75;
    /// REG_BANK_SEL: bits 2:0 the register bank (present in every bank at this address).
    pub const REG_BANK_SEL: u8 = 0x76;
}

/// The part's identity in [`reg::WHO_AM_I`].
pub const WHO_AM_I_VALUE: u8 = 0x47;

/// Register banks 0 to 4 (§ 13).
pub const BANKS: usize = 5;
/// The bank number in [`reg::REG_BANK_SEL`].
pub const REG_BANK_SEL_MASK: u8 = 0x07;

// ---- Reset and start-up -------------------------------------------------------------------

/// DEVICE_CONFIG: soft reset (bit 0).
pub const SOFT_RESET_CONFIG: u8 = 1 << 0;
/// Wait after a soft reset before the registers can be used again, ns (§ 14, DEVICE_CONFIG:
/// 1 ms).
pub const SOFT_RESET_NS: u32 = 1_000_000;
/// No register write for this long after PWR_MGMT0 switches a sensor on, ns (§ 14, PWR_MGMT0:
/// 200 µs).
pub const PWR_MGMT0_SETTLE_NS: u32 = 200_000;
/// Gyroscope start-up time from off to valid data, ns (Table 1: 30 ms).
pub const GYRO_STARTUP_NS: u32 = 30_000_000;
/// Accelerometer start-up time from off to valid data, ns (Table 2: 10 ms).
pub const ACCEL_STARTUP_NS: u32 = 10_000_000;

// ---- INT_STATUS (§ 14) --------------------------------------------------------------------

/// INT_STATUS bit 4: a reset finished.
pub const INT_RESET_DONE: u8 = 1 << 4;
/// INT_STATUS bit 3: new data.
pub const INT_DATA_RDY: u8 = 1 << 3;
/// INT_STATUS bit 1: the FIFO is full (it overflowed).
pub const INT_FIFO_FULL: u8 = 1 << 1;

// ---- FIFO (§ 6, FIFO_CONFIG, FIFO_CONFIG1, SIGNAL_PATH_RESET) -----------------------------

/// FIFO capacity, bytes.
pub const FIFO_BYTES: u16 = 2048;
/// FIFO_CONFIG: the mode field's position (bits 7:6).
pub const FIFO_MODE_SHIFT: u32 = 6;
/// FIFO mode 00: bypass (nothing is stored).
pub const FIFO_MODE_BYPASS: u8 = 0b00;
/// FIFO mode 01: stream, the oldest data give way when full.
pub const FIFO_MODE_STREAM: u8 = 0b01;
/// FIFO mode 1x: stop on full, new data are lost.
pub const FIFO_MODE_STOP_ON_FULL: u8 = 0b10;
/// FIFO_CONFIG1 bit 0: accelerometer data in the FIFO.
pub const FIFO_ACCEL_EN: u8 = 1 << 0;
/// FIFO_CONFIG1 bit 1: gyroscope data in the FIFO.
pub const FIFO_GYRO_EN: u8 = 1 << 1;
/// FIFO_CONFIG1 bit 2: temperature in the FIFO.
pub const FIFO_TEMP_EN: u8 = 1 << 2;
/// SIGNAL_PATH_RESET bit 1: flush the FIFO (clears itself).
pub const FIFO_FLUSH: u8 = 1 << 1;
/// SIGNAL_PATH_RESET bit 2: strobe the timestamp into the registers (clears itself).
pub const TMST_STROBE: u8 = 1 << 2;
/// INT_STATUS, FIFO_COUNTH, FIFO_COUNTL: the bytes before FIFO_DATA, consecutive, so one burst
/// from INT_STATUS reads status, count and then FIFO bytes.
pub const FIFO_HEAD_BYTES: usize = (reg::FIFO_DATA - reg::INT_STATUS) as usize;
const _: () = assert!(
    reg::FIFO_COUNTH == reg::INT_STATUS + 1
        && reg::FIFO_COUNTL == reg::INT_STATUS + 2
        && reg::FIFO_DATA == reg::INT_STATUS + 3
);

/// Packet header bit 7: HEADER_MSG, the FIFO is empty.
pub const HEADER_MSG: u8 = 1 << 7;
/// Packet header bit 6: accelerometer data follow.
pub const HEADER_ACCEL: u8 = 1 << 6;
/// Packet header bit 5: gyroscope data follow.
pub const HEADER_GYRO: u8 = 1 << 5;
/// Packet header bits 3:2 = 10: the packet carries an ODR timestamp.
pub const HEADER_TIMESTAMP_ODR: u8 = 0b10 << 2;
/// The header of a packet 3 (accelerometer, gyroscope, ODR timestamp): 0x68.
pub const HEADER_PACKET3: u8 = HEADER_ACCEL | HEADER_GYRO | HEADER_TIMESTAMP_ODR;
/// What FIFO_DATA reads with the FIFO empty: all ones, HEADER_MSG among them.
pub const FIFO_EMPTY_BYTE: u8 = 0xFF;

/// Bytes of a packet 3 (accelerometer and gyroscope in the FIFO): header, accelerometer X/Y/Z,
/// gyroscope X/Y/Z, temperature byte, 16-bit timestamp.
pub const PACKET3_BYTES: usize = 16;
/// Bytes of a packet 1 or 2 (one sensor in the FIFO): header, X/Y/Z, temperature byte.
pub const PACKET12_BYTES: usize = 8;
/// Packet 3: offset of the accelerometer's X/Y/Z (two bytes each, by the data endianness).
pub const PACKET3_ACCEL: usize = 1;
/// Packet 3: offset of the gyroscope's X/Y/Z.
pub const PACKET3_GYRO: usize = 7;
/// Packet 3: offset of the temperature byte ([`FIFO_TEMP_LSB_PER_C`]).
pub const PACKET3_TEMP: usize = 13;
/// Packet 3: offset of the 16-bit timestamp (big-endian).
pub const PACKET3_TIMESTAMP: usize = 14;
const _: () = assert!(PACKET3_TIMESTAMP + 2 == PACKET3_BYTES);
/// A sensor count of −32768 (0x8000) in the FIFO marks invalid data.
pub const INVALID_COUNT: i16 = i16::MIN;

// ---- Temperature (§ 14 TEMP_DATA, § 6 packet structure) -----------------------------------

/// Temperature read as 0 (FIFO byte or TEMP_DATA), °C.
pub const TEMP_OFFSET_C: f32 = 25.0;
/// FIFO temperature byte: LSB per °C (°C = T / 2.07 + 25).
pub const FIFO_TEMP_LSB_PER_C: f32 = 2.07;
/// TEMP_DATA registers: LSB per °C (°C = T / 132.48 + 25).
pub const TEMP_DATA_LSB_PER_C: f32 = 132.48;

// ---- Interface and timestamps (§ 14) ------------------------------------------------------

/// INTF_CONFIG0 bit 5: FIFO count big-endian.
pub const FIFO_COUNT_BIG_ENDIAN: u8 = 1 << 5;
/// INTF_CONFIG0 bit 4: sensor data (registers and FIFO) big-endian.
pub const SENSOR_DATA_BIG_ENDIAN: u8 = 1 << 4;
/// INTF_CONFIG0 after reset: both big-endian, count in bytes.
pub const INTF_CONFIG0_RESET: u8 = 0x30;
/// INTF_CONFIG1 after reset.
pub const INTF_CONFIG1_RESET: u8 = 0x91;
/// TMST_CONFIG bit 0: timestamps on.
pub const TMST_EN: u8 = 1 << 0;
/// TMST_CONFIG bit 1: FSYNC timestamps.
pub const TMST_FSYNC_EN: u8 = 1 << 1;
/// TMST_CONFIG bit 2: timestamps as deltas from the previous sample.
pub const TMST_DELTA_EN: u8 = 1 << 2;
/// TMST_CONFIG bit 3 (TMST_RES): set, 16 µs per timestamp count; clear, 1 µs.
pub const TMST_RES_16US: u8 = 1 << 3;
/// TMST_CONFIG after reset.
pub const TMST_CONFIG_RESET: u8 = 0x23;

// ---- Power (§ 14 PWR_MGMT0) ---------------------------------------------------------------

/// PWR_MGMT0: the gyroscope mode's position (bits 3:2).
pub const GYRO_MODE_SHIFT: u32 = 2;
/// PWR_MGMT0: the accelerometer mode's position (bits 1:0).
pub const ACCEL_MODE_SHIFT: u32 = 0;
/// A sensor's mode field in PWR_MGMT0 (two bits).
pub const MODE_MASK: u8 = 0b11;
/// Mode 11: low-noise.
pub const MODE_LOW_NOISE: u8 = 0b11;

// ---- Full scale and output data rate (§ 14 GYRO_CONFIG0 / ACCEL_CONFIG0, Tables 1–2) -----

/// GYRO_CONFIG0 / ACCEL_CONFIG0: the full-scale field's position (bits 7:5).
pub const FS_SEL_SHIFT: u32 = 5;
/// The full-scale field, once shifted down.
pub const FS_SEL_MASK: u8 = 0b111;
/// The ODR field (bits 3:0).
pub const ODR_MASK: u8 = 0x0F;
/// GYRO_CONFIG0 and ACCEL_CONFIG0 after reset: widest range, 1 kHz.
pub const CONFIG0_RESET: u8 = 0x06;

/// Accelerometer full-scale range (ACCEL_CONFIG0 bits 7:5, ACCEL_FS_SEL; codes 4–7 reserved).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum AccelFullScale {
    /// ±16 g, 2048 LSB/g.
    G16 = 0,
    /// ±8 g, 4096 LSB/g.
    G8 = 1,
    /// ±4 g, 8192 LSB/g.
    G4 = 2,
    /// ±2 g, 16384 LSB/g.
    G2 = 3,
}

impl AccelFullScale {
    /// The ACCEL_FS_SEL code.
    pub const fn fs_sel(self) -> u8 {
        self as u8
    }
    /// The range, ± g.
    pub const fn g(self) -> u8 {
        match self {
            AccelFullScale::G16 => 16,
            AccelFullScale::G8 => 8,
            AccelFullScale::G4 => 4,
            AccelFullScale::G2 => 2,
        }
    }
    /// Sensitivity, LSB/g (Table 2).
    pub const fn counts_per_g(self) -> u16 {
        match self {
            AccelFullScale::G16 => 2048,
            AccelFullScale::G8 => 4096,
            AccelFullScale::G4 => 8192,
            AccelFullScale::G2 => 16384,
        }
    }
    /// m/s² per count, with standard gravity.
    pub const fn m_per_s2_per_count(self) -> f32 {
        STANDARD_GRAVITY / self.counts_per_g() as f32
    }
    /// ACCEL_CONFIG0 for this range at `odr`.
    pub const fn config0(self, odr: Odr) -> u8 {
        (self.fs_sel() << FS_SEL_SHIFT) | odr.code()
    }
}

/// Gyroscope full-scale range (GYRO_CONFIG0 bits 7:5, GYRO_FS_SEL).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum GyroFullScale {
    /// ±2000 °/s, 16.4 LSB/(°/s).
    Dps2000 = 0,
    /// ±1000 °/s, 32.8 LSB/(°/s).
    Dps1000 = 1,
    /// ±500 °/s, 65.5 LSB/(°/s).
    Dps500 = 2,
    /// ±250 °/s, 131 LSB/(°/s).
    Dps250 = 3,
    /// ±125 °/s, 262 LSB/(°/s).
    Dps125 = 4,
    /// ±62.5 °/s, 524.3 LSB/(°/s).
    Dps62_5 = 5,
    /// ±31.25 °/s, 1048.6 LSB/(°/s).
    Dps31_25 = 6,
    /// ±15.625 °/s, 2097.2 LSB/(°/s).
    Dps15_625 = 7,
}

impl GyroFullScale {
    /// The GYRO_FS_SEL code.
    pub const fn fs_sel(self) -> u8 {
        self as u8
    }
    /// The range, ± °/s.
    pub const fn dps(self) -> f32 {
        2000.0 / (1u32 << self.fs_sel()) as f32
    }
    /// Sensitivity, LSB/(°/s) (Table 1: the datasheet's figures, not 32768 / range).
    pub const fn counts_per_dps(self) -> f32 {
        match self {
            GyroFullScale::Dps2000 => 16.4,
            GyroFullScale::Dps1000 => 32.8,
            GyroFullScale::Dps500 => 65.5,
            GyroFullScale::Dps250 => 131.0,
            GyroFullScale::Dps125 => 262.0,
            GyroFullScale::Dps62_5 => 524.3,
            GyroFullScale::Dps31_25 => 1048.6,
            GyroFullScale::Dps15_625 => 2097.2,
        }
    }
    /// rad/s per count.
    pub const fn rad_per_s_per_count(self) -> f32 {
        (core::f32::consts::PI / 180.0) / self.counts_per_dps()
    }
    /// GYRO_CONFIG0 for this range at `odr`.
    pub const fn config0(self, odr: Odr) -> u8 {
        (self.fs_sel() << FS_SEL_SHIFT) | odr.code()
    }
}

/// Output data rates from 25 Hz to 1 kHz (GYRO_CONFIG0 / ACCEL_CONFIG0 bits 3:0; the faster
/// codes 0x01–0x05 and the slower accelerometer-only ones are not listed).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Odr {
    /// 1 kHz.
    Hz1000 = 0x06,
    /// 200 Hz.
    Hz200 = 0x07,
    /// 100 Hz.
    Hz100 = 0x08,
    /// 50 Hz.
    Hz50 = 0x09,
    /// 25 Hz.
    Hz25 = 0x0A,
    /// 500 Hz.
    Hz500 = 0x0F,
}

impl Odr {
    /// The ODR code.
    pub const fn code(self) -> u8 {
        self as u8
    }
    /// The rate of a GYRO_CONFIG0 / ACCEL_CONFIG0 value (its bits 3:0), if listed here.
    pub const fn of_config0(config0: u8) -> Option<Odr> {
        match config0 & ODR_MASK {
            0x06 => Some(Odr::Hz1000),
            0x07 => Some(Odr::Hz200),
            0x08 => Some(Odr::Hz100),
            0x09 => Some(Odr::Hz50),
            0x0A => Some(Odr::Hz25),
            0x0F => Some(Odr::Hz500),
            _ => None,
        }
    }
    /// The sample period, µs.
    pub const fn period_us(self) -> u32 {
        match self {
            Odr::Hz1000 => 1000,
            Odr::Hz500 => 2000,
            Odr::Hz200 => 5000,
            Odr::Hz100 => 10_000,
            Odr::Hz50 => 20_000,
            Odr::Hz25 => 40_000,
        }
    }
}

// ---- The hub's setting --------------------------------------------------------------------

/// The accelerometer range the hub runs at: the widest.
pub const HUB_ACCEL_FS: AccelFullScale = AccelFullScale::G16;
/// The gyroscope range the hub runs at: the widest.
pub const HUB_GYRO_FS: GyroFullScale = GyroFullScale::Dps2000;
/// The output data rate the hub runs both sensors at.
pub const HUB_ODR: Odr = Odr::Hz1000;
/// ACCEL_CONFIG0 as the hub writes it.
pub const HUB_ACCEL_CONFIG0: u8 = HUB_ACCEL_FS.config0(HUB_ODR);
/// GYRO_CONFIG0 as the hub writes it.
pub const HUB_GYRO_CONFIG0: u8 = HUB_GYRO_FS.config0(HUB_ODR);
/// PWR_MGMT0 as the hub writes it: both sensors in low-noise mode.
pub const HUB_PWR_MGMT0: u8 =
    (MODE_LOW_NOISE << GYRO_MODE_SHIFT) | (MODE_LOW_NOISE << ACCEL_MODE_SHIFT);
/// FIFO_CONFIG as the hub writes it: stream mode.
pub const HUB_FIFO_CONFIG: u8 = FIFO_MODE_STREAM << FIFO_MODE_SHIFT;
/// FIFO_CONFIG1 as the hub writes it: accelerometer, gyroscope and temperature (packet 3).
pub const HUB_FIFO_CONFIG1: u8 = FIFO_ACCEL_EN | FIFO_GYRO_EN | FIFO_TEMP_EN;
/// INTF_CONFIG0 as the hub writes it: FIFO count and sensor data big-endian, count in bytes.
pub const HUB_INTF_CONFIG0: u8 = FIFO_COUNT_BIG_ENDIAN | SENSOR_DATA_BIG_ENDIAN;
/// TMST_CONFIG as the hub writes it: the reset value with timestamps on, 1 µs resolution,
/// absolute (not delta), no FSYNC timestamps.
pub const HUB_TMST_CONFIG: u8 =
    (TMST_CONFIG_RESET | TMST_EN) & !(TMST_FSYNC_EN | TMST_DELTA_EN | TMST_RES_16US);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hub_setting_is_the_register_values_the_hub_has_always_written() {
        assert_eq!(HUB_ACCEL_CONFIG0, 0x06);
        assert_eq!(HUB_GYRO_CONFIG0, 0x06);
        assert_eq!(HUB_ACCEL_CONFIG0, CONFIG0_RESET);
        assert_eq!(HUB_PWR_MGMT0, 0x0F);
        assert_eq!(HUB_FIFO_CONFIG, 0x40);
        assert_eq!(HUB_FIFO_CONFIG1, 0x07);
        assert_eq!(HUB_INTF_CONFIG0, 0x30);
        assert_eq!(HUB_INTF_CONFIG0, INTF_CONFIG0_RESET);
        assert_eq!(HUB_TMST_CONFIG, 0x21);
        assert_eq!(HEADER_PACKET3, 0x68);
        assert_eq!(FIFO_HEAD_BYTES, 3);
    }

    #[test]
    fn ranges_and_rates_round_trip_through_their_codes() {
        for fs in [
            AccelFullScale::G16,
            AccelFullScale::G8,
            AccelFullScale::G4,
            AccelFullScale::G2,
        ] {
            let c = fs.config0(Odr::Hz100);
            assert_eq!((c >> FS_SEL_SHIFT) & FS_SEL_MASK, fs.fs_sel());
            assert_eq!(Odr::of_config0(c), Some(Odr::Hz100));
            // 32768 counts are the range.
            assert_eq!(u32::from(fs.counts_per_g()) * u32::from(fs.g()), 32768);
        }
        let gyro = GyroFullScale::Dps62_5;
        assert_eq!(gyro.dps(), 62.5);
        assert_eq!((gyro.config0(Odr::Hz1000) >> FS_SEL_SHIFT) & FS_SEL_MASK, 5);
        for odr in [
            Odr::Hz1000,
            Odr::Hz500,
            Odr::Hz200,
            Odr::Hz100,
            Odr::Hz50,
            Odr::Hz25,
        ] {
            assert_eq!(Odr::of_config0(0xE0 | odr.code()), Some(odr));
        }
        assert_eq!(Odr::of_config0(0x01), None);
    }
}
