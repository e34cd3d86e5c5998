//! stride's musculoskeletal engine against OpenSim 4.6 on gait2392 (subject01 walk1), over all 91
//! frames of ../shared/data/opensim/gait2392/reference. Without the data these tests skip with a
//! notice, unless CI=true, where they fail. Run with `--release` (they analyse the whole trial).

use std::collections::HashMap;
use std::path::PathBuf;
use stride_msk::kinematics::{geometry, Geometry, GeometryWork};
use stride_msk::Model;

fn data_dir() -> Option<PathBuf> {
    stride_lab::testdata::shared_data("opensim/gait2392")
}

fn read_csv(path: &PathBuf) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).expect("read csv");
    let mut lines = text.lines();
    let head: Vec<String> = lines
        .next()
        .expect("header")
        .split(',')
        .map(str::to_string)
        .collect();
    let rows = lines
        .filter(|l| !l.trim().is_empty())
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect();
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
    let cols: Vec<usize> = qh[1..]
        .iter()
        .map(|n| model.coordinate_index(n).expect("coordinate"))
        .collect();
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
            let mi = model
                .muscles
                .iter()
                .position(|m| &m.name == name)
                .expect("muscle");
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
        let mi = model
            .muscles
            .iter()
            .position(|m| m.name == row[1])
            .expect("muscle");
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
    println!(
        "MT length: RMS {:.6} mm, max {:.6} mm ({}) over {} values",
        lr * 1e3,
        worst_len.0 * 1e3,
        worst_len.1,
        len_err.len()
    );
    println!(
        "moment arm: RMS {:.6} mm, max {:.6} mm ({}) over {} values, {missing} not spanned",
        mr * 1e3,
        worst.0 * 1e3,
        worst.1,
        ma_err.len()
    );
    assert_eq!(missing, 0);
    assert!(lr <= 0.5e-3, "MT length RMS {lr}");
    assert!(mr <= 0.5e-3, "moment arm RMS {mr}");
    assert!(worst.0 <= 3e-3, "moment arm max {}", worst.0);
}

use stride_lab::formats::storage::Table;
use stride_msk::analyze::{
    analyze, coordinates_motion, read_coordinate_actuators, AnalyzeOptions, Motion, Results,
};
use stride_msk::external::ExternalLoads;
use stride_msk::model::MotionType;

fn nearest(times: &[f64], t: f64) -> usize {
    let mut best = 0;
    for (i, &x) in times.iter().enumerate() {
        if (x - t).abs() < (times[best] - t).abs() {
            best = i;
        }
    }
    best
}

fn run_trial(d: &std::path::Path, recruit: bool) -> (Model, Motion, Results) {
    let model = Model::from_file(d.join("subject01_simbody.osim")).expect("model");
    let mot = d.join("subject01_walk1_ik.mot");
    let table = Table::read(&mot).expect("mot");
    let mut w = Vec::new();
    let motion = coordinates_motion(
        &model,
        &table,
        &mot,
        Some(6.0),
        Some(0.5),
        Some(2.0),
        &mut w,
    )
    .expect("motion");
    let loads = ExternalLoads::from_file(d.join("subject01_walk1_grf.xml"), &model).expect("loads");
    let res_file = d.join("reference/so_p3_constant_strength/residuals_coord_1000.xml");
    let residuals = read_coordinate_actuators(&res_file, &model).expect("residuals");
    let opts = AnalyzeOptions {
        exponent: 3,
        min_activation: Some(0.01),
        constant_strength: true,
        threads: 2,
        recruit,
        ..AnalyzeOptions::default()
    };
    let res = analyze(&model, &motion, Some(&loads), &residuals, &opts, &mut w).expect("analyze");
    (model, motion, res)
}

#[test]
fn filtered_coordinates_and_inverse_dynamics_match_opensim() {
    let Some(d) = data_dir() else { return };
    let (model, motion, res) = run_trial(&d, false);
    assert_eq!(motion.times.len(), 91);
    // The low-pass filter against OpenSim's filtered coordinates.
    let qf = Table::read(d.join("reference/id/q_filtered_6Hz.sto")).expect("q_filtered");
    let mut worst = (0.0f64, String::new());
    for (f, &t) in motion.times.iter().enumerate() {
        let r = nearest(&qf.time, t);
        for (ci, c) in model.coordinates.iter().enumerate() {
            let col = qf.column(&c.name).expect("column");
            let scale = if c.motion == MotionType::Rotational {
                std::f64::consts::PI / 180.0
            } else {
                1.0
            };
            let e = (motion.q[f][ci] - qf.rows[r][col] * scale).abs();
            if e > worst.0 {
                worst = (e, c.name.clone());
            }
        }
    }
    println!("filtered q: max |Δ| {:.3e} ({})", worst.0, worst.1);
    assert!(worst.0 < 1e-4, "filter differs from OpenSim's: {worst:?}");

    let id = Table::read(d.join("reference/id/inverse_dynamics.sto")).expect("id");
    let mut fails = Vec::new();
    for (ci, c) in model.coordinates.iter().enumerate() {
        let label = format!(
            "{}_{}",
            c.name,
            if c.motion == MotionType::Rotational {
                "moment"
            } else {
                "force"
            }
        );
        let col = id.column(&label).expect("ID column");
        let errs: Vec<f64> = motion
            .times
            .iter()
            .enumerate()
            .map(|(f, &t)| res.tau[f][ci] - id.rows[nearest(&id.time, t)][col])
            .collect();
        let e = rms(&errs);
        let limit = if c.motion == MotionType::Rotational {
            1.0
        } else {
            2.0
        };
        println!("ID {label:28} RMS {e:.4}");
        if e > limit {
            fails.push(format!("{label}: {e:.3}"));
        }
    }
    assert!(fails.is_empty(), "ID beyond goal: {fails:?}");
}

#[test]
fn static_optimization_p3_constant_strength_matches_opensim() {
    let Some(d) = data_dir() else { return };
    let (_model, motion, res) = run_trial(&d, true);
    assert!(
        res.failures.is_empty(),
        "solver failures: {:?}",
        res.failures
    );
    let so = Table::read(
        d.join("reference/so_p3_constant_strength/so_ik_p3_nophys_StaticOptimization_force.sto"),
    )
    .expect("so");
    let mut worst = (0.0f64, String::new());
    let mut fails = Vec::new();
    for (i, name) in res.actuator_names.iter().enumerate() {
        let col = so.column(name).expect("SO column");
        let n = res.actuator_strength[i];
        let errs: Vec<f64> = motion
            .times
            .iter()
            .enumerate()
            .map(|(f, &t)| res.activations[f][i] * n - so.rows[nearest(&so.time, t)][col])
            .collect();
        let rel = rms(&errs) / n;
        if rel > worst.0 {
            worst = (rel, name.clone());
        }
        if i < _model.muscles.len() && rel > 0.01 {
            fails.push(format!("{name}: {:.2} %", rel * 100.0));
        }
    }
    println!("SO p=3 constant strength: worst RMS(f − f_OpenSim)/F0 = {:.3} % ({}); {} solver iterations over {} frames",
        worst.0 * 100.0, worst.1, res.solver_iterations, motion.times.len());
    assert!(fails.is_empty(), "SO beyond 1 % of F0: {fails:?}");
}

#[test]
fn markers_are_read_and_locate_strides_trunk_in_front_of_the_torso_frame() {
    use stride_host::kinetics::mapping::{Landmarks, Mapping};
    let Some(d) = data_dir() else { return };
    let model = Model::from_file(d.join("subject01_simbody.osim")).expect("model");
    let text = std::fs::read_to_string(d.join("subject01_simbody.osim")).expect("read");
    assert_eq!(model.markers.len(), text.matches("<Marker name=").count());
    let torso = model.body_index("torso").expect("torso");
    let acromion = model.marker("R.Acromium").expect("R.Acromium");
    assert_eq!(acromion.body, torso);
    let mut mapping = Mapping::default_for(&model).expect("maps");
    let landmarks = Landmarks {
        pelvis: Some(["R.ASIS".into(), "L.ASIS".into(), "V.Sacral".into()]),
        shoulders: Some(["R.Acromium".into(), "L.Acromium".into()]),
    };
    mapping.register_to_landmarks(&model, &landmarks, 1.8);
    let c = mapping
        .targets
        .iter()
        .find(|t| t.body == torso)
        .and_then(|t| t.segment_in_body)
        .expect("torso registered");
    // gait2392's back joint (the torso origin) lies behind stride's lumbosacral point while the
    // acromia sit above the torso origin: stride's trunk axis leans back in the torso frame,
    // i.e. its Y axis has a negative X component, by several degrees.
    let lean = c[(0, 1)].atan2(c[(1, 1)]).to_degrees();
    assert!(
        (-20.0..-3.0).contains(&lean),
        "trunk axis in the torso frame leans {lean}°"
    );
}
