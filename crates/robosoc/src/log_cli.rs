//! `robosoc log info` and `robosoc export`: what a match log holds, and its tidy CSV.

use clap::{Args, Subcommand};
use robosoc_log::{export_csv, read_log, TrajectoryHasher};
use std::path::{Path, PathBuf};

use crate::failure::{runtime, Failure};

#[derive(Subcommand)]
pub(crate) enum LogCommand {
    /// Frames, duration, teams, score and trajectory hash of a log.
    #[command(after_help = "Example:\n  robosoc log info m.mcap --json")]
    Info {
        /// The log file.
        log: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
    /// Write a damaged or cut log's every readable frame into a new, complete log (with its
    /// index and summary); the input is only read.
    #[command(after_help = "Example:\n  robosoc log repair damaged.mcap fixed.mcap")]
    Repair {
        /// The damaged log.
        input: PathBuf,
        /// Where to write the repaired log (not the input; written to a temporary file first
        /// and renamed when complete).
        output: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
    },
}

pub(crate) fn cmd_log_repair(input: &Path, output: &Path, json: bool) -> Result<(), Failure> {
    let same = match (input.canonicalize(), output.canonicalize()) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if same {
        return Err(crate::failure::usage(format!(
            "log repair: the output {} is the input; write the repaired log elsewhere",
            output.display()
        )));
    }
    let log = read_log(input).map_err(|e| runtime(e.to_string()))?;
    let metadata_lost = log.metadata.is_none();
    if metadata_lost {
        eprintln!(
            "warning: {}: the metadata record is lost; the repaired log gets empty metadata (60 Hz, no teams)",
            input.display()
        );
    }
    let metadata = log
        .metadata
        .clone()
        .unwrap_or_else(|| robosoc_log::proto::Metadata {
            frame_rate: 60.0,
            format_version: robosoc_log::FORMAT_VERSION,
            ..Default::default()
        });
    let mut tmp = output.as_os_str().to_owned();
    tmp.push(".partial");
    let tmp = PathBuf::from(tmp);
    let write = || -> Result<(), robosoc_log::LogError> {
        let mut w = robosoc_log::LogWriter::create(&tmp, &metadata)?;
        for f in &log.frames {
            w.write_frame(f)?;
        }
        w.finish()
    };
    if let Err(e) = write() {
        let _ = std::fs::remove_file(&tmp);
        return Err(runtime(e.to_string()));
    }
    std::fs::rename(&tmp, output).map_err(|e| {
        let _ = std::fs::remove_file(&tmp);
        runtime(format!("cannot write {}: {e}", output.display()))
    })?;
    let gaps = log
        .frames
        .windows(2)
        .filter(|w| w[1].frame_number != w[0].frame_number + 1)
        .count();
    let skipped: u64 = log.recovery.corrupt_regions.iter().map(|r| r.1).sum();
    if json {
        let v = serde_json::json!({
            "input": input.display().to_string(),
            "output": output.display().to_string(),
            "input_integrity": log.recovery.describe(),
            "frames": log.frames.len(),
            "frame_gaps": gaps,
            "corrupt_regions": log.recovery.corrupt_regions.len(),
            "bytes_skipped": skipped,
            "truncated": log.recovery.truncated || !log.recovery.complete,
            "metadata_lost": metadata_lost,
        });
        println!("{v}");
    } else {
        println!(
            "log repair: {} ({}): {} frames ({gaps} gaps) written to {} (complete)",
            input.display(),
            log.recovery.describe(),
            log.frames.len(),
            output.display()
        );
    }
    Ok(())
}

#[derive(Args)]
pub(crate) struct ExportArgs {
    /// The log file.
    log: PathBuf,
    /// Directory to write the CSV files into.
    #[arg(long, value_name = "DIR")]
    csv: PathBuf,
}

pub(crate) fn cmd_log_info(path: &Path, json: bool) -> Result<(), Failure> {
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

pub(crate) fn cmd_export(a: ExportArgs) -> Result<(), Failure> {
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
