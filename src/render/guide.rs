//! Guiding the path tracer towards caustics, learnt from light paths.
//!
//! A diffuse point seen through the ice (the floor under the cube, a wall behind it) is lit by a
//! caustic: light that left the lamp and crossed the glass. Next-event estimation cannot reach
//! the lamp (a shadow ray does not refract), and the light tracer cannot reach the camera (its
//! connection would have to refract too), so such paths, E G⁺ D G⁺ L, are the path tracer's
//! alone: only a direction sampled at D that happens to run through the ice onto the lamp finds
//! the light. With a cosine-weighted sample that is rare, and the caustic seen through the ice is
//! the noisiest part of the image.
//!
//! The light paths know where that light comes from. Before the image, a training pass traces
//! light paths from the lamps through the glass (as the light tracer does) and records where each
//! lands on its first opaque surface and from which direction (photons, Jensen 1995). The photons
//! are binned by position (a grid of cells, split by the surface's facing) and by direction (a
//! square grid over Clarberg's equal-area octahedral map of the sphere, whose bins are compact
//! everywhere, also around the poles where a lamp overhead is seen); each cell's histogram, weighted by
//! the photons' power, is proportional to the caustic's incident radiance times the cosine, which
//! is what a diffuse surface's reflected light integrates. At a diffuse vertex in such a cell the
//! path tracer samples its direction from a one-sample mixture (Veach 1997, §9.2.4): with
//! probability [`GUIDED`] from the cell's histogram, otherwise from the BSDF, and weights it by
//! the mixture's pdf (also in the multiple importance sampling against light sampling). This is
//! the idea of photon-guided path tracing (Jensen 1995; Vorba et al. 2014 learn a smoother
//! distribution from the same photons).
//!
//! The estimate stays unbiased whatever the photons were: the histogram is fixed before the
//! image, the mixture's pdf is positive wherever the BSDF's is, and every sample is divided by the
//! pdf it was drawn with. A poor histogram only costs variance (at most twice the BSDF's alone,
//! since half the samples still follow the BSDF).

use std::collections::HashMap;
use std::f32::consts::PI;

use glam::{Vec2, Vec3A};

/// The probability of drawing a guided direction at a guided vertex.
pub const GUIDED: f32 = 0.5;
/// Bins per side of the square map: 32 × 32 bins of 4π/1024 sr, about 6° across.
const SIDE: usize = 32;
const BINS: usize = SIDE * SIDE;
/// A cell guides only if this many photons landed in it: a histogram of one or two photons
/// would send half the samples after a single, possibly rare, light path.
const MIN_PHOTONS: u32 = 16;
/// Cells per glass radius: the caustic under a cube varies over a fraction of its size, and the
/// directions towards the lamp's images move with the point.
const CELLS_PER_RADIUS: f32 = 16.0;

/// Where a light path landed on an opaque surface after the glass: its position, the surface's
/// normal on the side the light arrived from, the direction back towards where the light came
/// from (unit), and its power (luminance of the path's throughput).
#[derive(Debug, Clone, Copy)]
pub struct Photon {
    pub p: Vec3A,
    pub n: Vec3A,
    pub w: Vec3A,
    pub power: f32,
}

/// A cell's directional distribution: the cumulative histogram over the bins, normalised to 1.
#[derive(Debug, Clone)]
pub struct Directions {
    cdf: Box<[f32; BINS]>,
}

/// The photon-trained distributions of incident caustic light over the diffuse surfaces.
#[derive(Debug, Clone)]
pub struct CausticGuide {
    cell: f32,
    cells: HashMap<CellKey, Directions>,
}

/// A grid cell and the axis and sign of the surface normal (a corner's floor and wall apart).
type CellKey = (i32, i32, i32, u8);

fn facing(n: Vec3A) -> u8 {
    let a = n.abs();
    let (axis, value) = if a.x >= a.y && a.x >= a.z {
        (0, n.x)
    } else if a.y >= a.z {
        (1, n.y)
    } else {
        (2, n.z)
    };
    2 * axis + u8::from(value < 0.0)
}

/// The bin of unit direction `w`.
fn bin(w: Vec3A) -> usize {
    let p = sphere_to_square(w);
    let ix = ((p.x * SIDE as f32) as usize).min(SIDE - 1);
    let iy = ((p.y * SIDE as f32) as usize).min(SIDE - 1);
    iy * SIDE + ix
}

/// Clarberg's equal-area map from the unit square onto the sphere (Clarberg 2008; pbrt-v4's
/// `EqualAreaSquareToSphere`): the square's four corners fold down to the lower hemisphere, its
/// inner diamond is the upper one, and equal areas of the square are equal solid angles.
fn square_to_sphere(p: Vec2) -> Vec3A {
    let (u, v) = (2.0 * p.x - 1.0, 2.0 * p.y - 1.0);
    let (up, vp) = (u.abs(), v.abs());
    // Signed distance from the diamond |u| + |v| = 1 (the equator): its sign is the hemisphere.
    let signed = 1.0 - (up + vp);
    let r = 1.0 - signed.abs();
    let phi = if r == 0.0 { 1.0 } else { (vp - up) / r + 1.0 } * std::f32::consts::FRAC_PI_4;
    let z = (1.0 - r * r).copysign(signed);
    let s = r * (2.0 - r * r).max(0.0).sqrt();
    Vec3A::new(phi.cos().copysign(u) * s, phi.sin().copysign(v) * s, z)
}

/// The inverse of `square_to_sphere`, for unit `w`.
fn sphere_to_square(w: Vec3A) -> Vec2 {
    let (x, y, z) = (w.x.abs(), w.y.abs(), w.z.abs());
    let r = (1.0 - z).max(0.0).sqrt();
    let (a, b) = (x.max(y), x.min(y));
    let b = if a == 0.0 { 0.0 } else { b / a };
    let mut phi = b.atan() * std::f32::consts::FRAC_2_PI;
    if x < y {
        phi = 1.0 - phi;
    }
    let mut v = phi * r;
    let mut u = r - v;
    if w.z < 0.0 {
        (u, v) = (1.0 - v, 1.0 - u);
    }
    Vec2::new(0.5 * (u.copysign(w.x) + 1.0), 0.5 * (v.copysign(w.y) + 1.0))
}

/// Every bin subtends the same solid angle: a uniform density over the sphere is 1/(4π) per sr.
const BIN_SOLID_ANGLE: f32 = 4.0 * PI / BINS as f32;

impl CausticGuide {
    /// The guide from `photons`, with grid cells of `CELLS_PER_RADIUS` per `glass_radius`;
    /// `None` when no cell has enough photons to guide.
    pub fn new(photons: &[Photon], glass_radius: f32) -> Option<CausticGuide> {
        let cell = glass_radius / CELLS_PER_RADIUS;
        if !(cell > 0.0 && cell.is_finite()) {
            return None;
        }
        let mut histograms: HashMap<CellKey, (u32, Box<[f32; BINS]>)> = HashMap::new();
        for ph in photons {
            if !(ph.power > 0.0 && ph.power.is_finite() && ph.p.is_finite() && ph.w.is_finite()) {
                continue;
            }
            let (count, h) = histograms
                .entry(key(ph.p, ph.n, cell))
                .or_insert_with(|| (0, Box::new([0.0; BINS])));
            *count += 1;
            h[bin(ph.w)] += ph.power;
        }
        let cells: HashMap<CellKey, Directions> = histograms
            .into_iter()
            .filter(|(_, (count, _))| *count >= MIN_PHOTONS)
            .filter_map(|(k, (_, mut h))| {
                // In place: the running sum, then over the total.
                let mut sum = 0.0f64;
                for v in h.iter_mut() {
                    sum += f64::from(*v);
                    *v = sum as f32;
                }
                (sum > 0.0).then(|| {
                    for v in h.iter_mut() {
                        *v = (f64::from(*v) / sum) as f32;
                    }
                    h[BINS - 1] = 1.0;
                    (k, Directions { cdf: h })
                })
            })
            .collect();
        (!cells.is_empty()).then_some(CausticGuide { cell, cells })
    }

    /// The distribution of the cell around `p` on a surface facing `n`, if it guides.
    #[inline]
    pub fn at(&self, p: Vec3A, n: Vec3A) -> Option<&Directions> {
        self.cells.get(&key(p, n, self.cell))
    }
}

fn key(p: Vec3A, n: Vec3A, cell: f32) -> CellKey {
    let c = (p / cell).floor();
    (c.x as i32, c.y as i32, c.z as i32, facing(n))
}

impl Directions {
    fn mass(&self, b: usize) -> f32 {
        self.cdf[b] - if b == 0 { 0.0 } else { self.cdf[b - 1] }
    }

    /// A world direction drawn from the histogram with `u0` (the bin) and `u` (within it); its
    /// pdf is [`Directions::pdf`].
    #[inline]
    pub fn sample(&self, u0: f32, u: Vec2) -> Vec3A {
        let b = self.cdf.partition_point(|&c| c <= u0).min(BINS - 1);
        let (ix, iy) = (b % SIDE, b / SIDE);
        let p = Vec2::new((ix as f32 + u.x) / SIDE as f32, (iy as f32 + u.y) / SIDE as f32);
        square_to_sphere(p).normalize()
    }

    /// The solid-angle pdf of world direction `w` (unit).
    #[inline]
    pub fn pdf(&self, w: Vec3A) -> f32 {
        self.mass(bin(w)) / BIN_SOLID_ANGLE
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f32::consts::TAU;

    fn photons_from(dirs: &[Vec3A]) -> Vec<Photon> {
        dirs.iter()
            .cycle()
            .take(64)
            .map(|&w| Photon {
                p: Vec3A::new(0.01, 0.0, 0.01),
                n: Vec3A::Z,
                w: w.normalize(),
                power: 1.0,
            })
            .collect()
    }

    #[test]
    fn the_pdf_integrates_to_one_over_the_sphere_and_matches_the_samples() {
        let photons = photons_from(&[Vec3A::new(0.3, 0.2, 0.9), Vec3A::new(-0.5, 0.1, 0.6)]);
        let guide = CausticGuide::new(&photons, 1.0).expect("one cell");
        let d = guide
            .at(Vec3A::new(0.02, 0.0, 0.03), Vec3A::Z)
            .expect("the cell guides");
        // ∫ pdf dω by a fine stratified sum over the sphere (z uniform, φ uniform: dω = dz dφ).
        let n = 2048;
        let mut integral = 0.0f64;
        for i in 0..n {
            for j in 0..n {
                let z = -1.0 + 2.0 * (i as f32 + 0.5) / n as f32;
                let phi = TAU * (j as f32 + 0.5) / n as f32 - PI;
                let r = (1.0 - z * z).sqrt();
                let w = Vec3A::new(r * phi.cos(), r * phi.sin(), z);
                integral += f64::from(d.pdf(w)) * (2.0 * f64::from(TAU)) / (n * n) as f64;
            }
        }
        assert!((integral - 1.0).abs() < 2e-3, "∫ pdf = {integral}");
        // Samples land in the bins the photons came from, with the pdf of their bin.
        for k in 0..1000 {
            let u0 = (k as f32 + 0.5) / 1000.0;
            let w = d.sample(u0, Vec2::new(0.37, 0.71));
            assert!((w.length() - 1.0).abs() < 1e-5);
            assert!(d.pdf(w) > 0.0);
            assert!(bin(w) == bin(photons[0].w) || bin(w) == bin(photons[1].w));
        }
    }

    #[test]
    fn the_square_map_is_equal_area_and_inverts() {
        // Round trip over a grid of the square (its points off the seams).
        for i in 0..64 {
            for j in 0..64 {
                let p = Vec2::new((i as f32 + 0.3) / 64.0, (j as f32 + 0.6) / 64.0);
                let w = square_to_sphere(p);
                assert!((w.length() - 1.0).abs() < 1e-5, "{p:?} -> {w:?}");
                let q = sphere_to_square(w);
                assert!((q - p).abs().max_element() < 1e-4, "{p:?} -> {w:?} -> {q:?}");
            }
        }
        // Equal area: uniform points on the square are uniform on the sphere, whose z and z² have
        // means 0 and 1/3 and whose hemispheres and octants hold equal shares.
        let n = 512;
        let (mut z1, mut z2, mut octant) = (0.0f64, 0.0f64, [0u32; 8]);
        for i in 0..n {
            for j in 0..n {
                // Off the diagonals |u| ± |v| = const, where a point would sit on the equator.
                let w = square_to_sphere(Vec2::new(
                    (i as f32 + 0.37) / n as f32,
                    (j as f32 + 0.71) / n as f32,
                ));
                z1 += f64::from(w.z);
                z2 += f64::from(w.z * w.z);
                octant[usize::from(w.x < 0.0) + 2 * usize::from(w.y < 0.0) + 4 * usize::from(w.z < 0.0)] += 1;
            }
        }
        let count = f64::from(n * n);
        assert!((z1 / count).abs() < 1e-3 && (z2 / count - 1.0 / 3.0).abs() < 1e-3);
        let share = f64::from(n * n) / 8.0;
        assert!(
            octant.iter().all(|&c| (f64::from(c) / share - 1.0).abs() < 1e-2),
            "{octant:?}"
        );
    }

    #[test]
    fn a_cell_guides_only_with_enough_photons_and_only_its_own_facing() {
        let mut photons = photons_from(&[Vec3A::Z]);
        photons.truncate(MIN_PHOTONS as usize - 1);
        assert!(CausticGuide::new(&photons, 1.0).is_none());
        let guide = CausticGuide::new(&photons_from(&[Vec3A::Z]), 1.0).expect("guides");
        let p = Vec3A::new(0.01, 0.0, 0.01);
        assert!(guide.at(p, Vec3A::Z).is_some());
        assert!(guide.at(p, -Vec3A::Z).is_none(), "the other side of the surface");
        assert!(guide.at(p + Vec3A::X, Vec3A::Z).is_none(), "the next cell");
    }
}
