//! Prediction t ahead [eqs 5.12, 5.13, 5.22]: constant velocity, constant acceleration and —
//! beyond the thesis — a rolling ball that decelerates at a constant rate and stops.
//!
//! Times are in seconds; the thesis counts frames (t frames = t·T seconds, spec §10.7), so
//! [`frames`] converts.

use crate::filter::FilterValue;
use robosoc_geom::{Vec2, FRAME_DT};
use serde::{Deserialize, Serialize};

/// `n` frames of the 60 Hz loop in seconds (the thesis's t·T).
pub fn frames(n: f64) -> f64 {
    n * FRAME_DT
}

/// Constant velocity [eqs 5.12, 5.13]: x + t·v.
pub fn constant_velocity<T: FilterValue>(x: T, v: T, t: f64) -> T {
    x + v * t
}

/// Constant acceleration [eq 5.22]: x + t·v + t²·a/2.
pub fn constant_acceleration<T: FilterValue>(x: T, v: T, a: T, t: f64) -> T {
    x + v * t + a * (0.5 * t * t)
}

/// How a ball is expected to move between now and a prediction.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(tag = "model", rename_all = "kebab-case", deny_unknown_fields)]
pub enum BallModel {
    /// Keeps its velocity (the thesis's model for a ball on a hard floor).
    ConstantVelocity,
    /// Rolls to a stop, losing `deceleration` m/s² along its direction of travel.
    Rolling {
        /// Rolling deceleration (m/s²), e.g. the simulator's 0.3.
        deceleration: f64,
    },
}

impl BallModel {
    /// Position and velocity `t` seconds after being at `p` with velocity `v` (t ≥ 0).
    pub fn state_at(&self, p: Vec2, v: Vec2, t: f64) -> (Vec2, Vec2) {
        match *self {
            BallModel::ConstantVelocity => (p + v * t, v),
            BallModel::Rolling { deceleration } => {
                let s = v.norm();
                if s <= 0.0 || deceleration <= 0.0 {
                    return (p + v * t, v);
                }
                let dir = v * (1.0 / s);
                let t_stop = s / deceleration;
                let tt = t.min(t_stop);
                let dist = s * tt - 0.5 * deceleration * tt * tt;
                (p + dir * dist, dir * (s - deceleration * tt))
            }
        }
    }

    /// Position `t` seconds ahead.
    pub fn position_at(&self, p: Vec2, v: Vec2, t: f64) -> Vec2 {
        self.state_at(p, v, t).0
    }

    /// When the ball comes to rest (infinite for a constant-velocity ball that moves).
    pub fn stop_time(&self, v: Vec2) -> f64 {
        match *self {
            BallModel::Rolling { deceleration } if deceleration > 0.0 => v.norm() / deceleration,
            _ if v.norm() == 0.0 => 0.0,
            _ => f64::INFINITY,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn kat_11_4_lookahead() {
        // xp = 100 cm, vf = 30 cm/s, T = 0.01667 s, t = 4 frames.
        let t = 4.0 * 0.01667;
        assert!((constant_velocity(100.0, 30.0, t) - 102.0004).abs() < 1e-9);
        assert!((constant_acceleration(100.0, 30.0, 50.0, t) - 102.1115556).abs() < 1e-6);
        // KAT 11.12: with the consistent velocity vp = vf + T·af.
        let vp = 30.0 + 0.01667 * 50.0;
        assert!((constant_acceleration(100.0, vp, 50.0, t) - 102.16713).abs() < 1e-5);
        assert!((frames(60.0) - 1.0).abs() < 1e-12);
    }

    #[test]
    fn rolling_ball_stops() {
        let m = BallModel::Rolling { deceleration: 0.5 };
        let (p, v) = m.state_at(Vec2::ZERO, Vec2::new(1.0, 0.0), 1.0);
        assert!((p.x - 0.75).abs() < 1e-12 && (v.x - 0.5).abs() < 1e-12);
        // Stops after 2 s, 1 m away, and stays there.
        let (p, v) = m.state_at(Vec2::ZERO, Vec2::new(0.0, 1.0), 10.0);
        assert!((p.y - 1.0).abs() < 1e-12 && v.norm() == 0.0);
        assert_eq!(m.stop_time(Vec2::new(0.0, 1.0)), 2.0);
        let c = BallModel::ConstantVelocity;
        assert_eq!(
            c.position_at(Vec2::ZERO, Vec2::new(1.0, 2.0), 2.0),
            Vec2::new(2.0, 4.0)
        );
    }
}
