//! The application loop on a board with sensors: host commands in, the 17 nodes sampled at
//! 1 kHz through [`Sampler`], the hub's bytes out, the watchdog fed.
//!
//! Board-agnostic: the sensors are embedded-hal `SpiDevice`s, the host port is `embedded-io`,
//! time is passed in. The board calls [`SensorApp::poll_commands`] whenever it likes and
//! [`SensorApp::tick`] once per millisecond. Host tests run the same code against stride-sim's
//! simulated bus, and the in-process reference run is this code too, so bytes match.

use crate::app::Emitter;
use crate::drivers::SensorSpi;
use crate::sampler::Sampler;
use crate::transfers::Progress;
use crate::watchdog::Watchdog;
use embedded_hal::delay::DelayNs;
use embedded_io::{Read, ReadReady, Write};
use stride_core::hub::{Hub, HubIdentity};
use stride_core::pipeline::PipelineConfig;
use stride_core::protocol::{Decoder, DecoderStats, HostMessage};
use stride_core::time::Instant;

/// The hub application with its sensors.
pub struct SensorApp<S> {
    hub: Hub,
    sampler: Sampler<S>,
    commands: Decoder<HostMessage>,
    now: Instant,
}

impl<S: SensorSpi> SensorApp<S> {
    /// A hub with the default pipeline over `sampler`'s nodes.
    pub fn new(identity: HubIdentity, sampler: Sampler<S>) -> Self {
        SensorApp {
            hub: Hub::new(identity, PipelineConfig::default()),
            sampler,
            commands: Decoder::new(),
            now: Instant::ZERO,
        }
    }

    /// The hub, for its counters.
    pub fn hub(&self) -> &Hub {
        &self.hub
    }

    /// The sensor scheduler, for its health counters.
    pub fn sampler(&self) -> &Sampler<S> {
        &self.sampler
    }

    /// What the command decoder has seen.
    pub fn command_stats(&self) -> DecoderStats {
        self.commands.stats()
    }

    /// Finds and configures the sensors, then announces the hub with the nodes that answered.
    /// `board` moves the sensors' transfers on ([`crate::transfers`]).
    pub fn boot<H: Write, D: DelayNs>(
        &mut self,
        host: &mut H,
        delay: &mut D,
        now_us: impl FnMut() -> u64,
        board: &mut impl Progress,
    ) -> Result<(), H::Error> {
        self.sampler.boot(delay, now_us, board);
        let answered = self.sampler.health().failed ^ ((1 << stride_core::body::SEGMENT_COUNT) - 1);
        self.hub.set_sensors_present(answered);
        self.hub.set_sensor_health(&self.sampler.health());
        let mut out = Emitter::new(host);
        self.hub.boot(&mut |b| out.emit(b));
        out.finish()
    }

    /// Applies every command byte waiting on the host port; true if any byte came.
    pub fn poll_commands<H: Read + ReadReady + Write>(
        &mut self,
        host: &mut H,
    ) -> Result<bool, H::Error> {
        let mut busy = false;
        while let Some(byte) = crate::app::read_byte(host)? {
            busy = true;
            match self.commands.feed(byte) {
                None => {}
                Some(Ok(received)) => {
                    // A command may ask for a status.
                    self.hub.set_sensor_health(&self.sampler.health());
                    let mut out = Emitter::new(host);
                    self.hub
                        .on_command(received.msg, self.now, &mut |b| out.emit(b));
                    out.finish()?;
                }
                Some(Err(_)) => self.hub.on_bad_command(),
            }
        }
        Ok(busy)
    }

    /// One 1 kHz tick at hub time `now`: reads every node (`board` moves the transfers on),
    /// runs the pipeline, writes what the hub emits, feeds the watchdog.
    pub fn tick<H: Write, W: Watchdog>(
        &mut self,
        now: Instant,
        host: &mut H,
        watchdog: &mut W,
        board: &mut impl Progress,
    ) -> Result<(), H::Error> {
        let set = self.sampler.tick(now, board);
        self.now = now;
        // The report goes into frames (which sensors failed) and the status messages sent with
        // them (all of it): built only for those, not at every tick.
        if self.hub.status_due(now) {
            self.hub.set_sensor_health(&self.sampler.health());
        } else if self.hub.frame_due(now) {
            self.hub.set_failed_sensors(self.sampler.failed());
        }
        let mut out = Emitter::new(host);
        self.hub.on_samples(&set, &mut |b| out.emit(b));
        watchdog.feed();
        out.finish()
    }

    /// The end of a run: a last status.
    pub fn end<H: Write>(&mut self, host: &mut H) -> Result<(), H::Error> {
        self.hub.set_sensor_health(&self.sampler.health());
        let mut out = Emitter::new(host);
        self.hub.on_end(&mut |b| out.emit(b));
        out.finish()
    }
}
