//! `icefall sim` end to end on a tiny animation (a Blender-written 12-piece cracked cube with no
//! camera and no lights, 32x24 pixels, 2 samples per pixel, 6 frames): the GIF, resuming a killed
//! run, frame ranges, re-rendering on changed settings, and `icefall gif` joining slices.

use std::path::{Path, PathBuf};
use std::process::Command;

const SCENE: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/tests/fixtures/blender/cube12_origin_world.dae"
);
const FRAMES: u64 = 6;
const FPS: u32 = 12;

/// Runs `icefall sim` on the tiny animation into `out` with extra flags (2 spp unless they say);
/// returns stdout and stderr.
fn sim(out: &Path, extra: &[&str]) -> String {
    let fps = FPS.to_string();
    let frames = FRAMES.to_string();
    let mut args = vec![
        "sim",
        SCENE,
        "--frames",
        &frames,
        "--fps",
        &fps,
        "--size",
        "32x24",
        "--max-depth",
        "6",
        "-q",
        "--out",
    ];
    let out_s = out.to_str().unwrap();
    args.push(out_s);
    args.extend_from_slice(extra);
    if !extra.contains(&"--spp") {
        args.extend_from_slice(&["--spp", "2"]);
    }
    let o = Command::new(env!("CARGO_BIN_EXE_icefall"))
        .args(&args)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "icefall {args:?} failed:\n{stderr}");
    String::from_utf8(o.stdout).unwrap() + &stderr
}

/// (rendered, kept) from the run's report line.
fn counts(log: &str) -> (u64, u64) {
    let line = log
        .lines()
        .find(|l| l.starts_with("rendered ") && l.contains(", kept "))
        .unwrap_or_else(|| panic!("no report line in:\n{log}"));
    let nums: Vec<u64> = line
        .split(|c: char| !c.is_ascii_digit())
        .filter(|s| !s.is_empty())
        .take(2)
        .map(|s| s.parse().unwrap())
        .collect();
    (nums[0], nums[1])
}

fn frame(out: &Path, k: u64) -> PathBuf {
    out.join(format!("frames/frame_{k:04}.png"))
}

fn gif_path(out: &Path) -> PathBuf {
    out.join("cube12_origin_world.gif")
}

fn frame_files(out: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(out.join("frames"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

fn all_bytes(out: &Path) -> Vec<Vec<u8>> {
    let mut v: Vec<Vec<u8>> = (1..=FRAMES)
        .map(|k| std::fs::read(frame(out, k)).unwrap())
        .collect();
    v.push(std::fs::read(gif_path(out)).unwrap());
    v
}

#[test]
fn the_gif_has_every_frame_one_palette_and_the_frame_rate() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a");
    let log = sim(&out, &[]);
    assert_eq!(counts(&log), (FRAMES, 0));
    assert!(log.contains("no camera") && log.contains("no lights"), "{log}");
    assert!(out.join("trajectory.csv").is_file() && out.join("summary.json").is_file());

    let mut opts = gif::DecodeOptions::new();
    opts.set_color_output(gif::ColorOutput::Indexed);
    let file = std::fs::File::open(gif_path(&out)).unwrap();
    let mut dec = opts.read_info(file).unwrap();
    assert_eq!((dec.width(), dec.height()), (32, 24));
    assert_eq!(dec.global_palette().map(<[u8]>::len), Some(768));
    assert_eq!(dec.repeat(), gif::Repeat::Infinite);
    let mut gif_frames = Vec::new();
    while let Some(f) = dec.read_next_frame().unwrap() {
        assert!(f.palette.is_none(), "a frame has a local palette");
        // 12 fps: 100/12 cs per frame, as whole centiseconds 8 or 9, 8.33 on average.
        assert!(f.delay == 8 || f.delay == 9, "delay {}", f.delay);
        gif_frames.push((f.delay, f.buffer.to_vec()));
    }
    assert_eq!(gif_frames.len() as u64, FRAMES);
    let total: u32 = gif_frames.iter().map(|f| f.0 as u32).sum();
    assert_eq!(
        total,
        (100 * FRAMES as u32).div_ceil(FPS),
        "6 frames at 12 fps = 0.5 s"
    );

    // The pieces move: every frame differs from the one before, in the PNGs and in the GIF.
    let pngs: Vec<_> = (1..=FRAMES)
        .map(|k| image::open(frame(&out, k)).unwrap().to_rgb8())
        .collect();
    for k in 1..pngs.len() {
        assert_eq!(pngs[k].dimensions(), (32, 24));
        let changed = pngs[k]
            .pixels()
            .zip(pngs[k - 1].pixels())
            .filter(|(a, b)| a != b)
            .count();
        assert!(
            changed >= 10,
            "frames {k} and {} differ in {changed} pixels only",
            k + 1
        );
        assert_ne!(gif_frames[k].1, gif_frames[k - 1].1);
    }
}

#[test]
fn a_killed_run_resumes_to_the_same_bytes_and_ranges_render_only_their_frames() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    sim(&whole, &[]);

    // Killed half-way: only the first half is on disk, and no GIF yet.
    let resumed = dir.path().join("resumed");
    let log = sim(&resumed, &["--frame-range", "2..3"]);
    assert_eq!(counts(&log), (2, 0));
    assert_eq!(frame_files(&resumed), ["frame_0002.png", "frame_0003.png"]);
    assert!(!gif_path(&resumed).exists(), "a partial animation wrote a GIF");
    assert!(log.contains("not rendered yet"), "{log}");

    // Rerun with the same arguments: only the missing four frames are rendered.
    let log = sim(&resumed, &[]);
    assert_eq!(counts(&log), (FRAMES - 2, 2));
    assert_eq!(all_bytes(&resumed), all_bytes(&whole));

    // A lost frame is rendered again, alone; a rerun with nothing missing renders nothing.
    std::fs::remove_file(frame(&resumed, 5)).unwrap();
    assert_eq!(counts(&sim(&resumed, &[])), (1, FRAMES - 1));
    assert_eq!(counts(&sim(&resumed, &[])), (0, FRAMES));
    assert_eq!(all_bytes(&resumed), all_bytes(&whole));
}

#[test]
fn changed_settings_render_again() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("a");
    sim(&out, &[]);
    let before = all_bytes(&out);
    // More samples: every frame is stale.
    assert_eq!(counts(&sim(&out, &["--spp", "3"])), (FRAMES, 0));
    let after = all_bytes(&out);
    for k in 0..FRAMES as usize {
        assert_ne!(before[k], after[k], "frame {} kept its old pixels", k + 1);
    }
    // Other physics (a harder burst): stale too.
    assert_eq!(counts(&sim(&out, &["--spp", "3", "--burst", "3"])), (FRAMES, 0));
    // The thread count does not change a pixel, so nothing is rendered again.
    assert_eq!(
        counts(&sim(&out, &["--spp", "3", "--burst", "3", "--threads", "1"])),
        (0, FRAMES)
    );
    // Frames denoised (the default) are not kept for a run without the denoiser, nor the other
    // way round.
    let args = ["--spp", "3", "--burst", "3"];
    assert_eq!(
        counts(&sim(&out, &[&args[..], &["--no-denoise"]].concat())),
        (FRAMES, 0)
    );
    assert_eq!(counts(&sim(&out, &args)), (FRAMES, 0));
}

#[test]
fn slices_of_a_job_array_join_into_the_same_gif() {
    let dir = tempfile::tempdir().unwrap();
    let whole = dir.path().join("whole");
    sim(&whole, &[]);
    let farm = dir.path().join("farm");
    sim(&farm, &["--frame-range", "4..6"]);
    sim(&farm, &["--frame-range", "1..3"]);
    // The slice that completed the animation wrote the GIF.
    assert_eq!(all_bytes(&farm), all_bytes(&whole));

    let joined = dir.path().join("joined.gif");
    let o = Command::new(env!("CARGO_BIN_EXE_icefall"))
        .args(["gif", farm.join("frames").to_str().unwrap(), "-o"])
        .arg(&joined)
        .args(["--fps", &FPS.to_string()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(
        std::fs::read(&joined).unwrap(),
        std::fs::read(gif_path(&whole)).unwrap()
    );
}

#[test]
fn bad_frame_ranges_and_rates_are_one_line_errors() {
    let dir = tempfile::tempdir().unwrap();
    for (flags, expected) in [
        (&["--frame-range", "5..9"][..], "only 6 frames"),
        (&["--frame-range", "3..2"], "1 <= A <= B"),
        (&["--fps", "60"], "--fps 60"),
    ] {
        let o = Command::new(env!("CARGO_BIN_EXE_icefall"))
            .args(["sim", SCENE, "--frames", "6", "--out"])
            .arg(dir.path())
            .args(flags)
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{flags:?} succeeded");
        assert!(err.contains(expected), "{flags:?}: {err}");
        assert!(
            !dir.path().join("frames").exists(),
            "{flags:?} rendered before failing"
        );
    }
}

#[test]
fn a_really_killed_run_resumes_to_the_same_bytes() {
    // A run killed (SIGKILL) while rendering, then started again with the same arguments.
    let dir = tempfile::tempdir().unwrap();
    let args = |out: &Path| -> Vec<String> {
        [
            "sim",
            SCENE,
            "--frames",
            "24",
            "--fps",
            "24",
            "--size",
            "48x36",
            "--spp",
            "8",
            "--max-depth",
            "6",
            "-q",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.to_str().unwrap().to_string()])
        .collect()
    };
    let run = |out: &Path| {
        let o = Command::new(env!("CARGO_BIN_EXE_icefall"))
            .args(args(out))
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let whole = dir.path().join("whole");
    run(&whole);

    let killed = dir.path().join("killed");
    let mut child = Command::new(env!("CARGO_BIN_EXE_icefall"))
        .args(args(&killed))
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let third = frame(&killed, 3);
    let start = std::time::Instant::now();
    while !third.exists() {
        assert!(start.elapsed().as_secs() < 120, "frame 3 never appeared");
        std::thread::sleep(std::time::Duration::from_millis(1));
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let left = frame_files(&killed)
        .iter()
        .filter(|n| n.ends_with(".png"))
        .count() as u64;
    assert!((3..24).contains(&left), "{left} frames after the kill");
    assert!(!killed.join("cube12_origin_world.gif").exists());

    let log = run(&killed);
    assert_eq!(counts(&log), (24 - left, left), "{log}");
    for k in 1..=24 {
        assert_eq!(
            std::fs::read(frame(&killed, k)).unwrap(),
            std::fs::read(frame(&whole, k)).unwrap(),
            "frame {k}"
        );
    }
    assert_eq!(
        std::fs::read(gif_path(&killed)).unwrap(),
        std::fs::read(gif_path(&whole)).unwrap()
    );
}

/// Every frame uses the same sample pattern per pixel (the seed does not change with the frame):
/// when nothing moves (no gravity, no initial speed) every frame is the same picture, byte for
/// byte, where a per-frame seed would make each one's noise differ. The scene's pieces are plain
/// diffuse in the file, so they render as ice and the run says so.
#[test]
fn frames_of_a_still_scene_are_identical_and_diffuse_pieces_are_ice() {
    let dir = tempfile::tempdir().unwrap();
    let log = sim(dir.path(), &["--gravity", "0"]);
    assert!(log.contains("render as ice") && log.contains("IOR 1.31"), "{log}");
    let frame = |k: u64| {
        image::open(dir.path().join(format!("frames/frame_{k:04}.png")))
            .unwrap()
            .into_rgb8()
    };
    let first = frame(1);
    assert!(
        first.pixels().any(|p| p.0 != first.get_pixel(0, 0).0),
        "a blank frame"
    );
    for k in 2..=FRAMES {
        assert!(frame(k) == first, "frame {k} differs from frame 1");
    }
}
