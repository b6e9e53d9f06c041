//! The COLLADA reader on hand-written fixtures in each dialect (tests/fixtures/handwritten/),
//! against values computed by hand from the files (the comments show the arithmetic).

use std::f64::consts::PI;
use std::path::PathBuf;

use glam::{DMat4, DVec3};
use icefall::cli::info::Info;
use icefall::scene::{AreaShape, LightKind, MaterialKind, Scene, Shape, collada_read};

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/handwritten")
        .join(name)
}

fn load(name: &str) -> Scene {
    collada_read::read_file(&fixture(name)).unwrap_or_else(|e| panic!("{e}"))
}

fn close(a: [f64; 3], b: [f64; 3]) -> bool {
    a.iter()
        .zip(b)
        .all(|(x, y)| (x - y).abs() <= 1e-9 * (1.0 + y.abs()))
}

#[track_caller]
fn assert_close(a: [f64; 3], b: [f64; 3]) {
    assert!(close(a, b), "{a:?} != {b:?}");
}

#[track_caller]
fn assert_bbox(info: &Info, node: usize, name: &str, lo: [f64; 3], hi: [f64; 3]) {
    let n = &info.nodes[node];
    assert_eq!(n.name, name);
    assert_close(n.bbox_min.unwrap(), lo);
    assert_close(n.bbox_max.unwrap(), hi);
}

fn light<'a>(scene: &'a Scene, name: &str) -> &'a icefall::scene::Light {
    scene.lights.iter().find(|l| l.name == name).unwrap()
}

fn facing(world: &DMat4) -> [f64; 3] {
    world.transform_vector3(-DVec3::Z).to_array()
}

#[test]
fn blender_matrix_export() {
    let scene = load("blender_matrix.dae");
    let info = Info::of(&scene);
    assert_eq!((scene.up_axis.as_str(), scene.meter), ("Z_UP", 1.0));
    assert_eq!(info.nodes.len(), 2);
    // Matrix rows [0 -1 0 .2; 2 0 0 .1; 0 0 1 1.4]: x' = -y + .2, y' = 2x + .1, z' = z + 1.4.
    assert_bbox(&info, 0, "ice_000", [-0.3, -0.9, 0.9], [0.7, 1.1, 1.9]);
    assert_eq!((info.nodes[0].triangles, info.nodes[0].closed), (12, true));
    assert_eq!(info.nodes[0].material.as_deref(), Some("ice"));
    assert_bbox(&info, 1, "Floor", [-2.0, -2.0, 0.0], [2.0, 2.0, 0.0]);
    assert_eq!((info.nodes[1].triangles, info.nodes[1].closed), (4, false));

    // Two primitive blocks, each bound to its own material.
    let floor = scene.nodes.iter().find(|n| n.name == "Floor").unwrap();
    let instance = floor.instance.as_ref().unwrap();
    let Shape::Mesh(mesh) = &scene.geometries[instance.geometry].shape else {
        panic!()
    };
    assert_eq!(mesh.groups, ["white-material", "red-material"]);
    assert_eq!(mesh.triangle_group, [0, 0, 1, 1]);
    assert_eq!(mesh.triangles, [[0, 1, 4], [0, 4, 3], [1, 2, 5], [1, 5, 4]]);
    let names: Vec<_> = instance
        .materials
        .iter()
        .map(|m| scene.materials[m.unwrap()].name.as_str())
        .collect();
    assert_eq!(names, ["white", "red"]);

    // Materials in file order; Blender's glass comes out as lambert + ior.
    let m = &scene.materials;
    assert_eq!(
        m.iter().map(|m| m.name.as_str()).collect::<Vec<_>>(),
        ["ice", "white", "red", "lamp"]
    );
    assert_eq!(
        m[0].kind,
        MaterialKind::Lambert {
            reflectance: [1.0; 3]
        }
    );
    assert_eq!(m[0].ior, Some(1.31));
    assert_eq!(m[2].ior, None);
    assert_eq!(
        m[3].kind,
        MaterialKind::Emitter {
            radiance: [5.0, 4.0, 3.0]
        }
    );

    let area = light(&scene, "Area");
    assert_eq!(area.power_w, 200.0);
    assert_eq!(area.color, [1.0, 0.9, 0.8]);
    assert_eq!(
        area.kind,
        LightKind::Area {
            shape: AreaShape::Rectangle,
            size_x: 2.0,
            size_y: 1.0
        }
    );
    assert_close(
        area.world.transform_point3(DVec3::ZERO).to_array(),
        [0.0, 0.0, 3.98],
    );
    assert_close(facing(&area.world), [0.0, 0.0, -1.0]);
    assert_eq!(
        (light(&scene, "Point").kind, light(&scene, "Point").power_w),
        (LightKind::Point, 100.0)
    );
    assert_eq!(
        (light(&scene, "Sun").kind, light(&scene, "Sun").power_w),
        (LightKind::Sun, 3.0)
    );

    let cam = scene.camera.as_ref().unwrap();
    assert_eq!(cam.name, "Camera");
    assert_close(cam.position().to_array(), [0.0, -7.5, 2.0]);
    assert!((cam.forward() - DVec3::Y).length() < 1e-7);
    assert!((cam.up() - DVec3::Z).length() < 1e-7);
    assert_eq!((cam.xfov_deg, cam.aspect_ratio), (54.43223, 1.777778));
}

#[test]
fn decomposed_transforms_apply_in_document_order() {
    let info = Info::of(&load("decomposed.dae"));
    // T(1,2,3)·Rz(90)·S(2,1,1): x' = -y + 1, y' = 2x + 2, z' = z + 3.
    assert_bbox(&info, 0, "A", [0.5, 1.0, 2.5], [1.5, 3.0, 3.5]);
    // Rx(90)·T(0,0,5): the translation is rotated to (0,-5,0).
    assert_bbox(&info, 1, "B", [-0.5, -5.5, -0.5], [0.5, -4.5, 0.5]);
}

#[test]
fn parenting_under_a_rotated_scaled_empty() {
    let scene = load("parented.dae");
    let names: Vec<_> = scene.nodes.iter().map(|n| (n.name.as_str(), n.parent)).collect();
    assert_eq!(
        names,
        [
            ("Empty", None),
            ("Child", Some(0)),
            ("Grandchild", Some(1)),
            ("Lamp", Some(0)),
            ("Cam", Some(0))
        ]
    );
    for n in &scene.nodes {
        let expected = n.parent.map_or(n.local, |p| scene.nodes[p].world * n.local);
        assert!(n.world.abs_diff_eq(expected, 1e-12));
    }
    let info = Info::of(&scene);
    // Empty = T(0,0,1)·Rz(90)·S(2). Child cube at x = 1: (x, y, z) → (-2y, 2x, 2z + 1).
    assert_bbox(&info, 0, "Child", [-1.0, 1.0, 0.0], [1.0, 3.0, 2.0]);
    // Grandchild: half size .25 at (1, 0, 1) in the empty's frame → centre (0, 2, 3), half .5.
    assert_bbox(&info, 1, "Grandchild", [-0.5, 1.5, 2.5], [0.5, 2.5, 3.5]);

    // The lamp at z = 3 in the empty: (0, 0, 7); a 0.5 m square scaled by 2; rigid frame.
    let lamp = light(&scene, "Lamp");
    assert_eq!(
        lamp.kind,
        LightKind::Area {
            shape: AreaShape::Square,
            size_x: 1.0,
            size_y: 1.0
        }
    );
    assert_close(
        lamp.world.transform_point3(DVec3::ZERO).to_array(),
        [0.0, 0.0, 7.0],
    );
    assert_close(facing(&lamp.world), [0.0, 0.0, -1.0]);
    assert_close(lamp.world.transform_vector3(DVec3::X).to_array(), [0.0, 1.0, 0.0]);

    // Camera: Rx(90) at (0,-4,0) in the empty looks along +Y there, i.e. -X in the world.
    let cam = scene.camera.as_ref().unwrap();
    assert_close(cam.position().to_array(), [8.0, 0.0, 1.0]);
    assert_close(cam.forward().to_array(), [-1.0, 0.0, 0.0]);
    assert_close(cam.up().to_array(), [0.0, 0.0, 1.0]);
    // tan(xfov/2) = 1.5 · tan(15°)
    let xfov = 2.0 * (1.5 * 15f64.to_radians().tan()).atan().to_degrees();
    assert!((cam.xfov_deg - xfov).abs() < 1e-12);
    assert!(
        (cam.world.determinant() - 1.0).abs() < 1e-12,
        "the camera frame carries no scale"
    );
}

#[test]
fn blender_27x_polylist_and_lamps() {
    let scene = load("polylist_27x.dae");
    let info = Info::of(&scene);
    assert_bbox(&info, 0, "Cube", [-1.0, -1.0, 0.0], [1.0, 1.0, 2.0]);
    assert_eq!((info.nodes[0].triangles, info.nodes[0].closed), (12, true));
    assert_eq!(
        scene.materials[0].kind,
        MaterialKind::Lambert {
            reflectance: [0.64; 3]
        }
    );
    assert_eq!(light(&scene, "Lamp").kind, LightKind::Point);
    assert_close(
        light(&scene, "Lamp")
            .world
            .transform_point3(DVec3::ZERO)
            .to_array(),
        [4.076245, 1.005454, 5.903862],
    );
    assert_eq!(
        light(&scene, "Spot").kind,
        LightKind::Spot {
            angle_deg: 45.0,
            blend: 0.25
        }
    );
    assert_eq!(light(&scene, "Spot").power_w, 10.0);
    let cam = scene.camera.as_ref().unwrap();
    // Forward is minus the third matrix column, normalised.
    let f = DVec3::new(-0.6515582, 0.6141704, -0.4452714).normalize();
    assert!((cam.forward() - f).length() < 1e-9);
    assert_eq!(cam.aspect_ratio, 1.5);
}

#[test]
fn polygons_with_ngons_lines_and_plain_lights() {
    let scene = load("polygons_ngons.dae");
    let info = Info::of(&scene);
    // Two hexagons (4 triangles each) and six quads; the <lines> add nothing.
    assert_bbox(
        &info,
        0,
        "props[0]",
        [-1.0, -0.8660254, 0.5],
        [1.0, 0.8660254, 1.5],
    );
    assert_eq!((info.nodes[0].triangles, info.nodes[0].closed), (20, true));
    assert_eq!(info.nodes[0].material.as_deref(), Some("blue"));
    // The second <instance_geometry> of the node became its own child node.
    assert_bbox(&info, 1, "props[1]", [-3.0, -3.0, 0.5], [3.0, 3.0, 0.5]);
    assert_eq!(
        (info.nodes[1].triangles, info.nodes[1].material.as_deref()),
        (2, None)
    );
    assert_eq!(scene.nodes[2].parent, Some(0));
    // A strip of 4 (2 triangles, the second flipped back) and a fan of 5 (3 triangles).
    let strips = scene.nodes.iter().find(|n| n.name == "strips").unwrap();
    let Shape::Mesh(mesh) = &scene.geometries[strips.instance.as_ref().unwrap().geometry].shape else {
        panic!()
    };
    assert_eq!(
        mesh.triangles,
        [[0, 1, 2], [2, 1, 3], [1, 4, 3], [1, 3, 2], [1, 2, 0]]
    );
    assert_eq!(mesh.triangle_group, [0, 0, 1, 1, 1]);
    assert_bbox(&info, 2, "strips", [10.0, 0.0, 0.0], [12.0, 1.0, 0.0]);
    // A plain point light: power is the largest colour component. The ambient one is dropped.
    assert_eq!(scene.lights.len(), 1);
    assert_eq!(
        (scene.lights[0].power_w, scene.lights[0].color),
        (100.0, [1.0, 0.5, 0.25])
    );
    let cam = scene.camera.as_ref().unwrap();
    assert_close(cam.position().to_array(), [0.0, -5.0, 1.0]);
    assert_close(cam.forward().to_array(), [0.0, 1.0, 0.0]);
    assert_close(cam.up().to_array(), [0.0, 0.0, 1.0]);
    let aspect = 30f64.to_radians().tan() / 20f64.to_radians().tan();
    assert!((cam.aspect_ratio - aspect).abs() < 1e-12 && cam.xfov_deg == 60.0);
}

#[test]
fn maya_y_up_centimetres() {
    let scene = load("maya_yup_cm.dae");
    assert_eq!((scene.up_axis.as_str(), scene.meter), ("Y_UP", 0.01));
    let info = Info::of(&scene);
    // 100 × 50 × 20 cm box raised 25 cm along Y (up): Z-up metres (x, -z, y).
    assert_bbox(&info, 0, "pCube1", [-0.5, -0.1, 0.0], [0.5, 0.1, 0.5]);
    // Turned 90° about Y (up) and moved 2 m along X.
    assert_bbox(&info, 1, "pCube2", [1.9, -0.5, 0.0], [2.1, 0.5, 0.5]);
    assert!(info.nodes.iter().all(|n| n.closed && n.triangles == 12));
    // Node transforms stay rigid and in metres.
    let n = &scene.nodes[1];
    assert!((n.world.determinant() - 1.0).abs() < 1e-12);
    assert_close(n.world.w_axis.truncate().to_array(), [2.0, 0.0, 0.25]);
    // The textured lambert reads as neutral grey.
    assert_eq!(
        scene.materials[0].kind,
        MaterialKind::Lambert {
            reflectance: collada_read::NEUTRAL_GREY
        }
    );

    // The camera at (0, 100, 500) cm looks down the file's -Z: +Y in Z-up, +Z up.
    let cam = scene.camera.as_ref().unwrap();
    assert_close(cam.position().to_array(), [0.0, -5.0, 1.0]);
    assert_close(cam.forward().to_array(), [0.0, 1.0, 0.0]);
    assert_close(cam.up().to_array(), [0.0, 0.0, 1.0]);
    // Lights turned -90° about X point down the file's -Y: -Z in Z-up.
    let sun = light(&scene, "directionalLight1");
    assert_eq!(
        (sun.kind, sun.power_w, sun.color),
        (LightKind::Sun, 1.0, [1.0; 3])
    );
    assert_close(facing(&sun.world), [0.0, 0.0, -1.0]);
    let spot = light(&scene, "spotLight1");
    assert_eq!(
        (spot.kind, spot.power_w),
        (
            LightKind::Spot {
                angle_deg: 40.0,
                blend: 0.0
            },
            2.0
        )
    );
    assert_close(
        spot.world.transform_point3(DVec3::ZERO).to_array(),
        [0.0, 0.0, 3.0],
    );
    assert_close(facing(&spot.world), [0.0, 0.0, -1.0]);
}

#[test]
fn course_renderer_scene() {
    let scene = load("cgl_course.dae");
    let info = Info::of(&scene);
    let summary: Vec<_> = info
        .nodes
        .iter()
        .map(|n| (n.name.as_str(), n.kind, n.triangles))
        .collect();
    assert_eq!(
        summary,
        [
            ("glassball", "sphere", 0),
            ("mirrorball", "sphere", 0),
            ("goldball", "sphere", 8),
            ("floor", "mesh", 2),
            ("ice_proto", "mesh", 12),
            ("ice_proto_top", "mesh", 12),
            ("ice_proto", "mesh", 12),
            ("ice_proto_top", "mesh", 12),
        ]
    );
    assert_bbox(&info, 0, "glassball", [-0.8, -0.3, 0.0], [-0.2, 0.3, 0.6]);
    assert_bbox(&info, 1, "mirrorball", [0.2, -0.3, 0.0], [0.8, 0.3, 0.6]);
    // Radius 1 scaled by .25 at (0, .5, .25); the octahedron is kept as the sphere's proxy.
    assert_bbox(&info, 2, "goldball", [-0.25, 0.25, 0.0], [0.25, 0.75, 0.5]);
    // The prototype (scale .2, a child one unit up) copied under two parents.
    assert_bbox(&info, 4, "ice_proto", [-0.1, -0.6, 0.0], [0.1, -0.4, 0.2]);
    assert_bbox(&info, 5, "ice_proto_top", [-0.1, -0.6, 0.2], [0.1, -0.4, 0.4]);
    assert_bbox(&info, 6, "ice_proto", [0.4, -0.6, 0.0], [0.6, -0.4, 0.2]);
    assert_bbox(&info, 7, "ice_proto_top", [0.4, -0.6, 0.2], [0.6, -0.4, 0.4]);
    assert!(scene.nodes.iter().any(|n| n.name == "Eiswürfel_冰"));
    assert_eq!(scene.nodes.iter().filter(|n| n.id == "Sphere").count(), 2);
    let proto_parent = scene.nodes.iter().position(|n| n.name == "ice_b").unwrap();
    assert_eq!(scene.nodes[proto_parent + 1].parent, Some(proto_parent));

    let kind = |name: &str| scene.materials.iter().find(|m| m.name == name).unwrap().kind;
    assert_eq!(
        kind("glass"),
        MaterialKind::Glass {
            tint: [1.0; 3],
            ior: 1.5
        }
    );
    assert!(matches!(
        kind("frosted"),
        MaterialKind::RoughGlass {
            tint: [0.9, 0.95, 1.0],
            ior: 1.31,
            alpha: 0.2,
            ..
        }
    ));
    assert_eq!(
        kind("mirror"),
        MaterialKind::Mirror {
            reflectance: [0.9; 3]
        }
    );
    assert!(matches!(
        kind("gold"),
        MaterialKind::Conductor {
            eta: [0.143, 0.374, 1.442],
            k: [3.983, 2.385, 1.603],
            alpha: 0.25,
            ..
        }
    ));
    assert_eq!(kind("panel"), MaterialKind::Emitter { radiance: [10.0; 3] });
    assert_eq!(
        kind("walls"),
        MaterialKind::Lambert {
            reflectance: [0.3, 0.5, 0.7]
        }
    );
    assert_eq!(
        kind("lips"),
        MaterialKind::Lambert {
            reflectance: [0.8, 0.2, 0.2]
        }
    );

    // CGL area light: edges M·X = (.5,0,0), M·Y = (0,.25,0); radiance = colour, P = π·A.
    let l = &scene.lights[0];
    assert_eq!(
        l.kind,
        LightKind::Area {
            shape: AreaShape::Rectangle,
            size_x: 0.5,
            size_y: 0.25
        }
    );
    assert_eq!(l.color, [20.0, 18.0, 15.0]);
    assert!((l.power_w / (PI * 0.5 * 0.25) - 1.0).abs() < 1e-12);
    assert_close(facing(&l.world), [0.0, 0.0, -1.0]);

    let cam = scene.camera.as_ref().unwrap();
    assert_eq!(cam.aspect_ratio, collada_read::DEFAULT_ASPECT);
    let xfov = 2.0 * (16.0 / 9.0 * 20f64.to_radians().tan()).atan().to_degrees();
    assert!((cam.xfov_deg - xfov).abs() < 1e-12);
    assert_close(cam.forward().to_array(), [0.0, 1.0, 0.0]);
}

/// A minimal document around `visual_scene` children, with a unit cube `#cube`, a camera `#cam`
/// and a Blender area light `#lamp` (1 × 2, 10 W).
fn minimal(up_axis: &str, meter: f64, nodes: &str) -> String {
    format!(
        r##"<?xml version="1.0"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
<asset><unit meter="{meter}"/><up_axis>{up_axis}</up_axis></asset>
<library_cameras><camera id="cam"><optics><technique_common><perspective><xfov>90</xfov><aspect_ratio>2</aspect_ratio></perspective></technique_common></optics></camera></library_cameras>
<library_lights><light id="lamp"><technique_common><point><color>10 10 10</color></point></technique_common>
<extra><technique profile="blender"><type>4</type><energy>10</energy><area_shape>1</area_shape><area_size>1</area_size><area_sizey>2</area_sizey></technique></extra></light></library_lights>
<library_geometries><geometry id="cube"><mesh>
<source id="cube-pos"><float_array id="cube-pos-array" count="24">0 0 0 1 0 0 1 1 0 0 1 0 0 0 1 1 0 1 1 1 1 0 1 1</float_array>
<technique_common><accessor source="#cube-pos-array" count="8" stride="3"/></technique_common></source>
<vertices id="cube-vtx"><input semantic="POSITION" source="#cube-pos"/></vertices>
<triangles count="12"><input semantic="VERTEX" source="#cube-vtx" offset="0"/>
<p>0 3 2 0 2 1 4 5 6 4 6 7 0 1 5 0 5 4 2 3 7 2 7 6 0 4 7 0 7 3 1 2 6 1 6 5</p></triangles>
</mesh></geometry></library_geometries>
<library_visual_scenes><visual_scene id="s">
<node id="cube-node"><instance_geometry url="#cube"/></node>
{nodes}
</visual_scene></library_visual_scenes>
<scene><instance_visual_scene url="#s"/></scene>
</COLLADA>"##
    )
}

#[test]
fn up_axis_conversion_keeps_cameras_and_lights_looking_the_same_way() {
    // In each convention: a camera 5 units "in front" (towards the viewer), looking back at the
    // origin with "up" up, and a light 3 units up, facing down. In Z-up metres all of them must
    // come out identical: camera at (0, -5, 0)·s looking +Y with +Z up, light at (0, 0, 3)·s
    // facing -Z. The file's own camera convention (look down local -Z) is what makes this work.
    let cases = [
        // Z_UP: towards the viewer is -Y; a camera looking +Y is Rx(90).
        (
            "Z_UP",
            "<translate>0 -5 0</translate><rotate>1 0 0 90</rotate>",
            "<translate>0 0 3</translate>",
        ),
        // Y_UP: towards the viewer is +Z; an unrotated camera looks down -Z. Up is +Y; a light
        // facing down is Rx(-90).
        (
            "Y_UP",
            "<translate>0 0 5</translate>",
            "<translate>0 3 0</translate><rotate>1 0 0 -90</rotate>",
        ),
        // X_UP: towards the viewer is +Z, up is +X; an unrotated camera looks down -Z with +Y
        // (= left) up, so roll it: Rz(-90) maps local +Y onto +X. A light facing -X: Ry(90).
        (
            "X_UP",
            "<translate>0 0 5</translate><rotate>0 0 1 -90</rotate>",
            "<translate>3 0 0</translate><rotate>0 1 0 90</rotate>",
        ),
    ];
    for (up, camera, lamp) in cases {
        for meter in [1.0, 0.01] {
            let nodes = format!(
                r##"<node id="c">{camera}<instance_camera url="#cam"/></node><node id="l">{lamp}<instance_light url="#lamp"/></node>"##
            );
            let scene = collada_read::parse_str(&minimal(up, meter, &nodes), "t.dae").unwrap();
            let cam = scene.camera.as_ref().unwrap();
            assert_close(cam.position().to_array(), [0.0, -5.0 * meter, 0.0]);
            assert_close(cam.forward().to_array(), [0.0, 1.0, 0.0]);
            assert_close(cam.up().to_array(), [0.0, 0.0, 1.0]);
            let l = &scene.lights[0];
            assert_close(
                l.world.transform_point3(DVec3::ZERO).to_array(),
                [0.0, 0.0, 3.0 * meter],
            );
            assert_close(facing(&l.world), [0.0, 0.0, -1.0]);
            assert_eq!(
                l.kind,
                LightKind::Area {
                    shape: AreaShape::Rectangle,
                    size_x: meter,
                    size_y: 2.0 * meter
                },
                "{up} {meter}"
            );
            // The unit cube keeps its volume in metres and stays closed.
            let info = Info::of(&scene);
            let (lo, hi) = (info.nodes[0].bbox_min.unwrap(), info.nodes[0].bbox_max.unwrap());
            let size: Vec<f64> = (0..3).map(|i| hi[i] - lo[i]).collect();
            assert_close([size[0], size[1], size[2]], [meter; 3]);
            assert!(info.nodes[0].closed);
        }
    }
}

#[test]
fn several_instance_geometry_split_into_children_and_instance_node_cycles_are_refused() {
    let text = minimal(
        "Z_UP",
        1.0,
        r##"<node id="two"><translate>5 0 0</translate><instance_geometry url="#cube"/><instance_geometry url="#cube"/></node>"##,
    );
    let scene = collada_read::parse_str(&text, "t.dae").unwrap();
    let names: Vec<_> = scene
        .nodes
        .iter()
        .map(|n| (n.name.as_str(), n.parent, n.instance.is_some()))
        .collect();
    assert_eq!(
        names,
        [
            ("cube-node", None, true),
            ("two", None, false),
            ("two[0]", Some(1), true),
            ("two[1]", Some(1), true)
        ]
    );
    assert_eq!(
        scene.nodes[3].world,
        DMat4::from_translation(DVec3::new(5.0, 0.0, 0.0))
    );
    assert_eq!(
        scene.geometries.len(),
        1,
        "one geometry however often it is instanced"
    );

    let cyclic = minimal(
        "Z_UP",
        1.0,
        r##"<node id="loop"><node id="inner"><instance_node url="#loop"/></node></node>"##,
    );
    let err = collada_read::parse_str(&cyclic, "t.dae").unwrap_err();
    assert_eq!(err.element, "<instance_node>");
    assert!(err.message.contains("cycle"), "{err}");
}
