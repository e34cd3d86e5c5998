//! Sources that bring their own orientation estimate (Xsens MT exports, OpenSense orientation
//! files) join the chain after the hub's fusion: their orientations, sampled on one frame
//! clock, become the calibrated segment frames the hub would send.
//!
//! - **World.** The sources' global frame (`global_up` up, heading arbitrary: an Xsens
//!   global frame points north) becomes stride's world — X forward, Y up, Z = X × Y — with
//!   forward the heading axis of the heading sensor (OpenSense's base IMU and its
//!   `base_heading_axis`) in the calibration pose, levelled.
//! - **Calibration.** As the hub's N-pose: over the first `calibrate_s` seconds each segment
//!   stands aligned with the world, so a sensor's mount is the inverse of its mean orientation
//!   there (`R_seg(t) = R_sensor(t)·R_sensor(cal)ᵀ`).
//! - **Rates and accelerations.** Angular velocity in the segment frame from the gyroscope
//!   where the source has one, else from the orientations (central differences); the sensor's
//!   linear acceleration in the world with gravity taken out (`R·f − g`).
//! - **Reduced sets.** A segment without a sensor moves with its nearest sensed parent (its
//!   orientation, rates and acceleration), its status says it has no sensor, and the
//!   recording's `sensors_present` leaves it out.
//! - **Time.** Frames run at the fastest sensor's rate over the span every sensor covers
//!   (files of unequal length are cut to it, and the notes say by how much); each sensor is
//!   interpolated there (orientations by slerp).

use super::error::ImportError;
use super::sensors::Placed;
use nalgebra::{Matrix3, UnitQuaternion, Vector3, Vector4};
use stride_core::body::{Segment, SEGMENT_COUNT};
use stride_core::imu::STANDARD_GRAVITY_F64;
use stride_core::math::{Quat, Rotation, Vector};
use stride_core::protocol::{FootLoad, FrameFlags, SegmentFrame, SegmentState, SensorStatus};
use stride_core::time::Instant;
use stride_lab::formats::imu::ImuSeries;

/// The sensor axis that points the way the subject faces in the calibration pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Heading {
    pub segment: Segment,
    /// 0 x, 1 y, 2 z of that segment's sensor.
    pub axis: usize,
    pub sign: f64,
}

/// How to import.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ImportOptions {
    /// The calibration pose (an N-pose, standing still): the first this many seconds.
    pub calibrate_s: f64,
    pub heading: Heading,
    /// Up in the sources' global frame (Xsens: +Z).
    pub global_up: [f64; 3],
    /// The source time that is the recording's zero (default: the first sample every sensor
    /// has). A fused source's frames start after the fusion's start-up, on its clock.
    pub origin_s: Option<f64>,
    /// Whether the sensors share one global heading (a magnetometer's north: Xsens, 9D
    /// fusion), or each has its own (6D fusion), to be found from the gait
    /// ([`super::heading`]).
    pub common_heading: bool,
}

/// The import's frames.
#[derive(Clone, Debug)]
pub struct ImportedImus {
    pub frames: Vec<SegmentFrame>,
    pub rate_hz: f64,
    /// Bit per segment with a sensor of its own.
    pub sensed: u32,
    /// What was assumed or cut, said with the import.
    pub notes: Vec<String>,
    /// What looks wrong in the sensors' placement ([`super::plausibility`]).
    pub warnings: Vec<String>,
}

type Q = UnitQuaternion<f64>;

fn unit(q: [f64; 4]) -> Q {
    Q::from_quaternion(nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]))
}

/// The mean of rotations (sign-aligned quaternion sum, normalised).
fn mean(qs: &[Q]) -> Q {
    let first = qs[0].coords;
    let sum: Vector4<f64> = qs
        .iter()
        .map(|q| {
            if q.coords.dot(&first) < 0.0 {
                -q.coords
            } else {
                q.coords
            }
        })
        .sum();
    Q::from_quaternion(nalgebra::Quaternion::from(sum))
}

/// One sensor sampled on the frame clock.
struct Resampled {
    orientation: Vec<Q>,
    acc: Option<Vec<Vector3<f64>>>,
    gyr: Option<Vec<Vector3<f64>>>,
}

/// `p.series` at `times` (within its span): orientations by slerp, the rest linearly.
fn resample(p: &Placed, times: &[f64]) -> Result<Resampled, ImportError> {
    let s = &p.series;
    let Some(q) = &s.orientation else {
        return Err(ImportError::Sensor {
            sensor: s.sensor.clone(),
            segment: p.segment.name(),
            message: format!(
                "{}: no orientation columns (a source of raw acc and gyro goes through the hub's fusion first: imu_import::replay)",
                s.path.display()
            ),
        });
    };
    let t = &s.time_s;
    let mut k = 0usize;
    let mut at = Vec::with_capacity(times.len());
    for &x in times {
        while k + 2 < t.len() && t[k + 1] < x {
            k += 1;
        }
        let u = ((x - t[k]) / (t[k + 1] - t[k])).clamp(0.0, 1.0);
        at.push((k, u));
    }
    let lin = |v: &Vec<[f64; 3]>| -> Vec<Vector3<f64>> {
        at.iter()
            .map(|&(k, u)| Vector3::from(v[k]) * (1.0 - u) + Vector3::from(v[k + 1]) * u)
            .collect()
    };
    Ok(Resampled {
        orientation: at
            .iter()
            .map(|&(k, u)| {
                let (a, b) = (unit(q[k]), unit(q[k + 1]));
                a.try_slerp(&b, u, 1e-9).unwrap_or(a)
            })
            .collect(),
        acc: s.acc.as_ref().map(lin),
        gyr: s.gyr.as_ref().map(lin),
    })
}

/// The acceleration fit's quality (0–1) from which it gives a sensor's heading; below it a leg
/// sensor's flexion axis does. On OpenSense's walk (6D fusion of its accelerometers, headings
/// checked against Xsens' magnetic ones): trunk 0.93 and thighs 0.69–0.80, within 2–11°;
/// shanks 0.13–0.21 and feet 0.40–0.57, 60–180° off, where the flexion axis is within 9–11°.
const ACC_FIT_MIN: f64 = 0.6;

/// Segments from the root: 0 for the pelvis.
fn depth(s: Segment) -> usize {
    std::iter::successors(Some(s), |s| s.parent()).count() - 1
}

/// Each sensor's turn about up onto the heading sensor's global frame, found from the gait
/// ([`super::heading`]), with what was found.
#[allow(clippy::too_many_arguments)]
fn gait_headings(
    placed: &[Placed],
    sampled: &[Resampled],
    h: usize,
    cal: &[usize],
    n: usize,
    rate: f64,
    world_from_global: Q,
    opts: &ImportOptions,
) -> Result<(Vec<Q>, Vec<String>), ImportError> {
    use super::heading::{flexion_heading, relative_heading};
    let up = Vector3::from(opts.global_up).normalize();
    let motion = cal.last().map_or(0, |k| k + 1)..n;
    let about_up = |psi: f64| Q::from_axis_angle(&nalgebra::Unit::new_normalize(up), psi);
    let name = |i: usize| {
        format!(
            "sensor {} ({})",
            placed[i].series.sensor,
            placed[i].segment.name()
        )
    };
    let acc_of = |i: usize| -> Result<&Vec<Vector3<f64>>, ImportError> {
        sampled[i].acc.as_ref().ok_or_else(|| {
            ImportError::Heading(format!(
                "{} has no heading in common with the others and no accelerometer to find it from the gait",
                name(i)
            ))
        })
    };
    let mut turns: Vec<Option<Q>> = vec![None; sampled.len()];
    turns[h] = Some(Q::identity());
    let mut notes = Vec::new();
    // The world's right in the heading sensor's global frame.
    let lateral = world_from_global.inverse() * Vector3::z();
    let cal_mean = |i: usize| {
        mean(
            &cal.iter()
                .map(|&k| sampled[i].orientation[k])
                .collect::<Vec<_>>(),
        )
    };
    // A segment's lateral rate in the world under a turn.
    let lateral_rate = |i: usize, turn: &Q| -> Option<Vec<f64>> {
        let g = sampled[i].gyr.as_ref()?;
        Some(
            motion
                .clone()
                .map(|k| (world_from_global * turn * sampled[i].orientation[k] * g[k]).z)
                .collect(),
        )
    };
    // Parents first: the pelvis' children, then theirs.
    let mut order: Vec<usize> = (0..placed.len()).filter(|&i| i != h).collect();
    order.sort_by_key(|&i| depth(placed[i].segment));
    for i in order {
        let acc_fit = relative_heading(
            (&sampled[i].orientation, acc_of(i)?),
            (&sampled[h].orientation, acc_of(h)?),
            opts.global_up,
            motion.clone(),
            rate,
        );
        let seg = placed[i].segment;
        // A thigh, shank or foot swings about a lateral flexion axis in walking.
        let leg = seg.is_leg();
        let series = ImuSeries {
            orientation: Some(
                sampled[i]
                    .orientation
                    .iter()
                    .map(|q| [q.w, q.i, q.j, q.k])
                    .collect(),
            ),
            gyr: sampled[i]
                .gyr
                .as_ref()
                .map(|g| g.iter().map(|w| [w.x, w.y, w.z]).collect()),
            ..ImuSeries::new(&placed[i].series.path, placed[i].series.sensor.clone())
        };
        let flex = leg
            .then(|| super::functional::flexion_axis_of(&series).ok())
            .flatten()
            .and_then(|j| flexion_heading(j, &cal_mean(i), lateral, opts.global_up));
        // The leg parent already turned, if any.
        let parent = seg
            .parent()
            .and_then(|p| placed.iter().position(|q| q.segment == p))
            .filter(|&p| p != h && turns[p].is_some());
        // The acceleration fit where it holds (the trunk, the thighs), else the flexion axis.
        let by_acc = |(a, f): (f64, f64)| {
            (
                a,
                format!(
                    "its horizontal acceleration onto the {}'s (fit {f:.2})",
                    opts.heading.segment.name()
                ),
            )
        };
        let (psi, how) = match (acc_fit, flex) {
            (Some(fit), None) => by_acc(fit),
            (Some(fit), Some(_)) if fit.1 >= ACC_FIT_MIN => by_acc(fit),
            (fit, Some(two)) => {
                let by_parent = parent.and_then(|p| {
                    let pr = lateral_rate(p, turns[p].as_ref()?)?;
                    let shift = (super::functional::COUPLING_LAG_S * rate).round() as usize;
                    let rhos: Vec<f64> = two
                        .iter()
                        .map(|&psi| {
                            lateral_rate(i, &about_up(psi)).map_or(f64::NAN, |r| {
                                super::functional::coupling(&pr, &r, shift)
                            })
                        })
                        .collect();
                    let k = usize::from(rhos[1] > rhos[0]);
                    rhos[k].is_finite().then(|| {
                        (
                            two[k],
                            format!(
                                "its flexion axis lateral, the half turn that swings with the {} (ρ {:.2})",
                                placed[p].segment.name(),
                                rhos[k]
                            ),
                        )
                    })
                });
                match (by_parent, fit) {
                    (Some(found), _) => found,
                    (None, Some((a, f))) => {
                        let near = |x: f64| {
                            (x - a + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
                                - std::f64::consts::PI
                        };
                        let k = usize::from(near(two[1]).abs() < near(two[0]).abs());
                        (
                            two[k],
                            format!(
                                "its flexion axis lateral, the half turn nearest the acceleration fit ({:+.0}°, fit {f:.2})",
                                a.to_degrees()
                            ),
                        )
                    }
                    (None, None) => {
                        return Err(ImportError::Heading(format!(
                            "{}: its flexion axis gives its heading only up to a half turn, and nothing tells which",
                            name(i)
                        )))
                    }
                }
            }
            (None, None) => {
                return Err(ImportError::Heading(format!(
                    "{}: no horizontal motion after the calibration to find its heading from",
                    name(i)
                )))
            }
        };
        turns[i] = Some(about_up(psi));
        notes.push(format!(
            "{}: heading from the gait, {:+.1}° from the {} sensor's: {how}",
            name(i),
            psi.to_degrees(),
            opts.heading.segment.name()
        ));
    }
    Ok((
        turns
            .into_iter()
            .map(|t| t.unwrap_or_else(Q::identity))
            .collect(),
        notes,
    ))
}

/// The frames of the sensors `placed` (one per segment at most).
pub fn frames_from_orientations(
    placed: &[Placed],
    opts: &ImportOptions,
) -> Result<ImportedImus, ImportError> {
    let mut notes = Vec::new();
    let mut by_segment: [Option<usize>; SEGMENT_COUNT] = [None; SEGMENT_COUNT];
    for (i, p) in placed.iter().enumerate() {
        if let Some(j) = by_segment[p.segment.index()] {
            return Err(ImportError::Mapping(format!(
                "sensors {} and {} are both on the {}",
                placed[j].series.sensor,
                p.series.sensor,
                p.segment.name()
            )));
        }
        by_segment[p.segment.index()] = Some(i);
    }
    if by_segment[Segment::Pelvis.index()].is_none() {
        return Err(ImportError::Mapping(
            "no sensor on the pelvis: the import needs one (the root every other segment hangs from)"
                .into(),
        ));
    }
    let Some(h) = by_segment[opts.heading.segment.index()] else {
        return Err(ImportError::Heading(format!(
            "the heading sensor is on the {}, which has no sensor",
            opts.heading.segment.name()
        )));
    };
    // The span every sensor covers, at the fastest rate.
    let first = placed
        .iter()
        .map(|p| p.series.time_s[0])
        .fold(f64::NEG_INFINITY, f64::max);
    let last = placed
        .iter()
        .map(|p| *p.series.time_s.last().unwrap_or(&f64::NAN))
        .fold(f64::INFINITY, f64::min);
    let rate = placed
        .iter()
        .map(|p| p.series.rate_hz)
        .fold(0.0f64, f64::max);
    let long_enough = (last - first).partial_cmp(&(opts.calibrate_s + 1.0));
    if !matches!(
        long_enough,
        Some(std::cmp::Ordering::Greater | std::cmp::Ordering::Equal)
    ) || rate.partial_cmp(&0.0) != Some(std::cmp::Ordering::Greater)
    {
        let spans: Vec<String> = placed
            .iter()
            .map(|p| {
                format!(
                    "{} {:.2}–{:.2} s",
                    p.series.sensor,
                    p.series.time_s[0],
                    p.series.time_s.last().copied().unwrap_or(f64::NAN)
                )
            })
            .collect();
        return Err(ImportError::NoOverlap(format!(
            "they share {:.2}–{:.2} s, less than the {:.1} s calibration and a second of motion ({})",
            first,
            last,
            opts.calibrate_s,
            spans.join(", ")
        )));
    }
    let period = 1.0 / rate;
    let n = ((last - first) / period + 1e-6).floor() as usize + 1;
    let times: Vec<f64> = (0..n).map(|k| first + k as f64 * period).collect();
    for p in placed {
        let s = &p.series;
        let cut = s
            .time_s
            .iter()
            .filter(|&&t| t < first - 1e-9 || t > last + 1e-9)
            .count();
        if cut > 0 {
            notes.push(format!(
                "sensor {} ({}): {cut} samples outside the span every sensor covers ({first:.2}–{last:.2} s) left out",
                s.sensor,
                p.segment.name()
            ));
        }
    }
    let sampled: Vec<Resampled> = placed
        .iter()
        .map(|p| resample(p, &times))
        .collect::<Result<_, _>>()?;
    let cal: Vec<usize> = (0..n)
        .filter(|&k| times[k] - first <= opts.calibrate_s)
        .collect();
    let origin = opts.origin_s.filter(|o| *o <= first).unwrap_or(first);

    // World from the sources' global frame: heading from the heading sensor, levelled.
    let up = Vector3::from(opts.global_up).normalize();
    let base = mean(
        &cal.iter()
            .map(|&k| sampled[h].orientation[k])
            .collect::<Vec<_>>(),
    );
    let mut axis = Vector3::zeros();
    axis[opts.heading.axis] = opts.heading.sign;
    let facing = base * axis;
    let forward = (facing - up * up.dot(&facing))
        .try_normalize(1e-3)
        .ok_or_else(|| {
            ImportError::Heading(format!(
                "the heading axis of the {} sensor points within 3° of vertical in the calibration pose: it cannot say which way the subject faces",
                opts.heading.segment.name()
            ))
        })?;
    let right = forward.cross(&up);
    let world_from_global = Q::from_rotation_matrix(&nalgebra::Rotation3::from_matrix_unchecked(
        Matrix3::from_rows(&[forward.transpose(), up.transpose(), right.transpose()]),
    ));
    // Sensors without a common heading: each turned onto the heading sensor's by the gait.
    let turns = if opts.common_heading {
        vec![Q::identity(); sampled.len()]
    } else {
        let (turns, found) =
            gait_headings(placed, &sampled, h, &cal, n, rate, world_from_global, opts)?;
        notes.extend(found);
        turns
    };
    // Each sensor's mount: the segment stands aligned with the world in the calibration pose.
    let world: Vec<Vec<Q>> = sampled
        .iter()
        .zip(&turns)
        .map(|(r, turn)| {
            r.orientation
                .iter()
                .map(|q| world_from_global * turn * q)
                .collect()
        })
        .collect();
    let mounts: Vec<Q> = world
        .iter()
        .map(|w| mean(&cal.iter().map(|&k| w[k]).collect::<Vec<_>>()).inverse())
        .collect();
    let g = Vector3::new(0.0, STANDARD_GRAVITY_F64, 0.0);
    let mut sensed = 0u32;
    for (s, slot) in by_segment.iter().enumerate() {
        if slot.is_some() {
            sensed |= 1 << s;
        }
    }
    let unsensed: Vec<&str> = Segment::ALL
        .iter()
        .filter(|s| by_segment[s.index()].is_none())
        .map(|s| s.name())
        .collect();
    if !unsensed.is_empty() {
        notes.push(format!(
            "no sensor on {}: each moves with its nearest sensed parent",
            unsensed.join(", ")
        ));
    }
    for (p, r) in placed.iter().zip(&sampled) {
        notes.push(format!(
            "sensor {} → {}: angular velocity from {}, {}",
            p.series.sensor,
            p.segment.name(),
            if r.gyr.is_some() {
                "its gyroscope"
            } else {
                "its orientations (no gyroscope in the source)"
            },
            if r.acc.is_some() {
                "acceleration from its accelerometer"
            } else {
                "no accelerometer (acceleration left zero)"
            }
        ));
    }
    let mut frames = Vec::with_capacity(n);
    for k in 0..n {
        let mut f = SegmentFrame {
            t: Instant::from_micros(((times[k] - origin) * 1e6).round() as u64),
            flags: FrameFlags(FrameFlags::CALIBRATED),
            feet: [FootLoad::default(); 2],
            pelvis_position: Vector::new(f32::NAN, f32::NAN, f32::NAN),
            ..Default::default()
        };
        for seg in Segment::ALL {
            // The segment's own sensor, else its nearest sensed parent's.
            let mut source = seg;
            while by_segment[source.index()].is_none() {
                source = source.parent().unwrap_or(Segment::Pelvis);
            }
            let i = by_segment[source.index()].unwrap_or(0);
            let q = world[i][k] * mounts[i];
            let w = match &sampled[i].gyr {
                Some(gyr) => mounts[i].inverse() * gyr[k],
                None => {
                    let (a, b) = (k.saturating_sub(1), (k + 1).min(n - 1));
                    let qa = world[i][a] * mounts[i];
                    let qb = world[i][b] * mounts[i];
                    (qa.inverse() * qb).scaled_axis() / ((b - a).max(1) as f64 * period)
                }
            };
            let acc = sampled[i]
                .acc
                .as_ref()
                .map_or(Vector3::zeros(), |a| world[i][k] * a[k] - g);
            f.segments[seg.index()] = SegmentState {
                orientation: Rotation::from_quat(Quat::new(
                    q.w as f32, q.i as f32, q.j as f32, q.k as f32,
                )),
                angular_velocity: Vector::new(w.x as f32, w.y as f32, w.z as f32),
                acceleration: Vector::new(acc.x as f32, acc.y as f32, acc.z as f32),
            };
            f.sensors[seg.index()] = SensorStatus(if source == seg {
                SensorStatus::FRESH
            } else {
                SensorStatus::FAILED
            });
        }
        frames.push(f);
    }
    notes.push(format!(
        "world: forward the {} sensor's {}{} axis in the calibration pose (the first {:.1} s), levelled",
        opts.heading.segment.name(),
        if opts.heading.sign < 0.0 { "−" } else { "+" },
        ["x", "y", "z"][opts.heading.axis],
        opts.calibrate_s
    ));
    let warnings = super::plausibility::swapped_legs(&frames, sensed, rate);
    Ok(ImportedImus {
        frames,
        rate_hz: rate,
        sensed,
        notes,
        warnings,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use stride_lab::formats::imu::ImuSeries;

    /// A sensor whose orientation turns about global up at `rate` rad/s after 2 s of rest,
    /// mounted turned by `mount` (its x axis along global −y at rest), reading gravity.
    fn sensor(name: &str, segment: Segment, mount: Q, rate: f64) -> Placed {
        let mut s = ImuSeries::new(std::path::Path::new("s.txt"), name.into());
        s.rate_hz = 100.0;
        let (mut q, mut a) = (Vec::new(), Vec::new());
        for k in 0..500 {
            let t = k as f64 * 0.01;
            s.time_s.push(t);
            let turn = Q::from_axis_angle(&Vector3::z_axis(), rate * (t - 2.0).max(0.0));
            let o = turn * mount;
            q.push([o.w, o.i, o.j, o.k]);
            let f = o.inverse() * Vector3::new(0.0, 0.0, STANDARD_GRAVITY_F64);
            a.push([f.x, f.y, f.z]);
        }
        s.orientation = Some(q);
        s.acc = Some(a);
        Placed { segment, series: s }
    }

    #[test]
    fn segments_stand_aligned_in_the_calibration_pose_and_turn_as_their_sensors() {
        let tilted = Q::from_euler_angles(0.3, -0.2, 1.1);
        let placed = [
            sensor("p", Segment::Pelvis, tilted, 0.5),
            sensor("t", Segment::RightUpperLeg, Q::identity(), 0.5),
        ];
        let opts = ImportOptions {
            calibrate_s: 1.0,
            heading: Heading {
                segment: Segment::Pelvis,
                axis: 0,
                sign: 1.0,
            },
            global_up: [0.0, 0.0, 1.0],
            common_heading: true,
            origin_s: None,
        };
        let imp = frames_from_orientations(&placed, &opts).expect("imports");
        assert_eq!(imp.frames.len(), 500);
        assert_eq!(imp.sensed, 1 | 1 << Segment::RightUpperLeg.index());
        let angle = |f: &SegmentFrame, s: Segment| {
            let q = f.segments[s.index()].orientation.q;
            2.0 * (q.w.abs().min(1.0) as f64).acos()
        };
        // At rest every segment is the identity; later, turned 0.5 rad/s × 3 s about up.
        assert!(angle(&imp.frames[50], Segment::Pelvis) < 1e-5);
        assert!(angle(&imp.frames[50], Segment::RightUpperLeg) < 1e-5);
        let last = imp.frames.last().expect("frames");
        assert!((angle(last, Segment::Pelvis) - 1.495).abs() < 1e-3);
        // About world up (Y), in the segment frame: (0, 0.5, 0) rad/s.
        let w = last.segments[Segment::RightUpperLeg.index()]
            .angular_velocity
            .v;
        assert!((w.y - 0.5).abs() < 1e-3 && w.x.abs() < 1e-3, "{w:?}");
        // Gravity is taken out of the accelerations.
        let a = last.segments[0].acceleration.v;
        assert!(a.x.abs() < 1e-4 && a.y.abs() < 1e-4 && a.z.abs() < 1e-4);
        // The left foot has no sensor: it follows its nearest sensed parent (the pelvis).
        let lf = Segment::LeftFoot.index();
        assert_eq!(last.sensors[lf], SensorStatus(SensorStatus::FAILED));
        assert_eq!(last.segments[lf], last.segments[0]);
        assert!(imp.notes.iter().any(|n| n.contains("left_foot")));
    }

    #[test]
    fn without_a_pelvis_or_with_a_vertical_heading_axis_the_import_says_why() {
        let opts = ImportOptions {
            calibrate_s: 1.0,
            heading: Heading {
                segment: Segment::Pelvis,
                axis: 2,
                sign: 1.0,
            },
            global_up: [0.0, 0.0, 1.0],
            common_heading: true,
            origin_s: None,
        };
        let thigh = [sensor("t", Segment::RightUpperLeg, Q::identity(), 0.0)];
        let e = frames_from_orientations(&thigh, &opts).expect_err("no pelvis");
        assert!(e.to_string().contains("pelvis"), "{e}");
        let pelvis = [sensor("p", Segment::Pelvis, Q::identity(), 0.0)];
        let e = frames_from_orientations(&pelvis, &opts).expect_err("vertical");
        assert!(e.to_string().contains("vertical"), "{e}");
    }
}
