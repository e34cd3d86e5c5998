//! Marker recordings in the `.trc` format (OpenSim, Motion Analysis): a header naming the rate,
//! units and markers, then one row per frame of `frame, time, x1, y1, z1, …`. Missing markers
//! are empty fields.

use crate::landmarks::V3;
use std::path::{Path, PathBuf};

/// What is wrong with a marker file, and where.
#[derive(Debug, thiserror::Error)]
#[error("{}{}: {message}", path.display(), line.map(|l| format!(", line {l}")).unwrap_or_default())]
pub struct TrcError {
    pub path: PathBuf,
    pub line: Option<usize>,
    pub message: String,
}

/// Marker trajectories in metres, in the file's axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Markers {
    pub rate_hz: f64,
    pub names: Vec<String>,
    pub time: Vec<f64>,
    /// `frames[k][m]`: marker `m` at frame `k`, `None` where it was not seen.
    pub frames: Vec<Vec<Option<V3>>>,
}

impl Markers {
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    pub fn read(path: &Path) -> Result<Markers, TrcError> {
        let text = std::fs::read_to_string(path).map_err(|e| TrcError {
            path: path.to_path_buf(),
            line: None,
            message: format!("cannot read: {e}"),
        })?;
        Markers::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Markers, TrcError> {
        let err = |line: usize, message: String| TrcError {
            path: path.to_path_buf(),
            line: Some(line),
            message,
        };
        let lines: Vec<&str> = text.lines().collect();
        if lines.len() < 5 || !lines[0].starts_with("PathFileType") {
            return Err(err(1, "not a .trc file (no PathFileType header)".into()));
        }
        let keys: Vec<&str> = lines[1].split('\t').map(str::trim).collect();
        let vals: Vec<&str> = lines[2].split('\t').map(str::trim).collect();
        let field = |k: &str| {
            keys.iter()
                .position(|x| *x == k)
                .and_then(|i| vals.get(i).copied())
        };
        let rate_hz: f64 = field("DataRate")
            .and_then(|v| v.parse().ok())
            .filter(|r: &f64| *r > 0.0 && r.is_finite())
            .ok_or_else(|| err(3, "missing or invalid DataRate".into()))?;
        let scale = match field("Units") {
            Some("mm") => 1e-3,
            Some("cm") => 1e-2,
            Some("m") => 1.0,
            other => {
                return Err(err(
                    3,
                    format!("unknown Units {other:?} (expected mm, cm or m)"),
                ))
            }
        };
        let names: Vec<String> = lines[3]
            .split('\t')
            .skip(2)
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(String::from)
            .collect();
        if names.is_empty() {
            return Err(err(4, "no marker names".into()));
        }
        let mut time = Vec::new();
        let mut frames = Vec::new();
        for (i, line) in lines.iter().enumerate().skip(5) {
            if line.trim().is_empty() {
                continue;
            }
            let cols: Vec<&str> = line.split('\t').collect();
            if cols.len() < 2 {
                return Err(err(
                    i + 1,
                    "a data row needs a frame number and a time".into(),
                ));
            }
            let t: f64 = cols[1]
                .trim()
                .parse()
                .map_err(|_| err(i + 1, format!("time {:?} is not a number", cols[1])))?;
            let mut row = Vec::with_capacity(names.len());
            for m in 0..names.len() {
                let get = |c: usize| cols.get(2 + 3 * m + c).map(|s| s.trim()).unwrap_or("");
                let (x, y, z) = (get(0), get(1), get(2));
                if x.is_empty() || y.is_empty() || z.is_empty() {
                    row.push(None);
                    continue;
                }
                let p = |s: &str| {
                    s.parse::<f64>().map_err(|_| {
                        err(i + 1, format!("marker {}: {s:?} is not a number", names[m]))
                    })
                };
                let v = V3::new(p(x)?, p(y)?, p(z)?) * scale;
                row.push(v.iter().all(|c| c.is_finite()).then_some(v));
            }
            time.push(t);
            frames.push(row);
        }
        if frames.len() < 4 {
            return Err(err(
                lines.len(),
                format!("only {} frames of data", frames.len()),
            ));
        }
        Ok(Markers {
            rate_hz,
            names,
            time,
            frames,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SMALL: &str = "PathFileType\t4\t(X/Y/Z)\tx.trc\nDataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n100\t100\t4\t2\tmm\nFrame#\tTime\tA\t\t\tB\t\t\n\t\tX1\tY1\tZ1\tX2\tY2\tZ2\n\n1\t0\t1000\t2000\t3000\t1\t2\t3\n2\t0.01\t1000\t2000\t3000\t\t\t\n3\t0.02\t1\t1\t1\t1\t1\t1\n4\t0.03\t1\t1\t1\t1\t1\t1\n";

    #[test]
    fn reads_markers_in_metres_with_gaps() {
        let m = Markers::parse(SMALL, Path::new("x.trc")).expect("parses");
        assert_eq!(m.names, ["A", "B"]);
        assert_eq!(m.frames.len(), 4);
        assert_eq!(m.frames[0][0], Some(V3::new(1.0, 2.0, 3.0)));
        assert_eq!(m.frames[1][1], None);
        assert_eq!(m.rate_hz, 100.0);
    }

    #[test]
    fn a_bad_number_names_the_file_line_and_marker() {
        let bad = SMALL.replace("1000\t2000\t3000\t1\t2\t3", "1000\tabc\t3000\t1\t2\t3");
        let e = Markers::parse(&bad, Path::new("walk.trc")).expect_err("must fail");
        let text = e.to_string();
        assert!(
            text.contains("walk.trc") && text.contains("line 7") && text.contains("marker A"),
            "{text}"
        );
    }
}
