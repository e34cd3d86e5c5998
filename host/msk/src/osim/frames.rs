//! Frames: `PhysicalOffsetFrame`s (a translation and a body-fixed X-Y-Z orientation on a parent
//! frame) of bodies and joints, and resolving a socket's frame path to a body and the frame's
//! pose in it.

use super::xml::{child, child_text, elements, tag, text_of, Parser};
use crate::error::OsimError;
use crate::model::{body_fixed_xyz, Xform};
use roxmltree::Node;
use std::collections::HashMap;

/// An offset frame as written: its parent's path and its pose on the parent.
pub(crate) struct Frame {
    /// Component path of the frame's parent (socket_parent), as written.
    pub parent: String,
    pub xform: Xform,
}

/// The bodies' offset frames, keyed by (owner body, frame name).
pub(crate) type BodyFrames = HashMap<(String, String), Frame>;

/// A frame path that names no frame of the model.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum FrameError {
    #[error("frame '{0}': frames nested too deep (a cycle?)")]
    TooDeep(String),
    #[error("empty frame path")]
    Empty,
    #[error("frame '{0}': frames of other joints must be read with that joint")]
    OtherJoint(String),
    #[error("unknown frame '{0}'")]
    Unknown(String),
}

/// What a frame path is resolved against: the bodies, their frames, and the frames of the joint
/// being read (none outside a joint).
pub(crate) struct FrameCtx<'c> {
    pub body_idx: &'c HashMap<String, usize>,
    pub body_frames: &'c BodyFrames,
    pub joint_frames: &'c HashMap<String, Frame>,
}

impl FrameCtx<'_> {
    /// Resolves a frame path to (body, pose of the frame in that body).
    pub fn resolve(&self, path: &str) -> Result<(usize, Xform), FrameError> {
        self.resolve_depth(path, 0)
    }

    fn resolve_depth(&self, path: &str, depth: usize) -> Result<(usize, Xform), FrameError> {
        if depth > 16 {
            return Err(FrameError::TooDeep(path.to_string()));
        }
        let comps: Vec<&str> = path
            .trim()
            .split('/')
            .filter(|c| !c.is_empty() && *c != ".." && *c != ".")
            .collect();
        let Some(&last) = comps.last() else {
            return Err(FrameError::Empty);
        };
        let chain = |f: &Frame| -> Result<(usize, Xform), FrameError> {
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
            return Err(FrameError::OtherJoint(path.to_string()));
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
        Err(FrameError::Unknown(path.to_string()))
    }
}

impl<'a, 'i> Parser<'a, 'i> {
    /// The frame that socket element `sock` names, an error at the socket if it names none.
    pub fn resolve_socket(
        &self,
        ctx: &FrameCtx,
        sock: Node<'a, 'i>,
    ) -> Result<(usize, Xform), OsimError> {
        ctx.resolve(text_of(sock))
            .map_err(|source| OsimError::Frame {
                file: self.file.to_path_buf(),
                line: self.line(sock),
                offset: sock.range().start,
                source,
            })
    }

    /// A `<PhysicalOffsetFrame>`.
    pub fn offset_frame(&self, f: Node<'a, 'i>) -> Result<Frame, OsimError> {
        let parent = child_text(f, "socket_parent").to_string();
        let t = self.vec3_or_zero(f, "translation")?;
        let o = self.vec3_or_zero(f, "orientation")?;
        Ok(Frame {
            parent,
            xform: Xform {
                rot: body_fixed_xyz(&o),
                trans: t,
            },
        })
    }

    /// The PhysicalOffsetFrames among the `<components>` of a body (or ground).
    pub fn collect_frames(
        &self,
        owner: Node<'a, 'i>,
        owner_name: &str,
        out: &mut BodyFrames,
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

    /// The `<frames>` a joint declares, by name.
    pub fn joint_frames(
        &self,
        jn: Node<'a, 'i>,
        name: &str,
    ) -> Result<HashMap<String, Frame>, OsimError> {
        let mut joint_frames = HashMap::new();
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
        Ok(joint_frames)
    }
}
