//! Moment arms of the built-in model against a reference model's, over the reference's poses.
//!
//! Reads a reference geometry folder as produced by OpenSim (`q_ik.csv`: time and coordinates in
//! radians / metres; `moment_arms.csv`: time, muscle, coordinate, moment arm in m;
//! `muscles.csv`: name, class, max isometric force, …), puts the built-in model in each pose
//! (coordinates matched by name) and compares, for the hip, knee and ankle flexion coordinates of
//! both legs: each muscle path of the same name, and each anatomical group's strength-weighted
//! mean moment arm `Σ r_i F0_i / Σ F0_i` (each model with its own strengths) and summed capacity
//! `Σ r_i F0_i`. Differences are RMS over the poses, in mm.

use crate::kinematics::{geometry, Geometry, GeometryWork};
use crate::Model;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

/// Why the built-in model cannot be compared with a reference.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum CompareError {
    /// A reference file that cannot be read.
    #[error("{file}: cannot read: {err}")]
    Read {
        file: PathBuf,
        #[source]
        err: std::io::Error,
    },
    /// A reference file that does not hold what it should, at `line`.
    #[error("{file}:{line}: {msg}")]
    Format {
        file: PathBuf,
        line: usize,
        msg: String,
    },
}

/// Anatomical groups whose moment arms are compared, per flexion coordinate (right-side
/// names; `_l` is substituted for the left leg).
pub const GROUPS: &[(&str, &str, &[&str])] = &[
    (
        "hip_flexion",
        "flexors",
        &["iliacus", "psoas", "rect_fem", "sar", "tfl", "pect"],
    ),
    (
        "hip_flexion",
        "extensors",
        &[
            "glut_max1",
            "glut_max2",
            "glut_max3",
            "semimem",
            "semiten",
            "bifemlh",
            "add_mag3",
        ],
    ),
    (
        "knee_angle",
        "flexors",
        &[
            "semimem", "semiten", "bifemlh", "bifemsh", "sar", "grac", "med_gas", "lat_gas",
        ],
    ),
    (
        "knee_angle",
        "extensors",
        &["rect_fem", "vas_med", "vas_int", "vas_lat"],
    ),
    (
        "ankle_angle",
        "plantarflexors",
        &[
            "med_gas", "lat_gas", "soleus", "tib_post", "flex_dig", "flex_hal", "per_long",
            "per_brev",
        ],
    ),
    (
        "ankle_angle",
        "dorsiflexors",
        &["tib_ant", "ext_dig", "ext_hal", "per_tert"],
    ),
];

/// The compared flexion coordinates (right-side names).
pub const JOINTS: [&str; 3] = ["hip_flexion", "knee_angle", "ankle_angle"];

#[derive(Clone, Debug)]
pub struct MuscleDiff {
    pub muscle: String,
    pub coordinate: String,
    pub rms_mm: f64,
    pub mean_reference_mm: f64,
    pub mean_builtin_mm: f64,
}

#[derive(Clone, Debug)]
pub struct GroupDiff {
    pub coordinate: String,
    pub group: String,
    /// RMS difference of the strength-weighted mean moment arms.
    pub rms_mm: f64,
    pub mean_reference_mm: f64,
    pub mean_builtin_mm: f64,
    /// Mean over poses of Σ r F0, N·m.
    pub capacity_reference_nm: f64,
    pub capacity_builtin_nm: f64,
}

#[derive(Clone, Debug)]
pub struct Comparison {
    pub frames: usize,
    pub muscles: Vec<MuscleDiff>,
    pub groups: Vec<GroupDiff>,
    /// Per coordinate: RMS over all matched muscles and frames, mm.
    pub joints: Vec<(String, f64, usize)>,
}

struct Reference {
    coord_names: Vec<String>,
    /// Per frame: coordinate values.
    q: Vec<Vec<f64>>,
    /// (frame, muscle, coordinate) -> moment arm.
    arms: HashMap<(usize, String, String), f64>,
    f0: HashMap<String, f64>,
}

fn read(file: &Path) -> Result<String, CompareError> {
    std::fs::read_to_string(file).map_err(|err| CompareError::Read {
        file: file.to_path_buf(),
        err,
    })
}

fn bad(file: &Path, line: usize, msg: impl Into<String>) -> CompareError {
    CompareError::Format {
        file: file.to_path_buf(),
        line,
        msg: msg.into(),
    }
}

fn number(file: &Path, line: usize, s: &str) -> Result<f64, CompareError> {
    s.trim()
        .parse::<f64>()
        .map_err(|_| bad(file, line, format!("'{s}' is not a number")))
}

fn load(dir: &Path) -> Result<Reference, CompareError> {
    let qf = dir.join("q_ik.csv");
    let text = read(&qf)?;
    let mut lines = text.lines();
    let header = lines.next().ok_or_else(|| bad(&qf, 1, "empty file"))?;
    let cols: Vec<String> = header.split(',').map(|s| s.trim().to_string()).collect();
    if cols.first().map(String::as_str) != Some("time") {
        return Err(bad(&qf, 1, "first column must be 'time'"));
    }
    let mut times = Vec::new();
    let mut q = Vec::new();
    for (i, l) in lines.enumerate() {
        if l.trim().is_empty() {
            continue;
        }
        let v: Vec<&str> = l.split(',').collect();
        if v.len() != cols.len() {
            return Err(bad(
                &qf,
                i + 2,
                format!("{} fields, header has {}", v.len(), cols.len()),
            ));
        }
        times.push(number(&qf, i + 2, v[0])?);
        q.push(
            v[1..]
                .iter()
                .map(|s| number(&qf, i + 2, s))
                .collect::<Result<Vec<f64>, _>>()?,
        );
    }
    let frame_of = |t: f64| times.iter().position(|&x| (x - t).abs() < 1e-6);
    let mf = dir.join("moment_arms.csv");
    let text = read(&mf)?;
    let mut arms = HashMap::new();
    for (i, l) in text.lines().enumerate().skip(1) {
        if l.trim().is_empty() {
            continue;
        }
        let v: Vec<&str> = l.split(',').collect();
        if v.len() != 4 {
            return Err(bad(
                &mf,
                i + 1,
                "expected time,muscle,coordinate,moment_arm_m",
            ));
        }
        let t = number(&mf, i + 1, v[0])?;
        let f =
            frame_of(t).ok_or_else(|| bad(&mf, i + 1, format!("time {t} is not in q_ik.csv")))?;
        arms.insert(
            (f, v[1].trim().to_string(), v[2].trim().to_string()),
            number(&mf, i + 1, v[3])?,
        );
    }
    let sf = dir.join("muscles.csv");
    let text = read(&sf)?;
    let mut f0 = HashMap::new();
    for (i, l) in text.lines().enumerate().skip(1) {
        let v: Vec<&str> = l.split(',').collect();
        if v.len() < 3 {
            if l.trim().is_empty() {
                continue;
            }
            return Err(bad(&sf, i + 1, "expected name,class,max_isometric_force,…"));
        }
        f0.insert(v[0].trim().to_string(), number(&sf, i + 1, v[2])?);
    }
    Ok(Reference {
        coord_names: cols[1..].to_vec(),
        q,
        arms,
        f0,
    })
}

fn rms(d: &[f64]) -> f64 {
    (d.iter().map(|x| x * x).sum::<f64>() / d.len().max(1) as f64).sqrt()
}

fn mean(d: &[f64]) -> f64 {
    d.iter().sum::<f64>() / d.len().max(1) as f64
}

/// Compares `model`'s moment arms with the reference folder's (see the module documentation).
pub fn compare(model: &Model, dir: &Path) -> Result<Comparison, CompareError> {
    let r = load(dir)?;
    let nf = r.q.len();
    // Built-in moment arms per frame: (muscle, coordinate) -> value.
    let mut mine: Vec<HashMap<(String, String), f64>> = Vec::with_capacity(nf);
    let mut work = GeometryWork::default();
    let mut g = Geometry::default();
    for qf in &r.q {
        let mut q = model.default_q();
        for (k, name) in r.coord_names.iter().enumerate() {
            if let Some(c) = model.coordinate_index(name) {
                q[c] = qf[k];
            }
        }
        geometry(model, &q, &mut work, &mut g);
        let mut h = HashMap::new();
        for (i, m) in model.muscles.iter().enumerate() {
            for (pos, &c) in m.spanned.iter().enumerate() {
                h.insert(
                    (m.name.clone(), model.coordinates[c].name.clone()),
                    g.moment_arms[i][pos],
                );
            }
        }
        mine.push(h);
    }
    let my_f0: HashMap<&str, f64> = model
        .muscles
        .iter()
        .map(|m| (m.name.as_str(), m.max_isometric_force))
        .collect();
    let mut muscles = Vec::new();
    let mut joints = Vec::new();
    for side in ["r", "l"] {
        for j in JOINTS {
            let coord = format!("{j}_{side}");
            let mut pooled = Vec::new();
            let mut names: Vec<&String> = r
                .arms
                .keys()
                .filter(|(f, _, c)| *f == 0 && *c == coord)
                .map(|(_, m, _)| m)
                .filter(|m| my_f0.contains_key(m.as_str()))
                .collect();
            names.sort();
            for m in names {
                let (mut d, mut a, mut b) = (Vec::new(), Vec::new(), Vec::new());
                for (f, mf) in mine.iter().enumerate() {
                    let Some(&ra) = r.arms.get(&(f, m.clone(), coord.clone())) else {
                        continue;
                    };
                    let ma = mf.get(&(m.clone(), coord.clone())).copied().unwrap_or(0.0);
                    d.push((ma - ra) * 1000.0);
                    a.push(ra * 1000.0);
                    b.push(ma * 1000.0);
                }
                pooled.extend_from_slice(&d);
                muscles.push(MuscleDiff {
                    muscle: m.clone(),
                    coordinate: coord.clone(),
                    rms_mm: rms(&d),
                    mean_reference_mm: mean(&a),
                    mean_builtin_mm: mean(&b),
                });
            }
            let n = pooled.len();
            joints.push((coord.clone(), rms(&pooled), n));
        }
    }
    let mut groups = Vec::new();
    for side in ["r", "l"] {
        for (j, group, members) in GROUPS {
            let coord = format!("{j}_{side}");
            let (mut d, mut a, mut b, mut ca, mut cb) = (vec![], vec![], vec![], vec![], vec![]);
            for (f, mf) in mine.iter().enumerate() {
                let (mut sr, mut sfr, mut sm, mut sfm) = (0.0, 0.0, 0.0, 0.0);
                for base in members.iter() {
                    let name = format!("{base}_{side}");
                    if let (Some(&ra), Some(&fr)) = (
                        r.arms.get(&(f, name.clone(), coord.clone())),
                        r.f0.get(&name),
                    ) {
                        sr += ra * fr;
                        sfr += fr;
                    }
                    if let Some(&fm) = my_f0.get(name.as_str()) {
                        sm += mf
                            .get(&(name.clone(), coord.clone()))
                            .copied()
                            .unwrap_or(0.0)
                            * fm;
                        sfm += fm;
                    }
                }
                if sfr > 0.0 && sfm > 0.0 {
                    let (ar, am) = (sr / sfr * 1000.0, sm / sfm * 1000.0);
                    d.push(am - ar);
                    a.push(ar);
                    b.push(am);
                    ca.push(sr);
                    cb.push(sm);
                }
            }
            groups.push(GroupDiff {
                coordinate: coord,
                group: (*group).into(),
                rms_mm: rms(&d),
                mean_reference_mm: mean(&a),
                mean_builtin_mm: mean(&b),
                capacity_reference_nm: mean(&ca),
                capacity_builtin_nm: mean(&cb),
            });
        }
    }
    Ok(Comparison {
        frames: nf,
        muscles,
        groups,
        joints,
    })
}

impl Comparison {
    /// The comparison as JSON (serde_json values).
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::json;
        json!({
            "frames": self.frames,
            "joints": self.joints.iter().map(|(c, r, n)| json!({"coordinate": c, "rms_mm": r, "samples": n})).collect::<Vec<_>>(),
            "groups": self.groups.iter().map(|g| json!({
                "coordinate": g.coordinate, "group": g.group, "rms_mm": g.rms_mm,
                "mean_reference_mm": g.mean_reference_mm, "mean_builtin_mm": g.mean_builtin_mm,
                "capacity_reference_nm": g.capacity_reference_nm, "capacity_builtin_nm": g.capacity_builtin_nm,
            })).collect::<Vec<_>>(),
            "muscles": self.muscles.iter().map(|m| json!({
                "muscle": m.muscle, "coordinate": m.coordinate, "rms_mm": m.rms_mm,
                "mean_reference_mm": m.mean_reference_mm, "mean_builtin_mm": m.mean_builtin_mm,
            })).collect::<Vec<_>>(),
        })
    }
}
