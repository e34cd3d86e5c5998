/work/main/xtask/core-check/target/thumbv7em-none-eabihf/release/deps/stride_core-44f8e92a57f7b22d.d: /work/main/shared/src/lib.rs /work/main/shared/src/body.rs /work/main/shared/src/fusion.rs /work/main/shared/src/hub.rs /work/main/shared/src/imu.rs /work/main/shared/src/math.rs /work/main/shared/src/pipeline.rs /work/main/shared/src/protocol/mod.rs /work/main/shared/src/protocol/link.rs /work/main/shared/src/protocol/messages.rs /work/main/shared/src/protocol/quantize.rs /work/main/shared/src/time.rs /work/main/shared/src/../README.md

/work/main/xtask/core-check/target/thumbv7em-none-eabihf/release/deps/libstride_core-44f8e92a57f7b22d.rlib: /work/main/shared/src/lib.rs /work/main/shared/src/body.rs /work/main/shared/src/fusion.rs /work/main/shared/src/hub.rs /work/main/shared/src/imu.rs /work/main/shared/src/math.rs /work/main/shared/src/pipeline.rs /work/main/shared/src/protocol/mod.rs /work/main/shared/src/protocol/link.rs /work/main/shared/src/protocol/messages.rs /work/main/shared/src/protocol/quantize.rs /work/main/shared/src/time.rs /work/main/shared/src/../README.md

/work/main/xtask/core-check/target/thumbv7em-none-eabihf/release/deps/libstride_core-44f8e92a57f7b22d.rmeta: /work/main/shared/src/lib.rs /work/main/shared/src/body.rs /work/main/shared/src/fusion.rs /work/main/shared/src/hub.rs /work/main/shared/src/imu.rs /work/main/shared/src/math.rs /work/main/shared/src/pipeline.rs /work/main/shared/src/protocol/mod.rs /work/main/shared/src/protocol/link.rs /work/main/shared/src/protocol/messages.rs /work/main/shared/src/protocol/quantize.rs /work/main/shared/src/time.rs /work/main/shared/src/../README.md

/work/main/shared/src/lib.rs:
/work/main/shared/src/body.rs:
/work/main/shared/src/fusion.rs:
/work/main/shared/src/hub.rs:
/work/main/shared/src/imu.rs:
/work/main/shared/src/math.rs:
/work/main/shared/src/pipeline.rs:
/work/main/shared/src/protocol/mod.rs:
/work/main/shared/src/protocol/link.rs:
/work/main/shared/src/protocol/messages.rs:
/work/main/shared/src/protocol/quantize.rs:
/work/main/shared/src/time.rs:
/work/main/shared/src/../README.md:
