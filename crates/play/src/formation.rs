//! Formation behaviours on the [`crate::stbc`] engine [§4.6–4.8, spec `behaviour.md` §9–11]:
//! turning on the spot (Table 4.8), moving a robot contingent (Table 4.9) with the travel-angle
//! hysteresis, and the synchronised two-step about-turn (Table 4.10) that makes every robot of a
//! formation turn the same way. One machine instance per robot; angles in degrees, distances in
//! cm, as the spec states them.

use crate::stbc::{Arc, StateDef, StateMachine};

/// Normalises degrees into (−180, 180].
pub fn norm180(a: f64) -> f64 {
    let r = (a + 180.0).rem_euclid(360.0) - 180.0;
    if r == -180.0 {
        180.0
    } else {
        r
    }
}

/// Thresholds of the formation machines (proposed defaults: θ_MAX 6°, hysteresis 4°, d_MAX 2 cm).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FormationParams {
    /// θ_MAX (degrees).
    pub theta_max: f64,
    /// Travel-angle hysteresis (degrees).
    pub hysteresis: f64,
    /// d_MAX (cm).
    pub d_max: f64,
}

impl Default for FormationParams {
    fn default() -> Self {
        FormationParams {
            theta_max: 6.0,
            hysteresis: 4.0,
            d_max: 2.0,
        }
    }
}

/// Input and output of one robot's turning / about-turn machine.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TurnCtx {
    /// Thresholds.
    pub p: FormationParams,
    /// Current heading (degrees).
    pub heading: f64,
    /// Final heading (degrees).
    pub final_heading: f64,
    /// Signed error to turn through this cycle (positive = anticlockwise); `None` = stand still.
    pub turn: Option<f64>,
}

impl TurnCtx {
    /// A context for a robot at `heading` told to face `final_heading`.
    pub fn new(heading: f64, final_heading: f64) -> Self {
        TurnCtx {
            p: FormationParams::default(),
            heading,
            final_heading,
            turn: None,
        }
    }
    /// FinalAngleError, signed.
    pub fn final_error(&self) -> f64 {
        norm180(self.final_heading - self.heading)
    }
    /// MiddleAngleError, signed (middle angle = final − 90°).
    pub fn middle_error(&self) -> f64 {
        norm180(self.final_heading - 90.0 - self.heading)
    }
}

/// Turning on the spot (Table 4.8): S1 turn, S2 stable (no exit).
pub fn turn_on_spot() -> StateMachine<TurnCtx> {
    StateMachine::new(
        "Turn",
        vec![
            StateDef::init(vec![
                Arc::new("S0S1", 1, |c: &TurnCtx| {
                    c.final_error().abs() > c.p.theta_max
                }),
                Arc::new("S0S2", 2, |c: &TurnCtx| {
                    c.final_error().abs() <= c.p.theta_max
                }),
            ]),
            StateDef::new(
                "Turning",
                |c: &mut TurnCtx| c.turn = Some(c.final_error()),
                vec![Arc::new("S1S2", 2, |c: &TurnCtx| {
                    c.final_error().abs() <= c.p.theta_max
                })],
            ),
            StateDef::new("Stable", |c: &mut TurnCtx| c.turn = None, vec![]),
        ],
    )
}

/// The synchronised about-turn (Table 4.10): S1 to the middle angle, S2 to the final angle, S3
/// stable. S0 checks S0S3 first and sends every other case to S1 (spec proposed default).
pub fn about_turn() -> StateMachine<TurnCtx> {
    StateMachine::new(
        "AboutTurn",
        vec![
            StateDef::init(vec![
                Arc::new("S0S3", 3, |c: &TurnCtx| {
                    c.final_error().abs() <= c.p.theta_max
                }),
                Arc::new("S0S1", 1, |_| true),
            ]),
            StateDef::new(
                "ToMiddle",
                |c: &mut TurnCtx| c.turn = Some(c.middle_error()),
                vec![Arc::new("S1S2", 2, |c: &TurnCtx| {
                    c.middle_error().abs() <= c.p.theta_max
                })],
            ),
            StateDef::new(
                "ToFinal",
                |c: &mut TurnCtx| c.turn = Some(c.final_error()),
                vec![Arc::new("S2S3", 3, |c: &TurnCtx| {
                    c.final_error().abs() <= c.p.theta_max
                })],
            ),
            StateDef::new("Stable", |c: &mut TurnCtx| c.turn = None, vec![]),
        ],
    )
}

/// One robot of a moving contingent (Table 4.9).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContingentCtx {
    /// Thresholds.
    pub p: FormationParams,
    /// |travel-angle error| α (degrees).
    pub travel_error: f64,
    /// Distance to the end position (cm).
    pub position_error: f64,
    /// |final-angle error| β (degrees).
    pub final_error: f64,
}

fn at_end(c: &ContingentCtx) -> bool {
    c.position_error <= c.p.d_max
}

/// The contingent machine: S1 turn to face the destination, S2 travel, S3 turn to the final
/// heading, S4 stable (with the proposed S2S4).
pub fn contingent() -> StateMachine<ContingentCtx> {
    StateMachine::new(
        "Contingent",
        vec![
            StateDef::init(vec![
                Arc::new("S0S1", 1, |c: &ContingentCtx| {
                    c.travel_error > c.p.theta_max && !at_end(c)
                }),
                Arc::new("S0S2", 2, |c: &ContingentCtx| {
                    c.travel_error <= c.p.theta_max && !at_end(c)
                }),
                Arc::new("S0S3", 3, |c: &ContingentCtx| {
                    at_end(c) && c.final_error > c.p.theta_max
                }),
                Arc::new("S0S4", 4, |c: &ContingentCtx| {
                    at_end(c) && c.final_error <= c.p.theta_max
                }),
            ]),
            StateDef::new(
                "TurnToTravel",
                |_| {},
                vec![Arc::new("S1S2", 2, |c: &ContingentCtx| {
                    c.travel_error <= c.p.theta_max - c.p.hysteresis && !at_end(c)
                })],
            ),
            StateDef::new(
                "Travel",
                |_| {},
                vec![
                    Arc::new("S2S3", 3, |c: &ContingentCtx| {
                        at_end(c) && c.final_error > c.p.theta_max
                    }),
                    Arc::new("S2S4", 4, |c: &ContingentCtx| {
                        at_end(c) && c.final_error <= c.p.theta_max
                    }),
                    Arc::new("S2S1", 1, |c: &ContingentCtx| {
                        c.travel_error > c.p.theta_max + c.p.hysteresis
                    }),
                ],
            ),
            StateDef::new(
                "TurnToFinal",
                |_| {},
                vec![Arc::new("S3S4", 4, |c: &ContingentCtx| {
                    at_end(c) && c.final_error <= c.p.theta_max
                })],
            ),
            StateDef::new("Stable", |_| {}, vec![]),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn turn_next(m: &mut StateMachine<TurnCtx>, from: usize, c: &mut TurnCtx) -> usize {
        m.set_state(from);
        m.step(c);
        m.state()
    }

    #[test]
    fn table_4_8_rows_q1_q2() {
        let mut m = turn_on_spot();
        assert_eq!(turn_next(&mut m, 0, &mut TurnCtx::new(0.0, 6.0)), 2, "Q1a");
        assert_eq!(turn_next(&mut m, 0, &mut TurnCtx::new(0.0, 6.1)), 1, "Q1b");
        assert_eq!(turn_next(&mut m, 2, &mut TurnCtx::new(0.0, 20.0)), 2, "Q2");
    }

    #[test]
    fn table_4_9_rows_m1_to_m5() {
        let c = |travel: f64, pos: f64, fin: f64| ContingentCtx {
            p: FormationParams::default(),
            travel_error: travel,
            position_error: pos,
            final_error: fin,
        };
        let next = |from: usize, mut x: ContingentCtx| {
            let mut m = contingent();
            m.set_state(from);
            m.step(&mut x);
            m.state()
        };
        assert_eq!(next(0, c(30.0, 50.0, 0.0)), 1, "M1a");
        assert_eq!(next(0, c(5.0, 50.0, 0.0)), 2, "M1b");
        assert_eq!(next(0, c(0.0, 1.5, 20.0)), 3, "M1c");
        assert_eq!(next(0, c(0.0, 1.5, 3.0)), 4, "M1d");
        assert_eq!(next(1, c(2.0, 50.0, 0.0)), 2, "M2a");
        assert_eq!(next(1, c(2.1, 50.0, 0.0)), 1, "M2b");
        assert_eq!(next(2, c(10.0, 50.0, 0.0)), 2, "M3a");
        assert_eq!(next(2, c(10.1, 50.0, 0.0)), 1, "M3b");
        assert_eq!(next(2, c(0.0, 1.9, 20.0)), 3, "M4a");
        assert_eq!(next(2, c(0.0, 1.9, 3.0)), 4, "M4b");
        assert_eq!(next(3, c(0.0, 1.0, 6.0)), 4, "M5a");
        assert_eq!(next(3, c(0.0, 1.0, 6.1)), 3, "M5b");
    }

    #[test]
    fn table_4_10_rows_a1_to_a6() {
        let mut m = about_turn();
        // A1: both robots start the first step turning anticlockwise.
        let mut r1 = TurnCtx::new(92.0, -90.0);
        let mut r2 = TurnCtx::new(87.0, -90.0);
        assert_eq!(turn_next(&mut m, 0, &mut r1), 1, "A1a");
        assert!((r1.turn.unwrap() - 88.0).abs() < 1e-9);
        assert_eq!(turn_next(&mut m, 0, &mut r2), 1, "A1b");
        assert!((r2.turn.unwrap() - 93.0).abs() < 1e-9);
        assert_eq!(
            turn_next(&mut m, 0, &mut TurnCtx::new(-88.0, -90.0)),
            3,
            "A2"
        );
        assert_eq!(
            turn_next(&mut m, 1, &mut TurnCtx::new(-176.0, -90.0)),
            2,
            "A3a"
        );
        assert_eq!(
            turn_next(&mut m, 1, &mut TurnCtx::new(-173.0, -90.0)),
            1,
            "A3b"
        );
        assert_eq!(
            turn_next(&mut m, 2, &mut TurnCtx::new(-95.0, -90.0)),
            3,
            "A4"
        );
        // A5: already at the middle angle: S1 first, S2 on the next cycle.
        let mut a = about_turn();
        let mut c = TurnCtx::new(-178.0, -90.0);
        a.step(&mut c);
        assert_eq!(a.state(), 1, "A5 first");
        a.step(&mut c);
        assert_eq!(a.state(), 2, "A5 second");
        assert!((c.turn.unwrap() - 88.0).abs() < 1e-9);
        // A6: a single-step turn sends the two robots opposite ways.
        assert!((TurnCtx::new(92.0, -90.0).final_error() - 178.0).abs() < 1e-9);
        assert!((TurnCtx::new(87.0, -90.0).final_error() + 177.0).abs() < 1e-9);
    }

    #[test]
    fn two_step_turn_always_agrees_on_the_direction() {
        // Every pair of headings within ±5° of 90° turns the same way in the first step.
        for a in -5..=5 {
            for b in -5..=5 {
                let mut m1 = about_turn();
                let mut m2 = about_turn();
                let mut c1 = TurnCtx::new(90.0 + a as f64, -90.0);
                let mut c2 = TurnCtx::new(90.0 + b as f64, -90.0);
                m1.step(&mut c1);
                m2.step(&mut c2);
                assert_eq!(
                    c1.turn.unwrap().signum(),
                    c2.turn.unwrap().signum(),
                    "{a} {b}"
                );
            }
        }
        assert_eq!(norm180(-180.0), 180.0);
        assert_eq!(norm180(540.0), 180.0);
    }
}
