/work/main/xtask/core-check/target/thumbv7em-none-eabihf/release/deps/stride_core_check-753fc340fb19b2d6.d: src/main.rs

/work/main/xtask/core-check/target/thumbv7em-none-eabihf/release/deps/stride_core_check-753fc340fb19b2d6: src/main.rs

src/main.rs:
