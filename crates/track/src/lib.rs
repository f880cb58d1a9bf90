//! The tracking stage: turns each frame's detections into a [`TrackedWorld`] — pose and velocity
//! of every robot and the ball — for the strategy.
//!
//! Spec: `tracking.md` (thesis ch. 5, App. B). This crate defines the stage interface
//! ([`Tracker`]) and the [`RawTracker`] baseline: the last detection as the estimate and a
//! finite-difference velocity, with no filtering at all. It is the reference the thesis's
//! g-h filters are measured against, and stays selectable as `raw`.

#![warn(missing_docs)]

use robosoc_geom::{angle_diff, Pose, RobotId, Side, TeamFrame, Vec2, FRAME_DT};
use robosoc_vision::DetectionFrame;
use serde::{Deserialize, Serialize};

/// Estimated state of one robot.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackedRobot {
    /// Identity.
    pub id: RobotId,
    /// Estimated pose.
    pub pose: Pose,
    /// Estimated velocity (m/s).
    pub vel: Vec2,
    /// Estimated angular velocity (rad/s).
    pub omega: f64,
    /// True when a detection updated the track this frame.
    pub visible: bool,
    /// Frames since the last detection (0 when visible).
    pub missing_frames: u32,
}

/// Estimated state of the ball.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct TrackedBall {
    /// Estimated position (m).
    pub pos: Vec2,
    /// Estimated velocity (m/s).
    pub vel: Vec2,
    /// True when a detection updated the track this frame.
    pub visible: bool,
    /// Frames since the last detection (0 when visible).
    pub missing_frames: u32,
}

/// The tracking stage's output for one frame, in world coordinates.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct TrackedWorld {
    /// Frame number.
    pub frame: u64,
    /// Time of the underlying capture (s).
    pub time: f64,
    /// Every robot that has been seen at least once.
    pub robots: Vec<TrackedRobot>,
    /// The ball, once it has been seen.
    pub ball: Option<TrackedBall>,
}

impl TrackedWorld {
    /// One robot's estimate.
    pub fn robot(&self, id: RobotId) -> Option<&TrackedRobot> {
        self.robots.iter().find(|r| r.id == id)
    }

    /// The same world seen through a team frame (own goal at -x).
    pub fn to_team_frame(&self, frame: TeamFrame) -> TrackedWorld {
        TrackedWorld {
            frame: self.frame,
            time: self.time,
            robots: self
                .robots
                .iter()
                .map(|r| TrackedRobot {
                    pose: frame.pose_to_team(r.pose),
                    vel: frame.vector_to_team(r.vel),
                    ..*r
                })
                .collect(),
            ball: self.ball.map(|b| TrackedBall {
                pos: frame.point_to_team(b.pos),
                vel: frame.vector_to_team(b.vel),
                ..b
            }),
        }
    }
}

/// The tracking stage: one call per frame, in frame order.
pub trait Tracker: Send {
    /// Short name for logs and reports (e.g. `raw`).
    fn name(&self) -> &str;
    /// Updates the estimates with one frame's detections.
    fn update(&mut self, detections: &DetectionFrame) -> TrackedWorld;
    /// Forgets all state (after the referee teleports everything).
    fn reset(&mut self);
}

/// No filter: the estimate is the latest detection; velocity is the difference to the previous
/// detection divided by the time between them. A missing object keeps its last estimate.
#[derive(Debug, Clone, Default)]
pub struct RawTracker {
    robots: Vec<(TrackedRobot, u64)>,
    ball: Option<(TrackedBall, u64)>,
}

impl RawTracker {
    /// A tracker with no history.
    pub fn new() -> Self {
        Self::default()
    }

    fn update_robot(&mut self, id: RobotId, pose: Pose, frame: u64) {
        match self.robots.iter_mut().find(|(r, _)| r.id == id) {
            Some((r, last)) => {
                let dt = (frame.saturating_sub(*last)).max(1) as f64 * FRAME_DT;
                let p = pose.position();
                r.vel = (p - r.pose.position()) * (1.0 / dt);
                r.omega = angle_diff(pose.theta, r.pose.theta) / dt;
                r.pose = pose;
                r.visible = true;
                r.missing_frames = 0;
                *last = frame;
            }
            None => {
                self.robots.push((
                    TrackedRobot {
                        id,
                        pose,
                        vel: Vec2::ZERO,
                        omega: 0.0,
                        visible: true,
                        missing_frames: 0,
                    },
                    frame,
                ));
                self.robots.sort_by_key(|(r, _)| r.id);
            }
        }
    }
}

impl Tracker for RawTracker {
    fn name(&self) -> &str {
        "raw"
    }

    fn update(&mut self, det: &DetectionFrame) -> TrackedWorld {
        let frame = det.frame_number;
        for (r, _) in &mut self.robots {
            r.visible = false;
        }
        for side in [Side::Home, Side::Away] {
            for d in det.robots(side) {
                let (Some(number), Some(theta)) = (d.robot_id, d.orientation) else {
                    continue;
                };
                let id = RobotId::new(side, number as u8);
                self.update_robot(id, Pose::new(d.x, d.y, theta), frame);
            }
        }
        for (r, last) in &mut self.robots {
            r.missing_frames = frame.saturating_sub(*last) as u32;
        }
        if let Some(b) = det.balls.first() {
            let p = Vec2::new(b.x, b.y);
            self.ball = Some(match self.ball {
                Some((prev, last)) => {
                    let dt = (frame.saturating_sub(last)).max(1) as f64 * FRAME_DT;
                    (
                        TrackedBall {
                            pos: p,
                            vel: (p - prev.pos) * (1.0 / dt),
                            visible: true,
                            missing_frames: 0,
                        },
                        frame,
                    )
                }
                None => (
                    TrackedBall {
                        pos: p,
                        vel: Vec2::ZERO,
                        visible: true,
                        missing_frames: 0,
                    },
                    frame,
                ),
            });
        } else if let Some((b, last)) = &mut self.ball {
            b.visible = false;
            b.missing_frames = frame.saturating_sub(*last) as u32;
        }
        TrackedWorld {
            frame,
            time: det.t_capture,
            robots: self.robots.iter().map(|(r, _)| *r).collect(),
            ball: self.ball.map(|(b, _)| b),
        }
    }

    fn reset(&mut self) {
        self.robots.clear();
        self.ball = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robosoc_vision::{DetectionBall, DetectionRobot};

    fn det(frame: u64, x: f64, theta: f64, with_ball: bool) -> DetectionFrame {
        DetectionFrame {
            frame_number: frame,
            t_capture: frame as f64 * FRAME_DT,
            robots_home: vec![DetectionRobot {
                confidence: 1.0,
                robot_id: Some(1),
                x,
                y: 0.0,
                orientation: Some(theta),
                pixel_x: 0.0,
                pixel_y: 0.0,
                height: 0.075,
            }],
            balls: if with_ball {
                vec![DetectionBall {
                    confidence: 1.0,
                    area: 0,
                    x,
                    y: 0.5,
                    z: 0.02,
                    pixel_x: 0.0,
                    pixel_y: 0.0,
                }]
            } else {
                vec![]
            },
            ..Default::default()
        }
    }

    #[test]
    fn finite_difference_velocity_and_wrapping() {
        let mut t = RawTracker::new();
        t.update(&det(0, 0.0, 3.1, true));
        let w = t.update(&det(1, 0.01, -3.1, true));
        let r = w.robots[0];
        assert!((r.vel.x - 0.6).abs() < 1e-9);
        // 3.1 → -3.1 rad is a +0.083 rad turn across ±π, not -6.2 rad.
        assert!((r.omega - (2.0 * std::f64::consts::PI - 6.2) * 60.0).abs() < 1e-6);
        // A missing frame: the estimate holds and the gap is counted; the next velocity spans it.
        let w = t.update(&det(2, 0.0, 0.0, false));
        assert!(!w.ball.unwrap().visible);
        let w = t.update(&det(3, 0.03, -3.1, true));
        assert!((w.ball.unwrap().vel.x - 0.02 / (2.0 * FRAME_DT)).abs() < 1e-9);
    }

    #[test]
    fn team_frame_view() {
        let mut t = RawTracker::new();
        let w = t.update(&det(0, 0.2, 0.0, true));
        let v = w.to_team_frame(TeamFrame::new(robosoc_geom::Direction::NegativeX));
        assert!((v.robots[0].pose.x + 0.2).abs() < 1e-12);
        assert!((v.ball.unwrap().pos.y + 0.5).abs() < 1e-12);
    }
}
