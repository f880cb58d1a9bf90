//! Frames as the replay and the raw-data viewer draw them (spec §2.4, §2.5): each object's
//! pose in metres and in image pixels, its velocity, validity and behaviour state.

use robosoc_geom::{PinholeCamera, Vec2};
use robosoc_log::proto;
use serde_json::{json, Value};

use crate::data::{team_name, Params, ReplayData};

/// The most frames one `/api/frames` request returns.
pub const MAX_FRAMES_PER_REQUEST: u64 = 3600;

/// How far back an invalid object's last valid pose is looked for (frames).
const CARRY_LOOKBACK: usize = 600;

/// One object's pose in one frame.
#[derive(Clone, Copy, Default)]
struct Pose {
    x: f64,
    y: f64,
    theta: Option<f64>,
    vx: Option<f64>,
    vy: Option<f64>,
    omega: Option<f64>,
    px: Option<[f64; 2]>,
    health: i32,
}

type Key = (i32, u32);
const BALL: Key = (-1, 0);

fn poses(f: &proto::Frame, source: &str, cam: Option<&PinholeCamera>) -> Vec<(Key, Pose)> {
    let project = |x: f64, y: f64| cam.map(|c| c.project(Vec2::new(x, y), 0.0));
    let mut out = Vec::new();
    match source {
        "detections" => {
            let Some(d) = &f.detection else { return out };
            for (team, list) in [
                (proto::Team::Home as i32, &d.robots_blue),
                (proto::Team::Away as i32, &d.robots_yellow),
            ] {
                for r in list {
                    let Some(id) = r.robot_id else { continue };
                    out.push((
                        (team, id),
                        Pose {
                            x: r.x,
                            y: r.y,
                            theta: r.orientation,
                            px: Some([r.pixel_x as f64, r.pixel_y as f64]),
                            ..Pose::default()
                        },
                    ));
                }
            }
            if let Some(b) = d
                .balls
                .iter()
                .max_by(|a, b| a.confidence.total_cmp(&b.confidence))
            {
                out.push((
                    BALL,
                    Pose {
                        x: b.x,
                        y: b.y,
                        px: Some([b.pixel_x as f64, b.pixel_y as f64]),
                        ..Pose::default()
                    },
                ));
            }
        }
        _ => {
            let truth = source == "truth";
            let (robots, ball) = if truth {
                (&f.truth_robots, f.truth_ball.as_ref())
            } else {
                (&f.tracked_robots, f.tracked_ball.as_ref())
            };
            for r in robots.iter().filter(|r| truth || r.visible) {
                out.push((
                    (r.team, r.id),
                    Pose {
                        x: r.x,
                        y: r.y,
                        theta: Some(r.theta),
                        vx: Some(r.vx),
                        vy: Some(r.vy),
                        omega: Some(r.omega),
                        px: project(r.x, r.y),
                        health: r.health,
                    },
                ));
            }
            if let Some(b) = ball.filter(|b| truth || b.visible) {
                out.push((
                    BALL,
                    Pose {
                        x: b.x,
                        y: b.y,
                        vx: Some(b.vx),
                        vy: Some(b.vy),
                        px: project(b.x, b.y),
                        health: b.health,
                        ..Pose::default()
                    },
                ));
            }
        }
    }
    out
}

fn camera(m: &proto::Metadata) -> Option<PinholeCamera> {
    m.camera
        .as_ref()
        .filter(|c| c.width > 0 && c.focal_px > 0.0 && c.height_m > 0.0)
        .map(robosoc_log::record::pinhole)
}

fn parse_u64(q: &Params, name: &str) -> Result<Option<u64>, crate::data::Error> {
    q.get(name)
        .map(|s| {
            s.parse::<u64>().map_err(|_| {
                crate::data::Error::BadRequest(format!("{name}: '{s}' is not a frame number"))
            })
        })
        .transpose()
}

fn health_name(h: i32) -> &'static str {
    match proto::TrackHealth::try_from(h) {
        Ok(proto::TrackHealth::Tentative) => "tentative",
        Ok(proto::TrackHealth::Tracking) => "tracking",
        Ok(proto::TrackHealth::Coasting) => "coasting",
        Ok(proto::TrackHealth::Lost) => "lost",
        _ => "",
    }
}

/// What `/api/frames` answers: frames `from..to` (frame numbers, `to` exclusive, at most
/// [`MAX_FRAMES_PER_REQUEST`]) with every known object's pose from `source`. An object
/// without a valid pose in a frame is reported `valid: false` at its last valid pose.
pub fn view_frames(d: &ReplayData, q: &Params) -> Result<Value, crate::data::Error> {
    let mut unknown: Vec<&String> = q
        .keys()
        .filter(|k| !["source", "from", "to"].contains(&k.as_str()))
        .collect();
    unknown.sort();
    if let Some(k) = unknown.first() {
        return Err(format!("unknown parameter '{k}' (known: source, from, to)").into());
    }
    let source = q.get("source").map_or("tracked", |s| s.as_str());
    if !matches!(source, "tracked" | "detections" | "truth") {
        return Err(format!("source: '{source}' is not one of tracked, detections, truth").into());
    }
    let first = d.frames.first_number().unwrap_or(0);
    let from = parse_u64(q, "from")?.unwrap_or(first);
    let to = parse_u64(q, "to")?.unwrap_or(from.saturating_add(300));
    if to <= from {
        return Err(format!("the range {from}..{to} is empty").into());
    }
    if to - from > MAX_FRAMES_PER_REQUEST {
        return Err(format!(
            "at most {MAX_FRAMES_PER_REQUEST} frames per request (asked {from}..{to})"
        )
        .into());
    }
    let cam = camera(&d.meta);
    let (i0, i1) = (d.frames.index_of(from), d.frames.index_of(to));
    // Objects: the metadata's robots, then any other seen, then the ball.
    let mut keys: Vec<Key> = d.meta.robots.iter().map(|r| (r.team, r.id)).collect();
    keys.push(BALL);
    let mut last: Vec<Option<Pose>> = Vec::new();
    let find = |keys: &mut Vec<Key>, last: &mut Vec<Option<Pose>>, k: Key| -> usize {
        match keys.iter().position(|x| *x == k) {
            Some(i) => i,
            None => {
                keys.push(k);
                last.push(None);
                keys.len() - 1
            }
        }
    };
    last.resize(keys.len(), None);
    // Seed each object's last valid pose from the frames just before the window.
    for f in d.frames.range(i0.saturating_sub(CARRY_LOOKBACK)..i0) {
        for (k, p) in poses(&f, source, cam.as_ref()) {
            let i = find(&mut keys, &mut last, k);
            last[i] = Some(p);
        }
    }
    let mut out = Vec::with_capacity(i1 - i0);
    for f in d.frames.range(i0..i1) {
        let now = poses(&f, source, cam.as_ref());
        for (k, _) in &now {
            find(&mut keys, &mut last, *k);
        }
        let mut objects = Vec::with_capacity(keys.len());
        for (i, k) in keys.iter().enumerate() {
            let cur = now.iter().find(|(kk, _)| kk == k).map(|(_, p)| *p);
            let valid = cur.is_some();
            if let Some(p) = cur {
                last[i] = Some(p);
            }
            let Some(p) = cur.or(last[i]) else { continue };
            let (kind, team, id) = if *k == BALL {
                ("ball".to_string(), "", 0)
            } else {
                (format!("{}:{}", team_name(k.0), k.1), team_name(k.0), k.1)
            };
            let cmd = (*k != BALL)
                .then(|| f.commands.iter().find(|c| c.team == k.0 && c.id == k.1))
                .flatten();
            objects.push(json!({
                "key": kind, "team": team, "id": id, "valid": valid,
                "x": p.x, "y": p.y, "theta": p.theta, "vx": p.vx, "vy": p.vy, "omega": p.omega,
                "px": p.px.map(|v| v[0]), "py": p.px.map(|v| v[1]),
                "health": health_name(p.health),
                "state": cmd.map(|c| c.state_path.as_str()),
                "intent": cmd.map(|c| c.intent.as_str()),
            }));
        }
        out.push(json!({
            "n": f.frame_number,
            "t": f.sim_time,
            "parity": f.parity,
            "half": f.half,
            "score": [f.score_home, f.score_away],
            "events": f.events.iter().map(|e| json!({"kind": e.kind, "team": team_name(e.team), "description": e.description})).collect::<Vec<_>>(),
            "objects": objects,
        }));
    }
    Ok(json!({ "from": from, "to": to, "source": source, "frames": out }))
}

/// What `/api/meta` answers.
pub fn meta_json(d: &ReplayData) -> Value {
    let m = &d.meta;
    let field = m.field.clone().unwrap_or_default();
    let (first, last) = match (d.frames.first_number(), d.frames.last_number()) {
        (Some(a), Some(b)) => (a, b),
        _ => (0, 0),
    };
    let has = d.frames.sources();
    let mut sources = Vec::new();
    if has.tracked {
        sources.push("tracked");
    }
    if has.detections {
        sources.push("detections");
    }
    if has.truth {
        sources.push("truth");
    }
    let events: Vec<Value> = d
        .frames
        .events()
        .iter()
        .map(|(n, e)| {
            json!({
                "frame": n, "kind": e.kind, "team": team_name(e.team),
                "score": [e.score_home, e.score_away], "description": e.description,
            })
        })
        .collect();
    let last_frame = d.frames.last();
    json!({
        "label": d.label,
        "live": d.live,
        "finished": d.finished,
        "frame_rate": d.frame_rate(),
        "first": first,
        "last": last,
        "count": d.frames.len(),
        "runs": d.frames.runs(),
        "sources": sources,
        "home_team": m.home_team,
        "away_team": m.away_team,
        "home_colour": if m.home_colour.is_empty() { "blue" } else { m.home_colour.as_str() },
        "away_colour": if m.away_colour.is_empty() { "yellow" } else { m.away_colour.as_str() },
        "ball_radius": if m.ball_radius > 0.0 { m.ball_radius } else { 0.02135 },
        "field": {
            "name": field.name, "length": field.length, "width": field.width,
            "goal_width": field.goal_width, "goal_depth": field.goal_depth,
            "corner": field.corner, "goal_area_depth": field.goal_area_depth,
            "goal_area_width": field.goal_area_width, "penalty_area_depth": field.penalty_area_depth,
            "penalty_area_width": field.penalty_area_width,
            "penalty_mark_distance": field.penalty_mark_distance,
            "centre_circle_radius": field.centre_circle_radius, "line_width": field.line_width,
        },
        "camera": m.camera.as_ref().map(|c| json!({
            "width": c.width, "height": c.height, "focal_px": c.focal_px, "cx": c.cx,
            "cy": c.cy, "height_m": c.height_m, "k1": c.k1,
        })),
        "robots": m.robots.iter().map(|r| json!({
            "team": team_name(r.team), "id": r.id,
            "size": if r.size > 0.0 { r.size } else { 0.075 }, "mass": r.mass,
        })).collect::<Vec<_>>(),
        "score": last_frame.map(|f| [f.score_home, f.score_away]),
        "events": events,
        "seed": m.seed,
        "version": m.robosoc_version,
    })
}
