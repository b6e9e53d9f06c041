//! The pinhole camera, in Blender's convention: it looks down its local −Z with +Y up, and the
//! horizontal field of view is the scene's `xfov` whatever the film size; the vertical one follows
//! from the film's aspect ratio.

use glam::{Vec2, Vec3A};

use crate::scene::Camera;

#[derive(Debug, Clone, Copy)]
pub struct PinholeCamera {
    origin: Vec3A,
    right: Vec3A,
    up: Vec3A,
    forward: Vec3A,
    /// tan(xfov/2) and the same scaled by height/width.
    half_width: f32,
    half_height: f32,
    width: u32,
    height: u32,
}

impl PinholeCamera {
    pub fn new(camera: &Camera, width: u32, height: u32) -> PinholeCamera {
        let half_width = (camera.xfov_deg.to_radians() * 0.5).tan() as f32;
        let forward = camera.forward().as_vec3a();
        let up = camera.up().as_vec3a();
        PinholeCamera {
            origin: camera.position().as_vec3a(),
            right: forward.cross(up).normalize(),
            up,
            forward,
            half_width,
            half_height: half_width * height as f32 / width as f32,
            width,
            height,
        }
    }

    pub fn origin(&self) -> Vec3A {
        self.origin
    }

    /// The area of the film on the image plane at distance 1.
    pub fn image_plane_area(&self) -> f32 {
        4.0 * self.half_width * self.half_height
    }

    /// The pixel that sees world point `p`, and the cosine between the ray to it and the axis;
    /// `None` behind the camera or outside the film.
    pub fn raster(&self, p: Vec3A) -> Option<(u32, u32, f32)> {
        let v = p - self.origin;
        let z = v.dot(self.forward);
        if z <= 0.0 {
            return None;
        }
        let (sx, sy) = (v.dot(self.right) / z, v.dot(self.up) / z);
        let fx = (sx / self.half_width + 1.0) * 0.5 * self.width as f32;
        let fy = (1.0 - sy / self.half_height) * 0.5 * self.height as f32;
        if !(fx >= 0.0 && fy >= 0.0 && fx < self.width as f32 && fy < self.height as f32) {
            return None;
        }
        Some((fx as u32, fy as u32, z / v.length()))
    }

    /// The unit direction through film position `(px + u.x, py + u.y)` (pixels, top row first).
    pub fn direction(&self, px: u32, py: u32, u: Vec2) -> Vec3A {
        let sx = (2.0 * (px as f32 + u.x) / self.width as f32 - 1.0) * self.half_width;
        let sy = (1.0 - 2.0 * (py as f32 + u.y) / self.height as f32) * self.half_height;
        (self.forward + sx * self.right + sy * self.up).normalize()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::{DMat4, DVec3};

    #[test]
    fn blender_camera_looks_down_minus_z_and_keeps_xfov() {
        // A camera at (0,0,5) with identity rotation looks straight down; xfov 90°.
        let cam = Camera {
            name: "c".into(),
            world: DMat4::from_translation(DVec3::new(0.0, 0.0, 5.0)),
            xfov_deg: 90.0,
            aspect_ratio: 2.0,
        };
        let pc = PinholeCamera::new(&cam, 200, 100);
        let centre = pc.direction(100, 50, Vec2::ZERO);
        assert!((centre - Vec3A::new(0.0, 0.0, -1.0)).length() < 1e-6);
        // The right edge of the film is 45° off the axis, towards +X (the camera's right).
        let edge = pc.direction(200, 50, Vec2::ZERO);
        assert!((edge - Vec3A::new(1.0, 0.0, -1.0).normalize()).length() < 1e-6);
        // The top edge: tan = 0.5, towards +Y (the camera's up).
        let top = pc.direction(100, 0, Vec2::ZERO);
        assert!((top - Vec3A::new(0.0, 0.5, -1.0).normalize()).length() < 1e-6);
        // `raster` inverts `direction`.
        for (px, py, u) in [
            (0, 0, Vec2::new(0.3, 0.7)),
            (137, 42, Vec2::new(0.5, 0.5)),
            (199, 99, Vec2::new(0.9, 0.1)),
        ] {
            let d = pc.direction(px, py, u);
            let (rx, ry, cos) = pc.raster(pc.origin() + 3.0 * d).expect("in view");
            assert_eq!((rx, ry), (px, py));
            assert!((cos - d.dot(Vec3A::new(0.0, 0.0, -1.0))).abs() < 1e-6);
        }
        assert!(pc.raster(Vec3A::new(0.0, 0.0, 6.0)).is_none());
        assert_eq!(pc.image_plane_area(), 2.0 * 1.0);
    }
}
