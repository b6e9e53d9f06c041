//! `[lights.NAME]` tables in the sidecar TOML: area lights that the file could not carry.
//!
//! Blender's glTF exporter drops area lights ("Unsupported light source AREA") and leaves an
//! empty node with the light's name and frame. A table names that node and gives the light:
//!
//! ```toml
//! [lights.Area]        # a node (or light) of that name in the scene
//! power = 200.0        # watts, required
//! shape = "square"     # square (default) | rectangle | disk | ellipse
//! size = 1.0           # side or diameter in metres (default 1)
//! size_y = 0.5         # rectangle, ellipse: the other side (default: size)
//! color = [1, 1, 1]    # linear RGB (default white)
//! ```
//!
//! The light sits in the node's frame as Blender's own area light would: centred on its origin,
//! facing its local −Z, sizes scaled by the node's scale. A light of that name that the file did
//! carry is replaced by the table's.

use std::collections::BTreeMap;
use std::ops::Range;

use glam::DVec3;
use serde::Deserialize;
use toml::Spanned;

use super::collada_read::basis::{Basis, rigid_frame};
use super::{AreaShape, Light, LightKind, Scene};

/// A problem at a byte range of the TOML text: (span, element, message).
pub(super) type TableError = (Range<usize>, String, String);

#[derive(Deserialize)]
struct File {
    #[serde(default)]
    lights: BTreeMap<Spanned<String>, Spanned<Entry>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    power: Spanned<f64>,
    shape: Option<Spanned<String>>,
    size: Option<Spanned<f64>>,
    size_y: Option<Spanned<f64>>,
    color: Option<Spanned<[f64; 3]>>,
}

/// Whether a header line opens a `[lights]` or `[lights.NAME]` table.
fn is_lights_header(line: &str) -> bool {
    let l = line.trim_start();
    l.starts_with("[lights]") || l.starts_with("[lights.")
}

/// The text split in two of the same length, each with the other's lines blanked (so byte
/// offsets, lines and columns stay those of the file): (the material tables, the light tables).
pub(super) fn split(text: &str) -> (String, String) {
    let mut materials = String::with_capacity(text.len());
    let mut lights = String::with_capacity(text.len());
    let mut in_lights = false;
    let blank = |line: &str| -> String { line.chars().map(|c| if c == '\n' { c } else { ' ' }).collect() };
    for line in text.split_inclusive('\n') {
        if line.trim_start().starts_with('[') {
            in_lights = is_lights_header(line);
        }
        let (keep, drop) = if in_lights {
            (&mut lights, &mut materials)
        } else {
            (&mut materials, &mut lights)
        };
        keep.push_str(line);
        drop.push_str(&blank(line));
    }
    (materials, lights)
}

/// Applies the `[lights.NAME]` tables of `text` (the light half from [`split`]) to the scene.
/// Everything is checked before anything changes.
pub(super) fn apply(scene: &mut Scene, text: &str) -> Result<(), TableError> {
    let file: File = toml::from_str(text).map_err(|e| {
        (
            e.span().unwrap_or(0..0),
            "[lights]".to_string(),
            e.message().trim().replace('\n', "; "),
        )
    })?;
    let basis =
        Basis::new(&scene.up_axis, scene.meter).unwrap_or_else(|| Basis::new("Z_UP", 1.0).expect("Z_UP"));
    let mut made = Vec::new();
    for (name, entry) in &file.lights {
        let table = format!("[lights.{}]", name.get_ref());
        let light =
            entry
                .get_ref()
                .to_light(scene, name.get_ref(), &basis)
                .map_err(|(span, key, message)| {
                    (span.unwrap_or(name.span()), format!("{table} {key}"), message)
                })?;
        made.push(light);
    }
    for light in made {
        match scene.lights.iter_mut().find(|l| l.name == light.name) {
            Some(existing) => *existing = light,
            None => scene.lights.push(light),
        }
    }
    Ok(())
}

type EntryError = (Option<Range<usize>>, &'static str, String);

impl Entry {
    fn to_light(&self, scene: &Scene, name: &str, basis: &Basis) -> Result<Light, EntryError> {
        // The frame the file gave the node (or light) of that name, in Z-up metres.
        let raw = match scene.lights.iter().find(|l| l.name == name) {
            Some(l) => l.world,
            None => match scene.nodes.iter().find(|n| n.name == name) {
                Some(n) => basis.frame(n.world),
                None => {
                    let mut empties: Vec<&str> = scene
                        .nodes
                        .iter()
                        .filter(|n| n.instance.is_none())
                        .map(|n| n.name.as_str())
                        .collect();
                    empties.sort_unstable();
                    return Err((
                        None,
                        "",
                        format!(
                            "the scene has no node or light named `{name}` (nodes without geometry: {})",
                            if empties.is_empty() {
                                "none".to_string()
                            } else {
                                empties.join(", ")
                            }
                        ),
                    ));
                }
            },
        };
        let world = rigid_frame(raw).ok_or((None, "", format!("node `{name}` has a singular transform")))?;
        let positive = |v: &Spanned<f64>, key: &'static str| -> Result<f64, EntryError> {
            let x = *v.get_ref();
            if x.is_finite() && x > 0.0 {
                Ok(x)
            } else {
                Err((
                    Some(v.span()),
                    key,
                    format!("must be a finite number above 0 (got {x})"),
                ))
            }
        };
        let power = positive(&self.power, "power")?;
        let size = self.size.as_ref().map_or(Ok(1.0), |s| positive(s, "size"))?;
        let size_y = self.size_y.as_ref().map_or(Ok(size), |s| positive(s, "size_y"))?;
        let shape = match self.shape.as_ref().map(|s| (s.span(), s.get_ref().as_str())) {
            None | Some((_, "square")) => AreaShape::Square,
            Some((_, "rectangle")) => AreaShape::Rectangle,
            Some((_, "disk")) => AreaShape::Disk,
            Some((_, "ellipse")) => AreaShape::Ellipse,
            Some((span, other)) => {
                return Err((
                    Some(span),
                    "shape",
                    format!("unknown shape `{other}` (expected square, rectangle, disk or ellipse)"),
                ));
            }
        };
        if let (AreaShape::Square | AreaShape::Disk, Some(s)) = (shape, &self.size_y) {
            return Err((
                Some(s.span()),
                "size_y",
                "applies to rectangle and ellipse only".into(),
            ));
        }
        let color = match &self.color {
            Some(c) => {
                let rgb = *c.get_ref();
                if !rgb.iter().all(|v| v.is_finite() && *v >= 0.0) {
                    return Err((
                        Some(c.span()),
                        "color",
                        format!("must be finite and not negative (got {rgb:?})"),
                    ));
                }
                rgb
            }
            None => [1.0; 3],
        };
        let scale_x = raw.transform_vector3(DVec3::X).length();
        let scale_y = raw.transform_vector3(DVec3::Y).length();
        Ok(Light {
            name: name.to_string(),
            kind: LightKind::Area {
                shape,
                size_x: size * scale_x,
                size_y: size_y * scale_y,
            },
            color,
            power_w: power,
            world,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn split_keeps_offsets_and_separates_the_tables() {
        let text = "[ice]\nkind = \"glass\"\n[lights.Area]\npower = 5.0\n[white]\nkind = \"lambert\"\n";
        let (m, l) = split(text);
        assert_eq!(m.len(), text.len());
        assert_eq!(l.len(), text.len());
        assert!(m.contains("[ice]") && m.contains("[white]") && !m.contains("lights"));
        assert!(l.contains("[lights.Area]") && l.contains("power") && !l.contains("ice"));
        assert_eq!(l.find("power"), text.find("power"));
    }
}
