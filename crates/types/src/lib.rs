//! The plain values that pass between robosoc's stages, so that each stage depends on this crate
//! rather than on the stage that produces them (spec `system.md` §1.3's data flow):
//!
//! - [`detection`]: what vision found in a field ([`DetectionFrame`], SSL-Vision's layout, §3)
//!   and where tracking expects each object next ([`Prediction`], the incremental-tracking
//!   windows of §3.5);
//! - [`tracked`]: the tracking stage's estimates ([`TrackedWorld`], §5);
//! - [`intent`]: what the strategy asks of each robot ([`Intent`], [`Decision`], ch. 4) for the
//!   motion stage (ch. 6);
//! - [`setpiece`]: the one table of set-piece positions (kick-off, free ball, penalty, goal and
//!   free kick) that the referee places robots on and the teams answer an outside referee with
//!   [Table 4.7].

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod detection;
pub mod intent;
pub mod setpiece;
pub mod tracked;

pub use detection::{DetectionBall, DetectionFrame, DetectionRobot, Prediction};
pub use intent::{Decision, Intent};
pub use tracked::{TrackHealth, TrackedBall, TrackedRobot, TrackedWorld};
