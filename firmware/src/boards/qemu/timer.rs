//! The MPS2's CMSDK timer 0 (at 0x4000_0000) as an instruction counter, for the benchmarks.
//!
//! Under QEMU with `-icount shift=0` every instruction takes 1 ns of virtual time and the timer
//! counts the 25 MHz peripheral clock, so one timer tick is 40 retired instructions. (DWT
//! CYCCNT reads 0 under QEMU.) `cargo xtask bench` checks the scale against a loop of known
//! length before it trusts a figure.

// Register access.
#![allow(unsafe_code)]

use core::sync::atomic::{compiler_fence, Ordering};

const BASE: usize = 0x4000_0000;
const CTRL: *mut u32 = BASE as *mut u32;
const VALUE: *mut u32 = (BASE + 0x4) as *mut u32;
const RELOAD: *mut u32 = (BASE + 0x8) as *mut u32;

/// Retired instructions per timer tick at `-icount shift=0`.
pub const INSTRUCTIONS_PER_TICK: u32 = 1_000_000_000 / super::PCLK_HZ;

/// Starts the timer counting down from `u32::MAX`, without interrupts.
pub fn start() {
    // SAFETY: the timer's registers on this board; nothing else in the firmware uses them.
    unsafe {
        CTRL.write_volatile(0);
        RELOAD.write_volatile(u32::MAX);
        VALUE.write_volatile(u32::MAX);
        CTRL.write_volatile(1); // enable, PCLK, no interrupt
    }
}

/// Instructions retired since [`start`] (wraps after 171 s of virtual time). The fences keep
/// the compiler from moving the measured work across the read.
#[inline(always)]
pub fn instructions() -> u32 {
    compiler_fence(Ordering::SeqCst);
    // SAFETY: as above; reading VALUE has no side effect.
    let v = unsafe { VALUE.read_volatile() };
    compiler_fence(Ordering::SeqCst);
    (u32::MAX - v).wrapping_mul(INSTRUCTIONS_PER_TICK)
}

/// Instructions retired while `f` runs (resolution: one tick, 40 instructions).
pub fn count(f: impl FnOnce()) -> u32 {
    let t0 = instructions();
    f();
    instructions().wrapping_sub(t0)
}
