//! One team's half of the 60 Hz loop (spec `system.md` §1.3): tracking → strategy → motion, with
//! the team's own strategy, parameter set, motion controller and stop policy.
//!
//! There is exactly one implementation of it, [`TeamPipeline`], used by the match loop (which
//! tracks once for both teams and hands each pipeline the tracked world), by `robosoc play`
//! (our team on FIRASim or SSL-Vision, tracking its own detections) and by `sim serve`'s
//! built-in teams.
//!
//! Stop policy: every robot of the team gets a command every frame. A robot the strategy made
//! no decision for, or that the tracked world does not hold, is stopped (state path `Unseen`);
//! a halted team (STOP, HALT, link loss) stops every robot.

use robosoc_geom::{Direction, FieldGeometry, Pose, RobotId, Side, TeamFrame, Vec2, WheelSpeeds};
use robosoc_motion::{make_controller, MotionController, ProportionalParams, ThesisParams};
use robosoc_play::placement::AutoPlacement;
use robosoc_play::{make_strategy, GameEvent, Strategy, TeamContext};
use robosoc_track::{make_tracker, Tracker};
use robosoc_types::{Decision, DetectionFrame, Intent, TrackedWorld};

use std::time::Instant;

use crate::config::{MatchConfig, TeamConfig};
use crate::{Error, Result};

/// One robot's command for a frame.
#[derive(Debug, Clone, PartialEq)]
pub struct TeamCommand {
    /// The robot.
    pub id: RobotId,
    /// Rim speeds (m/s).
    pub wheels: WheelSpeeds,
    /// What the strategy asked for (team frame).
    pub intent: Intent,
    /// The behaviour state path that decided it.
    pub state_path: String,
}

/// What the team is doing this frame.
#[derive(Debug, Clone, Copy)]
pub enum Mode<'a> {
    /// Normal play: the strategy decides.
    Play,
    /// The referee runs a `robots` placement: Table 4.7's auto placement drives each robot to
    /// its target (world frame), inside `bounds` (team frame), avoiding every other robot and
    /// the ball.
    Placement {
        /// Each robot's target pose (world frame); other teams' targets are ignored.
        targets: &'a [(RobotId, Pose)],
        /// The area the robots must stay in (team frame, min and max corners).
        bounds: (Vec2, Vec2),
    },
    /// Stopped by the referee (STOP, HALT) or by link loss: every robot stops.
    Halted,
}

/// Tracking, strategy and motion for one team.
pub struct TeamPipeline {
    side: Side,
    robots: Vec<RobotId>,
    tracker: Option<Box<dyn Tracker>>,
    strategy: Box<dyn Strategy>,
    params: Option<robosoc_play::StbcParams>,
    motion: Box<dyn MotionController>,
    controller: String,
    proportional: ProportionalParams,
    motion_params: ThesisParams,
    frame: TeamFrame,
    field: FieldGeometry,
    robot_size: f64,
    ball_radius: f64,
    placer: Option<AutoPlacement>,
    /// The set piece the team was last told of, told again when play resumes.
    set_piece: Option<GameEvent>,
    last_ball: Option<Vec2>,
    last_tracked: Option<TrackedWorld>,
    frames: u64,
    resets: u64,
    timing: (f64, f64),
}

/// How a pipeline gets its tracked world.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Tracking {
    /// It tracks its own detections ([`TeamPipeline::track`]), as a team on an outside world.
    Own,
    /// Someone else tracks and hands it the world ([`TeamPipeline::decide`]), as the match loop
    /// does for both teams from one vision.
    Shared,
}

impl TeamPipeline {
    /// The pipeline of the team `team` of `cfg` (its strategy, parameter set and controller),
    /// whose robots carry `side` in the worlds it is given, `robots` strong, attacking
    /// `attack` on `field`.
    pub fn new(
        cfg: &MatchConfig,
        team: &TeamConfig,
        side: Side,
        robots: usize,
        attack: Direction,
        field: FieldGeometry,
        tracking: Tracking,
    ) -> Result<Self> {
        let mut strategy = make_strategy(&team.strategy).map_err(|e| e.to_string())?;
        if let Some(p) = &team.params {
            strategy
                .set_params_toml(&p.to_toml())
                .map_err(|e| Error::Invalid(format!("{side} parameters: {e}")))?;
        }
        let controller = cfg.controller_for(team).to_string();
        let tracker = match tracking {
            Tracking::Own => Some(make_tracker(&cfg.tracking, &cfg.tracker)?),
            Tracking::Shared => None,
        };
        Ok(TeamPipeline {
            side,
            robots: (0..robots as u8).map(|k| RobotId::new(side, k)).collect(),
            tracker,
            strategy,
            params: team.params.clone(),
            motion: make_controller(&controller, &cfg.motion, &cfg.controllers)?,
            controller,
            proportional: cfg.motion.clone(),
            motion_params: cfg.controllers.clone(),
            frame: TeamFrame::new(attack),
            field,
            robot_size: cfg.physics.robot.size,
            ball_radius: cfg.physics.ball.radius,
            placer: None,
            set_piece: None,
            last_ball: None,
            last_tracked: None,
            frames: 0,
            resets: 0,
            timing: (0.0, 0.0),
        })
    }

    /// Replaces the strategy with one built elsewhere (experiments, tests); the team's
    /// parameter set carries over when the strategy takes one.
    pub fn set_strategy(&mut self, mut strategy: Box<dyn Strategy>) {
        if let Some(p) = &self.params {
            // Strategies without parameters refuse them; that is not an error here.
            let _ = strategy.set_params_toml(&p.to_toml());
        }
        self.strategy = strategy;
        self.placer = None;
    }

    /// The side the team's robots carry in the worlds it is given.
    pub fn side(&self) -> Side {
        self.side
    }

    /// The team's robots.
    pub fn robots(&self) -> &[RobotId] {
        &self.robots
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

    /// The team's frame (own goal at -x).
    pub fn team_frame(&self) -> TeamFrame {
        self.frame
    }

    /// Changes the direction the team attacks (teams change ends); a team with its own tracking
    /// starts over.
    pub fn set_attack(&mut self, attack: Direction) {
        if attack != self.frame.attack {
            self.frame = TeamFrame::new(attack);
            if self.tracker.is_some() {
                self.reset();
            }
        }
    }

    /// Forgets tracks and behaviour states (after robots and ball were moved by hand).
    pub fn reset(&mut self) {
        if let Some(t) = self.tracker.as_mut() {
            t.reset();
        }
        self.strategy.reset();
        self.last_ball = None;
        self.resets += 1;
    }

    /// Forgets behaviour states only (the match loop resets its shared tracker itself).
    pub fn reset_strategy(&mut self) {
        self.strategy.reset();
    }

    /// Tells the strategy what the referee decided. Play resumes after a reset (the end of a
    /// `robots` placement, GAME_ON in the league), which forgot the set piece: the strategy is
    /// told it again first, so its plan for the restart (its penalty aim, its first action)
    /// knows which one it is.
    pub fn on_event(&mut self, e: GameEvent) {
        if e.is_set_piece() {
            self.set_piece = Some(e);
        } else if e == GameEvent::PlayResumes {
            if let Some(piece) = self.set_piece.take() {
                self.strategy.on_event(piece);
            }
        }
        self.strategy.on_event(e);
    }

    /// The strategy's set-piece plan as it stands now.
    pub fn placer(&self) -> std::sync::Arc<dyn robosoc_play::setpiece::Placer> {
        self.strategy.placer()
    }

    /// The strategy's name.
    pub fn strategy_name(&self) -> &str {
        self.strategy.name()
    }

    /// The tracker's name (`shared` when the pipeline is handed its world).
    pub fn tracker_name(&self) -> &str {
        self.tracker.as_ref().map(|t| t.name()).unwrap_or("shared")
    }

    /// The motion controller's name.
    pub fn controller_name(&self) -> &str {
        &self.controller
    }

    /// The motion controller's short name for logs.
    pub fn motion_name(&self) -> &str {
        self.motion.name()
    }

    /// The team's parameter set, when it has one.
    pub fn params(&self) -> Option<&robosoc_play::StbcParams> {
        self.params.as_ref()
    }

    /// The strategy's current parameter set as TOML (empty for strategies without one).
    pub fn params_toml(&self) -> String {
        self.strategy.params_toml()
    }

    /// Replaces the parameter set while playing; the team's machines keep their states.
    pub fn set_params_toml(&mut self, toml: &str) -> Result<()> {
        self.strategy.set_params_toml(toml)?;
        self.params = Some(robosoc_play::StbcParams::from_toml(toml)?);
        Ok(())
    }

    /// The thesis controllers' parameters in use.
    pub fn motion_params(&self) -> &ThesisParams {
        &self.motion_params
    }

    /// Rebuilds the motion controller with new thesis parameters, at this frame boundary.
    pub fn set_motion_params(&mut self, params: ThesisParams) -> Result<()> {
        params.profile.validate()?;
        self.motion = make_controller(&self.controller, &self.proportional, &params)?;
        self.motion_params = params;
        Ok(())
    }

    /// Frames decided.
    pub fn frames(&self) -> u64 {
        self.frames
    }

    /// Times the world jumped (a teleport by a referee or simulator) and the team was reset.
    pub fn resets(&self) -> u64 {
        self.resets
    }

    /// Tracks one frame of detections with the team's own tracker (world coordinates).
    ///
    /// A ball that jumps further than it can roll in a frame was placed by hand: the old tracks
    /// would see impossible motion, so the team starts over.
    pub fn track(&mut self, det: &DetectionFrame) -> TrackedWorld {
        if let (Some(b), Some(prev)) = (det.balls.first(), self.last_ball) {
            if Vec2::new(b.x, b.y).distance(prev) > 0.25 {
                self.reset();
            }
        }
        self.last_ball = det.balls.first().map(|b| Vec2::new(b.x, b.y));
        let t = match self.tracker.as_mut() {
            Some(tr) => tr.update(det),
            None => TrackedWorld::default(),
        };
        self.last_tracked = Some(t.clone());
        t
    }

    /// The tracked world of the last frame this pipeline tracked (world coordinates).
    pub fn last_tracked(&self) -> Option<&TrackedWorld> {
        self.last_tracked.as_ref()
    }

    /// Tracks one frame of detections and decides every robot's command.
    pub fn step(&mut self, det: &DetectionFrame, mode: Mode<'_>) -> Vec<TeamCommand> {
        let tracked = self.track(det);
        self.decide(&tracked, mode)
    }

    /// Decides every robot's command from a tracked world (world coordinates): the strategy (or
    /// the auto placement) in the team's frame, then the motion controller, then the stop
    /// policy.
    pub fn decide(&mut self, tracked: &TrackedWorld, mode: Mode<'_>) -> Vec<TeamCommand> {
        self.frames += 1;
        let started = Instant::now();
        let view = tracked.to_team_frame(self.frame);
        let (decisions, unseen) = match mode {
            Mode::Halted => return self.stop_all(),
            Mode::Play => {
                self.placer = None;
                let ctx = TeamContext {
                    side: self.side,
                    world: &view,
                    field: &self.field,
                    robots: &self.robots,
                    robot_size: self.robot_size,
                    ball_radius: self.ball_radius,
                };
                (self.strategy.decide(&ctx), "Unseen")
            }
            Mode::Placement { targets, bounds } => (
                self.place(&view, targets, bounds),
                "Referee/AutoPlacement/Unseen",
            ),
        };
        let decided = Instant::now();
        // Every robot on the field is an obstacle for `Navigate` (each controller leaves out
        // the robot it is steering); only built on a frame that navigates.
        if decisions
            .iter()
            .any(|d| matches!(d.intent, Intent::Navigate { .. }))
        {
            let obstacles: Vec<robosoc_motion::univector::Obstacle> = view
                .robots
                .iter()
                .map(|r| robosoc_motion::univector::Obstacle {
                    pos: r.pose.position(),
                    vel: r.vel,
                })
                .collect();
            self.motion.set_obstacles(&obstacles);
        }
        let mut out: Vec<TeamCommand> = decisions
            .into_iter()
            .map(|d| TeamCommand {
                id: d.id,
                wheels: match view.robot(d.id) {
                    Some(r) => self.motion.wheels(r, &d.intent),
                    None => WheelSpeeds::STOP,
                },
                intent: d.intent,
                state_path: d.state_path,
            })
            .collect();
        for &id in &self.robots {
            if !out.iter().any(|c| c.id == id) {
                out.push(TeamCommand {
                    id,
                    wheels: WheelSpeeds::STOP,
                    intent: Intent::Stop,
                    state_path: unseen.into(),
                });
            }
        }
        self.timing = (
            decided.duration_since(started).as_secs_f64(),
            decided.elapsed().as_secs_f64(),
        );
        out
    }

    /// Seconds the last [`TeamPipeline::decide`] spent in the strategy and in the motion
    /// controller (diagnostics only: the wall clock never changes a decision).
    pub fn last_timing(&self) -> (f64, f64) {
        self.timing
    }

    /// Stop commands for every robot (link loss, STOP and HALT).
    pub fn stop_all(&self) -> Vec<TeamCommand> {
        self.robots
            .iter()
            .map(|&id| TeamCommand {
                id,
                wheels: WheelSpeeds::STOP,
                intent: Intent::Stop,
                state_path: "Stopped".into(),
            })
            .collect()
    }

    /// The team's decisions during a `robots` placement: Table 4.7's auto placement to the
    /// referee's targets, avoiding every other robot and the ball.
    fn place(
        &mut self,
        view: &TrackedWorld,
        targets: &[(RobotId, Pose)],
        bounds: (Vec2, Vec2),
    ) -> Vec<Decision> {
        let placer = self.placer.get_or_insert_with(|| self.strategy.placement());
        placer.bounds = Some(bounds);
        let own: Vec<(RobotId, Pose)> = self
            .robots
            .iter()
            .filter_map(|&id| view.robot(id).map(|r| (id, r.pose)))
            .collect();
        let team_targets: Vec<(RobotId, Pose)> = targets
            .iter()
            .filter(|(id, _)| id.side == self.side)
            .map(|&(id, p)| (id, self.frame.pose_to_team(p)))
            .collect();
        let others: Vec<Vec2> = view
            .robots
            .iter()
            .filter(|r| r.id.side != self.side)
            .map(|r| r.pose.position())
            .chain(view.ball.map(|b| b.pos))
            .collect();
        let mut out = placer.step(&own, &team_targets, &others);
        for d in &mut out {
            d.state_path = format!("Referee/{}", d.state_path);
        }
        out
    }
}
