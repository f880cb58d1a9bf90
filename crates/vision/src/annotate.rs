//! Drawing what vision found over the picture (`robosoc vision detect --annotate`).

use crate::{CameraVision, DetectionFrame, Projection};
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

/// Draws blobs and objects over the picture: boxes around blobs, a circle and heading line per
/// robot labelled `H<id>` / `A<id>`, a circle labelled `B` on the ball.
pub fn annotate(
    img: &mut RgbImage,
    vision: &CameraVision,
    det: &DetectionFrame,
    proj: &dyn Projection,
) {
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
