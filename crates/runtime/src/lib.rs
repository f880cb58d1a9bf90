//! The running pipelines of robosoc (spec `system.md` §1.3): everything that plays, as opposed
//! to the stages it is built from.
//!
//! - [`config`]: [`MatchConfig`], every parameter of every stage, in TOML;
//! - [`match_loop`]: [`Match`], the 60 Hz loop camera → vision → tracking → strategy → motion →
//!   simulator → referee on the built-in simulator;
//! - [`pipeline`]: [`TeamPipeline`], the one implementation of a team's half of the loop —
//!   tracking → strategy → motion for one team, with its own parameters, controller and stop
//!   policy — used by the match loop, by `robosoc play` and by `sim serve`'s built-in teams;
//! - [`league`]: the league loops built on it — our team as a client of an outside world
//!   (FIRASim, SSL-Vision + radio) and our simulator behind FIRASim's protocol;
//! - [`node`]: a vision node of the two-camera set-up (§3.8); [`detect`]: the vision stage on
//!   recordings; [`camera`]: the synthetic camera and colour vision of a configuration; `live`
//!   (cargo feature `web`, on by default): the web app's analyst and the live-control loop;
//!   `foxglove_live` (same feature): the live match on Foxglove's WebSocket protocol;
//!   [`timing`] and [`clock`].

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod camera;
pub mod clock;
pub mod config;
pub mod detect;
mod error;
#[cfg(feature = "web")]
pub mod foxglove_live;
pub mod league;
#[cfg(feature = "web")]
pub mod live;
pub mod match_loop;
pub mod node;
pub mod pipeline;
pub mod timing;

pub use config::{MatchConfig, VisionKind};
pub use error::{Error, Result};
pub use match_loop::{Match, MatchSummary};
pub use pipeline::TeamPipeline;
