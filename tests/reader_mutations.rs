//! Property test: real-dialect fixtures, mutated (byte flips, truncation, deleted, duplicated or
//! swapped lines, numbers replaced by NaN/huge counts/garbage, stray markup inserted), never make
//! the reader panic. Each result is either a scene whose indices all point where they should, or
//! an error located at a line:column inside the file.
//!
//! 10,000 cases in the normal suite (about a second in release); for a longer run:
//! `PROPTEST_CASES=1000000 cargo test --release --test reader_mutations`.

use std::sync::OnceLock;

use icefall::scene::{LightKind, Scene, Shape, collada_read};
use proptest::prelude::*;

const FIXTURES: [&str; 7] = [
    include_str!("fixtures/handwritten/blender_matrix.dae"),
    include_str!("fixtures/handwritten/decomposed.dae"),
    include_str!("fixtures/handwritten/parented.dae"),
    include_str!("fixtures/handwritten/polylist_27x.dae"),
    include_str!("fixtures/handwritten/polygons_ngons.dae"),
    include_str!("fixtures/handwritten/maya_yup_cm.dae"),
    include_str!("fixtures/handwritten/cgl_course.dae"),
];

const NUMBER_REPLACEMENTS: [&str; 14] = [
    "NaN",
    "inf",
    "-inf",
    "1e309",
    "-1",
    "4294967296",
    "1000000000",
    "18446744073709551616",
    "abc",
    "",
    "0",
    "1e300",
    "-0",
    "3.5",
];

const INSERTIONS: [&str; 10] = [
    "<",
    "</node>",
    "<node>",
    "&",
    "<!--",
    "\"",
    "<instance_node url=\"#Scene\"/>",
    "<p>99999</p>",
    "<node id=\"x\"><instance_geometry url=\"#Cube-mesh\"/></node>",
    "\u{00e9}\u{51b0}",
];

#[derive(Debug, Clone)]
enum Mutation {
    FlipByte { at: usize, xor: u8 },
    Truncate { at: usize },
    DeleteLine { line: usize },
    DuplicateLine { line: usize },
    SwapLines { a: usize, b: usize },
    ReplaceNumber { which: usize, with: usize },
    Insert { at: usize, what: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let any_index = 0usize..1_000_000;
    prop_oneof![
        (any_index.clone(), 1u8..=255).prop_map(|(at, xor)| Mutation::FlipByte { at, xor }),
        any_index.clone().prop_map(|at| Mutation::Truncate { at }),
        any_index.clone().prop_map(|line| Mutation::DeleteLine { line }),
        any_index
            .clone()
            .prop_map(|line| Mutation::DuplicateLine { line }),
        (any_index.clone(), any_index.clone()).prop_map(|(a, b)| Mutation::SwapLines { a, b }),
        (any_index.clone(), 0..NUMBER_REPLACEMENTS.len())
            .prop_map(|(which, with)| Mutation::ReplaceNumber { which, with }),
        (any_index, 0..INSERTIONS.len()).prop_map(|(at, what)| Mutation::Insert { at, what }),
    ]
}

/// Byte ranges of the tokens of `text` that parse as numbers (inside element text or attributes).
fn number_spans(text: &[u8]) -> Vec<(usize, usize)> {
    let is_sep = |b: u8| b.is_ascii_whitespace() || b == b'<' || b == b'>' || b == b'"';
    let mut spans = Vec::new();
    let mut i = 0;
    while i < text.len() {
        if is_sep(text[i]) {
            i += 1;
            continue;
        }
        let start = i;
        while i < text.len() && !is_sep(text[i]) {
            i += 1;
        }
        let token = std::str::from_utf8(&text[start..i]).unwrap_or("x");
        if token.parse::<f64>().is_ok() {
            spans.push((start, i));
        }
    }
    spans
}

fn lines(bytes: &[u8]) -> Vec<Vec<u8>> {
    bytes
        .split_inclusive(|&b| b == b'\n')
        .map(<[u8]>::to_vec)
        .collect()
}

fn apply(mut bytes: Vec<u8>, m: &Mutation) -> Vec<u8> {
    let len = bytes.len().max(1);
    match *m {
        Mutation::FlipByte { at, xor } => {
            if !bytes.is_empty() {
                bytes[at % len] ^= xor;
            }
        }
        Mutation::Truncate { at } => bytes.truncate(at % len),
        Mutation::DeleteLine { line } | Mutation::DuplicateLine { line } => {
            let mut ls = lines(&bytes);
            if !ls.is_empty() {
                let k = line % ls.len();
                if matches!(m, Mutation::DeleteLine { .. }) {
                    ls.remove(k);
                } else {
                    let copy = ls[k].clone();
                    ls.insert(k, copy);
                }
            }
            bytes = ls.concat();
        }
        Mutation::SwapLines { a, b } => {
            let mut ls = lines(&bytes);
            if !ls.is_empty() {
                let n = ls.len();
                ls.swap(a % n, b % n);
            }
            bytes = ls.concat();
        }
        Mutation::ReplaceNumber { which, with } => {
            let spans = number_spans(&bytes);
            if !spans.is_empty() {
                let (s, e) = spans[which % spans.len()];
                bytes.splice(s..e, NUMBER_REPLACEMENTS[with].bytes());
            }
        }
        Mutation::Insert { at, what } => {
            let at = at % (bytes.len() + 1);
            bytes.splice(at..at, INSERTIONS[what].bytes());
        }
    }
    bytes
}

/// Every index in a loaded scene points into what it indexes, and every number is finite.
fn check_consistent(scene: &Scene) {
    for (i, node) in scene.nodes.iter().enumerate() {
        assert!(node.parent.is_none_or(|p| p < i), "parent after child");
        assert!(node.world.is_finite() && node.local.is_finite());
        if let Some(inst) = &node.instance {
            let geometry = &scene.geometries[inst.geometry];
            let groups = match &geometry.shape {
                Shape::Mesh(mesh) => mesh.groups.len(),
                Shape::Sphere { radius, .. } => {
                    assert!(radius.is_finite() && *radius > 0.0);
                    1
                }
            };
            assert_eq!(inst.materials.len(), groups);
            assert!(
                inst.materials
                    .iter()
                    .flatten()
                    .all(|&m| m < scene.materials.len())
            );
        }
    }
    for g in &scene.geometries {
        let meshes = match &g.shape {
            Shape::Mesh(m) => vec![m],
            Shape::Sphere { proxy, .. } => proxy.iter().collect(),
        };
        for mesh in meshes {
            assert!(mesh.positions.iter().all(|p| p.is_finite()));
            assert!(
                mesh.triangles
                    .iter()
                    .flatten()
                    .all(|&i| (i as usize) < mesh.positions.len())
            );
            assert_eq!(mesh.triangle_group.len(), mesh.triangles.len());
            assert!(
                mesh.triangle_group
                    .iter()
                    .all(|&g| (g as usize) < mesh.groups.len())
            );
        }
    }
    for l in &scene.lights {
        assert!(l.world.is_finite() && l.power_w.is_finite() && l.color.iter().all(|c| c.is_finite()));
        if let LightKind::Area { size_x, size_y, .. } = l.kind {
            assert!(size_x > 0.0 && size_y > 0.0 && (size_x * size_y).is_finite());
        }
    }
    if let Some(c) = &scene.camera {
        assert!(c.world.is_finite() && c.xfov_deg > 0.0 && c.xfov_deg < 180.0 && c.aspect_ratio > 0.0);
    }
}

fn base_bytes(which: usize) -> &'static [u8] {
    static CHECKED: OnceLock<()> = OnceLock::new();
    CHECKED.get_or_init(|| {
        for (i, f) in FIXTURES.iter().enumerate() {
            collada_read::parse_str(f, "fixture.dae")
                .unwrap_or_else(|e| panic!("fixture {i} must load: {e}"));
        }
    });
    FIXTURES[which].as_bytes()
}

/// 10,000 unless `PROPTEST_CASES` asks for more.
fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000)
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_fixtures_load_or_fail_with_a_located_error(
        which in 0..FIXTURES.len(),
        mutations in prop::collection::vec(mutation(), 1..4),
    ) {
        let bytes = mutations.iter().fold(base_bytes(which).to_vec(), apply);
        match collada_read::parse_bytes(&bytes, "mutant.dae") {
            Ok(scene) => check_consistent(&scene),
            Err(err) => {
                let (line, col) = err.pos.expect("every parse error is located");
                let lines = bytes.iter().filter(|&&b| b == b'\n').count() as u32 + 1;
                prop_assert!(line >= 1 && line <= lines && col >= 1, "{err} (file has {lines} lines)");
                prop_assert!(!err.element.is_empty() && !err.message.is_empty());
                prop_assert!(!err.to_string().contains('\n'), "{err}");
            }
        }
    }
}
