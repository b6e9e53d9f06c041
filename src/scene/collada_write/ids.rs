//! Element ids for a written document. COLLADA ids are one namespace for the whole file and are
//! referenced as `#id`, so they must be unique XML names; real scenes can carry duplicated or
//! odd ids (spaces, leading digits), which are made valid and unique here. Well-formed, unique ids
//! are kept as they are, so a file icefall reads back has the same ids.

use std::collections::HashSet;

use super::geometry::{block_count, written_mesh};
use crate::scene::Scene;

/// A resource in a library (`…-light`, `…-camera`) and the node that instances it.
pub struct Pair {
    pub resource: String,
    pub node: String,
}

pub struct MaterialIds {
    pub material: String,
    pub effect: String,
}

pub struct GeometryIds {
    pub geometry: String,
    /// The `material` symbol of each primitive block ("" writes none), see [`block_symbols`].
    pub symbols: Vec<String>,
    pub positions: String,
    pub normals: String,
    pub vertices: String,
}

pub struct SceneIds {
    pub geometries: Vec<GeometryIds>,
    pub materials: Vec<MaterialIds>,
    pub lights: Vec<Pair>,
    pub camera: Pair,
    pub nodes: Vec<String>,
}

impl SceneIds {
    pub fn new(scene: &Scene) -> SceneIds {
        let mut used = Used::default();
        // Which primitive blocks of each geometry some instance binds to a material.
        let mut bound: Vec<Vec<bool>> = scene
            .geometries
            .iter()
            .map(|g| vec![false; block_count(&written_mesh(g))])
            .collect();
        for inst in scene.nodes.iter().filter_map(|n| n.instance.as_ref()) {
            if let Some(b) = bound.get_mut(inst.geometry) {
                for (flag, m) in b.iter_mut().zip(&inst.materials) {
                    *flag |= m.is_some();
                }
            }
        }
        let geometries = scene
            .geometries
            .iter()
            .zip(&bound)
            .map(|(g, bound)| {
                let geometry = used.take(&g.id, &format!("{}-mesh", g.name));
                GeometryIds {
                    symbols: block_symbols(&written_mesh(g).groups, bound),
                    positions: used.take(&format!("{geometry}-positions"), ""),
                    normals: used.take(&format!("{geometry}-normals"), ""),
                    vertices: used.take(&format!("{geometry}-vertices"), ""),
                    geometry,
                }
            })
            .collect();
        let materials = scene
            .materials
            .iter()
            .map(|m| {
                let material = used.take(&m.id, &format!("{}-material", m.name));
                let stem = material.strip_suffix("-material").unwrap_or(&material);
                let effect = used.take(&format!("{stem}-effect"), "");
                MaterialIds { material, effect }
            })
            .collect();
        // Library ids first, then the scene's node ids (so a node keeps its id), then the nodes
        // the writer adds for lights and the camera that no scene node hosts.
        let light_resources: Vec<String> = scene
            .lights
            .iter()
            .map(|l| used.take(&format!("{}-light", l.name), "light"))
            .collect();
        let camera_name = scene.camera.as_ref().map_or("Camera", |c| &c.name);
        let camera_resource = used.take(&format!("{camera_name}-camera"), "camera");
        let nodes = scene.nodes.iter().map(|n| used.take(&n.id, &n.name)).collect();
        let lights = scene
            .lights
            .iter()
            .zip(light_resources)
            .map(|(l, resource)| Pair {
                resource,
                node: used.take(&l.name, "light"),
            })
            .collect();
        let camera = Pair {
            resource: camera_resource,
            node: used.take(camera_name, "camera"),
        };
        SceneIds {
            geometries,
            materials,
            lights,
            camera,
            nodes,
        }
    }
}

/// The `material` symbol of each primitive block. The scene's symbols are kept, except that a
/// block some instance binds must have a symbol of its own (a binding is by symbol): an empty or
/// repeated one is then replaced by a derived, unused one.
fn block_symbols(groups: &[String], bound: &[bool]) -> Vec<String> {
    let mut out: Vec<String> = (0..bound.len())
        .map(|i| groups.get(i).cloned().unwrap_or_default())
        .collect();
    let mut taken: HashSet<String> = HashSet::new();
    for i in 0..out.len() {
        let needs_own = bound[i] && (out[i].is_empty() || taken.contains(&out[i]));
        if needs_own {
            let stem = if out[i].is_empty() {
                "group".to_string()
            } else {
                out[i].clone()
            };
            let mut n = i;
            let mut symbol = format!("{stem}_{n}");
            while taken.contains(&symbol) || out.contains(&symbol) {
                n += 1;
                symbol = format!("{stem}_{n}");
            }
            out[i] = symbol;
        }
        taken.insert(out[i].clone());
    }
    out
}

#[derive(Default)]
struct Used(HashSet<String>);

impl Used {
    /// `wanted` made a valid XML name (`fallback` when it is empty) and unique by a numeric
    /// suffix; the result is reserved.
    fn take(&mut self, wanted: &str, fallback: &str) -> String {
        let base = sanitize(if wanted.is_empty() { fallback } else { wanted });
        let mut id = base.clone();
        let mut n = 1;
        while self.0.contains(&id) {
            n += 1;
            id = format!("{base}-{n}");
        }
        self.0.insert(id.clone());
        id
    }
}

/// An XML name (NCName) close to `s`: characters outside letters, digits, `_`, `-` and `.` become
/// `_`, and a name may not start with a digit, `-` or `.`.
fn sanitize(s: &str) -> String {
    let mut out: String = s
        .chars()
        .map(|c| {
            if c.is_alphanumeric() || matches!(c, '_' | '-' | '.') {
                c
            } else {
                '_'
            }
        })
        .collect();
    match out.chars().next() {
        None => out.push_str("id"),
        Some(c) if c.is_ascii_digit() || c == '-' || c == '.' => out.insert(0, '_'),
        Some(_) => {}
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ids_are_valid_and_unique() {
        let mut used = Used::default();
        assert_eq!(used.take("ice_000", ""), "ice_000");
        assert_eq!(used.take("ice_000", ""), "ice_000-2");
        assert_eq!(used.take("ice_000", ""), "ice_000-3");
        assert_eq!(used.take("my node", ""), "my_node");
        assert_eq!(used.take("3d", ""), "_3d");
        assert_eq!(used.take("", "Würfel"), "Würfel");
        assert_eq!(used.take("", ""), "id");
    }

    #[test]
    fn bound_blocks_get_symbols_of_their_own() {
        let groups = ["a".to_string(), "a".to_string(), String::new(), String::new()];
        assert_eq!(
            block_symbols(&groups, &[true, true, true, false]),
            ["a", "a_1", "group_2", ""]
        );
        // Unbound repeats are left alone: nothing depends on them.
        assert_eq!(
            block_symbols(&groups, &[false, false, false, false]),
            ["a", "a", "", ""]
        );
    }
}
