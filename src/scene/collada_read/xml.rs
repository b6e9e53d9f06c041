//! The parsed document with an id index, and the small queries every part of the reader uses:
//! named children, `#id` references, numbers in element text, and located errors.

use std::collections::HashMap;

use roxmltree::{Document, Node};

use crate::scene::SceneError;

/// Longest piece of offending text quoted in an error message.
const QUOTE_MAX: usize = 40;

pub(super) type Result<T> = std::result::Result<T, SceneError>;

/// A parsed COLLADA document: the XML tree, the file name for messages and an index of `id`s.
pub(super) struct Doc<'a, 'input> {
    pub file: &'a str,
    pub xml: &'a Document<'input>,
    /// The first element with each `id` (real files duplicate node ids; the first one wins).
    ids: HashMap<&'a str, Node<'a, 'input>>,
}

impl<'a, 'input> Doc<'a, 'input> {
    pub fn new(file: &'a str, xml: &'a Document<'input>) -> Self {
        let mut ids = HashMap::new();
        for node in xml.descendants().filter(|n| n.is_element()) {
            if let Some(id) = node.attribute("id") {
                ids.entry(id).or_insert(node);
            }
        }
        Doc { file, xml, ids }
    }

    /// An error located at `node` (its start tag), naming the element.
    pub fn error(&self, node: Node, message: impl Into<String>) -> SceneError {
        let pos = self.xml.text_pos_at(node.range().start);
        SceneError {
            file: self.file.to_string(),
            pos: Some((pos.row, pos.col)),
            element: format!("<{}>", node.tag_name().name()),
            message: message.into(),
        }
    }

    /// The element that the `attr` attribute of `node` refers to (`url="#id"`, `source="#id"`,
    /// `target="#id"`), which must be a `<expected>` element.
    pub fn resolve(&self, node: Node<'a, 'input>, attr: &str, expected: &str) -> Result<Node<'a, 'input>> {
        let value = self.attr(node, attr)?;
        let Some(id) = value.strip_prefix('#') else {
            return Err(self.error(
                node,
                format!(
                    "{attr}={} is not a reference within this file (\"#id\")",
                    quote(value)
                ),
            ));
        };
        let target = self.ids.get(id).copied().ok_or_else(|| {
            self.error(
                node,
                format!("{attr}={}: no element has id {}", quote(value), quote(id)),
            )
        })?;
        if target.tag_name().name() != expected {
            return Err(self.error(
                node,
                format!(
                    "{attr}={} refers to a <{}>, expected a <{expected}>",
                    quote(value),
                    target.tag_name().name()
                ),
            ));
        }
        Ok(target)
    }

    /// A required attribute.
    pub fn attr(&self, node: Node<'a, 'input>, name: &str) -> Result<&'a str> {
        node.attribute(name)
            .ok_or_else(|| self.error(node, format!("missing attribute {name}")))
    }

    /// A required child element.
    pub fn require(&self, node: Node<'a, 'input>, name: &str) -> Result<Node<'a, 'input>> {
        child(node, name).ok_or_else(|| self.error(node, format!("missing <{name}>")))
    }

    /// An optional non-negative integer attribute (counts, offsets, strides).
    pub fn uint_attr(&self, node: Node<'a, 'input>, name: &str) -> Result<Option<u64>> {
        node.attribute(name)
            .map(|v| {
                v.trim().parse::<u64>().map_err(|_| {
                    self.error(node, format!("{name}={} is not a non-negative integer", quote(v)))
                })
            })
            .transpose()
    }

    /// The finite numbers in the text of `node` (comments between them are allowed).
    pub fn floats(&self, node: Node<'a, 'input>) -> Result<Vec<f64>> {
        tokens(node)
            .map(|t| match t.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                Ok(_) => Err(self.error(node, format!("{} is not a finite number", quote(t)))),
                Err(_) => Err(self.error(node, format!("{} is not a number", quote(t)))),
            })
            .collect()
    }

    /// Exactly `N` finite numbers in the text of `node`.
    pub fn floats_n<const N: usize>(&self, node: Node<'a, 'input>) -> Result<[f64; N]> {
        let v = self.floats(node)?;
        <[f64; N]>::try_from(v.as_slice())
            .map_err(|_| self.error(node, format!("expected {N} numbers, found {}", v.len())))
    }

    /// One finite number in the text of `node`.
    pub fn float(&self, node: Node<'a, 'input>) -> Result<f64> {
        Ok(self.floats_n::<1>(node)?[0])
    }

    /// An RGB colour: the first three of three or four numbers (the fourth, alpha, is ignored).
    pub fn color(&self, node: Node<'a, 'input>) -> Result<[f64; 3]> {
        let v = self.floats(node)?;
        match v.as_slice() {
            [r, g, b] | [r, g, b, _] => Ok([*r, *g, *b]),
            _ => Err(self.error(
                node,
                format!("expected a colour of 3 or 4 numbers, found {}", v.len()),
            )),
        }
    }

    /// The non-negative integers in the text of `node` (indices and counts), appended to `out`.
    pub fn uints_into(&self, node: Node<'a, 'input>, out: &mut Vec<u32>) -> Result<()> {
        for t in tokens(node) {
            let i = t.parse::<u32>().map_err(|_| {
                self.error(
                    node,
                    format!("{} is not an index (a non-negative integer below 2^32)", quote(t)),
                )
            })?;
            out.push(i);
        }
        Ok(())
    }

    pub fn uints(&self, node: Node<'a, 'input>) -> Result<Vec<u32>> {
        let mut out = Vec::new();
        self.uints_into(node, &mut out)?;
        Ok(out)
    }
}

/// The first child element with this (namespace-free) name.
pub(super) fn child<'a, 'input>(node: Node<'a, 'input>, name: &str) -> Option<Node<'a, 'input>> {
    children(node, name).next()
}

/// The child elements with this name, in document order.
pub(super) fn children<'a, 'input>(
    node: Node<'a, 'input>,
    name: &str,
) -> impl Iterator<Item = Node<'a, 'input>> {
    node.children()
        .filter(move |c| c.is_element() && c.tag_name().name() == name)
}

/// The `<extra><technique profile="CGL">` (or the older "CMU462") under `node`, if any.
pub(super) fn course_technique<'a, 'input>(node: Node<'a, 'input>) -> Option<Node<'a, 'input>> {
    children(node, "extra")
        .flat_map(|e| children(e, "technique"))
        .find(|t| matches!(t.attribute("profile"), Some("CGL" | "CMU462")))
}

/// The `<extra><technique profile="blender">` under `node`, if any.
pub(super) fn blender_technique<'a, 'input>(node: Node<'a, 'input>) -> Option<Node<'a, 'input>> {
    children(node, "extra")
        .flat_map(|e| children(e, "technique"))
        .find(|t| t.attribute("profile") == Some("blender"))
}

/// The first child element of `node`, whatever its name.
pub(super) fn first_element<'a, 'input>(node: Node<'a, 'input>) -> Option<Node<'a, 'input>> {
    node.children().find(|c| c.is_element())
}

/// The whitespace-separated words of the text directly inside `node` (XML comments between them
/// split the text into several text nodes, all of which are read).
fn tokens<'a>(node: Node<'a, '_>) -> impl Iterator<Item = &'a str> {
    node.children()
        .filter(|c| c.is_text())
        .flat_map(|c| c.text().unwrap_or("").split_ascii_whitespace())
}

/// A piece of user text for an error message: quoted, escaped, and cut short if long.
pub(super) fn quote(s: &str) -> String {
    if s.chars().count() <= QUOTE_MAX {
        format!("{s:?}")
    } else {
        let head: String = s.chars().take(QUOTE_MAX).collect();
        format!("{head:?}…")
    }
}
