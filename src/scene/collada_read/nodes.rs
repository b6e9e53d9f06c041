//! The `<visual_scene>` node tree, flattened parent-before-child, with transforms composed in
//! document order, `<instance_node>` expanded as copies, and instanced geometry, materials,
//! lights and cameras resolved.

use std::collections::HashMap;

use glam::{DMat4, DVec3};
use roxmltree::{Node as XmlNode, NodeId};

use super::basis::Basis;
use super::camera::read_camera;
use super::geometry::read_geometry;
use super::lights::{ReadLight, read_light};
use super::materials::read_material;
use super::xml::{Doc, Result, child, children, quote};
use crate::scene::{Camera, Geometry, GeometryInstance, Light, Material, Node, Shape};

/// Deepest node nesting (counting `<instance_node>` expansions) the reader follows.
const MAX_DEPTH: usize = 200;
/// Most nodes a scene may expand to (`<instance_node>` can multiply them).
const MAX_NODES: usize = 200_000;

/// Everything the node walk collects; materials are read up front so their order is the file's.
pub(super) struct SceneParts {
    pub geometries: Vec<Geometry>,
    pub nodes: Vec<Node>,
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    pub camera: Option<Camera>,
    /// What was read but is not used (an ambient light).
    pub warnings: Vec<String>,
}

pub(super) struct NodeWalk<'d, 'a, 'input> {
    doc: &'d Doc<'a, 'input>,
    basis: &'d Basis,
    parts: SceneParts,
    geometry_index: HashMap<NodeId, usize>,
    material_index: HashMap<NodeId, usize>,
    /// The `<node>`s from the root to the one being visited, to refuse `<instance_node>` cycles.
    path: Vec<NodeId>,
}

impl<'d, 'a, 'input> NodeWalk<'d, 'a, 'input> {
    pub fn new(doc: &'d Doc<'a, 'input>, basis: &'d Basis) -> Result<Self> {
        let mut walk = NodeWalk {
            doc,
            basis,
            parts: SceneParts {
                geometries: Vec::new(),
                nodes: Vec::new(),
                materials: Vec::new(),
                lights: Vec::new(),
                camera: None,
                warnings: Vec::new(),
            },
            geometry_index: HashMap::new(),
            material_index: HashMap::new(),
            path: Vec::new(),
        };
        let root = doc.xml.root_element();
        for library in children(root, "library_materials") {
            for material in children(library, "material") {
                walk.material(material)?;
            }
        }
        Ok(walk)
    }

    pub fn walk(mut self, visual_scene: XmlNode<'a, 'input>) -> Result<SceneParts> {
        for node in children(visual_scene, "node") {
            self.visit(node, None, 0)?;
        }
        Ok(self.parts)
    }

    fn visit(&mut self, xml: XmlNode<'a, 'input>, parent: Option<usize>, depth: usize) -> Result<()> {
        self.path.push(xml.id());
        let result = self.visit_inner(xml, parent, depth);
        self.path.pop();
        result
    }

    fn visit_inner(&mut self, xml: XmlNode<'a, 'input>, parent: Option<usize>, depth: usize) -> Result<()> {
        let doc = self.doc;
        if depth >= MAX_DEPTH {
            return Err(doc.error(xml, format!("nodes nest deeper than {MAX_DEPTH} levels")));
        }
        if self.parts.nodes.len() >= MAX_NODES {
            return Err(doc.error(xml, format!("the scene expands to more than {MAX_NODES} nodes")));
        }
        let local = self.basis.transform(local_transform(doc, xml)?);
        let world = parent.map_or(local, |p| self.parts.nodes[p].world * local);
        if !world.is_finite() {
            return Err(doc.error(xml, "the world transform overflows"));
        }
        let id = xml.attribute("id").unwrap_or("").to_string();
        let name = xml.attribute("name").unwrap_or(&id).to_string();
        let index = self.parts.nodes.len();
        self.parts.nodes.push(Node {
            name: name.clone(),
            id: id.clone(),
            parent,
            local,
            world,
            instance: None,
        });

        let geometries: Vec<_> = children(xml, "instance_geometry").collect();
        if let [only] = geometries[..] {
            self.parts.nodes[index].instance = Some(self.instance(only)?);
        } else {
            // One geometry per node: several become children at the node's own place.
            for (k, &g) in geometries.iter().enumerate() {
                let instance = self.instance(g)?;
                self.parts.nodes.push(Node {
                    name: format!("{name}[{k}]"),
                    id: format!("{id}[{k}]"),
                    parent: Some(index),
                    local: DMat4::IDENTITY,
                    world,
                    instance: Some(instance),
                });
            }
        }

        for element in xml.children().filter(|c| c.is_element()) {
            match element.tag_name().name() {
                "instance_camera" => {
                    let camera = doc.resolve(element, "url", "camera")?;
                    let camera = read_camera(doc, camera, element, &name, self.basis.frame(world))?;
                    self.parts.camera.get_or_insert(camera);
                }
                "instance_light" => {
                    let light = doc.resolve(element, "url", "light")?;
                    match read_light(doc, light, element, &name, self.basis.frame(world))? {
                        ReadLight::Light(light) => self.parts.lights.push(light),
                        ReadLight::Hemi(light) => {
                            self.parts.warnings.push(format!(
                                "light {}: a hemisphere lamp (Blender 2.7x) is read as a sun, as \
                                 Blender 2.8+ reads it",
                                quote(&name)
                            ));
                            self.parts.lights.push(light);
                        }
                        ReadLight::Ambient(color) => self.parts.warnings.push(format!(
                            "light {}: an ambient light (colour {:?}) is not rendered: a path \
                             tracer's light comes from the scene's lights and its bounces",
                            quote(&name),
                            color
                        )),
                    }
                }
                "instance_node" => {
                    let target = doc.resolve(element, "url", "node")?;
                    if self.path.contains(&target.id()) {
                        return Err(doc.error(element, "instances a node that contains this one (a cycle)"));
                    }
                    self.visit(target, Some(index), depth + 1)?;
                }
                "node" => self.visit(element, Some(index), depth + 1)?,
                _ => {}
            }
        }
        Ok(())
    }

    /// An `<instance_geometry>`: the geometry (read once, however often instanced) and the
    /// material bound to each of its primitive groups. An analytic sphere has one group, bound to
    /// the first `<instance_material>`.
    fn instance(&mut self, element: XmlNode<'a, 'input>) -> Result<GeometryInstance> {
        let doc = self.doc;
        let target = doc.resolve(element, "url", "geometry")?;
        let geometry = match self.geometry_index.get(&target.id()) {
            Some(&g) => g,
            None => {
                let g = read_geometry(doc, target, self.basis)?;
                self.parts.geometries.push(g);
                self.geometry_index
                    .insert(target.id(), self.parts.geometries.len() - 1);
                self.parts.geometries.len() - 1
            }
        };
        let mut bound: Vec<(&str, usize)> = Vec::new();
        let bindings = child(element, "bind_material")
            .and_then(|b| child(b, "technique_common"))
            .into_iter()
            .flat_map(|t| children(t, "instance_material"));
        for binding in bindings {
            let symbol = doc.attr(binding, "symbol")?;
            let material = doc.resolve(binding, "target", "material")?;
            bound.push((symbol, self.material(material)?));
        }
        let materials = match &self.parts.geometries[geometry].shape {
            Shape::Mesh(mesh) => mesh
                .groups
                .iter()
                .map(|symbol| bound.iter().find(|(s, _)| s == symbol).map(|&(_, m)| m))
                .collect(),
            Shape::Sphere { .. } => vec![bound.first().map(|&(_, m)| m)],
        };
        Ok(GeometryInstance { geometry, materials })
    }

    fn material(&mut self, material: XmlNode<'a, 'input>) -> Result<usize> {
        if let Some(&m) = self.material_index.get(&material.id()) {
            return Ok(m);
        }
        let m = read_material(self.doc, material)?;
        self.parts.materials.push(m);
        let index = self.parts.materials.len() - 1;
        self.material_index.insert(material.id(), index);
        Ok(index)
    }
}

/// The node's transform elements multiplied in document order (each applies to what follows).
fn local_transform(doc: &Doc, node: XmlNode) -> Result<DMat4> {
    let mut m = DMat4::IDENTITY;
    for t in node.children().filter(|c| c.is_element()) {
        let step = match t.tag_name().name() {
            // Row-major in the file; glam is column-major.
            "matrix" => DMat4::from_cols_array(&doc.floats_n::<16>(t)?).transpose(),
            "translate" => DMat4::from_translation(DVec3::from_array(doc.floats_n::<3>(t)?)),
            "scale" => DMat4::from_scale(DVec3::from_array(doc.floats_n::<3>(t)?)),
            "rotate" => {
                let [x, y, z, deg] = doc.floats_n::<4>(t)?;
                let axis = DVec3::new(x, y, z)
                    .try_normalize()
                    .ok_or_else(|| doc.error(t, "the rotation axis is zero"))?;
                DMat4::from_axis_angle(axis, deg.to_radians())
            }
            "lookat" => {
                let v = doc.floats_n::<9>(t)?;
                let eye = DVec3::new(v[0], v[1], v[2]);
                let target = DVec3::new(v[3], v[4], v[5]);
                let up = DVec3::new(v[6], v[7], v[8]);
                // Camera-to-world of a frame at `eye` looking down −Z at `target`, +Y towards `up`.
                let forward = (target - eye).try_normalize();
                let right = forward.and_then(|f| f.cross(up).try_normalize());
                let (Some(f), Some(r)) = (forward, right) else {
                    return Err(doc.error(t, "eye, interest and up do not make a frame"));
                };
                DMat4::from_cols(
                    r.extend(0.0),
                    r.cross(f).extend(0.0),
                    (-f).extend(0.0),
                    eye.extend(1.0),
                )
            }
            "skew" => return Err(doc.error(t, "<skew> transforms are not supported")),
            _ => continue,
        };
        m *= step;
    }
    if m.is_finite() {
        Ok(m)
    } else {
        Err(doc.error(
            node,
            format!(
                "the transform of node {} overflows",
                quote(node.attribute("id").unwrap_or(""))
            ),
        ))
    }
}
