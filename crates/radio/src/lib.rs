//! The radio link to real robots [thesis §2.4, spec `system.md` §1.2: one-way RF to every
//! robot, 60 commands a second]: wheel speeds packed into a small configurable binary packet
//! and written to a serial port (the usual USB radio dongle) or to a UDP radio bridge.
//!
//! A packet per robot: `start, id, left, right, [checksum]`, speeds as signed 8- or 16-bit
//! integers (little endian) scaled so that `scale` m/s is full scale. The bridge
//! ([`run_bridge`]) parses every UDP datagram into packets, forwards only whole valid batches
//! (re-encoded, from allowed senders, for allowed ids) to a serial port, counts the rest, and
//! commands every robot it has heard of to stop when valid commands stop for longer than its
//! timeout (link loss).

#![warn(missing_docs)]
#![forbid(unsafe_code)]

use robosoc_geom::WheelSpeeds;

/// Why a radio link or format could not be set up.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A format or link specification that is wrong; the message names it (a usage error).
    #[error("{0}")]
    Invalid(String),
    /// The serial port or the bridge socket could not be opened.
    #[error("{0}")]
    Open(String),
    /// A bridge address that is not an address.
    #[error(transparent)]
    Address(#[from] robosoc_league::Error),
}

impl Error {
    /// True for errors in what the user asked for.
    pub fn is_usage(&self) -> bool {
        match self {
            Error::Invalid(_) => true,
            Error::Address(e) => e.is_usage(),
            Error::Open(_) => false,
        }
    }
}

impl From<String> for Error {
    fn from(message: String) -> Self {
        Error::Invalid(message)
    }
}

/// The result of setting up a radio.
pub type Result<T, E = Error> = std::result::Result<T, E>;
use std::io::{self, Write};
use std::net::{SocketAddr, UdpSocket};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// The checksum closing a packet.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Checksum {
    /// No checksum byte.
    None,
    /// XOR of every byte after the start byte.
    Xor,
    /// Sum modulo 256 of every byte after the start byte.
    Sum8,
}

/// The packet layout.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RadioFormat {
    /// First byte of every packet.
    pub start: u8,
    /// Bytes per speed: 1 (i8) or 2 (i16, little endian).
    pub speed_bytes: u8,
    /// Rim speed (m/s) sent as full scale (127 or 32767).
    pub scale: f64,
    /// Closing checksum.
    pub checksum: Checksum,
}

impl Default for RadioFormat {
    fn default() -> Self {
        RadioFormat {
            start: 0xAA,
            speed_bytes: 1,
            scale: 1.5,
            checksum: Checksum::Xor,
        }
    }
}

fn parse_byte(v: &str) -> Option<u8> {
    match v.strip_prefix("0x").or_else(|| v.strip_prefix("0X")) {
        Some(h) => u8::from_str_radix(h, 16).ok(),
        None => v.parse().ok(),
    }
}

impl RadioFormat {
    /// Parses `start=0xAA,bytes=1,scale=1.5,checksum=xor` (any subset; the rest default).
    pub fn parse(s: &str) -> Result<RadioFormat> {
        let mut f = RadioFormat::default();
        for part in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
            let (k, v) = part
                .split_once('=')
                .ok_or_else(|| format!("radio format: '{part}' is not key=value"))?;
            match k {
                "start" => {
                    f.start = parse_byte(v)
                        .ok_or_else(|| format!("radio format: start byte '{v}' is not 0..255"))?
                }
                "bytes" => {
                    f.speed_bytes = match v {
                        "1" => 1,
                        "2" => 2,
                        _ => {
                            return Err(
                                format!("radio format: bytes must be 1 or 2, got '{v}'").into()
                            )
                        }
                    }
                }
                "scale" => {
                    f.scale = v
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite() && *x > 0.0)
                        .ok_or_else(|| format!("radio format: scale must be > 0 m/s, got '{v}'"))?
                }
                "checksum" => {
                    f.checksum = match v {
                        "none" => Checksum::None,
                        "xor" => Checksum::Xor,
                        "sum" => Checksum::Sum8,
                        _ => {
                            return Err(format!(
                                "radio format: checksum must be none, xor or sum, got '{v}'"
                            )
                            .into())
                        }
                    }
                }
                _ => {
                    return Err(format!(
                        "radio format: unknown key '{k}' (start, bytes, scale, checksum)"
                    )
                    .into())
                }
            }
        }
        Ok(f)
    }

    /// Bytes in one robot's packet.
    pub fn packet_len(&self) -> usize {
        2 + 2 * self.speed_bytes as usize + usize::from(self.checksum != Checksum::None)
    }

    fn full_scale(&self) -> f64 {
        if self.speed_bytes == 1 {
            127.0
        } else {
            32767.0
        }
    }

    fn check(&self, body: &[u8]) -> Option<u8> {
        match self.checksum {
            Checksum::None => None,
            Checksum::Xor => Some(body.iter().fold(0u8, |a, b| a ^ b)),
            Checksum::Sum8 => Some(body.iter().fold(0u8, |a, b| a.wrapping_add(*b))),
        }
    }

    /// Appends one robot's packet; speeds beyond full scale saturate.
    pub fn encode(&self, id: u8, w: WheelSpeeds, out: &mut Vec<u8>) {
        let at = out.len();
        out.push(self.start);
        out.push(id);
        for v in [w.left, w.right] {
            let q = (v / self.scale * self.full_scale())
                .round()
                .clamp(-self.full_scale(), self.full_scale());
            let q = if q.is_finite() { q } else { 0.0 };
            if self.speed_bytes == 1 {
                out.push(q as i8 as u8);
            } else {
                out.extend_from_slice(&(q as i16).to_le_bytes());
            }
        }
        if let Some(c) = self.check(&out[at + 1..]) {
            out.push(c);
        }
    }

    /// Finds the valid packets in a byte stream (resynchronising on the start byte after
    /// garbage or a bad checksum): robot id and rim speeds.
    pub fn decode(&self, bytes: &[u8]) -> Vec<(u8, WheelSpeeds)> {
        let n = self.packet_len();
        let mut out = Vec::new();
        let mut i = 0;
        while i + n <= bytes.len() {
            if bytes[i] != self.start {
                i += 1;
                continue;
            }
            let p = &bytes[i..i + n];
            let body_end = 2 + 2 * self.speed_bytes as usize;
            if let Some(c) = self.check(&p[1..body_end]) {
                if p[body_end] != c {
                    i += 1;
                    continue;
                }
            }
            let speed = |k: usize| -> f64 {
                let q = if self.speed_bytes == 1 {
                    p[2 + k] as i8 as f64
                } else {
                    i16::from_le_bytes([p[2 + 2 * k], p[3 + 2 * k]]) as f64
                };
                q / self.full_scale() * self.scale
            };
            out.push((p[1], WheelSpeeds::new(speed(0), speed(1))));
            i += n;
        }
        out
    }
}

/// Where radio packets go.
pub trait RadioLink: Send {
    /// Writes one batch of packets.
    fn send(&mut self, bytes: &[u8]) -> io::Result<()>;
    /// What the link is, for messages.
    fn describe(&self) -> String;
}

/// A serial port (a USB radio dongle).
pub struct SerialLink {
    port: Box<dyn serialport::SerialPort>,
    path: String,
}

impl SerialLink {
    /// Opens `path` at `baud` 8N1.
    pub fn open(path: &str, baud: u32) -> Result<SerialLink> {
        let port = serialport::new(path, baud)
            .timeout(Duration::from_millis(100))
            .open()
            .map_err(|e| {
                Error::Open(format!(
                    "cannot open serial port {path} at {baud} baud: {e}"
                ))
            })?;
        Ok(SerialLink {
            port,
            path: path.into(),
        })
    }
}

impl RadioLink for SerialLink {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        self.port.write_all(bytes)?;
        self.port.flush()
    }
    fn describe(&self) -> String {
        format!("serial {}", self.path)
    }
}

/// A UDP radio bridge (a network radio base station, or `robosoc radio bridge`).
pub struct UdpLink {
    sock: UdpSocket,
    dest: String,
}

impl UdpLink {
    /// Sends to `dest` (`HOST:PORT`).
    pub fn connect(dest: &str) -> Result<UdpLink> {
        let addr = robosoc_league::udp::parse_addr("radio bridge", dest)?;
        let sock = robosoc_league::udp::sender(addr, std::net::Ipv4Addr::LOCALHOST)
            .map_err(|e| Error::Open(format!("radio bridge {dest}: {e}")))?;
        Ok(UdpLink {
            sock,
            dest: dest.into(),
        })
    }
}

impl RadioLink for UdpLink {
    fn send(&mut self, bytes: &[u8]) -> io::Result<()> {
        match robosoc_league::udp::send(&self.sock, bytes) {
            Ok(()) => Ok(()),
            // Nobody listening yet: the bridge may start later; not an error for a radio.
            Err(e) if e.kind() == io::ErrorKind::ConnectionRefused => Ok(()),
            Err(e) => Err(e),
        }
    }
    fn describe(&self) -> String {
        format!("udp {}", self.dest)
    }
}

/// Opens a link from `serial:PATH[@BAUD]` or `udp:HOST:PORT`.
pub fn open_link(spec: &str, default_baud: u32) -> Result<Box<dyn RadioLink>> {
    if let Some(rest) = spec.strip_prefix("serial:") {
        let (path, baud) = match rest.rsplit_once('@') {
            Some((p, b)) => (
                p,
                b.parse()
                    .map_err(|_| format!("radio: baud rate '{b}' is not a number"))?,
            ),
            None => (rest, default_baud),
        };
        Ok(Box::new(SerialLink::open(path, baud)?))
    } else if let Some(rest) = spec.strip_prefix("udp:") {
        Ok(Box::new(UdpLink::connect(rest)?))
    } else {
        Err(format!("radio: '{spec}' is neither serial:PATH[@BAUD] nor udp:HOST:PORT").into())
    }
}

/// A radio: a link, a packet format and a send rate.
pub struct Radio {
    link: Box<dyn RadioLink>,
    format: RadioFormat,
    period: f64,
    last_sent: Option<f64>,
    buf: Vec<u8>,
    /// Packets written.
    pub packets: u64,
}

impl Radio {
    /// A radio sending at most `rate_hz` batches a second.
    pub fn new(link: Box<dyn RadioLink>, format: RadioFormat, rate_hz: f64) -> Radio {
        Radio {
            link,
            format,
            period: 1.0 / rate_hz.max(1e-3),
            last_sent: None,
            buf: Vec::new(),
            packets: 0,
        }
    }

    /// The link's description.
    pub fn describe(&self) -> String {
        self.link.describe()
    }

    /// Sends one batch of wheel commands unless the last batch went out less than three
    /// quarters of a send period before `now` (s) — the slack lets a 60 Hz vision stream drive
    /// a 60 Hz radio despite jitter; true when sent.
    pub fn send(&mut self, now: f64, wheels: &[(u8, WheelSpeeds)]) -> io::Result<bool> {
        if let Some(t) = self.last_sent {
            if now - t < self.period * 0.75 {
                return Ok(false);
            }
        }
        self.buf.clear();
        for &(id, w) in wheels {
            self.format.encode(id, w, &mut self.buf);
        }
        self.link.send(&self.buf)?;
        self.packets += wheels.len() as u64;
        self.last_sent = Some(now);
        Ok(true)
    }

    /// Commands every robot in `ids` to stop, now.
    pub fn stop(&mut self, ids: &[u8]) -> io::Result<()> {
        self.buf.clear();
        for &id in ids {
            self.format.encode(id, WheelSpeeds::STOP, &mut self.buf);
        }
        self.link.send(&self.buf)?;
        self.packets += ids.len() as u64;
        Ok(())
    }
}

/// Why the bridge refused a datagram: it must hold whole, valid packets of the configured
/// format and nothing else, so a datagram of garbage never reaches the radio.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum DatagramError {
    /// A datagram with no bytes.
    #[error("empty datagram")]
    Empty,
    /// A length that is not a whole number of packets (or more than one per radio id).
    #[error("{len} bytes is not a whole number of {packet}-byte packets (at most 256)")]
    Length {
        /// The datagram's length.
        len: usize,
        /// One packet's length.
        packet: usize,
    },
    /// A packet whose start byte or checksum is wrong.
    #[error("packet {index} has a bad start byte or checksum")]
    Packet {
        /// Which packet, from 0.
        index: usize,
    },
    /// Two packets for one robot in one batch.
    #[error("robot {0} appears twice")]
    DuplicateId(u8),
    /// A robot id outside the bridge's allowed ids.
    #[error("robot {0} is not one of the allowed ids")]
    UnknownId(u8),
}

impl RadioFormat {
    /// Parses a datagram that holds one batch: whole packets of this format, back to back,
    /// each with a good start byte and checksum, one per robot. Anything else is refused
    /// whole, because a packet cut out of noise would drive a robot.
    pub fn parse_datagram(&self, bytes: &[u8]) -> Result<Vec<(u8, WheelSpeeds)>, DatagramError> {
        let n = self.packet_len();
        if bytes.is_empty() {
            return Err(DatagramError::Empty);
        }
        if !bytes.len().is_multiple_of(n) || bytes.len() / n > 256 {
            return Err(DatagramError::Length {
                len: bytes.len(),
                packet: n,
            });
        }
        let mut out: Vec<(u8, WheelSpeeds)> = Vec::with_capacity(bytes.len() / n);
        for (index, p) in bytes.chunks_exact(n).enumerate() {
            let got = self.decode(p);
            let [(id, w)] = got[..] else {
                return Err(DatagramError::Packet { index });
            };
            if out.iter().any(|&(i, _)| i == id) {
                return Err(DatagramError::DuplicateId(id));
            }
            out.push((id, w));
        }
        Ok(out)
    }
}

/// How a bridge runs.
#[derive(Debug, Clone, PartialEq)]
pub struct BridgeConfig {
    /// The packet format, on both sides.
    pub format: RadioFormat,
    /// Silence on the UDP side after which every robot heard of is commanded to stop.
    pub timeout: Duration,
    /// Stop batches per second while the UDP side is silent.
    pub stop_rate_hz: f64,
    /// Senders whose datagrams are accepted (an address with port 0 allows every port of
    /// that host); empty allows everyone.
    pub allow: Vec<SocketAddr>,
    /// Robot ids that may be commanded; `None` allows all 256.
    pub ids: Option<Vec<u8>>,
}

impl BridgeConfig {
    /// A bridge for `format` with the given silence timeout, stopping at 20 Hz, open to every
    /// sender and id.
    pub fn new(format: RadioFormat, timeout: Duration) -> BridgeConfig {
        BridgeConfig {
            format,
            timeout,
            stop_rate_hz: 20.0,
            allow: Vec::new(),
            ids: None,
        }
    }

    fn allows(&self, from: SocketAddr) -> bool {
        self.allow.is_empty()
            || self
                .allow
                .iter()
                .any(|a| a.ip() == from.ip() && (a.port() == 0 || a.port() == from.port()))
    }
}

/// Parses a comma-separated allow-list: `HOST` (every port) or `HOST:PORT`, IPv4 or IPv6.
pub fn parse_allow_list(s: &str) -> Result<Vec<SocketAddr>> {
    s.split(',')
        .map(str::trim)
        .filter(|p| !p.is_empty())
        .map(|p| {
            p.parse::<SocketAddr>()
                .or_else(|_| {
                    p.parse::<std::net::IpAddr>()
                        .map(|ip| SocketAddr::new(ip, 0))
                })
                .map_err(|_| {
                    Error::Invalid(format!(
                        "allow-list: '{p}' is not an address (HOST or HOST:PORT)"
                    ))
                })
        })
        .collect()
}

/// Parses robot ids: `0,1,2` or ranges `0-4,9`.
pub fn parse_ids(s: &str) -> Result<Vec<u8>> {
    let bad = |p: &str| Error::Invalid(format!("ids: '{p}' is not an id 0..255 or a range a-b"));
    let mut ids = Vec::new();
    for p in s.split(',').map(str::trim).filter(|p| !p.is_empty()) {
        let (a, b) = match p.split_once('-') {
            Some((a, b)) => (a.trim(), b.trim()),
            None => (p, p),
        };
        let (a, b): (u8, u8) = (
            a.parse().map_err(|_| bad(p))?,
            b.parse().map_err(|_| bad(p))?,
        );
        if a > b {
            return Err(bad(p));
        }
        ids.extend(a..=b);
    }
    if ids.is_empty() {
        return Err(Error::Invalid("ids: no id given".into()));
    }
    ids.sort_unstable();
    ids.dedup();
    Ok(ids)
}

/// What a bridge run did.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct BridgeReport {
    /// Datagrams forwarded.
    pub forwarded: u64,
    /// Robot packets forwarded (re-framed by the bridge).
    pub packets: u64,
    /// Datagrams refused as malformed: not whole valid packets of the format.
    pub malformed: u64,
    /// Datagrams refused for commanding a robot outside the allowed ids.
    pub unknown_ids: u64,
    /// Datagrams refused because their sender is not on the allow-list.
    pub foreign: u64,
    /// Times the UDP side fell silent past the timeout (robots commanded to stop).
    pub link_losses: u64,
    /// Stop batches written.
    pub stops: u64,
}

impl BridgeReport {
    /// Datagrams refused for any reason.
    pub fn refused(&self) -> u64 {
        self.malformed + self.unknown_ids + self.foreign
    }
}

/// Forwards radio commands arriving on `sock` to `link` until `quit` is set. Every datagram
/// is parsed into packets ([`RadioFormat::parse_datagram`]); only whole valid batches from
/// allowed senders for allowed ids are forwarded, re-encoded by the bridge, and only they
/// keep the link alive. When none arrives for the timeout, writes stop packets for every
/// robot heard of, `stop_rate_hz` times a second, until commands arrive again.
pub fn run_bridge(
    sock: &UdpSocket,
    link: &mut dyn RadioLink,
    config: &BridgeConfig,
    quit: &AtomicBool,
    mut on_event: impl FnMut(&str),
) -> io::Result<BridgeReport> {
    let format = config.format;
    let mut report = BridgeReport::default();
    let mut buf = vec![0u8; robosoc_league::udp::MAX_DATAGRAM];
    let mut ids: Vec<u8> = Vec::new();
    let mut last = Instant::now();
    let mut lost = false;
    let mut last_stop: Option<Instant> = None;
    let stop_period = Duration::from_secs_f64(1.0 / config.stop_rate_hz.max(0.1));
    sock.set_read_timeout(Some(Duration::from_millis(5)))?;
    let mut out = Vec::new();
    while !quit.load(Ordering::Relaxed) {
        if let Some((n, from)) = robosoc_league::udp::recv(sock, &mut buf)? {
            let verdict = if !config.allows(from) {
                report.foreign += 1;
                Err(format!("{from} is not on the allow-list"))
            } else {
                let unknown = |batch: &[(u8, WheelSpeeds)]| {
                    let allowed = config.ids.as_ref()?;
                    batch
                        .iter()
                        .map(|&(id, _)| id)
                        .find(|id| !allowed.contains(id))
                };
                match format.parse_datagram(&buf[..n]) {
                    Ok(batch) => match unknown(&batch) {
                        Some(id) => {
                            report.unknown_ids += 1;
                            Err(format!("from {from}: {}", DatagramError::UnknownId(id)))
                        }
                        None => Ok(batch),
                    },
                    Err(e) => {
                        report.malformed += 1;
                        Err(format!("from {from}: {e}"))
                    }
                }
            };
            match verdict {
                Ok(batch) => {
                    out.clear();
                    for &(id, w) in &batch {
                        if !ids.contains(&id) {
                            ids.push(id);
                        }
                        format.encode(id, w, &mut out);
                    }
                    link.send(&out)?;
                    report.forwarded += 1;
                    report.packets += batch.len() as u64;
                    last = Instant::now();
                    if lost {
                        lost = false;
                        on_event("link back: forwarding commands again");
                    }
                    continue;
                }
                Err(why) => {
                    // Told for the first three and then at powers of two from 1024, so a flood cannot
                    // flood the terminal too.
                    let k = report.refused();
                    if k <= 3 || (k.is_power_of_two() && k >= 1024) {
                        on_event(&format!("refused datagram #{k}: {why}"));
                    }
                }
            }
        }
        if last.elapsed() > config.timeout && !ids.is_empty() {
            if !lost {
                lost = true;
                report.link_losses += 1;
                on_event(&format!(
                    "link lost: no commands for {:.0} ms, stopping {} robots",
                    config.timeout.as_secs_f64() * 1e3,
                    ids.len()
                ));
            }
            if last_stop.is_none_or(|t| t.elapsed() >= stop_period) {
                out.clear();
                for &id in &ids {
                    format.encode(id, WheelSpeeds::STOP, &mut out);
                }
                link.send(&out)?;
                report.stops += 1;
                last_stop = Some(Instant::now());
            }
        }
    }
    Ok(report)
}
