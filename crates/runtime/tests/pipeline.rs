//! The one team pipeline: the defects its three former copies had, fixed once.

use robosoc_geom::{Direction, FieldPreset, Side, Vec2, WheelSpeeds};
use robosoc_motion::Intent;
use robosoc_play::{Decision, Strategy, TeamContext};
use robosoc_runtime::config::{MatchConfig, TeamConfig};
use robosoc_runtime::league::builtin_team;
use robosoc_runtime::pipeline::{Mode, TeamPipeline, Tracking};
use robosoc_runtime::Match;

/// Drives robot 0 forward and decides nothing for the others.
struct OnlyRobotZero;

impl Strategy for OnlyRobotZero {
    fn name(&self) -> &str {
        "only-robot-zero"
    }
    fn decide(&mut self, ctx: &TeamContext<'_>) -> Vec<Decision> {
        ctx.robots
            .iter()
            .filter(|id| id.number == 0)
            .map(|&id| Decision {
                id,
                intent: Intent::Wheels(WheelSpeeds::new(0.5, 0.5)),
                state_path: "Only/Zero".into(),
            })
            .collect()
    }
}

fn stbc_params(name: &str) -> robosoc_play::StbcParams {
    robosoc_play::StbcParams {
        name: name.into(),
        ..Default::default()
    }
}

#[test]
fn a_builtin_yellow_team_plays_with_the_away_teams_own_parameters_and_controller() {
    // Before: every built-in team of `sim serve` got the home team's parameters and the match's
    // controller, so `away_controller` and `away_params` were ignored for yellow.
    let mut cfg = MatchConfig::default();
    cfg.teams[0] = TeamConfig {
        params: Some(stbc_params("home-set")),
        ..TeamConfig::new("stbc")
    };
    cfg.teams[1] = TeamConfig {
        strategy: "stbc".into(),
        controller: Some("tta".into()),
        params: Some(stbc_params("away-set")),
    };
    let field = FieldPreset::Vsss3v3.geometry();
    let yellow = builtin_team(
        &cfg,
        Side::Away,
        "stbc",
        3,
        Direction::NegativeX,
        field.clone(),
    )
    .unwrap();
    assert_eq!(yellow.controller_name(), "tta");
    assert_eq!(yellow.params().unwrap().name, "away-set");
    let blue = builtin_team(&cfg, Side::Home, "stbc", 3, Direction::PositiveX, field).unwrap();
    assert_eq!(blue.controller_name(), "proportional");
    assert_eq!(blue.params().unwrap().name, "home-set");
}

#[test]
fn a_robot_without_a_decision_is_stopped_by_the_pipeline() {
    let cfg = MatchConfig::default();
    let field = FieldPreset::Vsss3v3.geometry();
    let mut team = TeamPipeline::new(
        &cfg,
        &TeamConfig::new("chaser"),
        Side::Home,
        3,
        Direction::PositiveX,
        field,
        Tracking::Shared,
    )
    .unwrap();
    team.set_strategy(Box::new(OnlyRobotZero));
    let cmds = team.decide(&robosoc_types::TrackedWorld::default(), Mode::Play);
    assert_eq!(cmds.len(), 3, "every robot gets a command: {cmds:?}");
    for c in &cmds[1..] {
        assert_eq!(c.wheels, WheelSpeeds::STOP);
        assert_eq!(c.state_path, "Unseen");
    }
    let halted = team.decide(&robosoc_types::TrackedWorld::default(), Mode::Halted);
    assert!(halted.iter().all(|c| c.wheels == WheelSpeeds::STOP));
}

#[test]
fn in_a_match_a_robot_without_a_decision_stops_instead_of_keeping_its_last_command() {
    // Before: the match loop left a robot the strategy skipped on its previous command (only
    // the referee's placement stopped such robots); the client stopped it. One policy now.
    let mut m = Match::new(MatchConfig {
        seed: 4,
        duration: Some(3.0),
        ..MatchConfig::default()
    })
    .unwrap();
    // Let the chasers get every robot moving first.
    for _ in 0..60 {
        m.step();
    }
    m.replace_strategy(Side::Home, Box::new(OnlyRobotZero));
    let mut last = None;
    for _ in 0..30 {
        last = Some(m.step());
    }
    let f = last.unwrap();
    let home: Vec<_> = f.commands.iter().filter(|c| c.team == 1).collect();
    assert_eq!(home.len(), 3, "{home:?}");
    for c in home.iter().filter(|c| c.id != 0) {
        assert_eq!((c.wheel_left, c.wheel_right), (0.0, 0.0), "{c:?}");
        assert_eq!(c.state_path, "Unseen");
    }
    // Robots told to stop come to rest.
    let state = m.simulator().state();
    for r in state
        .robots
        .iter()
        .filter(|r| r.id.side == Side::Home && r.id.number != 0)
    {
        assert!(
            r.vel.norm() < 0.05,
            "robot {} still moves at {:?}",
            r.id.number,
            r.vel
        );
    }
    let _ = Vec2::ZERO;
}
