//! IMU channels stored as a C3D file's analog channels, as Vicon Nexus and other capture
//! software record Delsys Trigno (or similar) sensors beside the markers and plates: one
//! channel per sensor, quantity and axis, named like `Sensor 3 Acc.ACCX3`,
//! `Sensor 3 Gyro.GYROZ3`, `Sensor 6 IM GYRO X` or `ACC X (G)`.
//!
//! - **Which channel is what.** A channel is an IMU channel when its label names a sensor
//!   number (`Sensor N`), a quantity (`ACC`, `GYRO`, `MAG`) and an axis letter after it (`X`,
//!   `Y`, `Z`); EMG, force and every other channel are passed over. Capture software often
//!   stores the same quantity twice (Nexus' "Delsys Accelerometers" and "Delsys IM AUX" groups);
//!   of two channels for one sensor, quantity and axis, the one that is not all zero is taken,
//!   and a sensor whose channels are all zero (an unused slot) is left out, and said so.
//! - **Units.** From the channel's unit where it names one (`g`, `m/s²`, `mm/s²`, `deg/s`,
//!   `rad/s`); where it is empty, the accelerometer's from gravity (its median magnitude,
//!   [`ImuSeries`]) and the gyroscope's from its peak rate: a human segment turns at most a few
//!   tens of rad/s, so a peak over [`super::series::RAD_S_PEAK_MAX`] is degrees per second. Each inference is
//!   in the notes.
//! - **Rate.** The analog rate, on the markers' clock ([`AnalogChannels::time`]). Trigno IMUs
//!   sample at about 148 Hz and Nexus interpolates them to the analog rate: where a channel is
//!   piecewise linear between knots, the knots' rate is said as the sensor's native rate (the
//!   samples are kept as they are).

use super::error::ImuFileError;
use super::series::ImuSeries;
use crate::formats::c3d::{AnalogChannels, C3dRecording};
use std::collections::BTreeMap;
use std::path::Path;

/// A quantity an IMU channel holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
enum Quantity {
    Acc,
    Gyr,
    Mag,
}

impl Quantity {
    fn name(self) -> &'static str {
        match self {
            Quantity::Acc => "accelerometer",
            Quantity::Gyr => "gyroscope",
            Quantity::Mag => "magnetometer",
        }
    }
}

/// What a channel label says: sensor number, quantity, axis (0 x, 1 y, 2 z).
fn parse_label(label: &str) -> Option<(u32, Quantity, usize)> {
    let up = label.to_ascii_uppercase();
    let sensor = {
        let at = up.find("SENSOR")? + "SENSOR".len();
        let digits: String = up[at..]
            .trim_start_matches([' ', '_', '-', '#'])
            .chars()
            .take_while(char::is_ascii_digit)
            .collect();
        digits.parse().ok()?
    };
    // The quantity's keyword nearest the end (so "Sensor 1 Acc.ACCX1" reads its last "ACC").
    let found = [
        ("GYRO", Quantity::Gyr),
        ("GYR", Quantity::Gyr),
        ("ACC", Quantity::Acc),
        ("MAG", Quantity::Mag),
    ]
    .into_iter()
    .filter_map(|(k, q)| up.rfind(k).map(|at| (at + k.len(), q)))
    .max_by_key(|(end, _)| *end)?;
    let (end, quantity) = found;
    let rest = up[end..].trim_start_matches([' ', '_', '.']);
    let axis = match rest.chars().next()? {
        'X' => 0,
        'Y' => 1,
        'Z' => 2,
        _ => return None,
    };
    // The letter must end a word ("ACCX1", "GYRO X", "ACC_Y (G)"), not start one ("ACC XYZ").
    if rest[1..]
        .chars()
        .next()
        .is_some_and(|c| c.is_ascii_alphabetic())
    {
        return None;
    }
    Some((sensor, quantity, axis))
}

/// The factor from a channel's unit to SI (m/s², rad/s), `None` when it names none stride
/// knows (empty, or a unit of another quantity).
fn unit_factor(quantity: Quantity, unit: &str) -> Option<f64> {
    let u: String = unit
        .trim()
        .to_ascii_lowercase()
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect();
    match quantity {
        Quantity::Acc if u == "g" => Some(super::series::G),
        Quantity::Acc if u.starts_with("mm/s") => Some(1e-3),
        Quantity::Acc if u.starts_with("m/s") => Some(1.0),
        Quantity::Gyr if u.starts_with("deg/s") || u.starts_with("°/s") || u == "dps" => {
            Some(std::f64::consts::PI / 180.0)
        }
        Quantity::Gyr if u.starts_with("rad/s") => Some(1.0),
        // A magnetometer's samples are used for their direction: kept in their unit.
        Quantity::Mag => Some(1.0),
        _ => None,
    }
}

/// One sensor's channels found so far: per quantity, the channel index of each axis.
#[derive(Default)]
struct Found {
    channels: BTreeMap<Quantity, [Option<usize>; 3]>,
    notes: Vec<String>,
}

/// Reads a C3D file and gives the IMUs among its analog channels ([`imus`]).
pub fn read(path: &Path) -> Result<Vec<ImuSeries>, ImuFileError> {
    let rec = crate::formats::c3d::read_c3d(path)?;
    imus(&rec)
}

/// Every IMU in a read C3D file's analog channels, in sensor-number order. Each series is
/// named `Sensor N` and carries the analog clock's times.
pub fn imus(rec: &C3dRecording) -> Result<Vec<ImuSeries>, ImuFileError> {
    imus_in(&rec.path, &rec.analog)
}

/// [`imus`] on a file's analog channels; `path` names the file in errors and notes.
pub fn imus_in(path: &Path, analog: &AnalogChannels) -> Result<Vec<ImuSeries>, ImuFileError> {
    let zero = |c: usize| analog.values[c].iter().all(|v| *v == 0.0);
    let mut sensors: BTreeMap<u32, Found> = BTreeMap::new();
    for (c, label) in analog.labels.iter().enumerate() {
        let Some((n, q, axis)) = parse_label(label) else {
            continue;
        };
        let found = sensors.entry(n).or_default();
        let slot = &mut found.channels.entry(q).or_insert([None; 3])[axis];
        match *slot {
            None => *slot = Some(c),
            Some(prev) if zero(prev) && !zero(c) => *slot = Some(c),
            Some(prev) if !zero(prev) && !zero(c) => found.notes.push(format!(
                "two {} channels for axis {}: {:?} taken, {:?} left out",
                q.name(),
                ["x", "y", "z"][axis],
                analog.labels[prev],
                label
            )),
            Some(_) => {}
        }
    }
    if sensors.is_empty() {
        return Err(ImuFileError::Channels {
            path: path.to_path_buf(),
            message: "no IMU channels among the analog channels (labels naming a sensor, ACC or GYRO and an axis, e.g. \"Sensor 1 Acc.ACCX1\")".into(),
        });
    }
    if !(analog.rate_hz.is_finite() && analog.rate_hz > 0.0) {
        return Err(ImuFileError::Channels {
            path: path.to_path_buf(),
            message: format!("the analog rate is {} Hz", analog.rate_hz),
        });
    }
    let time: Vec<f64> = (0..analog.len()).map(|k| analog.time(k)).collect();
    let mut out = Vec::new();
    let mut unused = Vec::new();
    for (n, found) in sensors {
        let name = format!("Sensor {n}");
        let all_zero = found
            .channels
            .values()
            .flatten()
            .flatten()
            .all(|c| zero(*c));
        if all_zero {
            unused.push(n);
            continue;
        }
        let mut s = ImuSeries::new(path, name.clone());
        s.rate_hz = analog.rate_hz;
        s.time_s = time.clone();
        s.notes = found.notes;
        for (q, axes) in &found.channels {
            let mut cols = [0usize; 3];
            for (a, c) in axes.iter().enumerate() {
                cols[a] = c.ok_or_else(|| ImuFileError::Channels {
                    path: path.to_path_buf(),
                    message: format!(
                        "{name}: the {} has no {} channel (found: {})",
                        q.name(),
                        ["x", "y", "z"][a],
                        axes.iter()
                            .flatten()
                            .map(|c| format!("{:?}", analog.labels[*c]))
                            .collect::<Vec<_>>()
                            .join(", ")
                    ),
                })?;
            }
            if cols.iter().all(|c| zero(*c)) {
                s.notes
                    .push(format!("the {} channels are all zero: left out", q.name()));
                continue;
            }
            let unit = analog.units[cols[0]].clone();
            let factor = unit_factor(*q, &unit);
            let samples: Vec<[f64; 3]> = (0..analog.len())
                .map(|k| cols.map(|c| analog.values[c][k] * factor.unwrap_or(1.0)))
                .collect();
            match q {
                Quantity::Acc => s.acc = Some(samples),
                Quantity::Gyr => s.gyr = Some(samples),
                Quantity::Mag => s.mag = Some(samples),
            }
            match (q, factor) {
                (Quantity::Acc, None) => {
                    s.acc_units_from_gravity()?;
                }
                (Quantity::Gyr, None) => s.gyr_units_from_peak(),
                (Quantity::Mag, _) => {}
                (_, Some(_)) => s.notes.push(format!("{} in {unit:?}", q.name())),
            }
            if let Some(native) = native_rate(&analog.values[cols[0]], analog.rate_hz) {
                if !s.notes.iter().any(|n| n.contains("native")) {
                    s.notes.push(format!(
                        "the {} is piecewise linear between knots about {:.1} samples apart: sampled at about {native:.0} Hz (its native rate) and interpolated to {:.0} Hz; replayed as stored",
                        q.name(),
                        analog.rate_hz / native,
                        analog.rate_hz
                    ));
                }
            }
        }
        if s.acc.is_none() && s.gyr.is_none() {
            unused.push(n);
            continue;
        }
        out.push(s);
    }
    if out.is_empty() {
        return Err(ImuFileError::Channels {
            path: path.to_path_buf(),
            message: format!(
                "the IMU channels of sensor(s) {} are all zero",
                list(&unused)
            ),
        });
    }
    if !unused.is_empty() {
        let note = format!(
            "sensor(s) {} have IMU channels that are all zero (unused slots): left out",
            list(&unused)
        );
        out[0].notes.push(note);
    }
    Ok(out)
}

fn list(ns: &[u32]) -> String {
    ns.iter().map(u32::to_string).collect::<Vec<_>>().join(", ")
}

/// The rate of the knots of a piecewise-linear channel (a slower sensor interpolated to the
/// analog rate), if it is one: the samples where the second difference is not zero are the
/// knots, and their median spacing is taken when it is at least two samples.
fn native_rate(x: &[f64], rate_hz: f64) -> Option<f64> {
    let scale = x.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    if x.len() < 8 || scale == 0.0 {
        return None;
    }
    let tol = scale * 1e-5;
    let knots: Vec<usize> = (1..x.len() - 1)
        .filter(|&k| (x[k + 1] - 2.0 * x[k] + x[k - 1]).abs() > tol)
        .collect();
    if knots.len() < 4 {
        return None;
    }
    // A knot's kink shows on one sample, or on two where the knot falls between samples:
    // runs of adjacent kinked samples are one knot. A truly sampled signal kinks everywhere.
    let mut runs: Vec<(usize, usize)> = Vec::new();
    for &k in &knots {
        match runs.last_mut() {
            Some((_, end)) if k == *end + 1 => *end = k,
            _ => runs.push((k, k)),
        }
    }
    if runs.len() < 4 || runs.iter().filter(|(a, b)| b - a > 1).count() * 2 > runs.len() {
        return None;
    }
    let mut gaps: Vec<usize> = runs.windows(2).map(|w| w[1].0 - w[0].0).collect();
    gaps.sort_unstable();
    let spacing = gaps[gaps.len() / 2];
    // The mean of the gaps from one knot to the next gives the rate (knots fall 13 or 14
    // apart; a knot where the signal is nearly straight shows no kink, so longer gaps are
    // left out).
    let single: Vec<usize> = gaps
        .iter()
        .copied()
        .filter(|g| (*g as f64) < 1.5 * spacing as f64)
        .collect();
    let mean = single.iter().sum::<usize>() as f64 / single.len() as f64;
    (spacing >= 3).then(|| rate_hz / mean)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn labels_capture_software_writes_give_sensor_quantity_and_axis() {
        assert_eq!(
            parse_label("Sensor 1 Acc.ACCX1"),
            Some((1, Quantity::Acc, 0))
        );
        assert_eq!(
            parse_label("Sensor 12 Gyro.GYROZ12"),
            Some((12, Quantity::Gyr, 2))
        );
        assert_eq!(parse_label("Sensor 3.ACCY3"), Some((3, Quantity::Acc, 1)));
        assert_eq!(
            parse_label("Sensor 6 IM GYRO X"),
            Some((6, Quantity::Gyr, 0))
        );
        assert_eq!(
            parse_label("sensor_2 acc_z (g)"),
            Some((2, Quantity::Acc, 2))
        );
        assert_eq!(
            parse_label("Sensor 4 Mag.MAGY4"),
            Some((4, Quantity::Mag, 1))
        );
        // Not IMU channels, or no axis that can be told.
        assert_eq!(parse_label("Sensor 1.IM EMG1"), None);
        assert_eq!(parse_label("Force.Fx1"), None);
        assert_eq!(parse_label("Sensor 6 IM ACC Pitch"), None);
        assert_eq!(parse_label("ACC X"), None);
    }

    #[test]
    fn units_are_taken_where_the_file_names_them() {
        assert_eq!(unit_factor(Quantity::Acc, "mm/s\u{fffd}"), Some(1e-3));
        assert_eq!(unit_factor(Quantity::Acc, " m/s^2"), Some(1.0));
        assert_eq!(unit_factor(Quantity::Acc, "G"), Some(9.80665));
        assert_eq!(
            unit_factor(Quantity::Gyr, "deg/s"),
            Some(std::f64::consts::PI / 180.0)
        );
        assert_eq!(unit_factor(Quantity::Gyr, ""), None);
        assert_eq!(unit_factor(Quantity::Acc, "V"), None);
    }

    #[test]
    fn a_slow_sensor_interpolated_to_the_analog_rate_shows_its_native_rate() {
        // 148 Hz knots of a sine, linearly interpolated to 2000 Hz.
        let native = 148.0;
        let x: Vec<f64> = (0..4000)
            .map(|k| {
                let t = k as f64 / 2000.0;
                let (k0, f) = ((t * native).floor(), (t * native).fract());
                let v = |i: f64| (i / native * 7.0).sin();
                v(k0) * (1.0 - f) + v(k0 + 1.0) * f
            })
            .collect();
        let got = native_rate(&x, 2000.0).expect("knots");
        assert!((got - native).abs() < 1.0, "{got}");
        // A signal sampled at the analog rate has no knots.
        let y: Vec<f64> = (0..4000).map(|k| (k as f64 / 2000.0 * 7.0).sin()).collect();
        assert_eq!(native_rate(&y, 2000.0), None);
    }

    fn channels(labels: &[&str], units: &[&str], values: Vec<Vec<f64>>) -> AnalogChannels {
        AnalogChannels {
            rate_hz: 100.0,
            t0: 0.5,
            labels: labels.iter().map(|s| s.to_string()).collect(),
            units: units.iter().map(|s| s.to_string()).collect(),
            values,
        }
    }

    #[test]
    fn unused_slots_are_left_out_and_units_inferred() {
        let n = 50;
        let acc_y = vec![-9.81; n];
        let gyr_x: Vec<f64> = (0..n).map(|k| 200.0 * (k as f64 * 0.2).sin()).collect();
        let z = vec![0.0; n];
        let labels = [
            "Sensor 1 Acc.ACCX1",
            "Sensor 1 Acc.ACCY1",
            "Sensor 1 Acc.ACCZ1",
            "Sensor 1 Gyro.GYROX1",
            "Sensor 1 Gyro.GYROY1",
            "Sensor 1 Gyro.GYROZ1",
            "Sensor 1.ACCX1",
            "Sensor 1.ACCY1",
            "Sensor 1.ACCZ1",
            "Sensor 2 Acc.ACCX2",
            "Sensor 2 Acc.ACCY2",
            "Sensor 2 Acc.ACCZ2",
            "Sensor 1.IM EMG1",
        ];
        let values = vec![
            z.clone(),
            acc_y.clone(),
            z.clone(),
            gyr_x.clone(),
            z.clone(),
            z.clone(),
            z.clone(),
            z.clone(),
            z.clone(),
            z.clone(),
            z.clone(),
            z.clone(),
            gyr_x.clone(),
        ];
        let units = [""; 13];
        let got = imus_in(Path::new("t.c3d"), &channels(&labels, &units, values)).unwrap();
        assert_eq!(got.len(), 1);
        let s = &got[0];
        assert_eq!(s.sensor, "Sensor 1");
        assert_eq!(s.time_s[1], 0.51);
        assert_eq!(s.acc.as_ref().unwrap()[3], [0.0, -9.81, 0.0]);
        let w = s.gyr.as_ref().unwrap()[5][0];
        assert!((w - gyr_x[5].to_radians()).abs() < 1e-12, "{w}");
        let notes = s.notes.join("; ");
        assert!(notes.contains("in °/s"), "{notes}");
        assert!(notes.contains("sensor(s) 2"), "{notes}");
    }

    #[test]
    fn a_sensor_missing_an_axis_is_an_error_naming_it() {
        let n = 20;
        let a = vec![1.0; n];
        let labels = ["Sensor 5 Acc.ACCX5", "Sensor 5 Acc.ACCY5"];
        let e = imus_in(
            Path::new("t.c3d"),
            &channels(&labels, &["g", "g"], vec![a.clone(), a]),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("Sensor 5") && e.contains("no z channel"), "{e}");
        let e = imus_in(
            Path::new("t.c3d"),
            &channels(&["Force.Fz1"], &["N"], vec![vec![1.0; n]]),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("no IMU channels"), "{e}");
    }
}
