//! Whole runs: outputs (trajectory CSV, summary JSON, per-frame .dae), frames 0 and 100,000,
//! determinism, and the `icefall sim` command line.

mod sim_support;

use std::io::{self, Write};
use std::path::Path;
use std::process::Command;

use glam::{DMat4, DVec3};
use icefall::scene::{self, Scene};
use icefall::sim::run::{Outputs, simulate};
use icefall::sim::trajectory::{HEADER, TrajectoryWriter};
use icefall::sim::{SimParams, World};
use sim_support::*;

fn small_scene() -> Scene {
    let lo = DVec3::new(-0.2, -0.2, 1.5);
    pieces_scene(fractured_cube(lo, lo + 0.4, 6, 2))
}

fn outputs(dir: &Path, dae: bool) -> Outputs {
    Outputs {
        trajectory: Some(dir.join("t.csv")),
        summary: Some(dir.join("s.json")),
        export_dae: dae.then(|| dir.join("frames")),
        export_gltf: None,
    }
}

#[test]
fn trajectory_and_summary_have_the_promised_shape() {
    let dir = tempfile::tempdir().unwrap();
    let mut seen = Vec::new();
    let summary = simulate(
        &small_scene(),
        &SimParams::default(),
        30,
        &outputs(dir.path(), false),
        |f, w| {
            assert_eq!(w.frame(), f);
            seen.push(f);
            Ok(())
        },
    )
    .unwrap();
    assert_eq!(seen, (0..=30).collect::<Vec<_>>());
    let csv = std::fs::read_to_string(dir.path().join("t.csv")).unwrap();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(HEADER));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 6 * 31);
    assert!(rows.iter().all(|r| r.len() == 16));
    // Frame 0 is the loaded state: identity rotation, at rest.
    for r in &rows[..6] {
        assert_eq!(&r[..2], &["0", "0"]);
        assert_eq!(&r[6..], &["1", "0", "0", "0", "0", "0", "0", "0", "0", "0"]);
    }
    assert_eq!(rows.last().unwrap()[0], "30");
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("s.json")).unwrap()).unwrap();
    for key in [
        "integrator",
        "dt",
        "substeps",
        "fps",
        "frames",
        "floor_z",
        "impact",
        "pieces",
    ] {
        assert!(json.get(key).is_some(), "{key}");
    }
    assert_eq!(json["integrator"], "explicit-euler");
    assert_eq!(json["frames"], 30);
    assert_eq!(json["pieces"].as_array().unwrap().len(), 6);
    let p = &json["pieces"][0];
    assert!(p["name"].is_string() && p["mass"].is_f64() && p["volume"].is_f64());
    assert_eq!(p["com"].as_array().unwrap().len(), 3);
    assert_eq!(p["inertia"].as_array().unwrap().len(), 3);
    let impact = &json["impact"];
    assert!(impact["time"].is_f64() && impact["frame"].is_u64() && impact["speed"].is_f64());
    assert_eq!(summary.pieces.len(), 6);
}

#[test]
fn zero_frames_writes_the_initial_state_only() {
    let dir = tempfile::tempdir().unwrap();
    let summary = simulate(
        &small_scene(),
        &SimParams::default(),
        0,
        &outputs(dir.path(), true),
        |_, _| Ok(()),
    )
    .unwrap();
    assert_eq!(summary.frames, 0);
    assert!(summary.impact.is_none());
    let csv = std::fs::read_to_string(dir.path().join("t.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 6);
    assert_eq!(std::fs::read_dir(dir.path().join("frames")).unwrap().count(), 1);
}

/// Counts bytes and lines, keeps nothing.
#[derive(Default)]
struct Counter {
    bytes: u64,
    lines: u64,
}
impl Write for Counter {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.bytes += buf.len() as u64;
        self.lines += buf.iter().filter(|&&b| b == b'\n').count() as u64;
        Ok(buf.len())
    }
    fn flush(&mut self) -> io::Result<()> {
        Ok(())
    }
}

#[test]
fn hundred_thousand_frames_stream_through_a_constant_size_writer() {
    // The trajectory writer holds only its output: 100,000 frames go straight to the sink
    // (memory is flat by design: nothing is collected per frame).
    let mesh = box_mesh(DVec3::splat(-0.05), DVec3::splat(0.05));
    let scene = scene_of(vec![(
        "cube".into(),
        mesh,
        DMat4::from_translation(DVec3::new(0.0, 0.0, 1.2)),
    )]);
    let params = SimParams {
        substeps: 1,
        ..SimParams::default()
    };
    let mut world = World::from_scene(&scene, &params).unwrap();
    let mut rows = TrajectoryWriter::new(Counter::default()).unwrap();
    rows.write_frame(&world).unwrap();
    for _ in 0..100_000 {
        world.step_frame();
        rows.write_frame(&world).unwrap();
    }
    let counter = rows.into_inner();
    assert_eq!(counter.lines, 1 + 100_001);
    assert!(counter.bytes > 100_001 * 30);
    assert_eq!(world.frame(), 100_000);
    assert!((world.time() - 100_000.0 / 24.0).abs() < 1e-9);
    let b = &world.bodies()[0];
    assert!(b.is_asleep() && b.lowest_z() >= 0.0);
}

#[test]
fn same_inputs_same_bytes() {
    let run = || {
        let dir = tempfile::tempdir().unwrap();
        simulate(
            &small_scene(),
            &SimParams {
                seed: 7,
                ..SimParams::default()
            },
            60,
            &outputs(dir.path(), false),
            |_, _| Ok(()),
        )
        .unwrap();
        (
            std::fs::read(dir.path().join("t.csv")).unwrap(),
            std::fs::read(dir.path().join("s.json")).unwrap(),
        )
    };
    assert_eq!(run(), run());
    // A different seed changes the burst.
    let dir = tempfile::tempdir().unwrap();
    simulate(
        &small_scene(),
        &SimParams {
            seed: 8,
            ..SimParams::default()
        },
        60,
        &outputs(dir.path(), false),
        |_, _| Ok(()),
    )
    .unwrap();
    assert_ne!(std::fs::read(dir.path().join("t.csv")).unwrap(), run().0);
}

#[test]
fn exported_frames_carry_the_poses() {
    let scene = scene::load(Path::new("fractures/cube_cracked.dae"), None).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let mut deltas = Vec::new();
    simulate(
        &scene,
        &SimParams::default(),
        20,
        &outputs(dir.path(), true),
        |f, w| {
            if f == 20 {
                deltas = w.deltas();
            }
            Ok(())
        },
    )
    .unwrap();
    assert_eq!(std::fs::read_dir(dir.path().join("frames")).unwrap().count(), 21);
    let back = scene::load(&dir.path().join("frames/frame_0020.dae"), None).unwrap();
    let posed = scene.posed_world_transforms(&deltas);
    for (node, _) in &deltas {
        let name = &scene.nodes[*node].name;
        let read = back.nodes.iter().find(|n| &n.name == name).unwrap();
        let err = (read.world - posed[*node])
            .to_cols_array()
            .iter()
            .fold(0.0f64, |a, b| a.max(b.abs()));
        assert!(err < 1e-6, "{name}: {err}");
    }
}

#[test]
fn shipped_cube_masses_add_up_and_it_settles() {
    let scene = scene::load(Path::new("fractures/cube_cracked.dae"), None).unwrap();
    let mut world = World::from_scene(&scene, &SimParams::default()).unwrap();
    let n = world.bodies().len();
    assert!((20..=40).contains(&n), "{n} pieces");
    let volume: f64 = world.bodies().iter().map(|b| b.volume).sum();
    let mass: f64 = world.bodies().iter().map(|b| b.mass).sum();
    assert!((mass - 917.0 * volume).abs() < 1e-9 * mass);
    for _ in 0..24 * 20 {
        world.step_frame();
        assert!(world.bodies().iter().all(|b| b.lowest_z() >= world.floor_z()));
    }
    assert!(
        world.bodies().iter().all(|b| b.is_asleep()),
        "not at rest after 20 s"
    );
}

fn icefall(args: &[&str], cwd: &Path) -> (i32, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_icefall"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap();
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

#[test]
fn cli_bad_values_exit_1_with_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    let scene = std::fs::canonicalize("fractures/cube_cracked.dae").unwrap();
    let scene = scene.to_str().unwrap();
    for (extra, expect) in [
        (&["--frames", "-1"][..], "--frames = -1"),
        (&["--dt", "0"], "--dt = 0"),
        (&["--substeps", "0"], "--substeps = 0"),
        (&["--restitution", "1"], "--restitution = 1"),
        (&["--restitution", "-0.5"], "--restitution = -0.5"),
        (&["--density", "0"], "--density = 0"),
        (&["--density", "-1"], "--density = -1"),
        (&["--gravity", "NaN"], "--gravity = NaN"),
        (&["--v0", "NaN"], "--v0 = NaN"),
    ] {
        let mut args = vec!["sim", scene, "--no-render"];
        args.extend_from_slice(extra);
        let (code, err) = icefall(&args, dir.path());
        assert_eq!(code, 1, "{extra:?}: {err}");
        assert!(
            err.starts_with("error: ") && err.contains(expect),
            "{extra:?}: {err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
    }
}

#[test]
fn cli_writes_default_outputs_under_anim() {
    let dir = tempfile::tempdir().unwrap();
    let scene = std::fs::canonicalize("fractures/cube_cracked.dae").unwrap();
    let (code, err) = icefall(
        &["sim", scene.to_str().unwrap(), "--frames", "3", "--no-render"],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(dir.path().join("anim/cube_cracked/trajectory.csv")).unwrap();
    assert!(csv.starts_with(HEADER));
    assert!(dir.path().join("anim/cube_cracked/summary.json").is_file());
}

#[test]
fn cli_refuses_outputs_that_would_overwrite_an_input() {
    let dir = tempfile::tempdir().unwrap();
    let scene = dir.path().join("in.dae");
    std::fs::copy("fractures/cube_cracked.dae", &scene).unwrap();
    let materials = dir.path().join("m.toml");
    std::fs::write(&materials, "").unwrap();
    let before = std::fs::read(&scene).unwrap();
    let (s, m) = (scene.to_str().unwrap(), materials.to_str().unwrap());
    let sub = dir.path().join("sub");
    std::fs::create_dir(&sub).unwrap();
    let frame = sub.join("frame_0001.dae");
    std::fs::copy(&scene, &frame).unwrap();
    let f = frame.to_str().unwrap();
    for (extra, flag) in [
        (&["--trajectory", "in.dae"][..], "--trajectory"),
        (&["--summary", "./in.dae"], "--summary"),
        (&["--summary", "sub/../in.dae"], "--summary"),
        (&["--trajectory", "m.toml", "--materials", m], "--trajectory"),
    ] {
        let mut args = vec!["sim", s, "--no-render", "--frames", "2"];
        args.extend_from_slice(extra);
        let (code, err) = icefall(&args, dir.path());
        assert_eq!((code, err.lines().count()), (1, 1), "{extra:?}: {err}");
        assert!(err.contains(flag) && err.contains("overwritten"), "{err}");
    }
    // --gif only counts when rendering; the check comes before any rendering starts.
    let (code, err) = icefall(&["sim", s, "--frames", "2", "--gif", s], dir.path());
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("--gif"), "{err}");
    // A per-frame scene of --export-dae that is the input.
    let (code, err) = icefall(
        &["sim", f, "--no-render", "--frames", "2", "--export-dae", "sub"],
        dir.path(),
    );
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("--export-dae"), "{err}");
    assert_eq!(std::fs::read(&scene).unwrap(), before);
    assert_eq!(std::fs::read(&frame).unwrap(), before);
    assert!(std::fs::read_to_string(&materials).unwrap().is_empty());
    // Frame 1 is not written by a 0-frame run: that one is fine.
    let (code, err) = icefall(
        &[
            "sim",
            f,
            "--no-render",
            "--frames",
            "0",
            "--export-dae",
            "sub",
            "--out",
            "o",
        ],
        dir.path(),
    );
    assert_eq!(code, 0, "{err}");
}

/// Mean height of the pieces' centres of mass.
fn mean_z(world: &World) -> f64 {
    world.bodies().iter().map(|b| b.position().z).sum::<f64>() / world.bodies().len() as f64
}

#[test]
fn pieces_below_the_floor_are_lifted_before_frame_0() {
    for (file, floor) in [
        ("tests/fixtures/handwritten/decomposed.dae", None),
        ("fractures/cube_cracked.dae", Some(100.0)),
    ] {
        let scene = scene::load(Path::new(file), None).unwrap();
        let params = SimParams {
            floor,
            ..SimParams::default()
        };
        let mut world = World::from_scene(&scene, &params).unwrap();
        assert!(
            world
                .warnings()
                .iter()
                .any(|w| w.contains("below the floor") && w.contains("lifted")),
            "{file}: {:?}",
            world.warnings()
        );
        let lowest = world
            .bodies()
            .iter()
            .map(|b| b.lowest_z())
            .fold(f64::INFINITY, f64::min);
        assert!((lowest - world.floor_z()).abs() < 1e-9, "{file}: lowest {lowest}");
        // Frame 0 as exported is the lifted pose; one frame later the pieces have moved by no
        // more than a frame of the burst allows (1.5 m/s / 24 ≈ 0.06 m), not a jump (it was 0.5 m
        // and 98 m before the lift moved to frame 0).
        let z0 = mean_z(&world);
        world.step_frame();
        assert!(
            (mean_z(&world) - z0).abs() < 0.1,
            "{file}: {} → {}",
            z0,
            mean_z(&world)
        );
    }
}

#[test]
fn duplicate_node_names_are_made_unique() {
    let scene = scene::load(Path::new("tests/fixtures/handwritten/cgl_course.dae"), None).unwrap();
    let world = World::from_scene(&scene, &SimParams::default()).unwrap();
    let names: Vec<&str> = world.bodies().iter().map(|b| b.name.as_str()).collect();
    let scene_names: Vec<&str> = world
        .piece_nodes()
        .iter()
        .map(|&n| scene.nodes[n].name.as_str())
        .collect();
    let distinct = |v: &[&str]| v.iter().collect::<std::collections::HashSet<_>>().len();
    assert!(
        distinct(&scene_names) < scene_names.len(),
        "fixture has duplicate names: {scene_names:?}"
    );
    assert_eq!(distinct(&names), names.len(), "{names:?}");
    assert!(names.iter().any(|n| n.ends_with("#2")), "{names:?}");
    // Deterministic: the same scene gives the same names.
    let again = World::from_scene(&scene, &SimParams::default()).unwrap();
    assert!(again.bodies().iter().zip(&names).all(|(b, n)| b.name == *n));
}

#[test]
fn the_trajectory_is_the_same_bytes_for_any_thread_count() {
    // The shipped cube with piece contacts (the default), 2 s: 1, 2 and 3 threads, by the CLI's
    // flag and by RAYON_NUM_THREADS, write the same trajectory.csv, byte for byte.
    let dir = tempfile::tempdir().unwrap();
    let scene = std::fs::canonicalize("fractures/cube_cracked.dae").unwrap();
    let scene = scene.to_str().unwrap();
    let mut outputs = Vec::new();
    for threads in ["1", "2", "3"] {
        for by_flag in [true, false] {
            let file = format!("t{threads}_{by_flag}.csv");
            let mut args = vec![
                "sim",
                scene,
                "--no-render",
                "--frames",
                "48",
                "--trajectory",
                &file,
            ];
            if by_flag {
                args.extend(["--threads", threads]);
            }
            let out = Command::new(env!("CARGO_BIN_EXE_icefall"))
                .args(&args)
                .env("RAYON_NUM_THREADS", if by_flag { "2" } else { threads })
                .current_dir(dir.path())
                .output()
                .unwrap();
            assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
            outputs.push(std::fs::read(dir.path().join(&file)).unwrap());
        }
    }
    assert!(outputs[0].len() > 1000);
    for (k, o) in outputs.iter().enumerate() {
        assert!(o == &outputs[0], "run {k} differs from the first");
    }
}
