//! Stability on the stiff and extreme cases of the simulation issue, one named row per case and
//! integrator.
//!
//! A run is **bounded** when, over the whole run, every state stays finite and
//! * the energy never gains more than [`MAX_ENERGY_GAIN`] (relative) over its value at the start of
//!   the phase (the start, and just after the impact's burst); losses are physics (restitution,
//!   friction), gains are the integrator's,
//! * the angular momentum of a piece in torque-free flight drifts by at most [`MAX_MOMENTUM_DRIFT`]
//!   (relative, per run),
//! * the rotation matrices stay orthonormal to [`MAX_ORTHONORMALITY`],
//! * no vertex is found below the floor by more than [`MAX_PENETRATION`] of the piece's size,
//! * from 0.25 s after the impact on, no two pieces overlap by more than [`MAX_OVERLAP`] of the
//!   smallest piece's size (the deepest point of the pairs' contact manifolds).
//!
//! The contact cases (a stack, a pile, a fast collision, slivers) run with piece contacts on;
//! the others measure the pieces' own motion, without them.
//!
//! That is a practical criterion (a run that is "stable" but gains 50 % energy is useless), so the
//! largest stable dt found by [`bisect`](super::bisect) is where a method stops being usable.
//!
//! Besides icefall's three integrators, the torque-free rows also run the scheme the seed's
//! approach leads to, explicit Euler on Euler's equations with an additive quaternion update,
//! marked `naive-euler-rotation (contrast)`: icefall does not use it; it shows what the
//! implicit-midpoint rotation of `sim::rotation` buys.

use glam::{DMat3, DQuat, DVec3};

use super::bisect::{Breakdown, largest_stable_dt};
use super::reference::{orthonormality_error, rotational_energy};
use super::synthetic;
use crate::scene::Scene;
use crate::sim::contact::{self, Floor};
use crate::sim::{Body, Integrator, SimError, SimParams, World};

pub const MAX_ENERGY_GAIN: f64 = 0.05;
pub const MAX_MOMENTUM_DRIFT: f64 = 1e-3;
pub const MAX_ORTHONORMALITY: f64 = 1e-6;
pub const MAX_PENETRATION: f64 = 1e-3;
pub const MAX_OVERLAP: f64 = 0.02;
/// The dt range searched for the breakdown.
pub const DT_RANGE: (f64, f64) = (1e-5, 1.0 / 24.0);
/// The range searched for the contact cases: their runs cost a solve per step, so the search
/// stops at 1e-3 s.
pub const CONTACT_DT_RANGE: (f64, f64) = (1e-3, 1.0 / 24.0);

/// How a case is simulated.
#[derive(Debug, Clone)]
pub enum Setup {
    /// A whole scene through `World` (fall, impact, burst, floor).
    World { scene: Scene, params: SimParams },
    /// One piece (the only node of `scene`) with a given initial motion, through the floor
    /// contact step of the simulation (`sim::contact::advance`).
    Body {
        scene: Scene,
        velocity: DVec3,
        omega: DVec3,
        gravity: f64,
        floor_z: f64,
    },
}

/// One stiff or extreme case.
#[derive(Debug, Clone)]
pub struct Case {
    pub name: String,
    pub parameters: String,
    /// The dt at which the drift columns are measured.
    pub dt: f64,
    /// Simulated seconds.
    pub duration: f64,
    /// The dt range searched for the breakdown.
    pub dt_range: (f64, f64),
    pub setup: Setup,
}

/// A method a row is run with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Method {
    Icefall(Integrator),
    /// Explicit Euler on Euler's equations, quaternion updated additively, never renormalised.
    NaiveEulerRotation,
}

impl Method {
    pub fn name(self) -> &'static str {
        match self {
            Method::Icefall(i) => i.name(),
            Method::NaiveEulerRotation => "naive-euler-rotation (contrast)",
        }
    }
}

/// What a run measured.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Drift {
    pub finite: bool,
    /// Largest relative energy gain over the phase start.
    pub energy_gain: f64,
    /// Largest relative change of a piece's angular momentum in torque-free flight.
    pub momentum_drift: f64,
    /// Largest |RᵀR − 1| entry.
    pub orthonormality: f64,
    /// Deepest vertex below the floor (m), as a fraction of the piece size in `bounded`.
    pub penetration: f64,
    /// Deepest overlap of two pieces (m) from 0.25 s after the impact on.
    pub overlap: f64,
    /// Size (radius) of the smallest piece, to judge the penetration.
    pub size: f64,
}

impl Drift {
    pub fn bounded(&self) -> bool {
        self.finite
            && self.energy_gain <= MAX_ENERGY_GAIN
            && self.momentum_drift <= MAX_MOMENTUM_DRIFT
            && self.orthonormality <= MAX_ORTHONORMALITY
            && self.penetration <= MAX_PENETRATION * self.size
            && self.overlap <= MAX_OVERLAP * self.size
    }
}

/// A row of `stability.csv`.
#[derive(Debug, Clone)]
pub struct Row {
    pub case: String,
    pub parameters: String,
    pub method: &'static str,
    pub dt: f64,
    pub drift: Drift,
    pub breakdown: Breakdown,
}

/// The methods a case is run with: icefall's integrators, plus the contrast scheme on the
/// torque-free spinning cases.
pub fn methods(case: &Case) -> Vec<Method> {
    let mut m: Vec<Method> = super::sim_error::INTEGRATORS
        .iter()
        .map(|&i| Method::Icefall(i))
        .collect();
    if let Setup::Body { gravity, omega, .. } = &case.setup
        && *gravity == 0.0
        && *omega != DVec3::ZERO
    {
        m.push(Method::NaiveEulerRotation);
    }
    m
}

/// Runs every case with every method: drift at the case's dt and the breakdown by bisection
/// (to a ratio of `1 + rel_tol`). Cases run in parallel; each run is deterministic.
pub fn table(cases: &[Case], rel_tol: f64) -> Result<Vec<Row>, SimError> {
    use rayon::prelude::*;
    let jobs: Vec<(&Case, Method)> = cases
        .iter()
        .flat_map(|c| methods(c).into_iter().map(move |m| (c, m)))
        .collect();
    jobs.par_iter()
        .map(|&(case, method)| {
            let drift = run(case, method, case.dt)?;
            let mut failure = None;
            let breakdown = largest_stable_dt(case.dt_range.0, case.dt_range.1, rel_tol, |dt| {
                match run(case, method, dt) {
                    Ok(d) => d.bounded(),
                    Err(e) => {
                        failure.get_or_insert(e);
                        false
                    }
                }
            });
            if let Some(e) = failure {
                return Err(e);
            }
            Ok(Row {
                case: case.name.clone(),
                parameters: case.parameters.clone(),
                method: method.name(),
                dt: case.dt,
                drift,
                breakdown,
            })
        })
        .collect()
}

/// Simulates a case with one method at one dt.
pub fn run(case: &Case, method: Method, dt: f64) -> Result<Drift, SimError> {
    let steps = (case.duration / dt).ceil() as u64;
    match (&case.setup, method) {
        (Setup::World { scene, params }, Method::Icefall(integrator)) => {
            run_world(scene, params, integrator, dt, steps)
        }
        (
            Setup::Body {
                scene,
                velocity,
                omega,
                gravity,
                floor_z,
            },
            Method::Icefall(integrator),
        ) => {
            let mut body = one_body(scene, SimParams::default().density)?;
            body.set_velocity(*velocity, *omega);
            Ok(run_body(
                body,
                integrator,
                DVec3::new(0.0, 0.0, -gravity),
                *floor_z,
                dt,
                steps,
            ))
        }
        (Setup::Body { scene, omega, .. }, Method::NaiveEulerRotation) => {
            let body = one_body(scene, SimParams::default().density)?;
            Ok(naive_rotation(&body, *omega, dt, steps))
        }
        (Setup::World { .. }, Method::NaiveEulerRotation) => {
            unreachable!("`methods` offers the contrast scheme only for single torque-free pieces")
        }
    }
}

fn one_body(scene: &Scene, density: f64) -> Result<Body, SimError> {
    let solid = crate::sim::pieces::solid(scene, 0, &mut Vec::new())?;
    Ok(Body::new(&solid, density))
}

/// Per-piece bookkeeping of the drift measures.
struct Tracker {
    drift: Drift,
    phase_energy: f64,
}

impl Tracker {
    fn new(energy: f64, size: f64) -> Tracker {
        Tracker {
            drift: Drift {
                finite: true,
                size,
                ..Drift::default()
            },
            phase_energy: energy,
        }
    }

    fn energy(&mut self, e: f64) {
        self.drift.finite &= e.is_finite();
        let scale = self.phase_energy.abs().max(f64::MIN_POSITIVE);
        self.drift.energy_gain = self.drift.energy_gain.max((e - self.phase_energy) / scale);
    }

    /// A piece's step from `before` to `after` under a gravity velocity change `dv_gravity`
    /// (g·dt). Its angular momentum may only change by a floor impulse, so it is checked on the
    /// steps where the velocity changed by gravity alone: free flight, no impulse.
    fn body_step(&mut self, before: &Snapshot, after: &Body, floor_z: f64, dv_gravity: DVec3) {
        let d = &mut self.drift;
        let now = Snapshot::of(after);
        d.finite &= after.position().is_finite() && now.l.is_finite();
        d.orthonormality = d
            .orthonormality
            .max(orthonormality_error(DMat3::from_quat(after.orientation())));
        d.penetration = d.penetration.max(floor_z - now.lowest_z);
        let tolerance = 1e-9 * (before.v.length() + dv_gravity.length());
        let free_flight = (now.v - before.v - dv_gravity).length() <= tolerance;
        let l = before.l.length();
        if free_flight && l > 0.0 {
            d.momentum_drift = d.momentum_drift.max((now.l - before.l).length() / l);
        }
    }
}

/// What the drift measures need of a piece's state before a step.
struct Snapshot {
    lowest_z: f64,
    v: DVec3,
    l: DVec3,
}

impl Snapshot {
    fn of(b: &Body) -> Snapshot {
        Snapshot {
            lowest_z: b.lowest_z(),
            v: b.velocity(),
            l: b.angular_momentum(),
        }
    }
}

fn run_world(
    scene: &Scene,
    params: &SimParams,
    integrator: Integrator,
    dt: f64,
    steps: u64,
) -> Result<Drift, SimError> {
    let params = SimParams {
        integrator,
        substeps: 1,
        fps: 1.0 / dt,
        ..params.clone()
    };
    let mut world = World::from_scene(scene, &params)?;
    let size = world
        .bodies()
        .iter()
        .map(Body::radius)
        .fold(f64::INFINITY, f64::min);
    let mut track = Tracker::new(world.energy(), size);
    let dv = DVec3::new(0.0, 0.0, -params.gravity * dt);
    for _ in 0..steps {
        let before: Vec<Snapshot> = world.bodies().iter().map(Snapshot::of).collect();
        let had_impact = world.impact().is_some();
        world.step();
        if !had_impact && world.impact().is_some() {
            track.phase_energy = world.energy();
        }
        track.energy(world.energy());
        if world.impact().is_some_and(|i| world.time() >= i.time + 0.25) {
            track.drift.overlap = track.drift.overlap.max(world.deepest_overlap());
        }
        for (b, a) in before.iter().zip(world.bodies()) {
            track.body_step(b, a, world.floor_z(), dv);
        }
        if !track.drift.finite {
            break;
        }
    }
    Ok(track.drift)
}

fn run_body(
    mut body: Body,
    integrator: Integrator,
    gravity: DVec3,
    floor_z: f64,
    dt: f64,
    steps: u64,
) -> Drift {
    let floor = Floor {
        z: floor_z,
        restitution: SimParams::default().restitution,
        friction: SimParams::default().friction,
    };
    let energy = |b: &Body| b.kinetic_energy() - b.mass * gravity.z * (b.position().z - floor_z);
    let mut track = Tracker::new(energy(&body), body.radius());
    for _ in 0..steps {
        let before = Snapshot::of(&body);
        contact::advance(&mut body, integrator, gravity, dt, &floor);
        track.energy(energy(&body));
        track.body_step(&before, &body, floor_z, gravity * dt);
        if !track.drift.finite {
            break;
        }
    }
    track.drift
}

/// The contrast scheme on a torque-free body: body-frame ω ← ω + dt·I⁻¹((Iω) × ω) and
/// q ← q + dt·½ q (0, ω), with no renormalisation. Energy ½ ω·Iω grows by a factor of about
/// (1 + dt²|ω|²) per step, and the quaternion's norm drifts.
fn naive_rotation(body: &Body, omega_world: DVec3, dt: f64, steps: u64) -> Drift {
    // Work in the body's principal frame at the start.
    let (moments, to_principal) = crate::sim::rotation::principal_axes(body.inertia());
    let mut w = to_principal.inverse() * omega_world;
    let mut q = to_principal;
    let inertia = DMat3::from_diagonal(moments);
    let l_world = |q: DQuat, w: DVec3| DMat3::from_quat(q) * (inertia * w);
    let (e0, l0) = (rotational_energy(inertia, w), l_world(q, w));
    let mut d = Drift {
        finite: true,
        size: body.radius(),
        ..Drift::default()
    };
    for _ in 0..steps {
        let dw = (inertia * w).cross(w) / moments;
        q = q + q * DQuat::from_xyzw(w.x, w.y, w.z, 0.0) * (0.5 * dt);
        w += dt * dw;
        let e = rotational_energy(inertia, w);
        d.finite &= e.is_finite() && q.is_finite();
        if !d.finite {
            break;
        }
        d.energy_gain = d.energy_gain.max((e - e0) / e0);
        d.momentum_drift = d.momentum_drift.max((l_world(q, w) - l0).length() / l0.length());
        // A non-unit quaternion gives a scaled matrix: that is the drift off orthonormal.
        d.orthonormality = d.orthonormality.max(orthonormality_error(DMat3::from_quat(q)));
    }
    d
}

/// The issue-3 cases for `scene` (the report's scene). Pieces of 1 mm and 100 m and the single-
/// piece cases use synthetic boxes. `quick` shortens the runs for the test suite.
pub fn cases(scene: &Scene, quick: bool) -> Vec<Case> {
    let long = if quick { 0.6 } else { 2.0 };
    // The integrators' cases: the pieces' own motion, without contacts between them.
    let base = SimParams {
        piece_contacts: false,
        ..SimParams::default()
    };
    let world =
        |name: &str, parameters: String, dt: f64, duration: f64, scene: Scene, params: SimParams| Case {
            name: name.into(),
            parameters,
            dt,
            duration,
            dt_range: if params.piece_contacts {
                CONTACT_DT_RANGE
            } else {
                DT_RANGE
            },
            setup: Setup::World { scene, params },
        };
    let default_dt = base.dt();
    // The contact cases: the pieces colliding with each other, through the landing and settling.
    let contacts = SimParams {
        piece_contacts: true,
        ..base.clone()
    };
    let contact_time = if quick { 1.2 } else { 3.0 };
    // A sliver 1 m × 1 cm × 1 mm: principal moments in ratio ≈ 1 : 1e4 : 1e4, intermediate axis y.
    let sliver = synthetic::single_box(DVec3::new(0.0, 0.0, 100.0), DVec3::new(1.0, 0.01, 0.001));
    let brick = synthetic::single_box(DVec3::new(0.0, 0.0, 100.0), DVec3::new(0.3, 0.2, 0.1));
    let spinning = |name: &str, parameters: &str, scene: Scene, omega: DVec3| Case {
        name: name.into(),
        parameters: parameters.into(),
        dt: default_dt,
        duration: long,
        dt_range: DT_RANGE,
        setup: Setup::Body {
            scene,
            velocity: DVec3::ZERO,
            omega,
            gravity: 0.0,
            floor_z: 0.0,
        },
    };
    vec![
        world(
            "dt_1e-5",
            "scene defaults, dt = 1e-5 s".into(),
            1e-5,
            if quick { 0.3 } else { 1.5 },
            scene.clone(),
            base.clone(),
        ),
        world(
            "dt_1/24",
            "scene defaults, dt = 1/24 s (one step per frame)".into(),
            1.0 / 24.0,
            long,
            scene.clone(),
            base.clone(),
        ),
        spinning(
            "sliver_intermediate_axis",
            "1 m x 1 cm x 1 mm box (inertia ratio 1e4), 100 rad/s about the intermediate axis (+1e-4 off), no gravity",
            sliver,
            DVec3::new(1e-2, 100.0, 1e-2),
        ),
        spinning(
            "spin_1000",
            "0.3 x 0.2 x 0.1 m box, 1000 rad/s about (1,2,3), no gravity",
            brick,
            DVec3::new(1.0, 2.0, 3.0).normalize() * 1000.0,
        ),
        world(
            "gravity_0",
            "scene, gravity 0, v0 = 3 m/s down".into(),
            default_dt,
            long,
            scene.clone(),
            SimParams {
                gravity: 0.0,
                v0: 3.0,
                ..base.clone()
            },
        ),
        world(
            "gravity_1000",
            "scene, gravity 1000 m/s^2".into(),
            default_dt,
            if quick { 0.3 } else { 0.5 },
            scene.clone(),
            SimParams {
                gravity: 1000.0,
                ..base.clone()
            },
        ),
        world(
            "pieces_1mm",
            "synthetic cracked cube of side 1 mm, centre 1.5 m up".into(),
            default_dt,
            long,
            synthetic::cracked_cube(1e-3, DVec3::new(0.0, 0.0, 1.5)),
            base.clone(),
        ),
        world(
            "pieces_100m",
            "synthetic cracked cube of side 100 m, 10 m above the floor".into(),
            default_dt,
            long,
            synthetic::cracked_cube(100.0, DVec3::new(0.0, 0.0, 60.0)),
            base.clone(),
        ),
        world(
            "far_from_origin",
            "scene moved 1e5 m along x and y".into(),
            default_dt,
            long,
            synthetic::translated(scene, DVec3::new(1e5, 1e5, 0.0)),
            base.clone(),
        ),
        world(
            "stack",
            "5 boxes 24 x 20 x 10 cm stacked on the floor, no burst, spin or restitution, piece contacts"
                .into(),
            default_dt,
            contact_time,
            synthetic::boxes(
                "stack",
                &(0..5)
                    .map(|i| {
                        let f = f64::from(i);
                        let centre = DVec3::new(0.01 * (f % 2.0), -0.005 * f, 0.05 + 0.1 * f);
                        (format!("box_{i}"), centre, DVec3::new(0.24 - 0.02 * f, 0.2, 0.1))
                    })
                    .collect::<Vec<_>>(),
            ),
            SimParams {
                burst: 0.0,
                spin: 0.0,
                restitution: 0.0,
                ..contacts.clone()
            },
        ),
        world(
            "pile",
            "synthetic cracked cube of side 30 cm, 1.5 m up, piece contacts".into(),
            default_dt,
            contact_time,
            synthetic::cracked_cube(0.3, DVec3::new(0.0, 0.0, 1.5)),
            contacts.clone(),
        ),
        world(
            "fast_collision",
            "synthetic cracked cube of side 30 cm, 1.5 m up, gravity 1000 m/s^2 (lands at ~30 m/s), piece contacts".into(),
            default_dt,
            contact_time,
            synthetic::cracked_cube(0.3, DVec3::new(0.0, 0.0, 1.5)),
            SimParams {
                gravity: 1000.0,
                ..contacts.clone()
            },
        ),
        world(
            "slivers",
            "5 slabs 30 x 20 x 1 cm stacked 1.3 m up, piece contacts".into(),
            default_dt,
            contact_time,
            synthetic::boxes(
                "slivers",
                &(0..5)
                    .map(|i| {
                        let f = f64::from(i);
                        let centre = DVec3::new(0.0, 0.0, 1.305 + 0.01 * f);
                        (format!("slab_{i}"), centre, DVec3::new(0.3, 0.2, 0.01))
                    })
                    .collect::<Vec<_>>(),
            ),
            contacts.clone(),
        ),
        Case {
            name: "tunnelling".into(),
            parameters: "10 cm cube 1 m above the floor at 1000 m/s down (crosses it in one step)".into(),
            dt: default_dt,
            duration: long,
            dt_range: DT_RANGE,
            setup: Setup::Body {
                scene: synthetic::single_box(DVec3::new(0.0, 0.0, 1.0), DVec3::splat(0.1)),
                velocity: DVec3::new(0.0, 0.0, -1000.0),
                omega: DVec3::ZERO,
                gravity: base.gravity,
                floor_z: 0.0,
            },
        },
    ]
}
