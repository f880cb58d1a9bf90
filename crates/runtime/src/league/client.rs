//! `robosoc play`: our team on an outside world — FIRASim's Environment (or SSL-Vision's
//! cameras) in, [`TeamPipeline`] in between, FIRASim's command port (or the radio) out,
//! following a VSSReferee's commands with the set-piece placements of [`setpiece`].

use prost::Message;
use robosoc_geom::{FieldGeometry, FieldPreset, Pose, RobotId, Side, TeamFrame};
use robosoc_league::fira::Colour;
use robosoc_league::udp;
use robosoc_league::vssref::{self, VssRefCommand};
use robosoc_log::{proto, record, LogWriter};
use robosoc_motion::StallGuard;
use robosoc_play::setpiece::{SetPiece, Sizes};
use robosoc_play::GameEvent;
use robosoc_radio::{self as radio, Radio, RadioFormat};
use serde::Serialize;
use std::collections::BTreeMap;
use std::net::UdpSocket;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use super::io::{CommandSink, FiraSink, FiraSource, Polled, SourceFrame, SslSource, WorldSource};
use super::{attack_of, iface, io_fail, load_config, usage};
use crate::config::{MatchConfig, TeamConfig};
use crate::pipeline::{Mode, TeamCommand, TeamPipeline, Tracking};
use crate::{Error, Result};

/// The settings of `robosoc play`: our team on an outside world.
#[derive(Debug, Clone)]
pub struct PlayOptions {
    /// Play in FIRASim (or `robosoc sim serve --fira`): its Environment is our vision, our
    /// wheel commands go to its command port.
    pub fira: bool,
    /// Our team's colour.
    pub team: String,
    /// FIRASim's vision address (multicast group or unicast).
    pub vision_addr: String,
    /// FIRASim's command address.
    pub command_addr: String,
    /// Vision from a real SSL-Vision instead: `ssl-vision:ADDR` (e.g. ssl-vision:224.5.23.2:10006).
    pub vision: Option<String>,
    /// Wheel commands to real robots instead: `serial:PATH[@BAUD]` or `udp:HOST:PORT`.
    pub radio: Option<String>,
    /// Radio packet layout (start byte, speed bytes, full-scale m/s, checksum).
    pub radio_format: String,
    /// Radio batches per second.
    pub radio_rate: f64,
    /// Interface address for multicast.
    pub iface: String,
    /// Our strategy (stbc, chaser, idle).
    pub strategy: String,
    /// Motion controller (default: the configuration's).
    pub controller: Option<String>,
    /// Direction our team attacks: auto (blue +x, yellow -x, as FIRASim scores), +x or -x.
    pub attack: String,
    /// Robots in our team (default: the field preset's).
    pub robots: Option<usize>,
    /// Field preset until the simulator or SSL-Vision announces its geometry.
    pub field: String,
    /// Robot profile (`firasim`, `thesis` or a TOML file): the wheel radius and the
    /// controllers' limits (and, in the server, the simulated robots and ball).
    pub robot: String,
    /// Wheel radius (m) converting between wheel rad/s and rim speeds (default: the profile's).
    pub wheel_radius: Option<f64>,
    /// Follow a VSSReferee whose commands arrive here (224.5.23.2:10003 without a value).
    pub vssref: Option<String>,
    /// Where our VSSRef_Placement answers go.
    pub placement_addr: String,
    /// Stop after this many seconds of the simulator's clock (FIRASim steps at 60 Hz).
    pub seconds: Option<f64>,
    /// Exit when no vision arrives for this many seconds (after the first frame).
    pub quit_after_silence: Option<f64>,
    /// Link loss: stop every robot when no vision arrives for this long (ms).
    pub stop_after_ms: u64,
    /// Hysteresis on which field robot covers the upper half (cm; stbc), so attacker and
    /// defender do not trade places at every step when side by side.
    pub role_hysteresis_cm: f64,
    /// Back a robot off when its wheels drive but it does not move (see
    /// `robosoc_motion::stall`); `None` sends the controllers' commands unchanged.
    pub stall_escape: Option<robosoc_motion::StallParams>,
    /// Match configuration TOML (tracking, motion and strategy parameters).
    pub config: Option<PathBuf>,
    /// Write our side of the match as a robosoc log (MCAP): detections, tracked world, every
    /// robot's command with its state path, the score; our team is the log's home team.
    pub log: Option<PathBuf>,
}

/// The log metadata of our side of an outside match: our team is the home team, in its real
/// colour; there is no camera model (the vision is outside).
fn play_metadata(
    cfg: &MatchConfig,
    runner: &TeamPipeline,
    colour: Colour,
    robots: usize,
    vision: &str,
) -> proto::Metadata {
    let ids: Vec<RobotId> = [Side::Home, Side::Away]
        .iter()
        .flat_map(|&s| (0..robots as u8).map(move |k| RobotId::new(s, k)))
        .collect();
    proto::Metadata {
        home_team: runner.strategy_name().to_string(),
        away_team: "opponent".into(),
        home_colour: colour.name().into(),
        away_colour: colour.other().name().into(),
        ..crate::match_loop::metadata(
            cfg,
            runner.field(),
            &ids,
            None,
            vision,
            runner.tracker_name(),
            runner.controller_name(),
        )
    }
}

/// What a `robosoc play` session did.
#[derive(Debug, Clone, Serialize, Default)]
pub struct PlaySummary {
    /// Our colour.
    pub team: String,
    /// Vision frames used.
    pub frames: u64,
    /// Command batches sent.
    pub commands_sent: u64,
    /// Datagrams that did not decode (dropped).
    pub bad_packets: u64,
    /// Times vision fell silent past the stop time (robots stopped).
    pub link_losses: u64,
    /// Times the world jumped (set pieces) and the team started over.
    pub resets: u64,
    /// Our goals: the referee's (a kick-off for the other team during play is our goal, as
    /// VSSReferee awards it) when we follow one, else the simulator's score.
    pub goals_for: u32,
    /// Their goals.
    pub goals_against: u32,
    /// Stop commands repeated while vision was lost (a lost datagram must not leave a robot
    /// driving: FIRASim keeps the last command in force).
    pub stops_repeated: u64,
    /// Role changes of our field robots (attacker ↔ defender), all robots together.
    pub role_changes: u64,
    /// The same per minute of the simulator's clock.
    pub role_changes_per_minute: f64,
    /// Frames logged as repositioned (a teleport seen in the data or a set piece placed).
    pub repositioned_frames: u64,
    /// Back-offs of robots that pushed without moving (stall escape).
    pub stall_escapes: u64,
    /// Referee commands handled, by foul.
    pub referee_commands: BTreeMap<String, u64>,
    /// Placements sent to the referee.
    pub placements_sent: u64,
    /// The field played on (length × width, m).
    pub field: (f64, f64),
}

/// What our team does on a VSSRef command.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RefereeAction {
    /// GAME_ON: play (after starting over, the robots having been placed).
    Resume,
    /// STOP, HALT or a foul we do not know: every robot stops.
    Halt,
    /// A set piece to take up; `ours` when it is awarded to us.
    SetPiece {
        /// The set piece, in our team frame.
        piece: SetPiece,
        /// Awarded to our team.
        ours: bool,
    },
}

/// The VSSRef command `c` for the team of `colour` attacking in `frame` on `field`.
pub fn referee_action(
    c: &VssRefCommand,
    colour: Colour,
    field: &FieldGeometry,
    frame: TeamFrame,
) -> RefereeAction {
    let ours = vssref::command_team(c) == Some(colour);
    let piece = match vssref::Foul::try_from(c.foul).ok() {
        Some(vssref::Foul::GameOn) => return RefereeAction::Resume,
        Some(vssref::Foul::Stop) | Some(vssref::Foul::Halt) | None => return RefereeAction::Halt,
        Some(vssref::Foul::Kickoff) => SetPiece::KickOff,
        Some(vssref::Foul::FreeBall) => {
            let q =
                vssref::Quadrant::try_from(c.foul_quadrant).unwrap_or(vssref::Quadrant::NoQuadrant);
            let mark = vssref::quadrant_mark(q, field.free_ball_mark).unwrap_or_default();
            SetPiece::FreeBall {
                mark: frame.point_to_team(mark),
            }
        }
        Some(vssref::Foul::PenaltyKick) => SetPiece::PenaltyKick,
        Some(vssref::Foul::GoalKick) => SetPiece::GoalKick,
        Some(vssref::Foul::FreeKick) => SetPiece::FreeKick,
    };
    RefereeAction::SetPiece { piece, ours }
}

/// Our team in an outside match: the configuration's home team (its parameter set), playing
/// `strategy`, with the command line's `controller` when given — which then wins over the
/// configuration's `home_controller` — else the team's own or the match's.
pub fn our_team(cfg: &MatchConfig, strategy: &str, controller: Option<&str>) -> TeamConfig {
    let home = cfg.team(Side::Home);
    TeamConfig {
        strategy: strategy.into(),
        controller: controller.map(str::to_string).or(home.controller.clone()),
        params: home.params.clone(),
    }
}

/// The VSSRef link: its commands in, our placements out.
struct RefereeLink {
    commands: UdpSocket,
    placements: UdpSocket,
}

/// Whether the loop goes on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Flow {
    Go,
    Stop,
}

/// Our team on an outside world: the source, the pipeline, the sink and the referee link.
struct PlayClient {
    opts: PlayOptions,
    cfg: MatchConfig,
    colour: Colour,
    robots: usize,
    team: TeamPipeline,
    source: Box<dyn WorldSource>,
    sink: Box<dyn CommandSink>,
    referee: Option<RefereeLink>,
    sizes: Sizes,
    sum: PlaySummary,
    writer: Option<LogWriter>,
    buf: Vec<u8>,
    last_vision: Option<Instant>,
    silent: bool,
    halted: bool,
    /// The score the referee's commands imply (ours, theirs), once a referee spoke.
    referee_score: Option<(u32, u32)>,
    /// The last referee command (foul, half), to tell a goal's kick-off from a half's.
    last_command: Option<(i32, i32)>,
    /// When the last repeated stop went out.
    last_stop: Option<Instant>,
    /// Each field robot's last role (true = attacker).
    roles: BTreeMap<u8, bool>,
    /// The previous frame's positions, to see teleports.
    previous: Vec<(u8, bool, f64, f64)>,
    /// The next frame is marked repositioned (a set piece was placed).
    placed: bool,
    started: Instant,
    /// The simulator clock of the first frame: `--seconds` counts from it.
    first_sim_time: Option<f64>,
    /// Per robot number, the stall watch (when the escape is on).
    stall: BTreeMap<u8, StallGuard>,
}

/// Runs `robosoc play` until its time is up or vision stays silent, and says what it did.
pub fn run_play(opts: PlayOptions) -> Result<PlaySummary> {
    PlayClient::new(opts)?.run()
}

impl PlayClient {
    fn new(a: PlayOptions) -> Result<Self> {
        let mut cfg = load_config(&a.config)?;
        if let Some(c) = &a.controller {
            cfg.controller = c.clone();
        }
        let profile = crate::config::robot_profile(&a.robot)?;
        cfg.apply_robot(&profile);
        // FIRASim's frames are one 16 ms step apart, not a 60 Hz camera's 1/60 s (unless the
        // configuration says otherwise).
        if a.fira && cfg.tracker.frame_dt == robosoc_geom::FRAME_DT {
            cfg.tracker.frame_dt = robosoc_league::fira::STEP_S;
        }
        cfg.validate()?;
        let wheel_radius = a.wheel_radius.unwrap_or(profile.robot.wheel_radius);
        let colour = Colour::parse(&a.team).map_err(usage)?;
        let attack = attack_of(&a.attack, colour)?;
        let ifc = iface(&a.iface)?;
        let preset = FieldPreset::from_name(&a.field).map_err(usage)?;
        let robots = a.robots.unwrap_or(preset.robots_per_team());
        if !(1..=11).contains(&robots) {
            return Err(usage("--robots must be 1..=11"));
        }
        if !(wheel_radius.is_finite() && wheel_radius > 0.0) {
            return Err(usage("--wheel-radius must be > 0"));
        }
        if !(a.radio_rate.is_finite() && (1.0..=1000.0).contains(&a.radio_rate)) {
            return Err(usage(
                "--radio-rate must be within 1..=1000 batches a second",
            ));
        }
        let base = preset.geometry();
        let mut team_cfg = our_team(&cfg, &a.strategy, a.controller.as_deref());
        if !(a.role_hysteresis_cm.is_finite() && (0.0..=100.0).contains(&a.role_hysteresis_cm)) {
            return Err(usage("--role-hysteresis-cm must be within 0..=100"));
        }
        // Only stbc has role selection to damp.
        if a.role_hysteresis_cm > 0.0 && a.strategy.starts_with("stbc") {
            let mut p = team_cfg.params.clone().unwrap_or_else(|| {
                robosoc_play::StbcParams::for_strategy(&a.strategy).unwrap_or_default()
            });
            p.roles.swap_hysteresis_cm = a.role_hysteresis_cm;
            team_cfg.params = Some(p);
        }
        let team = TeamPipeline::new(
            &cfg,
            &team_cfg,
            Side::Home,
            robots,
            attack,
            base.clone(),
            Tracking::Own,
        )?;
        let poll = Duration::from_millis(5);
        let source: Box<dyn WorldSource> = match (&a.vision, a.fira) {
            (Some(v), _) => {
                let addr = v.strip_prefix("ssl-vision:").ok_or_else(|| {
                    usage(format!(
                        "--vision: '{v}' is not ssl-vision:ADDR (e.g. ssl-vision:224.5.23.2:10006)"
                    ))
                })?;
                let addr = udp::parse_addr("--vision", addr).map_err(usage)?;
                let sock =
                    udp::receiver(addr, ifc, poll).map_err(|e| io_fail("SSL-Vision socket", e))?;
                Box::new(SslSource::new(
                    sock,
                    colour,
                    base.clone(),
                    cfg.vision.nodes.hysteresis,
                ))
            }
            (None, true) => {
                let addr = udp::parse_addr("--vision-addr", &a.vision_addr).map_err(usage)?;
                let sock = udp::receiver(addr, ifc, poll)
                    .map_err(|e| io_fail("FIRASim vision socket", e))?;
                Box::new(FiraSource::new(sock, colour, base.clone()))
            }
            (None, false) => {
                return Err(usage(
                    "no vision: give --fira (FIRASim) or --vision ssl-vision:ADDR",
                ))
            }
        };
        let sink: Box<dyn CommandSink> = match (&a.radio, a.fira) {
            (Some(spec), _) => {
                let format = RadioFormat::parse(&a.radio_format).map_err(usage)?;
                let link = radio::open_link(spec, 115_200).map_err(usage)?;
                Box::new(Radio::new(link, format, a.radio_rate))
            }
            (None, true) => {
                let addr = udp::parse_addr("--command-addr", &a.command_addr).map_err(usage)?;
                let sock =
                    udp::sender(addr, ifc).map_err(|e| io_fail("FIRASim command socket", e))?;
                Box::new(FiraSink::new(sock, colour, wheel_radius))
            }
            (None, false) => {
                return Err(usage(
                    "no output: give --fira (FIRASim) or --radio serial:PATH|udp:HOST:PORT",
                ))
            }
        };
        let referee = match &a.vssref {
            Some(addr) => {
                let r = udp::parse_addr("--vssref", addr).map_err(usage)?;
                let p = udp::parse_addr("--placement-addr", &a.placement_addr).map_err(usage)?;
                let commands = udp::receiver(r, ifc, Duration::from_millis(1))
                    .map_err(|e| io_fail("VSSRef socket", e))?;
                commands
                    .set_nonblocking(true)
                    .map_err(|e| io_fail("VSSRef socket", e))?;
                let placements = udp::sender(p, ifc).map_err(|e| io_fail("placement socket", e))?;
                Some(RefereeLink {
                    commands,
                    placements,
                })
            }
            None => None,
        };
        Ok(PlayClient {
            sizes: Sizes {
                robot: cfg.physics.robot.size,
                ball: cfg.physics.ball.radius,
                free_ball_distance: cfg.referee.free_ball_distance,
            },
            sum: PlaySummary {
                team: colour.name().into(),
                field: (base.length, base.width),
                ..PlaySummary::default()
            },
            opts: a,
            cfg,
            colour,
            robots,
            team,
            source,
            sink,
            referee,
            writer: None,
            buf: vec![0; udp::MAX_DATAGRAM],
            last_vision: None,
            silent: false,
            halted: false,
            referee_score: None,
            last_command: None,
            last_stop: None,
            roles: BTreeMap::new(),
            previous: Vec::new(),
            placed: false,
            started: Instant::now(),
            first_sim_time: None,
            stall: BTreeMap::new(),
        })
    }

    fn run(mut self) -> Result<PlaySummary> {
        loop {
            self.referee_turn()?;
            let flow = match self.source.poll(self.sum.frames)? {
                Polled::Frame(f) => self.on_frame(*f)?,
                Polled::Alive(field) => {
                    if let Some(f) = field {
                        self.set_field(f);
                    }
                    self.last_vision = Some(Instant::now());
                    Flow::Go
                }
                Polled::Field(f) => {
                    self.set_field(f);
                    self.on_quiet()
                }
                Polled::Nothing => self.on_quiet(),
            };
            if flow == Flow::Stop {
                break;
            }
        }
        self.stop_now();
        if let Some(w) = self.writer.take() {
            w.finish().map_err(|e| Error::Log(e.to_string()))?;
        }
        self.sum.resets = self.team.resets();
        self.sum.bad_packets += self.source.bad_packets();
        Ok(self.sum)
    }

    /// Handles what the referee said since the last turn (a bounded number of datagrams, so
    /// that a flood cannot starve the control loop).
    fn referee_turn(&mut self) -> Result<()> {
        let Some(link) = &self.referee else {
            return Ok(());
        };
        let mut budget = 64;
        while let Some((n, _)) =
            udp::recv(&link.commands, &mut self.buf).map_err(|e| io_fail("VSSRef", e))?
        {
            budget -= 1;
            if budget == 0 {
                break;
            }
            let Ok(c) = vssref::decode_command(&self.buf[..n]) else {
                self.sum.bad_packets += 1;
                continue;
            };
            *self
                .sum
                .referee_commands
                .entry(vssref::foul_name(c.foul).to_string())
                .or_default() += 1;
            let (ours, theirs) = count_goal(
                &mut self.referee_score,
                &mut self.last_command,
                self.colour,
                &c,
            );
            self.sum.goals_for = ours;
            self.sum.goals_against = theirs;
            let frame = self.team.team_frame();
            match referee_action(&c, self.colour, self.team.field(), frame) {
                RefereeAction::Resume => {
                    self.halted = false;
                    self.placed = true;
                    resume(&mut self.team);
                }
                RefereeAction::Halt => self.halted = true,
                RefereeAction::SetPiece { piece, ours } => {
                    self.halted = true;
                    let numbers: Vec<u8> = (0..self.robots as u8).collect();
                    let poses: Vec<(u32, Pose)> = self
                        .team
                        .placer()
                        .poses(piece, ours, &numbers, self.team.field(), self.sizes)
                        .into_iter()
                        .map(|(n, p)| (n as u32, frame.pose_to_world(p)))
                        .collect();
                    let msg = vssref::placement(self.colour, &poses).encode_to_vec();
                    if udp::send(&link.placements, &msg).is_ok() {
                        self.sum.placements_sent += 1;
                    }
                    let event = match piece {
                        SetPiece::KickOff => GameEvent::KickOff { ours },
                        SetPiece::PenaltyKick => GameEvent::Penalty { ours },
                        SetPiece::GoalKick => GameEvent::GoalKick { ours },
                        SetPiece::FreeKick => GameEvent::FreeKick { ours },
                        SetPiece::FreeBall { .. } => GameEvent::FreeBall,
                    };
                    self.team.on_event(event);
                }
            }
        }
        Ok(())
    }

    fn set_field(&mut self, g: FieldGeometry) {
        self.sum.field = (g.length, g.width);
        if g != *self.team.field() {
            self.team.set_field(g);
        }
    }

    /// One frame of the world: track, decide, send, log.
    fn on_frame(&mut self, f: SourceFrame) -> Result<Flow> {
        let now = self.started.elapsed().as_secs_f64();
        if let Some(g) = f.field {
            self.set_field(g);
        }
        match (self.referee_score, f.score) {
            (Some((ours, theirs)), _) => {
                self.sum.goals_for = ours;
                self.sum.goals_against = theirs;
            }
            (None, Some((ours, theirs))) => {
                self.sum.goals_for = ours;
                self.sum.goals_against = theirs;
            }
            (None, None) => {}
        }
        let mut det = f.detection;
        // Our own frame count: outside counters (per camera, or a simulator's step) may jump
        // or restart, which the tracker would take for frames missed.
        det.frame_number = self.sum.frames;
        self.last_vision = Some(Instant::now());
        if self.silent {
            self.silent = false;
            eprintln!("robosoc play: vision back");
        }
        self.sum.frames += 1;
        let mode = if self.halted {
            Mode::Halted
        } else {
            Mode::Play
        };
        let repositioned = self.repositioned(&det);
        let mut cmds = self.team.step(&det, mode);
        self.escape_stalls(&mut cmds, det.t_capture, repositioned);
        self.count_roles(&cmds, det.t_capture);
        match self.sink.send(now, &cmds) {
            Ok(true) => self.sum.commands_sent += 1,
            Ok(false) => {}
            // Nobody listening on the command port yet: keep playing.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {}
            Err(e) => eprintln!("robosoc play: sending commands: {e}"),
        }
        self.log_frame(&det, &cmds, repositioned)?;
        if let Some(s) = self.opts.seconds {
            let elapsed = if self.source.simulated_clock() {
                det.t_capture - *self.first_sim_time.get_or_insert(det.t_capture)
            } else {
                self.started.elapsed().as_secs_f64()
            };
            if elapsed >= s {
                return Ok(Flow::Stop);
            }
        }
        Ok(Flow::Go)
    }

    /// Writes our side of the frame to the log, when there is one.
    fn log_frame(
        &mut self,
        det: &robosoc_types::DetectionFrame,
        cmds: &[TeamCommand],
        repositioned: bool,
    ) -> Result<()> {
        let Some(path) = &self.opts.log else {
            return Ok(());
        };
        if self.writer.is_none() {
            let meta = play_metadata(
                &self.cfg,
                &self.team,
                self.colour,
                self.robots,
                self.source.name(),
            );
            self.writer =
                Some(LogWriter::create(path, &meta).map_err(|e| Error::Log(e.to_string()))?);
        }
        if let (Some(w), Some(t)) = (self.writer.as_mut(), self.team.last_tracked()) {
            let (tr, tb) = record::tracked(t);
            let f = proto::Frame {
                frame_number: self.sum.frames - 1,
                sim_time: det.t_capture,
                capture_time: det.t_capture,
                detection: Some(record::detection(det)),
                tracked_robots: tr,
                tracked_ball: tb,
                commands: cmds
                    .iter()
                    .map(|c| proto::RobotCommand {
                        team: record::team(Side::Home),
                        id: c.id.number as u32,
                        state_path: c.state_path.clone(),
                        intent: String::new(),
                        wheel_left: c.wheels.left,
                        wheel_right: c.wheels.right,
                    })
                    .collect(),
                score_home: self.sum.goals_for,
                score_away: self.sum.goals_against,
                repositioned,
                ..proto::Frame::default()
            };
            w.write_frame(&f).map_err(|e| Error::Log(e.to_string()))?;
        }
        Ok(())
    }

    /// Nothing new arrived: link loss stops every robot once; a long silence ends the session.
    fn on_quiet(&mut self) -> Flow {
        let Some(t) = self.last_vision else {
            return Flow::Go;
        };
        let quiet = t.elapsed();
        if quiet > Duration::from_millis(self.opts.stop_after_ms) {
            if !self.silent {
                self.silent = true;
                self.sum.link_losses += 1;
                eprintln!(
                    "robosoc play: no vision for {} ms: stopping every robot",
                    self.opts.stop_after_ms
                );
                self.stop_now();
                self.last_stop = Some(Instant::now());
            } else if self
                .last_stop
                .is_none_or(|t| t.elapsed() >= Duration::from_millis(100))
            {
                // Again every 100 ms until vision returns: one lost datagram must not leave
                // a robot driving on its last command.
                self.stop_now();
                self.sum.stops_repeated += 1;
                self.last_stop = Some(Instant::now());
            }
        }
        match self.opts.quit_after_silence {
            Some(q) if quiet.as_secs_f64() > q => Flow::Stop,
            _ => Flow::Go,
        }
    }

    /// A robot whose wheels drive but which stays put backs off (the watch restarts after a
    /// placement, and while halted nothing drives); the state path says so in the log.
    fn escape_stalls(&mut self, cmds: &mut [TeamCommand], t: f64, repositioned: bool) {
        let Some(params) = self.opts.stall_escape else {
            return;
        };
        let Some(world) = self.team.last_tracked() else {
            return;
        };
        for c in cmds.iter_mut() {
            let g = self
                .stall
                .entry(c.id.number)
                .or_insert_with(|| StallGuard::new(params));
            if repositioned || self.halted {
                g.reset();
                continue;
            }
            let Some(r) = world.robot(c.id) else {
                g.reset();
                continue;
            };
            let before = g.escapes();
            c.wheels = g.filter(t, r.pose, c.wheels);
            self.sum.stall_escapes += g.escapes() - before;
            if g.escaping(t) {
                c.state_path.push_str("/StallEscape");
            }
        }
    }

    /// Counts attacker/defender changes of our field robots (their behaviour machine's name
    /// in the state path).
    fn count_roles(&mut self, cmds: &[TeamCommand], t: f64) {
        for c in cmds {
            let attacker = c.state_path.contains("/Attacker");
            if !attacker && !c.state_path.contains("/Defender") {
                continue;
            }
            if let Some(prev) = self.roles.insert(c.id.number, attacker) {
                if prev != attacker {
                    self.sum.role_changes += 1;
                }
            }
        }
        let t0 = *self.first_sim_time.get_or_insert(t);
        if t - t0 > 1.0 {
            self.sum.role_changes_per_minute = self.sum.role_changes as f64 * 60.0 / (t - t0);
        }
    }

    /// Whether this frame shows robots or ball moved by hand: any of them jumped further than
    /// 0.1 m since the last frame (6 m/s at FIRASim's rate), or a set piece was just placed.
    fn repositioned(&mut self, det: &robosoc_types::DetectionFrame) -> bool {
        let mut now: Vec<(u8, bool, f64, f64)> = det
            .robots_home
            .iter()
            .filter_map(|r| r.robot_id.map(|id| (id as u8, true, r.x, r.y)))
            .chain(
                det.robots_away
                    .iter()
                    .filter_map(|r| r.robot_id.map(|id| (id as u8, false, r.x, r.y))),
            )
            .collect();
        if let Some(b) = det.balls.first() {
            now.push((255, false, b.x, b.y));
        }
        let jumped = now.iter().any(|&(id, home, x, y)| {
            self.previous
                .iter()
                .find(|p| p.0 == id && p.1 == home)
                .is_some_and(|p| (p.2 - x).hypot(p.3 - y) > 0.1)
        });
        self.previous = now;
        let marked = jumped || std::mem::take(&mut self.placed);
        if marked {
            self.sum.repositioned_frames += 1;
        }
        marked
    }

    /// Stops go out at once, outside the radio's rate limit (which they must not reset).
    fn stop_now(&mut self) {
        let ids: Vec<u8> = self.team.stop_all().iter().map(|c| c.id.number).collect();
        match self.sink.stop(&ids) {
            Ok(()) => self.sum.commands_sent += 1,
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {}
            Err(e) => eprintln!("robosoc play: sending the stop: {e}"),
        }
    }
}

/// The score a referee's commands imply, (ours, theirs) after `c`: VSSReferee gives the
/// kick-off to the team that conceded, so a KICKOFF during play, in the same half, is a goal
/// for the other team (a new half's kick-off comes with a new half number).
pub fn count_goal(
    score: &mut Option<(u32, u32)>,
    last: &mut Option<(i32, i32)>,
    ours: Colour,
    c: &vssref::VssRefCommand,
) -> (u32, u32) {
    let s = score.get_or_insert((0, 0));
    if c.foul == vssref::Foul::Kickoff as i32 {
        if let Some((foul, half)) = *last {
            if foul == vssref::Foul::GameOn as i32 && half == c.game_half {
                match vssref::command_team(c) {
                    Some(t) if t == ours => s.1 += 1,
                    Some(_) => s.0 += 1,
                    None => {}
                }
            }
        }
    }
    *last = Some((c.foul, c.game_half));
    *s
}

/// Play resumes (GAME_ON): the team forgets the stoppage's states and is told that play
/// resumes (the pipeline tells it the set piece again first).
fn resume(team: &mut TeamPipeline) {
    team.reset();
    team.on_event(GameEvent::PlayResumes);
}

#[cfg(test)]
mod tests {
    use super::*;
    use robosoc_geom::{Direction, Vec2};
    use robosoc_league::vssref::{command, Foul, Half, Quadrant};

    /// GAME_ON resets the team; the set piece it was placed for is told again, so stbc's
    /// first action (and its penalty aim) runs in the league as on the built-in referee. It did
    /// not: the reset forgot the set piece, and in a real FIRASim match stbc missed its three
    /// penalties aimed at the keeper.
    #[test]
    fn play_resumes_with_the_set_piece_still_known() {
        use robosoc_track::{TrackedBall, TrackedRobot, TrackedWorld};
        let mut cfg = MatchConfig::default();
        cfg.teams[0].params =
            Some(robosoc_play::StbcParams::from_toml("[plays]\nset_pieces = true\n").unwrap());
        let field = FieldPreset::Vsss3v3.geometry();
        let mut team = TeamPipeline::new(
            &cfg,
            &our_team(&cfg, "stbc", None),
            Side::Home,
            3,
            Direction::PositiveX,
            field,
            Tracking::Shared,
        )
        .unwrap();
        let robot = |n: u8, x: f64, y: f64| TrackedRobot {
            id: RobotId::new(Side::Home, n),
            pose: Pose::new(x, y, 0.0),
            vel: Vec2::ZERO,
            omega: 0.0,
            visible: true,
            missing_frames: 0,
            health: Default::default(),
        };
        let world = TrackedWorld {
            frame: 0,
            time: 0.0,
            robots: vec![
                robot(0, -0.7, 0.0),
                robot(1, -0.07, 0.0),
                robot(2, -0.3, 0.3),
            ],
            ball: Some(TrackedBall {
                pos: Vec2::ZERO,
                vel: Vec2::ZERO,
                visible: true,
                missing_frames: 0,
                health: Default::default(),
            }),
        };
        let strikes = |team: &mut TeamPipeline| {
            team.decide(&world, Mode::Play)
                .iter()
                .filter(|c| c.state_path == "Stbc/SetPiece/KickOff/Strike")
                .count()
        };
        team.on_event(GameEvent::KickOff { ours: true });
        resume(&mut team);
        assert_eq!(strikes(&mut team), 1);
        // The set piece is told again once: without a new one, the next reset leaves normal
        // play.
        resume(&mut team);
        assert_eq!(strikes(&mut team), 0);
    }

    fn act(foul: Foul, team: Option<Colour>, q: Quadrant, attack: Direction) -> RefereeAction {
        let field = FieldPreset::Vsss3v3.geometry();
        let c = command(foul, team, q, Half::FirstHalf, 1.0);
        referee_action(&c, Colour::Yellow, &field, TeamFrame::new(attack))
    }

    #[test]
    fn our_team_takes_the_home_parameters_and_the_command_lines_controller() {
        let mut cfg = MatchConfig::default();
        cfg.teams[0].controller = Some("pd".into());
        cfg.teams[1].controller = Some("polar".into());
        let t = our_team(&cfg, "stbc", Some("tta"));
        assert_eq!(
            (t.strategy.as_str(), t.controller.as_deref()),
            ("stbc", Some("tta"))
        );
        let t = our_team(&cfg, "chaser", None);
        assert_eq!(t.controller.as_deref(), Some("pd"));
    }

    #[test]
    fn vssref_commands_become_the_teams_actions() {
        let d = Direction::NegativeX;
        let none = Quadrant::NoQuadrant;
        assert_eq!(act(Foul::GameOn, None, none, d), RefereeAction::Resume);
        assert_eq!(act(Foul::Stop, None, none, d), RefereeAction::Halt);
        assert_eq!(act(Foul::Halt, None, none, d), RefereeAction::Halt);
        assert_eq!(
            act(Foul::Kickoff, Some(Colour::Yellow), none, d),
            RefereeAction::SetPiece {
                piece: SetPiece::KickOff,
                ours: true
            }
        );
        assert_eq!(
            act(Foul::PenaltyKick, Some(Colour::Blue), none, d),
            RefereeAction::SetPiece {
                piece: SetPiece::PenaltyKick,
                ours: false
            }
        );
        // The free-ball mark of quadrant 1 (x > 0, y > 0 in the world) in the team's frame:
        // as it is for a team attacking +x, turned half round for one attacking -x.
        let m = FieldPreset::Vsss3v3.geometry().free_ball_mark;
        for (attack, want) in [
            (Direction::PositiveX, Vec2::new(m.x, m.y)),
            (Direction::NegativeX, Vec2::new(-m.x, -m.y)),
        ] {
            match act(Foul::FreeBall, None, Quadrant::Quadrant1, attack) {
                RefereeAction::SetPiece {
                    piece: SetPiece::FreeBall { mark },
                    ours: false,
                } => assert!(mark.distance(want) < 1e-9, "{mark:?} != {want:?}"),
                other => panic!("{other:?}"),
            }
        }
    }

    #[test]
    fn the_client_keeps_the_referees_score() {
        // FIRASim's goals stay 0; VSSReferee's kick-offs tell who conceded.
        let (mut score, mut last) = (None, None);
        let mut feed = |foul: Foul, team: Option<Colour>, half: Half| {
            let c = command(foul, team, Quadrant::NoQuadrant, half, 0.0);
            count_goal(&mut score, &mut last, Colour::Blue, &c)
        };
        assert_eq!(
            feed(Foul::Kickoff, Some(Colour::Blue), Half::FirstHalf),
            (0, 0)
        );
        feed(Foul::Stop, None, Half::FirstHalf);
        feed(Foul::GameOn, None, Half::FirstHalf);
        // Yellow kicks off during play: we scored.
        assert_eq!(
            feed(Foul::Kickoff, Some(Colour::Yellow), Half::FirstHalf),
            (1, 0)
        );
        feed(Foul::Stop, None, Half::FirstHalf);
        feed(Foul::GameOn, None, Half::FirstHalf);
        assert_eq!(
            feed(Foul::Kickoff, Some(Colour::Blue), Half::FirstHalf),
            (1, 1)
        );
        feed(Foul::GameOn, None, Half::FirstHalf);
        // The second half's kick-off is not a goal; a free ball is not either.
        assert_eq!(
            feed(Foul::Kickoff, Some(Colour::Yellow), Half::SecondHalf),
            (1, 1)
        );
        feed(Foul::GameOn, None, Half::SecondHalf);
        assert_eq!(feed(Foul::FreeBall, None, Half::SecondHalf), (1, 1));
    }
}
