//! Rays and robust spawning of secondary rays (pbrt-v4 §6.8, after Wächter & Binder 2019).
//!
//! An intersection point computed in floating point is off the true surface by a small amount.
//! Every intersector returns a conservative per-axis bound on that error; a new ray starts at the
//! point pushed along the geometric normal just past the bound, to the side it leaves towards. It
//! then cannot re-hit the surface it left (no acne), yet it starts far closer than any fixed epsilon,
//! so an air gap between two coincident crack faces or a bubble touching a wall does not leak.

use glam::Vec3A;

/// A ray `origin + t·dir`; `dir` need not be unit length (t is then a parameter, not a distance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ray {
    pub origin: Vec3A,
    pub dir: Vec3A,
}

/// γ(n) = nε / (1 − nε): the bound on the relative error of n chained floating-point operations.
pub fn gamma(n: i32) -> f32 {
    let e = f32::EPSILON * 0.5 * n as f32;
    e / (1.0 - e)
}

/// `v` moved one ulp in the direction of the sign of `dir` (unchanged where `dir` is 0): the
/// next float up or down, as the tests' plain `next_float_up`/`next_float_down` give it for
/// finite `v`, but with integer operations and no branch. Away from zero a step is ±1 on the magnitude's bits (+1
/// when `v` and `dir` have the same sign); from ±0 it is the smallest subnormal of `dir`'s sign.
#[inline]
fn step_towards(v: f32, dir: f32) -> f32 {
    const SIGN: u32 = 0x8000_0000;
    let (bits, dir_sign) = (v.to_bits(), dir.to_bits() & SIGN);
    // At ±0 the sign of the result is the direction's, else the value's own.
    let sign = if v == 0.0 { dir_sign } else { bits & SIGN };
    let magnitude = bits & !SIGN;
    let stepped = if sign == dir_sign {
        magnitude + 1
    } else {
        magnitude - 1
    };
    if dir == 0.0 {
        v
    } else {
        f32::from_bits(sign | stepped)
    }
}

/// The origin for a ray leaving a surface point `p` (error bound `p_error`, geometric normal `n`)
/// in direction `w`: outside the error box on `w`'s side of the surface, rounded away from it.
#[inline]
pub fn offset_ray_origin(p: Vec3A, p_error: Vec3A, n: Vec3A, w: Vec3A) -> Vec3A {
    offset_ray_origin_cos(p, p_error, n, w.dot(n))
}

/// `offset_ray_origin` given `cos_w = w·n` (only its sign matters), for a caller that has it.
#[inline]
pub fn offset_ray_origin_cos(p: Vec3A, p_error: Vec3A, n: Vec3A, cos_w: f32) -> Vec3A {
    let d = n.abs().dot(p_error);
    let offset = if cos_w < 0.0 { -d * n } else { d * n };
    let po = p + offset;
    Vec3A::new(
        step_towards(po.x, offset.x),
        step_towards(po.y, offset.y),
        step_towards(po.z, offset.z),
    )
}

/// How far behind a surface a crossing ray starts, in units of the hit point's error bound
/// (γ₇·Σ|bᵢpᵢ|, about 4e-7·|p|). A coincident face ahead is met at t ≈ that distance, and the
/// triangle test keeps a hit only beyond its own error bound on t, which grows with the
/// triangle's size around the ray: 3.4e-6 m for a tilted 0.8 m crack face at |p| ≈ 1.7 m, where
/// 4 error bounds (3.6e-6 m) were too few and rays stepped over the crack's second face. 32 gives
/// a margin of about 8 there (29 µm behind) and stays below any real feature (0.1-0.2 mm at 10 m
/// from the origin).
pub const BEHIND: f32 = 32.0;

/// How a ray that crosses a surface starts: just behind the surface on the side it comes from
/// (`factor` times the error bound away), with the distance along `w` (unit) within which it
/// must ignore the surface it crosses. Starting behind rather than beyond lets it see a second
/// surface that coincides with the first (the far face of a crack) instead of stepping over it.
#[inline]
pub fn offset_behind(p: Vec3A, p_error: Vec3A, n: Vec3A, w: Vec3A, factor: f32) -> (Vec3A, f32) {
    offset_behind_cos(p, p_error, n, w.dot(n), factor)
}

/// `offset_behind` given `cos_w = w·n`, for a caller that has it.
#[inline]
pub fn offset_behind_cos(p: Vec3A, p_error: Vec3A, n: Vec3A, cos_w: f32, factor: f32) -> (Vec3A, f32) {
    // An exact coordinate (a face on x = 0) has no error, yet the ray must start strictly behind
    // the surface: a floor of a few ulps of the point's magnitude.
    let p_error = p_error.max(Vec3A::splat(gamma(3) * p.abs().max_element() + f32::MIN_POSITIVE));
    // Behind: on the side of −w, whose cosine is exactly −cos_w.
    let origin = offset_ray_origin_cos(p, factor * p_error, n, -cos_w);
    let depth = (origin - p).dot(n).abs() + n.abs().dot(p_error);
    let cos = cos_w.abs().max(1e-6);
    (origin, 2.0 * depth / cos)
}

/// Fraction of a shadow ray's parametric length left out at its far end, so the light's own
/// surface (offset separately) is not counted as an occluder.
pub const SHADOW_EPSILON: f32 = 1e-4;

#[cfg(test)]
mod tests {
    use super::*;

    // The plain definitions the branch-free `step_towards` must agree with.
    /// The next representable f32 above `v` (towards +∞).
    pub fn next_float_up(v: f32) -> f32 {
        if v.is_infinite() && v > 0.0 {
            return v;
        }
        let v = if v == -0.0 { 0.0 } else { v };
        let bits = v.to_bits();
        f32::from_bits(if v >= 0.0 { bits + 1 } else { bits - 1 })
    }

    /// The next representable f32 below `v` (towards −∞).
    pub fn next_float_down(v: f32) -> f32 {
        if v.is_infinite() && v < 0.0 {
            return v;
        }
        let v = if v == 0.0 { -0.0 } else { v };
        let bits = v.to_bits();
        f32::from_bits(if v > 0.0 { bits - 1 } else { bits + 1 })
    }

    #[test]
    fn next_float_steps_one_ulp_across_zero() {
        assert_eq!(next_float_up(1.0), 1.0 + f32::EPSILON);
        assert!(next_float_up(0.0) > 0.0 && next_float_up(-0.0) > 0.0);
        assert!(next_float_down(0.0) < 0.0);
        assert_eq!(next_float_down(next_float_up(3.5)), 3.5);
    }

    #[test]
    fn step_towards_is_next_float_up_or_down() {
        let tiny = f32::from_bits(1);
        for v in [
            0.0,
            -0.0,
            1.0,
            -1.0,
            3.5e-7,
            -2.25e5,
            tiny,
            -tiny,
            f32::MAX * 0.5,
            1e-38,
        ] {
            assert_eq!(
                step_towards(v, 1e-9).to_bits(),
                next_float_up(v).to_bits(),
                "{v} up"
            );
            assert_eq!(
                step_towards(v, -3.0).to_bits(),
                next_float_down(v).to_bits(),
                "{v} down"
            );
            assert_eq!(step_towards(v, 0.0).to_bits(), v.to_bits(), "{v} still");
            assert_eq!(step_towards(v, -0.0).to_bits(), v.to_bits(), "{v} still");
        }
    }

    #[test]
    fn offset_lands_on_the_side_of_the_direction() {
        let n = Vec3A::new(0.0, 0.0, 1.0);
        let p = Vec3A::new(1.0, 2.0, 3.0);
        let err = Vec3A::splat(1e-6);
        let up = offset_ray_origin(p, err, n, Vec3A::new(0.3, 0.0, 0.5));
        let down = offset_ray_origin(p, err, n, Vec3A::new(0.3, 0.0, -0.5));
        assert!(up.z > p.z + 1e-6 && up.z < p.z + 2e-6, "{up}");
        assert!(down.z < p.z - 1e-6 && down.z > p.z - 2e-6, "{down}");
        assert_eq!((up.x, up.y), (p.x, p.y));
    }
}
