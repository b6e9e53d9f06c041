//! Mass properties against closed forms: boxes, tetrahedra, Voronoi cells of a cube, and pieces
//! adding up to the whole (parallel-axis theorem).

mod sim_support;

use glam::{DMat3, DMat4, DQuat, DVec3};
use icefall::scene::Shape;
use icefall::sim::mass_properties::MassProperties;
use icefall::sim::{SimError, SimParams, World};
use sim_support::*;

fn max_abs(m: DMat3) -> f64 {
    m.to_cols_array().iter().fold(0.0, |a, &b| a.max(b.abs()))
}

fn props(mesh: &icefall::scene::TriMesh) -> MassProperties {
    MassProperties::of_mesh(&mesh.positions, &mesh.triangles)
}

/// Closed form of a tetrahedron: V = det/6, centre = mean of vertices, and the second moment
/// about the origin ∫xxᵀ = V/20 · (Σ vᵢvᵢᵀ + (Σvᵢ)(Σvᵢ)ᵀ).
fn tetra_closed_form(v: [DVec3; 4]) -> MassProperties {
    let vol = (v[1] - v[0]).dot((v[2] - v[0]).cross(v[3] - v[0])) / 6.0;
    let sum: DVec3 = v.iter().sum();
    let outer = |a: DVec3, b: DVec3| DMat3::from_cols(a * b.x, a * b.y, a * b.z);
    let s = (v.iter().fold(DMat3::ZERO, |m, &p| m + outer(p, p)) + outer(sum, sum)) * (vol / 20.0);
    let com = sum / 4.0;
    let s_c = s - outer(com, com) * vol;
    let tr = s_c.x_axis.x + s_c.y_axis.y + s_c.z_axis.z;
    MassProperties {
        volume: vol,
        com,
        inertia: DMat3::IDENTITY * tr - s_c,
    }
}

#[test]
fn tetrahedra_match_closed_form() {
    let mut rng = Lcg(7);
    for _ in 0..50 {
        let mut v = [0; 4].map(|_| rng.vec(DVec3::splat(-2.0), DVec3::splat(3.0)));
        let vol = (v[1] - v[0]).dot((v[2] - v[0]).cross(v[3] - v[0]));
        if vol.abs() < 1e-2 {
            continue;
        }
        if vol < 0.0 {
            v.swap(1, 2);
        }
        let mesh = icefall::scene::TriMesh {
            positions: v.to_vec(),
            triangles: vec![[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]],
            triangle_group: vec![0; 4],
            groups: vec![String::new()],
        };
        assert!(mesh.is_closed());
        let (got, want) = (props(&mesh), tetra_closed_form(v));
        // Bounds: coordinates are O(1), so 1e-12 absolute is ~1e4 ulps of slack.
        assert!((got.volume - want.volume).abs() < 1e-12, "{got:?} {want:?}");
        assert!((got.com - want.com).length() < 1e-12);
        assert!(max_abs(got.inertia - want.inertia) < 1e-12);
    }
}

#[test]
fn rotated_scaled_box_through_node_transform() {
    // A 2×1×0.5 box built as a unit cube scaled by the node, rotated and moved.
    let rot = DQuat::from_euler(glam::EulerRot::ZYX, 0.7, -0.3, 1.2);
    let world =
        DMat4::from_scale_rotation_translation(DVec3::new(2.0, 1.0, 0.5), rot, DVec3::new(5.0, -3.0, 2.0));
    let scene = scene_of(vec![(
        "box".into(),
        box_mesh(DVec3::splat(-0.5), DVec3::splat(0.5)),
        world,
    )]);
    let world_sim = World::from_scene(
        &scene,
        &SimParams {
            density: 2.0,
            ..SimParams::default()
        },
    )
    .unwrap();
    let b = &world_sim.bodies()[0];
    let (a, bb, c) = (2.0, 1.0, 0.5);
    let m = 2.0 * a * bb * c;
    assert!((b.mass - m).abs() < 1e-12);
    assert!((b.com0 - DVec3::new(5.0, -3.0, 2.0)).length() < 1e-12);
    let r = DMat3::from_quat(rot);
    let diag = DMat3::from_diagonal(DVec3::new(bb * bb + c * c, a * a + c * c, a * a + bb * bb) * (m / 12.0));
    assert!(max_abs(b.inertia0 - r * diag * r.transpose()) < 1e-12);
}

#[test]
fn corner_cell_of_cube_is_a_tetrahedron_and_rest_is_the_complement() {
    // The unit cube cut by x + y + z ≤ 1 is the corner tetrahedron; the other side is the rest.
    let cube = Polyhedron::cuboid(DVec3::ZERO, DVec3::ONE);
    let corner = props(&cube.clip(DVec3::ONE, 1.0).mesh());
    let rest = props(&cube.clip(-DVec3::ONE, -1.0).mesh());
    let tetra = tetra_closed_form([DVec3::ZERO, DVec3::X, DVec3::Y, DVec3::Z]);
    assert!((corner.volume - 1.0 / 6.0).abs() < 1e-14);
    assert!((corner.com - DVec3::splat(0.25)).length() < 1e-14);
    assert!(max_abs(corner.inertia - tetra.inertia) < 1e-14);
    // Closed form of the rest: the cube minus the tetrahedron.
    let whole = props(&cube.mesh());
    let want = whole.minus(&tetra);
    assert!((rest.volume - 5.0 / 6.0).abs() < 1e-14);
    assert!((rest.com - want.com).length() < 1e-14);
    assert!(max_abs(rest.inertia - want.inertia) < 1e-14);
}

#[test]
fn two_seed_voronoi_cells_are_half_boxes() {
    let cells = voronoi_cells(
        DVec3::ZERO,
        DVec3::new(2.0, 1.0, 1.0),
        &[DVec3::new(0.3, 0.5, 0.4), DVec3::new(1.7, 0.5, 0.4)],
    );
    for (cell, x0) in cells.iter().zip([0.0, 1.0]) {
        assert!(cell.is_closed());
        let p = props(cell);
        assert!((p.volume - 1.0).abs() < 1e-14);
        assert!((p.com - DVec3::new(x0 + 0.5, 0.5, 0.5)).length() < 1e-14);
        assert!(max_abs(p.inertia - DMat3::from_diagonal(DVec3::splat(2.0 / 12.0))) < 1e-14);
    }
}

#[test]
fn voronoi_pieces_add_up_to_the_cube() {
    // 40 cells of a cube 1e5 m from the origin: volumes, centres and inertias (parallel axis)
    // add up to the cube's closed form. Far from the origin each piece is integrated about its
    // own bounding-box centre, so relative errors stay near 1e-9 (coordinates carry ~1e-11 m of
    // rounding at 1e5 m).
    let lo = DVec3::new(1e5, -1e5, 3.0);
    let side = 0.8;
    let cells = fractured_cube(lo, lo + side, 40, 3);
    let parts: Vec<MassProperties> = cells
        .iter()
        .inspect(|c| assert!(c.is_closed()))
        .map(props)
        .collect();
    assert!(parts.iter().all(|p| p.volume > 0.0));
    let total = MassProperties::sum(&parts);
    let v = side * side * side;
    assert!((total.volume / v - 1.0).abs() < 1e-9, "{}", total.volume);
    assert!((total.com - (lo + side / 2.0)).length() < 1e-9);
    let i = v * side * side / 6.0;
    assert!(
        max_abs(total.inertia - DMat3::from_diagonal(DVec3::splat(i))) / i < 1e-8,
        "{:?}",
        total.inertia
    );
}

#[test]
fn masses_add_up_to_density_times_volume_in_a_world() {
    let cells = fractured_cube(DVec3::ZERO, DVec3::ONE, 12, 11);
    let world = World::from_scene(&pieces_scene(cells), &SimParams::default()).unwrap();
    let mass: f64 = world.bodies().iter().map(|b| b.mass).sum();
    assert_eq!(world.bodies().len(), 12);
    assert!((mass / 917.0 - 1.0).abs() < 1e-12);
}

#[test]
fn bubbles_are_subtracted() {
    let mut scene = scene_of(vec![(
        "ice".into(),
        box_mesh(DVec3::ZERO, DVec3::ONE),
        DMat4::IDENTITY,
    )]);
    // An ellipsoidal bubble: a sphere of radius 0.1 scaled by (1, 1, 2), off-centre.
    let bubble = DMat4::from_scale_rotation_translation(
        DVec3::new(1.0, 1.0, 2.0),
        DQuat::IDENTITY,
        DVec3::new(0.3, 0.5, 0.5),
    );
    add_node(
        &mut scene,
        "bubble",
        Shape::Sphere {
            radius: 0.1,
            proxy: None,
        },
        bubble,
        Some(0),
    );
    let world = World::from_scene(
        &scene,
        &SimParams {
            density: 1.0,
            ..SimParams::default()
        },
    )
    .unwrap();
    assert_eq!(world.bodies().len(), 1, "the bubble is not a piece");
    let b = &world.bodies()[0];
    let vb = 4.0 / 3.0 * std::f64::consts::PI * 0.001 * 2.0;
    assert!((b.volume - (1.0 - vb)).abs() < 1e-14);
    let com_x = (0.5 - vb * 0.3) / (1.0 - vb);
    assert!((b.com0 - DVec3::new(com_x, 0.5, 0.5)).length() < 1e-14);
}

#[test]
fn inverted_mesh_is_flipped_with_a_warning() {
    let mut mesh = box_mesh(DVec3::ZERO, DVec3::ONE);
    mesh.triangles.iter_mut().for_each(|t| t.swap(1, 2));
    let world = World::from_scene(
        &scene_of(vec![("inside-out".into(), mesh, DMat4::IDENTITY)]),
        &SimParams::default(),
    )
    .unwrap();
    assert!((world.bodies()[0].mass - 917.0).abs() < 1e-9);
    assert_eq!(world.warnings().len(), 1);
    assert!(
        world.warnings()[0].contains("inside-out"),
        "{:?}",
        world.warnings()
    );
}

#[test]
fn selected_open_or_flat_piece_is_an_error_naming_it() {
    let mut open = box_mesh(DVec3::ZERO, DVec3::ONE);
    open.triangles.truncate(10);
    let scene = scene_of(vec![("wall".into(), open, DMat4::IDENTITY)]);
    // Not selected: an open mesh is scenery, and with no closed mesh there is nothing to simulate.
    let err = World::from_scene(&scene, &SimParams::default()).unwrap_err();
    assert!(matches!(err, SimError::NoPieces(_)), "{err}");
    let sel = SimParams {
        pieces: Some("wa*".into()),
        ..SimParams::default()
    };
    let err = World::from_scene(&scene, &sel).unwrap_err().to_string();
    assert!(err.contains("\"wall\"") && err.contains("not closed"), "{err}");
    // A closed but flat mesh: two triangles back to back.
    let flat = icefall::scene::TriMesh {
        positions: vec![DVec3::ZERO, DVec3::X, DVec3::Y],
        triangles: vec![[0, 1, 2], [0, 2, 1]],
        triangle_group: vec![0; 2],
        groups: vec![String::new()],
    };
    let scene = scene_of(vec![("sheet".into(), flat, DMat4::IDENTITY)]);
    let err = World::from_scene(
        &scene,
        &SimParams {
            pieces: Some("sheet".into()),
            ..SimParams::default()
        },
    )
    .unwrap_err()
    .to_string();
    assert!(err.contains("\"sheet\"") && err.contains("no volume"), "{err}");
}

#[test]
fn static_glob_and_floor_from_scenery() {
    // A table top (closed box, made static by glob) under the pieces, and a tall wall beside them.
    let table = box_mesh(DVec3::new(-2.0, -2.0, 0.0), DVec3::new(2.0, 2.0, 0.75));
    let cube = box_mesh(DVec3::new(-0.2, -0.2, 2.0), DVec3::new(0.2, 0.2, 2.4));
    let wall = box_mesh(DVec3::new(-2.0, 2.5, 0.0), DVec3::new(2.0, 2.6, 3.0));
    let scene = scene_of(vec![
        ("table".into(), table, DMat4::IDENTITY),
        ("cube".into(), cube, DMat4::IDENTITY),
        ("wall".into(), wall, DMat4::IDENTITY),
    ]);
    let params = SimParams {
        statics: Some("{table,wall}".into()),
        ..SimParams::default()
    };
    let world = World::from_scene(&scene, &params).unwrap();
    assert_eq!(world.piece_nodes(), &[1]);
    assert_eq!(world.floor_z(), 0.75);
    let over = SimParams {
        floor: Some(-1.0),
        ..params
    };
    assert_eq!(World::from_scene(&scene, &over).unwrap().floor_z(), -1.0);
}

#[test]
fn pieces_parented_under_a_rotated_scaled_empty() {
    // An empty (no geometry) scaled by 2 and rotated, holding the 12 cells of a unit cube: the
    // world cube has side 2, so the masses add up to 917 · 8.
    let mut scene = pieces_scene(vec![]);
    let empty = DMat4::from_scale_rotation_translation(
        DVec3::splat(2.0),
        DQuat::from_euler(glam::EulerRot::ZYX, 0.5, 0.2, -0.3),
        DVec3::new(3.0, 1.0, 5.0),
    );
    scene.nodes.push(icefall::scene::Node {
        name: "empty".into(),
        id: "empty".into(),
        parent: None,
        local: empty,
        world: empty,
        instance: None,
    });
    for (i, cell) in fractured_cube(DVec3::splat(-0.5), DVec3::splat(0.5), 12, 9)
        .into_iter()
        .enumerate()
    {
        add_node(&mut scene, &format!("cell{i}"), Shape::Mesh(cell), empty, Some(0));
    }
    let world = World::from_scene(&scene, &SimParams::default()).unwrap();
    assert_eq!(world.bodies().len(), 12);
    let mass: f64 = world.bodies().iter().map(|b| b.mass).sum();
    assert!((mass / (917.0 * 8.0) - 1.0).abs() < 1e-12, "{mass}");
    let centre = world.bodies().iter().map(|b| b.com0 * b.mass).sum::<DVec3>() / mass;
    assert!((centre - DVec3::new(3.0, 1.0, 5.0)).length() < 1e-12);
}
