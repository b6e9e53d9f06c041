//! An orthonormal shading frame around a normal (Duff et al. 2017, "Building an Orthonormal
//! Basis, Revisited"): BSDFs work in it with the normal along +Z.

use glam::Vec3A;

#[derive(Debug, Clone, Copy)]
pub struct Frame {
    s: Vec3A,
    t: Vec3A,
    n: Vec3A,
}

impl Frame {
    pub fn from_normal(n: Vec3A) -> Frame {
        let sign = 1.0f32.copysign(n.z);
        let a = -1.0 / (sign + n.z);
        let b = n.x * n.y * a;
        Frame {
            s: Vec3A::new(1.0 + sign * n.x * n.x * a, sign * b, -sign * n.x),
            t: Vec3A::new(b, sign + n.y * n.y * a, -n.y),
            n,
        }
    }

    pub fn to_local(&self, v: Vec3A) -> Vec3A {
        Vec3A::new(v.dot(self.s), v.dot(self.t), v.dot(self.n))
    }

    pub fn to_world(&self, v: Vec3A) -> Vec3A {
        v.x * self.s + v.y * self.t + v.z * self.n
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_is_orthonormal_and_round_trips() {
        for n in [
            Vec3A::Z,
            -Vec3A::Z,
            Vec3A::new(0.3, -0.4, 0.2).normalize(),
            Vec3A::new(0.0, 0.0, -0.999_999).normalize(),
        ] {
            let f = Frame::from_normal(n);
            assert!((f.s.length() - 1.0).abs() < 1e-5 && (f.t.length() - 1.0).abs() < 1e-5);
            assert!(f.s.dot(f.t).abs() < 1e-5 && f.s.dot(n).abs() < 1e-5 && f.t.dot(n).abs() < 1e-5);
            let v = Vec3A::new(0.2, 0.5, -0.7);
            assert!((f.to_world(f.to_local(v)) - v).length() < 1e-5);
            assert!((f.to_local(n) - Vec3A::Z).length() < 1e-5);
        }
    }
}
