//! Wrap objects: read and warned of, not modelled. A body's `<WrapObjectSet>` and a path's
//! `<PathWrapSet>` change nothing: muscle paths are straight lines between their points, so a
//! wrapping muscle's length and moment arms are approximated.

use super::xml::{child, tag, text_of, Parser};
use roxmltree::Node;

impl<'a, 'i> Parser<'a, 'i> {
    /// Warns of each wrap object on body (or ground) `body`, named `name`.
    pub fn wraps(&mut self, body: Node<'a, 'i>, name: &str) {
        if let Some(ws) = child(body, "WrapObjectSet") {
            for w in self.objects(ws) {
                let (kind, label) = (tag(&w), self.label(w));
                self.warn_at(
                    w,
                    format!("wrap object <{kind}{label}> on body {name} is read but not used: muscle paths are straight lines between their points"),
                );
            }
        }
    }

    /// Warns of each wrap of muscle `muscle`'s path `gp`: its length and moment arms are those of
    /// the straight-line path.
    pub fn path_wraps(&mut self, gp: Node<'a, 'i>, muscle: &str) {
        if let Some(ws) = child(gp, "PathWrapSet") {
            for w in self.objects(ws) {
                let obj = child(w, "wrap_object").map(text_of).unwrap_or("?");
                self.warn_at(
                    w,
                    format!("muscle {muscle} wraps over '{obj}': wrapping is not modelled, its length and moment arms are approximated by the straight-line path"),
                );
            }
        }
    }
}
