//! What a bare scene is missing to render well. A scene of nothing but pieces (no lights, no
//! scenery) is staged in a Cornell box standing on the simulation's floor ([`cornell_stage`]:
//! coloured walls give the clear ice something to refract). Otherwise a scene without lights gets
//! a studio key and fill light, and one without scenery a floor. A scene without a camera gets one
//! that frames the whole motion. `icefall render` completes a still scene the same way
//! ([`complete_still`]).
//!
//! The camera needs the motion, so the simulation runs first (it is cheap next to rendering): the
//! bounds of every piece over every frame decide where the camera stands.

use glam::{DMat4, DVec3};

use crate::ice::stage::cornell_stage;
use crate::scene::{
    AreaShape, Camera, Geometry, GeometryInstance, Light, LightKind, Material, MaterialKind, Node, Scene,
    Shape, TriMesh,
};
use crate::sim::{SimError, SimParams, World};

/// Horizontal field of view of the default camera: Blender's default 50 mm lens on its 36 mm
/// sensor, 2·atan(18/50).
pub const DEFAULT_XFOV_DEG: f64 = 39.597_752_709_049_88;
/// Where the default camera looks from, as seen from the target: Blender's default camera
/// position (7.36, −6.93, 4.96) relative to the origin, a three-quarter view from above.
const VIEW_DIRECTION: DVec3 = DVec3::new(7.358_9, -6.925_8, 4.958_3);
/// The view into a Cornell stage: through its open front (−y), a little from above.
const STAGE_VIEW_DIRECTION: DVec3 = DVec3::new(0.0, -1.0, 0.3);
/// Share of the image height and width the motion may fill (the rest is margin).
const FILL: f64 = 0.9;
/// Reflectance of the default floor: a mid grey that the clear ice stands out against.
const FLOOR_REFLECTANCE: [f64; 3] = [0.5, 0.5, 0.5];
/// Irradiance the key light gives the middle of the floor (W/m²); with the fill and a 0.5 grey
/// floor, the floor comes out at about 40 % of white.
const KEY_IRRADIANCE: f64 = 2.5;
/// The fill light's power relative to the key's.
const FILL_RATIO: f64 = 0.35;

/// What [`complete_for_render`] added (each is said on stderr by the caller).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct Added {
    pub camera: bool,
    /// A Cornell box (walls and its light) around the motion.
    pub stage: bool,
    pub lights: bool,
    pub floor: bool,
}

impl Added {
    /// One line per addition, for stderr, each naming the scene `file`.
    pub fn lines(&self, file: &str, floor_z: f64) -> Vec<String> {
        let mut lines = Vec::new();
        if self.camera {
            lines.push(format!(
                "{file}: no camera; using one that frames all the geometry"
            ));
        }
        if self.stage {
            lines.push(format!(
                "{file}: no lights and no scenery; staging it in a Cornell box"
            ));
        }
        if self.lights {
            lines.push(format!("{file}: no lights; using a studio key and fill light"));
        }
        if self.floor {
            lines.push(format!(
                "{file}: nothing but pieces; adding a grey floor at z = {floor_z}"
            ));
        }
        lines
    }
}

/// Completes a still scene for `icefall render` as `icefall sim` completes an animation: the
/// pieces and the floor are the ones the simulation (with default parameters) would pick, and the
/// "motion" is the geometry where it was loaded. Returns what was added and the floor height.
pub fn complete_still(scene: &mut Scene, aspect: f64) -> Result<(Added, f64), SimError> {
    let world = World::from_scene(scene, &SimParams::default())?;
    let (pieces, floor_z) = (world.piece_nodes().to_vec(), world.floor_z());
    let rest: Vec<DMat4> = scene.nodes.iter().map(|n| n.world).collect();
    let Some(bounds) = motion_bounds(scene, [rest.as_slice()]) else {
        return Ok((Added::default(), floor_z));
    };
    Ok((
        complete_for_render(scene, &pieces, bounds, floor_z, aspect),
        floor_z,
    ))
}

/// Axis-aligned bounds of every geometry node over a sequence of poses (one world transform per
/// node per pose, as from [`Scene::posed_world_transforms`]); `None` for a scene without geometry.
pub fn motion_bounds<'a>(
    scene: &Scene,
    poses: impl IntoIterator<Item = &'a [DMat4]>,
) -> Option<(DVec3, DVec3)> {
    let mut bounds: Option<(DVec3, DVec3)> = None;
    let mut grow = |lo: DVec3, hi: DVec3| {
        bounds = Some(bounds.map_or((lo, hi), |(a, b)| (a.min(lo), b.max(hi))));
    };
    for world in poses {
        for (node, m) in scene.nodes.iter().zip(world) {
            let Some(inst) = &node.instance else { continue };
            let Some(geometry) = scene.geometries.get(inst.geometry) else {
                continue;
            };
            match &geometry.shape {
                Shape::Mesh(mesh) => {
                    if let Some((lo, hi)) = mesh.bounds(m) {
                        grow(lo, hi);
                    }
                }
                Shape::Sphere { radius, .. } => {
                    // The sphere's radius is scaled by the node: take the largest axis scale.
                    let c = m.transform_point3(DVec3::ZERO);
                    let scale = (0..3).map(|k| m.col(k).truncate().length()).fold(0.0, f64::max);
                    grow(c - radius * scale, c + radius * scale);
                }
            }
        }
    }
    bounds
}

/// A camera-to-world transform at `eye` looking at `target`, +Z up (the camera looks down its
/// local −Z with +Y up, as Blender's).
fn looking_at(eye: DVec3, target: DVec3) -> DMat4 {
    let back = (eye - target).normalize();
    // Straight down has no "right": any horizontal axis will do.
    let right = DVec3::Z.cross(back).try_normalize().unwrap_or(DVec3::X);
    let up = back.cross(right);
    DMat4::from_cols(
        right.extend(0.0),
        up.extend(0.0),
        back.extend(0.0),
        eye.extend(1.0),
    )
}

/// A camera looking from direction `view` (target to camera) at the centre of `lo..hi`, just far
/// enough that all eight corners of the box fall inside the central [`FILL`] of the image.
pub fn framing_camera(lo: DVec3, hi: DVec3, aspect: f64, view: DVec3) -> Camera {
    let centre = (lo + hi) * 0.5;
    let back = view.normalize();
    let forward = -back;
    let right = forward.cross(DVec3::Z).normalize();
    let up = right.cross(forward);
    let tan_x = (DEFAULT_XFOV_DEG.to_radians() * 0.5).tan() * FILL;
    let tan_y = tan_x / aspect;
    // A corner p at offset (a, b, e) along (right, up, forward) from the centre is at depth d + e
    // from a camera at distance d; it is in view when |a| ≤ tan_x (d + e) and |b| ≤ tan_y (d + e).
    let half = ((hi - lo) * 0.5).max(DVec3::splat(1e-6));
    let mut distance: f64 = 0.0;
    for k in 0..8 {
        let corner = DVec3::new(
            if k & 1 == 0 { -half.x } else { half.x },
            if k & 2 == 0 { -half.y } else { half.y },
            if k & 4 == 0 { -half.z } else { half.z },
        );
        let (a, b, e) = (corner.dot(right), corner.dot(up), corner.dot(forward));
        distance = distance.max(a.abs() / tan_x - e).max(b.abs() / tan_y - e);
    }
    Camera {
        name: "icefall default camera".into(),
        world: looking_at(centre + back * distance, centre),
        xfov_deg: DEFAULT_XFOV_DEG,
        aspect_ratio: aspect,
    }
}

/// A square area light of side `size` at `position` facing `target`, giving irradiance
/// `irradiance` (W/m²) to an upward-facing surface at `target`. A small one-sided area light of
/// power P seen from distance r at angle θ from the surface normal gives E = P cos θ / (π r²)
/// (its radiance P / (π A) times its solid angle A / r² times cos θ).
fn area_light(name: &str, position: DVec3, target: DVec3, size: f64, irradiance: f64) -> Light {
    let to_light = position - target;
    let r2 = to_light.length_squared();
    let cos_theta = to_light.normalize().z.max(0.1);
    Light {
        name: name.into(),
        kind: LightKind::Area {
            shape: AreaShape::Square,
            size_x: size,
            size_y: size,
        },
        color: [1.0, 1.0, 1.0],
        power_w: irradiance * std::f64::consts::PI * r2 / cos_theta,
        world: looking_at(position, target),
    }
}

/// Studio lighting for the motion `lo..hi` seen from the default view: a key light above and to
/// the left of the camera, a weaker fill light on the right, both large soft squares.
pub fn studio_lights(lo: DVec3, hi: DVec3, floor_z: f64) -> Vec<Light> {
    let centre = (lo + hi) * 0.5;
    let target = DVec3::new(centre.x, centre.y, floor_z);
    let radius = ((hi - lo).length() * 0.5).max(1e-3);
    let view = VIEW_DIRECTION.truncate().normalize();
    let place = |azimuth_deg: f64, elevation_deg: f64| {
        let (s, c) = azimuth_deg.to_radians().sin_cos();
        let horizontal = glam::DVec2::new(view.x * c - view.y * s, view.x * s + view.y * c);
        let (se, ce) = elevation_deg.to_radians().sin_cos();
        let distance = 3.0 * radius;
        centre + DVec3::new(horizontal.x * ce, horizontal.y * ce, se) * distance
    };
    vec![
        area_light(
            "icefall key light",
            place(50.0, 55.0),
            target,
            1.5 * radius,
            KEY_IRRADIANCE,
        ),
        area_light(
            "icefall fill light",
            place(-70.0, 30.0),
            target,
            2.0 * radius,
            KEY_IRRADIANCE * FILL_RATIO,
        ),
    ]
}

/// True when every geometry node is a piece or hangs under one (bubbles): the scene has no
/// scenery of its own, so the pieces would fall onto an invisible floor.
pub fn has_no_scenery(scene: &Scene, piece_nodes: &[usize]) -> bool {
    let mut moving = vec![false; scene.nodes.len()];
    for (i, node) in scene.nodes.iter().enumerate() {
        moving[i] = piece_nodes.contains(&i) || node.parent.is_some_and(|p| moving[p]);
    }
    scene
        .nodes
        .iter()
        .zip(&moving)
        .all(|(n, &m)| m || n.instance.is_none())
}

/// Adds a square floor at height `z`, centred under `lo..hi` and wide enough to reach past the
/// image edges at the default view (a matte grey Lambert, two triangles facing +Z).
pub fn add_floor(scene: &mut Scene, lo: DVec3, hi: DVec3, z: f64) {
    let centre = (lo + hi) * 0.5;
    let s = 20.0 * ((hi - lo).length() * 0.5).max(1e-3);
    let mesh = TriMesh {
        positions: vec![
            DVec3::new(-s, -s, 0.0),
            DVec3::new(s, -s, 0.0),
            DVec3::new(s, s, 0.0),
            DVec3::new(-s, s, 0.0),
        ],
        triangles: vec![[0, 1, 2], [0, 2, 3]],
        triangle_group: vec![0, 0],
        groups: vec!["floor".into()],
    };
    scene.geometries.push(Geometry {
        id: "icefall-floor-mesh".into(),
        name: "icefall floor".into(),
        shape: Shape::Mesh(mesh),
    });
    scene.materials.push(Material {
        id: "icefall-floor-material".into(),
        name: "icefall floor".into(),
        kind: MaterialKind::Lambert {
            reflectance: FLOOR_REFLECTANCE,
        },
        ior: None,
    });
    let world = DMat4::from_translation(DVec3::new(centre.x, centre.y, z));
    scene.nodes.push(Node {
        name: "icefall_floor".into(),
        id: "icefall_floor".into(),
        parent: None,
        local: world,
        world,
        instance: Some(GeometryInstance {
            geometry: scene.geometries.len() - 1,
            materials: vec![Some(scene.materials.len() - 1)],
        }),
    });
}

/// Completes `scene` for rendering: a Cornell stage around `motion` (the bounds of the pieces
/// over the whole simulation) when it has neither lights nor scenery, else studio lights when it
/// has no lights and a floor at `floor_z` when it has no scenery; a camera framing the motion
/// when it has none. New nodes go after the existing ones, so node indices (and the
/// simulation's deltas) stay valid.
pub fn complete_for_render(
    scene: &mut Scene,
    piece_nodes: &[usize],
    motion: (DVec3, DVec3),
    floor_z: f64,
    aspect: f64,
) -> Added {
    let (lo, hi) = motion;
    let mut added = Added::default();
    let bare = has_no_scenery(scene, piece_nodes);
    if bare && scene.lights.is_empty() {
        let camera = scene.camera.take();
        cornell_stage(lo, hi, floor_z).add_to(scene);
        // The stage's camera shows the whole room; the framing camera below shows the pieces.
        scene.camera = camera;
        added.stage = true;
    } else if bare {
        add_floor(scene, lo, hi, floor_z);
        added.floor = true;
    } else if scene.lights.is_empty() {
        scene.lights = studio_lights(lo, hi, floor_z);
        added.lights = true;
    }
    if scene.camera.is_none() {
        let view = if added.stage {
            STAGE_VIEW_DIRECTION
        } else {
            VIEW_DIRECTION
        };
        scene.camera = Some(framing_camera(lo, hi, aspect, view));
        added.camera = true;
    }
    added
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Where a world point lands on the image, in [-1, 1]² when in view.
    fn project(cam: &Camera, p: DVec3) -> (f64, f64) {
        let local = cam.world.inverse().transform_point3(p);
        let tan_x = (cam.xfov_deg.to_radians() * 0.5).tan();
        let tan_y = tan_x / cam.aspect_ratio;
        (local.x / (-local.z * tan_x), local.y / (-local.z * tan_y))
    }

    #[test]
    fn the_framing_camera_sees_every_corner_and_fills_the_frame() {
        let (lo, hi) = (DVec3::new(-1.0, -0.5, 0.0), DVec3::new(2.0, 1.5, 4.0));
        for aspect in [4.0 / 3.0, 16.0 / 9.0, 0.75] {
            let cam = framing_camera(lo, hi, aspect, VIEW_DIRECTION);
            let mut widest: f64 = 0.0;
            for k in 0..8 {
                let p = DVec3::new(
                    if k & 1 == 0 { lo.x } else { hi.x },
                    if k & 2 == 0 { lo.y } else { hi.y },
                    if k & 4 == 0 { lo.z } else { hi.z },
                );
                let (x, y) = project(&cam, p);
                assert!(
                    x.abs() <= FILL + 1e-9 && y.abs() <= FILL + 1e-9,
                    "{aspect}: {x} {y}"
                );
                widest = widest.max(x.abs()).max(y.abs());
            }
            // The distance is the smallest that fits, so some corner touches the margin.
            assert!((widest - FILL).abs() < 1e-9, "{aspect}: widest {widest}");
            // Looks at the centre, Z up on screen.
            let c = (lo + hi) * 0.5;
            let (x, y) = project(&cam, c);
            assert!(x.abs() < 1e-12 && y.abs() < 1e-12);
            assert!(cam.up().z > 0.5 && cam.forward().z < 0.0);
        }
    }

    #[test]
    fn studio_lights_give_the_floor_the_planned_irradiance() {
        let (lo, hi) = (DVec3::new(-1.0, -1.0, 0.0), DVec3::new(1.0, 1.0, 3.0));
        let lights = studio_lights(lo, hi, 0.0);
        let target = DVec3::new(0.0, 0.0, 0.0);
        let irradiance: Vec<f64> = lights
            .iter()
            .map(|l| {
                let pos = l.world.transform_point3(DVec3::ZERO);
                let facing = l.world.transform_vector3(-DVec3::Z).normalize();
                let to_target = (target - pos).normalize();
                assert!(facing.dot(to_target) > 0.999_999, "{} faces the target", l.name);
                let r2 = (pos - target).length_squared();
                l.power_w * (pos - target).normalize().z / (std::f64::consts::PI * r2)
            })
            .collect();
        assert!((irradiance[0] - KEY_IRRADIANCE).abs() < 1e-9, "{irradiance:?}");
        assert!((irradiance[1] - KEY_IRRADIANCE * FILL_RATIO).abs() < 1e-9);
        for l in &lights {
            assert!(
                l.world.transform_point3(DVec3::ZERO).z > hi.z * 0.5,
                "{} is up high",
                l.name
            );
        }
    }

    fn cube_scene() -> Scene {
        let positions = (0..8)
            .map(|k| DVec3::new((k & 1) as f64, ((k >> 1) & 1) as f64, ((k >> 2) & 1) as f64))
            .collect();
        Scene {
            file: "t.dae".into(),
            up_axis: "Z_UP".into(),
            meter: 1.0,
            geometries: vec![Geometry {
                id: "g".into(),
                name: "g".into(),
                shape: Shape::Mesh(TriMesh {
                    positions,
                    triangles: vec![[0, 1, 3]],
                    triangle_group: vec![0],
                    groups: vec![String::new()],
                }),
            }],
            nodes: vec![Node {
                name: "piece".into(),
                id: "piece".into(),
                parent: None,
                local: DMat4::IDENTITY,
                world: DMat4::IDENTITY,
                instance: Some(GeometryInstance {
                    geometry: 0,
                    materials: vec![None],
                }),
            }],
            materials: vec![],
            lights: vec![],
            camera: None,
            warnings: Vec::new(),
        }
    }

    #[test]
    fn motion_bounds_cover_every_pose() {
        let scene = cube_scene();
        let poses = [
            vec![DMat4::IDENTITY],
            vec![DMat4::from_translation(DVec3::new(0.0, 0.0, -5.0))],
        ];
        let (lo, hi) = motion_bounds(&scene, poses.iter().map(|p| p.as_slice())).unwrap();
        assert_eq!(lo, DVec3::new(0.0, 0.0, -5.0));
        // The one triangle uses vertices 0, 1, 3: x and y reach 1, z stays 0.
        assert_eq!(hi, DVec3::new(1.0, 1.0, 0.0));
    }

    #[test]
    fn a_bare_scene_is_staged_and_a_complete_one_left_alone() {
        let mut scene = cube_scene();
        let motion = (DVec3::ZERO, DVec3::ONE);
        let added = complete_for_render(&mut scene, &[0], motion, -0.5, 4.0 / 3.0);
        assert_eq!(
            added,
            Added {
                camera: true,
                stage: true,
                ..Added::default()
            }
        );
        assert_eq!(scene.lights.len(), 1);
        let floor = scene.nodes.iter().find(|n| n.name == "stage_floor").unwrap();
        let Shape::Mesh(mesh) = &scene.geometries[floor.instance.as_ref().unwrap().geometry].shape else {
            panic!("the stage floor is a mesh")
        };
        assert!(
            mesh.positions.iter().all(|p| p.z == -0.5),
            "the stage stands on the floor"
        );
        // The framing camera looks into the open front (−y) of the room.
        let cam = scene.camera.as_ref().unwrap();
        assert!(cam.forward().y > 0.9 && cam.name == "icefall default camera");
        let nodes = scene.nodes.len();
        let again = complete_for_render(&mut scene, &[0], motion, -0.5, 4.0 / 3.0);
        assert_eq!(again, Added::default());
        assert_eq!(scene.nodes.len(), nodes);
    }

    #[test]
    fn lights_without_scenery_get_a_floor_and_scenery_without_lights_get_studio_lights() {
        let motion = (DVec3::ZERO, DVec3::ONE);
        let mut lit = cube_scene();
        lit.lights = studio_lights(motion.0, motion.1, 0.0);
        let added = complete_for_render(&mut lit, &[0], motion, -0.5, 1.0);
        assert_eq!(
            added,
            Added {
                camera: true,
                floor: true,
                ..Added::default()
            }
        );
        assert_eq!(lit.nodes.last().unwrap().world.w_axis.z, -0.5);

        let mut staged = cube_scene();
        let added = complete_for_render(&mut staged, &[], motion, 0.0, 1.0);
        assert_eq!(
            added,
            Added {
                camera: true,
                lights: true,
                ..Added::default()
            }
        );
        assert_eq!(staged.lights.len(), 2);
    }

    #[test]
    fn bubbles_under_a_piece_are_not_scenery() {
        let mut scene = cube_scene();
        let mut bubble = scene.nodes[0].clone();
        bubble.parent = Some(0);
        scene.nodes.push(bubble);
        assert!(has_no_scenery(&scene, &[0]));
        assert!(!has_no_scenery(&scene, &[]));
    }
}
