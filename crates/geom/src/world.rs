use serde::{Deserialize, Serialize};
use std::f64::consts::PI;
use std::fmt;

use crate::{normalize_angle, Pose, Vec2};

/// Frames per second of the control loop (one interlaced field per frame, spec `system.md`).
pub const FRAME_RATE: f64 = 60.0;
/// Frame period T = 1/60 s.
pub const FRAME_DT: f64 = 1.0 / FRAME_RATE;

/// Which of the two teams.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Side {
    /// The home team (blue jackets by default).
    Home,
    /// The away team (yellow jackets by default).
    Away,
}

impl Side {
    /// The other team.
    pub fn other(self) -> Side {
        match self {
            Side::Home => Side::Away,
            Side::Away => Side::Home,
        }
    }

    /// Index 0 for home, 1 for away.
    pub fn index(self) -> usize {
        self as usize
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        match self {
            Side::Home => "home",
            Side::Away => "away",
        }
    }
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A robot's identity: its team and its number within the team (0-based).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct RobotId {
    /// Team.
    pub side: Side,
    /// Number within the team, 0 is the goalkeeper by convention.
    pub number: u8,
}

impl RobotId {
    /// Builds an id.
    pub fn new(side: Side, number: u8) -> Self {
        RobotId { side, number }
    }
}

impl fmt::Display for RobotId {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}{}", self.side, self.number)
    }
}

/// The direction a team attacks in world coordinates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Direction {
    /// Attacks the goal at +x (own goal at -x).
    PositiveX,
    /// Attacks the goal at -x (own goal at +x).
    NegativeX,
}

impl Direction {
    /// The opposite direction.
    pub fn flipped(self) -> Direction {
        match self {
            Direction::PositiveX => Direction::NegativeX,
            Direction::NegativeX => Direction::PositiveX,
        }
    }

    /// +1 or -1.
    pub fn sign(self) -> f64 {
        match self {
            Direction::PositiveX => 1.0,
            Direction::NegativeX => -1.0,
        }
    }
}

/// The team-relative frame: every strategy sees its own goal at -x and attacks +x.
///
/// For a team attacking -x it is a rotation by π about the centre (not a mirror), so angles stay
/// counter-clockwise and a robot's left stays its left.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct TeamFrame {
    /// The world direction this team attacks.
    pub attack: Direction,
}

impl TeamFrame {
    /// Frame of a team attacking `attack`.
    pub fn new(attack: Direction) -> Self {
        TeamFrame { attack }
    }

    fn flipped(&self) -> bool {
        self.attack == Direction::NegativeX
    }

    /// World point → team point.
    pub fn point_to_team(&self, p: Vec2) -> Vec2 {
        if self.flipped() {
            -p
        } else {
            p
        }
    }

    /// Team point → world point (the transform is its own inverse).
    pub fn point_to_world(&self, p: Vec2) -> Vec2 {
        self.point_to_team(p)
    }

    /// World vector (velocity, displacement) → team vector.
    pub fn vector_to_team(&self, v: Vec2) -> Vec2 {
        self.point_to_team(v)
    }

    /// World angle → team angle.
    pub fn angle_to_team(&self, a: f64) -> f64 {
        if self.flipped() {
            normalize_angle(a + PI)
        } else {
            normalize_angle(a)
        }
    }

    /// Team angle → world angle.
    pub fn angle_to_world(&self, a: f64) -> f64 {
        self.angle_to_team(a)
    }

    /// World pose → team pose.
    pub fn pose_to_team(&self, p: Pose) -> Pose {
        let q = self.point_to_team(p.position());
        Pose::new(q.x, q.y, self.angle_to_team(p.theta))
    }

    /// Team pose → world pose.
    pub fn pose_to_world(&self, p: Pose) -> Pose {
        self.pose_to_team(p)
    }
}

/// Exact state of one robot (ground truth or an estimate).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RobotState {
    /// Identity.
    pub id: RobotId,
    /// Pose (m, rad).
    pub pose: Pose,
    /// Linear velocity (m/s).
    pub vel: Vec2,
    /// Angular velocity (rad/s).
    pub omega: f64,
}

/// Exact state of the ball.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct BallState {
    /// Centre position (m).
    pub pos: Vec2,
    /// Velocity (m/s).
    pub vel: Vec2,
}

/// The whole world at one instant: the simulator's ground truth.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct WorldState {
    /// Frame number since the start of the match.
    pub frame: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Every robot, home team first, then by number.
    pub robots: Vec<RobotState>,
    /// The ball.
    pub ball: BallState,
}

impl WorldState {
    /// The state of one robot.
    pub fn robot(&self, id: RobotId) -> Option<&RobotState> {
        self.robots.iter().find(|r| r.id == id)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn team_frame_puts_own_goal_at_negative_x() {
        let away = TeamFrame::new(Direction::NegativeX);
        // The away team's own goal is at world +x; in its own frame it must be at -x.
        let own_goal = away.point_to_team(Vec2::new(0.75, 0.0));
        assert_eq!(own_goal, Vec2::new(-0.75, -0.0));
        let p = Pose::new(0.3, -0.2, 0.5);
        let t = away.pose_to_team(p);
        assert!((t.x + 0.3).abs() < 1e-12 && (t.y - 0.2).abs() < 1e-12);
        assert!((t.theta - normalize_angle(0.5 + PI)).abs() < 1e-12);
        let back = away.pose_to_world(t);
        assert!((back.x - p.x).abs() < 1e-12 && (back.theta - p.theta).abs() < 1e-12);
        let home = TeamFrame::new(Direction::PositiveX);
        assert_eq!(home.pose_to_team(p), p);
    }
}

/// Left and right wheel rim speeds (m/s): the command sent to a bi-wheeled robot each frame.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct WheelSpeeds {
    /// Left wheel rim speed (m/s), positive drives forward.
    pub left: f64,
    /// Right wheel rim speed (m/s), positive drives forward.
    pub right: f64,
}

impl WheelSpeeds {
    /// Both wheels stopped.
    pub const STOP: WheelSpeeds = WheelSpeeds {
        left: 0.0,
        right: 0.0,
    };

    /// Builds a command.
    pub fn new(left: f64, right: f64) -> Self {
        WheelSpeeds { left, right }
    }

    /// Scales both wheels by one factor so neither exceeds `max` in magnitude, keeping the
    /// curvature of the commanded path.
    pub fn saturated(self, max: f64) -> Self {
        let m = self.left.abs().max(self.right.abs());
        if m > max && m > 0.0 {
            let k = max / m;
            WheelSpeeds::new(self.left * k, self.right * k)
        } else {
            self
        }
    }

    /// Wheel speeds for a forward speed `v` (m/s) and turn rate `omega` (rad/s) of a robot
    /// whose wheels are `wheel_base` metres apart.
    pub fn from_unicycle(v: f64, omega: f64, wheel_base: f64) -> Self {
        let d = omega * wheel_base / 2.0;
        WheelSpeeds::new(v - d, v + d)
    }
}
