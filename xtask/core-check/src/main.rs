//! Links the whole of stride-core into a bare-metal image without an allocator.
#![no_std]
#![no_main]

use core::hint::black_box;
use stride_core::hub::{Hub, HubIdentity};
use stride_core::imu::SampleSet;
use stride_core::pipeline::PipelineConfig;

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    loop {}
}

#[no_mangle]
pub extern "C" fn _start() -> ! {
    let mut hub = Hub::new(HubIdentity { firmware_version: "check", board: "none" }, PipelineConfig::default());
    let set: SampleSet = black_box(SampleSet { t_us: 0, present: 0, raw: Default::default() });
    let mut sink = |b: &[u8]| {
        black_box(b);
    };
    hub.boot(&mut sink);
    hub.on_samples(&set, &mut sink);
    loop {
        black_box(&hub);
    }
}
