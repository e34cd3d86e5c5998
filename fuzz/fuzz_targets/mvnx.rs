//! libFuzzer on stride's Xsens MVN export reader (`stride_fuzz_targets::mvnx`).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| stride_fuzz_targets::mvnx(data));
