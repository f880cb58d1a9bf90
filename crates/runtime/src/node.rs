//! A vision node of the distributed two-camera vision [thesis §3.8; spec `vision.md` §10]:
//! `robosoc vision node --camera 0|1`, a process of its own that sees one half of the field
//! plus the overlap band, tracks its whole view incrementally with the band always scanned, and
//! sends SSL-Vision frames with its camera id to the strategy server over UDP — on frames the
//! server feeds it (simulation, [`run_node`]) or on a real camera ([`run_real_node`]).

use robosoc_geom::Vec2;
use robosoc_league::node::{self, Msg, NodeControl};
use robosoc_league::{ssl, udp};
use robosoc_vision::merge::views;
use robosoc_vision::{DetectionFrame, Vision, VisionInput};
use serde::Serialize;
use std::net::{Ipv4Addr, SocketAddrV4, UdpSocket};
use std::time::{Duration, Instant};

use crate::config::MatchConfig;

/// What a vision node did.
#[derive(Debug, Clone, Default, Serialize)]
pub struct NodeSummary {
    /// Camera id.
    pub camera: u32,
    /// Frames processed.
    pub frames: u64,
    /// Frames that needed a whole-image scan (start-up, lost objects, server requests).
    pub full_scans: u64,
    /// Full-scan requests from the server.
    pub scan_requests: u64,
    /// Mean pixels classified per frame.
    pub mean_pixels: f64,
    /// Datagrams that did not decode.
    pub bad_packets: u64,
}

/// Settings of one vision node process.
#[derive(Debug, Clone)]
pub struct NodeOptions {
    /// Camera id (0 left, 1 right).
    pub camera: u32,
    /// The node's own address (feed and control arrive here).
    pub listen: SocketAddrV4,
    /// The strategy server's address.
    pub server: SocketAddrV4,
    /// Stop after this many frames (0: run until killed or silent).
    pub frames: u64,
    /// Exit when nothing arrives for this long (s), after the first feed.
    pub quit_after_silence: Option<f64>,
}

/// Runs a vision node: renders its camera's view of each fed world (simulation), finds the
/// objects with the incremental tracking + overlap-band scan, reports what lies in its
/// region to the server.
pub fn run_node(cfg: &MatchConfig, o: &NodeOptions) -> crate::Result<NodeSummary> {
    if o.camera > 1 {
        return Err("--camera must be 0 (left half) or 1 (right half)".into());
    }
    let ov = cfg.vision.nodes.overlap;
    if !(ov.is_finite() && ov > 0.0 && ov < 0.9) {
        return Err("vision.nodes.overlap must be within (0, 0.9)".into());
    }
    let field = cfg.field_geometry()?;
    let v = views(&field, cfg.vision.nodes.overlap, cfg.physics.robot.size)[o.camera as usize];
    let mut cam_cfg = cfg.camera.clone();
    cam_cfg.view_centre_x = v.centre_x;
    cam_cfg.view_length = v.length;
    let mut camera =
        crate::camera::camera_at(cfg, cam_cfg, cfg.seed.wrapping_add(o.camera as u64))?;
    let mut vision = crate::camera::camera_vision(cfg)?;
    let model = *camera.model();
    let h = cfg.camera.robot_height;
    let c0 = model.project(Vec2::new(-v.band, 0.0), h)[0]
        .floor()
        .max(0.0) as u32;
    let c1 = model.project(Vec2::new(v.band, 0.0), h)[0].ceil().max(0.0) as u32 + 1;
    vision.set_full_scan_band(Some((c0, c1.min(model.width))));
    let sock = udp::receiver(o.listen, Ipv4Addr::LOCALHOST, Duration::from_millis(50))
        .map_err(|e| format!("node socket {}: {e}", o.listen))?;
    let out =
        UdpSocket::bind((Ipv4Addr::UNSPECIFIED, 0)).map_err(|e| format!("node socket: {e}"))?;
    let mut image = image::RgbImage::new(model.width, model.height);
    let mut buf = vec![0u8; udp::MAX_DATAGRAM];
    let mut sum = NodeSummary {
        camera: o.camera,
        ..NodeSummary::default()
    };
    let mut previous: Option<robosoc_geom::WorldState> = None;
    let mut last = Instant::now();
    let mut started = false;
    let mut pixels = 0u64;
    let predictions: Vec<robosoc_vision::Prediction> = Vec::new();
    loop {
        if o.frames > 0 && sum.frames >= o.frames {
            break;
        }
        let got = udp::recv(&sock, &mut buf).map_err(|e| format!("node socket: {e}"))?;
        let Some((n, _)) = got else {
            if started
                && o.quit_after_silence
                    .is_some_and(|q| last.elapsed().as_secs_f64() > q)
            {
                break;
            }
            continue;
        };
        let world = match node::decode(&buf[..n]) {
            Ok(Msg::Feed(f)) => match node::world(&f) {
                Some(w) => w,
                None => {
                    sum.bad_packets += 1;
                    continue;
                }
            },
            Ok(Msg::Control(c)) => {
                if c.camera_id == o.camera {
                    vision.request_full_scans(c.full_scan_frames.min(600));
                    sum.scan_requests += 1;
                }
                continue;
            }
            Err(_) => {
                sum.bad_packets += 1;
                continue;
            }
        };
        started = true;
        last = Instant::now();
        if previous.as_ref().is_some_and(|p| p.frame >= world.frame) {
            // A new match (or a repeated frame): start tracking afresh.
            previous = None;
        }
        camera.render_into(&world, previous.as_ref(), &mut image);
        let before = vision.full_scans;
        let input = VisionInput {
            frame: world.frame,
            time: world.time,
            image: Some(&image),
            camera: &model,
            truth: &world,
            predictions: &predictions,
        };
        let mut det = vision.process(&input);
        sum.full_scans += vision.full_scans - before;
        pixels += det.pixels_processed;
        det.camera_id = o.camera;
        let inside = |x: f64| x >= v.x_min && x <= v.x_max;
        det.balls.retain(|b| inside(b.x));
        det.robots_home.retain(|r| inside(r.x));
        det.robots_away.retain(|r| inside(r.x));
        let bytes = ssl::encode(Some(ssl::detection_to_ssl(&det)), None);
        let _ = out.send_to(&bytes, o.server);
        sum.frames += 1;
        previous = Some(world);
    }
    sum.mean_pixels = pixels as f64 / sum.frames.max(1) as f64;
    Ok(sum)
}

/// A real node's camera: a video, image, image directory or V4L2 device, with the thresholds
/// and landmark calibration of `robosoc vision calibrate` (as `vision detect` uses them).
#[derive(Debug, Clone)]
pub struct RealSource {
    /// What `capture::open` reads.
    pub path: std::path::PathBuf,
    /// The colour thresholds file.
    pub thresholds: std::path::PathBuf,
    /// Landmarks (pixel ↔ field); without them, the default overhead calibration.
    pub landmarks: Option<std::path::PathBuf>,
    /// Field preset of the default calibration and of the views.
    pub field: String,
    /// Deliver frames at the source's rate (a live camera), not as fast as they decode.
    pub realtime: bool,
}

/// Runs a vision node on a real camera source: each frame is tracked incrementally with the
/// overlap band scanned fully, and what lies in this camera's region goes to the server as
/// an SSL-Vision detection frame with the node's camera id and frame count (so a strategy
/// server on `--vision ssl-vision:ADDR` merges the nodes as it merges SSL-Vision's cameras).
pub fn run_real_node(
    cfg: &MatchConfig,
    o: &NodeOptions,
    src: &RealSource,
) -> crate::Result<NodeSummary> {
    if o.camera > 1 {
        return Err("--camera must be 0 (left half) or 1 (right half)".into());
    }
    let ov = cfg.vision.nodes.overlap;
    if !(ov.is_finite() && ov > 0.0 && ov < 0.9) {
        return Err("vision.nodes.overlap must be within (0, 0.9)".into());
    }
    let th = robosoc_vision::files::ThresholdsFile::load(&src.thresholds)?;
    let mut source = robosoc_capture::open(&src.path)?;
    let (w, h) = source.size();
    let fps = source.fps().unwrap_or(60.0);
    let cal = match &src.landmarks {
        Some(p) => robosoc_vision::files::load_calibration(p, w, h)?,
        None => crate::camera::default_calibration(w, h, &src.field)?,
    };
    let field = robosoc_geom::FieldPreset::from_name(&src.field)
        .map_err(|e| e.to_string())?
        .geometry();
    let v = views(&field, ov, cfg.physics.robot.size)[o.camera as usize];
    let mut vision = th.vision(true)?;
    vision.set_region(th.region(&field, w, h)?);
    {
        use robosoc_vision::Projection;
        let hgt = cfg.camera.robot_height;
        let a = cal.project(Vec2::new(-v.band, 0.0), hgt)[0];
        let b = cal.project(Vec2::new(v.band, 0.0), hgt)[0];
        let (lo, hi) = (
            a.min(b).floor().max(0.0) as u32,
            a.max(b).ceil().max(0.0) as u32 + 1,
        );
        vision.set_full_scan_band(Some((lo.min(w), hi.min(w))));
    }
    let sock = udp::receiver(o.listen, Ipv4Addr::LOCALHOST, Duration::from_millis(1))
        .map_err(|e| format!("node socket {}: {e}", o.listen))?;
    sock.set_nonblocking(true)
        .map_err(|e| format!("node socket: {e}"))?;
    let out = udp::sender(o.server, Ipv4Addr::LOCALHOST)
        .map_err(|e| format!("node output {}: {e}", o.server))?;
    let mut buf = vec![0u8; udp::MAX_DATAGRAM];
    let mut sum = NodeSummary {
        camera: o.camera,
        ..NodeSummary::default()
    };
    let started = Instant::now();
    let mut pixels = 0u64;
    while o.frames == 0 || sum.frames < o.frames {
        // The server's requests, between frames.
        while let Ok(Some((n, _))) = udp::recv(&sock, &mut buf) {
            match node::decode(&buf[..n]) {
                Ok(Msg::Control(c)) if c.camera_id == o.camera => {
                    vision.request_full_scans(c.full_scan_frames.min(600));
                    sum.scan_requests += 1;
                }
                Ok(_) => {}
                Err(_) => sum.bad_packets += 1,
            }
        }
        let Some(img) = source.next_frame()? else {
            break;
        };
        if src.realtime {
            let due = started + Duration::from_secs_f64(sum.frames as f64 / fps);
            let now = Instant::now();
            if due > now {
                std::thread::sleep(due - now);
            }
        }
        let t = sum.frames as f64 / fps;
        let mut det = DetectionFrame {
            frame_number: sum.frames,
            t_capture: t,
            t_sent: t,
            camera_id: o.camera,
            ..DetectionFrame::default()
        };
        let before = vision.full_scans;
        vision.detect(img.as_raw(), w, h, &cal, &[], &mut det);
        sum.full_scans += vision.full_scans - before;
        pixels += vision.pixels_processed;
        let inside = |x: f64| x >= v.x_min && x <= v.x_max;
        det.balls.retain(|b| inside(b.x));
        det.robots_home.retain(|r| inside(r.x));
        det.robots_away.retain(|r| inside(r.x));
        let _ = udp::send(&out, &ssl::encode(Some(ssl::detection_to_ssl(&det)), None));
        sum.frames += 1;
    }
    sum.mean_pixels = pixels as f64 / sum.frames.max(1) as f64;
    Ok(sum)
}

/// Encodes a control message (for tools and tests).
pub fn control_bytes(camera: u32, frames: u32, frame: u64) -> Vec<u8> {
    node::encode(Msg::Control(NodeControl {
        camera_id: camera,
        full_scan_frames: frames,
        frame,
    }))
}
