//! `icefall report`: how accurate the numerics are for what they cost, and where they break.
//!
//! * [`sim_error`]: error of each integrator against its wall time over a range of dt, before
//!   impact (exact parabola), in the smooth post-impact flight, and after impact (non-smooth), plus
//!   the integrators on a harmonic oscillator, where rk4 is not exact.
//! * [`stability`]: the stiff and extreme cases of the simulation issue, one named row per case
//!   and method: bounded or not, drift measures, largest stable dt by [`bisect`]ion.
//! * [`render_error`]: relative MSE of the path tracer against a high-spp render, over spp.
//! * [`order`] fits the convergence orders, [`plot`] draws the log-log PNGs, [`csv`] writes the
//!   tables, [`reference`] holds the closed forms, [`synthetic`] builds scenes in code.

pub mod bisect;
pub mod csv;
pub mod order;
pub mod plot;
pub mod reference;
pub mod render_error;
pub mod sim_error;
pub mod stability;
pub mod summary;
pub mod synthetic;

use std::path::{Path, PathBuf};

use plotters::prelude::SeriesLabelPosition;

use crate::scene::Scene;
use crate::sim::{SimError, SimParams};

/// One measured run: a row of `report.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub kind: &'static str,
    pub method: &'static str,
    /// The time step (s) of a simulation run, the samples per pixel of a render.
    pub dt_or_spp: f64,
    pub wall_seconds: f64,
    pub error: f64,
}

/// How much to measure.
#[derive(Debug, Clone)]
pub struct Options {
    /// Short runs and coarse bisection, for the test suite (seconds instead of minutes).
    pub quick: bool,
    /// Leave the rendering part out.
    pub skip_render: bool,
}

/// Everything the report measured.
#[derive(Debug, Clone)]
pub struct Report {
    /// What was measured on (file or "synthetic cracked cube") and how many pieces.
    pub scene: String,
    pub pieces: usize,
    pub sim: sim_error::Sweep,
    pub runs: Vec<Run>,
    pub stability: Vec<stability::Row>,
    pub render: render_error::Sweep,
    /// Why the rendering part is missing, when it is.
    pub render_skipped: Option<String>,
    /// The files written.
    pub files: Vec<PathBuf>,
}

#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Sim(#[from] SimError),
    #[error("{0}: cannot write: {1}")]
    Write(String, String),
}

/// The sweeps for a full or a quick report.
pub fn sim_sweep(quick: bool) -> sim_error::Sweep {
    if quick {
        sim_error::Sweep {
            substeps: vec![1, 2, 4, 8, 16, 32],
            duration: 1.2,
            refine: 8,
        }
    } else {
        sim_error::Sweep {
            // 10 is the default (dt = 1/240 s), the rest powers of two.
            substeps: vec![1, 2, 4, 8, 10, 16, 32, 64, 128, 256],
            duration: 2.0,
            refine: 8,
        }
    }
}

/// The `icefall render` defaults (16:9, max depth 16) at 128x72 (40x24 in quick mode), and a
/// 1024-spp reference: the rendering part then takes about a minute on two cores.
pub fn render_sweep(quick: bool) -> render_error::Sweep {
    let (width, height, spp, reference_spp) = if quick {
        (40, 24, vec![1, 2, 4, 8], 128)
    } else {
        (128, 72, vec![1, 2, 4, 8, 16, 32, 64], 1024)
    };
    render_error::Sweep {
        width,
        height,
        max_depth: 16,
        seed: 0,
        spp,
        reference_spp,
    }
}

/// Measures everything on `scene` (named `label`) and writes the files into `out`.
pub fn run(scene: &Scene, label: &str, options: &Options, out: &Path) -> Result<Report, ReportError> {
    // The integrators' error and order are measured on the pieces' own motion (flight, the
    // floor): contacts between pieces make the runs chaotic, so no two step sizes could be
    // compared. The stability table has its own cases.
    let params = SimParams {
        piece_contacts: false,
        ..SimParams::default()
    };
    let pieces = crate::sim::World::from_scene(scene, &params)?.bodies().len();
    let sim = sim_sweep(options.quick);
    let mut runs = sim_error::sweep(scene, &params, &sim)?;
    let cases = stability::cases(scene, options.quick);
    let rows = stability::table(&cases, if options.quick { 0.25 } else { 0.02 })?;
    let render = render_sweep(options.quick);
    let render_skipped = if options.skip_render {
        Some("left out (--no-render)".to_string())
    } else {
        // A bare scene (no camera or no lights) gets what `icefall render` gives it.
        let mut still = scene.clone();
        let aspect = f64::from(render.width) / f64::from(render.height);
        let completed = if still.camera.is_none() || still.lights.is_empty() {
            crate::anim::defaults::complete_still(&mut still, aspect)
                .map(|_| ())
                .map_err(|e| e.to_string())
        } else {
            Ok(())
        };
        match completed.and_then(|()| render_error::sweep(&still, &render).map_err(|e| e.to_string())) {
            Ok(r) => {
                runs.extend(r);
                None
            }
            Err(e) => Some(format!("left out: {e}")),
        }
    };
    let mut report = Report {
        scene: label.to_string(),
        pieces,
        sim,
        runs,
        stability: rows,
        render,
        render_skipped,
        files: Vec::new(),
    };
    report.files = write_files(&report, out)?;
    Ok(report)
}

fn write(path: &Path, bytes: &[u8]) -> Result<PathBuf, ReportError> {
    crate::output::write_atomic(path, bytes)
        .map_err(|e| ReportError::Write(path.display().to_string(), e.to_string()))?;
    Ok(path.to_path_buf())
}

fn write_files(report: &Report, out: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let mut files = Vec::new();
    let runs = report.runs.iter().map(|r| {
        vec![
            r.kind.to_string(),
            r.method.to_string(),
            csv::number(r.dt_or_spp),
            csv::number(r.wall_seconds),
            csv::number(r.error),
        ]
    });
    let text = csv::table(&["kind", "method", "dt_or_spp", "wall_seconds", "error"], runs);
    files.push(write(&out.join("report.csv"), text.as_bytes())?);
    files.push(write(
        &out.join("stability.csv"),
        summary::stability_csv(&report.stability).as_bytes(),
    )?);
    for (name, x_is_time) in [("error_vs_time.png", true), ("error_vs_dt.png", false)] {
        let path = out.join(name);
        // Errors fall with time and rise with dt: put the legend where the lines are not.
        let legend = if x_is_time {
            SeriesLabelPosition::UpperRight
        } else {
            SeriesLabelPosition::UpperLeft
        };
        plot::write_loglog_png(&path, &summary::panels(&report.runs, x_is_time), 2, legend)
            .map_err(|e| ReportError::Write(path.display().to_string(), e))?;
        files.push(path);
    }
    Ok(files)
}
