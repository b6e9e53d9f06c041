//! Contacts between pieces, as a pipeline of stages (one module each), run after the impact
//! when piece contacts are on:
//!
//! 1. [`broad_phase`]: the pairs of pieces whose bounding spheres, grown by how far the pieces
//!    can move in the step, overlap (sweep and prune);
//! 2. [`narrow_phase`]: the contact points of those pairs (the separating-axis test of the
//!    pieces' convex hulls, [`shapes`], [`polytope`]) within the pair's reach;
//! 3. [`islands`]: the groups of pieces joined by contact points (union–find);
//! 4. for each island, the forces (gravity into the velocities), the contacts with each other
//!    and with the floor (a half-space, every hull vertex within reach) solved together by
//!    sequential impulses ([`solver`]: the rows in batches that share no body, swept four at a
//!    time in vector lanes, with the plain one-row-at-a-time sweeps kept beside them as the
//!    reference, [`solver::Sweeps`]), then the integration (the centre moves with the new
//!    velocity, the piece turns torque-free about its centre, as in flight) and
//!    [`sleep`] and waking. An island in which a piece would travel more than a tenth of its
//!    radius in the step (see [`substeps`]) takes it in substeps, its pairs' manifolds found
//!    again before each.
//!
//! A piece in no island is near no other within the step: it takes the floor-only step of
//! [`crate::sim::contact`] (free flight by the chosen integrator, the floor's impact events,
//! its resting memo), unchanged. So a scene whose pieces stay apart pays only for stage 1, and
//! pieces that never meet move exactly as with piece contacts off.
//!
//! At the impact the pieces touch each other over whole crack faces. The pairs found in the
//! first step after it are cracks: they do not bounce off each other while they stay in touch
//! (restitution 0), and their touching faces (gap within the slop) get no position correction,
//! so the contacts there only take away approaching velocity: they neither add energy nor push
//! the pieces apart beyond the burst. A solve that would end with more kinetic energy than it
//! began with (sequential impulses with restitution can, for several points at once) is redone
//! without restitution and warm start.

pub(crate) mod broad_phase;
pub(crate) mod islands;
pub(crate) mod narrow_phase;
pub mod polytope;
pub(crate) mod shapes;
pub(crate) mod sleep;
pub mod solver;

use std::sync::Arc;

use glam::{DVec2, DVec3};

use super::body::Body;
use super::contact::Floor;
use narrow_phase::{Pairs, Warm};
use polytope::Polytope;
use solver::{Row, SolverBody, Sweeps};

/// Penetration left alone, relative to the smaller piece's radius.
const SLOP: f64 = 1e-3;

/// Most travel of a piece in one (sub)step, relative to its radius: an island in which a piece
/// would move farther (its centre plus its farthest vertex turning) is stepped in substeps.
const SUBSTEP_TRAVEL: f64 = 0.1;
/// Most substeps of an island's step.
const MAX_SUBSTEPS: usize = 8;

/// How many substeps `island` takes in a step of `h`: enough that no piece travels more than
/// [`SUBSTEP_TRAVEL`] of its radius in one, at most [`MAX_SUBSTEPS`].
fn substeps(bodies: &[Body], island: &[usize], h: f64) -> usize {
    let most = island
        .iter()
        .map(|&i| {
            let b = &bodies[i];
            let travel = (b.velocity().length() + b.angular_velocity().length() * b.radius()) * h;
            travel / (SUBSTEP_TRAVEL * b.radius())
        })
        .fold(0.0, f64::max);
    (most.ceil() as usize).clamp(1, MAX_SUBSTEPS)
}

/// The state the pipeline keeps from step to step.
#[derive(Debug, Clone)]
pub struct Pipeline {
    hulls: Arc<[Option<Polytope>]>,
    pairs: Pairs,
    /// How long each piece has been calm (s).
    calm: Vec<f64>,
    /// Whether a step after the impact has run (the pairs of the first are cracks).
    started: bool,
    /// The solver's implementation of the sweeps.
    pub(crate) sweeps: Sweeps,
    // Scratch of one step.
    reach: Vec<f64>,
    order: Vec<(f64, u32)>,
    candidates: Vec<(u32, u32)>,
    touching: Vec<(u32, u32)>,
    islands: Vec<Vec<usize>>,
    grouped: Vec<bool>,
    /// The normal impulses of the last step's solves: (body, other body or floor, impulse).
    impulses: Vec<(usize, Option<usize>, f64)>,
}

/// Where a solver row's warm start comes from and goes back to.
#[derive(Debug, Clone, Copy)]
enum Source {
    Pair((u32, u32), usize),
    Floor(usize, u32),
}

impl Pipeline {
    /// The pipeline for `bodies` (their hulls are built here).
    pub fn new(bodies: &[Body]) -> Pipeline {
        Pipeline {
            hulls: bodies.iter().map(shapes::hull).collect(),
            pairs: Pairs::default(),
            calm: vec![0.0; bodies.len()],
            started: false,
            sweeps: Sweeps::default(),
            reach: Vec::new(),
            order: Vec::new(),
            candidates: Vec::new(),
            touching: Vec::new(),
            islands: Vec::new(),
            grouped: vec![false; bodies.len()],
            impulses: Vec::new(),
        }
    }

    /// The normal impulses of the last step's contacts: (body, other body or `None` for the
    /// floor, impulse).
    pub fn impulses(&self) -> &[(usize, Option<usize>, f64)] {
        &self.impulses
    }

    /// Finds the pairs' contact points by `narrow`.
    pub(crate) fn set_narrow_phase(&mut self, narrow: polytope::NarrowPhase) {
        self.pairs.narrow = narrow;
    }

    /// The deepest overlap of two pieces (m) found by the last narrow phase.
    pub fn deepest_overlap(&self) -> f64 {
        self.pairs.deepest()
    }

    /// Stages 1 to 3: which bodies are in an island this step.
    pub(crate) fn detect(&mut self, bodies: &[Body], gravity: f64, h: f64) -> &[bool] {
        self.reach.clear();
        self.reach
            .extend(bodies.iter().map(|b| broad_phase::reach(b, gravity, h)));
        broad_phase::pairs(bodies, &self.reach, &mut self.order, &mut self.candidates);
        let crack = !self.started;
        self.started = true;
        self.pairs.update(
            bodies,
            &self.hulls,
            &self.reach,
            &self.candidates,
            crack,
            &mut self.touching,
        );
        self.islands = islands::islands(bodies.len(), self.touching.iter().copied());
        self.grouped.iter_mut().for_each(|g| *g = false);
        for &i in self.islands.iter().flatten() {
            self.grouped[i] = true;
        }
        &self.grouped
    }

    /// Stage 4 for every island found by [`Pipeline::detect`].
    pub(crate) fn solve(&mut self, bodies: &mut [Body], floor: &Floor, gravity: DVec3, h: f64) {
        self.impulses.clear();
        if self.islands.is_empty() {
            return;
        }
        // Island of each body, to share out the touching pairs.
        let mut island_of = vec![u32::MAX; bodies.len()];
        for (k, island) in self.islands.iter().enumerate() {
            for &i in island {
                island_of[i] = k as u32;
            }
        }
        let mut pairs_of: Vec<Vec<(u32, u32)>> = vec![Vec::new(); self.islands.len()];
        for &(i, j) in &self.touching {
            pairs_of[island_of[i as usize] as usize].push((i, j));
        }
        let islands = std::mem::take(&mut self.islands);
        let mut candidates = Vec::new();
        let mut touching = Vec::new();
        for (k, (island, pairs)) in islands.iter().zip(&pairs_of).enumerate() {
            if !sleep::wake(bodies, &mut self.calm, island) {
                continue;
            }
            let n = substeps(bodies, island, h);
            if n == 1 {
                self.solve_island(bodies, island, pairs, floor, gravity, h);
                sleep::update(bodies, &mut self.calm, island, h);
                continue;
            }
            // A fast island takes its step in n substeps, its contacts found again before each:
            // a piece turning at tens of rad/s turns by several degrees in a step, and features
            // that were not the closest at its start would meet within it, beside the points of
            // its manifold. The pieces that could meet the island within the whole step are
            // among the broad phase's candidates; those not in the island stay out of reach.
            let hs = h / n as f64;
            let k = k as u32;
            candidates.clear();
            candidates.extend(
                self.candidates
                    .iter()
                    .filter(|&&(i, j)| island_of[i as usize] == k && island_of[j as usize] == k),
            );
            touching.clear();
            touching.extend_from_slice(pairs);
            for s in 0..n {
                if s > 0 {
                    for &i in island {
                        self.reach[i] = broad_phase::reach(&bodies[i], gravity.length(), hs);
                    }
                    self.pairs.refresh(
                        bodies,
                        &self.hulls,
                        &self.reach,
                        &candidates,
                        false,
                        &mut touching,
                    );
                }
                self.solve_island(bodies, island, &touching, floor, gravity, hs);
                sleep::update(bodies, &mut self.calm, island, hs);
            }
        }
        self.islands = islands;
    }

    fn solve_island(
        &mut self,
        bodies: &mut [Body],
        island: &[usize],
        pairs: &[(u32, u32)],
        floor: &Floor,
        gravity: DVec3,
        h: f64,
    ) {
        let local = |i: usize| island.binary_search(&i).expect("a member of the island");
        // Forces: gravity into the velocities (the step is velocity-level).
        let start: Vec<SolverBody> = island
            .iter()
            .map(|&i| {
                let b = &bodies[i];
                SolverBody {
                    inv_mass: 1.0 / b.mass,
                    inv_inertia: b.inv_inertia(),
                    v: b.velocity() + gravity * h,
                    w: b.angular_velocity(),
                    l0: b.angular_momentum(),
                    dl: DVec3::ZERO,
                    vp: DVec3::ZERO,
                    wp: DVec3::ZERO,
                }
            })
            .collect();
        let (e, threshold) = (floor.restitution, 2.0 * gravity.length() * h);
        let mut rows = Vec::new();
        let mut sources = Vec::new();
        for &(i, j) in pairs {
            let pair = self.pairs.get((i, j)).expect("a touching pair has a manifold");
            let (b1, b2) = (&bodies[i as usize], &bodies[j as usize]);
            let slop = SLOP * b1.radius().min(b2.radius());
            let restitution = if pair.crack { 0.0 } else { e };
            for (k, (point, c)) in narrow_phase::points(pair, b1, b2)
                .zip(&pair.manifold.points)
                .enumerate()
            {
                let at = 0.5 * (point.p1 + point.p2);
                // Body 2 is pushed along the normal (from 1 to 2), body 1 against it.
                rows.push(Row::new(
                    &start,
                    (local(j as usize), Some(local(i as usize))),
                    (at - b2.position(), at - b1.position()),
                    point.n,
                    point.gap,
                    restitution,
                    // Gravity moves both pieces alike: it does not close their contact.
                    (threshold, 0.0),
                    slop,
                    h,
                    (c.data.normal, DVec3::from_array(c.data.tangent)),
                ));
                sources.push(Source::Pair((i, j), k));
            }
        }
        for (a, &i) in island.iter().enumerate() {
            let body = &bodies[i];
            let slop = SLOP * body.radius();
            narrow_phase::floor_points(body, floor.z, self.reach[i], |vertex, r, gap| {
                let warm = body.warm.iter().find(|w| w.0 == vertex);
                let warm = warm.map_or((0.0, DVec3::ZERO), |&(_, n, t)| (n, t.extend(0.0)));
                rows.push(Row::new(
                    &start,
                    (a, None),
                    (r, DVec3::ZERO),
                    DVec3::Z,
                    gap,
                    e,
                    (threshold, gravity.length()),
                    slop,
                    h,
                    warm,
                ));
                sources.push(Source::Floor(i, vertex));
            });
        }
        let solved = solver::solve(&start, &mut rows, floor.friction, self.sweeps);
        // The impulses kept for the next step's warm start.
        for &i in island {
            bodies[i].warm.clear();
        }
        for (row, source) in rows.iter().zip(&sources) {
            let j = row.impulse();
            let tangent = j - row.n * row.jn;
            match *source {
                Source::Pair(pair, k) => {
                    if let Some(pair) = self.pairs.get_mut(pair) {
                        pair.manifold.points[k].data = Warm {
                            normal: row.jn,
                            tangent: tangent.to_array(),
                        };
                    }
                }
                Source::Floor(i, vertex) => {
                    if row.jn > 0.0 {
                        bodies[i]
                            .warm
                            .push((vertex, row.jn, DVec2::new(tangent.x, tangent.y)));
                    }
                }
            }
        }
        // Integrate: the centre moves with the new velocity (plus the position correction),
        // the piece turns torque-free about its centre with its new angular momentum.
        for (s, &i) in solved.iter().zip(island) {
            let body = &mut bodies[i];
            body.set_momenta(s.v, s.l0 + s.dl);
            body.nudge(h * (s.v + s.vp), h * s.wp);
            body.rotate(h);
            // The impulses meet the floor at the velocity level and the correction is kept
            // within the slop, so a vertex may end a hair below the floor; the floor is solid,
            // so the piece is lifted onto it (a position change only: no velocity, no energy).
            let below = floor.z - body.lowest_z();
            if below > 0.0 {
                body.nudge(DVec3::Z * below, DVec3::ZERO);
            }
            // The floor-only step's own clocks and memo start afresh if it takes the piece again.
            body.calm = 0.0;
            body.calm_anchor = (body.position(), body.q_body());
            body.rest = None;
        }
        self.impulses
            .extend(rows.iter().map(|r| (island[r.a], r.b.map(|b| island[b]), r.jn)));
    }
}
