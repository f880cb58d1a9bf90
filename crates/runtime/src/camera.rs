//! The synthetic camera and colour vision of a match configuration, and the default overhead
//! calibration of a real camera without landmarks.

use robosoc_geom::FieldPreset;
use robosoc_sim::{Camera, CameraConfig};
use robosoc_vision::calibrate::{landmarks, Calibration, Correspondence};
use robosoc_vision::{CameraVision, JacketColours};

use crate::config::MatchConfig;

/// The jacket colours the camera of `cfg` paints, for the vision stage.
pub fn jacket_colours(cfg: &MatchConfig) -> JacketColours {
    let c = &cfg.camera.colours;
    let j = &cfg.camera.jacket;
    JacketColours {
        home_team: c.home_team.0,
        away_team: c.away_team.0,
        ids: c.ids.iter().map(|x| x.0).collect(),
        ball: c.ball.0,
        patch_area: j.team.size.x * j.team.size.y,
        heading_offset: j.heading_offset(),
        patch_separation: (j.id.centre - j.team.centre).norm(),
    }
}

/// The synthetic camera of a match configuration (its field, robot and ball sizes, seed).
pub fn camera(cfg: &MatchConfig) -> crate::Result<Camera> {
    camera_at(cfg, cfg.camera.clone(), cfg.seed)
}

/// The colour vision for the camera of `cfg` (`cfg.vision.camera` with the camera's robot
/// height and the ball's radius filled in).
pub fn camera_vision(cfg: &MatchConfig) -> crate::Result<CameraVision> {
    let mut vc = cfg.vision.camera.clone();
    vc.robot_height = cfg.camera.robot_height;
    vc.ball_radius = cfg.physics.ball.radius;
    Ok(CameraVision::new(vc, jacket_colours(cfg))?)
}

/// The synthetic camera over the field of `base`, configured by `cfg`.
pub fn camera_at(base: &MatchConfig, cfg: CameraConfig, seed: u64) -> crate::Result<Camera> {
    Ok(Camera::new(
        cfg,
        &base.field_geometry()?,
        base.physics.robot.size,
        base.physics.ball.radius,
        seed,
    )?)
}

/// A field-covering calibration for images without landmarks: the field fills the image like the
/// synthetic camera frames it.
pub fn default_calibration(width: u32, height: u32, preset: &str) -> crate::Result<Calibration> {
    let field = FieldPreset::from_name(preset)
        .map_err(|e| e.to_string())?
        .geometry();
    let cam = robosoc_sim::Camera::new(
        robosoc_sim::CameraConfig {
            width,
            height,
            ..robosoc_sim::CameraConfig::ideal()
        },
        &field,
        0.075,
        0.02135,
        0,
    )?;
    let pairs: Vec<Correspondence> = landmarks(&field)
        .into_iter()
        .map(|(_, p)| Correspondence {
            pixel: cam.project(p, 0.0),
            field: p,
        })
        .collect();
    Ok(Calibration::fit(&pairs, width, height, 2.0, false)?)
}
