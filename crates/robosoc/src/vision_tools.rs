//! `robosoc vision bench` (Table 3.1 reproduced) and `robosoc vision accuracy`: the vision
//! pipeline measured on frames rendered by the synthetic camera during a chaser match.

use robosoc_geom::{Side, WorldState, FRAME_DT};
use robosoc_sim::{Camera, CameraConfig};
use robosoc_vision::label::Labeller;
use robosoc_vision::lut::{ColourTable, System};
use robosoc_vision::{CameraVision, CameraVisionConfig, DetectionFrame, JacketColours, Prediction};
use serde::Serialize;
use std::time::Instant;

use crate::config::MatchConfig;
use crate::match_loop::Match;

/// Table 3.1 of the thesis: (system, objects, incremental ms, full ms, LUT update).
pub const THESIS_TABLE_3_1: [(u32, u32, f64, f64, &str); 12] = [
    (1, 4, 5.27, 15.54, "909 ms"),
    (1, 7, 5.62, 20.97, "909 ms"),
    (1, 11, 5.95, 28.34, "909 ms"),
    (2, 4, 5.38, 21.89, "8.2 µs"),
    (2, 7, 5.64, 30.37, "8.2 µs"),
    (2, 11, 5.99, 41.72, "8.2 µs"),
    (3, 4, 5.34, 17.22, "8.2 µs"),
    (3, 7, 5.56, 23.41, "8.2 µs"),
    (3, 11, 5.85, 31.68, "8.2 µs"),
    (4, 4, 5.15, 14.34, "19.2 µs"),
    (4, 7, 5.38, 19.22, "19.2 µs"),
    (4, 11, 5.68, 25.76, "19.2 µs"),
];

/// The jacket colours the camera of `cfg` paints, for the vision stage.
pub fn jacket_colours(cfg: &MatchConfig) -> JacketColours {
    let c = &cfg.camera.colours;
    let j = &cfg.camera.jacket;
    JacketColours {
        home_team: c.home_team.0,
        away_team: c.away_team.0,
        ids: c.ids.iter().map(|x| x.0).collect(),
        ball: c.ball.0,
        patch_area: j.team.size.x * j.team.size.y,
        heading_offset: j.heading_offset(),
        patch_separation: (j.id.centre - j.team.centre).norm(),
    }
}

/// The synthetic camera of a match configuration (its field, robot and ball sizes, seed).
pub fn camera(cfg: &MatchConfig) -> Result<Camera, String> {
    camera_at(cfg, cfg.camera.clone(), cfg.seed)
}

/// The colour vision for the camera of `cfg` (`cfg.vision.camera` with the camera's robot
/// height and the ball's radius filled in).
pub fn camera_vision(cfg: &MatchConfig) -> Result<CameraVision, String> {
    let mut vc = cfg.vision.camera.clone();
    vc.robot_height = cfg.camera.robot_height;
    vc.ball_radius = cfg.physics.ball.radius;
    CameraVision::new(vc, jacket_colours(cfg)).map_err(|e| e.to_string())
}

/// The synthetic camera over the field of `base`, configured by `cfg`.
pub fn camera_at(base: &MatchConfig, cfg: CameraConfig, seed: u64) -> Result<Camera, String> {
    Camera::new(
        cfg,
        &base.field_geometry()?,
        base.physics.robot.size,
        base.physics.ball.radius,
        seed,
    )
    .map_err(|e| e.to_string())
}

/// Truth states of a chaser match with `home` and `away` robots, one per frame.
fn match_states(
    home: usize,
    away: usize,
    frames: usize,
    seed: u64,
) -> Result<Vec<WorldState>, String> {
    let cfg = MatchConfig {
        seed,
        duration: Some(frames as f64 * FRAME_DT + 1.0),
        robots_per_team: Some(home.max(away)),
        ..MatchConfig::default()
    };
    let mut m = Match::new(cfg)?;
    let mut out = Vec::with_capacity(frames);
    // Skip the kick-off so the robots are spread over the field and moving.
    for _ in 0..60 {
        m.step();
    }
    while out.len() < frames {
        m.step();
        let mut s = m.simulator().state();
        s.robots.retain(|r| match r.id.side {
            Side::Home => (r.id.number as usize) < home,
            Side::Away => (r.id.number as usize) < away,
        });
        out.push(s);
    }
    Ok(out)
}

fn predictions(s: &WorldState) -> Vec<Prediction> {
    let mut p = vec![Prediction {
        robot: None,
        pos: s.ball.pos + s.ball.vel * FRAME_DT,
        speed: s.ball.vel.norm(),
    }];
    for r in &s.robots {
        p.push(Prediction {
            robot: Some((r.id.side, r.id.number as u32)),
            pos: r.pose.position() + r.vel * FRAME_DT,
            speed: r.vel.norm(),
        });
    }
    p
}

/// One row of the reproduced Table 3.1.
#[derive(Debug, Clone, Serialize)]
pub struct BenchRow {
    /// Image size.
    pub resolution: String,
    /// Thesis system number (1–4).
    pub system: u32,
    /// Labeller.
    pub labeller: String,
    /// Objects in the scene.
    pub objects: u32,
    /// Mean incremental-tracking time per frame (ms).
    pub incremental_ms: f64,
    /// Mean pixels classified per frame in incremental mode.
    pub incremental_pixels: f64,
    /// Mean full-tracking time per frame (ms).
    pub full_ms: f64,
    /// Objects found per frame / objects present, full tracking (classification quality).
    pub found_rate: f64,
    /// Thesis incremental time (ms).
    pub thesis_incremental_ms: Option<f64>,
    /// Thesis full time (ms).
    pub thesis_full_ms: Option<f64>,
}

/// Table re-post time per system.
#[derive(Debug, Clone, Serialize)]
pub struct RepostRow {
    /// Thesis system number.
    pub system: u32,
    /// Cells in the tables.
    pub cells: usize,
    /// Mean time to clear and re-post every class (µs).
    pub repost_us: f64,
    /// The thesis's figure.
    pub thesis: String,
}

/// Everything `robosoc vision bench` measures.
#[derive(Debug, Clone, Serialize)]
pub struct VisionBench {
    /// Frames per measurement.
    pub frames: usize,
    /// Timing rows.
    pub rows: Vec<BenchRow>,
    /// Re-post rows.
    pub repost: Vec<RepostRow>,
}

/// Runs the Table 3.1 benchmark.
pub fn bench(frames: usize, resolutions: &[(u32, u32)]) -> Result<VisionBench, String> {
    let base = MatchConfig::default();
    let colours = jacket_colours(&base);
    let variants: Vec<(System, Labeller)> = System::ALL
        .iter()
        .map(|&s| (s, Labeller::TwoPass))
        .chain(std::iter::once((System::YuvPrime, Labeller::Runs)))
        .collect();
    let mut rows = Vec::new();
    for &(w, h) in resolutions {
        let mut camera = camera_at(
            &base,
            CameraConfig {
                width: w,
                height: h,
                ..CameraConfig::default()
            },
            1,
        )?;
        let model = *camera.model();
        for (home, away) in [(3usize, 0usize), (3, 3), (5, 5)] {
            let objects = (home + away + 1) as u32;
            let states = match_states(home, away, frames, 5)?;
            let mut pipes: Vec<(CameraVision, CameraVision)> = variants
                .iter()
                .map(|&(system, labeller)| {
                    let cfg = CameraVisionConfig {
                        system,
                        labeller,
                        ..Default::default()
                    };
                    Ok((
                        CameraVision::new(
                            CameraVisionConfig {
                                incremental: true,
                                ..cfg.clone()
                            },
                            colours.clone(),
                        )?,
                        CameraVision::new(
                            CameraVisionConfig {
                                incremental: false,
                                ..cfg
                            },
                            colours.clone(),
                        )?,
                    ))
                })
                .collect::<Result<_, String>>()?;
            let mut t_inc = vec![0.0; variants.len()];
            let mut t_full = vec![0.0; variants.len()];
            let mut px_inc = vec![0u64; variants.len()];
            let mut found = vec![0usize; variants.len()];
            let mut img = image::RgbImage::new(w, h);
            let mut prev: Option<&WorldState> = None;
            for s in &states {
                camera.render_into(s, prev, &mut img);
                let pred = prev.map(predictions).unwrap_or_default();
                for (k, (inc, full)) in pipes.iter_mut().enumerate() {
                    let mut out = DetectionFrame::default();
                    let t = Instant::now();
                    inc.detect(img.as_raw(), w, h, &model, &pred, &mut out);
                    t_inc[k] += t.elapsed().as_secs_f64();
                    px_inc[k] += inc.pixels_processed;
                    let mut out = DetectionFrame::default();
                    let t = Instant::now();
                    full.detect(img.as_raw(), w, h, &model, &[], &mut out);
                    t_full[k] += t.elapsed().as_secs_f64();
                    found[k] +=
                        out.balls.len().min(1) + out.robots_home.len() + out.robots_away.len();
                }
                prev = Some(s);
            }
            for (k, &(system, labeller)) in variants.iter().enumerate() {
                let thesis = THESIS_TABLE_3_1.iter().find(|r| {
                    r.0 == system.number() && r.1 == objects && labeller == Labeller::TwoPass
                });
                rows.push(BenchRow {
                    resolution: format!("{w}x{h}"),
                    system: system.number(),
                    labeller: labeller_name(labeller).into(),
                    objects,
                    incremental_ms: t_inc[k] / frames as f64 * 1e3,
                    incremental_pixels: px_inc[k] as f64 / frames as f64,
                    full_ms: t_full[k] / frames as f64 * 1e3,
                    found_rate: found[k] as f64 / (frames as f64 * objects as f64),
                    thesis_incremental_ms: thesis.map(|r| r.2),
                    thesis_full_ms: thesis.map(|r| r.3),
                });
            }
        }
    }
    let mut repost = Vec::new();
    for system in System::ALL {
        let thresholds = colours.derive_thresholds(system, 0.15);
        let mut table = ColourTable::<u8>::new(system);
        let reps = if system == System::Composite {
            5
        } else {
            10_000
        };
        let t = Instant::now();
        for _ in 0..reps {
            table.post(std::hint::black_box(&thresholds))?;
        }
        let us = t.elapsed().as_secs_f64() / reps as f64 * 1e6;
        let cells = if system == System::Composite {
            1 << 24
        } else {
            table.discrete_len()
        };
        repost.push(RepostRow {
            system: system.number(),
            cells,
            repost_us: us,
            thesis: THESIS_TABLE_3_1
                .iter()
                .find(|r| r.0 == system.number())
                .map(|r| r.4.to_string())
                .unwrap_or_default(),
        });
    }
    Ok(VisionBench {
        frames,
        rows,
        repost,
    })
}

fn labeller_name(l: Labeller) -> &'static str {
    match l {
        Labeller::TwoPass => "two-pass",
        Labeller::FourNeighbour => "four-neighbour",
        Labeller::Runs => "runs",
    }
}

impl VisionBench {
    /// The thesis's layout, our numbers next to the thesis's.
    pub fn markdown(&self) -> String {
        let mut s = String::new();
        s.push_str(&format!(
            "Table 3.1 reproduced: mean vision time per frame over {} rendered frames (ms); thesis figures in brackets (320 × 240, Pentium 4 1.8 GHz)\n\n",
            self.frames
        ));
        s.push_str("| image | system | labeller | #objects | incremental ms (thesis) | pixels/frame incr. | full ms (thesis) | objects found |\n|---|---|---|---:|---:|---:|---:|---:|\n");
        for r in &self.rows {
            let th = |v: Option<f64>| v.map(|v| format!(" ({v:.2})")).unwrap_or_default();
            s.push_str(&format!(
                "| {} | #{} | {} | {} | {:.3}{} | {:.0} | {:.3}{} | {:.1} % |\n",
                r.resolution,
                r.system,
                r.labeller,
                r.objects,
                r.incremental_ms,
                th(r.thesis_incremental_ms),
                r.incremental_pixels,
                r.full_ms,
                th(r.thesis_full_ms),
                r.found_rate * 100.0
            ));
        }
        s.push_str("\nLUT re-post time (all classes, tables cleared first)\n\n| system | cells | re-post | thesis |\n|---|---:|---:|---|\n");
        for r in &self.repost {
            let t = if r.repost_us > 1000.0 {
                format!("{:.1} ms", r.repost_us / 1000.0)
            } else {
                format!("{:.2} µs", r.repost_us)
            };
            s.push_str(&format!(
                "| #{} | {} | {} | {} |\n",
                r.system, r.cells, t, r.thesis
            ));
        }
        s
    }
}

/// One row of `robosoc vision accuracy`.
#[derive(Debug, Clone, Serialize)]
pub struct AccuracyRow {
    /// Image size.
    pub resolution: String,
    /// Sensor noise σ (grey levels).
    pub noise_sigma: f64,
    /// Frames evaluated.
    pub frames: usize,
    /// Robots detected / robots present.
    pub robot_detection_rate: f64,
    /// Frames with the ball detected / frames.
    pub ball_detection_rate: f64,
    /// Mean robot position error (mm).
    pub mean_position_error_mm: f64,
    /// Largest robot position error (mm).
    pub max_position_error_mm: f64,
    /// Mean heading error (°).
    pub mean_heading_error_deg: f64,
    /// Largest heading error (°).
    pub max_heading_error_deg: f64,
    /// Mean ball position error (mm).
    pub mean_ball_error_mm: f64,
    /// Robots reported with the wrong identity.
    pub misidentified: usize,
}

/// Runs camera vision against ground truth for each resolution and noise level.
pub fn accuracy(
    frames: usize,
    resolutions: &[(u32, u32)],
    noises: &[f64],
) -> Result<Vec<AccuracyRow>, String> {
    let base = MatchConfig::default();
    let colours = jacket_colours(&base);
    let states = match_states(3, 3, frames, 9)?;
    let mut rows = Vec::new();
    for &(w, h) in resolutions {
        for &noise in noises {
            let cfg = CameraConfig {
                width: w,
                height: h,
                noise_sigma: noise,
                ..CameraConfig::default()
            };
            let mut camera = camera_at(&base, cfg, 3)?;
            let model = *camera.model();
            let mut vision = CameraVision::new(CameraVisionConfig::default(), colours.clone())?;
            let mut img = image::RgbImage::new(w, h);
            let (mut pos, mut head, mut ball) = (Vec::new(), Vec::new(), Vec::new());
            let (mut present, mut found, mut balls, mut wrong) = (0usize, 0usize, 0usize, 0usize);
            let mut prev: Option<&WorldState> = None;
            for s in &states {
                camera.render_into(s, prev, &mut img);
                let pred = prev.map(predictions).unwrap_or_default();
                let mut out = DetectionFrame::default();
                vision.detect(img.as_raw(), w, h, &model, &pred, &mut out);
                present += s.robots.len();
                for (side, list) in [
                    (Side::Home, &out.robots_home),
                    (Side::Away, &out.robots_away),
                ] {
                    for d in list {
                        let truth = s
                            .robots
                            .iter()
                            .find(|r| r.id.side == side && Some(r.id.number as u32) == d.robot_id);
                        match truth {
                            Some(t) if (t.pose.x - d.x).hypot(t.pose.y - d.y) < 0.05 => {
                                found += 1;
                                pos.push((t.pose.x - d.x).hypot(t.pose.y - d.y) * 1e3);
                                let e = robosoc_geom::angle_diff(
                                    d.orientation.unwrap_or(0.0),
                                    t.pose.theta,
                                );
                                head.push(e.abs().to_degrees());
                            }
                            _ => wrong += 1,
                        }
                    }
                }
                if let Some(b) = out.balls.first() {
                    balls += 1;
                    ball.push((s.ball.pos.x - b.x).hypot(s.ball.pos.y - b.y) * 1e3);
                }
                prev = Some(s);
            }
            let mean = |v: &[f64]| {
                if v.is_empty() {
                    f64::NAN
                } else {
                    v.iter().sum::<f64>() / v.len() as f64
                }
            };
            let max = |v: &[f64]| v.iter().copied().fold(0.0, f64::max);
            rows.push(AccuracyRow {
                resolution: format!("{w}x{h}"),
                noise_sigma: noise,
                frames,
                robot_detection_rate: found as f64 / present as f64,
                ball_detection_rate: balls as f64 / frames as f64,
                mean_position_error_mm: mean(&pos),
                max_position_error_mm: max(&pos),
                mean_heading_error_deg: mean(&head),
                max_heading_error_deg: max(&head),
                mean_ball_error_mm: mean(&ball),
                misidentified: wrong,
            });
        }
    }
    Ok(rows)
}

/// Markdown table of accuracy rows.
pub fn accuracy_markdown(rows: &[AccuracyRow]) -> String {
    let mut s = String::from("| image | noise σ | frames | robots found | ball found | pos. error mean / max (mm) | heading error mean / max (°) | ball error mean (mm) | wrong ids |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|\n");
    for r in rows {
        s.push_str(&format!(
            "| {} | {:.0} | {} | {:.2} % | {:.2} % | {:.2} / {:.2} | {:.2} / {:.2} | {:.2} | {} |\n",
            r.resolution,
            r.noise_sigma,
            r.frames,
            r.robot_detection_rate * 100.0,
            r.ball_detection_rate * 100.0,
            r.mean_position_error_mm,
            r.max_position_error_mm,
            r.mean_heading_error_deg,
            r.max_heading_error_deg,
            r.mean_ball_error_mm,
            r.misidentified
        ));
    }
    s
}

/// Our pipeline and OpenCV's on the same rendered frames (full-frame, one core).
#[derive(Debug, Clone, Serialize)]
pub struct PeerComparison {
    /// Image size.
    pub resolution: String,
    /// Frames compared.
    pub frames: usize,
    /// Our variants: (name, ms per frame, blobs per frame).
    pub ours: Vec<(String, f64, f64)>,
    /// OpenCV ms per frame.
    pub opencv_ms: f64,
    /// OpenCV blobs per frame.
    pub opencv_blobs: f64,
    /// OpenCV version reported by the script.
    pub opencv_version: String,
}

/// Renders `frames` frames, runs robosoc's full-frame pipelines and `script` (the OpenCV
/// peer) on them, and compares per-frame times.
pub fn vs_opencv(
    frames: usize,
    (w, h): (u32, u32),
    python: &str,
    script: &std::path::Path,
) -> Result<PeerComparison, String> {
    if !script.exists() {
        return Err(format!("OpenCV peer script {} not found (run from the repository root or pass --opencv-script)", script.display()));
    }
    let base = MatchConfig::default();
    let colours = jacket_colours(&base);
    let mut camera = camera_at(
        &base,
        CameraConfig {
            width: w,
            height: h,
            ..CameraConfig::default()
        },
        1,
    )?;
    let model = *camera.model();
    let states = match_states(3, 3, frames, 5)?;
    let mut images = Vec::with_capacity(frames);
    let mut prev: Option<&WorldState> = None;
    for s in &states {
        let mut img = image::RgbImage::new(w, h);
        camera.render_into(s, prev, &mut img);
        images.push(img);
        prev = Some(s);
    }
    let dir = std::env::temp_dir().join(format!("robosoc-vs-opencv-{}", std::process::id()));
    std::fs::create_dir_all(&dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let frames_path = dir.join("frames.rgb");
    let mut raw = Vec::with_capacity(frames * (w * h * 3) as usize);
    for i in &images {
        raw.extend_from_slice(i.as_raw());
    }
    std::fs::write(&frames_path, &raw)
        .map_err(|e| format!("cannot write {}: {e}", frames_path.display()))?;
    let mut all = vec![colours.ball, colours.home_team, colours.away_team];
    all.extend(colours.ids.iter().copied());
    let colours_path = dir.join("colours.json");
    let json = serde_json::json!({"colours": all, "margin": 0.15, "min_area": 8});
    std::fs::write(&colours_path, json.to_string()).map_err(|e| e.to_string())?;

    let mut ours = Vec::new();
    for (name, system, labeller) in [
        ("#4 Y'U'V' + runs", System::YuvPrime, Labeller::Runs),
        ("#4 Y'U'V' + two-pass", System::YuvPrime, Labeller::TwoPass),
        ("#3 YUV shift + runs", System::YuvShift, Labeller::Runs),
    ] {
        let cfg = CameraVisionConfig {
            system,
            labeller,
            incremental: false,
            ..Default::default()
        };
        let mut v = CameraVision::new(cfg, colours.clone())?;
        let mut blobs = 0usize;
        let t = Instant::now();
        for img in &images {
            let mut out = DetectionFrame::default();
            v.detect(img.as_raw(), w, h, &model, &[], &mut out);
            blobs += v.blobs().len();
        }
        let ms = t.elapsed().as_secs_f64() / frames as f64 * 1e3;
        ours.push((name.to_string(), ms, blobs as f64 / frames as f64));
    }
    let out = std::process::Command::new(python)
        .arg(script)
        .arg(&frames_path)
        .arg(w.to_string())
        .arg(h.to_string())
        .arg(&colours_path)
        .output()
        .map_err(|e| format!("cannot run {python}: {e}"))?;
    let _ = std::fs::remove_dir_all(&dir);
    if !out.status.success() {
        let err = String::from_utf8_lossy(&out.stderr);
        return Err(format!(
            "OpenCV peer failed: {}",
            err.lines().last().unwrap_or("no output")
        ));
    }
    let v: serde_json::Value = serde_json::from_slice(&out.stdout)
        .map_err(|e| format!("OpenCV peer printed no JSON: {e}"))?;
    Ok(PeerComparison {
        resolution: format!("{w}x{h}"),
        frames,
        ours,
        opencv_ms: v["ms_per_frame"].as_f64().unwrap_or(f64::NAN),
        opencv_blobs: v["blobs_per_frame"].as_f64().unwrap_or(f64::NAN),
        opencv_version: v["opencv"].as_str().unwrap_or("?").to_string(),
    })
}

impl PeerComparison {
    /// Markdown table with ratios.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "Full-frame vision, {} rendered frames at {}, one core; OpenCV {} (cvtColor → inRange per class → connectedComponentsWithStats)\n\n| pipeline | ms / frame | blobs / frame | OpenCV time ÷ ours |\n|---|---:|---:|---:|\n",
            self.frames, self.resolution, self.opencv_version
        );
        for (name, ms, blobs) in &self.ours {
            s.push_str(&format!(
                "| robosoc {name} | {ms:.3} | {blobs:.1} | {:.2}× |\n",
                self.opencv_ms / ms
            ));
        }
        s.push_str(&format!(
            "| OpenCV | {:.3} | {:.1} | 1.00× |\n",
            self.opencv_ms, self.opencv_blobs
        ));
        s
    }
}

/// One row of the adaptive-threshold evaluation.
#[derive(Debug, Clone, Serialize)]
pub struct AdaptiveRow {
    /// `fixed` or `adaptive`.
    pub thresholds: String,
    /// Time interval (s).
    pub from_s: f64,
    /// End of the interval (s).
    pub to_s: f64,
    /// Relative scene brightness at the end of the interval.
    pub brightness: f64,
    /// Objects found / objects present.
    pub detection_rate: f64,
    /// Mean robot position error (mm).
    pub mean_position_error_mm: f64,
}

/// Thresholds calibrated at the starting light (brightness 0.8–1.25), then the scene dims by
/// `ramp` per second with flicker on: detection and error per interval, fixed vs adaptive.
pub fn adaptive_eval(
    frames: usize,
    ramp: f64,
    intervals: usize,
) -> Result<Vec<AdaptiveRow>, String> {
    let base = MatchConfig::default();
    let colours = jacket_colours(&base);
    let states = match_states(3, 3, frames, 13)?;
    let t0 = states.first().map_or(0.0, |s| s.time);
    let mut rows = Vec::new();
    for adaptive in [false, true] {
        let cfg = CameraConfig {
            light_ramp: ramp,
            ..CameraConfig::default()
        };
        let mut camera = camera_at(&base, cfg, 4)?;
        let model = *camera.model();
        let thresholds = colours.derive_thresholds_for(System::YuvPrime, 0.15, 0.8, 1.25);
        let vcfg = CameraVisionConfig {
            thresholds: Some(thresholds),
            adaptive: adaptive.then(robosoc_vision::AdaptiveThresholds::default),
            ..Default::default()
        };
        let mut vision = CameraVision::new(vcfg, colours.clone())?;
        let mut img = image::RgbImage::new(model.width, model.height);
        let per = frames.div_ceil(intervals.max(1));
        for (chunk_i, chunk) in states.chunks(per).enumerate() {
            let (mut present, mut found, mut err, mut n_err) = (0usize, 0usize, 0.0, 0usize);
            for (k, s) in chunk.iter().enumerate() {
                // The ramp runs on time since the evaluation started.
                let mut shifted = s.clone();
                shifted.time -= t0;
                let prev = if k > 0 { Some(&chunk[k - 1]) } else { None };
                camera.render_into(&shifted, prev, &mut img);
                let pred = prev.map(predictions).unwrap_or_default();
                let mut out = DetectionFrame::default();
                vision.detect(
                    img.as_raw(),
                    model.width,
                    model.height,
                    &model,
                    &pred,
                    &mut out,
                );
                present += s.robots.len() + 1;
                found += out.balls.len().min(1);
                for (side, list) in [
                    (Side::Home, &out.robots_home),
                    (Side::Away, &out.robots_away),
                ] {
                    for d in list {
                        if let Some(t) = s
                            .robots
                            .iter()
                            .find(|r| r.id.side == side && Some(r.id.number as u32) == d.robot_id)
                        {
                            let e = (t.pose.x - d.x).hypot(t.pose.y - d.y);
                            if e < 0.05 {
                                found += 1;
                                err += e;
                                n_err += 1;
                            }
                        }
                    }
                }
            }
            let from = (chunk_i * per) as f64 * FRAME_DT;
            let to = from + chunk.len() as f64 * FRAME_DT;
            rows.push(AdaptiveRow {
                thresholds: if adaptive { "adaptive" } else { "fixed" }.into(),
                from_s: from,
                to_s: to,
                brightness: 1.0 + ramp * to,
                detection_rate: found as f64 / present as f64,
                mean_position_error_mm: if n_err > 0 {
                    err / n_err as f64 * 1e3
                } else {
                    f64::NAN
                },
            });
        }
    }
    Ok(rows)
}

/// Markdown table of the adaptive evaluation.
pub fn adaptive_markdown(rows: &[AdaptiveRow]) -> String {
    let mut s = String::from("| thresholds | interval (s) | brightness at end | objects found | mean robot error (mm) |\n|---|---|---:|---:|---:|\n");
    for r in rows {
        s.push_str(&format!(
            "| {} | {:.0}–{:.0} | {:.2} | {:.1} % | {:.2} |\n",
            r.thresholds,
            r.from_s,
            r.to_s,
            r.brightness,
            r.detection_rate * 100.0,
            r.mean_position_error_mm
        ));
    }
    s
}
