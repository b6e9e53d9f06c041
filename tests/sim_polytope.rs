//! The narrow phase between two pieces (the separating-axis test of their convex hulls and the
//! contact points it makes): closed forms (boxes overlapping face to face, crossed edges, a
//! corner in a face), agreement with independent computations on random poses of real Voronoi
//! cells (a brute-force maximum over every candidate axis of the meshes' triangles, parry's
//! GJK distance and EPA depth), the hull's faces (whole planar polygons) and the feature ids
//! that carry warm starts.

mod sim_support;

use glam::{DMat3, DQuat, DVec3};
use icefall::scene::TriMesh;
use icefall::sim::pipeline::polytope::{self, Feature, Manifold, Motion, NarrowPhase, Polytope, Scratch};
use parry3d_f64::math::{Pose, Rotation, Vector};
use parry3d_f64::query;
use parry3d_f64::shape::ConvexPolyhedron;
use sim_support::*;

fn unit_box(half: DVec3) -> Polytope {
    let mesh = box_mesh(-half, half);
    Polytope::from_points(&mesh.positions).unwrap()
}

/// The motion placing B (world pose `rb`, `xb`) in the frame of A (world pose `ra`, `xa`).
fn motion(ra: DQuat, xa: DVec3, rb: DQuat, xb: DVec3) -> Motion {
    Motion::between((DMat3::from_quat(ra), xa), (DMat3::from_quat(rb), xb))
}

fn manifold(a: &Polytope, b: &Polytope, m: &Motion, prediction: f64) -> Manifold<()> {
    let mut manifold = Manifold::default();
    polytope::contacts(a, b, m, prediction, &mut manifold, &mut Scratch::default());
    manifold
}

#[test]
fn two_boxes_overlapping_face_to_face_by_a_known_depth() {
    // Unit cubes, B 0.9 along x from A (and a little aside): overlap 0.1 along x. The contact
    // is the overlap square of the two faces: four corners 0.1 deep, normal +x.
    let (a, b) = (unit_box(DVec3::splat(0.5)), unit_box(DVec3::splat(0.5)));
    let m = motion(
        DQuat::IDENTITY,
        DVec3::ZERO,
        DQuat::IDENTITY,
        DVec3::new(0.9, 0.2, -0.1),
    );
    let s = polytope::separation(&a, &b, &m, &mut Scratch::default());
    assert!((s.distance + 0.1).abs() < 1e-12, "{s:?}");
    assert!((s.axis - DVec3::X).length() < 1e-12, "{s:?}");
    let c = manifold(&a, &b, &m, 0.0);
    assert_eq!(c.points.len(), 4, "{:?}", c.points);
    let mut corners: Vec<(f64, f64)> = Vec::new();
    for p in &c.points {
        assert!((p.dist + 0.1).abs() < 1e-12, "{p:?}");
        assert!((p.local_n1 - DVec3::X).length() < 1e-12);
        // On A's face x = 0.5; on B (its frame) at its face x = −0.5.
        assert!((p.local_p1.x - 0.5).abs() < 1e-12 && (p.local_p2.x + 0.5).abs() < 1e-12);
        corners.push((p.local_p1.y, p.local_p1.z));
    }
    corners.sort_by(|p, q| p.partial_cmp(q).unwrap());
    let expected = [(-0.3, -0.5), (-0.3, 0.4), (0.5, -0.5), (0.5, 0.4)];
    for (got, want) in corners.iter().zip(expected) {
        assert!(
            (got.0 - want.0).abs() < 1e-12 && (got.1 - want.1).abs() < 1e-12,
            "{corners:?}"
        );
    }
}

#[test]
fn crossed_boxes_meet_edge_to_edge() {
    // A turned 45° about y (its top an edge along y at height √2/2), B turned 45° about x (its
    // bottom an edge along x) and lowered onto it by 0.02: the edges cross at the origin's
    // vertical, 0.02 deep along z.
    let (a, b) = (unit_box(DVec3::splat(0.5)), unit_box(DVec3::splat(0.5)));
    let h = 0.5 * 2f64.sqrt();
    let (ra, rb) = (
        DQuat::from_rotation_y(std::f64::consts::FRAC_PI_4),
        DQuat::from_rotation_x(std::f64::consts::FRAC_PI_4),
    );
    let m = motion(ra, DVec3::ZERO, rb, DVec3::new(0.0, 0.0, 2.0 * h - 0.02));
    let s = polytope::separation(&a, &b, &m, &mut Scratch::default());
    assert!(matches!(s.feature, Feature::Edges(..)), "{s:?}");
    assert!((s.distance + 0.02).abs() < 1e-12, "{s:?}");
    let up = ra.inverse() * DVec3::Z; // world +z in A's frame
    assert!((s.axis - up).length() < 1e-12, "{s:?}");
    let c = manifold(&a, &b, &m, 0.0);
    assert_eq!(c.points.len(), 1);
    let p = c.points[0];
    assert!((p.dist + 0.02).abs() < 1e-12);
    let world1 = ra * p.local_p1;
    assert!((world1 - DVec3::new(0.0, 0.0, h)).length() < 1e-12, "{world1}");
}

#[test]
fn a_box_corner_pushed_into_a_face() {
    // A 2 m plate-like box; a unit cube with its main diagonal vertical, its lowest corner 0.03
    // below the plate's top: one contact point at that corner, 0.03 deep, normal +z.
    let a = unit_box(DVec3::new(1.0, 1.0, 0.25));
    let b = unit_box(DVec3::splat(0.5));
    let rb = DQuat::from_rotation_arc(DVec3::splat(1.0).normalize(), DVec3::Z);
    let corner = 0.5 * 3f64.sqrt();
    let xb = DVec3::new(0.1, -0.2, 0.25 + corner - 0.03);
    let m = motion(DQuat::IDENTITY, DVec3::ZERO, rb, xb);
    let s = polytope::separation(&a, &b, &m, &mut Scratch::default());
    assert_eq!(s.feature, Feature::FaceA(face_along(&a, DVec3::Z)), "{s:?}");
    assert!((s.distance + 0.03).abs() < 1e-12, "{s:?}");
    let c = manifold(&a, &b, &m, 0.0);
    assert_eq!(c.points.len(), 1, "{:?}", c.points);
    let p = c.points[0];
    assert!((p.dist + 0.03).abs() < 1e-12);
    assert!(
        (p.local_p1 - DVec3::new(0.1, -0.2, 0.25)).length() < 1e-12,
        "{p:?}"
    );
    // The point on B is its corner −(1, 1, 1)/2.
    assert!((p.local_p2 + DVec3::splat(0.5)).length() < 1e-12, "{p:?}");
}

fn face_along(p: &Polytope, n: DVec3) -> u32 {
    p.faces().position(|(m, _)| (m - n).length() < 1e-12).unwrap() as u32
}

#[test]
fn the_faces_of_a_voronoi_cell_are_its_whole_planar_polygons() {
    // The cells' meshes are fans of triangles over their polygons: the hull has one face per
    // distinct plane of the triangles, each a loop of the polygon's corners, and V − E + F = 2.
    let cells = fractured_cube(DVec3::ZERO, DVec3::splat(0.3), 64, 11);
    for (k, cell) in cells.iter().enumerate() {
        let hull = Polytope::from_points(&cell.positions).unwrap();
        let planes = distinct_planes(cell);
        let faces: Vec<(DVec3, Vec<DVec3>)> = hull.faces().collect();
        assert_eq!(faces.len(), planes.len(), "cell {k}");
        for (n, corners) in &faces {
            let d = n.dot(corners[0]);
            for c in corners {
                assert!((n.dot(*c) - d).abs() < 1e-12, "cell {k}");
            }
            // Every mesh vertex on the face's plane is one of its corners.
            let on = cell
                .positions
                .iter()
                .filter(|p| (n.dot(**p) - d).abs() < 1e-12)
                .count();
            assert_eq!(on, corners.len(), "cell {k}");
        }
        let v = hull.vertices().len() as i64;
        assert_eq!(v - hull.edge_count() as i64 + faces.len() as i64, 2, "cell {k}");
    }
}

/// The distinct planes of a mesh's triangles.
fn distinct_planes(mesh: &TriMesh) -> Vec<(DVec3, f64)> {
    let mut planes: Vec<(DVec3, f64)> = Vec::new();
    for t in &mesh.triangles {
        let [a, b, c] = t.map(|i| mesh.positions[i as usize]);
        let n = (b - a).cross(c - a).normalize();
        let d = n.dot(a);
        if !planes
            .iter()
            .any(|&(m, e)| (m - n).length() < 1e-9 && (e - d).abs() < 1e-9)
        {
            planes.push((n, d));
        }
    }
    planes
}

/// A cell's vertices about their mean (so that the frame's origin is inside it).
fn centred(mesh: &TriMesh) -> TriMesh {
    let mean = mesh.positions.iter().copied().sum::<DVec3>() / mesh.positions.len() as f64;
    TriMesh {
        positions: mesh.positions.iter().map(|p| *p - mean).collect(),
        ..mesh.clone()
    }
}

/// The largest separation of A and B (B's vertices already in A's frame) over every triangle
/// normal of both meshes and every cross product of an edge of A's triangles with an edge of
/// B's, each axis both ways, the projections' gap found by scanning all vertices.
fn brute_force(a: &TriMesh, b: &[DVec3], b_triangles: &[[u32; 3]]) -> f64 {
    let sep = |n: DVec3| {
        let high_a = a
            .positions
            .iter()
            .map(|p| n.dot(*p))
            .fold(f64::NEG_INFINITY, f64::max);
        let low_b = b.iter().map(|p| n.dot(*p)).fold(f64::INFINITY, f64::min);
        low_b - high_a
    };
    let both = |n: DVec3| sep(n).max(sep(-n));
    let normals = |pts: &[DVec3], tris: &[[u32; 3]]| -> Vec<DVec3> {
        tris.iter()
            .filter_map(|t| {
                let [p, q, r] = t.map(|i| pts[i as usize]);
                (q - p).cross(r - p).try_normalize()
            })
            .collect()
    };
    let edges = |pts: &[DVec3], tris: &[[u32; 3]]| -> Vec<DVec3> {
        tris.iter()
            .flat_map(|t| (0..3).map(move |k| (t[k], t[(k + 1) % 3])))
            .filter(|(i, j)| i < j)
            .map(|(i, j)| pts[j as usize] - pts[i as usize])
            .collect()
    };
    let mut best = f64::NEG_INFINITY;
    for n in normals(&a.positions, &a.triangles)
        .into_iter()
        .chain(normals(b, b_triangles))
    {
        best = best.max(both(n));
    }
    let eb = edges(b, b_triangles);
    for ea in edges(&a.positions, &a.triangles) {
        for &e in &eb {
            if let Some(n) = ea.cross(e).try_normalize() {
                best = best.max(both(n));
            }
        }
    }
    best
}

/// A random unit quaternion (Shoemake).
fn random_rotation(rng: &mut Lcg) -> DQuat {
    let (u1, u2, u3) = (rng.next(), rng.next(), rng.next());
    let tau = std::f64::consts::TAU;
    DQuat::from_xyzw(
        (1.0 - u1).sqrt() * (tau * u2).sin(),
        (1.0 - u1).sqrt() * (tau * u2).cos(),
        u1.sqrt() * (tau * u3).sin(),
        u1.sqrt() * (tau * u3).cos(),
    )
    .normalize()
}

fn parry_hull(mesh: &TriMesh) -> ConvexPolyhedron {
    let points: Vec<Vector> = mesh
        .positions
        .iter()
        .map(|p| Vector::new(p.x, p.y, p.z))
        .collect();
    ConvexPolyhedron::from_convex_hull(&points).unwrap()
}

/// The cells of a 0.3 m cube cut into 64 (seed `seed`), each centred on its centroid, and
/// their hulls.
fn centred_cells(seed: u64) -> (Vec<TriMesh>, Vec<Polytope>) {
    let cells: Vec<TriMesh> = fractured_cube(DVec3::ZERO, DVec3::splat(0.3), 64, seed)
        .iter()
        .map(centred)
        .collect();
    let hulls = cells
        .iter()
        .map(|c| Polytope::from_points(&c.positions).unwrap())
        .collect();
    (cells, hulls)
}

fn parry_pose(q: DQuat, x: DVec3) -> Pose {
    Pose::from_parts(
        Vector::new(x.x, x.y, x.z),
        Rotation::from_xyzw(q.x, q.y, q.z, q.w),
    )
}

#[test]
fn the_signed_distance_of_random_cell_pairs_agrees_with_independent_computations() {
    // Pairs of cells of a 64-cell cube, B turned at random and placed at a random distance from
    // A (from deep overlap to a little apart). Overlapping, the separating-axis test's distance
    // must be the brute-force maximum over all candidate axes (to rounding) and parry's EPA
    // depth; apart, at most the brute-force maximum and parry's GJK distance, and equal to the
    // latter where the nearest features are a face and a vertex or two edges (GJK's direction
    // one of the test's axes).
    let (cells, hulls) = centred_cells(5);
    let parry: Vec<ConvexPolyhedron> = cells.iter().map(parry_hull).collect();
    let mut rng = Lcg(2024);
    let mut scratch = Scratch::default();
    let (mut overlapping, mut apart, mut apart_equal) = (0, 0, 0);
    for trial in 0..600 {
        let i = (rng.next() * cells.len() as f64) as usize;
        let j = (rng.next() * cells.len() as f64) as usize;
        let (ra, rb) = (random_rotation(&mut rng), random_rotation(&mut rng));
        let reach = hulls[i].radius() + hulls[j].radius();
        let dir = random_rotation(&mut rng) * DVec3::X;
        let xb = dir * reach * (0.2 + 0.9 * rng.next());
        let m = motion(ra, DVec3::ZERO, rb, xb);
        let s = polytope::separation(&hulls[i], &hulls[j], &m, &mut scratch);
        let scale = hulls[i].radius().min(hulls[j].radius());
        // Brute force, in A's frame.
        let b_in_a: Vec<DVec3> = cells[j].positions.iter().map(|&p| m.rot * p + m.pos).collect();
        let brute = brute_force(&cells[i], &b_in_a, &cells[j].triangles);
        // Overlapping, the best axis is a face normal of A − B, among the test's axes; apart,
        // more directions can only come nearer the distance.
        let agrees = if s.distance < 0.0 {
            (s.distance - brute).abs() < 1e-9 * scale
        } else {
            s.distance <= brute + 1e-9 * scale
        };
        assert!(agrees, "trial {trial}: SAT {} brute force {brute}", s.distance);
        let (pa, pb) = (parry_pose(ra, DVec3::ZERO), parry_pose(rb, xb));
        let contact = query::contact(&pa, &parry[i], &pb, &parry[j], 1.0)
            .unwrap()
            .unwrap();
        if s.distance < 0.0 {
            overlapping += 1;
            assert!(
                (s.distance - contact.dist).abs() < 1e-6 * scale,
                "trial {trial}: SAT {} EPA {}",
                s.distance,
                contact.dist
            );
        } else {
            apart += 1;
            let d = query::distance(&pa, &parry[i], &pb, &parry[j]).unwrap().distance;
            assert!(
                s.distance <= d + 1e-9 * scale,
                "trial {trial}: SAT {} GJK {d}",
                s.distance
            );
            let n = ra * s.axis;
            let gjk = DVec3::new(contact.normal1.x, contact.normal1.y, contact.normal1.z);
            if n.dot(gjk) > 1.0 - 1e-9 {
                apart_equal += 1;
                assert!(
                    (s.distance - d).abs() < 1e-9 * scale,
                    "trial {trial}: SAT {} GJK {d}",
                    s.distance
                );
            }
        }
        // The contact points: none deeper than the penetration, each on both hulls' surfaces,
        // the two ends apart by the gap along the normal; at least one if they overlap.
        let c = manifold(&hulls[i], &hulls[j], &m, 0.1 * scale);
        if s.distance < 0.0 {
            // The deepest point is the penetration depth, up to the preference of face axes
            // over edge axes (1e-4 of the smaller radius).
            let deepest = c.points.iter().map(|p| p.dist).fold(f64::INFINITY, f64::min);
            assert!(
                deepest <= brute + 1e-9 * scale && deepest >= brute - 1e-4 * scale,
                "trial {trial}: deepest point {deepest}, brute force {brute}"
            );
        }
        for p in &c.points {
            // (A point of the second-best axis may be deeper by 1e-4 of the smaller radius.)
            assert!(
                p.dist >= s.distance - 1e-4 * scale,
                "trial {trial}: {p:?} vs {s:?}"
            );
            let p2 = m.rot * p.local_p2 + m.pos;
            assert!(
                (p2 - p.local_p1 - p.local_n1 * p.dist).length() < 1e-9 * scale,
                "trial {trial}: {p:?}"
            );
            assert!(on_surface(&hulls[i], p.local_p1, scale), "trial {trial}: {p:?}");
            assert!(on_surface(&hulls[j], p.local_p2, scale), "trial {trial}: {p:?}");
        }
    }
    eprintln!("{overlapping} overlapping, {apart} apart ({apart_equal} nearest at a face or edge pair)");
    assert!(overlapping > 100 && apart > 100 && apart_equal > 50);
}

/// Whether `p` is on the surface of `hull`: inside every face's plane, on one of them.
fn on_surface(hull: &Polytope, p: DVec3, scale: f64) -> bool {
    let most = hull
        .faces()
        .map(|(n, c)| n.dot(p - c[0]))
        .fold(f64::NEG_INFINITY, f64::max);
    most.abs() < 1e-9 * scale
}

#[test]
fn a_point_keeps_its_features_id_and_warm_start_while_the_pair_barely_moves() {
    // A box resting on a plate: four points; moved by a hair, the same four features make the
    // points, and each carries its data over.
    let a = unit_box(DVec3::new(1.0, 1.0, 0.1));
    let b = unit_box(DVec3::new(0.2, 0.3, 0.1));
    let mut scratch = Scratch::default();
    let mut manifold: Manifold<u32> = Manifold::default();
    let rb = DQuat::from_rotation_z(0.3);
    let m = motion(DQuat::IDENTITY, DVec3::ZERO, rb, DVec3::new(0.1, 0.0, 0.2 - 1e-4));
    polytope::contacts(&a, &b, &m, 0.01, &mut manifold, &mut scratch);
    assert_eq!(manifold.points.len(), 4);
    for (k, p) in manifold.points.iter_mut().enumerate() {
        p.data = k as u32 + 1;
    }
    let before: Vec<([u32; 4], u32)> = manifold.points.iter().map(|p| (p.id, p.data)).collect();
    let rb = rb * DQuat::from_rotation_x(1e-3);
    let m = motion(
        DQuat::IDENTITY,
        DVec3::ZERO,
        rb,
        DVec3::new(0.1002, 0.0001, 0.2 - 2e-4),
    );
    polytope::contacts(&a, &b, &m, 0.01, &mut manifold, &mut scratch);
    let after: Vec<([u32; 4], u32)> = manifold.points.iter().map(|p| (p.id, p.data)).collect();
    assert_eq!(before, after);
}

#[test]
fn the_cells_of_a_cut_cube_touch_at_their_cracks_without_overlap() {
    // The cells as cut, each in a frame about its vertices' mean: every pair of neighbours
    // shares a face (a plane of the Voronoi diagram), so no pair overlaps, and no contact point
    // is deeper than rounding.
    for seed in [11, 7] {
        let cells = fractured_cube(DVec3::ZERO, DVec3::splat(0.3), 64, seed);
        let mean = |m: &TriMesh| m.positions.iter().copied().sum::<DVec3>() / m.positions.len() as f64;
        let hulls: Vec<Polytope> = cells
            .iter()
            .map(|c| Polytope::from_points(&centred(c).positions).unwrap())
            .collect();
        let mut scratch = Scratch::default();
        let mut touching = 0;
        for i in 0..cells.len() {
            for j in i + 1..cells.len() {
                let m = motion(DQuat::IDENTITY, mean(&cells[i]), DQuat::IDENTITY, mean(&cells[j]));
                let s = polytope::separation(&hulls[i], &hulls[j], &m, &mut scratch);
                let c = manifold(&hulls[i], &hulls[j], &m, 1e-3);
                let deepest = c.points.iter().map(|p| p.dist).fold(0.0, f64::min);
                assert!(
                    s.distance > -1e-12 && deepest > -1e-12,
                    "seed {seed}, cells {i} {j}: {s:?}, {deepest}"
                );
                touching += usize::from(s.distance < 1e-12);
            }
        }
        assert!(touching > 150, "seed {seed}: {touching} pairs touching");
    }
}

#[test]
fn the_fast_separating_axis_test_finds_the_plain_tests_points_to_the_bit() {
    // Pairs of cells moving through a sequence of nearby poses (from overlapping to apart and
    // back), each pair's manifold updated by both implementations: the fast one starts from
    // the last update's best faces and skips the faces it shows no better, the plain one scans
    // them all; the separations and every contact point must be the same bits.
    let (cells, hulls) = centred_cells(3);
    let mut rng = Lcg(77);
    let (mut fast_scratch, mut plain_scratch) = (Scratch::default(), Scratch::default());
    let (mut points, mut apart) = (0, 0);
    for trial in 0..60 {
        let i = (rng.next() * cells.len() as f64) as usize;
        let j = (rng.next() * cells.len() as f64) as usize;
        let (mut ra, mut rb) = (random_rotation(&mut rng), random_rotation(&mut rng));
        let reach = hulls[i].radius() + hulls[j].radius();
        let dir = random_rotation(&mut rng) * DVec3::X;
        let (spin_a, spin_b) = (random_rotation(&mut rng), random_rotation(&mut rng));
        let (turn_a, turn_b) = (
            DQuat::from_axis_angle(spin_a * DVec3::X, 0.02),
            DQuat::from_axis_angle(spin_b * DVec3::X, 0.03),
        );
        let scale = hulls[i].radius().min(hulls[j].radius());
        let mut fast: Manifold<u32> = Manifold::default();
        let mut plain: Manifold<u32> = Manifold::default();
        for step in 0..40 {
            // In and out along `dir`, turning a little each step.
            let phase = step as f64 / 40.0 * std::f64::consts::TAU;
            let xb = dir * reach * (0.55 + 0.35 * phase.cos());
            (ra, rb) = (turn_a * ra, turn_b * rb);
            let m = motion(ra, DVec3::ZERO, rb, xb);
            let (s1, s2) = (
                polytope::separation(&hulls[i], &hulls[j], &m, &mut fast_scratch),
                polytope::separation_reference(&hulls[i], &hulls[j], &m, &mut plain_scratch),
            );
            assert_eq!(
                (s1.distance.to_bits(), s1.feature),
                (s2.distance.to_bits(), s2.feature),
                "trial {trial}, step {step}"
            );
            let prediction = 0.05 * scale;
            polytope::contacts_with(
                &hulls[i],
                &hulls[j],
                &m,
                prediction,
                &mut fast,
                &mut fast_scratch,
                NarrowPhase::Fast,
            );
            polytope::contacts_with(
                &hulls[i],
                &hulls[j],
                &m,
                prediction,
                &mut plain,
                &mut plain_scratch,
                NarrowPhase::Reference,
            );
            let bits = |c: &Manifold<u32>| -> Vec<_> {
                c.points
                    .iter()
                    .map(|p| {
                        let v = |x: DVec3| x.to_array().map(f64::to_bits);
                        (
                            p.id,
                            p.dist.to_bits(),
                            v(p.local_p1),
                            v(p.local_p2),
                            v(p.local_n1),
                            p.data,
                        )
                    })
                    .collect()
            };
            assert_eq!(bits(&fast), bits(&plain), "trial {trial}, step {step}");
            points += fast.points.len();
            apart += usize::from(fast.points.is_empty());
            // Data to carry over, the same on both.
            for (k, (p, q)) in fast.points.iter_mut().zip(&mut plain.points).enumerate() {
                (p.data, q.data) = (k as u32 + 1, k as u32 + 1);
            }
        }
    }
    eprintln!("{points} points, {apart} updates without");
    assert!(points > 500 && apart > 300);
}
