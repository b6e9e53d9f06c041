//! `icefall info SCENE [--json] [--materials FILE]`: what was loaded, in world space (Z-up metres).

use std::io::Write;
use std::path::PathBuf;

use glam::{DMat4, DVec3};
use serde::Serialize;

use crate::scene::{LightKind, MaterialKind, Scene, Shape};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene (.dae, .glb or .gltf), or a shipped scene's name
    pub scene: PathBuf,
    /// Print JSON (for tools and tests) instead of a table
    #[arg(long)]
    pub json: bool,
    /// Material overrides (TOML); default: SCENE.materials.toml beside the scene, when present
    #[arg(long, value_name = "FILE")]
    pub materials: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let scene = super::load::scene(&args.scene, args.materials.as_deref())?;
    let info = Info::of(&scene);
    let text = if args.json {
        serde_json::to_string_pretty(&info)? + "\n"
    } else {
        info.table()
    };
    // A closed pipe (`icefall info x.dae | head`) is an error line, not a panic.
    std::io::stdout().lock().write_all(text.as_bytes())?;
    Ok(())
}

/// The summary `info` prints; field names are the JSON keys.
#[derive(Debug, Serialize)]
pub struct Info {
    pub file: String,
    pub up_axis: String,
    pub meter: f64,
    pub nodes: Vec<NodeInfo>,
    pub lights: Vec<LightInfo>,
    pub camera: Option<CameraInfo>,
    /// Every material as the renderer will use it (after overrides).
    pub materials: Vec<MaterialInfo>,
}

#[derive(Debug, Serialize)]
pub struct MaterialInfo {
    pub name: String,
    /// lambert, mirror, glass, rough-glass, conductor or emitter (the override file's names)
    pub kind: &'static str,
    /// Reflectance, tint or emitted radiance (linear RGB); `None` for a conductor.
    pub color: Option<[f64; 3]>,
    pub ior: Option<f64>,
    /// Microfacet roughness α of rough glass and conductors.
    pub alpha: Option<f64>,
}

impl MaterialInfo {
    fn of(m: &crate::scene::Material) -> MaterialInfo {
        let (kind, color, ior, alpha) = match m.kind {
            MaterialKind::Lambert { reflectance } => ("lambert", Some(reflectance), None, None),
            MaterialKind::Mirror { reflectance } => ("mirror", Some(reflectance), None, None),
            MaterialKind::Glass { tint, ior } => ("glass", Some(tint), Some(ior), None),
            MaterialKind::RoughGlass { tint, ior, alpha, .. } => {
                ("rough-glass", Some(tint), Some(ior), Some(alpha))
            }
            MaterialKind::Conductor { alpha, .. } => ("conductor", None, None, Some(alpha)),
            MaterialKind::Emitter { radiance } => ("emitter", Some(radiance), None, None),
        };
        MaterialInfo {
            name: m.name.clone(),
            kind,
            color,
            ior,
            alpha,
        }
    }
}

#[derive(Debug, Serialize)]
pub struct NodeInfo {
    pub name: String,
    /// "mesh" or "sphere"
    pub kind: &'static str,
    pub triangles: usize,
    pub closed: bool,
    /// Name of the first bound material.
    pub material: Option<String>,
    /// World-space bounds; `None` for a mesh without triangles.
    pub bbox_min: Option<[f64; 3]>,
    pub bbox_max: Option<[f64; 3]>,
}

#[derive(Debug, Serialize)]
pub struct LightInfo {
    pub name: String,
    /// "point", "sun", "spot" or "area"
    pub kind: &'static str,
    pub position: [f64; 3],
    pub power_w: f64,
}

#[derive(Debug, Serialize)]
pub struct CameraInfo {
    pub name: String,
    pub position: [f64; 3],
    pub forward: [f64; 3],
    pub up: [f64; 3],
    pub xfov_deg: f64,
}

impl Info {
    pub fn of(scene: &Scene) -> Info {
        let nodes = scene
            .nodes
            .iter()
            .filter_map(|node| {
                let instance = node.instance.as_ref()?;
                let geometry = &scene.geometries[instance.geometry];
                let material = instance
                    .materials
                    .iter()
                    .flatten()
                    .next()
                    .map(|&m| scene.materials[m].name.clone());
                let (kind, triangles, closed, bounds) = match &geometry.shape {
                    Shape::Mesh(mesh) => (
                        "mesh",
                        mesh.triangles.len(),
                        mesh.is_closed(),
                        mesh.bounds(&node.world),
                    ),
                    Shape::Sphere { radius, proxy } => (
                        "sphere",
                        proxy.as_ref().map_or(0, |p| p.triangles.len()),
                        true,
                        Some(sphere_bounds(*radius, &node.world)),
                    ),
                };
                Some(NodeInfo {
                    name: node.name.clone(),
                    kind,
                    triangles,
                    closed,
                    material,
                    bbox_min: bounds.map(|b| tidy(b.0)),
                    bbox_max: bounds.map(|b| tidy(b.1)),
                })
            })
            .collect();
        let lights = scene
            .lights
            .iter()
            .map(|l| LightInfo {
                name: l.name.clone(),
                kind: match l.kind {
                    LightKind::Point => "point",
                    LightKind::Sun => "sun",
                    LightKind::Spot { .. } => "spot",
                    LightKind::Area { .. } => "area",
                },
                position: tidy(l.world.transform_point3(DVec3::ZERO)),
                power_w: l.power_w,
            })
            .collect();
        let camera = scene.camera.as_ref().map(|c| CameraInfo {
            name: c.name.clone(),
            position: tidy(c.position()),
            forward: tidy(c.forward()),
            up: tidy(c.up()),
            xfov_deg: c.xfov_deg,
        });
        Info {
            file: scene.file.clone(),
            up_axis: scene.up_axis.clone(),
            meter: scene.meter,
            nodes,
            lights,
            camera,
            materials: scene.materials.iter().map(MaterialInfo::of).collect(),
        }
    }

    /// A table for people.
    pub fn table(&self) -> String {
        use std::fmt::Write;
        // `+ 0.0` turns -0.0 into 0.0, so a component that rounds to zero prints without a sign.
        let c = |x: f64| {
            let r = (x * 1e4).round() / 1e4 + 0.0;
            format!("{r:.4}")
        };
        let v = |a: [f64; 3]| format!("({}, {}, {})", c(a[0]), c(a[1]), c(a[2]));
        let mut s = String::new();
        let _ = writeln!(
            s,
            "{}  (declared {}, {} m per unit; shown in Z-up metres)",
            self.file, self.up_axis, self.meter
        );
        let _ = writeln!(s, "{} geometry nodes", self.nodes.len());
        let _ = writeln!(
            s,
            "  {:<24} {:<6} {:>9} {:<6} {:<16} bounds (m)",
            "name", "kind", "triangles", "closed", "material"
        );
        for n in &self.nodes {
            let bounds = match (n.bbox_min, n.bbox_max) {
                (Some(lo), Some(hi)) => format!("{} .. {}", v(lo), v(hi)),
                _ => "-".into(),
            };
            let _ = writeln!(
                s,
                "  {:<24} {:<6} {:>9} {:<6} {:<16} {}",
                n.name,
                n.kind,
                n.triangles,
                if n.closed { "yes" } else { "no" },
                n.material.as_deref().unwrap_or("-"),
                bounds
            );
        }
        let _ = writeln!(s, "{} lights", self.lights.len());
        for l in &self.lights {
            let _ = writeln!(
                s,
                "  {:<24} {:<6} at {}  {:.4} W",
                l.name,
                l.kind,
                v(l.position),
                l.power_w
            );
        }
        match &self.camera {
            Some(c) => {
                let _ = writeln!(
                    s,
                    "camera {}: at {}, looking {}, up {}, horizontal fov {:.2}°",
                    c.name,
                    v(c.position),
                    v(c.forward),
                    v(c.up),
                    c.xfov_deg
                );
            }
            None => s.push_str("no camera\n"),
        }
        let _ = writeln!(s, "{} materials", self.materials.len());
        for m in &self.materials {
            let mut extra = String::new();
            if let Some(c) = m.color {
                let _ = write!(extra, " colour {}", v(c));
            }
            if let Some(ior) = m.ior {
                let _ = write!(extra, " ior {ior:.4}");
            }
            if let Some(a) = m.alpha {
                let _ = write!(extra, " alpha {a:.4}");
            }
            let _ = writeln!(s, "  {:<24} {:<11}{extra}", m.name, m.kind);
        }
        s
    }
}

/// A vector for printing: -0.0 (from rotating zeros) shown as 0.0.
fn tidy(v: DVec3) -> [f64; 3] {
    (v + DVec3::ZERO).to_array()
}

/// Exact world bounds of a sphere of `radius` under `world` (an ellipsoid in general): along
/// axis i the half extent is radius · |row i of the linear part|.
fn sphere_bounds(radius: f64, world: &DMat4) -> (DVec3, DVec3) {
    let centre = world.transform_point3(DVec3::ZERO);
    let lin = world.transpose();
    let half = DVec3::new(
        lin.x_axis.truncate().length(),
        lin.y_axis.truncate().length(),
        lin.z_axis.truncate().length(),
    ) * radius;
    (centre - half, centre + half)
}
