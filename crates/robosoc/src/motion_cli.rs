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
    /// The univector field's heading on a grid of points (CSV: x, y, heading in rad): Kim et
    /// al.'s move-to-goal field for a target and guide heading, with still obstacles.
    #[command(
        after_help = "Example:\n  robosoc motion field --target 0.3,0.1 --guide 0.0 --step 0.05 --obstacle 0.1,0.2 > field.csv"
    )]
    Field(FieldArgs),
}

/// `robosoc motion field`
#[derive(Args)]
pub struct FieldArgs {
    /// Target point X,Y (m), e.g. the ball.
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    target: String,
    /// Heading to arrive with (rad), e.g. ball → goal.
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    guide: f64,
    /// A still obstacle X,Y (m); repeat for more.
    #[arg(long, value_name = "X,Y", allow_hyphen_values = true)]
    obstacle: Vec<String>,
    /// Grid spacing (m) over the rectangle.
    #[arg(long, default_value_t = 0.05)]
    step: f64,
    /// Rectangle XMIN,YMIN,XMAX,YMAX (m) [default: the 3 v 3 field].
    #[arg(long, value_name = "XMIN,YMIN,XMAX,YMAX", allow_hyphen_values = true)]
    area: Option<String>,
    /// The field's parameters as TOML (de, kr, k0, dmin, delta; defaults: Kim et al.'s).
    #[arg(long)]
    params: Option<PathBuf>,
}

fn numbers(s: &str, n: usize, what: &str) -> Result<Vec<f64>, Failure> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| {
            Failure::usage(format!(
                "{what}: expected {n} numbers separated by commas, got '{s}'"
            ))
        })?;
    if v.len() != n || v.iter().any(|x| !x.is_finite()) {
        return Err(Failure::usage(format!(
            "{what}: expected {n} finite numbers separated by commas, got '{s}'"
        )));
    }
    Ok(v)
}

fn run_field(a: FieldArgs) -> Result<(), Failure> {
    use robosoc_geom::Vec2;
    use robosoc_motion::univector::{composed, Obstacle, UnivectorParams};
    use std::io::Write;
    let t = numbers(&a.target, 2, "--target")?;
    let target = Vec2::new(t[0], t[1]);
    if !a.guide.is_finite() {
        return Err(Failure::usage("--guide must be a finite angle (rad)"));
    }
    let obstacles = a
        .obstacle
        .iter()
        .map(|o| {
            numbers(o, 2, "--obstacle").map(|v| Obstacle {
                pos: Vec2::new(v[0], v[1]),
                vel: Vec2::ZERO,
            })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let r = match &a.area {
        Some(s) => numbers(s, 4, "--area")?,
        None => vec![-0.75, -0.65, 0.75, 0.65],
    };
    if r[2] <= r[0] || r[3] <= r[1] {
        return Err(Failure::usage(
            "--area: XMAX must exceed XMIN and YMAX exceed YMIN",
        ));
    }
    if !(a.step.is_finite() && a.step > 0.0) {
        return Err(Failure::usage("--step must be > 0"));
    }
    // A hair of slack so an edge that is a whole number of steps away is on the grid.
    let nx = ((r[2] - r[0]) / a.step + 1e-9).floor() as u64 + 1;
    let ny = ((r[3] - r[1]) / a.step + 1e-9).floor() as u64 + 1;
    if nx.saturating_mul(ny) > 4_000_000 {
        return Err(Failure::usage(format!(
            "--step {} gives {} points; at most 4 000 000",
            a.step,
            nx.saturating_mul(ny)
        )));
    }
    let u: UnivectorParams = match &a.params {
        None => UnivectorParams::default(),
        Some(p) => {
            let text = std::fs::read_to_string(p).map_err(|e| {
                Failure::runtime(format!("cannot read parameters {}: {e}", p.display()))
            })?;
            toml::from_str(&text).map_err(|e| {
                Failure::usage(format!(
                    "parameters {}: {}",
                    p.display(),
                    e.to_string().trim().replace('\n', " ")
                ))
            })?
        }
    };
    u.validate().map_err(Failure::usage)?;
    let out = std::io::stdout();
    let mut w = std::io::BufWriter::new(out.lock());
    let mut emit = || -> std::io::Result<()> {
        writeln!(w, "x,y,heading")?;
        for j in 0..ny {
            for i in 0..nx {
                let p = Vec2::new(r[0] + i as f64 * a.step, r[1] + j as f64 * a.step);
                let h = composed(p, Vec2::ZERO, target, a.guide, &obstacles, &u);
                writeln!(w, "{:.6},{:.6},{:.9}", p.x, p.y, h)?;
            }
        }
        w.flush()
    };
    match emit() {
        Ok(()) => Ok(()),
        // A closed pipe (`| head`) ends the output quietly.
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Ok(()),
        Err(e) => Err(Failure::runtime(format!("writing the field: {e}"))),
    }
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
        MotionCommand::Field(a) => return run_field(a),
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
