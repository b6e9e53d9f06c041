//! The main job: simulate the whole fall, complete the scene for rendering (camera, lights,
//! floor), path trace every frame that is not already on disk, then join the frames into a GIF.
//!
//! Frame `k` (`frames/frame_000k.png`, k = 1..=N) shows the simulation after `k` frames, the
//! same numbering as the trajectory's `frame` column; the loaded pose (frame 0) is not rendered.
//! The simulation always runs over all N frames (it is cheap and decides the default camera), so
//! the tasks of a job array that render different `--frame-range`s or `--shard`s agree on every
//! pixel; each writes only its own frames, so tasks sharing one folder never write the same file.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::Context;
use glam::DMat4;
use indicatif::{MultiProgress, ProgressBar, ProgressStyle};

use super::AnimError;
use super::defaults::{complete_for_render, motion_bounds};
use super::frames::{frame_path, read_png_tags, write_png_tagged};
use super::gif::{GifOptions, frame_delays_cs, read_rgb, write_gif};
use super::out_dir;
use super::resume::{
    FingerprintBuilder, FrameRange, FrameStatus, JobFingerprint, LENGTH_TAG, frame_status, remove_leftovers,
};
use super::shard::Shard;
use crate::render::denoise::denoise;
use crate::render::{RenderSettings, Renderer, ViewTransform};
use crate::scene::Scene;
use crate::sim::SimParams;
use crate::sim::run::{Outputs, simulate};
use crate::sim::trajectory::Summary;

/// Everything about an animation job besides the scene and the physics.
#[derive(Debug, Clone)]
pub struct AnimJob {
    /// Frames go to `frames_dir/frame_0001.png` …
    pub frames_dir: PathBuf,
    /// The GIF, written once every frame of the animation is on disk.
    pub gif: PathBuf,
    /// Number of frames (N).
    pub frames: u64,
    /// Which frames this run renders (default: all).
    pub range: Option<FrameRange>,
    /// Of those, only this interleaved slice (a task of a job array).
    pub shard: Option<Shard>,
    pub render: RenderSettings,
    /// How the linear frames become 8-bit PNGs.
    pub view: ViewTransform,
    /// Denoise each frame (on the linear film, before it becomes 8-bit).
    pub denoise: bool,
    pub dither: bool,
    /// Log lines instead of progress bars.
    pub quiet: bool,
}

/// What a run did.
#[derive(Debug, Clone)]
pub struct AnimReport {
    pub summary: Summary,
    /// Frames rendered by this run.
    pub rendered: Vec<u64>,
    /// Frames of the range kept from an earlier run with the same settings.
    pub kept: u64,
    /// The GIF, when every frame was there to write it.
    pub gif: Option<PathBuf>,
}

/// The fingerprint of everything that decides the frames' pixels: the completed scene (its
/// geometry, materials, lights and camera, but not the path it was read from), the physics and
/// the render settings (not the thread count: the renderer's output does not depend on it) and
/// the view transform and whether the frames are denoised.
pub fn job_fingerprint(
    scene: &Scene,
    params: &SimParams,
    render: &RenderSettings,
    view: &ViewTransform,
    denoise: bool,
) -> JobFingerprint {
    let mut anonymous = scene.clone();
    anonymous.file.clear();
    FingerprintBuilder::new()
        .part_debug("scene", &anonymous)
        .part_debug("physics", params)
        .part(
            "render",
            format!(
                "{}x{} spp {} max_depth {} seed {} clamp_indirect {:?} show_lamps {} caustic_paths {} caustic_guide {} view {} exposure {} denoise {denoise}",
                render.width,
                render.height,
                render.spp,
                render.max_depth,
                render.seed,
                render.clamp_indirect,
                render.show_lamps,
                render.caustic_paths,
                render.caustic_guide,
                view.view.name(),
                view.exposure_ev
            )
            .as_bytes(),
        )
        .finish()
}

/// Runs the job on `scene` (already loaded, with its material overrides).
pub fn run(
    mut scene: Scene,
    params: &SimParams,
    outputs: &Outputs,
    job: &AnimJob,
) -> anyhow::Result<AnimReport> {
    // Refuse a frame rate GIF cannot play before hours of rendering, not after.
    frame_delays_cs(1, params.fps)?;
    let range = job
        .range
        .unwrap_or(FrameRange::all(job.frames))
        .within(job.frames)?;
    if job.frames == 0 {
        anyhow::bail!("--frames 0: there is nothing to render");
    }
    let mine: Vec<u64> = match job.shard {
        Some(shard) => shard.frames(range).collect(),
        None => range.iter().collect(),
    };
    // The frames folder sits in the output folder the caller prepared: its parent must exist.
    out_dir::prepare(&job.frames_dir, false)?;

    // 1. The whole simulation; keep each frame's node deltas.
    let mut deltas: Vec<Vec<(usize, DMat4)>> = Vec::with_capacity(job.frames as usize);
    let mut pieces = Vec::new();
    let mut floor_z = 0.0;
    let summary = simulate(&scene, params, job.frames, outputs, |frame, world| {
        if frame == 0 {
            pieces = world.piece_nodes().to_vec();
            floor_z = world.floor_z();
        } else {
            deltas.push(world.deltas());
        }
        Ok(())
    })
    .with_context(|| format!("simulating {}", scene.file))?;
    let poses: Vec<Vec<DMat4>> = deltas.iter().map(|d| scene.posed_world_transforms(d)).collect();

    // 2. What a bare scene lacks, from the motion of all frames (not only this range's).
    let motion = motion_bounds(&scene, poses.iter().map(Vec::as_slice))
        .with_context(|| format!("{}: the scene has no geometry to render", scene.file))?;
    let aspect = job.render.width as f64 / job.render.height as f64;
    let added = complete_for_render(&mut scene, &pieces, motion, floor_z, aspect);
    for line in added.lines(&scene.file, floor_z) {
        eprintln!("{line}");
    }
    // The added nodes (the floor) come last and never move: pad every pose with their transform.
    let poses: Vec<Vec<DMat4>> = poses
        .into_iter()
        .map(|mut p| {
            p.extend(scene.nodes[p.len()..].iter().map(|n| n.world));
            p
        })
        .collect();

    // 3. Which frames are missing or stale. Temporaries of this run's frames are left by a killed
    //    run of the same task: nobody else writes those frames.
    let leftovers = remove_leftovers(&job.frames_dir, &mine)?;
    if leftovers > 0 {
        eprintln!(
            "{}: removed {leftovers} unfinished frame file(s) of an interrupted run",
            job.frames_dir.display()
        );
    }
    let fingerprint = job_fingerprint(&scene, params, &job.render, &job.view, job.denoise);
    let tags = |k: u64| {
        let mut tags = fingerprint.tags(k);
        tags.push((LENGTH_TAG, job.frames.to_string()));
        tags
    };
    let mut todo = Vec::new();
    for &k in &mine {
        match frame_status(&job.frames_dir, k, &fingerprint)? {
            FrameStatus::Current => retag_length(&frame_path(&job.frames_dir, k), &tags(k))?,
            FrameStatus::Missing | FrameStatus::Stale => todo.push(k),
        }
    }
    let kept = (mine.len() - todo.len()) as u64;
    if kept > 0 {
        eprintln!(
            "{}: keeping {kept} frame(s) rendered earlier with the same settings; {} to render",
            job.frames_dir.display(),
            todo.len()
        );
    }

    // 4. Render. Meshes are built into the acceleration structure once; each frame only moves
    //    the instances.
    if !todo.is_empty() {
        let mut renderer = Renderer::new(&scene).context("preparing the renderer")?;
        let progress = Progress::new(job, todo.len() as u64);
        let started = Instant::now();
        for (done, &k) in todo.iter().enumerate() {
            renderer.set_node_transforms(&poses[(k - 1) as usize]);
            progress.start_frame(k);
            let film = if job.denoise {
                let (film, features) =
                    renderer.render_with_features(&job.render, &|samples| progress.samples(samples));
                denoise(&film, &features)
            } else {
                renderer.render(&job.render, &|samples| progress.samples(samples))
            };
            let path = frame_path(&job.frames_dir, k);
            write_png_tagged(&path, &film.to_display8(&job.view), &tags(k))?;
            progress.finish_frame(k, done as u64 + 1, started);
        }
        progress.finish(started);
    }

    // 5. The GIF, when the whole animation is on disk (a job array's last slice completes it).
    let mut missing = Vec::new();
    let mut is_mine = vec![false; job.frames as usize + 1];
    for &k in &mine {
        is_mine[k as usize] = true;
    }
    for k in 1..=job.frames {
        if !is_mine[k as usize] && frame_status(&job.frames_dir, k, &fingerprint)? != FrameStatus::Current {
            missing.push(k);
        }
    }
    let gif = if missing.is_empty() {
        let paths: Vec<_> = (1..=job.frames).map(|k| frame_path(&job.frames_dir, k)).collect();
        let options = GifOptions {
            fps: params.fps,
            dither: job.dither,
        };
        write_gif(&paths, &job.gif, &options)?;
        Some(job.gif.clone())
    } else {
        eprintln!(
            "{} of {} frames are not rendered yet (first: {}); the GIF is written once all are \
             (or join them with `icefall gif {}`)",
            missing.len(),
            job.frames,
            frame_path(&job.frames_dir, missing[0]).display(),
            job.frames_dir.display()
        );
        None
    };
    Ok(AnimReport {
        summary,
        rendered: todo,
        kept,
        gif,
    })
}

/// A kept frame rendered by a run of another length (the pixels do not depend on it when the scene
/// has its own camera) is tagged with this run's length, so that `icefall gif` tells this run's
/// frames from those an earlier, longer run left beyond its end.
fn retag_length(path: &Path, tags: &[(&str, String)]) -> Result<(), AnimError> {
    let has = read_png_tags(path)?.unwrap_or_default();
    let length = tags.iter().find(|(k, _)| *k == LENGTH_TAG);
    if length.is_some_and(|(k, v)| has.iter().any(|(hk, hv)| hk == k && hv == v)) {
        return Ok(());
    }
    write_png_tagged(path, &read_rgb(path)?, tags)
}

/// Progress: bars (frames with elapsed time and ETA, samples of the current frame) on a terminal,
/// or one log line per frame with `-q`.
struct Progress {
    quiet: bool,
    total: u64,
    samples_per_frame: u64,
    frames: ProgressBar,
    samples: ProgressBar,
    _bars: MultiProgress,
}

impl Progress {
    fn new(job: &AnimJob, total: u64) -> Progress {
        let bars = MultiProgress::new();
        let hidden = job.quiet;
        let bar = |len: u64, template: &str| {
            let b = if hidden {
                ProgressBar::hidden()
            } else {
                bars.add(ProgressBar::new(len))
            };
            b.set_style(
                ProgressStyle::with_template(template)
                    .expect("valid template")
                    .progress_chars("=> "),
            );
            b
        };
        let per_frame = job.render.width as u64 * job.render.height as u64 * job.render.spp as u64;
        Progress {
            quiet: job.quiet,
            total,
            samples_per_frame: per_frame,
            frames: bar(
                total,
                "frames  [{bar:30}] {pos}/{len}  {elapsed_precise} elapsed, ETA {eta_precise}  {msg}",
            ),
            samples: bar(
                per_frame,
                "samples [{bar:30}] {human_pos}/{human_len} of frame {msg}",
            ),
            _bars: bars,
        }
    }

    fn start_frame(&self, k: u64) {
        self.samples.set_message(k.to_string());
        self.samples.reset();
    }

    fn samples(&self, done: u64) {
        self.samples.set_position(done);
    }

    fn finish_frame(&self, k: u64, done: u64, started: Instant) {
        let elapsed = started.elapsed().as_secs_f64();
        let rate = (self.samples_per_frame * done) as f64 / elapsed / 1e6;
        self.frames.set_position(done);
        self.frames.set_message(format!("{rate:.2} Msamples/s"));
        if self.quiet {
            let eta = elapsed / done as f64 * (self.total - done) as f64;
            eprintln!(
                "frame {k} rendered ({done}/{}), {elapsed:.1} s elapsed, ETA {eta:.1} s, {rate:.2} Msamples/s",
                self.total
            );
        }
    }

    fn finish(&self, started: Instant) {
        self.samples.finish_and_clear();
        self.frames.finish_and_clear();
        let elapsed = started.elapsed().as_secs_f64();
        let samples = self.samples_per_frame * self.total;
        eprintln!(
            "rendered {} frame(s) in {elapsed:.1} s ({:.2} Msamples/s)",
            self.total,
            samples as f64 / elapsed / 1e6
        );
    }
}
