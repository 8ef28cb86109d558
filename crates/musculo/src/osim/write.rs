//! Writing an `.osim` model by **editing** its source text: the edits splice the bytes they
//! change and keep every other byte of the file verbatim (comments, number spellings,
//! indentation, the components arthro does not read), so a model written with no edits is the
//! source file, byte for byte, and OpenSim or OpenSim-JAM read the edited file as they read the
//! original.
//!
//! Components are addressed by their `name` attribute ([`ComponentRef`]), optionally with their
//! type (the element's tag), among the elements of the model's lists (`<objects>`,
//! `<components>`, a joint's `<frames>`). All edits of one call are located in the source text
//! (so a message's line is the source file's line) and applied at once; two edits that touch the
//! same bytes are refused.
//!
//! ```
//! use arthro_musculo::osim::write::{ComponentRef, OsimEdit, edit_osim};
//! let osim = r#"<OpenSimDocument Version="40000"><Model name="m">
//!   <ForceSet><objects>
//!     <Blankevoort1991Ligament name="ACL"><linear_stiffness>820</linear_stiffness></Blankevoort1991Ligament>
//!     <Blankevoort1991Ligament name="MCL"><linear_stiffness>900</linear_stiffness></Blankevoort1991Ligament>
//!   </objects></ForceSet>
//! </Model></OpenSimDocument>"#;
//! let path = std::path::Path::new("m.osim");
//! let (text, report) = edit_osim(osim, path, &[
//!     OsimEdit::Remove(ComponentRef::named("ACL")),
//!     OsimEdit::SetProperty {
//!         component: ComponentRef::named("MCL"),
//!         property: "linear_stiffness".into(),
//!         value: "1000".into(),
//!     },
//! ])?;
//! assert!(!text.contains("ACL") && text.contains("<linear_stiffness>1000</linear_stiffness>"));
//! assert_eq!(report.removed.len(), 1);
//! # Ok::<(), arthro_musculo::MusculoError>(())
//! ```

use std::fmt::Write as _;
use std::ops::Range;
use std::path::Path;

use nalgebra::Vector3;
use roxmltree::{Document, Node};

use super::xml::{LineIndex, describe, elements};
use crate::error::{MusculoError, Result};

/// A component of the model: its `name` attribute and, to tell apart components of different
/// types with the same name, its type (the element's tag, `Blankevoort1991Ligament`).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ComponentRef {
    /// The `name` attribute.
    pub name: String,
    /// The element's tag, or `None` for any.
    pub kind: Option<String>,
}

impl ComponentRef {
    /// The component with this name, of any type.
    pub fn named(name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            kind: None,
        }
    }

    /// The component of this type (tag) and name.
    pub fn typed(kind: impl Into<String>, name: impl Into<String>) -> Self {
        Self {
            name: name.into(),
            kind: Some(kind.into()),
        }
    }
}

impl std::fmt::Display for ComponentRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match &self.kind {
            Some(k) => write!(f, "{k} name=\"{}\"", self.name),
            None => write!(f, "name=\"{}\"", self.name),
        }
    }
}

/// The properties of a `Smith2018ContactMesh` to replace (SI, as the file holds them); `None`
/// leaves a property as it is.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ContactMeshEdit {
    /// `mesh_file`: the articular surface (relative paths resolve beside the model, then in its
    /// `Geometry/` folder).
    pub mesh_file: Option<String>,
    /// `socket_frame`: the frame it is fixed to (`/bodyset/femur_distal_r`).
    pub frame: Option<String>,
    /// `location` in that frame (m).
    pub location: Option<Vector3<f64>>,
    /// `orientation`: body-fixed x-y-z angles in that frame (rad).
    pub orientation: Option<Vector3<f64>>,
    /// `elastic_modulus` (Pa).
    pub elastic_modulus: Option<f64>,
    /// `poissons_ratio`.
    pub poissons_ratio: Option<f64>,
    /// `thickness` (m).
    pub thickness: Option<f64>,
    /// `use_variable_thickness`.
    pub use_variable_thickness: Option<bool>,
    /// `mesh_back_file` (an empty string for none).
    pub mesh_back_file: Option<String>,
}

impl ContactMeshEdit {
    /// The edit as `(property, value)` pairs, in the file's order of OpenSim-JAM's meshes.
    fn properties(&self) -> Vec<(&'static str, String)> {
        let mut v = Vec::new();
        if let Some(f) = &self.frame {
            v.push(("socket_frame", f.clone()));
        }
        if let Some(l) = &self.location {
            v.push(("location", format_vec3(l)));
        }
        if let Some(o) = &self.orientation {
            v.push(("orientation", format_vec3(o)));
        }
        if let Some(f) = &self.mesh_file {
            v.push(("mesh_file", f.clone()));
        }
        if let Some(e) = self.elastic_modulus {
            v.push(("elastic_modulus", e.to_string()));
        }
        if let Some(p) = self.poissons_ratio {
            v.push(("poissons_ratio", p.to_string()));
        }
        if let Some(t) = self.thickness {
            v.push(("thickness", t.to_string()));
        }
        if let Some(u) = self.use_variable_thickness {
            v.push(("use_variable_thickness", u.to_string()));
        }
        if let Some(b) = &self.mesh_back_file {
            v.push(("mesh_back_file", b.clone()));
        }
        v
    }
}

/// One edit of an `.osim` file.
#[derive(Debug, Clone, PartialEq)]
pub enum OsimEdit {
    /// Removes the component, and every top-level component (a direct entry of one of the
    /// model's sets, `ForceSet`, `ContactGeometrySet`, ...) with a `socket_*` property that
    /// names it (a path ending in `/<name>`, or the bare name), repeated until nothing refers to
    /// a removed component.
    Remove(ComponentRef),
    /// Sets the text of a direct property element of the component (`<linear_stiffness>`);
    /// a missing property is added as the component's last child. The value is XML-escaped.
    SetProperty {
        /// The component.
        component: ComponentRef,
        /// The property's tag.
        property: String,
        /// Its new text.
        value: String,
    },
    /// Renames the component and rewrites every `socket_*` property that names it.
    Rename {
        /// The component.
        component: ComponentRef,
        /// Its new name.
        to: String,
    },
    /// Replaces properties of a `Smith2018ContactMesh` (its name).
    ReplaceContactMesh {
        /// The mesh's name.
        mesh: String,
        /// What to replace.
        with: ContactMeshEdit,
    },
    /// Adds a component (an XML element, as text) at the end of the `<objects>` of one of the
    /// model's sets (`set` is its tag: `ForceSet`, `ContactGeometrySet`, ...).
    Add {
        /// The set's tag.
        set: String,
        /// The component's XML.
        xml: String,
    },
}

/// A component an edit removed.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Removed {
    /// Its tag and name (`Blankevoort1991Ligament name="ACLpl1"`).
    pub element: String,
    /// Its line in the source file (1-based).
    pub line: u32,
    /// `None` when named by the edit; the removed component it referred to otherwise.
    pub referred_to: Option<String>,
}

/// What an edit call did.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct EditReport {
    /// The removed components, in file order.
    pub removed: Vec<Removed>,
}

/// Applies `edits` to the `.osim` text `text` (`source` names the file in messages) and returns
/// the new text; every byte no edit touches is kept.
///
/// # Errors
/// [`MusculoError::Xml`] if the text (or an added component) is not well-formed XML;
/// [`MusculoError::Element`] (file, line, component) for a component that is not found, is
/// ambiguous, is not of the type an edit needs, or whose bytes two edits both change.
pub fn edit_osim(text: &str, source: &Path, edits: &[OsimEdit]) -> Result<(String, EditReport)> {
    let doc = parse(text, source)?;
    let ed = Editor {
        text,
        source,
        lines: LineIndex::new(text),
        doc: &doc,
    };
    let mut splices: Vec<Splice> = Vec::new();
    let mut report = EditReport::default();
    let mut removed_nodes: Vec<Node> = Vec::new();
    for edit in edits {
        match edit {
            OsimEdit::Remove(c) => {
                let node = ed.find(c)?;
                if !removed_nodes.contains(&node) {
                    removed_nodes.push(node);
                    report.removed.push(ed.removed(node, None));
                }
            }
            OsimEdit::SetProperty {
                component,
                property,
                value,
            } => {
                let node = ed.find(component)?;
                splices.push(ed.set_property(node, property, value)?);
            }
            OsimEdit::Rename { component, to } => {
                let node = ed.find(component)?;
                splices.extend(ed.rename(node, to)?);
            }
            OsimEdit::ReplaceContactMesh { mesh, with } => {
                let node = ed.find(&ComponentRef::typed("Smith2018ContactMesh", mesh.clone()))?;
                for (property, value) in with.properties() {
                    splices.push(ed.set_property(node, property, &value)?);
                }
            }
            OsimEdit::Add { set, xml } => splices.push(ed.add(set, xml)?),
        }
    }
    // Everything that refers to a removed component goes too, until nothing does.
    let mut i = 0;
    while i < removed_nodes.len() {
        let gone = removed_nodes[i];
        let gone_name = gone.attribute("name").unwrap_or("").to_string();
        for r in ed.referrers(&gone_name) {
            if !removed_nodes.contains(&r) && !removed_nodes.iter().any(|n| is_inside(r, *n)) {
                removed_nodes.push(r);
                report.removed.push(ed.removed(r, Some(describe(gone))));
            }
        }
        i += 1;
    }
    // A component inside another removed one goes with it.
    let outer: Vec<Node> = removed_nodes
        .iter()
        .copied()
        .filter(|n| !removed_nodes.iter().any(|o| o != n && is_inside(*n, *o)))
        .collect();
    for n in outer {
        splices.push(Splice {
            range: ed.line_range(n),
            with: String::new(),
            node: n,
        });
    }
    report.removed.sort_by_key(|r| r.line);
    Ok((ed.apply(splices)?, report))
}

/// Reads `source`, applies `edits` and writes the result to `out` atomically (arthro-data's
/// writer: a temporary file beside `out`, then a rename).
///
/// # Errors
/// [`MusculoError::Io`] if `source` cannot be read, [`MusculoError::Data`] if `out` cannot be
/// written, and those of [`edit_osim`].
pub fn write_edited_model(source: &Path, out: &Path, edits: &[OsimEdit]) -> Result<EditReport> {
    let text = std::fs::read_to_string(source).map_err(|e| MusculoError::Io {
        path: source.to_path_buf(),
        source: e,
    })?;
    let (edited, report) = edit_osim(&text, source, edits)?;
    arthro_data::write_atomic(out, |w| w.write_all(edited.as_bytes()))?;
    Ok(report)
}

/// Space-separated, each number in Rust's shortest round-trip spelling.
pub fn format_vec3(v: &Vector3<f64>) -> String {
    format!("{} {} {}", v.x, v.y, v.z)
}

fn parse<'i>(text: &'i str, source: &Path) -> Result<Document<'i>> {
    Document::parse_with_options(
        text,
        roxmltree::ParsingOptions {
            allow_dtd: true,
            ..Default::default()
        },
    )
    .map_err(|e| MusculoError::Xml {
        path: source.to_path_buf(),
        line: e.pos().row,
        message: e.to_string(),
    })
}

/// Replace `range` of the source text by `with`; `node` is the element it belongs to (for the
/// message when two splices overlap).
struct Splice<'a, 'i> {
    range: Range<usize>,
    with: String,
    node: Node<'a, 'i>,
}

struct Editor<'t, 'a, 'i> {
    text: &'t str,
    source: &'t Path,
    lines: LineIndex,
    doc: &'a Document<'i>,
}

/// Tags of the lists whose entries are components.
const LISTS: &[&str] = &["objects", "components", "frames"];

fn is_component(n: Node) -> bool {
    n.is_element()
        && n.attribute("name").is_some()
        && n.parent_element()
            .is_some_and(|p| LISTS.contains(&p.tag_name().name()))
}

/// A direct entry of one of the model's sets (or of its `<components>`).
fn is_top_level(n: Node) -> bool {
    let Some(list) = n.parent_element() else {
        return false;
    };
    match list.tag_name().name() {
        "objects" => list
            .parent_element()
            .and_then(|set| set.parent_element())
            .is_some_and(|m| m.tag_name().name() == "Model"),
        "components" => list
            .parent_element()
            .is_some_and(|m| m.tag_name().name() == "Model"),
        _ => false,
    }
}

fn is_inside(n: Node, outer: Node) -> bool {
    n != outer && n.ancestors().any(|a| a == outer)
}

/// Whether a socket's text names the component `name`.
fn names(socket_text: &str, name: &str) -> bool {
    let t = socket_text.trim();
    !name.is_empty() && (t == name || t.ends_with(&format!("/{name}")))
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

impl<'a, 'i> Editor<'_, 'a, 'i> {
    fn line(&self, n: Node) -> u32 {
        self.lines.line(n.range().start)
    }

    fn err(&self, n: Node, element: String, message: impl Into<String>) -> MusculoError {
        MusculoError::Element {
            path: self.source.to_path_buf(),
            line: self.line(n),
            element,
            message: message.into(),
        }
    }

    fn model(&self) -> Node<'a, 'i> {
        let root = self.doc.root_element();
        if root.tag_name().name() == "Model" {
            root
        } else {
            elements(root)
                .find(|c| c.tag_name().name() == "Model")
                .unwrap_or(root)
        }
    }

    fn find(&self, c: &ComponentRef) -> Result<Node<'a, 'i>> {
        let found: Vec<Node> = self
            .model()
            .descendants()
            .filter(|n| is_component(*n) && n.attribute("name") == Some(c.name.as_str()))
            .filter(|n| c.kind.as_deref().is_none_or(|k| n.tag_name().name() == k))
            .collect();
        match found.as_slice() {
            [one] => Ok(*one),
            [] => Err(self.err(
                self.model(),
                c.to_string(),
                "no such component in the model",
            )),
            many => {
                let at: Vec<String> = many
                    .iter()
                    .map(|n| format!("{} (line {})", describe(*n), self.line(*n)))
                    .collect();
                Err(self.err(
                    many[0],
                    c.to_string(),
                    format!(
                        "{} components match: {}; give the type",
                        many.len(),
                        at.join(", ")
                    ),
                ))
            }
        }
    }

    fn removed(&self, n: Node, referred_to: Option<String>) -> Removed {
        Removed {
            element: describe(n),
            line: self.line(n),
            referred_to,
        }
    }

    /// The top-level components with a socket naming `name`.
    fn referrers(&self, name: &str) -> Vec<Node<'a, 'i>> {
        let mut out: Vec<Node> = Vec::new();
        for s in self.model().descendants().filter(|n| {
            n.is_element()
                && n.tag_name().name().starts_with("socket_")
                && names(n.text().unwrap_or(""), name)
        }) {
            if let Some(top) = s.ancestors().find(|a| is_top_level(*a))
                && !out.contains(&top)
            {
                out.push(top);
            }
        }
        out
    }

    /// The element's bytes, widened to its whole lines when nothing else shares them.
    fn line_range(&self, n: Node) -> Range<usize> {
        let r = n.range();
        let bytes = self.text.as_bytes();
        let mut start = r.start;
        while start > 0 && matches!(bytes[start - 1], b' ' | b'\t') {
            start -= 1;
        }
        let mut end = r.end;
        while end < bytes.len() && matches!(bytes[end], b' ' | b'\t' | b'\r') {
            end += 1;
        }
        let whole_line = (start == 0 || bytes[start - 1] == b'\n')
            && (end == bytes.len() || bytes[end] == b'\n');
        if whole_line {
            start..(end + 1).min(bytes.len())
        } else {
            r
        }
    }

    /// The byte offset just after an element's start tag (quotes respected).
    fn after_start_tag(&self, n: Node) -> usize {
        let r = n.range();
        let mut quote = None;
        for (i, b) in self.text.as_bytes()[r.clone()].iter().enumerate() {
            match (quote, b) {
                (None, b'"' | b'\'') => quote = Some(*b),
                (Some(q), _) if q == *b => quote = None,
                (None, b'>') => return r.start + i + 1,
                _ => {}
            }
        }
        r.end
    }

    fn indent_of(&self, n: Node) -> String {
        let start = n.range().start;
        let line_start = self.text[..start].rfind('\n').map_or(0, |i| i + 1);
        let pre = &self.text[line_start..start];
        if pre.chars().all(|c| c == ' ' || c == '\t') {
            pre.to_string()
        } else {
            String::new()
        }
    }

    fn set_property(
        &self,
        node: Node<'a, 'i>,
        property: &str,
        value: &str,
    ) -> Result<Splice<'a, 'i>> {
        let value = escape(value);
        let prop = elements(node).find(|c| c.tag_name().name() == property);
        let Some(p) = prop else {
            // Add it as the last child, indented as the other children.
            let close = node.range().end;
            let end_tag = self.text[..close].rfind("</").ok_or_else(|| {
                self.err(
                    node,
                    describe(node),
                    format!("no <{property}> and no children to add it to"),
                )
            })?;
            let indent = elements(node)
                .last()
                .map(|c| self.indent_of(c))
                .unwrap_or_default();
            let at = self.text[..end_tag].rfind('\n').map_or(end_tag, |i| i + 1);
            let insert = if at < end_tag && self.text[at..end_tag].trim().is_empty() {
                format!("{indent}<{property}>{value}</{property}>\n")
            } else {
                format!("<{property}>{value}</{property}>")
            };
            let at = if at < end_tag && self.text[at..end_tag].trim().is_empty() {
                at
            } else {
                end_tag
            };
            return Ok(Splice {
                range: at..at,
                with: insert,
                node,
            });
        };
        let r = p.range();
        if self.text[r.clone()].ends_with("/>") {
            return Ok(Splice {
                range: r,
                with: format!("<{property}>{value}</{property}>"),
                node: p,
            });
        }
        let content_start = self.after_start_tag(p);
        let content_end = self.text[..r.end].rfind("</").unwrap_or(r.end);
        if elements(p).next().is_some() {
            return Err(self.err(
                p,
                describe(node),
                format!("<{property}> has child elements: not a simple property"),
            ));
        }
        Ok(Splice {
            range: content_start..content_end,
            with: value,
            node: p,
        })
    }

    fn rename(&self, node: Node<'a, 'i>, to: &str) -> Result<Vec<Splice<'a, 'i>>> {
        let old = node.attribute("name").unwrap_or("");
        let attr = node
            .attributes()
            .find(|a| a.name() == "name")
            .ok_or_else(|| self.err(node, describe(node), "has no name attribute"))?;
        let mut out = vec![Splice {
            range: attr.range_value(),
            with: escape(to),
            node,
        }];
        for s in self.model().descendants().filter(|n| {
            n.is_element()
                && n.tag_name().name().starts_with("socket_")
                && names(n.text().unwrap_or(""), old)
        }) {
            let Some(t) = s.children().find(|c| c.is_text()) else {
                continue;
            };
            let raw = t.text().unwrap_or("");
            let trimmed = raw.trim();
            let renamed = format!("{}{to}", &trimmed[..trimmed.len() - old.len()]);
            let lead = raw.len() - raw.trim_start().len();
            let start = t.range().start + lead;
            out.push(Splice {
                range: start..start + trimmed.len(),
                with: escape(&renamed),
                node: s,
            });
        }
        Ok(out)
    }

    fn add(&self, set: &str, xml: &str) -> Result<Splice<'a, 'i>> {
        let model = self.model();
        let set_node = elements(model)
            .find(|c| c.tag_name().name() == set)
            .ok_or_else(|| self.err(model, set.to_string(), "the model has no such set"))?;
        let objects = elements(set_node)
            .find(|c| c.tag_name().name() == "objects")
            .ok_or_else(|| self.err(set_node, set.to_string(), "has no <objects>"))?;
        // The fragment must be one well-formed element.
        let wrapped = format!("<fragment>{xml}</fragment>");
        let frag = parse(&wrapped, self.source).map_err(|e| match e {
            MusculoError::Xml { path, message, .. } => MusculoError::Xml {
                path,
                line: self.line(objects),
                message: format!("the component added to {set}: {message}"),
            },
            other => other,
        })?;
        if elements(frag.root_element()).count() != 1 {
            return Err(self.err(
                objects,
                set.to_string(),
                "an added component must be one element",
            ));
        }
        let indent = elements(objects)
            .next()
            .map(|c| self.indent_of(c))
            .unwrap_or_else(|| format!("{}\t", self.indent_of(objects)));
        let r = objects.range();
        if self.text[r.clone()].ends_with("/>") {
            let outer = self.indent_of(objects);
            return Ok(Splice {
                range: r,
                with: format!("<objects>\n{indent}{}\n{outer}</objects>", xml.trim()),
                node: objects,
            });
        }
        let end_tag = self.text[..r.end].rfind("</").unwrap_or(r.end);
        let line_start = self.text[..end_tag].rfind('\n').map_or(0, |i| i + 1);
        let mut with = String::new();
        if self.text[line_start..end_tag].trim().is_empty() {
            let _ = writeln!(with, "{indent}{}", xml.trim());
            Ok(Splice {
                range: line_start..line_start,
                with,
                node: objects,
            })
        } else {
            let _ = write!(with, "{}", xml.trim());
            Ok(Splice {
                range: end_tag..end_tag,
                with,
                node: objects,
            })
        }
    }

    fn apply(&self, mut splices: Vec<Splice>) -> Result<String> {
        splices.sort_by_key(|s| (s.range.start, s.range.end));
        for w in splices.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            if b.range.start < a.range.end {
                return Err(self.err(
                    b.node,
                    describe(b.node),
                    format!(
                        "two edits change the same part of the file (the other at line {})",
                        self.line(a.node)
                    ),
                ));
            }
        }
        let mut out = String::with_capacity(self.text.len());
        let mut at = 0;
        for s in &splices {
            out.push_str(&self.text[at..s.range.start]);
            out.push_str(&s.with);
            at = s.range.end;
        }
        out.push_str(&self.text[at..]);
        Ok(out)
    }
}

#[cfg(test)]
#[path = "write_tests.rs"]
mod tests;
