//! Solve: sequential impulses (projected Gauss–Seidel) over the contacts of one island.
//!
//! Each contact is a point p where body A touches body B (B may be the floor, which does not
//! move), with a unit normal n from B to A. The relative velocity of the two points is
//! u = (v_A + ω_A × r_A) − (v_B + ω_B × r_B) (r the offsets of p from the centres of mass); an
//! impulse j at p changes it by K·j, K the effective-mass matrix. Each sweep visits every
//! contact once and changes its accumulated impulse so that its own constraint holds given the
//! others (Gauss–Seidel), then clamps the accumulation (projection):
//!
//! * **normal**: u·n ≥ target, with the accumulated normal impulse λ_n ≥ 0 (contacts push, never
//!   pull). The target is −gap/dt for a contact not yet touching (a *speculative* contact: the
//!   pieces may approach until they touch at the end of the step, not further, so nothing
//!   tunnels), 0 for a touching one, and e·(approach speed) for one that hits faster than gravity
//!   alone brings it in two steps (restitution e with a velocity threshold);
//! * **friction**: the tangential velocity is brought to 0 with the tangential accumulation kept in
//!   Coulomb's cone |λ_t| ≤ μ λ_n (two tangent rows, the pair projected onto the disc).
//!
//! Accumulated impulses from the last step start the sweeps (warm starting), so a resting pile
//! needs few. Penetration beyond a slop is removed by split impulses: a second, normal-only
//! solve on pseudo-velocities that move the pieces apart by a fraction of the depth in the step
//! and are then forgotten, so that position correction adds no kinetic energy.
//!
//! This module's sweeps are the plain reference, one row at a time as the equations above read;
//! [`fast`] does the same sweeps four rows at a time in vector lanes. Both visit the rows in the
//! order of [`batches`], so they differ by rounding only ([`Sweeps`] chooses; the fast one is
//! the default).

pub(crate) mod batches;
pub(crate) mod fast;
pub(crate) mod lane;

use glam::{DMat3, DVec3};

/// Sweeps over the contacts (velocities, then positions).
pub(crate) const VELOCITY_ITERATIONS: usize = 16;
pub(crate) const POSITION_ITERATIONS: usize = 8;
/// The fraction of the penetration beyond the slop removed per step.
const BAUMGARTE: f64 = 0.5;

/// A body as the solver sees it: inverse mass and inertia, velocities and the angular
/// momentum the impulses have added.
#[derive(Debug, Clone, Copy)]
pub(crate) struct SolverBody {
    pub inv_mass: f64,
    pub inv_inertia: DMat3,
    pub v: DVec3,
    pub w: DVec3,
    /// Angular momentum before the solve; the impulses' torques are added in `dl`.
    pub l0: DVec3,
    pub dl: DVec3,
    /// Pseudo-velocities of the position correction.
    pub vp: DVec3,
    pub wp: DVec3,
}

impl SolverBody {
    /// Kinetic energy: ½ m v² + ½ L·ω.
    pub(crate) fn kinetic_energy(&self) -> f64 {
        0.5 * self.v.length_squared() / self.inv_mass + 0.5 * (self.l0 + self.dl).dot(self.w)
    }
}

/// One contact point between body `a` and body `b` (`None`: the floor).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Row {
    pub a: usize,
    pub b: Option<usize>,
    pub ra: DVec3,
    pub rb: DVec3,
    pub n: DVec3,
    pub t: [DVec3; 2],
    pub mass_n: f64,
    pub mass_t: [f64; 2],
    /// Lowest normal speed after the solve, and the same without restitution.
    pub target: f64,
    plain_target: f64,
    /// Separation speed of the position correction (negative for a bounce that began before
    /// the contact was reached: see [`Row::new`]).
    pub push: f64,
    /// Whether the position correction is an equality (a bounce's lag), not a push ≥ 0.
    pub lag: bool,
    /// Accumulated impulses: normal, tangential, and the position correction's.
    pub jn: f64,
    pub jt: [f64; 2],
    pub jp: f64,
}

impl Row {
    /// A contact at offsets `ra`, `rb` with normal `n` (from b to a), its gap `gap` (negative:
    /// penetration), the restitution `e` if it bounces (for approach speeds above
    /// `bounce_threshold`; `fall` is the acceleration along −n that gravity gives the pair's
    /// relative motion), `slop` the penetration left alone, and the warm-start impulse (normal,
    /// tangential vector).
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn new(
        bodies: &[SolverBody],
        (a, b): (usize, Option<usize>),
        (ra, rb): (DVec3, DVec3),
        n: DVec3,
        gap: f64,
        restitution: f64,
        (bounce_threshold, fall): (f64, f64),
        slop: f64,
        h: f64,
        warm: (f64, DVec3),
    ) -> Row {
        let (t1, t2) = n.any_orthonormal_pair();
        let mut row = Row {
            a,
            b,
            ra,
            rb,
            n,
            t: [t1, t2],
            mass_n: 0.0,
            mass_t: [0.0; 2],
            target: 0.0,
            plain_target: 0.0,
            push: 0.0,
            lag: false,
            jn: warm.0.max(0.0),
            jt: [warm.1.dot(t1), warm.1.dot(t2)],
            jp: 0.0,
        };
        row.mass_n = row.effective_mass(bodies, n);
        row.mass_t = [row.effective_mass(bodies, t1), row.effective_mass(bodies, t2)];
        let approach = -row.relative_velocity(bodies, false).dot(n);
        // Speculative: close the gap within the step, no further.
        row.target = if gap > 0.0 { -gap / h } else { 0.0 };
        row.plain_target = row.target;
        row.push = BAUMGARTE * (-gap - slop).max(0.0) / h;
        // A hit: the contact is reached within the step faster than gravity brings it.
        if approach > bounce_threshold && gap < approach * h {
            // The step is solved at its end, but the points meet within it: at t_c, with the
            // speed v_c, after which they part at e·v_c, slowed by `fall` (the acceleration
            // that closes the contact, g for the floor, 0 between two falling pieces) for the
            // rest τ = h − t_c. The bounce's velocity is that exact end speed; the position
            // correction moves the point (pseudo-velocity, no energy) from where the bounce
            // alone would leave it (gap + h·target) to where the exact motion ends
            // (e·v_c·τ − ½·fall·τ²), so the rebound starts from the contact.
            let start = approach - fall * h;
            let (t_c, v_c) = if gap <= 0.0 {
                (0.0, start.max(0.0))
            } else {
                let v_c = (start * start + 2.0 * fall * gap).sqrt();
                (2.0 * gap / (start + v_c), v_c)
            };
            let tau = h - t_c;
            let bounce = restitution * v_c - fall * tau;
            if bounce > row.target {
                row.target = bounce;
                if gap > 0.0 {
                    let end = restitution * v_c * tau - 0.5 * fall * tau * tau;
                    row.push = (end - gap - h * bounce) / h;
                    row.lag = true;
                }
            }
        }
        row
    }

    /// 1 / (d·K·d): the impulse along d per unit of velocity change along d.
    fn effective_mass(&self, bodies: &[SolverBody], d: DVec3) -> f64 {
        let part = |body: &SolverBody, r: DVec3| {
            let rd = r.cross(d);
            body.inv_mass + (body.inv_inertia * rd).dot(rd)
        };
        let mut k = part(&bodies[self.a], self.ra);
        if let Some(b) = self.b {
            k += part(&bodies[b], self.rb);
        }
        1.0 / k
    }

    /// Velocity of A's point relative to B's (pseudo-velocities if `pseudo`).
    fn relative_velocity(&self, bodies: &[SolverBody], pseudo: bool) -> DVec3 {
        let at = |body: &SolverBody, r: DVec3| {
            if pseudo {
                body.vp + body.wp.cross(r)
            } else {
                body.v + body.w.cross(r)
            }
        };
        let mut u = at(&bodies[self.a], self.ra);
        if let Some(b) = self.b {
            u -= at(&bodies[b], self.rb);
        }
        u
    }

    /// Applies the impulse `j` to A at its point and −j to B.
    /// One projected Gauss–Seidel update of a normal impulse accumulated so far as `total`:
    /// the impulse that brings the normal (pseudo-)velocity to `target`, kept ≥ 0 (a contact
    /// only pushes), applied to the bodies. Returns the new total.
    fn push_along_normal(&self, bodies: &mut [SolverBody], total: f64, target: f64, pseudo: bool) -> f64 {
        let un = self.relative_velocity(bodies, pseudo).dot(self.n);
        let new = (total + self.mass_n * (target - un)).max(0.0);
        self.apply(bodies, self.n * (new - total), pseudo);
        new
    }

    fn apply(&self, bodies: &mut [SolverBody], j: DVec3, pseudo: bool) {
        let push = |body: &mut SolverBody, r: DVec3, j: DVec3| {
            let torque = r.cross(j);
            if pseudo {
                body.vp += j * body.inv_mass;
                body.wp += body.inv_inertia * torque;
            } else {
                body.v += j * body.inv_mass;
                body.w += body.inv_inertia * torque;
                body.dl += torque;
            }
        };
        push(&mut bodies[self.a], self.ra, j);
        if let Some(b) = self.b {
            push(&mut bodies[b], self.rb, -j);
        }
    }

    /// The row made perfectly inelastic and not warm started, for a solve done again.
    pub(crate) fn without_restitution(&mut self) {
        self.target = self.plain_target;
        if self.lag {
            (self.push, self.lag) = (0.0, false);
        }
        (self.jn, self.jt) = (0.0, [0.0; 2]);
    }

    /// The accumulated impulse as a vector.
    pub(crate) fn impulse(&self) -> DVec3 {
        self.n * self.jn + self.t[0] * self.jt[0] + self.t[1] * self.jt[1]
    }
}

/// Which implementation of the sweeps a solve uses: the plain one of this module, or
/// [`fast`]'s (the same sweeps over Jacobians made once per solve).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Sweeps {
    Reference,
    #[default]
    Fast,
}

/// Solves one island's contacts: the velocities from `start` (warm started from the rows'
/// impulses), done again without restitution and warm start if they would end with more kinetic
/// energy than they began with (sequential impulses with restitution can, for several points at
/// once), then the position correction. Returns the bodies after the solve.
pub(crate) fn solve(
    start: &[SolverBody],
    rows: &mut [Row],
    friction: f64,
    sweeps: Sweeps,
) -> Vec<SolverBody> {
    // Both implementations visit the rows in the batches' order.
    let (order, starts) = batches::batches(start.len(), rows.iter().map(|r| (r.a, r.b)));
    match sweeps {
        Sweeps::Fast => {
            let fast = fast::Solver::new(start, rows, &order, &starts);
            solve_with(
                start,
                rows,
                |bodies, rows| fast.velocities(bodies, rows, friction),
                |bodies, rows| fast.positions(bodies, rows),
            )
        }
        Sweeps::Reference => {
            let mut ordered: Vec<Row> = order.iter().map(|&k| rows[k]).collect();
            let solved = solve_with(
                start,
                &mut ordered,
                |bodies, rows| solve_velocities(bodies, rows, friction),
                solve_positions,
            );
            for (&k, row) in order.iter().zip(ordered) {
                rows[k] = row;
            }
            solved
        }
    }
}

/// [`solve`] by the sweeps `velocities` and `positions`.
fn solve_with(
    start: &[SolverBody],
    rows: &mut [Row],
    velocities: impl Fn(&mut [SolverBody], &mut [Row]),
    positions: impl Fn(&mut [SolverBody], &mut [Row]),
) -> Vec<SolverBody> {
    let mut solved = start.to_vec();
    velocities(&mut solved, rows);
    let energy = |s: &[SolverBody]| s.iter().map(SolverBody::kinetic_energy).sum::<f64>();
    if energy(&solved) > energy(start) * (1.0 + 1e-12) {
        solved = start.to_vec();
        for row in rows.iter_mut() {
            row.without_restitution();
        }
        velocities(&mut solved, rows);
    }
    positions(&mut solved, rows);
    solved
}

/// The warm start clamped to this step's friction cone.
fn clamp_warm_start(row: &mut Row, friction: f64) {
    let jt = DVec3::new(row.jt[0], row.jt[1], 0.0);
    let limit = friction * row.jn;
    let jt = if jt.length() > limit {
        jt * (limit / jt.length())
    } else {
        jt
    };
    row.jt = [jt.x, jt.y];
}

/// Applies the warm-start impulses, then sweeps.
pub(crate) fn solve_velocities(bodies: &mut [SolverBody], rows: &mut [Row], friction: f64) {
    for row in rows.iter_mut() {
        clamp_warm_start(row, friction);
        row.apply(bodies, row.impulse(), false);
    }
    for _ in 0..VELOCITY_ITERATIONS {
        for row in rows.iter_mut() {
            // Normal: u·n ≥ target, λ_n ≥ 0.
            row.jn = row.push_along_normal(bodies, row.jn, row.target, false);
            // Friction: stop the sliding within the cone |λ_t| ≤ μ λ_n.
            let u = row.relative_velocity(bodies, false);
            let mut jt = [
                row.jt[0] - row.mass_t[0] * u.dot(row.t[0]),
                row.jt[1] - row.mass_t[1] * u.dot(row.t[1]),
            ];
            let (norm, limit) = ((jt[0] * jt[0] + jt[1] * jt[1]).sqrt(), friction * row.jn);
            if norm > limit {
                jt = [jt[0] * limit / norm, jt[1] * limit / norm];
            }
            let dt = row.t[0] * (jt[0] - row.jt[0]) + row.t[1] * (jt[1] - row.jt[1]);
            row.jt = jt;
            row.apply(bodies, dt, false);
        }
    }
}

/// The position correction: pseudo-velocities that separate penetrating contacts at their
/// `push` speed (normal only, no friction, no restitution).
pub(crate) fn solve_positions(bodies: &mut [SolverBody], rows: &mut [Row]) {
    if rows.iter().all(|r| r.push == 0.0) {
        return;
    }
    for _ in 0..POSITION_ITERATIONS {
        for row in rows.iter_mut() {
            row.jp = if row.lag {
                // An equality: the point moves by exactly its lag (a pull is allowed).
                let un = row.relative_velocity(bodies, true).dot(row.n);
                let new = row.jp + row.mass_n * (row.push - un);
                row.apply(bodies, row.n * (new - row.jp), true);
                new
            } else {
                row.push_along_normal(bodies, row.jp, row.push, true)
            };
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ball(m: f64, v: DVec3) -> SolverBody {
        SolverBody {
            inv_mass: 1.0 / m,
            inv_inertia: DMat3::IDENTITY * (1.0 / (0.4 * m)),
            v,
            w: DVec3::ZERO,
            l0: DVec3::ZERO,
            dl: DVec3::ZERO,
            vp: DVec3::ZERO,
            wp: DVec3::ZERO,
        }
    }

    #[test]
    fn a_central_hit_conserves_momentum_and_leaves_at_e_times_the_approach() {
        // Newton's law of restitution for a central impact of masses 1 and 3.
        for e in [0.0, 0.4, 0.9] {
            // Body 0 on the left moving right, body 1 on its right moving left: they approach at 3 m/s.
            let mut bodies = vec![
                ball(1.0, DVec3::new(2.0, 0.0, 0.0)),
                ball(3.0, DVec3::new(-1.0, 0.0, 0.0)),
            ];
            // The normal points from b (body 0) to a (body 1).
            let n = DVec3::X;
            let mut rows = [Row::new(
                &bodies,
                (1, Some(0)),
                (DVec3::new(-0.5, 0.0, 0.0), DVec3::new(0.5, 0.0, 0.0)),
                n,
                0.0,
                e,
                (0.01, 0.0),
                1e-4,
                1e-3,
                (0.0, DVec3::ZERO),
            )];
            let p0 = bodies[0].v / bodies[0].inv_mass + bodies[1].v / bodies[1].inv_mass;
            solve_velocities(&mut bodies, &mut rows, 0.5);
            let p1 = bodies[0].v / bodies[0].inv_mass + bodies[1].v / bodies[1].inv_mass;
            assert!((p1 - p0).length() < 1e-12, "{p0} {p1}");
            let separation = bodies[1].v.x - bodies[0].v.x;
            assert!((separation - e * 3.0).abs() < 1e-9, "e {e}: {separation}");
        }
    }
}
