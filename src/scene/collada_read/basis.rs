//! The change of basis from a file's axes and units to icefall's Z-up metres.
//!
//! COLLADA's `<up_axis>` names the file's up direction (right-handed in all three cases):
//! Y_UP has right +X, up +Y, towards the viewer +Z; Z_UP has right +X, up +Z, towards the viewer
//! −Y; X_UP has right −Y, up +X, towards the viewer +Z. `C` maps file coordinates to Z-up
//! metres: a rotation times the `<unit meter>` scale `s`.
//!
//! Geometry and transforms are converted by the same change of basis: positions become `C·p`,
//! every node transform `M` becomes `C·M·C⁻¹`. Then world = C·(file world)·C⁻¹ still composes as
//! parent · local, a rigid transform stays rigid (the scale cancels), translations come out in
//! metres, and a converted world applied to a converted position gives `C·(file world)·p`.
//!
//! Cameras and lights are different: their frame has a meaning of its own (look down local −Z,
//! +Y up), which `C·M·C⁻¹` would rotate away. Their frame is `C·M`, made rigid (see `rigid_frame`).

use glam::{DMat3, DMat4, DVec3};

#[derive(Debug, Clone)]
pub(crate) struct Basis {
    pub up_axis: String,
    pub meter: f64,
    /// File coordinates → Z-up metres.
    pub c: DMat4,
    c_inv: DMat4,
}

impl Basis {
    /// `None` for an `up_axis` that is none of X_UP, Y_UP, Z_UP.
    pub fn new(up_axis: &str, meter: f64) -> Option<Basis> {
        let rotation = match up_axis {
            "Z_UP" => DMat3::IDENTITY,
            // (x, y, z) → (x, −z, y)
            "Y_UP" => DMat3::from_cols(DVec3::X, DVec3::Z, -DVec3::Y),
            // (x, y, z) → (−y, −z, x)
            "X_UP" => DMat3::from_cols(DVec3::Z, -DVec3::X, -DVec3::Y),
            _ => return None,
        };
        let c = DMat4::from_mat3(rotation * meter);
        Some(Basis {
            up_axis: up_axis.to_string(),
            meter,
            c,
            c_inv: c.inverse(),
        })
    }

    pub fn point(&self, p: DVec3) -> DVec3 {
        self.c.transform_point3(p)
    }

    pub fn transform(&self, m: DMat4) -> DMat4 {
        self.c * m * self.c_inv
    }

    /// `C·M` for a converted node world `W' = C·M·C⁻¹`: the file-space frame of a camera or light
    /// expressed in Z-up metres (`W'·C`).
    pub fn frame(&self, converted_world: DMat4) -> DMat4 {
        converted_world * self.c
    }
}

/// A rigid (rotation + translation) frame with the same origin, the same local −Z direction and
/// the same local +Y direction (made orthogonal to Z) as `m`. `None` when `m` collapses Z or Y.
pub(crate) fn rigid_frame(m: DMat4) -> Option<DMat4> {
    let z = m.transform_vector3(DVec3::Z).try_normalize()?;
    let y_raw = m.transform_vector3(DVec3::Y);
    let y = (y_raw - z * y_raw.dot(z)).try_normalize()?;
    let x = y.cross(z);
    let origin = m.transform_point3(DVec3::ZERO);
    Some(DMat4::from_cols(
        x.extend(0.0),
        y.extend(0.0),
        z.extend(0.0),
        origin.extend(1.0),
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: DVec3, b: DVec3) -> bool {
        (a - b).length() < 1e-12
    }

    #[test]
    fn y_up_maps_up_to_z_and_towards_viewer_to_minus_y() {
        let b = Basis::new("Y_UP", 1.0).unwrap();
        assert!(close(
            b.point(DVec3::new(1.0, 2.0, 3.0)),
            DVec3::new(1.0, -3.0, 2.0)
        ));
    }

    #[test]
    fn x_up_maps_up_to_z_and_right_minus_y_to_x() {
        let b = Basis::new("X_UP", 1.0).unwrap();
        assert!(close(b.point(DVec3::X), DVec3::Z));
        assert!(close(b.point(-DVec3::Y), DVec3::X));
        assert!(close(b.point(DVec3::Z), -DVec3::Y));
        assert!((b.c.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn converted_transform_applied_to_converted_point_is_converted_world_point() {
        let b = Basis::new("Y_UP", 0.01).unwrap();
        let m = DMat4::from_translation(DVec3::new(5.0, 7.0, -2.0))
            * DMat4::from_axis_angle(DVec3::new(1.0, 2.0, 3.0).normalize(), 0.7);
        let p = DVec3::new(0.3, -0.4, 2.0);
        let direct = b.point(m.transform_point3(p));
        let converted = b.transform(m).transform_point3(b.point(p));
        assert!(close(direct, converted));
        // A rigid transform stays rigid: the metre scale cancels in the linear part.
        let lin = DMat3::from_mat4(b.transform(m));
        assert!((lin.determinant() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rigid_frame_keeps_origin_minus_z_and_y() {
        let m = DMat4::from_translation(DVec3::new(1.0, 2.0, 3.0))
            * DMat4::from_rotation_x(0.5)
            * DMat4::from_scale(DVec3::new(2.0, 3.0, 4.0));
        let f = rigid_frame(m).unwrap();
        assert!(close(f.transform_point3(DVec3::ZERO), DVec3::new(1.0, 2.0, 3.0)));
        let fwd = m.transform_vector3(-DVec3::Z).normalize();
        assert!(close(f.transform_vector3(-DVec3::Z), fwd));
        assert!((DMat3::from_mat4(f).determinant() - 1.0).abs() < 1e-12);
        assert!(rigid_frame(DMat4::from_scale(DVec3::new(1.0, 1.0, 0.0))).is_none());
    }
}
