//! Writes a [`Model`] as an OpenSim 4.0 `.osim` document (`OpenSimDocument Version="40000"`):
//! bodies, CustomJoints with PhysicalOffsetFrames and SpatialTransforms, coordinates, muscles
//! (their class as read, with a GeometryPath of PathPoint / ConditionalPathPoint /
//! MovingPathPoint) and CoordinateActuators. Numbers are written with Rust's shortest
//! round-trip formatting, so reading the file back gives the same model bit for bit.

use crate::function::Function;
use crate::model::{Model, PointKind, Xform, TRANSFORM_AXIS_NAMES};
use nalgebra::{Matrix3, Vector3};
use std::fmt::Write;

/// Why a model cannot be written.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum WriteError {
    #[error("joint {joint}: {what} is a spline, which this writer does not store (its knots are not kept by the model)")]
    Spline { joint: String, what: String },
    #[error(
        "joint {joint}: {what} follows a coupler constraint, which this writer does not store"
    )]
    Coupled { joint: String, what: String },
}

fn num(x: f64) -> String {
    if x == f64::INFINITY {
        "Inf".into()
    } else if x == f64::NEG_INFINITY {
        "-Inf".into()
    } else if x.is_nan() {
        "NaN".into()
    } else {
        format!("{x}")
    }
}

fn vec3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", num(v.x), num(v.y), num(v.z))
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Writes `<tag>value</tag>` on a line of its own after `indent`.
fn element(out: &mut String, indent: &str, tag: &str, value: impl std::fmt::Display) {
    let _ = writeln!(out, "{indent}<{tag}>{value}</{tag}>");
}

/// Body-fixed X-Y-Z angles of a rotation (inverse of `body_fixed_xyz`).
fn xyz_angles(r: &Matrix3<f64>) -> Vector3<f64> {
    // R = Rx(a) Ry(b) Rz(c): R[0,2] = sin b, R[0,0] = cos b cos c, R[0,1] = −cos b sin c,
    // R[1,2] = −sin a cos b, R[2,2] = cos a cos b.
    let b = r[(0, 2)].clamp(-1.0, 1.0).asin();
    if r[(0, 2)].abs() < 1.0 - 1e-12 {
        let a = (-r[(1, 2)]).atan2(r[(2, 2)]);
        let c = (-r[(0, 1)]).atan2(r[(0, 0)]);
        Vector3::new(a, b, c)
    } else {
        // Gimbal lock: put the whole remaining rotation on a.
        let a = r[(2, 1)].atan2(r[(1, 1)]);
        Vector3::new(a, b, 0.0)
    }
}

fn function(
    out: &mut String,
    f: &Function,
    indent: &str,
    named: bool,
    ctx: &str,
) -> Result<(), WriteError> {
    let name = if named { " name=\"function\"" } else { "" };
    match f {
        Function::Constant(c) => {
            let _ = writeln!(
                out,
                "{indent}<Constant{name}><value>{}</value></Constant>",
                num(*c)
            );
        }
        Function::Linear { slope, intercept } => {
            let _ = writeln!(
                out,
                "{indent}<LinearFunction{name}><coefficients>{} {}</coefficients></LinearFunction>",
                num(*slope),
                num(*intercept)
            );
        }
        Function::Polynomial(c) => {
            let cs: Vec<String> = c.iter().map(|&v| num(v)).collect();
            let _ = writeln!(
                out,
                "{indent}<PolynomialFunction{name}><coefficients>{}</coefficients></PolynomialFunction>",
                cs.join(" ")
            );
        }
        Function::PiecewiseLinear { x, y } => {
            let xs: Vec<String> = x.iter().map(|&v| num(v)).collect();
            let ys: Vec<String> = y.iter().map(|&v| num(v)).collect();
            let _ = writeln!(
                out,
                "{indent}<PiecewiseLinearFunction{name}><x>{}</x><y>{}</y></PiecewiseLinearFunction>",
                xs.join(" "),
                ys.join(" ")
            );
        }
        Function::Multiplier { scale, inner } => {
            let _ = writeln!(out, "{indent}<MultiplierFunction{name}>");
            let _ = writeln!(out, "{indent}  <function>");
            function(out, inner, &format!("{indent}    "), false, ctx)?;
            let _ = writeln!(out, "{indent}  </function>");
            element(out, &format!("{indent}  "), "scale", num(*scale));
            let _ = writeln!(out, "{indent}</MultiplierFunction>");
        }
        Function::Composed { .. } => {
            let (joint, what) = ctx.split_once('|').unwrap_or((ctx, "function"));
            return Err(WriteError::Coupled {
                joint: joint.into(),
                what: what.into(),
            });
        }
        Function::Spline(_) => {
            let (joint, what) = ctx.split_once('|').unwrap_or((ctx, "function"));
            return Err(WriteError::Spline {
                joint: joint.into(),
                what: what.into(),
            });
        }
    }
    Ok(())
}

fn frame_path(model: &Model, body: usize) -> String {
    if body == 0 {
        "/ground".into()
    } else {
        format!("/bodyset/{}", model.bodies[body].name)
    }
}

fn offset_frame(out: &mut String, name: &str, parent: &str, x: &Xform, indent: &str) {
    let _ = writeln!(out, "{indent}<PhysicalOffsetFrame name=\"{}\">", esc(name));
    element(out, &format!("{indent}  "), "socket_parent", esc(parent));
    element(out, &format!("{indent}  "), "translation", vec3(&x.trans));
    element(
        out,
        &format!("{indent}  "),
        "orientation",
        vec3(&xyz_angles(&x.rot)),
    );
    let _ = writeln!(out, "{indent}</PhysicalOffsetFrame>");
}

/// The model as an OpenSim 4.0 document.
pub fn to_osim(model: &Model, credits: &str) -> Result<String, WriteError> {
    let mut o = String::new();
    let _ = writeln!(o, "<?xml version=\"1.0\" encoding=\"UTF-8\" ?>");
    let _ = writeln!(o, "<OpenSimDocument Version=\"40000\">");
    let _ = writeln!(o, "  <Model name=\"{}\">", esc(&model.name));
    element(&mut o, "    ", "credits", esc(credits));
    let _ = writeln!(o, "    <length_units>meters</length_units>");
    let _ = writeln!(o, "    <force_units>N</force_units>");
    element(&mut o, "    ", "gravity", vec3(&model.gravity));
    let _ = writeln!(o, "    <Ground name=\"{}\" />", esc(&model.bodies[0].name));
    let _ = writeln!(o, "    <BodySet name=\"bodyset\">\n      <objects>");
    for b in model.bodies.iter().skip(1) {
        let i = &b.inertia;
        let _ = writeln!(o, "        <Body name=\"{}\">", esc(&b.name));
        element(&mut o, "          ", "mass", num(b.mass));
        element(&mut o, "          ", "mass_center", vec3(&b.com));
        let _ = writeln!(
            o,
            "          <inertia>{} {} {} {} {} {}</inertia>",
            num(i[(0, 0)]),
            num(i[(1, 1)]),
            num(i[(2, 2)]),
            num(i[(0, 1)]),
            num(i[(0, 2)]),
            num(i[(1, 2)])
        );
        let _ = writeln!(o, "        </Body>");
    }
    let _ = writeln!(o, "      </objects>\n      <groups />\n    </BodySet>");
    let _ = writeln!(o, "    <JointSet name=\"jointset\">\n      <objects>");
    for j in &model.joints {
        let pname = format!("{}_offset", model.bodies[j.parent_body].name);
        let cname = format!("{}_offset", model.bodies[j.child_body].name);
        let _ = writeln!(o, "        <CustomJoint name=\"{}\">", esc(&j.name));
        element(&mut o, "          ", "socket_parent_frame", esc(&pname));
        element(&mut o, "          ", "socket_child_frame", esc(&cname));
        let _ = writeln!(o, "          <coordinates>");
        for &c in &j.coords {
            let c = &model.coordinates[c];
            let _ = writeln!(o, "            <Coordinate name=\"{}\">", esc(&c.name));
            element(
                &mut o,
                "              ",
                "default_value",
                num(c.default_value),
            );
            let _ = writeln!(
                o,
                "              <default_speed_value>0</default_speed_value>"
            );
            let _ = writeln!(
                o,
                "              <range>{} {}</range>",
                num(c.range[0]),
                num(c.range[1])
            );
            element(&mut o, "              ", "clamped", c.clamped);
            element(&mut o, "              ", "locked", c.locked);
            let _ = writeln!(o, "            </Coordinate>");
        }
        let _ = writeln!(o, "          </coordinates>");
        let _ = writeln!(o, "          <frames>");
        offset_frame(
            &mut o,
            &pname,
            &frame_path(model, j.parent_body),
            &j.parent_offset,
            "            ",
        );
        offset_frame(
            &mut o,
            &cname,
            &frame_path(model, j.child_body),
            &j.child_offset,
            "            ",
        );
        let _ = writeln!(o, "          </frames>");
        let _ = writeln!(o, "          <SpatialTransform>");
        let names = TRANSFORM_AXIS_NAMES;
        for (k, a) in j.axes.iter().enumerate() {
            let coord = a
                .coord
                .map(|c| model.coordinates[c].name.clone())
                .unwrap_or_default();
            let _ = writeln!(o, "            <TransformAxis name=\"{}\">", names[k]);
            element(&mut o, "              ", "coordinates", esc(&coord));
            element(&mut o, "              ", "axis", vec3(&a.axis));
            function(
                &mut o,
                &a.func,
                "              ",
                true,
                &format!("{}|{}", j.name, names[k]),
            )?;
            let _ = writeln!(o, "            </TransformAxis>");
        }
        let _ = writeln!(o, "          </SpatialTransform>");
        let _ = writeln!(o, "        </CustomJoint>");
    }
    let _ = writeln!(o, "      </objects>\n      <groups />\n    </JointSet>");
    let _ = writeln!(o, "    <ForceSet name=\"forceset\">\n      <objects>");
    let coord_path = |c: usize| {
        let co = &model.coordinates[c];
        format!("/jointset/{}/{}", model.joints[co.joint].name, co.name)
    };
    for m in &model.muscles {
        let _ = writeln!(o, "        <{} name=\"{}\">", m.class, esc(&m.name));
        element(&mut o, "          ", "min_control", num(m.min_control));
        element(&mut o, "          ", "max_control", num(m.max_control));
        let _ = writeln!(o, "          <GeometryPath name=\"geometrypath\">");
        let _ = writeln!(o, "            <PathPointSet>\n              <objects>");
        for p in &m.points {
            let parent = frame_path(model, p.body);
            let ind = "                ";
            // Points are written in their body's frame (a non-identity point frame is folded in).
            let loc = p.frame.apply(&p.location);
            match &p.kind {
                PointKind::Fixed => {
                    let _ = writeln!(o, "{ind}<PathPoint name=\"{}\">", esc(&p.name));
                    let _ = writeln!(
                        o,
                        "{ind}  <socket_parent_frame>{parent}</socket_parent_frame>"
                    );
                    element(&mut o, &format!("{ind}  "), "location", vec3(&loc));
                    let _ = writeln!(o, "{ind}</PathPoint>");
                }
                PointKind::Conditional { coord, range } => {
                    let _ = writeln!(o, "{ind}<ConditionalPathPoint name=\"{}\">", esc(&p.name));
                    let _ = writeln!(
                        o,
                        "{ind}  <socket_parent_frame>{parent}</socket_parent_frame>"
                    );
                    element(&mut o, &format!("{ind}  "), "location", vec3(&loc));
                    element(
                        &mut o,
                        &format!("{ind}  "),
                        "socket_coordinate",
                        coord_path(*coord),
                    );
                    let _ = writeln!(
                        o,
                        "{ind}  <range>{} {}</range>",
                        num(range[0]),
                        num(range[1])
                    );
                    let _ = writeln!(o, "{ind}</ConditionalPathPoint>");
                }
                PointKind::Moving { loc: l } => {
                    let _ = writeln!(o, "{ind}<MovingPathPoint name=\"{}\">", esc(&p.name));
                    let _ = writeln!(
                        o,
                        "{ind}  <socket_parent_frame>{parent}</socket_parent_frame>"
                    );
                    // OpenSim needs every socket connected; a constant component names the
                    // first coordinate the point uses.
                    let any = l.iter().find_map(|(_, c)| *c);
                    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                        if let Some(c) = l[k].1.or(any) {
                            let _ = writeln!(
                                o,
                                "{ind}  <socket_{axis}_coordinate>{}</socket_{axis}_coordinate>",
                                coord_path(c)
                            );
                        }
                    }
                    for (k, axis) in ["x", "y", "z"].iter().enumerate() {
                        let _ = writeln!(o, "{ind}  <{axis}_location>");
                        function(
                            &mut o,
                            &l[k].0,
                            &format!("{ind}    "),
                            false,
                            &format!("muscle {}|{axis}_location of {}", m.name, p.name),
                        )?;
                        let _ = writeln!(o, "{ind}  </{axis}_location>");
                    }
                    let _ = writeln!(o, "{ind}</MovingPathPoint>");
                }
            }
        }
        let _ = writeln!(
            o,
            "              </objects>\n              <groups />\n            </PathPointSet>"
        );
        let _ = writeln!(o, "          </GeometryPath>");
        element(
            &mut o,
            "          ",
            "max_isometric_force",
            num(m.max_isometric_force),
        );
        element(
            &mut o,
            "          ",
            "optimal_fiber_length",
            num(m.optimal_fiber_length),
        );
        element(
            &mut o,
            "          ",
            "tendon_slack_length",
            num(m.tendon_slack_length),
        );
        element(
            &mut o,
            "          ",
            "pennation_angle_at_optimal",
            num(m.pennation_angle_at_optimal),
        );
        let _ = writeln!(o, "        </{}>", m.class);
    }
    for a in &model.actuators {
        let _ = writeln!(o, "        <CoordinateActuator name=\"{}\">", esc(&a.name));
        element(&mut o, "          ", "min_control", num(a.min_control));
        element(&mut o, "          ", "max_control", num(a.max_control));
        element(
            &mut o,
            "          ",
            "coordinate",
            esc(&model.coordinates[a.coord].name),
        );
        element(&mut o, "          ", "optimal_force", num(a.optimal_force));
        let _ = writeln!(o, "        </CoordinateActuator>");
    }
    let _ = writeln!(o, "      </objects>\n      <groups />\n    </ForceSet>");
    let _ = writeln!(o, "  </Model>\n</OpenSimDocument>");
    Ok(o)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builtin::{lower_limb, Subject};
    use nalgebra::Rotation3;

    #[test]
    fn conditional_points_rotated_frames_and_infinite_bounds_survive_a_round_trip() {
        let mut m = lower_limb(&Subject::new(1.7, 70.0));
        let knee = m.coordinate_index("knee_angle_r").unwrap();
        m.muscles[0].points[0].kind = PointKind::Conditional {
            coord: knee,
            range: [-1.5, 0.1],
        };
        let rot = *Rotation3::from_euler_angles(0.3, -0.2, 0.7).matrix();
        m.joints[1].parent_offset.rot = rot;
        m.actuators[0].min_control = f64::NEG_INFINITY;
        let text = to_osim(&m, "test").unwrap();
        let r = Model::parse(&text, "t.osim").unwrap();
        match &r.muscles[0].points[0].kind {
            PointKind::Conditional { coord, range } => {
                assert_eq!((*coord, *range), (knee, [-1.5, 0.1]));
            }
            k => panic!("read back as {k:?}"),
        }
        assert!((r.joints[1].parent_offset.rot - rot).norm() < 1e-12);
        assert_eq!(r.actuators[0].min_control, f64::NEG_INFINITY);
        // A spline cannot be written: a clear error naming the joint.
        let s = crate::function::CubicSpline::fmm(vec![0.0, 1.0, 2.0], vec![0.0, 1.0, 0.0]);
        m.joints[2].axes[3].func = Function::Spline(s.unwrap());
        let e = to_osim(&m, "test").unwrap_err().to_string();
        assert!(
            e.contains(&m.joints[2].name) && e.contains("translation1"),
            "{e}"
        );
    }
}
