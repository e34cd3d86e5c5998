//! The hub's per-tick processing: 1 kHz sample sets in, 240 Hz segment frames out.
//!
//! `Pipeline::push` is a pure function of the pipeline's state and the sample set; time comes
//! from the samples' timestamps, never from a clock. The firmware and the in-process run call it
//! with the same sample sets and get the same frames.
//!
//! Fusion: each sensor's samples are integrated at the sensor rate by a [`Strapdown`] into an
//! orientation and a velocity increment; at each output frame the increments (and the latest
//! field reading) update that sensor's [`OrientationFilter`] once. The filter so runs at the
//! output rate without losing what happened between frames (coning and sculling are in the
//! increments), and the frame's angular velocity and acceleration are the increments' means.

use crate::body::kinematics;
use crate::body::tracking::{PelvisTracker, TrackerParams};
use crate::body::{BodyDimensions, BodyModel, Segment, SEGMENT_COUNT};
use crate::fusion::{quat_from_rows, FilterParams, Increment, OrientationFilter, Strapdown};
use crate::grf::{BodyState, GrfEstimator, GrfParams};
use crate::imu::{
    at_rail, scaled, within_half_scale, CountRange, ImuSample, ImuScale, RawImuSample, SampleSet,
    STANDARD_GRAVITY,
};
use crate::math::{Earth, Quat, Rotation, Sensor, Vec3, Vector, World};
use crate::protocol::{FrameFlags, SegmentFrame, SegmentState, SensorStatus};
use crate::time::Instant;

/// Nominal mounting of the pelvis sensor (on the sacrum: sensor x up, sensor z posterior,
/// sensor y to the left). N-pose calibration takes the world heading from it.
pub const PELVIS_SENSOR_MOUNT: Rotation<crate::math::Segment, Sensor> =
    // Columns (sensor axes in segment coordinates): x = +Y, y = −Z, z = −X.
    Rotation::from_quat_unchecked(Quat::new(0.5, -0.5, -0.5, 0.5));

/// Configuration of the pipeline.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PipelineConfig {
    pub scale: ImuScale,
    pub filter: FilterParams,
    /// Output frame rate, Hz.
    pub frame_rate_hz: u32,
    /// A sensor silent for longer than this is reported failed, µs.
    pub sensor_timeout_us: u64,
    pub tracker: TrackerParams,
    pub grf: GrfParams,
    /// The filters' corrections (inclination, rest, gyro bias, heading) run every this many
    /// frames, on the increments since; the frames between carry the state turned by the
    /// strapdown increments ([`OrientationFilter::predict`]). Their time constants are seconds,
    /// so 20 Hz corrections lose nothing (tested against every frame), and they are most of the
    /// hub's filter cost.
    pub correction_every: u32,
}

impl Default for PipelineConfig {
    fn default() -> Self {
        PipelineConfig {
            scale: ImuScale::ICM42688_MMC5983,
            filter: FilterParams::default(),
            frame_rate_hz: 240,
            sensor_timeout_us: 100_000,
            tracker: TrackerParams::default(),
            grf: GrfParams::default(),
            correction_every: 12,
        }
    }
}

/// A sample's saturation flags from its counts, as `ImuSample::from_raw` and the filter's range
/// tests give them.
#[derive(Clone, Copy, Debug, Default)]
struct Saturation {
    /// Some axis at a converter's rail.
    rail: bool,
    /// The gyroscope (accelerometer) at its rail or at the filter's range.
    gyr_in_range: bool,
    acc_in_range: bool,
}

impl Saturation {
    #[cold]
    fn of(raw: &RawImuSample, acc: &CountRange, gyr: &CountRange) -> Saturation {
        let (acc_rail, gyr_rail) = (at_rail(raw.acc), at_rail(raw.gyr));
        Saturation {
            rail: acc_rail || gyr_rail,
            gyr_in_range: gyr_rail || gyr.reached(raw.gyr),
            acc_in_range: acc_rail || acc.reached(raw.acc),
        }
    }
}

/// One sensor's motion at a frame.
#[derive(Clone, Copy, Debug)]
struct Motion {
    /// Sensor → earth at the last sample's time stamp.
    orientation: Rotation<Earth, Sensor>,
    /// Mean bias-corrected rate over the frame, sensor axes, rad/s.
    rate: Vec3,
    /// Mean free acceleration over the frame, earth, m/s².
    free_acc: Vec3,
    /// The last sample's bias-corrected rate, rad/s.
    last_gyr: Vec3,
}

/// Counters the hub reports in `Status`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct PipelineCounters {
    pub sample_sets: u32,
    pub frames: u32,
    pub frames_skipped: u32,
    pub sensor_errors: [u16; SEGMENT_COUNT],
}

/// One sensor's samples since the last frame, and (kept across frames) when the last came and
/// whether its filter has started: the per-sample loop then touches one struct per sensor.
#[derive(Clone, Copy, Debug, Default)]
struct Window {
    /// Time of the last sample taken.
    last_sample: Option<Instant>,
    /// The sensor's filter is initialised (it never goes back).
    ready: bool,
    /// Strapdown increments since the filter's last update.
    sd: Strapdown,
    /// The latest field reading in the window.
    mag: Option<FieldReading>,
    /// The kinematics of the last sample the filter took directly (at start-up or after a
    /// gap), for a frame without increments: corrected rate and free acceleration (earth).
    direct: Option<(Vec3, Vec3)>,
    saturated: bool,
    /// The part of the strapdown interval already given out in frames without a correction:
    /// ∫ rate dt, ∫ specific force dt (interval start frame), seconds.
    given: (Vec3, Vec3, f32),
}

/// A magnetometer reading in the strapdown interval, with the sensor's turn from the interval's
/// start to when it came: at the update it is expressed in the interval's end frame, where the
/// filter compares it (a reading 8 ms old on a segment turning at 5 rad/s is off by 2°).
#[derive(Clone, Copy, Debug)]
struct FieldReading {
    field: Vector<Sensor>,
    turn: Quat,
}

impl FieldReading {
    /// The field in the frame at the end of `inc`, the interval it came in.
    fn at_end(self, inc: &Increment) -> Vector<Sensor> {
        Vector::from_vec3((inc.dq.conj() * self.turn).rotate(self.field.v))
    }
}

impl Window {
    /// Keeps a field reading that came with the sample just integrated.
    fn set_field(&mut self, field: Vector<Sensor>) {
        let turn = self.sd.turn_so_far();
        self.mag = Some(FieldReading { field, turn });
    }

    /// Starts the next frame's window (the increments stay until a correction takes them).
    fn clear(&mut self) {
        // The field reading stays until a correction takes it.
        self.direct = None;
        self.saturated = false;
    }
}

// The pending state holds the sums in place: no allocator to box them, and only one exists.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug)]
enum CalibrationState {
    Idle,
    Pending {
        start: Instant,
        end: Instant,
        sums: [Quat; SEGMENT_COUNT],
        n: [u32; SEGMENT_COUNT],
    },
}

/// The pipeline state: one filter per sensor, the frame schedule and the calibration.
#[derive(Clone, Debug)]
pub struct Pipeline {
    cfg: PipelineConfig,
    filters: [OrientationFilter; SEGMENT_COUNT],
    window: [Window; SEGMENT_COUNT],
    last_state: [SegmentState; SEGMENT_COUNT],
    t0: Option<Instant>,
    next_frame: u64,
    /// When frame `next_frame` is due (from `t0`), and `next_frame · 10⁶ mod frame_rate_hz`:
    /// the schedule moves on by one frame without 64-bit divisions (library calls on the hub).
    next_due: Instant,
    due_rem: u32,
    calibration: CalibrationState,
    world_from_earth: Rotation<World, Earth>,
    sensor_from_segment: [Rotation<Sensor, crate::math::Segment>; SEGMENT_COUNT],
    calibrated: bool,
    counters: PipelineCounters,
    body: BodyModel,
    tracker: PelvisTracker,
    grf: GrfEstimator,
    /// Time of the last frame with body kinematics, and whether the tracker must restart.
    last_body_t: Option<Instant>,
    /// Each sensor's last corrected rate at the previous frame, for angular acceleration.
    prev_rate: [Option<(Instant, Vec3)>; SEGMENT_COUNT],
    /// Angular acceleration of each segment over the last frame interval, segment frame.
    alpha: [Vec3; SEGMENT_COUNT],
    /// Sensors the drivers report as failed (bit `i`): flagged in frames at once.
    failed: u32,
    /// The frame's segment orientations, angular velocities and accelerations as the body
    /// model takes them, written with the frame (not gathered from it: each gathered array is a
    /// library `memcpy` on the hub).
    seg_q: [Quat; SEGMENT_COUNT],
    seg_w: [Vec3; SEGMENT_COUNT],
    seg_a: [Vec3; SEGMENT_COUNT],
    /// Counts frames modulo [`PipelineConfig::correction_every`]: which sensors correct.
    correction_phase: u32,
    /// The filter's accelerometer and gyro range tests on counts.
    acc_range: CountRange,
    gyr_range: CountRange,
    /// The last frame, built in place and lent out by [`Pipeline::push`] (a frame is 776 bytes;
    /// each move of it is a library `memcpy` on the hub).
    frame: SegmentFrame,
}

impl Pipeline {
    pub fn new(cfg: PipelineConfig) -> Self {
        Pipeline {
            cfg,
            filters: [OrientationFilter::new(cfg.filter); SEGMENT_COUNT],
            window: [Window::default(); SEGMENT_COUNT],
            last_state: [SegmentState::default(); SEGMENT_COUNT],
            t0: None,
            next_frame: 0,
            next_due: Instant::ZERO,
            due_rem: 0,
            calibration: CalibrationState::Idle,
            world_from_earth: Rotation::IDENTITY,
            sensor_from_segment: [Rotation::IDENTITY; SEGMENT_COUNT],
            calibrated: false,
            counters: PipelineCounters::default(),
            body: BodyModel::from_height_mass(
                BodyDimensions::default().height_m,
                BodyDimensions::default().mass_kg,
            ),
            tracker: PelvisTracker::new(cfg.tracker),
            grf: GrfEstimator::new(cfg.grf),
            last_body_t: None,
            prev_rate: [None; SEGMENT_COUNT],
            alpha: [Vec3::ZERO; SEGMENT_COUNT],
            failed: 0,
            frame: SegmentFrame::default(),
            correction_phase: 0,
            seg_q: [Quat::IDENTITY; SEGMENT_COUNT],
            seg_w: [Vec3::ZERO; SEGMENT_COUNT],
            seg_a: [Vec3::ZERO; SEGMENT_COUNT],
            acc_range: CountRange::new(cfg.filter.acc_range, cfg.scale.acc_per_count),
            gyr_range: CountRange::new(cfg.filter.gyr_range, cfg.scale.gyr_per_count),
        }
    }

    /// Marks the sensors the drivers found failed (bit `i` for sensor `i`); their status in
    /// every frame carries `FAILED` while set, without waiting for the silence timeout.
    pub fn set_failed(&mut self, mask: u32) {
        self.failed = mask;
    }

    /// Sets the body the kinetics are computed for.
    pub fn set_body(&mut self, b: BodyDimensions) {
        self.body = BodyModel::from_height_mass(b.height_m, b.mass_kg);
    }

    pub fn body(&self) -> &BodyModel {
        &self.body
    }

    /// The gait-event and GRF state.
    pub fn grf(&self) -> &GrfEstimator {
        &self.grf
    }

    pub fn config(&self) -> &PipelineConfig {
        &self.cfg
    }
    pub fn counters(&self) -> PipelineCounters {
        self.counters
    }
    pub fn is_calibrated(&self) -> bool {
        self.calibrated
    }
    pub fn filter(&self, i: usize) -> Option<&OrientationFilter> {
        self.filters.get(i)
    }
    /// The world frame fixed by the last calibration (identity before).
    pub fn world_from_earth(&self) -> Rotation<World, Earth> {
        self.world_from_earth
    }

    /// Schedules N-pose calibration over `[start, start + window_us]`; a start in the past
    /// means the next sample.
    pub fn calibrate(&mut self, start: Instant, window_us: u32) {
        let window_us = window_us.max(1) as u64;
        self.calibration = CalibrationState::Pending {
            start,
            end: Instant::from_micros(start.micros.saturating_add(window_us)),
            sums: [Quat::new(0.0, 0.0, 0.0, 0.0); SEGMENT_COUNT],
            n: [0; SEGMENT_COUNT],
        };
    }

    fn frame_time(&self, t0: Instant, k: u64) -> Instant {
        Instant::from_micros(t0.micros + k * 1_000_000 / self.cfg.frame_rate_hz as u64)
    }

    /// After a frame at `t`: the next frame index strictly after `t` and its time; the frames
    /// skipped (times that had no samples). The usual step is one frame, in 32-bit arithmetic:
    /// `floor((k+1)·10⁶/R) = floor(k·10⁶/R) + 10⁶ div R + carry` of the remainders.
    fn advance_schedule(&mut self, t0: Instant, t: Instant) -> u32 {
        let rate = self.cfg.frame_rate_hz.max(1);
        let rem = self.due_rem + 1_000_000 % rate;
        let carry = u64::from(rem >= rate);
        let due = self.next_due.micros + u64::from(1_000_000 / rate) + carry;
        if t.micros < due {
            self.next_frame += 1;
            self.next_due = Instant::from_micros(due);
            self.due_rem = rem - if carry == 1 { rate } else { 0 };
            return 0;
        }
        // A gap: from the start time, with divisions. The last frame due by t is the largest k
        // with floor(k·10⁶/R) ≤ t − t0, i.e. k·10⁶ < (t − t0 + 1)·R (at least the one just due).
        let k_now = ((t.micros - t0.micros + 1) * u64::from(rate) - 1) / 1_000_000;
        let skipped = k_now.saturating_sub(self.next_frame) as u32;
        self.next_frame = k_now + 1;
        self.next_due = self.frame_time(t0, self.next_frame);
        self.due_rem = (self.next_frame * 1_000_000 % rate as u64) as u32;
        skipped
    }

    /// A sample set at `t` gives a frame (if it is not older than the first).
    pub fn frame_due(&self, t: Instant) -> bool {
        self.t0.is_none() || t >= self.next_due
    }

    /// Ingests one tick's sample set; returns a frame when one is due.
    pub fn push(&mut self, set: &SampleSet) -> Option<&SegmentFrame> {
        let t = set.time();
        self.counters.sample_sets = self.counters.sample_sets.wrapping_add(1);
        let t0 = match self.t0 {
            Some(t0) => t0,
            None => {
                self.t0 = Some(t);
                self.next_due = self.frame_time(t, self.next_frame);
                t
            }
        };
        if t < t0 {
            return None;
        }
        self.ingest(set, t);
        if t < self.next_due {
            self.accumulate_calibration(t, None);
            return None;
        }
        let kinematics = self.update_filters();
        self.accumulate_calibration(t, Some(&kinematics));
        let skipped = self.advance_schedule(t0, t);
        self.counters.frames_skipped = self.counters.frames_skipped.wrapping_add(skipped);
        self.counters.frames = self.counters.frames.wrapping_add(1);
        self.build_frame(t, skipped > 0, &kinematics);
        Some(&self.frame)
    }

    /// Every sensor's sample of the tick. Not inlined: in the per-tick loop it is the whole
    /// cost, and inlined into `push` (with the frame building) it spills to the stack.
    #[inline(never)]
    fn ingest(&mut self, set: &SampleSet, t: Instant) {
        // Counts times finite scales are finite: the strapdown can skip its checks.
        let sc = self.cfg.scale;
        let finite = (sc.acc_per_count * 0.0 + sc.gyr_per_count * 0.0) == 0.0;
        let screen = self.acc_range.from_half_scale() && self.gyr_range.from_half_scale();
        let max_dt = self.cfg.filter.max_dt;
        for i in 0..SEGMENT_COUNT {
            let Some(raw) = set.get(i) else {
                self.counters.sensor_errors[i] = self.counters.sensor_errors[i].saturating_add(1);
                continue;
            };
            let w = &mut self.window[i];
            // Every sample but the first after a gap: counts straight into the strapdown, the
            // same values and flags as `ImuSample::from_raw` and `Strapdown::push_sample` give.
            let dt = match w.last_sample.and_then(|prev| t.since(prev)) {
                Some(us) if us > 0 => crate::time::seconds(us),
                _ => f32::INFINITY,
            };
            match dt <= max_dt {
                true if finite && w.ready => {
                    // Within half scale (nearly every sample) nothing is at a rail or in range.
                    let flags =
                        if screen && within_half_scale(raw.acc) && within_half_scale(raw.gyr) {
                            Saturation::default()
                        } else {
                            Saturation::of(raw, &self.acc_range, &self.gyr_range)
                        };
                    // Counts times scale × dt: the increments in one product per axis.
                    w.sd.integrate(
                        scaled(raw.gyr, sc.gyr_per_count * dt).v,
                        scaled(raw.acc, sc.acc_per_count * dt).v,
                        dt,
                        flags.gyr_in_range,
                        flags.acc_in_range,
                    );
                    if let Some(m) = raw.mag {
                        w.set_field(sc.mag(m));
                    }
                    w.last_sample = Some(t);
                    w.saturated |= flags.rail;
                }
                _ => self.ingest_other(i, raw, t),
            }
        }
    }

    /// A sample that starts a sensor (or follows a gap, or comes out of order).
    #[cold]
    #[inline(never)]
    fn ingest_other(&mut self, i: usize, raw: &RawImuSample, t: Instant) {
        let dt = match self.window[i].last_sample {
            Some(prev) => match t.since(prev) {
                Some(us) if us > 0 => crate::time::seconds(us),
                _ => {
                    self.counters.sensor_errors[i] =
                        self.counters.sensor_errors[i].saturating_add(1);
                    return;
                }
            },
            None => 0.0,
        };
        let s = ImuSample::from_raw(raw, &self.cfg.scale);
        let (f, w) = (&mut self.filters[i], &mut self.window[i]);
        w.ready = f.is_initialised();
        if f.is_initialised() && dt <= self.cfg.filter.max_dt {
            // Scales that are not finite (a configuration error): the checked push.
            if !w.sd.push_sample(&s, dt, &self.cfg.filter) {
                f.counters.non_finite = f.counters.non_finite.wrapping_add(1);
                self.counters.sensor_errors[i] = self.counters.sensor_errors[i].saturating_add(1);
                return;
            }
            if let Some(m) = s.mag {
                w.set_field(m);
            }
            w.last_sample = Some(t);
            w.saturated |= s.acc_saturated || s.gyr_saturated;
            return;
        }
        // Start-up, or a gap: the filter takes the sample itself (to initialise, or to count the
        // gap and restart its low-passes) after the increments so far.
        let mag = &mut w.mag;
        w.sd.take_with(|inc| {
            if inc.samples > 0 {
                f.update_increment(inc, mag.take().map(|m| m.at_end(inc)));
            }
        });
        w.given = (Vec3::ZERO, Vec3::ZERO, 0.0);
        let rejected_before = f.counters.non_finite;
        f.update(&s, dt);
        if f.counters.non_finite != rejected_before {
            self.counters.sensor_errors[i] = self.counters.sensor_errors[i].saturating_add(1);
            return;
        }
        w.ready = f.is_initialised();
        w.direct = f.is_initialised().then(|| {
            let free = f.orientation().rotate(s.acc).v - Vec3::new(0.0, 0.0, STANDARD_GRAVITY);
            (f.corrected_rate(&s).v, free)
        });
        w.last_sample = Some(t);
        w.saturated |= s.acc_saturated || s.gyr_saturated;
    }

    /// The frame's motion of each sensor that has samples (or a direct one): every
    /// [`PipelineConfig::correction_every`] frames the filters take the increments since their
    /// last update, in between they are turned by them ([`OrientationFilter::predict`]). Rate
    /// and free acceleration are the frame's own means (the part of the increments since the
    /// last frame), free acceleration rotated with the orientation at the interval's start.
    fn update_filters(&mut self) -> [Option<Motion>; SEGMENT_COUNT] {
        // Sensor i corrects at the frames whose phase is i modulo `every`: the corrections are
        // spread over the frames, so no frame carries all seventeen.
        let every = self.cfg.correction_every.max(1);
        let mut turn = self.correction_phase;
        self.correction_phase = if turn + 1 >= every { 0 } else { turn + 1 };
        let mut out = [None; SEGMENT_COUNT];
        let g = Vec3::new(0.0, 0.0, STANDARD_GRAVITY);
        for (i, o) in out.iter_mut().enumerate() {
            let (f, w) = (&mut self.filters[i], &mut self.window[i]);
            let correct = turn == 0;
            turn = if turn == 0 { every - 1 } else { turn - 1 };
            let (dtheta0, dv0, dt0) = w.given;
            // The frame's own part of the increments.
            let part = |inc: &Increment, bias: Vec3| {
                let inv = 1.0 / (inc.dt - dt0);
                (
                    (inc.dtheta - dtheta0).scale(inv) - bias,
                    (inc.dv - dv0).scale(inv),
                )
            };
            if !correct {
                let inc = w.sd.settle();
                if inc.samples == 0 || inc.dt <= dt0 {
                    *o = w.direct.map(|(rate, free_acc)| Motion {
                        orientation: f.orientation(),
                        rate,
                        free_acc,
                        last_gyr: rate,
                    });
                    continue;
                }
                let bias = f.gyro_bias().v;
                let (rate, dv) = part(inc, bias);
                *o = Some(Motion {
                    orientation: f.predict(inc),
                    rate,
                    free_acc: f.state_orientation().rotate(Vector::from_vec3(dv)).v - g,
                    last_gyr: inc.last_gyr() - bias,
                });
                w.given = (inc.dtheta, inc.dv, inc.dt);
                continue;
            }
            let (mag, direct) = (&mut w.mag, w.direct);
            *o = w.sd.take_with(|inc| {
                if inc.samples == 0 {
                    return direct.map(|(rate, free_acc)| Motion {
                        orientation: f.orientation(),
                        rate,
                        free_acc,
                        last_gyr: rate,
                    });
                }
                // The increments start from the state before this update.
                let q0 = f.state_orientation();
                f.update_increment(inc, mag.take().map(|m| m.at_end(inc)));
                if inc.dt <= dt0 {
                    // All given out already: nothing new in this frame.
                    return None;
                }
                let bias = f.gyro_bias().v;
                let (rate, dv) = part(inc, bias);
                Some(Motion {
                    orientation: f.orientation(),
                    rate,
                    free_acc: q0.rotate(Vector::from_vec3(dv)).v - g,
                    last_gyr: inc.last_gyr() - bias,
                })
            });
            w.given = (Vec3::ZERO, Vec3::ZERO, 0.0);
        }
        out
    }

    /// Adds each updated sensor's orientation to a pending calibration (at frames, `updated`
    /// given), and completes the calibration once its window is over.
    #[allow(clippy::type_complexity)]
    fn accumulate_calibration(
        &mut self,
        t: Instant,
        updated: Option<&[Option<Motion>; SEGMENT_COUNT]>,
    ) {
        let CalibrationState::Pending {
            start,
            end,
            mut sums,
            mut n,
        } = self.calibration
        else {
            return;
        };
        if t < start {
            return;
        }
        if t <= end {
            for i in 0..SEGMENT_COUNT {
                let fresh = updated.and_then(|u| u[i]);
                if let (Some(m), true) = (fresh, self.filters[i].is_initialised()) {
                    let q = m.orientation.q;
                    // Average on one hemisphere (q and −q are the same rotation).
                    let q = if n[i] > 0 && q.dot(sums[i]) < 0.0 {
                        Quat::new(-q.w, -q.x, -q.y, -q.z)
                    } else {
                        q
                    };
                    sums[i] = Quat::new(
                        sums[i].w + q.w,
                        sums[i].x + q.x,
                        sums[i].y + q.y,
                        sums[i].z + q.z,
                    );
                    n[i] += 1;
                }
            }
            self.calibration = CalibrationState::Pending {
                start,
                end,
                sums,
                n,
            };
            return;
        }
        self.calibration = CalibrationState::Idle;
        if n[Segment::Pelvis.index()] == 0 {
            return; // No pelvis data: no world frame; stay uncalibrated.
        }
        let earth_from_sensor = |i: usize| Rotation::<Earth, Sensor>::from_quat(sums[i]);
        // The pelvis segment's anterior axis, projected on the floor, is world X.
        let pelvis = earth_from_sensor(Segment::Pelvis.index()) * PELVIS_SENSOR_MOUNT.inverse();
        let fwd = pelvis.q.rotate(Vec3::new(1.0, 0.0, 0.0));
        let Some(x_w) = Vec3::new(fwd.x, fwd.y, 0.0).normalized() else {
            return;
        };
        let y_w = Vec3::new(0.0, 0.0, 1.0);
        let z_w = x_w.cross(y_w);
        // Rows of R_WE are the world axes in earth coordinates.
        let world_from_earth = Rotation::<World, Earth>::from_quat(quat_from_rows(x_w, y_w, z_w));
        let earth_from_world = world_from_earth.inverse();
        for (i, &count) in n.iter().enumerate() {
            // In N-pose every segment frame is aligned with the world frame.
            if count > 0 {
                self.sensor_from_segment[i] =
                    (earth_from_sensor(i).inverse() * earth_from_world).reframe();
            }
        }
        self.world_from_earth = world_from_earth;
        self.calibrated = true;
        self.last_body_t = None; // the tracker restarts on the new world frame
    }

    /// The frame carries the time of the sample that completed it: its orientations are the
    /// filters' state at that instant.
    #[allow(clippy::type_complexity)]
    fn build_frame(
        &mut self,
        now: Instant,
        after_gap: bool,
        kinematics: &[Option<Motion>; SEGMENT_COUNT],
    ) {
        let frame = &mut self.frame;
        frame.t = now;
        frame.flags = FrameFlags(
            if self.calibrated {
                FrameFlags::CALIBRATED
            } else {
                0
            } | if after_gap { FrameFlags::AFTER_GAP } else { 0 },
        );
        frame.pelvis_position = Vector::new(f32::NAN, f32::NAN, f32::NAN);
        frame.feet = Default::default();
        for (i, kin) in kinematics.iter().enumerate() {
            let f = &self.filters[i];
            let saturated = self.window[i].saturated;
            let seg_from_sensor = self.sensor_from_segment[i].inverse();
            let mut status = 0;
            if let (Some(m), true) = (*kin, f.is_initialised()) {
                let Motion {
                    orientation,
                    rate,
                    free_acc,
                    last_gyr,
                } = m;
                let orientation =
                    (self.world_from_earth * orientation) * self.sensor_from_segment[i];
                self.last_state[i] = SegmentState {
                    orientation,
                    angular_velocity: seg_from_sensor.rotate(Vector::from_vec3(rate)),
                    acceleration: self.world_from_earth.rotate(Vector::from_vec3(free_acc)),
                };
                status |= SensorStatus::FRESH;
                // Mean angular acceleration between frames from the gyro's end-of-window rates.
                if let (Some((t0, r0)), Some(t1)) = (self.prev_rate[i], self.window[i].last_sample)
                {
                    if let Some(us) = t1.since(t0).filter(|&us| us > 0 && us < 100_000) {
                        let alpha_sensor = Vector::from_vec3(
                            (last_gyr - r0).scale(1e6 / crate::time::micros_f32(us)),
                        );
                        self.alpha[i] = seg_from_sensor.rotate(alpha_sensor).v;
                    }
                }
                if let Some(t1) = self.window[i].last_sample {
                    self.prev_rate[i] = Some((t1, last_gyr));
                }
            }
            if saturated {
                status |= SensorStatus::SATURATED;
            }
            if f.mag_disturbed() {
                status |= SensorStatus::MAG_DISTURBED;
            }
            let silent = match self.window[i].last_sample {
                Some(last) => now
                    .since(last)
                    .is_none_or(|us| us > self.cfg.sensor_timeout_us),
                None => true,
            };
            if silent || self.failed & (1 << i) != 0 {
                status |= SensorStatus::FAILED;
            }
            let state = self.last_state[i];
            frame.segments[i] = state;
            self.seg_q[i] = state.orientation.q;
            self.seg_w[i] = state.angular_velocity.v;
            self.seg_a[i] = state.acceleration.v;
            frame.sensors[i] = SensorStatus(status);
            self.window[i].clear();
        }
        if self.calibrated {
            self.body_kinetics();
        }
    }

    /// Pelvis translation and GRF&M from the frame's segment kinematics.
    fn body_kinetics(&mut self) {
        let frame = &mut self.frame;
        let (q, w, a) = (&self.seg_q, &self.seg_w, &self.seg_a);
        let dims = self.body.dims;
        let relative = kinematics::origins_from(&self.body.joint_offsets, q, Vec3::ZERO);
        let feet = kinematics::foot_points_relative(&dims, q, &relative);
        let track = match self.last_body_t {
            None => {
                self.tracker.reset(&feet);
                self.tracker.track()
            }
            Some(t0) => {
                let dt = crate::time::seconds(frame.t.since(t0).unwrap_or(0));
                self.tracker.update(&feet, a[Segment::Pelvis.index()], dt)
            }
        };
        self.last_body_t = Some(frame.t);
        let origins = relative.map(|p| p + track.position);
        let state = BodyState {
            t: frame.t,
            orientation: q,
            angular_velocity: w,
            angular_acceleration: &self.alpha,
            sensor_acceleration: a,
            origins: &origins,
            foot_contact: [track.foot_contact(0), track.foot_contact(1)],
            foot_points: feet.map(|f| f.map(|p| p + track.position)),
            point_contact: track.points,
        };
        let out = self.grf.update(&self.body, &state);
        frame.pelvis_position = Vector::from_vec3(track.position);
        frame.feet = out.feet;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::imu::RawImuSample;

    /// Fine counts so quantisation does not hide what is tested: ±3.2 rad/s, ±32 m/s².
    const SCALE: ImuScale = ImuScale {
        acc_per_count: 1e-3,
        gyr_per_count: 1e-4,
        mag_per_count: 0.01,
        mag_zero: 32768,
    };
    const FIELD: Vec3 = Vec3::new(0.0, 20.0, -44.0);

    /// Sensor 0 turns about vertical and swings about its x axis (up to 2.3 rad/s), in place.
    fn truth(t: f32) -> (Quat, Vec3) {
        let (a, da) = (0.5 * t, 0.5);
        let (b, db) = (0.6 * libm::sinf(3.0 * t), 1.8 * libm::cosf(3.0 * t));
        let q = Quat::from_axis_angle(Vec3::new(0.0, 0.0, 1.0), a)
            * Quat::from_axis_angle(Vec3::new(1.0, 0.0, 0.0), b);
        // Body rate of q_z(a)·q_x(b): ḃ about x plus ȧ about earth z seen from the sensor.
        (
            q.normalized(),
            Vec3::new(db, da * libm::sinf(b), da * libm::cosf(b)),
        )
    }

    fn counts(v: Vec3, k: f32) -> [i16; 3] {
        [v.x, v.y, v.z].map(|x| libm::roundf(x / k) as i16)
    }

    fn set(k: u64) -> SampleSet {
        let t = k as f32 * 1e-3;
        let mut raw = [RawImuSample::default(); SEGMENT_COUNT];
        for (i, r) in raw.iter_mut().enumerate() {
            let (q, w) = if i == 0 {
                truth(t)
            } else {
                (Quat::IDENTITY, Vec3::ZERO)
            };
            let c = q.conj();
            let m = c.rotate(FIELD);
            *r = RawImuSample {
                acc: counts(
                    c.rotate(Vec3::new(0.0, 0.0, STANDARD_GRAVITY)),
                    SCALE.acc_per_count,
                ),
                gyr: counts(w, SCALE.gyr_per_count),
                mag: k.is_multiple_of(10).then(|| {
                    [m.x, m.y, m.z]
                        .map(|x| (libm::roundf(x / SCALE.mag_per_count) as i32 + 32768) as u16)
                }),
            };
        }
        SampleSet {
            t_us: k * 1000,
            present: (1 << SEGMENT_COUNT) - 1,
            raw,
        }
    }

    #[test]
    fn the_schedule_moves_on_as_the_closed_form_through_gaps() {
        for rate in [240u32, 100, 7, 333, 1000] {
            let mut p = Pipeline::new(PipelineConfig {
                frame_rate_hz: rate,
                ..PipelineConfig::default()
            });
            let t0 = Instant::from_micros(12_345);
            p.t0 = Some(t0);
            p.next_due = t0;
            let (mut t, mut skipped) = (t0.micros, 0u32);
            let mut lcg = 7u32;
            for _ in 0..20_000 {
                lcg = lcg.wrapping_mul(1_664_525).wrapping_add(1_013_904_223);
                // Mostly 1 ms ticks, now and then a gap of up to 0.5 s.
                t += if lcg >> 28 == 0 {
                    u64::from(lcg >> 8) % 500_000
                } else {
                    1000
                };
                if t >= p.next_due.micros {
                    skipped += p.advance_schedule(t0, Instant::from_micros(t));
                }
                assert_eq!(p.next_due, p.frame_time(t0, p.next_frame), "rate {rate}");
                // The next frame is the first due after t.
                assert!(p.next_due.micros > t, "rate {rate} at {t}");
                assert!(
                    p.frame_time(t0, p.next_frame - 1).micros <= t,
                    "rate {rate} at {t}"
                );
            }
            assert!(skipped > 0, "rate {rate}: the gaps skipped no frame");
        }
    }

    #[test]
    fn corrections_every_few_frames_give_the_frames_of_corrections_every_frame() {
        extern crate std;
        let run = |every: u32| {
            let mut p = Pipeline::new(PipelineConfig {
                scale: SCALE,
                correction_every: every,
                ..PipelineConfig::default()
            });
            let mut frames = std::vec::Vec::new();
            for k in 0..12_000u64 {
                if let Some(f) = p.push(&set(k)) {
                    frames.push(*f);
                }
            }
            frames
        };
        let (each, every_few) = (run(1), run(PipelineConfig::default().correction_every));
        assert!(PipelineConfig::default().correction_every > 1);
        assert_eq!(each.len(), every_few.len());
        // Against the truth, and against each other.
        let rms_deg = |frames: &[SegmentFrame]| {
            let (mut sq, mut n) = (0.0f32, 0);
            for f in frames.iter().skip(240 * 5) {
                let (q, _) = truth(f.t.micros as f32 * 1e-6);
                let e = (f.segments[0].orientation.q * q.conj())
                    .angle()
                    .to_degrees();
                sq += e * e;
                n += 1;
            }
            libm::sqrtf(sq / n as f32)
        };
        let (rms_each, rms_few) = (rms_deg(&each), rms_deg(&every_few));
        let (mut worst_deg, mut worst_rate, mut worst_acc) = (0.0f32, 0.0f32, 0.0f32);
        for (a, b) in each.iter().zip(&every_few).skip(240 * 5) {
            let (sa, sb) = (a.segments[0], b.segments[0]);
            worst_deg = worst_deg.max(sa.orientation.angle_to(sb.orientation).to_degrees());
            worst_rate = worst_rate.max((sa.angular_velocity.v - sb.angular_velocity.v).norm());
            worst_acc = worst_acc.max((sa.acceleration.v - sb.acceleration.v).norm());
        }
        assert!(
            rms_few < 0.05 && rms_few < rms_each + 0.002,
            "RMS error {rms_few}° against {rms_each}° with corrections at every frame"
        );
        assert!(
            worst_deg < 0.01,
            "orientations differ by up to {worst_deg}°"
        );
        assert!(
            worst_rate < 1e-4,
            "rates differ by up to {worst_rate} rad/s"
        );
        assert!(
            worst_acc < 1e-3,
            "free accelerations differ by up to {worst_acc} m/s²"
        );
    }

    #[test]
    fn frames_carry_the_strapdown_fused_orientation_rate_and_free_acceleration() {
        let mut p = Pipeline::new(PipelineConfig {
            scale: SCALE,
            ..PipelineConfig::default()
        });
        let (mut frames, mut sq_err, mut sq_acc, mut worst_rate, mut n) =
            (0, 0.0f32, 0.0f32, 0.0f32, 0);
        for k in 0..20_000u64 {
            let Some(f) = p.push(&set(k)) else { continue };
            frames += 1;
            let t = f.t.micros as f32 * 1e-6;
            if t < 5.0 {
                continue;
            }
            let s = f.segments[0];
            let (q, w) = truth(t);
            let e = (s.orientation.q * q.conj()).angle().to_degrees();
            sq_err += e * e;
            // The frame's rate is the mean over its ≈ 4 ms: within the rate change over 2 ms.
            worst_rate = worst_rate.max((s.angular_velocity.v - w).norm());
            // Rotating in place: no free acceleration, though the sensor turns ≈ 0.5° per frame.
            sq_acc += s.acceleration.v.norm_squared();
            n += 1;
        }
        assert_eq!(frames, 4800);
        let rms = libm::sqrtf(sq_err / n as f32);
        assert!(rms < 0.2, "orientation RMS {rms}°");
        assert!(worst_rate < 0.02, "rate off by up to {worst_rate} rad/s");
        let acc = libm::sqrtf(sq_acc / n as f32);
        assert!(acc < 0.01, "free acceleration RMS {acc} m/s²");
        assert_eq!(p.counters().sensor_errors, [0; SEGMENT_COUNT]);
    }
}
