//! VSSReferee's rules, one test each, on hand-made worlds (VSSSLeague/VSSReferee's
//! constants: stuck at <= 0.1 m/s for 5 s, area fouls after 3 s, near ball 0.1125 m).

use robosoc_geom::{
    BallState, Direction, FieldPreset, Pose, RobotId, RobotState, Side, Vec2, WorldState,
};
use robosoc_sim::{Call, RefereeConfig, Rules};

const DT: f64 = 0.016;
const BALL_R: f64 = 0.0215;

fn robot(side: Side, n: u8, x: f64, y: f64) -> RobotState {
    RobotState {
        id: RobotId::new(side, n),
        pose: Pose::new(x, y, 0.0),
        vel: Vec2::ZERO,
        omega: 0.0,
    }
}

/// Home in its own half (attacking +x) far from everything, away likewise, unless given.
fn world(ball: Vec2, ball_vel: Vec2, robots: Vec<RobotState>) -> WorldState {
    WorldState {
        frame: 0,
        time: 0.0,
        robots,
        ball: BallState {
            pos: ball,
            vel: ball_vel,
        },
    }
}

/// Runs the rules for `seconds` of game time on a fixed world; the first call and its time.
fn run(cfg: &RefereeConfig, w: &WorldState, seconds: f64) -> Option<(Call, f64)> {
    let field = FieldPreset::Vsss3v3.geometry();
    let mut rules = Rules::new(&cfg.rule_params());
    rules.reset(0.0, w.ball.pos);
    let steps = (seconds / DT).round() as usize;
    for k in 1..=steps {
        let t = k as f64 * DT;
        if let Some(c) = rules.check(t, w, &field, BALL_R, Direction::PositiveX) {
            return Some((c, t));
        }
    }
    None
}

fn far_robots() -> Vec<RobotState> {
    vec![
        robot(Side::Home, 0, -0.3, -0.5),
        robot(Side::Away, 0, 0.3, -0.5),
    ]
}

#[test]
fn a_slow_ball_outside_the_areas_is_a_free_ball_on_its_quadrant_after_five_seconds() {
    let w = world(Vec2::new(0.2, -0.3), Vec2::new(0.1, 0.0), far_robots());
    let (call, t) = run(&RefereeConfig::default(), &w, 10.0).expect("a call");
    assert_eq!(
        call,
        Call::FreeBall {
            mark: Vec2::new(0.375, -0.40)
        }
    );
    assert!((t - 5.0 - DT).abs() < 1.5 * DT, "{t}");
    // x = 0 belongs to the left half in VSSReferee's quadrants.
    let w = world(Vec2::new(0.0, 0.3), Vec2::ZERO, far_robots());
    let (call, _) = run(&RefereeConfig::default(), &w, 10.0).unwrap();
    assert_eq!(
        call,
        Call::FreeBall {
            mark: Vec2::new(-0.375, 0.40)
        }
    );
}

#[test]
fn a_ball_faster_than_the_stuck_speed_is_never_stuck() {
    let w = world(Vec2::new(0.2, -0.3), Vec2::new(0.0, 0.11), far_robots());
    assert_eq!(run(&RefereeConfig::default(), &w, 20.0), None);
}

#[test]
fn a_ball_stuck_in_a_goal_area_is_a_penalty_against_its_team() {
    // Home defends -x: the ball stuck in its area, only a home robot near.
    let robots = vec![
        robot(Side::Home, 0, -0.70, 0.05),
        robot(Side::Away, 1, 0.3, 0.0),
    ];
    let w = world(Vec2::new(-0.68, 0.1), Vec2::ZERO, robots);
    let (call, t) = run(&RefereeConfig::default(), &w, 10.0).unwrap();
    assert_eq!(call, Call::Penalty { kicker: Side::Away });
    assert!((t - 5.0).abs() < 2.0 * DT);
}

#[test]
fn a_ball_stuck_in_a_goal_area_between_both_teams_is_a_free_ball() {
    let robots = vec![
        robot(Side::Home, 0, -0.70, 0.05),
        robot(Side::Away, 1, -0.62, 0.12),
    ];
    let w = world(Vec2::new(-0.68, 0.1), Vec2::ZERO, robots);
    let (call, _) = run(&RefereeConfig::default(), &w, 10.0).unwrap();
    assert_eq!(
        call,
        Call::FreeBall {
            mark: Vec2::new(-0.375, 0.40)
        }
    );
}

#[test]
fn two_defenders_in_their_area_with_the_ball_for_three_seconds_is_a_penalty() {
    let robots = vec![
        robot(Side::Home, 0, -0.70, 0.0),
        robot(Side::Home, 1, -0.65, 0.2),
        robot(Side::Away, 1, 0.3, 0.0),
    ];
    // The ball keeps moving (not stuck) inside home's area.
    let w = world(Vec2::new(-0.66, -0.1), Vec2::new(0.0, 0.3), robots);
    let (call, t) = run(&RefereeConfig::default(), &w, 10.0).unwrap();
    assert_eq!(call, Call::Penalty { kicker: Side::Away });
    assert!((t - 3.0).abs() < 2.0 * DT, "{t}");
    // One defender alone is allowed.
    let w1 = world(
        Vec2::new(-0.66, -0.1),
        Vec2::new(0.0, 0.3),
        vec![
            robot(Side::Home, 0, -0.70, 0.0),
            robot(Side::Away, 1, 0.3, 0.0),
        ],
    );
    assert_eq!(run(&RefereeConfig::default(), &w1, 10.0), None);
}

#[test]
fn two_attackers_in_the_opponents_area_for_three_seconds_is_a_goal_kick() {
    // Away attacks -x: two away robots in home's area with the ball.
    let robots = vec![
        robot(Side::Home, 0, -0.72, -0.25),
        robot(Side::Away, 1, -0.66, 0.1),
        robot(Side::Away, 2, -0.64, -0.1),
    ];
    let w = world(Vec2::new(-0.68, 0.0), Vec2::new(0.0, 0.3), robots);
    let (call, t) = run(&RefereeConfig::default(), &w, 10.0).unwrap();
    assert_eq!(call, Call::GoalKick { kicker: Side::Home });
    assert!((t - 3.0).abs() < 2.0 * DT);
}

#[test]
fn a_goal_is_the_whole_ball_past_the_line_between_the_posts() {
    let w = world(
        Vec2::new(0.75 + BALL_R + 0.001, 0.1),
        Vec2::new(0.5, 0.0),
        far_robots(),
    );
    let (call, _) = run(&RefereeConfig::default(), &w, 0.1).unwrap();
    assert_eq!(call, Call::Goal { scorer: Side::Home });
    let w = world(
        Vec2::new(0.75 + BALL_R - 0.001, 0.1),
        Vec2::new(0.5, 0.0),
        far_robots(),
    );
    assert_eq!(run(&RefereeConfig::default(), &w, 0.1), None);
}

#[test]
fn the_thesis_rules_have_no_area_fouls() {
    let robots = vec![
        robot(Side::Home, 0, -0.70, 0.0),
        robot(Side::Home, 1, -0.65, 0.2),
    ];
    let w = world(Vec2::new(-0.66, -0.1), Vec2::ZERO, robots);
    let (call, t) = run(&RefereeConfig::thesis(), &w, 20.0).unwrap();
    assert!(matches!(call, Call::FreeBall { .. }));
    assert!((t - 10.0).abs() < 2.0 * DT);
}

/// The stuck-ball timer restarts when a slow ball crosses into a goal area (VSSReferee's
/// checker does), so a ball crept along the end wall into the area is slow for longer than 5 s
/// before its call; `stuck_for` is the timer itself, never past the 5 s.
#[test]
fn a_slow_ball_entering_a_goal_area_restarts_the_stuck_timer() {
    let field = FieldPreset::Vsss3v3.geometry();
    let cfg = RefereeConfig::default();
    let mut rules = Rules::new(&cfg.rule_params());
    rules.reset(0.0, Vec2::new(-0.729, -0.45));
    // 3.5 cm/s up the end wall: outside the area (|y| ≥ 0.35) for 2.9 s, then inside.
    let v = Vec2::new(0.0, 0.035);
    let mut call = None;
    let mut longest: f64 = 0.0;
    for k in 1..=1000 {
        let t = k as f64 * DT;
        let w = world(Vec2::new(-0.729, -0.45 + 0.035 * t), v, far_robots());
        call = rules.check(t, &w, &field, BALL_R, Direction::PositiveX);
        longest = longest.max(rules.stuck_for(t));
        if let Some(c) = call {
            call = Some(c);
            // Slow for ~7.9 s in all, the call 5 s after the area was entered.
            assert!((t - 7.86).abs() < 0.1, "called at {t}");
            break;
        }
    }
    assert_eq!(call, Some(Call::Penalty { kicker: Side::Away }));
    assert!(longest <= cfg.stuck_time + DT, "{longest}");
}
