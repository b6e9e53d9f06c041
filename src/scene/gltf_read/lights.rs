//! `KHR_lights_punctual` in Blender's units, and cameras.
//!
//! Blender's exporter (io_scene_gltf2, `blender/exp/lights.py`, default "Standard" lighting mode)
//! writes a point or spot light of P watts as intensity P/(4π)·683 candela (a spot is specified
//! as if it were a point light) and a sun of E W/m² as E·683 lux, times 2^exposure; a spot's
//! `outerConeAngle` is half Blender's spot size and `innerConeAngle` = outer·(1 − blend). Those
//! are inverted exactly here. `range` is ignored (Blender's lights have no cut-off).
//!
//! Blender's exporter turns camera and light frames so that they look down the glTF −Z: their
//! frame in Blender's Z-up world is `C·W` for the node's glTF world `W` (see `nodes`).

use std::f64::consts::PI;

use gltf::khr_lights_punctual::Kind;

use super::{GltfError, pointer};
use crate::scene::collada_read::DEFAULT_ASPECT;
use crate::scene::{AreaShape, Camera, Light, LightKind};
use glam::DMat4;

/// Blender's luminous efficacy: watts to lumens (`PBR_WATTS_TO_LUMENS`).
pub const WATTS_TO_LUMENS: f64 = 683.0;

pub(super) fn read_light(
    light: &gltf::khr_lights_punctual::Light,
    node_name: &str,
    world: DMat4,
) -> Result<Light, GltfError> {
    let at = pointer(&[
        "extensions",
        "KHR_lights_punctual",
        "lights",
        &light.index().to_string(),
    ]);
    let intensity = f64::from(light.intensity());
    if !(intensity.is_finite() && intensity >= 0.0) {
        return Err(GltfError::new(
            &at,
            format!("intensity {intensity} is not a finite, non-negative number"),
        ));
    }
    let (kind, power_w) = match light.kind() {
        Kind::Point => (LightKind::Point, intensity * 4.0 * PI / WATTS_TO_LUMENS),
        Kind::Directional => (LightKind::Sun, intensity / WATTS_TO_LUMENS),
        Kind::Spot {
            inner_cone_angle,
            outer_cone_angle,
        } => {
            let (inner, outer) = (f64::from(inner_cone_angle), f64::from(outer_cone_angle));
            if !(outer > 0.0 && outer <= PI / 2.0 && inner >= 0.0 && inner <= outer) {
                return Err(GltfError::new(
                    &at.to_string(),
                    format!(
                        "spot cone angles inner {inner}, outer {outer} are not 0 ≤ inner ≤ outer ≤ π/2, outer > 0"
                    ),
                ));
            }
            let kind = LightKind::Spot {
                angle_deg: (2.0 * outer).to_degrees(),
                blend: (outer - inner) / outer,
            };
            (kind, intensity * 4.0 * PI / WATTS_TO_LUMENS)
        }
    };
    let color = light.color().map(f64::from);
    if !color.iter().all(|c| c.is_finite() && *c >= 0.0) {
        return Err(GltfError::new(
            &at,
            format!("color {color:?} is not finite and non-negative"),
        ));
    }
    Ok(Light {
        name: node_name.to_string(),
        kind,
        color,
        power_w,
        world,
    })
}

/// An area light icefall's writer kept in a node's `extras` (see `gltf_write`), if any.
pub(super) fn read_area_extra(
    node: &gltf::Node,
    name: &str,
    at: &str,
    frame: impl Fn() -> Result<DMat4, GltfError>,
) -> Result<Option<Light>, GltfError> {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Area {
        shape: String,
        size_x: f64,
        size_y: f64,
        power_w: f64,
        color: [f64; 3],
    }
    let Some(extras) = node.extras() else {
        return Ok(None);
    };
    let Ok(serde_json::Value::Object(map)) = serde_json::from_str::<serde_json::Value>(extras.get()) else {
        return Ok(None);
    };
    let Some(value) = map.get(crate::scene::gltf_write::AREA_LIGHT_EXTRA) else {
        return Ok(None);
    };
    let at = format!("{at}/extras/{}", crate::scene::gltf_write::AREA_LIGHT_EXTRA);
    let a: Area = serde_json::from_value(value.clone()).map_err(|e| GltfError::new(&at, e.to_string()))?;
    let shape = match a.shape.as_str() {
        "square" => AreaShape::Square,
        "rectangle" => AreaShape::Rectangle,
        "disk" => AreaShape::Disk,
        "ellipse" => AreaShape::Ellipse,
        other => return Err(GltfError::new(&at, format!("unknown shape `{other}`"))),
    };
    let ok = |x: f64| x.is_finite() && x > 0.0;
    let valid =
        ok(a.size_x) && ok(a.size_y) && ok(a.size_x * a.size_y) && a.power_w.is_finite() && a.power_w >= 0.0;
    if !(valid && a.color.iter().all(|c| c.is_finite() && *c >= 0.0)) {
        return Err(GltfError::new(
            &at,
            "sizes must be above 0, power and colour finite and not negative",
        ));
    }
    Ok(Some(Light {
        name: name.to_string(),
        kind: LightKind::Area {
            shape,
            size_x: a.size_x,
            size_y: a.size_y,
        },
        color: a.color,
        power_w: a.power_w,
        world: frame()?,
    }))
}

/// A perspective camera: `yfov` (radians) and `aspectRatio` (Blender's film aspect; the default
/// 16:9 when absent) give the horizontal field of view, tan(xfov/2) = aspect · tan(yfov/2).
pub(super) fn read_camera(
    camera: &gltf::Camera,
    node_name: &str,
    world: DMat4,
) -> Result<Option<Camera>, GltfError> {
    let at = pointer(&["cameras", &camera.index().to_string()]);
    let gltf::camera::Projection::Perspective(p) = camera.projection() else {
        return Ok(None);
    };
    let yfov = f64::from(p.yfov());
    let aspect = p.aspect_ratio().map_or(DEFAULT_ASPECT, f64::from);
    let xfov_deg = (2.0 * (aspect * (yfov / 2.0).tan()).atan()).to_degrees();
    if !(yfov > 0.0 && yfov < PI && aspect > 0.0 && aspect.is_finite() && xfov_deg > 0.0 && xfov_deg < 180.0)
    {
        return Err(GltfError::new(
            &at,
            format!("yfov {yfov} rad with aspect ratio {aspect} is not a possible view"),
        ));
    }
    Ok(Some(Camera {
        name: node_name.to_string(),
        world,
        xfov_deg,
        aspect_ratio: aspect,
    }))
}
