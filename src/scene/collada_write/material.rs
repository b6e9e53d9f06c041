//! `<effect>` and `<material>` elements.
//!
//! Every material is a `<lambert>` (what Blender's importer understands) whose diffuse colour is
//! the closest plain colour; the file's `<index_of_refraction>` is written back when the scene
//! kept one. Kinds COLLADA cannot say also get the course renderer's extra, which icefall reads
//! first:
//!
//! ```xml
//! <effect id="ice-effect">
//!   <profile_COMMON>…<lambert>…</lambert>…</profile_COMMON>
//!   <extra><technique profile="CGL">
//!     <glass>                                  <!-- Glass and RoughGlass -->
//!       <reflectance>1 1 1</reflectance>
//!       <transmittance>R G B</transmittance>   <!-- the tint -->
//!       <roughness>ALPHA</roughness>           <!-- 0 for smooth glass -->
//!       <ior>IOR</ior>
//!       <distribution>beckmann</distribution>  <!-- rough glass only: beckmann | ggx -->
//!     </glass>
//!     <!-- or <mirror><reflectance>R G B</reflectance></mirror> -->
//!     <!-- or <microfacet><alpha>A</alpha><eta>R G B</eta><k>R G B</k>
//!              <distribution>ggx</distribution></microfacet>           (conductor) -->
//!     <!-- or <emission><radiance>R G B</radiance></emission>                    -->
//!   </technique></extra>
//! </effect>
//! ```

use std::io::{self, Write};

use super::ids::MaterialIds;
use super::xml::{Xml, empty, leaf, nums, open};
use crate::scene::{Distribution, Material, MaterialKind};

pub fn write_material<W: Write>(w: &mut Xml<W>, m: &Material, ids: &MaterialIds) -> io::Result<()> {
    open(w, "material", &[("id", &ids.material), ("name", &m.name)], |w| {
        empty(w, "instance_effect", &[("url", &format!("#{}", ids.effect))])
    })
}

pub fn write_effect<W: Write>(w: &mut Xml<W>, m: &Material, id: &str) -> io::Result<()> {
    let (diffuse, emission) = plain_colours(&m.kind);
    open(w, "effect", &[("id", id)], |w| {
        open(w, "profile_COMMON", &[], |w| {
            open(w, "technique", &[("sid", "common")], |w| {
                open(w, "lambert", &[], |w| {
                    open(w, "emission", &[], |w| {
                        leaf(w, "color", &[("sid", "emission")], &rgba(emission))
                    })?;
                    open(w, "diffuse", &[], |w| {
                        leaf(w, "color", &[("sid", "diffuse")], &rgba(diffuse))
                    })?;
                    if let Some(ior) = m.ior {
                        open(w, "index_of_refraction", &[], |w| {
                            leaf(w, "float", &[("sid", "ior")], &nums([ior]))
                        })?;
                    }
                    Ok(())
                })
            })
        })?;
        if matches!(m.kind, MaterialKind::Lambert { .. }) {
            return Ok(());
        }
        open(w, "extra", &[], |w| {
            open(w, "technique", &[("profile", "CGL")], |w| write_cgl(w, &m.kind))
        })
    })
}

/// The diffuse and emission colours of the `<lambert>` that stands for the material in Blender.
fn plain_colours(kind: &MaterialKind) -> ([f64; 3], [f64; 3]) {
    const BLACK: [f64; 3] = [0.0; 3];
    match *kind {
        MaterialKind::Lambert { reflectance } | MaterialKind::Mirror { reflectance } => (reflectance, BLACK),
        MaterialKind::Glass { tint, .. } | MaterialKind::RoughGlass { tint, .. } => (tint, BLACK),
        // A metal's colour is its reflectance at normal incidence,
        // F0 = ((η − 1)² + k²) / ((η + 1)² + k²) per channel.
        MaterialKind::Conductor { eta, k, .. } => (
            std::array::from_fn(|i| {
                let (n, k) = (eta[i], k[i]);
                ((n - 1.0).powi(2) + k * k) / ((n + 1.0).powi(2) + k * k)
            }),
            BLACK,
        ),
        MaterialKind::Emitter { radiance } => (BLACK, radiance),
    }
}

fn write_cgl<W: Write>(w: &mut Xml<W>, kind: &MaterialKind) -> io::Result<()> {
    match *kind {
        MaterialKind::Lambert { .. } => Ok(()),
        MaterialKind::Mirror { reflectance } => open(w, "mirror", &[], |w| {
            leaf(w, "reflectance", &[], &nums(reflectance))
        }),
        MaterialKind::Glass { tint, ior } => open(w, "glass", &[], |w| {
            leaf(w, "reflectance", &[], "1 1 1")?;
            leaf(w, "transmittance", &[], &nums(tint))?;
            leaf(w, "roughness", &[], "0")?;
            leaf(w, "ior", &[], &nums([ior]))
        }),
        MaterialKind::RoughGlass {
            tint,
            ior,
            alpha,
            distribution,
        } => open(w, "glass", &[], |w| {
            leaf(w, "reflectance", &[], "1 1 1")?;
            leaf(w, "transmittance", &[], &nums(tint))?;
            leaf(w, "roughness", &[], &nums([alpha]))?;
            leaf(w, "ior", &[], &nums([ior]))?;
            leaf(w, "distribution", &[], distribution_name(distribution))
        }),
        MaterialKind::Conductor {
            eta,
            k,
            alpha,
            distribution,
        } => open(w, "microfacet", &[], |w| {
            leaf(w, "alpha", &[], &nums([alpha]))?;
            leaf(w, "eta", &[], &nums(eta))?;
            leaf(w, "k", &[], &nums(k))?;
            leaf(w, "distribution", &[], distribution_name(distribution))
        }),
        MaterialKind::Emitter { radiance } => {
            open(w, "emission", &[], |w| leaf(w, "radiance", &[], &nums(radiance)))
        }
    }
}

pub fn distribution_name(d: Distribution) -> &'static str {
    match d {
        Distribution::Beckmann => "beckmann",
        Distribution::Ggx => "ggx",
    }
}

fn rgba([r, g, b]: [f64; 3]) -> String {
    nums([r, g, b, 1.0])
}
