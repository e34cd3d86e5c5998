//! libFuzzer on stride's Xsens MT Manager export reader and the IMU import
//! (`stride_fuzz_targets::xsens_mt`).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| stride_fuzz_targets::xsens_mt(data));
