//! Small helpers over roxmltree: typed properties with file/element/line errors, and the list of
//! what was not understood.

use std::collections::BTreeMap;
use std::marker::PhantomData;
use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};
use roxmltree::{Document, Node};

use crate::error::{MusculoError, Result};
use crate::function::{Function, SimmSpline};
use crate::model::Notice;

/// Elements that only concern display; they never change mechanics and are skipped without a
/// notice.
const COSMETIC: &[&str] = &[
    "Appearance",
    "FrameGeometry",
    "attached_geometry",
    "display_preference",
    "color",
    "VisibleObject",
    "GeometrySet",
];

/// Where each line of a document starts, built once per document so that a node's line is a
/// binary search (roxmltree's `Document::text_pos_at` counts the newlines from the start of the
/// text on every call).
#[derive(Debug, Clone, PartialEq, Eq)]
pub(crate) struct LineIndex {
    /// Byte offsets of the document's `\n` characters, ascending.
    newlines: Vec<usize>,
}

impl LineIndex {
    pub fn new(text: &str) -> Self {
        let newlines = text
            .bytes()
            .enumerate()
            .filter_map(|(i, b)| (b == b'\n').then_some(i))
            .collect();
        Self { newlines }
    }

    /// The 1-based line of byte offset `pos`, as roxmltree counts it (one more than the
    /// newlines before `pos`).
    pub fn line(&self, pos: usize) -> u32 {
        let before = self.newlines.partition_point(|&n| n < pos);
        u32::try_from(before).map_or(u32::MAX, |n| n.saturating_add(1))
    }
}

/// The reading context: the file, its line index and the notices collected so far.
pub(crate) struct Ctx<'a, 'input> {
    pub path: &'a Path,
    lines: LineIndex,
    notices: BTreeMap<String, Notice>,
    pub warnings: Vec<Notice>,
    input: PhantomData<&'input str>,
}

impl<'a, 'input> Ctx<'a, 'input> {
    pub fn new(path: &'a Path, doc: &Document<'input>) -> Self {
        Self {
            path,
            lines: LineIndex::new(doc.input_text()),
            notices: BTreeMap::new(),
            warnings: Vec::new(),
            input: PhantomData,
        }
    }

    pub fn line(&self, node: Node) -> u32 {
        self.lines.line(node.range().start)
    }

    /// An error at `node`, naming its tag and `name` attribute.
    pub fn err(&self, node: Node, message: impl Into<String>) -> MusculoError {
        MusculoError::Element {
            path: self.path.to_path_buf(),
            line: self.line(node),
            element: describe(node),
            message: message.into(),
        }
    }

    /// Records that `element` (at `node`) is not understood; repeated elements are counted.
    pub fn note(&mut self, element: String, node: Node, message: &str) {
        let line = self.line(node);
        self.notices
            .entry(element.clone())
            .and_modify(|n| n.count += 1)
            .or_insert(Notice {
                element,
                line,
                count: 1,
                message: message.to_string(),
            });
    }

    /// Notes every child element of `node` whose tag is not in `known` (nor cosmetic), as
    /// `kind/tag`; a non-empty `components` list is noted too.
    pub fn check_children(&mut self, node: Node, kind: &str, known: &[&str]) {
        for c in elements(node) {
            let tag = c.tag_name().name();
            if known.contains(&tag) || COSMETIC.contains(&tag) {
                continue;
            }
            if tag == "components" && elements(c).next().is_none() {
                continue;
            }
            self.note(format!("{kind}/{tag}"), c, "property not read");
        }
    }

    pub fn take_notices(&mut self) -> (Vec<Notice>, Vec<Notice>) {
        let mut v: Vec<Notice> = std::mem::take(&mut self.notices).into_values().collect();
        v.sort_by_key(|n| n.line);
        (v, std::mem::take(&mut self.warnings))
    }

    pub fn text<'n>(&self, node: Node<'n, 'input>, tag: &str) -> Option<&'n str> {
        child(node, tag).map(|c| c.text().unwrap_or("").trim())
    }

    pub fn numbers(&self, node: Node, tag: &str) -> Result<Option<Vec<f64>>> {
        let Some(c) = child(node, tag) else {
            return Ok(None);
        };
        let text = c.text().unwrap_or("");
        text.split_whitespace()
            .map(|t| {
                t.parse::<f64>()
                    .map_err(|_| self.err(c, format!("`{t}` is not a number")))
            })
            .collect::<Result<Vec<f64>>>()
            .map(Some)
    }

    fn fixed<const N: usize>(&self, node: Node, tag: &str) -> Result<Option<[f64; N]>> {
        match self.numbers(node, tag)? {
            None => Ok(None),
            Some(v) => {
                let c = child(node, tag).unwrap_or(node);
                <[f64; N]>::try_from(v.as_slice())
                    .map(Some)
                    .map_err(|_| self.err(c, format!("expected {N} numbers, found {}", v.len())))
            }
        }
    }

    pub fn f64_or(&self, node: Node, tag: &str, default: f64) -> Result<f64> {
        Ok(self.fixed::<1>(node, tag)?.map_or(default, |a| a[0]))
    }

    pub fn f64_req(&self, node: Node, tag: &str) -> Result<f64> {
        self.fixed::<1>(node, tag)?
            .map(|a| a[0])
            .ok_or_else(|| self.err(node, format!("missing <{tag}>")))
    }

    pub fn pair_or(&self, node: Node, tag: &str, default: [f64; 2]) -> Result<[f64; 2]> {
        Ok(self.fixed::<2>(node, tag)?.unwrap_or(default))
    }

    pub fn vec3_or(&self, node: Node, tag: &str, default: Vector3<f64>) -> Result<Vector3<f64>> {
        Ok(self
            .fixed::<3>(node, tag)?
            .map_or(default, |a| Vector3::new(a[0], a[1], a[2])))
    }

    pub fn vec6_or(&self, node: Node, tag: &str, default: [f64; 6]) -> Result<[f64; 6]> {
        Ok(self.fixed::<6>(node, tag)?.unwrap_or(default))
    }

    pub fn bool_or(&self, node: Node, tag: &str, default: bool) -> Result<bool> {
        match child(node, tag) {
            None => Ok(default),
            Some(c) => match c.text().unwrap_or("").trim() {
                "true" | "1" => Ok(true),
                "false" | "0" => Ok(false),
                other => Err(self.err(c, format!("`{other}` is not true or false"))),
            },
        }
    }

    /// `translation`/`location` and body-fixed x-y-z `orientation` as an isometry.
    pub fn pose(&self, node: Node, translation: &str, rotation: &str) -> Result<Isometry3<f64>> {
        let t = self.vec3_or(node, translation, Vector3::zeros())?;
        let r = self.vec3_or(node, rotation, Vector3::zeros())?;
        Ok(Isometry3::from_parts(
            Translation3::from(t),
            body_fixed_xyz(r),
        ))
    }
}

/// The rotation of a body-fixed x-y-z sequence: `Rx(a) Ry(b) Rz(c)` (SimTK's
/// `BodyRotationSequence`, which OpenSim uses for frame orientations and wrap objects).
pub(crate) fn body_fixed_xyz(r: Vector3<f64>) -> UnitQuaternion<f64> {
    UnitQuaternion::from_axis_angle(&Vector3::x_axis(), r.x)
        * UnitQuaternion::from_axis_angle(&Vector3::y_axis(), r.y)
        * UnitQuaternion::from_axis_angle(&Vector3::z_axis(), r.z)
}

/// Child elements of `node`.
pub(crate) fn elements<'a, 'i>(node: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    node.children().filter(|c| c.is_element())
}

/// The first child element with this tag.
pub(crate) fn child<'a, 'i>(node: Node<'a, 'i>, tag: &str) -> Option<Node<'a, 'i>> {
    elements(node).find(|c| c.tag_name().name() == tag)
}

/// The `objects` of a set element (`BodySet`, `ForceSet`, `PathPointSet`, ...).
pub(crate) fn objects<'a, 'i>(set: Node<'a, 'i>) -> impl Iterator<Item = Node<'a, 'i>> {
    child(set, "objects").into_iter().flat_map(elements)
}

/// `<Tag name="...">` for messages.
pub(crate) fn describe(node: Node) -> String {
    match node.attribute("name") {
        Some(n) => format!("{} name=\"{n}\"", node.tag_name().name()),
        None => node.tag_name().name().to_string(),
    }
}

/// `name` attribute or an empty string.
pub(crate) fn name_of<'a>(node: Node<'a, '_>) -> &'a str {
    node.attribute("name").unwrap_or("")
}

/// Joins a socket path to the path of the component that owns it, resolving `..` and `.` as
/// OpenSim's `ComponentPath` does; absolute socket paths are returned as they are.
pub(crate) fn join_path(owner: &str, socket: &str) -> String {
    let mut parts: Vec<&str> = if socket.starts_with('/') {
        Vec::new()
    } else {
        owner.split('/').filter(|s| !s.is_empty()).collect()
    };
    for seg in socket.split('/').filter(|s| !s.is_empty()) {
        match seg {
            "." => {}
            ".." => {
                parts.pop();
            }
            s => parts.push(s),
        }
    }
    format!("/{}", parts.join("/"))
}

/// A function element: `Constant`, `LinearFunction`, `PolynomialFunction`, `SimmSpline`,
/// `MultiplierFunction`; anything else is an error naming it.
pub(crate) fn read_function(ctx: &Ctx, f: Node) -> Result<Function> {
    let tag = f.tag_name().name();
    match tag {
        "Constant" => Ok(Function::Constant(ctx.f64_or(f, "value", 0.0)?)),
        "LinearFunction" => {
            let c = ctx.numbers(f, "coefficients")?.unwrap_or_else(|| vec![1.0, 0.0]);
            if c.len() != 2 {
                return Err(ctx.err(f, "a LinearFunction has two coefficients"));
            }
            Ok(Function::Linear {
                slope: c[0],
                intercept: c[1],
            })
        }
        "PolynomialFunction" => {
            let c = ctx.numbers(f, "coefficients")?.unwrap_or_default();
            if c.is_empty() {
                return Err(ctx.err(f, "a PolynomialFunction needs coefficients"));
            }
            Ok(Function::Polynomial(c))
        }
        "SimmSpline" => {
            let x = ctx.numbers(f, "x")?.unwrap_or_default();
            let y = ctx.numbers(f, "y")?.unwrap_or_default();
            if x.windows(2).any(|w| w[1] <= w[0] || w[1].is_nan()) {
                return Err(ctx.err(f, "spline knots must increase"));
            }
            SimmSpline::new(x, y)
                .map(Function::SimmSpline)
                .ok_or_else(|| ctx.err(f, "a SimmSpline needs at least two knots and as many x as y"))
        }
        "MultiplierFunction" => {
            let inner = child(f, "function")
                .and_then(|c| elements(c).next())
                .ok_or_else(|| ctx.err(f, "missing <function>"))?;
            Ok(Function::Multiplier {
                function: Box::new(read_function(ctx, inner)?),
                scale: ctx.f64_or(f, "scale", 1.0)?,
            })
        }
        "NaturalCubicSpline" => Err(ctx.err(f, "NaturalCubicSpline is not a class of OpenSim 4.6 (use SimmSpline)")),
        _ => Err(ctx.err(f, "function type not supported (Constant, LinearFunction, PolynomialFunction, SimmSpline and MultiplierFunction are)")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_index_agrees_with_roxmltree() {
        let text = "<a>\n<b/>\r\n\n  <c x=\"1\">\n</c>\n</a>";
        let doc = Document::parse(text).unwrap();
        let index = LineIndex::new(text);
        for pos in 0..=text.len() + 3 {
            assert_eq!(index.line(pos), doc.text_pos_at(pos).row, "offset {pos}");
        }
        assert_eq!(LineIndex::new("").line(0), 1);
    }

    #[test]
    fn node_lines_of_lenhart2015_are_roxmltrees() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/lenhart2015/lenhart2015.osim");
        let Ok(text) = std::fs::read_to_string(&path) else {
            return;
        };
        let doc = Document::parse(&text).unwrap();
        let ctx = Ctx::new(&path, &doc);
        let nodes: Vec<Node> = doc.descendants().collect();
        assert!(nodes.len() > 10_000);
        // roxmltree's own count is linear in the offset: every 211th node and the last.
        for node in nodes.iter().step_by(211).chain(nodes.last()) {
            let pos = node.range().start;
            assert_eq!(ctx.line(*node), doc.text_pos_at(pos).row, "offset {pos}");
        }
    }

    #[test]
    fn socket_paths_join_like_opensim() {
        assert_eq!(
            join_path("/jointset/hip_r", "pelvis_offset"),
            "/jointset/hip_r/pelvis_offset"
        );
        assert_eq!(
            join_path("/jointset/hip_r", "/bodyset/pelvis"),
            "/bodyset/pelvis"
        );
        assert_eq!(join_path("/bodyset/pelvis/geom", ".."), "/bodyset/pelvis");
        assert_eq!(
            join_path("/bodyset/pelvis", "../femur_r"),
            "/bodyset/femur_r"
        );
    }

    #[test]
    fn body_fixed_xyz_applies_x_first_in_the_parent() {
        // Rx(90 deg) then Rz(90 deg) about the new z: the image of x is the old z... check
        // against the matrix product Rx * Rz.
        let q = body_fixed_xyz(Vector3::new(
            std::f64::consts::FRAC_PI_2,
            0.0,
            std::f64::consts::FRAC_PI_2,
        ));
        let v = q * Vector3::x();
        assert!((v - Vector3::new(0.0, 0.0, 1.0)).norm() < 1e-12, "{v}");
    }
}
