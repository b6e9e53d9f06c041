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
//! kept ≥ 0, friction projected onto the cone). Each vertex is updated as a 3×3 block: first the
//! impulse that makes it stick exactly (K⁻¹ times its velocity error, K its effective mass
//! matrix), kept if it pushes and lies inside the cone; otherwise the normal impulse, then
//! friction clamped to the cone. A lone sticking vertex is so solved in one pass, where separate
//! normal and tangential updates needed tens of passes to undo their coupling. A sliding vertex
//! gets the normal impulse that meets its target together with the friction it brings (friction
//! moves the vertex vertically too, through K's tangential-normal coupling: with the normal
//! impulse alone, a lone sliding vertex took ~6 passes), and a vertex that slid in the last
//! sweep is not offered the sticking impulse first (most updates in the benchmark slide: pieces
//! rolling, tumbling and sliding on the floor). The sweeps are accelerated (Anderson's mixing
//! of depth one: the next sweep starts from the secant extrapolation of the last two; see
//! [`sweep`]), which leaves the fixed point as it was and, on the benchmark, takes a third of
//! the contact updates away. A single-point
//! impulse with 0 ≤ e < 1 and a friction impulse that only stops sliding remove kinetic energy;
//! if a multi-point solve ever ends with more kinetic energy than it started with, it is redone
//! perfectly inelastic.
//! The sweeps stop once the velocity errors are within tolerance, after at most [`ITERATIONS`],
//! or when they stall. A sliding vertex's error includes the turn of its friction (the velocity
//! that the change of its friction impulse makes at it): the friction's direction is part of the
//! solution, and without it the sweeps stopped where the normal speeds were met, with some
//! friction directions still turning (~3 % of the solves off by more than ten times the
//! tolerance). The tolerance is what the poses can resolve ([`tolerance_of`]): a velocity
//! error that moves a vertex by half the floor's slop in a step (for the benchmark's 5 to 8 cm
//! pieces at 240 steps/s, ~1e-5 m/s, 1.3e-4 of the resting speed), and never so much that a
//! piece held by friction could creep out of its calm window before it sleeps. Gauss–Seidel
//! converges linearly, each factor of ten costing a fixed number of sweeps: a millionth of the
//! resting speed, the tolerance before, took 36 % more contact updates in the benchmark, for
//! differences of 1e-8 m a step that no pose shows. A solve stalls when its largest error has not
//! shrunk by ~30 % over [`STALL_WINDOW`] sweeps, and stops there. Stalls are common and do not
//! end by themselves: two contacts of an edge that both stick cannot both be given exactly the
//! velocity (0, 0, target) when their targets differ (the body cannot do it), and the impulses
//! then drift along the edge, squeezing it, sweep after sweep without moving the piece; two
//! nearly coincident vertices with different targets pass a large impulse from one to the other
//! a thousandth at a time. With the old
//! tolerance, solves that never reached it took 40 % of the contact updates, most of them with
//! an error that stayed put (1 to 1e5 times it) from the tenth sweep to the fiftieth.
//! A solve still converging but slower than ~7 % a sweep would need more than the cap to gain
//! another factor of ten, so it is stopped too; so is every solve at 25 sweeps (the last
//! quarter of the solves that went on to 50 sweeps took 15 % of the contact updates). What
//! the capped ones leave, typically 1e-4 to 1e-3 of the resting speed (the stalled ones: 1e-3 to
//! 1e-1, an edge squeezed), moves a vertex by ~1e-8 to 1e-6 m in a step: within the floor's slop
//! or lifted out, and the energy checks below still hold.
//! Whatever the tolerance or rounding leaves below the floor is lifted out (a position fix of at
//! most half the slop for a converged solve).
//!
//! **Exact rest.** Before Gauss–Seidel, a contact step asks whether the piece can simply stop:
//! every contact sticking and the piece ending the step with v = 0 and L = 0. That is static
//! equilibrium under the step's momentum, and it is a valid solution of the contact problem when
//! the contacts on the floor (normal target 0 within the solver's tolerance) can deliver the
//! impulse it needs, −m v through the centre of mass and −L about it, with every contact pushing
//! and inside its friction cone. For a piece on a face after one step of gravity the impulse is
//! m·g·dt straight up: pushing shares exist when the centre of mass is over the support polygon,
//! and friction holds whatever is left of sliding and turning if it fits in the cones. Any valid
//! share gives the same new state (only the total impulse moves the piece), so a cheap one is
//! tried: the least-squares share ([`rest`]), with pulling contacts dropped and the others shared
//! again; if it fails, Gauss–Seidel runs as before. The piece then stops exactly, where
//! Gauss–Seidel would leave velocities within its tolerance (~1e-5 m/s) that make it creep and
//! turn by ~1e-8 m and rad a step.
//! A step that starts at rest, takes the exact path and leaves the pose as it was, is a fixed
//! point: the next step from the same inputs (state, gravity, dt, floor, compared bit for bit)
//! gives the same bytes, so it is not computed again; only the calm clock below advances. A piece
//! resting on a face so spends its calm window at almost no cost.
//!
//! **Many pieces at once.** A solve's sweeps are one long dependent chain of contact updates, so
//! a core sweeping one solve mostly waits on the chain's latency. The world steps its pieces
//! through a [`Batch`]: each piece's step runs up to its first Gauss–Seidel solve, a bounce's
//! (mid-way in the step's events) or its contact step's, which waits; then the waiting solves
//! sweep side by side in the lanes of vector registers ([`lanes`]), and their steps go on (the
//! energy fallbacks of [`solve`], then the rest of the events, or the move and the calm clock).
//! A step that bounced and reaches another solve waits again, for a second round (rare: ~1 % of
//! the solves in the benchmark). The pieces do not interact and each solve does the operations of
//! its own sweeps in the same order, so every piece gets the bits of [`advance`] (the benchmark,
//! 1,000 pieces: 56.4 → 51.5 ms with the contact steps' solves in lanes, best of nine
//! interleaved runs; with the bounces' too, 52.1 → 50.3 ms).
//!
//! A piece that has stayed within 1e-3 r of the floor and within 1e-3 r (and 1e-3 rad) of one
//! pose for [`SLEEP_TIME`] goes to sleep: its velocity is zeroed, it is set down on the floor and
//! not moved again, so resting pieces do not jitter.

use std::cell::RefCell;

use glam::{DMat3, DVec2, DVec3};

use super::Integrator;
use super::body::Body;
use super::flight::Turn;
use super::mass_properties::outer;

mod lanes;

/// Seconds of calm contact after which a piece is put to rest.
pub const SLEEP_TIME: f64 = 0.3;
/// The floor's slop, relative to the piece's radius: gaps below it count as touching.
const SLOP: f64 = 1e-6;
/// How far (relative to the radius, and in radians) a calm piece may move from its anchor pose.
const CALM_DISTANCE: f64 = 1e-3;
/// Most Gauss–Seidel sweeps over the contacts (they stop once velocities are within tolerance).
const ITERATIONS: usize = 25;
/// Sweeps between two stall checks, and the factor by which the squared residual must have
/// shrunk between them for the sweeps to go on (0.5: the residual by more than ~30 %).
const STALL_WINDOW: usize = 5;
const STALL: f64 = 0.5;
/// The largest extrapolation of the sweeps' acceleration: γ = ρ/(ρ − 1) for a steady
/// convergence factor ρ, here 0.9.
const GAMMA_MAX: f64 = 9.0;
/// The first sweep after which the acceleration mixes (it needs the steps of two sweeps).
const FIRST_MIX: usize = 4;
/// The smallest f64 c with 2·acos(c) ≤ 1e-3 (it is cos(5e-4) rounded), so that for every |q·q₀|
/// (clamped to 1 or NaN), `|q·q₀| >= CALM_COS` is the same decision as
/// `q.angle_between(q₀) <= 1e-3`: acos falls by ~2000 of its ulps per ulp of c near c, so an acos
/// within a few ulps (glibc: 1) is monotone there, and the step at CALM_COS is checked by a test
/// (and glibc's acos by an exhaustive scan of the 1.1e9 doubles on each side of it).
const CALM_COS: f64 = 0.999_999_875_000_002_6;
/// Time-of-impact refinements per step before a plain contact step takes over.
const MAX_EVENTS: usize = 4;

/// The floor and its material.
#[derive(Debug, Clone, Copy)]
pub struct Floor {
    pub z: f64,
    pub restitution: f64,
    pub friction: f64,
}

thread_local! {
    /// The contact list and solver rows of [`advance_turned`]'s solves (its bounces' and its
    /// contact step's, one after the other), reused from step to step so that a step allocates
    /// nothing (one pair per thread; a step of one piece never nests in another's).
    static STEP: RefCell<(Vec<Contact>, Vec<Row>)> = const { RefCell::new((Vec::new(), Vec::new())) };
}

/// One contact vertex: offset from the centre of mass (world axes) and the normal speed the
/// solve aims for.
#[derive(Clone, Copy)]
struct Contact {
    vertex: u32,
    r: DVec3,
    target: f64,
}

/// Advances a flying piece by `h` under `gravity`, with the floor.
pub fn advance(body: &mut Body, integrator: Integrator, gravity: DVec3, h: f64, floor: &Floor) {
    advance_turned(body, integrator, gravity, h, floor, None);
}

/// [`advance`], with the piece's torque-free turn over the whole step from its present state
/// computed ahead if `turn` is given (for a piece that [`starts_in_flight`]): the step's
/// free-flight trial takes it instead of computing its own (the same bits).
pub(crate) fn advance_turned(
    body: &mut Body,
    integrator: Integrator,
    gravity: DVec3,
    h: f64,
    floor: &Floor,
    turn: Option<Turn>,
) {
    if body.asleep {
        return;
    }
    STEP.with_borrow_mut(|(contacts, rows)| {
        let mut pending = begin_step(body, integrator, gravity, h, floor, turn, contacts);
        // Each solve the step stops at, done here, and the step goes on from it.
        while let Some(solve_of) = pending {
            pending = match solve_of {
                Pending::Bounce(bouncing) => {
                    solve(body, contacts, rows, floor, false, bouncing.tolerance);
                    bouncing.events.resume(body, floor, contacts)
                }
                Pending::Contact(solving) => {
                    solve(body, contacts, rows, floor, true, solving.tolerance);
                    solving.end(body, floor);
                    None
                }
            };
        }
    });
}

/// A step stopped at a Gauss–Seidel solve (of the contacts the step left in its contact list),
/// with what it needs to go on after it.
#[derive(Clone, Copy)]
enum Pending {
    /// A bounce's, mid-way in the step's events.
    Bounce(Bouncing),
    /// The contact step's, which ends the step.
    Contact(Solving),
}

impl Default for Pending {
    fn default() -> Pending {
        Pending::Contact(Solving::default())
    }
}

impl Pending {
    /// Whether the solve starts from the impulses of the last step and keeps its own for the
    /// next (a contact step's), and its velocity tolerance.
    fn warm_and_tolerance(&self) -> (bool, f64) {
        match self {
            Pending::Bounce(b) => (false, b.tolerance),
            Pending::Contact(s) => (true, s.tolerance),
        }
    }
}

/// A bounce waiting for its solve: where the step's events stand, and what [`solve`]'s
/// fallbacks need.
#[derive(Clone, Copy)]
struct Bouncing {
    events: Events,
    /// The velocity, angular momentum and kinetic energy the solve starts from.
    start: (DVec3, DVec3, f64),
    tolerance: f64,
}

impl Bouncing {
    /// The step after the first solve of the bounce's `contacts` (not warm started, as [`solve`]
    /// begins for a bounce): [`solve`]'s fallbacks if that solve added energy, then the events
    /// from the bounce on, up to the next solve if any.
    fn go_on_after_sweep(
        &self,
        body: &mut Body,
        contacts: &mut Vec<Contact>,
        rows: &mut Vec<Row>,
        floor: &Floor,
    ) -> Option<Pending> {
        redo_if_gained(body, self.start, contacts, rows, floor.friction, self.tolerance);
        self.events.resume(body, floor, contacts)
    }
}

/// The step of [`advance_turned`] up to its first impulse solve (a bounce's or the contact
/// step's): returns where it stopped ([`Pending`], the solve's contacts left in `contacts`) if
/// it did, else the whole step is done.
#[inline(always)]
fn begin_step(
    body: &mut Body,
    integrator: Integrator,
    gravity: DVec3,
    h: f64,
    floor: &Floor,
    turn: Option<Turn>,
    contacts: &mut Vec<Contact>,
) -> Option<Pending> {
    if body.asleep {
        return None;
    }
    // Only a step that starts at rest can repeat the last one.
    let still = body.v == DVec3::ZERO && body.l == DVec3::ZERO;
    let key = still.then(|| RestKey::new(body, gravity, h, floor));
    if let Some(rest) = body.rest.take()
        && key == Some(rest.key)
        && memo_enabled()
    {
        // The step would repeat the last one exactly: only the calm clock moves.
        let gap = rest.gap;
        body.rest = Some(rest);
        update_calm(body, h, gap, floor.z);
        return None;
    }
    let mut events = Events {
        integrator,
        gravity,
        h,
        slop: slop_of(body),
        event: 0,
        remaining: h,
        gap: 0.0,
    };
    events.run(body, floor, turn, key, contacts)
}

/// A step's events: the trial flight over what is left of the step, and, when that would
/// carry the piece below the floor, the flight to the time of impact, where the next event
/// bounces (or the contact step takes the rest of the step). A bounce's solve may wait for
/// other pieces' ([`Batch`]): the loop then stops and [`Events::resume`] goes on from it.
#[derive(Clone, Copy)]
struct Events {
    integrator: Integrator,
    gravity: DVec3,
    /// The whole step, and the floor's slop for this piece.
    h: f64,
    slop: f64,
    /// The event under way, and the time left of the step.
    event: usize,
    remaining: f64,
    /// The lowest vertex's gap when the event began (a bounce changes only velocities).
    gap: f64,
}

impl Events {
    /// The events from the one under way, until the step ends in flight (None), or stops at a
    /// solve: a bounce's, or its contact step's. `key`: the step's inputs if it began at rest
    /// (to remember a step that repeats itself).
    #[inline(always)]
    fn run(
        &mut self,
        body: &mut Body,
        floor: &Floor,
        mut turn: Option<Turn>,
        key: Option<RestKey>,
        contacts: &mut Vec<Contact>,
    ) -> Option<Pending> {
        while self.event < MAX_EVENTS {
            self.gap = gap_of(body, floor, self.slop);
            let touching_floor = self.gap <= self.slop;
            if touching_floor {
                let Some(tolerance) = bounce(body, floor, self.gravity, self.h, contacts) else {
                    break; // resting contact: the contact step takes the rest of the step
                };
                let start = (body.v, body.l, body.kinetic_energy());
                return Some(Pending::Bounce(Bouncing {
                    events: *self,
                    start,
                    tolerance,
                }));
            }
            // The turn computed ahead is the first flight's, over the whole step from the state
            // the step began in (only a bounce changes it before, and then the piece touches).
            if self.fly(body, floor, turn.take().filter(|_| self.event == 0)) {
                return None;
            }
        }
        // Whether the step went straight to the contact step (no flight, no bounce).
        let direct = self.event == 0;
        let gap = match contact_step(
            body,
            self.gravity,
            self.remaining,
            self.h,
            floor,
            self.slop,
            contacts,
        ) {
            Ok(solving) => return Some(Pending::Contact(solving)),
            Err(gap) => gap,
        };
        // A step that began at rest, took the exact resting path and left the pose as it was
        // will repeat itself bit for bit as long as nothing changes: remember it.
        if let (Some(gap), Some(key)) = (gap, key)
            && direct
            && RestKey::new(body, self.gravity, self.h, floor) == key
        {
            body.rest = Some(Box::new(Rest { key, gap }));
        }
        None
    }

    /// The events after a bounce's solve: the flight from it, and on. (A step that bounced did
    /// not go straight to its contact step: it is not remembered as a resting one.)
    #[inline(always)]
    fn resume(mut self, body: &mut Body, floor: &Floor, contacts: &mut Vec<Contact>) -> Option<Pending> {
        if self.fly(body, floor, None) {
            return None;
        }
        self.run(body, floor, None, None, contacts)
    }

    /// The event's flight over the rest of the step (with `turn` if given): returns whether the
    /// step ends so, clear of the floor; else the piece flies only to the estimated time of
    /// impact, and the next event begins there.
    #[inline(always)]
    fn fly(&mut self, body: &mut Body, floor: &Floor, turn: Option<Turn>) -> bool {
        let (integrator, gravity, remaining) = (self.integrator, self.gravity, self.remaining);
        let start = body.state();
        match turn {
            Some(turn) => body.fly_turned(integrator, gravity, remaining, turn),
            None => body.fly(integrator, gravity, remaining),
        }
        let end_gap = gap_of(body, floor, self.slop);
        if end_gap >= 0.0 {
            if end_gap > self.slop {
                body.warm.clear();
            }
            update_calm(body, remaining, end_gap, floor.z);
            return true;
        }
        // Redo the step: fly to the estimated time of impact (the next event bounces there).
        body.set_state(start);
        // The gap at the start is the one measured before the flight, unless the bounding
        // sphere spared that scan.
        let gap = if self.gap.is_finite() {
            self.gap
        } else {
            body.lowest_z() - floor.z
        };
        let s = gap / (gap - end_gap);
        body.fly(integrator, gravity, s * remaining);
        self.remaining -= s * remaining;
        lift(body, floor.z);
        self.event += 1;
        false
    }
}

/// The steps of many pieces, their Gauss–Seidel solves done together ([`lanes`]): each piece's
/// step is begun ([`Batch::begin`], everything up to its first solve, a bounce's or its contact
/// step's, which then waits here), and [`Batch::finish`] solves the waiting ones and goes on
/// with their steps, in rounds until every step is done (a step that bounced waits again at its
/// next solve). Each piece gets the bits [`advance_turned`] would give it: the pieces do not
/// interact, and each solve does the same operations in the same order. The batch keeps its
/// buffers from step to step (a step allocates nothing once they have grown).
#[derive(Default)]
pub(crate) struct Batch {
    /// The waiting solves (the first `len`; the others are buffers to reuse).
    waiting: Vec<Waiting>,
    len: usize,
    /// The waiting solves in the order they are swept (indices: sorting the steps themselves
    /// would move ~200 bytes each).
    order: Vec<usize>,
    lanes: lanes::Group,
}

/// A piece's step waiting for a solve: the piece, the solve's contacts, and where the step
/// stopped.
#[derive(Default)]
struct Waiting {
    body: usize,
    contacts: Vec<Contact>,
    /// Rows for the sweeps done one solve at a time (the lanes make their own rows).
    rows: Vec<Row>,
    pending: Pending,
}

#[cfg(test)]
thread_local! {
    /// Batches finished on this thread, those of at least four solves of different lengths,
    /// the bounces solved in them, and the rounds that solved steps waiting a second time.
    pub(crate) static SOLVED: std::cell::Cell<[usize; 4]> = const { std::cell::Cell::new([0; 4]) };
}

thread_local! {
    /// The batch of [`with_batch`], one per thread.
    static BATCH: RefCell<Batch> = RefCell::new(Batch::default());
}

/// `f` with this thread's [`Batch`], which `f` must leave finished (else the solves of two
/// steps would mix).
pub(crate) fn with_batch<R>(f: impl FnOnce(&mut Batch) -> R) -> R {
    BATCH.with_borrow_mut(|batch| {
        debug_assert_eq!(batch.len, 0);
        f(batch)
    })
}

impl Batch {
    /// Begins [`advance_turned`] for `body`, piece `index` of the bodies later given to
    /// [`Batch::finish`].
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn begin(
        &mut self,
        index: usize,
        body: &mut Body,
        integrator: Integrator,
        gravity: DVec3,
        h: f64,
        floor: &Floor,
        turn: Option<Turn>,
    ) {
        if body.asleep {
            return; // nothing to do (most pieces, late in a run), at no cost
        }
        if self.len == self.waiting.len() {
            self.waiting.push(Waiting::default());
        }
        let waiting = &mut self.waiting[self.len];
        if let Some(pending) = begin_step(body, integrator, gravity, h, floor, turn, &mut waiting.contacts) {
            waiting.body = index;
            waiting.pending = pending;
            self.len += 1;
        }
    }

    /// Solves the waiting steps of `bodies` and goes on with them, until all are done.
    pub(crate) fn finish(&mut self, bodies: &mut [Body], floor: &Floor) {
        // Each round takes every waiting step at least one event further: a step solves at
        // most MAX_EVENTS bounces and its contact step.
        let mut rounds = 0;
        while self.len > 0 {
            rounds += 1;
            debug_assert!(rounds <= MAX_EVENTS + 1);
            let waiting = &mut self.waiting[..self.len];
            // Solves of as many contacts side by side: no lane waits for a longer one.
            let order = &mut self.order;
            order.clear();
            order.extend(0..waiting.len());
            order.sort_unstable_by_key(|&i| waiting[i].contacts.len());
            #[cfg(test)]
            if let (Some(&first), Some(&last)) = (order.first(), order.last()) {
                let (first, last) = (&waiting[first], &waiting[last]);
                // For the tests: the batches solved, how many of them filled the lanes with
                // solves of different lengths, the bounces, and the second rounds.
                let [batches, full, bounces, again] = SOLVED.get();
                let mixed = waiting.len() >= 4 && first.contacts.len() < last.contacts.len();
                let bounced = waiting.iter().filter(|w| matches!(w.pending, Pending::Bounce(_)));
                SOLVED.set([
                    batches + 1,
                    full + usize::from(mixed),
                    bounces + bounced.count(),
                    again + usize::from(rounds > 1),
                ]);
            }
            lanes::sweep_all(&mut self.lanes, bodies, waiting, order, floor.friction);
            // The steps go on; those that stop at another solve wait for the next round, at
            // the front.
            let mut again = 0;
            for i in 0..waiting.len() {
                let w = &mut waiting[i];
                let body = &mut bodies[w.body];
                let next = match w.pending {
                    Pending::Bounce(bouncing) => {
                        bouncing.go_on_after_sweep(body, &mut w.contacts, &mut w.rows, floor)
                    }
                    Pending::Contact(solving) => {
                        solving.end_after_sweep(body, &mut w.contacts, &mut w.rows, floor);
                        None
                    }
                };
                if let Some(pending) = next {
                    w.pending = pending;
                    waiting.swap(again, i);
                    again += 1;
                }
            }
            self.len = again;
        }
    }
}

/// Gaps below a millionth of the piece's size count as touching.
fn slop_of(body: &Body) -> f64 {
    SLOP * body.radius()
}

/// Height of the lowest vertex above the floor; the bounding sphere spares the vertex scan
/// while the piece is high up (the gap is then infinite).
#[inline]
fn gap_of(body: &Body, floor: &Floor, slop: f64) -> f64 {
    // Whether the piece is high up decides between two cheap answers (infinity, or the
    // remembered lowest vertex: NaN if not known), taken without a branch, which the processor
    // could not predict from one piece to the next; only a scan needs one.
    let high = body.x.z - body.radius() > floor.z + slop;
    let gap = if high {
        f64::INFINITY
    } else {
        body.known_lowest_z() - floor.z
    };
    if !gap.is_nan() {
        return gap;
    }
    body.lowest_z() - floor.z
}

/// Whether [`advance`] begins the step of `body` with a free-flight trial over the whole step:
/// the piece is awake and clear of the floor. (A step that repeats the last one at rest does
/// not: but the piece is still, and a still piece does not turn.)
#[inline]
pub(crate) fn starts_in_flight(body: &Body, floor: &Floor) -> bool {
    let slop = slop_of(body);
    !body.asleep && gap_of(body, floor, slop) > slop
}

/// Whether the vertices touching the floor (within 1e-3 of the piece's size) bounce: if any of
/// them approaches faster than gravity builds in two steps of `h` (slower approaches are resting
/// contact, not impacts), returns the tolerance of the solve of their restitution impulses,
/// `contacts` holding them. Kept out of line, so that the resting speed is computed only for a
/// piece touching the floor, not hoisted into every step.
#[inline(never)]
fn bounce(body: &Body, floor: &Floor, gravity: DVec3, h: f64, contacts: &mut Vec<Contact>) -> Option<f64> {
    let resting_speed = 2.0 * gravity.length() * h;
    // No vertex moves down faster than |v_z| + |ω|·radius: a piece resting or rolling slowly
    // cannot bounce, and its vertices need not be looked at (1e-9 of margin against rounding).
    let spin = body.angular_velocity().length() * body.radius();
    if -body.v.z + spin + 1e-9 * (body.v.z.abs() + spin) < resting_speed {
        return None;
    }
    touching(body, floor.z, 1e-3 * body.radius(), contacts, |_, u| {
        Some(if u < 0.0 { -floor.restitution * u } else { 0.0 })
    });
    let omega = body.angular_velocity();
    let impact = contacts
        .iter()
        .any(|c| body.v.z + omega.cross(c.r).z < -resting_speed);
    impact.then(|| tolerance_of(resting_speed, body, h))
}

/// The velocity-level step of a piece resting or sliding on the floor (semi-implicit: gravity,
/// perfectly inelastic impulses, move), over `h`, the end of a step of `step`, with `contacts` as
/// scratch space. Returns what the step's end needs if the impulses are to be solved by
/// Gauss–Seidel (on the contacts then left in `contacts`: [`Solving`]); else the step is done,
/// and the lowest vertex's final gap is returned if the impulses were those of exact rest
/// ([`rest`]).
fn contact_step(
    body: &mut Body,
    gravity: DVec3,
    h: f64,
    step: f64,
    floor: &Floor,
    slop: f64,
    contacts: &mut Vec<Contact>,
) -> Result<Solving, Option<f64>> {
    // Kinetic plus potential energy (J); the end of the step reuses its kinetic part.
    let before = body.kinetic_energy() - body.mass * gravity.dot(body.x);
    body.v += gravity * h;
    // A vertex can close at most h·(|v_z| + |ω|·radius) of its gap in the step: the others
    // are not looked at (1e-9 of margin against rounding).
    let reach = slop + h * (body.v.z.abs() + body.angular_velocity().length() * body.radius());
    touching(body, floor.z, reach * (1.0 + 1e-9), contacts, |gap, u| {
        // A vertex whose gap stays open over the step is not in contact; one that would
        // close it may arrive at the floor, not pass it.
        (gap + h * u < slop).then(|| -gap.max(0.0) / h)
    });
    let tolerance = tolerance_of(2.0 * gravity.length() * h, body, step);
    let at_rest = rest(body, contacts, floor.friction, tolerance);
    let mut solving = Solving {
        h,
        gravity,
        before,
        start: (DVec3::ZERO, DVec3::ZERO, 0.0),
        tolerance,
    };
    if !at_rest && !contacts.is_empty() {
        solving.start = (body.v, body.l, body.kinetic_energy());
        return Ok(solving);
    }
    if !at_rest {
        body.warm.clear(); // no contacts: no impulses to keep
    }
    let gap = solving.move_on(body, floor.z);
    Err(at_rest.then_some(gap))
}

/// A contact step waiting for its Gauss–Seidel solve: what its end needs.
#[derive(Debug, Clone, Copy, Default)]
struct Solving {
    /// The contact step's length, and gravity.
    h: f64,
    gravity: DVec3,
    /// Kinetic plus potential energy at the step's start (J).
    before: f64,
    /// The velocity, angular momentum and kinetic energy the solve starts from.
    start: (DVec3, DVec3, f64),
    /// The solve's velocity tolerance ([`tolerance_of`]).
    tolerance: f64,
}

impl Solving {
    /// The end of the contact step after the first solve of its `contacts` (warm started, as
    /// [`solve`] begins): [`solve`]'s fallbacks if that solve added energy, then the move.
    fn end_after_sweep(&self, body: &mut Body, contacts: &mut [Contact], rows: &mut Vec<Row>, floor: &Floor) {
        redo_if_gained(body, self.start, contacts, rows, floor.friction, self.tolerance);
        self.move_on(body, floor.z);
    }

    /// The end of the contact step after [`solve`].
    fn end(&self, body: &mut Body, floor: &Floor) {
        self.move_on(body, floor.z);
    }

    /// The contact step's move with the new velocities, and what follows it; returns the
    /// lowest vertex's gap after it.
    fn move_on(&self, body: &mut Body, floor_z: f64) -> f64 {
        let (h, gravity) = (self.h, self.gravity);
        body.x += body.v * h;
        body.rotate(h);
        let gap = lift(body, floor_z);
        // The first-order position update and the lift may raise the piece by a hair more than
        // its velocity paid for; take any such excess out of the kinetic energy, so contact
        // never adds energy.
        let kinetic = body.kinetic_energy();
        let excess = (kinetic - body.mass * gravity.dot(body.x)) - self.before;
        if excess > 0.0 && kinetic > 0.0 {
            let scale = ((kinetic - excess).max(0.0) / kinetic).sqrt();
            body.v *= scale;
            body.l *= scale;
        }
        update_calm(body, h, gap, floor_z);
        gap
    }
}

/// The vertices within `tolerance` of the floor for which `target(gap, normal speed)` gives a
/// target normal speed, into `contacts`.
fn touching(
    body: &Body,
    floor_z: f64,
    tolerance: f64,
    contacts: &mut Vec<Contact>,
    target: impl Fn(f64, f64) -> Option<f64>,
) {
    let omega = body.angular_velocity();
    let rot = body.rotation();
    // The vertical component of R·b alone decides whether a vertex is looked at (four vertices
    // at a time: most are far above the floor).
    let reach = floor_z + tolerance - body.x.z;
    contacts.clear();
    body.vertices_not_above(reach, |vertex, b| {
        let r = rot * b;
        let gap = body.x.z + r.z - floor_z;
        if gap > tolerance {
            return;
        }
        let u = body.v.z + omega.cross(r).z;
        if let Some(target) = target(gap, u) {
            contacts.push(Contact { vertex, r, target });
        }
    });
}

/// Projected Gauss–Seidel on the contact impulses; falls back to inelastic targets if the
/// restitution solve would add kinetic energy, and to unaccelerated sweeps if that still would.
/// `warm` starts from the impulses the same vertices took in the previous step (resting contact
/// then converges in a sweep or two) and keeps the new ones for the next step. `rows` is scratch
/// space.
fn solve(
    body: &mut Body,
    contacts: &mut [Contact],
    rows: &mut Vec<Row>,
    floor: &Floor,
    warm: bool,
    tolerance: f64,
) {
    if contacts.is_empty() {
        body.warm.clear();
        return;
    }
    let start = (body.v, body.l, body.kinetic_energy());
    sweep(body, contacts, rows, floor.friction, warm, tolerance, true);
    redo_if_gained(body, start, contacts, rows, floor.friction, tolerance);
}

/// [`solve`]'s fallbacks, after its first sweeps from `start` (velocity, angular momentum and
/// kinetic energy): if they added kinetic energy, the solve is redone with inelastic targets,
/// and with unaccelerated sweeps if that still adds.
fn redo_if_gained(
    body: &mut Body,
    start: (DVec3, DVec3, f64),
    contacts: &mut [Contact],
    rows: &mut Vec<Row>,
    friction: f64,
    tolerance: f64,
) {
    let gained = |body: &Body| body.kinetic_energy() > start.2 * (1.0 + 1e-12);
    if gained(body) {
        (body.v, body.l) = (start.0, start.1);
        for c in contacts.iter_mut() {
            c.target = c.target.min(0.0);
        }
        sweep(body, contacts, rows, friction, false, tolerance, true);
        if gained(body) {
            // The acceleration extrapolates; plain sweeps are the last resort.
            (body.v, body.l) = (start.0, start.1);
            sweep(body, contacts, rows, friction, false, tolerance, false);
        }
    }
}

/// Tries exact rest as the solution of the contact step: every contact sticking and the piece
/// ending with v = 0, L = 0 (see the module notes). Rest needs the impulse P = −m v through the
/// centre of mass and the angular impulse −L about it, shared among the contacts that lie on the
/// floor (normal target 0 within `tolerance`) so that every share pushes and lies inside its
/// friction cone. The share tried is the one of least squares: P/n each, plus ν × dᵢ (dᵢ the
/// contact's offset from the contacts' centroid c), which adds no force and whose moment
/// Σ dᵢ × (ν × dᵢ) = T ν, T = Σ (|dᵢ|² I − dᵢ dᵢᵀ), makes up the angular impulse about c,
/// −L − c × P. Contacts whose share pulls are dropped and the rest shared again, a few times.
/// If a valid share is found the piece is set at rest exactly, the shares are kept for the warm
/// start, and it returns true; else nothing is changed.
fn rest(body: &mut Body, contacts: &[Contact], friction: f64, tolerance: f64) -> bool {
    if contacts.len() < 3 || contacts.len() > 64 {
        return false; // fewer cannot hold a piece still (it pivots); more do not fit the mask
    }
    // Contacts that may push, one bit each: those whose target is 0 within the tolerance (the
    // others end the step above the floor; they get no impulse).
    let mut active = contacts
        .iter()
        .enumerate()
        .filter(|(_, c)| c.target >= -tolerance)
        .fold(0u64, |mask, (i, _)| mask | 1 << i);
    let (p, angular) = (-body.mass * body.v, -body.l);
    for _ in 0..4 {
        let n = active.count_ones();
        if n < 3 {
            return false;
        }
        let pushing = || {
            (contacts.iter().enumerate())
                .filter(move |(i, _)| active & (1 << i) != 0)
                .map(|(_, c)| c)
        };
        let centre = pushing().map(|c| c.r).sum::<DVec3>() / f64::from(n);
        let t = pushing()
            .map(|c| {
                let d = c.r - centre;
                DMat3::from_diagonal(DVec3::splat(d.length_squared())) - outer(d, d)
            })
            .fold(DMat3::ZERO, |a, b| a + b);
        // T is singular for collinear contacts (an edge: the piece pivots about it).
        let scale = t.x_axis.x + t.y_axis.y + t.z_axis.z;
        let well_posed = t.determinant() > 1e-9 * scale * scale * scale; // false for NaN
        if !well_posed {
            return false;
        }
        let nu = t.inverse() * (angular - centre.cross(p));
        let share = |c: &Contact| p / f64::from(n) + nu.cross(c.r - centre);
        let mut pulling = 0u64;
        for (i, c) in contacts.iter().enumerate() {
            let j = share(c);
            if active & (1 << i) != 0 && j.z < 0.0 {
                pulling |= 1 << i;
            }
        }
        if pulling != 0 {
            active &= !pulling;
            continue;
        }
        if pushing().any(|c| {
            let j = share(c);
            j.truncate().length_squared() > friction * friction * j.z * j.z
        }) {
            return false; // friction cannot hold it: it slides
        }
        // What the shares miss of P and −L, as a velocity error at the farthest vertex: only
        // rounding, unless T was nearly singular.
        let (force, moment) = pushing().fold((-p, -angular), |(f, m), c| {
            let j = share(c);
            (f + j, m + c.r.cross(j))
        });
        let error = force.length() / body.mass + (body.inv_inertia() * moment).length() * body.radius();
        let exact = error <= tolerance; // false for NaN
        if !exact {
            return false;
        }
        body.v = DVec3::ZERO;
        body.l = DVec3::ZERO;
        body.warm.clear();
        let kept = pushing().map(|c| (c.vertex, share(c))).filter(|(_, j)| j.z > 0.0);
        body.warm
            .extend(kept.map(|(vertex, j)| (vertex, j.z, j.truncate())));
        return true;
    }
    false
}

/// One contact's solver data: of the effective mass matrix K (the vertex's velocity change per
/// unit impulse, 1/m − [r]× I⁻¹ [r]×) its inverse and its normal column (the vertex's velocity
/// change per unit normal impulse), the reciprocals of K's diagonal (the scalar effective masses
/// along x, y, z), the angular-velocity response I⁻¹[r]× to an impulse, and the accumulated
/// impulse (x, y tangential, z normal).
struct Row {
    k_normal: DVec3,
    k_inv: DMat3,
    inv_k: DVec3,
    response: DMat3,
    j: DVec3,
    /// For the acceleration of the sweeps: the last sweep's result, its step (the result minus
    /// the impulse it started from) and how far its result moved from the sweep's before.
    last_sweep: DVec3,
    last_step: DVec3,
    moved: DVec3,
}

/// Projected Gauss–Seidel sweeps over the contacts, from the warm start if `warm`, accelerated
/// (Anderson's mixing, see [`Sweeps::end_sweep_with`]) if `accelerated`; the body gets the new
/// velocities and angular momentum.
fn sweep(
    body: &mut Body,
    contacts: &[Contact],
    rows: &mut Vec<Row>,
    friction: f64,
    warm: bool,
    tolerance: f64,
    accelerated: bool,
) {
    let mut sweeps = Sweeps::new(body, contacts, rows, friction, warm, tolerance, accelerated);
    loop {
        for (c, row) in contacts.iter().zip(rows.iter_mut()) {
            sweeps.update(c, row);
        }
        if sweeps.end_sweep(rows) {
            break;
        }
    }
    sweeps.finish(body, contacts, |i| rows[i].j, warm);
}

/// One solve's sweeps between two contact updates: the piece's velocities as the impulses so far
/// leave them, and what the stopping rules and the acceleration keep from sweep to sweep.
struct Sweeps {
    v: DVec3,
    omega: DVec3,
    inv_m: f64,
    friction: f64,
    friction2: f64,
    tolerance2: f64,
    accelerated: bool,
    /// The sweep under way (1-based).
    pass: usize,
    /// Largest squared velocity error met in this sweep: a normal speed off its target (or
    /// below it, for a contact not pushing), or a sticking contact still sliding.
    residual2: f64,
    /// Σ ΔF·F and Σ |ΔF|² over the contacts (ΔF the change of the step since the last sweep).
    secant: (f64, f64),
    /// The squared residual at the last stall check.
    checked: f64,
    /// The velocities (v, ω) at the end of the last sweep, before the acceleration's mixing.
    last_velocity: (DVec3, DVec3),
    /// The largest squared error of the last sweep.
    last_residual2: f64,
}

impl Sweeps {
    /// The rows of `contacts` into `rows`, and the warm start (if `warm`) applied.
    #[inline(always)]
    fn new(
        body: &Body,
        contacts: &[Contact],
        rows: &mut Vec<Row>,
        friction: f64,
        warm: bool,
        tolerance: f64,
        accelerated: bool,
    ) -> Sweeps {
        rows.clear();
        Sweeps::with_rows(
            body,
            contacts,
            friction,
            warm,
            tolerance,
            accelerated,
            |_, row| rows.push(row),
        )
    }

    /// [`Sweeps::new`], each contact's row (warm started) given to `put` with the contact's
    /// index, in order, instead of kept.
    #[inline(always)]
    fn with_rows(
        body: &Body,
        contacts: &[Contact],
        friction: f64,
        warm: bool,
        tolerance: f64,
        accelerated: bool,
        mut put: impl FnMut(usize, Row),
    ) -> Sweeps {
        let inv_m = 1.0 / body.mass;
        let inv_i = body.inv_inertia();
        let mut sweeps = Sweeps {
            v: body.v,
            omega: inv_i * body.l,
            inv_m,
            friction,
            friction2: friction * friction,
            tolerance2: tolerance * tolerance,
            accelerated,
            pass: 1,
            residual2: 0.0,
            secant: (0.0, 0.0),
            checked: f64::INFINITY,
            last_velocity: (DVec3::ZERO, DVec3::ZERO),
            last_residual2: f64::INFINITY,
        };
        for (i, c) in contacts.iter().enumerate() {
            // I⁻¹[r]×, column by column: column b of [r]× (the matrix of a ↦ r × a) is r × e_b,
            // with two non-zero entries, so each column takes two products instead of three.
            let r = c.r;
            let response = DMat3::from_cols(
                inv_i.y_axis * r.z - inv_i.z_axis * r.y,
                inv_i.z_axis * r.x - inv_i.x_axis * r.z,
                inv_i.x_axis * r.y - inv_i.y_axis * r.x,
            );
            // K = 1/m + [r]×ᵀ I⁻¹ [r]× (symmetric positive definite); [r]×ᵀ a = a × r, one cross
            // product per column.
            let mut k = DMat3::from_cols(
                response.x_axis.cross(r),
                response.y_axis.cross(r),
                response.z_axis.cross(r),
            );
            k.x_axis.x += inv_m;
            k.y_axis.y += inv_m;
            k.z_axis.z += inv_m;
            let mut row = Row {
                k_normal: k.z_axis,
                k_inv: k.inverse(),
                inv_k: DVec3::new(k.x_axis.x, k.y_axis.y, k.z_axis.z).recip(),
                response,
                j: DVec3::ZERO,
                last_sweep: DVec3::ZERO,
                last_step: DVec3::ZERO,
                moved: DVec3::ZERO,
            };
            if warm && let Some(&(_, n, t)) = body.warm.iter().find(|w| w.0 == c.vertex) {
                row.j = DVec3::new(t.x, t.y, n);
                sweeps.apply(&row, row.j);
            }
            put(i, row);
        }
        sweeps
    }

    /// An impulse j at r changes v by j/m and ω by I⁻¹(r × j); L (changed by r × j) is not
    /// needed during the sweeps and is updated once at the end from the total impulses.
    #[inline(always)]
    fn apply(&mut self, row: &Row, j: DVec3) {
        self.v += j * self.inv_m;
        self.omega += row.response * j;
    }

    /// Keeps the largest squared error by a plain comparison (cheaper than f64::max's NaN rule:
    /// the squares are never NaN unless the state is, and then neither form stops the sweeps
    /// early).
    #[inline(always)]
    fn raise(&mut self, e2: f64) {
        if e2 > self.residual2 {
            self.residual2 = e2;
        }
    }

    /// The update of one contact in the sweep under way.
    #[inline(always)]
    fn update(&mut self, c: &Contact, row: &mut Row) {
        let (friction, friction2) = (self.friction, self.friction2);
        let u = self.v + self.omega.cross(c.r);
        let error = c.target - u.z;
        if row.j.z > 0.0 || error > 0.0 {
            self.raise(error * error);
        }
        // A contact whose friction is on the cone's edge slides; the margin keeps the
        // rounding of the projection below (|j_t| a hair under μ j_n) from counting it as
        // sticking, and its sliding speed as an error no sweep can remove.
        let limit2 = friction2 * row.j.z * row.j.z;
        let inside = row.j.truncate().length_squared() < limit2 * (1.0 - 1e-9);
        if inside {
            self.raise(u.truncate().length_squared());
        }
        // Sticking: the impulse that gives the vertex exactly the velocity (0, 0, target).
        // Not tried for a contact that slid in the last sweep (most updates: the pieces
        // slide and roll on the floor): it slides again, and the sliding update below
        // finds it sticking when friction inside the cone would stop it (the next sweep
        // then tries the exact sticking impulse).
        let sliding = row.j.z > 0.0 && !inside;
        let stick = (!sliding)
            .then(|| row.j + row.k_inv * DVec3::new(-u.x, -u.y, error))
            .filter(|stick| {
                stick.z >= 0.0 && stick.truncate().length_squared() <= friction2 * stick.z * stick.z
            });
        let j = if let Some(stick) = stick {
            stick
        } else {
            // Sliding or separating: the normal impulse alone (kept ≥ 0), then friction
            // that would stop the sliding, projected onto the cone |j_t| ≤ μ j_n.
            let normal = (row.j.z + error * row.inv_k.z).max(0.0);
            let u = u.truncate() + row.k_normal.truncate() * (normal - row.j.z);
            let wanted = row.j.truncate() - u * row.inv_k.truncate();
            let length = wanted.length();
            if length > friction * normal {
                // Sliding along s = wanted/|wanted|, with friction μ n s. Friction moves
                // the vertex vertically too (K's tangential-normal coupling K_nt), so the
                // normal impulse alone would leave it off its target by μ n K_nt·s, for
                // the next sweep to find again: n is solved with the friction it brings,
                // u_z + K_nn (n − j_z) + K_nt·(μ n s − j_t) = target (both sides times
                // |wanted|, so that the division by |wanted| is not on the way), if that
                // pushes; else the normal impulse alone.
                let (k_nt, k_nn) = (row.k_normal.truncate(), row.k_normal.z);
                let den = k_nn * length + friction * k_nt.dot(wanted);
                let coupled = (error + k_nn * row.j.z + k_nt.dot(row.j.truncate())) * length / den;
                let normal = if den > 0.0 && coupled >= 0.0 {
                    coupled
                } else {
                    normal
                };
                // normalize_or_zero() · μ n, with the length computed once.
                let recip = 1.0 / length;
                let tangent = if recip.is_finite() {
                    wanted * (recip * (friction * normal))
                } else {
                    DVec2::ZERO
                };
                // The friction's direction is part of the solution: a sliding contact
                // whose friction still turns is not solved. The change, as the velocity
                // it makes at the vertex (K's diagonal times it), counts as its error.
                let turn = (tangent - row.j.truncate()) / row.inv_k.truncate();
                self.raise(turn.length_squared());
                tangent.extend(normal)
            } else {
                wanted.extend(normal)
            }
        };
        // For the acceleration: this sweep's step, how it differs from the last sweep's,
        // and how far the sweep's result moved from the last one.
        if self.pass + 1 >= FIRST_MIX {
            let step = j - row.j;
            let change = step - row.last_step;
            self.secant.0 += change.dot(step);
            self.secant.1 += change.length_squared();
            row.last_step = step;
            row.moved = j - row.last_sweep;
            row.last_sweep = j;
        }
        self.apply(row, j - row.j);
        row.j = j;
    }

    /// Ends the sweep under way (every contact updated once): returns whether the sweeps stop
    /// (within tolerance, stalled, or the last), else mixes and starts the next.
    #[inline(always)]
    fn end_sweep(&mut self, rows: &mut [Row]) -> bool {
        self.end_sweep_with(|gamma| {
            for row in rows.iter_mut() {
                row.j -= row.moved * gamma;
            }
        })
    }

    /// [`Sweeps::end_sweep`], with the rows' impulses mixed by `mix(γ)`: each row's impulse
    /// minus γ times how far it moved in the sweep.
    #[inline(always)]
    fn end_sweep_with(&mut self, mix: impl FnOnce(f64)) -> bool {
        let (pass, residual2) = (self.pass, self.residual2);
        if residual2 <= self.tolerance2 {
            return true;
        }
        if pass % STALL_WINDOW == 0 {
            if residual2 > STALL * self.checked {
                return true; // stalled: more sweeps would not make it better
            }
            self.checked = residual2;
        }
        if pass == ITERATIONS {
            return true;
        }
        // Anderson acceleration (of depth one) of the sweeps. Gauss–Seidel is a map x ↦ G(x) of
        // the impulses whose fixed point is the solution, and it converges linearly, each
        // sweep taking about the same fraction of the error off (0.6 to 0.8 here). With the
        // steps F = G(x) − x of this sweep and the last, the next sweep starts from
        // G(x) − γ (G(x) − G(x_prev)), γ minimising |F − γ (F − F_prev)| (the secant through
        // the two steps): where the error shrinks by a steady factor, that extrapolates it
        // away. The fixed point is the same (there F = 0), and the sweep that follows projects
        // the impulses onto the cones again (the solve's result is always a sweep's: none
        // follows the last). The velocities are affine in the impulses, so they are mixed the
        // same way, without going through the contacts.
        let gamma = self.secant.0 / self.secant.1;
        let sweep_velocity = (self.v, self.omega);
        // Not before [`FIRST_MIX`] sweeps (most solves end sooner: they need none), nor
        // when the step did not change (γ is then NaN or infinite). A contact changing from
        // sticking to sliding or leaving the floor makes the map nonsmooth and the secant
        // meaningless: the mixing is skipped where the sweep did not shrink the error, and
        // γ is kept within what a steady convergence factor of 0.9 (γ = −9) or an
        // oscillation (0 < γ < 0.5) would give.
        let progress = residual2 < self.last_residual2;
        self.last_residual2 = residual2;
        if self.accelerated && pass >= FIRST_MIX && progress && (-GAMMA_MAX..=0.5).contains(&gamma) {
            mix(gamma);
            self.v -= (sweep_velocity.0 - self.last_velocity.0) * gamma;
            self.omega -= (sweep_velocity.1 - self.last_velocity.1) * gamma;
        }
        self.last_velocity = sweep_velocity;
        self.pass += 1;
        self.residual2 = 0.0;
        self.secant = (0.0, 0.0);
        false
    }

    /// The body's new velocity and angular momentum from the sweeps' impulses, and (if `warm`)
    /// the impulses kept for the next step's warm start.
    #[inline(always)]
    fn finish(&self, body: &mut Body, contacts: &[Contact], impulse: impl Fn(usize) -> DVec3, warm: bool) {
        body.v = self.v;
        body.l += (contacts.iter().enumerate())
            .map(|(i, c)| c.r.cross(impulse(i)))
            .sum::<DVec3>();
        body.warm.clear();
        if warm {
            let kept = (contacts.iter().enumerate())
                .map(|(i, c)| (c.vertex, impulse(i)))
                .filter(|(_, j)| j.z > 0.0);
            body.warm
                .extend(kept.map(|(vertex, j)| (vertex, j.z, j.truncate())));
        }
    }
}

/// The inputs of a step, bit for bit: the body's state, gravity, the step and the floor.
#[derive(Debug, Clone, Copy)]
pub(crate) struct RestKey([u64; 19]);

impl PartialEq for RestKey {
    /// All the bits at once, their differences OR-ed together (vector instructions, no call
    /// to the library's memory comparison and no branch per value).
    fn eq(&self, other: &RestKey) -> bool {
        self.0.iter().zip(&other.0).fold(0, |d, (a, b)| d | (a ^ b)) == 0
    }
}

impl RestKey {
    fn new(body: &Body, gravity: DVec3, h: f64, floor: &Floor) -> RestKey {
        let q = body.q_body();
        let values = [
            body.x.x,
            body.x.y,
            body.x.z,
            q.x,
            q.y,
            q.z,
            q.w,
            body.v.x,
            body.v.y,
            body.v.z,
            body.l.x,
            body.l.y,
            body.l.z,
            gravity.x,
            gravity.y,
            gravity.z,
            h,
            floor.z,
            floor.friction,
        ];
        RestKey(std::array::from_fn(|i| values[i].to_bits()))
    }
}

/// A step that began and ended at rest with the pose unchanged: its inputs and the gap it left.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Rest {
    key: RestKey,
    gap: f64,
}

#[cfg(not(test))]
fn memo_enabled() -> bool {
    true
}

#[cfg(test)]
thread_local! {
    static MEMO: std::cell::Cell<bool> = const { std::cell::Cell::new(true) };
}

#[cfg(test)]
fn memo_enabled() -> bool {
    MEMO.get()
}

/// Velocity accuracy of the impulse solve in a step of `step`: what the poses can tell. A vertex
/// whose velocity is off by it moves by at most half the floor's slop in the step, so a vertex
/// the solve brings to the floor ends the step touching it, and by at most a tenth of the calm
/// distance over [`SLEEP_TIME`], so a piece that friction holds cannot creep out of its calm
/// window before it sleeps. It is never finer than a millionth of the resting speed (what
/// gravity adds in two steps: the accuracy before, which the smallest pieces keep). Gauss–Seidel
/// converges linearly, each factor of ten of accuracy costing it a fixed number of sweeps: the
/// benchmark's 5 to 8 cm pieces at 240 steps/s get ~1.3e-4 of the resting speed, not 1e-6.
fn tolerance_of(resting_speed: f64, body: &Body, step: f64) -> f64 {
    let within_slop = 0.5 * SLOP * body.radius() / step;
    let within_calm = 0.1 * CALM_DISTANCE * body.radius() / SLEEP_TIME;
    (1e-6 * resting_speed)
        .max(within_slop.min(within_calm))
        .max(1e-12)
}

/// Moves the piece up so that no vertex is below the floor; returns the lowest vertex's height
/// above the floor after that.
fn lift(body: &mut Body, floor_z: f64) -> f64 {
    let depth = floor_z - body.lowest_z();
    if depth > 0.0 {
        body.x.z += depth;
    }
    (-depth).max(0.0)
}

/// Counts how long the piece has stayed within 1e-3 r of the floor without moving more than
/// 1e-3 r or turning more than 1e-3 rad (r its radius); after [`SLEEP_TIME`] it is put to rest on
/// the floor (lowered by that gap at most). Judging rest by displacement, not by velocity, makes it
/// immune to the g·dt a single step of gravity puts into the velocity.
fn update_calm(body: &mut Body, h: f64, gap: f64, floor_z: f64) {
    let tolerance = CALM_DISTANCE * body.radius();
    if gap > tolerance {
        body.calm = 0.0;
        return;
    }
    let (x0, q0) = body.calm_anchor;
    // Turned by at most 1e-3 rad: 2·acos(|q·q₀|) ≤ 1e-3, decided without the arc cosine.
    let still =
        body.calm > 0.0 && (body.x - x0).length() <= tolerance && body.q_body().dot(q0).abs() >= CALM_COS;
    if !still {
        body.calm_anchor = (body.x, body.q_body());
        body.calm = h;
        return;
    }
    body.calm += h;
    if body.calm >= SLEEP_TIME {
        body.asleep = true;
        body.v = DVec3::ZERO;
        body.l = DVec3::ZERO;
        body.x.z -= body.lowest_z() - floor_z;
    }
}

#[cfg(test)]
mod tests {
    use glam::DQuat;

    use super::*;
    use crate::sim::flight::tests::cuboid;
    use crate::sim::mass_properties::tests::box_mesh;

    /// A box of half-size `half`, turned by `tilt`, its lowest vertex `height` above z = 0.
    fn tilted_box(half: DVec3, tilt: DQuat, height: f64) -> Body {
        let (p, _) = box_mesh(-half, half);
        let low = p.iter().map(|&v| (tilt * v).z).fold(f64::INFINITY, f64::min);
        cuboid(half, tilt, DVec3::new(0.3, -0.2, height - low))
    }

    /// Everything a step can change, bit for bit.
    fn bits(b: &Body) -> Vec<u64> {
        let mut out: Vec<u64> = [b.x.to_array(), b.v.to_array(), b.l.to_array()]
            .concat()
            .into_iter()
            .chain(b.q_body().to_array())
            .chain([b.calm, b.calm_anchor.0.x, b.calm_anchor.0.y, b.calm_anchor.0.z])
            .chain(b.calm_anchor.1.to_array())
            .map(f64::to_bits)
            .collect();
        out.push(u64::from(b.asleep));
        for &(vertex, n, t) in &b.warm {
            out.extend([u64::from(vertex), n.to_bits(), t.x.to_bits(), t.y.to_bits()]);
        }
        out
    }

    #[test]
    fn the_rest_memo_repeats_the_step_bit_for_bit() {
        let floor = Floor {
            z: 0.0,
            restitution: 0.4,
            friction: 0.5,
        };
        let (gravity, h) = (DVec3::new(0.0, 0.0, -9.81), 1.0 / 240.0);
        let cases = [
            (
                DVec3::new(0.2, 0.15, 0.1),
                DQuat::from_euler(glam::EulerRot::XYZ, 0.05, 0.03, 0.4),
                DVec3::ZERO,
                DVec3::ZERO,
            ),
            (
                DVec3::new(0.05, 0.1, 0.2),
                DQuat::from_euler(glam::EulerRot::XYZ, 0.2, -0.1, 1.0),
                DVec3::new(0.8, 0.3, 0.0),
                DVec3::new(1.0, -2.0, 3.0),
            ),
            (
                DVec3::new(0.3, 0.02, 0.1),
                DQuat::from_euler(glam::EulerRot::XYZ, -0.3, 0.6, 0.0),
                DVec3::new(-0.5, 0.0, -1.0),
                DVec3::new(0.0, 5.0, 0.0),
            ),
        ];
        for (case, (half, tilt, v, omega)) in cases.into_iter().enumerate() {
            let mut with = tilted_box(half, tilt, 0.2);
            with.set_velocity(v, omega);
            let mut without = with.clone();
            let (mut repeated, mut exact) = (0, 0);
            for step in 0..1200 {
                let memo = with.rest.is_some();
                MEMO.set(true);
                advance(&mut with, Integrator::ExplicitEuler, gravity, h, &floor);
                MEMO.set(false);
                advance(&mut without, Integrator::ExplicitEuler, gravity, h, &floor);
                MEMO.set(true);
                assert_eq!(bits(&with), bits(&without), "case {case} step {step}");
                repeated += usize::from(memo && with.rest.is_some());
                exact += usize::from(!with.asleep && with.v == DVec3::ZERO && with.l == DVec3::ZERO);
            }
            // It came to rest exactly, and most of the calm window was spent in repeated steps
            // (the window is 72 steps).
            assert!(with.asleep, "case {case}: not asleep");
            assert!(
                exact > 60 && repeated > 60,
                "case {case}: {exact} exact, {repeated} repeated"
            );
        }
    }

    #[test]
    fn the_calm_cosine_is_the_angle_threshold() {
        // glam's angle_between is 2·acos(clamp(|q·q₀|, −1, 1)): the same decision on both sides
        // of the threshold (and at |q·q₀| rounded above 1, and NaN).
        let angle_ok = |c: f64| c.clamp(-1.0, 1.0).acos() * 2.0 <= 1e-3;
        let at = CALM_COS.to_bits();
        for bits in at - 100_000..at + 100_000 {
            let c = f64::from_bits(bits);
            assert_eq!(c >= CALM_COS, angle_ok(c), "{c:e}");
        }
        for c in [0.0, 0.5, 0.999, 1.0, 1.0 + f64::EPSILON, f64::NAN] {
            assert_eq!(c >= CALM_COS, angle_ok(c), "{c:e}");
        }
        assert!(!angle_ok(f64::from_bits(at - 1)) && angle_ok(CALM_COS));
    }

    #[test]
    fn the_solver_tolerance_is_what_the_poses_resolve() {
        let g = 9.81;
        for size in [1e-3, 0.05, 1.0, 100.0] {
            let body = tilted_box(DVec3::splat(size / 2.0), DQuat::IDENTITY, 0.0);
            let r = body.radius();
            for step in [1e-5, 1.0 / 2400.0, 1.0 / 240.0, 1.0 / 24.0] {
                let resting = 2.0 * g * step;
                let tolerance = tolerance_of(resting, &body, step);
                // Never finer than before, and where it is coarser, a vertex off by it stays
                // within half the slop in a step and within a tenth of the calm distance over
                // the calm window.
                assert!(tolerance >= 1e-6 * resting, "{size} m, {step} s");
                if tolerance > 1e-6 * resting {
                    assert!(tolerance * step <= 0.5 * SLOP * r * (1.0 + 1e-12));
                    assert!(tolerance * SLEEP_TIME <= 0.1 * CALM_DISTANCE * r * (1.0 + 1e-12));
                }
            }
        }
        // The benchmark's pieces (radius ~6 cm) at 240 steps/s: ~1e-4 of the resting speed.
        let body = tilted_box(DVec3::splat(0.04), DQuat::IDENTITY, 0.0);
        let ratio = tolerance_of(2.0 * g / 240.0, &body, 1.0 / 240.0) / (2.0 * g / 240.0);
        assert!((5e-5..5e-4).contains(&ratio), "{ratio:e}");
    }

    #[test]
    fn a_box_flat_on_the_floor_rests_exactly() {
        let floor = Floor {
            z: 0.0,
            restitution: 0.4,
            friction: 0.5,
        };
        let mut body = tilted_box(DVec3::new(0.2, 0.1, 0.05), DQuat::IDENTITY, 0.0);
        // Slowly sliding and turning: friction can stop it within one step.
        body.set_velocity(DVec3::new(0.003, -0.002, 0.0), DVec3::new(0.0, 0.0, 0.01));
        let x = body.x;
        advance(
            &mut body,
            Integrator::ExplicitEuler,
            DVec3::new(0.0, 0.0, -9.81),
            1.0 / 240.0,
            &floor,
        );
        assert_eq!((body.v, body.l), (DVec3::ZERO, DVec3::ZERO));
        assert_eq!(body.x, x);
        // The four corners share the weight of one step of gravity and the momentum taken out.
        let normal: f64 = body.warm.iter().map(|w| w.1).sum();
        assert_eq!(body.warm.len(), 4);
        assert!((normal - body.mass * 9.81 / 240.0).abs() < 1e-12 * normal);
    }
}
