//! What the vision stage found in one field, named after SSL-Vision's detection messages
//! (spec `vision.md`); robosoc keeps SI units (metres, radians).

use robosoc_geom::{Side, Vec2};
use serde::{Deserialize, Serialize};

/// One detected ball (SSL-Vision `SSL_DetectionBall`, SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DetectionBall {
    /// Detection confidence, 0..1.
    pub confidence: f32,
    /// Blob area (px), 0 when not measured from an image.
    pub area: u32,
    /// Field x (m).
    pub x: f64,
    /// Field y (m).
    pub y: f64,
    /// Height of the ball centre (m).
    pub z: f64,
    /// Image x of the centroid (px).
    pub pixel_x: f32,
    /// Image y of the centroid (px).
    pub pixel_y: f32,
}

/// One detected robot (SSL-Vision `SSL_DetectionRobot`, SI units).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct DetectionRobot {
    /// Detection confidence, 0..1.
    pub confidence: f32,
    /// Robot number within its team, when the jacket identifies it.
    pub robot_id: Option<u32>,
    /// Field x (m).
    pub x: f64,
    /// Field y (m).
    pub y: f64,
    /// Heading (rad, (-π, π]), when known.
    pub orientation: Option<f64>,
    /// Image x (px).
    pub pixel_x: f32,
    /// Image y (px).
    pub pixel_y: f32,
    /// Height of the measured marker plane (m).
    pub height: f64,
}

/// Everything the vision stage found in one field (SSL-Vision `SSL_DetectionFrame`).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct DetectionFrame {
    /// Frame number (one per field).
    pub frame_number: u64,
    /// Capture time of the image (s, simulated clock).
    pub t_capture: f64,
    /// Time the detections were ready (s, simulated clock: capture + processing).
    pub t_sent: f64,
    /// Camera index.
    pub camera_id: u32,
    /// Ball candidates, best first.
    pub balls: Vec<DetectionBall>,
    /// Home team robots (blue jackets).
    pub robots_home: Vec<DetectionRobot>,
    /// Away team robots (yellow jackets).
    pub robots_away: Vec<DetectionRobot>,
    /// Pixels the stage classified for this frame (incremental tracking shows here).
    pub pixels_processed: u64,
}

impl DetectionFrame {
    /// The robots of one team.
    pub fn robots(&self, side: Side) -> &[DetectionRobot] {
        match side {
            Side::Home => &self.robots_home,
            Side::Away => &self.robots_away,
        }
    }
}

/// A predicted object position for incremental tracking (from the tracker, in field metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prediction {
    /// `None` for the ball, else the robot's team and number.
    pub robot: Option<(Side, u32)>,
    /// Predicted position at the capture time (m).
    pub pos: Vec2,
    /// Speed (m/s), to size the window.
    pub speed: f64,
}
