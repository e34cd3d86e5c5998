//! Cost of the whole hub loop on the Cortex-M4F: retired instructions per 240 Hz output frame of
//! [`SensorApp`] — the 17 nodes' FIFOs and magnetometers read at 1 kHz through the real drivers
//! and the sampler, fusion, body, ground reaction forces, frame encoding, the host port polled
//! for commands and the watchdog fed. Run by `cargo xtask bench`:
//!
//! ```text
//! qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
//!     -semihosting-config enable=on,target=native -icount shift=0 -kernel bench_frame
//! ```
//!
//! The sensors are in-firmware fakes ([`FakePart`]) that answer the drivers' SPI transactions as
//! the ICM-42688-P and MMC5983MA register maps say (identity, configuration read back, reset,
//! FIFO count and timestamped packet-3 data at 1 kHz of part time, magnetometer status and
//! 18-bit data every 10 ms), with slowly varying counts and noise. Not through the QEMU board's
//! UART tunnel to stride-sim: its waiting would be counted.
//!
//! Counting: with `-icount shift=0` one retired instruction is 1 ns of virtual time; the CMSDK
//! timer 0 counts down at 25 MHz, 40 instructions a tick. The hub boots, gets `Calibrate`
//! (0.5–0.75 s) and `Start` through its host port, and runs `WARMUP_US`; from the first frame
//! after that to the last frame of the run the timer is read at every frame.
//!
//! The fakes' own cost is removed: after the run the same transactions (same shapes, same
//! magnetometer polling rule as the sampler, checked by count) are issued to fresh fakes with
//! no app around them, and a loop of the same structure over a device that does nothing is
//! subtracted from that; the difference per tick is the fakes' cost, taken off every tick of the
//! measured span.
//!
//! Output (parsed by xtask):
//!
//! ```text
//! bench frame frames=<n> ticks=<n> gross=<instr> fake=<instr> per_frame=<n> min=<n> max=<n> \
//!     fake_per_tick=<n> transactions=<n> replay_transactions=<n> failed=<mask> calibrated=<0|1> \
//!     streaming=<0|1> samples=<n> bytes_out=<n> skipped=<n>
//! bench frame-breakdown frames=<n> ticks=<n> sampler=<n> fusion=<n> fusion_ingest=<n> \
//!     fusion_frame=<n> body_grf=<n> encode=<n> calibrated=<0|1>
//! bench frame done
//! ```
//!
//! `per_frame`, `min`, `max` are net of the fakes (min/max over single frame intervals of 4 or
//! 5 ticks, the fakes' mean cost per tick removed). The breakdown (per frame, see
//! [`breakdown`]) is a second run; the headline minus its sum is the hub and app around the
//! pipeline (health, command poll, output buffers, watchdog).

#![no_std]
#![no_main]

use core::cell::Cell;
use core::convert::Infallible;
use core::hint::black_box;
use core::panic::PanicInfo;

use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, heprintln, hprintln};
use embedded_hal::delay::DelayNs;
use embedded_hal::spi::{ErrorType, Operation, SpiDevice};
use stride_core::body::SEGMENT_COUNT;
use stride_core::pipeline::{Pipeline, PipelineConfig};
use stride_core::protocol::{encode, Encoder, HostMessage, MAX_WIRE};
use stride_core::sensors::icm42688 as icm;
use stride_core::sensors::mmc5983 as mag;
use stride_core::time::Instant;
use stride_firmware::boards::qemu;
use stride_firmware::boards::qemu::timer;
use stride_firmware::drivers::Blocking;
use stride_firmware::sampler::Sampler;
use stride_firmware::sensor_app::SensorApp;
use stride_firmware::transfers::Immediate;
use stride_firmware::watchdog::CountingWatchdog;

/// The hub's sample period, µs.
const TICK_US: u64 = 1000;
/// Calibration window (the subject "stands" through it).
const CALIBRATE_START_US: u64 = 500_000;
const CALIBRATE_WINDOW_US: u32 = 250_000;
/// Measuring starts at the first frame after this.
/// Past the filters' start-up: their inclination low-pass runs a cheaper running mean for its
/// first `FilterParams::tau_acc` (3 s), which a hub on the body has long left.
const WARMUP_US: u64 = 4_000_000;
/// Length of the run after boot.
const RUN_US: u64 = 6_500_000;

// ---- The fake parts --------------------------------------------------------------------------

// The parts' register maps are stride-core's (`stride_core::sensors`); both read with bit 7.
const READ: u8 = icm::SPI_READ;
const _: () = assert!(icm::SPI_READ == mag::SPI_READ);
// ICM-42688-P (DS-000347 §§ 13–14)
const IMU_DEVICE_CONFIG: u8 = icm::reg::DEVICE_CONFIG;
const IMU_INT_STATUS: u8 = icm::reg::INT_STATUS;
const IMU_FIFO_COUNTH: u8 = icm::reg::FIFO_COUNTH;
const IMU_FIFO_COUNTL: u8 = icm::reg::FIFO_COUNTL;
const IMU_FIFO_DATA: u8 = icm::reg::FIFO_DATA;
const IMU_SIGNAL_PATH_RESET: u8 = icm::reg::SIGNAL_PATH_RESET;
const IMU_PWR_MGMT0: u8 = icm::reg::PWR_MGMT0;
const IMU_WHO_AM_I: u8 = icm::reg::WHO_AM_I;
const IMU_PACKET_BYTES: usize = icm::PACKET3_BYTES;
const IMU_FIFO_PACKETS: u16 = icm::FIFO_BYTES / IMU_PACKET_BYTES as u16;
/// 1 g in accelerometer counts at the hub's range.
const IMU_ONE_G: i32 = icm::HUB_ACCEL_FS.counts_per_g() as i32;
/// The FIFO read's first burst: status, count and one packet.
const IMU_HEAD_READ: usize = icm::FIFO_HEAD_BYTES + IMU_PACKET_BYTES;
// MMC5983MA (datasheet rev. A)
const MAG_STATUS: u8 = mag::reg::STATUS;
const MAG_CONTROL1: u8 = mag::reg::CONTROL1;
const MAG_CONTROL2: u8 = mag::reg::CONTROL2;
const MAG_PRODUCT_ID: u8 = mag::reg::PRODUCT_ID;
const MAG_PERIOD_US: u64 = mag::HUB_RATE.period_us() as u64;

/// What all the fakes share: hub time, µs, and the transactions served.
struct Bus {
    now: Cell<u64>,
    transactions: Cell<u32>,
}

#[derive(Clone, Copy, PartialEq, Eq)]
enum Kind {
    Imu,
    Mag,
}

/// One sensor part on its own chip select: a register file and, for the IMU, a FIFO of
/// packets generated on demand.
struct FakePart<'a> {
    now: &'a Cell<u64>,
    transactions: &'a Cell<u32>,
    kind: Kind,
    node: u8,
    regs: [u8; 128],
    /// IMU: hub time of the next packet (None: sensors off); magnetometer: of the next
    /// measurement (None: not in continuous mode).
    next_at: Option<u64>,
    /// IMU: packets in the FIFO, packets generated so far.
    pending: u16,
    sample: u32,
    /// The FIFO packet being read out and how far.
    out: [u8; IMU_PACKET_BYTES],
    out_pos: usize,
    rng: u32,
}

impl<'a> FakePart<'a> {
    fn new(bus: &'a Bus, kind: Kind, node: u8) -> Self {
        let mut p = FakePart {
            now: &bus.now,
            transactions: &bus.transactions,
            kind,
            node,
            regs: [0; 128],
            next_at: None,
            pending: 0,
            sample: 0,
            out: [0; IMU_PACKET_BYTES],
            out_pos: IMU_PACKET_BYTES,
            rng: 0x9e37_79b9 ^ (u32::from(node) << 8) ^ kind as u32,
        };
        p.reset();
        p
    }

    fn reset(&mut self) {
        self.regs = [0; 128];
        match self.kind {
            Kind::Imu => self.regs[usize::from(IMU_WHO_AM_I)] = icm::WHO_AM_I_VALUE,
            Kind::Mag => self.regs[usize::from(MAG_PRODUCT_ID)] = mag::PRODUCT_ID_VALUE,
        }
        self.next_at = None;
        self.pending = 0;
        self.out_pos = IMU_PACKET_BYTES;
    }

    /// Noise in [-4, 3].
    fn noise(&mut self) -> i32 {
        self.rng = self.rng.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (self.rng >> 29) as i32 - 4
    }

    /// A slow triangle wave of period `period` samples and amplitude `amp`.
    fn wave(k: u32, period: u32, amp: i32) -> i32 {
        let p = (k % period) as i32;
        let half = (period / 2) as i32;
        let tri = if p < half { p } else { 2 * half - p }; // 0..half..0
        (2 * tri - half) * amp / half
    }

    /// Brings the part's state up to hub time: FIFO packets or the magnetometer's done flag.
    fn advance(&mut self) {
        let now = self.now.get();
        let Some(mut next) = self.next_at else {
            return;
        };
        match self.kind {
            Kind::Imu => {
                while next <= now {
                    if self.pending < IMU_FIFO_PACKETS {
                        self.pending += 1;
                    } else {
                        self.regs[usize::from(IMU_INT_STATUS)] |= icm::INT_FIFO_FULL;
                    }
                    next += TICK_US;
                }
            }
            Kind::Mag => {
                if next <= now {
                    while next <= now {
                        next += MAG_PERIOD_US;
                    }
                    self.measure();
                }
            }
        }
        self.next_at = Some(next);
    }

    /// A magnetometer measurement: a field of about (20, 0, −45) µT turning slowly, 18-bit
    /// offset-binary codes (16384 counts/G = 163.84 counts/µT).
    fn measure(&mut self) {
        self.sample = self.sample.wrapping_add(1);
        let k = self.sample + u32::from(self.node) * 13;
        let f = [
            20 * 164 + Self::wave(k, 300, 800) + self.noise() * 8,
            Self::wave(k + 75, 300, 800) + self.noise() * 8,
            -45 * 164 + self.noise() * 8,
        ];
        let c = f.map(|x| (mag::NULL_FIELD_18 as i32 + x) as u32);
        let r = &mut self.regs;
        for i in 0..3 {
            r[2 * i] = (c[i] >> mag::OUT0_SHIFT) as u8;
            r[2 * i + 1] = (c[i] >> mag::OUT1_SHIFT) as u8;
        }
        let low = |c: u32, shift: u32| (c as u8 & mag::XYZOUT2_MASK) << shift;
        let [sx, sy, sz] = mag::XYZOUT2_SHIFT;
        r[usize::from(mag::reg::XYZOUT2)] = low(c[0], sx) | low(c[1], sy) | low(c[2], sz);
        r[usize::from(MAG_STATUS)] |= mag::MEAS_M_DONE;
    }

    /// The next FIFO packet 3 into `out`: gravity on z with a slow sway, a slow rotation rate,
    /// noise on every axis (2048 counts/g, 16.4 counts/(°/s)), the part's µs timestamp.
    fn next_packet(&mut self) {
        self.pending -= 1;
        let k = self.sample;
        self.sample = self.sample.wrapping_add(1);
        let phase = u32::from(self.node) * 97;
        let acc = [
            Self::wave(k + phase, 2000, 200) + self.noise(),
            Self::wave(k + phase + 500, 2000, 200) + self.noise(),
            IMU_ONE_G + self.noise(),
        ];
        let gyr = [
            Self::wave(k + phase + 500, 2000, 100) + self.noise(),
            Self::wave(k + phase, 2000, 100) + self.noise(),
            self.noise(),
        ];
        let ts = (k.wrapping_mul(1000) + phase) as u16;
        self.out[0] = icm::HEADER_PACKET3;
        for (i, v) in acc.iter().chain(&gyr).enumerate() {
            let b = (*v as i16).to_be_bytes();
            self.out[icm::PACKET3_ACCEL + 2 * i] = b[0];
            self.out[icm::PACKET3_ACCEL + 1 + 2 * i] = b[1];
        }
        self.out[icm::PACKET3_TEMP] = 10;
        self.out[icm::PACKET3_TIMESTAMP..].copy_from_slice(&ts.to_be_bytes());
        self.out_pos = 0;
    }

    fn fifo_byte(&mut self) -> u8 {
        if self.out_pos == IMU_PACKET_BYTES {
            if self.pending == 0 {
                return icm::FIFO_EMPTY_BYTE;
            }
            self.next_packet();
        }
        let b = self.out[self.out_pos];
        self.out_pos += 1;
        b
    }

    fn read_reg(&mut self, addr: &mut u8) -> u8 {
        let a = *addr & icm::SPI_ADDRESS;
        let v = match (self.kind, a) {
            (Kind::Imu, IMU_FIFO_DATA) => return self.fifo_byte(), // no auto-increment
            (Kind::Imu, IMU_INT_STATUS) => {
                let s = self.regs[usize::from(a)];
                self.regs[usize::from(a)] = 0; // clear on read
                s
            }
            (Kind::Imu, IMU_FIFO_COUNTH) => ((self.pending * IMU_PACKET_BYTES as u16) >> 8) as u8,
            (Kind::Imu, IMU_FIFO_COUNTL) => (self.pending * IMU_PACKET_BYTES as u16) as u8,
            _ => self.regs[usize::from(a)],
        };
        *addr = addr.wrapping_add(1);
        v
    }

    fn write_reg(&mut self, addr: u8, v: u8) {
        match (self.kind, addr) {
            (Kind::Imu, IMU_DEVICE_CONFIG) if v & icm::SOFT_RESET_CONFIG != 0 => {
                return self.reset()
            }
            (Kind::Imu, IMU_SIGNAL_PATH_RESET) if v & icm::FIFO_FLUSH != 0 => {
                self.pending = 0;
                self.out_pos = IMU_PACKET_BYTES;
                return;
            }
            // The first packet one period after the sensors come on, offset per node.
            (Kind::Imu, IMU_PWR_MGMT0)
                if v & icm::HUB_PWR_MGMT0 == icm::HUB_PWR_MGMT0 && self.next_at.is_none() =>
            {
                self.next_at =
                    Some(self.now.get() + TICK_US + (u64::from(self.node) * 37) % TICK_US);
            }
            (Kind::Mag, MAG_STATUS) => {
                self.regs[usize::from(addr)] &= !v; // write 1 to clear
                return;
            }
            (Kind::Mag, MAG_CONTROL1) if v & mag::SW_RST != 0 => return self.reset(),
            (Kind::Mag, MAG_CONTROL2) => {
                self.next_at = (v & mag::CMM_EN != 0).then(|| self.now.get() + MAG_PERIOD_US);
            }
            _ => {}
        }
        self.regs[usize::from(addr & icm::SPI_ADDRESS)] = v;
    }
}

impl ErrorType for FakePart<'_> {
    type Error = Infallible;
}

impl SpiDevice for FakePart<'_> {
    fn transaction(&mut self, ops: &mut [Operation<'_, u8>]) -> Result<(), Infallible> {
        self.transactions.set(self.transactions.get() + 1);
        self.advance();
        // First byte: the address with the read bit; then data in or out.
        let mut addr: Option<u8> = None;
        let mut reading = false;
        for op in ops.iter_mut() {
            match op {
                Operation::Write(bytes) => {
                    for &b in bytes.iter() {
                        match addr {
                            None => {
                                reading = b & READ != 0;
                                addr = Some(b & icm::SPI_ADDRESS);
                            }
                            Some(a) if !reading => {
                                self.write_reg(a, b);
                                addr = Some(a.wrapping_add(1) & icm::SPI_ADDRESS);
                            }
                            Some(_) => {}
                        }
                    }
                }
                Operation::Read(buf) => {
                    let mut a = addr.unwrap_or(0);
                    for b in buf.iter_mut() {
                        *b = self.read_reg(&mut a);
                    }
                    addr = Some(a);
                }
                Operation::Transfer(..) | Operation::TransferInPlace(..) => {}
                Operation::DelayNs(ns) => self.now.set(self.now.get() + u64::from(*ns) / 1000),
            }
        }
        Ok(())
    }
}

/// Waits by moving the fake time on.
struct FakeDelay<'a>(&'a Cell<u64>);

impl DelayNs for FakeDelay<'_> {
    fn delay_ns(&mut self, ns: u32) {
        self.0.set(self.0.get() + u64::from(ns).div_ceil(1000));
    }
}

/// The host port: command bytes queued in, everything written counted and dropped (a real board
/// hands them to a UART DMA buffer).
struct HostPort {
    rx: [u8; 3 * MAX_WIRE],
    rx_len: usize,
    rx_pos: usize,
    written: u32,
}

impl embedded_io::ErrorType for HostPort {
    type Error = Infallible;
}

impl embedded_io::Read for HostPort {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Infallible> {
        let n = buf.len().min(self.rx_len - self.rx_pos);
        buf[..n].copy_from_slice(&self.rx[self.rx_pos..self.rx_pos + n]);
        self.rx_pos += n;
        Ok(n)
    }
}

impl embedded_io::ReadReady for HostPort {
    fn read_ready(&mut self) -> Result<bool, Infallible> {
        Ok(self.rx_pos < self.rx_len)
    }
}

impl embedded_io::Write for HostPort {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Infallible> {
        self.written = self.written.wrapping_add(buf.len() as u32);
        black_box(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> Result<(), Infallible> {
        Ok(())
    }
}

/// A device that answers nothing: the replay loop's baseline.
struct NullPart;

impl ErrorType for NullPart {
    type Error = Infallible;
}

impl SpiDevice for NullPart {
    fn transaction(&mut self, ops: &mut [Operation<'_, u8>]) -> Result<(), Infallible> {
        black_box(ops);
        Ok(())
    }
}

/// The sampler's transactions for one node and tick, as its drivers issue them: the FIFO read
/// (status, count and one speculative packet in one burst) and, from the 9th tick after the
/// last magnetometer reading, the status poll, then data and the clear. `mag_done` says if a
/// status read found a measurement (decided by the device when it is a fake).
#[inline(always)]
fn replay_node<S: SpiDevice>(
    imu: &mut S,
    mag: &mut S,
    mag_age: &mut u8,
    scratch: &mut [u8; IMU_HEAD_READ],
    mag_done: impl Fn(u8, u8) -> bool,
) {
    let _ = imu.transaction(&mut [
        Operation::Write(&[READ | IMU_INT_STATUS]),
        Operation::Read(scratch),
    ]);
    *mag_age = mag_age.saturating_add(1);
    if *mag_age < 9 {
        return;
    }
    let mut status = [0u8];
    let _ = mag.transaction(&mut [
        Operation::Write(&[READ | MAG_STATUS]),
        Operation::Read(&mut status),
    ]);
    if mag_done(status[0], *mag_age) {
        let mut out = [0u8; mag::XYZ_BYTES];
        let _ = mag.transaction(&mut [
            Operation::Write(&[READ | mag::reg::XOUT0]),
            Operation::Read(&mut out),
        ]);
        let _ = mag.write(&[MAG_STATUS, mag::MEAS_M_DONE]);
        black_box(&out);
        *mag_age = 0;
    }
}

/// `ticks` ticks of the sampler's transactions against `fakes`.
fn replay<'a>(
    bus: &Bus,
    fakes: &mut [(FakePart<'a>, FakePart<'a>); SEGMENT_COUNT],
    ages: &mut [u8; SEGMENT_COUNT],
    scratch: &mut [u8; IMU_HEAD_READ],
    ticks: u32,
) {
    for _ in 0..ticks {
        bus.now.set(bus.now.get() + TICK_US);
        for ((imu, mag), age) in fakes.iter_mut().zip(ages.iter_mut()) {
            replay_node(imu, mag, age, scratch, |s, _| s & 1 != 0);
        }
    }
}

/// Fresh fakes configured as the drivers leave them.
fn configured_fakes(bus: &Bus) -> [(FakePart<'_>, FakePart<'_>); SEGMENT_COUNT] {
    core::array::from_fn(|i| {
        let mut imu = FakePart::new(bus, Kind::Imu, i as u8);
        let mut mag = FakePart::new(bus, Kind::Mag, i as u8);
        let _ = imu.write(&[
            IMU_PWR_MGMT0,
            icm::HUB_PWR_MGMT0,
            icm::HUB_GYRO_CONFIG0,
            icm::HUB_ACCEL_CONFIG0,
        ]);
        let _ = mag.write(&[MAG_CONTROL2, mag::HUB_CONTROL2]);
        (imu, mag)
    })
}

/// Frames measured at most (2.5 s at 240 Hz, with room).
const MAX_FRAMES: usize = 1024;

#[entry]
fn main() -> ! {
    timer::start();
    let bus = Bus {
        now: Cell::new(0),
        transactions: Cell::new(0),
    };
    let now = &bus.now;
    let devices = core::array::from_fn(|i| {
        (
            Blocking(FakePart::new(&bus, Kind::Imu, i as u8)),
            Blocking(FakePart::new(&bus, Kind::Mag, i as u8)),
        )
    });
    let mut app = SensorApp::new(qemu::IDENTITY, Sampler::new(devices));
    let mut watchdog = CountingWatchdog::default();
    let mut host = HostPort {
        rx: [0; 3 * MAX_WIRE],
        rx_len: 0,
        rx_pos: 0,
        written: 0,
    };
    let Ok(()) = app.boot(&mut host, &mut FakeDelay(now), || now.get(), &mut Immediate);
    let t0 = now.get();
    let commands = [
        HostMessage::Calibrate {
            start_us: t0 + CALIBRATE_START_US,
            window_us: CALIBRATE_WINDOW_US,
        },
        HostMessage::Start,
    ];
    for (seq, cmd) in commands.iter().enumerate() {
        let Ok(n) = encode(cmd, seq as u32, &mut host.rx[host.rx_len..]) else {
            panic!("command does not fit the host port's buffer");
        };
        host.rx_len += n;
    }

    // The loop as a board runs it: commands, then one tick per millisecond. At every frame
    // after the warm-up: the instruction count and the ticks since the last frame.
    let warm = t0 + WARMUP_US;
    let end = t0 + RUN_US;
    let mut spans = [(0u32, 0u8); MAX_FRAMES];
    let mut n_spans = 0usize;
    // (instructions, time, transactions) at the first and the last measured frame.
    let mut first: Option<(u32, u64, u32)> = None;
    let mut last = (0u32, 0u64, 0u32);
    let mut frames_seen = 0u32;
    let mut frames_measured = 0u32;
    while now.get() < end {
        now.set(now.get() + TICK_US);
        let t = Instant::from_micros(now.get());
        let Ok(_) = app.poll_commands(&mut host);
        let Ok(()) = app.tick(t, &mut host, &mut watchdog, &mut Immediate);
        let frames = app.hub().pipeline().counters().frames;
        if frames == frames_seen {
            continue;
        }
        frames_seen = frames;
        let i = timer::instructions();
        if now.get() < warm {
            continue;
        }
        let here = (i, now.get(), bus.transactions.get());
        if first.is_none() {
            first = Some(here);
        } else if n_spans < MAX_FRAMES {
            let ticks = ((here.1 - last.1) / TICK_US) as u8;
            spans[n_spans] = (here.0.wrapping_sub(last.0), ticks);
            n_spans += 1;
            frames_measured += 1;
        }
        last = here;
    }
    let Some(first) = first else {
        panic!("no frame after the warm-up");
    };
    let gross = last.0.wrapping_sub(first.0);
    let ticks = ((last.1 - first.1) / TICK_US) as u32;
    let transactions = last.2 - first.2;

    // The fakes' cost: the same transactions over as many ticks without the app, minus the
    // same loop over devices that do nothing.
    let replay_bus = Bus {
        now: Cell::new(first.1),
        transactions: Cell::new(0),
    };
    let mut fakes = configured_fakes(&replay_bus);
    let mut scratch = [0u8; IMU_HEAD_READ];
    // Run the parts into the state they had (FIFO phase, magnetometer schedule) for a second.
    let mut ages = [9u8; SEGMENT_COUNT];
    replay(&replay_bus, &mut fakes, &mut ages, &mut scratch, 1000);
    replay_bus.transactions.set(0);
    let i0 = timer::instructions();
    replay(&replay_bus, &mut fakes, &mut ages, &mut scratch, ticks);
    let with_fakes = timer::instructions().wrapping_sub(i0);
    let replay_transactions = replay_bus.transactions.get();
    black_box(&scratch);

    let mut nulls: [(NullPart, NullPart); SEGMENT_COUNT] =
        core::array::from_fn(|_| (NullPart, NullPart));
    let mut ages = [9u8; SEGMENT_COUNT];
    let i0 = timer::instructions();
    for _ in 0..ticks {
        replay_bus.now.set(replay_bus.now.get() + TICK_US);
        for ((imu, mag), age) in nulls.iter_mut().zip(ages.iter_mut()) {
            replay_node(imu, mag, age, &mut scratch, |_, age| age >= 10);
        }
    }
    let without = timer::instructions().wrapping_sub(i0);
    black_box(&scratch);
    let fake = with_fakes.saturating_sub(without);
    let fake_per_tick = fake / ticks.max(1);

    let net = gross.saturating_sub(fake);
    let per_frame = (net + frames_measured / 2) / frames_measured.max(1);
    let (mut min, mut max) = (u32::MAX, 0u32);
    for &(d, t) in &spans[..n_spans] {
        let d = d.saturating_sub(fake_per_tick * u32::from(t));
        min = min.min(d);
        max = max.max(d);
    }
    let health = app.sampler().health();
    let samples: u32 = (0..SEGMENT_COUNT)
        .filter_map(|i| app.sampler().node(i))
        .map(|n| n.samples)
        .sum();
    hprintln!(
        "bench frame frames={} ticks={} gross={} fake={} per_frame={} min={} max={} \
         fake_per_tick={} transactions={} replay_transactions={} failed={:#x} calibrated={} \
         streaming={} samples={} bytes_out={} skipped={}",
        frames_measured,
        ticks,
        gross,
        fake,
        per_frame,
        min,
        max,
        fake_per_tick,
        transactions,
        replay_transactions,
        health.failed,
        u8::from(app.hub().pipeline().is_calibrated()),
        u8::from(app.hub().is_streaming()),
        samples,
        host.written,
        app.hub().pipeline().counters().frames_skipped,
    );
    breakdown(fake_per_tick);
    hprintln!("bench frame done");
    debug::exit(debug::EXIT_SUCCESS);
    halt()
}

/// Where the loop's instructions go: the same start-up and measured span again, with the
/// sampler and two pipelines driven directly (one calibrated as the hub's, one never
/// calibrated, which skips body kinematics and GRF), and the frame encoded as the hub does.
/// Per frame, over the same span as the headline figure; the fakes' cost is taken off the
/// sampler's share.
fn breakdown(fake_per_tick: u32) {
    let bus = Bus {
        now: Cell::new(0),
        transactions: Cell::new(0),
    };
    let now = &bus.now;
    let devices = core::array::from_fn(|i| {
        (
            Blocking(FakePart::new(&bus, Kind::Imu, i as u8)),
            Blocking(FakePart::new(&bus, Kind::Mag, i as u8)),
        )
    });
    let mut sampler = Sampler::new(devices);
    sampler.boot(&mut FakeDelay(now), || now.get(), &mut Immediate);
    let t0 = now.get();
    let mut calibrated = Pipeline::new(PipelineConfig::default());
    let mut plain = Pipeline::new(PipelineConfig::default());
    calibrated.calibrate(
        Instant::from_micros(t0 + CALIBRATE_START_US),
        CALIBRATE_WINDOW_US,
    );
    let mut encoder = Encoder::new();
    // Sums since the last frame, committed at each frame so the span ends at the last frame.
    let mut pending = [0u32; 4];
    let mut total = [0u32; 4]; // sampler, calibrated pipeline, plain pipeline, encode
    let (mut ticks, mut pending_ticks, mut frames) = (0u32, 0u32, 0u32);
    let mut measuring = false;
    let mut seq = 0u32;
    // The plain pipeline on ticks without a frame: only the per-sample ingest (strapdown).
    let mut ingest_only = (0u32, 0u32);
    while now.get() < t0 + RUN_US {
        now.set(now.get() + TICK_US);
        let t = Instant::from_micros(now.get());
        let i0 = timer::instructions();
        let set = sampler.tick(t, &mut Immediate);
        let i1 = timer::instructions();
        let frame = calibrated.push(&set);
        let i2 = timer::instructions();
        black_box(plain.push(&set));
        let i3 = timer::instructions();
        let mut i4 = i3;
        if let Some(f) = frame {
            black_box(encoder.encode_frame(f, seq).map(|b| b.len()).ok());
            seq = seq.wrapping_add(1);
            i4 = timer::instructions();
        }
        let costs = [
            i1.wrapping_sub(i0),
            i2.wrapping_sub(i1),
            i3.wrapping_sub(i2),
            i4.wrapping_sub(i3),
        ];
        if measuring {
            for (p, c) in pending.iter_mut().zip(costs) {
                *p += c;
            }
            pending_ticks += 1;
            if frame.is_none() {
                ingest_only = (ingest_only.0 + costs[2], ingest_only.1 + 1);
            }
        }
        if frame.is_some() && now.get() >= t0 + WARMUP_US {
            if measuring {
                for (t, p) in total.iter_mut().zip(&mut pending) {
                    *t += core::mem::take(p);
                }
                ticks += core::mem::take(&mut pending_ticks);
                frames += 1;
            }
            // The span starts after the first frame past the warm-up, as the headline's.
            measuring = true;
        }
    }
    let [sampling, with_body, without_body, encoding] = total;
    let per = |x: u32| (x + frames / 2) / frames.max(1);
    let ingest =
        (u64::from(ingest_only.0) * u64::from(ticks) / u64::from(ingest_only.1.max(1))) as u32;
    hprintln!(
        "bench frame-breakdown frames={} ticks={} sampler={} fusion={} fusion_ingest={} \
         fusion_frame={} body_grf={} encode={} calibrated={}",
        frames,
        ticks,
        per(sampling.saturating_sub(fake_per_tick * ticks)),
        per(without_body),
        per(ingest),
        per(without_body.saturating_sub(ingest)),
        per(with_body.saturating_sub(without_body)),
        per(encoding),
        u8::from(calibrated.is_calibrated()),
    );
}

#[panic_handler]
fn panic(info: &PanicInfo) -> ! {
    heprintln!("bench_frame panicked: {}", info);
    debug::exit(debug::EXIT_FAILURE);
    halt()
}

/// cortex-m-rt requires this handler to be an `unsafe fn`; it does nothing unsafe.
#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    heprintln!("bench_frame: hard fault at pc {:#010x}", frame.pc());
    debug::exit(debug::EXIT_FAILURE);
    halt()
}

fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}
