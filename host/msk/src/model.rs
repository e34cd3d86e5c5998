//! OpenSim 4.x `.osim` import.
//!
//! Reads bodies, joints (CustomJoint with its SpatialTransform, and the fixed-axis joint types
//! expressed as equivalent spatial transforms), coordinates, muscles of any `*Muscle` class with
//! their GeometryPath (PathPoint, ConditionalPathPoint, MovingPathPoint) and CoordinateActuators.
//! Conventions (OpenSim/Simbody, `MobilizedBody::FunctionBased` and `PhysicalOffsetFrame`):
//! - a SpatialTransform gives `X_FM`: rotation `R(θ1,a1)·R(θ2,a2)·R(θ3,a3)` (a body-fixed
//!   sequence: each later axis is carried by the earlier rotations) and translation
//!   `s4 a4 + s5 a5 + s6 a6` with the translation axes in the parent frame F;
//! - `PhysicalOffsetFrame.orientation` is a body-fixed X-Y-Z rotation sequence;
//! - `Body.inertia` is `[Ixx Iyy Izz Ixy Ixz Iyz]` about the mass centre, in the body frame.
//!
//! Wrap objects are read and reported as warnings (paths are straight lines between points).
//! An element that would change the mechanics and is not understood is an error naming it and
//! its line.

use stride_lab::formats::number::parse_f64;
use super::error::OsimError;
use super::function::{CubicSpline, Function};
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use roxmltree::{Document, Node};
use std::collections::HashMap;
use std::path::Path;

/// A rigid transform: `p_parent = rot * p_child + trans`.
#[derive(Clone, Copy, Debug)]
pub struct Xform {
    pub rot: Matrix3<f64>,
    pub trans: Vector3<f64>,
}

impl Xform {
    pub fn identity() -> Self {
        Self {
            rot: Matrix3::identity(),
            trans: Vector3::zeros(),
        }
    }
    pub fn compose(&self, o: &Xform) -> Xform {
        Xform {
            rot: self.rot * o.rot,
            trans: self.rot * o.trans + self.trans,
        }
    }
    pub fn inverse(&self) -> Xform {
        let rt = self.rot.transpose();
        Xform {
            rot: rt,
            trans: -(rt * self.trans),
        }
    }
    pub fn apply(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rot * p + self.trans
    }
}

/// Rotation about a unit axis.
pub fn axis_rotation(axis: &Vector3<f64>, angle: f64) -> Matrix3<f64> {
    *Rotation3::from_axis_angle(&Unit::new_unchecked(*axis), angle).matrix()
}

/// Body-fixed X-Y-Z sequence.
pub fn body_fixed_xyz(a: &Vector3<f64>) -> Matrix3<f64> {
    axis_rotation(&Vector3::x(), a.x)
        * axis_rotation(&Vector3::y(), a.y)
        * axis_rotation(&Vector3::z(), a.z)
}

#[derive(Clone, Debug)]
pub struct Body {
    pub name: String,
    pub mass: f64,
    pub com: Vector3<f64>,
    /// About the mass centre, body frame.
    pub inertia: Matrix3<f64>,
    /// Joint whose child this body is (None for ground).
    pub joint: Option<usize>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotionType {
    Rotational,
    Translational,
}

#[derive(Clone, Debug)]
pub struct Coordinate {
    pub name: String,
    pub joint: usize,
    pub default_value: f64,
    pub range: [f64; 2],
    pub clamped: bool,
    pub locked: bool,
    pub motion: MotionType,
}

/// One of the six spatial-transform axes: value `func(q[coord])` (or `func(0)` when constant).
#[derive(Clone, Debug)]
pub struct TransformAxis {
    pub axis: Vector3<f64>,
    pub func: Function,
    pub coord: Option<usize>,
}

#[derive(Clone, Debug)]
pub struct Joint {
    pub name: String,
    pub kind: String,
    pub parent_body: usize,
    pub child_body: usize,
    /// Pose of the joint's parent frame F in the parent body.
    pub parent_offset: Xform,
    /// Pose of the joint's child frame M in the child body.
    pub child_offset: Xform,
    /// rotation1..3, translation1..3.
    pub axes: Vec<TransformAxis>,
    pub coords: Vec<usize>,
}

#[derive(Clone, Debug)]
pub enum PointKind {
    Fixed,
    /// Active while `range[0] <= q[coord] <= range[1]`.
    Conditional {
        coord: usize,
        range: [f64; 2],
    },
    /// Location components as functions of coordinates (None: constant from `location`).
    Moving {
        loc: Box<[(Function, Option<usize>); 3]>,
    },
}

#[derive(Clone, Debug)]
pub struct PathPoint {
    pub name: String,
    pub body: usize,
    /// The point's frame in its body (identity when attached to the body itself).
    pub frame: Xform,
    pub location: Vector3<f64>,
    pub kind: PointKind,
}

#[derive(Clone, Debug)]
pub struct Muscle {
    pub name: String,
    pub class: String,
    pub max_isometric_force: f64,
    pub optimal_fiber_length: f64,
    pub tendon_slack_length: f64,
    pub pennation_angle_at_optimal: f64,
    pub min_control: f64,
    pub max_control: f64,
    pub points: Vec<PathPoint>,
    /// Coordinates whose change can change the path length (joints between its bodies).
    pub spanned: Vec<usize>,
}

#[derive(Clone, Debug)]
pub struct CoordinateActuator {
    pub name: String,
    pub coord: usize,
    pub optimal_force: f64,
    pub min_control: f64,
    pub max_control: f64,
}

#[derive(Clone, Debug)]
pub struct Model {
    pub name: String,
    pub file: String,
    pub gravity: Vector3<f64>,
    /// Index 0 is ground.
    pub bodies: Vec<Body>,
    pub joints: Vec<Joint>,
    /// Joint indices from ground outwards (breadth first, file order among siblings): Simbody's
    /// multibody tree order, the order of OpenSim's inverse dynamics output.
    pub tree_order: Vec<usize>,
    pub coordinates: Vec<Coordinate>,
    pub muscles: Vec<Muscle>,
    pub actuators: Vec<CoordinateActuator>,
    /// The model's MarkerSet (empty when it has none): anatomical landmarks for registering the
    /// model to measured segments.
    pub markers: Vec<Marker>,
    pub warnings: Vec<String>,
}

/// A marker fixed to a body.
#[derive(Clone, Debug)]
pub struct Marker {
    pub name: String,
    pub body: usize,
    /// In the body's frame, m.
    pub location: Vector3<f64>,
}

impl Model {
    pub fn marker(&self, name: &str) -> Option<&Marker> {
        self.markers.iter().find(|m| m.name == name)
    }
    pub fn coordinate_index(&self, name: &str) -> Option<usize> {
        self.coordinates.iter().position(|c| c.name == name)
    }
    pub fn body_index(&self, name: &str) -> Option<usize> {
        self.bodies.iter().position(|b| b.name == name)
    }
    /// Coordinates in tree order (OpenSim's ID column order).
    pub fn coordinates_in_tree_order(&self) -> Vec<usize> {
        self.tree_order
            .iter()
            .flat_map(|&j| self.joints[j].coords.iter().copied())
            .collect()
    }
    pub fn default_q(&self) -> Vec<f64> {
        self.coordinates.iter().map(|c| c.default_value).collect()
    }

    pub fn from_file(path: impl AsRef<Path>) -> Result<Model, OsimError> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path)
            .map_err(|e| OsimError::new(path, None, format!("cannot read: {e}")))?;
        Self::parse(&text, path)
    }

    pub fn parse(text: &str, path: impl AsRef<Path>) -> Result<Model, OsimError> {
        Model::build(text, path.as_ref())
    }
}

struct Frame {
    /// Component path of the frame's parent (socket_parent), as written.
    parent: String,
    xform: Xform,
}

struct Parser<'a, 'i> {
    doc: &'a Document<'i>,
    file: &'a Path,
    warnings: Vec<String>,
}

fn tag<'b>(n: &Node<'b, '_>) -> &'b str {
    n.tag_name().name()
}

fn elements<'a, 'i>(n: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    n.children().filter(|c| c.is_element())
}

fn child<'a, 'i>(n: Node<'a, 'i>, name: &str) -> Option<Node<'a, 'i>> {
    elements(n).find(|c| tag(c) == name)
}

fn text_of<'a>(n: Node<'a, '_>) -> &'a str {
    n.text().unwrap_or("").trim()
}

impl Model {
    fn build(text: &str, file: &Path) -> Result<Model, OsimError> {
        let doc = Document::parse(text).map_err(|e| {
            let pos = e.pos();
            OsimError::new(file, Some(pos.row as usize), format!("malformed XML: {e}"))
        })?;
        let mut p = Parser {
            doc: &doc,
            file,
            warnings: Vec::new(),
        };
        p.model()
    }
}

impl<'a, 'i> Parser<'a, 'i> {
    fn line(&self, n: Node) -> usize {
        self.doc.text_pos_at(n.range().start).row as usize
    }

    fn err(&self, n: Node, msg: impl Into<String>) -> OsimError {
        OsimError::new(self.file, Some(self.line(n)), msg)
    }

    fn name_of(&self, n: Node) -> String {
        n.attribute("name").unwrap_or("").to_string()
    }

    fn req(&self, n: Node<'a, 'i>, name: &str) -> Result<Node<'a, 'i>, OsimError> {
        child(n, name)
            .ok_or_else(|| self.err(n, format!("<{}{}> has no <{name}>", tag(&n), self.label(n))))
    }

    fn label(&self, n: Node) -> String {
        n.attribute("name")
            .map(|s| format!(" name=\"{s}\""))
            .unwrap_or_default()
    }

    fn f64_of(&self, n: Node, s: &str) -> Result<f64, OsimError> {
        parse_f64(s).ok_or_else(|| self.err(n, format!("<{}>: '{s}' is not a number", tag(&n))))
    }

    fn num(&self, n: Node<'a, 'i>, name: &str) -> Result<f64, OsimError> {
        let c = self.req(n, name)?;
        self.f64_of(c, text_of(c))
    }

    fn num_or(&self, n: Node<'a, 'i>, name: &str, default: f64) -> Result<f64, OsimError> {
        match child(n, name) {
            Some(c) if !text_of(c).is_empty() => self.f64_of(c, text_of(c)),
            _ => Ok(default),
        }
    }

    fn nums(&self, n: Node) -> Result<Vec<f64>, OsimError> {
        text_of(n)
            .split_whitespace()
            .map(|s| self.f64_of(n, s))
            .collect()
    }

    fn vec3(&self, n: Node<'a, 'i>, name: &str) -> Result<Vector3<f64>, OsimError> {
        let c = self.req(n, name)?;
        let v = self.nums(c)?;
        if v.len() != 3 {
            return Err(self.err(c, format!("<{name}> needs 3 numbers, found {}", v.len())));
        }
        Ok(Vector3::new(v[0], v[1], v[2]))
    }

    fn bool_of(&self, n: Node<'a, 'i>, name: &str) -> Result<bool, OsimError> {
        match child(n, name).map(text_of) {
            None | Some("") => Ok(false),
            Some("true") | Some("1") => Ok(true),
            Some("false") | Some("0") => Ok(false),
            Some(s) => Err(self.err(n, format!("<{name}>: '{s}' is not true/false"))),
        }
    }

    fn objects(&self, set: Node<'a, 'i>) -> Vec<Node<'a, 'i>> {
        child(set, "objects")
            .map(|o| elements(o).collect())
            .unwrap_or_default()
    }

    fn function(&self, n: Node<'a, 'i>) -> Result<Function, OsimError> {
        let what = tag(&n);
        Ok(match what {
            "Constant" => Function::Constant(self.num(n, "value")?),
            "LinearFunction" => {
                let c = self.nums(self.req(n, "coefficients")?)?;
                if c.len() != 2 {
                    return Err(
                        self.err(n, "LinearFunction needs 2 coefficients (slope intercept)")
                    );
                }
                Function::Linear {
                    slope: c[0],
                    intercept: c[1],
                }
            }
            "PolynomialFunction" => {
                let c = self.nums(self.req(n, "coefficients")?)?;
                if c.is_empty() {
                    return Err(self.err(n, "PolynomialFunction has no coefficients"));
                }
                Function::Polynomial(c)
            }
            "SimmSpline" | "NaturalCubicSpline" | "PiecewiseLinearFunction" => {
                let x = self.nums(self.req(n, "x")?)?;
                let y = self.nums(self.req(n, "y")?)?;
                if what == "PiecewiseLinearFunction" {
                    if x.is_empty() || x.len() != y.len() || x.windows(2).any(|w| w[1] <= w[0]) {
                        return Err(self.err(
                            n,
                            "PiecewiseLinearFunction needs increasing x and as many y",
                        ));
                    }
                    Function::PiecewiseLinear { x, y }
                } else {
                    let s = if what == "SimmSpline" {
                        CubicSpline::fmm(x, y)
                    } else {
                        CubicSpline::natural(x, y)
                    };
                    Function::Spline(s.map_err(|e| self.err(n, format!("{what}: {e}")))?)
                }
            }
            "MultiplierFunction" => {
                let scale = self.num_or(n, "scale", 1.0)?;
                let f = self.req(n, "function")?;
                let inner = elements(f)
                    .next()
                    .ok_or_else(|| self.err(f, "MultiplierFunction has an empty <function>"))?;
                Function::Multiplier {
                    scale,
                    inner: Box::new(self.function(inner)?),
                }
            }
            other => return Err(self.err(n, format!("unsupported function <{other}>"))),
        })
    }

    /// The single function element inside `n` (a TransformAxis or a location holder).
    fn inner_function(&self, n: Node<'a, 'i>) -> Result<Option<Function>, OsimError> {
        for c in elements(n) {
            match tag(&c) {
                "Constant"
                | "LinearFunction"
                | "PolynomialFunction"
                | "SimmSpline"
                | "NaturalCubicSpline"
                | "PiecewiseLinearFunction"
                | "MultiplierFunction" => return self.function(c).map(Some),
                "function" => {
                    if let Some(f) = elements(c).next() {
                        return self.function(f).map(Some);
                    }
                }
                "GCVSpline"
                | "StepFunction"
                | "Sine"
                | "PiecewiseConstantFunction"
                | "ExpressionBasedFunction"
                | "MultivariatePolynomialFunction" => {
                    return Err(self.err(c, format!("unsupported function <{}>", tag(&c))))
                }
                _ => {}
            }
        }
        Ok(None)
    }

    fn model(&mut self) -> Result<Model, OsimError> {
        let root = self.doc.root_element();
        let m = if tag(&root) == "Model" {
            root
        } else {
            child(root, "Model").ok_or_else(|| self.err(root, "no <Model> element"))?
        };
        if let Some(v) = root
            .attribute("Version")
            .and_then(|v| v.parse::<u32>().ok())
        {
            // OpenSim 4.0 changed the document's layout (joints in a JointSet, frames as
            // sockets); 3.x files (Version 30000–30516) keep each joint inside its body.
            if v < 40000 {
                return Err(self.err(root, format!("OpenSimDocument Version {v} is OpenSim 3.x's layout: only OpenSim 4.x models (Version ≥ 40000) are read; open and save it in OpenSim 4 to convert it")));
            }
        }
        let gravity = match child(m, "gravity") {
            Some(_) => self.vec3(m, "gravity")?,
            None => Vector3::new(0.0, -9.80665, 0.0),
        };

        // Bodies (0 = ground) and every PhysicalOffsetFrame, keyed by its owner.
        let mut bodies = vec![Body {
            name: "ground".into(),
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
            joint: None,
        }];
        let mut body_frames: HashMap<(String, String), Frame> = HashMap::new();
        for c in elements(m) {
            match tag(&c) {
                "Ground" => {
                    if let Some(n) = c.attribute("name") {
                        bodies[0].name = n.to_string();
                    }
                    self.wraps(c, "ground");
                    self.collect_frames(c, "ground", &mut body_frames)?;
                }
                "BodySet" => {
                    for b in self.objects(c) {
                        if tag(&b) != "Body" {
                            return Err(self.err(b, format!("unsupported body type <{}>", tag(&b))));
                        }
                        let name = self.name_of(b);
                        let mass = self.num(b, "mass")?;
                        let com = self.vec3(b, "mass_center")?;
                        let iv = self.nums(self.req(b, "inertia")?)?;
                        if iv.len() != 6 {
                            return Err(
                                self.err(b, "inertia needs 6 numbers: Ixx Iyy Izz Ixy Ixz Iyz")
                            );
                        }
                        let inertia = Matrix3::new(
                            iv[0], iv[3], iv[4], iv[3], iv[1], iv[5], iv[4], iv[5], iv[2],
                        );
                        if mass.is_nan() || mass < 0.0 {
                            return Err(self.err(b, format!("body {name}: negative mass")));
                        }
                        self.wraps(b, &name);
                        self.collect_frames(b, &name, &mut body_frames)?;
                        bodies.push(Body {
                            name,
                            mass,
                            com,
                            inertia,
                            joint: None,
                        });
                    }
                }
                _ => {}
            }
        }
        let body_idx: HashMap<String, usize> = bodies
            .iter()
            .enumerate()
            .map(|(i, b)| (b.name.clone(), i))
            .collect();

        // Joints and their coordinates.
        let mut joints = Vec::new();
        let mut coordinates: Vec<Coordinate> = Vec::new();
        let mut joint_nodes = Vec::new();
        for c in elements(m) {
            if tag(&c) == "JointSet" {
                joint_nodes.extend(self.objects(c));
            }
        }
        for jn in &joint_nodes {
            let j = self.joint(*jn, joints.len(), &mut coordinates, &body_idx, &body_frames)?;
            if bodies[j.child_body].joint.is_some() {
                return Err(self.err(
                    *jn,
                    format!(
                        "body {} is the child of two joints (closed loops are not supported)",
                        bodies[j.child_body].name
                    ),
                ));
            }
            bodies[j.child_body].joint = Some(joints.len());
            joints.push(j);
        }
        // Tree order: breadth first from ground.
        let mut tree_order = Vec::new();
        let mut frontier = vec![0usize];
        while !frontier.is_empty() {
            let mut next = Vec::new();
            for &b in &frontier {
                for (ji, j) in joints.iter().enumerate() {
                    if j.parent_body == b {
                        tree_order.push(ji);
                        next.push(j.child_body);
                    }
                }
            }
            frontier = next;
        }
        if tree_order.len() != joints.len() {
            let missing: Vec<&str> = (0..joints.len())
                .filter(|j| !tree_order.contains(j))
                .map(|j| joints[j].name.as_str())
                .collect();
            return Err(OsimError::new(
                self.file,
                None,
                format!("joints not connected to ground: {}", missing.join(", ")),
            ));
        }
        for (bi, b) in bodies.iter().enumerate().skip(1) {
            if b.joint.is_none() {
                self.warnings.push(format!(
                    "body {} has no joint: it is not part of the model's tree and is ignored",
                    b.name
                ));
            }
            let _ = bi;
        }

        let coord_idx: HashMap<String, usize> = coordinates
            .iter()
            .enumerate()
            .map(|(i, c)| (c.name.clone(), i))
            .collect();

        // Constraints: coordinate couplers are folded into the joints below; closed chains are
        // not supported.
        let mut couplers: Vec<Coupler> = Vec::new();
        for c in elements(m) {
            match tag(&c) {
                "ConstraintSet" => {
                    for o in self.objects(c) {
                        if !self.enforced(o) {
                            continue;
                        }
                        if tag(&o) != "CoordinateCouplerConstraint" {
                            return Err(self.err(o, format!("constraint <{}{}> is not supported (a closed chain changes the dynamics)", tag(&o), self.label(o))));
                        }
                        couplers.push(self.coupler(o, &coord_idx)?);
                    }
                }
                "ForceSet" | "BodySet" | "JointSet" | "Ground" | "gravity" | "credits"
                | "publications" | "length_units" | "force_units" | "MarkerSet"
                | "ContactGeometrySet" | "ControllerSet" | "ProbeSet" | "defaults"
                | "assembly_accuracy" | "ComponentSet" | "validate_model" => {}
                other => {
                    self.warnings.push(format!(
                        "{}:{}: <{other}> in <Model> is ignored",
                        self.file.display(),
                        self.line(c)
                    ));
                }
            }
        }

        // Forces.
        let mut muscles = Vec::new();
        let mut actuators = Vec::new();
        let frames_ctx = FrameCtx {
            body_idx: &body_idx,
            body_frames: &body_frames,
            joints: &joints,
            joint_frames: &HashMap::new(),
        };
        for c in elements(m) {
            if tag(&c) != "ForceSet" {
                continue;
            }
            for f in self.objects(c) {
                let kind = tag(&f);
                if self.bool_of(f, "isDisabled")?
                    || matches!(child(f, "appliesForce").map(text_of), Some("false"))
                {
                    continue;
                }
                if kind.ends_with("Muscle") || kind.ends_with("Muscle_Deprecated") {
                    muscles.push(self.muscle(f, &coord_idx, &frames_ctx, &bodies)?);
                } else if kind == "CoordinateActuator" {
                    actuators.push(self.coordinate_actuator(f, &coord_idx)?);
                } else {
                    self.warnings.push(format!(
                        "{}:{}: force <{kind}{}> is not modelled (not applied in inverse dynamics or recruitment)",
                        self.file.display(), self.line(f), self.label(f)
                    ));
                }
            }
        }
        // Markers: optional; one that cannot be placed is left out with a warning.
        let mut markers = Vec::new();
        for c in elements(m) {
            if tag(&c) != "MarkerSet" {
                continue;
            }
            for mk in self.objects(c) {
                let mname = self.name_of(mk);
                let placed = child(mk, "socket_parent_frame")
                    .ok_or_else(|| "no <socket_parent_frame>".to_string())
                    .and_then(|f| frames_ctx.resolve(text_of(f)))
                    .and_then(|(body, frame)| {
                        let loc = match child(mk, "location") {
                            Some(_) => self.vec3(mk, "location").map_err(|e| e.message)?,
                            None => Vector3::zeros(),
                        };
                        Ok((body, frame.rot * loc + frame.trans))
                    });
                match placed {
                    Ok((body, location)) => markers.push(Marker {
                        name: mname,
                        body,
                        location,
                    }),
                    Err(e) => self.warnings.push(format!(
                        "{}:{}: marker {mname} left out: {e}",
                        self.file.display(),
                        self.line(mk)
                    )),
                }
            }
        }
        let name = root
            .descendants()
            .find(|n| n.has_tag_name("Model"))
            .and_then(|n| n.attribute("name"))
            .unwrap_or("")
            .to_string();
        let mut model = Model {
            name,
            file: self.file.display().to_string(),
            gravity,
            bodies,
            joints,
            tree_order,
            coordinates,
            muscles,
            actuators,
            markers,
            warnings: std::mem::take(&mut self.warnings),
        };
        for c in &couplers {
            apply_coupler(&mut model, c)
                .map_err(|msg| OsimError::new(self.file, Some(c.line), msg))?;
        }
        for i in 0..model.muscles.len() {
            model.muscles[i].spanned = spanned_coordinates(&model, &model.muscles[i]);
        }
        Ok(model)
    }

    /// Whether a constraint is on: OpenSim 4's `isEnforced`, or 3.x's `isDisabled` negated
    /// (both absent: on).
    fn enforced(&self, o: Node) -> bool {
        let flag = |name: &str| child(o, name).map(|n| text_of(n).eq_ignore_ascii_case("true"));
        match (flag("isEnforced"), flag("isDisabled")) {
            (Some(on), _) => on,
            (None, Some(off)) => !off,
            (None, None) => true,
        }
    }

    /// A `CoordinateCouplerConstraint`: one independent coordinate, the dependent one, and the
    /// function between them.
    fn coupler(
        &self,
        o: Node<'a, 'i>,
        coord_idx: &HashMap<String, usize>,
    ) -> Result<Coupler, OsimError> {
        let label = self.label(o);
        let names: Vec<&str> = child(o, "independent_coordinate_names")
            .map(text_of)
            .unwrap_or("")
            .split_whitespace()
            .collect();
        let [independent] = names[..] else {
            return Err(self.err(
                o,
                format!(
                    "coupler{label}: {} independent coordinates; only one is supported",
                    names.len()
                ),
            ));
        };
        let dependent = child(o, "dependent_coordinate_name")
            .map(text_of)
            .unwrap_or("");
        let index = |n: &str| {
            coord_idx.get(n).copied().ok_or_else(|| {
                self.err(
                    o,
                    format!("coupler{label}: the model has no coordinate '{n}'"),
                )
            })
        };
        let func = child(o, "coupled_coordinates_function")
            .and_then(|f| elements(f).next())
            .ok_or_else(|| {
                self.err(
                    o,
                    format!("coupler{label}: no <coupled_coordinates_function>"),
                )
            })?;
        Ok(Coupler {
            dependent: index(dependent)?,
            independent: index(independent)?,
            func: self.function(func)?,
            line: self.line(o),
        })
    }

    fn wraps(&mut self, body: Node<'a, 'i>, name: &str) {
        if let Some(ws) = child(body, "WrapObjectSet") {
            for w in self.objects(ws) {
                self.warnings.push(format!(
                    "{}:{}: wrap object <{}{}> on body {name} is read but not used: muscle paths are straight lines between their points",
                    self.file.display(), self.line(w), tag(&w), self.label(w)
                ));
            }
        }
    }

    fn offset_frame(&self, f: Node<'a, 'i>) -> Result<Frame, OsimError> {
        let parent = child(f, "socket_parent")
            .map(text_of)
            .unwrap_or("")
            .to_string();
        let t = match child(f, "translation") {
            Some(_) => self.vec3(f, "translation")?,
            None => Vector3::zeros(),
        };
        let o = match child(f, "orientation") {
            Some(_) => self.vec3(f, "orientation")?,
            None => Vector3::zeros(),
        };
        Ok(Frame {
            parent,
            xform: Xform {
                rot: body_fixed_xyz(&o),
                trans: t,
            },
        })
    }

    fn collect_frames(
        &self,
        owner: Node<'a, 'i>,
        owner_name: &str,
        out: &mut HashMap<(String, String), Frame>,
    ) -> Result<(), OsimError> {
        if let Some(cs) = child(owner, "components") {
            for f in elements(cs) {
                if tag(&f) == "PhysicalOffsetFrame" {
                    out.insert(
                        (owner_name.to_string(), self.name_of(f)),
                        self.offset_frame(f)?,
                    );
                }
            }
        }
        Ok(())
    }

    #[allow(clippy::too_many_arguments)]
    fn joint(
        &mut self,
        jn: Node<'a, 'i>,
        index: usize,
        coordinates: &mut Vec<Coordinate>,
        body_idx: &HashMap<String, usize>,
        body_frames: &HashMap<(String, String), Frame>,
    ) -> Result<Joint, OsimError> {
        let kind = tag(&jn).to_string();
        let name = self.name_of(jn);
        const KNOWN: [&str; 9] = [
            "CustomJoint",
            "WeldJoint",
            "PinJoint",
            "SliderJoint",
            "UniversalJoint",
            "BallJoint",
            "GimbalJoint",
            "PlanarJoint",
            "FreeJoint",
        ];
        if !KNOWN.contains(&kind.as_str()) {
            return Err(self.err(jn, format!("unsupported joint type <{kind}> ({name})")));
        }
        let mut joint_frames: HashMap<String, Frame> = HashMap::new();
        if let Some(fs) = child(jn, "frames") {
            for f in elements(fs) {
                if tag(&f) != "PhysicalOffsetFrame" {
                    return Err(self.err(
                        f,
                        format!("unsupported frame <{}> in joint {name}", tag(&f)),
                    ));
                }
                joint_frames.insert(self.name_of(f), self.offset_frame(f)?);
            }
        }
        if self.bool_of(jn, "reverse")? {
            return Err(self.err(jn, format!("joint {name}: reverse=true is not supported")));
        }
        let ctx = FrameCtx {
            body_idx,
            body_frames,
            joints: &[],
            joint_frames: &joint_frames,
        };
        let pnode = child(jn, "socket_parent_frame").ok_or_else(|| self.err(jn, format!("joint {name} has no <socket_parent_frame> (OpenSim 3 format? save the model with OpenSim 4)")))?;
        let cnode = self.req(jn, "socket_child_frame")?;
        let (parent_body, parent_offset) = ctx
            .resolve(text_of(pnode))
            .map_err(|e| self.err(pnode, e))?;
        let (child_body, child_offset) = ctx
            .resolve(text_of(cnode))
            .map_err(|e| self.err(cnode, e))?;
        if child_body == 0 {
            return Err(self.err(cnode, format!("joint {name}: ground cannot be a child")));
        }

        // Coordinates of this joint.
        let mut local: Vec<(String, usize)> = Vec::new();
        if let Some(cs) = child(jn, "coordinates") {
            for c in elements(cs) {
                if tag(&c) != "Coordinate" {
                    return Err(
                        self.err(c, format!("unexpected <{}> in joint coordinates", tag(&c)))
                    );
                }
                let cname = self.name_of(c);
                if coordinates.iter().any(|x| x.name == cname) {
                    return Err(self.err(c, format!("duplicate coordinate name {cname}")));
                }
                let r = match child(c, "range") {
                    Some(rn) => self.nums(rn)?,
                    None => vec![f64::NEG_INFINITY, f64::INFINITY],
                };
                if r.len() != 2 {
                    return Err(self.err(c, format!("coordinate {cname}: range needs 2 numbers")));
                }
                let pf = child(c, "prescribed_function")
                    .map(|p| elements(p).next().is_some())
                    .unwrap_or(false);
                if pf && self.bool_of(c, "prescribed")? {
                    return Err(self.err(
                        c,
                        format!("coordinate {cname}: prescribed coordinates are not supported"),
                    ));
                }
                coordinates.push(Coordinate {
                    name: cname.clone(),
                    joint: index,
                    default_value: self.num_or(c, "default_value", 0.0)?,
                    range: [r[0], r[1]],
                    clamped: self.bool_of(c, "clamped")?,
                    locked: self.bool_of(c, "locked")?,
                    motion: MotionType::Rotational,
                });
                local.push((cname, coordinates.len() - 1));
            }
        }
        let coords: Vec<usize> = local.iter().map(|(_, i)| *i).collect();
        let ax = |v: [f64; 3], f: Function, c: Option<usize>| TransformAxis {
            axis: Vector3::new(v[0], v[1], v[2]),
            func: f,
            coord: c,
        };
        let lin = || Function::Linear {
            slope: 1.0,
            intercept: 0.0,
        };
        let zero = || Function::Constant(0.0);
        let need = |n: usize| -> Result<(), OsimError> {
            if coords.len() != n {
                Err(self.err(
                    jn,
                    format!(
                        "{kind} {name} needs {n} coordinates, found {}",
                        coords.len()
                    ),
                ))
            } else {
                Ok(())
            }
        };
        let (x, y, z) = ([1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]);
        let c = |i: usize| Some(coords[i]);
        let axes: Vec<TransformAxis> = match kind.as_str() {
            "CustomJoint" => self.spatial_transform(jn, &name, &local)?,
            "WeldJoint" => {
                need(0)?;
                vec![
                    ax(x, zero(), None),
                    ax(y, zero(), None),
                    ax(z, zero(), None),
                    ax(x, zero(), None),
                    ax(y, zero(), None),
                    ax(z, zero(), None),
                ]
            }
            "PinJoint" => {
                need(1)?;
                vec![
                    ax(z, lin(), c(0)),
                    ax(x, zero(), None),
                    ax(y, zero(), None),
                    ax(x, zero(), None),
                    ax(y, zero(), None),
                    ax(z, zero(), None),
                ]
            }
            "SliderJoint" => {
                need(1)?;
                vec![
                    ax(x, zero(), None),
                    ax(y, zero(), None),
                    ax(z, zero(), None),
                    ax(x, lin(), c(0)),
                    ax(y, zero(), None),
                    ax(z, zero(), None),
                ]
            }
            "UniversalJoint" => {
                need(2)?;
                vec![
                    ax(x, lin(), c(0)),
                    ax(y, lin(), c(1)),
                    ax(z, zero(), None),
                    ax(x, zero(), None),
                    ax(y, zero(), None),
                    ax(z, zero(), None),
                ]
            }
            "BallJoint" | "GimbalJoint" => {
                need(3)?;
                vec![
                    ax(x, lin(), c(0)),
                    ax(y, lin(), c(1)),
                    ax(z, lin(), c(2)),
                    ax(x, zero(), None),
                    ax(y, zero(), None),
                    ax(z, zero(), None),
                ]
            }
            "PlanarJoint" => {
                need(3)?;
                vec![
                    ax(z, lin(), c(0)),
                    ax(x, zero(), None),
                    ax(y, zero(), None),
                    ax(x, lin(), c(1)),
                    ax(y, lin(), c(2)),
                    ax(z, zero(), None),
                ]
            }
            "FreeJoint" => {
                need(6)?;
                vec![
                    ax(x, lin(), c(0)),
                    ax(y, lin(), c(1)),
                    ax(z, lin(), c(2)),
                    ax(x, lin(), c(3)),
                    ax(y, lin(), c(4)),
                    ax(z, lin(), c(5)),
                ]
            }
            other => return Err(self.err(jn, format!("unsupported joint type <{other}> ({name})"))),
        };
        // Motion type: rotational if the coordinate drives any rotation.
        for &ci in &coords {
            let rot = axes[..3]
                .iter()
                .any(|a| a.coord == Some(ci) && !a.func.is_constant());
            let tr = axes[3..]
                .iter()
                .any(|a| a.coord == Some(ci) && !a.func.is_constant());
            coordinates[ci].motion = if !rot && tr {
                MotionType::Translational
            } else {
                MotionType::Rotational
            };
        }
        Ok(Joint {
            name,
            kind,
            parent_body,
            child_body,
            parent_offset,
            child_offset,
            axes,
            coords,
        })
    }

    fn spatial_transform(
        &self,
        jn: Node<'a, 'i>,
        jname: &str,
        local: &[(String, usize)],
    ) -> Result<Vec<TransformAxis>, OsimError> {
        let st = self.req(jn, "SpatialTransform")?;
        let names = [
            "rotation1",
            "rotation2",
            "rotation3",
            "translation1",
            "translation2",
            "translation3",
        ];
        let defaults = [
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
            [1.0, 0.0, 0.0],
            [0.0, 1.0, 0.0],
            [0.0, 0.0, 1.0],
        ];
        let mut out = Vec::new();
        for (k, nm) in names.iter().enumerate() {
            let ta =
                elements(st).find(|c| tag(c) == "TransformAxis" && c.attribute("name") == Some(nm));
            let Some(ta) = ta else {
                out.push(TransformAxis {
                    axis: Vector3::from(defaults[k]),
                    func: Function::Constant(0.0),
                    coord: None,
                });
                continue;
            };
            let a = match child(ta, "axis") {
                Some(_) => self.vec3(ta, "axis")?,
                None => Vector3::from(defaults[k]),
            };
            let norm = a.norm();
            if norm.is_nan() || norm <= 1e-12 {
                return Err(self.err(ta, format!("joint {jname} {nm}: zero axis")));
            }
            let cnames: Vec<&str> = child(ta, "coordinates")
                .map(text_of)
                .unwrap_or("")
                .split_whitespace()
                .collect();
            if cnames.len() > 1 {
                return Err(self.err(ta, format!("joint {jname} {nm}: functions of more than one coordinate are not supported")));
            }
            let coord = match cnames.first() {
                None => None,
                Some(cn) => Some(
                    local.iter().find(|(n, _)| n == cn).map(|(_, i)| *i)
                        .ok_or_else(|| self.err(ta, format!("joint {jname} {nm}: coordinate {cn} is not one of this joint's coordinates")))?,
                ),
            };
            let func = match self.inner_function(ta)? {
                Some(f) => f,
                None if coord.is_none() => Function::Constant(0.0),
                None => return Err(self.err(ta, format!("joint {jname} {nm}: no function"))),
            };
            out.push(TransformAxis {
                axis: a / norm,
                func,
                coord,
            });
        }
        Ok(out)
    }

    fn coordinate_actuator(
        &self,
        f: Node<'a, 'i>,
        coord_idx: &HashMap<String, usize>,
    ) -> Result<CoordinateActuator, OsimError> {
        let name = self.name_of(f);
        let cn = child(f, "coordinate").map(text_of).unwrap_or("");
        let coord = *coord_idx.get(last_component(cn)).ok_or_else(|| {
            self.err(
                f,
                format!("CoordinateActuator {name}: unknown coordinate '{cn}'"),
            )
        })?;
        Ok(CoordinateActuator {
            name,
            coord,
            optimal_force: self.num_or(f, "optimal_force", 1.0)?,
            min_control: self.num_or(f, "min_control", f64::NEG_INFINITY)?,
            max_control: self.num_or(f, "max_control", f64::INFINITY)?,
        })
    }

    fn muscle(
        &mut self,
        f: Node<'a, 'i>,
        coord_idx: &HashMap<String, usize>,
        ctx: &FrameCtx,
        bodies: &[Body],
    ) -> Result<Muscle, OsimError> {
        let name = self.name_of(f);
        let class = tag(&f).to_string();
        let gp = match child(f, "GeometryPath") {
            Some(g) => g,
            None => {
                let other = elements(f).find(|c| tag(c).ends_with("Path")).unwrap_or(f);
                return Err(self.err(
                    other,
                    format!(
                        "muscle {name}: only GeometryPath is supported (found <{}>)",
                        tag(&other)
                    ),
                ));
            }
        };
        let pps = self.req(gp, "PathPointSet")?;
        let mut points = Vec::new();
        for p in self.objects(pps) {
            let pk = tag(&p);
            let pname = self.name_of(p);
            let fnode = child(p, "socket_parent_frame").ok_or_else(|| {
                self.err(
                    p,
                    format!("path point {pname} has no <socket_parent_frame>"),
                )
            })?;
            let (body, frame) = ctx
                .resolve(text_of(fnode))
                .map_err(|e| self.err(fnode, e))?;
            let location = match child(p, "location") {
                Some(_) => self.vec3(p, "location")?,
                None => Vector3::zeros(),
            };
            let coord = |sock: &str| -> Result<Option<usize>, OsimError> {
                match child(p, sock).map(text_of) {
                    None | Some("") => Ok(None),
                    Some(s) => coord_idx
                        .get(last_component(s))
                        .copied()
                        .map(Some)
                        .ok_or_else(|| {
                            self.err(p, format!("path point {pname}: unknown coordinate '{s}'"))
                        }),
                }
            };
            let kind = match pk {
                "PathPoint" => PointKind::Fixed,
                "ConditionalPathPoint" => {
                    let c = coord("socket_coordinate")?.ok_or_else(|| {
                        self.err(
                            p,
                            format!("conditional path point {pname} has no coordinate"),
                        )
                    })?;
                    let r = self.nums(self.req(p, "range")?)?;
                    if r.len() != 2 {
                        return Err(self.err(p, "ConditionalPathPoint range needs 2 numbers"));
                    }
                    PointKind::Conditional {
                        coord: c,
                        range: [r[0], r[1]],
                    }
                }
                "MovingPathPoint" => {
                    let mut loc: Vec<(Function, Option<usize>)> = Vec::new();
                    for (k, (ln, sn)) in [
                        ("x_location", "socket_x_coordinate"),
                        ("y_location", "socket_y_coordinate"),
                        ("z_location", "socket_z_coordinate"),
                    ]
                    .iter()
                    .enumerate()
                    {
                        let c = coord(sn)?;
                        let func = match child(p, ln) {
                            Some(l) => self.inner_function(l)?.ok_or_else(|| {
                                self.err(l, format!("{ln} of {pname} has no function"))
                            })?,
                            None => Function::Constant(location[k]),
                        };
                        if c.is_none() && !func.is_constant() {
                            return Err(self.err(p, format!("moving path point {pname}: {ln} has a function but no coordinate")));
                        }
                        loc.push((func, c));
                    }
                    let mut it = loc.into_iter();
                    let (a, b, c) = (it.next(), it.next(), it.next());
                    match (a, b, c) {
                        (Some(a), Some(b), Some(c)) => PointKind::Moving {
                            loc: Box::new([a, b, c]),
                        },
                        _ => return Err(self.err(p, "moving path point needs 3 locations")),
                    }
                }
                other => {
                    return Err(self.err(
                        p,
                        format!("muscle {name}: unsupported path point <{other}>"),
                    ))
                }
            };
            points.push(PathPoint {
                name: pname,
                body,
                frame,
                location,
                kind,
            });
        }
        if points.len() < 2 {
            return Err(self.err(
                pps,
                format!("muscle {name}: a path needs at least 2 points"),
            ));
        }
        if let Some(ws) = child(gp, "PathWrapSet") {
            for w in self.objects(ws) {
                let obj = child(w, "wrap_object").map(text_of).unwrap_or("?");
                self.warnings.push(format!(
                    "{}:{}: muscle {name} wraps over '{obj}': wrapping is not modelled, its length and moment arms are approximated by the straight-line path",
                    self.file.display(), self.line(w)
                ));
            }
        }
        let _ = bodies;
        Ok(Muscle {
            name,
            class,
            max_isometric_force: self.num(f, "max_isometric_force")?,
            optimal_fiber_length: self.num_or(f, "optimal_fiber_length", f64::NAN)?,
            tendon_slack_length: self.num_or(f, "tendon_slack_length", f64::NAN)?,
            pennation_angle_at_optimal: self.num_or(f, "pennation_angle_at_optimal", 0.0)?,
            min_control: self.num_or(f, "min_control", 0.0)?,
            max_control: self.num_or(f, "max_control", 1.0)?,
            points,
            spanned: Vec::new(),
        })
    }
}

fn last_component(path: &str) -> &str {
    path.trim().rsplit('/').next().unwrap_or("")
}

struct FrameCtx<'c> {
    body_idx: &'c HashMap<String, usize>,
    body_frames: &'c HashMap<(String, String), Frame>,
    joints: &'c [Joint],
    joint_frames: &'c HashMap<String, Frame>,
}

impl FrameCtx<'_> {
    /// Resolves a frame path to (body, pose of the frame in that body).
    fn resolve(&self, path: &str) -> Result<(usize, Xform), String> {
        self.resolve_depth(path, 0)
    }

    fn resolve_depth(&self, path: &str, depth: usize) -> Result<(usize, Xform), String> {
        if depth > 16 {
            return Err(format!("frame '{path}': frames nested too deep (a cycle?)"));
        }
        let comps: Vec<&str> = path
            .trim()
            .split('/')
            .filter(|c| !c.is_empty() && *c != ".." && *c != ".")
            .collect();
        let Some(&last) = comps.last() else {
            return Err("empty frame path".into());
        };
        let chain = |f: &Frame| -> Result<(usize, Xform), String> {
            let (b, x) = self.resolve_depth(&f.parent, depth + 1)?;
            Ok((b, x.compose(&f.xform)))
        };
        // A frame of the joint being read (a relative name).
        if comps.len() == 1 {
            if let Some(f) = self.joint_frames.get(last) {
                return chain(f);
            }
        }
        if comps.len() == 3 && comps[0] == "jointset" {
            if let Some(f) = self.joint_frames.get(last) {
                return chain(f);
            }
            return Err(format!(
                "frame '{path}': frames of other joints must be read with that joint"
            ));
        }
        if comps.len() >= 2 && comps[0] == "bodyset" && comps.len() > 2 {
            if let Some(f) = self
                .body_frames
                .get(&(comps[1].to_string(), last.to_string()))
            {
                return chain(f);
            }
        }
        if let Some(&b) = self.body_idx.get(last) {
            return Ok((b, Xform::identity()));
        }
        if last == "ground" {
            return Ok((0, Xform::identity()));
        }
        // A frame of a body referenced by its name only.
        let found: Vec<&Frame> = self
            .body_frames
            .iter()
            .filter(|((_, n), _)| n == last)
            .map(|(_, f)| f)
            .collect();
        if found.len() == 1 {
            return chain(found[0]);
        }
        let _ = self.joints;
        Err(format!("unknown frame '{path}'"))
    }
}

/// Coordinates of the joints on the tree paths between the bodies of a muscle's points.
pub fn spanned_coordinates(model: &Model, m: &Muscle) -> Vec<usize> {
    let ancestors = |mut b: usize| {
        let mut v = vec![b];
        while let Some(j) = model.bodies[b].joint {
            b = model.joints[j].parent_body;
            v.push(b);
        }
        v
    };
    let mut joints_used: Vec<usize> = Vec::new();
    let bodies: Vec<usize> = m.points.iter().map(|p| p.body).collect();
    for w in bodies.windows(2) {
        let (a, b) = (ancestors(w[0]), ancestors(w[1]));
        // Joints from each body up to (not past) the common ancestor.
        for (x, y) in [(&a, &b), (&b, &a)] {
            for &body in x.iter() {
                if y.contains(&body) {
                    break;
                }
                if let Some(j) = model.bodies[body].joint {
                    if !joints_used.contains(&j) {
                        joints_used.push(j);
                    }
                }
            }
        }
    }
    // Moving and conditional points depend on their coordinates too.
    let mut out: Vec<usize> = Vec::new();
    for &j in &model.tree_order {
        if joints_used.contains(&j) {
            out.extend(model.joints[j].coords.iter().copied());
        }
    }
    for p in &m.points {
        if let PointKind::Moving { loc } = &p.kind {
            for (_, c) in loc.iter() {
                if let Some(c) = c {
                    if !out.contains(c) {
                        out.push(*c);
                    }
                }
            }
        }
    }
    out
}

/// A coordinate coupler: `q[dependent] = func(q[independent])`.
struct Coupler {
    dependent: usize,
    independent: usize,
    func: Function,
    line: usize,
}

/// Folds a coupler into the model: every joint axis and moving path point driven by the
/// dependent coordinate is driven by the independent one through the coupling function, the
/// joints list the independent coordinate instead, and the dependent coordinate is locked (no
/// degree of freedom left to it: the coupler's reaction is what the chain rule adds to the
/// independent coordinate's generalised force, which inverse dynamics then sums over both
/// joints).
fn apply_coupler(model: &mut Model, c: &Coupler) -> Result<(), String> {
    let (d, i) = (c.dependent, c.independent);
    if d == i {
        return Err(format!(
            "coupler: coordinate {} depends on itself",
            model.coordinates[d].name
        ));
    }
    let compose = |f: &Function| Function::Composed {
        outer: Box::new(f.clone()),
        inner: Box::new(c.func.clone()),
    };
    for j in model.joints.iter_mut() {
        for ax in j.axes.iter_mut() {
            if ax.coord == Some(d) {
                ax.func = compose(&ax.func);
                ax.coord = Some(i);
            }
        }
        if let Some(k) = j.coords.iter().position(|&x| x == d) {
            if j.coords.contains(&i) {
                j.coords.remove(k);
            } else {
                j.coords[k] = i;
            }
        }
    }
    let identity =
        matches!(c.func, Function::Linear { slope, intercept } if slope == 1.0 && intercept == 0.0);
    for m in model.muscles.iter_mut() {
        for p in m.points.iter_mut() {
            match &mut p.kind {
                PointKind::Conditional { coord, .. } if *coord == d => {
                    if !identity {
                        return Err(format!(
                            "muscle {}: path point {} is conditional on {}, which a coupler makes a non-identity function of {}: not supported",
                            m.name, p.name, model.coordinates[d].name, model.coordinates[i].name
                        ));
                    }
                    *coord = i;
                }
                PointKind::Moving { loc } => {
                    for (f, coord) in loc.iter_mut() {
                        if *coord == Some(d) {
                            *f = compose(f);
                            *coord = Some(i);
                        }
                    }
                }
                _ => {}
            }
        }
    }
    if let Some(a) = model.actuators.iter().find(|a| a.coord == d) {
        return Err(format!(
            "actuator {} acts on {}, which a coupler makes a function of {}: not supported",
            a.name, model.coordinates[d].name, model.coordinates[i].name
        ));
    }
    model.coordinates[d].locked = true;
    Ok(())
}


/// The root joint's translation coordinates along ground's X, Y, Z (gait2392's `pelvis_tx`,
/// `_ty`, `_tz`), or None if the root does not translate along all three of ground's axes.
pub fn root_translation_coords(model: &Model) -> Option<[usize; 3]> {
    let [x, y, z] = root_translation_axes(model)?;
    Some([x?, y?, z?])
}

/// The root joint's translation coordinate along each of ground's X, Y, Z, None along an axis
/// it does not translate on (a planar model such as OpenSim's gait10dof18musc has `pelvis_tx`
/// and `_ty` only); None if it has no translation coordinate or one not along ground's axes.
pub fn root_translation_axes(model: &Model) -> Option<[Option<usize>; 3]> {
    let root = model.joints.iter().find(|j| j.parent_body == 0)?;
    let mut out = [None; 3];
    for a in &root.axes[3..] {
        let Some(c) = a.coord else { continue };
        let k = (0..3).find(|&k| (a.axis[k].abs() - 1.0).abs() < 1e-9)?;
        if root.parent_offset.rot != Matrix3::identity() {
            return None;
        }
        out[k] = Some(c);
    }
    out.iter().any(Option::is_some).then_some(out)
}
