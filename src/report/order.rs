//! Convergence order: a method of order p has error ≈ C·dtᵖ once dt is small enough, so p is the
//! slope of ln(error) against ln(dt). The slope is fitted by least squares on the smooth,
//! asymptotic part of a study: errors below `max_error` (larger ones are pre-asymptotic, or the
//! run blew up) and above `min_error` (smaller ones are round-off, which does not fall with dt).

/// A least-squares line `ln y = intercept + slope · ln x`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LogLogFit {
    pub slope: f64,
    pub intercept: f64,
    /// How many points the fit used.
    pub points: usize,
}

/// Fits a line through `(ln x, ln y)` of the points with positive, finite x and y. `None` when
/// fewer than two such points remain or their x are all equal.
pub fn loglog_fit(points: &[(f64, f64)]) -> Option<LogLogFit> {
    let logs: Vec<(f64, f64)> = points
        .iter()
        .filter(|(x, y)| x.is_finite() && y.is_finite() && *x > 0.0 && *y > 0.0)
        .map(|(x, y)| (x.ln(), y.ln()))
        .collect();
    let n = logs.len();
    if n < 2 {
        return None;
    }
    let mean_x = logs.iter().map(|p| p.0).sum::<f64>() / n as f64;
    let mean_y = logs.iter().map(|p| p.1).sum::<f64>() / n as f64;
    let sxx: f64 = logs.iter().map(|p| (p.0 - mean_x).powi(2)).sum();
    let sxy: f64 = logs.iter().map(|p| (p.0 - mean_x) * (p.1 - mean_y)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let slope = sxy / sxx;
    Some(LogLogFit {
        slope,
        intercept: mean_y - slope * mean_x,
        points: n,
    })
}

/// The measured order of a convergence study `(dt, error)`: the log-log slope over the points
/// whose error lies in `[min_error, max_error]`.
pub fn measured_order(study: &[(f64, f64)], min_error: f64, max_error: f64) -> Option<LogLogFit> {
    let smooth: Vec<(f64, f64)> = study
        .iter()
        .copied()
        .filter(|&(_, e)| e >= min_error && e <= max_error)
        .collect();
    loglog_fit(&smooth)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exact_power_laws_give_their_exponent() {
        for p in [1.0, 2.0, 4.0] {
            let pts: Vec<_> = (0..6)
                .map(|k| {
                    let dt = 0.1 / 2f64.powi(k);
                    (dt, 3.0 * dt.powf(p))
                })
                .collect();
            let fit = loglog_fit(&pts).unwrap();
            assert!((fit.slope - p).abs() < 1e-12, "{fit:?}");
            assert!((fit.intercept - 3f64.ln()).abs() < 1e-10);
            assert_eq!(fit.points, 6);
        }
    }

    #[test]
    fn round_off_and_blown_up_points_are_left_out() {
        // A fourth-order study whose two smallest dt hit a round-off floor of 1e-15 and whose
        // largest dt blew up: the window keeps only the asymptotic part.
        let mut pts: Vec<(f64, f64)> = (0..5)
            .map(|k| {
                let dt = 0.05 / 2f64.powi(k);
                (dt, dt.powi(4))
            })
            .collect();
        pts.push((0.05 / 64.0, 1e-15));
        pts.push((0.05 / 128.0, 1.2e-15));
        pts.push((0.4, 1e30));
        assert!(
            (loglog_fit(&pts).unwrap().slope - 4.0).abs() > 0.5,
            "the unfiltered fit is off"
        );
        let fit = measured_order(&pts, 1e-13, 1.0).unwrap();
        assert!((fit.slope - 4.0).abs() < 1e-12, "{fit:?}");
        assert_eq!(fit.points, 5);
    }

    #[test]
    fn degenerate_inputs_have_no_fit() {
        assert!(loglog_fit(&[]).is_none());
        assert!(loglog_fit(&[(0.1, 1.0)]).is_none());
        assert!(loglog_fit(&[(0.1, 1.0), (0.1, 2.0)]).is_none());
        assert!(loglog_fit(&[(0.1, 0.0), (0.2, f64::NAN), (-1.0, 1.0)]).is_none());
    }
}
