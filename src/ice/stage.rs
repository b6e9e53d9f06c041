//! A Cornell box around an object: walls, an area light and a camera, for scenes that have none.
//!
//! The box is sized from the object's bounds so that any object can be staged: a cube room whose
//! side is [`ROOM_FACTOR`] times the object's largest extent, centred on the object horizontally,
//! standing on `floor_z`. Walls are open quads (one-sided geometry; opaque surfaces reflect on
//! both sides): white floor, ceiling and back wall, red left wall (−x), green right wall (+x), the
//! front (−y) open towards the camera. Reflectances are those of the classic Cornell box. A square
//! area light a quarter of the room wide hangs just under the ceiling, facing down; the camera
//! looks along +y (Blender's front view) through the open side and sees the whole room.

use glam::{DMat4, DVec3};

use crate::scene::{
    AreaShape, Camera, Geometry, GeometryInstance, Light, LightKind, Material, MaterialKind, Node, Scene,
    Shape, TriMesh,
};

/// Room side / largest object extent.
pub const ROOM_FACTOR: f64 = 2.0;
/// Horizontal field of view of the camera, degrees.
pub const CAMERA_XFOV_DEG: f64 = 40.0;
/// Radiance of the area light, W/(m² sr) (white, times `LIGHT_COLOR`).
pub const LIGHT_RADIANCE: f64 = 15.0;
/// A warm white, like the classic box's light.
pub const LIGHT_COLOR: [f64; 3] = [1.0, 0.85, 0.65];

/// Everything a stage adds to a scene. `nodes` refer to `geometries` and `materials` by their
/// index in these vectors; [`Stage::add_to`] offsets them into a scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Stage {
    pub geometries: Vec<Geometry>,
    pub nodes: Vec<Node>,
    pub materials: Vec<Material>,
    pub light: Light,
    pub camera: Camera,
}

/// A Cornell box framing the object with world bounds `lo`..`hi`, its floor at `floor_z`.
pub fn cornell_stage(lo: DVec3, hi: DVec3, floor_z: f64) -> Stage {
    let extent = (hi - lo).max_element().max(hi.z - floor_z).max(1e-6);
    let side = ROOM_FACTOR * extent;
    let c = (lo + hi) / 2.0;
    let (x0, x1) = (c.x - side / 2.0, c.x + side / 2.0);
    let (y0, y1) = (c.y - side / 2.0, c.y + side / 2.0);
    let (z0, z1) = (floor_z, floor_z + side);
    let p = DVec3::new;
    // Each wall: four corners counter-clockwise seen from inside the room, and its material.
    let walls: [(&str, [DVec3; 4], usize); 5] = [
        (
            "floor",
            [p(x0, y0, z0), p(x1, y0, z0), p(x1, y1, z0), p(x0, y1, z0)],
            0,
        ),
        (
            "ceiling",
            [p(x0, y0, z1), p(x0, y1, z1), p(x1, y1, z1), p(x1, y0, z1)],
            0,
        ),
        (
            "back_wall",
            [p(x0, y1, z0), p(x1, y1, z0), p(x1, y1, z1), p(x0, y1, z1)],
            0,
        ),
        (
            "left_wall",
            [p(x0, y0, z0), p(x0, y1, z0), p(x0, y1, z1), p(x0, y0, z1)],
            1,
        ),
        (
            "right_wall",
            [p(x1, y0, z0), p(x1, y0, z1), p(x1, y1, z1), p(x1, y1, z0)],
            2,
        ),
    ];
    let material = |name: &str, reflectance: [f64; 3]| Material {
        id: name.into(),
        name: name.into(),
        kind: MaterialKind::Lambert { reflectance },
        ior: None,
    };
    let materials = vec![
        material("stage_white", [0.73, 0.73, 0.73]),
        material("stage_red", [0.63, 0.065, 0.05]),
        material("stage_green", [0.14, 0.45, 0.09]),
    ];
    let mut geometries = Vec::new();
    let mut nodes = Vec::new();
    for (name, q, m) in walls {
        geometries.push(Geometry {
            id: format!("stage_{name}-mesh"),
            name: format!("stage_{name}"),
            shape: Shape::Mesh(TriMesh {
                positions: q.to_vec(),
                triangles: vec![[0, 1, 2], [0, 2, 3]],
                triangle_group: vec![0, 0],
                groups: vec![materials[m].id.clone()],
            }),
        });
        nodes.push(Node {
            name: format!("stage_{name}"),
            id: format!("stage_{name}"),
            parent: None,
            local: DMat4::IDENTITY,
            world: DMat4::IDENTITY,
            instance: Some(GeometryInstance {
                geometry: geometries.len() - 1,
                materials: vec![Some(m)],
            }),
        });
    }
    let light_side = side / 4.0;
    let area = light_side * light_side;
    let light = Light {
        name: "stage_light".into(),
        kind: LightKind::Area {
            shape: AreaShape::Square,
            size_x: light_side,
            size_y: light_side,
        },
        color: LIGHT_COLOR,
        // L = P / (π A)  ⇒  P = π A L.
        power_w: std::f64::consts::PI * area * LIGHT_RADIANCE,
        // Local −Z is world −Z: the light faces the floor.
        world: DMat4::from_translation(p(c.x, c.y, z1 - 1e-3 * side)),
    };
    // Far enough back that the whole room (side × side) fits the horizontal field of view.
    let distance = (side / 2.0) / (CAMERA_XFOV_DEG.to_radians() / 2.0).tan();
    let eye = p(c.x, y0 - distance, z0 + side / 2.0);
    // Camera local axes: x → world x, y (up) → world z, −z (view) → world +y.
    let camera = Camera {
        name: "stage_camera".into(),
        world: DMat4::from_translation(eye) * DMat4::from_rotation_x(std::f64::consts::FRAC_PI_2),
        xfov_deg: CAMERA_XFOV_DEG,
        aspect_ratio: 1.0,
    };
    Stage {
        geometries,
        nodes,
        materials,
        light,
        camera,
    }
}

impl Stage {
    /// Appends the walls, their materials and the light to `scene`, and sets its camera.
    pub fn add_to(self, scene: &mut Scene) {
        let (g0, m0) = (scene.geometries.len(), scene.materials.len());
        scene.geometries.extend(self.geometries);
        scene.materials.extend(self.materials);
        scene.nodes.extend(self.nodes.into_iter().map(|mut n| {
            if let Some(inst) = &mut n.instance {
                inst.geometry += g0;
                inst.materials.iter_mut().flatten().for_each(|m| *m += m0);
            }
            n
        }));
        scene.lights.push(self.light);
        scene.camera = Some(self.camera);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_looks_into_the_room_and_sees_the_object() {
        let (lo, hi) = (DVec3::new(-0.1, -0.1, 0.0), DVec3::new(0.1, 0.1, 0.15));
        let s = cornell_stage(lo, hi, 0.0);
        let cam = &s.camera;
        assert!((cam.forward() - DVec3::Y).length() < 1e-12);
        assert!((cam.up() - DVec3::Z).length() < 1e-12);
        // The object's corners are within the horizontal field of view.
        let half = (cam.xfov_deg.to_radians() / 2.0).tan();
        for corner in [lo, hi, DVec3::new(lo.x, hi.y, hi.z)] {
            let d = corner - cam.position();
            assert!(d.y > 0.0 && (d.x / d.y).abs() < half && (d.z / d.y).abs() < half);
        }
        // The light faces down from just under the ceiling, with the radiance we asked for.
        let LightKind::Area { size_x, size_y, .. } = s.light.kind else {
            panic!()
        };
        let radiance = s.light.power_w / (std::f64::consts::PI * size_x * size_y);
        assert!((radiance - LIGHT_RADIANCE).abs() < 1e-9);
        assert!((s.light.world.transform_vector3(-DVec3::Z) + DVec3::Z).length() < 1e-12);
        // The floor's normal points up (into the room).
        let Shape::Mesh(floor) = &s.geometries[0].shape else {
            panic!()
        };
        let [a, b, c] = floor.triangles[0].map(|i| floor.positions[i as usize]);
        assert!((b - a).cross(c - a).z > 0.0);
    }
}
