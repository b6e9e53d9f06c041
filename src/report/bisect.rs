//! Where an integrator breaks down: the largest time step at which a run stays bounded, found by
//! bisection on a logarithmic scale (time steps span decades, so the midpoint of [a, b] is √(ab)).
//!
//! Bisection assumes one boundary: stable below some dt*, unstable above. Stability regions of
//! explicit methods are like that for the problems here (growth factor increasing with ω·dt);
//! the report states the bracket it found, never more digits than the bisection earned.

/// The result of searching `[lo, hi]` for the largest stable time step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Breakdown {
    /// Stable even at `hi`: no breakdown in the searched range.
    StableThroughout { hi: f64 },
    /// Unstable already at `lo`.
    UnstableThroughout { lo: f64 },
    /// Stable at `stable`, unstable at `unstable`, with `unstable / stable` ≤ 1 + the tolerance.
    Between { stable: f64, unstable: f64 },
}

impl Breakdown {
    /// The largest time step known to be stable, if any.
    pub fn largest_stable(&self) -> Option<f64> {
        match *self {
            Breakdown::StableThroughout { hi } => Some(hi),
            Breakdown::UnstableThroughout { .. } => None,
            Breakdown::Between { stable, .. } => Some(stable),
        }
    }

    /// A short human-readable form for tables: `>= 0.0417`, `< 1e-5`, `0.0123`.
    pub fn describe(&self) -> String {
        match *self {
            Breakdown::StableThroughout { hi } => format!(">={hi:.3e}"),
            Breakdown::UnstableThroughout { lo } => format!("<{lo:.3e}"),
            Breakdown::Between { stable, .. } => format!("{stable:.3e}"),
        }
    }
}

/// Bisects `[lo, hi]` (0 < lo < hi) for the largest dt at which `is_stable(dt)` holds, until the
/// bracket's ratio is at most `1 + rel_tol`. Calls `is_stable` about log₂(ln(hi/lo)/rel_tol) + 2 times.
pub fn largest_stable_dt(
    lo: f64,
    hi: f64,
    rel_tol: f64,
    mut is_stable: impl FnMut(f64) -> bool,
) -> Breakdown {
    assert!(
        0.0 < lo && lo < hi && rel_tol > 0.0,
        "bisection needs 0 < lo < hi and a positive tolerance"
    );
    if is_stable(hi) {
        return Breakdown::StableThroughout { hi };
    }
    if !is_stable(lo) {
        return Breakdown::UnstableThroughout { lo };
    }
    let (mut stable, mut unstable) = (lo, hi);
    while unstable / stable > 1.0 + rel_tol {
        let mid = (stable * unstable).sqrt();
        if is_stable(mid) {
            stable = mid;
        } else {
            unstable = mid;
        }
    }
    Breakdown::Between { stable, unstable }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_known_threshold_within_tolerance() {
        // Explicit Euler on ẏ = −λy is stable for dt ≤ 2/λ.
        let lambda = 300.0;
        let mut calls = 0;
        let b = largest_stable_dt(1e-6, 1.0, 1e-3, |dt| {
            calls += 1;
            (1.0 - lambda * dt).abs() <= 1.0
        });
        match b {
            Breakdown::Between { stable, unstable } => {
                assert!(stable <= 2.0 / lambda && 2.0 / lambda < unstable);
                assert!(unstable / stable <= 1.001);
            }
            other => panic!("{other:?}"),
        }
        assert!(calls <= 16, "{calls} calls");
        assert_eq!(
            b.largest_stable(),
            match b {
                Breakdown::Between { stable, .. } => Some(stable),
                _ => None,
            }
        );
    }

    #[test]
    fn ends_of_the_range() {
        assert_eq!(
            largest_stable_dt(1e-5, 0.04, 0.01, |_| true),
            Breakdown::StableThroughout { hi: 0.04 }
        );
        let never = largest_stable_dt(1e-5, 0.04, 0.01, |_| false);
        assert_eq!(never, Breakdown::UnstableThroughout { lo: 1e-5 });
        assert_eq!(never.largest_stable(), None);
        assert_eq!(never.describe(), "<1.000e-5");
    }
}
