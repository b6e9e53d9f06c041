//! Air bubbles scattered inside the pieces of an ice object.
//!
//! Real ice freezes from the outside in and pushes dissolved air towards the middle, which is why
//! an ice cube has a white core and a few stray bubbles elsewhere. The seed paper imitates this
//! with overlaid isotropic normal distributions of bubble centres, one dense and one sparse; here
//! each is a [`Cloud`]. Radii are normal too, truncated to a range.
//!
//! Every candidate bubble is checked before it is kept: its centre must be inside a piece
//! (generalised winding number), the whole sphere must fit inside that piece (the centre at least
//! a radius away from every face of it, crack faces included), and with `no_overlap` it must not
//! touch another bubble. A rejected candidate is redrawn from the same distributions, up to
//! `attempts` times, so the kept centres follow the requested normal distribution restricted to
//! where bubbles fit. When the volume cannot hold them all, the report says how many were kept.
//!
//! A kept bubble becomes a child node of the piece that contains it, so it moves with the piece:
//! its local transform is piece_world⁻¹ · translation(centre), its geometry an analytic sphere
//! (with an icosphere proxy for Blender) bound to the material `air` (glass of IOR 1.0: the
//! renderer takes the outside IOR from the enclosing piece, so a bubble in ice is 1.0 inside and
//! 1.31 outside).

use glam::{DMat4, DVec3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal, StandardNormal};

use super::IceError;
use super::measure::volume_and_centroid;
use super::point_in_mesh::Solid;
use crate::scene::icosphere;
use crate::scene::{Geometry, GeometryInstance, Material, MaterialKind, Node, Scene, Shape};

/// Name and id of the bubbles' material.
pub const AIR: &str = "air";

/// Where a cloud is centred.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum CloudMean {
    /// A world-space point.
    Point(DVec3),
    /// The centre of mass of the pieces being filled (all of them together).
    CentreOfMass,
}

/// `count` bubble centres drawn from an isotropic normal distribution N(mean, sigma² I).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cloud {
    pub count: usize,
    pub mean: CloudMean,
    /// Standard deviation along each axis, metres.
    pub sigma: f64,
}

/// Bubble radii: normal with mean (min+max)/2 and standard deviation (max−min)/4, truncated to
/// [min, max] by redrawing (so ±2σ: 95 % of draws are kept). min = max gives that radius.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadiusRange {
    pub min: f64,
    pub max: f64,
}

impl RadiusRange {
    pub fn mean(&self) -> f64 {
        (self.min + self.max) / 2.0
    }
    pub fn sigma(&self) -> f64 {
        (self.max - self.min) / 4.0
    }

    fn sample(&self, rng: &mut ChaCha8Rng) -> f64 {
        if self.max == self.min {
            return self.min;
        }
        let normal = Normal::new(self.mean(), self.sigma()).expect("validated: sigma > 0");
        loop {
            let r = normal.sample(rng);
            if (self.min..=self.max).contains(&r) {
                return r;
            }
        }
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct BubbleOptions {
    pub clouds: Vec<Cloud>,
    pub radius: RadiusRange,
    pub seed: u64,
    /// Keep bubbles apart from each other (and from bubbles already in the scene).
    pub no_overlap: bool,
    /// Draws per bubble before it is given up.
    pub attempts: u32,
}

/// How many bubbles of one cloud were asked for and kept.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CloudReport {
    pub requested: usize,
    pub kept: usize,
}

impl BubbleOptions {
    fn validate(&self) -> Result<(), IceError> {
        let r = self.radius;
        if !(r.min.is_finite() && r.max.is_finite() && r.min > 0.0) {
            return Err(IceError::BadArgument(format!(
                "--radius: radii must be positive, got {}..{}",
                r.min, r.max
            )));
        }
        if r.min > r.max {
            return Err(IceError::BadArgument(format!(
                "--radius: MIN {} is larger than MAX {}",
                r.min, r.max
            )));
        }
        for (k, c) in self.clouds.iter().enumerate() {
            if !(c.sigma.is_finite() && c.sigma >= 0.0) {
                return Err(IceError::BadArgument(format!(
                    "--cloud {}: SIGMA must be a non-negative length, got {}",
                    k + 1,
                    c.sigma
                )));
            }
            if let CloudMean::Point(p) = c.mean
                && !p.is_finite()
            {
                return Err(IceError::BadArgument(format!(
                    "--cloud {}: mean {p} is not finite",
                    k + 1
                )));
            }
        }
        if self.attempts == 0 {
            return Err(IceError::BadArgument("--attempts must be at least 1".into()));
        }
        Ok(())
    }
}

/// Nodes that can hold bubbles: nodes instancing a closed triangle mesh.
pub fn closed_mesh_nodes(scene: &Scene) -> Vec<usize> {
    (0..scene.nodes.len())
        .filter(|&i| {
            scene.nodes[i].instance.as_ref().is_some_and(
                |inst| matches!(&scene.geometries[inst.geometry].shape, Shape::Mesh(m) if m.is_closed()),
            )
        })
        .collect()
}

/// One bubble in world space.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Bubble {
    centre: DVec3,
    radius: f64,
}

/// Scatters bubbles inside the nodes `pieces` (each a closed mesh) and adds them to `scene` as
/// child nodes of their pieces. Returns, per cloud, how many were requested and kept.
pub fn add_bubbles(
    scene: &mut Scene,
    pieces: &[usize],
    options: &BubbleOptions,
) -> Result<Vec<CloudReport>, IceError> {
    options.validate()?;
    if pieces.is_empty() {
        return Err(IceError::NoTarget(
            "no piece to put bubbles in (no node with a closed mesh matched)".into(),
        ));
    }
    let mut solids = Vec::with_capacity(pieces.len());
    let (mut total_volume, mut moment) = (0.0, DVec3::ZERO);
    for &p in pieces {
        let node = &scene.nodes[p];
        let inst = node
            .instance
            .as_ref()
            .ok_or_else(|| IceError::NoTarget(format!("node `{}` has no geometry", node.name)))?;
        let geometry = &scene.geometries[inst.geometry];
        let Shape::Mesh(mesh) = &geometry.shape else {
            return Err(IceError::NoTarget(format!(
                "node `{}` is a sphere, not a mesh",
                node.name
            )));
        };
        if !mesh.is_closed() {
            return Err(IceError::OpenMesh {
                node: node.name.clone(),
                geometry: geometry.id.clone(),
            });
        }
        let (v, c) = volume_and_centroid(mesh);
        let v = v * node.world.determinant().abs();
        total_volume += v;
        moment += v * node.world.transform_point3(c);
        solids.push(Solid::new(mesh, &node.world));
    }
    let centre_of_mass = moment / total_volume;

    let mut existing: Vec<Bubble> = existing_spheres(scene);
    let mut rng = ChaCha8Rng::seed_from_u64(options.seed);
    let mut reports = Vec::with_capacity(options.clouds.len());
    let mut placed: Vec<(usize, Bubble)> = Vec::new();
    for cloud in &options.clouds {
        let mean = match cloud.mean {
            CloudMean::Point(p) => p,
            CloudMean::CentreOfMass => centre_of_mass,
        };
        let mut kept = 0;
        for _ in 0..cloud.count {
            for _ in 0..options.attempts {
                let offset = DVec3::new(
                    StandardNormal.sample(&mut rng),
                    StandardNormal.sample(&mut rng),
                    StandardNormal.sample(&mut rng),
                );
                let candidate = Bubble {
                    centre: mean + cloud.sigma * offset,
                    radius: options.radius.sample(&mut rng),
                };
                if options.no_overlap
                    && existing
                        .iter()
                        .any(|b| b.centre.distance(candidate.centre) < b.radius + candidate.radius)
                {
                    continue;
                }
                let home = solids.iter().position(|s| s.contains(candidate.centre));
                let Some(home) = home else { continue };
                if solids[home].distance_to_surface(candidate.centre) < candidate.radius {
                    continue;
                }
                existing.push(candidate);
                placed.push((pieces[home], candidate));
                kept += 1;
                break;
            }
        }
        reports.push(CloudReport {
            requested: cloud.count,
            kept,
        });
    }

    let air = air_material(scene);
    let first_number = scene
        .nodes
        .iter()
        .filter(|n| n.name.starts_with("bubble."))
        .count();
    for (k, (piece, bubble)) in placed.into_iter().enumerate() {
        let number = first_number + k + 1;
        let piece_world = scene.nodes[piece].world;
        let local = piece_world.inverse() * DMat4::from_translation(bubble.centre);
        let world = piece_world * local;
        // The node's scale (inherited from the piece) multiplies the radius: undo it.
        let radius = bubble.radius / world.determinant().abs().cbrt();
        let mut proxy = icosphere(radius, 0);
        proxy.groups = vec![AIR.to_string()];
        scene.geometries.push(Geometry {
            id: unique_id(scene, &format!("bubble_{number:04}-mesh")),
            name: format!("bubble.{number:04}"),
            shape: Shape::Sphere {
                radius,
                proxy: Some(proxy),
            },
        });
        scene.nodes.push(Node {
            name: format!("bubble.{number:04}"),
            id: unique_id(scene, &format!("bubble_{number:04}")),
            parent: Some(piece),
            local,
            world,
            instance: Some(GeometryInstance {
                geometry: scene.geometries.len() - 1,
                materials: vec![Some(air)],
            }),
        });
    }
    Ok(reports)
}

/// World-space spheres already in the scene (earlier bubbles), so new ones can avoid them.
fn existing_spheres(scene: &Scene) -> Vec<Bubble> {
    (0..scene.nodes.len())
        .filter_map(|i| scene.world_sphere(i))
        .map(|(centre, radius)| Bubble { centre, radius })
        .collect()
}

/// Index of the material `air`, added as glass of IOR 1.0 when the scene has none.
fn air_material(scene: &mut Scene) -> usize {
    if let Some(i) = scene.materials.iter().position(|m| m.id == AIR || m.name == AIR) {
        return i;
    }
    scene.materials.push(Material {
        id: AIR.into(),
        name: AIR.into(),
        kind: MaterialKind::Glass {
            tint: [1.0; 3],
            ior: 1.0,
        },
        ior: Some(1.0),
    });
    scene.materials.len() - 1
}

/// `base`, or `base.1`, `base.2`, … if a node or geometry already uses it.
fn unique_id(scene: &Scene, base: &str) -> String {
    let taken =
        |id: &str| scene.nodes.iter().any(|n| n.id == id) || scene.geometries.iter().any(|g| g.id == id);
    if !taken(base) {
        return base.to_string();
    }
    (1..)
        .map(|k| format!("{base}.{k}"))
        .find(|id| !taken(id))
        .expect("some suffix is free")
}
