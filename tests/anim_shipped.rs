//! The scenes shipped in the binary: usable by name from a folder that has no such file, and
//! listed by `icefall scenes`.

mod cli_support;

use cli_support::icefall;

#[test]
fn a_shipped_scene_is_used_by_name_from_any_folder() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, stdout, stderr) = icefall(
        dir.path(),
        &["sim", "cube_cracked.dae", "--frames", "2", "--no-render"],
    );
    assert!(ok, "{stderr}");
    assert!(
        stderr.contains("using the shipped scene cube_cracked.dae"),
        "{stderr}"
    );
    // The shipped scene has 30 pieces; outputs go under anim/cube_cracked/.
    assert!(stdout.contains("30 pieces"), "{stdout}");
    assert!(dir.path().join("anim/cube_cracked/trajectory.csv").is_file());

    let (ok, _, stderr) = icefall(dir.path(), &["sim", "no_such_scene.dae", "--no-render"]);
    assert!(!ok);
    assert!(
        stderr.contains("no_such_scene.dae: no such file") && stderr.contains("cube_cracked"),
        "{stderr}"
    );
}

#[test]
fn scenes_lists_the_shipped_scenes() {
    let dir = tempfile::tempdir().unwrap();
    let (ok, stdout, _) = icefall(dir.path(), &["scenes"]);
    assert!(ok);
    assert!(
        stdout.lines().next().unwrap().starts_with("cube_cracked.dae"),
        "{stdout}"
    );
}
