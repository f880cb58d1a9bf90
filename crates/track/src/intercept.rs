//! Interception [§5.1, §5.4, spec §3 and §7.2]: where a ball and a robot meet, where a robot with
//! a top speed can first reach the ball's path, where the ball crosses a line, and the
//! goalkeeper's target [eq 5.15, Fig 5.2].
//!
//! All in SI units and one frame of reference (the caller's: world or team frame). A goalkeeper
//! defends the goal at −x of that frame, so a ball approaching it has vx < 0.

use crate::predict::BallModel;
use robosoc_geom::{Vec2, FRAME_DT};
use serde::{Deserialize, Serialize};

/// A point moving with constant acceleration: position, velocity, acceleration (SI).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Kinematics {
    /// Position (m).
    pub p: Vec2,
    /// Velocity (m/s).
    pub v: Vec2,
    /// Acceleration (m/s²).
    pub a: Vec2,
}

impl Kinematics {
    /// Constant velocity.
    pub fn new(p: Vec2, v: Vec2) -> Self {
        Kinematics {
            p,
            v,
            a: Vec2::ZERO,
        }
    }

    /// Position at `t` s [eqs 5.12, 5.13, 5.22].
    pub fn at(&self, t: f64) -> Vec2 {
        self.p + self.v * t + self.a * (0.5 * t * t)
    }
}

/// The result of solving the ball and robot motion equations together.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Meeting {
    /// They meet `t` seconds from now at `point`.
    Ahead {
        /// Time to the meeting (s, > 0).
        t: f64,
        /// Where (m).
        point: Vec2,
    },
    /// The only solutions lie in the past: the paths have already crossed.
    Past {
        /// The latest past solution (s, ≤ 0).
        t: f64,
    },
    /// No common solution: the paths do not converge (the robot would miss).
    Never,
}

/// Real roots of c0 + c1·t + c2·t² = 0; `None` when every t is a root.
fn roots(c0: f64, c1: f64, c2: f64) -> Option<Vec<f64>> {
    const EPS: f64 = 1e-12;
    if c2.abs() < EPS {
        if c1.abs() < EPS {
            return if c0.abs() < EPS { None } else { Some(vec![]) };
        }
        return Some(vec![-c0 / c1]);
    }
    let disc = c1 * c1 - 4.0 * c2 * c0;
    if disc < 0.0 {
        return Some(vec![]);
    }
    // The numerically stable form: no cancellation between c1 and the root.
    let sign = if c1 >= 0.0 { 1.0 } else { -1.0 };
    let q = -0.5 * (c1 + sign * disc.sqrt());
    let mut r = vec![q / c2];
    if q != 0.0 {
        r.push(c0 / q);
    }
    Some(r)
}

/// The simultaneous solution of the ball's and the robot's motion equations (eq 5.12 with eq
/// 5.13 or 5.22, spec §7.2 a): each coordinate gives candidate times; a candidate at which the
/// two are within `tol` metres of each other in both coordinates is a meeting. The earliest
/// future meeting is returned; past-only solutions are reported as such.
pub fn collision(ball: Kinematics, robot: Kinematics, tol: f64) -> Meeting {
    let d = robot.p - ball.p;
    let dv = robot.v - ball.v;
    let da = robot.a - ball.a;
    let mut cands = Vec::new();
    let mut any_axis = false;
    for (c0, c1, c2) in [(d.x, dv.x, 0.5 * da.x), (d.y, dv.y, 0.5 * da.y)] {
        match roots(c0, c1, c2) {
            Some(r) => cands.extend(r),
            None => any_axis = true,
        }
    }
    if cands.is_empty() && any_axis {
        // Both coordinates always agree: they are together now.
        return Meeting::Ahead {
            t: 0.0,
            point: ball.p,
        };
    }
    let meets = |t: f64| {
        let gap = robot.at(t) - ball.at(t);
        gap.x.abs() <= tol && gap.y.abs() <= tol
    };
    let mut ahead: Option<f64> = None;
    let mut past: Option<f64> = None;
    for t in cands.into_iter().filter(|t| t.is_finite() && meets(*t)) {
        if t >= 0.0 {
            ahead = Some(ahead.map_or(t, |a| a.min(t)));
        } else {
            past = Some(past.map_or(t, |p| p.max(t)));
        }
    }
    match (ahead, past) {
        (Some(t), _) => Meeting::Ahead {
            t,
            point: ball.at(t),
        },
        (None, Some(t)) => Meeting::Past { t },
        (None, None) => Meeting::Never,
    }
}

/// Where and when a robot first reaches the ball.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Intercept {
    /// Time from now (s).
    pub t: f64,
    /// Meeting point (m).
    pub point: Vec2,
    /// Direction the robot drives in (rad).
    pub heading: f64,
}

/// The earliest point of a constant-velocity ball's path that a robot at `robot`, free to head
/// anywhere at up to `speed` m/s, can reach in time (spec §7.2 b): the smallest t > 0 with
/// |b0 + vb·t − r0| = s·t. `None` when the ball outruns the robot.
pub fn intercept(ball: Vec2, ball_vel: Vec2, robot: Vec2, speed: f64) -> Option<Intercept> {
    let d = ball - robot;
    let a = ball_vel.dot(ball_vel) - speed * speed;
    let b = 2.0 * d.dot(ball_vel);
    let c = d.dot(d);
    if c == 0.0 {
        return Some(Intercept {
            t: 0.0,
            point: ball,
            heading: 0.0,
        });
    }
    let t = roots(c, b, a)?
        .into_iter()
        .filter(|t| t.is_finite() && *t > 0.0)
        .fold(None, |m: Option<f64>, t| Some(m.map_or(t, |m| m.min(t))))?;
    let point = ball + ball_vel * t;
    let to = point - robot;
    Some(Intercept {
        t,
        point,
        heading: to.y.atan2(to.x),
    })
}

/// [`intercept`] for any ball model (a rolling ball that slows and stops included): the first
/// time the robot's reachable disc s·t covers the ball's predicted position, searched in steps
/// of one frame up to `horizon` seconds and refined by bisection.
pub fn intercept_with(
    model: BallModel,
    ball: Vec2,
    ball_vel: Vec2,
    robot: Vec2,
    speed: f64,
    horizon: f64,
) -> Option<Intercept> {
    if let BallModel::ConstantVelocity = model {
        return intercept(ball, ball_vel, robot, speed).filter(|i| i.t <= horizon);
    }
    let gap = |t: f64| (model.position_at(ball, ball_vel, t) - robot).norm() - speed * t;
    if gap(0.0) <= 0.0 {
        return Some(Intercept {
            t: 0.0,
            point: ball,
            heading: 0.0,
        });
    }
    let step = FRAME_DT;
    let mut lo = 0.0;
    let mut hi = step;
    while gap(hi) > 0.0 {
        lo = hi;
        hi += step;
        if hi > horizon {
            return None;
        }
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if gap(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let point = model.position_at(ball, ball_vel, hi);
    let to = point - robot;
    Some(Intercept {
        t: hi,
        point,
        heading: to.y.atan2(to.x),
    })
}

/// Where and when the ball (constant velocity) crosses the vertical line x = `x_line` moving
/// towards it; `None` when it moves away or parallel to it (spec §3.2 parametric form:
/// t = (x_line − xb)/vx, y = yb + vy·t).
pub fn line_crossing(ball: Vec2, vel: Vec2, x_line: f64) -> Option<(f64, f64)> {
    const MIN_VX: f64 = 1e-6;
    if vel.x.abs() < MIN_VX {
        return None;
    }
    let t = (x_line - ball.x) / vel.x;
    (t >= 0.0).then_some((t, ball.y + vel.y * t))
}

/// [`line_crossing`] for any ball model: a rolling ball that stops short never crosses.
pub fn line_crossing_with(
    model: BallModel,
    ball: Vec2,
    vel: Vec2,
    x_line: f64,
) -> Option<(f64, f64)> {
    match model {
        BallModel::ConstantVelocity => line_crossing(ball, vel, x_line),
        BallModel::Rolling { .. } => {
            let (t_cv, _) = line_crossing(ball, vel, x_line)?;
            let s = vel.norm();
            let dist = s * t_cv; // path length to the line
            let d = match model {
                BallModel::Rolling { deceleration } => deceleration,
                _ => 0.0,
            };
            if d <= 0.0 {
                return line_crossing(ball, vel, x_line);
            }
            // s·t − d·t²/2 = dist → the smaller root, if the ball gets that far.
            let disc = s * s - 2.0 * d * dist;
            if disc < 0.0 {
                return None;
            }
            let t = (s - disc.sqrt()) / d;
            Some((t, model.position_at(ball, vel, t).y))
        }
    }
}

/// The goalkeeper's target on its line [eq 5.15]: Y = yb + fc·vyb, X = the keeper's own x.
/// `lookahead` is the frame-correction factor fc **in seconds** (the thesis's fc = 4 frames is
/// 4·T; the velocity is in m/s, spec §3.3 and KAT 11.8).
pub fn keeper_target(keeper_x: f64, ball: Vec2, ball_vel: Vec2, lookahead: f64) -> Vec2 {
    Vec2::new(keeper_x, ball.y + lookahead * ball_vel.y)
}

/// The frame-correction factor for `n` frames of look-ahead, in seconds.
pub fn frame_correction(n: f64) -> f64 {
    n * FRAME_DT
}

/// Geometry and constants of the goalkeeper's "track ball" state [Fig 5.2 as rebuilt in spec
/// §3.2], in metres and m/s (the thesis's cm/frame thresholds converted with T = 1/60 s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct KeeperLine {
    /// x of the goal line being defended (the goal is at −x).
    pub goal_x: f64,
    /// x of the line the keeper slides along.
    pub keeper_x: f64,
    /// y of the goal centre.
    pub goal_centre_y: f64,
    /// Half the goal mouth (m).
    pub goal_half_width: f64,
    /// A path crossing the goal line within the mouth widened by this much is a shot (m).
    pub shot_margin: f64,
    /// Below this speed the path has no direction (m/s; thesis 0.15 cm/frame).
    pub min_path_speed: f64,
    /// Below this speed no velocity look-ahead is added when shadowing (m/s; 0.25 cm/frame).
    pub min_lookahead_speed: f64,
    /// Look-ahead when shadowing (s; 4 frames).
    pub lookahead: f64,
    /// x of the near-zone line (NEARPOS); proposed default: 0.30 m in front of the goal line.
    pub near_x: f64,
    /// Robot width (m): a ball closer than this to the goal line puts the keeper 7 cm outside.
    pub robot_width: f64,
}

impl Default for KeeperLine {
    fn default() -> Self {
        let goal_x = -0.75;
        KeeperLine {
            goal_x,
            keeper_x: goal_x + 0.05,
            goal_centre_y: 0.0,
            goal_half_width: 0.20,
            shot_margin: 0.08,
            min_path_speed: 0.0015 / FRAME_DT,
            min_lookahead_speed: 0.0025 / FRAME_DT,
            lookahead: frame_correction(4.0),
            near_x: goal_x + 0.30,
            robot_width: 0.075,
        }
    }
}

impl KeeperLine {
    /// The keeper's line for a goal at `goal_x` with the given mouth width, other constants as
    /// the defaults.
    pub fn for_goal(goal_x: f64, goal_width: f64) -> Self {
        let d = KeeperLine::default();
        KeeperLine {
            goal_x,
            keeper_x: goal_x + (d.keeper_x - d.goal_x),
            goal_half_width: 0.5 * goal_width,
            near_x: goal_x + (d.near_x - d.goal_x),
            ..d
        }
    }

    /// The keeper's target (on its line) for a ball at `ball` moving at `vel` [Fig 5.2].
    pub fn target(&self, ball: Vec2, vel: Vec2) -> Vec2 {
        let s = vel.norm();
        let c = self.goal_centre_y;
        let heading_in = (s >= self.min_path_speed && vel.x < 0.0)
            .then(|| line_crossing(ball, vel, self.goal_x))
            .flatten()
            .filter(|(_, y)| (y - c).abs() <= self.goal_half_width + self.shot_margin);
        let mut y = match heading_in {
            // Step 4: where the path crosses the keeper's own line (or the ball's y when the
            // ball is already behind that line).
            Some(_) => line_crossing(ball, vel, self.keeper_x).map_or(ball.y, |(_, y)| y),
            // Step 5: shadow the ball, scaled towards the goal centre.
            None => {
                let ahead = if s < self.min_lookahead_speed {
                    ball.y
                } else {
                    ball.y + self.lookahead * vel.y
                };
                let beyond = ball.x - self.near_x;
                let factor = if beyond < 0.15 {
                    1.0
                } else if beyond < 0.25 {
                    0.75
                } else {
                    0.4
                };
                c + factor * (ahead - c)
            }
        };
        // Step 6: keep it on the goal mouth.
        let half = self.goal_half_width;
        if (y - c).abs() > half {
            let out = if ball.x - self.goal_x < self.robot_width {
                half + 0.07
            } else if ball.x < self.near_x {
                half + 0.04
            } else {
                half - 0.02
            };
            y = c + out.copysign(y - c);
        }
        Vec2::new(self.keeper_x, y)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kat_11_7_speed_limited_intercept() {
        let i = intercept(Vec2::ZERO, Vec2::new(0.5, 0.0), Vec2::new(0.0, 1.0), 1.0).unwrap();
        assert!((i.t - 1.1547005).abs() < 1e-7, "{}", i.t);
        assert!((i.point.x - 0.5773503).abs() < 1e-7 && i.point.y.abs() < 1e-12);
        assert!((i.heading.to_degrees() + 60.0).abs() < 1e-6);
        assert!((i.t / 0.01667 - 69.27).abs() < 0.01);
        // A ball faster than the robot, moving away: unreachable.
        assert!(intercept(Vec2::ZERO, Vec2::new(2.0, 0.0), Vec2::new(-1.0, 0.0), 1.0).is_none());
        // Faster ball coming towards the robot: the earlier of two positive roots.
        let i = intercept(Vec2::new(1.0, 0.0), Vec2::new(-2.0, 0.0), Vec2::ZERO, 1.0).unwrap();
        assert!((i.t - 1.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn kat_11_7_goal_line_crossing() {
        let (t, y) = line_crossing(Vec2::new(0.0, 0.2), Vec2::new(-1.5, 0.3), -0.75).unwrap();
        assert!((t - 0.5).abs() < 1e-12 && (y - 0.35).abs() < 1e-12);
        // Moving away, or parallel: no crossing.
        assert!(line_crossing(Vec2::new(0.0, 0.2), Vec2::new(1.5, 0.3), -0.75).is_none());
        assert!(line_crossing(Vec2::new(0.0, 0.2), Vec2::new(0.0, 0.3), -0.75).is_none());
        // A slow rolling ball stops short; a fast one crosses later than at constant speed.
        let slow = BallModel::Rolling { deceleration: 0.3 };
        assert!(line_crossing_with(slow, Vec2::ZERO, Vec2::new(-0.5, 0.0), -0.75).is_none());
        let (t, _) = line_crossing_with(slow, Vec2::ZERO, Vec2::new(-1.5, 0.0), -0.75).unwrap();
        assert!(t > 0.5 && (1.5 * t - 0.15 * t * t - 0.75).abs() < 1e-12);
    }

    #[test]
    fn kat_11_11_collision_literal() {
        let ball = Kinematics::new(Vec2::ZERO, Vec2::new(0.5, 0.0));
        let robot = Kinematics::new(Vec2::new(1.0, -2.0), Vec2::new(0.0, 1.0));
        match collision(ball, robot, 1e-9) {
            Meeting::Ahead { t, point } => {
                assert!((t - 2.0).abs() < 1e-12);
                assert!((point - Vec2::new(1.0, 0.0)).norm() < 1e-12);
            }
            m => panic!("{m:?}"),
        }
        let robot = Kinematics::new(Vec2::new(1.0, -1.0), Vec2::new(0.0, 1.0));
        assert_eq!(collision(ball, robot, 1e-9), Meeting::Never);
        // Diverging paths that met in the past.
        let robot = Kinematics::new(Vec2::new(-1.0, 2.0), Vec2::new(0.0, 1.0));
        match collision(ball, robot, 1e-9) {
            Meeting::Past { t } => assert!((t + 2.0).abs() < 1e-12),
            m => panic!("{m:?}"),
        }
        // A robot accelerating from rest [eq 5.22]: x = 0.5·a·t² meets a ball at 0.5 m/s.
        let ball = Kinematics::new(Vec2::new(0.0, 0.0), Vec2::new(0.5, 0.0));
        let robot = Kinematics {
            p: Vec2::ZERO,
            v: Vec2::ZERO,
            a: Vec2::new(1.0, 0.0),
        };
        match collision(ball, robot, 1e-9) {
            Meeting::Ahead { t, .. } => assert!(t.abs() < 1e-12 || (t - 1.0).abs() < 1e-12),
            m => panic!("{m:?}"),
        }
    }

    #[test]
    fn kat_11_8_keeper_target() {
        // Ball y = 60 cm moving −1.2 cm/frame (−0.72 m/s), fc = 4 frames.
        let fc = 4.0 * 0.01667;
        let g = keeper_target(-0.7, Vec2::new(0.1, 0.60), Vec2::new(0.0, -0.72), fc);
        assert!((g.y - 0.5519904).abs() < 1e-9 && g.x == -0.7);
        let g = keeper_target(
            -0.7,
            Vec2::new(0.1, 0.60),
            Vec2::new(0.0, -0.72),
            frame_correction(4.0),
        );
        assert!((g.y - 0.552).abs() < 1e-12);
        // fc = 4 with a per-second velocity is the unit error the spec warns about (−228 cm).
        let wrong = keeper_target(-0.7, Vec2::new(0.1, 0.60), Vec2::new(0.0, -0.72), 4.0);
        assert!((wrong.y + 2.28).abs() < 1e-12);
    }

    #[test]
    fn keeper_flow() {
        let k = KeeperLine::default();
        // A shot at the goal: the keeper goes to where the path crosses its line.
        let t = k.target(Vec2::new(0.0, 0.2), Vec2::new(-1.5, 0.0));
        assert!((t.y - 0.2).abs() < 1e-12 && t.x == k.keeper_x);
        let t = k.target(Vec2::new(0.0, 0.0), Vec2::new(-1.4, -0.28));
        assert!((t.y - (-0.28 * (k.keeper_x / -1.4))).abs() < 1e-12);
        // A still ball far away: shadow at 0.4 of its offset.
        let t = k.target(Vec2::new(0.3, 0.3), Vec2::ZERO);
        assert!((t.y - 0.12).abs() < 1e-12);
        // Near the near-zone line the factor grows to 1, and the clamp puts it 2 cm inside.
        let t = k.target(Vec2::new(k.near_x + 0.1, 0.1), Vec2::ZERO);
        assert!((t.y - 0.1).abs() < 1e-12);
        let t = k.target(Vec2::new(k.near_x + 0.1, 0.5), Vec2::ZERO);
        assert!((t.y - 0.18).abs() < 1e-12);
        // Inside the near zone: 4 cm outside the post; beside the goal line: 7 cm outside.
        let t = k.target(Vec2::new(k.near_x - 0.05, -0.5), Vec2::ZERO);
        assert!((t.y + 0.24).abs() < 1e-12);
        let t = k.target(Vec2::new(k.goal_x + 0.03, -0.5), Vec2::ZERO);
        assert!((t.y + 0.27).abs() < 1e-12);
        // A ball moving away is shadowed with a 4-frame look-ahead.
        let t = k.target(Vec2::new(0.3, 0.0), Vec2::new(0.6, 0.6));
        assert!((t.y - 0.4 * 0.6 * 4.0 / 60.0).abs() < 1e-12);
    }

    #[test]
    fn rolling_intercept() {
        let m = BallModel::Rolling { deceleration: 0.3 };
        // A ball rolling away slowly is caught; where it has slowed, the robot meets it sooner
        // than under constant velocity.
        let cv = intercept(Vec2::ZERO, Vec2::new(0.8, 0.0), Vec2::new(-0.5, 0.0), 1.0).unwrap();
        let r = intercept_with(
            m,
            Vec2::ZERO,
            Vec2::new(0.8, 0.0),
            Vec2::new(-0.5, 0.0),
            1.0,
            10.0,
        )
        .unwrap();
        assert!(r.t < cv.t);
        let gap =
            (m.position_at(Vec2::ZERO, Vec2::new(0.8, 0.0), r.t) - Vec2::new(-0.5, 0.0)).norm();
        assert!((gap - r.t).abs() < 1e-9);
        // A ball faster than the robot is still caught once it has slowed enough.
        let r = intercept_with(
            m,
            Vec2::ZERO,
            Vec2::new(1.5, 0.0),
            Vec2::new(-0.2, 0.0),
            1.0,
            20.0,
        );
        assert!(r.is_some());
        assert!(intercept(Vec2::ZERO, Vec2::new(1.5, 0.0), Vec2::new(-0.2, 0.0), 1.0).is_none());
    }
}
