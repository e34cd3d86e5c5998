//! OpenSense's settings files, read for an import of the same data: the
//! `XsensDataReaderSettings` (`myIMUMappings.xml`: the trial prefix, and each sensor's frame in
//! the model, `pelvis_imu`) and the `IMUPlacer` (`myIMUPlacer_Setup.xml`: the base IMU and the
//! axis of it that points the way the subject faces, and the rotation from the sensors' global
//! frame to OpenSim's).

use super::error::OsimError;
use super::osim::xml::{child_text, line_of, parse_document, read_text};
use std::path::Path;

/// `XsensDataReaderSettings`.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct XsensMappings {
    /// The common prefix of the trial's files.
    pub trial_prefix: String,
    /// (name in the experiment, e.g. `_00B42279`; the model frame, e.g. `pelvis_imu`).
    pub sensors: Vec<(String, String)>,
}

/// An IMU axis: 0 x, 1 y, 2 z, and its sign.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    pub index: usize,
    pub sign: f64,
}

impl Axis {
    /// `x`, `-x`, `+y`, … as OpenSense writes them.
    pub fn parse(s: &str) -> Option<Axis> {
        let (index, sign) = stride_lab::formats::imu::axis::parse_axis(s)?;
        Some(Axis { index, sign })
    }
}

/// `IMUPlacer`'s heading and frame settings.
#[derive(Clone, Debug, PartialEq)]
pub struct PlacerSettings {
    /// The base IMU's frame in the model (`pelvis_imu`); empty: no heading correction.
    pub base_imu: String,
    /// The base IMU's axis that points the way the subject faces.
    pub heading_axis: Option<Axis>,
    /// Space-fixed XYZ Euler angles from the sensors' global frame to OpenSim's, rad.
    pub sensor_to_opensim: [f64; 3],
    /// The model to calibrate (`<model_file>`, relative to the placer's file), if named.
    pub model_file: Option<std::path::PathBuf>,
}

/// `IMUInverseKinematicsTool`'s time range.
#[derive(Clone, Debug, PartialEq)]
pub struct ImuIkSettings {
    /// `<time_range>`, s; None where it is absent or not two increasing times.
    pub time_range: Option<(f64, f64)>,
}

impl ImuIkSettings {
    pub fn from_file(path: &Path) -> Result<ImuIkSettings, OsimError> {
        ImuIkSettings::parse(&read_text(path)?, path)
    }

    /// The setup's text, `path` naming it in errors.
    pub fn parse(src: &str, path: &Path) -> Result<ImuIkSettings, OsimError> {
        let doc = parse_document(src, path)?;
        let el = doc
            .descendants()
            .find(|n| n.has_tag_name("IMUInverseKinematicsTool"))
            .ok_or_else(|| OsimError::new(path, None, "no <IMUInverseKinematicsTool> element"))?;
        let v: Vec<f64> = child_text(el, "time_range")
            .split_whitespace()
            .filter_map(|x| x.parse().ok())
            .collect();
        let time_range = match v.as_slice() {
            [t0, t1] if t0.is_finite() && t1 > t0 => Some((*t0, *t1)),
            _ => None,
        };
        Ok(ImuIkSettings { time_range })
    }
}

impl PlacerSettings {
    /// The rotation from the sensors' global frame to OpenSim's ground:
    /// `sensor_to_opensim_rotations` as space-fixed XYZ angles, `R = Rz·Ry·Rx`.
    pub fn to_opensim(&self) -> nalgebra::UnitQuaternion<f64> {
        let [a, b, c] = self.sensor_to_opensim;
        nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::z_axis(), c)
            * nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::y_axis(), b)
            * nalgebra::UnitQuaternion::from_axis_angle(&nalgebra::Vector3::x_axis(), a)
    }

    /// Up in the sensors' global frame: what [`Self::to_opensim`] turns onto OpenSim's +Y.
    pub fn global_up(&self) -> [f64; 3] {
        let up = self.to_opensim().inverse() * nalgebra::Vector3::y();
        [up.x, up.y, up.z]
    }
}

impl XsensMappings {
    pub fn from_file(path: &Path) -> Result<XsensMappings, OsimError> {
        let src = read_text(path)?;
        let doc = parse_document(&src, path)?;
        let el = doc
            .descendants()
            .find(|n| n.has_tag_name("XsensDataReaderSettings"))
            .ok_or_else(|| OsimError::new(path, None, "no <XsensDataReaderSettings> element"))?;
        let mut sensors = Vec::new();
        for s in el
            .descendants()
            .filter(|n| n.has_tag_name("ExperimentalSensor"))
        {
            let name = s.attribute("name").unwrap_or("").trim().to_string();
            let frame = child_text(s, "name_in_model").trim().to_string();
            if name.is_empty() || frame.is_empty() {
                return Err(OsimError::new(
                    path,
                    Some(line_of(&doc, s)),
                    "an ExperimentalSensor needs a name and a <name_in_model>",
                ));
            }
            sensors.push((name, frame));
        }
        if sensors.is_empty() {
            return Err(OsimError::new(
                path,
                Some(line_of(&doc, el)),
                "no <ExperimentalSensor>: no sensor is mapped",
            ));
        }
        Ok(XsensMappings {
            trial_prefix: child_text(el, "trial_prefix").trim().to_string(),
            sensors,
        })
    }
}

impl PlacerSettings {
    pub fn from_file(path: &Path) -> Result<PlacerSettings, OsimError> {
        let src = read_text(path)?;
        let doc = parse_document(&src, path)?;
        let el = doc
            .descendants()
            .find(|n| n.has_tag_name("IMUPlacer"))
            .ok_or_else(|| OsimError::new(path, None, "no <IMUPlacer> element"))?;
        let line = Some(line_of(&doc, el));
        let axis = child_text(el, "base_heading_axis").trim();
        let heading_axis = match axis {
            "" => None,
            a => Some(Axis::parse(a).ok_or_else(|| {
                OsimError::new(
                    path,
                    line,
                    format!("base_heading_axis {a:?}: one of x, -x, y, -y, z, -z"),
                )
            })?),
        };
        let rot = child_text(el, "sensor_to_opensim_rotations");
        let values: Vec<f64> = rot
            .split_whitespace()
            .map(|v| v.parse::<f64>())
            .collect::<Result<_, _>>()
            .map_err(|_| {
                OsimError::new(path, line, format!("sensor_to_opensim_rotations {rot:?}"))
            })?;
        let sensor_to_opensim = match values.as_slice() {
            [] => [0.0; 3],
            [a, b, c] if values.iter().all(|v| v.is_finite()) => [*a, *b, *c],
            _ => {
                return Err(OsimError::new(
                    path,
                    line,
                    format!("sensor_to_opensim_rotations {rot:?}: three angles, rad"),
                ))
            }
        };
        let model = child_text(el, "model_file").trim();
        Ok(PlacerSettings {
            base_imu: child_text(el, "base_imu_label").trim().to_string(),
            heading_axis,
            sensor_to_opensim,
            model_file: (!model.is_empty())
                .then(|| path.parent().unwrap_or(Path::new(".")).join(model)),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn opensenses_xsens_rotation_takes_z_up_onto_y() {
        let p = PlacerSettings {
            base_imu: String::new(),
            heading_axis: None,
            sensor_to_opensim: [-std::f64::consts::FRAC_PI_2, 0.0, 0.0],
            model_file: None,
        };
        let up = p.global_up();
        assert!(
            up[0].abs() < 1e-12 && up[1].abs() < 1e-12 && (up[2] - 1.0).abs() < 1e-12,
            "{up:?}"
        );
    }

    #[test]
    fn an_ik_setups_time_range_is_read() {
        let p = Path::new("ik.xml");
        let range = |text: &str| {
            ImuIkSettings::parse(
                &format!("<OpenSimDocument><IMUInverseKinematicsTool>{text}</IMUInverseKinematicsTool></OpenSimDocument>"),
                p,
            )
            .expect("parses")
            .time_range
        };
        assert_eq!(
            range("<time_range>7.25 15</time_range>"),
            Some((7.25, 15.0))
        );
        assert_eq!(range("<time_range>3</time_range>"), None);
        assert_eq!(range("<time_range>5 2</time_range>"), None);
    }

    #[test]
    fn axes_read_as_opensense_writes_them() {
        assert_eq!(
            Axis::parse("z"),
            Some(Axis {
                index: 2,
                sign: 1.0
            })
        );
        assert_eq!(
            Axis::parse("-X"),
            Some(Axis {
                index: 0,
                sign: -1.0
            })
        );
        assert_eq!(
            Axis::parse("+y"),
            Some(Axis {
                index: 1,
                sign: 1.0
            })
        );
        assert_eq!(Axis::parse("w"), None);
    }
}
