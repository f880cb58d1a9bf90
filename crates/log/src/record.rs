//! Conversions from the stages' plain data types to the log's protobuf messages.

use crate::proto;
use robosoc_geom::{
    Direction, FieldGeometry, PinholeCamera, Pose, RobotId, RobotState, Side, Vec2, WorldState,
};
use robosoc_sim::{RefereeEvent, RefereeEventKind};
use robosoc_types::TrackedWorld;
use robosoc_types::{DetectionFrame, DetectionRobot};

/// Protobuf team of a side.
pub fn team(side: Side) -> i32 {
    match side {
        Side::Home => proto::Team::Home as i32,
        Side::Away => proto::Team::Away as i32,
    }
}

fn det_robot(r: &DetectionRobot) -> proto::DetectionRobot {
    proto::DetectionRobot {
        confidence: r.confidence,
        robot_id: r.robot_id,
        x: r.x,
        y: r.y,
        orientation: r.orientation,
        pixel_x: r.pixel_x,
        pixel_y: r.pixel_y,
        height: r.height,
    }
}

/// A detection frame as protobuf.
pub fn detection(d: &DetectionFrame) -> proto::DetectionFrame {
    proto::DetectionFrame {
        frame_number: d.frame_number,
        t_capture: d.t_capture,
        t_sent: d.t_sent,
        camera_id: d.camera_id,
        balls: d
            .balls
            .iter()
            .map(|b| proto::DetectionBall {
                confidence: b.confidence,
                area: b.area,
                x: b.x,
                y: b.y,
                z: b.z,
                pixel_x: b.pixel_x,
                pixel_y: b.pixel_y,
            })
            .collect(),
        robots_blue: d.robots_home.iter().map(det_robot).collect(),
        robots_yellow: d.robots_away.iter().map(det_robot).collect(),
        pixels_processed: d.pixels_processed,
    }
}

/// A log frame's detections as a vision detection frame (the inverse of [`detection`]).
pub fn detection_frame(d: &proto::DetectionFrame) -> DetectionFrame {
    let robot = |r: &proto::DetectionRobot| DetectionRobot {
        confidence: r.confidence,
        robot_id: r.robot_id,
        x: r.x,
        y: r.y,
        orientation: r.orientation,
        pixel_x: r.pixel_x,
        pixel_y: r.pixel_y,
        height: r.height,
    };
    DetectionFrame {
        frame_number: d.frame_number,
        t_capture: d.t_capture,
        t_sent: d.t_sent,
        camera_id: d.camera_id,
        balls: d
            .balls
            .iter()
            .map(|b| robosoc_types::DetectionBall {
                confidence: b.confidence,
                area: b.area,
                x: b.x,
                y: b.y,
                z: b.z,
                pixel_x: b.pixel_x,
                pixel_y: b.pixel_y,
            })
            .collect(),
        robots_home: d.robots_blue.iter().map(robot).collect(),
        robots_away: d.robots_yellow.iter().map(robot).collect(),
        pixels_processed: d.pixels_processed,
    }
}

/// Tracked robots and ball as protobuf.
pub fn tracked(t: &TrackedWorld) -> (Vec<proto::RobotState>, Option<proto::BallState>) {
    let robots = t
        .robots
        .iter()
        .map(|r| proto::RobotState {
            health: health(r.health) as i32,
            ..robot_state(r.id, r.pose, r.vel, r.omega, r.visible, r.missing_frames)
        })
        .collect();
    let ball = t.ball.map(|b| proto::BallState {
        x: b.pos.x,
        y: b.pos.y,
        vx: b.vel.x,
        vy: b.vel.y,
        visible: b.visible,
        missing_frames: b.missing_frames,
        health: health(b.health) as i32,
    });
    (robots, ball)
}

fn health(h: robosoc_types::TrackHealth) -> proto::TrackHealth {
    use robosoc_types::TrackHealth as H;
    match h {
        H::Tentative => proto::TrackHealth::Tentative,
        H::Tracking => proto::TrackHealth::Tracking,
        H::Coasting => proto::TrackHealth::Coasting,
        H::Lost => proto::TrackHealth::Lost,
    }
}

fn robot_state(
    id: RobotId,
    pose: Pose,
    vel: Vec2,
    omega: f64,
    visible: bool,
    missing_frames: u32,
) -> proto::RobotState {
    proto::RobotState {
        team: team(id.side),
        id: id.number as u32,
        x: pose.x,
        y: pose.y,
        theta: pose.theta,
        vx: vel.x,
        vy: vel.y,
        omega,
        visible,
        missing_frames,
        health: 0,
    }
}

fn truth_robot(r: &RobotState) -> proto::RobotState {
    robot_state(r.id, r.pose, r.vel, r.omega, true, 0)
}

/// Ground truth as protobuf.
pub fn truth(w: &WorldState) -> (Vec<proto::RobotState>, proto::BallState) {
    (
        w.robots.iter().map(truth_robot).collect(),
        proto::BallState {
            x: w.ball.pos.x,
            y: w.ball.pos.y,
            vx: w.ball.vel.x,
            vy: w.ball.vel.y,
            visible: true,
            missing_frames: 0,
            health: 0,
        },
    )
}

/// A referee event as protobuf.
pub fn event(e: &RefereeEvent, half: u32) -> proto::RefereeEvent {
    let mut p = proto::RefereeEvent {
        frame: e.frame,
        time: e.time,
        kind: e.name().to_string(),
        half,
        score_home: e.score.home,
        score_away: e.score.away,
        description: e.to_string(),
        ..Default::default()
    };
    match e.kind {
        RefereeEventKind::HalfStart { half, home_attack } => {
            p.half = half;
            p.home_attack = if home_attack == Direction::PositiveX {
                1
            } else {
                -1
            };
        }
        RefereeEventKind::KickOff { side } => p.team = team(side),
        RefereeEventKind::Goal { scorer, .. } => p.team = team(scorer),
        RefereeEventKind::FreeBall { mark } => {
            p.x = mark.x;
            p.y = mark.y;
        }
        RefereeEventKind::Penalty { kicker } | RefereeEventKind::GoalKick { kicker } => {
            p.team = team(kicker)
        }
        RefereeEventKind::HalfEnd { half } => p.half = half,
        RefereeEventKind::PlacementDone { .. } | RefereeEventKind::FullTime => {}
    }
    p
}

/// Field geometry as protobuf.
pub fn field(f: &FieldGeometry) -> proto::FieldGeometry {
    proto::FieldGeometry {
        name: f.name.clone(),
        length: f.length,
        width: f.width,
        goal_width: f.goal_width,
        goal_depth: f.goal_depth,
        corner: f.corner,
        goal_area_depth: f.goal_area_depth,
        goal_area_width: f.goal_area_width,
        penalty_area_depth: f.penalty_area_depth,
        penalty_area_width: f.penalty_area_width,
        penalty_mark_distance: f.penalty_mark_distance,
        centre_circle_radius: f.centre_circle_radius,
        free_ball_mark_x: f.free_ball_mark.x,
        free_ball_mark_y: f.free_ball_mark.y,
        line_width: f.line_width,
        wall_thickness: f.wall_thickness,
    }
}

/// Camera model as protobuf.
pub fn camera(c: &PinholeCamera) -> proto::CameraModel {
    proto::CameraModel {
        width: c.width,
        height: c.height,
        focal_px: c.focal_px,
        cx: c.cx,
        cy: c.cy,
        height_m: c.height_m,
        k1: c.k1,
        x0: c.x0,
    }
}

/// Field geometry from protobuf (the inverse of [`field`]; the wall height, not logged, is
/// the presets' 5 cm).
pub fn field_geometry(f: &proto::FieldGeometry) -> FieldGeometry {
    FieldGeometry {
        name: f.name.clone(),
        length: f.length,
        width: f.width,
        goal_width: f.goal_width,
        goal_depth: f.goal_depth,
        corner: f.corner,
        goal_area_depth: f.goal_area_depth,
        goal_area_width: f.goal_area_width,
        penalty_area_depth: f.penalty_area_depth,
        penalty_area_width: f.penalty_area_width,
        penalty_mark_distance: f.penalty_mark_distance,
        centre_circle_radius: f.centre_circle_radius,
        free_ball_mark: robosoc_geom::Vec2::new(f.free_ball_mark_x, f.free_ball_mark_y),
        line_width: f.line_width,
        wall_thickness: f.wall_thickness,
        wall_height: 0.05,
    }
}

/// Camera model from protobuf (the inverse of [`camera`]).
pub fn pinhole(c: &proto::CameraModel) -> PinholeCamera {
    PinholeCamera {
        width: c.width,
        height: c.height,
        focal_px: c.focal_px,
        cx: c.cx,
        cy: c.cy,
        height_m: c.height_m,
        k1: c.k1,
        x0: c.x0,
    }
}
