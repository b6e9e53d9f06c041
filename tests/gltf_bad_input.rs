//! Broken glTF files: each is one thing broken in a real Blender 5.2 export, and each must be one
//! error naming the JSON pointer or GLB chunk that is wrong (never a panic), and from the command
//! line exit code 1 with a one-line `error: FILE: WHERE: what`.

mod gltf_support;

use std::path::Path;
use std::process::Command;

use icefall::scene::gltf_read;
use serde_json::{Value, json};

const CUBE: &[u8] = include_bytes!("fixtures/blender5/cube12.glb");

fn err(bytes: &[u8]) -> String {
    gltf_read::parse_bytes(bytes, "bad.glb", None)
        .map(|_| ())
        .expect_err("should not load")
        .to_string()
}

fn mutated(change: impl FnOnce(&mut Value, &mut Vec<u8>)) -> Vec<u8> {
    let (mut json, mut bin) = gltf_support::split(CUBE);
    change(&mut json, &mut bin);
    gltf_support::join(&json, &bin)
}

fn position_accessor(json: &Value) -> usize {
    json["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
        .as_u64()
        .unwrap() as usize
}

#[test]
fn the_fixture_itself_loads() {
    gltf_read::parse_bytes(CUBE, "cube12.glb", None).unwrap();
    // Taking it apart and back together changes nothing that matters.
    let again = mutated(|_, _| {});
    gltf_read::parse_bytes(&again, "again.glb", None).unwrap();
}

#[test]
fn a_truncated_glb_names_the_header() {
    for len in [4, 11, 100, CUBE.len() / 2, CUBE.len() - 1] {
        let e = err(&CUBE[..len]);
        assert!(e.starts_with("bad.glb: GLB"), "{len}: {e}");
    }
}

#[test]
fn a_corrupt_json_chunk_is_located() {
    let (_, bin) = gltf_support::split(CUBE);
    let e = err(&gltf_support::join_text(
        b"{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [",
        &bin,
    ));
    assert!(e.starts_with("bad.glb: GLB JSON chunk: "), "{e}");
}

#[test]
fn an_accessor_out_of_its_buffer_view_is_named() {
    let bytes = mutated(|json, _| {
        let a = position_accessor(json);
        json["accessors"][a]["count"] = json!(100_000);
    });
    let e = err(&bytes);
    assert!(e.contains(": /accessors/") && e.contains("do not fit"), "{e}");
}

#[test]
fn a_huge_count_is_refused_before_allocating() {
    let bytes = mutated(|json, _| {
        let a = position_accessor(json);
        json["accessors"][a]["count"] = json!(4_000_000_000u64);
    });
    let e = err(&bytes);
    assert!(e.contains(": /accessors/"), "{e}");
}

#[test]
fn a_buffer_view_past_the_buffer_is_named() {
    let bytes = mutated(|json, _| {
        json["bufferViews"][0]["byteLength"] = json!(10_000_000);
    });
    let e = err(&bytes);
    assert!(
        e.contains(": /bufferViews/0: ") && e.contains("outside buffer 0"),
        "{e}"
    );
}

#[test]
fn a_nan_position_is_named() {
    let bytes = mutated(|json, bin| {
        let a = position_accessor(json);
        let view = json["accessors"][a]["bufferView"].as_u64().unwrap() as usize;
        let at = json["bufferViews"][view]["byteOffset"].as_u64().unwrap_or(0) as usize
            + json["accessors"][a]["byteOffset"].as_u64().unwrap_or(0) as usize;
        bin[at + 4..at + 8].copy_from_slice(&f32::NAN.to_le_bytes());
    });
    let e = err(&bytes);
    assert!(
        e.contains(": /accessors/") && e.contains("element 0 is not finite"),
        "{e}"
    );
}

#[test]
fn an_index_past_the_vertices_is_named() {
    let bytes = mutated(|json, bin| {
        let a = json["meshes"][0]["primitives"][0]["indices"].as_u64().unwrap() as usize;
        let view = json["accessors"][a]["bufferView"].as_u64().unwrap() as usize;
        let at = json["bufferViews"][view]["byteOffset"].as_u64().unwrap_or(0) as usize;
        bin[at] = 0xff;
        bin[at + 1] = 0xff;
    });
    let e = err(&bytes);
    assert!(e.contains(": /meshes/0/primitives/0/indices: index "), "{e}");
}

#[test]
fn a_cycle_in_the_node_graph_is_named() {
    let bytes = mutated(|json, _| {
        json["nodes"][0]["children"] = json!([1]);
        json["nodes"][1]["children"] = json!([0]);
    });
    let e = err(&bytes);
    assert!(e.contains(": /nodes/") && e.contains("reached twice"), "{e}");
}

#[test]
fn a_reference_to_a_missing_node_is_a_json_pointer() {
    let bytes = mutated(|json, _| {
        json["scenes"][0]["nodes"] = json!([999]);
    });
    let e = err(&bytes);
    assert!(e.starts_with("bad.glb: /scenes/0/nodes/0: "), "{e}");
}

#[test]
fn a_missing_bin_file_is_named_from_the_command_line() {
    let dir = tempfile::tempdir().unwrap();
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/blender5/cube12_separate.gltf");
    let file = dir.path().join("alone.gltf");
    std::fs::copy(&src, &file).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_icefall"))
        .arg("info")
        .arg(&file)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{stderr}");
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.starts_with(&format!("error: {}: /buffers/0: cannot read", file.display()))
            && stderr.contains("cube12_separate.bin"),
        "{stderr}"
    );
}

#[test]
fn a_scene_without_a_scene_list_is_read_with_a_warning() {
    let bytes = mutated(|json, _| {
        json.as_object_mut().unwrap().remove("scenes");
        json.as_object_mut().unwrap().remove("scene");
    });
    let scene = gltf_read::parse_bytes(&bytes, "noscene.glb", None).unwrap();
    assert_eq!(scene.nodes.len(), 12);
    assert!(
        scene.warnings.iter().any(|w| w.contains("no scene")),
        "{:?}",
        scene.warnings
    );
}

#[test]
fn line_primitives_are_skipped_with_a_warning() {
    let bytes = mutated(|json, _| {
        json["meshes"][0]["primitives"][0]["mode"] = json!(1);
    });
    let scene = gltf_read::parse_bytes(&bytes, "lines.glb", None).unwrap();
    assert!(
        scene.warnings.iter().any(|w| w.contains("Lines skipped")),
        "{:?}",
        scene.warnings
    );
}
