use glam::{DMat4, DVec3};

/// Everything icefall knows about a loaded scene, in Z-up metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The file this scene was read from (for messages and `info`).
    pub file: String,
    /// The `<up_axis>` the file declared ("Z_UP", "Y_UP" or "X_UP"); the data is already Z up.
    pub up_axis: String,
    /// The `<unit meter>` the file declared; the data is already in metres.
    pub meter: f64,
    pub geometries: Vec<Geometry>,
    /// The node tree, flattened; a parent always comes before its children.
    pub nodes: Vec<Node>,
    pub materials: Vec<Material>,
    pub lights: Vec<Light>,
    pub camera: Option<Camera>,
    /// What the reader read but could not use (skipped primitives, unsupported extensions):
    /// one sentence each, for the command line to show.
    pub warnings: Vec<String>,
}

/// A `<geometry>`: a triangle mesh or an analytic sphere, in its own local coordinates.
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    pub id: String,
    pub name: String,
    pub shape: Shape,
}

#[derive(Debug, Clone, PartialEq)]
pub enum Shape {
    Mesh(TriMesh),
    /// An analytic sphere centred on the local origin (the CGL `<sphere><radius>` extra).
    /// `proxy` is an optional tessellated stand-in that a writer emits for Blender.
    Sphere {
        radius: f64,
        proxy: Option<TriMesh>,
    },
}

/// An indexed triangle mesh. Triangles that share a position index share the vertex, so a
/// watertight mesh has every edge used by exactly two triangles.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TriMesh {
    pub positions: Vec<DVec3>,
    pub triangles: Vec<[u32; 3]>,
    /// For each triangle, the index of its primitive block in `groups`.
    pub triangle_group: Vec<u32>,
    /// One entry per primitive block: its material symbol (the `material` attribute), maybe "".
    pub groups: Vec<String>,
}

/// A `<node>`. `world` = parent's `world` · `local`, already converted to Z-up metres.
#[derive(Debug, Clone, PartialEq)]
pub struct Node {
    pub name: String,
    pub id: String,
    pub parent: Option<usize>,
    pub local: DMat4,
    pub world: DMat4,
    /// The geometry this node instances, if any (one per node: a COLLADA node with several
    /// `<instance_geometry>` is split into child nodes by the reader).
    pub instance: Option<GeometryInstance>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct GeometryInstance {
    /// Index into `Scene::geometries`.
    pub geometry: usize,
    /// Per primitive group of the geometry, the bound material (index into `Scene::materials`),
    /// or `None` when unbound (the renderer uses a neutral grey diffuse). An analytic sphere has
    /// exactly one entry (the first `<instance_material>`), whatever its proxy's groups.
    pub materials: Vec<Option<usize>>,
}

/// How light interacts with a surface. Colours are linear RGB.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum MaterialKind {
    Lambert {
        reflectance: [f64; 3],
    },
    Mirror {
        reflectance: [f64; 3],
    },
    /// Smooth dielectric; `ior` is inside the surface (the side its normal points away from).
    Glass {
        tint: [f64; 3],
        ior: f64,
    },
    RoughGlass {
        tint: [f64; 3],
        ior: f64,
        alpha: f64,
        distribution: Distribution,
    },
    /// A rough metal with complex IOR `eta + i k` per channel.
    Conductor {
        eta: [f64; 3],
        k: [f64; 3],
        alpha: f64,
        distribution: Distribution,
    },
    /// A diffuse emitter of the given radiance (W/(m² sr) per channel), black otherwise.
    Emitter {
        radiance: [f64; 3],
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Distribution {
    Beckmann,
    Ggx,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Material {
    pub id: String,
    pub name: String,
    pub kind: MaterialKind,
    /// The `<index_of_refraction>` the file carried, kept so a writer can put it back.
    pub ior: Option<f64>,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Light {
    pub name: String,
    pub kind: LightKind,
    /// Linear RGB colour multiplying the power.
    pub color: [f64; 3],
    /// Power in watts (Blender's `energy`). A one-sided area light of area A emits radiance
    /// `power_w / (π A) · color`; a point light has intensity `power_w / (4π) · color`.
    pub power_w: f64,
    /// Light-to-world transform. Lights face their local −Z.
    pub world: DMat4,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub enum LightKind {
    Point,
    /// A directional light along local −Z; `power_w` is irradiance in W/m².
    Sun,
    Spot {
        angle_deg: f64,
        blend: f64,
    },
    /// A one-sided area light in the local XY plane, centred on the origin. `size_x`, `size_y` are
    /// full side lengths (diameters for disk and ellipse), already scaled by the node transform.
    Area {
        shape: AreaShape,
        size_x: f64,
        size_y: f64,
    },
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum AreaShape {
    Square,
    Rectangle,
    Disk,
    Ellipse,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    pub name: String,
    /// Camera-to-world transform; the camera looks down its local −Z with +Y up.
    pub world: DMat4,
    /// Horizontal field of view in degrees (derived from `yfov` and the aspect when only that exists).
    pub xfov_deg: f64,
    /// Width / height of the film the scene was set up for.
    pub aspect_ratio: f64,
}

impl Camera {
    pub fn position(&self) -> DVec3 {
        self.world.transform_point3(DVec3::ZERO)
    }
    pub fn forward(&self) -> DVec3 {
        self.world.transform_vector3(-DVec3::Z).normalize()
    }
    pub fn up(&self) -> DVec3 {
        self.world.transform_vector3(DVec3::Y).normalize()
    }
}

impl Scene {
    /// A scene with nothing in it, in Z-up metres, named after `file` in messages.
    pub fn empty(file: &str) -> Scene {
        Scene {
            file: file.to_string(),
            up_axis: "Z_UP".into(),
            meter: 1.0,
            geometries: Vec::new(),
            nodes: Vec::new(),
            materials: Vec::new(),
            lights: Vec::new(),
            camera: None,
            warnings: Vec::new(),
        }
    }

    /// The world centre and radius of node `node` when it instances an analytic sphere (a bubble).
    /// The radius is scaled by the cube root of the transform's volume scale: exact for a uniform
    /// scale, the equal-volume sphere otherwise.
    pub fn world_sphere(&self, node: usize) -> Option<(DVec3, f64)> {
        let n = &self.nodes[node];
        match self.geometries[n.instance.as_ref()?.geometry].shape {
            Shape::Sphere { radius, .. } => Some((
                n.world.transform_point3(DVec3::ZERO),
                radius * n.world.determinant().abs().cbrt(),
            )),
            Shape::Mesh(_) => None,
        }
    }

    /// World transforms of every node after some nodes were moved: `moved` pairs a node index with
    /// a delta transform (loaded world space → current world space). A moved node carries its
    /// descendants along (bubbles are children of their piece).
    pub fn posed_world_transforms(&self, moved: &[(usize, DMat4)]) -> Vec<DMat4> {
        let mut delta: Vec<Option<DMat4>> = vec![None; self.nodes.len()];
        for &(node, d) in moved {
            delta[node] = Some(d);
        }
        // Parents come before children, so one forward pass propagates a parent's delta.
        for i in 0..self.nodes.len() {
            if delta[i].is_none()
                && let Some(p) = self.nodes[i].parent
            {
                delta[i] = delta[p];
            }
        }
        self.nodes
            .iter()
            .zip(delta)
            .map(|(n, d)| d.map_or(n.world, |d| d * n.world))
            .collect()
    }
}

impl Scene {
    /// A copy of the scene whose nodes sit at the given world transforms (one per node, as from
    /// [`Scene::posed_world_transforms`]); local transforms are recomputed from the parents.
    pub fn with_world_transforms(&self, world: &[DMat4]) -> Scene {
        let mut out = self.clone();
        for (i, node) in out.nodes.iter_mut().enumerate() {
            node.world = world[i];
            node.local = match node.parent {
                Some(p) => world[p].inverse() * world[i],
                None => world[i],
            };
        }
        out
    }
}
