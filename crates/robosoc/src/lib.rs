//! robosoc: the strategy server of a robot-soccer team, with its simulator and match log.
//!
//! This crate is the glue and the CLI: [`MatchConfig`] gathers every stage's parameters,
//! [`Match`] runs the 60 Hz pipeline of spec `system.md` §1.3 — camera → vision → tracking →
//! strategy → motion → simulator → referee — through each stage's trait, times every stage
//! against the 16.67 ms budget, and produces one log record per frame. The stages themselves
//! live in their own crates (`robosoc-geom`, `-sim`, `-vision`, `-track`, `-play`, `-motion`,
//! `-log`).

#![warn(missing_docs)]

pub mod bench;
pub mod bench_live;
pub mod capture;
pub mod clock;
pub mod config;
pub mod distributed;
pub mod experiment;
pub mod filter_cli;
pub mod filter_experiments;
pub mod filter_run;
pub mod filter_sweep;
pub mod fira_cli;
pub mod import;
pub mod match_loop;
pub mod motion_cli;
pub mod motion_trial;
pub mod play_cli;
pub mod plot_cli;
pub mod radio_cli;
pub mod record;
pub mod report;
pub mod ring;
pub mod scenario;
pub mod serve_cli;
pub mod ssl_vision;
pub mod stats_cli;
pub mod team_client;
pub mod timing;
#[cfg(feature = "v4l2")]
pub mod v4l2;
pub mod vision_cli;
pub mod vision_tools;
pub mod watch_cli;

pub use config::{MatchConfig, VisionKind};
pub use match_loop::{Match, MatchSummary};
