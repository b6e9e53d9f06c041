//! Ray queries: watertight meshes, and the two-level accelerator against brute force.

mod render_common;

use glam::{Affine3A, Quat, Vec3A};
use icefall::render::accel::{Accel, Shape, Skip, blas::Blas};
use icefall::render::sphere::Sphere;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use render_common::{cuboid, icosphere};

/// Points that lie exactly on shared edges and vertices of the mesh (vertices, edge midpoints and
/// random points along edges), in mesh coordinates.
fn edge_points(blas_triangles: &[[Vec3A; 3]], rng: &mut ChaCha8Rng) -> Vec<Vec3A> {
    let mut out = Vec::new();
    for t in blas_triangles {
        for k in 0..3 {
            let (a, b) = (t[k], t[(k + 1) % 3]);
            out.push(a);
            out.push(0.5 * (a + b));
            let s: f32 = rng.random();
            out.push(a + s * (b - a));
        }
    }
    out
}

/// Every ray through an edge or vertex of a closed mesh must hit it, from inside (towards the
/// point from near the centre) and from outside (towards the point from far away), under the
/// identity (static, world-space BLAS) and under a rigid transform (instance path).
#[test]
fn rays_through_shared_edges_and_vertices_never_slip_through() {
    let mut rng = ChaCha8Rng::seed_from_u64(11);
    for mesh in [
        icosphere(2),
        cuboid(glam::DVec3::splat(-0.7), glam::DVec3::new(0.5, 0.9, 1.1), false),
    ] {
        assert!(mesh.is_closed());
        let blas = Blas::new(&mesh).unwrap();
        let triangles = blas.source_triangles();
        let points = edge_points(&triangles, &mut rng);
        let moved = Affine3A::from_rotation_translation(
            Quat::from_euler(glam::EulerRot::XYZ, 0.3, -1.1, 2.0),
            Vec3A::new(3.25, -1.5, 0.75).into(),
        );
        let mut accel = Accel::new(
            vec![blas],
            vec![Shape::Mesh {
                blas: 0,
                to_world: Affine3A::IDENTITY,
            }],
        );
        for (pass, to_world) in [Affine3A::IDENTITY, moved].into_iter().enumerate() {
            if pass == 1 {
                accel.set_shapes(vec![Shape::Mesh { blas: 0, to_world }]);
            }
            let mut misses = 0;
            for &p in &points {
                let target = to_world.transform_point3a(p);
                // From inside: a start near the centre, jittered so rays are not all radial.
                let jitter = Vec3A::new(
                    rng.random_range(-0.1..0.1),
                    rng.random_range(-0.1..0.1),
                    rng.random_range(-0.1..0.1),
                );
                let inside = to_world.transform_point3a(jitter);
                // From outside: far away along a random direction on the point's side.
                let away = (p.normalize() + 0.5 * jitter).normalize() * 5.0;
                let outside = to_world.transform_point3a(p + away);
                for origin in [inside, outside] {
                    let dir = (target - origin).normalize();
                    if accel.intersect(origin, dir, f32::INFINITY, &Skip::NONE).is_none() {
                        misses += 1;
                    }
                    if !accel.occluded(origin, dir, f32::INFINITY, &Skip::NONE) {
                        misses += 1;
                    }
                }
            }
            assert_eq!(
                misses,
                0,
                "{misses} rays slipped through among {} (pass {pass})",
                4 * points.len()
            );
        }
    }
}

/// A ray leaving a surface from the offset hit point never re-hits the surface it left.
#[test]
fn offset_rays_leave_a_closed_mesh_without_self_hits() {
    use icefall::render::ray::offset_ray_origin;
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let blas = Blas::new(&icosphere(3)).unwrap();
    let to_world = Affine3A::from_scale_rotation_translation(
        glam::Vec3::splat(0.01),
        Quat::from_rotation_z(0.7),
        glam::Vec3::new(120.0, -40.0, 3.0),
    );
    let mut accel = Accel::new(
        vec![blas],
        vec![Shape::Mesh {
            blas: 0,
            to_world: Affine3A::IDENTITY,
        }],
    );
    accel.set_shapes(vec![Shape::Mesh { blas: 0, to_world }]);
    let centre = to_world.transform_point3a(Vec3A::ZERO);
    let mut bad = 0;
    for _ in 0..2000 {
        let d = Vec3A::new(
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
            rng.random_range(-1.0..1.0),
        )
        .normalize();
        let hit = accel
            .intersect(centre, d, f32::INFINITY, &Skip::NONE)
            .expect("closed mesh");
        // Continue outwards: nothing else is there. Reflect back inwards: the far side, not t ≈ 0.
        let out = offset_ray_origin(hit.p, hit.p_error, hit.n, d);
        if accel.intersect(out, d, f32::INFINITY, &Skip::NONE).is_some() {
            bad += 1;
        }
        let back = offset_ray_origin(hit.p, hit.p_error, hit.n, -d);
        match accel.intersect(back, -d, f32::INFINITY, &Skip::NONE) {
            Some(h) if h.t > 0.01 => {}
            _ => bad += 1,
        }
    }
    assert_eq!(bad, 0);
}

/// The TLAS (with merged static meshes, moved instances, spheres) finds the same closest hit as
/// testing every instance on its own.
#[test]
fn tlas_matches_brute_force_on_random_instances() {
    let mut rng = ChaCha8Rng::seed_from_u64(21);
    let blases = vec![
        Blas::new(&icosphere(1)).unwrap(),
        Blas::new(&cuboid(glam::DVec3::splat(-0.5), glam::DVec3::splat(0.5), false)).unwrap(),
    ];
    let singles: Vec<Blas> = vec![
        Blas::new(&icosphere(1)).unwrap(),
        Blas::new(&cuboid(glam::DVec3::splat(-0.5), glam::DVec3::splat(0.5), false)).unwrap(),
    ];
    let random_shapes = |rng: &mut ChaCha8Rng| -> Vec<Shape> {
        (0..60)
            .map(|i| {
                let t = Vec3A::new(
                    rng.random_range(-6.0..6.0),
                    rng.random_range(-6.0..6.0),
                    rng.random_range(-6.0..6.0),
                );
                if i % 5 == 4 {
                    Shape::Sphere(Sphere {
                        center: t,
                        radius: rng.random_range(0.1..0.8),
                    })
                } else {
                    let q = Quat::from_euler(
                        glam::EulerRot::ZYX,
                        rng.random_range(0.0..6.3),
                        rng.random_range(0.0..6.3),
                        rng.random_range(0.0..6.3),
                    );
                    let s = rng.random_range(0.2..1.0);
                    Shape::Mesh {
                        blas: (i % 2) as u32,
                        to_world: Affine3A::from_scale_rotation_translation(
                            glam::Vec3::splat(s),
                            q,
                            t.into(),
                        ),
                    }
                }
            })
            .collect()
    };
    let first = random_shapes(&mut rng);
    let mut accel = Accel::new(blases, first.clone());
    // Second frame: half the instances move, half stay (and stay merged in the static BLAS).
    let mut second = random_shapes(&mut rng);
    for i in (0..second.len()).step_by(2) {
        second[i] = first[i];
    }
    for shapes in [first, second] {
        accel.set_shapes(shapes.clone());
        let mut hits = 0;
        for _ in 0..3000 {
            let o = Vec3A::new(
                rng.random_range(-8.0..8.0),
                rng.random_range(-8.0..8.0),
                rng.random_range(-8.0..8.0),
            );
            // Aim near a random instance so that most rays hit something.
            let aim = match shapes[rng.random_range(0..shapes.len())] {
                Shape::Mesh { to_world, .. } => to_world.translation,
                Shape::Sphere(s) => s.center,
                Shape::Area(a) => a.center,
            };
            let jitter = Vec3A::new(
                rng.random_range(-0.6..0.6),
                rng.random_range(-0.6..0.6),
                rng.random_range(-0.6..0.6),
            );
            let d = (aim + jitter - o).normalize();
            let brute = shapes
                .iter()
                .enumerate()
                .filter_map(|(i, s)| {
                    let t = match s {
                        Shape::Mesh { blas, to_world } => {
                            let inv = to_world.inverse();
                            singles[*blas as usize]
                                .intersect(
                                    inv.transform_point3a(o),
                                    inv.transform_vector3a(d),
                                    f32::INFINITY,
                                    |_, _| false,
                                )?
                                .hit
                                .t
                        }
                        Shape::Sphere(sp) => sp.intersect_t(o, d, 0.0, f32::INFINITY)?,
                        Shape::Area(_) => unreachable!(),
                    };
                    Some((t, i as u32))
                })
                .min_by(|a, b| a.0.total_cmp(&b.0));
            let got = accel.intersect(o, d, f32::INFINITY, &Skip::NONE);
            match (brute, got) {
                (None, None) => {}
                (Some((t, i)), Some(h)) => {
                    hits += 1;
                    assert!((h.t - t).abs() <= 1e-4 * t.max(1.0), "t {} vs brute {t}", h.t);
                    assert_eq!(h.instance, i, "closest instance");
                    assert!((h.p - (o + t * d)).length() < 1e-3);
                }
                (b, g) => panic!("brute force {b:?} vs accel {:?}", g.map(|h| (h.t, h.instance))),
            }
            assert_eq!(brute.is_some(), accel.occluded(o, d, f32::INFINITY, &Skip::NONE));
        }
        assert!(
            hits > 1500,
            "only {hits} rays hit anything: the test would not test much"
        );
    }
}

/// A crack: two boxes sharing a face, the exact same coordinates. A ray leaving the first box
/// through the shared face, started as the integrator starts crossing rays, meets the second box's
/// face at t ≈ 0⁺ (not skipped over), then the second box's far side. Three placements: axis
/// aligned; both under the same rigid instance transform (still axis aligned in mesh space); and
/// tilted in mesh space, where the triangle test's error bound on t is largest (started 4 error
/// bounds behind instead of `BEHIND`, rays there step over the second face and this test fails).
#[test]
fn a_ray_crossing_a_crack_meets_the_coincident_face() {
    use glam::{DMat3, DVec3};
    use icefall::render::ray::{BEHIND, offset_behind};
    let piece = |lo: DVec3, hi: DVec3, tilt: DMat3| {
        let mut mesh = cuboid(lo, hi, false);
        // The same f64 maths for both pieces: the shared face stays bit-identical.
        mesh.positions
            .iter_mut()
            .for_each(|p| *p = tilt * *p + DVec3::new(0.3, -0.2, 1.5));
        Blas::new(&mesh).unwrap()
    };
    let mut rng = ChaCha8Rng::seed_from_u64(8);
    let tilted = DMat3::from_euler(glam::EulerRot::XYZ, 0.4, -0.7, 0.3);
    for (placement, tilt) in [
        ("axis aligned", DMat3::IDENTITY),
        ("moved", DMat3::IDENTITY),
        ("tilted", tilted),
    ] {
        let a = piece(DVec3::new(-0.5, -0.5, -0.5), DVec3::new(0.0, 0.5, 0.5), tilt);
        let b = piece(DVec3::new(0.0, -0.5, -0.5), DVec3::new(0.5, 0.5, 0.5), tilt);
        // Both pieces under the same rigid motion: still exactly coincident in mesh space.
        let to_world = if placement == "moved" {
            Affine3A::from_rotation_translation(Quat::from_rotation_y(0.3), glam::Vec3::new(2.0, 0.1, -1.0))
        } else {
            Affine3A::IDENTITY
        };
        let accel = Accel::new(
            vec![a, b],
            vec![
                Shape::Mesh { blas: 0, to_world },
                Shape::Mesh { blas: 1, to_world },
            ],
        );
        let frame =
            to_world * Affine3A::from_mat3_translation(tilt.as_mat3(), glam::Vec3::new(0.3, -0.2, 1.5));
        for _ in 0..500 {
            let origin = Vec3A::new(-0.25, rng.random_range(-0.3..0.3), rng.random_range(-0.3..0.3));
            let origin = frame.transform_point3a(origin);
            let dir = frame
                .transform_vector3a(Vec3A::new(
                    1.0,
                    rng.random_range(-0.5..0.5),
                    rng.random_range(-0.5..0.5),
                ))
                .normalize();
            // The closest hit is one of the two coincident faces (the integrator puts the leaving
            // one first); leave the first box through its own face.
            let exit = accel
                .intersect(origin, dir, f32::INFINITY, &Skip::NONE.with(1, f32::INFINITY))
                .unwrap();
            assert_eq!(exit.instance, 0);
            let either = accel.intersect(origin, dir, f32::INFINITY, &Skip::NONE).unwrap();
            assert!(
                (either.t - exit.t).abs() <= 1e-5 * exit.t,
                "the crack faces coincide"
            );
            let (o, t) = offset_behind(exit.p, exit.p_error, exit.n, dir, BEHIND);
            let entry = accel
                .intersect(o, dir, f32::INFINITY, &Skip::NONE.with(0, t))
                .unwrap();
            assert_eq!(entry.instance, 1, "{placement}: the crack's second face");
            assert!(
                entry.t < 1e-4,
                "{placement}: at the crack, not beyond: t = {} (exit {:?}, o {o}, skip t {t})",
                entry.t,
                exit
            );
            let (o, t) = offset_behind(entry.p, entry.p_error, entry.n, dir, BEHIND);
            let far = accel
                .intersect(o, dir, f32::INFINITY, &Skip::NONE.with(1, t).with(0, t))
                .unwrap();
            assert_eq!(far.instance, 1);
            assert!(far.t > 0.1, "the far side of the second box, t = {}", far.t);
        }
    }
}
