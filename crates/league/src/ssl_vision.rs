//! SSL-Vision in and out of a match: [`SslPublisher`] multicasts every frame's detections as
//! `SSL_WrapperPacket`s (geometry once a second) so SSL-Vision clients show our vision
//! (`match --ssl-out`), and [`SslVisionSource`] is a vision stage that reads a real
//! SSL-Vision (`--vision ssl-vision:ADDR`), so tracking and strategy run off it.

use crate::{ssl, udp};
use robosoc_log::proto;
use robosoc_vision::{DetectionFrame, Vision, VisionInput};
use serde::{Deserialize, Serialize};
use std::net::{Ipv4Addr, UdpSocket};
use std::time::{Duration, Instant};

/// Settings of the SSL-Vision source.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SslVisionConfig {
    /// Address the packets arrive on (multicast group or unicast).
    pub addr: String,
    /// Interface for the multicast group.
    pub iface: String,
    /// Longest wait for a packet per frame (ms) when none has arrived since the last frame.
    pub wait_ms: u64,
    /// Our home team wears yellow (SSL-Vision reports both colours).
    pub home_is_yellow: bool,
    /// Hand-over hysteresis (m) between cameras 0 and 1 [§3.8].
    pub hysteresis: f64,
}

impl Default for SslVisionConfig {
    fn default() -> Self {
        SslVisionConfig {
            addr: ssl::DEFAULT_ADDR.into(),
            iface: "127.0.0.1".into(),
            wait_ms: 20,
            home_is_yellow: false,
            hysteresis: 0.03,
        }
    }
}

/// A vision stage fed by SSL-Vision over UDP.
pub struct SslVisionSource {
    sock: UdpSocket,
    wait: Duration,
    home: ssl::HomeColour,
    buf: Vec<u8>,
    /// Latest detection per camera id since the last frame, merged per §3.8.
    latest: robosoc_vision::merge::CameraMerge,
    fresh: bool,
    /// Datagrams that did not decode.
    pub bad_packets: u64,
    /// Detection packets used.
    pub packets: u64,
}

impl SslVisionSource {
    /// Joins the group (or binds the address) of `cfg`.
    pub fn new(cfg: &SslVisionConfig) -> crate::Result<Self> {
        let addr = udp::parse_addr("vision.ssl_vision.addr", &cfg.addr)?;
        let iface: Ipv4Addr = cfg.iface.parse().map_err(|_| {
            crate::Error::Invalid(format!(
                "vision.ssl_vision.iface: '{}' is not IPv4",
                cfg.iface
            ))
        })?;
        let sock = udp::receiver(addr, iface, Duration::from_millis(1))
            .map_err(|e| crate::Error::socket(format!("SSL-Vision socket {addr}"), e))?;
        Ok(SslVisionSource {
            sock,
            wait: Duration::from_millis(cfg.wait_ms),
            home: if cfg.home_is_yellow {
                ssl::HomeColour::Yellow
            } else {
                ssl::HomeColour::Blue
            },
            buf: vec![0; udp::MAX_DATAGRAM],
            latest: robosoc_vision::merge::CameraMerge::new(cfg.hysteresis),
            fresh: false,
            bad_packets: 0,
            packets: 0,
        })
    }

    fn drain(&mut self, until: Option<Instant>) {
        // A flood must not hold the frame up: at most this many datagrams per frame.
        let mut budget = 256;
        loop {
            budget -= 1;
            if budget == 0 {
                return;
            }
            let got = udp::recv(&self.sock, &mut self.buf).ok().flatten();
            match got {
                Some((n, _)) => match ssl::decode(&self.buf[..n]) {
                    Ok(p) => {
                        if let Some(d) = p.detection.as_ref() {
                            self.packets += 1;
                            self.latest.add(ssl::ssl_to_detection(d, self.home));
                            self.fresh = true;
                        }
                    }
                    Err(_) => self.bad_packets += 1,
                },
                None => {
                    if !self.fresh && until.is_some_and(|t| Instant::now() < t) {
                        continue;
                    }
                    return;
                }
            }
        }
    }
}

impl Vision for SslVisionSource {
    fn name(&self) -> &str {
        "ssl-vision"
    }
    fn needs_image(&self) -> bool {
        false
    }
    fn process(&mut self, input: &VisionInput<'_>) -> DetectionFrame {
        self.drain(Some(Instant::now() + self.wait));
        self.fresh = false;
        let mut out = self.latest.take(input.frame);
        out.t_capture = input.time;
        out.t_sent = input.time;
        out
    }
}

/// Publishes a match's detections as SSL-Vision does.
pub struct SslPublisher {
    sock: UdpSocket,
    geometry: crate::ecosystem::SslGeometryData,
    /// Packets sent.
    pub sent: u64,
}

impl SslPublisher {
    /// Sends to `addr` through `iface`, with the geometry of the log's metadata.
    pub fn new(addr: &str, iface: &str, meta: &proto::Metadata) -> crate::Result<Self> {
        let addr = udp::parse_addr("--ssl-out", addr)?;
        let iface: Ipv4Addr = iface
            .parse()
            .map_err(|_| crate::Error::Invalid(format!("--ssl-iface: '{iface}' is not IPv4")))?;
        let sock = udp::sender(addr, iface)
            .map_err(|e| crate::Error::socket(format!("SSL-Vision output {addr}"), e))?;
        let field = meta
            .field
            .as_ref()
            .map(robosoc_log::record::field_geometry)
            .unwrap_or_else(|| robosoc_geom::FieldPreset::Vsss3v3.geometry());
        let cams: Vec<(u32, robosoc_geom::PinholeCamera, f64)> = meta
            .camera
            .as_ref()
            .map(|c| {
                let m = robosoc_log::record::pinhole(c);
                vec![(0, m, m.x0)]
            })
            .unwrap_or_default();
        Ok(SslPublisher {
            sock,
            geometry: ssl::geometry(&field, &cams),
            sent: 0,
        })
    }

    /// Sends one log frame's detections (and the geometry every 60th frame).
    pub fn publish(&mut self, f: &proto::Frame) {
        let Some(d) = f.detection.as_ref() else {
            return;
        };
        let det = ssl::detection_to_ssl(&robosoc_log::record::detection_frame(d));
        let geometry = f
            .frame_number
            .is_multiple_of(60)
            .then(|| self.geometry.clone());
        if udp::send(&self.sock, &ssl::encode(Some(det), geometry)).is_ok() {
            self.sent += 1;
        }
    }
}
