//! `<Ground>` and the `<BodySet>`: each body's mass, mass centre and inertia, with the offset
//! frames and wrap objects it carries.

use super::frames::BodyFrames;
use super::xml::{elements, tag, Parser};
use crate::error::OsimError;
use crate::model::Body;
use nalgebra::{Matrix3, Vector3};
use roxmltree::Node;

impl<'a, 'i> Parser<'a, 'i> {
    /// The bodies (index 0 is ground) and every body's PhysicalOffsetFrames, keyed by owner.
    pub fn bodies(&mut self, m: Node<'a, 'i>) -> Result<(Vec<Body>, BodyFrames), OsimError> {
        let mut bodies = vec![Body {
            name: "ground".into(),
            mass: 0.0,
            com: Vector3::zeros(),
            inertia: Matrix3::zeros(),
            joint: None,
        }];
        let mut body_frames = BodyFrames::new();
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
                        let body = self.body(b)?;
                        self.wraps(b, &body.name);
                        self.collect_frames(b, &body.name, &mut body_frames)?;
                        bodies.push(body);
                    }
                }
                _ => {}
            }
        }
        Ok((bodies, body_frames))
    }

    /// One `<Body>` of the BodySet (its inertia `[Ixx Iyy Izz Ixy Ixz Iyz]`).
    fn body(&self, b: Node<'a, 'i>) -> Result<Body, OsimError> {
        if tag(&b) != "Body" {
            return Err(self.err(b, format!("unsupported body type <{}>", tag(&b))));
        }
        let name = self.name_of(b);
        let mass = self.num(b, "mass")?;
        let com = self.vec3(b, "mass_center")?;
        let iv = self.nums(self.req(b, "inertia")?)?;
        if iv.len() != 6 {
            return Err(self.err(b, "inertia needs 6 numbers: Ixx Iyy Izz Ixy Ixz Iyz"));
        }
        let inertia = Matrix3::new(
            iv[0], iv[3], iv[4], iv[3], iv[1], iv[5], iv[4], iv[5], iv[2],
        );
        if mass.is_nan() || mass < 0.0 {
            return Err(self.err(b, format!("body {name}: negative mass")));
        }
        Ok(Body {
            name,
            mass,
            com,
            inertia,
            joint: None,
        })
    }

    /// Warns of the bodies no joint carries: they are not part of the model's tree.
    pub fn warn_detached_bodies(&mut self, bodies: &[Body]) {
        for b in bodies.iter().skip(1) {
            if b.joint.is_none() {
                self.warnings.push(format!(
                    "body {} has no joint: it is not part of the model's tree and is ignored",
                    b.name
                ));
            }
        }
    }
}
