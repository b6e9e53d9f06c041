//! glTF 2.0 writer (binary `.glb`): the scene and, optionally, the simulated animation, for
//! Blender 5 (File → Import → glTF 2.0) and other tools.
//!
//! - Axes: icefall is Z up, glTF Y up. A point p is written as `C⁻¹·p` with `C` the rotation
//!   Blender's importer applies, (x, y, z) → (x, −z, y); a node transform M as `C⁻¹·M·C`; a
//!   camera or light frame F (looking down local −Z in both conventions) as `C⁻¹·F`.
//! - Nodes: every node is written at its world transform, except a node whose parent is animated
//!   (a bubble in its piece), which stays that parent's child with its local transform, so it
//!   moves with it. Each transform is written as translation, rotation and scale (a transform
//!   with shear cannot be, and is an error).
//! - Animation: one sampler per animated node and property (translation and rotation), sampled
//!   at every frame, LINEAR (glTF slerps rotations); times are frame / fps.
//! - Analytic spheres (bubbles) are written as their icosphere proxy, marked in the mesh's
//!   `extras` ([`SPHERE_EXTRA`]) so icefall reads them back as spheres.
//! - Materials as Blender's Principled BSDF would export them: diffuse = base colour with
//!   roughness 1; mirror and conductor = metallic; glass = `KHR_materials_transmission` 1,
//!   `KHR_materials_ior`, roughness √α; emitter = `emissiveFactor` ×
//!   `KHR_materials_emissive_strength`. Lights as `KHR_lights_punctual` in the units Blender's
//!   importer inverts (see `gltf_read::lights`); glTF has no area lights, so an area light is an
//!   empty node of its name whose `extras` hold it ([`AREA_LIGHT_EXTRA`]: shape, full sizes in
//!   metres, watts, colour), which icefall reads back and Blender keeps as custom properties.

mod buffer;
mod material;

use std::path::Path;

use glam::{DMat4, DQuat, DVec3};
use serde_json::{Value, json};

use super::collada_read::basis::Basis;
use super::gltf_read::WATTS_TO_LUMENS;
use super::{AreaShape, Camera, Light, LightKind, Scene, Shape, icosphere};
use buffer::BinBuilder;

/// The simulated motion: for frame k, the (node, loaded-world → current-world) pairs of
/// `World::deltas`.
#[derive(Debug, Clone, Default)]
pub struct Animation {
    pub fps: f64,
    pub frames: Vec<Vec<(usize, DMat4)>>,
}

#[derive(Debug, thiserror::Error)]
pub enum WriteError {
    #[error("node `{0}`: its transform has shear or zero scale, which glTF cannot animate")]
    NotTrs(String),
    #[error("{0}")]
    Io(#[from] std::io::Error),
}

/// Writes the scene and its animation as a `.glb` (atomically: temporary file + rename). Returns
/// what could not be written (area lights), one sentence each.
pub fn write_file(scene: &Scene, animation: &Animation, path: &Path) -> Result<Vec<String>, WriteError> {
    let (bytes, warnings) = write_glb(scene, animation)?;
    crate::output::write_atomic(path, &bytes)?;
    Ok(warnings)
}

/// The `.glb` bytes and the warnings.
pub fn write_glb(scene: &Scene, animation: &Animation) -> Result<(Vec<u8>, Vec<String>), WriteError> {
    let y_up = Basis::new("Y_UP", 1.0).expect("Y_UP is a basis");
    let (c, c_inv) = (y_up.c, y_up.c.inverse());
    let to_gltf = |m: DMat4| c_inv * m * c;
    let mut bin = BinBuilder::default();
    let mut warnings = Vec::new();

    let materials: Vec<Value> = scene.materials.iter().map(material::write).collect();
    let meshes: Vec<Value> = scene
        .geometries
        .iter()
        .map(|g| {
            let sphere;
            let mesh = match &g.shape {
                Shape::Mesh(m) => m,
                Shape::Sphere { proxy: Some(p), .. } => p,
                Shape::Sphere { radius, proxy: None } => {
                    sphere = icosphere(*radius, 2);
                    &sphere
                }
            };
            let positions: Vec<[f32; 3]> = mesh
                .positions
                .iter()
                .map(|&p| c_inv.transform_point3(p).as_vec3().to_array())
                .collect();
            let pos = bin.vec3_accessor(&positions);
            let primitives: Vec<Value> = (0..mesh.groups.len().max(1))
                .filter_map(|group| {
                    let idx: Vec<u32> = mesh
                        .triangles
                        .iter()
                        .zip(&mesh.triangle_group)
                        .filter(|(_, g)| **g as usize == group)
                        .flat_map(|(t, _)| *t)
                        .collect();
                    (!idx.is_empty()).then(|| json!({"attributes": {"POSITION": pos}, "indices": bin.index_accessor(&idx), "mode": 4}))
                })
                .collect();
            let mut m = json!({"name": g.name, "primitives": primitives});
            if let Shape::Sphere { radius, .. } = g.shape {
                m["extras"] = json!({SPHERE_EXTRA: {"radius": radius}});
            }
            m
        })
        .collect();
    // Bind each instance's materials: a mesh is written once per distinct binding.
    let mut mesh_json: Vec<Value> = Vec::new();
    let mut bindings: Vec<(usize, Vec<Option<usize>>, usize)> = Vec::new();

    let animated: Vec<bool> = {
        let mut a = vec![false; scene.nodes.len()];
        for (n, _) in animation.frames.first().into_iter().flatten() {
            a[*n] = true;
        }
        a
    };
    let mut nodes: Vec<Value> = Vec::new();
    let mut gltf_index = vec![0usize; scene.nodes.len()];
    let mut roots = Vec::new();
    // Nodes without geometry are not written: the camera and lights get nodes of their own, and
    // every other node is written at its world transform, so no empty parent is needed.
    for (i, n) in scene
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.instance.is_some())
    {
        let child_of_animated = n.parent.filter(|&p| animated[p]);
        let m = match child_of_animated {
            Some(_) => to_gltf(n.local),
            None => to_gltf(n.world),
        };
        let mut node = trs(&n.name, m)?;
        if let Some(inst) = &n.instance {
            let key = (inst.geometry, inst.materials.clone());
            let mesh = match bindings.iter().find(|(g, b, _)| (*g, b) == (key.0, &key.1)) {
                Some(&(_, _, m)) => m,
                None => {
                    let mut m = meshes[inst.geometry].clone();
                    if let Some(prims) = m["primitives"].as_array_mut() {
                        for (group, p) in prims.iter_mut().enumerate() {
                            if let Some(Some(mat)) = inst.materials.get(group) {
                                p["material"] = json!(mat);
                            }
                        }
                    }
                    mesh_json.push(m);
                    bindings.push((key.0, key.1, mesh_json.len() - 1));
                    mesh_json.len() - 1
                }
            };
            node["mesh"] = json!(mesh);
        }
        gltf_index[i] = nodes.len();
        match child_of_animated {
            Some(p) => {
                let (parent, child) = (gltf_index[p], nodes.len());
                push_child(&mut nodes[parent], child);
            }
            None => roots.push(nodes.len()),
        }
        nodes.push(node);
    }

    let mut cameras = Vec::new();
    if let Some(cam) = &scene.camera {
        let mut node = trs(&cam.name, c_inv * cam.world)?;
        node["camera"] = json!(0);
        roots.push(nodes.len());
        nodes.push(node);
        cameras.push(camera(cam));
    }
    let mut lights = Vec::new();
    for l in &scene.lights {
        let mut node = trs(&l.name, c_inv * l.world)?;
        match punctual(l) {
            Some(light) => {
                node["extensions"] = json!({"KHR_lights_punctual": {"light": lights.len()}});
                lights.push(light);
            }
            None => {
                if let LightKind::Area {
                    shape,
                    size_x,
                    size_y,
                } = l.kind
                {
                    node["extras"] = json!({AREA_LIGHT_EXTRA: {
                        "shape": shape_name(shape), "size_x": size_x, "size_y": size_y,
                        "power_w": l.power_w, "color": l.color,
                    }});
                }
                warnings.push(format!(
                    "area light `{}` is written as an empty node with icefall's extras (glTF has no \
                     area lights; other tools see an empty)",
                    l.name
                ))
            }
        }
        roots.push(nodes.len());
        nodes.push(node);
    }

    let animations = animate(scene, animation, &gltf_index, &animated, &mut bin, &to_gltf)?;

    let mut root = json!({
        "asset": {"version": "2.0", "generator": concat!("icefall ", env!("CARGO_PKG_VERSION"))},
        "scene": 0,
        "scenes": [{"name": "Scene", "nodes": roots}],
        "nodes": nodes,
        "meshes": mesh_json,
        "materials": materials,
    });
    let mut used: Vec<&str> = material::extensions_used(&scene.materials);
    if !cameras.is_empty() {
        root["cameras"] = json!(cameras);
    }
    if !lights.is_empty() {
        root["extensions"] = json!({"KHR_lights_punctual": {"lights": lights}});
        used.push("KHR_lights_punctual");
    }
    if !animations.is_empty() {
        root["animations"] = json!(animations);
    }
    if !used.is_empty() {
        root["extensionsUsed"] = json!(used);
    }
    let (views, accessors, data) = bin.finish();
    root["bufferViews"] = json!(views);
    root["accessors"] = json!(accessors);
    root["buffers"] = json!([{"byteLength": data.len()}]);
    Ok((
        buffer::glb(&serde_json::to_vec(&root).expect("JSON values serialise"), &data),
        warnings,
    ))
}

/// The mesh `extras` key marking an analytic sphere (a bubble) written as its tessellation, with
/// its `radius`; `gltf_read` reads it back as the sphere.
pub const SPHERE_EXTRA: &str = "icefall_sphere";

/// The node `extras` key under which an area light is written (and read back by `gltf_read`).
pub const AREA_LIGHT_EXTRA: &str = "icefall_area_light";

fn shape_name(shape: AreaShape) -> &'static str {
    match shape {
        AreaShape::Square => "square",
        AreaShape::Rectangle => "rectangle",
        AreaShape::Disk => "disk",
        AreaShape::Ellipse => "ellipse",
    }
}

fn push_child(parent: &mut Value, child: usize) {
    match parent["children"].as_array_mut() {
        Some(c) => c.push(json!(child)),
        None => parent["children"] = json!([child]),
    }
}

/// A node with `m` written as translation, rotation, scale (checked to give `m` back).
fn trs(name: &str, m: DMat4) -> Result<Value, WriteError> {
    let (s, r, t) = decompose(m).ok_or_else(|| WriteError::NotTrs(name.to_string()))?;
    Ok(json!({
        "name": name,
        "translation": t.to_array(),
        "rotation": r.to_array(),
        "scale": s.to_array(),
    }))
}

/// Scale, rotation and translation of `m`, or `None` when T·R·S does not give `m` back (shear).
fn decompose(m: DMat4) -> Option<(DVec3, DQuat, DVec3)> {
    let (s, r, t) = m.to_scale_rotation_translation();
    let back = DMat4::from_scale_rotation_translation(s, r, t);
    let size = m.abs().to_cols_array().iter().fold(1.0f64, |a, &b| a.max(b));
    let ok = s.min_element().abs() > 1e-12 && m.abs_diff_eq(back, 1e-9 * size) && r.is_finite();
    ok.then_some((s, r.normalize(), t))
}

/// The camera's lens: glTF's vertical field of view from icefall's horizontal one.
fn camera(cam: &Camera) -> Value {
    let yfov = 2.0 * ((cam.xfov_deg.to_radians() / 2.0).tan() / cam.aspect_ratio).atan();
    json!({"name": cam.name, "type": "perspective", "perspective": {"yfov": yfov, "aspectRatio": cam.aspect_ratio, "znear": 0.01}})
}

/// A light in Blender's exporter units (the inverse of what `gltf_read` reads); `None` for an
/// area light.
fn punctual(l: &Light) -> Option<Value> {
    let candela = l.power_w / (4.0 * std::f64::consts::PI) * WATTS_TO_LUMENS;
    let mut v = match l.kind {
        LightKind::Point => json!({"type": "point", "intensity": candela}),
        LightKind::Sun => json!({"type": "directional", "intensity": l.power_w * WATTS_TO_LUMENS}),
        LightKind::Spot { angle_deg, blend } => {
            let outer = angle_deg.to_radians() / 2.0;
            json!({"type": "spot", "intensity": candela,
                   "spot": {"outerConeAngle": outer, "innerConeAngle": outer * (1.0 - blend)}})
        }
        LightKind::Area { .. } => return None,
    };
    v["name"] = json!(l.name);
    v["color"] = json!(l.color);
    Some(v)
}

/// One glTF animation: per animated node a translation and a rotation channel, LINEAR.
fn animate(
    scene: &Scene,
    animation: &Animation,
    gltf_index: &[usize],
    animated: &[bool],
    bin: &mut BinBuilder,
    to_gltf: &dyn Fn(DMat4) -> DMat4,
) -> Result<Vec<Value>, WriteError> {
    if animation.frames.len() < 2 || !animation.fps.is_finite() || animation.fps <= 0.0 {
        return Ok(Vec::new());
    }
    let times: Vec<f32> = (0..animation.frames.len())
        .map(|k| (k as f64 / animation.fps) as f32)
        .collect();
    let input = bin.scalar_accessor(&times);
    let mut samplers = Vec::new();
    let mut channels = Vec::new();
    for node in (0..scene.nodes.len()).filter(|&n| animated[n]) {
        let mut translations = Vec::with_capacity(times.len());
        let mut rotations: Vec<[f32; 4]> = Vec::with_capacity(times.len());
        for frame in &animation.frames {
            let delta = frame
                .iter()
                .find(|(n, _)| *n == node)
                .map_or(DMat4::IDENTITY, |(_, d)| *d);
            let m = to_gltf(delta * scene.nodes[node].world);
            let (_, mut r, t) =
                decompose(m).ok_or_else(|| WriteError::NotTrs(scene.nodes[node].name.clone()))?;
            // Keep consecutive quaternions in one hemisphere, so interpolation takes the short way.
            if let Some(prev) = rotations.last()
                && DQuat::from_array(prev.map(f64::from)).dot(r) < 0.0
            {
                r = -r;
            }
            translations.push(t.as_vec3().to_array());
            rotations.push(r.as_quat().to_array());
        }
        for (path, output) in [
            ("translation", bin.vec3_keys(&translations)),
            ("rotation", bin.vec4_accessor(&rotations)),
        ] {
            channels
                .push(json!({"sampler": samplers.len(), "target": {"node": gltf_index[node], "path": path}}));
            samplers.push(json!({"input": input, "output": output, "interpolation": "LINEAR"}));
        }
    }
    Ok(vec![
        json!({"name": "icefall", "samplers": samplers, "channels": channels}),
    ])
}
