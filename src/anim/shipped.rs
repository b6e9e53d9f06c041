//! The scenes of `fractures/`, embedded in the binary: `icefall sim cube_cracked.dae` (or
//! `cube_cracked.glb`, for a scene also shipped as glTF) works from any folder and after
//! `cargo install`, because a scene file that does not exist is looked up here by name (and
//! `icefall scenes` lists them).
//!
//! To ship a new scene, put `fractures/NAME.dae` (and `fractures/NAME.materials.toml` when COLLADA
//! cannot say its materials, `fractures/NAME.glb` for the glTF of it) in the repository and add
//! one `shipped!` line to [`SHIPPED`]; a test fails while a `.dae` or `.glb` in `fractures/` is
//! not in the list.

use std::path::{Path, PathBuf};

use crate::scene::{self, Scene, SceneError, collada_read, gltf_read, overrides};

/// A scene embedded in the binary.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ShippedScene {
    /// The file stem: `cube_cracked` for `fractures/cube_cracked.dae`.
    pub name: &'static str,
    /// One line for `icefall scenes`.
    pub about: &'static str,
    /// The COLLADA text.
    pub dae: &'static str,
    /// The material overrides beside it (`NAME.materials.toml`), if it has them. They apply to
    /// the glTF of it too, as to any scene file with such a file beside it.
    pub materials: Option<&'static str>,
    /// The same scene as binary glTF (`NAME.glb`), if it is shipped as one.
    pub glb: Option<&'static [u8]>,
}

/// Which of a shipped scene's files is used.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShippedFormat {
    Dae,
    Glb,
}

impl ShippedScene {
    /// The file name it is shipped as: `cube_cracked.dae` or `cube_cracked.glb`.
    pub fn file_name(&self, format: ShippedFormat) -> String {
        match format {
            ShippedFormat::Dae => format!("{}.dae", self.name),
            ShippedFormat::Glb => format!("{}.glb", self.name),
        }
    }
}

/// `shipped!("name", "about")` embeds `fractures/name.dae`; `shipped!("name", "about", materials)`
/// also embeds `fractures/name.materials.toml`, and `shipped!("name", "about", materials, glb)`
/// `fractures/name.glb` as well.
macro_rules! shipped {
    ($name:literal, $about:literal) => {
        ShippedScene {
            name: $name,
            about: $about,
            dae: include_str!(concat!(env!("CARGO_MANIFEST_DIR"), "/fractures/", $name, ".dae")),
            materials: None,
            glb: None,
        }
    };
    ($name:literal, $about:literal, materials) => {
        ShippedScene {
            materials: Some(include_str!(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/fractures/",
                $name,
                ".materials.toml"
            ))),
            ..shipped!($name, $about)
        }
    };
    ($name:literal, $about:literal, materials, glb) => {
        ShippedScene {
            glb: Some(include_bytes!(concat!(
                env!("CARGO_MANIFEST_DIR"),
                "/fractures/",
                $name,
                ".glb"
            ))),
            ..shipped!($name, $about, materials)
        }
    };
}

/// Every shipped scene, in the order `icefall scenes` lists them.
pub const SHIPPED: &[ShippedScene] = &[
    shipped!(
        "cube_cracked",
        "a 30-piece cracked ice cube above the floor of a Cornell box (made in Blender)",
        materials,
        glb
    ),
    shipped!(
        "melting_cracked",
        "a half-melted 5 cm cube in 12 pieces with a white core of bubbles, in a Cornell box",
        materials
    ),
    shipped!(
        "cornell_ice_water",
        "three melting ice cubes with bubbles on water, in a Cornell box",
        materials
    ),
];

/// The shipped scene a command-line name refers to, and which of its files: `cube_cracked`,
/// `cube_cracked.dae` or `fractures/cube_cracked.dae` all name `cube_cracked`'s COLLADA,
/// `cube_cracked.glb` its glTF.
pub fn find(arg: &Path) -> Option<(&'static ShippedScene, ShippedFormat)> {
    let stem = arg.file_stem()?.to_str()?;
    let format = match arg.extension().map(|e| e.to_ascii_lowercase()) {
        None => ShippedFormat::Dae,
        Some(e) if e == "dae" => ShippedFormat::Dae,
        Some(e) if e == "glb" => ShippedFormat::Glb,
        Some(_) => return None,
    };
    SHIPPED
        .iter()
        .find(|s| s.name == stem && (format == ShippedFormat::Dae || s.glb.is_some()))
        .map(|s| (s, format))
}

/// Where a scene comes from.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum SceneSource {
    File(PathBuf),
    Shipped(&'static ShippedScene, ShippedFormat),
}

impl SceneSource {
    /// The scene's name, for default output folders: the file stem.
    pub fn name(&self) -> String {
        match self {
            SceneSource::File(p) => p
                .file_stem()
                .map_or_else(|| "scene".into(), |s| s.to_string_lossy().into_owned()),
            SceneSource::Shipped(s, _) => s.name.to_string(),
        }
    }
}

/// Loads the scene with its material overrides: `materials` when given, else the overrides that
/// come with it (`SCENE.materials.toml` beside a file, the embedded one of a shipped scene).
pub fn load(source: &SceneSource, materials: Option<&Path>) -> Result<Scene, SceneError> {
    Ok(load_noting_overrides(source, materials)?.0)
}

/// [`load`], also returning the indices of the materials the overrides replaced.
pub fn load_noting_overrides(
    source: &SceneSource,
    materials: Option<&Path>,
) -> Result<(Scene, Vec<usize>), SceneError> {
    match source {
        SceneSource::File(path) => scene::load_noting_overrides(path, materials),
        SceneSource::Shipped(s, format) => {
            let file = format!("{} (shipped)", s.file_name(*format));
            let mut scene = match (format, s.glb) {
                (ShippedFormat::Glb, Some(glb)) => gltf_read::parse_bytes(glb, &file, None)?,
                _ => collada_read::parse_str(s.dae, &file)?,
            };
            let overridden = match (materials, s.materials) {
                (Some(path), _) => overrides::apply_file(&mut scene, path)?,
                (None, Some(text)) => {
                    overrides::apply_str(&mut scene, text, &format!("{}.materials.toml (shipped)", s.name))?
                }
                (None, None) => Vec::new(),
            };
            Ok((scene, overridden))
        }
    }
}

/// An existing file is used as it is; a name that is no file but names a shipped scene uses that
/// scene; anything else is an error that says what is available.
pub fn resolve(arg: &Path) -> Result<SceneSource, String> {
    if arg.exists() {
        return Ok(SceneSource::File(arg.to_path_buf()));
    }
    match find(arg) {
        Some((s, format)) => Ok(SceneSource::Shipped(s, format)),
        None => {
            let names: Vec<_> = SHIPPED.iter().map(|s| s.name).collect();
            Err(format!(
                "{}: no such file, and no shipped scene of that name (shipped: {})",
                arg.display(),
                if names.is_empty() {
                    "none".to_string()
                } else {
                    names.join(", ")
                }
            ))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fractures_dir() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("fractures")
    }

    /// The stems of `fractures/*.EXT`, sorted.
    fn stems(ext: &str) -> Vec<String> {
        let mut stems: Vec<String> = std::fs::read_dir(fractures_dir())
            .map(|rd| {
                rd.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                    .filter_map(|n| n.strip_suffix(ext).map(str::to_string))
                    .collect()
            })
            .unwrap_or_default();
        stems.sort();
        stems
    }

    #[test]
    fn every_scene_in_fractures_is_shipped_with_its_materials() {
        let dir = fractures_dir();
        let mut shipped: Vec<String> = SHIPPED.iter().map(|s| s.name.to_string()).collect();
        shipped.sort();
        assert_eq!(shipped, stems(".dae"), "fractures/*.dae and SHIPPED differ");
        let mut glb: Vec<String> = SHIPPED
            .iter()
            .filter(|s| s.glb.is_some())
            .map(|s| s.name.to_string())
            .collect();
        glb.sort();
        assert_eq!(glb, stems(".glb"), "fractures/*.glb and SHIPPED differ");
        for s in SHIPPED {
            assert_eq!(
                s.dae,
                std::fs::read_to_string(dir.join(format!("{}.dae", s.name))).unwrap()
            );
            let toml = dir.join(format!("{}.materials.toml", s.name));
            assert_eq!(
                s.materials.map(str::to_string),
                std::fs::read_to_string(toml).ok()
            );
            if let Some(glb) = s.glb {
                assert_eq!(glb, std::fs::read(dir.join(format!("{}.glb", s.name))).unwrap());
            }
        }
    }

    #[test]
    fn a_shipped_scene_loads_as_its_file_in_fractures_does() {
        for s in SHIPPED {
            let formats: &[ShippedFormat] = if s.glb.is_some() {
                &[ShippedFormat::Dae, ShippedFormat::Glb]
            } else {
                &[ShippedFormat::Dae]
            };
            for &format in formats {
                let shipped = load(&SceneSource::Shipped(s, format), None).unwrap();
                let file = fractures_dir().join(s.file_name(format));
                let on_disk = scene::load(&file, None).unwrap();
                assert_eq!(shipped.file, format!("{} (shipped)", s.file_name(format)));
                assert_eq!(
                    Scene {
                        file: on_disk.file.clone(),
                        ..shipped
                    },
                    on_disk,
                    "{}",
                    s.file_name(format)
                );
            }
        }
    }

    #[test]
    fn an_existing_file_wins_and_an_unknown_name_is_explained() {
        let dir = tempfile::tempdir().unwrap();
        let file = dir.path().join("mine.dae");
        std::fs::write(&file, "x").unwrap();
        assert_eq!(resolve(&file).unwrap(), SceneSource::File(file.clone()));
        assert_eq!(resolve(&file).unwrap().name(), "mine");
        let err = resolve(&dir.path().join("nothing_like_it.dae")).unwrap_err();
        assert!(err.contains("nothing_like_it.dae: no such file"), "{err}");
        for s in SHIPPED {
            for arg in [
                s.name.to_string(),
                format!("{}.dae", s.name),
                format!("x/{}.dae", s.name),
            ] {
                assert_eq!(find(Path::new(&arg)), Some((s, ShippedFormat::Dae)), "{arg}");
            }
            let glb = find(Path::new(&format!("x/{}.GLB", s.name)));
            assert_eq!(glb, s.glb.map(|_| (s, ShippedFormat::Glb)));
            assert_eq!(find(Path::new(&format!("{}.png", s.name))), None);
        }
    }
}
