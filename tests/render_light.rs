//! Light transport against closed forms: furnaces (an emitting enclosure around diffuse and glass
//! objects) and the irradiance under known lights; plus determinism and sanity on a Cornell box.
//! Each statistical assertion uses the spread of the pixels themselves: every pixel is an
//! independent estimate of the same value, so the standard error of their mean is measured.

mod render_common;

use glam::{DMat4, DVec3};
use icefall::render::{Film, RenderSettings, Renderer};
use icefall::scene::{AreaShape, Light, LightKind, MaterialKind, Scene, Shape};
use render_common::{SceneBuilder, camera, cuboid, icosphere, mean_and_error};

const LE: [f64; 3] = [0.5, 1.0, 2.0];

fn settings(size: u32, spp: u32, max_depth: u32) -> RenderSettings {
    RenderSettings {
        width: size,
        height: size,
        spp,
        max_depth,
        clamp_indirect: None,
        seed: 7,
        threads: None,
        show_lamps: true,
        caustic_paths: 0.0,
        caustic_guide: true,
    }
}

fn render(scene: &Scene, s: &RenderSettings) -> Film {
    Renderer::new(scene).expect("renderer").render(s, &|_| {})
}

/// Asserts that every channel's pixel mean is within 5 standard errors (plus `bias`, relative, for
/// a known deterministic deviation) of `expected`, and that the standard error is below 1%.
fn assert_converges(film: &Film, expected: [f64; 3], bias: f64, what: &str) {
    for c in 0..3 {
        let values: Vec<f64> = film.pixels.iter().map(|p| p[c] as f64).collect();
        let (mean, err) = mean_and_error(&values);
        assert!(
            err < 0.01 * expected[c].max(1e-3),
            "{what}: channel {c} too noisy (stderr {err})"
        );
        let tol = 5.0 * err + bias * expected[c] + 1e-7;
        assert!(
            (mean - expected[c]).abs() <= tol,
            "{what}: channel {c} mean {mean} vs {} (±{tol})",
            expected[c]
        );
    }
    assert!(
        film.pixels.iter().flatten().all(|v| v.is_finite() && *v >= 0.0),
        "{what}: NaN or negative pixel"
    );
}

/// An enclosure 4 m wide emitting LE inwards, with the camera inside looking at the origin.
fn enclosure() -> SceneBuilder {
    let mut b = SceneBuilder::default();
    let wall = b.material(MaterialKind::Emitter { radiance: LE });
    b.node(
        Shape::Mesh(cuboid(DVec3::splat(-2.0), DVec3::splat(2.0), true)),
        DMat4::IDENTITY,
        wall,
        None,
    );
    b
}

fn looking_at_origin() -> icefall::scene::Camera {
    // The unit sphere at the origin subtends 33.7° (half angle) from here: it fills a 30° view.
    camera(DVec3::new(0.3, -1.8, 0.2), DVec3::ZERO, 30.0)
}

/// A convex diffuse object inside a uniformly emitting enclosure sees only the enclosure, so it
/// reflects exactly L = ρ·Le (light sampling of the emissive triangles, BSDF sampling and MIS
/// all have to agree for the sum to come out right).
#[test]
fn diffuse_furnace_converges_to_albedo_times_radiance() {
    let rho = [0.8, 0.5, 0.25];
    let expected = [rho[0] * LE[0], rho[1] * LE[1], rho[2] * LE[2]];
    for analytic in [true, false] {
        let mut b = enclosure();
        let grey = b.material(MaterialKind::Lambert { reflectance: rho });
        let shape = if analytic {
            Shape::Sphere {
                radius: 1.0,
                proxy: None,
            }
        } else {
            Shape::Mesh(icosphere(3))
        };
        b.node(shape, DMat4::from_rotation_z(0.4), grey, None);
        let scene = b.build(looking_at_origin());
        let film = render(&scene, &settings(16, 64, 16));
        assert_converges(
            &film,
            expected,
            0.0,
            if analytic {
                "diffuse sphere"
            } else {
                "diffuse icosphere"
            },
        );
        // With one vertex only, the object is black (it does not emit).
        let direct_only = render(&scene, &settings(8, 4, 1));
        assert!(direct_only.pixels.iter().flatten().all(|&v| v == 0.0));
    }
}

/// Smooth glass neither creates nor destroys energy: a glass ball (with an air bubble inside, the
/// bubble a child of the ball so its outside IOR is the glass's) in the furnace looks exactly
/// like the enclosure, Le, once the paths are long enough.
#[test]
fn glass_furnace_with_bubble_returns_the_enclosure_radiance() {
    let mut b = enclosure();
    let ice = b.material(MaterialKind::Glass {
        tint: [1.0; 3],
        ior: 1.31,
    });
    let air = b.material(MaterialKind::Glass {
        tint: [1.0; 3],
        ior: 1.0,
    });
    let ball = b.node(
        Shape::Sphere {
            radius: 1.0,
            proxy: None,
        },
        DMat4::IDENTITY,
        ice,
        None,
    );
    let offset = DMat4::from_translation(DVec3::new(0.1, 0.0, 0.2));
    b.node(
        Shape::Sphere {
            radius: 0.4,
            proxy: None,
        },
        offset,
        air,
        Some(ball),
    );
    let scene = b.build(looking_at_origin());
    let film = render(&scene, &settings(16, 32, 32));
    assert_converges(&film, LE, 0.0, "glass ball with bubble");
}

/// A diffuse floor lit by one light, seen straight below it, against the closed form
/// L = ρ/π · E: a disk of radiance Le and radius R at height h gives E = π Le R²/(R² + h²); a point
/// light of power P gives E = P/(4π h²); a spot pointing down the same inside its cone; a sun of
/// irradiance E gives E.
#[test]
fn diffuse_patch_under_known_lights_matches_closed_form_irradiance() {
    use std::f64::consts::PI;
    let (rho, h, radius, power) = (0.5, 1.0, 0.5, 30.0);
    let down = DMat4::from_translation(DVec3::new(0.0, 0.0, h)); // lights face their local −Z
    let disk_le = power / (PI * PI * radius * radius);
    let cases = [
        (
            LightKind::Area {
                shape: AreaShape::Disk,
                size_x: 2.0 * radius,
                size_y: 2.0 * radius,
            },
            disk_le * radius * radius / (radius * radius + h * h) * PI,
        ),
        (LightKind::Point, power / (4.0 * PI * h * h)),
        (
            LightKind::Spot {
                angle_deg: 60.0,
                blend: 0.2,
            },
            power / (4.0 * PI * h * h),
        ),
        (LightKind::Sun, power),
    ];
    for (kind, irradiance) in cases {
        let mut b = SceneBuilder::default();
        let floor = b.material(MaterialKind::Lambert {
            reflectance: [rho; 3],
        });
        let mut quad = cuboid(DVec3::new(-1.0, -1.0, -0.1), DVec3::new(1.0, 1.0, 0.0), false);
        quad.triangles
            .retain(|t| t.iter().all(|&i| quad.positions[i as usize].z == 0.0));
        quad.triangle_group.truncate(quad.triangles.len());
        b.node(Shape::Mesh(quad), DMat4::IDENTITY, floor, None);
        b.lights.push(Light {
            name: "light".into(),
            kind,
            color: [1.0; 3],
            power_w: power,
            world: down,
        });
        // A narrow view of the point under the light, from the side (not blocked by the light).
        let scene = b.build(camera(DVec3::new(0.0, -1.2, 0.5), DVec3::ZERO, 0.4));
        let film = render(&scene, &settings(8, 256, 2));
        let expected = rho / PI * irradiance;
        // The 0.4° view still spans about ±6 mm along the floor, over which E falls off by up to
        // 3·r²/(2h²) ≈ 2e-4 relative: the footprint bias allowed on top of the noise.
        assert_converges(&film, [expected; 3], 3e-4, &format!("{kind:?}"));
    }
}

fn cornell_ice(rough: bool) -> Scene {
    let path =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/fixtures/blender/cornell_ice.dae");
    let mut scene = icefall::scene::collada_read::read_file(&path).expect("fixture loads");
    for m in scene.materials.iter_mut().filter(|m| m.name == "ice") {
        m.kind = if rough {
            MaterialKind::RoughGlass {
                tint: [1.0; 3],
                ior: 1.31,
                alpha: 0.2,
                distribution: icefall::scene::Distribution::Beckmann,
            }
        } else {
            MaterialKind::Glass {
                tint: [1.0; 3],
                ior: 1.31,
            }
        };
    }
    scene
}

/// The film depends on the seed only, not on the thread count (1, 2, 3, and 7 for 6 tiles, with
/// the light tracer's caustics); it has no NaN or negative pixel;
/// a different seed gives a different (noisy) film.
#[test]
fn cornell_ice_is_deterministic_across_threads_and_finite() {
    for rough in [false, true] {
        let renderer = Renderer::new(&cornell_ice(rough)).unwrap();
        let s = RenderSettings {
            width: 48,
            height: 27,
            spp: 8,
            max_depth: 16,
            clamp_indirect: None,
            seed: 3,
            threads: Some(1),
            show_lamps: true,
            // 2 light paths per sample, 16 per pixel: 20,736, two of the light tracer's chunks.
            caustic_paths: 2.0,
            caustic_guide: true,
        };
        let one = renderer.render(&s, &|_| {});
        // 48×27 is 3×2 tiles of 16 pixels (the last row and column partial): 2 and an odd 3
        // threads split them unevenly, 7 is more threads than tiles.
        for threads in [2, 3, 7] {
            let other = renderer.render(
                &RenderSettings {
                    threads: Some(threads),
                    ..s
                },
                &|_| {},
            );
            assert_eq!(one, other, "{threads} threads changed the image");
        }
        assert!(one.pixels.iter().flatten().all(|v| v.is_finite() && *v >= 0.0));
        let mean: f32 = one.pixels.iter().flatten().sum::<f32>() / (3 * one.pixels.len()) as f32;
        assert!(mean > 0.05 && mean < 5.0, "implausible mean {mean}");
        let other = renderer.render(&RenderSettings { seed: 4, ..s }, &|_| {});
        assert_ne!(one, other);
    }
}

/// Per pixel of `w` × `h` renders (channels summed): the mean over `SEEDS` seeds and the variance
/// of one render, for the settings `caustic_paths` and `caustic_guide`.
fn pixel_stats(
    renderer: &Renderer,
    w: usize,
    h: usize,
    caustic_paths: f32,
    caustic_guide: bool,
) -> Vec<(f64, f64)> {
    const SEEDS: u64 = 4;
    let films: Vec<Film> = (0..SEEDS)
        .map(|seed| {
            let s = RenderSettings {
                width: w as u32,
                height: h as u32,
                spp: 64,
                max_depth: 16,
                clamp_indirect: None,
                seed: seed + 11,
                threads: None,
                show_lamps: true,
                caustic_paths,
                caustic_guide,
            };
            renderer.render(&s, &|_| {})
        })
        .collect();
    let n = SEEDS as f64;
    (0..w * h)
        .map(|i| {
            let v: Vec<f64> = films
                .iter()
                .map(|f| f.pixels[i].iter().map(|&c| f64::from(c)).sum())
                .collect();
            let mean = v.iter().sum::<f64>() / n;
            let var = v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1.0);
            (mean, var)
        })
        .collect()
}

/// Asserts that two techniques' 16×16 block means agree within 5 standard errors (over the
/// seeds' mean) plus 1 %.
fn assert_same_blocks(a: &[(f64, f64)], b: &[(f64, f64)], w: usize, h: usize, what: &str) {
    const BLOCK: usize = 16;
    let seeds = 4.0;
    for by in 0..h / BLOCK {
        for bx in 0..w / BLOCK {
            let block = |s: &[(f64, f64)]| {
                let (mut m, mut var) = (0.0, 0.0);
                for y in by * BLOCK..(by + 1) * BLOCK {
                    for x in bx * BLOCK..(bx + 1) * BLOCK {
                        m += s[y * w + x].0;
                        var += s[y * w + x].1;
                    }
                }
                let px = (BLOCK * BLOCK) as f64;
                // The block mean, and its standard error over the seeds' mean.
                (m / px, (var / (px * px * seeds)).sqrt())
            };
            let ((ma, ea), (mb, eb)) = (block(a), block(b));
            let tol = 5.0 * (ea * ea + eb * eb).sqrt() + 0.01 * ma;
            assert!(
                (ma - mb).abs() <= tol,
                "{what}: block ({bx}, {by}) {ma:.4} ± {ea:.4} against {mb:.4} ± {eb:.4}"
            );
        }
    }
}

/// The mean over pixels of one render's variance relative to the squared mean (+0.01).
fn relative_noise(s: &[(f64, f64)]) -> f64 {
    s.iter().map(|p| p.1 / (p.0 * p.0 + 0.01)).sum::<f64>() / s.len() as f64
}

/// Caustics by light tracing (`render::caustics`) take over the paths E D … D G⁺ L from the path
/// tracer: the image converges to the same values (16×16 block means, channels summed, within 5
/// standard errors measured over seeds plus 1 %), with less noise on the surfaces lit through
/// the ice (the floor under the cube and the walls around it), smooth and rough.
#[test]
fn light_traced_caustics_keep_the_image_and_lower_its_noise() {
    for rough in [false, true] {
        let renderer = Renderer::new(&cornell_ice(rough)).unwrap();
        let (w, h) = (64usize, 48usize);
        let (pt, lt) = (
            pixel_stats(&renderer, w, h, 0.0, false),
            pixel_stats(&renderer, w, h, 4.0 / 64.0, false),
        );
        assert_same_blocks(
            &pt,
            &lt,
            w,
            h,
            &format!("rough {rough}: path traced / with light tracing"),
        );
        let (noise_pt, noise_lt) = (relative_noise(&pt), relative_noise(&lt));
        eprintln!(
            "rough {rough}: relative variance per render: path traced {noise_pt:.4}, with light tracing {noise_lt:.4}"
        );
        assert!(
            noise_lt < 0.35 * noise_pt,
            "rough {rough}: light tracing did not lower the noise ({noise_lt} against {noise_pt})"
        );
    }
}

/// The caustic guide (`render::guide`) changes only how the path tracer samples directions at
/// diffuse points seen through the ice, so the image keeps its block means; the caustic seen
/// through the ice (the floor under the cube, the wall behind it) gets less noisy. The scene is
/// the Blender-written 8-piece cube of the equal-time measurement (tools/equal_time), resting on
/// the floor of a Cornell box, its cracks open.
#[test]
fn the_caustic_guide_keeps_the_image_and_lowers_the_noise_seen_through_the_ice() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tools/equal_time");
    for rough in [false, true] {
        let materials = dir.join(if rough { "rough.toml" } else { "glass.toml" });
        let scene =
            icefall::scene::load(&dir.join("cornell_ice8.dae"), Some(&materials)).expect("scene loads");
        let renderer = Renderer::new(&scene).unwrap();
        let (w, h) = (96usize, 64usize);
        let (plain, guided) = (
            pixel_stats(&renderer, w, h, 4.0 / 64.0, false),
            pixel_stats(&renderer, w, h, 4.0 / 64.0, true),
        );
        assert_same_blocks(
            &plain,
            &guided,
            w,
            h,
            &format!("rough {rough}: unguided / guided"),
        );
        let (noise_plain, noise_guided) = (relative_noise(&plain), relative_noise(&guided));
        eprintln!(
            "rough {rough}: relative variance per render: unguided {noise_plain:.4}, guided {noise_guided:.4}"
        );
        // Measured 0.84 smooth and 0.96 rough (the rough ice blurs the view, and the caustic with
        // it); a guide that misleads the path tracer or a roulette that kills guided paths
        // leaves the noise where it was or raises it.
        let bound = if rough { 1.0 } else { 0.9 };
        assert!(
            noise_guided < bound * noise_plain,
            "rough {rough}: the guide did not lower the noise ({noise_guided} against {noise_plain})"
        );
    }
}

/// Progress reports reach the total number of samples.
#[test]
fn progress_counts_every_sample() {
    let renderer = Renderer::new(&cornell_ice(false)).unwrap();
    let s = RenderSettings {
        width: 40,
        height: 20,
        spp: 2,
        max_depth: 4,
        clamp_indirect: None,
        seed: 0,
        threads: Some(2),
        show_lamps: true,
        caustic_paths: 0.0,
        caustic_guide: true,
    };
    let last = std::sync::atomic::AtomicU64::new(0);
    renderer.render(&s, &|n| {
        last.fetch_max(n, std::sync::atomic::Ordering::Relaxed);
    });
    assert_eq!(last.into_inner(), 40 * 20 * 2);
}

/// A crack seen head-on: two ice boxes sharing a face (exactly coincident), in front of an
/// emitting wall, everything else black. At normal incidence each ice/air interface reflects
/// R = ((n−1)/(n+1))²; light crosses 4 interfaces (two at the crack) and, summing the incoherent
/// inter-reflections, T = (1−R)/(1+3R) = 0.9313, against 0.9647 if the crack's second face were
/// skipped or 0.9474 with 3 interfaces: the crack has to be rendered as two faces.
#[test]
fn a_crack_transmits_like_four_interfaces() {
    let n: f64 = 1.31;
    let r = ((n - 1.0) / (n + 1.0)).powi(2);
    let expected = (1.0 - r) / (1.0 + 3.0 * r);
    let mut b = SceneBuilder::default();
    let ice = b.material(MaterialKind::Glass {
        tint: [1.0; 3],
        ior: n,
    });
    let wall = b.material(MaterialKind::Emitter { radiance: [1.0; 3] });
    b.node(
        Shape::Mesh(cuboid(
            DVec3::new(-0.5, -0.5, -0.5),
            DVec3::new(0.0, 0.5, 0.5),
            false,
        )),
        DMat4::IDENTITY,
        ice,
        None,
    );
    b.node(
        Shape::Mesh(cuboid(
            DVec3::new(0.0, -0.5, -0.5),
            DVec3::new(0.5, 0.5, 0.5),
            false,
        )),
        DMat4::IDENTITY,
        ice,
        None,
    );
    // The emitting wall at x = 1, facing the camera (−x): the inward side of a box's x = 1 face.
    let mut emitter = cuboid(DVec3::new(1.0, -3.0, -3.0), DVec3::new(2.0, 3.0, 3.0), false);
    emitter
        .triangles
        .retain(|t| t.iter().all(|&i| emitter.positions[i as usize].x == 1.0));
    emitter.triangle_group.truncate(emitter.triangles.len());
    b.node(Shape::Mesh(emitter), DMat4::IDENTITY, wall, None);
    let scene = b.build(camera(DVec3::new(-4.0, 0.0, 0.0), DVec3::ZERO, 2.0));
    let film = render(&scene, &settings(24, 64, 16));
    // Within the 1° half-angle, Fresnel reflectance changes by < 1e-5 relative. Every
    // inter-reflection is traced, including the one off the crack's second face that heads back
    // to the first (it starts behind the face it leaves, as crossing rays do).
    assert_converges(&film, [expected; 3], 1e-4, "crack");
}

/// The firefly clamp (`clamp_indirect`) on a diffuse-only Cornell box, where light after the first
/// bounce is small and smooth: each pixel stays within its direct light plus the clamp, the mean
/// hardly moves, and a clamp no sample reaches changes nothing but the order of the sums.
/// (`None` adds every contribution in the order the renderer always did: the same bytes as before
/// the clamp existed, checked by hand with `cmp` on a rendered PNG.)
#[test]
fn indirect_clamp_bounds_pixels_and_keeps_a_diffuse_scene_mean() {
    let mut scene = cornell_ice(false);
    for m in scene.materials.iter_mut().filter(|m| m.name == "ice") {
        m.kind = MaterialKind::Lambert {
            reflectance: [0.8; 3],
        };
    }
    let renderer = Renderer::new(&scene).unwrap();
    let s = RenderSettings {
        width: 48,
        height: 27,
        spp: 16,
        max_depth: 8,
        clamp_indirect: None,
        seed: 5,
        threads: None,
        show_lamps: true,
        caustic_paths: 0.0,
        caustic_guide: true,
    };
    let run = |s: RenderSettings| renderer.render(&s, &|_| {});
    let mean =
        |f: &Film| f.pixels.iter().flatten().map(|&v| v as f64).sum::<f64>() / (3 * f.pixels.len()) as f64;
    let free = run(s);
    // Depth 2 is exactly the unclamped part of each sample (same sample sequence up to there).
    let direct = run(RenderSettings { max_depth: 2, ..s });
    // A clamp at four times the image's mean radiance: low enough to bite on this scene's indirect
    // tail, high enough that only the tail is cut.
    let limit = (4.0 * mean(&free)) as f32;
    let clamped = run(RenderSettings {
        clamp_indirect: Some(limit),
        ..s
    });
    for ((c, d), f) in clamped.pixels.iter().zip(&direct.pixels).zip(&free.pixels) {
        for k in 0..3 {
            assert!(
                c[k] <= d[k] + limit + 1e-4,
                "pixel {c:?} above direct {d:?} + {limit}"
            );
            assert!(
                c[k] <= f[k] * (1.0 + 1e-5) + 1e-6,
                "clamping added light: {c:?} vs {f:?}"
            );
        }
    }
    let (m_free, m_clamped) = (mean(&free), mean(&clamped));
    // The clamp must bite (the mean drops) but cut only the indirect tail (at most 2 %).
    assert!(m_clamped < m_free, "a clamp of {limit} should cut some samples");
    assert!(
        (m_free - m_clamped).abs() <= 0.02 * m_free,
        "the clamp moved the mean from {m_free} to {m_clamped}"
    );
    let huge = run(RenderSettings {
        clamp_indirect: Some(1e30),
        ..s
    });
    for (h, f) in huge.pixels.iter().zip(&free.pixels) {
        for k in 0..3 {
            assert!((h[k] - f[k]).abs() <= 1e-5 * f[k].max(1.0), "{h:?} vs {f:?}");
        }
    }
}
