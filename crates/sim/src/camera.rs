//! The synthetic overhead camera: a pinhole camera above the field centre, looking straight
//! down, with the error sources of spec `vision.md` §3.

use image::RgbImage;
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use robosoc_geom::{
    BallState, FieldGeometry, PinholeCamera, Pose, RobotId, Side, Vec2, WorldState,
};
use serde::{Deserialize, Serialize};

use crate::error::{invalid, Error};

/// An 8-bit RGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rgb(pub [u8; 3]);

impl Rgb {
    fn f(self) -> [f32; 3] {
        [self.0[0] as f32, self.0[1] as f32, self.0[2] as f32]
    }
}

/// Colours of everything the camera sees.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ColourConfig {
    /// Field floor (dark, as VSSS and MiroSot fields are black).
    pub floor: Rgb,
    /// Painted lines.
    pub line: Rgb,
    /// Top of the walls.
    pub wall: Rgb,
    /// Floor outside the walls.
    pub outside: Rgb,
    /// Robot body sides.
    pub robot_body: Rgb,
    /// Jacket background around the patches.
    pub jacket: Rgb,
    /// Team patch of the home team.
    pub home_team: Rgb,
    /// Team patch of the away team.
    pub away_team: Rgb,
    /// Robot-id patch colour by robot number.
    pub ids: Vec<Rgb>,
    /// Ball.
    pub ball: Rgb,
}

impl Default for ColourConfig {
    fn default() -> Self {
        ColourConfig {
            floor: Rgb([28, 28, 30]),
            line: Rgb([225, 225, 225]),
            wall: Rgb([150, 150, 150]),
            outside: Rgb([95, 85, 75]),
            robot_body: Rgb([45, 45, 48]),
            jacket: Rgb([15, 15, 15]),
            home_team: Rgb([30, 80, 235]),
            away_team: Rgb([245, 220, 30]),
            ids: vec![
                Rgb([40, 200, 60]),
                Rgb([230, 40, 200]),
                Rgb([30, 210, 230]),
                Rgb([130, 60, 225]),
                Rgb([215, 25, 40]),
            ],
            ball: Rgb([255, 125, 15]),
        }
    }
}

/// A rectangular colour patch on the jacket, in the robot's body frame (x forward, y left).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Patch {
    /// Patch centre (m).
    pub centre: Vec2,
    /// Patch extent along body x and y (m).
    pub size: Vec2,
}

/// Jacket layout: one team patch and one id patch side by side (thesis Fig 3.4/3.5).
///
/// The vision stage recovers the heading as the angle of the line from the team-patch centre to
/// the id-patch centre plus `heading_offset` (spec `vision.md` §4).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct JacketLayout {
    /// Team patch.
    pub team: Patch,
    /// Robot-id patch.
    pub id: Patch,
}

impl Default for JacketLayout {
    fn default() -> Self {
        // Team patch on the rear half, id patch on the front half: the joining line points along
        // the heading, so the heading offset is zero.
        JacketLayout {
            team: Patch {
                centre: Vec2::new(-0.0175, 0.0),
                size: Vec2::new(0.030, 0.065),
            },
            id: Patch {
                centre: Vec2::new(0.0175, 0.0),
                size: Vec2::new(0.030, 0.065),
            },
        }
    }
}

impl JacketLayout {
    /// The angle to add to atan2(C_id − C_team) to get the robot heading.
    pub fn heading_offset(&self) -> f64 {
        -(self.id.centre - self.team.centre).angle()
    }

    /// Body-frame midpoint of the two patch centres: the point vision reports as the position.
    pub fn midpoint(&self) -> Vec2 {
        (self.id.centre + self.team.centre) * 0.5
    }
}

/// Camera model and imperfections.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraConfig {
    /// Image width (px).
    pub width: u32,
    /// Image height (px).
    pub height: u32,
    /// Height of the lens above the floor (m).
    pub camera_height: f64,
    /// Floor visible beyond the walls on the tighter axis (m).
    pub margin: f64,
    /// Height of a robot's top face (m), where the jacket is.
    pub robot_height: f64,
    /// Per-pixel sensor noise, standard deviation in grey levels.
    pub noise_sigma: f64,
    /// Frame-to-frame brightness flicker, relative standard deviation.
    pub flicker: f64,
    /// Slow lighting change: relative brightness change per second of simulated time
    /// (e.g. -0.02 dims the scene by 2 % a second), for adaptive-threshold experiments.
    pub light_ramp: f64,
    /// Vignetting: relative loss of brightness at the image corners.
    pub vignetting: f64,
    /// Uneven light: relative brightness gradient from the left to the right edge.
    pub light_gradient: f64,
    /// Radial distortion coefficient k1 on the half-diagonal-normalised radius (negative =
    /// barrel); 0 disables it.
    pub barrel_k1: f64,
    /// Interlaced camera: even image rows (0, 2, …, the odd lines) are exposed one frame earlier
    /// than odd rows, so moving objects scatter between the fields.
    pub interlaced: bool,
    /// Motion blur: number of sub-exposures averaged (0 or 1 disables it).
    pub motion_blur_samples: u32,
    /// Shutter open time as a fraction of the frame period, for motion blur.
    pub exposure: f64,
    /// Colours.
    pub colours: ColourConfig,
    /// Jacket layout.
    pub jacket: JacketLayout,
    /// Field x (m) the camera hangs above: 0 over the centre; ±L/4 for the two cameras of
    /// the distributed set-up [§3.8].
    pub view_centre_x: f64,
    /// Length of field (m, along x) the view must cover, 0 for the whole field with its goals.
    pub view_length: f64,
}

impl Default for CameraConfig {
    fn default() -> Self {
        CameraConfig {
            width: 640,
            height: 480,
            camera_height: 2.0,
            margin: 0.03,
            robot_height: 0.075,
            noise_sigma: 3.0,
            flicker: 0.02,
            light_ramp: 0.0,
            vignetting: 0.20,
            light_gradient: 0.08,
            barrel_k1: 0.0,
            interlaced: false,
            motion_blur_samples: 0,
            exposure: 0.5,
            colours: ColourConfig::default(),
            jacket: JacketLayout::default(),
            view_centre_x: 0.0,
            view_length: 0.0,
        }
    }
}

impl CameraConfig {
    /// A camera with every imperfection switched off (exact rendering, for tests).
    pub fn ideal() -> Self {
        CameraConfig {
            noise_sigma: 0.0,
            flicker: 0.0,
            light_ramp: 0.0,
            vignetting: 0.0,
            light_gradient: 0.0,
            ..CameraConfig::default()
        }
    }

    /// Rejects settings the renderer cannot honour.
    pub fn validate(&self) -> Result<(), Error> {
        if self.width < 16 || self.height < 16 || self.width > 8192 || self.height > 8192 {
            return Err(Error::InvalidResolution {
                width: self.width,
                height: self.height,
            });
        }
        if !(self.camera_height.is_finite() && self.camera_height > self.robot_height + 0.1) {
            return Err(invalid(
                "camera.camera_height",
                "must be well above the robots",
            ));
        }
        for (name, v) in [
            ("noise_sigma", self.noise_sigma),
            ("flicker", self.flicker),
            ("vignetting", self.vignetting),
            ("margin", self.margin),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(invalid(
                    format!("camera.{name}"),
                    format!("must be >= 0, got {v}"),
                ));
            }
        }
        if self.vignetting >= 1.0 || self.light_gradient.abs() >= 1.0 {
            return Err(invalid(
                "camera.vignetting",
                "and camera.light_gradient must be below 1",
            ));
        }
        if !(-0.5..=0.5).contains(&self.barrel_k1) {
            return Err(invalid("camera.barrel_k1", "must be within -0.5..=0.5"));
        }
        if !(self.view_centre_x.is_finite()
            && self.view_length.is_finite()
            && self.view_length >= 0.0)
        {
            return Err(invalid(
                "camera.view_centre_x",
                "must be finite and camera.view_length >= 0",
            ));
        }
        if !(self.exposure > 0.0 && self.exposure <= 1.0) {
            return Err(invalid("camera.exposure", "must be within (0, 1]"));
        }
        if self.colours.ids.is_empty() {
            return Err(invalid("camera.colours.ids", "needs at least one colour"));
        }
        Ok(())
    }
}

/// Ground truth of one robot in one frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotTruth {
    /// Identity.
    pub id: RobotId,
    /// Exact pose on the floor.
    pub pose: Pose,
    /// Pixel projection of the jacket midpoint (the point vision measures).
    pub pixel: [f64; 2],
    /// Pixel projection of the team-patch centre.
    pub team_patch_pixel: [f64; 2],
    /// Pixel projection of the id-patch centre.
    pub id_patch_pixel: [f64; 2],
}

/// Ground truth carried by every rendered frame.
#[derive(Debug, Clone, PartialEq)]
pub struct FrameTruth {
    /// Frame number.
    pub frame: u64,
    /// Simulated time of the (latest) exposure (s).
    pub time: f64,
    /// Every robot.
    pub robots: Vec<RobotTruth>,
    /// The ball.
    pub ball: BallState,
    /// Pixel projection of the ball centre.
    pub ball_pixel: [f64; 2],
}

/// A rendered frame with its truth.
#[derive(Debug, Clone)]
pub struct CameraFrame {
    /// The image (row-major RGB8).
    pub image: RgbImage,
    /// What it shows, exactly.
    pub truth: FrameTruth,
}

/// The renderer. Static parts (floor, lines, walls, lighting) are drawn once, before the first
/// frame (a match whose vision needs no image never pays for them); each frame copies them,
/// draws robots and ball, and adds flicker and sensor noise.
pub struct Camera {
    cfg: CameraConfig,
    field: FieldGeometry,
    robot_size: f64,
    ball_radius: f64,
    model: PinholeCamera,
    background: Vec<u8>,
    gain: Vec<f32>,
    noise: Vec<i8>,
    /// For distortion: source pixel index (undistorted image) of every output pixel.
    remap: Option<Vec<u32>>,
    seed: u64,
    scratch: Vec<u8>,
    scratch2: Vec<u8>,
    accum: Vec<u16>,
    /// The static tables (gain, background, noise, remap) are built.
    built: bool,
}

const NOISE_TABLE: usize = 1 << 16;

impl Camera {
    /// Builds a camera for `field`, with robots of side `robot_size` and a ball of
    /// `ball_radius`; `seed` makes the noise reproducible.
    pub fn new(
        cfg: CameraConfig,
        field: &FieldGeometry,
        robot_size: f64,
        ball_radius: f64,
        seed: u64,
    ) -> Result<Self, Error> {
        cfg.validate()?;
        let (w, h) = (cfg.width as usize, cfg.height as usize);
        let extent_x = if cfg.view_length > 0.0 {
            cfg.view_length + 2.0 * cfg.margin
        } else {
            field.length + 2.0 * (field.goal_depth.max(field.wall_thickness) + cfg.margin)
        };
        let extent_y = field.width + 2.0 * (field.wall_thickness + cfg.margin);
        let focal =
            cfg.camera_height * ((w as f64 - 2.0) / extent_x).min((h as f64 - 2.0) / extent_y);
        let model = PinholeCamera {
            width: cfg.width,
            height: cfg.height,
            focal_px: focal,
            cx: (w as f64 - 1.0) / 2.0,
            cy: (h as f64 - 1.0) / 2.0,
            height_m: cfg.camera_height,
            k1: cfg.barrel_k1,
            x0: cfg.view_centre_x,
        };
        let cam = Camera {
            model,
            field: field.clone(),
            robot_size,
            ball_radius,
            background: Vec::new(),
            gain: Vec::new(),
            noise: Vec::new(),
            remap: None,
            seed,
            scratch: Vec::new(),
            scratch2: Vec::new(),
            accum: Vec::new(),
            built: false,
            cfg,
        };
        // Drawing the static scene at 640 × 480 takes about a quarter of a second: only a
        // camera that renders pays for it (an RL environment builds a match per episode).
        Ok(cam)
    }

    /// Draws the static scene and builds the noise and lens tables, once.
    fn ensure_built(&mut self) {
        if self.built {
            return;
        }
        let (w, h) = (self.cfg.width as usize, self.cfg.height as usize);
        self.background = vec![0; w * h * 3];
        self.gain = vec![1.0; w * h];
        self.scratch = vec![0; w * h * 3];
        self.build_gain();
        self.build_background();
        self.build_noise();
        self.build_remap();
        self.built = true;
    }

    /// The configuration.
    pub fn config(&self) -> &CameraConfig {
        &self.cfg
    }

    /// The projection model (for calibration and ideal vision).
    pub fn model(&self) -> &PinholeCamera {
        &self.model
    }

    /// Metres per pixel on the floor at the image centre.
    pub fn floor_scale(&self) -> f64 {
        self.model.floor_scale()
    }

    /// Projects a world point at height `z` (m) to pixel coordinates, including distortion.
    pub fn project(&self, p: Vec2, z: f64) -> [f64; 2] {
        self.model.project(p, z)
    }

    /// Back-projects a pixel onto the floor (z = 0), undoing the distortion.
    pub fn pixel_to_floor(&self, px: [f64; 2]) -> Vec2 {
        self.model.pixel_to_plane(px, 0.0)
    }

    fn half_diag(&self) -> f64 {
        self.model.cx.hypot(self.model.cy)
    }

    fn build_gain(&mut self) {
        let (w, h) = (self.cfg.width as usize, self.cfg.height as usize);
        let hd2 = self.half_diag().powi(2);
        for j in 0..h {
            for i in 0..w {
                let (dx, dy) = (i as f64 - self.model.cx, j as f64 - self.model.cy);
                let vig = 1.0 - self.cfg.vignetting * (dx * dx + dy * dy) / hd2;
                let grad = 1.0 + self.cfg.light_gradient * dx / self.model.cx.max(1.0) / 2.0;
                self.gain[j * w + i] = (vig * grad) as f32;
            }
        }
    }

    fn build_background(&mut self) {
        let (w, h) = (self.cfg.width as usize, self.cfg.height as usize);
        let f = &self.field;
        let c = &self.cfg.colours;
        let (hl, hw) = (f.half_length(), f.half_width());
        // Painted lines: segments and circles.
        let mut segs: Vec<(Vec2, Vec2)> = vec![(Vec2::new(0.0, -hw), Vec2::new(0.0, hw))];
        let outline = f.boundary();
        for i in 0..outline.len() {
            segs.push((outline[i], outline[(i + 1) % outline.len()]));
        }
        for sign in [-1.0, 1.0] {
            for (depth, width) in [
                (f.goal_area_depth, f.goal_area_width),
                (f.penalty_area_depth, f.penalty_area_width),
            ] {
                if depth <= 0.0 || width <= 0.0 {
                    continue;
                }
                let x0 = sign * hl;
                let x1 = sign * (hl - depth);
                let y = width / 2.0;
                segs.push((Vec2::new(x0, y), Vec2::new(x1, y)));
                segs.push((Vec2::new(x1, y), Vec2::new(x1, -y)));
                segs.push((Vec2::new(x1, -y), Vec2::new(x0, -y)));
            }
            // Goal line across the mouth.
            segs.push((
                Vec2::new(sign * hl, -f.goal_width / 2.0),
                Vec2::new(sign * hl, f.goal_width / 2.0),
            ));
        }
        // Marks: small crosses at the penalty and free-ball marks and the centre.
        let mut marks = vec![Vec2::ZERO, f.penalty_mark(true), f.penalty_mark(false)];
        for sx in [-1.0, 1.0] {
            for sy in [-1.0, 1.0] {
                marks.push(Vec2::new(sx * f.free_ball_mark.x, sy * f.free_ball_mark.y));
            }
        }
        for m in marks {
            let a = 0.015;
            segs.push((m - Vec2::new(a, 0.0), m + Vec2::new(a, 0.0)));
            segs.push((m - Vec2::new(0.0, a), m + Vec2::new(0.0, a)));
        }
        let circle_r = f.centre_circle_radius;
        let px_m = self.floor_scale();
        let half_line = f.line_width / 2.0;
        for j in 0..h {
            for i in 0..w {
                // The scene is drawn undistorted; distortion is a remap at the end.
                let sc = self.model.floor_scale();
                let p = Vec2::new(
                    (i as f64 - self.model.cx) * sc + self.model.x0,
                    -(j as f64 - self.model.cy) * sc,
                );
                let (base, line_cov) = if f.contains(p) {
                    let mut d = f64::INFINITY;
                    for &(a, b) in &segs {
                        d = d.min(dist_segment(p, a, b));
                    }
                    if circle_r > 0.0 {
                        d = d.min((p.norm() - circle_r).abs());
                    }
                    let cov = ((half_line - d) / px_m + 0.5).clamp(0.0, 1.0);
                    (c.floor.f(), cov as f32)
                } else {
                    let d = outline_distance(&outline, p);
                    let base = if d <= f.wall_thickness {
                        c.wall
                    } else {
                        c.outside
                    };
                    (base.f(), 0.0)
                };
                let g = self.gain[j * w + i];
                let lc = c.line.f();
                for k in 0..3 {
                    let v = base[k] * (1.0 - line_cov) + lc[k] * line_cov;
                    self.background[(j * w + i) * 3 + k] = (v * g).round().clamp(0.0, 255.0) as u8;
                }
            }
        }
    }

    fn build_noise(&mut self) {
        if self.cfg.noise_sigma <= 0.0 {
            return;
        }
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed ^ 0x006e_6f69_7365);
        let normal = Normal::new(0.0, self.cfg.noise_sigma).expect("sigma validated");
        let len = NOISE_TABLE + self.cfg.width as usize * 3;
        self.noise = (0..len)
            .map(|_| {
                let v: f64 = normal.sample(&mut rng);
                v.round().clamp(-127.0, 127.0) as i8
            })
            .collect();
    }

    fn build_remap(&mut self) {
        if self.cfg.barrel_k1 == 0.0 {
            return;
        }
        let (w, h) = (self.cfg.width as usize, self.cfg.height as usize);
        let mut map = Vec::with_capacity(w * h);
        for j in 0..h {
            for i in 0..w {
                let u = self.model.undistort([i as f64, j as f64]);
                let si = (u[0].round() as i64).clamp(0, w as i64 - 1) as usize;
                let sj = (u[1].round() as i64).clamp(0, h as i64 - 1) as usize;
                map.push((sj * w + si) as u32);
            }
        }
        self.remap = Some(map);
    }

    /// The exact truth for a world state.
    pub fn truth(&self, state: &WorldState) -> FrameTruth {
        let z = self.cfg.robot_height;
        let jacket = &self.cfg.jacket;
        FrameTruth {
            frame: state.frame,
            time: state.time,
            robots: state
                .robots
                .iter()
                .map(|r| RobotTruth {
                    id: r.id,
                    pose: r.pose,
                    pixel: self.project(r.pose.transform_point(jacket.midpoint()), z),
                    team_patch_pixel: self.project(r.pose.transform_point(jacket.team.centre), z),
                    id_patch_pixel: self.project(r.pose.transform_point(jacket.id.centre), z),
                })
                .collect(),
            ball: state.ball,
            ball_pixel: self.project(state.ball.pos, self.ball_radius),
        }
    }

    /// Renders `state`. `previous` (the state one frame earlier) is used by interlacing and
    /// motion blur; without it the frame is rendered as if nothing moved.
    pub fn render(&mut self, state: &WorldState, previous: Option<&WorldState>) -> CameraFrame {
        let mut image = RgbImage::new(self.cfg.width, self.cfg.height);
        let truth = self.render_into(state, previous, &mut image);
        CameraFrame { image, truth }
    }

    /// Renders into an existing image of the configured size (no allocation per frame).
    pub fn render_into(
        &mut self,
        state: &WorldState,
        previous: Option<&WorldState>,
        out: &mut RgbImage,
    ) -> FrameTruth {
        self.ensure_built();
        let (w, h) = (self.cfg.width as usize, self.cfg.height as usize);
        if out.width() != self.cfg.width || out.height() != self.cfg.height {
            *out = RgbImage::new(self.cfg.width, self.cfg.height);
        }
        let prev = previous.unwrap_or(state);
        let mut target = std::mem::take(&mut self.scratch);
        self.render_exposure(state, prev, &mut target);
        if self.cfg.interlaced {
            let mut early = std::mem::take(&mut self.scratch2);
            early.resize(w * h * 3, 0);
            // The earlier field: the state one frame before, blurred the same way.
            let before = previous.unwrap_or(state);
            self.render_exposure(before, before, &mut early);
            for j in (0..h).step_by(2) {
                let row = j * w * 3..(j + 1) * w * 3;
                target[row.clone()].copy_from_slice(&early[row]);
            }
            self.scratch2 = early;
        }
        let buf: &mut [u8] = out.as_mut();
        match &self.remap {
            Some(map) => {
                for (o, &s) in buf.chunks_exact_mut(3).zip(map.iter()) {
                    let s = s as usize * 3;
                    o.copy_from_slice(&target[s..s + 3]);
                }
            }
            None => buf.copy_from_slice(&target),
        }
        self.scratch = target;
        self.sensor(buf, state.frame, state.time);
        self.truth(state)
    }

    /// One exposure: with motion blur, the average of sub-exposures from `prev` to `state`.
    fn render_exposure(&mut self, state: &WorldState, prev: &WorldState, target: &mut [u8]) {
        let n = self.cfg.motion_blur_samples;
        if n <= 1 || std::ptr::eq(state, prev) {
            target.copy_from_slice(&self.background);
            self.draw_objects(state, target);
            return;
        }
        let len = target.len();
        let mut accum = std::mem::take(&mut self.accum);
        accum.clear();
        accum.resize(len, 0);
        let mut sub = state.clone();
        for k in 0..n {
            // Sub-exposures spread over the shutter time, ending at the frame instant.
            let t = 1.0 - self.cfg.exposure * (1.0 - k as f64 / (n - 1) as f64);
            lerp_state(prev, state, t, &mut sub);
            target.copy_from_slice(&self.background);
            self.draw_objects(&sub, target);
            for (a, &v) in accum.iter_mut().zip(target.iter()) {
                *a += v as u16;
            }
        }
        for (t, &a) in target.iter_mut().zip(accum.iter()) {
            *t = ((a as u32 + n / 2) / n) as u8;
        }
        self.accum = accum;
    }

    fn draw_objects(&self, state: &WorldState, buf: &mut [u8]) {
        let c = &self.cfg.colours;
        let hz = self.cfg.robot_height;
        let s = self.robot_size / 2.0;
        let corners = [
            Vec2::new(s, s),
            Vec2::new(-s, s),
            Vec2::new(-s, -s),
            Vec2::new(s, -s),
        ];
        // Sides first, for every robot: a top face (all at the same height, nearest the camera)
        // is never hidden by a neighbour's side faces, however closely they crowd.
        for r in &state.robots {
            let mut pts: Vec<[f64; 2]> = Vec::with_capacity(8);
            for &k in &corners {
                let p = r.pose.transform_point(k);
                pts.push(self.model.project_undistorted(p, 0.0));
                pts.push(self.model.project_undistorted(p, hz));
            }
            self.fill_convex(buf, &convex_hull(pts), c.robot_body, 1.0);
        }
        for r in &state.robots {
            let top: Vec<[f64; 2]> = corners
                .iter()
                .map(|&k| {
                    self.model
                        .project_undistorted(r.pose.transform_point(k), hz)
                })
                .collect();
            self.fill_convex(buf, &top, c.jacket, 1.0);
            let team = match r.id.side {
                Side::Home => c.home_team,
                Side::Away => c.away_team,
            };
            let id_col = c.ids[r.id.number as usize % c.ids.len()];
            for (patch, col) in [(self.cfg.jacket.team, team), (self.cfg.jacket.id, id_col)] {
                let (hx, hy) = (patch.size.x / 2.0, patch.size.y / 2.0);
                let quad: Vec<[f64; 2]> = [(hx, hy), (-hx, hy), (-hx, -hy), (hx, -hy)]
                    .iter()
                    .map(|&(x, y)| {
                        let local = patch.centre + Vec2::new(x, y);
                        self.model
                            .project_undistorted(r.pose.transform_point(local), hz)
                    })
                    .collect();
                self.fill_convex(buf, &quad, col, 1.0);
            }
        }
        self.draw_ball(buf, state.ball.pos);
    }

    fn draw_ball(&self, buf: &mut [u8], pos: Vec2) {
        let centre = self.model.project_undistorted(pos, self.ball_radius);
        // Apparent radius: the silhouette of a sphere seen from above is close to its equator.
        let r =
            self.ball_radius * self.model.focal_px / (self.cfg.camera_height - self.ball_radius);
        let w = self.cfg.width as i64;
        let h = self.cfg.height as i64;
        let x0 = ((centre[0] - r - 1.0).floor() as i64).max(0);
        let x1 = ((centre[0] + r + 1.0).ceil() as i64).min(w - 1);
        let y0 = ((centre[1] - r - 1.0).floor() as i64).max(0);
        let y1 = ((centre[1] + r + 1.0).ceil() as i64).min(h - 1);
        let col = self.cfg.colours.ball.f();
        for j in y0..=y1 {
            for i in x0..=x1 {
                let d = (i as f64 - centre[0]).hypot(j as f64 - centre[1]);
                let a = (r - d + 0.5).clamp(0.0, 1.0) as f32;
                if a <= 0.0 {
                    continue;
                }
                // Lit from above: brightest in the middle, darker towards the rim.
                let q = (d / r).min(1.0) as f32;
                let shade = 1.0 - 0.45 * q * q;
                self.blend(
                    buf,
                    i as usize,
                    j as usize,
                    [col[0] * shade, col[1] * shade, col[2] * shade],
                    a,
                );
            }
        }
    }

    #[inline]
    fn blend(&self, buf: &mut [u8], i: usize, j: usize, col: [f32; 3], a: f32) {
        let idx = j * self.cfg.width as usize + i;
        let g = self.gain[idx];
        let px = &mut buf[idx * 3..idx * 3 + 3];
        for k in 0..3 {
            let v = px[k] as f32 * (1.0 - a) + col[k] * g * a;
            px[k] = v.round().clamp(0.0, 255.0) as u8;
        }
    }

    /// Fills a convex polygon with analytic edge anti-aliasing (coverage from the signed distance
    /// of the pixel centre to the nearest edge).
    fn fill_convex(&self, buf: &mut [u8], poly: &[[f64; 2]], colour: Rgb, alpha: f32) {
        if poly.len() < 3 {
            return;
        }
        let area: f64 = (0..poly.len())
            .map(|i| {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                a[0] * b[1] - b[0] * a[1]
            })
            .sum();
        let orient = if area >= 0.0 { 1.0 } else { -1.0 };
        // Edge lines as (nx, ny, c): inside when nx*x + ny*y + c >= 0.
        let edges: Vec<[f64; 3]> = (0..poly.len())
            .filter_map(|i| {
                let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
                let len = dx.hypot(dy);
                if len < 1e-12 {
                    return None;
                }
                let (nx, ny) = (-dy / len * orient, dx / len * orient);
                Some([nx, ny, -(nx * a[0] + ny * a[1])])
            })
            .collect();
        let w = self.cfg.width as i64;
        let h = self.cfg.height as i64;
        let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
        for p in poly {
            x0 = x0.min(p[0]);
            x1 = x1.max(p[0]);
            y0 = y0.min(p[1]);
            y1 = y1.max(p[1]);
        }
        let x0 = ((x0 - 1.0).floor() as i64).max(0);
        let x1 = ((x1 + 1.0).ceil() as i64).min(w - 1);
        let y0 = ((y0 - 1.0).floor() as i64).max(0);
        let y1 = ((y1 + 1.0).ceil() as i64).min(h - 1);
        let col = colour.f();
        for j in y0..=y1 {
            for i in x0..=x1 {
                let (x, y) = (i as f64, j as f64);
                let mut d = f64::MAX;
                for e in &edges {
                    d = d.min(e[0] * x + e[1] * y + e[2]);
                }
                let a = ((d + 0.5).clamp(0.0, 1.0) as f32) * alpha;
                if a > 0.0 {
                    self.blend(buf, i as usize, j as usize, col, a);
                }
            }
        }
    }

    /// Brightness flicker and sensor noise, applied to the whole image.
    fn sensor(&self, buf: &mut [u8], frame: u64, time: f64) {
        if self.cfg.flicker == 0.0 && self.noise.is_empty() && self.cfg.light_ramp == 0.0 {
            return;
        }
        let mut rng =
            ChaCha8Rng::seed_from_u64(self.seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ frame);
        let ramp = (1.0 + self.cfg.light_ramp * time).clamp(0.1, 3.0);
        let g = if self.cfg.flicker > 0.0 {
            let n: f64 = Normal::new(0.0, self.cfg.flicker)
                .expect("validated")
                .sample(&mut rng);
            (1.0 + n).clamp(0.5, 1.5) * ramp
        } else {
            ramp
        };
        let gain = (g * 256.0).round() as i32;
        let row_len = self.cfg.width as usize * 3;
        for row in buf.chunks_exact_mut(row_len) {
            if self.noise.is_empty() {
                for p in row.iter_mut() {
                    *p = ((*p as i32 * gain + 128) >> 8).clamp(0, 255) as u8;
                }
            } else {
                let off = rng.random_range(0..NOISE_TABLE);
                let noise = &self.noise[off..off + row_len];
                for (p, &n) in row.iter_mut().zip(noise) {
                    *p = (((*p as i32 * gain + 128) >> 8) + n as i32).clamp(0, 255) as u8;
                }
            }
        }
    }
}

fn lerp_state(a: &WorldState, b: &WorldState, t: f64, out: &mut WorldState) {
    out.clone_from(b);
    out.time = a.time + (b.time - a.time) * t;
    for (o, (ra, rb)) in out.robots.iter_mut().zip(a.robots.iter().zip(&b.robots)) {
        let pa = ra.pose;
        let pb = rb.pose;
        let dth = robosoc_geom::angle_diff(pb.theta, pa.theta);
        o.pose = Pose::new(
            pa.x + (pb.x - pa.x) * t,
            pa.y + (pb.y - pa.y) * t,
            pa.theta + dth * t,
        );
    }
    out.ball.pos = a.ball.pos + (b.ball.pos - a.ball.pos) * t;
}

fn dist_segment(p: Vec2, a: Vec2, b: Vec2) -> f64 {
    let ab = b - a;
    let t = ((p - a).dot(ab) / ab.norm_sq()).clamp(0.0, 1.0);
    p.distance(a + ab * t)
}

fn outline_distance(outline: &[Vec2], p: Vec2) -> f64 {
    (0..outline.len())
        .map(|i| dist_segment(p, outline[i], outline[(i + 1) % outline.len()]))
        .fold(f64::INFINITY, f64::min)
}

/// Andrew's monotone chain; returns the hull counter-clockwise in pixel coordinates.
fn convex_hull(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(pts.len() * 2);
    for &p in &pts {
        while hull.len() >= 2 && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
            hull.pop();
        }
        hull.push(p);
    }
    let lower = hull.len() + 1;
    for &p in pts.iter().rev().skip(1) {
        while hull.len() >= lower && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0 {
            hull.pop();
        }
        hull.push(p);
    }
    hull.pop();
    hull
}

#[cfg(test)]
mod tests {
    use super::*;
    use robosoc_geom::FieldPreset;

    #[test]
    fn the_static_scene_is_drawn_at_the_first_frame_and_not_before() {
        // A match whose vision needs no image builds a camera it never renders: it must not
        // pay for the background (a quarter of a second at 640 × 480, once per RL episode).
        let field = FieldPreset::Vsss3v3.geometry();
        let mut cam = Camera::new(CameraConfig::default(), &field, 0.075, 0.02, 9).unwrap();
        assert!(!cam.built && cam.background.is_empty() && cam.gain.is_empty());
        assert!(cam.noise.is_empty() && cam.scratch.is_empty());
        let state = WorldState::default();
        let first = cam.render(&state, None).image;
        assert!(cam.built && cam.background.len() == first.as_raw().len());
        // Building late draws the same scene: a camera that renders at once, and one that
        // waited, give the same pixels.
        let mut other = Camera::new(CameraConfig::default(), &field, 0.075, 0.02, 9).unwrap();
        other.model();
        assert_eq!(other.render(&state, None).image, first);
        assert_eq!(cam.render(&state, None).image.len(), first.len());
    }
}
