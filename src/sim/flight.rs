//! Torque-free turns of many pieces at once, bit for bit as one at a time.
//!
//! After the impact most steps of a piece begin with a free-flight trial ([`super::contact`]):
//! the piece is clear of the floor and turns torque-free over the whole step. These turns are
//! independent of each other and all have the same form, so the world computes them ahead of the
//! steps, [`LANES`] pieces at a time ([`Flock`]): every quantity of the turn is an array with one
//! piece per element, and every operation an element-wise loop over the array, which the compiler
//! turns into vector instructions (four or eight pieces per instruction). The scalar turn is
//! bound by its ~180 floating-point operations, not by their latency: spreading them over lanes
//! is what makes it cheaper.
//!
//! Each lane does what [`super::body::Body::rotate`] does with [`Gyro::rotate`]'s fixed-point
//! steps, with the same IEEE operations in the same order, so it gives the same bits:
//!
//! 1. R(q), as `DMat3::from_quat` (the body keeps this matrix with q, always computed so), and
//!    the body-frame momentum L₀ = R(q)ᵀ·L, each component a column of R dotted with L;
//! 2. |ω|² = |J L₀|² ≠ 0, and the lane's sub-steps: one of length h if h²|ω|² ≤ [`MAX_ANGLE`]²,
//!    else n = ⌈h·|ω|/MAX_ANGLE⌉ of length h/n ([`Gyro::rotate`]'s split step), at most
//!    [`MAX_SPLIT`]; each lane steps its own n times (and is left as it is while others go on);
//! 3. in each sub-step, the contraction bound k² below 0.05² (the fixed-point branch of the
//!    midpoint solve) and the passes L_m ← L₀ + D ∘ pairs(L_m) while the lane's error bound is
//!    above its tolerance: each lane stops after exactly as many passes as its scalar solve
//!    would make, and is left as it is (a select, not a further pass) while the others go on;
//! 4. q ⊗ (a/2, 1), a/2 = (h/2)·J·L_m, without glam's products by the Cayley factor's w = 1
//!    (exact), normalised as glam normalises (times 1/|q|, |q|² summed x, y, z, w), and the next
//!    sub-step's L₀ = 2 L_m − L₀; after the last, R(q₁).
//!
//! A lane that fails a test (no turn, more than [`MAX_SPLIT`] sub-steps, Newton's method in any
//! sub-step) has no turn ([`Flock::turn_of`]), and its piece takes the scalar step.
//!
//! What it costs is mostly moving numbers: a flock holds only its pieces' indices, the inputs
//! are read from the bodies when it turns (not copied in one by one as pieces join, whose
//! scalar stores the vector loads would wait for), and the step writes each turn straight into
//! its body. Eight lanes measured best (the benchmark, 1,000 pieces: four and sixteen were
//! slower; sixteen spill registers).

use glam::{DMat3, DQuat, DVec3};

use super::rotation::{Gyro, MAX_ANGLE, TOLERANCE};

/// Pieces turned together.
pub const LANES: usize = 8;

/// Most sub-steps a lane takes (more: the scalar step): every lane of a flock costs as many
/// sub-steps as its longest one.
const MAX_SPLIT: f64 = 8.0;

/// How many split lanes a flock's extra sub-step must carry to take it (else they take the
/// scalar step): a flock's sub-step costs about as much as a scalar split step (callgrind, the
/// benchmark: 1 counted fewer instructions than 4 or none).
const SPLIT_COST: f64 = 1.0;

/// One number per lane.
type Lanes = [f64; LANES];

/// `f(k)` for every lane k.
#[inline(always)]
fn each(f: impl FnMut(usize) -> f64) -> Lanes {
    std::array::from_fn(f)
}

/// A 3-vector per lane, by coordinate.
type Lanes3 = [Lanes; 3];

/// `f(c, k)` for every coordinate c and lane k.
#[inline(always)]
fn each3(f: impl Fn(usize, usize) -> f64) -> Lanes3 {
    [each(|k| f(0, k)), each(|k| f(1, k)), each(|k| f(2, k))]
}

/// `a · b` per lane, summed x, y, z as glam sums.
#[inline(always)]
fn dot(a: &Lanes3, b: &Lanes3) -> Lanes {
    each(|k| a[0][k] * b[0][k] + a[1][k] * b[1][k] + a[2][k] * b[2][k])
}

/// (L_y L_z, L_z L_x, L_x L_y) per lane (see [`Gyro`]).
#[inline(always)]
fn pairs(l: &Lanes3) -> Lanes3 {
    [
        each(|k| l[1][k] * l[2][k]),
        each(|k| l[2][k] * l[0][k]),
        each(|k| l[0][k] * l[1][k]),
    ]
}

/// R(q) per lane, by column then row, as `DMat3::from_quat`.
#[inline(always)]
fn matrix(q: &[Lanes; 4]) -> [Lanes3; 3] {
    let [x, y, z, w] = q;
    let (x2, y2, z2) = (
        each(|k| x[k] + x[k]),
        each(|k| y[k] + y[k]),
        each(|k| z[k] + z[k]),
    );
    let (xx, xy, xz) = (
        each(|k| x[k] * x2[k]),
        each(|k| x[k] * y2[k]),
        each(|k| x[k] * z2[k]),
    );
    let (yy, yz, zz) = (
        each(|k| y[k] * y2[k]),
        each(|k| y[k] * z2[k]),
        each(|k| z[k] * z2[k]),
    );
    let (wx, wy, wz) = (
        each(|k| w[k] * x2[k]),
        each(|k| w[k] * y2[k]),
        each(|k| w[k] * z2[k]),
    );
    [
        [
            each(|k| 1.0 - (yy[k] + zz[k])),
            each(|k| xy[k] + wz[k]),
            each(|k| xz[k] - wy[k]),
        ],
        [
            each(|k| xy[k] - wz[k]),
            each(|k| 1.0 - (xx[k] + zz[k])),
            each(|k| yz[k] + wx[k]),
        ],
        [
            each(|k| xz[k] + wy[k]),
            each(|k| yz[k] - wx[k]),
            each(|k| 1.0 - (xx[k] + yy[k])),
        ],
    ]
}

/// Up to [`LANES`] pieces to turn over the same step: which they are, the inputs of their
/// turns and, once [`Flock::turn`] has run, the turns, by lane.
pub struct Flock {
    len: usize,
    /// The caller's name for each piece (its index), in the order they joined.
    who: [usize; LANES],
    /// The turns: whether lane k turned here, and if so q₁ and R(q₁) (by column).
    usual: [bool; LANES],
    q1: [Lanes; 4],
    rot1: [Lanes3; 3],
}

impl Default for Flock {
    fn default() -> Flock {
        let zero = [0.0; LANES];
        Flock {
            len: 0,
            who: [0; LANES],
            usual: [false; LANES],
            q1: [zero; 4],
            rot1: [[zero; 3]; 3],
        }
    }
}

/// The turn of the piece in lane `lane` of a turned flock.
#[derive(Clone, Copy)]
pub struct Turn<'a> {
    flock: &'a Flock,
    lane: usize,
}

impl Turn<'_> {
    /// The new orientation q₁.
    #[inline]
    pub fn q(&self) -> DQuat {
        let (q, k) = (&self.flock.q1, self.lane);
        DQuat::from_xyzw(q[0][k], q[1][k], q[2][k], q[3][k])
    }

    /// R(q₁), as `DMat3::from_quat(q₁)`.
    #[inline]
    pub fn rot(&self) -> DMat3 {
        let (r, k) = (&self.flock.rot1, self.lane);
        let col = |c: usize| DVec3::new(r[c][0][k], r[c][1][k], r[c][2][k]);
        DMat3::from_cols(col(0), col(1), col(2))
    }
}

impl Flock {
    /// Adds piece `who`; returns whether the flock is now full.
    #[inline]
    pub fn push(&mut self, who: usize) -> bool {
        self.who[self.len] = who;
        self.len += 1;
        self.len == LANES
    }

    /// The pieces in the flock.
    pub fn len(&self) -> usize {
        self.len
    }

    /// The caller's name of the piece that joined `lane`-th.
    pub fn who(&self, lane: usize) -> usize {
        self.who[lane]
    }

    /// The turn of that piece, if the flock made it (else the piece takes the scalar step).
    #[inline]
    pub fn turn_of(&self, lane: usize) -> Option<Turn<'_>> {
        self.usual[lane].then_some(Turn { flock: self, lane })
    }

    /// Empties the flock.
    pub fn clear(&mut self) {
        self.len = 0;
    }

    /// Computes the turns over `h` ([`Flock::turn_of`]) of the pieces, whose orientation q
    /// (principal frame → world), world angular momentum L and inverse principal moments J are
    /// `input(who)`.
    #[inline]
    pub fn turn<'a>(&mut self, h: f64, input: impl Fn(usize) -> (&'a DQuat, &'a DVec3, &'a DVec3)) {
        // Spare lanes repeat the first piece (their results are not used), so every lane
        // computes with ordinary numbers.
        let who: [usize; LANES] = std::array::from_fn(|k| self.who[if k < self.len { k } else { 0 }]);
        let inputs: [_; LANES] = std::array::from_fn(|k| input(who[k]));
        let q = [
            each(|k| inputs[k].0.x),
            each(|k| inputs[k].0.y),
            each(|k| inputs[k].0.z),
            each(|k| inputs[k].0.w),
        ];
        let l = each3(|c, k| inputs[k].1[c]);
        let j = each3(|c, k| inputs[k].2[c]);
        let gyros: [Gyro; LANES] = std::array::from_fn(|k| Gyro::new(*inputs[k].2));
        let delta = each3(|c, k| gyros[k].delta()[c]);
        let spread = each(|k| gyros[k].spread());
        self.compute(h, &q, &l, &j, &delta, &spread);
    }

    /// The turns over `h` from orientations `q`, momenta `l` and constants `j`, `delta`,
    /// `spread` (see [`Gyro`]), by lane.
    #[inline(never)]
    fn compute(&mut self, h: f64, q: &[Lanes; 4], l: &Lanes3, j: &Lanes3, delta: &Lanes3, spread: &Lanes) {
        // 1. L₀ = R(q)ᵀ·L.
        let rot = matrix(q);
        let mut l0 = [dot(&rot[0], l), dot(&rot[1], l), dot(&rot[2], l)];
        // 2. The sub-steps, as [`Gyro::rotate`] counts them: one if h²|ω|² ≤ MAX_ANGLE², else
        // ⌈h·|ω|/MAX_ANGLE⌉ of length h/n. A lane with no turn or more than MAX_SPLIT
        // sub-steps takes the scalar step (`usual` false; as does NaN, failing both tests).
        let omega = each3(|c, k| j[c][k] * l0[c][k]);
        let omega2 = dot(&omega, &omega);
        let n = each(|k| {
            if h * h * omega2[k] <= MAX_ANGLE * MAX_ANGLE {
                1.0
            } else {
                (h * omega2[k].sqrt() / MAX_ANGLE).ceil().clamp(1.0, 1e6)
            }
        });
        // The sub-steps lane k takes here, 0 for none (masks as numbers: compared where
        // needed, they stay vector masks).
        let mut live = each(|k| {
            if (omega2[k] != 0.0) & (n[k] <= MAX_SPLIT) {
                n[k]
            } else {
                0.0
            }
        });
        let step = each(|k| if n[k] == 1.0 { h } else { h / n[k] });
        let half = each(|k| 0.5 * step[k]);
        let d = each3(|c, k| half[k] * delta[c][k]);
        let mut steps = live.iter().fold(0.0, |most: f64, &n| most.max(n));
        // The split lanes are worth their extra sub-steps only if there are enough of them, else
        // they take the scalar step and the flock one sub-step.
        let splits = live.iter().filter(|&&n| n > 1.0).count() as f64;
        if splits < SPLIT_COST * (steps - 1.0) {
            live = each(|k| if live[k] > 1.0 { 0.0 } else { live[k] });
            steps = steps.min(1.0);
        }
        let mut q = *q;
        // The first sub-step, in every lane that turns here, then the split lanes' others.
        sub_step(&mut q, &mut l0, &mut live, 0.0, &half, &d, j, spread);
        if steps > 1.0 {
            more_sub_steps(&mut q, &mut l0, &mut live, steps, &half, &d, j, spread);
        }
        // R(q₁).
        self.rot1 = matrix(&q);
        self.q1 = q;
        self.usual = std::array::from_fn(|k| live[k] > 0.0);
    }
}

/// Sub-steps 2 to `steps` of the lanes that take that many ([`Flock::compute`]'s `n`).
#[inline(never)]
#[allow(clippy::too_many_arguments)]
fn more_sub_steps(
    q: &mut [Lanes; 4],
    l0: &mut Lanes3,
    live: &mut Lanes,
    steps: f64,
    half: &Lanes,
    d: &Lanes3,
    j: &Lanes3,
    spread: &Lanes,
) {
    let mut sub = 1.0;
    while sub < steps {
        sub_step(q, l0, live, sub, half, d, j, spread);
        sub += 1.0;
    }
}

/// Sub-step `sub` (from 0), of length 2·`half`, of the lanes that take more than `sub` (`live`;
/// the others are left as they are): `q` becomes q ⊗ (a/2, 1) normalised and `l0` the next
/// sub-step's L₀; a lane whose k² is not below 0.05² takes none (Newton's method: the scalar
/// step).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn sub_step(
    q: &mut [Lanes; 4],
    l0_out: &mut Lanes3,
    live: &mut Lanes,
    sub: f64,
    half: &Lanes,
    d: &Lanes3,
    j: &Lanes3,
    spread: &Lanes,
) {
    let l0 = *l0_out;
    // 3. The contraction bound k² below 0.05² (else Newton's method: the scalar step),
    // the predictor and the fixed-point passes, each lane until its own bound is below
    // its tolerance ([`Gyro`]'s solve).
    let l2 = dot(&l0, &l0);
    let k2 = each(|k| {
        let s = half[k] * spread[k];
        s * s * l2[k]
    });
    *live = each(|k| if k2[k] < 0.05 * 0.05 { live[k] } else { 0.0 });
    let on = |k: usize| sub < live[k];
    let f0 = pairs(&l0);
    let f0 = each3(|c, k| d[c][k] * f0[c][k]);
    let mut lm = each3(|c, k| l0[c][k] + f0[c][k]);
    let f02 = dot(&f0, &f0);
    let mut error2 = each(|k| 1.18 * k2[k] * f02[k]);
    let contraction2 = each(|k| 1.06 * k2[k]);
    // Lanes not stepping never pass (an infinite tolerance): their bound need not fall.
    let tolerance2 = each(|k| {
        if on(k) {
            TOLERANCE * TOLERANCE * l2[k]
        } else {
            f64::INFINITY
        }
    });
    // Whether lane k passes again, computed in every lane, then whether any does.
    let passes = |error2: &Lanes, k: usize| error2[k] > tolerance2[k];
    while (0..LANES).fold(false, |any, k| any | passes(&error2, k)) {
        let p = pairs(&lm);
        lm = each3(|c, k| {
            let next = l0[c][k] + d[c][k] * p[c][k];
            if passes(&error2, k) { next } else { lm[c][k] }
        });
        error2 = each(|k| {
            if passes(&error2, k) {
                error2[k] * contraction2[k]
            } else {
                error2[k]
            }
        });
    }
    // 4. q ⊗ (a/2, 1), normalised, and the next sub-step's L₀ = 2 L_m − L₀.
    let a = each3(|c, k| half[k] * j[c][k] * lm[c][k]);
    let [x0, y0, z0, w0] = *q;
    let [x1, y1, z1] = &a;
    let x = each(|k| w0[k] * x1[k] + x0[k] + y0[k] * z1[k] - z0[k] * y1[k]);
    let y = each(|k| w0[k] * y1[k] - x0[k] * z1[k] + y0[k] + z0[k] * x1[k]);
    let z = each(|k| w0[k] * z1[k] + x0[k] * y1[k] - y0[k] * x1[k] + z0[k]);
    let w = each(|k| w0[k] - x0[k] * x1[k] - y0[k] * y1[k] - z0[k] * z1[k]);
    let recip = each(|k| 1.0 / (x[k] * x[k] + y[k] * y[k] + z[k] * z[k] + w[k] * w[k]).sqrt());
    let next = [x, y, z, w];
    let turned = |c: usize| each(|k| if on(k) { next[c][k] * recip[k] } else { q[c][k] });
    *q = [turned(0), turned(1), turned(2), turned(3)];
    *l0_out = each3(|c, k| {
        if on(k) {
            2.0 * lm[c][k] - l0[c][k]
        } else {
            l0[c][k]
        }
    });
}

#[cfg(test)]
pub(crate) mod tests {
    use glam::DVec3;

    use crate::sim::body::Body;
    use crate::sim::mass_properties::MassProperties;
    use crate::sim::mass_properties::tests::box_mesh;
    use crate::sim::pieces::PieceSolid;

    use super::*;

    /// A box of half-size `half`, turned by `tilt`, centred at `centre`.
    pub(crate) fn cuboid(half: DVec3, tilt: DQuat, centre: DVec3) -> Body {
        let (p, t) = box_mesh(-half, half);
        let p: Vec<DVec3> = p.iter().map(|&v| tilt * v + centre).collect();
        let solid = PieceSolid {
            node: 0,
            name: "box".into(),
            props: MassProperties::of_mesh(&p, &t),
            vertices: p,
        };
        Body::new(&solid, 917.0)
    }

    /// Spins of every kind: slow and fast (a split step), about one axis or tumbling, tiny,
    /// huge, none.
    pub(crate) const SPINS: [DVec3; 10] = [
        DVec3::new(0.3, -1.2, 2.0),
        DVec3::new(40.0, 5.0, -3.0),
        DVec3::ZERO,
        DVec3::new(-2.0, 0.5, 0.1),
        DVec3::new(0.0, 9.0, 0.0),
        DVec3::new(7.0, -7.0, 7.0),
        DVec3::new(1e-9, 2e-9, -1e-9),
        DVec3::new(3.0, 20.0, -11.0),
        DVec3::new(0.0, 0.0, -0.5),
        DVec3::new(15.0, 0.1, 0.2),
    ];

    /// Bodies of varied shapes (cubes, slabs, a sliver), orientations and spins.
    pub(crate) fn bodies(n: usize) -> Vec<Body> {
        (0..n)
            .map(|i| {
                let f = i as f64;
                let half = match i % 4 {
                    0 => DVec3::new(0.05, 0.05, 0.05),
                    1 => DVec3::new(0.08, 0.03, 0.02),
                    2 => DVec3::new(0.2, 0.005, 0.001),
                    _ => DVec3::new(0.03 + 0.01 * (f % 5.0), 0.04, 0.06),
                };
                let tilt = DQuat::from_euler(glam::EulerRot::XYZ, 0.3 * f, -0.7 * f, 0.11 * f);
                let mut body = cuboid(half, tilt, DVec3::new(0.3 * f, -0.1 * f, 0.5 + 0.02 * f));
                body.set_velocity(DVec3::new(0.2, -0.1, -0.5 - 0.1 * f), SPINS[i % SPINS.len()]);
                body
            })
            .collect()
    }

    #[test]
    fn a_turn_in_lanes_has_the_bits_of_the_scalar_turn() {
        // Full and short flocks, repeated so that the pieces turn into ever new orientations.
        let mut lanes = bodies(2 * LANES + 5);
        let mut alone = lanes.clone();
        // Turns in lanes in one sub-step and in several, scalar turns.
        let mut kinds = [0; 3];
        for step in 0..300 {
            // Steps of varied length: the longer ones split more spins, the longest (1/20 s)
            // some into more sub-steps than a lane takes.
            let h = [
                1.0 / 240.0,
                1.0 / 240.0,
                1.0 / 120.0,
                1.0 / 60.0,
                1.0 / 240.0,
                1.0 / 20.0,
            ][step % 6];
            for group in (0..lanes.len()).collect::<Vec<_>>().chunks(LANES) {
                let mut flock = Flock::default();
                for &i in group {
                    lanes[i].join(i, &mut flock);
                }
                flock.turn(h, |i| lanes[i].turn_inputs());
                let mut lane = 0;
                for &i in group {
                    let turn = (lane < flock.len() && flock.who(lane) == i).then(|| {
                        lane += 1;
                        flock.turn_of(lane - 1)
                    });
                    match turn.flatten() {
                        Some(turn) => {
                            let (q, l, j) = lanes[i].turn_inputs();
                            let omega = *j * (DMat3::from_quat(*q).transpose() * *l);
                            kinds[usize::from(h * omega.length() > MAX_ANGLE)] += 1;
                            lanes[i].fly_turned(crate::sim::Integrator::Rk4, DVec3::ZERO, h, turn);
                        }
                        None => {
                            lanes[i].fly(crate::sim::Integrator::Rk4, DVec3::ZERO, h);
                            kinds[2] += 1;
                        }
                    }
                }
            }
            for body in &mut alone {
                body.fly(crate::sim::Integrator::Rk4, DVec3::ZERO, h);
            }
            for (i, (a, b)) in lanes.iter().zip(&alone).enumerate() {
                assert_eq!(a.flight_bits(), b.flight_bits(), "body {i}, step {step}");
            }
        }
        // Every kind of turn happened often, in groups that mix them (the scalar ones: no spin,
        // long split steps, and the slivers' Newton steps).
        // (Split lanes are fewer: a flock takes them only with enough of them to fill its
        // extra sub-steps.)
        assert!(kinds[0] > 2000 && kinds[1] > 200 && kinds[2] > 2000, "{kinds:?}");
    }
}
