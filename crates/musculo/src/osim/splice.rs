//! Where the edits of [`super::write`] land in the source text: components located by name,
//! each edit turned into byte-range splices, and the splices applied at once (refused when two
//! overlap).

use std::fmt::Write as _;
use std::ops::Range;
use std::path::Path;

use roxmltree::{Document, Node};

use super::write::{ComponentRef, Removed};
use super::xml::{LineIndex, describe, elements};
use crate::error::{MusculoError, Result};

pub(super) fn parse<'i>(text: &'i str, source: &Path) -> Result<Document<'i>> {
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
pub(super) struct Splice<'a, 'i> {
    pub(super) range: Range<usize>,
    pub(super) with: String,
    pub(super) node: Node<'a, 'i>,
}

pub(super) struct Editor<'t, 'a, 'i> {
    pub(super) text: &'t str,
    pub(super) source: &'t Path,
    pub(super) lines: LineIndex,
    pub(super) doc: &'a Document<'i>,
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

pub(super) fn is_inside(n: Node, outer: Node) -> bool {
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

    pub(super) fn find(&self, c: &ComponentRef) -> Result<Node<'a, 'i>> {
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

    pub(super) fn removed(&self, n: Node, referred_to: Option<String>) -> Removed {
        Removed {
            element: describe(n),
            line: self.line(n),
            referred_to,
        }
    }

    /// The top-level components with a socket naming `name`.
    pub(super) fn referrers(&self, name: &str) -> Vec<Node<'a, 'i>> {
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
    pub(super) fn line_range(&self, n: Node) -> Range<usize> {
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

    pub(super) fn set_property(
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

    pub(super) fn rename(&self, node: Node<'a, 'i>, to: &str) -> Result<Vec<Splice<'a, 'i>>> {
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

    pub(super) fn add(&self, set: &str, xml: &str) -> Result<Splice<'a, 'i>> {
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

    pub(super) fn apply(&self, mut splices: Vec<Splice>) -> Result<String> {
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
