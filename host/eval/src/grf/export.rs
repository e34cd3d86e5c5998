//! The report as files: the JSON summary and each component's curves as CSV.

use super::component::GrfReport;
use crate::EvalError;
use std::path::{Path, PathBuf};

/// The JSON summary: `{"trial", "stances", "components": {"<name>": {"rho", "rmsd", "rrmsd",
/// "M", "P", "unit", "curves"}}}`, with `"warnings"` and `"not_checked"` where the checks have
/// any ([`crate::checks::Checks::add_to_json`]).
pub fn to_json(r: &GrfReport) -> serde_json::Value {
    let mut comps = serde_json::Map::new();
    for c in &r.components {
        let a = &c.agreement;
        comps.insert(
            c.name.to_string(),
            serde_json::json!({"rho": a.rho, "rmsd": a.rmsd, "rrmsd": a.rrmsd, "M": a.magnitude, "P": a.phase, "unit": c.unit, "curves": a.curves}),
        );
    }
    let mut json = serde_json::json!({"trial": r.trial, "stances": r.stances, "components": comps});
    r.checks.add_to_json(&mut json);
    json
}

/// Writes each component's curves as `<name>.csv` (one column pair per curve, each file
/// atomically) into `dir`;
/// returns the files written. [`EvalError::Io`] names the folder or file that failed.
pub fn write_curves(r: &GrfReport, dir: &Path) -> Result<Vec<PathBuf>, EvalError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| EvalError::Io { path, source }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let mut written = Vec::new();
    for c in &r.components {
        let path = dir.join(format!("{}.csv", c.name));
        let mut text = String::from("sample");
        for k in 0..c.curves.len() {
            text += &format!(",measured_{k},predicted_{k}");
        }
        text.push('\n');
        let len = c.curves.iter().map(|p| p.0.len()).max().unwrap_or(0);
        for i in 0..len {
            text += &i.to_string();
            for (m, p) in &c.curves {
                text += &format!(
                    ",{:.5},{:.5}",
                    m.get(i).copied().unwrap_or(f64::NAN),
                    p.get(i).copied().unwrap_or(f64::NAN)
                );
            }
            text.push('\n');
        }
        stride_lab::atomic::write_bytes(&path, text).map_err(io(&path))?;
        written.push(path);
    }
    Ok(written)
}
