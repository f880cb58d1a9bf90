//! The built-in referee: goals, kick-offs, halves, free ball and penalties.

use robosoc_geom::{Direction, FieldPreset, RobotId, Side, Vec2, FRAME_DT};
use robosoc_geom::{Pose, WheelSpeeds};
use robosoc_sim::{GoalCredit, PhysicsParams, Referee, RefereeConfig, RefereeEventKind, Simulator};

fn setup(cfg: RefereeConfig) -> (Simulator, Referee) {
    let ids: Vec<_> = [Side::Home, Side::Away]
        .iter()
        .flat_map(|&s| (0..3).map(move |n| RobotId::new(s, n)))
        .collect();
    let mut sim = Simulator::new(
        FieldPreset::Vsss3v3.geometry(),
        PhysicsParams::default(),
        &ids,
    );
    let mut r = Referee::new(cfg);
    let ev = r.start(&mut sim);
    assert!(matches!(
        ev[0].kind,
        RefereeEventKind::HalfStart {
            half: 1,
            home_attack: Direction::PositiveX
        }
    ));
    assert!(matches!(
        ev[1].kind,
        RefereeEventKind::KickOff { side: Side::Home }
    ));
    (sim, r)
}

#[test]
fn kickoff_places_everyone_in_their_own_half() {
    let (sim, _) = setup(RefereeConfig::default());
    let s = sim.state();
    assert_eq!(s.ball.pos, Vec2::ZERO);
    for r in &s.robots {
        match r.id.side {
            Side::Home => assert!(r.pose.x < 0.0, "{:?}", r),
            Side::Away => assert!(r.pose.x > 0.0, "{:?}", r),
        }
        if r.id.side == Side::Away {
            assert!(
                r.pose.position().norm() > 0.2,
                "defenders wait outside the centre circle"
            );
        }
    }
}

#[test]
fn goal_counts_and_restarts_with_the_other_team() {
    let (mut sim, mut r) = setup(RefereeConfig::default());
    sim.place_ball(Vec2::new(0.70, 0.05), Vec2::new(1.0, 0.0));
    let mut goal = None;
    for _ in 0..60 {
        sim.step();
        let ev = r.update(&mut sim);
        if let Some(e) = ev
            .iter()
            .find(|e| matches!(e.kind, RefereeEventKind::Goal { .. }))
        {
            goal = Some((*e, ev.clone()));
            break;
        }
    }
    let (e, all) = goal.expect("the ball went in");
    assert!(matches!(
        e.kind,
        RefereeEventKind::Goal {
            scorer: Side::Home,
            ..
        }
    ));
    assert_eq!((r.score().home, r.score().away), (1, 0));
    assert!(e.time > 0.0 && e.frame > 0);
    assert!(all
        .iter()
        .any(|e| matches!(e.kind, RefereeEventKind::KickOff { side: Side::Away })));
    assert_eq!(sim.ball_state().pos, Vec2::ZERO);
    // A shot wide of the posts is not a goal.
    sim.place_ball(Vec2::new(0.70, 0.35), Vec2::new(1.0, 0.0));
    for _ in 0..60 {
        sim.step();
        assert!(r
            .update(&mut sim)
            .iter()
            .all(|e| !matches!(e.kind, RefereeEventKind::Goal { .. })));
    }
}

#[test]
fn halves_end_swap_sides_and_finish() {
    let (mut sim, mut r) = setup(RefereeConfig {
        half_duration: 2.0,
        ..Default::default()
    });
    let mut kinds = Vec::new();
    for _ in 0..300 {
        sim.step();
        for e in r.update(&mut sim) {
            kinds.push((e.frame, e.kind));
        }
        if r.finished() {
            break;
        }
    }
    assert!(r.finished());
    assert!(kinds.contains(&(120, RefereeEventKind::HalfEnd { half: 1 })));
    assert!(kinds.contains(&(
        120,
        RefereeEventKind::HalfStart {
            half: 2,
            home_attack: Direction::NegativeX
        }
    )));
    assert!(kinds.contains(&(120, RefereeEventKind::KickOff { side: Side::Away })));
    assert!(kinds.contains(&(240, RefereeEventKind::FullTime)));
    assert_eq!(r.attack_direction(Side::Home), Direction::NegativeX);
    // A goal into the +x goal now counts for the away team.
    let (mut sim2, mut r2) = setup(RefereeConfig {
        half_duration: 1.0,
        ..Default::default()
    });
    for _ in 0..61 {
        sim2.step();
        r2.update(&mut sim2);
    }
    sim2.place_ball(Vec2::new(0.74, 0.0), Vec2::new(1.0, 0.0));
    let mut scored = false;
    for _ in 0..30 {
        sim2.step();
        scored |= r2.update(&mut sim2).iter().any(|e| {
            matches!(
                e.kind,
                RefereeEventKind::Goal {
                    scorer: Side::Away,
                    ..
                }
            )
        });
    }
    assert!(scored);
}

#[test]
fn thesis_rules_stuck_ball_becomes_a_free_ball_after_ten_seconds() {
    let (mut sim, mut r) = setup(RefereeConfig::thesis());
    sim.place_ball(Vec2::new(0.5, 0.3), Vec2::ZERO);
    let mut at = None;
    for _ in 0..700 {
        sim.step();
        if let Some(e) = r
            .update(&mut sim)
            .into_iter()
            .find(|e| matches!(e.kind, RefereeEventKind::FreeBall { .. }))
        {
            at = Some(e);
            break;
        }
    }
    let e = at.expect("free ball");
    assert!(
        (e.time - (10.0 + 1.0 * FRAME_DT)).abs() < 2.0 * FRAME_DT,
        "after {} s",
        e.time
    );
    let RefereeEventKind::FreeBall { mark } = e.kind else {
        unreachable!()
    };
    assert_eq!(mark, Vec2::new(0.375, 0.40));
    assert!(sim.ball_state().pos.distance(mark) < 1e-6);
    // One robot of each team 20 cm away on its own side, facing the ball.
    let s = sim.state();
    let home_taker = s.robots.iter().find(|r| {
        r.id.side == Side::Home && (r.pose.position() - Vec2::new(0.175, 0.40)).norm() < 1e-6
    });
    let away_taker = s.robots.iter().find(|r| {
        r.id.side == Side::Away && (r.pose.position() - Vec2::new(0.575, 0.40)).norm() < 1e-6
    });
    assert!(home_taker.is_some() && away_taker.is_some());
}

#[test]
fn penalty_placement() {
    let (mut sim, mut r) = setup(RefereeConfig::default());
    let e = r.award_penalty(&mut sim, Side::Away);
    assert!(matches!(
        e.kind,
        RefereeEventKind::Penalty { kicker: Side::Away }
    ));
    let s = sim.state();
    // Away attacks -x in the first half: the mark is in front of the home goal.
    assert!((s.ball.pos.x + 0.375).abs() < 1e-6 && s.ball.pos.y.abs() < 1e-9);
    let keeper = s.robot(RobotId::new(Side::Home, 0)).unwrap();
    assert!(keeper.pose.x < -0.7);
    let kicker = s.robot(RobotId::new(Side::Away, 1)).unwrap();
    assert!(kicker.pose.x > s.ball.pos.x && kicker.pose.x < s.ball.pos.x + 0.08);
}

#[test]
fn vssref_rules_free_ball_after_five_slow_seconds_and_the_clock_stops_while_stopped() {
    let (mut sim, mut r) = setup(RefereeConfig::default());
    sim.place_ball(Vec2::new(-0.5, 0.3), Vec2::ZERO);
    // A stop window from outside (teams placing robots): 10 s of simulated time pass, the
    // clock stands still and nothing is called.
    r.set_stopped(true, &sim);
    for _ in 0..600 {
        sim.step();
        assert!(r.update(&mut sim).is_empty());
    }
    assert_eq!(r.game_time(), 0.0);
    r.set_stopped(false, &sim);
    let mut at = None;
    for _ in 0..400 {
        sim.step();
        if let Some(e) = r
            .update(&mut sim)
            .into_iter()
            .find(|e| matches!(e.kind, RefereeEventKind::FreeBall { .. }))
        {
            at = Some((e, r.game_time()));
            break;
        }
    }
    let (e, clock) = at.expect("free ball");
    assert!(
        (clock - 5.0).abs() < 2.0 * FRAME_DT,
        "after {clock} s of game time"
    );
    // VSSReferee's quadrants: x <= 0, y > 0 is quadrant 2.
    assert!(
        matches!(e.kind, RefereeEventKind::FreeBall { mark } if mark == Vec2::new(-0.375, 0.40))
    );
}

#[test]
fn goal_kick_placement_keeps_the_teams_apart() {
    let (mut sim, mut r) = setup(RefereeConfig::default());
    let e = r.goal_kick(&mut sim, Side::Home);
    assert!(matches!(
        e.kind,
        RefereeEventKind::GoalKick { kicker: Side::Home }
    ));
    let s = sim.state();
    // Home defends -x: the ball on the front line of its goal area, beside its corner as
    // VSSReferee places it (y = ±(0.375 − r)), on the side the ball was on (the centre: +y).
    assert!((s.ball.pos.x + 0.60).abs() < 1e-6, "{:?}", s.ball.pos);
    let r_ball = sim.params().ball.radius;
    assert!(
        (s.ball.pos.y - (0.375 - r_ball)).abs() < 1e-6,
        "{:?}",
        s.ball.pos
    );
    for (i, a) in s.robots.iter().enumerate() {
        for b in &s.robots[i + 1..] {
            let d = a.pose.position().distance(b.pose.position());
            assert!(d > 0.0825, "{:?} and {:?} {d:.3} m apart", a.id, b.id);
        }
        assert!(a.pose.position().distance(s.ball.pos) > 0.0375 + 0.0215);
    }
}

/// VSSReferee's goal-kick spot follows the ball's side, for either kicker; the thesis's rules
/// keep the middle of the area's front line.
#[test]
fn goal_kick_ball_goes_beside_the_area_corner_on_the_balls_side() {
    let (mut sim, mut r) = setup(RefereeConfig::default());
    sim.place_ball(Vec2::new(0.6, -0.2), Vec2::ZERO);
    r.goal_kick(&mut sim, Side::Away);
    // Away defends +x; the ball was in the lower half (y < 0).
    let b = sim.state().ball.pos;
    let r_ball = sim.params().ball.radius;
    assert!(
        (b.x - 0.60).abs() < 1e-6 && (b.y + 0.375 - r_ball).abs() < 1e-6,
        "{b:?}"
    );
    let (mut sim, mut r) = setup(RefereeConfig::thesis());
    sim.place_ball(Vec2::new(0.6, -0.2), Vec2::ZERO);
    r.goal_kick(&mut sim, Side::Away);
    let b = sim.state().ball.pos;
    assert!((b.x - 0.60).abs() < 1e-6 && b.y.abs() < 1e-9, "{b:?}");
}

/// The match clock rounds before it splits minutes from seconds: a game clock summed from
/// 16 ms steps reaches 59.999999… s at the end of a 60 s half, which once printed "00:60.00".
#[test]
fn the_clock_reads_a_minute_as_one_minute() {
    let t: f64 = (0..3750).map(|_| 0.016).sum();
    assert!(t < 60.0, "the sum falls short of 60 s: {t}");
    assert_eq!(robosoc_sim::clock(t), "01:00.00");
    assert_eq!(robosoc_sim::clock(119.999_999_9), "02:00.00");
    assert_eq!(robosoc_sim::clock(37.45), "00:37.45");
    assert_eq!(robosoc_sim::clock(0.0), "00:00.00");
    assert_eq!(robosoc_sim::clock(3599.994), "59:59.99");
}

/// Puts every robot out of the way along the −x end wall, then `setup` places the ball and the
/// robots that take part; plays until a goal (or 3 s) and returns its credit.
fn credit_of(
    place: impl Fn(&mut Simulator),
    drive: &[(RobotId, WheelSpeeds)],
    drive_frames: usize,
) -> Option<(Side, GoalCredit)> {
    let (mut sim, mut r) = setup(RefereeConfig::default());
    for (i, id) in sim.robot_ids().into_iter().enumerate() {
        sim.place_robot(id, Pose::new(-0.70, -0.55 + 0.2 * i as f64, 0.0));
    }
    place(&mut sim);
    for frame in 0..180 {
        for &(id, w) in drive {
            sim.set_command(
                id,
                if frame < drive_frames {
                    w
                } else {
                    WheelSpeeds::STOP
                },
            );
        }
        sim.step();
        for e in r.update(&mut sim) {
            if let RefereeEventKind::Goal { scorer, credit } = e.kind {
                return Some((scorer, credit));
            }
        }
    }
    None
}

#[test]
fn a_pushed_ball_is_credited_to_the_robot_that_pushed_it() {
    let home1 = RobotId::new(Side::Home, 1);
    let got = credit_of(
        |sim| {
            sim.place_ball(Vec2::new(0.45, 0.0), Vec2::ZERO);
            sim.place_robot(home1, Pose::new(0.40, 0.0, 0.0));
        },
        &[(home1, WheelSpeeds::new(1.0, 1.0))],
        180,
    );
    assert_eq!(got, Some((Side::Home, GoalCredit::Shot { by: home1 })));
}

#[test]
fn a_defender_pushing_into_its_own_goal_is_an_own_goal() {
    // In the first half the away team defends the +x goal.
    let away2 = RobotId::new(Side::Away, 2);
    let got = credit_of(
        |sim| {
            sim.place_ball(Vec2::new(0.45, 0.0), Vec2::ZERO);
            sim.place_robot(away2, Pose::new(0.40, 0.0, 0.0));
        },
        &[(away2, WheelSpeeds::new(1.0, 1.0))],
        180,
    );
    assert_eq!(got, Some((Side::Home, GoalCredit::OwnGoal { by: away2 })));
}

#[test]
fn a_shot_grazing_a_defender_is_a_deflection_and_a_placed_roll_untouched() {
    let home1 = RobotId::new(Side::Home, 1);
    let away0 = RobotId::new(Side::Away, 0);
    let got = credit_of(
        |sim| {
            sim.place_ball(Vec2::new(0.45, 0.0), Vec2::ZERO);
            sim.place_robot(home1, Pose::new(0.40, 0.0, 0.0));
            // Beside the ball's path with a millimetre to spare: a touch, not a bounce.
            sim.place_robot(away0, Pose::new(0.62, 0.0375 + 0.0214 + 0.001, 0.0));
        },
        // A kick: the robot stops a third of a second after it hits the ball.
        &[(home1, WheelSpeeds::new(1.5, 1.5))],
        20,
    );
    assert_eq!(
        got,
        Some((Side::Home, GoalCredit::Deflection { off: away0 }))
    );
    let got = credit_of(
        |sim| sim.place_ball(Vec2::new(0.60, 0.0), Vec2::new(1.0, 0.0)),
        &[],
        0,
    );
    assert_eq!(got, Some((Side::Home, GoalCredit::Untouched)));
}

#[test]
fn the_clock_counts_a_stuck_spell_that_ends_in_a_free_ball() {
    let (mut sim, mut r) = setup(RefereeConfig::default());
    sim.place_ball(Vec2::new(0.30, 0.30), Vec2::ZERO);
    let mut free = 0;
    for _ in 0..(6.0 / FRAME_DT) as usize {
        sim.step();
        free += r
            .update(&mut sim)
            .iter()
            .filter(|e| matches!(e.kind, RefereeEventKind::FreeBall { .. }))
            .count();
    }
    let c = r.clock_stats();
    assert_eq!((free, c.stuck_calls), (1, 1));
    assert!((c.stuck_s - 5.0).abs() < 2.0 * FRAME_DT, "{c:?}");
    assert!(c.slow_s >= c.stuck_s && c.slow_s <= c.play_s, "{c:?}");
    assert!((c.play_s - 6.0).abs() < 2.0 * FRAME_DT, "{c:?}");
}

/// A team's own set-piece plan: the referee places that team by it, the other by the league's
/// table (here a plan that puts the away keeper 10 cm off its goal line).
#[test]
fn each_team_is_placed_by_its_own_plan() {
    use robosoc_geom::FieldGeometry;
    use robosoc_types::setpiece::{self, Placer, SetPiece, Sizes};
    #[derive(Debug)]
    struct KeeperOut;
    impl Placer for KeeperOut {
        fn poses(
            &self,
            piece: SetPiece,
            ours: bool,
            numbers: &[u8],
            field: &FieldGeometry,
            s: Sizes,
        ) -> Vec<(u8, Pose)> {
            let mut p = setpiece::poses(piece, ours, numbers, field, s);
            p[0].1.x += 0.10;
            p
        }
    }
    let (mut sim, mut r) = setup(RefereeConfig::default());
    let keeper_x = |sim: &Simulator, side| sim.robot_state(RobotId::new(side, 0)).unwrap().pose.x;
    let (home0, away0) = (keeper_x(&sim, Side::Home), keeper_x(&sim, Side::Away));
    r.set_placer(Side::Away, std::sync::Arc::new(KeeperOut));
    r.kick_off(&mut sim, Side::Home);
    // Away defends +x in the first half: 10 cm off its line is 10 cm towards -x.
    let a1 = keeper_x(&sim, Side::Away);
    assert!((a1 - (away0 - 0.10)).abs() < 1e-6, "{away0} {a1}");
    assert!((keeper_x(&sim, Side::Home) - home0).abs() < 1e-6);
}
