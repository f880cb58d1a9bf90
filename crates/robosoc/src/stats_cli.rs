//! `robosoc stats LOG` and `robosoc import`: Appendix C's statistics per robot from a match log
//! (spec `system.md` §2.6), printed as a table, JSON or CSV, and real tracking data imported as a
//! robosoc log. The calculator is `robosoc_analysis::recording`.

use clap::Args;
use robosoc_analysis::recording::{self, csv, text, StatsQuery};
use std::path::PathBuf;

use crate::failure::Failure;
use crate::report::print_report;

/// `robosoc stats`
#[derive(Args)]
pub struct StatsArgs {
    /// The match log (MCAP).
    pub log: PathBuf,
    /// First frame of the window: a frame number or mm:ss.
    #[arg(long)]
    pub from: Option<String>,
    /// Frame after the last of the window: a frame number or mm:ss.
    #[arg(long)]
    pub to: Option<String>,
    /// Positions to use: tracked (the tracker's estimates), detections (raw vision) or truth
    /// (the simulator's ground truth).
    #[arg(long, default_value = "tracked", value_parser = ["tracked", "detections", "truth"])]
    pub source: String,
    /// Differentiation: none, centred[:K], gh[:G,H] or savgol[:K].
    #[arg(long, default_value = "centred:5")]
    pub smoothing: String,
    /// Time-on-ball distance, centre to centre (m); 0.10 for robots, 1.0 for people.
    #[arg(long)]
    pub ball_distance: Option<f64>,
    /// Speed gate and activity threshold (m/s), overriding the preset's (0 counts every
    /// movement, as peer tools do).
    #[arg(long)]
    pub v_min: Option<f64>,
    /// Jump limit (m/s), overriding the preset's (3 for robots, 12 for people): a position
    /// further from the last than this speed allows is a tracking glitch and left out.
    #[arg(long, value_name = "M/S")]
    pub max_speed: Option<f64>,
    /// Thresholds for robots (the spec's defaults) or people (football tracking data); auto
    /// picks people on a pitch longer than 20 m.
    #[arg(long, default_value = "auto", value_parser = ["auto", "robot", "human"])]
    pub preset: String,
    /// Print JSON.
    #[arg(long, conflicts_with = "csv")]
    pub json: bool,
    /// Print CSV (one row per robot).
    #[arg(long)]
    pub csv: bool,
}

impl StatsArgs {
    /// The query these options ask.
    pub fn query(&self) -> StatsQuery {
        StatsQuery {
            log: self.log.clone(),
            from: self.from.clone(),
            to: self.to.clone(),
            source: self.source.clone(),
            smoothing: self.smoothing.clone(),
            ball_distance: self.ball_distance,
            v_min: self.v_min,
            max_speed: self.max_speed,
            preset: self.preset.clone(),
        }
    }
}

/// Runs `robosoc stats`.
pub fn run(a: StatsArgs) -> Result<(), Failure> {
    let r = recording::compute(&a.query())?;
    for w in &r.warnings {
        eprintln!("warning: {w}");
    }
    if a.csv {
        print!("{}", csv(&r));
        Ok(())
    } else {
        print_report(a.json, &r, text)
    }
}

/// `robosoc import …`
#[derive(clap::Subcommand)]
pub enum ImportCommand {
    /// FIFA EPTS tracking text with its XML metadata.
    #[command(
        after_help = "Example:\n  robosoc import epts metrica_epts_tracking.txt --meta metrica_epts_metadata.xml --out metrica.mcap"
    )]
    Epts(EptsArgs),
    /// A plain CSV: frame,object,x,y (object ball, home:N or away:N; metres, centre origin).
    #[command(
        after_help = "Example:\n  robosoc import csv positions.csv --rate 25 --pitch 105x68 --out game.mcap"
    )]
    Csv(CsvArgs),
}

/// `robosoc import epts`
#[derive(Args)]
pub struct EptsArgs {
    /// The tracking data (text, one frame per line).
    data: PathBuf,
    /// The EPTS metadata (XML).
    #[arg(long)]
    meta: PathBuf,
    /// The log to write (MCAP).
    #[arg(long)]
    out: PathBuf,
    /// Player mass for the work statistics (kg).
    #[arg(long, default_value_t = 75.0)]
    mass: f64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// `robosoc import csv`
#[derive(Args)]
pub struct CsvArgs {
    /// The CSV file.
    data: PathBuf,
    /// The log to write (MCAP).
    #[arg(long)]
    out: PathBuf,
    /// Frame rate (Hz).
    #[arg(long, default_value_t = 25.0)]
    rate: f64,
    /// Pitch length x width (m).
    #[arg(long, default_value = "105x68")]
    pitch: String,
    /// Player mass for the work statistics (kg).
    #[arg(long, default_value_t = 75.0)]
    mass: f64,
    /// Print JSON.
    #[arg(long)]
    json: bool,
}

/// Runs `robosoc import …`.
pub fn run_import(c: ImportCommand) -> Result<(), Failure> {
    let check_mass = |m: f64| {
        if m.is_finite() && m > 0.0 {
            Ok(())
        } else {
            Err(Failure::usage("--mass must be positive"))
        }
    };
    let (summary, json) = match c {
        ImportCommand::Epts(a) => {
            check_mass(a.mass)?;
            (
                robosoc_log::import::epts(&a.data, &a.meta, &a.out, a.mass)
                    .map_err(Failure::runtime)?,
                a.json,
            )
        }
        ImportCommand::Csv(a) => {
            check_mass(a.mass)?;
            let pitch = a
                .pitch
                .split_once('x')
                .and_then(|(l, w)| Some((l.parse::<f64>().ok()?, w.parse::<f64>().ok()?)))
                .ok_or(Failure::usage(format!(
                    "--pitch: expected LENGTHxWIDTH, got '{}'",
                    a.pitch
                )))?;
            (
                robosoc_log::import::csv(&a.data, &a.out, a.rate, pitch, a.mass)
                    .map_err(Failure::runtime)?,
                a.json,
            )
        }
    };
    print_report(json, &summary, |s| {
        format!(
            "imported {} frames ({} skipped by the recording, {} rows untracked) at {} Hz, {} + {} players, pitch {} × {} m\n",
            s.frames, s.missing_frames, s.untracked_rows, s.frame_rate, s.players.0, s.players.1, s.pitch.0, s.pitch.1
        )
    })
}
