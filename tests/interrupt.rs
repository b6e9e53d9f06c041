//! Ctrl-C during a run, or SIGTERM (what a scheduler sends on a time limit): the process exits with
//! 130, keeps what it finished and leaves no `*.partial-*` temporaries behind.

use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

#[test]
fn ctrl_c_removes_unfinished_files_and_exits_130() {
    interrupt_while_writing("-INT");
}

#[test]
fn sigterm_removes_unfinished_files_and_exits_130() {
    interrupt_while_writing("-TERM");
}

fn interrupt_while_writing(signal: &str) {
    let dir = tempfile::tempdir().unwrap();
    let trajectory = dir.path().join("trajectory.csv");
    // A long streamed trajectory (written through one temporary file for the whole run).
    let mut child = Command::new(env!("CARGO_BIN_EXE_icefall"))
        .args([
            "sim",
            "tests/fixtures/blender/cube12_origin_com.dae",
            "--no-render",
            "-q",
        ])
        .args(["--frames", "100000000", "--trajectory"])
        .arg(&trajectory)
        .arg("--out")
        .arg(dir.path())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the temporary exists, i.e. the run is writing.
    let started = Instant::now();
    let partial = || {
        std::fs::read_dir(dir.path())
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .filter(|n| n.contains(".partial-"))
            .collect::<Vec<_>>()
    };
    while partial().is_empty() {
        assert!(
            started.elapsed() < Duration::from_secs(60),
            "the run never started writing"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the run ended before it was interrupted"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
    let status = Command::new("kill")
        .args([signal, &child.id().to_string()])
        .status()
        .unwrap();
    assert!(status.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(130),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stderr).contains("interrupted"));
    assert_eq!(partial(), Vec::<String>::new());
    assert!(
        !trajectory.exists(),
        "an unfinished trajectory must not look whole"
    );
}
