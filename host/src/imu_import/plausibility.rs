//! Whether the sensors sit where the mapping says, judged from the motion alone (a recording
//! without markers to check against): a leg's thigh and shank swing together, a fraction of a
//! cycle apart, while the other leg swings half a cycle later. Where a shank's sagittal rate
//! couples more strongly with the other side's thigh than with its own, the legs' sensors are
//! most likely swapped (left for right), and the import says so.

use super::functional::{coupling, COUPLING_LAG_S};
use stride_core::body::{Segment, Side};
use stride_core::protocol::SegmentFrame;

/// How much more strongly a shank must couple with the other side's thigh than with its own
/// before it is called swapped (a correlation difference).
pub const SWAP_MARGIN: f64 = 0.1;

/// Each segment's sagittal rate (about its lateral axis, the segment frame's Z) over `frames`.
fn sagittal_rate(frames: &[SegmentFrame], s: Segment) -> Vec<f64> {
    frames
        .iter()
        .map(|f| f64::from(f.segments[s.index()].angular_velocity.v.z))
        .collect()
}

/// Warnings where the legs' sensors look swapped; `sensed` has a bit per segment with a sensor
/// of its own (only those are judged).
pub fn swapped_legs(frames: &[SegmentFrame], sensed: u32, rate_hz: f64) -> Vec<String> {
    let has = |s: Segment| sensed & (1 << s.index()) != 0;
    let shift = (COUPLING_LAG_S * rate_hz).round() as usize;
    if frames.len() < 4 * shift.max(1) {
        return Vec::new();
    }
    let mut out = Vec::new();
    for side in Side::BOTH {
        let other = match side {
            Side::Right => Side::Left,
            Side::Left => Side::Right,
        };
        let (shank, own, cross) = (side.shank(), side.thigh(), other.thigh());
        if !(has(shank) && has(own) && has(cross)) {
            continue;
        }
        let r = sagittal_rate(frames, shank);
        let with_own = coupling(&sagittal_rate(frames, own), &r, shift);
        let with_other = coupling(&sagittal_rate(frames, cross), &r, shift);
        if with_other > with_own + SWAP_MARGIN {
            out.push(format!(
                "the {} swings with the {} (its sagittal rate's correlation {with_other:.2}) more than with the {} ({with_own:.2}): are the legs' sensors swapped?",
                shank.name(),
                cross.name(),
                own.name()
            ));
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use stride_core::math::Vector;

    /// Frames of a walk: each leg's thigh and shank swinging (the shank a little later), the
    /// left leg half a cycle after the right.
    fn walk(swap_shanks: bool) -> Vec<SegmentFrame> {
        let rate = 100.0;
        (0..1000)
            .map(|k| {
                let t = k as f64 / rate;
                let w = |phase: f64| (2.0 * std::f64::consts::PI * (t / 1.1 + phase)).sin() as f32;
                let mut f = SegmentFrame::default();
                let mut set = |s: Segment, v: f32| {
                    f.segments[s.index()].angular_velocity = Vector::new(0.0, 0.0, v);
                };
                let (rs, ls) = if swap_shanks {
                    (Segment::LeftLowerLeg, Segment::RightLowerLeg)
                } else {
                    (Segment::RightLowerLeg, Segment::LeftLowerLeg)
                };
                set(Segment::RightUpperLeg, w(0.0));
                set(rs, 1.5 * w(-0.08));
                set(Segment::LeftUpperLeg, w(0.5));
                set(ls, 1.5 * w(0.42));
                f
            })
            .collect()
    }

    #[test]
    fn swapped_shank_sensors_are_told() {
        let all = u32::MAX;
        assert!(swapped_legs(&walk(false), all, 100.0).is_empty());
        let w = swapped_legs(&walk(true), all, 100.0);
        assert_eq!(w.len(), 2, "{w:?}");
        assert!(
            w[0].contains("right_lower_leg") && w[0].contains("left_upper_leg"),
            "{w:?}"
        );
        // Without the other thigh's sensor nothing is judged.
        let no_left_thigh = all & !(1 << Segment::LeftUpperLeg.index());
        assert!(swapped_legs(&walk(true), no_left_thigh, 100.0).is_empty());
    }
}
