/work/main/xtask/core-check/target/thumbv7em-none-eabihf/release/deps/byteorder-8d78c4ead996dd26.d: /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/byteorder-1.5.1/src/lib.rs

/work/main/xtask/core-check/target/thumbv7em-none-eabihf/release/deps/libbyteorder-8d78c4ead996dd26.rlib: /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/byteorder-1.5.1/src/lib.rs

/work/main/xtask/core-check/target/thumbv7em-none-eabihf/release/deps/libbyteorder-8d78c4ead996dd26.rmeta: /root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/byteorder-1.5.1/src/lib.rs

/root/.cargo/registry/src/index.crates.io-1949cf8c6b5b557f/byteorder-1.5.1/src/lib.rs:
