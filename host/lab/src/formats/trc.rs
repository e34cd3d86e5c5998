//! Marker recordings in the `.trc` format (OpenSim, Motion Analysis): a header naming the rate,
//! units and markers, then one row per frame of `frame, time, x1, y1, z1, …`. Missing markers
//! are empty fields.

use crate::landmarks::V3;
use std::path::{Path, PathBuf};

/// What is wrong with a marker file, and where: `file, line N: message`.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TrcError {
    /// The file could not be read at all.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        path: PathBuf,
        #[source]
        source: std::io::Error,
    },
    /// No `PathFileType` header (line 1), or fewer than the header's lines.
    #[error("{}, line 1: not a .trc file (no PathFileType header)", path.display())]
    NotTrc { path: PathBuf },
    /// The header's `DataRate` (line 3) is missing, not a number or outside [`RATE_HZ`].
    #[error("{}, line 3: DataRate {}: a rate of 1 to 10000 Hz was expected", path.display(), value.as_deref().map_or("missing".to_string(), |v| format!("{v:?}")))]
    DataRate {
        path: PathBuf,
        value: Option<String>,
    },
    /// The header's `Units` (line 3) are not mm, cm or m.
    #[error("{}, line 3: Units {}: expected mm, cm or m", path.display(), units.as_deref().map_or("missing".to_string(), |u| format!("{u:?}")))]
    Units {
        path: PathBuf,
        units: Option<String>,
    },
    /// The marker-name line (line 4) names none.
    #[error("{}, line 4: no marker names", path.display())]
    NoMarkers { path: PathBuf },
    /// A data row without a frame number and a time.
    #[error("{}, line {line}: a data row needs a frame number and a time", path.display())]
    ShortRow { path: PathBuf, line: usize },
    /// A row's time that is not a finite number.
    #[error("{}, line {line}: time {field:?} is not a number", path.display())]
    Time {
        path: PathBuf,
        line: usize,
        field: String,
    },
    /// A row's time that is not after the row before's.
    #[error("{}, line {line}: time {time} s does not follow the previous row's {previous} s (times must increase)", path.display())]
    TimeOrder {
        path: PathBuf,
        line: usize,
        time: f64,
        previous: f64,
    },
    /// A marker coordinate that is not a number.
    #[error("{}, line {line}: marker {marker}: {field:?} is not a number", path.display())]
    Coordinate {
        path: PathBuf,
        line: usize,
        marker: String,
        field: String,
    },
    /// Fewer than 4 frames of data; `line` is the file's last.
    #[error("{}, line {line}: only {frames} frames of data", path.display())]
    TooFewFrames {
        path: PathBuf,
        line: usize,
        frames: usize,
    },
}

impl TrcError {
    /// The file the error is in.
    pub fn path(&self) -> &Path {
        match self {
            Self::Read { path, .. }
            | Self::NotTrc { path }
            | Self::DataRate { path, .. }
            | Self::Units { path, .. }
            | Self::NoMarkers { path }
            | Self::ShortRow { path, .. }
            | Self::Time { path, .. }
            | Self::TimeOrder { path, .. }
            | Self::Coordinate { path, .. }
            | Self::TooFewFrames { path, .. } => path,
        }
    }

    /// The (1-based) line the error is at; None if the file could not be read.
    pub fn line(&self) -> Option<usize> {
        match self {
            Self::Read { .. } => None,
            Self::NotTrc { .. } => Some(1),
            Self::DataRate { .. } | Self::Units { .. } => Some(3),
            Self::NoMarkers { .. } => Some(4),
            Self::ShortRow { line, .. }
            | Self::Time { line, .. }
            | Self::TimeOrder { line, .. }
            | Self::Coordinate { line, .. }
            | Self::TooFewFrames { line, .. } => Some(*line),
        }
    }
}

/// The marker rates read, in Hz: a motion capture's (1 Hz to 10 kHz). A rate outside is not one,
/// and would make whoever samples the markers at it do absurd work.
pub const RATE_HZ: core::ops::RangeInclusive<f64> = 1.0..=10_000.0;

/// Marker trajectories in metres, in the file's axes.
#[derive(Clone, Debug, PartialEq)]
pub struct Markers {
    pub rate_hz: f64,
    pub names: Vec<String>,
    pub time: Vec<f64>,
    /// `frames[k][m]`: marker `m` at frame `k`, `None` where it was not seen.
    pub frames: Vec<Vec<Option<V3>>>,
}

/// The names and values of a `.trc` header: tab-separated, one field each, or — where a writer
/// padded them with runs of tabs or spaces — the whitespace-separated words when those line up
/// (no header value holds a space).
fn header_fields<'a>(names: &'a str, values: &'a str) -> (Vec<&'a str>, Vec<&'a str>) {
    let words = |l: &'a str| l.split_whitespace().collect::<Vec<&'a str>>();
    let (n, v) = (words(names), words(values));
    if n.len() == v.len() {
        return (n, v);
    }
    let fields = |l: &'a str| l.split('\t').map(str::trim).collect::<Vec<&'a str>>();
    (fields(names), fields(values))
}

impl Markers {
    pub fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    pub fn read(path: &Path) -> Result<Markers, TrcError> {
        let text = std::fs::read_to_string(path).map_err(|source| TrcError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Markers::parse(&text, path)
    }

    pub fn parse(text: &str, path: &Path) -> Result<Markers, TrcError> {
        let file = || path.to_path_buf();
        let lines: Vec<&str> = text.lines().collect();
        if lines.len() < 5 || !lines[0].starts_with("PathFileType") {
            return Err(TrcError::NotTrc { path: file() });
        }
        // The header's names and values are tab-separated, one field each; some writers pad
        // with runs of tabs or spaces instead, which only the whitespace-separated tokens line
        // up (no header value holds a space).
        let (keys, vals) = header_fields(lines[1], lines[2]);
        let field = |k: &str| {
            keys.iter()
                .position(|x| *x == k)
                .and_then(|i| vals.get(i).copied())
        };
        let rate = field("DataRate");
        let rate_hz: f64 = rate
            .and_then(|v| v.parse().ok())
            .filter(|r: &f64| RATE_HZ.contains(r))
            .ok_or_else(|| TrcError::DataRate {
                path: file(),
                value: rate.map(str::to_string),
            })?;
        let scale = match field("Units").map(str::to_ascii_lowercase).as_deref() {
            Some("mm") => 1e-3,
            Some("cm") => 1e-2,
            Some("m") => 1.0,
            other => {
                return Err(TrcError::Units {
                    path: file(),
                    units: other.map(str::to_string),
                })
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
            return Err(TrcError::NoMarkers { path: file() });
        }
        let mut time = Vec::new();
        let mut frames = Vec::new();
        for (i, line) in lines.iter().enumerate().skip(5) {
            if line.trim().is_empty() {
                continue;
            }
            let cols: Vec<&str> = line.split('\t').collect();
            if cols.len() < 2 {
                return Err(TrcError::ShortRow {
                    path: file(),
                    line: i + 1,
                });
            }
            let t: f64 = cols[1]
                .trim()
                .parse()
                .ok()
                .filter(|t: &f64| t.is_finite())
                .ok_or_else(|| TrcError::Time {
                    path: file(),
                    line: i + 1,
                    field: cols[1].to_string(),
                })?;
            if let Some(&previous) = time.last() {
                if t <= previous {
                    return Err(TrcError::TimeOrder {
                        path: file(),
                        line: i + 1,
                        time: t,
                        previous,
                    });
                }
            }
            let mut row = Vec::with_capacity(names.len());
            for m in 0..names.len() {
                let get = |c: usize| cols.get(2 + 3 * m + c).map(|s| s.trim()).unwrap_or("");
                let (x, y, z) = (get(0), get(1), get(2));
                if x.is_empty() || y.is_empty() || z.is_empty() {
                    row.push(None);
                    continue;
                }
                let p = |s: &str| {
                    s.parse::<f64>().map_err(|_| TrcError::Coordinate {
                        path: file(),
                        line: i + 1,
                        marker: names[m].clone(),
                        field: s.to_string(),
                    })
                };
                let v = V3::new(p(x)?, p(y)?, p(z)?) * scale;
                row.push(v.iter().all(|c| c.is_finite()).then_some(v));
            }
            time.push(t);
            frames.push(row);
        }
        if frames.len() < 4 {
            return Err(TrcError::TooFewFrames {
                path: file(),
                line: lines.len(),
                frames: frames.len(),
            });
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
        assert!(
            matches!(&e, TrcError::Coordinate { line: 7, marker, .. } if marker == "A"),
            "{e:?}"
        );
    }

    #[test]
    fn a_header_padded_with_runs_of_tabs_reads_as_its_fields() {
        // The values line padded so the columns line up, as some exporters write it, and the
        // units in capitals; the data rows keep one tab per field, with a trailing blank one.
        let text = "PathFileType\t4\t(X/Y/Z)\tw.trc\n\
                    DataRate\tCameraRate\tNumFrames\tNumMarkers\tUnits\n\
                    120\t\t120\t\t4\t\t1\t\tMM\n\
                    Frame#\tTime\tHEE\t\t\t\n\
                    \t\tX1\tY1\tZ1\n\
                    1\t1.5\t10\t20\t30\t\n\
                    2\t1.508333\t10\t20\t30\t\n\
                    3\t1.516667\t\t\t\t\n\
                    4\t1.525\t10\t20\t31\t\n";
        let m = Markers::parse(text, Path::new("w.trc")).expect("reads");
        assert_eq!(m.rate_hz, 120.0);
        assert_eq!(m.names, vec!["HEE".to_string()]);
        // Time as the file has it: the first frame at 1.5 s, no offset.
        assert_eq!(m.time[0], 1.5);
        assert_eq!(m.frames[0][0], Some(V3::new(0.01, 0.02, 0.03)));
        assert_eq!(m.frames[2][0], None);
    }

    #[test]
    fn a_rate_or_a_time_no_recording_has_is_refused_at_its_line() {
        let p = Path::new("w.trc");
        for rate in ["1e-300", "0", "-100", "inf", "nan", "1e6", "fast"] {
            let bad = SMALL.replacen("\n100\t100", &format!("\n{rate}\t100"), 1);
            let e = Markers::parse(&bad, p).unwrap_err();
            assert!(matches!(e, TrcError::DataRate { .. }), "{rate}: {e}");
            assert_eq!(e.line(), Some(3));
            assert!(e.to_string().contains(rate), "{e}");
        }
        for (row, t, line) in [("3\t0.02", "3\tinf", 9), ("3\t0.02", "3\tNaN", 9)] {
            let e = Markers::parse(&SMALL.replacen(row, t, 1), p).unwrap_err();
            assert!(matches!(e, TrcError::Time { .. }), "{t}: {e}");
            assert_eq!(e.line(), Some(line));
        }
        // A time that repeats or goes back.
        for t in ["3\t0.01", "3\t-1"] {
            let e = Markers::parse(&SMALL.replacen("3\t0.02", t, 1), p).unwrap_err();
            assert!(matches!(e, TrcError::TimeOrder { line: 9, .. }), "{t}: {e}");
            assert!(e.to_string().contains("must increase"), "{e}");
        }
    }
}
