//! What the strategy asks of each robot (spec `behaviour.md`), which the motion stage turns
//! into wheel speeds (spec `motion.md`).

use robosoc_geom::{RobotId, Vec2, WheelSpeeds};
use serde::{Deserialize, Serialize};

/// What the strategy wants one robot to do this frame, in the same frame as the robot's state.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum Intent {
    /// Brake to a stop.
    Stop,
    /// Raw wheel speeds, passed through (saturated).
    Wheels(WheelSpeeds),
    /// Drive to a point at up to `speed` m/s.
    GoTo {
        /// Target point (m).
        target: Vec2,
        /// Cruise speed (m/s).
        speed: f64,
    },
    /// Turn on the spot to a heading (rad).
    Face {
        /// Target heading (rad).
        angle: f64,
    },
    /// Arrive at a pose: position and final heading, at a final speed (0 = stop there).
    GoToPose {
        /// Target point (m).
        target: Vec2,
        /// Heading on arrival (rad).
        heading: f64,
        /// Speed on arrival (m/s).
        final_speed: f64,
    },
    /// Follow the univector field to `target`, arriving heading `guide` without stopping
    /// (Kim et al.'s move-to-goal field; `motion::univector`).
    Navigate {
        /// Target point (m), e.g. the ball.
        target: Vec2,
        /// Heading to arrive with (rad), e.g. ball → goal.
        guide: f64,
        /// Cruise speed (m/s).
        speed: f64,
    },
    /// Come round behind the ball and push it towards `target` (the targeting law).
    Shoot {
        /// Ball position (m).
        ball: Vec2,
        /// Where the ball should go (m).
        target: Vec2,
    },
}

impl Intent {
    /// Short label for logs.
    pub fn label(&self) -> &'static str {
        match self {
            Intent::Stop => "stop",
            Intent::Wheels(_) => "wheels",
            Intent::GoTo { .. } => "go_to",
            Intent::Face { .. } => "face",
            Intent::GoToPose { .. } => "go_to_pose",
            Intent::Navigate { .. } => "navigate",
            Intent::Shoot { .. } => "shoot",
        }
    }
}

/// One robot's decision for this frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// The robot.
    pub id: RobotId,
    /// What it should do, in the team frame.
    pub intent: Intent,
    /// Behaviour state path, e.g. `Chaser/Keeper/Track`, logged every frame.
    pub state_path: String,
}
