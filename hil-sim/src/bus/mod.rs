//! The simulated sensor bus: 17 nodes, each an ICM-42688-P and an MMC5983MA on SPI, modelled
//! at register level, with their signals from [`VirtualImus`] and faults scripted in time.
//!
//! Two ways in, both embedded-hal 1.0:
//! - [`SimDevice`]: an `SpiDevice` per part (chip select handled inside), the quickest way to
//!   give a driver its device;
//! - [`SimSpiBus`] with one [`SimChipSelect`] `OutputPin` per part, for `embedded-hal-bus`
//!   devices (`RefCellDevice`, `ExclusiveDevice`) sharing one simulated bus, as on a board.
//!
//! Either way a transaction is one byte stream from chip-select low to high, whatever mix of
//! `Operation`s (Read, Write, Transfer, TransferInPlace, DelayNs) carries it, as on the wire.
//!
//! Time is the caller's: [`Bus::advance_to`] moves the simulated clock; a `DelayNs` inside a
//! transaction, or [`SimDelay`], moves it too (a driver's waits take simulated time). The
//! parts produce their samples lazily up to the current time.

pub mod fault;
pub mod icm42688;
pub mod mmc5983;
pub mod tunnel;

pub use fault::{Fault, FaultCounters, FaultScript, InjectedFaults, ScriptedFault};
pub use icm42688::Icm42688;
pub use mmc5983::Mmc5983;

use crate::imu::VirtualImus;
use embedded_hal::delay::DelayNs;
use embedded_hal::digital::OutputPin;
use embedded_hal::spi::{Operation, SpiBus, SpiDevice};
use std::cell::RefCell;
use std::collections::VecDeque;
use std::rc::Rc;
use stride_core::body::SEGMENT_COUNT;
use stride_core::imu::{RawImuSample, SampleSet};

/// Which part of a node.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Part {
    Imu,
    Mag,
}

/// One part on the bus.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct DeviceId {
    pub node: usize,
    pub part: Part,
}

impl DeviceId {
    pub const fn imu(node: usize) -> Self {
        DeviceId {
            node,
            part: Part::Imu,
        }
    }
    pub const fn mag(node: usize) -> Self {
        DeviceId {
            node,
            part: Part::Mag,
        }
    }
}

/// A failed simulated SPI transfer.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum SimSpiError {
    #[error("SPI transfer to node {node} failed (injected bus error)")]
    Transfer { node: usize },
}

impl embedded_hal::spi::Error for SimSpiError {
    fn kind(&self) -> embedded_hal::spi::ErrorKind {
        embedded_hal::spi::ErrorKind::Other
    }
}

struct Node {
    imu: Option<Icm42688>,
    mag: Option<Mmc5983>,
    clock_ppm: i32,
    wrong_id: Option<u8>,
    pending_bus_errors: u16,
    stuck_until: Option<u64>,
    dropout_until: Option<u64>,
    pending_flips: VecDeque<(u8, u8)>,
    /// FIFO bytes clocked out in the current transaction (for bit flips).
    fifo_bytes_in_burst: u8,
}

impl Node {
    fn powered(t: u64, clock_ppm: i32, wrong_id: Option<u8>) -> Node {
        let mut imu = Icm42688::power_on(t);
        imu.clock_ppm = clock_ppm.into();
        if let Some(id) = wrong_id {
            imu.who_am_i = id;
        }
        Node {
            imu: Some(imu),
            mag: Some(Mmc5983::power_on(t)),
            clock_ppm,
            wrong_id,
            pending_bus_errors: 0,
            stuck_until: None,
            dropout_until: None,
            pending_flips: VecDeque::new(),
            fifo_bytes_in_burst: 0,
        }
    }
}

/// How many past ticks of virtual-IMU samples to keep (a stuck or late read looks back).
const CACHE_TICKS: usize = 400;

/// The simulated world behind the bus: the clock, the parts, the signals and the faults.
pub struct Bus {
    now_ns: u64,
    imus: VirtualImus,
    nodes: Vec<Node>,
    script: VecDeque<ScriptedFault>,
    injected: FaultCounters,
    /// Virtual-IMU sample sets by tick, starting at tick `cache_first`.
    cache: VecDeque<SampleSet>,
    cache_first: u64,
    next_tick: u64,
    selected: Vec<DeviceId>,
    /// Chip selects asserted while another was (a firmware bug on a real bus).
    contention: u32,
    /// The current bus-path selection must fail on its first transfer.
    failing: Option<usize>,
    transactions: u64,
}

/// The bus shared by its devices, pins and delay.
pub type SharedBus = Rc<RefCell<Bus>>;

impl Bus {
    /// All 17 nodes powered at time 0 (unless the script says otherwise), signals from `imus`.
    pub fn new(imus: VirtualImus, script: FaultScript) -> Bus {
        let mut bus = Bus {
            now_ns: 0,
            imus,
            nodes: (0..SEGMENT_COUNT)
                .map(|_| Node::powered(0, 0, None))
                .collect(),
            script: script.entries().iter().copied().collect(),
            injected: [InjectedFaults::default(); SEGMENT_COUNT],
            cache: VecDeque::new(),
            cache_first: 0,
            next_tick: 0,
            selected: Vec::new(),
            contention: 0,
            failing: None,
            transactions: 0,
        };
        bus.apply_script(0);
        bus
    }

    /// Shares the bus with devices and pins.
    pub fn shared(self) -> SharedBus {
        Rc::new(RefCell::new(self))
    }

    pub fn now_ns(&self) -> u64 {
        self.now_ns
    }

    /// Faults applied so far, per node.
    pub fn injected(&self) -> &FaultCounters {
        &self.injected
    }

    /// Chip-select contention events (two parts selected at once).
    pub fn contention(&self) -> u32 {
        self.contention
    }

    /// Transactions seen (chip-select assertions).
    pub fn transactions(&self) -> u64 {
        self.transactions
    }

    /// Bytes waiting in node `node`'s IMU FIFO (`None` when unplugged).
    pub fn fifo_len(&self, node: usize) -> Option<usize> {
        self.nodes.get(node)?.imu.as_ref().map(Icm42688::fifo_len)
    }

    /// Moves the clock to `t_ns` (never back) and lets the parts and the script catch up.
    pub fn advance_to(&mut self, t_ns: u64) {
        let t = t_ns.max(self.now_ns);
        // Faults take effect at their time, between the samples before and after it.
        while let Some(e) = self.script.front().copied() {
            if e.t_us * 1000 > t {
                break;
            }
            self.script.pop_front();
            self.run_parts(e.t_us * 1000);
            self.apply(e);
        }
        self.run_parts(t);
        self.now_ns = t;
        self.expire(t);
    }

    /// Moves the clock by `ns`.
    pub fn advance_ns(&mut self, ns: u64) {
        self.advance_to(self.now_ns + ns);
    }

    fn apply_script(&mut self, t: u64) {
        while let Some(e) = self.script.front().copied() {
            if e.t_us * 1000 > t {
                break;
            }
            self.script.pop_front();
            self.apply(e);
        }
    }

    fn expire(&mut self, t: u64) {
        for node in &mut self.nodes {
            if node.stuck_until.is_some_and(|u| u <= t) {
                node.stuck_until = None;
                if let Some(imu) = node.imu.as_mut() {
                    imu.stuck = None;
                }
            }
            if node.dropout_until.is_some_and(|u| u <= t) {
                node.dropout_until = None;
            }
        }
    }

    fn apply(&mut self, e: ScriptedFault) {
        let t = e.t_us * 1000;
        let Some(node) = self.nodes.get_mut(e.node) else {
            return;
        };
        let count = &mut self.injected[e.node];
        match e.fault {
            Fault::Absent => {
                node.imu = None;
                node.mag = None;
                count.absent += 1;
            }
            Fault::WrongWhoAmI(id) => {
                node.wrong_id = Some(id);
                if let Some(imu) = node.imu.as_mut() {
                    imu.who_am_i = id;
                }
                count.wrong_id += 1;
            }
            Fault::BusErrors(n) => {
                node.pending_bus_errors = node.pending_bus_errors.saturating_add(n)
            }
            Fault::Stuck { duration_us } => {
                if let Some(imu) = node.imu.as_mut() {
                    imu.stuck = Some(imu_last(imu));
                    node.stuck_until = Some(t + duration_us * 1000);
                    count.stuck += 1;
                }
            }
            Fault::FifoOverflow => {
                if let Some(imu) = node.imu.as_mut() {
                    imu.force_overflow(t);
                    count.overflows += 1;
                }
            }
            Fault::Dropout { duration_us } => {
                node.dropout_until = Some(t + duration_us * 1000);
                count.dropouts += 1;
            }
            Fault::BitFlip { byte, bit } => node.pending_flips.push_back((byte, bit & 7)),
            Fault::ClockError { ppm } => {
                node.clock_ppm = ppm;
                if let Some(imu) = node.imu.as_mut() {
                    imu.clock_ppm = ppm.into();
                }
                count.clock_changes += 1;
            }
            Fault::Unplug => {
                node.imu = None;
                node.mag = None;
                node.stuck_until = None;
                count.unplugs += 1;
            }
            Fault::Replug => {
                if node.imu.is_none() {
                    let fresh = Node::powered(t, node.clock_ppm, node.wrong_id);
                    node.imu = fresh.imu;
                    node.mag = fresh.mag;
                    count.replugs += 1;
                }
            }
        }
    }

    /// The virtual-IMU sample set of tick `k`, generating ticks in order as needed.
    fn tick(&mut self, k: u64) -> &SampleSet {
        while self.next_tick <= k {
            let (set, _) = self.imus.sample(self.next_tick);
            self.cache.push_back(set);
            self.next_tick += 1;
            if self.cache.len() > CACHE_TICKS {
                self.cache.pop_front();
                self.cache_first += 1;
            }
        }
        let i = k.saturating_sub(self.cache_first) as usize;
        &self.cache[i.min(self.cache.len() - 1)]
    }

    fn ns_per_tick(&self) -> u64 {
        1_000_000_000 / u64::from(self.imus.config.rate_hz.max(1))
    }

    fn run_parts(&mut self, t: u64) {
        let per_tick = self.ns_per_tick();
        for i in 0..self.nodes.len() {
            if let Some(mut imu) = self.nodes[i].imu.take() {
                imu.advance(t, &mut |at| {
                    // The sample the virtual IMU gave at the nearest tick of true time.
                    let k = (at + per_tick / 2) / per_tick;
                    let mut raw = self.tick(k).raw[i];
                    raw.mag = None;
                    raw
                });
                self.nodes[i].imu = Some(imu);
            }
            if let Some(mut mag) = self.nodes[i].mag.take() {
                mag.advance(t, &mut |at| {
                    // The latest field the virtual magnetometer measured by then.
                    let k = at / per_tick;
                    let first = self
                        .cache_first
                        .max(k.saturating_sub(CACHE_TICKS as u64 / 2));
                    let mut j = k;
                    loop {
                        if let Some(m) = self.tick(j).raw[i].mag {
                            return m;
                        }
                        if j <= first {
                            return [stride_core::sensors::mmc5983::NULL_FIELD_16; 3];
                        }
                        j -= 1;
                    }
                });
                self.nodes[i].mag = Some(mag);
            }
        }
    }

    /// Starts a transaction with `id`; `Err` when an injected bus error takes it.
    fn begin(&mut self, id: DeviceId) -> Result<(), SimSpiError> {
        self.transactions += 1;
        let t = self.now_ns;
        let node = &mut self.nodes[id.node];
        if id.part == Part::Imu && node.pending_bus_errors > 0 {
            node.pending_bus_errors -= 1;
            self.injected[id.node].bus_errors += 1;
            return Err(SimSpiError::Transfer { node: id.node });
        }
        node.fifo_bytes_in_burst = 0;
        match id.part {
            Part::Imu => {
                if let Some(d) = node.imu.as_mut() {
                    d.begin(t)
                }
            }
            Part::Mag => {
                if let Some(d) = node.mag.as_mut() {
                    d.begin(t)
                }
            }
        }
        Ok(())
    }

    /// One byte to and from `id`.
    fn clock(&mut self, id: DeviceId, mosi: u8) -> u8 {
        let t = self.now_ns;
        let node = &mut self.nodes[id.node];
        if node.dropout_until.is_some() {
            return 0x00;
        }
        match id.part {
            Part::Imu => {
                let Some(d) = node.imu.as_mut() else {
                    return 0x00;
                };
                let fifo_byte = d.reading_fifo() && d.fifo_len() > 0;
                let mut miso = d.byte(mosi, t);
                if fifo_byte {
                    let offset = node.fifo_bytes_in_burst;
                    node.fifo_bytes_in_burst = offset.saturating_add(1);
                    if let Some(&(byte, bit)) = node.pending_flips.front() {
                        if byte == offset {
                            node.pending_flips.pop_front();
                            miso ^= 1 << bit;
                            self.injected[id.node].bit_flips += 1;
                        }
                    }
                }
                miso
            }
            Part::Mag => match node.mag.as_mut() {
                Some(d) => d.byte(mosi, t),
                None => 0x00,
            },
        }
    }

    fn end(&mut self, id: DeviceId) {
        let t = self.now_ns;
        let node = &mut self.nodes[id.node];
        match id.part {
            Part::Imu => {
                if let Some(d) = node.imu.as_mut() {
                    d.end(t);
                    // A soft reset also clears a stuck signal chain.
                    if d.stuck.is_none() {
                        node.stuck_until = None;
                    }
                }
            }
            Part::Mag => {
                if let Some(d) = node.mag.as_mut() {
                    d.end(t)
                }
            }
        }
    }

    fn run_transaction(
        &mut self,
        id: DeviceId,
        ops: &mut [Operation<'_, u8>],
    ) -> Result<(), SimSpiError> {
        let t = self.now_ns;
        self.advance_to(t);
        self.begin(id)?;
        for op in ops.iter_mut() {
            match op {
                Operation::Read(buf) => {
                    for b in buf.iter_mut() {
                        *b = self.clock(id, 0x00);
                    }
                }
                Operation::Write(buf) => {
                    for &b in buf.iter() {
                        self.clock(id, b);
                    }
                }
                Operation::Transfer(read, write) => {
                    for i in 0..read.len().max(write.len()) {
                        let miso = self.clock(id, write.get(i).copied().unwrap_or(0x00));
                        if let Some(r) = read.get_mut(i) {
                            *r = miso;
                        }
                    }
                }
                Operation::TransferInPlace(buf) => {
                    for b in buf.iter_mut() {
                        *b = self.clock(id, *b);
                    }
                }
                Operation::DelayNs(ns) => self.advance_ns(u64::from(*ns)),
            }
        }
        self.end(id);
        Ok(())
    }

    fn cs_low(&mut self, id: DeviceId) {
        if self.selected.contains(&id) {
            return;
        }
        if !self.selected.is_empty() {
            self.contention += 1;
        }
        self.advance_to(self.now_ns);
        self.failing = match self.begin(id) {
            Ok(()) => None,
            Err(_) => Some(id.node),
        };
        self.selected.push(id);
    }

    fn cs_high(&mut self, id: DeviceId) {
        if let Some(i) = self.selected.iter().position(|&s| s == id) {
            self.selected.remove(i);
            if self.failing.is_none() {
                self.end(id);
            }
            self.failing = None;
        }
    }

    /// One byte on the shared bus: every selected part sees it; MISO is their wired AND
    /// (an open line reads high).
    fn bus_clock(&mut self, mosi: u8) -> Result<u8, SimSpiError> {
        if let Some(node) = self.failing {
            return Err(SimSpiError::Transfer { node });
        }
        let mut miso = 0xFF;
        for id in self.selected.clone() {
            miso &= self.clock(id, mosi);
        }
        Ok(miso)
    }
}

fn imu_last(imu: &Icm42688) -> RawImuSample {
    imu.last_sample()
}

/// One part as an embedded-hal `SpiDevice`.
#[derive(Clone)]
pub struct SimDevice {
    bus: SharedBus,
    id: DeviceId,
}

impl SimDevice {
    pub fn new(bus: &SharedBus, id: DeviceId) -> Self {
        SimDevice {
            bus: Rc::clone(bus),
            id,
        }
    }
}

impl embedded_hal::spi::ErrorType for SimDevice {
    type Error = SimSpiError;
}

impl SpiDevice<u8> for SimDevice {
    fn transaction(&mut self, ops: &mut [Operation<'_, u8>]) -> Result<(), SimSpiError> {
        self.bus.borrow_mut().run_transaction(self.id, ops)
    }
}

/// The shared bus's SPI controller, for `embedded-hal-bus` devices.
#[derive(Clone)]
pub struct SimSpiBus {
    bus: SharedBus,
}

impl SimSpiBus {
    pub fn new(bus: &SharedBus) -> Self {
        SimSpiBus {
            bus: Rc::clone(bus),
        }
    }
}

impl embedded_hal::spi::ErrorType for SimSpiBus {
    type Error = SimSpiError;
}

impl SpiBus<u8> for SimSpiBus {
    fn read(&mut self, words: &mut [u8]) -> Result<(), SimSpiError> {
        let mut b = self.bus.borrow_mut();
        for w in words.iter_mut() {
            *w = b.bus_clock(0x00)?;
        }
        Ok(())
    }
    fn write(&mut self, words: &[u8]) -> Result<(), SimSpiError> {
        let mut b = self.bus.borrow_mut();
        for &w in words {
            b.bus_clock(w)?;
        }
        Ok(())
    }
    fn transfer(&mut self, read: &mut [u8], write: &[u8]) -> Result<(), SimSpiError> {
        let mut b = self.bus.borrow_mut();
        for i in 0..read.len().max(write.len()) {
            let miso = b.bus_clock(write.get(i).copied().unwrap_or(0x00))?;
            if let Some(r) = read.get_mut(i) {
                *r = miso;
            }
        }
        Ok(())
    }
    fn transfer_in_place(&mut self, words: &mut [u8]) -> Result<(), SimSpiError> {
        let mut b = self.bus.borrow_mut();
        for w in words.iter_mut() {
            *w = b.bus_clock(*w)?;
        }
        Ok(())
    }
    fn flush(&mut self) -> Result<(), SimSpiError> {
        Ok(())
    }
}

/// A part's chip-select line (active low).
#[derive(Clone)]
pub struct SimChipSelect {
    bus: SharedBus,
    id: DeviceId,
}

impl SimChipSelect {
    pub fn new(bus: &SharedBus, id: DeviceId) -> Self {
        SimChipSelect {
            bus: Rc::clone(bus),
            id,
        }
    }
}

impl embedded_hal::digital::ErrorType for SimChipSelect {
    type Error = core::convert::Infallible;
}

impl OutputPin for SimChipSelect {
    fn set_low(&mut self) -> Result<(), Self::Error> {
        self.bus.borrow_mut().cs_low(self.id);
        Ok(())
    }
    fn set_high(&mut self) -> Result<(), Self::Error> {
        self.bus.borrow_mut().cs_high(self.id);
        Ok(())
    }
}

/// A delay that moves the simulated clock.
#[derive(Clone)]
pub struct SimDelay {
    bus: SharedBus,
}

impl SimDelay {
    pub fn new(bus: &SharedBus) -> Self {
        SimDelay {
            bus: Rc::clone(bus),
        }
    }
}

impl DelayNs for SimDelay {
    fn delay_ns(&mut self, ns: u32) {
        self.bus.borrow_mut().advance_ns(u64::from(ns));
    }
}

#[cfg(test)]
mod tests;
