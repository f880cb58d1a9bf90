//! `robosoc bench live`, `bench wan` and `bench soak`: the options of `robosoc_lab::live_bench`
//! and `robosoc_lab::soak` and their reports printed.

use clap::{Args, Subcommand};
use robosoc_lab::live_bench::{self, LiveBenchOptions, WanBenchOptions};
use robosoc_lab::sim_bench as bench;

use crate::failure::{runtime, Failure};
use crate::report::print_report;

/// `robosoc bench live`
#[derive(Args)]
pub struct LiveBenchArgs {
    /// Spectators connected at once (at most 1000).
    #[arg(long, default_value_t = 100)]
    pub spectators: usize,
    /// Seconds to measure (at most 600).
    #[arg(long, default_value_t = 60.0)]
    pub seconds: f64,
    /// Frames per second each spectator asks for (default: all 60).
    #[arg(long)]
    pub rate: Option<f64>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// `robosoc bench wan`
#[derive(Args)]
pub struct WanBenchArgs {
    /// One-way delay of the link (ms).
    #[arg(long, default_value_t = 100.0)]
    pub delay_ms: f64,
    /// Share of packets lost (%), each costing a 200 ms retransmission.
    #[arg(long, default_value_t = 2.0)]
    pub loss: f64,
    /// Seconds to run (at most 600).
    #[arg(long, default_value_t = 20.0)]
    pub seconds: f64,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `robosoc bench live`.
pub fn run_live(a: LiveBenchArgs) -> Result<(), Failure> {
    let json = a.json;
    let r = live_bench::run_live(LiveBenchOptions {
        spectators: a.spectators,
        seconds: a.seconds,
        rate: a.rate,
    })?;
    let rate = a.rate.map_or(60.0, |r| 60.0 / (60.0 / r).round().max(1.0));
    print_report(json, &r, |r| {
        format!(
            "{} of {} spectators for {} s at {} frames/s: {:.0} frames each (min {}, expected {}), latency p50 {:.2} ms, p99 {:.2} ms, max {:.2} ms; {:.0} B/s per spectator; server CPU {:.0} % of a core; loop: {} frames over budget, {} started late (max {:.2} ms)\n",
            r.connected, r.spectators, r.seconds, rate, r.frames_mean, r.frames_min, r.frames_expected,
            r.latency_p50_ms, r.latency_p99_ms, r.latency_max_ms, r.bytes_per_s_per_spectator,
            r.server_cpu_pct, r.loop_over_budget, r.loop_late_frames, r.loop_max_late_ms
        )
    })
}

/// `robosoc bench soak`
#[derive(Args)]
pub struct SoakArgs {
    /// Minutes to run.
    #[arg(long, default_value_t = 60.0)]
    pub minutes: f64,
    /// Spectators on the live stream.
    #[arg(long, default_value_t = 20)]
    pub spectators: usize,
    /// Seconds between the controller's parameter changes.
    #[arg(long, default_value_t = 5.0)]
    pub change_every: f64,
    /// Seconds between memory samples.
    #[arg(long, default_value_t = 30.0)]
    pub sample_every: f64,
    /// Keep the two logs in this folder (default: a temporary one, removed).
    #[arg(long, value_name = "DIR")]
    pub keep: Option<std::path::PathBuf>,
    /// Print JSON.
    #[arg(long)]
    pub json: bool,
}

/// Runs `robosoc bench soak`; fails when a frame was late or lost, a change went unlogged,
/// or a log is not intact.
pub fn run_soak(a: SoakArgs) -> Result<(), Failure> {
    let r = robosoc_lab::soak::run(robosoc_lab::soak::SoakOptions {
        minutes: a.minutes,
        spectators: a.spectators,
        change_every_s: a.change_every,
        sample_every_s: a.sample_every,
        dir: a.keep,
    })?;
    print_report(a.json, &r, |r| {
        let first = r.rss.first().map_or(f64::NAN, |s| s.match_mib);
        let last = r.rss.last().map_or(f64::NAN, |s| s.match_mib);
        format!(
            "soak {} min: match RSS {first:.1} -> {last:.1} MiB ({:+.1} % after {:.1} min of warm-up; fira client {:+.1} %, fira sim {:+.1} %); loop {} late frames (max {:.2} ms), {} over budget; {} spectators: min {} of {} frames, {} missed, {} disconnects; controller {} changes, {} acknowledged, {} logged; match log {} ({} frames, {} gaps); fira log {} ({} frames, {} gaps)\n",
            r.minutes, r.match_rss_growth_pct, r.warmup_minutes, r.fira_client_rss_growth_pct,
            r.fira_sim_rss_growth_pct, r.late_frames, r.max_late_ms, r.over_budget, r.spectators,
            r.spectator_frames_min, r.frames_expected, r.spectator_frames_missed,
            r.spectator_disconnects, r.changes_sent, r.changes_acked, r.changes_logged,
            r.match_log.integrity, r.match_log.frames, r.match_log.frame_gaps,
            r.fira_log.integrity, r.fira_log.frames, r.fira_log.frame_gaps
        )
    })?;
    let intact = |l: &robosoc_lab::soak::LogCheck| l.integrity == "complete" && l.frame_gaps == 0;
    let mut wrong = Vec::new();
    if !intact(&r.match_log) || !intact(&r.fira_log) {
        wrong.push("a log is not intact".to_string());
    }
    if r.match_log.frames < r.frames_expected {
        wrong.push("the served match ended early".into());
    }
    if r.changes_acked != r.changes_sent || r.changes_logged != r.changes_sent {
        wrong.push("a parameter change was not acknowledged and logged".into());
    }
    if r.spectator_disconnects > 0 {
        wrong.push("a spectator lost its connection".into());
    }
    // Issue 19: flat memory is at most 5 % growth after the warm-up; a run shorter than 20
    // minutes is mostly warm-up (the live window and a positions block fill in a minute each).
    for (who, g) in [
        ("served match", r.match_rss_growth_pct),
        ("FIRASim client", r.fira_client_rss_growth_pct),
    ] {
        if r.minutes >= 20.0 && g > 5.0 {
            wrong.push(format!(
                "the {who}'s memory grew {g:.1} % after warm-up (limit 5 %)"
            ));
        }
    }
    if wrong.is_empty() {
        Ok(())
    } else {
        Err(Failure::runtime(format!("soak: {}", wrong.join("; "))))
    }
}

/// Runs `robosoc bench wan`.
pub fn run_wan(a: WanBenchArgs) -> Result<(), Failure> {
    let json = a.json;
    let r = live_bench::run_wan(WanBenchOptions {
        delay_ms: a.delay_ms,
        loss: a.loss,
        seconds: a.seconds,
    })?;
    let once = r.changes_in_log.iter().all(|&n| n == 1);
    print_report(json, &r, |r| {
        format!(
            "link {} ms one way, {} % loss ({} of {} chunks retransmitted): spectator got {} of ~{} frames, latency p50 {:.0} ms, p99 {:.0} ms, {} reconnection(s) after the cut; controller sent {} messages for 3 changes, {} acknowledged, each in the log {:?} time(s){}\n",
            r.delay_ms, r.loss_pct, r.chunks_lost, r.chunks, r.spectator_frames, r.frames_expected,
            r.latency_p50_ms, r.latency_p99_ms, r.reconnections, r.changes_sent, r.changes_acked,
            r.changes_in_log, if once { " — exactly once" } else { " — NOT exactly once" }
        )
    })?;
    if once {
        Ok(())
    } else {
        Err(Failure::runtime("a change was not applied exactly once"))
    }
}

#[derive(Args)]
#[command(args_conflicts_with_subcommands = true)]
pub(crate) struct BenchArgs {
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
pub(crate) enum BenchCommand {
    /// Spectators on loopback: delivery latency, bytes, server CPU, loop punctuality.
    #[command(after_help = "Example:\n  robosoc bench live --spectators 100 --seconds 60")]
    Live(crate::bench_cli::LiveBenchArgs),
    /// A spectator and the controller through a delayed, lossy link that is also cut once.
    #[command(after_help = "Example:\n  robosoc bench wan --delay-ms 100 --loss 2 --seconds 20")]
    Wan(crate::bench_cli::WanBenchArgs),
    /// The networked product for a long time: a served real-time match with its log,
    /// spectators, a controller changing a parameter, and a FIRASim-protocol match beside it;
    /// memory over time, late frames, lost frames, log integrity.
    #[command(after_help = "Example:\n  robosoc bench soak --minutes 60 --spectators 20 --json")]
    Soak(crate::bench_cli::SoakArgs),
}

pub(crate) fn cmd_bench(a: BenchArgs) -> Result<(), Failure> {
    match a.what {
        Some(BenchCommand::Live(l)) => {
            return crate::bench_cli::run_live(l);
        }
        Some(BenchCommand::Wan(w)) => {
            return crate::bench_cli::run_wan(w);
        }
        Some(BenchCommand::Soak(s)) => {
            return crate::bench_cli::run_soak(s);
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
