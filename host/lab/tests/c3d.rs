//! The C3D reader against OpenSim's own reading of the same files: the marker trajectories of
//! `walking2.c3d` / `walking5.c3d` and OpenSim's test standards `std_walking{2,5}_markers.trc`
//! (../shared/data/real/opensim_core_walking_c3d; every 10th frame, in mm, NaN where missing).

use std::path::Path;
use stride_lab::formats::c3d::{read_markers, C3dError};
use stride_lab::formats::trc::Markers;

fn compare(dir: &Path, trial: &str) {
    let c3d = read_markers(&dir.join(format!("{trial}.c3d"))).expect("reads the C3D");
    let std = Markers::read(&dir.join(format!("std/std_{trial}_markers.trc"))).expect("std");
    assert_eq!(c3d.rate_hz, 250.0);
    assert_eq!(c3d.names.len(), std.names.len(), "{trial}: the same points");
    // The standard keeps every 10th frame, from the first, with the file's times; rows past
    // the file's last frame are left out here.
    let step = 10;
    assert!(std.time.len() > c3d.time.len() / step, "{trial}: frames");
    let (mut compared, mut gaps, mut worst) = (0usize, 0usize, 0.0f64);
    for (j, row) in std
        .frames
        .iter()
        .enumerate()
        .take_while(|(j, _)| j * step < c3d.time.len())
    {
        let k = j * step;
        assert!(
            (c3d.time[k] - std.time[j]).abs() < 1e-9,
            "{trial}: time of frame {k}"
        );
        for (m, name) in std.names.iter().enumerate() {
            let c = c3d
                .index(name)
                .unwrap_or_else(|| panic!("{trial}: no point {name}"));
            match (row[m], c3d.frames[k][c]) {
                (Some(a), Some(b)) => {
                    worst = worst.max((a - b).norm());
                    compared += 1;
                }
                (None, None) => gaps += 1,
                (a, b) => panic!("{trial} frame {k} {name}: OpenSim {a:?}, stride {b:?}"),
            }
        }
    }
    assert!(
        compared > 1000 && gaps > 100,
        "{trial}: {compared} samples, {gaps} gaps"
    );
    // Measured: at most 0.07 mm apart (walking2) on markers a metre from the origin; a unit,
    // axis or frame mix-up would be centimetres or more.
    assert!(worst < 1e-4, "{trial}: worst difference {worst} m");
}

#[test]
fn markers_match_opensims_reading_of_the_same_files() {
    let Some(dir) = stride_lab::testdata::shared_data("real/opensim_core_walking_c3d") else {
        return;
    };
    compare(&dir, "walking2");
    compare(&dir, "walking5");
}

#[test]
fn a_file_that_is_not_c3d_is_named() {
    let path = std::env::temp_dir().join(format!("not-{}.c3d", std::process::id()));
    std::fs::write(&path, b"PathFileType\t4\t(X/Y/Z)\n").expect("write");
    let err = read_markers(&path).expect_err("not a C3D file");
    let _ = std::fs::remove_file(&path);
    assert!(
        matches!(&err, C3dError::Parse { path: p, .. } if *p == path),
        "{err:?}"
    );
    assert!(err.to_string().contains("not a readable C3D file"), "{err}");
}
