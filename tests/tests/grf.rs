//! The hub's Newton–Euler GRF&M against the synthetic walker's exact ground reaction.

use nalgebra::Vector3;
use stride_core::body::{kinematics, SEGMENT_COUNT};
use stride_core::imu::STANDARD_GRAVITY_F64;
use stride_core::math::{Quat, Vec3};
use stride_host::stream::decode_all;
use stride_sim::{NoiseModel, Scenario};

fn v32(v: Vector3<f64>) -> Vec3 {
    Vec3::new(v.x as f32, v.y as f32, v.z as f32)
}

/// With the walker's exact kinematics as input, stride-core's Newton–Euler gives the walker's
/// total force and moment (computed independently from its COM trajectories in f64).
#[test]
fn newton_euler_from_exact_kinematics_matches_the_walkers_ground_reaction() {
    let s = Scenario::walk(9.0, 1);
    let imus = s.imus();
    let model = imus.body_model();
    let h = 5e-4;
    let bw = 72.0 * STANDARD_GRAVITY_F64;
    let mut worst = (0.0f64, 0.0f64);
    for k in 0..200 {
        let t = 5.5 + k as f64 * 0.0173;
        let (tr, tp, tm) = (imus.truth(t), imus.truth(t + h), imus.truth(t - h));
        let mut q = [Quat::IDENTITY; SEGMENT_COUNT];
        let (mut w, mut alpha, mut a) = (
            [Vec3::ZERO; SEGMENT_COUNT],
            [Vec3::ZERO; SEGMENT_COUNT],
            [Vec3::ZERO; SEGMENT_COUNT],
        );
        for i in 0..SEGMENT_COUNT {
            let r = tr.segments[i].rotation.quaternion();
            q[i] = Quat::new(r.w as f32, r.i as f32, r.j as f32, r.k as f32);
            let m = imus.mounts[i].rotation;
            w[i] = v32(m * tr.sensor_rate[i]);
            alpha[i] = v32(m * (tp.sensor_rate[i] - tm.sensor_rate[i]) / (2.0 * h));
            a[i] = v32(tr.sensor_acc_world[i]);
        }
        let pelvis = tr.segments[0].origin;
        let origins = kinematics::origins(&model.dims, &q, v32(pelvis));
        let zero = [Vec3::ZERO; SEGMENT_COUNT];
        let state = stride_core::grf::BodyState {
            t: stride_core::time::Instant::ZERO,
            orientation: &q,
            angular_velocity: &w,
            angular_acceleration: &zero,
            sensor_acceleration: &a,
            origins: &origins,
            foot_contact: [true, true],
            foot_points: [[Vec3::ZERO; 2]; 2],
            point_contact: [[true; 2]; 2],
        };
        let est = stride_core::grf::newton_euler(
            &model,
            &state,
            &alpha,
            Vec3::new(pelvis.x as f32, 0.0, pelvis.z as f32),
        );
        let (f, m, _) = imus.ground_truth_wrench(t);
        let fe = (est.force - v32(f)).norm() as f64 / bw;
        let me = (est.moment - v32(m)).norm() as f64 / (bw * 1.75);
        worst = (worst.0.max(fe), worst.1.max(me));
    }
    assert!(
        worst.0 < 0.001 && worst.1 < 0.001,
        "worst force error {:.4} BW, moment {:.4} BW·BH",
        worst.0,
        worst.1
    );
}

/// The whole hub pipeline on noiseless virtual IMUs: the sum of the two feet's forces and
/// moments equals the walker's ground reaction to within 1 % (of BW and BW·BH). Frames carry
/// window means, so the truth is averaged over the same 1 kHz ticks. Measured in steady walking
/// (from 15 s): speeding up from standing tilts every filter's "up" for a while (a body
/// accelerating at 0.4 m/s² reads as a 2° tilt), which decays with the filters' time constants.
#[test]
fn hub_grf_from_noiseless_imus_equals_the_walkers_ground_reaction_within_1_percent() {
    let mut s = Scenario::walk(25.0, 7);
    s.sim.noise = NoiseModel::NONE;
    let (d, _, _) = decode_all(&s.run_in_process());
    let imus = s.imus();
    let bw = 72.0 * STANDARD_GRAVITY_F64;
    let bwbh = bw * 1.75;
    let (mut f2, mut m2, mut n) = (0.0f64, 0.0f64, 0usize);
    let (mut vert_true, mut vert_est) = (Vec::new(), Vec::new());
    for k in 1..d.frames.len() {
        let (prev, f) = (&d.frames[k - 1], &d.frames[k]);
        if f.t.micros < 15_000_000 {
            continue;
        }
        // Both moments are about the floor point below the pelvis, each in its own frame (the
        // hub's pelvis is tracked, so its absolute position drifts; its relative geometry
        // is what the moment depends on).
        let (mut ft, mut mt) = (Vector3::zeros(), Vector3::zeros());
        let ticks: Vec<u64> = (prev.t.micros / 1000 + 1..=f.t.micros / 1000).collect();
        for &ms in &ticks {
            let (force, moment, _) = imus.ground_truth_wrench(ms as f64 * 1e-3);
            ft += force;
            mt += moment;
        }
        let (ft, mt) = (ft / ticks.len() as f64, mt / ticks.len() as f64);
        let (mut fe, mut me) = (Vector3::zeros(), Vector3::zeros());
        for foot in &f.feet {
            let force = Vector3::new(
                foot.force.v.x as f64,
                foot.force.v.y as f64,
                foot.force.v.z as f64,
            );
            fe += force;
            if foot.cop[0].is_finite() {
                let cop = Vector3::new(foot.cop[0] as f64, 0.0, foot.cop[1] as f64);
                me += cop.cross(&force) + Vector3::new(0.0, foot.free_moment as f64, 0.0);
            }
        }
        f2 += (fe - ft).norm_squared();
        m2 += (me - mt).norm_squared();
        n += 1;
        vert_true.push(ft.y);
        vert_est.push(fe.y);
    }
    let f_rms = (f2 / n as f64).sqrt() / bw;
    let m_rms = (m2 / n as f64).sqrt() / bwbh;
    assert!(
        f_rms < 0.01,
        "total force RMS error {:.2} %BW",
        f_rms * 100.0
    );
    assert!(
        m_rms < 0.01,
        "total moment RMS error {:.2} %BW·BH",
        m_rms * 100.0
    );
    // The vertical force has the walking double hump: between 0.5 and 1.6 BW, mean 1 BW.
    let mean = vert_est.iter().sum::<f64>() / vert_est.len() as f64 / bw;
    assert!(
        (mean - 1.0).abs() < 0.02,
        "mean vertical force {mean:.3} BW"
    );
    let (lo, hi) = vert_true
        .iter()
        .fold((f64::MAX, f64::MIN), |a, &v| (a.0.min(v), a.1.max(v)));
    assert!(
        lo / bw > 0.5 && hi / bw < 1.6,
        "walker's vertical force {:.2}–{:.2} BW",
        lo / bw,
        hi / bw
    );
}

/// The pelvis is tracked from foot contacts: after 10 s its position is within 5 % of the
/// distance walked, and the feet's contact states alternate like walking.
#[test]
fn pelvis_tracking_and_contacts_follow_the_walk() {
    let s = Scenario::walk(12.0, 3);
    let (d, _, _) = decode_all(&s.run_in_process());
    let imus = s.imus();
    let last = d.frames.last().expect("frames");
    let truth = imus.truth(last.t.micros as f64 * 1e-6).segments[0].origin;
    let est = last.pelvis_position.v;
    let walked = truth.x;
    let err = (v32(truth) - est).norm() as f64;
    assert!(walked > 7.0, "walked {walked} m");
    assert!(
        err < 0.05 * walked,
        "pelvis off by {err:.2} m after {walked:.1} m"
    );
    // Heel strikes per foot over the last 6 s: about 6 s / 1.1 s.
    let mut strikes = [0; 2];
    for w in d.frames.windows(2).filter(|w| w[0].t.micros > 6_000_000) {
        for (side, n) in strikes.iter_mut().enumerate() {
            if w[1].feet[side].contact == stride_core::protocol::Contact::Stance
                && w[0].feet[side].contact == stride_core::protocol::Contact::Swing
            {
                *n += 1;
            }
        }
    }
    assert!(
        strikes.iter().all(|&s| (4..=7).contains(&s)),
        "heel strikes {strikes:?}"
    );
}
