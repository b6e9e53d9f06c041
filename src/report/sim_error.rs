//! Error of the simulation against its run time, per integrator and time step.
//!
//! Each run simulates the scene with one integrator and one dt for a fixed duration, times the
//! stepping alone, and measures (max over pieces and frames):
//!
//! * `position_before_impact`: the centre of mass against the exact parabola (all pieces share the
//!   free fall before impact). Explicit and semi-implicit Euler are first order here; rk4 is exact
//!   for a parabola, so its error is round-off.
//! * `position_flight`, `orientation_flight`: after impact, from each run's *own* post-impact
//!   state, while the piece is still in the air: the smooth part. The reference is the same state
//!   advanced by the simulation's own code at a step `refine` times smaller with rk4. Orientation
//!   uses the simulation's implicit-midpoint rotation whatever the integrator (second order).
//! * `position_after_impact`, `orientation_after_impact`: the same flight, but against a whole
//!   reference run with rk4 at the far smaller step `dt_min / refine`, at the same clock times.
//!   Impact is declared at a step, so its time is only known to O(dt): every integrator falls to
//!   first order, which is what these rows show.
//! * `position_with_contacts`, `orientation_with_contacts`: every frame after impact to the end,
//!   floor contacts included, against the same reference. Which corner of a tumbling piece lands
//!   first depends on everything before, so beyond the first contacts the trajectories diverge
//!   (chaos, not an integrator's fault) and the error saturates at the scene's size.
//! * `oscillator`: the integrators' step on x'' = −x (a force that is not constant, where rk4 is
//!   not exact), max error over one period: the textbook orders 1, 1 and 4.

use std::time::Instant;

use glam::{DQuat, DVec3};

use super::Run;
use super::reference::{free_flight_position, rotation_angle_between};
use crate::scene::Scene;
use crate::sim::contact::{self, Floor};
use crate::sim::{Body, Integrator, SimError, SimParams, World};

/// What to sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// Steps per frame of the runs (dt = 1 / (fps · substeps)).
    pub substeps: Vec<u32>,
    /// Simulated seconds per run.
    pub duration: f64,
    /// The reference step is the smallest dt divided by this.
    pub refine: u32,
}

pub const INTEGRATORS: [Integrator; 3] = [
    Integrator::ExplicitEuler,
    Integrator::SemiImplicitEuler,
    Integrator::Rk4,
];

/// Pose of every piece at one frame.
type Poses = Vec<(DVec3, DQuat)>;

/// One simulation run, with its per-frame poses and its measured errors.
struct Measured {
    wall_seconds: f64,
    /// Index of the first frame after impact (None: no impact in the run).
    impact_frame: Option<usize>,
    /// Per piece, the frame in which it first met the floor after impact.
    landing_frame: Vec<Option<usize>>,
    poses: Vec<Poses>,
    before_impact: f64,
    flight_position: f64,
    flight_orientation: f64,
}

/// Runs the sweep on `scene` with the non-numerical parameters of `base`.
pub fn sweep(scene: &Scene, base: &SimParams, sweep: &Sweep) -> Result<Vec<Run>, SimError> {
    let finest = *sweep.substeps.iter().max().unwrap_or(&1);
    let reference = simulate(
        scene,
        base,
        Integrator::Rk4,
        finest * sweep.refine,
        sweep.duration,
        1,
    )?;
    let mut runs = Vec::new();
    for integrator in INTEGRATORS {
        for &n in &sweep.substeps {
            let m = simulate(scene, base, integrator, n, sweep.duration, sweep.refine)?;
            let after = against_reference(&m, &reference);
            let dt = 1.0 / (base.fps * f64::from(n));
            let row = |kind, error| Run {
                kind,
                method: integrator.name(),
                dt_or_spp: dt,
                wall_seconds: m.wall_seconds,
                error,
            };
            runs.push(row("position_before_impact", m.before_impact));
            runs.push(row("position_flight", m.flight_position));
            runs.push(row("orientation_flight", m.flight_orientation));
            runs.push(row("position_after_impact", after.flight.0));
            runs.push(row("orientation_after_impact", after.flight.1));
            runs.push(row("position_with_contacts", after.all.0));
            runs.push(row("orientation_with_contacts", after.all.1));
        }
        runs.extend(oscillator(integrator, sweep.substeps.len()));
    }
    Ok(runs)
}

/// True when a piece is near the floor (within a tenth of its size) or its velocity changed by
/// more than gravity over the step (`v0` before it): a contact may have acted.
fn landing(body: &Body, v0: DVec3, dv_gravity: DVec3, floor_z: f64) -> bool {
    let near = body.lowest_z() <= floor_z + 0.1 * body.radius();
    let kicked = (body.velocity() - v0 - dv_gravity).length() > 1e-9 * (v0.length() + dv_gravity.length());
    near || kicked
}

/// Simulates `duration` seconds with `substeps` steps per frame. With `refine` > 1, it also
/// tracks each piece from its post-impact state with a `refine` times smaller rk4 step until the
/// piece lands (in either), for the flight errors.
fn simulate(
    scene: &Scene,
    base: &SimParams,
    integrator: Integrator,
    substeps: u32,
    duration: f64,
    refine: u32,
) -> Result<Measured, SimError> {
    let params = SimParams {
        integrator,
        substeps,
        ..base.clone()
    };
    let mut world = World::from_scene(scene, &params)?;
    let frames = (duration * params.fps).round() as usize;
    let g = DVec3::new(0.0, 0.0, -params.gravity);
    let dv_gravity = g * world.dt();
    let start: Vec<DVec3> = world.bodies().iter().map(Body::position).collect();
    let v0 = DVec3::new(0.0, 0.0, -params.v0);
    let floor = Floor {
        z: world.floor_z(),
        restitution: params.restitution,
        friction: params.friction,
    };
    let mut m = Measured {
        wall_seconds: wall_time(scene, &params, frames as u64 * u64::from(substeps))?,
        impact_frame: None,
        landing_frame: vec![None; start.len()],
        poses: vec![poses(&world)],
        before_impact: 0.0,
        flight_position: 0.0,
        flight_orientation: 0.0,
    };
    // Fine-step copies of the pieces from the impact on, and whether each is still in the air.
    let mut flight: Option<(Vec<Body>, Vec<bool>)> = None;
    for frame in 1..=frames {
        for _ in 0..substeps {
            let had_impact = world.impact().is_some();
            let velocities: Vec<DVec3> = world.bodies().iter().map(Body::velocity).collect();
            world.step();
            if !had_impact {
                if world.impact().is_some() && refine > 1 {
                    flight = Some((world.bodies().to_vec(), vec![true; world.bodies().len()]));
                }
                continue;
            }
            for ((body, v0), landed) in world.bodies().iter().zip(&velocities).zip(&mut m.landing_frame) {
                if landed.is_none() && landing(body, *v0, dv_gravity, floor.z) {
                    *landed = Some(frame);
                }
            }
            if let Some((copies, airborne)) = &mut flight {
                let h = world.dt() / f64::from(refine);
                for ((copy, landed), up) in copies
                    .iter_mut()
                    .zip(&m.landing_frame)
                    .zip(airborne.iter_mut())
                    .filter(|(_, up)| **up)
                {
                    let before = copy.velocity();
                    for _ in 0..refine {
                        contact::advance(copy, Integrator::Rk4, g, h, &floor);
                    }
                    *up = landed.is_none() && !landing(copy, before, dv_gravity, floor.z);
                }
            }
        }
        let t = frame as f64 / params.fps;
        if world.impact().is_none() {
            for (body, x0) in world.bodies().iter().zip(&start) {
                m.before_impact = m
                    .before_impact
                    .max((body.position() - free_flight_position(*x0, v0, g, t)).length());
            }
        } else if m.impact_frame.is_none() {
            m.impact_frame = Some(frame);
        }
        if let Some((copies, airborne)) = &flight {
            for ((body, copy), up) in world.bodies().iter().zip(copies).zip(airborne) {
                if *up {
                    m.flight_position = m
                        .flight_position
                        .max((body.position() - copy.position()).length());
                    m.flight_orientation = m
                        .flight_orientation
                        .max(rotation_angle_between(body.orientation(), copy.orientation()));
                }
            }
        }
        m.poses.push(poses(&world));
    }
    Ok(m)
}

/// Wall time of `steps` steps of a fresh world, nothing else measured: the fastest of at least
/// three repetitions (and of as many as fit in 50 ms), which removes most of the noise of a
/// shared machine, as benchmark tools do.
fn wall_time(scene: &Scene, params: &SimParams, steps: u64) -> Result<f64, SimError> {
    let world = World::from_scene(scene, params)?;
    Ok(fastest_of(|| {
        let mut w = world.clone();
        let t0 = Instant::now();
        for _ in 0..steps {
            w.step();
        }
        t0.elapsed().as_secs_f64()
    }))
}

/// The smallest of repeated timings of `run` (which returns its own elapsed seconds).
fn fastest_of(mut run: impl FnMut() -> f64) -> f64 {
    let (mut best, mut total, mut count) = (f64::INFINITY, 0.0, 0);
    while count < 3 || (total < 0.05 && count < 100) {
        let t = run();
        best = best.min(t);
        total += t;
        count += 1;
    }
    best
}

fn poses(world: &World) -> Poses {
    world
        .bodies()
        .iter()
        .map(|b| (b.position(), b.orientation()))
        .collect()
}

/// Max position and orientation differences against the reference run over the frames after
/// impact in both: `flight` while the piece has not yet landed in either run, `all` to the end.
struct AfterImpact {
    flight: (f64, f64),
    all: (f64, f64),
}

fn against_reference(run: &Measured, reference: &Measured) -> AfterImpact {
    let (Some(a), Some(b)) = (run.impact_frame, reference.impact_frame) else {
        return AfterImpact {
            flight: (f64::NAN, f64::NAN),
            all: (f64::NAN, f64::NAN),
        };
    };
    let mut out = AfterImpact {
        flight: (0.0, 0.0),
        all: (0.0, 0.0),
    };
    for (frame, (p, r)) in run.poses.iter().zip(&reference.poses).enumerate().skip(a.max(b)) {
        for (i, ((x, q), (xr, qr))) in p.iter().zip(r).enumerate() {
            let e = ((*x - *xr).length(), rotation_angle_between(*q, *qr));
            out.all = (out.all.0.max(e.0), out.all.1.max(e.1));
            let landed = |m: &Measured| m.landing_frame[i].is_some_and(|f| f <= frame);
            if !landed(run) && !landed(reference) {
                out.flight = (out.flight.0.max(e.0), out.flight.1.max(e.1));
            }
        }
    }
    out
}

/// The harmonic oscillator x'' = −x from x = 1, v = 0 over one period 2π, with 32, 64, ... steps
/// (as many step sizes as the sweep has): max error against cos t, and the wall time of the steps.
fn oscillator(integrator: Integrator, count: usize) -> Vec<Run> {
    (0..count)
        .map(|k| {
            let steps = 32usize << k;
            let h = std::f64::consts::TAU / steps as f64;
            let integrate = || {
                let (mut x, mut v) = (DVec3::X, DVec3::ZERO);
                let mut states = Vec::with_capacity(steps);
                for _ in 0..steps {
                    (x, v) = crate::sim::integrator::step(integrator, x, v, h, |x, _| -x);
                    states.push(x.x);
                }
                states
            };
            let wall_seconds = fastest_of(|| {
                let t0 = Instant::now();
                std::hint::black_box(integrate());
                t0.elapsed().as_secs_f64()
            });
            let states = integrate();
            let error = states
                .iter()
                .enumerate()
                .map(|(i, x)| (x - ((i + 1) as f64 * h).cos()).abs())
                .fold(0.0, f64::max);
            Run {
                kind: "oscillator",
                method: integrator.name(),
                dt_or_spp: h,
                wall_seconds,
                error,
            }
        })
        .collect()
}
