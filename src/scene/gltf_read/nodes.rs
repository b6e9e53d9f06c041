//! The node graph, turned into icefall's flattened node list in Blender's Z-up world.
//!
//! glTF is Y up; Blender's importer maps (x, y, z) to (x, −z, y), the rotation `C` = Rx(90°).
//! As in the COLLADA reader (`collada_read::basis`), positions become `C·p` and node transforms
//! `C·M·C⁻¹`; a camera or light frame is `C·W` (the exporter already turned it to look down
//! the glTF −Z, which `C` takes to Blender's frame).
//!
//! The graph must be a forest: a node reached twice (a cycle, or two parents) is an error. The
//! walk keeps its own stack, so a deep chain of nodes cannot overflow the call stack.

use std::collections::HashMap;

use glam::{DMat4, DQuat, DVec3};
use gltf::mesh::Mode;

use super::accessor::{read_indices, read_vec3};
use super::{Buffers, GltfError, lights, materials, pointer};
use crate::scene::collada_read::basis::{Basis, rigid_frame};
use crate::scene::{Camera, Geometry, GeometryInstance, Light, Material, Node, Shape, TriMesh};

pub(super) struct Parts {
    pub geometries: Vec<Geometry>,
    pub nodes: Vec<Node>,
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    pub camera: Option<Camera>,
}

/// A geometry and, per primitive group, the glTF material it uses.
struct MeshEntry {
    geometry: usize,
    materials: Vec<Option<usize>>,
}

pub(super) fn walk(
    doc: &gltf::Document,
    buffers: &Buffers,
    warnings: &mut Vec<String>,
) -> Result<Parts, GltfError> {
    let basis = Basis::new("Y_UP", 1.0).expect("Y_UP is a basis");
    let materials: Vec<Material> = doc
        .materials()
        .map(|m| materials::read_material(&m, warnings))
        .collect();
    let roots: Vec<gltf::Node> = match doc.default_scene().or_else(|| doc.scenes().next()) {
        Some(scene) => scene.nodes().collect(),
        None => {
            warnings.push("the file has no scene: every node that is nobody's child is read".into());
            let mut is_child = vec![false; doc.nodes().len()];
            for n in doc.nodes() {
                for c in n.children() {
                    is_child[c.index()] = true;
                }
            }
            doc.nodes().filter(|n| !is_child[n.index()]).collect()
        }
    };

    let mut parts = Parts {
        geometries: Vec::new(),
        nodes: Vec::new(),
        materials,
        lights: Vec::new(),
        camera: None,
    };
    let mut meshes: HashMap<usize, MeshEntry> = HashMap::new();
    let mut visited = vec![false; doc.nodes().len()];
    // (glTF node, parent index in `parts.nodes`, parent's glTF world)
    let mut stack: Vec<(gltf::Node, Option<usize>, DMat4)> = roots
        .into_iter()
        .rev()
        .map(|n| (n, None, DMat4::IDENTITY))
        .collect();
    while let Some((node, parent, parent_world)) = stack.pop() {
        let at = pointer(&["nodes", &node.index().to_string()]);
        if std::mem::replace(&mut visited[node.index()], true) {
            return Err(GltfError::new(
                &at,
                "is reached twice in the node graph (a cycle, or a node with two parents)",
            ));
        }
        let local =
            local_transform(&node).ok_or_else(|| GltfError::new(&at, "its transform is not finite"))?;
        let world = parent_world * local;
        let name = node
            .name()
            .map_or_else(|| format!("node_{}", node.index()), str::to_string);
        let frame =
            || rigid_frame(basis.c * world).ok_or_else(|| GltfError::new(&at, "its transform is singular"));

        let instance = match node.mesh() {
            Some(mesh) => {
                #[allow(clippy::map_entry)] // the entry is made from `parts`, borrowed again inside
                if !meshes.contains_key(&mesh.index()) {
                    let entry = read_mesh(&mesh, buffers, &basis, &parts.materials, warnings)?;
                    parts.geometries.push(entry.0);
                    meshes.insert(
                        mesh.index(),
                        MeshEntry {
                            geometry: parts.geometries.len() - 1,
                            materials: entry.1,
                        },
                    );
                }
                let entry = &meshes[&mesh.index()];
                Some(GeometryInstance {
                    geometry: entry.geometry,
                    materials: entry.materials.clone(),
                })
            }
            None => None,
        };
        if let Some(camera) = node.camera() {
            match lights::read_camera(&camera, &name, frame()?)? {
                Some(_) if parts.camera.is_some() => {
                    warnings.push(format!("camera node `{name}` ignored: the first camera is used"))
                }
                Some(c) => parts.camera = Some(c),
                None => warnings.push(format!("camera node `{name}` is orthographic: ignored")),
            }
        }
        if let Some(light) = node.light() {
            parts.lights.push(lights::read_light(&light, &name, frame()?)?);
        }
        if let Some(area) = lights::read_area_extra(&node, &name, &at, frame)? {
            parts.lights.push(area);
        }
        let index = parts.nodes.len();
        parts.nodes.push(Node {
            id: name.clone(),
            name,
            parent,
            local: basis.transform(local),
            world: basis.transform(world),
            instance,
        });
        let children: Vec<gltf::Node> = node.children().collect();
        stack.extend(children.into_iter().rev().map(|c| (c, Some(index), world)));
    }
    Ok(parts)
}

/// The node's matrix, or its translation · rotation · scale, composed in f64.
fn local_transform(node: &gltf::Node) -> Option<DMat4> {
    let m = match node.transform() {
        gltf::scene::Transform::Matrix { matrix } => {
            DMat4::from_cols_array_2d(&matrix.map(|c| c.map(f64::from)))
        }
        gltf::scene::Transform::Decomposed {
            translation,
            rotation,
            scale,
        } => {
            let [x, y, z, w] = rotation.map(f64::from);
            let q = DQuat::from_xyzw(x, y, z, w);
            // glTF requires unit quaternions; exporters round them, so normalise (not zero).
            let q = if q.length() > 1e-6 {
                q.normalize()
            } else {
                return None;
            };
            DMat4::from_scale_rotation_translation(
                DVec3::from_array(scale.map(f64::from)),
                q,
                DVec3::from_array(translation.map(f64::from)),
            )
        }
    };
    m.is_finite().then_some(m)
}

/// One geometry for a glTF mesh: every triangle primitive is a group (its material's name), and
/// vertices at the same position are welded, since exporters split them by normal and UV while a
/// closed piece must share them (see `TriMesh`).
fn read_mesh(
    mesh: &gltf::Mesh,
    buffers: &Buffers,
    basis: &Basis,
    materials: &[Material],
    warnings: &mut Vec<String>,
) -> Result<(Geometry, Vec<Option<usize>>), GltfError> {
    let name = mesh
        .name()
        .map_or_else(|| format!("mesh_{}", mesh.index()), str::to_string);
    let mut out = TriMesh::default();
    let mut bound = Vec::new();
    let mut welded: HashMap<[u64; 3], u32> = HashMap::new();
    for primitive in mesh.primitives() {
        let at = pointer(&[
            "meshes",
            &mesh.index().to_string(),
            "primitives",
            &primitive.index().to_string(),
        ]);
        let mode = primitive.mode();
        if !matches!(mode, Mode::Triangles | Mode::TriangleStrip | Mode::TriangleFan) {
            warnings.push(format!(
                "mesh `{name}` primitive {}: mode {mode:?} skipped (not triangles)",
                primitive.index()
            ));
            continue;
        }
        let positions = primitive
            .get(&gltf::Semantic::Positions)
            .ok_or_else(|| GltfError::new(&at, "has no POSITION attribute"))?;
        let positions = read_vec3(&positions, buffers)?;
        let indices = match primitive.indices() {
            Some(a) => read_indices(&a, buffers)?,
            None => (0..positions.len() as u32).collect(),
        };
        if let Some(&bad) = indices.iter().find(|&&i| i as usize >= positions.len()) {
            return Err(GltfError::new(
                &format!("{at}/indices"),
                format!("index {bad} is not below the vertex count {}", positions.len()),
            ));
        }
        let triangles = assemble(mode, &indices).ok_or_else(|| {
            GltfError::new(
                &at,
                format!("{} indices do not make whole triangles", indices.len()),
            )
        })?;
        let local: Vec<u32> = positions
            .iter()
            .map(|p| {
                let p = basis.point(DVec3::new(p[0].into(), p[1].into(), p[2].into())) + DVec3::ZERO;
                *welded.entry(p.to_array().map(f64::to_bits)).or_insert_with(|| {
                    out.positions.push(p);
                    (out.positions.len() - 1) as u32
                })
            })
            .collect();
        let group = out.groups.len() as u32;
        let material = primitive.material().index();
        out.groups
            .push(material.map_or_else(String::new, |m| materials[m].name.clone()));
        bound.push(material);
        for t in triangles {
            out.triangles.push(t.map(|i| local[i as usize]));
            out.triangle_group.push(group);
        }
    }
    let shape = match sphere_radius(mesh) {
        Some(radius) => Shape::Sphere {
            radius,
            proxy: Some(out),
        },
        None => Shape::Mesh(out),
    };
    let geometry = Geometry {
        id: name.clone(),
        name,
        shape,
    };
    Ok((geometry, bound))
}

/// The radius of an analytic sphere that icefall's writer marked in the mesh's `extras`.
fn sphere_radius(mesh: &gltf::Mesh) -> Option<f64> {
    let extras: serde_json::Value = serde_json::from_str(mesh.extras().as_ref()?.get()).ok()?;
    let r = extras
        .get(crate::scene::gltf_write::SPHERE_EXTRA)?
        .get("radius")?
        .as_f64()?;
    (r.is_finite() && r > 0.0).then_some(r)
}

/// Triangles from a list, strip or fan of indices; `None` when a list is not a multiple of 3.
fn assemble(mode: Mode, idx: &[u32]) -> Option<Vec<[u32; 3]>> {
    match mode {
        Mode::Triangles if idx.len().is_multiple_of(3) => {
            Some(idx.chunks_exact(3).map(|t| [t[0], t[1], t[2]]).collect())
        }
        Mode::Triangles => None,
        // Every other strip triangle is flipped to keep one winding.
        Mode::TriangleStrip => Some(
            (2..idx.len())
                .map(|i| match i % 2 {
                    0 => [idx[i - 2], idx[i - 1], idx[i]],
                    _ => [idx[i - 1], idx[i - 2], idx[i]],
                })
                .collect(),
        ),
        Mode::TriangleFan => Some((2..idx.len()).map(|i| [idx[0], idx[i - 1], idx[i]]).collect()),
        _ => Some(Vec::new()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn strips_and_fans_keep_one_winding() {
        // A quad 0-1-2-3 (counter-clockwise) as a strip 0,1,3,2 and as a fan 0,1,2,3.
        let strip = assemble(Mode::TriangleStrip, &[0, 1, 3, 2]).unwrap();
        assert_eq!(strip, vec![[0, 1, 3], [3, 1, 2]]);
        assert_eq!(
            assemble(Mode::TriangleFan, &[0, 1, 2, 3]).unwrap(),
            vec![[0, 1, 2], [0, 2, 3]]
        );
        assert!(assemble(Mode::Triangles, &[0, 1]).is_none());
    }
}
