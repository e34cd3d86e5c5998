//! MEMSIC MMC5983MA magnetometer: register map, status and control bits, the 18-bit output
//! layout and its 16-bit readout scale, bandwidths, continuous-mode rates, reset time, and the
//! hub's setting.
//!
//! Every fact is from the datasheet, MEMSIC MMC5983MA rev. A: "Register map" and the register
//! descriptions, "SPI interface", and the electrical characteristics (field range ±8 G, 18-bit
//! output of 16384 counts/G with the null field at 131072). The hub keeps the top 16 of the 18
//! bits ([`NULL_FIELD_16`], [`MICROTESLA_PER_COUNT_16`]), the scale
//! [`ImuScale::ICM42688_MMC5983`](crate::imu::ImuScale::ICM42688_MMC5983) converts with.

// ---- SPI ("SPI interface") ----------------------------------------------------------------

/// First byte of an SPI transaction: bit 7 set reads, clear writes; bursts auto-increment.
pub const SPI_READ: u8 = 0x80;
/// The register address in the first byte: bits 5:0.
pub const SPI_ADDRESS: u8 = 0x3F;

/// Register addresses ("Register map").
pub mod reg {
    /// Xout0: X bits 17:10.
    pub const XOUT0: u8 = 0x00;
    /// Xout1: X bits 9:2.
    pub const XOUT1: u8 = 0x01;
    /// Yout0: Y bits 17:10.
    pub const YOUT0: u8 = 0x02;
    /// Yout1: Y bits 9:2.
    pub const YOUT1: u8 = 0x03;
    /// Zout0: Z bits 17:10.
    pub const ZOUT0: u8 = 0x04;
    /// Zout1: Z bits 9:2.
    pub const ZOUT1: u8 = 0x05;
    /// XYZout2: the two low bits of each axis ([`super::XYZOUT2_SHIFT`]).
    pub const XYZOUT2: u8 = 0x06;
    /// Tout: temperature.
    pub const TOUT: u8 = 0x07;
    /// Status: measurement done flags ([`super::MEAS_M_DONE`] …).
    pub const STATUS: u8 = 0x08;
    /// Internal Control 0: measurement triggers, set/reset, Auto_SR_en.
    pub const CONTROL0: u8 = 0x09;
    /// Internal Control 1: bandwidth (bits 1:0), SW_RST (bit 7).
    pub const CONTROL1: u8 = 0x0A;
    /// Internal Control 2: continuous-mode rate (bits 2:0), Cmm_en (bit 3).
    pub const CONTROL2: u8 = 0x0B;
    /// Internal Control 3: self-test currents, 3-wire SPI.
    pub const CONTROL3: u8 = 0x0C;
    /// Product ID: reads [`super::PRODUCT_ID_VALUE`].
    pub const PRODUCT_ID: u8 = 0x2F;
}

/// The part's identity in [`reg::PRODUCT_ID`].
pub const PRODUCT_ID_VALUE: u8 = 0x30;
/// Wait after a software reset before the part answers again, ns (Internal Control 1, SW_RST:
/// 10 ms).
pub const SW_RESET_NS: u32 = 10_000_000;

// ---- Status (0x08) ------------------------------------------------------------------------

/// Status bit 0: a magnetic measurement is done; writing 1 clears it.
pub const MEAS_M_DONE: u8 = 1 << 0;
/// Status bit 1: a temperature measurement is done; writing 1 clears it.
pub const MEAS_T_DONE: u8 = 1 << 1;
/// Status bit 4: the OTP was read (set after power-on and reset).
pub const OTP_READ_DONE: u8 = 1 << 4;

// ---- Internal Control 0 (0x09) ------------------------------------------------------------

/// Bit 0, TM_M: start one magnetic measurement (clears itself).
pub const TM_M: u8 = 1 << 0;
/// Bit 1, TM_T: start one temperature measurement (clears itself).
pub const TM_T: u8 = 1 << 1;
/// Bit 2: interrupt on a finished measurement.
pub const INT_MEAS_DONE_EN: u8 = 1 << 2;
/// Bit 3: a SET current pulse (clears itself).
pub const SET_PULSE: u8 = 1 << 3;
/// Bit 4: a RESET current pulse (clears itself).
pub const RESET_PULSE: u8 = 1 << 4;
/// Bit 5, Auto_SR_en: automatic set/reset around measurements.
pub const AUTO_SR_EN: u8 = 1 << 5;
/// Bit 6: read the OTP again (clears itself).
pub const OTP_READ: u8 = 1 << 6;
/// The Internal Control 0 bits that clear themselves once acted on.
pub const CONTROL0_SELF_CLEARING: u8 = TM_M | TM_T | SET_PULSE | RESET_PULSE | OTP_READ;

// ---- Internal Control 1 (0x0A) ------------------------------------------------------------

/// Bit 7, SW_RST: software reset ([`SW_RESET_NS`]).
pub const SW_RST: u8 = 1 << 7;
/// Bits 1:0: the bandwidth.
pub const BW_MASK: u8 = 0b11;

/// Measurement bandwidth (Internal Control 1 bits 1:0), which sets a measurement's duration.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum Bandwidth {
    /// 100 Hz: 8 ms a measurement.
    Hz100 = 0b00,
    /// 200 Hz: 4 ms.
    Hz200 = 0b01,
    /// 400 Hz: 2 ms.
    Hz400 = 0b10,
    /// 800 Hz: 0.5 ms.
    Hz800 = 0b11,
}

impl Bandwidth {
    /// The BW field's code.
    pub const fn bits(self) -> u8 {
        self as u8
    }
    /// The bandwidth an Internal Control 1 value sets.
    pub const fn of_control1(control1: u8) -> Bandwidth {
        match control1 & BW_MASK {
            0b00 => Bandwidth::Hz100,
            0b01 => Bandwidth::Hz200,
            0b10 => Bandwidth::Hz400,
            _ => Bandwidth::Hz800,
        }
    }
    /// How long one measurement takes, ns.
    pub const fn measurement_ns(self) -> u32 {
        match self {
            Bandwidth::Hz100 => 8_000_000,
            Bandwidth::Hz200 => 4_000_000,
            Bandwidth::Hz400 => 2_000_000,
            Bandwidth::Hz800 => 500_000,
        }
    }
}

// ---- Internal Control 2 (0x0B) ------------------------------------------------------------

/// Bit 3, Cmm_en: continuous measurement mode.
pub const CMM_EN: u8 = 1 << 3;
/// Bits 2:0, Cm_freq: the continuous-mode rate (000: off).
pub const CM_FREQ_MASK: u8 = 0b111;

/// Continuous-mode measurement rate (Internal Control 2 bits 2:0, Cm_freq; 200 Hz needs
/// bandwidth 200 Hz or more, 1000 Hz bandwidth 800 Hz).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u8)]
pub enum ContinuousRate {
    /// 1 Hz.
    Hz1 = 1,
    /// 10 Hz.
    Hz10 = 2,
    /// 20 Hz.
    Hz20 = 3,
    /// 50 Hz.
    Hz50 = 4,
    /// 100 Hz.
    Hz100 = 5,
    /// 200 Hz.
    Hz200 = 6,
    /// 1000 Hz.
    Hz1000 = 7,
}

impl ContinuousRate {
    /// The Cm_freq code.
    pub const fn bits(self) -> u8 {
        self as u8
    }
    /// The rate an Internal Control 2 value's Cm_freq sets (`None`: 000, off).
    pub const fn of_control2(control2: u8) -> Option<ContinuousRate> {
        match control2 & CM_FREQ_MASK {
            1 => Some(ContinuousRate::Hz1),
            2 => Some(ContinuousRate::Hz10),
            3 => Some(ContinuousRate::Hz20),
            4 => Some(ContinuousRate::Hz50),
            5 => Some(ContinuousRate::Hz100),
            6 => Some(ContinuousRate::Hz200),
            7 => Some(ContinuousRate::Hz1000),
            _ => None,
        }
    }
    /// Measurements per second.
    pub const fn hz(self) -> u32 {
        match self {
            ContinuousRate::Hz1 => 1,
            ContinuousRate::Hz10 => 10,
            ContinuousRate::Hz20 => 20,
            ContinuousRate::Hz50 => 50,
            ContinuousRate::Hz100 => 100,
            ContinuousRate::Hz200 => 200,
            ContinuousRate::Hz1000 => 1000,
        }
    }
    /// The period between measurements, ns.
    pub const fn period_ns(self) -> u32 {
        1_000_000_000 / self.hz()
    }
    /// The period between measurements, µs.
    pub const fn period_us(self) -> u32 {
        1_000_000 / self.hz()
    }
}

// ---- Output ------------------------------------------------------------------------------

/// Bytes from Xout0 to XYZout2: one burst reads the three axes' 18 bits.
pub const XYZ_BYTES: usize = (reg::XYZOUT2 - reg::XOUT0) as usize + 1;
/// Position of bits 17:10 of an axis in its code (the axis' first register, Xout0 …).
pub const OUT0_SHIFT: u32 = 10;
/// Position of bits 9:2 of an axis in its code (the axis' second register, Xout1 …).
pub const OUT1_SHIFT: u32 = 2;
/// Where the two low bits of X, Y, Z sit in XYZout2: bits 7:6, 5:4, 3:2.
pub const XYZOUT2_SHIFT: [u32; 3] = [6, 4, 2];
/// An axis' two low bits in XYZout2, once shifted down.
pub const XYZOUT2_MASK: u8 = 0b11;
/// Bits of an axis' output code (offset binary).
pub const OUTPUT_BITS: u32 = 18;
/// The 18-bit code of zero field.
pub const NULL_FIELD_18: u32 = 1 << (OUTPUT_BITS - 1);
/// 18-bit counts per gauss.
pub const COUNTS_PER_GAUSS_18: u32 = 16_384;
/// The field range, ± G.
pub const FULL_SCALE_GAUSS: u32 = 8;

/// Bits dropped from the 18-bit codes for the 16-bit readout the hub keeps (the top 16).
pub const SHIFT_18_TO_16: u32 = OUTPUT_BITS - 16;
/// The 16-bit readout's code of zero field: 32768.
pub const NULL_FIELD_16: u16 = (NULL_FIELD_18 >> SHIFT_18_TO_16) as u16;
/// 16-bit readout counts per gauss: 4096.
pub const COUNTS_PER_GAUSS_16: u32 = COUNTS_PER_GAUSS_18 >> SHIFT_18_TO_16;
/// µT in one gauss.
pub const MICROTESLA_PER_GAUSS: f32 = 100.0;
/// µT per count of the 16-bit readout.
pub const MICROTESLA_PER_COUNT_16: f32 = MICROTESLA_PER_GAUSS / COUNTS_PER_GAUSS_16 as f32;

// ---- The hub's setting --------------------------------------------------------------------

/// The bandwidth the hub runs at: 100 Hz (8 ms measurements).
pub const HUB_BANDWIDTH: Bandwidth = Bandwidth::Hz100;
/// The continuous-mode rate the hub runs at: 100 Hz.
pub const HUB_RATE: ContinuousRate = ContinuousRate::Hz100;
/// Internal Control 0 as the hub writes it: automatic set/reset.
pub const HUB_CONTROL0: u8 = AUTO_SR_EN;
/// Internal Control 1 as the hub writes it: the bandwidth.
pub const HUB_CONTROL1: u8 = HUB_BANDWIDTH.bits();
/// Internal Control 2 as the hub writes it: continuous mode at the hub's rate.
pub const HUB_CONTROL2: u8 = CMM_EN | HUB_RATE.bits();

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_hub_setting_is_the_register_values_the_hub_has_always_written() {
        assert_eq!(HUB_CONTROL0, 0x20);
        assert_eq!(HUB_CONTROL1, 0x00);
        assert_eq!(HUB_CONTROL2, 0x0D);
        assert_eq!(HUB_RATE.period_us(), 10_000);
        assert_eq!(XYZ_BYTES, 7);
        assert_eq!(CONTROL0_SELF_CLEARING, 0b0101_1011);
    }

    #[test]
    fn the_16_bit_readout_is_the_top_of_the_18_bits() {
        assert_eq!(NULL_FIELD_18, 131_072);
        assert_eq!(NULL_FIELD_16, 32_768);
        assert_eq!(COUNTS_PER_GAUSS_16, 4096);
        // Full scale spans the 18-bit code range.
        assert_eq!(2 * FULL_SCALE_GAUSS * COUNTS_PER_GAUSS_18, 1 << OUTPUT_BITS);
        for bits in 0..=7u8 {
            let rate = ContinuousRate::of_control2(CMM_EN | bits);
            assert_eq!(rate.map(ContinuousRate::bits), (bits != 0).then_some(bits));
        }
        for bw in [
            Bandwidth::Hz100,
            Bandwidth::Hz200,
            Bandwidth::Hz400,
            Bandwidth::Hz800,
        ] {
            assert_eq!(Bandwidth::of_control1(SW_RST | bw.bits()), bw);
        }
    }
}
