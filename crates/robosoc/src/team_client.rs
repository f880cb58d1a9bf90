//! One team's strategy server on an outside world: detections in (FIRASim's `Environment`,
//! SSL-Vision, robosoc's vision nodes) → tracking → strategy → motion → wheel commands out
//! (FIRASim, the radio). The same stages the match loop runs (spec `system.md` §1.3), without
//! a simulator of our own; the team's robots are the detections' home robots.

use robosoc_geom::{Direction, FieldGeometry, RobotId, Side, TeamFrame, Vec2, WheelSpeeds};
use robosoc_motion::{make_controller, MotionController};
use robosoc_play::{make_strategy, GameEvent, Strategy, TeamContext};
use robosoc_track::{make_tracker, TrackedWorld, Tracker};
use robosoc_vision::DetectionFrame;

use crate::config::MatchConfig;

/// One robot's command for a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamCommand {
    /// Robot number.
    pub number: u8,
    /// Rim speeds (m/s).
    pub wheels: WheelSpeeds,
    /// The behaviour state path that decided it.
    pub state_path: String,
}

/// Tracking, strategy and motion for one team.
pub struct TeamRunner {
    tracker: Box<dyn Tracker>,
    strategy: Box<dyn Strategy>,
    motion: Box<dyn MotionController>,
    frame: TeamFrame,
    field: FieldGeometry,
    robots: Vec<RobotId>,
    robot_size: f64,
    ball_radius: f64,
    last_ball: Option<Vec2>,
    last_tracked: Option<TrackedWorld>,
    /// Frames decided.
    pub frames: u64,
    /// Times the world jumped (a teleport by a referee or simulator) and the team was reset.
    pub resets: u64,
}

impl TeamRunner {
    /// A team playing `strategy` with the stages of `cfg` (tracking, motion controller and
    /// their parameters), `robots` strong, attacking `attack`.
    pub fn new(
        cfg: &MatchConfig,
        strategy: &str,
        robots: usize,
        attack: Direction,
        field: FieldGeometry,
    ) -> Result<Self, String> {
        let mut s = make_strategy(strategy).map_err(|e| e.to_string())?;
        if let Some(p) = &cfg.home_params {
            s.set_params_toml(&p.to_toml())?;
        }
        Ok(TeamRunner {
            tracker: make_tracker(&cfg.tracking, &cfg.tracker)?,
            strategy: s,
            motion: make_controller(&cfg.controller, &cfg.motion, &cfg.controllers)?,
            frame: TeamFrame::new(attack),
            field,
            robots: (0..robots as u8)
                .map(|k| RobotId::new(Side::Home, k))
                .collect(),
            robot_size: cfg.physics.robot.size,
            ball_radius: cfg.physics.ball.radius,
            last_ball: None,
            last_tracked: None,
            frames: 0,
            resets: 0,
        })
    }

    /// The field played on.
    pub fn field(&self) -> &FieldGeometry {
        &self.field
    }

    /// Replaces the field (an outside simulator announced another size).
    pub fn set_field(&mut self, field: FieldGeometry) {
        self.field = field;
    }

    /// The direction the team attacks.
    pub fn attack(&self) -> Direction {
        self.frame.attack
    }

    /// Changes the direction the team attacks (teams change ends).
    pub fn set_attack(&mut self, attack: Direction) {
        if attack != self.frame.attack {
            self.frame = TeamFrame::new(attack);
            self.reset();
        }
    }

    /// Forgets tracks and behaviour states (after robots and ball were moved by hand).
    pub fn reset(&mut self) {
        self.tracker.reset();
        self.strategy.reset();
        self.last_ball = None;
        self.resets += 1;
    }

    /// Tells the strategy what the referee decided.
    pub fn on_event(&mut self, e: GameEvent) {
        self.strategy.on_event(e);
    }

    /// The tracked world after the last frame, in world coordinates.
    pub fn track(&mut self, det: &DetectionFrame) -> TrackedWorld {
        // A ball that jumps further than it can roll in a frame was placed by hand: the old
        // tracks would see impossible motion, so start over.
        if let (Some(b), Some(prev)) = (det.balls.first(), self.last_ball) {
            if Vec2::new(b.x, b.y).distance(prev) > 0.25 {
                self.reset();
            }
        }
        self.last_ball = det.balls.first().map(|b| Vec2::new(b.x, b.y));
        let t = self.tracker.update(det);
        self.last_tracked = Some(t.clone());
        t
    }

    /// The tracked world of the last frame (world coordinates).
    pub fn last_tracked(&self) -> Option<&TrackedWorld> {
        self.last_tracked.as_ref()
    }

    /// The strategy's name.
    pub fn strategy_name(&self) -> &str {
        self.strategy.name()
    }

    /// The tracker's name.
    pub fn tracker_name(&self) -> &str {
        self.tracker.name()
    }

    /// Decides every robot's wheel speeds for one frame of detections.
    pub fn step(&mut self, det: &DetectionFrame) -> Vec<TeamCommand> {
        let tracked = self.track(det);
        self.decide(&tracked)
    }

    /// Decides every robot's wheel speeds from a tracked world (world coordinates).
    pub fn decide(&mut self, tracked: &TrackedWorld) -> Vec<TeamCommand> {
        self.frames += 1;
        let view = tracked.to_team_frame(self.frame);
        let ctx = TeamContext {
            side: Side::Home,
            world: &view,
            field: &self.field,
            robots: &self.robots,
            robot_size: self.robot_size,
            ball_radius: self.ball_radius,
        };
        let decisions = self.strategy.decide(&ctx);
        let mut out: Vec<TeamCommand> = decisions
            .into_iter()
            .map(|d| TeamCommand {
                number: d.id.number,
                wheels: match view.robot(d.id) {
                    Some(r) => self.motion.wheels(r, &d.intent),
                    None => WheelSpeeds::STOP,
                },
                state_path: d.state_path,
            })
            .collect();
        for id in &self.robots {
            if !out.iter().any(|c| c.number == id.number) {
                out.push(TeamCommand {
                    number: id.number,
                    wheels: WheelSpeeds::STOP,
                    state_path: "Unseen".into(),
                });
            }
        }
        out.sort_by_key(|c| c.number);
        out
    }

    /// Stop commands for every robot (link loss, STOP and HALT).
    pub fn stop_all(&self) -> Vec<TeamCommand> {
        self.robots
            .iter()
            .map(|id| TeamCommand {
                number: id.number,
                wheels: WheelSpeeds::STOP,
                state_path: "Stopped".into(),
            })
            .collect()
    }
}
