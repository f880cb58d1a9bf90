use robosoc_geom::Vec2;
use robosoc_motion::Intent;

use crate::strategy::{Strategy, TeamContext};
use robosoc_types::Decision;

/// Tunables of the chaser baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct ChaserParams {
    /// Cruise speed of the field players (m/s).
    pub speed: f64,
    /// Cruise speed of the keeper (m/s).
    pub keeper_speed: f64,
    /// How far behind the ball (m) a field player lines up before pushing.
    pub behind: f64,
    /// Lateral tolerance (m) to count as lined up behind the ball.
    pub line_tolerance: f64,
}

impl Default for ChaserParams {
    fn default() -> Self {
        ChaserParams {
            speed: 1.2,
            keeper_speed: 1.2,
            behind: 0.07,
            line_tolerance: 0.035,
        }
    }
}

/// The chaser team: the keeper (robot 0) follows the ball's y on its goal line; field players
/// line up behind the ball on the ball–goal line and push it towards the opponent goal.
#[derive(Debug, Clone, Default)]
pub struct Chaser {
    params: ChaserParams,
}

impl Chaser {
    /// A chaser team.
    pub fn new(params: ChaserParams) -> Self {
        Chaser { params }
    }

    fn keeper(&self, ctx: &TeamContext<'_>, ball: Vec2) -> (Intent, &'static str) {
        let f = ctx.field;
        let x = -f.half_length() + ctx.robot_size / 2.0 + 0.01;
        let reach = f.goal_width / 2.0 - ctx.robot_size / 4.0;
        let target = Vec2::new(x, ball.y.clamp(-reach, reach));
        (
            Intent::GoTo {
                target,
                speed: self.params.keeper_speed,
            },
            "Chaser/Keeper/Track",
        )
    }

    fn field_player(&self, pos: Vec2, ball: Vec2, ctx: &TeamContext<'_>) -> (Intent, &'static str) {
        let goal = Vec2::new(ctx.field.half_length(), 0.0);
        let dir = (goal - ball).normalized();
        let rel = pos - ball;
        let along = rel.dot(dir);
        let across = rel.cross(dir).abs();
        let speed = self.params.speed;
        if along < -0.02 && across < self.params.line_tolerance {
            // Lined up behind the ball: drive through it towards the goal.
            return (
                Intent::GoTo {
                    target: ball + dir * 0.15,
                    speed,
                },
                "Chaser/Field/Push",
            );
        }
        let behind = ball - dir * (self.params.behind + ctx.ball_radius);
        if along > -0.02 && across < ctx.robot_size {
            // In front of the ball: go round it rather than push it back towards our goal.
            let side = Vec2::new(-dir.y, dir.x);
            let s = if rel.dot(side) >= 0.0 { 1.0 } else { -1.0 };
            return (
                Intent::GoTo {
                    target: behind + side * (s * ctx.robot_size * 1.5),
                    speed,
                },
                "Chaser/Field/GoAround",
            );
        }
        (
            Intent::GoTo {
                target: behind,
                speed,
            },
            "Chaser/Field/Approach",
        )
    }
}

impl Strategy for Chaser {
    fn name(&self) -> &str {
        "chaser"
    }

    fn decide(&mut self, ctx: &TeamContext<'_>) -> Vec<Decision> {
        let ball = ctx.world.ball.map(|b| b.pos);
        ctx.robots
            .iter()
            .map(|&id| {
                let me = ctx.world.robot(id);
                let (intent, path) = match (ball, me) {
                    (Some(ball), Some(_)) if id.number == 0 => self.keeper(ctx, ball),
                    (Some(ball), Some(me)) => self.field_player(me.pose.position(), ball, ctx),
                    _ => (Intent::Stop, "Chaser/Wait"),
                };
                Decision {
                    id,
                    intent,
                    state_path: path.to_string(),
                }
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robosoc_geom::{FieldPreset, Pose, RobotId, Side};
    use robosoc_track::{TrackedBall, TrackedRobot, TrackedWorld};

    fn world(robot: Vec2, ball: Vec2) -> TrackedWorld {
        let mk = |n: u8, p: Vec2| TrackedRobot {
            id: RobotId::new(Side::Home, n),
            pose: Pose::new(p.x, p.y, 0.0),
            vel: Vec2::ZERO,
            omega: 0.0,
            visible: true,
            missing_frames: 0,
            health: Default::default(),
        };
        TrackedWorld {
            frame: 0,
            time: 0.0,
            robots: vec![mk(0, Vec2::new(-0.7, 0.0)), mk(1, robot)],
            ball: Some(TrackedBall {
                pos: ball,
                vel: Vec2::ZERO,
                visible: true,
                missing_frames: 0,
                health: Default::default(),
            }),
        }
    }

    fn decide(robot: Vec2, ball: Vec2) -> Vec<Decision> {
        let field = FieldPreset::Vsss3v3.geometry();
        let w = world(robot, ball);
        let ids = [RobotId::new(Side::Home, 0), RobotId::new(Side::Home, 1)];
        let ctx = TeamContext {
            side: Side::Home,
            world: &w,
            field: &field,
            robots: &ids,
            robot_size: 0.075,
            ball_radius: 0.021,
        };
        Chaser::default().decide(&ctx)
    }

    #[test]
    fn keeper_tracks_ball_y_within_the_goal_mouth() {
        let d = decide(Vec2::new(0.0, 0.0), Vec2::new(0.2, 0.5));
        let Intent::GoTo { target, .. } = d[0].intent else {
            panic!()
        };
        assert!(target.x < -0.7 && target.y > 0.15 && target.y < 0.2);
        assert_eq!(d[0].state_path, "Chaser/Keeper/Track");
    }

    #[test]
    fn field_player_pushes_when_lined_up_and_goes_round_when_in_front() {
        let d = decide(Vec2::new(-0.1, 0.0), Vec2::new(0.0, 0.0));
        assert_eq!(d[1].state_path, "Chaser/Field/Push");
        let d = decide(Vec2::new(0.08, 0.0), Vec2::new(0.0, 0.0));
        assert_eq!(d[1].state_path, "Chaser/Field/GoAround");
        let d = decide(Vec2::new(-0.3, 0.4), Vec2::new(0.0, 0.0));
        assert_eq!(d[1].state_path, "Chaser/Field/Approach");
    }
}
