//! `<light>`: Blender's extra, the course renderer's area light, or plain COLLADA.
//!
//! All lights face their local −Z. `frame` is the light's file frame in Z-up metres (`C·M`, see
//! `basis`); the light keeps its rigid part and area sizes take its scale.
//!
//! - Blender (`<extra><technique profile="blender">`): `type` 0 point, 1 sun, 2 spot, 3 hemi
//!   (read as a sun, as Blender 2.8+ does), 4 area; `energy` is the power in watts (a sun's
//!   irradiance in W/m²), `red/green/blue` the colour; areas have `area_shape`, Blender's own enum
//!   (0 square, 1 rectangle, 4 disk, 5 ellipse; 2 and 3 are its unused cube and box),
//!   `area_size`, `area_sizey`; spots `spotsize` (full cone angle, degrees) and `spotblend`.
//! - CGL/CMU462 `<area><color>`: a rectangle centred on M·0 with edges M·X and M·Y whose emitted
//!   radiance is `color`; so `color` = that radiance and power = π·A, as L = P/(π A)·color.
//! - Plain `<point>`, `<directional>`, `<spot>`: COLLADA's colour is the light's colour times its
//!   strength (Blender writes energy·rgb there), so the power is the largest component and the
//!   colour is the given colour divided by it. An `<ambient>` light (the course renderer's
//!   hemisphere light) has no counterpart in the renderer: it is returned for a warning.

use std::f64::consts::PI;

use glam::{DMat4, DVec3};
use roxmltree::Node;

use super::basis::rigid_frame;
use super::xml::{Doc, Result, blender_technique, child, course_technique, first_element, quote};
use crate::scene::{AreaShape, Light, LightKind};

/// A `<light>` as read.
pub(super) enum ReadLight {
    Light(Light),
    /// Blender's old hemisphere lamp (`type` 3), read as a sun as Blender 2.8+ reads it.
    Hemi(Light),
    /// An ambient light of this colour (times strength), which is not rendered.
    Ambient([f64; 3]),
}

/// Blender's `area_shape` values (its `LA_AREA_*` enum) and what they are.
pub(crate) const BLENDER_AREA_SHAPES: [(i64, AreaShape); 4] = [
    (0, AreaShape::Square),
    (1, AreaShape::Rectangle),
    (4, AreaShape::Disk),
    (5, AreaShape::Ellipse),
];

/// Blender's `area_shape` code for a shape.
pub(crate) fn blender_area_shape(shape: AreaShape) -> i64 {
    BLENDER_AREA_SHAPES
        .iter()
        .find(|(_, s)| *s == shape)
        .map_or(0, |(code, _)| *code)
}

pub(super) fn read_light(doc: &Doc, light: Node, at: Node, name: &str, frame: DMat4) -> Result<ReadLight> {
    let read = read_light_unchecked(doc, light, at, name, frame)?;
    let l = match &read {
        ReadLight::Light(l) | ReadLight::Hemi(l) => l,
        ReadLight::Ambient(_) => return Ok(read),
    };
    let sizes_ok = match l.kind {
        LightKind::Area { size_x, size_y, .. } => {
            size_x > 0.0 && size_y > 0.0 && (size_x * size_y).is_finite()
        }
        LightKind::Spot { angle_deg, .. } => angle_deg > 0.0 && angle_deg <= 180.0,
        LightKind::Point | LightKind::Sun => true,
    };
    if !sizes_ok {
        return Err(doc.error(
            at,
            format!(
                "light {} has an impossible size or angle: {:?}",
                quote(name),
                l.kind
            ),
        ));
    }
    if !l.power_w.is_finite() {
        return Err(doc.error(at, format!("light {} has no finite power", quote(name))));
    }
    Ok(read)
}

fn read_light_unchecked(doc: &Doc, light: Node, at: Node, name: &str, frame: DMat4) -> Result<ReadLight> {
    let world = rigid_frame(frame).ok_or_else(|| doc.error(at, "the light's node transform is singular"))?;
    let scale_x = frame.transform_vector3(DVec3::X).length();
    let scale_y = frame.transform_vector3(DVec3::Y).length();
    let make = |kind, color, power_w| Light {
        name: name.to_string(),
        kind,
        color,
        power_w,
        world,
    };

    let course_area = course_technique(light)
        .and_then(|t| child(t, "area"))
        .or_else(|| child(light, "technique_common").and_then(|t| child(t, "area")));
    if let Some(area) = course_area {
        let color = doc.color(doc.require(area, "color")?)?;
        let kind = LightKind::Area {
            shape: AreaShape::Rectangle,
            size_x: scale_x,
            size_y: scale_y,
        };
        return Ok(ReadLight::Light(make(kind, color, PI * scale_x * scale_y)));
    }

    if let Some(blender) = blender_technique(light) {
        let num = |name: &str, default: f64| -> Result<f64> {
            child(blender, name).map_or(Ok(default), |n| doc.float(n))
        };
        let ty = child(blender, "type").ok_or_else(|| doc.error(blender, "missing <type>"))?;
        let kind = match doc.float(ty)? as i64 {
            0 => LightKind::Point,
            1 | 3 => LightKind::Sun,
            2 => LightKind::Spot {
                angle_deg: num("spotsize", 45.0)?,
                blend: num("spotblend", 0.15)?,
            },
            4 => {
                let size = num("area_size", 1.0)?;
                let shape_node = child(blender, "area_shape");
                let code = shape_node
                    .map(|n| doc.float(n))
                    .transpose()?
                    .map_or(0, |s| s as i64);
                let Some(&(_, shape)) = BLENDER_AREA_SHAPES.iter().find(|(c, _)| *c == code) else {
                    return Err(doc.error(
                        shape_node.unwrap_or(blender),
                        format!(
                            "area_shape {code} is not a shape Blender lights have (0 square, 1 \
                             rectangle, 4 disk, 5 ellipse)"
                        ),
                    ));
                };
                let size_y = match shape {
                    AreaShape::Square | AreaShape::Disk => size,
                    AreaShape::Rectangle | AreaShape::Ellipse => num("area_sizey", 1.0)?,
                };
                LightKind::Area {
                    shape,
                    size_x: size * scale_x,
                    size_y: size_y * scale_y,
                }
            }
            other => return Err(doc.error(ty, format!("unknown Blender light type {other}"))),
        };
        let color = [num("red", 1.0)?, num("green", 1.0)?, num("blue", 1.0)?];
        let light = make(kind, color, num("energy", 1.0)?);
        let hemi = doc.float(ty)? as i64 == 3;
        return Ok(if hemi {
            ReadLight::Hemi(light)
        } else {
            ReadLight::Light(light)
        });
    }

    let common = doc.require(light, "technique_common")?;
    let shape = first_element(common).ok_or_else(|| doc.error(common, "is empty"))?;
    let kind = match shape.tag_name().name() {
        "point" => LightKind::Point,
        "directional" => LightKind::Sun,
        "spot" => LightKind::Spot {
            angle_deg: child(shape, "falloff_angle").map_or(Ok(180.0), |n| doc.float(n))?,
            blend: 0.0,
        },
        "ambient" => {
            let color = child(shape, "color").map_or(Ok([1.0; 3]), |c| doc.color(c))?;
            return Ok(ReadLight::Ambient(color));
        }
        other => return Err(doc.error(shape, format!("unknown light type <{other}>"))),
    };
    let given = doc.color(doc.require(shape, "color")?)?;
    let power = given.iter().copied().fold(0.0, f64::max);
    let color = if power > 0.0 {
        given.map(|c| c / power)
    } else {
        [1.0; 3]
    };
    Ok(ReadLight::Light(make(kind, color, power)))
}
