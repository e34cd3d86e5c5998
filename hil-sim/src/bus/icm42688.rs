//! Register-level model of the TDK InvenSense ICM-42688-P 6-axis IMU on SPI.
//!
//! The register map, bit fields, packet layout and timings are stride-core's
//! [`stride_core::sensors::icm42688`] (datasheet DS-000347, rev. 1.8), the ones the firmware's
//! driver uses. What the model does with them:
//! - SPI: the first byte is R/W (bit 7, 1 = read) and a 7-bit register address; the address
//!   auto-increments during a burst, except on `FIFO_DATA`, where a burst keeps popping the FIFO
//!   (§ 9 "Serial interface", § 6.3 FIFO).
//! - User bank 0 (§ 13/14): DEVICE_CONFIG soft reset (the registers unusable for 1 ms), the FIFO
//!   modes bypass, stream and stop-on-full, TEMP_DATA and the accelerometer and gyroscope data
//!   registers, INT_STATUS cleared on read (RESET_DONE, DATA_RDY, FIFO_FULL), the FIFO count
//!   latched by a FIFO_COUNTH read, FIFO_DATA, the FIFO flush, both endianness bits of
//!   INTF_CONFIG0, the low-noise modes of PWR_MGMT0, the full-scale and ODR fields of
//!   GYRO_CONFIG0 / ACCEL_CONFIG0 (reset: ±2000 °/s / ±16 g at 1 kHz), TMST_CONFIG's resolution,
//!   FIFO_CONFIG1's sensors, WHO_AM_I, REG_BANK_SEL with banks 0–4.
//! - FIFO: 2048 bytes of packet 3 (accelerometer and gyroscope enabled: header, accel X/Y/Z,
//!   gyro X/Y/Z, temperature byte, 16-bit ODR timestamp) or packets 1 and 2 (one sensor:
//!   header, 6 data bytes, temperature).
//! - Start-up: the gyroscope needs 30 ms and the accelerometer 10 ms from off to valid data
//!   (Tables 1 and 2, "start-up time").
//!
//! What the model does not do: the APEX motion features, the I²C/I3C interfaces, the
//! anti-alias/UI filters (the signal comes already band-limited from the virtual IMUs), FSYNC.

use stride_core::imu::RawImuSample;
use stride_core::sensors::icm42688::{
    self as map, Odr, ACCEL_MODE_SHIFT, BANKS, CONFIG0_RESET, FIFO_ACCEL_EN, FIFO_COUNT_BIG_ENDIAN,
    FIFO_EMPTY_BYTE, FIFO_FLUSH, FIFO_GYRO_EN, FIFO_MODE_BYPASS, FIFO_MODE_SHIFT, FIFO_MODE_STREAM,
    FS_SEL_MASK, FS_SEL_SHIFT, GYRO_MODE_SHIFT, HEADER_ACCEL, HEADER_GYRO, HEADER_TIMESTAMP_ODR,
    INTF_CONFIG0_RESET, INTF_CONFIG1_RESET, INT_DATA_RDY, MODE_LOW_NOISE, MODE_MASK,
    REG_BANK_SEL_MASK, SENSOR_DATA_BIG_ENDIAN, SOFT_RESET_CONFIG, SPI_ADDRESS, SPI_READ,
    TMST_CONFIG_RESET, TMST_RES_16US, TMST_STROBE,
};
pub use stride_core::sensors::icm42688::{
    reg, INT_FIFO_FULL, INT_RESET_DONE, PACKET3_BYTES, WHO_AM_I_VALUE,
};

/// FIFO size in bytes.
pub const FIFO_BYTES: usize = map::FIFO_BYTES as usize;

const SOFT_RESET_NS: u64 = map::SOFT_RESET_NS as u64;
const GYRO_STARTUP_NS: u64 = map::GYRO_STARTUP_NS as u64;
const ACCEL_STARTUP_NS: u64 = map::ACCEL_STARTUP_NS as u64;
/// The temperature the model reports, °C (a body-worn sensor).
const TEMPERATURE_C: f64 = 32.0;

/// ODR in µs of sensor time for the codes the model supports (GYRO_CONFIG0/ACCEL_CONFIG0
/// bits 3:0): 1 kHz, 500 Hz, 200 Hz, 100 Hz, 50 Hz, 25 Hz. The virtual IMUs deliver 1 kHz, so
/// faster ODRs are not modelled; a write of another code leaves the sensor without output.
fn odr_period_us(code: u8) -> Option<u64> {
    Odr::of_config0(code).map(|odr| u64::from(odr.period_us()))
}

/// One ICM-42688-P. Time is the simulation's, in ns, passed in by the bus.
#[derive(Clone, Debug)]
pub struct Icm42688 {
    banks: [[u8; 128]; BANKS],
    fifo: std::collections::VecDeque<u8>,
    /// Latched by a FIFO_COUNTH read for the FIFO_COUNTL that follows.
    count_latch: u16,
    /// Power-on time (the start of the sensor's own clock).
    t_on: u64,
    /// The sensor clock's error, parts per million (positive: fast).
    pub clock_ppm: i64,
    /// Busy after a soft reset until this time: reads give 0, writes are ignored.
    busy_until: u64,
    /// Sensor time (ns) of the first sample after the sensors were switched on; `None` while off.
    first_sample_s: Option<u64>,
    /// Index of the next sample to produce.
    next_sample: u64,
    /// The value WHO_AM_I reads (a wrong part fitted reports another).
    pub who_am_i: u8,
    /// Stuck output: every sample repeats this one.
    pub stuck: Option<RawImuSample>,
    /// The last sample produced (the data registers).
    last: RawImuSample,
    addr: u8,
    first_byte: bool,
    write: bool,
    written: Vec<(u8, u8)>,
}

impl Icm42688 {
    /// A part just powered on at `t_ns`.
    pub fn power_on(t_ns: u64) -> Self {
        let mut d = Icm42688 {
            banks: [[0; 128]; BANKS],
            fifo: Default::default(),
            count_latch: 0,
            t_on: t_ns,
            clock_ppm: 0,
            busy_until: 0,
            first_sample_s: None,
            next_sample: 0,
            who_am_i: WHO_AM_I_VALUE,
            stuck: None,
            last: RawImuSample::default(),
            addr: 0,
            first_byte: true,
            write: false,
            written: Vec::new(),
        };
        d.reset_registers();
        d
    }

    fn reset_registers(&mut self) {
        self.banks = [[0; 128]; BANKS];
        let b0 = &mut self.banks[0];
        b0[reg::INT_STATUS as usize] = INT_RESET_DONE;
        b0[reg::INTF_CONFIG0 as usize] = INTF_CONFIG0_RESET;
        b0[reg::INTF_CONFIG1 as usize] = INTF_CONFIG1_RESET;
        b0[reg::GYRO_CONFIG0 as usize] = CONFIG0_RESET;
        b0[reg::ACCEL_CONFIG0 as usize] = CONFIG0_RESET;
        b0[reg::TMST_CONFIG as usize] = TMST_CONFIG_RESET;
        self.fifo.clear();
        self.first_sample_s = None;
        self.next_sample = 0;
        self.stuck = None;
    }

    fn b0(&self, r: u8) -> u8 {
        self.banks[0][r as usize]
    }

    /// Sensor time at simulation time `t` (ns), with the clock error.
    fn sensor_time(&self, t: u64) -> u64 {
        let dt = t.saturating_sub(self.t_on) as i128;
        (dt * (1_000_000 + self.clock_ppm as i128) / 1_000_000) as u64
    }

    /// Simulation time at sensor time `s`.
    fn sim_time(&self, s: u64) -> u64 {
        self.t_on + (s as i128 * 1_000_000 / (1_000_000 + self.clock_ppm as i128)) as u64
    }

    fn accel_on(&self) -> bool {
        (self.b0(reg::PWR_MGMT0) >> ACCEL_MODE_SHIFT) & MODE_MASK == MODE_LOW_NOISE
    }
    fn gyro_on(&self) -> bool {
        (self.b0(reg::PWR_MGMT0) >> GYRO_MODE_SHIFT) & MODE_MASK == MODE_LOW_NOISE
    }

    fn period_us(&self) -> Option<u64> {
        match (self.accel_on(), self.gyro_on()) {
            (false, false) => None,
            (true, false) => odr_period_us(self.b0(reg::ACCEL_CONFIG0)),
            (false, true) => odr_period_us(self.b0(reg::GYRO_CONFIG0)),
            // Both on: the model samples both at the faster of the two rates.
            (true, true) => match (
                odr_period_us(self.b0(reg::ACCEL_CONFIG0)),
                odr_period_us(self.b0(reg::GYRO_CONFIG0)),
            ) {
                (Some(a), Some(g)) => Some(a.min(g)),
                _ => None,
            },
        }
    }

    /// Produces every sample due up to simulation time `t`; `signal(t_ns)` gives the virtual
    /// IMU's counts (at ±16 g, ±2000 °/s) at a simulation time.
    pub fn advance(&mut self, t: u64, signal: &mut dyn FnMut(u64) -> RawImuSample) {
        let Some(period) = self.period_us() else {
            return;
        };
        let Some(first) = self.first_sample_s else {
            return;
        };
        loop {
            let s = first + self.next_sample * period * 1000;
            let at = self.sim_time(s);
            if at > t {
                break;
            }
            self.next_sample += 1;
            let raw = match self.stuck {
                Some(r) => r,
                None => signal(at),
            };
            self.last = raw;
            self.banks[0][reg::INT_STATUS as usize] |= INT_DATA_RDY;
            self.push_packet(&raw, s);
        }
    }

    /// Full-scale shift: the virtual IMU counts are at the widest range; a narrower range
    /// multiplies them (and saturates).
    fn scaled(&self, raw: &RawImuSample) -> ([i16; 3], [i16; 3]) {
        let afs = (self.b0(reg::ACCEL_CONFIG0) >> FS_SEL_SHIFT) & FS_SEL_MASK;
        let gfs = (self.b0(reg::GYRO_CONFIG0) >> FS_SEL_SHIFT) & FS_SEL_MASK;
        let sc = |c: i16, fs: u8| {
            (i32::from(c) << fs.min(FS_SEL_MASK)).clamp(i16::MIN as i32, i16::MAX as i32) as i16
        };
        (
            // Accelerometer codes above ±2 g are reserved.
            raw.acc
                .map(|c| sc(c, afs.min(map::AccelFullScale::G2.fs_sel()))),
            raw.gyr.map(|c| sc(c, gfs)),
        )
    }

    fn push_packet(&mut self, raw: &RawImuSample, s_ns: u64) {
        let mode = self.b0(reg::FIFO_CONFIG) >> FIFO_MODE_SHIFT;
        if mode == FIFO_MODE_BYPASS {
            return;
        }
        let cfg1 = self.b0(reg::FIFO_CONFIG1);
        let (acc, gyr) = self.scaled(raw);
        let big = self.b0(reg::INTF_CONFIG0) & SENSOR_DATA_BIG_ENDIAN != 0;
        let put = |out: &mut Vec<u8>, v: i16| {
            let b = if big {
                v.to_be_bytes()
            } else {
                v.to_le_bytes()
            };
            out.extend_from_slice(&b);
        };
        let temp = ((TEMPERATURE_C - f64::from(map::TEMP_OFFSET_C))
            * f64::from(map::FIFO_TEMP_LSB_PER_C))
        .round() as i8 as u8;
        let mut p = Vec::with_capacity(PACKET3_BYTES);
        match (cfg1 & FIFO_ACCEL_EN != 0, cfg1 & FIFO_GYRO_EN != 0) {
            (true, true) => {
                p.push(HEADER_ACCEL | HEADER_GYRO | HEADER_TIMESTAMP_ODR);
                acc.iter().for_each(|&v| put(&mut p, v));
                gyr.iter().for_each(|&v| put(&mut p, v));
                p.push(temp);
                let res_us = if self.b0(reg::TMST_CONFIG) & TMST_RES_16US != 0 {
                    16
                } else {
                    1
                };
                let ts = ((s_ns / 1000 / res_us) & 0xFFFF) as u16;
                p.extend_from_slice(&ts.to_be_bytes());
            }
            (true, false) => {
                p.push(HEADER_ACCEL);
                acc.iter().for_each(|&v| put(&mut p, v));
                p.push(temp);
            }
            (false, true) => {
                p.push(HEADER_GYRO);
                gyr.iter().for_each(|&v| put(&mut p, v));
                p.push(temp);
            }
            (false, false) => return,
        }
        if self.fifo.len() + p.len() > FIFO_BYTES {
            self.banks[0][reg::INT_STATUS as usize] |= INT_FIFO_FULL;
            if mode == FIFO_MODE_STREAM {
                // Stream mode: the oldest packet makes room.
                for _ in 0..p.len().min(self.fifo.len()) {
                    self.fifo.pop_front();
                }
            } else {
                return; // stop-on-full: the new packet is lost
            }
        }
        self.fifo.extend(p);
    }

    /// Fills the FIFO to capacity with copies of the newest sample (a scripted overflow).
    pub fn force_overflow(&mut self, t: u64) {
        let raw = self.last;
        let s = self.sensor_time(t);
        while self.fifo.len() + PACKET3_BYTES <= FIFO_BYTES {
            let before = self.fifo.len();
            self.push_packet(&raw, s);
            if self.fifo.len() == before {
                return;
            }
        }
        self.push_packet(&raw, s); // the one that does not fit
    }

    /// The last sample produced (what the data registers hold).
    pub fn last_sample(&self) -> RawImuSample {
        self.last
    }

    /// The next byte of a read burst comes from FIFO_DATA.
    pub fn reading_fifo(&self) -> bool {
        !self.first_byte
            && !self.write
            && self.addr == reg::FIFO_DATA
            && self.b0(reg::REG_BANK_SEL) & REG_BANK_SEL_MASK == 0
    }

    /// Bytes in the FIFO.
    pub fn fifo_len(&self) -> usize {
        self.fifo.len()
    }

    /// Chip select asserted at `t`.
    pub fn begin(&mut self, _t: u64) {
        self.first_byte = true;
        self.written.clear();
    }

    /// One byte clocked; returns MISO.
    pub fn byte(&mut self, mosi: u8, t: u64) -> u8 {
        if self.first_byte {
            self.first_byte = false;
            self.write = mosi & SPI_READ == 0;
            self.addr = mosi & SPI_ADDRESS;
            return 0x00;
        }
        let busy = t < self.busy_until;
        let a = self.addr;
        let bank = if a == reg::REG_BANK_SEL {
            0
        } else {
            (self.b0(reg::REG_BANK_SEL) & REG_BANK_SEL_MASK).min(BANKS as u8 - 1) as usize
        };
        if !(a == reg::FIFO_DATA && bank == 0) {
            self.addr = (a + 1) & SPI_ADDRESS;
        }
        if self.write {
            if !busy {
                self.written.push((a, mosi));
                self.write_reg(bank, a, mosi, t);
            }
            0x00
        } else if busy {
            0x00
        } else {
            self.read_reg(bank, a)
        }
    }

    /// Chip select released.
    pub fn end(&mut self, t: u64) {
        // A soft reset takes effect at the end of the write that requested it.
        if self.written.iter().any(|&(a, v)| {
            a == reg::DEVICE_CONFIG && v & SOFT_RESET_CONFIG != 0 && self.b0(reg::REG_BANK_SEL) == 0
        }) {
            self.reset_registers();
            self.busy_until = t + SOFT_RESET_NS;
        }
        self.written.clear();
    }

    fn read_reg(&mut self, bank: usize, a: u8) -> u8 {
        if bank != 0 {
            return self.banks[bank][a as usize];
        }
        match a {
            reg::WHO_AM_I => self.who_am_i,
            reg::INT_STATUS => {
                let v = self.b0(a);
                self.banks[0][a as usize] = 0;
                v
            }
            reg::FIFO_COUNTH | reg::FIFO_COUNTL => {
                let big = self.b0(reg::INTF_CONFIG0) & FIFO_COUNT_BIG_ENDIAN != 0;
                let (hi_reg, lo_reg) = if big {
                    (reg::FIFO_COUNTH, reg::FIFO_COUNTL)
                } else {
                    (reg::FIFO_COUNTL, reg::FIFO_COUNTH)
                };
                if a == reg::FIFO_COUNTH {
                    self.count_latch = self.fifo.len() as u16;
                }
                if a == hi_reg {
                    (self.count_latch >> 8) as u8
                } else {
                    debug_assert_eq!(a, lo_reg);
                    self.count_latch as u8
                }
            }
            reg::FIFO_DATA => self.fifo.pop_front().unwrap_or(FIFO_EMPTY_BYTE),
            r if (reg::TEMP_DATA1..reg::TEMP_DATA1 + 2).contains(&r) => {
                // TEMP_DATA: °C = T/132.48 + 25, big-endian.
                let t = ((TEMPERATURE_C - f64::from(map::TEMP_OFFSET_C))
                    * f64::from(map::TEMP_DATA_LSB_PER_C))
                .round() as i16;
                t.to_be_bytes()[(r - reg::TEMP_DATA1) as usize]
            }
            r if (reg::ACCEL_DATA_X1..reg::GYRO_DATA_X1 + 6).contains(&r) => {
                let (acc, gyr) = self.scaled(&self.last);
                let i = (r - reg::ACCEL_DATA_X1) as usize;
                let v = if i < 6 { acc[i / 2] } else { gyr[(i - 6) / 2] };
                let big = self.b0(reg::INTF_CONFIG0) & SENSOR_DATA_BIG_ENDIAN != 0;
                let b = if big {
                    v.to_be_bytes()
                } else {
                    v.to_le_bytes()
                };
                b[i % 2]
            }
            _ => self.b0(a),
        }
    }

    fn write_reg(&mut self, bank: usize, a: u8, v: u8, t: u64) {
        if bank != 0 {
            self.banks[bank][a as usize] = v;
            return;
        }
        match a {
            reg::WHO_AM_I | reg::INT_STATUS | reg::FIFO_COUNTH | reg::FIFO_COUNTL => {}
            reg::FIFO_DATA => {}
            reg::SIGNAL_PATH_RESET => {
                if v & FIFO_FLUSH != 0 {
                    self.fifo.clear();
                }
                // The flush and strobe bits clear themselves.
                self.banks[0][a as usize] = v & !(FIFO_FLUSH | TMST_STROBE);
            }
            reg::PWR_MGMT0 => {
                let was = self.period_us().is_some();
                self.banks[0][a as usize] = v;
                let on = self.period_us().is_some();
                if on && !was {
                    let startup = if self.gyro_on() {
                        GYRO_STARTUP_NS
                    } else {
                        ACCEL_STARTUP_NS
                    };
                    self.first_sample_s = Some(self.sensor_time(t) + startup);
                    self.next_sample = 0;
                } else if !on {
                    self.first_sample_s = None;
                }
            }
            _ => self.banks[0][a as usize] = v,
        }
    }
}
