//! The QEMU bridge: runs the hub firmware on `qemu-system-arm -machine mps2-an386`, sends the
//! host's commands on UART0, serves the firmware's sensor bus over the board's Ethernet
//! controller (the tunnel of [`stride_core::protocol::bus`] in raw Ethernet frames, [`netdev`]:
//! the 17 simulated nodes of [`crate::bus`], faults scripted in time, the simulation's clock),
//! and collects everything the firmware sends on UART0.

pub mod netdev;

use crate::bus::{Bus, FaultCounters, FaultScript};
use crate::session::Scenario;
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread;
use std::time::{Duration, Instant};
use stride_core::protocol::bus::{BusRequest, BusResponse};
use stride_core::protocol::{encode, Decoder, HubMessage, Received, MAX_WIRE};

/// What went wrong running the firmware.
#[derive(Debug, thiserror::Error)]
pub enum QemuError {
    #[error("qemu-system-arm not found ({0}); install it with `apt-get install qemu-system-arm`")]
    NotFound(std::io::Error),
    #[error(
        "firmware image {0} does not exist; build it with `cargo build --release` in firmware/"
    )]
    NoFirmware(PathBuf),
    #[error("I/O with QEMU failed while {what}: {source}")]
    Io {
        what: &'static str,
        source: std::io::Error,
    },
    #[error("QEMU did not connect its {0} within 10 s")]
    NoConnection(&'static str),
    #[error("the firmware did not finish within {0:?}; stderr: {1}")]
    Timeout(Duration, String),
    #[error("the firmware exited with {status}; its console said: {stderr}")]
    Failed {
        status: std::process::ExitStatus,
        stderr: String,
    },
    #[error("could not encode a message: {0}")]
    Encode(stride_core::protocol::EncodeError),
}

/// A finished firmware run.
#[derive(Debug)]
pub struct QemuRun {
    /// Everything the firmware sent on UART0.
    pub stream: Vec<u8>,
    /// What the firmware printed over semihosting.
    pub console: String,
    pub wall: Duration,
    /// The faults the simulated bus applied, per node.
    pub injected: FaultCounters,
    /// SPI transactions the firmware tunnelled.
    pub transactions: u64,
    /// Tunnel frames from the firmware that did not decode.
    pub link_errors: u32,
    /// How the tunnel went: ticks handed out and the wall time they took.
    pub tunnel: TunnelStats,
}

/// What a served tunnel did.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TunnelStats {
    /// Requests that did not decode.
    pub link_errors: u32,
    /// Ticks handed out.
    pub ticks: u64,
    /// Wall time from the first tick handed out to the firmware's last request.
    pub ticking: Duration,
    /// Frames from the firmware (each one round trip: the answers go back together).
    pub frames: u64,
}

impl TunnelStats {
    /// Wall-clock seconds per simulated second while ticking (below 1: faster than real time).
    pub fn wall_per_simulated_s(&self) -> Option<f64> {
        (self.ticks > 0).then(|| self.ticking.as_secs_f64() / (self.ticks as f64 / 1000.0))
    }
}

fn io(what: &'static str) -> impl FnOnce(std::io::Error) -> QemuError {
    move |source| QemuError::Io { what, source }
}

fn accept(l: &TcpListener, name: &'static str) -> Result<TcpStream, QemuError> {
    l.set_nonblocking(true)
        .map_err(io("configuring a listener"))?;
    let deadline = Instant::now() + Duration::from_secs(10);
    loop {
        match l.accept() {
            Ok((s, _)) => {
                s.set_nonblocking(false)
                    .map_err(io("configuring a socket"))?;
                s.set_nodelay(true).map_err(io("configuring a socket"))?;
                return Ok(s);
            }
            Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                if Instant::now() > deadline {
                    return Err(QemuError::NoConnection(name));
                }
                thread::sleep(Duration::from_millis(5));
            }
            Err(e) => {
                return Err(QemuError::Io {
                    what: "accepting QEMU's connection",
                    source: e,
                })
            }
        }
    }
}

struct KillOnDrop(Child);
impl Drop for KillOnDrop {
    fn drop(&mut self) {
        let _ = self.0.kill();
        let _ = self.0.wait();
    }
}

/// How long a reader of UART0 pauses after a read that did not fill its buffer.
///
/// QEMU's UART model hands every byte the firmware writes to the socket on its own (a syscall
/// each, about 90 000 a second for the 240 Hz frames). Without `nodelay` on that socket and
/// with a reader that takes the bytes in bulk, they travel in a few segments and wake the
/// reader once per pause instead of once per byte: with `nodelay` and a reader waiting on
/// every byte, the transmissions and wake-ups took about a third of QEMU's time.
pub const UART0_READ_PAUSE: Duration = Duration::from_millis(1);

/// The `qemu-system-arm` arguments for a firmware image with UART0 on TCP port `uart0` (read it
/// with [`UART0_READ_PAUSE`]) and the Ethernet controller (the bus tunnel) on TCP port
/// `tunnel`; QEMU connects to both as a client.
pub fn qemu_args(elf: &Path, uart0: u16, tunnel: u16) -> Vec<String> {
    [
        "-machine",
        "mps2-an386",
        "-cpu",
        "cortex-m4",
        "-nographic",
        "-monitor",
        "none",
        "-semihosting-config",
        "enable=on,target=native",
    ]
    .iter()
    .map(|s| s.to_string())
    .chain([
        "-serial".into(),
        format!("tcp:127.0.0.1:{uart0}"),
        // The socket netdev: each frame as a 4-byte length and the frame, over TCP.
        "-nic".into(),
        format!("socket,model=lan9118,connect=127.0.0.1:{tunnel}"),
        "-kernel".into(),
        elf.display().to_string(),
    ])
    .collect()
}

/// Runs `scenario` on the firmware image `elf` with healthy sensors; gives up after `timeout`.
pub fn run(elf: &Path, scenario: &Scenario, timeout: Duration) -> Result<QemuRun, QemuError> {
    run_with_faults(elf, scenario, FaultScript::new(), timeout)
}

/// Runs `scenario` on the firmware image `elf` with `faults` on the simulated bus.
pub fn run_with_faults(
    elf: &Path,
    scenario: &Scenario,
    faults: FaultScript,
    timeout: Duration,
) -> Result<QemuRun, QemuError> {
    if !elf.exists() {
        return Err(QemuError::NoFirmware(elf.to_path_buf()));
    }
    let l0 = TcpListener::bind("127.0.0.1:0").map_err(io("binding UART0's port"))?;
    let l1 = TcpListener::bind("127.0.0.1:0").map_err(io("binding the tunnel's port"))?;
    let p0 = l0.local_addr().map_err(io("reading a port"))?.port();
    let p1 = l1.local_addr().map_err(io("reading a port"))?.port();
    let start = Instant::now();
    let child = Command::new("qemu-system-arm")
        .args(qemu_args(elf, p0, p1))
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .map_err(QemuError::NotFound)?;
    let mut child = KillOnDrop(child);
    let mut uart0 = accept(&l0, "UART0")?;
    let mut tunnel = accept(&l1, "Ethernet tunnel")?;

    // The collector keeps every byte and counts the hub's Status replies as they come.
    let mut reader = uart0.try_clone().map_err(io("cloning UART0"))?;
    let statuses = Arc::new(AtomicUsize::new(0));
    let seen = Arc::clone(&statuses);
    let collector = thread::spawn(move || {
        let mut all = Vec::new();
        let mut decoder = Decoder::<HubMessage>::new();
        let mut buf = [0u8; 65536];
        loop {
            match reader.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => {
                    for &b in &buf[..n] {
                        if let Some(Ok(Received {
                            msg: HubMessage::Status(_),
                            ..
                        })) = decoder.feed(b)
                        {
                            seen.fetch_add(1, Ordering::SeqCst);
                        }
                    }
                    all.extend_from_slice(&buf[..n]);
                    if n < buf.len() {
                        thread::sleep(UART0_READ_PAUSE);
                    }
                }
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(_) => break,
            }
        }
        all
    });

    let mut wire = [0u8; MAX_WIRE];
    for (seq, cmd) in scenario.commands.iter().enumerate() {
        let n = encode(cmd, seq as u32, &mut wire).map_err(QemuError::Encode)?;
        uart0
            .write_all(&wire[..n])
            .map_err(io("sending a command"))?;
    }
    uart0.flush().map_err(io("sending commands"))?;
    // Serve the bus. The hub answers every command with a Status; the first tick is handed out
    // only once all are answered, so the commands take effect before the first sample on every
    // run (as in the in-process run, where they are applied right after boot).
    let mut bus = Bus::new(scenario.imus(), faults);
    let end_us = (scenario.seconds * 1e6) as u64;
    let n_commands = scenario.commands.len();
    let tunnel_stats = serve_bus_tunnel(
        &mut tunnel,
        &mut bus,
        end_us,
        Pace::Unpaced,
        &mut || {
            let deadline = Instant::now() + Duration::from_secs(30);
            while statuses.load(Ordering::SeqCst) < n_commands {
                if Instant::now() > deadline {
                    return Err(QemuError::Timeout(
                        Duration::from_secs(30),
                        "no Status reply to the commands".into(),
                    ));
                }
                thread::sleep(Duration::from_millis(2));
            }
            Ok(())
        },
        &mut || {
            if start.elapsed() > timeout {
                return Err(QemuError::Timeout(timeout, "bus tunnel idle".into()));
            }
            Ok(child
                .0
                .try_wait()
                .map_err(io("waiting for QEMU"))?
                .is_some())
        },
    )?;

    let status = loop {
        if let Some(st) = child.0.try_wait().map_err(io("waiting for QEMU"))? {
            break st;
        }
        if start.elapsed() > timeout {
            let _ = child.0.kill();
            let mut err = String::new();
            if let Some(mut e) = child.0.stderr.take() {
                let _ = e.read_to_string(&mut err);
            }
            return Err(QemuError::Timeout(timeout, err));
        }
        thread::sleep(Duration::from_millis(10));
    };
    drop(tunnel);
    let stream = collector.join().unwrap_or_default();
    let mut console = String::new();
    if let Some(mut o) = child.0.stdout.take() {
        let _ = o.read_to_string(&mut console);
    }
    if let Some(mut e) = child.0.stderr.take() {
        let _ = e.read_to_string(&mut console);
    }
    if !status.success() {
        return Err(QemuError::Failed {
            status,
            stderr: console,
        });
    }
    Ok(QemuRun {
        stream,
        console,
        wall: start.elapsed(),
        injected: *bus.injected(),
        transactions: bus.transactions(),
        link_errors: tunnel_stats.link_errors,
        tunnel: tunnel_stats,
    })
}

/// How fast the simulated clock may run against the wall clock.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Pace {
    /// Each tick as soon as the firmware is ready for it (tests: as fast as possible).
    Unpaced,
    /// No tick before its time on the wall clock, counted from the first tick, so the hub
    /// runs (and streams) in real time; a late tick is handed out at once, to catch up.
    RealTime,
}

/// The simulator's side of the bus tunnel's protocol, whatever carries the bytes: answers the
/// firmware's requests from a [`Bus`] — transactions run on the simulated parts as issued, time
/// told, ticks handed out (paced or not) until `end_us`.
pub struct TunnelServer<'a> {
    bus: &'a mut Bus,
    end_us: u64,
    pace: Pace,
    next_tick: Option<u64>,
    /// (wall clock, simulated µs) of the first tick, for `Pace::RealTime`.
    origin: Option<(Instant, u64)>,
    requests: Decoder<BusRequest>,
    seq: u32,
    /// Requests that did not decode.
    pub link_errors: u32,
    /// The firmware was told `End`.
    pub ended: bool,
    /// Ticks handed out, and when the first was.
    pub ticks: u64,
    first_tick_at: Option<Instant>,
}

impl<'a> TunnelServer<'a> {
    pub fn new(bus: &'a mut Bus, end_us: u64, pace: Pace) -> Self {
        TunnelServer {
            bus,
            end_us,
            pace,
            next_tick: None,
            origin: None,
            requests: Decoder::new(),
            seq: 0,
            link_errors: 0,
            ended: false,
            ticks: 0,
            first_tick_at: None,
        }
    }

    /// Wall time since the first tick was handed out.
    pub fn ticking(&self) -> Duration {
        self.first_tick_at.map(|t| t.elapsed()).unwrap_or_default()
    }

    /// The simulated bus.
    pub fn bus(&self) -> &Bus {
        self.bus
    }

    /// Takes the request bytes `bytes`, appends the answers to `replies`. `before_first_tick`
    /// runs once, at the firmware's first `Ready`.
    pub fn feed(
        &mut self,
        bytes: &[u8],
        replies: &mut Vec<u8>,
        before_first_tick: &mut dyn FnMut() -> Result<(), QemuError>,
    ) -> Result<(), QemuError> {
        let mut wire = [0u8; MAX_WIRE];
        for &b in bytes {
            let req = match self.requests.feed(b) {
                None => continue,
                Some(Ok(r)) => r.msg,
                Some(Err(_)) => {
                    self.link_errors += 1;
                    continue;
                }
            };
            let reply = match req {
                BusRequest::Transaction { device, ops } => Some(self.bus.tunnelled(device, &ops)),
                BusRequest::Delay(ns) => {
                    self.bus.advance_ns(u64::from(ns));
                    None
                }
                BusRequest::Now => Some(BusResponse::Time(self.bus.now_ns() / 1000)),
                BusRequest::Ready => Some(self.next_tick(before_first_tick)?),
            };
            if let Some(r) = reply {
                let n = encode(&r, self.seq, &mut wire).map_err(QemuError::Encode)?;
                self.seq = self.seq.wrapping_add(1);
                replies.extend_from_slice(&wire[..n]);
            }
        }
        Ok(())
    }

    fn next_tick(
        &mut self,
        before_first_tick: &mut dyn FnMut() -> Result<(), QemuError>,
    ) -> Result<BusResponse, QemuError> {
        let t = match self.next_tick {
            Some(t) => t,
            None => {
                before_first_tick()?;
                (self.bus.now_ns() / 1_000_000 + 1) * 1000
            }
        };
        if t > self.end_us {
            self.ended = true;
            return Ok(BusResponse::End);
        }
        if self.pace == Pace::RealTime {
            let (wall, t0) = *self.origin.get_or_insert((Instant::now(), t));
            let due = wall + Duration::from_micros(t - t0);
            let now = Instant::now();
            if due > now {
                thread::sleep(due - now);
            }
        }
        self.bus.advance_to(t * 1000);
        self.next_tick = Some(t + 1000);
        self.ticks += 1;
        self.first_tick_at.get_or_insert_with(Instant::now);
        Ok(BusResponse::Tick(t))
    }
}

/// Serves the firmware's sensor-bus tunnel on `link` (QEMU's socket netdev, [`netdev`]) from
/// `bus` until the firmware asks for a tick past `end_us` (answered with `End`) or closes the
/// link. `before_first_tick` runs once, at the firmware's first `Ready` (e.g. to wait for its
/// replies to the setup commands); `poll` runs after every batch and whenever the link is
/// quiet for 200 ms, and returns whether to stop (or an error, e.g. a timeout). All requests of
/// one read are answered in one reply.
pub fn serve_bus_tunnel(
    link: &mut TcpStream,
    bus: &mut Bus,
    end_us: u64,
    pace: Pace,
    before_first_tick: &mut dyn FnMut() -> Result<(), QemuError>,
    poll: &mut dyn FnMut() -> Result<bool, QemuError>,
) -> Result<TunnelStats, QemuError> {
    let mut server = TunnelServer::new(bus, end_us, pace);
    let mut stats = TunnelStats::default();
    let mut frames = netdev::FrameReader::default();
    let mut replies = Vec::with_capacity(4096);
    let mut out = Vec::with_capacity(4096);
    let mut buf = [0u8; 16384];
    link.set_read_timeout(Some(Duration::from_millis(200)))
        .map_err(io("configuring the tunnel"))?;
    while !server.ended {
        let n = match link.read(&mut buf) {
            Ok(0) => break, // QEMU closed the link
            Ok(n) => n,
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock
                        | std::io::ErrorKind::TimedOut
                        | std::io::ErrorKind::Interrupted
                ) =>
            {
                if poll()? {
                    break;
                }
                continue;
            }
            Err(e) => {
                return Err(QemuError::Io {
                    what: "reading the bus tunnel",
                    source: e,
                })
            }
        };
        frames.extend(&buf[..n]);
        while let Some(payload) = frames.next_payload() {
            stats.frames += 1;
            server.feed(payload, &mut replies, before_first_tick)?;
        }
        stats.ticking = server.ticking();
        if !replies.is_empty() {
            netdev::frames_to_hub(&replies, &mut out);
            link.write_all(&out)
                .map_err(io("answering the bus tunnel"))?;
            replies.clear();
            out.clear();
        }
        if !server.ended && poll()? {
            break;
        }
    }
    stats.link_errors = server.link_errors;
    stats.ticks = server.ticks;
    Ok(stats)
}
