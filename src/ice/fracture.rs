//! Voronoi pre-fracture: a closed mesh cut into the Voronoi cells of seed points inside it.
//!
//! The cell of seed sᵢ is the set of points nearer to sᵢ than to every other seed: the
//! intersection of the half-spaces (x − mᵢⱼ)·(sⱼ − sᵢ) < 0, with mᵢⱼ the midpoint of the two
//! seeds. Each piece is the input clipped by those half-spaces one after another
//! ([`clip_closed`]), nearest seeds first (they cut away the most, so later cuts have less to do).
//! Because neighbouring cells are cut by the same plane from opposite sides, the cells tile the
//! input: no gap, no overlap, volumes that add up to the input's.
//!
//! Convex and non-convex inputs are both supported, as long as the input is closed and not
//! self-intersecting: a non-convex input may give a cell in several disconnected parts (a cell
//! reaching across a notch), which stays one piece, as Blender's cell fracture does.

use glam::{DMat4, DVec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::IceError;
use super::clip::clip_closed;
use super::measure::volume_and_centroid;
use super::point_in_mesh::Solid;
use crate::scene::{Geometry, GeometryInstance, Node, Scene, Shape, TriMesh};

/// The Voronoi cells of `seeds` within closed `mesh`, one per seed, in seed order.
pub fn voronoi_cells(mesh: &TriMesh, seeds: &[DVec3]) -> Result<Vec<TriMesh>, IceError> {
    seeds
        .iter()
        .enumerate()
        .map(|(i, &si)| {
            let mut others: Vec<DVec3> = seeds
                .iter()
                .enumerate()
                .filter(|&(j, _)| j != i)
                .map(|(_, &s)| s)
                .collect();
            others.sort_by(|a, b| a.distance_squared(si).total_cmp(&b.distance_squared(si)));
            let mut cell = mesh.clone();
            for sj in others {
                let n = sj - si;
                cell = clip_closed(&cell, n, n.dot((si + sj) / 2.0), 0)?;
            }
            // Closed by construction; checked all the same, since a piece that is not closed
            // would silently break mass properties and rendering downstream.
            if !cell.triangles.is_empty() && !cell.is_closed() {
                return Err(IceError::Clip(format!("cell {} came out open", i + 1)));
            }
            Ok(cell)
        })
        .collect()
}

/// `count` seed points uniformly distributed inside `solid` (rejection sampling in its bounds),
/// no two closer than a millionth of its size (a bisector needs two distinct seeds).
pub fn seeds_inside(solid: &Solid, count: usize, rng: &mut ChaCha8Rng) -> Result<Vec<DVec3>, IceError> {
    let (lo, hi) = solid.bounds();
    let min_gap = 1e-6 * (hi - lo).length();
    let mut seeds: Vec<DVec3> = Vec::with_capacity(count);
    let max_draws = 1000 * count.max(1);
    for _ in 0..max_draws {
        if seeds.len() == count {
            break;
        }
        let p = DVec3::new(
            rng.random_range(lo.x..=hi.x),
            rng.random_range(lo.y..=hi.y),
            rng.random_range(lo.z..=hi.z),
        );
        if solid.contains(p) && seeds.iter().all(|s| s.distance(p) > min_gap) {
            seeds.push(p);
        }
    }
    if seeds.len() < count {
        return Err(IceError::BadArgument(format!(
            "could not place {count} seeds inside the mesh (it encloses almost no volume)"
        )));
    }
    Ok(seeds)
}

/// Replaces node `node` of `scene` (a closed mesh without children) by `pieces` Voronoi cells,
/// seeded by `seed`. Each cell becomes a root node `NAME_cell.001`, … whose origin is the cell's
/// centroid (its local transform a translation), with the node's material bindings. Caps (the
/// crack faces) take the material of the mesh's first primitive group.
pub fn fracture_node(scene: &Scene, node: usize, pieces: usize, seed: u64) -> Result<Scene, IceError> {
    if pieces == 0 {
        return Err(IceError::BadArgument("--pieces must be at least 1, got 0".into()));
    }
    let target = &scene.nodes[node];
    let Some(instance) = &target.instance else {
        return Err(IceError::NoTarget(format!(
            "node `{}` has no geometry to fracture",
            target.name
        )));
    };
    let geometry = &scene.geometries[instance.geometry];
    let Shape::Mesh(mesh) = &geometry.shape else {
        return Err(IceError::NoTarget(format!(
            "node `{}` is a sphere, not a mesh",
            target.name
        )));
    };
    if !mesh.is_closed() {
        return Err(IceError::OpenMesh {
            node: target.name.clone(),
            geometry: geometry.id.clone(),
        });
    }
    if scene.nodes.iter().any(|n| n.parent == Some(node)) {
        return Err(IceError::BadArgument(format!(
            "node `{}` has child nodes (bubbles?): fracture before adding bubbles",
            target.name
        )));
    }

    let world_mesh = transformed(mesh, &target.world);
    let solid = Solid::new(&world_mesh, &DMat4::IDENTITY);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let seeds = seeds_inside(&solid, pieces, &mut rng).map_err(|e| e.in_node(&target.name))?;
    let cells = voronoi_cells(&world_mesh, &seeds).map_err(|e| e.in_node(&target.name))?;

    let mut out = scene.clone();
    out.nodes = remove_node(&scene.nodes, node);
    for (k, cell) in cells.into_iter().enumerate() {
        if cell.triangles.is_empty() {
            continue;
        }
        let (_, centre) = volume_and_centroid(&cell);
        let mut local_mesh = cell;
        local_mesh.positions.iter_mut().for_each(|p| *p -= centre);
        out.geometries.push(Geometry {
            id: format!("{}_cell_{:03}", geometry.id, k + 1),
            name: format!("{}_cell.{:03}", geometry.name, k + 1),
            shape: Shape::Mesh(local_mesh),
        });
        let place = DMat4::from_translation(centre);
        out.nodes.push(Node {
            name: format!("{}_cell.{:03}", target.name, k + 1),
            id: format!("{}_cell_{:03}", target.id, k + 1),
            parent: None,
            local: place,
            world: place,
            instance: Some(GeometryInstance {
                geometry: out.geometries.len() - 1,
                materials: instance.materials.clone(),
            }),
        });
    }
    drop_unused_geometries(&mut out);
    Ok(out)
}

/// A copy of `mesh` with `transform` applied to its positions; a mirroring transform also flips
/// the triangles so that they keep facing out.
pub fn transformed(mesh: &TriMesh, transform: &DMat4) -> TriMesh {
    let mut m = mesh.clone();
    m.positions
        .iter_mut()
        .for_each(|p| *p = transform.transform_point3(*p));
    if transform.determinant() < 0.0 {
        m.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    }
    m
}

/// The node list without `removed` (which has no children), parent indices renumbered.
fn remove_node(nodes: &[Node], removed: usize) -> Vec<Node> {
    nodes
        .iter()
        .enumerate()
        .filter(|&(i, _)| i != removed)
        .map(|(_, n)| {
            let mut n = n.clone();
            n.parent = n.parent.map(|p| if p > removed { p - 1 } else { p });
            n
        })
        .collect()
}

/// Removes geometries no node instances, renumbering the instances.
fn drop_unused_geometries(scene: &mut Scene) {
    let mut used = vec![false; scene.geometries.len()];
    for n in &scene.nodes {
        if let Some(inst) = &n.instance {
            used[inst.geometry] = true;
        }
    }
    let mut new_index = vec![0; used.len()];
    let mut kept = 0;
    for (i, &u) in used.iter().enumerate() {
        new_index[i] = kept;
        kept += u as usize;
    }
    let mut i = 0;
    scene.geometries.retain(|_| {
        i += 1;
        used[i - 1]
    });
    for n in &mut scene.nodes {
        if let Some(inst) = &mut n.instance {
            inst.geometry = new_index[inst.geometry];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ice::measure::volume;
    use crate::ice::shapes::MeltingCube;
    use crate::scene::box_mesh;

    fn check_tiling(mesh: &TriMesh, pieces: usize, seed: u64) {
        let solid = Solid::new(mesh, &DMat4::IDENTITY);
        let seeds = seeds_inside(&solid, pieces, &mut ChaCha8Rng::seed_from_u64(seed)).unwrap();
        let cells = voronoi_cells(mesh, &seeds).unwrap();
        let total = volume(mesh);
        let mut sum = 0.0;
        for (k, c) in cells.iter().enumerate() {
            assert!(c.is_closed(), "cell {k} of {pieces} (seed {seed}) is open");
            let v = volume(c);
            assert!(v > 0.0, "cell {k}: volume {v}");
            // The cell contains its own seed.
            assert!(Solid::new(c, &DMat4::IDENTITY).contains(seeds[k]));
            sum += v;
        }
        assert!(
            ((sum - total) / total).abs() < 1e-9,
            "cells {sum} vs input {total}"
        );
    }

    #[test]
    fn voronoi_cells_of_a_box_tile_it() {
        let m = box_mesh(DVec3::new(-1.0, -0.5, 0.0), DVec3::new(1.0, 0.5, 0.7));
        for seed in 0..4 {
            check_tiling(&m, 12, seed);
        }
    }

    #[test]
    fn voronoi_cells_of_a_non_convex_melting_cube_tile_it() {
        let m = MeltingCube {
            melt: 1.0,
            resolution: 10,
            ..MeltingCube::default()
        }
        .mesh()
        .unwrap();
        check_tiling(&m, 8, 5);
    }
}
