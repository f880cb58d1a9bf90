use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use robosoc_geom::{normalize_angle, Side, Vec2};
use serde::{Deserialize, Serialize};

use crate::error::{invalid, Error};
use crate::{DetectionBall, DetectionFrame, DetectionRobot, Vision, VisionInput};

/// Settings of the ideal vision baseline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct IdealVisionConfig {
    /// Position noise per axis, standard deviation (m). Default 1.5 mm.
    pub position_sigma: f64,
    /// Heading noise, standard deviation (rad). Default 1.5°.
    pub angle_sigma: f64,
    /// Probability that an object is missing from a frame.
    pub drop_probability: f64,
    /// Probability that a whole frame is lost (no detections at all, as a missed field).
    pub frame_drop_probability: f64,
    /// Processing latency added to `t_sent` (s).
    pub latency: f64,
}

impl Default for IdealVisionConfig {
    fn default() -> Self {
        IdealVisionConfig {
            position_sigma: 0.0015,
            angle_sigma: 1.5f64.to_radians(),
            drop_probability: 0.0,
            frame_drop_probability: 0.0,
            latency: 0.0,
        }
    }
}

impl IdealVisionConfig {
    /// Rejects values the model cannot use.
    pub fn validate(&self) -> Result<(), Error> {
        if !(self.position_sigma >= 0.0 && self.position_sigma.is_finite()) {
            return Err(invalid("vision.ideal.position_sigma", "must be >= 0"));
        }
        if !(self.angle_sigma >= 0.0 && self.angle_sigma.is_finite()) {
            return Err(invalid("vision.ideal.angle_sigma", "must be >= 0"));
        }
        if !(0.0..=1.0).contains(&self.drop_probability) {
            return Err(invalid(
                "vision.ideal.drop_probability",
                "must be within 0..=1",
            ));
        }
        if !(0.0..=1.0).contains(&self.frame_drop_probability) {
            return Err(invalid(
                "vision.ideal.frame_drop_probability",
                "must be within 0..=1",
            ));
        }
        Ok(())
    }
}

/// Ground truth plus Gaussian noise and optional drop-outs: the reference every real vision
/// pipeline is compared against.
pub struct IdealVision {
    cfg: IdealVisionConfig,
    rng: ChaCha8Rng,
    pos: Normal<f64>,
    ang: Normal<f64>,
}

impl IdealVision {
    /// Builds the baseline; `seed` makes its noise reproducible.
    pub fn new(cfg: IdealVisionConfig, seed: u64) -> Result<Self, Error> {
        cfg.validate()?;
        Ok(IdealVision {
            pos: Normal::new(0.0, cfg.position_sigma)?,
            ang: Normal::new(0.0, cfg.angle_sigma)?,
            rng: ChaCha8Rng::seed_from_u64(seed ^ 0x0001_dea1),
            cfg,
        })
    }

    fn dropped(&mut self) -> bool {
        self.cfg.drop_probability > 0.0 && self.rng.random::<f64>() < self.cfg.drop_probability
    }

    fn noisy(&mut self, p: Vec2) -> Vec2 {
        Vec2::new(
            p.x + self.pos.sample(&mut self.rng),
            p.y + self.pos.sample(&mut self.rng),
        )
    }
}

impl Vision for IdealVision {
    fn name(&self) -> &str {
        "ideal"
    }

    fn needs_image(&self) -> bool {
        false
    }

    fn process(&mut self, input: &VisionInput<'_>) -> DetectionFrame {
        let mut out = DetectionFrame {
            frame_number: input.frame,
            t_capture: input.time,
            t_sent: input.time + self.cfg.latency,
            camera_id: 0,
            ..DetectionFrame::default()
        };
        let truth = input.truth;
        let frame_lost = self.cfg.frame_drop_probability > 0.0
            && self.rng.random::<f64>() < self.cfg.frame_drop_probability;
        // Draw the noise for every object even when it is dropped, so switching drop-outs on
        // does not change the noise the other objects get.
        let ball = self.noisy(truth.ball.pos);
        if !self.dropped() && !frame_lost {
            let z = 0.0427 / 2.0;
            let px = input.camera.project(ball, z);
            out.balls.push(DetectionBall {
                confidence: 1.0,
                area: 0,
                x: ball.x,
                y: ball.y,
                z,
                pixel_x: px[0] as f32,
                pixel_y: px[1] as f32,
            });
        }
        for r in &truth.robots {
            let p = self.noisy(r.pose.position());
            let theta = normalize_angle(r.pose.theta + self.ang.sample(&mut self.rng));
            if self.dropped() || frame_lost {
                continue;
            }
            let height = 0.075;
            let px = input.camera.project(p, height);
            let det = DetectionRobot {
                confidence: 1.0,
                robot_id: Some(r.id.number as u32),
                x: p.x,
                y: p.y,
                orientation: Some(theta),
                pixel_x: px[0] as f32,
                pixel_y: px[1] as f32,
                height,
            };
            match r.id.side {
                Side::Home => out.robots_home.push(det),
                Side::Away => out.robots_away.push(det),
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robosoc_geom::{BallState, PinholeCamera, Pose, RobotId, RobotState, WorldState};

    fn world() -> WorldState {
        WorldState {
            frame: 3,
            time: 0.05,
            robots: vec![RobotState {
                id: RobotId::new(Side::Away, 2),
                pose: Pose::new(0.3, -0.2, 1.0),
                vel: Vec2::ZERO,
                omega: 0.0,
            }],
            ball: BallState {
                pos: Vec2::new(0.1, 0.1),
                vel: Vec2::ZERO,
            },
        }
    }

    const CAM: PinholeCamera = PinholeCamera {
        width: 640,
        height: 480,
        focal_px: 700.0,
        cx: 319.5,
        cy: 239.5,
        height_m: 2.0,
        k1: 0.0,
        x0: 0.0,
    };

    #[test]
    fn noise_has_the_configured_spread() {
        let mut v = IdealVision::new(IdealVisionConfig::default(), 1).unwrap();
        let w = world();
        let input = VisionInput {
            frame: 3,
            time: 0.05,
            image: None,
            camera: &CAM,
            truth: &w,
            predictions: &[],
        };
        let n = 4000;
        let (mut sx, mut sa) = (0.0, 0.0);
        for _ in 0..n {
            let d = v.process(&input);
            let r = d.robots_away[0];
            assert_eq!(r.robot_id, Some(2));
            sx += (r.x - 0.3).powi(2);
            sa += robosoc_geom::angle_diff(r.orientation.unwrap(), 1.0).powi(2);
        }
        let (sx, sa) = ((sx / n as f64).sqrt(), (sa / n as f64).sqrt());
        assert!((sx - 0.0015).abs() < 0.0001, "σx = {sx}");
        assert!(
            (sa.to_degrees() - 1.5).abs() < 0.1,
            "σθ = {}°",
            sa.to_degrees()
        );
    }

    #[test]
    fn drop_outs_happen_at_the_configured_rate() {
        let cfg = IdealVisionConfig {
            drop_probability: 0.25,
            ..Default::default()
        };
        let mut v = IdealVision::new(cfg, 2).unwrap();
        let w = world();
        let input = VisionInput {
            frame: 3,
            time: 0.05,
            image: None,
            camera: &CAM,
            truth: &w,
            predictions: &[],
        };
        let seen: usize = (0..4000).map(|_| v.process(&input).balls.len()).sum();
        assert!((seen as f64 / 4000.0 - 0.75).abs() < 0.03);
        assert!(IdealVision::new(
            IdealVisionConfig {
                drop_probability: 2.0,
                ..Default::default()
            },
            0
        )
        .is_err());
    }
}
