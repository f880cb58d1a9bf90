//! Distributed two-camera vision [thesis §3.8, Figs 3.28–3.31; spec `vision.md` §10].
//!
//! Two vision nodes (`robosoc vision node --camera 0|1`), separate processes, each see one half
//! of the field plus the overlap band EFJI around the centre line (15 % of the field by
//! default). Each tracks its whole view incrementally and scans the band fully every frame, and
//! sends SSL-Vision `SSL_WrapperPacket`s with its camera id to the strategy server over UDP.
//! The server ([`MergedVision`], `--vision nodes`) merges them ([`Merger`]):
//!
//! 1. each object is the responsibility of one camera, handed over by its signed distance from
//!    the centre line with a hysteresis half-band `h_s` larger than the noise (left → right
//!    when x > +h_s, right → left when x < −h_s);
//! 2. when both cameras lose an object, the server asks both nodes for full-image scans;
//! 3. opponents without an id patch are labelled O1, O2, … consistently across the cameras; two
//!    reports at one position are one robot.
//!
//! A node that stops answering is marked down after a few frames (the server stops waiting
//! for it, the other camera covers what it sees, the gap is printed and the merged frame's
//! `camera_id` — a bit mask of the cameras that contributed, 1 = left, 2 = right — records it
//! in the log); when it answers again hand-over resumes. In simulation the server also sends
//! each node the world to render (`CameraFeed`); a real node would grab its own camera.

use robosoc_geom::{FieldGeometry, Side, Vec2};
use robosoc_net::node::{self, Msg, NodeControl};
use robosoc_net::{ssl, udp};
use robosoc_vision::{DetectionBall, DetectionFrame, DetectionRobot, Vision, VisionInput};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::net::{Ipv4Addr, SocketAddrV4, UdpSocket};
use std::time::{Duration, Instant};

use crate::config::MatchConfig;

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

/// What one camera sees and reports.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct View {
    /// Camera id: 0 left, 1 right.
    pub camera: u32,
    /// Field x the camera hangs above (m).
    pub centre_x: f64,
    /// Length of field the image covers (m).
    pub length: f64,
    /// Reported region: objects with x in `[x_min, x_max]`.
    pub x_min: f64,
    /// See `x_min`.
    pub x_max: f64,
    /// The overlap band EFJI: x in `[-band, band]`.
    pub band: f64,
}

/// The two cameras' views of `field` with an overlap band `overlap × length` wide; each
/// image reaches one robot beyond its reported region, so an object at the band's edge is
/// whole in both images.
pub fn views(field: &FieldGeometry, overlap: f64, robot: f64) -> [View; 2] {
    let band = overlap.clamp(0.01, 0.9) * field.length / 2.0;
    let outer = field.half_length() + field.goal_depth.max(field.wall_thickness);
    let inner = band + robot;
    let length = outer + inner;
    let centre = (outer - inner) / 2.0;
    [
        View {
            camera: 0,
            centre_x: -centre,
            length,
            x_min: -outer,
            x_max: band,
            band,
        },
        View {
            camera: 1,
            centre_x: centre,
            length,
            x_min: -band,
            x_max: outer,
            band,
        },
    ]
}

/// An object the merger keeps apart from the others.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Key {
    /// The ball.
    Ball,
    /// A robot with its id patch read.
    Robot(Side, u32),
    /// An anonymous robot of a side, by the merger's label (O1 = 1, …).
    Label(Side, u32),
}

/// A request the merger makes of the nodes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ScanRequest {
    /// Frames of whole-image scans.
    pub frames: u32,
}

/// The strategy server's fusion of the two cameras' reports [§3.8 rules 1–3].
#[derive(Debug, Clone)]
pub struct Merger {
    hysteresis: f64,
    full_scan_frames: u32,
    /// Responsible camera per object.
    resp: BTreeMap<Key, u32>,
    /// Frames each known object has been missing from both cameras.
    lost: BTreeMap<Key, u32>,
    /// Anonymous robots' labels, last positions and the frame they were last seen.
    labels: Vec<Label>,
    next_label: [u32; 2],
    last_request: Option<u64>,
    pending: bool,
    last_ball: Option<Vec2>,
    /// Hand-overs of responsibility so far (each object counted every time it changes camera).
    pub handovers: u64,
    /// Full-scan requests sent.
    pub scan_requests: u64,
}

type Report = (Key, DetectionRobot);
type Label = (Side, u32, Vec2, u64);

impl Merger {
    /// A merger with half-band `hysteresis` (m) asking for `full_scan_frames` scans.
    pub fn new(hysteresis: f64, full_scan_frames: u32) -> Self {
        Merger {
            hysteresis,
            full_scan_frames,
            resp: BTreeMap::new(),
            lost: BTreeMap::new(),
            labels: Vec::new(),
            next_label: [1, 1],
            last_request: None,
            pending: false,
            last_ball: None,
            handovers: 0,
            scan_requests: 0,
        }
    }

    /// The camera responsible for an object now.
    pub fn responsible(&self, k: Key) -> Option<u32> {
        self.resp.get(&k).copied()
    }

    /// The anonymous robots' labels and positions (O1 = 1, …).
    pub fn labels(&self) -> Vec<(Side, u32, Vec2)> {
        self.labels.iter().map(|l| (l.0, l.1, l.2)).collect()
    }

    fn choose(&mut self, k: Key, l: Option<Vec2>, r: Option<Vec2>) -> Option<u32> {
        let cur = self.resp.get(&k).copied();
        let h = self.hysteresis;
        let next = match (l, r) {
            (Some(_), None) => 0,
            (None, Some(_)) => 1,
            (Some(a), Some(b)) => {
                let x = (a.x + b.x) / 2.0;
                match cur {
                    Some(0) if x > h => 1,
                    Some(0) => 0,
                    Some(_) if x < -h => 0,
                    Some(c) => c,
                    None => u32::from(x >= 0.0),
                }
            }
            (None, None) => return None,
        };
        if cur.is_some_and(|c| c != next) {
            self.handovers += 1;
        }
        self.resp.insert(k, next);
        Some(next)
    }

    /// Gives anonymous robots consistent labels: reports of the two cameras within 5 cm are
    /// one robot; each robot takes the label of the nearest labelled robot of its side within
    /// 20 cm, or a new one.
    fn label(&mut self, frame: u64, side: Side, cams: [&[DetectionRobot]; 2]) -> [Vec<Report>; 2] {
        let mut robots: Vec<(Vec2, [Option<DetectionRobot>; 2])> = Vec::new();
        for (c, list) in cams.iter().enumerate() {
            for d in list.iter().filter(|d| d.robot_id.is_none()) {
                let p = Vec2::new(d.x, d.y);
                match robots
                    .iter_mut()
                    .find(|(q, s)| s[c].is_none() && q.distance(p) < 0.05)
                {
                    Some((_, s)) => s[c] = Some(*d),
                    None => {
                        let mut s = [None, None];
                        s[c] = Some(*d);
                        robots.push((p, s));
                    }
                }
            }
        }
        let (mut free, mut kept): (Vec<Label>, Vec<Label>) = std::mem::take(&mut self.labels)
            .into_iter()
            .partition(|l| l.0 == side);
        let mut out: [Vec<Report>; 2] = [Vec::new(), Vec::new()];
        for (p, s) in robots {
            let best = free
                .iter()
                .enumerate()
                .filter(|(_, l)| l.2.distance(p) < 0.20)
                .min_by(|a, b| a.1 .2.distance(p).total_cmp(&b.1 .2.distance(p)))
                .map(|(i, _)| i);
            let label = match best {
                Some(i) => free.swap_remove(i).1,
                None => {
                    let n = self.next_label[side.index()];
                    self.next_label[side.index()] += 1;
                    n
                }
            };
            kept.push((side, label, p, frame));
            for (c, d) in s.iter().enumerate() {
                if let Some(d) = d {
                    out[c].push((Key::Label(side, label), *d));
                }
            }
        }
        // Labels not seen this frame keep their last position for two seconds (re-found there).
        kept.extend(free.into_iter().filter(|l| frame <= l.3 + 120));
        self.labels = kept;
        out
    }

    /// Merges one frame of the two cameras' reports (`None`: that camera sent nothing); gives
    /// the merged frame and, when both cameras lost an object, a full-scan request.
    pub fn merge(
        &mut self,
        frame: u64,
        cams: [Option<&DetectionFrame>; 2],
    ) -> (DetectionFrame, Option<ScanRequest>) {
        let empty = DetectionFrame::default();
        let c = [cams[0].unwrap_or(&empty), cams[1].unwrap_or(&empty)];
        let mut out = DetectionFrame {
            frame_number: frame,
            camera_id: u32::from(cams[0].is_some()) | (u32::from(cams[1].is_some()) << 1),
            ..DetectionFrame::default()
        };
        for (i, f) in c.iter().enumerate() {
            if cams[i].is_some() {
                out.t_capture = out.t_capture.max(f.t_capture);
                out.t_sent = out.t_sent.max(f.t_sent);
                out.pixels_processed += f.pixels_processed;
            }
        }
        let mut seen: Vec<Key> = Vec::new();
        // The ball: each camera's candidate nearest the last merged ball (its best one at
        // first); two cameras that disagree by more than 10 cm do not both see the ball — the
        // one nearer the last ball (or the more confident) does.
        let pick = |f: &DetectionFrame| -> Option<DetectionBall> {
            match self.last_ball {
                Some(p) => f.balls.iter().copied().min_by(|a, b| {
                    let da = Vec2::new(a.x, a.y).distance(p);
                    let db = Vec2::new(b.x, b.y).distance(p);
                    da.total_cmp(&db)
                }),
                None => f.balls.first().copied(),
            }
        };
        let mut b = [pick(c[0]), pick(c[1])];
        if let (Some(l), Some(r)) = (b[0], b[1]) {
            let (pl, pr) = (Vec2::new(l.x, l.y), Vec2::new(r.x, r.y));
            if pl.distance(pr) > 0.10 {
                let left_wins = match self.last_ball {
                    Some(p) => pl.distance(p) <= pr.distance(p),
                    None => l.confidence >= r.confidence,
                };
                b[usize::from(left_wins)] = None;
            }
        }
        let pos = |b: &Option<DetectionBall>| b.map(|b| Vec2::new(b.x, b.y));
        if let Some(cam) = self.choose(Key::Ball, pos(&b[0]), pos(&b[1])) {
            if let Some(ball) = b[cam as usize] {
                self.last_ball = Some(Vec2::new(ball.x, ball.y));
                out.balls.push(ball);
            }
            seen.push(Key::Ball);
        }
        // Robots, side by side.
        for side in [Side::Home, Side::Away] {
            let mut per: [Vec<Report>; 2] = [Vec::new(), Vec::new()];
            for (i, f) in c.iter().enumerate() {
                for d in f.robots(side).iter().filter(|d| d.robot_id.is_some()) {
                    let k = Key::Robot(side, d.robot_id.unwrap_or(0));
                    // Two claims of one id in one camera: the more confident.
                    match per[i].iter_mut().find(|(key, _)| *key == k) {
                        Some(slot) if slot.1.confidence < d.confidence => slot.1 = *d,
                        Some(_) => {}
                        None => per[i].push((k, *d)),
                    }
                }
            }
            let anon = self.label(frame, side, [c[0].robots(side), c[1].robots(side)]);
            for (i, a) in anon.into_iter().enumerate() {
                per[i].extend(a);
            }
            let mut keys: Vec<Key> = per.iter().flatten().map(|(k, _)| *k).collect();
            keys.sort();
            keys.dedup();
            for k in keys {
                let get = |i: usize| per[i].iter().find(|(kk, _)| *kk == k).map(|(_, d)| *d);
                let (l, r) = (get(0), get(1));
                let p = |d: &Option<DetectionRobot>| d.map(|d| Vec2::new(d.x, d.y));
                if let Some(cam) = self.choose(k, p(&l), p(&r)) {
                    let d = if cam == 0 { l } else { r };
                    if let Some(d) = d {
                        let list = match side {
                            Side::Home => &mut out.robots_home,
                            Side::Away => &mut out.robots_away,
                        };
                        list.push(d);
                        seen.push(k);
                    }
                }
            }
        }
        // Rule 2: both cameras lost an object they had.
        let known: Vec<Key> = self.resp.keys().copied().collect();
        let mut both_lost = false;
        for k in known {
            if seen.contains(&k) {
                self.lost.remove(&k);
            } else {
                let n = self.lost.entry(k).or_insert(0);
                *n += 1;
                if *n == 1 {
                    both_lost = true;
                }
            }
        }
        // Objects lost for two seconds are forgotten (anonymous labels expire then too).
        let stale: Vec<Key> = self
            .lost
            .iter()
            .filter(|(_, n)| **n > 120)
            .map(|(k, _)| *k)
            .collect();
        for k in stale {
            self.lost.remove(&k);
            self.resp.remove(&k);
        }
        // A loss inside the rate-limit window is asked for when the window ends.
        self.pending |= both_lost;
        let request = (self.pending
            && self
                .last_request
                .is_none_or(|f| frame >= f + self.full_scan_frames as u64))
        .then(|| {
            self.pending = false;
            self.last_request = Some(frame);
            self.scan_requests += 1;
            ScanRequest {
                frames: self.full_scan_frames,
            }
        });
        (out, request)
    }
}

/// Several cameras' SSL-Vision frames arriving on their own (real nodes, or SSL-Vision's own
/// cameras), not in step with the strategy server's frames: the latest of each is used while
/// it is younger than 100 ms, and cameras 0 and 1 are merged by the [`Merger`] once both have
/// been seen; any further cameras' objects are added as they are.
#[derive(Debug, Clone)]
pub struct CameraMerge {
    merger: Merger,
    latest: Vec<(Instant, DetectionFrame)>,
    seen: u64,
    max_age: Duration,
}

impl CameraMerge {
    /// A merge with the hand-over hysteresis `hysteresis` (m).
    pub fn new(hysteresis: f64) -> Self {
        CameraMerge {
            merger: Merger::new(hysteresis, 3),
            latest: Vec::new(),
            seen: 0,
            max_age: Duration::from_millis(100),
        }
    }

    /// Keeps a camera's newest frame.
    pub fn add(&mut self, d: DetectionFrame) {
        if d.camera_id < 64 {
            self.seen |= 1 << d.camera_id;
        }
        self.latest.retain(|(_, f)| f.camera_id != d.camera_id);
        self.latest.push((Instant::now(), d));
    }

    /// The lowest camera id seen: its frames set the pace.
    pub fn clock_camera(&self) -> u32 {
        self.seen.trailing_zeros().min(63)
    }

    /// The merged frame of each camera's latest frame that is still fresh.
    pub fn take(&mut self, frame: u64) -> DetectionFrame {
        let max_age = self.max_age;
        self.latest.retain(|(t, _)| t.elapsed() <= max_age);
        let mut latest: Vec<DetectionFrame> = self.latest.iter().map(|(_, f)| f.clone()).collect();
        latest.sort_by_key(|f| f.camera_id);
        if self.seen & 0b11 == 0b11 {
            let c0 = latest.iter().find(|f| f.camera_id == 0);
            let c1 = latest.iter().find(|f| f.camera_id == 1);
            let (mut out, _) = self.merger.merge(frame, [c0, c1]);
            for f in latest.iter().filter(|f| f.camera_id > 1) {
                out.balls.extend(f.balls.iter().copied());
                out.robots_home.extend(f.robots_home.iter().copied());
                out.robots_away.extend(f.robots_away.iter().copied());
            }
            out
        } else {
            let mut out = DetectionFrame {
                frame_number: frame,
                ..DetectionFrame::default()
            };
            for f in latest {
                out.t_capture = out.t_capture.max(f.t_capture);
                out.camera_id |= 1u32.checked_shl(f.camera_id).unwrap_or(0);
                out.balls.extend(f.balls);
                out.robots_home.extend(f.robots_home);
                out.robots_away.extend(f.robots_away);
            }
            out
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
    /// Binds the server's socket and addresses the nodes of `cfg.vision.nodes`.
    pub fn new(cfg: &MatchConfig) -> Result<Self, String> {
        let n = &cfg.vision.nodes;
        if n.nodes.len() != 2 {
            return Err("vision.nodes.nodes must name two nodes (left, right)".into());
        }
        if !(n.hysteresis.is_finite() && n.hysteresis >= 0.0) {
            return Err("vision.nodes.hysteresis must be >= 0".into());
        }
        if !(n.overlap.is_finite() && n.overlap > 0.0 && n.overlap < 0.9) {
            return Err("vision.nodes.overlap must be within (0, 0.9)".into());
        }
        let listen = udp::parse_addr("vision.nodes.listen", &n.listen)?;
        let inp = udp::receiver(listen, Ipv4Addr::LOCALHOST, Duration::from_millis(1))
            .map_err(|e| format!("vision server socket {listen}: {e}"))?;
        let out = UdpSocket::bind((Ipv4Addr::UNSPECIFIED, 0))
            .map_err(|e| format!("vision server socket: {e}"))?;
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
            .collect::<Result<Vec<_>, String>>()?;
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

/// What a vision node did.
#[derive(Debug, Clone, Default, Serialize)]
pub struct NodeSummary {
    /// Camera id.
    pub camera: u32,
    /// Frames processed.
    pub frames: u64,
    /// Frames that needed a whole-image scan (start-up, lost objects, server requests).
    pub full_scans: u64,
    /// Full-scan requests from the server.
    pub scan_requests: u64,
    /// Mean pixels classified per frame.
    pub mean_pixels: f64,
    /// Datagrams that did not decode.
    pub bad_packets: u64,
}

/// Settings of one vision node process.
#[derive(Debug, Clone)]
pub struct NodeOptions {
    /// Camera id (0 left, 1 right).
    pub camera: u32,
    /// The node's own address (feed and control arrive here).
    pub listen: SocketAddrV4,
    /// The strategy server's address.
    pub server: SocketAddrV4,
    /// Stop after this many frames (0: run until killed or silent).
    pub frames: u64,
    /// Exit when nothing arrives for this long (s), after the first feed.
    pub quit_after_silence: Option<f64>,
}

/// Runs a vision node: renders its camera's view of each fed world (simulation), finds the
/// objects with the incremental tracking + overlap-band scan, reports what lies in its
/// region to the server.
pub fn run_node(cfg: &MatchConfig, o: &NodeOptions) -> Result<NodeSummary, String> {
    if o.camera > 1 {
        return Err("--camera must be 0 (left half) or 1 (right half)".into());
    }
    let ov = cfg.vision.nodes.overlap;
    if !(ov.is_finite() && ov > 0.0 && ov < 0.9) {
        return Err("vision.nodes.overlap must be within (0, 0.9)".into());
    }
    let field = cfg.field_geometry()?;
    let v = views(&field, cfg.vision.nodes.overlap, cfg.physics.robot.size)[o.camera as usize];
    let mut cam_cfg = cfg.camera.clone();
    cam_cfg.view_centre_x = v.centre_x;
    cam_cfg.view_length = v.length;
    let mut camera =
        crate::vision_tools::camera_at(cfg, cam_cfg, cfg.seed.wrapping_add(o.camera as u64))?;
    let mut vision = crate::vision_tools::camera_vision(cfg)?;
    let model = *camera.model();
    let h = cfg.camera.robot_height;
    let c0 = model.project(Vec2::new(-v.band, 0.0), h)[0]
        .floor()
        .max(0.0) as u32;
    let c1 = model.project(Vec2::new(v.band, 0.0), h)[0].ceil().max(0.0) as u32 + 1;
    vision.set_full_scan_band(Some((c0, c1.min(model.width))));
    let sock = udp::receiver(o.listen, Ipv4Addr::LOCALHOST, Duration::from_millis(50))
        .map_err(|e| format!("node socket {}: {e}", o.listen))?;
    let out =
        UdpSocket::bind((Ipv4Addr::UNSPECIFIED, 0)).map_err(|e| format!("node socket: {e}"))?;
    let mut image = image::RgbImage::new(model.width, model.height);
    let mut buf = vec![0u8; udp::MAX_DATAGRAM];
    let mut sum = NodeSummary {
        camera: o.camera,
        ..NodeSummary::default()
    };
    let mut previous: Option<robosoc_geom::WorldState> = None;
    let mut last = Instant::now();
    let mut started = false;
    let mut pixels = 0u64;
    let predictions: Vec<robosoc_vision::Prediction> = Vec::new();
    loop {
        if o.frames > 0 && sum.frames >= o.frames {
            break;
        }
        let got = udp::recv(&sock, &mut buf).map_err(|e| format!("node socket: {e}"))?;
        let Some((n, _)) = got else {
            if started
                && o.quit_after_silence
                    .is_some_and(|q| last.elapsed().as_secs_f64() > q)
            {
                break;
            }
            continue;
        };
        let world = match node::decode(&buf[..n]) {
            Ok(Msg::Feed(f)) => match node::world(&f) {
                Some(w) => w,
                None => {
                    sum.bad_packets += 1;
                    continue;
                }
            },
            Ok(Msg::Control(c)) => {
                if c.camera_id == o.camera {
                    vision.request_full_scans(c.full_scan_frames.min(600));
                    sum.scan_requests += 1;
                }
                continue;
            }
            Err(_) => {
                sum.bad_packets += 1;
                continue;
            }
        };
        started = true;
        last = Instant::now();
        if previous.as_ref().is_some_and(|p| p.frame >= world.frame) {
            // A new match (or a repeated frame): start tracking afresh.
            previous = None;
        }
        camera.render_into(&world, previous.as_ref(), &mut image);
        let before = vision.full_scans;
        let input = VisionInput {
            frame: world.frame,
            time: world.time,
            image: Some(&image),
            camera: &model,
            truth: &world,
            predictions: &predictions,
        };
        let mut det = vision.process(&input);
        sum.full_scans += vision.full_scans - before;
        pixels += det.pixels_processed;
        det.camera_id = o.camera;
        let inside = |x: f64| x >= v.x_min && x <= v.x_max;
        det.balls.retain(|b| inside(b.x));
        det.robots_home.retain(|r| inside(r.x));
        det.robots_away.retain(|r| inside(r.x));
        let bytes = ssl::encode(Some(ssl::detection_to_ssl(&det)), None);
        let _ = out.send_to(&bytes, o.server);
        sum.frames += 1;
        previous = Some(world);
    }
    sum.mean_pixels = pixels as f64 / sum.frames.max(1) as f64;
    Ok(sum)
}

/// A real node's camera: a video, image, image directory or V4L2 device, with the thresholds
/// and landmark calibration of `robosoc vision calibrate` (as `vision detect` uses them).
#[derive(Debug, Clone)]
pub struct RealSource {
    /// What `capture::open` reads.
    pub path: std::path::PathBuf,
    /// The colour thresholds file.
    pub thresholds: std::path::PathBuf,
    /// Landmarks (pixel ↔ field); without them, the default overhead calibration.
    pub landmarks: Option<std::path::PathBuf>,
    /// Field preset of the default calibration and of the views.
    pub field: String,
    /// Deliver frames at the source's rate (a live camera), not as fast as they decode.
    pub realtime: bool,
}

/// Runs a vision node on a real camera source: each frame is tracked incrementally with the
/// overlap band scanned fully, and what lies in this camera's region goes to the server as
/// an SSL-Vision detection frame with the node's camera id and frame count (so a strategy
/// server on `--vision ssl-vision:ADDR` merges the nodes as it merges SSL-Vision's cameras).
pub fn run_real_node(
    cfg: &MatchConfig,
    o: &NodeOptions,
    src: &RealSource,
) -> Result<NodeSummary, String> {
    if o.camera > 1 {
        return Err("--camera must be 0 (left half) or 1 (right half)".into());
    }
    let ov = cfg.vision.nodes.overlap;
    if !(ov.is_finite() && ov > 0.0 && ov < 0.9) {
        return Err("vision.nodes.overlap must be within (0, 0.9)".into());
    }
    let th = crate::vision_cli::ThresholdsFile::load(&src.thresholds)?;
    let mut source = crate::capture::open(&src.path)?;
    let (w, h) = source.size();
    let fps = source.fps().unwrap_or(60.0);
    let cal = match &src.landmarks {
        Some(p) => crate::vision_cli::load_calibration(p, w, h)?,
        None => crate::vision_cli::default_calibration(w, h, &src.field)?,
    };
    let field = robosoc_geom::FieldPreset::from_name(&src.field)
        .map_err(|e| e.to_string())?
        .geometry();
    let v = views(&field, ov, cfg.physics.robot.size)[o.camera as usize];
    let mut vision = th.vision(true)?;
    {
        use robosoc_vision::Projection;
        let hgt = cfg.camera.robot_height;
        let a = cal.project(Vec2::new(-v.band, 0.0), hgt)[0];
        let b = cal.project(Vec2::new(v.band, 0.0), hgt)[0];
        let (lo, hi) = (
            a.min(b).floor().max(0.0) as u32,
            a.max(b).ceil().max(0.0) as u32 + 1,
        );
        vision.set_full_scan_band(Some((lo.min(w), hi.min(w))));
    }
    let sock = udp::receiver(o.listen, Ipv4Addr::LOCALHOST, Duration::from_millis(1))
        .map_err(|e| format!("node socket {}: {e}", o.listen))?;
    sock.set_nonblocking(true)
        .map_err(|e| format!("node socket: {e}"))?;
    let out = udp::sender(o.server, Ipv4Addr::LOCALHOST)
        .map_err(|e| format!("node output {}: {e}", o.server))?;
    let mut buf = vec![0u8; udp::MAX_DATAGRAM];
    let mut sum = NodeSummary {
        camera: o.camera,
        ..NodeSummary::default()
    };
    let started = Instant::now();
    let mut pixels = 0u64;
    while o.frames == 0 || sum.frames < o.frames {
        // The server's requests, between frames.
        while let Ok(Some((n, _))) = udp::recv(&sock, &mut buf) {
            match node::decode(&buf[..n]) {
                Ok(Msg::Control(c)) if c.camera_id == o.camera => {
                    vision.request_full_scans(c.full_scan_frames.min(600));
                    sum.scan_requests += 1;
                }
                Ok(_) => {}
                Err(_) => sum.bad_packets += 1,
            }
        }
        let Some(img) = source.next_frame()? else {
            break;
        };
        if src.realtime {
            let due = started + Duration::from_secs_f64(sum.frames as f64 / fps);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        let t = sum.frames as f64 / fps;
        let mut det = DetectionFrame {
            frame_number: sum.frames,
            t_capture: t,
            t_sent: t,
            camera_id: o.camera,
            ..DetectionFrame::default()
        };
        let before = vision.full_scans;
        vision.detect(img.as_raw(), w, h, &cal, &[], &mut det);
        sum.full_scans += vision.full_scans - before;
        pixels += vision.pixels_processed;
        let inside = |x: f64| x >= v.x_min && x <= v.x_max;
        det.balls.retain(|b| inside(b.x));
        det.robots_home.retain(|r| inside(r.x));
        det.robots_away.retain(|r| inside(r.x));
        let _ = udp::send(&out, &ssl::encode(Some(ssl::detection_to_ssl(&det)), None));
        sum.frames += 1;
    }
    sum.mean_pixels = pixels as f64 / sum.frames.max(1) as f64;
    Ok(sum)
}

/// Encodes a control message (for tools and tests).
pub fn control_bytes(camera: u32, frames: u32, frame: u64) -> Vec<u8> {
    node::encode(Msg::Control(NodeControl {
        camera_id: camera,
        full_scan_frames: frames,
        frame,
    }))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn robot(id: Option<u32>, x: f64, y: f64) -> DetectionRobot {
        DetectionRobot {
            confidence: 1.0,
            robot_id: id,
            x,
            y,
            orientation: None,
            pixel_x: 0.0,
            pixel_y: 0.0,
            height: 0.075,
        }
    }

    fn frame(n: u64, home: Vec<DetectionRobot>, away: Vec<DetectionRobot>) -> DetectionFrame {
        DetectionFrame {
            frame_number: n,
            robots_home: home,
            robots_away: away,
            ..DetectionFrame::default()
        }
    }

    #[test]
    fn views_overlap_in_a_band_of_fifteen_percent() {
        let f = robosoc_geom::FieldPreset::Vsss3v3.geometry();
        let [l, r] = views(&f, 0.15, 0.075);
        assert!((2.0 * l.band - 0.15 * 1.5).abs() < 1e-12);
        assert_eq!(l.x_max, l.band);
        assert_eq!(r.x_min, -r.band);
        assert!((l.centre_x + r.centre_x).abs() < 1e-12);
        // Each image reaches one robot beyond the band, so an object at its edge is whole.
        assert!(l.centre_x + l.length / 2.0 >= l.band + 0.075 - 1e-12);
    }

    /// An object sitting in the overlap with both cameras' noise never flaps: it changes
    /// camera once when it crosses +h_s, and back once when it crosses −h_s.
    #[test]
    fn hysteresis_stops_responsibility_flapping_in_the_overlap() {
        let mut m = Merger::new(0.03, 3);
        let k = Key::Robot(Side::Home, 1);
        let mut seed = 12345u64;
        let mut noise = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((seed >> 33) as f64 / (1u64 << 31) as f64 - 0.5) * 0.02 // ±1 cm
        };
        let mut n = 0u64;
        let mut step = |m: &mut Merger, x: f64, noise: &mut dyn FnMut() -> f64| {
            n += 1;
            let l = frame(n, vec![robot(Some(1), x + noise(), 0.1)], vec![]);
            let r = frame(n, vec![robot(Some(1), x + noise() + 0.008, 0.1)], vec![]);
            m.merge(n, [Some(&l), Some(&r)]);
        };
        // Starts left of the line, then sits on the centre line for 10 s.
        step(&mut m, -0.05, &mut noise);
        assert_eq!(m.responsible(k), Some(0));
        for _ in 0..600 {
            step(&mut m, 0.0, &mut noise);
        }
        assert_eq!(m.handovers, 0, "no flapping while it sits in the band");
        assert_eq!(m.responsible(k), Some(0));
        for i in 0..60 {
            step(&mut m, 0.001 * i as f64, &mut noise);
        }
        assert_eq!(m.responsible(k), Some(1));
        assert_eq!(m.handovers, 1);
        for _ in 0..600 {
            step(&mut m, 0.0, &mut noise);
        }
        assert_eq!(m.handovers, 1);
        for i in 0..60 {
            step(&mut m, -0.001 * i as f64, &mut noise);
        }
        assert_eq!((m.responsible(k), m.handovers), (Some(0), 2));
    }

    #[test]
    fn one_camera_alone_takes_over_and_both_lost_asks_for_scans() {
        let mut m = Merger::new(0.03, 3);
        let k = Key::Robot(Side::Away, 2);
        let r = frame(1, vec![], vec![robot(Some(2), 0.05, 0.0)]);
        let (out, req) = m.merge(1, [None, Some(&r)]);
        assert_eq!(out.camera_id, 2);
        assert_eq!(m.responsible(k), Some(1));
        assert!(req.is_none());
        // The right node dies: the left camera still sees the robot in the band.
        let l = frame(2, vec![], vec![robot(Some(2), 0.06, 0.0)]);
        let (out, _) = m.merge(2, [Some(&l), None]);
        assert_eq!(out.robots_away.len(), 1);
        assert_eq!((m.responsible(k), out.camera_id), (Some(0), 1));
        // Both lose it: one request, not one per frame.
        let e = frame(3, vec![], vec![]);
        let (_, req) = m.merge(3, [Some(&e), Some(&e)]);
        assert_eq!(req, Some(ScanRequest { frames: 3 }));
        let (_, req) = m.merge(4, [Some(&e), Some(&e)]);
        assert!(req.is_none());
        assert_eq!(m.scan_requests, 1);
        // Another object lost inside the rate-limit window is asked for when it ends.
        let b = frame(5, vec![robot(Some(1), -0.4, 0.0)], vec![]);
        m.merge(5, [Some(&b), None]);
        let (_, req) = m.merge(6, [Some(&e), Some(&e)]);
        assert_eq!(req, Some(ScanRequest { frames: 3 }), "frame 6 = 3 + 3");
        assert_eq!(m.scan_requests, 2);
    }

    /// A false ball candidate in one camera (an orange patch far away) does not pull the
    /// ball's responsibility to that camera.
    #[test]
    fn a_false_ball_in_the_other_camera_is_not_the_ball() {
        let mut m = Merger::new(0.03, 3);
        let ball = |x: f64, conf: f32| DetectionFrame {
            balls: vec![DetectionBall {
                confidence: conf,
                area: 30,
                x,
                y: 0.0,
                z: 0.0,
                pixel_x: 0.0,
                pixel_y: 0.0,
            }],
            ..DetectionFrame::default()
        };
        let (out, _) = m.merge(1, [Some(&ball(-0.12, 0.9)), Some(&ball(0.72, 0.3))]);
        assert_eq!(out.balls[0].x, -0.12);
        for f in 2..20 {
            let x = -0.12 + 0.002 * f as f64;
            let (out, _) = m.merge(f, [Some(&ball(x, 0.9)), Some(&ball(0.72, 0.9))]);
            assert!((out.balls[0].x - x).abs() < 1e-12, "frame {f}");
        }
        assert_eq!(m.responsible(Key::Ball), Some(0));
    }

    #[test]
    fn anonymous_opponents_keep_one_label_across_cameras() {
        let mut m = Merger::new(0.03, 3);
        // Two opponents; one in the band is seen by both cameras 1 cm apart.
        let l = frame(
            1,
            vec![],
            vec![robot(None, -0.5, 0.2), robot(None, 0.01, -0.1)],
        );
        let r = frame(1, vec![], vec![robot(None, 0.02, -0.1)]);
        let (out, _) = m.merge(1, [Some(&l), Some(&r)]);
        assert_eq!(
            out.robots_away.len(),
            2,
            "two reports at one position are one robot"
        );
        let labels = m.labels();
        let band = labels.iter().find(|l| l.2.x > -0.1).unwrap().1;
        // It drives right, out of the left camera's view: same label from the right camera.
        for (i, x) in [0.06, 0.10, 0.14, 0.2].iter().enumerate() {
            let f = i as u64 + 2;
            let l = frame(f, vec![], vec![robot(None, -0.5, 0.2)]);
            let r = frame(f, vec![], vec![robot(None, *x, -0.1)]);
            m.merge(f, [Some(&l), Some(&r)]);
        }
        let now = m.labels();
        let moved = now.iter().find(|l| l.2.x > 0.15).unwrap();
        assert_eq!(moved.1, band);
        assert_eq!(now.len(), 2);
    }
}
