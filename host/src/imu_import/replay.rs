//! Raw IMU samples through the hub's own fusion: each sensor's accelerometer, gyroscope and
//! (where present) magnetometer samples are quantized to the hub's counts and pushed, tick by
//! tick at the recording's own rate, through stride-core's [`Pipeline`] — the code the
//! firmware runs — and each sensor's orientation is read from its filter at every frame. The
//! result is an orientation source like any other ([`super::orientations`]).
//!
//! - **Rate.** Ticks at the samples' own times (any rate from 50 Hz, the filter's longest step
//!   being 0.1 s); frames at the hub's 240 Hz or, for slower sensors, at the sensor rate; the
//!   filters' corrections at about 20 Hz as on the hub. Sensors on different time bases are
//!   resampled (linearly) onto the fastest one's times over the span all cover.
//! - **Counts.** The hub's scales ([`ImuScale::ICM42688_MMC5983`]: ±16 g, ±2000 °/s): a sample
//!   beyond them sits at the rail and is flagged saturated, as on the hub, and counted.
//!   Magnetometer samples in a source's own unit are scaled to a 50 µT field (the filter uses
//!   their direction and relative magnitude only).
//! - **Start.** A filter starts at its first orientation (one sample's gravity and field; a 6D
//!   one waits 20 samples for a magnetometer that may come later): frames before every sensor
//!   has one carry none and are left out, and counted.
//! - **Orientation.** The filter's estimate, sensor → the fusion's earth frame (ENU, z up):
//!   with a magnetometer the heading is magnetic, without it each sensor has a heading of its
//!   own (the calibration pose relates them).

use std::fmt::Write as _;
use stride_core::body::SEGMENT_COUNT;
use stride_core::imu::{ImuScale, RawImuSample, SampleSet, STANDARD_GRAVITY_F64};
use stride_core::pipeline::{Pipeline, PipelineConfig};
use stride_core::protocol::SensorStatus;
use stride_lab::formats::imu::ImuSeries;

/// The field a magnetometer of unknown unit is scaled to, µT.
const FIELD_UT: f64 = 50.0;
/// The hub's filter correction rate, Hz ([`PipelineConfig::correction_every`] at 240 Hz).
const CORRECTION_HZ: f64 = 20.0;
/// The slowest sensor rate the replay takes, Hz (the filter's `max_dt` is 0.1 s; at 50 Hz a
/// step is a fifth of it).
pub const MIN_RATE_HZ: f64 = 50.0;

/// What stops a replay.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum ReplayError {
    /// More sensors than the hub has filters.
    #[error("{0} sensors: the hub fuses at most {SEGMENT_COUNT}")]
    TooMany(usize),
    /// A sensor without accelerometer or gyroscope samples.
    #[error(
        "sensor {sensor}: no {missing} samples: the hub's fusion needs accelerometer and gyroscope"
    )]
    Channels {
        sensor: String,
        missing: &'static str,
    },
    /// A sensor slower than the fusion takes.
    #[error(
        "sensor {sensor}: {rate_hz:.1} Hz is below the {MIN_RATE_HZ} Hz the hub's fusion takes"
    )]
    Rate { sensor: String, rate_hz: f64 },
    /// A sensor whose channels do not have one sample per time.
    #[error("sensor {sensor}: its channels do not have one sample for each of its {times} times")]
    Lengths { sensor: String, times: usize },
    /// The sensors do not overlap in time.
    #[error("the sensors' recordings do not overlap in time")]
    NoOverlap,
}

/// The replay's result: each sensor's series at the frame times, with the hub's orientation.
#[derive(Clone, Debug)]
pub struct Fused {
    /// In the order given, at the frame times: `orientation` the hub's (sensor → ENU earth),
    /// `gyr` its bias-corrected mean rate over the frame, `acc` the specific force from its
    /// free acceleration, `mag` the sample.
    pub series: Vec<ImuSeries>,
    pub frame_rate_hz: f64,
    /// Sample sets pushed, frames out, samples at a rail.
    pub ticks: usize,
    pub saturated: usize,
    /// How it was run, said with the import.
    pub notes: Vec<String>,
}

/// `v` at time `t` on `times` (linear; clamped at the ends).
fn at(times: &[f64], v: &[[f64; 3]], t: f64) -> [f64; 3] {
    let k = times.partition_point(|&x| x <= t);
    if k == 0 {
        return v[0];
    }
    if k >= times.len() {
        return v[v.len() - 1];
    }
    let (t0, t1) = (times[k - 1], times[k]);
    let f = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    std::array::from_fn(|i| v[k - 1][i] + f * (v[k][i] - v[k - 1][i]))
}

fn counts(v: [f64; 3], per_count: f32, saturated: &mut bool) -> [i16; 3] {
    v.map(|x| {
        let c = (x / f64::from(per_count)).round();
        if !(-32767.0..=32766.0).contains(&c) {
            *saturated = true;
        }
        // A NaN is no measurement: it goes to zero and is counted as saturated above.
        if c.is_nan() {
            0
        } else {
            c.clamp(-32767.0, 32767.0) as i16
        }
    })
}

fn median_norm(v: &[[f64; 3]]) -> f64 {
    let mut n: Vec<f64> = v
        .iter()
        .map(|a| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt())
        .filter(|x| x.is_finite())
        .collect();
    if n.is_empty() {
        return 0.0;
    }
    n.sort_by(f64::total_cmp);
    n[n.len() / 2]
}

/// Replays every sensor's raw samples through the hub's pipeline (one filter per sensor, in
/// the order given) and returns each sensor's series at the frame times with the hub's
/// orientation estimate.
pub fn fuse(series: &[ImuSeries]) -> Result<Fused, ReplayError> {
    if series.len() > SEGMENT_COUNT {
        return Err(ReplayError::TooMany(series.len()));
    }
    for s in series {
        let missing = match (&s.acc, &s.gyr) {
            (None, _) => Some("accelerometer"),
            (_, None) => Some("gyroscope"),
            _ => None,
        };
        if let Some(missing) = missing {
            return Err(ReplayError::Channels {
                sensor: s.sensor.clone(),
                missing,
            });
        }
        let n = s.time_s.len();
        let lengths = [
            s.acc.as_ref().map(Vec::len),
            s.gyr.as_ref().map(Vec::len),
            s.mag.as_ref().map(Vec::len),
        ];
        if lengths.iter().flatten().any(|&l| l != n) {
            return Err(ReplayError::Lengths {
                sensor: s.sensor.clone(),
                times: n,
            });
        }
        let rate = s.measured_rate();
        // A rounding of the time stamps is no slower rate.
        let fast_enough = rate >= MIN_RATE_HZ * (1.0 - 1e-6);
        if !fast_enough {
            return Err(ReplayError::Rate {
                sensor: s.sensor.clone(),
                rate_hz: rate,
            });
        }
    }
    let mut notes = Vec::new();
    // The ticks: the fastest sensor's times over the span every sensor covers.
    let start = series
        .iter()
        .map(|s| s.time_s[0])
        .fold(f64::NEG_INFINITY, f64::max);
    let end = series
        .iter()
        .map(|s| s.time_s[s.time_s.len() - 1])
        .fold(f64::INFINITY, f64::min);
    let overlap = end > start;
    if series.is_empty() || !overlap {
        return Err(ReplayError::NoOverlap);
    }
    let fastest = series
        .iter()
        .max_by(|a, b| a.measured_rate().total_cmp(&b.measured_rate()))
        .expect("not empty");
    let ticks: Vec<f64> = fastest
        .time_s
        .iter()
        .copied()
        .filter(|t| (start..=end).contains(t))
        .collect();
    let same_clock = series.iter().all(|s| s.time_s == fastest.time_s);
    if !same_clock {
        notes.push(format!(
            "the sensors' time bases differ: resampled (linearly) onto {}'s {} samples over {start:.3}–{end:.3} s",
            fastest.sensor,
            ticks.len()
        ));
    }
    let rate = fastest.measured_rate();
    let frame_rate = rate.min(240.0).floor().max(1.0);
    let cfg = PipelineConfig {
        frame_rate_hz: frame_rate as u32,
        correction_every: (frame_rate / CORRECTION_HZ).round().max(1.0) as u32,
        ..PipelineConfig::default()
    };
    let scale: ImuScale = cfg.scale;
    let mag_scale: Vec<Option<f64>> = series
        .iter()
        .map(|s| {
            s.mag.as_ref().and_then(|m| match median_norm(m) {
                n if n > 0.0 => Some(FIELD_UT / n),
                _ => None,
            })
        })
        .collect();
    let mut pipeline = Pipeline::new(cfg);
    let mut out: Vec<ImuSeries> = series
        .iter()
        .map(|s| {
            let mut o = ImuSeries::new(&s.path, s.sensor.clone());
            o.rate_hz = frame_rate;
            o.left_axis = s.left_axis;
            o.notes = s.notes.clone();
            o.orientation = Some(Vec::new());
            o.acc = Some(Vec::new());
            o.gyr = Some(Vec::new());
            o.mag = s.mag.as_ref().map(|_| Vec::new());
            o
        })
        .collect();
    let mut saturated = 0usize;
    let (mut started, mut skipped) = ([false; SEGMENT_COUNT], 0usize);
    let mut set = SampleSet {
        t_us: 0,
        present: 0,
        raw: [RawImuSample::default(); SEGMENT_COUNT],
    };
    for &t in &ticks {
        // Hub time from the first tick, µs (the hub's clock starts at its own zero).
        set.t_us = ((t - ticks[0]) * 1e6).round() as u64;
        set.present = 0;
        let mut mags: Vec<Option<[f64; 3]>> = Vec::with_capacity(series.len());
        for (i, s) in series.iter().enumerate() {
            let acc = at(&s.time_s, s.acc.as_deref().unwrap_or_default(), t);
            let gyr = at(&s.time_s, s.gyr.as_deref().unwrap_or_default(), t);
            let mag = s.mag.as_deref().map(|m| at(&s.time_s, m, t));
            let mut sat = false;
            set.raw[i] = RawImuSample {
                acc: counts(acc, scale.acc_per_count, &mut sat),
                gyr: counts(gyr, scale.gyr_per_count, &mut sat),
                mag: mag.zip(mag_scale[i]).map(|(m, k)| {
                    m.map(|v| {
                        let c = (v * k / f64::from(scale.mag_per_count)).round()
                            + f64::from(scale.mag_zero);
                        c.clamp(0.0, 65535.0) as u16
                    })
                }),
            };
            saturated += usize::from(sat);
            set.present |= 1 << i;
            mags.push(mag);
        }
        let Some(frame) = pipeline.push(&set) else {
            continue;
        };
        // A filter starts once it has its first orientation (a 6D one waits 20 samples for a
        // magnetometer that may come late); until every sensor has one the frame carries none.
        if !(0..series.len()).all(|i| frame.sensors[i].has(SensorStatus::FRESH) || started[i]) {
            skipped += 1;
            continue;
        }
        for (i, s) in started.iter_mut().enumerate().take(series.len()) {
            *s |= frame.sensors[i].has(SensorStatus::FRESH);
        }
        // Before calibration the frame carries each sensor as it is: orientation sensor →
        // earth, the frame's mean bias-corrected rate in the sensor frame, the free
        // acceleration in the earth frame.
        for (i, o) in out.iter_mut().enumerate() {
            let st = &frame.segments[i];
            let q = st.orientation.q;
            let q64 = [q.w, q.x, q.y, q.z].map(f64::from);
            let r = nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                q64[0], q64[1], q64[2], q64[3],
            ));
            let free = st.acceleration.v;
            let f = r.inverse()
                * nalgebra::Vector3::new(
                    f64::from(free.x),
                    f64::from(free.y),
                    f64::from(free.z) + STANDARD_GRAVITY_F64,
                );
            let w = st.angular_velocity.v;
            o.time_s.push(t);
            if let Some(v) = o.orientation.as_mut() {
                v.push(q64);
            }
            if let Some(v) = o.acc.as_mut() {
                v.push([f.x, f.y, f.z]);
            }
            if let Some(v) = o.gyr.as_mut() {
                v.push([w.x, w.y, w.z].map(f64::from));
            }
            if let (Some(v), Some(m)) = (o.mag.as_mut(), mags[i]) {
                v.push(m);
            }
        }
    }
    let mut how = format!(
        "fused by the hub's filter (stride-core), {} ticks at {rate:.1} Hz, frames at {frame_rate:.0} Hz, corrections every {} frames",
        ticks.len(),
        cfg.correction_every
    );
    let with_mag = mag_scale.iter().filter(|m| m.is_some()).count();
    let _ = write!(
        how,
        "; {with_mag} of {} sensors with a magnetometer (9D), the rest 6D (a heading of their own)",
        series.len()
    );
    notes.push(how);
    if skipped > 0 {
        notes.push(format!(
            "{skipped} frame(s) before every filter had its first orientation left out"
        ));
    }
    if saturated > 0 {
        notes.push(format!(
            "{saturated} sample(s) beyond the hub's ±16 g / ±2000 °/s: at the rail, flagged saturated"
        ));
    }
    Ok(Fused {
        series: out,
        frame_rate_hz: frame_rate,
        ticks: ticks.len(),
        saturated,
        notes,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::{UnitQuaternion, Vector3};
    use std::path::Path;

    /// A sensor turning about its z axis at `w` rad/s with gravity along +z, sampled at `rate`.
    fn turning(rate: f64, w: f64, seconds: f64) -> ImuSeries {
        let mut s = ImuSeries::new(Path::new("t"), format!("{rate} Hz"));
        s.rate_hz = rate;
        let n = (seconds * rate) as usize;
        s.time_s = (0..n).map(|k| 3.0 + k as f64 / rate).collect();
        s.acc = Some(vec![[0.0, 0.0, 9.80665]; n]);
        // At rest for the first second, so the filter starts level and still.
        s.gyr = Some(
            s.time_s
                .iter()
                .map(|t| [0.0, 0.0, if *t < 4.0 { 0.0 } else { w }])
                .collect(),
        );
        s
    }

    #[test]
    fn any_rate_from_50_hz_turns_the_hubs_filter_as_the_samples_do() {
        for rate in [50.0, 100.0, 148.0, 1000.0, 2000.0] {
            let f = fuse(&[turning(rate, 1.0, 3.0)]).expect("fuses");
            let s = &f.series[0];
            assert!(f.frame_rate_hz <= 240.0 && f.frame_rate_hz <= rate);
            let q = s.orientation.as_ref().unwrap();
            let k = s.time_s.len() - 1;
            let at = |k: usize| {
                UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
                    q[k][0], q[k][1], q[k][2], q[k][3],
                ))
            };
            // From the end of the rest to the last frame the sensor turned by ω·Δt about z.
            let k0 = s.time_s.partition_point(|t| *t < 4.0 + 0.1);
            let turned = at(k0).inverse() * at(k);
            let expected = 1.0 * (s.time_s[k] - s.time_s[k0]);
            let axis = turned
                .axis()
                .map(|a| a.into_inner())
                .unwrap_or(Vector3::z());
            assert!(
                (turned.angle() - expected).abs() < 0.01 && axis.z > 0.999,
                "{rate} Hz: turned {} about {axis:?}, expected {expected}",
                turned.angle()
            );
            // Level throughout: z stays up.
            let up = at(k) * Vector3::z();
            assert!(up.z > 0.9999, "{rate} Hz: tilted {up:?}");
        }
    }

    #[test]
    fn what_the_fusion_cannot_take_is_said() {
        let e = fuse(&[turning(40.0, 1.0, 2.0)]).unwrap_err().to_string();
        assert!(e.contains("40.0 Hz is below"), "{e}");
        let mut s = turning(100.0, 1.0, 2.0);
        s.gyr = None;
        let e = fuse(&[s]).unwrap_err().to_string();
        assert!(e.contains("no gyroscope"), "{e}");
        let mut late = turning(100.0, 1.0, 2.0);
        late.time_s.iter_mut().for_each(|t| *t += 10.0);
        let e = fuse(&[turning(100.0, 1.0, 2.0), late])
            .unwrap_err()
            .to_string();
        assert!(e.contains("do not overlap"), "{e}");
    }

    #[test]
    fn sensors_on_different_clocks_are_resampled_and_rails_counted() {
        let mut fast = turning(200.0, 1.0, 3.0);
        fast.acc.as_mut().unwrap()[250] = [0.0, 0.0, 400.0];
        let f = fuse(&[fast, turning(100.0, 1.0, 3.0)]).expect("fuses");
        assert_eq!(f.saturated, 1);
        let notes = f.notes.join("; ");
        assert!(notes.contains("resampled"), "{notes}");
        assert!(notes.contains("at the rail"), "{notes}");
        assert_eq!(f.series[0].time_s, f.series[1].time_s);
    }
}
