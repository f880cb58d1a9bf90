//! Defensive and offensive behaviour [§4.5, Figs 4.6–4.9, spec `behaviour.md` §5–6] on the
//! [`crate::stbc`] engine. Both are the same machine over three zones split by two lines
//! parallel to the goal line, plus back-off (BO) so that two robots never go for the ball
//! together:
//!
//! - defence: SG (support the goalkeeper) | D (defend: shoot) | SA (support the attacker);
//! - offence: SGD (support goalkeeper and defender) | CShoot | L (leave the ball).
//!
//! Thesis frame: cm, home goal line at x = 0, opponent goal centre at (L, Y_HALF).

use crate::stbc::{Arc, StateDef, StateMachine};
use serde::{Deserialize, Serialize};

/// Lines, hysteresis and back-off of one zone machine (cm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ZoneParams {
    /// x of the low line (L1L2).
    pub x_low: f64,
    /// x of the high line (U1U2).
    pub x_high: f64,
    /// Sensor hysteresis on the lines.
    pub sensor: f64,
    /// Behavioural hysteresis on leaving BO (cost units, cm).
    pub back_off_margin: f64,
    /// Distance kept from the ball in BO.
    pub back_off: f64,
}

impl Default for ZoneParams {
    fn default() -> Self {
        Self::defence(150.0)
    }
}

impl ZoneParams {
    /// Defence lines (proposed defaults): xL = 25 cm, xU = X_HALF.
    pub fn defence(length: f64) -> Self {
        ZoneParams {
            x_low: 25.0,
            x_high: length / 2.0,
            sensor: 3.0,
            back_off_margin: 5.0,
            back_off: 20.0,
        }
    }

    /// Offence lines (proposed defaults): xL = 45 / 50 cm (presets A / B), xU = L − 15.
    pub fn offence(length: f64) -> Self {
        ZoneParams {
            x_low: if length >= 170.0 { 50.0 } else { 45.0 },
            x_high: length - 15.0,
            ..Self::defence(length)
        }
    }
}

/// One cycle's input.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ZoneCtx {
    /// Lines and margins.
    pub p: ZoneParams,
    /// Ball x (cm).
    pub ball_x: f64,
    /// This robot's position cost [§5]: |robot − ball| + 0.2 cm/° × |β|.
    pub cost_self: f64,
    /// The teammate's.
    pub cost_mate: f64,
    /// The teammate is in a kicking state (D or CShoot) this cycle.
    pub mate_kicking: bool,
    /// This robot's id has precedence over the teammate's on a tie (lower id wins).
    pub self_id_lower: bool,
}

/// State indices.
pub mod state {
    /// Initialise.
    pub const S0: usize = 0;
    /// The zone nearer the home goal (SG or SGD).
    pub const LOW: usize = 1;
    /// The kicking zone (D or CShoot).
    pub const KICK: usize = 2;
    /// The zone nearer the opponent goal (SA or L).
    pub const HIGH: usize = 3;
    /// Back off.
    pub const BO: usize = 4;
}
use state::*;

fn enters_low(c: &ZoneCtx) -> bool {
    c.ball_x < c.p.x_low - c.p.sensor
}
fn enters_high(c: &ZoneCtx) -> bool {
    c.ball_x > c.p.x_high + c.p.sensor
}
/// The back-off rule of S2S4: the teammate is kicking and has the better position (a tie goes
/// to the lower id).
pub fn yield_to_mate(c: &ZoneCtx) -> bool {
    c.mate_kicking
        && (c.cost_mate < c.cost_self || (c.cost_mate == c.cost_self && !c.self_id_lower))
}

fn zone_machine(
    name: &'static str,
    low: &'static str,
    kick: &'static str,
    high: &'static str,
) -> StateMachine<ZoneCtx> {
    StateMachine::new(
        name,
        vec![
            StateDef::init(vec![
                Arc::new("S0S1", LOW, |c: &ZoneCtx| c.ball_x < c.p.x_low),
                Arc::new("S0S3", HIGH, |c: &ZoneCtx| c.ball_x > c.p.x_high),
                Arc::new("S0S2", KICK, |_| true),
            ]),
            StateDef::new(
                low,
                |_| {},
                vec![Arc::new("S1S2", KICK, |c: &ZoneCtx| {
                    c.ball_x > c.p.x_low + c.p.sensor
                })],
            ),
            StateDef::new(
                kick,
                |_| {},
                vec![
                    Arc::new("S2S1", LOW, enters_low),
                    Arc::new("S2S3", HIGH, enters_high),
                    Arc::new("S2S4", BO, yield_to_mate),
                ],
            ),
            StateDef::new(
                high,
                |_| {},
                vec![Arc::new("S3S2", KICK, |c: &ZoneCtx| {
                    c.ball_x < c.p.x_high - c.p.sensor
                })],
            ),
            StateDef::new(
                "BO",
                |_| {},
                vec![
                    Arc::new("S4S2", KICK, |c: &ZoneCtx| {
                        c.cost_self < c.cost_mate - c.p.back_off_margin || !c.mate_kicking
                    }),
                    Arc::new("S4S1", LOW, enters_low),
                    Arc::new("S4S3", HIGH, enters_high),
                ],
            ),
        ],
    )
}

/// The defender's machine: SG, D, SA, BO.
pub fn defence() -> StateMachine<ZoneCtx> {
    zone_machine("Defender", "SG", "D", "SA")
}

/// The attacker's machine: SGD, CShoot, L, BO.
pub fn offence() -> StateMachine<ZoneCtx> {
    zone_machine("Attacker", "SGD", "CShoot", "L")
}

fn norm180(a: f64) -> f64 {
    let mut a = (a + 180.0).rem_euclid(360.0) - 180.0;
    if a == -180.0 {
        a = 180.0;
    }
    a
}

/// The ball-to-target angle β (degrees): direction robot→ball minus direction ball→target.
pub fn ball_target_angle(robot: (f64, f64), ball: (f64, f64), target: (f64, f64)) -> f64 {
    let rb = (ball.1 - robot.1).atan2(ball.0 - robot.0).to_degrees();
    let bt = (target.1 - ball.1).atan2(target.0 - ball.0).to_degrees();
    norm180(rb - bt)
}

/// The position cost of §5: distance to the ball plus 0.2 cm per degree of |β|.
pub fn position_cost(robot: (f64, f64), ball: (f64, f64), target: (f64, f64)) -> f64 {
    (ball.0 - robot.0).hypot(ball.1 - robot.1) + 0.2 * ball_target_angle(robot, ball, target).abs()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ctx(p: ZoneParams, x: f64) -> ZoneCtx {
        ZoneCtx {
            p,
            ball_x: x,
            cost_self: 10.0,
            cost_mate: 30.0,
            mate_kicking: false,
            self_id_lower: true,
        }
    }

    fn next(m: &mut StateMachine<ZoneCtx>, from: usize, mut c: ZoneCtx) -> usize {
        m.set_state(from);
        m.step(&mut c);
        m.state()
    }

    #[test]
    fn defence_rows_d1_to_d8() {
        let p = ZoneParams::defence(150.0);
        let mut m = defence();
        for (x, s) in [(20.0, LOW), (50.0, KICK), (80.0, HIGH)] {
            assert_eq!(next(&mut m, S0, ctx(p, x)), s, "D1 {x}");
        }
        assert_eq!(next(&mut m, LOW, ctx(p, 28.0)), LOW, "D2a");
        assert_eq!(next(&mut m, LOW, ctx(p, 28.1)), KICK, "D2b");
        assert_eq!(next(&mut m, KICK, ctx(p, 22.0)), KICK, "D3a");
        assert_eq!(next(&mut m, KICK, ctx(p, 21.9)), LOW, "D3b");
        assert_eq!(next(&mut m, KICK, ctx(p, 78.1)), HIGH, "D3c");
        assert_eq!(next(&mut m, HIGH, ctx(p, 72.0)), HIGH, "D4a");
        assert_eq!(next(&mut m, HIGH, ctx(p, 71.9)), KICK, "D4b");
        // D5, D6: self at (40, 65), mate at (45, 65), ball (50, 65), target (150, 65).
        let c_self = position_cost((40.0, 65.0), (50.0, 65.0), (150.0, 65.0));
        let c_mate = position_cost((45.0, 65.0), (50.0, 65.0), (150.0, 65.0));
        assert!((c_self - 10.0).abs() < 1e-9 && (c_mate - 5.0).abs() < 1e-9);
        let bo = ZoneCtx {
            cost_self: c_self,
            cost_mate: c_mate,
            mate_kicking: true,
            ..ctx(p, 50.0)
        };
        assert_eq!(next(&mut m, KICK, bo), BO, "D5");
        assert_eq!(
            next(
                &mut m,
                KICK,
                ZoneCtx {
                    mate_kicking: false,
                    ..bo
                }
            ),
            KICK,
            "D6"
        );
        let held = |mate: f64, x: f64| ZoneCtx {
            cost_self: 10.0,
            cost_mate: mate,
            mate_kicking: true,
            ..ctx(p, x)
        };
        assert_eq!(next(&mut m, BO, held(15.0, 50.0)), BO, "D7a");
        assert_eq!(next(&mut m, BO, held(15.1, 50.0)), KICK, "D7b");
        assert_eq!(next(&mut m, BO, held(12.0, 21.9)), LOW, "D8a");
        assert_eq!(next(&mut m, BO, held(12.0, 50.0)), BO, "D8b");
        // A tie goes to the lower id.
        let tie = ZoneCtx {
            cost_self: 7.0,
            cost_mate: 7.0,
            mate_kicking: true,
            ..ctx(p, 50.0)
        };
        assert_eq!(next(&mut m, KICK, tie), KICK);
        assert_eq!(
            next(
                &mut m,
                KICK,
                ZoneCtx {
                    self_id_lower: false,
                    ..tie
                }
            ),
            BO
        );
        assert_eq!(m.path(), "Defender/BO");
    }

    #[test]
    fn offence_rows_o1_to_o5() {
        let p = ZoneParams::offence(150.0);
        assert_eq!((p.x_low, p.x_high), (45.0, 135.0));
        let mut m = offence();
        for (x, s) in [(40.0, LOW), (100.0, KICK), (140.0, HIGH)] {
            assert_eq!(next(&mut m, S0, ctx(p, x)), s, "O1 {x}");
        }
        assert_eq!(next(&mut m, LOW, ctx(p, 48.0)), LOW, "O2a");
        assert_eq!(next(&mut m, LOW, ctx(p, 48.1)), KICK, "O2b");
        assert_eq!(next(&mut m, KICK, ctx(p, 41.9)), LOW, "O3a");
        assert_eq!(next(&mut m, KICK, ctx(p, 138.1)), HIGH, "O3b");
        assert_eq!(next(&mut m, KICK, ctx(p, 137.9)), KICK, "O3c");
        assert_eq!(next(&mut m, HIGH, ctx(p, 132.0)), HIGH, "O4a");
        assert_eq!(next(&mut m, HIGH, ctx(p, 131.9)), KICK, "O4b");
        let bo = |mate: f64| ZoneCtx {
            cost_self: 4.0,
            cost_mate: mate,
            mate_kicking: true,
            ..ctx(p, 100.0)
        };
        assert_eq!(next(&mut m, BO, bo(9.1)), KICK, "O5a");
        assert_eq!(next(&mut m, BO, bo(9.0)), BO, "O5b");
        assert_eq!(m.path(), "Attacker/BO");
        assert_eq!(ZoneParams::offence(170.0).x_low, 50.0);
    }

    #[test]
    fn ball_target_angle_conventions() {
        // Behind the ball: 0; in front: 180; beside: ±90.
        assert!(ball_target_angle((40.0, 65.0), (50.0, 65.0), (150.0, 65.0)).abs() < 1e-9);
        assert!(
            (ball_target_angle((60.0, 65.0), (50.0, 65.0), (150.0, 65.0)) - 180.0).abs() < 1e-9
        );
        assert!((ball_target_angle((50.0, 55.0), (50.0, 65.0), (150.0, 65.0)) - 90.0).abs() < 1e-9);
    }
}
