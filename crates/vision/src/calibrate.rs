//! Image → field coordinates from field landmarks (spec `vision.md` §2 note: "real scales come
//! from calibration"): a planar homography fitted to at least four landmarks by the normalised
//! DLT (SVD from nalgebra), an optional radial distortion term fitted by 1-D search on the
//! reprojection error, height correction for markers above the floor, and the inverse mapping
//! (field → pixel) for drawing and for prediction windows.

use nalgebra::{DMatrix, Matrix3, Vector3};
use robosoc_geom::{FieldGeometry, Vec2};
use serde::{Deserialize, Serialize};

use crate::Error;

/// A landmark seen in the image.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Correspondence {
    /// Pixel position.
    pub pixel: [f64; 2],
    /// Field position (m).
    pub field: Vec2,
}

/// The named field landmarks: corner-triangle vertices, centre-line ends, goal posts, centre.
pub fn landmarks(f: &FieldGeometry) -> Vec<(String, Vec2)> {
    let (hl, hw, c, gw) = (
        f.half_length(),
        f.half_width(),
        f.corner,
        f.goal_width / 2.0,
    );
    let mut out = vec![("centre".to_string(), Vec2::ZERO)];
    for (sx, xs) in [(1.0, "right"), (-1.0, "left")] {
        for (sy, ys) in [(1.0, "top"), (-1.0, "bottom")] {
            out.push((
                format!("{xs}-{ys}-corner-end"),
                Vec2::new(sx * hl, sy * (hw - c)),
            ));
            out.push((
                format!("{xs}-{ys}-corner-side"),
                Vec2::new(sx * (hl - c), sy * hw),
            ));
            out.push((format!("{xs}-{ys}-post"), Vec2::new(sx * hl, sy * gw)));
        }
    }
    out.push(("centre-line-top".into(), Vec2::new(0.0, hw)));
    out.push(("centre-line-bottom".into(), Vec2::new(0.0, -hw)));
    out
}

/// What a landmark of [`landmarks`] is, in words a user finds on the field: `right` is the +x
/// end, `top` the +y side (field coordinates; where they are in the picture depends on the
/// camera).
pub fn describe_landmark(name: &str) -> String {
    let side = |s: &str| match s {
        "right" => "the right (+x) end",
        "left" => "the left (−x) end",
        "top" => "the top (+y) side",
        _ => "the bottom (−y) side",
    };
    let parts: Vec<&str> = name.split('-').collect();
    match parts.as_slice() {
        ["centre"] => "the centre spot".into(),
        ["centre", "line", s] => format!("where the centre line meets the wall on {}", side(s)),
        [x, y, "corner", "end"] => format!(
            "the corner triangle at {} and {}: its vertex on the end wall",
            side(x),
            side(y)
        ),
        [x, y, "corner", "side"] => format!(
            "the corner triangle at {} and {}: its vertex on the side wall",
            side(x),
            side(y)
        ),
        [x, y, "post"] => format!(
            "the goal post at {}, on {} (where the goal line meets the goal mouth)",
            side(x),
            side(y)
        ),
        _ => "not a landmark".into(),
    }
}

/// A fitted image ↔ field mapping.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// Homography from undistorted pixels to floor metres (row-major 3 × 3).
    pub h: [[f64; 3]; 3],
    /// Radial distortion k1 about the image centre (half-diagonal-normalised radius).
    pub k1: f64,
    /// Image centre x (px).
    pub cx: f64,
    /// Image centre y (px).
    pub cy: f64,
    /// Camera height above the floor (m), for markers above the floor.
    pub camera_height: f64,
    /// Floor point under the camera (m).
    pub nadir: Vec2,
    /// RMS reprojection error of the fit (m on the floor).
    pub rms_error: f64,
}

fn to_m(h: &[[f64; 3]; 3]) -> Matrix3<f64> {
    Matrix3::new(
        h[0][0], h[0][1], h[0][2], h[1][0], h[1][1], h[1][2], h[2][0], h[2][1], h[2][2],
    )
}

fn apply(h: &Matrix3<f64>, x: f64, y: f64) -> [f64; 2] {
    let v = h * Vector3::new(x, y, 1.0);
    [v.x / v.z, v.y / v.z]
}

/// Hartley normalisation: centroid to the origin, mean distance √2.
fn normaliser(pts: &[[f64; 2]]) -> Matrix3<f64> {
    let n = pts.len() as f64;
    let (mx, my) = pts
        .iter()
        .fold((0.0, 0.0), |a, p| (a.0 + p[0] / n, a.1 + p[1] / n));
    let d = pts
        .iter()
        .map(|p| (p[0] - mx).hypot(p[1] - my))
        .sum::<f64>()
        / n;
    let s = if d > 0.0 {
        std::f64::consts::SQRT_2 / d
    } else {
        1.0
    };
    Matrix3::new(s, 0.0, -s * mx, 0.0, s, -s * my, 0.0, 0.0, 1.0)
}

/// Fits a homography src → dst by the normalised DLT.
pub fn fit_homography(src: &[[f64; 2]], dst: &[[f64; 2]]) -> Result<Matrix3<f64>, Error> {
    if src.len() < 4 || src.len() != dst.len() {
        return Err(Error::TooFewPoints(src.len().min(dst.len())));
    }
    let (ts, td) = (normaliser(src), normaliser(dst));
    let mut a = DMatrix::<f64>::zeros(2 * src.len().max(5), 9);
    for (i, (s, d)) in src.iter().zip(dst).enumerate() {
        let p = ts * Vector3::new(s[0], s[1], 1.0);
        let q = td * Vector3::new(d[0], d[1], 1.0);
        let (x, y, u, v) = (p.x, p.y, q.x, q.y);
        let r = [
            [-x, -y, -1.0, 0.0, 0.0, 0.0, u * x, u * y, u],
            [0.0, 0.0, 0.0, -x, -y, -1.0, v * x, v * y, v],
        ];
        for (k, row) in r.iter().enumerate() {
            for (j, val) in row.iter().enumerate() {
                a[(2 * i + k, j)] = *val;
            }
        }
    }
    let svd = a.svd(false, true);
    let vt = svd.v_t.ok_or(Error::SvdFailed)?;
    let (idx, _) = svd
        .singular_values
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .ok_or(Error::SvdFailed)?;
    let mut sv: Vec<f64> = svd.singular_values.iter().copied().collect();
    sv.sort_by(|a, b| a.total_cmp(b));
    // A unique homography leaves a one-dimensional null space: the second smallest singular
    // value must be clearly non-zero (collinear or repeated landmarks fail here).
    if sv.len() < 9 || sv[1] < 1e-9 * sv[sv.len() - 1] {
        return Err(Error::DegenerateLandmarks {
            detail: " (collinear or repeated points)",
        });
    }
    let h = vt.row(idx);
    let hn = Matrix3::new(h[0], h[1], h[2], h[3], h[4], h[5], h[6], h[7], h[8]);
    let tdi = td
        .try_inverse()
        .ok_or(Error::DegenerateLandmarks { detail: "" })?;
    let m = tdi * hn * ts;
    if m[(2, 2)].abs() < 1e-15 {
        return Err(Error::DegenerateLandmarks {
            detail: " (collinear points?)",
        });
    }
    Ok(m / m[(2, 2)])
}

impl Calibration {
    fn undistort(&self, px: [f64; 2]) -> [f64; 2] {
        if self.k1 == 0.0 {
            return px;
        }
        let hd2 = self.cx.powi(2) + self.cy.powi(2);
        let (dx, dy) = (px[0] - self.cx, px[1] - self.cy);
        let rd = ((dx * dx + dy * dy) / hd2).sqrt();
        if rd == 0.0 {
            return px;
        }
        let mut r = rd;
        for _ in 0..20 {
            r -= (r * (1.0 + self.k1 * r * r) - rd) / (1.0 + 3.0 * self.k1 * r * r);
        }
        [self.cx + dx * r / rd, self.cy + dy * r / rd]
    }

    fn distort(&self, u: [f64; 2]) -> [f64; 2] {
        let hd2 = self.cx.powi(2) + self.cy.powi(2);
        let (dx, dy) = (u[0] - self.cx, u[1] - self.cy);
        let f = 1.0 + self.k1 * (dx * dx + dy * dy) / hd2;
        [self.cx + dx * f, self.cy + dy * f]
    }

    /// Fits the mapping to landmarks; with `fit_distortion`, also k1 (within ±0.3).
    pub fn fit(
        pairs: &[Correspondence],
        width: u32,
        height: u32,
        camera_height: f64,
        fit_distortion: bool,
    ) -> Result<Self, Error> {
        let (cx, cy) = ((width as f64 - 1.0) / 2.0, (height as f64 - 1.0) / 2.0);
        let solve = |k1: f64| -> Result<Calibration, Error> {
            let mut c = Calibration {
                h: [[0.0; 3]; 3],
                k1,
                cx,
                cy,
                camera_height,
                nadir: Vec2::ZERO,
                rms_error: 0.0,
            };
            let src: Vec<[f64; 2]> = pairs.iter().map(|p| c.undistort(p.pixel)).collect();
            let dst: Vec<[f64; 2]> = pairs.iter().map(|p| [p.field.x, p.field.y]).collect();
            let m = fit_homography(&src, &dst)?;
            for i in 0..3 {
                for j in 0..3 {
                    c.h[i][j] = m[(i, j)];
                }
            }
            c.nadir = c.pixel_to_floor([cx, cy]);
            let se: f64 = pairs
                .iter()
                .map(|p| c.pixel_to_floor(p.pixel).distance(p.field).powi(2))
                .sum();
            c.rms_error = (se / pairs.len() as f64).sqrt();
            Ok(c)
        };
        let mut best = solve(0.0)?;
        if fit_distortion {
            // Golden-section search on k1.
            let (mut a, mut b) = (-0.3f64, 0.3f64);
            let g = (5f64.sqrt() - 1.0) / 2.0;
            for _ in 0..60 {
                let (c1, c2) = (b - g * (b - a), a + g * (b - a));
                let (e1, e2) = (solve(c1)?.rms_error, solve(c2)?.rms_error);
                if e1 < e2 {
                    b = c2;
                } else {
                    a = c1;
                }
            }
            let c = solve((a + b) / 2.0)?;
            if c.rms_error < best.rms_error {
                best = c;
            }
        }
        Ok(best)
    }

    /// A flat scene with no field in view (a tag sheet, a bench test): `px_per_m` pixels per
    /// metre, the image centre at the origin, +x to the right and +y up, no parallax.
    pub fn flat(width: u32, height: u32, px_per_m: f64) -> Result<Self, Error> {
        if !(px_per_m.is_finite() && px_per_m > 0.0) {
            return Err(Error::BadInput(format!(
                "the scale must be a positive number of pixels per metre, got {px_per_m}"
            )));
        }
        let (cx, cy) = ((width as f64 - 1.0) / 2.0, (height as f64 - 1.0) / 2.0);
        let s = 1.0 / px_per_m;
        Ok(Calibration {
            h: [[s, 0.0, -cx * s], [0.0, -s, cy * s], [0.0, 0.0, 1.0]],
            k1: 0.0,
            cx,
            cy,
            camera_height: 1e9,
            nadir: Vec2::ZERO,
            rms_error: 0.0,
        })
    }

    /// Pixel → floor point (m).
    pub fn pixel_to_floor(&self, px: [f64; 2]) -> Vec2 {
        let u = self.undistort(px);
        let p = apply(&to_m(&self.h), u[0], u[1]);
        Vec2::new(p[0], p[1])
    }

    /// Pixel → field point of a marker `z` metres above the floor (parallax towards the nadir).
    pub fn pixel_to_plane(&self, px: [f64; 2], z: f64) -> Vec2 {
        let p = self.pixel_to_floor(px);
        self.nadir + (p - self.nadir) * ((self.camera_height - z) / self.camera_height)
    }

    /// Field point at height `z` → pixel.
    pub fn field_to_pixel(&self, p: Vec2, z: f64) -> [f64; 2] {
        let floor = self.nadir + (p - self.nadir) * (self.camera_height / (self.camera_height - z));
        let inv = to_m(&self.h)
            .try_inverse()
            .unwrap_or_else(Matrix3::identity);
        self.distort(apply(&inv, floor.x, floor.y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_landmark_is_described() {
        let f = robosoc_geom::FieldPreset::Vsss3v3.geometry();
        for (name, _) in landmarks(&f) {
            let d = describe_landmark(&name);
            assert_ne!(d, "not a landmark", "{name}");
        }
        assert_eq!(
            describe_landmark("left-top-corner-end"),
            "the corner triangle at the left (−x) end and the top (+y) side: its vertex on the end wall"
        );
    }
    use robosoc_geom::{FieldPreset, PinholeCamera};

    fn cam(k1: f64) -> PinholeCamera {
        PinholeCamera {
            width: 640,
            height: 480,
            focal_px: 300.0,
            cx: 319.5,
            cy: 239.5,
            height_m: 2.0,
            k1,
            x0: 0.0,
        }
    }

    fn pairs(c: &PinholeCamera, noise: f64) -> Vec<Correspondence> {
        let f = FieldPreset::Vsss3v3.geometry();
        landmarks(&f)
            .into_iter()
            .enumerate()
            .map(|(i, (_, p))| {
                let mut px = c.project(p, 0.0);
                // Deterministic pseudo-noise.
                px[0] += noise * ((i * 7919 % 13) as f64 / 6.0 - 1.0);
                px[1] += noise * ((i * 104729 % 11) as f64 / 5.0 - 1.0);
                Correspondence {
                    pixel: px,
                    field: p,
                }
            })
            .collect()
    }

    #[test]
    fn homography_recovers_an_ideal_camera_exactly() {
        let c = cam(0.0);
        let cal = Calibration::fit(&pairs(&c, 0.0), 640, 480, 2.0, false).unwrap();
        assert!(cal.rms_error < 1e-9, "{}", cal.rms_error);
        for &(x, y, z) in &[(0.3, 0.2, 0.0), (-0.6, -0.5, 0.075), (0.7, 0.0, 0.02)] {
            let p = Vec2::new(x, y);
            let px = c.project(p, z);
            assert!(cal.pixel_to_plane(px, z).distance(p) < 1e-6);
            let back = cal.field_to_pixel(p, z);
            assert!((back[0] - px[0]).hypot(back[1] - px[1]) < 1e-6);
        }
    }

    #[test]
    fn distortion_is_fitted_and_noise_stays_small() {
        let c = cam(-0.08);
        let plain = Calibration::fit(&pairs(&c, 0.0), 640, 480, 2.0, false).unwrap();
        let cal = Calibration::fit(&pairs(&c, 0.0), 640, 480, 2.0, true).unwrap();
        assert!((cal.k1 + 0.08).abs() < 1e-3, "k1 = {}", cal.k1);
        assert!(cal.rms_error < plain.rms_error / 10.0);
        let noisy = Calibration::fit(&pairs(&c, 0.3), 640, 480, 2.0, true).unwrap();
        let p = Vec2::new(0.5, -0.4);
        assert!(noisy.pixel_to_floor(c.project(p, 0.0)).distance(p) < 0.003);
    }

    #[test]
    fn too_few_or_degenerate_points_are_errors() {
        let c = cam(0.0);
        let few = &pairs(&c, 0.0)[..3];
        assert!(Calibration::fit(few, 640, 480, 2.0, false)
            .unwrap_err()
            .to_string()
            .contains("at least 4"));
        let line: Vec<_> = (0..5)
            .map(|i| Correspondence {
                pixel: [i as f64, i as f64],
                field: Vec2::new(i as f64, i as f64),
            })
            .collect();
        assert!(Calibration::fit(&line, 640, 480, 2.0, false).is_err());
    }
}
