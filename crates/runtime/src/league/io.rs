//! The two seams of a team on an outside world: where its world comes from ([`WorldSource`]:
//! FIRASim's Environment, SSL-Vision's cameras) and where its wheel commands go
//! ([`CommandSink`]: FIRASim's command port, the radio, the simulator of `sim serve`).

use prost::Message;
use robosoc_geom::{FieldGeometry, RobotId, Side, WheelSpeeds};
use robosoc_league::fira::{self, Colour};
use robosoc_league::{ssl, udp};
use robosoc_radio::Radio;
use robosoc_types::DetectionFrame;
use robosoc_vision::merge::CameraMerge;
use std::collections::BTreeMap;
use std::io;
use std::net::UdpSocket;
use std::time::Instant;

use crate::pipeline::TeamCommand;
use crate::{Error, Result};

/// One frame of the world, with what the source announced about the match.
#[derive(Debug, Clone)]
pub struct SourceFrame {
    /// The detections, our team as the home team.
    pub detection: DetectionFrame,
    /// The field, when the source announced its geometry.
    pub field: Option<FieldGeometry>,
    /// The score (ours, theirs), when the source keeps one.
    pub score: Option<(u32, u32)>,
}

/// What one look at the source found.
#[derive(Debug, Clone)]
pub enum Polled {
    /// A complete frame.
    Frame(Box<SourceFrame>),
    /// The source is alive but has no new frame (a repeated synchronous step, one camera of
    /// several), perhaps with its field.
    Alive(Option<FieldGeometry>),
    /// The source announced its field but has no frame (SSL-Vision's geometry packets).
    Field(FieldGeometry),
    /// Nothing usable arrived.
    Nothing,
}

/// Where a team's world comes from.
pub trait WorldSource {
    /// The name logs use (`firasim`, `ssl-vision`).
    fn name(&self) -> &'static str;
    /// Waits at most the socket's poll time for the next datagram. `frame` is the number the
    /// next frame will carry (the team's own count).
    fn poll(&mut self, frame: u64) -> Result<Polled>;
    /// Datagrams that did not decode so far.
    fn bad_packets(&self) -> u64;
    /// True when frame times are the source's simulated clock (a simulator), false when they
    /// are the wall clock (cameras).
    fn simulated_clock(&self) -> bool;
}

/// Where a team's wheel commands go.
pub trait CommandSink {
    /// Sends one frame's commands; `Ok(false)` when the sink held them back (a rate limit).
    fn send(&mut self, now: f64, commands: &[TeamCommand]) -> io::Result<bool>;
    /// Stops these robots at once, outside any rate limit (which it must not reset).
    fn stop(&mut self, numbers: &[u8]) -> io::Result<()>;
}

fn warn_once(warned: &mut bool, e: &dyn std::fmt::Display) {
    if !*warned {
        eprintln!("robosoc play: dropping a datagram: {e}");
        *warned = true;
    }
}

/// FIRASim's (or `sim serve`'s) Environment packets: the world of one simulator step each.
pub struct FiraSource {
    sock: UdpSocket,
    colour: Colour,
    base: FieldGeometry,
    buf: Vec<u8>,
    last_datagram: Vec<u8>,
    step_clock: bool,
    started: Instant,
    bad: u64,
    warned: bool,
}

impl FiraSource {
    /// Reads Environment packets on `sock` for the team of `colour`; `base` fills what the
    /// simulator's field message leaves out.
    pub fn new(sock: UdpSocket, colour: Colour, base: FieldGeometry) -> Self {
        FiraSource {
            sock,
            colour,
            base,
            buf: vec![0; udp::MAX_DATAGRAM],
            last_datagram: Vec::new(),
            step_clock: false,
            started: Instant::now(),
            bad: 0,
            warned: false,
        }
    }
}

impl WorldSource for FiraSource {
    fn name(&self) -> &'static str {
        "firasim"
    }

    fn poll(&mut self, _frame: u64) -> Result<Polled> {
        let Some((n, _)) =
            udp::recv(&self.sock, &mut self.buf).map_err(|e| Error::io("vision socket", e))?
        else {
            return Ok(Polled::Nothing);
        };
        // The server of the synchronous mode repeats a step nobody answered: answer it once;
        // the simulator is waiting for someone else, not gone.
        if self.last_datagram == self.buf[..n] {
            return Ok(Polled::Alive(None));
        }
        self.last_datagram.clear();
        self.last_datagram.extend_from_slice(&self.buf[..n]);
        let env = match fira::decode_environment(&self.buf[..n]) {
            Ok(env) => env,
            Err(e) => {
                self.bad += 1;
                warn_once(&mut self.warned, &e);
                return Ok(Polled::Nothing);
            }
        };
        let field = env
            .field
            .as_ref()
            .filter(|f| f.length > 0.0)
            .and_then(|f| fira::field_geometry(f, &self.base));
        let score = match self.colour {
            Colour::Blue => (env.goals_blue, env.goals_yellow),
            Colour::Yellow => (env.goals_yellow, env.goals_blue),
        };
        // `step` is the simulator's clock in milliseconds (FIRASim: +16 per Environment); a
        // simulator that leaves it unset gets frame times from our own clock instead, so the
        // tracker never sees two frames at one instant.
        if env.step > 0 {
            self.step_clock = true;
        }
        let t = if self.step_clock {
            env.step as f64 / 1000.0
        } else {
            self.started.elapsed().as_secs_f64()
        };
        Ok(Polled::Frame(Box::new(SourceFrame {
            detection: fira::environment_to_detection(&env, self.colour, t),
            field,
            score: Some(score),
        })))
    }

    fn bad_packets(&self) -> u64 {
        self.bad
    }

    fn simulated_clock(&self) -> bool {
        true
    }
}

/// SSL-Vision's cameras (or robosoc's vision nodes): the latest frame of each camera, merged
/// [§3.8] whenever the lowest-numbered camera delivers.
pub struct SslSource {
    sock: UdpSocket,
    home: ssl::HomeColour,
    base: FieldGeometry,
    cams: CameraMerge,
    buf: Vec<u8>,
    bad: u64,
    warned: bool,
}

impl SslSource {
    /// Reads SSL-Vision packets on `sock` for the team of `colour`, merging cameras with the
    /// hand-over `hysteresis` (m).
    pub fn new(sock: UdpSocket, colour: Colour, base: FieldGeometry, hysteresis: f64) -> Self {
        SslSource {
            sock,
            home: match colour {
                Colour::Blue => ssl::HomeColour::Blue,
                Colour::Yellow => ssl::HomeColour::Yellow,
            },
            base,
            cams: CameraMerge::new(hysteresis),
            buf: vec![0; udp::MAX_DATAGRAM],
            bad: 0,
            warned: false,
        }
    }
}

impl WorldSource for SslSource {
    fn name(&self) -> &'static str {
        "ssl-vision"
    }

    fn poll(&mut self, frame: u64) -> Result<Polled> {
        let Some((n, _)) =
            udp::recv(&self.sock, &mut self.buf).map_err(|e| Error::io("vision socket", e))?
        else {
            return Ok(Polled::Nothing);
        };
        let p = match ssl::decode(&self.buf[..n]) {
            Ok(p) => p,
            Err(e) => {
                self.bad += 1;
                warn_once(&mut self.warned, &e);
                return Ok(Polled::Nothing);
            }
        };
        let field = p
            .geometry
            .as_ref()
            .and_then(|g| ssl::field_from_geometry(g, &self.base));
        let Some(d) = p.detection.as_ref() else {
            return Ok(field.map_or(Polled::Nothing, Polled::Field));
        };
        let d = ssl::ssl_to_detection(d, self.home);
        let cam = d.camera_id;
        self.cams.add(d);
        if cam != self.cams.clock_camera() {
            return Ok(Polled::Alive(field));
        }
        Ok(Polled::Frame(Box::new(SourceFrame {
            detection: self.cams.take(frame),
            field,
            score: None,
        })))
    }

    fn bad_packets(&self) -> u64 {
        self.bad
    }

    fn simulated_clock(&self) -> bool {
        false
    }
}

/// FIRASim's command port: one Packet of wheel speeds (rad/s) per frame.
pub struct FiraSink {
    sock: UdpSocket,
    colour: Colour,
    wheel_radius: f64,
}

impl FiraSink {
    /// Sends the commands of the team of `colour` on `sock`, converting rim speeds to wheel
    /// rad/s with `wheel_radius` (m).
    pub fn new(sock: UdpSocket, colour: Colour, wheel_radius: f64) -> Self {
        FiraSink {
            sock,
            colour,
            wheel_radius,
        }
    }

    fn packet(&self, wheels: &[(u32, WheelSpeeds)]) -> Vec<u8> {
        fira::commands_packet(self.colour, wheels, self.wheel_radius).encode_to_vec()
    }
}

impl CommandSink for FiraSink {
    fn send(&mut self, _now: f64, commands: &[TeamCommand]) -> io::Result<bool> {
        let wheels: Vec<(u32, WheelSpeeds)> = commands
            .iter()
            .map(|c| (c.id.number as u32, c.wheels))
            .collect();
        udp::send(&self.sock, &self.packet(&wheels)).map(|_| true)
    }

    fn stop(&mut self, numbers: &[u8]) -> io::Result<()> {
        let wheels: Vec<(u32, WheelSpeeds)> = numbers
            .iter()
            .map(|&n| (n as u32, WheelSpeeds::STOP))
            .collect();
        udp::send(&self.sock, &self.packet(&wheels))
    }
}

impl CommandSink for Radio {
    fn send(&mut self, now: f64, commands: &[TeamCommand]) -> io::Result<bool> {
        let wheels: Vec<(u8, WheelSpeeds)> =
            commands.iter().map(|c| (c.id.number, c.wheels)).collect();
        Radio::send(self, now, &wheels)
    }

    fn stop(&mut self, numbers: &[u8]) -> io::Result<()> {
        Radio::stop(self, numbers)
    }
}

/// The simulator of `sim serve` as a built-in team's sink: its commands wait, robot by robot
/// and in the team's real colour, for the next physics step.
pub struct SimulatorSink<'a> {
    /// The wheel speeds the next step applies.
    pub wheels: &'a mut BTreeMap<RobotId, WheelSpeeds>,
    /// The team's side in the simulator.
    pub side: Side,
}

impl CommandSink for SimulatorSink<'_> {
    fn send(&mut self, _now: f64, commands: &[TeamCommand]) -> io::Result<bool> {
        for c in commands {
            self.wheels
                .insert(RobotId::new(self.side, c.id.number), c.wheels);
        }
        Ok(true)
    }

    fn stop(&mut self, numbers: &[u8]) -> io::Result<()> {
        for &n in numbers {
            self.wheels
                .insert(RobotId::new(self.side, n), WheelSpeeds::STOP);
        }
        Ok(())
    }
}
