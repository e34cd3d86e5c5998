//! A scenario run through the firmware's own sensor path in this process: stride-sim's
//! simulated bus (17 register-level ICM-42688-P + MMC5983MA nodes, faults scripted in time),
//! the firmware's drivers, scheduler and health monitor ([`stride_firmware::sensor_app`]),
//! stride-core's hub. The reference for the firmware under QEMU, whose sensor bus is the
//! same simulation.

use core::convert::Infallible;
use embedded_io::{ErrorType, Read, ReadReady, Write};
use std::cell::Cell;
use std::task::Poll;
use stride_core::body::SEGMENT_COUNT;
use stride_core::protocol::{encode, MAX_WIRE};
use stride_core::time::Instant;
use stride_firmware::drivers::{Blocking, SensorSpi};
use stride_firmware::sampler::Sampler;
use stride_firmware::sensor_app::SensorApp;
use stride_firmware::transfers::{Immediate, Progress};
use stride_firmware::watchdog::CountingWatchdog;
use stride_sim::bus::{Bus, DeviceId, FaultScript, SharedBus, SimDelay, SimDevice};
use stride_sim::session::QEMU_IDENTITY;
use stride_sim::Scenario;

/// The host side of the hub's serial port: commands queued in, hub bytes collected.
#[derive(Default)]
pub struct HostPort {
    pub input: std::collections::VecDeque<u8>,
    pub output: Vec<u8>,
}

impl ErrorType for HostPort {
    type Error = Infallible;
}
impl ReadReady for HostPort {
    fn read_ready(&mut self) -> Result<bool, Infallible> {
        Ok(!self.input.is_empty())
    }
}
impl Read for HostPort {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Infallible> {
        let mut n = 0;
        while n < buf.len() {
            match self.input.pop_front() {
                Some(b) => {
                    buf[n] = b;
                    n += 1;
                }
                None => break,
            }
        }
        Ok(n)
    }
}
impl Write for HostPort {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Infallible> {
        self.output.extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> Result<(), Infallible> {
        Ok(())
    }
}

/// A finished run.
pub struct SensorRun<S> {
    /// The hub's bytes.
    pub stream: Vec<u8>,
    pub app: SensorApp<S>,
    pub bus: SharedBus,
    pub watchdog: CountingWatchdog,
    /// Hub time of the first tick, µs.
    pub first_tick_us: u64,
}

/// The nodes as one `SimDevice` per part.
pub fn sim_devices(bus: &SharedBus) -> [(SimDevice, SimDevice); SEGMENT_COUNT] {
    core::array::from_fn(|i| {
        (
            SimDevice::new(bus, DeviceId::imu(i)),
            SimDevice::new(bus, DeviceId::mag(i)),
        )
    })
}

/// Blocking devices as the async drivers take them: each transfer done when first polled.
pub fn blocking<S>(
    devices: [(S, S); SEGMENT_COUNT],
) -> [(Blocking<S>, Blocking<S>); SEGMENT_COUNT] {
    devices.map(|(imu, mag)| (Blocking(imu), Blocking(mag)))
}

/// Rounds of transfers, as the QEMU board's tunnel runs them: every transfer waits until the
/// round it was issued in is over ([`Progress::progress`] ends a round), then goes through.
#[derive(Debug, Default)]
pub struct Rounds {
    round: Cell<u64>,
    waiting: Cell<u32>,
    /// Rounds that carried transfers.
    pub count: Cell<u64>,
}

/// A blocking device whose transfers wait for the end of their [`Rounds`] round.
pub struct InRounds<'a, S> {
    rounds: &'a Rounds,
    inner: S,
}

impl<'a, S> InRounds<'a, S> {
    pub fn new(rounds: &'a Rounds, inner: S) -> Self {
        InRounds { rounds, inner }
    }
}

impl<S: embedded_hal::spi::ErrorType> embedded_hal::spi::ErrorType for InRounds<'_, S> {
    type Error = S::Error;
}

impl<S: embedded_hal::spi::SpiDevice> embedded_hal_async::spi::SpiDevice for InRounds<'_, S> {
    async fn transaction(
        &mut self,
        operations: &mut [embedded_hal::spi::Operation<'_, u8>],
    ) -> Result<(), S::Error> {
        let issued = self.rounds.round.get();
        self.rounds.waiting.set(self.rounds.waiting.get() + 1);
        std::future::poll_fn(|_| {
            if self.rounds.round.get() > issued {
                Poll::Ready(())
            } else {
                Poll::Pending
            }
        })
        .await;
        self.inner.transaction(operations)
    }
}

// Transfers wait for their round: only async.
impl<S: embedded_hal::spi::SpiDevice> SensorSpi for InRounds<'_, S> {
    const IMMEDIATE: bool = false;
    fn transaction_now(
        &mut self,
        _: &mut [embedded_hal::spi::Operation<'_, u8>],
    ) -> Option<Result<(), S::Error>> {
        None
    }
}

impl Progress for &Rounds {
    fn progress(&mut self) -> bool {
        if self.waiting.get() == 0 {
            return false;
        }
        self.waiting.set(0);
        self.round.set(self.round.get() + 1);
        self.count.set(self.count.get() + 1);
        true
    }
}

/// A fresh bus for `scenario` with `script`.
pub fn bus_for(scenario: &Scenario, script: FaultScript) -> SharedBus {
    Bus::new(scenario.imus(), script).shared()
}

/// Runs `scenario` on `bus` with the blocking nodes `devices`: boot, the scenario's commands,
/// then a 1 kHz tick for the scenario's duration (hub time = simulation time), then the end
/// status.
pub fn run_with<S: embedded_hal::spi::SpiDevice>(
    scenario: &Scenario,
    bus: SharedBus,
    devices: [(S, S); SEGMENT_COUNT],
) -> SensorRun<Blocking<S>> {
    run_async(scenario, bus, blocking(devices), &mut Immediate)
}

/// [`run_with`] for async nodes whose transfers `board` moves on.
pub fn run_async<S: SensorSpi>(
    scenario: &Scenario,
    bus: SharedBus,
    devices: [(S, S); SEGMENT_COUNT],
    board: &mut impl Progress,
) -> SensorRun<S> {
    let mut app = SensorApp::new(QEMU_IDENTITY, Sampler::new(devices));
    let mut host = HostPort::default();
    let mut delay = SimDelay::new(&bus);
    let now_us = || bus.borrow().now_ns() / 1000;
    let Ok(()) = app.boot(&mut host, &mut delay, now_us, board);
    let mut wire = [0u8; MAX_WIRE];
    for (seq, cmd) in scenario.commands.iter().enumerate() {
        if let Ok(n) = encode(cmd, seq as u32, &mut wire) {
            host.input.extend(&wire[..n]);
        }
    }
    let Ok(_) = app.poll_commands(&mut host);
    // Ticks on whole milliseconds from the first one after boot.
    let first_tick_us = (bus.borrow().now_ns() / 1_000_000 + 1) * 1000;
    let mut watchdog = CountingWatchdog::default();
    let end_us = (scenario.seconds * 1e6) as u64;
    let mut t = first_tick_us;
    while t <= end_us {
        bus.borrow_mut().advance_to(t * 1000);
        let Ok(()) = app.tick(Instant::from_micros(t), &mut host, &mut watchdog, board);
        t += 1000;
    }
    let Ok(()) = app.end(&mut host);
    SensorRun {
        stream: host.output,
        app,
        bus,
        watchdog,
        first_tick_us,
    }
}

/// Runs `scenario` with `script` on one `SimDevice` per part.
pub fn run(scenario: &Scenario, script: FaultScript) -> SensorRun<Blocking<SimDevice>> {
    let bus = bus_for(scenario, script);
    let devices = sim_devices(&bus);
    run_with(scenario, bus, devices)
}
