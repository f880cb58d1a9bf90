//! What a match-analysis chart of Appendix C shows ([`ChartSpec`]) and drawing it from a log's
//! frames as SVG or PNG (spec `system.md` §2.7), from the same statistics as `robosoc stats`;
//! `robosoc plot` and the web app's charts use it.

use crate::charts;
use crate::Series;
use robosoc_log::proto;
use std::path::Path;

use crate::recording::{parse_frame, report, stats_query, Recording, StatsReport, StatsResult};
use crate::Error;

/// The charts that can be drawn, by name.
pub const CHART_KINDS: [&str; 7] = [
    "work-intervals",
    "work-share",
    "distance",
    "compare",
    "series",
    "heatmap",
    "trajectories",
];

/// What to draw, independent of where it goes (the CLI's file or the web app's answer).
#[derive(Debug, Clone)]
pub struct ChartSpec {
    /// Chart kind (`work-intervals`, `work-share`, `distance`, `compare`, `series`, `heatmap`, `trajectories`).
    pub chart: String,
    /// Intervals of the work-intervals and distance charts.
    pub intervals: u64,
    /// The series variable.
    pub var: Option<String>,
    /// The series' x variable (time when absent).
    pub vs: Option<String>,
    /// The heat map's object.
    pub object: String,
    /// The comparison chart's statistic.
    pub stat: Option<String>,
    /// tracked or truth.
    pub source: String,
    /// Window start (frame number or mm:ss).
    pub from: Option<String>,
    /// Window end, exclusive.
    pub to: Option<String>,
}

impl ChartSpec {
    /// A spec from query parameters named like the CLI's options.
    pub fn from_params(p: &std::collections::HashMap<String, String>) -> Result<Self, Error> {
        crate::recording::known_params(
            p,
            &[
                "chart",
                "source",
                "intervals",
                "var",
                "vs",
                "object",
                "stat",
                "from",
                "to",
            ],
        )
        .map_err(|e| e.to_string())?;
        let chart = p.get("chart").cloned().ok_or("chart: missing")?;
        if !CHART_KINDS.contains(&chart.as_str()) {
            return Err(
                format!("chart: '{chart}' is not one of {}", CHART_KINDS.join(", ")).into(),
            );
        }
        let source = p.get("source").cloned().unwrap_or_else(|| "tracked".into());
        if source != "tracked" && source != "truth" {
            return Err(format!("source: '{source}' is not tracked or truth").into());
        }
        let intervals = match p.get("intervals") {
            Some(s) => s
                .parse()
                .map_err(|_| format!("intervals: '{s}' is not a whole number"))?,
            None => 4,
        };
        Ok(Self {
            chart,
            intervals,
            var: p.get("var").filter(|s| !s.is_empty()).cloned(),
            vs: p.get("vs").filter(|s| !s.is_empty()).cloned(),
            object: p.get("object").cloned().unwrap_or_else(|| "ball".into()),
            stat: p.get("stat").filter(|s| !s.is_empty()).cloned(),
            source,
            from: p.get("from").filter(|s| !s.is_empty()).cloned(),
            to: p.get("to").filter(|s| !s.is_empty()).cloned(),
        })
    }
}

fn label_of(team: &str, id: u32) -> String {
    format!("{team} {id}")
}

fn value(f: &proto::Frame, var: &str, truth: bool) -> StatsResult<Option<f64>> {
    let bad = || {
        format!(
            "unknown variable '{var}' (OBJECT.FIELD with OBJECT ball, home:N or away:N and FIELD x, y, theta, vx, vy, speed; or timing.STAGE)"
        )
    };
    let (obj, field) = var.split_once('.').ok_or_else(bad)?;
    if obj == "timing" {
        let t = f.timings.as_ref();
        return Ok(t
            .map(|t| match field {
                "render" => Ok(t.render),
                "vision" => Ok(t.vision),
                "tracking" => Ok(t.tracking),
                "strategy" => Ok(t.strategy),
                "motion" => Ok(t.motion),
                "physics" => Ok(t.physics),
                "referee" => Ok(t.referee),
                "total" => Ok(t.total),
                _ => Err(bad()),
            })
            .transpose()?
            .map(|s| s * 1000.0));
    }
    if obj == "ball" {
        let b = if truth {
            f.truth_ball.as_ref().map(|b| (b.x, b.y, 0.0, b.vx, b.vy))
        } else {
            f.tracked_ball.as_ref().map(|b| (b.x, b.y, 0.0, b.vx, b.vy))
        };
        return pick(b, field).ok_or_else(|| bad().into());
    }
    let (team, id) = obj.split_once(':').ok_or_else(bad)?;
    let team = match team {
        "home" => proto::Team::Home as i32,
        "away" => proto::Team::Away as i32,
        _ => return Err(bad().into()),
    };
    let id: u32 = id.parse().map_err(|_| bad())?;
    let list = if truth {
        &f.truth_robots
    } else {
        &f.tracked_robots
    };
    let r = list
        .iter()
        .find(|r| r.team == team && r.id == id)
        .map(|r| (r.x, r.y, r.theta, r.vx, r.vy));
    pick(r, field).ok_or_else(|| bad().into())
}

fn pick(s: Option<(f64, f64, f64, f64, f64)>, field: &str) -> Option<Option<f64>> {
    let f = |g: fn(&(f64, f64, f64, f64, f64)) -> f64| Some(s.as_ref().map(g));
    match field {
        "x" => f(|s| s.0),
        "y" => f(|s| s.1),
        "theta" => f(|s| s.2),
        "vx" => f(|s| s.3),
        "vy" => f(|s| s.4),
        "speed" => f(|s| s.3.hypot(s.4)),
        _ => None,
    }
}

/// The statistics a comparison chart can show (fields of the statistics JSON).
pub const STATS: [&str; 14] = [
    "active_s",
    "active_pct",
    "on_ball_s",
    "on_ball_pct",
    "distance_m",
    "linear_work_j",
    "rotational_work_j",
    "total_work_j",
    "max_speed",
    "avg_speed",
    "avg_angular_speed_deg",
    "avg_acceleration",
    "sprints",
    "accelerations",
];

/// Spec §2.7: `n` consecutive intervals of ⌊|W|/n⌋ frames, the last also taking the leftover
/// frames (fewer intervals when the window is shorter than `n` frames).
pub fn intervals(from: u64, to: u64, n: u64) -> Vec<(u64, u64)> {
    let w = to - from;
    let n = n.min(w).max(1);
    let size = w / n;
    (0..n)
        .map(|k| {
            let f0 = from + k * size;
            let f1 = if k + 1 == n { to } else { f0 + size };
            (f0, f1)
        })
        .collect()
}

/// Draws the chart as SVG text (the web app's charts).
pub fn chart_svg(
    spec: &ChartSpec,
    label: &Path,
    meta: &proto::Metadata,
    frames: &[proto::Frame],
) -> Result<String, Error> {
    static COUNTER: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = COUNTER.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    // plotters' SVG backend draws to a file; a private temporary one is read back and removed.
    let path = std::env::temp_dir().join(format!("robosoc-chart-{}-{n}.svg", std::process::id()));
    let result = draw(spec, label, meta, frames, &path).and_then(|_| {
        std::fs::read_to_string(&path)
            .map_err(|e| Error::Log(format!("cannot read the chart: {e}")))
    });
    std::fs::remove_file(&path).ok();
    result
}

/// Draws the chart `spec` asks for from a log's frames into `out` (.svg or .png).
pub fn draw(
    spec: &ChartSpec,
    label: &Path,
    meta: &proto::Metadata,
    frames: &[proto::Frame],
    out: &Path,
) -> Result<(), Error> {
    let a = spec;
    let io = |e: Error| e;
    // A chart named .gif was written as SVG under that name: say which names work instead.
    match out
        .extension()
        .and_then(|e| e.to_str())
        .map(str::to_ascii_lowercase)
        .as_deref()
    {
        Some("svg" | "png") => {}
        _ => {
            return Err(Error::InvalidQuery(format!(
                "{}: the chart is written as .svg or .png, not {}",
                out.display(),
                out.extension()
                    .map_or("a name without an extension".to_string(), |e| format!(
                        ".{}",
                        e.to_string_lossy()
                    ))
            )))
        }
    }
    if frames.is_empty() {
        return Err(Error::Log(format!(
            "{}: the log has no frames",
            label.display()
        )));
    }
    let rate = if meta.frame_rate > 0.0 {
        meta.frame_rate
    } else {
        60.0
    };
    let window = |s: &Option<String>, name: &str| {
        s.as_deref()
            .map(|s| parse_frame(s, rate).map_err(|e| Error::InvalidQuery(format!("{name}: {e}"))))
            .transpose()
    };
    let (from, to) = (window(&a.from, "--from")?, window(&a.to, "--to")?);
    let args = stats_query(label, &a.source);
    let stats = || -> Result<StatsReport, Error> {
        let rec = Recording::build(meta, frames, &a.source, "auto")
            .map_err(|e| Error::Log(format!("{}: {e}", label.display())))?;
        report(&rec, &args, from, to)
    };
    match a.chart.as_str() {
        "work-intervals" | "distance" => {
            if a.intervals == 0 || a.intervals > 1000 {
                return Err(Error::InvalidQuery("--intervals must be 1..=1000".into()));
            }
            // The log is read once; each interval is a window on it.
            let rec = Recording::build(meta, frames, &a.source, "auto")
                .map_err(|e| Error::Log(format!("{}: {e}", label.display())))?;
            let whole = report(&rec, &args, from, to)?;
            let parts = intervals(whole.from_frame, whole.to_frame, a.intervals)
                .into_iter()
                .map(|(f0, f1)| report(&rec, &args, Some(f0), Some(f1)))
                .collect::<Result<Vec<_>, _>>()?;
            let n = parts.len();
            if a.chart == "distance" {
                // Spec §2.7: one bar per robot, stacked by the same intervals, so the bar's
                // height is the robot's whole distance.
                let groups: Vec<(String, Vec<(String, f64)>)> = whole
                    .robots
                    .iter()
                    .enumerate()
                    .map(|(i, r)| {
                        (
                            label_of(&r.team, r.id),
                            parts
                                .iter()
                                .enumerate()
                                .map(|(k, p)| {
                                    (format!("interval {}", k + 1), p.robots[i].stats.distance_m)
                                })
                                .collect(),
                        )
                    })
                    .collect();
                charts::write_chart(out, |out| {
                    charts::stacked_bar_svg(
                        out,
                        &format!("Distance travelled, stacked by {n} equal intervals"),
                        "distance (m)",
                        &groups,
                    )
                })
                .map_err(io)?;
            } else {
                let series: Vec<Series> = whole
                    .robots
                    .iter()
                    .enumerate()
                    .map(|(i, r)| Series {
                        name: label_of(&r.team, r.id),
                        points: parts
                            .iter()
                            .enumerate()
                            .map(|(k, p)| ((k + 1) as f64, p.robots[i].stats.total_work_j))
                            .collect(),
                    })
                    .collect();
                charts::write_chart(out, |out| {
                    charts::line_svg(
                        out,
                        &format!("Work per robot over {n} equal intervals"),
                        "interval",
                        "total work (J)",
                        series,
                    )
                })
                .map_err(io)?;
            }
        }
        "work-share" => {
            let s = stats()?;
            let slices: Vec<(String, f64)> = s
                .robots
                .iter()
                .map(|r| (label_of(&r.team, r.id), r.stats.total_work_j))
                .collect();
            // Spec §2.7: shares of a zero total mean nothing; no pie is drawn.
            if slices.iter().all(|s| s.1 <= 0.0) {
                return Err(Error::Log(
                    "no pie chart: every robot's total work in the window is zero".into(),
                ));
            }
            charts::write_chart(out, |out| {
                charts::pie_svg(out, "Share of the total work", &slices)
            })
            .map_err(io)?;
        }
        "compare" => {
            let stat = a.stat.as_deref().unwrap_or("distance_m");
            let s = stats()?;
            let mut groups: Vec<(String, Vec<(String, f64)>)> = Vec::new();
            for r in &s.robots {
                let v = serde_json::to_value(&r.stats).map_err(|e| Error::Log(e.to_string()))?;
                let x = v.get(stat).and_then(|x| x.as_f64()).ok_or_else(|| {
                    Error::InvalidQuery(format!(
                        "--stat: '{stat}' is not one of {}",
                        STATS.join(", ")
                    ))
                })?;
                groups.push((label_of(&r.team, r.id), vec![(stat.to_string(), x)]));
            }
            charts::write_chart(out, |out| {
                charts::stacked_bar_svg(out, &format!("{stat} per robot"), stat, &groups)
            })
            .map_err(io)?;
        }
        other => {
            let field = meta
                .field
                .as_ref()
                .map_or((1.5, 1.3), |f| (f.length, f.width));
            let truth = a.source == "truth";
            let lo = from.unwrap_or(0);
            let hi = to.unwrap_or(u64::MAX);
            let frames: Vec<&proto::Frame> = frames
                .iter()
                .filter(|f| f.frame_number >= lo && f.frame_number < hi)
                .collect();
            if frames.is_empty() {
                return Err(Error::InvalidQuery(format!(
                    "the window {lo}..{hi} holds no frames"
                )));
            }
            match other {
                "series" => {
                    let var = a.var.as_deref().ok_or(Error::InvalidQuery(
                        "--chart series needs --var".to_string(),
                    ))?;
                    let mut pts = Vec::new();
                    for f in &frames {
                        let y = value(f, var, truth)?;
                        let x = match &a.vs {
                            Some(v) => value(f, v, truth)?,
                            None => Some(f.frame_number as f64 / rate),
                        };
                        if let (Some(x), Some(y)) = (x, y) {
                            pts.push((x, y));
                        }
                    }
                    let x_label = a.vs.clone().unwrap_or_else(|| "time (s)".into());
                    charts::write_chart(out, |out| {
                        charts::line_svg(
                            out,
                            &format!("{var} against {x_label}"),
                            &x_label,
                            var,
                            vec![Series {
                                name: var.into(),
                                points: pts,
                            }],
                        )
                    })
                    .map_err(io)?;
                }
                "heatmap" => {
                    let (nx, ny) = (30usize, 20usize);
                    let mut grid = vec![0.0; nx * ny];
                    for f in &frames {
                        let (Some(x), Some(y)) = (
                            value(f, &format!("{}.x", a.object), truth)?,
                            value(f, &format!("{}.y", a.object), truth)?,
                        ) else {
                            continue;
                        };
                        let i = (((x / field.0) + 0.5) * nx as f64).floor();
                        let j = (((y / field.1) + 0.5) * ny as f64).floor();
                        if i >= 0.0 && j >= 0.0 && (i as usize) < nx && (j as usize) < ny {
                            grid[j as usize * nx + i as usize] += 1.0 / rate;
                        }
                    }
                    charts::write_chart(out, |out| {
                        charts::field_svg(
                            out,
                            &format!("Where {} was (time per cell)", a.object),
                            field,
                            Some((&grid, (nx, ny))),
                            &[],
                        )
                    })
                    .map_err(io)?;
                }
                _ => {
                    let mut tracks: Vec<(String, Vec<(f64, f64)>)> = Vec::new();
                    for f in &frames {
                        let list = if truth {
                            &f.truth_robots
                        } else {
                            &f.tracked_robots
                        };
                        for r in list {
                            let name = label_of(
                                if r.team == proto::Team::Away as i32 {
                                    "away"
                                } else {
                                    "home"
                                },
                                r.id,
                            );
                            match tracks.iter_mut().find(|t| t.0 == name) {
                                Some(t) => t.1.push((r.x, r.y)),
                                None => tracks.push((name, vec![(r.x, r.y)])),
                            }
                        }
                    }
                    tracks.sort_by(|a, b| a.0.cmp(&b.0));
                    charts::write_chart(out, |out| {
                        charts::field_svg(out, "Trajectories", field, None, &tracks)
                    })
                    .map_err(io)?;
                }
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::intervals;

    /// Issue 19's D12: misspelt request parameters were ignored; a chart named .gif was
    /// written as SVG.
    #[test]
    fn unknown_parameters_and_chart_names_are_refused() {
        let q = |pairs: &[(&str, &str)]| {
            pairs
                .iter()
                .map(|(a, b)| (a.to_string(), b.to_string()))
                .collect::<std::collections::HashMap<_, _>>()
        };
        let e = super::ChartSpec::from_params(&q(&[("chart", "heatmap"), ("objekt", "ball")]))
            .unwrap_err()
            .to_string();
        assert!(e.contains("unknown parameter 'objekt'"), "{e}");
        let e =
            crate::recording::params_query(std::path::Path::new("x"), &q(&[("smoothin", "none")]))
                .unwrap_err()
                .to_string();
        assert!(e.contains("unknown parameter 'smoothin'"), "{e}");
        let spec = super::ChartSpec::from_params(&q(&[("chart", "heatmap")])).unwrap();
        let frames = [robosoc_log::proto::Frame::default()];
        let e = super::draw(
            &spec,
            std::path::Path::new("x.mcap"),
            &Default::default(),
            &frames,
            std::path::Path::new("/tmp/chart.gif"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("written as .svg or .png, not .gif"), "{e}");
    }

    #[test]
    fn intervals_are_floor_sized_and_the_last_takes_the_leftover() {
        // Spec §2.7: ⌊|W|/4⌋ frames each, the last also takes the leftover frames.
        assert_eq!(intervals(0, 10, 4), vec![(0, 2), (2, 4), (4, 6), (6, 10)]);
        assert_eq!(
            intervals(100, 3700, 4),
            vec![(100, 1000), (1000, 1900), (1900, 2800), (2800, 3700)]
        );
        // A window shorter than the intervals asked for: one frame each.
        assert_eq!(intervals(5, 7, 4), vec![(5, 6), (6, 7)]);
    }
}
