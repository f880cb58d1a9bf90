//! `robosoc bench`: headless simulation speed and camera rendering rate, measured on this
//! machine and printed as the Markdown table kept in BENCHMARKS.md.

use robosoc_geom::FieldPreset;
use robosoc_sim::{Camera, CameraConfig};
use std::time::Instant;

use robosoc_runtime::config::{MatchConfig, VisionKind};
use robosoc_runtime::match_loop::Match;

/// One measured row.
#[derive(Debug, Clone, serde::Serialize)]
pub struct BenchRow {
    /// What was measured.
    pub case: String,
    /// The figure.
    pub value: f64,
    /// Its unit.
    pub unit: String,
    /// Extra context (wall time, frames).
    pub note: String,
}

/// Simulated seconds per wall second for a headless match.
pub fn sim_speed(preset: &str, vision: VisionKind, seconds: f64) -> crate::Result<BenchRow> {
    let cfg = MatchConfig {
        field_preset: preset.to_string(),
        duration: Some(seconds),
        seed: 1,
        vision: robosoc_runtime::config::VisionConfig {
            kind: vision,
            ..Default::default()
        },
        ..MatchConfig::default()
    };
    let mut m = Match::new(cfg)?;
    let start = Instant::now();
    m.run(|_| Ok::<(), ()>(())).ok();
    let wall = start.elapsed().as_secs_f64();
    Ok(BenchRow {
        case: format!("match {preset}, {} vision", vision.name()),
        value: seconds / wall,
        unit: "sim s / wall s".into(),
        note: format!("{seconds:.0} s simulated in {wall:.3} s"),
    })
}

/// Rendered frames per second at a resolution (mid-match state, all default imperfections on).
pub fn render_rate(width: u32, height: u32, frames: u32) -> crate::Result<BenchRow> {
    let cfg = MatchConfig {
        duration: Some(5.0),
        ..MatchConfig::default()
    };
    let mut m = Match::new(cfg)?;
    m.run(|_| Ok::<(), ()>(())).ok();
    let state = m.simulator().state();
    let field = FieldPreset::Vsss3v3.geometry();
    let mut cam = Camera::new(
        CameraConfig {
            width,
            height,
            ..CameraConfig::default()
        },
        &field,
        0.075,
        0.02135,
        1,
    )?;
    let mut img = image::RgbImage::new(width, height);
    let mut s = state.clone();
    cam.render_into(&s, None, &mut img);
    let start = Instant::now();
    for k in 0..frames {
        s.frame = k as u64;
        cam.render_into(&s, Some(&state), &mut img);
    }
    let wall = start.elapsed().as_secs_f64();
    Ok(BenchRow {
        case: format!("render {width}x{height}"),
        value: frames as f64 / wall,
        unit: "frames / s".into(),
        note: format!("{frames} frames in {wall:.3} s, one core"),
    })
}

/// Runs the whole suite.
pub fn run_all(quick: bool) -> crate::Result<Vec<BenchRow>> {
    let secs = if quick { 30.0 } else { 300.0 };
    let cam_secs = if quick { 10.0 } else { 60.0 };
    let frames = if quick { 300 } else { 3000 };
    Ok(vec![
        sim_speed("vsss-3v3", VisionKind::Ideal, secs)?,
        sim_speed("vsss-5v5", VisionKind::Ideal, secs)?,
        sim_speed("vsss-3v3", VisionKind::Camera, cam_secs)?,
        sim_speed("vsss-5v5", VisionKind::Camera, cam_secs)?,
        render_rate(320, 240, frames * 2)?,
        render_rate(640, 480, frames)?,
    ])
}
