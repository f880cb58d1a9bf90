//! The strategy stage: each team's [`Strategy`] looks at the tracked world in its own team frame
//! (own goal at -x) and decides an [`Intent`] and a behaviour state path for every robot.
//!
//! Spec: `behaviour.md` (thesis ch. 4, App. A). This crate defines the stage interface, the
//! registry that picks teams by name ([`make_strategy`]) and two baselines kept for good as
//! opponents and reference points: [`Chaser`] (keeper follows the ball on its goal line, field
//! players drive at the ball and push it towards the opponent goal) and [`Idle`] (everyone
//! stands still), and a stronger one, [`vss`] (two strikers on univector fields and a keeper
//! that clears to the side, from the public description of strong VSSS teams). [`stbc`] is the
//! thesis's State Transition Based Control engine [§4.1–4.2]
//! (state tables, sensor and behavioural hysteresis, hierarchy with sub-state reset, state
//! paths and transition counts) on which the thesis's team is being built; [`goalie`] is the
//! Appendix A goalkeeper on it (transition tables G1–G20, timer C1–C4 and targets T1–T16 of
//! the spec as tests), and [`roles`] the two-field-robot role selection of Table 4.5 (rows
//! R1–R9 as tests), and [`zones`] the defender's and attacker's zone machines with back-off
//! (rows D1–D8, O1–O5), and [`cshoot`] the CShoot and Clear Ball sub-machines (rows K1–K9,
//! CB1–CB3), and [`formation`] turning on the spot, the moving contingent and the synchronised
//! about-turn (Tables 4.8–4.10; rows Q1–Q2, M1–M5, A1–A6), and [`avoid`] obstacle avoidance by side
//! positions (Fig 4.17; rows V1–V4), and [`placement`] the group auto placement (Table 4.7; rows
//! P1–P3) that drives the referee's set pieces, and [`setpiece`] the set-piece positions it
//! drives to (also the answer to an outside referee). [`StbcTeam`] wires them into a team:
//! `stbc-thesis` plays the thesis's team ([`StbcParams::thesis`]); `stbc` adds robosoc's plays
//! (wall spin as CShoot's WallSpin state W1–W4, the keeper's spin clear and ball-behind rule,
//! unstick and press, going round the ball, the penalty aim, role hysteresis, and [`restart`]'s
//! first action after a restart, off by default: measured no better) with the values `robosoc experiment tune` found.

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod avoid;
mod chaser;
pub mod cshoot;
mod error;
pub mod formation;
pub mod goalie;
pub mod moves;
pub mod params;
pub mod placement;
pub mod restart;
pub mod roles;
pub use robosoc_types::setpiece;
pub mod stbc;
mod strategy;
mod team;
pub mod vss;
pub mod zones;

pub use chaser::{Chaser, ChaserParams};
pub use error::Error;
pub use params::StbcParams;
pub use robosoc_types::Decision;
pub use strategy::{GameEvent, Strategy, TeamContext};
pub use team::StbcTeam;
pub use vss::{Vss, VssParams};

use robosoc_types::Intent;

/// Every registered team name.
pub const STRATEGY_NAMES: [&str; 5] = ["chaser", "idle", "stbc", "stbc-thesis", "vss"];

/// Builds a registered team by name.
pub fn make_strategy(name: &str) -> Result<Box<dyn Strategy>, Error> {
    match name {
        "chaser" => Ok(Box::new(Chaser::new(ChaserParams::default()))),
        "idle" => Ok(Box::new(Idle)),
        "stbc" => Ok(Box::new(StbcTeam::new(StbcParams::default()))),
        "stbc-thesis" => Ok(Box::new(StbcTeam::named(
            "stbc-thesis",
            StbcParams::thesis(),
        ))),
        "vss" => Ok(Box::new(Vss::new(VssParams::default()))),
        other => Err(Error::UnknownName {
            kind: "team",
            name: other.to_string(),
            expected: STRATEGY_NAMES.join(", "),
        }),
    }
}

/// Everyone stops: a reference opponent for experiments.
#[derive(Debug, Clone, Copy, Default)]
pub struct Idle;

impl Strategy for Idle {
    fn name(&self) -> &str {
        "idle"
    }

    fn decide(&mut self, ctx: &TeamContext<'_>) -> Vec<Decision> {
        ctx.robots
            .iter()
            .map(|&id| Decision {
                id,
                intent: Intent::Stop,
                state_path: "Idle".into(),
            })
            .collect()
    }
}
