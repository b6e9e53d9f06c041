//! `icefall report` from the command line: the files and the summary, and clear failures.

use std::process::Command;

fn icefall() -> Command {
    Command::new(env!("CARGO_BIN_EXE_icefall"))
}

#[test]
fn quick_report_writes_its_files_and_a_summary() {
    let dir = tempfile::tempdir().unwrap();
    let out = icefall()
        .args(["report", "--quick", "--no-render", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8(out.stdout).unwrap();
    for needle in [
        "convergence order",
        "oscillator",
        "stability",
        "sliver_intermediate_axis",
        "rendering: left out (--no-render)",
    ] {
        assert!(stdout.contains(needle), "missing {needle:?} in\n{stdout}");
    }
    for name in [
        "report.csv",
        "stability.csv",
        "error_vs_time.png",
        "error_vs_dt.png",
    ] {
        assert!(dir.path().join(name).is_file(), "{name}");
    }
}

#[test]
fn a_missing_scene_is_one_clear_line_and_exit_1() {
    let dir = tempfile::tempdir().unwrap();
    let out = icefall()
        .args(["report", "no/such/scene.dae", "--quick", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert!(
        stderr.starts_with("error: ") && stderr.contains("no/such/scene.dae"),
        "{stderr}"
    );
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
}

#[test]
fn out_is_required() {
    let out = icefall().args(["report", "--quick"]).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn a_scene_without_a_camera_is_rendered_with_the_default_one() {
    // The synthetic cube has no camera and no lights: the report renders it as `icefall render`
    // does, with a default camera and studio light.
    let dir = tempfile::tempdir().unwrap();
    let out = icefall()
        .args(["report", "--quick", "--out"])
        .arg(dir.path())
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let stdout = String::from_utf8(out.stdout).unwrap();
    assert!(!stdout.contains("left out"), "{stdout}");
    let csv = std::fs::read_to_string(dir.path().join("report.csv")).unwrap();
    assert!(csv.lines().any(|l| l.starts_with("render,")), "{csv}");
}
