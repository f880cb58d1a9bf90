//! The thesis's goalkeeper [§4.1–4.4, Appendix A `CGoalieAction`], on the [`crate::stbc`]
//! engine: S1 sweep/clear, S2 track the ball and predict the shot, S3 centre in the goal, S4
//! return avoiding the ball (off unless `avoid`).
//!
//! Works in the thesis's own frame, as the spec states it (`behaviour.md` §1, §3.3): cm, the
//! home goal line at x = 0, y from 0 to W, velocities in cm/frame, headings in degrees. The
//! team-frame adapter converts at the edge.

use crate::stbc::{Arc, StateDef, StateMachine};
use serde::{Deserialize, Serialize};

/// How far out the keeper clears [§3.3.2].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum GoalieMode {
    /// Clear zone = the goal area.
    Conservative,
    /// Halfway between Conservative and Aggressive (proposed default).
    Normal,
    /// The full field width.
    Aggressive,
}

/// The operator's goalkeeper settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GoalieParams {
    /// Clearing mode.
    pub mode: GoalieMode,
    /// GXcompensation (cm).
    pub gx_compensation: f64,
    /// gBallClearTime (s): how long a slow ball may sit in the zone before it is cleared.
    pub ball_clear_time: f64,
    /// Enable S4 (return avoiding the ball); off in the listing.
    pub avoid: bool,
    /// Robot width (cm).
    pub robot_width: f64,
    /// Use the ball's velocity (4-frame look-ahead, eq 5.15 interception); off reproduces the
    /// keeper without prediction of the thesis's Fig 5.43.
    pub prediction: bool,
    /// Where the keeper waits while no shot is coming.
    pub positioning: KeeperPositioning,
}

/// Where the keeper waits while the ball is not heading for the goal.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum KeeperPositioning {
    /// Appendix A: the ball's y scaled towards the centre by 1, 0.75 or 0.4 with distance.
    Thesis,
    /// On the bisector of the angle the goal mouth subtends at the ball, so the travel to
    /// either post is the same (our addition, measured with `robosoc experiment saves`).
    Bisector,
}

impl Default for GoalieParams {
    fn default() -> Self {
        GoalieParams {
            mode: GoalieMode::Normal,
            gx_compensation: 0.0,
            ball_clear_time: 1.0,
            avoid: false,
            robot_width: 7.5,
            prediction: true,
            positioning: KeeperPositioning::Bisector,
        }
    }
}

/// The field as the goalkeeper sees it (cm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalieField {
    /// Length L.
    pub length: f64,
    /// Width W.
    pub width: f64,
    /// The goal area's front corner on the low-y side (`nearpoint`).
    pub nearpoint: (f64, f64),
}

impl GoalieField {
    /// Preset A (150 × 130, goal area 15 × 50).
    pub const PRESET_A: GoalieField = GoalieField {
        length: 150.0,
        width: 130.0,
        nearpoint: (15.0, 40.0),
    };
}

const GOALSIZE: f64 = 40.0;
const HALF_GOALSIZE: f64 = GOALSIZE / 2.0;
const XHYSTERESIS: f64 = 3.0;
const YHYSTERESIS: f64 = 2.0;
const BALL_SPEED_BOUND: f64 = 1.5;

/// What the goalkeeper sees in one cycle (thesis frame, cm and cm/frame).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct GoalieInput {
    /// Ball position.
    pub ball: (f64, f64),
    /// Ball velocity (cm/frame).
    pub ball_vel: (f64, f64),
    /// Keeper position.
    pub keeper: (f64, f64),
    /// Keeper heading (degrees).
    pub keeper_deg: f64,
    /// The home field robots' positions.
    pub teammates: Vec<(f64, f64)>,
    /// A penalty against us is being taken.
    pub penalty_against: bool,
    /// The operator's clicked y, when "follow clicked point" is on.
    pub clicked_y: Option<f64>,
}

/// The keeper's command for this cycle (thesis frame).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum GoalieCommand {
    /// Go to `target` with heading 90° and final velocity `v_final`; `avoid` names an obstacle
    /// (a teammate or the ball) to keep clear of.
    Position {
        /// Target (cm).
        target: (f64, f64),
        /// Final velocity (positioning-primitive units).
        v_final: f64,
        /// Obstacle to avoid.
        avoid: Option<(f64, f64)>,
    },
    /// Turn on the spot to 90°.
    Turn,
}

/// Derived constants [§3.3.2].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoalieConsts {
    /// NEARPOS.
    pub near_pos: f64,
    /// MIDDLE.
    pub middle: f64,
    /// CLEARYOFFSET of the mode.
    pub clear_y: f64,
    /// GOALIESTANDX.
    pub stand_x: f64,
    /// Y_HALF.
    pub y_half: f64,
    /// X_HALF.
    pub x_half: f64,
    /// Field width.
    pub width: f64,
    /// Field length.
    pub length: f64,
    /// Robot width.
    pub robot_width: f64,
}

impl GoalieConsts {
    /// The constants for a field and settings.
    pub fn new(f: &GoalieField, p: &GoalieParams) -> Self {
        let y_half = f.width / 2.0;
        let near_pos = f.nearpoint.0 + XHYSTERESIS;
        let clear_y = match p.mode {
            GoalieMode::Conservative => (y_half - f.nearpoint.1).abs(),
            GoalieMode::Normal => (y_half - f.nearpoint.1 / 2.0).abs(),
            GoalieMode::Aggressive => y_half,
        };
        GoalieConsts {
            near_pos,
            middle: f.length / 2.0 + 30.0,
            clear_y,
            stand_x: (near_pos - XHYSTERESIS) / 2.0 - p.gx_compensation,
            y_half,
            x_half: f.length / 2.0,
            width: f.width,
            length: f.length,
            robot_width: p.robot_width,
        }
    }
}

/// One cycle's context: inputs, flags and the command produced.
pub struct GoalieCtx {
    /// Constants.
    pub k: GoalieConsts,
    /// Settings.
    pub avoid: bool,
    /// Use the ball's velocity.
    pub prediction: bool,
    /// Waiting position rule.
    pub positioning: KeeperPositioning,
    /// Inputs.
    pub inp: GoalieInput,
    /// The slow ball has been in the zone long enough.
    pub clear_ball: bool,
    /// BallBesideGoalie.
    pub beside: bool,
    /// Return target [§3.3.3].
    pub return_target: (f64, f64),
    /// GoalieDistanceError.
    pub distance_error: f64,
    /// ROBOTtooNEAR, with the nearer teammate.
    pub too_near: Option<(f64, f64)>,
    /// BALLinFrontofGOAL.
    pub front_of_goal: bool,
    /// The command of this cycle.
    pub out: Option<GoalieCommand>,
}

fn speed(v: (f64, f64)) -> f64 {
    v.0.hypot(v.1)
}

impl GoalieCtx {
    fn bx(&self) -> f64 {
        self.inp.ball.0
    }
    fn by(&self) -> f64 {
        self.inp.ball.1
    }
    fn in_band(&self, shrink: f64) -> bool {
        let (yc, cy) = (self.k.y_half, self.k.clear_y);
        self.by() > yc - cy + shrink && self.by() < yc + cy - shrink
    }

    /// Clamps a y about the centre: beyond ±20 it becomes ±(20 − c).
    fn clamp_y(&self, y: f64, c: f64) -> f64 {
        let yc = self.k.y_half;
        if y > yc + HALF_GOALSIZE {
            yc + HALF_GOALSIZE - c
        } else if y < yc - HALF_GOALSIZE {
            yc - HALF_GOALSIZE + c
        } else {
            y
        }
    }

    /// The S2 target [§3.3.5].
    pub fn track_target(&self) -> (f64, f64) {
        let k = &self.k;
        let (bx, by) = self.inp.ball;
        let (vx, vy) = if self.prediction {
            self.inp.ball_vel
        } else {
            (0.0, 0.0)
        };
        let s = speed((vx, vy));
        let yc = k.y_half;
        if self.inp.penalty_against {
            let y = match self.inp.clicked_y {
                Some(c) => c,
                None if s < 0.25 => by,
                None => by + 4.0 * vy,
            };
            return (self.inp.keeper.0, self.clamp_y(y, 2.0));
        }
        let m = if s < 0.15 || vx == 0.0 { 0.0 } else { vy / vx };
        let c = by - m * bx;
        let y0 = c;
        let y = if vx < 0.0 && s >= 0.15 && y0 > yc - 28.0 && y0 < yc + 28.0 {
            m * k.stand_x + c
        } else {
            let f = if bx < k.near_pos + 15.0 {
                1.0
            } else if bx < k.near_pos + 25.0 {
                0.75
            } else {
                0.4
            };
            let yp = if s < 0.25 { by } else { by + 4.0 * vy };
            let xp = if s < 0.25 { bx } else { bx + 4.0 * vx };
            match self.positioning {
                KeeperPositioning::Bisector if xp > k.stand_x + 1.0 => {
                    let unit = |dx: f64, dy: f64| {
                        let n = dx.hypot(dy).max(1e-9);
                        (dx / n, dy / n)
                    };
                    let u1 = unit(-xp, yc + HALF_GOALSIZE - yp);
                    let u2 = unit(-xp, yc - HALF_GOALSIZE - yp);
                    let w = (u1.0 + u2.0, u1.1 + u2.1);
                    yp + (k.stand_x - xp) / w.0 * w.1
                }
                _ => yc + (yp - yc) * f,
            }
        };
        let corr = if bx < k.robot_width {
            -7.0
        } else if bx < k.near_pos {
            -4.0
        } else {
            2.0
        };
        (k.stand_x, self.clamp_y(y, corr))
    }

    /// The S3 target.
    pub fn centre_target(&self) -> (f64, f64) {
        let yc = self.k.y_half;
        (
            self.k.stand_x,
            self.clamp_y(yc + 0.25 * (self.by() - yc), 2.0),
        )
    }
}

/// Appendix A's return target [§3.3.3].
pub fn return_target(k: &GoalieConsts, ball: (f64, f64)) -> (f64, f64) {
    let yc = k.y_half;
    let mut y = yc + 0.5 * (ball.1 - yc);
    if y > yc + HALF_GOALSIZE {
        y = yc + 18.0;
    } else if y < yc - HALF_GOALSIZE {
        y = yc - 18.0;
    }
    (k.stand_x, y)
}

/// State indices.
pub mod state {
    /// Initialise.
    pub const S0: usize = 0;
    /// Sweep / clear the ball.
    pub const CLEAR: usize = 1;
    /// Track the ball's y and predict shots.
    pub const TRACK: usize = 2;
    /// Centre in the goal.
    pub const CENTRE: usize = 3;
    /// Return avoiding the ball.
    pub const RETURN: usize = 4;
}
use state::*;

fn s0s1(c: &GoalieCtx) -> bool {
    c.clear_ball && c.bx() <= c.k.near_pos && c.in_band(0.0)
}
fn s0s2(c: &GoalieCtx) -> bool {
    (c.bx() > c.k.near_pos && c.bx() < c.k.middle)
        || (c.bx() < c.k.near_pos
            && (c.by() > c.k.y_half + c.k.clear_y || c.by() < c.k.y_half - c.k.clear_y))
}
fn s0s3(c: &GoalieCtx) -> bool {
    c.bx() >= c.k.middle
}
fn left_clear_zone(c: &GoalieCtx) -> bool {
    c.bx() > c.k.near_pos + 3.0
        || c.by() > c.k.y_half + c.k.clear_y + 2.0
        || c.by() < c.k.y_half - c.k.clear_y - 2.0
}
fn s1s2(c: &GoalieCtx) -> bool {
    !c.avoid && left_clear_zone(c)
}
fn s1s4(c: &GoalieCtx) -> bool {
    let dangerous = c.front_of_goal && c.inp.keeper.0 > c.bx() + c.k.robot_width;
    c.avoid && (left_clear_zone(c) || dangerous)
}
fn s2s1(c: &GoalieCtx) -> bool {
    c.clear_ball && c.bx() < c.k.near_pos - 3.0 && c.in_band(2.0)
}
fn s2s3(c: &GoalieCtx) -> bool {
    c.bx() >= c.k.middle + 3.0
}
fn s3s2(c: &GoalieCtx) -> bool {
    c.bx() <= c.k.middle - 3.0
}
fn s4s2(c: &GoalieCtx) -> bool {
    c.distance_error < 4.0
}

fn act_clear(c: &mut GoalieCtx) {
    let drive = GoalieCommand::Position {
        target: c.inp.ball,
        v_final: 0.88,
        avoid: None,
    };
    if c.beside {
        c.out = Some(drive);
        return;
    }
    let mut a = c.inp.keeper_deg;
    if a < -90.0 {
        a += 180.0;
    } else if a > 90.0 {
        a -= 180.0;
    }
    c.out = Some(if a.abs() < 75.0 {
        GoalieCommand::Turn
    } else {
        drive
    });
}
fn act_track(c: &mut GoalieCtx) {
    let target = c.track_target();
    c.out = Some(GoalieCommand::Position {
        target,
        v_final: 0.0,
        avoid: c.too_near,
    });
}
fn act_centre(c: &mut GoalieCtx) {
    c.out = Some(GoalieCommand::Position {
        target: c.centre_target(),
        v_final: 0.0,
        avoid: None,
    });
}
fn act_return(c: &mut GoalieCtx) {
    c.out = Some(GoalieCommand::Position {
        target: c.return_target,
        v_final: 0.0,
        avoid: Some(c.inp.ball),
    });
}

/// The goalkeeper machine (the Appendix A dispatch order of §3.3.5).
pub fn machine() -> StateMachine<GoalieCtx> {
    StateMachine::new(
        "Goalie",
        vec![
            StateDef::init(vec![
                Arc::new("S0S1", CLEAR, s0s1),
                Arc::new("S0S2", TRACK, s0s2),
                Arc::new("S0S3", CENTRE, s0s3),
                // Proposed default (spec §3.3.4, "S0 gap"): track until the ball is clearable.
                Arc::new("S0S2 (fallback)", TRACK, |_| true),
            ]),
            StateDef::new(
                "ClearBall",
                act_clear,
                vec![
                    Arc::new("S1S2", TRACK, s1s2),
                    Arc::new("S1S4", RETURN, s1s4),
                ],
            ),
            StateDef::new(
                "TrackBall",
                act_track,
                vec![
                    Arc::new("S2S3", CENTRE, s2s3),
                    Arc::new("S2S1", CLEAR, s2s1),
                ],
            ),
            StateDef::new("Centre", act_centre, vec![Arc::new("S3S2", TRACK, s3s2)]),
            StateDef::new("Return", act_return, vec![Arc::new("S4S2", TRACK, s4s2)]),
        ],
    )
}

/// The goalkeeper: the machine plus the state that persists between cycles (the slow-ball
/// counter), as spec §3.3.1 asks.
pub struct Goalie {
    /// Settings.
    pub params: GoalieParams,
    /// Constants.
    pub consts: GoalieConsts,
    machine: StateMachine<GoalieCtx>,
    slow_count: u32,
}

impl Goalie {
    /// A goalkeeper in S0.
    pub fn new(field: &GoalieField, params: GoalieParams) -> Self {
        Goalie {
            consts: GoalieConsts::new(field, &params),
            params,
            machine: machine(),
            slow_count: 0,
        }
    }

    /// The machine (state, path, transition counts).
    pub fn machine(&self) -> &StateMachine<GoalieCtx> {
        &self.machine
    }

    /// Forces the state (tests, and the referee's penalty set-up).
    pub fn set_state(&mut self, s: usize) {
        self.machine.set_state(s);
    }

    /// Sets the slow-ball counter (tests).
    pub fn set_slow_count(&mut self, n: u32) {
        self.slow_count = n;
    }

    /// The clear zone grown by the hysteresis (`ownArea`, proposed default).
    pub fn own_area(&self, p: (f64, f64)) -> bool {
        let k = &self.consts;
        p.0 < k.near_pos + XHYSTERESIS && (p.1 - k.y_half).abs() < k.clear_y + YHYSTERESIS
    }

    /// The per-cycle flags [§3.3.3]; updates the slow-ball counter once.
    pub fn context(&mut self, inp: GoalieInput) -> GoalieCtx {
        let k = self.consts;
        let half_w = k.robot_width / 2.0;
        let beside =
            (inp.ball.1 - inp.keeper.1).abs() <= half_w && inp.ball.0 >= inp.keeper.0 + half_w;
        if speed(inp.ball_vel) < BALL_SPEED_BOUND && self.own_area(inp.ball) {
            self.slow_count += 1;
        } else {
            self.slow_count = 0;
        }
        let bound = if beside {
            30
        } else {
            (60.0 * self.params.ball_clear_time) as u32
        };
        let rt = return_target(&k, inp.ball);
        let dist = (inp.keeper.0 - rt.0).hypot(inp.keeper.1 - rt.1);
        let nearest = inp
            .teammates
            .iter()
            .map(|p| (p, (p.0 - inp.keeper.0).hypot(p.1 - inp.keeper.1)))
            .fold(None::<(&(f64, f64), f64)>, |best, (p, d)| match best {
                Some((_, bd)) if bd <= d => best,
                _ => Some((p, d)),
            });
        let too_near = nearest.filter(|(_, d)| *d < 10.0).map(|(p, _)| *p);
        GoalieCtx {
            k,
            avoid: self.params.avoid,
            prediction: self.params.prediction,
            positioning: self.params.positioning,
            front_of_goal: (inp.ball.1 - k.y_half).abs() < HALF_GOALSIZE - 2.0,
            clear_ball: self.slow_count > bound,
            beside,
            return_target: rt,
            distance_error: dist,
            too_near,
            inp,
            out: None,
        }
    }

    /// One cycle: flags, transitions, action; returns the command with the boundary and
    /// goal-escape guards applied, and the state path.
    pub fn step(&mut self, inp: GoalieInput) -> (GoalieCommand, String) {
        let mut ctx = self.context(inp);
        self.machine.step(&mut ctx);
        let k = self.consts;
        let half_w = k.robot_width / 2.0;
        let mut cmd = ctx.out.unwrap_or(GoalieCommand::Turn);
        if let GoalieCommand::Position { target, .. } = &mut cmd {
            // avoidBound: never aim the centre closer than half a robot to a wall.
            target.0 = target.0.clamp(half_w, k.length - half_w);
            target.1 = target.1.clamp(half_w, k.width - half_w);
            // escapeGoal: a keeper inside its goal first drives back out to its line.
            if ctx.inp.keeper.0 < half_w {
                target.0 = k.stand_x;
            }
        }
        (cmd, self.machine.path())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keeper(mode: GoalieMode, avoid: bool) -> Goalie {
        Goalie::new(
            &GoalieField::PRESET_A,
            GoalieParams {
                mode,
                avoid,
                // The spec's rows are Appendix A's rule.
                positioning: KeeperPositioning::Thesis,
                ..GoalieParams::default()
            },
        )
    }

    fn inp(ball: (f64, f64)) -> GoalieInput {
        GoalieInput {
            ball,
            keeper: (7.5, 65.0),
            keeper_deg: 90.0,
            teammates: vec![(60.0, 30.0), (60.0, 100.0)],
            ..Default::default()
        }
    }

    /// Runs one cycle from `from` with clearBall forced to `ct`.
    fn next(g: &mut Goalie, from: usize, i: GoalieInput, ct: bool) -> usize {
        g.set_state(from);
        g.set_slow_count(if ct { 1000 } else { 0 });
        let mut ctx = g.context(i);
        ctx.clear_ball = ct;
        g.machine.step(&mut ctx);
        g.machine.state()
    }

    #[test]
    fn constants_preset_a() {
        let k = keeper(GoalieMode::Normal, false).consts;
        assert_eq!(
            (k.near_pos, k.middle, k.clear_y, k.stand_x),
            (18.0, 105.0, 45.0, 7.5)
        );
        assert_eq!(keeper(GoalieMode::Conservative, false).consts.clear_y, 25.0);
        assert_eq!(keeper(GoalieMode::Aggressive, false).consts.clear_y, 65.0);
    }

    #[test]
    fn transitions_g1_to_g20() {
        let n = GoalieMode::Normal;
        let mut g = keeper(n, false);
        // (row, state, ball, clearBall, expected next state)
        type Row = (&'static str, usize, (f64, f64), bool, usize);
        let rows: Vec<Row> = vec![
            ("G1", S0, (10.0, 65.0), true, CLEAR),
            ("G2", S0, (18.0, 65.0), true, CLEAR),
            ("G3", S0, (18.1, 65.0), true, TRACK),
            ("G4", S0, (10.0, 65.0), false, TRACK),
            ("G5", S0, (10.0, 111.0), true, TRACK),
            ("G6a", S0, (104.9, 65.0), false, TRACK),
            ("G6b", S0, (105.0, 65.0), false, CENTRE),
            ("G7a", TRACK, (14.9, 65.0), true, CLEAR),
            ("G7b", TRACK, (15.0, 65.0), true, TRACK),
            ("G8a", TRACK, (10.0, 107.9), true, CLEAR),
            ("G8b", TRACK, (10.0, 108.0), true, TRACK),
            ("G9", TRACK, (10.0, 65.0), false, TRACK),
            ("G10a", CLEAR, (21.0, 65.0), false, CLEAR),
            ("G10b", CLEAR, (21.1, 65.0), false, TRACK),
            ("G11a", CLEAR, (10.0, 112.0), false, CLEAR),
            ("G11b", CLEAR, (10.0, 112.1), false, TRACK),
            ("G11c", CLEAR, (10.0, 17.9), false, TRACK),
            ("G12", CLEAR, (17.0, 65.0), false, CLEAR),
            ("G13a", TRACK, (107.9, 65.0), false, TRACK),
            ("G13b", TRACK, (108.0, 65.0), false, CENTRE),
            ("G14a", CENTRE, (102.1, 65.0), false, CENTRE),
            ("G14b", CENTRE, (102.0, 65.0), false, TRACK),
        ];
        for (name, from, ball, ct, to) in rows {
            assert_eq!(next(&mut g, from, inp(ball), ct), to, "{name}");
        }
        let mut a = keeper(n, true);
        assert_eq!(next(&mut a, CLEAR, inp((21.1, 65.0)), false), RETURN, "G15");
        let mut i = inp((16.0, 60.0));
        i.keeper = (23.6, 60.0);
        assert_eq!(next(&mut a, CLEAR, i.clone(), false), RETURN, "G16a");
        i.keeper = (23.5, 60.0);
        assert_eq!(next(&mut a, CLEAR, i, false), CLEAR, "G16b");
        let mut i = inp((16.0, 84.0));
        i.keeper = (30.0, 84.0);
        assert_eq!(next(&mut a, CLEAR, i, false), CLEAR, "G17");
        let mut i = inp((50.0, 85.0));
        i.keeper = (7.5, 71.1);
        assert_eq!(next(&mut a, RETURN, i.clone(), false), TRACK, "G18a");
        i.keeper = (7.5, 71.0);
        assert_eq!(next(&mut a, RETURN, i, false), RETURN, "G18b");
        let mut agg = keeper(GoalieMode::Aggressive, false);
        assert_eq!(next(&mut agg, S0, inp((10.0, 125.0)), true), CLEAR, "G19a");
        assert_eq!(next(&mut g, S0, inp((10.0, 125.0)), true), TRACK, "G19b");
        let mut con = keeper(GoalieMode::Conservative, false);
        assert_eq!(next(&mut con, S0, inp((10.0, 89.9)), true), CLEAR, "G20a");
        assert_eq!(next(&mut con, S0, inp((10.0, 90.1)), true), TRACK, "G20b");
    }

    #[test]
    fn slow_ball_timer_c1_to_c4() {
        let mut g = keeper(GoalieMode::Normal, false);
        for f in 1..=61 {
            let c = g.context(inp((12.0, 80.0)));
            assert_eq!(c.clear_ball, f == 61, "C1 frame {f}");
        }
        let mut g = keeper(GoalieMode::Normal, false);
        for f in 1..=31 {
            let c = g.context(inp((12.0, 66.0)));
            assert!(c.beside);
            assert_eq!(c.clear_ball, f == 31, "C2 frame {f}");
        }
        let mut g = keeper(GoalieMode::Normal, false);
        for _ in 0..40 {
            g.context(inp((12.0, 80.0)));
        }
        let mut fast = inp((12.0, 80.0));
        fast.ball_vel = (1.5, 0.0);
        g.context(fast);
        assert_eq!(g.slow_count, 0, "C3");
        let mut g = keeper(GoalieMode::Normal, false);
        for _ in 0..40 {
            assert!(!g.context(inp((12.0, 80.0))).clear_ball);
        }
        assert!(g.context(inp((12.0, 66.0))).clear_ball, "C4");
    }

    fn track(ball: (f64, f64), v: (f64, f64)) -> (f64, f64) {
        let mut g = keeper(GoalieMode::Normal, false);
        let mut i = inp(ball);
        i.ball_vel = v;
        g.context(i).track_target()
    }

    #[test]
    fn bisector_waits_where_both_posts_are_equally_far_in_angle() {
        let mut g = Goalie::new(&GoalieField::PRESET_A, GoalieParams::default());
        let ball = (75.0, 105.0);
        let t = g.context(inp(ball)).track_target();
        let ang = |p: (f64, f64)| (p.1 - ball.1).atan2(p.0 - ball.0);
        let (a1, a2, ak) = (ang((0.0, 85.0)), ang((0.0, 45.0)), ang(t));
        assert!(((a1 - ak).abs() - (ak - a2).abs()).abs() < 1e-9, "{t:?}");
        // Nearer the centre than Appendix A's 0.4 scaling (65 + 0.4 × 40 = 81).
        assert!(t.1 < 81.0 && t.1 > 65.0, "{t:?}");
        assert_eq!(t.0, 7.5);
    }

    #[test]
    fn without_prediction_the_keeper_ignores_the_balls_velocity() {
        let mut g = Goalie::new(
            &GoalieField::PRESET_A,
            GoalieParams {
                prediction: false,
                positioning: KeeperPositioning::Thesis,
                ..GoalieParams::default()
            },
        );
        let mut i = inp((60.0, 65.0));
        i.ball_vel = (-2.0, 0.5);
        // A shot heading for the upper half: with prediction the keeper intercepts it
        // (eq 5.15: the ball's line crosses x = 7.5 at y = 78.1).
        assert!((track((60.0, 65.0), (-2.0, 0.5)).1 - 78.125).abs() < 1e-9);
        assert_eq!(g.context(i).track_target(), (7.5, 65.0));
    }

    #[test]
    fn targets_t1_to_t12() {
        let close =
            |a: (f64, f64), b: (f64, f64)| (a.0 - b.0).abs() < 1e-9 && (a.1 - b.1).abs() < 1e-9;
        assert!(close(track((40.0, 85.0), (0.0, 0.0)), (7.5, 80.0)), "T1");
        assert_eq!(track((60.0, 85.0), (0.0, 0.0)).1, 73.0, "T2a");
        assert_eq!(track((43.0, 85.0), (0.0, 0.0)).1, 73.0, "T2b");
        assert_eq!(track((42.9, 85.0), (0.0, 0.0)).1, 80.0, "T2c");
        assert_eq!(track((30.0, 85.0), (0.0, 0.0)).1, 85.0, "T3a");
        assert_eq!(track((30.0, 95.0), (0.0, 0.0)).1, 83.0, "T3b");
        assert_eq!(track((15.0, 95.0), (0.0, 0.0)).1, 89.0, "T4a");
        assert_eq!(track((5.0, 95.0), (0.0, 0.0)).1, 92.0, "T4b");
        assert!(close(track((60.0, 65.0), (-2.0, 0.5)), (7.5, 78.125)), "T5");
        assert!(
            (track((60.0, 65.0), (-1.0, 1.0)).1 - 66.6).abs() < 1e-9,
            "T6"
        );
        assert!(
            (track((60.0, 65.0), (2.0, 0.5)).1 - 65.8).abs() < 1e-9,
            "T7"
        );
        assert_eq!(track((60.0, 65.0), (0.1, 0.2)).1, 65.0, "T8a");
        assert!(
            (track((60.0, 65.0), (0.15, 0.2)).1 - 65.32).abs() < 1e-9,
            "T8b"
        );
        // T9, T10: penalty.
        let mut g = keeper(GoalieMode::Normal, false);
        let pen = |ball: (f64, f64), v: (f64, f64), click: Option<f64>, g: &mut Goalie| {
            let mut i = inp(ball);
            i.keeper = (8.0, 60.0);
            i.ball_vel = v;
            i.penalty_against = true;
            i.clicked_y = click;
            g.context(i).track_target()
        };
        assert_eq!(
            pen((40.0, 70.0), (0.0, 0.0), None, &mut g),
            (8.0, 70.0),
            "T9a"
        );
        assert_eq!(
            pen((40.0, 70.0), (-2.0, 1.0), None, &mut g),
            (8.0, 74.0),
            "T9b"
        );
        assert_eq!(
            pen((40.0, 90.0), (0.0, 0.0), None, &mut g),
            (8.0, 83.0),
            "T9c"
        );
        assert_eq!(
            pen((40.0, 70.0), (0.0, 0.0), Some(50.0), &mut g),
            (8.0, 50.0),
            "T10a"
        );
        assert_eq!(
            pen((40.0, 70.0), (0.0, 0.0), Some(40.0), &mut g),
            (8.0, 47.0),
            "T10b"
        );
        // T11: centre; T12: return target.
        let mut g = keeper(GoalieMode::Normal, false);
        assert_eq!(
            g.context(inp((120.0, 125.0))).centre_target(),
            (7.5, 80.0),
            "T11a"
        );
        assert_eq!(
            g.context(inp((120.0, 5.0))).centre_target(),
            (7.5, 50.0),
            "T11b"
        );
        let k = g.consts;
        assert_eq!(return_target(&k, (100.0, 110.0)).1, 83.0, "T12a");
        assert_eq!(return_target(&k, (100.0, 104.0)).1, 84.5, "T12b");
    }

    #[test]
    fn actions_t13_to_t16() {
        let mut g = keeper(GoalieMode::Normal, false);
        // T13: a teammate at 9.9 cm makes the tracking move avoid it; at 10.0 it does not.
        for (d, avoid) in [(9.9, true), (10.0, false)] {
            g.set_state(TRACK);
            let mut i = inp((60.0, 85.0));
            i.teammates = vec![(7.5 + d, 65.0), (80.0, 20.0)];
            match g.step(i).0 {
                GoalieCommand::Position { avoid: a, .. } => {
                    assert_eq!(a.is_some(), avoid, "T13 {d}")
                }
                c => panic!("{c:?}"),
            }
        }
        // T14-T16: in S1 the keeper drives at the ball when within 15° of ±90°, else turns.
        for (deg, drive) in [
            (80.0, true),
            (-100.0, true),
            (75.0, true),
            (-75.0, true),
            (74.9, false),
            (170.0, false),
            (-170.0, false),
        ] {
            g.set_state(CLEAR);
            g.set_slow_count(1000);
            let mut i = inp((12.0, 80.0));
            i.keeper_deg = deg;
            let (cmd, path) = g.step(i);
            assert_eq!(path, "Goalie/ClearBall");
            assert_eq!(
                matches!(cmd, GoalieCommand::Position { .. }),
                drive,
                "T14/15 {deg}"
            );
        }
        g.set_state(CLEAR);
        let mut i = inp((12.0, 66.0));
        i.keeper_deg = 0.0;
        assert!(
            matches!(g.step(i).0, GoalieCommand::Position { target, .. } if target == (12.0, 66.0)),
            "T16"
        );
    }

    #[test]
    fn guards_keep_targets_on_the_field_and_out_of_the_goal() {
        let mut g = keeper(GoalieMode::Normal, false);
        g.set_state(CLEAR);
        g.set_slow_count(1000);
        let mut i = inp((1.0, 66.0));
        i.keeper = (2.0, 65.0);
        match g.step(i).0 {
            GoalieCommand::Position { target, .. } => assert_eq!(target.0, 7.5),
            c => panic!("{c:?}"),
        }
    }
}
