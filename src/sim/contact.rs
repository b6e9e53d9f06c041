//! The floor: impulse contact at the lowest vertices, with restitution and Coulomb friction.
//!
//! A piece is a rigid body against the infinite plane z = floor (pieces do not collide with each
//! other). Each step of a flying piece is first tried as free flight. If that would carry a
//! vertex below the floor, the step is redone in parts:
//!
//! * **Impact.** While the piece is clear of the floor, it flies only up to the estimated time of
//!   impact (the lowest point's height interpolated over the step), where the touching vertices
//!   get restitution impulses; the rest of the step continues from there. A piece fast enough to
//!   cross the floor in one step is stopped at the floor the same way: no tunnelling.
//! * **Contact.** A piece touching the floor takes a velocity-level step: gravity is added to the
//!   velocity, impulses make every vertex that would reach the floor within the step arrive at
//!   most at it (normal speed ≥ −gap/dt), bounce when it approaches faster than gravity alone
//!   could make it in two steps, and friction stops sliding within the cone |j_t| ≤ μ j_n; then
//!   the piece moves with the new velocity. An impulse acts on velocities only, so there is no
//!   spring to make it stiff, and a piece resting on its face gets exactly zero normal velocity.
//!
//! Impulses are solved by projected Gauss–Seidel over the contact vertices (accumulated impulses
//! kept ≥ 0, friction projected onto the cone). A single-point impulse with 0 ≤ e < 1 and a
//! friction impulse that only stops sliding remove kinetic energy; if a multi-point solve ever
//! ends with more kinetic energy than it started with, it is redone perfectly inelastic.
//! Whatever rounding leaves below the floor is lifted out (a position fix of order 1e-12 m).
//!
//! A piece that has been slow (speed and rim speed |ω|·r below 1 % of √(g·r)) and touching for
//! [`SLEEP_TIME`] goes to sleep: its velocity is zeroed and it is not moved again, so resting
//! pieces do not jitter.

use glam::{DVec2, DVec3};

use super::Integrator;
use super::body::Body;

/// Seconds of calm contact after which a piece is put to rest.
pub const SLEEP_TIME: f64 = 0.3;
/// Gauss–Seidel sweeps over the contacts.
const ITERATIONS: usize = 12;
/// Time-of-impact refinements per step before a plain contact step takes over.
const MAX_EVENTS: usize = 4;

/// The floor and its material.
#[derive(Debug, Clone, Copy)]
pub struct Floor {
    pub z: f64,
    pub restitution: f64,
    pub friction: f64,
}

/// One contact vertex: offset from the centre of mass (world axes) and the normal speed the
/// solve aims for.
#[derive(Clone, Copy)]
struct Contact {
    r: DVec3,
    target: f64,
}

/// Advances a flying piece by `h` under `gravity`, with the floor.
pub fn advance(body: &mut Body, integrator: Integrator, gravity: DVec3, h: f64, floor: &Floor) {
    if body.asleep {
        return;
    }
    // Heights closer than this to the floor count as touching.
    let slop = 1e-9 * body.radius().max(1e-3);
    let mut remaining = h;
    for event in 0..=MAX_EVENTS {
        let start = body.state();
        body.fly(integrator, gravity, remaining);
        if body.x.z - body.radius() > floor.z + slop {
            body.calm = 0.0;
            return;
        }
        let end_gap = body.lowest_z() - floor.z;
        if end_gap >= 0.0 {
            update_calm(body, gravity, remaining, end_gap <= slop);
            return;
        }
        body.set_state(start);
        let gap = body.lowest_z() - floor.z;
        if gap <= slop || event == MAX_EVENTS {
            break;
        }
        // Fly to the estimated time of impact and bounce there.
        let s = gap / (gap - end_gap);
        body.fly(integrator, gravity, s * remaining);
        remaining -= s * remaining;
        lift(body, floor.z);
        let tolerance = slop.max(1e-3 * body.radius());
        let contacts = touching(body, floor.z, tolerance, |_, u| {
            Some(bounce_target(u, 0.0, floor))
        });
        solve(body, &contacts, floor);
        body.calm = 0.0;
    }
    contact_step(body, gravity, remaining, floor, slop);
}

/// The velocity-level step of a piece touching the floor (semi-implicit: gravity, impulses, move).
fn contact_step(body: &mut Body, gravity: DVec3, h: f64, floor: &Floor, slop: f64) {
    body.v += gravity * h;
    // Approach speeds below what gravity builds in two steps are resting contact, not impacts.
    let resting_speed = 2.0 * gravity.length() * h;
    let contacts = touching(body, floor.z, f64::INFINITY, |gap, u| {
        // A vertex whose gap stays open over the step is not in contact.
        (gap + h * u < slop).then(|| bounce_target(u, resting_speed, floor).max(-gap.max(0.0) / h))
    });
    solve(body, &contacts, floor);
    body.x += body.v * h;
    if body.l != DVec3::ZERO {
        body.q = super::rotation::free_rotation(body.q, body.l, body.inv_principal(), h);
    }
    lift(body, floor.z);
    update_calm(body, gravity, h, true);
}

/// The normal speed a vertex approaching at `u` (< 0 approaching) should leave with.
fn bounce_target(u: f64, resting_speed: f64, floor: &Floor) -> f64 {
    if u < -resting_speed {
        -floor.restitution * u
    } else {
        0.0
    }
}

/// The vertices within `tolerance` of the floor for which `target(gap, normal speed)` gives a
/// target normal speed.
fn touching(
    body: &Body,
    floor_z: f64,
    tolerance: f64,
    target: impl Fn(f64, f64) -> Option<f64>,
) -> Vec<Contact> {
    let omega = body.angular_velocity();
    body.offsets()
        .filter_map(|r| {
            let gap = body.x.z + r.z - floor_z;
            if gap > tolerance {
                return None;
            }
            let u = body.v.z + omega.cross(r).z;
            target(gap, u).map(|target| Contact { r, target })
        })
        .collect()
}

/// Projected Gauss–Seidel on the contact impulses; falls back to inelastic targets if the
/// restitution solve would add kinetic energy.
fn solve(body: &mut Body, contacts: &[Contact], floor: &Floor) {
    if contacts.is_empty() {
        return;
    }
    let before = (body.v, body.l, body.kinetic_energy());
    sweep(body, contacts, floor.friction);
    if body.kinetic_energy() > before.2 * (1.0 + 1e-12) {
        (body.v, body.l) = (before.0, before.1);
        let inelastic: Vec<Contact> = contacts
            .iter()
            .map(|c| Contact {
                r: c.r,
                target: c.target.min(0.0),
            })
            .collect();
        sweep(body, &inelastic, floor.friction);
    }
}

fn sweep(body: &mut Body, contacts: &[Contact], friction: f64) {
    let inv_m = 1.0 / body.mass;
    let inv_i = body.inv_inertia();
    // Effective inverse mass of a contact along direction d: 1/m + (r×d)·I⁻¹(r×d).
    let k = |r: DVec3, d: DVec3| {
        let rd = r.cross(d);
        inv_m + rd.dot(inv_i * rd)
    };
    let eff: Vec<DVec3> = contacts
        .iter()
        .map(|c| DVec3::new(k(c.r, DVec3::X), k(c.r, DVec3::Y), k(c.r, DVec3::Z)))
        .collect();
    let mut normal = vec![0.0; contacts.len()];
    let mut tangent = vec![DVec2::ZERO; contacts.len()];
    let apply = |body: &mut Body, r: DVec3, j: DVec3| {
        body.v += j * inv_m;
        body.l += r.cross(j);
    };
    for _ in 0..ITERATIONS {
        for (i, c) in contacts.iter().enumerate() {
            let speed = |body: &Body| body.v + (inv_i * body.l).cross(c.r);
            let u = speed(body);
            let total = (normal[i] + (c.target - u.z) / eff[i].z).max(0.0);
            let dn = total - normal[i];
            normal[i] = total;
            apply(body, c.r, DVec3::new(0.0, 0.0, dn));
            let u = speed(body);
            let wanted = tangent[i] - DVec2::new(u.x / eff[i].x, u.y / eff[i].y);
            let limit = friction * normal[i];
            let clamped = if wanted.length() > limit {
                wanted.normalize_or_zero() * limit
            } else {
                wanted
            };
            let dt = clamped - tangent[i];
            tangent[i] = clamped;
            apply(body, c.r, DVec3::new(dt.x, dt.y, 0.0));
        }
    }
}

/// Moves the piece up so that no vertex is below the floor.
fn lift(body: &mut Body, floor_z: f64) {
    let depth = floor_z - body.lowest_z();
    if depth > 0.0 {
        body.x.z += depth;
    }
}

fn update_calm(body: &mut Body, gravity: DVec3, h: f64, touching: bool) {
    let limit = 0.01 * (gravity.length() * body.radius()).sqrt();
    let slow = body.v.length() < limit && body.angular_velocity().length() * body.radius() < limit;
    if touching && slow {
        body.calm += h;
        if body.calm >= SLEEP_TIME {
            body.asleep = true;
            body.v = DVec3::ZERO;
            body.l = DVec3::ZERO;
        }
    } else {
        body.calm = 0.0;
    }
}
