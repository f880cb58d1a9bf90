use robosoc_geom::{Direction, Pose, RobotId, Side, TeamFrame, Vec2};
use robosoc_types::setpiece;
use serde::{Deserialize, Serialize};

use crate::error::{invalid, Error};
use std::fmt;

use crate::rules::{Call, RuleParams, RuleSet, Rules};
use crate::Simulator;

/// Referee settings: the league's rules (VSSReferee's) by default, robosoc's original ones as
/// `rules = "thesis"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RefereeConfig {
    /// The rule set: `vssref` (the league's referee) or `thesis` (goals and a stuck ball only).
    pub rules: RuleSet,
    /// Length of one half (s of game time: the clock stops while play is stopped).
    pub half_duration: f64,
    /// Number of halves.
    pub halves: u32,
    /// The ball is stuck after this long (s): at or below `stuck_speed` (vssref), within
    /// `stuck_radius` (thesis). VSSReferee: 5 s.
    pub stuck_time: f64,
    /// Radius (m) the ball must leave to count as moving (thesis rules).
    pub stuck_radius: f64,
    /// Speed (m/s) at or below which the ball counts as stuck (vssref rules; VSSReferee 0.1).
    pub stuck_speed: f64,
    /// How long (s) two defenders or two attackers may stay in a goal area with the ball
    /// before the foul (vssref rules; VSSReferee 3 s).
    pub area_time: f64,
    /// A ball stuck in a goal area is a free ball, not a penalty, when both teams have a robot
    /// this close (m; VSSReferee 1.5 × the 0.075 m robot).
    pub near_ball: f64,
    /// Teams change ends at half time, as in VSSS.
    pub swap_sides_at_half: bool,
    /// Distance (m) from the ball at which the free-ball robots are placed.
    pub free_ball_distance: f64,
    /// How robots reach their set-piece positions: `teleport` (instantly) or `robots` (the
    /// teams drive there with auto placement, Table 4.7, while the ball is held on its mark).
    pub placement: PlacementMode,
    /// Longest a `robots` placement may take (s); robots not placed by then are moved by hand.
    pub placement_timeout: f64,
    /// A robot is placed when it is closer than this to its position (m)...
    pub placement_tolerance: f64,
    /// ...and its heading within this many degrees (the spec's d_MAX and θ_MAX).
    pub placement_angle_tolerance_deg: f64,
}

/// How robots reach set-piece positions.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlacementMode {
    /// The referee moves them instantly.
    #[default]
    Teleport,
    /// The teams drive there themselves.
    Robots,
}

impl Default for RefereeConfig {
    fn default() -> Self {
        RefereeConfig {
            rules: RuleSet::Vssref,
            half_duration: 300.0,
            halves: 2,
            stuck_time: 5.0,
            stuck_radius: 0.05,
            stuck_speed: 0.1,
            area_time: 3.0,
            near_ball: 0.1125,
            swap_sides_at_half: true,
            free_ball_distance: 0.20,
            placement: PlacementMode::Teleport,
            placement_timeout: 5.0,
            placement_tolerance: 0.02,
            placement_angle_tolerance_deg: 6.0,
        }
    }
}

impl RefereeConfig {
    /// robosoc's original referee: goals, and a free ball when the ball stays within 5 cm for
    /// 10 s.
    pub fn thesis() -> Self {
        RefereeConfig {
            rules: RuleSet::Thesis,
            stuck_time: 10.0,
            ..RefereeConfig::default()
        }
    }

    /// The thresholds of its rules.
    pub fn rule_params(&self) -> RuleParams {
        RuleParams {
            rules: self.rules,
            stuck_time: self.stuck_time,
            stuck_radius: self.stuck_radius,
            stuck_speed: self.stuck_speed,
            area_time: self.area_time,
            near_ball: self.near_ball,
        }
    }

    /// Rejects settings the referee cannot run with.
    pub fn validate(&self) -> Result<(), Error> {
        if !(self.half_duration.is_finite()
            && self.half_duration > 0.0
            && self.half_duration <= 86_400.0)
        {
            return Err(invalid(
                "referee.half_duration",
                format!("must be within 0..86400 s, got {}", self.half_duration),
            ));
        }
        if self.halves == 0 || self.halves > 1000 {
            return Err(invalid("referee.halves", "must be within 1..1000"));
        }
        if !(self.stuck_time.is_finite() && self.stuck_time > 0.0) {
            return Err(invalid("referee.stuck_time", "must be positive"));
        }
        for (name, v) in [
            ("referee.stuck_speed", self.stuck_speed),
            ("referee.area_time", self.area_time),
            ("referee.near_ball", self.near_ball),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(name, format!("must be >= 0, got {v}")));
            }
        }
        if !(self.placement_timeout.is_finite() && self.placement_timeout > 0.0) {
            return Err(invalid("referee.placement_timeout", "must be positive"));
        }
        if !(self.placement_tolerance.is_finite() && self.placement_tolerance > 0.0) {
            return Err(invalid("referee.placement_tolerance", "must be positive"));
        }
        if !(self.placement_angle_tolerance_deg.is_finite()
            && self.placement_angle_tolerance_deg > 0.0)
        {
            return Err(invalid(
                "referee.placement_angle_tolerance_deg",
                "must be positive",
            ));
        }
        Ok(())
    }
}

/// Goals per team.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub struct Score {
    /// Home goals.
    pub home: u32,
    /// Away goals.
    pub away: u32,
}

impl fmt::Display for Score {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}-{}", self.home, self.away)
    }
}

/// What happened.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum RefereeEventKind {
    /// A half begins; `home_attack` is the direction the home team attacks in it.
    HalfStart {
        /// 1-based half number.
        half: u32,
        /// Direction the home team attacks.
        home_attack: Direction,
    },
    /// Robots and ball placed for a kick-off taken by `side`.
    KickOff {
        /// Team taking the kick-off.
        side: Side,
    },
    /// `scorer` scored.
    Goal {
        /// Team that scored.
        scorer: Side,
        /// Who touched the ball last before it went in.
        credit: GoalCredit,
    },
    /// The ball was stuck and is placed on a free-ball mark.
    FreeBall {
        /// The mark (m).
        mark: Vec2,
    },
    /// Placement for a penalty kick taken by `kicker`.
    Penalty {
        /// Team taking the penalty.
        kicker: Side,
    },
    /// Placement for a goal kick taken by `kicker` (two attackers stayed in its goal area).
    GoalKick {
        /// Team taking the goal kick.
        kicker: Side,
    },
    /// A `robots` placement ended and play resumes.
    PlacementDone {
        /// True when the timeout ran out and the referee moved the remaining robots.
        timed_out: bool,
    },
    /// A half ended.
    HalfEnd {
        /// 1-based half number.
        half: u32,
    },
    /// The match is over.
    FullTime,
}

/// Who put a goal in, from the ball's last touches since it was placed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum GoalCredit {
    /// The scoring team touched it last.
    Shot {
        /// The scoring team's robot.
        by: RobotId,
    },
    /// The conceding team touched it last, within [`DEFLECTION_WINDOW_S`] of a touch by the
    /// scoring team: the scorer's shot was deflected in.
    Deflection {
        /// The conceding team's robot it came off.
        off: RobotId,
    },
    /// The conceding team touched it last, with no touch by the scorer just before.
    OwnGoal {
        /// The conceding team's robot.
        by: RobotId,
    },
    /// Nobody touched the ball since it was placed.
    Untouched,
    /// The referee does not see contacts (it watches an outside simulator's frames).
    Unknown,
}

/// A conceding robot's touch that begins within this time (s) of the scorer's last touch
/// counts as a deflection rather than an own goal.
pub const DEFLECTION_WINDOW_S: f64 = 1.0;

impl GoalCredit {
    /// Credits a goal by `scorer` from the simulator's record of touches.
    pub fn from_touches(sim: &Simulator, scorer: Side) -> Self {
        let Some(last) = sim.last_touch() else {
            return GoalCredit::Untouched;
        };
        if last.robot.side == scorer {
            return GoalCredit::Shot { by: last.robot };
        }
        let window = (DEFLECTION_WINDOW_S / sim.step_dt()).round() as u64;
        match sim.team_touch(scorer) {
            Some(s) if s.last + window >= last.first => GoalCredit::Deflection { off: last.robot },
            _ => GoalCredit::OwnGoal { by: last.robot },
        }
    }

    /// The robot that touched the ball last, if any.
    pub fn last_robot(&self) -> Option<RobotId> {
        match *self {
            GoalCredit::Shot { by } | GoalCredit::OwnGoal { by } => Some(by),
            GoalCredit::Deflection { off } => Some(off),
            GoalCredit::Untouched | GoalCredit::Unknown => None,
        }
    }

    /// Short name: `shot`, `deflection`, `own_goal` or `untouched`.
    pub fn name(&self) -> &'static str {
        match self {
            GoalCredit::Shot { .. } => "shot",
            GoalCredit::Deflection { .. } => "deflection",
            GoalCredit::OwnGoal { .. } => "own_goal",
            GoalCredit::Untouched => "untouched",
            GoalCredit::Unknown => "unknown",
        }
    }
}

/// Where the match clock went (s of game time): the ball in play, stuck until the stuck-ball
/// rule stopped play, or merely slow.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ClockStats {
    /// Game time with the ball in play.
    pub play_s: f64,
    /// Game time of the stuck-ball spells that the stuck-ball rule ended with a free ball or
    /// a penalty (each spell from the timer's last restart to the call).
    pub stuck_s: f64,
    /// Game time with the ball at or below the stuck-ball speed.
    pub slow_s: f64,
    /// Calls made by the stuck-ball rule.
    pub stuck_calls: u32,
}

/// A timestamped referee decision.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RefereeEvent {
    /// Frame at which it took effect.
    pub frame: u64,
    /// Simulated time (s).
    pub time: f64,
    /// The decision.
    pub kind: RefereeEventKind,
    /// Score after the event.
    pub score: Score,
}

impl RefereeEventKind {
    /// A restart the referee sets up by placing robots and ball: kick-off, free ball, penalty
    /// or goal kick.
    pub fn is_set_piece(&self) -> bool {
        matches!(
            self,
            RefereeEventKind::KickOff { .. }
                | RefereeEventKind::FreeBall { .. }
                | RefereeEventKind::Penalty { .. }
                | RefereeEventKind::GoalKick { .. }
        )
    }
}

impl RefereeEvent {
    /// Short machine-friendly name of the event kind.
    pub fn name(&self) -> &'static str {
        match self.kind {
            RefereeEventKind::HalfStart { .. } => "half_start",
            RefereeEventKind::KickOff { .. } => "kick_off",
            RefereeEventKind::Goal { .. } => "goal",
            RefereeEventKind::FreeBall { .. } => "free_ball",
            RefereeEventKind::Penalty { .. } => "penalty",
            RefereeEventKind::GoalKick { .. } => "goal_kick",
            RefereeEventKind::PlacementDone { .. } => "placement_done",
            RefereeEventKind::HalfEnd { .. } => "half_end",
            RefereeEventKind::FullTime => "full_time",
        }
    }
}

/// A match clock as `mm:ss.cc`, rounded to the hundredth first so a clock summed from 16 ms
/// steps (59.999999… s) reads 01:00.00, not 00:60.00.
pub fn clock(t: f64) -> String {
    let cs = (t.max(0.0) * 100.0).round() as u64;
    format!("{:02}:{:02}.{:02}", cs / 6000, cs / 100 % 60, cs % 100)
}

impl fmt::Display for RefereeEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let clock = clock(self.time);
        match self.kind {
            RefereeEventKind::HalfStart { half, home_attack } => write!(
                f,
                "{clock} half {half} starts (home attacks {})",
                if home_attack == Direction::PositiveX {
                    "+x"
                } else {
                    "-x"
                }
            ),
            RefereeEventKind::KickOff { side } => write!(f, "{clock} kick-off {side}"),
            RefereeEventKind::Goal { scorer, .. } => {
                write!(f, "{clock} GOAL {scorer}, score {}", self.score)
            }
            RefereeEventKind::FreeBall { mark } => {
                write!(f, "{clock} free ball at ({:.3}, {:.3})", mark.x, mark.y)
            }
            RefereeEventKind::Penalty { kicker } => write!(f, "{clock} penalty to {kicker}"),
            RefereeEventKind::GoalKick { kicker } => write!(f, "{clock} goal kick to {kicker}"),
            RefereeEventKind::PlacementDone { timed_out } => write!(
                f,
                "{clock} robots placed{}, play resumes",
                if timed_out { " (timed out)" } else { "" }
            ),
            RefereeEventKind::HalfEnd { half } => {
                write!(f, "{clock} end of half {half}, score {}", self.score)
            }
            RefereeEventKind::FullTime => write!(f, "{clock} full time, score {}", self.score),
        }
    }
}

/// The built-in referee. Call [`Referee::start`] once, then [`Referee::update`] after every
/// simulator step; it reads the world and teleports robots and ball for set pieces.
#[derive(Debug, Clone)]
pub struct Referee {
    cfg: RefereeConfig,
    score: Score,
    half: u32,
    home_attack: Direction,
    finished: bool,
    rules: Rules,
    /// Game time (s): runs only while the ball is in play.
    game_time: f64,
    /// Play is stopped from outside (a league stop window): no clock, no fouls.
    stopped: bool,
    placing: Option<Placing>,
    clock_stats: ClockStats,
    /// Each team's set-piece plan (home, away).
    placers: [std::sync::Arc<dyn setpiece::Placer>; 2],
}

/// A set piece whose robots are still driving to their positions.
#[derive(Debug, Clone)]
struct Placing {
    targets: Vec<(RobotId, Pose)>,
    ball: Vec2,
    since: u64,
}

impl Referee {
    /// A referee for a new match; home attacks +x in the first half.
    pub fn new(cfg: RefereeConfig) -> Self {
        Referee {
            cfg: cfg.clone(),
            score: Score::default(),
            half: 1,
            home_attack: Direction::PositiveX,
            finished: false,
            rules: Rules::new(&cfg.rule_params()),
            game_time: 0.0,
            stopped: false,
            placing: None,
            clock_stats: ClockStats::default(),
            placers: [
                std::sync::Arc::new(setpiece::LeaguePlacer),
                std::sync::Arc::new(setpiece::LeaguePlacer),
            ],
        }
    }

    /// Places `side`'s robots by its own set-piece plan from now on (the league's positions
    /// until then).
    pub fn set_placer(&mut self, side: Side, placer: std::sync::Arc<dyn setpiece::Placer>) {
        self.placers[crate::rules::idx(side)] = placer;
    }

    /// Where the game clock went so far (play, stuck ball, slow ball).
    pub fn clock_stats(&self) -> ClockStats {
        self.clock_stats
    }

    /// The game clock (s): simulated time with the ball in play, stopped during placements
    /// and stop windows (VSSReferee counts its halves the same way).
    pub fn game_time(&self) -> f64 {
        self.game_time
    }

    /// Stops or resumes play from outside (a league stop window while teams place robots):
    /// while stopped the clock stands and no foul is called; resuming restarts the timers.
    pub fn set_stopped(&mut self, stopped: bool, sim: &Simulator) {
        if self.stopped && !stopped {
            self.rules.reset(self.game_time, sim.ball_state().pos);
        }
        self.stopped = stopped;
    }

    /// While a `robots` placement runs: every robot's target pose (world frame).
    pub fn placement(&self) -> Option<&[(RobotId, Pose)]> {
        self.placing.as_ref().map(|p| p.targets.as_slice())
    }

    /// Moves robots to `targets` (teleport mode) or starts a placement, and puts the ball on
    /// `ball`.
    fn arrange(&mut self, sim: &mut Simulator, targets: Vec<(RobotId, Pose)>, ball: Vec2) {
        match self.cfg.placement {
            PlacementMode::Teleport => {
                for (id, pose) in targets {
                    sim.place_robot(id, pose);
                }
            }
            PlacementMode::Robots => {
                self.placing = Some(Placing {
                    targets,
                    ball,
                    since: sim.frame(),
                })
            }
        }
        sim.place_ball(ball, Vec2::ZERO);
        self.rules.reset(self.game_time, ball);
    }

    /// One frame of a running placement: holds the ball, ends the placement when every robot
    /// is within tolerance or the timeout has passed (then moves the rest by hand).
    fn placement_step(&mut self, sim: &mut Simulator) -> Option<RefereeEvent> {
        let pl = self.placing.as_ref()?;
        sim.place_ball(pl.ball, Vec2::ZERO);
        let tol = self.cfg.placement_tolerance;
        let atol = self.cfg.placement_angle_tolerance_deg.to_radians();
        let placed = pl.targets.iter().all(|(id, t)| {
            sim.robot_state(*id).is_none_or(|s| {
                s.pose.position().distance(t.position()) < tol
                    && robosoc_geom::angle_diff(t.theta, s.pose.theta).abs() < atol
            })
        });
        let timed_out =
            (sim.frame() - pl.since) as f64 * sim.step_dt() >= self.cfg.placement_timeout;
        if !(placed || timed_out) {
            return None;
        }
        let pl = self.placing.take()?;
        for (id, pose) in pl.targets {
            sim.place_robot(id, pose);
        }
        sim.place_ball(pl.ball, Vec2::ZERO);
        self.rules.reset(self.game_time, pl.ball);
        Some(self.event(sim, RefereeEventKind::PlacementDone { timed_out: !placed }))
    }

    /// The settings.
    pub fn config(&self) -> &RefereeConfig {
        &self.cfg
    }

    /// Current score.
    pub fn score(&self) -> Score {
        self.score
    }

    /// Current half, 1-based.
    pub fn half(&self) -> u32 {
        self.half
    }

    /// True after full time.
    pub fn finished(&self) -> bool {
        self.finished
    }

    /// The world direction `side` attacks now.
    pub fn attack_direction(&self, side: Side) -> Direction {
        match side {
            Side::Home => self.home_attack,
            Side::Away => self.home_attack.flipped(),
        }
    }

    /// The team frame of `side` now (its own goal at -x).
    pub fn team_frame(&self, side: Side) -> TeamFrame {
        TeamFrame::new(self.attack_direction(side))
    }

    fn event(&self, sim: &Simulator, kind: RefereeEventKind) -> RefereeEvent {
        RefereeEvent {
            frame: sim.frame(),
            time: sim.time(),
            kind,
            score: self.score,
        }
    }

    /// Starts the match: first half, home kick-off.
    pub fn start(&mut self, sim: &mut Simulator) -> Vec<RefereeEvent> {
        let start = self.event(
            sim,
            RefereeEventKind::HalfStart {
                half: 1,
                home_attack: self.home_attack,
            },
        );
        vec![start, self.kick_off(sim, Side::Home)]
    }

    /// Places robots and ball for a kick-off by `side` and returns the event.
    pub fn kick_off(&mut self, sim: &mut Simulator, side: Side) -> RefereeEvent {
        let robots = sim.robot_ids();
        let targets = kickoff_placement(sim, &robots, side, self);
        self.arrange(sim, targets, Vec2::ZERO);
        self.event(sim, RefereeEventKind::KickOff { side })
    }

    /// Places robots and ball for a penalty kick by `kicker` (for experiments and tests).
    pub fn award_penalty(&mut self, sim: &mut Simulator, kicker: Side) -> RefereeEvent {
        let field = sim.field().clone();
        let kicker_frame = self.team_frame(kicker);
        let defender_frame = self.team_frame(kicker.other());
        // The penalty mark in front of the defenders' goal, in the kicker's frame at +x.
        let mark_team = Vec2::new(field.half_length() - field.penalty_mark_distance, 0.0);
        let mark = kicker_frame.point_to_world(mark_team);
        let hl = field.half_length();
        let robot_half = sim.params().robot.size / 2.0;
        let gap = robot_half + sim.params().ball.radius + 0.01;
        for id in sim.robot_ids() {
            let (frame, pose) = if id.side == kicker {
                let pose = if id.number == 1
                    || sim.robot_ids().iter().filter(|r| r.side == kicker).count() == 1
                {
                    Pose::new(mark_team.x - gap, 0.0, 0.0)
                } else {
                    // Everyone else waits in the kicker's own half.
                    Pose::new(-0.10, 0.15 * (id.number as f64 - 2.5), 0.0)
                };
                (kicker_frame, pose)
            } else if id.number == 0 {
                (
                    defender_frame,
                    Pose::new(-hl + robot_half + 0.005, 0.0, std::f64::consts::FRAC_PI_2),
                )
            } else {
                (
                    defender_frame,
                    Pose::new(0.30, 0.15 * (id.number as f64 - 2.5), 0.0),
                )
            };
            sim.place_robot(id, frame.pose_to_world(pose));
        }
        sim.place_ball(mark, Vec2::ZERO);
        self.rules.reset(self.game_time, mark);
        self.event(sim, RefereeEventKind::Penalty { kicker })
    }

    /// Places robots and ball for a goal kick by `kicker`: the ball at the front of its goal
    /// area (VSSReferee's rules: beside the area's corner on the ball's side), its keeper in the
    /// area, the other robots of both teams on the set-piece table's
    /// goal-kick places (which never collide with each other).
    pub fn goal_kick(&mut self, sim: &mut Simulator, kicker: Side) -> RefereeEvent {
        let robots = sim.robot_ids();
        let targets = setpiece_placement(sim, &robots, setpiece::SetPiece::GoalKick, kicker, self);
        let frame = self.team_frame(kicker);
        let spot = match self.cfg.rules {
            RuleSet::Thesis => setpiece::goal_kick_ball(sim.field()),
            RuleSet::Vssref => {
                let upper = frame.point_to_team(sim.state().ball.pos).y >= 0.0;
                setpiece::goal_kick_ball_vssref(sim.field(), sim.params().ball.radius, upper)
            }
        };
        let ball = frame.point_to_world(spot);
        self.arrange(sim, targets, ball);
        self.event(sim, RefereeEventKind::GoalKick { kicker })
    }

    /// Applies the rules to the world after a step and returns what happened.
    pub fn update(&mut self, sim: &mut Simulator) -> Vec<RefereeEvent> {
        let mut events = Vec::new();
        if self.finished {
            return events;
        }
        if self.placing.is_some() {
            events.extend(self.placement_step(sim));
            if self.placing.is_some() || !events.is_empty() {
                self.check_half(sim, &mut events);
                return events;
            }
        }
        if self.stopped {
            return events;
        }
        let dt = sim.step_dt();
        self.game_time += dt;
        self.clock_stats.play_s += dt;
        if sim.ball_state().vel.norm() <= self.cfg.stuck_speed {
            self.clock_stats.slow_s += dt;
        }
        let stuck_before = self.rules.stuck_for(self.game_time - dt);
        let field = sim.field().clone();
        let r = sim.params().ball.radius;
        let call = self
            .rules
            .check(self.game_time, &sim.state(), &field, r, self.home_attack);
        // A free ball, or a penalty for a ball stuck in an area, called as the stuck timer
        // runs out is the stuck-ball rule's.
        if matches!(
            call,
            Some(Call::FreeBall { .. }) | Some(Call::Penalty { .. })
        ) && stuck_before + dt + 1e-9 >= self.cfg.stuck_time
        {
            self.clock_stats.stuck_s += stuck_before + dt;
            self.clock_stats.stuck_calls += 1;
        }
        if let Some(Call::Goal { scorer }) = call {
            match scorer {
                Side::Home => self.score.home += 1,
                Side::Away => self.score.away += 1,
            }
            let credit = GoalCredit::from_touches(sim, scorer);
            events.push(self.event(sim, RefereeEventKind::Goal { scorer, credit }));
            events.push(self.kick_off(sim, scorer.other()));
            return events;
        }

        if self.check_half(sim, &mut events) {
            return events;
        }

        match call {
            Some(Call::FreeBall { mark }) => events.push(self.free_ball_at(sim, mark)),
            Some(Call::Penalty { kicker }) => events.push(self.award_penalty(sim, kicker)),
            Some(Call::GoalKick { kicker }) => events.push(self.goal_kick(sim, kicker)),
            _ => {}
        }
        events
    }

    /// Ends the half when its time is up (full time after the last); true when it did.
    fn check_half(&mut self, sim: &mut Simulator, events: &mut Vec<RefereeEvent>) -> bool {
        if self.game_time + 1e-9 < self.half as f64 * self.cfg.half_duration {
            return false;
        }
        self.placing = None;
        events.push(self.event(sim, RefereeEventKind::HalfEnd { half: self.half }));
        if self.half >= self.cfg.halves {
            self.finished = true;
            events.push(self.event(sim, RefereeEventKind::FullTime));
            return true;
        }
        self.half += 1;
        if self.cfg.swap_sides_at_half {
            self.home_attack = self.home_attack.flipped();
        }
        events.push(self.event(
            sim,
            RefereeEventKind::HalfStart {
                half: self.half,
                home_attack: self.home_attack,
            },
        ));
        let side = if self.half.is_multiple_of(2) {
            Side::Away
        } else {
            Side::Home
        };
        events.push(self.kick_off(sim, side));
        true
    }

    /// Places the ball on the free-ball mark of the quadrant containing `near`, one robot of each
    /// team `free_ball_distance` away on its own side, and moves other robots clear.
    pub fn free_ball(&mut self, sim: &mut Simulator, near: Vec2) -> RefereeEvent {
        let m = sim.field().free_ball_mark;
        let mark = Vec2::new(m.x.copysign(near.x), m.y.copysign(near.y));
        self.free_ball_at(sim, mark)
    }

    /// A free ball on `mark` (see [`Referee::free_ball`]).
    fn free_ball_at(&mut self, sim: &mut Simulator, mark: Vec2) -> RefereeEvent {
        let field = sim.field().clone();
        let d = self.cfg.free_ball_distance;
        let ids = sim.robot_ids();
        let states: Vec<_> = ids.iter().filter_map(|&id| sim.robot_state(id)).collect();
        let mut targets = Vec::new();
        for side in [Side::Home, Side::Away] {
            let sign = self.attack_direction(side).sign();
            let team: Vec<_> = states.iter().filter(|s| s.id.side == side).collect();
            // The goalkeeper (number 0) stays in goal unless it is the only robot.
            let taker = team
                .iter()
                .filter(|s| s.id.number != 0 || team.len() == 1)
                .min_by(|a, b| {
                    let da = a.pose.position().distance(mark);
                    let db = b.pose.position().distance(mark);
                    da.total_cmp(&db).then(a.id.cmp(&b.id))
                });
            let Some(taker) = taker else { continue };
            // The taker's pose comes from the set-piece table the teams also use.
            let frame = self.team_frame(side);
            let sizes = setpiece::Sizes {
                robot: sim.params().robot.size,
                ball: sim.params().ball.radius,
                free_ball_distance: d,
            };
            let at = frame.point_to_team(mark);
            let pose = match self.cfg.rules {
                RuleSet::Thesis => setpiece::free_ball_taker(at, sizes),
                RuleSet::Vssref => setpiece::free_ball_taker_angled(at, sizes),
            };
            targets.push((taker.id, frame.pose_to_world(pose)));
            for s in &team {
                if s.id == taker.id {
                    continue;
                }
                let p = s.pose.position();
                if p.distance(mark) < d + 0.05 {
                    // Step back towards the own goal, keeping the lateral position.
                    let x = (mark.x - sign * (d + 0.15))
                        .clamp(-field.half_length() + 0.05, field.half_length() - 0.05);
                    targets.push((s.id, Pose::new(x, p.y, s.pose.theta)));
                }
            }
        }
        self.arrange(sim, targets, mark);
        self.event(sim, RefereeEventKind::FreeBall { mark })
    }
}

/// Kick-off positions (world frame) for every robot, `side` taking the kick-off: each team's
/// poses from the one set-piece table the teams also answer an outside referee with
/// ([`robosoc_types::setpiece`]): robot 0 keeps goal, the kicker stands just behind the ball,
/// everyone else waits outside the centre circle in its own half.
pub fn kickoff_placement(
    sim: &Simulator,
    robots: &[RobotId],
    side: Side,
    referee: &Referee,
) -> Vec<(RobotId, Pose)> {
    setpiece_placement(sim, robots, setpiece::SetPiece::KickOff, side, referee)
}

/// Every robot's pose (world frame) for `piece` awarded to `side`, from the set-piece table.
fn setpiece_placement(
    sim: &Simulator,
    robots: &[RobotId],
    piece: setpiece::SetPiece,
    side: Side,
    referee: &Referee,
) -> Vec<(RobotId, Pose)> {
    let sizes = setpiece::Sizes {
        robot: sim.params().robot.size,
        ball: sim.params().ball.radius,
        free_ball_distance: referee.cfg.free_ball_distance,
    };
    let mut out = Vec::with_capacity(robots.len());
    for t in [Side::Home, Side::Away] {
        let frame = referee.team_frame(t);
        let numbers: Vec<u8> = robots
            .iter()
            .filter(|r| r.side == t)
            .map(|r| r.number)
            .collect();
        let poses = referee.placers[crate::rules::idx(t)].poses(
            piece,
            t == side,
            &numbers,
            sim.field(),
            sizes,
        );
        for (n, pose) in poses {
            out.push((RobotId::new(t, n), frame.pose_to_world(pose)));
        }
    }
    out
}
