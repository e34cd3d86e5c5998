//! Running the analysis over a motion's frames: per frame, the model's pose and muscle geometry,
//! inverse dynamics with the external loads, and muscle recruitment. The frames are split into
//! consecutive chunks run on threads, each chunk with its own kept recruitment problem.

use super::layout::recruitment_layout;
use super::motion::Motion;
use crate::dynamics::{inverse_dynamics, BodyLoad, IdWork};
use crate::external::ExternalLoads;
use crate::kinematics::{body_poses, geometry, Geometry, GeometryWork};
use crate::model::{CoordinateActuator, Model, Xform};
use crate::recruit::{ConeForm, Layout, RecruitError, Recruiter};
use std::time::Instant;

/// How the analysis is run.
#[derive(Clone, Debug)]
pub struct AnalyzeOptions {
    pub exponent: u32,
    /// Overrides the muscles' min_control.
    pub min_activation: Option<f64>,
    /// Forces are activation × max isometric force (OpenSim's `use_muscle_physiology = false`).
    pub constant_strength: bool,
    pub threads: usize,
    /// Skip muscle recruitment (inverse dynamics only).
    pub recruit: bool,
    /// How the p = 3 criterion is written as cones.
    pub cone: ConeForm,
}

impl Default for AnalyzeOptions {
    fn default() -> Self {
        Self {
            exponent: 3,
            min_activation: None,
            constant_strength: true,
            threads: 1,
            recruit: true,
            cone: ConeForm::Power,
        }
    }
}

/// Summed wall time of each stage over all frames (seconds).
#[derive(Clone, Debug, Default)]
pub struct StageTimes {
    pub kinematics: f64,
    pub inverse_dynamics: f64,
    pub recruitment: f64,
}

/// What the analysis of every frame gives.
#[derive(Debug)]
pub struct Results {
    pub times: Vec<f64>,
    /// Per frame, model coordinate order.
    pub tau: Vec<Vec<f64>>,
    pub geometry: Vec<Geometry>,
    /// Muscles then coordinate actuators.
    pub actuator_names: Vec<String>,
    pub actuator_strength: Vec<f64>,
    pub activations: Vec<Vec<f64>>,
    /// The frames whose recruitment has no optimum (their activations are the solver's last
    /// iterate), in time order.
    pub failures: Vec<RecruitError>,
    pub stage: StageTimes,
    pub total_s: f64,
    pub solver_iterations: u64,
}

/// Why the analysis stopped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum AnalyzeError {
    /// The recruitment problem could not be set up or updated at the frame at `time` (s).
    #[error("{source}")]
    Recruit {
        time: f64,
        #[source]
        source: RecruitError,
    },
    /// A worker thread panicked.
    #[error("a worker thread panicked")]
    WorkerPanicked,
}

/// Runs the analysis over all frames of `motion`.
pub fn analyze(
    model: &Model,
    motion: &Motion,
    loads: Option<&ExternalLoads>,
    extra_actuators: &[CoordinateActuator],
    opts: &AnalyzeOptions,
    warnings: &mut Vec<String>,
) -> Result<Results, AnalyzeError> {
    let start = Instant::now();
    let (layout, row_of, acts) = recruitment_layout(model, extra_actuators, opts, warnings);
    if !opts.constant_strength {
        warnings.push("force-length-velocity muscle physiology is not modelled yet: muscle strengths are their max isometric forces (as --constant-strength)".into());
    }
    if let Some(l) = loads {
        warnings.extend(l.uncovered(&motion.times));
    }
    let run = Run {
        model,
        motion,
        loads,
        layout: &layout,
        row_of: &row_of,
        acts: &acts,
        recruit: opts.recruit,
    };
    let chunks = run.in_chunks(opts.threads);
    let mut res = run.gather(chunks)?;
    res.total_s = start.elapsed().as_secs_f64();
    Ok(res)
}

/// What every frame of a run shares.
struct Run<'r> {
    model: &'r Model,
    motion: &'r Motion,
    loads: Option<&'r ExternalLoads>,
    layout: &'r Layout,
    /// Per coordinate, its row in the recruitment problem.
    row_of: &'r [Option<usize>],
    /// The coordinate actuators (the model's, then the extra ones).
    acts: &'r [CoordinateActuator],
    recruit: bool,
}

/// One frame's results.
struct FrameOut {
    tau: Vec<f64>,
    geometry: Geometry,
    activations: Vec<f64>,
    failure: Option<RecruitError>,
    iterations: u32,
}

/// A chunk's frames in order, its stage times, and the error that stopped it.
struct Chunk {
    frames: Vec<FrameOut>,
    times: StageTimes,
    error: Option<AnalyzeError>,
}

/// A chunk's work space, kept from frame to frame: the recruitment problem keeps its structure.
struct FrameWork {
    gw: GeometryWork,
    idw: IdWork,
    poses: Vec<Xform>,
    body_loads: Vec<BodyLoad>,
    recruiter: Option<Recruiter>,
    /// Per actuator, its generalised force per unit activation on each of its rows.
    coeff: Vec<Vec<f64>>,
    /// Per row, the generalised force to balance.
    rhs: Vec<f64>,
}

impl Run<'_> {
    /// The frames split into `threads` consecutive chunks, run in parallel.
    fn in_chunks(&self, threads: usize) -> Vec<Chunk> {
        let nf = self.motion.times.len();
        let threads = threads.clamp(1, nf.max(1));
        let chunk = nf.div_ceil(threads);
        if threads == 1 {
            return vec![self.chunk(0, nf)];
        }
        std::thread::scope(|s| {
            let hs: Vec<_> = (0..threads)
                .map(|t| {
                    let (lo, hi) = (t * chunk, ((t + 1) * chunk).min(nf));
                    s.spawn(move || self.chunk(lo, hi))
                })
                .collect();
            hs.into_iter()
                .map(|h| {
                    h.join().unwrap_or_else(|_| Chunk {
                        frames: Vec::new(),
                        times: StageTimes::default(),
                        error: Some(AnalyzeError::WorkerPanicked),
                    })
                })
                .collect()
        })
    }

    /// Frames `lo..hi` in order, up to the first error.
    fn chunk(&self, lo: usize, hi: usize) -> Chunk {
        let mut work = FrameWork {
            gw: GeometryWork::default(),
            idw: IdWork::default(),
            poses: Vec::new(),
            body_loads: Vec::new(),
            recruiter: None,
            coeff: self
                .layout
                .actuators
                .iter()
                .map(|a| vec![0.0; a.coords.len()])
                .collect(),
            rhs: vec![0.0; self.layout.n_rows],
        };
        let mut out = Chunk {
            frames: Vec::with_capacity(hi - lo),
            times: StageTimes::default(),
            error: None,
        };
        for f in lo..hi {
            match self.frame(f, &mut work, &mut out.times) {
                Ok(fo) => out.frames.push(fo),
                Err(e) => {
                    out.error = Some(e);
                    break;
                }
            }
        }
        out
    }

    /// Frame `f`: muscle geometry, inverse dynamics, recruitment.
    fn frame(
        &self,
        f: usize,
        w: &mut FrameWork,
        times: &mut StageTimes,
    ) -> Result<FrameOut, AnalyzeError> {
        let (model, motion) = (self.model, self.motion);
        let (q, u, a) = (&motion.q[f], &motion.u[f], &motion.a[f]);
        let t0 = Instant::now();
        let mut g = Geometry::default();
        geometry(model, q, &mut w.gw, &mut g);
        let t1 = Instant::now();
        w.body_loads.clear();
        if let Some(l) = self.loads {
            body_poses(model, q, &mut w.poses);
            l.at(motion.times[f], &w.poses, &mut w.body_loads);
        }
        let mut tau = Vec::new();
        inverse_dynamics(model, q, u, a, &w.body_loads, &mut w.idw, &mut tau);
        let t2 = Instant::now();
        let (activations, failure, iterations) = if self.recruit {
            self.recruit_frame(f, &g, &tau, w)?
        } else {
            (Vec::new(), None, 0)
        };
        let t3 = Instant::now();
        times.kinematics += (t1 - t0).as_secs_f64();
        times.inverse_dynamics += (t2 - t1).as_secs_f64();
        times.recruitment += (t3 - t2).as_secs_f64();
        Ok(FrameOut {
            tau,
            geometry: g,
            activations,
            failure,
            iterations,
        })
    }

    /// Frame `f`'s recruitment: its activations, its failure if it has no optimum, and the
    /// solver's iterations.
    fn recruit_frame(
        &self,
        f: usize,
        g: &Geometry,
        tau: &[f64],
        w: &mut FrameWork,
    ) -> Result<(Vec<f64>, Option<RecruitError>, u32), AnalyzeError> {
        let time = self.motion.times[f];
        let at = |source| AnalyzeError::Recruit { time, source };
        self.fill_problem(g, tau, &mut w.coeff, &mut w.rhs);
        let r = match &mut w.recruiter {
            Some(r) => r,
            slot => slot.insert(Recruiter::new(self.layout.clone(), &w.coeff, &w.rhs).map_err(at)?),
        };
        let s = r.solve(&w.coeff, &w.rhs).map_err(at)?;
        let failure = s.failure(time);
        Ok((s.activations, failure, r.last_iterations))
    }

    /// The frame's problem: each muscle's moment arms times its strength on the rows it spans,
    /// each coordinate actuator's optimal force, and the generalised forces to balance.
    fn fill_problem(&self, g: &Geometry, tau: &[f64], coeff: &mut [Vec<f64>], rhs: &mut [f64]) {
        let nm = self.model.muscles.len();
        for (i, m) in self.model.muscles.iter().enumerate() {
            let strength = m.max_isometric_force;
            let mut k = 0;
            for (pos, &c) in m.spanned.iter().enumerate() {
                if self.row_of[c].is_some() {
                    coeff[i][k] = g.moment_arms[i][pos] * strength;
                    k += 1;
                }
            }
        }
        for (j, act) in self.acts.iter().enumerate() {
            if !coeff[nm + j].is_empty() {
                coeff[nm + j][0] = act.optimal_force;
            }
        }
        for (c, r) in self.row_of.iter().enumerate() {
            if let Some(r) = r {
                rhs[*r] = tau[c];
            }
        }
    }

    /// The chunks' frames in order; the first error of a chunk, if any.
    fn gather(&self, chunks: Vec<Chunk>) -> Result<Results, AnalyzeError> {
        let (model, nf) = (self.model, self.motion.times.len());
        let mut res = Results {
            times: self.motion.times.clone(),
            tau: Vec::with_capacity(nf),
            geometry: Vec::with_capacity(nf),
            actuator_names: self
                .layout
                .actuators
                .iter()
                .map(|a| a.name.clone())
                .collect(),
            actuator_strength: model
                .muscles
                .iter()
                .map(|m| m.max_isometric_force)
                .chain(self.acts.iter().map(|a| a.optimal_force))
                .collect(),
            activations: Vec::with_capacity(nf),
            failures: Vec::new(),
            stage: StageTimes::default(),
            total_s: 0.0,
            solver_iterations: 0,
        };
        for c in chunks {
            if let Some(e) = c.error {
                return Err(e);
            }
            res.stage.kinematics += c.times.kinematics;
            res.stage.inverse_dynamics += c.times.inverse_dynamics;
            res.stage.recruitment += c.times.recruitment;
            for fo in c.frames {
                res.failures.extend(fo.failure);
                res.solver_iterations += fo.iterations as u64;
                res.tau.push(fo.tau);
                res.geometry.push(fo.geometry);
                res.activations.push(fo.activations);
            }
        }
        Ok(res)
    }
}
