//! Single-camera catadioptric stereo with two pairs of planar mirrors (spec `vision.md` §11,
//! thesis §3.9, eqs 3.14–3.27): a designer that turns sensor, lens, working distance and mirror
//! angles into focal length, mirror lengths, baseline, depth resolution, common field of view and
//! the lens self-occlusion constraint. Lengths in millimetres, angles in degrees at the edges.
//!
//! Two printed equations are corrected, as the spec shows by ray tracing: eq 3.24's bracket
//! (`sin(3φ−2α) + sin φ` over `sin(4φ−2α)`) and eq 3.20's `(D − d)`, which must be `(D + d)` to
//! agree with eq 3.21.

use serde::Serialize;

use crate::error::{invalid, Error};

/// Inputs of a design.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StereoInputs {
    /// Sensor size ε along the baseline (mm).
    pub sensor_mm: f64,
    /// Lens focal length f (mm).
    pub focal_mm: f64,
    /// Working distance D (mm).
    pub distance_mm: f64,
    /// Pixel width λ (mm).
    pub pixel_mm: f64,
    /// Pinhole to inner-mirror vertex η (mm).
    pub eta_mm: f64,
    /// Inner mirror angle φ (degrees).
    pub phi_deg: f64,
    /// Outer mirror angle α (degrees); `None` solves it for the largest common field of view.
    pub alpha_deg: Option<f64>,
    /// Lens width d_L (mm), for the self-occlusion constraint.
    pub lens_width_mm: f64,
    /// Pinhole to lens front p (mm).
    pub lens_front_mm: f64,
}

impl Default for StereoInputs {
    fn default() -> Self {
        // The thesis's targets: 1 m field of view at 2 m on a 6.4 mm-wide sensor; λ for 640 px.
        StereoInputs {
            sensor_mm: 6.4,
            focal_mm: 6.4,
            distance_mm: 2000.0,
            pixel_mm: 0.01,
            eta_mm: 40.0,
            phi_deg: 60.0,
            alpha_deg: None,
            lens_width_mm: 30.0,
            lens_front_mm: 5.0,
        }
    }
}

/// A computed design.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct StereoDesign {
    /// The inputs (with α filled in).
    pub inputs: StereoInputs,
    /// θ, half the sensor's angle [eq 3.14] (degrees).
    pub theta_deg: f64,
    /// Field of view at D, eq 3.15's estimate (mm).
    pub fov_estimate_mm: f64,
    /// Focal length giving a 1 m field of view at D [eq 3.17] (mm).
    pub focal_for_1m_mm: f64,
    /// Inner mirror length [eq 3.22] (mm).
    pub inner_mirror_mm: f64,
    /// Outer mirror length [eq 3.23] (mm).
    pub outer_mirror_mm: f64,
    /// Baseline, corrected eq 3.24 (= ray-traced) (mm).
    pub baseline_mm: f64,
    /// Baseline from eq 3.24 as printed (mm), for comparison.
    pub baseline_printed_mm: f64,
    /// Depth resolution at D [eq 3.21] (mm).
    pub depth_resolution_mm: f64,
    /// Width where the two virtual views overlap at D (mm).
    pub common_fov_mm: f64,
    /// γ = 180 − 2φ [eq 3.25] (degrees).
    pub gamma_deg: f64,
    /// Smallest η free of lens self-occlusion [eq 3.27] (mm); `None` when φ ≤ 45°.
    pub eta_min_mm: Option<f64>,
    /// True when the design satisfies eq 3.27 (or it does not apply).
    pub self_occlusion_ok: bool,
}

fn rad(d: f64) -> f64 {
    d.to_radians()
}

/// Baseline the consistent form of eqs 3.18–3.21 needs for depth resolution `d` (mm).
pub fn baseline_for_resolution(pixel: f64, distance: f64, focal: f64, d: f64) -> f64 {
    pixel * distance * (distance + d) / (focal * d)
}

/// Eq 3.20 as printed, with `(D − d)`.
pub fn baseline_for_resolution_printed(pixel: f64, distance: f64, focal: f64, d: f64) -> f64 {
    pixel * distance * (distance - d) / (focal * d)
}

/// Depth resolution [eq 3.21].
pub fn depth_resolution(pixel: f64, distance: f64, focal: f64, baseline: f64) -> f64 {
    pixel * distance * distance / (baseline * focal - pixel * distance)
}

struct Geometry {
    m_in: f64,
    m_out: f64,
    /// Right virtual pinhole.
    o: (f64, f64),
    /// Inward angle of the inner ray (rad).
    beta: f64,
}

fn geometry(theta: f64, eta: f64, phi: f64, alpha: f64) -> Geometry {
    let m_in = eta * theta.sin() / (phi - theta).sin();
    let m_out = eta * theta.sin() * phi.sin() * (4.0 * phi - 2.0 * alpha - theta).sin()
        / ((phi - theta).sin()
            * (4.0 * phi - 2.0 * alpha).sin()
            * (2.0 * phi - theta - alpha).sin());
    let q = m_in * (3.0 * phi - 2.0 * alpha).sin() / (4.0 * phi - 2.0 * alpha).sin();
    let qp = (q * (2.0 * phi).sin(), eta + q * (2.0 * phi).cos());
    let beta = 2.0 * phi - 2.0 * alpha;
    let o = (qp.0 + (eta + q) * beta.sin(), qp.1 - (eta + q) * beta.cos());
    Geometry {
        m_in,
        m_out,
        o,
        beta,
    }
}

/// The x-interval the right virtual view covers at range `y` (mm), from its outer to its inner
/// ray (the left view is its mirror image).
fn right_view(g: &Geometry, theta: f64, y: f64) -> (f64, f64) {
    let dy = y - g.o.1;
    let inner = g.o.0 - dy * g.beta.tan();
    let outer = g.o.0 - dy * (g.beta - theta).tan();
    (inner.min(outer), inner.max(outer))
}

fn common_fov(g: &Geometry, theta: f64, y: f64) -> f64 {
    let (a, b) = right_view(g, theta, y);
    let (c, d) = (-b, -a); // the mirrored left view
    (b.min(d) - a.max(c)).max(0.0)
}

/// Computes a design; without α, solves the §11.5 maximum-field rule (the inner ray of one view
/// crosses the outer ray of the other at D) by bisection.
pub fn design(inp: StereoInputs) -> Result<StereoDesign, Error> {
    for (name, v) in [
        ("sensor", inp.sensor_mm),
        ("focal length", inp.focal_mm),
        ("working distance", inp.distance_mm),
        ("pixel size", inp.pixel_mm),
        ("eta", inp.eta_mm),
    ] {
        if !(v.is_finite() && v > 0.0) {
            return Err(invalid(
                name,
                format!("must be a positive number of millimetres, got {v}"),
            ));
        }
    }
    if !(inp.phi_deg > 0.0 && inp.phi_deg < 90.0) {
        return Err(invalid(
            "inner mirror angle phi",
            format!("must be within (0, 90)°, got {}", inp.phi_deg),
        ));
    }
    let theta = (inp.sensor_mm / (2.0 * inp.focal_mm)).atan(); // eq 3.14
    let phi = rad(inp.phi_deg);
    if phi <= theta {
        return Err(invalid(
            "phi",
            "must exceed theta, or the inner mirror never meets the outside ray",
        ));
    }
    let alpha = match inp.alpha_deg {
        Some(a) => rad(a),
        None => {
            // Where the right inner ray meets the left outer ray, as a function of α.
            let cross = |alpha: f64| -> f64 {
                let g = geometry(theta, inp.eta_mm, phi, alpha);
                let (tb, to) = (g.beta.tan(), (g.beta - theta).tan());
                // x_o − t·tanβ = −x_o + t·tan(β−θ), with t the range beyond the virtual pinholes.
                g.o.1 + 2.0 * g.o.0 / (tb + to) - inp.distance_mm
            };
            // Stay clear of the singularity at 4φ − 2α = 180° (the compactness point Q runs off
            // to infinity there): scan upwards from it for the first sign change, then bisect.
            let start = (2.0 * inp.phi_deg - 90.0).max(0.0) + 0.5;
            let mut bracket = None;
            let mut a = start;
            while a + 0.1 < inp.phi_deg {
                let (f1, f2) = (cross(rad(a)), cross(rad(a + 0.1)));
                if f1.is_finite() && f2.is_finite() && f1.signum() != f2.signum() {
                    bracket = Some((rad(a), rad(a + 0.1), f1));
                    break;
                }
                a += 0.1;
            }
            let (mut lo, mut hi, flo) = bracket.ok_or(Error::NoOuterMirrorAngle)?;
            for _ in 0..100 {
                let mid = (lo + hi) / 2.0;
                if cross(mid).signum() == flo.signum() {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            (lo + hi) / 2.0
        }
    };
    let g = geometry(theta, inp.eta_mm, phi, alpha);
    let baseline = 2.0 * g.o.0;
    let printed = 2.0
        * (2.0 * phi - 2.0 * alpha).sin()
        * inp.eta_mm
        * (1.0
            + theta.sin() / (phi - theta).sin()
                * (phi.sin() / (2.0 * phi - 2.0 * alpha).sin()
                    + (3.0 * phi - 2.0 * alpha + phi.sin()).sin()
                        / (4.0 * phi - 2.0 * alpha).sin()));
    let gamma = 180.0 - 2.0 * inp.phi_deg;
    let eta_min = (inp.phi_deg > 45.0)
        .then(|| inp.lens_front_mm - (inp.lens_width_mm / 2.0) / (2.0 * phi).tan());
    Ok(StereoDesign {
        inputs: StereoInputs {
            alpha_deg: Some(alpha.to_degrees()),
            ..inp
        },
        theta_deg: theta.to_degrees(),
        // Eq 3.15 with eq 3.14: FOV ≈ D tan θ = D ε / (2 f).
        fov_estimate_mm: inp.distance_mm * inp.sensor_mm / (2.0 * inp.focal_mm),
        focal_for_1m_mm: inp.sensor_mm * inp.distance_mm / (2.0 * 1000.0),
        inner_mirror_mm: g.m_in,
        outer_mirror_mm: g.m_out,
        baseline_mm: baseline,
        baseline_printed_mm: printed,
        depth_resolution_mm: depth_resolution(
            inp.pixel_mm,
            inp.distance_mm,
            inp.focal_mm,
            baseline,
        ),
        common_fov_mm: common_fov(&g, theta, inp.distance_mm),
        gamma_deg: gamma,
        eta_min_mm: eta_min,
        self_occlusion_ok: eta_min.is_none_or(|m| inp.eta_mm > m),
    })
}

/// Fig 3.40 data: field of view at D against focal length (eq 3.15), as CSV.
pub fn fig_3_40_csv(sensor_mm: f64, distance_mm: f64) -> String {
    let mut s = String::from("focal_mm,fov_mm\n");
    for k in 0..=36 {
        let f = 2.0 + 0.5 * k as f64;
        s.push_str(&format!("{f},{:.3}\n", distance_mm * sensor_mm / (2.0 * f)));
    }
    s
}

/// Fig 3.41 data: mirror lengths, baseline and self-occlusion against φ, as CSV.
pub fn fig_3_41_csv(base: StereoInputs) -> String {
    let mut s = String::from("phi_deg,alpha_deg,inner_mirror_mm,outer_mirror_mm,baseline_mm,depth_resolution_mm,self_occluding\n");
    for k in 0..=40 {
        let phi = 40.0 + k as f64;
        if let Ok(d) = design(StereoInputs {
            phi_deg: phi,
            alpha_deg: None,
            ..base
        }) {
            s.push_str(&format!(
                "{phi},{:.3},{:.3},{:.3},{:.3},{:.3},{}\n",
                d.inputs.alpha_deg.unwrap_or(f64::NAN),
                d.inner_mirror_mm,
                d.outer_mirror_mm,
                d.baseline_mm,
                d.depth_resolution_mm,
                !d.self_occlusion_ok
            ));
        }
    }
    s
}

/// A minimal SVG line chart of the first two numeric CSV columns (x) against the others.
pub fn csv_to_svg(csv: &str, title: &str) -> String {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap_or("").split(',').collect();
    let rows: Vec<Vec<f64>> = lines
        .map(|l| {
            l.split(',')
                .map(|v| v.parse::<f64>().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let (w, h, m) = (640.0, 400.0, 50.0);
    let xs: Vec<f64> = rows.iter().map(|r| r[0]).collect();
    let (x0, x1) = xs
        .iter()
        .fold((f64::MAX, f64::MIN), |a, &x| (a.0.min(x), a.1.max(x)));
    let mut svg = format!("<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{m}\" y=\"20\">{title}</text>\n");
    let colours = ["#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e"];
    let cols: Vec<usize> = (1..header.len())
        .filter(|&c| rows.iter().all(|r| r.get(c).is_some_and(|v| v.is_finite())))
        .collect();
    let (y0, y1) = cols
        .iter()
        .flat_map(|&c| rows.iter().map(move |r| r[c]))
        .fold((f64::MAX, f64::MIN), |a, y| (a.0.min(y), a.1.max(y)));
    let sx = |x: f64| m + (x - x0) / (x1 - x0).max(1e-12) * (w - 2.0 * m);
    let sy = |y: f64| h - m - (y - y0.min(0.0)) / (y1 - y0.min(0.0)).max(1e-12) * (h - 2.0 * m);
    svg.push_str(&format!("<line x1=\"{m}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"black\"/>\n<line x1=\"{m}\" y1=\"{m}\" x2=\"{m}\" y2=\"{}\" stroke=\"black\"/>\n", h - m, w - m, h - m, h - m));
    svg.push_str(&format!("<text x=\"{}\" y=\"{}\">{}</text>\n<text x=\"{m}\" y=\"{}\">{:.0}</text><text x=\"{}\" y=\"{}\">{:.0}</text>\n<text x=\"5\" y=\"{}\">{:.0}</text><text x=\"5\" y=\"{}\">{:.0}</text>\n", w / 2.0, h - 15.0, header[0], h - m + 15.0, x0, w - m - 20.0, h - m + 15.0, x1, h - m, y0.min(0.0), m + 5.0, y1));
    for (k, &c) in cols.iter().enumerate() {
        let pts: Vec<String> = rows
            .iter()
            .map(|r| format!("{:.1},{:.1}", sx(r[0]), sy(r[c])))
            .collect();
        let col = colours[k % colours.len()];
        svg.push_str(&format!(
            "<polyline fill=\"none\" stroke=\"{col}\" stroke-width=\"2\" points=\"{}\"/>\n",
            pts.join(" ")
        ));
        svg.push_str(&format!(
            "<text x=\"{}\" y=\"{}\" fill=\"{col}\">{}</text>\n",
            w - m - 150.0,
            m + 15.0 * k as f64,
            header[c]
        ));
    }
    svg.push_str("</svg>\n");
    svg
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Spec §15.6.
    #[test]
    fn known_answers_15_6() {
        let base = StereoInputs::default();
        let d = design(StereoInputs {
            alpha_deg: Some(45.0),
            ..base
        })
        .unwrap();
        assert!((d.theta_deg - 26.565).abs() < 1e-3);
        assert!(
            (d.inner_mirror_mm - 32.466).abs() < 1e-3,
            "{}",
            d.inner_mirror_mm
        );
        assert!(
            (d.outer_mirror_mm - 62.720).abs() < 1e-3,
            "{}",
            d.outer_mirror_mm
        );
        assert!((d.baseline_mm - 217.398).abs() < 1e-3, "{}", d.baseline_mm);
        assert!(
            (d.baseline_printed_mm - 138.300).abs() < 1e-3,
            "{}",
            d.baseline_printed_mm
        );

        let best = design(base).unwrap();
        assert!(
            (best.inputs.alpha_deg.unwrap() - 52.57).abs() < 0.01,
            "α = {:?}",
            best.inputs.alpha_deg
        );
        assert!(
            (best.outer_mirror_mm - 57.561).abs() < 0.01,
            "{}",
            best.outer_mirror_mm
        );
        assert!(
            (best.baseline_mm - 119.756).abs() < 0.01,
            "{}",
            best.baseline_mm
        );
        assert!(
            (best.common_fov_mm - 975.0).abs() < 10.0,
            "{}",
            best.common_fov_mm
        );
        assert!(
            (best.depth_resolution_mm - 53.6).abs() < 0.05,
            "{}",
            best.depth_resolution_mm
        );
        assert!((best.fov_estimate_mm - 1000.0).abs() < 1e-9);
        assert!((best.focal_for_1m_mm - 6.4).abs() < 1e-12);

        let b = baseline_for_resolution(0.01, 2000.0, 6.4, 50.0);
        assert!((b - 128.1).abs() < 0.05);
        assert!((baseline_for_resolution_printed(0.01, 2000.0, 6.4, 50.0) - 121.9).abs() < 0.05);
        assert!((depth_resolution(0.01, 2000.0, 6.4, b) - 50.0).abs() < 1e-9);
        // Lens constraint at φ = 60°, lens 30 mm, p = 5 mm: η > 13.66 mm.
        assert!((best.eta_min_mm.unwrap() - 13.66).abs() < 0.01);
        assert!(best.self_occlusion_ok);
        assert!(
            !design(StereoInputs {
                eta_mm: 10.0,
                ..base
            })
            .unwrap()
            .self_occlusion_ok
        );
    }

    #[test]
    fn bad_inputs_are_errors_and_figure_data_is_written() {
        assert!(design(StereoInputs {
            focal_mm: 0.0,
            ..Default::default()
        })
        .is_err());
        assert!(design(StereoInputs {
            phi_deg: 95.0,
            ..Default::default()
        })
        .is_err());
        let csv = fig_3_41_csv(StereoInputs::default());
        assert!(csv.lines().count() > 20);
        assert!(csv_to_svg(&fig_3_40_csv(6.4, 2000.0), "FOV").contains("<polyline"));
    }
}
