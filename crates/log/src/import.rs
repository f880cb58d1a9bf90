//! Real tracking data into our match log (the thesis: the analysis "could be adapted to the
//! human game"): the FIFA EPTS text format, driven by its XML metadata's data-format
//! specification, and a plain CSV (`frame,object,x,y`). Every statistic and chart then works
//! on human football too. Positions become the log's tracked positions, in metres with the
//! origin at the pitch centre and y up.

use crate::{proto, Error, LogWriter};
use std::collections::HashMap;
use std::path::Path;

/// What one imported object is.
#[derive(Debug, Clone, PartialEq)]
struct Object {
    team: i32,
    id: u32,
}

/// One frame: its number, (team, id, x, y) of every player seen and the ball.
#[derive(Debug, Clone, Default)]
struct ImportFrame {
    number: u64,
    players: Vec<(i32, u32, f64, f64)>,
    ball: Option<(f64, f64)>,
    /// Objects with a row but no position in this frame.
    untracked: Vec<(i32, u32)>,
    untracked_ball: bool,
}

/// What was imported.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ImportSummary {
    /// Frames written.
    pub frames: u64,
    /// Frames the recording skips (gaps in its frame count).
    pub missing_frames: u64,
    /// Rows whose object was not tracked in that frame (empty or NaN coordinates).
    pub untracked_rows: u64,
    /// Players (home, away).
    pub players: (usize, usize),
    /// Frame rate (Hz).
    pub frame_rate: f64,
    /// Pitch length × width (m).
    pub pitch: (f64, f64),
}

/// A node of the EPTS data-format specification.
#[derive(Debug, Clone)]
enum Register {
    /// A value not used here (e.g. the frame count).
    Skip,
    /// A value of a channel (player channel id, or `ball:x` / `ball:y`).
    Channel(String),
    /// Children separated by `sep`.
    Split(String, Vec<Register>),
}

fn parse_register(node: roxmltree::Node) -> Option<Register> {
    match node.tag_name().name() {
        "StringRegister" => Some(match node.attribute("name") {
            Some(name) => Register::Channel(format!("string:{name}")),
            None => Register::Skip,
        }),
        "PlayerChannelRef" => Some(Register::Channel(
            node.attribute("playerChannelId").unwrap_or("").to_string(),
        )),
        "BallChannelRef" => Some(Register::Channel(format!(
            "ball:{}",
            node.attribute("channelId").unwrap_or("")
        ))),
        "SplitRegister" | "DataFormatSpecification" => Some(Register::Split(
            node.attribute("separator").unwrap_or(",").to_string(),
            node.children()
                .filter(|c| c.is_element())
                .filter_map(parse_register)
                .collect(),
        )),
        _ => None,
    }
}

fn apply(reg: &Register, text: &str, out: &mut HashMap<String, f64>) {
    match reg {
        Register::Skip => {}
        Register::Channel(id) => {
            if let Ok(v) = text.trim().parse::<f64>() {
                out.insert(id.clone(), v);
            }
        }
        Register::Split(sep, children) => {
            for (part, child) in text.split(sep.as_str()).zip(children) {
                apply(child, part, out);
            }
        }
    }
}

/// The EPTS metadata we need.
struct Meta {
    rate: f64,
    length: f64,
    width: f64,
    spec: Register,
    /// player channel id → (object, coordinate 'x' or 'y')
    channels: HashMap<String, (Object, char)>,
    players: (usize, usize),
}

fn read_meta(xml: &str) -> Result<Meta, String> {
    let doc = roxmltree::Document::parse(xml).map_err(|e| format!("metadata XML: {e}"))?;
    let find = |name: &str| doc.descendants().find(|n| n.has_tag_name(name));
    let num = |name: &str| -> Result<f64, String> {
        find(name)
            .and_then(|n| n.text())
            .and_then(|t| t.trim().parse::<f64>().ok())
            .ok_or_else(|| format!("metadata has no numeric <{name}>"))
    };
    let rate = num("FrameRate")?;
    let field = find("FieldSize").ok_or("metadata has no <FieldSize>")?;
    let dim = |name: &str| -> Result<f64, String> {
        field
            .children()
            .find(|n| n.has_tag_name(name))
            .and_then(|n| n.text())
            .and_then(|t| t.trim().parse::<f64>().ok())
            .ok_or_else(|| format!("metadata <FieldSize> has no <{name}>"))
    };
    let (length, width) = (dim("Width")?, dim("Height")?);
    if !(rate > 0.0 && length > 0.0 && width > 0.0) {
        return Err("frame rate and pitch size must be positive".into());
    }
    // Teams in order of appearance: the first is home.
    let teams: Vec<String> = doc
        .descendants()
        .filter(|n| n.has_tag_name("Team"))
        .filter_map(|n| n.attribute("id").map(str::to_string))
        .collect();
    let mut per_team: HashMap<String, u32> = HashMap::new();
    let mut player_obj: HashMap<String, Object> = HashMap::new();
    for p in doc.descendants().filter(|n| n.has_tag_name("Player")) {
        let (Some(id), Some(team)) = (p.attribute("id"), p.attribute("teamId")) else {
            continue;
        };
        let t = if teams.first().map(String::as_str) == Some(team) {
            proto::Team::Home as i32
        } else {
            proto::Team::Away as i32
        };
        let k = per_team.entry(team.to_string()).or_insert(0);
        player_obj.insert(id.to_string(), Object { team: t, id: *k });
        *k += 1;
    }
    let mut channels = HashMap::new();
    for c in doc
        .descendants()
        .filter(|n| n.has_tag_name("PlayerChannel"))
    {
        let (Some(id), Some(ch), Some(pl)) = (
            c.attribute("id"),
            c.attribute("channelId"),
            c.attribute("playerId"),
        ) else {
            continue;
        };
        if let (Some(obj), Some(axis @ ('x' | 'y'))) = (player_obj.get(pl), ch.chars().next()) {
            if ch.len() == 1 {
                channels.insert(id.to_string(), (obj.clone(), axis));
            }
        }
    }
    let spec = find("DataFormatSpecification")
        .and_then(parse_register)
        .ok_or("metadata has no <DataFormatSpecification>")?;
    let home = player_obj
        .values()
        .filter(|o| o.team == proto::Team::Home as i32)
        .count();
    Ok(Meta {
        rate,
        length,
        width,
        spec,
        channels,
        players: (home, player_obj.len() - home),
    })
}

fn pitch_metadata(
    rate: f64,
    length: f64,
    width: f64,
    objects: &[(i32, u32)],
    source: &str,
    mass: f64,
) -> proto::Metadata {
    proto::Metadata {
        format_version: crate::FORMAT_VERSION,
        robosoc_version: env!("CARGO_PKG_VERSION").to_string(),
        frame_rate: rate,
        field: Some(proto::FieldGeometry {
            name: "football".into(),
            length,
            width,
            goal_width: 7.32,
            goal_depth: 2.0,
            goal_area_depth: 5.5,
            goal_area_width: 18.32,
            penalty_area_depth: 16.5,
            penalty_area_width: 40.32,
            penalty_mark_distance: 11.0,
            centre_circle_radius: 9.15,
            line_width: 0.12,
            ..Default::default()
        }),
        home_team: "home".into(),
        away_team: "away".into(),
        robots: objects
            .iter()
            .map(|&(team, id)| proto::RobotInfo {
                team,
                id,
                mass,
                size: 0.5,
                inertia: 0.0,
                wheel_base: 0.0,
            })
            .collect(),
        vision: format!("imported: {source}"),
        tracking: "imported".into(),
        ball_radius: 0.11,
        ball_mass: 0.43,
        ..Default::default()
    }
}

fn write(
    out: &Path,
    meta: proto::Metadata,
    frames: &[ImportFrame],
    rate: f64,
) -> Result<(), Error> {
    let mut w = LogWriter::create(out, &meta)?;
    for f in frames {
        let i = f.number;
        let frame = proto::Frame {
            frame_number: i,
            sim_time: i as f64 / rate,
            capture_time: i as f64 / rate,
            tracked_robots: f
                .players
                .iter()
                .map(|&(team, id, x, y)| proto::RobotState {
                    team,
                    id,
                    x,
                    y,
                    visible: true,
                    ..Default::default()
                })
                .collect(),
            tracked_ball: f.ball.map(|(x, y)| proto::BallState {
                x,
                y,
                visible: true,
                ..Default::default()
            }),
            half: 1,
            ..Default::default()
        };
        w.write_frame(&frame)?;
    }
    w.finish()
}

fn objects(frames: &[ImportFrame]) -> Vec<(i32, u32)> {
    let mut v: Vec<(i32, u32)> = frames
        .iter()
        .flat_map(|f| f.players.iter().map(|p| (p.0, p.1)))
        .collect();
    v.sort();
    v.dedup();
    v
}

/// Imports an EPTS recording (`data` text, `meta` XML) into the log `out`; players weigh
/// `mass` kg (work statistics).
pub fn epts(data: &Path, meta: &Path, out: &Path, mass: f64) -> Result<ImportSummary, Error> {
    let xml = std::fs::read_to_string(meta)
        .map_err(|e| Error::Io(format!("cannot read {}", meta.display()), e))?;
    let m = read_meta(&xml).map_err(|e| format!("{}: {e}", meta.display()))?;
    let text = std::fs::read_to_string(data)
        .map_err(|e| Error::Io(format!("cannot read {}", data.display()), e))?;
    // Normalised 0..1 with y downwards → metres, centre origin, y up.
    let to_m = |x: f64, y: f64| ((x - 0.5) * m.length, (0.5 - y) * m.width);
    let mut frames = Vec::new();
    for (ln, line) in text.lines().enumerate() {
        if line.trim().is_empty() {
            continue;
        }
        let mut values = HashMap::new();
        apply(&m.spec, line, &mut values);
        if values.is_empty() {
            return Err(format!(
                "{}:{}: the line does not match the metadata's data format",
                data.display(),
                ln + 1
            )
            .into());
        }
        // The frame count, when the format has one: recordings may skip frames.
        let number = match values.get("string:frameCount") {
            Some(n) if *n >= 0.0 && n.fract() == 0.0 => *n as u64,
            Some(_) => {
                return Err(format!(
                    "{}:{}: the frame count is not a whole number",
                    data.display(),
                    ln + 1
                )
                .into())
            }
            None => frames.len() as u64,
        };
        if frames
            .last()
            .is_some_and(|p: &ImportFrame| p.number >= number)
        {
            return Err(format!(
                "{}:{}: frame {number} does not follow frame {}",
                data.display(),
                ln + 1,
                frames.last().map_or(0, |p: &ImportFrame| p.number)
            )
            .into());
        }
        let mut f = ImportFrame {
            number,
            ..ImportFrame::default()
        };
        let mut coords: HashMap<(i32, u32), (Option<f64>, Option<f64>)> = HashMap::new();
        for (ch, v) in &values {
            if let Some((obj, axis)) = m.channels.get(ch) {
                let e = coords.entry((obj.team, obj.id)).or_default();
                if *axis == 'x' {
                    e.0 = Some(*v);
                } else {
                    e.1 = Some(*v);
                }
            }
        }
        let mut players: Vec<_> = coords
            .into_iter()
            .filter_map(|((t, id), c)| match c {
                (Some(x), Some(y)) if x.is_finite() && y.is_finite() => {
                    let (xm, ym) = to_m(x, y);
                    Some((t, id, xm, ym))
                }
                _ => None,
            })
            .collect();
        players.sort_by_key(|p| (p.0, p.1));
        f.players = players;
        if let (Some(x), Some(y)) = (values.get("ball:x"), values.get("ball:y")) {
            if x.is_finite() && y.is_finite() {
                f.ball = Some(to_m(*x, *y));
            }
        }
        frames.push(f);
    }
    if frames.is_empty() {
        return Err(format!("{}: no frames", data.display()).into());
    }
    let first = frames[0].number;
    for f in &mut frames {
        f.number -= first;
    }
    let objs = objects(&frames);
    let md = pitch_metadata(m.rate, m.length, m.width, &objs, "FIFA EPTS", mass);
    write(out, md, &frames, m.rate)?;
    let span = frames.last().map_or(0, |f| f.number + 1);
    Ok(ImportSummary {
        frames: frames.len() as u64,
        missing_frames: span - frames.len() as u64,
        untracked_rows: 0,
        players: m.players,
        frame_rate: m.rate,
        pitch: (m.length, m.width),
    })
}

/// Imports a plain CSV `frame,object,x,y` (object `ball`, or `home:N` / `away:N`; metres,
/// centre origin) recorded at `rate` Hz on a `length` × `width` m pitch.
pub fn csv(
    data: &Path,
    out: &Path,
    rate: f64,
    pitch: (f64, f64),
    mass: f64,
) -> Result<ImportSummary, Error> {
    if !(rate > 0.0 && pitch.0 > 0.0 && pitch.1 > 0.0) {
        return Err("frame rate and pitch size must be positive".into());
    }
    let text = std::fs::read_to_string(data)
        .map_err(|e| Error::Io(format!("cannot read {}", data.display()), e))?;
    // Frames by number: a recording's gaps stay gaps (an empty frame for every missing number
    // turned a 124 kB sample into a 241.6 MB log of 144 minutes).
    let mut by_number: std::collections::BTreeMap<u64, ImportFrame> = Default::default();
    let mut untracked = 0u64;
    for (ln, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || (ln == 0 && line.starts_with("frame")) {
            continue;
        }
        let at = |what: String| format!("{}:{}: {what}", data.display(), ln + 1);
        let cols: Vec<&str> = line.split(',').map(str::trim).collect();
        let [frame, object, x, y] = cols[..] else {
            return Err(at(format!("expected frame,object,x,y ({} fields)", cols.len())).into());
        };
        let frame: u64 = frame
            .parse()
            .map_err(|_| at(format!("frame: '{frame}' is not a frame number")))?;
        if frame > 10_000_000 {
            return Err(at("frame number too large".into()).into());
        }
        // An empty field (how pandas writes NaN) or nan: the object is not tracked in this
        // frame; the row is counted, not stored as a visible object at NaN.
        let coord = |name: &str, v: &str| -> Result<Option<f64>, String> {
            if v.is_empty() || v.eq_ignore_ascii_case("nan") {
                return Ok(None);
            }
            match v.parse::<f64>() {
                Ok(n) if n.is_finite() => Ok(Some(n)),
                _ => Err(at(format!("{name}: '{v}' is not a number"))),
            }
        };
        let (x, y) = (coord("x", x)?, coord("y", y)?);
        let key = if object == "ball" {
            None
        } else {
            let (team, id) = object
                .split_once(':')
                .ok_or_else(|| at(format!("object: '{object}' is not ball, home:N or away:N")))?;
            let team = match team {
                "home" => proto::Team::Home as i32,
                "away" => proto::Team::Away as i32,
                _ => {
                    return Err(
                        at(format!("object: '{object}' is not ball, home:N or away:N")).into(),
                    )
                }
            };
            let id: u32 = id
                .parse()
                .map_err(|_| at(format!("object: '{object}' has no player number")))?;
            Some((team, id))
        };
        let f = by_number.entry(frame).or_insert_with(|| ImportFrame {
            number: frame,
            ..ImportFrame::default()
        });
        let dup = match key {
            None => f.ball.is_some() || f.untracked_ball,
            Some((t, i)) => {
                f.players.iter().any(|p| (p.0, p.1) == (t, i)) || f.untracked.contains(&(t, i))
            }
        };
        if dup {
            return Err(at(format!("{object} appears twice in frame {frame}")).into());
        }
        match (key, x.zip(y)) {
            (None, Some(p)) => f.ball = Some(p),
            (None, None) => {
                f.untracked_ball = true;
                untracked += 1;
            }
            (Some((t, i)), Some((x, y))) => f.players.push((t, i, x, y)),
            (Some(k), None) => {
                f.untracked.push(k);
                untracked += 1;
            }
        }
    }
    let mut frames: Vec<ImportFrame> = by_number.into_values().collect();
    let missing = match (frames.first(), frames.last()) {
        (Some(a), Some(b)) => b.number - a.number + 1 - frames.len() as u64,
        _ => 0,
    };
    // Numbered from the first, as the EPTS import does.
    let first = frames.first().map_or(0, |f| f.number);
    for f in &mut frames {
        f.number -= first;
    }
    if frames.is_empty() {
        return Err(format!("{}: no rows", data.display()).into());
    }
    let objs = objects(&frames);
    let home = objs
        .iter()
        .filter(|o| o.0 == proto::Team::Home as i32)
        .count();
    let md = pitch_metadata(rate, pitch.0, pitch.1, &objs, "CSV", mass);
    write(out, md, &frames, rate)?;
    Ok(ImportSummary {
        frames: frames.len() as u64,
        missing_frames: missing,
        untracked_rows: untracked,
        players: (home, objs.len() - home),
        frame_rate: rate,
        pitch,
    })
}
