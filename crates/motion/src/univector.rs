//! Univector-field navigation (Kim et al., "Evolutionary programming-based univector field
//! navigation method for fast mobile robots", IEEE SMC-B 2001, and the hyperbolic-spiral
//! move-to-goal field of the VSSS teams that followed): a heading for every point of the
//! field so that a robot following it reaches the target *facing the guide direction*
//! (ball → goal) and drives through the ball without stopping.
//!
//! - [`hyperbolic_spiral`] — the spiral towards a point, clockwise or counter-clockwise;
//! - [`move_to_goal`] — two spirals either side of the guide line, blended in between, so
//!   every path ends on the line, heading along it;
//! - [`avoid`] — the repulsive field of an obstacle moving at a velocity (a virtual obstacle
//!   shifted by `K0 · (v_obstacle − v_robot)`);
//! - [`composed`] — move-to-goal, turned towards the repulsion by a Gaussian of the distance
//!   to the nearest obstacle;
//! - [`UnivectorController`] — wheel speeds from the field's heading at the robot and its
//!   curvature along the path.
//!
//! Angles in rad, counter-clockwise, normalised to (−π, π]; lengths in m.

use crate::Error;
use robosoc_geom::{angle_diff, normalize_angle, Pose, Vec2, WheelSpeeds};
use serde::{Deserialize, Serialize};
use std::f64::consts::FRAC_PI_2;

/// The field's parameters (Kim et al.'s names).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct UnivectorParams {
    /// Radius of the spirals' circles (m): how wide the robot swings round to get behind.
    pub de: f64,
    /// Smoothing of the spiral outside `de` (m): larger bends later.
    pub kr: f64,
    /// Gain of an obstacle's relative velocity on its virtual position (s).
    pub k0: f64,
    /// Inside this distance from an obstacle (m) the repulsion alone decides.
    pub dmin: f64,
    /// Width of the Gaussian that blends repulsion into move-to-goal (m).
    pub delta: f64,
}

impl Default for UnivectorParams {
    /// The evolved values of Kim et al. (de 5.37 cm, Kr 4.15 cm, K0 0.12, dmin 3.48 cm,
    /// δ 4.57 cm), made for robots of the same 7.5 cm class as ours.
    fn default() -> Self {
        Self {
            de: 0.0537,
            kr: 0.0415,
            k0: 0.12,
            dmin: 0.0348,
            delta: 0.0457,
        }
    }
}

impl UnivectorParams {
    /// Checks every value is finite and positive (K0 may be 0).
    pub fn validate(&self) -> Result<(), Error> {
        for (name, v) in [
            ("de", self.de),
            ("kr", self.kr),
            ("dmin", self.dmin),
            ("delta", self.delta),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(Error::InvalidUnivector {
                    name,
                    reason: format!("must be > 0, got {v}"),
                });
            }
        }
        if !(self.k0.is_finite() && self.k0 >= 0.0) {
            return Err(Error::InvalidUnivector {
                name: "k0",
                reason: format!("must be >= 0, got {}", self.k0),
            });
        }
        Ok(())
    }
}

/// The hyperbolic spiral about the origin at `p`: heading (rad) of the field, `ccw` for the
/// counter-clockwise spiral. Outside radius `de` it winds in as
/// θ ± π/2 · (2 − (de + Kr)/(ρ + Kr)); inside as θ ± π/2 · √(ρ/de), so it meets the circle
/// tangentially.
pub fn hyperbolic_spiral(p: Vec2, ccw: bool, de: f64, kr: f64) -> f64 {
    let theta = p.y.atan2(p.x);
    let rho = p.norm();
    let s = if ccw { 1.0 } else { -1.0 };
    let turn = if rho > de {
        FRAC_PI_2 * (2.0 - (de + kr) / (rho + kr))
    } else {
        FRAC_PI_2 * (rho / de).sqrt()
    };
    normalize_angle(theta + s * turn)
}

fn unit(a: f64) -> Vec2 {
    Vec2::new(a.cos(), a.sin())
}

/// The move-to-goal field at `p` for a target at `target` to be reached heading `guide`
/// (rad): in the target's frame, the counter-clockwise spiral about (0, +de) above the guide
/// line, the clockwise one about (0, −de) below it, and between them their unit vectors mixed
/// by distance, so the two meet on the line pointing along it. Straight ahead of the target on
/// the line the two cancel into pointing back at it (the field's one saddle): a robot a hair
/// off the line swings round.
pub fn move_to_goal(p: Vec2, target: Vec2, guide: f64, u: &UnivectorParams) -> f64 {
    let (s, c) = guide.sin_cos();
    let d = p - target;
    // Into the target's frame: guide along +x.
    let q = Vec2::new(c * d.x + s * d.y, -s * d.x + c * d.y);
    let de = u.de;
    let pl = Vec2::new(q.x, q.y - de);
    let pr = Vec2::new(q.x, q.y + de);
    // Above the line: counter-clockwise about (0, +de), whose bottom point is the target,
    // passed heading +x; below: clockwise about (0, −de).
    let local = if q.y < -de {
        hyperbolic_spiral(pr, false, de, u.kr)
    } else if q.y >= de {
        hyperbolic_spiral(pl, true, de, u.kr)
    } else {
        let ncw = unit(hyperbolic_spiral(pr, false, de, u.kr));
        let nccw = unit(hyperbolic_spiral(pl, true, de, u.kr));
        let yl = q.y + de;
        let yr = q.y - de;
        let v = (nccw * yl.abs() + ncw * yr.abs()) * (1.0 / (2.0 * de));
        v.y.atan2(v.x)
    };
    normalize_angle(local + guide)
}

/// An obstacle for the field: where it is and how it moves (m, m/s).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Obstacle {
    /// Position (m).
    pub pos: Vec2,
    /// Velocity (m/s).
    pub vel: Vec2,
}

/// Where the field sees an obstacle: shifted by `K0 · (v_obstacle − v_robot)`, but never past
/// the robot itself (then the real position).
pub fn virtual_obstacle(p: Vec2, robot_vel: Vec2, o: &Obstacle, k0: f64) -> Vec2 {
    let shift = (o.vel - robot_vel) * k0;
    let d = p.distance(o.pos);
    if d >= shift.norm() {
        o.pos + shift
    } else {
        o.pos + shift * (d / shift.norm())
    }
}

/// The repulsive field at `p` of an obstacle seen at `at`: straight away from it.
pub fn avoid(p: Vec2, at: Vec2) -> f64 {
    let d = p - at;
    d.y.atan2(d.x)
}

/// The composed field at `p`: move-to-goal, turned towards the nearest (virtual) obstacle's
/// repulsion by G(R − dmin) = exp(−(R − dmin)² / 2δ²) of the distance R to it; pure
/// repulsion within dmin.
pub fn composed(
    p: Vec2,
    robot_vel: Vec2,
    target: Vec2,
    guide: f64,
    obstacles: &[Obstacle],
    u: &UnivectorParams,
) -> f64 {
    let goal = move_to_goal(p, target, guide, u);
    let nearest = obstacles
        .iter()
        .map(|o| virtual_obstacle(p, robot_vel, o, u.k0))
        .min_by(|a, b| p.distance(*a).total_cmp(&p.distance(*b)));
    let Some(at) = nearest else {
        return goal;
    };
    let r = p.distance(at);
    let away = avoid(p, at);
    if r <= u.dmin {
        return away;
    }
    let g = (-(r - u.dmin).powi(2) / (2.0 * u.delta * u.delta)).exp();
    normalize_angle(goal + g * angle_diff(away, goal))
}

/// Settings of the controller that follows the field.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FollowParams {
    /// Top forward speed (m/s).
    pub max_speed: f64,
    /// Heading gain (1/s): turn rate per radian of heading error.
    pub k_heading: f64,
    /// Curvature slow-down (m): speed is max_speed / (1 + k_curve · |κ|).
    pub k_curve: f64,
    /// Step (m) along the field over which its curvature is measured.
    pub step: f64,
    /// Distance between the wheels (m).
    pub wheel_base: f64,
    /// Fastest rim speed either wheel may be given (m/s).
    pub max_wheel: f64,
}

impl Default for FollowParams {
    fn default() -> Self {
        Self {
            max_speed: 1.2,
            k_heading: 12.0,
            k_curve: 0.1,
            step: 0.01,
            wheel_base: 0.075,
            max_wheel: 1.6,
        }
    }
}

/// Follows a univector field: the heading error is turned out at `k_heading`, the field's own
/// curvature is fed forward (ω = v·κ), the speed drops on tight bends and while the robot
/// faces away from the field, and both wheels are scaled together within `max_wheel` so the
/// turn is kept.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct UnivectorController {
    /// The field.
    pub field: UnivectorParams,
    /// The follower.
    pub follow: FollowParams,
}

impl UnivectorController {
    /// Wheel speeds for a robot at `pose` moving at `vel` towards `target`, to arrive heading
    /// `guide`, at up to `speed` (m/s), around `obstacles`.
    pub fn wheels(
        &self,
        pose: Pose,
        vel: Vec2,
        target: Vec2,
        guide: f64,
        speed: f64,
        obstacles: &[Obstacle],
    ) -> WheelSpeeds {
        let f = &self.follow;
        let p = pose.position();
        let phi = composed(p, vel, target, guide, obstacles, &self.field);
        let ahead = p + unit(phi) * f.step;
        let phi2 = composed(ahead, vel, target, guide, obstacles, &self.field);
        let kappa = angle_diff(phi2, phi) / f.step;
        let err = angle_diff(phi, pose.theta);
        let top = speed.min(f.max_speed).max(0.0);
        let v = top / (1.0 + f.k_curve * kappa.abs()) * err.cos().max(0.0);
        let omega = v * kappa + f.k_heading * err;
        let half = 0.5 * omega * f.wheel_base;
        let (l, r) = (v - half, v + half);
        let m = l.abs().max(r.abs());
        let k = if m > f.max_wheel {
            f.max_wheel / m
        } else {
            1.0
        };
        WheelSpeeds::new(l * k, r * k)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    const U: UnivectorParams = UnivectorParams {
        de: 0.0537,
        kr: 0.0415,
        k0: 0.12,
        dmin: 0.0348,
        delta: 0.0457,
    };

    /// The spiral's closed forms at hand-computed points.
    #[test]
    fn hyperbolic_spiral_known_answers() {
        // On the circle: θ ± π/2 exactly (tangent), both branches agree there.
        let p = Vec2::new(0.0, U.de);
        assert!((hyperbolic_spiral(p, true, U.de, U.kr) - PI).abs() < 1e-12);
        assert!(hyperbolic_spiral(p, false, U.de, U.kr).abs() < 1e-12);
        // At ρ = 0.2 on +x: θ = 0, turn = π/2 (2 − (de + Kr)/(0.2 + Kr)).
        let turn = FRAC_PI_2 * (2.0 - (U.de + U.kr) / (0.2 + U.kr));
        let ccw = hyperbolic_spiral(Vec2::new(0.2, 0.0), true, U.de, U.kr);
        assert!((ccw - normalize_angle(turn)).abs() < 1e-12);
        // Inside: ρ = de/4 on −y: θ = −π/2, turn = π/2 · √¼ = π/4.
        let cw = hyperbolic_spiral(Vec2::new(0.0, -U.de / 4.0), false, U.de, U.kr);
        assert!((cw - normalize_angle(-FRAC_PI_2 - PI / 4.0)).abs() < 1e-12);
        // Far away it points almost straight in (turn → π): heading ≈ θ + π.
        let far = hyperbolic_spiral(Vec2::new(100.0, 0.0), true, U.de, U.kr);
        assert!(angle_diff(far, PI).abs() < 0.002);
    }

    /// Behind the target on the guide line the field points along the guide; between the
    /// spirals it is mirror-symmetric about the line; in front it swings round.
    #[test]
    fn move_to_goal_lines_up_behind_the_target() {
        let t = Vec2::new(0.3, -0.1);
        for guide in [0.0, 1.0, -2.5, PI] {
            let g = unit(guide);
            let behind = t - g * 0.4;
            assert!(angle_diff(move_to_goal(behind, t, guide, &U), guide).abs() < 1e-9);
            // Mirror symmetry about the guide line.
            let n = Vec2::new(-g.y, g.x);
            for (a, b) in [(0.2, 0.03), (0.1, 0.2), (-0.15, 0.05)] {
                let up = t + g * a + n * b;
                let down = t + g * a - n * b;
                let du = angle_diff(move_to_goal(up, t, guide, &U), guide);
                let dd = angle_diff(move_to_goal(down, t, guide, &U), guide);
                assert!(
                    (du + dd).abs() < 1e-9,
                    "guide {guide} at ({a}, {b}): {du} {dd}"
                );
            }
        }
        // In front of the target and a little above the line, the field heads up and back
        // round (away from the target's front), not at the target.
        let ahead = move_to_goal(Vec2::new(0.3, 0.08), Vec2::ZERO, 0.0, &U);
        assert!(ahead.sin() > 0.2, "{ahead}");
        let below = move_to_goal(Vec2::new(0.3, -0.08), Vec2::ZERO, 0.0, &U);
        assert!(below.sin() < -0.2, "{below}");
    }

    /// Following the field from anywhere arrives at the target heading along the guide.
    #[test]
    fn following_the_field_arrives_on_the_target_facing_the_guide() {
        let target = Vec2::new(0.2, 0.1);
        let guide = 0.3;
        let mut worst: f64 = 0.0;
        for k in 0..16 {
            let a = k as f64 * PI / 8.0;
            let mut p = target + unit(a) * 0.5;
            let mut arrived = None;
            for _ in 0..4000 {
                let phi = move_to_goal(p, target, guide, &U);
                p += unit(phi) * 0.001;
                if p.distance(target) < 0.01 {
                    arrived = Some(phi);
                    break;
                }
            }
            let phi = arrived.unwrap_or_else(|| panic!("from angle {a}: never arrived"));
            worst = worst.max(angle_diff(phi, guide).abs());
        }
        assert!(worst < 0.35, "worst arrival heading error {worst} rad");
    }

    /// An obstacle dead ahead turns the field away; far away it does not matter; inside dmin
    /// the field points straight away from it.
    #[test]
    fn obstacles_repel_by_the_gaussian() {
        let target = Vec2::new(0.5, 0.0);
        let still = |x: f64, y: f64| Obstacle {
            pos: Vec2::new(x, y),
            vel: Vec2::ZERO,
        };
        let p = Vec2::ZERO;
        let free = composed(p, Vec2::ZERO, target, 0.0, &[], &U);
        let far = composed(p, Vec2::ZERO, target, 0.0, &[still(0.0, 0.6)], &U);
        assert!(angle_diff(far, free).abs() < 1e-9);
        let inside = composed(p, Vec2::ZERO, target, 0.0, &[still(0.02, 0.0)], &U);
        assert!(angle_diff(inside, PI).abs() < 1e-9);
        // R − dmin = δ: the blend weight is e^(−1/2).
        let r = U.dmin + U.delta;
        let o = still(0.0, r);
        let c = composed(p, Vec2::ZERO, target, 0.0, &[o], &U);
        let want = free + (-0.5f64).exp() * angle_diff(-FRAC_PI_2, free);
        assert!(angle_diff(c, want).abs() < 1e-9);
        // A moving obstacle is seen K0 · v ahead of itself.
        let m = Obstacle {
            pos: Vec2::new(0.3, 0.0),
            vel: Vec2::new(0.0, 1.0),
        };
        assert_eq!(
            virtual_obstacle(p, Vec2::ZERO, &m, U.k0),
            Vec2::new(0.3, 0.12)
        );
    }

    /// The controller drives forward when lined up, turns towards the field when not, and
    /// never exceeds the wheel limit.
    #[test]
    fn the_controller_follows_the_field() {
        let c = UnivectorController::default();
        let t = Vec2::new(0.5, 0.0);
        let w = c.wheels(Pose::new(0.0, 0.0, 0.0), Vec2::ZERO, t, 0.0, 1.0, &[]);
        assert!(w.left > 0.5 && (w.left - w.right).abs() < 0.05, "{w:?}");
        // Facing +y while the field says +x: turn clockwise (right wheel slower).
        let w = c.wheels(Pose::new(0.0, 0.0, FRAC_PI_2), Vec2::ZERO, t, 0.0, 1.0, &[]);
        assert!(w.left > w.right, "{w:?}");
        for th in [-3.0, -1.0, 0.5, 2.0] {
            let w = c.wheels(Pose::new(0.1, 0.2, th), Vec2::ZERO, t, 0.0, 2.0, &[]);
            assert!(w.left.abs() <= 1.6 + 1e-12 && w.right.abs() <= 1.6 + 1e-12);
        }
    }

    /// A simulated unicycle under the controller reaches the ball behind it and passes it
    /// heading at the goal.
    #[test]
    fn a_robot_under_the_controller_arrives_aligned() {
        let c = UnivectorController::default();
        let ball = Vec2::new(0.3, 0.2);
        let guide = (Vec2::new(0.75, 0.0) - ball).y.atan2(0.75 - ball.x);
        let mut pose = Pose::new(0.5, 0.4, PI);
        let dt = 1.0 / 60.0;
        let mut hit = None;
        for _ in 0..600 {
            let w = c.wheels(pose, Vec2::ZERO, ball, guide, 0.8, &[]);
            let v = 0.5 * (w.left + w.right);
            let om = (w.right - w.left) / c.follow.wheel_base;
            pose = Pose::new(
                pose.x + v * pose.theta.cos() * dt,
                pose.y + v * pose.theta.sin() * dt,
                normalize_angle(pose.theta + om * dt),
            );
            if pose.position().distance(ball) < 0.02 {
                hit = Some(pose.theta);
                break;
            }
        }
        let th = hit.expect("reaches the ball");
        assert!(
            angle_diff(th, guide).abs() < 0.3,
            "arrives at {th}, wants {guide}"
        );
    }
}
