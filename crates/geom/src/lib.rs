//! Geometry shared by every stage: SI units, [`Vec2`], [`Pose`], angle normalisation,
//! team-relative frames and the field presets.
//!
//! Spec: `system.md` §1.2 (platform, field notes) and `vision.md` §2. Conventions that hold in
//! every crate of the workspace:
//!
//! * metres, seconds, radians, kilograms inside; cm and degrees only at the edges;
//! * the field origin is the centre of the field, +x points to the goal the *home* team attacks
//!   at kick-off, +y to the left of that, angles counter-clockwise and normalised to (-π, π];
//! * a team's strategy sees the world through a [`TeamFrame`], in which its own goal is at -x.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod angle;
mod camera;
mod error;
mod field;
mod vec2;
mod world;

pub use angle::{angle_diff, deg, normalize_angle, rad, unwrap_towards};
pub use camera::PinholeCamera;
pub use error::Error;
pub use field::{FieldGeometry, FieldPreset};
pub use vec2::{Pose, Vec2};
pub use world::{
    BallState, Direction, RobotId, RobotState, Side, TeamFrame, WheelSpeeds, WorldState, FRAME_DT,
    FRAME_RATE,
};
