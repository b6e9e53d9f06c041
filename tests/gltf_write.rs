//! The glTF writer: a written file read back agrees with what Blender read from the original
//! (tests/fixtures/blender5/facts.json), and `sim --export-gltf` keys every piece at every frame
//! where `--export-dae` puts it (the keys decoded by the `gltf` crate's own accessor reader, the
//! frames by the COLLADA reader).

use std::path::{Path, PathBuf};
use std::process::Command;

use glam::{DMat4, DQuat, DVec3};
use icefall::scene::gltf_write::{Animation, write_glb};
use icefall::scene::{self, MaterialKind, Shape, gltf_read};
use serde_json::Value;

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/blender5")
        .join(name)
}

#[test]
fn a_written_scene_reads_back_as_blender_read_the_original() {
    let original = scene::load(&fixture("cornell.glb"), None).unwrap();
    let (bytes, warnings) = write_glb(&original, &Animation::default()).unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    let back = gltf_read::parse_bytes(&bytes, "written.glb", None).unwrap();
    let facts: Value =
        serde_json::from_str(&std::fs::read_to_string(fixture("facts.json")).unwrap()).unwrap();
    for m in facts["cornell.glb"]["meshes"].as_array().unwrap() {
        let name = m["name"].as_str().unwrap();
        let node = back
            .nodes
            .iter()
            .find(|n| n.name == name)
            .unwrap_or_else(|| panic!("{name}"));
        let inst = node.instance.as_ref().unwrap();
        let Shape::Mesh(mesh) = &back.geometries[inst.geometry].shape else {
            panic!()
        };
        assert_eq!(
            mesh.triangles.len() as u64,
            m["triangles"].as_u64().unwrap(),
            "{name}"
        );
        let (lo, hi) = mesh.bounds(&node.world).unwrap();
        for k in 0..3 {
            assert!(
                (lo[k] - m["bbox_min"][k].as_f64().unwrap()).abs() < 1e-4,
                "{name} min"
            );
            assert!(
                (hi[k] - m["bbox_max"][k].as_f64().unwrap()).abs() < 1e-4,
                "{name} max"
            );
        }
    }
    for l in facts["cornell.glb"]["lights"].as_array().unwrap() {
        let ours = back.lights.iter().find(|x| x.name == l["name"]).unwrap();
        let q = l["power_w"].as_f64().unwrap();
        assert!(
            (ours.power_w - q).abs() < 0.01 * q,
            "{}: {} vs {q}",
            ours.name,
            ours.power_w
        );
        let p = ours.world.transform_point3(DVec3::ZERO);
        for k in 0..3 {
            assert!((p[k] - l["position"][k].as_f64().unwrap()).abs() < 1e-4);
        }
    }
    let cam = back.camera.as_ref().unwrap();
    let blender_cam = &facts["cornell.glb"]["camera"];
    assert!((cam.xfov_deg - blender_cam["xfov_deg"].as_f64().unwrap()).abs() < 0.01);
    for k in 0..3 {
        assert!((cam.forward()[k] - blender_cam["forward"][k].as_f64().unwrap()).abs() < 1e-4);
    }
    // Materials come back as the same kinds with the same numbers.
    assert_eq!(back.materials.len(), original.materials.len());
    for (a, b) in original.materials.iter().zip(&back.materials) {
        assert_eq!(a.name, b.name);
        match (a.kind, b.kind) {
            (
                MaterialKind::RoughGlass { ior: i, alpha: x, .. },
                MaterialKind::RoughGlass { ior: j, alpha: y, .. },
            ) => {
                assert!((i - j).abs() < 1e-6 && (x - y).abs() < 1e-6, "{}", a.name)
            }
            (MaterialKind::Emitter { radiance: r }, MaterialKind::Emitter { radiance: s }) => {
                assert!((0..3).all(|c| (r[c] - s[c]).abs() < 1e-5), "{r:?} vs {s:?}")
            }
            (MaterialKind::Lambert { reflectance: r }, MaterialKind::Lambert { reflectance: s }) => {
                assert!((0..3).all(|c| (r[c] - s[c]).abs() < 1e-6))
            }
            (x, y) => panic!("{}: {x:?} came back as {y:?}", a.name),
        }
    }
}

/// The node's local transform at key `k` of the file's first animation, decoded by the crate.
fn keyed_pose(doc: &gltf::Document, buffers: &[Vec<u8>], node: usize, k: usize) -> DMat4 {
    let anim = doc.animations().next().expect("an animation");
    let mut t = None;
    let mut r = None;
    for ch in anim.channels().filter(|c| c.target().node().index() == node) {
        let reader = ch.reader(|b| Some(buffers[b.index()].as_slice()));
        match reader.read_outputs().unwrap() {
            gltf::animation::util::ReadOutputs::Translations(mut it) => t = it.nth(k),
            gltf::animation::util::ReadOutputs::Rotations(rot) => r = rot.into_f32().nth(k),
            _ => {}
        }
    }
    let n = doc.nodes().nth(node).unwrap();
    let (_, _, s) = n.transform().decomposed();
    let [x, y, z, w] = r.unwrap().map(f64::from);
    DMat4::from_scale_rotation_translation(
        DVec3::from_array(s.map(f64::from)),
        DQuat::from_xyzw(x, y, z, w).normalize(),
        DVec3::from_array(t.unwrap().map(f64::from)),
    )
}

#[test]
fn export_gltf_keys_every_piece_where_export_dae_puts_it() {
    let tmp = tempfile::tempdir().unwrap();
    let glb = tmp.path().join("out.glb");
    let frames = tmp.path().join("frames");
    let out = Command::new(env!("CARGO_BIN_EXE_icefall"))
        .args(["sim", "--frames", "30", "--no-render", "--out"])
        .arg(tmp.path().join("run"))
        .arg("--export-gltf")
        .arg(&glb)
        .arg("--export-dae")
        .arg(&frames)
        .arg(fixture("cube12.glb"))
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let bytes = std::fs::read(&glb).unwrap();
    let g = gltf::Gltf::from_slice(&bytes).unwrap();
    let buffers = vec![g.blob.clone().unwrap()];
    let y_up_to_z_up = DMat4::from_rotation_x(std::f64::consts::FRAC_PI_2);
    let mut worst: f64 = 0.0;
    for k in [0usize, 1, 10, 20, 30] {
        let dae = scene::load(&frames.join(format!("frame_{k:04}.dae")), None).unwrap();
        for node in g.document.nodes().filter(|n| n.mesh().is_some()) {
            let name = node.name().unwrap();
            let ours = dae.nodes.iter().find(|n| n.name == name).unwrap();
            let Shape::Mesh(mesh) = &dae.geometries[ours.instance.as_ref().unwrap().geometry].shape else {
                panic!()
            };
            // World of the keyed node in Z-up: C · M · C⁻¹ (the pieces are top-level nodes).
            let m =
                y_up_to_z_up * keyed_pose(&g.document, &buffers, node.index(), k) * y_up_to_z_up.inverse();
            for p in &mesh.positions {
                let a = m.transform_point3(*p);
                let b = ours.world.transform_point3(*p);
                worst = worst.max((a - b).length());
            }
        }
    }
    assert!(worst < 1e-4, "worst vertex distance {worst} m");
}

#[test]
fn the_shipped_glb_is_the_shipped_dae() {
    // fractures/cube_cracked.glb is `icefall sim fractures/cube_cracked.dae --frames 0 --no-render
    // --export-gltf fractures/cube_cracked.glb`; both read with the same materials file.
    let info = |file: &str| -> Value {
        let out = Command::new(env!("CARGO_BIN_EXE_icefall"))
            .args(["info", "--json", file])
            .current_dir(env!("CARGO_MANIFEST_DIR"))
            .output()
            .unwrap();
        assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
        serde_json::from_slice(&out.stdout).unwrap()
    };
    let (dae, glb) = (
        info("fractures/cube_cracked.dae"),
        info("fractures/cube_cracked.glb"),
    );
    let close = |a: &Value, b: &Value, tol: f64| {
        (0..3).all(|k| (a[k].as_f64().unwrap() - b[k].as_f64().unwrap()).abs() <= tol)
    };
    let nodes = dae["nodes"].as_array().unwrap();
    assert_eq!(nodes.len(), glb["nodes"].as_array().unwrap().len());
    for (a, b) in nodes.iter().zip(glb["nodes"].as_array().unwrap()) {
        assert_eq!(
            (&a["name"], &a["triangles"], &a["closed"]),
            (&b["name"], &b["triangles"], &b["closed"])
        );
        if a["kind"] == "mesh" {
            assert!(
                close(&a["bbox_min"], &b["bbox_min"], 1e-5) && close(&a["bbox_max"], &b["bbox_max"], 1e-5),
                "{}",
                a["name"]
            );
        }
    }
    assert_eq!(
        dae["lights"].as_array().unwrap().len(),
        glb["lights"].as_array().unwrap().len()
    );
    for (a, b) in dae["lights"]
        .as_array()
        .unwrap()
        .iter()
        .zip(glb["lights"].as_array().unwrap())
    {
        assert_eq!((&a["name"], &a["kind"]), (&b["name"], &b["kind"]));
        assert!((a["power_w"].as_f64().unwrap() - b["power_w"].as_f64().unwrap()).abs() < 1e-9);
        assert!(close(&a["position"], &b["position"], 1e-6));
    }
    for key in ["position", "forward", "up"] {
        assert!(
            close(&dae["camera"][key], &glb["camera"][key], 1e-6),
            "camera {key}"
        );
    }
    let materials = dae["materials"].as_array().unwrap();
    assert_eq!(materials.len(), glb["materials"].as_array().unwrap().len());
    for (a, b) in materials.iter().zip(glb["materials"].as_array().unwrap()) {
        assert_eq!(
            (&a["name"], &a["kind"], &a["ior"], &a["alpha"]),
            (&b["name"], &b["kind"], &b["ior"], &b["alpha"])
        );
        // glTF colour factors are 32-bit floats.
        assert!(close(&a["color"], &b["color"], 1e-6), "{}", a["name"]);
    }
}
