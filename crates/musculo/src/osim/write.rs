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

use std::path::Path;

use nalgebra::Vector3;
use roxmltree::Node;

use super::splice::{Editor, Splice, is_inside, parse};
use super::xml::{LineIndex, describe};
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

#[cfg(test)]
#[path = "write_tests.rs"]
mod tests;
