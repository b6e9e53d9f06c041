//! What the report concludes: the measured convergence orders next to the theory, the stability
//! table as CSV and text, the plot panels, and the short summary printed on stdout.

use std::fmt::Write as _;

use super::order::{LogLogFit, measured_order};
use super::plot::{Panel, Series};
use super::stability::{self, Row};
use super::{Report, Run, csv};

/// What a kind of run measures, and what theory says its convergence order is.
pub struct Kind {
    pub kind: &'static str,
    pub title: &'static str,
    pub unit: &'static str,
    /// The fit window: errors below are round-off, above are pre-asymptotic.
    pub min_error: f64,
    pub max_error: f64,
    /// Whether a convergence order means anything here (not on chaotic trajectories).
    pub fit: bool,
    /// Fit only runs with dt at most this (s); see [`rotation_fit_max_dt`].
    pub max_dt: fn() -> f64,
    /// Expected order per method, in the order of `METHODS`.
    pub theory: &'static str,
    pub why: &'static str,
}

fn no_limit() -> f64 {
    f64::INFINITY
}

/// The simulation splits a rotation step into sub-steps of at most `sim::rotation::MAX_ANGLE`
/// radians, so above dt = MAX_ANGLE / ω (ω the default spin plus its jitter) the effective step no
/// longer follows dt and the error stops falling with it: those runs are not in the fit.
pub fn rotation_fit_max_dt() -> f64 {
    let spin = crate::sim::SimParams::default().spin * (1.0 + crate::sim::impact::JITTER);
    crate::sim::rotation::MAX_ANGLE / spin
}

pub const METHODS: [&str; 3] = ["explicit-euler", "semi-implicit-euler", "rk4"];

pub const KINDS: [Kind; 9] = [
    Kind {
        kind: "position_before_impact",
        title: "position before impact vs exact parabola",
        unit: "m",
        min_error: 1e-10,
        max_error: 0.2,
        fit: true,
        max_dt: no_limit,
        theory: "1/1/exact",
        why: "free fall is a parabola: Euler errs by g*t*dt/2, rk4 is exact",
    },
    Kind {
        kind: "position_flight",
        title: "position in flight after impact (own start)",
        unit: "m",
        min_error: 1e-10,
        max_error: 0.2,
        fit: true,
        max_dt: no_limit,
        theory: "1/1/exact",
        why: "same parabola, from each run's own post-impact state",
    },
    Kind {
        kind: "orientation_flight",
        title: "orientation in flight after impact (own start)",
        unit: "rad",
        min_error: 1e-10,
        max_error: 0.2,
        fit: true,
        max_dt: rotation_fit_max_dt,
        theory: "2/2/2",
        why: "every integrator rotates by the implicit midpoint rule (2nd order, keeps energy and L)",
    },
    Kind {
        kind: "position_after_impact",
        title: "position after impact vs rk4 reference",
        unit: "m",
        min_error: 1e-10,
        max_error: 0.2,
        fit: true,
        max_dt: no_limit,
        theory: "1/1/1",
        why: "until landing; impact is declared at a step, so its time is known to O(dt)",
    },
    Kind {
        kind: "orientation_after_impact",
        title: "orientation after impact vs rk4 reference",
        unit: "rad",
        min_error: 1e-10,
        max_error: 0.2,
        fit: true,
        max_dt: rotation_fit_max_dt,
        theory: "1/1/1",
        why: "as above",
    },
    Kind {
        kind: "position_with_contacts",
        title: "position, impact to end, vs rk4 reference",
        unit: "m",
        min_error: 1e-10,
        max_error: 0.2,
        fit: false,
        max_dt: no_limit,
        theory: "<=1/saturates",
        why: "floor contacts make tumbling pieces chaotic: errors stop falling at the scene's size",
    },
    Kind {
        kind: "orientation_with_contacts",
        title: "orientation, impact to end, vs rk4 reference",
        unit: "rad",
        min_error: 1e-10,
        max_error: 0.2,
        fit: false,
        max_dt: no_limit,
        theory: "<=1/saturates",
        why: "as above",
    },
    Kind {
        kind: "oscillator",
        title: "integrator step on x'' = -x, one period",
        unit: "m",
        min_error: 1e-12,
        max_error: 0.2,
        fit: true,
        max_dt: no_limit,
        theory: "1/1/4",
        why: "a non-constant force: the textbook orders",
    },
    Kind {
        kind: "render",
        title: "path tracer: relative MSE vs a high-spp render",
        unit: "relMSE",
        min_error: 0.0,
        max_error: f64::INFINITY,
        fit: true,
        max_dt: no_limit,
        theory: "-1 (vs spp)",
        why: "Monte Carlo: relMSE falls as 1/spp",
    },
];

/// The runs of one kind and method as `(dt_or_spp, error)` or `(wall_seconds, error)`.
fn points(runs: &[Run], kind: &str, method: &str, x_is_time: bool) -> Vec<(f64, f64)> {
    runs.iter()
        .filter(|r| r.kind == kind && r.method == method)
        .map(|r| (if x_is_time { r.wall_seconds } else { r.dt_or_spp }, r.error))
        .collect()
}

/// The measured order of one kind and method against dt (spp for renders), on its fit window.
pub fn order_of(runs: &[Run], kind: &str, method: &str) -> Option<LogLogFit> {
    let k = KINDS.iter().find(|k| k.kind == kind && k.fit)?;
    let max_dt = (k.max_dt)();
    let study: Vec<(f64, f64)> = points(runs, kind, method, false)
        .into_iter()
        .filter(|p| p.0 <= max_dt)
        .collect();
    measured_order(&study, k.min_error, k.max_error)
}

/// True when every run of a kind and method is at round-off (below the fit window).
fn all_below(runs: &[Run], kind: &Kind, method: &str) -> bool {
    runs.iter()
        .filter(|r| r.kind == kind.kind && r.method == method)
        .all(|r| r.error < kind.min_error)
}

/// The methods that have runs of `kind`, in a fixed order.
fn methods_of(runs: &[Run], kind: &str) -> Vec<&'static str> {
    let mut m: Vec<&'static str> = Vec::new();
    for r in runs.iter().filter(|r| r.kind == kind) {
        if !m.contains(&r.method) {
            m.push(r.method);
        }
    }
    m
}

/// One panel per kind that has runs: error against wall time, or against dt (spp).
pub fn panels(runs: &[Run], x_is_time: bool) -> Vec<Panel> {
    KINDS
        .iter()
        .filter(|k| runs.iter().any(|r| r.kind == k.kind))
        .map(|k| {
            let x_label = match (x_is_time, k.kind) {
                (true, _) => "wall time [s]",
                (false, "render") => "samples per pixel",
                (false, "oscillator") => "step h [1]",
                (false, _) => "dt [s]",
            };
            Panel {
                title: k.title.to_string(),
                x_label: x_label.to_string(),
                y_label: if k.kind == "render" {
                    "relative MSE".to_string()
                } else {
                    format!("max error [{}]", k.unit)
                },
                series: methods_of(runs, k.kind)
                    .into_iter()
                    .map(|m| {
                        let label = match order_of(runs, k.kind, m) {
                            Some(fit) if !x_is_time => format!("{m} (slope {:.2})", fit.slope),
                            _ => m.to_string(),
                        };
                        Series {
                            label,
                            points: points(runs, k.kind, m, x_is_time),
                        }
                    })
                    .collect(),
            }
        })
        .collect()
}

/// `stability.csv`: one row per case and method.
pub fn stability_csv(rows: &[Row]) -> String {
    let header = [
        "case",
        "parameters",
        "method",
        "dt",
        "bounded",
        "energy_gain",
        "angular_momentum_drift",
        "orthonormality_error",
        "floor_penetration_m",
        "piece_overlap_m",
        "largest_stable_dt",
    ];
    csv::table(
        &header,
        rows.iter().map(|r| {
            vec![
                r.case.clone(),
                r.parameters.clone(),
                r.method.to_string(),
                csv::number(r.dt),
                r.drift.bounded().to_string(),
                csv::number(r.drift.energy_gain),
                csv::number(r.drift.momentum_drift),
                csv::number(r.drift.orthonormality),
                csv::number(r.drift.penetration),
                csv::number(r.drift.overlap),
                r.breakdown.describe(),
            ]
        }),
    )
}

/// The text printed on stdout.
pub fn text(report: &Report) -> String {
    let mut s = String::new();
    let sweep = &report.sim;
    let fps = crate::sim::SimParams::default().fps;
    let (lo, hi) = (
        sweep.substeps.iter().min().copied().unwrap_or(1),
        sweep.substeps.iter().max().copied().unwrap_or(1),
    );
    let _ = writeln!(
        s,
        "icefall report on {} ({} pieces): {} s simulated per run, dt = 1/{} .. 1/{} s, reference rk4 at dt = 1/{} s",
        report.scene,
        report.pieces,
        sweep.duration,
        fps * f64::from(lo),
        fps * f64::from(hi),
        fps * f64::from(hi * sweep.refine),
    );
    let _ = writeln!(
        s,
        "\nconvergence order (least-squares slope of log error vs log dt, where the error is above round-off):"
    );
    let _ = writeln!(
        s,
        "  {:<26} {:>15} {:>20} {:>8}   theory",
        "kind", METHODS[0], METHODS[1], METHODS[2]
    );
    for k in KINDS
        .iter()
        .filter(|k| k.kind != "render" && report.runs.iter().any(|r| r.kind == k.kind))
    {
        let cell = |m: &str| match order_of(&report.runs, k.kind, m) {
            Some(fit) => format!("{:.2}", fit.slope),
            None if !k.fit => "n/a".to_string(),
            None if all_below(&report.runs, k, m) => "exact".to_string(),
            None => "-".to_string(),
        };
        let _ = writeln!(
            s,
            "  {:<26} {:>15} {:>20} {:>8}   {} ({})",
            k.kind,
            cell(METHODS[0]),
            cell(METHODS[1]),
            cell(METHODS[2]),
            k.theory,
            k.why
        );
    }
    let _ = writeln!(
        s,
        "  (\"exact\": every error is at round-off, no slope to fit; \"-\": no run in the fit window;\n   \"n/a\": no order is fitted on chaotic trajectories.\n   rk4's fourth order shows on the oscillator only:\n   \
         in icefall the only force in flight is gravity, whose parabola rk4 integrates exactly, and the rotation\n   \
         is the same implicit-midpoint rule for every integrator.)"
    );
    let defaults = crate::sim::SimParams::default();
    let at_defaults: Vec<&Run> = report
        .runs
        .iter()
        .filter(|r| r.method == defaults.integrator.name() && r.kind != "oscillator" && r.kind != "render")
        .filter(|r| (r.dt_or_spp - defaults.dt()).abs() < 1e-12)
        .collect();
    if let Some(first) = at_defaults.first() {
        let _ = writeln!(
            s,
            "\nat the defaults ({}, dt = 1/{} s): {:.3} ms of wall time per run",
            defaults.integrator.name(),
            1.0 / defaults.dt(),
            first.wall_seconds * 1e3
        );
        for r in &at_defaults {
            let unit = KINDS.iter().find(|k| k.kind == r.kind).map_or("", |k| k.unit);
            let _ = writeln!(s, "  {:<26} {:.3e} {unit}", r.kind, r.error);
        }
    }
    let _ = writeln!(
        s,
        "\nstability (bounded = finite, energy gain <= {}, |L| drift in flight <= {}, orthonormality <= {}, penetration <= {} x size, piece overlap <= {} x size;\n\
         largest stable dt by bisection in [{:e}, 1/24] s, [{:e}, 1/24] s for the contact cases):",
        stability::MAX_ENERGY_GAIN,
        stability::MAX_MOMENTUM_DRIFT,
        stability::MAX_ORTHONORMALITY,
        stability::MAX_PENETRATION,
        stability::MAX_OVERLAP,
        stability::DT_RANGE.0,
        stability::CONTACT_DT_RANGE.0,
    );
    let _ = writeln!(
        s,
        "  {:<25} {:<32} {:>9} {:>8} {:>10} {:>10} {:>10} {:>10} {:>10} {:>11}",
        "case",
        "method",
        "dt",
        "bounded",
        "energy+",
        "|dL|/|L|",
        "orthonorm",
        "penetr. m",
        "overlap m",
        "largest dt"
    );
    for r in &report.stability {
        let _ = writeln!(
            s,
            "  {:<25} {:<32} {:>9.2e} {:>8} {:>10.2e} {:>10.2e} {:>10.2e} {:>10.2e} {:>10.2e} {:>11}",
            r.case,
            r.method,
            r.dt,
            if r.drift.bounded() { "yes" } else { "NO" },
            r.drift.energy_gain,
            r.drift.momentum_drift,
            r.drift.orthonormality,
            r.drift.penetration,
            r.drift.overlap,
            r.breakdown.describe()
        );
    }
    match &report.render_skipped {
        Some(why) => {
            let _ = writeln!(s, "\nrendering: {why}");
        }
        None => {
            let fit = order_of(&report.runs, "render", "path-tracer");
            let r = &report.render;
            let _ = writeln!(
                s,
                "\nrendering ({}x{}, max depth {}, spp {:?} against an independent {}-spp render):",
                r.width, r.height, r.max_depth, r.spp, r.reference_spp
            );
            for run in report.runs.iter().filter(|x| x.kind == "render") {
                let _ = writeln!(
                    s,
                    "  {:<20} {:>5} spp  {:>8.3} s  relative MSE {:.3e}",
                    run.method, run.dt_or_spp, run.wall_seconds, run.error
                );
            }
            let _ = writeln!(
                s,
                "  slope of relMSE vs spp: {} (theory -1: Monte Carlo variance falls as 1/spp)",
                fit.map_or("n/a".into(), |f| format!("{:.2}", f.slope))
            );
        }
    }
    let _ = writeln!(s, "\nwrote:");
    for f in &report.files {
        let _ = writeln!(s, "  {}", f.display());
    }
    s
}
