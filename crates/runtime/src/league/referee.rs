//! `robosoc referee`: a headless league referee for FIRASim (or `robosoc sim serve --fira
//! --no-referee`). It reads the simulator's Environment, applies the referee's rule set
//! ([`robosoc_sim::rules`], VSSReferee's by default), publishes `VSSRef_Command`, takes the
//! teams' `VSSRef_Placement`, moves robots and ball with FIRASim's Replacement packets, keeps
//! the score and the game clock, and writes a robosoc log of the match.
//!
//! The game flow is VSSReferee's (`src/world/entities/referee/referee.cpp`): a foul command,
//! a placement window (4 s, 8 s after a goal) in which teams send their placements, the
//! placement (the teams' robots where they asked, the referee's defaults for any robot not
//! placed, the ball on the foul's spot), STOP for 4 s, then GAME_ON. The clock runs only in
//! GAME_ON. Unlike VSSReferee it needs no display and no human: it starts each half at once
//! (VSSReferee waits 60 transition times, 240 s, unless someone clicks Start; and starting
//! play is what breaks FIRASim's start line, where robots face each other on y = 0),
//! counts its clock in the simulator's time (Environment.step) rather than the wall's, and when
//! placements collide it applies its defaults for both teams instead of halting for a click.

use prost::Message;
use robosoc_geom::{
    BallState, Direction, FieldGeometry, FieldPreset, Pose, RobotId, Side, TeamFrame, Vec2,
    WorldState,
};
use robosoc_league::fira::{self, Colour};
use robosoc_league::{udp, vssref};
use robosoc_log::{proto, record, LogWriter};
use robosoc_sim::{Call, RefereeEvent, RefereeEventKind, Rules, Score};
use robosoc_types::setpiece::{self, SetPiece, Sizes};
use serde::Serialize;
use std::collections::BTreeMap;
use std::net::UdpSocket;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use super::{iface, io_fail, load_config, usage};
use crate::{Error, Result};

/// The settings of `robosoc referee`.
#[derive(Debug, Clone)]
pub struct RefereeOptions {
    /// FIRASim's vision (Environment) address.
    pub vision_addr: String,
    /// FIRASim's command address (Replacement packets go there).
    pub command_addr: String,
    /// Where VSSRef_Command is published.
    pub referee_addr: String,
    /// Where teams' VSSRef_Placement arrive.
    pub placement_addr: String,
    /// Interface address for multicast.
    pub iface: String,
    /// Field preset until the simulator announces its geometry.
    pub field: String,
    /// Robot profile (robot size and ball radius of the placements).
    pub robot: String,
    /// Match configuration TOML (its `[referee]` section: rule set, stuck time, …).
    pub config: Option<PathBuf>,
    /// Length of a half (s of game time; default the configuration's, 300 s).
    pub half_duration: Option<f64>,
    /// Number of halves (default the configuration's, 2).
    pub halves: Option<u32>,
    /// Placement window after a foul (s; VSSReferee's transitionTime 4 s).
    pub transition: f64,
    /// Placement window after a goal (s; VSSReferee waits 8 s).
    pub goal_transition: f64,
    /// The team that kicks off the first half (the other the second).
    pub first_kickoff: String,
    /// End when no Environment arrives for this long (s) after the first one.
    pub quit_after_silence: f64,
    /// Write the match as a robosoc log (MCAP): both teams, events, score.
    pub log: Option<PathBuf>,
}

/// What a `robosoc referee` run did.
#[derive(Debug, Clone, Serialize, Default)]
pub struct RefereeSummary {
    /// Environment packets read.
    pub frames: u64,
    /// Game time (s): the clock that runs in GAME_ON.
    pub game_time_s: f64,
    /// Simulated time from the first to the last frame (s).
    pub sim_time_s: f64,
    /// Wall-clock seconds.
    pub wall_s: f64,
    /// Blue goals.
    pub goals_blue: u32,
    /// Yellow goals.
    pub goals_yellow: u32,
    /// Commands published, by foul name.
    pub commands: BTreeMap<String, u64>,
    /// Placements taken from each team (by colour).
    pub placements: BTreeMap<String, u64>,
    /// Set pieces where the teams' placements collided and the defaults were used.
    pub collisions: u64,
    /// Longest run of the stuck-ball timer in GAME_ON (s): the rule ends each at its 5 s with
    /// a free ball (or a penalty).
    pub longest_stuck_s: f64,
    /// Longest stretch of GAME_ON with the ball at or below the stuck speed (s). It may exceed
    /// the rule's 5 s: the timer restarts when the ball moves into or out of a goal area (as
    /// VSSReferee's does), e.g. a ball pushed slowly along the end wall into the area.
    pub longest_slow_ball_s: f64,
    /// Game time (s) at which that stretch ended.
    pub longest_slow_ball_end_s: f64,
    /// Share of the simulated time spent in GAME_ON.
    pub game_on_share: f64,
    /// True when the last half ended (not cut short by silence).
    pub full_time: bool,
    /// Datagrams that did not decode.
    pub bad_packets: u64,
    /// Referee decisions, in order.
    pub events: Vec<String>,
}

/// The game's phase.
#[derive(Debug, Clone)]
enum Phase {
    /// No Environment yet.
    Waiting,
    /// A foul was called; teams place robots until `until` (simulated s).
    Window { until: f64, set: SetUp },
    /// Robots placed; STOP until `until`, re-placing while `replace_until`.
    Stop {
        until: f64,
        replace_until: f64,
        placed: Vec<(RobotId, Pose)>,
        ball: Vec2,
    },
    /// GAME_ON.
    Play,
    /// Full time.
    Over,
}

/// A set piece being set up.
#[derive(Debug, Clone)]
struct SetUp {
    piece: SetPiece,
    /// The team it is awarded to (None for a free ball).
    team: Option<Side>,
    ball: Vec2,
}

struct LeagueReferee {
    a: RefereeOptions,
    field: FieldGeometry,
    sizes: Sizes,
    rules: Rules,
    cfg: robosoc_sim::RefereeConfig,
    vision: UdpSocket,
    commands_out: UdpSocket,
    placements_in: UdpSocket,
    sim_out: UdpSocket,
    buf: Vec<u8>,
    phase: Phase,
    half: u32,
    kickoff_first: Side,
    score: Score,
    game_time: f64,
    /// Simulated time of the current and the first frame.
    t: f64,
    t0: Option<f64>,
    frame: u64,
    world: WorldState,
    /// Placements received in the current window, by side.
    received: [Option<Vec<(u32, Pose)>>; 2],
    stuck_since: Option<f64>,
    game_on_time: f64,
    writer: Option<LogWriter>,
    pending_events: Vec<RefereeEvent>,
    repositioned: bool,
    sum: RefereeSummary,
    started: Instant,
    last_heard: Instant,
}

fn idx(s: Side) -> usize {
    match s {
        Side::Home => 0,
        Side::Away => 1,
    }
}

/// Blue is robosoc's home team and attacks +x (VSSReferee: blue on the left; sides never swap).
const HOME_ATTACK: Direction = Direction::PositiveX;

fn frame_of(side: Side) -> TeamFrame {
    TeamFrame::new(match side {
        Side::Home => HOME_ATTACK,
        Side::Away => HOME_ATTACK.flipped(),
    })
}

/// Runs `robosoc referee` until full time (or silence) and says what happened.
pub fn run_referee(a: RefereeOptions) -> Result<RefereeSummary> {
    let mut r = LeagueReferee::new(a)?;
    r.run()?;
    r.finish()
}

impl LeagueReferee {
    fn new(a: RefereeOptions) -> Result<Self> {
        let mut cfg = load_config(&a.config)?;
        let profile = crate::config::robot_profile(&a.robot)?;
        cfg.apply_robot(&profile);
        if let Some(h) = a.half_duration {
            cfg.referee.half_duration = h;
        }
        if let Some(h) = a.halves {
            cfg.referee.halves = h;
        }
        cfg.referee.validate().map_err(usage)?;
        for (name, v) in [
            ("--transition", a.transition),
            ("--goal-transition", a.goal_transition),
            ("--quit-after-silence", a.quit_after_silence),
        ] {
            if !(v.is_finite() && (0.0..=600.0).contains(&v)) {
                return Err(usage(format!("{name} must be within 0..=600 s")));
            }
        }
        let kickoff_first = Colour::parse(&a.first_kickoff).map_err(usage)?.side();
        let field = FieldPreset::from_name(&a.field).map_err(usage)?.geometry();
        let ifc = iface(&a.iface)?;
        let v = udp::parse_addr("--vision-addr", &a.vision_addr).map_err(usage)?;
        let c = udp::parse_addr("--command-addr", &a.command_addr).map_err(usage)?;
        let r = udp::parse_addr("--referee-addr", &a.referee_addr).map_err(usage)?;
        let p = udp::parse_addr("--placement-addr", &a.placement_addr).map_err(usage)?;
        let vision = udp::receiver(v, ifc, Duration::from_millis(5))
            .map_err(|e| io_fail("vision socket", e))?;
        let placements_in = udp::receiver(p, ifc, Duration::from_millis(1))
            .map_err(|e| io_fail("placement socket", e))?;
        placements_in
            .set_nonblocking(true)
            .map_err(|e| io_fail("placement socket", e))?;
        let commands_out = udp::sender(r, ifc).map_err(|e| io_fail("VSSRef socket", e))?;
        let sim_out = udp::sender(c, ifc).map_err(|e| io_fail("FIRASim command socket", e))?;
        let writer = match &a.log {
            Some(path) => {
                let n = field_robots(&field);
                let robots: Vec<RobotId> = [Side::Home, Side::Away]
                    .iter()
                    .flat_map(|&s| (0..n as u8).map(move |k| RobotId::new(s, k)))
                    .collect();
                let mut meta = crate::match_loop::metadata(
                    &cfg, &field, &robots, None, "firasim", "exact", "outside",
                );
                meta.home_team = "blue".into();
                meta.away_team = "yellow".into();
                // FIRASim's 16 ms steps.
                meta.frame_rate = 62.5;
                Some(LogWriter::create(path, &meta).map_err(|e| Error::Log(e.to_string()))?)
            }
            None => None,
        };
        Ok(LeagueReferee {
            sizes: Sizes {
                robot: cfg.physics.robot.size,
                ball: cfg.physics.ball.radius,
                free_ball_distance: cfg.referee.free_ball_distance,
            },
            rules: Rules::new(&cfg.referee.rule_params()),
            cfg: cfg.referee.clone(),
            field,
            vision,
            commands_out,
            placements_in,
            sim_out,
            buf: vec![0; udp::MAX_DATAGRAM],
            phase: Phase::Waiting,
            half: 1,
            kickoff_first,
            score: Score::default(),
            game_time: 0.0,
            t: 0.0,
            t0: None,
            frame: 0,
            world: WorldState {
                frame: 0,
                time: 0.0,
                robots: Vec::new(),
                ball: BallState {
                    pos: Vec2::ZERO,
                    vel: Vec2::ZERO,
                },
            },
            received: [None, None],
            stuck_since: None,
            game_on_time: 0.0,
            writer,
            pending_events: Vec::new(),
            repositioned: false,
            sum: RefereeSummary::default(),
            started: Instant::now(),
            last_heard: Instant::now(),
            a,
        })
    }

    fn run(&mut self) -> Result<()> {
        let mut wall_clock: Option<Instant> = None;
        loop {
            self.take_placements()?;
            let got =
                udp::recv(&self.vision, &mut self.buf).map_err(|e| io_fail("vision socket", e))?;
            let Some((n, _)) = got else {
                if self.t0.is_some()
                    && self.last_heard.elapsed().as_secs_f64() > self.a.quit_after_silence
                {
                    eprintln!(
                        "robosoc referee: no Environment for {} s: ending the match",
                        self.a.quit_after_silence
                    );
                    return Ok(());
                }
                continue;
            };
            let env = match fira::decode_environment(&self.buf[..n]) {
                Ok(e) => e,
                Err(_) => {
                    self.sum.bad_packets += 1;
                    continue;
                }
            };
            self.last_heard = Instant::now();
            // The simulator's clock (ms); one that leaves it at 0 gets ours.
            let t = if env.step > 0 {
                env.step as f64 / 1000.0
            } else {
                wall_clock
                    .get_or_insert_with(Instant::now)
                    .elapsed()
                    .as_secs_f64()
            };
            if let Some(f) = env
                .field
                .as_ref()
                .filter(|f| f.length > 0.0)
                .and_then(|f| fira::field_geometry(f, &self.field))
            {
                self.field = f;
            }
            let dt = (t - self.t).clamp(0.0, 0.1);
            if self.t0.is_some() && t + 1e-9 < self.t {
                // The simulator restarted: keep our clock going from here.
                self.t = t;
                continue;
            }
            self.t = t;
            self.t0.get_or_insert(t);
            self.frame += 1;
            self.world = fira::environment_world(&env, self.frame, t);
            self.step(dt)?;
            self.log_frame()?;
            if matches!(self.phase, Phase::Over) {
                return Ok(());
            }
        }
    }

    /// One frame of the game flow.
    fn step(&mut self, dt: f64) -> Result<()> {
        match self.phase.clone() {
            Phase::Waiting => {
                let side = self.kickoff_first;
                self.event(RefereeEventKind::HalfStart {
                    half: 1,
                    home_attack: HOME_ATTACK,
                });
                self.call_kickoff(side, false);
            }
            Phase::Window { until, set } => {
                if self.t >= until {
                    self.place(&set)?;
                }
            }
            Phase::Stop {
                until,
                replace_until,
                placed,
                ball,
            } => {
                if self.t < replace_until {
                    // A replacement keeps the robots' velocities: hold them until they settle.
                    self.replace(&placed, ball);
                }
                if self.t >= until {
                    self.send(vssref::Foul::GameOn, None, vssref::Quadrant::NoQuadrant);
                    self.rules.reset(self.game_time, self.world.ball.pos);
                    self.stuck_since = None;
                    self.phase = Phase::Play;
                }
            }
            Phase::Play => self.play(dt),
            Phase::Over => {}
        }
        Ok(())
    }

    fn play(&mut self, dt: f64) {
        self.game_time += dt;
        self.game_on_time += dt;
        // The stall measure: how long the ball stays slow in play.
        if self.world.ball.vel.norm() <= self.cfg.stuck_speed {
            let s = *self.stuck_since.get_or_insert(self.game_time);
            if self.game_time - s > self.sum.longest_slow_ball_s {
                self.sum.longest_slow_ball_s = self.game_time - s;
                self.sum.longest_slow_ball_end_s = self.game_time;
            }
        } else {
            self.stuck_since = None;
        }
        let call = self.rules.check(
            self.game_time,
            &self.world,
            &self.field,
            self.sizes.ball,
            HOME_ATTACK,
        );
        self.sum.longest_stuck_s = self
            .sum
            .longest_stuck_s
            .max(self.rules.stuck_for(self.game_time));
        if let Some(Call::Goal { scorer }) = call {
            match scorer {
                Side::Home => self.score.home += 1,
                Side::Away => self.score.away += 1,
            }
            self.event(RefereeEventKind::Goal {
                scorer,
                credit: robosoc_sim::GoalCredit::Unknown,
            });
            // VSSReferee: the team that conceded kicks off.
            self.call_kickoff(scorer.other(), true);
            return;
        }
        if self.game_time + 1e-9 >= self.half as f64 * self.cfg.half_duration {
            self.event(RefereeEventKind::HalfEnd { half: self.half });
            if self.half >= self.cfg.halves {
                self.event(RefereeEventKind::FullTime);
                self.send(vssref::Foul::Halt, None, vssref::Quadrant::NoQuadrant);
                self.sum.full_time = true;
                self.phase = Phase::Over;
                return;
            }
            self.half += 1;
            self.event(RefereeEventKind::HalfStart {
                half: self.half,
                home_attack: HOME_ATTACK,
            });
            let side = if self.half.is_multiple_of(2) {
                self.kickoff_first.other()
            } else {
                self.kickoff_first
            };
            self.call_kickoff(side, false);
            return;
        }
        match call {
            Some(Call::FreeBall { mark }) => {
                self.event(RefereeEventKind::FreeBall { mark });
                self.open_window(
                    SetUp {
                        piece: SetPiece::FreeBall { mark },
                        team: None,
                        ball: mark,
                    },
                    vssref::Foul::FreeBall,
                    vssref::quadrant_of(mark),
                    self.a.transition,
                );
            }
            Some(Call::Penalty { kicker }) => {
                self.event(RefereeEventKind::Penalty { kicker });
                let mark = frame_of(kicker).point_to_world(Vec2::new(
                    self.field.half_length() - self.field.penalty_mark_distance,
                    0.0,
                ));
                self.open_window(
                    SetUp {
                        piece: SetPiece::PenaltyKick,
                        team: Some(kicker),
                        ball: mark,
                    },
                    vssref::Foul::PenaltyKick,
                    vssref::Quadrant::NoQuadrant,
                    self.a.transition,
                );
            }
            Some(Call::GoalKick { kicker }) => {
                self.event(RefereeEventKind::GoalKick { kicker });
                // VSSReferee's ball spot, on the side of the field the ball was on (as seen
                // from the kicking team: the away team's frame is turned half a circle).
                let frame = frame_of(kicker);
                let upper = frame.point_to_team(self.world.ball.pos).y >= 0.0;
                let ball = frame.point_to_world(setpiece::goal_kick_ball_vssref(
                    &self.field,
                    self.sizes.ball,
                    upper,
                ));
                self.open_window(
                    SetUp {
                        piece: SetPiece::GoalKick,
                        team: Some(kicker),
                        ball,
                    },
                    vssref::Foul::GoalKick,
                    vssref::Quadrant::NoQuadrant,
                    self.a.transition,
                );
            }
            _ => {}
        }
    }

    fn call_kickoff(&mut self, side: Side, after_goal: bool) {
        self.event(RefereeEventKind::KickOff { side });
        let window = if after_goal {
            self.a.goal_transition
        } else {
            self.a.transition
        };
        self.open_window(
            SetUp {
                piece: SetPiece::KickOff,
                team: Some(side),
                ball: Vec2::ZERO,
            },
            vssref::Foul::Kickoff,
            vssref::Quadrant::NoQuadrant,
            window,
        );
    }

    /// Announces a foul and opens the placement window.
    fn open_window(&mut self, set: SetUp, foul: vssref::Foul, q: vssref::Quadrant, secs: f64) {
        let team = set.team.map(Colour::of);
        self.send(foul, team, q);
        self.received = [None, None];
        self.phase = Phase::Window {
            until: self.t + secs,
            set,
        };
    }

    /// Ends the window: the teams' placements over the referee's defaults, or the defaults
    /// for both when they collide; then STOP.
    fn place(&mut self, set: &SetUp) -> Result<()> {
        let mut placed: Vec<(RobotId, Pose)> = Vec::new();
        let mut defaults: Vec<(RobotId, Pose)> = Vec::new();
        for side in [Side::Home, Side::Away] {
            let numbers: Vec<u8> = {
                let mut v: Vec<u8> = self
                    .world
                    .robots
                    .iter()
                    .filter(|r| r.id.side == side)
                    .map(|r| r.id.number)
                    .collect();
                if v.is_empty() {
                    v = (0..field_robots(&self.field) as u8).collect();
                }
                v
            };
            let frame = frame_of(side);
            let piece = match set.piece {
                SetPiece::FreeBall { mark } => SetPiece::FreeBall {
                    mark: frame.point_to_team(mark),
                },
                p => p,
            };
            let ours = set.team == Some(side);
            let own: Vec<(RobotId, Pose)> =
                setpiece::poses(piece, ours, &numbers, &self.field, self.sizes)
                    .into_iter()
                    .map(|(n, p)| (RobotId::new(side, n), frame.pose_to_world(p)))
                    .collect();
            defaults.extend(own.iter().copied());
            let mut mine = own;
            if let Some(asked) = &self.received[idx(side)] {
                *self
                    .sum
                    .placements
                    .entry(Colour::of(side).name().into())
                    .or_default() += 1;
                for &(num, pose) in asked {
                    if num > 255 || !self.field.contains(pose.position()) {
                        continue;
                    }
                    let id = RobotId::new(side, num as u8);
                    match mine.iter_mut().find(|(r, _)| *r == id) {
                        Some(slot) => slot.1 = pose,
                        None => mine.push((id, pose)),
                    }
                }
            }
            placed.extend(mine);
        }
        let limit = 1.1 * self.sizes.robot;
        let collides = placed.iter().enumerate().any(|(i, (_, a))| {
            placed[i + 1..]
                .iter()
                .any(|(_, b)| a.position().distance(b.position()) <= limit)
        });
        if collides {
            self.sum.collisions += 1;
            eprintln!(
                "robosoc referee: the teams' placements collide: placing both teams by default"
            );
            placed = defaults;
        }
        self.replace(&placed, set.ball);
        self.repositioned = true;
        self.send(vssref::Foul::Stop, None, vssref::Quadrant::NoQuadrant);
        self.phase = Phase::Stop {
            until: self.t + self.a.transition,
            replace_until: self.t + 0.5,
            placed,
            ball: set.ball,
        };
        Ok(())
    }

    fn replace(&mut self, robots: &[(RobotId, Pose)], ball: Vec2) {
        let p = fira::replacement_packet(robots, Some((ball, Vec2::ZERO)));
        let _ = udp::send(&self.sim_out, &p.encode_to_vec());
        self.repositioned = true;
    }

    fn take_placements(&mut self) -> Result<()> {
        while let Some((n, _)) = udp::recv(&self.placements_in, &mut self.buf)
            .map_err(|e| io_fail("placement socket", e))?
        {
            let Ok(p) = vssref::decode_placement(&self.buf[..n]) else {
                self.sum.bad_packets += 1;
                continue;
            };
            // Only a placement inside the window counts; the last one of a team wins.
            if let (Phase::Window { .. }, Some((colour, poses))) =
                (&self.phase, vssref::placement_poses(&p))
            {
                self.received[idx(colour.side())] = Some(poses);
            }
        }
        Ok(())
    }

    /// The half's clock for VSSRef's timestamp.
    fn half_clock(&self) -> f64 {
        (self.game_time - (self.half - 1) as f64 * self.cfg.half_duration).max(0.0)
    }

    fn send(&mut self, foul: vssref::Foul, team: Option<Colour>, q: vssref::Quadrant) {
        let half = match self.half {
            1 => vssref::Half::FirstHalf,
            _ => vssref::Half::SecondHalf,
        };
        let c = vssref::command(foul, team, q, half, self.half_clock());
        let _ = udp::send(&self.commands_out, &c.encode_to_vec());
        *self
            .sum
            .commands
            .entry(foul.as_str_name().into())
            .or_default() += 1;
    }

    fn event(&mut self, kind: RefereeEventKind) {
        let e = RefereeEvent {
            frame: self.frame,
            time: self.game_time,
            kind,
            score: self.score,
        };
        self.sum.events.push(format!("{} {}", e.frame, e));
        self.pending_events.push(e);
    }

    fn log_frame(&mut self) -> Result<()> {
        let events = std::mem::take(&mut self.pending_events);
        let repositioned = std::mem::take(&mut self.repositioned);
        let Some(w) = self.writer.as_mut() else {
            return Ok(());
        };
        let (truth_robots, truth_ball) = record::truth(&self.world);
        let f = proto::Frame {
            frame_number: self.frame,
            sim_time: self.t,
            capture_time: self.t,
            tracked_robots: truth_robots.clone(),
            tracked_ball: Some(truth_ball),
            truth_robots,
            truth_ball: Some(truth_ball),
            events: events.iter().map(|e| record::event(e, self.half)).collect(),
            score_home: self.score.home,
            score_away: self.score.away,
            half: self.half,
            repositioned,
            ..proto::Frame::default()
        };
        w.write_frame(&f).map_err(|e| Error::Log(e.to_string()))
    }

    fn finish(mut self) -> Result<RefereeSummary> {
        if let Some(w) = self.writer.take() {
            w.finish().map_err(|e| Error::Log(e.to_string()))?;
        }
        self.sum.frames = self.frame;
        self.sum.game_time_s = self.game_time;
        self.sum.sim_time_s = self.t - self.t0.unwrap_or(self.t);
        self.sum.wall_s = self.started.elapsed().as_secs_f64();
        self.sum.goals_blue = self.score.home;
        self.sum.goals_yellow = self.score.away;
        if self.sum.sim_time_s > 0.0 {
            self.sum.game_on_share = self.game_on_time / self.sum.sim_time_s;
        }
        Ok(self.sum)
    }
}

/// Robots per team the field's league plays with.
fn field_robots(field: &FieldGeometry) -> usize {
    if field.length > 2.0 {
        5
    } else {
        3
    }
}
