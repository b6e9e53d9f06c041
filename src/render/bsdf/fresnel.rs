//! Fresnel equations: the fraction of light an interface reflects, averaged over the two
//! polarisations (s and p), for unpolarised light.

use glam::Vec3A;

/// Reflectance of a dielectric interface. `cos_i` is the cosine between the incident direction
/// and the normal (negative when the ray arrives from the side the normal points away from);
/// `eta` is the IOR behind the normal over the IOR in front of it. Returns 1 under total
/// internal reflection.
#[inline]
pub fn dielectric(cos_i: f32, eta: f32) -> f32 {
    let (cos_i, eta) = if cos_i < 0.0 {
        (-cos_i, 1.0 / eta)
    } else {
        (cos_i, eta)
    };
    let cos_i = cos_i.min(1.0);
    // Snell: sin θt = sin θi / η.
    let sin2_t = (1.0 - cos_i * cos_i) / (eta * eta);
    if sin2_t >= 1.0 {
        return 1.0;
    }
    let cos_t = (1.0 - sin2_t).max(0.0).sqrt();
    // Amplitude reflection coefficients for p (parallel) and s (perpendicular) polarisation.
    let r_parl = (eta * cos_i - cos_t) / (eta * cos_i + cos_t);
    let r_perp = (cos_i - eta * cos_t) / (cos_i + eta * cos_t);
    0.5 * (r_parl * r_parl + r_perp * r_perp)
}

/// Reflectance of a conductor with complex IOR η + iκ (relative to the outside medium), per
/// colour channel, for |cos θi| = `cos_i`. Exact Fresnel for an absorbing medium: with
/// a² + b² = |(η + iκ)² − sin²θ| (the modulus of the squared complex cos θt, scaled by the
/// IOR²) and a its real part's square root term, the s and p reflectances are
///   Rs = (a²+b² + cos²θ − 2a cos θ) / (a²+b² + cos²θ + 2a cos θ),
///   Rp = Rs · (cos²θ (a²+b²) + sin⁴θ − 2a cos θ sin²θ) / (cos²θ (a²+b²) + sin⁴θ + 2a cos θ sin²θ).
/// For κ = 0 this reduces to the dielectric formula. The three channels are computed at once.
#[inline]
pub fn conductor(cos_i: f32, eta: Vec3A, k: Vec3A) -> Vec3A {
    let c = cos_i.abs().min(1.0);
    let cos2 = c * c;
    let sin2 = 1.0 - cos2;
    let t0 = eta * eta - k * k - Vec3A::splat(sin2);
    let a2b2 = (t0 * t0 + 4.0 * eta * eta * k * k).max(Vec3A::ZERO).sqrt();
    let a = (0.5 * (a2b2 + t0)).max(Vec3A::ZERO).sqrt();
    let t1 = a2b2 + Vec3A::splat(cos2);
    let t2 = 2.0 * c * a;
    let tiny = Vec3A::splat(f32::MIN_POSITIVE);
    let rs = (t1 - t2) / (t1 + t2).max(tiny);
    let t3 = cos2 * a2b2 + Vec3A::splat(sin2 * sin2);
    let t4 = t2 * sin2;
    let rp = rs * (t3 - t4) / (t3 + t4).max(tiny);
    (0.5 * (rs + rp)).clamp(Vec3A::ZERO, Vec3A::ONE)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn dielectric_known_values() {
        // Normal incidence: ((η − 1)/(η + 1))², the same from both sides.
        let r0 = ((1.31f32 - 1.0) / (1.31 + 1.0)).powi(2);
        assert!((dielectric(1.0, 1.31) - r0).abs() < 1e-7);
        assert!((dielectric(-1.0, 1.31) - r0).abs() < 1e-7);
        assert!((dielectric(1.0, 1.0 / 1.31) - r0).abs() < 1e-7);
        // Glass (1.5) at 60°: Rs = 0.176571, Rp = 0.001802 (Snell + Fresnel, in f64).
        let c60 = 60f32.to_radians().cos();
        assert!((dielectric(c60, 1.5) - 0.089_186_7).abs() < 1e-6);
        // Grazing from outside reflects everything; from inside past the critical angle
        // asin(1/1.31) = 49.76° too, and just below it not.
        assert_eq!(dielectric(0.0, 1.31), 1.0);
        assert_eq!(dielectric(-50f32.to_radians().cos(), 1.31), 1.0);
        assert!(dielectric(-49.5f32.to_radians().cos(), 1.31) < 1.0);
        // Matched media reflect nothing.
        assert!(dielectric(0.3, 1.0) < 1e-12);
    }

    #[test]
    fn conductor_known_values() {
        let (eta, k) = (Vec3A::new(0.143, 1.442, 1.31), Vec3A::new(3.983, 1.603, 0.0));
        // Normal incidence: ((n − 1)² + κ²) / ((n + 1)² + κ²).
        let f = conductor(1.0, eta, k);
        let r0 = |n: f32, k: f32| ((n - 1.0).powi(2) + k * k) / ((n + 1.0).powi(2) + k * k);
        assert!((f.x - r0(0.143, 3.983)).abs() < 1e-6);
        assert!((f.y - r0(1.442, 1.603)).abs() < 1e-6);
        // Oblique: complex Snell + Fresnel evaluated in f64 with complex arithmetic.
        assert!((conductor(45f32.to_radians().cos(), eta, k).x - 0.965_302_4).abs() < 1e-5);
        assert!((conductor(80f32.to_radians().cos(), eta, k).y - 0.591_710_2).abs() < 1e-5);
        // κ = 0 is a dielectric.
        for c in [1.0, 0.7, 0.2] {
            assert!((conductor(c, eta, k).z - dielectric(c, 1.31)).abs() < 1e-6);
        }
        assert!((conductor(0.0, eta, k) - Vec3A::ONE).abs().max_element() < 1e-6);
    }
}
