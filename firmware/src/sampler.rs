//! The sensor scheduler: every 1 kHz tick it reads all 17 nodes' FIFOs and magnetometers,
//! aligns the samples to the tick, watches each sensor's health and re-initialises failed
//! sensors in the background while the others go on.
//!
//! Time is passed in: [`Sampler::tick`] gets the hub's time; nothing here reads a clock. Only
//! [`Sampler::boot`] waits (through `DelayNs`), once for all nodes; a re-initialisation at run
//! time is a state machine over ticks, so it never stalls the other nodes' reads.
//!
//! The nodes of a tick run side by side ([`crate::transfers`]): each node's transfers come in
//! the same order as ever, while the board may carry every node's next transfer at once (the
//! QEMU tunnel sends them in one message). Nodes share nothing, so with transfers that finish at
//! once (one node after the other) the result is the same.
//!
//! Time alignment. Each part samples on its own oscillator and stamps every FIFO packet with
//! its own 16-bit µs clock. A read returns the packets since the last one; their timestamps
//! say how far apart they were taken. The newest is the node's sample for this tick; an older
//! one in the same read (a part running fast delivers 1005 packets per hub second at +0.5 %,
//! or a backlog after a missed read) belongs to a tick that has passed and is dropped, counted
//! in [`NodeHealth::dropped`]. Timestamps also check the data: a step that is not a whole
//! number of sample periods (within the part's jitter) marks a corrupt packet, and unwrapped
//! they give each part's clock error against the hub's ([`NodeHealth::clock_ppm`]).
//!
//! Health. A node is `Running` when it delivers; anything else flags it `FAILED` in every
//! frame. Faults counted per node: failed transfers (`bus_errors`); and as `faults`: lost
//! (nothing answers after [`SILENT_TICKS`] reads without data, or [`ERROR_STREAK`] failed
//! transfers in a row), a wrong part, FIFO overflow, corrupt packets, stuck output
//! ([`STUCK_SAMPLES`] identical samples; real MEMS noise never repeats that long). A lost
//! node is probed every [`RETRY_US`]; once it answers it is reset and configured, and counted
//! in `reinits` when its first sample arrives.

use crate::drivers::icm42688::{self, FifoRead, Icm42688, Packet, MAX_PACKETS, SCRATCH_BYTES};
use crate::drivers::mmc5983::{self, Mmc5983};
use crate::drivers::{ErrorKind, SensorError, SensorSpi};
use crate::transfers::{self, Progress};
use embedded_hal::delay::DelayNs;
use stride_core::body::SEGMENT_COUNT;
use stride_core::hub::SensorHealth;
use stride_core::imu::{RawImuSample, SampleSet};
use stride_core::time::Instant;

/// Reads without a packet before the node is probed.
pub const SILENT_TICKS: u8 = 3;
/// Failed transfers in a row before the node is re-initialised.
pub const ERROR_STREAK: u8 = 3;
/// Identical consecutive samples that mean stuck output.
pub const STUCK_SAMPLES: u16 = 100;
/// Interval between probes of a lost node, µs.
pub const RETRY_US: u64 = 10_000;
/// A configured node that has not delivered after this long is lost again, µs (the gyro
/// needs 30 ms from off to data).
pub const START_TIMEOUT_US: u64 = 100_000;
/// Time from reset to configure: the magnetometer's 10 ms (the IMU needs 1 ms), µs.
const RESET_WAIT_US: u64 = (mmc5983::RESET_NS / 1000) as u64;
/// Ticks after a magnetometer reading before its status is polled again (100 Hz output).
const MAG_POLL_AFTER: u8 = 9;
/// Sample period of the parts at 1 kHz, in their clock's µs.
const PERIOD_US: u16 = 1000;
/// Allowed deviation of a timestamp step from whole periods, µs.
const STEP_TOLERANCE_US: u16 = 8;
/// Longest plausible step between two good packets (a few missed reads), µs.
const MAX_STEP_US: u16 = 32 * PERIOD_US;

/// Where a node is in its life.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Not answering (or the wrong part); probed again at `retry_at`.
    Lost {
        /// Time of the next probe, µs.
        retry_at: u64,
    },
    /// Reset issued; configured at `ready_at`.
    Resetting {
        /// Time to configure, µs.
        ready_at: u64,
    },
    /// Configured at `since`; waiting for its first sample.
    Starting {
        /// Time it was configured, µs.
        since: u64,
    },
    /// Delivering samples.
    Running,
}

/// One node's counters and state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct NodeHealth {
    /// Where the node is in its life.
    pub phase: Phase,
    /// Failed SPI transfers (IMU and magnetometer).
    pub bus_errors: u16,
    /// Times the node was lost (including absent at boot).
    pub lost: u16,
    /// Times a wrong part answered.
    pub wrong_part: u16,
    /// FIFO overflows.
    pub overflows: u16,
    /// Packets dropped as corrupt (header, invalid data, timestamp step).
    pub corrupt: u16,
    /// Stuck-output detections.
    pub stuck: u16,
    /// Configured parts that never delivered.
    pub start_timeouts: u16,
    /// Re-initialisations that brought the node back.
    pub reinits: u16,
    /// Valid packets not used because a newer one came in the same read.
    pub dropped: u32,
    /// Samples delivered.
    pub samples: u32,
    /// The node's magnetometer is working.
    pub mag_ok: bool,
    /// The part's clock error against the hub's, ppm (from ≥ 1 s of timestamps; refreshed every
    /// 64 samples).
    pub clock_ppm: Option<i32>,
}

impl NodeHealth {
    const NEW: NodeHealth = NodeHealth {
        phase: Phase::Lost { retry_at: 0 },
        bus_errors: 0,
        lost: 0,
        wrong_part: 0,
        overflows: 0,
        corrupt: 0,
        stuck: 0,
        start_timeouts: 0,
        reinits: 0,
        dropped: 0,
        samples: 0,
        mag_ok: false,
        clock_ppm: None,
    };

    /// Faults other than failed transfers.
    pub fn faults(&self) -> u16 {
        self.lost
            .saturating_add(self.wrong_part)
            .saturating_add(self.overflows)
            .saturating_add(self.corrupt)
            .saturating_add(self.stuck)
            .saturating_add(self.start_timeouts)
    }
}

/// Unwraps the part's 16-bit timestamps and relates them to hub time.
#[derive(Clone, Copy, Debug, Default)]
struct PartClock {
    /// Last good timestamp.
    last: Option<u16>,
    /// Unwrapped part µs of the last good packet.
    part_us: u64,
    /// (hub µs, part µs) at the first packet since (re)start.
    origin: Option<(u64, u64)>,
}

impl PartClock {
    /// Accepts `ts` if its step from the last good one is whole periods.
    fn accept(&mut self, ts: u16) -> bool {
        let Some(last) = self.last else {
            self.last = Some(ts);
            return true;
        };
        let step = ts.wrapping_sub(last);
        let r = step % PERIOD_US;
        let whole = r <= STEP_TOLERANCE_US || r >= PERIOD_US - STEP_TOLERANCE_US;
        if step == 0 || step > MAX_STEP_US || !whole {
            return false;
        }
        self.last = Some(ts);
        self.part_us += u64::from(step);
        true
    }

    fn restart(&mut self) {
        *self = PartClock::default();
    }

    /// Clock error in ppm once a second of hub time has passed since the origin.
    fn ppm(&mut self, hub_us: u64) -> Option<i32> {
        let (h0, p0) = *self.origin.get_or_insert((hub_us, self.part_us));
        let dh = hub_us.checked_sub(h0)?;
        if dh < 1_000_000 {
            return None;
        }
        let dp = self.part_us.checked_sub(p0)? as i64;
        Some(((dp - dh as i64) * 1_000_000 / dh as i64) as i32)
    }
}

struct Node<S> {
    imu: Icm42688<S>,
    mag: Mmc5983<S>,
    health: NodeHealth,
    clock: PartClock,
    /// Reads in a row without a packet, failed transfers in a row.
    silent: u8,
    errors: u8,
    /// The last sample and how many times in a row it came.
    last: Option<([i16; 3], [i16; 3])>,
    repeats: u16,
    /// A wrong part was already counted in this episode.
    wrong_counted: bool,
    /// Counted as re-init when it comes back (false for the first start at boot).
    recovering: bool,
    /// A magnetometer reading waiting for the next IMU sample.
    pending_mag: Option<[u16; 3]>,
    /// Ticks since the last magnetometer reading (it measures every 10 ms: polling starts
    /// one tick before the next is due, not on every tick).
    mag_age: u8,
    /// This tick's sample when [`Node::tick`] says there is one: kept here rather than returned,
    /// so that the joined nodes' results are not moved through the futures.
    sample: RawImuSample,
    /// The FIFO read's buffers (per node: the nodes' reads are under way at once).
    scratch: [u8; SCRATCH_BYTES],
    packets: [Packet; MAX_PACKETS],
}

/// The 17 nodes.
pub struct Sampler<S> {
    nodes: [Node<S>; SEGMENT_COUNT],
}

impl<S: SensorSpi> Sampler<S> {
    /// The nodes, each as (IMU device, magnetometer device), in segment order.
    pub fn new(devices: [(S, S); SEGMENT_COUNT]) -> Self {
        Sampler {
            nodes: devices.map(|(imu, mag)| Node {
                imu: Icm42688::new(imu),
                mag: Mmc5983::new(mag),
                health: NodeHealth::NEW,
                clock: PartClock::default(),
                silent: 0,
                errors: 0,
                last: None,
                repeats: 0,
                wrong_counted: false,
                recovering: false,
                pending_mag: None,
                mag_age: MAG_POLL_AFTER,
                sample: RawImuSample::default(),
                scratch: [0; SCRATCH_BYTES],
                packets: [Packet::default(); MAX_PACKETS],
            }),
        }
    }

    /// Finds and configures every node: probe and reset all, one wait for the resets, then
    /// configure all, one node after the other. Nodes that fail are lost and retried by
    /// [`Sampler::tick`]. `now_us` is the hub time after the wait (the caller's clock has moved
    /// by then); `board` moves transfers on (see [`transfers`]).
    pub fn boot<D: DelayNs>(
        &mut self,
        delay: &mut D,
        mut now_us: impl FnMut() -> u64,
        board: &mut impl Progress,
    ) {
        let mut reset = [false; SEGMENT_COUNT];
        for (i, n) in self.nodes.iter_mut().enumerate() {
            reset[i] = transfers::run(n.probe_and_reset(), board).unwrap_or(false);
        }
        delay.delay_ns(mmc5983::RESET_NS.max(icm42688::RESET_NS));
        let now = now_us();
        for (i, n) in self.nodes.iter_mut().enumerate() {
            if reset[i] {
                transfers::run(n.configure(now), board);
            } else {
                n.health.phase = Phase::Lost {
                    retry_at: now + RETRY_US,
                };
            }
            n.recovering = false;
        }
    }

    /// One 1 kHz tick at hub time `now`: the sample set of this tick. The nodes run side by
    /// side; `board` moves their transfers on (see [`transfers`]).
    pub fn tick(&mut self, now: Instant, board: &mut impl Progress) -> SampleSet {
        let mut set = SampleSet {
            t_us: now.micros,
            present: 0,
            raw: [RawImuSample::default(); SEGMENT_COUNT],
        };
        if S::IMMEDIATE {
            // Transfers finish when issued: the nodes one after the other, a running node's
            // read without futures.
            for (i, n) in self.nodes.iter_mut().enumerate() {
                let got = if n.health.phase == Phase::Running {
                    n.read_now(now.micros)
                } else {
                    transfers::run(n.tick(now.micros), board).unwrap_or(false)
                };
                if got {
                    set.present |= 1 << i;
                    set.raw[i] = n.sample;
                }
            }
            return set;
        }
        let nodes = self.nodes.each_mut().map(|n| n.tick(now.micros));
        // `None`: the board left transfers hanging; no node delivers this tick.
        let Some(delivered) = transfers::run(embassy_futures::join::join_array(nodes), board)
        else {
            return set;
        };
        for (i, (n, got)) in self.nodes.iter().zip(delivered).enumerate() {
            if got {
                set.present |= 1 << i;
                set.raw[i] = n.sample;
            }
        }
        set
    }

    /// Node `i`'s state and counters.
    pub fn node(&self, i: usize) -> Option<&NodeHealth> {
        self.nodes.get(i).map(|n| &n.health)
    }

    /// Bit `i` set: node `i` is running.
    pub fn running(&self) -> u32 {
        self.nodes
            .iter()
            .enumerate()
            .filter(|(_, n)| n.health.phase == Phase::Running)
            .fold(0, |m, (i, _)| m | 1 << i)
    }

    /// Bit `i` set: node `i` is not running (failed, absent or starting).
    pub fn failed(&self) -> u32 {
        !self.running() & ((1 << SEGMENT_COUNT) - 1)
    }

    /// The report the hub puts in frames and status messages.
    pub fn health(&self) -> SensorHealth {
        let mut h = SensorHealth {
            failed: self.failed(),
            ..SensorHealth::default()
        };
        for (i, n) in self.nodes.iter().enumerate() {
            h.bus_errors[i] = n.health.bus_errors;
            h.faults[i] = n.health.faults();
            h.reinits[i] = n.health.reinits;
        }
        h
    }
}

impl<S: SensorSpi> Node<S> {
    /// Counts a driver error; true if it was a failed transfer.
    fn count<E: SensorError>(&mut self, e: &E) -> ErrorKind {
        let kind = e.kind();
        match kind {
            ErrorKind::Bus => self.health.bus_errors = self.health.bus_errors.saturating_add(1),
            ErrorKind::WrongDevice if !self.wrong_counted => {
                self.wrong_counted = true;
                self.health.wrong_part = self.health.wrong_part.saturating_add(1);
            }
            _ => {}
        }
        kind
    }

    fn lose(&mut self, now: u64) {
        self.health.lost = self.health.lost.saturating_add(1);
        self.retry(now);
    }

    fn retry(&mut self, now: u64) {
        self.health.phase = Phase::Lost {
            retry_at: now + RETRY_US,
        };
        self.recovering = true;
        self.clock.restart();
        self.last = None;
        self.repeats = 0;
        self.silent = 0;
        self.errors = 0;
        self.pending_mag = None;
        self.mag_age = MAG_POLL_AFTER;
    }

    /// Probes both parts and resets them; false if the IMU does not answer as itself.
    async fn probe_and_reset(&mut self) -> bool {
        let imu = match self.imu.probe().await {
            Ok(()) => self.imu.soft_reset().await,
            Err(e) => Err(e),
        };
        if let Err(e) = imu {
            let kind = self.count(&e);
            if kind == ErrorKind::NoDevice {
                self.health.lost = self.health.lost.saturating_add(1);
            }
            return false;
        }
        self.wrong_counted = false;
        let mag = match self.mag.probe().await {
            Ok(()) => self.mag.soft_reset().await,
            Err(e) => Err(e),
        };
        self.health.mag_ok = match mag {
            Ok(()) => true,
            Err(e) => {
                self.count(&e);
                false
            }
        };
        true
    }

    async fn configure(&mut self, now: u64) {
        if let Err(e) = self.imu.configure().await {
            self.count(&e);
            self.retry(now);
            return;
        }
        if self.health.mag_ok {
            if let Err(e) = self.mag.configure().await {
                self.count(&e);
                self.health.mag_ok = false;
            }
        }
        self.clock.restart();
        self.health.phase = Phase::Starting { since: now };
    }

    /// One tick: true if it delivered a sample (in `self.sample`).
    async fn tick(&mut self, now: u64) -> bool {
        match self.health.phase {
            Phase::Lost { retry_at } => {
                if now >= retry_at {
                    let was_lost = self.health.lost;
                    if self.probe_and_reset().await {
                        self.health.phase = Phase::Resetting {
                            ready_at: now + RESET_WAIT_US,
                        };
                    } else {
                        // Do not count the same loss again on every probe.
                        self.health.lost = was_lost;
                        self.health.phase = Phase::Lost {
                            retry_at: now + RETRY_US,
                        };
                    }
                }
                false
            }
            Phase::Resetting { ready_at } => {
                if now >= ready_at {
                    self.configure(now).await;
                }
                false
            }
            Phase::Starting { since } => {
                let sample = self.read(now).await;
                if sample {
                    self.health.phase = Phase::Running;
                    if self.recovering {
                        self.recovering = false;
                        self.health.reinits = self.health.reinits.saturating_add(1);
                    }
                } else if now.saturating_sub(since) > START_TIMEOUT_US
                    && matches!(self.health.phase, Phase::Starting { .. })
                {
                    self.health.start_timeouts = self.health.start_timeouts.saturating_add(1);
                    self.retry(now);
                }
                sample
            }
            Phase::Running => self.read(now).await,
        }
    }

    /// Reads the FIFO (and the magnetometer); true if the tick has a sample (in `self.sample`).
    async fn read(&mut self, now: u64) -> bool {
        let fifo = self
            .imu
            .read_fifo(&mut self.scratch, &mut self.packets)
            .await;
        let Some(got) = self.after_fifo(now, fifo) else {
            return false;
        };
        if self.mag_due() {
            let m = self.mag.poll().await;
            self.after_mag(m);
        }
        let next = self.take_sample(now, got);
        self.finish(now, next).await
    }

    /// [`Node::read`] on a device whose transfers finish when issued (`S::IMMEDIATE`): the
    /// same transfers and decisions, without futures on the usual path.
    fn read_now(&mut self, now: u64) -> bool {
        let Some(fifo) = self.imu.read_fifo_now(&mut self.scratch, &mut self.packets) else {
            return transfers::run(self.read(now), &mut transfers::Immediate).unwrap_or(false);
        };
        let Some(got) = self.after_fifo(now, fifo) else {
            return false;
        };
        if self.mag_due() {
            if let Some(m) = self.mag.poll_now() {
                self.after_mag(m);
            }
        }
        match self.take_sample(now, got) {
            Next::Done(delivered) => delivered,
            // Rare: once per fault.
            next => {
                transfers::run(self.finish(now, next), &mut transfers::Immediate).unwrap_or(false)
            }
        }
    }

    /// Counts a failed FIFO read (lost after [`ERROR_STREAK`] in a row); the read if it went
    /// through.
    fn after_fifo(
        &mut self,
        now: u64,
        fifo: Result<FifoRead, icm42688::Error<S::Error>>,
    ) -> Option<FifoRead> {
        match fifo {
            Ok(r) => {
                self.errors = 0;
                Some(r)
            }
            Err(e) => {
                self.count(&e);
                self.errors += 1;
                if self.errors >= ERROR_STREAK {
                    self.lose(now);
                }
                None
            }
        }
    }

    /// The magnetometer is polled at this tick: it measures every 10 ms, so polling starts
    /// one tick before the next reading is due.
    fn mag_due(&mut self) -> bool {
        if !self.health.mag_ok {
            return false;
        }
        self.mag_age = self.mag_age.saturating_add(1);
        self.mag_age >= MAG_POLL_AFTER
    }

    fn after_mag(&mut self, m: mmc5983::Poll<S::Error>) {
        match m {
            Ok(Some(m)) => {
                self.pending_mag = Some(m);
                self.mag_age = 0;
            }
            Ok(None) => {}
            Err(e) => {
                self.count(&e);
            }
        }
    }

    /// The tick's sample from a FIFO read: timestamps checked, the newest valid packet taken,
    /// overflow, silence and stuck output handled (`Next` says which transfer is still due).
    fn take_sample(&mut self, now: u64, got: FifoRead) -> Next {
        let FifoRead {
            packets: n,
            corrupt,
            overflow,
            ..
        } = got;
        if overflow {
            self.health.overflows = self.health.overflows.saturating_add(1);
            self.clock.restart();
            return Next::Flush;
        }
        self.health.corrupt = self.health.corrupt.saturating_add(u16::from(corrupt));
        // Timestamps: drop packets whose step is not whole periods.
        let mut newest = None;
        let mut valid = 0u32;
        for (k, p) in self.packets.iter().enumerate().take(n) {
            if self.clock.accept(p.timestamp) {
                valid += 1;
                newest = Some(k);
            } else {
                self.health.corrupt = self.health.corrupt.saturating_add(1);
            }
        }
        let Some(&p) = newest.and_then(|k| self.packets.get(k)) else {
            self.silent = self.silent.saturating_add(1);
            if self.silent >= SILENT_TICKS && self.health.phase == Phase::Running {
                self.silent = 0;
                // Quiet: is anyone there?
                return Next::Probe;
            }
            return Next::Done(false);
        };
        self.silent = 0;
        self.health.dropped += valid - 1;
        // Every 64th sample: the estimate moves slowly, and its 64-bit division is a library
        // call that would otherwise cost each node a few hundred instructions per tick.
        if self.health.samples.is_multiple_of(64) {
            self.health.clock_ppm = self.clock.ppm(now);
        }
        // Stuck output: the same sample over and over.
        if self.last == Some((p.acc, p.gyr)) {
            self.repeats += 1;
            if self.repeats >= STUCK_SAMPLES {
                self.health.stuck = self.health.stuck.saturating_add(1);
                // Reset the part: that restarts its signal chain.
                self.retry(now);
                self.health.phase = Phase::Lost { retry_at: now };
                return Next::Done(false);
            }
        } else {
            self.last = Some((p.acc, p.gyr));
            self.repeats = 0;
        }
        self.health.samples = self.health.samples.wrapping_add(1);
        self.sample = RawImuSample {
            acc: p.acc,
            gyr: p.gyr,
            mag: self.pending_mag.take(),
        };
        Next::Done(true)
    }

    /// The transfer a read still needs, then its result.
    async fn finish(&mut self, now: u64, next: Next) -> bool {
        match next {
            Next::Done(delivered) => delivered,
            Next::Flush => {
                if let Err(e) = self.imu.flush_fifo().await {
                    self.count(&e);
                }
                false
            }
            Next::Probe => {
                match self.imu.probe().await {
                    Ok(()) => {
                        // The part answers but stopped sampling (it was reset or powered
                        // down behind our back): start it again.
                        self.health.lost = self.health.lost.saturating_add(1);
                        self.retry(now);
                        self.health.phase = Phase::Lost { retry_at: now };
                    }
                    Err(e) => {
                        if self.count(&e) != ErrorKind::Bus {
                            self.lose(now);
                        }
                    }
                }
                false
            }
        }
    }
}

/// What a FIFO read still needs after its sample was taken.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Next {
    /// Nothing: whether the tick has a sample.
    Done(bool),
    /// The FIFO overflowed: flush it.
    Flush,
    /// Silent for [`SILENT_TICKS`]: probe the part.
    Probe,
}
