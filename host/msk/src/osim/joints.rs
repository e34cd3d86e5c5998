//! The `<JointSet>`: each joint's parent and child frames, its coordinates and its spatial
//! transform (a `CustomJoint`'s `<SpatialTransform>`, or the fixed-axis joint types written as
//! the equivalent transform, one table row each: [`FIXED_AXES`]); the tree order of the joints
//! from ground.

use super::coordinates::set_motion_types;
use super::frames::{BodyFrames, FrameCtx};
use super::xml::{child, child_text, elements, tag, Parser};
use crate::error::OsimError;
use crate::function::Function;
use crate::model::{
    Body, Coordinate, Joint, TransformAxis, DEFAULT_TRANSFORM_AXES, TRANSFORM_AXIS_NAMES,
};
use nalgebra::Vector3;
use roxmltree::Node;
use std::collections::HashMap;

const X: [f64; 3] = [1.0, 0.0, 0.0];
const Y: [f64; 3] = [0.0, 1.0, 0.0];
const Z: [f64; 3] = [0.0, 0.0, 1.0];

/// A transform axis of a fixed-axis joint type: its direction and the index, among the joint's
/// coordinates, of the one driving it.
type FixedAxis = ([f64; 3], Option<usize>);

/// An axis driven by the joint's `k`-th coordinate (as the coordinate itself).
const fn q(axis: [f64; 3], k: usize) -> FixedAxis {
    (axis, Some(k))
}

/// An axis no coordinate drives: zero.
const fn f(axis: [f64; 3]) -> FixedAxis {
    (axis, None)
}

/// The fixed-axis joint types as spatial transforms: per type, its axes in order (rotation1..3,
/// then translation1..3), each a direction in the joint frame. A new joint type of this kind is
/// a row here; any other is written as a `CustomJoint`.
const FIXED_AXES: [(&str, [FixedAxis; 6]); 8] = [
    ("WeldJoint", [f(X), f(Y), f(Z), f(X), f(Y), f(Z)]),
    ("PinJoint", [q(Z, 0), f(X), f(Y), f(X), f(Y), f(Z)]),
    ("SliderJoint", [f(X), f(Y), f(Z), q(X, 0), f(Y), f(Z)]),
    ("UniversalJoint", [q(X, 0), q(Y, 1), f(Z), f(X), f(Y), f(Z)]),
    ("BallJoint", [q(X, 0), q(Y, 1), q(Z, 2), f(X), f(Y), f(Z)]),
    ("GimbalJoint", [q(X, 0), q(Y, 1), q(Z, 2), f(X), f(Y), f(Z)]),
    ("PlanarJoint", [q(Z, 0), f(X), f(Y), q(X, 1), q(Y, 2), f(Z)]),
    (
        "FreeJoint",
        [q(X, 0), q(Y, 1), q(Z, 2), q(X, 3), q(Y, 4), q(Z, 5)],
    ),
];

impl<'a, 'i> Parser<'a, 'i> {
    /// Every joint of the JointSet and their coordinates; marks each child body with its joint.
    pub fn joints(
        &mut self,
        m: Node<'a, 'i>,
        bodies: &mut [Body],
        body_idx: &HashMap<String, usize>,
        body_frames: &BodyFrames,
    ) -> Result<(Vec<Joint>, Vec<Coordinate>), OsimError> {
        let mut joints = Vec::new();
        let mut coordinates: Vec<Coordinate> = Vec::new();
        let mut joint_nodes = Vec::new();
        for c in elements(m) {
            if tag(&c) == "JointSet" {
                joint_nodes.extend(self.objects(c));
            }
        }
        for jn in &joint_nodes {
            let j = self.joint(*jn, joints.len(), &mut coordinates, body_idx, body_frames)?;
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
        Ok((joints, coordinates))
    }

    /// Joint indices breadth first from ground (file order among siblings); an error naming the
    /// joints not connected to ground.
    pub fn tree_order(&self, joints: &[Joint]) -> Result<Vec<usize>, OsimError> {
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
        Ok(tree_order)
    }

    fn joint(
        &mut self,
        jn: Node<'a, 'i>,
        index: usize,
        coordinates: &mut Vec<Coordinate>,
        body_idx: &HashMap<String, usize>,
        body_frames: &BodyFrames,
    ) -> Result<Joint, OsimError> {
        let kind = tag(&jn).to_string();
        let name = self.name_of(jn);
        if kind != "CustomJoint" && !FIXED_AXES.iter().any(|(k, _)| *k == kind) {
            return Err(self.err(jn, format!("unsupported joint type <{kind}> ({name})")));
        }
        let joint_frames = self.joint_frames(jn, &name)?;
        if self.bool_of(jn, "reverse")? {
            return Err(self.err(jn, format!("joint {name}: reverse=true is not supported")));
        }
        let ctx = FrameCtx {
            body_idx,
            body_frames,
            joint_frames: &joint_frames,
        };
        let pnode = child(jn, "socket_parent_frame").ok_or_else(|| self.err(jn, format!("joint {name} has no <socket_parent_frame> (OpenSim 3 format? save the model with OpenSim 4)")))?;
        let cnode = self.req(jn, "socket_child_frame")?;
        let (parent_body, parent_offset) = self.resolve_socket(&ctx, pnode)?;
        let (child_body, child_offset) = self.resolve_socket(&ctx, cnode)?;
        if child_body == 0 {
            return Err(self.err(cnode, format!("joint {name}: ground cannot be a child")));
        }
        let local = self.joint_coordinates(jn, index, coordinates)?;
        let coords: Vec<usize> = local.iter().map(|(_, i)| *i).collect();
        let axes = match kind.as_str() {
            "CustomJoint" => self.spatial_transform(jn, &name, &local)?,
            _ => self.fixed_axes(jn, &kind, &name, &coords)?,
        };
        set_motion_types(coordinates, &coords, &axes);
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

    /// The spatial transform of a fixed-axis joint type ([`FIXED_AXES`]): its coordinates drive
    /// rotations about and translations along the joint frame's axes, the other axes are zero.
    fn fixed_axes(
        &self,
        jn: Node<'a, 'i>,
        kind: &str,
        name: &str,
        coords: &[usize],
    ) -> Result<Vec<TransformAxis>, OsimError> {
        let Some((_, axes)) = FIXED_AXES.iter().find(|(k, _)| *k == kind) else {
            return Err(self.err(jn, format!("unsupported joint type <{kind}> ({name})")));
        };
        let n = axes.iter().filter(|(_, c)| c.is_some()).count();
        if coords.len() != n {
            return Err(self.err(
                jn,
                format!(
                    "{kind} {name} needs {n} coordinates, found {}",
                    coords.len()
                ),
            ));
        }
        Ok(axes
            .iter()
            .map(|&(v, c)| TransformAxis {
                axis: Vector3::new(v[0], v[1], v[2]),
                func: match c {
                    Some(_) => Function::Linear {
                        slope: 1.0,
                        intercept: 0.0,
                    },
                    None => Function::Constant(0.0),
                },
                coord: c.map(|k| coords[k]),
            })
            .collect())
    }

    /// A CustomJoint's `<SpatialTransform>`: per axis, its direction, the coordinate (of this
    /// joint) it follows and the function of it; an axis not written is zero.
    fn spatial_transform(
        &self,
        jn: Node<'a, 'i>,
        jname: &str,
        local: &[(String, usize)],
    ) -> Result<Vec<TransformAxis>, OsimError> {
        let st = self.req(jn, "SpatialTransform")?;
        let mut out = Vec::new();
        for (k, nm) in TRANSFORM_AXIS_NAMES.iter().enumerate() {
            let ta =
                elements(st).find(|c| tag(c) == "TransformAxis" && c.attribute("name") == Some(nm));
            let Some(ta) = ta else {
                out.push(TransformAxis {
                    axis: Vector3::from(DEFAULT_TRANSFORM_AXES[k]),
                    func: Function::Constant(0.0),
                    coord: None,
                });
                continue;
            };
            let a = match child(ta, "axis") {
                Some(_) => self.vec3(ta, "axis")?,
                None => Vector3::from(DEFAULT_TRANSFORM_AXES[k]),
            };
            let norm = a.norm();
            if norm.is_nan() || norm <= 1e-12 {
                return Err(self.err(ta, format!("joint {jname} {nm}: zero axis")));
            }
            let cnames: Vec<&str> = child_text(ta, "coordinates").split_whitespace().collect();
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
}
