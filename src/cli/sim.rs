//! `icefall sim`: simulate the pieces of a scene falling and bursting.

use std::path::PathBuf;

use anyhow::{Context, bail};

use super::physics_args::PhysicsArgs;
use crate::scene;
use crate::sim::run::{Outputs, simulate};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene (.dae)
    pub scene: PathBuf,
    /// Number of frames to simulate after the initial one
    #[arg(long, default_value_t = 72, allow_negative_numbers = true)]
    pub frames: i64,
    /// Only simulate: write the trajectory and summary, render nothing
    #[arg(long)]
    pub no_render: bool,
    /// Trajectory CSV [default: anim/<scene name>/trajectory.csv]
    #[arg(long, value_name = "FILE")]
    pub trajectory: Option<PathBuf>,
    /// Summary JSON [default: anim/<scene name>/summary.json]
    #[arg(long, value_name = "FILE")]
    pub summary: Option<PathBuf>,
    /// Write DIR/frame_NNNN.dae per frame, with every piece's node moved
    #[arg(long, value_name = "DIR")]
    pub export_dae: Option<PathBuf>,
    /// Material overrides (TOML) [default: SCENE.materials.toml beside the scene, if any]
    #[arg(long, value_name = "FILE")]
    pub materials: Option<PathBuf>,
    #[command(flatten)]
    pub physics: Box<PhysicsArgs>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let params = args.physics.to_params()?;
    let frames = u64::try_from(args.frames)
        .map_err(|_| anyhow::anyhow!("--frames = {}: expected a whole number ≥ 0", args.frames))?;
    if !args.no_render {
        bail!("rendering is not wired yet; use --no-render");
    }
    let scene = scene::load(&args.scene, args.materials.as_deref())?;
    let stem = args.scene.file_stem().unwrap_or_default();
    let dir = PathBuf::from("anim").join(stem);
    let trajectory = args.trajectory.unwrap_or_else(|| dir.join("trajectory.csv"));
    let summary_path = args.summary.unwrap_or_else(|| dir.join("summary.json"));
    let outputs = Outputs {
        trajectory: Some(trajectory.clone()),
        summary: Some(summary_path.clone()),
        export_dae: args.export_dae,
    };
    let summary = simulate(&scene, &params, frames, &outputs, |_, _| Ok(()))
        .with_context(|| format!("simulating {}", args.scene.display()))?;
    let impact = match summary.impact {
        Some(i) => format!(
            "impact at t = {:.4} s (frame {}, {:.3} m/s)",
            i.time, i.frame, i.speed
        ),
        None => "no impact".into(),
    };
    println!(
        "{} pieces, {} frames, dt = {} s, floor z = {}: {impact}; wrote {} and {}",
        summary.pieces.len(),
        summary.frames,
        summary.dt,
        summary.floor_z,
        trajectory.display(),
        summary_path.display(),
    );
    Ok(())
}
