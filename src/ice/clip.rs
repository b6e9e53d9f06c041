//! A closed triangle mesh cut by a plane, keeping one side and capping the cut.
//!
//! Every triangle is clipped against the half-space n·x < d (Sutherland–Hodgman on three
//! vertices). An edge that crosses the plane gets exactly one new vertex, shared by the two
//! triangles on either side of the edge, so the kept surface stays watertight up to the cut. The
//! cut itself is a set of closed loops of such vertices; they are capped with planar polygons
//! (outer loops and the holes inside them) triangulated by earcut. The cap reuses the loop
//! vertices themselves, so the result is closed by construction, not by welding nearby points.
//! Where earcut drops collinear or repeated loop vertices, or leaves a zero-area sliver out (a cut
//! running across a flat, triangulated face), the cap triangles next to the gap are split at the
//! missing vertices, so that every edge is paired again ([`restore_dropped_vertices`],
//! [`close_cap`]).
//!
//! Works for non-convex meshes too: a cut through a non-convex solid can leave several loops, and
//! loops inside loops (holes, islands), which is why the cap is a polygon-with-holes triangulation
//! and not a fan. Vertices lying exactly on the plane count as outside (a consistent tie-break,
//! so no vertex is ever both).

use std::collections::{HashMap, HashSet};

use glam::{DVec2, DVec3};

use super::IceError;
use crate::scene::TriMesh;

/// The part of closed `mesh` where `normal·x < offset`, closed again by caps in the plane whose
/// triangles face `+normal` and belong to primitive group `cap_group`. A mesh entirely on the kept
/// side comes back unchanged; one entirely outside comes back empty (no triangles).
pub fn clip_closed(mesh: &TriMesh, normal: DVec3, offset: f64, cap_group: u32) -> Result<TriMesh, IceError> {
    let dist: Vec<f64> = mesh.positions.iter().map(|p| normal.dot(*p) - offset).collect();
    let inside = |i: u32| dist[i as usize] < 0.0;
    let used = mesh.triangles.iter().flatten();
    if used.clone().all(|&i| inside(i)) {
        return Ok(mesh.clone());
    }
    if used.clone().all(|&i| !inside(i)) {
        return Ok(TriMesh {
            groups: mesh.groups.clone(),
            ..TriMesh::default()
        });
    }

    let mut out = TriMesh {
        positions: mesh.positions.clone(),
        triangles: Vec::with_capacity(mesh.triangles.len()),
        triangle_group: Vec::with_capacity(mesh.triangles.len()),
        groups: mesh.groups.clone(),
    };
    // One new vertex per crossing edge, keyed by the unordered edge and computed from its
    // canonical orientation, so both neighbouring triangles get the same index and the same point.
    let mut crossing: HashMap<(u32, u32), u32> = HashMap::new();
    let mut crossing_vertex = |a: u32, b: u32, positions: &mut Vec<DVec3>| -> u32 {
        let (a, b) = (a.min(b), a.max(b));
        *crossing.entry((a, b)).or_insert_with(|| {
            let (da, db) = (dist[a as usize], dist[b as usize]);
            let t = da / (da - db);
            let (pa, pb) = (mesh.positions[a as usize], mesh.positions[b as usize]);
            positions.push(pa + (pb - pa) * t);
            (positions.len() - 1) as u32
        })
    };
    // Cap boundary: for each loop vertex, the next one (cap orientation, facing +normal).
    let mut cap_next: HashMap<u32, u32> = HashMap::new();

    for (t, &group) in mesh.triangles.iter().zip(&mesh.triangle_group) {
        let n_in = t.iter().filter(|&&i| inside(i)).count();
        if n_in == 3 {
            out.triangles.push(*t);
            out.triangle_group.push(group);
            continue;
        }
        if n_in == 0 {
            continue;
        }
        let mut poly: Vec<u32> = Vec::with_capacity(4);
        let (mut exit, mut entry) = (None, None);
        for k in 0..3 {
            let (cur, nxt) = (t[k], t[(k + 1) % 3]);
            if inside(cur) {
                poly.push(cur);
            }
            if inside(cur) != inside(nxt) {
                let x = crossing_vertex(cur, nxt, &mut out.positions);
                poly.push(x);
                if inside(cur) {
                    exit = Some(x);
                } else {
                    entry = Some(x);
                }
            }
        }
        for k in 1..poly.len() - 1 {
            out.triangles.push([poly[0], poly[k], poly[k + 1]]);
            out.triangle_group.push(group);
        }
        // The kept polygon runs exit → entry along the plane; the cap runs it the other way.
        let (Some(exit), Some(entry)) = (exit, entry) else {
            return Err(IceError::Clip("a triangle crossed the plane only once".into()));
        };
        if cap_next.insert(entry, exit).is_some() {
            return Err(IceError::Clip(
                "the cut is not a set of simple loops (non-manifold input?)".into(),
            ));
        }
    }

    let loops = chain_loops(cap_next)?;
    cap_loops(&mut out, &loops, normal, cap_group)?;
    Ok(compact(out))
}

/// Follows `next` from every unvisited vertex until it returns, giving the closed loops.
fn chain_loops(mut next: HashMap<u32, u32>) -> Result<Vec<Vec<u32>>, IceError> {
    let mut starts: Vec<u32> = next.keys().copied().collect();
    starts.sort_unstable(); // HashMap order is random; the output must not be.
    let mut loops = Vec::new();
    for start in starts {
        if !next.contains_key(&start) {
            continue;
        }
        let mut ring = vec![start];
        let mut cur = next.remove(&start).unwrap_or(start);
        while cur != start {
            ring.push(cur);
            cur = next.remove(&cur).ok_or_else(|| {
                IceError::Clip("the cut does not close into loops (open input mesh?)".into())
            })?;
        }
        loops.push(ring);
    }
    Ok(loops)
}

/// Triangulates the cut loops (outer boundaries with their holes) and appends the cap triangles.
fn cap_loops(out: &mut TriMesh, loops: &[Vec<u32>], normal: DVec3, group: u32) -> Result<(), IceError> {
    // A 2D frame in the plane with u × v = normal: loops counter-clockwise in (u, v) face +normal.
    let u = normal.any_orthonormal_vector();
    let v = normal.normalize().cross(u);
    let flat: Vec<Vec<DVec2>> = loops
        .iter()
        .map(|ring| {
            ring.iter()
                .map(|&i| {
                    let p = out.positions[i as usize];
                    DVec2::new(p.dot(u), p.dot(v))
                })
                .collect()
        })
        .collect();
    let areas: Vec<f64> = flat.iter().map(|r| signed_area(r)).collect();
    // A loop of (nearly) zero area, from a cut grazing an edge, would vanish in earcut: a fan of
    // slivers closes it instead.
    let degenerate: Vec<bool> = flat
        .iter()
        .zip(&areas)
        .map(|(r, a)| {
            let (lo, hi) = r
                .iter()
                .fold((r[0], r[0]), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
            a.abs() <= 1e-12 * (hi - lo).length_squared()
        })
        .collect();
    for k in (0..loops.len()).filter(|&k| degenerate[k]) {
        fan(out, &loops[k], group);
    }
    let outers: Vec<usize> = (0..loops.len())
        .filter(|&k| !degenerate[k] && areas[k] > 0.0)
        .collect();
    let mut holes_of: Vec<Vec<usize>> = vec![Vec::new(); loops.len()];
    for hole in (0..loops.len()).filter(|&k| !degenerate[k] && areas[k] < 0.0) {
        // A hole belongs to the smallest outer loop around it.
        let probe = flat[hole][0];
        let owner = outers
            .iter()
            .copied()
            .filter(|&o| point_in_polygon(probe, &flat[o]))
            .min_by(|&a, &b| areas[a].total_cmp(&areas[b]));
        match owner {
            Some(o) => holes_of[o].push(hole),
            None => return Err(IceError::Clip("a hole in the cut lies in no outer loop".into())),
        }
    }

    let mut earcut = earcut::Earcut::new();
    let mut result: Vec<u32> = Vec::new();
    for &o in &outers {
        let rings: Vec<usize> = std::iter::once(o).chain(holes_of[o].iter().copied()).collect();
        let mut data: Vec<[f64; 2]> = Vec::new();
        let mut index: Vec<u32> = Vec::new();
        let mut hole_starts: Vec<u32> = Vec::new();
        for (n, &r) in rings.iter().enumerate() {
            if n > 0 {
                hole_starts.push(data.len() as u32);
            }
            // Near-duplicate vertices (a cut passing within rounding of a vertex) are left out of
            // the triangulation, whose orientation tests they would confuse, and put back below.
            let (lo, hi) = flat[r]
                .iter()
                .fold((flat[r][0], flat[r][0]), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
            let merge = 1e-9 * (hi - lo).length();
            let start = data.len();
            let mut last: Option<DVec2> = None;
            for (p, &i) in flat[r].iter().zip(&loops[r]) {
                if last.is_some_and(|q| q.distance(*p) <= merge) {
                    continue;
                }
                last = Some(*p);
                data.push([p.x, p.y]);
                index.push(i);
            }
            if data.len() > start + 1 && DVec2::from(data[data.len() - 1]).distance(flat[r][0]) <= merge {
                data.pop();
                index.pop();
            }
        }
        earcut.earcut(data.iter().copied(), &hole_starts, &mut result);
        let mut cap: Vec<[u32; 3]> = result
            .chunks_exact(3)
            .map(|t| [index[t[0] as usize], index[t[1] as usize], index[t[2] as usize]])
            .collect();
        // earcut emits one consistent winding; make it counter-clockwise (facing +normal).
        let winding: f64 = result
            .chunks_exact(3)
            .map(|t| {
                let [a, b, c] = [0, 1, 2].map(|k| DVec2::from(data[t[k] as usize]));
                (b - a).perp_dot(c - a)
            })
            .sum();
        if winding < 0.0 {
            cap.iter_mut().for_each(|t| t.swap(1, 2));
        }
        let boundary: Vec<(u32, u32)> = rings
            .iter()
            .flat_map(|&r| {
                let ring = &loops[r];
                (0..ring.len()).map(move |k| (ring[k], ring[(k + 1) % ring.len()]))
            })
            .collect();
        for &r in &rings {
            restore_dropped_vertices(&mut cap, &loops[r])?;
        }
        close_cap(&mut cap, &boundary, &out.positions)?;
        out.triangle_group.extend(std::iter::repeat_n(group, cap.len()));
        out.triangles.extend(cap);
    }
    Ok(())
}

/// earcut drops collinear and repeated vertices (a cut across a flat, triangulated face gives
/// collinear loop vertices), which would leave T-junctions. Each run of dropped vertices b1..bk
/// between kept loop neighbours a and d lies on the cap edge a→d: the cap triangle (a, d, x) is
/// replaced by the fan (a, b1, x), (b1, b2, x), …, (bk, d, x), which covers the same area.
fn restore_dropped_vertices(cap: &mut Vec<[u32; 3]>, ring: &[u32]) -> Result<(), IceError> {
    let referenced: HashSet<u32> = cap.iter().flatten().copied().collect();
    let Some(first_kept) = ring.iter().position(|i| referenced.contains(i)) else {
        return Err(IceError::Clip("a cut loop vanished in triangulation".into()));
    };
    let n = ring.len();
    let mut k = 0;
    while k < n {
        let a = ring[(first_kept + k) % n];
        let mut run = Vec::new();
        let mut j = k + 1;
        while !referenced.contains(&ring[(first_kept + j) % n]) {
            run.push(ring[(first_kept + j) % n]);
            j += 1;
        }
        let d = ring[(first_kept + j) % n];
        if !run.is_empty() {
            let (ti, e) = cap
                .iter()
                .enumerate()
                .find_map(|(ti, t)| {
                    (0..3)
                        .find(|&e| t[e] == a && t[(e + 1) % 3] == d)
                        .map(|e| (ti, e))
                })
                .ok_or_else(|| IceError::Clip("cap triangulation does not follow the cut loop".into()))?;
            let x = cap[ti][(e + 2) % 3];
            let chain: Vec<u32> = std::iter::once(a).chain(run).chain(std::iter::once(d)).collect();
            cap[ti] = [chain[0], chain[1], x];
            cap.extend(chain.windows(2).skip(1).map(|w| [w[0], w[1], x]));
        }
        k = j;
    }
    Ok(())
}

/// After [`restore_dropped_vertices`], makes the cap's triangles pair up exactly with the cut
/// loops: earcut may also leave a zero-area sliver between collinear vertices uncovered (a cut
/// running along a flat face), which leaves edges unpaired. The gaps are the cycles of the half-edges still missing: a loop edge the cap does not
/// have, or the twin of a cap edge that has none (and is not a loop edge). Each cycle is a sliver
/// of (almost) collinear vertices: the cap triangle (q, p, x) on its longest edge p→q is split
/// into (q, w1, x), (w1, w2, x), …, (wm, p, x) along the rest of the cycle q→w1→…→wm→p, which
/// covers the same area with proper triangles. A cycle whose longest edge is a loop edge (a whole
/// loop earcut left out) is closed by a fan.
fn close_cap(cap: &mut Vec<[u32; 3]>, boundary: &[(u32, u32)], positions: &[DVec3]) -> Result<(), IceError> {
    let edges: HashSet<(u32, u32)> = cap
        .iter()
        .flat_map(|t| (0..3).map(move |e| (t[e], t[(e + 1) % 3])))
        .collect();
    let loop_edges: HashSet<(u32, u32)> = boundary.iter().copied().collect();
    let missing = boundary.iter().copied().filter(|e| !edges.contains(e));
    let twins_missing = edges
        .iter()
        .filter(|&&(a, b)| !edges.contains(&(b, a)) && !loop_edges.contains(&(a, b)))
        .map(|&(a, b)| (b, a));
    let mut next: HashMap<u32, u32> = HashMap::new();
    for (a, b) in missing.chain(twins_missing) {
        if next.insert(a, b).is_some() {
            return Err(IceError::Clip("the cap's gaps are not simple cycles".into()));
        }
    }
    let mut starts: Vec<u32> = next.keys().copied().collect();
    starts.sort_unstable();
    for start in starts {
        let Some(mut cur) = next.remove(&start) else {
            continue;
        };
        let mut cycle = vec![start];
        while cur != start {
            cycle.push(cur);
            cur = next
                .remove(&cur)
                .ok_or_else(|| IceError::Clip("a gap in the cap does not close".into()))?;
        }
        let n = cycle.len();
        let edge_length =
            |k: usize| positions[cycle[k] as usize].distance_squared(positions[cycle[(k + 1) % n] as usize]);
        let longest = (0..n)
            .max_by(|&x, &y| edge_length(x).total_cmp(&edge_length(y)))
            .unwrap_or(0);
        cycle.rotate_left(longest); // [p, q, w1, …, wm]
        let (p, q) = (cycle[0], cycle[1]);
        let owner = cap
            .iter()
            .position(|t| (0..3).any(|e| t[e] == q && t[(e + 1) % 3] == p));
        match owner {
            Some(ti) => {
                let e = (0..3).find(|&e| cap[ti][e] == q).unwrap_or(0);
                let x = cap[ti][(e + 2) % 3];
                let path: Vec<u32> = cycle[1..].iter().copied().chain(std::iter::once(p)).collect();
                cap[ti] = [path[0], path[1], x];
                cap.extend(path.windows(2).skip(1).map(|w| [w[0], w[1], x]));
            }
            None => cap.extend((1..n - 1).map(|k| [cycle[0], cycle[k], cycle[k + 1]])),
        }
    }
    Ok(())
}

/// Closes a degenerate (zero-area) loop with a fan of slivers that pairs its edges.
fn fan(out: &mut TriMesh, ring: &[u32], group: u32) {
    for k in 1..ring.len().saturating_sub(1) {
        out.triangles.push([ring[0], ring[k], ring[k + 1]]);
        out.triangle_group.push(group);
    }
}

fn signed_area(ring: &[DVec2]) -> f64 {
    let n = ring.len();
    (0..n).map(|k| ring[k].perp_dot(ring[(k + 1) % n])).sum::<f64>() / 2.0
}

/// Even-odd rule.
fn point_in_polygon(p: DVec2, ring: &[DVec2]) -> bool {
    let n = ring.len();
    let mut inside = false;
    for k in 0..n {
        let (a, b) = (ring[k], ring[(k + 1) % n]);
        if (a.y > p.y) != (b.y > p.y) && p.x < a.x + (p.y - a.y) / (b.y - a.y) * (b.x - a.x) {
            inside = !inside;
        }
    }
    inside
}

/// Drops vertices no triangle uses and renumbers the rest in their original order.
pub fn compact(mesh: TriMesh) -> TriMesh {
    let mut map = vec![u32::MAX; mesh.positions.len()];
    let mut positions = Vec::new();
    let mut triangles = mesh.triangles;
    for t in triangles.iter_mut() {
        for i in t.iter_mut() {
            if map[*i as usize] == u32::MAX {
                map[*i as usize] = positions.len() as u32;
                positions.push(mesh.positions[*i as usize]);
            }
            *i = map[*i as usize];
        }
    }
    TriMesh {
        positions,
        triangles,
        triangle_group: mesh.triangle_group,
        groups: mesh.groups,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ice::measure::volume;
    use crate::scene::box_mesh;

    #[test]
    fn box_cut_obliquely_keeps_the_right_volume_on_each_side() {
        let m = box_mesh(DVec3::ZERO, DVec3::ONE);
        let n = DVec3::new(1.0, 0.3, -0.2).normalize();
        let d = n.dot(DVec3::new(0.4, 0.5, 0.5));
        let a = clip_closed(&m, n, d, 0).unwrap();
        let b = clip_closed(&m, -n, -d, 0).unwrap();
        assert!(a.is_closed() && b.is_closed());
        let (va, vb) = (volume(&a), volume(&b));
        assert!(va > 0.2 && vb > 0.2, "{va} {vb}");
        assert!((va + vb - 1.0).abs() < 1e-12, "{va} + {vb}");
    }

    #[test]
    fn cut_through_a_hollow_box_caps_a_ring_with_a_hole() {
        // Outer box facing out, inner box facing in: a closed solid with a cavity.
        let mut m = box_mesh(DVec3::ZERO, DVec3::splat(3.0));
        let inner = box_mesh(DVec3::ONE, DVec3::splat(2.0));
        let base = m.positions.len() as u32;
        m.positions.extend(inner.positions);
        m.triangles.extend(
            inner
                .triangles
                .iter()
                .map(|t| [t[0] + base, t[2] + base, t[1] + base]),
        );
        m.triangle_group.extend(inner.triangle_group);
        assert!((volume(&m) - 26.0).abs() < 1e-12);
        let n = DVec3::new(0.1, -0.05, 1.0).normalize();
        let d = n.dot(DVec3::splat(1.5));
        let a = clip_closed(&m, n, d, 0).unwrap();
        let b = clip_closed(&m, -n, -d, 0).unwrap();
        assert!(a.is_closed() && b.is_closed());
        assert!((volume(&a) + volume(&b) - 26.0).abs() < 1e-10);
        // Exactly half by symmetry about the centre.
        assert!((volume(&a) - 13.0).abs() < 1e-10, "{}", volume(&a));
    }

    #[test]
    fn mesh_wholly_on_one_side_is_kept_or_dropped_whole() {
        let m = box_mesh(DVec3::ZERO, DVec3::ONE);
        assert_eq!(clip_closed(&m, DVec3::Z, 2.0, 0).unwrap(), m);
        assert!(clip_closed(&m, DVec3::Z, -1.0, 0).unwrap().triangles.is_empty());
    }

    #[test]
    fn repeated_random_cuts_stay_closed_and_conserve_volume() {
        use rand::{Rng, SeedableRng};
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
        let r = |rng: &mut rand_chacha::ChaCha8Rng, a: f64, b: f64| {
            DVec3::new(
                rng.random_range(a..b),
                rng.random_range(a..b),
                rng.random_range(a..b),
            )
        };
        for trial in 0..100 {
            let mut m = box_mesh(DVec3::ZERO, DVec3::ONE);
            for cut in 0..12 {
                let n = r(&mut rng, -1.0, 1.0);
                let d = n.dot(r(&mut rng, 0.3, 0.7));
                let kept = clip_closed(&m, n, d, 0).unwrap();
                let other = clip_closed(&m, -n, -d, 0).unwrap();
                for part in [&kept, &other] {
                    assert!(
                        part.triangles.is_empty() || part.is_closed(),
                        "trial {trial} cut {cut}"
                    );
                }
                let (v, a, b) = (volume(&m), volume(&kept), volume(&other));
                assert!(
                    (a + b - v).abs() <= 1e-12,
                    "trial {trial} cut {cut}: {a} + {b} != {v}"
                );
                m = kept;
            }
        }
    }
}
