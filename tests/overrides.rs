//! Material overrides: valid files replace material kinds, every mistake is one located message.

use glam::DMat4;
use icefall::scene::overrides::{apply_file, apply_str, beside};
use icefall::scene::*;

fn scene() -> Scene {
    let m = |id: &str, name: &str, rgb: [f64; 3], ior| Material {
        id: id.into(),
        name: name.into(),
        kind: MaterialKind::Lambert { reflectance: rgb },
        ior,
    };
    Scene {
        file: "cube.dae".into(),
        up_axis: "Z_UP".into(),
        meter: 1.0,
        geometries: vec![],
        nodes: vec![Node {
            name: "n".into(),
            id: "n".into(),
            parent: None,
            local: DMat4::IDENTITY,
            world: DMat4::IDENTITY,
            instance: None,
        }],
        materials: vec![
            m("ice-material", "ice", [0.95, 0.97, 1.0], Some(1.31)),
            m("red-material", "red", [0.63, 0.065, 0.05], Some(1.5)),
            m("white-material", "white", [0.73, 0.73, 0.73], None),
        ],
        lights: vec![],
        camera: None,
        warnings: Vec::new(),
    }
}

/// The one-line message for an override text applied to the sample scene.
fn error(text: &str) -> String {
    let mut s = scene();
    let before = s.clone();
    let e = apply_str(&mut s, text, "cube.materials.toml").expect_err("should be rejected");
    assert_eq!(s, before, "a rejected file changes nothing");
    let msg = e.to_string();
    assert!(!msg.contains('\n'), "one line: {msg}");
    msg
}

fn kind_after(text: &str, material: usize) -> MaterialKind {
    let mut s = scene();
    apply_str(&mut s, text, "cube.materials.toml").unwrap();
    s.materials[material].kind
}

#[test]
fn the_issue_example_makes_ice_rough_glass() {
    let text = r#"
[ice]                      # a <material> name or id from the scene
kind = "rough-glass"       # lambert | mirror | glass | rough-glass | conductor | emitter
ior = 1.31
alpha = 0.15               # rough-glass / conductor roughness (Beckmann alpha)
distribution = "beckmann"  # or "ggx"
color = [1.0, 1.0, 1.0]    # reflectance / transmittance tint; radiance for emitter
"#;
    let mut s = scene();
    apply_str(&mut s, text, "x.toml").unwrap();
    let ice = &s.materials[0];
    assert_eq!(
        ice.kind,
        MaterialKind::RoughGlass {
            tint: [1.0; 3],
            ior: 1.31,
            alpha: 0.15,
            distribution: Distribution::Beckmann
        }
    );
    assert_eq!(
        (ice.id.as_str(), ice.name.as_str(), ice.ior),
        ("ice-material", "ice", Some(1.31))
    );
    // The others are untouched.
    assert_eq!(s.materials[1..], scene().materials[1..]);
}

#[test]
fn defaults_come_from_the_file() {
    // Colour from the exported diffuse, IOR from <index_of_refraction>, Beckmann by default.
    assert_eq!(
        kind_after("[ice]\nkind = \"rough-glass\"\nalpha = 0.1\n", 0),
        MaterialKind::RoughGlass {
            tint: [0.95, 0.97, 1.0],
            ior: 1.31,
            alpha: 0.1,
            distribution: Distribution::Beckmann
        }
    );
    // No IOR in the file: 1.5.
    assert_eq!(
        kind_after("[white]\nkind = \"glass\"\n", 2),
        MaterialKind::Glass {
            tint: [0.73; 3],
            ior: 1.5
        }
    );
    assert_eq!(
        kind_after("[red]\nkind = \"mirror\"\n", 1),
        MaterialKind::Mirror {
            reflectance: [0.63, 0.065, 0.05]
        }
    );
}

#[test]
fn every_kind_can_be_set() {
    let text = r#"
["ice-material"]   # by id
kind = "glass"
ior = 1.33
[red]
kind = "conductor"
eta = [0.2, 0.9, 1.1]
k = [3.9, 2.4, 1.6]
alpha = 0.05
distribution = "ggx"
[white]
kind = "emitter"
color = [12, 10, 8]
"#;
    let mut s = scene();
    apply_str(&mut s, text, "x.toml").unwrap();
    assert_eq!(
        s.materials[0].kind,
        MaterialKind::Glass {
            tint: [0.95, 0.97, 1.0],
            ior: 1.33
        }
    );
    assert_eq!(
        s.materials[1].kind,
        MaterialKind::Conductor {
            eta: [0.2, 0.9, 1.1],
            k: [3.9, 2.4, 1.6],
            alpha: 0.05,
            distribution: Distribution::Ggx
        }
    );
    assert_eq!(
        s.materials[2].kind,
        MaterialKind::Emitter {
            radiance: [12.0, 10.0, 8.0]
        }
    );
    assert_eq!(
        kind_after("[white]\nkind = \"lambert\"\ncolor = [0, 0.5, 1]\n", 2),
        MaterialKind::Lambert {
            reflectance: [0.0, 0.5, 1.0]
        }
    );
}

#[test]
fn an_empty_file_changes_nothing() {
    let mut s = scene();
    apply_str(&mut s, "# nothing yet\n", "x.toml").unwrap();
    assert_eq!(s, scene());
}

#[test]
fn unknown_material_lists_the_names() {
    assert_eq!(
        error("[ice]\nkind = \"glass\"\n\n[glas]\nkind = \"glass\"\n"),
        "cube.materials.toml:4:2: [glas]: no material named `glas` in the scene (available: ice, red, white)"
    );
}

#[test]
fn unknown_key_and_kind() {
    assert_eq!(
        error("[ice]\nkind = \"rough-glass\"\nalpha = 0.1\nroughness = 3\n"),
        "cube.materials.toml:4:1: [ice] roughness: unknown field `roughness`, expected one of `kind`, `ior`, `alpha`, `distribution`, `color`, `eta`, `k`"
    );
    assert_eq!(
        error("[ice]\nkind = \"ice\"\n"),
        "cube.materials.toml:2:8: [ice] kind: unknown kind `ice` (expected one of lambert, mirror, glass, rough-glass, conductor, emitter)"
    );
    assert_eq!(
        error("[ice]\nkind = \"rough-glass\"\nalpha = 0.1\ndistribution = \"phong\"\n"),
        "cube.materials.toml:4:16: [ice] distribution: unknown distribution `phong` (expected beckmann or ggx)"
    );
    assert_eq!(
        error("[ice]\nior = 1.3\n"),
        "cube.materials.toml:1:1: [ice]: missing field `kind`"
    );
}

#[test]
fn keys_that_do_not_fit_the_kind() {
    assert_eq!(
        error("[ice]\nkind = \"glass\"\nalpha = 0.1\n"),
        "cube.materials.toml:3:9: [ice] alpha: does not apply to kind `glass` (it takes: color, ior)"
    );
    assert_eq!(
        error("[ice]\nkind = \"rough-glass\"\n"),
        "cube.materials.toml:2:8: [ice] alpha: kind `rough-glass` needs `alpha`"
    );
    assert_eq!(
        error("[red]\nkind = \"conductor\"\nalpha = 0.1\nk = [1, 1, 1]\n"),
        "cube.materials.toml:2:8: [red] eta: kind `conductor` needs `eta`"
    );
    assert_eq!(
        error("[red]\nkind = \"emitter\"\n"),
        "cube.materials.toml:2:8: [red] color: kind `emitter` needs `color`"
    );
}

#[test]
fn bad_values() {
    let rough = |extra: &str| error(&format!("[ice]\nkind = \"rough-glass\"\nalpha = 0.1\n{extra}\n"));
    assert_eq!(
        rough("ior = 0"),
        "cube.materials.toml:4:7: [ice] ior: must be greater than 0 and at most 10 (got 0)"
    );
    assert_eq!(
        rough("ior = -1.31"),
        "cube.materials.toml:4:7: [ice] ior: must be greater than 0 and at most 10 (got -1.31)"
    );
    assert_eq!(
        rough("ior = 131"),
        "cube.materials.toml:4:7: [ice] ior: must be greater than 0 and at most 10 (got 131)"
    );
    assert_eq!(
        rough("ior = nan"),
        "cube.materials.toml:4:7: [ice] ior: must be greater than 0 and at most 10 (got NaN)"
    );
    assert_eq!(
        rough("ior = \"1.31\""),
        "cube.materials.toml:4:7: [ice] ior: invalid type: string \"1.31\", expected f64"
    );
    assert_eq!(
        error("[ice]\nkind = \"rough-glass\"\nalpha = 0\n"),
        "cube.materials.toml:3:9: [ice] alpha: must be greater than 0 and at most 1 (got 0)"
    );
    assert_eq!(
        error("[ice]\nkind = \"rough-glass\"\nalpha = 1.5\n"),
        "cube.materials.toml:3:9: [ice] alpha: must be greater than 0 and at most 1 (got 1.5)"
    );
    assert_eq!(
        rough("color = [1, -0.1, 1]"),
        "cube.materials.toml:4:9: [ice] color: channel 1 must be between 0 and 1 (got -0.1)"
    );
    assert_eq!(
        rough("color = [1, 1, inf]"),
        "cube.materials.toml:4:9: [ice] color: channel 2 must be between 0 and 1 (got inf)"
    );
    assert_eq!(
        rough("color = [1, 1]"),
        "cube.materials.toml:4:9: [ice] color: invalid length 2, expected an array of length 3"
    );
    assert_eq!(
        error("[white]\nkind = \"emitter\"\ncolor = [1, nan, 1]\n"),
        "cube.materials.toml:3:9: [white] color: channel 1 must be finite and not negative (got NaN)"
    );
    assert_eq!(
        error("[red]\nkind = \"conductor\"\nalpha = 0.1\neta = [0, 1, 1]\nk = [1, 1, 1]\n"),
        "cube.materials.toml:4:7: [red] eta: must be greater than 0 (got 0 in channel 0)"
    );
}

#[test]
fn broken_toml_is_located() {
    assert_eq!(
        error("[ice\nkind = 1"),
        "cube.materials.toml:1:5: TOML: invalid table header; expected `.`, `]`"
    );
    assert_eq!(
        error("ice = 3\n"),
        "cube.materials.toml:1:7: ice: invalid type: integer `3`, expected a table of material settings"
    );
    assert_eq!(
        error("[ice]\nkind = \"glass\"\n[ice]\nkind = \"glass\"\n"),
        "cube.materials.toml:3:1: [ice]: invalid table header; duplicate key `ice` in document root"
    );
}

#[test]
fn one_material_named_twice() {
    assert_eq!(
        error("[ice]\nkind = \"glass\"\n[\"ice-material\"]\nkind = \"mirror\"\n"),
        "cube.materials.toml:3:2: [ice-material]: material `ice` is already overridden by [ice]"
    );
}

#[test]
fn files_are_read_from_disk_and_found_beside_the_scene() {
    assert_eq!(
        beside(std::path::Path::new("fractures/cube_cracked.dae")),
        std::path::Path::new("fractures/cube_cracked.materials.toml")
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.materials.toml");
    std::fs::write(&path, "[ice]\nkind = \"mirror\"\n").unwrap();
    let mut s = scene();
    apply_file(&mut s, &path).unwrap();
    assert!(matches!(s.materials[0].kind, MaterialKind::Mirror { .. }));
    let missing = dir.path().join("none.toml");
    let e = apply_file(&mut s, &missing).unwrap_err().to_string();
    assert!(
        e.starts_with(&format!("{}: materials file: ", missing.display())),
        "{e}"
    );
}

#[test]
fn the_shipped_override_is_valid() {
    let text = include_str!("../fractures/cube_cracked.materials.toml");
    let mut s = scene();
    apply_str(&mut s, text, "cube_cracked.materials.toml").unwrap();
    let MaterialKind::RoughGlass {
        ior,
        alpha,
        distribution,
        ..
    } = s.materials[0].kind
    else {
        panic!("ice is not rough glass: {:?}", s.materials[0].kind)
    };
    assert_eq!((ior, distribution), (1.31, Distribution::Beckmann));
    assert!((0.05..=0.2).contains(&alpha));
}

#[test]
fn load_reads_the_file_beside_the_scene_unless_told_otherwise() {
    // A Blender export (glass comes out as lambert) with an override file beside it.
    let dir = tempfile::tempdir().unwrap();
    let fixture =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/blender/cornell_ice.dae");
    let shipped = dir.path().join("cornell_ice.dae");
    std::fs::copy(&fixture, &shipped).unwrap();
    std::fs::write(
        dir.path().join("cornell_ice.materials.toml"),
        "[ice]\nkind = \"rough-glass\"\nior = 1.31\nalpha = 0.1\n",
    )
    .unwrap();
    let ice = |s: &Scene| s.materials.iter().find(|m| m.name == "ice").unwrap().kind;
    // Beside: rough glass. Without any override the export says lambert.
    assert!(matches!(
        ice(&load(&shipped, None).unwrap()),
        MaterialKind::RoughGlass { .. }
    ));
    assert!(matches!(
        ice(&collada_read::read_file(&shipped).unwrap()),
        MaterialKind::Lambert { .. }
    ));
    // --materials wins over the file beside the scene.
    let other = dir.path().join("mirror.toml");
    std::fs::write(&other, "[ice]\nkind = \"mirror\"\n").unwrap();
    assert!(matches!(
        ice(&load(&shipped, Some(&other)).unwrap()),
        MaterialKind::Mirror { .. }
    ));
    // A wrong override is an error of the load, located in the TOML file.
    std::fs::write(&other, "[ice]\nkind = \"mirror\"\n[snow]\nkind = \"glass\"\n").unwrap();
    let e = load(&shipped, Some(&other)).unwrap_err().to_string();
    assert_eq!(
        e,
        format!(
            "{}:3:2: [snow]: no material named `snow` in the scene (available: green, ice, red, white)",
            other.display()
        )
    );
}
