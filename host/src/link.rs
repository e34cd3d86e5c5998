//! A connection to a hub: a serial port (USB CDC or a UART adapter) or TCP (the firmware's UART
//! under QEMU, a simulated hub, a network bridge). Reads time out so the caller can check for
//! Ctrl-C and update its display; commands go out as protocol frames.

use std::io::{Read, Write};
use std::net::TcpStream;
use std::time::Duration;
use stride_core::protocol::{encode, EncodeError, HostMessage, MAX_WIRE};

/// How often a read returns when nothing arrives.
pub const READ_TIMEOUT: Duration = Duration::from_millis(50);

/// Where the hub is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Source {
    Serial { path: String, baud: u32 },
    Tcp(String),
}

impl std::fmt::Display for Source {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Source::Serial { path, baud } => write!(f, "{path} at {baud} baud"),
            Source::Tcp(a) => write!(f, "tcp {a}"),
        }
    }
}

/// What a read gave.
#[derive(Debug, PartialEq, Eq)]
pub enum Got {
    Data(usize),
    /// Nothing within the timeout.
    Idle,
    /// The peer closed the connection (TCP) or the device went away.
    Closed,
}

/// An open connection.
pub enum Link {
    Tcp(TcpStream),
    Serial(Box<dyn serialport::SerialPort>),
}

/// Why the connection failed.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum LinkError {
    /// The TCP connection could not be made or set up.
    #[error("cannot connect to {source_}: {err}")]
    Connect {
        source_: String,
        err: std::io::Error,
    },
    /// The serial port could not be opened.
    #[error("cannot connect to {source_}: {err}")]
    Serial {
        source_: String,
        err: serialport::Error,
    },
    #[error("{source_}: {err}")]
    Io {
        source_: String,
        err: std::io::Error,
    },
}

/// A command that did not fit a wire frame (inside the `io::Error` [`Link::send`] returns).
#[derive(Debug, thiserror::Error)]
#[error("{0}")]
pub struct EncodeFailed(pub EncodeError);

impl Link {
    pub fn open(source: &Source) -> Result<Link, LinkError> {
        let fail = |err: std::io::Error| LinkError::Connect {
            source_: source.to_string(),
            err,
        };
        match source {
            Source::Tcp(addr) => {
                let s = TcpStream::connect(addr).map_err(fail)?;
                s.set_read_timeout(Some(READ_TIMEOUT)).map_err(fail)?;
                s.set_nodelay(true).map_err(fail)?;
                Ok(Link::Tcp(s))
            }
            Source::Serial { path, baud } => {
                let p = serialport::new(path, *baud)
                    .timeout(READ_TIMEOUT)
                    .open()
                    .map_err(|err| LinkError::Serial {
                        source_: source.to_string(),
                        err,
                    })?;
                Ok(Link::Serial(p))
            }
        }
    }

    /// Reads what has arrived into `buf`.
    pub fn read(&mut self, buf: &mut [u8]) -> std::io::Result<Got> {
        let r = match self {
            Link::Tcp(s) => s.read(buf),
            Link::Serial(p) => p.read(buf),
        };
        match r {
            Ok(0) => Ok(Got::Closed),
            Ok(n) => Ok(Got::Data(n)),
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::WouldBlock
                        | std::io::ErrorKind::TimedOut
                        | std::io::ErrorKind::Interrupted
                ) =>
            {
                Ok(Got::Idle)
            }
            Err(e)
                if matches!(
                    e.kind(),
                    std::io::ErrorKind::ConnectionReset
                        | std::io::ErrorKind::BrokenPipe
                        | std::io::ErrorKind::UnexpectedEof
                ) =>
            {
                Ok(Got::Closed)
            }
            Err(e) => Err(e),
        }
    }

    /// Sends a command with sequence number `seq`; returns the wire bytes sent.
    pub fn send(&mut self, msg: &HostMessage, seq: u32) -> std::io::Result<Vec<u8>> {
        let mut wire = [0u8; MAX_WIRE];
        let n = encode(msg, seq, &mut wire).map_err(|e| std::io::Error::other(EncodeFailed(e)))?;
        match self {
            Link::Tcp(s) => {
                s.write_all(&wire[..n])?;
                s.flush()?;
            }
            Link::Serial(p) => {
                p.write_all(&wire[..n])?;
                p.flush()?;
            }
        }
        Ok(wire[..n].to_vec())
    }
}
