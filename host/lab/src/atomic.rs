//! Writing an output file atomically: into a temporary file beside it (`.<name>.tmp-<pid>-<n>`),
//! flushed and synced, then renamed over the target. A reader sees the old file or the whole
//! new one, never a half-written file; a failure (an error or a panic of the writer, a full
//! disk) leaves the old file, or none, and no temporary file.
//!
//! - [`write`]: replace the target (or create it) with what a writer produces;
//! - [`write_bytes`]: the same for bytes at hand;
//! - [`create_new`]: create a file that must not exist yet (a recording is never overwritten).
//!
//! Where the target is a symbolic link, the file it points to is replaced and the link kept,
//! as writing through it would do. An existing target's permissions are kept.

use std::fs::File;
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};

/// Writes `path` with `write`, atomically: the old file stays until the new one is complete.
pub fn write(
    path: impl AsRef<Path>,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let target = resolve_link(path.as_ref());
    let tmp = write_temporary(&target, write)?;
    tmp.replace(&target)
}

/// Writes `bytes` to `path`, atomically (as [`write`]).
pub fn write_bytes(path: impl AsRef<Path>, bytes: impl AsRef<[u8]>) -> io::Result<()> {
    write(path, |w| w.write_all(bytes.as_ref()))
}

/// Creates `path` with `write`, atomically, refusing ([`io::ErrorKind::AlreadyExists`]) when a
/// file (or a link) of that name exists, before writing and again when the file is put in
/// place.
pub fn create_new(
    path: impl AsRef<Path>,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<()> {
    let path = path.as_ref();
    if path.symlink_metadata().is_ok() {
        return Err(already_exists(path));
    }
    let tmp = write_temporary(path, write)?;
    tmp.link_new(path)
}

/// A complete temporary file beside its target; removed when dropped unless put in place.
struct Temporary {
    path: PathBuf,
    placed: bool,
}

impl Drop for Temporary {
    fn drop(&mut self) {
        if !self.placed {
            let _ = std::fs::remove_file(&self.path);
        }
    }
}

impl Temporary {
    /// Renames the temporary file over `target`, keeping the target's permissions.
    fn replace(mut self, target: &Path) -> io::Result<()> {
        if let Ok(meta) = std::fs::metadata(target) {
            if meta.is_file() {
                std::fs::set_permissions(&self.path, meta.permissions())?;
            }
        }
        std::fs::rename(&self.path, target)?;
        self.placed = true;
        sync_folder(target);
        Ok(())
    }

    /// Puts the temporary file in place as `target`, which must not exist: a hard link fails
    /// when it does; where the file system has no hard links, a rename after a last look.
    fn link_new(self, target: &Path) -> io::Result<()> {
        match std::fs::hard_link(&self.path, target) {
            Ok(()) => {
                sync_folder(target);
                Ok(())
                // `self` is dropped: the temporary name goes, the file stays as `target`.
            }
            Err(e) if e.kind() == io::ErrorKind::AlreadyExists => Err(already_exists(target)),
            Err(_) if target.symlink_metadata().is_ok() => Err(already_exists(target)),
            Err(_) => self.replace(target),
        }
    }
}

/// Writes a temporary file beside `target` with `write`, flushed and synced to the disk.
fn write_temporary(
    target: &Path,
    write: impl FnOnce(&mut BufWriter<File>) -> io::Result<()>,
) -> io::Result<Temporary> {
    let path = temporary_name(target)?;
    let file = std::fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&path)?;
    // From here on the temporary file is removed on every way out, a panic of `write` included.
    let tmp = Temporary {
        path,
        placed: false,
    };
    let mut w = BufWriter::new(file);
    write(&mut w)?;
    let file = w.into_inner().map_err(io::IntoInnerError::into_error)?;
    file.sync_all()?;
    Ok(tmp)
}

/// `.<name>.tmp-<pid>-<n>` in the target's folder: unique in this process, and the same folder
/// (so one file system) for the rename.
fn temporary_name(target: &Path) -> io::Result<PathBuf> {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let name = target.file_name().ok_or_else(|| {
        io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("{}: not a file name", target.display()),
        )
    })?;
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    let tmp = format!(".{}.tmp-{}-{n}", name.to_string_lossy(), std::process::id());
    Ok(target.with_file_name(tmp))
}

/// The file a symbolic link at `path` points to (so the link stays a link); `path` itself
/// when it is not a link or points nowhere.
fn resolve_link(path: &Path) -> PathBuf {
    match path.symlink_metadata() {
        Ok(m) if m.file_type().is_symlink() => {
            std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf())
        }
        _ => path.to_path_buf(),
    }
}

/// Syncs the folder holding `target`, so the rename itself is on the disk (Unix; elsewhere,
/// and where the folder cannot be opened, the file's own sync has to do).
fn sync_folder(target: &Path) {
    #[cfg(unix)]
    {
        let dir = match target.parent() {
            Some(d) if !d.as_os_str().is_empty() => d,
            _ => Path::new("."),
        };
        if let Ok(d) = File::open(dir) {
            let _ = d.sync_all();
        }
    }
    #[cfg(not(unix))]
    let _ = target;
}

fn already_exists(path: &Path) -> io::Error {
    io::Error::new(
        io::ErrorKind::AlreadyExists,
        format!("{} exists already", path.display()),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh scratch folder for one test.
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("stride-atomic-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        dir
    }

    /// The names in `dir`, sorted.
    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(dir)
            .expect("reads")
            .map(|e| e.expect("entry").file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_write_replaces_the_file_whole() {
        let dir = scratch("replace");
        let p = dir.join("out.txt");
        write_bytes(&p, "old\n").expect("writes");
        write(&p, |w| {
            w.write_all(b"new ")?;
            w.write_all(b"content\n")
        })
        .expect("writes");
        assert_eq!(std::fs::read_to_string(&p).expect("reads"), "new content\n");
        assert_eq!(names(&dir), ["out.txt"]);
    }

    #[test]
    fn a_writer_that_fails_midway_leaves_the_old_file_and_no_temporary() {
        let dir = scratch("fails");
        let p = dir.join("metrics.json");
        write_bytes(&p, "the old run\n").expect("writes");
        // More than a BufWriter's buffer, so part of it reaches the temporary file first.
        let big = vec![b'x'; 64 * 1024];
        let err = write(&p, |w| {
            w.write_all(&big)?;
            Err(io::Error::other("the disk is full"))
        })
        .expect_err("fails");
        assert_eq!(err.to_string(), "the disk is full");
        assert_eq!(std::fs::read_to_string(&p).expect("reads"), "the old run\n");
        assert_eq!(names(&dir), ["metrics.json"]);
        // And where there was no file, there is none after.
        let q = dir.join("new.csv");
        assert!(write(&q, |w| {
            w.write_all(&big)?;
            Err(io::Error::other("cut"))
        })
        .is_err());
        assert_eq!(names(&dir), ["metrics.json"]);
    }

    #[test]
    fn a_writer_that_panics_leaves_no_temporary() {
        let dir = scratch("panics");
        let p = dir.join("out.sto");
        let r = std::panic::catch_unwind(|| {
            write(&p, |w| {
                w.write_all(&[b'y'; 20_000])?;
                panic!("a bug in the writer")
            })
        });
        assert!(r.is_err());
        assert!(names(&dir).is_empty(), "{:?}", names(&dir));
    }

    #[test]
    fn create_new_refuses_an_existing_file_and_keeps_it() {
        let dir = scratch("create");
        let p = dir.join("walk.rec");
        create_new(&p, |w| w.write_all(b"first")).expect("creates");
        let err = create_new(&p, |w| w.write_all(b"second")).expect_err("exists");
        assert_eq!(err.kind(), io::ErrorKind::AlreadyExists);
        assert_eq!(std::fs::read(&p).expect("reads"), b"first");
        assert_eq!(names(&dir), ["walk.rec"]);
    }

    #[cfg(unix)]
    #[test]
    fn a_link_stays_a_link_and_its_file_is_replaced() {
        let dir = scratch("link");
        let file = dir.join("real.csv");
        let link = dir.join("link.csv");
        write_bytes(&file, "old").expect("writes");
        std::os::unix::fs::symlink(&file, &link).expect("links");
        write_bytes(&link, "new").expect("writes");
        assert!(link
            .symlink_metadata()
            .expect("meta")
            .file_type()
            .is_symlink());
        assert_eq!(std::fs::read_to_string(&file).expect("reads"), "new");
        assert_eq!(names(&dir), ["link.csv", "real.csv"]);
    }
}
