//! `icefall sim SCENE.dae --frames 60`: simulate the pieces falling and bursting, path trace every
//! frame and write the GIF (or, with `--no-render`, only the trajectory and summary).

use std::path::{Path, PathBuf};

use anyhow::Context;

use super::look_args::LookArgs;
use super::physics_args::PhysicsArgs;
use super::render::{Size, parse_size};
use crate::anim::frame_loop::{self, AnimJob};
use crate::anim::out_dir;
use crate::anim::resume::FrameRange;
use crate::anim::shard::Shard;
use crate::anim::shipped::{self, SceneSource};
use crate::render::RenderSettings;
use crate::scene::{ice_default, overrides};
use crate::sim::pieces;
use crate::sim::run::{Outputs, simulate};

#[derive(Debug, clap::Args)]
#[command(after_help = "\
Frame k (OUT/frames/frame_000k.png) shows the scene after k frames of simulation. Rerunning the \
same command keeps every frame already rendered with the same settings and renders the rest.

The defaults (400 pixels wide, 4 spp, denoised) take about 85 s of CPU time for 60 frames of \
fractures/cube_cracked.dae, about 45 s on 2 idle cores. Higher quality costs time in proportion to pixels x samples: --size 640 --spp 64 \
--max-depth 16 takes about 16 times as long. Split a long render across machines into one shared \
OUT with --shard (or --frame-range A..B), then `icefall gif OUT/frames`; tools/slurm/ has a Slurm \
array job that does both.")]
pub struct Args {
    /// The scene (.dae, .glb or .gltf); a name that is no file but a shipped scene (`icefall scenes`) uses that
    pub scene: PathBuf,
    /// Number of frames to simulate after the initial one (and to render)
    #[arg(long, default_value_t = 72, allow_negative_numbers = true)]
    pub frames: i64,
    /// Only simulate: write the trajectory and summary, render nothing
    #[arg(long)]
    pub no_render: bool,
    /// Output folder [default: anim/<scene name>]
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
    /// The GIF [default: OUT/<scene name>.gif]
    #[arg(long, value_name = "PATH")]
    pub gif: Option<PathBuf>,
    /// Trajectory CSV [default: OUT/trajectory.csv]
    #[arg(long, value_name = "FILE")]
    pub trajectory: Option<PathBuf>,
    /// Summary JSON [default: OUT/summary.json]
    #[arg(long, value_name = "FILE")]
    pub summary: Option<PathBuf>,
    /// Write DIR/frame_NNNN.dae per frame, with every piece's node moved
    #[arg(long, value_name = "DIR")]
    pub export_dae: Option<PathBuf>,
    /// Write the whole scene with the animation (one node per piece, translation and rotation
    /// keys at every frame) as a glTF binary, for Blender 5 (File -> Import -> glTF 2.0)
    #[arg(long, value_name = "OUT.glb")]
    pub export_gltf: Option<PathBuf>,
    /// Material overrides (TOML) [default: SCENE.materials.toml beside the scene, if any]
    #[arg(long, value_name = "FILE")]
    pub materials: Option<PathBuf>,
    /// Frame size WxH, or W alone (the height then follows the camera's aspect ratio)
    #[arg(long, default_value = "400", value_parser = parse_size)]
    pub size: Size,
    /// Samples per pixel
    #[arg(long, default_value_t = 4, value_parser = clap::value_parser!(u32).range(1..))]
    pub spp: u32,
    /// Longest path in vertices (1 = emitters only, 2 = direct light); ice needs a few bounces
    #[arg(long, default_value_t = 12, value_parser = clap::value_parser!(u32).range(1..))]
    pub max_depth: u32,
    /// Firefly clamp: the largest channel value (linear radiance) of the light one sample gathers
    /// after its first bounce; `inf` turns it off. Biased: the energy above it is lost, but the
    /// default (10 x the median radiance, 0.7, of the lit walls in the shipped scenes) mostly cuts
    /// the rare caustic paths through the rough ice that show as white speckles (fractures/
    /// cube_cracked.dae, 16 spp: mean −3.6 %, 99.9th percentile pixel 8.0 → 1.5)
    #[arg(long, value_name = "X", default_value = "7", value_parser = crate::cli::render::parse_clamp)]
    pub clamp_indirect: f32,
    /// Light paths that trace caustics from the area lights through the glass onto the
    /// surfaces the camera sees (light tracing; unbiased), per camera sample (e.g. 1/64, as
    /// `icefall render` does by default). Off here: the light paths aim at the moving ice, so their noise changes
    /// everywhere from frame to frame and the still background crawls; the path tracer and
    /// the denoiser carry the caustics instead
    #[arg(long, value_name = "R", default_value = "0", value_parser = crate::cli::render::parse_caustic_paths)]
    pub caustic_paths: f32,
    /// With light tracing on: do not guide the path tracer towards the caustics seen through the
    /// ice (by default light paths of their own teach it where that light comes from)
    #[arg(long)]
    pub no_caustic_guide: bool,
    /// Worker threads (default: all cores); the frames do not depend on it
    #[arg(long, value_parser = clap::value_parser!(u32).range(1..))]
    pub threads: Option<u32>,
    /// Render only frames A..B (both included, from 1), e.g. one slice of a job array; the GIF is
    /// written by the run that completes the animation, or later by `icefall gif OUT/frames`
    #[arg(long, value_name = "A..B")]
    pub frame_range: Option<FrameRange>,
    /// Render only the K-th of N interleaved slices of the frames (K from 1: frames K, K+N, …,
    /// so every task gets a mix of cheap and costly frames), or `auto`: K and N from a Slurm
    /// array job (SLURM_ARRAY_TASK_*) or a Kubernetes indexed Job (JOB_COMPLETION_INDEX)
    #[arg(long, value_name = "K/N|auto", conflicts_with = "no_render")]
    pub shard: Option<String>,
    /// The number of tasks for `--shard auto` in a Kubernetes indexed Job (its completions)
    /// [default: ICEFALL_SHARD_COUNT]
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    pub shard_count: Option<u64>,
    /// Keep the frames as the path tracer leaves them (default: each frame is denoised, guided
    /// by the albedo, normals and depth the path tracer writes beside it)
    #[arg(long)]
    pub no_denoise: bool,
    /// Floyd–Steinberg dithering in the GIF (smoother gradients, shimmering grain)
    #[arg(long)]
    pub dither: bool,
    /// Log lines instead of progress bars
    #[arg(short, long)]
    pub quiet: bool,
    #[command(flatten)]
    pub look: LookArgs,
    #[command(flatten)]
    pub physics: Box<PhysicsArgs>,
}

pub fn run(args: Args) -> anyhow::Result<()> {
    let shard = match args.shard.as_deref() {
        None => None,
        Some("auto") => Some(Shard::from_scheduler(
            |v| std::env::var(v).ok(),
            args.shard_count,
        )?),
        Some(k_of_n) => Some(Shard::parse(k_of_n)?),
    };
    let params = args.physics.to_params()?;
    let frames = u64::try_from(args.frames)
        .map_err(|_| anyhow::anyhow!("--frames = {}: expected a whole number ≥ 0", args.frames))?;
    let source = shipped::resolve(&args.scene).map_err(anyhow::Error::msg)?;
    if let SceneSource::Shipped(s, format) = source {
        eprintln!(
            "{}: no such file here; using the shipped scene {} (`icefall scenes` lists them)",
            args.scene.display(),
            s.file_name(format)
        );
    }
    let (mut scene, overridden) = shipped::load_noting_overrides(&source, args.materials.as_deref())?;
    // The default anim/NAME is made with its parent; a given --out needs an existing parent.
    super::load::print_warnings(&scene);
    let default_out = args.out.is_none();
    let dir = args
        .out
        .unwrap_or_else(|| PathBuf::from("anim").join(source.name()));
    let trajectory = args.trajectory.unwrap_or_else(|| dir.join("trajectory.csv"));
    let summary_path = args.summary.unwrap_or_else(|| dir.join("summary.json"));
    let gif = args
        .gif
        .unwrap_or_else(|| dir.join(format!("{}.gif", source.name())));
    let outputs = Outputs {
        trajectory: Some(trajectory.clone()),
        summary: Some(summary_path.clone()),
        export_dae: args.export_dae,
        export_gltf: args.export_gltf.clone(),
    };
    if let SceneSource::File(path) = &source {
        let materials = args.materials.clone().unwrap_or_else(|| overrides::beside(path));
        let gif = (!args.no_render).then_some(gif.as_path());
        spare_inputs(&[path, &materials], &outputs, gif, frames)?;
    }
    out_dir::prepare(&dir, default_out)?;

    if let Some(out) = &args.export_gltf {
        spare_scene_from_gltf(out, &source)?;
    }

    let summary = if args.no_render {
        simulate(&scene, &params, frames, &outputs, |_, _| Ok(()))
            .with_context(|| format!("simulating {}", scene.file))?
    } else {
        // Pieces without a material of their own render as ice (a bad piece selection is left
        // for the simulation to report).
        if let Ok(pieces) = pieces::select(&scene, params.pieces.as_deref(), params.statics.as_deref())
            && let Some(ice) = ice_default::pieces_as_ice(&mut scene, &pieces, &overridden)
        {
            let file = match (&args.materials, &source) {
                (Some(m), _) => m.display().to_string(),
                (None, SceneSource::File(path)) => overrides::beside(path).display().to_string(),
                (None, SceneSource::Shipped(..)) => "a file given with --materials".to_string(),
            };
            eprintln!("{}", ice.line(&scene.file, &file));
        }
        // A default camera is 4:3; the scene's own camera says its aspect.
        let aspect = scene.camera.as_ref().map_or(4.0 / 3.0, |c| c.aspect_ratio);
        let height = args.size.height_for(aspect);
        let job = AnimJob {
            frames_dir: dir.join("frames"),
            gif,
            frames,
            range: args.frame_range,
            shard,
            render: RenderSettings {
                width: args.size.width,
                height,
                spp: args.spp,
                max_depth: args.max_depth,
                seed: params.seed,
                clamp_indirect: Some(args.clamp_indirect).filter(|c| c.is_finite()),
                threads: args.threads.map(|t| t as usize),
                show_lamps: args.look.show_lamps,
                caustic_paths: args.caustic_paths,
                caustic_guide: !args.no_caustic_guide,
            },
            view: args.look.view_transform(),
            denoise: !args.no_denoise,
            dither: args.dither,
            quiet: args.quiet,
        };
        let report = frame_loop::run(scene, &params, &outputs, &job)?;
        let gif = report
            .gif
            .map_or_else(|| "no GIF yet".to_string(), |g| format!("wrote {}", g.display()));
        println!(
            "rendered {} frame(s), kept {}, in {}; {gif}",
            report.rendered.len(),
            report.kept,
            job.frames_dir.display()
        );
        report.summary
    };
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
    if let Some(out) = &args.export_gltf {
        println!("wrote {} ({} frames)", out.display(), summary.frames + 1);
    }
    Ok(())
}

/// Refuses an `--export-gltf` path that is the input scene.
fn spare_scene_from_gltf(out: &Path, source: &SceneSource) -> anyhow::Result<()> {
    if let SceneSource::File(input) = source
        && std::fs::canonicalize(input).ok() == std::fs::canonicalize(out).ok()
    {
        anyhow::bail!(
            "--export-gltf {} is the input scene: choose another path",
            out.display()
        );
    }
    Ok(())
}

/// Refuses a run whose outputs would overwrite one of its `inputs` (the scene, the materials):
/// the trajectory, the summary, the GIF (when rendering) and the per-frame scenes of
/// `--export-dae` (`DIR/frame_0000.dae ..= DIR/frame_{frames}.dae`). Only an existing path can be an
/// input, so paths are compared canonicalised.
fn spare_inputs(inputs: &[&Path], outputs: &Outputs, gif: Option<&Path>, frames: u64) -> anyhow::Result<()> {
    let inputs: Vec<(&Path, PathBuf)> = inputs
        .iter()
        .filter_map(|&p| Some((p, std::fs::canonicalize(p).ok()?)))
        .collect();
    let mut named: Vec<(&str, PathBuf)> = Vec::new();
    named.extend(outputs.trajectory.clone().map(|p| ("--trajectory", p)));
    named.extend(outputs.summary.clone().map(|p| ("--summary", p)));
    named.extend(gif.map(|p| ("--gif", p.to_path_buf())));
    for &(name, ref output) in &named {
        let Ok(canonical) = std::fs::canonicalize(output) else {
            continue;
        };
        if let Some((input, _)) = inputs.iter().find(|(_, c)| *c == canonical) {
            anyhow::bail!(
                "{name} {} is the input {}: it would be overwritten; choose another output path",
                output.display(),
                input.display()
            );
        }
    }
    if let Some(dir) = outputs
        .export_dae
        .as_ref()
        .and_then(|d| std::fs::canonicalize(d).ok())
    {
        for (input, canonical) in &inputs {
            let name = canonical.file_name().and_then(|n| n.to_str()).unwrap_or_default();
            let frame = name
                .strip_prefix("frame_")
                .and_then(|n| n.strip_suffix(".dae")?.parse::<u64>().ok());
            let written = frame.is_some_and(|k| k <= frames && format!("frame_{k:04}.dae") == name);
            if written && canonical.parent() == Some(dir.as_path()) {
                anyhow::bail!(
                    "--export-dae {} would overwrite the input {}; choose another folder",
                    dir.display(),
                    input.display()
                );
            }
        }
    }
    Ok(())
}
