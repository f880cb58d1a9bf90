//! The `stbc` team: the thesis's machines wired into a [`Strategy`] — the Appendix A goalkeeper
//! (robot 0), role selection between the field robots (Table 4.5), each field robot's defender
//! or attacker zone machine with back-off, and CShoot for the kicking states.
//!
//! The machines work in the thesis frame (cm, home goal line at x = 0, y from 0 to W, velocities
//! in cm/frame, degrees); this adapter converts the team frame (SI, centre origin, own goal at
//! −x) at the edge.
//!
//! More than two field robots (5 v 5): the field robots are ordered by y each cycle; the upper
//! half take robot 1's role (the y > Y_HALF side), the lower half robot 2's — the thesis says
//! the scheme generalises but does not say how (documented choice).
//!
//! Where the thesis leaves a gap the adapter adds, each measured with `robosoc experiment
//! strength` (see BENCHMARKS.md): one kicker per cycle enforced after the zone machines; every
//! positioning routed round the ball and the other robots by Fig 4.17's side positions; a
//! robot at its behind position turns an end to the ball (CShoot's "well oriented"); a
//! defender plays a corner ball behind L1L2 that the keeper cannot clear; an attacker plays a
//! ball beyond U1U2 in front of the opponent goal; the keeper slides along its ±90° axis and
//! waits on the bisector of the goal mouth (`positioning = "thesis"` restores Appendix A).
//! Penalty mode runs from the referee's penalty award until the kick is taken.

use crate::cshoot::{self, behind_position, shoot_inputs};
use crate::goalie::{Goalie, GoalieCommand, GoalieField, GoalieInput, GoalieParams};
use crate::moves::{keeper_heading, spin_towards};
use crate::params::{Approach, StbcParams};
use crate::restart::{self, FirstAction, Restart};
use crate::roles::{Role, RoleSelector};
use crate::stbc::{join_paths, StateMachine};
use crate::strategy::{GameEvent, Strategy, TeamContext};
use crate::zones::{self, position_cost, ZoneCtx};
use crate::Error;
use robosoc_geom::{normalize_angle, RobotId, Vec2, WheelSpeeds, FRAME_DT};
use robosoc_motion::Intent;
use robosoc_types::Decision;

struct FieldRobot {
    id: RobotId,
    role: Option<Role>,
    /// When the role last changed (s of the tracked world's clock).
    role_since: f64,
    zone: StateMachine<ZoneCtx>,
    shoot: StateMachine<cshoot::ShootCtx>,
    /// Since when it has been told to move but stayed where it was (s), and that place and
    /// heading.
    stalled_since: Option<(f64, Vec2, f64)>,
    /// An unjamming drive and when it ends (s).
    unjam: Option<(f64, WheelSpeeds)>,
}

/// The thesis team.
pub struct StbcTeam {
    name: &'static str,
    params: StbcParams,
    goalie: Option<Goalie>,
    roles: Option<RoleSelector>,
    /// The field robots covering the upper half last cycle (for the swap hysteresis).
    upper: Vec<RobotId>,
    robots: Vec<FieldRobot>,
    /// Penalty against us: (ball position when first seen in cm, frames since the award).
    penalty: Option<(Option<(f64, f64)>, u32)>,
    /// Since when the ball has been slower than [`SLOW_BALL`] (s).
    slow_since: Option<f64>,
    /// Our penalty kick, as `penalty`: (ball mark in cm, frames since the award).
    penalty_kick: Option<(Option<(f64, f64)>, u32)>,
    /// The set-piece plan's first action after a restart.
    first: FirstAction,
}

/// How far (cm, centre to centre) a robot keeps off the ball on its way past it: half its
/// diagonal and the ball's radius, 7.4 cm on the thesis's robot, and a margin.
const BALL_CLEAR: f64 = 12.0;

/// A penalty is aimed at least this far inside the post (cm).
const PENALTY_POST_MARGIN: f64 = 6.0;

/// Counts a set piece's frames from its award until the kick is taken (the ball 30 cm off its
/// mark) or 5 s have passed; true while it lasts.
fn set_piece_running(state: &mut Option<(Option<(f64, f64)>, u32)>, b: (f64, f64)) -> bool {
    match state {
        Some((mark, frames)) => {
            let m = *mark.get_or_insert(b);
            *frames += 1;
            let taken = (b.0 - m.0).hypot(b.1 - m.1) > 30.0 || *frames > 300;
            if taken {
                *state = None;
            }
            !taken
        }
        None => false,
    }
}

/// VSSReferee's stuck-ball speed (m/s): the ball at or below it counts towards a free ball.
const SLOW_BALL: f64 = 0.1;

impl StbcTeam {
    /// A team in S0 everywhere.
    pub fn new(params: StbcParams) -> Self {
        Self::named("stbc", params)
    }

    /// A team in S0 everywhere under a registered name (`stbc-thesis` plays
    /// [`StbcParams::thesis`]).
    pub fn named(name: &'static str, params: StbcParams) -> Self {
        StbcTeam {
            name,
            params,
            goalie: None,
            roles: None,
            upper: Vec::new(),
            robots: Vec::new(),
            penalty: None,
            slow_since: None,
            penalty_kick: None,
            first: FirstAction::default(),
        }
    }

    /// The parameter set in use.
    pub fn params(&self) -> &StbcParams {
        &self.params
    }

    /// Replaces the parameter set while playing; the machines keep their states and the new
    /// lines apply from the next cycle (the goalkeeper's constants are rebuilt).
    pub fn set_params(&mut self, params: StbcParams) -> Result<(), Error> {
        params.validate()?;
        if params.goalie != self.params.goalie {
            self.goalie = None;
        }
        self.params = params;
        Ok(())
    }

    /// Total transitions of every machine (chattering shows here).
    pub fn transitions(&self) -> u64 {
        self.goalie
            .as_ref()
            .map_or(0, |g| g.machine().transitions())
            + self.roles.as_ref().map_or(0, |r| r.machine().transitions())
            + self
                .robots
                .iter()
                .map(|r| r.zone.transitions() + r.shoot.transitions())
                .sum::<u64>()
    }
}

/// Team frame (m, centre origin) ↔ thesis frame (cm, corner origin).
#[derive(Debug, Clone, Copy)]
struct Frame {
    hl: f64,
    hw: f64,
}

impl Frame {
    fn cm(&self, p: Vec2) -> (f64, f64) {
        ((p.x + self.hl) * 100.0, (p.y + self.hw) * 100.0)
    }
    fn m(&self, p: (f64, f64)) -> Vec2 {
        Vec2::new(p.0 / 100.0 - self.hl, p.1 / 100.0 - self.hw)
    }
}

/// The next waypoint towards `t` round the nearest obstacle in the way (Fig 4.17's side
/// position; the ball and every other robot are obstacles).
fn route(
    me: (f64, f64),
    t: (f64, f64),
    obstacles: &[(f64, f64)],
    p: crate::avoid::AvoidParams,
) -> (f64, f64) {
    let c = crate::avoid::AvoidCtx {
        p,
        ..crate::avoid::AvoidCtx::new(me, t, obstacles.to_vec())
    };
    match crate::avoid::blocking(&c, p.in_way) {
        Some(o) => crate::avoid::side_position(me, t, o, p.side_offset),
        None => t,
    }
}

/// How far beside the goal mouth (cm) an attacker still plays a ball beyond U1U2.
const L_FRONT_MARGIN: f64 = 10.0;
/// The keeper's clearing area in x (cm): a defender leaves balls there to the keeper.
const CLEAR_X: f64 = 18.0;
/// Least cosine between the robot→ball direction and +x for a clearance.
const CLEAR_MIN_UPFIELD: f64 = 0.5;
/// Attackers clear too while the ball is below this fraction of the length.
const CLEAR_ATTACKER_X: f64 = 0.5;

fn clamp_in(p: (f64, f64), length: f64, width: f64, half: f64) -> (f64, f64) {
    (
        p.0.clamp(half, length - half),
        p.1.clamp(half, width - half),
    )
}

impl Strategy for StbcTeam {
    fn name(&self) -> &str {
        self.name
    }

    fn reset(&mut self) {
        self.goalie = None;
        self.roles = None;
        self.robots.clear();
        self.upper.clear();
        self.penalty = None;
        self.slow_since = None;
        self.penalty_kick = None;
        self.first = FirstAction::default();
    }

    fn on_event(&mut self, event: GameEvent) {
        match event {
            // A free kick is taken, like a penalty, from the penalty mark.
            GameEvent::Penalty { ours: false } | GameEvent::FreeKick { ours: false } => {
                self.penalty = Some((None, 0))
            }
            GameEvent::Penalty { ours: true } | GameEvent::FreeKick { ours: true } => {
                self.penalty_kick = Some((None, 0))
            }
            _ => {}
        }
        self.first.on_event(event);
    }

    fn set_params_toml(&mut self, toml: &str) -> Result<(), Error> {
        self.set_params(StbcParams::from_toml(toml)?)
    }

    fn placement(&self) -> crate::placement::AutoPlacement {
        let r = self.params.resolve(150.0, 130.0);
        crate::placement::AutoPlacement::new(r.formation, r.avoid)
    }

    fn params_toml(&self) -> String {
        self.params.to_toml()
    }

    fn decide(&mut self, ctx: &TeamContext<'_>) -> Vec<Decision> {
        let f = ctx.field;
        let fr = Frame {
            hl: f.length / 2.0,
            hw: f.width / 2.0,
        };
        let (length, width) = (f.length * 100.0, f.width * 100.0);
        let rw = ctx.robot_size * 100.0;
        let y_half = width / 2.0;
        let target = (length, y_half);
        let mut out = Vec::with_capacity(ctx.robots.len());
        let Some(ball) = ctx.world.ball else {
            return ctx
                .robots
                .iter()
                .map(|&id| Decision {
                    id,
                    intent: Intent::Stop,
                    state_path: "Stbc/NoBall".into(),
                })
                .collect();
        };
        let b = fr.cm(ball.pos);
        let res = self.params.resolve(length, width);
        let plays = self.params.plays;
        let now = ctx.world.time;
        if ball.vel.norm() >= SLOW_BALL {
            self.slow_since = None;
        }
        let slow_for = now - *self.slow_since.get_or_insert(now);
        // Penalty mode lasts until the kick is taken (the ball 30 cm off its mark) or 5 s.
        let penalty_against = set_piece_running(&mut self.penalty, b);
        // Our penalty (robosoc's plan): aimed to the side away from their keeper, the opponent
        // nearest their goal — the centre of the goal is where a keeper stands.
        let penalty_ours = set_piece_running(&mut self.penalty_kick, b);
        let target = if penalty_ours && plays.penalty_corner {
            let goal = Vec2::new(f.length / 2.0, 0.0);
            let keeper_y = ctx
                .world
                .robots
                .iter()
                .filter(|r| r.id.side != ctx.side)
                .min_by(|a, b| {
                    a.pose
                        .position()
                        .distance(goal)
                        .total_cmp(&b.pose.position().distance(goal))
                })
                .map_or(y_half, |r| fr.cm(r.pose.position()).1);
            let off = plays
                .penalty_aim_cm
                .min(f.goal_width * 50.0 - PENALTY_POST_MARGIN);
            (
                length,
                if keeper_y >= y_half {
                    y_half - off
                } else {
                    y_half + off
                },
            )
        } else {
            target
        };
        let bv = (ball.vel.x * 100.0 * FRAME_DT, ball.vel.y * 100.0 * FRAME_DT);
        let pose = |id: RobotId| ctx.world.robot(id).map(|r| r.pose);
        // Goalkeeper: robot 0.
        let keeper_id = ctx.robots.first().copied();
        let field_ids: Vec<RobotId> = ctx.robots.iter().skip(1).copied().collect();
        if let Some(kid) = keeper_id {
            let g = self.goalie.get_or_insert_with(|| {
                let ga = (f.goal_area_depth * 100.0, y_half - f.goal_area_width * 50.0);
                Goalie::new(
                    &GoalieField {
                        length,
                        width,
                        nearpoint: ga,
                    },
                    GoalieParams {
                        robot_width: rw,
                        ..self.params.goalie.clone()
                    },
                )
            });
            match pose(kid) {
                Some(kp) => {
                    let inp = GoalieInput {
                        ball: b,
                        ball_vel: bv,
                        keeper: fr.cm(kp.position()),
                        keeper_deg: kp.theta.to_degrees(),
                        teammates: field_ids
                            .iter()
                            .filter_map(|&id| pose(id).map(|p| fr.cm(p.position())))
                            .collect(),
                        penalty_against,
                        clicked_y: None,
                    };
                    let (cmd, path) = g.step(inp);
                    let heading = keeper_heading(kp.theta);
                    let intent = match cmd {
                        GoalieCommand::Turn => Intent::Face { angle: heading },
                        GoalieCommand::Position { target, .. } => {
                            // The keeper slides along its ±90° axis: a small error across it
                            // (a few cm of vision offset) is not worth turning away from the
                            // goal line for, so only the along-axis part is driven until the
                            // cross error exceeds 4 cm, and a keeper turned more than 30° off
                            // its axis turns back first.
                            let t = fr.m(target);
                            let d = t - kp.position();
                            let u = Vec2::new(kp.theta.cos(), kp.theta.sin());
                            let along = d.x * u.x + d.y * u.y;
                            let across = (d.x * u.y - d.y * u.x).abs();
                            let off_axis = normalize_angle(kp.theta - heading).abs();
                            if off_axis > 30f64.to_radians() && d.norm() < 0.10 {
                                Intent::Face { angle: heading }
                            } else if across < 0.04 {
                                Intent::GoToPose {
                                    target: kp.position() + u * along,
                                    heading,
                                    final_speed: 0.0,
                                }
                            } else {
                                Intent::GoToPose {
                                    target: t,
                                    heading,
                                    final_speed: 0.0,
                                }
                            }
                        }
                    };
                    // Keeper clear (robosoc's play): a slow ball at the keeper's body, or one
                    // going away, is spun out to the side and upfield — the spin's push always
                    // points away from the goal centre, so the keeper never pushes the ball
                    // towards its own goal as a drive along the line can.
                    let at_body = ball.pos.distance(kp.position())
                        < ctx.robot_size / 2.0 + ctx.ball_radius + 0.025;
                    let calm = ball.vel.norm() < 0.3 || ball.vel.x > 0.0;
                    // A ball between the keeper and its goal line: any drive along the line
                    // would push it in, so the keeper lets a moving ball come to it, goes to a
                    // still one, and spins it out at its body.
                    let behind = ball.pos.x < kp.x - 0.01 && ball.pos.distance(kp.position()) < 0.2;
                    let (intent, path) = if plays.keeper_clear && behind && !at_body {
                        if ball.vel.norm() < SLOW_BALL {
                            (
                                Intent::GoTo {
                                    target: ball.pos,
                                    speed: 0.4,
                                },
                                format!("{path}/BallBehind/Fetch"),
                            )
                        } else {
                            (Intent::Stop, format!("{path}/BallBehind/Wait"))
                        }
                    } else if plays.keeper_clear
                        && at_body
                        && (calm || behind)
                        && ball.pos.x < -f.half_length() + 0.4
                    {
                        (
                            // Upfield, and out to its side of the field for a ball in front.
                            Intent::Wheels(spin_towards(
                                kp.position(),
                                ball.pos,
                                Vec2::new(1.0, 0.5f64.copysign(ball.pos.y)),
                                plays.spin_speed,
                            )),
                            format!("{path}/SpinClear"),
                        )
                    } else {
                        (intent, path)
                    };
                    out.push(Decision {
                        id: kid,
                        intent,
                        state_path: format!("Stbc/{path}"),
                    });
                }
                None => out.push(Decision {
                    id: kid,
                    intent: Intent::Stop,
                    state_path: "Stbc/Goalie/Unseen".into(),
                }),
            }
        }
        // Role selection for the field robots.
        let rp = res.roles;
        let sel = self.roles.get_or_insert_with(|| RoleSelector::new(rp));
        sel.params = rp;
        let ((r1, r2), _) = sel.step(b);
        let roles_path = sel.machine().path();
        // Rank by height; last cycle's upper robots keep half the margin in hand, so two
        // robots side by side do not trade roles at every step.
        let margin = rp.swap_margin / 100.0;
        let mut ordered: Vec<(RobotId, f64)> = field_ids
            .iter()
            .map(|&id| {
                let y = pose(id).map_or(0.0, |p| p.y);
                let bias = if margin == 0.0 || self.upper.is_empty() {
                    0.0
                } else if self.upper.contains(&id) {
                    margin / 2.0
                } else {
                    -margin / 2.0
                };
                (id, y + bias)
            })
            .collect();
        ordered.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
        let upper = ordered.len().div_ceil(2);
        self.upper = ordered[..upper].iter().map(|(id, _)| *id).collect();
        let (def, off) = (res.defence, res.offence);
        // Evaluate in id order; each robot sees the state its teammates were given this cycle.
        let mut kicking: Vec<(RobotId, f64)> = Vec::new();
        let prev_kicking: Vec<RobotId> = self
            .robots
            .iter()
            .filter(|r| r.zone.state() == zones::state::KICK)
            .map(|r| r.id)
            .collect();
        let mut evaluated: Vec<RobotId> = Vec::new();
        let nearest = field_ids
            .iter()
            .filter_map(|&id| pose(id).map(|p| (id, p.position().distance(ball.pos))))
            .min_by(|a, b| a.1.total_cmp(&b.1))
            .map(|(id, _)| id);
        let mut ids = field_ids.clone();
        ids.sort();
        for id in ids {
            let rank = ordered.iter().position(|(r, _)| *r == id).unwrap_or(0);
            let role = if rank < upper { r1 } else { r2 };
            let k = match self.robots.iter().position(|r| r.id == id) {
                Some(k) => k,
                None => {
                    self.robots.push(FieldRobot {
                        id,
                        role: None,
                        role_since: ctx.world.time,
                        zone: zones::defence(),
                        shoot: cshoot::machine(),
                        stalled_since: None,
                        unjam: None,
                    });
                    self.robots.len() - 1
                }
            };
            let Some(p) = pose(id) else {
                out.push(Decision {
                    id,
                    intent: Intent::Stop,
                    state_path: format!("Stbc/{roles_path}/Unseen"),
                });
                continue;
            };
            let me = fr.cm(p.position());
            let fr_robot = &mut self.robots[k];
            // A role is kept at least `min_role_s` (robosoc's bound on role flips).
            let role = match fr_robot.role {
                Some(old)
                    if old != role
                        && ctx.world.time - fr_robot.role_since < self.params.roles.min_role_s =>
                {
                    old
                }
                _ => role,
            };
            // A role change resets the robot's behaviour machines (spec §2.6).
            if fr_robot.role != Some(role) {
                fr_robot.role_since = ctx.world.time;
                fr_robot.zone = match role {
                    Role::D => zones::defence(),
                    Role::A => zones::offence(),
                };
                fr_robot.shoot = cshoot::machine();
                fr_robot.role = Some(role);
            }
            let zp = match role {
                Role::D => def,
                Role::A => off,
            };
            let c_self = position_cost(me, b, target);
            let mate = field_ids
                .iter()
                .filter(|m| **m != id)
                .filter_map(|&m| {
                    pose(m).map(|q| (m, position_cost(fr.cm(q.position()), b, target)))
                })
                .min_by(|a, b| a.1.total_cmp(&b.1));
            let mate_kicking = mate
                .map(|(m, _)| {
                    if evaluated.contains(&m) {
                        kicking.iter().any(|(k, _)| *k == m)
                    } else {
                        prev_kicking.contains(&m)
                    }
                })
                .unwrap_or(false);
            let mut zc = ZoneCtx {
                p: zp,
                ball_x: b.0,
                cost_self: c_self,
                cost_mate: mate.map_or(f64::INFINITY, |m| m.1),
                mate_kicking,
                self_id_lower: mate.is_none_or(|(m, _)| id < m),
            };
            let before = fr_robot.zone.state();
            fr_robot.zone.step(&mut zc);
            // A robot that has just entered its kicking zone while a better-placed teammate is
            // already kicking backs off at once rather than one cycle later.
            if before != zones::state::KICK
                && fr_robot.zone.state() == zones::state::KICK
                && zones::yield_to_mate(&zc)
            {
                fr_robot.zone.set_state(zones::state::BO);
            }
            if fr_robot.zone.state() != before {
                fr_robot.shoot = cshoot::machine();
            }
            let zstate = fr_robot.zone.state();
            let obstacles: Vec<(f64, f64)> = std::iter::once(b)
                .chain(
                    ctx.world
                        .robots
                        .iter()
                        .filter(|r| r.id != id)
                        .map(|r| fr.cm(r.pose.position())),
                )
                .collect();
            let sgn = |v: f64| if v >= 0.0 { 1.0 } else { -1.0 };
            let face_ball = |from: (f64, f64)| (b.1 - from.1).atan2(b.0 - from.0);
            // Every positioning goes round the ball and the other robots (Fig 4.17).
            let avoid_p = res.avoid;
            let go = |t: (f64, f64), heading: f64| Intent::GoToPose {
                target: fr.m(clamp_in(
                    route(
                        me,
                        clamp_in(
                            if plays.ball_detour {
                                crate::avoid::ball_detour(me, t, b, BALL_CLEAR)
                            } else {
                                t
                            },
                            length,
                            width,
                            rw / 2.0,
                        ),
                        &obstacles,
                        avoid_p,
                    ),
                    length,
                    width,
                    rw / 2.0,
                )),
                heading,
                final_speed: 0.0,
            };
            // Our addition, measured: a defender whose ball is behind L1L2 but outside the
            // keeper's clearing area (a corner) kicks it out instead of waiting in SG, unless a
            // teammate is already kicking — the thesis leaves such balls to nobody.
            let in_clear_area = b.0 <= CLEAR_X && (b.1 - y_half).abs() < 45.0;
            // Likewise an attacker does not leave a ball beyond U1U2 (L) in front of the
            // opponent goal, where a push scores: it plays it (our addition, measured).
            let in_front_of_goal = (b.1 - y_half).abs() < f.goal_width * 50.0 + L_FRONT_MARGIN;
            let effective = if ((zstate == zones::state::LOW && role == Role::D && !in_clear_area)
                || (zstate == zones::state::HIGH && role == Role::A && in_front_of_goal))
                && !kicking.iter().any(|(k, _)| *k != id)
                && (!mate_kicking || evaluated.is_empty())
            {
                zones::state::KICK
            } else {
                zstate
            };
            // One kicker per team and cycle, whatever the machines' timing: a robot evaluated
            // after a teammate that kicks this cycle backs off (the invariant of §6's back-off
            // rule, enforced at the team level).
            // Unstick (robosoc's play): a ball that has stayed slow for `unstick_s` is played by
            // the field robot nearest to it, whatever its zone machine says and even beside a
            // teammate already kicking, before the stuck-ball rule stops play; not in our goal
            // area, where a second robot is a foul.
            let in_own_area = b.0 < f.goal_area_depth * 100.0 + rw
                && (b.1 - y_half).abs() < f.goal_area_width * 50.0;
            let unstick = plays.unstick_s > 0.0
                && slow_for >= plays.unstick_s
                && nearest == Some(id)
                && !in_own_area;
            let effective = if unstick {
                zones::state::KICK
            } else {
                effective
            };
            let effective = if effective == zones::state::KICK && !kicking.is_empty() && !unstick {
                if zstate == zones::state::KICK {
                    fr_robot.zone.set_state(zones::state::BO);
                    fr_robot.shoot = cshoot::machine();
                }
                zones::state::BO
            } else {
                effective
            };
            let (intent, leaf) = match effective {
                zones::state::KICK => {
                    kicking.push((id, c_self));
                    // In our half (and always for a defender) the kicker clears: when the
                    // robot→ball direction already points upfield (cos > 0.5) it kicks along
                    // it rather than going round the ball to aim at the goal (our addition,
                    // measured: 40 seeds vs chaser, goal difference +0.4 against -0.1).
                    let target = if role == Role::D || b.0 < length * CLEAR_ATTACKER_X {
                        let (dx, dy) = (b.0 - me.0, b.1 - me.1);
                        let n = dx.hypot(dy).max(1e-9);
                        if dx / n > CLEAR_MIN_UPFIELD {
                            (
                                (b.0 + 60.0 * dx / n).min(length),
                                (b.1 + 60.0 * dy / n).clamp(0.0, width),
                            )
                        } else {
                            target
                        }
                    } else {
                        target
                    };
                    let sc = shoot_inputs(me, p.theta.to_degrees(), b, target, (length, width), rw);
                    let mut scx = sc;
                    scx.wall_play = plays.wall_play.then_some(cshoot::WallPlay {
                        margin: plays.wall_margin_cm,
                        reach: plays.spin_reach_cm,
                    });
                    fr_robot.shoot.step(&mut scx);
                    let u = {
                        let (ux, uy) = (target.0 - b.0, target.1 - b.1);
                        let n = ux.hypot(uy).max(1e-9);
                        (ux / n, uy / n)
                    };
                    let aim = u.1.atan2(u.0);
                    let press =
                        unstick && plays.unstick_press_s > 0.0 && slow_for >= plays.unstick_press_s;
                    // A spin sweeps the ball only within the body's corner radius: close in
                    // on the ball first (at `speed`), then spin it towards the target.
                    let spin_free = |speed: f64| {
                        let touch = ctx.robot_size / 2.0 + ctx.ball_radius + 0.01;
                        if ball.pos.distance(p.position()) > touch {
                            Intent::GoTo {
                                target: ball.pos,
                                speed,
                            }
                        } else {
                            Intent::Wheels(spin_towards(
                                p.position(),
                                ball.pos,
                                fr.m(target) - ball.pos,
                                plays.spin_speed,
                            ))
                        }
                    };
                    let intent = match fr_robot.shoot.state() {
                        // Press (robosoc's play): a ball still slow after going round it is
                        // pinned, most often by an opponent in a corner: drive into it.
                        _ if press => spin_free(1.0),
                        cshoot::state::WALL_SPIN => spin_free(0.8),
                        cshoot::state::SHOOT => Intent::Shoot {
                            ball: ball.pos,
                            target: fr.m(target),
                        },
                        cshoot::state::SIDE => {
                            // 15 cm beside the ball on the robot's side, 5 cm back, going
                            // round the ball (spec §7: the ball is an obstacle on the way).
                            let side = sgn((me.0 - b.0) * -u.1 + (me.1 - b.1) * u.0);
                            let t = (
                                b.0 - 5.0 * u.0 - 15.0 * side * u.1,
                                b.1 - 5.0 * u.1 + 15.0 * side * u.0,
                            );
                            go(t, aim)
                        }
                        cshoot::state::DRIBBLE => {
                            // Along the wall towards the opponent end: from behind the ball
                            // (in x) push through it; otherwise first get behind it, off the
                            // wall by a little, going round the ball.
                            if me.0 < b.0 - 4.0 && (me.1 - b.1).abs() < rw {
                                Intent::GoTo {
                                    target: fr.m(clamp_in(
                                        (b.0 + 20.0, b.1),
                                        length,
                                        width,
                                        rw / 2.0,
                                    )),
                                    speed: 1.0,
                                }
                            } else {
                                let off_wall = if b.1 > y_half { -2.0 } else { 2.0 };
                                go((b.0 - 12.0, b.1 + off_wall), 0.0)
                            }
                        }
                        _ if self.params.shoot.approach == Approach::Univector => {
                            // Round to the ball along the univector field, arriving on the
                            // ball → target line and going straight through it. The field's
                            // target is where the robot's centre is when its front touches the
                            // ball: a spiral about the ball's own centre swung the robot's
                            // body through the ball.
                            let reach = ctx.robot_size / 2.0 + ctx.ball_radius;
                            Intent::Navigate {
                                target: ball.pos - Vec2::new(aim.cos(), aim.sin()) * reach,
                                guide: aim,
                                speed: self.params.shoot.speed,
                            }
                        }
                        _ => {
                            let p_behind = behind_position(b, target);
                            let d = (p_behind.0 - me.0).hypot(p_behind.1 - me.1);
                            if d < 4.0 {
                                // At the behind position: turn an end of the robot to the
                                // ball, so that "well oriented" (ε ≤ 30°) can become true
                                // whatever the motion controller does with a final heading.
                                let to_ball = face_ball(me);
                                let other = normalize_angle(to_ball + std::f64::consts::PI);
                                let face = if normalize_angle(to_ball - p.theta).abs()
                                    <= normalize_angle(other - p.theta).abs()
                                {
                                    to_ball
                                } else {
                                    other
                                };
                                Intent::Face { angle: face }
                            } else {
                                go(p_behind, aim)
                            }
                        }
                    };
                    let leaf = if press {
                        "Press".to_string()
                    } else {
                        fr_robot.shoot.path()
                    };
                    (intent, leaf)
                }
                zones::state::LOW => {
                    let t = match role {
                        Role::D => {
                            let in_clear = b.0 <= 18.0 && (b.1 - y_half).abs() < 45.0;
                            if in_clear {
                                (zp.x_low + 10.0, y_half - 30.0 * sgn(b.1 - y_half))
                            } else {
                                (zp.x_low + 10.0, b.1)
                            }
                        }
                        Role::A => (zp.x_low + 10.0, y_half - width / 4.0 * sgn(b.1 - y_half)),
                    };
                    (go(t, face_ball(t)), String::new())
                }
                zones::state::HIGH => {
                    let t = match role {
                        Role::D => (b.0 - 30.0, (b.1 + y_half) / 2.0),
                        Role::A => (zp.x_high - 20.0, y_half),
                    };
                    (go(t, face_ball(t)), String::new())
                }
                _ if plays.support => {
                    // Support (robosoc's play): close behind the ball on the ball → goal line,
                    // a little towards the field centre, outside our goal area, facing the
                    // ball — ready to take over rather than 20 cm out of the play.
                    let (ux, uy) = (target.0 - b.0, target.1 - b.1);
                    let n = ux.hypot(uy).max(1e-9);
                    let inward = if b.1 >= y_half { -12.0 } else { 12.0 };
                    let dist = plays.support_distance_cm;
                    let mut t = (b.0 - dist * ux / n, b.1 - dist * uy / n + inward);
                    let area_front = f.goal_area_depth * 100.0 + rw;
                    let in_area_y = (t.1 - y_half).abs() < f.goal_area_width * 50.0 + rw;
                    if t.0 < area_front && in_area_y {
                        t.0 = area_front;
                    }
                    (go(t, face_ball(t)), "Support".to_string())
                }
                _ => {
                    // Back off: on the line from the ball to the home goal centre.
                    let (dx, dy) = (0.0 - b.0, y_half - b.1);
                    let n = dx.hypot(dy).max(1e-9);
                    let t = (b.0 + zp.back_off * dx / n, b.1 + zp.back_off * dy / n);
                    (go(t, face_ball(t)), String::new())
                }
            };
            let leaf = if unstick {
                join_paths(&["Unstick".into(), leaf])
            } else {
                leaf
            };
            // Not while the ball is in their goal area: stuck there, away from us, it is our
            // penalty (VSSReferee), and a robot backing off can only give that away.
            let in_their_area = b.0 > length - f.goal_area_depth * 100.0 - rw
                && (b.1 - y_half).abs() < f.goal_area_width * 50.0 + rw;
            // Off (the thesis's team): no stall watch is kept at all.
            let unjam_on = plays.unjam_s > 0.0 || plays.unjam_other_s > 0.0;
            let (intent, leaf) = if unjam_on && !in_their_area {
                let tracked = ctx.world.robot(id);
                let walls = (fr.hl, fr.hw);
                let after = (plays.unjam_s, plays.unjam_other_s);
                match unjam(fr_robot, &intent, tracked, ctx, walls, after) {
                    Some(w) => (Intent::Wheels(w), join_paths(&[leaf, "Unjam".into()])),
                    None => (intent, leaf),
                }
            } else {
                fr_robot.stalled_since = None;
                fr_robot.unjam = None;
                (intent, leaf)
            };
            let path = join_paths(&[
                "Stbc".into(),
                roles_path.clone(),
                fr_robot.zone.path(),
                leaf,
            ]);
            evaluated.push(id);
            out.push(Decision {
                id,
                intent,
                state_path: path,
            });
        }
        // The set-piece plan's first action replaces the taker's decision.
        let first = self.first.step(now, ball.pos).filter(|_| plays.set_pieces);
        if let Some(r) = first {
            let taker = match r {
                Restart::GoalKick => keeper_id,
                Restart::KickOff | Restart::FreeBall => field_ids
                    .iter()
                    .filter_map(|&id| pose(id).map(|p| (id, p.position().distance(ball.pos))))
                    .min_by(|a, b| a.1.total_cmp(&b.1))
                    .map(|(id, _)| id),
            };
            if let (Some(id), Some(p)) = (taker, taker.and_then(pose)) {
                if let Some(d) = out.iter_mut().find(|d| d.id == id) {
                    d.intent = match r {
                        // At once towards the goal, without going round the ball to aim first.
                        Restart::FreeBall => Intent::Shoot {
                            ball: ball.pos,
                            target: fr.m(target),
                        },
                        // Along the line the placement set up.
                        Restart::KickOff | Restart::GoalKick => Intent::GoTo {
                            target: restart::through(p.position(), ball.pos),
                            speed: 1.0,
                        },
                    };
                    d.state_path = format!("Stbc/SetPiece/{}/Strike", r.name());
                }
            }
        }
        out
    }
}

/// How long an unjamming drive lasts (s) and its wheel speed (m/s).
const UNJAM_DRIVE_S: f64 = 0.5;
const UNJAM_SPEED: f64 = 0.6;

/// Unjam (robosoc's play): forensics of stuck-ball spells found our field robots standing
/// still with their wheels turning for over half the spell — most often pushing head-on into
/// their teammate, each on its way to a point the other covers, or into an opponent or a wall
/// — so the ball sat untouched until the free ball. A robot told to move that has not moved
/// for `after_mate` seconds beside a teammate (`after_other` otherwise; 0 = never) drives
/// straight away from what holds it (forwards or backwards, whichever points away) for a
/// moment, then resumes its behaviour.
fn unjam(
    r: &mut FieldRobot,
    intent: &Intent,
    tracked: Option<&robosoc_track::TrackedRobot>,
    ctx: &TeamContext<'_>,
    (hl, hw): (f64, f64),
    (after_mate, after_other): (f64, f64),
) -> Option<WheelSpeeds> {
    let now = ctx.world.time;
    if let Some((until, w)) = r.unjam {
        if now < until {
            return Some(w);
        }
        r.unjam = None;
    }
    let t = tracked?;
    let me = t.pose.position();
    let wants_move = match *intent {
        Intent::GoTo { target, .. }
        | Intent::GoToPose { target, .. }
        | Intent::Navigate { target, .. } => target.distance(me) > UNJAM_MIN_TRAVEL,
        Intent::Shoot { .. } => true,
        Intent::Wheels(w) => w.left.abs().max(w.right.abs()) > 0.3,
        _ => false,
    };
    if !wants_move {
        r.stalled_since = None;
        return None;
    }
    // Judged on the displacement over the whole wait: a filtered velocity under camera noise
    // reads several cm/s for a robot that does not move.
    let (since, at, theta) = *r.stalled_since.get_or_insert((now, me, t.pose.theta));
    if me.distance(at) > UNJAM_STILL_TRAVEL
        || normalize_angle(t.pose.theta - theta).abs() > UNJAM_STILL_TURN
    {
        r.stalled_since = Some((now, me, t.pose.theta));
        return None;
    }
    // Against a teammate nothing is gained by pushing on; against an opponent, the ball or a
    // wall a push may still win the ball, so it is given longer.
    let reach = ctx.robot_size * 1.5;
    let mate_near =
        ctx.world.robots.iter().any(|o| {
            o.id != t.id && o.id.side == t.id.side && o.pose.position().distance(me) < reach
        });
    let after = if mate_near { after_mate } else { after_other };
    if after <= 0.0 || now - since < after {
        return None;
    }
    r.stalled_since = None;
    // Away from every body within touching distance: robots, the ball, the walls.
    let mut away = Vec2::ZERO;
    for o in ctx.world.robots.iter().filter(|o| o.id != t.id) {
        let d = me - o.pose.position();
        if d.norm() < reach {
            away += d * (1.0 / d.norm().max(1e-6));
        }
    }
    if let Some(b) = ctx.world.ball {
        let d = me - b.pos;
        if d.norm() < ctx.robot_size / 2.0 * std::f64::consts::SQRT_2 + ctx.ball_radius + 0.01 {
            away += d * (1.0 / d.norm().max(1e-6));
        }
    }
    let near_wall = ctx.robot_size;
    if hl - me.x.abs() < near_wall {
        away.x -= me.x.signum();
    }
    if hw - me.y.abs() < near_wall {
        away.y -= me.y.signum();
    }
    if away.norm() < 1e-6 {
        // Nothing found to push off: back away from where it was going.
        away = match *intent {
            Intent::GoTo { target, .. }
            | Intent::GoToPose { target, .. }
            | Intent::Navigate { target, .. } => me - target,
            Intent::Shoot { ball, .. } => me - ball,
            _ => Vec2::new(-t.pose.theta.cos(), -t.pose.theta.sin()),
        };
    }
    let heading = Vec2::new(t.pose.theta.cos(), t.pose.theta.sin());
    let s = if heading.dot(away) >= 0.0 { 1.0 } else { -1.0 };
    let w = WheelSpeeds::new(s * UNJAM_SPEED, s * UNJAM_SPEED);
    r.unjam = Some((now + UNJAM_DRIVE_S, w));
    Some(w)
}

/// A target nearer than this (m) is not worth moving for: standing still beside it is no jam.
const UNJAM_MIN_TRAVEL: f64 = 0.05;
/// A robot that has moved less than this (m) and turned less than this (rad) since it was told
/// to move has stood still.
const UNJAM_STILL_TRAVEL: f64 = 0.03;
const UNJAM_STILL_TURN: f64 = 0.3;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::ShootSettings;
    use robosoc_geom::{FieldPreset, Pose, Side, Vec2};
    use robosoc_track::{TrackedBall, TrackedRobot, TrackedWorld};
    use std::f64::consts::FRAC_PI_2;

    /// The home team's context on the 3 v 3 field with the league's robot and ball sizes.
    fn home_ctx<'a>(
        w: &'a TrackedWorld,
        field: &'a robosoc_geom::FieldGeometry,
        ids: &'a [RobotId],
    ) -> TeamContext<'a> {
        TeamContext {
            side: Side::Home,
            world: w,
            field,
            robots: ids,
            robot_size: 0.075,
            ball_radius: 0.021,
        }
    }

    fn world(robots: &[(u8, Vec2, f64)], ball: Vec2) -> TrackedWorld {
        TrackedWorld {
            frame: 0,
            time: 0.0,
            robots: robots
                .iter()
                .map(|&(n, p, th)| TrackedRobot {
                    id: RobotId::new(Side::Home, n),
                    pose: Pose::new(p.x, p.y, th),
                    vel: Vec2::ZERO,
                    omega: 0.0,
                    visible: true,
                    missing_frames: 0,
                    health: Default::default(),
                })
                .collect(),
            ball: Some(TrackedBall {
                pos: ball,
                vel: Vec2::ZERO,
                visible: true,
                missing_frames: 0,
                health: Default::default(),
            }),
        }
    }

    /// With `shoot.approach = "univector"` the kicker going round to the ball follows the
    /// univector field (Navigate, guide towards the goal) where the thesis's CShoot drives to
    /// the behind point; the thesis's approach stays the default.
    #[test]
    fn the_univector_approach_replaces_go_behind() {
        let field = FieldPreset::Vsss3v3.geometry();
        let ball = Vec2::new(0.3, 0.05);
        // Robot 1 beside the ball, off its line to the goal and not facing it: CShoot goes
        // behind.
        let w = world(
            &[
                (0, Vec2::new(-0.7, 0.0), 1.57),
                (1, Vec2::new(0.15, 0.25), 1.0),
                (2, Vec2::new(-0.3, -0.3), 0.0),
            ],
            ball,
        );
        let ids: Vec<RobotId> = (0..3).map(|n| RobotId::new(Side::Home, n)).collect();
        let ctx = home_ctx(&w, &field, &ids);
        let run = |params: StbcParams| {
            let mut team = StbcTeam::new(params);
            let mut last = Vec::new();
            for _ in 0..5 {
                last = team.decide(&ctx);
            }
            last
        };
        let uv = StbcParams {
            shoot: ShootSettings {
                approach: Approach::Univector,
                speed: 0.9,
            },
            ..StbcParams::default()
        };
        let with = run(uv);
        let navigating: Vec<&Decision> = with
            .iter()
            .filter(|d| matches!(d.intent, Intent::Navigate { .. }))
            .collect();
        assert!(!navigating.is_empty(), "{with:?}");
        for d in navigating {
            let Intent::Navigate {
                target,
                guide,
                speed,
            } = d.intent
            else {
                unreachable!()
            };
            // The contact point behind the ball on the guide line.
            let reach = 0.075 / 2.0 + 0.021;
            let want = ball - Vec2::new(guide.cos(), guide.sin()) * reach;
            assert!(target.distance(want) < 1e-9 && (speed - 0.9).abs() < 1e-12);
            // Guide from the ball towards the opponents' half (the goal or a clearance).
            assert!(guide.cos() > 0.0, "{guide}");
            assert!(d.state_path.contains("CShoot"), "{}", d.state_path);
        }
        let without = run(StbcParams::default());
        assert!(without
            .iter()
            .all(|d| !matches!(d.intent, Intent::Navigate { .. })));
        // The TOML spelling.
        let p = StbcParams::from_toml("[shoot]\napproach = \"univector\"\nspeed = 0.9\n").unwrap();
        assert_eq!(p.shoot.approach, Approach::Univector);
    }

    fn ctx_run(params: StbcParams, robots: &[(u8, Vec2, f64)], ball: Vec2) -> Vec<Decision> {
        run_after(params, None, robots, ball, 5)
    }

    /// A fresh team told `event`, then `cycles` cycles in one still world.
    fn run_after(
        params: StbcParams,
        event: Option<GameEvent>,
        robots: &[(u8, Vec2, f64)],
        ball: Vec2,
        cycles: usize,
    ) -> Vec<Decision> {
        let field = FieldPreset::Vsss3v3.geometry();
        let w = world(robots, ball);
        let ids: Vec<RobotId> = (0..3).map(|n| RobotId::new(Side::Home, n)).collect();
        let ctx = home_ctx(&w, &field, &ids);
        let mut team = StbcTeam::new(params);
        if let Some(e) = event {
            team.on_event(e);
        }
        let mut last = Vec::new();
        for _ in 0..cycles {
            last = team.decide(&ctx);
        }
        last
    }

    /// The set-piece plan (`plays.set_pieces`): after a free ball the taker (the field robot
    /// nearest the ball) shoots at once, for the first frames of play; after our kick-off the
    /// kicker drives through the ball; without it the team plays on normally.
    #[test]
    fn the_taker_shoots_at_once_after_a_free_ball() {
        let mark = Vec2::new(0.375, 0.4);
        let robots = [
            (0, Vec2::new(-0.7, 0.0), FRAC_PI_2),
            (1, Vec2::new(0.375 - 0.173, 0.4 + 0.1), -0.52),
            (2, Vec2::new(-0.2, 0.0), 0.0),
        ];
        let taker = |params: StbcParams, event: GameEvent, ball: Vec2| {
            run_after(params, Some(event), &robots, ball, 1)
        };
        let plan = StbcParams {
            plays: crate::params::PlaySettings {
                set_pieces: true,
                ..StbcParams::default().plays
            },
            ..StbcParams::default()
        };
        let d = taker(plan.clone(), GameEvent::FreeBall, mark);
        assert_eq!(d[1].state_path, "Stbc/SetPiece/FreeBall/Strike");
        assert!(
            matches!(d[1].intent, Intent::Shoot { ball, target } if ball == mark && target.x > 0.7),
            "{:?}",
            d[1].intent
        );
        assert!(!d[2].state_path.contains("SetPiece"));
        let d = taker(StbcParams::thesis(), GameEvent::FreeBall, mark);
        assert!(
            d.iter().all(|d| !d.state_path.contains("SetPiece")),
            "{d:?}"
        );
        // Our kick-off: robot 2 is nearest the centre spot and drives through it.
        let d = taker(plan.clone(), GameEvent::KickOff { ours: true }, Vec2::ZERO);
        assert_eq!(d[2].state_path, "Stbc/SetPiece/KickOff/Strike");
        assert!(
            matches!(d[2].intent, Intent::GoTo { target, speed } if target.x > 0.2 && speed == 1.0)
        );
        // Theirs: no first action.
        let d = taker(plan.clone(), GameEvent::KickOff { ours: false }, Vec2::ZERO);
        assert!(d.iter().all(|d| !d.state_path.contains("SetPiece")));
    }

    /// Unjam (the stuck-ball forensics' case, seed 3 of the thesis plant): two field robots
    /// beside a wall ball pushing head-on into each other for 5 s while the ball sat untouched.
    /// Held in that still world, each drives straight away from its teammate once 0.5 s have
    /// passed, not before; the thesis's team (unjam off) pushes on.
    #[test]
    fn field_robots_pushing_into_each_other_back_apart() {
        let ball = Vec2::new(0.06, 0.623);
        let robots = [
            (0, Vec2::new(-0.69, 0.09), FRAC_PI_2),
            (1, Vec2::new(0.113, 0.527), 52f64.to_radians()),
            (2, Vec2::new(0.164, 0.582), -128f64.to_radians()),
        ];
        let field = FieldPreset::Vsss3v3.geometry();
        let ids: Vec<RobotId> = (0..3).map(|n| RobotId::new(Side::Home, n)).collect();
        let play = |params: StbcParams, seconds: f64| {
            let mut team = StbcTeam::new(params);
            let mut w = world(&robots, ball);
            let mut last = Vec::new();
            let mut first_unjam = None;
            for k in 0..(seconds / FRAME_DT) as usize {
                w.time = k as f64 * FRAME_DT;
                let ctx = home_ctx(&w, &field, &ids);
                last = team.decide(&ctx);
                if first_unjam.is_none() && last.iter().any(|d| d.state_path.ends_with("/Unjam")) {
                    first_unjam = Some(w.time);
                }
            }
            (last, first_unjam)
        };
        let (d, first) = play(StbcParams::default(), 1.0);
        let first = first.expect("a jammed robot unjams");
        assert!((0.5..0.6).contains(&first), "unjammed at {first} s");
        let unjamming: Vec<_> = d
            .iter()
            .filter(|d| d.state_path.ends_with("/Unjam"))
            .collect();
        assert!(!unjamming.is_empty(), "{d:?}");
        for u in unjamming {
            let Intent::Wheels(w) = u.intent else {
                panic!("{:?}", u.intent)
            };
            assert_eq!(w.left, w.right, "a straight drive");
            let (_, me, th) = robots[u.id.number as usize];
            let mate = robots[3 - u.id.number as usize].1;
            let heading = Vec2::new(th.cos(), th.sin());
            // Forwards when the teammate is behind, backwards when it is in front.
            assert!(
                w.left * heading.dot(me - mate) > 0.0,
                "{w:?} {}",
                u.state_path
            );
        }
        let (_, first) = play(StbcParams::thesis(), 2.0);
        assert_eq!(first, None);
    }

    /// The own-goal mechanism on the thesis's plant: a field robot upfield of the ball running
    /// back to its place goalward of the ball (back-off, the defender's guard point) drove
    /// straight through the ball towards its own goal. With `ball_detour` no field robot's
    /// next waypoint lies on a path that passes the ball closer than the robot's half
    /// diagonal plus the ball's radius.
    #[test]
    fn no_field_robot_runs_back_through_the_ball() {
        // Ball in our half; robot 1 beside it, robot 2 25 cm upfield of it on its line.
        let ball = Vec2::new(-0.3, 0.02);
        let robots = [
            (0, Vec2::new(-0.7, 0.0), FRAC_PI_2),
            (1, Vec2::new(-0.3, 0.2), -FRAC_PI_2),
            (2, Vec2::new(-0.05, 0.02), std::f64::consts::PI),
        ];
        let contact = (0.075 / 2.0) * std::f64::consts::SQRT_2 + 0.021;
        let closest = |params: StbcParams| {
            let mut worst = f64::INFINITY;
            for d in ctx_run(params, &robots, ball) {
                let from = robots[d.id.number as usize].1;
                if d.id.number == 0 {
                    continue;
                }
                if let Intent::GoToPose { target, .. } | Intent::GoTo { target, .. } = d.intent {
                    // Distance from the ball to the segment from the robot to its waypoint.
                    let v = target - from;
                    let t = ((ball - from).dot(v) / v.dot(v).max(1e-12)).clamp(0.0, 1.0);
                    worst = worst.min(ball.distance(from + v * t));
                }
            }
            worst
        };
        let thesis_like = StbcParams {
            plays: crate::params::PlaySettings {
                ball_detour: false,
                ..StbcParams::default().plays
            },
            ..StbcParams::default()
        };
        assert!(closest(thesis_like) < contact);
        let d = closest(StbcParams::default());
        assert!(d >= contact, "{d} m");
    }

    /// A still ball against the keeper's body: robosoc's keeper spins it out (the push points
    /// away from the goal centre); the thesis's keeper (`stbc-thesis`) does not spin.
    #[test]
    fn the_keeper_spins_a_ball_at_its_body_away_from_its_goal() {
        let robots = [
            (0, Vec2::new(-0.68, 0.05), FRAC_PI_2),
            (1, Vec2::new(0.2, 0.3), 0.0),
            (2, Vec2::new(0.2, -0.3), 0.0),
        ];
        // The ball against the keeper's upper side.
        let ball = Vec2::new(-0.68 + 0.01, 0.05 + 0.058);
        let d = ctx_run(StbcParams::default(), &robots, ball);
        let Intent::Wheels(w) = d[0].intent else {
            panic!("{:?} {}", d[0].intent, d[0].state_path)
        };
        assert!(
            d[0].state_path.ends_with("/SpinClear"),
            "{}",
            d[0].state_path
        );
        // Ball at +y of the keeper: a clockwise spin sweeps it towards +x, away from the goal.
        assert!(w.left > 0.0 && w.right < 0.0, "{w:?}");
        let t = ctx_run(StbcParams::thesis(), &robots, ball);
        assert!(
            !matches!(t[0].intent, Intent::Wheels(_)),
            "{:?}",
            t[0].intent
        );
    }

    /// Wall play: the kicker beside a ball on the side wall spins it free (CShoot's WallSpin)
    /// where the thesis's CShoot dribbles.
    #[test]
    fn a_kicker_at_a_wall_ball_spins_it_free() {
        // Ball on the lower wall in the opponent half, robot 2 beside it.
        let ball = Vec2::new(0.3, -0.65 + 0.025);
        let robots = [
            (0, Vec2::new(-0.68, 0.0), FRAC_PI_2),
            // Robot 1 unseen: robot 2 is the only field robot.
            (2, Vec2::new(0.235, -0.60), 0.0),
        ];
        let d = ctx_run(StbcParams::default(), &robots, ball);
        assert!(d[2].state_path.contains("WallSpin"), "{}", d[2].state_path);
        // 7.0 cm away: out of the body's sweep, it closes in on the ball first.
        assert!(
            matches!(d[2].intent, Intent::GoTo { target, .. } if target == ball),
            "{:?}",
            d[2].intent
        );
        // At the ball: the spin.
        let close = [robots[0], (2, Vec2::new(0.25, -0.59), 0.0)];
        let d = ctx_run(StbcParams::default(), &close, ball);
        assert!(
            matches!(d[2].intent, Intent::Wheels(_)),
            "{:?}",
            d[2].intent
        );
        let t = ctx_run(StbcParams::thesis(), &robots, ball);
        assert!(!t[2].state_path.contains("WallSpin"), "{}", t[2].state_path);
    }

    /// Our penalty: the kick is aimed to the side of the goal away from their keeper (robosoc's
    /// plan), where the thesis's team aims at the goal centre.
    #[test]
    fn our_penalty_is_aimed_away_from_their_keeper() {
        let field = FieldPreset::Vsss3v3.geometry();
        let ball = Vec2::new(0.375, 0.0);
        let mut w = world(
            &[
                (0, Vec2::new(-0.68, 0.0), FRAC_PI_2),
                (1, Vec2::new(0.30, 0.01), -0.1),
                (2, Vec2::new(-0.3, -0.3), 0.0),
            ],
            ball,
        );
        // Their keeper a little above the goal centre.
        let mut keeper = w.robots[0];
        keeper.id = RobotId::new(Side::Away, 0);
        keeper.pose = Pose::new(0.70, 0.05, FRAC_PI_2);
        w.robots.push(keeper);
        let ids: Vec<RobotId> = (0..3).map(|n| RobotId::new(Side::Home, n)).collect();
        let ctx = home_ctx(&w, &field, &ids);
        let aim = |params: StbcParams| {
            let mut team = StbcTeam::new(params);
            team.on_event(GameEvent::Penalty { ours: true });
            let mut target = None;
            for _ in 0..10 {
                for d in team.decide(&ctx) {
                    if let Intent::Shoot { target: t, .. } = d.intent {
                        target = Some(t);
                    }
                }
            }
            target.expect("a shot")
        };
        let ours = aim(StbcParams::default());
        assert!((ours.x - 0.75).abs() < 1e-9, "{ours:?}");
        // 5 cm below the centre (plays.penalty_aim_cm): wider aims missed on the thesis's plant.
        assert!((ours.y - -0.05).abs() < 1e-9, "below the centre: {ours:?}");
        let thesis = aim(StbcParams::thesis());
        assert!(thesis.y.abs() < 1e-9, "{thesis:?}");
    }

    /// A ball between the keeper and its goal line: a moving one is waited for, a still one
    /// fetched (slowly), never swept along the line into the goal.
    #[test]
    fn a_ball_behind_the_keeper_is_waited_for_or_fetched() {
        let robots = [
            (0, Vec2::new(-0.66, -0.10), FRAC_PI_2),
            (1, Vec2::new(0.2, 0.3), 0.0),
            (2, Vec2::new(0.2, -0.3), 0.0),
        ];
        let ball = Vec2::new(-0.72, 0.0);
        let still = ctx_run(StbcParams::default(), &robots, ball);
        assert!(
            still[0].state_path.ends_with("BallBehind/Fetch"),
            "{}",
            still[0].state_path
        );
        assert!(
            matches!(still[0].intent, Intent::GoTo { target, speed } if target == ball && speed <= 0.5)
        );
        // Rolling along the line: wait.
        let field = FieldPreset::Vsss3v3.geometry();
        let mut w = world(&robots, ball);
        w.ball.as_mut().unwrap().vel = Vec2::new(0.0, -0.5);
        let ids: Vec<RobotId> = (0..3).map(|n| RobotId::new(Side::Home, n)).collect();
        let ctx = home_ctx(&w, &field, &ids);
        let d = StbcTeam::new(StbcParams::default()).decide(&ctx);
        assert!(
            d[0].state_path.ends_with("BallBehind/Wait"),
            "{}",
            d[0].state_path
        );
        assert_eq!(d[0].intent, Intent::Stop);
        let t = StbcTeam::new(StbcParams::thesis()).decide(&ctx);
        assert!(
            !t[0].state_path.contains("BallBehind"),
            "{}",
            t[0].state_path
        );
    }
}
