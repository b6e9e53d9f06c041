//! Contact between two convex polyhedra by the separating-axis test (SAT), and the contact
//! points of the features it finds (Gregorius, "The Separating Axis Test between Convex
//! Polyhedra", GDC 2013; the clipping of Box2D and Bullet).
//!
//! **Axes.** Two convex polyhedra A and B are apart along a unit direction n by
//! `sep(n) = min_B n·x − max_A n·x`, the gap between their projections on n (negative: the
//! projections overlap). `max_n sep(n)` is the signed distance of the pair (the distance when
//! they are apart, minus the penetration depth when they overlap), attained at the point of the
//! Minkowski difference A − B nearest the origin. For overlapping polyhedra that point lies on a
//! face of A − B, and the faces of A − B have the normals of A's faces, of B's faces, and of
//! some edge pairs (one of A, one of B): so the largest `sep` over those axes is the exact
//! penetration depth. For polyhedra apart, it is the distance when the nearest features are a
//! face and a vertex or two edges, and a lower bound (the gap along a face or edge axis) when
//! they are two vertices or a vertex and an edge.
//!
//! **Gauss map pruning.** An edge pair gives a face of A − B only when the arcs of the two edges
//! on the unit sphere cross: the edge of A between faces of normals a and b maps to the great
//! arc from a to b, the edge of B between faces of normals c and d to the arc from −c to −d
//! (B is negated in A − B). The arcs cross when each one's end points are on opposite sides of
//! the other's great circle and both lie on the same hemisphere; three sign tests of dot
//! products. The other edge pairs' cross products are not normals of A − B and are skipped:
//! about 98 in 100 for the pairs of Voronoi cells of the 1,000-piece benchmark. Edges farther
//! from the other polyhedron than the overlap along the best face axis (or the prediction
//! distance) cannot give a better axis and are skipped before that. The axis that last
//! separated a pair beyond the prediction distance is tried first at the next update: it most
//! often still does, and then nothing else is computed.
//!
//! **Two implementations** ([`NarrowPhase`]), with the same axes and points to the bit: the plain
//! one scans every vertex of the other polyhedron for each face and every edge of B for each
//! edge of A; the fast one passes over a face that one vertex shows no better than the best
//! face so far, or than the last update's best face (computed first), and over the edge pairs
//! whose great circles fail the first sign test, found as a whole by bit operations (see
//! `sat` and `edge_axes_fast`).
//!
//! **Contact points.** If the best axis is a face normal (the reference face), the other
//! polyhedron's face most anti-parallel to it (the incident face, among those around its
//! deepest vertex) is clipped against the side planes of the reference face (Sutherland–
//! Hodgman: the planes through the reference face's edges, perpendicular to it): the clipped
//! polygon is the incident face's part over the reference face, and each of its corners within
//! the prediction distance of the reference plane is a contact point, at its height above the
//! plane. The faces are whole polygons (coplanar triangles of the hull merged), so the contact
//! area of two coincident faces is the whole face. A polygon of more than four corners is
//! reduced to four: the deepest, the farthest from it, and the two that span the most area.
//! Face axes are preferred to edge axes, and A's faces to B's, unless the other is deeper by
//! more than a tolerance, so that the choice does not flicker between equally good axes. If the
//! best axis is an edge pair, the contact point is the pair of closest points of the two edges.
//! If nothing of the incident face lies over the reference face (the faces meet at their rims,
//! pieces apart corner to corner), the point is the nearest points of the two faces.
//! The points of the best axis of the other kind (the best face's clipped polygon, or the best
//! edge pair's closest points) within the prediction distance and no deeper than the pair's
//! penetration (for a pair that touches, only those clearly apart) are added as well: a spinning piece that touches at an edge or a corner meets
//! the features beside it within the step, and a piece resting on an edge pair's single point
//! would topple. Each point carries its own normal (that of the axis that made it).
//!
//! **Feature ids.** Each point is named by the features that made it (the reference face and
//! the incident vertex, or the incident edge and the reference face's side it crossed, or two
//! sides: a corner of the reference face; or the two edges), so that the impulses a point
//! carries from step to step (warm starting) follow it while the same features touch.

use glam::{DMat3, DVec3};
use parry3d_f64::math::Vector;

/// Coplanar triangles of the hull within this distance (relative to the hull's radius) of one
/// plane are merged into one face.
const COPLANAR: f64 = 1e-6;
/// A face axis is kept over an edge axis unless the edge axis separates more by this much
/// (relative to the smaller radius), and A's face over B's likewise.
const EDGE_BIAS: f64 = 1e-4;
const FACE_BIAS: f64 = 1e-5;
/// The points of the second-best axis are kept when apart by more than this (relative to the
/// smaller radius), or, if the pair overlaps by more than this, when no deeper than the overlap
/// by more than this. Touching ones (at coincident crack faces many are at zero, ± rounding)
/// would come and go with the last bits of the poses.
const SECONDARY_GAP: f64 = 1e-4;
/// Points on the side plane of a reference face within this distance (relative to the smaller
/// radius) are inside it; points this close to each other are one.
const ON_PLANE: f64 = 1e-9;

/// A convex polyhedron in its own frame: vertices, faces (planar polygons, their corners in a
/// counter-clockwise loop seen from outside) and edges (each between two faces).
#[derive(Debug, Clone)]
pub struct Polytope {
    vertices: Vec<DVec3>,
    faces: Vec<Face>,
    /// The corners of every face, face after face.
    loops: Vec<u32>,
    edges: Vec<Edge>,
    /// The faces around each vertex: `vertex_faces[around[v]..around[v + 1]]`.
    around: Vec<u32>,
    vertex_faces: Vec<u32>,
    radius: f64,
}

#[derive(Debug, Clone, Copy)]
struct Face {
    normal: DVec3,
    /// The polyhedron's extent along the normal: `max n·x` over its vertices.
    offset: f64,
    /// Its corners: `loops[start..start + len]`.
    start: u32,
    len: u32,
}

#[derive(Debug, Clone, Copy)]
struct Edge {
    vertices: [u32; 2],
    faces: [u32; 2],
    /// The edge's direction, `normalize(n0 × n1)` of its faces' normals: the normal of the
    /// great circle of its arc on the Gauss map.
    dir: DVec3,
    /// Its middle and half its length (a sphere holding it).
    middle: DVec3,
    half: f64,
}

impl Polytope {
    /// The convex hull of `points`, or `None` if they span no volume.
    pub fn from_points(points: &[DVec3]) -> Option<Polytope> {
        let input: Vec<Vector> = points.iter().map(|p| Vector::new(p.x, p.y, p.z)).collect();
        let (vertices, triangles) = parry3d_f64::transformation::try_convex_hull(&input).ok()?;
        let vertices: Vec<DVec3> = vertices.iter().map(|v| DVec3::new(v.x, v.y, v.z)).collect();
        Polytope::from_triangles(vertices, &triangles)
    }

    /// The polyhedron of a closed convex triangle mesh (outward, counter-clockwise triangles):
    /// the triangles within [`COPLANAR`] of one plane are merged into one face.
    fn from_triangles(vertices: Vec<DVec3>, triangles: &[[u32; 3]]) -> Option<Polytope> {
        if triangles.len() < 4 {
            return None;
        }
        let radius = vertices.iter().map(|v| v.length()).fold(0.0, f64::max);
        let tol = COPLANAR * radius;
        // The triangle across each directed edge (a, b): the one holding (b, a).
        let mut across = std::collections::HashMap::with_capacity(3 * triangles.len());
        for (t, tri) in triangles.iter().enumerate() {
            for k in 0..3 {
                across.insert((tri[k], tri[(k + 1) % 3]), t as u32);
            }
        }
        let corner = |t: usize, k: usize| vertices[triangles[t][k] as usize];
        let area = |t: usize| (corner(t, 1) - corner(t, 0)).cross(corner(t, 2) - corner(t, 0));
        // Grow faces from the largest triangles: a neighbour joins while its corners are within
        // `tol` of the seed's plane.
        let mut order: Vec<usize> = (0..triangles.len()).collect();
        order.sort_by(|&s, &t| area(t).length_squared().total_cmp(&area(s).length_squared()));
        let degenerate = |t: usize| area(t).length() <= (1e-12 * radius).powi(2);
        let mut face_of = vec![u32::MAX; triangles.len()];
        let mut groups: Vec<Vec<usize>> = Vec::new();
        for &seed in &order {
            if face_of[seed] != u32::MAX {
                continue;
            }
            if degenerate(seed) {
                // A sliver none of whose neighbours took it: a face of its own, no axis.
                face_of[seed] = groups.len() as u32;
                groups.push(vec![seed]);
                continue;
            }
            let n = area(seed).normalize_or_zero();
            let d = n.dot(corner(seed, 0));
            let id = groups.len() as u32;
            let mut group = vec![seed];
            face_of[seed] = id;
            let mut next = 0;
            while next < group.len() {
                let t = group[next];
                next += 1;
                for k in 0..3 {
                    let (a, b) = (triangles[t][k], triangles[t][(k + 1) % 3]);
                    let Some(&u) = across.get(&(b, a)) else {
                        return None; // not closed
                    };
                    let u = u as usize;
                    let flat = (0..3).all(|m| (n.dot(corner(u, m)) - d).abs() <= tol);
                    if face_of[u] == u32::MAX && flat && (degenerate(u) || area(u).dot(n) > 0.0) {
                        face_of[u] = id;
                        group.push(u);
                    }
                }
            }
            groups.push(group);
        }
        // Each face's boundary: the directed edges of its triangles whose twin is in another
        // face, chained into one loop. A face whose boundary is not one loop is split back
        // into its triangles.
        let mut loops_of: Vec<Vec<u32>> = Vec::new();
        let mut tri_face = vec![0u32; triangles.len()];
        for group in &groups {
            match boundary_loop(group, triangles, &face_of, &across) {
                Some(lp) => {
                    for &t in group {
                        tri_face[t] = loops_of.len() as u32;
                    }
                    loops_of.push(lp);
                }
                None => {
                    for &t in group {
                        tri_face[t] = loops_of.len() as u32;
                        loops_of.push(triangles[t].to_vec());
                    }
                }
            }
        }
        // Faces: the normal of the loop's vector area (Newell), the extent along it.
        let mut faces = Vec::with_capacity(loops_of.len());
        let mut loops = Vec::new();
        for lp in &loops_of {
            let mut vector_area = DVec3::ZERO;
            for k in 0..lp.len() {
                let (p, q) = (
                    vertices[lp[k] as usize],
                    vertices[lp[(k + 1) % lp.len()] as usize],
                );
                vector_area += p.cross(q);
            }
            let normal = vector_area.normalize_or_zero();
            // A face of no area gives no axis: its extent is infinite, its separation −∞.
            let offset = if normal == DVec3::ZERO {
                f64::INFINITY
            } else {
                vertices
                    .iter()
                    .map(|v| normal.dot(*v))
                    .fold(f64::NEG_INFINITY, f64::max)
            };
            faces.push(Face {
                normal,
                offset,
                start: loops.len() as u32,
                len: lp.len() as u32,
            });
            loops.extend_from_slice(lp);
        }
        // Edges: along each face's loop, the runs of sides shared with one neighbouring face
        // (a run of several sides: corners left on a straight edge by the merging) are one edge,
        // kept once (from the face of the smaller index).
        let mut edges = Vec::new();
        for (f, lp) in loops_of.iter().enumerate() {
            let m = lp.len();
            let neighbour = |k: usize| {
                let t = across[&(lp[(k + 1) % m], lp[k])];
                tri_face[t as usize]
            };
            // Start the walk where the neighbour changes, so that no run wraps around.
            let Some(first) = (0..m).find(|&k| neighbour(k) != neighbour((k + m - 1) % m)) else {
                return None; // a face with a single neighbour
            };
            let mut k = 0;
            while k < m {
                let s = (first + k) % m;
                let g = neighbour(s);
                let mut len = 1;
                while len < m && neighbour((s + len) % m) == g {
                    len += 1;
                }
                if (f as u32) < g {
                    let (a, b) = (lp[s], lp[(s + len) % m]);
                    let (n0, n1) = (faces[f].normal, faces[g as usize].normal);
                    let dir = n0
                        .cross(n1)
                        .try_normalize()
                        .unwrap_or_else(|| (vertices[b as usize] - vertices[a as usize]).normalize_or_zero());
                    let (p, q) = (vertices[a as usize], vertices[b as usize]);
                    edges.push(Edge {
                        vertices: [a, b],
                        faces: [f as u32, g],
                        dir,
                        middle: 0.5 * (p + q),
                        half: 0.5 * (q - p).length(),
                    });
                }
                k += len;
            }
        }
        // The faces around each vertex.
        let mut count = vec![0u32; vertices.len() + 1];
        for &v in &loops {
            count[v as usize + 1] += 1;
        }
        for v in 0..vertices.len() {
            count[v + 1] += count[v];
        }
        let around = count.clone();
        let mut vertex_faces = vec![0u32; loops.len()];
        for (f, face) in faces.iter().enumerate() {
            for &v in &loops[face.start as usize..(face.start + face.len) as usize] {
                vertex_faces[count[v as usize] as usize] = f as u32;
                count[v as usize] += 1;
            }
        }
        Some(Polytope {
            vertices,
            faces,
            loops,
            edges,
            around,
            vertex_faces,
            radius,
        })
    }

    /// The vertices (own frame).
    pub fn vertices(&self) -> &[DVec3] {
        &self.vertices
    }

    /// The faces: outward unit normal and corners (counter-clockwise seen from outside).
    pub fn faces(&self) -> impl Iterator<Item = (DVec3, Vec<DVec3>)> + '_ {
        self.faces.iter().map(|f| {
            (
                f.normal,
                self.corners(f).map(|v| self.vertices[v as usize]).collect(),
            )
        })
    }

    /// How many edges (one per pair of adjacent faces).
    pub fn edge_count(&self) -> usize {
        self.edges.len()
    }

    /// The largest distance of a vertex from the frame's origin.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    fn corners(&self, f: &Face) -> impl Iterator<Item = u32> + '_ {
        self.loops[f.start as usize..(f.start + f.len) as usize]
            .iter()
            .copied()
    }

    fn faces_around(&self, v: u32) -> &[u32] {
        &self.vertex_faces[self.around[v as usize] as usize..self.around[v as usize + 1] as usize]
    }
}

/// The boundary of the triangles `group` (all in one face) as one loop of vertices, or `None`
/// if it is not one simple loop.
fn boundary_loop(
    group: &[usize],
    triangles: &[[u32; 3]],
    face_of: &[u32],
    across: &std::collections::HashMap<(u32, u32), u32>,
) -> Option<Vec<u32>> {
    let face = face_of[group[0]];
    let mut next = std::collections::HashMap::new();
    for &t in group {
        for k in 0..3 {
            let (a, b) = (triangles[t][k], triangles[t][(k + 1) % 3]);
            if face_of[across[&(b, a)] as usize] != face && next.insert(a, b).is_some() {
                return None; // two boundary edges leave a: a pinched face
            }
        }
    }
    let &start = next.keys().min()?;
    let mut lp = vec![start];
    let mut v = next[&start];
    while v != start {
        if lp.len() > next.len() {
            return None;
        }
        lp.push(v);
        v = *next.get(&v)?;
    }
    (lp.len() == next.len() && lp.len() >= 3).then_some(lp)
}

/// The smallest `n·x` over `points`.
fn lowest(n: DVec3, points: &[DVec3]) -> f64 {
    points.iter().map(|v| n.dot(*v)).fold(f64::INFINITY, f64::min)
}

/// A rigid motion: `x ↦ rot·x + pos` (from B's frame to A's).
#[derive(Debug, Clone, Copy)]
pub struct Motion {
    pub rot: DMat3,
    pub pos: DVec3,
}

impl Motion {
    /// B's frame to A's, from the two frames' poses in the world (rotation, origin).
    pub fn between(a: (DMat3, DVec3), b: (DMat3, DVec3)) -> Motion {
        let ra_t = a.0.transpose();
        Motion {
            rot: ra_t * b.0,
            pos: ra_t * (b.1 - a.1),
        }
    }

    fn inverse_point(&self, x: DVec3) -> DVec3 {
        self.rot.transpose() * (x - self.pos)
    }
}

/// The axis the separating-axis test found: the signed distance of the pair along it (negative:
/// penetration), the axis (unit, A's frame, from A to B) and the features whose normal it is.
#[derive(Debug, Clone, Copy)]
pub struct Separation {
    pub distance: f64,
    pub axis: DVec3,
    pub feature: Feature,
}

/// What gives a separating axis.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Feature {
    /// A face of A (its normal).
    FaceA(u32),
    /// A face of B (minus its normal).
    FaceB(u32),
    /// An edge of A and an edge of B (their cross product).
    Edges(u32, u32),
}

const NONE: Separation = Separation {
    distance: f64::NEG_INFINITY,
    axis: DVec3::Z,
    feature: Feature::FaceA(0),
};

/// Buffers reused from call to call.
#[derive(Debug, Clone, Default)]
pub struct Scratch {
    /// B's vertices and face normals in A's frame.
    vb: Vec<DVec3>,
    nb: Vec<DVec3>,
    eb: Vec<DVec3>,
    /// Per face of B: its normal's dot product with the current edge of A.
    side: Vec<f64>,
    /// Per edge of B: which of A's faces have a normal on the positive side of its great circle.
    above_b: Vec<u64>,
    /// The edges of B near A, and their directions in A's frame.
    near_b: Vec<u32>,
    /// Per face of A: which of the near edges of B have it on the positive side of their great
    /// circle (`above_b` transposed).
    columns: Vec<u64>,
    polygon: Vec<Corner>,
    clipped: Vec<Corner>,
    reference: Vec<(DVec3, u32)>,
    /// The clipped polygon's corners within reach: position, depth, id.
    kept: Vec<(DVec3, f64, [u32; 4])>,
}

/// The best axis of each kind: A's faces, B's faces, the edge pairs.
#[derive(Debug, Clone, Copy)]
struct Best {
    face_a: Separation,
    face_b: Separation,
    edges: Separation,
}

impl Best {
    fn overall(&self) -> Separation {
        [self.face_b, self.edges]
            .into_iter()
            .fold(self.face_a, |b, s| if s.distance > b.distance { s } else { b })
    }
}

/// The separating-axis test of `a` and `b` (B placed in A's frame by `m`): the axis of the
/// largest separation, which is the signed distance of the pair when they overlap (see the
/// module's notes for pairs apart).
pub fn separation(a: &Polytope, b: &Polytope, m: &Motion, scratch: &mut Scratch) -> Separation {
    sat(a, b, m, f64::INFINITY, scratch, [None; 2], false).overall()
}

/// [`separation`] by the plain test (see [`NarrowPhase`]).
pub fn separation_reference(a: &Polytope, b: &Polytope, m: &Motion, scratch: &mut Scratch) -> Separation {
    sat_reference(a, b, m, f64::INFINITY, scratch).overall()
}

/// B's vertices and face normals in A's frame, into `s.vb` and `s.nb`.
fn place(b: &Polytope, m: &Motion, s: &mut Scratch) {
    s.vb.clear();
    s.vb.extend(b.vertices.iter().map(|&v| m.rot * v + m.pos));
    s.nb.clear();
    s.nb.extend(b.faces.iter().map(|f| m.rot * f.normal));
}

/// Which implementation of the separating-axis test the narrow phase uses: the plain one (every
/// face's support found by a scan of the other polyhedron's vertices, and a pair without contact
/// points forgotten from one step to the next), or the fast one, which finds the same axes (the
/// same bits) and skips work whose outcome is known (see `sat` and the narrow phase's pairs).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum NarrowPhase {
    Reference,
    #[default]
    Fast,
}

/// The test itself, stopping early (with the separating axis) once an axis separates by more
/// than `limit`. Fills `scratch.vb` and `scratch.nb`.
///
/// The face axes, the plain way: each face's separation is the other polyhedron's lowest vertex
/// over its plane, a scan of all its vertices.
fn sat_reference(a: &Polytope, b: &Polytope, m: &Motion, limit: f64, s: &mut Scratch) -> Best {
    place(b, m, s);
    let mut best = Best {
        face_a: NONE,
        face_b: NONE,
        edges: NONE,
    };
    // A's faces: B's lowest vertex over the face's plane.
    for (i, f) in a.faces.iter().enumerate() {
        let sep = lowest(f.normal, &s.vb) - f.offset;
        if sep > best.face_a.distance {
            best.face_a = Separation {
                distance: sep,
                axis: f.normal,
                feature: Feature::FaceA(i as u32),
            };
            if sep > limit {
                return best;
            }
        }
    }
    // B's faces: A's lowest vertex over the face's plane (A's frame: the offset moves by pos).
    for (i, (f, &n)) in b.faces.iter().zip(&s.nb).enumerate() {
        let sep = lowest(n, &a.vertices) - (f.offset + n.dot(m.pos));
        if sep > best.face_b.distance {
            best.face_b = Separation {
                distance: sep,
                axis: -n,
                feature: Feature::FaceB(i as u32),
            };
            if sep > limit {
                return best;
            }
        }
    }
    edge_axes(a, b, m, limit, s, best)
}

/// The test as [`sat_reference`] makes it, with the same result to the bit, skipping the scans
/// whose outcome is known. A face's separation `min_v n·v − offset` is at most `n·v − offset`
/// for any one vertex v (rounding keeps the order: the same products, and a subtraction is
/// monotone), so one vertex low enough shows that the face cannot be the best: it is not if that
/// bound is at most the best separation so far, nor if it is below the separation `t` of a face
/// known to be no better than the best (the last update's best face, `hint`) and at most
/// `limit` (no early stop skipped). The vertex tried is the one nearest the other polyhedron's
/// origin: inside it or near, it lies under almost all of the other's face planes. The faces not
/// shown worse are scanned as in the plain test, in the same order; the first of the largest
/// separation wins, and the first beyond `limit` stops the test, as there.
fn sat(
    a: &Polytope,
    b: &Polytope,
    m: &Motion,
    limit: f64,
    s: &mut Scratch,
    hint: [Option<u32>; 2],
    placed: bool,
) -> Best {
    if !placed {
        place(b, m, s);
    }
    let mut best = Best {
        face_a: NONE,
        face_b: NONE,
        edges: NONE,
    };
    let nearest = |points: &[DVec3], origin: DVec3| {
        let mut k = 0;
        let mut d = f64::INFINITY;
        for (i, p) in points.iter().enumerate() {
            let e = (*p - origin).length_squared();
            if e < d {
                (k, d) = (i, e);
            }
        }
        points[k]
    };
    // A's faces: B's lowest vertex over the face's plane.
    let probe = nearest(&s.vb, DVec3::ZERO);
    let known = hint[0].filter(|&k| (k as usize) < a.faces.len());
    let t = known.map_or(f64::NEG_INFINITY, |k| {
        let f = &a.faces[k as usize];
        lowest(f.normal, &s.vb) - f.offset
    });
    for (i, f) in a.faces.iter().enumerate() {
        let sep = if known == Some(i as u32) {
            t
        } else {
            let bound = f.normal.dot(probe) - f.offset;
            if bound <= best.face_a.distance || (bound < t && bound <= limit) {
                continue;
            }
            lowest(f.normal, &s.vb) - f.offset
        };
        if sep > best.face_a.distance {
            best.face_a = Separation {
                distance: sep,
                axis: f.normal,
                feature: Feature::FaceA(i as u32),
            };
            if sep > limit {
                return best;
            }
        }
    }
    // B's faces: A's lowest vertex over the face's plane (A's frame: the offset moves by pos).
    let probe = nearest(&a.vertices, m.pos);
    let known = hint[1].filter(|&k| (k as usize) < b.faces.len());
    let t = known.map_or(f64::NEG_INFINITY, |k| {
        let (f, n) = (&b.faces[k as usize], s.nb[k as usize]);
        lowest(n, &a.vertices) - (f.offset + n.dot(m.pos))
    });
    for (i, (f, &n)) in b.faces.iter().zip(&s.nb).enumerate() {
        let sep = if known == Some(i as u32) {
            t
        } else {
            let offset = f.offset + n.dot(m.pos);
            let bound = n.dot(probe) - offset;
            if bound <= best.face_b.distance || (bound < t && bound <= limit) {
                continue;
            }
            lowest(n, &a.vertices) - offset
        };
        if sep > best.face_b.distance {
            best.face_b = Separation {
                distance: sep,
                axis: -n,
                feature: Feature::FaceB(i as u32),
            };
            if sep > limit {
                return best;
            }
        }
    }
    edge_axes_fast(a, b, m, limit, s, best)
}

/// The edge pairs' axes after the faces' (`best`), as [`sat_reference`] finds them.
fn edge_axes(a: &Polytope, b: &Polytope, m: &Motion, limit: f64, s: &mut Scratch, mut best: Best) -> Best {
    // Edge pairs whose arcs cross on the Gauss map. For A's edge between faces of normals a
    // and b (arc from a to b, on the great circle of normal u ∝ a × b) and B's edge between
    // faces of normals c and d (arc from −c to −d, great circle of normal v ∝ c × d): the
    // great circles meet at ±u × v, and the arcs cross there when −c and −d are on opposite
    // sides of u's circle, a and b on opposite sides of v's, and (−c)·u has the sign of b·v
    // (the crossing point is on both arcs, not on one arc and the other's antipodal arc).
    // Gregorius writes the test with b × a and d × c: both signs flip, the product keeps.
    // Only edges near the other polyhedron can make the best edge axis: overlapping, the two
    // edges of a face of A − B nearest the origin are as far apart as the axis's overlap, less
    // than the best face's; apart, within reach. An edge whose sphere is farther than that from
    // the sphere about the other polyhedron's origin is skipped. (With no limit, none is.)
    let faces_best = best.face_a.distance.max(best.face_b.distance);
    let near = (-faces_best).max(limit) * (1.0 + 1e-9) + ON_PLANE * a.radius.min(b.radius);
    s.near_b.clear();
    s.near_b.extend((0..b.edges.len() as u32).filter(|&j| {
        let e = &b.edges[j as usize];
        (m.rot * e.middle + m.pos).length() - e.half - a.radius <= near
    }));
    s.eb.clear();
    s.eb.extend(s.near_b.iter().map(|&j| m.rot * b.edges[j as usize].dir));
    // The sign tests as bits, when each polyhedron has at most 64 faces: for every edge of A,
    // which of B's faces have a normal on the positive side of its great circle (`above_a`),
    // and for every edge of B, which of A's faces (`above_b`). An edge pair passes when B's
    // edge's faces differ in A's edge's bits, A's edge's faces differ in B's edge's bits, and
    // the third sign test agrees; the few pairs that pass are checked again in floating point
    // (a sign that is exactly zero fails there).
    let bits = a.faces.len() <= 64 && b.faces.len() <= 64;
    if bits {
        s.above_b.clear();
        s.above_b.extend(s.eb.iter().map(|&v| {
            a.faces.iter().enumerate().fold(0u64, |m, (f, face)| {
                m | (u64::from(face.normal.dot(v) > 0.0) << f)
            })
        }));
    }
    for (i, ea) in a.edges.iter().enumerate() {
        if (ea.middle - m.pos).length() - ea.half - b.radius > near {
            continue;
        }
        let u = ea.dir;
        s.side.clear();
        s.side.extend(s.nb.iter().map(|n| n.dot(u)));
        let (fa, fb) = (ea.faces[0], ea.faces[1]);
        let edge = EdgeOfA {
            i: i as u32,
            u,
            na: a.faces[fa as usize].normal,
            nb: a.faces[fb as usize].normal,
            pa: a.vertices[ea.vertices[0] as usize],
            va: &a.vertices,
            vb: &s.vb,
            radius: a.radius.min(b.radius),
        };
        let above_a = if bits {
            s.side
                .iter()
                .enumerate()
                .fold(0u64, |m, (g, &x)| m | (u64::from(x > 0.0) << g))
        } else {
            0
        };
        for (k, (&j, &v)) in s.near_b.iter().zip(&s.eb).enumerate() {
            let eb = &b.edges[j as usize];
            let (g0, g1) = (eb.faces[0], eb.faces[1]);
            if bits {
                // c·u > 0 is bit g0 clear (c = −n_g0); b·v > 0 is bit fb set.
                let (c0, c1) = ((above_a >> g0) & 1, (above_a >> g1) & 1);
                let ab = s.above_b[k];
                let (a0, a1) = ((ab >> fa) & 1, (ab >> fb) & 1);
                if (c0 ^ c1) & (a0 ^ a1) & (c0 ^ a1) == 0 {
                    continue;
                }
            }
            // c·u and d·u with c, d the negated normals of B's faces.
            let (cu, du) = (-s.side[g0 as usize], -s.side[g1 as usize]);
            if edge.pair(&mut best, j, v, s.vb[eb.vertices[0] as usize], (cu, du), limit) {
                return best;
            }
        }
    }
    best
}

/// The edge pairs' axes as [`edge_axes`] finds them, to the bit, visiting only the pairs that
/// can pass its first sign test. An edge of A between faces fa and fb passes with an edge of B
/// only if fa and fb are on opposite sides of that edge's great circle: with A's faces'
/// columns of the bits (which of the near edges of B have the face on their positive side), the
/// edges of B to test are the bits where fa's and fb's columns differ, in the plain test's
/// order, and an edge of A with none is passed over before its faces' products with B's
/// normals are made. The other two sign tests are then made on the two normals of each edge
/// of B tested, the same products as the plain test's. (With more than 64 near edges of B or
/// 64 faces, the plain loop.)
fn edge_axes_fast(
    a: &Polytope,
    b: &Polytope,
    m: &Motion,
    limit: f64,
    s: &mut Scratch,
    mut best: Best,
) -> Best {
    if a.faces.len() > 64 || b.faces.len() > 64 {
        return edge_axes(a, b, m, limit, s, best);
    }
    let faces_best = best.face_a.distance.max(best.face_b.distance);
    let near = (-faces_best).max(limit) * (1.0 + 1e-9) + ON_PLANE * a.radius.min(b.radius);
    s.near_b.clear();
    s.near_b.extend((0..b.edges.len() as u32).filter(|&j| {
        let e = &b.edges[j as usize];
        !farther(m.rot * e.middle + m.pos, e.half, a.radius, near)
    }));
    if s.near_b.len() > 64 {
        return edge_axes(a, b, m, limit, s, best);
    }
    s.eb.clear();
    s.eb.extend(s.near_b.iter().map(|&j| m.rot * b.edges[j as usize].dir));
    s.above_b.clear();
    s.above_b.extend(s.eb.iter().map(|&v| {
        a.faces.iter().enumerate().fold(0u64, |m, (f, face)| {
            m | (u64::from(face.normal.dot(v) > 0.0) << f)
        })
    }));
    s.columns.clear();
    s.columns.resize(a.faces.len(), 0);
    for (k, &ab) in s.above_b.iter().enumerate() {
        let mut x = ab;
        while x != 0 {
            s.columns[x.trailing_zeros() as usize] |= 1 << k;
            x &= x - 1;
        }
    }
    for (i, ea) in a.edges.iter().enumerate() {
        if farther(ea.middle - m.pos, ea.half, b.radius, near) {
            continue;
        }
        let (fa, fb) = (ea.faces[0], ea.faces[1]);
        let mut candidates = s.columns[fa as usize] ^ s.columns[fb as usize];
        if candidates == 0 {
            continue;
        }
        let u = ea.dir;
        let edge = EdgeOfA {
            i: i as u32,
            u,
            na: a.faces[fa as usize].normal,
            nb: a.faces[fb as usize].normal,
            pa: a.vertices[ea.vertices[0] as usize],
            va: &a.vertices,
            vb: &s.vb,
            radius: a.radius.min(b.radius),
        };
        while candidates != 0 {
            let k = candidates.trailing_zeros() as usize;
            candidates &= candidates - 1;
            let (j, v) = (s.near_b[k], s.eb[k]);
            let eb = &b.edges[j as usize];
            let (g0, g1) = (eb.faces[0], eb.faces[1]);
            let (x0, x1) = (s.nb[g0 as usize].dot(u), s.nb[g1 as usize].dot(u));
            // The plain test's bits: c·u > 0 is bit g0 clear (c = −n_g0); b·v > 0 is bit fb set.
            let (c0, c1) = (x0 > 0.0, x1 > 0.0);
            let a1 = (s.above_b[k] >> fb) & 1 == 1;
            if c0 == c1 || c0 == a1 {
                continue;
            }
            if edge.pair(&mut best, j, v, s.vb[eb.vertices[0] as usize], (-x0, -x1), limit) {
                return best;
            }
        }
    }
    best
}

/// An edge of A (the `i`-th) in the edge stage, with what its pairs with B's edges are tested
/// against; both implementations of the stage end each pair here.
struct EdgeOfA<'x> {
    i: u32,
    /// Its direction, its faces' normals and a point on it.
    u: DVec3,
    na: DVec3,
    nb: DVec3,
    pa: DVec3,
    /// A's vertices, B's vertices in A's frame, the smaller polyhedron's radius.
    va: &'x [DVec3],
    vb: &'x [DVec3],
    radius: f64,
}

impl EdgeOfA<'_> {
    /// The pair with B's `j`-th edge (direction `v`, a point `pb` on it), whose faces' negated
    /// normals c, d have c·u and d·u = `cu`, `du`: the Gauss-map test's sign tests (the arcs
    /// cross when −c and −d are on opposite sides of u's great circle, a and b on opposite sides
    /// of v's, and c·u has the sign of b·v), then the pair's separation, kept as the best edge
    /// axis if it beats it and the polyhedra's supports agree. True when that separation
    /// exceeds `limit` (the test can stop).
    #[inline(always)]
    fn pair(&self, best: &mut Best, j: u32, v: DVec3, pb: DVec3, (cu, du): (f64, f64), limit: f64) -> bool {
        if cu * du >= 0.0 {
            return false;
        }
        let (av, bv) = (self.na.dot(v), self.nb.dot(v));
        if av * bv >= 0.0 || cu * bv <= 0.0 {
            return false;
        }
        let Some(sep) = edge_separation(self.u, v, self.na + self.nb, self.pa, pb) else {
            return false;
        };
        if sep.0 > best.edges.distance && supports(sep, self.va, self.vb, self.radius) {
            best.edges = Separation {
                distance: sep.0,
                axis: sep.1,
                feature: Feature::Edges(self.i, j),
            };
            return sep.0 > limit;
        }
        false
    }
}

/// Whether a sphere (centre `d` from the other polyhedron's origin, radius `half`) is farther
/// than `near` from the other's sphere (`radius`): `d.length() − half − radius > near`, to the
/// bit, with the square root taken only when |d|² is within a relative 1e-9 of the bound's
/// square (elsewhere the rounding of either side, a few units in the last place, cannot turn
/// the comparison).
#[inline]
fn farther(d: DVec3, half: f64, radius: f64, near: f64) -> bool {
    let x = d.length_squared();
    let t = near + half + radius;
    if near > 0.0 {
        let t2 = t * t;
        if x > t2 * (1.0 + 1e-9) {
            return true;
        }
        if x < t2 * (1.0 - 1e-9) {
            return false;
        }
    }
    x.sqrt() - half - radius > near
}

/// The separation along the cross product of edge directions `u` (A's) and `v` (B's, in A's
/// frame), oriented outward from A (towards `outward`, the sum of its edge's faces' normals),
/// from A's edge through `pa` to B's through `pb`: (separation, axis), or `None` for parallel
/// edges (their faces' normals are the axes).
fn edge_separation(u: DVec3, v: DVec3, outward: DVec3, pa: DVec3, pb: DVec3) -> Option<(f64, DVec3)> {
    let axis = u.cross(v);
    let len = axis.length();
    if len < 1e-9 {
        return None;
    }
    let axis = if axis.dot(outward) < 0.0 {
        -axis / len
    } else {
        axis / len
    };
    Some((axis.dot(pb - pa), axis))
}

/// The separation along `feature`'s axis alone (B's vertices and normals in A's frame already
/// in `s`), if that axis is still a separating axis candidate (an edge pair whose arcs cross).
fn cached_separation(a: &Polytope, b: &Polytope, m: &Motion, feature: Feature, s: &Scratch) -> Option<f64> {
    match feature {
        Feature::FaceA(f) => {
            let f = a.faces.get(f as usize)?;
            Some(
                s.vb.iter()
                    .map(|v| f.normal.dot(*v))
                    .fold(f64::INFINITY, f64::min)
                    - f.offset,
            )
        }
        Feature::FaceB(g) => {
            let (f, n) = (b.faces.get(g as usize)?, *s.nb.get(g as usize)?);
            Some(lowest(n, &a.vertices) - (f.offset + n.dot(m.pos)))
        }
        Feature::Edges(i, j) => {
            let (ea, eb) = (a.edges.get(i as usize)?, b.edges.get(j as usize)?);
            let (u, v) = (ea.dir, m.rot * eb.dir);
            let (na, nb) = (
                a.faces[ea.faces[0] as usize].normal,
                a.faces[ea.faces[1] as usize].normal,
            );
            let (cu, du) = (
                -s.nb[eb.faces[0] as usize].dot(u),
                -s.nb[eb.faces[1] as usize].dot(u),
            );
            let (av, bv) = (na.dot(v), nb.dot(v));
            if cu * du >= 0.0 || av * bv >= 0.0 || cu * bv <= 0.0 {
                return None;
            }
            let pa = a.vertices[ea.vertices[0] as usize];
            edge_separation(u, v, na + nb, pa, s.vb[eb.vertices[0] as usize])
                .filter(|&sep| supports(sep, &a.vertices, &s.vb, a.radius.min(b.radius)))
                .map(|x| x.0)
        }
    }
}

/// Whether two edges at separation `sep.0` along `sep.1` are where A (vertices `va`) and B (`vb`,
/// in A's frame) come nearest along that axis: their arcs then cross on the Gauss map, and the
/// edges' distance is the polyhedra's. Between faces that are all but coplanar an edge's arc is
/// a rounding error long and the sign tests can pass for arcs that do not cross; the edges'
/// distance along such an axis overstates the gap (a pair overlapping by centimetres measured
/// apart), so the axis counts only if the supports agree with it.
fn supports(sep: (f64, DVec3), va: &[DVec3], vb: &[DVec3], radius: f64) -> bool {
    let (distance, axis) = sep;
    let along = lowest(axis, vb) + lowest(-axis, va);
    (along - distance).abs() <= ON_PLANE * radius
}

/// A contact point: on A (A's frame), on B (B's frame), the normal (A's frame, from A to B),
/// the gap along it (negative: penetration), the features that made it, and what it carries
/// between steps.
#[derive(Debug, Clone, Copy)]
pub struct ContactPoint<D> {
    pub local_p1: DVec3,
    pub local_p2: DVec3,
    pub local_n1: DVec3,
    pub dist: f64,
    pub id: [u32; 4],
    pub data: D,
}

/// The contact points of a pair.
#[derive(Debug, Clone)]
pub struct Manifold<D> {
    pub points: Vec<ContactPoint<D>>,
    /// The axis that last separated the pair beyond reach, tried first at the next update.
    separating: Option<Feature>,
    /// The best face of A and of B at the last full test, whose separations the next one
    /// computes first.
    faces: [Option<u32>; 2],
    /// The points of the last update, to carry their data over.
    old: Vec<ContactPoint<D>>,
}

impl<D> Default for Manifold<D> {
    fn default() -> Self {
        Manifold {
            points: Vec::new(),
            separating: None,
            faces: [None; 2],
            old: Vec::new(),
        }
    }
}

// Feature id tags (the first word of a point's id).
const REF_B: u32 = 1 << 31;
const INCIDENT_VERTEX: u32 = 1;
const INCIDENT_EDGE: u32 = 2;
const REFERENCE_CORNER: u32 = 3;
const EDGES: u32 = 4;
const NEAREST: u32 = 5;

/// A corner of the polygon being clipped: where it is, its id, and what the side from it to
/// the next corner lies on (an incident edge, as the pair of its vertices, or a side plane of
/// the reference face, as its first corner).
#[derive(Debug, Clone, Copy)]
struct Corner {
    p: DVec3,
    id: [u32; 4],
    side: Side,
}

#[derive(Debug, Clone, Copy)]
enum Side {
    Incident(u32, u32),
    Reference(u32),
}

/// Updates `manifold` to the contact points of `a` and `b` (B placed in A's frame by `m`) within
/// `prediction` of each other; the data of a point whose features touched in the last update
/// is carried over, the others start at `D::default()`.
pub fn contacts<D: Copy + Default>(
    a: &Polytope,
    b: &Polytope,
    m: &Motion,
    prediction: f64,
    manifold: &mut Manifold<D>,
    s: &mut Scratch,
) {
    contacts_with(a, b, m, prediction, manifold, s, NarrowPhase::Fast);
}

/// [`contacts`] by the chosen implementation of the separating-axis test (the same points).
pub fn contacts_with<D: Copy + Default>(
    a: &Polytope,
    b: &Polytope,
    m: &Motion,
    prediction: f64,
    manifold: &mut Manifold<D>,
    s: &mut Scratch,
    narrow: NarrowPhase,
) {
    std::mem::swap(&mut manifold.points, &mut manifold.old);
    manifold.points.clear();
    // Temporal coherence: the axis that separated the pair last time most often still does.
    let placed = manifold.separating.is_some();
    if let Some(feature) = manifold.separating {
        place(b, m, s);
        if cached_separation(a, b, m, feature, s).is_some_and(|d| d > prediction) {
            manifold.old.clear();
            return;
        }
    }
    let best = match narrow {
        NarrowPhase::Reference => sat_reference(a, b, m, prediction, s),
        NarrowPhase::Fast => sat(a, b, m, prediction, s, manifold.faces, placed),
    };
    // The best faces, to try first at the next update.
    let face_of = |sep: Separation| match sep.feature {
        Feature::FaceA(f) | Feature::FaceB(f) if sep.distance > f64::NEG_INFINITY => Some(f),
        _ => None,
    };
    manifold.faces = [face_of(best.face_a), face_of(best.face_b)];
    let overall = best.overall();
    if overall.distance > prediction {
        manifold.separating = Some(overall.feature);
        manifold.old.clear();
        return;
    }
    manifold.separating = None;
    let scale = a.radius.min(b.radius);
    let face = if best.face_b.distance > best.face_a.distance + FACE_BIAS * scale {
        best.face_b
    } else {
        best.face_a
    };
    // The best axis's points, then those of the best axis of the other kind within reach: a
    // piece turning about an edge or a corner that touches meets the features beside it within
    // the step, which the best axis's points alone do not hold off, and a piece resting on an
    // edge pair's single point has the face's points as well. Not those deeper than the pair's
    // penetration (along an axis that is not the best, such an overlap is no depth: at
    // coincident crack faces the best edge pair's is centimetres), and of a pair that touches
    // only those clearly apart (see SECONDARY_GAP).
    let edges_first = best.edges.distance > face.distance + EDGE_BIAS * scale;
    if edges_first {
        edge_contact(a, b, m, best.edges, manifold, s);
    } else {
        face_contact(a, b, m, face, prediction, manifold, s);
    }
    let first = manifold.points.len();
    if edges_first && face.distance < prediction {
        face_contact(a, b, m, face, prediction, manifold, s);
    } else if !edges_first
        && matches!(best.edges.feature, Feature::Edges(..))
        && best.edges.distance < prediction
    {
        edge_contact(a, b, m, best.edges, manifold, s);
    }
    let tol = SECONDARY_GAP * scale;
    let mut k = 0;
    manifold.points.retain(|p| {
        k += 1;
        k <= first || p.dist > tol || (overall.distance < -tol && p.dist >= overall.distance - tol)
    });
    // Warm start: each point takes the data of the last update's point of the same features.
    for p in &mut manifold.points {
        if let Some(old) = manifold.old.iter().find(|o| o.id == p.id) {
            p.data = old.data;
        }
    }
    manifold.points.retain(|p| p.dist < prediction);
    manifold.old.clear();
}

/// The contact of the closest points of two edges (the best axis `sep`).
fn edge_contact<D: Copy + Default>(
    a: &Polytope,
    b: &Polytope,
    m: &Motion,
    sep: Separation,
    manifold: &mut Manifold<D>,
    s: &Scratch,
) {
    let Feature::Edges(i, j) = sep.feature else {
        unreachable!()
    };
    let (ea, eb) = (a.edges[i as usize], b.edges[j as usize]);
    let (p1, q1) = (
        a.vertices[ea.vertices[0] as usize],
        a.vertices[ea.vertices[1] as usize],
    );
    let (p2, q2) = (s.vb[eb.vertices[0] as usize], s.vb[eb.vertices[1] as usize]);
    let (c1, c2) = closest_on_segments(p1, q1, p2, q2);
    // When the edges' lines meet beyond an end (the pair apart, nearest at a vertex), the
    // nearest points of the segments give the normal and the gap; else the axis does.
    let d = c2 - c1;
    // Overlapping, the edges of a face of A − B cross within both (their nearest points are
    // the axis's overlap apart); edges that do not (a second-best pair) make no point.
    if sep.distance <= 0.0 && (d - sep.axis * sep.distance).length() > 1e-6 * a.radius.min(b.radius) {
        return;
    }
    let (n, gap) = if sep.distance > 0.0 && d.length() > sep.distance * (1.0 + 1e-9) {
        (d / d.length(), d.length())
    } else {
        (sep.axis, sep.distance)
    };
    manifold.points.push(ContactPoint {
        local_p1: c1,
        local_p2: m.inverse_point(c2),
        local_n1: n,
        dist: gap,
        id: [EDGES, i, j, 0],
        data: D::default(),
    });
}

/// The contact of a reference face (the best face axis `sep`) and the other polyhedron's
/// incident face clipped against it.
fn face_contact<D: Copy + Default>(
    a: &Polytope,
    b: &Polytope,
    m: &Motion,
    sep: Separation,
    prediction: f64,
    manifold: &mut Manifold<D>,
    s: &mut Scratch,
) {
    // Everything in A's frame. `rv`, `rn`: the reference polyhedron's vertices and face
    // normals there, `iv`, `in_`: the incident one's.
    let (flip, f) = match sep.feature {
        Feature::FaceA(f) => (false, f),
        Feature::FaceB(f) => (true, f),
        Feature::Edges(..) => unreachable!(),
    };
    let (rp, ip) = if flip { (b, a) } else { (a, b) };
    let (rv, iv): (&[DVec3], &[DVec3]) = if flip {
        (&s.vb, &a.vertices)
    } else {
        (&a.vertices, &s.vb)
    };
    let rface = rp.faces[f as usize];
    // The reference face's outward normal and plane in A's frame.
    let (n, offset) = if flip {
        let n = s.nb[f as usize];
        (n, rface.offset + n.dot(m.pos))
    } else {
        (rface.normal, rface.offset)
    };
    let inormal = |g: u32| {
        if flip {
            ip.faces[g as usize].normal
        } else {
            s.nb[g as usize]
        }
    };
    // The incident face: among the faces around the incident polyhedron's deepest vertex
    // along −n, the one most anti-parallel to n.
    let deepest = (0..iv.len())
        .min_by(|&x, &y| n.dot(iv[x]).total_cmp(&n.dot(iv[y])))
        .expect("a polyhedron has vertices") as u32;
    let most_opposed = |faces: &mut dyn Iterator<Item = u32>| {
        faces.min_by(|&x, &y| inormal(x).dot(n).total_cmp(&inormal(y).dot(n)))
    };
    let g = most_opposed(&mut ip.faces_around(deepest).iter().copied())
        .or_else(|| most_opposed(&mut (0..ip.faces.len() as u32)))
        .expect("a polyhedron has faces");
    let tag = if flip { REF_B } else { 0 };
    // The incident polygon, then clipped by each side plane of the reference face.
    let iface = ip.faces[g as usize];
    let icorners = &ip.loops[iface.start as usize..(iface.start + iface.len) as usize];
    s.polygon.clear();
    for (k, &v) in icorners.iter().enumerate() {
        let w = icorners[(k + 1) % icorners.len()];
        s.polygon.push(Corner {
            p: iv[v as usize],
            id: [tag | INCIDENT_VERTEX, f, v, 0],
            side: Side::Incident(v.min(w), v.max(w)),
        });
    }
    s.reference.clear();
    s.reference
        .extend(rp.corners(&rface).map(|v| (rv[v as usize], v)));
    let scale = a.radius.min(b.radius);
    let eps = ON_PLANE * scale;
    for k in 0..s.reference.len() {
        if s.polygon.is_empty() {
            break;
        }
        let (r0, id0) = s.reference[k];
        let r1 = s.reference[(k + 1) % s.reference.len()].0;
        // The side plane through the edge r0 → r1, perpendicular to the face, outward.
        let Some(out) = (r1 - r0).cross(n).try_normalize() else {
            continue;
        };
        let level = out.dot(r0);
        clip(&s.polygon, out, level, eps, id0, tag | f, &mut s.clipped);
        std::mem::swap(&mut s.polygon, &mut s.clipped);
    }
    // The corners within the prediction distance of the reference plane.
    let to_b = |x: DVec3| m.inverse_point(x);
    let normal = if flip { -n } else { n };
    let mut push = |p_inc: DVec3, depth: f64, id: [u32; 4]| {
        let p_ref = p_inc - depth * n;
        let (p1, p2) = if flip { (p_inc, p_ref) } else { (p_ref, p_inc) };
        manifold.points.push(ContactPoint {
            local_p1: p1,
            local_p2: to_b(p2),
            local_n1: normal,
            dist: depth,
            id,
            data: D::default(),
        });
    };
    let mut kept = std::mem::take(&mut s.kept);
    kept.clear();
    for c in &s.polygon {
        let depth = n.dot(c.p) - offset;
        if depth < prediction && !kept.iter().any(|k| (k.0 - c.p).length_squared() <= eps * eps) {
            kept.push((c.p, depth, c.id));
        }
    }
    if kept.len() > 4 {
        reduce(&mut kept, n);
    }
    let any = !kept.is_empty();
    for &(p, depth, id) in &kept {
        push(p, depth, id);
    }
    s.kept = kept;
    if any {
        return;
    }
    // Nothing of the incident face over the reference face within reach: the faces meet (or
    // will) at their rims. Apart, the nearest points of the two faces give the point and its
    // normal; overlapping, the incident polyhedron's deepest vertex does.
    if sep.distance > 0.0 {
        let rpoly: Vec<DVec3> = s.reference.iter().map(|r| r.0).collect();
        let ipoly: Vec<DVec3> = icorners.iter().map(|&v| iv[v as usize]).collect();
        let (cr, ci) = closest_on_polygons(&rpoly, n, &ipoly, inormal(g));
        let d = ci - cr;
        let len = d.length();
        if len >= prediction {
            return;
        }
        let normal = if len > sep.distance * (1.0 + 1e-9) {
            d / len
        } else {
            n
        };
        let (p1, p2) = if flip { (ci, cr) } else { (cr, ci) };
        manifold.points.push(ContactPoint {
            local_p1: p1,
            local_p2: to_b(p2),
            local_n1: if flip { -normal } else { normal },
            dist: len.max(sep.distance),
            id: [tag | NEAREST, f, g, 0],
            data: D::default(),
        });
    } else {
        let p = iv[deepest as usize];
        push(p, n.dot(p) - offset, [tag | NEAREST, f, deepest, 1]);
    }
}

/// Sutherland–Hodgman: the part of the polygon `input` where `out·x ≤ level` (within `eps`)
/// into `output`. `plane` names the side plane (its first corner) and `face` the reference
/// face (with the tag), for the ids of the corners made on it.
fn clip(input: &[Corner], out: DVec3, level: f64, eps: f64, plane: u32, face: u32, output: &mut Vec<Corner>) {
    output.clear();
    let tag = face & REF_B;
    let f = face & !REF_B;
    for k in 0..input.len() {
        let (c, d) = (input[k], input[(k + 1) % input.len()]);
        let (hc, hd) = (out.dot(c.p) - level, out.dot(d.p) - level);
        let (c_in, d_in) = (hc <= eps, hd <= eps);
        if c_in {
            output.push(c);
        }
        if c_in != d_in {
            // The side from c to d crosses the plane: a new corner there.
            let x = c.p + (d.p - c.p) * (hc / (hc - hd));
            let id = match c.side {
                Side::Incident(v, w) => [tag | INCIDENT_EDGE, f, (v << 16) | (w & 0xffff), plane],
                Side::Reference(q) => [tag | REFERENCE_CORNER, f, q.min(plane), q.max(plane)],
            };
            // Leaving, the polygon goes on along the plane; entering, along c's side.
            let side = if c_in { Side::Reference(plane) } else { c.side };
            output.push(Corner { p: x, id, side });
        }
    }
}

/// Keeps four of `points` (position, depth, id) that span the most: the deepest, the farthest
/// from it, the one making the largest triangle with those two, and the one farthest outside
/// that triangle (areas measured in the plane of normal `n`).
fn reduce(points: &mut Vec<(DVec3, f64, [u32; 4])>, n: DVec3) {
    let area = |a: DVec3, b: DVec3, c: DVec3| (b - a).cross(c - a).dot(n);
    let argmax = |f: &dyn Fn(DVec3) -> f64, pts: &[(DVec3, f64, [u32; 4])]| {
        (0..pts.len())
            .max_by(|&x, &y| f(pts[x].0).total_cmp(&f(pts[y].0)))
            .expect("points")
    };
    let i0 = (0..points.len())
        .min_by(|&x, &y| points[x].1.total_cmp(&points[y].1))
        .expect("points");
    let p0 = points[i0].0;
    let i1 = argmax(&|p| (p - p0).length_squared(), points);
    let p1 = points[i1].0;
    let i2 = argmax(&|p| area(p0, p1, p).abs(), points);
    let p2 = points[i2].0;
    let sign = area(p0, p1, p2).signum();
    let outside = |p: DVec3| {
        -(sign * area(p0, p1, p))
            .min(sign * area(p1, p2, p))
            .min(sign * area(p2, p0, p))
    };
    let i3 = argmax(&outside, points);
    let mut keep = vec![i0, i1, i2];
    if outside(points[i3].0) > 0.0 {
        keep.push(i3);
    }
    keep.sort_unstable();
    keep.dedup();
    let chosen: Vec<_> = keep.iter().map(|&k| points[k]).collect();
    *points = chosen;
}

/// The closest points of the segments p1–q1 and p2–q2 (Ericson, "Real-Time Collision
/// Detection", 5.1.9).
fn closest_on_segments(p1: DVec3, q1: DVec3, p2: DVec3, q2: DVec3) -> (DVec3, DVec3) {
    let (d1, d2, r) = (q1 - p1, q2 - p2, p1 - p2);
    let (a, e, f) = (d1.length_squared(), d2.length_squared(), d2.dot(r));
    let tiny = 1e-30;
    let (s, t) = if a <= tiny && e <= tiny {
        (0.0, 0.0)
    } else if a <= tiny {
        (0.0, (f / e).clamp(0.0, 1.0))
    } else {
        let c = d1.dot(r);
        if e <= tiny {
            ((-c / a).clamp(0.0, 1.0), 0.0)
        } else {
            let b = d1.dot(d2);
            let denom = a * e - b * b;
            let s = if denom > tiny {
                ((b * f - c * e) / denom).clamp(0.0, 1.0)
            } else {
                0.0
            };
            let t = (b * s + f) / e;
            if t < 0.0 {
                ((-c / a).clamp(0.0, 1.0), 0.0)
            } else if t > 1.0 {
                (((b - c) / a).clamp(0.0, 1.0), 1.0)
            } else {
                (s, t)
            }
        }
    };
    (p1 + d1 * s, p2 + d2 * t)
}

/// The point of the convex polygon `poly` (normal `n`) closest to `x`.
fn closest_on_polygon(x: DVec3, poly: &[DVec3], n: DVec3) -> DVec3 {
    let inside = (0..poly.len()).all(|k| {
        let (p, q) = (poly[k], poly[(k + 1) % poly.len()]);
        (q - p).cross(x - p).dot(n) >= 0.0
    });
    if inside {
        return x - n * n.dot(x - poly[0]);
    }
    (0..poly.len())
        .map(|k| closest_on_segments(x, x, poly[k], poly[(k + 1) % poly.len()]).1)
        .min_by(|p, q| (*p - x).length_squared().total_cmp(&(*q - x).length_squared()))
        .expect("a polygon has corners")
}

/// The closest points of two convex polygons that do not cross (each with its normal): a
/// corner of one and the other polygon, or a side of each.
fn closest_on_polygons(p: &[DVec3], np: DVec3, q: &[DVec3], nq: DVec3) -> (DVec3, DVec3) {
    let mut best = (f64::INFINITY, p[0], q[0]);
    let mut consider = |a: DVec3, b: DVec3| {
        let d = (b - a).length_squared();
        if d < best.0 {
            best = (d, a, b);
        }
    };
    for &x in p {
        consider(x, closest_on_polygon(x, q, nq));
    }
    for &y in q {
        consider(closest_on_polygon(y, p, np), y);
    }
    for k in 0..p.len() {
        for l in 0..q.len() {
            let (a, b) = closest_on_segments(p[k], p[(k + 1) % p.len()], q[l], q[(l + 1) % q.len()]);
            consider(a, b);
        }
    }
    (best.1, best.2)
}
