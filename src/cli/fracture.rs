//! `icefall fracture IN.dae|--cube SIZE --pieces N -o OUT.dae`: Voronoi pre-fracture.

use std::path::PathBuf;

use anyhow::{Context, bail};
use glam::DVec3;

use crate::ice::bubbles::closed_mesh_nodes;
use crate::ice::fracture::fracture_node;
use crate::scene::box_mesh;
use crate::scene::{Scene, collada_write};

use super::shape::single_object_scene;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene holding the closed mesh to fracture (.dae)
    #[arg(required_unless_present = "cube", conflicts_with = "cube")]
    pub input: Option<PathBuf>,
    /// Fracture a cube of this edge length (metres), centred on the origin, instead of a file
    #[arg(long, value_name = "SIZE", allow_negative_numbers = true)]
    pub cube: Option<f64>,
    /// Number of pieces (Voronoi cells)
    #[arg(long, allow_negative_numbers = true)]
    pub pieces: i64,
    /// Where to write the fractured scene (.dae); never the input
    #[arg(short, long)]
    pub output: PathBuf,
    /// Seed of the cell centres
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// The node to fracture (default: the only node with a closed mesh)
    #[arg(long, value_name = "NAME")]
    pub node: Option<String>,
    /// Material overrides (TOML); default: IN.materials.toml beside the input, when present
    #[arg(long, value_name = "FILE")]
    pub materials: Option<PathBuf>,
}

/// Most cells one fracture may make: every cell is clipped by every other seed's bisector, so the
/// time grows with the square of the count (1,000 pieces take seconds, 3,000 about a minute).
const MAX_PIECES: usize = 2_000;

pub fn run(args: Args) -> anyhow::Result<()> {
    let pieces = usize::try_from(args.pieces)
        .ok()
        .filter(|&n| n > 0)
        .with_context(|| format!("--pieces must be a positive integer, got {}", args.pieces))?;
    if pieces > MAX_PIECES {
        anyhow::bail!(
            "--pieces {pieces} is more than {MAX_PIECES} (the fracture time grows with the square of the count)"
        );
    }
    let (scene, source) = match (&args.input, args.cube) {
        (Some(input), _) => {
            super::bubbles::refuse_to_overwrite(input, &args.output)?;
            (
                super::load::scene(input, args.materials.as_deref())?,
                input.display().to_string(),
            )
        }
        (None, Some(size)) => {
            if !(size.is_finite() && size > 0.0) {
                bail!("--cube: SIZE must be a positive length in metres, got {size}");
            }
            let h = DVec3::splat(size / 2.0);
            (
                single_object_scene("Cube", box_mesh(-h, h), false),
                format!("--cube {size}"),
            )
        }
        (None, None) => bail!("give a scene to fracture or --cube SIZE"),
    };
    let node = pick_node(&scene, args.node.as_deref()).with_context(|| source.clone())?;
    let name = scene.nodes[node].name.clone();
    let out = fracture_node(&scene, node, pieces, args.seed).with_context(|| source.clone())?;
    collada_write::write_file(&out, &args.output)
        .with_context(|| format!("writing {}", args.output.display()))?;
    println!("wrote {}: `{name}` in {pieces} pieces", args.output.display());
    Ok(())
}

/// The node named `name`, or the scene's only node with a closed mesh.
fn pick_node(scene: &Scene, name: Option<&str>) -> anyhow::Result<usize> {
    if let Some(name) = name {
        return scene
            .nodes
            .iter()
            .position(|n| n.name == name || n.id == name)
            .with_context(|| format!("--node: no node named `{name}`"));
    }
    match closed_mesh_nodes(scene).as_slice() {
        [one] => Ok(*one),
        [] => bail!("no node with a closed mesh to fracture (an open mesh cannot be fractured)"),
        many => bail!(
            "several closed meshes ({}): name one with --node",
            many.iter()
                .map(|&i| scene.nodes[i].name.as_str())
                .collect::<Vec<_>>()
                .join(", ")
        ),
    }
}
