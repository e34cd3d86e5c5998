//! The project's own lower-limb musculoskeletal model, for when no `.osim` is given.
//!
//! [`lower_limb`] builds an ordinary [`Model`] (every engine part works on it unchanged) scaled
//! from height and mass, with measured dimensions where known. Frames and conventions are
//! OpenSim's: ground Y up, X forward, Z right; every body frame at its proximal joint; the
//! pelvis origin at the midpoint of the hip joint centres (ISB, Wu et al. 2002, puts it at a hip
//! centre). Bodies: pelvis, femur, tibia, talus, calcn, toes per side, torso (trunk, head and
//! arms) on a 3-DOF lumbar joint. Coordinates carry OpenSim's gait-model names and sign
//! conventions (knee flexion negative, ankle dorsiflexion positive, subtalar inversion
//! positive), so tools comparing coordinates by name work. 42 muscle paths per leg
//! ([`muscles`]), and CoordinateActuators for the lumbar joint (the upper body).
//!
//! Joints: ground–pelvis 6 DOF (tilt Z, list X, rotation Y, then translations in ground);
//! hips 3 DOF (flexion Z, adduction X, rotation Y); the knee one DOF with the tibia translating
//! with flexion ([`segments::knee_translation`], fitted by polynomials over −120…10°); ankle about
//! Inman's talocrural axis; subtalar about Isman & Inman's axis; MTP about a transverse axis;
//! lumbar 3 DOF (extension Z, bending X, rotation Y).

pub mod compare;
pub mod muscles;
pub mod segments;
pub mod writer;

use crate::function::Function;
use crate::kinematics::{geometry, Geometry, GeometryWork};
use crate::model::{
    spanned_coordinates, Body, Coordinate, CoordinateActuator, Joint, Model, MotionType, Muscle,
    PathPoint, PointKind, TransformAxis, Xform,
};
use muscles::{Seg, MUSCLES, PCSA_REFERENCE_MASS, SPECIFIC_TENSION};
use nalgebra::{Matrix3, Vector3};
use segments::{masses, polyfit, Dims, MassProps};
pub use stride_core::body::anthropometry::MeasuredDimensions;
use stride_core::body::{plausible_height, plausible_mass, HEIGHT_RANGE_M, MASS_RANGE_KG};

/// The measured dimensions a subject may give, m, inclusive (0: not measured, scaled from
/// height); the longest, a hip height, stays well under 1.5 m on a 2.5 m person.
pub const DIMENSION_RANGE_M: (f64, f64) = (0.0, 1.5);

/// Who the model is scaled to.
#[derive(Clone, Copy, Debug)]
pub struct Subject {
    pub height_m: f64,
    pub mass_kg: f64,
    /// Measured dimensions (the hub's set); zero fields are scaled from height.
    pub dims: MeasuredDimensions,
}

impl Subject {
    pub fn new(height_m: f64, mass_kg: f64) -> Self {
        Self {
            height_m,
            mass_kg,
            dims: MeasuredDimensions::default(),
        }
    }
}

/// Why a subject cannot be modelled.
#[derive(Debug, thiserror::Error, PartialEq)]
#[non_exhaustive]
pub enum SubjectError {
    #[error("height {0} m is outside {lo}–{hi} m", lo = HEIGHT_RANGE_M.0, hi = HEIGHT_RANGE_M.1)]
    Height(f64),
    #[error("mass {0} kg is outside {lo}–{hi} kg", lo = MASS_RANGE_KG.0, hi = MASS_RANGE_KG.1)]
    Mass(f64),
    #[error(
        "measured {0} = {1} m is not a plausible length ({lo}–{hi} m)",
        lo = DIMENSION_RANGE_M.0,
        hi = DIMENSION_RANGE_M.1
    )]
    Dimension(&'static str, f64),
}

impl Subject {
    pub fn check(&self) -> Result<(), SubjectError> {
        if !plausible_height(self.height_m) {
            return Err(SubjectError::Height(self.height_m));
        }
        if !plausible_mass(self.mass_kg) {
            return Err(SubjectError::Mass(self.mass_kg));
        }
        let d = &self.dims;
        for (n, v) in [
            ("foot_length", d.foot_length),
            ("hip_height", d.hip_height),
            ("knee_height", d.knee_height),
            ("ankle_height", d.ankle_height),
            ("hip_width", d.hip_width),
            ("shoulder_width", d.shoulder_width),
        ] {
            let (lo, hi) = DIMENSION_RANGE_M;
            if !(v.is_finite() && (lo as f32..=hi as f32).contains(&v)) {
                return Err(SubjectError::Dimension(n, v as f64));
            }
        }
        Ok(())
    }
}

/// Degrees to radians.
fn rad(d: f64) -> f64 {
    d.to_radians()
}

struct Builder {
    m: Model,
}

/// One transform axis being declared: axis, coordinate (by joint-local index), function.
type AxisSpec = (Vector3<f64>, Option<usize>, Function);

fn lin() -> Function {
    Function::Linear {
        slope: 1.0,
        intercept: 0.0,
    }
}

fn zero() -> Function {
    Function::Constant(0.0)
}

/// Two unit axes completing `a` to an orthonormal set (OpenSim needs independent axes).
fn complete(a: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let t = if a.x.abs() < 0.9 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let b = a.cross(&t).normalize();
    let c = a.cross(&b).normalize();
    (b, c)
}

impl Builder {
    fn body(&mut self, name: &str, p: &MassProps) -> usize {
        self.m.bodies.push(Body {
            name: name.into(),
            mass: p.mass,
            com: p.com,
            inertia: p.inertia,
            joint: None,
        });
        self.m.bodies.len() - 1
    }

    /// A joint with its coordinates `(name, range, default)` and six axes.
    fn joint(
        &mut self,
        name: &str,
        parent: usize,
        child: usize,
        at: Vector3<f64>,
        coords: &[(&str, [f64; 2], f64)],
        axes: Vec<AxisSpec>,
    ) {
        let ji = self.m.joints.len();
        let first = self.m.coordinates.len();
        for (n, r, d) in coords {
            self.m.coordinates.push(Coordinate {
                name: (*n).into(),
                joint: ji,
                default_value: *d,
                range: *r,
                clamped: false,
                locked: false,
                motion: MotionType::Rotational,
            });
        }
        let axes: Vec<TransformAxis> = axes
            .into_iter()
            .map(|(a, c, f)| TransformAxis {
                axis: a.normalize(),
                func: f,
                coord: c.map(|k| first + k),
            })
            .collect();
        for k in 0..coords.len() {
            let rot = axes[..3]
                .iter()
                .any(|a| a.coord == Some(first + k) && !a.func.is_constant());
            if !rot {
                self.m.coordinates[first + k].motion = MotionType::Translational;
            }
        }
        self.m.joints.push(Joint {
            name: name.into(),
            kind: "CustomJoint".into(),
            parent_body: parent,
            child_body: child,
            parent_offset: Xform {
                rot: Matrix3::identity(),
                trans: at,
            },
            child_offset: Xform::identity(),
            axes,
            coords: (first..first + coords.len()).collect(),
        });
        self.m.bodies[child].joint = Some(ji);
    }

    /// A one-coordinate joint rotating about `axis` (plus optional coupled translations).
    fn hinge(
        &mut self,
        name: &str,
        (parent, child): (usize, usize),
        at: Vector3<f64>,
        coord: (&str, [f64; 2], f64),
        axis: Vector3<f64>,
        trans: [Function; 2],
    ) {
        let (b, c) = complete(&axis.normalize());
        let [tx, ty] = trans;
        let cx = (!tx.is_constant()).then_some(0);
        let cy = (!ty.is_constant()).then_some(0);
        self.joint(
            name,
            parent,
            child,
            at,
            &[coord],
            vec![
                (axis, Some(0), lin()),
                (b, None, zero()),
                (c, None, zero()),
                (Vector3::x(), cx, tx),
                (Vector3::y(), cy, ty),
                (Vector3::z(), None, zero()),
            ],
        );
    }
}

/// Mirror a right-side point or translation to the left.
fn mirror(p: Vector3<f64>, left: bool) -> Vector3<f64> {
    if left {
        Vector3::new(p.x, p.y, -p.z)
    } else {
        p
    }
}

/// Mirror a right-side rotation axis (a pseudo-vector) to the left, keeping the sign meaning.
fn mirror_axis(a: Vector3<f64>, left: bool) -> Vector3<f64> {
    if left {
        Vector3::new(-a.x, -a.y, a.z)
    } else {
        a
    }
}

/// The built-in lower-limb model for `subject` (see the module documentation). Subjects from
/// outside (files, the command line) should pass [`Subject::check`] first.
pub fn lower_limb(subject: &Subject) -> Model {
    let hub = stride_core::body::anthropometry::Dimensions::measured(
        subject.height_m as f32,
        &subject.dims,
    );
    let d = Dims::from_hub(&hub);
    let r = Dims::reference();
    let mp = masses(&d, &hub, subject.mass_kg);
    let mut b = Builder {
        m: Model {
            name: "stride_lower_limb".into(),
            file: "builtin:lower_limb".into(),
            gravity: Vector3::new(0.0, -9.80665, 0.0),
            bodies: vec![Body {
                name: "ground".into(),
                mass: 0.0,
                com: Vector3::zeros(),
                inertia: Matrix3::zeros(),
                joint: None,
            }],
            joints: Vec::new(),
            tree_order: Vec::new(),
            coordinates: Vec::new(),
            muscles: Vec::new(),
            actuators: Vec::new(),
            markers: Vec::new(),
            warnings: Vec::new(),
        },
    };
    let pelvis = b.body("pelvis", &mp.pelvis);
    b.joint(
        "ground_pelvis",
        0,
        pelvis,
        Vector3::zeros(),
        &[
            ("pelvis_tilt", [rad(-90.0), rad(90.0)], 0.0),
            ("pelvis_list", [rad(-90.0), rad(90.0)], 0.0),
            ("pelvis_rotation", [rad(-90.0), rad(90.0)], 0.0),
            ("pelvis_tx", [-5.0, 5.0], 0.0),
            ("pelvis_ty", [-1.0, 2.0], d.thigh + d.shank + d.ankle_height),
            ("pelvis_tz", [-3.0, 3.0], 0.0),
        ],
        vec![
            (Vector3::z(), Some(0), lin()),
            (Vector3::x(), Some(1), lin()),
            (Vector3::y(), Some(2), lin()),
            (Vector3::x(), Some(3), lin()),
            (Vector3::y(), Some(4), lin()),
            (Vector3::z(), Some(5), lin()),
        ],
    );
    // Knee functions (same for both sides: sagittal plane).
    let qs = segments::knee_samples(60);
    let kt: Vec<(f64, f64)> = qs
        .iter()
        .map(|&q| segments::knee_translation(&d, q))
        .collect();
    let kx = polyfit(&qs, &kt.iter().map(|t| t.0).collect::<Vec<_>>(), 6);
    let ky = polyfit(&qs, &kt.iter().map(|t| t.1).collect::<Vec<_>>(), 6);
    let pt: Vec<(f64, f64)> = qs
        .iter()
        .map(|&q| segments::patella_in_tibia(&d, q))
        .collect();
    let px = polyfit(&qs, &pt.iter().map(|t| t.0).collect::<Vec<_>>(), 6);
    let py = polyfit(&qs, &pt.iter().map(|t| t.1).collect::<Vec<_>>(), 6);

    let mut leg_bodies = Vec::new();
    for left in [false, true] {
        let s = if left { "l" } else { "r" };
        let femur = b.body(&format!("femur_{s}"), &mp.femur);
        let hip = mirror(Vector3::new(0.0, 0.0, 0.5 * d.hip_width), left);
        let sgn = if left { -1.0 } else { 1.0 };
        b.joint(
            &format!("hip_{s}"),
            pelvis,
            femur,
            hip,
            &[
                (&format!("hip_flexion_{s}"), [rad(-30.0), rad(120.0)], 0.0),
                (&format!("hip_adduction_{s}"), [rad(-50.0), rad(30.0)], 0.0),
                (&format!("hip_rotation_{s}"), [rad(-40.0), rad(40.0)], 0.0),
            ],
            vec![
                (Vector3::z(), Some(0), lin()),
                (Vector3::x() * sgn, Some(1), lin()),
                (Vector3::y() * sgn, Some(2), lin()),
                (Vector3::x(), None, zero()),
                (Vector3::y(), None, zero()),
                (Vector3::z(), None, zero()),
            ],
        );
        let tibia = b.body(&format!("tibia_{s}"), &mp.tibia);
        b.hinge(
            &format!("knee_{s}"),
            (femur, tibia),
            Vector3::new(0.0, -d.thigh, 0.0),
            (&format!("knee_angle_{s}"), segments::KNEE_RANGE, 0.0),
            Vector3::z(),
            [
                Function::Polynomial(kx.clone()),
                Function::Polynomial(ky.clone()),
            ],
        );
        let talus = b.body(&format!("talus_{s}"), &mp.talus);
        b.hinge(
            &format!("ankle_{s}"),
            (tibia, talus),
            d.ankle_in_tibia(),
            (&format!("ankle_angle_{s}"), [rad(-40.0), rad(30.0)], 0.0),
            mirror_axis(segments::ankle_axis_right(), left),
            [zero(), zero()],
        );
        let calcn = b.body(&format!("calcn_{s}"), &mirror_props(&mp.calcn, left));
        b.hinge(
            &format!("subtalar_{s}"),
            (talus, calcn),
            d.subtalar_in_talus(),
            (&format!("subtalar_angle_{s}"), [rad(-20.0), rad(20.0)], 0.0),
            mirror_axis(segments::subtalar_axis_right(), left),
            [zero(), zero()],
        );
        let toes = b.body(&format!("toes_{s}"), &mp.toes);
        b.hinge(
            &format!("mtp_{s}"),
            (calcn, toes),
            d.mtp_from_ankle() - d.subtalar_in_talus(),
            (&format!("mtp_angle_{s}"), [rad(-30.0), rad(30.0)], 0.0),
            Vector3::z(),
            [zero(), zero()],
        );
        leg_bodies.push((left, femur, tibia, calcn, toes));
    }
    let torso = b.body("torso", &mp.torso);
    b.joint(
        "back",
        pelvis,
        torso,
        Vector3::new(0.0, d.pelvis_height, 0.0),
        &[
            ("lumbar_extension", [rad(-90.0), rad(90.0)], 0.0),
            ("lumbar_bending", [rad(-90.0), rad(90.0)], 0.0),
            ("lumbar_rotation", [rad(-90.0), rad(90.0)], 0.0),
        ],
        vec![
            (Vector3::z(), Some(0), lin()),
            (Vector3::x(), Some(1), lin()),
            (Vector3::y(), Some(2), lin()),
            (Vector3::x(), None, zero()),
            (Vector3::y(), None, zero()),
            (Vector3::z(), None, zero()),
        ],
    );
    b.m.tree_order = tree_order(&b.m);

    // Muscles.
    let strength_scale = subject.mass_kg / PCSA_REFERENCE_MASS;
    let len_scale = d.height / r.height;
    for &(left, femur, tibia, calcn, toes) in &leg_bodies {
        let s = if left { "l" } else { "r" };
        let knee = b.m.coordinate_index(&format!("knee_angle_{s}"));
        let hip_flexion = b.m.coordinate_index(&format!("hip_flexion_{s}"));
        for def in MUSCLES {
            let mut points = Vec::new();
            for (k, (seg, p)) in def.points.iter().enumerate() {
                let p = Vector3::from(*p);
                let (body, loc, kind) = match seg {
                    Seg::Pelvis => {
                        let k = d.pelvis_width / r.pelvis_width;
                        let hip = Vector3::new(0.0, 0.0, 0.5 * d.hip_width);
                        (pelvis, hip + p * k, PointKind::Fixed)
                    }
                    Seg::Femur => (femur, p * (d.thigh / r.thigh), PointKind::Fixed),
                    Seg::FemurInHipExtension => (
                        femur,
                        p * (d.thigh / r.thigh),
                        PointKind::Conditional {
                            coord: hip_flexion.expect("hip flexion coordinate exists"),
                            range: [-std::f64::consts::FRAC_PI_2, 0.0],
                        },
                    ),
                    Seg::Tibia => (tibia, p * (d.shank / r.shank), PointKind::Fixed),
                    Seg::Foot | Seg::Toes => {
                        let (kx, ky) = (
                            d.foot_length / r.foot_length,
                            d.ankle_height / r.ankle_height,
                        );
                        let rel = Vector3::new(p.x * kx, p.y * ky, p.z * kx);
                        if *seg == Seg::Foot {
                            (calcn, rel - d.subtalar_in_talus(), PointKind::Fixed)
                        } else {
                            (toes, rel - d.mtp_from_ankle(), PointKind::Fixed)
                        }
                    }
                    Seg::Patella => {
                        let c = knee.expect("knee coordinate exists");
                        let (x0, y0) = segments::patella_in_tibia(&d, 0.0);
                        (
                            tibia,
                            Vector3::new(x0, y0, 0.0),
                            PointKind::Moving {
                                loc: Box::new([
                                    (Function::Polynomial(px.clone()), Some(c)),
                                    (Function::Polynomial(py.clone()), Some(c)),
                                    (Function::Constant(0.0), Some(c)),
                                ]),
                            },
                        )
                    }
                };
                let name = format!("{}_{s}-P{}", def.name, k + 1);
                points.push(PathPoint {
                    name,
                    body,
                    frame: Xform::identity(),
                    location: mirror(loc, left),
                    kind,
                });
            }
            let f0 = def.pcsa * SPECIFIC_TENSION * strength_scale;
            b.m.muscles.push(Muscle {
                name: format!("{}_{s}", def.name),
                class: "Thelen2003Muscle".into(),
                max_isometric_force: f0,
                optimal_fiber_length: def.fibre / 100.0 * len_scale,
                tendon_slack_length: f64::NAN,
                pennation_angle_at_optimal: rad(def.pennation),
                min_control: 0.01,
                max_control: 1.0,
                points,
                spanned: Vec::new(),
            });
        }
    }
    for i in 0..b.m.muscles.len() {
        let sp = spanned_coordinates(&b.m, &b.m.muscles[i]);
        b.m.muscles[i].spanned = sp;
    }
    // Tendon slack: the muscle-tendon length in the default pose less the fibre's projection.
    let mut g = Geometry::default();
    geometry(&b.m, &b.m.default_q(), &mut GeometryWork::default(), &mut g);
    for (m, &l) in b.m.muscles.iter_mut().zip(&g.lengths) {
        let fibre = m.optimal_fiber_length * m.pennation_angle_at_optimal.cos();
        m.tendon_slack_length = (l - fibre).max(0.2 * m.optimal_fiber_length);
    }
    // Upper body: torque actuators at the lumbar joint. 300 N·m exceeds trunk extensor
    // strength in healthy adults, so the recruitment is never limited by the upper body.
    for c in ["lumbar_extension", "lumbar_bending", "lumbar_rotation"] {
        if let Some(ci) = b.m.coordinate_index(c) {
            b.m.actuators.push(CoordinateActuator {
                name: format!("{c}_torque"),
                coord: ci,
                optimal_force: 300.0,
                min_control: -1.0,
                max_control: 1.0,
            });
        }
    }
    b.m
}

fn mirror_props(p: &MassProps, left: bool) -> MassProps {
    let mut q = *p;
    q.com = mirror(p.com, left);
    if left {
        // Reflection z → −z flips the signs of the xz and yz products of inertia.
        let s = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, -1.0));
        q.inertia = s * p.inertia * s;
    }
    q
}

/// Joints from ground outwards, breadth first, in joint order among siblings.
fn tree_order(m: &Model) -> Vec<usize> {
    let mut order = Vec::new();
    let mut frontier = vec![0usize];
    while !frontier.is_empty() {
        let mut next = Vec::new();
        for &body in &frontier {
            for (ji, j) in m.joints.iter().enumerate() {
                if j.parent_body == body {
                    order.push(ji);
                    next.push(j.child_body);
                }
            }
        }
        frontier = next;
    }
    order
}
