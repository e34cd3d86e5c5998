//! `stride live`: watch a hub stream, with a status line; `stride record` shares the session.

use super::{values, CliError};
use std::io::{IsTerminal, Write};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};
use stride_core::body::BodyDimensions;
use stride_core::protocol::HostMessage;
use stride_host::health::Health;
use stride_host::link::{Got, Link, Source};
use stride_host::recording::Writer;

/// Where the hub is.
#[derive(clap::Args, Debug, Clone)]
pub struct SourceArgs {
    /// Serial port of the hub (e.g. /dev/ttyACM0).
    #[arg(long, required_unless_present = "tcp", conflicts_with = "tcp")]
    pub port: Option<String>,
    /// TCP address of the hub (the firmware's UART under QEMU, `stride simulate --serve`, a bridge).
    #[arg(long)]
    pub tcp: Option<String>,
    /// Serial baud rate (240 Hz frames need ≥ 921600; ignored by USB CDC ports).
    #[arg(long, default_value_t = 921_600, value_parser = values::baud)]
    pub baud: u32,
}

impl SourceArgs {
    pub fn source(&self) -> Source {
        match (&self.port, &self.tcp) {
            (Some(p), _) => Source::Serial {
                path: p.clone(),
                baud: self.baud,
            },
            (None, Some(a)) => Source::Tcp(a.clone()),
            (None, None) => Source::Tcp(String::new()),
        }
    }
}

/// What to tell the hub.
#[derive(clap::Args, Debug, Clone)]
pub struct CommandArgs {
    /// Body height (m) to send before starting (with --mass).
    #[arg(long, requires = "mass", value_parser = values::height_m_f32)]
    pub height: Option<f32>,
    /// Body mass (kg) to send before starting (with --height).
    #[arg(long, requires = "height", value_parser = values::mass_kg_f32)]
    pub mass: Option<f32>,
    /// Calibrate on an N-pose held from now for this many seconds.
    #[arg(long, value_name = "SECONDS", value_parser = values::calibration_s)]
    pub calibrate: Option<f64>,
    /// Do not send Start (the hub is already streaming).
    #[arg(long)]
    pub no_start: bool,
    /// Do not send Stop at the end.
    #[arg(long)]
    pub keep_streaming: bool,
    /// End after this many seconds (default: until Ctrl-C or the stream ends).
    #[arg(long, value_parser = values::seconds)]
    pub seconds: Option<f64>,
}

/// Watch a hub stream live, with a status line.
///
/// The line shows the frame rate, lost and corrupt frames, each sensor's health and the hub's
/// status. Ctrl-C ends cleanly (Stop is sent unless --keep-streaming).
///
/// While it runs, type a letter and Enter: c calibrate (N-pose now), s start, x stop, p ping,
/// q quit.
///
/// Examples:
///   stride live --port /dev/ttyACM0 --height 1.80 --mass 75 --calibrate 1
///   stride live --tcp 127.0.0.1:4000 --json --seconds 60
///
/// Exit codes: 0 ended (Ctrl-C, --seconds, q, or the hub closed the stream); 1 the connection
/// failed; 2 bad usage; 3 the peer sent nothing decodable (e.g. another protocol version).
#[derive(clap::Args, Debug)]
#[command(verbatim_doc_comment)]
pub struct Args {
    #[command(flatten)]
    pub source: SourceArgs,
    #[command(flatten)]
    pub commands: CommandArgs,
    /// One JSON object per second on stdout, and a JSON summary at the end.
    #[arg(long)]
    pub json: bool,
}

static STOP: AtomicBool = AtomicBool::new(false);

extern "C" fn on_signal(_: libc::c_int) {
    // Only an atomic store: async-signal-safe.
    STOP.store(true, Ordering::SeqCst);
}

/// Ctrl-C and SIGTERM set a flag the session loop checks between reads.
fn install_signal_handlers() {
    #[cfg(unix)]
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        let h = on_signal as extern "C" fn(libc::c_int) as libc::sighandler_t;
        libc::signal(libc::SIGINT, h);
        libc::signal(libc::SIGTERM, h);
    }
}

/// How a session ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Ended {
    Interrupted,
    Duration,
    Closed,
    Quit,
}

impl Ended {
    fn name(self) -> &'static str {
        match self {
            Ended::Interrupted => "interrupted (Ctrl-C or SIGTERM)",
            Ended::Duration => "duration reached",
            Ended::Closed => "the hub closed the stream",
            Ended::Quit => "quit",
        }
    }
}

/// A finished session.
pub struct Session {
    pub health: Health,
    pub ended: Ended,
    pub seconds: f64,
    pub bytes: u64,
    pub recorded_bytes: u64,
}

fn commands_from_stdin() -> Option<std::sync::mpsc::Receiver<char>> {
    if !std::io::stdin().is_terminal() {
        return None;
    }
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || {
        let mut line = String::new();
        while std::io::stdin().read_line(&mut line).is_ok_and(|n| n > 0) {
            if let Some(c) = line.trim().chars().next() {
                if tx.send(c).is_err() {
                    break;
                }
            }
            line.clear();
        }
    });
    Some(rx)
}

/// Runs a session: connects, sends the commands, reads until the end, records into `writer`.
pub fn session<W: Write>(
    source: &Source,
    cmds: &CommandArgs,
    writer: &mut Writer<W>,
    json: bool,
    label: &str,
) -> Result<Session, CliError> {
    install_signal_handlers();
    let t0 = Instant::now();
    let us = || t0.elapsed().as_micros() as u64;
    let mut link = Link::open(source).map_err(|e| CliError::Failed(e.to_string()))?;
    let io = |what: &str, e: std::io::Error| CliError::Failed(format!("{source}: {what}: {e}"));
    let rec_io = |e: std::io::Error| CliError::Failed(format!("writing the recording: {e}"));
    writer
        .note(&format!("{label} from {source}"), us())
        .map_err(rec_io)?;
    let mut seq = 0u32;
    let mut send = |link: &mut Link, writer: &mut Writer<W>, m: HostMessage| {
        let bytes = link.send(&m, seq).map_err(|e| io("sending a command", e))?;
        seq = seq.wrapping_add(1);
        writer.sent(&bytes, us()).map_err(rec_io)
    };
    // The window is within values::calibration_s's range (the option's, or the key's 1 s).
    let calibrate = |window_s: f64| HostMessage::Calibrate {
        // A start in the past means "now" to the hub.
        start_us: 0,
        window_us: (window_s * 1e6) as u32,
    };
    // Each within its range (values::height_m_f32, values::mass_kg_f32).
    if let (Some(h), Some(m)) = (cmds.height, cmds.mass) {
        let body = BodyDimensions {
            height_m: h,
            mass_kg: m,
        };
        send(&mut link, writer, HostMessage::SetBodyDimensions(body))?;
    }
    if let Some(w) = cmds.calibrate {
        send(&mut link, writer, calibrate(w))?;
    }
    if !cmds.no_start {
        send(&mut link, writer, HostMessage::Start)?;
    }
    let keys = commands_from_stdin();
    let tty = std::io::stderr().is_terminal();
    let every = Duration::from_millis(if tty { 250 } else { 1000 });
    let mut next_print = t0 + every;
    let mut health = Health::new();
    let mut buf = vec![0u8; 1 << 16];
    let mut bytes = 0u64;
    let limit = cmds.seconds.map(Duration::from_secs_f64);
    let ended = loop {
        if STOP.load(Ordering::SeqCst) {
            break Ended::Interrupted;
        }
        if limit.is_some_and(|l| t0.elapsed() >= l) {
            break Ended::Duration;
        }
        if let Some(rx) = &keys {
            if let Ok(c) = rx.try_recv() {
                match c {
                    'c' => send(&mut link, writer, calibrate(cmds.calibrate.unwrap_or(1.0)))?,
                    's' => send(&mut link, writer, HostMessage::Start)?,
                    'x' => send(&mut link, writer, HostMessage::Stop)?,
                    'p' => {
                        let token = t0.elapsed().as_millis() as u32;
                        send(&mut link, writer, HostMessage::Ping { token })?
                    }
                    'q' => break Ended::Quit,
                    _ => eprintln!("\nkeys: c calibrate, s start, x stop, p ping, q quit"),
                }
            }
        }
        match link.read(&mut buf).map_err(|e| io("reading", e))? {
            Got::Data(n) => {
                let now = us();
                bytes += n as u64;
                writer
                    .received(&buf[..n], now, |r| health.on_message(now, r))
                    .map_err(rec_io)?;
            }
            Got::Idle => {}
            Got::Closed => break Ended::Closed,
        }
        if Instant::now() >= next_print {
            next_print += every;
            let now = us();
            if json {
                println!("{}", health.json(now));
            } else if tty {
                eprint!("\r\x1b[K{}", health.line(now));
            } else {
                eprintln!("{}", health.line(now));
            }
        }
    };
    if tty && !json {
        eprintln!();
    }
    if ended != Ended::Closed && !cmds.keep_streaming {
        // Stop, then take what is still on its way (the hub's last frames and its Status).
        if send(&mut link, writer, HostMessage::Stop).is_ok() {
            let until = Instant::now() + Duration::from_millis(300);
            while Instant::now() < until {
                match link.read(&mut buf) {
                    Ok(Got::Data(n)) => {
                        let now = us();
                        bytes += n as u64;
                        writer
                            .received(&buf[..n], now, |r| health.on_message(now, r))
                            .map_err(rec_io)?;
                    }
                    Ok(Got::Idle) => {}
                    _ => break,
                }
            }
        }
    }
    writer
        .note(&format!("session ended: {}", ended.name()), us())
        .map_err(rec_io)?;
    Ok(Session {
        health,
        ended,
        seconds: t0.elapsed().as_secs_f64(),
        bytes,
        recorded_bytes: writer.bytes_written(),
    })
}

/// Prints the end-of-session summary; errors if nothing decodable came.
pub fn summary(
    s: &mut Session,
    source: &Source,
    json: bool,
    file: Option<&PathBuf>,
) -> Result<(), CliError> {
    let h = &mut s.health;
    let rate = if s.seconds > 0.0 {
        h.frames as f64 / s.seconds
    } else {
        0.0
    };
    if json {
        let mut v = h.json((s.seconds * 1e6) as u64);
        v["source"] = source.to_string().into();
        v["ended"] = s.ended.name().into();
        v["seconds"] = s.seconds.into();
        v["mean_rate_hz"] = rate.into();
        v["bytes"] = s.bytes.into();
        if let Some(f) = file {
            v["recording"] = f.display().to_string().into();
            v["recording_bytes"] = s.recorded_bytes.into();
        }
        println!("{v}");
    } else {
        println!(
            "{source}: {} after {:.1} s: {} frames ({rate:.1} Hz mean), {} lost, {} corrupt, {} status messages, {} bytes",
            s.ended.name(),
            s.seconds,
            h.frames,
            h.lost,
            h.corrupt,
            h.statuses,
            s.bytes
        );
        // Sensors with the same account share a line.
        let mut groups: Vec<(String, Vec<&str>)> = Vec::new();
        for (i, seg) in stride_core::body::Segment::ALL.iter().enumerate() {
            let parts: Vec<String> = stride_host::health::CONDITIONS
                .iter()
                .zip(h.totals[i])
                .filter(|(_, n)| *n > 0)
                .map(|((name, _), n)| format!("{name} in {n} frames"))
                .collect();
            if parts.is_empty() {
                continue;
            }
            let text = parts.join(", ");
            match groups.iter_mut().find(|g| g.0 == text) {
                Some(g) => g.1.push(seg.name()),
                None => groups.push((text, vec![seg.name()])),
            }
        }
        for (text, segs) in groups {
            let who = if segs.len() == stride_core::body::SEGMENT_COUNT {
                "all sensors".to_string()
            } else {
                segs.join(", ")
            };
            println!("  {who}: {text}");
        }
        if let Some(f) = file {
            println!("recorded {} bytes to {}", s.recorded_bytes, f.display());
        }
    }
    if h.frames == 0 && h.statuses == 0 && h.device.is_none() && s.bytes > 0 {
        let why = if h.schema_mismatch > 0 {
            "its frames are of another protocol version (schema key mismatch)"
        } else {
            "nothing in it decodes as stride protocol"
        };
        return Err(CliError::InvalidData(format!(
            "{source}: {} bytes received but {why}",
            s.bytes
        )));
    }
    Ok(())
}

pub fn run(a: Args) -> Result<(), CliError> {
    let source = a.source.source();
    let mut w =
        Writer::new(std::io::sink()).map_err(|e| CliError::Failed(format!("internal: {e}")))?;
    let mut s = session(&source, &a.commands, &mut w, a.json, "live")?;
    summary(&mut s, &source, a.json, None)
}
