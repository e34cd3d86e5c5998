//! An analysis folder (`stride analyze --out`): the files stride writes there, the manifest
//! (`manifest.json`) that says what produced them, and clearing a previous analysis's files
//! before a new one is written — so a folder re-used for another recording never mixes the old
//! results with the new (the report would plot the old joint moments as the new ones).
//!
//! - [`prepare`]: creates the folder, or clears the outputs its manifest lists; a folder holding
//!   files of stride's names but no manifest (written by hand, or by a stride before manifests)
//!   is refused unless forced.
//! - [`write_manifest`]: after the analysis, what produced the files: stride's version, the
//!   command's inputs (path, size, modification time), when, and the files written.
//!
//! Only the file names in [`OUTPUTS`] are ever removed, whatever a manifest says.

use std::path::{Path, PathBuf};

/// The manifest's file name.
pub const MANIFEST: &str = "manifest.json";

/// Every file an analysis of a recording or of a trial, or the report, writes into its folder.
pub const OUTPUTS: [&str; 16] = [
    "joint_angles.mot",
    "hub_grf.mot",
    "gait_events.csv",
    "metrics.json",
    "session.json",
    "reference_grf.mot",
    "model_coordinates.mot",
    "muscle_forces.sto",
    "joint_reactions.sto",
    "predicted_grf.mot",
    "inverse_dynamics.sto",
    "activations.sto",
    "moment_arms.csv",
    "mt_length.csv",
    "timing.json",
    "report.html",
];

/// Why a folder cannot take an analysis.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FolderError {
    /// Files of stride's output names, without a manifest saying stride wrote them.
    #[error(
        "{}: holds {} without a {MANIFEST} saying this stride wrote them: give another --out, or --force to replace them",
        dir.display(),
        files.join(", ")
    )]
    NotOurs { dir: PathBuf, files: Vec<String> },
    /// The folder's path names something that is not a folder.
    #[error("{}: is a file, not a folder: give a folder (new or an earlier analysis's) for --out", dir.display())]
    NotAFolder { dir: PathBuf },
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
}

/// Readies `dir` for a new analysis: creates it, or removes the outputs of the analysis its
/// manifest describes (and the report made from them); a file of an output's name that the
/// manifest does not list (or every one, without a manifest) is refused, or with `force`
/// removed too. Returns the names removed.
pub fn prepare(dir: &Path, force: bool) -> Result<Vec<String>, FolderError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| FolderError::Io { path, source }
    };
    if dir.exists() && !dir.is_dir() {
        return Err(FolderError::NotAFolder {
            dir: dir.to_path_buf(),
        });
    }
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let present: Vec<&str> = OUTPUTS
        .iter()
        .copied()
        .filter(|n| dir.join(n).is_file())
        .collect();
    let manifest = dir.join(MANIFEST);
    let listed = match std::fs::read_to_string(&manifest) {
        Ok(text) => Some(listed_files(&text)),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
        Err(e) => return Err(io(&manifest)(e)),
    };
    // Ours: what the manifest lists, and the report made from it. Anything else of an
    // output's name is someone else's, replaced only when forced.
    let ours = |n: &&str| {
        listed
            .as_ref()
            .is_some_and(|l| *n == "report.html" || l.iter().any(|x| x == n))
    };
    let foreign: Vec<String> = present
        .iter()
        .filter(|n| !ours(n))
        .map(|s| s.to_string())
        .collect();
    if !force && !foreign.is_empty() {
        return Err(FolderError::NotOurs {
            dir: dir.to_path_buf(),
            files: foreign,
        });
    }
    let remove = present;
    for n in &remove {
        let p = dir.join(n);
        std::fs::remove_file(&p).map_err(io(&p))?;
    }
    if listed.is_some() {
        std::fs::remove_file(&manifest).map_err(io(&manifest))?;
    }
    Ok(remove.into_iter().map(String::from).collect())
}

/// The output names a manifest lists (nothing from a manifest that does not parse).
fn listed_files(text: &str) -> Vec<String> {
    let v: serde_json::Value = serde_json::from_str(text).unwrap_or_default();
    v["files"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|f| f.as_str())
                .filter(|f| OUTPUTS.contains(f))
                .map(String::from)
                .collect()
        })
        .unwrap_or_default()
}

/// Writes `dir/manifest.json`: stride's version, the inputs (`what`, path) with their size and
/// modification time, the time of writing, and the files written (their names in `dir`).
pub fn write_manifest(
    dir: &Path,
    command: &str,
    inputs: &[(&str, &Path)],
    written: &[PathBuf],
) -> std::io::Result<()> {
    let unix_s = |t: std::time::SystemTime| {
        t.duration_since(std::time::UNIX_EPOCH)
            .map(|d| d.as_secs())
            .ok()
    };
    let inputs: Vec<serde_json::Value> = inputs
        .iter()
        .map(|(what, p)| {
            let meta = std::fs::metadata(p).ok();
            serde_json::json!({
                "what": what,
                "path": p.display().to_string(),
                "bytes": meta.as_ref().map(|m| m.len()),
                "modified_unix_s": meta.and_then(|m| m.modified().ok()).and_then(unix_s),
            })
        })
        .collect();
    let files: Vec<String> = written
        .iter()
        .filter_map(|p| p.file_name())
        .map(|n| n.to_string_lossy().into_owned())
        .collect();
    let v = serde_json::json!({
        "producer": format!("stride {}", env!("CARGO_PKG_VERSION")),
        "command": command,
        "inputs": inputs,
        "written_unix_s": unix_s(std::time::SystemTime::now()),
        "files": files,
    });
    let text = serde_json::to_string_pretty(&v).map_err(std::io::Error::other)?;
    stride_lab::atomic::write_bytes(dir.join(MANIFEST), text + "\n")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("stride-folder-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        d
    }

    #[test]
    fn a_reused_folder_loses_the_last_analysis_files_and_keeps_the_rest() {
        let d = scratch("reused");
        assert!(prepare(&d, false).expect("new").is_empty());
        for f in [
            "joint_angles.mot",
            "inverse_dynamics.sto",
            "report.html",
            "notes.txt",
        ] {
            std::fs::write(d.join(f), "old").expect("write");
        }
        write_manifest(
            &d,
            "analyze",
            &[("the recording", Path::new("/nonexistent/a.rec"))],
            &[d.join("joint_angles.mot"), d.join("inverse_dynamics.sto")],
        )
        .expect("manifest");
        let mut removed = prepare(&d, false).expect("ours");
        removed.sort();
        assert_eq!(
            removed,
            vec!["inverse_dynamics.sto", "joint_angles.mot", "report.html"]
        );
        assert!(d.join("notes.txt").is_file(), "not ours: kept");
        assert!(!d.join(MANIFEST).exists());
    }

    #[test]
    fn outputs_without_a_manifest_are_refused_unless_forced() {
        let d = scratch("foreign");
        std::fs::create_dir_all(&d).expect("dir");
        std::fs::write(d.join("muscle_forces.sto"), "someone's").expect("write");
        let e = prepare(&d, false).expect_err("refused");
        let msg = e.to_string();
        assert!(
            msg.contains("muscle_forces.sto") && msg.contains("--force"),
            "{msg}"
        );
        assert!(d.join("muscle_forces.sto").is_file(), "kept when refused");
        assert_eq!(
            prepare(&d, true).expect("forced"),
            vec!["muscle_forces.sto"]
        );
        assert!(!d.join("muscle_forces.sto").exists());
        // A file where the folder should be.
        let f = d.join("metrics.json");
        std::fs::write(&f, "{}").expect("write");
        let e = prepare(&f, false).expect_err("a file");
        assert!(matches!(e, FolderError::NotAFolder { .. }), "{e}");
        assert!(e.to_string().contains("is a file, not a folder"), "{e}");
    }

    #[test]
    fn a_manifest_cannot_make_prepare_remove_other_files() {
        let d = scratch("crafted");
        std::fs::create_dir_all(&d).expect("dir");
        std::fs::write(d.join("keep.mot"), "mine").expect("write");
        std::fs::write(
            d.join(MANIFEST),
            r#"{"files": ["keep.mot", "../keep.mot", "/etc/passwd"]}"#,
        )
        .expect("write");
        assert!(prepare(&d, false).expect("ours").is_empty());
        assert!(d.join("keep.mot").is_file());
        // An output's name the manifest does not list is not taken as ours.
        std::fs::write(d.join("timing.json"), "mine").expect("write");
        std::fs::write(d.join(MANIFEST), r#"{"files": ["hub_grf.mot"]}"#).expect("write");
        let e = prepare(&d, false).expect_err("refused");
        assert!(e.to_string().contains("timing.json"), "{e}");
        assert!(d.join("timing.json").is_file());
    }
}
