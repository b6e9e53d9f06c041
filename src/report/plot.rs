//! Log-log line plots to PNG with plotters: one panel per measured quantity, one labelled line per
//! method, a legend. Text is drawn with DejaVu Sans Mono, compiled into the binary (its licence,
//! beside the font file, allows that), so a plot needs no system fonts.

use std::path::Path;
use std::sync::Once;

use plotters::prelude::*;

/// One labelled line: points `(x, y)`; those with a non-positive or non-finite coordinate cannot be
/// drawn on a log scale and are left out (the CSV keeps them).
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    pub label: String,
    pub points: Vec<(f64, f64)>,
}

/// One log-log chart.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    pub title: String,
    pub x_label: String,
    pub y_label: String,
    pub series: Vec<Series>,
}

/// Size of one panel in pixels.
const PANEL_W: u32 = 640;
const PANEL_H: u32 = 480;

static FONT_BYTES: &[u8] = include_bytes!("fonts/DejaVuSansMono.ttf");

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bytes are a valid TrueType file compiled in; failing here would be a build defect.
        if plotters::style::register_font("sans-serif", FontStyle::Normal, FONT_BYTES).is_err() {
            panic!("the bundled DejaVu Sans Mono font does not parse");
        }
    });
}

/// Renders `panels` on a grid of `columns` columns and writes the PNG atomically to `path`.
pub fn write_loglog_png(
    path: &Path,
    panels: &[Panel],
    columns: usize,
    legend: SeriesLabelPosition,
) -> Result<(), String> {
    let columns = columns.clamp(1, panels.len().max(1));
    let rows = panels.len().div_ceil(columns).max(1);
    let (w, h) = (PANEL_W * columns as u32, PANEL_H * rows as u32);
    let mut rgb = vec![0u8; (w * h * 3) as usize];
    {
        register_font();
        let root = BitMapBackend::with_buffer(&mut rgb, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let areas = root.split_evenly((rows, columns));
        for (panel, area) in panels.iter().zip(areas.iter()) {
            draw_panel(area, panel, legend.clone()).map_err(|e| format!("plot {:?}: {e}", panel.title))?;
        }
        root.present().map_err(|e| e.to_string())?;
    }
    let image = image::RgbImage::from_raw(w, h, rgb).ok_or("plot buffer has the wrong size")?;
    let mut png = Vec::new();
    image
        .write_to(&mut std::io::Cursor::new(&mut png), image::ImageFormat::Png)
        .map_err(|e| e.to_string())?;
    crate::output::write_atomic(path, &png).map_err(|e| format!("{}: {e}", path.display()))
}

/// The drawable points of a series.
fn drawable(points: &[(f64, f64)]) -> Vec<(f64, f64)> {
    points
        .iter()
        .copied()
        .filter(|&(x, y)| x.is_finite() && y.is_finite() && x > 0.0 && y > 0.0)
        .collect()
}

/// A log-scale range covering `values`, widened by a quarter decade at each end.
fn log_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = values.fold((f64::INFINITY, 0.0_f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    if !lo.is_finite() || hi <= 0.0 {
        return (0.1, 10.0);
    }
    let pad = 10f64.powf(0.25);
    let (lo, hi) = (lo / pad, hi * pad);
    if hi / lo < 10.0 {
        (lo / 3.0, hi * 3.0)
    } else {
        (lo, hi)
    }
}

/// Tick labels at powers of ten only (a log axis puts ticks at 1..9 × 10ᵏ, too many to read).
fn decade_label(v: &f64) -> String {
    let mantissa = v / 10f64.powf(v.log10().floor());
    if (mantissa - 1.0).abs() < 1e-6 || (mantissa - 10.0).abs() < 1e-5 {
        format!("{v:.0e}")
    } else {
        String::new()
    }
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    panel: &Panel,
    legend: SeriesLabelPosition,
) -> Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let series: Vec<(&str, Vec<(f64, f64)>)> = panel
        .series
        .iter()
        .map(|s| (s.label.as_str(), drawable(&s.points)))
        .collect();
    let all = || series.iter().flat_map(|(_, p)| p.iter().copied());
    let (x0, x1) = log_range(all().map(|p| p.0));
    let (y0, y1) = log_range(all().map(|p| p.1));
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 17))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
    chart
        .configure_mesh()
        .x_desc(&panel.x_label)
        .y_desc(&panel.y_label)
        .x_label_formatter(&decade_label)
        .y_label_formatter(&decade_label)
        .light_line_style(RGBColor(235, 235, 235))
        .label_style(("sans-serif", 13))
        .draw()?;
    for (i, (label, points)) in series.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba().stroke_width(2);
        chart
            .draw_series(LineSeries::new(points.iter().copied(), color))?
            .label(*label)
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        chart.draw_series(points.iter().map(|&p| Circle::new(p, 3, color.filled())))?;
    }
    chart
        .configure_series_labels()
        .position(legend)
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()?;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_a_png_with_lines_and_text() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("p.png");
        let line = |label: &str, p: i32| Series {
            label: label.into(),
            points: (0..5)
                .map(|k| {
                    let dt = 0.1 / 2f64.powi(k);
                    (dt, dt.powi(p))
                })
                .chain([(0.0, 1.0), (0.1, f64::NAN)])
                .collect(),
        };
        let panel = Panel {
            title: "error vs dt".into(),
            x_label: "dt [s]".into(),
            y_label: "error [m]".into(),
            series: vec![line("order 1", 1), line("order 4", 4)],
        };
        write_loglog_png(&path, &[panel.clone(), panel], 2, SeriesLabelPosition::UpperLeft).unwrap();
        let img = image::open(&path).unwrap().to_rgb8();
        assert_eq!(img.dimensions(), (2 * PANEL_W, PANEL_H));
        // Something other than white was drawn, in more than one colour (lines, text, axes).
        let mut colours: Vec<[u8; 3]> = img
            .pixels()
            .map(|p| p.0)
            .filter(|c| *c != [255, 255, 255])
            .collect();
        colours.sort();
        colours.dedup();
        assert!(colours.len() > 20, "{} colours", colours.len());
    }

    #[test]
    fn log_range_pads_and_survives_empty_input() {
        let (lo, hi) = log_range([1e-3, 1e-1].into_iter());
        assert!(lo < 1e-3 && hi > 1e-1 && hi / lo < 1e3);
        assert_eq!(log_range(std::iter::empty()), (0.1, 10.0));
    }
}
