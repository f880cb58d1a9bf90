//! The vision stage: turns what the camera saw into [`DetectionFrame`]s, one per 60 Hz field.
//!
//! Spec: `vision.md` (thesis ch. 3). The stage's interface is the [`Vision`] trait and the
//! detection types, whose fields are named after SSL-Vision's `SSL_DetectionRobot` /
//! `SSL_DetectionBall` so they map one to one (robosoc keeps SI units: metres and radians).
//! Two implementations:
//!
//! * [`IdealVision`]: ground truth plus Gaussian noise and drop-outs, the reference point;
//! * [`CameraVision`]: the thesis's pipeline on camera images — [`colour_space`] conversions
//!   (eqs 3.7, 3.11–3.13), the four classifiers of Table 3.1 ([`lut`]), connected components
//!   ([`label`], §3.3), jackets → poses (§3.3, Figs 3.4–3.5), incremental tracking windows
//!   (§3.5) and per-field processing of interlaced frames (§3.1.1).

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod calibrate;
pub mod colour_space;
mod error;
mod ideal;
pub mod label;
pub mod lut;
mod pipeline;
pub mod stereo;

pub use error::Error;
pub use ideal::{IdealVision, IdealVisionConfig};
pub use pipeline::{
    AdaptiveThresholds, CameraVision, CameraVisionConfig, FieldMode, JacketColours, Prediction,
    Projection,
};

use image::RgbImage;
use robosoc_geom::{PinholeCamera, Side, WorldState};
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

/// What the vision stage is given each frame.
#[derive(Debug, Clone, Copy)]
pub struct VisionInput<'a> {
    /// Frame number.
    pub frame: u64,
    /// Capture time (s).
    pub time: f64,
    /// The camera image, when the match renders one.
    pub image: Option<&'a RgbImage>,
    /// The camera model the image was taken with.
    pub camera: &'a PinholeCamera,
    /// Ground truth (only ideal vision may read it).
    pub truth: &'a WorldState,
    /// Where the tracker expects each object at this capture (for incremental tracking).
    pub predictions: &'a [Prediction],
}

/// The vision stage: one call per frame.
pub trait Vision: Send {
    /// Short name for logs and reports (e.g. `ideal`).
    fn name(&self) -> &str;
    /// True when the stage needs the rendered image (the match loop renders only then).
    fn needs_image(&self) -> bool;
    /// Finds the objects in one frame.
    fn process(&mut self, input: &VisionInput<'_>) -> DetectionFrame;
    /// The colour thresholds in use, one `(class, min, max)` per class, for a tuning screen
    /// [Fig 3.46]; empty for stages without colour classes.
    fn colour_thresholds(&self) -> Vec<lut::ClassThresholds> {
        Vec::new()
    }
    /// Replaces the colour thresholds and re-posts the look-up tables [Fig 3.47], between two
    /// frames.
    fn set_colour_thresholds(&mut self, _t: &[lut::ClassThresholds]) -> Result<(), Error> {
        Err(Error::NoColourThresholds {
            stage: self.name().to_string(),
        })
    }
}
