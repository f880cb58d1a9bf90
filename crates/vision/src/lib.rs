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

pub mod annotate;
pub mod calibrate;
pub mod colour_space;
mod error;
pub mod files;
mod ideal;
pub mod label;
pub mod lut;
pub mod merge;
pub mod opencv;
pub mod pattern;
mod pipeline;
pub mod region;
pub mod stereo;

pub use error::Error;
pub use ideal::{IdealVision, IdealVisionConfig};
pub use pipeline::{
    AdaptiveThresholds, CameraVision, CameraVisionConfig, FieldMode, JacketColours, PatternFit,
    Projection,
};
pub use region::Region;
pub use robosoc_types::{DetectionBall, DetectionFrame, DetectionRobot, Prediction};

use image::RgbImage;
use robosoc_geom::{PinholeCamera, WorldState};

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

/// Test fixtures shared by the stage's unit tests.
#[cfg(test)]
pub(crate) mod test_support {
    use crate::JacketColours;
    use robosoc_geom::PinholeCamera;

    /// The thesis-like jacket colours with one id colour.
    pub fn colours() -> JacketColours {
        JacketColours {
            home_team: [30, 80, 235],
            away_team: [245, 220, 30],
            ids: vec![[40, 200, 60]],
            ball: [255, 125, 15],
            patch_area: 0.002,
            heading_offset: 0.0,
            patch_separation: 0.035,
        }
    }

    /// A 320 × 240 camera 2 m over the field centre, 100 px per metre on the floor.
    pub const WIDE: PinholeCamera = PinholeCamera {
        width: 320,
        height: 240,
        focal_px: 200.0,
        cx: 159.5,
        cy: 119.5,
        height_m: 2.0,
        k1: 0.0,
        x0: 0.0,
    };
}
