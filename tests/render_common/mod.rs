//! Scenes built in code for the renderer's tests.
#![allow(dead_code)]

use glam::{DMat4, DVec3};
use icefall::scene::{
    Camera, Geometry, GeometryInstance, Light, Material, MaterialKind, Node, Scene, Shape, TriMesh,
};

/// An icosphere of radius 1 (closed, outward winding), `subdiv` times subdivided.
pub fn icosphere(subdiv: u32) -> TriMesh {
    icefall::scene::icosphere(1.0, subdiv)
}

/// An axis-aligned box from `lo` to `hi`, normals pointing out (or in, when `inward`).
pub fn cuboid(lo: DVec3, hi: DVec3, inward: bool) -> TriMesh {
    let mut mesh = icefall::scene::box_mesh(lo, hi);
    if inward {
        mesh.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    }
    mesh
}

/// A camera at `eye` looking at `target`, Blender-style (camera-to-world, looking down −Z).
pub fn camera(eye: DVec3, target: DVec3, xfov_deg: f64) -> Camera {
    let up = if (target - eye).normalize().z.abs() > 0.99 {
        DVec3::Y
    } else {
        DVec3::Z
    };
    Camera {
        name: "camera".into(),
        world: {
            let f = (target - eye).normalize();
            let r = f.cross(up).normalize();
            let u = r.cross(f);
            DMat4::from_cols(r.extend(0.0), u.extend(0.0), (-f).extend(0.0), eye.extend(1.0))
        },
        xfov_deg,
        aspect_ratio: 1.0,
    }
}

/// A scene being assembled: geometries, one node per geometry, materials.
#[derive(Default)]
pub struct SceneBuilder {
    pub geometries: Vec<Geometry>,
    pub nodes: Vec<Node>,
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
}

impl SceneBuilder {
    pub fn material(&mut self, kind: MaterialKind) -> usize {
        self.materials.push(Material {
            id: format!("m{}", self.materials.len()),
            name: String::new(),
            kind,
            ior: None,
        });
        self.materials.len() - 1
    }

    /// Adds a node instancing `shape` with one material, under `parent`; returns the node index.
    pub fn node(&mut self, shape: Shape, world: DMat4, material: usize, parent: Option<usize>) -> usize {
        self.geometries.push(Geometry {
            id: format!("g{}", self.geometries.len()),
            name: String::new(),
            shape,
        });
        let local = parent.map_or(world, |p| self.nodes[p].world.inverse() * world);
        self.nodes.push(Node {
            name: format!("n{}", self.nodes.len()),
            id: format!("n{}", self.nodes.len()),
            parent,
            local,
            world,
            instance: Some(GeometryInstance {
                geometry: self.geometries.len() - 1,
                materials: vec![Some(material)],
            }),
        });
        self.nodes.len() - 1
    }

    pub fn build(self, camera: Camera) -> Scene {
        Scene {
            file: "test".into(),
            up_axis: "Z_UP".into(),
            meter: 1.0,
            geometries: self.geometries,
            nodes: self.nodes,
            materials: self.materials,
            lights: self.lights,
            camera: Some(camera),
            warnings: Vec::new(),
        }
    }
}

/// Mean and standard error of the mean of per-pixel values (pixels are independent estimates).
pub fn mean_and_error(values: &[f64]) -> (f64, f64) {
    let n = values.len() as f64;
    let mean = values.iter().sum::<f64>() / n;
    let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, (var / n).sqrt())
}
