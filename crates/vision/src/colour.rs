//! A compact image-based vision stage: chromaticity colour classes in a 32³ RGB look-up table,
//! run-length + union-find connected components, and jacket pairing. It is the working
//! reference for `--vision camera`; the thesis's own colour spaces and tables (Table 3.1)
//! are separate systems behind the same [`Vision`] trait.

use robosoc_geom::{normalize_angle, PinholeCamera, Vec2};
use serde::{Deserialize, Serialize};

use crate::{DetectionBall, DetectionFrame, DetectionRobot, Vision, VisionInput};

/// Settings of the colour vision.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ColourVisionConfig {
    /// Largest chromaticity distance (r, g of r/(r+g+b)) to a class colour that still matches.
    pub max_chroma_distance: f64,
    /// Brightness range, relative to the class colour's, that still matches.
    pub brightness_range: [f64; 2],
    /// Smallest blob kept (px); thesis Fig 3.47 uses 8.
    pub min_area: u32,
    /// Largest distance between a team patch and its id patch (m).
    pub max_patch_separation: f64,
    /// Height of the jacket plane above the floor (m).
    pub robot_height: f64,
    /// Ball radius (m), the height of the ball centre.
    pub ball_radius: f64,
}

impl Default for ColourVisionConfig {
    fn default() -> Self {
        ColourVisionConfig {
            max_chroma_distance: 0.07,
            brightness_range: [0.35, 1.7],
            min_area: 8,
            max_patch_separation: 0.06,
            robot_height: 0.075,
            ball_radius: 0.0427 / 2.0,
        }
    }
}

impl ColourVisionConfig {
    /// Rejects unusable settings.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.max_chroma_distance > 0.0 && self.max_chroma_distance < 1.0) {
            return Err("vision.camera.max_chroma_distance must be within (0, 1)".into());
        }
        let [lo, hi] = self.brightness_range;
        if !(lo >= 0.0 && hi > lo) {
            return Err(
                "vision.camera.brightness_range must be [low, high] with low < high".into(),
            );
        }
        if self.max_patch_separation <= 0.0 {
            return Err("vision.camera.max_patch_separation must be positive".into());
        }
        Ok(())
    }
}

/// The colours the vision looks for.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct JacketColours {
    /// Home team patch.
    pub home_team: [u8; 3],
    /// Away team patch.
    pub away_team: [u8; 3],
    /// Id patch colour of robot number k.
    pub ids: Vec<[u8; 3]>,
    /// Ball.
    pub ball: [u8; 3],
    /// Area of one jacket patch (m²), for confidences.
    pub patch_area: f64,
    /// Angle added to atan2(C_id − C_team) to get the heading (rad).
    pub heading_offset: f64,
}

const NONE: u8 = u8::MAX;
const BALL: u8 = 0;
const HOME: u8 = 1;
const AWAY: u8 = 2;
const FIRST_ID: u8 = 3;

/// A connected patch of one colour class.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Blob {
    /// Colour class.
    pub class: u8,
    /// Area (px).
    pub area: u32,
    /// Centroid x (px), by moments [eq 3.1].
    pub cx: f64,
    /// Centroid y (px).
    pub cy: f64,
}

/// Chromaticity-LUT colour vision.
pub struct ColourVision {
    cfg: ColourVisionConfig,
    colours: JacketColours,
    lut: Vec<u8>,
    runs: Vec<Run>,
    blobs: Vec<Blob>,
}

#[derive(Clone, Copy)]
struct Run {
    row: u32,
    x0: u32,
    x1: u32,
    class: u8,
    parent: u32,
}

fn chroma(c: [f64; 3]) -> (f64, f64, f64) {
    let s = c[0] + c[1] + c[2];
    if s <= 0.0 {
        return (1.0 / 3.0, 1.0 / 3.0, 0.0);
    }
    (c[0] / s, c[1] / s, s)
}

impl ColourVision {
    /// Builds the look-up table for the given colours.
    pub fn new(cfg: ColourVisionConfig, colours: JacketColours) -> Result<Self, String> {
        cfg.validate()?;
        if colours.ids.is_empty() || colours.ids.len() > (NONE - FIRST_ID) as usize {
            return Err("vision needs 1..=250 id colours".into());
        }
        let mut classes = vec![colours.ball, colours.home_team, colours.away_team];
        classes.extend(colours.ids.iter().copied());
        let refs: Vec<(f64, f64, f64)> = classes
            .iter()
            .map(|c| chroma([c[0] as f64, c[1] as f64, c[2] as f64]))
            .collect();
        let mut lut = vec![NONE; 1 << 15];
        for (i, cell) in lut.iter_mut().enumerate() {
            let rgb = [
                ((i >> 10) & 31) as f64 * 8.0 + 4.0,
                ((i >> 5) & 31) as f64 * 8.0 + 4.0,
                (i & 31) as f64 * 8.0 + 4.0,
            ];
            let (r, g, s) = chroma(rgb);
            let mut best = (f64::MAX, NONE);
            for (k, &(rr, gg, ss)) in refs.iter().enumerate() {
                let d = (r - rr).hypot(g - gg);
                let rel = s / ss.max(1.0);
                if rel >= cfg.brightness_range[0] && rel <= cfg.brightness_range[1] && d < best.0 {
                    best = (d, k as u8);
                }
            }
            if best.0 <= cfg.max_chroma_distance {
                *cell = best.1;
            }
        }
        Ok(ColourVision {
            cfg,
            colours,
            lut,
            runs: Vec::new(),
            blobs: Vec::new(),
        })
    }

    fn find(&mut self, mut i: u32) -> u32 {
        while self.runs[i as usize].parent != i {
            let p = self.runs[i as usize].parent;
            self.runs[i as usize].parent = self.runs[p as usize].parent;
            i = p;
        }
        i
    }

    /// Segments an RGB8 image (row-major) into blobs of at least `min_area` pixels.
    pub fn segment(&mut self, rgb: &[u8], width: u32, height: u32) -> &[Blob] {
        self.runs.clear();
        self.blobs.clear();
        let w = width as usize;
        let mut prev_start = 0usize;
        for row in 0..height {
            let start = self.runs.len();
            let line = &rgb[row as usize * w * 3..(row as usize + 1) * w * 3];
            let mut x = 0usize;
            while x < w {
                let p = &line[x * 3..x * 3 + 3];
                let c = self.lut[((p[0] as usize >> 3) << 10)
                    | ((p[1] as usize >> 3) << 5)
                    | (p[2] as usize >> 3)];
                if c == NONE {
                    x += 1;
                    continue;
                }
                let x0 = x;
                x += 1;
                while x < w {
                    let p = &line[x * 3..x * 3 + 3];
                    let c2 = self.lut[((p[0] as usize >> 3) << 10)
                        | ((p[1] as usize >> 3) << 5)
                        | (p[2] as usize >> 3)];
                    if c2 != c {
                        break;
                    }
                    x += 1;
                }
                let id = self.runs.len() as u32;
                self.runs.push(Run {
                    row,
                    x0: x0 as u32,
                    x1: x as u32 - 1,
                    class: c,
                    parent: id,
                });
            }
            // Union with 4-connected runs of the same class on the previous row.
            let end = self.runs.len();
            let (mut i, mut j) = (prev_start, start);
            while i < start && j < end {
                let (a, b) = (self.runs[i], self.runs[j]);
                if a.x0 <= b.x1 && b.x0 <= a.x1 && a.class == b.class {
                    let (ra, rb) = (self.find(i as u32), self.find(j as u32));
                    if ra != rb {
                        let (lo, hi) = (ra.min(rb), ra.max(rb));
                        self.runs[hi as usize].parent = lo;
                    }
                }
                if a.x1 < b.x1 {
                    i += 1;
                } else {
                    j += 1;
                }
            }
            prev_start = start;
        }
        // Moments per component.
        let n = self.runs.len();
        let mut acc: Vec<(u64, f64, f64, u8)> = vec![(0, 0.0, 0.0, 0); n];
        for i in 0..n {
            let root = self.find(i as u32) as usize;
            let r = self.runs[i];
            let len = (r.x1 - r.x0 + 1) as u64;
            let a = &mut acc[root];
            a.0 += len;
            a.1 += (r.x0 + r.x1) as f64 * len as f64 / 2.0;
            a.2 += r.row as f64 * len as f64;
            a.3 = r.class;
        }
        for (i, &(area, sx, sy, class)) in acc.iter().enumerate() {
            if area >= self.cfg.min_area as u64 && self.runs[i].parent == i as u32 {
                self.blobs.push(Blob {
                    class,
                    area: area as u32,
                    cx: sx / area as f64,
                    cy: sy / area as f64,
                });
            }
        }
        &self.blobs
    }

    fn detect(&self, camera: &PinholeCamera, out: &mut DetectionFrame) {
        let h = self.cfg.robot_height;
        let px_per_m = camera.focal_px / (camera.height_m - h);
        let expected = (self.colours.patch_area * px_per_m * px_per_m).max(1.0);
        let ball_px =
            camera.focal_px / (camera.height_m - self.cfg.ball_radius) * self.cfg.ball_radius;
        let ball_expected = std::f64::consts::PI * ball_px * ball_px;
        let mut balls: Vec<&Blob> = self.blobs.iter().filter(|b| b.class == BALL).collect();
        balls.sort_by_key(|b| std::cmp::Reverse(b.area));
        for b in balls {
            let p = camera.pixel_to_plane([b.cx, b.cy], self.cfg.ball_radius);
            out.balls.push(DetectionBall {
                confidence: (b.area as f64 / ball_expected).min(1.0) as f32,
                area: b.area,
                x: p.x,
                y: p.y,
                z: self.cfg.ball_radius,
                pixel_x: b.cx as f32,
                pixel_y: b.cy as f32,
            });
        }
        let max_sep = self.cfg.max_patch_separation * px_per_m;
        for (team, list) in [(HOME, &mut out.robots_home), (AWAY, &mut out.robots_away)] {
            let mut pairs: Vec<(f64, usize, usize)> = Vec::new();
            for (ti, t) in self
                .blobs
                .iter()
                .enumerate()
                .filter(|(_, b)| b.class == team)
            {
                for (ii, id) in self
                    .blobs
                    .iter()
                    .enumerate()
                    .filter(|(_, b)| b.class >= FIRST_ID)
                {
                    let d = (t.cx - id.cx).hypot(t.cy - id.cy);
                    if d <= max_sep {
                        pairs.push((d, ti, ii));
                    }
                }
            }
            pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
            let mut used_t = vec![false; self.blobs.len()];
            let mut used_i = vec![false; self.blobs.len()];
            for (_, ti, ii) in pairs {
                if used_t[ti] || used_i[ii] {
                    continue;
                }
                used_t[ti] = true;
                used_i[ii] = true;
                let (t, id) = (self.blobs[ti], self.blobs[ii]);
                let pt = camera.pixel_to_plane([t.cx, t.cy], h);
                let pi = camera.pixel_to_plane([id.cx, id.cy], h);
                let mid = (pt + pi) * 0.5;
                let heading = normalize_angle((pi - pt).angle() + self.colours.heading_offset);
                let conf =
                    (t.area as f64 / expected).min(1.0) * (id.area as f64 / expected).min(1.0);
                let px = camera.project(Vec2::new(mid.x, mid.y), h);
                list.push(DetectionRobot {
                    confidence: conf as f32,
                    robot_id: Some((id.class - FIRST_ID) as u32),
                    x: mid.x,
                    y: mid.y,
                    orientation: Some(heading),
                    pixel_x: px[0] as f32,
                    pixel_y: px[1] as f32,
                    height: h,
                });
            }
            list.sort_by_key(|r| r.robot_id);
        }
    }
}

impl Vision for ColourVision {
    fn name(&self) -> &str {
        "camera"
    }

    fn needs_image(&self) -> bool {
        true
    }

    fn process(&mut self, input: &VisionInput<'_>) -> DetectionFrame {
        let mut out = DetectionFrame {
            frame_number: input.frame,
            t_capture: input.time,
            t_sent: input.time,
            camera_id: 0,
            ..DetectionFrame::default()
        };
        if let Some(img) = input.image {
            let (w, h) = img.dimensions();
            if w == input.camera.width && h == input.camera.height {
                self.segment(img.as_raw(), w, h);
                self.detect(input.camera, &mut out);
            }
        }
        out
    }
}
