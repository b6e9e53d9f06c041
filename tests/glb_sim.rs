//! The main job on a glTF file: `icefall sim fractures/cube_cracked.glb` renders, and its run is
//! the run of `fractures/cube_cracked.dae` (the `.glb` is that scene written by `--export-gltf`,
//! so the two differ only by glTF's 32-bit floats). Also the shipped `.glb` by name, and
//! `--export-gltf` keying the run it belongs to (the simulation runs once).

mod cli_support;

use std::path::Path;

use cli_support::icefall;
use glam::DVec3;
use icefall::scene::{Scene, collada_write};

/// (frame, piece) → position, from a trajectory.csv.
fn positions(path: &Path) -> Vec<(u64, String, DVec3)> {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let (f, p, x) = (col("frame"), col("piece"), col("x"));
    lines
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            let num = |i: usize| v[i].parse::<f64>().unwrap();
            (
                v[f].parse().unwrap(),
                v[p].to_string(),
                DVec3::new(num(x), num(x + 1), num(x + 2)),
            )
        })
        .collect()
}

#[test]
fn the_main_job_renders_a_glb_and_runs_as_the_dae_does() {
    let repo = Path::new(env!("CARGO_MANIFEST_DIR"));
    let tmp = tempfile::tempdir().unwrap();
    let out = |name: &str| tmp.path().join(name).display().to_string();
    // Frame 14 is the impact; two frames after it the pieces touch each other.
    let frames = "16";
    let (ok, stdout, stderr) = icefall(
        repo,
        &[
            "sim",
            "fractures/cube_cracked.glb",
            "--frames",
            frames,
            "--size",
            "40x30",
            "--spp",
            "1",
            "--out",
            &out("glb"),
        ],
    );
    assert!(ok, "{stderr}");
    assert!(stdout.contains("30 pieces"), "{stdout}");
    assert!(stdout.contains("impact at t = 0.5583 s (frame 14"), "{stdout}");
    let rendered = std::fs::read_dir(tmp.path().join("glb/frames"))
        .unwrap()
        .filter(|e| e.as_ref().unwrap().path().extension().is_some_and(|x| x == "png"))
        .count();
    assert_eq!(rendered, 16, "frames 1..=16");
    assert!(tmp.path().join("glb/cube_cracked.gif").is_file());

    let (ok, _, stderr) = icefall(
        repo,
        &[
            "sim",
            "fractures/cube_cracked.dae",
            "--frames",
            frames,
            "--no-render",
            "--out",
            &out("dae"),
        ],
    );
    assert!(ok, "{stderr}");
    let glb = positions(&tmp.path().join("glb/trajectory.csv"));
    let dae = positions(&tmp.path().join("dae/trajectory.csv"));
    assert_eq!(glb.len(), dae.len());
    assert_eq!(glb.len(), 17 * 30);
    let mut worst_before = 0.0f64;
    let mut worst_after = 0.0f64;
    for ((fa, pa, a), (fb, pb, b)) in glb.iter().zip(&dae) {
        assert_eq!((fa, pa), (fb, pb));
        let d = (*a - *b).length();
        if *fa < 14 {
            worst_before = worst_before.max(d);
        } else {
            worst_after = worst_after.max(d);
        }
    }
    // Until the impact (frame 14) the runs differ by the floats' rounding; after it, contacts between pieces
    // amplify that (chaotically: by frame 32 it is centimetres), but not yet by a millimetre.
    assert!(worst_before < 1e-5, "{worst_before} m before the impact");
    assert!(worst_after < 1e-3, "{worst_after} m after the impact");
}

#[test]
fn the_shipped_glb_is_found_by_name_by_every_command() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, stdout, stderr) = icefall(dir.path(), &["info", "cube_cracked.glb", "--json"]);
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("using the shipped scene cube_cracked.glb"),
        "{stderr}"
    );
    let info: serde_json::Value = serde_json::from_str(&stdout).unwrap();
    assert_eq!(info["file"], "cube_cracked.glb (shipped)");
    let (ok, _, stderr) = icefall(
        dir.path(),
        &["sim", "cube_cracked.glb", "--frames", "1", "--no-render"],
    );
    assert!(ok, "{stderr}");
    assert!(dir.path().join("anim/cube_cracked/trajectory.csv").is_file());
    let (ok, stdout, _) = icefall(dir.path(), &["scenes"]);
    assert!(ok && stdout.contains("cube_cracked.dae, .glb"), "{stdout}");
}

#[test]
fn export_gltf_keys_the_run_it_belongs_to() {
    // An inside-out piece: the simulation warns once per run.
    let mut scene = Scene::empty("inside_out.dae");
    let mut mesh = icefall::scene::box_mesh(DVec3::new(-0.1, -0.1, 1.0), DVec3::new(0.1, 0.1, 1.2));
    mesh.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    scene.geometries.push(icefall::scene::Geometry {
        id: "g".into(),
        name: "g".into(),
        shape: icefall::scene::Shape::Mesh(mesh),
    });
    scene.nodes.push(icefall::scene::Node {
        name: "piece".into(),
        id: "piece".into(),
        parent: None,
        local: glam::DMat4::IDENTITY,
        world: glam::DMat4::IDENTITY,
        instance: Some(icefall::scene::GeometryInstance {
            geometry: 0,
            materials: vec![None],
        }),
    });
    let tmp = tempfile::tempdir().unwrap();
    let input = tmp.path().join("inside_out.dae");
    collada_write::write_file(&scene, &input).unwrap();
    let glb = tmp.path().join("out.glb").display().to_string();
    let run = tmp.path().join("run").display().to_string();
    let (ok, stdout, stderr) = icefall(
        tmp.path(),
        &[
            "sim",
            "inside_out.dae",
            "--frames",
            "5",
            "--no-render",
            "--export-gltf",
            &glb,
            "--out",
            &run,
        ],
    );
    assert!(ok, "{stderr}");
    assert_eq!(stderr.matches("inside out").count(), 1, "{stderr}");
    assert!(stdout.contains("out.glb (6 frames)"), "{stdout}");
    let read = icefall::scene::gltf_read::read_file(Path::new(&glb)).unwrap();
    assert!(read.nodes.iter().any(|n| n.name == "piece"));
}
