//! The report on a small case checks its own conclusions: the measured convergence orders match
//! the theory on the smooth part, errors fall as dt falls, and the stability table marks the
//! known-unstable combinations as unstable (and the known-stable ones as stable).
//!
//! One quick report (synthetic cracked cube, 8 pieces; about 3 s in release) is shared by all tests.

use std::path::PathBuf;
use std::sync::OnceLock;

use glam::DVec3;
use icefall::report::bisect::Breakdown;
use icefall::report::summary::{KINDS, order_of};
use icefall::report::{self, Options, Report, Run, synthetic};

struct Shared {
    report: Report,
    dir: PathBuf,
}

fn shared() -> &'static Shared {
    static SHARED: OnceLock<Shared> = OnceLock::new();
    SHARED.get_or_init(|| {
        // In cargo's scratch folder for tests, made afresh each run: a temporary folder held by
        // a static would never be removed (statics are not dropped at exit).
        let dir = PathBuf::from(env!("CARGO_TARGET_TMPDIR")).join("report_conclusions");
        if dir.exists() {
            std::fs::remove_dir_all(&dir).unwrap();
        }
        std::fs::create_dir_all(&dir).unwrap();
        let scene = synthetic::cracked_cube(1.0, DVec3::new(0.0, 0.0, 3.0));
        let options = Options {
            quick: true,
            skip_render: true,
        };
        let report = report::run(&scene, "synthetic cracked cube", &options, &dir).unwrap();
        Shared { report, dir }
    })
}

fn runs(kind: &str, method: &str) -> Vec<Run> {
    let mut r: Vec<Run> = shared()
        .report
        .runs
        .iter()
        .filter(|r| r.kind == kind && r.method == method)
        .cloned()
        .collect();
    r.sort_by(|a, b| b.dt_or_spp.total_cmp(&a.dt_or_spp));
    r
}

fn order(kind: &str, method: &str) -> f64 {
    order_of(&shared().report.runs, kind, method)
        .unwrap_or_else(|| panic!("no fit for {kind} {method}"))
        .slope
}

#[test]
fn first_order_methods_measure_order_one_on_free_flight() {
    // Explicit / semi-implicit Euler miss the parabola by exactly g·t·dt/2: order 1 to ±0.05.
    for method in ["explicit-euler", "semi-implicit-euler"] {
        for kind in ["position_before_impact", "position_flight"] {
            let p = order(kind, method);
            assert!((p - 1.0).abs() < 0.05, "{kind} {method}: order {p}");
        }
    }
}

#[test]
fn rk4_is_exact_on_the_parabola_and_fourth_order_on_the_oscillator() {
    // Free flight: rk4's error is round-off (below 1e-12 m for a 3 m drop), so no order is fitted.
    for kind in ["position_before_impact", "position_flight"] {
        for r in runs(kind, "rk4") {
            assert!(r.error < 1e-12, "{kind} rk4 at dt {}: {}", r.dt_or_spp, r.error);
        }
        assert!(order_of(&shared().report.runs, kind, "rk4").is_none());
    }
    // A non-constant force: orders 1, 1, 4 to ±0.1 (Euler) and ±0.2 (rk4).
    let p = order("oscillator", "rk4");
    assert!((p - 4.0).abs() < 0.2, "rk4 oscillator order {p}");
    for method in ["explicit-euler", "semi-implicit-euler"] {
        let p = order("oscillator", method);
        assert!((p - 1.0).abs() < 0.1, "{method} oscillator order {p}");
    }
}

#[test]
fn rotation_is_second_order_for_every_integrator() {
    // The simulation's implicit-midpoint rotation, whatever the translational integrator: 2 ± 0.15.
    for method in ["explicit-euler", "semi-implicit-euler", "rk4"] {
        let p = order("orientation_flight", method);
        assert!((p - 2.0).abs() < 0.15, "orientation_flight {method}: order {p}");
    }
}

#[test]
fn errors_fall_as_dt_falls() {
    let max_dt = |kind: &str| (KINDS.iter().find(|k| k.kind == kind).unwrap().max_dt)();
    // Smooth kinds: every halving of dt (within the fit range) lowers the error.
    for (kind, methods) in [
        (
            "position_before_impact",
            &["explicit-euler", "semi-implicit-euler"][..],
        ),
        ("position_flight", &["explicit-euler", "semi-implicit-euler"][..]),
        (
            "orientation_flight",
            &["explicit-euler", "semi-implicit-euler", "rk4"][..],
        ),
        (
            "oscillator",
            &["explicit-euler", "semi-implicit-euler", "rk4"][..],
        ),
    ] {
        for method in methods {
            let r: Vec<Run> = runs(kind, method)
                .into_iter()
                .filter(|r| r.dt_or_spp <= max_dt(kind))
                .collect();
            assert!(r.len() >= 4, "{kind} {method}: {} runs", r.len());
            for w in r.windows(2) {
                assert!(
                    w[1].error < w[0].error,
                    "{kind} {method}: {:?} then {:?}",
                    w[0],
                    w[1]
                );
            }
        }
    }
    // After impact, against a reference run at the same clock times: the impact is declared at
    // the end of the step that crosses the impact height, so its time is late by a fraction of dt
    // that jumps about as dt changes. Every integrator, rk4 too, falls to order 1, with a noisy
    // slope: 1 ± 0.35 on the six quick runs (the full report's nine give 1.00 / 0.99 / 1.05).
    for kind in ["position_after_impact", "orientation_after_impact"] {
        for method in ["explicit-euler", "semi-implicit-euler", "rk4"] {
            let p = order(kind, method);
            assert!((p - 1.0).abs() < 0.35, "{kind} {method}: order {p}");
        }
    }
    // With floor contacts the problem is non-smooth (and chaotic on long runs): not monotone step
    // by step, but the finest dt is still better than the coarsest on this short run.
    for kind in ["position_with_contacts", "orientation_with_contacts"] {
        for method in ["explicit-euler", "semi-implicit-euler", "rk4"] {
            let r = runs(kind, method);
            let (coarse, fine) = (r.first().unwrap(), r.last().unwrap());
            assert!(
                fine.error < coarse.error,
                "{kind} {method}: {} -> {}",
                coarse.error,
                fine.error
            );
        }
    }
}

fn row(case: &str, method: &str) -> &'static icefall::report::stability::Row {
    shared()
        .report
        .stability
        .iter()
        .find(|r| r.case == case && r.method.starts_with(method))
        .unwrap_or_else(|| panic!("no stability row {case} / {method}"))
}

#[test]
fn stability_rows_mark_the_known_unstable_combinations() {
    // Explicit Euler on Euler's equations gains energy on a spinning sliver: unbounded at every dt
    // down to 1e-5 s (growth ≈ exp(t·dt·ω²) with ω = 100 rad/s needs dt < 3e-6 for 5 % over 0.6 s).
    for case in ["sliver_intermediate_axis", "spin_1000"] {
        let naive = row(case, "naive-euler-rotation");
        assert!(!naive.drift.bounded(), "{case}: {:?}", naive.drift);
        assert!(
            matches!(naive.breakdown, Breakdown::UnstableThroughout { .. }),
            "{case}: {:?}",
            naive.breakdown
        );
        // icefall's rotation keeps energy, |L| and orthonormality to round-off on the same cases.
        for method in ["explicit-euler", "semi-implicit-euler", "rk4"] {
            let r = row(case, method);
            assert!(r.drift.bounded(), "{case} {method}: {:?}", r.drift);
            assert!(
                r.drift.energy_gain < 1e-10
                    && r.drift.momentum_drift < 1e-10
                    && r.drift.orthonormality < 1e-12,
                "{case} {method}: {:?}",
                r.drift
            );
            assert!(
                matches!(r.breakdown, Breakdown::StableThroughout { .. }),
                "{case} {method}: {:?}",
                r.breakdown
            );
        }
    }
    // Explicit Euler gains ½·m·g²·dt² of energy per free-flight step: with g = 1000 m/s² it is
    // unusable at the default dt = 1/240 s and breaks down between 1e-4 and 1e-2 s; semi-implicit
    // Euler (loses energy) and rk4 (exact) do not.
    let ee = row("gravity_1000", "explicit-euler");
    assert!(
        !ee.drift.bounded() && ee.drift.energy_gain > 0.05,
        "{:?}",
        ee.drift
    );
    match ee.breakdown {
        Breakdown::Between { stable, .. } => assert!((1e-4..1e-2).contains(&stable), "{stable}"),
        other => panic!("{other:?}"),
    }
    for method in ["semi-implicit-euler", "rk4"] {
        assert!(row("gravity_1000", method).drift.bounded(), "{method}");
    }
    // The piece fast enough to cross the floor in one step never ends a step below it.
    for method in ["explicit-euler", "semi-implicit-euler", "rk4"] {
        let r = row("tunnelling", method);
        assert!(r.drift.penetration <= 1e-9, "{method}: {:?}", r.drift);
        assert!(r.drift.bounded(), "{method}");
    }
}

#[test]
fn every_issue_3_case_meets_the_bounds_the_readme_states() {
    // The README: "The only breakdown of the default integrator is explicit Euler's energy gain
    // at dt > 0.022 s, or at dt > 2e-3 s under 1000 m/s² gravity. Everything else stays bounded
    // up to dt = 1/24 s". The quick report's runs are 0.6 s (the 0.022 s breakdown needs the full
    // report's 2 s of flight to pass the 5 % bound), so here: under 1000 m/s² explicit Euler
    // breaks down between 1.5e-3 and 2.5e-3 s, and every other row is bounded at its dt and
    // stable through the whole searched range, up to 1/24 s.
    for case in [
        "dt_1e-5",
        "dt_1/24",
        "sliver_intermediate_axis",
        "spin_1000",
        "gravity_0",
        "gravity_1000",
        "pieces_1mm",
        "pieces_100m",
        "far_from_origin",
        "tunnelling",
    ] {
        for method in ["explicit-euler", "semi-implicit-euler", "rk4"] {
            let r = row(case, method);
            if (case, method) == ("gravity_1000", "explicit-euler") {
                assert!(!r.drift.bounded(), "{:?}", r.drift);
                match r.breakdown {
                    Breakdown::Between { stable, .. } => {
                        assert!((1.5e-3..2.5e-3).contains(&stable), "{stable}")
                    }
                    other => panic!("{case} {method}: {other:?}"),
                }
                continue;
            }
            assert!(r.drift.bounded(), "{case} {method}: {:?}", r.drift);
            match r.breakdown {
                Breakdown::StableThroughout { hi } => assert!(hi >= 1.0 / 24.0, "{case} {method}: {hi}"),
                other => panic!("{case} {method}: {other:?}"),
            }
        }
    }
}

#[test]
fn contact_cases_are_bounded_at_the_default_dt() {
    // The stack, the pile, the fast collision and the slivers, with piece contacts: at
    // dt = 1/240 s no energy gain beyond 5 %, nothing below the floor beyond 1e-3 of the smallest
    // piece, and from 0.25 s after the impact no two pieces overlapping by more than 2 % of it.
    // The stack and the pile do overlap a little (so the measure sees them).
    for case in ["stack", "pile", "fast_collision", "slivers"] {
        for method in ["explicit-euler", "semi-implicit-euler", "rk4"] {
            let r = row(case, method);
            assert!(r.drift.bounded(), "{case} {method}: {:?}", r.drift);
        }
    }
    for case in ["stack", "pile"] {
        assert!(
            row(case, "rk4").drift.overlap > 0.0,
            "{case}: no overlap measured at all"
        );
    }
}

#[test]
fn files_are_written_with_the_documented_columns() {
    let dir = &shared().dir;
    let report = std::fs::read_to_string(dir.join("report.csv")).unwrap();
    let mut lines = report.lines();
    assert_eq!(lines.next(), Some("kind,method,dt_or_spp,wall_seconds,error"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), shared().report.runs.len());
    for r in &rows {
        assert_eq!(r.len(), 5, "{r:?}");
        for x in &r[2..] {
            x.parse::<f64>().unwrap_or_else(|_| panic!("{r:?}"));
        }
    }
    let stability = std::fs::read_to_string(dir.join("stability.csv")).unwrap();
    assert!(stability.starts_with(
        "case,parameters,method,dt,bounded,energy_gain,angular_momentum_drift,orthonormality_error,floor_penetration_m,piece_overlap_m,largest_stable_dt\n"
    ));
    assert_eq!(stability.lines().count(), 1 + shared().report.stability.len());
    for name in ["error_vs_time.png", "error_vs_dt.png"] {
        let img = image::open(dir.join(name)).unwrap();
        assert!(img.width() >= 640 && img.height() >= 480, "{name}");
    }
}
