//! The thesis reproductions and experiments, each returning a typed report that the binary
//! prints (text or JSON), all built on `robosoc-runtime`'s match and team pipeline:
//!
//! - [`filter_run`], [`filter_sweep`], [`filter_experiments`]: the g-h / g-h-k filters of ch. 5
//!   on sequences and recordings, Tables 5.1–5.9, the penalty and trajectory experiments;
//! - [`motion_trial`]: the motion-control trials and tuning of ch. 6 (Figs 6.33–6.43, Tables
//!   6.2/6.3);
//! - [`scenario`]: formation, about-turn, placement and obstacle scenarios (ch. 4);
//! - [`experiment`]: keeper saves and strategy timing; [`strength`]: team strength over seeds
//!   (whole matches on all cores, with goal credits, stuck-ball share and role flips);
//!   [`tune`]: the stbc parameters tuned by CMA-ES over seeded matches, checked on held-out
//!   seeds;
//! - [`vision`]: Table 3.1 reproduced, accuracy against ground truth, adaptive thresholds;
//! - [`calibrate`]: the `firasim` robot profile fitted to recordings of the league simulator;
//! - [`sim_bench`]: simulation and rendering speed; [`live_bench`]: the live stream under load.

#![warn(missing_docs)]

pub mod calibrate;
mod error;
pub mod experiment;
pub mod filter_experiments;
pub mod filter_run;
pub mod filter_sweep;
pub mod live_bench;
pub mod motion_trial;
pub mod scenario;
pub mod sim_bench;
pub mod soak;
pub mod strength;
pub mod tune;
pub mod vision;

pub use error::{Error, Result};
