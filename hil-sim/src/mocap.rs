//! Segment motion from a marker recording, for virtual inertial capture of real walking.
//!
//! 1. Markers are low-pass filtered (2nd-order Butterworth, 6 Hz, forward and backward, as in
//!    the seed study) after filling short gaps linearly.
//! 2. Each frame, every segment gets an anatomical frame (ISB: X anterior, Y proximal, Z right)
//!    from its markers and its joint centres: hips by Bell et al.'s regression from the pelvis
//!    markers (*J. Biomech.* 23(6):617–621, 1990: 19 % posterior, 30 % inferior, 36 % lateral
//!    of the ASIS breadth); knees and ankles functionally, as the point that moves least between
//!    the two segments' marker clusters (SCoRE, Ehrig et al., *J. Biomech.* 39(15):2798–2809,
//!    2006); shoulders, elbows and wrists from their markers. Where a segment's own markers do
//!    not fix an axis, that axis is defined once (at the first frame) and carried by its cluster;
//!    each foot's long axis is levelled at its mid-stance.
//! 3. Positions and orientations are interpolated with natural cubic splines (C², so virtual
//!    accelerometers see continuous accelerations).
//! 4. Before the recording the subject stands in N-pose (every segment frame aligned with the
//!    world) and moves smoothly into the first frame, so the hub can converge and calibrate.

use crate::imu::Motion;
use crate::walker::{SegmentPose, Q, V3};
use std::path::Path;
use stride_core::body::{Dimensions, Segment, SEGMENT_COUNT};
use stride_lab::formats::trc::Markers;
use stride_lab::landmarks::{cluster, frame_xz, frame_yz, score, unit};
use stride_lab::landmarks::{lumbar_point, pelvis_frame, trunk_frame};
use stride_lab::signal::{lowpass2 as lowpass, UniformSpline as Spline};
use stride_lab::trial::{TrialError, TrialSpec};

/// Standing in N-pose before the recording, s.
pub const STAND_S: f64 = 2.0;
/// Moving from N-pose into the recording's first frame, s.
pub const BLEND_S: f64 = 1.5;

fn err(spec_path: &Path, message: String) -> TrialError {
    TrialError::invalid(spec_path, message)
}

/// Motion of the 17 segments reconstructed from markers.
#[derive(Clone, Debug)]
pub struct MarkerMotion {
    dims: Dimensions,
    mass_kg: f64,
    /// Height used for the body model, m.
    pub height_m: f64,
    /// First marker frame's time in the recording, s.
    pub trial_t0: f64,
    /// Duration of the recording, s.
    pub trial_duration: f64,
    rate_hz: f64,
    origins: Vec<[Spline; 3]>,
    quats: Vec<[Spline; 4]>,
    first: [SegmentPose; SEGMENT_COUNT],
    first_velocity: [(V3, V3); SEGMENT_COUNT],
    stand: [SegmentPose; SEGMENT_COUNT],
}

impl MarkerMotion {
    /// Sim time of recording time `t_rec`.
    pub fn sim_time(&self, t_rec: f64) -> f64 {
        t_rec - self.trial_t0 + STAND_S + BLEND_S
    }

    /// Recording time of sim time `t_sim`: the inverse of [`sim_time`](Self::sim_time), in the
    /// marker file's own clock (a first frame at any time).
    pub fn recording_time(&self, t_sim: f64) -> f64 {
        t_sim - self.sim_time(0.0)
    }

    /// Sim time at which the recording ends.
    pub fn end(&self) -> f64 {
        STAND_S + BLEND_S + self.trial_duration
    }

    pub fn from_trial(
        spec: &TrialSpec,
        spec_path: &Path,
        markers: &Markers,
    ) -> Result<MarkerMotion, TrialError> {
        let e = |m: String| err(spec_path, m);
        let rate = markers.rate_hz;
        let n = markers.frames.len();
        // Filtered trajectory of a named marker.
        let track = |name: &str| -> Result<Vec<V3>, TrialError> {
            let Some(idx) = markers.index(name) else {
                return Err(e(format!(
                    "marker {name:?} is not in {}",
                    spec.markers_path().display()
                )));
            };
            let raw: Vec<Option<V3>> = markers.frames.iter().map(|f| f[idx]).collect();
            let seen: Vec<usize> = (0..n).filter(|&k| raw[k].is_some()).collect();
            if seen.len() < n * 9 / 10 {
                return Err(e(format!(
                    "marker {name:?} is missing in {} of {n} frames",
                    n - seen.len()
                )));
            }
            let mut filled = vec![V3::zeros(); n];
            for k in 0..n {
                filled[k] = match raw[k] {
                    Some(p) => p,
                    None => {
                        let before = seen.iter().rev().find(|&&j| j < k);
                        let after = seen.iter().find(|&&j| j > k);
                        match (before, after) {
                            (Some(&a), Some(&b)) => {
                                let w = (k - a) as f64 / (b - a) as f64;
                                raw[a].unwrap_or_default() * (1.0 - w)
                                    + raw[b].unwrap_or_default() * w
                            }
                            (Some(&a), None) => raw[a].unwrap_or_default(),
                            (None, Some(&b)) => raw[b].unwrap_or_default(),
                            (None, None) => V3::zeros(),
                        }
                    }
                };
            }
            let f: Vec<Vec<f64>> = (0..3)
                .map(|c| lowpass(&filled.iter().map(|p| p[c]).collect::<Vec<_>>(), 6.0, rate))
                .collect();
            Ok((0..n).map(|k| V3::new(f[0][k], f[1][k], f[2][k])).collect())
        };
        let group = |key: &str| -> Result<Vec<Vec<V3>>, TrialError> {
            spec.segment(key).iter().map(|m| track(m)).collect()
        };
        let at = |g: &Vec<Vec<V3>>, k: usize| -> Vec<V3> { g.iter().map(|m| m[k]).collect() };

        let pelvis = group("pelvis")?;
        let trunk = group("trunk")?;
        let head = group("head")?;
        let height_m = match spec.subject.height_m {
            Some(h) if h > 0.5 && h < 2.5 => h,
            Some(h) => return Err(e(format!("subject.height_m = {h} is not a human height"))),
            // The top-of-head marker's highest point (a marker sits about on the vertex).
            None => head
                .last()
                .map(|m| m.iter().map(|p| p.y).fold(f64::MIN, f64::max))
                .unwrap_or(0.0),
        };
        if !(1.0..2.4).contains(&height_m) {
            return Err(e(format!(
                "height from the head markers is {height_m:.2} m: check segments.head"
            )));
        }
        let dims = Dimensions::from_height(height_m as f32);

        // Pelvis and hips.
        let mut q = vec![[Q::identity(); SEGMENT_COUNT]; n];
        let mut o = vec![[V3::zeros(); SEGMENT_COUNT]; n];
        let mut hip = vec![[V3::zeros(); 2]; n];
        for k in 0..n {
            let p = at(&pelvis, k);
            let (r, hips) = pelvis_frame(p[0], p[1], p[2]);
            hip[k] = hips;
            q[k][Segment::Pelvis.index()] = r;
            o[k][Segment::Pelvis.index()] = (hip[k][0] + hip[k][1]) * 0.5;
        }

        // Legs: clusters, functional knee and ankle centres.
        for (s, side, pre) in [(0usize, 1.0f64, "right"), (1, -1.0, "left")] {
            let (thigh_seg, shank_seg, foot_seg) = if s == 0 {
                (
                    Segment::RightUpperLeg,
                    Segment::RightLowerLeg,
                    Segment::RightFoot,
                )
            } else {
                (
                    Segment::LeftUpperLeg,
                    Segment::LeftLowerLeg,
                    Segment::LeftFoot,
                )
            };
            let thigh = group(&format!("{pre}_thigh"))?;
            let shank = group(&format!("{pre}_shank"))?;
            let foot = group(&format!("{pre}_foot"))?;
            let ct: Vec<(V3, Q)> = (0..n).map(|k| cluster(&at(&thigh, k)[..3])).collect();
            let cs: Vec<(V3, Q)> = (0..n).map(|k| cluster(&at(&shank, k)[..3])).collect();
            let cf: Vec<(V3, Q)> = (0..n).map(|k| cluster(&at(&foot, k)[..3])).collect();
            let centroid =
                |g: &Vec<Vec<V3>>, k: usize| at(g, k).iter().sum::<V3>() / g.len() as f64;
            let knee0 = score(
                &ct,
                &cs,
                centroid(&thigh, 0) * 0.3 + centroid(&shank, 0) * 0.7,
            );
            let ankle0 = score(
                &cs,
                &cf,
                centroid(&shank, 0) * 0.2 + centroid(&foot, 0) * 0.8,
            );
            // Each centre fixed in the distal cluster (as SCoRE found it), then carried.
            let knee_local = cs[0].1.inverse() * (knee0 - cs[0].0);
            let ankle_local = cf[0].1.inverse() * (ankle0 - cf[0].0);
            // Lateral axes defined at frame 0 from the pelvis, carried by each cluster.
            let z_pelvis0 = q[0][Segment::Pelvis.index()] * V3::z();
            let z_thigh_local = ct[0].1.inverse() * z_pelvis0;
            let z_shank_local = cs[0].1.inverse() * z_pelvis0;
            // The heel and toe markers sit at different heights above the sole: level the
            // foot's long axis at mid-stance — the middle of the longest run of frames in which
            // the foot hardly turns (< 0.5 rad/s; a rate, so a treadmill's belt does not
            // matter) — so that a flat foot has a horizontal X, as in the N-pose.
            let foot_frame = |k: usize| {
                let f = at(&foot, k);
                frame_xz(f[1] - f[0], (f[3] - f[2]) * side)
            };
            let rate_at = |k: usize| {
                let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
                (foot_frame(a).inverse() * foot_frame(b)).angle() * rate / (b - a).max(1) as f64
            };
            let (mut best, mut run_start) = ((0usize, 0usize), None);
            for k in 0..=n {
                let still_k = k < n && rate_at(k) < 0.5;
                match (still_k, run_start) {
                    (true, None) => run_start = Some(k),
                    (false, Some(a)) => {
                        if k - a > best.1 - best.0 {
                            best = (a, k);
                        }
                        run_start = None;
                    }
                    _ => {}
                }
            }
            if best.1 == best.0 {
                return Err(e(format!(
                    "the {pre} foot never stops turning: no flat-foot phase to level the foot on"
                )));
            }
            let still = (best.0 + best.1) / 2;
            let fs = at(&foot, still);
            let x_still = unit(fs[1] - fs[0]);
            let level = Q::from_axis_angle(&V3::z_axis(), -x_still.y.clamp(-1.0, 1.0).asin());
            for k in 0..n {
                let knee = cs[k].0 + cs[k].1 * knee_local;
                let ankle = cf[k].0 + cf[k].1 * ankle_local;
                q[k][thigh_seg.index()] = frame_yz(hip[k][s] - knee, ct[k].1 * z_thigh_local);
                o[k][thigh_seg.index()] = hip[k][s];
                q[k][shank_seg.index()] = frame_yz(knee - ankle, cs[k].1 * z_shank_local);
                o[k][shank_seg.index()] = knee;
                let f = at(&foot, k);
                // [heel, toe, medial/top, lateral]: X heel → toe, Z towards the lateral marker.
                let lateral = (f[3] - f[2]) * side;
                q[k][foot_seg.index()] = frame_xz(f[1] - f[0], lateral) * level;
                o[k][foot_seg.index()] = ankle;
            }
            if (knee0 - hip[0][s]).norm() < 0.25 || (ankle0 - knee0).norm() < 0.25 {
                return Err(e(format!(
                    "the {pre} knee/ankle centres found from the markers are implausible (thigh {:.2} m, shank {:.2} m): check segments.{pre}_thigh/_shank/_foot",
                    (knee0 - hip[0][s]).norm(),
                    (ankle0 - knee0).norm()
                )));
            }
        }

        // Trunk, head, arms.
        let r_shoulder = group("right_shoulder")?;
        let l_shoulder = group("left_shoulder")?;
        let arms = [
            (group("right_upper_arm")?, group("right_forearm")?, 1.0f64),
            (group("left_upper_arm")?, group("left_forearm")?, -1.0),
        ];
        for k in 0..n {
            let lumbar = lumbar_point(
                q[k][Segment::Pelvis.index()],
                o[k][Segment::Pelvis.index()],
                &dims,
            );
            let t = at(&trunk, k); // [sternum, right acromion, left acromion]
            let mid_acr = (t[1] + t[2]) * 0.5;
            let rt = trunk_frame(lumbar, t[1], t[2]);
            q[k][Segment::Sternum.index()] = rt;
            o[k][Segment::Sternum.index()] = lumbar;
            let neck = lumbar + rt * V3::new(0.0, (mid_acr - lumbar).norm(), 0.0);
            let h = at(&head, k); // [right temple, left temple, top of head]
            q[k][Segment::Head.index()] = frame_yz(h[2] - (h[0] + h[1]) * 0.5, h[0] - h[1]);
            o[k][Segment::Head.index()] = neck;
            for (side, acr, seg_sh) in [
                (1.0, r_shoulder[0][k], Segment::RightShoulder),
                (-1.0, l_shoulder[0][k], Segment::LeftShoulder),
            ] {
                q[k][seg_sh.index()] = frame_yz(rt * V3::y(), (acr - neck) * side);
                o[k][seg_sh.index()] = neck;
            }
            for (upper, fore, side) in &arms {
                let (seg_ua, seg_fa, seg_ha, acr) = if *side > 0.0 {
                    (
                        Segment::RightUpperArm,
                        Segment::RightForearm,
                        Segment::RightHand,
                        r_shoulder[0][k],
                    )
                } else {
                    (
                        Segment::LeftUpperArm,
                        Segment::LeftForearm,
                        Segment::LeftHand,
                        l_shoulder[0][k],
                    )
                };
                let u = at(upper, k); // [biceps, elbow (lateral)]
                let f = at(fore, k); // [wrist lateral, wrist medial, elbow]
                let shoulder = acr + rt * V3::new(0.0, -0.04, 0.0);
                let elbow = u[1] - rt * V3::new(0.0, 0.0, side * 0.03);
                let wrist = (f[0] + f[1]) * 0.5;
                let mid = (shoulder + elbow) * 0.5;
                let anterior = u[0] - mid;
                let r_ua = frame_yz(shoulder - elbow, anterior.cross(&(shoulder - elbow)));
                q[k][seg_ua.index()] = r_ua;
                o[k][seg_ua.index()] = shoulder;
                let r_fa = frame_yz(elbow - wrist, (f[0] - f[1]) * *side);
                q[k][seg_fa.index()] = r_fa;
                o[k][seg_fa.index()] = elbow;
                q[k][seg_ha.index()] = r_fa;
                o[k][seg_ha.index()] = wrist;
            }
        }

        // Splines; quaternion signs kept continuous.
        let h = 1.0 / rate;
        let t0 = markers.time[0];
        let mut origins = Vec::with_capacity(SEGMENT_COUNT);
        let mut quats = Vec::with_capacity(SEGMENT_COUNT);
        for i in 0..SEGMENT_COUNT {
            origins
                .push([0, 1, 2].map(|c| Spline::new(0.0, h, (0..n).map(|k| o[k][i][c]).collect())));
            let mut comps = vec![[0.0; 4]; n];
            let mut prev = q[0][i].quaternion().coords;
            for k in 0..n {
                let mut c = q[k][i].quaternion().coords;
                if c.dot(&prev) < 0.0 {
                    c = -c;
                }
                prev = c;
                comps[k] = [c.w, c.x, c.y, c.z];
            }
            quats.push(
                [0, 1, 2, 3].map(|c| Spline::new(0.0, h, comps.iter().map(|v| v[c]).collect())),
            );
        }
        let trial_duration = (n - 1) as f64 * h;
        let mut m = MarkerMotion {
            dims,
            mass_kg: spec.subject.mass_kg,
            height_m,
            trial_t0: t0,
            trial_duration,
            rate_hz: rate,
            origins,
            quats,
            first: [SegmentPose {
                origin: V3::zeros(),
                rotation: Q::identity(),
            }; SEGMENT_COUNT],
            first_velocity: [(V3::zeros(), V3::zeros()); SEGMENT_COUNT],
            stand: [SegmentPose {
                origin: V3::zeros(),
                rotation: Q::identity(),
            }; SEGMENT_COUNT],
        };
        m.first = m.recorded(0.0);
        let d = 1e-3;
        let later = m.recorded(d);
        for i in 0..SEGMENT_COUNT {
            let v = (later[i].origin - m.first[i].origin) / d;
            let w = (m.first[i].rotation.inverse() * later[i].rotation).scaled_axis() / d;
            m.first_velocity[i] = (v, w);
        }
        // N-pose at the first frame's place: segment frames aligned with the world, joints where
        // the recording's first frame has them relative to each parent.
        let mut stand = m.first;
        for s in Segment::ALL {
            let i = s.index();
            stand[i].rotation = Q::identity();
            if let Some(p) = s.parent() {
                let local = m.first[p.index()].rotation.inverse()
                    * (m.first[i].origin - m.first[p.index()].origin);
                stand[i].origin = stand[p.index()].origin + local;
            }
        }
        m.stand = stand;
        let _ = m.rate_hz;
        Ok(m)
    }

    /// Poses from the recording at recording-relative time `tau` (0 = first frame).
    fn recorded(&self, tau: f64) -> [SegmentPose; SEGMENT_COUNT] {
        let mut out = [SegmentPose {
            origin: V3::zeros(),
            rotation: Q::identity(),
        }; SEGMENT_COUNT];
        for i in 0..SEGMENT_COUNT {
            let o = &self.origins[i];
            let qs = &self.quats[i];
            let qv = nalgebra::Quaternion::new(
                qs[0].eval(tau),
                qs[1].eval(tau),
                qs[2].eval(tau),
                qs[3].eval(tau),
            );
            out[i] = SegmentPose {
                origin: V3::new(o[0].eval(tau), o[1].eval(tau), o[2].eval(tau)),
                rotation: Q::from_quaternion(qv),
            };
        }
        out
    }
}

impl Motion for MarkerMotion {
    fn poses(&self, t: f64) -> [SegmentPose; SEGMENT_COUNT] {
        if t >= STAND_S + BLEND_S {
            return self.recorded(t - STAND_S - BLEND_S);
        }
        if t <= STAND_S {
            return self.stand;
        }
        // Cubic Hermite from rest in N-pose to the first frame at its velocity.
        let s = (t - STAND_S) / BLEND_S;
        let h00 = 2.0 * s.powi(3) - 3.0 * s * s + 1.0;
        let h01 = -2.0 * s.powi(3) + 3.0 * s * s;
        let h11 = s.powi(3) - s * s;
        let mut out = self.first;
        for i in 0..SEGMENT_COUNT {
            let (v, w) = self.first_velocity[i];
            let origin =
                self.stand[i].origin * h00 + self.first[i].origin * h01 + v * (h11 * BLEND_S);
            // In the tangent space of the first frame's orientation.
            let start = (self.first[i].rotation.inverse() * self.stand[i].rotation).scaled_axis();
            let r = start * h00 + w * (h11 * BLEND_S);
            out[i] = SegmentPose {
                origin,
                rotation: self.first[i].rotation * Q::from_scaled_axis(r),
            };
        }
        out
    }
    fn dims(&self) -> Dimensions {
        self.dims
    }
    fn mass_kg(&self) -> f64 {
        self.mass_kg
    }
}
