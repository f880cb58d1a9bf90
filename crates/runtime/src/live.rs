//! The match-analysis web app (spec `system.md` §2.4–2.7) on a log or on a match being played:
//! [`WebAnalyst`] answers the web crate's statistics and charts with the same code as `robosoc
//! stats` and `robosoc plot`, and [`run_live`] is the live-control loop — the match paced in
//! real time, frames to the spectators, the controller's commands applied at frame boundaries.

use robosoc_geom::{Side, Vec2, FRAME_DT};
use robosoc_log::{proto, read_log};
use robosoc_web::live::proto::client_message::Command;
use robosoc_web::live::{ControlPort, ControlState, Hub};
use robosoc_web::{Analyst, Params, ReplayData, Shared};
use serde_json::Value;
use std::path::Path;
use std::sync::{Arc, Mutex, RwLock};
use std::time::{Duration, Instant};

use crate::match_loop::Match;
use crate::{Error, Result};
use robosoc_analysis::chart_spec::{chart_svg, ChartSpec};
use robosoc_analysis::recording::{params_query, report, window, Recording};

/// Statistics and charts for the web app, caching the positions of the last source asked for
/// (a live match's cache is renewed as frames arrive).
#[derive(Default)]
pub struct WebAnalyst {
    cache: Mutex<Option<(String, usize, Arc<Recording>)>>,
}

impl WebAnalyst {
    fn recording(
        &self,
        d: &ReplayData,
        source: &str,
        preset: &str,
    ) -> Result<Arc<Recording>, String> {
        let key = format!("{source}/{preset}");
        let mut c = self
            .cache
            .lock()
            .map_err(|_| "statistics cache unavailable")?;
        if let Some((k, n, r)) = c.as_ref() {
            if *k == key && *n == d.frames.len() {
                return Ok(r.clone());
            }
        }
        let span = match (d.frames.first_number(), d.frames.last_number()) {
            (Some(a), Some(b)) => (a, b),
            _ => return Err("the log has no frames".into()),
        };
        let r = Arc::new(
            Recording::build_from(&d.meta, span, d.frames.iter(), source, preset)
                .map_err(|e| e.to_string())?,
        );
        *c = Some((key, d.frames.len(), r.clone()));
        Ok(r)
    }
}

impl Analyst for WebAnalyst {
    fn stats(&self, d: &ReplayData, p: &Params) -> Result<Value, robosoc_web::Error> {
        let args = params_query(Path::new(&d.label), p).map_err(|e| e.to_string())?;
        let rec = self.recording(d, args.source(), args.preset())?;
        let (from, to) = window(&args, d.frame_rate()).map_err(|e| e.to_string())?;
        let r = report(&rec, &args, from, to).map_err(|e| e.to_string())?;
        Ok(serde_json::to_value(&r).map_err(|e| e.to_string())?)
    }

    fn chart(&self, d: &ReplayData, p: &Params) -> Result<String, robosoc_web::Error> {
        let spec = ChartSpec::from_params(p).map_err(|e| e.to_string())?;
        // The charts take a slice: a recorded log's frames are one; a live match's older
        // frames are decoded from disk for the chart and dropped after it.
        let owned;
        let frames = match d.frames.as_slice() {
            Some(f) => f,
            None => {
                owned = d.frames.to_vec();
                &owned[..]
            }
        };
        Ok(chart_svg(&spec, Path::new(&d.label), &d.meta, frames).map_err(|e| e.to_string())?)
    }
}

/// Starts the web app on `addr` for `data` (and the live stream of `hub`) and says where.
pub fn start(
    addr: &str,
    data: Shared,
    hub: Option<Arc<Hub>>,
) -> Result<robosoc_web::RunningServer> {
    let srv = robosoc_web::start(addr, data, Arc::new(WebAnalyst::default()), hub)
        .map_err(|e| Error::io(format!("web server on {addr}"), std::io::Error::other(e)))?;
    eprintln!("serving http://{}/ (Ctrl-C to stop)", srv.addr());
    Ok(srv)
}

/// The controller token: the one given, `ROBOSOC_TOKEN`, or 128 random bits from the
/// operating system.
pub fn controller_token(given: Option<&str>) -> Result<String> {
    if let Some(t) = given
        .map(str::to_string)
        .or_else(|| std::env::var("ROBOSOC_TOKEN").ok())
    {
        if t.len() < 8
            || !t
                .chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
        {
            return Err("the controller token must be at least 8 letters, digits, - or _".into());
        }
        return Ok(t);
    }
    let mut b = [0u8; 16];
    std::fs::File::open("/dev/urandom")
        .and_then(|mut f| std::io::Read::read_exact(&mut f, &mut b))
        .map_err(|e| {
            format!("cannot make a controller token (/dev/urandom: {e}); set ROBOSOC_TOKEN")
        })?;
    Ok(b.iter().map(|x| format!("{x:02x}")).collect())
}

fn side_of(team: i32) -> Result<Side> {
    match proto::Team::try_from(team) {
        Ok(proto::Team::Home) => Ok(Side::Home),
        Ok(proto::Team::Away) => Ok(Side::Away),
        _ => Err("team must be home or away".into()),
    }
}

/// Sets `path` (dotted) in a TOML document to `value` (TOML syntax); with `must_exist` the key
/// must already be there (parameter sets that would otherwise ignore a misspelt name).
pub fn set_toml_path(text: &str, path: &str, value: &str, must_exist: bool) -> Result<String> {
    let mut table: toml::Table =
        toml::from_str(text).map_err(|e| format!("current parameters: {e}"))?;
    // One value, nothing after it: `70\nx = 1` used to be acknowledged as 70 while the log
    // kept the whole string.
    let v = toml::from_str::<toml::Table>(&format!("v = {value}"))
        .ok()
        .filter(|t| t.len() == 1)
        .and_then(|mut t| t.remove("v"))
        .ok_or_else(|| {
            format!("'{value}' is not a value (numbers as 70, words in quotes as \"normal\")")
        })?;
    let parts: Vec<&str> = path.split('.').collect();
    if parts.iter().any(|p| p.is_empty()) {
        return Err(format!("'{path}' is not a parameter name (section.name)").into());
    }
    let mut cur = &mut table;
    for p in &parts[..parts.len() - 1] {
        if !cur.contains_key(*p) {
            if must_exist {
                return Err(format!("unknown parameter '{path}'").into());
            }
            cur.insert(p.to_string(), toml::Value::Table(toml::Table::new()));
        }
        cur = match cur.get_mut(*p) {
            Some(toml::Value::Table(t)) => t,
            _ => return Err(format!("unknown parameter '{path}'").into()),
        };
    }
    let last = parts[parts.len() - 1];
    match cur.get(last) {
        Some(toml::Value::Table(_)) => {
            return Err(format!("'{path}' is a section, not a parameter").into())
        }
        None if must_exist => return Err(format!("unknown parameter '{path}'").into()),
        _ => {}
    }
    cur.insert(last.to_string(), v);
    Ok(toml::to_string(&table).map_err(|e| e.to_string())?)
}

/// Applies one controller command between two frames (spec §2.8: a single step at a frame
/// boundary); the change as logged, or why it was refused.
pub fn apply(m: &mut Match, cmd: &Command, paused: &mut bool) -> Result<proto::ControlChange> {
    let change = |kind: &str, team: i32, name: String, value: String| proto::ControlChange {
        frame: 0,
        kind: kind.into(),
        team,
        name,
        value,
        request_id: 0,
    };
    match cmd {
        Command::SetParam(p) if p.name.starts_with("vision.") => {
            let current = m.vision_thresholds();
            if current.is_empty() {
                return Err(
                    "this match's vision stage has no colour thresholds (use --vision camera)"
                        .into(),
                );
            }
            let next = set_toml_path(&current, &p.name["vision.".len()..], &p.value, true)?;
            m.set_vision_thresholds(&next)?;
            Ok(change("set_param", 0, p.name.clone(), p.value.clone()))
        }
        Command::SetParam(p) => {
            let side = side_of(p.team)?;
            if let Some(rest) = p.name.strip_prefix("motion.") {
                let next = set_toml_path(&m.team_motion(side), rest, &p.value, true)?;
                m.set_team_motion(side, &next)?;
            } else {
                let current = m.team_params(side);
                if current.is_empty() {
                    return Err(format!(
                        "the {side} team's strategy ({}) has no behaviour parameters",
                        m.strategy_name(side)
                    )
                    .into());
                }
                let next = set_toml_path(&current, &p.name, &p.value, false)?;
                m.set_team_params(side, &next)?;
            }
            Ok(change("set_param", p.team, p.name.clone(), p.value.clone()))
        }
        Command::SetStrategy(s) => {
            let side = side_of(s.team)?;
            m.set_strategy(side, &s.name)?;
            Ok(change(
                "set_strategy",
                s.team,
                s.name.clone(),
                String::new(),
            ))
        }
        Command::Pause(_) => {
            *paused = true;
            Ok(change("pause", 0, String::new(), String::new()))
        }
        Command::Resume(_) => {
            *paused = false;
            Ok(change("resume", 0, String::new(), String::new()))
        }
        Command::PlaceBall(b) => {
            let f = m.config().field_geometry()?;
            let ok = |v: f64, lim: f64| v.is_finite() && v.abs() <= lim;
            if !ok(b.x, f.length / 2.0) || !ok(b.y, f.width / 2.0) {
                return Err(format!(
                    "({}, {}) is off the field ({} × {} m, centre origin)",
                    b.x, b.y, f.length, f.width
                )
                .into());
            }
            if !ok(b.vx, 10.0) || !ok(b.vy, 10.0) || b.vx.hypot(b.vy) > 10.0 {
                return Err("ball speed must be at most 10 m/s".into());
            }
            m.simulator()
                .place_ball(Vec2::new(b.x, b.y), Vec2::new(b.vx, b.vy));
            m.reset_tracking();
            Ok(change(
                "place_ball",
                0,
                String::new(),
                format!("{} {} {} {}", b.x, b.y, b.vx, b.vy),
            ))
        }
    }
}

/// The values a controller panel shows for `m`: what a live hub is created with and kept at.
pub fn control_state(m: &Match, paused: bool) -> ControlState {
    ControlState {
        home_params: m.team_params(Side::Home),
        away_params: m.team_params(Side::Away),
        home_strategy: m.strategy_name(Side::Home).into(),
        away_strategy: m.strategy_name(Side::Away).into(),
        home_motion: m.team_motion(Side::Home),
        away_motion: m.team_motion(Side::Away),
        vision_thresholds: m.vision_thresholds(),
        paused,
    }
}

fn publish_state(m: &Match, port: &ControlPort, paused: bool) {
    port.set_state(control_state(m, paused));
}

/// Plays a served match in real time, applying the controller's commands between frames
/// (pause stops the clock; frames resume on their own 60 Hz ticks). Every applied change is
/// acknowledged with the frame from which it takes effect and logged on that frame.
pub fn run_live<E>(
    m: &mut Match,
    port: &mut ControlPort,
    mut sink: impl FnMut(&proto::Frame) -> Result<(), E>,
) -> Result<(), E> {
    let mut paused = false;
    let mut pending: Vec<proto::ControlChange> = Vec::new();
    let (mut t0, mut n0) = (Instant::now(), m.frame());
    // Punctuality of the loop: frames that started more than one period after their tick.
    let (mut late, mut max_late) = (0u64, Duration::ZERO);
    publish_state(m, port, paused);
    while !m.finished() {
        let mut changed = false;
        while let Some(req) = port.try_next() {
            let frame = m.frame();
            let was_paused = paused;
            match apply(m, &req.command, &mut paused) {
                Ok(mut c) => {
                    c.frame = frame;
                    c.request_id = req.request_id;
                    if paused || was_paused {
                        // No frame goes out while paused: tell the clients now.
                        port.notice(frame, vec![c.clone()], paused);
                    }
                    pending.push(c);
                    port.answer(req, Ok(frame));
                    changed = true;
                }
                Err(e) => port.answer(req, Err(e.to_string())),
            }
        }
        if changed {
            publish_state(m, port, paused);
        }
        if paused {
            std::thread::sleep(Duration::from_millis(5));
            (t0, n0) = (Instant::now(), m.frame());
            continue;
        }
        let due = t0 + Duration::from_secs_f64((m.frame() - n0) as f64 * FRAME_DT);
        let now = Instant::now();
        if due > now {
            std::thread::sleep(due - now);
        }
        let behind = Instant::now().saturating_duration_since(due);
        if behind > Duration::from_secs_f64(FRAME_DT) {
            late += 1;
        }
        max_late = max_late.max(behind);
        let mut f = m.step();
        f.changes = std::mem::take(&mut pending);
        sink(&f)?;
    }
    eprintln!(
        "live loop: {late} frames started late (max {:.3} ms after the tick)",
        max_late.as_secs_f64() * 1000.0
    );
    Ok(())
}

/// Runs `robosoc serve LOG`: loads the log and serves it until interrupted.
pub fn serve_log(log: &Path, addr: &str) -> Result<()> {
    let contents =
        read_log(log).map_err(|e| Error::Log(format!("cannot open log {}: {e}", log.display())))?;
    if contents.frames.is_empty() {
        return Err(Error::Log(format!(
            "{}: the log has no frames",
            log.display()
        )));
    }
    let label = log.display().to_string();
    let meta = contents.metadata.clone().unwrap_or_default();
    let data = Arc::new(RwLock::new(ReplayData::recorded(
        &label,
        meta,
        contents.frames,
    )));
    start(addr, data, None)?
        .wait()
        .map_err(|e| Error::io("web server", std::io::Error::other(e)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 19's D12: `70` followed by more TOML was acknowledged as 70; one value only now.
    #[test]
    fn a_parameter_value_is_one_value() {
        let text = "[roles]\nattack_line_pct = 60\n";
        let next = set_toml_path(text, "roles.attack_line_pct", "70", true).unwrap();
        assert!(next.contains("attack_line_pct = 70"), "{next}");
        let e = set_toml_path(text, "roles.attack_line_pct", "70\nhack = 1", true)
            .unwrap_err()
            .to_string();
        assert!(e.contains("is not a value"), "{e}");
    }
}
