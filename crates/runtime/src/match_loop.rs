//! The 60 Hz match loop: camera frame → vision → tracking → strategy → motion → wheel commands
//! → simulator → referee, every stage behind its trait (spec `system.md` §1.3).

use image::RgbImage;
use robosoc_geom::{RobotId, Side, WheelSpeeds, WorldState, FRAME_DT};
use robosoc_log::{proto, TrajectoryHasher};
use robosoc_play::{make_strategy, GameEvent, Strategy};
use robosoc_sim::{Camera, Referee, RefereeEvent, RefereeEventKind, Score, Simulator};
use robosoc_track::{make_tracker, TrackedWorld, Tracker};
use robosoc_vision::{IdealVision, Prediction, Vision, VisionInput};
use serde::Serialize;
use std::time::{Duration, Instant};

use crate::config::{MatchConfig, VisionKind};
use crate::pipeline::{Mode, TeamPipeline, Tracking};
use crate::timing::{FrameTimings, TimingStats, TimingSummary};
use crate::Result;
use robosoc_log::record;

/// The state path logged for a robot driven by [`Match::set_override`].
pub const EXTERNAL: &str = "External";

/// A match in progress.
pub struct Match {
    cfg: MatchConfig,
    sim: Simulator,
    referee: Referee,
    camera: Camera,
    image: RgbImage,
    vision: Box<dyn Vision>,
    tracker: Box<dyn Tracker>,
    teams: [TeamPipeline; 2],
    previous_truth: Option<WorldState>,
    predictions: Vec<Prediction>,
    events: Vec<RefereeEvent>,
    pending_events: Vec<RefereeEvent>,
    /// The referee placed robots in the last frame (the next frame marks it too).
    placed_last_frame: bool,
    timings: TimingStats,
    /// Robots driven from outside (a learning agent, a test) instead of by their team.
    overrides: Vec<(RobotId, WheelSpeeds)>,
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
    pub fn new(cfg: MatchConfig) -> Result<Self> {
        cfg.validate()?;
        let field = cfg.field_geometry()?;
        let n = cfg.team_size();
        let robots: Vec<RobotId> = [Side::Home, Side::Away]
            .iter()
            .flat_map(|&s| (0..n as u8).map(move |k| RobotId::new(s, k)))
            .collect();
        let sim = Simulator::new(field.clone(), cfg.physics.clone(), &robots);
        let camera = crate::camera::camera(&cfg)?;
        let vision: Box<dyn Vision> = match cfg.vision.kind {
            VisionKind::Ideal => Box::new(IdealVision::new(cfg.vision.ideal.clone(), cfg.seed)?),
            VisionKind::Camera => Box::new(crate::camera::camera_vision(&cfg)?),
            VisionKind::SslVision => Box::new(robosoc_league::ssl_vision::SslVisionSource::new(
                &cfg.vision.ssl_vision,
            )?),
            VisionKind::Nodes => {
                Box::new(robosoc_league::nodes::MergedVision::new(&cfg.vision.nodes)?)
            }
        };
        let tracker: Box<dyn Tracker> = make_tracker(&cfg.tracking, &cfg.tracker)?;
        let referee = Referee::new(cfg.referee.clone());
        let team = |side: Side| {
            TeamPipeline::new(
                &cfg,
                cfg.team(side),
                side,
                n,
                referee.attack_direction(side),
                field.clone(),
                Tracking::Shared,
            )
        };
        let teams = [team(Side::Home)?, team(Side::Away)?];
        let image = RgbImage::new(cfg.camera.width, cfg.camera.height);
        let mut m = Match {
            frames_total: cfg.frames(),
            sim,
            referee,
            camera,
            image,
            vision,
            tracker,
            teams,
            previous_truth: None,
            predictions: Vec::new(),
            events: Vec::new(),
            pending_events: Vec::new(),
            placed_last_frame: false,
            timings: TimingStats::new(),
            overrides: Vec::new(),
            hasher: TrajectoryHasher::new(),
            started: None,
            wall: Duration::ZERO,
            cfg,
        };
        for side in [Side::Home, Side::Away] {
            m.refresh_placer(side);
        }
        let start = m.referee.start(&mut m.sim);
        // The opening kick-off is told to the teams like every later set piece.
        tell_teams(&mut m.teams, &start);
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

    /// Every referee decision so far.
    pub fn events(&self) -> &[RefereeEvent] {
        &self.events
    }

    /// Where the game clock went so far (play, stuck ball, slow ball).
    pub fn clock_stats(&self) -> robosoc_sim::ClockStats {
        self.referee.clock_stats()
    }

    /// The simulator (for experiments and tests).
    pub fn simulator(&mut self) -> &mut Simulator {
        &mut self.sim
    }

    fn pipeline(&mut self, side: Side) -> &mut TeamPipeline {
        let i = self
            .teams
            .iter()
            .position(|t| t.side() == side)
            .unwrap_or(0);
        &mut self.teams[i]
    }

    /// A team's pipeline (its strategy, controller and parameters in use).
    pub fn team(&self, side: Side) -> &TeamPipeline {
        let i = self
            .teams
            .iter()
            .position(|t| t.side() == side)
            .unwrap_or(0);
        &self.teams[i]
    }

    /// Replaces a team's parameter set while the match runs (the in-process tuning API the
    /// networked mode exposes remotely); the team's machines keep their states.
    pub fn set_team_params(&mut self, side: Side, toml: &str) -> Result<()> {
        self.pipeline(side).set_params_toml(toml)?;
        self.refresh_placer(side);
        self.cfg.team_mut(side).params = self.team(side).params().cloned();
        Ok(())
    }

    /// A team's current parameter set as TOML (empty for teams without one).
    pub fn team_params(&self, side: Side) -> String {
        self.team(side).params_toml()
    }

    /// Switches a team's strategy while the match runs; a parameter set given to the team
    /// carries over to a strategy that takes one.
    pub fn set_strategy(&mut self, side: Side, name: &str) -> Result<()> {
        let strategy = make_strategy(name).map_err(|e| e.to_string())?;
        self.pipeline(side).set_strategy(strategy);
        self.refresh_placer(side);
        self.cfg.team_mut(side).strategy = name.into();
        Ok(())
    }

    /// Replaces a team's strategy with one built elsewhere (experiments, tests), keeping the
    /// configured name in reports.
    pub fn replace_strategy(&mut self, side: Side, strategy: Box<dyn Strategy>) {
        self.pipeline(side).set_strategy(strategy);
        self.refresh_placer(side);
    }

    /// The referee places `side` by its strategy's set-piece plan as it stands now (a new
    /// strategy or parameter set may bring another).
    fn refresh_placer(&mut self, side: Side) {
        let placer = self.team(side).placer();
        self.referee.set_placer(side, placer);
    }

    /// A team's strategy name.
    pub fn strategy_name(&self, side: Side) -> &str {
        &self.cfg.team(side).strategy
    }

    /// A team's motion parameters (the thesis controllers' `[controllers]` tables) as TOML.
    pub fn team_motion(&self, side: Side) -> String {
        toml::to_string(self.team(side).motion_params()).unwrap_or_default()
    }

    /// Replaces a team's motion parameters (TOML of the `[controllers]` tables, complete): the
    /// controller is rebuilt with them at this frame boundary.
    pub fn set_team_motion(&mut self, side: Side, text: &str) -> Result<()> {
        let params: robosoc_motion::ThesisParams =
            toml::from_str(text).map_err(|e| format!("motion parameters: {e}"))?;
        self.pipeline(side).set_motion_params(params)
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
    pub fn set_vision_thresholds(&mut self, text: &str) -> Result<()> {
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
        Ok(self.vision.set_colour_thresholds(&next)?)
    }

    /// Drives robot `id` with `wheels` (rim speeds, m/s) from the next frame on instead of its
    /// team's decision, until changed or given back with `None`: how a learning agent or a test
    /// controls a robot inside a whole match. Its log commands carry the state path
    /// [`EXTERNAL`]. A `robots` placement by the referee still drives it.
    pub fn set_override(&mut self, id: RobotId, wheels: Option<WheelSpeeds>) {
        self.overrides.retain(|(r, _)| *r != id);
        if let Some(w) = wheels {
            self.overrides.push((id, w));
        }
    }

    /// The direction `side` attacks now (teams change ends at half time).
    pub fn attack_direction(&self, side: Side) -> robosoc_geom::Direction {
        self.referee.attack_direction(side)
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
        metadata(
            &self.cfg,
            self.sim.field(),
            &self.sim.robot_ids(),
            Some(self.camera.model()),
            self.vision.name(),
            self.tracker.name(),
            self.teams[0].motion_name(),
        )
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
        let bounds = {
            let f = self.sim.field();
            let m = self.cfg.physics.robot.size * 0.75;
            let hi = robosoc_geom::Vec2::new(f.half_length() - m, f.width / 2.0 - m);
            (-hi, hi)
        };
        for team in &mut self.teams {
            team.set_attack(self.referee.attack_direction(team.side()));
            let mode = match &placing {
                Some(targets) => Mode::Placement { targets, bounds },
                None => Mode::Play,
            };
            let decided = team.decide(&tracked, mode);
            let (s, m) = team.last_timing();
            strategy_s += s;
            motion_s += m;
            for mut c in decided {
                // An outside controller drives its robot in play; a `robots` placement still
                // drives every robot to its set-piece pose.
                if placing.is_none() {
                    if let Some(&(_, w)) = self.overrides.iter().find(|(id, _)| *id == c.id) {
                        c.wheels = w;
                        c.state_path = EXTERNAL.to_string();
                    }
                }
                self.sim.set_command(c.id, c.wheels);
                commands.push(proto::RobotCommand {
                    team: record::team(c.id.side),
                    id: c.id.number as u32,
                    state_path: c.state_path,
                    intent: c.intent.label().to_string(),
                    wheel_left: c.wheels.left,
                    wheel_right: c.wheels.right,
                });
            }
        }
        lap(&mut clock);
        t.stages[3] = strategy_s;
        t.stages[4] = motion_s;

        // 6. Physics.
        self.sim.step();
        t.stages[5] = lap(&mut clock);

        // 7. Referee.
        let new_events = self.referee.update(&mut self.sim);
        let placed = new_events.iter().any(|e| {
            e.kind.is_set_piece() || matches!(e.kind, RefereeEventKind::PlacementDone { .. })
        });
        // This frame's truth is from before the placement, the next one's from after it.
        let repositioned = placed || std::mem::replace(&mut self.placed_last_frame, placed);
        if placed {
            // Teleported robots must not look like impossible jumps to the tracker.
            self.tracker.reset();
            self.predictions.clear();
            for team in &mut self.teams {
                team.reset_strategy();
            }
        }
        tell_teams(&mut self.teams, &new_events);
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
            repositioned,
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
            home: self.cfg.team(Side::Home).strategy.clone(),
            away: self.cfg.team(Side::Away).strategy.clone(),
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

/// The simulated camera as a live source: plays a match and renders every frame.
pub struct SimulatedCamera {
    game: Match,
    previous: Option<robosoc_geom::WorldState>,
    size: (u32, u32),
}

impl SimulatedCamera {
    /// A source that plays the configured match.
    pub fn new(cfg: MatchConfig) -> crate::Result<Self> {
        let size = (cfg.camera.width, cfg.camera.height);
        Ok(SimulatedCamera {
            game: Match::new(cfg)?,
            previous: None,
            size,
        })
    }
}

impl robosoc_capture::FrameSource for SimulatedCamera {
    fn size(&self) -> (u32, u32) {
        self.size
    }

    fn fps(&self) -> Option<f64> {
        Some(robosoc_geom::FRAME_RATE)
    }

    fn next_frame(&mut self) -> robosoc_capture::Result<Option<RgbImage>> {
        if self.game.finished() {
            return Ok(None);
        }
        let state = self.game.simulator().state();
        let frame = self.game.camera().render(&state, self.previous.as_ref());
        self.previous = Some(state);
        self.game.step();
        Ok(Some(frame.image))
    }
}

/// Tells every team the referee's decisions, each in its own terms.
fn tell_teams(teams: &mut [TeamPipeline], events: &[RefereeEvent]) {
    for e in events {
        for team in teams.iter_mut() {
            if let Some(g) = game_event(&e.kind, team.side()) {
                team.on_event(g);
            }
        }
    }
}

/// The referee's decision in a team's terms.
pub fn game_event(kind: &RefereeEventKind, side: Side) -> Option<GameEvent> {
    Some(match *kind {
        RefereeEventKind::KickOff { side: s } => GameEvent::KickOff { ours: s == side },
        RefereeEventKind::FreeBall { .. } => GameEvent::FreeBall,
        RefereeEventKind::Penalty { kicker } => GameEvent::Penalty {
            ours: kicker == side,
        },
        RefereeEventKind::GoalKick { kicker } => GameEvent::GoalKick {
            ours: kicker == side,
        },
        RefereeEventKind::Goal { scorer, .. } => GameEvent::Goal {
            ours: scorer == side,
        },
        RefereeEventKind::PlacementDone { .. } => GameEvent::PlayResumes,
        _ => return None,
    })
}

fn lap(clock: &mut Instant) -> f64 {
    let now = Instant::now();
    let d = now.duration_since(*clock).as_secs_f64();
    *clock = now;
    d
}

/// The log's metadata record of a match on `cfg` with these robots, camera (none for an outside
/// world's vision) and stage names.
pub fn metadata(
    cfg: &MatchConfig,
    field: &robosoc_geom::FieldGeometry,
    robots: &[RobotId],
    camera: Option<&robosoc_geom::PinholeCamera>,
    vision: &str,
    tracking: &str,
    motion: &str,
) -> proto::Metadata {
    let rp = &cfg.physics.robot;
    proto::Metadata {
        format_version: robosoc_log::FORMAT_VERSION,
        robosoc_version: env!("CARGO_PKG_VERSION").to_string(),
        seed: cfg.seed,
        frame_rate: robosoc_geom::FRAME_RATE,
        field: Some(record::field(field)),
        home_team: cfg.team(Side::Home).strategy.clone(),
        away_team: cfg.team(Side::Away).strategy.clone(),
        robots: robots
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
        camera: camera.map(record::camera),
        vision: vision.to_string(),
        tracking: tracking.to_string(),
        motion: motion.to_string(),
        config_toml: cfg.to_toml(),
        start_time: crate::clock::now_rfc3339(),
        home_colour: "blue".into(),
        away_colour: "yellow".into(),
        ball_radius: cfg.physics.ball.radius,
        ball_mass: cfg.physics.ball.mass,
    }
}
