//! COLLADA 1.4/1.5 reader (roxmltree): what Blender (4.x and 2.7x), Maya-like tools and the
//! course renderer's scenes contain, turned into a [`Scene`] in Z-up metres.
//!
//! Every problem is a [`SceneError`] located at the element that is wrong; nothing from the file
//! is trusted before it is checked (declared counts against the data, indices against their
//! sources, references against the ids present, nesting and `<instance_node>` expansion against
//! fixed limits), so malformed input never panics, hangs or allocates without bound.

pub(crate) mod basis;
mod camera;
mod geometry;
pub(crate) mod lights;
mod materials;
mod nodes;
mod xml;

use std::path::Path;

use roxmltree::{Document, ParsingOptions};

pub use camera::DEFAULT_ASPECT;
pub use materials::NEUTRAL_GREY;

use super::{Scene, SceneError, Shape};
use basis::Basis;
use nodes::NodeWalk;
use xml::{Doc, child, quote};

/// XML nodes a document may have. Exporters put a whole array in one text node, so real scenes
/// have thousands; this bounds the memory a file of tiny elements can make the parser use.
const MAX_XML_NODES: u32 = 10_000_000;

/// Reads and parses a `.dae` file.
pub fn read_file(path: &Path) -> Result<Scene, SceneError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| SceneError {
        file: file.clone(),
        pos: None,
        element: "file".into(),
        message: e.to_string(),
    })?;
    parse_bytes(&bytes, &file)
}

/// Parses the bytes of a `.dae` file, which must be UTF-8; `file` names it in error messages.
pub fn parse_bytes(bytes: &[u8], file: &str) -> Result<Scene, SceneError> {
    let text = std::str::from_utf8(bytes).map_err(|e| SceneError {
        file: file.to_string(),
        pos: Some(line_col(bytes, e.valid_up_to())),
        element: "file".into(),
        message: format!("not UTF-8 text (a binary file?) at byte {}", e.valid_up_to()),
    })?;
    parse_str(text, file)
}

/// Parses COLLADA text; `file` names it in error messages.
pub fn parse_str(text: &str, file: &str) -> Result<Scene, SceneError> {
    let text = text.strip_prefix('\u{feff}').unwrap_or(text);
    refuse_entities(text, file)?;
    // A DTD (`<!DOCTYPE COLLADA ...>`) is harmless once it declares no entities.
    let options = ParsingOptions {
        allow_dtd: true,
        nodes_limit: MAX_XML_NODES,
        ..ParsingOptions::default()
    };
    let xml = Document::parse_with_options(text, options).map_err(|e| xml_error(text, file, &e))?;
    let doc = Doc::new(file, &xml);
    let root = xml.root_element();
    if root.tag_name().name() != "COLLADA" {
        return Err(doc.error(
            root,
            "not a COLLADA document (the root element must be <COLLADA>)",
        ));
    }
    let basis = read_asset(&doc)?;
    let mut warnings = Vec::new();
    let visual_scene = match child(root, "scene").and_then(|s| child(s, "instance_visual_scene")) {
        Some(instance) => doc.resolve(instance, "url", "visual_scene")?,
        None => {
            let first = child(root, "library_visual_scenes")
                .and_then(|l| child(l, "visual_scene"))
                .ok_or_else(|| doc.error(root, "has no <visual_scene>"))?;
            warnings.push(format!(
                "no <scene> says which visual scene to show: read the first, {}",
                quote(first.attribute("id").unwrap_or("(no id)"))
            ));
            first
        }
    };
    let mut parts = NodeWalk::new(&doc, &basis)?.walk(visual_scene)?;
    warnings.append(&mut parts.warnings);
    let instanced_something = parts.nodes.iter().filter_map(|n| n.instance.as_ref()).any(|i| {
        match &parts.geometries[i.geometry].shape {
            Shape::Mesh(mesh) => !mesh.triangles.is_empty(),
            Shape::Sphere { .. } => true,
        }
    });
    if !instanced_something {
        return Err(doc.error(
            visual_scene,
            "the scene has no geometry (no triangles or spheres are instanced)",
        ));
    }
    Ok(Scene {
        file: file.to_string(),
        up_axis: basis.up_axis.clone(),
        meter: basis.meter,
        geometries: parts.geometries,
        nodes: parts.nodes,
        materials: parts.materials,
        lights: parts.lights,
        camera: parts.camera,
        warnings,
    })
}

/// Refuses entity declarations (`<!ENTITY`): expanding nested entities can turn a small file
/// into gigabytes ("billion laughs"), and no exporter writes them.
fn refuse_entities(text: &str, file: &str) -> Result<(), SceneError> {
    match text.find("<!ENTITY") {
        Some(at) => Err(SceneError {
            file: file.to_string(),
            pos: Some(line_col(text.as_bytes(), at)),
            element: "XML".into(),
            message: "the DTD declares entities (refused: their expansion can exhaust memory)".into(),
        }),
        None => Ok(()),
    }
}

/// `<asset>`'s `<up_axis>` (COLLADA's default is Y_UP) and `<unit meter>` (default 1).
fn read_asset(doc: &Doc) -> Result<Basis, SceneError> {
    let asset = child(doc.xml.root_element(), "asset");
    let unit = asset.and_then(|a| child(a, "unit"));
    let meter = match unit.and_then(|u| Some((u, u.attribute("meter")?))) {
        Some((unit, m)) => match m.trim().parse::<f64>() {
            Ok(x) if x.is_finite() && x > 0.0 => x,
            _ => return Err(doc.error(unit, format!("meter={} is not a positive number", quote(m)))),
        },
        None => 1.0,
    };
    let up = asset.and_then(|a| child(a, "up_axis"));
    let up_axis = up.and_then(|u| u.text()).map_or("Y_UP", str::trim);
    Basis::new(up_axis, meter).ok_or_else(|| {
        doc.error(
            up.unwrap_or(doc.xml.root_element()),
            format!("{} is not X_UP, Y_UP or Z_UP", quote(up_axis)),
        )
    })
}

/// An XML syntax error, located where roxmltree found it (a truncated file: at its end).
fn xml_error(text: &str, file: &str, e: &roxmltree::Error) -> SceneError {
    use roxmltree::Error as E;
    let pos = match e {
        E::UnexpectedEndOfStream | E::UnclosedRootNode | E::NoRootNode => {
            line_col(text.as_bytes(), text.len())
        }
        _ => (e.pos().row, e.pos().col),
    };
    // roxmltree quotes the offending character, which may be a line break: keep it to one line.
    let message: String = e
        .to_string()
        .replace(&format!(" at {}", e.pos()), "")
        .chars()
        .flat_map(|c| {
            if c.is_control() {
                c.escape_default().collect()
            } else {
                vec![c]
            }
        })
        .collect();
    SceneError {
        file: file.to_string(),
        pos: Some(pos),
        element: "XML".into(),
        message,
    }
}

/// 1-based line and column (in characters) of a byte offset.
fn line_col(bytes: &[u8], offset: usize) -> (u32, u32) {
    let before = &bytes[..offset.min(bytes.len())];
    let line_start = before.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let line = before.iter().filter(|&&b| b == b'\n').count() + 1;
    let column = String::from_utf8_lossy(&before[line_start..]).chars().count() + 1;
    (
        line.min(u32::MAX as usize) as u32,
        column.min(u32::MAX as usize) as u32,
    )
}
