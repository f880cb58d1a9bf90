//! `robosoc vision detect`: the vision stage on an image, a directory of images or a video,
//! with annotation and per-object detection rates and jitter for recordings.

use robosoc_capture as capture;
use robosoc_vision::annotate::annotate;
use robosoc_vision::files::{load_landmarks, ThresholdsFile};

use crate::camera::default_calibration;
use robosoc_vision::DetectionFrame;
use serde::Serialize;
use std::path::Path;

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
    /// The source's frame rate (25 when it has none, as a directory of images).
    pub fps: f64,
    /// Robots that lost their id to a better-fitting robot of the same team and id.
    pub duplicate_ids: u64,
    /// Per-frame detections.
    pub detections: Vec<DetectionFrame>,
    /// Per-object statistics.
    pub stats: Vec<ObjectStats>,
    /// Capture-ring counters, when the input was paced in real time.
    pub ring: Option<robosoc_capture::ring::RingStats>,
}

/// How image pixels map to field coordinates.
#[derive(Debug, Clone, Copy)]
pub enum Mapping<'a> {
    /// A landmarks file fitted to the image.
    Landmarks(&'a Path),
    /// No landmarks: the field of this preset fills the image.
    Field(&'a str),
    /// No field in view (a tag sheet, a bench test): this many pixels per metre, centred.
    Flat(f64),
}

/// Detects on an image, directory or video; writes annotated output when asked.
pub fn detect(
    input: &Path,
    thresholds: &ThresholdsFile,
    mapping: Mapping<'_>,
    annotate_out: Option<&Path>,
    max_frames: Option<usize>,
    realtime: bool,
) -> crate::Result<DetectReport> {
    let src = capture::open(input)?;
    let (w, h) = src.size();
    let fps = src.fps().unwrap_or(25.0);
    // Real time: a capture thread delivers frames at the source's rate through the four-buffer
    // ring and processing takes the newest; otherwise every frame is read in turn.
    let mut ring = realtime.then(|| robosoc_capture::ring::Ring::start(src, Some(fps)));
    let mut src = if ring.is_some() {
        None
    } else {
        Some(capture::open(input)?)
    };
    let preset_field = |preset: &str| -> crate::Result<robosoc_geom::FieldGeometry> {
        Ok(robosoc_geom::FieldPreset::from_name(preset)
            .map_err(|e| e.to_string())?
            .geometry())
    };
    let (cal, field) = match mapping {
        Mapping::Landmarks(p) => load_landmarks(p, w, h)?,
        Mapping::Field(preset) => (default_calibration(w, h, preset)?, preset_field(preset)?),
        Mapping::Flat(px_per_m) => (
            robosoc_vision::calibrate::Calibration::flat(w, h, px_per_m)?,
            preset_field("vsss-3v3")?,
        ),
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
                    &fps.to_string(),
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
    vision.set_region(thresholds.region(&field, w, h)?);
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
        return Err(format!("no frames in {}", input.display()).into());
    }
    let ring = ring.map(|r| r.stats());
    Ok(DetectReport {
        frames: n,
        fps,
        duplicate_ids: vision.duplicate_ids,
        stats: statistics(&detections),
        detections,
        ring,
    })
}

/// Writes per-frame detections as CSV (the columns of a log's `detections.csv`, times at the
/// source's frame rate `fps`), so a spreadsheet or a script reads a video's results without
/// the JSON report.
pub fn write_csv(path: &Path, dets: &[DetectionFrame], fps: f64) -> crate::Result<()> {
    use std::io::Write;
    let fail = |e: std::io::Error| format!("cannot write {}: {e}", path.display());
    let mut out = std::io::BufWriter::new(std::fs::File::create(path).map_err(fail)?);
    writeln!(out, "{}", robosoc_log::DETECTIONS_HEADER).map_err(fail)?;
    for d in dets {
        let t = d.frame_number as f64 / fps;
        let row = |team, robot_id, x, y, orientation, confidence, pixel: [f32; 2], area| {
            robosoc_log::DetectionRow {
                frame: d.frame_number,
                t,
                team,
                robot_id,
                x,
                y,
                orientation,
                confidence,
                pixel,
                area,
            }
        };
        for b in &d.balls {
            let r = row(
                None,
                None,
                b.x,
                b.y,
                None,
                b.confidence,
                [b.pixel_x, b.pixel_y],
                Some(b.area),
            );
            writeln!(out, "{r}").map_err(fail)?;
        }
        for (team, robots) in [("home", &d.robots_home), ("away", &d.robots_away)] {
            for r in robots {
                let p = [r.pixel_x, r.pixel_y];
                let r = row(
                    Some(team),
                    r.robot_id,
                    r.x,
                    r.y,
                    r.orientation,
                    r.confidence,
                    p,
                    None,
                );
                writeln!(out, "{r}").map_err(fail)?;
            }
        }
    }
    out.flush().map_err(fail)?;
    Ok(())
}

/// The statistics key of a robot: `home3`, or `home-noid` for robots seen without an id patch
/// (not `home0`: that is a robot that wears id 0).
fn id_key(tag: &str, id: Option<u32>) -> String {
    match id {
        Some(n) => format!("{tag}{n}"),
        None => format!("{tag}-noid"),
    }
}

fn statistics(dets: &[DetectionFrame]) -> Vec<ObjectStats> {
    let mut keys: Vec<String> = vec!["ball".into()];
    for d in dets {
        for (tag, list) in [("home", &d.robots_home), ("away", &d.robots_away)] {
            for r in list {
                let k = id_key(tag, r.robot_id);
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
                    let id: Option<u32> = id.parse().ok();
                    if let Some(r) = list.iter().find(|r| r.robot_id == id) {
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

#[cfg(test)]
mod tests {
    use super::*;
    use robosoc_vision::DetectionRobot;

    /// A robot seen without its id patch is counted as `home-noid`, apart from the robot that
    /// wears id 0 (issue 17: lone patches were reported as `away0 … heading 0.0°`).
    #[test]
    fn robots_without_an_id_are_not_counted_as_id_0() {
        let robot = |id: Option<u32>, x: f64| DetectionRobot {
            confidence: 1.0,
            robot_id: id,
            x,
            y: 0.0,
            orientation: id.map(|_| 0.5),
            pixel_x: 0.0,
            pixel_y: 0.0,
            height: 0.075,
        };
        let frames: Vec<DetectionFrame> = (0..4)
            .map(|k| DetectionFrame {
                robots_home: if k < 2 {
                    vec![robot(Some(0), 0.1), robot(None, 0.5)]
                } else {
                    vec![robot(Some(0), 0.1)]
                },
                ..Default::default()
            })
            .collect();
        let s = statistics(&frames);
        let names: Vec<_> = s.iter().map(|s| s.object.as_str()).collect();
        assert_eq!(names, ["ball", "home-noid", "home0"]);
        assert_eq!(s[1].found, 0.5);
        assert!((s[1].mean[0] - 0.5).abs() < 1e-12);
        assert_eq!(s[2].found, 1.0);
        assert!((s[2].mean[0] - 0.1).abs() < 1e-12);
    }
}
