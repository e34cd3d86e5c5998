//! The firmware under QEMU gives the same bytes as the in-process run of the same samples.
//! Run by `cargo xtask test`, which builds the firmware and sets `STRIDE_FIRMWARE_ELF`.

use std::path::PathBuf;
use std::time::Duration;
use stride_host::stream::decode_all;
use stride_sim::Scenario;

fn firmware() -> PathBuf {
    match std::env::var_os("STRIDE_FIRMWARE_ELF") {
        Some(p) => PathBuf::from(p),
        None => panic!("STRIDE_FIRMWARE_ELF is not set: run this test through `cargo xtask test`"),
    }
}

#[test]
#[ignore = "needs the firmware and qemu-system-arm: run by `cargo xtask test`"]
fn firmware_frames_are_byte_identical_to_the_in_process_run() {
    // 1 s standing (calibrated over 0.5–0.75 s), then 2 s of walking: 720 frames.
    let s = Scenario::walk_after(1.0, 3.0, 5);
    let expected = s.run_in_process();
    let run = match stride_sim::qemu::run(&firmware(), &s, Duration::from_secs(900)) {
        Ok(r) => r,
        Err(e) => panic!("firmware run failed: {e}"),
    };
    eprintln!(
        "QEMU run: {} bytes in {:.1} s; console: {}",
        run.stream.len(),
        run.wall.as_secs_f64(),
        run.console.trim()
    );
    let (d, stats, pending) = decode_all(&run.stream);
    assert_eq!((stats.lost, stats.corrupt, pending), (0, 0, 0));
    assert!(d.frames.len() >= 720, "{} frames", d.frames.len());
    let walking = d.frames.iter().filter(|f| f.t.micros >= 1_000_000).count();
    assert!(walking >= 480, "{walking} frames of walking");
    assert_eq!(run.stream.len(), expected.len(), "stream lengths differ");
    if let Some(i) = run
        .stream
        .iter()
        .zip(expected.iter())
        .position(|(a, b)| a != b)
    {
        panic!("first difference at byte {i} of {}", expected.len());
    }
}
