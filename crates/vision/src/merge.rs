//! Merging two cameras' detections [thesis §3.8, Figs 3.28–3.31; spec `vision.md` §10].
//!
//! Two cameras each see one half of the field plus the overlap band EFJI around the centre
//! line. The [`Merger`] makes one view of them:
//!
//! 1. each object is the responsibility of one camera, handed over by its signed distance from
//!    the centre line with a hysteresis half-band `h_s` larger than the noise (left → right
//!    when x > +h_s, right → left when x < −h_s);
//! 2. when both cameras lose an object, it asks for full-image scans ([`ScanRequest`]);
//! 3. opponents without an id patch are labelled O1, O2, … consistently across the cameras; two
//!    reports at one position are one robot.
//!
//! [`CameraMerge`] applies it to cameras that deliver on their own clocks (real vision nodes,
//! SSL-Vision's cameras).

use robosoc_geom::{FieldGeometry, Side, Vec2};
use robosoc_types::{DetectionBall, DetectionFrame, DetectionRobot};
use std::collections::BTreeMap;
use std::time::{Duration, Instant};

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
