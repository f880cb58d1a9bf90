//! What an environment plays: field, robot profile, rules, who the other robots are, which
//! robots the agent drives, the step length and the reward weights.

use serde::{Deserialize, Serialize};

/// Which robots the agent drives.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Controlled {
    /// Home robot 0 (rSoccer's `VSS-v0`).
    #[default]
    One,
    /// Every home robot: one observation, two wheel speeds per robot.
    Team,
    /// Every robot of both teams, each with its own observation in its team's frame (the
    /// multi-agent environment).
    All,
}

/// Where an episode starts.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Start {
    /// Robots and ball at random, 0.1 m inside the field and apart, any heading (rSoccer's).
    #[default]
    Random,
    /// The referee's opening kick-off.
    Kickoff,
}

/// The weights of rSoccer's `VSS-v0` reward terms.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RewardWeights {
    /// Reward for a goal scored (and minus it for one conceded); the episode ends.
    pub goal: f64,
    /// Move-to-ball: the robot's velocity towards the ball over 0.4 m/s, clipped to ±5.
    pub move_to_ball: f64,
    /// Ball potential gradient: the change of the ball's potential (nearer the opponent goal,
    /// higher) × 3 per second of step, clipped to ±5.
    pub ball_grad: f64,
    /// Energy: minus the sum of the two wheels' speeds in rad/s.
    pub energy: f64,
}

impl Default for RewardWeights {
    fn default() -> Self {
        RewardWeights {
            goal: 10.0,
            move_to_ball: 0.2,
            ball_grad: 0.8,
            energy: 2e-4,
        }
    }
}

/// An environment's settings; every one has a default, so `{}` is rSoccer's `VSS-v0` on the
/// VSSS 3 v 3 field with the thesis robot and the league's rules.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct EnvConfig {
    /// Field preset (`vsss-3v3`, `vsss-5v5`, `mirosot-s`, …).
    pub field: String,
    /// Robot profile: `thesis`, `firasim` or a profile TOML file.
    pub robot: String,
    /// Rule set: `vssref` (the league's referee) or `thesis`.
    pub rules: String,
    /// The opponents: `ou` (rSoccer's random wheel speeds) or a registered team.
    pub opponent: String,
    /// The agent's team mates: `ou` or a registered team (its robots the agent does not drive).
    pub teammates: String,
    /// Which robots the agent drives.
    pub controlled: Controlled,
    /// Frames of 1/60 s per step.
    pub frame_skip: u32,
    /// Steps after which an episode is truncated (1 800 steps of one frame: rSoccer's 30 s).
    pub max_steps: u64,
    /// Where episodes start.
    pub start: Start,
    /// Reward weights.
    pub reward: RewardWeights,
    /// Wheel speeds below this (m/s) are zero (rSoccer's dead zone).
    pub deadzone: f64,
    /// A whole match configuration in TOML (tracking, vision noise, team parameters, …) that
    /// the settings above are applied on top of.
    pub match_toml: Option<String>,
}

impl Default for EnvConfig {
    fn default() -> Self {
        EnvConfig {
            field: "vsss-3v3".into(),
            robot: "thesis".into(),
            rules: "vssref".into(),
            opponent: "ou".into(),
            teammates: "ou".into(),
            controlled: Controlled::One,
            frame_skip: 1,
            max_steps: 1800,
            start: Start::Random,
            reward: RewardWeights::default(),
            deadzone: 0.05,
            match_toml: None,
        }
    }
}

impl EnvConfig {
    /// Parses JSON settings (unknown keys are errors, missing keys take defaults).
    pub fn from_json(text: &str) -> crate::Result<Self> {
        serde_json::from_str(text).map_err(|e| crate::Error::Invalid(format!("env config: {e}")))
    }
}
