//! Running the built `icefall` binary from a test.
#![allow(dead_code)]

use std::path::Path;
use std::process::Command;

/// Runs `icefall ARGS` in `cwd`: (exit status success, stdout, stderr).
pub fn icefall(cwd: &Path, args: &[&str]) -> (bool, String, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_icefall"))
        .current_dir(cwd)
        .args(args)
        .output()
        .expect("run icefall");
    (
        o.status.success(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}
