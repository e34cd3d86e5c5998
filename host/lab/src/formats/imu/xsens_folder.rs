//! A folder of Xsens MT Manager exports of one trial: every `<prefix>_<sensor>.txt` in it
//! (the prefix MT Manager gives a trial, `MT_012005D6_009-001`), read by [`super::xsens_mt`].
//! Files of unequal length are kept as they are: each sensor keeps its own samples and times
//! (MT Manager starts every file of a trial at the same packet, so their clocks agree).

use super::error::ImuFileError;
use super::series::ImuSeries;
use super::xsens_mt;
use std::path::Path;

/// The trial's files in `dir`, in sensor-name order; `prefix` None: the prefix every `MT_*.txt`
/// in the folder shares (an error where they share none, naming the prefixes found).
pub fn read(dir: &Path, prefix: Option<&str>) -> Result<Vec<ImuSeries>, ImuFileError> {
    let entries = std::fs::read_dir(dir).map_err(|source| ImuFileError::Read {
        path: dir.to_path_buf(),
        source,
    })?;
    let mut files: Vec<std::path::PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|e| e.eq_ignore_ascii_case("txt")))
        .filter(|p| p.is_file())
        .collect();
    files.sort();
    let trial_of = |p: &Path| -> Option<String> {
        let stem = p.file_stem()?.to_string_lossy().into_owned();
        Some(stem.rsplit_once('_')?.0.to_string())
    };
    let prefix = match prefix {
        Some(p) => p.to_string(),
        None => {
            let mut found: Vec<String> = files.iter().filter_map(|p| trial_of(p)).collect();
            found.sort();
            found.dedup();
            match found.as_slice() {
                [one] => one.clone(),
                [] => {
                    return Err(ImuFileError::Folder {
                        path: dir.to_path_buf(),
                        message: "no MT Manager exports (<trial>_<sensor>.txt)".into(),
                    })
                }
                many => {
                    return Err(ImuFileError::Folder {
                        path: dir.to_path_buf(),
                        message: format!(
                            "exports of {} trials ({}): name the one to import",
                            many.len(),
                            many.join(", ")
                        ),
                    })
                }
            }
        }
    };
    let mine: Vec<_> = files
        .iter()
        .filter(|p| trial_of(p).as_deref() == Some(prefix.as_str()))
        .collect();
    if mine.is_empty() {
        return Err(ImuFileError::Folder {
            path: dir.to_path_buf(),
            message: format!("no file {prefix}_<sensor>.txt"),
        });
    }
    mine.into_iter().map(|p| xsens_mt::read(p)).collect()
}
