//! Whole-match behaviour: frame count, score, determinism, log round trip.

use robosoc_log::{read_log, LogWriter};
use robosoc_runtime::{Match, MatchConfig, VisionKind};

fn config(seed: u64, secs: f64) -> MatchConfig {
    MatchConfig {
        seed,
        duration: Some(secs),
        ..MatchConfig::default()
    }
}

#[test]
fn sixty_second_chaser_match_logs_3600_frames_and_its_score() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("m.mcap");
    let mut m = Match::new(config(3, 60.0)).unwrap();
    let mut w = LogWriter::create(&path, &m.metadata()).unwrap();
    m.run(|f| w.write_frame(f)).unwrap();
    w.finish().unwrap();
    let s = m.summary();
    let log = read_log(&path).unwrap();
    assert!(log.recovery.clean());
    assert_eq!(log.frames.len(), 3600);
    assert_eq!(s.frames, 3600);
    let last = log.frames.last().unwrap();
    assert_eq!(
        (last.score_home, last.score_away),
        (s.score.home, s.score.away)
    );
    // Every goal event in the log adds up to the final score.
    let goals = log
        .frames
        .iter()
        .flat_map(|f| &f.events)
        .filter(|e| e.kind == "goal")
        .count() as u32;
    assert_eq!(goals, s.score.home + s.score.away);
    // Frame numbers are consecutive and time comes from them.
    for (i, f) in log.frames.iter().enumerate() {
        assert_eq!(f.frame_number, i as u64);
        assert!((f.sim_time - i as f64 / 60.0).abs() < 1e-9);
        assert_eq!(f.commands.len(), 6);
        assert!(f
            .commands
            .iter()
            .all(|c| c.state_path.starts_with("Chaser/")));
        assert_eq!(f.truth_robots.len(), 6);
    }
    let meta = log.metadata.unwrap();
    assert_eq!(meta.seed, 3);
    assert_eq!(meta.robots.len(), 6);
    assert!((meta.robots[0].mass - 0.5).abs() < 1e-12);
    assert!(MatchConfig::from_toml(&meta.config_toml).unwrap() == *m.config());
}

#[test]
fn same_seed_same_trajectory_different_seed_different() {
    let run = |seed| {
        let mut m = Match::new(config(seed, 20.0)).unwrap();
        m.run(|_| Ok::<(), ()>(())).unwrap();
        m.summary()
    };
    let (a, b, c) = (run(7), run(7), run(8));
    assert_eq!(a.trajectory_hash, b.trajectory_hash);
    assert_eq!(a.score, b.score);
    assert_ne!(a.trajectory_hash, c.trajectory_hash);
}

#[test]
fn camera_vision_plays_a_match_and_sees_every_robot() {
    let mut cfg = config(2, 3.0);
    cfg.vision.kind = VisionKind::Camera;
    let mut m = Match::new(cfg).unwrap();
    let mut seen = 0;
    let mut err_sum = 0.0;
    m.run(|f| {
        let d = f.detection.as_ref().unwrap();
        for (team, list) in [(1, &d.robots_blue), (2, &d.robots_yellow)] {
            for r in list {
                let t = f
                    .truth_robots
                    .iter()
                    .find(|t| t.team == team && Some(t.id) == r.robot_id)
                    .unwrap();
                err_sum += (r.x - t.x).hypot(r.y - t.y);
                seen += 1;
            }
        }
        assert!(!d.balls.is_empty() || f.frame_number > 0);
        // The g-h tracker is the default and the log carries each track's health.
        if f.frame_number > 10 && f.events.is_empty() {
            assert!(f
                .tracked_robots
                .iter()
                .all(|r| r.health != robosoc_log::proto::TrackHealth::Unspecified as i32));
        }
        Ok::<(), ()>(())
    })
    .unwrap();
    assert!(
        seen >= 180 * 6 * 99 / 100,
        "robots detected {seen} of {}",
        180 * 6
    );
    let mean = err_sum / seen as f64;
    assert!(mean < 0.004, "mean position error {mean} m");
}

#[test]
fn five_a_side_and_thesis_fields_play() {
    for preset in ["vsss-5v5", "thesis"] {
        let mut cfg = config(1, 2.0);
        cfg.field_preset = preset.into();
        let mut m = Match::new(cfg).unwrap();
        let f = m.step();
        let n = if preset == "vsss-5v5" { 10 } else { 6 };
        assert_eq!(f.truth_robots.len(), n, "{preset}");
    }
}

#[test]
fn invalid_configs_are_refused() {
    let mut cfg = config(1, 1.0);
    cfg.field_preset = "moon".into();
    assert!(Match::new(cfg)
        .err()
        .unwrap()
        .to_string()
        .contains("unknown field preset 'moon'"));
    let mut cfg = config(1, 1.0);
    cfg.duration = Some(-3.0);
    assert!(Match::new(cfg)
        .err()
        .unwrap()
        .to_string()
        .contains("duration"));
}

#[test]
fn example_config_loads_and_plays() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../examples/match.toml");
    let cfg = MatchConfig::from_toml(&std::fs::read_to_string(path).unwrap()).unwrap();
    cfg.validate().unwrap();
    assert_eq!(cfg.seed, 11);
    assert_eq!(cfg.vision.kind, VisionKind::Camera);
    assert!(cfg.camera.interlaced);
    let mut short = cfg.clone();
    short.duration = Some(1.0);
    let mut m = Match::new(short).unwrap();
    let mut robots = 0;
    m.run(|f| {
        robots += f.detection.as_ref().unwrap().robots_blue.len();
        Ok::<(), ()>(())
    })
    .unwrap();
    assert!(
        robots > 150,
        "320x240 interlaced camera still finds the home robots ({robots})"
    );
}

#[test]
fn every_controller_plays_a_match() {
    for c in robosoc_motion::CONTROLLER_NAMES {
        let mut cfg = config(4, 5.0);
        cfg.controller = c.to_string();
        let mut m = Match::new(cfg).unwrap();
        m.run(|_| Ok::<(), ()>(())).unwrap();
        assert_eq!(m.summary().frames, 300, "{c}");
    }
}

#[test]
fn stbc_team_plays_with_camera_vision_and_logs_state_paths() {
    let mut cfg = config(3, 10.0);
    cfg.teams[0].strategy = "stbc".into();
    cfg.vision.kind = VisionKind::Camera;
    let mut m = Match::new(cfg).unwrap();
    let mut keeper_states = std::collections::BTreeSet::new();
    let mut field_paths = 0;
    m.run(|f| {
        for c in f.commands.iter().filter(|c| c.team == 1) {
            assert!(c.state_path.starts_with("Stbc/"), "{}", c.state_path);
            if c.id == 0 {
                keeper_states.insert(c.state_path.clone());
            } else if c.state_path.starts_with("Stbc/Roles/") {
                field_paths += 1;
            }
        }
        Ok::<(), ()>(())
    })
    .unwrap();
    assert_eq!(m.summary().frames, 600);
    assert!(
        keeper_states.iter().all(|p| p.starts_with("Stbc/Goalie/")),
        "{keeper_states:?}"
    );
    assert!(field_paths > 1000, "{field_paths}");
}

#[test]
fn robots_drive_themselves_to_set_pieces_with_auto_placement() {
    let mut cfg = config(3, 60.0);
    cfg.teams[0].strategy = "stbc".into();
    cfg.referee.placement = robosoc_sim::PlacementMode::Robots;
    let mut m = Match::new(cfg).unwrap();
    let (mut placing, mut placements, mut set_pieces, mut placed_frames) = (false, 0, 0, 0);
    let mut mark = None;
    m.run(|f| {
        for e in &f.events {
            match e.kind.as_str() {
                "kick_off" | "free_ball" => {
                    set_pieces += 1;
                    placing = true;
                    mark = Some((e.x, e.y)); // (0, 0) for a kick-off
                }
                "placement_done" => {
                    placements += 1;
                    placing = false;
                }
                _ => {}
            }
        }
        if placing && !f.events.iter().any(|e| e.kind != "placement_done") {
            placed_frames += 1;
            // Every robot is driven by the placement machine and the ball is held on its mark.
            assert!(
                f.commands
                    .iter()
                    .all(|c| c.state_path.starts_with("Referee/AutoPlacement")),
                "frame {}: {:?}",
                f.frame_number,
                f.commands
            );
            let b = f.truth_ball.as_ref().unwrap();
            let (mx, my) = mark.unwrap();
            assert!(
                (b.x - mx).hypot(b.y - my) < 1e-6,
                "ball moved during placement"
            );
        }
        Ok::<(), ()>(())
    })
    .unwrap();
    assert!(
        set_pieces >= 1 && placements >= set_pieces - 1,
        "{set_pieces} {placements}"
    );
    assert!(placed_frames > 30, "{placed_frames}");
}

#[test]
fn parameter_sets_load_from_toml_and_change_while_the_match_runs() {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../examples/stbc-params.toml"
    ))
    .unwrap();
    let mut cfg = config(5, 4.0);
    cfg.teams[0].strategy = "stbc".into();
    cfg.teams[0].params = Some(robosoc_play::StbcParams::from_toml(&text).unwrap());
    let mut m = Match::new(cfg).unwrap();
    assert!(m
        .team_params(robosoc_geom::Side::Home)
        .contains("thesis-gui-defaults"));
    for _ in 0..60 {
        m.step();
    }
    // A bad set is refused and the old one stays; a good one applies at once.
    assert!(m
        .set_team_params(robosoc_geom::Side::Home, "[roles]\ndd_line_cm = 99\n")
        .unwrap_err()
        .to_string()
        .contains("DD line"));
    assert!(m
        .team_params(robosoc_geom::Side::Home)
        .contains("thesis-gui-defaults"));
    m.set_team_params(
        robosoc_geom::Side::Home,
        "name = \"attacking\"\n[roles]\nattack_line_pct = 45\n[goalie]\nmode = \"aggressive\"\n",
    )
    .unwrap();
    let now = m.team_params(robosoc_geom::Side::Home);
    assert!(
        now.contains("attacking") && now.contains("aggressive"),
        "{now}"
    );
    while !m.finished() {
        m.step();
    }
    // The match configuration (what a new log would record) holds the set in force.
    assert_eq!(
        m.config().teams[0].params.as_ref().unwrap().name,
        "attacking".to_string()
    );
    // Teams without tunables refuse a set.
    assert!(m
        .set_team_params(robosoc_geom::Side::Away, "name = \"x\"\n")
        .unwrap_err()
        .to_string()
        .contains("no tunable parameters"));
}

#[test]
fn stbc_whole_match_invariants_one_kicker_and_keeper_in_its_area() {
    let mut total_cleared = 0;
    // The thesis's team and ours; ours lets the nearest robot join a kicker at a ball that has
    // stayed slow (Unstick), which is the one exception to one kicker.
    for (seed, team) in [(1, "stbc"), (2, "stbc"), (1, "stbc-thesis")] {
        let mut cfg = config(seed, 120.0);
        cfg.teams[0].strategy = team.into();
        let field = cfg.field_geometry().unwrap();
        let size = cfg.physics.robot.size;
        let mut m = Match::new(cfg).unwrap();
        let (mut two_kickers, mut outside, mut frames, mut cleared) = (0, 0, 0, 0);
        let mut was_in_area = true;
        let mut placed = false;
        m.run(|f| {
            frames += 1;
            let home: Vec<_> = f.commands.iter().filter(|c| c.team == 1).collect();
            let kickers = home
                .iter()
                .filter(|c| c.state_path.contains("/CShoot") && !c.state_path.contains("/Unstick"))
                .count();
            if kickers > 1 {
                two_kickers += 1;
            }
            let keeper = home.iter().find(|c| c.id == 0).unwrap();
            let truth = f
                .truth_robots
                .iter()
                .find(|r| r.team == 1 && r.id == 0)
                .unwrap();
            // Home defends -x in the first half (the test stays in it).
            let in_area = truth.x <= -field.half_length() + field.goal_area_depth + size / 2.0
                && truth.y.abs() <= field.goal_area_width / 2.0 + size / 2.0;
            // Leaving the area is allowed only in Clear Ball; coming back after a clearance
            // (in any state) is not a violation.
            if keeper.state_path.contains("Clear") {
                cleared += 1;
            } else if was_in_area && !in_area && !placed && f.events.is_empty() {
                // Pushed out by a robot in contact is not the keeper's decision.
                let pushed = f.truth_robots.iter().any(|r| {
                    !(r.team == 1 && r.id == 0) && (r.x - truth.x).hypot(r.y - truth.y) < size * 1.5
                });
                if !pushed {
                    outside += 1;
                }
            }
            was_in_area = in_area;
            // A referee's placement (its events' frame and the next) moves robots by hand.
            placed = !f.events.is_empty();
            Ok::<(), ()>(())
        })
        .unwrap();
        assert_eq!(frames, 7200);
        assert_eq!(
            two_kickers, 0,
            "{team} seed {seed}: frames with two robots in CShoot"
        );
        assert_eq!(
            outside, 0,
            "{team} seed {seed}: the keeper left its area outside Clear Ball"
        );
        total_cleared += cleared;
    }
    assert!(total_cleared > 0, "the keeper never cleared");
}

/// The end of a `robots` placement resets every strategy; the match loop tells the set piece
/// again before play resumes, so stbc's first action after its kick-off still runs (it did
/// not: the reset forgot the kick-off, and a penalty's aim, in the placement's last frame).
#[test]
fn the_first_action_after_a_robots_placement_knows_its_set_piece() {
    for placement in [
        robosoc_sim::PlacementMode::Teleport,
        robosoc_sim::PlacementMode::Robots,
    ] {
        let mut cfg = config(2, 20.0);
        let plan = robosoc_play::StbcParams::from_toml("[plays]\nset_pieces = true\n").unwrap();
        for t in &mut cfg.teams {
            t.strategy = "stbc".into();
            t.params = Some(plan.clone());
        }
        cfg.referee.placement = placement;
        let mut m = Match::new(cfg).unwrap();
        let mut strikes = 0;
        m.run(|f| {
            strikes += f
                .commands
                .iter()
                .filter(|c| c.state_path == "Stbc/SetPiece/KickOff/Strike")
                .count();
            Ok::<(), ()>(())
        })
        .unwrap();
        assert!(strikes > 0, "{placement:?}: no kick-off first action");
    }
}

#[test]
fn an_overridden_robot_follows_its_outside_commands_and_is_logged_as_external() {
    use robosoc_geom::{RobotId, Side, WheelSpeeds};
    let mut m = Match::new(config(3, 5.0)).unwrap();
    let id = RobotId::new(Side::Home, 1);
    let spin = WheelSpeeds::new(-0.4, 0.4);
    m.set_override(id, Some(spin));
    let mut turned = 0.0;
    for _ in 0..60 {
        let f = m.step();
        let c = f
            .commands
            .iter()
            .find(|c| c.team == robosoc_log::record::team(Side::Home) && c.id == 1)
            .unwrap();
        assert_eq!(c.state_path, robosoc_runtime::match_loop::EXTERNAL);
        assert_eq!((c.wheel_left, c.wheel_right), (-0.4, 0.4));
        turned += m.simulator().robot_state(id).unwrap().omega.abs() / 60.0;
    }
    // Opposite wheels turn it on the spot: it has turned, not wandered off.
    assert!(turned > 1.0, "turned {turned} rad");
    m.set_override(id, None);
    let f = m.step();
    let c = f
        .commands
        .iter()
        .find(|c| c.id == 1 && c.team == robosoc_log::record::team(Side::Home))
        .unwrap();
    assert_ne!(c.state_path, robosoc_runtime::match_loop::EXTERNAL);
}
