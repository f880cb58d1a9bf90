//! The strategy stage's interface: what a team sees ([`TeamContext`]), what it is told
//! ([`GameEvent`]) and what it answers ([`Strategy`]).

use crate::placement;
use crate::Error;
use robosoc_geom::{FieldGeometry, RobotId, Side};
use robosoc_track::TrackedWorld;
use robosoc_types::Decision;

/// What a strategy is given each frame.
#[derive(Debug, Clone, Copy)]
pub struct TeamContext<'a> {
    /// The team this strategy plays for.
    pub side: Side,
    /// The tracked world in this team's frame (own goal at -x).
    pub world: &'a TrackedWorld,
    /// Field geometry (symmetric, so it is the same in every team frame).
    pub field: &'a FieldGeometry,
    /// This team's robots, goalkeeper (number 0) first.
    pub robots: &'a [RobotId],
    /// Robot body size (m).
    pub robot_size: f64,
    /// Ball radius (m).
    pub ball_radius: f64,
}

/// A team strategy.
pub trait Strategy: Send {
    /// The team's registered name.
    fn name(&self) -> &str;
    /// Decides every robot's intent for one frame.
    fn decide(&mut self, ctx: &TeamContext<'_>) -> Vec<Decision>;
    /// Forgets internal state (kick-off, half time).
    fn reset(&mut self) {}
    /// A referee decision, as this team sees it (called before the next `decide`).
    fn on_event(&mut self, _event: GameEvent) {}
    /// Replaces the team's tunables from a TOML parameter set while it plays; teams without
    /// tunables refuse.
    fn set_params_toml(&mut self, _toml: &str) -> Result<(), Error> {
        Err(Error::NoTunableParameters {
            team: self.name().to_string(),
        })
    }
    /// A fresh auto placement (Table 4.7) for the referee's set pieces, with this team's
    /// thresholds.
    fn placement(&self) -> placement::AutoPlacement {
        placement::AutoPlacement::default()
    }
    /// The team's set-piece plan: where its robots stand for each stoppage (the league's
    /// positions unless the team has its own).
    fn placer(&self) -> std::sync::Arc<dyn crate::setpiece::Placer> {
        std::sync::Arc::new(crate::setpiece::LeaguePlacer)
    }
    /// The team's current tunables as TOML (empty when it has none).
    fn params_toml(&self) -> String {
        String::new()
    }
}

/// A referee decision in a team's terms (the stage's own plain type, so `play` does not depend
/// on the simulator's referee).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GameEvent {
    /// A kick-off is being set up; `ours` when this team takes it.
    KickOff {
        /// This team kicks off.
        ours: bool,
    },
    /// A free ball is being set up.
    FreeBall,
    /// A penalty kick is being set up; `ours` when this team takes it.
    Penalty {
        /// This team kicks.
        ours: bool,
    },
    /// A free kick is being set up (taken from the penalty mark); `ours` when this team
    /// takes it.
    FreeKick {
        /// This team kicks.
        ours: bool,
    },
    /// A goal kick is being set up; `ours` when this team takes it.
    GoalKick {
        /// This team kicks.
        ours: bool,
    },
    /// A goal; `ours` when this team scored.
    Goal {
        /// This team scored.
        ours: bool,
    },
    /// The set piece is in place and play resumes.
    PlayResumes,
}

impl GameEvent {
    /// True for the stoppages a team is placed for (not a goal, not play resuming).
    pub fn is_set_piece(&self) -> bool {
        !matches!(self, GameEvent::Goal { .. } | GameEvent::PlayResumes)
    }
}
