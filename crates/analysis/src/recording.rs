//! Appendix C's statistics per robot from a match log, for the whole match or a window (spec
//! `system.md` §2.6): a log's positions read once ([`Recording`]), the report for any window
//! ([`report`]) as a table, JSON or CSV. `robosoc stats`, `robosoc plot` and the web app use it.

use crate::stats::{mmss, robot_stats, RobotStats, Sample, Smoothing, StatsParams};
use robosoc_log::{proto, read_log, read_position_index, LogReader, PositionIndex};
use serde::Serialize;

use crate::Error;

/// The result of a statistics operation.
pub type StatsResult<T> = Result<T, Error>;

use std::path::{Path, PathBuf};

/// What statistics to compute from which log: the window, the position source, the
/// differentiation and the thresholds (`robosoc stats` options, or the web app's query).
#[derive(Debug, Clone, PartialEq)]
pub struct StatsQuery {
    /// The match log (MCAP).
    pub log: PathBuf,
    /// First frame of the window: a frame number or mm:ss.
    pub from: Option<String>,
    /// Frame after the last of the window: a frame number or mm:ss.
    pub to: Option<String>,
    /// Positions to use: tracked (the tracker's estimates), detections (raw vision) or truth
    /// (the simulator's ground truth).
    pub source: String,
    /// Differentiation: none, centred[:K], gh[:G,H] or savgol[:K].
    pub smoothing: String,
    /// Time-on-ball distance, centre to centre (m); 0.10 for robots, 1.0 for people.
    pub ball_distance: Option<f64>,
    /// Speed gate and activity threshold (m/s), overriding the preset's (0 counts every
    /// movement, as peer tools do).
    pub v_min: Option<f64>,
    /// Jump limit (m/s), overriding the preset's (3 for robots, 12 for people): a sample
    /// further from the last than this speed allows is a tracking glitch and dropped.
    pub max_speed: Option<f64>,
    /// Thresholds for robots (the spec's defaults) or people (football tracking data); auto
    /// picks people on a pitch longer than 20 m.
    pub preset: String,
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
    /// What the numbers were computed despite (a damaged positions index, read around).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub warnings: Vec<String>,
}

/// A frame number from `N` or `mm:ss` at `rate` frames per second.
pub fn parse_frame(s: &str, rate: f64) -> StatsResult<u64> {
    if let Some((m, sec)) = s.split_once(':') {
        let m: u64 = m
            .parse()
            .map_err(|_| format!("'{s}' is not a frame number or mm:ss"))?;
        let sec: f64 = sec
            .parse()
            .map_err(|_| format!("'{s}' is not a frame number or mm:ss"))?;
        if !(0.0..60.0).contains(&sec) {
            return Err(format!("'{s}': seconds must be 0..60").into());
        }
        Ok(((m as f64 * 60.0 + sec) * rate).round() as u64)
    } else {
        s.parse()
            .map_err(|_| format!("'{s}' is not a frame number or mm:ss").into())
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
pub fn compute(a: &StatsQuery) -> Result<StatsReport, Error> {
    let (rec, warnings) = load_noting(a)?;
    let from = match &a.from {
        Some(s) => Some(
            parse_frame(s, rec.rate).map_err(|e| Error::InvalidQuery(format!("--from: {e}")))?,
        ),
        None => None,
    };
    let to = match &a.to {
        Some(s) => {
            Some(parse_frame(s, rec.rate).map_err(|e| Error::InvalidQuery(format!("--to: {e}")))?)
        }
        None => None,
    };
    let mut r = report(&rec, a, from, to)?;
    r.warnings = warnings;
    Ok(r)
}

/// Reads the log named in the arguments and collects the positions of their source.
pub fn load(a: &StatsQuery) -> Result<Recording, Error> {
    load_noting(a).map(|(r, _)| r)
}

/// [`load`], and what it read around: a damaged positions index is left for the frames
/// themselves (issue 19's D5: `stats` failed although every frame was intact).
pub fn load_noting(a: &StatsQuery) -> Result<(Recording, Vec<String>), Error> {
    let mut notes = Vec::new();
    // A finished log carries its tracked positions column by column: read those alone.
    if a.source == "tracked" {
        let open = |e: robosoc_log::LogError| {
            Error::Log(format!("cannot open log {}: {e}", a.log.display()))
        };
        match read_position_index(&a.log) {
            Ok(Some(ix)) => {
                let meta = LogReader::open(&a.log)
                    .map_err(open)?
                    .metadata()
                    .cloned()
                    .unwrap_or_default();
                return Recording::from_index(&meta, &ix, &a.preset)
                    .map(|r| (r, notes))
                    .map_err(|e| Error::Log(format!("{}: {e}", a.log.display())));
            }
            Ok(None) => {}
            Err(e) => notes.push(format!(
                "{}: {e}; the statistics are computed from the frames instead",
                a.log.display()
            )),
        }
    }
    let log = read_log(&a.log)
        .map_err(|e| Error::Log(format!("cannot open log {}: {e}", a.log.display())))?;
    let meta = log.metadata.clone().unwrap_or_default();
    Recording::build(&meta, &log.frames, &a.source, &a.preset)
        .map(|r| (r, notes))
        .map_err(|e| Error::Log(format!("{}: {e}", a.log.display())))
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
    ) -> StatsResult<Recording> {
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
    ) -> StatsResult<Recording> {
        let (Some(a), Some(b)) = (frames.first(), frames.last()) else {
            return Err("the log has no frames".into());
        };
        let span = (a.frame_number, b.frame_number);
        Self::build_from(meta, span, frames, source, preset)
    }

    /// [`Recording::build`] from frames given one at a time (a live match's frames, most of
    /// them decoded from disk as they are read), numbered `span.0..=span.1`.
    pub fn build_from<F: std::borrow::Borrow<proto::Frame>>(
        meta: &proto::Metadata,
        span: (u64, u64),
        frames: impl IntoIterator<Item = F>,
        source: &str,
        preset: &str,
    ) -> StatsResult<Recording> {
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
        let (first, last) = (span.0, span.1.saturating_add(1));
        if last <= first {
            return Err("the log has no frames".into());
        }
        let n = (last - first) as usize;
        // Every robot seen, with its samples indexed by frame.
        let mut robots: Vec<RobotSeries> = Vec::new();
        let mut ball: Vec<Option<Sample>> = vec![None; n];
        // Frames after a hand placement are left out: the jump is not motion, and a gap this
        // long is neither interpolated nor bridged by the plausibility check.
        let mut blank_until = 0usize;
        for f in frames {
            let f = f.borrow();
            let Some(i) = f.frame_number.checked_sub(first).map(|i| i as usize) else {
                continue;
            };
            if i >= n {
                continue;
            }
            if f.repositioned {
                blank_until = i + robosoc_log::positions::PLACEMENT_GAP as usize;
            }
            if i < blank_until {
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
    a: &StatsQuery,
    from: Option<u64>,
    to: Option<u64>,
) -> Result<StatsReport, Error> {
    let smoothing = Smoothing::parse(&a.smoothing)?;
    if a.v_min.is_some_and(|d| !(d.is_finite() && d >= 0.0)) {
        return Err(Error::InvalidQuery(
            "--v-min must be a non-negative number".into(),
        ));
    }
    if a.ball_distance
        .is_some_and(|d| !(d.is_finite() && d >= 0.0))
    {
        return Err(Error::InvalidQuery(
            "--ball-distance must be a non-negative number".into(),
        ));
    }
    if a.max_speed.is_some_and(|d| !(d.is_finite() && d > 0.0)) {
        return Err(Error::InvalidQuery(
            "--max-speed must be a positive number of m/s".into(),
        ));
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
        return Err(Error::InvalidQuery(format!(
            "the window {from}..{to} must be non-empty and inside the log's frames {first}..{last}"
        )));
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
        if let Some(v) = a.max_speed {
            p.v_plaus = v;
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
        warnings: Vec::new(),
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

/// Statistics arguments (whole recording, default smoothing and thresholds) for other
/// commands (charts) that reuse the calculator.
pub fn stats_query(log: &Path, source: &str) -> StatsQuery {
    StatsQuery {
        log: log.to_path_buf(),
        from: None,
        to: None,
        source: source.into(),
        smoothing: "centred:5".into(),
        ball_distance: None,
        v_min: None,
        max_speed: None,
        preset: "auto".into(),
    }
}

/// Statistics arguments from query parameters named like the CLI's options (`source`,
/// `smoothing`, `ball_distance`, `v_min`, `max_speed`, `preset`), for the web app.
pub fn params_query(
    label: &Path,
    p: &std::collections::HashMap<String, String>,
) -> StatsResult<StatsQuery> {
    known_params(
        p,
        &[
            "from",
            "to",
            "source",
            "smoothing",
            "ball_distance",
            "v_min",
            "max_speed",
            "preset",
        ],
    )?;
    let pick = |name: &str, default: &str, allowed: &[&str]| -> StatsResult<String> {
        let v = p.get(name).map_or(default, |s| s.as_str());
        if allowed.contains(&v) {
            Ok(v.to_string())
        } else {
            Err(format!("{name}: '{v}' is not one of {}", allowed.join(", ")).into())
        }
    };
    let number = |name: &str| -> StatsResult<Option<f64>> {
        p.get(name)
            .filter(|s| !s.is_empty())
            .map(|s| {
                s.parse::<f64>()
                    .map_err(|_| format!("{name}: '{s}' is not a number").into())
            })
            .transpose()
    };
    Ok(StatsQuery {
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
        max_speed: number("max_speed")?,
        preset: pick("preset", "auto", &["auto", "robot", "human"])?,
    })
}

/// Refuses a request parameter not in `known` (a misspelt `form=` was silently ignored).
pub fn known_params(
    p: &std::collections::HashMap<String, String>,
    known: &[&str],
) -> StatsResult<()> {
    let mut unknown: Vec<&String> = p.keys().filter(|k| !known.contains(&k.as_str())).collect();
    unknown.sort();
    match unknown.first() {
        None => Ok(()),
        Some(k) => Err(format!("unknown parameter '{k}' (known: {})", known.join(", ")).into()),
    }
}

/// The window of the arguments, as frame numbers.
pub fn window(a: &StatsQuery, rate: f64) -> StatsResult<(Option<u64>, Option<u64>)> {
    let one = |s: &Option<String>, name: &str| {
        s.as_deref()
            .map(|s| parse_frame(s, rate).map_err(|e| format!("{name}: {e}")))
            .transpose()
    };
    Ok((one(&a.from, "from")?, one(&a.to, "to")?))
}

impl StatsQuery {
    /// Position source (tracked, detections, truth).
    pub fn source(&self) -> &str {
        &self.source
    }
    /// Threshold preset (auto, robot, human).
    pub fn preset(&self) -> &str {
        &self.preset
    }
}
