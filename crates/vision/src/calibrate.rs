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
    // Marks inside the field, so a lens fit has points away from the walls too.
    for (sx, xs) in [(1.0, "right"), (-1.0, "left")] {
        if f.goal_area_depth > 0.0 {
            for (sy, ys) in [(1.0, "top"), (-1.0, "bottom")] {
                out.push((
                    format!("{xs}-{ys}-goal-area"),
                    Vec2::new(sx * (hl - f.goal_area_depth), sy * f.goal_area_width / 2.0),
                ));
            }
        }
        if f.goal_depth > 0.0 {
            for (sy, ys) in [(1.0, "top"), (-1.0, "bottom")] {
                out.push((
                    format!("{xs}-{ys}-goal-back"),
                    Vec2::new(sx * (hl + f.goal_depth), sy * gw),
                ));
            }
        }
        if f.penalty_mark_distance > 0.0 {
            out.push((
                format!("{xs}-penalty-mark"),
                Vec2::new(sx * (hl - f.penalty_mark_distance), 0.0),
            ));
        }
        if f.free_ball_mark.x != 0.0 || f.free_ball_mark.y != 0.0 {
            for (sy, ys) in [(1.0, "top"), (-1.0, "bottom")] {
                out.push((
                    format!("{xs}-{ys}-free-ball"),
                    Vec2::new(sx * f.free_ball_mark.x.abs(), sy * f.free_ball_mark.y.abs()),
                ));
            }
        }
    }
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
        [x, y, "goal", "area"] => format!(
            "the goal area's corner in the field at {}, on {}",
            side(x),
            side(y)
        ),
        [x, y, "goal", "back"] => format!(
            "the goal's back corner at {}, on {} (the back wall meets the goal's side wall)",
            side(x),
            side(y)
        ),
        [x, "penalty", "mark"] => format!("the penalty mark at {}", side(x)),
        [x, y, "free", "ball"] => format!(
            "the free-ball mark at {}, on {} (the centre of its cross)",
            side(x),
            side(y)
        ),
        _ => "not a landmark".into(),
    }
}

/// A lens in OpenCV's model: pixel = (cx + fx·x_d, cy + fy·y_d), where the distorted
/// normalised point (x_d, y_d) of an ideal one (x, y), r² = x² + y², is
/// x_d = x(1 + k1 r² + k2 r⁴ + k3 r⁶) + 2 p1 x y + p2 (r² + 2x²) and
/// y_d = y(1 + k1 r² + k2 r⁴ + k3 r⁶) + p1 (r² + 2y²) + 2 p2 x y.
///
/// One view of a flat field does not fix the focal length (the homography takes it up), so
/// `fx`, `fy` are a normalisation: the half-diagonal of the image unless imported from an
/// OpenCV calibration. Exported with them, the camera matrix and coefficients undistort exactly
/// as robosoc does.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Lens {
    /// Focal lengths (px).
    pub fx: f64,
    /// See `fx`.
    pub fy: f64,
    /// Principal point (px).
    pub cx: f64,
    /// See `cx`.
    pub cy: f64,
    /// Radial coefficients.
    pub k1: f64,
    /// See `k1`.
    pub k2: f64,
    /// See `k1`.
    pub k3: f64,
    /// Tangential coefficients.
    pub p1: f64,
    /// See `p1`.
    pub p2: f64,
}

impl Lens {
    /// No distortion, centred, normalised by the half-diagonal of a `width` × `height` image.
    pub fn ideal(width: u32, height: u32) -> Self {
        let (cx, cy) = ((width as f64 - 1.0) / 2.0, (height as f64 - 1.0) / 2.0);
        let f = cx.hypot(cy).max(1.0);
        Lens {
            fx: f,
            fy: f,
            cx,
            cy,
            k1: 0.0,
            k2: 0.0,
            k3: 0.0,
            p1: 0.0,
            p2: 0.0,
        }
    }

    /// True when it does not distort.
    pub fn is_ideal(&self) -> bool {
        [self.k1, self.k2, self.k3, self.p1, self.p2]
            .iter()
            .all(|&k| k == 0.0)
    }

    /// Ideal normalised point → distorted normalised point.
    fn distort_n(&self, x: f64, y: f64) -> [f64; 2] {
        let r2 = x * x + y * y;
        let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
        [
            x * radial + 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x),
            y * radial + self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y,
        ]
    }

    /// Ideal normalised point → pixel.
    pub fn to_pixel(&self, n: [f64; 2]) -> [f64; 2] {
        let d = self.distort_n(n[0], n[1]);
        [self.cx + self.fx * d[0], self.cy + self.fy * d[1]]
    }

    /// Pixel → ideal normalised point: OpenCV's fixed-point iteration, a bounded number of
    /// steps (a pixel far outside the lens's valid range gives a poor point, never a hang).
    pub fn to_normalised(&self, px: [f64; 2]) -> [f64; 2] {
        let xd = (px[0] - self.cx) / self.fx;
        let yd = (px[1] - self.cy) / self.fy;
        if self.is_ideal() {
            return [xd, yd];
        }
        let (mut x, mut y) = (xd, yd);
        for _ in 0..30 {
            let r2 = x * x + y * y;
            let radial = 1.0 + r2 * (self.k1 + r2 * (self.k2 + r2 * self.k3));
            let dx = 2.0 * self.p1 * x * y + self.p2 * (r2 + 2.0 * x * x);
            let dy = self.p1 * (r2 + 2.0 * y * y) + 2.0 * self.p2 * x * y;
            if radial.abs() < 1e-9 {
                break;
            }
            let (nx, ny) = ((xd - dx) / radial, (yd - dy) / radial);
            if !(nx.is_finite() && ny.is_finite()) {
                break;
            }
            let step = (nx - x).abs() + (ny - y).abs();
            (x, y) = (nx, ny);
            if step < 1e-14 {
                break;
            }
        }
        [x, y]
    }

    /// The camera matrix and distortion coefficients (k1, k2, p1, p2, k3) as OpenCV keeps them.
    pub fn opencv(&self) -> ([[f64; 3]; 3], [f64; 5]) {
        (
            [
                [self.fx, 0.0, self.cx],
                [0.0, self.fy, self.cy],
                [0.0, 0.0, 1.0],
            ],
            [self.k1, self.k2, self.p1, self.p2, self.k3],
        )
    }

    /// A lens from OpenCV's camera matrix and distortion coefficients (4, 5 or more; terms past
    /// k3 — the rational and thin-prism models — must be zero).
    pub fn from_opencv(k: [[f64; 3]; 3], dist: &[f64]) -> Result<Self, Error> {
        let bad = |why: String| Error::BadInput(format!("OpenCV calibration: {why}"));
        if !k.iter().flatten().chain(dist).all(|v| v.is_finite()) {
            return Err(bad("a value is not a finite number".into()));
        }
        if k[0][0] <= 0.0 || k[1][1] <= 0.0 {
            return Err(bad("the focal lengths must be positive".into()));
        }
        if k[0][1].abs() > 1e-9 * k[0][0] || k[1][0] != 0.0 || k[2] != [0.0, 0.0, 1.0] {
            return Err(bad(
                "the camera matrix must be [[fx, 0, cx], [0, fy, cy], [0, 0, 1]]".into(),
            ));
        }
        if dist.len() < 4 {
            return Err(bad(format!(
                "{} distortion coefficients; give 4 or 5 (k1, k2, p1, p2[, k3])",
                dist.len()
            )));
        }
        if dist.iter().skip(5).any(|&v| v != 0.0) {
            return Err(bad(
                "coefficients beyond k3 (the rational or thin-prism model) are not supported"
                    .into(),
            ));
        }
        Ok(Lens {
            fx: k[0][0],
            fy: k[1][1],
            cx: k[0][2],
            cy: k[1][2],
            k1: dist[0],
            k2: dist[1],
            p1: dist[2],
            p2: dist[3],
            k3: dist.get(4).copied().unwrap_or(0.0),
        })
    }
}

/// The lens terms a landmark fit may free (the others stay as given).
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum LensTerm {
    /// Radial k1.
    K1,
    /// Radial k2.
    K2,
    /// Radial k3.
    K3,
    /// Tangential p1.
    P1,
    /// Tangential p2.
    P2,
    /// The principal point (cx, cy), two parameters.
    Centre,
}

impl LensTerm {
    /// Every term, in the order parameters are reported.
    pub const ALL: [LensTerm; 6] = [
        LensTerm::K1,
        LensTerm::K2,
        LensTerm::K3,
        LensTerm::P1,
        LensTerm::P2,
        LensTerm::Centre,
    ];

    /// How many parameters it adds.
    pub fn count(self) -> usize {
        if self == LensTerm::Centre {
            2
        } else {
            1
        }
    }
}

/// How well the landmarks fit, landmark by landmark.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Residual {
    /// Index of the landmark in the fitted list.
    pub index: usize,
    /// The landmark's pixel as given.
    pub pixel: [f64; 2],
    /// Where the fitted calibration puts the landmark (px).
    pub predicted: [f64; 2],
    /// Distance between the two (px).
    pub pixel_error: f64,
    /// Distance on the floor between the landmark and where its pixel maps (m).
    pub floor_error: f64,
}

/// A fitted image ↔ field mapping.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Calibration {
    /// Homography from ideal normalised image points to floor metres (row-major 3 × 3).
    pub h: [[f64; 3]; 3],
    /// The lens.
    pub lens: Lens,
    /// Camera height above the floor (m), for markers above the floor.
    pub camera_height: f64,
    /// Floor point under the camera (m).
    pub nadir: Vec2,
    /// RMS of the landmarks' floor errors (m).
    pub rms_error: f64,
    /// RMS of the landmarks' reprojection errors (px).
    pub rms_pixels: f64,
    /// Each landmark's residual.
    pub residuals: Vec<Residual>,
    /// Lens terms fitted.
    pub fitted: Vec<LensTerm>,
    /// What the fit could not settle: too few landmarks for the terms, a term the landmarks
    /// do not determine, a poor fit, an outlier.
    pub warnings: Vec<String>,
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

/// The free parameters of a landmark fit: the floor → normalised-image homography M
/// (8 entries, m33 = 1) then the freed lens terms.
struct Params<'a> {
    lens: Lens,
    terms: &'a [LensTerm],
}

impl Params<'_> {
    fn count(&self) -> usize {
        8 + self.terms.iter().map(|t| t.count()).sum::<usize>()
    }

    fn pack(&self, m: &Matrix3<f64>) -> Vec<f64> {
        let mut v: Vec<f64> = (0..8).map(|i| m[(i / 3, i % 3)]).collect();
        for t in self.terms {
            match t {
                LensTerm::K1 => v.push(self.lens.k1),
                LensTerm::K2 => v.push(self.lens.k2),
                LensTerm::K3 => v.push(self.lens.k3),
                LensTerm::P1 => v.push(self.lens.p1),
                LensTerm::P2 => v.push(self.lens.p2),
                // In units of the focal length, like the other parameters' scale.
                LensTerm::Centre => {
                    v.push(self.lens.cx / self.lens.fx);
                    v.push(self.lens.cy / self.lens.fy);
                }
            }
        }
        v
    }

    fn unpack(&self, v: &[f64]) -> (Matrix3<f64>, Lens) {
        let m = Matrix3::new(v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], 1.0);
        let mut l = self.lens;
        let mut k = 8;
        for t in self.terms {
            match t {
                LensTerm::K1 => l.k1 = v[k],
                LensTerm::K2 => l.k2 = v[k],
                LensTerm::K3 => l.k3 = v[k],
                LensTerm::P1 => l.p1 = v[k],
                LensTerm::P2 => l.p2 = v[k],
                LensTerm::Centre => {
                    l.cx = v[k] * l.fx;
                    l.cy = v[k + 1] * l.fy;
                    k += 1;
                }
            }
            k += 1;
        }
        (m, l)
    }

    /// Reprojection residuals (px) of every landmark.
    fn residuals(&self, v: &[f64], pairs: &[Correspondence], out: &mut Vec<f64>) {
        let (m, lens) = self.unpack(v);
        out.clear();
        for p in pairs {
            let n = apply(&m, p.field.x, p.field.y);
            let px = lens.to_pixel(n);
            out.push(px[0] - p.pixel[0]);
            out.push(px[1] - p.pixel[1]);
        }
    }
}

/// The Jacobian of the reprojection residuals of `pairs` at `v`, by central differences.
fn jacobian(p: &Params<'_>, pairs: &[Correspondence], v: &[f64]) -> DMatrix<f64> {
    let (mut plus, mut minus) = (Vec::new(), Vec::new());
    let mut j = DMatrix::<f64>::zeros(2 * pairs.len(), v.len());
    for k in 0..v.len() {
        let h = 1e-7 * v[k].abs().max(1e-3);
        let mut moved = v.to_vec();
        moved[k] = v[k] + h;
        p.residuals(&moved, pairs, &mut plus);
        moved[k] = v[k] - h;
        p.residuals(&moved, pairs, &mut minus);
        for i in 0..plus.len() {
            j[(i, k)] = (plus[i] - minus[i]) / (2.0 * h);
        }
    }
    j
}

/// Levenberg–Marquardt on the reprojection residuals, numeric Jacobian, at most 200 steps;
/// returns the parameters and JᵀJ at the solution (for the conditioning check).
fn levenberg_marquardt(
    p: &Params<'_>,
    pairs: &[Correspondence],
    mut v: Vec<f64>,
) -> (Vec<f64>, DMatrix<f64>) {
    let n = v.len();
    let mut r = Vec::new();
    let mut r2 = Vec::new();
    let cost = |r: &[f64]| r.iter().map(|e| e * e).sum::<f64>();
    p.residuals(&v, pairs, &mut r);
    let mut c = cost(&r);
    let mut lambda = 1e-3;
    let mut jtj = DMatrix::<f64>::zeros(n, n);
    for _ in 0..200 {
        let m = r.len();
        let j = jacobian(p, pairs, &v);
        jtj = j.transpose() * &j;
        let g = j.transpose() * DMatrix::from_column_slice(m, 1, &r);
        let mut improved = false;
        for _ in 0..12 {
            let mut a = jtj.clone();
            for k in 0..n {
                a[(k, k)] += lambda * (jtj[(k, k)].max(1e-12));
            }
            let Some(step) = a.clone().cholesky().map(|ch| ch.solve(&g)) else {
                lambda *= 10.0;
                continue;
            };
            let next: Vec<f64> = v.iter().zip(step.iter()).map(|(a, b)| a - b).collect();
            p.residuals(&next, pairs, &mut r2);
            let c2 = cost(&r2);
            if c2.is_finite() && c2 < c {
                let gain = (c - c2) / c.max(1e-300);
                v = next;
                std::mem::swap(&mut r, &mut r2);
                c = c2;
                lambda = (lambda / 10.0).max(1e-12);
                improved = gain > 1e-12;
                break;
            }
            lambda *= 10.0;
        }
        if !improved {
            break;
        }
    }
    (v, jtj)
}

impl Calibration {
    /// Pixel → ideal normalised image point.
    fn undistort(&self, px: [f64; 2]) -> [f64; 2] {
        self.lens.to_normalised(px)
    }

    /// Fits the mapping to landmarks; with `fit_distortion`, also k1 (the older landmarks
    /// files' switch; [`Calibration::fit_lens`] frees any terms).
    pub fn fit(
        pairs: &[Correspondence],
        width: u32,
        height: u32,
        camera_height: f64,
        fit_distortion: bool,
    ) -> Result<Self, Error> {
        let terms: &[LensTerm] = if fit_distortion { &[LensTerm::K1] } else { &[] };
        Self::fit_lens(pairs, Lens::ideal(width, height), terms, camera_height)
    }

    /// Fits the homography to landmarks, starting from `lens` and freeing its `terms`
    /// (Levenberg–Marquardt on the reprojection error); reports each landmark's residual and
    /// warns when the landmarks cannot settle the terms or fit poorly.
    pub fn fit_lens(
        pairs: &[Correspondence],
        lens: Lens,
        terms: &[LensTerm],
        camera_height: f64,
    ) -> Result<Self, Error> {
        if let Some(p) = pairs.iter().find(|p| {
            !(p.pixel[0].is_finite()
                && p.pixel[1].is_finite()
                && p.field.x.is_finite()
                && p.field.y.is_finite())
        }) {
            return Err(Error::BadInput(format!(
                "a landmark is not a finite number: pixel {:?}, field ({}, {})",
                p.pixel, p.field.x, p.field.y
            )));
        }
        if !(camera_height.is_finite() && camera_height > 0.0) {
            return Err(Error::BadInput(format!(
                "camera_height must be a positive height in metres, got {camera_height}"
            )));
        }
        let mut terms: Vec<LensTerm> = terms.to_vec();
        terms.sort();
        terms.dedup();
        let params = Params {
            lens,
            terms: &terms,
        };
        let unknowns = params.count();
        let equations = 2 * pairs.len();
        if pairs.len() >= 4 && equations < unknowns {
            return Err(Error::BadInput(format!(
                "{} landmarks give {equations} equations for {unknowns} unknowns (8 for the \
                 homography, {} for the lens terms): add landmarks or free fewer terms",
                pairs.len(),
                unknowns - 8
            )));
        }
        // The start: the homography of the ideal points through the given lens.
        let src: Vec<[f64; 2]> = pairs.iter().map(|p| [p.field.x, p.field.y]).collect();
        let dst: Vec<[f64; 2]> = pairs.iter().map(|p| lens.to_normalised(p.pixel)).collect();
        let m0 = fit_homography(&src, &dst)?;
        let (m, lens, solved) = if terms.is_empty() && pairs.len() == 4 {
            (m0, lens, None)
        } else {
            let (v, jtj) = levenberg_marquardt(&params, pairs, params.pack(&m0));
            let (m, l) = params.unpack(&v);
            (m, l, Some((v, jtj)))
        };
        let h = m
            .try_inverse()
            .ok_or(Error::DegenerateLandmarks { detail: "" })?;
        let h = h / h[(2, 2)];
        let mut cal = Calibration {
            h: [[0.0; 3]; 3],
            lens,
            camera_height,
            nadir: Vec2::ZERO,
            rms_error: 0.0,
            rms_pixels: 0.0,
            residuals: Vec::new(),
            fitted: terms.clone(),
            warnings: Vec::new(),
        };
        for i in 0..3 {
            for j in 0..3 {
                cal.h[i][j] = h[(i, j)];
            }
        }
        if !cal.h.iter().flatten().all(|v| v.is_finite()) {
            return Err(Error::DegenerateLandmarks {
                detail: " (the fit diverged)",
            });
        }
        cal.nadir = cal.pixel_to_floor([lens.cx, lens.cy]);
        cal.residuals = pairs
            .iter()
            .enumerate()
            .map(|(index, p)| cal.residual(index, p))
            .collect();
        let n = pairs.len() as f64;
        cal.rms_error = (cal
            .residuals
            .iter()
            .map(|r| r.floor_error.powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        cal.rms_pixels = (cal
            .residuals
            .iter()
            .map(|r| r.pixel_error.powi(2))
            .sum::<f64>()
            / n)
            .sqrt();
        let solved = solved.as_ref().map(|(v, j)| (&params, v.as_slice(), j));
        cal.warnings = Self::judge(&cal, pairs, unknowns, equations, solved, &terms);
        Ok(cal)
    }

    fn judge(
        cal: &Calibration,
        pairs: &[Correspondence],
        unknowns: usize,
        equations: usize,
        solved: Option<(&Params<'_>, &[f64], &DMatrix<f64>)>,
        terms: &[LensTerm],
    ) -> Vec<String> {
        let mut w = Vec::new();
        if equations == unknowns {
            w.push(format!(
                "{} landmarks exactly determine the {unknowns} unknowns: the residuals are 0 \
                 whatever the clicks' errors; add landmarks to check the fit",
                equations / 2
            ));
        } else if equations < unknowns + 4 {
            w.push(format!(
                "{} landmarks leave only {} spare equations for {unknowns} unknowns; the \
                 residuals understate the error",
                equations / 2,
                equations - unknowns
            ));
        }
        if let Some((params, v, jtj)) = solved {
            // Could the lens terms move the mapping where the landmarks are? With clicks good
            // to 0.5 px the parameters' covariance is σ² (JᵀJ)⁻¹; propagated to a grid over the
            // landmarks' extent it gives each point's uncertainty (px).
            const CLICK: f64 = 0.5;
            let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
            for p in pairs {
                x0 = x0.min(p.field.x);
                x1 = x1.max(p.field.x);
                y0 = y0.min(p.field.y);
                y1 = y1.max(p.field.y);
            }
            let worst = match jtj.clone().try_inverse() {
                None => f64::INFINITY,
                Some(cov) => {
                    let mut worst = 0.0f64;
                    for i in 0..=8 {
                        for j in 0..=8 {
                            let q = Correspondence {
                                pixel: [0.0, 0.0],
                                field: Vec2::new(
                                    x0 + (x1 - x0) * i as f64 / 8.0,
                                    y0 + (y1 - y0) * j as f64 / 8.0,
                                ),
                            };
                            let g = jacobian(params, &[q], v);
                            let c = &g * &cov * g.transpose();
                            worst = worst.max(CLICK * (c[(0, 0)] + c[(1, 1)]).max(0.0).sqrt());
                        }
                    }
                    worst
                }
            };
            if (worst.is_nan() || worst >= 2.0) && !terms.is_empty() {
                w.push(format!(
                    "the landmarks do not determine the lens terms ({}): with clicks good to \
                     0.5 px the fitted mapping could be off by {} px within the landmarks' \
                     extent; spread landmarks over the whole picture, edges and corners \
                     included, or free fewer terms",
                    terms
                        .iter()
                        .map(|t| format!("{t:?}").to_lowercase())
                        .collect::<Vec<_>>()
                        .join(", "),
                    if worst.is_finite() {
                        format!("{worst:.1}")
                    } else {
                        "any number of".into()
                    }
                ));
            }
        }
        // Poor: beyond 0.3 % of the picture's diagonal, or 6 mm on the floor (a tenth of a
        // jacket patch), whichever is met first.
        let diagonal = 2.0 * cal.lens.cx.hypot(cal.lens.cy);
        if cal.rms_pixels > 0.003 * diagonal || cal.rms_error > 0.006 {
            w.push(format!(
                "poor fit: the landmarks' RMS reprojection error is {:.1} px ({:.1} mm on the \
                 floor); check the clicks and the landmark names, or free more lens terms",
                cal.rms_pixels,
                cal.rms_error * 1000.0
            ));
        }
        if let Some(worst) = cal
            .residuals
            .iter()
            .max_by(|a, b| a.pixel_error.total_cmp(&b.pixel_error))
        {
            if cal.residuals.len() > 5
                && worst.pixel_error > 3.0
                && worst.pixel_error > 3.0 * cal.rms_pixels.max(1e-9) * 0.8
            {
                w.push(format!(
                    "landmark {} is {:.1} px from where the fit puts it: a wrong name or a \
                     mis-click?",
                    worst.index, worst.pixel_error
                ));
            }
        }
        w
    }

    /// How far landmark `p` (number `index` of its list) lies from this calibration.
    pub fn residual(&self, index: usize, p: &Correspondence) -> Residual {
        let predicted = self.field_to_pixel(p.field, 0.0);
        Residual {
            index,
            pixel: p.pixel,
            predicted,
            pixel_error: (predicted[0] - p.pixel[0]).hypot(predicted[1] - p.pixel[1]),
            floor_error: self.pixel_to_floor(p.pixel).distance(p.field),
        }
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
        self.lens.to_pixel(apply(&inv, floor.x, floor.y))
    }

    /// A flat scene with no field in view (a tag sheet, a bench test): `px_per_m` pixels per
    /// metre, the image centre at the origin, +x to the right and +y up, no parallax.
    pub fn flat(width: u32, height: u32, px_per_m: f64) -> Result<Self, Error> {
        if !(px_per_m.is_finite() && px_per_m > 0.0) {
            return Err(Error::BadInput(format!(
                "the scale must be a positive number of pixels per metre, got {px_per_m}"
            )));
        }
        let lens = Lens::ideal(width, height);
        // Normalised point (x, y) is pixel (cx + f x, cy + f y): x_m = f x / s, y_m = −f y / s.
        let k = lens.fx / px_per_m;
        Ok(Calibration {
            h: [[k, 0.0, 0.0], [0.0, -k, 0.0], [0.0, 0.0, 1.0]],
            lens,
            camera_height: 1e9,
            nadir: Vec2::ZERO,
            rms_error: 0.0,
            rms_pixels: 0.0,
            residuals: Vec::new(),
            fitted: Vec::new(),
            warnings: Vec::new(),
        })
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
        seen(|p| c.project(p, 0.0), noise)
    }

    /// Every landmark of the 3 v 3 field where `project` puts it, with deterministic
    /// pseudo-noise of `noise` px.
    fn seen(project: impl Fn(Vec2) -> [f64; 2], noise: f64) -> Vec<Correspondence> {
        let f = FieldPreset::Vsss3v3.geometry();
        landmarks(&f)
            .into_iter()
            .enumerate()
            .map(|(i, (_, p))| {
                let mut px = project(p);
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
        assert!((cal.lens.k1 + 0.08).abs() < 1e-3, "k1 = {}", cal.lens.k1);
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

    /// Landmarks of the 3 v 3 field (all 29, the field's marks included) seen through `lens`
    /// from a slightly tilted camera, with deterministic pseudo-noise of `noise` px.
    fn seen_through(lens: &Lens, noise: f64) -> Vec<Correspondence> {
        // Floor → ideal normalised point: about 0.9 normalised units per metre, tilted a little.
        let m = Matrix3::new(0.9, 0.02, 0.01, 0.015, -0.88, -0.02, 0.01, -0.015, 1.0);
        seen(|p| lens.to_pixel(apply(&m, p.x, p.y)), noise)
    }

    fn fisheye() -> Lens {
        Lens {
            cx: 530.0,
            cy: 355.0,
            k1: -0.12,
            k2: 0.03,
            p1: 0.002,
            p2: -0.0015,
            ..Lens::ideal(1047, 730)
        }
    }

    /// Issue 17: k1, k2, p1, p2 and a free principal point are fitted by Levenberg–Marquardt;
    /// with exact landmarks every parameter comes back and the residuals vanish, with 0.5 px
    /// of click noise the floor error stays near a millimetre; one radial term alone leaves
    /// millimetres to centimetres.
    #[test]
    fn the_full_lens_model_is_fitted_from_landmarks() {
        let truth = fisheye();
        let all = [
            LensTerm::K1,
            LensTerm::K2,
            LensTerm::P1,
            LensTerm::P2,
            LensTerm::Centre,
        ];
        let start = Lens::ideal(1047, 730);
        let cal = Calibration::fit_lens(&seen_through(&truth, 0.0), start, &all, 2.0).unwrap();
        let l = cal.lens;
        assert!((l.k1 - truth.k1).abs() < 1e-6, "{l:?}");
        assert!((l.k2 - truth.k2).abs() < 1e-6, "{l:?}");
        assert!(
            (l.p1 - truth.p1).abs() < 1e-7 && (l.p2 - truth.p2).abs() < 1e-7,
            "{l:?}"
        );
        assert!(
            (l.cx - truth.cx).abs() < 1e-3 && (l.cy - truth.cy).abs() < 1e-3,
            "{l:?}"
        );
        assert!(
            cal.rms_pixels < 1e-6 && cal.rms_error < 1e-6,
            "{}",
            cal.rms_pixels
        );
        assert!(cal.warnings.is_empty(), "{:?}", cal.warnings);
        assert_eq!(cal.residuals.len(), 29);

        let noisy = Calibration::fit_lens(&seen_through(&truth, 0.5), start, &all, 2.0).unwrap();
        assert!(noisy.rms_pixels < 0.7, "{}", noisy.rms_pixels);
        let k1_only =
            Calibration::fit_lens(&seen_through(&truth, 0.5), start, &[LensTerm::K1], 2.0).unwrap();
        let k1_exact =
            Calibration::fit_lens(&seen_through(&truth, 0.0), start, &[LensTerm::K1], 2.0).unwrap();
        assert!(
            k1_only.rms_error > noisy.rms_error && k1_exact.rms_error > 2e-4,
            "{} vs {}; exact {}",
            k1_only.rms_error,
            noisy.rms_error,
            k1_exact.rms_error
        );
        // Off the landmarks too: a grid over the field maps back within 1.5 mm.
        for i in -6..=6 {
            for j in -5..=5 {
                let p = Vec2::new(i as f64 * 0.12, j as f64 * 0.12);
                let m = Matrix3::new(0.9, 0.02, 0.01, 0.015, -0.88, -0.02, 0.01, -0.015, 1.0);
                let px = truth.to_pixel(apply(&m, p.x, p.y));
                assert!(noisy.pixel_to_floor(px).distance(p) < 0.0015, "{p:?}");
            }
        }
    }

    /// Too few landmarks for the terms is an error; landmarks all near the centre cannot
    /// settle the distortion centre, and the fit says so; one landmark clicked wrong is named.
    #[test]
    fn a_fit_the_landmarks_cannot_support_is_refused_or_warned() {
        let truth = fisheye();
        let start = Lens::ideal(1047, 730);
        let pts = seen_through(&truth, 0.0);
        let all = [
            LensTerm::K1,
            LensTerm::K2,
            LensTerm::K3,
            LensTerm::P1,
            LensTerm::P2,
            LensTerm::Centre,
        ];
        let err = Calibration::fit_lens(&pts[..6], start, &all, 2.0)
            .unwrap_err()
            .to_string();
        assert!(err.contains("12 equations for 15 unknowns"), "{err}");
        // Only the goal lines and the centre line: nothing pins the lens between them.
        let lines: Vec<_> = pts
            .iter()
            .copied()
            .filter(|p| p.field.x.abs() < 1e-9 || (p.field.x.abs() - 0.75).abs() < 1e-9)
            .collect();
        assert!(lines.len() >= 9, "{}", lines.len());
        let cal = Calibration::fit_lens(&lines, start, &all, 2.0).unwrap();
        assert!(
            cal.warnings.iter().any(|w| w.contains("do not determine")),
            "{:?}",
            cal.warnings
        );
        let mut wrong = pts.clone();
        wrong[5].pixel[0] += 25.0;
        let cal = Calibration::fit_lens(&wrong, start, &[LensTerm::K1, LensTerm::K2], 2.0).unwrap();
        assert!(
            cal.warnings.iter().any(|w| w.contains("landmark 5 is")),
            "{:?}",
            cal.warnings
        );
        // A NaN pixel is refused before any solver runs (it used to hang the SVD).
        let mut nan = pts.clone();
        nan[2].pixel[1] = f64::NAN;
        assert!(Calibration::fit(&nan, 1047, 730, 2.0, false).is_err());
        assert!(Calibration::fit(&pts, 1047, 730, 0.0, false).is_err());
    }

    /// OpenCV's camera matrix and coefficients (k1, k2, p1, p2, k3) in and out: the same lens.
    #[test]
    fn the_lens_round_trips_through_opencv_form() {
        let l = Lens {
            k3: 0.004,
            ..fisheye()
        };
        let (k, d) = l.opencv();
        assert_eq!(d, [l.k1, l.k2, l.p1, l.p2, l.k3]);
        assert_eq!(Lens::from_opencv(k, &d).unwrap(), l);
        assert_eq!(Lens::from_opencv(k, &d[..4]).unwrap().k3, 0.0);
        let mut skew = k;
        skew[0][1] = 3.0;
        assert!(Lens::from_opencv(skew, &d).is_err());
        assert!(Lens::from_opencv(k, &[0.1, 0.0, 0.0, 0.0, 0.0, 0.2]).is_err());
        // Undistortion inverts distortion across the picture.
        for &px in &[[0.0, 0.0], [1046.0, 729.0], [100.0, 600.0], [530.0, 355.0]] {
            let back = l.to_pixel(l.to_normalised(px));
            assert!(
                (back[0] - px[0]).hypot(back[1] - px[1]) < 1e-6,
                "{px:?} {back:?}"
            );
        }
    }
}
