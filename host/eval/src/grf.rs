//! `stride eval grf`: virtual IMUs from a trial's markers → the hub pipeline (calibration on a
//! synthetic N-pose, fusion, body, GRF) → predicted GRF&M against the trial's force plates over
//! each full stance, and hip/knee/ankle flexion against the trial's optical IK, with the seed's
//! metrics.
//!
//! Moments are taken about the floor point below the (marker-derived) pelvis at each instant, the
//! same point for measured and predicted, normalised to body weight × height. Forces are in
//! %BW, both feet pooled, each stance resampled to 101 points; angles over the recording.

use stride_lab::metrics::{agreement, resample, Agreement};
use stride_lab::formats::storage::Table;
use stride_host::stream::decode_all;
use nalgebra::Vector3;
use std::path::{Path, PathBuf};
use stride_core::body::kinematics::leg_angles;
use stride_core::body::{BodyDimensions, Side};
use stride_core::hub::Hub;
use stride_core::pipeline::PipelineConfig;
use stride_core::protocol::{HostMessage, SegmentFrame};
use stride_core::time::Instant;
use stride_sim::imu::Motion;
use stride_sim::mocap::{MarkerMotion, STAND_S};
use stride_lab::formats::trc::Markers;
use stride_lab::trial::TrialSpec;
use stride_sim::{SimConfig, VirtualImus};

/// What went wrong.
#[derive(Debug, thiserror::Error)]
pub enum GrfEvalError {
    #[error("{0}")]
    Input(String),
}

/// One component's curves and metrics.
#[derive(Clone, Debug)]
pub struct Component {
    pub name: &'static str,
    pub unit: &'static str,
    pub agreement: Agreement,
    /// (measured, predicted) curves.
    pub curves: Vec<(Vec<f64>, Vec<f64>)>,
    /// The seed's IMC-PGRF figures (ρ, RMSD), where it reports them.
    pub seed: Option<(f64, f64)>,
}

impl Component {
    /// A ground reaction component (`grf_*` in %BW, the moments in %BW·BH) from its stance
    /// curves, with the seed's figures for it.
    pub(crate) fn ground_reaction(
        name: &'static str,
        curves: Vec<(Vec<f64>, Vec<f64>)>,
        seed: Option<(f64, f64)>,
    ) -> Component {
        Component {
            name,
            unit: if name.starts_with("grf") {
                "%BW"
            } else {
                "%BW·BH"
            },
            agreement: agreement(&curves),
            curves,
            seed,
        }
    }
}

/// The whole evaluation.
pub struct GrfReport {
    pub trial: String,
    pub height_m: f64,
    pub mass_kg: f64,
    pub stances: usize,
    pub components: Vec<Component>,
}

/// The six ground reaction components in ground's axes: forces X, Y, Z then moments X, Y, Z.
pub(crate) const GROUND_COMPONENTS: [&str; 6] = [
    "grf_ap",
    "grf_vertical",
    "grf_ml",
    "grm_frontal",
    "grm_transverse",
    "grm_sagittal",
];

/// A force and moment as the six components' units: %BW and %BW·BH.
pub(crate) fn percent_bw(f: Vector3<f64>, m: Vector3<f64>, bw: f64, bwbh: f64) -> [f64; 6] {
    [
        f.x / bw,
        f.y / bw,
        f.z / bw,
        m.x / bwbh,
        m.y / bwbh,
        m.z / bwbh,
    ]
    .map(|v| v * 100.0)
}

/// One foot's plate samples over a stance `(side, t0, t1)`: their times and the six components
/// ([`percent_bw`]), the moments about the floor point under `pelvis_at(t)`.
pub(crate) fn plate_stance(
    forces: &Force,
    (side, t0, t1): (usize, f64, f64),
    pelvis_at: impl Fn(f64) -> Vector3<f64>,
    bw: f64,
    bwbh: f64,
) -> (Vec<f64>, Vec<Vec<f64>>) {
    let mut series: Vec<Vec<f64>> = vec![Vec::new(); 6];
    let mut times = Vec::new();
    for i in 0..forces.t.len() {
        let t = forces.t[i];
        if t < t0 || t > t1 {
            continue;
        }
        let pelvis = pelvis_at(t);
        let f = forces.f[side][i];
        let m = (forces.p[side][i] - Vector3::new(pelvis.x, 0.0, pelvis.z)).cross(&f)
            + Vector3::new(0.0, forces.ty[side][i], 0.0);
        for (s, v) in series.iter_mut().zip(percent_bw(f, m, bw, bwbh)) {
            s.push(v);
        }
        times.push(t);
    }
    (times, series)
}

/// The GRF&M components in the seed's table order.
pub const TABLE_ORDER: [&str; 6] = [
    "grf_ap",
    "grf_ml",
    "grf_vertical",
    "grm_frontal",
    "grm_sagittal",
    "grm_transverse",
];

/// Seed (Karatsidis et al.), IMC-driven with predicted GRF: ρ and RMSD.
pub(crate) fn seed_figures(name: &str) -> Option<(f64, f64)> {
    match name {
        "grf_vertical" => Some((0.97, 9.3)),
        "grf_ap" => Some((0.91, 5.5)),
        "grf_ml" => Some((0.80, 2.1)),
        "grm_sagittal" => Some((0.91, 1.6)),
        "grm_frontal" => Some((0.64, 0.9)),
        "grm_transverse" => Some((0.82, 0.2)),
        // Joint angles: ρ 0.95–0.99, RMSD 4.1–5.7° (sagittal); the upper end is quoted.
        "hip_flexion" | "knee_flexion" | "ankle_flexion" => Some((0.95, 5.7)),
        _ => None,
    }
}

pub(crate) struct Force {
    pub(crate) t: Vec<f64>,
    /// Per foot: force (N), COP (m), free moment about Y (N·m).
    pub(crate) f: [Vec<Vector3<f64>>; 2],
    pub(crate) p: [Vec<Vector3<f64>>; 2],
    pub(crate) ty: [Vec<f64>; 2],
}

pub(crate) fn read_forces(spec: &TrialSpec) -> Result<Force, GrfEvalError> {
    let path = spec.forces_path();
    let table = Table::read(&path).map_err(|e| GrfEvalError::Input(e.to_string()))?;
    let col = |name: String| {
        table.column(&name).ok_or_else(|| {
            GrfEvalError::Input(format!(
                "{}: no column {name:?} (named in the trial's [feet])",
                path.display()
            ))
        })
    };
    let mut f: [Vec<Vector3<f64>>; 2] = [Vec::new(), Vec::new()];
    let mut p: [Vec<Vector3<f64>>; 2] = [Vec::new(), Vec::new()];
    let mut ty: [Vec<f64>; 2] = [Vec::new(), Vec::new()];
    for (k, cols) in [&spec.feet.right, &spec.feet.left].iter().enumerate() {
        let fc = [
            col(format!("{}x", cols.force))?,
            col(format!("{}y", cols.force))?,
            col(format!("{}z", cols.force))?,
        ];
        let pc = [
            col(format!("{}x", cols.point))?,
            col(format!("{}y", cols.point))?,
            col(format!("{}z", cols.point))?,
        ];
        let tc = col(format!("{}y", cols.torque))?;
        for row in &table.rows {
            f[k].push(Vector3::new(row[fc[0]], row[fc[1]], row[fc[2]]));
            p[k].push(Vector3::new(row[pc[0]], row[pc[1]], row[pc[2]]));
            ty[k].push(row[tc]);
        }
    }
    Ok(Force {
        t: table.time.clone(),
        f,
        p,
        ty,
    })
}

/// Full stances (heel strike to toe-off) of each foot from the plates: vertical force above
/// `threshold` N, starting and ending inside the recording.
pub(crate) fn stances(forces: &Force, threshold: f64) -> Vec<(usize, f64, f64)> {
    let mut out = Vec::new();
    for side in 0..2 {
        let fy: Vec<f64> = forces.f[side].iter().map(|v| v.y).collect();
        let mut start = None;
        for i in 1..fy.len() {
            if fy[i] > threshold && fy[i - 1] <= threshold {
                start = Some(i);
            }
            if fy[i] <= threshold && fy[i - 1] > threshold {
                if let Some(s) = start.take() {
                    out.push((side, forces.t[s], forces.t[i]));
                }
            }
        }
    }
    out
}

/// Appends one stance's measured and predicted component series, each resampled to 0–100 % of
/// the stance (101 points), to `curves`; a stance with fewer than 10 samples on either side is
/// left out.
pub(crate) fn push_stance_curves(
    curves: &mut [Vec<(Vec<f64>, Vec<f64>)>],
    measured: (&[f64], &[Vec<f64>]),
    predicted: (&[f64], &[Vec<f64>]),
    (t0, t1): (f64, f64),
) {
    if measured.0.len() < 10 || predicted.0.len() < 10 {
        return;
    }
    for (c, curve) in curves.iter_mut().enumerate() {
        curve.push((
            resample(measured.0, &measured.1[c], t0, t1, 101),
            resample(predicted.0, &predicted.1[c], t0, t1, 101),
        ));
    }
}

/// Runs the trial through the hub in process; returns the motion and the decoded frames.
pub fn run_trial(
    spec: &TrialSpec,
    spec_path: &Path,
    seed: u64,
) -> Result<(MarkerMotion, Vec<SegmentFrame>), GrfEvalError> {
    let markers =
        Markers::read(&spec.markers_path()).map_err(|e| GrfEvalError::Input(e.to_string()))?;
    let motion = MarkerMotion::from_trial(spec, spec_path, &markers)
        .map_err(|e| GrfEvalError::Input(e.to_string()))?;
    let end = motion.end();
    let height = motion.height_m;
    let mut imus = VirtualImus::new(
        motion.clone(),
        SimConfig {
            seed,
            ..SimConfig::default()
        },
    );
    let mut out = Vec::new();
    let mut emit = |b: &[u8]| out.extend_from_slice(b);
    let mut hub = Hub::new(
        stride_sim::session::QEMU_IDENTITY,
        PipelineConfig::default(),
    );
    let commands = [
        HostMessage::SetBodyDimensions(BodyDimensions {
            height_m: height as f32,
            mass_kg: spec.subject.mass_kg as f32,
        }),
        // Calibrate in the middle of the synthetic N-pose, after the filters have converged.
        HostMessage::Calibrate {
            start_us: (0.5 * STAND_S * 1e6) as u64,
            window_us: (0.4 * STAND_S * 1e6) as u32,
        },
        HostMessage::Start,
    ];
    for c in commands {
        hub.on_command(c, Instant::ZERO, &mut emit);
    }
    let ticks = (end * 1000.0) as u64;
    for k in 0..ticks {
        let (set, _) = imus.sample(k);
        hub.on_samples(&set, &mut emit);
    }
    let (decoded, _, _) = decode_all(&out);
    Ok((motion, decoded.frames))
}

pub fn evaluate(spec_path: &Path, seed: u64) -> Result<GrfReport, GrfEvalError> {
    let spec = TrialSpec::load(spec_path).map_err(|e| GrfEvalError::Input(e.to_string()))?;
    let forces = read_forces(&spec)?;
    let (motion, frames) = run_trial(&spec, spec_path, seed)?;
    let mass = spec.subject.mass_kg;
    let bw = mass * 9.80665;
    let bwbh = bw * motion.height_m;
    let stance = stances(&forces, 20.0);
    if stance.is_empty() {
        return Err(GrfEvalError::Input(format!(
            "{}: no complete stance (vertical force rising above and falling below 20 N) in the force file",
            spec.forces_path().display()
        )));
    }
    // Predicted per-foot series at the frames' times (recording time), world = lab frame.
    let t_rec: Vec<f64> = frames
        .iter()
        .map(|f| f.t.micros as f64 * 1e-6 - motion.sim_time(0.0) + motion.trial_t0)
        .collect();
    // Force in %BW and moment in %BW·BH, appended to the six component series.
    let push_normalised = |series: &mut Vec<Vec<f64>>, f: Vector3<f64>, m: Vector3<f64>| {
        for (s, v) in series.iter_mut().zip(percent_bw(f, m, bw, bwbh)) {
            s.push(v);
        }
    };
    let names = GROUND_COMPONENTS;
    let mut curves: Vec<Vec<(Vec<f64>, Vec<f64>)>> = vec![Vec::new(); names.len()];
    for &(side, t0, t1) in &stance {
        // Measured: 6 components over the stance.
        let (tm, meas) = plate_stance(
            &forces,
            (side, t0, t1),
            |t| motion.poses(motion.sim_time(t))[0].origin,
            bw,
            bwbh,
        );
        let mut pred: Vec<Vec<f64>> = vec![Vec::new(); 6];
        let mut tp = Vec::new();
        for (k, fr) in frames.iter().enumerate() {
            let t = t_rec[k];
            if t < t0 - 0.02 || t > t1 + 0.02 {
                continue;
            }
            let foot = &fr.feet[side];
            let f = Vector3::new(
                foot.force.v.x as f64,
                foot.force.v.y as f64,
                foot.force.v.z as f64,
            );
            // The hub gives the COP relative to its pelvis: the moment about the floor point
            // below the pelvis follows directly.
            let cop = if foot.cop[0].is_finite() {
                Vector3::new(foot.cop[0] as f64, 0.0, foot.cop[1] as f64)
            } else {
                Vector3::zeros()
            };
            let free = if foot.free_moment.is_finite() {
                foot.free_moment as f64
            } else {
                0.0
            };
            let m = cop.cross(&f) + Vector3::new(0.0, free, 0.0);
            push_normalised(&mut pred, f, m);
            tp.push(t);
        }
        push_stance_curves(&mut curves, (&tm, &meas), (&tp, &pred), (t0, t1));
    }
    let mut components: Vec<Component> = names
        .iter()
        .zip(curves)
        .map(|(&name, c)| Component::ground_reaction(name, c, seed_figures(name)))
        .collect();
    // Reorder to the seed's table: AP, ML, vertical; frontal, sagittal, transverse.
    components.sort_by_key(|c| TABLE_ORDER.iter().position(|n| *n == c.name));

    // Joint angles against the optical IK, over the recording.
    if let Some(ik_path) = spec.ik_path() {
        let ik = Table::read(&ik_path).map_err(|e| GrfEvalError::Input(e.to_string()))?;
        let scale = if ik.in_degrees {
            1.0
        } else {
            180.0 / std::f64::consts::PI
        };
        for (name, label, sign) in [
            ("hip_flexion", "hip_flexion", 1.0),
            ("knee_flexion", "knee_angle", -1.0),
            ("ankle_flexion", "ankle_angle", 1.0),
        ] {
            let mut pairs = Vec::new();
            for side in Side::BOTH {
                let suffix = if side == Side::Right { "_r" } else { "_l" };
                let Some(c) = ik.column(&format!("{label}{suffix}")) else {
                    return Err(GrfEvalError::Input(format!(
                        "{}: no column {label}{suffix}",
                        ik_path.display()
                    )));
                };
                let t0 = ik
                    .time
                    .first()
                    .copied()
                    .unwrap_or(0.0)
                    .max(t_rec.first().copied().unwrap_or(0.0));
                let t1 = ik
                    .time
                    .last()
                    .copied()
                    .unwrap_or(0.0)
                    .min(t_rec.last().copied().unwrap_or(0.0));
                if t1 <= t0 {
                    continue;
                }
                let meas: Vec<f64> = ik
                    .column_values(c)
                    .iter()
                    .map(|v| v * scale * sign)
                    .collect();
                let pred: Vec<f64> = frames
                    .iter()
                    .map(|f| {
                        let q = f.segments.map(|s| s.orientation.q);
                        let a = leg_angles(&q, side);
                        let v = match name {
                            "hip_flexion" => a.hip_flexion,
                            "knee_flexion" => a.knee_flexion,
                            _ => a.ankle_dorsiflexion,
                        };
                        (v as f64).to_degrees()
                    })
                    .collect();
                let n = ((t1 - t0) * 100.0) as usize + 1;
                pairs.push((
                    resample(&ik.time, &meas, t0, t1, n),
                    resample(&t_rec, &pred, t0, t1, n),
                ));
            }
            components.push(Component {
                name,
                unit: "deg",
                agreement: agreement(&pairs),
                curves: pairs,
                seed: seed_figures(name),
            });
        }
    }
    Ok(GrfReport {
        trial: spec.name.clone(),
        height_m: motion.height_m,
        mass_kg: mass,
        stances: stance.len(),
        components,
    })
}

/// One row of the seed's table, the component's name in a column `name_width` wide.
pub fn component_row(c: &Component, name_width: usize) -> String {
    let a = &c.agreement;
    let seed = c
        .seed
        .map(|(rho, rmsd)| format!("{rho:.2} / {rmsd:.1}"))
        .unwrap_or_default();
    format!(
        "{:<name_width$} {:>7} {:>6.2} {:<6} {:>5} {:>8} {:>8}   {:>13}\n",
        c.name,
        cell(a.rho, 3),
        a.rmsd,
        c.unit,
        cell(a.rrmsd, 1),
        cell(a.magnitude, 1),
        cell(a.phase, 1),
        seed
    )
}

/// A table cell: `decimals` places, or `n/a` where the figure is undefined (ρ or a relative
/// error of constant curves, such as a force a planar model cannot produce or a coordinate
/// both motions hold).
pub fn cell(x: f64, decimals: usize) -> String {
    if x.is_finite() {
        format!("{x:.decimals$}")
    } else {
        "n/a".to_string()
    }
}

/// The seed's table layout, stride beside the seed.
pub fn table(r: &GrfReport) -> String {
    let mut s = format!(
        "trial {} ({:.2} m, {:.1} kg), {} full stances; IMC-driven, GRF&M predicted on the hub\n",
        r.trial, r.height_m, r.mass_kg, r.stances
    );
    s += &format!(
        "{:<16} {:>7} {:>9} {:>8} {:>8} {:>8}   {:>13}\n",
        "component", "ρ", "RMSD", "rRMSD %", "M %", "P %", "seed ρ / RMSD"
    );
    for c in &r.components {
        s += &component_row(c, 16);
    }
    s
}

/// The JSON summary: `{"components": {"<name>": {"rho", "rmsd", "rrmsd", "M", "P", "unit"}}}`.
pub fn to_json(r: &GrfReport) -> serde_json::Value {
    let mut comps = serde_json::Map::new();
    for c in &r.components {
        let a = &c.agreement;
        comps.insert(
            c.name.to_string(),
            serde_json::json!({"rho": a.rho, "rmsd": a.rmsd, "rrmsd": a.rrmsd, "M": a.magnitude, "P": a.phase, "unit": c.unit, "curves": a.curves}),
        );
    }
    serde_json::json!({"trial": r.trial, "stances": r.stances, "components": comps})
}

/// Writes each component's curves as `<name>.csv` (one column pair per curve).
pub fn write_curves(r: &GrfReport, dir: &Path) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut written = Vec::new();
    for c in &r.components {
        let path = dir.join(format!("{}.csv", c.name));
        let mut text = String::from("sample");
        for k in 0..c.curves.len() {
            text += &format!(",measured_{k},predicted_{k}");
        }
        text.push('\n');
        let len = c.curves.iter().map(|p| p.0.len()).max().unwrap_or(0);
        for i in 0..len {
            text += &i.to_string();
            for (m, p) in &c.curves {
                text += &format!(
                    ",{:.5},{:.5}",
                    m.get(i).copied().unwrap_or(f64::NAN),
                    p.get(i).copied().unwrap_or(f64::NAN)
                );
            }
            text.push('\n');
        }
        std::fs::write(&path, text)?;
        written.push(path);
    }
    Ok(written)
}
