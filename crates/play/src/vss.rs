//! The `vss` baseline: a team written from the public description of what strong VSSS teams
//! do (issue 18), as a second opponent besides the chaser:
//!
//! - a **keeper** that holds a line ahead of its goal, goes where the ball will cross that line
//!   (the ball's velocity, not only its y), and when the ball is at its body spins so the
//!   contact pushes the ball out to the side and upfield, never towards its own goal;
//! - a **main striker**, re-chosen every cycle as the field robot best placed behind the ball
//!   (with a margin so two robots do not trade the role at every step), that comes round to the
//!   ball along the univector field (guide: ball → opponent goal) and drives through it without
//!   stopping, and frees a ball on a wall or in a corner with a spin;
//! - a **second striker** that stays close behind the ball on the side of the field centre,
//!   ready to take over, instead of backing off.
//!
//! Every robot keeps out of its own goal area when its keeper is there and out of the opponent's
//! area while a teammate is in it (VSSReferee's two-defenders and two-attackers fouls).

use robosoc_geom::{normalize_angle, RobotId, Vec2, WheelSpeeds};
use robosoc_motion::Intent;

use crate::moves::{keeper_heading, spin_towards};
use crate::strategy::{Strategy, TeamContext};
use robosoc_types::Decision;

/// Tunables of the `vss` baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct VssParams {
    /// Cruise speed of the strikers (m/s).
    pub speed: f64,
    /// Rim speed of a spin that frees or clears the ball (m/s).
    pub spin_speed: f64,
    /// The keeper's line, ahead of the goal line (m).
    pub keeper_line: f64,
    /// A ball this close to a wall (m) is a wall ball.
    pub wall_margin: f64,
    /// The striker spins a wall ball when the ball's centre is this close to its own (m).
    pub spin_reach: f64,
    /// How much better (m of cost) another robot must be to take the striker's role.
    pub role_margin: f64,
    /// The second striker's distance behind the ball (m).
    pub support_distance: f64,
    /// The keeper's speed along its line per metre of error (1/s).
    pub keeper_gain: f64,
}

impl Default for VssParams {
    fn default() -> Self {
        VssParams {
            speed: 1.2,
            spin_speed: 1.2,
            keeper_line: 0.06,
            wall_margin: 0.09,
            spin_reach: 0.085,
            role_margin: 0.10,
            support_distance: 0.30,
            keeper_gain: 12.0,
        }
    }
}

/// The `vss` team.
#[derive(Debug, Clone, Default)]
pub struct Vss {
    params: VssParams,
    striker: Option<RobotId>,
}

impl Vss {
    /// A `vss` team.
    pub fn new(params: VssParams) -> Self {
        Vss {
            params,
            striker: None,
        }
    }
}

impl Vss {
    fn keeper(
        &self,
        ctx: &TeamContext<'_>,
        me: robosoc_geom::Pose,
        ball: Vec2,
        vel: Vec2,
    ) -> (Intent, &'static str) {
        let f = ctx.field;
        let p = &self.params;
        let hl = f.half_length();
        let line = -hl + ctx.robot_size / 2.0 + p.keeper_line;
        let reach = f.goal_width / 2.0;
        let pos = me.position();
        let near = ball.distance(pos) < ctx.robot_size / 2.0 + ctx.ball_radius + 0.03;
        // Only a slow ball, or one going away: a spin into a shot deflects it in.
        let calm = vel.norm() < 0.3 || vel.x > 0.0;
        if near && calm && ball.x < -hl + 0.40 {
            // Out to the side and upfield: away from the goal centre.
            let own_goal = Vec2::new(-hl, 0.0);
            let away = (ball - own_goal).normalized();
            return (
                Intent::Wheels(spin_towards(pos, ball, away, p.spin_speed)),
                "Vss/Keeper/Clear",
            );
        }
        // A slow ball in the goal area is the keeper's alone (the two-defenders foul keeps the
        // others out): go and push it out, coming from the goal side.
        let area = ball.x < -hl + f.goal_area_depth && ball.y.abs() < f.goal_area_width / 2.0;
        if area && vel.norm() < 0.3 && pos.x < ball.x {
            return (
                Intent::GoTo {
                    target: ball + (ball - Vec2::new(-hl, 0.0)).normalized() * 0.1,
                    speed: p.speed,
                },
                "Vss/Keeper/Sweep",
            );
        }
        // Where the ball will cross the line, when it is coming.
        let y = if vel.x < -0.05 && ball.x > line {
            let t = (line - ball.x) / vel.x;
            let mut y = ball.y + vel.y * t;
            // One bounce off a side wall.
            let hw = f.half_width() - ctx.ball_radius;
            if y > hw {
                y = 2.0 * hw - y;
            } else if y < -hw {
                y = -2.0 * hw - y;
            }
            y
        } else if ball.x < 0.0 {
            ball.y
        } else {
            ball.y * 0.5
        };
        let y = y.clamp(-reach, reach);
        let heading = keeper_heading(me.theta);
        let err = normalize_angle(heading - me.theta);
        if (pos.x - line).abs() > 0.06 {
            // Off its line (after a placement or a clearance): back to it.
            return (
                Intent::GoToPose {
                    target: Vec2::new(line, y),
                    heading,
                    final_speed: 0.0,
                },
                "Vss/Keeper/Return",
            );
        }
        if err.abs() > 25f64.to_radians() {
            return (Intent::Face { angle: heading }, "Vss/Keeper/Turn");
        }
        // Slide along its axis (forwards or backwards), straightening as it goes: a turn
        // between moves would leave the goal open.
        let dir = heading.sin();
        let v = (p.keeper_gain * (y - pos.y) * dir).clamp(-p.speed, p.speed);
        let omega = 8.0 * err - 4.0 * (line - pos.x) * dir * v.signum();
        let half = omega * 0.0375;
        (
            Intent::Wheels(WheelSpeeds::new(v - half, v + half)),
            "Vss/Keeper/Line",
        )
    }

    /// How well placed a robot is to take the ball: its distance to the point behind the ball,
    /// plus a penalty when it is on the wrong side of the ball.
    fn striker_cost(pos: Vec2, ball: Vec2, goal: Vec2) -> f64 {
        let guide = (goal - ball).normalized();
        let behind = ball - guide * 0.08;
        let wrong_side = (pos - ball).dot(guide) > 0.0;
        pos.distance(behind) + if wrong_side { 0.3 } else { 0.0 }
    }

    fn striker(
        &self,
        ctx: &TeamContext<'_>,
        me: robosoc_geom::Pose,
        ball: Vec2,
    ) -> (Intent, &'static str) {
        let f = ctx.field;
        let p = &self.params;
        let (hl, hw) = (f.half_length(), f.half_width());
        let goal = Vec2::new(hl, 0.0);
        let guide = (goal - ball).normalized();
        let pos = me.position();
        let r = ball - pos;
        let dist = r.norm();
        let on_wall = ball.y.abs() > hw - p.wall_margin
            || (ball.x.abs() > hl - p.wall_margin && ball.y.abs() > f.goal_width / 2.0);
        if on_wall && dist < p.spin_reach + ctx.robot_size / 2.0 {
            return (
                Intent::Wheels(spin_towards(pos, ball, guide, p.spin_speed)),
                "Vss/Striker/Spin",
            );
        }
        // Own goal area: the keeper's; wait at its edge.
        let area_x = -hl + f.goal_area_depth;
        if ball.x < area_x + 0.02 && ball.y.abs() < f.goal_area_width / 2.0 + 0.02 {
            let t = Vec2::new(area_x + 0.08, ball.y.clamp(-0.25, 0.25));
            return (
                Intent::GoTo {
                    target: t,
                    speed: p.speed,
                },
                "Vss/Striker/Wait",
            );
        }
        let heading = Vec2::from_angle(me.theta);
        let along = r.dot(guide);
        let across = r.cross(guide).abs();
        // Behind the ball, lined up and facing it (either end: the robot drives both ways):
        // through the ball.
        let facing = heading.dot(r.normalized()).abs() > 0.9;
        if along > 0.0 && across < 0.025 && facing && dist < 0.15 {
            return (
                Intent::GoTo {
                    target: ball + guide * 0.2,
                    speed: p.speed,
                },
                "Vss/Striker/Push",
            );
        }
        let contact = ball - guide * (ctx.robot_size / 2.0 + ctx.ball_radius);
        (
            Intent::Navigate {
                target: contact,
                guide: guide.angle(),
                speed: p.speed,
            },
            "Vss/Striker/Approach",
        )
    }

    fn support(&self, ctx: &TeamContext<'_>, ball: Vec2) -> (Intent, &'static str) {
        let f = ctx.field;
        let p = &self.params;
        let (hl, hw) = (f.half_length(), f.half_width());
        let goal = Vec2::new(hl, 0.0);
        let guide = (goal - ball).normalized();
        let inward = if ball.y >= 0.0 { -1.0 } else { 1.0 };
        let mut t = ball - guide * p.support_distance + Vec2::new(0.0, 0.12 * inward);
        let m = ctx.robot_size;
        // Outside both goal areas (the two-defender and two-attacker fouls).
        let area_front = hl - f.goal_area_depth - m;
        t.x = t.x.clamp(-area_front, area_front);
        t.y = t.y.clamp(-hw + m, hw - m);
        (
            Intent::GoToPose {
                target: t,
                heading: (ball - t).angle(),
                final_speed: 0.0,
            },
            "Vss/Support/Cover",
        )
    }
}

impl Strategy for Vss {
    fn name(&self) -> &str {
        "vss"
    }

    fn reset(&mut self) {
        self.striker = None;
    }

    fn decide(&mut self, ctx: &TeamContext<'_>) -> Vec<Decision> {
        let Some(b) = ctx.world.ball else {
            return ctx
                .robots
                .iter()
                .map(|&id| Decision {
                    id,
                    intent: Intent::Stop,
                    state_path: "Vss/NoBall".into(),
                })
                .collect();
        };
        let (ball, vel) = (b.pos, b.vel);
        let goal = Vec2::new(ctx.field.half_length(), 0.0);
        let pose = |id: RobotId| ctx.world.robot(id).map(|r| r.pose);
        // The striker: the best-placed field robot, the current one keeping a margin in hand.
        let field: Vec<(RobotId, f64)> = ctx
            .robots
            .iter()
            .skip(1)
            .filter_map(|&id| pose(id).map(|p| (id, Self::striker_cost(p.position(), ball, goal))))
            .map(|(id, c)| {
                let keep = if Some(id) == self.striker {
                    self.params.role_margin
                } else {
                    0.0
                };
                (id, c - keep)
            })
            .collect();
        self.striker = field
            .iter()
            .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
            .map(|(id, _)| *id);
        ctx.robots
            .iter()
            .enumerate()
            .map(|(i, &id)| {
                let (intent, path) = match pose(id) {
                    None => (Intent::Stop, "Vss/Unseen"),
                    Some(p) if i == 0 => self.keeper(ctx, p, ball, vel),
                    Some(p) if Some(id) == self.striker => self.striker(ctx, p, ball),
                    Some(_) => self.support(ctx, ball),
                };
                Decision {
                    id,
                    intent,
                    state_path: path.into(),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robosoc_geom::{FieldPreset, Pose, Side};
    use robosoc_track::{TrackedBall, TrackedRobot, TrackedWorld};
    use std::f64::consts::FRAC_PI_2;

    fn decide(robots: &[(u8, Vec2, f64)], ball: Vec2, vel: Vec2) -> Vec<Decision> {
        let w = TrackedWorld {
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
                vel,
                visible: true,
                missing_frames: 0,
                health: Default::default(),
            }),
        };
        let field = FieldPreset::Vsss3v3.geometry();
        let ids: Vec<RobotId> = (0..3).map(|n| RobotId::new(Side::Home, n)).collect();
        let ctx = TeamContext {
            side: Side::Home,
            world: &w,
            field: &field,
            robots: &ids,
            robot_size: 0.075,
            ball_radius: 0.021,
        };
        Vss::default().decide(&ctx)
    }

    #[test]
    fn one_striker_navigates_and_the_other_supports_behind_the_ball() {
        let d = decide(
            &[
                (0, Vec2::new(-0.65, 0.0), FRAC_PI_2),
                (1, Vec2::new(-0.2, 0.1), 0.0),
                (2, Vec2::new(0.4, -0.2), 0.0),
            ],
            Vec2::new(0.1, 0.0),
            Vec2::ZERO,
        );
        // Robot 1 is behind the ball, robot 2 in front of it: 1 strikes.
        assert_eq!(d[1].state_path, "Vss/Striker/Approach");
        assert!(matches!(d[1].intent, Intent::Navigate { .. }));
        assert_eq!(d[2].state_path, "Vss/Support/Cover");
        let Intent::GoToPose { target, .. } = d[2].intent else {
            panic!("{:?}", d[2].intent)
        };
        assert!(
            target.x < 0.1 - 0.2,
            "support waits behind the ball: {target:?}"
        );
    }

    #[test]
    fn the_keeper_goes_where_a_shot_will_cross_its_line_and_a_striker_spins_a_wall_ball() {
        // A shot from (0, 0) towards (−0.75, 0.15): it crosses the keeper's line near y 0.13.
        let d = decide(
            &[
                (0, Vec2::new(-0.6525, 0.0), FRAC_PI_2),
                (1, Vec2::new(0.3, 0.55), 0.0),
                (2, Vec2::new(0.5, -0.4), 0.0),
            ],
            Vec2::new(0.0, 0.0),
            Vec2::new(-1.0, 0.2),
        );
        let Intent::Wheels(w) = d[0].intent else {
            panic!("{:?}", d[0].intent)
        };
        // Facing +y and the ball crossing at +y: forwards.
        assert!(w.left > 0.5 && w.right > 0.5, "{w:?}");
        // A ball on the upper wall beside robot 1: spin it free towards the goal.
        let d = decide(
            &[
                (0, Vec2::new(-0.6525, 0.0), FRAC_PI_2),
                (1, Vec2::new(0.25, 0.57), 0.0),
                (2, Vec2::new(-0.3, -0.4), 0.0),
            ],
            Vec2::new(0.25, 0.625),
            Vec2::ZERO,
        );
        assert_eq!(d[1].state_path, "Vss/Striker/Spin");
        let Intent::Wheels(w) = d[1].intent else {
            panic!("{:?}", d[1].intent)
        };
        // The ball is above the robot (+y): clockwise sweeps it towards +x.
        assert!(w.left > 0.0 && w.right < 0.0, "{w:?}");
    }

    #[test]
    fn a_spin_pushes_the_ball_the_way_asked() {
        // Ball to the robot's left (+y): a clockwise spin (right wheel back) sweeps it to +x.
        let w = spin_towards(Vec2::ZERO, Vec2::new(0.0, 0.06), Vec2::new(1.0, 0.0), 1.0);
        assert!(w.right < 0.0 && w.left > 0.0, "{w:?}");
        // Ball to the right (−y): counter-clockwise.
        let w = spin_towards(Vec2::ZERO, Vec2::new(0.0, -0.06), Vec2::new(1.0, 0.0), 1.0);
        assert!(w.right > 0.0 && w.left < 0.0, "{w:?}");
        // Ball ahead (+x), wanted towards +y: counter-clockwise.
        let w = spin_towards(Vec2::ZERO, Vec2::new(0.06, 0.0), Vec2::new(0.0, 1.0), 1.0);
        assert!(w.right > 0.0, "{w:?}");
    }

    #[test]
    fn the_striker_cost_prefers_the_robot_behind_the_ball() {
        let ball = Vec2::new(0.0, 0.0);
        let goal = Vec2::new(0.75, 0.0);
        let behind = Vss::striker_cost(Vec2::new(-0.2, 0.0), ball, goal);
        let in_front = Vss::striker_cost(Vec2::new(0.15, 0.0), ball, goal);
        assert!(behind < in_front, "{behind} {in_front}");
    }
}
