//! `robosoc sim calibrate`: fits a robot profile's motor and ball figures to time series
//! recorded from the league's simulator (FIRASim; `shared/data/firasim`), then replays every
//! recorded command sequence in our simulator with the fitted profile and reports, per
//! experiment, the error of speed, turn rate and position against the recording.
//!
//! A trace is FIRASim's `Environment` per 16 ms step with the wheel command sent after it
//! (rad/s). The fit reads each figure from the experiments that isolate it: the straight steps
//! give the paired acceleration and the braking, the turns on the spot the opposed
//! acceleration and the spin track, the arcs the track, the one-wheel runs the single-wheel
//! acceleration, the latency from the first command to the first change, the free rolls the
//! ball's first-step loss and its rolling deceleration, the wall shots its restitution (and,
//! by replaying, its wall friction).

use std::path::{Path, PathBuf};

use robosoc_geom::{FieldPreset, Pose, RobotId, Side, Vec2, WheelSpeeds};
use robosoc_sim::{RampMotor, RobotProfile, Simulator};
use serde::Serialize;

use crate::{Error, Result};

/// FIRASim's step (s): one Environment per 16 ms of simulated time.
pub const FIRASIM_STEP: f64 = 0.016;

/// Targets of the calibration (issue: FIRASim-calibrated plant).
pub mod targets {
    /// Largest RMS error of the forward speed, as a share of the commanded rim speed.
    pub const SPEED: f64 = 0.10;
    /// Largest RMS error of the turn rate, as a share of the recorded top turn rate.
    pub const TURN: f64 = 0.10;
    /// Largest position error at the end of a run (m).
    pub const POSITION: f64 = 0.03;
    /// Largest relative error of the ball's deceleration and restitution.
    pub const BALL: f64 = 0.10;
}

/// One recorded step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Row {
    /// Simulated time since the first row (s).
    pub t: f64,
    /// Robot pose.
    pub pose: Pose,
    /// Robot velocity (field frame, m/s).
    pub vel: Vec2,
    /// Robot turn rate (rad/s).
    pub omega: f64,
    /// Ball centre.
    pub ball: Vec2,
    /// Ball velocity.
    pub ball_vel: Vec2,
    /// Wheel command sent after this step (rad/s): left, right.
    pub wheels: (f64, f64),
}

impl Row {
    /// Forward speed along the heading (m/s).
    pub fn speed(&self) -> f64 {
        self.vel.dot(Vec2::from_angle(self.pose.theta))
    }
}

/// One recorded experiment.
#[derive(Debug, Clone)]
pub struct Trace {
    /// File stem (`a_step_20`, …).
    pub name: String,
    /// Its steps.
    pub rows: Vec<Row>,
}

impl Trace {
    /// Parses one CSV in the recorder's format (header names the columns; see the data
    /// README). Errors name the file, the line and the column.
    pub fn parse(name: &str, text: &str) -> Result<Trace> {
        let mut lines = text.lines().enumerate();
        let header: Vec<&str> = match lines.next() {
            Some((_, h)) => h.split(',').map(str::trim).collect(),
            None => return Err(Error::Invalid(format!("{name}: empty file"))),
        };
        let col = |c: &str| -> Result<usize> {
            header
                .iter()
                .position(|h| *h == c)
                .ok_or_else(|| Error::Invalid(format!("{name}: no column '{c}' in the header")))
        };
        let names = [
            "t_ms",
            "x",
            "y",
            "theta",
            "vx",
            "vy",
            "vtheta",
            "ball_x",
            "ball_y",
            "ball_vx",
            "ball_vy",
            "wheel_left",
            "wheel_right",
        ];
        let idx: Vec<usize> = names.iter().map(|c| col(c)).collect::<Result<_>>()?;
        let mut rows = Vec::new();
        for (n, line) in lines {
            if line.trim().is_empty() {
                continue;
            }
            let cells: Vec<&str> = line.split(',').map(str::trim).collect();
            let mut v = [0.0; 13];
            for (k, &i) in idx.iter().enumerate() {
                let cell = cells.get(i).ok_or_else(|| {
                    Error::Invalid(format!("{name}:{}: missing column '{}'", n + 1, names[k]))
                })?;
                v[k] = cell
                    .parse::<f64>()
                    .ok()
                    .filter(|x| x.is_finite())
                    .ok_or_else(|| {
                        Error::Invalid(format!(
                            "{name}:{}: '{}' is not a number in column '{}'",
                            n + 1,
                            cell,
                            names[k]
                        ))
                    })?;
            }
            rows.push(Row {
                t: v[0] / 1000.0,
                pose: Pose::new(v[1], v[2], v[3]),
                vel: Vec2::new(v[4], v[5]),
                omega: v[6],
                ball: Vec2::new(v[7], v[8]),
                ball_vel: Vec2::new(v[9], v[10]),
                wheels: (v[11], v[12]),
            });
        }
        if rows.len() < 10 {
            return Err(Error::Invalid(format!(
                "{name}: {} rows, too short to be an experiment",
                rows.len()
            )));
        }
        Ok(Trace {
            name: name.to_string(),
            rows,
        })
    }

    fn commanded(&self) -> bool {
        self.rows
            .iter()
            .any(|r| r.wheels.0 != 0.0 || r.wheels.1 != 0.0)
    }

    /// Index of the first row after which a non-zero command was sent.
    fn first_command(&self) -> Option<usize> {
        self.rows
            .iter()
            .position(|r| r.wheels.0 != 0.0 || r.wheels.1 != 0.0)
    }

    /// Index of the last row with a non-zero command.
    fn last_command(&self) -> Option<usize> {
        self.rows
            .iter()
            .rposition(|r| r.wheels.0 != 0.0 || r.wheels.1 != 0.0)
    }

    /// The steady command of the run (rad/s).
    fn command(&self) -> (f64, f64) {
        self.first_command()
            .map(|i| self.rows[i].wheels)
            .unwrap_or((0.0, 0.0))
    }

    /// Mean of `f` over the last `n` commanded rows (the steady state).
    fn steady(&self, n: usize, f: impl Fn(&Row) -> f64) -> f64 {
        let end = self.last_command().unwrap_or(self.rows.len() - 1);
        let start = end.saturating_sub(n);
        let s: f64 = self.rows[start..=end].iter().map(&f).sum();
        s / (end - start + 1) as f64
    }

    /// Row index at which the ball was given a velocity by a replacement (at rest before,
    /// moving after, no robot touching it).
    fn ball_kick(&self) -> Option<usize> {
        (1..self.rows.len()).find(|&i| {
            let (a, b) = (&self.rows[i - 1], &self.rows[i]);
            a.ball_vel.norm() < 1e-6
                && b.ball_vel.norm() > 0.05
                && (b.ball - b.pose.position()).norm() > 0.1
        })
    }
}

/// Reads every `*.csv` in `dir`, by name.
pub fn load_traces(dir: &Path) -> Result<Vec<Trace>> {
    let entries = std::fs::read_dir(dir)
        .map_err(|e| Error::Failed(format!("cannot read traces in {}: {e}", dir.display())))?;
    let mut paths: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "csv"))
        .collect();
    paths.sort();
    if paths.is_empty() {
        return Err(Error::Invalid(format!(
            "no .csv traces in {} (expected FIRASim recordings such as a_step_20.csv)",
            dir.display()
        )));
    }
    paths
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p)
                .map_err(|e| Error::Failed(format!("cannot read {}: {e}", p.display())))?;
            let name = p.file_stem().unwrap_or_default().to_string_lossy();
            Trace::parse(&name, &text)
        })
        .collect()
}

fn mean(v: &[f64]) -> Option<f64> {
    (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
}

/// One fitted figure and where it came from.
#[derive(Debug, Clone, Serialize)]
pub struct Fitted {
    /// Profile field (`robot.ramp.paired`, …).
    pub parameter: String,
    /// Fitted value.
    pub value: f64,
    /// The experiments it was read from.
    pub from: String,
}

/// Per-step changes of `f` in the rows where `f` lies between `lo` and `hi` of its range and
/// moves the way `sign` says, over `range`.
fn ramp_slope(
    rows: &[Row],
    range: std::ops::Range<usize>,
    f: impl Fn(&Row) -> f64,
    lo: f64,
    hi: f64,
) -> Vec<f64> {
    let mut out = Vec::new();
    for i in range.start.max(1)..range.end.min(rows.len()) {
        let (a, b) = (f(&rows[i - 1]), f(&rows[i]));
        let dt = rows[i].t - rows[i - 1].t;
        if dt <= 0.0 {
            continue;
        }
        if a.abs() >= lo && b.abs() <= hi && (b - a).abs() > 1e-9 && a.signum() == b.signum() {
            out.push((b - a).abs() / dt);
        }
    }
    out
}

/// Fits the motor and ball figures of `base` to `traces`; figures with no experiment to read
/// them from keep `base`'s value. Returns the fitted profile (named `name`) and what was fitted.
pub fn fit(traces: &[Trace], base: &RobotProfile, name: &str) -> (RobotProfile, Vec<Fitted>) {
    let mut p = base.clone();
    p.name = name.to_string();
    let r = p.robot.wheel_radius;
    let mut fitted = Vec::new();
    let mut note = |parameter: &str, value: f64, from: &[&str]| {
        fitted.push(Fitted {
            parameter: parameter.into(),
            value,
            from: from.join(" "),
        });
        value
    };
    let kind = |prefix: &str| -> Vec<&Trace> {
        traces
            .iter()
            .filter(|t| t.name.starts_with(prefix) && t.commanded())
            .collect()
    };
    let names = |ts: &[&Trace]| -> Vec<String> { ts.iter().map(|t| t.name.clone()).collect() };

    // Latency: the command sent after row k first shows in row k + 1 + delay.
    let mut delays = Vec::new();
    for t in traces.iter().filter(|t| t.commanded()) {
        if let Some(k) = t.first_command() {
            if let Some(j) = (k + 1..t.rows.len())
                .find(|&j| t.rows[j].speed().abs() > 1e-4 || t.rows[j].omega.abs() > 1e-3)
            {
                delays.push((j - k - 1) as f64);
            }
        }
    }
    let mut ramp = p.robot.ramp.clone().unwrap_or(RampMotor {
        paired: 1.0,
        single: 1.0,
        opposed: 1.0,
        brake: 1.0,
    });
    if let Some(d) = mean(&delays) {
        p.robot.command_delay_steps = d.round().max(0.0) as u32;
        note("robot.command_delay_steps", d.round(), &["all robot runs"]);
    }

    // Straight steps: the ramp up (paired) and the stop (brake).
    let steps = kind("a_step");
    let (mut paired, mut brake) = (Vec::new(), Vec::new());
    for t in &steps {
        let top = t.steady(30, Row::speed).abs();
        let (k, e) = (t.first_command().unwrap(), t.last_command().unwrap());
        paired.extend(ramp_slope(&t.rows, k..e, Row::speed, 0.1 * top, 0.9 * top));
        let stop: Vec<f64> = ramp_slope(&t.rows, e..t.rows.len(), Row::speed, 0.2 * top, top);
        brake.extend(stop);
    }
    if let Some(a) = mean(&paired) {
        ramp.paired = note("robot.ramp.paired", a, &[&names(&steps).join(" ")]);
    }
    if let Some(b) = mean(&brake) {
        ramp.brake = note("robot.ramp.brake", b, &[&names(&steps).join(" ")]);
    }

    // Turns on the spot: the track they pivot on, then the opposed acceleration.
    let spins = kind("b_spin");
    let tracks: Vec<f64> = spins
        .iter()
        .filter_map(|t| {
            let (wl, wr) = t.command();
            let rate = t.steady(30, |r| r.omega);
            (rate.abs() > 0.1).then(|| r * (wr - wl).abs() / rate.abs())
        })
        .collect();
    if let Some(s) = mean(&tracks) {
        p.robot.spin_track = Some(note("robot.spin_track", s, &[&names(&spins).join(" ")]));
    }
    let spin_track = p.robot.spin_track.unwrap_or(p.robot.wheel_base);
    let mut opposed = Vec::new();
    for t in &spins {
        let top = t.steady(30, |r| r.omega).abs();
        let (k, e) = (t.first_command().unwrap(), t.last_command().unwrap());
        let s = ramp_slope(&t.rows, k..e, |r| r.omega, 0.1 * top, 0.9 * top);
        opposed.extend(s.iter().map(|w| w * spin_track / 2.0));
    }
    if let Some(a) = mean(&opposed) {
        ramp.opposed = note("robot.ramp.opposed", a, &[&names(&spins).join(" ")]);
    }

    // Arcs: the track of a rolling turn.
    let arcs = kind("c_arc");
    let arc_tracks: Vec<f64> = arcs
        .iter()
        .filter_map(|t| {
            let (wl, wr) = t.command();
            let rate = t.steady(30, |r| r.omega);
            (rate.abs() > 0.1).then(|| r * (wr - wl).abs() / rate.abs())
        })
        .collect();
    if let Some(b) = mean(&arc_tracks) {
        p.robot.wheel_base = note("robot.wheel_base", b, &[&names(&arcs).join(" ")]);
    }

    // One wheel only: that wheel's acceleration while its partner holds, read from the turn
    // rate (the moving wheel's rim speed is the turn rate times the track).
    let singles = kind("d_");
    let mut single = Vec::new();
    for t in &singles {
        let top = t.steady(20, |r| r.omega).abs();
        let (k, e) = (t.first_command().unwrap(), t.last_command().unwrap());
        let s = ramp_slope(&t.rows, k..e, |r| r.omega, 0.1 * top, 0.9 * top);
        single.extend(s.iter().map(|w| w * p.robot.wheel_base));
    }
    if let Some(a) = mean(&single) {
        ramp.single = note("robot.ramp.single", a, &[&names(&singles).join(" ")]);
    }
    p.robot.ramp = Some(ramp);
    p.robot.motor_time_constant = 0.0;

    // The ball rolling free: the first step's loss, then a constant deceleration.
    let rolls: Vec<&Trace> = traces
        .iter()
        .filter(|t| t.name.starts_with("e_ball_roll"))
        .collect();
    let (mut keep, mut decel, mut stops) = (Vec::new(), Vec::new(), Vec::new());
    for t in &rolls {
        let Some(k) = t.ball_kick() else { continue };
        if k + 1 < t.rows.len() {
            keep.push(t.rows[k + 1].ball_vel.norm() / t.rows[k].ball_vel.norm());
        }
        let v: Vec<f64> = t.rows.iter().map(|r| r.ball_vel.norm()).collect();
        // Deceleration: from the second rolling step until 0.05 m/s, end to end.
        if let Some(end) = (k + 2..v.len())
            .find(|&j| v[j] < 0.05)
            .or(Some(v.len() - 1))
        {
            let a = k + 2;
            if end > a + 10 {
                decel.push((v[a] - v[end]) / (t.rows[end].t - t.rows[a].t));
            }
        }
        if let Some(z) = (k + 1..v.len()).find(|&j| v[j] == 0.0) {
            stops.push(v[z - 1]);
        }
    }
    let roll_names = names(&rolls).join(" ");
    if let Some(k) = mean(&keep) {
        p.ball.placed_retention = note("ball.placed_retention", k, &[&roll_names]);
    }
    if let Some(d) = mean(&decel) {
        p.ball.rolling_deceleration = note("ball.rolling_deceleration", d, &[&roll_names]);
    }
    if let Some(s) = stops.iter().cloned().reduce(f64::min) {
        // The last speed before a stop is just above the threshold: round down to a cm/s.
        p.ball.stop_speed = note(
            "ball.stop_speed",
            (s * 100.0).floor() / 100.0,
            &[&roll_names],
        );
    }

    // The wall shots: restitution as the settled normal speed over the incoming one.
    let walls: Vec<&Trace> = traces
        .iter()
        .filter(|t| t.name.starts_with("e_ball_wall"))
        .collect();
    let rest: Vec<f64> = walls
        .iter()
        .filter_map(|t| bounce(&t.rows))
        .map(|b| b.0)
        .collect();
    if let Some(e) = mean(&rest) {
        p.ball.wall_restitution = note("ball.wall_restitution", e, &[&names(&walls).join(" ")]);
    }
    // Wall friction: the tangential loss at 45° depends on it through the contact solver, so
    // it is found by replaying the oblique shot over a grid of values.
    if let Some(diag) = walls.iter().find(|t| t.name.contains("diag")) {
        if let Some((_, tangential)) = bounce(&diag.rows) {
            let mut best = (f64::INFINITY, p.ball.wall_friction);
            for i in 0..=40 {
                let f = i as f64 * 0.025;
                let mut q = p.clone();
                q.ball.wall_friction = f;
                let ours = replay_rows(diag, &q);
                if let Some((_, t)) = bounce(&ours) {
                    let err = (t - tangential).abs();
                    if err < best.0 {
                        best = (err, f);
                    }
                }
            }
            p.ball.wall_friction = note("ball.wall_friction", best.1, &[&diag.name]);
        }
    }
    (p, fitted)
}

/// A wall bounce in a series: (settled normal speed ÷ incoming, settled tangential ÷
/// incoming), the settled values four steps after the normal velocity reverses. The wall's
/// normal is the axis whose velocity reverses.
fn bounce(rows: &[Row]) -> Option<(f64, f64)> {
    for i in 1..rows.len().saturating_sub(5) {
        let (a, b) = (rows[i - 1].ball_vel, rows[i].ball_vel);
        let axis = if a.y * b.y < 0.0 && a.y.abs() > 0.05 {
            1
        } else if a.x * b.x < 0.0 && a.x.abs() > 0.05 {
            0
        } else {
            continue;
        };
        let s = rows[i + 4].ball_vel;
        let (n_in, t_in, n_out, t_out) = if axis == 1 {
            (a.y, a.x, s.y, s.x)
        } else {
            (a.x, a.y, s.x, s.y)
        };
        let tangential = if t_in.abs() > 0.05 {
            t_out.abs() / t_in.abs()
        } else {
            f64::NAN
        };
        return Some((n_out.abs() / n_in.abs(), tangential));
    }
    None
}

/// Our simulator's run of a trace's commands (and ball replacements) with `profile`, as rows
/// aligned with the recording's.
pub fn replay_rows(trace: &Trace, profile: &RobotProfile) -> Vec<Row> {
    let id = RobotId::new(Side::Home, 0);
    let field = FieldPreset::Vsss3v3.geometry();
    let mut sim = Simulator::with_step(field, profile.physics(8), &[id], FIRASIM_STEP);
    let first = &trace.rows[0];
    sim.place_robot(id, first.pose);
    sim.place_ball(first.ball, Vec2::ZERO);
    let kick = trace.ball_kick();
    let r = profile.robot.wheel_radius;
    let mut out = Vec::with_capacity(trace.rows.len());
    for (i, rec) in trace.rows.iter().enumerate() {
        if i > 0 {
            sim.step();
        }
        if Some(i) == kick {
            // The recorder's replacement: the ball at this step's state, without spin.
            sim.place_ball(rec.ball, rec.ball_vel);
        }
        let Some(s) = sim.robot_state(id) else { break };
        let b = sim.ball_state();
        out.push(Row {
            t: rec.t,
            pose: s.pose,
            vel: s.vel,
            omega: s.omega,
            ball: b.pos,
            ball_vel: b.vel,
            wheels: rec.wheels,
        });
        sim.set_command(id, WheelSpeeds::new(rec.wheels.0 * r, rec.wheels.1 * r));
    }
    out
}

/// How closely our simulator reproduces one recorded experiment.
#[derive(Debug, Clone, Serialize)]
pub struct ExperimentError {
    /// The trace.
    pub name: String,
    /// RMS error of the forward speed over the run (m/s); `None` for ball-only runs.
    pub speed_rms: Option<f64>,
    /// The same as a share of the commanded rim speed.
    pub speed_rms_share: Option<f64>,
    /// RMS error of the turn rate (rad/s).
    pub turn_rms: Option<f64>,
    /// The same as a share of the recorded top turn rate (`None` for straight runs).
    pub turn_rms_share: Option<f64>,
    /// Robot position error at the end of the run (m).
    pub position_error: Option<f64>,
    /// Ball deceleration, recorded and ours (m/s²), for free rolls.
    pub ball_deceleration: Option<(f64, f64)>,
    /// Ball restitution (settled normal speed ratio), recorded and ours, for wall shots.
    pub ball_restitution: Option<(f64, f64)>,
    /// Ball position error at the end (m), for runs where the ball moves.
    pub ball_position_error: Option<f64>,
    /// Whether every figure is within its target.
    pub within_targets: bool,
}

fn roll_deceleration(rows: &[Row], from: usize) -> Option<f64> {
    let v: Vec<f64> = rows.iter().map(|r| r.ball_vel.norm()).collect();
    let a = from + 2;
    let end = (a..v.len()).find(|&j| v[j] < 0.05).unwrap_or(v.len() - 1);
    (end > a + 10).then(|| (v[a] - v[end]) / (rows[end].t - rows[a].t))
}

fn rms(v: impl Iterator<Item = f64>) -> f64 {
    let (mut s, mut n) = (0.0, 0usize);
    for x in v {
        s += x * x;
        n += 1;
    }
    if n == 0 {
        0.0
    } else {
        (s / n as f64).sqrt()
    }
}

/// Replays one trace and measures our simulator against it.
pub fn compare(trace: &Trace, profile: &RobotProfile) -> ExperimentError {
    let ours = replay_rows(trace, profile);
    let rec = &trace.rows;
    let r = profile.robot.wheel_radius;
    let mut e = ExperimentError {
        name: trace.name.clone(),
        speed_rms: None,
        speed_rms_share: None,
        turn_rms: None,
        turn_rms_share: None,
        position_error: None,
        ball_deceleration: None,
        ball_restitution: None,
        ball_position_error: None,
        within_targets: true,
    };
    let last = rec.len() - 1;
    if let Some(k) = trace.first_command() {
        let (wl, wr) = trace.command();
        let rim = r * wl.abs().max(wr.abs());
        let speed = rms((k..rec.len()).map(|i| ours[i].speed() - rec[i].speed()));
        let top_turn = rec.iter().map(|r| r.omega.abs()).fold(0.0, f64::max);
        let turn = rms((k..rec.len()).map(|i| ours[i].omega - rec[i].omega));
        e.speed_rms = Some(speed);
        e.speed_rms_share = Some(speed / rim);
        e.turn_rms = Some(turn);
        e.turn_rms_share = (top_turn > 0.1).then(|| turn / top_turn);
        e.position_error = Some((ours[last].pose.position() - rec[last].pose.position()).norm());
        let ok_turn = match e.turn_rms_share {
            Some(s) => s <= targets::TURN,
            // A straight run: it must not turn (a tenth of a rad/s).
            None => turn <= 0.1,
        };
        e.within_targets &= speed / rim <= targets::SPEED
            && ok_turn
            && e.position_error.unwrap() <= targets::POSITION;
    }
    let ball_moves = (rec[last].ball - rec[0].ball).norm() > 0.01;
    if ball_moves {
        let err = (ours[last].ball - rec[last].ball).norm();
        e.ball_position_error = Some(err);
    }
    if trace.name.starts_with("e_ball_roll") {
        if let Some(k) = trace.ball_kick() {
            if let (Some(a), Some(b)) = (roll_deceleration(rec, k), roll_deceleration(&ours, k)) {
                e.ball_deceleration = Some((a, b));
                e.within_targets &= ((b - a) / a).abs() <= targets::BALL;
            }
        }
    }
    if trace.name.starts_with("e_ball_wall") {
        if let (Some(a), Some(b)) = (bounce(rec), bounce(&ours)) {
            e.ball_restitution = Some((a.0, b.0));
            e.within_targets &= ((b.0 - a.0) / a.0).abs() <= targets::BALL;
        }
    }
    e
}

/// The whole calibration: what was fitted, and every experiment replayed with the result.
#[derive(Debug, Clone, Serialize)]
pub struct CalibrationReport {
    /// The traces' folder.
    pub traces: String,
    /// The profile the experiments were replayed with.
    pub profile: String,
    /// Figures fitted (empty with `--no-fit`).
    pub fitted: Vec<Fitted>,
    /// Per experiment.
    pub experiments: Vec<ExperimentError>,
    /// Experiments within every target.
    pub within_targets: usize,
}

/// Fits (unless `fit_profile` is false) and replays every trace in `dir`, starting from `base`.
pub fn calibrate(
    dir: &Path,
    base: &RobotProfile,
    fit_profile: bool,
) -> Result<(RobotProfile, CalibrationReport)> {
    let traces = load_traces(dir)?;
    let (profile, fitted) = if fit_profile {
        fit(&traces, base, &base.name)
    } else {
        (base.clone(), Vec::new())
    };
    let experiments: Vec<ExperimentError> = traces.iter().map(|t| compare(t, &profile)).collect();
    let within_targets = experiments.iter().filter(|e| e.within_targets).count();
    Ok((
        profile.clone(),
        CalibrationReport {
            traces: dir.display().to_string(),
            profile: profile.name.clone(),
            fitted,
            experiments,
            within_targets,
        },
    ))
}

impl std::fmt::Display for CalibrationReport {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        writeln!(
            f,
            "calibration of '{}' against {}",
            self.profile, self.traces
        )?;
        if !self.fitted.is_empty() {
            writeln!(f, "fitted:")?;
            for p in &self.fitted {
                writeln!(
                    f,
                    "  {:<28} {:>10.4}   from {}",
                    p.parameter, p.value, p.from
                )?;
            }
        }
        writeln!(
            f,
            "{:<22} {:>9} {:>9} {:>9} {:>9} {:>8} {:>15} {:>15} {:>8}  ok",
            "experiment",
            "v rms",
            "v %rim",
            "ω rms",
            "ω %top",
            "pos cm",
            "ball a rec/us",
            "ball e rec/us",
            "ball cm"
        )?;
        let opt = |v: Option<f64>, k: f64, p: usize| {
            v.map_or("-".to_string(), |v| format!("{:.*}", p, v * k))
        };
        let pair =
            |v: Option<(f64, f64)>| v.map_or("-".to_string(), |(a, b)| format!("{a:.4}/{b:.4}"));
        for e in &self.experiments {
            writeln!(
                f,
                "{:<22} {:>9} {:>9} {:>9} {:>9} {:>8} {:>15} {:>15} {:>8}  {}",
                e.name,
                opt(e.speed_rms, 1.0, 4),
                opt(e.speed_rms_share, 100.0, 1),
                opt(e.turn_rms, 1.0, 3),
                opt(e.turn_rms_share, 100.0, 1),
                opt(e.position_error, 100.0, 2),
                pair(e.ball_deceleration),
                pair(e.ball_restitution),
                opt(e.ball_position_error, 100.0, 2),
                if e.within_targets { "yes" } else { "NO" }
            )?;
        }
        write!(
            f,
            "{} of {} experiments within the targets (speed and turn RMS ≤ 10 %, end position ≤ 3 cm, ball deceleration and restitution ≤ 10 %)",
            self.within_targets,
            self.experiments.len()
        )
    }
}
