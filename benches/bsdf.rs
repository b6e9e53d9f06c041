//! BSDF throughput: `sample` (one path vertex) and `eval` + `pdf` (one light-sample connection)
//! of rough glass, per call. Run: `cargo bench --bench bsdf`.

use std::hint::black_box;

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use glam::{Vec2, Vec3A};
use icefall::render::bsdf::Bsdf;
use icefall::scene::Distribution;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

const N: usize = 1024;

struct Inputs {
    wo: Vec<Vec3A>,
    wi: Vec<Vec3A>,
    u_lobe: Vec<f32>,
    u: Vec<Vec2>,
}

/// Directions uniform on the sphere (both sides of the interface) and random numbers.
fn inputs() -> Inputs {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut dir = || {
        let z: f32 = 2.0 * rng.random::<f32>() - 1.0;
        let phi = std::f32::consts::TAU * rng.random::<f32>();
        let r = (1.0 - z * z).sqrt();
        Vec3A::new(r * phi.cos(), r * phi.sin(), z)
    };
    let wo = (0..N).map(|_| dir()).collect();
    let wi = (0..N).map(|_| dir()).collect();
    let mut rng = ChaCha8Rng::seed_from_u64(4);
    Inputs {
        wo,
        wi,
        u_lobe: (0..N).map(|_| rng.random()).collect(),
        u: (0..N).map(|_| Vec2::new(rng.random(), rng.random())).collect(),
    }
}

fn bench(c: &mut Criterion) {
    let inp = inputs();
    let bsdfs = [
        (
            "rough_glass_beckmann_a0.2",
            Bsdf::RoughDielectric {
                tint: Vec3A::ONE,
                eta: 1.31,
                alpha: 0.2,
                distribution: Distribution::Beckmann,
            },
        ),
        (
            "rough_glass_ggx_a0.2",
            Bsdf::RoughDielectric {
                tint: Vec3A::ONE,
                eta: 1.31,
                alpha: 0.2,
                distribution: Distribution::Ggx,
            },
        ),
        (
            "smooth_glass",
            Bsdf::Dielectric {
                tint: Vec3A::ONE,
                eta: 1.31,
            },
        ),
        (
            "lambert",
            Bsdf::Lambert {
                reflectance: Vec3A::splat(0.5),
            },
        ),
    ];
    let mut group = c.benchmark_group("bsdf");
    group.throughput(Throughput::Elements(N as u64));
    for (name, bsdf) in bsdfs {
        group.bench_function(format!("{name}/sample"), |b| {
            b.iter(|| {
                let mut acc = 0.0f32;
                for i in 0..N {
                    if let Some(s) = black_box(&bsdf).sample(inp.wo[i], inp.u_lobe[i], inp.u[i]) {
                        acc += s.weight.x + s.pdf;
                    }
                }
                acc
            })
        });
        if bsdf.is_specular() {
            continue;
        }
        group.bench_function(format!("{name}/eval+pdf"), |b| {
            b.iter(|| {
                let mut acc = 0.0f32;
                for i in 0..N {
                    let bsdf = black_box(&bsdf);
                    acc += bsdf.eval(inp.wo[i], inp.wi[i]).x + bsdf.pdf(inp.wo[i], inp.wi[i]);
                }
                acc
            })
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
