//! Register-level model of the MEMSIC MMC5983MA 3-axis magnetometer on SPI.
//!
//! The register map, bit fields, output layout and timings are stride-core's
//! [`stride_core::sensors::mmc5983`] (datasheet MMC5983MA rev. A, "Register map" and "SPI
//! interface"), the ones the firmware's driver uses. What the model does with them:
//! - SPI: first byte R/W (bit 7, 1 = read) and a 6-bit address; bursts auto-increment.
//! - The 18-bit X/Y/Z codes in Xout0 … XYZout2, Tout, Status (Meas_M_Done, Meas_T_Done,
//!   OTP_Read_Done; writing 1 to a done bit clears it), Internal Control 0 (TM_M starts one
//!   measurement; Auto_SR_en; the self-clearing bits clear), Internal Control 1 (the bandwidth,
//!   which sets a measurement's duration; SW_RST), Internal Control 2 (Cm_freq and Cmm_en),
//!   Internal Control 3, Product ID.
//! - Output: 18 bits, offset binary, null field at 131072, 16384 counts/G (±8 G).
//! - Software reset: 10 ms until the part answers again.
//!
//! The field comes from the virtual IMUs in the 16-bit scale of stride-core's `ImuScale`
//! (4096 counts/G); the model reports it as 18-bit codes (×4), so a driver that reads 18 bits
//! and keeps the top 16 recovers the virtual IMU's counts exactly.

use stride_core::sensors::mmc5983::{
    self as map, Bandwidth, ContinuousRate, CMM_EN, CONTROL0_SELF_CLEARING, MEAS_M_DONE,
    MEAS_T_DONE, OUT0_SHIFT, OUT1_SHIFT, SHIFT_18_TO_16, SPI_ADDRESS, SPI_READ, SW_RST, TM_M,
    XYZOUT2_MASK, XYZOUT2_SHIFT,
};
pub use stride_core::sensors::mmc5983::{reg, PRODUCT_ID_VALUE};

/// Status: a magnetic measurement is done.
pub const STATUS_MEAS_M_DONE: u8 = MEAS_M_DONE;
/// Status: the OTP was read (after power-on and reset).
pub const STATUS_OTP_READ_DONE: u8 = map::OTP_READ_DONE;
const SW_RESET_NS: u64 = map::SW_RESET_NS as u64;
/// The 6-bit address space.
const REGS: usize = SPI_ADDRESS as usize + 1;

fn measurement_ns(control1: u8) -> u64 {
    u64::from(Bandwidth::of_control1(control1).measurement_ns())
}

fn continuous_period_ns(control2: u8) -> Option<u64> {
    if control2 & CMM_EN == 0 {
        return None;
    }
    ContinuousRate::of_control2(control2).map(|rate| u64::from(rate.period_ns()))
}

/// One MMC5983MA.
#[derive(Clone, Debug)]
pub struct Mmc5983 {
    regs: [u8; REGS],
    busy_until: u64,
    /// Completion time of a single measurement in progress.
    single_done_at: Option<u64>,
    /// Start of the current continuous-mode schedule, and the next measurement's index.
    continuous: Option<(u64, u64)>,
    /// The value the product ID register reads.
    pub product_id: u8,
    addr: u8,
    first_byte: bool,
    write: bool,
    reset_requested: bool,
}

impl Mmc5983 {
    pub fn power_on(_t_ns: u64) -> Self {
        let mut m = Mmc5983 {
            regs: [0; REGS],
            busy_until: 0,
            single_done_at: None,
            continuous: None,
            product_id: PRODUCT_ID_VALUE,
            addr: 0,
            first_byte: true,
            write: false,
            reset_requested: false,
        };
        m.reset();
        m
    }

    fn reset(&mut self) {
        self.regs = [0; REGS];
        self.regs[reg::STATUS as usize] = STATUS_OTP_READ_DONE;
        self.single_done_at = None;
        self.continuous = None;
    }

    /// Completes measurements due by `t`; `field(t_ns)` gives the latest 16-bit counts of the
    /// virtual magnetometer at that time.
    pub fn advance(&mut self, t: u64, field: &mut dyn FnMut(u64) -> [u16; 3]) {
        let meas = measurement_ns(self.regs[reg::CONTROL1 as usize]);
        if let Some(done) = self.single_done_at {
            if done <= t {
                self.single_done_at = None;
                let f = field(done);
                self.store(f);
            }
        }
        if let Some((start, mut n)) = self.continuous {
            if let Some(period) = continuous_period_ns(self.regs[reg::CONTROL2 as usize]) {
                while start + n * period + meas <= t {
                    let f = field(start + n * period + meas);
                    self.store(f);
                    n += 1;
                }
                self.continuous = Some((start, n));
            }
        }
    }

    fn store(&mut self, f: [u16; 3]) {
        let code = f.map(|c| u32::from(c) << SHIFT_18_TO_16);
        for (i, c) in code.iter().enumerate() {
            self.regs[2 * i] = (c >> OUT0_SHIFT) as u8;
            self.regs[2 * i + 1] = (c >> OUT1_SHIFT) as u8;
        }
        let low = |c: u32, shift: u32| (c & u32::from(XYZOUT2_MASK)) << shift;
        let [sx, sy, sz] = XYZOUT2_SHIFT;
        self.regs[reg::XYZOUT2 as usize] =
            (low(code[0], sx) | low(code[1], sy) | low(code[2], sz)) as u8;
        self.regs[reg::STATUS as usize] |= STATUS_MEAS_M_DONE;
    }

    pub fn begin(&mut self, _t: u64) {
        self.first_byte = true;
    }

    pub fn byte(&mut self, mosi: u8, t: u64) -> u8 {
        if self.first_byte {
            self.first_byte = false;
            self.write = mosi & SPI_READ == 0;
            self.addr = mosi & SPI_ADDRESS;
            return 0x00;
        }
        let a = self.addr;
        self.addr = (a + 1) & SPI_ADDRESS;
        if t < self.busy_until {
            return 0x00;
        }
        if self.write {
            self.write_reg(a, mosi, t);
            0x00
        } else if a == reg::PRODUCT_ID {
            self.product_id
        } else {
            self.regs[a as usize]
        }
    }

    pub fn end(&mut self, t: u64) {
        if std::mem::take(&mut self.reset_requested) {
            self.reset();
            self.busy_until = t + SW_RESET_NS;
        }
    }

    fn write_reg(&mut self, a: u8, v: u8, t: u64) {
        match a {
            reg::STATUS => {
                // Write-one-to-clear for the done bits.
                self.regs[a as usize] &= !(v & (MEAS_M_DONE | MEAS_T_DONE));
            }
            reg::CONTROL0 => {
                if v & TM_M != 0 && self.single_done_at.is_none() {
                    self.single_done_at =
                        Some(t + measurement_ns(self.regs[reg::CONTROL1 as usize]));
                }
                // TM_M, TM_T, Set, Reset and OTP_Read clear themselves.
                self.regs[a as usize] = v & !CONTROL0_SELF_CLEARING;
            }
            reg::CONTROL1 => {
                if v & SW_RST != 0 {
                    self.reset_requested = true;
                } else {
                    self.regs[a as usize] = v;
                }
            }
            reg::CONTROL2 => {
                let before = continuous_period_ns(self.regs[a as usize]);
                self.regs[a as usize] = v;
                let after = continuous_period_ns(v);
                if after.is_none() {
                    self.continuous = None;
                } else if before != after {
                    self.continuous = Some((t, 0));
                }
            }
            reg::CONTROL3 => self.regs[a as usize] = v,
            _ => {} // output and ID registers are read-only
        }
    }
}
