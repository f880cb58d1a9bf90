//! `robosoc match` and `robosoc serve`: a match on the built-in simulator (logged, served live,
//! published as SSL-Vision) and the web app on a log.

use clap::Args;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use robosoc_log::LogWriter;
use robosoc_runtime::config::{MatchConfig, VisionKind};
use robosoc_runtime::match_loop::{Match, MatchSummary};
use std::path::{Path, PathBuf};

use crate::failure::{runtime, usage, Failure};

#[derive(Args, Clone)]
pub(crate) struct SetupArgs {
    /// Home team strategy.
    #[arg(long, value_parser = robosoc_play::STRATEGY_NAMES)]
    pub(crate) home: Option<String>,
    /// Away team strategy.
    #[arg(long, value_parser = robosoc_play::STRATEGY_NAMES)]
    pub(crate) away: Option<String>,
    /// Field preset: vsss-3v3, vsss-5v5 or thesis.
    #[arg(long)]
    pub(crate) field: Option<String>,
    /// Seed of every random source.
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Configuration file (TOML); command-line options override it.
    #[arg(long, value_name = "FILE")]
    pub(crate) config: Option<PathBuf>,
    /// Robot profile: thesis, firasim, or a TOML file (`robosoc sim calibrate --out`); sets
    /// the simulated robot and ball and the controllers' limits (default: the configuration's).
    #[arg(long, value_name = "NAME|FILE")]
    pub(crate) robot: Option<String>,
}

#[derive(Args)]
pub(crate) struct MatchArgs {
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
    /// Serve the live match over Foxglove's WebSocket protocol at this address (implies
    /// --realtime): open `ws://ADDR` in Foxglove for the field scene and live plots.
    #[arg(long, value_name = "ADDR")]
    foxglove: Option<String>,
    /// With --serve: the remote controller's token (default: $ROBOSOC_TOKEN, or a random one,
    /// printed at start).
    #[arg(long, requires = "serve")]
    token: Option<String>,
    /// With --serve: most spectators at once (the controller's seat is kept apart).
    #[arg(long, requires = "serve", default_value_t = 256, value_parser = clap::value_parser!(u32).range(1..=10_000))]
    max_clients: u32,
    /// Print one JSON object instead of text.
    #[arg(long)]
    json: bool,
}

#[derive(Args)]
pub(crate) struct ServeArgs {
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

pub(crate) fn build_config(s: &SetupArgs) -> Result<MatchConfig, Failure> {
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
    if let Some(r) = &s.robot {
        cfg.apply_robot(&robosoc_runtime::config::robot_profile(r)?);
    }
    Ok(cfg)
}

pub(crate) fn cmd_match(a: MatchArgs) -> Result<(), Failure> {
    let mut cfg = build_config(&a.setup)?;
    if let Some(d) = a.duration {
        cfg.duration = Some(d);
    }
    if let Some(note) = cfg.duration_note() {
        eprintln!("note: {note}");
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
    cfg.realtime |= a.realtime || a.serve.is_some() || a.foxglove.is_some();
    let mut m = Match::new(cfg)?;
    let mut foxglove = match &a.foxglove {
        Some(addr) => {
            let f = robosoc_runtime::foxglove_live::FoxgloveLive::start(addr, &m.metadata())?;
            eprintln!("Foxglove: {}", f.url());
            Some(f)
        }
        None => None,
    };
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
                frames: robosoc_web::FrameStore::spilling(robosoc_web::store::HOT_FRAMES),
                ..Default::default()
            }));
            let (hub, port) = robosoc_web::live::hub(
                m.metadata(),
                robosoc_runtime::live::control_state(&m, false),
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
        if let Some(fx) = foxglove.as_mut() {
            fx.publish(f);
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

pub(crate) fn cmd_serve(a: ServeArgs) -> Result<(), Failure> {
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
        foxglove: None,
        token: a.token,
        max_clients: 256,
        json: false,
    })
}

pub(crate) fn print_summary(s: &MatchSummary, log: Option<&Path>) {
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
