//! The joint angles a lab's own model wrote into a C3D file (Plug-in Gait, CGM 2.x): points
//! listed in POINT:ANGLES, whose three "coordinates" are angles in degrees (flexion, then
//! ab/adduction and rotation for a CGM knee) rather than positions. They are a reference an
//! evaluation compares with, kept in the file's values (no length scale, no lab axes).

use super::records::Records;
use std::collections::BTreeMap;

/// The model's angles of a file, on the markers' clock.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ModelAngles {
    /// Each angle point's samples, degrees, `None` where missing (a negative residual).
    pub angles: BTreeMap<String, Vec<Option<[f64; 3]>>>,
}

impl ModelAngles {
    /// One angle point's samples (`LKneeAngles`), if the file has it.
    pub fn get(&self, name: &str) -> Option<&[Option<[f64; 3]>]> {
        self.angles.get(name).map(Vec::as_slice)
    }
}

/// The points POINT:ANGLES lists, with their stored values.
pub(crate) fn angles(c3d: &c3dio::C3d, records: &Records) -> ModelAngles {
    let Some(names) = records.get("POINT", "ANGLES").map(|r| r.strings()) else {
        return ModelAngles::default();
    };
    let points = &c3d.points;
    let mut out = BTreeMap::new();
    for name in names.iter().filter(|n| !n.is_empty()) {
        let Some(c) = points.labels.iter().position(|l| l.trim() == name) else {
            continue;
        };
        let samples = (0..points.points.rows())
            .map(|k| {
                let m = points.points.get(k, c)?;
                let v = m.point.map(f64::from);
                (m.residual >= 0.0 && v.iter().all(|x| x.is_finite())).then_some(v)
            })
            .collect();
        out.insert(name.clone(), samples);
    }
    ModelAngles { angles: out }
}
