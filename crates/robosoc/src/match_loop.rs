//! The 60 Hz match loop: camera frame → vision → tracking → strategy → motion → wheel commands
//! → simulator → referee, every stage behind its trait (spec `system.md` §1.3).

use image::RgbImage;
use robosoc_geom::{RobotId, Side, WorldState, FRAME_DT};
use robosoc_log::{proto, TrajectoryHasher};
use robosoc_motion::{make_controller, MotionController};
use robosoc_play::placement::AutoPlacement;
use robosoc_play::{make_strategy, Decision, GameEvent, Strategy, TeamContext};
use robosoc_sim::{Camera, Referee, RefereeEvent, RefereeEventKind, Score, Simulator};
use robosoc_track::{make_tracker, TrackedWorld, Tracker};
use robosoc_vision::{IdealVision, Prediction, Vision, VisionInput};
use serde::Serialize;
use std::time::{Duration, Instant};

use crate::config::{MatchConfig, VisionKind};
use crate::record;
use crate::timing::{FrameTimings, TimingStats, TimingSummary};

struct TeamSlot {
    side: Side,
    strategy: Box<dyn Strategy>,
    motion: Box<dyn MotionController>,
    /// The motion controller's name and its thesis parameters (changeable while playing).
    controller: String,
    motion_params: robosoc_motion::ThesisParams,
    robots: Vec<RobotId>,
    /// The team's auto placement while the referee runs a `robots` placement.
    placer: Option<AutoPlacement>,
}

/// A match in progress.
pub struct Match {
    cfg: MatchConfig,
    sim: Simulator,
    referee: Referee,
    camera: Camera,
    image: RgbImage,
    vision: Box<dyn Vision>,
    tracker: Box<dyn Tracker>,
    teams: [TeamSlot; 2],
    previous_truth: Option<WorldState>,
    predictions: Vec<Prediction>,
    events: Vec<RefereeEvent>,
    pending_events: Vec<RefereeEvent>,
    timings: TimingStats,
    hasher: TrajectoryHasher,
    frames_total: u64,
    started: Option<Instant>,
    wall: Duration,
}

/// What a finished (or stopped) match reports.
#[derive(Debug, Clone, Serialize)]
pub struct MatchSummary {
    /// Home team name.
    pub home: String,
    /// Away team name.
    pub away: String,
    /// Field preset.
    pub field: String,
    /// Seed.
    pub seed: u64,
    /// Vision stage.
    pub vision: String,
    /// Frames played.
    pub frames: u64,
    /// Simulated seconds played.
    pub duration_s: f64,
    /// Final score.
    pub score: ScoreJson,
    /// Hash of the ground-truth trajectories (same seed → same hash).
    pub trajectory_hash: String,
    /// Every referee event, in order.
    pub events: Vec<EventJson>,
    /// Stage timings.
    pub timing: TimingSummary,
}

/// Score in reports.
#[derive(Debug, Clone, Copy, Serialize, PartialEq, Eq)]
pub struct ScoreJson {
    /// Home goals.
    pub home: u32,
    /// Away goals.
    pub away: u32,
}

impl From<Score> for ScoreJson {
    fn from(s: Score) -> Self {
        ScoreJson {
            home: s.home,
            away: s.away,
        }
    }
}

/// A referee event in reports.
#[derive(Debug, Clone, Serialize)]
pub struct EventJson {
    /// Frame.
    pub frame: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Kind.
    pub kind: String,
    /// Human-readable line.
    pub description: String,
}

impl Match {
    /// Builds every stage from the configuration.
    pub fn new(cfg: MatchConfig) -> Result<Self, String> {
        cfg.validate()?;
        let field = cfg.field_geometry()?;
        let n = cfg.team_size();
        let robots: Vec<RobotId> = [Side::Home, Side::Away]
            .iter()
            .flat_map(|&s| (0..n as u8).map(move |k| RobotId::new(s, k)))
            .collect();
        let sim = Simulator::new(field.clone(), cfg.physics.clone(), &robots);
        let camera = crate::vision_tools::camera(&cfg)?;
        let vision: Box<dyn Vision> = match cfg.vision.kind {
            VisionKind::Ideal => Box::new(IdealVision::new(cfg.vision.ideal.clone(), cfg.seed)?),
            VisionKind::Camera => Box::new(crate::vision_tools::camera_vision(&cfg)?),
            VisionKind::SslVision => Box::new(crate::ssl_vision::SslVisionSource::new(
                &cfg.vision.ssl_vision,
            )?),
            VisionKind::Nodes => Box::new(crate::distributed::MergedVision::new(&cfg)?),
        };
        let tracker: Box<dyn Tracker> = make_tracker(&cfg.tracking, &cfg.tracker)?;
        let slot = |side: Side, name: &str| -> Result<TeamSlot, String> {
            let (controller, params) = match side {
                Side::Home => (&cfg.home_controller, &cfg.home_params),
                Side::Away => (&cfg.away_controller, &cfg.away_params),
            };
            let controller = controller.as_ref().unwrap_or(&cfg.controller);
            let mut strategy = make_strategy(name).map_err(|e| e.to_string())?;
            if let Some(p) = params {
                strategy
                    .set_params_toml(&p.to_toml())
                    .map_err(|e| format!("{side} parameters: {e}"))?;
            }
            Ok(TeamSlot {
                side,
                strategy,
                motion: make_controller(controller, &cfg.motion, &cfg.controllers)?,
                controller: controller.clone(),
                motion_params: cfg.controllers.clone(),
                robots: robots.iter().copied().filter(|r| r.side == side).collect(),
                placer: None,
            })
        };
        let teams = [slot(Side::Home, &cfg.home)?, slot(Side::Away, &cfg.away)?];
        let image = RgbImage::new(cfg.camera.width, cfg.camera.height);
        let mut m = Match {
            frames_total: cfg.frames(),
            sim,
            referee: Referee::new(cfg.referee.clone()),
            camera,
            image,
            vision,
            tracker,
            teams,
            previous_truth: None,
            predictions: Vec::new(),
            events: Vec::new(),
            pending_events: Vec::new(),
            timings: TimingStats::new(),
            hasher: TrajectoryHasher::new(),
            started: None,
            wall: Duration::ZERO,
            cfg,
        };
        let start = m.referee.start(&mut m.sim);
        m.pending_events = start.clone();
        m.events = start;
        Ok(m)
    }

    /// The configuration.
    pub fn config(&self) -> &MatchConfig {
        &self.cfg
    }

    /// Frames the match will play.
    pub fn frames_total(&self) -> u64 {
        self.frames_total
    }

    /// Frames played so far.
    pub fn frame(&self) -> u64 {
        self.sim.frame()
    }

    /// True when every frame has been played or the referee blew full time.
    pub fn finished(&self) -> bool {
        self.sim.frame() >= self.frames_total || self.referee.finished()
    }

    /// Current score.
    pub fn score(&self) -> Score {
        self.referee.score()
    }

    /// The simulator (for experiments and tests).
    pub fn simulator(&mut self) -> &mut Simulator {
        &mut self.sim
    }

    /// Replaces a team's parameter set while the match runs (the in-process tuning API the
    /// networked mode exposes remotely); the team's machines keep their states.
    pub fn set_team_params(&mut self, side: Side, toml: &str) -> Result<(), String> {
        let slot = self
            .teams
            .iter_mut()
            .find(|s| s.side == side)
            .ok_or_else(|| format!("no {side} team"))?;
        slot.strategy.set_params_toml(toml)?;
        let p = robosoc_play::StbcParams::from_toml(toml)?;
        match side {
            Side::Home => self.cfg.home_params = Some(p),
            Side::Away => self.cfg.away_params = Some(p),
        }
        Ok(())
    }

    /// A team's current parameter set as TOML (empty for teams without one).
    pub fn team_params(&self, side: Side) -> String {
        self.teams
            .iter()
            .find(|s| s.side == side)
            .map(|s| s.strategy.params_toml())
            .unwrap_or_default()
    }

    /// Switches a team's strategy while the match runs; a parameter set given to the team
    /// carries over to a strategy that takes one.
    pub fn set_strategy(&mut self, side: Side, name: &str) -> Result<(), String> {
        let mut strategy = make_strategy(name).map_err(|e| e.to_string())?;
        let params = match side {
            Side::Home => &self.cfg.home_params,
            Side::Away => &self.cfg.away_params,
        };
        if let Some(p) = params {
            // Strategies without parameters refuse them; that is not an error here.
            let _ = strategy.set_params_toml(&p.to_toml());
        }
        let slot = self
            .teams
            .iter_mut()
            .find(|s| s.side == side)
            .ok_or_else(|| format!("no {side} team"))?;
        slot.strategy = strategy;
        slot.placer = None;
        match side {
            Side::Home => self.cfg.home = name.into(),
            Side::Away => self.cfg.away = name.into(),
        }
        Ok(())
    }

    /// A team's strategy name.
    pub fn strategy_name(&self, side: Side) -> &str {
        match side {
            Side::Home => &self.cfg.home,
            Side::Away => &self.cfg.away,
        }
    }

    /// A team's motion parameters (the thesis controllers' `[controllers]` tables) as TOML.
    pub fn team_motion(&self, side: Side) -> String {
        self.teams
            .iter()
            .find(|s| s.side == side)
            .and_then(|s| toml::to_string(&s.motion_params).ok())
            .unwrap_or_default()
    }

    /// Replaces a team's motion parameters (TOML of the `[controllers]` tables, complete): the
    /// controller is rebuilt with them at this frame boundary.
    pub fn set_team_motion(&mut self, side: Side, text: &str) -> Result<(), String> {
        let params: robosoc_motion::ThesisParams =
            toml::from_str(text).map_err(|e| format!("motion parameters: {e}"))?;
        params.profile.validate()?;
        let slot = self
            .teams
            .iter_mut()
            .find(|s| s.side == side)
            .ok_or_else(|| format!("no {side} team"))?;
        slot.motion = make_controller(&slot.controller, &self.cfg.motion, &params)?;
        slot.motion_params = params;
        Ok(())
    }

    /// The vision stage's colour thresholds as TOML, a table per class with `min` and `max`
    /// (empty for a stage without colour classes).
    pub fn vision_thresholds(&self) -> String {
        let mut t = toml::Table::new();
        for c in self.vision.colour_thresholds() {
            let mut e = toml::Table::new();
            let arr = |v: [i32; 3]| {
                toml::Value::Array(v.iter().map(|x| toml::Value::Integer(*x as i64)).collect())
            };
            e.insert("min".into(), arr(c.min));
            e.insert("max".into(), arr(c.max));
            t.insert(c.name.clone(), toml::Value::Table(e));
        }
        if t.is_empty() {
            String::new()
        } else {
            toml::to_string(&t).unwrap_or_default()
        }
    }

    /// Replaces the colour thresholds (TOML as [`Match::vision_thresholds`] gives) and
    /// re-posts the look-up tables [Fig 3.47] at this frame boundary.
    pub fn set_vision_thresholds(&mut self, text: &str) -> Result<(), String> {
        let table: toml::Table =
            toml::from_str(text).map_err(|e| format!("colour thresholds: {e}"))?;
        let mut next = self.vision.colour_thresholds();
        for c in &mut next {
            let e = table
                .get(&c.name)
                .and_then(|v| v.as_table())
                .ok_or_else(|| format!("colour thresholds: class {} is missing", c.name))?;
            for (key, slot) in [("min", &mut c.min), ("max", &mut c.max)] {
                let v = e
                    .get(key)
                    .and_then(|v| v.as_array())
                    .filter(|a| a.len() == 3)
                    .ok_or_else(|| format!("{}.{key} must be three numbers", c.name))?;
                for (k, x) in v.iter().enumerate() {
                    slot[k] = x
                        .as_integer()
                        .filter(|x| (-1024..=1024).contains(x))
                        .ok_or_else(|| format!("{}.{key} must be three whole numbers", c.name))?
                        as i32;
                }
            }
        }
        self.vision
            .set_colour_thresholds(&next)
            .map_err(|e| e.to_string())
    }

    /// Forgets every track and vision window, as after a set piece: call it after moving
    /// objects by hand (experiments), so the jump does not look like impossible motion.
    pub fn reset_tracking(&mut self) {
        self.tracker.reset();
        self.predictions.clear();
    }

    /// The synthetic camera.
    pub fn camera(&mut self) -> &mut Camera {
        &mut self.camera
    }

    /// The log's metadata record for this match.
    pub fn metadata(&self) -> proto::Metadata {
        let rp = &self.cfg.physics.robot;
        proto::Metadata {
            format_version: robosoc_log::FORMAT_VERSION,
            robosoc_version: env!("CARGO_PKG_VERSION").to_string(),
            seed: self.cfg.seed,
            frame_rate: robosoc_geom::FRAME_RATE,
            field: Some(record::field(self.sim.field())),
            home_team: self.cfg.home.clone(),
            away_team: self.cfg.away.clone(),
            robots: self
                .sim
                .robot_ids()
                .iter()
                .map(|id| proto::RobotInfo {
                    team: record::team(id.side),
                    id: id.number as u32,
                    mass: rp.mass,
                    size: rp.size,
                    inertia: rp.inertia(),
                    wheel_base: rp.wheel_base,
                })
                .collect(),
            camera: Some(record::camera(self.camera.model())),
            vision: self.vision.name().to_string(),
            tracking: self.tracker.name().to_string(),
            motion: self.teams[0].motion.name().to_string(),
            config_toml: self.cfg.to_toml(),
            start_time: crate::clock::now_rfc3339(),
            home_colour: "blue".into(),
            away_colour: "yellow".into(),
            ball_radius: self.cfg.physics.ball.radius,
            ball_mass: self.cfg.physics.ball.mass,
        }
    }

    /// Plays one frame and returns its log record.
    pub fn step(&mut self) -> proto::Frame {
        let frame_start = Instant::now();
        if self.started.is_none() {
            self.started = Some(frame_start);
        }
        let mut t = FrameTimings::default();
        let truth = self.sim.state();
        let frame = truth.frame;

        // 1. Camera.
        let mut clock = Instant::now();
        let capture_time = if self.vision.needs_image() {
            self.camera
                .render_into(&truth, self.previous_truth.as_ref(), &mut self.image);
            if self.cfg.camera.interlaced && frame > 0 {
                truth.time - FRAME_DT / 2.0
            } else {
                truth.time
            }
        } else {
            truth.time
        };
        t.stages[0] = lap(&mut clock);

        // 2. Vision.
        let input = VisionInput {
            frame,
            time: capture_time,
            image: self.vision.needs_image().then_some(&self.image),
            camera: self.camera.model(),
            truth: &truth,
            predictions: &self.predictions,
        };
        let detections = self.vision.process(&input);
        t.stages[1] = lap(&mut clock);

        // 3. Tracking.
        let tracked = self.tracker.update(&detections);
        self.predict_next(&tracked);
        t.stages[2] = lap(&mut clock);

        // 4–5. Strategy and motion, per team in its own frame.
        let mut commands = Vec::new();
        let (mut strategy_s, mut motion_s) = (0.0, 0.0);
        let placing = self.referee.placement().map(|t| t.to_vec());
        for slot in &mut self.teams {
            let frame_of_team = self.referee.team_frame(slot.side);
            let view: TrackedWorld = tracked.to_team_frame(frame_of_team);
            let ctx = TeamContext {
                side: slot.side,
                world: &view,
                field: self.sim.field(),
                robots: &slot.robots,
                robot_size: self.cfg.physics.robot.size,
                ball_radius: self.cfg.physics.ball.radius,
            };
            let decisions = match &placing {
                Some(targets) => {
                    let f = self.sim.field();
                    let m = self.cfg.physics.robot.size * 0.75;
                    let hi = robosoc_geom::Vec2::new(f.half_length() - m, f.width / 2.0 - m);
                    let bounds = (-hi, hi);
                    place(slot, &view, targets, frame_of_team, bounds)
                }
                None => {
                    slot.placer = None;
                    slot.strategy.decide(&ctx)
                }
            };
            strategy_s += lap(&mut clock);
            for d in decisions {
                let wheels = match view.robot(d.id) {
                    Some(r) => slot.motion.wheels(r, &d.intent),
                    None => robosoc_geom::WheelSpeeds::STOP,
                };
                self.sim.set_command(d.id, wheels);
                commands.push(proto::RobotCommand {
                    team: record::team(d.id.side),
                    id: d.id.number as u32,
                    state_path: d.state_path,
                    intent: d.intent.label().to_string(),
                    wheel_left: wheels.left,
                    wheel_right: wheels.right,
                });
            }
            motion_s += lap(&mut clock);
        }
        t.stages[3] = strategy_s;
        t.stages[4] = motion_s;

        // 6. Physics.
        self.sim.step();
        t.stages[5] = lap(&mut clock);

        // 7. Referee.
        let new_events = self.referee.update(&mut self.sim);
        if new_events.iter().any(|e| {
            matches!(
                e.kind,
                RefereeEventKind::KickOff { .. }
                    | RefereeEventKind::FreeBall { .. }
                    | RefereeEventKind::Penalty { .. }
                    | RefereeEventKind::PlacementDone { .. }
            )
        }) {
            // Teleported robots must not look like impossible jumps to the tracker.
            self.tracker.reset();
            self.predictions.clear();
            for slot in &mut self.teams {
                slot.strategy.reset();
            }
        }
        for e in &new_events {
            for slot in &mut self.teams {
                if let Some(g) = game_event(&e.kind, slot.side) {
                    slot.strategy.on_event(g);
                }
            }
        }
        t.stages[6] = lap(&mut clock);

        let mut events = std::mem::take(&mut self.pending_events);
        events.extend(new_events.iter().copied());
        self.events.extend(new_events);

        let (tr_robots, tr_ball) = record::tracked(&tracked);
        let (truth_robots, truth_ball) = record::truth(&truth);
        let score = self.referee.score();
        let half = self.referee.half();
        t.total = frame_start.elapsed().as_secs_f64();
        self.timings.add(&t);
        let out = proto::Frame {
            frame_number: frame,
            sim_time: truth.time,
            capture_time,
            parity: (frame % 2) as u32,
            detection: Some(record::detection(&detections)),
            tracked_robots: tr_robots,
            tracked_ball: tr_ball,
            commands,
            timings: Some(proto::StageTimings {
                render: t.stages[0],
                vision: t.stages[1],
                tracking: t.stages[2],
                strategy: t.stages[3],
                motion: t.stages[4],
                physics: t.stages[5],
                referee: t.stages[6],
                total: t.total,
            }),
            events: events.iter().map(|e| record::event(e, half)).collect(),
            truth_robots,
            truth_ball: Some(truth_ball),
            score_home: score.home,
            score_away: score.away,
            half,
            changes: Vec::new(),
        };
        self.hasher.add(&out);
        self.previous_truth = Some(truth);
        self.wall = self.started.map(|s| s.elapsed()).unwrap_or_default();
        out
    }

    /// Where each tracked object will be at the next capture: the centres of the vision
    /// stage's incremental-tracking windows [§3.5, Fig 3.11].
    fn predict_next(&mut self, tracked: &TrackedWorld) {
        self.predictions.clear();
        if let Some(b) = tracked.ball {
            self.predictions.push(Prediction {
                robot: None,
                pos: b.pos + b.vel * FRAME_DT,
                speed: b.vel.norm(),
            });
        }
        for r in &tracked.robots {
            self.predictions.push(Prediction {
                robot: Some((r.id.side, r.id.number as u32)),
                pos: r.pose.position() + r.vel * FRAME_DT,
                speed: r.vel.norm(),
            });
        }
    }

    /// Plays until the end, handing every frame to `sink`; in real-time mode each frame starts
    /// on its 60 Hz tick of the wall clock. Stops at the first sink error.
    pub fn run<E>(
        &mut self,
        mut sink: impl FnMut(&proto::Frame) -> Result<(), E>,
    ) -> Result<(), E> {
        let start = Instant::now();
        while !self.finished() {
            if self.cfg.realtime {
                let due = start + Duration::from_secs_f64(self.sim.frame() as f64 * FRAME_DT);
                let now = Instant::now();
                if due > now {
                    std::thread::sleep(due - now);
                }
            }
            let f = self.step();
            sink(&f)?;
        }
        Ok(())
    }

    /// The report so far.
    pub fn summary(&self) -> MatchSummary {
        let frames = self.hasher.frames();
        MatchSummary {
            home: self.cfg.home.clone(),
            away: self.cfg.away.clone(),
            field: self.sim.field().name.clone(),
            seed: self.cfg.seed,
            vision: self.vision.name().to_string(),
            frames,
            duration_s: frames as f64 * FRAME_DT,
            score: self.referee.score().into(),
            trajectory_hash: self.hasher.hex(),
            events: self
                .events
                .iter()
                .map(|e| EventJson {
                    frame: e.frame,
                    time: e.time,
                    kind: e.name().to_string(),
                    description: e.to_string(),
                })
                .collect(),
            timing: self
                .timings
                .summary(self.wall.as_secs_f64(), frames as f64 * FRAME_DT),
        }
    }
}

/// The referee's decision in a team's terms.
pub(crate) fn game_event(kind: &RefereeEventKind, side: Side) -> Option<GameEvent> {
    Some(match *kind {
        RefereeEventKind::KickOff { side: s } => GameEvent::KickOff { ours: s == side },
        RefereeEventKind::FreeBall { .. } => GameEvent::FreeBall,
        RefereeEventKind::Penalty { kicker } => GameEvent::Penalty {
            ours: kicker == side,
        },
        RefereeEventKind::Goal { scorer } => GameEvent::Goal {
            ours: scorer == side,
        },
        RefereeEventKind::PlacementDone { .. } => GameEvent::PlayResumes,
        _ => return None,
    })
}

/// A team's decisions during a `robots` placement: Table 4.7's auto placement to the
/// referee's targets, avoiding every other robot and the ball.
fn place(
    slot: &mut TeamSlot,
    view: &TrackedWorld,
    targets: &[(RobotId, robosoc_geom::Pose)],
    frame: robosoc_geom::TeamFrame,
    bounds: (robosoc_geom::Vec2, robosoc_geom::Vec2),
) -> Vec<Decision> {
    if slot.placer.is_none() {
        slot.placer = Some(slot.strategy.placement());
    }
    let Some(placer) = slot.placer.as_mut() else {
        return Vec::new();
    };
    placer.bounds = Some(bounds);
    let own: Vec<(RobotId, robosoc_geom::Pose)> = slot
        .robots
        .iter()
        .filter_map(|&id| view.robot(id).map(|r| (id, r.pose)))
        .collect();
    let team_targets: Vec<(RobotId, robosoc_geom::Pose)> = targets
        .iter()
        .filter(|(id, _)| id.side == slot.side)
        .map(|&(id, p)| (id, frame.pose_to_team(p)))
        .collect();
    let others: Vec<robosoc_geom::Vec2> = view
        .robots
        .iter()
        .filter(|r| r.id.side != slot.side)
        .map(|r| r.pose.position())
        .chain(view.ball.map(|b| b.pos))
        .collect();
    let mut out = placer.step(&own, &team_targets, &others);
    // Robots the tracker has lost this frame still get a command.
    for &id in &slot.robots {
        if !out.iter().any(|d| d.id == id) {
            out.push(Decision {
                id,
                intent: robosoc_motion::Intent::Stop,
                state_path: "AutoPlacement/Unseen".into(),
            });
        }
    }
    for d in &mut out {
        d.state_path = format!("Referee/{}", d.state_path);
    }
    out
}

fn lap(clock: &mut Instant) -> f64 {
    let now = Instant::now();
    let d = now.duration_since(*clock).as_secs_f64();
    *clock = now;
    d
}
