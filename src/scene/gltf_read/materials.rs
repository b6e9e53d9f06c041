//! glTF PBR materials → icefall's material kinds, as Blender's Principled BSDF means them.
//!
//! - `emissiveFactor` × `KHR_materials_emissive_strength` (Blender's Emission Color × Strength)
//!   is the emitted radiance: a mesh with a non-black emission is an emitter.
//! - `KHR_materials_transmission` ≥ ½ is glass with `KHR_materials_ior` (default 1.5), tinted by
//!   the base colour; smooth when the roughness r is 0, else rough glass with the microfacet
//!   α = r² (Blender's convention) and GGX, the distribution of the Principled BSDF.
//! - `metallicFactor` ≥ ½ is a conductor whose normal-incidence reflectance is the base colour.
//! - Anything else is a diffuse surface of the base colour.
//!
//! Textures are not read (the factors are). `KHR_materials_volume` (absorption inside glass)
//! has no counterpart in the renderer: it is reported as a warning.

use crate::scene::{Distribution, Material, MaterialKind};

/// A roughness below this is smooth glass (Blender writes 0 exactly for a perfect dielectric).
const SMOOTH_ROUGHNESS: f64 = 1e-4;

pub(super) fn read_material(m: &gltf::Material, warnings: &mut Vec<String>) -> Material {
    let index = m.index().unwrap_or(0);
    let name = m
        .name()
        .map_or_else(|| format!("material_{index}"), str::to_string);
    let pbr = m.pbr_metallic_roughness();
    let base = pbr.base_color_factor().map(f64::from);
    let tint = [base[0], base[1], base[2]];
    let roughness = f64::from(pbr.roughness_factor()).clamp(0.0, 1.0);
    let metallic = f64::from(pbr.metallic_factor()).clamp(0.0, 1.0);
    let transmission = m
        .transmission()
        .map_or(0.0, |t| f64::from(t.transmission_factor()));
    let ior = m.ior().map(f64::from);
    let strength = m.emissive_strength().map_or(1.0, f64::from);
    let radiance = m.emissive_factor().map(|c| f64::from(c) * strength);

    let mixed = |what: &str, value: f64, as_what: &str| {
        format!("material `{name}`: {what} {value} (neither 0 nor 1) is read as {as_what}")
    };
    let kind = if radiance.iter().any(|&c| c > 0.0) {
        MaterialKind::Emitter { radiance }
    } else if transmission >= 0.5 {
        if transmission < 1.0 {
            warnings.push(mixed("transmission", transmission, "glass"));
        }
        let ior = ior.unwrap_or(1.5);
        if roughness < SMOOTH_ROUGHNESS {
            MaterialKind::Glass { tint, ior }
        } else {
            MaterialKind::RoughGlass {
                tint,
                ior,
                alpha: roughness * roughness,
                distribution: Distribution::Ggx,
            }
        }
    } else if metallic >= 0.5 {
        if metallic < 1.0 {
            warnings.push(mixed("metallic", metallic, "a metal"));
        }
        let (eta, k) = conductor_ior(tint);
        MaterialKind::Conductor {
            eta,
            k,
            alpha: (roughness * roughness).max(1e-4),
            distribution: Distribution::Ggx,
        }
    } else {
        if transmission > 0.0 {
            warnings.push(mixed("transmission", transmission, "opaque"));
        }
        MaterialKind::Lambert { reflectance: tint }
    };
    if m.volume().is_some() {
        warnings.push(format!(
            "material `{name}`: KHR_materials_volume (absorption inside) is not rendered; the glass \
             is clear"
        ));
    }
    Material {
        id: name.clone(),
        name,
        kind,
        ior,
    }
}

/// A complex IOR η + iκ per channel whose reflectance at normal incidence is `r` and which stays
/// bright towards grazing angles (Gulbrandsen 2014, "Artist Friendly Metallic Fresnel", with a
/// white edge tint): η = (1 − r)/(1 + r), κ = √((r(η + 1)² − (η − 1)²)/(1 − r)). Then
/// ((η − 1)² + κ²)/((η + 1)² + κ²) = r exactly.
pub(super) fn conductor_ior(r: [f64; 3]) -> ([f64; 3], [f64; 3]) {
    let mut eta = [0.0; 3];
    let mut k = [0.0; 3];
    for c in 0..3 {
        let r = r[c].clamp(0.0, 0.999);
        let n = (1.0 - r) / (1.0 + r);
        eta[c] = n;
        k[c] = ((r * (n + 1.0).powi(2) - (n - 1.0).powi(2)) / (1.0 - r))
            .max(0.0)
            .sqrt();
    }
    (eta, k)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conductor_reflects_its_base_colour_at_normal_incidence() {
        let r = [0.95, 0.64, 0.54];
        let (eta, k) = conductor_ior(r);
        for c in 0..3 {
            let f0 = ((eta[c] - 1.0).powi(2) + k[c].powi(2)) / ((eta[c] + 1.0).powi(2) + k[c].powi(2));
            assert!((f0 - r[c]).abs() < 1e-12, "{c}: {f0} vs {}", r[c]);
        }
    }
}
