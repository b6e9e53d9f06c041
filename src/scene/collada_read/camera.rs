//! `<camera>` with a `<perspective>` lens. Its frame looks down local −Z with +Y up.
//!
//! COLLADA gives any two of `xfov`, `yfov` (degrees) and `aspect_ratio`, related by
//! tan(xfov/2) = aspect · tan(yfov/2). With only one field of view the aspect is
//! [`DEFAULT_ASPECT`] (Blender's default 1920×1080 film).

use glam::DMat4;
use roxmltree::Node;

use super::basis::rigid_frame;
use super::xml::{Doc, Result, child};
use crate::scene::Camera;

pub const DEFAULT_ASPECT: f64 = 16.0 / 9.0;

pub(super) fn read_camera(doc: &Doc, camera: Node, at: Node, name: &str, frame: DMat4) -> Result<Camera> {
    let optics = doc.require(camera, "optics")?;
    let common = doc.require(optics, "technique_common")?;
    let Some(lens) = child(common, "perspective") else {
        return Err(doc.error(common, "only <perspective> cameras are supported"));
    };
    let angle = |name: &str| -> Result<Option<f64>> {
        let Some(node) = child(lens, name) else {
            return Ok(None);
        };
        let deg = doc.float(node)?;
        if deg > 0.0 && deg < 180.0 {
            Ok(Some(deg))
        } else {
            Err(doc.error(node, format!("field of view {deg}° is not between 0° and 180°")))
        }
    };
    let xfov = angle("xfov")?;
    let yfov = angle("yfov")?;
    let aspect = match child(lens, "aspect_ratio") {
        Some(node) => {
            let a = doc.float(node)?;
            if a <= 0.0 {
                return Err(doc.error(node, format!("aspect ratio {a} is not positive")));
            }
            Some(a)
        }
        None => None,
    };
    let half_tan = |deg: f64| (deg.to_radians() / 2.0).tan();
    let (xfov_deg, aspect_ratio) = match (xfov, yfov, aspect) {
        (Some(x), _, Some(a)) => (x, a),
        (Some(x), Some(y), None) => (x, half_tan(x) / half_tan(y)),
        (Some(x), None, None) => (x, DEFAULT_ASPECT),
        (None, Some(y), a) => {
            let a = a.unwrap_or(DEFAULT_ASPECT);
            ((2.0 * (a * half_tan(y)).atan()).to_degrees(), a)
        }
        (None, None, _) => return Err(doc.error(lens, "has neither <xfov> nor <yfov>")),
    };
    // Extreme but finite inputs can still derive a 180° view or an infinite aspect.
    if !(xfov_deg > 0.0 && xfov_deg < 180.0 && aspect_ratio > 0.0 && aspect_ratio.is_finite()) {
        return Err(doc.error(
            lens,
            format!(
                "the lens works out to an impossible view: xfov {xfov_deg}°, aspect ratio {aspect_ratio}"
            ),
        ));
    }
    let world = rigid_frame(frame).ok_or_else(|| doc.error(at, "the camera's node transform is singular"))?;
    Ok(Camera {
        name: name.to_string(),
        world,
        xfov_deg,
        aspect_ratio,
    })
}
