//! `icefall report [SCENE.dae] --out DIR`: error against run time of the integrators and the
//! renderer, and the stability table of the stiff cases. Without a scene, a synthetic cracked
//! cube (8 pieces, side 1 m, centre 3 m above the floor) is measured.

use std::path::PathBuf;

use anyhow::Context;
use glam::DVec3;

use crate::report::{self, Options, synthetic};

#[derive(Debug, clap::Args)]
pub struct Args {
    /// The scene to measure (e.g. fractures/cube_cracked.dae); default: a synthetic cracked cube
    pub scene: Option<PathBuf>,
    /// Folder for report.csv, stability.csv, error_vs_time.png and error_vs_dt.png
    #[arg(long)]
    pub out: PathBuf,
    /// Short runs and a coarse bisection (seconds instead of minutes), as the test suite uses
    #[arg(long)]
    pub quick: bool,
    /// Leave out the rendering error part
    #[arg(long)]
    pub no_render: bool,
    /// Material override file for the scene (default: SCENE.materials.toml beside it, if any)
    #[arg(long)]
    pub materials: Option<PathBuf>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let (scene, label) = match &args.scene {
        Some(path) => {
            let scene = super::load::scene(path, args.materials.as_deref())
                .with_context(|| format!("cannot load {}", path.display()))?;
            (scene, path.display().to_string())
        }
        None => (
            synthetic::cracked_cube(1.0, DVec3::new(0.0, 0.0, 3.0)),
            "a synthetic cracked cube".to_string(),
        ),
    };
    let options = Options {
        quick: args.quick,
        skip_render: args.no_render,
    };
    let report =
        report::run(&scene, &label, &options, &args.out).with_context(|| format!("report on {label}"))?;
    print!("{}", report::summary::text(&report));
    Ok(())
}
