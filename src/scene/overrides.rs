//! Material overrides from a TOML file (issue 2).
//!
//! Blender's COLLADA exporter turns glass into a `<lambert>` with an `<index_of_refraction>`, so
//! what a surface really is comes from a file beside the scene (`SCENE.materials.toml`) or given
//! with `--materials`:
//!
//! ```toml
//! [ice]                      # a <material> name (or id) from the scene
//! kind = "rough-glass"       # lambert | mirror | glass | rough-glass | conductor | emitter
//! ior = 1.31                 # glass, rough-glass (default: the file's IOR, else 1.5)
//! alpha = 0.15               # rough-glass, conductor: microfacet roughness, required
//! distribution = "beckmann"  # rough-glass, conductor: beckmann (default) | ggx
//! color = [1.0, 1.0, 1.0]    # reflectance / tint (default: the file's colour); emitter: radiance, required
//! # conductor: eta = [r, g, b] and k = [r, g, b] (complex IOR), both required
//! ```
//!
//! Each table replaces the `kind` of the materials it names (by name first, else by id); ids,
//! names and the file's IOR are kept. Anything wrong (bad TOML, an unknown key or kind, a key
//! that does not apply to the kind, a value out of range, a material the scene does not have) is
//! an error naming the file, the line and column and the key.

use std::ops::Range;
use std::path::{Path, PathBuf};

use serde::Deserialize;
use toml::Spanned;

use super::{Distribution, Material, MaterialKind, Scene, SceneError, sidecar_lights};

/// `SCENE.materials.toml` for `SCENE.dae`.
pub fn beside(scene_path: &Path) -> PathBuf {
    scene_path.with_extension("materials.toml")
}

/// Replaces the materials named in the TOML file (by material name or id); returns the indices
/// of the materials it replaced.
pub fn apply_file(scene: &mut Scene, file: &Path) -> Result<Vec<usize>, SceneError> {
    let name = file.display().to_string();
    let text = std::fs::read_to_string(file).map_err(|e| SceneError {
        file: name.clone(),
        pos: None,
        element: "materials file".into(),
        message: e.to_string(),
    })?;
    apply_str(scene, &text, &name)
}

/// Applies overrides given as TOML text; `file` names it in messages. Returns the indices of the
/// materials it replaced.
pub fn apply_str(scene: &mut Scene, text: &str, file: &str) -> Result<Vec<usize>, SceneError> {
    let err = |span: Range<usize>, element: String, message: String| SceneError {
        file: file.into(),
        pos: Some(line_col(text, span.start)),
        element,
        message,
    };
    // `[lights.NAME]` tables (see `sidecar_lights`) are read on their own, from the same text.
    let (materials_text, lights_text) = sidecar_lights::split(text);
    let mut with_lights = scene.clone();
    sidecar_lights::apply(&mut with_lights, &lights_text)
        .map_err(|(span, element, message)| err(span, element, message))?;
    let replaced = apply_materials(&mut with_lights, &materials_text, &err)?;
    *scene = with_lights;
    Ok(replaced)
}

/// The material tables of the sidecar (`text` has the light tables blanked out).
fn apply_materials(
    scene: &mut Scene,
    text: &str,
    err: &dyn Fn(Range<usize>, String, String) -> SceneError,
) -> Result<Vec<usize>, SceneError> {
    let mut entries: Vec<(Spanned<String>, Spanned<Entry>)> =
        toml::from_str::<std::collections::BTreeMap<Spanned<String>, Spanned<Entry>>>(text)
            .map_err(|e| {
                let span = e.span().unwrap_or(0..0);
                let key = key_at(text, span.start);
                let message = e
                    .message()
                    .trim()
                    .replace('\n', "; ")
                    .replace("struct Entry", "a table of material settings");
                err(span, key, message)
            })?
            .into_iter()
            .collect();
    entries.sort_by_key(|(k, _)| k.span().start);

    // Validate everything before changing anything: a bad file leaves the scene as it was.
    let mut changes: Vec<(Vec<usize>, MaterialKind)> = Vec::new();
    let mut claimed: Vec<Option<String>> = vec![None; scene.materials.len()];
    for (key, entry) in &entries {
        let table = key.get_ref();
        let targets = find_materials(&scene.materials, table);
        if targets.is_empty() {
            let mut names: Vec<&str> = scene.materials.iter().map(|m| m.name.as_str()).collect();
            names.sort_unstable();
            let available = if names.is_empty() {
                "the scene has no materials".to_string()
            } else {
                format!("available: {}", names.join(", "))
            };
            return Err(err(
                key.span(),
                format!("[{table}]"),
                format!("no material named `{table}` in the scene ({available})"),
            ));
        }
        for &t in &targets {
            if let Some(other) = &claimed[t] {
                return Err(err(
                    key.span(),
                    format!("[{table}]"),
                    format!(
                        "material `{}` is already overridden by [{other}]",
                        scene.materials[t].name
                    ),
                ));
            }
            claimed[t] = Some(table.clone());
        }
        let kind = entry
            .get_ref()
            .to_kind(&scene.materials[targets[0]])
            .map_err(|(span, k, message)| err(span, format!("[{table}] {k}"), message))?;
        changes.push((targets, kind));
    }
    let mut replaced = Vec::new();
    for (targets, kind) in changes {
        for t in targets {
            scene.materials[t].kind = kind;
            replaced.push(t);
        }
    }
    Ok(replaced)
}

/// The materials a table name refers to: those with that name, else those with that id.
fn find_materials(materials: &[Material], table: &str) -> Vec<usize> {
    let by = |f: &dyn Fn(&Material) -> bool| -> Vec<usize> {
        materials
            .iter()
            .enumerate()
            .filter(|(_, m)| f(m))
            .map(|(i, _)| i)
            .collect()
    };
    let named = by(&|m| m.name == table);
    if named.is_empty() {
        by(&|m| m.id == table)
    } else {
        named
    }
}

/// One `[material]` table as written.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Entry {
    kind: Spanned<String>,
    ior: Option<Spanned<f64>>,
    alpha: Option<Spanned<f64>>,
    distribution: Option<Spanned<String>>,
    color: Option<Spanned<[f64; 3]>>,
    eta: Option<Spanned<[f64; 3]>>,
    k: Option<Spanned<[f64; 3]>>,
}

/// The largest microfacet roughness accepted: beyond α = 1 a surface is rougher than any
/// measured ice or metal, and a value like 15 is far more likely a typo than an intent.
const MAX_ALPHA: f64 = 1.0;
/// The largest IOR accepted (the densest optical materials are below 4; 131 is a typo for 1.31).
const MAX_IOR: f64 = 10.0;

type EntryError = (Range<usize>, &'static str, String);

#[derive(Clone, Copy)]
enum Kind {
    Lambert,
    Mirror,
    Glass,
    RoughGlass,
    Conductor,
    Emitter,
}

/// Each kind's name in the file and the optional keys it takes.
const KINDS: [(&str, Kind, &[&str]); 6] = [
    ("lambert", Kind::Lambert, &["color"]),
    ("mirror", Kind::Mirror, &["color"]),
    ("glass", Kind::Glass, &["color", "ior"]),
    (
        "rough-glass",
        Kind::RoughGlass,
        &["color", "ior", "alpha", "distribution"],
    ),
    (
        "conductor",
        Kind::Conductor,
        &["alpha", "distribution", "eta", "k"],
    ),
    ("emitter", Kind::Emitter, &["color"]),
];

impl Entry {
    /// The material kind this table asks for; `current` supplies the defaults (its colour, the
    /// IOR the file carried).
    fn to_kind(&self, current: &Material) -> Result<MaterialKind, EntryError> {
        let kind = self.kind.get_ref().as_str();
        let Some(&(_, which, allowed)) = KINDS.iter().find(|(name, _, _)| *name == kind) else {
            return Err((
                self.kind.span(),
                "kind",
                format!(
                    "unknown kind `{kind}` (expected one of lambert, mirror, glass, rough-glass, conductor, emitter)"
                ),
            ));
        };
        let present: [(&'static str, Option<Range<usize>>); 6] = [
            ("ior", self.ior.as_ref().map(Spanned::span)),
            ("alpha", self.alpha.as_ref().map(Spanned::span)),
            ("distribution", self.distribution.as_ref().map(Spanned::span)),
            ("color", self.color.as_ref().map(Spanned::span)),
            ("eta", self.eta.as_ref().map(Spanned::span)),
            ("k", self.k.as_ref().map(Spanned::span)),
        ];
        for (key, span) in present {
            if let Some(span) = span.filter(|_| !allowed.contains(&key)) {
                return Err((
                    span,
                    key,
                    format!(
                        "does not apply to kind `{kind}` (it takes: {})",
                        allowed.join(", ")
                    ),
                ));
            }
        }

        let required = |key: &'static str| (self.kind.span(), key, format!("kind `{kind}` needs `{key}`"));
        let color = |bound: Option<f64>| -> Result<[f64; 3], EntryError> {
            match &self.color {
                Some(c) => check_rgb(c, "color", bound),
                None => Ok(current_color(&current.kind)),
            }
        };
        let ior = || -> Result<f64, EntryError> {
            match &self.ior {
                Some(v) => check_range(v, "ior", 0.0, MAX_IOR),
                None => Ok(current.ior.unwrap_or(1.5)),
            }
        };
        let alpha = || -> Result<f64, EntryError> {
            let v = self.alpha.as_ref().ok_or_else(|| required("alpha"))?;
            check_range(v, "alpha", 0.0, MAX_ALPHA)
        };
        let distribution = || -> Result<Distribution, EntryError> {
            match &self.distribution {
                None => Ok(Distribution::Beckmann),
                Some(d) => match d.get_ref().as_str() {
                    "beckmann" => Ok(Distribution::Beckmann),
                    "ggx" => Ok(Distribution::Ggx),
                    other => Err((
                        d.span(),
                        "distribution",
                        format!("unknown distribution `{other}` (expected beckmann or ggx)"),
                    )),
                },
            }
        };
        Ok(match which {
            Kind::Lambert => MaterialKind::Lambert {
                reflectance: color(Some(1.0))?,
            },
            Kind::Mirror => MaterialKind::Mirror {
                reflectance: color(Some(1.0))?,
            },
            Kind::Glass => MaterialKind::Glass {
                tint: color(Some(1.0))?,
                ior: ior()?,
            },
            Kind::RoughGlass => MaterialKind::RoughGlass {
                tint: color(Some(1.0))?,
                ior: ior()?,
                alpha: alpha()?,
                distribution: distribution()?,
            },
            Kind::Conductor => {
                let eta = self.eta.as_ref().ok_or_else(|| required("eta"))?;
                let k = self.k.as_ref().ok_or_else(|| required("k"))?;
                let eta = check_rgb(eta, "eta", None)?;
                if let Some(i) = eta.iter().position(|&v| v <= 0.0) {
                    let span = self.eta.as_ref().map_or(0..0, Spanned::span);
                    return Err((
                        span,
                        "eta",
                        format!("must be greater than 0 (got {} in channel {i})", eta[i]),
                    ));
                }
                MaterialKind::Conductor {
                    eta,
                    k: check_rgb(k, "k", None)?,
                    alpha: alpha()?,
                    distribution: distribution()?,
                }
            }
            Kind::Emitter => {
                let c = self.color.as_ref().ok_or_else(|| required("color"))?;
                MaterialKind::Emitter {
                    radiance: check_rgb(c, "color", None)?,
                }
            }
        })
    }
}

/// `value` must be finite and in (lo, hi].
fn check_range(value: &Spanned<f64>, key: &'static str, lo: f64, hi: f64) -> Result<f64, EntryError> {
    let v = *value.get_ref();
    if v.is_finite() && v > lo && v <= hi {
        Ok(v)
    } else {
        Err((
            value.span(),
            key,
            format!("must be greater than {lo} and at most {hi} (got {v})"),
        ))
    }
}

/// Three finite, non-negative numbers, each at most `max` when given.
fn check_rgb(value: &Spanned<[f64; 3]>, key: &'static str, max: Option<f64>) -> Result<[f64; 3], EntryError> {
    let rgb = *value.get_ref();
    for (i, &v) in rgb.iter().enumerate() {
        let ok = v.is_finite() && v >= 0.0 && max.is_none_or(|m| v <= m);
        if !ok {
            let range = match max {
                Some(m) => format!("between 0 and {m}"),
                None => "finite and not negative".to_string(),
            };
            return Err((
                value.span(),
                key,
                format!("channel {i} must be {range} (got {v})"),
            ));
        }
    }
    Ok(rgb)
}

/// The colour a material already has, used when an override gives none.
fn current_color(kind: &MaterialKind) -> [f64; 3] {
    match *kind {
        MaterialKind::Lambert { reflectance } | MaterialKind::Mirror { reflectance } => reflectance,
        MaterialKind::Glass { tint, .. } | MaterialKind::RoughGlass { tint, .. } => tint,
        MaterialKind::Conductor { .. } | MaterialKind::Emitter { .. } => [1.0; 3],
    }
}

/// 1-based line and column (in characters) of a byte offset.
fn line_col(text: &str, offset: usize) -> (u32, u32) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line as u32, col as u32)
}

/// Names the place of a TOML parser error: `[table] key` for the line holding `offset` (the
/// table from the nearest header at or above it), as far as the text shows them.
fn key_at(text: &str, offset: usize) -> String {
    let offset = offset.min(text.len());
    let line_end = text[offset..].find('\n').map_or(text.len(), |i| offset + i);
    let upto = &text[..line_end];
    let line = upto.rsplit('\n').next().unwrap_or("").trim();
    let header = |l: &str| l.starts_with('[') && l.contains(']');
    let table = upto
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| header(l))
        .map(|l| l[..=l.find(']').unwrap_or(0)].to_string());
    let key = (!header(line))
        .then(|| line.split_once('=').map(|(k, _)| k.trim().to_string()))
        .flatten()
        .filter(|k| !k.is_empty());
    match (table, key) {
        (Some(t), Some(k)) => format!("{t} {k}"),
        (Some(t), None) => t,
        (None, Some(k)) => k,
        (None, None) => "TOML".into(),
    }
}
