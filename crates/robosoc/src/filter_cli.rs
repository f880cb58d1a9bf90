//! The `robosoc filter …` commands: run a filter on numbers from stdin, the thesis's filter
//! sweep (Tables 5.1–5.4, 5.9), and the penalty and trajectory experiments (§5.5).

use crate::failure::{runtime, usage, Failure};
use clap::{Args, Subcommand};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use robosoc_track::FilterParams;
use std::io::Read;
use std::path::PathBuf;

use robosoc_lab::filter_experiments;
use robosoc_lab::filter_run::{self, FilterKind, RunSpec};
use robosoc_lab::filter_sweep::{self, Scan, Source, Target};
use robosoc_vision::files::ThresholdsFile;

/// `robosoc filter …`
#[derive(Subcommand)]
pub enum FilterCommand {
    /// Run one filter over numbers read from standard input (whitespace or comma separated).
    #[command(
        after_help = "Example:\n  echo 158 164.2 160.3 | robosoc filter run --g 0.6 --h 0.667 --dt 1 --x0 160 --v0 1 --json"
    )]
    Run(RunArgs),
    /// The thesis's (g, h) sweep on a stationary ball or robot: Tables 5.1–5.4 and 5.9.
    #[command(
        after_help = "Examples:\n  robosoc filter sweep --target ball-position\n  robosoc filter sweep --target robot-angle --plots figs/\n  robosoc filter sweep --target ball-position --source video ../shared/data/video/vss-static-640x480.mp4 --thresholds tests/data/vss-static/thresholds.toml --landmarks tests/data/vss-static/landmarks.toml"
    )]
    Sweep(SweepArgs),
    /// The penalty experiment [§5.5.1]: the keeper's computed position for a still ball.
    #[command(after_help = "Example:\n  robosoc filter penalty --frames 500")]
    Penalty(PenaltyArgs),
    /// The trajectory experiments [§5.5.2]: Tables 5.5–5.8.
    #[command(after_help = "Example:\n  robosoc filter trajectory --runs 10")]
    Trajectory(TrajectoryArgs),
    /// Tracking error against ground truth in a camera-vision match: gh vs raw.
    #[command(after_help = "Example:\n  robosoc filter compare --duration 60 --seed 3")]
    Compare(CompareArgs),
}

/// `robosoc filter compare`
#[derive(Args)]
pub struct CompareArgs {
    /// Simulated seconds per match.
    #[arg(long, default_value_t = 60.0)]
    duration: f64,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Ball gains for gh: G,H[,K].
    #[arg(long, value_name = "G,H[,K]")]
    ball: Option<String>,
    /// Robot position gains for gh (both teams): G,H[,K].
    #[arg(long, value_name = "G,H[,K]")]
    robots: Option<String>,
    /// Heading gains for gh: G,H.
    #[arg(long, value_name = "G,H")]
    heading: Option<String>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

fn gains(s: &Option<String>, default: FilterParams) -> Result<FilterParams, robosoc_lab::Error> {
    let Some(s) = s else { return Ok(default) };
    let v = filter_run::parse_numbers(s)?;
    match v.as_slice() {
        [g, h] => Ok(FilterParams::gh(*g, *h)),
        [g, h, k] => Ok(FilterParams::ghk(*g, *h, *k)),
        _ => Err(format!("gains '{s}' must be G,H or G,H,K").into()),
    }
}

/// `robosoc filter run`
#[derive(Args)]
pub struct RunArgs {
    /// Filter: gh, ghk or angle.
    #[arg(long, default_value = "gh", value_parser = names(&FilterKind::NAMES, FilterKind::from_name))]
    kind: FilterKind,
    /// Position gain g.
    #[arg(long)]
    g: f64,
    /// Velocity gain h.
    #[arg(long)]
    h: f64,
    /// Acceleration gain k (2k/T² convention; g-h-k only).
    #[arg(long, default_value_t = 0.0)]
    k: f64,
    /// Sample time T (s).
    #[arg(long, default_value_t = robosoc_geom::FRAME_DT)]
    dt: f64,
    /// Values per measurement (1 or 2).
    #[arg(long, default_value_t = 1)]
    dim: usize,
    /// Initial value (comma separated for 2-D); without any of --x0/--v0/--a0 the filter
    /// starts on the first measurement.
    #[arg(long, allow_hyphen_values = true)]
    x0: Option<String>,
    /// Initial velocity (per second).
    #[arg(long, allow_hyphen_values = true)]
    v0: Option<String>,
    /// Initial acceleration (per second²).
    #[arg(long, allow_hyphen_values = true)]
    a0: Option<String>,
    /// Angles in degrees (angle filter).
    #[arg(long)]
    degrees: bool,
    /// Print only the state after the last measurement.
    #[arg(long)]
    last: bool,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Where the sweep's recordings come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum SourceArg {
    /// The simulated interlaced camera.
    Sim,
    /// A video file (give its path).
    Video,
}

/// `robosoc filter sweep`
#[derive(Args)]
pub struct SweepArgs {
    /// What to measure.
    #[arg(long, value_parser = names(&Target::NAMES, Target::from_name))]
    target: Target,
    /// Source of the recordings: sim, or video FILE.
    #[arg(long, value_enum, default_value = "sim")]
    source: SourceArg,
    /// The video file (with --source video).
    #[arg(value_name = "FILE")]
    video: Option<PathBuf>,
    /// Thresholds file for the video.
    #[arg(long, value_name = "FILE")]
    thresholds: Option<PathBuf>,
    /// Landmarks file for the video's calibration.
    #[arg(long, value_name = "FILE")]
    landmarks: Option<PathBuf>,
    /// Field preset for the video's default calibration.
    #[arg(long, default_value = "vsss-3v3")]
    field: String,
    /// Object followed in a video (ball, home0, away1, …); default: ball, or home0 for
    /// robot-angle.
    #[arg(long)]
    object: Option<String>,
    /// Separate odd/even fields or full frames.
    #[arg(long, default_value = "fields", value_parser = names(&Scan::NAMES, Scan::from_name))]
    scan: Scan,
    /// Samples per recording (the thesis: 500).
    #[arg(long, default_value_t = 500)]
    samples: usize,
    /// Seed of the simulated recordings.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Use one simulated recording for every pair (the thesis recorded each separately).
    #[arg(long)]
    shared: bool,
    /// Write the Figs 5.6–5.16 / 5.20–5.33-style SVG charts into this directory.
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// `robosoc filter penalty`
#[derive(Args)]
pub struct PenaltyArgs {
    /// Samples (fields) recorded.
    #[arg(long, default_value_t = 500)]
    frames: usize,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// `robosoc filter trajectory`
#[derive(Args)]
pub struct TrajectoryArgs {
    /// Runs per filter (different noise seeds).
    #[arg(long, default_value_t = 10)]
    runs: usize,
    /// Seed of the first run.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write Figs 5.34–5.37-style SVG charts (run 1 of each filter) into this directory.
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

fn list(s: &Option<String>, dim: usize) -> Result<Vec<f64>, robosoc_lab::Error> {
    match s {
        Some(t) => filter_run::parse_numbers(t),
        None => Ok(vec![0.0; dim]),
    }
}

fn bar(len: u64) -> ProgressBar {
    let b = ProgressBar::with_draw_target(Some(len), ProgressDrawTarget::stderr());
    b.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} {msg} [{elapsed}<{eta}]")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    b
}

/// Runs a `filter` command; errors carry the exit code (2 = usage, 1 = runtime).
pub fn run(cmd: FilterCommand) -> Result<(), Failure> {
    match cmd {
        FilterCommand::Run(a) => {
            let initial = if a.x0.is_some() || a.v0.is_some() || a.a0.is_some() {
                Some([
                    list(&a.x0, a.dim).map_err(usage)?,
                    list(&a.v0, a.dim).map_err(usage)?,
                    list(&a.a0, a.dim).map_err(usage)?,
                ])
            } else {
                None
            };
            let spec = RunSpec {
                kind: a.kind,
                params: FilterParams::ghk(a.g, a.h, a.k),
                dt: a.dt,
                dim: a.dim,
                initial,
                degrees: a.degrees,
                last_only: a.last,
            };
            let mut text = String::new();
            std::io::stdin()
                .read_to_string(&mut text)
                .map_err(|e| runtime(format!("cannot read standard input: {e}")))?;
            let values = filter_run::parse_numbers(&text).map_err(usage)?;
            let out = filter_run::run(&spec, &values).map_err(usage)?;
            if a.json {
                println!(
                    "{}",
                    serde_json::to_string(&out).map_err(|e| runtime(e.to_string()))?
                );
            } else {
                print!("{}", filter_run::text(&out));
            }
        }
        FilterCommand::Sweep(a) => {
            let source = match a.source {
                SourceArg::Sim => {
                    if a.video.is_some() {
                        return Err(usage(
                            "a video file was given but --source is sim (add --source video)",
                        ));
                    }
                    Source::Sim {
                        seed: a.seed,
                        shared: a.shared,
                    }
                }
                SourceArg::Video => {
                    let path = a
                        .video
                        .ok_or_else(|| usage("--source video needs the video FILE"))?;
                    let t = a
                        .thresholds
                        .ok_or_else(|| usage("--source video needs --thresholds FILE"))?;
                    Source::Video {
                        path,
                        thresholds: Box::new(ThresholdsFile::load(&t)?),
                        landmarks: a.landmarks,
                        preset: a.field,
                        object: a.object.unwrap_or_else(|| match a.target {
                            Target::BallPosition => "ball".into(),
                            Target::RobotAngle => "home0".into(),
                        }),
                    }
                }
            };
            let b = bar(99);
            let report = filter_sweep::sweep(
                &source,
                a.target,
                a.scan,
                a.samples,
                a.plots.as_deref(),
                |k, _| b.set_position(k as u64),
            )
            .map_err(runtime)?;
            b.finish_and_clear();
            crate::report::print_report(a.json, &report, |r| r.markdown())?;
        }
        FilterCommand::Penalty(a) => {
            let r = filter_experiments::penalty(a.frames, a.seed).map_err(runtime)?;
            crate::report::print_report(a.json, &r, |r| r.markdown())?;
        }
        FilterCommand::Compare(a) => {
            let d = robosoc_track::TrackConfig::default();
            let robots = gains(&a.robots, d.own).map_err(usage)?;
            let tc = robosoc_track::TrackConfig {
                ball: gains(&a.ball, d.ball).map_err(usage)?,
                own: robots,
                opponents: robots,
                heading: gains(&a.heading, d.heading).map_err(usage)?,
                ..d
            };
            tc.validate().map_err(|e| usage(e.to_string()))?;
            let rows = robosoc_track::TRACKER_NAMES
                .iter()
                .map(|t| filter_experiments::tracking_error(t, &tc, a.duration, a.seed))
                .collect::<Result<Vec<_>, _>>()
                .map_err(usage)?;
            if a.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&rows).map_err(|e| runtime(e.to_string()))?
                );
            } else {
                println!("Tracking error against ground truth, {} s chaser match, camera vision, seed {} (RMS over visible estimates)\n", a.duration, a.seed);
                println!("| tracking | robot position (mm) | robot heading (°) | robot velocity (m/s) | ball position (mm) | ball velocity (m/s) |\n|---|---|---|---|---|---|");
                for r in rows {
                    println!(
                        "| {} | {:.2} | {:.2} | {:.3} | {:.2} | {:.3} |",
                        r.tracking,
                        r.robot_pos_mm,
                        r.robot_heading_deg,
                        r.robot_vel,
                        r.ball_pos_mm,
                        r.ball_vel
                    );
                }
            }
        }
        FilterCommand::Trajectory(a) => {
            if a.runs == 0 {
                return Err(usage("--runs must be at least 1"));
            }
            let b = bar((a.runs * 4 * 3) as u64);
            let r = filter_experiments::trajectories(a.runs, a.seed, a.plots.as_deref(), |k| {
                b.set_position(k as u64)
            })
            .map_err(runtime)?;
            b.finish_and_clear();
            crate::report::print_report(a.json, &r, |r| r.markdown())?;
        }
    }
    Ok(())
}

/// A clap parser for one of a library's named values: the names are the library's own list.
fn names<T: Clone + Send + Sync + 'static>(
    names: &'static [&'static str],
    from_name: fn(&str) -> Option<T>,
) -> impl clap::builder::TypedValueParser<Value = T> {
    use clap::builder::TypedValueParser;
    clap::builder::PossibleValuesParser::new(names)
        .map(move |s| from_name(&s).expect("clap checked the name against the list"))
}
