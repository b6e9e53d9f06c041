//! From scene materials to what the integrator needs at a surface.
//!
//! Opaque surfaces (diffuse, mirror, conductor) reflect on both sides: the normal is turned towards
//! the viewer. A dielectric keeps its geometric normal, so the side the ray arrives from tells
//! inside from outside, and knows both its IORs: inside is its material's IOR, outside is the IOR
//! of the dielectric its node sits in (the nearest ancestor with geometry, if that is a
//! dielectric; an air bubble inside an ice piece: 1.0 inside, 1.31 outside), else air (1.0).
//! An unbound material is a neutral grey diffuse (0.8).

use glam::Vec3A;

use super::bsdf::Bsdf;
use crate::scene::{MaterialKind, Scene};

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Surface {
    /// Reflects on both sides.
    Opaque(Bsdf),
    /// Its normal separates inside from outside (`eta` = inside / outside IOR).
    Dielectric(Bsdf),
    /// Emits `radiance` from its front side and absorbs everything.
    Emitter(Vec3A),
}

const UNBOUND_GREY: f32 = 0.8;

fn rgb(c: [f64; 3]) -> Vec3A {
    Vec3A::new(c[0] as f32, c[1] as f32, c[2] as f32)
}

/// The IOR of a dielectric material, `None` for others.
fn dielectric_ior(kind: &MaterialKind) -> Option<f64> {
    match *kind {
        MaterialKind::Glass { ior, .. } | MaterialKind::RoughGlass { ior, .. } => Some(ior),
        _ => None,
    }
}

/// The IOR around `node`: its nearest ancestor with geometry decides.
pub fn outside_ior(scene: &Scene, node: usize) -> f64 {
    let mut parent = scene.nodes[node].parent;
    while let Some(p) = parent {
        if let Some(inst) = &scene.nodes[p].instance {
            return inst
                .materials
                .iter()
                .flatten()
                .find_map(|&m| dielectric_ior(&scene.materials[m].kind))
                .unwrap_or(1.0);
        }
        parent = scene.nodes[p].parent;
    }
    1.0
}

/// The surface for material `material` (or unbound) on a node whose outside IOR is `outside`.
pub fn surface(scene: &Scene, material: Option<usize>, outside: f64) -> Surface {
    let Some(m) = material.and_then(|m| scene.materials.get(m)) else {
        return Surface::Opaque(Bsdf::Lambert {
            reflectance: Vec3A::splat(UNBOUND_GREY),
        });
    };
    match m.kind {
        MaterialKind::Lambert { reflectance } => Surface::Opaque(Bsdf::Lambert {
            reflectance: rgb(reflectance),
        }),
        MaterialKind::Mirror { reflectance } => Surface::Opaque(Bsdf::Mirror {
            reflectance: rgb(reflectance),
        }),
        MaterialKind::Conductor {
            eta,
            k,
            alpha,
            distribution,
        } => Surface::Opaque(Bsdf::Conductor {
            eta: rgb(eta),
            k: rgb(k),
            alpha: alpha as f32,
            distribution,
        }),
        MaterialKind::Glass { tint, ior } => Surface::Dielectric(Bsdf::Dielectric {
            tint: rgb(tint),
            eta: (ior / outside) as f32,
        }),
        MaterialKind::RoughGlass {
            tint,
            ior,
            alpha,
            distribution,
        } => Surface::Dielectric(Bsdf::RoughDielectric {
            tint: rgb(tint),
            eta: (ior / outside) as f32,
            alpha: alpha as f32,
            distribution,
        }),
        MaterialKind::Emitter { radiance } => Surface::Emitter(rgb(radiance)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::{Geometry, GeometryInstance, Material, Node, Shape};
    use glam::DMat4;

    fn node(parent: Option<usize>, material: Option<usize>) -> Node {
        Node {
            name: String::new(),
            id: String::new(),
            parent,
            local: DMat4::IDENTITY,
            world: DMat4::IDENTITY,
            instance: Some(GeometryInstance {
                geometry: 0,
                materials: vec![material],
            }),
        }
    }

    #[test]
    fn bubble_in_ice_sees_ice_outside_and_ice_sees_air() {
        let mat = |kind| Material {
            id: String::new(),
            name: String::new(),
            kind,
            ior: None,
        };
        let scene = Scene {
            file: String::new(),
            up_axis: "Z_UP".into(),
            meter: 1.0,
            geometries: vec![Geometry {
                id: String::new(),
                name: String::new(),
                shape: Shape::Sphere {
                    radius: 1.0,
                    proxy: None,
                },
            }],
            nodes: vec![node(None, Some(0)), node(Some(0), Some(1))],
            materials: vec![
                mat(MaterialKind::Glass {
                    tint: [1.0; 3],
                    ior: 1.31,
                }),
                mat(MaterialKind::Glass {
                    tint: [1.0; 3],
                    ior: 1.0,
                }),
            ],
            lights: vec![],
            camera: None,
            warnings: Vec::new(),
        };
        assert_eq!(outside_ior(&scene, 0), 1.0);
        assert_eq!(outside_ior(&scene, 1), 1.31);
        let Surface::Dielectric(Bsdf::Dielectric { eta, .. }) = surface(&scene, Some(1), 1.31) else {
            panic!("bubble is a dielectric")
        };
        assert!((eta - 1.0 / 1.31).abs() < 1e-6);
        assert_eq!(
            surface(&scene, None, 1.0),
            Surface::Opaque(Bsdf::Lambert {
                reflectance: Vec3A::splat(0.8)
            })
        );
    }
}

/// The surfaces of one instance: one per primitive group of its geometry, and for emissive
/// triangles the index of the light that samples them.
#[derive(Debug, Clone)]
pub struct InstanceSurfaces {
    pub groups: Vec<Surface>,
    /// For each triangle, its group (empty for single-surface shapes: group 0).
    pub triangle_group: std::sync::Arc<[u32]>,
    /// For each triangle, its light index or `u32::MAX` (empty when nothing here is a sampled light).
    pub triangle_light: Vec<u32>,
}

impl InstanceSurfaces {
    pub fn single(surface: Surface, light: Option<u32>) -> InstanceSurfaces {
        InstanceSurfaces {
            groups: vec![surface],
            triangle_group: std::sync::Arc::from(Vec::new()),
            triangle_light: light.map_or(Vec::new(), |l| vec![l]),
        }
    }

    pub fn surface(&self, triangle: u32) -> &Surface {
        let g = self.triangle_group.get(triangle as usize).copied().unwrap_or(0);
        &self.groups[g as usize]
    }

    /// The light index that next-event estimation uses for this triangle, if any.
    pub fn light(&self, triangle: u32) -> Option<u32> {
        let i = if self.triangle_group.is_empty() {
            0
        } else {
            triangle as usize
        };
        self.triangle_light.get(i).copied().filter(|&l| l != u32::MAX)
    }
}
