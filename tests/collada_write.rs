//! The COLLADA writer: the XML it writes is Blender's dialect and loses nothing (structure checks
//! with an independent XML parser), and icefall's reader gives back the scene it was given.

use std::collections::{HashMap, HashSet};

use glam::{DMat4, DQuat, DVec3};
use icefall::scene::collada_write::{write_file, write_string};
use icefall::scene::*;

/// A closed unit cube [0,1]³ with outward faces, its triangles in `groups.len()` contiguous groups.
fn cube(groups: &[&str]) -> TriMesh {
    let positions = (0..8)
        .map(|i| DVec3::new((i & 1) as f64, ((i >> 1) & 1) as f64, ((i >> 2) & 1) as f64))
        .collect();
    let triangles = vec![
        [0, 2, 1],
        [1, 2, 3],
        [4, 5, 6],
        [5, 7, 6],
        [0, 1, 4],
        [1, 5, 4],
        [2, 6, 3],
        [3, 6, 7],
        [0, 4, 2],
        [2, 4, 6],
        [1, 3, 5],
        [3, 7, 5],
    ];
    let n = groups.len().max(1) as u32;
    TriMesh {
        positions,
        triangle_group: (0..12).map(|t| t * n / 12).collect(),
        triangles,
        groups: groups.iter().map(|s| s.to_string()).collect(),
    }
}

fn node(name: &str, parent: Option<usize>, local: DMat4, instance: Option<GeometryInstance>) -> Node {
    Node {
        name: name.into(),
        id: name.into(),
        parent,
        local,
        world: local,
        instance,
    }
}

/// Every kind of thing the writer has to say: parenting under a rotated, scaled empty, a mesh with
/// two material blocks, a sphere, all material kinds, area/point/sun/spot lights and a camera.
fn sample_scene() -> Scene {
    let materials = vec![
        Material {
            id: "ice-material".into(),
            name: "ice".into(),
            kind: MaterialKind::RoughGlass {
                tint: [0.95, 0.97, 1.0],
                ior: 1.31,
                alpha: 0.1,
                distribution: Distribution::Beckmann,
            },
            ior: Some(1.31),
        },
        Material {
            id: "red-material".into(),
            name: "red".into(),
            kind: MaterialKind::Lambert {
                reflectance: [0.63, 0.065, 0.05],
            },
            ior: None,
        },
        Material {
            id: "glass-material".into(),
            name: "glass".into(),
            kind: MaterialKind::Glass {
                tint: [1.0, 1.0, 1.0],
                ior: 1.5,
            },
            ior: Some(1.5),
        },
        Material {
            id: "mirror-material".into(),
            name: "mirror".into(),
            kind: MaterialKind::Mirror {
                reflectance: [0.9, 0.9, 0.9],
            },
            ior: None,
        },
        Material {
            id: "gold-material".into(),
            name: "gold".into(),
            kind: MaterialKind::Conductor {
                eta: [0.143, 0.374, 1.442],
                k: [3.983, 2.385, 1.603],
                alpha: 0.2,
                distribution: Distribution::Ggx,
            },
            ior: None,
        },
        Material {
            id: "lamp-material".into(),
            name: "lamp".into(),
            kind: MaterialKind::Emitter {
                radiance: [10.0, 9.0, 8.0],
            },
            ior: None,
        },
    ];
    let geometries = vec![
        Geometry {
            id: "piece-mesh".into(),
            name: "piece".into(),
            shape: Shape::Mesh(cube(&["ice-material", "red-material"])),
        },
        Geometry {
            id: "ball-mesh".into(),
            name: "ball".into(),
            shape: Shape::Sphere {
                radius: 0.25,
                proxy: None,
            },
        },
    ];
    let empty_local = DMat4::from_scale_rotation_translation(
        DVec3::new(2.0, 0.5, 1.5),
        DQuat::from_euler(glam::EulerRot::ZYX, 0.3, -0.7, 1.1),
        DVec3::new(1.0, -2.0, 3.0),
    );
    let piece_local = DMat4::from_translation(DVec3::new(0.1, 0.2, 1.0 / 3.0));
    let mut nodes = vec![
        node("Empty", None, empty_local, None),
        node(
            "piece_000",
            Some(0),
            piece_local,
            Some(GeometryInstance {
                geometry: 0,
                materials: vec![Some(0), Some(1)],
            }),
        ),
        node(
            "ball",
            Some(1),
            DMat4::from_translation(DVec3::new(0.5, 0.5, 2.0)),
            Some(GeometryInstance {
                geometry: 1,
                materials: vec![Some(4)],
            }),
        ),
        node(
            "piece_001",
            None,
            DMat4::from_translation(DVec3::new(-1.0, 0.0, 1e-7)),
            Some(GeometryInstance {
                geometry: 0,
                materials: vec![Some(2), None],
            }),
        ),
    ];
    nodes[1].world = nodes[0].world * nodes[1].local;
    nodes[2].world = nodes[1].world * nodes[2].local;
    let light = |name: &str, kind, world| Light {
        name: name.into(),
        kind,
        color: [1.0, 0.9, 0.8],
        power_w: 200.0,
        world,
    };
    let lights = vec![
        light(
            "Area",
            LightKind::Area {
                shape: AreaShape::Rectangle,
                size_x: 1.2,
                size_y: 0.8,
            },
            DMat4::from_translation(DVec3::new(0.0, 0.0, 3.98)),
        ),
        light(
            "Point",
            LightKind::Point,
            DMat4::from_translation(DVec3::new(1.0, 2.0, 3.0)),
        ),
        light("Sun", LightKind::Sun, DMat4::from_rotation_x(0.4)),
        light(
            "Spot",
            LightKind::Spot {
                angle_deg: 45.0,
                blend: 0.15,
            },
            DMat4::from_rotation_y(0.2),
        ),
    ];
    let camera = Camera {
        name: "Camera".into(),
        world: DMat4::from_translation(DVec3::new(0.0, -7.5, 2.0))
            * DMat4::from_rotation_x(std::f64::consts::FRAC_PI_2),
        xfov_deg: 54.43223,
        aspect_ratio: 16.0 / 9.0,
    };
    Scene {
        file: "sample.dae".into(),
        up_axis: "Z_UP".into(),
        meter: 1.0,
        geometries,
        nodes,
        materials,
        lights,
        camera: Some(camera),
        warnings: Vec::new(),
    }
}

/// Element ids of the document, asserting each is unique.
fn ids<'a>(doc: &'a roxmltree::Document) -> HashMap<&'a str, roxmltree::Node<'a, 'a>> {
    let mut ids = HashMap::new();
    for n in doc.descendants().filter(|n| n.is_element()) {
        if let Some(id) = n.attribute("id") {
            assert!(ids.insert(id, n).is_none(), "duplicate id {id}");
        }
    }
    ids
}

fn child<'a>(n: roxmltree::Node<'a, 'a>, name: &str) -> roxmltree::Node<'a, 'a> {
    n.children()
        .find(|c| c.has_tag_name(name))
        .unwrap_or_else(|| panic!("<{}> has no <{name}>", n.tag_name().name()))
}

fn numbers(n: roxmltree::Node) -> Vec<f64> {
    n.text()
        .unwrap_or("")
        .split_whitespace()
        .map(|t| t.parse().unwrap())
        .collect()
}

fn named_node<'a>(doc: &'a roxmltree::Document, name: &str) -> roxmltree::Node<'a, 'a> {
    doc.descendants()
        .find(|n| n.has_tag_name("node") && n.attribute("name") == Some(name))
        .unwrap_or_else(|| panic!("no node {name}"))
}

#[test]
fn header_is_blenders() {
    let text = write_string(&sample_scene());
    assert!(text.starts_with("<?xml version=\"1.0\" encoding=\"utf-8\"?>\n<COLLADA"));
    let doc = roxmltree::Document::parse(&text).unwrap();
    let root = doc.root_element();
    assert_eq!(root.tag_name().name(), "COLLADA");
    assert_eq!(
        root.tag_name().namespace(),
        Some("http://www.collada.org/2005/11/COLLADASchema")
    );
    assert_eq!(root.attribute("version"), Some("1.4.1"));
    let asset = child(root, "asset");
    assert_eq!(child(asset, "up_axis").text(), Some("Z_UP"));
    assert_eq!(child(asset, "unit").attribute("meter"), Some("1"));
    let scene = child(root, "scene");
    assert_eq!(
        child(scene, "instance_visual_scene").attribute("url"),
        Some("#Scene")
    );
}

#[test]
fn every_reference_resolves() {
    let text = write_string(&sample_scene());
    let doc = roxmltree::Document::parse(&text).unwrap();
    let ids = ids(&doc);
    let mut checked = 0;
    for n in doc.descendants().filter(|n| n.is_element()) {
        for attr in ["url", "source", "target"] {
            if let Some(r) = n.attribute(attr) {
                let id = r
                    .strip_prefix('#')
                    .unwrap_or_else(|| panic!("{attr}={r} is not a fragment"));
                assert!(ids.contains_key(id), "dangling {attr}={r}");
                checked += 1;
            }
        }
    }
    // 6 effects, 2×(vertices, 2 triangle inputs ×blocks, accessors), 3 instances, 5 bindings, …
    assert!(checked > 30, "only {checked} references");
}

#[test]
fn hierarchy_and_matrices_are_kept() {
    let scene = sample_scene();
    let text = write_string(&scene);
    let doc = roxmltree::Document::parse(&text).unwrap();
    let parent_name = |name: &str| {
        named_node(&doc, name)
            .parent_element()
            .filter(|p| p.has_tag_name("node"))
            .and_then(|p| p.attribute("name"))
    };
    assert_eq!(parent_name("Empty"), None);
    assert_eq!(parent_name("piece_000"), Some("Empty"));
    assert_eq!(parent_name("ball"), Some("piece_000"));
    assert_eq!(parent_name("piece_001"), None);
    for n in &scene.nodes {
        let m = child(named_node(&doc, &n.name), "matrix");
        assert_eq!(m.attribute("sid"), Some("transform"));
        let v = numbers(m);
        assert_eq!(v.len(), 16);
        // Row-major with column vectors: translation in elements 3, 7, 11; bottom row 0 0 0 1.
        let t = n.local.w_axis;
        assert_eq!([v[3], v[7], v[11]], [t.x, t.y, t.z], "{}", n.name);
        assert_eq!(&v[12..], &[0.0, 0.0, 0.0, 1.0]);
        let back = DMat4::from_cols_array(&v.try_into().unwrap()).transpose();
        assert_eq!(back, n.local, "{}: exact digits", n.name);
    }
}

#[test]
fn every_material_binding_is_written() {
    let scene = sample_scene();
    let text = write_string(&scene);
    let doc = roxmltree::Document::parse(&text).unwrap();
    let ids = ids(&doc);
    for n in scene.nodes.iter().filter(|n| n.instance.is_some()) {
        let inst = n.instance.as_ref().unwrap();
        let ig = child(named_node(&doc, &n.name), "instance_geometry");
        let geometry = ids[&ig.attribute("url").unwrap()[1..]];
        assert_eq!(
            geometry.attribute("name"),
            Some(scene.geometries[inst.geometry].name.as_str())
        );
        let blocks: Vec<_> = child(geometry, "mesh")
            .children()
            .filter(|c| c.has_tag_name("triangles"))
            .collect();
        let bindings: HashMap<&str, &str> = ig
            .descendants()
            .filter(|c| c.has_tag_name("instance_material"))
            .map(|c| (c.attribute("symbol").unwrap(), c.attribute("target").unwrap()))
            .collect();
        for (block, material) in inst.materials.iter().enumerate() {
            let symbol = blocks[block].attribute("material");
            match material {
                Some(m) => {
                    let target = bindings[symbol.expect("a bound block has a symbol")];
                    let written = ids[&target[1..]];
                    assert_eq!(written.attribute("name"), Some(scene.materials[*m].name.as_str()));
                }
                None => assert!(
                    symbol.is_none_or(|s| !bindings.contains_key(s)),
                    "{} block {block}",
                    n.name
                ),
            }
        }
    }
}

#[test]
fn repeated_and_empty_symbols_still_bind() {
    let mut scene = sample_scene();
    let Shape::Mesh(mesh) = &mut scene.geometries[0].shape else {
        unreachable!()
    };
    mesh.groups = vec![String::new(), String::new()];
    scene.nodes[3].instance.as_mut().unwrap().materials = vec![Some(1), Some(3)];
    let text = write_string(&scene);
    let doc = roxmltree::Document::parse(&text).unwrap();
    let ids = ids(&doc);
    let ig = child(named_node(&doc, "piece_001"), "instance_geometry");
    let targets: Vec<(&str, &str)> = ig
        .descendants()
        .filter(|c| c.has_tag_name("instance_material"))
        .map(|c| (c.attribute("symbol").unwrap(), c.attribute("target").unwrap()))
        .collect();
    assert_eq!(targets.len(), 2);
    assert_ne!(targets[0].0, targets[1].0);
    let names: Vec<_> = targets
        .iter()
        .map(|(_, t)| ids[&t[1..]].attribute("name").unwrap())
        .collect();
    assert_eq!(names, ["red", "mirror"]);
}

#[test]
fn mesh_arrays_are_consistent() {
    let text = write_string(&sample_scene());
    let doc = roxmltree::Document::parse(&text).unwrap();
    for g in doc.descendants().filter(|n| n.has_tag_name("geometry")) {
        let mesh = child(g, "mesh");
        let mut vertices = 0;
        for source in mesh.children().filter(|c| c.has_tag_name("source")) {
            let array = child(source, "float_array");
            let values = numbers(array);
            assert_eq!(
                array.attribute("count").unwrap().parse::<usize>().unwrap(),
                values.len()
            );
            let accessor = child(child(source, "technique_common"), "accessor");
            assert_eq!(
                accessor.attribute("count").unwrap().parse::<usize>().unwrap() * 3,
                values.len()
            );
            if source.attribute("id").unwrap().ends_with("-positions") {
                vertices = values.len() / 3;
            } else {
                for n in values.chunks(3) {
                    let len = DVec3::from_slice(n).length();
                    assert!((len - 1.0).abs() < 1e-12, "normal of length {len}");
                }
            }
        }
        let mut triangles = 0;
        for block in mesh.children().filter(|c| c.has_tag_name("triangles")) {
            let count: usize = block.attribute("count").unwrap().parse().unwrap();
            let p = numbers(child(block, "p"));
            assert_eq!(p.len(), count * 6, "position + normal index per corner");
            assert!(p.iter().step_by(2).all(|&i| (i as usize) < vertices));
            triangles += count;
        }
        let expected = if g.attribute("name") == Some("ball") {
            320
        } else {
            12
        };
        assert_eq!(triangles, expected);
    }
}

#[test]
fn cgl_extras_say_what_collada_cannot() {
    let text = write_string(&sample_scene());
    let doc = roxmltree::Document::parse(&text).unwrap();
    let ids = ids(&doc);
    let cgl = |effect: &str| {
        let e = ids[effect];
        let t = child(child(e, "extra"), "technique");
        assert_eq!(t.attribute("profile"), Some("CGL"));
        t.first_element_child().unwrap()
    };
    let text_of = |n, name| child(n, name).text().unwrap().to_string();
    let ice = cgl("ice-effect");
    assert_eq!(ice.tag_name().name(), "glass");
    assert_eq!(text_of(ice, "roughness"), "0.1");
    assert_eq!(text_of(ice, "ior"), "1.31");
    assert_eq!(text_of(ice, "distribution"), "beckmann");
    assert_eq!(text_of(ice, "transmittance"), "0.95 0.97 1");
    let glass = cgl("glass-effect");
    assert_eq!(text_of(glass, "roughness"), "0");
    assert!(glass.children().all(|c| !c.has_tag_name("distribution")));
    assert_eq!(cgl("mirror-effect").tag_name().name(), "mirror");
    let gold = cgl("gold-effect");
    assert_eq!(gold.tag_name().name(), "microfacet");
    assert_eq!(text_of(gold, "eta"), "0.143 0.374 1.442");
    assert_eq!(text_of(gold, "distribution"), "ggx");
    assert_eq!(text_of(cgl("lamp-effect"), "radiance"), "10 9 8");
    // A plain diffuse needs no extra, and the file's IOR comes back only where the scene had one.
    let red = ids["red-effect"];
    assert!(red.children().all(|c| !c.has_tag_name("extra")));
    assert!(red.descendants().all(|c| !c.has_tag_name("index_of_refraction")));
    let ior = ids["ice-effect"]
        .descendants()
        .find(|c| c.has_tag_name("index_of_refraction"))
        .unwrap();
    assert_eq!(numbers(child(ior, "float")), [1.31]);
    // The sphere: a proxy mesh for Blender plus the analytic radius.
    let ball = ids["ball-mesh"];
    let sphere = child(child(child(ball, "extra"), "technique"), "sphere");
    assert_eq!(numbers(child(sphere, "radius")), [0.25]);
}

#[test]
fn lights_and_camera_are_blenders() {
    let text = write_string(&sample_scene());
    let doc = roxmltree::Document::parse(&text).unwrap();
    let ids = ids(&doc);
    let blender = |light: &str, field: &str| {
        let t = child(child(ids[light], "extra"), "technique");
        assert_eq!(t.attribute("profile"), Some("blender"));
        numbers(child(t, field))
    };
    let common = |light: &str| {
        child(ids[light], "technique_common")
            .first_element_child()
            .unwrap()
    };
    assert_eq!(common("Area-light").tag_name().name(), "point");
    assert_eq!(blender("Area-light", "type"), [4.0]);
    assert_eq!(blender("Area-light", "energy"), [200.0]);
    assert_eq!(blender("Area-light", "area_shape"), [1.0]);
    assert_eq!(blender("Area-light", "area_size"), [1.2]);
    assert_eq!(blender("Area-light", "area_sizey"), [0.8]);
    assert_eq!(blender("Area-light", "green"), [0.9]);
    assert_eq!(
        numbers(child(common("Area-light"), "color")),
        [200.0, 180.0, 160.0]
    );
    assert_eq!(blender("Point-light", "type"), [0.0]);
    assert_eq!(common("Sun-light").tag_name().name(), "directional");
    assert_eq!(blender("Sun-light", "type"), [1.0]);
    assert_eq!(blender("Spot-light", "spotsize"), [45.0]);
    assert_eq!(blender("Spot-light", "spotblend"), [0.15]);
    let area_node = named_node(&doc, "Area");
    assert_eq!(
        child(area_node, "instance_light").attribute("url"),
        Some("#Area-light")
    );
    assert_eq!(numbers(child(area_node, "matrix"))[11], 3.98);

    let perspective = child(
        child(child(ids["Camera-camera"], "optics"), "technique_common"),
        "perspective",
    );
    assert_eq!(numbers(child(perspective, "xfov")), [54.43223]);
    assert_eq!(numbers(child(perspective, "aspect_ratio")), [16.0 / 9.0]);
    let cam = named_node(&doc, "Camera");
    assert_eq!(
        child(cam, "instance_camera").attribute("url"),
        Some("#Camera-camera")
    );
}

#[test]
fn scaled_area_light_sizes_are_written_before_the_scale() {
    let mut scene = sample_scene();
    scene.lights[0].world = DMat4::from_scale(DVec3::new(2.0, 4.0, 1.0));
    let doc_text = write_string(&scene);
    let doc = roxmltree::Document::parse(&doc_text).unwrap();
    let t = child(child(ids(&doc)["Area-light"], "extra"), "technique");
    assert_eq!(numbers(child(t, "area_size")), [0.6]);
    assert_eq!(numbers(child(t, "area_sizey")), [0.2]);
}

#[test]
fn odd_ids_and_names_become_valid_unique_ids() {
    let mut scene = sample_scene();
    scene.nodes[1].id = "Empty".into(); // duplicates the parent's id
    scene.nodes[3].id = "3 Würfel <&>".into();
    scene.nodes[3].name = "Würfel <&> \"quoted\"".into();
    let text = write_string(&scene);
    let doc = roxmltree::Document::parse(&text).unwrap();
    let ids = ids(&doc); // asserts uniqueness
    assert!(ids.contains_key("Empty-2"));
    assert!(ids.contains_key("_3_Würfel____"));
    assert!(named_node(&doc, "Würfel <&> \"quoted\"").has_tag_name("node"));
    let names: HashSet<_> = doc.descendants().filter_map(|n| n.attribute("name")).collect();
    assert!(names.contains("piece_000"));
}

#[test]
fn inconsistent_scenes_are_written_without_panicking() {
    // Indices a well-formed scene never has: the writer still writes well-formed XML.
    let mut scene = sample_scene();
    scene.nodes[0].parent = Some(3); // a parent after its child
    scene.nodes[3].instance.as_mut().unwrap().geometry = 99;
    scene.nodes[1].instance.as_mut().unwrap().materials = vec![Some(42), None, Some(0)];
    let Shape::Mesh(mesh) = &mut scene.geometries[0].shape else {
        unreachable!()
    };
    mesh.triangle_group[0] = 7;
    mesh.triangles[1] = [0, 1, 1000];
    mesh.triangle_group.pop();
    let text = write_string(&scene);
    let doc = roxmltree::Document::parse(&text).unwrap();
    ids(&doc);
    // Every node is still there, and every triangle.
    for n in &scene.nodes {
        named_node(&doc, &n.name);
    }
    let piece = ids(&doc)["piece-mesh"];
    let count: usize = piece
        .descendants()
        .filter(|c| c.has_tag_name("triangles"))
        .map(|c| c.attribute("count").unwrap().parse::<usize>().unwrap())
        .sum();
    assert_eq!(count, 12);
}

#[test]
fn write_file_is_atomic_and_equals_write_string() {
    let scene = sample_scene();
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("out/frame_0001.dae");
    write_file(&scene, &path).unwrap();
    assert_eq!(std::fs::read_to_string(&path).unwrap(), write_string(&scene));
    assert_eq!(std::fs::read_dir(path.parent().unwrap()).unwrap().count(), 1);
}

#[test]
fn writing_is_deterministic() {
    assert_eq!(write_string(&sample_scene()), write_string(&sample_scene()));
}

/// Writes a scene for a look in Blender: the sample scene, or the scene in `ICEFALL_SAMPLE_IN`
/// (read with its overrides) written back by icefall:
/// `ICEFALL_SAMPLE_IN=fractures/cube_cracked.dae ICEFALL_SAMPLE_OUT=/tmp/out.dae \
///  cargo test --release --test collada_write -- --ignored`
/// then `python3 tools/check_blender_import.py /tmp/out.dae`.
#[test]
#[ignore]
fn write_sample_for_blender() {
    let path = std::env::var("ICEFALL_SAMPLE_OUT").unwrap_or_else(|_| "/tmp/icefall_sample.dae".into());
    let scene = match std::env::var("ICEFALL_SAMPLE_IN") {
        Ok(input) => load(std::path::Path::new(&input), None).unwrap(),
        Err(_) => sample_scene(),
    };
    write_file(&scene, std::path::Path::new(&path)).unwrap();
}

// ---- Round trips through icefall's reader -------------------------------------------------

use icefall::scene::collada_read::{parse_str, read_file};

/// Relative tolerance on transforms after a round trip (the bound).
const TRANSFORM_TOL: f64 = 1e-9;

fn close_mat(a: &DMat4, b: &DMat4) -> bool {
    let scale = a.to_cols_array().iter().fold(1.0f64, |m, v| m.max(v.abs()));
    a.to_cols_array()
        .iter()
        .zip(b.to_cols_array())
        .all(|(x, y)| (x - y).abs() <= TRANSFORM_TOL * scale)
}

/// `a` and `b` are the same scene: everything equal, transforms to [`TRANSFORM_TOL`], area light
/// sizes to 1e-12 relative. Returns what differs.
fn same_scene(a: &Scene, b: &Scene) -> Result<(), String> {
    let check = |ok: bool, what: String| if ok { Ok(()) } else { Err(what) };
    check(a.up_axis == b.up_axis && a.meter == b.meter, "asset".into())?;
    check(a.geometries == b.geometries, "geometries differ".into())?;
    check(
        a.materials == b.materials,
        format!("materials: {:?} vs {:?}", a.materials, b.materials),
    )?;
    check(
        a.nodes.len() == b.nodes.len(),
        format!("{} vs {} nodes", a.nodes.len(), b.nodes.len()),
    )?;
    for (x, y) in a.nodes.iter().zip(&b.nodes) {
        check(
            x.name == y.name && x.id == y.id && x.parent == y.parent && x.instance == y.instance,
            format!("node {x:?} vs {y:?}"),
        )?;
        check(
            close_mat(&x.local, &y.local) && close_mat(&x.world, &y.world),
            format!("transform of {}", x.name),
        )?;
    }
    check(a.lights.len() == b.lights.len(), "light count".into())?;
    for (x, y) in a.lights.iter().zip(&b.lights) {
        let kind = match (x.kind, y.kind) {
            (
                LightKind::Area {
                    shape: s1,
                    size_x: x1,
                    size_y: y1,
                },
                LightKind::Area {
                    shape: s2,
                    size_x: x2,
                    size_y: y2,
                },
            ) => s1 == s2 && (x1 - x2).abs() <= 1e-12 * x1 && (y1 - y2).abs() <= 1e-12 * y1,
            (k1, k2) => k1 == k2,
        };
        check(
            x.name == y.name
                && kind
                && x.color == y.color
                && x.power_w == y.power_w
                && close_mat(&x.world, &y.world),
            format!("light {x:?} vs {y:?}"),
        )?;
    }
    match (&a.camera, &b.camera) {
        (None, None) => Ok(()),
        (Some(x), Some(y)) => check(
            x.name == y.name
                && x.xfov_deg == y.xfov_deg
                && x.aspect_ratio == y.aspect_ratio
                && close_mat(&x.world, &y.world),
            format!("camera {x:?} vs {y:?}"),
        ),
        _ => Err("camera present in one only".into()),
    }
}

fn round_trip(scene: &Scene) -> Scene {
    let text = write_string(scene);
    parse_str(&text, "written.dae").unwrap_or_else(|e| panic!("icefall cannot read what it wrote: {e}"))
}

fn fixtures() -> Vec<std::path::PathBuf> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/blender");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "dae"))
        .collect();
    files.sort();
    assert!(files.len() >= 8, "fixtures missing: {files:?}");
    files
}

#[test]
fn blender_fixtures_round_trip_exactly() {
    for path in fixtures() {
        let scene = read_file(&path).unwrap();
        let back = round_trip(&scene);
        same_scene(&scene, &back).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        // And the same bytes the second time: writing is a fixed point after one trip.
        assert_eq!(
            write_string(&back),
            write_string(&round_trip(&back)),
            "{}",
            path.display()
        );
    }
}

/// Hand-written files in other dialects (Blender 2.7x polylist, n-gon polygons, Maya Y_UP in
/// centimetres, the course renderer's CGL scene): after one trip they are Blender-dialect files
/// that mean the same scene. What changes is only the declared axis and unit (the data is already
/// Z-up metres), that an analytic sphere gains its proxy mesh, and, for a file that was not Z_UP,
/// that lights and the camera get nodes of their own (their frames were turned to Z up apart from
/// their nodes', so the empties they were read from no longer carry them).
#[test]
fn other_dialects_round_trip_to_the_same_scene() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/handwritten");
    let mut seen = 0;
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_none_or(|e| e != "dae") {
            continue;
        }
        let mut scene = read_file(&path).unwrap();
        let mut back = round_trip(&scene);
        if scene.up_axis != "Z_UP" {
            let added: Vec<&str> = back.nodes[scene.nodes.len()..]
                .iter()
                .map(|n| n.name.as_str())
                .collect();
            let mut expected: Vec<&str> = scene.lights.iter().map(|l| l.name.as_str()).collect();
            expected.extend(scene.camera.iter().map(|c| c.name.as_str()));
            assert_eq!(added, expected, "{}", path.display());
            back.nodes.truncate(scene.nodes.len());
        }
        (scene.up_axis, scene.meter) = ("Z_UP".into(), 1.0);
        // Ids must be XML names, unique in the file: the reader's split-node ids like `props[0]`
        // become `props_0_`, a repeated id (real course files have them) gets a suffix.
        let mut seen_ids: HashMap<String, usize> = HashMap::new();
        for n in &mut scene.nodes {
            let id = n.id.replace(['[', ']'], "_");
            let k = seen_ids.entry(id.clone()).or_insert(0);
            *k += 1;
            n.id = if *k == 1 { id } else { format!("{id}-{k}") };
        }
        for (g, b) in scene.geometries.iter_mut().zip(&back.geometries) {
            if let (Shape::Sphere { proxy, .. }, Shape::Sphere { proxy: read, .. }) = (&mut g.shape, &b.shape)
                && proxy.is_none()
            {
                *proxy = read.clone();
            }
        }
        same_scene(&scene, &back).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        seen += 1;
    }
    assert!(seen >= 5, "only {seen} hand-written fixtures");
}

#[test]
fn the_shipped_scene_round_trips() {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fractures/cube_cracked.dae");
    let scene = load(&path, None).unwrap();
    same_scene(&scene, &round_trip(&scene)).unwrap();
    // The override made the ice rough glass, and the written file keeps that without the TOML.
    let ice = scene.materials.iter().find(|m| m.name == "ice").unwrap();
    assert!(matches!(ice.kind, MaterialKind::RoughGlass { .. }));
}

/// The facts tools/make_fixtures.py wrote (see tests/fixtures/blender/README.md) hold for what
/// icefall reads, and still after a write/read round trip.
#[test]
fn fixtures_keep_their_facts_through_a_round_trip() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/blender");
    let facts: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("facts.json")).unwrap()).unwrap();
    for path in fixtures() {
        let name = path.file_name().unwrap().to_str().unwrap();
        let f = &facts[name];
        for scene in [read_file(&path).unwrap(), round_trip(&read_file(&path).unwrap())] {
            let (mut pieces, mut triangles, mut volume) = (0, 0, 0.0);
            let (mut lo, mut hi) = (DVec3::splat(f64::INFINITY), DVec3::splat(f64::NEG_INFINITY));
            for n in &scene.nodes {
                let Some(inst) = &n.instance else { continue };
                let Shape::Mesh(mesh) = &scene.geometries[inst.geometry].shape else {
                    continue;
                };
                if !mesh.is_closed() {
                    continue;
                }
                pieces += 1;
                triangles += mesh.triangles.len();
                let (a, b) = mesh.bounds(&n.world).unwrap();
                lo = lo.min(a);
                hi = hi.max(b);
                for t in &mesh.triangles {
                    let [p, q, r] = t.map(|i| n.world.transform_point3(mesh.positions[i as usize]));
                    volume += p.dot(q.cross(r)) / 6.0;
                }
            }
            assert_eq!(pieces, f["pieces"].as_u64().unwrap() as usize, "{name}");
            assert_eq!(
                triangles,
                f["piece_triangles"].as_u64().unwrap() as usize,
                "{name}"
            );
            let want = f["total_volume"].as_f64().unwrap();
            assert!(
                (volume - want).abs() <= 1e-5 * want,
                "{name}: volume {volume} vs {want}"
            );
            for k in 0..3 {
                let (a, b) = (
                    f["bbox_min"][k].as_f64().unwrap(),
                    f["bbox_max"][k].as_f64().unwrap(),
                );
                assert!(
                    (lo[k] - a).abs() <= 1e-5 && (hi[k] - b).abs() <= 1e-5,
                    "{name}: bbox {lo} {hi}"
                );
            }
            assert_eq!(
                scene.lights.len(),
                f["lights"].as_u64().unwrap() as usize,
                "{name}"
            );
            assert_eq!(
                scene.camera.is_some(),
                f["cameras"].as_u64().unwrap() == 1,
                "{name}"
            );
        }
    }
}

#[test]
fn the_sample_scene_round_trips() {
    let scene = sample_scene();
    let back = round_trip(&scene);
    // What the reader adds: the nodes the writer gave the lights and the camera, and the
    // sphere's proxy mesh. Everything else is the scene itself.
    let names: Vec<&str> = back.nodes.iter().map(|n| n.name.as_str()).collect();
    assert_eq!(
        names,
        [
            "Empty",
            "piece_000",
            "ball",
            "piece_001",
            "Area",
            "Point",
            "Sun",
            "Spot",
            "Camera"
        ]
    );
    let mut expected = scene.clone();
    let Shape::Sphere { proxy, .. } = &mut expected.geometries[1].shape else {
        unreachable!()
    };
    let Shape::Sphere {
        proxy: read_proxy, ..
    } = &back.geometries[1].shape
    else {
        panic!("the sphere came back as {:?}", back.geometries[1].shape)
    };
    assert_eq!(read_proxy.as_ref().map(|p| p.triangles.len()), Some(320));
    *proxy = read_proxy.clone();
    expected.nodes.extend(back.nodes[4..].iter().cloned());
    same_scene(&expected, &back).unwrap();
    // Now the lights and camera have nodes of their own, and the next trip changes nothing.
    same_scene(&back, &round_trip(&back)).unwrap();
}

#[test]
fn moved_nodes_are_written_where_they_moved() {
    // The simulation's per-frame files: new world transforms for some nodes, children follow.
    let scene = read_file(
        &fixtures()
            .into_iter()
            .find(|p| p.ends_with("cube40_parented.dae"))
            .unwrap(),
    )
    .unwrap();
    let moves: Vec<(usize, DMat4)> = scene
        .nodes
        .iter()
        .enumerate()
        .filter(|(_, n)| n.instance.is_some())
        .map(|(i, _)| {
            let t = i as f64;
            (
                i,
                DMat4::from_rotation_translation(
                    DQuat::from_rotation_z(0.1 * t),
                    DVec3::new(0.01 * t, -0.5, 1e3),
                ),
            )
        })
        .collect();
    let moved = scene.with_world_transforms(&scene.posed_world_transforms(&moves));
    let back = round_trip(&moved);
    same_scene(&moved, &back).unwrap();
    assert!(!close_mat(&back.nodes[1].world, &scene.nodes[1].world));
}

// ---- Property test: random scenes survive a round trip --------------------------------------

mod random_scenes {
    use super::*;
    use proptest::prelude::*;

    fn rigid() -> impl Strategy<Value = DMat4> {
        (
            prop::array::uniform3(-1.0f64..1.0),
            -3.2f64..3.2,
            prop::array::uniform3(-100.0f64..100.0),
        )
            .prop_map(|(axis, angle, t)| {
                let axis = DVec3::from_array(axis).try_normalize().unwrap_or(DVec3::Z);
                DMat4::from_rotation_translation(DQuat::from_axis_angle(axis, angle), DVec3::from_array(t))
            })
    }

    fn transform() -> impl Strategy<Value = DMat4> {
        (rigid(), prop::array::uniform3(0.01f64..100.0))
            .prop_map(|(r, s)| r * DMat4::from_scale(DVec3::from_array(s)))
    }

    fn mesh() -> impl Strategy<Value = TriMesh> {
        (3usize..12, 1usize..4).prop_flat_map(|(n, groups)| {
            (
                prop::collection::vec(prop::array::uniform3(-1e3f64..1e3), n),
                prop::collection::vec((prop::array::uniform3(0..n as u32), 0..groups as u32), 1..20),
                Just(groups),
            )
                .prop_map(|(p, mut tris, groups)| {
                    // Contiguous groups, as a reader produces them (one block after another),
                    // and every group used.
                    tris.sort_by_key(|(_, g)| *g);
                    let used: Vec<u32> = {
                        let mut u: Vec<u32> = tris.iter().map(|(_, g)| *g).collect();
                        u.dedup();
                        u
                    };
                    TriMesh {
                        positions: p.into_iter().map(DVec3::from_array).collect(),
                        triangles: tris.iter().map(|(t, _)| *t).collect(),
                        triangle_group: tris
                            .iter()
                            .map(|(_, g)| used.iter().position(|u| u == g).unwrap() as u32)
                            .collect(),
                        groups: (0..used.len().min(groups)).map(|i| format!("m{i}")).collect(),
                    }
                })
        })
    }

    fn rgb() -> impl Strategy<Value = [f64; 3]> {
        prop::array::uniform3(0.0f64..1.0)
    }

    fn kind() -> impl Strategy<Value = MaterialKind> {
        let d = prop_oneof![Just(Distribution::Beckmann), Just(Distribution::Ggx)];
        prop_oneof![
            rgb().prop_map(|reflectance| MaterialKind::Lambert { reflectance }),
            rgb().prop_map(|reflectance| MaterialKind::Mirror { reflectance }),
            (rgb(), 1.0f64..3.0).prop_map(|(tint, ior)| MaterialKind::Glass { tint, ior }),
            (rgb(), 1.0f64..3.0, 0.001f64..1.0, d.clone()).prop_map(|(tint, ior, alpha, distribution)| {
                MaterialKind::RoughGlass {
                    tint,
                    ior,
                    alpha,
                    distribution,
                }
            }),
            (prop::array::uniform3(0.1f64..3.0), rgb(), 0.001f64..1.0, d).prop_map(
                |(eta, k, alpha, distribution)| MaterialKind::Conductor {
                    eta,
                    k,
                    alpha,
                    distribution
                }
            ),
            prop::array::uniform3(0.001f64..100.0).prop_map(|radiance| MaterialKind::Emitter { radiance }),
        ]
    }

    fn light_kind() -> impl Strategy<Value = LightKind> {
        let shape = prop_oneof![
            Just(AreaShape::Square),
            Just(AreaShape::Rectangle),
            Just(AreaShape::Disk),
            Just(AreaShape::Ellipse)
        ];
        prop_oneof![
            Just(LightKind::Point),
            Just(LightKind::Sun),
            (1.0f64..180.0, 0.0f64..1.0).prop_map(|(angle_deg, blend)| LightKind::Spot { angle_deg, blend }),
            (shape, 0.01f64..10.0, 0.01f64..10.0).prop_map(|(shape, x, y)| {
                // Square and disk have one size.
                let y = if matches!(shape, AreaShape::Square | AreaShape::Disk) {
                    x
                } else {
                    y
                };
                LightKind::Area {
                    shape,
                    size_x: x,
                    size_y: y,
                }
            }),
        ]
    }

    prop_compose! {
        fn scene()(
            meshes in prop::collection::vec(mesh(), 1..4),
            kinds in prop::collection::vec((kind(), prop::option::of(1.0f64..2.0)), 1..5),
            tree in prop::collection::vec((0usize..8, transform(), any::<bool>(), any::<u32>()), 1..10),
            lights in prop::collection::vec((light_kind(), rgb(), 0.1f64..1e4, rigid()), 0..3),
            camera in prop::option::of((rigid(), 1.0f64..170.0, 0.2f64..5.0)),
        ) -> Scene {
            let materials: Vec<Material> = kinds
                .into_iter()
                .enumerate()
                .map(|(i, (kind, ior))| Material { id: format!("mat{i}-material"), name: format!("mat{i}"), kind, ior })
                .collect();
            // Nodes in depth-first order: each new node's parent is on the path to the previous one.
            let mut nodes: Vec<Node> = Vec::new();
            let mut path: Vec<usize> = Vec::new();
            let mut instanced = vec![false; meshes.len()];
            let mut geometry_order: Vec<usize> = Vec::new();
            for (i, (depth, local, has_mesh, pick)) in tree.into_iter().enumerate() {
                path.truncate(depth.min(path.len()));
                let parent = path.last().copied();
                let world = parent.map_or(local, |p| nodes[p].world * local);
                let instance = (has_mesh || i == 0).then(|| {
                    let g = pick as usize % meshes.len();
                    if !instanced[g] {
                        instanced[g] = true;
                        geometry_order.push(g);
                    }
                    let groups = meshes[g].groups.len();
                    GeometryInstance {
                        geometry: g,
                        materials: (0..groups)
                            .map(|k| (pick as usize + k) % (materials.len() + 1))
                            .map(|m| m.checked_sub(1))
                            .collect(),
                    }
                });
                nodes.push(Node { name: format!("node{i}"), id: format!("node{i}"), parent, local, world, instance });
                path.push(i);
            }
            // Geometries in the order of their first instance (the reader's order), unused ones dropped.
            for n in nodes.iter_mut() {
                if let Some(inst) = &mut n.instance {
                    inst.geometry = geometry_order.iter().position(|&g| g == inst.geometry).unwrap();
                }
            }
            let geometries = geometry_order
                .iter()
                .map(|&g| Geometry { id: format!("geom{g}-mesh"), name: format!("geom{g}"), shape: Shape::Mesh(meshes[g].clone()) })
                .collect();
            // Lights and the camera with nodes of their own, as a file read from Blender has.
            let add_host = |name: &str, world: DMat4, nodes: &mut Vec<Node>| {
                nodes.push(Node { name: name.into(), id: name.into(), parent: None, local: world, world, instance: None });
            };
            let lights = lights
                .into_iter()
                .enumerate()
                .map(|(i, (kind, color, power_w, world))| {
                    let name = format!("Light{i}");
                    add_host(&name, world, &mut nodes);
                    Light { name, kind, color, power_w, world }
                })
                .collect();
            let camera = camera.map(|(world, xfov_deg, aspect_ratio)| {
                add_host("Camera", world, &mut nodes);
                Camera { name: "Camera".into(), world, xfov_deg, aspect_ratio }
            });
            Scene { file: "random.dae".into(), up_axis: "Z_UP".into(), meter: 1.0, geometries, nodes, materials, lights, camera, warnings: Vec::new() }
        }
    }

    proptest! {
        #![proptest_config(ProptestConfig { cases: 256, ..ProptestConfig::default() })]

        /// read(write(scene)) == scene for random node trees, transforms, meshes with several
        /// material blocks (some unbound), every material kind, all light kinds and a camera.
        #[test]
        fn random_scenes_round_trip(scene in scene()) {
            let back = round_trip(&scene);
            if let Err(e) = same_scene(&scene, &back) {
                return Err(TestCaseError::fail(e));
            }
        }
    }
}
