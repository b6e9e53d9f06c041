//! One scene, two formats: Blender 4.5's COLLADA (with a materials file for the glass it loses)
//! and Blender 5.2's glTF (no materials file; its area light replaced by an emissive panel of the
//! same radiance, or given back by a `[lights.NAME]` table) render the same.
//!
//! The fixtures are written by real Blender from one scene description
//! (tools/make_same_scene_dae.py, tools/make_same_scene_gltf.py). "The same" is judged on 16 × 16
//! pixel blocks: the difference of two renders' block means against the noise of a block mean,
//! measured from two renders of the COLLADA scene with different seeds (their per-pixel difference
//! has no image in it, only twice the per-pixel variance). The same comparison is shown to fail
//! for the mistakes a reader can make: a wrong IOR, a light power left in candela, geometry left
//! Y up.

use std::path::{Path, PathBuf};

use glam::{DMat4, DVec3};
use icefall::render::{Film, RenderSettings, Renderer};
use icefall::scene::{
    Geometry, GeometryInstance, LightKind, Material, MaterialKind, Node, Scene, Shape, TriMesh,
};

const SIZE: u32 = 64;
const BLOCK: u32 = 16;
/// A block passes when its mean differs by less than this many standard errors of a difference.
const Z: f64 = 5.0;
/// Fireflies (caustics of the small bright panel through rough glass) make block means heavy
/// tailed, and a noise estimate from two renders misses them. Both scenes are clamped alike
/// (the same light paths carry the same radiance in both), so the clamp biases neither.
const CLAMP: f32 = 2.0;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/same_scene")
        .join(name)
}

fn load(name: &str) -> Scene {
    // Overrides from NAME.materials.toml beside the file, as the CLI reads them.
    icefall::scene::load(&fixture(name), None).unwrap_or_else(|e| panic!("{name}: {e}"))
}

fn render(scene: &Scene, seed: u64) -> Film {
    let settings = RenderSettings {
        width: SIZE,
        height: SIZE,
        spp: 96,
        max_depth: 8,
        seed,
        clamp_indirect: Some(CLAMP),
        threads: None,
        // The area light and the panel are both seen by camera rays (the panel is a mesh).
        show_lamps: true,
        caustic_paths: 0.0,
        caustic_guide: true,
    };
    Renderer::new(scene).expect("renderer").render(&settings, &|_| {})
}

/// Per block and channel: the mean.
struct Blocks {
    means: Vec<[f64; 3]>,
}

fn blocks(film: &Film) -> Blocks {
    let n = SIZE / BLOCK;
    let mut means = vec![[0.0; 3]; (n * n) as usize];
    for y in 0..SIZE {
        for x in 0..SIZE {
            let p = film.pixels[(y * SIZE + x) as usize];
            let b = ((y / BLOCK) * n + x / BLOCK) as usize;
            for (m, v) in means[b].iter_mut().zip(p) {
                *m += f64::from(v) / f64::from(BLOCK * BLOCK);
            }
        }
    }
    Blocks { means }
}

/// The variance of one block mean of one render, per block and channel, from two renders of the
/// same scene with different seeds (E[(a − b)²] = 2 σ² per pixel).
fn block_mean_variance(a: &Film, b: &Film) -> Vec<[f64; 3]> {
    let n = SIZE / BLOCK;
    let px = f64::from(BLOCK * BLOCK);
    let mut var = vec![[0.0; 3]; (n * n) as usize];
    for y in 0..SIZE {
        for x in 0..SIZE {
            let i = (y * SIZE + x) as usize;
            let blk = ((y / BLOCK) * n + x / BLOCK) as usize;
            for ((v, pa), pb) in var[blk].iter_mut().zip(a.pixels[i]).zip(b.pixels[i]) {
                let d = f64::from(pa) - f64::from(pb);
                // σ²_pixel = E[d²]/2, and a block mean's variance is σ²_pixel / px.
                *v += d * d / 2.0 / px / px;
            }
        }
    }
    var
}

/// The largest |difference| / standard error over blocks and channels (with a floor of 0.2 % of
/// the block's brightness for blocks with almost no noise), and its block.
fn worst_z(a: &Blocks, b: &Blocks, var: &[[f64; 3]]) -> (f64, usize) {
    let mut worst = (0.0, 0);
    for (i, ((ma, mb), v)) in a.means.iter().zip(&b.means).zip(var).enumerate() {
        for ((ma, mb), v) in ma.iter().zip(mb).zip(v) {
            let floor = 2e-3 * ma.max(*mb);
            let sd = (1.5 * v).sqrt().max(floor).max(1e-6);
            let z = (ma - mb).abs() / sd;
            if z > worst.0 {
                worst = (z, i);
            }
        }
    }
    worst
}

struct Reference {
    blocks: Blocks,
    var: Vec<[f64; 3]>,
}

/// The COLLADA scene rendered with two seeds: the reference is their mean (a block mean's
/// variance σ²/2), compared with one render of the other scene (σ²).
fn reference() -> Reference {
    let dae = load("glass_box_b4.dae");
    let a = render(&dae, 1);
    let b = render(&dae, 2);
    let mut mean = a.clone();
    for (m, p) in mean.pixels.iter_mut().zip(&b.pixels) {
        for (m, p) in m.iter_mut().zip(p) {
            *m = (*m + p) / 2.0;
        }
    }
    Reference {
        blocks: blocks(&mean),
        var: block_mean_variance(&a, &b),
    }
}

fn z_against(reference: &Reference, scene: &Scene, seed: u64) -> (f64, usize) {
    worst_z(&reference.blocks, &blocks(&render(scene, seed)), &reference.var)
}

fn material_mut<'a>(scene: &'a mut Scene, name: &str) -> &'a mut MaterialKind {
    &mut scene
        .materials
        .iter_mut()
        .find(|m| m.name == name)
        .unwrap_or_else(|| panic!("no material {name}"))
        .kind
}

#[test]
fn collada_with_materials_and_gltf_without_render_the_same() {
    let reference = reference();
    let mean: f64 = reference.blocks.means.iter().flatten().sum::<f64>() / 48.0;
    assert!(mean > 0.02, "the scene is lit (mean {mean})");

    let panel = load("glass_box_b5.glb");
    assert!(
        !panel
            .lights
            .iter()
            .any(|l| matches!(l.kind, LightKind::Area { .. })),
        "the glTF side's light is the emissive panel"
    );
    let (z, block) = z_against(&reference, &panel, 3);
    assert!(
        z < Z,
        "glTF with an emissive panel: block {block} differs by {z:.1} standard errors"
    );

    let sidecar = load("glass_box_b5_sidecar.glb");
    let (z, block) = z_against(&reference, &sidecar, 4);
    assert!(
        z < Z,
        "glTF with [lights.Area]: block {block} differs by {z:.1} standard errors"
    );

    // The comparison catches what a reader could get wrong.
    let mut wrong_ior = panel.clone();
    if let MaterialKind::RoughGlass { ior, .. } = material_mut(&mut wrong_ior, "glass") {
        *ior = 1.31;
    }
    if let MaterialKind::Glass { ior, .. } = material_mut(&mut wrong_ior, "clear") {
        *ior = 1.31;
    }
    let (z, _) = z_against(&reference, &wrong_ior, 3);
    assert!(
        z > 2.0 * Z,
        "an IOR of 1.31 for 1.5 and 1.45 goes unseen ({z:.1})"
    );

    let mut candela = panel.clone();
    for l in &mut candela.lights {
        l.power_w *= icefall::scene::gltf_read::WATTS_TO_LUMENS / (4.0 * std::f64::consts::PI);
    }
    let (z, _) = z_against(&reference, &candela, 3);
    assert!(z > 2.0 * Z, "a point light read as W = cd goes unseen ({z:.1})");

    // Y up left as it is in the file: the meshes turned back by (x, y, z) → (x, z, −y).
    let mut y_up = panel.clone();
    let to_y_up = DMat4::from_cols_array(&[
        1.0, 0.0, 0.0, 0.0, //
        0.0, 0.0, -1.0, 0.0, //
        0.0, 1.0, 0.0, 0.0, //
        0.0, 0.0, 0.0, 1.0,
    ]);
    for n in &mut y_up.nodes {
        n.world = to_y_up * n.world;
    }
    let (z, _) = z_against(&reference, &y_up, 3);
    assert!(z > 2.0 * Z, "geometry left Y up goes unseen ({z:.1})");
}

/// The COLLADA scene with its square area light replaced by an emissive square of radiance
/// P / (π A) in the same place, facing the same way (down).
fn with_panel_for_area_light(mut scene: Scene) -> Scene {
    let i = scene
        .lights
        .iter()
        .position(|l| matches!(l.kind, LightKind::Area { .. }))
        .expect("an area light");
    let light = scene.lights.remove(i);
    let LightKind::Area { size_x, size_y, .. } = light.kind else {
        unreachable!()
    };
    let radiance = light.power_w / (std::f64::consts::PI * size_x * size_y);
    let (hx, hy) = (size_x / 2.0, size_y / 2.0);
    // Counter-clockwise seen from −Z (the light's local facing): the front faces −Z.
    let mesh = TriMesh {
        positions: vec![
            DVec3::new(-hx, -hy, 0.0),
            DVec3::new(-hx, hy, 0.0),
            DVec3::new(hx, hy, 0.0),
            DVec3::new(hx, -hy, 0.0),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        triangle_group: vec![0, 0],
        groups: vec!["panel".into()],
    };
    scene.materials.push(Material {
        id: "panel".into(),
        name: "panel".into(),
        kind: MaterialKind::Emitter {
            radiance: light.color.map(|c| c * radiance),
        },
        ior: None,
    });
    scene.geometries.push(Geometry {
        id: "panel".into(),
        name: "panel".into(),
        shape: Shape::Mesh(mesh),
    });
    scene.nodes.push(Node {
        name: "panel".into(),
        id: "panel".into(),
        parent: None,
        local: light.world,
        world: light.world,
        instance: Some(GeometryInstance {
            geometry: scene.geometries.len() - 1,
            materials: vec![Some(scene.materials.len() - 1)],
        }),
    });
    scene
}

#[test]
fn an_emissive_panel_renders_as_the_area_light_of_the_same_radiance() {
    let reference = reference();
    let panel = with_panel_for_area_light(load("glass_box_b4.dae"));
    let (z, block) = z_against(&reference, &panel, 5);
    assert!(z < Z, "block {block} differs by {z:.1} standard errors");
    // Half the radiance is seen.
    let mut dim = panel.clone();
    if let Some(MaterialKind::Emitter { radiance }) = dim.materials.last_mut().map(|m| &mut m.kind) {
        *radiance = radiance.map(|r| r / 2.0);
    }
    let (z, _) = z_against(&reference, &dim, 5);
    assert!(z > 2.0 * Z, "a panel of half the radiance goes unseen ({z:.1})");
}
