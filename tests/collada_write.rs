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
        triangle_group: (0..12).map(|t| (t * n / 12) as u32).collect(),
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

/// Writes the sample scene for a look in Blender:
/// `ICEFALL_SAMPLE_OUT=/tmp/sample.dae cargo test --release --test collada_write -- --ignored`
/// then `python3 tools/check_blender_import.py /tmp/sample.dae`.
#[test]
#[ignore]
fn write_sample_for_blender() {
    let path = std::env::var("ICEFALL_SAMPLE_OUT").unwrap_or_else(|_| "/tmp/icefall_sample.dae".into());
    write_file(&sample_scene(), std::path::Path::new(&path)).unwrap();
}
