//! How close a denoised image is to a reference: the relative MSE (noise) and the error of
//! block means (light moved or lost: a filter that blurs light shifts the means of the blocks
//! around an edge, a filter that blurs only noise keeps them).

/// Relative MSE, mean over pixels and channels of (x − r)² / (r² + 0.01).
pub fn relative_mse(image: &[[f32; 3]], reference: &[[f32; 3]]) -> f64 {
    crate::report::render_error::relative_mse(image, reference)
}

/// For each `block`×`block` tile (whole tiles only) the relative difference of the mean
/// brightness (the mean of the three channels) of `image` from `reference`'s, plus the same for
/// the whole image as the last entry.
pub fn block_mean_errors(image: &[[f32; 3]], reference: &[[f32; 3]], width: usize, block: usize) -> Vec<f64> {
    assert_eq!(image.len(), reference.len(), "images of different sizes");
    let height = image.len() / width.max(1);
    let (bw, bh) = (width / block, height / block);
    let mut sums = vec![(0.0f64, 0.0f64); bw * bh];
    let (mut all_x, mut all_r) = (0.0f64, 0.0f64);
    for y in 0..height {
        for x in 0..width {
            let i = y * width + x;
            let mean = |p: [f32; 3]| p.iter().map(|&c| f64::from(c)).sum::<f64>() / 3.0;
            let (mx, mr) = (mean(image[i]), mean(reference[i]));
            all_x += mx;
            all_r += mr;
            if x < bw * block && y < bh * block {
                let s = &mut sums[(y / block) * bw + x / block];
                s.0 += mx;
                s.1 += mr;
            }
        }
    }
    let rel = |(x, r): (f64, f64)| (x - r).abs() / r.abs().max(1e-12);
    sums.into_iter().map(rel).chain([rel((all_x, all_r))]).collect()
}

/// The `q`-quantile (0..=1, nearest rank) of `values`.
pub fn quantile(values: &[f64], q: f64) -> f64 {
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = ((q * v.len() as f64).ceil() as usize).clamp(1, v.len().max(1));
    v.get(rank - 1).copied().unwrap_or(0.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn block_errors_of_a_known_shift() {
        // 4×2 image, blocks of 2: the left block 10 % brighter, the right one equal.
        let reference = vec![[1.0f32; 3]; 8];
        let mut image = reference.clone();
        for i in [0, 1, 4, 5] {
            image[i] = [1.1; 3];
        }
        let e = block_mean_errors(&image, &reference, 4, 2);
        assert_eq!(e.len(), 3);
        assert!(
            (e[0] - 0.1).abs() < 1e-6 && e[1] < 1e-9 && (e[2] - 0.05).abs() < 1e-6,
            "{e:?}"
        );
        assert_eq!(quantile(&[3.0, 1.0, 2.0, 4.0], 0.5), 2.0);
        assert_eq!(quantile(&[3.0, 1.0, 2.0, 4.0], 0.9), 4.0);
    }
}
