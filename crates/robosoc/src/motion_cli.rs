//! The `robosoc motion …` commands: one trial, the chapter 6 reproduction, and tuning.

use crate::failure::Failure;
use clap::{Args, Subcommand};
use robosoc_motion::ThesisParams;
use std::path::PathBuf;

use robosoc_lab::motion_trial::{self, Posture, Task, TrialSpec};

/// `robosoc motion …`
#[derive(Subcommand)]
pub enum MotionCommand {
    /// Drive one robot from a posture to another (thesis coordinates: cm from the field
    /// corner, degrees), pose through camera + vision + tracking.
    #[command(
        after_help = "Example:\n  robosoc motion trial --from 135,105,90 --to 110,65,0 --controller tta --runs 10"
    )]
    Trial(TrialArgs),
    /// Every chapter 6 experiment: 90° turn, straight run, diagonal, Figs 6.33–6.43, Tables
    /// 6.2 and 6.3 for every controller.
    #[command(after_help = "Example:\n  robosoc motion reproduce --runs 10 --plots figs/")]
    Reproduce(ReproduceArgs),
    /// The thesis's tuning procedure (RAC, RLC, RCEC sweeps) and an automatic search.
    #[command(after_help = "Example:\n  robosoc motion tune --out tuned.toml")]
    Tune(TuneArgs),
}

/// `robosoc motion tune`
#[derive(Args)]
pub struct TuneArgs {
    /// Camera-noise seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the tuned parameters as TOML (for `motion trial --params`).
    #[arg(long, value_name = "FILE")]
    out: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// `robosoc motion trial`
#[derive(Args)]
pub struct TrialArgs {
    /// Start posture X,Y,DEG (cm from the corner, degrees).
    #[arg(long, allow_hyphen_values = true)]
    from: String,
    /// End posture X,Y,DEG.
    #[arg(long, allow_hyphen_values = true)]
    to: String,
    /// Controller.
    #[arg(long, default_value = "tta", value_parser = robosoc_motion::CONTROLLER_NAMES)]
    controller: String,
    /// Runs (noise seeds noise-seed, noise-seed + 1, …).
    #[arg(long, default_value_t = 1)]
    runs: usize,
    /// Camera-noise seed of the first run.
    #[arg(long, default_value_t = 1)]
    noise_seed: u64,
    /// Turn on the spot to the end heading instead of driving.
    #[arg(long)]
    face: bool,
    /// Controller parameters (TOML with [profile], [pd], [shoot], [polar] tables).
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// Write the path (and virtual-target path) of run 1 as SVG.
    #[arg(long, value_name = "FILE.svg")]
    plot: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// `robosoc motion reproduce`
#[derive(Args)]
pub struct ReproduceArgs {
    /// Runs per controller for Tables 6.2 and 6.3.
    #[arg(long, default_value_t = 10)]
    runs: usize,
    /// Camera-noise seed of the first run.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Write the path figures here.
    #[arg(long, value_name = "DIR")]
    plots: Option<PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

fn load_params(p: &Option<PathBuf>) -> Result<ThesisParams, Failure> {
    let Some(p) = p else {
        return Ok(ThesisParams::default());
    };
    let text = std::fs::read_to_string(p)
        .map_err(|e| Failure::runtime(format!("cannot read parameters {}: {e}", p.display())))?;
    let params: ThesisParams = toml::from_str(&text).map_err(|e| {
        Failure::usage(format!(
            "parameters {}: {}",
            p.display(),
            e.to_string().trim().replace('\n', " ")
        ))
    })?;
    params.profile.validate().map_err(Failure::usage)?;
    Ok(params)
}

/// Runs a `motion` command; errors carry the exit code (2 = usage, 1 = runtime).
pub fn run(cmd: MotionCommand) -> Result<(), Failure> {
    match cmd {
        MotionCommand::Trial(a) => {
            if a.runs == 0 {
                return Err(Failure::usage("--runs must be at least 1"));
            }
            if !robosoc_motion::CONTROLLER_NAMES.contains(&a.controller.as_str()) {
                return Err(Failure::usage(format!(
                    "unknown controller '{}' (expected one of: {})",
                    a.controller,
                    robosoc_motion::CONTROLLER_NAMES.join(", ")
                )));
            }
            let spec = TrialSpec {
                from: Posture::parse(&a.from).map_err(Failure::usage)?,
                to: Posture::parse(&a.to).map_err(Failure::usage)?,
                controller: a.controller.clone(),
                params: load_params(&a.params)?,
                task: if a.face { Task::Face } else { Task::GoToPose },
                max_frames: 900,
            };
            let s =
                motion_trial::summarise(&spec, a.runs, a.noise_seed).map_err(Failure::runtime)?;
            if let Some(p) = &a.plot {
                let r = &s.runs[0];
                let mut series = vec![robosoc_analysis::Series {
                    name: format!("{} path", a.controller),
                    points: r.path.clone(),
                }];
                if !r.virtual_path.is_empty() {
                    series.push(robosoc_analysis::Series {
                        name: "virtual target".into(),
                        points: r.virtual_path.clone(),
                    });
                }
                robosoc_analysis::panels_svg(
                    p,
                    "x (cm)",
                    &[robosoc_analysis::Panel {
                        title: format!("{} → {}, {}", a.from, a.to, a.controller),
                        y_label: "y (cm)".into(),
                        series,
                    }],
                )
                .map_err(Failure::runtime)?;
            }
            if a.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&s)
                        .map_err(|e| Failure::runtime(e.to_string()))?
                );
            } else {
                println!("| run | distance (cm) | position error (cm) | heading error (°) | approach error (°) | frames | arrived |\n|---|---|---|---|---|---|---|");
                for (i, r) in s.runs.iter().enumerate() {
                    println!(
                        "| {} | {:.2} | {:.2} | {:.2} | {} | {} | {} |",
                        i + 1,
                        r.distance,
                        r.position_error,
                        r.heading_error,
                        r.approach_error.map_or("–".into(), |e| format!("{e:.1}")),
                        r.frames,
                        r.arrived
                    );
                }
                println!(
                    "| max / mean / SD | {:.2} / {:.2} / {:.3} | {:.2} / {:.2} / {:.3} | {:.2} / {:.2} / {:.3} | {:.1} | {:.0} | {}/{} |",
                    s.distance[0], s.distance[1], s.distance[2],
                    s.position_error[0], s.position_error[1], s.position_error[2],
                    s.heading_error[0], s.heading_error[1], s.heading_error[2],
                    s.approach_error[1],
                    s.frames, s.arrived, s.runs.len()
                );
            }
        }
        MotionCommand::Tune(a) => {
            let r =
                motion_trial::tune(a.seed, |l| eprint!("\r{l:<50}")).map_err(Failure::runtime)?;
            eprint!("\r{:<50}\r", "");
            if let Some(p) = &a.out {
                let params = ThesisParams {
                    profile: r.params.clone(),
                    ..ThesisParams::default()
                };
                let text = toml::to_string(&params).map_err(|e| Failure::runtime(e.to_string()))?;
                std::fs::write(p, text)
                    .map_err(|e| Failure::runtime(format!("cannot write {}: {e}", p.display())))?;
            }
            crate::report::print_report(a.json, &r, |r| r.markdown())?;
        }
        MotionCommand::Reproduce(a) => {
            if a.runs == 0 {
                return Err(Failure::usage("--runs must be at least 1"));
            }
            let r = motion_trial::reproduce(a.runs, a.seed, a.plots.as_deref(), |l| {
                eprint!("\r{l:<40}")
            })
            .map_err(Failure::runtime)?;
            eprint!("\r{:<40}\r", "");
            crate::report::print_report(a.json, &r, |r| r.markdown())?;
        }
    }
    Ok(())
}
