//! The strategy stage's commands: `robosoc scenario …` (formation behaviours on the simulator)
//! and `robosoc experiment …` (keeper save rate, team strength, strategy cost).

use crate::failure::Failure;
use clap::{Args, Subcommand};

use robosoc_lab::scenario::{self, ScenarioKind};

/// `robosoc scenario`
#[derive(Args)]
pub struct ScenarioArgs {
    /// formation (moving contingent, Table 4.9), about-turn (Table 4.10), placement
    /// (Table 4.7) or obstacles (Fig 4.17).
    #[arg(value_parser = ["formation", "about-turn", "placement", "obstacles"])]
    kind: String,
    /// Robots taking part (1–11; obstacles: 1 mover + N − 1 standing robots).
    #[arg(long, default_value_t = 3)]
    robots: usize,
    /// Seed of the placement scenario's random start poses.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Motion controller turning intents into wheel speeds.
    #[arg(long, default_value = "proportional", value_parser = robosoc_motion::CONTROLLER_NAMES)]
    controller: String,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs `robosoc scenario`.
pub fn run_scenario(a: ScenarioArgs) -> Result<(), Failure> {
    let kind = match a.kind.as_str() {
        "formation" => ScenarioKind::Formation,
        "about-turn" => ScenarioKind::AboutTurn,
        "placement" => ScenarioKind::Placement,
        _ => ScenarioKind::Obstacles,
    };
    let r = scenario::run(kind, a.robots, a.seed, &a.controller).map_err(Failure::usage)?;
    crate::report::print_report(a.json, &r, scenario::text)
}

/// `robosoc experiment …`
#[derive(Subcommand)]
pub enum ExperimentCommand {
    /// Keeper save rate by shot speed, camera + vision + tracking in the loop.
    #[command(
        after_help = "Example:\n  robosoc experiment saves --shots 200 --tracking raw --json"
    )]
    Saves(SavesArgs),
    /// Team strength: seeded matches, goals for / against and win rate.
    #[command(
        after_help = "Example:\n  robosoc experiment strength --home stbc --away chaser --seeds 40 --robot thesis --json"
    )]
    Strength(StrengthArgs),
    /// Tune the stbc parameters by batch simulation (CMA-ES), checked on held-out seeds.
    #[command(
        after_help = "Example:\n  robosoc experiment tune --opponents chaser,vss --seeds 6 --generations 8 --out tuned.toml"
    )]
    Tune(TuneArgs),
    /// The stbc team's strategy time per frame on the 3 v 3 and 5 v 5 fields.
    #[command(after_help = "Example:\n  robosoc experiment timing --secs 60")]
    Timing(TimingArgs),
}

/// `robosoc experiment saves`
#[derive(Args)]
pub struct SavesArgs {
    /// Shot speeds (m/s), comma-separated.
    #[arg(long, default_value = "0.5,0.75,1.0,1.25,1.5,1.75,2.0")]
    speeds: String,
    /// Shots per speed.
    #[arg(long, default_value_t = 200)]
    shots: u32,
    /// Seed of the shot positions and of every noise source.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Tracking: gh (filtering and prediction) or raw (off: the thesis's Fig 5.43 case).
    #[arg(long, default_value = "gh", value_parser = robosoc_track::TRACKER_NAMES)]
    tracking: String,
    /// Vision: camera (rendered frames, colour vision) or ideal.
    #[arg(long, default_value = "camera", value_parser = ["camera", "ideal"])]
    vision: String,
    /// The keeper's use of the ball's velocity: on, or off (with `--tracking raw`: the
    /// thesis's Fig 5.43 keeper without filtering or prediction).
    #[arg(long, default_value = "on", value_parser = ["on", "off"])]
    prediction: String,
    /// The stbc parameter set (TOML) the keeper plays with.
    #[arg(long, value_name = "FILE")]
    params: Option<std::path::PathBuf>,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// The match every strength or tuning match plays.
#[derive(Args)]
pub struct SetupArgs {
    /// Game seconds per match, both halves together (each half is half of it, with the change
    /// of ends between).
    #[arg(long, default_value_t = 600.0)]
    duration: f64,
    /// Robot profile: thesis, firasim or a TOML file.
    #[arg(long, default_value = "firasim")]
    robot: String,
    /// Rule set: vssref (the league's VSSReferee) or thesis.
    #[arg(long, default_value = "vssref", value_parser = robosoc_sim::RuleSet::NAMES)]
    rules: String,
    /// Vision position noise, standard deviation (mm); the configuration's when absent.
    #[arg(long, value_name = "MM")]
    noise_mm: Option<f64>,
    /// Vision heading noise, standard deviation (degrees); the configuration's when absent.
    #[arg(long, value_name = "DEG")]
    noise_deg: Option<f64>,
    /// Probability that an object is missing from a frame.
    #[arg(long, value_name = "P")]
    drop: Option<f64>,
    /// Field preset.
    #[arg(long, default_value = "vsss-3v3")]
    field: String,
    /// Threads playing matches at once (0: every core).
    #[arg(long, default_value_t = 0)]
    jobs: usize,
    /// Configuration file (TOML) the matches start from.
    #[arg(long, value_name = "FILE")]
    config: Option<std::path::PathBuf>,
}

/// `robosoc experiment strength`
#[derive(Args)]
pub struct StrengthArgs {
    /// Home team.
    #[arg(long, default_value = "stbc", value_parser = robosoc_play::STRATEGY_NAMES)]
    home: String,
    /// Away team.
    #[arg(long, default_value = "chaser", value_parser = robosoc_play::STRATEGY_NAMES)]
    away: String,
    /// Matches (seeds first-seed, first-seed + 1, …).
    #[arg(long, default_value_t = 40)]
    seeds: u64,
    /// First seed.
    #[arg(long, default_value_t = 1)]
    first_seed: u64,
    /// The home team's stbc parameter set (TOML).
    #[arg(long, value_name = "FILE")]
    home_params: Option<std::path::PathBuf>,
    /// The away team's stbc parameter set (TOML).
    #[arg(long, value_name = "FILE")]
    away_params: Option<std::path::PathBuf>,
    #[command(flatten)]
    setup: SetupArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// `robosoc experiment tune`
#[derive(Args)]
pub struct TuneArgs {
    /// Opponents, comma-separated.
    #[arg(long, default_value = "chaser,vss")]
    opponents: String,
    /// Training seeds per opponent that every candidate plays.
    #[arg(long, default_value_t = 6)]
    seeds: u64,
    /// First training seed.
    #[arg(long, default_value_t = 1)]
    first_seed: u64,
    /// Held-out seeds per opponent for the final comparison with the defaults.
    #[arg(long, default_value_t = 20)]
    holdout_seeds: u64,
    /// First held-out seed.
    #[arg(long, default_value_t = 1001)]
    holdout_first_seed: u64,
    /// CMA-ES generations.
    #[arg(long, default_value_t = 8)]
    generations: usize,
    /// Candidates per generation (0: CMA-ES's default for the number of parameters).
    #[arg(long, default_value_t = 0)]
    population: usize,
    /// Seed of the search.
    #[arg(long, default_value_t = 1)]
    search_seed: u64,
    /// Write the tuned parameter set here (TOML; play it with --home-params or --params).
    #[arg(long, value_name = "FILE")]
    out: Option<std::path::PathBuf>,
    #[command(flatten)]
    setup: SetupArgs,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// `robosoc experiment timing`
#[derive(Args)]
pub struct TimingArgs {
    /// Simulated seconds per field.
    #[arg(long, default_value_t = 60.0)]
    secs: f64,
    /// Seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs `robosoc experiment …`.
pub fn run_experiment(c: ExperimentCommand) -> Result<(), Failure> {
    use robosoc_lab::experiment as ex;
    match c {
        ExperimentCommand::Saves(a) => {
            let speeds = a
                .speeds
                .split(',')
                .map(|s| {
                    s.trim()
                        .parse::<f64>()
                        .map_err(|_| Failure::usage(format!("--speeds: '{s}' is not a number")))
                })
                .collect::<Result<Vec<f64>, _>>()?;
            let vision = if a.vision == "ideal" {
                robosoc_runtime::config::VisionKind::Ideal
            } else {
                robosoc_runtime::config::VisionKind::Camera
            };
            let mut params = match &a.params {
                Some(p) => Some(robosoc_runtime::config::read_params(p)?),
                None => None,
            };
            if a.prediction == "off" {
                let p = params.get_or_insert_with(Default::default);
                p.goalie.prediction = false;
            }
            let r = ex::saves(&speeds, a.shots, a.seed, &a.tracking, vision, params)
                .map_err(Failure::usage)?;
            crate::report::print_report(a.json, &r, ex::saves_text)
        }
        ExperimentCommand::Strength(a) => {
            let mut cfg = match_setup(&a.setup)?;
            use robosoc_geom::Side;
            use robosoc_runtime::config::read_params;
            cfg.team_mut(Side::Home).strategy = a.home.clone();
            cfg.team_mut(Side::Away).strategy = a.away.clone();
            if let Some(p) = &a.home_params {
                cfg.team_mut(Side::Home).params = Some(read_params(p)?);
            }
            if let Some(p) = &a.away_params {
                cfg.team_mut(Side::Away).params = Some(read_params(p)?);
            }
            cfg.validate()?;
            let r = robosoc_lab::strength::strength(
                &cfg,
                &a.setup.robot,
                a.seeds,
                a.first_seed,
                a.setup.jobs,
            )
            .map_err(Failure::usage)?;
            crate::report::print_report(a.json, &r, robosoc_lab::strength::strength_text)
        }
        ExperimentCommand::Tune(a) => {
            let opponents: Vec<String> = a
                .opponents
                .split(',')
                .map(|s| s.trim().to_string())
                .filter(|s| !s.is_empty())
                .collect();
            for o in &opponents {
                if !robosoc_play::STRATEGY_NAMES.contains(&o.as_str()) {
                    return Err(Failure::usage(format!(
                        "--opponents: unknown team '{o}' (expected {})",
                        robosoc_play::STRATEGY_NAMES.join(", ")
                    )));
                }
            }
            let cfg = match_setup(&a.setup)?;
            let setup = robosoc_lab::tune::TuneSetup {
                base: cfg,
                opponents,
                seeds: a.seeds,
                first_seed: a.first_seed,
                holdout_seeds: a.holdout_seeds,
                holdout_first: a.holdout_first_seed,
                generations: a.generations,
                population: a.population,
                search_seed: a.search_seed,
                jobs: a.setup.jobs,
            };
            let r = robosoc_lab::tune::tune(&setup, |g| {
                eprintln!(
                    "generation {}: best {:+.2} goals a match, step {:.3}",
                    g.generation, g.best, g.sigma
                )
            })
            .map_err(Failure::usage)?;
            if let Some(out) = &a.out {
                std::fs::write(out, &r.tuned_toml).map_err(|e| {
                    Failure::runtime(format!("cannot write {}: {e}", out.display()))
                })?;
            }
            crate::report::print_report(a.json, &r, robosoc_lab::tune::tune_text)
        }
        ExperimentCommand::Timing(a) => {
            if !(a.secs.is_finite() && a.secs > 0.0) {
                return Err(Failure::usage("--secs must be positive"));
            }
            let r =
                ex::timing(&["vsss-3v3", "vsss-5v5"], a.secs, a.seed).map_err(Failure::usage)?;
            crate::report::print_report(a.json, &r, ex::timing_text)
        }
    }
}

/// The match configuration `experiment strength` and `experiment tune` play: the file's (or
/// the defaults), with the command line's field, robot, rules, noise and length.
fn match_setup(a: &SetupArgs) -> Result<robosoc_runtime::config::MatchConfig, Failure> {
    use robosoc_runtime::config::{robot_profile, MatchConfig};
    let mut cfg = match &a.config {
        Some(p) => MatchConfig::load(p)?,
        None => MatchConfig::default(),
    };
    cfg.field_preset = a.field.clone();
    cfg.field = None;
    if !(a.duration.is_finite() && a.duration > 0.0 && a.duration <= 7200.0) {
        return Err(Failure::usage("--duration must be between 0 and 7200 s"));
    }
    if a.rules != cfg.referee.rules.name() {
        // Each rule set brings its own thresholds (the thesis's stuck ball takes 10 s).
        cfg.referee = if a.rules == "thesis" {
            robosoc_sim::RefereeConfig::thesis()
        } else {
            robosoc_sim::RefereeConfig::default()
        };
    }
    cfg.referee.half_duration = a.duration / cfg.referee.halves.max(1) as f64;
    let profile = robot_profile(&a.robot)?;
    cfg.apply_robot(&profile);
    let ideal = &mut cfg.vision.ideal;
    if let Some(mm) = a.noise_mm {
        ideal.position_sigma = mm / 1000.0;
    }
    if let Some(deg) = a.noise_deg {
        ideal.angle_sigma = deg.to_radians();
    }
    if let Some(p) = a.drop {
        ideal.drop_probability = p;
    }
    cfg.validate()?;
    Ok(cfg)
}
