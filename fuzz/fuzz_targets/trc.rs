//! libFuzzer on `stride_fuzz_targets::trc`.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| stride_fuzz_targets::trc(data));
