//! FIRASim's protocol (package `fira_message`): the simulator multicasts `Environment` (the
//! world, the field, the score) every step, default 224.0.0.1:10002; teams send `Packet`
//! (`Commands` of wheel speeds, and `Replacement` to teleport robots and ball) to its command
//! port, default 20011.
//!
//! Units on the wire: metres and radians with the origin at the field centre (as robosoc), and
//! wheel speeds as the wheels' angular speeds in rad/s; robosoc's wheel commands are rim
//! speeds in m/s, so the two convert through the wheel radius (FIRASim's robots: 0.020 m).
//! One exception: a `RobotReplacement`'s orientation is in degrees. Blue attacks +x (FIRASim
//! counts a ball past x = +L/2 as a blue goal), as robosoc's home team does in the first half.

use crate::ecosystem::fira_message::sim_to_ref::{
    BallReplacement, Command, Commands, Environment, Packet, Replacement, RobotReplacement,
};
use crate::ecosystem::fira_message::{Ball, Field, Frame, Robot};
use prost::Message;
use robosoc_geom::{FieldGeometry, Pose, RobotId, Side, Vec2, WheelSpeeds, WorldState};
use robosoc_types::{DetectionBall, DetectionFrame, DetectionRobot};

/// FIRASim's default vision multicast address.
pub const DEFAULT_VISION_ADDR: &str = "224.0.0.1:10002";
/// FIRASim's default command address.
pub const DEFAULT_COMMAND_ADDR: &str = "127.0.0.1:20011";
/// FIRASim's robot wheel radius (m; `WheelRadius 0.02` in its default robot config,
/// `config/Parsian.ini`): converts rad/s on the wire to rim speeds.
pub const WHEEL_RADIUS: f64 = 0.020;

/// The height FIRASim reports for a ball resting on the floor (its radius, m): never 0, so a
/// ball at rest on the centre spot still encodes as a non-empty message.
pub const BALL_Z: f64 = 0.0215;

/// A team's colour in FIRASim's terms.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Colour {
    /// Blue team (robosoc's home team on its own simulator).
    Blue,
    /// Yellow team (robosoc's away team on its own simulator).
    Yellow,
}

impl Colour {
    /// Parses `blue` or `yellow`.
    pub fn parse(s: &str) -> crate::Result<Colour> {
        match s {
            "blue" => Ok(Colour::Blue),
            "yellow" => Ok(Colour::Yellow),
            o => Err(crate::Error::Invalid(format!(
                "unknown team colour '{o}' (expected blue or yellow)"
            ))),
        }
    }
    /// The colour's name.
    pub fn name(self) -> &'static str {
        match self {
            Colour::Blue => "blue",
            Colour::Yellow => "yellow",
        }
    }
    /// The other team's colour.
    pub fn other(self) -> Colour {
        match self {
            Colour::Blue => Colour::Yellow,
            Colour::Yellow => Colour::Blue,
        }
    }
    /// The side robosoc's own simulator gives this colour (home wears blue).
    pub fn side(self) -> Side {
        match self {
            Colour::Blue => Side::Home,
            Colour::Yellow => Side::Away,
        }
    }
    /// The colour of a side on robosoc's own simulator.
    pub fn of(side: Side) -> Colour {
        match side {
            Side::Home => Colour::Blue,
            Side::Away => Colour::Yellow,
        }
    }
}

/// FIRASim's physics step (s): its `DeltaTime` of 16 ms, one `Environment` per step.
pub const STEP_S: f64 = 0.016;

/// FIRASim's `Environment.step` after `steps` steps of `dt` seconds: its simulated time in
/// milliseconds, truncated as FIRASim computes it (`int(steps · DeltaTime · 1000)`, so 16 ms
/// steps read 16, 32, … with an occasional millisecond less).
pub fn step_ms(steps: u64, dt: f64) -> u32 {
    (steps as f64 * dt * 1000.0) as u32
}

/// The world as FIRASim's `Environment` (`step` in ms, see [`step_ms`]): home robots are
/// blue, away robots yellow; the ball's `z` is its centre's height, resting on the floor.
pub fn environment(
    step: u32,
    state: &WorldState,
    field: &FieldGeometry,
    goals_blue: u32,
    goals_yellow: u32,
) -> Environment {
    let robot = |r: &robosoc_geom::RobotState| Robot {
        robot_id: r.id.number as u32,
        x: r.pose.x,
        y: r.pose.y,
        orientation: r.pose.theta,
        vx: r.vel.x,
        vy: r.vel.y,
        vorientation: r.omega,
    };
    Environment {
        step,
        frame: Some(Frame {
            ball: Some(Ball {
                x: state.ball.pos.x,
                y: state.ball.pos.y,
                z: BALL_Z,
                vx: state.ball.vel.x,
                vy: state.ball.vel.y,
                vz: 0.0,
            }),
            robots_yellow: state
                .robots
                .iter()
                .filter(|r| r.id.side == Side::Away)
                .map(robot)
                .collect(),
            robots_blue: state
                .robots
                .iter()
                .filter(|r| r.id.side == Side::Home)
                .map(robot)
                .collect(),
        }),
        field: Some(Field {
            width: field.width,
            length: field.length,
            goal_width: field.goal_width,
            goal_depth: field.goal_depth,
            center_radius: field.centre_circle_radius,
            penalty_width: field.goal_area_width,
            penalty_depth: field.goal_area_depth,
            penalty_point: field.penalty_mark_distance,
        }),
        goals_blue,
        goals_yellow,
    }
}

/// An `Environment` as a detection frame for a team of colour `ours`: our robots are the
/// detection's home robots, the opponents its away robots. Values that are not finite are
/// dropped.
pub fn environment_to_detection(env: &Environment, ours: Colour, time: f64) -> DetectionFrame {
    let robot = |r: &Robot| -> Option<DetectionRobot> {
        (r.x.is_finite() && r.y.is_finite() && r.orientation.is_finite() && r.robot_id < 256).then(
            || DetectionRobot {
                confidence: 1.0,
                robot_id: Some(r.robot_id),
                x: r.x,
                y: r.y,
                orientation: Some(robosoc_geom::normalize_angle(r.orientation)),
                pixel_x: 0.0,
                pixel_y: 0.0,
                height: 0.0,
            },
        )
    };
    let frame = env.frame.clone().unwrap_or_default();
    let blue: Vec<DetectionRobot> = frame.robots_blue.iter().filter_map(robot).collect();
    let yellow: Vec<DetectionRobot> = frame.robots_yellow.iter().filter_map(robot).collect();
    let (robots_home, robots_away) = match ours {
        Colour::Blue => (blue, yellow),
        Colour::Yellow => (yellow, blue),
    };
    DetectionFrame {
        frame_number: env.step as u64,
        t_capture: time,
        t_sent: time,
        camera_id: 0,
        balls: frame
            .ball
            .filter(|b| b.x.is_finite() && b.y.is_finite())
            .map(|b| DetectionBall {
                confidence: 1.0,
                area: 0,
                x: b.x,
                y: b.y,
                z: 0.0,
                pixel_x: 0.0,
                pixel_y: 0.0,
            })
            .into_iter()
            .collect(),
        robots_home,
        robots_away,
        pixels_processed: 0,
    }
}

/// The world an `Environment` describes (blue as robosoc's home team), for a referee that
/// sees both teams; values that are not finite are dropped, a missing ball is at the centre.
pub fn environment_world(env: &Environment, frame: u64, time: f64) -> WorldState {
    let f = env.frame.clone().unwrap_or_default();
    let robot = |side: Side, r: &Robot| -> Option<robosoc_geom::RobotState> {
        ([r.x, r.y, r.orientation].iter().all(|v| v.is_finite()) && r.robot_id < 256).then(|| {
            robosoc_geom::RobotState {
                id: RobotId::new(side, r.robot_id as u8),
                pose: Pose::new(r.x, r.y, robosoc_geom::normalize_angle(r.orientation)),
                vel: Vec2::new(r.vx, r.vy),
                omega: r.vorientation,
            }
        })
    };
    let mut robots: Vec<robosoc_geom::RobotState> = f
        .robots_blue
        .iter()
        .filter_map(|r| robot(Side::Home, r))
        .chain(f.robots_yellow.iter().filter_map(|r| robot(Side::Away, r)))
        .collect();
    robots.sort_by_key(|r| r.id);
    let ball = f
        .ball
        .filter(|b| [b.x, b.y, b.vx, b.vy].iter().all(|v| v.is_finite()))
        .map(|b| robosoc_geom::BallState {
            pos: Vec2::new(b.x, b.y),
            vel: Vec2::new(b.vx, b.vy),
        })
        .unwrap_or(robosoc_geom::BallState {
            pos: Vec2::ZERO,
            vel: Vec2::ZERO,
        });
    WorldState {
        frame,
        time,
        robots,
        ball,
    }
}

/// The field an `Environment` describes, applied to `base` (our markings and walls stay;
/// length, width and goal come from the simulator). `None` when it sent no usable field.
pub fn field_geometry(f: &Field, base: &FieldGeometry) -> Option<FieldGeometry> {
    if f.length == base.length
        && f.width == base.width
        && f.goal_width == base.goal_width
        && f.goal_depth == base.goal_depth
    {
        return Some(base.clone());
    }
    let mut out = base.clone();
    out.name = "custom".into();
    out.length = f.length;
    out.width = f.width;
    out.goal_width = f.goal_width;
    out.goal_depth = f.goal_depth;
    out.validate().ok().map(|_| out)
}

/// A team's wheel commands (rim speeds, m/s) as FIRASim's `Packet` (wheel rad/s).
pub fn commands_packet(colour: Colour, wheels: &[(u32, WheelSpeeds)], wheel_radius: f64) -> Packet {
    Packet {
        cmd: Some(Commands {
            robot_commands: wheels
                .iter()
                .map(|&(id, w)| Command {
                    id,
                    yellowteam: colour == Colour::Yellow,
                    wheel_left: w.left / wheel_radius,
                    wheel_right: w.right / wheel_radius,
                })
                .collect(),
        }),
        replace: None,
    }
}

/// The wheel commands in a packet as robosoc commands (rim speeds, m/s) on robosoc's own
/// simulator (blue = home); commands that are not finite are dropped.
pub fn packet_wheels(p: &Packet, wheel_radius: f64) -> Vec<(RobotId, WheelSpeeds)> {
    let Some(cmd) = &p.cmd else {
        return Vec::new();
    };
    cmd.robot_commands
        .iter()
        .filter(|c| c.wheel_left.is_finite() && c.wheel_right.is_finite() && c.id < 256)
        .map(|c| {
            let side = if c.yellowteam { Side::Away } else { Side::Home };
            (
                RobotId::new(side, c.id as u8),
                WheelSpeeds::new(c.wheel_left * wheel_radius, c.wheel_right * wheel_radius),
            )
        })
        .collect()
}

/// What a `Replacement` asks for, in robosoc's terms.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Placement {
    /// Ball position and velocity.
    pub ball: Option<(Vec2, Vec2)>,
    /// Robots to move (those with `turnon` false are still moved; robosoc keeps every robot on).
    pub robots: Vec<(RobotId, Pose)>,
}

/// The replacement in a packet; entries that are not finite are dropped. Robot orientations
/// arrive in degrees (FIRASim's convention for this one field).
pub fn packet_placement(p: &Packet) -> Option<Placement> {
    let r = p.replace.as_ref()?;
    let mut out = Placement::default();
    if let Some(b) = &r.ball {
        if [b.x, b.y, b.vx, b.vy].iter().all(|v| v.is_finite()) {
            out.ball = Some((Vec2::new(b.x, b.y), Vec2::new(b.vx, b.vy)));
        }
    }
    for rr in &r.robots {
        let Some(pos) = &rr.position else { continue };
        if ![pos.x, pos.y, pos.orientation]
            .iter()
            .all(|v| v.is_finite())
            || pos.robot_id > 255
        {
            continue;
        }
        let side = if rr.yellowteam {
            Side::Away
        } else {
            Side::Home
        };
        out.robots.push((
            RobotId::new(side, pos.robot_id as u8),
            Pose::new(
                pos.x,
                pos.y,
                robosoc_geom::normalize_angle(pos.orientation.to_radians()),
            ),
        ));
    }
    Some(out)
}

/// Keeps the entries of a placement that a field can hold: positions on the field or in its
/// goals, ball speeds up to `max_ball_speed` (m/s); returns what is kept and how many entries
/// were refused. FIRASim accepted ±1e30 and the ball left the world until the next kick-off.
pub fn placement_within(
    pl: Placement,
    field: &FieldGeometry,
    max_ball_speed: f64,
) -> (Placement, usize) {
    let (hx, hy) = (field.half_length() + field.goal_depth, field.half_width());
    let on = |p: Vec2| p.x.abs() <= hx && p.y.abs() <= hy;
    let mut refused = 0;
    let ball = pl.ball.filter(|(p, v)| {
        let ok = on(*p) && v.norm() <= max_ball_speed;
        refused += usize::from(!ok);
        ok
    });
    let robots: Vec<(RobotId, Pose)> = pl
        .robots
        .into_iter()
        .filter(|(_, pose)| {
            let ok = on(Vec2::new(pose.x, pose.y));
            refused += usize::from(!ok);
            ok
        })
        .collect();
    (Placement { ball, robots }, refused)
}

/// A replacement packet moving robots and, optionally, the ball (robosoc ids: home = blue;
/// orientations sent in degrees, as FIRASim expects).
pub fn replacement_packet(robots: &[(RobotId, Pose)], ball: Option<(Vec2, Vec2)>) -> Packet {
    Packet {
        cmd: None,
        replace: Some(Replacement {
            ball: ball.map(|(p, v)| BallReplacement {
                x: p.x,
                y: p.y,
                vx: v.x,
                vy: v.y,
            }),
            robots: robots
                .iter()
                .map(|(id, pose)| RobotReplacement {
                    position: Some(Robot {
                        robot_id: id.number as u32,
                        x: pose.x,
                        y: pose.y,
                        orientation: pose.theta.to_degrees(),
                        ..Robot::default()
                    }),
                    yellowteam: id.side == Side::Away,
                    turnon: true,
                })
                .collect(),
        }),
    }
}

/// Decodes an `Environment` datagram (errors name the message, never panic).
pub fn decode_environment(bytes: &[u8]) -> crate::Result<Environment> {
    Environment::decode(bytes).map_err(crate::Error::malformed("FIRASim Environment"))
}

/// Decodes a `Packet` datagram.
pub fn decode_packet(bytes: &[u8]) -> crate::Result<Packet> {
    Packet::decode(bytes).map_err(crate::Error::malformed("FIRASim Packet"))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Issue 19's D11: a replacement to ±1e30 put the ball out of the world; entries the field
    /// cannot hold are refused and counted, the rest applied.
    #[test]
    fn replacements_off_the_field_are_refused() {
        let field = robosoc_geom::FieldPreset::Vsss3v3.geometry();
        let home = RobotId::new(Side::Home, 0);
        let away = RobotId::new(Side::Away, 1);
        let p = replacement_packet(
            &[
                (home, Pose::new(0.3, 0.2, 1.0)),
                (away, Pose::new(1e30, 0.0, 0.0)),
            ],
            Some((Vec2::new(-1e30, 0.0), Vec2::ZERO)),
        );
        let (kept, refused) = placement_within(packet_placement(&p).unwrap(), &field, 10.0);
        assert_eq!(refused, 2);
        assert!(kept.ball.is_none());
        assert_eq!(kept.robots.len(), 1);
        assert_eq!(kept.robots[0].0, home);
        // Inside a goal is on the field; a ball at 50 m/s is not.
        let p = replacement_packet(&[], Some((Vec2::new(0.8, 0.0), Vec2::new(50.0, 0.0))));
        assert_eq!(
            placement_within(packet_placement(&p).unwrap(), &field, 10.0).1,
            1
        );
        let p = replacement_packet(&[], Some((Vec2::new(0.8, 0.0), Vec2::new(2.0, 0.0))));
        assert!(
            placement_within(packet_placement(&p).unwrap(), &field, 10.0)
                .0
                .ball
                .is_some()
        );
    }
}
