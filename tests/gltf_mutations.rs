//! Property test: real Blender 5.2 GLB files, mutated (bytes flipped or overwritten with NaN and
//! huge numbers anywhere, truncation, numbers in the JSON replaced by negative, huge, fractional
//! or out-of-range values, objects removed), never make the glTF reader panic. Each result is a
//! scene whose indices all point where they should, or one error line naming a JSON pointer or
//! a GLB chunk.
//!
//! 10,000 cases in the normal suite (a few seconds in release); for a longer run:
//! `PROPTEST_CASES=1000000 cargo test --release --test gltf_mutations`.

mod gltf_support;

use icefall::scene::{Scene, Shape, gltf_read};
use proptest::prelude::*;
use serde_json::{Value, json};

const FIXTURES: [&[u8]; 2] = [
    include_bytes!("fixtures/blender5/cube12.glb"),
    include_bytes!("fixtures/blender5/cornell.glb"),
];

/// Values a JSON number is replaced by.
fn replacements() -> Vec<Value> {
    vec![
        json!(-1),
        json!(0),
        json!(1),
        json!(3),
        json!(4294967295u64),
        json!(4294967296u64),
        json!(18446744073709551615u64),
        json!(1e300),
        json!(-1e300),
        json!(0.5),
        json!(999),
        json!("x"),
        json!(null),
        json!([]),
    ]
}

#[derive(Debug, Clone)]
enum Mutation {
    FlipByte {
        at: usize,
        xor: u8,
    },
    Overwrite {
        at: usize,
        word: u32,
    },
    Truncate {
        at: usize,
    },
    /// Replace the n-th number of the JSON by replacement r.
    Number {
        n: usize,
        r: usize,
    },
    /// Remove the n-th object member of the JSON.
    Remove {
        n: usize,
    },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 1u8..=255).prop_map(|(at, xor)| Mutation::FlipByte { at, xor }),
        (
            any::<usize>(),
            prop::sample::select(vec![
                f32::NAN.to_bits(),
                f32::INFINITY.to_bits(),
                u32::MAX,
                0x7fff_ffff,
                0,
                1e30f32.to_bits()
            ])
        )
            .prop_map(|(at, word)| Mutation::Overwrite { at, word }),
        any::<usize>().prop_map(|at| Mutation::Truncate { at }),
        (any::<usize>(), any::<usize>()).prop_map(|(n, r)| Mutation::Number { n, r }),
        (any::<usize>(), any::<usize>()).prop_map(|(n, r)| Mutation::Number { n, r }),
        any::<usize>().prop_map(|n| Mutation::Remove { n }),
    ]
}

/// Replaces the `n`-th number of a JSON value (in a fixed order); `n` counts down as it goes.
fn replace_nth_number(v: &mut Value, n: &mut usize, with: &Value) -> bool {
    match v {
        Value::Number(_) if *n == 0 => {
            *v = with.clone();
            true
        }
        Value::Number(_) => {
            *n -= 1;
            false
        }
        Value::Array(a) => a.iter_mut().any(|x| replace_nth_number(x, n, with)),
        Value::Object(o) => o.values_mut().any(|x| replace_nth_number(x, n, with)),
        _ => false,
    }
}

fn count_numbers(v: &Value) -> usize {
    match v {
        Value::Number(_) => 1,
        Value::Array(a) => a.iter().map(count_numbers).sum(),
        Value::Object(o) => o.values().map(count_numbers).sum(),
        _ => 0,
    }
}

fn remove_nth_member(v: &mut Value, n: &mut usize) -> bool {
    match v {
        Value::Array(a) => a.iter_mut().any(|x| remove_nth_member(x, n)),
        Value::Object(o) => {
            let keys: Vec<String> = o.keys().cloned().collect();
            for k in keys {
                if *n == 0 {
                    o.remove(&k);
                    return true;
                }
                *n -= 1;
                if remove_nth_member(o.get_mut(&k).unwrap(), n) {
                    return true;
                }
            }
            false
        }
        _ => false,
    }
}

fn apply(bytes: Vec<u8>, m: &Mutation) -> Vec<u8> {
    let mut b = bytes;
    if b.is_empty() {
        return b;
    }
    match *m {
        Mutation::FlipByte { at, xor } => {
            let i = at % b.len();
            b[i] ^= xor;
            b
        }
        Mutation::Overwrite { at, word } => {
            // Mostly into the BIN chunk (where the floats and indices are), 4-byte aligned.
            let i = (at % b.len()) & !3;
            let end = (i + 4).min(b.len());
            b[i..end].copy_from_slice(&word.to_le_bytes()[..end - i]);
            b
        }
        Mutation::Truncate { at } => {
            b.truncate(at % b.len());
            b
        }
        Mutation::Number { n, r } => {
            let Some((mut json, bin)) = split_checked(&b) else {
                return b;
            };
            let total = count_numbers(&json);
            if total == 0 {
                return b;
            }
            let reps = replacements();
            replace_nth_number(&mut json, &mut (n % total), &reps[r % reps.len()]);
            gltf_support::join(&json, &bin)
        }
        Mutation::Remove { n } => {
            let Some((mut json, bin)) = split_checked(&b) else {
                return b;
            };
            let mut k = n % 400;
            remove_nth_member(&mut json, &mut k);
            gltf_support::join(&json, &bin)
        }
    }
}

/// The chunks, when the container is still whole enough to take apart.
fn split_checked(b: &[u8]) -> Option<(Value, Vec<u8>)> {
    if b.len() < 20 || !b.starts_with(b"glTF") {
        return None;
    }
    let json_len = u32::from_le_bytes(b[12..16].try_into().ok()?) as usize;
    let json: Value = serde_json::from_slice(b.get(20..20usize.checked_add(json_len)?)?).ok()?;
    let rest = &b[20 + json_len..];
    let bin = if rest.len() >= 8 {
        let len = u32::from_le_bytes(rest[..4].try_into().ok()?) as usize;
        rest.get(8..8usize.checked_add(len)?)?.to_vec()
    } else {
        Vec::new()
    };
    Some((json, bin))
}

fn check_consistent(scene: &Scene) {
    for n in &scene.nodes {
        assert!(n.world.is_finite() && n.local.is_finite(), "{}", n.name);
        if let Some(p) = n.parent {
            assert!(p < scene.nodes.len());
        }
        if let Some(i) = &n.instance {
            assert!(i.geometry < scene.geometries.len());
            assert!(i.materials.iter().flatten().all(|&m| m < scene.materials.len()));
        }
    }
    for g in &scene.geometries {
        if let Shape::Mesh(mesh) = &g.shape {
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
    }
    if let Some(c) = &scene.camera {
        assert!(c.world.is_finite() && c.xfov_deg > 0.0 && c.xfov_deg < 180.0 && c.aspect_ratio > 0.0);
    }
}

fn cases() -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000)
}

#[test]
fn the_fixtures_load() {
    for f in FIXTURES {
        gltf_read::parse_bytes(f, "fixture.glb", None).unwrap();
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: cases(), failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_glbs_load_or_fail_with_a_located_error(
        which in 0..FIXTURES.len(),
        mutations in prop::collection::vec(mutation(), 1..4),
    ) {
        let bytes = mutations.iter().fold(FIXTURES[which].to_vec(), apply);
        match gltf_read::parse_bytes(&bytes, "mutant.glb", None) {
            Ok(scene) => check_consistent(&scene),
            Err(err) => {
                let e = &err.element;
                prop_assert!(
                    e.starts_with('/') || e.starts_with("GLB") || e == "JSON",
                    "element {e:?} of {err}"
                );
                prop_assert!(!err.message.is_empty());
                prop_assert!(!err.to_string().contains('\n'), "{err}");
            }
        }
    }
}
