//! Where the project's shared, read-only data lives for tests: `../shared/data` beside the
//! repository. With `CI=true` a missing folder is an error (the data must be there); otherwise
//! tests skip with a printed notice.

use std::path::PathBuf;

/// The repository's root folder.
pub fn repo_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..")
}

/// `../shared/data/<sub>` if it exists. Panics when `CI=true` and it is missing; otherwise prints
/// a notice and gives `None` (the caller skips).
pub fn shared_data(sub: &str) -> Option<PathBuf> {
    let dir = repo_root().join("../shared/data").join(sub);
    if dir.exists() {
        return Some(dir);
    }
    if std::env::var("CI").is_ok_and(|v| v == "true") {
        panic!("CI=true but the shared data {} is missing", dir.display());
    }
    eprintln!("notice: {} not found; skipping", dir.display());
    None
}
