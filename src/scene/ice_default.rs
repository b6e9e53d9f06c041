//! Pieces look like ice without a materials file. Blender 4's COLLADA export keeps only a diffuse
//! colour (and writes `index_of_refraction` 1.5 for every material, so the file says nothing about
//! glass): without a materials file every piece would be a grey diffuse rock. For an ice tool the
//! expected default is ice, so a piece whose material is plain diffuse (or unbound) and not named
//! by the materials file becomes slightly rough glass of ice's IOR, and a sphere inside a piece
//! (an air bubble, as `icefall bubbles` adds them) becomes air (glass of IOR 1 inside the ice).
//! Scenery keeps its materials: a material a piece shares with scenery is copied for the pieces.

use super::{Distribution, Material, MaterialKind, Scene};

/// Ice's index of refraction (at 589 nm, about −10 °C).
pub const ICE_IOR: f64 = 1.31;
/// Beckmann roughness of the default ice: slightly frosted faces, as the shipped scenes' ice.
pub const ICE_ALPHA: f64 = 0.1;

/// The default ice: clear, IOR 1.31, Beckmann α = 0.1.
pub fn ice_kind() -> MaterialKind {
    MaterialKind::RoughGlass {
        tint: [1.0; 3],
        ior: ICE_IOR,
        alpha: ICE_ALPHA,
        distribution: Distribution::Beckmann,
    }
}

/// An air bubble's default: a smooth interface with air (IOR 1) inside.
fn air_kind() -> MaterialKind {
    MaterialKind::Glass {
        tint: [1.0; 3],
        ior: 1.0,
    }
}

/// What [`pieces_as_ice`] changed: the names of the materials the pieces now render as ice.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct IceDefault {
    pub materials: Vec<String>,
}

impl IceDefault {
    /// The one line for stderr that says what happened and how to choose otherwise; `file` names
    /// the scene and `materials_file` the overrides file that would say otherwise.
    pub fn line(&self, file: &str, materials_file: &str) -> String {
        let first = self.materials.first().map_or("NAME", String::as_str);
        format!(
            "{file}: the pieces' plain diffuse material(s) {} render as ice (rough glass, IOR \
             {ICE_IOR}, alpha {ICE_ALPHA}; spheres inside them as air); to choose otherwise, \
             name them in {materials_file}, e.g. [{first}] kind = \"lambert\"",
            self.materials.join(", "),
        )
    }
}

/// The names of the materials made for pieces and bubbles without one.
const UNBOUND: [&str; 2] = ["ice (default)", "air (default)"];

/// Turns the plain diffuse (Lambert) or unbound materials of the nodes `pieces` into ice, and
/// those of the spheres inside them (children of a piece) into air, except the materials
/// `overridden` (indices into `scene.materials`, as the materials file set them). `None` when
/// nothing changed.
pub fn pieces_as_ice(scene: &mut Scene, pieces: &[usize], overridden: &[usize]) -> Option<IceDefault> {
    let bubbles: Vec<usize> = (0..scene.nodes.len())
        .filter(|&i| {
            scene.world_sphere(i).is_some() && scene.nodes[i].parent.is_some_and(|p| pieces.contains(&p))
        })
        .collect();
    let is_piece = |node: usize| pieces.contains(&node) || bubbles.contains(&node);
    let used_by_scenery = |scene: &Scene, m: usize| {
        scene.nodes.iter().enumerate().any(|(i, n)| {
            !is_piece(i)
                && n.instance
                    .as_ref()
                    .is_some_and(|inst| inst.materials.contains(&Some(m)))
        })
    };
    // (old material index or None for unbound, bubble?) → the material used instead.
    let mut replaced: Vec<((Option<usize>, bool), usize)> = Vec::new();
    let mut names = Vec::new();
    let targets = pieces
        .iter()
        .map(|&p| (p, false))
        .chain(bubbles.iter().map(|&b| (b, true)));
    for (node, bubble) in targets.collect::<Vec<_>>() {
        let Some(inst) = scene.nodes[node].instance.as_ref() else {
            continue;
        };
        // Every primitive group has a slot; a missing one is unbound.
        let groups = match &scene.geometries[inst.geometry].shape {
            super::Shape::Mesh(mesh) => mesh.groups.len().max(1),
            super::Shape::Sphere { .. } => 1,
        };
        let mut slots = inst.materials.clone();
        slots.resize(slots.len().max(groups), None);
        let kind = if bubble { air_kind() } else { ice_kind() };
        for (slot, m) in slots.into_iter().enumerate() {
            let diffuse = match m {
                None => true,
                Some(m) => {
                    matches!(scene.materials[m].kind, MaterialKind::Lambert { .. })
                        && !overridden.contains(&m)
                }
            };
            if !diffuse {
                continue;
            }
            let ice = match replaced.iter().find(|(old, _)| *old == (m, bubble)) {
                Some(&(_, ice)) => ice,
                None => {
                    let ice = match m {
                        // Only pieces use it: it becomes ice in place.
                        Some(m) if !used_by_scenery(scene, m) && !replaced.iter().any(|&(_, i)| i == m) => {
                            scene.materials[m].kind = kind;
                            m
                        }
                        // Shared with scenery, or unbound: a new material for the pieces.
                        _ => {
                            let (id, name, ior) = match m {
                                Some(m) => {
                                    let old = &scene.materials[m];
                                    let what = if bubble { "air" } else { "ice" };
                                    (format!("{}-{what}", old.id), old.name.clone(), old.ior)
                                }
                                None => {
                                    let name = UNBOUND[bubble as usize];
                                    (name.replace([' ', '(', ')'], ""), name.to_string(), None)
                                }
                            };
                            scene.materials.push(Material { id, name, kind, ior });
                            scene.materials.len() - 1
                        }
                    };
                    names.push(scene.materials[ice].name.clone());
                    replaced.push(((m, bubble), ice));
                    ice
                }
            };
            if let Some(inst) = scene.nodes[node].instance.as_mut() {
                inst.materials.resize(inst.materials.len().max(slot + 1), None);
                inst.materials[slot] = Some(ice);
            }
        }
    }
    (!names.is_empty()).then_some(IceDefault { materials: names })
}

#[cfg(test)]
mod tests {
    use super::super::{Geometry, GeometryInstance, Node, Shape, TriMesh};
    use super::*;
    use glam::DMat4;

    fn lambert(name: &str) -> Material {
        Material {
            id: format!("{name}-id"),
            name: name.into(),
            kind: MaterialKind::Lambert {
                reflectance: [0.8; 3],
            },
            ior: Some(1.5),
        }
    }

    fn node(name: &str, geometry: usize, materials: Vec<Option<usize>>, parent: Option<usize>) -> Node {
        Node {
            name: name.into(),
            id: name.into(),
            parent,
            local: DMat4::IDENTITY,
            world: DMat4::IDENTITY,
            instance: Some(GeometryInstance { geometry, materials }),
        }
    }

    /// Nodes: 0 piece "ice", 1 piece sharing "white" with 2 (a wall), 3 piece unbound, 4 a bubble
    /// in piece 0, 5 piece "glassy" already glass, 6 piece "kept" named by the materials file.
    fn scene() -> Scene {
        let mut s = Scene::empty("t.dae");
        s.geometries = vec![
            Geometry {
                id: "m".into(),
                name: "m".into(),
                shape: Shape::Mesh(TriMesh::default()),
            },
            Geometry {
                id: "s".into(),
                name: "s".into(),
                shape: Shape::Sphere {
                    radius: 0.01,
                    proxy: None,
                },
            },
        ];
        let mut glassy = lambert("glassy");
        glassy.kind = MaterialKind::Glass {
            tint: [1.0; 3],
            ior: 1.5,
        };
        s.materials = vec![
            lambert("ice"),
            lambert("white"),
            lambert("air"),
            glassy,
            lambert("kept"),
        ];
        s.nodes = vec![
            node("p0", 0, vec![Some(0)], None),
            node("p1", 0, vec![Some(1)], None),
            node("wall", 0, vec![Some(1)], None),
            node("p3", 0, vec![], None),
            node("bubble", 1, vec![Some(2)], Some(0)),
            node("p5", 0, vec![Some(3)], None),
            node("p6", 0, vec![Some(4)], None),
        ];
        s
    }

    #[test]
    fn diffuse_pieces_become_ice_bubbles_air_and_scenery_and_overrides_stay() {
        let mut s = scene();
        let before = s.clone();
        let notice = pieces_as_ice(&mut s, &[0, 1, 3, 5, 6], &[4]).expect("something changed");
        let kind =
            |node: usize| s.materials[s.nodes[node].instance.as_ref().unwrap().materials[0].unwrap()].kind;
        assert_eq!(kind(0), ice_kind());
        assert_eq!(kind(1), ice_kind());
        assert_eq!(kind(3), ice_kind());
        assert_eq!(kind(4), air_kind());
        // Scenery keeps its (shared) material; the piece got a copy of the same name.
        assert_eq!(kind(2), before.materials[1].kind);
        let p1 = s.nodes[1].instance.as_ref().unwrap().materials[0].unwrap();
        assert_ne!(p1, 1);
        assert_eq!(s.materials[p1].name, "white");
        // Already glass, or named by the materials file: untouched.
        assert_eq!(kind(5), before.materials[3].kind);
        assert_eq!(kind(6), before.materials[4].kind);
        assert_eq!(notice.materials, ["ice", "white", "ice (default)", "air"]);
        let line = notice.line("t.dae", "t.materials.toml");
        assert!(
            line.contains("IOR 1.31") && line.contains("t.materials.toml") && line.contains("[ice]"),
            "{line}"
        );
        assert!(!line.contains('\n'));
        // Once done, nothing is left to change.
        assert_eq!(pieces_as_ice(&mut s, &[0, 1, 3, 5, 6], &[4]), None);
    }
}
