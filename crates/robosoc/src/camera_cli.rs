//! `robosoc camera snapshot`: one overhead camera frame of a match, with the camera's
//! artefacts, as a PNG.

use clap::{Args, Subcommand};

use crate::match_cli::{build_config, SetupArgs};
use robosoc_runtime::match_loop::Match;
use std::path::PathBuf;

use crate::failure::{runtime, usage, Failure};

#[derive(Subcommand)]
pub(crate) enum CameraCommand {
    /// Render one camera frame of a match at a given time to PNG.
    #[command(
        after_help = "Example:\n  robosoc camera snapshot --seed 3 --time 4.5 --out frame.png"
    )]
    Snapshot(SnapshotArgs),
}

#[derive(Args)]
pub(crate) struct SnapshotArgs {
    #[command(flatten)]
    setup: SetupArgs,
    /// Simulated time of the frame (s).
    #[arg(long, default_value_t = 3.0, value_name = "SECS")]
    time: f64,
    /// Image width (px).
    #[arg(long)]
    width: Option<u32>,
    /// Image height (px).
    #[arg(long)]
    height: Option<u32>,
    /// Switch off noise, flicker and uneven light.
    #[arg(long)]
    ideal: bool,
    /// Interlaced camera (fields one frame apart).
    #[arg(long)]
    interlaced: bool,
    /// Motion blur sub-exposures (0 = off).
    #[arg(long, value_name = "N")]
    blur: Option<u32>,
    /// Radial distortion k1 (negative = barrel).
    #[arg(long, allow_negative_numbers = true, value_name = "K1")]
    barrel: Option<f64>,
    /// Output PNG.
    #[arg(long, value_name = "FRAME.png")]
    out: PathBuf,
}

pub(crate) fn cmd_snapshot(a: SnapshotArgs) -> Result<(), Failure> {
    let mut cfg = build_config(&a.setup)?;
    if !(a.time.is_finite() && a.time >= 0.0) {
        return Err(usage(format!(
            "--time must be a non-negative number of seconds, got {}",
            a.time
        )));
    }
    if a.out
        .extension()
        .and_then(|e| e.to_str())
        .map(|e| e.eq_ignore_ascii_case("png"))
        != Some(true)
    {
        return Err(usage(format!(
            "--out must name a .png file, got {}",
            a.out.display()
        )));
    }
    if a.ideal {
        let keep = cfg.camera.clone();
        cfg.camera = robosoc_sim::CameraConfig {
            width: keep.width,
            height: keep.height,
            colours: keep.colours,
            jacket: keep.jacket,
            ..robosoc_sim::CameraConfig::ideal()
        };
    }
    if let Some(w) = a.width {
        cfg.camera.width = w;
    }
    if let Some(h) = a.height {
        cfg.camera.height = h;
    }
    cfg.camera.interlaced |= a.interlaced;
    if let Some(n) = a.blur {
        cfg.camera.motion_blur_samples = n;
    }
    if let Some(k) = a.barrel {
        cfg.camera.barrel_k1 = k;
    }
    cfg.duration = Some((a.time + 1.0 / 60.0).max(1.0 / 60.0));
    let frames = (a.time * 60.0).round() as u64;
    let mut m = Match::new(cfg)?;
    let mut previous = None;
    while m.frame() < frames && !m.finished() {
        previous = Some(m.simulator().state());
        m.step();
    }
    let state = m.simulator().state();
    let frame = m.camera().render(&state, previous.as_ref());
    frame
        .image
        .save(&a.out)
        .map_err(|e| runtime(format!("cannot write {}: {e}", a.out.display())))?;
    println!(
        "wrote {} ({}x{}, frame {}, t = {:.3} s, {} robots, ball at ({:.3}, {:.3}) m)",
        a.out.display(),
        frame.image.width(),
        frame.image.height(),
        state.frame,
        state.time,
        state.robots.len(),
        state.ball.pos.x,
        state.ball.pos.y
    );
    Ok(())
}
