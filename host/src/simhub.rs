//! A simulated hub on a TCP port: stride-core's hub (in process) or the firmware under QEMU,
//! fed by a scenario's virtual IMUs, serving one client that speaks the host protocol — so
//! `stride live` and `stride record` can be tried, tested and measured without hardware.
//!
//! Like the firmware, the hub takes samples only while streaming; the scenario's body
//! dimensions and N-pose calibration are applied at boot (the subject stands in N-pose at the
//! start of every scenario), and the client's commands after that.

use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use stride_core::hub::Hub;
use stride_core::pipeline::PipelineConfig;
use stride_core::protocol::{Decoder, EncodeError, HostMessage};
use stride_sim::session::QEMU_IDENTITY;
use stride_sim::Scenario;

/// Why the firmware could not be served under QEMU.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimHubError {
    #[error(
        "firmware image {} does not exist; build it with `cargo build --release` in firmware/",
        elf.display()
    )]
    NoFirmware { elf: PathBuf },
    #[error("cannot start qemu-system-arm: {0}")]
    StartQemu(#[source] std::io::Error),
    #[error("QEMU did not connect UART0 and its Ethernet tunnel within 10 s")]
    QemuTimeout,
    /// A setup command did not fit a wire frame.
    #[error("{0}")]
    Encode(EncodeError),
    /// The sockets between the client, QEMU's UART0 and its bus tunnel.
    #[error(transparent)]
    Io(#[from] std::io::Error),
}

/// What a served session did.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Served {
    pub sample_sets: u64,
    pub bytes_sent: u64,
    pub commands: u64,
    pub bad_commands: u64,
    /// The client went away before the scenario ended.
    pub client_left: bool,
}

fn scenario_setup(s: &Scenario) -> impl Iterator<Item = HostMessage> + '_ {
    s.commands
        .iter()
        .copied()
        .filter(|c| !matches!(c, HostMessage::Start))
}

/// Serves one client on `listener` with the in-process hub. `realtime`: samples at the
/// scenario's rate on the wall clock (else as fast as the client reads). Ends when the samples
/// end, the client leaves, or `stop` is set.
pub fn serve_in_process(
    listener: &TcpListener,
    scenario: &Scenario,
    realtime: bool,
    stop: &AtomicBool,
) -> std::io::Result<Served> {
    let (mut sock, _) = listener.accept()?;
    sock.set_nodelay(true)?;
    // A read timeout, not non-blocking mode: that flag would be shared with the writing clone.
    sock.set_read_timeout(Some(Duration::from_millis(1)))?;
    let mut out = sock.try_clone()?;
    let mut served = Served::default();
    let mut pending: Vec<u8> = Vec::with_capacity(1 << 16);
    let mut hub = Hub::new(QEMU_IDENTITY, PipelineConfig::default());
    hub.boot(&mut |b| pending.extend_from_slice(b));
    for cmd in scenario_setup(scenario) {
        hub.on_command(cmd, stride_core::time::Instant::ZERO, &mut |b| {
            pending.extend_from_slice(b)
        });
    }
    let mut decoder = Decoder::<HostMessage>::new();
    let mut samples = scenario.sample_sets();
    let rate = scenario.sim.rate_hz as f64;
    let mut k = 0u64;
    let mut now = stride_core::time::Instant::ZERO;
    let mut t_stream: Option<Instant> = None;
    let mut streamed_before = 0u64;
    let mut buf = [0u8; 4096];
    loop {
        if stop.load(Ordering::SeqCst) {
            break;
        }
        // Commands first, as the firmware serves its host port before its sensor link.
        match sock.read(&mut buf) {
            Ok(0) => {
                served.client_left = true;
                break;
            }
            Ok(n) => decoder.feed_slice(&buf[..n], |r| match r {
                Ok(m) => {
                    served.commands += 1;
                    hub.on_command(m.msg, now, &mut |b| pending.extend_from_slice(b));
                }
                Err(_) => {
                    served.bad_commands += 1;
                    hub.on_bad_command();
                }
            }),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock
                        | std::io::ErrorKind::TimedOut
                        | std::io::ErrorKind::Interrupted
                ) => {}
            Err(_) => {
                served.client_left = true;
                break;
            }
        }
        let mut ended = false;
        if hub.is_streaming() {
            let t = *t_stream.get_or_insert_with(|| {
                streamed_before = k;
                Instant::now()
            });
            // The samples due on the wall clock, or else a batch of 100 ms.
            let due = if realtime {
                streamed_before + (t.elapsed().as_secs_f64() * rate) as u64
            } else {
                k + 100
            };
            while k < due {
                match samples.next() {
                    Some(set) => {
                        now = set.time();
                        hub.on_samples(&set, &mut |b| pending.extend_from_slice(b));
                        k += 1;
                    }
                    None => {
                        hub.on_end(&mut |b| pending.extend_from_slice(b));
                        ended = true;
                        break;
                    }
                }
            }
        } else {
            t_stream = None;
        }
        if !pending.is_empty() {
            if out.write_all(&pending).is_err() {
                served.client_left = true;
                break;
            }
            served.bytes_sent += pending.len() as u64;
            pending.clear();
        }
        if ended {
            break;
        }
    }
    served.sample_sets = k;
    let _ = out.flush();
    let _ = sock.shutdown(std::net::Shutdown::Both);
    Ok(served)
}

/// Serves one client on `listener` with the firmware image `elf` under QEMU: the client's bytes
/// go to the firmware's UART0 and back, the scenario's setup commands first; the firmware's
/// sensor bus (tunnelled over the board's Ethernet) is served from stride-sim's simulated
/// parts once the hub streams. `realtime`: ticks paced to the wall clock, so the hub streams
/// in real time (else as fast as the firmware runs under QEMU).
pub fn serve_qemu(
    listener: &TcpListener,
    elf: &Path,
    scenario: &Scenario,
    realtime: bool,
    stop: &AtomicBool,
) -> Result<Served, SimHubError> {
    use stride_core::protocol::{encode, MAX_WIRE};
    if !elf.exists() {
        return Err(SimHubError::NoFirmware {
            elf: elf.to_path_buf(),
        });
    }
    let l0 = TcpListener::bind("127.0.0.1:0")?;
    let l1 = TcpListener::bind("127.0.0.1:0")?;
    let p0 = l0.local_addr()?.port();
    let p1 = l1.local_addr()?.port();
    let (mut client, _) = listener.accept()?;
    let mut child = std::process::Command::new("qemu-system-arm")
        .args(stride_sim::qemu::qemu_args(elf, p0, p1))
        .stdin(std::process::Stdio::null())
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .map_err(SimHubError::StartQemu)?;
    let result = (|| -> Result<Served, SimHubError> {
        let accept = |l: &TcpListener| -> Result<TcpStream, SimHubError> {
            l.set_nonblocking(true)?;
            let deadline = Instant::now() + Duration::from_secs(10);
            loop {
                match l.accept() {
                    Ok((s, _)) => {
                        s.set_nonblocking(false)?;
                        s.set_nodelay(true)?;
                        return Ok(s);
                    }
                    Err(e) if e.kind() == std::io::ErrorKind::WouldBlock => {
                        if Instant::now() > deadline {
                            return Err(SimHubError::QemuTimeout);
                        }
                        std::thread::sleep(Duration::from_millis(5));
                    }
                    Err(e) => return Err(e.into()),
                }
            }
        };
        let mut uart0 = accept(&l0)?;
        let mut tunnel = accept(&l1)?;
        let mut served = Served::default();
        let mut wire = [0u8; MAX_WIRE];
        // The scenario's setup goes first, with sequence numbers of its own; the client's
        // commands follow with theirs (the hub counts a restart, nothing is lost).
        for (seq, cmd) in scenario_setup(scenario).enumerate() {
            let n = encode(&cmd, seq as u32, &mut wire).map_err(SimHubError::Encode)?;
            uart0.write_all(&wire[..n])?;
        }
        // Client → UART0 in a thread; the bus tunnel in another; UART0 → client here.
        let mut c_in = client.try_clone()?;
        let mut u0_out = uart0.try_clone()?;
        // The client closing its end is seen here (a hub that stopped streaming at the
        // client's Stop would otherwise leave nothing to write and find out).
        let closed = Arc::new(AtomicBool::new(false));
        let closed_up = Arc::clone(&closed);
        let up = std::thread::spawn(move || -> (u64, u64) {
            let mut buf = [0u8; 4096];
            let mut d = Decoder::<HostMessage>::new();
            while let Ok(n) = c_in.read(&mut buf) {
                if n == 0 || u0_out.write_all(&buf[..n]).is_err() {
                    break;
                }
                d.feed_slice(&buf[..n], |_| {});
            }
            closed_up.store(true, Ordering::SeqCst);
            let st = d.stats();
            (st.ok, st.corrupt + st.schema_mismatch + st.malformed)
        });
        let tunnel_ctl = tunnel.try_clone()?;
        // The firmware's sensor bus, tunnelled over Ethernet, served from the simulated parts.
        // Its first tick waits until the hub streams (the client's Start), as a hub takes
        // samples only while streaming; the simulated walk then starts with its N-pose.
        let streaming = Arc::new(AtomicBool::new(false));
        let quit = Arc::new(AtomicBool::new(false));
        let (st, q) = (Arc::clone(&streaming), Arc::clone(&quit));
        let sc = scenario.clone();
        let feeder = std::thread::spawn(move || -> u64 {
            let mut bus = stride_sim::bus::Bus::new(sc.imus(), stride_sim::bus::FaultScript::new());
            let end_us = (sc.seconds * 1e6) as u64;
            let r = stride_sim::qemu::serve_bus_tunnel(
                &mut tunnel,
                &mut bus,
                end_us,
                if realtime {
                    stride_sim::qemu::Pace::RealTime
                } else {
                    stride_sim::qemu::Pace::Unpaced
                },
                &mut || {
                    while !st.load(Ordering::SeqCst) && !q.load(Ordering::SeqCst) {
                        std::thread::sleep(Duration::from_millis(5));
                    }
                    Ok(())
                },
                &mut || Ok(q.load(Ordering::SeqCst)),
            );
            // Ended, or cut off when the client left: either way, the milliseconds simulated.
            let _ = r;
            bus.now_ns() / 1_000_000
        });
        uart0.set_read_timeout(Some(Duration::from_millis(50)))?;
        let mut buf = [0u8; 8192];
        let mut hub = Decoder::<stride_core::protocol::HubMessage>::new();
        loop {
            if stop.load(Ordering::SeqCst) {
                break;
            }
            if closed.load(Ordering::SeqCst) {
                served.client_left = true;
                break;
            }
            match uart0.read(&mut buf) {
                Ok(0) => break, // the firmware ended (QEMU exited)
                Ok(n) => {
                    if !streaming.load(Ordering::SeqCst) {
                        hub.feed_slice(&buf[..n], |m| {
                            if let Ok(r) = m {
                                match r.msg {
                                    stride_core::protocol::HubMessage::Status(s) if s.streaming => {
                                        streaming.store(true, Ordering::SeqCst)
                                    }
                                    stride_core::protocol::HubMessage::Frame(_) => {
                                        streaming.store(true, Ordering::SeqCst)
                                    }
                                    _ => {}
                                }
                            }
                        });
                    }
                    if client.write_all(&buf[..n]).is_err() {
                        served.client_left = true;
                        break;
                    }
                    served.bytes_sent += n as u64;
                    if n < buf.len() {
                        std::thread::sleep(stride_sim::qemu::UART0_READ_PAUSE);
                    }
                }
                Err(e)
                    if matches!(
                        e.kind(),
                        std::io::ErrorKind::WouldBlock | std::io::ErrorKind::TimedOut
                    ) => {}
                Err(_) => break,
            }
        }
        let _ = client.shutdown(std::net::Shutdown::Both);
        let _ = uart0.shutdown(std::net::Shutdown::Both);
        // Unblock the bus server if the firmware stopped asking.
        quit.store(true, Ordering::SeqCst);
        let _ = tunnel_ctl.shutdown(std::net::Shutdown::Both);
        let (ok, bad) = up.join().unwrap_or((0, 0));
        served.commands = ok;
        served.bad_commands = bad;
        served.sample_sets = feeder.join().unwrap_or(0);
        Ok(served)
    })();
    let _ = child.kill();
    let _ = child.wait();
    result
}
