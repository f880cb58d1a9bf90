//! The tracking stage: turns each frame's detections into a [`TrackedWorld`] — pose and velocity
//! of every robot and the ball — for the strategy.
//!
//! Spec: `tracking.md` (thesis ch. 5 and App. B). The stage interface is [`Tracker`]; two
//! implementations are selectable by name ([`make_tracker`]):
//!
//! - `gh` ([`GhTracker`], the default): the thesis's g-h filters [eqs 5.4–5.9] (g-h-k with
//!   k > 0, eqs 5.18–5.21) per object, the angle variant for headings [§5.4], with start-up,
//!   coasting, an outlier gate, re-acquisition and identity keeping around them;
//! - `raw` ([`RawTracker`]): the last detection and a finite-difference velocity, no filtering —
//!   the baseline the thesis measures its filters against.
//!
//! [`filter`] holds the filters themselves and the gain formulas, [`predict`] the look-ahead
//! models [eqs 5.12, 5.13, 5.22] and [`intercept`] interception, line crossings and the
//! goalkeeper's target [§5.1, eq 5.15, Fig 5.2].

#![warn(missing_docs)]
#![forbid(unsafe_code)]

mod error;
pub mod filter;
pub mod intercept;
pub mod predict;
mod tracker;

pub use error::Error;
pub use filter::{AngleFilter, FilterParams, FilterValue, GhFilter, GhkFilter};
pub use tracker::{GhTracker, TrackConfig};

use robosoc_geom::{angle_diff, Pose, RobotId, Side, Vec2, FRAME_DT};
pub use robosoc_types::{DetectionFrame, TrackHealth, TrackedBall, TrackedRobot, TrackedWorld};

/// Tracking stages that can be chosen by name.
pub const TRACKER_NAMES: [&str; 2] = ["gh", "raw"];

/// The tracking stage called `name` (`gh` or `raw`).
pub fn make_tracker(name: &str, cfg: &TrackConfig) -> Result<Box<dyn Tracker>, Error> {
    match name {
        "gh" => Ok(Box::new(GhTracker::new(cfg.clone()))),
        "raw" => Ok(Box::new(RawTracker::new())),
        _ => Err(Error::UnknownName {
            kind: "tracking",
            name: name.to_string(),
            expected: TRACKER_NAMES.join(", "),
        }),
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
                        health: TrackHealth::Tracking,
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
            r.health = if r.visible {
                TrackHealth::Tracking
            } else {
                TrackHealth::Coasting
            };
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
                            health: TrackHealth::Tracking,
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
                        health: TrackHealth::Tracking,
                    },
                    frame,
                ),
            });
        } else if let Some((b, last)) = &mut self.ball {
            b.visible = false;
            b.missing_frames = frame.saturating_sub(*last) as u32;
            b.health = TrackHealth::Coasting;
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
    use robosoc_types::{DetectionBall, DetectionRobot};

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
        let v = w.to_team_frame(robosoc_geom::TeamFrame::new(
            robosoc_geom::Direction::NegativeX,
        ));
        assert!((v.robots[0].pose.x + 0.2).abs() < 1e-12);
        assert!((v.ball.unwrap().pos.y + 0.5).abs() < 1e-12);
    }
}
