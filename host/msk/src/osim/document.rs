//! The `.osim` document: reading the file, checking it is an OpenSim 4.x `<Model>`, and reading
//! its elements in the order they depend on each other (bodies, joints and coordinates, the tree
//! order, constraints, forces, markers), then folding the couplers in and working out which
//! coordinates each muscle spans.

use super::constraints::apply_coupler;
use super::frames::FrameCtx;
use super::xml::{child, elements, parse_document, read_text, tag, Parser};
use crate::error::OsimError;
use crate::model::{spanned_coordinates, Model};
use nalgebra::Vector3;
use roxmltree::Node;
use std::collections::HashMap;
use std::path::Path;

impl Model {
    /// Reads an OpenSim 4.x `.osim` file.
    pub fn from_file(path: impl AsRef<Path>) -> Result<Model, OsimError> {
        let path = path.as_ref();
        let text = read_text(path)?;
        Self::parse(&text, path)
    }

    /// Reads an OpenSim 4.x model from its text; `path` names it in errors and warnings.
    pub fn parse(text: &str, path: impl AsRef<Path>) -> Result<Model, OsimError> {
        let file = path.as_ref();
        let doc = parse_document(text, file)?;
        let mut p = Parser {
            doc: &doc,
            file,
            warnings: Vec::new(),
        };
        p.model()
    }
}

/// Top-level elements of `<Model>` read elsewhere or without effect on the mechanics: not
/// warned of.
const KNOWN_ELEMENTS: [&str; 17] = [
    "ForceSet",
    "BodySet",
    "JointSet",
    "Ground",
    "gravity",
    "credits",
    "publications",
    "length_units",
    "force_units",
    "MarkerSet",
    "ContactGeometrySet",
    "ControllerSet",
    "ProbeSet",
    "defaults",
    "assembly_accuracy",
    "ComponentSet",
    "validate_model",
];

impl<'a, 'i> Parser<'a, 'i> {
    fn model(&mut self) -> Result<Model, OsimError> {
        let root = self.doc.root_element();
        let m = self.model_element(root)?;
        self.check_version(root)?;
        let gravity = match child(m, "gravity") {
            Some(_) => self.vec3(m, "gravity")?,
            None => Vector3::new(0.0, -9.80665, 0.0),
        };
        let (mut bodies, body_frames) = self.bodies(m)?;
        let body_idx = index_by_name(bodies.iter().map(|b| &b.name));
        let (joints, coordinates) = self.joints(m, &mut bodies, &body_idx, &body_frames)?;
        let tree_order = self.tree_order(&joints)?;
        self.warn_detached_bodies(&bodies);
        let coord_idx = index_by_name(coordinates.iter().map(|c| &c.name));
        let couplers = self.couplers(m, &coord_idx)?;
        self.warn_unknown_elements(m);
        let frames = FrameCtx {
            body_idx: &body_idx,
            body_frames: &body_frames,
            joint_frames: &HashMap::new(),
        };
        let (muscles, actuators) = self.forces(m, &coord_idx, &frames)?;
        let markers = self.markers(m, &frames);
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
            apply_coupler(&mut model, c, self.file)?;
        }
        for i in 0..model.muscles.len() {
            model.muscles[i].spanned = spanned_coordinates(&model, &model.muscles[i]);
        }
        Ok(model)
    }

    /// The `<Model>` element: the root, or the root's child in an `<OpenSimDocument>`.
    fn model_element(&self, root: Node<'a, 'i>) -> Result<Node<'a, 'i>, OsimError> {
        if tag(&root) == "Model" {
            Ok(root)
        } else {
            child(root, "Model").ok_or_else(|| self.err(root, "no <Model> element"))
        }
    }

    /// Refuses an OpenSim 3.x document (`Version` below 40000).
    fn check_version(&self, root: Node) -> Result<(), OsimError> {
        match root
            .attribute("Version")
            .and_then(|v| v.parse::<u32>().ok())
        {
            Some(version) if version < 40000 => Err(OsimError::Version {
                file: self.file.to_path_buf(),
                line: self.line(root),
                version,
            }),
            _ => Ok(()),
        }
    }

    /// Warns of the top-level elements of `<Model>` that are not read.
    fn warn_unknown_elements(&mut self, m: Node<'a, 'i>) {
        for c in elements(m) {
            let t = tag(&c);
            if t != "ConstraintSet" && !KNOWN_ELEMENTS.contains(&t) {
                self.warn_at(c, format!("<{t}> in <Model> is ignored"));
            }
        }
    }
}

/// Name → index.
fn index_by_name<'n>(names: impl Iterator<Item = &'n String>) -> HashMap<String, usize> {
    names.enumerate().map(|(i, n)| (n.clone(), i)).collect()
}
