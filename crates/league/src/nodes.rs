//! The strategy server's side of the distributed two-camera vision [thesis §3.8; spec
//! `vision.md` §10]: [`MergedVision`] sends each vision node the world to render (simulation),
//! collects their SSL-Vision detection frames over UDP and merges them with
//! [`robosoc_vision::merge::Merger`].
//!
//! A node that stops answering is marked down after a few frames (the server stops waiting
//! for it, the other camera covers what it sees, the gap is printed and the merged frame's
//! `camera_id` — a bit mask of the cameras that contributed, 1 = left, 2 = right — records it
//! in the log); when it answers again hand-over resumes.

use crate::node::{self, Msg, NodeControl};
use crate::{ssl, udp};
use robosoc_vision::merge::Merger;
use robosoc_vision::{DetectionFrame, Vision, VisionInput};
use serde::{Deserialize, Serialize};
use std::net::{Ipv4Addr, SocketAddrV4, UdpSocket};
use std::time::{Duration, Instant};

/// Settings of the distributed vision.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct NodesConfig {
    /// Where the strategy server receives the nodes' detections.
    pub listen: String,
    /// Each node's address (feed and control), camera 0 (left half) then camera 1 (right).
    pub nodes: Vec<String>,
    /// Width of the overlap band EFJI as a fraction of the field length [§3.8.4: 15 %].
    pub overlap: f64,
    /// Hysteresis half-band h_s (m) of the responsibility hand-over; larger than the
    /// cameras' disagreement (Proposed default: 3 cm against ~1 cm measured).
    pub hysteresis: f64,
    /// Longest wait per frame for a node that is up (ms).
    pub wait_ms: u64,
    /// A node that misses this many frames in a row is down and no longer waited for.
    pub down_after: u32,
    /// Frames of whole-image scans asked for when both cameras lose an object.
    pub full_scan_frames: u32,
}

impl Default for NodesConfig {
    fn default() -> Self {
        NodesConfig {
            listen: "127.0.0.1:10030".into(),
            nodes: vec!["127.0.0.1:10031".into(), "127.0.0.1:10032".into()],
            overlap: 0.15,
            hysteresis: 0.03,
            wait_ms: 40,
            down_after: 5,
            full_scan_frames: 3,
        }
    }
}

struct NodeLink {
    addr: SocketAddrV4,
    up: bool,
    misses: u32,
    latest: Option<DetectionFrame>,
}

/// The strategy server's vision stage over two vision nodes.
pub struct MergedVision {
    out: UdpSocket,
    inp: UdpSocket,
    nodes: Vec<NodeLink>,
    merger: Merger,
    wait: Duration,
    down_after: u32,
    buf: Vec<u8>,
    /// Node outages: (camera, frame it went down, frame it came back).
    pub gaps: Vec<(u32, u64, Option<u64>)>,
    /// Datagrams that did not decode.
    pub bad_packets: u64,
}

impl MergedVision {
    /// Binds the server's socket and addresses the nodes of `n`.
    pub fn new(n: &NodesConfig) -> crate::Result<Self> {
        if n.nodes.len() != 2 {
            return Err(crate::Error::Invalid(
                "vision.nodes.nodes must name two nodes (left, right)".into(),
            ));
        }
        if !(n.hysteresis.is_finite() && n.hysteresis >= 0.0) {
            return Err(crate::Error::Invalid(
                "vision.nodes.hysteresis must be >= 0".into(),
            ));
        }
        if !(n.overlap.is_finite() && n.overlap > 0.0 && n.overlap < 0.9) {
            return Err(crate::Error::Invalid(
                "vision.nodes.overlap must be within (0, 0.9)".into(),
            ));
        }
        let listen = udp::parse_addr("vision.nodes.listen", &n.listen)?;
        let inp = udp::receiver(listen, Ipv4Addr::LOCALHOST, Duration::from_millis(1))
            .map_err(|e| crate::Error::socket(format!("vision server socket {listen}"), e))?;
        let out = UdpSocket::bind((Ipv4Addr::UNSPECIFIED, 0))
            .map_err(|e| crate::Error::socket("vision server socket", e))?;
        let nodes = n
            .nodes
            .iter()
            .map(|a| {
                Ok(NodeLink {
                    addr: udp::parse_addr("vision.nodes.nodes", a)?,
                    up: true,
                    misses: 0,
                    latest: None,
                })
            })
            .collect::<crate::Result<Vec<_>>>()?;
        Ok(MergedVision {
            out,
            inp,
            nodes,
            merger: Merger::new(n.hysteresis, n.full_scan_frames),
            wait: Duration::from_millis(n.wait_ms),
            down_after: n.down_after.max(1),
            buf: vec![0; udp::MAX_DATAGRAM],
            gaps: Vec::new(),
            bad_packets: 0,
        })
    }

    /// The merger (responsibility, labels, counters).
    pub fn merger(&self) -> &Merger {
        &self.merger
    }

    fn receive(&mut self, frame: u64, deadline: Instant) {
        // Whatever is waiting is read first, even with every node down: that is how a node
        // that comes back is noticed.
        let mut drained = false;
        loop {
            let waiting = self
                .nodes
                .iter()
                .any(|n| n.up && n.latest.as_ref().is_none_or(|d| d.frame_number < frame));
            if drained && (!waiting || Instant::now() >= deadline) {
                return;
            }
            let Ok(Some((len, _))) = udp::recv(&self.inp, &mut self.buf) else {
                drained = true;
                continue;
            };
            let Ok(p) = ssl::decode(&self.buf[..len]) else {
                self.bad_packets += 1;
                continue;
            };
            let Some(d) = p.detection.as_ref() else {
                continue;
            };
            let d = ssl::ssl_to_detection(d, ssl::HomeColour::Blue);
            let cam = d.camera_id as usize;
            if cam >= self.nodes.len() {
                self.bad_packets += 1;
                continue;
            }
            let n = &mut self.nodes[cam];
            if !n.up {
                n.up = true;
                n.misses = 0;
                eprintln!("vision node {cam} is back at frame {frame}: hand-over resumes");
                if let Some(g) = self.gaps.iter_mut().rev().find(|g| g.0 == cam as u32) {
                    g.2 = Some(frame);
                }
            }
            if n.latest
                .as_ref()
                .is_none_or(|l| l.frame_number <= d.frame_number)
            {
                n.latest = Some(d);
            }
        }
    }
}

impl Vision for MergedVision {
    fn name(&self) -> &str {
        "nodes"
    }
    fn needs_image(&self) -> bool {
        false
    }
    fn process(&mut self, input: &VisionInput<'_>) -> DetectionFrame {
        let feed = node::encode(Msg::Feed(node::feed(input.truth)));
        for n in &self.nodes {
            // A node that is down may come back: keep feeding it.
            let _ = self.out.send_to(&feed, n.addr);
        }
        self.receive(input.frame, Instant::now() + self.wait);
        let mut cams: [Option<DetectionFrame>; 2] = [None, None];
        for (i, n) in self.nodes.iter_mut().enumerate() {
            let fresh = n
                .latest
                .take()
                .filter(|d| d.frame_number + 1 >= input.frame);
            match fresh {
                Some(d) if d.frame_number == input.frame => {
                    n.misses = 0;
                    cams[i] = Some(d);
                }
                Some(late) => {
                    // One frame late (unsynchronised cameras): used, and the node is alive.
                    n.misses = 0;
                    cams[i] = Some(late);
                }
                None => {
                    n.misses += 1;
                    if n.up && n.misses >= self.down_after {
                        n.up = false;
                        let at = (input.frame + 1).saturating_sub(n.misses as u64);
                        eprintln!(
                            "vision node {i} lost at frame {at}: the other camera covers what it sees"
                        );
                        self.gaps.push((i as u32, at, None));
                    }
                }
            }
        }
        let (mut out, req) = self
            .merger
            .merge(input.frame, [cams[0].as_ref(), cams[1].as_ref()]);
        out.t_capture = input.time;
        out.t_sent = input.time;
        if let Some(r) = req {
            for (i, n) in self.nodes.iter().enumerate() {
                let c = node::encode(Msg::Control(NodeControl {
                    camera_id: i as u32,
                    full_scan_frames: r.frames,
                    frame: input.frame,
                }));
                let _ = self.out.send_to(&c, n.addr);
            }
        }
        out
    }
}
