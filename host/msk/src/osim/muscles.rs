//! A muscle of the ForceSet: its properties and its `<GeometryPath>`'s points (`PathPoint`,
//! `ConditionalPathPoint`, `MovingPathPoint`); the path's wraps are warned of
//! ([`super::wrapping`]).

use super::frames::FrameCtx;
use super::xml::{child, elements, last_component, tag, text_of, Parser};
use crate::error::OsimError;
use crate::function::Function;
use crate::model::{Muscle, PathPoint, PointKind};
use roxmltree::Node;
use std::collections::HashMap;

impl<'a, 'i> Parser<'a, 'i> {
    /// A `*Muscle` element (its spanned coordinates are filled in once the model is whole).
    pub fn muscle(
        &mut self,
        f: Node<'a, 'i>,
        coord_idx: &HashMap<String, usize>,
        frames: &FrameCtx,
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
            points.push(self.path_point(p, &name, coord_idx, frames)?);
        }
        if points.len() < 2 {
            return Err(self.err(
                pps,
                format!("muscle {name}: a path needs at least 2 points"),
            ));
        }
        self.path_wraps(gp, &name);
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

    /// One point of muscle `muscle`'s path.
    fn path_point(
        &self,
        p: Node<'a, 'i>,
        muscle: &str,
        coord_idx: &HashMap<String, usize>,
        frames: &FrameCtx,
    ) -> Result<PathPoint, OsimError> {
        let pname = self.name_of(p);
        let fnode = child(p, "socket_parent_frame").ok_or_else(|| {
            self.err(
                p,
                format!("path point {pname} has no <socket_parent_frame>"),
            )
        })?;
        let (body, frame) = self.resolve_socket(frames, fnode)?;
        let location = self.vec3_or_zero(p, "location")?;
        // The coordinate a socket of the point names (None: no socket, or an empty one).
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
        let kind = match tag(&p) {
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
                        return Err(self.err(
                            p,
                            format!(
                                "moving path point {pname}: {ln} has a function but no coordinate"
                            ),
                        ));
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
                    format!("muscle {muscle}: unsupported path point <{other}>"),
                ))
            }
        };
        Ok(PathPoint {
            name: pname,
            body,
            frame,
            location,
            kind,
        })
    }
}
