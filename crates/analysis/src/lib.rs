//! The analysis stage: summary statistics of recorded series and SVG line charts of them
//! (plotters), for the thesis's figures and for match reports, and [`stats`], the match
//! statistics calculator of Appendix C (spec `system.md` §2.6).
//!
//! Downstream of everything else: it takes plain numbers, never a stage's internals.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod chart_spec;
pub mod charts;
mod error;
pub mod recording;
pub mod stats;

pub use error::Error;

use plotters::prelude::*;
use std::path::Path;

/// One named line.
#[derive(Debug, Clone, PartialEq)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// (x, y) points in order; non-finite points are skipped.
    pub points: Vec<(f64, f64)>,
}

impl Series {
    /// A series from y values at x = first_x, first_x + 1, …
    pub fn indexed(name: &str, first_x: f64, ys: &[f64]) -> Self {
        Series {
            name: name.to_string(),
            points: ys
                .iter()
                .enumerate()
                .map(|(i, y)| (first_x + i as f64, *y))
                .collect(),
        }
    }
}

/// One chart panel: a title, an axis label and its lines.
#[derive(Debug, Clone, PartialEq)]
pub struct Panel {
    /// Caption.
    pub title: String,
    /// y-axis label.
    pub y_label: String,
    /// Lines.
    pub series: Vec<Series>,
}

/// Mean of the finite values (NaN when there are none).
pub fn mean(v: &[f64]) -> f64 {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if f.is_empty() {
        f64::NAN
    } else {
        f.iter().sum::<f64>() / f.len() as f64
    }
}

/// Sample standard deviation (n − 1) of the finite values (NaN with fewer than two).
pub fn sample_std(v: &[f64]) -> f64 {
    let f: Vec<f64> = v.iter().copied().filter(|x| x.is_finite()).collect();
    if f.len() < 2 {
        return f64::NAN;
    }
    let m = mean(&f);
    (f.iter().map(|x| (x - m) * (x - m)).sum::<f64>() / (f.len() - 1) as f64).sqrt()
}

fn bounds(p: &Panel) -> (f64, f64, f64, f64) {
    let pts = p
        .series
        .iter()
        .flat_map(|s| s.points.iter())
        .filter(|(x, y)| x.is_finite() && y.is_finite());
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for &(x, y) in pts {
        x0 = x0.min(x);
        x1 = x1.max(x);
        y0 = y0.min(y);
        y1 = y1.max(y);
    }
    if x0 > x1 {
        return (0.0, 1.0, 0.0, 1.0);
    }
    if x1 - x0 < 1e-12 {
        x1 = x0 + 1.0;
    }
    let pad = ((y1 - y0) * 0.08).max(1e-9);
    (x0, x1, y0 - pad, y1 + pad)
}

/// Writes `panels` stacked vertically into one SVG file.
pub fn panels_svg(path: &Path, x_label: &str, panels: &[Panel]) -> Result<(), Error> {
    let err = |e: &dyn std::fmt::Display| Error::Draw {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let height = 260 * panels.len().max(1) as u32;
    let root = SVGBackend::new(path, (900, height)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let areas = root.split_evenly((panels.len().max(1), 1));
    for (area, p) in areas.iter().zip(panels) {
        let (x0, x1, y0, y1) = bounds(p);
        let mut chart = ChartBuilder::on(area)
            .caption(&p.title, ("sans-serif", 16))
            .margin(8)
            .x_label_area_size(32)
            .y_label_area_size(60)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(&p.y_label)
            .draw()
            .map_err(|e| err(&e))?;
        for (i, s) in p.series.iter().enumerate() {
            let colour = Palette99::pick(i).to_rgba();
            let pts: Vec<(f64, f64)> = s
                .points
                .iter()
                .copied()
                .filter(|(x, y)| x.is_finite() && y.is_finite())
                .collect();
            chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                .map_err(|e| err(&e))?
                .label(s.name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics() {
        // Table 5.6's "Without Filter" column: mean 158.19, sample SD 0.424913.
        let runs = [
            158.43, 157.96, 158.89, 158.08, 157.67, 157.78, 158.14, 158.66, 158.55, 157.72,
        ];
        assert!((mean(&runs) - 158.188).abs() < 1e-9);
        assert!((sample_std(&runs) - 0.424913).abs() < 1e-6);
        assert!(mean(&[]).is_nan() && sample_std(&[1.0]).is_nan());
    }

    #[test]
    fn writes_an_svg_with_every_series() {
        let dir = std::env::temp_dir().join(format!("robosoc-analysis-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("chart.svg");
        let panel = Panel {
            title: "Variation".into(),
            y_label: "mm".into(),
            series: vec![
                Series::indexed("raw", 0.0, &[0.1, -0.2, 0.3]),
                Series::indexed("filtered", 0.0, &[0.05, f64::NAN, 0.1]),
            ],
        };
        panels_svg(&p, "frame", &[panel.clone(), panel]).unwrap();
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(
            text.starts_with("<svg") && text.contains("filtered") && text.contains("Variation")
        );
        let _ = std::fs::remove_dir_all(&dir);
        // An unwritable path is an error, not a panic.
        assert!(panels_svg(Path::new("/nonexistent/dir/x.svg"), "x", &[]).is_err());
    }
}
