//! The walk into the recording: gait cycles played before its first frame, so that the hub,
//! calibrated in the N-pose, has walked for a while when the recording starts — as a subject
//! in a lab walks several steps before reaching the plates. Without it the hub meets the
//! recording's first frame, at whatever phase of the gait it falls, straight out of the blend
//! from standing, and its contact tracking depends on that phase (on subject01 walk1, starting
//! the recording 0.17 s later took the vertical GRF's ρ from 0.99 to 0.55).
//!
//! The cycle is the recording's own first one: the period `P` frames after which the body's
//! pose (every segment's orientation and its position relative to the pelvis) comes closest to
//! the first frame's, between [`MIN_CYCLE_S`] and [`MAX_CYCLE_S`]. It is repeated for at least
//! [`WALK_IN_MIN_S`], each copy shifted back by the pelvis' horizontal travel over the
//! cycle. What the cycle does not close — the pose and the velocities at `P` against those at
//! 0 — is taken out over each copy by a cubic Hermite correction that is zero with zero rate at
//! the copy's start and undoes the mismatch in pose and rate at its end, so the copies join each
//! other and the recording with continuous position and velocity (the accelerometers would
//! otherwise read a velocity step at each join: on walking2 a 47 g spike on the swing foot).

use crate::walker::{Q, V3};
use stride_core::body::{Segment, SEGMENT_COUNT};

/// The shortest and longest gait cycle looked for, s (walking cadences of about 70–170
/// steps/min).
pub const MIN_CYCLE_S: f64 = 0.7;
pub const MAX_CYCLE_S: f64 = 1.7;
/// The walk-in lasts at least this long, s: the hub then meets the recording in steady walking,
/// as worn outdoors, not within the seconds after setting off from standing. Those seconds are
/// a transient of every inclination filter (the low-pass of the velocity step from standing to
/// walking speed, about 2° on every segment for a 1.6 m/s walk, VQF's as much as stride's;
/// [docs/results/corpus.md](../../../docs/results/corpus.md)) that a 2nd-order low-pass of
/// time constant 3 s ([`stride_core::fusion::FilterParams::tau_acc`]) has mostly left after
/// about three of them. Measured on the whole corpus: three cycles (about 3 s) left walking2's
/// vertical GRF at ρ 0.66, ten seconds 0.98; subject01 walk1 (a treadmill walk, no velocity
/// step) the same either way.
pub const WALK_IN_MIN_S: f64 = 10.0;
/// A cycle whose pose at its end is further from its start than this (mean over segments,
/// degrees) is not a gait cycle: no walk-in.
pub const MAX_CYCLE_MISMATCH_DEG: f64 = 12.0;
/// Position mismatch (relative to the pelvis) weighed as this many degrees per metre.
const DEG_PER_M: f64 = 100.0;

/// The walk-in: frames to put before the recording's, and the cycle they repeat.
pub(super) struct WalkIn {
    /// Per frame, each segment's rotation and origin.
    pub frames: Vec<([Q; SEGMENT_COUNT], [V3; SEGMENT_COUNT])>,
    /// The cycle's length, frames.
    pub cycle_frames: usize,
    /// How many times it is walked.
    pub cycles: usize,
    /// How far the cycle's end pose is from its start (mean over segments, degrees).
    pub mismatch_deg: f64,
}

/// The pose mismatch between frames `a` and `b`: the mean segment rotation between them and the
/// segments' positions relative to the pelvis, in degrees.
fn mismatch(q: &[[Q; SEGMENT_COUNT]], o: &[[V3; SEGMENT_COUNT]], a: usize, b: usize) -> f64 {
    let p = Segment::Pelvis.index();
    let mut sum = 0.0;
    for i in 0..SEGMENT_COUNT {
        let angle = (q[a][i].inverse() * q[b][i]).angle().to_degrees();
        let rel = ((o[a][i] - o[a][p]) - (o[b][i] - o[b][p])).norm();
        sum += angle + rel * DEG_PER_M;
    }
    sum / SEGMENT_COUNT as f64
}

/// Segment `i`'s velocity at frame `k`, m/s: central where both neighbours exist, else
/// second-order one-sided.
fn velocity(o: &[[V3; SEGMENT_COUNT]], i: usize, k: usize, rate_hz: f64) -> V3 {
    let n = o.len();
    if n < 3 {
        return V3::zeros();
    }
    if k == 0 {
        (o[1][i] * 4.0 - o[0][i] * 3.0 - o[2][i]) * (0.5 * rate_hz)
    } else if k + 1 >= n {
        (o[n - 1][i] * 3.0 - o[n - 2][i] * 4.0 + o[n - 3][i]) * (0.5 * rate_hz)
    } else {
        (o[k + 1][i] - o[k - 1][i]) * (0.5 * rate_hz)
    }
}

/// Segment `i`'s angular rate at frame `k` in its own axes, rad/s (differenced as
/// [`velocity`]).
fn rate(q: &[[Q; SEGMENT_COUNT]], i: usize, k: usize, rate_hz: f64) -> V3 {
    let n = q.len();
    if n < 3 {
        return V3::zeros();
    }
    let step = |a: usize, b: usize| (q[a][i].inverse() * q[b][i]).scaled_axis();
    if k == 0 {
        (step(0, 1) * 4.0 - step(0, 2)) * (0.5 * rate_hz)
    } else if k + 1 >= n {
        (step(n - 2, n - 1) * 4.0 - step(n - 3, n - 1)) * (0.5 * rate_hz)
    } else {
        step(k - 1, k + 1) * (0.5 * rate_hz)
    }
}

/// The walk-in for the recording's frames `q`, `o` at `rate_hz`; `None` where the recording
/// holds no whole gait cycle that closes within [`MAX_CYCLE_MISMATCH_DEG`].
pub(super) fn walk_in(
    q: &[[Q; SEGMENT_COUNT]],
    o: &[[V3; SEGMENT_COUNT]],
    rate_hz: f64,
) -> Option<WalkIn> {
    let n = q.len();
    let lo = (MIN_CYCLE_S * rate_hz).ceil() as usize;
    let hi = ((MAX_CYCLE_S * rate_hz).floor() as usize).min(n.saturating_sub(1));
    let (cycle, mismatch_deg) = (lo..=hi)
        .map(|k| (k, mismatch(q, o, 0, k)))
        .min_by(|a, b| a.1.total_cmp(&b.1))?;
    if mismatch_deg > MAX_CYCLE_MISMATCH_DEG {
        return None;
    }
    let p = Segment::Pelvis.index();
    let mut travel = o[cycle][p] - o[0][p];
    travel.y = 0.0;
    let period_s = cycle as f64 / rate_hz;
    // Per segment: the pose mismatch at the cycle's end and the rate mismatch (world velocity,
    // body-frame angular rate), each as the correction must reach at s = 1.
    let closing: Vec<(V3, V3, V3, V3)> = (0..SEGMENT_COUNT)
        .map(|i| {
            let open_p = o[0][i] + travel - o[cycle][i];
            let open_q = (q[cycle][i].inverse() * q[0][i]).scaled_axis();
            let dv = velocity(o, i, 0, rate_hz) - velocity(o, i, cycle, rate_hz);
            let dw = rate(q, i, 0, rate_hz) - rate(q, i, cycle, rate_hz);
            (open_p, dv, open_q, dw)
        })
        .collect();
    let cycles = ((WALK_IN_MIN_S / period_s).ceil() as usize).max(1);
    let mut frames = Vec::with_capacity(cycles * cycle);
    for copy in 0..cycles {
        let back = travel * (cycles - copy) as f64;
        for j in 0..cycle {
            let s = j as f64 / cycle as f64;
            // Cubic Hermite basis: value 0 → 1 and rate 0 → 1 at the end, both 0 at the start.
            let h01 = -2.0 * s.powi(3) + 3.0 * s * s;
            let h11 = (s.powi(3) - s * s) * period_s;
            let mut rot = [Q::identity(); SEGMENT_COUNT];
            let mut pos = [V3::zeros(); SEGMENT_COUNT];
            for i in 0..SEGMENT_COUNT {
                let (open_p, dv, open_q, dw) = closing[i];
                pos[i] = o[j][i] - back + open_p * h01 + dv * h11;
                rot[i] = q[j][i] * Q::from_scaled_axis(open_q * h01 + dw * h11);
            }
            frames.push((rot, pos));
        }
    }
    Some(WalkIn {
        frames,
        cycle_frames: cycle,
        cycles,
        mismatch_deg,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A walk at 100 Hz speeding up at 0.5 m/s² (so its gait cycle closes in pose, not in
    /// velocity): the pelvis bobs 2 cm twice per 1 s cycle and every segment sways ±0.3 rad
    /// about the vertical; the feet swing ±0.3 m about the pelvis.
    fn speeding_up() -> (Vec<[Q; SEGMENT_COUNT]>, Vec<[V3; SEGMENT_COUNT]>) {
        let (rate, n) = (100.0, 300);
        let tau = std::f64::consts::TAU;
        let mut q = Vec::new();
        let mut o = Vec::new();
        for k in 0..n {
            let t = k as f64 / rate;
            let pelvis = V3::new(
                1.0 * t + 0.25 * t * t,
                0.9 + 0.02 * (2.0 * tau * t).sin(),
                0.0,
            );
            let rot = Q::from_scaled_axis(V3::y() * 0.3 * (tau * t).sin());
            let mut pos = [pelvis; SEGMENT_COUNT];
            pos[Segment::RightFoot.index()] += V3::new(0.3 * (tau * t).sin(), -0.8, 0.1);
            pos[Segment::LeftFoot.index()] += V3::new(-0.3 * (tau * t).sin(), -0.8, -0.1);
            q.push([rot; SEGMENT_COUNT]);
            o.push(pos);
        }
        (q, o)
    }

    #[test]
    fn the_copies_join_each_other_and_the_recording_without_a_velocity_step() {
        let (q, o) = speeding_up();
        let rate = 100.0;
        let w = walk_in(&q, &o, rate).expect("a 1 s cycle that closes");
        assert_eq!(w.cycle_frames, 100);
        assert_eq!(w.cycles, (WALK_IN_MIN_S / 1.0).ceil() as usize);
        // A segment's origin over the walk-in followed by the recording, as the motion's splines
        // take them, and its largest acceleration there by second differences.
        let origins = |seg: Segment| -> Vec<V3> {
            let i = seg.index();
            w.frames
                .iter()
                .map(|f| f.1[i])
                .chain(o.iter().map(|f| f[i]))
                .collect()
        };
        let peak = |p: &[V3]| {
            (1..p.len() - 1)
                .map(|k| (p[k + 1] - p[k] * 2.0 + p[k - 1]).norm() * rate * rate)
                .fold(0.0, f64::max)
        };
        // The recording's own: 0.5 m/s² forward, 3.2 m/s² of bob. A step of the 0.5 m/s that the
        // cycle gains would read 50 m/s² at each join.
        let worst = peak(&origins(Segment::Pelvis));
        assert!(worst < 6.0, "largest pelvis acceleration {worst:.1} m/s²");
        let worst_foot = peak(&origins(Segment::RightFoot));
        assert!(
            worst_foot < 16.0,
            "largest foot acceleration {worst_foot:.1} m/s²"
        );
        // Orientation joins without a rate step either.
        let rot: Vec<Q> = w
            .frames
            .iter()
            .map(|f| f.0[Segment::Pelvis.index()])
            .chain(q.iter().map(|f| f[Segment::Pelvis.index()]))
            .collect();
        let worst_alpha = (1..rot.len() - 1)
            .map(|k| {
                let a = (rot[k - 1].inverse() * rot[k]).scaled_axis();
                let b = (rot[k].inverse() * rot[k + 1]).scaled_axis();
                (b - a).norm() * rate * rate
            })
            .fold(0.0, f64::max);
        // The sway's own peak angular acceleration: 0.3 · (2π)² ≈ 11.8 rad/s².
        assert!(
            worst_alpha < 14.0,
            "largest angular acceleration {worst_alpha:.1} rad/s²"
        );
    }

    #[test]
    fn a_recording_without_a_closing_cycle_gets_no_walk_in() {
        let (mut q, o) = speeding_up();
        // Every segment keeps turning (0.6 rad/s about its x axis): no pose repeats.
        for (k, f) in q.iter_mut().enumerate() {
            for r in f.iter_mut() {
                *r *= Q::from_scaled_axis(V3::x() * 0.006 * k as f64);
            }
        }
        assert!(walk_in(&q, &o, 100.0).is_none());
    }
}
