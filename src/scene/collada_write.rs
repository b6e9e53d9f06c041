//! COLLADA 1.4.1 writer in Blender's own dialect (issue 2).
//!
//! The file looks like a Blender 4.5 export: `Z_UP`, metres, one `<matrix sid="transform">` per
//! node (row-major), `<triangles>` with positions and flat normals, one primitive block per
//! material group bound through `<instance_material>`, Blender's light `<extra>`, and a camera
//! with `xfov` and `aspect_ratio`. What COLLADA cannot say is added as the course renderer's
//! `CGL` extras, so icefall reads it back exactly:
//!
//! - glass, rough glass, mirror, conductor and emitter materials: a `<lambert>` (what Blender
//!   imports) plus `<effect><extra><technique profile="CGL">` with `<glass>`, `<mirror>`,
//!   `<microfacet>` or `<emission>` (see `collada_write/material.rs` for the exact children);
//! - analytic spheres: an icosphere `<mesh>` (for Blender) plus
//!   `<geometry><extra><technique profile="CGL"><sphere><radius>`.
//!
//! Numbers are written with Rust's shortest round-trip formatting, so reading a written file
//! gives back the same f64 values. Lights and the camera become nodes of their own at the top
//! level of the visual scene, at their world transforms.
//!
//! CONTRACT: `write_string(&Scene) -> String`, `write_file(&Scene, &Path) -> io::Result<()>`
//! (atomic, via `crate::output`).

mod geometry;
mod hosts;
mod ids;
mod material;
mod xml;

use std::io::{self, Write};
use std::path::Path;

use glam::DMat4;

use super::collada_read::lights::blender_area_shape;
use super::{Camera, Light, LightKind, Scene};
use hosts::Hosts;
use ids::SceneIds;
use xml::{Xml, empty, leaf, nums, open};

/// The whole scene as COLLADA text.
pub fn write_string(scene: &Scene) -> String {
    let mut bytes = Vec::new();
    write_to(scene, &mut bytes).expect("writing into a Vec<u8> cannot fail");
    String::from_utf8(bytes).expect("the writer only emits UTF-8")
}

/// Writes the scene to `path` atomically (temporary file + rename).
pub fn write_file(scene: &Scene, path: &Path) -> io::Result<()> {
    crate::output::write_atomic_with(path, |w| write_to(scene, w))
}

/// Streams the document into `out`.
pub fn write_to<W: Write>(scene: &Scene, out: W) -> io::Result<()> {
    let ids = SceneIds::new(scene);
    let hosts = Hosts::new(scene);
    let mut w = quick_xml::Writer::new_with_indent(out, b' ', 2);
    w.get_mut()
        .write_all(b"<?xml version=\"1.0\" encoding=\"utf-8\"?>\n")?;
    open(
        &mut w,
        "COLLADA",
        &[
            ("xmlns", "http://www.collada.org/2005/11/COLLADASchema"),
            ("version", "1.4.1"),
        ],
        |w| {
            write_asset(w)?;
            if let Some(camera) = &scene.camera {
                open(w, "library_cameras", &[], |w| {
                    write_camera(w, camera, &ids.camera)
                })?;
            }
            if !scene.lights.is_empty() {
                open(w, "library_lights", &[], |w| {
                    for (i, (light, id)) in scene.lights.iter().zip(&ids.lights).enumerate() {
                        // Blender's sizes are before the node's scale; the scene's include it.
                        let frame = hosts.light[i].map_or(&light.world, |n| &scene.nodes[n].world);
                        write_light(w, light, &id.resource, axis_scales(frame))?;
                    }
                    Ok(())
                })?;
            }
            if !scene.materials.is_empty() {
                open(w, "library_effects", &[], |w| {
                    for (m, id) in scene.materials.iter().zip(&ids.materials) {
                        material::write_effect(w, m, &id.effect)?;
                    }
                    Ok(())
                })?;
                open(w, "library_materials", &[], |w| {
                    for (m, id) in scene.materials.iter().zip(&ids.materials) {
                        material::write_material(w, m, id)?;
                    }
                    Ok(())
                })?;
            }
            if !scene.geometries.is_empty() {
                open(w, "library_geometries", &[], |w| {
                    for (g, id) in scene.geometries.iter().zip(&ids.geometries) {
                        geometry::write_geometry(w, g, id)?;
                    }
                    Ok(())
                })?;
            }
            open(w, "library_visual_scenes", &[], |w| {
                open(w, "visual_scene", &[("id", "Scene"), ("name", "Scene")], |w| {
                    write_visual_scene(w, scene, &ids, &hosts)
                })
            })?;
            open(w, "scene", &[], |w| {
                empty(w, "instance_visual_scene", &[("url", "#Scene")])
            })
        },
    )?;
    w.get_mut().write_all(b"\n")
}

fn write_asset<W: Write>(w: &mut Xml<W>) -> io::Result<()> {
    open(w, "asset", &[], |w| {
        open(w, "contributor", &[], |w| {
            leaf(
                w,
                "authoring_tool",
                &[],
                concat!("icefall ", env!("CARGO_PKG_VERSION")),
            )
        })?;
        empty(w, "unit", &[("name", "meter"), ("meter", "1")])?;
        leaf(w, "up_axis", &[], "Z_UP")
    })
}

/// Blender writes the field of view and the aspect ratio; it looks down local −Z with +Y up.
fn write_camera<W: Write>(w: &mut Xml<W>, camera: &Camera, id: &ids::Pair) -> io::Result<()> {
    open(
        w,
        "camera",
        &[("id", &id.resource), ("name", &camera.name)],
        |w| {
            open(w, "optics", &[], |w| {
                open(w, "technique_common", &[], |w| {
                    open(w, "perspective", &[], |w| {
                        leaf(w, "xfov", &[("sid", "xfov")], &nums([camera.xfov_deg]))?;
                        leaf(w, "aspect_ratio", &[], &nums([camera.aspect_ratio]))?;
                        leaf(w, "znear", &[("sid", "znear")], "0.1")?;
                        leaf(w, "zfar", &[("sid", "zfar")], "1000")
                    })
                })
            })
        },
    )
}

/// Blender's light: a `<technique_common>` COLLADA can read (an area light is exported as a
/// `<point>`, as Blender does) plus the `blender` extra that carries the type, the power in
/// watts (`energy`), the colour and the area light's shape and sizes.
fn write_light<W: Write>(w: &mut Xml<W>, light: &Light, id: &str, (sx, sy): (f64, f64)) -> io::Result<()> {
    let [r, g, b] = light.color;
    let p = light.power_w;
    let coloured_power = nums([p * r, p * g, p * b]);
    // Blender's type codes: 0 point, 1 sun, 2 spot, 4 area.
    let (blender_type, common) = match light.kind {
        LightKind::Point | LightKind::Area { .. } => (
            if matches!(light.kind, LightKind::Point) {
                0
            } else {
                4
            },
            "point",
        ),
        LightKind::Sun => (1, "directional"),
        LightKind::Spot { .. } => (2, "spot"),
    };
    open(w, "light", &[("id", id), ("name", &light.name)], |w| {
        open(w, "technique_common", &[], |w| {
            open(w, common, &[], |w| {
                leaf(w, "color", &[("sid", "color")], &coloured_power)?;
                if common != "directional" {
                    leaf(w, "constant_attenuation", &[], "1")?;
                    leaf(w, "linear_attenuation", &[], "0")?;
                    leaf(w, "quadratic_attenuation", &[], "0")?;
                }
                if let LightKind::Spot { angle_deg, .. } = light.kind {
                    leaf(
                        w,
                        "falloff_angle",
                        &[("sid", "fall_off_angle")],
                        &nums([angle_deg]),
                    )?;
                    leaf(w, "falloff_exponent", &[("sid", "fall_off_exponent")], "0")?;
                }
                Ok(())
            })
        })?;
        open(w, "extra", &[], |w| {
            open(w, "technique", &[("profile", "blender")], |w| {
                let f = [("type", "float")];
                leaf(
                    w,
                    "type",
                    &[("sid", "type"), ("type", "int")],
                    &blender_type.to_string(),
                )?;
                leaf(w, "red", &[("sid", "red"), f[0]], &nums([r]))?;
                leaf(w, "green", &[("sid", "green"), f[0]], &nums([g]))?;
                leaf(w, "blue", &[("sid", "blue"), f[0]], &nums([b]))?;
                leaf(w, "energy", &[("sid", "blender_energy"), f[0]], &nums([p]))?;
                match light.kind {
                    LightKind::Spot { angle_deg, blend } => {
                        leaf(w, "spotsize", &[("sid", "spotsize"), f[0]], &nums([angle_deg]))?;
                        leaf(w, "spotblend", &[("sid", "spotblend"), f[0]], &nums([blend]))?;
                    }
                    LightKind::Area {
                        shape,
                        size_x,
                        size_y,
                    } => {
                        let code = blender_area_shape(shape).to_string();
                        leaf(w, "area_shape", &[("sid", "area_shape"), ("type", "int")], &code)?;
                        leaf(
                            w,
                            "area_size",
                            &[("sid", "area_size"), f[0]],
                            &nums([size_x / sx]),
                        )?;
                        leaf(
                            w,
                            "area_sizey",
                            &[("sid", "area_sizey"), f[0]],
                            &nums([size_y / sy]),
                        )?;
                    }
                    LightKind::Point | LightKind::Sun => {}
                }
                Ok(())
            })
        })
    })
}

/// Lengths of the transform's local x and y axes (1 where an axis has collapsed, so a size is
/// never divided by zero).
fn axis_scales(m: &DMat4) -> (f64, f64) {
    let len = |v: glam::DVec4| {
        let l = v.truncate().length();
        if l > 0.0 && l.is_finite() { l } else { 1.0 }
    };
    (len(m.x_axis), len(m.y_axis))
}

/// The node tree, nested as in the scene (children inside their parent); lights and the camera
/// inside the nodes they were read from, else in nodes of their own at the top level.
fn write_visual_scene<W: Write>(
    w: &mut Xml<W>,
    scene: &Scene,
    ids: &SceneIds,
    hosts: &Hosts,
) -> io::Result<()> {
    let mut children: Vec<Vec<usize>> = vec![Vec::new(); scene.nodes.len()];
    let mut roots = Vec::new();
    for (i, node) in scene.nodes.iter().enumerate() {
        match node.parent {
            Some(p) if p < i => children[p].push(i),
            // A parent index that does not come first would break the scene's own invariant;
            // write such a node at the top level rather than lose it.
            _ => roots.push(i),
        }
    }
    let tree = Tree {
        scene,
        ids,
        hosts,
        children,
    };
    for &root in &roots {
        tree.write_node(w, root)?;
    }
    for (i, (light, id)) in scene.lights.iter().zip(&ids.lights).enumerate() {
        if hosts.light[i].is_some() {
            continue;
        }
        open(
            w,
            "node",
            &[("id", &id.node), ("name", &light.name), ("type", "NODE")],
            |w| {
                write_matrix(w, &light.world)?;
                empty(w, "instance_light", &[("url", &format!("#{}", id.resource))])
            },
        )?;
    }
    if let (Some(camera), None) = (&scene.camera, hosts.camera) {
        let id = &ids.camera;
        open(
            w,
            "node",
            &[("id", &id.node), ("name", &camera.name), ("type", "NODE")],
            |w| {
                write_matrix(w, &camera.world)?;
                empty(w, "instance_camera", &[("url", &format!("#{}", id.resource))])
            },
        )?;
    }
    Ok(())
}

struct Tree<'a> {
    scene: &'a Scene,
    ids: &'a SceneIds,
    hosts: &'a Hosts,
    children: Vec<Vec<usize>>,
}

impl Tree<'_> {
    /// A `<node>`: its matrix, then (in the schema's order) the camera, geometry and lights it
    /// instances, then its children.
    fn write_node<W: Write>(&self, w: &mut Xml<W>, index: usize) -> io::Result<()> {
        let node = &self.scene.nodes[index];
        let attrs = [
            ("id", self.ids.nodes[index].as_str()),
            ("name", &node.name),
            ("type", "NODE"),
        ];
        open(w, "node", &attrs, |w| {
            write_matrix(w, &node.local)?;
            if self.hosts.camera == Some(index) {
                empty(
                    w,
                    "instance_camera",
                    &[("url", &format!("#{}", self.ids.camera.resource))],
                )?;
            }
            if let Some(inst) = &node.instance {
                geometry::write_instance(w, self.ids, node, inst)?;
            }
            for (light, _) in self
                .hosts
                .light
                .iter()
                .enumerate()
                .filter(|(_, h)| **h == Some(index))
            {
                empty(
                    w,
                    "instance_light",
                    &[("url", &format!("#{}", self.ids.lights[light].resource))],
                )?;
            }
            for &child in &self.children[index] {
                self.write_node(w, child)?;
            }
            Ok(())
        })
    }
}

/// `<matrix sid="transform">`: 16 numbers, row-major (glam stores columns, so transpose).
fn write_matrix<W: Write>(w: &mut Xml<W>, m: &DMat4) -> io::Result<()> {
    leaf(
        w,
        "matrix",
        &[("sid", "transform")],
        &nums(m.transpose().to_cols_array()),
    )
}
