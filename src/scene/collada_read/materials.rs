//! `<material>` → its `<effect>` → a [`MaterialKind`].
//!
//! The course renderer's extra (`<extra><technique profile="CGL">`, older "CMU462", on the effect
//! or the material) says what COLLADA cannot and wins when present. Otherwise the
//! `profile_COMMON` shader (`lambert`, `phong`, `blinn` or `constant`) gives a diffuse colour; a
//! non-black `<emission>` makes an emitter of that radiance. A texture in place of the diffuse
//! colour (or no diffuse at all) reads as [`NEUTRAL_GREY`]: the reader does not load images.

use roxmltree::Node;

use super::xml::{Doc, Result, child, course_technique, first_element};
use crate::scene::{Distribution, Material, MaterialKind};

/// The reflectance used when a file gives a texture, or nothing, for the diffuse colour.
pub const NEUTRAL_GREY: [f64; 3] = [0.5, 0.5, 0.5];

pub(super) fn read_material(doc: &Doc, material: Node) -> Result<Material> {
    let id = material.attribute("id").unwrap_or("").to_string();
    let name = material.attribute("name").unwrap_or(&id).to_string();
    let effect = doc.resolve(doc.require(material, "instance_effect")?, "url", "effect")?;
    let common = child(effect, "profile_COMMON")
        .and_then(|p| child(p, "technique"))
        .and_then(first_element);
    let ior = common
        .and_then(|shader| child(shader, "index_of_refraction"))
        .and_then(|i| child(i, "float"))
        .map(|f| doc.float(f))
        .transpose()?;
    let extra = course_technique(effect).or_else(|| course_technique(material));
    let kind = match extra.and_then(first_element) {
        Some(bsdf) => match course_kind(doc, bsdf)? {
            Some(kind) => kind,
            None => common_kind(doc, common)?,
        },
        None => common_kind(doc, common)?,
    };
    Ok(Material { id, name, kind, ior })
}

/// The `profile_COMMON` shader as a material.
fn common_kind(doc: &Doc, shader: Option<Node>) -> Result<MaterialKind> {
    let Some(shader) = shader else {
        return Ok(MaterialKind::Lambert {
            reflectance: NEUTRAL_GREY,
        });
    };
    let emission = child(shader, "emission")
        .and_then(|e| child(e, "color"))
        .map(|c| doc.color(c))
        .transpose()?;
    if let Some(radiance) = emission.filter(|c| c.iter().any(|&x| x > 0.0)) {
        return Ok(MaterialKind::Emitter { radiance });
    }
    let reflectance = match child(shader, "diffuse").and_then(|d| child(d, "color")) {
        Some(color) => doc.color(color)?,
        None => NEUTRAL_GREY,
    };
    Ok(MaterialKind::Lambert { reflectance })
}

/// A CGL/CMU462 BSDF element as a material; `None` for one we do not know (e.g. `<layered>`),
/// which falls back to the `profile_COMMON` shader.
fn course_kind(doc: &Doc, bsdf: Node) -> Result<Option<MaterialKind>> {
    let rgb = |name: &str, default: [f64; 3]| -> Result<[f64; 3]> {
        child(bsdf, name).map_or(Ok(default), |n| doc.color(n))
    };
    let scalar =
        |name: &str, default: f64| -> Result<f64> { child(bsdf, name).map_or(Ok(default), |n| doc.float(n)) };
    // icefall's own addition (written by collada_write): the microfacet distribution of rough
    // glass and conductors, `beckmann` (the course renderer's, the default) or `ggx`.
    let distribution = || -> Result<Distribution> {
        let Some(node) = child(bsdf, "distribution") else {
            return Ok(Distribution::Beckmann);
        };
        match node.text().map(str::trim) {
            Some("beckmann") => Ok(Distribution::Beckmann),
            Some("ggx") => Ok(Distribution::Ggx),
            other => Err(doc.error(
                node,
                format!(
                    "unknown distribution {:?} (expected beckmann or ggx)",
                    other.unwrap_or("")
                ),
            )),
        }
    };
    let kind = match bsdf.tag_name().name() {
        "lambertian" => MaterialKind::Lambert {
            reflectance: rgb("reflectance", NEUTRAL_GREY)?,
        },
        "mirror" => MaterialKind::Mirror {
            reflectance: rgb("reflectance", [1.0; 3])?,
        },
        "emission" => MaterialKind::Emitter {
            radiance: rgb("radiance", [1.0; 3])?,
        },
        // The course's `refraction` BSDF only transmits; a smooth dielectric (which also
        // reflects by Fresnel) is the physical surface it approximates.
        "glass" | "refraction" => {
            let tint = rgb("transmittance", [1.0; 3])?;
            let ior = positive(doc, bsdf, "ior", scalar("ior", 1.5)?)?;
            let alpha = scalar("roughness", 0.0)?;
            if alpha > 0.0 {
                MaterialKind::RoughGlass {
                    tint,
                    ior,
                    alpha,
                    distribution: distribution()?,
                }
            } else {
                MaterialKind::Glass { tint, ior }
            }
        }
        // The course's microfacet BSDF is a Beckmann conductor with complex IOR eta + i k.
        "microfacet" => MaterialKind::Conductor {
            eta: rgb("eta", [1.0; 3])?,
            k: rgb("k", [0.0; 3])?,
            alpha: positive(doc, bsdf, "alpha", scalar("alpha", 0.5)?)?,
            distribution: distribution()?,
        },
        _ => return Ok(None),
    };
    Ok(Some(kind))
}

fn positive(doc: &Doc, bsdf: Node, name: &str, value: f64) -> Result<f64> {
    if value > 0.0 {
        Ok(value)
    } else {
        let at = child(bsdf, name).unwrap_or(bsdf);
        Err(doc.error(at, format!("{name} must be positive, found {value}")))
    }
}
