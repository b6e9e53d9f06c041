//! A whole run: build the world, step it frame by frame, stream the trajectory, write the
//! per-frame scenes, the animated glTF and the summary. The animation calls [`simulate`] with a
//! frame callback that renders.

use std::io::{self, Write};
use std::path::PathBuf;

use anyhow::Context;

use super::trajectory::{Summary, TrajectoryWriter};
use super::{SimParams, World};
use crate::output;
use crate::scene::gltf_write::{self, Animation};
use crate::scene::{Scene, collada_write};

/// Where a run writes (each optional).
#[derive(Debug, Clone, Default)]
pub struct Outputs {
    pub trajectory: Option<PathBuf>,
    pub summary: Option<PathBuf>,
    pub export_dae: Option<PathBuf>,
    /// The whole scene with every frame's poses as one animated `.glb`.
    pub export_gltf: Option<PathBuf>,
}

/// Simulates `frames` frames of `scene`. `on_frame(frame, world)` is called for frame 0 (the
/// loaded state) and after each frame's steps. With `export_dae`, frame k is also written as
/// `DIR/frame_kkkk.dae` (frame_0000 the loaded state), every piece node moved; with
/// `export_gltf`, every frame's poses are keyed into one `.glb` written when the run ends (the
/// same run, so what the file holds is what was rendered). Warnings are printed to stderr as they
/// are found and kept in the summary.
pub fn simulate(
    scene: &Scene,
    params: &SimParams,
    frames: u64,
    outputs: &Outputs,
    mut on_frame: impl FnMut(u64, &World) -> anyhow::Result<()>,
) -> anyhow::Result<Summary> {
    let mut world = World::from_scene(scene, params).with_context(|| scene.file.clone())?;
    for w in world.warnings() {
        eprintln!("warning: {w}");
    }
    let mut animation = outputs.export_gltf.as_ref().map(|_| Animation {
        fps: params.fps,
        frames: Vec::new(),
    });
    let mut each_frame = |world: &World, rows: &mut Option<TrajectoryWriter<&mut dyn Write>>| {
        if let Some(rows) = rows {
            rows.write_frame(world).context("writing the trajectory")?;
        }
        if let Some(dir) = &outputs.export_dae {
            let path = dir.join(format!("frame_{:04}.dae", world.frame()));
            let posed = scene.with_world_transforms(&scene.posed_world_transforms(&world.deltas()));
            collada_write::write_file(&posed, &path)
                .with_context(|| format!("writing {}", path.display()))?;
        }
        if let Some(animation) = &mut animation {
            animation.frames.push(world.deltas());
        }
        on_frame(world.frame(), world)
    };
    let mut run = |rows: Option<&mut dyn Write>| -> anyhow::Result<()> {
        let mut rows = rows.map(TrajectoryWriter::new).transpose()?;
        each_frame(&world, &mut rows)?;
        for _ in 0..frames {
            world.step_frame();
            each_frame(&world, &mut rows)?;
        }
        Ok(())
    };
    match &outputs.trajectory {
        Some(path) => {
            let mut failure = None;
            let written = output::write_atomic_with(path, |w| {
                run(Some(w)).map_err(|e| {
                    failure = Some(e);
                    io::Error::other("simulation stopped")
                })
            });
            if let Some(e) = failure {
                return Err(e);
            }
            written.with_context(|| format!("writing {}", path.display()))?;
        }
        None => run(None)?,
    }
    if let (Some(path), Some(animation)) = (&outputs.export_gltf, &animation) {
        let warnings = gltf_write::write_file(scene, animation, path)
            .with_context(|| format!("writing {}", path.display()))?;
        for w in warnings {
            eprintln!("warning: {}: {w}", path.display());
        }
    }
    let summary = Summary::of(&world);
    if let Some(path) = &outputs.summary {
        let json = serde_json::to_string_pretty(&summary)? + "\n";
        output::write_atomic(path, json.as_bytes()).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(summary)
}
