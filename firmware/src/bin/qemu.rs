//! The hub on QEMU's `mps2-an386`: UART0 carries the stride protocol, UART1 the simulator's
//! sensor link. Runs until the link sends `End`, then exits QEMU through semihosting.
//!
//! ```text
//! qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
//!     -semihosting-config enable=on,target=native \
//!     -serial tcp:127.0.0.1:P0 -serial tcp:127.0.0.1:P1 -kernel qemu
//! ```
//!
//! QEMU connects to both ports as a client at start-up, so the host and the simulator listen
//! first. `-monitor none` keeps QEMU's monitor off stdio (with `-nographic` and explicit
//! `-serial`s it would otherwise print a prompt there and read stdin). The exit status is 0 after
//! `End`, 1 after a panic or fault.
//!
//! Diagnostics (the end-of-run summary, panics, faults) go to the QEMU console through
//! semihosting, never to UART0, which carries only protocol frames. Semihosting must be enabled:
//! without a debugger or QEMU to answer it, a semihosting call is a fault.

#![no_std]
#![no_main]

use core::panic::PanicInfo;

use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, heprintln, hprintln};
use embedded_io::Write;
use stride_firmware::app::App;
use stride_firmware::boards::qemu::{self, Uarts};

#[entry]
fn main() -> ! {
    let Some(Uarts {
        uart0: mut host,
        uart1: mut link,
    }) = Uarts::take()
    else {
        panic!("UARTs already taken");
    };
    let mut app = App::new(qemu::IDENTITY);

    // The UARTs cannot fail, so neither can these.
    let Ok(()) = app.boot(&mut host);
    let Ok(()) = app.run_until_end(&mut host, &mut link);
    let Ok(()) = host.flush();
    // `flush` returns once QEMU has handed the last byte to its character backend; give the
    // backend a moment before QEMU exits and closes the socket.
    for _ in 0..100_000 {
        cortex_m::asm::nop();
    }

    let hub = app.hub();
    let counters = hub.pipeline().counters();
    let link_stats = app.link_stats();
    let command_stats = app.command_stats();
    hprintln!(
        "stride-firmware: link ended: {} sample sets, {} frames, {} link frames rejected, \
         {} link frames lost, {} commands ({} rejected frames), {} encode failures",
        counters.sample_sets,
        counters.frames,
        app.link_errors(),
        link_stats.lost,
        command_stats.ok,
        command_stats.corrupt + command_stats.schema_mismatch + command_stats.malformed,
        hub.encode_failures(),
    );
    debug::exit(debug::EXIT_SUCCESS);
    halt()
}

/// Records why and stops QEMU with a failure status. On a real board this would save the
/// reason to a no-init RAM area and reset (`SCB::sys_reset`) so the hub comes back.
#[panic_handler]
fn panic(info: &PanicInfo) -> ! {
    heprintln!("stride-firmware panicked: {}", info);
    debug::exit(debug::EXIT_FAILURE);
    halt()
}

/// A fault (bad memory access, undefined instruction, FPU use with the FPU off) is reported like
/// a panic instead of cortex-m-rt's default of spinning forever, so a broken build fails fast.
/// cortex-m-rt requires this handler to be an `unsafe fn`; it does nothing unsafe.
#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    heprintln!("stride-firmware: hard fault at pc {:#010x}", frame.pc());
    debug::exit(debug::EXIT_FAILURE);
    halt()
}

/// Waits forever; reached only if the debugger lets execution continue after an exit request.
fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}
