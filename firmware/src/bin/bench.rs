//! Cost of the orientation filters on the Cortex-M4F: retired instructions per update and the
//! per-sensor state size, for stride-core's filter (9D and 6D) and the peer VQF (`vqf-rs`,
//! f32, libm, default parameters), in one binary. Run by `cargo xtask bench`:
//!
//! ```text
//! qemu-system-arm -machine mps2-an386 -cpu cortex-m4 -nographic -monitor none \
//!     -semihosting-config enable=on,target=native -icount shift=0 -kernel bench
//! ```
//!
//! With `-icount shift=0` QEMU advances its virtual clock by exactly 1 ns per retired
//! instruction. The CMSDK APB timer 0 (0x4000_0000) counts down at the 25 MHz PCLK of the
//! virtual clock, so one tick is 40 instructions. Every batch runs `UPDATES` updates over the
//! same precomputed samples (so generating them is not counted), and the instructions of an empty
//! loop over the samples are subtracted. The counter is checked first against a loop of a known
//! instruction count (`calib` line).
//!
//! Output, one line per figure, `key=value` fields (parsed by xtask):
//!
//! ```text
//! bench calib expected=<instructions> measured=<instructions>
//! bench filter=<name> updates=<n> instructions=<total> per_update=<n> state_bytes=<n> err_deg=<x>
//! bench done
//! ```
//!
//! `err_deg` is the final orientation error against the synthetic truth (total for 9D,
//! inclination for 6D), a check that the filters ran on sensible data.

#![no_std]
#![no_main]

use core::hint::black_box;
use core::panic::PanicInfo;

use cortex_m_rt::{entry, exception, ExceptionFrame};
use cortex_m_semihosting::{debug, heprintln, hprintln};
use stride_core::fusion::{FilterParams, OrientationFilter};
use stride_core::imu::ImuSample;
use stride_core::math::{Quat, Vec3, Vector};
use stride_firmware::boards::qemu::timer;

/// Updates per batch (3 s at the hub's 1 kHz sample rate).
const UPDATES: usize = 3000;
const DT: f32 = 0.001;
/// A loop of `12 * iters` instructions (10 `nop`s, `subs`, `bne` per iteration) plus about 4 for
/// the call, the argument and the return.
#[inline(never)]
fn known_loop(iters: u32) {
    // SAFETY: only clobbers the counter register, no memory access.
    unsafe {
        core::arch::asm!(
            "2:",
            ".rept 10",
            "nop",
            ".endr",
            "subs {n}, {n}, #1",
            "bne 2b",
            n = inout(reg) iters => _,
            options(nomem, nostack),
        );
    }
}

/// One synthetic sample in plain arrays (the form VQF takes).
#[derive(Clone, Copy, Default)]
struct Raw {
    gyr: [f32; 3],
    acc: [f32; 3],
    mag: [f32; 3],
}

/// Deterministic noise in [−1, 1) (a 32-bit LCG).
struct Lcg(u32);
impl Lcg {
    fn next(&mut self) -> f32 {
        self.0 = self.0.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
        (self.0 >> 8) as f32 / (1u32 << 23) as f32 - 1.0
    }
}

fn sin(x: f32) -> f32 {
    libm::sinf(x)
}

/// The synthetic trial: 1 s almost at rest, then 2 s of rotation about all axes (up to 140 °/s)
/// with motion acceleration (up to 4 m/s²), in a clean field of 49 µT at 66° dip; white noise on
/// every axis. Returns the true sensor → ENU orientation at the end.
fn generate(out: &mut [Raw; UPDATES]) -> Quat {
    use core::f32::consts::TAU;
    let g = Vec3::new(0.0, 0.0, 9.81);
    let field = Vec3::new(0.0, 20.0, -45.0);
    let mut q = Quat::from_axis_angle(Vec3::new(1.0, 2.0, 0.5).normalized().unwrap(), 0.6);
    let mut rng = Lcg(0x5eed);
    for (i, r) in out.iter_mut().enumerate() {
        let t = i as f32 * DT;
        let m = if t < 1.0 { 0.0 } else { 1.0 };
        let w = Vec3::new(
            m * 2.4 * sin(TAU * 1.1 * t),
            m * 1.5 * sin(TAU * 0.7 * t + 1.0),
            m * 1.0 * sin(TAU * 0.5 * t + 2.0),
        );
        let a = Vec3::new(
            m * 3.0 * sin(TAU * 1.0 * t),
            m * 2.0 * sin(TAU * 1.3 * t + 0.5),
            m * 4.0 * sin(TAU * 2.0 * t),
        );
        q = (q * Quat::from_rotation_vector(w.scale(DT))).normalized();
        let inv = q.conj();
        let acc = inv.rotate(a + g);
        let mag = inv.rotate(field);
        let mut noise = |s: f32| Vec3::new(rng.next() * s, rng.next() * s, rng.next() * s);
        r.gyr = (w + noise(0.005)).to_array();
        r.acc = (acc + noise(0.05)).to_array();
        r.mag = (mag + noise(0.3)).to_array();
    }
    q
}

fn stride_samples(raw: &[Raw; UPDATES], with_mag: bool) -> [ImuSample; UPDATES] {
    let mut out = [ImuSample {
        acc: Vector::ZERO,
        gyr: Vector::ZERO,
        mag: None,
        acc_saturated: false,
        gyr_saturated: false,
    }; UPDATES];
    for (s, r) in out.iter_mut().zip(raw) {
        s.acc = Vector::from_vec3(Vec3::from_array(r.acc));
        s.gyr = Vector::from_vec3(Vec3::from_array(r.gyr));
        s.mag = with_mag.then(|| Vector::from_vec3(Vec3::from_array(r.mag)));
    }
    out
}

fn deg(rad: f32) -> f32 {
    rad * 180.0 / core::f32::consts::PI
}

/// Total angle between two sensor → earth orientations, degrees.
fn total_err(est: Quat, truth: Quat) -> f32 {
    let d = libm::fabsf(est.dot(truth)).min(1.0);
    deg(2.0 * libm::acosf(d))
}

/// Angle between the estimated and the true vertical seen from the sensor, degrees.
fn inclination_err(est: Quat, truth: Quat) -> f32 {
    let up = Vec3::new(0.0, 0.0, 1.0);
    let a = est.conj().rotate(up);
    let b = truth.conj().rotate(up);
    deg(libm::acosf(a.dot(b).clamp(-1.0, 1.0)))
}

fn report(name: &str, total: u32, baseline: u32, state_bytes: usize, err: f32) {
    let net = total.saturating_sub(baseline);
    hprintln!(
        "bench filter={} updates={} instructions={} per_update={} state_bytes={} err_deg={:.2}",
        name,
        UPDATES,
        net,
        (net as usize + UPDATES / 2) / UPDATES,
        state_bytes,
        err
    );
}

#[entry]
fn main() -> ! {
    timer::start();

    // The counter against a loop of known length: 12 instructions per iteration.
    let iters = 100_000;
    let expected = 12 * iters + 4;
    let measured = timer::count(|| known_loop(black_box(iters)));
    hprintln!("bench calib expected={} measured={}", expected, measured);

    let mut raw = [Raw::default(); UPDATES];
    let truth = generate(&mut raw);
    let s9 = stride_samples(&raw, true);
    let s6 = stride_samples(&raw, false);

    // The loop without a filter: subtracted from every batch.
    let baseline = timer::count(|| {
        for s in s9.iter() {
            black_box(s);
        }
    });
    let baseline_raw = timer::count(|| {
        for r in raw.iter() {
            black_box(r);
        }
    });
    hprintln!("bench baseline stride={} vqf={}", baseline, baseline_raw);

    let mut f = OrientationFilter::new(FilterParams::default());
    let n = timer::count(|| {
        for s in s9.iter() {
            f.update(black_box(s), DT);
        }
        black_box(&mut f);
    });
    let bytes = core::mem::size_of::<OrientationFilter>();
    report(
        "stride-9d",
        n,
        baseline,
        bytes,
        total_err(f.orientation().q, truth),
    );

    let mut f = OrientationFilter::new(FilterParams::default());
    let n = timer::count(|| {
        for s in s6.iter() {
            f.update(black_box(s), DT);
        }
        black_box(&mut f);
    });
    let err = inclination_err(f.orientation_6d().q, truth);
    report("stride-6d", n, baseline, bytes, err);

    // VQF as the host's `stride eval orientation` runs it: per-sample dt, then acc, then mag.
    let vqf_bytes = core::mem::size_of::<vqf_rs::VQF>();
    let quat = |q: vqf_rs::Quaternion| Quat::new(q.0, q.1, q.2, q.3);
    let mut v = vqf_rs::VQF::new(DT, None, None, None);
    let n = timer::count(|| {
        for r in raw.iter() {
            let r = black_box(r);
            v.update_gyr_with_ts(r.gyr, DT);
            v.update_acc(r.acc);
            v.update_mag(r.mag);
        }
        black_box(&mut v);
    });
    report(
        "vqf-9d",
        n,
        baseline_raw,
        vqf_bytes,
        total_err(quat(v.quat_9d()), truth),
    );

    let mut v = vqf_rs::VQF::new(DT, None, None, None);
    let n = timer::count(|| {
        for r in raw.iter() {
            let r = black_box(r);
            v.update_gyr_with_ts(r.gyr, DT);
            v.update_acc(r.acc);
        }
        black_box(&mut v);
    });
    let err = inclination_err(quat(v.quat_6d()), truth);
    report("vqf-6d", n, baseline_raw, vqf_bytes, err);

    hprintln!("bench done");
    debug::exit(debug::EXIT_SUCCESS);
    halt()
}

#[panic_handler]
fn panic(info: &PanicInfo) -> ! {
    heprintln!("bench panicked: {}", info);
    debug::exit(debug::EXIT_FAILURE);
    halt()
}

/// cortex-m-rt requires this handler to be an `unsafe fn`; it does nothing unsafe.
#[exception]
unsafe fn HardFault(frame: &ExceptionFrame) -> ! {
    heprintln!("bench: hard fault at pc {:#010x}", frame.pc());
    debug::exit(debug::EXIT_FAILURE);
    halt()
}

fn halt() -> ! {
    loop {
        cortex_m::asm::wfi();
    }
}
