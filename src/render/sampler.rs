//! The low-discrepancy sampler: Owen-scrambled Sobol points (Burley 2020, `sobol_burley`) for the
//! first dimensions, hashed independent numbers for the deep ones.
//!
//! Every number a path uses is a pure function of (pixel, sample index, seed, dimension), never of
//! the thread that runs it, so an image is the same bytes whatever the thread count. Each pixel gets
//! its own scramble (a hash of pixel and seed), which decorrelates neighbouring pixels while each
//! pixel's samples stay stratified in every 4-dimensional set.
//!
//! Two shortcuts make the Sobol sets cheap, both exact (the numbers are bit for bit those of
//! `sobol_burley::sample_4d`):
//! - The shuffle of the sample index (a nested uniform scramble, the same for every dimension set
//!   of a sample) is computed once per sample, not once per set.
//! - A Sobol point is the XOR of the generator-matrix columns selected by the index bits (the
//!   sequence is linear over GF(2)), so the sum over the 16 index bits splits into four sums over
//!   4-bit groups, each looked up in a 16-entry table: 4 loads instead of a loop over the set bits.

use std::sync::LazyLock;

use glam::Vec2;
use sobol_burley::parts::{Int4, hash, hash_int4, owen_scramble_int4_rev, owen_scramble_rev, sobol_int4_rev};

/// Sobol points are defined for 2^16 sample indices; beyond that a fresh scramble continues.
const INDICES_PER_SCRAMBLE: u32 = 1 << 16;

/// Dimension sets drawn from the Sobol sequence (camera, then BSDF and light at the first vertex, where
/// stratification pays off); later sets are independent uniform numbers from a counter-based hash
/// of the same key, which is several times cheaper.
const SOBOL_SETS: u32 = 3;

/// For each Sobol set and each of the four 4-bit groups of the (bit-reversed, top 16 bits) index,
/// the XOR of the generator columns each 4-bit value selects: 3 KiB, resident in L1.
type SobolTable = [[[Int4; 16]; 4]; SOBOL_SETS as usize];

static SOBOL_TABLE: LazyLock<SobolTable> = LazyLock::new(|| {
    std::array::from_fn(|set| {
        std::array::from_fn(|group| {
            std::array::from_fn(|v| sobol_int4_rev((v as u32) << (16 + 4 * group), set as u32))
        })
    })
});

/// What all samples of one pixel share (for sample indices below 2^16; later ones get fresh keys):
/// the scrambles that depend on (pixel, seed) only, hashed once per pixel rather than per sample.
#[derive(Clone, Copy)]
struct PixelKey {
    /// The hash that keys the Owen scramble of the sample index.
    index_scramble: u32,
    /// For each Sobol set, the per-dimension seeds of the Owen scramble of the point.
    point_scramble: [Int4; SOBOL_SETS as usize],
    /// Four 32-bit keys (one per lane) for the sets past the Sobol ones.
    lanes: Int4,
}

impl PixelKey {
    fn new(px: u32, py: u32, chunk: u32, seed: u64) -> PixelKey {
        let key = hash64(seed ^ hash64(((px as u64) << 32 | py as u64) ^ (chunk as u64) << 48));
        // sobol_burley's seed for this pixel.
        let seed = (key ^ (key >> 32)) as u32;
        let (a, b) = (hash64(key), hash64(key ^ 0x6a09_e667_f3bc_c908));
        PixelKey {
            index_scramble: hash(seed ^ 0x79c6_8e4a),
            // As sobol_burley derives them from the seed and the set.
            point_scramble: std::array::from_fn(|set| {
                hash_int4(
                    Int4::from([seed.wrapping_mul(0x9c8f_2d3b); 4])
                        ^ Int4::from([set as u32; 4])
                        ^ Int4::from([0x912f_69ba, 0x174f_18ab, 0x691e_72ca, 0xb40c_c1b8]),
                )
            }),
            lanes: Int4::from([a as u32, (a >> 32) as u32, b as u32, (b >> 32) as u32]),
        }
    }
}

/// The samples of one pixel.
pub struct PixelStream {
    px: u32,
    py: u32,
    seed: u64,
    /// The key of the first 2^16 sample indices.
    first: PixelKey,
}

impl PixelStream {
    pub fn new(px: u32, py: u32, seed: u64) -> PixelStream {
        PixelStream {
            px,
            py,
            seed,
            first: PixelKey::new(px, py, 0, seed),
        }
    }

    /// The sample stream of sample `sample_index` of this pixel.
    #[inline]
    pub fn sample(&self, sample_index: u32) -> PixelSampler {
        let chunk = sample_index / INDICES_PER_SCRAMBLE;
        let key = if chunk == 0 {
            self.first
        } else {
            PixelKey::new(self.px, self.py, chunk, self.seed)
        };
        let index = sample_index % INDICES_PER_SCRAMBLE;
        PixelSampler {
            // sobol_burley's index shuffle: an Owen scramble of the reversed index.
            shuffled_rev_index: owen_scramble_rev(index.reverse_bits(), key.index_scramble),
            // Per lane a fresh key for this sample: the pixel's lane key and the index, hashed.
            stream: hash_int4(key.lanes ^ Int4::from([index.wrapping_mul(0x2c1b_3c6d); 4])),
            key,
            dimension_set: 0,
            table: &SOBOL_TABLE,
        }
    }
}

/// The sample stream of one pixel sample.
pub struct PixelSampler {
    /// The sample index, bit-reversed and shuffled (the same for every Sobol set of this sample).
    shuffled_rev_index: u32,
    /// Four 32-bit keys (one per lane) for the sets past the Sobol ones.
    stream: Int4,
    key: PixelKey,
    dimension_set: u32,
    table: &'static SobolTable,
}

impl PixelSampler {
    /// The stream of one sample; a renderer draws many samples of a pixel through `PixelStream`.
    pub fn new(px: u32, py: u32, sample_index: u32, seed: u64) -> PixelSampler {
        PixelStream::new(px, py, seed).sample(sample_index)
    }

    /// The next four dimensions.
    #[inline]
    pub fn next_4d(&mut self) -> [f32; 4] {
        let set = self.dimension_set;
        self.dimension_set += 1;
        if set < SOBOL_SETS {
            return self.sobol_4d(set);
        }
        // A counter-based generator per lane: a good 32-bit hash (`hash_int4`, lowbias32) of a Weyl
        // sequence (key + set·φ), so every set and lane gets independent-looking bits.
        let x = self.stream + Int4::from([set.wrapping_mul(0x9e37_79b9); 4]);
        hash_int4(x).to_f32_norm()
    }

    /// Dimension set `set` (< SOBOL_SETS) of the Owen-scrambled Sobol sequence, exactly
    /// `sobol_burley::sample_4d(index, set, seed)`.
    #[inline]
    fn sobol_4d(&self, set: u32) -> [f32; 4] {
        let t = &self.table[set as usize];
        let r = self.shuffled_rev_index;
        let nibble = |g: u32| ((r >> (16 + 4 * g)) & 15) as usize;
        let sobol = t[0][nibble(0)] ^ t[1][nibble(1)] ^ t[2][nibble(2)] ^ t[3][nibble(3)];
        owen_scramble_int4_rev(sobol, self.key.point_scramble[set as usize])
            .reverse_bits()
            .to_f32_norm()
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
    fn sobol_sets_are_exactly_sobol_burleys() {
        for (px, py, seed) in [(0, 0, 0), (7, 2, 1), (319, 179, 0xdead_beef)] {
            for i in (0..300).chain([1000, 40_000, 65_535, 65_536, 70_001]) {
                let mut s = PixelSampler::new(px, py, i, seed);
                let key = hash64(seed ^ hash64(((px as u64) << 32 | py as u64) ^ ((i >> 16) as u64) << 48));
                let scramble = (key ^ (key >> 32)) as u32;
                for set in 0..SOBOL_SETS {
                    assert_eq!(s.next_4d(), sobol_burley::sample_4d(i & 0xffff, set, scramble));
                }
            }
        }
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
    fn hashed_sets_are_uniform_and_independent() {
        // Past the Sobol sets: every lane's mean, its lag-one correlation with the next set, the
        // correlation between lanes and between consecutive samples, over many samples of one pixel.
        let n = 20_000;
        let (mut sum, mut sum_sq, mut lag, mut cross) = ([0f64; 4], [0f64; 4], [0f64; 4], 0f64);
        let (mut next_sample, mut prev) = (0f64, 0f64);
        for i in 0..n {
            let mut s = PixelSampler::new(5, 9, i, 3);
            for _ in 0..SOBOL_SETS {
                s.next_4d();
            }
            let (a, b) = (s.next_4d(), s.next_4d());
            assert!(a.iter().chain(&b).all(|&x| (0.0..1.0).contains(&x)));
            for l in 0..4 {
                let (x, y) = (a[l] as f64 - 0.5, b[l] as f64 - 0.5);
                sum[l] += x;
                sum_sq[l] += x * x;
                lag[l] += x * y;
            }
            cross += (a[0] as f64 - 0.5) * (a[1] as f64 - 0.5);
            next_sample += prev * (a[0] as f64 - 0.5);
            prev = a[0] as f64 - 0.5;
        }
        let n = n as f64;
        // Uniform: mean 0, variance 1/12 (3 sigma bounds: 0.0061 on the mean, 0.0016 on the
        // variance, 0.0018 on a correlation term).
        for l in 0..4 {
            assert!((sum[l] / n).abs() < 0.007, "lane {l} mean {}", sum[l] / n);
            assert!((sum_sq[l] / n - 1.0 / 12.0).abs() < 0.002, "lane {l} variance");
            assert!(
                (lag[l] / n).abs() < 0.0025,
                "lane {l} set-to-set correlation {}",
                lag[l] / n
            );
        }
        assert!(
            (cross / n).abs() < 0.0025,
            "lane-to-lane correlation {}",
            cross / n
        );
        assert!(
            (next_sample / n).abs() < 0.0025,
            "sample-to-sample correlation {}",
            next_sample / n
        );
    }
}
