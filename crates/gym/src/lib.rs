//! Reinforcement-learning environments on robosoc's whole match loop: the simulator, the
//! referee and the other robots' teams (spec `system.md` §1.3, the 60 Hz frame), with one or
//! more robots driven by a learning agent instead of by their team.
//!
//! The observation, action and reward of [`Env`] follow rSoccer's `VSS-v0` (`rsoccer-gym`,
//! robocin) so that a policy or a training script ports across:
//!
//! - observation: 40 numbers for 3 v 3 — the ball (x, y, vx, vy), then each own robot (x, y,
//!   sin θ, cos θ, vx, vy, ω), the agent's robot first, then each opponent (x, y, vx, vy, ω);
//!   positions over the field's half length plus its goal-area depth, speeds over the robot's
//!   top rim speed, turn rates over that speed divided by half the wheel base, each clipped to
//!   ±1.2; always in the agent's team frame (its team attacks +x);
//! - action: two wheel speeds in [-1, 1], fractions of the robot profile's top rim speed, with
//!   rSoccer's 0.05 m/s dead zone;
//! - reward: ±10 for a goal (which ends the episode), else 0.2 × move-to-ball + 0.8 × ball
//!   potential gradient + 2·10⁻⁴ × energy, rSoccer's terms and weights ([`RewardWeights`]);
//! - other robots: rSoccer's Ornstein–Uhlenbeck random wheel speeds, or any registered team
//!   (`chaser`, `stbc`, `idle`, …) playing through the same pipeline as in a match.
//!
//! [`Controlled`] picks one robot (`VSS-v0`), the whole home team, or every robot of both
//! teams (the multi-agent environment). [`VecEnv`] steps N environments on a thread pool with
//! the same-step auto-reset of Gymnasium's vector API. Every episode is reproducible from its
//! seed.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod config;
mod env;
mod error;
mod ou;
mod vec_env;

pub use config::{Controlled, EnvConfig, RewardWeights, Start};
pub use env::{Env, Norms, Rewards, Step, NORM_BOUND};
pub use error::{Error, Result};
pub use ou::OrnsteinUhlenbeck;
pub use vec_env::{VecEnv, VecStep};
