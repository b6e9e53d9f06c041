//! The low-discrepancy sampler: Owen-scrambled Sobol points (Burley 2020, `sobol_burley`).
//!
//! Every number a path uses is a pure function of (pixel, sample index, seed, dimension), never of
//! the thread that runs it, so an image is the same bytes whatever the thread count. Each pixel gets
//! its own scramble (a hash of pixel and seed), which decorrelates neighbouring pixels while each
//! pixel's samples stay stratified in every 4-dimensional set.

use glam::Vec2;

/// Sobol points are defined for 2^16 sample indices; beyond that a fresh scramble continues.
const INDICES_PER_SCRAMBLE: u32 = 1 << 16;

/// Dimension sets drawn from the Sobol sequence (camera, then BSDF and light at the first vertex, where
/// stratification pays off); later sets are independent uniform numbers from a counter-based hash
/// of the same key, which is several times cheaper.
const SOBOL_SETS: u32 = 3;

/// The sample stream of one pixel sample.
pub struct PixelSampler {
    index: u32,
    seed: u32,
    /// The hash of (seed, index) that keys the sets past the Sobol ones, computed once per sample.
    stream: u64,
    dimension_set: u32,
}

impl PixelSampler {
    pub fn new(px: u32, py: u32, sample_index: u32, seed: u64) -> PixelSampler {
        let chunk = sample_index / INDICES_PER_SCRAMBLE;
        let key = hash64(seed ^ hash64(((px as u64) << 32 | py as u64) ^ (chunk as u64) << 48));
        let (index, seed) = (sample_index % INDICES_PER_SCRAMBLE, (key ^ (key >> 32)) as u32);
        PixelSampler {
            index,
            seed,
            stream: hash64((seed as u64) << 32 | index as u64),
            dimension_set: 0,
        }
    }

    /// The next four dimensions.
    pub fn next_4d(&mut self) -> [f32; 4] {
        let set = self.dimension_set;
        self.dimension_set += 1;
        if set < SOBOL_SETS {
            return sobol_burley::sample_4d(self.index, set, self.seed);
        }
        let key = hash64(self.stream ^ set as u64);
        let (a, b) = (key, hash64(key));
        // The top 24 bits of each 32-bit half, as floats in [0, 1).
        let unit = |x: u64| (x >> 40) as f32 * (1.0 / (1u64 << 24) as f32);
        [unit(a), unit(a << 32), unit(b), unit(b << 32)]
    }
}

/// Four sample dimensions split the way one path vertex uses them.
pub fn split_2_2(u: [f32; 4]) -> (Vec2, Vec2) {
    (Vec2::new(u[0], u[1]), Vec2::new(u[2], u[3]))
}

/// SplitMix64's finaliser: a well-mixed 64-bit hash.
fn hash64(mut x: u64) -> u64 {
    x = x.wrapping_add(0x9e37_79b9_7f4a_7c15);
    x = (x ^ (x >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    x = (x ^ (x >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    x ^ (x >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn samples_are_a_function_of_pixel_index_and_seed() {
        let a = PixelSampler::new(3, 4, 17, 9).next_4d();
        let b = PixelSampler::new(3, 4, 17, 9).next_4d();
        let c = PixelSampler::new(4, 3, 17, 9).next_4d();
        assert_eq!(a, b);
        assert_ne!(a, c);
    }

    #[test]
    fn one_pixel_is_stratified_in_the_first_two_dimensions() {
        // 16 Sobol points: exactly one in each of the 4x4 strata of [0,1)^2.
        let mut seen = [0u32; 16];
        for i in 0..16 {
            let u = PixelSampler::new(7, 2, i, 0).next_4d();
            seen[(u[0] * 4.0) as usize * 4 + (u[1] * 4.0) as usize] += 1;
        }
        assert_eq!(seen, [1; 16]);
    }

    #[test]
    fn dimension_sets_past_the_table_stay_in_range() {
        let mut s = PixelSampler::new(0, 0, 5, 1);
        for _ in 0..3 * SOBOL_SETS {
            assert!(s.next_4d().iter().all(|&x| (0.0..1.0).contains(&x)));
        }
    }
}
