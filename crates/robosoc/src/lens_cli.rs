//! `robosoc vision calibrate IMAGE --landmarks FILE`: the landmark fit, landmark by landmark.

use crate::failure::{runtime, Failure};
use robosoc_vision::files::LandmarksFile;
use std::path::Path;

/// Fits the landmarks file to the picture and reports it (text or JSON); writes the lens in
/// OpenCV's form and the check picture when asked.
pub(crate) fn fit(
    img: &image::RgbImage,
    path: &Path,
    opencv_out: Option<&Path>,
    annotate: Option<&Path>,
    json: bool,
) -> Result<(), Failure> {
    let file = LandmarksFile::load(path)?;
    let (w, h) = img.dimensions();
    let (cal, field) = file.fit(path, w, h)?;
    let checks = file.check_residuals(path, &cal, &field)?;
    let known = robosoc_vision::calibrate::landmarks(&field);
    let position = |name: &str| {
        known
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, p)| [p.x, p.y])
    };
    let l = &cal.lens;
    if let Some(p) = opencv_out {
        robosoc_vision::opencv::write(p, l, w, h)?;
    }
    if let Some(p) = annotate {
        let mut pic = img.clone();
        robosoc_vision::annotate::calibration(&mut pic, &cal, &field);
        pic.save(p)
            .map_err(|e| runtime(format!("cannot write {}: {e}", p.display())))?;
    }
    if json {
        let rows = |res: &[robosoc_vision::calibrate::Residual],
                    pts: &[robosoc_vision::files::LandmarkPoint]| {
            res.iter()
                .map(|r| {
                    serde_json::json!({
                        "name": pts[r.index].name,
                        "field": position(&pts[r.index].name),
                        "pixel": r.pixel,
                        "predicted": r.predicted,
                        "pixel_error": r.pixel_error,
                        "floor_error_mm": r.floor_error * 1000.0,
                    })
                })
                .collect::<Vec<_>>()
        };
        let (k, d) = l.opencv();
        let v = serde_json::json!({
            "image": [w, h],
            "landmarks": rows(&cal.residuals, &file.points),
            "checks": rows(&checks, &file.checks),
            "rms_pixels": cal.rms_pixels,
            "rms_floor_mm": cal.rms_error * 1000.0,
            "fitted": cal.fitted,
            "lens": l,
            "camera_matrix": k,
            "dist_coeffs": d,
            "warnings": cal.warnings,
        });
        println!("{v}");
    } else {
        println!(
            "{} landmarks on {}×{} ({}), fitted: homography{}",
            cal.residuals.len(),
            w,
            h,
            file.field,
            cal.fitted
                .iter()
                .map(|t| format!(", {t:?}").to_lowercase())
                .collect::<String>()
        );
        println!(
            "  #  landmark                    pixel              fit                 px     mm"
        );
        let row = |r: &robosoc_vision::calibrate::Residual, name: &str| {
            println!(
                "{:>3}  {:<26} ({:>7.1}, {:>6.1})  ({:>7.1}, {:>6.1})  {:>5.2}  {:>5.1}",
                r.index,
                name,
                r.pixel[0],
                r.pixel[1],
                r.predicted[0],
                r.predicted[1],
                r.pixel_error,
                r.floor_error * 1000.0
            )
        };
        for r in &cal.residuals {
            row(r, &file.points[r.index].name);
        }
        println!(
            "RMS {:.2} px, {:.1} mm on the floor; max {:.2} px",
            cal.rms_pixels,
            cal.rms_error * 1000.0,
            cal.residuals
                .iter()
                .map(|r| r.pixel_error)
                .fold(0.0, f64::max)
        );
        if !checks.is_empty() {
            println!("held out of the fit (checks):");
            for r in &checks {
                row(r, &file.checks[r.index].name);
            }
            let rms = (checks.iter().map(|r| r.floor_error.powi(2)).sum::<f64>()
                / checks.len() as f64)
                .sqrt();
            println!(
                "checks: RMS {:.1} mm on the floor, max {:.1} mm",
                rms * 1000.0,
                checks.iter().map(|r| r.floor_error).fold(0.0, f64::max) * 1000.0
            );
        }
        println!(
            "lens: fx {:.1} fy {:.1} cx {:.1} cy {:.1}  k1 {:.5} k2 {:.5} k3 {:.5}  p1 {:.6} p2 {:.6}",
            l.fx, l.fy, l.cx, l.cy, l.k1, l.k2, l.k3, l.p1, l.p2
        );
        if let Some(p) = opencv_out {
            println!(
                "OpenCV camera matrix and distortion coefficients → {}",
                p.display()
            );
        }
        if let Some(p) = annotate {
            println!("check picture → {}", p.display());
        }
    }
    for warning in &cal.warnings {
        eprintln!("warning: {warning}");
    }
    Ok(())
}
