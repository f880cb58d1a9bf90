//! Small moves every team may use: a keeper's axis and a spin that sweeps the ball one way.

use robosoc_geom::{normalize_angle, Vec2, WheelSpeeds};
use std::f64::consts::FRAC_PI_2;

/// The heading of ±90° nearer the robot's (the keeper is symmetric).
pub fn keeper_heading(theta: f64) -> f64 {
    if normalize_angle(theta - FRAC_PI_2).abs() <= FRAC_PI_2 {
        FRAC_PI_2
    } else {
        -FRAC_PI_2
    }
}

/// The spin that makes a robot at `me` push a ball at `ball` towards `towards`: a point of a
/// body turning at ω moves along ω × r, so the sign of ω is that of `towards · perp(r)`.
pub fn spin_towards(me: Vec2, ball: Vec2, towards: Vec2, speed: f64) -> WheelSpeeds {
    let r = ball - me;
    let perp = Vec2::new(-r.y, r.x);
    let s = if towards.dot(perp) >= 0.0 { 1.0 } else { -1.0 };
    WheelSpeeds::new(-s * speed, s * speed)
}
