//! The burst at impact: rebound, radial burst and spin, with seeded jitter.
//!
//! At impact every piece i gets
//!   v_i = (1 + ε_i) · [(0, 0, e·|v_impact|) + burst · (d_i/d_max) · r_i],
//!   ω_i = (1 + η_i) · spin · (ẑ × r_i),
//! where r_i is the horizontal unit vector from the object's centre of mass to the piece's, d_i that
//! horizontal distance, d_max the largest d_i, and ε_i, η_i are uniform in [−0.1, 0.1]. A piece
//! at the centre (d_i ≤ 1e-9 of the object's size) gets a seeded random direction for r_i; when
//! every piece is at the centre (one piece) each counts as outermost (d_i/d_max = 1).
//! The random numbers come from ChaCha8 seeded with `--seed`, three per piece in piece order.

use glam::DVec3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::body::Body;

/// Largest relative jitter of the burst velocity and of the spin.
pub const JITTER: f64 = 0.1;

/// The impact response, from the parameters of the same names.
#[derive(Debug, Clone, Copy)]
pub struct Burst {
    pub restitution: f64,
    pub burst: f64,
    pub spin: f64,
    pub seed: u64,
}

/// Mass-weighted centre and velocity of the bodies.
pub fn centre_of_mass(bodies: &[Body]) -> (DVec3, DVec3) {
    let total: f64 = bodies.iter().map(|b| b.mass).sum();
    let x = bodies.iter().map(|b| b.position() * b.mass).sum::<DVec3>() / total;
    let v = bodies.iter().map(|b| b.velocity() * b.mass).sum::<DVec3>() / total;
    (x, v)
}

/// Gives every body its velocity after an impact at speed `impact_speed`.
pub fn apply(bodies: &mut [Body], impact_speed: f64, burst: &Burst) {
    let (centre, _) = centre_of_mass(bodies);
    let horizontal = |b: &Body| (b.position() - centre) * DVec3::new(1.0, 1.0, 0.0);
    let d_max = bodies.iter().map(|b| horizontal(b).length()).fold(0.0, f64::max);
    let size = bodies
        .iter()
        .map(|b| (b.position() - centre).length() + b.radius())
        .fold(0.0, f64::max);
    let at_centre = 1e-9 * size;
    let mut rng = ChaCha8Rng::seed_from_u64(burst.seed);
    for body in bodies {
        let angle: f64 = rng.random_range(0.0..std::f64::consts::TAU);
        let jitter_v = 1.0 + rng.random_range(-JITTER..=JITTER);
        let jitter_w = 1.0 + rng.random_range(-JITTER..=JITTER);
        let offset = horizontal(body);
        let d = offset.length();
        let r = if d > at_centre {
            offset / d
        } else {
            DVec3::new(angle.cos(), angle.sin(), 0.0)
        };
        let ratio = if d_max > at_centre { d / d_max } else { 1.0 };
        let v = DVec3::new(0.0, 0.0, burst.restitution * impact_speed) + burst.burst * ratio * r;
        let omega = burst.spin * jitter_w * DVec3::Z.cross(r);
        body.set_velocity(v * jitter_v, omega);
    }
}
