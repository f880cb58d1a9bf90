//! The `robosoc` command line: play matches, take camera snapshots, inspect and export logs,
//! and measure speed. Thin glue over the library crates.

#![forbid(unsafe_code)]

mod bench_cli;
mod failure;
mod filter_cli;
mod league_cli;
mod motion_cli;
mod play_cli;
mod plot_cli;
mod radio_cli;
mod report;
mod stats_cli;
mod watch_cli;

use clap::{Args, Parser, Subcommand};
use failure::Failure;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use robosoc_lab::sim_bench as bench;
use robosoc_log::{export_csv, read_log, LogWriter, TrajectoryHasher};
use robosoc_runtime::config::{MatchConfig, VisionKind};
use robosoc_runtime::match_loop::{Match, MatchSummary};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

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
        after_help = "Examples:\n  robosoc serve demo.mcap --addr 127.0.0.1:8080\n  robosoc serve --live --seed 7 --log live.mcap"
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
    Serve(crate::league_cli::SimServeArgs),
}

#[derive(Args, Clone)]
struct SetupArgs {
    /// Home team strategy.
    #[arg(long, value_parser = robosoc_play::STRATEGY_NAMES)]
    home: Option<String>,
    /// Away team strategy.
    #[arg(long, value_parser = robosoc_play::STRATEGY_NAMES)]
    away: Option<String>,
    /// Field preset: vsss-3v3, vsss-5v5 or thesis.
    #[arg(long)]
    field: Option<String>,
    /// Seed of every random source.
    #[arg(long)]
    seed: Option<u64>,
    /// Configuration file (TOML); command-line options override it.
    #[arg(long, value_name = "FILE")]
    config: Option<PathBuf>,
}

#[derive(Args)]
struct MatchArgs {
    #[command(flatten)]
    setup: SetupArgs,
    /// Simulated seconds to play (default: the full match, 2 × 5 min).
    #[arg(long, value_name = "SECS")]
    duration: Option<f64>,
    /// Vision stage: ideal (truth + noise), camera (rendered frames, colour vision),
    /// ssl-vision:ADDR (a real SSL-Vision over UDP) or nodes (two vision nodes, one per half,
    /// `robosoc vision node`; addresses in the config's [vision.nodes]).
    #[arg(long)]
    vision: Option<String>,
    /// Publish every frame's detections as SSL-Vision packets (224.5.23.2:10006 without a
    /// value), so SSL-Vision clients show our vision.
    #[arg(long, value_name = "ADDR", num_args = 0..=1, default_missing_value = robosoc_league::ssl::DEFAULT_ADDR)]
    ssl_out: Option<String>,
    /// Interface address for the multicast output.
    #[arg(long, default_value = "127.0.0.1")]
    ssl_iface: String,
    /// Tracking stage: gh (the thesis's g-h filters, default) or raw (no filter).
    #[arg(long, value_parser = robosoc_track::TRACKER_NAMES)]
    tracking: Option<String>,
    /// Motion controller of both teams (default: proportional).
    #[arg(long, value_parser = robosoc_motion::CONTROLLER_NAMES)]
    controller: Option<String>,
    /// The home team's parameter set (TOML, `stbc` only; see examples/stbc-params.toml).
    #[arg(long, value_name = "FILE")]
    params: Option<PathBuf>,
    /// The away team's parameter set (TOML, `stbc` only).
    #[arg(long, value_name = "FILE")]
    away_params: Option<PathBuf>,
    /// Pace the loop at 60 Hz of wall-clock time.
    #[arg(long)]
    realtime: bool,
    /// Write the match log (MCAP) here.
    #[arg(long, value_name = "FILE")]
    log: Option<PathBuf>,
    /// Show the match live in the web app at this address (implies --realtime); the server
    /// keeps serving the finished match until interrupted.
    #[arg(long, value_name = "ADDR")]
    serve: Option<String>,
    /// With --serve: the remote controller's token (default: $ROBOSOC_TOKEN, or a random one,
    /// printed at start).
    #[arg(long, requires = "serve")]
    token: Option<String>,
    /// With --serve: most WebSocket clients at once (spectators and the controller).
    #[arg(long, requires = "serve", default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    max_clients: u32,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
struct ServeArgs {
    /// The match log (MCAP) to replay.
    #[arg(required_unless_present = "live", conflicts_with = "live")]
    log: Option<PathBuf>,
    /// Play a match on the simulator in real time and show it live instead.
    #[arg(long)]
    live: bool,
    /// Address to listen on (127.0.0.1 keeps it on this machine; port 0 picks a free one).
    #[arg(long, default_value = "127.0.0.1:8080")]
    addr: String,
    #[command(flatten)]
    setup: SetupArgs,
    /// With --live: simulated seconds to play (default: the full match).
    #[arg(long, value_name = "SECS", requires = "live")]
    duration: Option<f64>,
    /// With --live: write the match log (MCAP) here as well.
    #[arg(long = "live-log", value_name = "FILE", requires = "live")]
    live_log: Option<PathBuf>,
    /// With --live: the remote controller's token (default: $ROBOSOC_TOKEN, or a random one).
    #[arg(long, requires = "live")]
    token: Option<String>,
}

#[derive(Subcommand)]
enum CameraCommand {
    /// Render one camera frame of a match at a given time to PNG.
    #[command(
        after_help = "Example:\n  robosoc camera snapshot --seed 3 --time 4.5 --out frame.png"
    )]
    Snapshot(SnapshotArgs),
}

#[derive(Args)]
struct SnapshotArgs {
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

#[derive(Subcommand)]
enum LogCommand {
    /// Frames, duration, teams, score and trajectory hash of a log.
    #[command(after_help = "Example:\n  robosoc log info m.mcap --json")]
    Info {
        /// The log file.
        log: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Subcommand)]
enum VisionCommand {
    /// A vision node of the distributed two-camera vision (thesis §3.8): processes one
    /// camera's half of the field (overlap band scanned fully, the rest tracked incrementally)
    /// and sends SSL-Vision detection frames with its camera id to the strategy server
    /// (`robosoc match --vision nodes`).
    #[command(
        after_help = "Example:\n  robosoc vision node --camera 0 --listen 127.0.0.1:10031 --server 127.0.0.1:10030"
    )]
    Node {
        /// Camera id: 0 (left half) or 1 (right half).
        #[arg(long)]
        camera: u32,
        /// This node's address (the server's feed and requests arrive here; default: the
        /// config's vision.nodes entry for this camera).
        #[arg(long)]
        listen: Option<String>,
        /// The strategy server's address (default: the config's vision.nodes.listen).
        #[arg(long)]
        server: Option<String>,
        /// Field preset (must match the server's).
        #[arg(long)]
        field: Option<String>,
        /// Camera resolution WxH (default: the config's camera).
        #[arg(long, value_parser = parse_resolution)]
        resolution: Option<(u32, u32)>,
        /// Configuration file (TOML), as the server's.
        #[arg(long, value_name = "FILE")]
        config: Option<PathBuf>,
        /// Stop after this many frames (default: run until killed).
        #[arg(long, default_value_t = 0)]
        frames: u64,
        /// Exit when nothing arrives for this many seconds.
        #[arg(long)]
        quit_after_silence: Option<f64>,
        /// A real camera instead of the simulator's feed: a video, an image, a directory of
        /// images or a V4L2 device; detections go to --server (use the SSL-Vision group
        /// 224.5.23.2:10006 and `--vision ssl-vision:ADDR` on the strategy server).
        #[arg(long, value_name = "PATH", requires = "thresholds")]
        source: Option<PathBuf>,
        /// With --source: the colour thresholds (robosoc vision calibrate).
        #[arg(long, value_name = "FILE")]
        thresholds: Option<PathBuf>,
        /// With --source: landmarks for the field calibration (default: an overhead camera).
        #[arg(long, value_name = "FILE")]
        landmarks: Option<PathBuf>,
        /// With --source: frames at the source's rate (a live camera) instead of as fast as
        /// they decode.
        #[arg(long)]
        realtime: bool,
        /// Print the summary as JSON.
        #[arg(long)]
        json: bool,
    },
    /// Table 3.1 reproduced: the four colour systems (and the run-length labeller) × 4, 7 and 11
    /// objects × incremental and full tracking, on rendered frames.
    #[command(after_help = "Example:\n  robosoc vision bench --frames 200 --resolution 320x240")]
    Bench {
        /// Frames per measurement (the thesis averages 1000).
        #[arg(long, default_value_t = 1000)]
        frames: usize,
        /// Image sizes, e.g. 320x240 (repeatable; default 320x240 and 640x480).
        #[arg(long, value_parser = parse_resolution)]
        resolution: Vec<(u32, u32)>,
        /// Also run the OpenCV peer (bench/opencv_vision.py) on the same 640x480 frames and print
        /// the time ratio.
        #[arg(long)]
        vs_opencv: bool,
        /// Python interpreter with opencv-python-headless and numpy.
        #[arg(long, default_value = "python3")]
        python: String,
        /// The OpenCV peer script.
        #[arg(long, default_value = "bench/opencv_vision.py")]
        opencv_script: PathBuf,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Sample a colour class from a rectangle of an image (or a video's frame) and write it to a
    /// thresholds file (created or updated).
    #[command(
        after_help = "Example:\n  robosoc vision calibrate frame.png --class ball --rect 55,318,10,10 --space yuv-prime --thresholds th.toml"
    )]
    Calibrate {
        /// Image (PNG/JPEG) or video (first frame).
        image: PathBuf,
        /// Class name: ball, home, away, id0, id1, …
        #[arg(long)]
        class: String,
        /// Rectangle X,Y,W,H in pixels.
        #[arg(long, value_parser = robosoc_vision::files::parse_rect)]
        rect: Vec<[u32; 4]>,
        /// Colour space of the thresholds.
        #[arg(long, value_enum, default_value = "yuv-prime")]
        space: SpaceArg,
        /// Widen each channel's range by this percentage of its span.
        #[arg(long, default_value_t = 15.0)]
        margin: f64,
        /// Widen the luminance range by this percentage of its full range (the thesis advises a
        /// wide Y span for changing light).
        #[arg(long, default_value_t = 10.0)]
        luma: f64,
        /// Extend the class's existing thresholds instead of replacing them.
        #[arg(long)]
        add: bool,
        /// Thresholds file to create or update.
        #[arg(long, default_value = "thresholds.toml")]
        thresholds: PathBuf,
    },
    /// Find blobs and objects in an image, a directory of images or a video; print them (pixel
    /// and field coordinates) and optionally draw them.
    #[command(
        after_help = "Example:\n  robosoc vision detect match.mp4 --thresholds th.toml --landmarks lm.toml --annotate out.mp4"
    )]
    Detect {
        /// Image, directory of images, or video.
        input: PathBuf,
        /// Thresholds file (from `robosoc vision calibrate`).
        #[arg(long)]
        thresholds: PathBuf,
        /// Landmarks file for image → field coordinates (default: the field fills the image).
        #[arg(long)]
        landmarks: Option<PathBuf>,
        /// Field preset, when no landmarks are given.
        #[arg(long, default_value = "vsss-3v3")]
        field: String,
        /// Draw blobs and objects into this PNG (first frame) or video (.mp4).
        #[arg(long)]
        annotate: Option<PathBuf>,
        /// Stop after this many frames.
        #[arg(long)]
        frames: Option<usize>,
        /// Deliver frames at the source's frame rate through the four-buffer capture ring
        /// (frames processing cannot keep up with are dropped and counted).
        #[arg(long)]
        realtime: bool,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Adaptive thresholds under a slow lighting ramp with flicker: detection and error per
    /// interval, fixed thresholds against adaptive ones.
    #[command(after_help = "Example:\n  robosoc vision adaptive --frames 1800 --ramp -0.02")]
    Adaptive {
        /// Frames to evaluate.
        #[arg(long, default_value_t = 2400)]
        frames: usize,
        /// Relative brightness change per second.
        #[arg(long, default_value_t = -0.015, allow_negative_numbers = true)]
        ramp: f64,
        /// Number of reporting intervals.
        #[arg(long, default_value_t = 4)]
        intervals: usize,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
    /// Position, heading and detection accuracy of camera vision against ground truth.
    #[command(after_help = "Example:\n  robosoc vision accuracy --frames 600 --json")]
    Accuracy {
        /// Frames per configuration.
        #[arg(long, default_value_t = 1200)]
        frames: usize,
        /// Image sizes (repeatable; default 320x240 and 640x480).
        #[arg(long, value_parser = parse_resolution)]
        resolution: Vec<(u32, u32)>,
        /// Sensor noise levels σ in grey levels (repeatable; default 0, 3, 6).
        #[arg(long)]
        noise: Vec<f64>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Subcommand)]
enum StereoCommand {
    /// Design a one-camera, four-planar-mirror stereo head [eqs 3.14–3.27].
    #[command(
        after_help = "Example:\n  robosoc stereo design --sensor 6.4 --fov 1000 --distance 2000 --phi 60 --eta 40 --figures out/"
    )]
    Design {
        /// Sensor size along the baseline (mm).
        #[arg(long, default_value_t = 6.4)]
        sensor: f64,
        /// Lens focal length (mm); default: the one giving --fov [eq 3.17].
        #[arg(long)]
        focal: Option<f64>,
        /// Field of view wanted at the working distance (mm).
        #[arg(long, default_value_t = 1000.0)]
        fov: f64,
        /// Working distance (mm).
        #[arg(long, default_value_t = 2000.0)]
        distance: f64,
        /// Pixel width (mm).
        #[arg(long, default_value_t = 0.01)]
        pixel: f64,
        /// Pinhole to inner-mirror vertex (mm).
        #[arg(long, default_value_t = 40.0)]
        eta: f64,
        /// Inner mirror angle (degrees).
        #[arg(long, default_value_t = 60.0)]
        phi: f64,
        /// Outer mirror angle (degrees); default: solved for the largest common field of view.
        #[arg(long)]
        alpha: Option<f64>,
        /// Lens width (mm), for the self-occlusion check.
        #[arg(long, default_value_t = 30.0)]
        lens_width: f64,
        /// Pinhole to lens front (mm).
        #[arg(long, default_value_t = 5.0)]
        lens_front: f64,
        /// Write the data of Figs 3.40 and 3.41 (CSV and SVG) into this directory.
        #[arg(long)]
        figures: Option<PathBuf>,
        /// Print JSON.
        #[arg(long)]
        json: bool,
    },
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum SpaceArg {
    /// YUV (eq 3.12 conversion; systems #1–#3).
    Yuv,
    /// Y'U'V' (eq 3.13; system #4).
    YuvPrime,
}

fn parse_resolution(s: &str) -> Result<(u32, u32), String> {
    let (w, h) = s
        .split_once(['x', 'X'])
        .ok_or_else(|| format!("expected WIDTHxHEIGHT, got '{s}'"))?;
    let w: u32 = w
        .trim()
        .parse()
        .map_err(|_| format!("bad width in '{s}'"))?;
    let h: u32 = h
        .trim()
        .parse()
        .map_err(|_| format!("bad height in '{s}'"))?;
    if !(16..=4096).contains(&w) || !(16..=4096).contains(&h) {
        return Err(format!("resolution {w}x{h} out of range (16..=4096)"));
    }
    Ok((w, h))
}

#[derive(Args)]
struct ExportArgs {
    /// The log file.
    log: PathBuf,
    /// Directory to write the CSV files into.
    #[arg(long, value_name = "DIR")]
    csv: PathBuf,
}

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true)]
struct BenchArgs {
    #[command(subcommand)]
    what: Option<BenchCommand>,
    /// Shorter runs (seconds instead of minutes).
    #[arg(long)]
    quick: bool,
    /// Print JSON instead of Markdown.
    #[arg(long)]
    json: bool,
}

#[derive(Subcommand)]
enum BenchCommand {
    /// Spectators on loopback: delivery latency, bytes, server CPU, loop punctuality.
    #[command(after_help = "Example:\n  robosoc bench live --spectators 100 --seconds 60")]
    Live(crate::bench_cli::LiveBenchArgs),
    /// A spectator and the controller through a delayed, lossy link that is also cut once.
    #[command(after_help = "Example:\n  robosoc bench wan --delay-ms 100 --loss 2 --seconds 20")]
    Wan(crate::bench_cli::WanBenchArgs),
}

fn usage(message: impl std::fmt::Display) -> Failure {
    Failure::usage(message.to_string())
}

fn runtime(message: impl std::fmt::Display) -> Failure {
    Failure::runtime(message.to_string())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Match(a) => cmd_match(a),
        Command::Camera(CameraCommand::Snapshot(a)) => cmd_snapshot(a),
        Command::Log(LogCommand::Info { log, json }) => cmd_log_info(&log, json),
        Command::Export(a) => cmd_export(a),
        Command::Bench(a) => cmd_bench(a),
        Command::Vision(v) => cmd_vision(v),
        Command::Stereo(s) => cmd_stereo(s),
        Command::Filter(f) => crate::filter_cli::run(f),
        Command::Stats(a) => crate::stats_cli::run(a),
        Command::Plot(a) => crate::plot_cli::run(a),
        Command::Serve(a) => cmd_serve(a),
        Command::Play(a) => crate::league_cli::run_play(a),
        Command::Sim(SimCommand::Serve(a)) => crate::league_cli::run_sim_serve(a),
        Command::Radio(c) => crate::radio_cli::run(c),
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

fn build_config(s: &SetupArgs) -> Result<MatchConfig, Failure> {
    let mut cfg = match &s.config {
        Some(p) => MatchConfig::load(p)?,
        None => MatchConfig::default(),
    };
    if let Some(v) = &s.home {
        cfg.team_mut(robosoc_geom::Side::Home).strategy = v.clone();
    }
    if let Some(v) = &s.away {
        cfg.team_mut(robosoc_geom::Side::Away).strategy = v.clone();
    }
    if let Some(v) = &s.field {
        cfg.field_preset = v.clone();
        cfg.field = None;
    }
    if let Some(v) = s.seed {
        cfg.seed = v;
    }
    Ok(cfg)
}

fn cmd_match(a: MatchArgs) -> Result<(), Failure> {
    let mut cfg = build_config(&a.setup)?;
    if let Some(d) = a.duration {
        cfg.duration = Some(d);
    }
    if let Some(v) = &a.vision {
        cfg.vision.kind = match v.as_str() {
            "camera" => VisionKind::Camera,
            "ideal" => VisionKind::Ideal,
            "nodes" => VisionKind::Nodes,
            other => match other.strip_prefix("ssl-vision:") {
                Some(addr) => {
                    cfg.vision.ssl_vision.addr = addr.to_string();
                    VisionKind::SslVision
                }
                None => {
                    return Err(usage(format!(
                        "--vision: '{other}' is not ideal, camera, nodes or ssl-vision:ADDR"
                    )))
                }
            },
        };
    }
    if let Some(t) = &a.tracking {
        cfg.tracking = t.clone();
    }
    if let Some(c) = &a.controller {
        cfg.controller = c.clone();
    }
    for (path, team) in [&a.params, &a.away_params].into_iter().zip(&mut cfg.teams) {
        if let Some(path) = path {
            team.params = Some(robosoc_runtime::config::read_params(path)?);
        }
    }
    cfg.realtime |= a.realtime || a.serve.is_some();
    let mut m = Match::new(cfg)?;
    let mut ssl_out = match &a.ssl_out {
        Some(addr) => Some(
            robosoc_league::ssl_vision::SslPublisher::new(addr, &a.ssl_iface, &m.metadata())
                .map_err(usage)?,
        ),
        None => None,
    };
    let mut writer = match &a.log {
        Some(p) => Some(LogWriter::create(p, &m.metadata()).map_err(|e| runtime(e.to_string()))?),
        None => None,
    };
    // Real-time mode (spec §2.2): the same app as `serve LOG`, fed every frame as it is played,
    // and the networked mode's live stream with its one controller (spec §2.8).
    let mut live = match &a.serve {
        Some(addr) => {
            let token =
                robosoc_runtime::live::controller_token(a.token.as_deref()).map_err(usage)?;
            let data = std::sync::Arc::new(std::sync::RwLock::new(robosoc_web::ReplayData {
                meta: m.metadata(),
                label: a
                    .log
                    .as_ref()
                    .map_or("live".into(), |p| p.display().to_string()),
                live: true,
                ..Default::default()
            }));
            let (hub, port) = robosoc_web::live::hub(
                m.metadata(),
                robosoc_web::live::LiveOptions {
                    token: Some(token.clone()),
                    max_clients: a.max_clients as usize,
                    ..Default::default()
                },
            );
            let feed = robosoc_web::live_feed(&data, Some(hub.clone()));
            let srv = robosoc_runtime::live::start(addr, data, Some(hub))?;
            eprintln!(
                "spectators: http://{0}/   controller: http://{0}/?token={token}",
                srv.addr()
            );
            Some((feed, srv, port))
        }
        None => None,
    };
    let bar = ProgressBar::with_draw_target(Some(m.frames_total()), ProgressDrawTarget::stderr());
    bar.set_style(
        ProgressStyle::with_template("{bar:40} {pos}/{len} frames {msg} [{elapsed}<{eta}]")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    let mut sink = |f: &robosoc_log::proto::Frame, feed: Option<&robosoc_web::LiveFeed>| {
        if f.frame_number.is_multiple_of(60) {
            bar.set_position(f.frame_number);
            bar.set_message(format!("{}-{}", f.score_home, f.score_away));
        }
        if let Some(feed) = feed {
            feed.send(f);
        }
        if let Some(p) = ssl_out.as_mut() {
            p.publish(f);
        }
        match writer.as_mut() {
            Some(w) => w.write_frame(f),
            None => Ok(()),
        }
    };
    let result = match live.as_mut() {
        Some((feed, _, port)) => {
            let feed = feed.clone();
            robosoc_runtime::live::run_live(&mut m, port, |f| sink(f, Some(&feed)))
        }
        None => m.run(|f| sink(f, None)),
    };
    bar.finish_and_clear();
    if let Some((feed, _, _)) = &live {
        feed.finish();
    }
    if let Err(e) = result {
        return Err(runtime(format!(
            "{e} (frames up to {} were saved)",
            m.frame().saturating_sub(1)
        )));
    }
    if let Some(w) = writer {
        w.finish().map_err(|e| runtime(e.to_string()))?;
    }
    let s = m.summary();
    if a.json {
        println!(
            "{}",
            serde_json::to_string(&s).map_err(|e| runtime(e.to_string()))?
        );
    } else {
        print_summary(&s, a.log.as_deref());
    }
    if let Some((_, srv, _)) = live {
        eprintln!(
            "match over; still serving it at http://{}/ (Ctrl-C to stop)",
            srv.addr()
        );
        srv.wait().map_err(runtime)?;
    }
    Ok(())
}

fn cmd_serve(a: ServeArgs) -> Result<(), Failure> {
    if !a.live {
        if a.setup.home.is_some()
            || a.setup.away.is_some()
            || a.setup.field.is_some()
            || a.setup.seed.is_some()
            || a.setup.config.is_some()
        {
            return Err(usage(
                "match options (--home, --away, --field, --seed, --config) go with --live",
            ));
        }
        let log = a.log.expect("clap requires LOG without --live");
        return Ok(robosoc_runtime::live::serve_log(&log, &a.addr)?);
    }
    cmd_match(MatchArgs {
        setup: a.setup,
        duration: a.duration,
        vision: None,
        ssl_out: None,
        ssl_iface: "127.0.0.1".into(),
        tracking: None,
        controller: None,
        params: None,
        away_params: None,
        realtime: true,
        log: a.live_log,
        serve: Some(a.addr),
        token: a.token,
        max_clients: 256,
        json: false,
    })
}

fn print_summary(s: &MatchSummary, log: Option<&Path>) {
    println!(
        "{} (home) vs {} (away) on {}, seed {}, {} vision",
        s.home, s.away, s.field, s.seed, s.vision
    );
    for e in &s.events {
        println!("  {}", e.description);
    }
    println!(
        "final score {}-{} after {} frames ({:.1} s)",
        s.score.home, s.score.away, s.frames, s.duration_s
    );
    println!("trajectory hash {}", s.trajectory_hash);
    if let Some(p) = log {
        println!("log written to {}", p.display());
    }
    let t = &s.timing;
    println!(
        "stage timing per frame (budget {:.2} ms; {} of {} frames over; {:.0}× real time):",
        t.budget_ms, t.over_budget, t.frames, t.speed
    );
    println!(
        "  {:<9} {:>9} {:>9} {:>9}",
        "stage", "mean ms", "p99 ms", "max ms"
    );
    for st in &t.stages {
        println!(
            "  {:<9} {:>9.4} {:>9.4} {:>9.4}",
            st.stage, st.mean_ms, st.p99_ms, st.max_ms
        );
    }
}

fn cmd_snapshot(a: SnapshotArgs) -> Result<(), Failure> {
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

fn cmd_log_info(path: &Path, json: bool) -> Result<(), Failure> {
    let log = read_log(path).map_err(|e| runtime(e.to_string()))?;
    let mut hasher = TrajectoryHasher::new();
    for f in &log.frames {
        hasher.add(f);
    }
    let last = log.frames.last();
    let (home, away, seed, field, vision) = match &log.metadata {
        Some(m) => (
            m.home_team.clone(),
            m.away_team.clone(),
            Some(m.seed),
            m.field.as_ref().map(|f| f.name.clone()).unwrap_or_default(),
            m.vision.clone(),
        ),
        None => ("?".into(), "?".into(), None, String::new(), String::new()),
    };
    let frames = log.frames.len();
    let rate = log
        .metadata
        .as_ref()
        .map(|m| m.frame_rate)
        .filter(|&r| r > 0.0)
        .unwrap_or(60.0);
    let duration = match (log.frames.first(), last) {
        (Some(a), Some(b)) => (b.frame_number - a.frame_number + 1) as f64 / rate,
        _ => 0.0,
    };
    let gaps = log
        .frames
        .windows(2)
        .filter(|w| w[1].frame_number != w[0].frame_number + 1)
        .count();
    let events: usize = log.frames.iter().map(|f| f.events.len()).sum();
    let goals: usize = log
        .frames
        .iter()
        .flat_map(|f| &f.events)
        .filter(|e| e.kind == "goal")
        .count();
    let score = last.map(|f| (f.score_home, f.score_away)).unwrap_or((0, 0));
    if json {
        let v = serde_json::json!({
            "file": path.display().to_string(),
            "frames": frames,
            "duration_s": duration,
            "home": home,
            "away": away,
            "seed": seed,
            "field": field,
            "vision": vision,
            "score": {"home": score.0, "away": score.1},
            "goals": goals,
            "events": events,
            "frame_gaps": gaps,
            "trajectory_hash": hasher.hex(),
            "integrity": log.recovery.describe(),
            "metadata_present": log.metadata.is_some(),
        });
        println!("{v}");
    } else {
        println!("file       {}", path.display());
        println!("integrity  {}", log.recovery.describe());
        println!("teams      {home} (home) vs {away} (away)");
        if let Some(s) = seed {
            println!("seed       {s}");
        }
        println!("field      {field}");
        println!("vision     {vision}");
        println!("frames     {frames} ({gaps} gaps)");
        println!("duration   {duration:.2} s");
        println!(
            "score      {}-{} ({goals} goals, {events} referee events)",
            score.0, score.1
        );
        println!("trajectory {}", hasher.hex());
    }
    Ok(())
}

fn cmd_export(a: ExportArgs) -> Result<(), Failure> {
    let log = read_log(&a.log).map_err(|e| runtime(e.to_string()))?;
    let files = export_csv(&log.frames, &a.csv).map_err(|e| runtime(e.to_string()))?;
    println!(
        "exported {} frames ({}) to:",
        log.frames.len(),
        log.recovery.describe()
    );
    for f in files {
        println!("  {f}");
    }
    Ok(())
}

fn cmd_bench(a: BenchArgs) -> Result<(), Failure> {
    match a.what {
        Some(BenchCommand::Live(l)) => {
            return crate::bench_cli::run_live(l);
        }
        Some(BenchCommand::Wan(w)) => {
            return crate::bench_cli::run_wan(w);
        }
        None => {}
    }
    let rows = bench::run_all(a.quick).map_err(runtime)?;
    if a.json {
        println!(
            "{}",
            serde_json::to_string(&rows).map_err(|e| runtime(e.to_string()))?
        );
    } else {
        println!("| case | value | unit | note |");
        println!("|---|---:|---|---|");
        for r in rows {
            println!("| {} | {:.1} | {} | {} |", r.case, r.value, r.unit, r.note);
        }
    }
    Ok(())
}

fn cmd_vision(v: VisionCommand) -> Result<(), Failure> {
    let default_res = vec![(320, 240), (640, 480)];
    match v {
        VisionCommand::Bench {
            frames,
            resolution,
            vs_opencv,
            python,
            opencv_script,
            json,
        } => {
            if frames == 0 {
                return Err(usage("--frames must be at least 1"));
            }
            if vs_opencv {
                let c = robosoc_lab::vision::vs_opencv(frames, (640, 480), &python, &opencv_script)
                    .map_err(runtime)?;
                if json {
                    println!(
                        "{}",
                        serde_json::to_string(&c).map_err(|e| runtime(e.to_string()))?
                    );
                } else {
                    print!("{}", c.markdown());
                }
                return Ok(());
            }
            let res = if resolution.is_empty() {
                default_res
            } else {
                resolution
            };
            let b = robosoc_lab::vision::bench(frames, &res).map_err(runtime)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&b).map_err(|e| runtime(e.to_string()))?
                );
            } else {
                print!("{}", b.markdown());
            }
        }
        VisionCommand::Calibrate {
            image,
            class,
            rect,
            space,
            margin,
            luma,
            add,
            thresholds,
        } => {
            use robosoc_vision::files::{calibrate_class, ThresholdsFile};
            use robosoc_vision::lut::System;
            if rect.is_empty() {
                return Err(usage("give at least one --rect X,Y,W,H"));
            }
            if !(0.0..=500.0).contains(&margin) || !(0.0..=100.0).contains(&luma) {
                return Err(usage("--margin must be 0..500 and --luma 0..100 (percent)"));
            }
            let system = match space {
                SpaceArg::Yuv => System::YuvShift,
                SpaceArg::YuvPrime => System::YuvPrime,
            };
            let mut src = robosoc_capture::open(&image).map_err(runtime)?;
            let img = src
                .next_frame()
                .map_err(runtime)?
                .ok_or_else(|| runtime(format!("no frame in {}", image.display())))?;
            let mut file = if thresholds.exists() {
                ThresholdsFile::load(&thresholds)?
            } else {
                ThresholdsFile {
                    system,
                    min_area: 8,
                    heading_offset_deg: 0.0,
                    patch_separation: 0.035,
                    max_patch_separation: 0.06,
                    classes: vec![],
                }
            };
            if file.system.space() != system.space() {
                return Err(usage(format!(
                    "{} holds {:?} thresholds; calibrate with the same --space",
                    thresholds.display(),
                    file.system.space()
                )));
            }
            let mut c = None::<robosoc_vision::lut::ClassThresholds>;
            for r in &rect {
                let t = calibrate_class(&img, *r, &class, system, margin / 100.0, luma / 100.0)
                    .map_err(usage)?;
                c = Some(match c {
                    None => t,
                    Some(mut a) => {
                        for k in 0..3 {
                            a.min[k] = a.min[k].min(t.min[k]);
                            a.max[k] = a.max[k].max(t.max[k]);
                        }
                        a
                    }
                });
            }
            let mut c = c.expect("at least one rect");
            if let Some(old) = file.classes.iter_mut().find(|x| x.name == class) {
                if add {
                    for k in 0..3 {
                        c.min[k] = c.min[k].min(old.min[k]);
                        c.max[k] = c.max[k].max(old.max[k]);
                    }
                }
                *old = c.clone();
            } else {
                file.classes.push(c.clone());
            }
            file.save(&thresholds)?;
            println!(
                "{} {:?}: min {:?} max {:?} → {}",
                class,
                file.system.space(),
                c.min,
                c.max,
                thresholds.display()
            );
        }
        VisionCommand::Detect {
            input,
            thresholds,
            landmarks,
            field,
            annotate,
            frames,
            realtime,
            json,
        } => {
            use robosoc_runtime::detect::detect;
            use robosoc_vision::files::ThresholdsFile;
            let th = ThresholdsFile::load(&thresholds)?;
            let report = detect(
                &input,
                &th,
                landmarks.as_deref(),
                &field,
                annotate.as_deref(),
                frames,
                realtime,
            )
            .map_err(runtime)?;
            if json {
                let v = serde_json::json!({
                    "frames": report.frames,
                    "objects": report.stats,
                    "ring": report.ring,
                    "detections": report.detections,
                });
                println!("{v}");
            } else {
                if report.frames == 1 {
                    let d = &report.detections[0];
                    for b in &d.balls {
                        println!(
                            "ball    px ({:.1}, {:.1})  field ({:.3}, {:.3}) m  area {}",
                            b.pixel_x, b.pixel_y, b.x, b.y, b.area
                        );
                    }
                    for (tag, list) in [("home", &d.robots_home), ("away", &d.robots_away)] {
                        for r in list {
                            println!(
                                "{tag}{}   px ({:.1}, {:.1})  field ({:.3}, {:.3}) m  heading {:.1}°  conf {:.2}",
                                r.robot_id.unwrap_or(0), r.pixel_x, r.pixel_y, r.x, r.y, r.orientation.unwrap_or(0.0).to_degrees(), r.confidence
                            );
                        }
                    }
                }
                println!(
                    "{} frame(s); per object: found, mean position, jitter (std over time)",
                    report.frames
                );
                for s in &report.stats {
                    println!(
                        "  {:<6} {:>6.2} %  ({:.3}, {:.3}) m  σ = ({:.2}, {:.2}) mm{}",
                        s.object,
                        s.found * 100.0,
                        s.mean[0],
                        s.mean[1],
                        s.jitter_mm[0],
                        s.jitter_mm[1],
                        s.heading_jitter_deg
                            .map_or(String::new(), |h| format!("  σθ = {h:.2}°"))
                    );
                }
                if let Some(r) = &report.ring {
                    println!(
                        "capture ring: {} captured, {} processed, {} dropped",
                        r.captured, r.processed, r.dropped
                    );
                }
                if let Some(a) = &annotate {
                    println!("annotated output: {}", a.display());
                }
            }
        }
        VisionCommand::Adaptive {
            frames,
            ramp,
            intervals,
            json,
        } => {
            if frames == 0 || intervals == 0 || !ramp.is_finite() {
                return Err(usage(
                    "--frames and --intervals must be at least 1, --ramp a number",
                ));
            }
            let rows =
                robosoc_lab::vision::adaptive_eval(frames, ramp, intervals).map_err(runtime)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&rows).map_err(|e| runtime(e.to_string()))?
                );
            } else {
                print!("{}", robosoc_lab::vision::adaptive_markdown(&rows));
            }
        }
        VisionCommand::Node {
            camera,
            listen,
            server,
            field,
            resolution,
            config,
            frames,
            quit_after_silence,
            source,
            thresholds,
            landmarks,
            realtime,
            json,
        } => {
            let mut cfg = build_config(&SetupArgs {
                home: None,
                away: None,
                field,
                seed: None,
                config,
            })?;
            let preset = cfg.field_preset.clone();
            if let Some((w, h)) = resolution {
                cfg.camera.width = w;
                cfg.camera.height = h;
            }
            let listen = listen
                .or_else(|| cfg.vision.nodes.nodes.get(camera as usize).cloned())
                .ok_or_else(|| {
                    usage("--listen is needed (no vision.nodes entry for this camera)")
                })?;
            let server = server.unwrap_or_else(|| cfg.vision.nodes.listen.clone());
            let o = robosoc_runtime::node::NodeOptions {
                camera,
                listen: robosoc_league::udp::parse_addr("--listen", &listen).map_err(usage)?,
                server: robosoc_league::udp::parse_addr("--server", &server).map_err(usage)?,
                frames,
                quit_after_silence,
            };
            eprintln!("vision node {camera}: listening on {listen}, reporting to {server}");
            let s = match source {
                Some(path) => robosoc_runtime::node::run_real_node(
                    &cfg,
                    &o,
                    &robosoc_runtime::node::RealSource {
                        path,
                        thresholds: thresholds.expect("clap requires --thresholds"),
                        landmarks,
                        field: preset,
                        realtime,
                    },
                )
                .map_err(runtime)?,
                None => robosoc_runtime::node::run_node(&cfg, &o)?,
            };
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&s).map_err(|e| runtime(e.to_string()))?
                );
            } else {
                println!(
                    "vision node {}: {} frames, {} full scans ({} asked by the server), {:.0} pixels per frame",
                    s.camera, s.frames, s.full_scans, s.scan_requests, s.mean_pixels
                );
            }
        }
        VisionCommand::Accuracy {
            frames,
            resolution,
            noise,
            json,
        } => {
            if frames == 0 {
                return Err(usage("--frames must be at least 1"));
            }
            if noise.iter().any(|n| !(n.is_finite() && *n >= 0.0)) {
                return Err(usage("--noise must be a non-negative number"));
            }
            let res = if resolution.is_empty() {
                default_res
            } else {
                resolution
            };
            let noise = if noise.is_empty() {
                vec![0.0, 3.0, 6.0]
            } else {
                noise
            };
            let rows = robosoc_lab::vision::accuracy(frames, &res, &noise).map_err(runtime)?;
            if json {
                println!(
                    "{}",
                    serde_json::to_string(&rows).map_err(|e| runtime(e.to_string()))?
                );
            } else {
                print!("{}", robosoc_lab::vision::accuracy_markdown(&rows));
            }
        }
    }
    Ok(())
}

fn cmd_stereo(c: StereoCommand) -> Result<(), Failure> {
    use robosoc_vision::stereo::{csv_to_svg, design, fig_3_40_csv, fig_3_41_csv, StereoInputs};
    let StereoCommand::Design {
        sensor,
        focal,
        fov,
        distance,
        pixel,
        eta,
        phi,
        alpha,
        lens_width,
        lens_front,
        figures,
        json,
    } = c;
    if !(fov.is_finite() && fov > 0.0) {
        return Err(usage("--fov must be a positive number of millimetres"));
    }
    let focal = focal.unwrap_or(sensor * distance / (2.0 * fov));
    let inputs = StereoInputs {
        sensor_mm: sensor,
        focal_mm: focal,
        distance_mm: distance,
        pixel_mm: pixel,
        eta_mm: eta,
        phi_deg: phi,
        alpha_deg: alpha,
        lens_width_mm: lens_width,
        lens_front_mm: lens_front,
    };
    let d = design(inputs).map_err(usage)?;
    if let Some(dir) = &figures {
        std::fs::create_dir_all(dir)
            .map_err(|e| runtime(format!("cannot create {}: {e}", dir.display())))?;
        let f40 = fig_3_40_csv(sensor, distance);
        let f41 = fig_3_41_csv(inputs);
        for (name, data, title) in [
            (
                "fig_3_40",
                &f40,
                "Fig 3.40: field of view (mm) at the working distance against focal length (mm)",
            ),
            (
                "fig_3_41",
                &f41,
                "Fig 3.41: mirror lengths and baseline (mm) against inner mirror angle (deg)",
            ),
        ] {
            for (ext, text) in [("csv", data.clone()), ("svg", csv_to_svg(data, title))] {
                let p = dir.join(format!("{name}.{ext}"));
                std::fs::write(&p, text)
                    .map_err(|e| runtime(format!("cannot write {}: {e}", p.display())))?;
            }
        }
    }
    if json {
        println!(
            "{}",
            serde_json::to_string(&d).map_err(|e| runtime(e.to_string()))?
        );
        return Ok(());
    }
    println!("catadioptric stereo design (thesis §3.9; lengths in mm, angles in degrees)");
    println!("  sensor {sensor} mm, focal {focal:.3} mm (θ = {:.3}°), D = {distance} mm, pixel {pixel} mm", d.theta_deg);
    println!(
        "  field of view at D (eq 3.15)        {:.1}",
        d.fov_estimate_mm
    );
    println!(
        "  common field of the two views at D  {:.1}",
        d.common_fov_mm
    );
    println!(
        "  inner mirror φ = {phi}°, η = {eta}: length (eq 3.22) {:.3}",
        d.inner_mirror_mm
    );
    println!(
        "  outer mirror α = {:.3}°: length (eq 3.23) {:.3}",
        d.inputs.alpha_deg.unwrap_or(f64::NAN),
        d.outer_mirror_mm
    );
    println!(
        "  baseline (eq 3.24, corrected)        {:.3}   (as printed: {:.3})",
        d.baseline_mm, d.baseline_printed_mm
    );
    println!(
        "  depth resolution at D (eq 3.21)      {:.1}",
        d.depth_resolution_mm
    );
    match d.eta_min_mm {
        Some(m) => println!(
            "  self-occlusion (eqs 3.25-3.27): γ = {:.1}°, needs η > {m:.2}: {}",
            d.gamma_deg,
            if d.self_occlusion_ok {
                "ok"
            } else {
                "VIOLATED"
            }
        ),
        None => println!("  self-occlusion: does not apply (φ ≤ 45°)"),
    }
    if let Some(dir) = figures {
        println!("  figure data written to {}", dir.display());
    }
    Ok(())
}
