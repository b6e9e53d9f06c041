//! Time integrators for the translational motion x'' = a(x, v).
//!
//! In flight a piece feels only gravity, so a(x, v) = g is constant and the exact motion is a
//! parabola. Explicit Euler (the seed's) then lags it by g·dt·t/2, semi-implicit Euler leads it by
//! the same, both first order; RK4 is exact for a parabola (it is exact for polynomial motion up to
//! degree four) and fourth order for a general force.

use glam::DVec3;

use super::Integrator;

/// One step of length `h` from position `x` and velocity `v` under acceleration `accel(x, v)`.
#[inline]
pub fn step(
    integrator: Integrator,
    x: DVec3,
    v: DVec3,
    h: f64,
    accel: impl Fn(DVec3, DVec3) -> DVec3,
) -> (DVec3, DVec3) {
    match integrator {
        Integrator::ExplicitEuler => (x + h * v, v + h * accel(x, v)),
        Integrator::SemiImplicitEuler => {
            let v1 = v + h * accel(x, v);
            (x + h * v1, v1)
        }
        Integrator::Rk4 => {
            let (k1x, k1v) = (v, accel(x, v));
            let (x2, v2) = (x + 0.5 * h * k1x, v + 0.5 * h * k1v);
            let (k2x, k2v) = (v2, accel(x2, v2));
            let (x3, v3) = (x + 0.5 * h * k2x, v + 0.5 * h * k2v);
            let (k3x, k3v) = (v3, accel(x3, v3));
            let (x4, v4) = (x + h * k3x, v + h * k3v);
            let (k4x, k4v) = (v4, accel(x4, v4));
            (
                x + h / 6.0 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
                v + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Harmonic oscillator x'' = −x from (1, 0): exact x(t) = cos t. Returns the error at t = 1.
    fn oscillator_error(integrator: Integrator, n: u32) -> f64 {
        let h = 1.0 / f64::from(n);
        let (mut x, mut v) = (DVec3::X, DVec3::ZERO);
        for _ in 0..n {
            (x, v) = step(integrator, x, v, h, |x, _| -x);
        }
        (x.x - 1f64.cos()).abs()
    }

    #[test]
    fn orders_on_a_nonpolynomial_force() {
        // Halving dt divides the error by 2^order; bounds leave room for higher-order terms.
        for (integrator, order, n) in [
            (Integrator::ExplicitEuler, 1.0, 400),
            (Integrator::SemiImplicitEuler, 1.0, 400),
            (Integrator::Rk4, 4.0, 20),
        ] {
            let ratio = oscillator_error(integrator, n) / oscillator_error(integrator, 2 * n);
            let measured = ratio.log2();
            assert!(
                (measured - order).abs() < 0.1,
                "{integrator:?}: order {measured}, expected {order}"
            );
        }
    }
}
