//! libFuzzer on stride's C3D reader (`stride_fuzz_targets::c3d`).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(
    init: {
        // c3dio panics on some damaged files; stride's reader catches that panic and reports
        // it as the file's error. libFuzzer's hook would abort on it first: keep it quiet
        // instead (a panic stride does not catch still ends the run as a crash).
        std::panic::set_hook(Box::new(|_| {}));
    },
    |data: &[u8]| stride_fuzz_targets::c3d(data)
);
