//! The state-based shoot action CShoot [§4.5, Fig 4.10, Table 4.6] and the goalkeeper's Clear
//! Ball sub-machine [Fig 4.3, Table 4.4], on the [`crate::stbc`] engine, with the spec's
//! proposed predicates (`behaviour.md` §3.2, §7). Thesis frame: cm and degrees.

use crate::stbc::{Arc, StateDef, StateMachine};
use crate::zones::ball_target_angle;

/// The quantities CShoot decides on.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShootCtx {
    /// Robot-to-ball distance d (cm).
    pub d: f64,
    /// Ball-to-target angle β (degrees; 0 = exactly behind the ball).
    pub beta: f64,
    /// Angle between the robot's axis (either end) and robot→ball (degrees, 0–90).
    pub epsilon: f64,
    /// Signed clearance of the behind position inside the playable rectangle (cm).
    pub m_p: f64,
    /// The ball centre's distance from the nearest wall (cm).
    pub wall_gap: f64,
    /// Wall play's thresholds when it is on (robosoc's addition; off in the thesis).
    pub wall_play: Option<WallPlay>,
}

/// When CShoot spins a wall ball free (cm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallPlay {
    /// A ball whose centre is this close to a wall is a wall ball.
    pub margin: f64,
    /// The robot spins when its centre is this close to the ball's.
    pub reach: f64,
}

/// CShoot states: S1 go behind, S2 shoot, S3 side position, S4 dribble along the wall, and
/// robosoc's S5 spin a wall ball free.
pub mod state {
    /// Initialise.
    pub const S0: usize = 0;
    /// Go to the behind position.
    pub const GO_BEHIND: usize = 1;
    /// Shoot (targeting law).
    pub const SHOOT: usize = 2;
    /// Go to the side position.
    pub const SIDE: usize = 3;
    /// Dribble along the wall.
    pub const DRIBBLE: usize = 4;
    /// Spin a wall ball free (wall play).
    pub const WALL_SPIN: usize = 5;
}
use state::*;

fn past_ball(c: &ShootCtx) -> bool {
    c.beta.abs() > 120.0
}
fn behind_outside(c: &ShootCtx) -> bool {
    c.m_p < 0.0
}
fn behind_and_oriented(c: &ShootCtx) -> bool {
    c.beta.abs() <= 30.0 && c.epsilon <= 30.0
}
fn wall_ball_in_reach(c: &ShootCtx) -> bool {
    c.wall_play
        .is_some_and(|w| c.wall_gap <= w.margin && c.d <= w.reach)
}
/// Behavioural hysteresis: the spin stops 3 cm off the wall or 4 cm out of reach.
fn wall_ball_gone(c: &ShootCtx) -> bool {
    c.wall_play
        .is_none_or(|w| c.wall_gap > w.margin + 3.0 || c.d > w.reach + 4.0)
}

/// The CShoot machine of Table 4.6 with the spec's priorities.
pub fn machine() -> StateMachine<ShootCtx> {
    StateMachine::new(
        "CShoot",
        vec![
            StateDef::init(vec![
                Arc::new("S0S5", WALL_SPIN, wall_ball_in_reach),
                Arc::new("S0S3", SIDE, past_ball),
                Arc::new("S0S4", DRIBBLE, behind_outside),
                Arc::new("S0S2", SHOOT, behind_and_oriented),
                Arc::new("S0S1", GO_BEHIND, |_| true),
            ]),
            StateDef::new(
                "GoBehind",
                |_| {},
                vec![
                    Arc::new("S1S5", WALL_SPIN, wall_ball_in_reach),
                    Arc::new("S1S3", SIDE, past_ball),
                    Arc::new("S1S4", DRIBBLE, behind_outside),
                    Arc::new("S1S2", SHOOT, behind_and_oriented),
                ],
            ),
            StateDef::new(
                "Shoot",
                |_| {},
                vec![
                    Arc::new("S2S5", WALL_SPIN, wall_ball_in_reach),
                    Arc::new("S2S3", SIDE, past_ball),
                    Arc::new("S2S4", DRIBBLE, behind_outside),
                    // Behavioural hysteresis: a shot is dropped only when both far and misaligned.
                    Arc::new("S2S1", GO_BEHIND, |c: &ShootCtx| {
                        c.d > 20.0 && c.beta.abs() > 50.0
                    }),
                ],
            ),
            StateDef::new(
                "SidePosition",
                |_| {},
                vec![
                    Arc::new("S3S5", WALL_SPIN, wall_ball_in_reach),
                    Arc::new("S3S1", GO_BEHIND, |c: &ShootCtx| {
                        c.d > 10.0 && c.beta.abs() <= 110.0
                    }),
                ],
            ),
            StateDef::new(
                "Dribble",
                |_| {},
                vec![
                    Arc::new("S4S5", WALL_SPIN, wall_ball_in_reach),
                    Arc::new("S4S3", SIDE, past_ball),
                    Arc::new("S4S1", GO_BEHIND, |c: &ShootCtx| c.m_p > 2.0),
                ],
            ),
            StateDef::new(
                "WallSpin",
                |_| {},
                vec![Arc::new("S5S1", GO_BEHIND, wall_ball_gone)],
            ),
        ],
    )
}

/// The behind position P = ball − 10 cm · û (û: unit vector ball → target).
pub fn behind_position(ball: (f64, f64), target: (f64, f64)) -> (f64, f64) {
    let (ux, uy) = (target.0 - ball.0, target.1 - ball.1);
    let n = ux.hypot(uy);
    if n == 0.0 {
        return ball;
    }
    (ball.0 - 10.0 * ux / n, ball.1 - 10.0 * uy / n)
}

/// The inputs of one cycle from the geometry: robot pose (heading in degrees), ball, target,
/// field size and robot width (cm).
pub fn shoot_inputs(
    robot: (f64, f64),
    heading_deg: f64,
    ball: (f64, f64),
    target: (f64, f64),
    field: (f64, f64),
    robot_width: f64,
) -> ShootCtx {
    let d = (ball.0 - robot.0).hypot(ball.1 - robot.1);
    let beta = ball_target_angle(robot, ball, target);
    let to_ball = (ball.1 - robot.1).atan2(ball.0 - robot.0).to_degrees();
    let e = (to_ball - heading_deg).rem_euclid(360.0);
    let e = if e > 180.0 { 360.0 - e } else { e };
    let epsilon = e.min(180.0 - e);
    let p = behind_position(ball, target);
    let h = robot_width / 2.0;
    let m_p = (p.0 - h)
        .min(field.0 - h - p.0)
        .min(p.1 - h)
        .min(field.1 - h - p.1);
    let wall_gap = ball
        .0
        .min(field.0 - ball.0)
        .min(ball.1)
        .min(field.1 - ball.1);
    ShootCtx {
        d,
        beta,
        epsilon,
        m_p,
        wall_gap,
        wall_play: None,
    }
}

/// Clear Ball: S1 kick (CShoot at the opponent goal), S2 go to the safe position.
pub mod clear_state {
    /// Initialise.
    pub const S0: usize = 0;
    /// Kick the ball.
    pub const KICK: usize = 1;
    /// Go to the safe position behind the ball.
    pub const SAFE: usize = 2;
}

/// The Clear Ball machine of Table 4.4. Its context is (dx, robot width) in cm, with
/// dx = ball.x − robot.x: behind the ball is dx > 0; the behavioural margin for kicking again is
/// half a robot plus 2 cm.
pub fn clear_ball() -> StateMachine<(f64, f64)> {
    StateMachine::new(
        "ClearBall",
        vec![
            StateDef::init(vec![
                Arc::new("S0S1", clear_state::KICK, |c: &(f64, f64)| c.0 > 0.0),
                Arc::new("S0S2", clear_state::SAFE, |c: &(f64, f64)| c.0 <= 0.0),
            ]),
            StateDef::new(
                "KickBall",
                |_| {},
                vec![Arc::new("S1S2", clear_state::SAFE, |c: &(f64, f64)| {
                    c.0 < -2.0
                })],
            ),
            StateDef::new(
                "SafePosition",
                |_| {},
                vec![Arc::new("S2S1", clear_state::KICK, |c: &(f64, f64)| {
                    c.0 > c.1 / 2.0 + 2.0
                })],
            ),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn next(from: usize, d: f64, beta: f64, epsilon: f64, m_p: f64) -> usize {
        let mut m = machine();
        m.set_state(from);
        m.step(&mut ShootCtx {
            d,
            beta,
            epsilon,
            m_p,
            wall_gap: 50.0,
            wall_play: None,
        });
        m.state()
    }

    /// Wall play (robosoc's S5): off, a wall ball changes nothing (the thesis's rows hold);
    /// on, a kicker within reach of a ball on a wall spins it from any state, and goes behind
    /// again once the ball is 3 cm further off the wall or 4 cm further away.
    #[test]
    fn wall_play_rows_w1_to_w4() {
        let w = Some(WallPlay {
            margin: 8.0,
            reach: 9.0,
        });
        let step = |from: usize, d: f64, gap: f64, wall_play: Option<WallPlay>| {
            let mut m = machine();
            m.set_state(from);
            m.step(&mut ShootCtx {
                d,
                beta: 60.0,
                epsilon: 10.0,
                m_p: -1.0,
                wall_gap: gap,
                wall_play,
            });
            m.state()
        };
        // W1: off — the thesis's K4a (dribble), whatever the wall.
        assert_eq!(step(S0, 8.0, 3.0, None), DRIBBLE, "W1");
        // W2: on — from every state, within reach of a wall ball.
        for from in [S0, GO_BEHIND, SHOOT, SIDE, DRIBBLE] {
            assert_eq!(step(from, 9.0, 8.0, w), WALL_SPIN, "W2 from {from}");
        }
        // W3: just out of reach or off the wall: CShoot as before.
        assert_eq!(step(S0, 9.1, 3.0, w), DRIBBLE, "W3a");
        assert_eq!(step(S0, 8.0, 8.1, w), DRIBBLE, "W3b");
        // W4: the spin holds within the hysteresis and ends beyond it.
        assert_eq!(step(WALL_SPIN, 13.0, 11.0, w), WALL_SPIN, "W4a");
        assert_eq!(step(WALL_SPIN, 13.1, 3.0, w), GO_BEHIND, "W4b");
        assert_eq!(step(WALL_SPIN, 5.0, 11.1, w), GO_BEHIND, "W4c");
    }

    #[test]
    fn table_4_6_rows_k1_to_k9() {
        // (row, state, d, β, ε, m_P, expected)
        type Row = (&'static str, usize, f64, f64, f64, f64, usize);
        let rows: Vec<Row> = vec![
            ("K1", S0, 30.0, 10.0, 10.0, 20.0, SHOOT),
            ("K2", S0, 30.0, 30.0, 31.0, 20.0, GO_BEHIND),
            ("K3a", S0, 30.0, 120.0, 10.0, 20.0, GO_BEHIND),
            ("K3b", S0, 30.0, 121.0, 10.0, 20.0, SIDE),
            ("K4a", S0, 30.0, 60.0, 10.0, -1.0, DRIBBLE),
            ("K4b", S0, 30.0, 130.0, 10.0, -1.0, SIDE),
            ("K5a", GO_BEHIND, 30.0, 25.0, 5.0, 10.0, SHOOT),
            ("K5b", GO_BEHIND, 30.0, 121.0, 10.0, 20.0, SIDE),
            ("K5c", GO_BEHIND, 30.0, 60.0, 10.0, -0.1, DRIBBLE),
            ("K6a", SHOOT, 21.0, 51.0, 10.0, 20.0, GO_BEHIND),
            ("K6b", SHOOT, 20.0, 80.0, 10.0, 20.0, SHOOT),
            ("K6c", SHOOT, 30.0, 50.0, 10.0, 20.0, SHOOT),
            ("K7a", SHOOT, 30.0, 125.0, 10.0, 20.0, SIDE),
            ("K7b", SHOOT, 30.0, 20.0, 10.0, -0.5, DRIBBLE),
            ("K8a", SIDE, 10.1, 109.0, 10.0, 20.0, GO_BEHIND),
            ("K8b", SIDE, 10.0, 60.0, 10.0, 20.0, SIDE),
            ("K8c", SIDE, 15.0, 110.0, 10.0, 20.0, GO_BEHIND),
            ("K8d", SIDE, 15.0, 110.1, 10.0, 20.0, SIDE),
            ("K9a", DRIBBLE, 30.0, 40.0, 10.0, 2.1, GO_BEHIND),
            ("K9b", DRIBBLE, 30.0, 40.0, 10.0, 1.9, DRIBBLE),
            ("K9c", DRIBBLE, 30.0, 121.0, 10.0, 20.0, SIDE),
        ];
        for (name, from, d, b, e, m, to) in rows {
            assert_eq!(next(from, d, b, e, m), to, "{name}");
        }
    }

    #[test]
    fn table_4_4_rows_cb1_to_cb3() {
        let step = |from: usize, dx: f64| {
            let mut m = clear_ball();
            m.set_state(from);
            m.step(&mut (dx, 7.5));
            m.state()
        };
        use clear_state::*;
        assert_eq!((step(S0, 0.1), step(S0, 0.0)), (KICK, SAFE), "CB1");
        assert_eq!((step(KICK, -1.9), step(KICK, -2.1)), (KICK, SAFE), "CB2");
        assert_eq!((step(SAFE, 5.7), step(SAFE, 5.8)), (SAFE, KICK), "CB3");
    }

    #[test]
    fn inputs_from_geometry() {
        // Robot 20 cm behind the ball on the line to the goal, facing it: β 0, ε 0, P inside.
        let c = shoot_inputs(
            (30.0, 65.0),
            0.0,
            (50.0, 65.0),
            (150.0, 65.0),
            (150.0, 130.0),
            7.5,
        );
        assert!((c.d - 20.0).abs() < 1e-9 && c.beta.abs() < 1e-9 && c.epsilon.abs() < 1e-9);
        assert!((c.m_p - (40.0 - 3.75)).abs() < 1e-9);
        // Reversed (either end leads): ε still 0; sideways: 90.
        let c = shoot_inputs(
            (30.0, 65.0),
            180.0,
            (50.0, 65.0),
            (150.0, 65.0),
            (150.0, 130.0),
            7.5,
        );
        assert!(c.epsilon.abs() < 1e-9);
        let c = shoot_inputs(
            (30.0, 65.0),
            90.0,
            (50.0, 65.0),
            (150.0, 65.0),
            (150.0, 130.0),
            7.5,
        );
        assert!((c.epsilon - 90.0).abs() < 1e-9);
        // A ball against the home wall aimed down the field: the behind point is off the field.
        let c = shoot_inputs(
            (30.0, 65.0),
            0.0,
            (5.0, 65.0),
            (150.0, 65.0),
            (150.0, 130.0),
            7.5,
        );
        assert!(c.m_p < 0.0);
        assert_eq!(behind_position((50.0, 65.0), (50.0, 65.0)), (50.0, 65.0));
    }
}
