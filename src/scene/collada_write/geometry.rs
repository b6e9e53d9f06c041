//! `<geometry>` elements and the `<instance_geometry>` that binds their materials.
//!
//! A mesh is one `<source>` of positions, one of flat normals (one per triangle, as Blender writes
//! for flat shading), and one `<triangles>` block per material group, in group order, whose
//! `material` symbol the instance binds to a `<material>`. An analytic sphere is an icosphere mesh
//! (what Blender shows) plus the CGL extra `<sphere><radius>` (what icefall reads).

use std::borrow::Cow;
use std::fmt::Write as _;
use std::io::{self, Write};

use glam::DVec3;

use super::ids::{GeometryIds, SceneIds};
use super::xml::{Xml, empty, ints, leaf, nums, open, push_num};
use crate::scene::icosphere;
use crate::scene::{Geometry, GeometryInstance, Node, Shape, TriMesh};

/// Subdivision level of a sphere's stand-in mesh (320 triangles).
const SPHERE_PROXY_LEVEL: u32 = 2;

/// The symbol of the one primitive block of a generated sphere proxy.
const SPHERE_SYMBOL: &str = "material";

pub fn write_geometry<W: Write>(w: &mut Xml<W>, g: &Geometry, ids: &GeometryIds) -> io::Result<()> {
    open(w, "geometry", &[("id", &ids.geometry), ("name", &g.name)], |w| {
        write_mesh(w, &written_mesh(g), ids)?;
        match &g.shape {
            Shape::Mesh(_) => Ok(()),
            Shape::Sphere { radius, .. } => open(w, "extra", &[], |w| {
                open(w, "technique", &[("profile", "CGL")], |w| {
                    open(w, "sphere", &[], |w| leaf(w, "radius", &[], &nums([*radius])))
                })
            }),
        }
    })
}

/// The mesh written for `g`: the mesh itself, or a sphere's proxy (an icosphere when it has none).
pub fn written_mesh(g: &Geometry) -> Cow<'_, TriMesh> {
    match &g.shape {
        Shape::Mesh(m) | Shape::Sphere { proxy: Some(m), .. } => Cow::Borrowed(m),
        Shape::Sphere { radius, proxy: None } => {
            let mut proxy = icosphere(*radius, SPHERE_PROXY_LEVEL);
            proxy.groups = vec![SPHERE_SYMBOL.to_string()];
            Cow::Owned(proxy)
        }
    }
}

/// The number of `<triangles>` blocks written for `mesh`: one per group, or one when triangles
/// carry no groups at all.
pub fn block_count(mesh: &TriMesh) -> usize {
    if mesh.groups.is_empty() && !mesh.triangles.is_empty() {
        1
    } else {
        mesh.groups.len()
    }
}

fn write_mesh<W: Write>(w: &mut Xml<W>, mesh: &TriMesh, ids: &GeometryIds) -> io::Result<()> {
    open(w, "mesh", &[], |w| {
        write_source(w, &ids.positions, mesh.positions.iter().copied())?;
        write_source(
            w,
            &ids.normals,
            mesh.triangles.iter().map(|t| flat_normal(mesh, t)),
        )?;
        open(w, "vertices", &[("id", &ids.vertices)], |w| {
            empty(
                w,
                "input",
                &[
                    ("semantic", "POSITION"),
                    ("source", &format!("#{}", ids.positions)),
                ],
            )
        })?;
        let blocks = block_count(mesh);
        // A triangle whose group is missing or out of range goes to the first block.
        let block_of = |t: usize| match mesh.triangle_group.get(t) {
            Some(&g) if (g as usize) < blocks => g as usize,
            _ => 0,
        };
        for (block, symbol) in ids.symbols.iter().enumerate().take(blocks) {
            let tris: Vec<usize> = (0..mesh.triangles.len())
                .filter(|&t| block_of(t) == block)
                .collect();
            let count = tris.len().to_string();
            let mut attrs = vec![("count", count.as_str())];
            if !symbol.is_empty() {
                attrs.insert(0, ("material", symbol.as_str()));
            }
            open(w, "triangles", &attrs, |w| {
                let vertex = format!("#{}", ids.vertices);
                let normal = format!("#{}", ids.normals);
                empty(
                    w,
                    "input",
                    &[("semantic", "VERTEX"), ("source", &vertex), ("offset", "0")],
                )?;
                empty(
                    w,
                    "input",
                    &[("semantic", "NORMAL"), ("source", &normal), ("offset", "1")],
                )?;
                if tris.is_empty() {
                    return Ok(());
                }
                // Each corner: position index, then the triangle's normal index.
                let p = ints(tris.iter().flat_map(|&t| {
                    let [a, b, c] = mesh.triangles[t];
                    let n = t as u32;
                    [a, n, b, n, c, n]
                }));
                leaf(w, "p", &[], &p)
            })?;
        }
        Ok(())
    })
}

/// A `<source>` of xyz triples with its `<float_array>` and accessor.
fn write_source<W: Write, I>(w: &mut Xml<W>, id: &str, points: I) -> io::Result<()>
where
    I: Iterator<Item = DVec3>,
{
    let mut text = String::new();
    let mut n = 0usize;
    for p in points {
        for v in p.to_array() {
            if n > 0 {
                text.push(' ');
            }
            push_num(&mut text, v);
            n += 1;
        }
    }
    let array_id = format!("{id}-array");
    let mut count = String::new();
    let _ = write!(count, "{n}");
    open(w, "source", &[("id", id)], |w| {
        leaf(w, "float_array", &[("id", &array_id), ("count", &count)], &text)?;
        open(w, "technique_common", &[], |w| {
            let points = (n / 3).to_string();
            open(
                w,
                "accessor",
                &[
                    ("source", &format!("#{array_id}")),
                    ("count", &points),
                    ("stride", "3"),
                ],
                |w| {
                    for axis in ["X", "Y", "Z"] {
                        empty(w, "param", &[("name", axis), ("type", "float")])?;
                    }
                    Ok(())
                },
            )
        })
    })
}

/// The unit normal of a triangle by the right-hand rule (zero for a degenerate one or for
/// indices outside the positions, which the writer passes through unchanged).
fn flat_normal(mesh: &TriMesh, t: &[u32; 3]) -> DVec3 {
    let p = |i: u32| mesh.positions.get(i as usize).copied();
    match (p(t[0]), p(t[1]), p(t[2])) {
        (Some(a), Some(b), Some(c)) => (b - a).cross(c - a).normalize_or_zero(),
        _ => DVec3::ZERO,
    }
}

/// `<instance_geometry>` with one `<instance_material>` per bound primitive block.
pub fn write_instance<W: Write>(
    w: &mut Xml<W>,
    ids: &SceneIds,
    node: &Node,
    inst: &GeometryInstance,
) -> io::Result<()> {
    let Some(gid) = ids.geometries.get(inst.geometry) else {
        // An instance of a geometry the scene does not hold cannot be written as a valid
        // reference; the node is kept (as an empty) with its transform.
        return Ok(());
    };
    let bindings: Vec<(&str, &str)> = inst
        .materials
        .iter()
        .zip(&gid.symbols)
        .filter_map(|(m, s)| {
            let m = (*m)?;
            Some((s.as_str(), ids.materials.get(m)?.material.as_str()))
        })
        .collect();
    let url = format!("#{}", gid.geometry);
    open(
        w,
        "instance_geometry",
        &[("url", &url), ("name", &node.name)],
        |w| {
            if bindings.is_empty() {
                return Ok(());
            }
            open(w, "bind_material", &[], |w| {
                open(w, "technique_common", &[], |w| {
                    for (symbol, material) in &bindings {
                        empty(
                            w,
                            "instance_material",
                            &[("symbol", symbol), ("target", &format!("#{material}"))],
                        )?;
                    }
                    Ok(())
                })
            })
        },
    )
}
