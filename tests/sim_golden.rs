//! Golden trajectories: the shipped scene and synthetic cases, compared number by number with the
//! files in tests/golden/. They are the code's own output, so they detect change, not correctness
//! (the closed forms and invariants of the other sim tests carry the claims): an intended change
//! of the model regenerates them, an unintended one shows here.
//!
//! Tolerance: every number within 1e-9·(1 + |expected|). Runs are deterministic (same bytes on a
//! machine), so the slack only absorbs libm differences between platforms (sin, cos, atan2 in
//! the last bit); contact sequences can amplify those, so a failure after landing on another
//! platform calls for a look, not for loosening the bound.
//!
//! To regenerate after an intended change (then review the diff):
//! `ICEFALL_REGEN_GOLDEN=1 cargo test --release --test sim_golden`

mod sim_support;

use std::path::{Path, PathBuf};

use glam::{DMat4, DQuat, DVec3};
use icefall::scene::{self, Scene};
use icefall::sim::trajectory::{self, TrajectoryWriter};
use icefall::sim::{Integrator, SimParams, World};
use sim_support::*;

const TOLERANCE: f64 = 1e-9;

/// The trajectory of every `every`-th frame up to `frames`, as CSV.
fn trajectory(scene: &Scene, params: &SimParams, frames: u64, every: u64) -> String {
    let mut world = World::from_scene(scene, params).unwrap();
    let mut rows = TrajectoryWriter::new(Vec::new()).unwrap();
    rows.write_frame(&world).unwrap();
    for f in 1..=frames {
        world.step_frame();
        if f % every == 0 {
            rows.write_frame(&world).unwrap();
        }
    }
    String::from_utf8(rows.into_inner()).unwrap()
}

fn check(name: &str, got: String) {
    let path = PathBuf::from("tests/golden").join(format!("{name}.csv"));
    if std::env::var_os("ICEFALL_REGEN_GOLDEN").is_some() {
        std::fs::write(&path, &got).unwrap();
        return;
    }
    let want = std::fs::read_to_string(&path)
        .unwrap_or_else(|e| panic!("{}: {e} (regenerate with ICEFALL_REGEN_GOLDEN=1)", path.display()));
    let (got_lines, want_lines): (Vec<_>, Vec<_>) = (got.lines().collect(), want.lines().collect());
    assert_eq!(got_lines.len(), want_lines.len(), "{name}: row count");
    // The README's trajectory.csv columns: frame,time,piece,x,y,z,qw,qx,qy,qz,vx,vy,vz,wx,wy,wz.
    let fields = 16;
    assert_eq!(trajectory::HEADER.split(',').count(), fields);
    for (i, (g, w)) in got_lines.iter().zip(&want_lines).enumerate() {
        // Every row has every column (a field dropped from both would otherwise pass).
        assert_eq!(g.split(',').count(), fields, "{name} line {}: {g}", i + 1);
        assert_eq!(w.split(',').count(), fields, "{name} golden line {}: {w}", i + 1);
        for (a, b) in g.split(',').zip(w.split(',')) {
            match (a.parse::<f64>(), b.parse::<f64>()) {
                (Ok(x), Ok(y)) => assert!(
                    (x - y).abs() <= TOLERANCE * (1.0 + y.abs()),
                    "{name} line {}: {x} vs golden {y}\n{g}\n{w}",
                    i + 1
                ),
                _ => assert_eq!(a, b, "{name} line {}", i + 1),
            }
        }
    }
}

#[test]
fn golden_shipped_cube_cracked() {
    let scene = scene::load(Path::new("fractures/cube_cracked.dae"), None).unwrap();
    check("cube_cracked", trajectory(&scene, &SimParams::default(), 48, 6));
}

#[test]
fn golden_voronoi_cube_each_integrator() {
    let lo = DVec3::new(-0.25, -0.25, 1.2);
    let scene = pieces_scene(fractured_cube(lo, lo + 0.5, 8, 4));
    for integrator in [
        Integrator::ExplicitEuler,
        Integrator::SemiImplicitEuler,
        Integrator::Rk4,
    ] {
        let params = SimParams {
            integrator,
            seed: 3,
            ..SimParams::default()
        };
        check(
            &format!("voronoi8_{}", integrator.name()),
            trajectory(&scene, &params, 36, 4),
        );
    }
}

#[test]
fn golden_tilted_sliver_on_a_table() {
    // A thin sliver parented-like pose (rotated and scaled node), dropped onto a static table.
    let node = DMat4::from_scale_rotation_translation(
        DVec3::new(1.0, 0.1, 0.02),
        DQuat::from_euler(glam::EulerRot::ZYX, 0.4, 0.3, 0.2),
        DVec3::new(0.1, 0.0, 2.0),
    );
    let scene = scene_of(vec![
        (
            "table".into(),
            box_mesh(DVec3::new(-2.0, -2.0, 0.0), DVec3::new(2.0, 2.0, 0.7)),
            DMat4::IDENTITY,
        ),
        (
            "sliver".into(),
            box_mesh(DVec3::splat(-0.5), DVec3::splat(0.5)),
            node,
        ),
    ]);
    let params = SimParams {
        statics: Some("table".into()),
        spin: 8.0,
        ..SimParams::default()
    };
    check("sliver_on_table", trajectory(&scene, &params, 48, 4));
}
