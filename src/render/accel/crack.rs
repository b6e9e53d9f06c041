//! Cracks in the static part: the triangles around each face that has a coincident face of
//! another instance, so that a ray starting at a crack face and meeting the other face there is
//! answered by a few triangle tests instead of a traversal from the root.
//!
//! A crack is two coincident faces with zero gap (ice | air | ice). A ray crossing one face, or
//! the re-query that looks for the face a ray leaves before the one it enters, finds the other
//! face at t ≈ 0⁺. A full query pays dearly for it: every box around the crack contains the
//! origin (entry distance 0), so no hit at t ≈ 0⁺ prunes any of them.
//!
//! The answer is exactly the full query's. Each crack face `T` has a region `R`: its box grown by
//! `δ`, cut to the slab within `δ` of its plane (convex). Its list holds every triangle that
//! comes within `2δ` of `R`. When the ray's origin and the closest listed hit both lie in `R`, the
//! segment between them does too, and any triangle met on it, within rounding (≪ `δ`), would be
//! listed: no unlisted triangle can be closer. Near-ties (which a traversal breaks by its visiting
//! order) and misses are left to the full query.

use glam::Vec3A;

use super::blas::{BlasHit, HitTriangle};
use super::triangle::{LANES, Triangle8, WatertightRay};

/// The region's margin, relative to the magnitude of the coordinates (plus 1 m, for faces near
/// the origin). A ray spawned behind a face starts 32 error bounds (about 1.3e-5·|p|) off its
/// plane, and a leave-before-enter re-query a few margins of its hit before it: well inside
/// 1e-4·(1 + |p|). Larger would leave out more of each face near its edges.
const MARGIN: f32 = 1e-4;

/// Two unit normals this close to opposite make a candidate pair of crack faces.
const OPPOSITE: f32 = -0.999;

/// Up to eight listed triangles, packed for the 8-wide test, with their static indices.
#[derive(Debug, Clone)]
struct Pack {
    triangles: Triangle8,
    source: [u32; LANES],
    /// Lane by lane, for the hit that is returned.
    hit_triangles: [HitTriangle; LANES],
    lanes: u32,
}

/// Where a listed answer is trusted: within `margin` of the face's plane `n·x = d`, and at least
/// two margins inside each of its edges (`edges[k]`: in-plane unit normal pointing inwards, and
/// offset; `m·x − c` is the distance inside). Triangles meeting the face at an edge (its own
/// neighbours, faces of other pieces along the crack's border) stay out of the list.
#[derive(Debug, Clone, Copy)]
struct Region {
    n: Vec3A,
    d: f32,
    edges: [(Vec3A, f32); 3],
    margin: f32,
}

impl Region {
    fn contains(&self, x: Vec3A) -> bool {
        (self.n.dot(x) - self.d).abs() <= self.margin
            && self.edges.iter().all(|&(m, c)| m.dot(x) - c >= 2.0 * self.margin)
    }

    /// Whether triangle `v` comes within one margin of the region (conservatively: it meets the
    /// region with its slab widened to two margins and its edge bounds relaxed to one margin
    /// inside): the triangle is clipped by those five half-spaces, in f64.
    fn near(&self, v: &[Vec3A; 3]) -> bool {
        let m = self.margin as f64;
        let to_f64 = |p: Vec3A| [p.x as f64, p.y as f64, p.z as f64];
        let dot = |a: [f64; 3], x: [f64; 3]| a[0] * x[0] + a[1] * x[1] + a[2] * x[2];
        let n = to_f64(self.n);
        let d = self.d as f64;
        // Most triangles around a face keep clear of its slab.
        let heights = v.map(|p| dot(n, to_f64(p)) - d);
        if heights.iter().all(|&h| h > 2.0 * m) || heights.iter().all(|&h| h < -2.0 * m) {
            return false;
        }
        // Half-spaces a·x ≥ c: the slab's two sides, and one margin inside each edge.
        let mut planes = [([0.0; 3], 0.0); 5];
        planes[0] = (n, d - 2.0 * m);
        planes[1] = (n.map(|c| -c), -d - 2.0 * m);
        for (k, &(e, c)) in self.edges.iter().enumerate() {
            planes[2 + k] = (to_f64(e), c as f64 + m);
        }
        // Nor do most come inside all the edges (neighbours beyond an edge).
        if planes
            .iter()
            .any(|&(a, c)| v.iter().all(|&p| dot(a, to_f64(p)) < c))
        {
            return false;
        }
        // Clipping a triangle by five planes leaves at most eight vertices.
        let mut poly = [[0.0; 3]; 8];
        let mut len = 3;
        for (k, p) in v.iter().enumerate() {
            poly[k] = to_f64(*p);
        }
        for (a, c) in planes {
            let mut out = [[0.0; 3]; 8];
            let mut out_len = 0;
            for k in 0..len {
                let (p, q) = (poly[k], poly[(k + 1) % len]);
                let (gp, gq) = (dot(a, p) - c, dot(a, q) - c);
                if gp >= 0.0 && out_len < 8 {
                    out[out_len] = p;
                    out_len += 1;
                }
                if (gp >= 0.0) != (gq >= 0.0) && out_len < 8 {
                    let s = gp / (gp - gq);
                    out[out_len] = [0, 1, 2].map(|i| p[i] + s * (q[i] - p[i]));
                    out_len += 1;
                }
            }
            (poly, len) = (out, out_len);
            if len == 0 {
                return false;
            }
        }
        true
    }
}

/// The crack faces of a set of triangles and what lies around them.
#[derive(Debug, Clone, Default)]
pub struct Cracks {
    /// Per triangle: its region and range in `packs`; `None` for a triangle without a coincident
    /// face.
    faces: Vec<Option<(Region, u32, u32)>>,
    packs: Vec<Pack>,
}

/// A uniform grid over triangle boxes (cells about twice the typical box), each cell listing the
/// boxes that overlap it; boxes over many cells (walls, a floor) are kept apart and always
/// visited.
struct Grid {
    lo: Vec3A,
    inv_cell: Vec3A,
    dims: [usize; 3],
    /// Cell `c`'s boxes: `items[start[c]..start[c + 1]]`.
    start: Vec<u32>,
    items: Vec<u32>,
    broad: Vec<u32>,
}

impl Grid {
    const MAX_CELLS_PER_BOX: usize = 64;

    fn new(boxes: &[(Vec3A, Vec3A)]) -> Grid {
        let (lo, hi) = boxes.iter().fold(
            (Vec3A::splat(f32::INFINITY), Vec3A::splat(f32::NEG_INFINITY)),
            |(a, b), (l, h)| (a.min(*l), b.max(*h)),
        );
        let mut sizes: Vec<f32> = boxes.iter().map(|(l, h)| (*h - *l).max_element()).collect();
        sizes.sort_unstable_by(f32::total_cmp);
        let typical = sizes.get(sizes.len() / 2).copied().unwrap_or(1.0);
        let extent = (hi - lo).max(Vec3A::splat(1e-6));
        let cell = (2.0 * typical).max(extent.max_element() / 128.0).max(1e-6);
        let dims = (extent / cell)
            .ceil()
            .max(Vec3A::ONE)
            .to_array()
            .map(|d| d as usize);
        let mut grid = Grid {
            lo,
            inv_cell: Vec3A::from_array(dims.map(|d| d as f32)) / extent,
            dims,
            start: vec![0; dims[0] * dims[1] * dims[2] + 1],
            items: Vec::new(),
            broad: Vec::new(),
        };
        // Count, then fill (cells in row order).
        let spans: Vec<Option<([usize; 3], [usize; 3])>> = boxes
            .iter()
            .map(|(l, h)| {
                let (a, b) = grid.span(*l, *h);
                let cells = (0..3).map(|k| b[k] - a[k] + 1).product::<usize>();
                (cells <= Grid::MAX_CELLS_PER_BOX).then_some((a, b))
            })
            .collect();
        for (j, span) in spans.iter().enumerate() {
            match span {
                Some((a, b)) => {
                    let start = &mut grid.start;
                    Grid::cells_of(grid.dims, *a, *b, |c| start[c + 1] += 1);
                }
                None => grid.broad.push(j as u32),
            }
        }
        for c in 1..grid.start.len() {
            grid.start[c] += grid.start[c - 1];
        }
        let mut fill = grid.start.clone();
        grid.items = vec![0; *grid.start.last().unwrap_or(&0) as usize];
        for (j, span) in spans.iter().enumerate() {
            if let Some((a, b)) = span {
                let items = &mut grid.items;
                let fill = &mut fill;
                Grid::cells_of(grid.dims, *a, *b, |c| {
                    items[fill[c] as usize] = j as u32;
                    fill[c] += 1;
                });
            }
        }
        grid
    }

    /// Calls `f` with every cell index of the cell box `a..=b`.
    fn cells_of(dims: [usize; 3], a: [usize; 3], b: [usize; 3], mut f: impl FnMut(usize)) {
        for z in a[2]..=b[2] {
            for y in a[1]..=b[1] {
                for x in a[0]..=b[0] {
                    f((z * dims[1] + y) * dims[0] + x);
                }
            }
        }
    }

    /// Calls `f` with every box that may overlap the box `lo..hi` (some more than once).
    fn visit(&self, lo: Vec3A, hi: Vec3A, mut f: impl FnMut(u32)) {
        let (a, b) = self.span(lo, hi);
        Grid::cells_of(self.dims, a, b, |c| {
            for &j in &self.items[self.start[c] as usize..self.start[c + 1] as usize] {
                f(j);
            }
        });
        for &j in &self.broad {
            f(j);
        }
    }

    /// The cell coordinates of the corners of a box, clamped to the grid.
    fn span(&self, lo: Vec3A, hi: Vec3A) -> ([usize; 3], [usize; 3]) {
        let cell = |p: Vec3A| {
            let c = ((p - self.lo) * self.inv_cell).floor().to_array();
            [0, 1, 2].map(|k| (c[k].max(0.0) as usize).min(self.dims[k] - 1))
        };
        (cell(lo), cell(hi))
    }
}

/// Whether triangles `a` and `b` (of different instances) are coincident: in one plane, facing
/// opposite ways, their boxes overlapping.
fn coincident_pair(
    triangles: &[[Vec3A; 3]],
    boxes: &[(Vec3A, Vec3A)],
    instance: &[u32],
    a: usize,
    b: usize,
    extent: f32,
) -> bool {
    if instance[a] == instance[b] {
        return false;
    }
    let (va, vb) = (&triangles[a], &triangles[b]);
    let na = (va[1] - va[0]).cross(va[2] - va[0]).normalize();
    let nb = (vb[1] - vb[0]).cross(vb[2] - vb[0]).normalize();
    let m = MARGIN * (1.0 + extent);
    let flat = vb.iter().all(|p| na.dot(*p - va[0]).abs() <= m);
    let overlap = !(boxes[b].0.cmpgt(boxes[a].1 + m).any() || boxes[b].1.cmplt(boxes[a].0 - m).any());
    na.dot(nb) < OPPOSITE && flat && overlap
}

impl Cracks {
    /// Finds the crack faces among `triangles` (world space); `instance[i]` owns triangle `i`.
    pub fn build(triangles: &[[Vec3A; 3]], instance: &[u32]) -> Cracks {
        let n = triangles.len();
        let mut cracks = Cracks {
            faces: vec![None; n],
            packs: Vec::new(),
        };
        let boxes: Vec<(Vec3A, Vec3A)> = triangles
            .iter()
            .map(|v| (v[0].min(v[1].min(v[2])), v[0].max(v[1].max(v[2]))))
            .collect();
        let extent = boxes
            .iter()
            .fold(0.0f32, |m, (lo, hi)| m.max(lo.abs().max(hi.abs()).max_element()));
        // Coincident faces lie in one plane with opposite normals: the triangles are sorted by
        // their plane, oriented the same way (largest normal component positive) and rounded
        // coarsely; candidate pairs share a key. (Pairs split by a rounding boundary are missed:
        // those faces are just answered by the full query.)
        let quantum = 16.0 * MARGIN * (1.0 + extent);
        let mut keyed: Vec<([i64; 4], bool, u32)> = Vec::new();
        for (i, v) in triangles.iter().enumerate() {
            let normal = (v[1] - v[0]).cross(v[2] - v[0]).normalize_or_zero();
            if normal == Vec3A::ZERO {
                continue;
            }
            let flip = normal[normal.abs().max_position()] < 0.0;
            let (nc, dc) = if flip {
                (-normal, -normal.dot(v[0]))
            } else {
                (normal, normal.dot(v[0]))
            };
            let key = [
                (nc.x * 64.0).round() as i64,
                (nc.y * 64.0).round() as i64,
                (nc.z * 64.0).round() as i64,
                (dc / quantum).round() as i64,
            ];
            keyed.push((key, flip, i as u32));
        }
        keyed.sort_unstable_by_key(|k| k.0);
        let mut coincident = vec![false; n];
        for group in keyed.chunk_by(|a, b| a.0 == b.0) {
            // The faces on either side of the plane; pairs across it are candidates (a plane
            // tessellated by thousands on both sides is left out rather than paired up).
            let side = |up: bool| -> Vec<u32> { group.iter().filter(|k| k.1 == up).map(|k| k.2).collect() };
            let (ups, downs) = (side(true), side(false));
            if ups.len() * downs.len() > 1 << 20 {
                continue;
            }
            for &a in &ups {
                for &b in &downs {
                    if coincident_pair(triangles, &boxes, instance, a as usize, b as usize, extent) {
                        coincident[a as usize] = true;
                        coincident[b as usize] = true;
                    }
                }
            }
        }
        // The lists: every triangle near the region of each crack face, the candidates taken
        // from a grid of their boxes.
        let grid = Grid::new(&boxes);
        let mut seen = vec![u32::MAX; n];
        // A bound on the work, a few hundred candidates per triangle: in a mesh of long slivers
        // every box overlaps hundreds of others, and the faces left when it runs out are simply
        // answered by the full query.
        let mut budget = 256 * n + 100_000;
        for i in (0..n).filter(|&i| coincident[i]) {
            if budget == 0 {
                break;
            }
            let v = triangles[i];
            let normal = (v[1] - v[0]).cross(v[2] - v[0]).normalize();
            let margin = MARGIN * (1.0 + boxes[i].0.abs().max(boxes[i].1.abs()).max_element());
            let edges = [0, 1, 2].map(|k| {
                let (a, b) = (v[k], v[(k + 1) % 3]);
                let inward = normal.cross(b - a).normalize();
                (inward, inward.dot(a))
            });
            let region = Region {
                n: normal,
                d: normal.dot(v[0]),
                edges,
                margin,
            };
            let grow = Vec3A::splat(2.0 * margin);
            let (lo, hi) = (boxes[i].0 - grow, boxes[i].1 + grow);
            let mut list = vec![i as u32];
            seen[i] = i as u32;
            grid.visit(lo, hi, |j| {
                budget = budget.saturating_sub(1);
                if std::mem::replace(&mut seen[j as usize], i as u32) == i as u32 {
                    return;
                }
                let (l, h) = boxes[j as usize];
                if !(l.cmpgt(hi).any() || h.cmplt(lo).any()) && region.near(&triangles[j as usize]) {
                    list.push(j);
                }
            });
            list.sort_unstable();
            let start = cracks.packs.len() as u32;
            for chunk in list.chunks(LANES) {
                let tris: Vec<[Vec3A; 3]> = chunk.iter().map(|&j| triangles[j as usize]).collect();
                let mut source = [0; LANES];
                source[..chunk.len()].copy_from_slice(chunk);
                let mut hit_triangles = [HitTriangle::new([Vec3A::ZERO; 3]); LANES];
                for (h, &v) in hit_triangles.iter_mut().zip(&tris) {
                    *h = HitTriangle::new(v);
                }
                cracks.packs.push(Pack {
                    triangles: Triangle8::new(&tris),
                    source,
                    hit_triangles,
                    lanes: (1 << chunk.len()) - 1,
                });
            }
            cracks.faces[i] = Some((region, start, cracks.packs.len() as u32));
        }
        cracks
    }

    /// The closest hit of `origin + t·dir` with `t` in `(0, t_max)` among all triangles, leaving
    /// out those `ignore(triangle, t)` names, when it can be told from the triangles around crack
    /// face `face` alone; `None` when it cannot (no crack face, the ray starts or ends outside
    /// the face's region, no hit there, or a near-tie).
    pub fn closest(
        &self,
        face: u32,
        origin: Vec3A,
        dir: Vec3A,
        t_max: f32,
        ignore: impl Fn(u32, f32) -> bool,
    ) -> Option<BlasHit> {
        let &(region, start, end) = self.faces.get(face as usize)?.as_ref()?;
        if !region.contains(origin) {
            return None;
        }
        let ray = WatertightRay::with_recip(origin, dir, dir.recip());
        let mut best = None;
        // The second closest distance, for the tie check.
        let mut runner_up = f32::INFINITY;
        for pack in &self.packs[start as usize..end as usize] {
            let hits = ray.intersect8(&pack.triangles, pack.lanes, t_max);
            let mut mask = hits.mask;
            while mask != 0 {
                let lane = mask.trailing_zeros() as usize & (LANES - 1);
                mask &= mask - 1;
                let t = hits.t(lane);
                if ignore(pack.source[lane], t) {
                    continue;
                }
                match best {
                    Some((_, bt)) if t >= bt => runner_up = runner_up.min(t),
                    _ => {
                        if let Some((_, bt)) = best {
                            runner_up = runner_up.min(bt);
                        }
                        best = Some((pack.hit_triangles[lane].hit(hits.get(lane), pack.source[lane]), t));
                    }
                }
            }
        }
        let (hit, t) = best?;
        // A traversal breaks (near-)ties by the order it meets the leaves: leave those to it.
        if runner_up <= t * (1.0 + 1e-5) || !region.contains(origin + t * dir) {
            return None;
        }
        Some(hit)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::accel::{Accel, Hit, Shape, Skip, blas::Blas, test_util::random_point};
    use crate::render::ray::{BEHIND, offset_behind_cos};
    use glam::Affine3A;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Two pyramids on one tilted quad, apexes on either side: a crack whose two faces are
    /// triangulated along different diagonals. Both are static (one merged BLAS).
    fn cracked_pair() -> (Accel, [Vec3A; 4], [Vec3A; 2]) {
        let centre = Vec3A::new(1.3, -0.7, 2.1);
        let (u, v) = (Vec3A::new(0.8, 0.1, 0.3), Vec3A::new(-0.2, 0.7, 0.25));
        let quad = [centre - u - v, centre + u - v, centre + u + v, centre - u + v];
        let normal = u.cross(v).normalize();
        let apex = [centre + 0.6 * normal + 0.1 * u, centre - 0.5 * normal - 0.2 * v];
        // Faces wound outwards: piece 0's base faces −normal, piece 1's +normal.
        let q = quad;
        let a = vec![
            [q[0], q[2], q[1]],
            [q[0], q[3], q[2]],
            [q[0], q[1], apex[0]],
            [q[1], q[2], apex[0]],
            [q[2], q[3], apex[0]],
            [q[3], q[0], apex[0]],
        ];
        let b = vec![
            [q[0], q[1], q[3]],
            [q[1], q[2], q[3]],
            [q[1], q[0], apex[1]],
            [q[2], q[1], apex[1]],
            [q[3], q[2], apex[1]],
            [q[0], q[3], apex[1]],
        ];
        let blases = vec![Blas::from_triangles(a).unwrap(), Blas::from_triangles(b).unwrap()];
        let shapes = (0..2)
            .map(|i| Shape::Mesh {
                blas: i,
                to_world: Affine3A::IDENTITY,
            })
            .collect();
        (Accel::new(blases, shapes), quad, apex)
    }

    fn same(a: Option<Hit>, b: Option<Hit>) -> bool {
        match (a, b) {
            (None, None) => true,
            (Some(a), Some(b)) => {
                a.t.to_bits() == b.t.to_bits()
                    && a.p.to_array().map(f32::to_bits) == b.p.to_array().map(f32::to_bits)
                    && a.instance == b.instance
                    && a.triangle == b.triangle
            }
            _ => false,
        }
    }

    /// From inside either piece towards the crack: the queries the integrator makes there (the
    /// re-query for the face left before the one entered; the ray crossing into the gap) answer
    /// exactly as the full query does, and mostly without it.
    #[test]
    fn crack_queries_match_the_full_query() {
        let (accel, quad, apex) = cracked_pair();
        let statics = accel.statics.as_ref().unwrap();
        assert_eq!(statics.cracks.faces.iter().flatten().count(), 4);
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        let (mut asked, mut shortcut) = (0, 0);
        for k in 0..4000 {
            let piece = k % 2;
            // A point inside the pyramid, and one on the quad.
            let (s, t) = (rng.random_range(0.02..0.98f32), rng.random_range(0.02..0.98f32));
            let on_quad =
                (quad[0] * (1.0 - s) + quad[1] * s) * (1.0 - t) + (quad[3] * (1.0 - s) + quad[2] * s) * t;
            let inside =
                on_quad.lerp(apex[piece], rng.random_range(0.1..0.9)) + 0.01 * random_point(&mut rng, 1.0);
            let dir = (on_quad - inside).normalize();
            let Some(hit) = accel.intersect(inside, dir, f32::INFINITY, &Skip::NONE) else {
                continue;
            };
            // The re-query around the hit, leaving out the piece hit.
            let margin = hit.t * 1e-5 + 4.0 * hit.n.abs().dot(hit.p_error) / dir.dot(hit.n).abs().max(1e-6);
            let start = (hit.t - 4.0 * margin).max(0.0);
            let local = Skip::NONE.with(hit.instance, f32::INFINITY);
            let o = inside + start * dir;
            let t_max = hit.t + margin - start;
            asked += 1;
            shortcut += accel
                .crack_hit((hit.instance, hit.triangle), o, dir, t_max, &local)
                .is_some() as u32;
            assert!(same(
                accel.intersect_near((hit.instance, hit.triangle), o, dir, t_max, &local),
                accel.intersect(o, dir, t_max, &local)
            ));
            // Crossing the hit surface (either way), starting just behind it.
            for w in [dir, dir - 2.0 * dir.dot(hit.n) * hit.n] {
                let (o, t) = offset_behind_cos(hit.p, hit.p_error, hit.n, w.dot(hit.n), BEHIND);
                let skip = Skip::NONE.with(hit.instance, t);
                asked += 1;
                shortcut += accel
                    .crack_hit((hit.instance, hit.triangle), o, w, f32::INFINITY, &skip)
                    .is_some() as u32;
                assert!(same(
                    accel.intersect_near((hit.instance, hit.triangle), o, w, f32::INFINITY, &skip),
                    accel.intersect(o, w, f32::INFINITY, &skip)
                ));
            }
        }
        // Most crossings are well inside a face (the rest go to the full query).
        assert!(shortcut * 10 > asked * 6, "{shortcut} of {asked}");
    }

    /// Coincident faces of two instances are cracks; of one instance, or facing the same way, or
    /// a little apart, they are not.
    #[test]
    fn only_coincident_faces_of_two_instances_are_cracks() {
        let t = [Vec3A::ZERO, Vec3A::X, Vec3A::Y];
        let flipped = [t[0], t[2], t[1]];
        let cracks = |tris: &[[Vec3A; 3]], instance: &[u32]| {
            Cracks::build(tris, instance).faces.iter().flatten().count()
        };
        assert_eq!(cracks(&[t, flipped], &[0, 1]), 2);
        assert_eq!(cracks(&[t, flipped], &[0, 0]), 0);
        assert_eq!(cracks(&[t, t], &[0, 1]), 0);
        assert_eq!(cracks(&[t, flipped.map(|p| p + 0.01 * Vec3A::Z)], &[0, 1]), 0);
    }
}
