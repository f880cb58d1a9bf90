//! SSL-Vision's protocol: `SSL_WrapperPacket` (detection + geometry) over UDP multicast,
//! default 224.5.23.2:10006 — our vision published so SSL-Vision clients can show it, and a
//! real SSL-Vision read as our vision source (`--vision ssl-vision:ADDR`).
//!
//! On the wire: millimetres, radians, pixels; robosoc's plain types are SI. robosoc's home
//! team wears blue jackets, so home ↔ `robots_blue` and away ↔ `robots_yellow`.

use crate::ecosystem::{
    SslDetectionBall, SslDetectionFrame, SslDetectionRobot, SslFieldCicularArc,
    SslFieldLineSegment, SslGeometryCameraCalibration, SslGeometryData, SslGeometryFieldSize,
    SslWrapperPacket, Vector2f,
};
use prost::Message;
use robosoc_geom::{FieldGeometry, PinholeCamera};
use robosoc_types::{DetectionBall, DetectionFrame, DetectionRobot};

/// The SSL-Vision default multicast group and port.
pub const DEFAULT_ADDR: &str = "224.5.23.2:10006";

const MM: f64 = 1000.0;

/// One robosoc detection frame as SSL-Vision's `SSL_DetectionFrame` (mm).
pub fn detection_to_ssl(d: &DetectionFrame) -> SslDetectionFrame {
    let robot = |r: &DetectionRobot| SslDetectionRobot {
        confidence: r.confidence,
        robot_id: r.robot_id,
        x: (r.x * MM) as f32,
        y: (r.y * MM) as f32,
        orientation: r.orientation.map(|o| o as f32),
        pixel_x: r.pixel_x,
        pixel_y: r.pixel_y,
        height: Some((r.height * MM) as f32),
    };
    SslDetectionFrame {
        // SSL-Vision's counter is 32 bits; it wraps after 2.3 years at 60 Hz.
        frame_number: d.frame_number as u32,
        t_capture: d.t_capture,
        t_sent: d.t_sent,
        camera_id: d.camera_id,
        balls: d
            .balls
            .iter()
            .map(|b| SslDetectionBall {
                confidence: b.confidence,
                area: Some(b.area),
                x: (b.x * MM) as f32,
                y: (b.y * MM) as f32,
                z: Some((b.z * MM) as f32),
                pixel_x: b.pixel_x,
                pixel_y: b.pixel_y,
            })
            .collect(),
        robots_yellow: d.robots_away.iter().map(robot).collect(),
        robots_blue: d.robots_home.iter().map(robot).collect(),
    }
}

/// Which jacket colour robosoc's home team is when reading an outside source.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum HomeColour {
    /// Home = blue (robosoc's own convention).
    Blue,
    /// Home = yellow.
    Yellow,
}

/// SSL-Vision's `SSL_DetectionFrame` as a robosoc detection frame (SI); values that are not
/// finite are dropped, so a corrupt sender cannot poison the tracker.
pub fn ssl_to_detection(f: &SslDetectionFrame, home: HomeColour) -> DetectionFrame {
    let finite = |v: &[f32]| v.iter().all(|x| x.is_finite());
    let robot = |r: &SslDetectionRobot| -> Option<DetectionRobot> {
        // Robot numbers beyond 255 name no robot robosoc can track.
        if !finite(&[r.x, r.y, r.confidence]) || r.robot_id.is_some_and(|i| i > 255) {
            return None;
        }
        Some(DetectionRobot {
            confidence: r.confidence,
            robot_id: r.robot_id,
            x: r.x as f64 / MM,
            y: r.y as f64 / MM,
            orientation: r
                .orientation
                .filter(|o| o.is_finite())
                .map(|o| robosoc_geom::normalize_angle(o as f64)),
            pixel_x: r.pixel_x,
            pixel_y: r.pixel_y,
            height: r.height.filter(|h| h.is_finite()).unwrap_or(0.0) as f64 / MM,
        })
    };
    let blue: Vec<DetectionRobot> = f.robots_blue.iter().filter_map(robot).collect();
    let yellow: Vec<DetectionRobot> = f.robots_yellow.iter().filter_map(robot).collect();
    let (robots_home, robots_away) = match home {
        HomeColour::Blue => (blue, yellow),
        HomeColour::Yellow => (yellow, blue),
    };
    DetectionFrame {
        frame_number: f.frame_number as u64,
        t_capture: if f.t_capture.is_finite() {
            f.t_capture
        } else {
            0.0
        },
        t_sent: if f.t_sent.is_finite() { f.t_sent } else { 0.0 },
        camera_id: f.camera_id,
        balls: f
            .balls
            .iter()
            .filter(|b| finite(&[b.x, b.y, b.confidence]))
            .map(|b| DetectionBall {
                confidence: b.confidence,
                area: b.area.unwrap_or(0),
                x: b.x as f64 / MM,
                y: b.y as f64 / MM,
                z: b.z.filter(|z| z.is_finite()).unwrap_or(0.0) as f64 / MM,
                pixel_x: b.pixel_x,
                pixel_y: b.pixel_y,
            })
            .collect(),
        robots_home,
        robots_away,
        pixels_processed: 0,
    }
}

fn v2(x: f64, y: f64) -> Vector2f {
    Vector2f {
        x: (x * MM) as f32,
        y: (y * MM) as f32,
    }
}

/// The field's geometry as `SSL_GeometryData` (mm), with its painted lines and the centre
/// circle, and a calibration record per camera.
pub fn geometry(field: &FieldGeometry, cameras: &[(u32, PinholeCamera, f64)]) -> SslGeometryData {
    let (hl, hw, t) = (field.half_length(), field.half_width(), field.line_width);
    let line = |name: &str, a: (f64, f64), b: (f64, f64)| SslFieldLineSegment {
        name: name.into(),
        p1: v2(a.0, a.1),
        p2: v2(b.0, b.1),
        thickness: (t * MM) as f32,
    };
    let mut lines = vec![
        line("TopTouchLine", (-hl, hw), (hl, hw)),
        line("BottomTouchLine", (-hl, -hw), (hl, -hw)),
        line("LeftGoalLine", (-hl, -hw), (-hl, hw)),
        line("RightGoalLine", (hl, -hw), (hl, hw)),
        line("HalfwayLine", (0.0, -hw), (0.0, hw)),
    ];
    let (gd, gw) = (field.goal_area_depth, field.goal_area_width / 2.0);
    for (side, s) in [("Left", -1.0), ("Right", 1.0)] {
        let x0 = s * hl;
        let x1 = s * (hl - gd);
        lines.push(line(&format!("{side}GoalAreaTop"), (x0, gw), (x1, gw)));
        lines.push(line(&format!("{side}GoalAreaBottom"), (x0, -gw), (x1, -gw)));
        lines.push(line(&format!("{side}GoalAreaFront"), (x1, -gw), (x1, gw)));
    }
    let arcs = vec![SslFieldCicularArc {
        name: "CenterCircle".into(),
        center: v2(0.0, 0.0),
        radius: (field.centre_circle_radius * MM) as f32,
        a1: 0.0,
        a2: std::f32::consts::TAU,
        thickness: (t * MM) as f32,
    }];
    SslGeometryData {
        field: SslGeometryFieldSize {
            field_length: (field.length * MM).round() as i32,
            field_width: (field.width * MM).round() as i32,
            goal_width: (field.goal_width * MM).round() as i32,
            goal_depth: (field.goal_depth * MM).round() as i32,
            boundary_width: (field.wall_thickness * MM).round() as i32,
            field_lines: lines,
            field_arcs: arcs,
        },
        calib: cameras
            .iter()
            .map(|&(id, c, x0)| SslGeometryCameraCalibration {
                camera_id: id,
                focal_length: c.focal_px as f32,
                principal_point_x: c.cx as f32,
                principal_point_y: c.cy as f32,
                distortion: c.k1 as f32,
                // Looking straight down: a half turn about x maps camera axes to the field's.
                q0: 1.0,
                q1: 0.0,
                q2: 0.0,
                q3: 0.0,
                tx: (-x0 * MM) as f32,
                ty: 0.0,
                tz: (c.height_m * MM) as f32,
                derived_camera_world_tx: Some((x0 * MM) as f32),
                derived_camera_world_ty: Some(0.0),
                derived_camera_world_tz: Some((c.height_m * MM) as f32),
            })
            .collect(),
    }
}

/// The field size an SSL geometry packet describes, applied to `base` (our markings and walls
/// stay; length, width and goal come from the packet). `None` for sizes that make no field.
pub fn field_from_geometry(g: &SslGeometryData, base: &FieldGeometry) -> Option<FieldGeometry> {
    let f = &g.field;
    let mut out = base.clone();
    out.name = "custom".into();
    out.length = f.field_length as f64 / MM;
    out.width = f.field_width as f64 / MM;
    out.goal_width = f.goal_width as f64 / MM;
    out.goal_depth = f.goal_depth as f64 / MM;
    out.validate().ok().map(|_| out)
}

/// A wrapper packet's bytes.
pub fn encode(detection: Option<SslDetectionFrame>, geometry: Option<SslGeometryData>) -> Vec<u8> {
    SslWrapperPacket {
        detection,
        geometry,
        source: None,
    }
    .encode_to_vec()
}

/// Decodes a datagram; a malformed one is an error message, never a panic.
pub fn decode(bytes: &[u8]) -> crate::Result<SslWrapperPacket> {
    SslWrapperPacket::decode(bytes).map_err(crate::Error::malformed("SSL_WrapperPacket"))
}
