//! A perfect mirror: all light leaves in the reflected direction (a delta lobe), scaled by a
//! colour. Two-sided.

use glam::Vec3A;

use super::BsdfSample;
use super::frame::reflect_z;

/// The only direction light can come from is the mirror image of `wo`; the Dirac delta
/// cancels against the (delta) pdf, leaving the reflectance as the weight.
#[inline]
pub fn sample(reflectance: Vec3A, wo: Vec3A) -> Option<BsdfSample> {
    if wo.z == 0.0 {
        return None;
    }
    Some(BsdfSample {
        wi: reflect_z(wo),
        weight: reflectance,
        pdf: 1.0,
        specular: true,
        eta: 1.0,
    })
}
