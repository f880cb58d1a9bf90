//! The `robosoc` command line: play matches, take camera snapshots, inspect and export logs,
//! and measure speed. Thin glue over the library crates.

#![forbid(unsafe_code)]

mod bench_cli;
mod camera_cli;
mod failure;
mod filter_cli;
mod league_cli;
mod lens_cli;
mod log_cli;
mod match_cli;
mod motion_cli;
mod play_cli;
mod plot_cli;
mod radio_cli;
mod report;
mod stats_cli;
mod stereo_cli;
mod vision_cli;
mod watch_cli;

use bench_cli::{cmd_bench, BenchArgs};
use camera_cli::{cmd_snapshot, CameraCommand};
use clap::{Parser, Subcommand};
use log_cli::{cmd_export, cmd_log_info, cmd_log_repair, ExportArgs, LogCommand};
use match_cli::{cmd_match, cmd_serve, MatchArgs, ServeArgs};
use std::process::ExitCode;
use stereo_cli::{cmd_stereo, StereoCommand};
use vision_cli::{cmd_vision, VisionCommand};

#[derive(Parser)]
#[command(
    name = "robosoc",
    version,
    about = "Real-time control of collaborating mobile robots under a global camera: strategy server, simulator and match log",
    after_help = "Examples:\n  robosoc match --seed 7 --duration 60 --log m.mcap\n  robosoc camera snapshot --time 3 --out frame.png\n  robosoc log info m.mcap\n  robosoc export m.mcap --csv out/"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Play a match on the built-in simulator.
    #[command(
        after_help = "Example:\n  robosoc match --home chaser --away idle --field vsss-3v3 --seed 7 --duration 60 --log m.mcap --json"
    )]
    Match(MatchArgs),
    /// Synthetic overhead camera tools.
    #[command(subcommand)]
    Camera(CameraCommand),
    /// Inspect match logs.
    #[command(subcommand)]
    Log(LogCommand),
    /// Export a match log as tidy CSV (one row per object per frame).
    #[command(after_help = "Example:\n  robosoc export m.mcap --csv out/")]
    Export(ExportArgs),
    /// The vision stage: benchmarks and accuracy against ground truth.
    #[command(subcommand)]
    Vision(VisionCommand),
    /// The tracking filters: run one on numbers, the thesis's sweep and experiments (ch. 5).
    #[command(subcommand)]
    Filter(crate::filter_cli::FilterCommand),
    /// Motion control: trials between postures and the chapter 6 experiments.
    #[command(subcommand)]
    Motion(crate::motion_cli::MotionCommand),
    /// Formation behaviours on the simulator: moving contingent, about-turn, auto placement,
    /// obstacle avoidance (thesis §4.6–4.8).
    #[command(after_help = "Example:\n  robosoc scenario about-turn --robots 5 --json")]
    Scenario(crate::play_cli::ScenarioArgs),
    /// Match statistics per robot (thesis App. C): activity, time on ball, work, distance,
    /// speeds, sprints, for the whole match or a window.
    #[command(
        after_help = "Example:\n  robosoc stats demo.mcap --from 1:00 --to 2:00 --smoothing centred:5 --json"
    )]
    Stats(crate::stats_cli::StatsArgs),
    /// Match-analysis charts (SVG): work per interval, work share, distance, any series, heat
    /// map, trajectories.
    #[command(
        after_help = "Example:\n  robosoc plot demo.mcap --chart work-intervals --intervals 6 --out work.svg"
    )]
    Plot(crate::plot_cli::PlotArgs),
    /// The match-analysis web app: replay, raw-data viewer, statistics and charts of a log, or
    /// of a match played live.
    #[command(
        after_help = "Examples:\n  robosoc serve demo.mcap --addr 127.0.0.1:8080\n  robosoc serve --live --seed 7 --live-log live.mcap"
    )]
    Serve(ServeArgs),
    /// Watch a live match from a terminal (a remote station): score, events, robot states;
    /// --record keeps a log of the stream, --set changes parameters with the controller token.
    #[command(
        after_help = "Examples:\n  robosoc watch ws://127.0.0.1:8080 --record remote.mcap\n  robosoc watch ws://127.0.0.1:8080 --token T --set home:roles.attack_line_pct=75 --seconds 5"
    )]
    Watch(crate::watch_cli::WatchArgs),
    /// Real tracking data (FIFA EPTS, plain CSV) into a match log for stats and replay.
    #[command(subcommand)]
    Import(crate::stats_cli::ImportCommand),
    /// The strategy evaluations: keeper save rate, team strength, strategy time.
    #[command(subcommand)]
    Experiment(crate::play_cli::ExperimentCommand),
    /// Catadioptric stereo for local vision (thesis §3.9).
    #[command(subcommand)]
    Stereo(StereoCommand),
    /// Our team in the league's simulator (FIRASim, or `robosoc sim serve --fira`), or on a
    /// real SSL-Vision with a radio, following a VSSReferee.
    #[command(
        after_help = "Examples:\n  robosoc play --fira --team yellow --vision-addr 224.0.0.1:10002 --command-addr 127.0.0.1:20011\n  robosoc play --vision ssl-vision:224.5.23.2:10006 --radio serial:/dev/ttyUSB0@115200 --team blue"
    )]
    Play(crate::league_cli::PlayArgs),
    /// The simulator as a server: our physics and referee behind FIRASim's protocol.
    #[command(subcommand)]
    Sim(SimCommand),
    /// The radio link to real robots: a UDP-to-serial bridge and a test sender.
    #[command(subcommand)]
    Radio(crate::radio_cli::RadioCommand),
    /// A headless league referee for FIRASim: VSSReferee's rules, VSSRef commands, the teams'
    /// placements, replacements, the score, the game clock and a log of the match.
    #[command(
        after_help = "Example (FIRASim, or robosoc sim serve --fira --no-referee, and two teams with --vssref):\n  robosoc referee --half 300 --log match.mcap"
    )]
    Referee(crate::league_cli::RefereeArgs),
    /// Measure simulation and rendering speed on this machine (Markdown table).
    #[command(after_help = "Example:\n  robosoc bench --quick")]
    Bench(BenchArgs),
}

#[derive(Subcommand)]
enum SimCommand {
    /// Serve the simulator over FIRASim's protocol (Environment out, Packet in), with a seed,
    /// a synchronous mode and VSSRef commands.
    #[command(
        after_help = "Examples:\n  robosoc sim serve --fira --yellow chaser --seed 3\n  robosoc sim serve --fira --sync --duration 60 --json"
    )]
    Serve(Box<crate::league_cli::SimServeArgs>),
    /// Fit a robot profile to recordings of FIRASim and report, per experiment, how closely our
    /// simulator replays them (speed, turn rate, position, ball deceleration and restitution).
    #[command(
        after_help = "Example:\n  robosoc sim calibrate --traces ../shared/data/firasim --out firasim.toml"
    )]
    Calibrate(crate::league_cli::SimCalibrateArgs),
}

/// True for the panic `println!` raises when stdout is a closed pipe (`robosoc … | head`).
fn is_broken_pipe(payload: &(dyn std::any::Any + Send)) -> bool {
    let msg = payload
        .downcast_ref::<String>()
        .map(String::as_str)
        .or_else(|| payload.downcast_ref::<&str>().copied())
        .unwrap_or("");
    msg.contains("failed printing to stdout") && msg.contains("os error 32")
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    // A reader that has seen enough and closes the pipe (`| head`) ends the command quietly:
    // the print unwinds (files being written are flushed and closed on the way) and the exit
    // status is success, with no panic message.
    let default_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        if !is_broken_pipe(info.payload()) {
            default_hook(info)
        }
    }));
    match std::panic::catch_unwind(move || run(cli)) {
        Ok(code) => code,
        Err(p) if is_broken_pipe(&*p) => ExitCode::SUCCESS,
        Err(p) => std::panic::resume_unwind(p),
    }
}

fn run(cli: Cli) -> ExitCode {
    let result = match cli.command {
        Command::Match(a) => cmd_match(a),
        Command::Camera(CameraCommand::Snapshot(a)) => cmd_snapshot(a),
        Command::Log(LogCommand::Info { log, json }) => cmd_log_info(&log, json),
        Command::Log(LogCommand::Repair {
            input,
            output,
            json,
        }) => cmd_log_repair(&input, &output, json),
        Command::Export(a) => cmd_export(a),
        Command::Bench(a) => cmd_bench(a),
        Command::Vision(v) => cmd_vision(v),
        Command::Stereo(s) => cmd_stereo(s),
        Command::Filter(f) => crate::filter_cli::run(f),
        Command::Stats(a) => crate::stats_cli::run(a),
        Command::Plot(a) => crate::plot_cli::run(a),
        Command::Serve(a) => cmd_serve(a),
        Command::Play(a) => crate::league_cli::run_play(a),
        Command::Sim(SimCommand::Serve(a)) => crate::league_cli::run_sim_serve(*a),
        Command::Sim(SimCommand::Calibrate(a)) => crate::league_cli::run_sim_calibrate(a),
        Command::Radio(c) => crate::radio_cli::run(c),
        Command::Referee(a) => crate::league_cli::run_referee(a),
        Command::Watch(a) => crate::watch_cli::run(a),
        Command::Import(c) => crate::stats_cli::run_import(c),
        Command::Experiment(c) => crate::play_cli::run_experiment(c),
        Command::Scenario(a) => crate::play_cli::run_scenario(a),
        Command::Motion(m) => crate::motion_cli::run(m),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("error: {}", f.message());
            ExitCode::from(f.code())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    /// Every example in every `--help` parses as written (issue 19's D12: `serve --help`
    /// showed `--log` for `--live-log`).
    #[test]
    fn every_help_example_parses() {
        fn walk(c: &clap::Command, out: &mut Vec<String>) {
            if let Some(h) = c.get_after_help() {
                for line in h.to_string().lines() {
                    if let Some(ex) = line.trim().strip_prefix("robosoc ") {
                        out.push(ex.to_string());
                    }
                }
            }
            for s in c.get_subcommands() {
                walk(s, out);
            }
        }
        let mut examples = Vec::new();
        walk(&Cli::command(), &mut examples);
        assert!(examples.len() > 20, "{}", examples.len());
        let mut bad = Vec::new();
        for ex in &examples {
            // The shell's redirections and pipes are not arguments.
            let args = std::iter::once("robosoc").chain(
                ex.split_whitespace()
                    .take_while(|w| !matches!(*w, ">" | "|")),
            );
            if let Err(e) = Cli::try_parse_from(args) {
                bad.push(format!(
                    "robosoc {ex}\n  {}",
                    e.to_string().lines().next().unwrap_or("")
                ));
            }
        }
        assert!(bad.is_empty(), "{}", bad.join("\n"));
    }
}
