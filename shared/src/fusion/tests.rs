//! Short synthetic cases that pin the filter's behaviour.

use super::*;

const G: f32 = STANDARD_GRAVITY;
/// Earth field in ENU, µT (dip ≈ 66°).
const FIELD: Vec3 = Vec3::new(0.0, 20.0, -44.0);
const DT: f32 = 0.001;

fn sample(q_es: Quat, gyr: Vec3, mag: Option<Vec3>) -> ImuSample {
    let c = q_es.conj();
    ImuSample {
        acc: Vector::from_vec3(c.rotate(Vec3::new(0.0, 0.0, G))),
        gyr: Vector::from_vec3(gyr),
        mag: mag.map(|m| Vector::from_vec3(c.rotate(m))),
        acc_saturated: false,
        gyr_saturated: false,
    }
}

fn err_deg(f: &OrientationFilter, truth: Quat) -> f32 {
    (f.orientation().q * truth.conj()).angle().to_degrees()
}

/// Inclination part of the earth-frame error, degrees (BROAD's definition).
fn inclination_deg(est: Quat, truth: Quat) -> f32 {
    let e = est * truth.conj();
    let c = libm::sqrtf(e.w * e.w + e.z * e.z).min(1.0);
    (2.0 * libm::acosf(c)).to_degrees()
}

/// Signed heading of the earth-frame error, degrees.
fn heading_deg(est: Quat, truth: Quat) -> f32 {
    let e = (est * truth.conj()).normalized();
    (2.0 * libm::atan2f(e.z, e.w)).to_degrees()
}

#[test]
fn initialises_to_the_true_static_orientation() {
    let truth = Quat::from_rotation_vector(Vec3::new(0.4, -0.3, 1.2));
    let mut f = OrientationFilter::new(FilterParams::default());
    f.update(&sample(truth, Vec3::ZERO, Some(FIELD)), DT);
    assert!(f.is_initialised());
    assert!(err_deg(&f, truth) < 0.01, "{}°", err_deg(&f, truth));
}

#[test]
fn static_sensor_converges_from_a_wrong_start() {
    let truth = Quat::from_rotation_vector(Vec3::new(-0.2, 0.5, 2.0));
    let mut f = OrientationFilter::new(FilterParams::default());
    // The first reading says identity (e.g. taken while the sensor was being put down).
    f.update(&sample(Quat::IDENTITY, Vec3::ZERO, Some(FIELD)), DT);
    assert!(err_deg(&f, truth) > 100.0);
    for _ in 0..30_000 {
        f.update(&sample(truth, Vec3::ZERO, Some(FIELD)), DT);
    }
    let e = err_deg(&f, truth);
    assert!(e < 0.5, "error after 30 s {e}°");
}

#[test]
fn a_constant_gyro_bias_is_estimated_at_rest() {
    let truth = Quat::from_rotation_vector(Vec3::new(0.3, 0.1, -0.7));
    let bias = Vec3::new(0.01, -0.02, 0.015); // ≈ 0.6, 1.1, 0.9 °/s
    let mut f = OrientationFilter::new(FilterParams::default());
    for _ in 0..60_000 {
        f.update(&sample(truth, bias, Some(FIELD)), DT);
    }
    assert!(f.at_rest());
    let b = f.gyro_bias().v;
    assert!((b - bias).norm() < 2e-4, "bias {b:?}");
    let e = err_deg(&f, truth);
    assert!(e < 0.3, "error {e}°");
    // The corrected rate is the true one (zero).
    let r = f.corrected_rate(&sample(truth, bias, None)).v;
    assert!(r.norm() < 2e-4, "{r:?}");
}

/// A sensor rotating about a tilted, slowly precessing axis; exact gyro and gravity.
fn rotating(t: f32) -> Quat {
    let yaw = Quat::from_axis_angle(Vec3::new(0.0, 0.0, 1.0), 0.6 * t);
    let tilt = Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), 0.5 * libm::sinf(0.9 * t));
    let roll = Quat::from_axis_angle(Vec3::new(0.0, 1.0, 0.0), 0.4 * libm::sinf(1.3 * t + 0.5));
    (yaw * tilt * roll).normalized()
}

fn gyro_between(a: Quat, b: Quat, dt: f32) -> Vec3 {
    (a.conj() * b).to_rotation_vector().scale(1.0 / dt)
}

#[test]
fn a_gyro_bias_is_learned_in_motion_and_inclination_stays_accurate() {
    let bias = Vec3::new(0.02, -0.015, 0.0);
    let mut f = OrientationFilter::new(FilterParams::default());
    let dt = 0.004;
    let mut worst_late = 0.0f32;
    for k in 0..150_000 {
        let (t0, t1) = (k as f32 * dt, (k + 1) as f32 * dt);
        let (q0, q1) = (rotating(t0), rotating(t1));
        let s = sample(q1, gyro_between(q0, q1, dt) + bias, None);
        f.update(&s, dt);
        if k > 100_000 {
            worst_late = worst_late.max(inclination_deg(f.orientation_6d().q, q1));
        }
    }
    let b = f.gyro_bias().v;
    // The sensor's axes all take turns being horizontal, so the whole bias is observable.
    assert!((b - bias).norm() < 0.3 * bias.norm(), "bias {b:?}");
    assert!(worst_late < 0.5, "inclination error up to {worst_late}°");
}

#[test]
fn six_d_mode_keeps_inclination_under_rotation() {
    let mut f = OrientationFilter::new(FilterParams::default());
    let dt = 1.0 / 285.714;
    let mut sq = 0.0f32;
    let mut n = 0;
    for k in 0..30_000 {
        let (t0, t1) = (k as f32 * dt, (k + 1) as f32 * dt);
        let (q0, q1) = (rotating(t0), rotating(t1));
        f.update(&sample(q1, gyro_between(q0, q1, dt), None), dt);
        if k > 1000 {
            let e = inclination_deg(f.orientation().q, q1);
            sq += e * e;
            n += 1;
        }
    }
    assert!(f.is_initialised() && !f.mag_disturbed());
    let rms = libm::sqrtf(sq / n as f32);
    assert!(rms < 0.1, "inclination RMS {rms}°");
}

#[test]
fn a_magnetic_disturbance_does_not_pull_heading_and_the_clean_field_takes_over_again() {
    let truth = Quat::from_rotation_vector(Vec3::new(0.1, -0.2, 0.8));
    let mut f = OrientationFilter::new(FilterParams::default());
    for _ in 0..20_000 {
        f.update(&sample(truth, Vec3::ZERO, Some(FIELD)), DT);
    }
    assert!(!f.mag_disturbed());
    let before = heading_deg(f.orientation().q, truth);
    // A magnet nearby: 30 µT more, pointing east, for 20 s.
    let disturbed = FIELD + Vec3::new(30.0, 0.0, 0.0);
    let mut flagged = 0;
    for _ in 0..20_000 {
        f.update(&sample(truth, Vec3::ZERO, Some(disturbed)), DT);
        flagged += f.mag_disturbed() as u32;
    }
    let during = heading_deg(f.orientation().q, truth);
    assert!(flagged > 19_900, "flagged {flagged} of 20000");
    assert!(
        (during - before).abs() < 0.5,
        "heading moved {before}° → {during}°"
    );
    assert!(f.counters.mag_rejected >= 19_900);
    for _ in 0..5_000 {
        f.update(&sample(truth, Vec3::ZERO, Some(FIELD)), DT);
    }
    assert!(!f.mag_disturbed());
    assert!(heading_deg(f.orientation().q, truth).abs() < 0.5);
}

#[test]
fn a_heading_lost_in_a_gap_recovers_from_the_field() {
    let truth = Quat::from_rotation_vector(Vec3::new(0.0, 0.0, 0.3));
    let mut f = OrientationFilter::new(FilterParams::default());
    for _ in 0..5_000 {
        f.update(&sample(truth, Vec3::ZERO, Some(FIELD)), DT);
    }
    // The sensor turned by 60° about vertical during a 2 s gap.
    let turned = Quat::from_axis_angle(Vec3::new(0.0, 0.0, 1.0), 60.0 * DEG) * truth;
    f.update(&sample(turned, Vec3::ZERO, Some(FIELD)), 2.0);
    assert_eq!(f.counters.time_gaps, 1);
    for _ in 0..30_000 {
        f.update(&sample(turned, Vec3::ZERO, Some(FIELD)), DT);
    }
    let e = err_deg(&f, turned);
    assert!(e < 0.5, "error {e}°");
}

#[test]
fn non_finite_samples_and_gaps_do_not_touch_the_state() {
    let truth = Quat::from_rotation_vector(Vec3::new(0.1, 0.2, 0.3));
    let mut f = OrientationFilter::new(FilterParams::default());
    f.update(&sample(truth, Vec3::ZERO, Some(FIELD)), DT);
    let before = f.orientation();
    let mut bad = sample(truth, Vec3::ZERO, Some(FIELD));
    bad.gyr = Vector::new(f32::NAN, 0.0, 0.0);
    f.update(&bad, DT);
    bad = sample(truth, Vec3::ZERO, Some(FIELD));
    bad.acc = Vector::new(0.0, f32::INFINITY, 0.0);
    f.update(&bad, DT);
    f.update(&sample(truth, Vec3::new(1.0, 0.0, 0.0), Some(FIELD)), 5.0);
    f.update(
        &sample(truth, Vec3::new(1.0, 0.0, 0.0), Some(FIELD)),
        -0.001,
    );
    f.update(&sample(truth, Vec3::new(1.0, 0.0, 0.0), Some(FIELD)), 0.0);
    assert_eq!(f.orientation(), before);
    assert_eq!(f.counters.non_finite, 2);
    assert_eq!(f.counters.time_gaps, 3);
    // A NaN field only loses the field.
    let mut m = sample(truth, Vec3::ZERO, None);
    m.mag = Some(Vector::new(f32::NAN, 1.0, 1.0));
    f.update(&m, DT);
    assert!(f.orientation().q.is_finite());
    assert_eq!(f.counters.mag_rejected, 1);
}

#[test]
fn over_range_and_saturated_samples_are_counted_and_do_not_tilt_or_bias() {
    let truth = Quat::from_rotation_vector(Vec3::new(0.2, -0.1, 0.4));
    let mut f = OrientationFilter::new(FilterParams::default());
    for _ in 0..10_000 {
        f.update(&sample(truth, Vec3::ZERO, Some(FIELD)), DT);
    }
    let bias = f.gyro_bias().v;
    // An impact: the accelerometer rails for 50 ms with a huge sideways reading.
    for _ in 0..50 {
        let mut s = sample(truth, Vec3::ZERO, Some(FIELD));
        s.acc = Vector::new(200.0, -200.0, 30.0);
        f.update(&s, DT);
    }
    // The gyro saturates (flag from the driver) for 10 samples while reading its rail.
    for _ in 0..10 {
        let mut s = sample(truth, Vec3::ZERO, Some(FIELD));
        s.gyr_saturated = true;
        f.update(&s, DT);
    }
    assert_eq!(f.counters.acc_over_range, 50);
    assert_eq!(f.counters.gyr_saturated, 10);
    assert!(inclination_deg(f.orientation().q, truth) < 0.05);
    assert!((f.gyro_bias().v - bias).norm() < 1e-4);
}

#[test]
fn strapdown_increments_are_exact_for_a_constant_rate() {
    let w = Vec3::new(0.0, 0.0, 2.0);
    let a_e = Vec3::new(1.0, 0.0, G); // constant in the start frame (= earth here)
    let mut sd = Strapdown::new();
    let n = 250;
    for k in 0..n {
        // Attitude at the sample's midpoint.
        let q = Quat::from_rotation_vector(w.scale((k as f32 + 0.5) * DT));
        assert!(sd.push(w, q.conj().rotate(a_e), DT, false, false));
    }
    assert!(!sd.push(Vec3::new(f32::NAN, 0.0, 0.0), a_e, DT, false, false));
    let inc = sd.take();
    assert_eq!(inc.samples, n);
    assert!((inc.dt - 0.25).abs() < 1e-5);
    let exact = Quat::from_rotation_vector(w.scale(0.25));
    assert!((inc.dq * exact.conj()).angle() < 1e-5);
    assert!((inc.dv - a_e.scale(0.25)).norm() < 1e-4, "{:?}", inc.dv);
    assert_eq!(sd.peek().samples, 0);
}

#[test]
fn the_turn_so_far_is_the_settled_rotation_without_folding() {
    // Before any sample, between folds, right after a fold and after a take: what `settle`
    // would give, while the sums stay open.
    let mut sd = Strapdown::new();
    assert_eq!(sd.turn_so_far(), Quat::IDENTITY);
    for k in 0..400u32 {
        let t = k as f32 * DT;
        let w = Vec3::new(6.0 * libm::cosf(18.0 * t), 6.0 * libm::sinf(18.0 * t), 1.5);
        assert!(sd.push(w, Vec3::new(0.3, -0.2, G), DT, false, false));
        let turn = sd.turn_so_far();
        let mut settled = sd;
        let want = settled.settle().dq;
        assert!((turn * want.conj()).angle() < 2e-6, "sample {k}");
        if k % 97 == 0 {
            let inc = sd.take();
            assert!((inc.dq * want.conj()).angle() < 2e-6, "take at {k}");
        }
    }
}

#[test]
fn strapdown_increments_follow_a_coning_motion_over_short_and_long_intervals() {
    // The rate's axis turns (coning: 6 rad/s about an axis precessing at 3 Hz) while the sensor
    // feels a specific force fixed in the start frame. Reference: f64 quaternion integration
    // in 100 substeps per sample, with the rate constant over each sample as the strapdown has it.
    let rate = |k: usize| {
        let t = k as f64 * f64::from(DT);
        let p = 2.0 * core::f64::consts::PI * 3.0 * t;
        [6.0 * 0.6, 6.0 * 0.8 * p.cos(), 6.0 * 0.8 * p.sin()]
    };
    let a_start = [0.5f64, -1.0, 9.81];
    for n in [4usize, 17, 250] {
        let mut sd = Strapdown::new();
        // Reference state: orientation (w, x, y, z) of the sensor in the start frame, ∫ f dt.
        let (mut q, mut v) = ([1.0f64, 0.0, 0.0, 0.0], [0.0f64; 3]);
        for k in 0..n {
            let w = rate(k);
            let h = f64::from(DT) / 100.0;
            let mut f_sum = [0.0f64; 3];
            for _ in 0..100 {
                // Midpoint orientation of the substep, the force seen in the sensor there.
                let turn = |q: [f64; 4], dt: f64| {
                    let (x, y, z) = (w[0] * dt / 2.0, w[1] * dt / 2.0, w[2] * dt / 2.0);
                    let n = (x * x + y * y + z * z).sqrt();
                    let (c, s) = (n.cos(), if n > 0.0 { n.sin() / n } else { 1.0 });
                    let d = [c, x * s, y * s, z * s];
                    [
                        q[0] * d[0] - q[1] * d[1] - q[2] * d[2] - q[3] * d[3],
                        q[0] * d[1] + q[1] * d[0] + q[2] * d[3] - q[3] * d[2],
                        q[0] * d[2] - q[1] * d[3] + q[2] * d[0] + q[3] * d[1],
                        q[0] * d[3] + q[1] * d[2] - q[2] * d[1] + q[3] * d[0],
                    ]
                };
                let mid = turn(q, h / 2.0);
                let rot = Quat::new(mid[0] as f32, mid[1] as f32, mid[2] as f32, mid[3] as f32);
                let a = Vec3::new(a_start[0] as f32, a_start[1] as f32, a_start[2] as f32);
                let f_s = rot.conj().rotate(a);
                f_sum = [
                    f_sum[0] + f64::from(f_s.x),
                    f_sum[1] + f64::from(f_s.y),
                    f_sum[2] + f64::from(f_s.z),
                ];
                q = turn(q, h);
            }
            for (vi, ai) in v.iter_mut().zip(a_start) {
                *vi += ai * f64::from(DT);
            }
            let acc = Vec3::new(f_sum[0] as f32, f_sum[1] as f32, f_sum[2] as f32).scale(0.01);
            let gyr = Vec3::new(w[0] as f32, w[1] as f32, w[2] as f32);
            assert!(sd.push(gyr, acc, DT, false, false));
        }
        let inc = sd.take();
        let truth = Quat::new(q[0] as f32, q[1] as f32, q[2] as f32, q[3] as f32);
        let angle_err = (inc.dq * truth.conj()).angle();
        let dv_err = (inc.dv - Vec3::new(v[0] as f32, v[1] as f32, v[2] as f32)).norm();
        let dv_norm = (v[0] * v[0] + v[1] * v[1] + v[2] * v[2]).sqrt() as f32;
        assert!(
            angle_err < 2e-5,
            "{n} samples: orientation off by {angle_err} rad"
        );
        assert!(
            dv_err < 1e-4 * dv_norm,
            "{n} samples: velocity off by {dv_err} of {dv_norm}"
        );
    }
}

#[test]
fn the_filter_on_strapdown_increments_tracks_the_per_sample_filter() {
    let mut per_sample = OrientationFilter::new(FilterParams::default());
    let mut at_output = OrientationFilter::new(FilterParams::default());
    let mut sd = Strapdown::new();
    let dt = 0.001;
    let mut worst = 0.0f32;
    for k in 0..20_000 {
        let (t0, t1) = (k as f32 * dt, (k + 1) as f32 * dt);
        let (q0, q1) = (rotating(t0), rotating(t1));
        let s = sample(q1, gyro_between(q0, q1, dt), Some(FIELD));
        per_sample.update(&s, dt);
        if !at_output.is_initialised() {
            at_output.update(&s, dt);
            continue;
        }
        sd.push(s.gyr.v, s.acc.v, dt, false, false);
        if sd.peek().samples == 4 {
            at_output.update_increment(&sd.take(), s.mag);
            if k > 5_000 {
                worst = worst
                    .max(err_deg(&at_output, q1))
                    .max(err_deg(&per_sample, q1));
            }
        }
    }
    assert!(worst < 1.0, "worst error {worst}°");
}

/// Inclination RMS (degrees, after 5 s) of a sensor swinging about a horizontal axis whose
/// gyro and accelerometer samples are point samples of the motion `delay` s before their time
/// stamps, filtered with `sensor_delay`.
fn swinging_rms(delay: f32, sensor_delay: f32) -> f32 {
    let dt = 1.0 / 285.714;
    let (amp, w) = (0.5, 2.0 * core::f32::consts::PI * 2.0); // ±29°, 2 Hz: up to 6.3 rad/s
    let at = |t: f32| Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), amp * libm::sinf(w * t));
    let rate = |t: f32| Vec3::new(amp * w * libm::cosf(w * t), 0.0, 0.0);
    let mut f = OrientationFilter::new(FilterParams {
        sensor_delay,
        ..FilterParams::default()
    });
    let (mut sq, mut n) = (0.0f32, 0);
    for k in 0..10_000 {
        let t = k as f32 * dt;
        f.update(&sample(at(t - delay), rate(t - delay), None), dt);
        if t > 5.0 {
            let e = inclination_deg(f.orientation_6d().q, at(t));
            sq += e * e;
            n += 1;
        }
    }
    libm::sqrtf(sq / n as f32)
}

#[test]
fn the_estimate_is_reported_at_the_time_stamp_of_late_samples() {
    // 4 ms of sensor latency at up to 6.3 rad/s is ≈ 1.4° of lag if not accounted for.
    let ignored = swinging_rms(0.004, 0.0);
    let compensated = swinging_rms(0.004, 0.004);
    assert!(ignored > 0.7, "uncompensated RMS {ignored}°");
    assert!(compensated < 0.05, "compensated RMS {compensated}°");
    // Point samples: the half-sample lead of integrating a sample over the interval before it
    // is taken back.
    let point = swinging_rms(0.0, 0.0);
    assert!(point < 0.05, "point samples RMS {point}°");
}

#[test]
fn the_filter_state_is_small() {
    // Fixed size per sensor, no heap: checked so growth is a decision.
    let n = core::mem::size_of::<OrientationFilter>();
    assert!(n <= 448, "{n} bytes");
}
