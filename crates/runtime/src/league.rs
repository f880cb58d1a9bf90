//! The league's own tools, spoken over UDP: `robosoc play` (our team in FIRASim — or on a real
//! SSL-Vision with a radio — following a VSSReferee) and `robosoc sim serve --fira` (our
//! physics and referee behind FIRASim's protocol, with a seed and a synchronous mode, and
//! VSSRef commands for outside teams).
//!
//! Protocol details live in `robosoc_league::{fira, ssl, vssref, radio}`; this module runs the
//! loops: sockets in, the team's stages ([`TeamPipeline`]) or the simulator, sockets out.

use prost::Message;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robosoc_geom::{Direction, FieldGeometry, FieldPreset, Pose, RobotId, Side, WheelSpeeds};
use robosoc_league::fira::{self, Colour};
use robosoc_league::{ssl, udp, vssref};
use robosoc_play::setpiece::{self, SetPiece, Sizes};
use robosoc_play::GameEvent;
use robosoc_radio::{self as radio, Radio, RadioFormat};
use robosoc_sim::{Referee, RefereeEventKind, Simulator};
use serde::Serialize;
use std::collections::BTreeMap;
use std::net::{Ipv4Addr, UdpSocket};
use std::path::PathBuf;
use std::time::{Duration, Instant};

use crate::config::{MatchConfig, TeamConfig};
use crate::pipeline::{Mode, TeamCommand, TeamPipeline, Tracking};
use crate::Error;
use robosoc_log::{proto, record, LogWriter};

type Fail = Error;

fn usage(e: impl std::fmt::Display) -> Fail {
    Error::Invalid(e.to_string())
}

fn io_fail(what: &str, e: std::io::Error) -> Fail {
    Error::io(what, e)
}

fn load_config(p: &Option<PathBuf>) -> Result<MatchConfig, Fail> {
    match p {
        Some(p) => MatchConfig::load(p),
        None => Ok(MatchConfig::default()),
    }
}

fn iface(s: &str) -> Result<Ipv4Addr, Fail> {
    s.parse()
        .map_err(|_| usage(format!("--iface: '{s}' is not an IPv4 address")))
}

fn attack_of(s: &str, colour: Colour) -> Result<Direction, Fail> {
    match s {
        // FIRASim counts a ball past +x as a blue goal: blue attacks +x.
        "auto" => Ok(match colour {
            Colour::Blue => Direction::PositiveX,
            Colour::Yellow => Direction::NegativeX,
        }),
        "+x" => Ok(Direction::PositiveX),
        "-x" => Ok(Direction::NegativeX),
        o => Err(usage(format!(
            "--attack: '{o}' is not auto, +x or -x (the direction our team attacks)"
        ))),
    }
}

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
    /// Wheel radius (m) converting our rim speeds to FIRASim's wheel rad/s.
    pub wheel_radius: f64,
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
    /// Match configuration TOML (tracking, motion and strategy parameters).
    pub config: Option<PathBuf>,
    /// Write our side of the match as a robosoc log (MCAP): detections, tracked world, every
    /// robot's command with its state path, the score; our team is the log's home team.
    pub log: Option<PathBuf>,
}

/// The log metadata of our side of an outside match.
fn play_metadata(
    cfg: &MatchConfig,
    runner: &TeamPipeline,
    colour: Colour,
    robots: usize,
    vision: &str,
) -> proto::Metadata {
    let rp = &cfg.physics.robot;
    proto::Metadata {
        format_version: robosoc_log::FORMAT_VERSION,
        robosoc_version: env!("CARGO_PKG_VERSION").to_string(),
        seed: cfg.seed,
        frame_rate: robosoc_geom::FRAME_RATE,
        field: Some(record::field(runner.field())),
        home_team: runner.strategy_name().to_string(),
        away_team: "opponent".into(),
        robots: [Side::Home, Side::Away]
            .iter()
            .flat_map(|&s| (0..robots as u32).map(move |id| (s, id)))
            .map(|(s, id)| proto::RobotInfo {
                team: record::team(s),
                id,
                mass: rp.mass,
                size: rp.size,
                inertia: rp.inertia(),
                wheel_base: rp.wheel_base,
            })
            .collect(),
        camera: None,
        vision: vision.into(),
        tracking: runner.tracker_name().to_string(),
        motion: runner.controller_name().to_string(),
        config_toml: cfg.to_toml(),
        start_time: crate::clock::now_rfc3339(),
        home_colour: colour.name().into(),
        away_colour: colour.other().name().into(),
        ball_radius: cfg.physics.ball.radius,
        ball_mass: cfg.physics.ball.mass,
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
    /// Last score seen (FIRASim): ours.
    pub goals_for: u32,
    /// Last score seen (FIRASim): theirs.
    pub goals_against: u32,
    /// Referee commands handled, by foul.
    pub referee_commands: BTreeMap<String, u64>,
    /// Placements sent to the referee.
    pub placements_sent: u64,
    /// The field played on (length × width, m).
    pub field: (f64, f64),
}

enum Source {
    Fira(UdpSocket),
    Ssl(UdpSocket),
}

enum Sink {
    Fira(UdpSocket),
    Radio(Radio),
}

/// Runs `robosoc play`.
pub fn run_play(a: PlayOptions) -> Result<PlaySummary, Fail> {
    let mut cfg = load_config(&a.config)?;
    if let Some(c) = &a.controller {
        cfg.controller = c.clone();
    }
    let colour = Colour::parse(&a.team).map_err(usage)?;
    let attack = attack_of(&a.attack, colour)?;
    let ifc = iface(&a.iface)?;
    let preset = FieldPreset::from_name(&a.field).map_err(|e| usage(e.to_string()))?;
    let robots = a.robots.unwrap_or(preset.robots_per_team());
    if !(1..=11).contains(&robots) {
        return Err(usage("--robots must be 1..=11"));
    }
    if !(a.wheel_radius.is_finite() && a.wheel_radius > 0.0) {
        return Err(usage("--wheel-radius must be > 0"));
    }
    if !(a.radio_rate.is_finite() && (1.0..=1000.0).contains(&a.radio_rate)) {
        return Err(usage(
            "--radio-rate must be within 1..=1000 batches a second",
        ));
    }
    let base = preset.geometry();
    let team = TeamConfig {
        strategy: a.strategy.clone(),
        ..cfg.team(Side::Home).clone()
    };
    let mut runner = TeamPipeline::new(
        &cfg,
        &team,
        Side::Home,
        robots,
        attack,
        base.clone(),
        Tracking::Own,
    )?;

    let poll = Duration::from_millis(5);
    let source = match (&a.vision, a.fira) {
        (Some(v), _) => {
            let addr = v.strip_prefix("ssl-vision:").ok_or_else(|| {
                usage(format!(
                    "--vision: '{v}' is not ssl-vision:ADDR (e.g. ssl-vision:224.5.23.2:10006)"
                ))
            })?;
            let addr = udp::parse_addr("--vision", addr).map_err(usage)?;
            Source::Ssl(
                udp::receiver(addr, ifc, poll).map_err(|e| io_fail("SSL-Vision socket", e))?,
            )
        }
        (None, true) => {
            let addr = udp::parse_addr("--vision-addr", &a.vision_addr).map_err(usage)?;
            Source::Fira(
                udp::receiver(addr, ifc, poll).map_err(|e| io_fail("FIRASim vision socket", e))?,
            )
        }
        (None, false) => {
            return Err(usage(
                "no vision: give --fira (FIRASim) or --vision ssl-vision:ADDR",
            ))
        }
    };
    let mut sink = match (&a.radio, a.fira) {
        (Some(spec), _) => {
            let format = RadioFormat::parse(&a.radio_format).map_err(usage)?;
            let link = radio::open_link(spec, 115_200).map_err(usage)?;
            Sink::Radio(Radio::new(link, format, a.radio_rate))
        }
        (None, true) => {
            let addr = udp::parse_addr("--command-addr", &a.command_addr).map_err(usage)?;
            Sink::Fira(udp::sender(addr, ifc).map_err(|e| io_fail("FIRASim command socket", e))?)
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
            let rs = udp::receiver(r, ifc, Duration::from_millis(1))
                .map_err(|e| io_fail("VSSRef socket", e))?;
            rs.set_nonblocking(true)
                .map_err(|e| io_fail("VSSRef socket", e))?;
            Some((
                rs,
                udp::sender(p, ifc).map_err(|e| io_fail("placement socket", e))?,
            ))
        }
        None => None,
    };

    let sizes = Sizes {
        robot: cfg.physics.robot.size,
        ball: cfg.physics.ball.radius,
        free_ball_distance: cfg.referee.free_ball_distance,
    };
    let mut sum = PlaySummary {
        team: colour.name().into(),
        field: (base.length, base.width),
        ..PlaySummary::default()
    };
    let mut buf = vec![0u8; udp::MAX_DATAGRAM];
    let mut last_datagram: Vec<u8> = Vec::new();
    let mut step_clock = false;
    let mut cams = robosoc_vision::merge::CameraMerge::new(cfg.vision.nodes.hysteresis);
    let mut writer: Option<LogWriter> = None;
    let mut last_vision: Option<Instant> = None;
    let mut silent = false;
    let mut halted = false;
    let mut warned = false;
    let started = Instant::now();
    let send = |sink: &mut Sink, cmds: &[TeamCommand], now: f64, sum: &mut PlaySummary| {
        let r = match sink {
            Sink::Fira(s) => {
                let wheels: Vec<(u32, WheelSpeeds)> = cmds
                    .iter()
                    .map(|c| (c.id.number as u32, c.wheels))
                    .collect();
                let p = fira::commands_packet(colour, &wheels, a.wheel_radius);
                udp::send(s, &p.encode_to_vec()).map(|_| true)
            }
            Sink::Radio(r) => {
                let wheels: Vec<(u8, WheelSpeeds)> =
                    cmds.iter().map(|c| (c.id.number, c.wheels)).collect();
                r.send(now, &wheels)
            }
        };
        match r {
            Ok(true) => sum.commands_sent += 1,
            Ok(false) => {}
            // Nobody listening on the command port yet: keep playing.
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {}
            Err(e) => eprintln!("robosoc play: sending commands: {e}"),
        }
    };
    // Stops go out at once, outside the radio's rate limit (which they must not reset).
    let stop_now = |sink: &mut Sink, runner: &TeamPipeline, sum: &mut PlaySummary| {
        let ids: Vec<u8> = runner.stop_all().iter().map(|c| c.id.number).collect();
        let r = match sink {
            Sink::Fira(s) => {
                let wheels: Vec<(u32, WheelSpeeds)> =
                    ids.iter().map(|&n| (n as u32, WheelSpeeds::STOP)).collect();
                udp::send(
                    s,
                    &fira::commands_packet(colour, &wheels, a.wheel_radius).encode_to_vec(),
                )
            }
            Sink::Radio(r) => r.stop(&ids),
        };
        match r {
            Ok(()) => sum.commands_sent += 1,
            Err(e) if e.kind() == std::io::ErrorKind::ConnectionRefused => {}
            Err(e) => eprintln!("robosoc play: sending the stop: {e}"),
        }
    };
    loop {
        // 1. Referee commands.
        if let Some((rs, ps)) = &referee {
            let mut budget = 64;
            while let Some((n, _)) = udp::recv(rs, &mut buf).map_err(|e| io_fail("VSSRef", e))? {
                // A flood must not starve the control loop: the rest waits for the next turn.
                budget -= 1;
                if budget == 0 {
                    break;
                }
                let Ok(c) = vssref::decode_command(&buf[..n]) else {
                    sum.bad_packets += 1;
                    continue;
                };
                *sum.referee_commands
                    .entry(vssref::foul_name(c.foul).to_string())
                    .or_default() += 1;
                let foul = vssref::Foul::try_from(c.foul).ok();
                let ours = vssref::command_team(&c) == Some(colour);
                let frame = robosoc_geom::TeamFrame::new(runner.attack());
                let piece = match foul {
                    Some(vssref::Foul::GameOn) => {
                        halted = false;
                        runner.reset();
                        runner.on_event(GameEvent::PlayResumes);
                        None
                    }
                    Some(vssref::Foul::Stop) | Some(vssref::Foul::Halt) | None => {
                        halted = true;
                        None
                    }
                    Some(vssref::Foul::Kickoff) => Some(SetPiece::KickOff),
                    Some(vssref::Foul::FreeBall) => {
                        let q = vssref::Quadrant::try_from(c.foul_quadrant)
                            .unwrap_or(vssref::Quadrant::NoQuadrant);
                        let mark = vssref::quadrant_mark(q, runner.field().free_ball_mark)
                            .unwrap_or_default();
                        Some(SetPiece::FreeBall {
                            mark: frame.point_to_team(mark),
                        })
                    }
                    Some(vssref::Foul::PenaltyKick) => Some(SetPiece::PenaltyKick),
                    Some(vssref::Foul::GoalKick) => Some(SetPiece::GoalKick),
                    Some(vssref::Foul::FreeKick) => Some(SetPiece::FreeKick),
                };
                if let Some(piece) = piece {
                    halted = true;
                    let numbers: Vec<u8> = (0..robots as u8).collect();
                    let poses: Vec<(u32, Pose)> =
                        setpiece::poses(piece, ours, &numbers, runner.field(), sizes)
                            .into_iter()
                            .map(|(n, p)| (n as u32, frame.pose_to_world(p)))
                            .collect();
                    let msg = vssref::placement(colour, &poses).encode_to_vec();
                    if udp::send(ps, &msg).is_ok() {
                        sum.placements_sent += 1;
                    }
                    runner.on_event(match piece {
                        SetPiece::KickOff => GameEvent::KickOff { ours },
                        SetPiece::PenaltyKick => GameEvent::Penalty { ours },
                        _ => GameEvent::FreeBall,
                    });
                }
            }
        }

        // 2. Vision.
        let got = match &source {
            Source::Fira(s) | Source::Ssl(s) => {
                udp::recv(s, &mut buf).map_err(|e| io_fail("vision socket", e))?
            }
        };
        // The server of the synchronous mode repeats a step nobody answered: answer it once.
        let repeat = match (&got, &source) {
            (Some((n, _)), Source::Fira(_)) => {
                let same = last_datagram == buf[..*n];
                if !same {
                    last_datagram.clear();
                    last_datagram.extend_from_slice(&buf[..*n]);
                }
                same
            }
            _ => false,
        };
        if repeat {
            // The simulator is waiting for someone else, not gone.
            last_vision = Some(Instant::now());
        }
        let detection = match (got.filter(|_| !repeat), &source) {
            (Some((n, _)), Source::Fira(_)) => match fira::decode_environment(&buf[..n]) {
                Ok(env) => {
                    if let Some(f) = env.field.as_ref() {
                        if f.length > 0.0 {
                            if let Some(g) = fira::field_geometry(f, &base) {
                                if (g.length, g.width) != sum.field {
                                    sum.field = (g.length, g.width);
                                }
                                if g != *runner.field() {
                                    runner.set_field(g);
                                }
                            }
                        }
                    }
                    let (f, ag) = match colour {
                        Colour::Blue => (env.goals_blue, env.goals_yellow),
                        Colour::Yellow => (env.goals_yellow, env.goals_blue),
                    };
                    sum.goals_for = f;
                    sum.goals_against = ag;
                    // The simulator's step count is its clock (60 steps a second); a simulator
                    // that leaves it unset gets frame times from our own clock instead, so
                    // the tracker never sees two frames at one instant.
                    if env.step > 0 {
                        step_clock = true;
                    }
                    let t = if step_clock {
                        env.step as f64 * robosoc_geom::FRAME_DT
                    } else {
                        started.elapsed().as_secs_f64()
                    };
                    Some(fira::environment_to_detection(&env, colour, t))
                }
                Err(e) => {
                    sum.bad_packets += 1;
                    if !warned {
                        eprintln!("robosoc play: dropping a datagram: {e}");
                        warned = true;
                    }
                    None
                }
            },
            (Some((n, _)), Source::Ssl(_)) => match ssl::decode(&buf[..n]) {
                Ok(p) => {
                    if let Some(g) = p.geometry.as_ref() {
                        if let Some(f) = ssl::field_from_geometry(g, &base) {
                            sum.field = (f.length, f.width);
                            if f != *runner.field() {
                                runner.set_field(f);
                            }
                        }
                    }
                    let home = match colour {
                        Colour::Blue => ssl::HomeColour::Blue,
                        Colour::Yellow => ssl::HomeColour::Yellow,
                    };
                    // Several cameras (SSL-Vision's, or vision nodes): the latest of each,
                    // merged [§3.8] whenever the lowest-numbered camera delivers.
                    match p.detection.as_ref() {
                        Some(d) => {
                            let d = ssl::ssl_to_detection(d, home);
                            let cam = d.camera_id;
                            cams.add(d);
                            last_vision = Some(Instant::now());
                            (cam == cams.clock_camera()).then(|| cams.take(sum.frames))
                        }
                        None => None,
                    }
                }
                Err(e) => {
                    sum.bad_packets += 1;
                    if !warned {
                        eprintln!("robosoc play: dropping a datagram: {e}");
                        warned = true;
                    }
                    None
                }
            },
            (None, _) => None,
        };
        let now = started.elapsed().as_secs_f64();
        match detection {
            Some(mut det) => {
                // Our own frame count: outside counters (per camera, or a simulator's step)
                // may jump or restart, which the tracker would take for frames missed.
                det.frame_number = sum.frames;
                last_vision = Some(Instant::now());
                if silent {
                    silent = false;
                    eprintln!("robosoc play: vision back");
                }
                sum.frames += 1;
                let mode = if halted { Mode::Halted } else { Mode::Play };
                let cmds = runner.step(&det, mode);
                send(&mut sink, &cmds, now, &mut sum);
                if let Some(path) = &a.log {
                    if writer.is_none() {
                        let vision = match source {
                            Source::Fira(_) => "firasim",
                            Source::Ssl(_) => "ssl-vision",
                        };
                        let meta = play_metadata(&cfg, &runner, colour, robots, vision);
                        writer = Some(
                            LogWriter::create(path, &meta)
                                .map_err(|e| Error::Log(e.to_string()))?,
                        );
                    }
                    if let (Some(w), Some(t)) = (writer.as_mut(), runner.last_tracked()) {
                        let (tr, tb) = record::tracked(t);
                        let f = proto::Frame {
                            frame_number: sum.frames - 1,
                            sim_time: det.t_capture,
                            capture_time: det.t_capture,
                            detection: Some(record::detection(&det)),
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
                            score_home: sum.goals_for,
                            score_away: sum.goals_against,
                            ..proto::Frame::default()
                        };
                        w.write_frame(&f).map_err(|e| Error::Log(e.to_string()))?;
                    }
                }
                if let Some(s) = a.seconds {
                    if det.t_capture >= s && matches!(source, Source::Fira(_)) {
                        break;
                    }
                    if matches!(source, Source::Ssl(_)) && started.elapsed().as_secs_f64() >= s {
                        break;
                    }
                }
            }
            None => {
                if let Some(t) = last_vision {
                    let quiet = t.elapsed();
                    if quiet > Duration::from_millis(a.stop_after_ms) && !silent {
                        silent = true;
                        sum.link_losses += 1;
                        eprintln!(
                            "robosoc play: no vision for {} ms: stopping every robot",
                            a.stop_after_ms
                        );
                        stop_now(&mut sink, &runner, &mut sum);
                    }
                    if let Some(q) = a.quit_after_silence {
                        if quiet.as_secs_f64() > q {
                            break;
                        }
                    }
                }
            }
        }
    }
    stop_now(&mut sink, &runner, &mut sum);
    if let Some(w) = writer {
        w.finish().map_err(|e| Error::Log(e.to_string()))?;
    }
    sum.resets = runner.resets();
    Ok(sum)
}

/// The settings of `robosoc sim serve`: our simulator behind FIRASim's protocol.
#[derive(Debug, Clone)]
pub struct ServeOptions {
    /// Speak FIRASim's protocol (publish Environment, accept Packet).
    pub fira: bool,
    /// Field preset.
    pub field: String,
    /// Seed of the measurement noise (--noise-mm, --noise-deg) and the kick-off ball offset
    /// (--kickoff-jitter-mm): the same seed gives the same match, bit for bit.
    pub seed: u64,
    /// Gaussian noise on every published position (standard deviation, mm), like a real
    /// camera's; 0 publishes the exact state as FIRASim does.
    pub noise_mm: f64,
    /// Gaussian noise on every published orientation (standard deviation, degrees).
    pub noise_deg: f64,
    /// The ball is put down at a random offset up to this far from the centre spot at each
    /// kick-off (mm), so seeds give different matches.
    pub kickoff_jitter_mm: f64,
    /// Match length (s of simulated time).
    pub duration: f64,
    /// Synchronous mode: advance one step once every outside team has sent a command packet
    /// (one step per packet with a single client), as reinforcement-learning users ask
    /// FIRASim for; without it the server steps at 60 Hz of the wall clock.
    pub sync: bool,
    /// Synchronous mode: step anyway when a team has sent nothing for this long (ms).
    pub sync_timeout_ms: u64,
    /// Unpaced: step as fast as possible without waiting for commands (needs no client).
    pub fast: bool,
    /// Who plays blue (robosoc's home): external (a client over the protocol) or a built-in
    /// strategy (chaser, stbc, idle) playing on the exact state.
    pub blue: String,
    /// Who plays yellow (robosoc's away).
    pub yellow: String,
    /// Address the Environment is published to.
    pub vision_addr: String,
    /// Address commands are received on.
    pub command_addr: String,
    /// Interface address for multicast.
    pub iface: String,
    /// Wheel radius (m) converting FIRASim's wheel rad/s to our rim speeds.
    pub wheel_radius: f64,
    /// Publish VSSRef commands for outside teams (224.5.23.2:10003 without a value) and take
    /// their placements.
    pub vssref: Option<String>,
    /// Where teams' VSSRef_Placement arrive.
    pub placement_addr: String,
    /// Steps the game stays stopped after a VSSRef foul while placements arrive.
    pub placement_steps: u32,
    /// Match configuration TOML (physics, referee, robots per team).
    pub config: Option<PathBuf>,
    /// Write the match log (MCAP) here: the exact state (as truth and as the tracked state
    /// the teams were sent), every robot's wheel command, the referee's events and the score,
    /// for `robosoc stats`, `plot` and `serve`.
    pub log: Option<PathBuf>,
}

/// What a `robosoc sim serve` run did.
#[derive(Debug, Clone, Serialize, Default)]
pub struct ServeSummary {
    /// Steps simulated.
    pub steps: u64,
    /// Simulated seconds.
    pub duration_s: f64,
    /// Wall-clock seconds.
    pub wall_s: f64,
    /// Blue goals.
    pub goals_blue: u32,
    /// Yellow goals.
    pub goals_yellow: u32,
    /// Command packets received, by colour.
    pub packets: BTreeMap<String, u64>,
    /// Replacement packets applied.
    pub replacements: u64,
    /// Datagrams that did not decode.
    pub bad_packets: u64,
    /// Synchronous steps taken on the time-out (a team was silent): the steps.
    pub sync_timeouts: Vec<u64>,
    /// VSSRef commands published.
    pub referee_commands: u64,
    /// VSSRef placements applied.
    pub placements: u64,
    /// Referee events, in order.
    pub events: Vec<String>,
}

/// Runs `robosoc sim serve`.
pub fn run_sim_serve(a: ServeOptions) -> Result<ServeSummary, Fail> {
    if !a.fira {
        return Err(usage(
            "robosoc sim serve speaks FIRASim's protocol: give --fira",
        ));
    }
    let mut cfg = load_config(&a.config)?;
    cfg.field_preset = a.field.clone();
    cfg.field = None;
    cfg.seed = a.seed;
    // FIRASim's teams keep their ends (blue attacks +x); so does this server.
    cfg.referee.swap_sides_at_half = false;
    cfg.referee.half_duration = a.duration / cfg.referee.halves.max(1) as f64;
    cfg.validate()?;
    if !(a.duration.is_finite() && a.duration > 0.0) {
        return Err(usage("--duration must be > 0"));
    }
    if !(a.wheel_radius.is_finite() && a.wheel_radius > 0.0) {
        return Err(usage("--wheel-radius must be > 0"));
    }
    let field: FieldGeometry = cfg.field_geometry()?;
    let n = cfg.team_size();
    let ifc = iface(&a.iface)?;
    let robots: Vec<RobotId> = [Side::Home, Side::Away]
        .iter()
        .flat_map(|&s| (0..n as u8).map(move |k| RobotId::new(s, k)))
        .collect();
    let mut sim = Simulator::new(field.clone(), cfg.physics.clone(), &robots);
    let mut referee = Referee::new(cfg.referee.clone());
    let mut events = referee.start(&mut sim);

    // Built-in teams play on the exact state, as an outside client of FIRASim would see it.
    let mut builtin: Vec<(Colour, TeamPipeline)> = Vec::new();
    let mut external: Vec<Colour> = Vec::new();
    for (colour, who) in [(Colour::Blue, &a.blue), (Colour::Yellow, &a.yellow)] {
        if who == "external" {
            external.push(colour);
        } else {
            let r = builtin_team(
                &cfg,
                colour.side(),
                who,
                n,
                referee.attack_direction(colour.side()),
                field.clone(),
            )
            .map_err(|e| usage(format!("--{}: {e}", colour.name())))?;
            builtin.push((colour, r));
        }
    }

    let vis_addr = udp::parse_addr("--vision-addr", &a.vision_addr).map_err(usage)?;
    let cmd_addr = udp::parse_addr("--command-addr", &a.command_addr).map_err(usage)?;
    let out = udp::sender(vis_addr, ifc).map_err(|e| io_fail("vision socket", e))?;
    let cmd = udp::receiver(cmd_addr, ifc, Duration::from_millis(1))
        .map_err(|e| io_fail(&format!("command port {cmd_addr}"), e))?;
    // Nothing to wait for (unpaced, or no outside team in sync mode): poll without blocking,
    // since a read time-out is rounded up to the kernel's tick (several ms).
    if a.fast || (a.sync && external.is_empty()) {
        cmd.set_nonblocking(true)
            .map_err(|e| io_fail("command port", e))?;
    }
    let vssref_socks = match &a.vssref {
        Some(addr) => {
            let r = udp::parse_addr("--vssref", addr).map_err(usage)?;
            let p = udp::parse_addr("--placement-addr", &a.placement_addr).map_err(usage)?;
            let ps = udp::receiver(p, ifc, Duration::from_millis(1))
                .map_err(|e| io_fail("placement socket", e))?;
            ps.set_nonblocking(true)
                .map_err(|e| io_fail("placement socket", e))?;
            Some((
                udp::sender(r, ifc).map_err(|e| io_fail("VSSRef socket", e))?,
                ps,
            ))
        }
        None => None,
    };

    for (name, v) in [
        ("--noise-mm", a.noise_mm),
        ("--noise-deg", a.noise_deg),
        ("--kickoff-jitter-mm", a.kickoff_jitter_mm),
    ] {
        if !(v.is_finite() && (0.0..=1000.0).contains(&v)) {
            return Err(usage(format!("{name} must be within 0..=1000")));
        }
    }
    let mut rng = ChaCha8Rng::seed_from_u64(a.seed);
    let mut gauss = move |sigma: f64| -> f64 {
        if sigma == 0.0 {
            return 0.0;
        }
        // Box–Muller on the seeded stream.
        let u1: f64 = rng.random::<f64>().max(f64::MIN_POSITIVE);
        let u2: f64 = rng.random::<f64>();
        sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    };
    let (noise_m, noise_rad) = (a.noise_mm / 1000.0, a.noise_deg.to_radians());
    let jitter = a.kickoff_jitter_mm / 1000.0;
    let jitter_ball = |sim: &mut Simulator,
                       events: &[robosoc_sim::RefereeEvent],
                       g: &mut dyn FnMut(f64) -> f64| {
        if jitter > 0.0
            && events
                .iter()
                .any(|e| matches!(e.kind, RefereeEventKind::KickOff { .. }))
        {
            let p = robosoc_geom::Vec2::new(g(jitter / 2.0), g(jitter / 2.0));
            let p = if p.norm() > jitter {
                p * (jitter / p.norm())
            } else {
                p
            };
            sim.place_ball(p, robosoc_geom::Vec2::ZERO);
        }
    };
    jitter_ball(&mut sim, &events, &mut gauss);
    let frames = (a.duration / robosoc_geom::FRAME_DT).round() as u64;
    let mut writer = match &a.log {
        Some(p) => {
            // The log's metadata as a match on this configuration would write it.
            let camera = crate::camera::camera(&cfg)?;
            let mut meta = crate::match_loop::metadata(
                &cfg,
                &field,
                &robots,
                camera.model(),
                "fira-server",
                "exact",
                cfg.controller_of(Side::Home),
            );
            meta.home_team = a.blue.clone();
            meta.away_team = a.yellow.clone();
            Some(LogWriter::create(p, &meta).map_err(|e| Error::Log(e.to_string()))?)
        }
        None => None,
    };
    let mut sum = ServeSummary::default();
    let mut buf = vec![0u8; udp::MAX_DATAGRAM];
    let mut wheels: BTreeMap<RobotId, WheelSpeeds> = BTreeMap::new();
    let mut stopped_for: u32 = 0;
    let mut gone: Vec<Colour> = Vec::new();
    let mut heard_before: Vec<Colour> = Vec::new();
    let mut silent_steps: BTreeMap<&'static str, u32> = BTreeMap::new();
    let started = Instant::now();
    let publish_env = |sim: &Simulator, referee: &Referee, g: &mut dyn FnMut(f64) -> f64| {
        let s = referee.score();
        let mut state = sim.state();
        if noise_m > 0.0 || noise_rad > 0.0 {
            for r in &mut state.robots {
                r.pose.x += g(noise_m);
                r.pose.y += g(noise_m);
                r.pose.theta = robosoc_geom::normalize_angle(r.pose.theta + g(noise_rad));
            }
            state.ball.pos.x += g(noise_m);
            state.ball.pos.y += g(noise_m);
        }
        let env = fira::environment(sim.frame() as u32, &state, &field, s.home, s.away);
        let bytes = env.encode_to_vec();
        let _ = udp::send(&out, &bytes);
        bytes
    };
    let half = |r: &Referee| {
        if r.half() <= 1 {
            vssref::Half::FirstHalf
        } else {
            vssref::Half::SecondHalf
        }
    };
    let announce = |events: &[robosoc_sim::RefereeEvent],
                    referee: &Referee,
                    sum: &mut ServeSummary,
                    stopped_for: &mut u32| {
        for e in events {
            sum.events.push(format!("{} {}", e.frame, e));
            let Some((rs, _)) = &vssref_socks else {
                continue;
            };
            let (foul, team, quadrant) = match e.kind {
                RefereeEventKind::KickOff { side } => (
                    vssref::Foul::Kickoff,
                    Some(Colour::of(side)),
                    vssref::Quadrant::NoQuadrant,
                ),
                RefereeEventKind::FreeBall { mark } => {
                    (vssref::Foul::FreeBall, None, vssref::quadrant_of(mark))
                }
                RefereeEventKind::Penalty { kicker } => (
                    vssref::Foul::PenaltyKick,
                    Some(Colour::of(kicker)),
                    vssref::Quadrant::NoQuadrant,
                ),
                RefereeEventKind::HalfEnd { .. } | RefereeEventKind::FullTime => {
                    (vssref::Foul::Halt, None, vssref::Quadrant::NoQuadrant)
                }
                _ => continue,
            };
            let c = vssref::command(foul, team, quadrant, half(referee), e.time);
            if udp::send(rs, &c.encode_to_vec()).is_ok() {
                sum.referee_commands += 1;
            }
            if foul != vssref::Foul::Halt {
                *stopped_for = a.placement_steps.max(1);
            }
        }
    };
    announce(&events, &referee, &mut sum, &mut stopped_for);
    let mut last_env = publish_env(&sim, &referee, &mut gauss);
    let mut last_publish = Instant::now();

    while sim.frame() < frames && !referee.finished() {
        // 1. Gather commands: until every outside team has spoken (sync), until the next
        // 60 Hz tick (real time), or just what is waiting (fast).
        let tick =
            started + Duration::from_secs_f64((sim.frame() + 1) as f64 * robosoc_geom::FRAME_DT);
        let mut heard: Vec<Colour> = Vec::new();
        let wait_from = Instant::now();
        for c in &heard_before {
            silent_steps.remove(c.name());
        }
        loop {
            let got = udp::recv(&cmd, &mut buf).map_err(|e| io_fail("command port", e))?;
            if let Some((n, _)) = got {
                match fira::decode_packet(&buf[..n]) {
                    Ok(p) => {
                        if let Some(pl) = fira::packet_placement(&p) {
                            sum.replacements += 1;
                            for (id, pose) in pl.robots {
                                sim.place_robot(id, pose);
                            }
                            if let Some((pos, vel)) = pl.ball {
                                sim.place_ball(pos, vel);
                            }
                            for (_, r) in &mut builtin {
                                r.reset();
                            }
                        }
                        let w = fira::packet_wheels(&p, a.wheel_radius);
                        let mut colours: Vec<Colour> =
                            w.iter().map(|(id, _)| Colour::of(id.side)).collect();
                        colours.sort_by_key(|c| c.name());
                        colours.dedup();
                        for c in colours {
                            *sum.packets.entry(c.name().into()).or_default() += 1;
                            if !heard.contains(&c) {
                                heard.push(c);
                            }
                            if let Some(i) = gone.iter().position(|g| *g == c) {
                                gone.remove(i);
                                eprintln!("robosoc sim serve: the {} team is back", c.name());
                            }
                        }
                        for (id, ws) in w {
                            if id.number < n as u8 && external.contains(&Colour::of(id.side)) {
                                wheels.insert(id, ws);
                            }
                        }
                    }
                    Err(_) => sum.bad_packets += 1,
                }
            }
            if a.fast {
                if got.is_none() {
                    break;
                }
            } else if a.sync {
                if external
                    .iter()
                    .all(|c| heard.contains(c) || gone.contains(c))
                {
                    break;
                }
                // A client that joins late, or lost the datagram, gets this step again.
                if last_publish.elapsed() > Duration::from_millis(100) {
                    let _ = udp::send(&out, &last_env);
                    last_publish = Instant::now();
                }
                if wait_from.elapsed() > Duration::from_millis(a.sync_timeout_ms) {
                    sum.sync_timeouts.push(sim.frame());
                    // Three time-outs in a row: that team has left; step without it until it
                    // sends again (instead of hours of time-outs).
                    for c in &external {
                        if !heard.contains(c) && !gone.contains(c) {
                            let n = silent_steps.entry(c.name()).or_insert(0);
                            *n += 1;
                            if *n >= 3 {
                                gone.push(*c);
                                eprintln!(
                                    "robosoc sim serve: the {} team is silent: stepping without it",
                                    c.name()
                                );
                            }
                        }
                    }
                    break;
                }
            } else if Instant::now() >= tick {
                break;
            }
        }
        heard_before = heard.clone();
        if let Some((_, ps)) = &vssref_socks {
            while let Some((n, _)) =
                udp::recv(ps, &mut buf).map_err(|e| io_fail("placements", e))?
            {
                match vssref::decode_placement(&buf[..n]) {
                    Ok(p) => {
                        if let Some((team, poses)) = vssref::placement_poses(&p) {
                            if stopped_for > 0 {
                                for (num, pose) in poses {
                                    if num < n as u32 && field.contains(pose.position()) {
                                        sim.place_robot(RobotId::new(team.side(), num as u8), pose);
                                    }
                                }
                                sum.placements += 1;
                            }
                        }
                    }
                    Err(_) => sum.bad_packets += 1,
                }
            }
        }

        // 2. Built-in teams decide on the exact state.
        let state = sim.state();
        let score = referee.score();
        let env = (!builtin.is_empty())
            .then(|| fira::environment(sim.frame() as u32, &state, &field, score.home, score.away));
        for (colour, r) in &mut builtin {
            let Some(env) = &env else { break };
            r.set_attack(referee.attack_direction(colour.side()));
            let det = fira::environment_to_detection(env, *colour, state.time);
            for c in r.step(&det, Mode::Play) {
                wheels.insert(RobotId::new(colour.side(), c.id.number), c.wheels);
            }
        }
        let mut commands: Vec<proto::RobotCommand> = Vec::new();
        for id in &robots {
            let w = if stopped_for > 0 {
                WheelSpeeds::STOP
            } else {
                wheels.get(id).copied().unwrap_or(WheelSpeeds::STOP)
            };
            sim.set_command(*id, w);
            if writer.is_some() {
                commands.push(proto::RobotCommand {
                    team: record::team(id.side),
                    id: id.number as u32,
                    state_path: if external.contains(&Colour::of(id.side)) {
                        "External".into()
                    } else {
                        "Builtin".into()
                    },
                    intent: "wheels".into(),
                    wheel_left: w.left,
                    wheel_right: w.right,
                });
            }
        }
        if stopped_for > 0 {
            stopped_for -= 1;
            if stopped_for == 0 {
                if let Some((rs, _)) = &vssref_socks {
                    let c = vssref::command(
                        vssref::Foul::GameOn,
                        None,
                        vssref::Quadrant::NoQuadrant,
                        half(&referee),
                        sim.time(),
                    );
                    if udp::send(rs, &c.encode_to_vec()).is_ok() {
                        sum.referee_commands += 1;
                    }
                }
            }
        }

        // 3. Physics and referee.
        sim.step();
        events = referee.update(&mut sim);
        if let Some(w) = writer.as_mut() {
            let (truth_robots, truth_ball) = record::truth(&state);
            let score = referee.score();
            let f = proto::Frame {
                frame_number: state.frame,
                sim_time: state.time,
                capture_time: state.time,
                tracked_robots: truth_robots.clone(),
                tracked_ball: Some(truth_ball),
                truth_robots,
                truth_ball: Some(truth_ball),
                commands,
                events: events
                    .iter()
                    .map(|e| record::event(e, referee.half()))
                    .collect(),
                score_home: score.home,
                score_away: score.away,
                half: referee.half(),
                ..proto::Frame::default()
            };
            w.write_frame(&f).map_err(|e| Error::Log(e.to_string()))?;
        }
        if events.iter().any(|e| {
            matches!(
                e.kind,
                RefereeEventKind::KickOff { .. }
                    | RefereeEventKind::FreeBall { .. }
                    | RefereeEventKind::Penalty { .. }
            )
        }) {
            for (colour, r) in &mut builtin {
                r.reset();
                for e in &events {
                    if let Some(g) = crate::match_loop::game_event(&e.kind, colour.side()) {
                        r.on_event(g);
                    }
                }
            }
        }
        jitter_ball(&mut sim, &events, &mut gauss);
        announce(&events, &referee, &mut sum, &mut stopped_for);
        last_env = publish_env(&sim, &referee, &mut gauss);
        last_publish = Instant::now();
    }
    if let Some(w) = writer {
        w.finish().map_err(|e| Error::Log(e.to_string()))?;
    }
    let s = referee.score();
    sum.steps = sim.frame();
    sum.duration_s = sim.time();
    sum.wall_s = started.elapsed().as_secs_f64();
    sum.goals_blue = s.home;
    sum.goals_yellow = s.away;
    Ok(sum)
}

/// A built-in team of `sim serve`: the configuration's team `side` — its own parameter set and
/// motion controller — playing `strategy` on the exact state, which it is sent as an outside
/// client of FIRASim would see it (its own robots as the home team of each detection frame).
pub fn builtin_team(
    cfg: &MatchConfig,
    side: Side,
    strategy: &str,
    robots: usize,
    attack: Direction,
    field: FieldGeometry,
) -> Result<TeamPipeline, Fail> {
    let team = TeamConfig {
        strategy: strategy.into(),
        ..cfg.team(side).clone()
    };
    TeamPipeline::new(cfg, &team, Side::Home, robots, attack, field, Tracking::Own)
}
