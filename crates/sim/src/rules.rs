//! The rules that stop play, on the world alone (no simulator), so the built-in referee and the
//! headless league referee (`robosoc referee`, on FIRASim's world) call the same fouls.
//!
//! The default rule set is the league's: VSSSLeague/VSSReferee's checkers and constants
//! (`src/constants/constants.json`: `ballMinSpeedForStuck` 0.1 m/s, `stuckedBallTime` 5 s,
//! `ballInAreaMaxTime` 3 s, near-ball distance 1.5 × the 0.075 m robot) —
//!
//! - **goal**: the whole ball past a goal line between the posts; the conceding team kicks off;
//! - **stuck ball**: the ball at ≤ 0.1 m/s for 5 s (the timer restarts when it moves into or
//!   out of a goal area) is a free ball on its quadrant's mark; stuck inside a team's goal area
//!   it is a penalty against that team, unless both teams have a robot within 0.1125 m of it;
//! - **two defenders**: two or more robots of a team in their own goal area with the ball there
//!   for 3 s is a penalty for the opponents;
//! - **two attackers**: two or more robots of a team in the opponents' goal area with the ball
//!   there for 3 s is a goal kick for the defenders.
//!
//! The `thesis` rule set keeps robosoc's original referee: goals, and a free ball when the ball
//! stays within `stuck_radius` for `stuck_time`.

use robosoc_geom::{Direction, FieldGeometry, Side, Vec2, WorldState};
use serde::{Deserialize, Serialize};

/// Which rules the referee applies.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum RuleSet {
    /// The VSSS league's referee (VSSReferee): stuck ball, area fouls, goal kicks.
    #[default]
    Vssref,
    /// robosoc's original referee: goals and a free ball when the ball stays put.
    Thesis,
}

impl RuleSet {
    /// Names accepted in configurations.
    pub const NAMES: [&'static str; 2] = ["vssref", "thesis"];

    /// The name used in configurations.
    pub fn name(self) -> &'static str {
        match self {
            RuleSet::Vssref => "vssref",
            RuleSet::Thesis => "thesis",
        }
    }
}

/// The thresholds the rules use (the referee's settings of the same names).
#[derive(Debug, Clone, PartialEq)]
pub struct RuleParams {
    /// The rule set.
    pub rules: RuleSet,
    /// Stuck-ball time (s).
    pub stuck_time: f64,
    /// Radius the ball must leave to count as moving (m; thesis rules).
    pub stuck_radius: f64,
    /// Speed at or below which the ball is stuck (m/s; vssref rules).
    pub stuck_speed: f64,
    /// Time two defenders or attackers may stay in a goal area with the ball (s).
    pub area_time: f64,
    /// Both teams this close to a ball stuck in an area make it a free ball (m).
    pub near_ball: f64,
}

/// A decision that stops play.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Call {
    /// `scorer` scored.
    Goal {
        /// The team that scored.
        scorer: Side,
    },
    /// A free ball on the mark of the ball's quadrant.
    FreeBall {
        /// The mark (m, world frame).
        mark: Vec2,
    },
    /// A penalty kick for `kicker`.
    Penalty {
        /// The team that kicks.
        kicker: Side,
    },
    /// A goal kick for `kicker` (the defending team).
    GoalKick {
        /// The team that kicks.
        kicker: Side,
    },
}

/// Where the ball is, for the stuck-ball timer: in a team's goal area or outside both.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum BallZone {
    Outside,
    Area(Side),
}

/// The rules' timers between calls.
#[derive(Debug, Clone)]
pub struct Rules {
    cfg: RuleParams,
    stuck_anchor: Vec2,
    stuck_since: f64,
    zone: BallZone,
    two_defenders: [Option<f64>; 2],
    two_attackers: [Option<f64>; 2],
}

/// A team's slot in per-team arrays (home, away).
pub(crate) fn idx(s: Side) -> usize {
    match s {
        Side::Home => 0,
        Side::Away => 1,
    }
}

/// The goal a team defends: its x sign (−1 when it attacks +x).
fn own_goal_sign(side: Side, home_attack: Direction) -> f64 {
    let attack = match side {
        Side::Home => home_attack,
        Side::Away => home_attack.flipped(),
    };
    -attack.sign()
}

/// VSSReferee's goal-area test: beyond the area's front line on that side and within its
/// width (no outer limit, so the goal itself counts).
pub fn in_goal_area(field: &FieldGeometry, p: Vec2, goal_sign: f64) -> bool {
    p.x * goal_sign > field.half_length() - field.goal_area_depth
        && p.y.abs() < field.goal_area_width / 2.0
}

/// The free-ball mark of the quadrant containing `p` (absolute coordinates, as VSSReferee:
/// x ≤ 0 counts as the left half, y ≤ 0 as the bottom).
pub fn quadrant_mark(field: &FieldGeometry, p: Vec2) -> Vec2 {
    let m = field.free_ball_mark;
    Vec2::new(
        if p.x > 0.0 { m.x } else { -m.x },
        if p.y > 0.0 { m.y } else { -m.y },
    )
}

impl Rules {
    /// Rules with these thresholds (a referee's: `RefereeConfig::rule_params`).
    pub fn new(cfg: &RuleParams) -> Self {
        Rules {
            cfg: cfg.clone(),
            stuck_anchor: Vec2::ZERO,
            stuck_since: 0.0,
            zone: BallZone::Outside,
            two_defenders: [None; 2],
            two_attackers: [None; 2],
        }
    }

    /// How long the stuck-ball timer has run at `now` (s): the ball slow (or, under the
    /// thesis's rules, within the stuck radius) and in the same zone since then.
    pub fn stuck_for(&self, now: f64) -> f64 {
        (now - self.stuck_since).max(0.0)
    }

    /// Restarts every timer (VSSReferee resets its checkers after each command it sends).
    pub fn reset(&mut self, now: f64, ball: Vec2) {
        self.stuck_anchor = ball;
        self.stuck_since = now;
        self.zone = BallZone::Outside;
        self.two_defenders = [None; 2];
        self.two_attackers = [None; 2];
    }

    /// Applies the rules to the world at game time `now` (s, the clock that runs only in
    /// play); `home_attack` is the direction the home team attacks.
    pub fn check(
        &mut self,
        now: f64,
        world: &WorldState,
        field: &FieldGeometry,
        ball_radius: f64,
        home_attack: Direction,
    ) -> Option<Call> {
        let ball = world.ball.pos;
        // Goal: the whole ball past the goal line, between the posts.
        if ball.x.abs() > field.half_length() + ball_radius && ball.y.abs() < field.goal_width / 2.0
        {
            let into = if ball.x > 0.0 {
                Direction::PositiveX
            } else {
                Direction::NegativeX
            };
            let scorer = if home_attack == into {
                Side::Home
            } else {
                Side::Away
            };
            return Some(Call::Goal { scorer });
        }
        match self.cfg.rules {
            RuleSet::Thesis => self.thesis_stuck(now, ball, field),
            RuleSet::Vssref => self.vssref(now, world, field, home_attack),
        }
    }

    fn thesis_stuck(&mut self, now: f64, ball: Vec2, field: &FieldGeometry) -> Option<Call> {
        if ball.distance(self.stuck_anchor) > self.cfg.stuck_radius {
            self.stuck_anchor = ball;
            self.stuck_since = now;
            None
        } else if now - self.stuck_since >= self.cfg.stuck_time - 1e-9 {
            let m = field.free_ball_mark;
            Some(Call::FreeBall {
                mark: Vec2::new(m.x.copysign(ball.x), m.y.copysign(ball.y)),
            })
        } else {
            None
        }
    }

    fn vssref(
        &mut self,
        now: f64,
        world: &WorldState,
        field: &FieldGeometry,
        home_attack: Direction,
    ) -> Option<Call> {
        let ball = world.ball.pos;
        let area_of = |side: Side| own_goal_sign(side, home_attack);
        let zone = [Side::Home, Side::Away]
            .into_iter()
            .find(|&s| in_goal_area(field, ball, area_of(s)))
            .map_or(BallZone::Outside, BallZone::Area);

        // Area fouls: two robots of a team in a goal area with the ball, held for area_time.
        for side in [Side::Home, Side::Away] {
            let own = area_of(side);
            let count = |sign: f64| {
                world
                    .robots
                    .iter()
                    .filter(|r| r.id.side == side && in_goal_area(field, r.pose.position(), sign))
                    .count()
            };
            let defending = zone == BallZone::Area(side) && count(own) >= 2;
            let attacking = zone == BallZone::Area(side.other()) && count(-own) >= 2;
            let d = &mut self.two_defenders[idx(side)];
            *d = if defending {
                Some(d.unwrap_or(now))
            } else {
                None
            };
            let a = &mut self.two_attackers[idx(side)];
            *a = if attacking {
                Some(a.unwrap_or(now))
            } else {
                None
            };
        }
        let held = |t: Option<f64>| t.is_some_and(|t| now - t >= self.cfg.area_time - 1e-9);
        for side in [Side::Home, Side::Away] {
            if held(self.two_attackers[idx(side)]) {
                return Some(Call::GoalKick {
                    kicker: side.other(),
                });
            }
            if held(self.two_defenders[idx(side)]) {
                return Some(Call::Penalty {
                    kicker: side.other(),
                });
            }
        }

        // Stuck ball: slow for stuck_time; the timer restarts when the ball changes zone.
        let slow = world.ball.vel.norm() <= self.cfg.stuck_speed;
        if !slow || zone != self.zone {
            self.zone = zone;
            self.stuck_since = now;
            return None;
        }
        if now - self.stuck_since < self.cfg.stuck_time - 1e-9 {
            return None;
        }
        let mark = quadrant_mark(field, ball);
        match zone {
            BallZone::Outside => Some(Call::FreeBall { mark }),
            BallZone::Area(defender) => {
                let near = |side: Side| {
                    world.robots.iter().any(|r| {
                        r.id.side == side && r.pose.position().distance(ball) <= self.cfg.near_ball
                    })
                };
                if near(Side::Home) && near(Side::Away) {
                    Some(Call::FreeBall { mark })
                } else {
                    Some(Call::Penalty {
                        kicker: defender.other(),
                    })
                }
            }
        }
    }
}
