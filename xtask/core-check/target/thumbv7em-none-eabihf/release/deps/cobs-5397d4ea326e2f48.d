/work/main/xtask/core-check/target/thumbv7em-none-eabihf/release/deps/cobs-5397d4ea326e2f48.d: /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cobs-0.5.1/src/lib.rs /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cobs-0.5.1/src/dec.rs /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cobs-0.5.1/src/enc.rs

/work/main/xtask/core-check/target/thumbv7em-none-eabihf/release/deps/libcobs-5397d4ea326e2f48.rlib: /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cobs-0.5.1/src/lib.rs /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cobs-0.5.1/src/dec.rs /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cobs-0.5.1/src/enc.rs

/work/main/xtask/core-check/target/thumbv7em-none-eabihf/release/deps/libcobs-5397d4ea326e2f48.rmeta: /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cobs-0.5.1/src/lib.rs /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cobs-0.5.1/src/dec.rs /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cobs-0.5.1/src/enc.rs

/root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cobs-0.5.1/src/lib.rs:
/root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cobs-0.5.1/src/dec.rs:
/root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/cobs-0.5.1/src/enc.rs:
