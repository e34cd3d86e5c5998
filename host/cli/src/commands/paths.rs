//! Outputs that would replace inputs: each command that reads files and writes files lists
//! both in [`Files`] and calls [`Files::check`] before any work; an output that is one of the
//! inputs (by the file itself where it exists: `./v.rec`, `v.rec`, a symbolic or hard link to
//! it are one file), or the same file as another output, is bad usage (exit 2) naming both.

use super::CliError;
use std::path::{Path, PathBuf};

/// What a command reads and writes, each with the option or argument it came from.
#[derive(Debug, Default)]
pub struct Files {
    inputs: Vec<(String, PathBuf)>,
    outputs: Vec<(String, PathBuf)>,
    /// Folders the command writes files into whose names it learns only as it runs: the
    /// option, the folder, the files' extension, and whether its subfolders are written too.
    folders: Vec<(String, PathBuf, &'static str, bool)>,
}

impl Files {
    pub fn new() -> Files {
        Files::default()
    }

    /// A file the command reads (`what`: the option or argument, e.g. `the recording`).
    pub fn input(mut self, what: impl Into<String>, path: impl AsRef<Path>) -> Files {
        self.inputs.push((what.into(), path.as_ref().to_path_buf()));
        self
    }

    /// A file the command reads when the option is given.
    pub fn input_opt(self, what: impl Into<String>, path: Option<impl AsRef<Path>>) -> Files {
        match path {
            Some(p) => self.input(what, p),
            None => self,
        }
    }

    /// Every file directly in `dir` (a folder the command reads, e.g. a reference folder);
    /// nothing when it cannot be listed.
    pub fn inputs_in(mut self, what: &str, dir: &Path) -> Files {
        if let Ok(entries) = std::fs::read_dir(dir) {
            for e in entries.flatten() {
                let p = e.path();
                if p.is_file() {
                    self.inputs.push((what.to_string(), p));
                }
            }
        }
        self
    }

    /// A file the command writes (`what`: the option, e.g. `-o`).
    pub fn output(mut self, what: impl Into<String>, path: impl AsRef<Path>) -> Files {
        self.outputs
            .push((what.into(), path.as_ref().to_path_buf()));
        self
    }

    /// A file the command writes when the option is given.
    pub fn output_opt(self, what: impl Into<String>, path: Option<impl AsRef<Path>>) -> Files {
        match path {
            Some(p) => self.output(what, p),
            None => self,
        }
    }

    /// The files `names` the command writes into the folder `dir` (given by `what`).
    pub fn outputs_in<S: AsRef<str>>(
        mut self,
        what: &str,
        dir: &Path,
        names: impl IntoIterator<Item = S>,
    ) -> Files {
        for n in names {
            self.outputs.push((what.to_string(), dir.join(n.as_ref())));
        }
        self
    }

    /// A folder the command writes `*.<ext>` files into, their names known only as it runs
    /// (`recursive`: in its subfolders too); an input there with that extension counts as an
    /// output.
    pub fn outputs_named_later(
        mut self,
        what: &str,
        dir: Option<&Path>,
        ext: &'static str,
        recursive: bool,
    ) -> Files {
        if let Some(d) = dir {
            self.folders
                .push((what.to_string(), d.to_path_buf(), ext, recursive));
        }
        self
    }

    /// Refuses (bad usage) an output that is an input or another output, naming both.
    pub fn check(&self) -> Result<(), CliError> {
        for (i, (ow, o)) in self.outputs.iter().enumerate() {
            if let Some((iw, ip)) = self.inputs.iter().find(|(_, p)| same_file(o, p)) {
                return Err(overwrites(ow, o, iw, ip));
            }
            if let Some((w2, o2)) = self.outputs[..i].iter().find(|(_, p)| same_file(o, p)) {
                return Err(CliError::Usage(format!(
                    "{ow} {} and {w2} {} are the same file: give each output its own",
                    o.display(),
                    o2.display()
                )));
            }
        }
        for (ow, dir, ext, recursive) in &self.folders {
            let hit = self.inputs.iter().find(|(_, p)| {
                p.extension().is_some_and(|e| e == *ext) && is_inside(p, dir, *recursive)
            });
            if let Some((iw, ip)) = hit {
                return Err(overwrites(ow, dir, iw, ip));
            }
        }
        Ok(())
    }
}

fn overwrites(ow: &str, o: &Path, iw: &str, ip: &Path) -> CliError {
    CliError::Usage(format!(
        "{ow} {} would overwrite {iw} {}: give an output that is not an input",
        o.display(),
        ip.display()
    ))
}

/// Whether `a` and `b` are one file: the same file where both exist (on Unix the same device
/// and inode, so hard links too), else the same canonical path.
pub fn same_file(a: &Path, b: &Path) -> bool {
    #[cfg(unix)]
    if let (Ok(ma), Ok(mb)) = (std::fs::metadata(a), std::fs::metadata(b)) {
        use std::os::unix::fs::MetadataExt;
        return ma.dev() == mb.dev() && ma.ino() == mb.ino();
    }
    resolved(a) == resolved(b)
}

/// Whether the file `p` is in the folder `dir` (or below it, with `recursive`).
fn is_inside(p: &Path, dir: &Path, recursive: bool) -> bool {
    let (p, dir) = (resolved(p), resolved(dir));
    match p.parent() {
        Some(parent) if recursive => parent.starts_with(&dir),
        Some(parent) => parent == dir,
        None => false,
    }
}

/// `p` made absolute with every link and `..` resolved, as far as it exists: the canonical
/// path of its nearest existing ancestor, then the rest of its components (`..` taking one
/// off, `.` none: a folder that does not exist is no link).
pub fn resolved(p: &Path) -> PathBuf {
    use std::path::Component;
    let abs = std::path::absolute(p).unwrap_or_else(|_| p.to_path_buf());
    let parts: Vec<Component> = abs.components().collect();
    for k in (1..=parts.len()).rev() {
        let Ok(mut out) = std::fs::canonicalize(parts[..k].iter().collect::<PathBuf>()) else {
            continue;
        };
        for c in &parts[k..] {
            match c {
                Component::ParentDir => {
                    out.pop();
                }
                Component::Normal(n) => out.push(n),
                _ => {}
            }
        }
        return out;
    }
    abs
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A fresh scratch folder for one test, canonical (the temp folder may be a link).
    fn scratch(name: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("stride-paths-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).expect("dir");
        std::fs::canonicalize(dir).expect("canonical")
    }

    #[test]
    fn a_relative_and_an_absolute_path_to_one_file_are_the_same() {
        let dir = scratch("relative");
        let f = dir.join("v.rec");
        std::fs::write(&f, b"x").expect("writes");
        let cwd = std::env::current_dir().expect("cwd");
        // A relative path from the working folder to the file, through `..`.
        let mut rel = PathBuf::new();
        for _ in cwd.components().skip(1) {
            rel.push("..");
        }
        let rel = rel.join(f.strip_prefix("/").expect("absolute"));
        assert!(rel.is_relative());
        assert!(same_file(&rel, &f));
        assert!(same_file(&dir.join(".").join("v.rec"), &f));
        assert!(!same_file(&dir.join("w.rec"), &f));
    }

    #[cfg(unix)]
    #[test]
    fn a_link_is_the_file_it_points_to() {
        let dir = scratch("link");
        let f = dir.join("walk.trc");
        std::fs::write(&f, b"markers").expect("writes");
        let link = dir.join("link.trc");
        std::os::unix::fs::symlink(&f, &link).expect("links");
        assert!(same_file(&link, &f));
        let hard = dir.join("hard.trc");
        std::fs::hard_link(&f, &hard).expect("links");
        assert!(same_file(&hard, &f));
        // A linked folder: the file reached through it is the file.
        let dlink = dir.join("dlink");
        std::os::unix::fs::symlink(&dir, &dlink).expect("links");
        assert!(same_file(&dlink.join("walk.trc"), &f));
        // Two copies with the same content are two files.
        let copy = dir.join("copy.trc");
        std::fs::copy(&f, &copy).expect("copies");
        assert!(!same_file(&copy, &f));
    }

    #[test]
    fn an_output_that_does_not_exist_is_compared_by_its_path() {
        let dir = scratch("absent");
        let out = dir.join("sub").join("..").join("new.mot");
        assert!(same_file(&out, &dir.join("new.mot")));
        assert!(!same_file(&out, &dir.join("other.mot")));
        assert_eq!(resolved(&out), dir.join("new.mot"));
        // Not there, so not an input: nothing is refused.
        let files = Files::new()
            .input("the recording", dir.join("v.rec"))
            .output("-o", dir.join("v.mot"));
        assert!(files.check().is_ok());
    }

    #[test]
    fn check_names_the_output_and_the_input_it_would_overwrite() {
        let dir = scratch("check");
        let rec = dir.join("v.rec");
        std::fs::write(&rec, b"rec").expect("writes");
        let err = Files::new()
            .input("the recording", &rec)
            .output("-o", dir.join(".").join("v.rec"))
            .check()
            .expect_err("refused");
        assert_eq!(err.exit_code(), 2);
        let msg = err.to_string();
        assert!(msg.contains("-o") && msg.contains("the recording"), "{msg}");
        assert!(msg.contains(&rec.display().to_string()), "{msg}");

        // A file the command writes into an output folder.
        let results = dir.join("results");
        std::fs::create_dir_all(&results).expect("dir");
        let reference = results.join("reference_grf.mot");
        std::fs::write(&reference, b"plates").expect("writes");
        let files = Files::new().input("--reference", &reference).outputs_in(
            "--out",
            &results,
            ["hub_grf.mot", "reference_grf.mot"],
        );
        assert_eq!(files.check().expect_err("refused").exit_code(), 2);
        let files = Files::new().input("--reference", &reference).outputs_in(
            "--out",
            &results,
            ["hub_grf.mot"],
        );
        assert!(files.check().is_ok());

        // Two outputs on one file.
        let err = Files::new()
            .output("-o", dir.join("a.mot"))
            .output("--marker-errors", dir.join("a.mot"))
            .check()
            .expect_err("refused");
        assert!(err.to_string().contains("same file"), "{err}");

        // A folder whose files are named as the command runs.
        let curves = dir.join("curves");
        std::fs::create_dir_all(curves.join("t1")).expect("dir");
        let csv = curves.join("t1").join("input.csv");
        std::fs::write(&csv, b"x").expect("writes");
        let flat = Files::new().input("markers", &csv).outputs_named_later(
            "--write-curves",
            Some(&curves),
            "csv",
            false,
        );
        assert!(flat.check().is_ok());
        let deep = Files::new().input("markers", &csv).outputs_named_later(
            "--write-curves",
            Some(&curves),
            "csv",
            true,
        );
        assert_eq!(deep.check().expect_err("refused").exit_code(), 2);
    }
}
