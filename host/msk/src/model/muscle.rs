//! Muscles and their paths: the path points (fixed, conditional on a coordinate's range, or
//! moving with coordinates) and the coordinates a path spans.

use super::tree::Model;
use super::xform::Xform;
use crate::function::Function;
use nalgebra::Vector3;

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

/// A muscle with a straight-line path between its points.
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
