//! The `shape`, `fracture` and `bubbles` commands end to end (through the COLLADA writer and
//! reader), and their refusals of bad arguments: exit code 1 and one clear line.

use std::path::Path;
use std::process::{Command, Output};

use glam::DVec3;
use icefall::ice::point_in_mesh::Solid;
use icefall::scene::{self, Shape};

fn icefall(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_icefall"))
        .args(args)
        .output()
        .expect("run icefall")
}

fn ok(args: &[&str]) -> String {
    let out = icefall(args);
    assert!(
        out.status.success(),
        "{args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Runs a command that must fail with exit code 1 and an error line containing `needle`.
fn refused(args: &[&str], needle: &str) {
    let out = icefall(args);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{args:?}: {stderr}");
    assert!(
        stderr.starts_with("error: ") && stderr.contains(needle),
        "{args:?}: {stderr}"
    );
    assert_eq!(stderr.trim_end().lines().count(), 1, "{args:?}: {stderr}");
}

fn p(path: &Path) -> &str {
    path.to_str().unwrap()
}

#[test]
fn shape_fracture_bubbles_pipeline_round_trips() {
    let dir = tempfile::tempdir().unwrap();
    let (shape, cracked, bubbly) = (
        dir.path().join("m.dae"),
        dir.path().join("c.dae"),
        dir.path().join("b.dae"),
    );
    ok(&[
        "shape",
        "melting-cube",
        "--stage",
        "--melt",
        "0.8",
        "--resolution",
        "10",
        "-o",
        p(&shape),
    ]);
    ok(&[
        "fracture",
        p(&shape),
        "--pieces",
        "6",
        "--seed",
        "2",
        "-o",
        p(&cracked),
    ]);
    let stdout = ok(&[
        "bubbles",
        p(&cracked),
        "-o",
        p(&bubbly),
        "--cloud",
        "80,center,0.005",
        "--cloud",
        "40,center,0.015",
        "--radius",
        "0.0003..0.001",
        "--no-overlap",
        "--seed",
        "4",
    ]);
    assert!(
        stdout.contains("cloud 1: kept") && stdout.contains("cloud 2: kept"),
        "{stdout}"
    );

    let s = scene::load(&bubbly, None).unwrap();
    assert!(s.camera.is_some() && s.lights.len() == 1, "the stage survives");
    let pieces: Vec<usize> = (0..s.nodes.len())
        .filter(|&i| s.nodes[i].name.starts_with("MeltingCube_cell."))
        .collect();
    assert_eq!(pieces.len(), 6);
    let mut count = 0;
    for n in &s.nodes {
        let Some(inst) = n.instance.as_ref() else { continue };
        let Shape::Sphere { radius, .. } = s.geometries[inst.geometry].shape else {
            continue;
        };
        count += 1;
        let parent = n.parent.expect("bubble has a parent");
        assert!(pieces.contains(&parent));
        let Shape::Mesh(mesh) = &s.geometries[s.nodes[parent].instance.as_ref().unwrap().geometry].shape
        else {
            panic!()
        };
        assert!(mesh.is_closed());
        let solid = Solid::new(mesh, &s.nodes[parent].world);
        let c = n.world.transform_point3(DVec3::ZERO);
        assert!(solid.contains(c) && solid.distance_to_surface(c) >= radius * (1.0 - 1e-9));
        let air = &s.materials[inst.materials[0].unwrap()];
        assert_eq!(air.id, "air");
    }
    assert!(count > 100, "{count} bubbles");
}

#[test]
fn fracture_of_a_cube_writes_closed_cells_adding_up() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("cube.dae");
    ok(&["fracture", "--cube", "0.1", "--pieces", "7", "-o", p(&out)]);
    let s = scene::load(&out, None).unwrap();
    let mut total = 0.0;
    for n in &s.nodes {
        let Shape::Mesh(m) = &s.geometries[n.instance.as_ref().unwrap().geometry].shape else {
            panic!()
        };
        assert!(m.is_closed(), "{}", n.name);
        total += icefall::ice::measure::volume(m);
    }
    assert_eq!(s.nodes.len(), 7);
    assert!((total / 1e-3 - 1.0).abs() < 1e-9, "{total}");
}

#[test]
fn bad_arguments_exit_1_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let cube = dir.path().join("cube.dae");
    ok(&["fracture", "--cube", "0.1", "--pieces", "2", "-o", p(&cube)]);
    let out = dir.path().join("out.dae");
    let o = p(&out);
    let c = p(&cube);
    // `icefall bubbles CUBE -o OUT --cloud CLOUD --radius RADIUS EXTRA...` must be refused.
    let bubbles = |out: &str, cloud: &str, radius: &str, extra: &[&str], needle: &str| {
        let mut args = vec!["bubbles", c, "-o", out, "--cloud", cloud, "--radius", radius];
        args.extend_from_slice(extra);
        refused(&args, needle);
    };
    for (cloud, radius, needle) in [
        (
            "-5,center,0.01",
            "0.001..0.002",
            "COUNT `-5` must be a non-negative integer",
        ),
        ("5,center,-0.01", "0.001..0.002", "SIGMA -0.01 is negative"),
        ("5,1,2,0.01", "0.001..0.002", "wrong number of fields"),
        ("5,center,0.01", "-0.001..0.002", "radii must be positive"),
        (
            "5,center,0.01",
            "0.003..0.002",
            "MIN 0.003 is larger than MAX 0.002",
        ),
        ("5,center,0.01", "0.001", "expected MIN..MAX"),
    ] {
        bubbles(o, cloud, radius, &[], needle);
    }
    bubbles(c, "5,center,0.01", "0.001..0.002", &[], "is the input");
    bubbles(
        o,
        "5,center,0.01",
        "0.001..0.002",
        &["--nodes", "Nope*"],
        "no node with a closed mesh",
    );
    refused(
        &["fracture", "--cube", "0.1", "--pieces", "0", "-o", o],
        "--pieces must be a positive integer, got 0",
    );
    refused(
        &["fracture", "--cube", "0.1", "--pieces", "-3", "-o", o],
        "got -3",
    );
    refused(
        &["fracture", "--cube", "0.1", "--pieces", "100000", "-o", o],
        "--pieces 100000 is more than 2000",
    );
    refused(
        &[
            "bubbles",
            c,
            "-o",
            o,
            "--cloud",
            "1000000000,center,0.01",
            "--radius",
            "0.001..0.002",
        ],
        "COUNT 1000000000 is more than 100000 bubbles",
    );
    refused(
        &["fracture", "--cube", "-1", "--pieces", "3", "-o", o],
        "SIZE must be a positive length",
    );
    refused(
        &["fracture", c, "--pieces", "3", "-o", o],
        "several closed meshes",
    );
    refused(
        &["shape", "melting-cube", "--melt", "2", "-o", o],
        "melt must be between 0 and 1, got 2",
    );
    refused(
        &["shape", "ice-on-water", "--cubes", "0", "-o", o],
        "--cubes must be between 1 and 9",
    );
    assert!(!out.exists(), "a refused command writes nothing");
}

#[test]
fn an_open_mesh_cannot_be_fractured() {
    // A scene whose only object is an open quad (the stage's walls are open planes too).
    let dir = tempfile::tempdir().unwrap();
    let staged = dir.path().join("staged.dae");
    ok(&[
        "shape",
        "melting-cube",
        "--stage",
        "--resolution",
        "4",
        "-o",
        p(&staged),
    ]);
    let out = dir.path().join("out.dae");
    refused(
        &[
            "fracture",
            p(&staged),
            "--node",
            "stage_floor",
            "--pieces",
            "3",
            "-o",
            p(&out),
        ],
        "is not closed",
    );
}

#[test]
fn bubbles_in_a_blender_cracked_cube_stay_in_their_scaled_parented_pieces() {
    // Blender's export: 40 Voronoi pieces parented under a rotated empty scaled 1.5.
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/blender/cube40_parented.dae");
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("bubbly.dae");
    ok(&[
        "bubbles",
        p(&fixture),
        "-o",
        p(&out),
        "--cloud",
        "300,center,0.15",
        "--cloud",
        "100,center,0.6",
        "--radius",
        "0.005..0.02",
        "--no-overlap",
    ]);
    let s = scene::load(&out, None).unwrap();
    let mut count = 0;
    for (i, n) in s.nodes.iter().enumerate() {
        let Some((_, world_radius)) = s.world_sphere(i) else {
            continue;
        };
        count += 1;
        // The world radius is in the requested range although the piece is scaled by 1.5.
        assert!(
            (0.005 * (1.0 - 1e-9)..=0.02 * (1.0 + 1e-9)).contains(&world_radius),
            "{world_radius}"
        );
        let piece = &s.nodes[n.parent.unwrap()];
        assert!(piece.name.starts_with("ice_"), "{}", piece.name);
        let Shape::Mesh(mesh) = &s.geometries[piece.instance.as_ref().unwrap().geometry].shape else {
            panic!()
        };
        let solid = Solid::new(mesh, &piece.world);
        let c = n.world.transform_point3(DVec3::ZERO);
        assert!(
            solid.contains(c) && solid.distance_to_surface(c) >= world_radius * (1.0 - 1e-9),
            "{}",
            n.name
        );
    }
    assert_eq!(count, 400);
}
