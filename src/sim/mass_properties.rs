//! Mass properties of closed triangle meshes and of ellipsoids, for unit density.
//!
//! A closed mesh bounds a solid; the divergence theorem turns each volume integral
//! ∫ f dV (f = 1, x, y, z, x², y², z², xy, yz, zx) into a sum over the boundary triangles, and each
//! triangle's share is a polynomial in its vertex coordinates (Mirtich 1996; Eberly, "Polyhedral Mass
//! Properties (Revisited)"). All sums are taken about a local origin inside the mesh's bounding box,
//! so a piece 1e5 m from the world origin loses no digits to cancellation.

use glam::{DMat3, DVec3};

/// Volume, centre of mass and inertia tensor (about the centre of mass, in the frame of the input
/// coordinates) of a solid of density 1. Multiply `volume` and `inertia` by a density for mass
/// and inertia in kg and kg·m².
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    pub volume: f64,
    pub com: DVec3,
    pub inertia: DMat3,
}

/// The ten volume integrals of a solid about some origin: ∫1, ∫x, ∫y, ∫z, ∫x², ∫y², ∫z², ∫xy, ∫yz, ∫zx.
#[derive(Debug, Clone, Copy, Default)]
struct Moments {
    volume: f64,
    first: DVec3,
    /// (∫x², ∫y², ∫z²)
    squares: DVec3,
    /// (∫xy, ∫yz, ∫zx)
    products: DVec3,
}

/// Per-coordinate subexpressions of Eberly's algorithm for one triangle with coordinates w0, w1, w2:
/// f1, f2, f3 integrate w, w², w³ over the triangle's projection; g_i are the mixed-term weights.
fn subexpressions(w0: f64, w1: f64, w2: f64) -> (f64, f64, f64, [f64; 3]) {
    let t0 = w0 + w1;
    let f1 = t0 + w2;
    let t1 = w0 * w0;
    let t2 = t1 + w1 * t0;
    let f2 = t2 + w2 * f1;
    let f3 = w0 * t1 + w1 * t2 + w2 * f2;
    let g = [f2 + w0 * (f1 + w0), f2 + w1 * (f1 + w1), f2 + w2 * (f1 + w2)];
    (f1, f2, f3, g)
}

/// The volume integrals of the solid bounded by outward-oriented (counter-clockwise seen from
/// outside) triangles whose vertices are given relative to the chosen origin.
fn moments(triangles: impl Iterator<Item = [DVec3; 3]>) -> Moments {
    let mut m = Moments::default();
    for [p0, p1, p2] in triangles {
        // Twice the area-weighted outward normal.
        let d = (p1 - p0).cross(p2 - p0);
        let (f1x, f2x, f3x, gx) = subexpressions(p0.x, p1.x, p2.x);
        let (_, f2y, f3y, gy) = subexpressions(p0.y, p1.y, p2.y);
        let (_, f2z, f3z, gz) = subexpressions(p0.z, p1.z, p2.z);
        m.volume += d.x * f1x;
        m.first += d * DVec3::new(f2x, f2y, f2z);
        m.squares += d * DVec3::new(f3x, f3y, f3z);
        m.products += DVec3::new(
            d.x * (p0.y * gx[0] + p1.y * gx[1] + p2.y * gx[2]),
            d.y * (p0.z * gy[0] + p1.z * gy[1] + p2.z * gy[2]),
            d.z * (p0.x * gz[0] + p1.x * gz[1] + p2.x * gz[2]),
        );
    }
    m.volume /= 6.0;
    m.first /= 24.0;
    m.squares /= 60.0;
    m.products /= 120.0;
    m
}

impl MassProperties {
    /// Mass properties of the solid bounded by a closed mesh, with `positions` already in the frame
    /// wanted (e.g. world). The volume is negative when the triangles face inwards (an inverted mesh).
    pub fn of_mesh(positions: &[DVec3], triangles: &[[u32; 3]]) -> MassProperties {
        let origin = local_origin(positions, triangles);
        let m = moments(
            triangles
                .iter()
                .map(|t| t.map(|i| positions[i as usize] - origin)),
        );
        if m.volume == 0.0 {
            return MassProperties {
                volume: 0.0,
                com: origin,
                inertia: DMat3::ZERO,
            };
        }
        let c = m.first / m.volume;
        // Second moments about the centre of mass: ∫(x−c)(x−c)ᵀ = ∫xxᵀ − V c cᵀ.
        let sxx = m.squares.x - m.volume * c.x * c.x;
        let syy = m.squares.y - m.volume * c.y * c.y;
        let szz = m.squares.z - m.volume * c.z * c.z;
        let sxy = m.products.x - m.volume * c.x * c.y;
        let syz = m.products.y - m.volume * c.y * c.z;
        let szx = m.products.z - m.volume * c.z * c.x;
        let second = DMat3::from_cols(
            DVec3::new(sxx, sxy, szx),
            DVec3::new(sxy, syy, syz),
            DVec3::new(szx, syz, szz),
        );
        MassProperties {
            volume: m.volume,
            com: origin + c,
            inertia: inertia_from_second_moment(second),
        }
    }

    /// The ellipsoid `centre + A·y` for |y| ≤ `radius` (a sphere of that radius under the linear
    /// map A, e.g. a scaled bubble). For the unit ball ∫ y yᵀ dV = (4π/15) I, so the second moment
    /// is |det A| · r⁵ · (4π/15) · A Aᵀ and the volume |det A| · (4π/3) r³.
    pub fn of_ellipsoid(centre: DVec3, linear: DMat3, radius: f64) -> MassProperties {
        let det = linear.determinant().abs();
        let second =
            (linear * linear.transpose()) * (det * radius.powi(5) * 4.0 * std::f64::consts::PI / 15.0);
        MassProperties {
            volume: det * radius.powi(3) * 4.0 * std::f64::consts::PI / 3.0,
            com: centre,
            inertia: inertia_from_second_moment(second),
        }
    }

    /// The same solid with its inside and outside swapped (what an inverted mesh computes).
    pub fn negated(self) -> MassProperties {
        MassProperties {
            volume: -self.volume,
            com: self.com,
            inertia: -self.inertia,
        }
    }

    /// The inertia tensor about another point `p` (parallel-axis theorem, Steiner):
    /// I_p = I_c + V (|d|² I − d dᵀ), with d = c − p.
    pub fn inertia_about(&self, p: DVec3) -> DMat3 {
        let d = self.com - p;
        self.inertia + (DMat3::IDENTITY * d.length_squared() - outer(d, d)) * self.volume
    }

    /// The solid made of `self` with `other` removed (other lies inside self), e.g. an ice piece
    /// with an air bubble: volumes subtract, centres combine by first moments, inertias by
    /// the parallel-axis theorem about the new centre.
    pub fn minus(&self, other: &MassProperties) -> MassProperties {
        let volume = self.volume - other.volume;
        let com = (self.com * self.volume - other.com * other.volume) / volume;
        MassProperties {
            volume,
            com,
            inertia: self.inertia_about(com) - other.inertia_about(com),
        }
    }

    /// The union of disjoint solids (pieces of one object).
    pub fn sum(parts: &[MassProperties]) -> MassProperties {
        let volume: f64 = parts.iter().map(|p| p.volume).sum();
        let com = parts.iter().map(|p| p.com * p.volume).sum::<DVec3>() / volume;
        let inertia = parts
            .iter()
            .fold(DMat3::ZERO, |acc, p| acc + p.inertia_about(com));
        MassProperties { volume, com, inertia }
    }
}

/// Inertia tensor from the second moment S = ∫ x xᵀ: J = tr(S) I − S.
fn inertia_from_second_moment(s: DMat3) -> DMat3 {
    let trace = s.x_axis.x + s.y_axis.y + s.z_axis.z;
    DMat3::IDENTITY * trace - s
}

pub(crate) fn outer(a: DVec3, b: DVec3) -> DMat3 {
    DMat3::from_cols(a * b.x, a * b.y, a * b.z)
}

/// The centre of the bounding box of the vertices the triangles use.
fn local_origin(positions: &[DVec3], triangles: &[[u32; 3]]) -> DVec3 {
    let mut used = triangles.iter().flatten().map(|&i| positions[i as usize]);
    let Some(first) = used.next() else {
        return DVec3::ZERO;
    };
    let (lo, hi) = used.fold((first, first), |(lo, hi), p| (lo.min(p), hi.max(p)));
    (lo + hi) * 0.5
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// An axis-aligned box [lo, hi] as 12 outward triangles.
    pub(crate) fn box_mesh(lo: DVec3, hi: DVec3) -> (Vec<DVec3>, Vec<[u32; 3]>) {
        let p = (0..8)
            .map(|i| {
                DVec3::new(
                    if i & 1 == 0 { lo.x } else { hi.x },
                    if i & 2 == 0 { lo.y } else { hi.y },
                    if i & 4 == 0 { lo.z } else { hi.z },
                )
            })
            .collect();
        let t = vec![
            [0, 2, 1],
            [1, 2, 3], // z = lo
            [4, 5, 6],
            [5, 7, 6], // z = hi
            [0, 1, 4],
            [1, 5, 4], // y = lo
            [2, 6, 3],
            [3, 6, 7], // y = hi
            [0, 4, 2],
            [2, 4, 6], // x = lo
            [1, 3, 5],
            [3, 7, 5], // x = hi
        ];
        (p, t)
    }

    fn close(a: DMat3, b: DMat3, tol: f64) -> bool {
        (a - b).to_cols_array().iter().all(|x| x.abs() <= tol)
    }

    #[test]
    fn box_matches_closed_form() {
        let (lo, hi) = (DVec3::new(1.0, -2.0, 0.5), DVec3::new(3.0, 1.0, 1.5));
        let (p, t) = box_mesh(lo, hi);
        let m = MassProperties::of_mesh(&p, &t);
        let s = hi - lo;
        let v = s.x * s.y * s.z;
        assert!((m.volume - v).abs() < 1e-12);
        assert!((m.com - (lo + hi) / 2.0).length() < 1e-12);
        let expect = DMat3::from_diagonal(
            DVec3::new(
                s.y * s.y + s.z * s.z,
                s.z * s.z + s.x * s.x,
                s.x * s.x + s.y * s.y,
            ) * (v / 12.0),
        );
        assert!(close(m.inertia, expect, 1e-12), "{:?}", m.inertia);
    }

    #[test]
    fn inverted_box_has_negative_volume() {
        let (p, mut t) = box_mesh(DVec3::ZERO, DVec3::ONE);
        t.iter_mut().for_each(|tri| tri.swap(1, 2));
        let m = MassProperties::of_mesh(&p, &t);
        assert!((m.volume + 1.0).abs() < 1e-12);
        let fixed = m.negated();
        assert!((fixed.inertia.x_axis.x - 1.0 / 6.0).abs() < 1e-12);
    }

    #[test]
    fn unit_ball_closed_form() {
        let m = MassProperties::of_ellipsoid(DVec3::ONE, DMat3::IDENTITY, 2.0);
        let v = 4.0 / 3.0 * std::f64::consts::PI * 8.0;
        assert!((m.volume - v).abs() < 1e-12);
        // Solid sphere: I = 2/5 V r².
        assert!(close(m.inertia, DMat3::IDENTITY * (0.4 * v * 4.0), 1e-12));
    }
}
