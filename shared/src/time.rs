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
        micros_f32(self.micros) * 1e-6
    }
    /// Microseconds from `earlier` to `self`, or `None` if `earlier` is later.
    pub fn since(self, earlier: Instant) -> Option<u64> {
        self.micros.checked_sub(earlier.micros)
    }
}

/// `us` as `f32`, rounded to nearest like `us as f32`. Through `u32` when it fits: on the hub that
/// conversion is one instruction, the `u64` one a library call, and the result is the same.
pub fn micros_f32(us: u64) -> f32 {
    match u32::try_from(us) {
        Ok(small) => small as f32,
        Err(_) => wide_f32(us),
    }
}

// Out of line: the compiler sees that both branches above give `us as f32` and, inlined, would
// fold them back into the library call.
#[inline(never)]
fn wide_f32(us: u64) -> f32 {
    us as f32
}

/// A span of `us` microseconds in seconds.
pub fn seconds(us: u64) -> f32 {
    micros_f32(us) * 1e-6
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conversions_round_like_the_u64_cast() {
        for us in [
            0u64,
            1,
            999,
            16_777_217,
            4_294_967_295,
            4_294_967_296,
            u64::MAX,
        ] {
            assert_eq!(micros_f32(us), us as f32, "{us}");
        }
        assert_eq!(seconds(1000), 1000.0 * 1e-6);
    }
}
