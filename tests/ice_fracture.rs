//! Voronoi fracture of a scene node: cells closed, tiling the input exactly, seeded; bad input.

mod ice_support;

use glam::{DMat4, DVec3};
use ice_support::ice_node_scene;
use icefall::ice::IceError;
use icefall::ice::fracture::fracture_node;
use icefall::ice::measure::{volume, volume_and_centroid};
use icefall::ice::point_in_mesh::Solid;
use icefall::ice::shapes::MeltingCube;
use icefall::scene::box_mesh;
use icefall::scene::{Scene, Shape, TriMesh};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn scene_of(mesh: TriMesh, world: DMat4) -> Scene {
    ice_node_scene("Ice", mesh, world)
}

/// Checks that the cells of `out` are closed, placed at their centroids and tile the input node.
fn assert_tiles(input: &Scene, out: &Scene, pieces: usize) {
    let node = &input.nodes[0];
    let Shape::Mesh(mesh) = &input.geometries[0].shape else {
        unreachable!()
    };
    let input_volume = volume(mesh) * node.world.determinant().abs();
    let input_solid = Solid::new(mesh, &node.world);
    assert_eq!(out.nodes.len(), pieces);
    assert_eq!(out.geometries.len(), pieces, "the uncut geometry is dropped");
    let mut sum = 0.0;
    let mut cells = Vec::new();
    for (k, n) in out.nodes.iter().enumerate() {
        assert_eq!(n.name, format!("Ice_cell.{:03}", k + 1));
        let inst = n.instance.as_ref().unwrap();
        assert_eq!(inst.materials, vec![Some(0)]);
        let Shape::Mesh(cell) = &out.geometries[inst.geometry].shape else {
            panic!("cell {k} is not a mesh")
        };
        assert!(cell.is_closed(), "cell {k} is open");
        let (v, c) = volume_and_centroid(cell);
        assert!(v > 0.0);
        // The node's origin is the cell's centroid.
        assert!(
            c.length() < 1e-12 * (1.0 + n.world.w_axis.length()),
            "cell {k}: centroid {c}"
        );
        sum += v;
        cells.push(Solid::new(cell, &n.world));
    }
    assert!(
        ((sum - input_volume) / input_volume).abs() < 1e-9,
        "cells {sum} vs input {input_volume}"
    );
    // Points of the input are in exactly one cell; points outside are in none.
    let (lo, hi) = input_solid.bounds();
    let mut rng = ChaCha8Rng::seed_from_u64(99);
    for _ in 0..300 {
        let p = DVec3::new(
            rng.random_range(lo.x..hi.x),
            rng.random_range(lo.y..hi.y),
            rng.random_range(lo.z..hi.z),
        );
        let owners = cells.iter().filter(|s| s.contains(p)).count();
        assert_eq!(owners, input_solid.contains(p) as usize, "point {p}");
    }
}

#[test]
fn cells_of_a_placed_box_are_closed_and_tile_it() {
    let world = DMat4::from_translation(DVec3::new(10.0, -3.0, 2.0)) * DMat4::from_rotation_y(0.3);
    let input = scene_of(
        box_mesh(DVec3::new(-0.1, -0.2, -0.05), DVec3::new(0.1, 0.2, 0.05)),
        world,
    );
    for seed in [1, 2] {
        let out = fracture_node(&input, 0, 20, seed).unwrap();
        assert_tiles(&input, &out, 20);
    }
}

#[test]
fn cells_of_a_non_convex_melting_cube_tile_it() {
    let mesh = MeltingCube {
        melt: 1.0,
        resolution: 12,
        ..MeltingCube::default()
    }
    .mesh()
    .unwrap();
    let input = scene_of(mesh, DMat4::IDENTITY);
    let out = fracture_node(&input, 0, 10, 4).unwrap();
    assert_tiles(&input, &out, 10);
}

#[test]
fn one_piece_is_the_input_itself() {
    let input = scene_of(box_mesh(DVec3::ZERO, DVec3::ONE), DMat4::IDENTITY);
    let out = fracture_node(&input, 0, 1, 1).unwrap();
    assert_tiles(&input, &out, 1);
    assert!((out.nodes[0].world.w_axis.truncate() - DVec3::splat(0.5)).length() < 1e-15);
}

#[test]
fn fracture_is_seeded() {
    let input = scene_of(box_mesh(DVec3::ZERO, DVec3::ONE), DMat4::IDENTITY);
    assert_eq!(
        fracture_node(&input, 0, 6, 3).unwrap(),
        fracture_node(&input, 0, 6, 3).unwrap()
    );
    assert_ne!(
        fracture_node(&input, 0, 6, 3).unwrap(),
        fracture_node(&input, 0, 6, 4).unwrap()
    );
}

#[test]
fn zero_pieces_and_open_meshes_are_refused() {
    let input = scene_of(box_mesh(DVec3::ZERO, DVec3::ONE), DMat4::IDENTITY);
    assert!(matches!(
        fracture_node(&input, 0, 0, 1),
        Err(IceError::BadArgument(_))
    ));
    let mut open = box_mesh(DVec3::ZERO, DVec3::ONE);
    open.triangles.truncate(10);
    open.triangle_group.truncate(10);
    let err = fracture_node(&scene_of(open, DMat4::IDENTITY), 0, 4, 1).unwrap_err();
    assert!(matches!(err, IceError::OpenMesh { .. }), "{err}");
    assert!(err.to_string().contains("`Ice`"), "{err}");
}

#[test]
fn a_cut_grazing_a_vertex_of_the_flat_base_still_closes() {
    // Regression: one bisector of these cells runs across the melting cube's flat base within
    // rounding of a vertex; earcut then left a zero-area sliver out of the cap.
    let mesh = MeltingCube {
        size: 0.05,
        melt: 0.7,
        resolution: 11,
        seed: 27,
    }
    .mesh()
    .unwrap();
    let input = scene_of(mesh, DMat4::IDENTITY);
    let out = fracture_node(&input, 0, 29, 27).unwrap();
    assert_tiles(&input, &out, 29);
}

/// A sweep over shapes, resolutions, piece counts and seeds (about a minute in release):
/// `cargo test --release --test ice_fracture -- --ignored`.
#[test]
#[ignore]
fn sweep_of_melting_cubes_fractures_cleanly() {
    for s in 1..=200u64 {
        let cube = MeltingCube {
            size: 0.05,
            melt: (s % 11) as f64 / 10.0,
            resolution: 4 + (s % 30) as u32,
            seed: s,
        };
        let input = scene_of(cube.mesh().unwrap(), DMat4::IDENTITY);
        let pieces = 2 + (s % 40) as usize;
        let out =
            fracture_node(&input, 0, pieces, s).unwrap_or_else(|e| panic!("{cube:?}, {pieces} pieces: {e}"));
        assert_tiles(&input, &out, pieces);
    }
}
