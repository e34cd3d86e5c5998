//! stride's musculoskeletal engine against OpenSim 4.6 on gait2392 (subject01 walk1), over all 91
//! frames of ../shared/data/opensim/gait2392/reference. Without the data these tests skip with a
//! notice, unless CI=true, where they fail. Run with `--release` (they analyse the whole trial).

use std::collections::HashMap;
use std::path::PathBuf;
use stride_host::osim::kinematics::{geometry, Geometry, GeometryWork};
use stride_host::osim::Model;

fn data_dir() -> Option<PathBuf> {
    let d = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../shared/data/opensim/gait2392");
    if d.join("subject01_simbody.osim").is_file() {
        return Some(d);
    }
    if std::env::var("CI").map(|v| v == "true").unwrap_or(false) {
        panic!("CI=true but the OpenSim reference data is missing at {}", d.display());
    }
    eprintln!("NOTICE: skipping: OpenSim reference data not found at {}", d.display());
    None
}

fn read_csv(path: &PathBuf) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).expect("read csv");
    let mut lines = text.lines();
    let head: Vec<String> = lines.next().expect("header").split(',').map(str::to_string).collect();
    let rows = lines.filter(|l| !l.trim().is_empty()).map(|l| l.split(',').map(str::to_string).collect()).collect();
    (head, rows)
}

fn rms(v: &[f64]) -> f64 {
    (v.iter().map(|x| x * x).sum::<f64>() / v.len().max(1) as f64).sqrt()
}

#[test]
fn moment_arms_and_lengths_match_opensim() {
    let Some(d) = data_dir() else { return };
    let model = Model::from_file(d.join("subject01_simbody.osim")).expect("model");
    let r = d.join("reference/geometry");
    let (qh, qrows) = read_csv(&r.join("q_ik.csv"));
    let cols: Vec<usize> = qh[1..].iter().map(|n| model.coordinate_index(n).expect("coordinate")).collect();
    let mut work = GeometryWork::default();
    let mut g = Geometry::default();
    let mut by_time: HashMap<String, Geometry> = HashMap::new();
    let mut q = model.default_q();
    for row in &qrows {
        for (k, &c) in cols.iter().enumerate() {
            q[c] = row[k + 1].parse().unwrap();
        }
        geometry(&model, &q, &mut work, &mut g);
        by_time.insert(row[0].clone(), g.clone());
    }
    assert_eq!(by_time.len(), 91);
    // Lengths.
    let (lh, lrows) = read_csv(&r.join("mt_length.csv"));
    let mut len_err = Vec::new();
    let mut worst_len = (0.0f64, String::new());
    for row in &lrows {
        let g = &by_time[&row[0]];
        for (k, name) in lh[1..].iter().enumerate() {
            let mi = model.muscles.iter().position(|m| &m.name == name).expect("muscle");
            let e = g.lengths[mi] - row[k + 1].parse::<f64>().unwrap();
            if e.abs() > worst_len.0 {
                worst_len = (e.abs(), name.clone());
            }
            len_err.push(e);
        }
    }
    // Moment arms.
    let (_, mrows) = read_csv(&r.join("moment_arms.csv"));
    let mut ma_err = Vec::new();
    let mut worst = (0.0f64, String::new());
    let mut missing = 0;
    for row in &mrows {
        let g = &by_time[&row[0]];
        let mi = model.muscles.iter().position(|m| m.name == row[1]).expect("muscle");
        let ci = model.coordinate_index(&row[2]).expect("coordinate");
        let Some(pos) = model.muscles[mi].spanned.iter().position(|&c| c == ci) else {
            missing += 1;
            continue;
        };
        let e = g.moment_arms[mi][pos] - row[3].parse::<f64>().unwrap();
        if e.abs() > worst.0 {
            worst = (e.abs(), format!("{} {} t={}", row[1], row[2], row[0]));
        }
        ma_err.push(e);
    }
    let (lr, mr) = (rms(&len_err), rms(&ma_err));
    println!("MT length: RMS {:.6} mm, max {:.6} mm ({}) over {} values", lr * 1e3, worst_len.0 * 1e3, worst_len.1, len_err.len());
    println!("moment arm: RMS {:.6} mm, max {:.6} mm ({}) over {} values, {missing} not spanned", mr * 1e3, worst.0 * 1e3, worst.1, ma_err.len());
    assert_eq!(missing, 0);
    assert!(lr <= 0.5e-3, "MT length RMS {lr}");
    assert!(mr <= 0.5e-3, "moment arm RMS {mr}");
    assert!(worst.0 <= 3e-3, "moment arm max {}", worst.0);
}
