//! The hub on the STM32F405 board (pin map: `src/boards/stm32f405/mod.rs`): 17 nodes on two
//! DMA-driven SPI buses, the stride protocol on USART1, a 1 kHz tick from the cycle counter,
//! the independent watchdog, and a panic handler that keeps the reason in `.uninit` RAM and
//! resets.
//!
//! `cargo build --release --features board-stm32f405 --bin stm32f405` (from `firmware/`).

#![no_std]
#![no_main]

use core::cell::RefCell;
use core::mem::MaybeUninit;
use core::panic::PanicInfo;
use core::ptr::addr_of_mut;

use cortex_m_rt::entry;
use embassy_stm32::gpio::{Level, Output, Speed};
use embassy_stm32::spi::Spi;
use embassy_stm32::usart::{self, BufferedUart};
use embassy_stm32::wdg::IndependentWatchdog;
use embassy_stm32::{bind_interrupts, dma, peripherals};
use embedded_hal_bus::spi::RefCellDevice;
use stride_core::body::SEGMENT_COUNT;
use stride_core::time::Instant;
use stride_firmware::boards::stm32f405::{
    self as board, Clock, Delay, DmaSpi, HostPort, SharedSpi, Watchdog,
};
use stride_firmware::drivers::Blocking;
use stride_firmware::panic_record::PanicRecord;
use stride_firmware::sampler::Sampler;
use stride_firmware::sensor_app::SensorApp;
use stride_firmware::transfers::Immediate;

bind_interrupts!(struct Irqs {
    USART1 => usart::BufferedInterruptHandler<peripherals::USART1>;
    DMA2_STREAM3 => dma::InterruptHandler<peripherals::DMA2_CH3>;
    DMA2_STREAM0 => dma::InterruptHandler<peripherals::DMA2_CH0>;
    DMA1_STREAM4 => dma::InterruptHandler<peripherals::DMA1_CH4>;
    DMA1_STREAM3 => dma::InterruptHandler<peripherals::DMA1_CH3>;
});

/// The last panic's reason: in `.uninit`, which cortex-m-rt's start-up code neither zeroes
/// nor initialises, so it survives the reset the panic handler does.
#[link_section = ".uninit.PANIC_RECORD"]
static mut PANIC_RECORD: MaybeUninit<PanicRecord> = MaybeUninit::uninit();

/// One part on its bus, behind its chip select.
/// A part behind its chip select on a shared bus; its transfers complete when issued (the
/// bus waits for each DMA transfer), so the sampler's nodes run one after the other.
type Device = Blocking<RefCellDevice<'static, DmaSpi<'static>, Output<'static>, Delay>>;

/// Ticks later than this are skipped rather than caught up, µs.
const MAX_LAG_US: u64 = 10_000;

#[entry]
fn main() -> ! {
    let p = embassy_stm32::init(board::config());
    let Some(core) = cortex_m::Peripherals::take() else {
        panic!("core peripherals taken twice");
    };
    let mut clock = Clock::new(core.DCB, core.DWT);

    // SAFETY: read once at start-up, before any panic can write it; every bit pattern of the
    // record's integer fields is a value, and `is_valid` checks the magic before trusting it.
    let last_panic = unsafe { (*addr_of_mut!(PANIC_RECORD)).assume_init_ref().count };
    let _ = last_panic; // kept for a debugger; the protocol has no field for it yet

    let mut wdg = IndependentWatchdog::new(p.IWDG, board::WATCHDOG_US);
    wdg.unleash();
    let mut watchdog = Watchdog(wdg);

    static mut TX: [u8; 2048] = [0; 2048];
    static mut RX: [u8; 256] = [0; 256];
    let mut ucfg = usart::Config::default();
    ucfg.baudrate = board::HOST_BAUD;
    // SAFETY: `main` runs once; these buffers are handed to the UART driver and never
    // touched again.
    let (tx, rx) = unsafe { (&mut *addr_of_mut!(TX), &mut *addr_of_mut!(RX)) };
    let Ok(uart) = BufferedUart::new(p.USART1, p.PA10, p.PA9, tx, rx, Irqs, ucfg) else {
        panic!("USART1 configuration rejected");
    };
    let mut host = HostPort::new(uart);

    // The buses and the application live in statics (moved there once), so the linker's
    // figures for RAM include them and the stack stays small.
    let Some(spi1) = cortex_m::singleton!(: SharedSpi<'static> = RefCell::new(DmaSpi(Spi::new(
        p.SPI1,
        p.PA5,
        p.PA7,
        p.PA6,
        p.DMA2_CH3,
        p.DMA2_CH0,
        Irqs,
        board::spi_config(),
    )))) else {
        panic!("SPI1 set up twice");
    };
    let Some(spi2) = cortex_m::singleton!(: SharedSpi<'static> = RefCell::new(DmaSpi(Spi::new(
        p.SPI2,
        p.PB13,
        p.PB15,
        p.PB14,
        p.DMA1_CH4,
        p.DMA1_CH3,
        Irqs,
        board::spi_config(),
    )))) else {
        panic!("SPI2 set up twice");
    };
    let spi1: &'static SharedSpi<'static> = spi1;
    let spi2: &'static SharedSpi<'static> = spi2;
    let cs = |pin: embassy_stm32::Peri<'static, embassy_stm32::gpio::AnyPin>| {
        Output::new(pin, Level::High, Speed::VeryHigh)
    };
    let selects: [(Output, Output); SEGMENT_COUNT] = [
        (cs(p.PA0.into()), cs(p.PA1.into())),
        (cs(p.PA2.into()), cs(p.PA3.into())),
        (cs(p.PA4.into()), cs(p.PA8.into())),
        (cs(p.PA15.into()), cs(p.PB0.into())),
        (cs(p.PB1.into()), cs(p.PB2.into())),
        (cs(p.PB3.into()), cs(p.PB4.into())),
        (cs(p.PB5.into()), cs(p.PB6.into())),
        (cs(p.PB7.into()), cs(p.PB8.into())),
        (cs(p.PB9.into()), cs(p.PB10.into())),
        (cs(p.PB12.into()), cs(p.PC0.into())),
        (cs(p.PC1.into()), cs(p.PC2.into())),
        (cs(p.PC3.into()), cs(p.PC4.into())),
        (cs(p.PC5.into()), cs(p.PC6.into())),
        (cs(p.PC7.into()), cs(p.PC8.into())),
        (cs(p.PC9.into()), cs(p.PC10.into())),
        (cs(p.PC11.into()), cs(p.PC12.into())),
        (cs(p.PC13.into()), cs(p.PD2.into())),
    ];
    let mut i = 0;
    let devices = selects.map(|(imu_cs, mag_cs)| {
        let bus = if i < 9 { spi1 } else { spi2 };
        i += 1;
        let dev = |pin| match RefCellDevice::new(bus, pin, Delay) {
            Ok(d) => Blocking(d),
            Err(_) => panic!("chip select"),
        };
        (dev(imu_cs), dev(mag_cs))
    });

    let Some(app) = cortex_m::singleton!(: SensorApp<Device> =
        SensorApp::new(board::IDENTITY, Sampler::new(devices)))
    else {
        panic!("application set up twice");
    };
    let Ok(()) = app.boot(&mut host, &mut Delay, || clock.now_us(), &mut Immediate);
    let mut next = clock.now_us().div_ceil(1000) * 1000;
    loop {
        let Ok(_) = app.poll_commands(&mut host);
        let now = clock.now_us();
        if now < next {
            continue;
        }
        if now - next > MAX_LAG_US {
            // Fell far behind (a long command burst): resume on the current millisecond.
            next = now / 1000 * 1000;
        }
        let Ok(()) = app.tick(
            Instant::from_micros(next),
            &mut host,
            &mut watchdog,
            &mut Immediate,
        );
        next += 1000;
    }
}

/// Keeps the reason in `.uninit` RAM and resets; the watchdog would reset a hang anyway.
#[panic_handler]
fn panic(info: &PanicInfo) -> ! {
    // SAFETY: single core, interrupts are left as they are but nothing else writes the
    // record; a panic inside this handler would abort, not re-enter.
    unsafe {
        (*addr_of_mut!(PANIC_RECORD))
            .assume_init_mut()
            .record(format_args!("{info}"));
    }
    cortex_m::peripheral::SCB::sys_reset()
}
