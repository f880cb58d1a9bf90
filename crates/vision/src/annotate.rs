//! Drawing what vision found over the picture (`robosoc vision detect --annotate`).

use crate::{CameraVision, DetectionFrame, Projection, Region};
use image::{Rgb, RgbImage};
use robosoc_geom::Vec2;

/// A 3 × 5 pixel font for labels (digits and a few capitals).
fn glyph(c: char) -> [u8; 5] {
    match c {
        '0' => [7, 5, 5, 5, 7],
        '1' => [2, 6, 2, 2, 7],
        '2' => [7, 1, 7, 4, 7],
        '3' => [7, 1, 7, 1, 7],
        '4' => [5, 5, 7, 1, 1],
        '5' => [7, 4, 7, 1, 7],
        '6' => [7, 4, 7, 5, 7],
        '7' => [7, 1, 1, 1, 1],
        '8' => [7, 5, 7, 5, 7],
        '9' => [7, 5, 7, 1, 7],
        'H' => [5, 5, 7, 5, 5],
        'A' => [2, 5, 7, 5, 5],
        'B' => [6, 5, 6, 5, 6],
        _ => [0, 0, 0, 0, 0],
    }
}

fn put(img: &mut RgbImage, x: i64, y: i64, c: [u8; 3]) {
    if x >= 0 && y >= 0 && (x as u32) < img.width() && (y as u32) < img.height() {
        img.put_pixel(x as u32, y as u32, Rgb(c));
    }
}

fn text(img: &mut RgbImage, x: i64, y: i64, s: &str, c: [u8; 3]) {
    for (k, ch) in s.chars().enumerate() {
        let g = glyph(ch);
        for (row, bits) in g.iter().enumerate() {
            for col in 0..3 {
                if bits >> (2 - col) & 1 == 1 {
                    for (dx, dy) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
                        put(
                            img,
                            x + k as i64 * 8 + col * 2 + dx,
                            y + row as i64 * 2 + dy,
                            c,
                        );
                    }
                }
            }
        }
    }
}

fn circle(img: &mut RgbImage, cx: f64, cy: f64, r: f64, c: [u8; 3]) {
    for k in 0..64 {
        let a = k as f64 / 64.0 * std::f64::consts::TAU;
        put(
            img,
            (cx + r * a.cos()).round() as i64,
            (cy + r * a.sin()).round() as i64,
            c,
        );
    }
}

fn line(img: &mut RgbImage, a: [f64; 2], b: [f64; 2], c: [u8; 3]) {
    let n = ((b[0] - a[0]).abs().max((b[1] - a[1]).abs()).ceil() as usize).max(1);
    for k in 0..=n {
        let t = k as f64 / n as f64;
        put(
            img,
            (a[0] + (b[0] - a[0]) * t).round() as i64,
            (a[1] + (b[1] - a[1]) * t).round() as i64,
            c,
        );
    }
}

/// A polyline of field points (m, at height `z`) drawn through the projection, finely sampled
/// so a distorted lens bends it as it bends the real lines.
fn field_path(img: &mut RgbImage, proj: &dyn Projection, pts: &[Vec2], z: f64, c: [u8; 3]) {
    for w in pts.windows(2) {
        let n = 24;
        let mut prev = proj.project(w[0], z);
        for k in 1..=n {
            let p = w[0] + (w[1] - w[0]) * (k as f64 / n as f64);
            let px = proj.project(p, z);
            line(img, prev, px, c);
            prev = px;
        }
    }
}

/// The outline of the field and its goals, grown by `m` (m) on every side.
fn outline(g: &robosoc_geom::FieldGeometry, m: f64) -> Vec<Vec2> {
    let (hl, hw) = (g.half_length() + m, g.width / 2.0 + m);
    let (gx, gy) = (g.half_length() + g.goal_depth + m, g.goal_width / 2.0 + m);
    [
        (-hl, -hw),
        (hl, -hw),
        (hl, -gy),
        (gx, -gy),
        (gx, gy),
        (hl, gy),
        (hl, hw),
        (-hl, hw),
        (-hl, gy),
        (-gx, gy),
        (-gx, -gy),
        (-hl, -gy),
        (-hl, -hw),
    ]
    .iter()
    .map(|&(x, y)| Vec2::new(x, y))
    .collect()
}

/// Draws the field's lines through the projection: the outline with the goals, the centre
/// line and circle, the goal areas and the marks' crosses.
pub fn field_lines(
    img: &mut RgbImage,
    proj: &dyn Projection,
    g: &robosoc_geom::FieldGeometry,
    c: [u8; 3],
) {
    field_path(img, proj, &outline(g, 0.0), 0.0, c);
    let (hl, hw) = (g.half_length(), g.width / 2.0);
    field_path(
        img,
        proj,
        &[Vec2::new(0.0, -hw), Vec2::new(0.0, hw)],
        0.0,
        c,
    );
    let r = g.centre_circle_radius;
    let circle: Vec<Vec2> = (0..=48)
        .map(|k| Vec2::from_angle(k as f64 / 48.0 * std::f64::consts::TAU) * r)
        .collect();
    field_path(img, proj, &circle, 0.0, c);
    if g.goal_area_depth > 0.0 {
        for s in [-1.0, 1.0] {
            let (x0, x1, y) = (
                s * hl,
                s * (hl - g.goal_area_depth),
                g.goal_area_width / 2.0,
            );
            let area = [
                Vec2::new(x0, -y),
                Vec2::new(x1, -y),
                Vec2::new(x1, y),
                Vec2::new(x0, y),
            ];
            field_path(img, proj, &area, 0.0, c);
        }
    }
    for (name, p) in crate::calibrate::landmarks(g) {
        if name.ends_with("free-ball") || name.ends_with("penalty-mark") {
            let d = 0.025;
            field_path(
                img,
                proj,
                &[p - Vec2::new(d, 0.0), p + Vec2::new(d, 0.0)],
                0.0,
                c,
            );
            field_path(
                img,
                proj,
                &[p - Vec2::new(0.0, d), p + Vec2::new(0.0, d)],
                0.0,
                c,
            );
        }
    }
}

/// Draws a landmark calibration's check: the field's lines through it (cyan), each landmark
/// as clicked (green cross) and where the fit puts it (red circle, with its index).
pub fn calibration(
    img: &mut RgbImage,
    cal: &crate::calibrate::Calibration,
    g: &robosoc_geom::FieldGeometry,
) {
    field_lines(img, cal, g, [0, 230, 230]);
    for r in &cal.residuals {
        let (x, y) = (r.pixel[0], r.pixel[1]);
        line(img, [x - 6.0, y], [x + 6.0, y], [40, 255, 40]);
        line(img, [x, y - 6.0], [x, y + 6.0], [40, 255, 40]);
        circle(img, r.predicted[0], r.predicted[1], 4.0, [255, 40, 40]);
        text(
            img,
            x as i64 + 6,
            y as i64 + 6,
            &r.index.to_string(),
            [255, 255, 255],
        );
    }
}

/// Draws the region of interest: the field's lines reprojected through the calibration (to
/// check the fit against the picture) and the region's edge, or a mask's edge.
fn region(img: &mut RgbImage, vision: &CameraVision, proj: &dyn Projection) {
    const LINES: [u8; 3] = [0, 230, 230];
    const EDGE: [u8; 3] = [255, 0, 255];
    match vision.region() {
        Some(Region::Field { geometry, margin }) => {
            field_lines(img, proj, geometry, LINES);
            field_path(img, proj, &outline(geometry, *margin), 0.0, EDGE);
        }
        Some(Region::Mask(m)) | Some(Region::Both(_, m)) => {
            if let Some(Region::Both(inner, _)) = vision.region() {
                if let Region::Field { geometry, margin } = inner.as_ref() {
                    field_path(img, proj, &outline(geometry, *margin), 0.0, EDGE);
                }
            }
            let inside = |x: u32, y: u32| m.get_pixel(x, y).0[0] > 127;
            for y in 0..m.height().min(img.height()) {
                for x in 0..m.width().min(img.width()) {
                    let edge = inside(x, y)
                        && ((x + 1 < m.width() && !inside(x + 1, y))
                            || (y + 1 < m.height() && !inside(x, y + 1))
                            || (x > 0 && !inside(x - 1, y))
                            || (y > 0 && !inside(x, y - 1)));
                    if edge {
                        put(img, x as i64, y as i64, EDGE);
                    }
                }
            }
        }
        None => {}
    }
}

/// Draws blobs and objects over the picture: the region of interest (reprojected field lines in
/// cyan, the region's edge in magenta), boxes around blobs, a red cross through each blob the
/// region or an area limit rejected, each fitted pattern's patches where the fit puts them (so
/// a wrong id or a mirrored read shows), a circle and heading line per robot labelled `H<id>` /
/// `A<id>`, a circle labelled `B` on the ball.
pub fn annotate(
    img: &mut RgbImage,
    vision: &CameraVision,
    det: &DetectionFrame,
    proj: &dyn Projection,
) {
    region(img, vision, proj);
    for b in vision.rejected() {
        let c = [255, 40, 40];
        let (x0, y0, x1, y1) = (
            b.min_x as f64 - 1.0,
            b.min_y as f64 - 1.0,
            b.max_x as f64 + 1.0,
            b.max_y as f64 + 1.0,
        );
        line(img, [x0, y0], [x1, y1], c);
        line(img, [x0, y1], [x1, y0], c);
    }
    for b in vision.blobs() {
        let c = [200, 200, 200];
        for x in b.min_x..=b.max_x {
            put(img, x as i64, b.min_y as i64 - 1, c);
            put(img, x as i64, b.max_y as i64 + 1, c);
        }
        for y in b.min_y..=b.max_y {
            put(img, b.min_x as i64 - 1, y as i64, c);
            put(img, b.max_x as i64 + 1, y as i64, c);
        }
    }
    if let Some(b) = det.balls.first() {
        circle(
            img,
            b.pixel_x as f64,
            b.pixel_y as f64,
            10.0,
            [255, 255, 255],
        );
        text(
            img,
            b.pixel_x as i64 + 12,
            b.pixel_y as i64 - 5,
            "B",
            [255, 255, 255],
        );
    }
    let patterns = vision.patterns();
    for f in vision.fits() {
        let (list, c) = match f.side {
            robosoc_geom::Side::Home => (&det.robots_home, [80, 160, 255]),
            robosoc_geom::Side::Away => (&det.robots_away, [255, 230, 40]),
        };
        let Some(r) = list.iter().find(|r| r.robot_id == Some(f.robot_id)) else {
            continue;
        };
        let Some(p) = patterns.get(f.pattern) else {
            continue;
        };
        for patch in std::iter::once(&p.team).chain(&p.patches) {
            let pts: Vec<Vec2> = patch
                .outline()
                .into_iter()
                .map(|q| f.centre + q.rotated(f.rotation))
                .collect();
            field_path(img, proj, &pts, r.height, c);
        }
    }
    for (tag, list, c) in [
        ("H", &det.robots_home, [80, 160, 255]),
        ("A", &det.robots_away, [255, 230, 40]),
    ] {
        for r in list {
            let p = [r.pixel_x as f64, r.pixel_y as f64];
            circle(img, p[0], p[1], 16.0, c);
            if let Some(th) = r.orientation {
                let tip = proj.project(Vec2::new(r.x, r.y) + Vec2::from_angle(th) * 0.06, r.height);
                line(img, p, tip, c);
            }
            let label = format!(
                "{tag}{}",
                r.robot_id.map_or(String::new(), |i| i.to_string())
            );
            text(img, p[0] as i64 + 18, p[1] as i64 - 18, &label, c);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{colours, WIDE};
    use crate::CameraVisionConfig;
    use robosoc_geom::FieldPreset;

    /// Each fitted pattern is drawn where the fit puts its patches: a robot's outline in its
    /// team's colour around its jacket.
    #[test]
    fn each_fitted_pattern_is_drawn_over_its_jacket() {
        let (cam, colours) = (WIDE, colours());
        let cfg = CameraVisionConfig {
            incremental: false,
            ..Default::default()
        };
        let mut v = CameraVision::new(cfg, colours.clone()).unwrap();
        let mut img = RgbImage::from_pixel(320, 240, Rgb([20, 20, 20]));
        // A jacket at the centre: team patch left of the id patch, 3 × 7 px each.
        for y in 116..123 {
            for x in 155..158 {
                img.put_pixel(x, y, Rgb(colours.home_team));
            }
            for x in 159..162 {
                img.put_pixel(x, y, Rgb(colours.ids[0]));
            }
        }
        let mut det = DetectionFrame::default();
        v.detect(img.as_raw(), 320, 240, &cam, &[], &mut det);
        assert_eq!(v.fits().len(), 1);
        let before = img.pixels().filter(|p| p.0 == [80, 160, 255]).count();
        annotate(&mut img, &v, &det, &cam);
        // The outline hugs the jacket: blue pixels within a few px of it, beyond the circle.
        let near = (150..167)
            .flat_map(|x| (111..128).map(move |y| (x, y)))
            .filter(|&(x, y)| img.get_pixel(x, y).0 == [80, 160, 255])
            .count();
        assert_eq!(before, 0);
        assert!(near >= 12, "{near}");
    }

    /// With a field region the picture shows the reprojected field (cyan), the region's edge
    /// (magenta) and a red cross over a blob the region rejected.
    #[test]
    fn the_region_and_its_rejected_blobs_are_drawn() {
        let (cam, colours) = (WIDE, colours());
        let cfg = CameraVisionConfig {
            incremental: false,
            ..Default::default()
        };
        let mut v = CameraVision::new(cfg, colours).unwrap();
        v.set_region(Some(Region::field(FieldPreset::Vsss3v3.geometry(), 0.03)));
        // An orange disc 1 m beyond the side wall.
        let mut img = RgbImage::from_pixel(320, 240, Rgb([20, 20, 20]));
        for y in 5..15 {
            for x in 40..50 {
                img.put_pixel(x, y, Rgb([255, 125, 15]));
            }
        }
        let mut det = DetectionFrame::default();
        v.detect(img.as_raw(), 320, 240, &cam, &[], &mut det);
        assert!(det.balls.is_empty());
        assert_eq!(v.rejected().len(), 1);
        annotate(&mut img, &v, &det, &cam);
        let count = |c: [u8; 3]| img.pixels().filter(|p| p.0 == c).count();
        assert!(count([0, 230, 230]) > 300, "field lines");
        assert!(count([255, 0, 255]) > 300, "region edge");
        assert!(count([255, 40, 40]) > 15, "rejected blob");
    }
}
