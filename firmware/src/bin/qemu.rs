//! The hub on QEMU's `mps2-an386`: UART0 carries the stride protocol, the Ethernet controller
//! the tunnel to the simulated sensor bus (stride-sim runs the 17 nodes and owns time). Runs
//! until the simulator sends `End`, then exits QEMU through semihosting.
//!
//! ```text
//! qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
//!     -semihosting-config enable=on,target=native \
//!     -serial tcp:127.0.0.1:P0,nodelay=on -nic socket,model=lan9118,connect=127.0.0.1:P1 \
//!     -kernel qemu
//! ```
//!
//! QEMU connects to both ports as a client at start-up (the socket netdev carries each frame as
//! a 4-byte length and the frame), so the host and the simulator listen first. `-monitor none` keeps QEMU's monitor off stdio (with `-nographic` and explicit
//! `-serial`s it would otherwise print a prompt there and read stdin). The exit status is 0 after
//! `End`, 1 after a panic or fault.
//!
//! Diagnostics (the end-of-run summary, panics, faults) go to the QEMU console through
//! semihosting, never to UART0, which carries only protocol frames. Semihosting must be enabled:
//! without a debugger or QEMU to answer it, a semihosting call is a fault.

#![no_std]
#![no_main]

use core::cell::RefCell;
use core::panic::PanicInfo;

use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, heprintln, hprintln};
use embedded_io::Write;
use stride_core::protocol::bus::{BusRequest, BusResponse};
use stride_core::time::Instant;
use stride_firmware::boards::qemu::{
    self, wake, EthLink, Lan9118, Tunnel, TunnelDelay, TunnelDevice, TunnelProgress, Uart,
};
use stride_firmware::sampler::Sampler;
use stride_firmware::sensor_app::SensorApp;
use stride_firmware::watchdog::CountingWatchdog;

#[entry]
fn main() -> ! {
    wake::mask_interrupts();
    let Some(mut host) = Uart::take_uart0() else {
        panic!("UART0 already taken");
    };
    let eth = match Lan9118::take(stride_core::protocol::bus::HUB_MAC) {
        Some(Ok(eth)) => eth,
        Some(Err(e)) => panic!("Ethernet controller: {:?}", e),
        None => panic!("Ethernet controller already taken"),
    };
    let link = EthLink::new(eth);
    let tunnel = RefCell::new(Tunnel::new(link));
    let devices = core::array::from_fn(|i| {
        (
            TunnelDevice::new(&tunnel, i, false),
            TunnelDevice::new(&tunnel, i, true),
        )
    });
    let mut app = SensorApp::new(qemu::IDENTITY, Sampler::new(devices));
    // QEMU's mps2 watchdog is not modelled as a reset source; the feeds are counted instead.
    let mut watchdog = CountingWatchdog::default();

    // The nodes' transactions wait in the tunnel until all nodes wait; then one round trip.
    let mut board = TunnelProgress(&tunnel);
    // The UART cannot fail, so neither can these.
    let Ok(()) = app.boot(
        &mut host,
        &mut TunnelDelay(&tunnel),
        || tunnel.borrow_mut().now_us(),
        &mut board,
    );
    let mut unexpected = 0u32;
    let mut sleeps = 0u32;
    loop {
        let Ok(_) = app.poll_commands(&mut host);
        tunnel.borrow_mut().send(&BusRequest::Ready);
        // Commands keep being served while the simulator decides the next tick; in between
        // the hub sleeps until a byte or a frame arrives.
        let mut polls = 0u32;
        let next = loop {
            let Ok(_) = app.poll_commands(&mut host);
            if let Some(r) = tunnel.borrow_mut().try_receive() {
                break r;
            }
            polls += 1;
            if polls < wake::SPIN_POLLS {
                continue;
            }
            host.clear_rx_event();
            tunnel.borrow_mut().port_mut().clear_rx_event();
            let Ok(_) = app.poll_commands(&mut host);
            if let Some(r) = tunnel.borrow_mut().try_receive() {
                break r;
            }
            sleeps += 1;
            wake::sleep(wake::bit(wake::UART0_RX) | wake::bit(wake::ETHERNET));
        };
        match next {
            BusResponse::Tick(t) => {
                let Ok(()) = app.tick(
                    Instant::from_micros(t),
                    &mut host,
                    &mut watchdog,
                    &mut board,
                );
            }
            BusResponse::End => break,
            _ => unexpected += 1,
        }
    }
    let Ok(()) = app.end(&mut host);
    let Ok(()) = host.flush();
    // `flush` returns once QEMU has handed the last byte to its character backend; give the
    // backend a moment before QEMU exits and closes the socket.
    for _ in 0..100_000 {
        cortex_m::asm::nop();
    }

    let hub = app.hub();
    let counters = hub.pipeline().counters();
    let command_stats = app.command_stats();
    let t = tunnel.borrow();
    hprintln!(
        "stride-firmware: bus ended: {} sample sets, {} frames, {} transactions in {} round trips, \
         {} link errors, {} dropped Ethernet frames, {} sleeps for answers and {} between ticks, {} unexpected replies, {} commands \
         ({} rejected frames), {} encode failures, {} ticks",
        counters.sample_sets,
        counters.frames,
        t.transactions,
        t.rounds,
        t.link_errors,
        t.port().dropped,
        t.port().sleeps,
        sleeps,
        unexpected,
        command_stats.ok,
        command_stats.corrupt + command_stats.schema_mismatch + command_stats.malformed,
        hub.encode_failures(),
        watchdog.feeds,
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
