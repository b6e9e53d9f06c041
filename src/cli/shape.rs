//! `icefall shape KIND … -o OUT.dae`: generated ice shapes and scenes.
//!
//! - `melting-cube`: one half-melted ice cube resting on z = 0 (optionally in a Cornell box).
//! - `ice-on-water`: a few melting cubes resting on a thin slab of water in a Cornell box (the
//!   seed paper's Fig. 3).

use std::path::PathBuf;

use anyhow::Context;
use glam::{DMat4, DVec3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::ice::shapes::MeltingCube;
use crate::ice::stage::cornell_stage;
use crate::scene::{
    Distribution, Geometry, GeometryInstance, Material, MaterialKind, Node, Scene, Shape, TriMesh,
    collada_write,
};

#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    pub kind: Kind,
}

#[derive(Debug, clap::Subcommand)]
pub enum Kind {
    /// A half-melted ice cube: rounded edges, a sagging top, a flat spreading base
    MeltingCube {
        #[command(flatten)]
        cube: CubeArgs,
        /// Put it in a Cornell box (walls, area light, camera)
        #[arg(long)]
        stage: bool,
        /// Where to write the scene (.dae)
        #[arg(short, long)]
        output: PathBuf,
    },
    /// Melting ice cubes on a thin slab of water (glass, IOR 1.33) in a Cornell box
    IceOnWater {
        #[command(flatten)]
        cube: CubeArgs,
        /// How many cubes (1 to 9)
        #[arg(long, default_value_t = 3, allow_negative_numbers = true)]
        cubes: i64,
        /// Where to write the scene (.dae)
        #[arg(short, long)]
        output: PathBuf,
    },
}

#[derive(Debug, clap::Args)]
pub struct CubeArgs {
    /// Edge length before melting, metres
    #[arg(long, default_value_t = 0.05, allow_negative_numbers = true)]
    pub size: f64,
    /// How far melting has gone, 0 (a crisp cube) to 1 (a slumped blob)
    #[arg(long, default_value_t = 0.5, allow_negative_numbers = true)]
    pub melt: f64,
    /// Grid cells along each edge (2..=64); the mesh has 12·resolution² triangles
    #[arg(long, default_value_t = 16, allow_negative_numbers = true)]
    pub resolution: i64,
    /// Seed of the irregularity (and of the placement of several cubes)
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
}

impl CubeArgs {
    fn cube(&self) -> anyhow::Result<MeltingCube> {
        let resolution = u32::try_from(self.resolution)
            .with_context(|| format!("--resolution must be between 2 and 64, got {}", self.resolution))?;
        let cube = MeltingCube {
            size: self.size,
            melt: self.melt,
            resolution,
            seed: self.seed,
        };
        cube.mesh()?; // validates
        Ok(cube)
    }
}

/// Ice as the seed renders it: rough glass of IOR 1.31 (a `.materials.toml` may refine it).
pub fn ice_material() -> Material {
    Material {
        id: "ice".into(),
        name: "ice".into(),
        kind: MaterialKind::RoughGlass {
            tint: [1.0; 3],
            ior: 1.31,
            alpha: 0.1,
            distribution: Distribution::Beckmann,
        },
        ior: Some(1.31),
    }
}

/// Water: smooth glass of IOR 1.33.
pub fn water_material() -> Material {
    Material {
        id: "water".into(),
        name: "water".into(),
        kind: MaterialKind::Glass {
            tint: [1.0; 3],
            ior: 1.33,
        },
        ior: Some(1.33),
    }
}

/// Adds a root node instancing `mesh` (all its triangles in one group bound to `material`).
pub fn add_object(scene: &mut Scene, name: &str, mut mesh: TriMesh, material: usize, world: DMat4) {
    mesh.groups = vec![scene.materials[material].id.clone()];
    mesh.triangle_group = vec![0; mesh.triangles.len()];
    scene.geometries.push(Geometry {
        id: format!("{name}-mesh"),
        name: name.into(),
        shape: Shape::Mesh(mesh),
    });
    scene.nodes.push(Node {
        name: name.into(),
        id: name.into(),
        parent: None,
        local: world,
        world,
        instance: Some(GeometryInstance {
            geometry: scene.geometries.len() - 1,
            materials: vec![Some(material)],
        }),
    });
}

/// A scene with one ice object named `name`, in a Cornell box when `stage`.
pub fn single_object_scene(name: &str, mesh: TriMesh, stage: bool) -> Scene {
    let mut scene = Scene::empty(name);
    scene.materials.push(ice_material());
    if stage && let Some((lo, hi)) = mesh.bounds(&DMat4::IDENTITY) {
        cornell_stage(lo, hi, lo.z).add_to(&mut scene);
    }
    add_object(&mut scene, name, mesh, 0, DMat4::IDENTITY);
    scene
}

/// Melting cubes of slightly different sizes and melts, turned at random about z, resting on a
/// thin puddle of water (their bases on its flat top) without touching each other, in a Cornell
/// box. The puddle does not cover the whole floor: the rest of the floor is lit directly.
fn ice_on_water(base: MeltingCube, count: usize) -> anyhow::Result<Scene> {
    let mut rng = ChaCha8Rng::seed_from_u64(base.seed);
    let water_depth = 0.2 * base.size;
    let mut meshes = Vec::with_capacity(count);
    let mut footprint: f64 = 0.0; // the largest cube's horizontal half-diagonal
    for k in 0..count {
        let cube = MeltingCube {
            size: base.size * rng.random_range(0.8..1.1),
            melt: (base.melt * rng.random_range(0.7..1.0)).clamp(0.0, 1.0),
            seed: base.seed.wrapping_add(k as u64 + 1),
            ..base
        };
        let turn = DMat4::from_rotation_z(rng.random_range(0.0..std::f64::consts::TAU));
        let mut mesh = cube.mesh()?;
        mesh.positions
            .iter_mut()
            .for_each(|p| *p = turn.transform_point3(*p));
        let (lo, hi) = mesh.bounds(&DMat4::IDENTITY).context("empty cube mesh")?;
        footprint = footprint.max((hi - lo).truncate().length() / 2.0);
        meshes.push(mesh);
    }
    // On a ring whose neighbouring places are 2.5 footprints apart (a jitter of ±0.1 rad keeps
    // them over 2.2 apart), so no two cubes touch; one cube sits in the middle.
    let step = std::f64::consts::TAU / count as f64;
    let ring = if count == 1 {
        0.0
    } else {
        1.25 * footprint / (step / 2.0).sin().min(1.0)
    };
    let cubes: Vec<(TriMesh, DVec3)> = meshes
        .into_iter()
        .enumerate()
        .map(|(k, mesh)| {
            let angle = k as f64 * step + rng.random_range(-0.1..0.1);
            (
                mesh,
                DVec3::new(ring * angle.cos(), ring * angle.sin(), water_depth),
            )
        })
        .collect();
    let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
    for (mesh, at) in &cubes {
        let (a, b) = mesh
            .bounds(&DMat4::from_translation(*at))
            .context("empty cube mesh")?;
        (lo, hi) = (lo.min(a), hi.max(b));
    }

    // The water: a puddle (a crisp, unmelted rounded cube squashed flat: flat top, rounded rim)
    // reaching past the cubes by half a cube, its top at the cubes' bases.
    let margin = DVec3::new(0.5 * base.size, 0.5 * base.size, 0.0);
    let (pool_lo, pool_hi) = (lo - margin, hi + margin);
    let mut water = MeltingCube { melt: 0.0, ..base }.mesh()?;
    let (wlo, whi) = water.bounds(&DMat4::IDENTITY).context("empty water mesh")?;
    let scale = (pool_hi - pool_lo) / (whi - wlo);
    for p in water.positions.iter_mut() {
        let q = (*p - wlo) * scale + pool_lo;
        *p = DVec3::new(q.x, q.y, (p.z - wlo.z) / (whi.z - wlo.z) * water_depth);
    }

    let mut scene = Scene::empty("ice-on-water");
    scene.materials.extend([ice_material(), water_material()]);
    cornell_stage(pool_lo.with_z(0.0), hi.max(pool_hi), 0.0).add_to(&mut scene);
    add_object(&mut scene, "Water", water, 1, DMat4::IDENTITY);
    for (k, (mesh, at)) in cubes.into_iter().enumerate() {
        add_object(
            &mut scene,
            &format!("IceCube.{:03}", k + 1),
            mesh,
            0,
            DMat4::from_translation(at),
        );
    }
    Ok(scene)
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let (scene, output) = match args.kind {
        Kind::MeltingCube { cube, stage, output } => {
            let mesh = cube.cube()?.mesh()?;
            (single_object_scene("MeltingCube", mesh, stage), output)
        }
        Kind::IceOnWater { cube, cubes, output } => {
            let count = usize::try_from(cubes)
                .ok()
                .filter(|n| (1..=9).contains(n))
                .with_context(|| format!("--cubes must be between 1 and 9, got {cubes}"))?;
            (ice_on_water(cube.cube()?, count)?, output)
        }
    };
    collada_write::write_file(&scene, &output).with_context(|| format!("writing {}", output.display()))?;
    println!("wrote {}", output.display());
    Ok(())
}
