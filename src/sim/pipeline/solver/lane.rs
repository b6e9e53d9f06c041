//! The arithmetic the fast sweeps are written in, for one value (`f64`) or one per vector lane
//! (`f64x4`): the contact maths of [`super::fast`] is written once, generic over [`Lane`], and
//! gives the same bits in every lane as for one value.

use std::ops::{Add, Div, Mul, Sub};

use wide::{CmpGt, CmpLt, f64x4};

/// A number, or one number per lane, with the operations the sweeps use.
pub(crate) trait Lane:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> + Div<Output = Self>
{
    fn splat(x: f64) -> Self;
    fn sqrt(self) -> Self;
    /// `self` where `other < self`, else `other` (also for NaN, per lane).
    fn max(self, other: Self) -> Self;
    /// `if_greater` where `self > other`, else `otherwise`, per lane.
    fn select_gt(self, other: Self, if_greater: Self, otherwise: Self) -> Self;
}

impl Lane for f64 {
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn max(self, other: f64) -> f64 {
        if other < self { self } else { other }
    }
    #[inline(always)]
    fn select_gt(self, other: f64, if_greater: f64, otherwise: f64) -> f64 {
        if self > other { if_greater } else { otherwise }
    }
}

impl Lane for f64x4 {
    #[inline(always)]
    fn splat(x: f64) -> f64x4 {
        f64x4::splat(x)
    }
    #[inline(always)]
    fn sqrt(self) -> f64x4 {
        f64x4::sqrt(self)
    }
    #[inline(always)]
    fn max(self, other: f64x4) -> f64x4 {
        // `other < self ? self : other`, as for one value.
        other.cmp_lt(self).blend(self, other)
    }
    #[inline(always)]
    fn select_gt(self, other: f64x4, if_greater: f64x4, otherwise: f64x4) -> f64x4 {
        self.cmp_gt(other).blend(if_greater, otherwise)
    }
}

/// A vector of three [`Lane`]s.
#[derive(Debug, Clone, Copy)]
pub(crate) struct V3<T> {
    pub x: T,
    pub y: T,
    pub z: T,
}

impl<T: Lane> V3<T> {
    pub(crate) fn splat(x: f64) -> V3<T> {
        V3 {
            x: T::splat(x),
            y: T::splat(x),
            z: T::splat(x),
        }
    }
    #[inline(always)]
    pub(crate) fn dot(self, o: V3<T>) -> T {
        self.x * o.x + self.y * o.y + self.z * o.z
    }
    #[inline(always)]
    pub(crate) fn scale(self, s: T) -> V3<T> {
        V3 {
            x: self.x * s,
            y: self.y * s,
            z: self.z * s,
        }
    }
}

impl<T: Lane> Add for V3<T> {
    type Output = V3<T>;
    #[inline(always)]
    fn add(self, o: V3<T>) -> V3<T> {
        V3 {
            x: self.x + o.x,
            y: self.y + o.y,
            z: self.z + o.z,
        }
    }
}

impl<T: Lane> Sub for V3<T> {
    type Output = V3<T>;
    #[inline(always)]
    fn sub(self, o: V3<T>) -> V3<T> {
        V3 {
            x: self.x - o.x,
            y: self.y - o.y,
            z: self.z - o.z,
        }
    }
}

impl V3<f64> {
    pub(crate) fn from_dvec3(v: glam::DVec3) -> V3<f64> {
        V3 {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }

    pub(crate) fn to_dvec3(self) -> glam::DVec3 {
        glam::DVec3::new(self.x, self.y, self.z)
    }
}

impl V3<f64x4> {
    /// Vector k in lane k.
    pub(crate) fn lanes(v: [V3<f64>; 4]) -> V3<f64x4> {
        V3 {
            x: f64x4::from([v[0].x, v[1].x, v[2].x, v[3].x]),
            y: f64x4::from([v[0].y, v[1].y, v[2].y, v[3].y]),
            z: f64x4::from([v[0].z, v[1].z, v[2].z, v[3].z]),
        }
    }
}

/// The lanes of a lane vector as scalar vectors.
pub(crate) fn scatter(v: V3<f64x4>) -> [glam::DVec3; 4] {
    let (x, y, z) = (v.x.to_array(), v.y.to_array(), v.z.to_array());
    std::array::from_fn(|k| glam::DVec3::new(x[k], y[k], z[k]))
}
