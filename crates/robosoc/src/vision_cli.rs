//! `robosoc vision calibrate` and `robosoc vision detect`: threshold sampling from an image
//! rectangle (spec `vision.md` §8.2, steps 1–6), and detection with annotation on images and
//! videos, with per-object detection rates and jitter for recordings.

use image::{Rgb, RgbImage};
use robosoc_geom::{FieldPreset, Vec2};
use robosoc_vision::calibrate::{landmarks, Calibration, Correspondence};
use robosoc_vision::lut::{thresholds_from_samples, ClassThresholds, System};
use robosoc_vision::{CameraVision, CameraVisionConfig, DetectionFrame, JacketColours, Projection};
use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::capture;

/// A thresholds file: the classifier, its classes and the jacket geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThresholdsFile {
    /// Classifier the thresholds are written for.
    pub system: System,
    /// Smallest blob kept (px).
    #[serde(default = "default_min_area")]
    pub min_area: u32,
    /// Angle added to the team→id patch direction to get the heading (degrees).
    #[serde(default)]
    pub heading_offset_deg: f64,
    /// Distance between team and id patch centres (m).
    #[serde(default = "default_sep")]
    pub patch_separation: f64,
    /// Largest team–id patch distance accepted (m).
    #[serde(default = "default_max_sep")]
    pub max_patch_separation: f64,
    /// Classes: `ball`, `home`, `away`, `id0`, `id1`, …
    #[serde(default)]
    pub classes: Vec<ClassThresholds>,
}

fn default_min_area() -> u32 {
    8
}
fn default_sep() -> f64 {
    0.035
}
fn default_max_sep() -> f64 {
    0.06
}

impl ThresholdsFile {
    /// Reads a thresholds file.
    pub fn load(p: &Path) -> Result<Self, String> {
        let text = std::fs::read_to_string(p)
            .map_err(|e| format!("cannot read thresholds {}: {e}", p.display()))?;
        toml::from_str(&text).map_err(|e| {
            format!(
                "thresholds {}: {}",
                p.display(),
                e.to_string().trim().replace('\n', " ")
            )
        })
    }

    /// Writes it (whole file, replaced atomically).
    pub fn save(&self, p: &Path) -> Result<(), String> {
        let text = format!(
            "# robosoc vision thresholds (written by `robosoc vision calibrate`)\n{}",
            toml::to_string(self).map_err(|e| e.to_string())?
        );
        let tmp = p.with_extension("toml.tmp");
        std::fs::write(&tmp, text).map_err(|e| format!("cannot write {}: {e}", tmp.display()))?;
        std::fs::rename(&tmp, p).map_err(|e| format!("cannot write {}: {e}", p.display()))
    }

    /// The classes in pipeline order (ball, home, away, id0…); absent ones never match.
    pub fn ordered(&self) -> Vec<ClassThresholds> {
        let ids = self
            .classes
            .iter()
            .filter_map(|c| {
                c.name
                    .strip_prefix("id")
                    .and_then(|n| n.parse::<usize>().ok())
            })
            .max()
            .map_or(0, |m| m + 1);
        let mut names = vec!["ball".to_string(), "home".into(), "away".into()];
        names.extend((0..ids).map(|k| format!("id{k}")));
        names
            .into_iter()
            .map(|n| {
                self.classes
                    .iter()
                    .find(|c| c.name == n)
                    .cloned()
                    .unwrap_or(ClassThresholds {
                        name: n,
                        min: [1, 1, 1],
                        max: [0, 0, 0],
                    })
            })
            .collect()
    }

    /// A vision pipeline using these thresholds.
    pub fn vision(&self, incremental: bool) -> Result<CameraVision, String> {
        let ordered = self.ordered();
        let ids = ordered.len().saturating_sub(3).max(1);
        let cfg = CameraVisionConfig {
            system: self.system,
            min_area: self.min_area,
            incremental,
            max_patch_separation: self.max_patch_separation,
            thresholds: Some(ordered),
            ..Default::default()
        };
        CameraVision::new(
            cfg,
            JacketColours {
                home_team: [0; 3],
                away_team: [0; 3],
                ids: vec![[0; 3]; ids],
                ball: [0; 3],
                patch_area: 0.03 * 0.065,
                heading_offset: self.heading_offset_deg.to_radians(),
                patch_separation: self.patch_separation,
            },
        )
        .map_err(|e| e.to_string())
    }
}

/// Parses `X,Y,W,H`.
pub fn parse_rect(s: &str) -> Result<[u32; 4], String> {
    let v: Vec<u32> = s
        .split(',')
        .map(|p| p.trim().parse::<u32>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("expected X,Y,W,H in pixels, got '{s}'"))?;
    match v[..] {
        [x, y, w, h] if w > 0 && h > 0 => Ok([x, y, w, h]),
        _ => Err(format!("expected X,Y,W,H with W, H > 0, got '{s}'")),
    }
}

/// Samples the rectangle and returns the class thresholds (min/max of the converted pixels,
/// widened by `margin` of each span and by `luma` of the full luminance range).
pub fn calibrate_class(
    img: &RgbImage,
    rect: [u32; 4],
    name: &str,
    system: System,
    margin: f64,
    luma: f64,
) -> Result<ClassThresholds, String> {
    let [x, y, w, h] = rect;
    if x + w > img.width() || y + h > img.height() {
        return Err(format!(
            "rectangle {x},{y},{w},{h} is outside the {}x{} image",
            img.width(),
            img.height()
        ));
    }
    let samples = (y..y + h)
        .flat_map(|j| (x..x + w).map(move |i| (i, j)))
        .map(|(i, j)| img.get_pixel(i, j).0);
    thresholds_from_samples(name, system, samples, margin, luma)
        .ok_or_else(|| "empty rectangle".to_string())
}

/// Landmarks file: pixel positions of named field landmarks.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandmarksFile {
    /// Field preset the names refer to.
    pub field: String,
    /// Camera height (m), for markers above the floor.
    #[serde(default = "default_height")]
    pub camera_height: f64,
    /// Fit a radial distortion term.
    #[serde(default)]
    pub fit_distortion: bool,
    /// The points.
    pub points: Vec<LandmarkPoint>,
}

fn default_height() -> f64 {
    2.0
}

/// One landmark seen in the image.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LandmarkPoint {
    /// Landmark name (see `robosoc_vision::calibrate::landmarks`).
    pub name: String,
    /// Pixel position.
    pub pixel: [f64; 2],
}

/// Fits a calibration from a landmarks file.
pub fn load_calibration(p: &Path, width: u32, height: u32) -> Result<Calibration, String> {
    let text = std::fs::read_to_string(p)
        .map_err(|e| format!("cannot read landmarks {}: {e}", p.display()))?;
    let file: LandmarksFile = toml::from_str(&text).map_err(|e| {
        format!(
            "landmarks {}: {}",
            p.display(),
            e.to_string().trim().replace('\n', " ")
        )
    })?;
    let field = FieldPreset::from_name(&file.field)
        .map_err(|e| e.to_string())?
        .geometry();
    let known = landmarks(&field);
    let mut pairs = Vec::new();
    for pt in &file.points {
        let (_, pos) = known.iter().find(|(n, _)| *n == pt.name).ok_or_else(|| {
            format!(
                "landmarks {}: unknown landmark '{}' (known: {})",
                p.display(),
                pt.name,
                known
                    .iter()
                    .map(|k| k.0.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        })?;
        pairs.push(Correspondence {
            pixel: pt.pixel,
            field: *pos,
        });
    }
    Calibration::fit(
        &pairs,
        width,
        height,
        file.camera_height,
        file.fit_distortion,
    )
    .map_err(|e| format!("landmarks {}: {e}", p.display()))
}

/// A field-covering calibration for images without landmarks: the field fills the image like the
/// synthetic camera frames it.
pub fn default_calibration(width: u32, height: u32, preset: &str) -> Result<Calibration, String> {
    let field = FieldPreset::from_name(preset)
        .map_err(|e| e.to_string())?
        .geometry();
    let cam = robosoc_sim::Camera::new(
        robosoc_sim::CameraConfig {
            width,
            height,
            ..robosoc_sim::CameraConfig::ideal()
        },
        &field,
        0.075,
        0.02135,
        0,
    )?;
    let pairs: Vec<Correspondence> = landmarks(&field)
        .into_iter()
        .map(|(_, p)| Correspondence {
            pixel: cam.project(p, 0.0),
            field: p,
        })
        .collect();
    Calibration::fit(&pairs, width, height, 2.0, false).map_err(|e| e.to_string())
}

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

/// Per-object statistics over a recording.
#[derive(Debug, Clone, Serialize)]
pub struct ObjectStats {
    /// `ball`, `home0`, `away2`, …
    pub object: String,
    /// Fraction of frames it was found in.
    pub found: f64,
    /// Mean field position (m).
    pub mean: [f64; 2],
    /// Standard deviation of the position over time (mm): the jitter.
    pub jitter_mm: [f64; 2],
    /// Standard deviation of the heading (degrees), robots only.
    pub heading_jitter_deg: Option<f64>,
}

/// Runs detection over every frame of `input`.
pub struct DetectReport {
    /// Frames processed.
    pub frames: usize,
    /// Per-frame detections.
    pub detections: Vec<DetectionFrame>,
    /// Per-object statistics.
    pub stats: Vec<ObjectStats>,
    /// Capture-ring counters, when the input was paced in real time.
    pub ring: Option<crate::ring::RingStats>,
}

/// Detects on an image, directory or video; writes annotated output when asked.
#[allow(clippy::too_many_arguments)]
pub fn detect(
    input: &Path,
    thresholds: &ThresholdsFile,
    landmarks: Option<&Path>,
    preset: &str,
    annotate_out: Option<&Path>,
    max_frames: Option<usize>,
    realtime: bool,
) -> Result<DetectReport, String> {
    let src = capture::open(input)?;
    let (w, h) = src.size();
    let fps = src.fps().unwrap_or(25.0);
    // Real time: a capture thread delivers frames at the source's rate through the four-buffer
    // ring and processing takes the newest; otherwise every frame is read in turn.
    let mut ring = realtime.then(|| crate::ring::Ring::start(src, Some(fps)));
    let mut src = if ring.is_some() {
        None
    } else {
        Some(capture::open(input)?)
    };
    let cal = match landmarks {
        Some(p) => load_calibration(p, w, h)?,
        None => default_calibration(w, h, preset)?,
    };
    let video_out = annotate_out.filter(|p| {
        matches!(
            p.extension().and_then(|e| e.to_str()),
            Some("mp4" | "avi" | "mkv" | "webm")
        )
    });
    let mut encoder = match video_out {
        Some(p) => Some(
            std::process::Command::new("ffmpeg")
                .args([
                    "-v",
                    "error",
                    "-y",
                    "-f",
                    "rawvideo",
                    "-pix_fmt",
                    "rgb24",
                    "-s",
                    &format!("{w}x{h}"),
                    "-r",
                    "25",
                    "-i",
                    "-",
                    "-pix_fmt",
                    "yuv420p",
                ])
                .arg(p)
                .stdin(std::process::Stdio::piped())
                .spawn()
                .map_err(|e| format!("cannot run ffmpeg to write {}: {e}", p.display()))?,
        ),
        None => None,
    };
    let mut vision = thresholds.vision(true)?;
    let mut detections = Vec::new();
    let mut n = 0usize;
    loop {
        let (img, seq, lent) = match (&mut ring, &mut src) {
            (Some(r), _) => match r.take_newest()? {
                Some(c) => (c.image.clone(), c.seq, Some(c)),
                None => break,
            },
            (None, Some(s)) => match s.next_frame()? {
                Some(img) => (img, n as u64, None),
                None => break,
            },
            (None, None) => break,
        };
        if let (Some(r), Some(c)) = (ring.as_mut(), lent) {
            r.release(c);
        }
        let mut det = DetectionFrame {
            frame_number: seq,
            ..Default::default()
        };
        vision.detect(img.as_raw(), w, h, &cal, &[], &mut det);
        det.pixels_processed = vision.pixels_processed;
        if let Some(out) = annotate_out {
            let mut pic = img.clone();
            annotate(&mut pic, &vision, &det, &cal);
            match encoder.as_mut() {
                Some(child) => {
                    use std::io::Write;
                    child
                        .stdin
                        .as_mut()
                        .ok_or("ffmpeg has no input")?
                        .write_all(pic.as_raw())
                        .map_err(|e| format!("writing {}: {e}", out.display()))?;
                }
                None if n == 0 => pic
                    .save(out)
                    .map_err(|e| format!("cannot write {}: {e}", out.display()))?,
                None => {}
            }
        }
        detections.push(det);
        n += 1;
        if max_frames.is_some_and(|m| n >= m) {
            break;
        }
    }
    if let Some(mut child) = encoder {
        drop(child.stdin.take());
        let _ = child.wait();
    }
    if n == 0 {
        return Err(format!("no frames in {}", input.display()));
    }
    let ring = ring.map(|r| r.stats());
    Ok(DetectReport {
        frames: n,
        stats: statistics(&detections),
        detections,
        ring,
    })
}

fn statistics(dets: &[DetectionFrame]) -> Vec<ObjectStats> {
    let mut keys: Vec<String> = vec!["ball".into()];
    for d in dets {
        for (tag, list) in [("home", &d.robots_home), ("away", &d.robots_away)] {
            for r in list {
                let k = format!("{tag}{}", r.robot_id.unwrap_or(0));
                if !keys.contains(&k) {
                    keys.push(k);
                }
            }
        }
    }
    keys[1..].sort();
    keys.iter()
        .map(|k| {
            let mut pts: Vec<(f64, f64, Option<f64>)> = Vec::new();
            for d in dets {
                if k == "ball" {
                    if let Some(b) = d.balls.first() {
                        pts.push((b.x, b.y, None));
                    }
                } else {
                    let (list, id) = if let Some(n) = k.strip_prefix("home") {
                        (&d.robots_home, n)
                    } else {
                        (&d.robots_away, &k[4..])
                    };
                    let id: u32 = id.parse().unwrap_or(0);
                    if let Some(r) = list.iter().find(|r| r.robot_id == Some(id)) {
                        pts.push((r.x, r.y, r.orientation));
                    }
                }
            }
            let n = pts.len().max(1) as f64;
            let mx = pts.iter().map(|p| p.0).sum::<f64>() / n;
            let my = pts.iter().map(|p| p.1).sum::<f64>() / n;
            let sx = (pts.iter().map(|p| (p.0 - mx).powi(2)).sum::<f64>() / n).sqrt();
            let sy = (pts.iter().map(|p| (p.1 - my).powi(2)).sum::<f64>() / n).sqrt();
            let heading = if k == "ball" {
                None
            } else {
                let angles: Vec<f64> = pts.iter().filter_map(|p| p.2).collect();
                // Circular spread about the mean direction.
                let (c, s) = angles
                    .iter()
                    .fold((0.0, 0.0), |a, t| (a.0 + t.cos(), a.1 + t.sin()));
                let mean = s.atan2(c);
                let var = angles
                    .iter()
                    .map(|t| robosoc_geom::angle_diff(*t, mean).powi(2))
                    .sum::<f64>()
                    / angles.len().max(1) as f64;
                Some(var.sqrt().to_degrees())
            };
            ObjectStats {
                object: k.clone(),
                found: pts.len() as f64 / dets.len() as f64,
                mean: [mx, my],
                jitter_mm: [sx * 1e3, sy * 1e3],
                heading_jitter_deg: heading,
            }
        })
        .collect()
}
