//! The OpenSim engine on small synthetic models with known answers.

use nalgebra::Vector3;
use stride_msk::dynamics::{inverse_dynamics, BodyLoad, IdWork};
use stride_msk::kinematics::{geometry, Geometry, GeometryWork};
use stride_msk::{Model, OsimError};

fn model(joint: &str, extra_forces: &str) -> String {
    format!(
        r#"<?xml version="1.0" encoding="UTF-8" ?>
<OpenSimDocument Version="40000">
  <Model name="test">
    <gravity>0 -9.81 0</gravity>
    <BodySet name="bodyset"><objects>
      <Body name="rod">
        <mass>2</mass>
        <mass_center>0 -0.5 0</mass_center>
        <inertia>0.01 0.02 0.03 0 0 0</inertia>
      </Body>
    </objects></BodySet>
    <JointSet name="jointset"><objects>
{joint}
    </objects></JointSet>
    <ForceSet name="forceset"><objects>
{extra_forces}
    </objects></ForceSet>
  </Model>
</OpenSimDocument>
"#
    )
}

const PIN: &str = r#"
      <PinJoint name="pin">
        <socket_parent_frame>ground_offset</socket_parent_frame>
        <socket_child_frame>rod_offset</socket_child_frame>
        <coordinates><Coordinate name="q"><default_value>0</default_value><range>-3 3</range></Coordinate></coordinates>
        <frames>
          <PhysicalOffsetFrame name="ground_offset"><socket_parent>/ground</socket_parent><translation>0 1 0</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame>
          <PhysicalOffsetFrame name="rod_offset"><socket_parent>/bodyset/rod</socket_parent><translation>0 0 0</translation><orientation>0 0 0</orientation></PhysicalOffsetFrame>
        </frames>
      </PinJoint>"#;

const MUSCLE: &str = r#"
      <Thelen2003Muscle name="m">
        <GeometryPath name="geometrypath"><PathPointSet><objects>
          <PathPoint name="o"><socket_parent_frame>/ground</socket_parent_frame><location>0.2 1 0</location></PathPoint>
          <PathPoint name="i"><socket_parent_frame>/bodyset/rod</socket_parent_frame><location>0 -0.3 0</location></PathPoint>
        </objects></PathPointSet></GeometryPath>
        <max_isometric_force>1000</max_isometric_force>
        <optimal_fiber_length>0.1</optimal_fiber_length>
        <tendon_slack_length>0.2</tendon_slack_length>
        <pennation_angle_at_optimal>0</pennation_angle_at_optimal>
      </Thelen2003Muscle>"#;

fn id(m: &Model, q: f64, u: f64, a: f64, loads: &[BodyLoad]) -> f64 {
    let mut tau = Vec::new();
    inverse_dynamics(m, &[q], &[u], &[a], loads, &mut IdWork::default(), &mut tau);
    tau[0]
}

#[test]
fn pendulum_inverse_dynamics_has_the_textbook_answer() {
    let m = Model::parse(&model(PIN, ""), "pendulum.osim").unwrap();
    let (mass, l, izz, g) = (2.0, 0.5, 0.03, 9.81);
    for &(q, u, a) in &[(0.3, 0.0, 0.0), (-1.0, 2.0, 5.0), (2.0, -3.0, -1.0)] {
        // τ = (I + m l²) q̈ + m g l sin q (the velocity does not enter a fixed-axis pendulum).
        let expect = (izz + mass * l * l) * a + mass * g * l * f64::sin(q);
        let got = id(&m, q, u, a, &[]);
        assert!((got - expect).abs() < 1e-10, "q={q}: {got} vs {expect}");
    }
    // An external force of m·g upwards at the COM cancels gravity.
    let q: f64 = 0.7;
    let com = Vector3::new(l * q.sin(), 1.0 - l * q.cos(), 0.0);
    let load = BodyLoad {
        body: 1,
        force: Vector3::new(0.0, mass * g, 0.0),
        point: com,
        torque: Vector3::zeros(),
    };
    assert!(id(&m, q, 0.0, 0.0, &[load]).abs() < 1e-10);
    // A pure torque about z enters one for one.
    let load = BodyLoad {
        body: 1,
        force: Vector3::zeros(),
        point: com,
        torque: Vector3::new(0.0, 0.0, 4.0),
    };
    assert!((id(&m, 0.0, 0.0, 0.0, &[load]) + 4.0).abs() < 1e-10);
}

#[test]
fn coupled_translation_inverse_dynamics_includes_the_velocity_term() {
    // y = c q² along ground Y through a PolynomialFunction: τ = f'(q) m (ÿ + g), ÿ = 2c(u² + q a).
    let joint = r#"
      <CustomJoint name="slide">
        <socket_parent_frame>/ground</socket_parent_frame>
        <socket_child_frame>/bodyset/rod</socket_child_frame>
        <coordinates><Coordinate name="q"><default_value>0</default_value></Coordinate></coordinates>
        <SpatialTransform>
          <TransformAxis name="rotation1"><coordinates></coordinates><axis>0 0 1</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
          <TransformAxis name="rotation2"><coordinates></coordinates><axis>1 0 0</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
          <TransformAxis name="rotation3"><coordinates></coordinates><axis>0 1 0</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
          <TransformAxis name="translation1"><coordinates></coordinates><axis>1 0 0</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
          <TransformAxis name="translation2"><coordinates>q</coordinates><axis>0 1 0</axis>
            <MultiplierFunction name="function"><function><PolynomialFunction><coefficients>1.5 0 0</coefficients></PolynomialFunction></function><scale>2</scale></MultiplierFunction>
          </TransformAxis>
          <TransformAxis name="translation3"><coordinates></coordinates><axis>0 0 1</axis><Constant name="function"><value>0</value></Constant></TransformAxis>
        </SpatialTransform>
      </CustomJoint>"#;
    let m = Model::parse(&model(joint, ""), "slide.osim").unwrap();
    let (c, mass, g) = (3.0, 2.0, 9.81);
    for &(q, u, a) in &[(0.2, 1.0, 0.5), (-0.4, -2.0, 3.0)] {
        let ydd = 2.0 * c * (u * u + q * a);
        let expect = 2.0 * c * q * mass * (ydd + g);
        let got = id(&m, q, u, a, &[]);
        assert!((got - expect).abs() < 1e-9, "{got} vs {expect}");
    }
}

#[test]
fn moment_arm_is_minus_dl_dq() {
    let m = Model::parse(&model(PIN, MUSCLE), "pendulum.osim").unwrap();
    let mut g = Geometry::default();
    let q = 0.4f64;
    geometry(&m, &[q], &mut GeometryWork::default(), &mut g);
    // Origin (0.2, 1, 0); insertion at 0.3 below the pin (0, 1, 0) rotated by q.
    let ins = |q: f64| Vector3::new(0.3 * q.sin(), 1.0 - 0.3 * q.cos(), 0.0);
    let len = |q: f64| (ins(q) - Vector3::new(0.2, 1.0, 0.0)).norm();
    assert!((g.lengths[0] - len(q)).abs() < 1e-12);
    let h = 1e-5;
    let r = -(len(q + h) - len(q - h)) / (2.0 * h);
    assert!(
        (g.moment_arms[0][0] - r).abs() < 1e-8,
        "{} vs {r}",
        g.moment_arms[0][0]
    );
    assert_eq!(m.muscles[0].spanned, vec![0]);
}

#[test]
fn malformed_models_name_the_element_and_line() {
    let bad = model(PIN, MUSCLE)
        .replace("<PinJoint name=\"pin\">", "<HingeJoint name=\"pin\">")
        .replace("</PinJoint>", "</HingeJoint>");
    let e = Model::parse(&bad, "bad.osim").unwrap_err().to_string();
    let line = bad.lines().position(|l| l.contains("<HingeJoint")).unwrap() + 1;
    assert!(
        e.contains(&format!("bad.osim:{line}:")) && e.contains("HingeJoint"),
        "{e}"
    );

    let bad = model(PIN, MUSCLE).replace("<mass>2</mass>", "<mass>two</mass>");
    let e = Model::parse(&bad, "bad.osim").unwrap_err().to_string();
    let line = bad.lines().position(|l| l.contains("<mass>two")).unwrap() + 1;
    assert!(e.contains(&format!(":{line}:")) && e.contains("two"), "{e}");

    let e = Model::parse("<OpenSimDocument><Model><BodySet>", "cut.osim")
        .unwrap_err()
        .to_string();
    assert!(
        e.starts_with("cut.osim:1:") && e.contains("malformed XML"),
        "{e}"
    );

    let bad = model(
        PIN,
        &MUSCLE
            .replace("PathPoint name=\"i\"", "WeirdPoint name=\"i\"")
            .replace(
                "</PathPoint>\n        </objects>",
                "</WeirdPoint>\n        </objects>",
            ),
    );
    let e = Model::parse(&bad, "bad.osim").unwrap_err().to_string();
    assert!(e.contains("WeirdPoint"), "{e}");
}

#[test]
fn errors_are_typed_with_their_line_and_byte_offset() {
    // A socket naming no frame: the frame error, at the socket.
    let bad = model(PIN, "").replace(
        "<socket_child_frame>rod_offset</socket_child_frame>",
        "<socket_child_frame>nowhere</socket_child_frame>",
    );
    let e = Model::parse(&bad, "bad.osim").unwrap_err();
    let line = bad.lines().position(|l| l.contains(">nowhere<")).unwrap() + 1;
    let offset = bad.find("<socket_child_frame>nowhere").unwrap();
    assert!(
        matches!(&e, OsimError::Frame { line: l, offset: o, .. } if *l == line && *o == offset),
        "{e:?}"
    );
    assert_eq!(
        e.to_string(),
        format!("bad.osim:{line}: unknown frame 'nowhere'")
    );
    assert_eq!(
        (e.file(), e.line()),
        (std::path::Path::new("bad.osim"), Some(line))
    );

    // A value that is not a number: at the element, with its byte offset.
    let bad = model(PIN, "").replace("<mass>2</mass>", "<mass>two</mass>");
    let e = Model::parse(&bad, "bad.osim").unwrap_err();
    let offset = bad.find("<mass>two").unwrap();
    assert!(
        matches!(&e, OsimError::Invalid { offset: Some(o), .. } if *o == offset),
        "{e:?}"
    );

    // An OpenSim 3.x document and a broken one.
    let old = model(PIN, "").replace("Version=\"40000\"", "Version=\"30000\"");
    assert!(matches!(
        Model::parse(&old, "old.osim"),
        Err(OsimError::Version { version: 30000, .. })
    ));
    assert!(matches!(
        Model::parse("<OpenSimDocument><Model>", "cut.osim"),
        Err(OsimError::Xml { line: 1, .. })
    ));
    assert!(matches!(
        Model::from_file("/nonexistent/model.osim"),
        Err(OsimError::Read { .. })
    ));
}

#[test]
fn wrap_objects_are_read_with_a_warning() {
    let wrapped = MUSCLE.replace("</PathPointSet>", "</PathPointSet><PathWrapSet><objects><PathWrap name=\"w\"><wrap_object>cyl</wrap_object></PathWrap></objects></PathWrapSet>");
    let m = Model::parse(&model(PIN, &wrapped), "w.osim").unwrap();
    assert!(
        m.warnings
            .iter()
            .any(|w| w.contains("wraps over 'cyl'") && w.contains("approximated")),
        "{:?}",
        m.warnings
    );
}

#[test]
fn an_opensim_3_document_is_refused_saying_how_to_convert_it() {
    // OpenSim 3.x keeps each joint inside its body: read as 4.x, it would fail on some later
    // element with a message that says nothing of the cause.
    let text = model(PIN, "").replace("Version=\"40000\"", "Version=\"30000\"");
    let err = Model::parse(&text, "old.osim").expect_err("a 3.x document");
    let msg = err.to_string();
    assert!(
        msg.contains("old.osim") && msg.contains("Version 30000") && msg.contains("OpenSim 4"),
        "{msg}"
    );
    assert!(Model::parse(&model(PIN, ""), "new.osim").is_ok());
}

#[test]
fn a_coupled_coordinate_follows_its_coupler_and_adds_its_load_by_the_chain_rule() {
    // Two equal pendulums on pins at the same point, the second's angle held at 2q + 0.1 by a
    // CoordinateCouplerConstraint (as Rajagopal's patella follows the knee): the second turns
    // with q, its coordinate is no degree of freedom, and q's generalised force is the first
    // pendulum's plus twice the second's.
    let second = PIN
        .replace("name=\"pin\"", "name=\"pin2\"")
        .replace("rod_offset", "rod2_offset")
        .replace("ground_offset", "ground2_offset")
        .replace("/bodyset/rod<", "/bodyset/rod2<")
        .replace("name=\"q\"", "name=\"q2\"");
    let coupler = r#"
    <ConstraintSet name="constraintset"><objects>
      <CoordinateCouplerConstraint name="q2_follows_q">
        <isEnforced>true</isEnforced>
        <coupled_coordinates_function><LinearFunction name="f"><coefficients>2 0.1</coefficients></LinearFunction></coupled_coordinates_function>
        <independent_coordinate_names>q</independent_coordinate_names>
        <dependent_coordinate_name>q2</dependent_coordinate_name>
      </CoordinateCouplerConstraint>
    </objects></ConstraintSet>"#;
    let text = model(&format!("{PIN}{second}"), "")
        .replace(
            "    </objects></BodySet>",
            r#"      <Body name="rod2">
        <mass>2</mass>
        <mass_center>0 -0.5 0</mass_center>
        <inertia>0.01 0.02 0.03 0 0 0</inertia>
      </Body>
    </objects></BodySet>"#,
        )
        .replace("  </Model>", &format!("{coupler}\n  </Model>"));
    let m = Model::parse(&text, "coupled.osim").expect("a coupled model");
    let (q_i, q_d) = (
        m.coordinate_index("q").expect("q"),
        m.coordinate_index("q2").expect("q2"),
    );
    assert!(m.coordinates[q_d].locked && !m.coordinates[q_i].locked);
    let (mass, l, izz, g) = (2.0, 0.5, 0.03, 9.81);
    let pendulum = |th: f64, a: f64| (izz + mass * l * l) * a + mass * g * l * th.sin();
    for &(q, u, a) in &[(0.3, 0.0, 0.0), (-0.6, 1.5, 4.0), (1.1, -2.0, -3.0)] {
        let mut qs = vec![0.0; m.coordinates.len()];
        let (mut us, mut acc) = (qs.clone(), qs.clone());
        qs[q_i] = q;
        us[q_i] = u;
        acc[q_i] = a;
        let mut poses = Vec::new();
        stride_msk::kinematics::body_poses(&m, &qs, &mut poses);
        let rod2 = m.body_index("rod2").expect("rod2");
        let turned = nalgebra::Rotation3::from_matrix_unchecked(poses[rod2].rot);
        assert!(
            (turned.angle() - (2.0 * q + 0.1).abs()).abs() < 1e-9,
            "q={q}: the second pendulum at {} rad",
            turned.angle()
        );
        let mut tau = Vec::new();
        inverse_dynamics(&m, &qs, &us, &acc, &[], &mut IdWork::default(), &mut tau);
        let expect = pendulum(q, a) + 2.0 * pendulum(2.0 * q + 0.1, 2.0 * a);
        assert!(
            (tau[q_i] - expect).abs() < 1e-9,
            "q={q}: {} vs {expect}",
            tau[q_i]
        );
    }
    // A constraint of another kind is still refused, naming it.
    let closed = text.replace("CoordinateCouplerConstraint", "PointConstraint");
    let err = Model::parse(&closed, "closed.osim").expect_err("a closed chain");
    assert!(err.to_string().contains("PointConstraint"), "{err}");
}
