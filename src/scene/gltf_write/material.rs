//! icefall's material kinds as the glTF a Blender Principled BSDF would export (the inverse of
//! `gltf_read::materials`).

use serde_json::{Value, json};

use crate::scene::{Material, MaterialKind};

pub(super) fn write(m: &Material) -> Value {
    let pbr = |color: [f64; 3], metallic: f64, roughness: f64| json!({"baseColorFactor": [color[0], color[1], color[2], 1.0], "metallicFactor": metallic, "roughnessFactor": roughness});
    let glass = |tint: [f64; 3], ior: f64, roughness: f64| {
        json!({
            "name": m.name,
            "doubleSided": true,
            "pbrMetallicRoughness": pbr(tint, 0.0, roughness),
            "extensions": {
                "KHR_materials_transmission": {"transmissionFactor": 1.0},
                "KHR_materials_ior": {"ior": ior},
            },
        })
    };
    match m.kind {
        MaterialKind::Lambert { reflectance } => {
            json!({"name": m.name, "doubleSided": true, "pbrMetallicRoughness": pbr(reflectance, 0.0, 1.0)})
        }
        MaterialKind::Mirror { reflectance } => {
            json!({"name": m.name, "doubleSided": true, "pbrMetallicRoughness": pbr(reflectance, 1.0, 0.0)})
        }
        MaterialKind::Glass { tint, ior } => glass(tint, ior, 0.0),
        MaterialKind::RoughGlass { tint, ior, alpha, .. } => glass(tint, ior, alpha.sqrt()),
        MaterialKind::Conductor { eta, k, alpha, .. } => {
            // The normal-incidence reflectance of η + iκ is the base colour.
            let f0 =
                |c: usize| ((eta[c] - 1.0).powi(2) + k[c].powi(2)) / ((eta[c] + 1.0).powi(2) + k[c].powi(2));
            json!({"name": m.name, "doubleSided": true, "pbrMetallicRoughness": pbr([f0(0), f0(1), f0(2)], 1.0, alpha.sqrt())})
        }
        MaterialKind::Emitter { radiance } => {
            // emissiveFactor is at most 1 per channel: the rest is the strength.
            let strength = radiance.iter().copied().fold(0.0, f64::max);
            let factor = radiance.map(|c| if strength > 0.0 { c / strength } else { 0.0 });
            json!({
                "name": m.name,
                "doubleSided": true,
                "pbrMetallicRoughness": pbr([0.0; 3], 0.0, 1.0),
                "emissiveFactor": factor,
                "extensions": {"KHR_materials_emissive_strength": {"emissiveStrength": strength}},
            })
        }
    }
}

/// The material extensions the materials use, for `extensionsUsed`.
pub(super) fn extensions_used(materials: &[Material]) -> Vec<&'static str> {
    let glass = materials.iter().any(|m| {
        matches!(
            m.kind,
            MaterialKind::Glass { .. } | MaterialKind::RoughGlass { .. }
        )
    });
    let emitter = materials
        .iter()
        .any(|m| matches!(m.kind, MaterialKind::Emitter { .. }));
    let mut used = Vec::new();
    if glass {
        used.extend(["KHR_materials_transmission", "KHR_materials_ior"]);
    }
    if emitter {
        used.push("KHR_materials_emissive_strength");
    }
    used
}
