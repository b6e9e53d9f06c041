//! `<geometry>`: a `<mesh>` of `<triangles>`, `<polylist>`, `<polygons>`, `<tristrips>` or
//! `<trifans>` blocks (n-gons are fan-triangulated, `<lines>` are skipped), or the course
//! renderer's analytic `<sphere>`.
//!
//! Only positions are kept. Every input of a block shares one `<p>`: a vertex is `stride` = (largest
//! `offset` + 1) indices, and the `VERTEX` input's index is the position index, so triangles that
//! share a corner share the position and a closed mesh stays closed. Every index is checked against
//! the size of the source it points into, and every declared count against the data, before use.

use std::collections::HashMap;

use roxmltree::{Node, NodeId};

use super::basis::Basis;
use super::xml::{Doc, Result, child, children, course_technique, quote};
use crate::scene::{Geometry, Shape, TriMesh};

/// Inputs may sit at offsets up to this (real files use 0..4).
const MAX_OFFSET: u64 = 255;

pub(super) fn read_geometry(doc: &Doc, geometry: Node, basis: &Basis) -> Result<Geometry> {
    let id = geometry.attribute("id").unwrap_or("").to_string();
    let name = geometry.attribute("name").unwrap_or(&id).to_string();
    let mesh = child(geometry, "mesh")
        .map(|m| read_mesh(doc, m, basis))
        .transpose()?;
    let sphere = course_technique(geometry)
        .or_else(|| child(geometry, "mesh").and_then(course_technique))
        .and_then(|t| child(t, "sphere"));
    let shape = match (sphere, mesh) {
        (Some(sphere), proxy) => {
            let radius_node = doc.require(sphere, "radius")?;
            let radius = doc.float(radius_node)?;
            if radius <= 0.0 || !(radius * basis.meter).is_finite() {
                return Err(doc.error(
                    radius_node,
                    format!("sphere radius {radius} is not a positive size"),
                ));
            }
            Shape::Sphere {
                radius: radius * basis.meter,
                proxy,
            }
        }
        (None, Some(mesh)) => Shape::Mesh(mesh),
        (None, None) => {
            return Err(doc.error(
                geometry,
                "has neither a <mesh> nor a CGL <sphere> (convex_mesh, spline and brep are not supported)",
            ));
        }
    };
    Ok(Geometry { id, name, shape })
}

/// One `<input>` of a primitive block: where its index sits in a vertex, and how many elements
/// the source it indexes has.
struct Input {
    offset: usize,
    len: usize,
}

fn read_mesh(doc: &Doc, mesh: Node, basis: &Basis) -> Result<TriMesh> {
    let vertices = doc.require(mesh, "vertices")?;
    let position_input = children(vertices, "input")
        .find(|i| i.attribute("semantic") == Some("POSITION"))
        .ok_or_else(|| doc.error(vertices, "has no <input semantic=\"POSITION\">"))?;
    let position_source = doc.resolve(position_input, "source", "source")?;
    let (values, stride) = read_source(doc, position_source)?;
    if stride < 3 {
        return Err(doc.error(
            position_source,
            format!("positions need 3 numbers each, accessor stride is {stride}"),
        ));
    }
    let positions = values
        .chunks_exact(stride)
        .map(|c| basis.point(glam::DVec3::new(c[0], c[1], c[2])))
        .collect::<Vec<_>>();
    if !positions.iter().all(|p| p.is_finite()) {
        return Err(doc.error(position_source, "positions overflow when converted to metres"));
    }

    let mut out = TriMesh {
        positions,
        ..TriMesh::default()
    };
    let mut source_sizes: HashMap<NodeId, usize> = HashMap::new();
    source_sizes.insert(vertices.id(), out.positions.len());
    for block in mesh.children().filter(|c| c.is_element()) {
        let kind = block.tag_name().name();
        if !matches!(
            kind,
            "triangles" | "polylist" | "polygons" | "tristrips" | "trifans"
        ) {
            // <source>, <vertices>, <lines>, <linestrips>, <extra>: nothing to triangulate.
            continue;
        }
        let group = out.groups.len() as u32;
        out.groups
            .push(block.attribute("material").unwrap_or("").to_string());
        let (inputs, stride, vertex_offset) = read_inputs(doc, block, vertices, &mut source_sizes)?;
        let mut polygon = Vec::new();
        for run in runs_of(doc, block, stride)? {
            let mut start = 0;
            for &size in &run.sizes {
                polygon.clear();
                for vertex in run.indices[start..start + size * stride].chunks_exact(stride) {
                    for input in &inputs {
                        let i = vertex[input.offset] as usize;
                        if i >= input.len {
                            return Err(doc.error(
                                run.p,
                                format!(
                                    "index {i} at offset {} is out of range (its source has {})",
                                    input.offset, input.len
                                ),
                            ));
                        }
                    }
                    polygon.push(vertex[vertex_offset]);
                }
                start += size * stride;
                match kind {
                    "tristrips" => strip_triangles(&polygon, &mut out.triangles),
                    _ => fan_triangles(&polygon, &mut out.triangles),
                }
            }
        }
        out.triangle_group.resize(out.triangles.len(), group);
    }
    Ok(out)
}

/// The inputs of a block, its index stride and the offset of its `VERTEX` input.
fn read_inputs(
    doc: &Doc,
    block: Node,
    vertices: Node,
    source_sizes: &mut HashMap<NodeId, usize>,
) -> Result<(Vec<Input>, usize, usize)> {
    let mut inputs = Vec::new();
    let mut vertex_offset = None;
    for input in children(block, "input") {
        let offset = doc
            .uint_attr(input, "offset")?
            .ok_or_else(|| doc.error(input, "missing attribute offset"))?;
        if offset > MAX_OFFSET {
            return Err(doc.error(input, format!("offset {offset} is implausibly large")));
        }
        let semantic = doc.attr(input, "semantic")?;
        let source = if semantic == "VERTEX" {
            let v = doc.resolve(input, "source", "vertices")?;
            if v != vertices {
                return Err(doc.error(input, "VERTEX refers to the <vertices> of another mesh"));
            }
            vertex_offset = Some(offset as usize);
            v
        } else {
            doc.resolve(input, "source", "source")?
        };
        let len = match source_sizes.get(&source.id()) {
            Some(&n) => n,
            None => {
                let (values, stride) = read_source(doc, source)?;
                let n = values.len() / stride.max(1);
                source_sizes.insert(source.id(), n);
                n
            }
        };
        inputs.push(Input {
            offset: offset as usize,
            len,
        });
    }
    let vertex_offset =
        vertex_offset.ok_or_else(|| doc.error(block, "has no <input semantic=\"VERTEX\">"))?;
    let stride = inputs.iter().map(|i| i.offset).max().unwrap_or(0) + 1;
    Ok((inputs, stride, vertex_offset))
}

/// A `<source>`'s accessed values: `count` elements of `stride` numbers each (taken from the
/// `<float_array>` at the accessor's `offset`), and the stride.
fn read_source(doc: &Doc, source: Node) -> Result<(Vec<f64>, usize)> {
    let accessor = doc.require(doc.require(source, "technique_common")?, "accessor")?;
    let array = doc.resolve(accessor, "source", "float_array")?;
    let values = doc.floats(array)?;
    if let Some(count) = doc.uint_attr(array, "count")?
        && count != values.len() as u64
    {
        return Err(doc.error(
            array,
            format!("count=\"{count}\" but it holds {} numbers", values.len()),
        ));
    }
    let count = doc
        .uint_attr(accessor, "count")?
        .ok_or_else(|| doc.error(accessor, "missing attribute count"))?;
    let stride = doc.uint_attr(accessor, "stride")?.unwrap_or(1);
    let offset = doc.uint_attr(accessor, "offset")?.unwrap_or(0);
    if stride == 0 {
        return Err(doc.error(accessor, "stride=\"0\""));
    }
    // count·stride + offset must fit in the array; checked without overflow.
    let needed = count.checked_mul(stride).and_then(|n| n.checked_add(offset));
    match needed {
        Some(n) if n <= values.len() as u64 => {}
        _ => {
            return Err(doc.error(
                accessor,
                format!(
                    "count=\"{count}\" stride=\"{stride}\" offset=\"{offset}\" needs more than the {} numbers of {}",
                    values.len(),
                    quote(array.attribute("id").unwrap_or(""))
                ),
            ));
        }
    }
    let (count, stride, offset) = (count as usize, stride as usize, offset as usize);
    Ok((values[offset..offset + count * stride].to_vec(), stride))
}

/// The indices of one `<p>` and how many vertices (of `stride` indices each) each of its
/// polygons, strips or fans has, in order.
struct Run<'a, 'input> {
    p: Node<'a, 'input>,
    indices: Vec<u32>,
    sizes: Vec<usize>,
}

/// The `<p>` runs of a block, with every count checked against the data.
fn runs_of<'a, 'input>(
    doc: &Doc<'a, 'input>,
    block: Node<'a, 'input>,
    stride: usize,
) -> Result<Vec<Run<'a, 'input>>> {
    let count = doc.uint_attr(block, "count")?;
    match block.tag_name().name() {
        // One <p> by the schema; several are read as one list.
        "triangles" => {
            let mut runs = Vec::new();
            let mut triangles = 0;
            for p in children(block, "p") {
                let indices = doc.uints(p)?;
                if indices.len() % (3 * stride) != 0 {
                    return Err(doc.error(
                        p,
                        format!(
                            "{} indices are not whole triangles of 3 × {stride} indices",
                            indices.len()
                        ),
                    ));
                }
                let n = indices.len() / (3 * stride);
                triangles += n;
                runs.push(Run {
                    p,
                    indices,
                    sizes: vec![3; n],
                });
            }
            if let Some(count) = count.filter(|&c| c != triangles as u64) {
                return Err(doc.error(
                    block,
                    format!("count=\"{count}\" but <p> holds {triangles} triangles"),
                ));
            }
            Ok(runs)
        }
        "polylist" => {
            let vcount_node = doc.require(block, "vcount")?;
            let vcount = doc.uints(vcount_node)?;
            if let Some(count) = count.filter(|&c| c != vcount.len() as u64) {
                return Err(doc.error(
                    block,
                    format!("count=\"{count}\" but <vcount> lists {} polygons", vcount.len()),
                ));
            }
            if let Some(n) = vcount.iter().find(|&&n| n < 3) {
                return Err(doc.error(vcount_node, format!("a polygon with {n} vertices")));
            }
            let p = doc.require(block, "p")?;
            let indices = doc.uints(p)?;
            let total = vcount
                .iter()
                .try_fold(0u64, |sum, &n| sum.checked_add(n as u64))
                .unwrap_or(u64::MAX);
            if total.checked_mul(stride as u64) != Some(indices.len() as u64) {
                return Err(doc.error(
                    p,
                    format!(
                        "<vcount> adds up to {total} vertices of {stride} indices, but <p> holds {} indices",
                        indices.len()
                    ),
                ));
            }
            Ok(vec![Run {
                p,
                indices,
                sizes: vcount.iter().map(|&n| n as usize).collect(),
            }])
        }
        // <polygons>, <tristrips>, <trifans>: one <p> per polygon, strip or fan.
        kind => {
            if let Some(ph) = child(block, "ph") {
                return Err(doc.error(ph, "polygons with holes are not supported"));
            }
            let mut out = Vec::new();
            for p in children(block, "p") {
                let indices = doc.uints(p)?;
                if indices.len() % stride != 0 || indices.len() < 3 * stride {
                    return Err(doc.error(
                        p,
                        format!(
                            "{} indices are not 3 or more vertices of {stride} indices",
                            indices.len()
                        ),
                    ));
                }
                let sizes = vec![indices.len() / stride];
                out.push(Run { p, indices, sizes });
            }
            if let Some(count) = count.filter(|&c| c != out.len() as u64) {
                return Err(doc.error(
                    block,
                    format!("count=\"{count}\" but this <{kind}> has {} <p>", out.len()),
                ));
            }
            Ok(out)
        }
    }
}

/// A convex polygon (v0, v1, …, vn) as the fan (v0, vi, vi+1).
fn fan_triangles(polygon: &[u32], out: &mut Vec<[u32; 3]>) {
    for i in 1..polygon.len().saturating_sub(1) {
        out.push([polygon[0], polygon[i], polygon[i + 1]]);
    }
}

/// A triangle strip: every other triangle flips its winding back to the first one's.
fn strip_triangles(strip: &[u32], out: &mut Vec<[u32; 3]>) {
    for i in 0..strip.len().saturating_sub(2) {
        let (a, b, c) = (strip[i], strip[i + 1], strip[i + 2]);
        out.push(if i % 2 == 0 { [a, b, c] } else { [b, a, c] });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fan_of_a_pentagon_is_three_triangles_around_the_first_vertex() {
        let mut out = Vec::new();
        fan_triangles(&[4, 5, 6, 7, 8], &mut out);
        assert_eq!(out, vec![[4, 5, 6], [4, 6, 7], [4, 7, 8]]);
    }

    #[test]
    fn strip_keeps_the_winding_of_its_first_triangle() {
        let mut out = Vec::new();
        strip_triangles(&[0, 1, 2, 3], &mut out);
        assert_eq!(out, vec![[0, 1, 2], [2, 1, 3]]);
    }
}
