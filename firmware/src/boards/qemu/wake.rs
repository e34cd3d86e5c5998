//! Sleeping until input arrives instead of spinning on status registers: the receive flags of
//! UART0 and the Ethernet controller pend their NVIC lines; PRIMASK masks every interrupt, so
//! none is ever taken, and the lines are enabled only around `WFI`, which wakes on them
//! (ARMv7-M ARM, B1.5.19: with PRIMASK set, a pending enabled interrupt that would otherwise
//! preempt wakes the processor). The waiting loop is: clear the device's flag and the pending
//! bit, look for input, sleep — an arrival after the look pends the line again, so nothing is
//! slept through.
//!
//! Why enabled only around `WFI`: QEMU leaves an enabled pending line as an interrupt request
//! on the CPU, which, masked, makes it check for interrupts at every translated block — the
//! code between two waits would run several times slower.

#![allow(unsafe_code)]

use core::ptr::write_volatile;

/// NVIC interrupt set-enable register 0 (lines 0–31).
const NVIC_ISER0: usize = 0xE000_E100;
/// NVIC interrupt clear-enable register 0.
const NVIC_ICER0: usize = 0xE000_E180;
/// NVIC interrupt clear-pending register 0.
const NVIC_ICPR0: usize = 0xE000_E280;

/// Polls of an input before a wait sleeps: an answer is often already on its way, and under
/// QEMU a sleep and its wake-up cost more than a short poll (measured: polling longer, up to
/// always, was no faster and kept a host core busy while the hub waits for its next tick).
pub const SPIN_POLLS: u32 = 30;

/// UART0's receive interrupt on `mps2-an386` (QEMU `hw/arm/mps2.c`: UART n RX is line 2n).
pub const UART0_RX: u32 = 0;
/// The Ethernet controller's interrupt on `mps2-an386`.
pub const ETHERNET: u32 = 13;
/// [`sleep`]'s bit for a line.
pub const fn bit(line: u32) -> u32 {
    1 << line
}

/// Masks interrupts (PRIMASK), so the lines [`sleep`] enables are never taken.
pub fn mask_interrupts() {
    #[cfg(target_arch = "arm")]
    cortex_m::interrupt::disable();
}

/// Clears `line`'s pending bit (after the device's own flag, which would set it again).
pub fn clear(line: u32) {
    // SAFETY: ICPR0 is the NVIC's always-mapped clear-pending register; writing a one bit
    // clears that line's pending state only.
    unsafe { write_volatile(NVIC_ICPR0 as *mut u32, 1 << line) }
}

/// Sleeps until one of `lines` (a bit per line) is pending (returns at once if one already
/// is). Interrupts must be masked ([`mask_interrupts`]).
pub fn sleep(lines: u32) {
    // SAFETY: ISER0/ICER0 are the NVIC's always-mapped set- and clear-enable registers; one
    // bits enable or disable those lines and leave the others alone. With PRIMASK set an
    // enabled line is never taken, so no handler runs and no memory the program uses is
    // touched.
    unsafe { write_volatile(NVIC_ISER0 as *mut u32, lines) }
    #[cfg(target_arch = "arm")]
    cortex_m::asm::wfi();
    #[cfg(not(target_arch = "arm"))]
    core::hint::spin_loop();
    // SAFETY: as above.
    unsafe { write_volatile(NVIC_ICER0 as *mut u32, lines) }
}
