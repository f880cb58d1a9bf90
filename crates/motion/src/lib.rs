//! The motion stage: turns what the strategy wants a robot to do ([`Intent`]) into left and
//! right wheel speeds for one frame.
//!
//! Spec: `motion.md` (thesis ch. 6) and `tracking.md` §4 (the targeting law, eqs 5.1–5.3,
//! 5.10–5.11, 5.23). The stage interface is [`MotionController`]; the primitives a behaviour
//! asks for are the [`Intent`]s `Face`, `GoToPose` (go to a pose with a final speed), `Shoot`
//! and `Stop`. Implementations, chosen by name with [`make_controller`]:
//!
//! - `tta`, `tta-long` — the thesis's Triangular Targeting + Proximity Positioning with
//!   velocity profiling [§6.3–6.6] ([`profile`]);
//! - `pd` — PD orientation and position control with tiered gains [§6.1–6.2, Table 6.1]
//!   ([`tiered`], [`controllers`]);
//! - `turn-move-turn` [Fig 6.16] and `polar` (Astolfi's ρ, α, β controller) — baselines;
//! - `proportional` — the simple go-to controller the `chaser` team has used from the start.
//!
//! [`stall`] is a filter on any controller's output: a robot that drives without moving backs
//! off (the league's simulator lets robots lock against walls and each other).

#![warn(missing_docs)]
#![forbid(unsafe_code)]

pub mod controllers;
mod error;
pub mod profile;
pub mod stall;
pub mod tiered;
pub mod univector;

pub use controllers::{ControllerKind, ThesisController, ThesisParams};
pub use error::Error;
pub use profile::{CrossEffect, ProfileParams};
pub use stall::{StallGuard, StallParams};

use robosoc_geom::{angle_diff, normalize_angle, Vec2, WheelSpeeds};
pub use robosoc_types::Intent;
use robosoc_types::TrackedRobot;
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, PI};

/// The `Navigate` intent for any controller: the univector follower with Kim et al.'s field,
/// on this robot's wheel base and wheel limit.
/// Obstacles within 1 cm of the robot are the robot itself and are left out.
pub fn navigate(
    robot: &TrackedRobot,
    target: Vec2,
    guide: f64,
    speed: f64,
    wheel_base: f64,
    max_wheel: f64,
    obstacles: &[univector::Obstacle],
) -> WheelSpeeds {
    let c = univector::UnivectorController {
        field: univector::UnivectorParams::default(),
        follow: univector::FollowParams {
            wheel_base,
            max_wheel,
            ..univector::FollowParams::default()
        },
    };
    let me = robot.pose.position();
    let others: Vec<univector::Obstacle> = obstacles
        .iter()
        .filter(|o| o.pos.distance(me) > 0.01)
        .copied()
        .collect();
    c.wheels(robot.pose, robot.vel, target, guide, speed, &others)
}

/// The motion stage: one call per robot per frame.
pub trait MotionController: Send {
    /// Short name for logs and reports.
    fn name(&self) -> &str;
    /// Wheel speeds that carry out `intent` for a robot in state `robot`.
    fn wheels(&mut self, robot: &TrackedRobot, intent: &Intent) -> WheelSpeeds;
    /// True once the robot has reached the pose of its last `GoToPose` (where the controller
    /// knows).
    fn arrived(&self, _robot: robosoc_geom::RobotId) -> bool {
        false
    }
    /// The virtual target the robot is steering at (TTA), for plots.
    fn virtual_target(&self, _robot: robosoc_geom::RobotId) -> Option<Vec2> {
        None
    }
    /// This frame's robots (the same frame as the robots' states) that `Navigate` steers
    /// round; set before the frame's `wheels` calls. Controllers without obstacle avoidance
    /// ignore it.
    fn set_obstacles(&mut self, _obstacles: &[univector::Obstacle]) {}
}

/// Controllers that can be chosen by name.
pub const CONTROLLER_NAMES: [&str; 6] = [
    "proportional",
    "tta",
    "tta-long",
    "pd",
    "turn-move-turn",
    "polar",
];

/// The controller called `name`, with default parameters.
pub fn make_controller(
    name: &str,
    proportional: &ProportionalParams,
    thesis: &ThesisParams,
) -> Result<Box<dyn MotionController>, Error> {
    if name == "proportional" {
        return Ok(Box::new(ProportionalController::new(proportional.clone())));
    }
    let kind = ControllerKind::from_name(name).map_err(|_| Error::UnknownName {
        kind: "controller",
        name: name.to_string(),
        expected: CONTROLLER_NAMES.join(", "),
    })?;
    Ok(Box::new(ThesisController::new(kind, thesis.clone())))
}

/// Gains and limits of the proportional baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProportionalParams {
    /// Turn rate per radian of heading error (1/s).
    pub k_heading: f64,
    /// Distance (m) inside which the forward speed ramps down linearly to zero.
    pub slow_radius: f64,
    /// Distance (m) at which a target counts as reached.
    pub arrive_radius: f64,
    /// Largest wheel speed commanded (m/s).
    pub max_wheel_speed: f64,
    /// Wheel base of the robots (m).
    pub wheel_base: f64,
    /// Drive backwards when the target is behind.
    pub allow_reverse: bool,
}

impl Default for ProportionalParams {
    fn default() -> Self {
        ProportionalParams {
            k_heading: 8.0,
            slow_radius: 0.12,
            arrive_radius: 0.01,
            max_wheel_speed: 1.6,
            wheel_base: 0.065,
            allow_reverse: true,
        }
    }
}

/// The proportional go-to controller (baseline, not a thesis algorithm).
#[derive(Debug, Clone, Default)]
pub struct ProportionalController {
    /// Parameters.
    pub params: ProportionalParams,
    obstacles: Vec<univector::Obstacle>,
}

impl ProportionalController {
    /// A controller with the given parameters.
    pub fn new(params: ProportionalParams) -> Self {
        ProportionalController {
            params,
            obstacles: Vec::new(),
        }
    }
}

impl MotionController for ProportionalController {
    fn name(&self) -> &str {
        "proportional"
    }

    fn set_obstacles(&mut self, obstacles: &[univector::Obstacle]) {
        self.obstacles.clear();
        self.obstacles.extend_from_slice(obstacles);
    }

    fn wheels(&mut self, robot: &TrackedRobot, intent: &Intent) -> WheelSpeeds {
        let p = &self.params;
        let theta = robot.pose.theta;
        let (v, omega) = match *intent {
            Intent::Stop => (0.0, 0.0),
            Intent::Wheels(w) => return w.saturated(p.max_wheel_speed),
            Intent::Face { angle } => (0.0, p.k_heading * angle_diff(angle, theta)),
            Intent::Navigate {
                target,
                guide,
                speed,
            } => {
                return navigate(
                    robot,
                    target,
                    guide,
                    speed,
                    p.wheel_base,
                    p.max_wheel_speed,
                    &self.obstacles,
                );
            }
            Intent::GoToPose { target, .. } | Intent::Shoot { ball: target, .. } => {
                return self.wheels(
                    robot,
                    &Intent::GoTo {
                        target,
                        speed: p.max_wheel_speed,
                    },
                )
            }
            Intent::GoTo { target, speed } => {
                let d = target - robot.pose.position();
                let dist = d.norm();
                if dist < p.arrive_radius {
                    (0.0, 0.0)
                } else {
                    let mut err = angle_diff(d.angle(), theta);
                    let mut dir = 1.0;
                    if p.allow_reverse && err.abs() > FRAC_PI_2 {
                        err = normalize_angle(err + PI);
                        dir = -1.0;
                    }
                    let ramp = (dist / p.slow_radius).min(1.0);
                    // Drive only as fast as the heading error allows: full speed when aligned,
                    // none when perpendicular.
                    let v = dir * speed.max(0.0) * ramp * err.cos().max(0.0);
                    (v, p.k_heading * err)
                }
            }
        };
        WheelSpeeds::from_unicycle(v, omega, p.wheel_base).saturated(p.max_wheel_speed)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;
    use robosoc_geom::{Pose, RobotId, Side};

    fn robot(x: f64, y: f64, theta: f64) -> TrackedRobot {
        TrackedRobot {
            id: RobotId::new(Side::Home, 1),
            pose: Pose::new(x, y, theta),
            vel: Vec2::ZERO,
            omega: 0.0,
            visible: true,
            missing_frames: 0,
            health: Default::default(),
        }
    }
    /// `set_obstacles` makes `Navigate` steer round a robot in the way (and the robot itself,
    /// in the list too, is not an obstacle to itself).
    #[test]
    fn navigate_steers_round_the_obstacles_it_is_given() {
        let intent = Intent::Navigate {
            target: Vec2::new(0.4, 0.0),
            guide: 0.0,
            speed: 1.0,
        };
        let me = robot(0.0, 0.0, 0.0);
        let blocker = univector::Obstacle {
            pos: Vec2::new(0.06, 0.01),
            vel: Vec2::ZERO,
        };
        let itself = univector::Obstacle {
            pos: Vec2::ZERO,
            vel: Vec2::ZERO,
        };
        for name in CONTROLLER_NAMES {
            let mut c = make_controller(
                name,
                &ProportionalParams::default(),
                &ThesisParams::default(),
            )
            .unwrap();
            c.set_obstacles(&[itself]);
            let free = c.wheels(&me, &intent);
            c.set_obstacles(&[itself, blocker]);
            let round = c.wheels(&me, &intent);
            // The blocker sits ahead and a little to the left: turn right (left wheel faster).
            assert!(
                round.left - round.right > free.left - free.right + 0.05,
                "{name}: {free:?} {round:?}"
            );
        }
    }

    /// Every controller answers `Navigate` with the univector follower on its own wheel base
    /// and limit: forward when lined up behind the target, turning towards the field when not.
    #[test]
    fn every_controller_navigates_by_the_univector_field() {
        let intent = Intent::Navigate {
            target: Vec2::new(0.4, 0.0),
            guide: 0.0,
            speed: 1.0,
        };
        for name in CONTROLLER_NAMES {
            let mut c = make_controller(
                name,
                &ProportionalParams::default(),
                &ThesisParams::default(),
            )
            .unwrap();
            let w = c.wheels(&robot(0.0, 0.0, 0.0), &intent);
            assert!(
                w.left > 0.3 && (w.left - w.right).abs() < 0.05,
                "{name}: {w:?}"
            );
            let w = c.wheels(&robot(0.0, 0.0, 1.2), &intent);
            assert!(w.left > w.right, "{name}: {w:?}");
        }
    }

    #[test]
    fn target_ahead_drives_forward_target_behind_reverses() {
        let mut c = ProportionalController::default();
        let ahead = Intent::GoTo {
            target: Vec2::new(1.0, 0.0),
            speed: 1.0,
        };
        let w = c.wheels(&robot(0.0, 0.0, 0.0), &ahead);
        assert!((w.left - 1.0).abs() < 1e-9 && (w.right - 1.0).abs() < 1e-9);
        let behind = Intent::GoTo {
            target: Vec2::new(-1.0, 0.0),
            speed: 1.0,
        };
        let w = c.wheels(&robot(0.0, 0.0, 0.0), &behind);
        assert!((w.left + 1.0).abs() < 1e-9 && (w.right + 1.0).abs() < 1e-9);
        // Target to the left: turn counter-clockwise (right wheel faster).
        let left = Intent::GoTo {
            target: Vec2::new(0.5, 0.5),
            speed: 1.0,
        };
        let w = c.wheels(&robot(0.0, 0.0, 0.0), &left);
        assert!(w.right > w.left);
    }

    proptest! {
        #[test]
        fn output_is_bounded_by_the_wheel_limit(
            x in -1.0f64..1.0, y in -1.0f64..1.0, th in -4.0f64..4.0,
            tx in -1.0f64..1.0, ty in -1.0f64..1.0, speed in 0.0f64..5.0,
        ) {
            let mut c = ProportionalController::default();
            let w = c.wheels(&robot(x, y, th), &Intent::GoTo { target: Vec2::new(tx, ty), speed });
            prop_assert!(w.left.abs() <= 1.6 + 1e-9 && w.right.abs() <= 1.6 + 1e-9);
        }
    }
}
