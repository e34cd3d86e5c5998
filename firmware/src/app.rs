//! The application loop: host commands and link samples in, protocol bytes out.
//!
//! Board code only moves bytes; everything the hub decides happens in
//! [`stride_core::hub::Hub`], so the firmware and the in-process run on the host give the same
//! bytes for the same inputs. This module adds what sits between the ports and the hub: the two
//! streaming decoders, the hub's notion of "now" for commands, and the order in which the ports
//! are served.
//!
//! Order matters for byte-identity. Each [`App::poll`] first takes every command byte that is
//! waiting on the host port, and only then, and only while the hub is streaming, reads the link
//! up to the end of one link frame. Commands the host sends before the simulator starts
//! streaming are therefore all applied before the first sample set, and link bytes that arrive
//! before `Start` stay in the link's backend instead of being consumed.
//!
//! The ports are `embedded-io` traits, so host tests drive the loop with buffers.

use embedded_io::{Read, ReadReady, Write};
use stride_core::hub::{Hub, HubIdentity};
use stride_core::pipeline::PipelineConfig;
use stride_core::protocol::link::LinkMessage;
use stride_core::protocol::{Decoder, DecoderStats, HostMessage};
use stride_core::time::Instant;

/// What one [`App::poll`] did.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Poll {
    /// No byte was waiting on either port.
    Idle,
    /// Some bytes were taken and handled.
    Busy,
    /// The link sent `End` and the hub has written its last `Status`: flush and stop.
    Ended,
}

/// A port failed (never on the QEMU board, whose UARTs are infallible).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Error<H, L> {
    /// The host port (protocol in and out).
    Host(H),
    /// The sensor link.
    Link(L),
}

/// The hub application: the [`Hub`] and the decoders of its two input streams.
pub struct App {
    hub: Hub,
    commands: Decoder<HostMessage>,
    link: Decoder<LinkMessage>,
    /// Time of the last sample set received (zero before the first): the hub time of commands.
    now: Instant,
    link_errors: u32,
    ended: bool,
}

impl App {
    /// A hub with the default pipeline, reporting `identity`.
    pub fn new(identity: HubIdentity) -> Self {
        App {
            hub: Hub::new(identity, PipelineConfig::default()),
            commands: Decoder::new(),
            link: Decoder::new(),
            now: Instant::ZERO,
            link_errors: 0,
            ended: false,
        }
    }

    /// The hub, for its counters.
    pub fn hub(&self) -> &Hub {
        &self.hub
    }

    /// Link frames that could not be decoded.
    pub fn link_errors(&self) -> u32 {
        self.link_errors
    }

    /// What the link decoder has seen.
    pub fn link_stats(&self) -> DecoderStats {
        self.link.stats()
    }

    /// What the command decoder has seen.
    pub fn command_stats(&self) -> DecoderStats {
        self.commands.stats()
    }

    /// Announces the hub (`DeviceInfo`) on the host port.
    pub fn boot<W: Write>(&mut self, host: &mut W) -> Result<(), W::Error> {
        let mut out = Emitter::new(host);
        self.hub.boot(&mut |b| out.emit(b));
        out.finish()
    }

    /// Serves the ports once: every waiting command byte, then (while streaming) link bytes up
    /// to the end of one link frame. Never blocks on an empty port.
    pub fn poll<H, L>(
        &mut self,
        host: &mut H,
        link: &mut L,
    ) -> Result<Poll, Error<H::Error, L::Error>>
    where
        H: Read + ReadReady + Write,
        L: Read + ReadReady,
    {
        let mut busy = false;
        while let Some(byte) = read_byte(host).map_err(Error::Host)? {
            busy = true;
            match self.commands.feed(byte) {
                None => {}
                Some(Ok(received)) => {
                    let mut out = Emitter::new(host);
                    self.hub
                        .on_command(received.msg, self.now, &mut |b| out.emit(b));
                    out.finish().map_err(Error::Host)?;
                }
                Some(Err(_)) => self.hub.on_bad_command(),
            }
        }
        if self.ended {
            return Ok(Poll::Ended);
        }
        if self.hub.is_streaming() {
            while let Some(byte) = read_byte(link).map_err(Error::Link)? {
                busy = true;
                let Some(result) = self.link.feed(byte) else {
                    continue;
                };
                match result {
                    Ok(received) => {
                        let mut out = Emitter::new(host);
                        match received.msg {
                            LinkMessage::Samples(set) => {
                                self.now = set.time();
                                self.hub.on_samples(&set, &mut |b| out.emit(b));
                            }
                            LinkMessage::End => {
                                self.hub.on_end(&mut |b| out.emit(b));
                                self.ended = true;
                            }
                        }
                        out.finish().map_err(Error::Host)?;
                    }
                    Err(_) => self.link_errors = self.link_errors.wrapping_add(1),
                }
                break; // one link frame per poll: commands are looked at between frames
            }
        }
        Ok(match (self.ended, busy) {
            (true, _) => Poll::Ended,
            (false, true) => Poll::Busy,
            (false, false) => Poll::Idle,
        })
    }

    /// Polls until the link ends. Spins while idle: under QEMU there is nothing to sleep for.
    pub fn run_until_end<H, L>(
        &mut self,
        host: &mut H,
        link: &mut L,
    ) -> Result<(), Error<H::Error, L::Error>>
    where
        H: Read + ReadReady + Write,
        L: Read + ReadReady,
    {
        while self.poll(host, link)? != Poll::Ended {}
        Ok(())
    }
}

/// One byte if the port has one waiting.
fn read_byte<P: Read + ReadReady>(port: &mut P) -> Result<Option<u8>, P::Error> {
    if !port.read_ready()? {
        return Ok(None);
    }
    let mut byte = [0u8; 1];
    Ok(match port.read(&mut byte)? {
        0 => None, // end of stream
        _ => Some(byte[0]),
    })
}

/// Adapts a fallible writer to the hub's infallible `emit` callback: the first error is kept
/// (and later bytes dropped) until [`Emitter::finish`] reports it.
struct Emitter<'a, W: Write> {
    out: &'a mut W,
    error: Option<W::Error>,
}

impl<'a, W: Write> Emitter<'a, W> {
    fn new(out: &'a mut W) -> Self {
        Emitter { out, error: None }
    }

    fn emit(&mut self, bytes: &[u8]) {
        if self.error.is_none() {
            if let Err(e) = self.out.write_all(bytes) {
                self.error = Some(e);
            }
        }
    }

    fn finish(self) -> Result<(), W::Error> {
        match self.error {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }
}
