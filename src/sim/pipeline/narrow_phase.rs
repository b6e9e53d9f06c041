//! Narrow phase: the contact points of each candidate pair, and of the floor.
//!
//! Between two pieces: the contact points of their convex hulls by the separating-axis test
//! ([`polytope`]: the axis of deepest overlap or widest gap among the faces' normals and the
//! edge pairs' cross products, then the incident face clipped against the reference face, or
//! the closest points of two edges: up to four points of the touching area), with a prediction
//! distance equal to the pair's reach in the step, so that every point that could touch within
//! it is a (speculative) contact. The manifolds are kept from step to step, and each point's
//! impulses carry over to the next step (warm starting) while the same features make it.
//!
//! With the floor: every hull vertex within the piece's reach of the plane.

use std::collections::HashMap;
use std::hash::{BuildHasherDefault, Hasher};

use glam::DVec3;

use super::polytope::{self, Manifold, Motion, NarrowPhase, Polytope, Scratch};
use super::shapes::pose;
use crate::sim::body::Body;

/// What a contact point carries from one step to the next: its accumulated impulses.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct Warm {
    pub normal: f64,
    pub tangent: [f64; 3],
}

/// A pair's manifold, and whether the pair has touched since the impact (a crack: its faces
/// were one surface, they do not bounce off each other while they stay in touch).
#[derive(Debug, Clone)]
pub(crate) struct Pair {
    pub manifold: Manifold<Warm>,
    pub crack: bool,
    /// The step at which the pair was last found.
    stamp: u64,
}

/// A contact point in world coordinates: on the first piece of the pair, on the second, the
/// normal from the first to the second and the signed gap (negative: penetration).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Point {
    pub p1: DVec3,
    pub p2: DVec3,
    pub n: DVec3,
    pub gap: f64,
}

/// The hash of a pair of pieces' indices (a multiply and a rotate per word, as rustc's FxHash):
/// the map of the pairs is looked up several times per contact point and step, and the indices
/// need no protection against chosen collisions.
#[derive(Debug, Clone, Copy, Default)]
pub(crate) struct PairHasher(u64);

impl Hasher for PairHasher {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.write_u32(u32::from(b));
        }
    }

    fn write_u32(&mut self, x: u32) {
        self.0 = (self.0.rotate_left(5) ^ u64::from(x)).wrapping_mul(0xf135_7aea_2e62_a9c5);
    }

    fn finish(&self) -> u64 {
        // The product's high bits are its best mixed; the table indexes by the low ones.
        self.0.rotate_left(26)
    }
}

/// The kept manifolds of the pairs that are near.
#[derive(Debug, Clone, Default)]
pub(crate) struct Pairs {
    map: HashMap<(u32, u32), Pair, BuildHasherDefault<PairHasher>>,
    stamp: u64,
    scratch: Scratch,
    /// The separating-axis test's implementation.
    pub(crate) narrow: NarrowPhase,
}

impl Pairs {
    /// Updates the manifold of every candidate pair (`pairs`, with each body's `reach`) and
    /// forgets the others; returns the pairs with at least one contact point, into `touching`.
    /// `crack` marks the new pairs as cracks (the first step after the impact).
    pub(crate) fn update(
        &mut self,
        bodies: &[Body],
        hulls: &[Option<Polytope>],
        reach: &[f64],
        pairs: &[(u32, u32)],
        crack: bool,
        touching: &mut Vec<(u32, u32)>,
    ) {
        self.stamp += 1;
        self.refresh(bodies, hulls, reach, pairs, crack, touching);
        // A pair no longer near, or near without a point, starts afresh (and is no crack). The
        // fast test keeps a pair near without a point, with its axis that separated it (tried
        // first at the next update) and no point to carry over, as one started afresh would
        // have: so it finds the same points.
        let stamp = self.stamp;
        match self.narrow {
            NarrowPhase::Reference => self
                .map
                .retain(|_, p| p.stamp == stamp && !p.manifold.points.is_empty()),
            NarrowPhase::Fast => self.map.retain(|_, p| {
                if p.manifold.points.is_empty() {
                    p.crack = false;
                }
                p.stamp == stamp
            }),
        }
    }

    /// Updates the manifolds of `pairs` as [`Pairs::update`] does, but forgets no other pair
    /// (for the substeps of one island); returns the pairs with a contact point, into `touching`.
    pub(crate) fn refresh(
        &mut self,
        bodies: &[Body],
        hulls: &[Option<Polytope>],
        reach: &[f64],
        pairs: &[(u32, u32)],
        crack: bool,
        touching: &mut Vec<(u32, u32)>,
    ) {
        touching.clear();
        for &(i, j) in pairs {
            let (Some(h1), Some(h2)) = (&hulls[i as usize], &hulls[j as usize]) else {
                continue;
            };
            let (b1, b2) = (&bodies[i as usize], &bodies[j as usize]);
            let prediction = reach[i as usize] + reach[j as usize];
            let pair = self.map.entry((i, j)).or_insert_with(|| Pair {
                manifold: Manifold::default(),
                crack,
                stamp: 0,
            });
            pair.stamp = self.stamp;
            let motion = Motion::between(pose(b1), pose(b2));
            polytope::contacts_with(
                h1,
                h2,
                &motion,
                prediction,
                &mut pair.manifold,
                &mut self.scratch,
                self.narrow,
            );
            if !pair.manifold.points.is_empty() {
                touching.push((i, j));
            }
        }
    }

    /// The deepest penetration (m) among the kept manifolds' points: the overlap of two pieces
    /// as the last narrow phase found it (0 if none overlap).
    pub(crate) fn deepest(&self) -> f64 {
        self.map
            .values()
            .flat_map(|p| &p.manifold.points)
            .fold(0.0, |d, c| d.max(-c.dist))
    }

    pub(crate) fn get_mut(&mut self, pair: (u32, u32)) -> Option<&mut Pair> {
        self.map.get_mut(&pair)
    }

    pub(crate) fn get(&self, pair: (u32, u32)) -> Option<&Pair> {
        self.map.get(&pair)
    }
}

/// The world contact points of `pair`'s manifold between `b1` and `b2`.
pub(crate) fn points<'a>(pair: &'a Pair, b1: &Body, b2: &Body) -> impl Iterator<Item = Point> + 'a {
    let ((r1, x1), (r2, x2)) = (pose(b1), pose(b2));
    pair.manifold.points.iter().map(move |c| Point {
        p1: r1 * c.local_p1 + x1,
        p2: r2 * c.local_p2 + x2,
        n: r1 * c.local_n1,
        gap: c.dist,
    })
}

/// Calls `visit(vertex, offset from the centre of mass (world), gap)` for every vertex of `body`
/// within `reach` of the floor at `floor_z`.
pub(crate) fn floor_points(body: &Body, floor_z: f64, reach: f64, mut visit: impl FnMut(u32, DVec3, f64)) {
    let rot = body.rotation();
    let x = body.position();
    body.vertices_not_above(floor_z + reach - x.z, |vertex, b| {
        let r = rot * b;
        visit(vertex, r, x.z + r.z - floor_z);
    });
}
