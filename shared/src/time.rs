//! Hub time: a monotonic microsecond count passed in by the caller, never read from a clock.

/// A point in hub time, in microseconds since the hub started.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub struct Instant {
    pub micros: u64,
}

impl Instant {
    pub const ZERO: Instant = Instant { micros: 0 };
    pub const fn from_micros(micros: u64) -> Self {
        Instant { micros }
    }
    pub const fn from_millis(ms: u64) -> Self {
        Instant { micros: ms * 1000 }
    }
    /// Seconds since start, for arithmetic.
    pub fn secs_f32(self) -> f32 {
        self.micros as f32 * 1e-6
    }
    /// Microseconds from `earlier` to `self`, or `None` if `earlier` is later.
    pub fn since(self, earlier: Instant) -> Option<u64> {
        self.micros.checked_sub(earlier.micros)
    }
}
