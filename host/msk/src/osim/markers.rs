//! The `<MarkerSet>`: markers fixed to bodies. Optional: a marker that cannot be placed is left
//! out with a warning.

use super::frames::{FrameCtx, FrameError};
use super::xml::{child, elements, tag, text_of, Parser};
use crate::error::OsimError;
use crate::model::Marker;
use nalgebra::Vector3;
use roxmltree::Node;

/// Why a marker cannot be placed (the warning's text).
#[derive(Debug, thiserror::Error)]
enum Unplaced {
    #[error("no <socket_parent_frame>")]
    NoParentFrame,
    #[error(transparent)]
    Frame(#[from] FrameError),
    #[error("{}", .0.message())]
    Location(OsimError),
}

impl<'a, 'i> Parser<'a, 'i> {
    /// The markers of the model's MarkerSets that can be placed on a body.
    pub fn markers(&mut self, m: Node<'a, 'i>, frames: &FrameCtx) -> Vec<Marker> {
        let mut markers = Vec::new();
        for c in elements(m).filter(|c| tag(c) == "MarkerSet") {
            for mk in self.objects(c) {
                let name = self.name_of(mk);
                match self.place_marker(mk, frames) {
                    Ok((body, location)) => markers.push(Marker {
                        name,
                        body,
                        location,
                    }),
                    Err(why) => self.warn_at(mk, format!("marker {name} left out: {why}")),
                }
            }
        }
        markers
    }

    /// A marker's body and its location in that body's frame, or why it cannot be placed.
    fn place_marker(
        &self,
        mk: Node<'a, 'i>,
        frames: &FrameCtx,
    ) -> Result<(usize, Vector3<f64>), Unplaced> {
        let f = child(mk, "socket_parent_frame").ok_or(Unplaced::NoParentFrame)?;
        let (body, frame) = frames.resolve(text_of(f))?;
        let loc = match child(mk, "location") {
            Some(_) => self.vec3(mk, "location").map_err(Unplaced::Location)?,
            None => Vector3::zeros(),
        };
        Ok((body, frame.rot * loc + frame.trans))
    }
}
