//! The shipped scenes in fractures/ load with their material overrides, have a camera, a light
//! and walls, closed ice pieces, and bubbles inside the pieces they are children of.

use std::path::Path;

use glam::DVec3;
use icefall::ice::point_in_mesh::Solid;
use icefall::scene::{self, MaterialKind, Scene, Shape};

fn load(name: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("fractures").join(name);
    scene::load(&path, None).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn ior_of(scene: &Scene, material: &str) -> f64 {
    let m = scene
        .materials
        .iter()
        .find(|m| m.name == material)
        .unwrap_or_else(|| panic!("no `{material}`"));
    match m.kind {
        MaterialKind::Glass { ior, .. } | MaterialKind::RoughGlass { ior, .. } => ior,
        other => panic!("`{material}` is {other:?}, not glass"),
    }
}

/// Checks pieces and bubbles; returns (pieces, bubbles).
fn check(scene: &Scene, piece_prefix: &str) -> (usize, usize) {
    assert!(scene.camera.is_some() && !scene.lights.is_empty());
    let (mut pieces, mut bubbles) = (0, 0);
    for n in &scene.nodes {
        let Some(inst) = &n.instance else { continue };
        match &scene.geometries[inst.geometry].shape {
            Shape::Mesh(m) if n.name.starts_with(piece_prefix) => {
                assert!(m.is_closed(), "{} is open", n.name);
                pieces += 1;
            }
            Shape::Mesh(_) => {}
            Shape::Sphere { radius, .. } => {
                bubbles += 1;
                let parent = &scene.nodes[n.parent.expect("bubbles are children of pieces")];
                let Shape::Mesh(m) = &scene.geometries[parent.instance.as_ref().unwrap().geometry].shape
                else {
                    panic!()
                };
                let solid = Solid::new(m, &parent.world);
                let c = n.world.transform_point3(DVec3::ZERO);
                let r = radius * n.world.determinant().abs().cbrt();
                assert!(
                    solid.contains(c) && solid.distance_to_surface(c) >= r * (1.0 - 1e-9),
                    "{}",
                    n.name
                );
            }
        }
    }
    (pieces, bubbles)
}

#[test]
fn melting_cracked_is_a_cracked_melting_cube_with_bubbles() {
    let s = load("melting_cracked.dae");
    assert_eq!(check(&s, "MeltingCube_cell."), (12, 650));
    assert_eq!(ior_of(&s, "ice"), 1.31);
    assert_eq!(ior_of(&s, "air"), 1.0);
}

#[test]
fn cornell_ice_water_has_ice_cubes_on_water() {
    let s = load("cornell_ice_water.dae");
    assert_eq!(check(&s, "IceCube."), (3, 990));
    assert_eq!(ior_of(&s, "ice"), 1.31);
    assert_eq!(ior_of(&s, "water"), 1.33);
    assert_eq!(ior_of(&s, "air"), 1.0);
}

#[test]
fn cube_cracked_has_a_white_core_of_bubbles() {
    let s = load("cube_cracked.dae");
    let (pieces, bubbles) = check(&s, "ice_");
    assert_eq!((pieces, bubbles), (30, 800));
}
