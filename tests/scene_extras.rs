//! What real files hold beyond the basics: Blender's area light shapes (read and written as
//! Blender 4.5 writes them, checked on a file Blender wrote), ambient lights, a COLLADA file
//! without `<scene>`, a harmless `<!DOCTYPE COLLADA>`.

use std::path::{Path, PathBuf};

use icefall::scene::{AreaShape, LightKind, Scene, collada_read, collada_write};
use serde_json::Value;

fn fixture(path: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(path)
}

/// `<area_shape>` of every light in a COLLADA text, by light id (read with roxmltree directly).
fn area_shape_codes(text: &str) -> Vec<(String, i64)> {
    let doc = roxmltree::Document::parse(text).unwrap();
    let mut codes: Vec<(String, i64)> = doc
        .descendants()
        .filter(|n| n.has_tag_name("light"))
        .filter_map(|light| {
            let code = light.descendants().find(|n| n.has_tag_name("area_shape"))?;
            let name = light.attribute("name").unwrap_or_default().to_string();
            Some((name, code.text()?.trim().parse().ok()?))
        })
        .collect();
    codes.sort();
    codes
}

#[test]
fn blenders_area_shapes_are_read_and_written_as_blender_writes_them() {
    // tools/make_area_shapes.py: one area light of each shape, written by Blender 4.5.
    let path = fixture("blender4_lights/area_shapes.dae");
    let text = std::fs::read_to_string(&path).unwrap();
    let facts: Vec<Value> =
        serde_json::from_str(&std::fs::read_to_string(fixture("blender4_lights/area_shapes.json")).unwrap())
            .unwrap();
    // What Blender 4.5 writes: its own enum.
    assert_eq!(
        area_shape_codes(&text),
        [
            ("Disk".to_string(), 4),
            ("Ellipse".to_string(), 5),
            ("Rectangle".to_string(), 1),
            ("Square".to_string(), 0)
        ]
    );
    let scene = collada_read::read_file(&path).unwrap();
    for f in &facts {
        let name = f["name"].as_str().unwrap();
        let light = scene.lights.iter().find(|l| l.name == name).expect(name);
        let LightKind::Area {
            shape,
            size_x,
            size_y,
        } = light.kind
        else {
            panic!("{name}: {:?}", light.kind)
        };
        let expected = match f["shape"].as_str().unwrap() {
            "square" => AreaShape::Square,
            "rectangle" => AreaShape::Rectangle,
            "disk" => AreaShape::Disk,
            "ellipse" => AreaShape::Ellipse,
            other => panic!("{other}"),
        };
        assert_eq!(shape, expected, "{name}");
        // Blender keeps size_y for every shape; square and disk use size for both.
        let want_y = match expected {
            AreaShape::Square | AreaShape::Disk => f["size"].as_f64().unwrap(),
            _ => f["size_y"].as_f64().unwrap(),
        };
        assert!((size_x - f["size"].as_f64().unwrap()).abs() < 1e-6, "{name}");
        assert!((size_y - want_y).abs() < 1e-6, "{name}");
        assert!(
            (light.power_w - f["power_w"].as_f64().unwrap()).abs() < 1e-4,
            "{name}"
        );
        let at = light.world.transform_point3(glam::DVec3::ZERO);
        for k in 0..3 {
            assert!(
                (at[k] - f["position"][k].as_f64().unwrap()).abs() < 1e-6,
                "{name}"
            );
        }
    }
    // --export-dae writes the codes Blender wrote, and reads back the same lights.
    let written = collada_write::write_string(&scene);
    assert_eq!(area_shape_codes(&written), area_shape_codes(&text));
    let back = collada_read::parse_str(&written, "written.dae").unwrap();
    for (a, b) in scene.lights.iter().zip(&back.lights) {
        assert_eq!((&a.name, a.kind), (&b.name, b.kind));
    }
}

#[test]
fn area_shapes_blender_does_not_have_are_refused_with_the_ones_it_has() {
    let text = std::fs::read_to_string(fixture("blender4_lights/area_shapes.dae")).unwrap();
    for bad in ["2", "3", "7"] {
        let edited = text.replacen(
            r#"<area_shape sid="area_shape" type="int">4</area_shape>"#,
            &format!(r#"<area_shape sid="area_shape" type="int">{bad}</area_shape>"#),
            1,
        );
        assert_ne!(edited, text);
        let err = collada_read::parse_str(&edited, "x.dae").unwrap_err().to_string();
        assert!(
            err.contains(&format!("area_shape {bad} is not")) && err.contains("4 disk"),
            "{err}"
        );
    }
}

fn handwritten(name: &str) -> String {
    std::fs::read_to_string(fixture(&format!("handwritten/{name}"))).unwrap()
}

#[test]
fn an_ambient_light_is_not_dropped_without_a_word() {
    let scene = collada_read::parse_str(&handwritten("polygons_ngons.dae"), "ngons.dae").unwrap();
    let ambient: Vec<&String> = scene.warnings.iter().filter(|w| w.contains("ambient")).collect();
    assert_eq!(ambient.len(), 1, "{:?}", scene.warnings);
    assert!(ambient[0].contains("not rendered"), "{}", ambient[0]);
    assert!(ambient[0].contains("0.1"), "its colour: {}", ambient[0]);
}

fn without_scene(text: &str) -> String {
    let start = text.find("<scene>").expect("a <scene>");
    let end = text.find("</scene>").unwrap() + "</scene>".len();
    format!("{}{}", &text[..start], &text[end..])
}

#[test]
fn a_file_without_scene_is_read_from_its_first_visual_scene_with_a_warning() {
    let text = handwritten("blender_matrix.dae");
    let with = collada_read::parse_str(&text, "x.dae").unwrap();
    assert!(with.warnings.iter().all(|w| !w.contains("<scene>")));
    let without = collada_read::parse_str(&without_scene(&text), "x.dae").unwrap();
    let warning: Vec<&String> = without
        .warnings
        .iter()
        .filter(|w| w.contains("<scene>"))
        .collect();
    assert_eq!(warning.len(), 1, "{:?}", without.warnings);
    assert!(warning[0].contains("read the first"), "{}", warning[0]);
    assert_eq!(
        Scene {
            warnings: with.warnings.clone(),
            ..without
        },
        with
    );
}

#[test]
fn a_doctype_without_entities_is_read_and_entities_are_refused() {
    let text = handwritten("blender_matrix.dae");
    let plain = collada_read::parse_str(&text, "x.dae").unwrap();
    let body = text.find("<COLLADA").unwrap();
    for doctype in [
        "<!DOCTYPE COLLADA>",
        r#"<!DOCTYPE COLLADA SYSTEM "collada_schema_1_4.dtd">"#,
        "<!DOCTYPE COLLADA [ <!ELEMENT COLLADA ANY> ]>",
    ] {
        let with = format!("{}{doctype}\n{}", &text[..body], &text[body..]);
        let scene = collada_read::parse_str(&with, "x.dae").unwrap_or_else(|e| panic!("{doctype}: {e}"));
        assert_eq!(scene, plain, "{doctype}");
    }
    // Billion laughs: entity declarations stay refused, located at the declaration.
    let laughs = format!(
        "{}<!DOCTYPE COLLADA [\n <!ENTITY a \"aaaaaaaa\">\n <!ENTITY b \"&a;&a;&a;&a;&a;&a;&a;&a;\">\n]>\n{}",
        &text[..body],
        &text[body..]
    );
    let err = collada_read::parse_str(&laughs, "x.dae").unwrap_err();
    assert!(err.to_string().contains("declares entities"), "{err}");
    let line = laughs[..laughs.find("<!ENTITY").unwrap()].matches('\n').count() as u32 + 1;
    assert_eq!(err.pos.unwrap().0, line);
}

#[test]
fn a_hemisphere_lamp_is_read_as_a_sun_with_a_warning() {
    // Blender 2.7x's hemi lamp (`type` 3): Blender 2.8+ reads it as a sun.
    let text = std::fs::read_to_string(fixture("blender4_lights/area_shapes.dae")).unwrap();
    let hemi = text.replacen(
        r#"<type sid="type" type="int">4</type>"#,
        r#"<type sid="type" type="int">3</type>"#,
        1,
    );
    assert_ne!(hemi, text);
    let scene = collada_read::parse_str(&hemi, "hemi.dae").unwrap();
    let suns: Vec<_> = scene.lights.iter().filter(|l| l.kind == LightKind::Sun).collect();
    assert_eq!(suns.len(), 1);
    let warning: Vec<&String> = scene
        .warnings
        .iter()
        .filter(|w| w.contains("hemisphere"))
        .collect();
    assert_eq!(warning.len(), 1, "{:?}", scene.warnings);
    assert!(
        warning[0].contains(&format!("\"{}\"", suns[0].name)),
        "{}",
        warning[0]
    );
}
