//! Xsens MVN exports (`.mvnx`, XML): per frame, each sensor's orientation
//! (`sensorOrientation`, quaternions w x y z, sensor → the MVN global frame, Z up), its free
//! acceleration (`sensorFreeAcceleration`, global frame, gravity removed, m/s²), its magnetic
//! field (`sensorMagneticField`, sensor frame, the field's own unit) and, where the export has
//! them, its angular velocity (`sensorAngularVelocity`, rad/s); the sensors named by the
//! segment they ride (`<sensor label="RightUpperLeg"/>`).
//!
//! - **Read as a stream** (quick-xml): an hour of frames is read without holding the document.
//! - **Frames.** Only `type="normal"` frames are samples; MVN's calibration poses
//!   (`identity`, `tpose`, `tpose-isb`, `npose`) are passed over. Time from each frame's `time`
//!   attribute (ms since the start), else its index at the subject's `frameRate`.
//! - **Specific force.** stride's [`ImuSeries`] holds what an accelerometer measures: the free
//!   acceleration is turned back into it, `f = Rᵀ (a + g·z)`.
//! - **Segment kinematics** (`orientation` per segment) are kept as a reference
//!   ([`MvnxSegments`]), the segments named by their labels.
//! - A value that is not a number, a frame with the wrong count of values and an element MVN
//!   does not nest (a sensor list after the frames) are errors naming the file and byte offset.

use super::error::ImuFileError;
use super::series::{ImuSeries, G};
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use std::io::BufRead;
use std::path::Path;

/// Elements deeper than this are no MVNX (a guard against crafted nesting).
const MAX_DEPTH: usize = 16;

/// MVN's segment orientations, per frame, as a reference.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct MvnxSegments {
    /// Segment labels, in the file's order.
    pub labels: Vec<String>,
    /// Frame times, s.
    pub time_s: Vec<f64>,
    /// `orientation[k][s]`: segment `s` at frame `k`, w x y z, segment → global.
    pub orientation: Vec<Vec<[f64; 4]>>,
}

/// What an MVNX file holds.
#[derive(Clone, Debug)]
pub struct Mvnx {
    pub sensors: Vec<ImuSeries>,
    pub segments: MvnxSegments,
    /// The subject's frame rate, Hz.
    pub frame_rate_hz: f64,
}

fn attr(e: &BytesStart, name: &str) -> Option<String> {
    e.try_get_attribute(name)
        .ok()
        .flatten()
        .and_then(|a| a.unescape_value().ok().map(|v| v.into_owned()))
}

/// The frame values an element holds: its text as numbers.
fn numbers(path: &Path, offset: u64, element: &str, text: &str) -> Result<Vec<f64>, ImuFileError> {
    text.split_ascii_whitespace()
        .map(|w| {
            w.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| ImuFileError::Xml {
                    path: path.to_path_buf(),
                    offset,
                    message: format!("<{element}>: {w:?} is not a finite number"),
                })
        })
        .collect()
}

/// Reads an MVNX file.
pub fn read(path: &Path) -> Result<Mvnx, ImuFileError> {
    let file = std::fs::File::open(path).map_err(|source| ImuFileError::Read {
        path: path.to_path_buf(),
        source,
    })?;
    parse(path, std::io::BufReader::new(file))
}

/// The quantities of a frame stride reads, with their values per sensor or segment.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Field {
    SensorOrientation,
    SensorFreeAcc,
    SensorMag,
    SensorGyr,
    SegmentOrientation,
}

impl Field {
    fn of(name: &[u8]) -> Option<Field> {
        Some(match name {
            b"sensorOrientation" => Field::SensorOrientation,
            b"sensorFreeAcceleration" => Field::SensorFreeAcc,
            b"sensorMagneticField" => Field::SensorMag,
            b"sensorAngularVelocity" => Field::SensorGyr,
            b"orientation" => Field::SegmentOrientation,
            _ => return None,
        })
    }
    fn width(self) -> usize {
        match self {
            Field::SensorOrientation | Field::SegmentOrientation => 4,
            _ => 3,
        }
    }
    fn name(self) -> &'static str {
        match self {
            Field::SensorOrientation => "sensorOrientation",
            Field::SensorFreeAcc => "sensorFreeAcceleration",
            Field::SensorMag => "sensorMagneticField",
            Field::SensorGyr => "sensorAngularVelocity",
            Field::SegmentOrientation => "orientation",
        }
    }
}

/// One normal frame's values.
#[derive(Default)]
struct Frame {
    time_s: Option<f64>,
    index: Option<f64>,
    values: Vec<(Field, Vec<f64>)>,
}

/// A `<sensor>` or `<segment>` of the subject's lists (with or without children).
fn listed(
    e: &BytesStart,
    parent: Option<&[u8]>,
    seen_frames: bool,
    sensors: &mut Vec<String>,
    segments: &mut Vec<String>,
) -> Result<(), String> {
    let label = attr(e, "label");
    match (e.name().as_ref(), parent, label) {
        (b"sensor", Some(b"sensors"), Some(l)) => {
            if seen_frames {
                return Err("a <sensor> after the frames".into());
            }
            sensors.push(l);
        }
        (b"segment", Some(b"segments"), Some(l)) => segments.push(l),
        _ => {}
    }
    Ok(())
}

/// Parses MVNX from `input`; `path` names it in errors.
pub fn parse(path: &Path, input: impl BufRead) -> Result<Mvnx, ImuFileError> {
    let mut reader = Reader::from_reader(input);
    reader.config_mut().trim_text(true);
    let err = |offset: u64, message: String| ImuFileError::Xml {
        path: path.to_path_buf(),
        offset,
        message,
    };
    let mut buf = Vec::new();
    let (mut sensors, mut segments) = (Vec::<String>::new(), Vec::<String>::new());
    let mut frame_rate = f64::NAN;
    let mut stack: Vec<Vec<u8>> = Vec::new();
    let mut frame: Option<Frame> = None;
    let mut field: Option<Field> = None;
    let mut frames: Vec<Frame> = Vec::new();
    let mut seen_frames = false;
    loop {
        let offset = reader.buffer_position();
        let event = reader
            .read_event_into(&mut buf)
            .map_err(|e| err(reader.error_position(), format!("not well-formed XML: {e}")))?;
        match event {
            Event::Start(e) | Event::Empty(e) if stack.len() >= MAX_DEPTH => {
                return Err(err(
                    offset,
                    format!(
                        "<{}> nested {} deep: no MVNX nests so",
                        String::from_utf8_lossy(e.name().as_ref()),
                        stack.len() + 1
                    ),
                ));
            }
            Event::Start(e) => {
                let name = e.name().as_ref().to_vec();
                let parent = stack.last().map(Vec::as_slice);
                listed(&e, parent, seen_frames, &mut sensors, &mut segments)
                    .map_err(|m| err(offset, m))?;
                match name.as_slice() {
                    b"subject" => {
                        if let Some(r) = attr(&e, "frameRate").and_then(|v| v.parse().ok()) {
                            frame_rate = r;
                        }
                    }
                    b"frames" => seen_frames = true,
                    b"frame" => {
                        let kind = attr(&e, "type").unwrap_or_else(|| "normal".into());
                        if kind == "normal" {
                            frame = Some(Frame {
                                time_s: attr(&e, "time")
                                    .and_then(|v| v.parse::<f64>().ok())
                                    .map(|ms| ms / 1e3),
                                index: attr(&e, "index").and_then(|v| v.parse().ok()),
                                values: Vec::new(),
                            });
                        }
                    }
                    other => {
                        if frame.is_some() {
                            field = Field::of(other);
                        }
                    }
                }
                stack.push(name);
            }
            Event::Empty(e) => {
                let parent = stack.last().map(Vec::as_slice);
                listed(&e, parent, seen_frames, &mut sensors, &mut segments)
                    .map_err(|m| err(offset, m))?;
            }
            Event::Text(t) => {
                if let (Some(f), Some(fl)) = (frame.as_mut(), field) {
                    let text = std::str::from_utf8(&t)
                        .map_err(|_| err(offset, format!("<{}>: not UTF-8", fl.name())))?;
                    f.values.push((fl, numbers(path, offset, fl.name(), text)?));
                }
            }
            Event::End(e) => {
                let name = e.name().as_ref().to_vec();
                stack.pop();
                match name.as_slice() {
                    b"frame" => {
                        if let Some(f) = frame.take() {
                            frames.push(f);
                        }
                    }
                    _ => field = None,
                }
            }
            Event::Eof => break,
            _ => {}
        }
        buf.clear();
    }
    if sensors.is_empty() && segments.is_empty() {
        return Err(ImuFileError::Channels {
            path: path.to_path_buf(),
            message: "no <sensors> or <segments> list: not an MVNX export".into(),
        });
    }
    if frames.len() < 2 {
        return Err(ImuFileError::NoRows {
            path: path.to_path_buf(),
        });
    }
    build(path, &sensors, &segments, frame_rate, frames)
}

fn build(
    path: &Path,
    sensor_labels: &[String],
    segment_labels: &[String],
    frame_rate: f64,
    frames: Vec<Frame>,
) -> Result<Mvnx, ImuFileError> {
    let time_of = |k: usize, f: &Frame| -> Option<f64> {
        f.time_s
            .or_else(|| f.index.map(|i| i / frame_rate))
            .or_else(|| (frame_rate > 0.0).then(|| k as f64 / frame_rate))
            .filter(|t| t.is_finite())
    };
    let mut times = Vec::with_capacity(frames.len());
    for (k, f) in frames.iter().enumerate() {
        let t = time_of(k, f).ok_or_else(|| ImuFileError::Channels {
            path: path.to_path_buf(),
            message: format!("normal frame {k}: no time, no index and no frame rate to time it by"),
        })?;
        if times.last().is_some_and(|p| t <= *p) {
            return Err(ImuFileError::Channels {
                path: path.to_path_buf(),
                message: format!("normal frame {k}: time {t} s does not come after the previous"),
            });
        }
        times.push(t);
    }
    let count = |fl: Field| {
        if fl == Field::SegmentOrientation {
            segment_labels.len()
        } else {
            sensor_labels.len()
        }
    };
    // Every frame's values of a field, checked for count.
    let column = |fl: Field| -> Result<Option<Vec<Vec<f64>>>, ImuFileError> {
        let mut out = Vec::with_capacity(frames.len());
        for (k, f) in frames.iter().enumerate() {
            match f.values.iter().find(|(x, _)| *x == fl) {
                Some((_, v)) if v.len() == count(fl) * fl.width() => out.push(v.clone()),
                Some((_, v)) => {
                    return Err(ImuFileError::Channels {
                        path: path.to_path_buf(),
                        message: format!(
                            "normal frame {k}: <{}> has {} values; {} {} × {} expected",
                            fl.name(),
                            v.len(),
                            count(fl),
                            if fl == Field::SegmentOrientation {
                                "segments"
                            } else {
                                "sensors"
                            },
                            fl.width()
                        ),
                    })
                }
                None if k == 0 => return Ok(None),
                None => {
                    return Err(ImuFileError::Channels {
                        path: path.to_path_buf(),
                        message: format!(
                            "normal frame {k}: no <{}> (the first frame has one)",
                            fl.name()
                        ),
                    })
                }
            }
        }
        Ok(Some(out))
    };
    let (q, free, mag, gyr) = (
        column(Field::SensorOrientation)?,
        column(Field::SensorFreeAcc)?,
        column(Field::SensorMag)?,
        column(Field::SensorGyr)?,
    );
    let rate = if frame_rate > 0.0 { frame_rate } else { 0.0 };
    let mut sensors = Vec::new();
    for (s, label) in sensor_labels.iter().enumerate() {
        let mut series = ImuSeries::new(path, label.clone());
        series.time_s = times.clone();
        let quats: Option<Vec<[f64; 4]>> = q.as_ref().map(|q| {
            q.iter()
                .map(|v| {
                    let w = &v[4 * s..4 * s + 4];
                    let n = (w.iter().map(|x| x * x).sum::<f64>())
                        .sqrt()
                        .max(f64::MIN_POSITIVE);
                    [w[0] / n, w[1] / n, w[2] / n, w[3] / n]
                })
                .collect()
        });
        if let (Some(quats), Some(free)) = (&quats, &free) {
            series.acc = Some(
                quats
                    .iter()
                    .zip(free)
                    .map(|(q, a)| {
                        let r = nalgebra::UnitQuaternion::from_quaternion(
                            nalgebra::Quaternion::new(q[0], q[1], q[2], q[3]),
                        );
                        let f = r.inverse()
                            * nalgebra::Vector3::new(a[3 * s], a[3 * s + 1], a[3 * s + 2] + G);
                        [f.x, f.y, f.z]
                    })
                    .collect(),
            );
        }
        let three = |v: &Vec<Vec<f64>>| -> Vec<[f64; 3]> {
            v.iter()
                .map(|x| [x[3 * s], x[3 * s + 1], x[3 * s + 2]])
                .collect()
        };
        series.mag = mag.as_ref().map(three);
        series.gyr = gyr.as_ref().map(three);
        series.orientation = quats;
        series.rate_hz = if rate > 0.0 {
            rate
        } else {
            series.measured_rate()
        };
        if series.acc.is_none() {
            series
                .notes
                .push("no sensorFreeAcceleration: no accelerometer".into());
        }
        sensors.push(series);
    }
    let segments = MvnxSegments {
        labels: segment_labels.to_vec(),
        time_s: times.clone(),
        orientation: column(Field::SegmentOrientation)?
            .map(|rows| {
                rows.iter()
                    .map(|v| v.chunks(4).map(|c| [c[0], c[1], c[2], c[3]]).collect())
                    .collect()
            })
            .unwrap_or_default(),
    };
    Ok(Mvnx {
        sensors,
        segments,
        frame_rate_hz: rate,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An MVNX export as MVN writes it: two segments, two sensors, calibration poses, three
    /// normal frames (the second sensor turned 90° about z and moving).
    fn sample(extra: &str) -> String {
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let frame = |i: usize, ms: usize| {
            format!(
                r#"<frame time="{ms}" index="{i}" tc="00:00:00:0{i}" ms="{}" type="normal">
<orientation>1 0 0 0 1 0 0 0</orientation>
<position>0 0 1 0 0 0.5</position>
<sensorFreeAcceleration>0 0 0 1 0 0</sensorFreeAcceleration>
<sensorMagneticField>0.3 0 -0.4 0 0.3 -0.4</sensorMagneticField>
<sensorOrientation>1 0 0 0 {s} 0 0 {s}</sensorOrientation>
</frame>"#,
                1000 + ms
            )
        };
        format!(
            r#"<?xml version="1.0" encoding="UTF-8"?>
<mvnx version="4">
<subject label="s1" frameRate="100" segmentCount="2">
<segments>
<segment label="Pelvis" id="1"><points><point label="pHipOrigin"><pos_b>0 0 0</pos_b></point></points></segment>
<segment label="RightUpperLeg" id="2"/>
</segments>
<sensors>
<sensor label="Pelvis"/>
<sensor label="RightUpperLeg"/>
</sensors>
<frames segmentCount="2" sensorCount="2">
<frame time="0" index="" tc="" ms="" type="identity"><orientation>1 0 0 0 1 0 0 0</orientation></frame>
<frame time="0" index="" tc="" ms="" type="tpose"><orientation>1 0 0 0 1 0 0 0</orientation></frame>
{}{}{}
{extra}</frames>
</subject>
</mvnx>"#,
            frame(0, 0),
            frame(1, 10),
            frame(2, 20)
        )
    }

    #[test]
    fn sensors_and_segments_are_read_from_the_normal_frames() {
        let m = parse(Path::new("t.mvnx"), sample("").as_bytes()).expect("reads");
        assert_eq!(m.frame_rate_hz, 100.0);
        assert_eq!(m.sensors.len(), 2);
        assert_eq!(m.sensors[1].sensor, "RightUpperLeg");
        assert_eq!(m.sensors[0].time_s, vec![0.0, 0.01, 0.02]);
        // The pelvis sensor at rest, level: it measures +g up.
        let f = m.sensors[0].acc.as_ref().unwrap()[0];
        assert!((f[2] - G).abs() < 1e-12 && f[0].abs() < 1e-12, "{f:?}");
        // The thigh sensor turned 90° about z, accelerating 1 m/s² along global x: in its own
        // frame that is −y.
        let f = m.sensors[1].acc.as_ref().unwrap()[1];
        assert!(
            (f[1] + 1.0).abs() < 1e-9 && (f[2] - G).abs() < 1e-9,
            "{f:?}"
        );
        assert_eq!(m.sensors[1].mag.as_ref().unwrap()[2], [0.0, 0.3, -0.4]);
        assert!(m.sensors[0].gyr.is_none());
        assert_eq!(m.segments.labels, vec!["Pelvis", "RightUpperLeg"]);
        assert_eq!(
            m.segments.orientation.len(),
            3,
            "calibration poses passed over"
        );
    }

    #[test]
    fn damaged_exports_are_errors_naming_the_place() {
        let bad = sample("").replacen(
            "<sensorFreeAcceleration>0 0 0 1 0 0",
            "<sensorFreeAcceleration>0 0 x 1 0 0",
            1,
        );
        let e = parse(Path::new("t.mvnx"), bad.as_bytes())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("t.mvnx") && e.contains("byte") && e.contains("\"x\""),
            "{e}"
        );
        let short = sample("").replacen("<sensorOrientation>1 0 0 0 ", "<sensorOrientation>", 1);
        let e = parse(Path::new("t.mvnx"), short.as_bytes())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("frame 0") && e.contains("sensorOrientation") && e.contains("has 4 values"),
            "{e}"
        );
        let e = parse(Path::new("t.mvnx"), "<mvnx><subject>".as_bytes())
            .unwrap_err()
            .to_string();
        assert!(e.contains("not an MVNX"), "{e}");
        let deep = format!("<mvnx>{}", "<a>".repeat(100));
        let e = parse(Path::new("t.mvnx"), deep.as_bytes())
            .unwrap_err()
            .to_string();
        assert!(e.contains("nested"), "{e}");
        let unclosed = sample("").replace("</mvnx>", "</mvn>");
        assert!(parse(Path::new("t.mvnx"), unclosed.as_bytes()).is_err());
    }
}
