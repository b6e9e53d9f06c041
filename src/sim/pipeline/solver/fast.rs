//! The same sweeps as [`super::solve_velocities`] and [`super::solve_positions`], four rows at a
//! time in vector lanes, over Jacobians made once per solve.
//!
//! A contact's velocity along a direction d is u_d = d·(v_A − v_B) + (r_A×d)·ω_A − (r_B×d)·ω_B,
//! and an impulse λ along d changes the velocities by v_A += λ d/m_A, ω_A += λ I_A⁻¹(r_A×d) (and
//! the opposite for B). The plain sweeps form the cross products and the inverse inertia's
//! product at every visit; here each of a row's three directions keeps r_A×d, r_B×d and their
//! images under I⁻¹, so a visit is a few dot products and scaled additions. The rows come in
//! [`super::batches`] that share no body, one row per lane: a batch's update is exactly the
//! Gauss–Seidel updates of its rows one after the other, and a core that would wait on one
//! row's chain of dependent operations (a square root and a division among them) works on four.
//! The update is written once ([`velocity_update`], [`position_update`]), generic over
//! [`Lane`]: for one row it is the same bits as in a lane.
//!
//! The floor, and the unused lanes of a batch, are bodies of zero inverse mass and inertia
//! (one for each lane, after the island's bodies) whose velocities stay exactly zero. The torques
//! the impulses add to the angular momenta are summed once at the end from the accumulated
//! impulses. The arithmetic is the plain sweeps' in another order, so the two agree to
//! rounding, not to the bit (tests below and in `tests/sim_piece_contacts.rs`).

use glam::{DMat3, DVec3};
use wide::f64x4;

use super::batches::LANES;
use super::lane::{Lane, V3, scatter};
use super::{POSITION_ITERATIONS, Row, SolverBody, VELOCITY_ITERATIONS};

/// One direction of a row: the linear part d, the angular parts r×d of both bodies, their
/// images under the inverse inertias, and 1/(d·K·d).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Axis<T> {
    d: V3<T>,
    ja: V3<T>,
    jb: V3<T>,
    ma: V3<T>,
    mb: V3<T>,
    mass: T,
}

/// A body's (pseudo-)velocities.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Vel<T> {
    v: V3<T>,
    w: V3<T>,
}

impl<T: Lane> Vel<T> {
    fn zero() -> Vel<T> {
        Vel {
            v: V3::splat(0.0),
            w: V3::splat(0.0),
        }
    }
}

impl<T: Lane> Axis<T> {
    /// The velocity of A's point relative to B's along d.
    #[inline(always)]
    fn speed(&self, a: &Vel<T>, b: &Vel<T>) -> T {
        self.d.dot(a.v - b.v) + self.ja.dot(a.w) - self.jb.dot(b.w)
    }

    /// Applies the impulse λ along d to A and −λ to B (inverse masses `ima`, `imb`).
    #[inline(always)]
    fn apply(&self, a: &mut Vel<T>, b: &mut Vel<T>, (ima, imb): (T, T), lambda: T) {
        a.v = a.v + self.d.scale(lambda * ima);
        a.w = a.w + self.ma.scale(lambda);
        b.v = b.v - self.d.scale(lambda * imb);
        b.w = b.w - self.mb.scale(lambda);
    }
}

/// What a solve keeps fixed of a row: the bodies' inverse masses, the normal and tangent axes,
/// the normal targets of the velocities and of the position correction, and the least position
/// impulse (0 for a push, −∞ for a bounce's lag, an equality).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Constants<T> {
    inv_mass: (T, T),
    n: Axis<T>,
    t: [Axis<T>; 2],
    target: T,
    push: T,
    least_jp: T,
}

impl Constants<f64> {
    /// The constants of `row` between `bodies`.
    fn of(row: &Row, bodies: &[SolverBody]) -> Constants<f64> {
        let v3 = V3::from_dvec3;
        let ia = bodies[row.a].inv_inertia;
        let ib = row.b.map_or(DMat3::ZERO, |b| bodies[b].inv_inertia);
        let axis = |d: DVec3, mass: f64| {
            let (ja, jb) = (row.ra.cross(d), row.rb.cross(d));
            Axis {
                d: v3(d),
                ja: v3(ja),
                jb: v3(jb),
                ma: v3(ia * ja),
                mb: v3(ib * jb),
                mass,
            }
        };
        Constants {
            inv_mass: (bodies[row.a].inv_mass, row.b.map_or(0.0, |b| bodies[b].inv_mass)),
            n: axis(row.n, row.mass_n),
            t: [axis(row.t[0], row.mass_t[0]), axis(row.t[1], row.mass_t[1])],
            target: row.target,
            push: row.push,
            least_jp: if row.lag { f64::NEG_INFINITY } else { 0.0 },
        }
    }

    /// An unused lane's: no body, no impulse.
    fn of_none() -> Constants<f64> {
        let zero = V3::splat(0.0);
        let axis = Axis {
            d: zero,
            ja: zero,
            jb: zero,
            ma: zero,
            mb: zero,
            mass: 0.0,
        };
        Constants {
            inv_mass: (0.0, 0.0),
            n: axis,
            t: [axis; 2],
            target: 0.0,
            push: 0.0,
            least_jp: 0.0,
        }
    }
}

impl Constants<f64x4> {
    /// Row k of `rows` in lane k.
    fn lanes(rows: &[Constants<f64>; LANES]) -> Constants<f64x4> {
        let [r0, r1, r2, r3] = rows;
        let s = |f: fn(&Constants<f64>) -> f64| f64x4::from([f(r0), f(r1), f(r2), f(r3)]);
        let v = |f: &dyn Fn(&Constants<f64>) -> V3<f64>| V3::lanes([f(r0), f(r1), f(r2), f(r3)]);
        let axis = |f: fn(&Constants<f64>) -> &Axis<f64>| Axis {
            d: v(&|c| f(c).d),
            ja: v(&|c| f(c).ja),
            jb: v(&|c| f(c).jb),
            ma: v(&|c| f(c).ma),
            mb: v(&|c| f(c).mb),
            mass: f64x4::from([f(r0).mass, f(r1).mass, f(r2).mass, f(r3).mass]),
        };
        Constants {
            inv_mass: (s(|c| c.inv_mass.0), s(|c| c.inv_mass.1)),
            n: axis(|c| &c.n),
            t: [axis(|c| &c.t[0]), axis(|c| &c.t[1])],
            target: s(|c| c.target),
            push: s(|c| c.push),
            least_jp: s(|c| c.least_jp),
        }
    }
}

/// A row's accumulated impulses: normal, tangential, position correction.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Impulses<T> {
    jn: T,
    jt: [T; 2],
    jp: T,
}

/// One Gauss–Seidel update of a row's velocities (bodies `a`, `b`): the normal impulse that
/// brings u·n to its target, kept ≥ 0, then the friction that stops the sliding, both tangents
/// from the same velocities, kept in the cone |λ_t| ≤ μ λ_n.
#[inline(always)]
pub(crate) fn velocity_update<T: Lane>(
    c: &Constants<T>,
    j: &mut Impulses<T>,
    a: &mut Vel<T>,
    b: &mut Vel<T>,
    friction: T,
) {
    let zero = T::splat(0.0);
    let un = c.n.speed(a, b);
    let jn = (j.jn + c.n.mass * (c.target - un)).max(zero);
    c.n.apply(a, b, c.inv_mass, jn - j.jn);
    j.jn = jn;
    let (t0, t1) = (&c.t[0], &c.t[1]);
    let (u0, u1) = (t0.speed(a, b), t1.speed(a, b));
    let (j0, j1) = (j.jt[0] - t0.mass * u0, j.jt[1] - t1.mass * u1);
    let (norm, limit) = ((j0 * j0 + j1 * j1).sqrt(), friction * jn);
    let scale = norm.select_gt(limit, limit / norm, T::splat(1.0));
    let (j0, j1) = (j0 * scale, j1 * scale);
    let (d0, d1) = (j0 - j.jt[0], j1 - j.jt[1]);
    t0.apply(a, b, c.inv_mass, d0);
    t1.apply(a, b, c.inv_mass, d1);
    j.jt = [j0, j1];
}

/// One update of a row's position correction (pseudo-velocities `a`, `b`): the normal impulse
/// that separates the points at the row's push speed, kept ≥ its least value.
#[inline(always)]
pub(crate) fn position_update<T: Lane>(
    c: &Constants<T>,
    j: &mut Impulses<T>,
    a: &mut Vel<T>,
    b: &mut Vel<T>,
) {
    let un = c.n.speed(a, b);
    let jp = (j.jp + c.n.mass * (c.push - un)).max(c.least_jp);
    c.n.apply(a, b, c.inv_mass, jp - j.jp);
    j.jp = jp;
}

/// A batch: the bodies of its lanes (indices into the solve's velocities) and its rows.
struct Batch {
    a: [usize; LANES],
    b: [usize; LANES],
    c: Constants<f64x4>,
}

/// The batches of one solve.
pub(crate) struct Solver {
    batches: Vec<Batch>,
    /// Row of each lane of each batch, `None` for an unused lane.
    rows: Vec<[Option<usize>; LANES]>,
    bodies: usize,
}

impl Solver {
    /// The batches of `rows` between `bodies`: the rows `order[starts[i]..starts[i + 1]]` make
    /// batch i ([`super::batches::batches`]).
    pub(crate) fn new(bodies: &[SolverBody], rows: &[Row], order: &[usize], starts: &[usize]) -> Solver {
        let n = bodies.len();
        let mut batches = Vec::with_capacity(starts.len());
        let mut lanes = Vec::with_capacity(starts.len());
        let none = Constants::of_none();
        for w in starts.windows(2) {
            let lane_rows: [Option<usize>; LANES] =
                std::array::from_fn(|k| (w[0] + k < w[1]).then(|| order[w[0] + k]));
            // Lane k's floor is body n + k; an unused lane pushes body n + LANES + k on it.
            let a = std::array::from_fn(|k| lane_rows[k].map_or(n + LANES + k, |r| rows[r].a));
            let b = std::array::from_fn(|k| lane_rows[k].and_then(|r| rows[r].b).unwrap_or(n + k));
            let c: [Constants<f64>; LANES] =
                std::array::from_fn(|k| lane_rows[k].map_or(none, |r| Constants::of(&rows[r], bodies)));
            batches.push(Batch {
                a,
                b,
                c: Constants::lanes(&c),
            });
            lanes.push(lane_rows);
        }
        Solver {
            batches,
            rows: lanes,
            bodies: n,
        }
    }

    /// The accumulated impulses of the rows, by batch.
    fn impulses(&self, rows: &[Row]) -> Vec<Impulses<f64x4>> {
        self.rows
            .iter()
            .map(|lanes| {
                let of = |f: &dyn Fn(&Row) -> f64| {
                    f64x4::from(std::array::from_fn(|k| lanes[k].map_or(0.0, |r| f(&rows[r]))))
                };
                Impulses {
                    jn: of(&|r| r.jn),
                    jt: [of(&|r| r.jt[0]), of(&|r| r.jt[1])],
                    jp: of(&|r| r.jp),
                }
            })
            .collect()
    }

    /// The rows' accumulated impulses back from the lanes.
    fn keep(&self, impulses: &[Impulses<f64x4>], rows: &mut [Row]) {
        for (lanes, j) in self.rows.iter().zip(impulses) {
            let (jn, j0, j1, jp) = (
                j.jn.to_array(),
                j.jt[0].to_array(),
                j.jt[1].to_array(),
                j.jp.to_array(),
            );
            for (k, r) in lanes.iter().enumerate() {
                if let Some(r) = *r {
                    let row = &mut rows[r];
                    (row.jn, row.jt, row.jp) = (jn[k], [j0[k], j1[k]], jp[k]);
                }
            }
        }
    }

    /// The velocities of the bodies, then the floors and the unused lanes' bodies (all zero).
    fn slots(&self, of: impl Fn(usize) -> (DVec3, DVec3)) -> Vec<Vel<f64>> {
        (0..self.bodies + 2 * LANES)
            .map(|i| {
                if i < self.bodies {
                    let (v, w) = of(i);
                    Vel {
                        v: V3::from_dvec3(v),
                        w: V3::from_dvec3(w),
                    }
                } else {
                    Vel::zero()
                }
            })
            .collect()
    }

    /// One pass over the batches in order: each batch's bodies loaded into the lanes, `update`d,
    /// and written back before the next batch reads them.
    #[inline(always)]
    fn sweep(
        &self,
        vel: &mut [Vel<f64>],
        impulses: &mut [Impulses<f64x4>],
        mut update: impl FnMut(&Constants<f64x4>, &mut Impulses<f64x4>, &mut Vel<f64x4>, &mut Vel<f64x4>),
    ) {
        for (batch, j) in self.batches.iter().zip(impulses) {
            let (mut a, mut b) = (load(vel, &batch.a), load(vel, &batch.b));
            update(&batch.c, j, &mut a, &mut b);
            store(vel, &batch.a, a);
            store(vel, &batch.b, b);
        }
    }

    /// [`super::solve_velocities`]: the warm start (the rows' impulses clamped to the cone),
    /// then the sweeps; the bodies' velocities and added angular momenta and the rows'
    /// accumulated impulses are updated.
    pub(crate) fn velocities(&self, bodies: &mut [SolverBody], rows: &mut [Row], friction: f64) {
        for row in rows.iter_mut() {
            super::clamp_warm_start(row, friction);
        }
        let mut impulses = self.impulses(rows);
        let mut vel = self.slots(|i| (bodies[i].v, bodies[i].w));
        self.sweep(&mut vel, &mut impulses, |c, j, a, b| {
            c.n.apply(a, b, c.inv_mass, j.jn);
            c.t[0].apply(a, b, c.inv_mass, j.jt[0]);
            c.t[1].apply(a, b, c.inv_mass, j.jt[1]);
        });
        let friction = f64x4::splat(friction);
        for _ in 0..VELOCITY_ITERATIONS {
            self.sweep(&mut vel, &mut impulses, |c, j, a, b| {
                velocity_update(c, j, a, b, friction)
            });
        }
        for (body, s) in bodies.iter_mut().zip(&vel) {
            (body.v, body.w) = (s.v.to_dvec3(), s.w.to_dvec3());
        }
        // The torques of the accumulated impulses: r_A × λ on A, −r_B × λ on B.
        let mut dl = vec![DVec3::ZERO; self.bodies + 2 * LANES];
        for (batch, j) in self.batches.iter().zip(&impulses) {
            let c = &batch.c;
            let ta = c.n.ja.scale(j.jn) + c.t[0].ja.scale(j.jt[0]) + c.t[1].ja.scale(j.jt[1]);
            let tb = c.n.jb.scale(j.jn) + c.t[0].jb.scale(j.jt[0]) + c.t[1].jb.scale(j.jt[1]);
            for (k, (ta, tb)) in scatter(ta).into_iter().zip(scatter(tb)).enumerate() {
                dl[batch.a[k]] += ta;
                dl[batch.b[k]] -= tb;
            }
        }
        for (body, dl) in bodies.iter_mut().zip(dl) {
            body.dl = dl;
        }
        self.keep(&impulses, rows);
    }

    /// [`super::solve_positions`]: the pseudo-velocities of the position correction.
    pub(crate) fn positions(&self, bodies: &mut [SolverBody], rows: &mut [Row]) {
        if rows.iter().all(|r| r.push == 0.0) {
            return;
        }
        let mut impulses = self.impulses(rows);
        let mut vel = self.slots(|_| (DVec3::ZERO, DVec3::ZERO));
        for _ in 0..POSITION_ITERATIONS {
            self.sweep(&mut vel, &mut impulses, position_update);
        }
        for (body, s) in bodies.iter_mut().zip(&vel) {
            (body.vp, body.wp) = (s.v.to_dvec3(), s.w.to_dvec3());
        }
        self.keep(&impulses, rows);
    }
}

/// The velocities of bodies `of`, one per lane.
#[inline(always)]
fn load(vel: &[Vel<f64>], of: &[usize; LANES]) -> Vel<f64x4> {
    let lane = |f: fn(&Vel<f64>) -> f64| {
        f64x4::from([f(&vel[of[0]]), f(&vel[of[1]]), f(&vel[of[2]]), f(&vel[of[3]])])
    };
    Vel {
        v: V3 {
            x: lane(|s| s.v.x),
            y: lane(|s| s.v.y),
            z: lane(|s| s.v.z),
        },
        w: V3 {
            x: lane(|s| s.w.x),
            y: lane(|s| s.w.y),
            z: lane(|s| s.w.z),
        },
    }
}

/// Writes lane k of `x` back to body `of[k]`.
#[inline(always)]
fn store(vel: &mut [Vel<f64>], of: &[usize; LANES], x: Vel<f64x4>) {
    let (vx, vy, vz) = (x.v.x.to_array(), x.v.y.to_array(), x.v.z.to_array());
    let (wx, wy, wz) = (x.w.x.to_array(), x.w.y.to_array(), x.w.z.to_array());
    for k in 0..LANES {
        vel[of[k]] = Vel {
            v: V3 {
                x: vx[k],
                y: vy[k],
                z: vz[k],
            },
            w: V3 {
                x: wx[k],
                y: wy[k],
                z: wz[k],
            },
        };
    }
}

#[cfg(test)]
mod tests {
    use super::super::batches::batches;
    use super::super::{solve_positions, solve_velocities};
    use super::*;

    /// A small deterministic generator for the test's bodies and contacts.
    struct Lcg(u64);
    impl Lcg {
        fn next(&mut self) -> f64 {
            self.0 = self
                .0
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (self.0 >> 11) as f64 / (1u64 << 53) as f64
        }
        fn vec(&mut self) -> DVec3 {
            DVec3::new(self.next(), self.next(), self.next()) * 2.0 - 1.0
        }
    }

    #[test]
    fn the_lanes_agree_with_the_plain_sweeps() {
        let mut rng = Lcg(3);
        for case in 0..50 {
            let bodies: Vec<SolverBody> = (0..6)
                .map(|_| {
                    let m = 0.5 + rng.next();
                    let axes = DMat3::from_quat(glam::DQuat::from_scaled_axis(rng.vec()));
                    let inv = DVec3::new(1.0 + rng.next(), 1.0 + rng.next(), 1.0 + rng.next()) * (10.0 / m);
                    SolverBody {
                        inv_mass: 1.0 / m,
                        inv_inertia: axes * DMat3::from_diagonal(inv) * axes.transpose(),
                        v: rng.vec(),
                        w: rng.vec() * 3.0,
                        l0: DVec3::ZERO,
                        dl: DVec3::ZERO,
                        vp: DVec3::ZERO,
                        wp: DVec3::ZERO,
                    }
                })
                .collect();
            let rows: Vec<Row> = (0..15)
                .map(|k| {
                    let a = k % 6;
                    let b = Some((a + 1 + k % 5) % 6).filter(|_| k % 4 != 0);
                    let n = if b.is_none() {
                        DVec3::Z
                    } else {
                        rng.vec().normalize()
                    };
                    let gap = 0.004 * (rng.next() - 0.6);
                    let warm = (rng.next() * 0.01, rng.vec() * 0.002);
                    Row::new(
                        &bodies,
                        (a, b),
                        (rng.vec() * 0.05, rng.vec() * 0.05),
                        n,
                        gap,
                        0.4,
                        (0.08, 0.0),
                        1e-4,
                        1.0 / 240.0,
                        warm,
                    )
                })
                .collect();
            let (order, starts) = batches(bodies.len(), rows.iter().map(|r| (r.a, r.b)));
            let mut plain_rows: Vec<Row> = order.iter().map(|&k| rows[k]).collect();
            let mut fast_rows = rows.clone();
            let (mut plain, mut fast) = (bodies.clone(), bodies.clone());
            solve_velocities(&mut plain, &mut plain_rows, 0.5);
            solve_positions(&mut plain, &mut plain_rows);
            let solver = Solver::new(&bodies, &fast_rows, &order, &starts);
            solver.velocities(&mut fast, &mut fast_rows, 0.5);
            solver.positions(&mut fast, &mut fast_rows);
            for (p, f) in plain.iter().zip(&fast) {
                for (x, y) in [(p.v, f.v), (p.w, f.w), (p.dl, f.dl), (p.vp, f.vp), (p.wp, f.wp)] {
                    assert!(
                        (x - y).length() <= 1e-9 * (1.0 + x.length()),
                        "case {case}: {x} {y}"
                    );
                }
            }
            for (p, f) in plain_rows.iter().zip(order.iter().map(|&k| &fast_rows[k])) {
                for (x, y) in [(p.jn, f.jn), (p.jt[0], f.jt[0]), (p.jt[1], f.jt[1]), (p.jp, f.jp)] {
                    assert!((x - y).abs() <= 1e-9 * (1.0 + x.abs()), "case {case}: {x} {y}");
                }
            }
        }
    }

    #[test]
    fn an_update_gives_the_same_bits_in_a_lane_as_for_one_row() {
        let mut rng = Lcg(9);
        let mut v3 = || V3 {
            x: rng.next() - 0.5,
            y: rng.next() - 0.5,
            z: rng.next() - 0.5,
        };
        let axis = |v3: &mut dyn FnMut() -> V3<f64>| Axis {
            d: v3(),
            ja: v3(),
            jb: v3(),
            ma: v3(),
            mb: v3(),
            mass: 0.7,
        };
        let c = Constants {
            inv_mass: (1.3, 0.4),
            n: axis(&mut v3),
            t: [axis(&mut v3), axis(&mut v3)],
            target: 0.02,
            push: 0.01,
            least_jp: 0.0,
        };
        let (a0, b0) = (Vel { v: v3(), w: v3() }, Vel { v: v3(), w: v3() });
        let j0 = Impulses {
            jn: 0.05,
            jt: [0.01, -0.02],
            jp: 0.0,
        };
        let (mut a, mut b, mut j) = (a0, b0, j0);
        velocity_update(&c, &mut j, &mut a, &mut b, 0.5);
        position_update(&c, &mut j, &mut a, &mut b);
        // The same row in lane 2 of four.
        let lane = |x: f64| f64x4::from([0.0, 0.0, x, 0.0]);
        let l3 = |v: V3<f64>| V3 {
            x: lane(v.x),
            y: lane(v.y),
            z: lane(v.z),
        };
        let la = |x: &Axis<f64>| Axis {
            d: l3(x.d),
            ja: l3(x.ja),
            jb: l3(x.jb),
            ma: l3(x.ma),
            mb: l3(x.mb),
            mass: lane(x.mass),
        };
        let cl = Constants {
            inv_mass: (lane(c.inv_mass.0), lane(c.inv_mass.1)),
            n: la(&c.n),
            t: [la(&c.t[0]), la(&c.t[1])],
            target: lane(c.target),
            push: lane(c.push),
            least_jp: lane(c.least_jp),
        };
        let (mut al, mut bl) = (
            Vel {
                v: l3(a0.v),
                w: l3(a0.w),
            },
            Vel {
                v: l3(b0.v),
                w: l3(b0.w),
            },
        );
        let mut jl = Impulses {
            jn: lane(j0.jn),
            jt: [lane(j0.jt[0]), lane(j0.jt[1])],
            jp: lane(j0.jp),
        };
        velocity_update(&cl, &mut jl, &mut al, &mut bl, f64x4::splat(0.5));
        position_update(&cl, &mut jl, &mut al, &mut bl);
        let bits = |x: f64x4| x.to_array()[2].to_bits();
        for (x, y) in [
            (j.jn, jl.jn),
            (j.jt[0], jl.jt[0]),
            (j.jt[1], jl.jt[1]),
            (j.jp, jl.jp),
            (a.v.x, al.v.x),
            (a.w.z, al.w.z),
            (b.v.y, bl.v.y),
            (b.w.x, bl.w.x),
        ] {
            assert_eq!(x.to_bits(), bits(y));
        }
    }
}
