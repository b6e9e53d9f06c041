//! The glTF reader against real Blender 5.2 files (tests/fixtures/blender5, made by
//! tools/make_gltf_fixtures.py): `icefall info --json` must agree with what Blender's own glTF
//! importer read back from the same file (facts.json): mesh nodes, triangles, world bounds within
//! 0.1 mm, lights (kind, power within 1 %, position), the camera.

use std::path::{Path, PathBuf};
use std::process::Command;

use serde_json::Value;

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/blender5")
}

fn facts() -> Value {
    serde_json::from_str(&std::fs::read_to_string(dir().join("facts.json")).unwrap()).unwrap()
}

fn info(file: &Path) -> Value {
    let out = Command::new(env!("CARGO_BIN_EXE_icefall"))
        .args(["info", "--json"])
        .arg(file)
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

fn vec3(v: &Value) -> [f64; 3] {
    let a = v.as_array().unwrap_or_else(|| panic!("not an array: {v}"));
    [0, 1, 2].map(|k| a[k].as_f64().unwrap())
}

fn assert_close(what: &str, a: [f64; 3], b: [f64; 3], tol: f64) {
    for k in 0..3 {
        assert!((a[k] - b[k]).abs() <= tol, "{what}: {a:?} vs Blender's {b:?}");
    }
}

fn by_name<'a>(list: &'a Value, name: &str) -> Option<&'a Value> {
    list.as_array().unwrap().iter().find(|n| n["name"] == name)
}

fn check(file: &str) {
    let all = facts();
    let blender = &all[file];
    let ours = info(&dir().join(file));
    let meshes = blender["meshes"].as_array().unwrap();
    assert_eq!(
        ours["nodes"].as_array().unwrap().len(),
        meshes.len(),
        "{file}: mesh nodes"
    );
    for m in meshes {
        let name = m["name"].as_str().unwrap();
        let n = by_name(&ours["nodes"], name).unwrap_or_else(|| panic!("{file}: no node {name}"));
        assert_eq!(n["triangles"], m["triangles"], "{file} {name}: triangles");
        assert_close(
            &format!("{file} {name} min"),
            vec3(&n["bbox_min"]),
            vec3(&m["bbox_min"]),
            1e-4,
        );
        assert_close(
            &format!("{file} {name} max"),
            vec3(&n["bbox_max"]),
            vec3(&m["bbox_max"]),
            1e-4,
        );
    }
    let lights = blender["lights"].as_array().unwrap();
    assert_eq!(
        ours["lights"].as_array().unwrap().len(),
        lights.len(),
        "{file}: lights"
    );
    for l in lights {
        let name = l["name"].as_str().unwrap();
        let o = by_name(&ours["lights"], name).unwrap_or_else(|| panic!("{file}: no light {name}"));
        assert_eq!(o["kind"], l["kind"], "{file} {name}");
        let (p, q) = (o["power_w"].as_f64().unwrap(), l["power_w"].as_f64().unwrap());
        assert!(
            (p - q).abs() <= 0.01 * q,
            "{file} {name}: power {p} W vs Blender's {q} W"
        );
        assert_close(
            &format!("{file} {name} position"),
            vec3(&o["position"]),
            vec3(&l["position"]),
            1e-4,
        );
    }
    match (&ours["camera"], &blender["camera"]) {
        (Value::Null, Value::Null) => {}
        (o, b) => {
            assert!(
                !o.is_null() && !b.is_null(),
                "{file}: camera {o} vs Blender's {b}"
            );
            for key in ["position", "forward", "up"] {
                assert_close(
                    &format!("{file} camera {key}"),
                    vec3(&o[key]),
                    vec3(&b[key]),
                    1e-4,
                );
            }
            let (x, y) = (o["xfov_deg"].as_f64().unwrap(), b["xfov_deg"].as_f64().unwrap());
            assert!((x - y).abs() < 0.01, "{file}: camera xfov {x}° vs Blender's {y}°");
        }
    }
}

#[test]
fn cracked_cube_glb_agrees_with_blender() {
    check("cube12.glb");
}

#[test]
fn pieces_under_a_scaled_rotated_empty_agree_with_blender() {
    check("cube40_parented.glb");
}

#[test]
fn cornell_box_with_camera_and_lights_agrees_with_blender() {
    check("cornell.glb");
}

#[test]
fn gltf_with_a_separate_bin_agrees_with_blender() {
    check("cube12_separate.gltf");
}

#[test]
fn lights_and_camera_are_what_was_set_in_blender() {
    // The round trip Blender scene → glTF → icefall: the powers set before the export.
    let all = facts();
    let before = &all["cornell.glb"]["blender_scene"];
    let ours = info(&dir().join("cornell.glb"));
    for l in before["lights"].as_array().unwrap() {
        let name = l["name"].as_str().unwrap();
        if l["kind"] == "area" {
            continue; // dropped by Blender's exporter; see the sidecar tests
        }
        let o = by_name(&ours["lights"], name).unwrap();
        let (p, q) = (o["power_w"].as_f64().unwrap(), l["power_w"].as_f64().unwrap());
        assert!(
            (p - q).abs() <= 0.01 * q,
            "{name}: {p} W vs the {q} W set in Blender"
        );
    }
    let x = ours["camera"]["xfov_deg"].as_f64().unwrap();
    let y = before["camera"]["xfov_deg"].as_f64().unwrap();
    assert!((x - y).abs() < 0.01, "xfov {x}° vs the {y}° set in Blender");
}

#[test]
fn cracked_pieces_are_closed_after_welding() {
    // Blender writes a vertex per face corner (flat shading); the pieces must come out closed.
    let ours = info(&dir().join("cube12.glb"));
    for n in ours["nodes"].as_array().unwrap() {
        assert_eq!(n["closed"], true, "{} is not closed", n["name"]);
    }
}

#[test]
fn a_lights_table_turns_blenders_leftover_empty_into_its_area_light() {
    let all = facts();
    let area = by_name(&all["cornell.glb"]["blender_scene"]["lights"], "Area")
        .unwrap()
        .clone();
    let tmp = tempfile::tempdir().unwrap();
    let scene = tmp.path().join("cornell.glb");
    std::fs::copy(dir().join("cornell.glb"), &scene).unwrap();
    std::fs::write(
        tmp.path().join("cornell.materials.toml"),
        "[lights.Area]\npower = 200.0\nsize = 1.0\n",
    )
    .unwrap();
    let ours = info(&scene);
    let light = by_name(&ours["lights"], "Area").expect("the area light is back");
    assert_eq!(light["kind"], "area");
    assert_eq!(light["power_w"].as_f64(), area["power_w"].as_f64());
    assert_close(
        "Area position",
        vec3(&light["position"]),
        vec3(&area["position"]),
        1e-4,
    );
    assert_eq!(ours["lights"].as_array().unwrap().len(), 4);

    // It faces where Blender's light faced: down, onto the floor.
    let s = icefall::scene::load(&scene, None).unwrap();
    let l = s.lights.iter().find(|l| l.name == "Area").unwrap();
    let forward = l.world.transform_vector3(-glam::DVec3::Z).to_array();
    assert_close("Area forward", forward, vec3(&area["forward"]), 1e-4);

    std::fs::write(
        tmp.path().join("cornell.materials.toml"),
        "[lights.Nope]\npower = 1.0\n",
    )
    .unwrap();
    let err = icefall::scene::load(&scene, None).unwrap_err().to_string();
    assert!(err.contains("[lights.Nope]") && err.contains("Area"), "{err}");
}
