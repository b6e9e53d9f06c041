//! The world: all pieces, the floor, the clock, and the model's two phases.
//!
//! Before impact all pieces share one motion, gravity along −Z from the initial downward speed
//! `v0`, advanced by the chosen integrator (explicit Euler by default, as the seed). Impact is the
//! first step after which the mass-weighted centre of the pieces, moving down, is at or below
//! floor + impact height, or after which any piece touches the floor, whichever comes first (if a
//! piece went below the floor in that step, the whole object is first lifted back onto it). Then
//! [`impact::apply`] gives each piece its rebound, burst and spin, and from then on each piece flies
//! on its own and meets the floor through [`contact::advance`]. The torque-free turns of the
//! pieces whose step begins in free flight are computed ahead, several pieces at a time in the
//! lanes of vector registers ([`super::flight`]), bit for bit as each piece's own; so are the
//! impulse solves of the pieces' contact steps ([`contact::Batch`]).
//!
//! Pieces that start below the floor are lifted together onto it before frame 0 (with a
//! warning), and duplicate piece names get `#2`, `#3`, … so every output names one piece.

use glam::{DMat4, DVec3};

use super::body::Body;
use super::contact::{self, Floor};
use super::flight::{Flock, Turn};
use super::impact::{self, Burst};
use super::pipeline::Pipeline;
use super::pipeline::polytope::NarrowPhase;
use super::pipeline::solver::Sweeps;
use super::{SimError, SimParams, floor, pieces};
use crate::scene::Scene;

/// When and how fast the object hit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Impact {
    /// Simulated time of the impact step's end (s).
    pub time: f64,
    /// The frame whose steps contain the impact (1-based: frame k covers steps (k−1)·substeps+1 ..= k·substeps).
    pub frame: u64,
    /// The step (1-based).
    pub step: u64,
    /// Speed of the object's centre of mass at impact (m/s).
    pub speed: f64,
}

#[derive(Debug, Clone)]
pub struct World {
    params: SimParams,
    bodies: Vec<Body>,
    nodes: Vec<usize>,
    floor: Floor,
    gravity: DVec3,
    dt: f64,
    steps: u64,
    impact: Option<Impact>,
    warnings: Vec<String>,
    /// The pair stages, with piece contacts on and more than one piece.
    pipeline: Option<Pipeline>,
}

impl World {
    /// One rigid body per piece node of `scene`, at rest in its loaded pose moving down at `v0`.
    pub fn from_scene(scene: &Scene, params: &SimParams) -> Result<World, SimError> {
        params.validate()?;
        let nodes = pieces::select(scene, params.pieces.as_deref(), params.statics.as_deref())?;
        let mut warnings = Vec::new();
        let mut bodies = Vec::with_capacity(nodes.len());
        let (mut lo, mut hi) = (DVec3::INFINITY, DVec3::NEG_INFINITY);
        for &node in &nodes {
            let solid = pieces::solid(scene, node, &mut warnings)?;
            for &p in &solid.vertices {
                (lo, hi) = (lo.min(p), hi.max(p));
            }
            let mut body = Body::new(&solid, params.density);
            // 0 − v0 rather than −v0: no "-0" in the output when v0 = 0.
            body.set_velocity(DVec3::new(0.0, 0.0, 0.0 - params.v0), DVec3::ZERO);
            bodies.push(body);
        }
        let floor_z = params.floor.unwrap_or_else(|| floor::find(scene, &nodes, lo, hi));
        lift_onto_floor(&mut bodies, floor_z, &mut warnings);
        pieces::make_names_unique(bodies.iter_mut().map(|b| &mut b.name));
        let pipeline = (params.piece_contacts && bodies.len() > 1).then(|| Pipeline::new(&bodies));
        Ok(World {
            pipeline,
            floor: Floor {
                z: floor_z,
                restitution: params.restitution,
                friction: params.friction,
            },
            gravity: DVec3::new(0.0, 0.0, -params.gravity),
            dt: params.dt(),
            params: params.clone(),
            bodies,
            nodes,
            steps: 0,
            impact: None,
            warnings,
        })
    }

    /// One frame: `substeps` steps.
    pub fn step_frame(&mut self) {
        for _ in 0..self.params.substeps {
            self.step();
        }
    }

    /// One step of length [`World::dt`].
    pub fn step(&mut self) {
        let (integrator, gravity, h) = (self.params.integrator, self.gravity, self.dt);
        if self.impact.is_some() {
            let floor = self.floor;
            let Some(pipeline) = &mut self.pipeline else {
                // Each piece's step up to its contact solve, then the solves together, then the
                // steps' ends (the pieces do not interact: the bits of one step after another).
                contact::with_batch(|batch| {
                    each_turned_ahead(
                        &mut self.bodies,
                        h,
                        |_, body| contact::starts_in_flight(body, &floor),
                        |i, body, turn| batch.begin(i, body, integrator, gravity, h, &floor, turn),
                    );
                    batch.finish(&mut self.bodies, &floor);
                });
                self.steps += 1;
                return;
            };
            // The pieces near another (in an island) are stepped by the pipeline; the others,
            // which meet nothing but the floor within the step, take the floor-only step.
            let grouped = pipeline.detect(&self.bodies, self.params.gravity, h);
            contact::with_batch(|batch| {
                each_turned_ahead(
                    &mut self.bodies,
                    h,
                    |i, body| !grouped[i] && contact::starts_in_flight(body, &floor),
                    |i, body, turn| {
                        if !grouped[i] {
                            batch.begin(i, body, integrator, gravity, h, &floor, turn);
                        }
                    },
                );
                batch.finish(&mut self.bodies, &floor);
            });
            pipeline.solve(&mut self.bodies, &floor, gravity, h);
            self.steps += 1;
            return;
        }
        // Before the impact the pieces fall together without turning (unless a state was set by
        // hand): there are no turns to compute ahead, and looking for them would cost a pass.
        for body in &mut self.bodies {
            body.fly(integrator, gravity, h);
        }
        self.steps += 1;
        self.detect_impact();
    }

    fn detect_impact(&mut self) {
        let (centre, velocity) = impact::centre_of_mass(&self.bodies);
        let lowest = self
            .bodies
            .iter()
            .filter(|b| b.position().z - b.radius() <= self.floor.z)
            .map(Body::lowest_z)
            .fold(f64::INFINITY, f64::min);
        let low_enough = velocity.z < 0.0 && centre.z <= self.floor.z + self.params.impact_height;
        if !(low_enough || lowest <= self.floor.z) {
            return;
        }
        if lowest < self.floor.z {
            let lift = self.floor.z - lowest;
            self.bodies.iter_mut().for_each(|b| b.x.z += lift);
        }
        let substeps = u64::from(self.params.substeps);
        self.impact = Some(Impact {
            time: self.time(),
            frame: self.steps.div_ceil(substeps),
            step: self.steps,
            speed: velocity.length(),
        });
        let burst = Burst {
            restitution: self.params.restitution,
            burst: self.params.burst,
            spin: self.params.spin,
            seed: self.params.seed,
        };
        impact::apply(&mut self.bodies, velocity.length(), &burst);
    }

    /// Declares the impact now, with no rebound, burst or spin: from here on each piece moves on
    /// its own and meets the floor and the other pieces. For states set up by hand (tests,
    /// reports); does nothing after the impact.
    pub fn release(&mut self) {
        if self.impact.is_none() {
            let (_, velocity) = impact::centre_of_mass(&self.bodies);
            self.impact = Some(Impact {
                time: self.time(),
                frame: self.steps.div_ceil(u64::from(self.params.substeps)),
                step: self.steps,
                speed: velocity.length(),
            });
        }
    }

    /// The normal impulses of the last step's contacts between pieces and of pieces in an
    /// island with the floor: (piece, other piece or `None` for the floor, impulse in N·s).
    pub fn contact_impulses(&self) -> &[(usize, Option<usize>, f64)] {
        self.pipeline.as_ref().map_or(&[], |p| p.impulses())
    }

    /// The deepest overlap of two pieces (m) at the start of the last step, as its narrow phase
    /// found it (the pairs' hulls' signed distance); 0 without piece contacts.
    pub fn deepest_overlap(&self) -> f64 {
        self.pipeline.as_ref().map_or(0.0, |p| p.deepest_overlap())
    }

    /// Solves the piece contacts with `sweeps` (the plain reference sweeps or the fast ones, the
    /// default), to compare the two.
    pub fn set_contact_sweeps(&mut self, sweeps: Sweeps) {
        if let Some(p) = &mut self.pipeline {
            p.sweeps = sweeps;
        }
    }

    /// Finds the pairs' contact points by `narrow` (the plain separating-axis test or the fast
    /// one, the default), to compare the two.
    pub fn set_narrow_phase(&mut self, narrow: NarrowPhase) {
        if let Some(p) = &mut self.pipeline {
            p.set_narrow_phase(narrow);
        }
    }

    /// Frames done so far.
    pub fn frame(&self) -> u64 {
        self.steps / u64::from(self.params.substeps)
    }
    /// Steps done so far.
    pub fn steps(&self) -> u64 {
        self.steps
    }
    /// Simulated time (s).
    pub fn time(&self) -> f64 {
        self.steps as f64 * self.dt
    }
    /// The step length (s).
    pub fn dt(&self) -> f64 {
        self.dt
    }
    pub fn floor_z(&self) -> f64 {
        self.floor.z
    }
    pub fn params(&self) -> &SimParams {
        &self.params
    }
    /// The impact, once it happened.
    pub fn impact(&self) -> Option<Impact> {
        self.impact
    }
    /// Scene node index of each piece.
    pub fn piece_nodes(&self) -> &[usize] {
        &self.nodes
    }
    /// The pieces, in the order of [`World::piece_nodes`].
    pub fn bodies(&self) -> &[Body] {
        &self.bodies
    }
    /// The pieces, to set up a state by hand (e.g. a spin with no impact, for tests and reports).
    pub fn bodies_mut(&mut self) -> &mut [Body] {
        &mut self.bodies
    }
    /// Problems that did not stop the simulation (e.g. an inverted mesh that was flipped).
    pub fn warnings(&self) -> &[String] {
        &self.warnings
    }
    /// Total energy: kinetic plus potential m·g·(z − floor) (J).
    pub fn energy(&self) -> f64 {
        self.bodies
            .iter()
            .map(|b| b.kinetic_energy() - b.mass * self.gravity.z * (b.position().z - self.floor.z))
            .sum()
    }
    /// Per piece node, the rigid transform from its loaded world pose to the current one.
    pub fn deltas(&self) -> Vec<(usize, DMat4)> {
        self.nodes
            .iter()
            .zip(&self.bodies)
            .map(|(&n, b)| (n, b.delta()))
            .collect()
    }
}

/// A scene whose pieces start below the floor is lifted as a whole, before frame 0, until its
/// lowest vertex is on the floor (with a warning naming the lowest piece), so the trajectory
/// starts where the object can be and has no jump.
fn lift_onto_floor(bodies: &mut [Body], floor_z: f64, warnings: &mut Vec<String>) {
    let Some(lowest) = bodies.iter().min_by(|a, b| a.lowest_z().total_cmp(&b.lowest_z())) else {
        return;
    };
    let depth = floor_z - lowest.lowest_z();
    if depth > 0.0 {
        warnings.push(format!(
            "piece {:?} starts {depth:.6} m below the floor (z = {floor_z}); the whole object is \
             lifted by that much before frame 0",
            lowest.name
        ));
        for body in bodies {
            body.lift_initial(depth);
        }
    }
}

/// `step(index, body, turn)` for every body in order, where `turn` is the body's torque-free turn over
/// `h` from the state it is in, computed ahead [`LANES`](super::flight::LANES) bodies at a time
/// ([`Flock`]), for the bodies for which `flies` says that their step begins with one (and
/// whose turn the flock can make: see [`Flock::turn_of`]); the step takes it instead of
/// computing its own, the same bits.
/// The bodies do not interact, so computing their turns before their steps changes nothing else.
/// Each flock is turned as soon as it is full and its bodies step right after, while they are
/// still in the cache.
fn each_turned_ahead(
    bodies: &mut [Body],
    h: f64,
    flies: impl Fn(usize, &Body) -> bool,
    mut step: impl FnMut(usize, &mut Body, Option<Turn>),
) {
    let mut flock = Flock::default();
    // The bodies before `next` have stepped.
    let mut next = 0;
    for i in 0..bodies.len() {
        if flies(i, &bodies[i]) && bodies[i].join(i, &mut flock) {
            flock.turn(h, |i| bodies[i].turn_inputs());
            step_with(&mut bodies[..=i], next, &flock, &mut step);
            flock.clear();
            next = i + 1;
        }
    }
    if flock.len() > 0 {
        flock.turn(h, |i| bodies[i].turn_inputs());
    }
    step_with(bodies, next, &flock, &mut step);
}

/// `step(index, body, turn)` for `bodies[next..]`, with the turns of `flock`'s members (all of them
/// in that range, in order).
fn step_with(
    bodies: &mut [Body],
    next: usize,
    flock: &Flock,
    step: &mut impl FnMut(usize, &mut Body, Option<Turn>),
) {
    let mut lane = 0;
    for (i, body) in bodies.iter_mut().enumerate().skip(next) {
        let mut turn = None;
        if lane < flock.len() && flock.who(lane) == i {
            turn = flock.turn_of(lane);
            lane += 1;
        }
        step(i, body, turn);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::flight::LANES;
    use crate::sim::flight::tests::bodies;

    /// Everything a step can change, bit for bit.
    fn bits(bodies: &[Body]) -> Vec<Vec<u64>> {
        bodies
            .iter()
            .map(|b| {
                let mut out = b.flight_bits();
                out.extend([b.calm, b.calm_anchor.0.z].map(f64::to_bits));
                out.extend(b.calm_anchor.1.to_array().map(f64::to_bits));
                out.push(u64::from(b.asleep));
                for &(vertex, n, t) in &b.warm {
                    out.extend([u64::from(vertex), n.to_bits(), t.x.to_bits(), t.y.to_bits()]);
                }
                out
            })
            .collect()
    }

    /// A world of `bodies` on the floor z = 0, after its impact.
    fn world_after_impact(bodies: Vec<Body>) -> World {
        let params = SimParams {
            integrator: super::super::Integrator::SemiImplicitEuler,
            ..SimParams::default()
        };
        World {
            floor: Floor {
                z: 0.0,
                restitution: params.restitution,
                friction: params.friction,
            },
            gravity: DVec3::new(0.0, 0.0, -params.gravity),
            dt: params.dt(),
            nodes: (0..bodies.len()).collect(),
            bodies,
            params,
            steps: 0,
            impact: Some(Impact {
                time: 0.0,
                frame: 0,
                step: 0,
                speed: 1.0,
            }),
            warnings: Vec::new(),
            pipeline: None,
        }
    }

    #[test]
    fn steps_with_turns_computed_ahead_give_the_bits_of_steps_one_by_one() {
        // After the impact: pieces in the air (flying, the turn computed ahead), landing (the
        // trial flight redone to the time of impact), bouncing, sliding and resting on the
        // floor (their contact solves done together, in lanes), and asleep. (Before it,
        // World::step flies each piece by itself.)
        let mut lanes = world_after_impact(bodies(3 * LANES + 3));
        let mut alone = lanes.clone();
        let (integrator, gravity, h, floor) = (alone.params.integrator, alone.gravity, alone.dt, alone.floor);
        // Steps at which some pieces were asleep and others not.
        let mut mixed = 0;
        for step in 0..600 {
            lanes.step();
            for body in &mut alone.bodies {
                contact::advance(body, integrator, gravity, h, &floor);
            }
            assert_eq!(bits(&lanes.bodies), bits(&alone.bodies), "step {step}");
            let asleep = lanes.bodies.iter().filter(|b| b.asleep).count();
            mixed += usize::from(asleep > 0 && asleep < lanes.bodies.len());
        }
        // The pieces land and go to sleep one after the other.
        assert!(mixed > 100, "{mixed}");
        // Their solves were swept together: in batches that filled the lanes with solves of
        // different lengths, too, with bounces among them, and steps that bounced waiting again
        // for a second round (their contact step's solve, or another bounce's).
        let [batches, full, bounces, again] = contact::SOLVED.get();
        assert!(
            batches > 100 && full > 50 && bounces > 100 && again > 20,
            "{batches} batches, {full} full, {bounces} bounces, {again} second rounds"
        );
    }
}
