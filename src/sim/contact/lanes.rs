//! The first sweeps of many contact solves at once, one solve per lane of vector registers.
//!
//! A solve's sweeps are one long dependent chain (each contact update starts from the velocities
//! the last one left, through a square root and two divisions), so a core running one solve
//! waits on the chain's latency most of the time. Pieces do not interact: the solves of
//! different pieces can run side by side. Here [`LANES`] solves sweep in lockstep, contact `i` of
//! every lane in one element-wise loop over the lanes (vector instructions), each lane doing
//! exactly the operations of [`Sweeps::update`] in the same order (glam's, written out for one
//! lane), so it gives the same bits. The update's branches become selects: both sides are
//! computed, each lane keeps the one its own data chose (a branch would be mispredicted for
//! some lane most of the time), and a lane whose solve has fewer contacts, or none, keeps its
//! state as it was. The bookkeeping at the end of a sweep (stopping, stalling, the acceleration's
//! mixing) is each lane's own scalar [`Sweeps::end_sweep_with`]; a lane whose solve stops takes
//! the next one. The solves come sorted by their number of contacts, so that the lanes sweeping
//! together mostly have as many.
//!
//! Four lanes measured best (the benchmark, 1,000 pieces, ~50 solves a step: eight, in two
//! halves of four, left more lanes idle and were slower; so was a second group of four lanes
//! with its own solves, interleaved with the first).

use glam::{DMat3, DVec2, DVec3};

use super::super::body::Body;
use super::{FIRST_MIX, Sweeps, Waiting};

/// Solves swept together.
const LANES: usize = 4;
/// Most contacts of a solve swept in lanes (the lanes' rows are kept for this many).
pub(super) const MAX_CONTACTS: usize = 32;

type Lanes = [f64; LANES];
type Lanes3 = [Lanes; 3];

/// Contact `i` of every lane: its offset and target, its row (see [`super::Row`]), by
/// coordinate and lane.
#[derive(Clone, Copy, Default)]
struct LaneRow {
    r: Lanes3,
    target: Lanes,
    k_normal: Lanes3,
    /// K⁻¹ and I⁻¹[r]× by column.
    k_inv: [Lanes3; 3],
    inv_k: Lanes3,
    response: [Lanes3; 3],
    j: Lanes3,
    last_sweep: Lanes3,
    last_step: Lanes3,
    moved: Lanes3,
}

const ZERO3: Lanes3 = [[0.0; LANES]; 3];

/// What the updates change of each lane's solve between two sweeps' ends.
struct LaneState {
    v: Lanes3,
    omega: Lanes3,
    inv_m: Lanes,
    residual2: Lanes,
    secant: [Lanes; 2],
}

/// Lane `k` of a vector, matrix (by column), and back.
fn get(a: &Lanes3, k: usize) -> DVec3 {
    DVec3::new(a[0][k], a[1][k], a[2][k])
}

fn set(a: &mut Lanes3, k: usize, x: DVec3) {
    (a[0][k], a[1][k], a[2][k]) = (x.x, x.y, x.z);
}

fn get_m(a: &[Lanes3; 3], k: usize) -> DMat3 {
    DMat3::from_cols(get(&a[0], k), get(&a[1], k), get(&a[2], k))
}

fn set_m(a: &mut [Lanes3; 3], k: usize, m: DMat3) {
    set(&mut a[0], k, m.x_axis);
    set(&mut a[1], k, m.y_axis);
    set(&mut a[2], k, m.z_axis);
}

/// `if b { x } else { y }`, both computed: in the loop over the lanes, which the compiler
/// vectorises, it is a vector select, not a branch.
#[inline(always)]
fn pick(b: bool, x: f64, y: f64) -> f64 {
    if b { x } else { y }
}

#[inline(always)]
fn pick3(b: bool, x: DVec3, y: DVec3) -> DVec3 {
    DVec3::new(pick(b, x.x, y.x), pick(b, x.y, y.y), pick(b, x.z, y.z))
}

/// The largest of `r` and `e2` as [`Sweeps::raise`] keeps it.
#[inline(always)]
fn raise(r: f64, e2: f64) -> f64 {
    pick(e2 > r, e2, r)
}

/// Contact `row` of every lane updated as [`Sweeps::update`] updates it, where `valid` (the
/// lane's solve has that contact); `mix`: the lane's sweep keeps the steps for the acceleration.
#[inline(always)]
fn update(s: &mut LaneState, row: &mut LaneRow, valid: &[bool; LANES], mix: &[bool; LANES], friction: f64) {
    let friction2 = friction * friction;
    for k in 0..LANES {
        let (v, omega, rj) = (get(&s.v, k), get(&s.omega, k), get(&row.j, k));
        let (k_normal, inv_k) = (get(&row.k_normal, k), get(&row.inv_k, k));
        let u = v + omega.cross(get(&row.r, k));
        let error = row.target[k] - u.z;
        let mut residual2 = s.residual2[k];
        residual2 = raise(residual2, pick(rj.z > 0.0 || error > 0.0, error * error, 0.0));
        let limit2 = friction2 * rj.z * rj.z;
        let inside = rj.truncate().length_squared() < limit2 * (1.0 - 1e-9);
        residual2 = raise(residual2, pick(inside, u.truncate().length_squared(), 0.0));
        let sliding = rj.z > 0.0 && !inside;
        let stick = rj + get_m(&row.k_inv, k) * DVec3::new(-u.x, -u.y, error);
        let stick_ok = !sliding
            & (stick.z >= 0.0)
            & (stick.truncate().length_squared() <= friction2 * stick.z * stick.z);
        let normal0 = (rj.z + error * inv_k.z).max(0.0);
        let ut = u.truncate() + k_normal.truncate() * (normal0 - rj.z);
        let wanted = rj.truncate() - ut * inv_k.truncate();
        let length = wanted.length();
        let slides = !stick_ok & (length > friction * normal0);
        let (k_nt, k_nn) = (k_normal.truncate(), k_normal.z);
        let den = k_nn * length + friction * k_nt.dot(wanted);
        let coupled = (error + k_nn * rj.z + k_nt.dot(rj.truncate())) * length / den;
        let normal = pick((den > 0.0) & (coupled >= 0.0), coupled, normal0);
        let recip = 1.0 / length;
        let scale = recip * (friction * normal);
        let finite = recip.is_finite();
        let tangent = DVec2::new(
            pick(finite, wanted.x * scale, 0.0),
            pick(finite, wanted.y * scale, 0.0),
        );
        let turn = (tangent - rj.truncate()) / inv_k.truncate();
        residual2 = raise(residual2, pick(slides, turn.length_squared(), 0.0));
        let slid = pick3(slides, tangent.extend(normal), wanted.extend(normal0));
        let j = pick3(stick_ok, stick, slid);
        let valid = valid[k];
        s.residual2[k] = pick(valid, residual2, s.residual2[k]);
        // The acceleration's bookkeeping (Sweeps::update's), for the lanes whose sweep keeps it.
        let keep = valid & mix[k];
        let step = j - rj;
        let change = step - get(&row.last_step, k);
        s.secant[0][k] = pick(keep, s.secant[0][k] + change.dot(step), s.secant[0][k]);
        s.secant[1][k] = pick(keep, s.secant[1][k] + change.length_squared(), s.secant[1][k]);
        let (last_sweep, last_step, moved) = (
            get(&row.last_sweep, k),
            get(&row.last_step, k),
            get(&row.moved, k),
        );
        set(&mut row.last_step, k, pick3(keep, step, last_step));
        set(&mut row.moved, k, pick3(keep, j - last_sweep, moved));
        set(&mut row.last_sweep, k, pick3(keep, j, last_sweep));
        // The impulse's change applied (Sweeps::apply).
        set(&mut s.v, k, pick3(valid, v + step * s.inv_m[k], v));
        set(
            &mut s.omega,
            k,
            pick3(valid, omega + get_m(&row.response, k) * step, omega),
        );
        set(&mut row.j, k, pick3(valid, j, rj));
    }
}

/// The sweeps of the `waiting` solves, in `order` (accelerated, [`super::solve`]'s first; a
/// contact step's warm started, a bounce's not), each body `bodies[w.body]` getting what
/// [`super::sweep`] would give it (none may be without contacts), [`LANES`] at a time in
/// `lanes`. Solves with more than [`MAX_CONTACTS`] contacts sweep by themselves.
pub(super) fn sweep_all(
    lanes: &mut Group,
    bodies: &mut [Body],
    waiting: &mut [Waiting],
    order: &[usize],
    friction: f64,
) {
    let mut next = 0;
    while lanes.start(bodies, waiting, order, &mut next, friction) {
        while lanes.cursor < lanes.longest {
            lanes.update(friction);
        }
        lanes.end_sweep(bodies, waiting);
    }
}

/// [`LANES`] solves sweeping in lockstep, and their rows (kept from step to step: a step
/// allocates nothing).
pub(super) struct Group {
    /// The lanes' solves (index in the waiting ones) and their sweeps' scalar state.
    lane: [Option<(usize, Sweeps)>; LANES],
    rows: Vec<LaneRow>,
    state: LaneState,
    /// The sweep under way: each lane's number of contacts, whether it keeps the steps for the
    /// acceleration, the largest number, and the next contact.
    count: [usize; LANES],
    mix: [bool; LANES],
    longest: usize,
    cursor: usize,
}

impl Default for Group {
    fn default() -> Group {
        Group {
            lane: [const { None }; LANES],
            rows: vec![LaneRow::default(); MAX_CONTACTS],
            state: LaneState {
                v: ZERO3,
                omega: ZERO3,
                inv_m: [0.0; LANES],
                residual2: [0.0; LANES],
                secant: [[0.0; LANES]; 2],
            },
            count: [0; LANES],
            mix: [false; LANES],
            longest: 0,
            cursor: 0,
        }
    }
}

impl Group {
    /// Starts a sweep: empty lanes take the next solves of `jobs` in `order` (their rows and
    /// warm start as [`Sweeps::new`] makes them, made into the lane); returns whether any lane
    /// has one.
    fn start(
        &mut self,
        bodies: &mut [Body],
        jobs: &mut [Waiting],
        order: &[usize],
        next: &mut usize,
        friction: f64,
    ) -> bool {
        let (rows, state) = (&mut self.rows, &mut self.state);
        for (k, slot) in self.lane.iter_mut().enumerate() {
            if slot.is_some() {
                continue;
            }
            while *next < order.len() && jobs[order[*next]].contacts.len() > MAX_CONTACTS {
                let job = &mut jobs[order[*next]];
                let (warm, tolerance) = job.pending.warm_and_tolerance();
                super::sweep(
                    &mut bodies[job.body],
                    &job.contacts,
                    &mut job.rows,
                    friction,
                    warm,
                    tolerance,
                    true,
                );
                *next += 1;
            }
            if *next == order.len() {
                continue;
            }
            let job = &mut jobs[order[*next]];
            debug_assert!(!job.contacts.is_empty());
            let (warm, tolerance) = job.pending.warm_and_tolerance();
            let contacts = &job.contacts;
            let sweeps = Sweeps::with_rows(
                &bodies[job.body],
                contacts,
                friction,
                warm,
                tolerance,
                true,
                |i, row| {
                    let lr = &mut rows[i];
                    set(&mut lr.r, k, contacts[i].r);
                    lr.target[k] = contacts[i].target;
                    set(&mut lr.k_normal, k, row.k_normal);
                    set_m(&mut lr.k_inv, k, row.k_inv);
                    set(&mut lr.inv_k, k, row.inv_k);
                    set_m(&mut lr.response, k, row.response);
                    set(&mut lr.j, k, row.j);
                    set(&mut lr.last_sweep, k, row.last_sweep);
                    set(&mut lr.last_step, k, row.last_step);
                    set(&mut lr.moved, k, row.moved);
                },
            );
            set(&mut state.v, k, sweeps.v);
            set(&mut state.omega, k, sweeps.omega);
            state.inv_m[k] = sweeps.inv_m;
            state.residual2[k] = 0.0;
            state.secant[0][k] = 0.0;
            state.secant[1][k] = 0.0;
            *slot = Some((order[*next], sweeps));
            *next += 1;
        }
        for (k, slot) in self.lane.iter().enumerate() {
            (self.count[k], self.mix[k]) = match slot {
                Some((job, sweeps)) => (jobs[*job].contacts.len(), sweeps.pass + 1 >= FIRST_MIX),
                None => (0, false),
            };
        }
        self.longest = self.count.iter().copied().max().unwrap_or(0);
        self.cursor = 0;
        self.longest > 0
    }

    /// Updates contact `cursor` of every lane that has it, and moves on.
    fn update(&mut self, friction: f64) {
        let i = self.cursor;
        let valid = self.count.map(|n| i < n);
        update(&mut self.state, &mut self.rows[i], &valid, &self.mix, friction);
        self.cursor += 1;
    }

    /// Each lane's end of sweep; the lanes whose solve stops give the body its result and are
    /// emptied.
    fn end_sweep(&mut self, bodies: &mut [Body], jobs: &mut [Waiting]) {
        let (rows, state) = (&mut self.rows, &mut self.state);
        for (k, slot) in self.lane.iter_mut().enumerate() {
            let Some((job_index, sweeps)) = slot else {
                continue;
            };
            let job = &mut jobs[*job_index];
            let n = job.contacts.len();
            sweeps.v = get(&state.v, k);
            sweeps.omega = get(&state.omega, k);
            sweeps.residual2 = state.residual2[k];
            sweeps.secant = (state.secant[0][k], state.secant[1][k]);
            let stop = sweeps.end_sweep_with(|gamma| {
                for lr in &mut rows[..n] {
                    let j = get(&lr.j, k) - get(&lr.moved, k) * gamma;
                    set(&mut lr.j, k, j);
                }
            });
            if stop {
                let (warm, _) = job.pending.warm_and_tolerance();
                sweeps.finish(&mut bodies[job.body], &job.contacts, |i| get(&rows[i].j, k), warm);
                *slot = None;
            } else {
                set(&mut state.v, k, sweeps.v);
                set(&mut state.omega, k, sweeps.omega);
                state.residual2[k] = 0.0;
                state.secant[0][k] = 0.0;
                state.secant[1][k] = 0.0;
            }
        }
    }
}
