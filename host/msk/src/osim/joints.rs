//! The `<JointSet>`: each joint's parent and child frames, its coordinates and its spatial
//! transform (a `CustomJoint`'s `<SpatialTransform>`, or the fixed-axis joint types written as
//! the equivalent transform); the tree order of the joints from ground.

use super::coordinates::set_motion_types;
use super::frames::{BodyFrames, FrameCtx};
use super::xml::{child, elements, tag, text_of, Parser};
use crate::error::OsimError;
use crate::function::Function;
use crate::model::{
    Body, Coordinate, Joint, TransformAxis, DEFAULT_TRANSFORM_AXES, TRANSFORM_AXIS_NAMES,
};
use nalgebra::Vector3;
use roxmltree::Node;
use std::collections::HashMap;

/// The joint types read.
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
        if !KNOWN.contains(&kind.as_str()) {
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

    /// The spatial transform of a fixed-axis joint type: its coordinates drive rotations about
    /// and translations along the joint frame's axes (a PinJoint's about Z, a SliderJoint's
    /// along X, …), the other axes are zero.
    fn fixed_axes(
        &self,
        jn: Node<'a, 'i>,
        kind: &str,
        name: &str,
        coords: &[usize],
    ) -> Result<Vec<TransformAxis>, OsimError> {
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
        Ok(match kind {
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
        })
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
}
