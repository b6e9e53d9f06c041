//! The denoiser: an edge-avoiding à-trous wavelet filter (Dammertz et al. 2010) steered by the
//! path tracer's feature images and per-pixel variance, as the spatial filter of SVGF (Schied et
//! al. 2017, "Spatiotemporal Variance-Guided Filtering"), run on the linear film.
//!
//! Fireflies, which no edge-stopping weight can tell from real edges in the light, are split off
//! first and their light spread over their neighbourhood (`firefly.rs`), so that it is neither
//! left as a speck nor lost.
//!
//! Why this one: it needs nothing but the film and the features the path tracer already writes,
//! costs a fixed 25 taps per pixel per pass (five passes reach 61 pixels across, enough for the
//! noise of a 16-spp frame), and every weight has a meaning one can check: the normal and
//! distance weights keep it from averaging across geometric edges, the colour weight compares two
//! pixels' difference with the noise the variance image predicts (so noise is blurred and real
//! edges in the light, such as shadows and caustics, are kept), and the albedo is divided out
//! before filtering and multiplied back after (so texture and the colours seen through the ice
//! are not blurred). Non-local means (Rousselle et al. 2012) compares whole patches and copes
//! better with noisy features, but costs several times more per pixel.
//!
//! The filter is a pure function of its inputs, computed pixel by pixel: the same bytes for any
//! thread count, and for two frames with the same input.

mod atrous;
mod fast_exp;
mod firefly;
pub mod quality;

pub use atrous::{Params, filter};

use super::features::Features;
use super::film::Film;

/// The denoised film (same size), with the default parameters.
pub fn denoise(film: &Film, features: &Features) -> Film {
    filter(film, features, &Params::default())
}
