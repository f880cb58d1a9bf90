//! The simulated world: physics, referee and synthetic overhead camera.
//!
//! * [`Simulator`]: rapier2d rigid bodies for walls, goals, robots and ball, with a
//!   differential-drive wheel model written here (first-order motors with saturation, no lateral
//!   slip, a longitudinal traction limit) and a rolling ball. Stepped once per 60 Hz frame with
//!   physics sub-steps; bit-for-bit deterministic for the same inputs.
//! * [`Referee`]: a subset of the VSSS rules (goals, kick-offs, halves, free ball, penalties).
//! * [`Camera`]: renders what a camera 2 m above the centre would see, with the error sources of
//!   spec `vision.md` §3 (sensor noise, light flicker, vignetting, optional distortion,
//!   interlacing and motion blur), and carries the exact ground truth of every frame.
//!
//! Spec: `system.md` §1.2–1.3 (platform and timing), `vision.md` §2–3 (set-up, error sources).

#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod camera;
mod error;
mod physics;
mod referee;

pub use camera::{
    Camera, CameraConfig, CameraFrame, ColourConfig, FrameTruth, JacketLayout, Patch, Rgb,
    RobotTruth,
};
pub use error::Error;
pub use physics::{BallParams, PhysicsParams, RobotParams, Simulator};
pub use referee::{PlacementMode, Referee, RefereeConfig, RefereeEvent, RefereeEventKind, Score};
