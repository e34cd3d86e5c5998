//! The XML helpers every `.osim` element reader shares: reading and parsing the file, finding
//! children, numbers, vectors and flags, and errors and warnings that name the file and line
//! (roxmltree keeps byte offsets; lines are counted from them).

use crate::error::OsimError;
use nalgebra::Vector3;
use roxmltree::{Document, Node};
use std::path::Path;
use stride_lab::formats::number::parse_f64;

/// Reads an XML input file whole.
pub(crate) fn read_text(file: &Path) -> Result<String, OsimError> {
    std::fs::read_to_string(file).map_err(|e| OsimError::read(file, e))
}

/// The deepest element nesting read (OpenSim's models nest about 12 deep): deeper is refused.
pub const MAX_XML_DEPTH: usize = 256;

/// Parses XML text, a syntax error naming its line; nesting deeper than [`MAX_XML_DEPTH`] is
/// refused first.
pub(crate) fn parse_document<'i>(text: &'i str, file: &Path) -> Result<Document<'i>, OsimError> {
    if let Some((offset, depth)) = too_deep(text, MAX_XML_DEPTH) {
        return Err(OsimError::TooDeep {
            file: file.to_path_buf(),
            line: stride_lab::formats::position::line_column(text, offset).0,
            offset,
            depth,
        });
    }
    Document::parse(text).map_err(|e| OsimError::Xml {
        file: file.to_path_buf(),
        line: e.pos().row as usize,
        source: e,
    })
}

/// The byte offset of the first start tag nested deeper than `limit`, and its depth: one linear
/// pass over the tags, skipping comments, CDATA, processing instructions and declarations, and
/// quoted attribute values. Malformed markup is left to the parser to name.
fn too_deep(text: &str, limit: usize) -> Option<(usize, usize)> {
    let b = text.as_bytes();
    let after = |from: usize, pat: &str| text[from..].find(pat).map(|k| from + k + pat.len());
    let mut depth = 0usize;
    let mut i = 0;
    while let Some(k) = b[i..].iter().position(|&c| c == b'<') {
        let at = i + k;
        let rest = &text[at..];
        i = if rest.starts_with("<!--") {
            after(at + 4, "-->")?
        } else if rest.starts_with("<![CDATA[") {
            after(at + 9, "]]>")?
        } else if rest.starts_with("<?") {
            after(at + 2, "?>")?
        } else if rest.starts_with("<!") {
            after(at + 2, ">")?
        } else if rest.starts_with("</") {
            depth = depth.saturating_sub(1);
            after(at + 2, ">")?
        } else {
            // A start tag: to its '>' outside quotes; `/>` closes it at once.
            let mut j = at + 1;
            let mut quote = None;
            while j < b.len() {
                match (quote, b[j]) {
                    (None, b'"' | b'\'') => quote = Some(b[j]),
                    (Some(q), c) if c == q => quote = None,
                    (None, b'>') => break,
                    _ => {}
                }
                j += 1;
            }
            if j >= b.len() {
                return None;
            }
            if b[j - 1] != b'/' {
                depth += 1;
                if depth > limit {
                    return Some((at, depth));
                }
            }
            j + 1
        };
    }
    None
}

/// The 1-based line where `n` starts.
pub(crate) fn line_of(doc: &Document, n: Node) -> usize {
    doc.text_pos_at(n.range().start).row as usize
}

/// An element's tag name without its namespace.
pub(crate) fn tag<'b>(n: &Node<'b, '_>) -> &'b str {
    n.tag_name().name()
}

/// The element children of `n`.
pub(crate) fn elements<'a, 'i>(n: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    n.children().filter(|c| c.is_element())
}

/// The first child element named `name`.
pub(crate) fn child<'a, 'i>(n: Node<'a, 'i>, name: &str) -> Option<Node<'a, 'i>> {
    elements(n).find(|c| tag(c) == name)
}

/// An element's text, trimmed ("" when it has none).
pub(crate) fn text_of<'a>(n: Node<'a, '_>) -> &'a str {
    n.text().unwrap_or("").trim()
}

/// The text of the child element `name`, "" if there is none.
pub(crate) fn child_text<'a>(n: Node<'a, '_>, name: &str) -> &'a str {
    child(n, name).map(text_of).unwrap_or("")
}

/// The last component of a component path (`/jointset/hip_r/hip_flexion_r` → `hip_flexion_r`).
pub(crate) fn last_component(path: &str) -> &str {
    path.trim().rsplit('/').next().unwrap_or("")
}

/// The reader of one `.osim` document: the document, its file, and the warnings gathered so far.
pub(crate) struct Parser<'a, 'i> {
    pub doc: &'a Document<'i>,
    pub file: &'a Path,
    pub warnings: Vec<String>,
}

impl<'a, 'i> Parser<'a, 'i> {
    pub fn line(&self, n: Node) -> usize {
        line_of(self.doc, n)
    }

    /// An error at element `n`: its line and byte offset.
    pub fn err(&self, n: Node, msg: impl Into<String>) -> OsimError {
        OsimError::Invalid {
            file: self.file.to_path_buf(),
            line: Some(self.line(n)),
            offset: Some(n.range().start),
            message: msg.into(),
        }
    }

    /// A warning about element `n`, prefixed with the file and its line.
    pub fn warn_at(&mut self, n: Node, msg: impl std::fmt::Display) {
        let w = format!("{}:{}: {msg}", self.file.display(), self.line(n));
        self.warnings.push(w);
    }

    pub fn name_of(&self, n: Node) -> String {
        n.attribute("name").unwrap_or("").to_string()
    }

    /// The child `name` of `n`, an error naming both if it is missing.
    pub fn req(&self, n: Node<'a, 'i>, name: &str) -> Result<Node<'a, 'i>, OsimError> {
        child(n, name)
            .ok_or_else(|| self.err(n, format!("<{}{}> has no <{name}>", tag(&n), self.label(n))))
    }

    /// ` name="…"` for messages, or nothing for an element without a name.
    pub fn label(&self, n: Node) -> String {
        n.attribute("name")
            .map(|s| format!(" name=\"{s}\""))
            .unwrap_or_default()
    }

    pub fn f64_of(&self, n: Node, s: &str) -> Result<f64, OsimError> {
        parse_f64(s).ok_or_else(|| self.err(n, format!("<{}>: '{s}' is not a number", tag(&n))))
    }

    /// The number in the required child `name`.
    pub fn num(&self, n: Node<'a, 'i>, name: &str) -> Result<f64, OsimError> {
        let c = self.req(n, name)?;
        self.f64_of(c, text_of(c))
    }

    /// The number in the child `name`, `default` if it is missing or empty.
    pub fn num_or(&self, n: Node<'a, 'i>, name: &str, default: f64) -> Result<f64, OsimError> {
        match child(n, name) {
            Some(c) if !text_of(c).is_empty() => self.f64_of(c, text_of(c)),
            _ => Ok(default),
        }
    }

    /// The whitespace-separated numbers of `n`'s text.
    pub fn nums(&self, n: Node) -> Result<Vec<f64>, OsimError> {
        text_of(n)
            .split_whitespace()
            .map(|s| self.f64_of(n, s))
            .collect()
    }

    /// The three numbers in the required child `name`.
    pub fn vec3(&self, n: Node<'a, 'i>, name: &str) -> Result<Vector3<f64>, OsimError> {
        let c = self.req(n, name)?;
        let v = self.nums(c)?;
        if v.len() != 3 {
            return Err(self.err(c, format!("<{name}> needs 3 numbers, found {}", v.len())));
        }
        Ok(Vector3::new(v[0], v[1], v[2]))
    }

    /// The three numbers in the child `name`, zeros if it is missing.
    pub fn vec3_or_zero(&self, n: Node<'a, 'i>, name: &str) -> Result<Vector3<f64>, OsimError> {
        match child(n, name) {
            Some(_) => self.vec3(n, name),
            None => Ok(Vector3::zeros()),
        }
    }

    /// The flag in the child `name` (`true`/`1`, `false`/`0`; missing or empty: false).
    pub fn bool_of(&self, n: Node<'a, 'i>, name: &str) -> Result<bool, OsimError> {
        match child(n, name).map(text_of) {
            None | Some("") => Ok(false),
            Some("true") | Some("1") => Ok(true),
            Some("false") | Some("0") => Ok(false),
            Some(s) => Err(self.err(n, format!("<{name}>: '{s}' is not true/false"))),
        }
    }

    /// The elements of a set's `<objects>`.
    pub fn objects(&self, set: Node<'a, 'i>) -> Vec<Node<'a, 'i>> {
        child(set, "objects")
            .map(|o| elements(o).collect())
            .unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn nested(n: usize) -> String {
        format!(
            "<?xml version=\"1.0\"?>\n<r>{}{}</r>",
            "<a x='>'>".repeat(n),
            "</a>".repeat(n)
        )
    }

    #[test]
    fn nesting_deeper_than_the_limit_is_refused_before_parsing() {
        assert_eq!(too_deep(&nested(10), 11), None);
        assert_eq!(too_deep(&nested(10), 10).map(|d| d.1), Some(11));
        // Comments, CDATA, self-closing tags, quoted '>' and processing instructions do not
        // nest.
        let flat = "<r><!-- <a><a><a> --><![CDATA[<a><a>]]><b/><c k=\"/>\"/><?pi <a>?></r>";
        assert_eq!(too_deep(flat, 1), None);
        let e = parse_document(&nested(20_000), Path::new("deep.osim")).unwrap_err();
        assert!(
            matches!(
                e,
                OsimError::TooDeep {
                    line: 2,
                    depth: 257,
                    ..
                }
            ),
            "{e}"
        );
        assert!(e.to_string().starts_with("deep.osim:2:"), "{e}");
        assert!(parse_document(&nested(200), Path::new("ok.osim")).is_ok());
    }
}
