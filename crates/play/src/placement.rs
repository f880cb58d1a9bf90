//! Auto placement of any number of robots [Fig 4.11, Table 4.7, spec `behaviour.md` §8]: one
//! group-level machine whose complexity does not grow with the number of robots. S1 runs *Move
//! Robots* (every robot drives to its preset pose through its own obstacle-avoidance machine,
//! §12); S2 is the stable state with no exit, so a robot displaced afterwards is not corrected
//! until the machine is restarted.
//!
//! [`AutoPlacement`] drives the referee's set pieces (kick-off and free-ball placements) for
//! every team when the referee runs with `placement = "robots"`.

use crate::avoid::{self, AvoidCtx, AvoidParams};
use crate::formation::FormationParams;
use crate::stbc::{join_paths, Arc, StateDef, StateMachine};
use crate::Decision;
use robosoc_geom::{normalize_angle, Pose, RobotId, Vec2};
use robosoc_motion::Intent;

/// Inputs of the group machine: every robot's (position error cm, |angle error| degrees).
#[derive(Debug, Clone, PartialEq)]
pub struct PlacementCtx {
    /// Thresholds (d_MAX, θ_MAX).
    pub p: FormationParams,
    /// Per robot: position error (cm) and absolute angle error (degrees).
    pub errors: Vec<(f64, f64)>,
    /// Output: true while *Move Robots* runs.
    pub moving: bool,
}

impl PlacementCtx {
    /// A context with the default thresholds.
    pub fn new(errors: Vec<(f64, f64)>) -> Self {
        PlacementCtx {
            p: FormationParams::default(),
            errors,
            moving: false,
        }
    }
}

/// S0S2 (= S1S2): every robot's errors strictly below the thresholds.
pub fn all_placed(c: &PlacementCtx) -> bool {
    c.errors
        .iter()
        .all(|&(d, a)| d < c.p.d_max && a.abs() < c.p.theta_max)
}

/// States of the placement machine.
pub mod state {
    /// Initialisation.
    pub const S0: usize = 0;
    /// Move Robots.
    pub const MOVE: usize = 1;
    /// Stable: stopped, no exit.
    pub const STABLE: usize = 2;
}

/// The machine of Table 4.7: S0S1, S0S2, S1S2.
pub fn machine() -> StateMachine<PlacementCtx> {
    StateMachine::new(
        "AutoPlacement",
        vec![
            StateDef::init(vec![
                Arc::new("S0S1", state::MOVE, |c: &PlacementCtx| !all_placed(c)),
                Arc::new("S0S2", state::STABLE, all_placed),
            ]),
            StateDef::new(
                "MoveRobots",
                |c: &mut PlacementCtx| c.moving = true,
                vec![Arc::new("S1S2", state::STABLE, all_placed)],
            ),
            StateDef::new("Stable", |c: &mut PlacementCtx| c.moving = false, vec![]),
        ],
    )
}

/// One robot's avoidance machine and the obstacles it has already gone round.
type RobotAvoid = (RobotId, StateMachine<AvoidCtx>, Vec<(f64, f64)>);

/// Places a group of robots at preset poses (team or world frame: any one frame, SI units).
pub struct AutoPlacement {
    /// Thresholds of the group machine.
    pub params: FormationParams,
    /// Thresholds of each robot's avoidance machine (cm).
    pub avoid: AvoidParams,
    /// Where robots may drive (min and max corner, m), e.g. the field less half a robot.
    pub bounds: Option<(Vec2, Vec2)>,
    group: StateMachine<PlacementCtx>,
    robots: Vec<RobotAvoid>,
}

impl Default for AutoPlacement {
    fn default() -> Self {
        AutoPlacement::new(FormationParams::default(), AvoidParams::default())
    }
}

fn cm(p: Vec2) -> (f64, f64) {
    (p.x * 100.0, p.y * 100.0)
}

impl AutoPlacement {
    /// A placement in S0.
    pub fn new(params: FormationParams, avoid: AvoidParams) -> Self {
        AutoPlacement {
            params,
            avoid,
            bounds: None,
            group: machine(),
            robots: Vec::new(),
        }
    }

    /// The group machine.
    pub fn machine(&self) -> &StateMachine<PlacementCtx> {
        &self.group
    }

    /// True once the group machine is stable.
    pub fn done(&self) -> bool {
        self.group.state() == state::STABLE
    }

    /// One cycle. `robots` are the current poses of the robots to place, `targets` their preset
    /// poses, `others` further obstacles (opponents, the ball). Robots without a target stop.
    pub fn step(
        &mut self,
        robots: &[(RobotId, Pose)],
        targets: &[(RobotId, Pose)],
        others: &[Vec2],
    ) -> Vec<Decision> {
        let target_of = |id: RobotId| targets.iter().find(|(t, _)| *t == id).map(|t| t.1);
        let errors: Vec<(f64, f64)> = robots
            .iter()
            .filter_map(|&(id, p)| {
                target_of(id).map(|t| {
                    (
                        p.position().distance(t.position()) * 100.0,
                        normalize_angle(t.theta - p.theta).to_degrees().abs(),
                    )
                })
            })
            .collect();
        let mut ctx = PlacementCtx {
            p: self.params,
            errors,
            moving: false,
        };
        self.group.step(&mut ctx);
        let group_path = self.group.path();
        let mut out = Vec::with_capacity(robots.len());
        for &(id, pose) in robots {
            let Some(t) = target_of(id).filter(|_| ctx.moving) else {
                out.push(Decision {
                    id,
                    intent: Intent::Stop,
                    state_path: group_path.clone(),
                });
                continue;
            };
            let k = match self.robots.iter().position(|r| r.0 == id) {
                Some(k) => k,
                None => {
                    self.robots.push((id, avoid::machine(), Vec::new()));
                    self.robots.len() - 1
                }
            };
            let d = pose.position().distance(t.position()) * 100.0;
            let a = normalize_angle(t.theta - pose.theta).to_degrees().abs();
            let (intent, leaf) = if d >= self.params.d_max {
                let obstacles: Vec<(f64, f64)> = robots
                    .iter()
                    .filter(|(o, _)| *o != id)
                    .map(|(_, q)| cm(q.position()))
                    .chain(others.iter().map(|&o| cm(o)))
                    .collect();
                let mut ac = AvoidCtx {
                    p: self.avoid,
                    robot: cm(pose.position()),
                    target: cm(t.position()),
                    obstacles,
                    waypoint: cm(t.position()),
                    passed: std::mem::take(&mut self.robots[k].2),
                    bounds: self.bounds.map(|(lo, hi)| (cm(lo), cm(hi))),
                };
                let m = &mut self.robots[k].1;
                m.step(&mut ac);
                self.robots[k].2 = ac.passed;
                let m = &self.robots[k].1;
                let wp = Vec2::new(ac.waypoint.0 / 100.0, ac.waypoint.1 / 100.0);
                (
                    Intent::GoTo {
                        target: wp,
                        speed: 1.0,
                    },
                    m.path(),
                )
            } else if a >= self.params.theta_max {
                (Intent::Face { angle: t.theta }, "TurnToFinal".to_string())
            } else {
                (Intent::Stop, "Placed".to_string())
            };
            out.push(Decision {
                id,
                intent,
                state_path: join_paths(&[group_path.clone(), leaf]),
            });
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robosoc_geom::Side;

    #[test]
    fn p1_one_robot_off_by_5_cm_starts_moving() {
        let mut m = machine();
        let mut c = PlacementCtx::new(vec![(1.0, 2.0), (5.0, 1.0), (1.0, 1.0)]);
        m.step(&mut c);
        assert_eq!(m.state(), state::MOVE);
        assert!(c.moving);
    }

    #[test]
    fn p2_strictly_below_both_thresholds_is_stable() {
        for (errs, expect) in [
            (vec![(1.9, 5.9), (1.9, 5.9), (1.0, 0.0)], state::STABLE),
            (vec![(1.9, 5.9), (2.0, 0.0), (1.0, 0.0)], state::MOVE),
        ] {
            let mut m = machine();
            m.set_state(state::MOVE);
            let mut c = PlacementCtx::new(errs.clone());
            m.step(&mut c);
            assert_eq!(m.state(), expect, "{errs:?}");
        }
    }

    #[test]
    fn p3_stable_state_has_no_exit() {
        let mut m = machine();
        m.set_state(state::STABLE);
        let mut c = PlacementCtx::new(vec![(10.0, 0.0), (0.0, 0.0)]);
        m.step(&mut c);
        assert_eq!(m.state(), state::STABLE);
        assert!(!c.moving);
        assert!(m.arcs_from(state::STABLE).is_empty());
    }

    #[test]
    fn move_robots_avoids_a_robot_in_the_way() {
        let a = RobotId::new(Side::Home, 1);
        let b = RobotId::new(Side::Home, 2);
        let mut pl = AutoPlacement::default();
        let robots = [
            (a, Pose::new(0.0, 0.0, 0.0)),
            (b, Pose::new(0.4, 0.01, 0.0)),
        ];
        let targets = [
            (a, Pose::new(0.8, 0.0, 0.0)),
            (b, Pose::new(0.4, 0.01, 0.0)),
        ];
        let d = pl.step(&robots, &targets, &[]);
        assert_eq!(pl.machine().state(), state::MOVE);
        match d[0].intent {
            Intent::GoTo { target, .. } => {
                // Side position 15 cm below the blocking robot (a is on its low side).
                assert!((target.x - 0.4).abs() < 0.01 && (target.y + 0.14).abs() < 0.01)
            }
            ref other => panic!("{other:?}"),
        }
        assert!(
            d[0].state_path.ends_with("Avoid/GoToSide"),
            "{}",
            d[0].state_path
        );
        assert_eq!(d[1].intent, Intent::Stop);
    }
}
