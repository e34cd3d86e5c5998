//! One sensor's raw samples as a file gives them, on the sensor's own time base: what every
//! IMU reader returns and the import replays.

use super::error::ImuFileError;
use std::path::{Path, PathBuf};

/// Standard gravity, m/s² (the unit "g" of an accelerometer's export).
pub(crate) const G: f64 = 9.80665;

/// A peak angular rate above this can only be in degrees per second, rad/s (40 rad/s is
/// 2300 °/s; a foot's swing peaks near 15 rad/s, a sprinter's shank near 25).
pub const RAD_S_PEAK_MAX: f64 = 40.0;

/// One sensor's samples. Each present channel has one value per time.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuSeries {
    /// The file it came from.
    pub path: PathBuf,
    /// The sensor's name in its source (an Xsens device ID, a channel prefix).
    pub sensor: String,
    /// The nominal sample rate, Hz.
    pub rate_hz: f64,
    /// Sample times on the source's own clock, s, increasing.
    pub time_s: Vec<f64>,
    /// Specific force (gravity included), sensor frame, m/s².
    pub acc: Option<Vec<[f64; 3]>>,
    /// Angular rate, sensor frame, rad/s.
    pub gyr: Option<Vec<[f64; 3]>>,
    /// Magnetic field, sensor frame, in the source's units.
    pub mag: Option<Vec<[f64; 3]>>,
    /// The source's own orientation estimate, sensor frame → its global frame, as unit
    /// quaternions (w, x, y, z).
    pub orientation: Option<Vec<[f64; 4]>>,
    /// The sensor axis that points to the subject's left, where the source says (a foot
    /// sensor's gait events read the rate about it).
    pub left_axis: Option<[f64; 3]>,
    /// What was found, inferred or left out while reading, said with the import.
    pub notes: Vec<String>,
}

impl ImuSeries {
    /// No samples yet.
    pub fn new(path: &Path, sensor: String) -> ImuSeries {
        ImuSeries {
            path: path.to_path_buf(),
            sensor,
            rate_hz: 0.0,
            time_s: Vec::new(),
            acc: None,
            gyr: None,
            mag: None,
            orientation: None,
            left_axis: None,
            notes: Vec::new(),
        }
    }

    /// The median sample interval's rate, Hz (0 with fewer than two samples).
    pub fn measured_rate(&self) -> f64 {
        let mut dt: Vec<f64> = self.time_s.windows(2).map(|w| w[1] - w[0]).collect();
        if dt.is_empty() {
            return 0.0;
        }
        dt.sort_by(f64::total_cmp);
        1.0 / dt[dt.len() / 2]
    }

    /// Notes the gaps in the time base: intervals over 1.5 nominal ones, and the samples they
    /// miss.
    pub(crate) fn gaps_counted(&mut self) {
        if self.rate_hz.is_nan() || self.rate_hz <= 0.0 {
            return;
        }
        let period = 1.0 / self.rate_hz;
        let (mut gaps, mut missing) = (0usize, 0usize);
        for w in self.time_s.windows(2) {
            let d = w[1] - w[0];
            if d > 1.5 * period {
                gaps += 1;
                missing += ((d / period).round() as usize).saturating_sub(1);
            }
        }
        if gaps > 0 {
            self.notes.push(format!(
                "{gaps} gap(s) in the time base, {missing} sample(s) missing"
            ));
        }
    }

    /// The accelerometer's unit from the magnitude it reads most of the time (gravity, in a
    /// walk or at rest): about 1 is g (scaled to m/s²), about 9.8 is m/s²; the notes say which.
    pub(crate) fn acc_units_from_gravity(&mut self) -> Result<(), ImuFileError> {
        let Some(acc) = &mut self.acc else {
            return Ok(());
        };
        let mut norms: Vec<f64> = acc
            .iter()
            .map(|a| (a[0] * a[0] + a[1] * a[1] + a[2] * a[2]).sqrt())
            .collect();
        norms.sort_by(f64::total_cmp);
        let median = norms[norms.len() / 2];
        if (0.5..=2.0).contains(&median) {
            for a in acc.iter_mut() {
                *a = a.map(|v| v * G);
            }
            self.notes.push(format!(
                "accelerations in g (median magnitude {median:.2}), scaled to m/s²"
            ));
        } else if (G / 2.0..=2.0 * G).contains(&median) {
            self.notes.push(format!(
                "accelerations in m/s² (median magnitude {median:.2})"
            ));
        } else {
            return Err(ImuFileError::AccUnits {
                path: self.path.clone(),
                median,
            });
        }
        Ok(())
    }

    /// The gyroscope's unit where the file names none, from its peak rate: beyond
    /// [`RAD_S_PEAK_MAX`] it is degrees per second (scaled to rad/s), else rad/s; the notes say
    /// which.
    pub(crate) fn gyr_units_from_peak(&mut self) {
        let Some(gyr) = &mut self.gyr else {
            return;
        };
        let peak = gyr
            .iter()
            .flat_map(|g| g.iter().map(|v| v.abs()))
            .fold(0.0, f64::max);
        if peak > RAD_S_PEAK_MAX {
            let k = std::f64::consts::PI / 180.0;
            for w in gyr.iter_mut() {
                *w = w.map(|v| v * k);
            }
            self.notes.push(format!(
                "angular rates in °/s (peak {peak:.0}: beyond any body's in rad/s), scaled to rad/s"
            ));
        } else {
            self.notes
                .push(format!("angular rates in rad/s (peak {peak:.1})"));
        }
    }
}
