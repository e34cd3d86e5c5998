//! Simulated walking through the stride-core hub in process, decoded by the host.

use stride_core::body::Segment;
use stride_core::math::{Quat, Vec3};
use stride_core::protocol::{FrameFlags, SensorStatus};
use stride_host::demo::orientation_error;
use stride_host::stream::decode_all;
use stride_sim::Scenario;

fn quat(q: &nalgebra::UnitQuaternion<f64>) -> Quat {
    let q = q.quaternion();
    Quat::new(q.w as f32, q.i as f32, q.j as f32, q.k as f32)
}

#[test]
fn ten_seconds_of_walking_arrive_complete_and_close_to_the_truth() {
    let s = Scenario::walk(10.0, 7);
    let bytes = s.run_in_process();
    let (d, stats, pending) = decode_all(&bytes);
    assert_eq!(pending, 0);
    assert_eq!(
        (
            stats.lost,
            stats.corrupt,
            stats.schema_mismatch,
            stats.malformed
        ),
        (0, 0, 0, 0)
    );
    // 240 Hz for 10 s, the first at t = 0.
    assert_eq!(d.frames.len(), 2400);
    assert!(d.frame_bytes.iter().all(|&b| b <= 384));
    let dev = d.device.as_ref().expect("device info");
    assert_eq!(dev.frame_rate_hz, 240);
    assert!(
        (dev.body.height_m - 1.75).abs() < 1e-6,
        "body dimensions applied"
    );
    // Frame times step by 1/240 s rounded to the 1 kHz sample clock.
    for w in d.frames.windows(2) {
        let dt = w[1].t.micros - w[0].t.micros;
        assert!(dt == 4000 || dt == 5000, "frame step {dt} µs");
    }
    // Calibration lands after its window (1.0–1.5 s) and stays.
    let first_cal = d
        .frames
        .iter()
        .position(|f| f.flags.has(FrameFlags::CALIBRATED))
        .expect("calibrated");
    let t_cal = d.frames[first_cal].t.micros;
    assert!(
        (1_500_000..1_510_000).contains(&t_cal),
        "calibrated at {t_cal} µs"
    );
    assert!(d.frames[first_cal..]
        .iter()
        .all(|f| f.flags.has(FrameFlags::CALIBRATED)));
    assert!(d.frames.iter().all(|f| f
        .sensors
        .iter()
        .all(|st| st.has(SensorStatus::FRESH) && !st.has(SensorStatus::FAILED))));

    let err = orientation_error(&s, &d);
    // First-version filter: swinging shanks and hands pull its tilt by several degrees.
    assert!(
        err.mean_deg < 2.5,
        "mean orientation error {:.2}°",
        err.mean_deg
    );
    assert!(
        err.per_segment_deg.iter().all(|&e| e < 8.0),
        "{:?}",
        err.per_segment_deg
    );

    // Angular velocity (segment frame) and acceleration (world frame) against the truth. A
    // frame carries the mean over the samples since the previous frame: compare with the truth's
    // mean over the same ticks.
    let imus = s.imus();
    let (mut w_sq, mut a_sq, mut n) = (0.0f64, 0.0f64, 0usize);
    for k in (first_cal + 1..d.frames.len()).step_by(7) {
        let (prev, f) = (&d.frames[k - 1], &d.frames[k]);
        let ticks: Vec<_> = (prev.t.micros / 1000 + 1..=f.t.micros / 1000)
            .map(|ms| imus.truth(ms as f64 * 1e-3))
            .collect();
        for seg in Segment::ALL {
            let i = seg.index();
            let mount = quat(&imus.mounts[i].rotation);
            let (mut w_true, mut a_true) = (Vec3::ZERO, Vec3::ZERO);
            for t in &ticks {
                let (r, a) = (t.sensor_rate[i], t.sensor_acc_world[i]);
                w_true += mount.rotate(Vec3::new(r.x as f32, r.y as f32, r.z as f32));
                a_true += Vec3::new(a.x as f32, a.y as f32, a.z as f32);
            }
            let m = 1.0 / ticks.len() as f32;
            w_sq += (f.segments[i].angular_velocity.v - w_true.scale(m)).norm_squared() as f64;
            a_sq += (f.segments[i].acceleration.v - a_true.scale(m)).norm_squared() as f64;
            n += 1;
        }
    }
    let (w_rms, a_rms) = ((w_sq / n as f64).sqrt(), (a_sq / n as f64).sqrt());
    // Gyro noise and bias are a few hundredths of a rad/s; 1° of orientation error tilts
    // gravity by 0.17 m/s², and the first-version filter is off by 2–8° on swinging segments.
    assert!(w_rms < 0.03, "angular velocity RMS error {w_rms} rad/s");
    assert!(a_rms < 0.8, "acceleration RMS error {a_rms} m/s²");
}

#[test]
fn the_same_seed_gives_the_same_bytes_and_another_seed_does_not() {
    let a = Scenario::walk(3.0, 11).run_in_process();
    let b = Scenario::walk(3.0, 11).run_in_process();
    let c = Scenario::walk(3.0, 12).run_in_process();
    assert_eq!(a, b);
    assert_ne!(a, c);
}

#[test]
fn losses_in_a_real_stream_are_counted_exactly() {
    let bytes = Scenario::walk(3.0, 3).run_in_process();
    // Split into frames at the delimiters.
    let mut frames: Vec<&[u8]> = Vec::new();
    let mut start = 0;
    for (i, &b) in bytes.iter().enumerate() {
        if b == 0 {
            frames.push(&bytes[start..=i]);
            start = i + 1;
        }
    }
    let total = frames.len();
    let mut damaged = Vec::new();
    let (mut dropped, mut corrupted) = (0u64, 0u64);
    for (k, f) in frames.iter().enumerate() {
        match k % 97 {
            13 => dropped += 1, // cut out
            41 => {
                let mut g = f.to_vec();
                let mid = g.len() / 2;
                g[mid] ^= 0x04;
                damaged.extend(g);
                corrupted += 1;
            }
            77 => {
                damaged.extend_from_slice(b"\x55garbage\xff\x00"); // noise, then a delimiter
                damaged.extend_from_slice(f);
            }
            _ => damaged.extend_from_slice(f),
        }
    }
    let garbage_chunks = (0..total).filter(|k| k % 97 == 77).count() as u64;
    let (d, stats, _) = decode_all(&damaged);
    // Each missing message is counted once: never arrived (lost) or arrived damaged (corrupt).
    assert_eq!(stats.lost, dropped);
    assert_eq!(stats.corrupt, corrupted + garbage_chunks);
    assert_eq!(stats.ok as usize, total - (dropped + corrupted) as usize);
    assert_eq!(d.errors.len() as u64, corrupted + garbage_chunks);
}
