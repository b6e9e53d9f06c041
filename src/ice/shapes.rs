//! Parameterised ice shapes as closed triangle meshes.
//!
//! The half-melted cube is built the way a sculptor would: a finely gridded cube surface is mapped
//! onto a rounded box (edges rounded with a radius that grows as it melts), then deformed by
//! smooth maps that each mimic one effect of melting — the cube loses height, its top sags in the
//! middle, meltwater flattens the base and lets the foot spread like a puddle, and a little seeded
//! low-frequency noise breaks the symmetry. Every map is applied per vertex to a lattice whose
//! connectivity never changes, so the mesh stays closed; the maps are monotone where it matters
//! (the sag and the spread are bounded), so it does not fold onto itself.

use std::collections::HashMap;

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::IceError;
use crate::scene::TriMesh;

/// A half-melted ice cube. `melt` = 0 is a crisp cube (slightly rounded), 1 a slumped blob.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MeltingCube {
    /// Edge length of the cube before melting, metres.
    pub size: f64,
    /// How far melting has gone, 0..=1.
    pub melt: f64,
    /// Grid cells along each cube edge (2..=64); the mesh has 12·resolution² triangles.
    pub resolution: u32,
    /// Seed of the irregularity.
    pub seed: u64,
}

impl Default for MeltingCube {
    fn default() -> Self {
        MeltingCube {
            size: 0.05,
            melt: 0.5,
            resolution: 16,
            seed: 1,
        }
    }
}

impl MeltingCube {
    fn validate(&self) -> Result<(), IceError> {
        if !(self.size.is_finite() && self.size > 0.0) {
            return Err(IceError::BadArgument(format!(
                "melting cube: size must be a positive number of metres, got {}",
                self.size
            )));
        }
        if !(0.0..=1.0).contains(&self.melt) {
            return Err(IceError::BadArgument(format!(
                "melting cube: melt must be between 0 and 1, got {}",
                self.melt
            )));
        }
        if !(2..=64).contains(&self.resolution) {
            return Err(IceError::BadArgument(format!(
                "melting cube: resolution must be between 2 and 64, got {}",
                self.resolution
            )));
        }
        Ok(())
    }

    /// The closed mesh, resting on z = 0 and centred on the z axis.
    pub fn mesh(&self) -> Result<TriMesh, IceError> {
        self.validate()?;
        let m = self.melt;
        // Shape amounts, in units of the half edge (the unit cube is [-1, 1]³).
        let rounding = 0.12 + 0.45 * m; // edge radius
        let height_loss = 0.3 * m; // fraction of the height melted away
        let sag = 0.2 * m; // how far the middle of the top sinks, in half edges
        let spread = 0.25 * m; // how far the foot spreads, fraction of the half width
        let flat = 0.6 * rounding; // how much of the bottom rounding the meltwater flattens
        let noise = Noise::new(self.seed, 0.04 * m);

        let mut mesh = cube_lattice(self.resolution);
        for p in mesh.positions.iter_mut() {
            let q = rounded_box(*p, rounding);
            // Flat base: the bottom rounding is cut off at z = -1 + flat.
            let z_base = -1.0 + flat;
            let h = (q.z.max(z_base) - z_base) / (1.0 - z_base); // 0 at the base, 1 at the top
            let radial = DVec3::new(q.x, q.y, 0.0);
            let rho2 = (q.x * q.x + q.y * q.y).min(1.0);
            let foot = 1.0 + spread * (1.0 - h).powi(3);
            let sag_here = sag * (1.0 - rho2) * smoothstep(0.5, 1.0, h);
            let wobble = noise.at(q) * h; // zero on the base, so the base stays flat
            let xy = radial * foot * (1.0 + wobble);
            let z = h * (1.0 - height_loss) * (1.0 - z_base) - sag_here + wobble * 0.5 * h;
            *p = DVec3::new(xy.x, xy.y, z.max(0.0)) * (self.size / 2.0);
        }
        Ok(mesh)
    }
}

fn smoothstep(a: f64, b: f64, x: f64) -> f64 {
    let t = ((x - a) / (b - a)).clamp(0.0, 1.0);
    t * t * (3.0 - 2.0 * t)
}

/// A point of the cube [-1, 1]³'s surface moved onto the box with edges rounded by `r`: the
/// nearest point of the inner box shrunk by r, pushed out by r along the direction to p.
fn rounded_box(p: DVec3, r: f64) -> DVec3 {
    let core = p.clamp(DVec3::splat(r - 1.0), DVec3::splat(1.0 - r));
    let d = p - core;
    if d.length_squared() == 0.0 {
        return p;
    }
    core + d.normalize() * r
}

/// A smooth, seeded scalar field: a sum of a few random plane waves of low frequency.
struct Noise {
    waves: Vec<(DVec3, f64, f64)>,
}

impl Noise {
    fn new(seed: u64, amplitude: f64) -> Noise {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let waves = (0..4)
            .map(|_| {
                let dir = DVec3::new(
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                    rng.random_range(-1.0..1.0),
                );
                let k = dir.normalize_or(DVec3::X) * rng.random_range(1.5..3.0);
                (k, rng.random_range(0.0..std::f64::consts::TAU), amplitude / 2.0)
            })
            .collect();
        Noise { waves }
    }

    fn at(&self, p: DVec3) -> f64 {
        self.waves
            .iter()
            .map(|(k, phase, a)| a * (k.dot(p) + phase).sin())
            .sum()
    }
}

/// The surface of the cube [-1, 1]³ as an n×n grid per face, vertices shared along edges, every
/// triangle facing out.
fn cube_lattice(n: u32) -> TriMesh {
    let mut index: HashMap<[u32; 3], u32> = HashMap::new();
    let mut positions = Vec::new();
    let mut triangles = Vec::new();
    let mut vertex = |c: [u32; 3]| -> u32 {
        *index.entry(c).or_insert_with(|| {
            positions.push(DVec3::new(c[0] as f64, c[1] as f64, c[2] as f64) * (2.0 / n as f64) - 1.0);
            (positions.len() - 1) as u32
        })
    };
    for axis in 0..3 {
        for side in [0, n] {
            // Tangent axes (b, c) with e_b × e_c along the outward normal.
            let (mut b, mut c) = ((axis + 1) % 3, (axis + 2) % 3);
            if side == 0 {
                std::mem::swap(&mut b, &mut c);
            }
            let at = |i: u32, j: u32| {
                let mut p = [0; 3];
                p[axis] = side;
                p[b] = i;
                p[c] = j;
                p
            };
            for i in 0..n {
                for j in 0..n {
                    let q = [at(i, j), at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)].map(&mut vertex);
                    triangles.push([q[0], q[1], q[2]]);
                    triangles.push([q[0], q[2], q[3]]);
                }
            }
        }
    }
    TriMesh {
        positions,
        triangle_group: vec![0; triangles.len()],
        triangles,
        groups: vec![String::new()],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ice::measure::{volume, volume_and_centroid};
    use crate::ice::point_in_mesh::Solid;
    use crate::scene::box_mesh;
    use glam::DMat4;

    #[test]
    fn box_mesh_is_closed_with_its_volume() {
        let m = box_mesh(DVec3::ZERO, DVec3::new(1.0, 2.0, 3.0));
        assert!(m.is_closed());
        assert!((volume(&m) - 6.0).abs() < 1e-12);
    }

    #[test]
    fn lattice_is_a_closed_cube() {
        let m = cube_lattice(5);
        assert!(m.is_closed());
        assert_eq!(m.triangles.len(), 12 * 25);
        assert!((volume(&m) - 8.0).abs() < 1e-12);
    }

    #[test]
    fn melting_cube_is_closed_flat_based_and_smaller_than_the_cube() {
        for melt in [0.0, 0.5, 1.0] {
            let c = MeltingCube {
                melt,
                ..MeltingCube::default()
            };
            let m = c.mesh().unwrap();
            assert!(m.is_closed(), "melt {melt}");
            let (v, centroid) = volume_and_centroid(&m);
            let cube = c.size.powi(3);
            // Rounding and melting remove volume, but never most of it.
            assert!(v > 0.45 * cube && v < cube, "melt {melt}: {v} vs {cube}");
            let (lo, hi) = m.bounds(&DMat4::IDENTITY).unwrap();
            assert_eq!(lo.z, 0.0);
            assert!(hi.z <= c.size + 1e-12);
            // A flat base: a good share of the vertices sit exactly on z = 0.
            let on_base = m.positions.iter().filter(|p| p.z == 0.0).count();
            assert!(on_base >= (c.resolution * c.resolution) as usize, "{on_base}");
            // Not self-intersecting: the winding number is 0 or 1 everywhere we probe.
            let s = Solid::new(&m, &DMat4::IDENTITY);
            assert!((s.winding_number(centroid) - 1.0).abs() < 1e-9);
            let mut rng = ChaCha8Rng::seed_from_u64(3);
            for _ in 0..200 {
                let p = DVec3::new(
                    rng.random_range(lo.x..hi.x),
                    rng.random_range(lo.y..hi.y),
                    rng.random_range(lo.z..hi.z),
                );
                let w = s.winding_number(p);
                assert!(
                    w.abs() < 1e-6 || (w - 1.0).abs() < 1e-6,
                    "melt {melt}: w({p}) = {w}"
                );
            }
        }
    }

    #[test]
    fn melting_cube_is_seeded() {
        let a = MeltingCube {
            seed: 7,
            ..MeltingCube::default()
        }
        .mesh()
        .unwrap();
        let b = MeltingCube {
            seed: 7,
            ..MeltingCube::default()
        }
        .mesh()
        .unwrap();
        let c = MeltingCube {
            seed: 8,
            ..MeltingCube::default()
        }
        .mesh()
        .unwrap();
        assert_eq!(a, b);
        assert_ne!(a.positions, c.positions);
    }

    #[test]
    fn melting_cube_rejects_bad_parameters() {
        for bad in [
            MeltingCube {
                size: -1.0,
                ..MeltingCube::default()
            },
            MeltingCube {
                melt: 1.5,
                ..MeltingCube::default()
            },
            MeltingCube {
                resolution: 1,
                ..MeltingCube::default()
            },
        ] {
            assert!(matches!(bad.mesh(), Err(IceError::BadArgument(_))));
        }
    }
}
