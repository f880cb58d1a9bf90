//! Stall escape: a robot whose wheels drive but which does not move (pressed against a wall,
//! another robot or a ball pinned between them) backs off for a moment instead of pushing until
//! the referee's free ball.
//!
//! The league's simulator stalls robots this way: with FIRASim's friction two robots pushing
//! at a wall ball lock for the 5 s of VSSReferee's stuck-ball rule (`league.md`); our own plant
//! does too (two teammates pushing head-on, issue 18's forensics). The guard is a filter on the
//! wheel speeds the controller chose, for any strategy, used by the league client; it changes
//! nothing while the robot moves as asked. The stbc team also has a behaviour-level version
//! (`plays.unjam_s`, in `robosoc-play`), which knows what holds the robot — a teammate is
//! left at once, an opponent or the ball is pushed longer — and drives away from it.

use robosoc_geom::{Pose, Vec2, WheelSpeeds};
use serde::{Deserialize, Serialize};

/// When a robot counts as stalled and how it backs off.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct StallParams {
    /// Commanded forward speed (mean rim speed, m/s) at or above which not moving is a stall.
    pub min_command: f64,
    /// Distance (m) the robot must cover within `time` to count as moving.
    pub min_travel: f64,
    /// How long (s) a driven robot may stay within `min_travel` before it backs off.
    pub time: f64,
    /// How long (s) the back-off lasts.
    pub escape_time: f64,
    /// Rim speed of the back-off (m/s), opposite to the commanded direction.
    pub escape_speed: f64,
    /// Fraction of `escape_speed` taken off one wheel so the robot backs out on an arc and
    /// does not drive straight back into the same contact.
    pub escape_turn: f64,
}

impl Default for StallParams {
    fn default() -> Self {
        // 0.8 s: a FIRASim robot reaches 90 % of a commanded speed in 27–69 frames (0.4–1.1 s),
        // so a robot still inside 2 cm after 0.8 s of a ≥ 0.2 m/s command is held by a contact;
        // backing off 0.4 s at 0.5 m/s opens about 6 cm, one robot's half width plus the ball.
        Self {
            min_command: 0.2,
            min_travel: 0.02,
            time: 0.8,
            escape_time: 0.4,
            escape_speed: 0.5,
            escape_turn: 0.5,
        }
    }
}

/// One robot's stall watch.
#[derive(Debug, Clone)]
pub struct StallGuard {
    params: StallParams,
    /// Where and when the current driven spell began.
    anchor: Option<(Vec2, f64)>,
    /// The back-off in progress: until when, and its wheel speeds.
    escape: Option<(f64, WheelSpeeds)>,
    escapes: u64,
}

impl StallGuard {
    /// A guard with these thresholds.
    pub fn new(params: StallParams) -> Self {
        Self {
            params,
            anchor: None,
            escape: None,
            escapes: 0,
        }
    }

    /// Back-offs started so far.
    pub fn escapes(&self) -> u64 {
        self.escapes
    }

    /// True while a back-off is being driven.
    pub fn escaping(&self, now: f64) -> bool {
        matches!(self.escape, Some((until, _)) if now < until)
    }

    /// Forgets the watch (after a placement, a stop or a reset: the robot did not stall).
    pub fn reset(&mut self) {
        self.anchor = None;
        self.escape = None;
    }

    /// The wheel speeds to send at time `now` (s) for a robot at `pose` whose controller chose
    /// `cmd`: `cmd` itself unless the robot has been stalled, then the back-off.
    pub fn filter(&mut self, now: f64, pose: Pose, cmd: WheelSpeeds) -> WheelSpeeds {
        if let Some((until, w)) = self.escape {
            if now < until {
                return w;
            }
            self.escape = None;
            self.anchor = None;
        }
        let p = &self.params;
        let forward = 0.5 * (cmd.left + cmd.right);
        if !forward.is_finite() || forward.abs() < p.min_command {
            self.anchor = None;
            return cmd;
        }
        let here = pose.position();
        let (at, since) = *self.anchor.get_or_insert((here, now));
        if here.distance(at) > p.min_travel {
            self.anchor = Some((here, now));
            return cmd;
        }
        if now - since < p.time {
            return cmd;
        }
        // Back off opposite to the push, turning away on the side the controller was steering.
        let back = -forward.signum() * p.escape_speed;
        let slow = back * (1.0 - p.escape_turn);
        let w = if cmd.right >= cmd.left {
            WheelSpeeds::new(back, slow)
        } else {
            WheelSpeeds::new(slow, back)
        };
        self.escape = Some((now + p.escape_time, w));
        self.anchor = None;
        self.escapes += 1;
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DT: f64 = 1.0 / 62.5;

    #[test]
    fn a_robot_that_moves_as_asked_is_left_alone() {
        let mut g = StallGuard::new(StallParams::default());
        let cmd = WheelSpeeds::new(0.5, 0.5);
        for k in 0..500 {
            let t = k as f64 * DT;
            let pose = Pose::new(-0.5 + 0.5 * t, 0.0, 0.0);
            assert_eq!(g.filter(t, pose, cmd), cmd);
        }
        assert_eq!(g.escapes(), 0);
    }

    #[test]
    fn a_parked_robot_is_not_a_stall() {
        let mut g = StallGuard::new(StallParams::default());
        let cmd = WheelSpeeds::new(0.05, -0.05);
        for k in 0..500 {
            let t = k as f64 * DT;
            assert_eq!(g.filter(t, Pose::new(0.1, 0.2, 0.0), cmd), cmd);
        }
        assert_eq!(g.escapes(), 0);
    }

    #[test]
    fn a_pushing_robot_that_does_not_move_backs_off_after_the_stall_time_then_resumes() {
        let p = StallParams::default();
        let mut g = StallGuard::new(p);
        let cmd = WheelSpeeds::new(0.8, 1.2);
        let pose = Pose::new(-0.46, -0.54, -1.2);
        let mut first = None;
        let mut k = 0;
        while first.is_none() && k < 200 {
            let t = k as f64 * DT;
            let w = g.filter(t, pose, cmd);
            if w != cmd {
                first = Some((t, w));
            }
            k += 1;
        }
        let (t0, w) = first.expect("the stalled robot backs off");
        assert!((t0 - p.time).abs() <= DT + 1e-9, "backs off after {t0} s");
        // Backwards, arcing to the side the controller steered (right wheel faster: left turn).
        assert!(w.left < 0.0 && w.right < 0.0);
        assert!((w.left + p.escape_speed).abs() < 1e-12);
        assert!((w.right + p.escape_speed * (1.0 - p.escape_turn)).abs() < 1e-12);
        // The back-off holds for escape_time, then the controller's command passes again.
        let mut t = t0;
        while t < t0 + p.escape_time - 1e-9 {
            assert_eq!(g.filter(t, pose, cmd), w);
            t += DT;
        }
        assert_eq!(g.filter(t0 + p.escape_time + DT, pose, cmd), cmd);
        assert_eq!(g.escapes(), 1);
    }

    #[test]
    fn reversing_into_a_wall_escapes_forwards() {
        let mut g = StallGuard::new(StallParams::default());
        let cmd = WheelSpeeds::new(-0.6, -0.6);
        let mut last = cmd;
        for k in 0..60 {
            last = g.filter(k as f64 * DT, Pose::new(0.7, 0.0, 0.0), cmd);
        }
        assert!(last.left > 0.0 && last.right > 0.0);
    }

    #[test]
    fn creeping_motion_restarts_the_watch() {
        let mut g = StallGuard::new(StallParams::default());
        let cmd = WheelSpeeds::new(0.5, 0.5);
        // 3 cm/s: slow, but more than 2 cm in every 0.8 s.
        for k in 0..600 {
            let t = k as f64 * DT;
            assert_eq!(g.filter(t, Pose::new(0.03 * t, 0.0, 0.0), cmd), cmd);
        }
    }
}
