//! Broad phase: the pairs of pieces that could touch within the step.
//!
//! Each piece is bounded over the step by a sphere about its centre of mass: its radius (the
//! farthest vertex) plus its reach, how far any of its points can move in the step (see
//! [`reach`]). Sweep and prune along x over the spheres' extents gives the candidate pairs,
//! which the spheres then filter. Two pieces asleep make no pair: neither moves.

use glam::DVec3;

use crate::sim::body::Body;

/// How far any point of `body` can move in a step of `h` (plus a margin of a thousandth of its
/// size, so that contacts are found just before they touch): the centre moves by at most
/// (|v| + g·h)·h, a vertex turns by at most |ω|·r·h.
pub(crate) fn reach(body: &Body, gravity: f64, h: f64) -> f64 {
    if body.is_asleep() {
        return 1e-3 * body.radius();
    }
    let speed = body.velocity().length() + gravity * h + body.angular_velocity().length() * body.radius();
    speed * h + 1e-3 * body.radius()
}

/// The candidate pairs (i < j, ascending) among `bodies`, whose reaches are `reach`, into `pairs`.
pub(crate) fn pairs(
    bodies: &[Body],
    reach: &[f64],
    order: &mut Vec<(f64, u32)>,
    pairs: &mut Vec<(u32, u32)>,
) {
    pairs.clear();
    order.clear();
    let bound = |i: usize| bodies[i].radius() + reach[i];
    order.extend((0..bodies.len()).map(|i| (bodies[i].position().x - bound(i), i as u32)));
    order.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    for (k, &(_, i)) in order.iter().enumerate() {
        let i = i as usize;
        let (ci, ri) = (bodies[i].position(), bound(i));
        let end = ci.x + ri;
        for &(lo, j) in &order[k + 1..] {
            if lo > end {
                break;
            }
            let j = j as usize;
            if bodies[i].is_asleep() && bodies[j].is_asleep() {
                continue;
            }
            let (cj, rj) = (bodies[j].position(), bound(j));
            if spheres_overlap(ci, ri, cj, rj) {
                pairs.push((i.min(j) as u32, i.max(j) as u32));
            }
        }
    }
    pairs.sort_unstable();
}

fn spheres_overlap(a: DVec3, ra: f64, b: DVec3, rb: f64) -> bool {
    a.distance_squared(b) <= (ra + rb) * (ra + rb)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::flight::tests::cuboid;

    fn cube_at(x: DVec3) -> Body {
        cuboid(DVec3::splat(0.5), glam::DQuat::IDENTITY, x)
    }

    #[test]
    fn sweep_and_prune_finds_the_pairs_a_test_of_every_pair_finds() {
        // A scattered cloud: compare with the O(n²) test of every pair.
        let mut rng = 12345u64;
        let mut next = || {
            rng = rng
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (rng >> 11) as f64 / (1u64 << 53) as f64
        };
        let bodies: Vec<Body> = (0..60)
            .map(|_| cube_at(DVec3::new(next() * 8.0, next() * 4.0, next() * 4.0)))
            .collect();
        let reach: Vec<f64> = bodies.iter().map(|_| 0.05).collect();
        let mut found = Vec::new();
        pairs(&bodies, &reach, &mut Vec::new(), &mut found);
        let mut all = Vec::new();
        for i in 0..bodies.len() {
            for j in i + 1..bodies.len() {
                let (ri, rj) = (bodies[i].radius() + 0.05, bodies[j].radius() + 0.05);
                if spheres_overlap(bodies[i].position(), ri, bodies[j].position(), rj) {
                    all.push((i as u32, j as u32));
                }
            }
        }
        assert!(!all.is_empty() && all.len() < 60 * 59 / 2);
        assert_eq!(found, all);
    }
}
