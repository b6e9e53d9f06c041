//! Bubble scattering: the statistics of the clouds, bubbles inside their pieces and clear of every
//! surface, determinism by seed, saturation reporting, bad arguments.

mod ice_support;

use glam::{DMat4, DVec3};
use ice_support::ice_node_scene;
use icefall::ice::IceError;
use icefall::ice::bubbles::{
    AIR, BubbleOptions, Cloud, CloudMean, RadiusRange, add_bubbles, closed_mesh_nodes,
};
use icefall::ice::fracture::fracture_node;
use icefall::ice::point_in_mesh::Solid;
use icefall::scene::box_mesh;
use icefall::scene::{MaterialKind, Scene, Shape};

/// A scene with one closed box node from `lo` to `hi`, placed by `world`.
fn box_scene(lo: DVec3, hi: DVec3, world: DMat4) -> Scene {
    ice_node_scene("Cube", box_mesh(lo, hi), world)
}

/// World centre and radius of every bubble node, with its parent.
fn bubbles(scene: &Scene) -> Vec<(DVec3, f64, usize)> {
    (0..scene.nodes.len())
        .filter_map(|i| {
            let (centre, radius) = scene.world_sphere(i)?;
            Some((
                centre,
                radius,
                scene.nodes[i].parent.expect("a bubble has a parent piece"),
            ))
        })
        .collect()
}

fn mean_and_sd(xs: &[f64]) -> (f64, f64) {
    let n = xs.len() as f64;
    let mean = xs.iter().sum::<f64>() / n;
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt())
}

#[test]
fn centres_and_radii_follow_the_requested_distributions() {
    // A 2 m box and a cloud of σ = 0.1 m well inside it (10 σ to every face): truncation by the
    // box is negligible, so the sample must match N(mean, σ² I).
    let mut scene = box_scene(DVec3::splat(-1.0), DVec3::splat(1.0), DMat4::IDENTITY);
    let mean = DVec3::new(0.1, -0.2, 0.05);
    let (n, sigma) = (4000, 0.1);
    let radius = RadiusRange {
        min: 0.001,
        max: 0.003,
    };
    let options = BubbleOptions {
        clouds: vec![Cloud {
            count: n,
            mean: CloudMean::Point(mean),
            sigma,
        }],
        radius,
        seed: 11,
        no_overlap: false,
        attempts: 100,
    };
    let report = add_bubbles(&mut scene, &[0], &options).unwrap();
    assert_eq!((report[0].requested, report[0].kept), (n, n));
    let b = bubbles(&scene);
    assert_eq!(b.len(), n);
    for axis in 0..3 {
        let xs: Vec<f64> = b.iter().map(|(c, _, _)| c[axis]).collect();
        let (m, sd) = mean_and_sd(&xs);
        // Bounds: 4 standard errors (σ/√n for the mean, ≈ σ/√(2n) for the standard deviation).
        let n = n as f64;
        assert!(
            (m - mean[axis]).abs() < 4.0 * sigma / n.sqrt(),
            "axis {axis}: mean {m}"
        );
        assert!(
            (sd - sigma).abs() < 4.0 * sigma / (2.0 * n).sqrt(),
            "axis {axis}: sd {sd}"
        );
    }
    // Radii: normal(mean (min+max)/2, sd (max−min)/4) truncated at ±2 sd; the truncated normal's
    // standard deviation is sd·√(1 − 4φ(2)/(2Φ(2) − 1)) = 0.87962 sd.
    let rs: Vec<f64> = b.iter().map(|(_, r, _)| *r).collect();
    assert!(rs.iter().all(|r| (radius.min..=radius.max).contains(r)));
    let (m, sd) = mean_and_sd(&rs);
    let expected_sd = 0.87962 * radius.sigma();
    assert!(
        (m - radius.mean()).abs() < 4.0 * expected_sd / (n as f64).sqrt(),
        "radius mean {m}"
    );
    assert!(
        (sd / expected_sd - 1.0).abs() < 0.05,
        "radius sd {sd} vs {expected_sd}"
    );
}

#[test]
fn a_dense_core_and_a_sparse_spread_overlay() {
    let mut scene = box_scene(
        DVec3::splat(-1.0),
        DVec3::splat(1.0),
        DMat4::from_translation(DVec3::new(5.0, 0.0, 0.0)),
    );
    let options = BubbleOptions {
        clouds: vec![
            Cloud {
                count: 1000,
                mean: CloudMean::CentreOfMass,
                sigma: 0.05,
            },
            Cloud {
                count: 1000,
                mean: CloudMean::CentreOfMass,
                sigma: 0.2,
            },
        ],
        radius: RadiusRange {
            min: 0.002,
            max: 0.002,
        },
        seed: 3,
        no_overlap: false,
        attempts: 100,
    };
    add_bubbles(&mut scene, &[0], &options).unwrap();
    let b = bubbles(&scene);
    // Bubbles are added cloud by cloud: the first 1000 are the core, centred on (5, 0, 0).
    for (range, sigma) in [(0..1000, 0.05), (1000..2000, 0.2)] {
        let d2: Vec<f64> = b[range]
            .iter()
            .map(|(c, _, _)| (*c - DVec3::new(5.0, 0.0, 0.0)).length_squared())
            .collect();
        // E|x − μ|² = 3σ² for an isotropic normal; its standard error is σ²·√(6/n).
        let mean_d2 = d2.iter().sum::<f64>() / d2.len() as f64;
        let se = sigma * sigma * (6.0f64 / 1000.0).sqrt();
        assert!(
            (mean_d2 - 3.0 * sigma * sigma).abs() < 4.0 * se,
            "σ {sigma}: {mean_d2}"
        );
    }
}

fn fractured_cube() -> Scene {
    let world = DMat4::from_translation(DVec3::new(0.3, -0.1, 1.0)) * DMat4::from_rotation_z(0.4);
    let scene = box_scene(DVec3::splat(-0.05), DVec3::splat(0.05), world);
    fracture_node(&scene, 0, 8, 7).unwrap()
}

fn core_and_spread(seed: u64) -> BubbleOptions {
    BubbleOptions {
        clouds: vec![
            Cloud {
                count: 300,
                mean: CloudMean::CentreOfMass,
                sigma: 0.01,
            },
            Cloud {
                count: 200,
                mean: CloudMean::CentreOfMass,
                sigma: 0.04,
            },
        ],
        radius: RadiusRange {
            min: 0.0005,
            max: 0.002,
        },
        seed,
        no_overlap: true,
        attempts: 100,
    }
}

#[test]
fn every_bubble_is_inside_its_piece_clear_of_its_faces_and_of_other_bubbles() {
    let mut scene = fractured_cube();
    let pieces = closed_mesh_nodes(&scene);
    assert_eq!(pieces.len(), 8);
    let report = add_bubbles(&mut scene, &pieces, &core_and_spread(5)).unwrap();
    let b = bubbles(&scene);
    assert_eq!(b.len(), report.iter().map(|r| r.kept).sum::<usize>());
    assert!(b.len() > 400, "kept only {}", b.len());
    let solids: Vec<Option<Solid>> = (0..scene.nodes.len())
        .map(|i| {
            let inst = scene.nodes[i].instance.as_ref()?;
            match &scene.geometries[inst.geometry].shape {
                Shape::Mesh(m) => Some(Solid::new(m, &scene.nodes[i].world)),
                Shape::Sphere { .. } => None,
            }
        })
        .collect();
    for (k, &(c, r, parent)) in b.iter().enumerate() {
        assert!(pieces.contains(&parent));
        let solid = solids[parent].as_ref().unwrap();
        assert!(solid.contains(c), "bubble {k} is not inside its parent");
        assert!(
            solid.distance_to_surface(c) >= r,
            "bubble {k} pokes out of its piece"
        );
        for other in &pieces {
            if *other != parent {
                assert!(
                    !solids[*other].as_ref().unwrap().contains(c),
                    "bubble {k} is inside two pieces"
                );
            }
        }
        for &(c2, r2, _) in &b[k + 1..] {
            assert!(c.distance(c2) >= r + r2, "bubble {k} overlaps another");
        }
    }
    // Each bubble node's world is its parent's world times its local transform.
    for n in scene.nodes.iter().filter(|n| n.name.starts_with("bubble.")) {
        let p = &scene.nodes[n.parent.unwrap()];
        assert!(
            (p.world * n.local - n.world)
                .abs()
                .to_cols_array()
                .iter()
                .all(|&e| e < 1e-12)
        );
    }
    // Exactly one air material, glass of IOR 1.0, bound to every bubble.
    let air: Vec<usize> = (0..scene.materials.len())
        .filter(|&i| scene.materials[i].id == AIR)
        .collect();
    assert_eq!(air.len(), 1);
    assert!(matches!(scene.materials[air[0]].kind, MaterialKind::Glass { ior, .. } if ior == 1.0));
    // A second pass keeps away from the first pass's bubbles and reuses the material.
    let before = b.len();
    add_bubbles(&mut scene, &pieces, &core_and_spread(6)).unwrap();
    let b = bubbles(&scene);
    assert!(b.len() > before);
    for (k, &(c, r, _)) in b.iter().enumerate().skip(before) {
        for &(c2, r2, _) in &b[..before] {
            assert!(
                c.distance(c2) >= r + r2,
                "second-pass bubble {k} overlaps the first pass"
            );
        }
    }
    assert_eq!(scene.materials.iter().filter(|m| m.id == AIR).count(), 1);
}

#[test]
fn the_same_seed_gives_the_same_bubbles() {
    let run = |seed| {
        let mut s = fractured_cube();
        let pieces = closed_mesh_nodes(&s);
        add_bubbles(&mut s, &pieces, &core_and_spread(seed)).unwrap();
        s
    };
    assert_eq!(run(9), run(9));
    assert_ne!(bubbles(&run(9)), bubbles(&run(10)));
}

#[test]
fn a_full_volume_reports_how_many_were_kept() {
    // 1 cm cube, bubbles of 2 mm radius that may not overlap: only a handful fit.
    let mut scene = box_scene(DVec3::splat(-0.005), DVec3::splat(0.005), DMat4::IDENTITY);
    let options = BubbleOptions {
        clouds: vec![Cloud {
            count: 200,
            mean: CloudMean::CentreOfMass,
            sigma: 0.003,
        }],
        radius: RadiusRange {
            min: 0.002,
            max: 0.002,
        },
        seed: 1,
        no_overlap: true,
        attempts: 50,
    };
    let report = add_bubbles(&mut scene, &[0], &options).unwrap();
    // Centres must lie in the inner 2 mm cube, 4 mm apart: at most 8 (its corners) fit.
    assert!(report[0].kept >= 1 && report[0].kept <= 8, "{report:?}");
    assert_eq!(bubbles(&scene).len(), report[0].kept);
}

#[test]
fn bad_radii_and_open_meshes_are_refused() {
    let scene = box_scene(DVec3::ZERO, DVec3::ONE, DMat4::IDENTITY);
    let cloud = Cloud {
        count: 10,
        mean: CloudMean::CentreOfMass,
        sigma: 0.1,
    };
    for (min, max) in [(-0.1, 0.2), (0.3, 0.2), (0.0, 0.1)] {
        let options = BubbleOptions {
            clouds: vec![cloud],
            radius: RadiusRange { min, max },
            seed: 1,
            no_overlap: false,
            attempts: 10,
        };
        let err = add_bubbles(&mut scene.clone(), &[0], &options).unwrap_err();
        assert!(matches!(err, IceError::BadArgument(_)), "{min}..{max}: {err}");
    }
    let mut open = scene.clone();
    let Shape::Mesh(m) = &mut open.geometries[0].shape else {
        unreachable!()
    };
    m.triangles.pop();
    m.triangle_group.pop();
    let options = BubbleOptions {
        clouds: vec![cloud],
        radius: RadiusRange { min: 0.01, max: 0.02 },
        seed: 1,
        no_overlap: false,
        attempts: 10,
    };
    let err = add_bubbles(&mut open, &[0], &options).unwrap_err();
    assert!(err.to_string().contains("not closed"), "{err}");
}
