//! `icefall info` as a user runs it: JSON on good scenes, and on malformed ones exit code 1 with
//! exactly one line `error: FILE:LINE:COL: <element>: message`.

use std::path::{Path, PathBuf};
use std::process::Command;

fn fixture(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/fixtures/handwritten")
        .join(name)
}

fn icefall(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_icefall"))
        .args(args)
        .output()
        .unwrap()
}

#[test]
fn info_json_reports_nodes_lights_and_camera_in_world_space() {
    let path = fixture("maya_yup_cm.dae");
    let out = icefall(&["info", "--json", path.to_str().unwrap()]);
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["up_axis"], "Y_UP");
    assert_eq!(v["meter"], 0.01);
    let node = &v["nodes"][1];
    assert_eq!(node["name"], "pCube2");
    assert_eq!(node["kind"], "mesh");
    assert_eq!(node["triangles"], 12);
    assert_eq!(node["closed"], true);
    assert_eq!(node["material"], "lambert2");
    let lo: Vec<f64> = serde_json::from_value(node["bbox_min"].clone()).unwrap();
    let hi: Vec<f64> = serde_json::from_value(node["bbox_max"].clone()).unwrap();
    for (got, want) in lo.iter().chain(&hi).zip([1.9, -0.5, 0.0, 2.1, 0.5, 0.5]) {
        assert!((got - want).abs() < 1e-9, "{lo:?} {hi:?}");
    }
    assert_eq!(v["lights"][0]["kind"], "sun");
    assert_eq!(v["lights"][1]["kind"], "spot");
    assert_eq!(v["lights"][1]["power_w"], 2.0);
    let cam = &v["camera"];
    assert_eq!(cam["name"], "camera1");
    let pos: Vec<f64> = serde_json::from_value(cam["position"].clone()).unwrap();
    assert!((pos[1] + 5.0).abs() < 1e-12 && (pos[2] - 1.0).abs() < 1e-12);
    assert!((cam["xfov_deg"].as_f64().unwrap() - 54.4322).abs() < 1e-3);

    // Without a camera the field is null; the table form works too.
    let path = fixture("decomposed.dae");
    let out = icefall(&["info", "--json", path.to_str().unwrap()]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert!(v["camera"].is_null());
    let out = icefall(&["info", path.to_str().unwrap()]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("2 geometry nodes"));
}

/// Runs `info` on `contents` and checks the one-line located error; returns (line, col, rest).
fn one_line_error(dir: &Path, name: &str, contents: &[u8], json: bool) -> (u32, u32, String) {
    let path = dir.join(name);
    std::fs::write(&path, contents).unwrap();
    let p = path.to_str().unwrap();
    let args: Vec<&str> = if json {
        vec!["info", "--json", p]
    } else {
        vec!["info", p]
    };
    let out = icefall(&args);
    assert_eq!(out.status.code(), Some(1), "{name}");
    assert!(out.stdout.is_empty(), "{name}: nothing on stdout");
    let stderr = String::from_utf8(out.stderr).unwrap();
    assert_eq!(stderr.matches('\n').count(), 1, "{name}: one line: {stderr}");
    let rest = stderr
        .trim_end()
        .strip_prefix(&format!("error: {p}:"))
        .unwrap_or_else(|| panic!("{name}: {stderr}"));
    let mut parts = rest.splitn(3, ':');
    let line: u32 = parts
        .next()
        .unwrap()
        .parse()
        .unwrap_or_else(|_| panic!("{name}: {stderr}"));
    let col: u32 = parts
        .next()
        .unwrap()
        .parse()
        .unwrap_or_else(|_| panic!("{name}: {stderr}"));
    let message = parts.next().unwrap().to_string();
    assert!(message.starts_with(' ') && message.len() > 3, "{name}: {stderr}");
    (line, col, message)
}

#[test]
fn malformed_files_exit_1_with_one_located_line() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string(fixture("blender_matrix.dae")).unwrap();
    let cut = &good[..good.len() / 3];
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("empty.dae", Vec::new()),
        ("truncated.dae", cut.as_bytes().to_vec()),
        (
            "binary.dae",
            vec![0x89, b'P', b'N', b'G', 0x0d, 0x0a, 0x1a, 0x0a, 0, 0, 0xff],
        ),
        (
            "wrong_root.dae",
            b"<?xml version=\"1.0\"?>\n<html><body/></html>\n".to_vec(),
        ),
        (
            "dangling.dae",
            good.replacen("url=\"#ice_000-mesh\"", "url=\"#missing\"", 1)
                .into_bytes(),
        ),
        (
            "out_of_range.dae",
            good.replacen("<p>0 0 3 0", "<p>0 0 300 0", 1).into_bytes(),
        ),
        (
            "nan.dae",
            good.replacen("-0.5 -0.5 -0.5", "nan -0.5 -0.5", 1).into_bytes(),
        ),
        (
            "billion.dae",
            good.replacen("count=\"12\">", "count=\"1000000000\">", 1)
                .into_bytes(),
        ),
    ];
    for (name, contents) in &cases {
        for json in [false, true] {
            one_line_error(dir.path(), name, contents, json);
        }
    }
    let (line, col, message) = one_line_error(dir.path(), "dangling2.dae", cases[4].1.as_slice(), false);
    let expected_line = good[..good.find("url=\"#ice_000-mesh\"").unwrap()]
        .matches('\n')
        .count() as u32
        + 1;
    assert_eq!((line, col), (expected_line, 9));
    assert!(
        message.starts_with(" <instance_geometry>: url=\"#missing\""),
        "{message}"
    );
    let (line, col, message) = one_line_error(dir.path(), "empty2.dae", b"", false);
    assert_eq!((line, col), (1, 1));
    assert!(message.starts_with(" XML: "), "{message}");
}
