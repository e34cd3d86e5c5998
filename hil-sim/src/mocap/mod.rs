//! Segment motion from a marker recording, for virtual inertial capture of real walking.
//!
//! 1. [`tracks`]: short gaps filled, the recording cut to the longest stretch in which every
//!    used marker is seen, each marker low-pass filtered (2nd-order Butterworth, 6 Hz, forward
//!    and backward, as in the seed study).
//! 2. Each frame, every segment gets an anatomical frame (ISB: X anterior, Y proximal, Z right)
//!    from its markers ([`SegmentMarkers`]) and its joint centres: hips by Bell et al.'s
//!    regression from the pelvis markers (*J. Biomech.* 23(6):617–621, 1990: 19 % posterior,
//!    30 % inferior, 36 % lateral of the ASIS breadth); knees and ankles functionally, as the
//!    point that moves least between the two segments' marker clusters (SCoRE, Ehrig et al.,
//!    *J. Biomech.* 39(15):2798–2809, 2006) ([`legs`]); the trunk, head and arms from their
//!    markers, or carried by their parent where the set has none ([`upper`]). Where a segment's
//!    own markers do not fix an axis, that axis is defined once (at the first frame) and
//!    carried by its cluster; each foot's long axis is levelled at its mid-stance.
//! 3. Positions and orientations are interpolated with natural cubic splines (C², so virtual
//!    accelerometers see continuous accelerations).
//! 4. Before the recording the subject stands in N-pose (every segment frame aligned with the
//!    world) and moves smoothly into the first frame, so the hub can converge and calibrate.
//!
//! The markers are in stride's world frame (X forward, Y up, Z right, floor at Y = 0): a lab
//! with other axes is turned first ([`stride_lab::lab_frame`]).

mod legs;
pub mod tracks;
mod upper;
mod walk_in;

pub use legs::LegError;
pub use tracks::TrackError;

use crate::imu::Motion;
use crate::walker::{SegmentPose, Q, V3};
use stride_core::body::{Dimensions, Segment, SEGMENT_COUNT};
use stride_lab::formats::trc::Markers;
use stride_lab::landmarks::pelvis_frame;
use stride_lab::marker_set::{HeadMarkers, SegmentMarkers};
use stride_lab::signal::UniformSpline as Spline;
use tracks::Tracks;

/// Standing in N-pose before the recording, s.
pub const STAND_S: f64 = 2.0;
/// Moving from N-pose into the recording's first frame, s.
pub const BLEND_S: f64 = 1.5;
/// Body height over the hip-to-ankle length where no head marker or stated height gives it:
/// thigh 0.245 H + shank 0.246 H (Winter, *Biomechanics and Motor Control of Human Movement*,
/// 4th ed., 2009, Fig. 4.1).
pub const HEIGHT_PER_LEG: f64 = 1.0 / (0.245 + 0.246);

/// The heights a walking subject's markers may give, m (a wider range is accepted as stated).
pub const FOUND_HEIGHT_RANGE_M: (f64, f64) = (1.0, 2.4);

/// Why a marker recording gives no segment motion.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum MocapError {
    #[error(transparent)]
    Tracks(#[from] TrackError),
    #[error(transparent)]
    Leg(#[from] LegError),
    /// The height stated or found is not a human's.
    #[error("body height {height_m:.2} m ({source_of}) is not a human height")]
    Height { height_m: f64, source_of: String },
}

/// The subject as the trial states it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Subject {
    pub mass_kg: f64,
    /// Body height, m; `None`: from the top-of-head marker, else from the legs.
    pub height_m: Option<f64>,
}

/// Motion of the 17 segments reconstructed from markers.
#[derive(Clone, Debug)]
pub struct MarkerMotion {
    dims: Dimensions,
    mass_kg: f64,
    /// Height used for the body model, m.
    pub height_m: f64,
    /// Where the height came from (stated, head marker, legs).
    pub height_source: String,
    /// First kept marker frame's time in the recording, s.
    pub trial_t0: f64,
    /// Duration of the kept recording, s.
    pub trial_duration: f64,
    /// Marker frames left out (outside the longest stretch with every used marker seen).
    pub frames_left_out: usize,
    /// Marker samples filled by interpolation.
    pub samples_filled: usize,
    /// The walk-in before the recording ([`walk_in`]), s (0: none).
    pub lead_in_s: f64,
    /// How the walk-in was made, or why there is none.
    pub lead_in_note: String,
    /// The gait cycle the walk-in repeats (the recording's first), s.
    pub cycle_s: Option<f64>,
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
        t_rec - self.trial_t0 + STAND_S + BLEND_S + self.lead_in_s
    }

    /// Recording time of sim time `t_sim`: the inverse of [`sim_time`](Self::sim_time), in the
    /// marker file's own clock (a first frame at any time).
    pub fn recording_time(&self, t_sim: f64) -> f64 {
        t_sim - self.sim_time(0.0)
    }

    /// Sim time at which the recording ends.
    pub fn end(&self) -> f64 {
        STAND_S + BLEND_S + self.lead_in_s + self.trial_duration
    }

    /// The recording time span the motion covers (the kept frames), s.
    pub fn recording_span(&self) -> (f64, f64) {
        (self.trial_t0, self.trial_t0 + self.trial_duration)
    }

    /// The motion of `subject` from `markers` (in stride's world frame) by the segments'
    /// markers `segments`.
    pub fn from_markers(
        markers: &Markers,
        segments: &SegmentMarkers,
        subject: Subject,
    ) -> Result<MarkerMotion, MocapError> {
        let t = Tracks::new(markers, &segments.names())?;
        let n = t.len;
        let rate = markers.rate_hz;
        let mut q = vec![[Q::identity(); SEGMENT_COUNT]; n];
        let mut o = vec![[V3::zeros(); SEGMENT_COUNT]; n];

        // Pelvis and hips.
        let pm = &segments.pelvis;
        let mut hips = vec![[V3::zeros(); 2]; n];
        for k in 0..n {
            let sacrum = t.mean(&pm.sacrum, k);
            let (r, h) = pelvis_frame(t.at(&pm.r_asis, k), t.at(&pm.l_asis, k), sacrum);
            hips[k] = h;
            q[k][Segment::Pelvis.index()] = r;
            o[k][Segment::Pelvis.index()] = (h[0] + h[1]) * 0.5;
        }
        let pelvis: Vec<Q> = q.iter().map(|f| f[Segment::Pelvis.index()]).collect();

        // Legs.
        let mut leg_length = 0.0;
        for (side, leg_markers) in segments.legs.iter().enumerate() {
            let hip: Vec<V3> = hips.iter().map(|h| h[side]).collect();
            let poses = legs::leg(&t, leg_markers, side, &hip, &pelvis, rate)?;
            leg_length += (poses.thigh_m + poses.shank_m) * 0.5;
            for (segment, per_frame) in &poses.segments {
                for (k, (r, origin)) in per_frame.iter().enumerate() {
                    q[k][segment.index()] = *r;
                    o[k][segment.index()] = *origin;
                }
            }
        }

        let (height_m, height_source) = height(&t, segments, subject, leg_length)?;
        let dims = Dimensions::from_height(height_m as f32);

        // Trunk, head, arms.
        for k in 0..n {
            let p = Segment::Pelvis.index();
            for (segment, r, origin) in
                upper::upper_body(&t, segments, &dims, (q[k][p], o[k][p]), k)
            {
                q[k][segment.index()] = r;
                o[k][segment.index()] = origin;
            }
        }

        // The walk-in, then the recording.
        let walk = walk_in::walk_in(&q, &o, rate);
        let lead = walk.as_ref().map_or(0, |w| w.frames.len());
        let lead_in_note = match &walk {
            Some(w) => format!(
                "walk-in: the first gait cycle ({:.2} s, closing within {:.1}°) walked {} times before the recording",
                w.cycle_frames as f64 / rate,
                w.mismatch_deg,
                w.cycles
            ),
            None => format!(
                "no walk-in: the recording holds no gait cycle of {}–{} s that closes within {}°; the hub meets the recording straight from standing",
                walk_in::MIN_CYCLE_S,
                walk_in::MAX_CYCLE_S,
                walk_in::MAX_CYCLE_MISMATCH_DEG
            ),
        };
        let cycle_s = walk.as_ref().map(|w| w.cycle_frames as f64 / rate);
        if let Some(w) = walk {
            let (wq, wo): (Vec<_>, Vec<_>) = w.frames.into_iter().unzip();
            q = wq.into_iter().chain(q).collect();
            o = wo.into_iter().chain(o).collect();
        }
        let total = n + lead;

        // Splines; quaternion signs kept continuous.
        let h = 1.0 / rate;
        let t0 = markers.time[t.first];
        let mut origins = Vec::with_capacity(SEGMENT_COUNT);
        let mut quats = Vec::with_capacity(SEGMENT_COUNT);
        for i in 0..SEGMENT_COUNT {
            origins.push(
                [0, 1, 2].map(|c| Spline::new(0.0, h, (0..total).map(|k| o[k][i][c]).collect())),
            );
            let mut comps = vec![[0.0; 4]; total];
            let mut prev = q[0][i].quaternion().coords;
            for k in 0..total {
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
        let pose0 = SegmentPose {
            origin: V3::zeros(),
            rotation: Q::identity(),
        };
        let mut m = MarkerMotion {
            dims,
            mass_kg: subject.mass_kg,
            height_m,
            height_source,
            trial_t0: t0,
            trial_duration,
            frames_left_out: t.left_out,
            samples_filled: t.filled,
            lead_in_s: lead as f64 * h,
            lead_in_note,
            cycle_s,
            rate_hz: rate,
            origins,
            quats,
            first: [pose0; SEGMENT_COUNT],
            first_velocity: [(V3::zeros(), V3::zeros()); SEGMENT_COUNT],
            stand: [pose0; SEGMENT_COUNT],
        };
        m.first = m.recorded(0.0);
        let d = 1e-3;
        let later = m.recorded(d);
        for i in 0..SEGMENT_COUNT {
            let v = (later[i].origin - m.first[i].origin) / d;
            let w = (m.first[i].rotation.inverse() * later[i].rotation).scaled_axis() / d;
            m.first_velocity[i] = (v, w);
        }
        // N-pose behind the first frame by half the pelvis' horizontal travel at its speed over
        // the blend (the cubic Hermite from there is then a steady speed-up, never a step
        // back): segment frames aligned with the world, joints where the recording's first
        // frame has them relative to each parent.
        let mut stand = m.first;
        let mut lag = m.first_velocity[Segment::Pelvis.index()].0 * (0.5 * BLEND_S);
        lag.y = 0.0;
        stand[Segment::Pelvis.index()].origin -= lag;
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

    /// Poses at time `tau` from the start of the walk-in (the recording's first frame at
    /// [`lead_in_s`](Self::lead_in_s)).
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

/// The body height and where it came from: stated, else the top-of-head marker's highest point
/// (a marker sits about on the vertex), else the legs' hip-to-ankle length
/// ([`HEIGHT_PER_LEG`]).
fn height(
    t: &Tracks,
    segments: &SegmentMarkers,
    subject: Subject,
    leg_length: f64,
) -> Result<(f64, String), MocapError> {
    let (h, source) = match (subject.height_m, &segments.head) {
        (Some(h), _) => (h, "stated".to_string()),
        (None, Some(HeadMarkers::Temples { top, .. })) => (
            t.get(top).iter().map(|p| p.y).fold(f64::MIN, f64::max),
            format!("the highest point of {top}"),
        ),
        (None, _) => (
            leg_length * HEIGHT_PER_LEG,
            format!(
                "{:.3} m hip-to-ankle × {HEIGHT_PER_LEG:.3} (Winter's proportions)",
                leg_length
            ),
        ),
    };
    let plausible = if subject.height_m.is_some() {
        stride_core::body::plausible_height(h)
    } else {
        (FOUND_HEIGHT_RANGE_M.0..FOUND_HEIGHT_RANGE_M.1).contains(&h)
    };
    if !plausible {
        return Err(MocapError::Height {
            height_m: h,
            source_of: source,
        });
    }
    Ok((h, source))
}
