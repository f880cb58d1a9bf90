//! Role selection for two field robots [§4.5, Fig 4.4, Fig 4.5, Table 4.5] on the
//! [`crate::stbc`] engine: the ball's region (DD, AD, DA, AA) decides whether each robot
//! attacks (A) or defends (D), with the spec's sensor (3 cm) and behavioural (5 cm) hysteresis
//! and the ±o overlap band about the centre line (`behaviour.md` §4). Thesis frame: cm, home
//! goal line at x = 0.

use crate::stbc::{Arc, StateDef, StateMachine};
use serde::{Deserialize, Serialize};

/// A field robot's role.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Role {
    /// Attack.
    A,
    /// Defend.
    D,
}

/// The lines and margins of role selection (cm).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RoleParams {
    /// x of the defence line D1D2.
    pub x_d: f64,
    /// x of the attack line A1A2.
    pub x_a: f64,
    /// Overlap o about the centre line C1C2.
    pub overlap: f64,
    /// Sensor hysteresis h on the D1D2 and A1A2 crossings.
    pub sensor: f64,
    /// Behavioural hysteresis b on leaving DD or AA.
    pub behavioural: f64,
    /// y of the centre line (Y_HALF).
    pub y_half: f64,
    /// Hysteresis on which field robot covers the upper half (cm): the two swap sides only
    /// when the lower one is this much higher (0: the thesis's plain y order).
    #[serde(default)]
    pub swap_margin: f64,
}

impl Default for RoleParams {
    fn default() -> Self {
        Self::for_field(150.0, 130.0)
    }
}

impl RoleParams {
    /// Proposed defaults for a field of `length` × `width` cm: xD 35 / 40 cm on presets A / B
    /// (7/30 of L), xA = 60 % of L, o = 5 % of W, h = 3 cm, b = 5 cm.
    pub fn for_field(length: f64, width: f64) -> Self {
        let x_d = if (length - 170.0).abs() < 1e-9 {
            40.0
        } else {
            length * 7.0 / 30.0
        };
        RoleParams {
            x_d,
            x_a: 0.6 * length,
            overlap: 0.05 * width,
            sensor: 3.0,
            behavioural: 5.0,
            y_half: width / 2.0,
            swap_margin: 0.0,
        }
    }
}

/// One cycle's input: the ball and the lines.
pub struct RoleCtx {
    /// Lines and margins.
    pub p: RoleParams,
    /// Ball position (cm).
    pub ball: (f64, f64),
}

/// State indices (S1 = DD, S2 = AD, S3 = DA, S4 = AA).
pub mod state {
    /// Initialise.
    pub const S0: usize = 0;
    /// Both defend.
    pub const DD: usize = 1;
    /// Robot 1 attacks, robot 2 defends (ball above C1C2).
    pub const AD: usize = 2;
    /// Robot 1 defends, robot 2 attacks (ball below C1C2).
    pub const DA: usize = 3;
    /// Both attack.
    pub const AA: usize = 4;
}
use state::*;

impl RoleCtx {
    fn above(&self) -> bool {
        self.ball.1 >= self.p.y_half
    }
    fn x(&self) -> f64 {
        self.ball.0
    }
    fn enters_dd(&self) -> bool {
        self.x() < self.p.x_d - self.p.sensor
    }
    fn enters_aa(&self) -> bool {
        self.x() > self.p.x_a + self.p.sensor
    }
    fn out_of_dd(&self) -> bool {
        self.x() > self.p.x_d + self.p.sensor + self.p.behavioural
    }
    fn out_of_aa(&self) -> bool {
        self.x() < self.p.x_a - self.p.sensor - self.p.behavioural
    }
}

/// The role-selection machine of Table 4.5 (S0 arcs on the bare lines; priority in S2 and S3:
/// DD, then AA, then the lateral swap).
pub fn machine() -> StateMachine<RoleCtx> {
    StateMachine::new(
        "Roles",
        vec![
            StateDef::init(vec![
                Arc::new("S0S1", DD, |c: &RoleCtx| c.x() < c.p.x_d),
                Arc::new("S0S4", AA, |c: &RoleCtx| c.x() > c.p.x_a),
                Arc::new("S0S2", AD, |c: &RoleCtx| c.above()),
                Arc::new("S0S3", DA, |c: &RoleCtx| !c.above()),
            ]),
            StateDef::new(
                "DD",
                |_| {},
                vec![
                    Arc::new("S1S2", AD, |c: &RoleCtx| c.out_of_dd() && c.above()),
                    Arc::new("S1S3", DA, |c: &RoleCtx| c.out_of_dd() && !c.above()),
                ],
            ),
            StateDef::new(
                "AD",
                |_| {},
                vec![
                    Arc::new("S2S1", DD, |c: &RoleCtx| c.enters_dd()),
                    Arc::new("S2S4", AA, |c: &RoleCtx| c.enters_aa()),
                    Arc::new("S2S3", DA, |c: &RoleCtx| {
                        c.ball.1 < c.p.y_half - c.p.overlap
                    }),
                ],
            ),
            StateDef::new(
                "DA",
                |_| {},
                vec![
                    Arc::new("S3S1", DD, |c: &RoleCtx| c.enters_dd()),
                    Arc::new("S3S4", AA, |c: &RoleCtx| c.enters_aa()),
                    Arc::new("S3S2", AD, |c: &RoleCtx| {
                        c.ball.1 > c.p.y_half + c.p.overlap
                    }),
                ],
            ),
            StateDef::new(
                "AA",
                |_| {},
                vec![
                    Arc::new("S4S2", AD, |c: &RoleCtx| c.out_of_aa() && c.above()),
                    Arc::new("S4S3", DA, |c: &RoleCtx| c.out_of_aa() && !c.above()),
                ],
            ),
        ],
    )
}

/// The roles of robot 1 (covering y > Y_HALF) and robot 2 in a state.
pub fn roles(state: usize) -> Option<(Role, Role)> {
    match state {
        DD => Some((Role::D, Role::D)),
        AD => Some((Role::A, Role::D)),
        DA => Some((Role::D, Role::A)),
        AA => Some((Role::A, Role::A)),
        _ => None,
    }
}

/// Role selection for a team: the machine and its parameters.
pub struct RoleSelector {
    /// Lines and margins (changeable at run time).
    pub params: RoleParams,
    machine: StateMachine<RoleCtx>,
}

impl RoleSelector {
    /// A selector in S0.
    pub fn new(params: RoleParams) -> Self {
        RoleSelector {
            params,
            machine: machine(),
        }
    }

    /// One cycle; returns the two robots' roles and whether they changed this cycle (the
    /// caller then resets both robots' behaviour machines, spec §2.6 proposed default).
    pub fn step(&mut self, ball: (f64, f64)) -> ((Role, Role), bool) {
        let mut c = RoleCtx {
            p: self.params,
            ball,
        };
        let r = self.machine.step(&mut c);
        let roles = roles(self.machine.state()).unwrap_or((Role::D, Role::D));
        (roles, r.transition.is_some())
    }

    /// The machine (state, path, transition count).
    pub fn machine(&self) -> &StateMachine<RoleCtx> {
        &self.machine
    }

    /// Forces a state (tests).
    pub fn set_state(&mut self, s: usize) {
        self.machine.set_state(s);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn next(from: usize, ball: (f64, f64)) -> usize {
        let mut r = RoleSelector::new(RoleParams::default());
        r.set_state(from);
        r.step(ball);
        r.machine().state()
    }

    #[test]
    fn defaults_preset_a_and_b() {
        let a = RoleParams::default();
        assert_eq!((a.x_d, a.x_a, a.overlap, a.y_half), (35.0, 90.0, 6.5, 65.0));
        let b = RoleParams::for_field(170.0, 150.0);
        assert!((b.x_d - 40.0).abs() < 1e-12 && (b.x_a - 102.0).abs() < 1e-12);
        assert!((b.overlap - 7.5).abs() < 1e-12);
    }

    #[test]
    fn table_4_5_rows_r1_to_r9() {
        // (row, state, ball, expected)
        type Row = (&'static str, usize, (f64, f64), usize);
        let rows: Vec<Row> = vec![
            ("R1a", S0, (20.0, 80.0), DD),
            ("R1b", S0, (35.0, 80.0), AD),
            ("R1c", S0, (50.0, 50.0), DA),
            ("R1d", S0, (90.0, 80.0), AD),
            ("R1e", S0, (90.1, 80.0), AA),
            ("R2", S0, (50.0, 65.0), AD),
            ("R3a", DD, (43.0, 80.0), DD),
            ("R3b", DD, (43.1, 80.0), AD),
            ("R3c", DD, (43.1, 50.0), DA),
            ("R4a", AD, (32.0, 80.0), AD),
            ("R4b", AD, (31.9, 80.0), DD),
            ("R4c", AD, (31.0, 50.0), DD),
            ("R5a", AD, (60.0, 58.5), AD),
            ("R5b", AD, (60.0, 58.4), DA),
            ("R6a", DA, (60.0, 71.5), DA),
            ("R6b", DA, (60.0, 71.6), AD),
            ("R7a", AD, (93.0, 80.0), AD),
            ("R7b", AD, (93.1, 80.0), AA),
            ("R8a", AA, (82.0, 80.0), AA),
            ("R8b", AA, (81.9, 80.0), AD),
            ("R8c", AA, (81.9, 50.0), DA),
            ("R9a", DA, (31.9, 50.0), DD),
            ("R9b", DA, (93.1, 50.0), AA),
        ];
        for (name, from, ball, to) in rows {
            assert_eq!(next(from, ball), to, "{name}");
        }
    }

    #[test]
    fn no_arc_between_dd_and_aa_and_roles_follow_the_state() {
        assert_eq!(next(DD, (140.0, 80.0)), AD);
        assert_eq!(next(AA, (10.0, 50.0)), DA);
        let mut r = RoleSelector::new(RoleParams::default());
        let (roles, changed) = r.step((50.0, 80.0));
        assert_eq!((roles, changed), ((Role::A, Role::D), true));
        let (_, changed) = r.step((50.0, 80.0));
        assert!(!changed);
        assert_eq!(r.machine().path(), "Roles/AD");
        // A ball sitting on C1C2 with noise inside the overlap band never swaps the roles.
        for k in 0..100 {
            let y = 65.0 + if k % 2 == 0 { 6.0 } else { -6.0 };
            r.step((60.0, y));
        }
        assert_eq!(r.machine().transitions(), 1);
    }
}
