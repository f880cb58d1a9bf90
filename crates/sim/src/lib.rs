//! The simulated world: physics, referee and synthetic overhead camera.
//!
//! * [`Simulator`]: rapier2d rigid bodies for walls, goals, robots and ball, with a
//!   differential-drive wheel model written here (first-order motors with saturation, no lateral
//!   slip, a longitudinal traction limit) and a rolling ball. Stepped once per 60 Hz frame with
//!   physics sub-steps; bit-for-bit deterministic for the same inputs.
//! * [`RobotProfile`]: named robot and ball models (`thesis`, `firasim` fitted to recordings of
//!   the league's simulator), so every part converts and limits wheel speeds alike.
//! * [`Referee`] and [`rules`]: the league referee's rules (VSSReferee's: goals and kick-offs,
//!   stuck ball, area fouls, goal kicks, a clock that stops outside play) or the thesis's.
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
mod profile;
mod referee;
pub mod rules;

pub use camera::{
    Camera, CameraConfig, CameraFrame, ColourConfig, FrameTruth, JacketLayout, Patch, Rgb,
    RobotTruth,
};
pub use error::Error;
pub use physics::{BallParams, PhysicsParams, RampMotor, RobotParams, Simulator, Touch};
pub use profile::RobotProfile;
pub use referee::{
    clock, ClockStats, GoalCredit, PlacementMode, Referee, RefereeConfig, RefereeEvent,
    RefereeEventKind, Score, DEFLECTION_WINDOW_S,
};
pub use rules::{Call, RuleParams, RuleSet, Rules};
