//! The tracking stage's estimates: pose and velocity of every robot and the ball
//! (spec `tracking.md`).

use robosoc_geom::{Pose, RobotId, TeamFrame, Vec2};
use serde::{Deserialize, Serialize};

/// How sure the tracker is of an object.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum TrackHealth {
    /// Seen, but fewer times than needed to be confirmed.
    Tentative,
    /// Detected this frame and confirmed.
    #[default]
    Tracking,
    /// Not detected for a few frames; the estimate coasts on the prediction.
    Coasting,
    /// Not detected for longer than the coasting limit; the estimate is the last one, at rest.
    Lost,
}

impl TrackHealth {
    /// Lower-case name for logs.
    pub fn name(self) -> &'static str {
        match self {
            TrackHealth::Tentative => "tentative",
            TrackHealth::Tracking => "tracking",
            TrackHealth::Coasting => "coasting",
            TrackHealth::Lost => "lost",
        }
    }
}

/// Estimated state of one robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackedRobot {
    /// Identity.
    pub id: RobotId,
    /// Estimated pose.
    pub pose: Pose,
    /// Estimated velocity (m/s).
    pub vel: Vec2,
    /// Estimated angular velocity (rad/s).
    pub omega: f64,
    /// True when a detection updated the track this frame.
    pub visible: bool,
    /// Frames since the last detection (0 when visible).
    pub missing_frames: u32,
    /// Track health.
    #[serde(default)]
    pub health: TrackHealth,
}

/// Estimated state of the ball.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackedBall {
    /// Estimated position (m).
    pub pos: Vec2,
    /// Estimated velocity (m/s).
    pub vel: Vec2,
    /// True when a detection updated the track this frame.
    pub visible: bool,
    /// Frames since the last detection (0 when visible).
    pub missing_frames: u32,
    /// Track health.
    #[serde(default)]
    pub health: TrackHealth,
}

/// The tracking stage's output for one frame, in world coordinates.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TrackedWorld {
    /// Frame number.
    pub frame: u64,
    /// Time of the underlying capture (s).
    pub time: f64,
    /// Every robot that has been seen at least once.
    pub robots: Vec<TrackedRobot>,
    /// The ball, once it has been seen.
    pub ball: Option<TrackedBall>,
}

impl TrackedWorld {
    /// One robot's estimate.
    pub fn robot(&self, id: RobotId) -> Option<&TrackedRobot> {
        self.robots.iter().find(|r| r.id == id)
    }

    /// The same world seen through a team frame (own goal at -x).
    pub fn to_team_frame(&self, frame: TeamFrame) -> TrackedWorld {
        TrackedWorld {
            frame: self.frame,
            time: self.time,
            robots: self
                .robots
                .iter()
                .map(|r| TrackedRobot {
                    pose: frame.pose_to_team(r.pose),
                    vel: frame.vector_to_team(r.vel),
                    ..*r
                })
                .collect(),
            ball: self.ball.map(|b| TrackedBall {
                pos: frame.point_to_team(b.pos),
                vel: frame.vector_to_team(b.vel),
                ..b
            }),
        }
    }
}
