//! OpenSim `.mot` / `.sto` tables (header lines up to `endheader`, then a label line and rows).

use super::number::parse_f64;
use crate::error::FormatError;
use std::io::Write;
use std::path::Path;

#[derive(Clone, Debug)]
pub struct Table {
    pub name: String,
    pub in_degrees: bool,
    /// Column labels without `time`.
    pub labels: Vec<String>,
    pub time: Vec<f64>,
    /// Row-major data, one Vec per row (without time).
    pub rows: Vec<Vec<f64>>,
}

impl Table {
    pub fn column(&self, label: &str) -> Option<usize> {
        self.labels.iter().position(|l| l == label)
    }

    pub fn column_values(&self, c: usize) -> Vec<f64> {
        self.rows.iter().map(|r| r[c]).collect()
    }

    pub fn read(path: impl AsRef<Path>) -> Result<Table, FormatError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| FormatError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Table, FormatError> {
        let file = || path.to_path_buf();
        let mut lines = text.lines().enumerate();
        let mut name = String::new();
        let mut in_degrees = false;
        let mut saw_end = false;
        for (i, line) in lines.by_ref() {
            let l = line.trim();
            if i == 0 {
                name = l.to_string();
            }
            if l.eq_ignore_ascii_case("endheader") {
                saw_end = true;
                break;
            }
            if let Some((k, v)) = l.split_once('=') {
                if k.trim() == "inDegrees" {
                    in_degrees = v.trim().eq_ignore_ascii_case("yes") || v.trim() == "true";
                }
            }
        }
        if !saw_end {
            return Err(FormatError::NoEndheader { path: file() });
        }
        let (li, label_line) = loop {
            match lines.next() {
                Some((i, l)) if !l.trim().is_empty() => break (i, l),
                Some(_) => continue,
                None => return Err(FormatError::NoLabels { path: file() }),
            }
        };
        let mut labels: Vec<String> = split_fields(label_line).map(str::to_string).collect();
        if labels.first().map(|s| s.to_ascii_lowercase()) != Some("time".into()) {
            return Err(FormatError::NoTimeColumn {
                path: file(),
                line: li + 1,
            });
        }
        labels.remove(0);
        let mut time = Vec::new();
        let mut rows = Vec::new();
        for (i, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let mut vals = Vec::with_capacity(labels.len() + 1);
            for f in split_fields(line) {
                vals.push(parse_f64(f).ok_or_else(|| FormatError::NotANumber {
                    path: file(),
                    line: i + 1,
                    field: f.to_string(),
                })?);
            }
            if vals.len() != labels.len() + 1 {
                return Err(FormatError::Columns {
                    path: file(),
                    line: i + 1,
                    found: vals.len(),
                    labels: labels.len(),
                });
            }
            if let Some(&t0) = time.last() {
                if vals[0].is_nan() || vals[0] <= t0 {
                    return Err(FormatError::TimeNotIncreasing {
                        path: file(),
                        line: i + 1,
                        time: vals[0],
                    });
                }
            }
            time.push(vals[0]);
            vals.remove(0);
            rows.push(vals);
        }
        if rows.is_empty() {
            return Err(FormatError::NoRows { path: file() });
        }
        Ok(Table {
            name,
            in_degrees,
            labels,
            time,
            rows,
        })
    }

    /// Writes an OpenSim storage file (`inDegrees=no`), 8 decimals as OpenSim does; atomically
    /// ([`crate::atomic`]).
    pub fn write(&self, path: impl AsRef<Path>) -> std::io::Result<()> {
        crate::atomic::write(path, |w| self.write_to(w))
    }

    /// The storage file's text into `w`.
    fn write_to(&self, w: &mut impl Write) -> std::io::Result<()> {
        writeln!(w, "{}", self.name)?;
        writeln!(w, "version=1")?;
        writeln!(w, "nRows={}", self.rows.len())?;
        writeln!(w, "nColumns={}", self.labels.len() + 1)?;
        writeln!(
            w,
            "inDegrees={}",
            if self.in_degrees { "yes" } else { "no" }
        )?;
        writeln!(w, "endheader")?;
        write!(w, "time")?;
        for l in &self.labels {
            write!(w, "\t{l}")?;
        }
        writeln!(w)?;
        for (t, r) in self.time.iter().zip(&self.rows) {
            write!(w, "{t:>16.8}")?;
            for v in r {
                write!(w, "\t{v:>16.8}")?;
            }
            writeln!(w)?;
        }
        w.flush()
    }
}

fn split_fields(line: &str) -> impl Iterator<Item = &str> {
    // OpenSim writes tabs; older files use spaces.
    line.split(['\t', ' ', ','])
        .map(str::trim)
        .filter(|s| !s.is_empty())
}

/// A coordinate's name from a column label (`/jointset/hip_r/hip_flexion_r/value` → `hip_flexion_r`).
pub fn coordinate_label(label: &str) -> &str {
    let l = label.strip_suffix("/value").unwrap_or(label);
    l.rsplit('/').next().unwrap_or(l)
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str =
        "walk\nversion=1\ninDegrees=yes\nendheader\ntime\tknee\tankle\n0.0\t1\t2\n0.01\t3\t4\n";

    #[test]
    fn reads_labels_rows_and_degrees() {
        let t = Table::parse(SMALL, Path::new("w.mot")).expect("parses");
        assert_eq!((t.name.as_str(), t.in_degrees), ("walk", true));
        assert_eq!(t.labels, ["knee", "ankle"]);
        assert_eq!(t.time, [0.0, 0.01]);
        assert_eq!(t.column_values(1), [2.0, 4.0]);
    }

    #[test]
    fn errors_name_the_file_and_line() {
        let bad = SMALL.replace("0.01\t3\t4", "0.01\tthree\t4");
        let e = Table::parse(&bad, Path::new("w.mot")).expect_err("not a number");
        assert_eq!(e.to_string(), "w.mot:7: 'three' is not a number");
        assert!(matches!(&e, FormatError::NotANumber { line: 7, field, .. } if field == "three"));
        assert_eq!((e.path(), e.line()), (Path::new("w.mot"), Some(7)));
        let short = SMALL.replace("0.01\t3\t4", "0.01\t3");
        let e = Table::parse(&short, Path::new("w.mot")).expect_err("a value missing");
        assert_eq!(
            e.to_string(),
            "w.mot:7: 2 values, expected 3 (time and 2 labels)"
        );
        let e = Table::parse("no header\n", Path::new("x.sto")).expect_err("no endheader");
        assert!(matches!(e, FormatError::NoEndheader { .. }) && e.line().is_none());
        assert!(matches!(
            Table::read("/nonexistent/x.sto"),
            Err(FormatError::Read { .. })
        ));
    }
}
