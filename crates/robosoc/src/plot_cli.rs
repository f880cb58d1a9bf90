//! `robosoc plot LOG --chart …`: the match-analysis charts of Appendix C as SVG or PNG (spec
//! `system.md` §2.7), drawn by `robosoc_analysis::chart_spec` from the same statistics as
//! `robosoc stats`.

use clap::Args;
use robosoc_analysis::chart_spec::{draw, ChartSpec, CHART_KINDS};
use robosoc_log::read_log;
use std::path::PathBuf;

use crate::failure::Failure;

/// `robosoc plot`
#[derive(Args)]
pub struct PlotArgs {
    /// The match log (MCAP).
    log: PathBuf,
    /// work-intervals (work per robot over N equal intervals, line), work-share (pie),
    /// distance (a bar per robot stacked by the intervals), compare (any statistic per robot,
    /// --stat), series (a variable against time or another), heatmap (where an object was),
    /// trajectories (every robot's path).
    #[arg(long, value_parser = CHART_KINDS)]
    chart: String,
    /// The chart file to write: .svg, or .png (rendered with the system's fonts).
    #[arg(long)]
    out: PathBuf,
    /// Intervals of the work-intervals and distance charts.
    #[arg(long, default_value_t = 4)]
    intervals: u64,
    /// For series: OBJECT.FIELD, OBJECT = ball, home:N, away:N; FIELD = x, y, theta, vx, vy,
    /// speed; or timing.STAGE (render, vision, tracking, strategy, motion, physics, total).
    #[arg(long)]
    var: Option<String>,
    /// For series: plot --var against this variable instead of time.
    #[arg(long)]
    vs: Option<String>,
    /// For heatmap: the object (ball, home:N, away:N).
    #[arg(long, default_value = "ball")]
    object: String,
    /// For compare: the statistic, a field of `robosoc stats --json` (distance_m, max_speed,
    /// total_work_j, active_s, on_ball_s, avg_speed, sprints, …).
    #[arg(long)]
    stat: Option<String>,
    /// Positions: tracked or truth.
    #[arg(long, default_value = "tracked", value_parser = ["tracked", "truth"])]
    source: String,
    /// First frame of the window: a frame number or mm:ss.
    #[arg(long)]
    from: Option<String>,
    /// Frame after the last of the window: a frame number or mm:ss.
    #[arg(long)]
    to: Option<String>,
}

/// Runs `robosoc plot`.
pub fn run(a: PlotArgs) -> Result<(), Failure> {
    let log = read_log(&a.log)
        .map_err(|e| Failure::runtime(format!("cannot open log {}: {e}", a.log.display())))?;
    let meta = log.metadata.clone().unwrap_or_default();
    let spec = ChartSpec {
        chart: a.chart.clone(),
        intervals: a.intervals,
        var: a.var.clone(),
        vs: a.vs.clone(),
        object: a.object.clone(),
        stat: a.stat.clone(),
        source: a.source.clone(),
        from: a.from.clone(),
        to: a.to.clone(),
    };
    draw(&spec, &a.log, &meta, &log.frames, &a.out)?;
    eprintln!("wrote {}", a.out.display());
    Ok(())
}
