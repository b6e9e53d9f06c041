//! Random boxes and rays for the traversal tests.

use glam::Vec3A;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// A point uniform in the cube [−r, r]³.
pub fn random_point(rng: &mut ChaCha8Rng, r: f32) -> Vec3A {
    Vec3A::new(
        rng.random_range(-r..r),
        rng.random_range(-r..r),
        rng.random_range(-r..r),
    )
}

/// A box (lo, hi) centred in [−5, 5]³ with half extents in [0.01, 0.5).
pub fn random_box(rng: &mut ChaCha8Rng) -> (Vec3A, Vec3A) {
    let c = random_point(rng, 5.0);
    let h = Vec3A::new(
        rng.random_range(0.01..0.5),
        rng.random_range(0.01..0.5),
        rng.random_range(0.01..0.5),
    );
    (c - h, c + h)
}
