//! [`GhTracker`]: the thesis's filters wrapped in what a match needs — start on the first
//! detection, coast on the prediction through missing frames, re-acquire, reject jumps no robot
//! or ball can make, report each track's health, and keep identities of robots whose id patch
//! is not seen (opponents) consistent from frame to frame.

use crate::filter::{AngleFilter, FilterParams, GhkFilter};
use crate::{Error, TrackHealth, TrackedBall, TrackedRobot, TrackedWorld, Tracker};
use robosoc_geom::{Pose, RobotId, Side, Vec2, FRAME_DT};
use robosoc_types::DetectionFrame;
use serde::{Deserialize, Serialize};

/// Settings of the g-h tracker.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackConfig {
    /// Ball position filter. Default g = 0.8, h = 0.2: the thesis's choice for moving objects
    /// and interception (§9.8, Tables 5.5–5.8, Figs 5.38–5.42).
    pub ball: FilterParams,
    /// Position filter of the home (own) robots; default g = 0.8, h = 0.2 (moving robots).
    pub own: FilterParams,
    /// Position filter of the away robots (opponents); default g = 0.8, h = 0.2.
    pub opponents: FilterParams,
    /// Heading filter of every robot (k unused); default g = 0.8, h = 0.2 (moving robots; the
    /// thesis's g = 0.6, h = 0.5 is the optimum for a robot standing still, Table 5.4).
    pub heading: FilterParams,
    /// Frames a track coasts on its prediction without a detection before it is lost.
    pub coast_frames: u32,
    /// Detections before a new track is reported as tracking rather than tentative.
    pub confirm_frames: u32,
    /// Fastest a robot can move (m/s): the outlier gate.
    pub max_robot_speed: f64,
    /// Fastest the ball can move (m/s): the outlier gate.
    pub max_ball_speed: f64,
    /// Measurement noise allowed on top of the physical limit (m).
    pub gate_margin: f64,
    /// Consecutive out-of-gate detections after which the track restarts at the new place (the
    /// object really is there: it was moved by hand or the earlier track was wrong).
    pub reacquire_after: u32,
    /// Time between frames (s): the thesis's camera gives 1/60 s; FIRASim steps 16 ms, and a
    /// filter that assumed 1/60 s there reported every speed 4 % low.
    pub frame_dt: f64,
}

impl Default for TrackConfig {
    fn default() -> Self {
        TrackConfig {
            ball: FilterParams::gh(0.8, 0.2),
            own: FilterParams::gh(0.8, 0.2),
            opponents: FilterParams::gh(0.8, 0.2),
            heading: FilterParams::gh(0.8, 0.2),
            coast_frames: 15,
            confirm_frames: 3,
            max_robot_speed: 3.0,
            max_ball_speed: 8.0,
            gate_margin: 0.03,
            reacquire_after: 4,
            frame_dt: FRAME_DT,
        }
    }
}

impl TrackConfig {
    /// Checks every gain and limit.
    pub fn validate(&self) -> Result<(), Error> {
        self.ball.validate("tracking.ball")?;
        self.own.validate("tracking.own")?;
        self.opponents.validate("tracking.opponents")?;
        FilterParams::gh(self.heading.g, self.heading.h).validate("tracking.heading")?;
        for (name, v) in [
            ("max_robot_speed", self.max_robot_speed),
            ("max_ball_speed", self.max_ball_speed),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidParameter {
                    name: format!("tracking.{name}"),
                    reason: format!("must be positive, got {v}"),
                });
            }
        }
        if !(self.gate_margin.is_finite() && self.gate_margin >= 0.0) {
            return Err(Error::InvalidParameter {
                name: "tracking.gate_margin".into(),
                reason: format!("must be >= 0, got {}", self.gate_margin),
            });
        }
        if self.reacquire_after == 0 {
            return Err(Error::InvalidParameter {
                name: "tracking.reacquire_after".into(),
                reason: "must be at least 1".into(),
            });
        }
        if !(self.frame_dt.is_finite() && self.frame_dt > 0.0 && self.frame_dt <= 1.0) {
            return Err(Error::InvalidParameter {
                name: "tracking.frame_dt".into(),
                reason: format!("must be in (0, 1] s, got {}", self.frame_dt),
            });
        }
        Ok(())
    }
}

#[derive(Debug, Clone)]
struct Track {
    pos: GhkFilter<Vec2>,
    last_frame: u64,
    /// Frame of the latest accepted detection.
    seen_frame: u64,
    seen_pos: Vec2,
    hits: u32,
    rejected: u32,
    missing: u32,
    lost: bool,
}

impl Track {
    fn new(p: FilterParams, at: Vec2, frame: u64, dt: f64) -> Self {
        let mut pos = GhkFilter::new(p, dt);
        pos.update(at);
        Track {
            pos,
            last_frame: frame,
            seen_frame: frame,
            seen_pos: at,
            hits: 1,
            rejected: 0,
            missing: 0,
            lost: false,
        }
    }

    /// Coasts through frames skipped since the last one processed, up to `frame − 1`.
    fn catch_up(&mut self, frame: u64, coast_frames: u32) {
        let steps = frame.saturating_sub(self.last_frame).max(1);
        for _ in 1..steps {
            self.no_detection(coast_frames);
        }
        self.last_frame = frame.max(self.last_frame);
    }

    fn no_detection(&mut self, coast_frames: u32) {
        self.missing += 1;
        if self.missing > coast_frames {
            self.lost = true;
        }
        if !self.lost {
            self.pos.coast();
        }
    }

    /// Largest believable distance from the last accepted detection at `frame`.
    fn gate(&self, frame: u64, max_speed: f64, margin: f64) -> f64 {
        let frames = frame.saturating_sub(self.seen_frame).max(1) as f64;
        margin + max_speed * self.pos.dt() * frames
    }

    fn accept(&mut self, at: Vec2, frame: u64, p: FilterParams) {
        if self.lost {
            *self = Track::new(p, at, frame, self.pos.dt());
            return;
        }
        self.pos.update(at);
        self.seen_frame = frame;
        self.seen_pos = at;
        self.hits += 1;
        self.rejected = 0;
        self.missing = 0;
    }

    fn health(&self, confirm: u32) -> TrackHealth {
        if self.lost {
            TrackHealth::Lost
        } else if self.missing > 0 {
            TrackHealth::Coasting
        } else if self.hits < confirm {
            TrackHealth::Tentative
        } else {
            TrackHealth::Tracking
        }
    }

    fn velocity(&self) -> Vec2 {
        if self.lost {
            Vec2::ZERO
        } else {
            self.pos.velocity()
        }
    }
}

#[derive(Debug, Clone)]
struct RobotTrack {
    id: RobotId,
    track: Track,
    heading: AngleFilter,
    updated: bool,
}

/// The g-h (or g-h-k, with k > 0) tracker: one filter per coordinate pair and one angle filter
/// per robot, per-class gains from [`TrackConfig`].
#[derive(Debug, Clone)]
pub struct GhTracker {
    cfg: TrackConfig,
    robots: Vec<RobotTrack>,
    ball: Option<Track>,
}

impl GhTracker {
    /// A tracker with no history.
    pub fn new(cfg: TrackConfig) -> Self {
        GhTracker {
            cfg,
            robots: Vec::new(),
            ball: None,
        }
    }

    /// Its settings.
    pub fn config(&self) -> &TrackConfig {
        &self.cfg
    }

    fn params(&self, side: Side) -> FilterParams {
        match side {
            Side::Home => self.cfg.own,
            Side::Away => self.cfg.opponents,
        }
    }

    fn new_robot(&mut self, id: RobotId, at: Vec2, theta: Option<f64>, frame: u64) -> usize {
        let h = self.cfg.heading;
        let mut heading = AngleFilter::new(h.g, h.h, self.cfg.frame_dt);
        if let Some(t) = theta {
            heading.update(t);
        }
        self.robots.push(RobotTrack {
            id,
            track: Track::new(self.params(id.side), at, frame, self.cfg.frame_dt),
            heading,
            updated: true,
        });
        self.robots.len() - 1
    }

    /// Feeds detection `at` to robot track `k` (gate already passed or track lost).
    fn update_robot(&mut self, k: usize, at: Vec2, theta: Option<f64>, frame: u64) {
        let p = self.params(self.robots[k].id.side);
        let h = self.cfg.heading;
        let r = &mut self.robots[k];
        let was_lost = r.track.lost;
        r.track.accept(at, frame, p);
        if was_lost {
            r.heading = AngleFilter::new(h.g, h.h, self.cfg.frame_dt);
        }
        match theta {
            Some(t) => {
                r.heading.update(t);
            }
            None if !was_lost => r.heading.coast(),
            None => {}
        }
        r.updated = true;
    }

    fn robot_detections(&mut self, det: &DetectionFrame, side: Side) {
        let frame = det.frame_number;
        let margin = self.cfg.gate_margin;
        let vmax = self.cfg.max_robot_speed;
        let mut anonymous: Vec<(Vec2, Option<f64>)> = Vec::new();
        // Robots that carry an id go to their own track (the nearest of several claims).
        let mut claims: Vec<(u8, Vec2, Option<f64>)> = Vec::new();
        for d in det.robots(side) {
            let at = Vec2::new(d.x, d.y);
            match d.robot_id {
                Some(n) if n < 256 => claims.push((n as u8, at, d.orientation)),
                _ => anonymous.push((at, d.orientation)),
            }
        }
        claims.sort_by_key(|c| c.0);
        let mut i = 0;
        while i < claims.len() {
            let n = claims[i].0;
            let mut j = i;
            while j < claims.len() && claims[j].0 == n {
                j += 1;
            }
            let id = RobotId::new(side, n);
            match self.robots.iter().position(|r| r.id == id) {
                None => {
                    let (_, at, th) = claims[i];
                    self.new_robot(id, at, th, frame);
                }
                Some(k) => {
                    let pred = self.robots[k].track.pos.value();
                    let best = claims[i..j]
                        .iter()
                        .min_by(|a, b| (a.1 - pred).norm().total_cmp(&(b.1 - pred).norm()))
                        .copied()
                        .unwrap_or(claims[i]);
                    let t = &self.robots[k].track;
                    let inside =
                        t.lost || (best.1 - t.seen_pos).norm() <= t.gate(frame, vmax, margin);
                    if inside {
                        self.update_robot(k, best.1, best.2, frame);
                    } else {
                        let reacq = self.cfg.reacquire_after;
                        let t = &mut self.robots[k].track;
                        t.rejected += 1;
                        if t.rejected >= reacq {
                            t.lost = true;
                            self.update_robot(k, best.1, best.2, frame);
                        }
                    }
                }
            }
            i = j;
        }
        // Detections without an id (opponents without id patches, or an id patch not seen):
        // greedy nearest-neighbour association to this side's tracks not updated this frame,
        // inside the gate; then to lost tracks; then a new track with the lowest free number.
        if anonymous.is_empty() {
            return;
        }
        let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
        for (a, (at, _)) in anonymous.iter().enumerate() {
            for (k, r) in self.robots.iter().enumerate() {
                if r.id.side != side || r.updated || r.track.lost {
                    continue;
                }
                let d = (*at - r.track.seen_pos).norm();
                if d <= r.track.gate(frame, vmax, margin) {
                    pairs.push(((*at - r.track.pos.value()).norm(), a, k));
                }
            }
        }
        pairs.sort_by(|x, y| x.0.total_cmp(&y.0));
        let mut used = vec![false; anonymous.len()];
        for (_, a, k) in pairs {
            if used[a] || self.robots[k].updated {
                continue;
            }
            used[a] = true;
            let (at, th) = anonymous[a];
            self.update_robot(k, at, th, frame);
        }
        for a in 0..anonymous.len() {
            if used[a] {
                continue;
            }
            let (at, th) = anonymous[a];
            let lost = self
                .robots
                .iter()
                .enumerate()
                .filter(|(_, r)| r.id.side == side && r.track.lost && !r.updated)
                .min_by(|x, y| {
                    (at - x.1.track.seen_pos)
                        .norm()
                        .total_cmp(&(at - y.1.track.seen_pos).norm())
                })
                .map(|(k, _)| k);
            match lost {
                Some(k) => self.update_robot(k, at, th, frame),
                None => {
                    let free = (0..=u8::MAX)
                        .find(|n| !self.robots.iter().any(|r| r.id == RobotId::new(side, *n)));
                    if let Some(n) = free {
                        self.new_robot(RobotId::new(side, n), at, th, frame);
                    }
                }
            }
        }
    }

    fn ball_detections(&mut self, det: &DetectionFrame) {
        let frame = det.frame_number;
        let p = self.cfg.ball;
        let Some(first) = det.balls.first() else {
            if let Some(t) = &mut self.ball {
                t.no_detection(self.cfg.coast_frames);
            }
            return;
        };
        let best = Vec2::new(first.x, first.y);
        let Some(t) = &mut self.ball else {
            self.ball = Some(Track::new(p, best, frame, self.cfg.frame_dt));
            return;
        };
        if t.lost {
            t.accept(best, frame, p);
            return;
        }
        let gate = t.gate(frame, self.cfg.max_ball_speed, self.cfg.gate_margin);
        let pred = t.pos.value();
        let near = det
            .balls
            .iter()
            .map(|b| Vec2::new(b.x, b.y))
            .filter(|b| (*b - t.seen_pos).norm() <= gate)
            .min_by(|a, b| (*a - pred).norm().total_cmp(&(*b - pred).norm()));
        match near {
            Some(b) => t.accept(b, frame, p),
            None => {
                t.rejected += 1;
                if t.rejected >= self.cfg.reacquire_after {
                    t.lost = true;
                    t.accept(best, frame, p);
                } else {
                    t.no_detection(self.cfg.coast_frames);
                }
            }
        }
    }
}

impl Tracker for GhTracker {
    fn name(&self) -> &str {
        "gh"
    }

    fn update(&mut self, det: &DetectionFrame) -> TrackedWorld {
        let frame = det.frame_number;
        let coast = self.cfg.coast_frames;
        for r in &mut self.robots {
            let skipped = frame.saturating_sub(r.track.last_frame).max(1) - 1;
            for _ in 0..skipped {
                if !r.track.lost {
                    r.heading.coast();
                }
                r.track.no_detection(coast);
            }
            r.track.last_frame = frame.max(r.track.last_frame);
            r.updated = false;
        }
        if let Some(b) = &mut self.ball {
            b.catch_up(frame, coast);
        }
        self.robot_detections(det, Side::Home);
        self.robot_detections(det, Side::Away);
        for r in &mut self.robots {
            if !r.updated {
                let was_lost = r.track.lost;
                r.track.no_detection(coast);
                if !was_lost && !r.track.lost {
                    r.heading.coast();
                }
            }
        }
        self.ball_detections(det);
        self.robots.sort_by_key(|r| r.id);
        let confirm = self.cfg.confirm_frames;
        TrackedWorld {
            frame,
            time: det.t_capture,
            robots: self
                .robots
                .iter()
                .map(|r| {
                    let p = r.track.pos.value();
                    TrackedRobot {
                        id: r.id,
                        pose: Pose::new(p.x, p.y, r.heading.value()),
                        vel: r.track.velocity(),
                        omega: if r.track.lost {
                            0.0
                        } else {
                            r.heading.velocity()
                        },
                        visible: r.updated,
                        missing_frames: r.track.missing,
                        health: r.track.health(confirm),
                    }
                })
                .collect(),
            ball: self.ball.as_ref().map(|t| TrackedBall {
                pos: t.pos.value(),
                vel: t.velocity(),
                visible: t.missing == 0,
                missing_frames: t.missing,
                health: t.health(confirm),
            }),
        }
    }

    fn reset(&mut self) {
        self.robots.clear();
        self.ball = None;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robosoc_types::{DetectionBall, DetectionRobot};

    fn robot(id: Option<u32>, x: f64, y: f64, theta: Option<f64>) -> DetectionRobot {
        DetectionRobot {
            confidence: 1.0,
            robot_id: id,
            x,
            y,
            orientation: theta,
            pixel_x: 0.0,
            pixel_y: 0.0,
            height: 0.075,
        }
    }

    fn ball(x: f64, y: f64) -> DetectionBall {
        DetectionBall {
            confidence: 1.0,
            area: 10,
            x,
            y,
            z: 0.02,
            pixel_x: 0.0,
            pixel_y: 0.0,
        }
    }

    fn frame(n: u64, balls: Vec<DetectionBall>, away: Vec<DetectionRobot>) -> DetectionFrame {
        DetectionFrame {
            frame_number: n,
            t_capture: n as f64 * FRAME_DT,
            balls,
            robots_away: away,
            ..Default::default()
        }
    }

    /// FIRASim's frames are 16 ms apart: with `frame_dt` set so, a ball at 1 m/s reads 1 m/s
    /// (the 1/60 s default read it as 0.96 m/s), and so do robots.
    #[test]
    fn frame_dt_sets_the_time_base_of_every_velocity() {
        let v = 1.0;
        let run = |dt: f64| {
            let mut t = GhTracker::new(TrackConfig {
                frame_dt: dt,
                ..TrackConfig::default()
            });
            let mut w = TrackedWorld::default();
            for n in 0..120u64 {
                let x = -0.5 + v * n as f64 * 0.016;
                w = t.update(&frame(
                    n,
                    vec![ball(x, 0.1)],
                    vec![robot(Some(1), x, -0.2, Some(0.0))],
                ));
            }
            let r = w.robots.iter().find(|r| r.id.number == 1).unwrap().vel.x;
            (w.ball.unwrap().vel.x, r)
        };
        let (b, r) = run(0.016);
        assert!((b - 1.0).abs() < 1e-6 && (r - 1.0).abs() < 1e-6, "{b} {r}");
        let (b, _) = run(FRAME_DT);
        assert!((b - 0.96).abs() < 1e-6, "{b}");
        let bad = TrackConfig {
            frame_dt: 0.0,
            ..TrackConfig::default()
        };
        assert!(bad.validate().is_err());
    }

    #[test]
    fn converges_on_constant_velocity_and_coasts() {
        let mut t = GhTracker::new(TrackConfig::default());
        let v = 0.6;
        let mut w = TrackedWorld::default();
        for n in 0..120u64 {
            w = t.update(&frame(n, vec![ball(v * n as f64 * FRAME_DT, 0.1)], vec![]));
        }
        let b = w.ball.unwrap();
        assert!((b.vel.x - v).abs() < 1e-6, "{}", b.vel.x);
        assert_eq!(b.health, TrackHealth::Tracking);
        // Three frames without a detection: the estimate moves on at the same speed.
        for n in 120..123u64 {
            w = t.update(&frame(n, vec![], vec![]));
        }
        let b = w.ball.unwrap();
        assert_eq!(
            (b.health, b.missing_frames, b.visible),
            (TrackHealth::Coasting, 3, false)
        );
        assert!((b.pos.x - v * 122.0 * FRAME_DT).abs() < 1e-6);
        // Past the coasting limit it is lost and stops; the next detection restarts it there.
        for n in 123..140u64 {
            w = t.update(&frame(n, vec![], vec![]));
        }
        let b = w.ball.unwrap();
        assert_eq!(b.health, TrackHealth::Lost);
        assert_eq!(b.vel, Vec2::ZERO);
        let w = t.update(&frame(140, vec![ball(-0.3, -0.2)], vec![]));
        let b = w.ball.unwrap();
        assert_eq!(
            (b.pos, b.health),
            (Vec2::new(-0.3, -0.2), TrackHealth::Tentative)
        );
    }

    #[test]
    fn outlier_gate_and_reacquisition() {
        let mut t = GhTracker::new(TrackConfig::default());
        for n in 0..10u64 {
            t.update(&frame(n, vec![ball(0.0, 0.0)], vec![]));
        }
        // A false ball 0.5 m away for one frame (no ball moves 30 m/s): rejected, the track
        // coasts and a second, true ball nearby is preferred when both are seen.
        let w = t.update(&frame(10, vec![ball(0.5, 0.0)], vec![]));
        assert_eq!(w.ball.unwrap().pos, Vec2::ZERO);
        assert_eq!(w.ball.unwrap().health, TrackHealth::Coasting);
        let w = t.update(&frame(11, vec![ball(0.5, 0.0), ball(0.001, 0.0)], vec![]));
        assert!(w.ball.unwrap().pos.x < 0.002);
        // The ball really was moved: after `reacquire_after` consistent detections the track
        // restarts where it is.
        let mut w = w;
        for n in 12..16u64 {
            w = t.update(&frame(n, vec![ball(0.5, 0.3)], vec![]));
        }
        assert_eq!(w.ball.unwrap().pos, Vec2::new(0.5, 0.3));
    }

    #[test]
    fn anonymous_opponents_keep_their_labels() {
        let mut t = GhTracker::new(TrackConfig::default());
        // Two opponents without id patches, crossing paths in y while moving in x; the order
        // the vision lists them in swaps every frame.
        let pos = |n: u64, k: usize| {
            let s = n as f64 * FRAME_DT;
            if k == 0 {
                Vec2::new(-0.3 + 0.5 * s, 0.1 - 0.2 * s)
            } else {
                Vec2::new(0.3 - 0.5 * s, -0.1 + 0.2 * s)
            }
        };
        let mut w = TrackedWorld::default();
        for n in 0..90u64 {
            let mut list = vec![
                robot(None, pos(n, 0).x, pos(n, 0).y, None),
                robot(None, pos(n, 1).x, pos(n, 1).y, None),
            ];
            if n % 2 == 1 {
                list.reverse();
            }
            w = t.update(&frame(n, vec![], list));
            assert_eq!(w.robots.len(), 2);
        }
        let r0 = w.robot(RobotId::new(Side::Away, 0)).unwrap();
        let r1 = w.robot(RobotId::new(Side::Away, 1)).unwrap();
        assert!((r0.pose.position() - pos(89, 0)).norm() < 1e-3);
        assert!((r1.pose.position() - pos(89, 1)).norm() < 1e-3);
        assert!((r0.vel - Vec2::new(0.5, -0.2)).norm() < 1e-3);
    }

    #[test]
    fn heading_filtered_across_pi_and_dropped_frames_coast() {
        let mut t = GhTracker::new(TrackConfig::default());
        let omega = 2.0;
        let mut w = TrackedWorld::default();
        // Frames 0..100 with every third frame dropped by the capture: the filter coasts over
        // the gaps using the frame numbers.
        for n in (0..100u64).filter(|n| n % 3 != 2) {
            let th = robosoc_geom::normalize_angle(3.0 + omega * n as f64 * FRAME_DT);
            w = t.update(&frame(n, vec![], vec![robot(Some(1), 0.2, 0.0, Some(th))]));
        }
        let r = w.robots[0];
        let expect = robosoc_geom::normalize_angle(3.0 + omega * 99.0 * FRAME_DT);
        assert!(
            robosoc_geom::angle_diff(r.pose.theta, expect).abs() < 1e-3,
            "{} {expect} {}",
            r.pose.theta,
            r.omega
        );
        assert!((r.omega - omega).abs() < 1e-3, "{}", r.omega);
        assert_eq!(r.id, RobotId::new(Side::Away, 1));
    }

    #[test]
    fn validates_settings() {
        assert!(TrackConfig::default().validate().is_ok());
        let bad = TrackConfig {
            ball: FilterParams::gh(0.0, 0.2),
            ..Default::default()
        };
        assert!(bad
            .validate()
            .unwrap_err()
            .to_string()
            .contains("tracking.ball"));
    }
}
