//! `robosoc stats LOG`: Appendix C's statistics per robot from a match log, for the whole
//! match or a window (spec `system.md` §2.6), as a table, JSON or CSV.

use clap::Args;
use robosoc_analysis::stats::{mmss, robot_stats, RobotStats, Sample, Smoothing, StatsParams};
use robosoc_log::{proto, read_log, read_position_index, LogReader, PositionIndex};
use serde::Serialize;
use std::path::{Path, PathBuf};

/// `robosoc stats`
#[derive(Args)]
pub struct StatsArgs {
    /// The match log (MCAP).
    log: PathBuf,
    /// First frame of the window: a frame number or mm:ss.
    #[arg(long)]
    from: Option<String>,
    /// Frame after the last of the window: a frame number or mm:ss.
    #[arg(long)]
    to: Option<String>,
    /// Positions to use: tracked (the tracker's estimates), detections (raw vision) or truth
    /// (the simulator's ground truth).
    #[arg(long, default_value = "tracked", value_parser = ["tracked", "detections", "truth"])]
    source: String,
    /// Differentiation: none, centred[:K], gh[:G,H] or savgol[:K].
    #[arg(long, default_value = "centred:5")]
    smoothing: String,
    /// Time-on-ball distance, centre to centre (m); 0.10 for robots, 1.0 for people.
    #[arg(long)]
    ball_distance: Option<f64>,
    /// Speed gate and activity threshold (m/s), overriding the preset's (0 counts every
    /// movement, as peer tools do).
    #[arg(long)]
    v_min: Option<f64>,
    /// Thresholds for robots (the spec's defaults) or people (football tracking data); auto
    /// picks people on a pitch longer than 20 m.
    #[arg(long, default_value = "auto", value_parser = ["auto", "robot", "human"])]
    preset: String,
    /// Print JSON.
    #[arg(long, conflicts_with = "csv")]
    json: bool,
    /// Print CSV (one row per robot).
    #[arg(long)]
    csv: bool,
}

/// One robot's line.
#[derive(Debug, Clone, Serialize)]
pub struct RobotLine {
    /// `home` or `away`.
    pub team: String,
    /// Robot number.
    pub id: u32,
    /// Mass used (kg).
    pub mass: f64,
    /// Statistics.
    #[serde(flatten)]
    pub stats: RobotStats,
}

/// The report.
#[derive(Debug, Clone, Serialize)]
pub struct StatsReport {
    /// Log path.
    pub log: String,
    /// Position source.
    pub source: String,
    /// Thresholds used: `robot` or `human`.
    pub preset: String,
    /// Smoothing, in words.
    pub smoothing: String,
    /// Window start (frame number).
    pub from_frame: u64,
    /// Window end (exclusive).
    pub to_frame: u64,
    /// Frame rate (Hz).
    pub frame_rate: f64,
    /// Per robot.
    pub robots: Vec<RobotLine>,
}

/// A frame number from `N` or `mm:ss` at `rate` frames per second.
pub fn parse_frame(s: &str, rate: f64) -> Result<u64, String> {
    if let Some((m, sec)) = s.split_once(':') {
        let m: u64 = m
            .parse()
            .map_err(|_| format!("'{s}' is not a frame number or mm:ss"))?;
        let sec: f64 = sec
            .parse()
            .map_err(|_| format!("'{s}' is not a frame number or mm:ss"))?;
        if !(0.0..60.0).contains(&sec) {
            return Err(format!("'{s}': seconds must be 0..60"));
        }
        Ok(((m as f64 * 60.0 + sec) * rate).round() as u64)
    } else {
        s.parse()
            .map_err(|_| format!("'{s}' is not a frame number or mm:ss"))
    }
}

/// One robot's (team, id) and its samples by frame.
type RobotSeries = ((i32, u32), Vec<Option<Sample>>);

fn team_name(t: i32) -> &'static str {
    if t == proto::Team::Away as i32 {
        "away"
    } else {
        "home"
    }
}

/// A log's positions by robot and frame, read once for any number of windows.
pub struct Recording {
    meta: proto::Metadata,
    rate: f64,
    first: u64,
    last: u64,
    human: bool,
    robots: Vec<RobotSeries>,
    ball: Vec<Option<Sample>>,
}

impl Recording {
    /// First frame number and the one after the last.
    pub fn frames(&self) -> (u64, u64) {
        (self.first, self.last)
    }
}

/// Computes the report for the arguments' window.
pub fn compute(a: &StatsArgs) -> Result<StatsReport, (u8, String)> {
    let rec = load(a)?;
    let from = match &a.from {
        Some(s) => Some(parse_frame(s, rec.rate).map_err(|e| (2u8, format!("--from: {e}")))?),
        None => None,
    };
    let to = match &a.to {
        Some(s) => Some(parse_frame(s, rec.rate).map_err(|e| (2u8, format!("--to: {e}")))?),
        None => None,
    };
    report(&rec, a, from, to)
}

/// Reads the log named in the arguments and collects the positions of their source.
pub fn load(a: &StatsArgs) -> Result<Recording, (u8, String)> {
    // A finished log carries its tracked positions column by column: read those alone.
    if a.source == "tracked" {
        let open =
            |e: robosoc_log::LogError| (1u8, format!("cannot open log {}: {e}", a.log.display()));
        if let Some(ix) = read_position_index(&a.log).map_err(open)? {
            let meta = LogReader::open(&a.log)
                .map_err(open)?
                .metadata()
                .cloned()
                .unwrap_or_default();
            return Recording::from_index(&meta, &ix, &a.preset)
                .map_err(|e| (1, format!("{}: {e}", a.log.display())));
        }
    }
    let log =
        read_log(&a.log).map_err(|e| (1u8, format!("cannot open log {}: {e}", a.log.display())))?;
    let meta = log.metadata.clone().unwrap_or_default();
    Recording::build(&meta, &log.frames, &a.source, &a.preset)
        .map_err(|e| (1, format!("{}: {e}", a.log.display())))
}

fn preset_is_human(meta: &proto::Metadata, preset: &str) -> bool {
    match preset {
        "human" => true,
        "robot" => false,
        _ => meta.field.as_ref().map_or(0.0, |f| f.length) > 20.0,
    }
}

impl Recording {
    /// The tracked positions from a log's positions index (the same values as
    /// [`Recording::build`] with source `tracked`, without decoding the frames).
    pub fn from_index(
        meta: &proto::Metadata,
        ix: &PositionIndex,
        preset: &str,
    ) -> Result<Recording, String> {
        let (Some(&first), Some(&l)) = (ix.frame_numbers.first(), ix.frame_numbers.last()) else {
            return Err("the log has no frames".into());
        };
        let last = l + 1;
        let n = (last - first) as usize;
        let mut robots: Vec<RobotSeries> = Vec::new();
        let mut ball: Vec<Option<Sample>> = vec![None; n];
        for (key, poses) in ix.objects.iter().zip(&ix.poses) {
            let mut samples: Vec<Option<Sample>> = vec![None; n];
            for (f, p) in ix.frame_numbers.iter().zip(poses) {
                samples[(f - first) as usize] = p.map(|v| (v[0], v[1], v[2]));
            }
            if *key == robosoc_log::positions::BALL {
                ball = samples;
            } else if samples.iter().any(Option::is_some) {
                robots.push((*key, samples));
            }
        }
        robots.sort_by_key(|r| r.0);
        Ok(Recording {
            meta: meta.clone(),
            rate: if meta.frame_rate > 0.0 {
                meta.frame_rate
            } else {
                60.0
            },
            first,
            last,
            human: preset_is_human(meta, preset),
            robots,
            ball,
        })
    }

    /// Collects the positions of `source` (tracked, detections, truth) from a log's frames;
    /// `preset` is auto, robot or human.
    pub fn build(
        meta: &proto::Metadata,
        frames: &[proto::Frame],
        source: &str,
        preset: &str,
    ) -> Result<Recording, String> {
        let meta = meta.clone();
        let rate = if meta.frame_rate > 0.0 {
            meta.frame_rate
        } else {
            60.0
        };
        let pitch_length = meta.field.as_ref().map_or(0.0, |f| f.length);
        let human = match preset {
            "human" => true,
            "robot" => false,
            _ => pitch_length > 20.0,
        };
        if frames.is_empty() {
            return Err("the log has no frames".into());
        }
        let first = frames[0].frame_number;
        let last = frames[frames.len() - 1].frame_number + 1;
        let n = (last - first) as usize;
        // Every robot seen, with its samples indexed by frame.
        let mut robots: Vec<RobotSeries> = Vec::new();
        let mut ball: Vec<Option<Sample>> = vec![None; n];
        for f in frames {
            let i = (f.frame_number - first) as usize;
            if i >= n {
                continue;
            }
            let mut put = |key: (i32, u32), s: Sample| {
                let k = match robots.iter().position(|r| r.0 == key) {
                    Some(k) => k,
                    None => {
                        robots.push((key, vec![None; n]));
                        robots.len() - 1
                    }
                };
                robots[k].1[i] = Some(s);
            };
            match source {
                "truth" => {
                    for r in &f.truth_robots {
                        put((r.team, r.id), (r.x, r.y, r.theta));
                    }
                    ball[i] = f.truth_ball.as_ref().map(|b| (b.x, b.y, 0.0));
                }
                "detections" => {
                    if let Some(d) = &f.detection {
                        for (team, list) in [
                            (proto::Team::Home as i32, &d.robots_blue),
                            (proto::Team::Away as i32, &d.robots_yellow),
                        ] {
                            for r in list {
                                if let Some(id) = r.robot_id {
                                    put((team, id), (r.x, r.y, r.orientation.unwrap_or(0.0)));
                                }
                            }
                        }
                        ball[i] = d
                            .balls
                            .iter()
                            .max_by(|a, b| a.confidence.total_cmp(&b.confidence))
                            .map(|b| (b.x, b.y, 0.0));
                    }
                }
                _ => {
                    for r in f.tracked_robots.iter().filter(|r| r.visible) {
                        put((r.team, r.id), (r.x, r.y, r.theta));
                    }
                    ball[i] = f
                        .tracked_ball
                        .as_ref()
                        .filter(|b| b.visible)
                        .map(|b| (b.x, b.y, 0.0));
                }
            }
        }
        robots.sort_by_key(|r| r.0);
        Ok(Recording {
            meta,
            rate,
            first,
            last,
            human,
            robots,
            ball,
        })
    }
}

/// The statistics of frames `from..to` (the whole recording where absent).
pub fn report(
    rec: &Recording,
    a: &StatsArgs,
    from: Option<u64>,
    to: Option<u64>,
) -> Result<StatsReport, (u8, String)> {
    let smoothing = Smoothing::parse(&a.smoothing).map_err(|e| (2u8, e.to_string()))?;
    if a.v_min.is_some_and(|d| !(d.is_finite() && d >= 0.0)) {
        return Err((2, "--v-min must be a non-negative number".into()));
    }
    if a.ball_distance
        .is_some_and(|d| !(d.is_finite() && d >= 0.0))
    {
        return Err((2, "--ball-distance must be a non-negative number".into()));
    }
    let Recording {
        meta,
        rate,
        first,
        last,
        human,
        robots,
        ball,
    } = rec;
    let (rate, first, last, human) = (*rate, *first, *last, *human);
    let (from, to) = (from.unwrap_or(first), to.unwrap_or(last));
    if from >= to || from < first || to > last {
        return Err((
            2,
            format!("the window {from}..{to} must be non-empty and inside the log's frames {first}..{last}"),
        ));
    }
    let w = (from - first) as usize..(to - first) as usize;
    let line = |((team, id), samples): &RobotSeries| {
        let info = meta.robots.iter().find(|r| r.team == *team && r.id == *id);
        let mass = info.map_or(0.5, |r| if r.mass > 0.0 { r.mass } else { 0.5 });
        let size = info.map_or(0.075, |r| if r.size > 0.0 { r.size } else { 0.075 });
        let mut p = StatsParams::robot(mass, size);
        if let Some(r) = info.filter(|r| r.inertia > 0.0) {
            p.inertia = r.inertia;
        }
        if human {
            p = StatsParams::human(mass);
        }
        p.dt = 1.0 / rate;
        p.smoothing = smoothing;
        if let Some(d) = a.ball_distance {
            p.d_ball = d;
        }
        if let Some(v) = a.v_min {
            p.v_min = v;
        }
        let mut stats = robot_stats(samples, Some(ball), &p, w.clone());
        // Report the frame number, not the index into the recording.
        stats.max_speed_frame += first as usize;
        RobotLine {
            team: team_name(*team).into(),
            id: *id,
            mass,
            stats,
        }
    };
    // Robots are independent: long recordings are shared out over the cores.
    let threads = if robots.len() > 1 && last - first > 20_000 {
        std::thread::available_parallelism()
            .map_or(1, |n| n.get())
            .min(robots.len())
    } else {
        1
    };
    let lines: Vec<RobotLine> = if threads <= 1 {
        robots.iter().map(line).collect()
    } else {
        let per = robots.len().div_ceil(threads);
        std::thread::scope(|s| {
            let parts: Vec<_> = robots
                .chunks(per)
                .map(|c| s.spawn(move || c.iter().map(line).collect::<Vec<_>>()))
                .collect();
            parts
                .into_iter()
                .flat_map(|h| h.join().expect("statistics thread"))
                .collect()
        })
    };
    Ok(StatsReport {
        log: a.log.display().to_string(),
        source: a.source.clone(),
        preset: if human { "human" } else { "robot" }.into(),
        smoothing: smoothing.label(),
        from_frame: from,
        to_frame: to,
        frame_rate: rate,
        robots: lines,
    })
}

/// Joules to three significant figures, kJ above 1000 J (spec §2.6.5).
fn joules(j: f64) -> String {
    if j >= 1000.0 {
        format!("{:.3} kJ", j / 1000.0)
    } else if j == 0.0 {
        "0 J".into()
    } else {
        let digits = (2 - j.abs().log10().floor() as i32).max(0) as usize;
        format!("{j:.digits$} J")
    }
}

/// The report as a table.
pub fn text(r: &StatsReport) -> String {
    let span = (r.to_frame - r.from_frame) as f64 / r.frame_rate;
    let mut s = format!(
        "{}: frames {}..{} ({}), positions {}, smoothing {}, {} thresholds\n",
        r.log,
        r.from_frame,
        r.to_frame,
        mmss(span),
        r.source,
        r.smoothing,
        r.preset
    );
    s.push_str("team  id  active          on ball         distance  linear work  rot. work  total work  max speed  avg speed  avg turn  avg acc  sprints  accels\n");
    for l in &r.robots {
        let st = &l.stats;
        s.push_str(&format!(
            "{:<4} {:>3}  {} {:>6.1} %  {} {:>6.1} %  {:>7.2} m  {:>11}  {:>9}  {:>10}  {:>5.2} m/s  {:>5.2} m/s  {:>5.0} °/s  {:>4.2} m/s²  {:>5}  {:>6}\n",
            l.team,
            l.id,
            mmss(st.active_s),
            st.active_pct,
            mmss(st.on_ball_s),
            st.on_ball_pct,
            st.distance_m,
            joules(st.linear_work_j),
            joules(st.rotational_work_j),
            joules(st.total_work_j),
            st.max_speed,
            st.avg_speed,
            st.avg_angular_speed_deg,
            st.avg_acceleration,
            st.sprints,
            st.accelerations
        ));
    }
    s
}

/// The report as CSV.
pub fn csv(r: &StatsReport) -> String {
    let mut s = String::from("team,id,mass_kg,monitoring_s,untracked_s,active_s,active_pct,on_ball_s,on_ball_pct,distance_m,linear_work_j,rotational_work_j,total_work_j,max_speed,max_speed_frame,avg_speed,avg_angular_speed_deg,avg_acceleration,zone0_m,zone1_m,zone2_m,zone3_m,zone4_m,sprints,accelerations\n");
    for l in &r.robots {
        let st = &l.stats;
        let z = st.zone_distance_m;
        s.push_str(&format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}\n",
            l.team,
            l.id,
            l.mass,
            st.monitoring_s,
            st.untracked_s,
            st.active_s,
            st.active_pct,
            st.on_ball_s,
            st.on_ball_pct,
            st.distance_m,
            st.linear_work_j,
            st.rotational_work_j,
            st.total_work_j,
            st.max_speed,
            st.max_speed_frame,
            st.avg_speed,
            st.avg_angular_speed_deg,
            st.avg_acceleration,
            z[0],
            z[1],
            z[2],
            z[3],
            z[4],
            st.sprints,
            st.accelerations
        ));
    }
    s
}

/// Runs `robosoc stats`.
pub fn run(a: StatsArgs) -> Result<(), (u8, String)> {
    let r = compute(&a)?;
    if a.csv {
        print!("{}", csv(&r));
        Ok(())
    } else {
        crate::report::print_report(a.json, &r, text)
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
pub fn run_import(c: ImportCommand) -> Result<(), (u8, String)> {
    let check_mass = |m: f64| {
        if m.is_finite() && m > 0.0 {
            Ok(())
        } else {
            Err((2u8, "--mass must be positive".to_string()))
        }
    };
    let (summary, json) = match c {
        ImportCommand::Epts(a) => {
            check_mass(a.mass)?;
            (
                crate::import::epts(&a.data, &a.meta, &a.out, a.mass).map_err(|e| (1u8, e))?,
                a.json,
            )
        }
        ImportCommand::Csv(a) => {
            check_mass(a.mass)?;
            let pitch = a
                .pitch
                .split_once('x')
                .and_then(|(l, w)| Some((l.parse::<f64>().ok()?, w.parse::<f64>().ok()?)))
                .ok_or((
                    2u8,
                    format!("--pitch: expected LENGTHxWIDTH, got '{}'", a.pitch),
                ))?;
            (
                crate::import::csv(&a.data, &a.out, a.rate, pitch, a.mass).map_err(|e| (1u8, e))?,
                a.json,
            )
        }
    };
    crate::report::print_report(json, &summary, |s| {
        format!(
            "imported {} frames ({} skipped by the recording) at {} Hz, {} + {} players, pitch {} × {} m\n",
            s.frames, s.missing_frames, s.frame_rate, s.players.0, s.players.1, s.pitch.0, s.pitch.1
        )
    })
}

/// Statistics arguments (whole recording, default smoothing and thresholds) for other
/// commands (charts) that reuse the calculator.
pub fn stats_args(log: &Path, source: &str) -> StatsArgs {
    StatsArgs {
        log: log.to_path_buf(),
        from: None,
        to: None,
        source: source.into(),
        smoothing: "centred:5".into(),
        ball_distance: None,
        v_min: None,
        preset: "auto".into(),
        json: false,
        csv: false,
    }
}

/// Statistics arguments from query parameters named like the CLI's options (`source`,
/// `smoothing`, `ball_distance`, `v_min`, `preset`), for the web app.
pub fn params_args(
    label: &Path,
    p: &std::collections::HashMap<String, String>,
) -> Result<StatsArgs, String> {
    let pick = |name: &str, default: &str, allowed: &[&str]| -> Result<String, String> {
        let v = p.get(name).map_or(default, |s| s.as_str());
        if allowed.contains(&v) {
            Ok(v.to_string())
        } else {
            Err(format!(
                "{name}: '{v}' is not one of {}",
                allowed.join(", ")
            ))
        }
    };
    let number = |name: &str| -> Result<Option<f64>, String> {
        p.get(name)
            .filter(|s| !s.is_empty())
            .map(|s| {
                s.parse::<f64>()
                    .map_err(|_| format!("{name}: '{s}' is not a number"))
            })
            .transpose()
    };
    Ok(StatsArgs {
        log: label.to_path_buf(),
        from: p.get("from").filter(|s| !s.is_empty()).cloned(),
        to: p.get("to").filter(|s| !s.is_empty()).cloned(),
        source: pick("source", "tracked", &["tracked", "detections", "truth"])?,
        smoothing: p
            .get("smoothing")
            .cloned()
            .unwrap_or_else(|| "centred:5".into()),
        ball_distance: number("ball_distance")?,
        v_min: number("v_min")?,
        preset: pick("preset", "auto", &["auto", "robot", "human"])?,
        json: true,
        csv: false,
    })
}

/// The window of the arguments, as frame numbers.
pub fn window(a: &StatsArgs, rate: f64) -> Result<(Option<u64>, Option<u64>), String> {
    let one = |s: &Option<String>, name: &str| {
        s.as_deref()
            .map(|s| parse_frame(s, rate).map_err(|e| format!("{name}: {e}")))
            .transpose()
    };
    Ok((one(&a.from, "from")?, one(&a.to, "to")?))
}

impl StatsArgs {
    /// Position source (tracked, detections, truth).
    pub fn source(&self) -> &str {
        &self.source
    }
    /// Threshold preset (auto, robot, human).
    pub fn preset(&self) -> &str {
        &self.preset
    }
}
