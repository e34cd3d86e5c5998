//! The QEMU bridge: runs the hub firmware on `qemu-system-arm -machine mps2-an386`, sends the
//! host's commands on UART0 and a scenario's sample sets on UART1 (the sensor link), and collects
//! everything the firmware sends on UART0.

use crate::session::Scenario;
use std::io::{Read, Write};
use std::net::{TcpListener, TcpStream};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Arc;
use std::thread;
use std::time::{Duration, Instant};
use stride_core::protocol::link::LinkMessage;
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

/// The `qemu-system-arm` arguments for a firmware image with UART0/UART1 on two TCP ports.
pub fn qemu_args(elf: &Path, uart0: u16, uart1: u16) -> Vec<String> {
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
        "-serial".into(),
        format!("tcp:127.0.0.1:{uart1}"),
        "-kernel".into(),
        elf.display().to_string(),
    ])
    .collect()
}

/// Runs `scenario` on the firmware image `elf`; gives up after `timeout`.
pub fn run(elf: &Path, scenario: &Scenario, timeout: Duration) -> Result<QemuRun, QemuError> {
    if !elf.exists() {
        return Err(QemuError::NoFirmware(elf.to_path_buf()));
    }
    let l0 = TcpListener::bind("127.0.0.1:0").map_err(io("binding UART0's port"))?;
    let l1 = TcpListener::bind("127.0.0.1:0").map_err(io("binding UART1's port"))?;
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
    let mut uart1 = accept(&l1, "UART1")?;

    // The collector keeps every byte and counts the hub's Status replies as they come.
    let mut reader = uart0.try_clone().map_err(io("cloning UART0"))?;
    let statuses = Arc::new(AtomicUsize::new(0));
    let seen = Arc::clone(&statuses);
    let collector = thread::spawn(move || {
        let mut all = Vec::new();
        let mut decoder = Decoder::<HubMessage>::new();
        let mut buf = [0u8; 4096];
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
    // The hub answers every command with a Status. Stream samples only once all are answered, so
    // the commands take effect before the first sample on every run.
    let deadline = Instant::now() + Duration::from_secs(30);
    while statuses.load(Ordering::SeqCst) < scenario.commands.len() {
        if Instant::now() > deadline {
            return Err(QemuError::Timeout(
                Duration::from_secs(30),
                "no Status reply to the commands".into(),
            ));
        }
        thread::sleep(Duration::from_millis(2));
    }

    // Batch writes: one syscall per ~64 KiB, not per sample.
    let mut batch = Vec::with_capacity(1 << 16);
    let mut seq = 0u32;
    for set in scenario
        .sample_sets()
        .map(LinkMessage::Samples)
        .chain(std::iter::once(LinkMessage::End))
    {
        let n = encode(&set, seq, &mut wire).map_err(QemuError::Encode)?;
        seq = seq.wrapping_add(1);
        batch.extend_from_slice(&wire[..n]);
        if batch.len() > 60_000 {
            uart1.write_all(&batch).map_err(io("streaming samples"))?;
            batch.clear();
        }
        if start.elapsed() > timeout {
            return Err(QemuError::Timeout(timeout, String::new()));
        }
    }
    uart1.write_all(&batch).map_err(io("streaming samples"))?;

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
    drop(uart1);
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
    })
}
