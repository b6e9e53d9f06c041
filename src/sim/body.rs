//! One rigid piece: constant mass properties and its state (centre of mass, orientation, linear
//! velocity, angular momentum), with the free-flight step.
//!
//! The state is kept about the centre of mass: position x (world), velocity v, orientation q (the
//! rotation from the loaded pose, world frame) and world angular momentum L (constant in flight, so
//! torque-free flight conserves it exactly). The loaded pose is x = c₀, q = 1, and the rigid
//! motion from it is p ↦ x + R(q)(p − c₀): the seed's "translate by the displacement, rotate about
//! the piece's own centre". Euler's equations are solved in the principal frame, so the body
//! stores q_b = q·q_p (principal frame → world, q_p the principal axes in the loaded pose) and its
//! vertices in principal axes; q is formed from q_b when asked for.

use std::cell::Cell;
use std::sync::Arc;

use glam::{DMat3, DMat4, DQuat, DVec3};

use super::flight::{Flock, Turn};
use super::mass_properties::MassProperties;
use super::pieces::PieceSolid;
use super::{Integrator, integrator, rotation};

/// The moving part of a body, for trying a step and taking it back. R(q_b) is not kept: it is
/// always `DMat3::from_quat(q_b)`, so taking a step back recomputes it to the same bits.
#[derive(Debug, Clone, Copy)]
pub(crate) struct State {
    x: DVec3,
    v: DVec3,
    q: DQuat,
    l: DVec3,
}

/// A rigid piece. Its fields are laid out (from the start of a cache line, in the order given,
/// the lines marked) so that a step reads as few lines of a piece as it can: a step goes
/// through all pieces, and the part of each that it reads (~1.1 kB with the vertices, about the
/// size of the second-level cache for the benchmark's 1,000 pieces) is then five lines of the
/// body for a piece in flight (six near the floor) and its vertices. A piece falling without
/// turning (before the impact) reads the first two lines (and its mass, for the object's
/// centre), an asleep one the first; what the steps never read (loaded pose, name, ...) is at
/// the end. The vertices are kept once. (A test checks the lines.)
#[derive(Debug, Clone)]
#[repr(C, align(64))]
pub struct Body {
    // Line 0: whether the piece moves, and its translation.
    /// At rest on the floor: no longer integrated.
    pub(crate) asleep: bool,
    /// Number of vertices (the last group of `quads` may be padded).
    vertex_count: u32,
    /// Largest distance of a vertex from the centre of mass.
    radius: f64,
    pub(crate) x: DVec3,
    pub(crate) v: DVec3,
    // Line 1: its rotation, and its lowest vertex (is it clear of the floor?).
    pub(crate) l: DVec3,
    /// The lowest vertex's height relative to the centre of mass in the present orientation, as
    /// [`Body::lowest_z`] last scanned it; NaN (never a scan's result: the vertices are finite)
    /// when unknown, set so whenever the orientation changes.
    lowest_memo: Cell<f64>,
    /// Orientation of the principal frame (principal axes → world): q·q_p.
    q_body: DQuat,
    // Line 2: the rest of a turn's inputs, the calm clock, the rest memo, the vertices; and
    // the start of R(q_b) (lines 2 and 3).
    /// The inverse principal moments of inertia, J (see [`rotation::Gyro`]).
    inv_principal: DVec3,
    /// How long the body has stayed near the floor and near `calm_anchor` (s).
    pub(crate) calm: f64,
    /// The last step, if it began and ended at rest in the same pose (the next one with the same
    /// inputs repeats it: see [`super::contact`]). Boxed: every step looks whether there is one,
    /// few keep one.
    pub(crate) rest: Option<Box<super::contact::Rest>>,
    /// The vertices relative to the centre of mass, in principal axes, four at a time by
    /// coordinate (the last group padded with copies of the first vertex). They never change, so
    /// clones of a body share them.
    quads: Arc<[Quad]>,
    /// R(q_body), kept with it: the contact code turns vertices and inertia with it many times a
    /// step.
    rot: DMat3,
    // Lines 4 and 5: what a step near the floor reads.
    /// Contact impulses of the last contact step: (vertex, normal, tangential), for warm starts.
    pub(crate) warm: Vec<(u32, f64, glam::DVec2)>,
    pub(crate) calm_anchor: (DVec3, DQuat),
    /// Mass (kg).
    pub mass: f64,
    /// Principal moments of inertia.
    principal: DVec3,
    // Never read by a step.
    /// Volume (m³), loaded centre of mass (world) and inertia about it (world axes, kg·m²).
    pub volume: f64,
    pub com0: DVec3,
    pub inertia0: DMat3,
    /// Principal frame → loaded world axes.
    q_principal: DQuat,
    /// Scene node index and name.
    pub node: usize,
    pub name: String,
}

/// Four vertices by coordinate: the heights of four vertices are four independent lanes.
#[derive(Debug, Clone, Copy)]
struct Quad {
    x: [f64; 4],
    y: [f64; 4],
    z: [f64; 4],
}

impl Quad {
    /// `vertices` in groups of four, the last one padded with copies of the first vertex (which
    /// change no minimum).
    fn group(vertices: &[DVec3]) -> Arc<[Quad]> {
        vertices
            .chunks(4)
            .map(|c| {
                let at = |k: usize| c.get(k).copied().unwrap_or(vertices[0]);
                Quad {
                    x: std::array::from_fn(|k| at(k).x),
                    y: std::array::from_fn(|k| at(k).y),
                    z: std::array::from_fn(|k| at(k).z),
                }
            })
            .collect()
    }

    /// The heights `row·b` of the four vertices, each with the same products and sums in the
    /// same order as `row.dot(b)` (so the same value), as four independent lanes.
    #[inline(always)]
    fn heights(&self, row: DVec3) -> [f64; 4] {
        // Written out, not `array::from_fn`, which the compiler does not always inline here.
        let height = |k: usize| row.x * self.x[k] + row.y * self.y[k] + row.z * self.z[k];
        [height(0), height(1), height(2), height(3)]
    }

    /// Vertex `k` of the four.
    #[inline(always)]
    fn vertex(&self, k: usize) -> DVec3 {
        DVec3::new(self.x[k], self.y[k], self.z[k])
    }
}

impl Body {
    pub fn new(solid: &PieceSolid, density: f64) -> Body {
        let MassProperties { volume, com, inertia } = solid.props;
        let inertia0 = inertia * density;
        let (principal, q_principal) = rotation::principal_axes(inertia0);
        let rp = DMat3::from_quat(q_principal);
        let vertices: Vec<DVec3> = solid
            .vertices
            .iter()
            .map(|&p| rp.transpose() * (p - com))
            .collect();
        let radius = vertices.iter().map(|b| b.length()).fold(0.0, f64::max);
        let quads = Quad::group(&vertices);
        Body {
            node: solid.node,
            name: solid.name.clone(),
            mass: volume * density,
            volume,
            com0: com,
            inertia0,
            principal,
            inv_principal: principal.recip(),
            q_principal,
            vertex_count: u32::try_from(vertices.len()).expect("fewer than 2³² vertices"),
            quads,
            radius,
            x: com,
            v: DVec3::ZERO,
            q_body: q_principal,
            rot: rp,
            l: DVec3::ZERO,
            asleep: false,
            calm: 0.0,
            calm_anchor: (com, q_principal),
            warm: Vec::new(),
            rest: None,
            lowest_memo: Cell::new(f64::NAN),
        }
    }

    /// World centre of mass.
    pub fn position(&self) -> DVec3 {
        self.x
    }
    /// Rotation from the loaded pose (world frame).
    pub fn orientation(&self) -> DQuat {
        if self.q_body == self.q_principal {
            // Not turned yet (e.g. before impact): exactly the identity, not q_p·q_p⁻¹ rounded.
            return DQuat::IDENTITY;
        }
        self.q_body * self.q_principal.inverse()
    }
    /// Linear velocity of the centre of mass (world).
    pub fn velocity(&self) -> DVec3 {
        self.v
    }
    /// Angular momentum about the centre of mass (world).
    pub fn angular_momentum(&self) -> DVec3 {
        self.l
    }
    /// Angular velocity (world): ω = R_b J R_bᵀ L, J the inverse principal moments.
    pub fn angular_velocity(&self) -> DVec3 {
        if self.l == DVec3::ZERO {
            return DVec3::ZERO; // exactly, not −0 from the turned products
        }
        self.rot * (self.inv_principal * (self.rot.transpose() * self.l))
    }
    /// Kinetic energy, translational plus rotational (J).
    pub fn kinetic_energy(&self) -> f64 {
        0.5 * self.mass * self.v.length_squared() + 0.5 * self.l.dot(self.angular_velocity())
    }
    /// Inertia tensor about the centre of mass in the current pose (world axes).
    pub fn inertia(&self) -> DMat3 {
        self.rot * DMat3::from_diagonal(self.principal) * self.rot.transpose()
    }
    /// Principal moments of inertia (kg·m²).
    pub fn principal_moments(&self) -> DVec3 {
        self.principal
    }
    /// Distance from the centre of mass to the farthest vertex.
    pub fn radius(&self) -> f64 {
        self.radius
    }
    /// True once the body has come to rest on the floor.
    pub fn is_asleep(&self) -> bool {
        self.asleep
    }

    /// Sets the linear and angular velocity (world).
    pub fn set_velocity(&mut self, v: DVec3, omega: DVec3) {
        self.v = v;
        self.l = self.inertia() * omega;
    }

    /// The rigid transform from the loaded world pose to the current one:
    /// T(x) · R · T(−c₀), i.e. rotation about the loaded centre, then translation to x.
    pub fn delta(&self) -> DMat4 {
        DMat4::from_translation(self.x)
            * DMat4::from_quat(self.orientation())
            * DMat4::from_translation(-self.com0)
    }

    /// Moves the body up by `dz` (its state and the sleep anchor), before the run starts.
    pub(crate) fn lift_initial(&mut self, dz: f64) {
        self.x.z += dz;
        self.calm_anchor.0.z += dz;
    }

    /// q_b: principal axes → world.
    pub(crate) fn q_body(&self) -> DQuat {
        self.q_body
    }

    /// Turns the body to `q_b` (its matrix and the lowest vertex follow).
    fn set_orientation(&mut self, q_b: DQuat) {
        self.q_body = q_b;
        self.rot = DMat3::from_quat(q_b);
        self.lowest_memo.set(f64::NAN);
    }

    /// R(q_b): principal axes → world.
    pub(crate) fn rotation(&self) -> DMat3 {
        self.rot
    }

    /// [`Body::lowest_z`] if it is known without a scan, else NaN.
    #[inline(always)]
    pub(crate) fn known_lowest_z(&self) -> f64 {
        self.x.z + self.lowest_memo.get()
    }

    /// Height of the lowest vertex.
    #[inline]
    pub fn lowest_z(&self) -> f64 {
        // The lowest vertex's depth below the centre depends on the orientation only; the
        // contact code asks again at the same orientation (end of a step, start of the next),
        // and that answer is inlined where it is asked for.
        let depth = self.lowest_memo.get();
        if !depth.is_nan() {
            return self.x.z + depth;
        }
        self.x.z + self.lowest_depth()
    }

    /// The lowest vertex's height relative to the centre of mass in the current orientation (a
    /// scan of the vertices), remembered for the next [`Body::lowest_z`].
    #[inline(never)]
    fn lowest_depth(&self) -> f64 {
        let r = self.rot;
        let row = DVec3::new(r.x_axis.z, r.y_axis.z, r.z_axis.z);
        // Running minima, one per lane, each height computed as `row.dot(b)` would (the same
        // products and sums in the same order), so the lanes vectorise; the vertex heights are
        // finite, and the minimum of the same finite values taken in any order is the same value
        // as a scan one vertex at a time. A plain comparison, not f64::min's NaN handling: it is
        // the processor's own minimum instruction.
        let lower = |lo: f64, z: f64| if z < lo { z } else { lo };
        // Two sets of four minima, for every other group: each set waits on its own last minimum
        // only, so the two chains of minimum instructions (~4 cycles a link) run side by side.
        let mut lo = [[f64::INFINITY; 4]; 2];
        let fold = |lo: &mut [f64; 4], z: [f64; 4]| {
            for (lo, z) in lo.iter_mut().zip(z) {
                *lo = lower(*lo, z);
            }
        };
        let mut pairs = self.quads.chunks_exact(2);
        for pair in &mut pairs {
            for (lo, quad) in lo.iter_mut().zip(pair) {
                fold(lo, quad.heights(row));
            }
        }
        if let [quad] = pairs.remainder() {
            fold(&mut lo[0], quad.heights(row));
        }
        let [mut lo, odd] = lo;
        fold(&mut lo, odd);
        let depth = lower(lower(lo[0], lo[2]), lower(lo[1], lo[3]));
        self.lowest_memo.set(depth);
        depth
    }

    /// Calls `visit` with every vertex (index, offset in principal axes) whose height above the
    /// centre of mass in the current pose is not above `reach`, in vertex order. The heights are
    /// computed as [`Body::lowest_z`] does (the same products and sums as `row.dot(b)`, row the
    /// vertical row of R(q_b)), four at a time: a group of four costs one vector comparison, and
    /// only the vertices that pass are visited (padding lanes never are).
    pub(crate) fn vertices_not_above(&self, reach: f64, mut visit: impl FnMut(u32, DVec3)) {
        let r = self.rot;
        let row = DVec3::new(r.x_axis.z, r.y_axis.z, r.z_axis.z);
        let n = self.vertex_count as usize;
        // The comparisons of sixteen groups (64 vertices) go into one word before any vertex is
        // visited: a loop over its set bits, not a test of every group, whose outcome (which
        // groups hold a low vertex) the processor could not predict.
        for (block, quads) in self.quads.chunks(16).enumerate() {
            let mut mask = 0u64;
            for (group, quad) in quads.iter().enumerate() {
                for (k, z) in quad.heights(row).into_iter().enumerate() {
                    // Visited unless above, so a NaN height is visited, as a plain scan would.
                    let above = z > reach;
                    mask |= u64::from(!above) << (4 * group + k);
                }
            }
            while mask != 0 {
                let j = mask.trailing_zeros() as usize;
                mask &= mask - 1;
                let i = 64 * block + j;
                if i < n {
                    visit(i as u32, quads[j / 4].vertex(j % 4));
                }
            }
        }
    }

    /// Free flight over `h`: gravity on the centre of mass by `integrator`, torque-free rotation.
    pub(crate) fn fly(&mut self, integrator: Integrator, gravity: DVec3, h: f64) {
        (self.x, self.v) = integrator::step(integrator, self.x, self.v, h, |_, _| gravity);
        self.rotate(h);
    }

    /// Torque-free rotation over `h` (Euler's equations in the principal frame).
    pub(crate) fn rotate(&mut self, h: f64) {
        if self.l != DVec3::ZERO {
            // L in the principal frame, R(q_b)ᵀ·L, with the kept matrix: three dot products,
            // cheaper than turning L by q_b⁻¹.
            let l_body = self.rot.transpose() * self.l;
            let gyro = rotation::Gyro::new(self.inv_principal);
            self.set_orientation(gyro.rotate(self.q_body, l_body, h));
        }
    }

    /// Joins `flock` as piece `who` if the body turns (L ≠ 0), for its next torque-free turn
    /// to be computed there; returns whether the flock is now full.
    #[inline]
    pub(crate) fn join(&self, who: usize, flock: &mut Flock) -> bool {
        // The flock turns R(q_b) computed from q_b, as `rot` always is.
        debug_assert!(self.rot == DMat3::from_quat(self.q_body));
        self.l != DVec3::ZERO && flock.push(who)
    }

    /// What [`Flock::turn`] needs of the body: q_b, L and J, the inverse principal moments.
    #[inline]
    pub(crate) fn turn_inputs(&self) -> (&DQuat, &DVec3, &DVec3) {
        (&self.q_body, &self.l, &self.inv_principal)
    }

    /// [`Body::fly`] over `h` with `turn`, the torque-free turn over `h` computed (in a
    /// [`Flock`] the body joined) from the state it is in.
    #[inline]
    pub(crate) fn fly_turned(&mut self, integrator: Integrator, gravity: DVec3, h: f64, turn: Turn) {
        (self.x, self.v) = integrator::step(integrator, self.x, self.v, h, |_, _| gravity);
        (self.q_body, self.rot) = (turn.q(), turn.rot());
        self.lowest_memo.set(f64::NAN);
    }

    /// Position, velocity, orientation with its matrix and angular momentum, bit for bit.
    #[cfg(test)]
    pub(crate) fn flight_bits(&self) -> Vec<u64> {
        [self.x.to_array(), self.v.to_array(), self.l.to_array()]
            .concat()
            .into_iter()
            .chain(self.q_body.to_array())
            .chain(self.rot.to_cols_array())
            .map(f64::to_bits)
            .collect()
    }

    pub(crate) fn state(&self) -> State {
        State {
            x: self.x,
            v: self.v,
            q: self.q_body,
            l: self.l,
        }
    }

    pub(crate) fn set_state(&mut self, s: State) {
        (self.x, self.v, self.l) = (s.x, s.v, s.l);
        if s.q != self.q_body {
            self.set_orientation(s.q);
        }
    }

    /// The vertices relative to the centre of mass, in principal axes (the body frame of
    /// [`Body::q_body`]).
    pub(crate) fn body_vertices(&self) -> impl Iterator<Item = DVec3> + '_ {
        self.quads
            .iter()
            .flat_map(|q| (0..4).map(|k| q.vertex(k)))
            .take(self.vertex_count as usize)
    }

    /// Moves the body by `dx` and turns it by the rotation vector `dtheta` (world axes) about
    /// its centre of mass: a position correction, which leaves velocities as they are.
    pub(crate) fn nudge(&mut self, dx: DVec3, dtheta: DVec3) {
        self.x += dx;
        if dtheta != DVec3::ZERO {
            self.set_orientation((DQuat::from_scaled_axis(dtheta) * self.q_body).normalize());
        }
    }

    /// Sets the linear velocity and the angular momentum (world).
    pub(crate) fn set_momenta(&mut self, v: DVec3, l: DVec3) {
        (self.v, self.l) = (v, l);
    }

    /// Inverse inertia tensor in the current pose (world axes).
    pub(crate) fn inv_inertia(&self) -> DMat3 {
        self.rot * DMat3::from_diagonal(self.inv_principal) * self.rot.transpose()
    }
}

#[cfg(test)]
mod tests {
    use glam::DVec3;

    use super::Body;
    use crate::sim::mass_properties::MassProperties;
    use crate::sim::mass_properties::tests::box_mesh;
    use crate::sim::pieces::PieceSolid;

    #[test]
    fn the_fields_a_step_reads_are_in_the_lines_the_layout_says() {
        use std::mem::{offset_of, size_of};
        // The line each field starts in and the line it ends in (64-byte lines).
        let lines = |offset: usize, size: usize| (offset / 64, (offset + size - 1) / 64);
        assert_eq!(std::mem::align_of::<Body>(), 64);
        assert_eq!(lines(offset_of!(Body, asleep), 1), (0, 0));
        assert_eq!(lines(offset_of!(Body, radius), 8), (0, 0));
        assert_eq!(lines(offset_of!(Body, x), 24), (0, 0));
        assert_eq!(lines(offset_of!(Body, v), 24), (0, 0));
        assert_eq!(lines(offset_of!(Body, l), 24), (1, 1));
        assert_eq!(lines(offset_of!(Body, lowest_memo), 8), (1, 1));
        assert_eq!(lines(offset_of!(Body, q_body), 32), (1, 1));
        assert_eq!(lines(offset_of!(Body, inv_principal), 24), (2, 2));
        assert_eq!(lines(offset_of!(Body, calm), 8), (2, 2));
        assert_eq!(lines(offset_of!(Body, rest), 8), (2, 2));
        assert_eq!(lines(offset_of!(Body, quads), 16), (2, 2));
        assert_eq!(lines(offset_of!(Body, rot), size_of::<glam::DMat3>()), (2, 3));
        assert_eq!(lines(offset_of!(Body, warm), 24).0, 4);
        assert_eq!(lines(offset_of!(Body, calm_anchor), 56), (4, 5));
        assert_eq!(lines(offset_of!(Body, mass), 8), (5, 5));
    }

    #[test]
    fn the_scans_find_what_a_plain_scan_finds() {
        // 1 to 13 vertices: odd and even numbers of groups of four, the last one full or padded;
        // and around 64, where the vertices' comparisons take more than one word.
        let (p, t) = box_mesh(DVec3::splat(-0.1), DVec3::splat(0.1));
        for n in (1..=13).chain([63, 64, 65, 70]) {
            let vertices: Vec<DVec3> = (0..n)
                .map(|i| {
                    let a = f64::from(i) * 2.4;
                    DVec3::new(a.cos(), a.sin(), (1.7 * a).sin()) * (0.05 + 0.01 * f64::from(i % 3))
                })
                .collect();
            let solid = PieceSolid {
                node: 0,
                name: "piece".into(),
                props: MassProperties::of_mesh(&p, &t),
                vertices,
            };
            let mut body = Body::new(&solid, 917.0);
            body.set_velocity(DVec3::ZERO, DVec3::new(3.0, -1.0, 2.0));
            for _ in 0..5 {
                body.rotate(0.37);
                let rot = body.rotation();
                let row = DVec3::new(rot.x_axis.z, rot.y_axis.z, rot.z_axis.z);
                let scan = |reach: f64| {
                    let mut seen = Vec::new();
                    body.vertices_not_above(reach, |i, b| seen.push((i, b)));
                    seen
                };
                // Every vertex, once each and in order.
                let all = scan(f64::INFINITY);
                assert_eq!(
                    all.iter().map(|s| s.0).collect::<Vec<_>>(),
                    (0..n).collect::<Vec<_>>()
                );
                let plain = all.iter().map(|&(_, b)| row.dot(b)).fold(f64::INFINITY, f64::min);
                let lowest = body.lowest_z();
                assert_eq!(lowest.to_bits(), (body.x.z + plain).to_bits(), "{n} vertices");
                // Asked again in the same orientation: the remembered answer.
                assert_eq!(body.lowest_z().to_bits(), lowest.to_bits());
                for reach in [plain, plain + 0.01, 0.0, plain - 1e-9, 0.05, f64::NEG_INFINITY] {
                    let below: Vec<_> = all.iter().filter(|&&(_, b)| row.dot(b) <= reach).collect();
                    let seen = scan(reach);
                    assert_eq!(
                        seen.iter().collect::<Vec<_>>(),
                        below,
                        "{n} vertices, reach {reach}"
                    );
                }
                // Not trivial: the lowest vertex is found at its own height, and no lower.
                assert!(
                    !scan(plain).is_empty() && scan(plain - 1e-9).is_empty(),
                    "{n} vertices"
                );
            }
        }
    }
}
