//! BROAD trials (Laidig, Caruso, Cereatti, Seel, *Data* 6(7):72, 2021): the dataset's own
//! MATLAB v5 `.mat` files and `trials.json`, read with the `matfile` crate.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One trial, row-major (one entry per sample).
#[derive(Clone, Debug)]
pub struct Trial {
    /// File stem, e.g. `01_undisturbed_slow_rotation_A`.
    pub name: String,
    pub gyr: Vec<[f64; 3]>,
    pub acc: Vec<[f64; 3]>,
    pub mag: Vec<[f64; 3]>,
    /// Reference sensor-to-ENU orientation (w, x, y, z); NaN where the markers were lost.
    pub opt_quat: Vec<[f64; 4]>,
    /// The samples to score.
    pub movement: Vec<bool>,
    /// Hz.
    pub sampling_rate: f64,
}

impl Trial {
    pub fn len(&self) -> usize {
        self.gyr.len()
    }
    pub fn is_empty(&self) -> bool {
        self.gyr.is_empty()
    }
}

/// A reading error; the message names the file.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum BroadError {
    /// The file or folder could not be read at all.
    #[error("cannot read {path}: {source}")]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// The file was read but is not what a BROAD trial holds.
    #[error("{path}: {msg}")]
    Invalid { path: PathBuf, msg: String },
}

fn invalid(path: &Path, msg: impl Into<String>) -> BroadError {
    BroadError::Invalid {
        path: path.to_path_buf(),
        msg: msg.into(),
    }
}

/// The values of a numeric array as f64, column-major, and its size.
fn numeric(
    mat: &matfile::MatFile,
    name: &str,
    path: &Path,
) -> Result<(Vec<f64>, Vec<usize>), BroadError> {
    use matfile::NumericData as D;
    let a = mat
        .find_by_name(name)
        .ok_or_else(|| invalid(path, format!("no variable `{name}`")))?;
    let v: Vec<f64> = match a.data() {
        D::Double { real, .. } => real.clone(),
        D::Single { real, .. } => real.iter().map(|&x| x as f64).collect(),
        D::UInt8 { real, .. } => real.iter().map(|&x| x as f64).collect(),
        D::Int8 { real, .. } => real.iter().map(|&x| x as f64).collect(),
        D::UInt16 { real, .. } => real.iter().map(|&x| x as f64).collect(),
        D::Int16 { real, .. } => real.iter().map(|&x| x as f64).collect(),
        D::UInt32 { real, .. } => real.iter().map(|&x| x as f64).collect(),
        D::Int32 { real, .. } => real.iter().map(|&x| x as f64).collect(),
        D::UInt64 { real, .. } => real.iter().map(|&x| x as f64).collect(),
        D::Int64 { real, .. } => real.iter().map(|&x| x as f64).collect(),
    };
    Ok((v, a.size().clone()))
}

/// An N×C matrix as rows; also accepts C×N.
fn rows<const C: usize>(
    mat: &matfile::MatFile,
    name: &str,
    path: &Path,
) -> Result<Vec<[f64; C]>, BroadError> {
    let (v, size) = numeric(mat, name, path)?;
    let (n, transposed) = match size.as_slice() {
        [n, c] if *c == C => (*n, false),
        [c, n] if *c == C => (*n, true),
        _ => {
            return Err(invalid(
                path,
                format!("`{name}` has size {size:?}, expected N×{C}"),
            ))
        }
    };
    if v.len() != n * C {
        return Err(invalid(
            path,
            format!("`{name}` holds {} values, expected {}", v.len(), n * C),
        ));
    }
    Ok((0..n)
        .map(|i| {
            core::array::from_fn(|j| {
                if transposed {
                    v[i * C + j]
                } else {
                    v[j * n + i]
                }
            })
        })
        .collect())
}

/// Reads one trial file.
pub fn read_trial(path: &Path) -> Result<Trial, BroadError> {
    let bytes = std::fs::read(path).map_err(|source| BroadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let mat = matfile::MatFile::parse(bytes.as_slice())
        .map_err(|e| invalid(path, format!("not a readable MATLAB v5 file ({e})")))?;
    let gyr = rows::<3>(&mat, "imu_gyr", path)?;
    let acc = rows::<3>(&mat, "imu_acc", path)?;
    let mag = rows::<3>(&mat, "imu_mag", path)?;
    let opt_quat = rows::<4>(&mat, "opt_quat", path)?;
    let (mv, _) = numeric(&mat, "movement", path)?;
    let (rate, _) = numeric(&mat, "sampling_rate", path)?;
    let n = gyr.len();
    for (what, len) in [
        ("imu_acc", acc.len()),
        ("imu_mag", mag.len()),
        ("opt_quat", opt_quat.len()),
        ("movement", mv.len()),
    ] {
        if len != n {
            return Err(invalid(
                path,
                format!("`{what}` has {len} samples, `imu_gyr` has {n}"),
            ));
        }
    }
    let sampling_rate = match rate.as_slice() {
        [r] if r.is_finite() && *r > 0.0 => *r,
        _ => {
            return Err(invalid(
                path,
                format!("`sampling_rate` is {rate:?}, expected one positive number"),
            ))
        }
    };
    if n == 0 {
        return Err(invalid(path, "no samples"));
    }
    let name = path
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    Ok(Trial {
        name,
        gyr,
        acc,
        mag,
        opt_quat,
        movement: mv.iter().map(|&m| m != 0.0).collect(),
        sampling_rate,
    })
}

/// `trials.json`: the groups each trial belongs to, in the file's group order.
#[derive(Clone, Debug, Default)]
pub struct TrialGroups {
    /// Group names in the order `trials.json` lists them.
    pub groups: Vec<String>,
    /// Trial name → its groups.
    pub trials: BTreeMap<String, Vec<String>>,
}

/// Reads `trials.json`.
pub fn read_groups(path: &Path) -> Result<TrialGroups, BroadError> {
    let text = std::fs::read_to_string(path).map_err(|source| BroadError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| invalid(path, format!("not valid JSON ({e})")))?;
    let mut out = TrialGroups::default();
    if let Some(gs) = v.get("groups").and_then(|g| g.as_array()) {
        for g in gs {
            let name = g
                .get("name")
                .and_then(|n| n.as_str())
                .ok_or_else(|| invalid(path, "a group without a \"name\""))?;
            out.groups.push(name.to_string());
        }
    }
    let trials = v
        .get("trials")
        .and_then(|t| t.as_object())
        .ok_or_else(|| invalid(path, "no \"trials\" object"))?;
    for (name, t) in trials {
        let groups = t
            .get("groups")
            .and_then(|g| g.as_array())
            .ok_or_else(|| invalid(path, format!("trial `{name}` has no \"groups\" list")))?;
        let groups = groups
            .iter()
            .map(|g| g.as_str().map(str::to_string))
            .collect::<Option<Vec<_>>>()
            .ok_or_else(|| {
                invalid(
                    path,
                    format!("trial `{name}`: a group that is not a string"),
                )
            })?;
        for g in &groups {
            if !out.groups.contains(g) {
                out.groups.push(g.clone());
            }
        }
        out.trials.insert(name.clone(), groups);
    }
    Ok(out)
}

/// The `.mat` files in `dir`, sorted by name.
pub fn trial_files(dir: &Path) -> Result<Vec<PathBuf>, BroadError> {
    let rd = std::fs::read_dir(dir).map_err(|source| BroadError::Io {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut files: Vec<PathBuf> = rd
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "mat"))
        .collect();
    files.sort();
    if files.is_empty() {
        return Err(invalid(dir, "no .mat trial files"));
    }
    Ok(files)
}
