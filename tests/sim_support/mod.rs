//! Scenes built in code for the simulation tests and benchmark: boxes, convex cells made by
//! cutting a box with planes (Voronoi cells of a cube), and scenes holding them.
#![allow(dead_code)] // each test file uses a different part

use glam::{DMat4, DVec3};
use icefall::scene::{Geometry, GeometryInstance, Node, Scene, Shape, TriMesh};
use icefall::sim::{SimParams, World};

/// A convex polyhedron as outward polygons (counter-clockwise seen from outside).
#[derive(Debug, Clone)]
pub struct Polyhedron {
    pub faces: Vec<Vec<DVec3>>,
}

impl Polyhedron {
    pub fn cuboid(lo: DVec3, hi: DVec3) -> Polyhedron {
        let c = |x: bool, y: bool, z: bool| {
            DVec3::new(
                if x { hi.x } else { lo.x },
                if y { hi.y } else { lo.y },
                if z { hi.z } else { lo.z },
            )
        };
        let (f, t) = (false, true);
        Polyhedron {
            faces: vec![
                vec![c(f, f, f), c(f, t, f), c(t, t, f), c(t, f, f)], // bottom (−z)
                vec![c(f, f, t), c(t, f, t), c(t, t, t), c(f, t, t)], // top
                vec![c(f, f, f), c(t, f, f), c(t, f, t), c(f, f, t)], // −y
                vec![c(f, t, f), c(f, t, t), c(t, t, t), c(t, t, f)], // +y
                vec![c(f, f, f), c(f, f, t), c(f, t, t), c(f, t, f)], // −x
                vec![c(t, f, f), c(t, t, f), c(t, t, t), c(t, f, t)], // +x
            ],
        }
    }

    /// Keeps the part where n·x ≤ d.
    pub fn clip(&self, n: DVec3, d: f64) -> Polyhedron {
        let side = |p: DVec3| n.dot(p) - d;
        let mut faces = Vec::new();
        let mut cap = Vec::new();
        for face in &self.faces {
            let mut out = Vec::new();
            for i in 0..face.len() {
                let (a, b) = (face[i], face[(i + 1) % face.len()]);
                let (sa, sb) = (side(a), side(b));
                if sa <= 0.0 {
                    out.push(a);
                }
                if (sa < 0.0 && sb > 0.0) || (sa > 0.0 && sb < 0.0) {
                    // Interpolate from the lexicographically smaller end, so both faces sharing
                    // the edge get the same point to the last bit.
                    let (p, q, sp, sq) = if (a.x, a.y, a.z) < (b.x, b.y, b.z) {
                        (a, b, sa, sb)
                    } else {
                        (b, a, sb, sa)
                    };
                    let x = p + (q - p) * (sp / (sp - sq));
                    out.push(x);
                    cap.push(x);
                }
                if sa == 0.0 {
                    cap.push(a);
                }
            }
            if out.len() >= 3 {
                faces.push(out);
            }
        }
        dedupe(&mut cap);
        if cap.len() >= 3 {
            // Order the cap counter-clockwise about n (its outward normal).
            let centre = cap.iter().sum::<DVec3>() / cap.len() as f64;
            let u = (cap[0] - centre).normalize();
            let v = n.normalize().cross(u);
            cap.sort_by(|a, b| {
                let angle = |p: &DVec3| (p - centre).dot(v).atan2((p - centre).dot(u));
                angle(a).total_cmp(&angle(b))
            });
            faces.push(cap);
        }
        Polyhedron { faces }
    }

    /// Indexed triangle mesh (fan triangulation, shared vertices).
    pub fn mesh(&self) -> TriMesh {
        let mut positions: Vec<DVec3> = Vec::new();
        let mut index = |p: DVec3| -> u32 {
            match positions.iter().position(|&q| (q - p).length() < 1e-12) {
                Some(i) => i as u32,
                None => {
                    positions.push(p);
                    (positions.len() - 1) as u32
                }
            }
        };
        let mut triangles = Vec::new();
        for face in &self.faces {
            let ids: Vec<u32> = face.iter().map(|&p| index(p)).collect();
            let mut ids2 = ids.clone();
            ids2.dedup();
            for k in 1..ids2.len().saturating_sub(1) {
                triangles.push([ids2[0], ids2[k], ids2[k + 1]]);
            }
        }
        let n = triangles.len();
        TriMesh {
            positions,
            triangles,
            triangle_group: vec![0; n],
            groups: vec![String::new()],
        }
    }
}

fn dedupe(points: &mut Vec<DVec3>) {
    let mut out: Vec<DVec3> = Vec::new();
    for &p in points.iter() {
        if !out.iter().any(|&q| (q - p).length() < 1e-12) {
            out.push(p);
        }
    }
    *points = out;
}

pub fn box_mesh(lo: DVec3, hi: DVec3) -> TriMesh {
    Polyhedron::cuboid(lo, hi).mesh()
}

/// A small deterministic generator (so the support needs no RNG crate setup).
pub struct Lcg(pub u64);
impl Lcg {
    pub fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    pub fn vec(&mut self, lo: DVec3, hi: DVec3) -> DVec3 {
        lo + (hi - lo) * DVec3::new(self.next(), self.next(), self.next())
    }
}

/// The Voronoi cells of `seeds` inside the box [lo, hi].
pub fn voronoi_cells(lo: DVec3, hi: DVec3, seeds: &[DVec3]) -> Vec<TriMesh> {
    seeds
        .iter()
        .enumerate()
        .map(|(i, &s)| {
            let mut cell = Polyhedron::cuboid(lo, hi);
            for (j, &t) in seeds.iter().enumerate() {
                if i != j {
                    // Closer to s than to t: (t − s)·x ≤ (|t|² − |s|²)/2.
                    cell = cell.clip(t - s, (t.length_squared() - s.length_squared()) / 2.0);
                }
            }
            cell.mesh()
        })
        .collect()
}

/// Like [`voronoi_cells`], clipping each cell only by the seeds within `reach` of its own (enough
/// when seeds are spread evenly, and much faster for many seeds).
pub fn voronoi_cells_near(lo: DVec3, hi: DVec3, seeds: &[DVec3], reach: f64) -> Vec<TriMesh> {
    seeds
        .iter()
        .map(|&s| {
            let mut cell = Polyhedron::cuboid(lo, hi);
            for &t in seeds.iter().filter(|&&t| t != s && (t - s).length() < reach) {
                cell = cell.clip(t - s, (t.length_squared() - s.length_squared()) / 2.0);
            }
            cell.mesh()
        })
        .collect()
}

/// A cube [lo, hi] split into `n` Voronoi cells with seeds drawn from `seed`.
pub fn fractured_cube(lo: DVec3, hi: DVec3, n: usize, seed: u64) -> Vec<TriMesh> {
    let mut rng = Lcg(seed);
    let seeds: Vec<DVec3> = (0..n).map(|_| rng.vec(lo, hi)).collect();
    voronoi_cells(lo, hi, &seeds)
}

/// A scene of mesh nodes (name, mesh, world transform), each at top level.
pub fn scene_of(parts: Vec<(String, TriMesh, DMat4)>) -> Scene {
    let mut scene = Scene {
        file: "test.dae".into(),
        up_axis: "Z_UP".into(),
        meter: 1.0,
        geometries: vec![],
        nodes: vec![],
        materials: vec![],
        lights: vec![],
        camera: None,
        warnings: Vec::new(),
    };
    for (name, mesh, world) in parts {
        add_node(&mut scene, &name, Shape::Mesh(mesh), world, None);
    }
    scene
}

/// Adds a node instancing `shape`; returns its index.
pub fn add_node(scene: &mut Scene, name: &str, shape: Shape, world: DMat4, parent: Option<usize>) -> usize {
    scene.geometries.push(Geometry {
        id: format!("{name}-mesh"),
        name: name.into(),
        shape,
    });
    let local = match parent {
        Some(p) => scene.nodes[p].world.inverse() * world,
        None => world,
    };
    scene.nodes.push(Node {
        name: name.into(),
        id: name.into(),
        parent,
        local,
        world,
        instance: Some(GeometryInstance {
            geometry: scene.geometries.len() - 1,
            materials: vec![None],
        }),
    });
    scene.nodes.len() - 1
}

/// A scene of the given meshes (world = identity) named piece_000, piece_001, ...
pub fn pieces_scene(meshes: Vec<TriMesh>) -> Scene {
    scene_of(
        meshes
            .into_iter()
            .enumerate()
            .map(|(i, m)| (format!("piece_{i:03}"), m, DMat4::IDENTITY))
            .collect(),
    )
}

/// The simulation benchmark's cells: 1,000 Voronoi pieces of a 1 m ice cube whose bottom is
/// 1.2 m above z = 0, seeded on a jittered 10×10×10 grid, so every cell is a sizeable convex piece.
pub fn thousand_cells() -> Vec<TriMesh> {
    let mut rng = Lcg(1);
    let lo = DVec3::new(-0.5, -0.5, 1.2);
    let seeds: Vec<DVec3> = (0..1000)
        .map(|i| {
            let cell = DVec3::new((i % 10) as f64, ((i / 10) % 10) as f64, (i / 100) as f64);
            lo + (cell + 0.2 + 0.6 * DVec3::new(rng.next(), rng.next(), rng.next())) * 0.1
        })
        .collect();
    voronoi_cells_near(lo, lo + 1.0, &seeds, 0.25)
}

/// The simulation benchmark's world: [`thousand_cells`] with the floor at `floor`, the default
/// parameters and piece contacts on or off (shared by `benches/sim.rs` and the examples).
pub fn thousand_pieces(floor: f64, piece_contacts: bool) -> World {
    // Impact 1 m above the floor; with the floor far below, the pieces only fall.
    let params = SimParams {
        floor: Some(floor),
        piece_contacts,
        ..SimParams::default()
    };
    World::from_scene(&pieces_scene(thousand_cells()), &params).unwrap()
}

/// The height of the lowest vertex of any piece.
pub fn lowest(world: &World) -> f64 {
    world
        .bodies()
        .iter()
        .map(|b| b.lowest_z())
        .fold(f64::INFINITY, f64::min)
}

/// The deepest penetration between any two pieces of `world` (m), and the pair: the hulls of
/// the loaded `meshes` moved by [`World::deltas`] (not the simulation's own body-frame hulls),
/// each pair whose bounding spheres meet checked by parry's contact query.
pub fn deepest_penetration(world: &World, meshes: &[TriMesh]) -> (f64, usize, usize) {
    use parry3d_f64::math::{Pose, Rotation, Vector};
    use parry3d_f64::query;
    use parry3d_f64::shape::ConvexPolyhedron;

    let hulls: Vec<(Pose, ConvexPolyhedron, DVec3, f64)> = world
        .deltas()
        .iter()
        .zip(meshes)
        .map(|(&(_, delta), mesh)| {
            let (_, q, t) = delta.to_scale_rotation_translation();
            let points: Vec<Vector> = mesh
                .positions
                .iter()
                .map(|p| Vector::new(p.x, p.y, p.z))
                .collect();
            let hull = ConvexPolyhedron::from_convex_hull(&points).expect("a solid piece");
            let centre = delta.transform_point3(
                mesh.positions.iter().copied().sum::<DVec3>() / mesh.positions.len() as f64,
            );
            let radius = mesh
                .positions
                .iter()
                .map(|&x| (delta.transform_point3(x) - centre).length())
                .fold(0.0, f64::max);
            let pose = Pose::from_parts(
                Vector::new(t.x, t.y, t.z),
                Rotation::from_xyzw(q.x, q.y, q.z, q.w),
            );
            (pose, hull, centre, radius)
        })
        .collect();
    let mut worst = (0.0, 0, 0);
    for i in 0..hulls.len() {
        for j in i + 1..hulls.len() {
            let (pi, hi, ci, ri) = &hulls[i];
            let (pj, hj, cj, rj) = &hulls[j];
            if (*ci - *cj).length() > ri + rj {
                continue;
            }
            if let Ok(Some(c)) = query::contact(pi, hi, pj, hj, 0.0)
                && -c.dist > worst.0
            {
                worst = (-c.dist, i, j);
            }
        }
    }
    worst
}
