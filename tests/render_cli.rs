//! `icefall render` end to end: output files, the summary line, and bad input as one error line.

use std::path::Path;
use std::process::Command;

fn fixture(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures")
        .join(name)
        .display()
        .to_string()
}

fn icefall(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_icefall"))
        .args(args)
        .output()
        .expect("run icefall")
}

#[test]
fn renders_png_and_exr_and_prints_the_summary_line() {
    let dir = tempfile::tempdir().unwrap();
    let glass = fixture("cornell_ice_glass.toml");
    for (name, size) in [("out.png", "32x18"), ("out.exr", "40")] {
        let out = dir.path().join(name);
        let o = out.display().to_string();
        let res = icefall(&[
            "render",
            &fixture("blender/cornell_ice.dae"),
            "-o",
            &o,
            "--spp",
            "2",
            "--size",
            size,
            "--materials",
            &glass,
            "--threads",
            "2",
        ]);
        assert!(res.status.success(), "{}", String::from_utf8_lossy(&res.stderr));
        let stdout = String::from_utf8(res.stdout).unwrap();
        let last = stdout.lines().last().unwrap();
        // `--size 40` keeps the camera's aspect ratio (1.777778: 40 / 1.777778 = 22.49999).
        let (w, h) = if size == "40" { (40, 22) } else { (32, 18) };
        let prefix = format!("rendered {w}x{h}, 2 spp in ");
        assert!(
            last.starts_with(&prefix) && last.ends_with(" Msamples/s)"),
            "{last}"
        );
        let img = image::open(&out).unwrap();
        assert_eq!((img.width(), img.height()), (w, h));
    }
}

#[test]
fn bad_input_is_one_error_line_with_exit_code_1() {
    let dir = tempfile::tempdir().unwrap();
    let jpg = dir.path().join("out.jpg").display().to_string();
    let res = icefall(&["render", &fixture("blender/cornell_ice.dae"), "-o", &jpg]);
    assert_eq!(res.status.code(), Some(1));
    let err = String::from_utf8(res.stderr).unwrap();
    assert!(
        err.starts_with("error: ") && err.contains("out.jpg") && err.contains(".png or .exr"),
        "{err}"
    );
    assert_eq!(err.lines().count(), 1);

    let png = dir.path().join("out.png").display().to_string();
    let res = icefall(&["render", "/nonexistent/scene.dae", "-o", &png]);
    assert_eq!(res.status.code(), Some(1));
    assert!(
        String::from_utf8(res.stderr)
            .unwrap()
            .contains("/nonexistent/scene.dae")
    );
    assert!(!Path::new(&png).exists());

    let res = icefall(&[
        "render",
        &fixture("blender/cornell_ice.dae"),
        "-o",
        &png,
        "--size",
        "0x5",
    ]);
    assert_eq!(res.status.code(), Some(2), "bad usage is clap's exit code");
}

/// An error that wraps an I/O error says it once: `main` prints the whole chain (`{:#}`), so no
/// error may repeat its source in its own message.
#[test]
fn a_write_error_says_its_cause_once() {
    let dir = tempfile::tempdir().unwrap();
    // The output's folder is a file, so it cannot be created.
    std::fs::write(dir.path().join("blocker"), b"").unwrap();
    let out = dir.path().join("blocker/out.png").display().to_string();
    let res = icefall(&[
        "render",
        &fixture("blender/cornell_ice.dae"),
        "-o",
        &out,
        "--spp",
        "1",
        "--size",
        "4x4",
    ]);
    assert_eq!(res.status.code(), Some(1));
    // The pieces' plain diffuse material is said to render as ice first: one line of its own.
    let stderr = String::from_utf8(res.stderr).unwrap();
    let (notice, error) = stderr.split_once('\n').unwrap();
    assert!(notice.contains("render as ice"), "{stderr}");
    assert_eq!(
        error,
        format!("error: {out}: cannot write: File exists (os error 17)\n")
    );
}

#[test]
fn max_depth_zero_is_bad_usage() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("out.png").display().to_string();
    let res = icefall(&[
        "render",
        &fixture("blender/cornell_ice.dae"),
        "-o",
        &png,
        "--max-depth",
        "0",
    ]);
    assert_eq!(res.status.code(), Some(2), "as `icefall sim` rejects it");
    assert!(!Path::new(&png).exists());
}

/// A scene of nothing but pieces gets the camera and stage `icefall sim` would give it.
#[test]
fn a_bare_scene_renders_with_the_sim_defaults() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("out.png");
    let res = icefall(&[
        "render",
        &fixture("blender/cube12_origin_world.dae"),
        "-o",
        &png.display().to_string(),
        "--spp",
        "4",
        "--size",
        "32x24",
        "--max-depth",
        "4",
    ]);
    let err = String::from_utf8(res.stderr).unwrap();
    assert_eq!(res.status.code(), Some(0), "{err}");
    assert!(err.contains("no camera"), "{err}");
    let img = image::open(&png).unwrap().to_rgb8();
    let mean = img.as_raw().iter().map(|&v| v as f64).sum::<f64>() / img.as_raw().len() as f64;
    // A lit Cornell stage fills most of the frame: far from black (0) and from white (255).
    assert!((20.0..230.0).contains(&mean), "mean sRGB value {mean}");
}
