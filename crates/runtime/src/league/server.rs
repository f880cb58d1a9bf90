//! `robosoc sim serve --fira`: our physics and referee behind FIRASim's protocol — the
//! Environment published every step, teams' command and replacement Packets applied, VSSRef
//! commands and placements for outside teams, built-in teams playing on the exact state
//! through the same [`TeamPipeline`] as every other team, a synchronous mode and seeded noise.

use prost::Message;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use robosoc_geom::{Direction, FieldGeometry, RobotId, Side, Vec2, WheelSpeeds, WorldState};
use robosoc_league::fira::{self, Colour};
use robosoc_league::{udp, vssref};
use robosoc_log::{proto, record, LogWriter};
use robosoc_sim::{Referee, RefereeEvent, RefereeEventKind, Simulator};
use serde::Serialize;
use std::collections::BTreeMap;
use std::net::UdpSocket;
use std::path::PathBuf;
use std::time::{Duration, Instant};

use super::io::{CommandSink, SimulatorSink};
use super::{iface, io_fail, load_config, usage};
use crate::config::{MatchConfig, TeamConfig};
use crate::pipeline::{Mode, TeamPipeline, Tracking};
use crate::{Error, Result};

/// The fastest ball a replacement may set (m/s): three times the hardest VSS shot.
const MAX_BALL_SPEED: f64 = 10.0;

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
    /// Simulated milliseconds per step, one Environment each (FIRASim: 16).
    pub step_ms: u32,
    /// Run our referee (goals, restarts, halves); off, the server is like FIRASim, which has
    /// none: no score, nothing restarts play, and the match lasts `duration` of simulated
    /// time — for an outside referee such as `robosoc referee`.
    pub referee: bool,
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
    /// Robot profile (`firasim`, `thesis` or a TOML file): the wheel radius and the
    /// controllers' limits (and, in the server, the simulated robots and ball).
    pub robot: String,
    /// Wheel radius (m) converting between wheel rad/s and rim speeds (default: the profile's).
    pub wheel_radius: Option<f64>,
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
    /// Replacement entries refused: a robot or the ball off the field and its goals, or a ball
    /// faster than the simulator allows.
    pub refused_replacements: u64,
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

/// Gaussian noise on a seeded stream (Box–Muller), so a seed replays the same published
/// positions and kick-off offsets bit for bit.
struct SeededNoise {
    rng: ChaCha8Rng,
}

impl SeededNoise {
    fn new(seed: u64) -> Self {
        SeededNoise {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// One draw of standard deviation `sigma` (no draw at all for 0).
    fn gauss(&mut self, sigma: f64) -> f64 {
        if sigma == 0.0 {
            return 0.0;
        }
        let u1: f64 = self.rng.random::<f64>().max(f64::MIN_POSITIVE);
        let u2: f64 = self.rng.random::<f64>();
        sigma * (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// A team the server plays itself.
struct BuiltinTeam {
    colour: Colour,
    team: TeamPipeline,
}

/// The server between its steps.
struct FiraServer {
    a: ServeOptions,
    /// Converts the wire's wheel rad/s to rim speeds.
    wheel_radius: f64,
    /// Robots or ball were moved by hand since the last logged frame.
    repositioned: bool,
    field: FieldGeometry,
    robots: Vec<RobotId>,
    sim: Simulator,
    referee: Referee,
    builtin: Vec<BuiltinTeam>,
    external: Vec<Colour>,
    out: UdpSocket,
    cmd: UdpSocket,
    /// VSSRef: commands out, placements in.
    vssref: Option<(UdpSocket, UdpSocket)>,
    noise: SeededNoise,
    frames: u64,
    writer: Option<LogWriter>,
    sum: ServeSummary,
    buf: Vec<u8>,
    wheels: BTreeMap<RobotId, WheelSpeeds>,
    /// Steps left in the stop window after a VSSRef foul.
    stopped_for: u32,
    gone: Vec<Colour>,
    heard_before: Vec<Colour>,
    silent_steps: BTreeMap<&'static str, u32>,
    started: Instant,
    last_env: Vec<u8>,
    last_publish: Instant,
}

/// Runs `robosoc sim serve` for its duration and says what happened.
pub fn run_sim_serve(a: ServeOptions) -> Result<ServeSummary> {
    let (mut server, events) = FiraServer::new(a)?;
    server.after_step(&events);
    while server.sim.frame() < server.frames && !server.referee.finished() {
        if !server.a.referee && server.sim.time() + 1e-9 >= server.a.duration {
            break;
        }
        server.gather_commands()?;
        server.take_placements()?;
        let state = server.sim.state();
        server.decide_builtin(&state);
        let commands = server.apply_commands();
        server.count_down_stop();
        server.sim.step();
        let events = if server.a.referee {
            server.referee.update(&mut server.sim)
        } else {
            Vec::new()
        };
        server.log_step(&state, commands, &events)?;
        if events.iter().any(|e| e.kind.is_set_piece()) {
            for b in &mut server.builtin {
                b.team.reset();
                for e in &events {
                    if let Some(g) = crate::match_loop::game_event(&e.kind, b.colour.side()) {
                        b.team.on_event(g);
                    }
                }
            }
        }
        server.after_step(&events);
    }
    server.finish()
}

impl FiraServer {
    fn new(a: ServeOptions) -> Result<(Self, Vec<RefereeEvent>)> {
        if !a.fira {
            return Err(usage(
                "robosoc sim serve speaks FIRASim's protocol: give --fira",
            ));
        }
        let mut cfg = load_config(&a.config)?;
        let profile = crate::config::robot_profile(&a.robot)?;
        cfg.apply_robot(&profile);
        let wheel_radius = a.wheel_radius.unwrap_or(profile.robot.wheel_radius);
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
        if !(wheel_radius.is_finite() && wheel_radius > 0.0) {
            return Err(usage("--wheel-radius must be > 0"));
        }
        let field: FieldGeometry = cfg.field_geometry()?;
        let n = cfg.team_size();
        let ifc = iface(&a.iface)?;
        let robots: Vec<RobotId> = [Side::Home, Side::Away]
            .iter()
            .flat_map(|&s| (0..n as u8).map(move |k| RobotId::new(s, k)))
            .collect();
        if !(1..=100).contains(&a.step_ms) {
            return Err(usage("--step-ms must be within 1..=100"));
        }
        let step_dt = a.step_ms as f64 / 1000.0;
        // The built-in teams track frames one step apart.
        if cfg.tracker.frame_dt == robosoc_geom::FRAME_DT {
            cfg.tracker.frame_dt = step_dt;
        }
        let mut sim = Simulator::with_step(field.clone(), cfg.physics.clone(), &robots, step_dt);
        let mut referee = Referee::new(cfg.referee.clone());
        let events = if a.referee {
            referee.start(&mut sim)
        } else {
            firasim_start(&mut sim);
            Vec::new()
        };

        // Built-in teams play on the exact state, as an outside client of FIRASim would see it.
        let mut builtin = Vec::new();
        let mut external = Vec::new();
        for (colour, who) in [(Colour::Blue, &a.blue), (Colour::Yellow, &a.yellow)] {
            if who == "external" {
                external.push(colour);
            } else {
                let team = builtin_team(
                    &cfg,
                    colour.side(),
                    who,
                    n,
                    referee.attack_direction(colour.side()),
                    field.clone(),
                )
                .map_err(|e| usage(format!("--{}: {e}", colour.name())))?;
                builtin.push(BuiltinTeam { colour, team });
            }
        }

        let vis_addr = udp::parse_addr("--vision-addr", &a.vision_addr).map_err(usage)?;
        let cmd_addr = udp::parse_addr("--command-addr", &a.command_addr).map_err(usage)?;
        let out = udp::sender(vis_addr, ifc).map_err(|e| io_fail("vision socket", e))?;
        let cmd = udp::receiver(cmd_addr, ifc, Duration::from_millis(1))
            .map_err(|e| io_fail(&format!("command port {cmd_addr}"), e))?;
        // Nothing to wait for (unpaced, or no outside team in sync mode): poll without
        // blocking, since a read time-out is rounded up to the kernel's tick (several ms).
        if a.fast || (a.sync && external.is_empty()) {
            cmd.set_nonblocking(true)
                .map_err(|e| io_fail("command port", e))?;
        }
        let vssref = match &a.vssref {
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
        let writer = match &a.log {
            Some(p) => {
                // The log's metadata as a match on this configuration would write it.
                let camera = crate::camera::camera(&cfg)?;
                let mut meta = crate::match_loop::metadata(
                    &cfg,
                    &field,
                    &robots,
                    Some(camera.model()),
                    "fira-server",
                    "exact",
                    cfg.controller_of(Side::Home),
                );
                meta.home_team = a.blue.clone();
                meta.away_team = a.yellow.clone();
                meta.frame_rate = 1000.0 / a.step_ms as f64;
                Some(LogWriter::create(p, &meta).map_err(|e| Error::Log(e.to_string()))?)
            }
            None => None,
        };
        let server = FiraServer {
            // The halves run on game time, which stands while play is stopped; the step
            // budget only guards against a match that never ends.
            frames: (4.0 * a.duration / step_dt).round() as u64 + 1,
            noise: SeededNoise::new(a.seed),
            field,
            robots,
            sim,
            referee,
            builtin,
            external,
            out,
            cmd,
            vssref,
            writer,
            sum: ServeSummary::default(),
            buf: vec![0; udp::MAX_DATAGRAM],
            wheels: BTreeMap::new(),
            stopped_for: 0,
            gone: Vec::new(),
            heard_before: Vec::new(),
            silent_steps: BTreeMap::new(),
            started: Instant::now(),
            last_env: Vec::new(),
            last_publish: Instant::now(),
            wheel_radius,
            repositioned: false,
            a,
        };
        Ok((server, events))
    }

    /// Gathers commands: until every outside team has spoken (sync), until the next 60 Hz
    /// tick (real time), or just what is waiting (fast).
    fn gather_commands(&mut self) -> Result<()> {
        let tick = self.started
            + Duration::from_secs_f64((self.sim.frame() + 1) as f64 * self.sim.step_dt());
        let mut heard: Vec<Colour> = Vec::new();
        let wait_from = Instant::now();
        for c in &self.heard_before {
            self.silent_steps.remove(c.name());
        }
        loop {
            let got =
                udp::recv(&self.cmd, &mut self.buf).map_err(|e| io_fail("command port", e))?;
            if let Some((n, _)) = got {
                self.on_packet(n, &mut heard);
            }
            if self.a.fast {
                if got.is_none() {
                    break;
                }
            } else if self.a.sync {
                if self
                    .external
                    .iter()
                    .all(|c| heard.contains(c) || self.gone.contains(c))
                {
                    break;
                }
                // A client that joins late, or lost the datagram, gets this step again.
                if self.last_publish.elapsed() > Duration::from_millis(100) {
                    let _ = udp::send(&self.out, &self.last_env);
                    self.last_publish = Instant::now();
                }
                if wait_from.elapsed() > Duration::from_millis(self.a.sync_timeout_ms) {
                    self.on_sync_timeout(&heard);
                    break;
                }
            } else if Instant::now() >= tick {
                break;
            }
        }
        self.heard_before = heard;
        Ok(())
    }

    /// One command or replacement Packet.
    fn on_packet(&mut self, n: usize, heard: &mut Vec<Colour>) {
        let p = match fira::decode_packet(&self.buf[..n]) {
            Ok(p) => p,
            Err(_) => {
                self.sum.bad_packets += 1;
                return;
            }
        };
        if let Some(pl) = fira::packet_placement(&p) {
            let (pl, refused) = fira::placement_within(pl, self.sim.field(), MAX_BALL_SPEED);
            if refused > 0 {
                self.sum.refused_replacements += refused as u64;
                eprintln!(
                    "robosoc sim serve: refused {refused} replacement entr{} off the field or too fast",
                    if refused == 1 { "y" } else { "ies" }
                );
            }
            self.sum.replacements += 1;
            self.repositioned = true;
            for (id, pose) in pl.robots {
                self.sim.place_robot(id, pose);
            }
            if let Some((pos, vel)) = pl.ball {
                self.sim.place_ball(pos, vel);
            }
            for b in &mut self.builtin {
                b.team.reset();
            }
        }
        let w = fira::packet_wheels(&p, self.wheel_radius);
        let mut colours: Vec<Colour> = w.iter().map(|(id, _)| Colour::of(id.side)).collect();
        colours.sort_by_key(|c| c.name());
        colours.dedup();
        for c in colours {
            *self.sum.packets.entry(c.name().into()).or_default() += 1;
            if !heard.contains(&c) {
                heard.push(c);
            }
            if let Some(i) = self.gone.iter().position(|g| *g == c) {
                self.gone.remove(i);
                eprintln!("robosoc sim serve: the {} team is back", c.name());
            }
        }
        let per_team = self.robots.len() / 2;
        for (id, ws) in w {
            if (id.number as usize) < per_team && self.external.contains(&Colour::of(id.side)) {
                self.wheels.insert(id, ws);
            }
        }
    }

    /// A synchronous step taken on the time-out; three in a row and that team has left: step
    /// without it until it sends again (instead of hours of time-outs).
    fn on_sync_timeout(&mut self, heard: &[Colour]) {
        self.sum.sync_timeouts.push(self.sim.frame());
        for c in &self.external {
            if !heard.contains(c) && !self.gone.contains(c) {
                let n = self.silent_steps.entry(c.name()).or_insert(0);
                *n += 1;
                if *n >= 3 {
                    self.gone.push(*c);
                    eprintln!(
                        "robosoc sim serve: the {} team is silent: stepping without it",
                        c.name()
                    );
                }
            }
        }
    }

    /// Teams' VSSRef placements, applied while the game is stopped for them.
    fn take_placements(&mut self) -> Result<()> {
        let Some((_, ps)) = &self.vssref else {
            return Ok(());
        };
        let per_team = (self.robots.len() / 2) as u32;
        while let Some((n, _)) =
            udp::recv(ps, &mut self.buf).map_err(|e| io_fail("placements", e))?
        {
            match vssref::decode_placement(&self.buf[..n]) {
                Ok(p) => {
                    if let Some((team, poses)) = vssref::placement_poses(&p) {
                        if self.stopped_for > 0 {
                            for (num, pose) in poses {
                                if num < per_team && self.field.contains(pose.position()) {
                                    self.sim
                                        .place_robot(RobotId::new(team.side(), num as u8), pose);
                                }
                            }
                            self.sum.placements += 1;
                            self.repositioned = true;
                        }
                    }
                }
                Err(_) => self.sum.bad_packets += 1,
            }
        }
        Ok(())
    }

    /// Built-in teams decide on the exact state, sent to them as FIRASim's Environment.
    fn decide_builtin(&mut self, state: &WorldState) {
        if self.builtin.is_empty() {
            return;
        }
        let score = self.referee.score();
        let env = fira::environment(
            fira::step_ms(self.sim.frame(), self.sim.step_dt()),
            state,
            &self.field,
            score.home,
            score.away,
        );
        for b in &mut self.builtin {
            b.team
                .set_attack(self.referee.attack_direction(b.colour.side()));
            let det = fira::environment_to_detection(&env, b.colour, state.time);
            let cmds = b.team.step(&det, Mode::Play);
            let mut sink = SimulatorSink {
                wheels: &mut self.wheels,
                side: b.colour.side(),
            };
            let _ = sink.send(state.time, &cmds);
        }
    }

    /// Every robot's wheel speeds for the next step (stopped in a VSSRef stop window), and
    /// their log records when logging.
    fn apply_commands(&mut self) -> Vec<proto::RobotCommand> {
        let mut commands = Vec::new();
        for id in &self.robots {
            let w = if self.stopped_for > 0 {
                WheelSpeeds::STOP
            } else {
                self.wheels.get(id).copied().unwrap_or(WheelSpeeds::STOP)
            };
            self.sim.set_command(*id, w);
            if self.writer.is_some() {
                commands.push(proto::RobotCommand {
                    team: record::team(id.side),
                    id: id.number as u32,
                    state_path: if self.external.contains(&Colour::of(id.side)) {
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
        commands
    }

    /// The stop window after a foul runs out: GAME_ON.
    fn count_down_stop(&mut self) {
        if self.stopped_for == 0 {
            return;
        }
        self.stopped_for -= 1;
        if self.stopped_for == 0 {
            self.referee.set_stopped(false, &self.sim);
            if let Some((rs, _)) = &self.vssref {
                let c = vssref::command(
                    vssref::Foul::GameOn,
                    None,
                    vssref::Quadrant::NoQuadrant,
                    self.half(),
                    self.half_clock(),
                );
                if udp::send(rs, &c.encode_to_vec()).is_ok() {
                    self.sum.referee_commands += 1;
                }
            }
        }
    }

    fn half(&self) -> vssref::Half {
        if self.referee.half() <= 1 {
            vssref::Half::FirstHalf
        } else {
            vssref::Half::SecondHalf
        }
    }

    /// The step's log record: the exact state as truth and as what the teams were sent.
    fn log_step(
        &mut self,
        state: &WorldState,
        commands: Vec<proto::RobotCommand>,
        events: &[RefereeEvent],
    ) -> Result<()> {
        let Some(w) = self.writer.as_mut() else {
            return Ok(());
        };
        let (truth_robots, truth_ball) = record::truth(state);
        let score = self.referee.score();
        // The referee's own placements happen after this step's state; mark the next frame.
        let placed = events.iter().any(|e| e.kind.is_set_piece());
        let repositioned = std::mem::replace(&mut self.repositioned, placed);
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
                .map(|e| record::event(e, self.referee.half()))
                .collect(),
            score_home: score.home,
            score_away: score.away,
            half: self.referee.half(),
            repositioned,
            ..proto::Frame::default()
        };
        w.write_frame(&f).map_err(|e| Error::Log(e.to_string()))
    }

    /// After the referee's decisions: the kick-off ball offset, VSSRef commands, the next
    /// Environment.
    fn after_step(&mut self, events: &[RefereeEvent]) {
        self.jitter_ball(events);
        self.announce(events);
        self.last_env = self.publish();
        self.last_publish = Instant::now();
    }

    /// At a kick-off the ball is put down up to `--kickoff-jitter-mm` from the centre spot.
    fn jitter_ball(&mut self, events: &[RefereeEvent]) {
        let jitter = self.a.kickoff_jitter_mm / 1000.0;
        if jitter > 0.0
            && events
                .iter()
                .any(|e| matches!(e.kind, RefereeEventKind::KickOff { .. }))
        {
            let p = Vec2::new(
                self.noise.gauss(jitter / 2.0),
                self.noise.gauss(jitter / 2.0),
            );
            let p = if p.norm() > jitter {
                p * (jitter / p.norm())
            } else {
                p
            };
            self.sim.place_ball(p, Vec2::ZERO);
        }
    }

    /// The referee's decisions as VSSRef commands for outside teams; a foul opens the stop
    /// window in which their placements are taken.
    fn announce(&mut self, events: &[RefereeEvent]) {
        for e in events {
            self.sum.events.push(format!("{} {}", e.frame, e));
            let Some((rs, _)) = &self.vssref else {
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
                RefereeEventKind::GoalKick { kicker } => (
                    vssref::Foul::GoalKick,
                    Some(Colour::of(kicker)),
                    vssref::Quadrant::NoQuadrant,
                ),
                RefereeEventKind::HalfEnd { .. } | RefereeEventKind::FullTime => {
                    (vssref::Foul::Halt, None, vssref::Quadrant::NoQuadrant)
                }
                _ => continue,
            };
            let c = vssref::command(foul, team, quadrant, self.half(), self.half_clock());
            if udp::send(rs, &c.encode_to_vec()).is_ok() {
                self.sum.referee_commands += 1;
            }
            if foul != vssref::Foul::Halt {
                self.stopped_for = self.a.placement_steps.max(1);
                self.referee.set_stopped(true, &self.sim);
            }
        }
    }

    /// Publishes the Environment of this step (with the seeded measurement noise) and
    /// returns its bytes for resending.
    fn publish(&mut self) -> Vec<u8> {
        let s = self.referee.score();
        let mut state = self.sim.state();
        let (noise_m, noise_rad) = (self.a.noise_mm / 1000.0, self.a.noise_deg.to_radians());
        if noise_m > 0.0 || noise_rad > 0.0 {
            for r in &mut state.robots {
                r.pose.x += self.noise.gauss(noise_m);
                r.pose.y += self.noise.gauss(noise_m);
                r.pose.theta =
                    robosoc_geom::normalize_angle(r.pose.theta + self.noise.gauss(noise_rad));
            }
            state.ball.pos.x += self.noise.gauss(noise_m);
            state.ball.pos.y += self.noise.gauss(noise_m);
        }
        let env = fira::environment(
            fira::step_ms(self.sim.frame(), self.sim.step_dt()),
            &state,
            &self.field,
            s.home,
            s.away,
        );
        let bytes = env.encode_to_vec();
        let _ = udp::send(&self.out, &bytes);
        bytes
    }

    /// VSSRef's timestamp: the seconds of game time elapsed in this half.
    fn half_clock(&self) -> f64 {
        let cfg = self.referee.config();
        (self.referee.game_time() - (self.referee.half() - 1) as f64 * cfg.half_duration).max(0.0)
    }

    fn finish(mut self) -> Result<ServeSummary> {
        if let Some(w) = self.writer.take() {
            w.finish().map_err(|e| Error::Log(e.to_string()))?;
        }
        let s = self.referee.score();
        self.sum.steps = self.sim.frame();
        self.sum.duration_s = self.sim.time();
        self.sum.wall_s = self.started.elapsed().as_secs_f64();
        self.sum.goals_blue = s.home;
        self.sum.goals_yellow = s.away;
        Ok(self.sum)
    }
}

/// Where FIRASim puts the robots when it starts (`src/sslworld.cpp`): on the line y = 0 in the
/// half each team attacks, facing +x — blue at x = 0.25, 0.5, 0.7 in Division B (3 v 3), at
/// (0.3, 0), (0.45, ±0.2), (0.7, 0), (1.1, 0) in Division A; yellow mirrored; the ball on the
/// centre spot. Without a referee nothing moves them apart.
fn firasim_start(sim: &mut Simulator) {
    let five = [
        (0.30, 0.0),
        (0.45, 0.2),
        (0.45, -0.2),
        (0.70, 0.0),
        (1.10, 0.0),
    ];
    let three = [(0.25, 0.0), (0.50, 0.0), (0.70, 0.0)];
    let big = sim.field().length > 2.0;
    for id in sim.robot_ids() {
        let k = id.number as usize;
        let (x, y) = if big {
            five.get(k).copied()
        } else {
            three.get(k).copied()
        }
        .unwrap_or((0.1 * (k as f64 + 1.0), 0.3));
        let sign = if id.side == Side::Home { 1.0 } else { -1.0 };
        sim.place_robot(id, robosoc_geom::Pose::new(sign * x, y, 0.0));
    }
    sim.place_ball(Vec2::ZERO, Vec2::ZERO);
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
) -> Result<TeamPipeline> {
    let team = TeamConfig {
        strategy: strategy.into(),
        ..cfg.team(side).clone()
    };
    TeamPipeline::new(cfg, &team, Side::Home, robots, attack, field, Tracking::Own)
}
