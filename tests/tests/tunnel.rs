//! The QEMU board's sensor-bus tunnel without QEMU: the firmware's end
//! (`stride_firmware::boards::qemu::Tunnel`, its devices queuing transactions in rounds) and
//! stride-sim's server (`stride_sim::qemu::TunnelServer`) wired in memory, run the way
//! `firmware/src/bin/qemu.rs` runs them. The hub's bytes are those of the in-process run; a
//! round trip carries many transactions.

use std::cell::RefCell;
use std::collections::VecDeque;
use std::convert::Infallible;
use stride_core::protocol::bus::{BusRequest, BusResponse};
use stride_core::protocol::{encode, MAX_WIRE};
use stride_core::time::Instant;
use stride_firmware::boards::qemu::{Tunnel, TunnelDelay, TunnelDevice, TunnelProgress};
use stride_firmware::sampler::Sampler;
use stride_firmware::sensor_app::SensorApp;
use stride_firmware::watchdog::CountingWatchdog;
use stride_sim::bus::{Bus, Fault, FaultScript};
use stride_sim::qemu::{Pace, TunnelServer};
use stride_sim::session::QEMU_IDENTITY;
use stride_sim::Scenario;
use stride_tests::sensor_run::{self, HostPort};

/// The link: what the firmware writes goes to the server at each flush (a frame), and the
/// answers are there to read.
struct InMemory<'a> {
    server: TunnelServer<'a>,
    out: Vec<u8>,
    answers: VecDeque<u8>,
    /// Flushes that carried requests: the link's round trips.
    flushes: u64,
}

impl embedded_io::ErrorType for InMemory<'_> {
    type Error = Infallible;
}

impl embedded_io::ReadReady for InMemory<'_> {
    fn read_ready(&mut self) -> Result<bool, Infallible> {
        Ok(!self.answers.is_empty())
    }
}

impl embedded_io::Read for InMemory<'_> {
    fn read(&mut self, buf: &mut [u8]) -> Result<usize, Infallible> {
        // The firmware only waits for answers to what it sent: nothing to wait for is a bug.
        assert!(
            !self.answers.is_empty() || buf.is_empty(),
            "the tunnel waits for an answer nobody was asked for"
        );
        let n = buf.len().min(self.answers.len());
        for (slot, b) in buf.iter_mut().zip(self.answers.drain(..n)) {
            *slot = b;
        }
        Ok(n)
    }
}

impl embedded_io::Write for InMemory<'_> {
    fn write(&mut self, buf: &[u8]) -> Result<usize, Infallible> {
        self.out.extend_from_slice(buf);
        Ok(buf.len())
    }

    fn flush(&mut self) -> Result<(), Infallible> {
        if self.out.is_empty() {
            return Ok(());
        }
        self.flushes += 1;
        let mut replies = Vec::new();
        let out = std::mem::take(&mut self.out);
        if let Err(e) = self.server.feed(&out, &mut replies, &mut || Ok(())) {
            panic!("tunnel server: {e}");
        }
        self.answers.extend(replies);
        Ok(())
    }
}

struct TunnelRun {
    stream: Vec<u8>,
    transactions: u64,
    tunnelled: u32,
    rounds: u32,
    flushes: u64,
    link_errors: u32,
    server_link_errors: u32,
    ticks: u64,
    injected: stride_sim::bus::FaultCounters,
}

/// `firmware/src/bin/qemu.rs`'s loop, with the host port in memory.
fn run_tunnelled(s: &Scenario, faults: FaultScript) -> TunnelRun {
    let mut bus = Bus::new(s.imus(), faults);
    let end_us = (s.seconds * 1e6) as u64;
    let link = InMemory {
        server: TunnelServer::new(&mut bus, end_us, Pace::Unpaced),
        out: Vec::new(),
        answers: VecDeque::new(),
        flushes: 0,
    };
    let tunnel = RefCell::new(Tunnel::new(link));
    let devices = core::array::from_fn(|i| {
        (
            TunnelDevice::new(&tunnel, i, false),
            TunnelDevice::new(&tunnel, i, true),
        )
    });
    let mut app = SensorApp::new(QEMU_IDENTITY, Sampler::new(devices));
    let mut watchdog = CountingWatchdog::default();
    let mut host = HostPort::default();
    let mut board = TunnelProgress(&tunnel);
    let Ok(()) = app.boot(
        &mut host,
        &mut TunnelDelay(&tunnel),
        || tunnel.borrow_mut().now_us(),
        &mut board,
    );
    let mut wire = [0u8; MAX_WIRE];
    for (seq, cmd) in s.commands.iter().enumerate() {
        let n = encode(cmd, seq as u32, &mut wire).unwrap_or_else(|e| panic!("{e:?}"));
        host.input.extend(&wire[..n]);
    }
    let mut ticks = 0;
    loop {
        let Ok(_) = app.poll_commands(&mut host);
        tunnel.borrow_mut().send(&BusRequest::Ready);
        let next = tunnel.borrow_mut().receive();
        match next {
            BusResponse::Tick(t) => {
                ticks += 1;
                let Ok(()) = app.tick(
                    Instant::from_micros(t),
                    &mut host,
                    &mut watchdog,
                    &mut board,
                );
            }
            BusResponse::End => break,
            other => panic!("answer to Ready: {other:?}"),
        }
    }
    let Ok(()) = app.end(&mut host);
    let t = tunnel.into_inner();
    let (tunnelled, rounds, link_errors) = (t.transactions, t.rounds, t.link_errors);
    let link = t.into_port();
    TunnelRun {
        stream: host.output,
        transactions: link.server.bus().transactions(),
        tunnelled,
        rounds,
        flushes: link.flushes,
        link_errors,
        server_link_errors: link.server.link_errors,
        ticks,
        injected: *link.server.bus().injected(),
    }
}

#[test]
fn the_tunnel_in_memory_gives_the_in_process_bytes_in_few_round_trips() {
    // Faults of several kinds, so failing transfers and re-initialisations cross the tunnel.
    let s = Scenario::walk_after(1.0, 3.0, 5);
    let faults = FaultScript::new()
        .at(0, 7, Fault::Absent)
        .at(0, 11, Fault::ClockError { ppm: 5000 })
        .at(1_500_000, 5, Fault::BusErrors(5))
        .at(1_600_000, 3, Fault::Unplug)
        .at(2_400_000, 3, Fault::Replug);
    let expected = sensor_run::run(&s, faults.clone());
    let run = run_tunnelled(&s, faults);
    eprintln!(
        "{} transactions in {} round trips over {} ticks",
        run.transactions, run.rounds, run.ticks
    );
    assert_eq!((run.link_errors, run.server_link_errors), (0, 0));
    assert!(run.stream == expected.stream, "the hub's bytes differ");
    assert_eq!(&run.injected, expected.bus.borrow().injected());
    assert_eq!(run.transactions, expected.bus.borrow().transactions());
    assert_eq!(u64::from(run.tunnelled), run.transactions);
    // Every transaction crossed in a round, and a round carries many of them: the ticks' reads
    // of 17 nodes take a few round trips, not one per transaction.
    assert!(u64::from(run.rounds) <= run.flushes);
    assert!(
        u64::from(run.rounds) * 5 < run.transactions,
        "{} rounds for {} transactions",
        run.rounds,
        run.transactions
    );
    assert!(run.ticks >= 2900, "{} ticks", run.ticks);
}
