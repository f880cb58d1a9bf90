//! The thesis's vision pipeline as one [`Vision`] stage (spec `vision.md` §4–9):
//! colour classification with one of the four systems of Table 3.1 → connected components →
//! area thresholding and merging → ball and jackets → field coordinates, with full or
//! incremental tracking [§3.5] and per-field processing of interlaced frames [§3.1.1].

use robosoc_geom::{normalize_angle, PinholeCamera, Side, Vec2};

use crate::calibrate::Calibration;
use crate::pattern::{rigid_fit, Pattern, PatternSpec};
use crate::region::Region;
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

use crate::error::{invalid, Error};
use crate::label::{self, filter_area, merge, Blob, LabelScratch, Labeller, Window};
use crate::lut::{thresholds_from_samples, ClassThresholds, ColourTable, Space, System};
use crate::{DetectionBall, DetectionFrame, DetectionRobot, Prediction, Vision, VisionInput};

/// Two robots of one team with one id: the better fit (higher confidence) keeps it, the others
/// are reported without an id — never merged, never both. Returns how many lost their id.
fn demote_duplicates(robots: &mut [DetectionRobot]) -> u64 {
    let mut lost = 0;
    for i in 0..robots.len() {
        let Some(id) = robots[i].robot_id else {
            continue;
        };
        let best = (0..robots.len())
            .filter(|&j| robots[j].robot_id == Some(id))
            .max_by(|&a, &b| {
                robots[a]
                    .confidence
                    .total_cmp(&robots[b].confidence)
                    .then(b.cmp(&a))
            });
        if best != Some(i) {
            robots[i].robot_id = None;
            lost += 1;
        }
    }
    lost
}

/// How an interlaced frame is read [§3.1.1].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum FieldMode {
    /// Process every row (a progressive camera, or accept the scattering).
    Frame,
    /// Process only the latest field (image rows 1, 3, …), mapping field rows back to frame
    /// rows: the thesis's 60 Hz per-field processing.
    LatestField,
}

/// Settings of the camera vision pipeline.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct CameraVisionConfig {
    /// Colour classifier (Table 3.1 system).
    pub system: System,
    /// Connected-component labeller.
    pub labeller: Labeller,
    /// Smallest blob kept (px) [Fig 3.47].
    pub min_area: u32,
    /// Same-class blobs whose bounding boxes are this close (px) are merged [§5.4]; off by
    /// default, because the boxes of rotated patches on touching robots overlap.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub merge_tolerance: Option<u32>,
    /// Largest distance between a team patch and its id patch (m).
    pub max_patch_separation: f64,
    /// Height of the jacket plane above the floor (m).
    pub robot_height: f64,
    /// Ball radius (m), the height of the ball centre.
    pub ball_radius: f64,
    /// Incremental tracking: search windows around predicted positions [§3.5].
    pub incremental: bool,
    /// Robot window side at 320 px image width (px). The thesis uses 20; with robots that fill
    /// 13 px and turn, 32 keeps a rotated jacket and a frame of motion inside.
    pub robot_window: u32,
    /// Ball window side at 320 px image width (px); the thesis uses 40.
    pub ball_window: u32,
    /// Extra window side per m/s of object speed (px at 320 px width).
    pub window_speed_gain: f64,
    /// Interlaced frame handling.
    pub field_mode: FieldMode,
    /// Explicit thresholds (class order: ball, home, away, id0, id1, …); derived from the jacket
    /// colours when absent.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub thresholds: Option<Vec<ClassThresholds>>,
    /// Relative widening of derived thresholds.
    pub threshold_margin: f64,
    /// Adaptive thresholds (the thesis's future work): follow slow lighting changes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub adaptive: Option<AdaptiveThresholds>,
    /// Blob area limits per class, `[min, max]` px, in class order (ball, home, away, id0, …):
    /// a blob outside its class's limits is dropped (a class without an entry keeps every blob
    /// of at least `min_area`). A lone lime blob the size of a field line is no id patch.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub area_limits: Vec<[u32; 2]>,
    /// A team patch with no id patch beside it is no robot (else it is reported without id
    /// or heading, as opponents wearing only a team patch are in some leagues).
    pub require_id: bool,
    /// The patterns robots wear (all are tried; the best fit wins); absent: the thesis jacket
    /// with the jacket colours' patch area and separation.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub patterns: Vec<PatternSpec>,
}

/// Online re-estimation of the class thresholds from the pixels of the objects found.
///
/// After every frame each class's box becomes its initial box scaled (about the colour space's
/// black point) by a gain that moves a step `rate` towards the luminance ratio observed in that
/// class's blobs; the gain stays within 1/(1 + max_drift) … 1 + max_drift, and a box never moves
/// onto another class's box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AdaptiveThresholds {
    /// Fraction of the way to the observed gain per frame.
    pub rate: f64,
    /// Bound on the gain: it stays within 1/(1 + max_drift) … 1 + max_drift.
    pub max_drift: f64,
}

impl Default for AdaptiveThresholds {
    fn default() -> Self {
        AdaptiveThresholds {
            rate: 0.1,
            max_drift: 2.0,
        }
    }
}

impl Default for CameraVisionConfig {
    fn default() -> Self {
        CameraVisionConfig {
            system: System::YuvPrime,
            labeller: Labeller::Runs,
            min_area: 8,
            merge_tolerance: None,
            max_patch_separation: 0.06,
            robot_height: 0.075,
            ball_radius: 0.0427 / 2.0,
            incremental: true,
            robot_window: 32,
            ball_window: 40,
            window_speed_gain: 12.0,
            field_mode: FieldMode::Frame,
            thresholds: None,
            threshold_margin: 0.15,
            adaptive: None,
            area_limits: Vec::new(),
            require_id: false,
            patterns: Vec::new(),
        }
    }
}

impl CameraVisionConfig {
    /// Rejects unusable settings.
    pub fn validate(&self) -> Result<(), Error> {
        if self.max_patch_separation <= 0.0 {
            return Err(invalid(
                "vision.camera.max_patch_separation",
                "must be positive",
            ));
        }
        if self.robot_window < 4 || self.ball_window < 4 {
            return Err(Error::WindowTooSmall {
                robot_window: self.robot_window,
                ball_window: self.ball_window,
            });
        }
        if !(self.threshold_margin >= 0.0 && self.threshold_margin < 5.0) {
            return Err(invalid(
                "vision.camera.threshold_margin",
                "must be within 0..5",
            ));
        }
        Ok(())
    }
}

/// The colours the vision looks for, as the camera renders them.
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
    /// Distance between the team-patch and id-patch centres (m).
    pub patch_separation: f64,
}

/// Class ids as produced by the classifier (1-based).
const BALL: u8 = 1;
const HOME: u8 = 2;
const AWAY: u8 = 3;

impl JacketColours {
    /// Thresholds covering each colour from 45 % to 130 % brightness (shading, vignetting,
    /// flicker) with ±12 grey levels of noise, in the system's colour space.
    pub fn derive_thresholds(&self, system: System, margin: f64) -> Vec<ClassThresholds> {
        self.derive_thresholds_for(system, margin, 0.45, 1.30)
    }

    /// Thresholds covering each colour from `lo` to `hi` times its brightness, ±12 grey levels.
    pub fn derive_thresholds_for(
        &self,
        system: System,
        margin: f64,
        lo: f64,
        hi: f64,
    ) -> Vec<ClassThresholds> {
        let mut named = vec![
            ("ball".to_string(), self.ball),
            ("home".into(), self.home_team),
            ("away".into(), self.away_team),
        ];
        for (k, c) in self.ids.iter().enumerate() {
            named.push((format!("id{k}"), *c));
        }
        named
            .into_iter()
            .map(|(name, c)| {
                let mut samples = Vec::new();
                for step in 0..=20 {
                    let s = lo + (hi - lo) * step as f64 / 20.0;
                    for n in [-12.0, 0.0, 12.0] {
                        for ch in 0..3 {
                            let mut p = [0u8; 3];
                            for k in 0..3 {
                                let v = c[k] as f64 * s + if k == ch { n } else { 0.0 };
                                p[k] = v.round().clamp(0.0, 255.0) as u8;
                            }
                            samples.push(p);
                        }
                    }
                }
                thresholds_from_samples(&name, system, samples, margin, 0.0).expect("samples")
            })
            .collect()
    }
}

/// Image ↔ field mapping used by the pipeline: the exact camera model (simulation) or a
/// landmark [`Calibration`] (real cameras).
pub trait Projection {
    /// Field point at height `z` (m) → pixel.
    fn project(&self, p: Vec2, z: f64) -> [f64; 2];
    /// Pixel → field point at height `z` (m).
    fn pixel_to_plane(&self, px: [f64; 2], z: f64) -> Vec2;
    /// Pixels per metre near the field centre for a plane at height `z`.
    fn px_per_m(&self, z: f64) -> f64 {
        let a = self.project(Vec2::ZERO, z);
        let b = self.project(Vec2::new(0.1, 0.0), z);
        (a[0] - b[0]).hypot(a[1] - b[1]) / 0.1
    }
}

impl Projection for PinholeCamera {
    fn project(&self, p: Vec2, z: f64) -> [f64; 2] {
        PinholeCamera::project(self, p, z)
    }
    fn pixel_to_plane(&self, px: [f64; 2], z: f64) -> Vec2 {
        PinholeCamera::pixel_to_plane(self, px, z)
    }
    fn px_per_m(&self, z: f64) -> f64 {
        self.focal_px / (self.height_m - z)
    }
}

impl Projection for Calibration {
    fn project(&self, p: Vec2, z: f64) -> [f64; 2] {
        self.field_to_pixel(p, z)
    }
    fn pixel_to_plane(&self, px: [f64; 2], z: f64) -> Vec2 {
        Calibration::pixel_to_plane(self, px, z)
    }
}

/// A pattern ready for fitting: its patch centres, areas and id table in class numbers.
#[derive(Debug, Clone)]
struct Compiled {
    pattern: Pattern,
    /// Team marker then id patches (m, robot frame).
    model: Vec<Vec2>,
    /// Their areas (m²).
    areas: Vec<f64>,
    /// Class sequence → id.
    table: BTreeMap<Vec<u8>, u32>,
    /// The classes each slot may have.
    slot_classes: Vec<Vec<u8>>,
    /// Largest residual accepted (m).
    gate: f64,
}

impl Compiled {
    fn new(pattern: Pattern, classes: &[String]) -> Result<Self, Error> {
        pattern.validate()?;
        let table = pattern.table(classes)?;
        let slots = pattern.patches.len();
        let mut slot_classes = vec![Vec::new(); slots];
        for seq in table.keys() {
            for (k, c) in seq.iter().enumerate() {
                if !slot_classes[k].contains(c) {
                    slot_classes[k].push(*c);
                }
            }
        }
        Ok(Compiled {
            model: std::iter::once(&pattern.team)
                .chain(&pattern.patches)
                .map(|p| p.centre())
                .collect(),
            areas: std::iter::once(&pattern.team)
                .chain(&pattern.patches)
                .map(|p| p.area())
                .collect(),
            gate: pattern.tolerance * pattern.min_spacing(),
            table,
            slot_classes,
            pattern,
        })
    }
}

/// One robot's pattern as fitted in the last frame (for drawing and reports).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PatternFit {
    /// Index of the pattern in [`CameraVision::patterns`].
    pub pattern: usize,
    /// The team.
    pub side: Side,
    /// The id read.
    pub robot_id: u32,
    /// The pattern's origin on the field (m).
    pub centre: Vec2,
    /// The pattern's +x direction on the field (rad); the heading adds its offset.
    pub rotation: f64,
    /// The fit's score, 0..1: blob areas against the patches' sizes times the centres' fit.
    pub score: f64,
    /// Largest distance of a blob centre from its patch's fitted centre (m).
    pub residual: f64,
}

/// One way of reading a robot's pattern from the blobs: the blobs (team first), its score.
struct Candidate {
    score: f64,
    blobs: Vec<usize>,
    fit: PatternFit,
}

/// Calls `each` with every choice of one blob per slot from `lists`, no blob twice, after the
/// blobs already in `choice`.
fn choose(lists: &[Vec<usize>], choice: &mut Vec<usize>, each: &mut dyn FnMut(&[usize])) {
    let k = choice.len() - 1;
    if k == lists.len() {
        each(choice);
        return;
    }
    for &i in &lists[k] {
        if !choice.contains(&i) {
            choice.push(i);
            choose(lists, choice, each);
            choice.pop();
        }
    }
}

/// The camera vision pipeline.
pub struct CameraVision {
    cfg: CameraVisionConfig,
    colours: JacketColours,
    table: ColourTable<u16>,
    classes: Vec<u8>,
    field: Vec<u8>,
    scratch: LabelScratch,
    blobs: Vec<Blob>,
    last: Vec<Prediction>,
    /// Thresholds as posted at start (the anchors of adaptation).
    initial: Vec<ClassThresholds>,
    /// Thresholds in use now.
    current: Vec<ClassThresholds>,
    /// Adaptive gain per class (1 = as calibrated).
    gain: Vec<f64>,
    /// Pixels classified in the last frame.
    pub pixels_processed: u64,
    /// Frames that needed a full scan (start-up or a lost object).
    pub full_scans: u64,
    /// Robots that lost their id because another robot of their team wore the same id and
    /// fitted its jacket better (two id colours in one class, a reflection).
    pub duplicate_ids: u64,
    /// Image columns `[x0, x1)` scanned fully every frame besides the tracking windows: the
    /// overlap band EFJI of the distributed set-up [§3.8, Fig 3.29].
    band: Option<(u32, u32)>,
    /// Frames still to scan whole, as the strategy server asked [§3.8 rule 2].
    forced: u32,
    /// Where objects may be (everywhere when absent).
    region: Option<Region>,
    /// Blobs of the last frame that the region or a class's area limits dropped.
    rejected: Vec<Blob>,
    /// The patterns robots wear.
    patterns: Vec<Compiled>,
    /// The patterns fitted in the last frame.
    fits: Vec<PatternFit>,
}

impl CameraVision {
    /// Scans image columns `[x0, x1)` fully every frame, whatever incremental tracking does
    /// elsewhere (the overlap band of two cameras [§3.8]); `None` turns it off.
    pub fn set_full_scan_band(&mut self, columns: Option<(u32, u32)>) {
        self.band = columns.filter(|(a, b)| b > a);
    }

    /// Scans the whole image for the next `frames` frames (the strategy server's request when
    /// both cameras have lost an object [§3.8 rule 2]).
    pub fn request_full_scans(&mut self, frames: u32) {
        self.forced = self.forced.max(frames);
    }

    /// Builds the pipeline and posts its colour tables.
    pub fn new(cfg: CameraVisionConfig, colours: JacketColours) -> Result<Self, Error> {
        cfg.validate()?;
        if colours.ids.is_empty() || colours.ids.len() > 13 {
            return Err(Error::IdColourCount(colours.ids.len()));
        }
        let thresholds = match &cfg.thresholds {
            Some(t) => t.clone(),
            None => colours.derive_thresholds(cfg.system, cfg.threshold_margin),
        };
        let mut table = ColourTable::new(cfg.system);
        table.post(&thresholds)?;
        let patterns = Self::compile(&cfg, &colours, &thresholds)?;
        Ok(CameraVision {
            patterns,
            fits: Vec::new(),
            gain: vec![1.0; thresholds.len()],
            initial: thresholds.clone(),
            current: thresholds,
            cfg,
            colours,
            table,
            classes: Vec::new(),
            field: Vec::new(),
            scratch: LabelScratch::default(),
            blobs: Vec::new(),
            last: Vec::new(),
            pixels_processed: 0,
            full_scans: 0,
            duplicate_ids: 0,
            band: None,
            forced: 0,
            region: None,
            rejected: Vec::new(),
        })
    }

    fn compile(
        cfg: &CameraVisionConfig,
        colours: &JacketColours,
        thresholds: &[ClassThresholds],
    ) -> Result<Vec<Compiled>, Error> {
        let names: Vec<String> = thresholds.iter().map(|t| t.name.clone()).collect();
        let patterns = if cfg.patterns.is_empty() {
            vec![Pattern::jacket(
                colours.patch_separation,
                colours.patch_area,
                colours.heading_offset,
            )]
        } else {
            cfg.patterns
                .iter()
                .map(PatternSpec::pattern)
                .collect::<Result<_, _>>()?
        };
        patterns
            .into_iter()
            .map(|p| Compiled::new(p, &names))
            .collect()
    }

    /// The patterns robots are looked for in.
    pub fn patterns(&self) -> Vec<&Pattern> {
        self.patterns.iter().map(|c| &c.pattern).collect()
    }

    /// The patterns fitted in the last frame.
    pub fn fits(&self) -> &[PatternFit] {
        &self.fits
    }

    /// Sets the region of interest: blobs centred outside it never become objects.
    pub fn set_region(&mut self, region: Option<Region>) {
        self.region = region;
    }

    /// The region of interest, if one is set.
    pub fn region(&self) -> Option<&Region> {
        self.region.as_ref()
    }

    /// The blobs of the last frame dropped by the region of interest or an area limit (for
    /// annotation: what the set-up rejected, and why it found nothing there).
    pub fn rejected(&self) -> &[Blob] {
        &self.rejected
    }

    /// Re-posts the colour tables with new thresholds (cheap enough to do every frame).
    pub fn set_thresholds(&mut self, t: &[ClassThresholds]) -> Result<(), Error> {
        let patterns = Self::compile(&self.cfg, &self.colours, t)?;
        self.table.post(t)?;
        self.patterns = patterns;
        self.initial = t.to_vec();
        self.current = t.to_vec();
        self.gain = vec![1.0; t.len()];
        Ok(())
    }

    /// The thresholds in use (they move when adaptation is on).
    pub fn thresholds(&self) -> &[ClassThresholds] {
        &self.current
    }

    fn adapt(&mut self, rgb: &[u8], width: u32, height_rows: u32) {
        let Some(a) = self.cfg.adaptive.clone() else {
            return;
        };
        let n = self.current.len();
        let mut sum = vec![[0f64; 3]; n];
        let mut count = vec![0u64; n];
        for b in &self.blobs {
            let k = (b.class - 1) as usize;
            if k >= n {
                continue;
            }
            for y in b.min_y..=b.max_y.min(height_rows - 1) {
                for x in b.min_x..=b.max_x {
                    let i = (y * width + x) as usize;
                    if self.classes[i] == b.class {
                        let c = self
                            .cfg
                            .system
                            .convert(rgb[i * 3], rgb[i * 3 + 1], rgb[i * 3 + 2]);
                        for ch in 0..3 {
                            sum[k][ch] += c[ch] as f64;
                        }
                        count[k] += 1;
                    }
                }
            }
        }
        // Light changes scale every channel about the space's black point (Y'U'V' is linear in
        // RGB; YUV's U and V are offset by 128), so each class box is the initial box scaled by
        // a per-class gain that follows the observed luminance.
        let black = match self.cfg.system.space() {
            Space::Yuv => [0.0, 128.0, 128.0],
            Space::YuvPrime => [0.0, 0.0, 0.0],
        };
        let (gmin, gmax) = (1.0 / (1.0 + a.max_drift), 1.0 + a.max_drift);
        let mut changed = false;
        for k in 0..n {
            if count[k] < 8 {
                continue;
            }
            let init = &self.initial[k];
            let c0 = (init.min[0] + init.max[0]) as f64 / 2.0;
            if c0 <= 0.0 {
                continue;
            }
            let observed = sum[k][0] / count[k] as f64 / c0;
            let g = (self.gain[k] + a.rate * (observed - self.gain[k])).clamp(gmin, gmax);
            let mut next = init.clone();
            for (ch, &b0) in black.iter().enumerate() {
                let (lo, hi) = (init.min[ch] as f64 - b0, init.max[ch] as f64 - b0);
                let (lo, hi) = ((lo * g).min(hi * g), (lo * g).max(hi * g));
                next.min[ch] = (lo + b0).floor() as i32;
                next.max[ch] = (hi + b0).ceil() as i32;
            }
            let overlaps = |t: &ClassThresholds, o: &ClassThresholds| {
                (0..3).all(|ch| t.min[ch] <= o.max[ch] && o.min[ch] <= t.max[ch])
            };
            // Never drift onto another class (unless the boxes overlapped from the start).
            let blocked = (0..n).any(|j| {
                j != k && overlaps(&next, &self.current[j]) && !overlaps(init, &self.initial[j])
            });
            if !blocked {
                self.gain[k] = g;
                if next != self.current[k] {
                    self.current[k] = next;
                    changed = true;
                }
            }
        }
        if changed {
            let _ = self.table.post(&self.current);
        }
    }

    /// The blobs found in the last frame (after area thresholding and merging).
    pub fn blobs(&self) -> &[Blob] {
        &self.blobs
    }

    fn classify(&mut self, rgb: &[u8], width: u32, win: Window) {
        for row in win.y..win.y + win.h {
            let start = (row * width + win.x) as usize;
            let end = start + win.w as usize;
            self.table
                .classify_row(&rgb[start * 3..end * 3], &mut self.classes[start..end]);
        }
        self.pixels_processed += win.area();
    }

    fn windows(&self, camera: &dyn Projection, width: u32, height: u32) -> Vec<Window> {
        let scale = width as f64 / 320.0;
        let mut wins: Vec<Window> = self
            .last
            .iter()
            .map(|p| {
                let (base, z) = match p.robot {
                    None => (self.cfg.ball_window, self.cfg.ball_radius),
                    Some(_) => (self.cfg.robot_window, self.cfg.robot_height),
                };
                let side = (base as f64 + self.cfg.window_speed_gain * p.speed) * scale;
                let c = camera.project(p.pos, z);
                Window::centred(
                    c[0],
                    c[1],
                    side.round() as u32,
                    side.round() as u32,
                    width,
                    height,
                )
            })
            .collect();
        if let Some((x0, x1)) = self.band {
            let x0 = x0.min(width);
            let x1 = x1.min(width);
            if x1 > x0 {
                wins.push(Window {
                    x: x0,
                    y: 0,
                    w: x1 - x0,
                    h: height,
                });
            }
        }
        // Overlapping windows become one, so no pixel is labelled twice.
        let mut merged = true;
        while merged {
            merged = false;
            'outer: for i in 0..wins.len() {
                for j in i + 1..wins.len() {
                    let (a, b) = (wins[i], wins[j]);
                    if a.x < b.x + b.w && b.x < a.x + a.w && a.y < b.y + b.h && b.y < a.y + a.h {
                        let x0 = a.x.min(b.x);
                        let y0 = a.y.min(b.y);
                        let x1 = (a.x + a.w).max(b.x + b.w);
                        let y1 = (a.y + a.h).max(b.y + b.h);
                        wins[i] = Window {
                            x: x0,
                            y: y0,
                            w: x1 - x0,
                            h: y1 - y0,
                        };
                        wins.swap_remove(j);
                        merged = true;
                        break 'outer;
                    }
                }
            }
        }
        wins
    }

    /// Runs classification and labelling over an RGB8 image; returns the blobs.
    pub fn segment(
        &mut self,
        rgb: &[u8],
        width: u32,
        height: u32,
        windows: Option<&[Window]>,
    ) -> &[Blob] {
        let n = (width * height) as usize;
        if self.classes.len() != n {
            self.classes = vec![0; n];
        }
        self.pixels_processed = 0;
        self.blobs.clear();
        let full = [Window::full(width, height)];
        let wins = windows.unwrap_or(&full);
        for &w in wins {
            self.classify(rgb, width, w);
            label::label(
                self.cfg.labeller,
                &self.classes,
                width,
                w,
                &mut self.scratch,
                &mut self.blobs,
            );
        }
        filter_area(&mut self.blobs, &[self.cfg.min_area]);
        if let Some(tol) = self.cfg.merge_tolerance {
            merge(&mut self.blobs, tol);
        }
        self.rejected.clear();
        if !self.cfg.area_limits.is_empty() {
            let limits = &self.cfg.area_limits;
            let rejected = &mut self.rejected;
            self.blobs.retain(|b| {
                let keep = limits
                    .get(b.class as usize - 1)
                    .is_none_or(|[lo, hi]| b.area >= *lo && b.area <= *hi);
                if !keep {
                    rejected.push(*b);
                }
                keep
            });
        }
        &self.blobs
    }

    /// Drops the blobs centred outside the region of interest (kept in `rejected`).
    fn apply_region(&mut self, camera: &dyn Projection, row_scale: f64, row_offset: f64) {
        let Some(region) = &self.region else {
            return;
        };
        let (ball_z, robot_z) = (self.cfg.ball_radius, self.cfg.robot_height);
        let rejected = &mut self.rejected;
        self.blobs.retain(|b| {
            let px = [b.cx(), b.cy() * row_scale + row_offset];
            let z = if b.class == BALL { ball_z } else { robot_z };
            let keep = region.contains(px, camera.pixel_to_plane(px, z));
            if !keep {
                rejected.push(*b);
            }
            keep
        });
    }

    /// Turns the current blobs into detections; returns how many robots lost their id to a
    /// better-fitting robot of the same team and id.
    fn objects(
        &mut self,
        camera: &dyn Projection,
        out: &mut DetectionFrame,
        row_scale: f64,
        row_offset: f64,
    ) -> u64 {
        let to_px = |b: &Blob| [b.cx(), b.cy() * row_scale + row_offset];
        let h = self.cfg.robot_height;
        let px_per_m = camera.px_per_m(h);
        let area_scale = 1.0 / row_scale;
        let ball_px = camera.px_per_m(self.cfg.ball_radius) * self.cfg.ball_radius;
        let ball_expected = std::f64::consts::PI * ball_px * ball_px * area_scale;
        let mut balls: Vec<&Blob> = self.blobs.iter().filter(|b| b.class == BALL).collect();
        balls.sort_by_key(|b| std::cmp::Reverse(b.area));
        for b in balls {
            let px = to_px(b);
            let p = camera.pixel_to_plane(px, self.cfg.ball_radius);
            out.balls.push(DetectionBall {
                confidence: (b.area as f64 / ball_expected).min(1.0) as f32,
                area: b.area,
                x: p.x,
                y: p.y,
                z: self.cfg.ball_radius,
                pixel_x: px[0] as f32,
                pixel_y: px[1] as f32,
            });
        }
        // Both teams wear the same id colours, so fit globally: every blob belongs to at most
        // one robot of either team. In a scrum a neighbour's patch can be nearer than the
        // robot's own: every pattern is fitted to every nearby choice of id blobs spaced like
        // its patches, and the best scores are taken first.
        let pts: Vec<Vec2> = self
            .blobs
            .iter()
            .map(|b| camera.pixel_to_plane(to_px(b), h))
            .collect();
        let px2 = px_per_m * px_per_m * area_scale;
        let area_fit = |b: &Blob, m2: f64| {
            let r = b.area as f64 / (m2 * px2).max(1.0);
            r.min(1.0 / r)
        };
        let max_sep = self.cfg.max_patch_separation;
        let mut cands: Vec<Candidate> = Vec::new();
        for (ti, t) in self.blobs.iter().enumerate() {
            if t.class != HOME && t.class != AWAY {
                continue;
            }
            for (pi, c) in self.patterns.iter().enumerate() {
                let lists: Vec<Vec<usize>> = c
                    .slot_classes
                    .iter()
                    .enumerate()
                    .map(|(k, classes)| {
                        let want = c.model[0].distance(c.model[k + 1]);
                        (0..self.blobs.len())
                            .filter(|&i| {
                                let d = pts[ti].distance(pts[i]);
                                classes.contains(&self.blobs[i].class)
                                    && d <= max_sep
                                    && (d - want).abs() <= 2.0 * c.gate
                            })
                            .collect()
                    })
                    .collect();
                let mut choice = vec![ti];
                let mut each = |choice: &[usize]| {
                    let seq: Vec<u8> = choice[1..].iter().map(|&i| self.blobs[i].class).collect();
                    let Some(&id) = c.table.get(&seq) else {
                        return;
                    };
                    let seen: Vec<Vec2> = choice.iter().map(|&i| pts[i]).collect();
                    let (centre, rotation, res) = rigid_fit(&c.model, &seen);
                    let worst = res.iter().fold(0.0f64, |a, &r| a.max(r));
                    if worst > c.gate {
                        return;
                    }
                    let n = choice.len() as f64;
                    let s = c.gate / 2.0;
                    let fit = (-res.iter().map(|r| r * r).sum::<f64>() / (2.0 * n * s * s)).exp();
                    let area = choice
                        .iter()
                        .zip(&c.areas)
                        .map(|(&i, &a)| area_fit(&self.blobs[i], a).ln())
                        .sum::<f64>()
                        / n;
                    cands.push(Candidate {
                        score: fit * area.exp(),
                        blobs: choice.to_vec(),
                        fit: PatternFit {
                            pattern: pi,
                            side: if t.class == HOME {
                                Side::Home
                            } else {
                                Side::Away
                            },
                            robot_id: id,
                            centre,
                            rotation,
                            score: 0.0,
                            residual: worst,
                        },
                    });
                };
                choose(&lists, &mut choice, &mut each);
            }
        }
        cands.sort_by(|a, b| b.score.total_cmp(&a.score).then(a.blobs.cmp(&b.blobs)));
        let mut used = vec![false; self.blobs.len()];
        let mut fits = Vec::new();
        for cand in cands {
            if cand.blobs.iter().any(|&i| used[i]) {
                continue;
            }
            for &i in &cand.blobs {
                used[i] = true;
            }
            let mut f = cand.fit;
            f.score = cand.score;
            let offset = self.patterns[f.pattern]
                .pattern
                .heading_offset_deg
                .to_radians();
            let px = camera.project(f.centre, h);
            let det = DetectionRobot {
                confidence: f.score as f32,
                robot_id: Some(f.robot_id),
                x: f.centre.x,
                y: f.centre.y,
                orientation: Some(normalize_angle(f.rotation + offset)),
                pixel_x: px[0] as f32,
                pixel_y: px[1] as f32,
                height: h,
            };
            match f.side {
                Side::Home => out.robots_home.push(det),
                Side::Away => out.robots_away.push(det),
            }
            fits.push(f);
        }
        // Robots wearing only a team patch (opponents in many leagues): position without
        // identity or heading; the tracker keeps their labels consistent.
        let team_area = self
            .patterns
            .iter()
            .map(|c| c.areas[0])
            .fold(f64::INFINITY, f64::min);
        let expected = (team_area * px2).max(1.0);
        for (ti, t) in self.blobs.iter().enumerate() {
            if used[ti]
                || self.cfg.require_id
                || !(t.class == HOME || t.class == AWAY)
                || (t.area as f64) < 0.5 * expected
            {
                continue;
            }
            let p = pts[ti];
            let det = DetectionRobot {
                confidence: area_fit(t, team_area) as f32 * 0.5,
                robot_id: None,
                x: p.x,
                y: p.y,
                orientation: None,
                pixel_x: to_px(t)[0] as f32,
                pixel_y: to_px(t)[1] as f32,
                height: h,
            };
            if t.class == HOME {
                out.robots_home.push(det);
            } else {
                out.robots_away.push(det);
            }
        }
        self.fits = fits;
        let duplicates =
            demote_duplicates(&mut out.robots_home) + demote_duplicates(&mut out.robots_away);
        out.robots_home.sort_by_key(|r| r.robot_id);
        out.robots_away.sort_by_key(|r| r.robot_id);
        duplicates
    }

    /// Processes one image: classification, labelling, objects.
    pub fn detect(
        &mut self,
        rgb: &[u8],
        width: u32,
        height: u32,
        camera: &dyn Projection,
        predictions: &[Prediction],
        out: &mut DetectionFrame,
    ) {
        match self.cfg.field_mode {
            FieldMode::Frame => {
                self.detect_in(rgb, width, height, camera, predictions, out, 1.0, 0.0)
            }
            FieldMode::LatestField => {
                self.detect_field(rgb, width, height, 1, camera, predictions, out)
            }
        }
    }

    /// Processes one field of an interlaced frame: `parity` 0 takes image rows 0, 2, 4, … (the
    /// odd lines, exposed first), 1 takes rows 1, 3, 5, …; field row k maps back to frame row
    /// 2k + parity, so both fields report positions in frame coordinates [§3.1.1].
    #[allow(clippy::too_many_arguments)]
    pub fn detect_field(
        &mut self,
        rgb: &[u8],
        width: u32,
        height: u32,
        parity: u32,
        camera: &dyn Projection,
        predictions: &[Prediction],
        out: &mut DetectionFrame,
    ) {
        let row = width as usize * 3;
        let mut field = std::mem::take(&mut self.field);
        field.clear();
        for r in (parity as usize..height as usize).step_by(2) {
            field.extend_from_slice(&rgb[r * row..(r + 1) * row]);
        }
        let rows = (height - parity).div_ceil(2);
        self.detect_in(
            &field,
            width,
            rows,
            camera,
            predictions,
            out,
            2.0,
            parity as f64,
        );
        self.field = field;
    }

    /// Both fields of an interlaced frame as two samples 1/60 s apart: (earlier, later).
    pub fn detect_fields(
        &mut self,
        rgb: &[u8],
        width: u32,
        height: u32,
        camera: &dyn Projection,
    ) -> (DetectionFrame, DetectionFrame) {
        let mut early = DetectionFrame::default();
        let mut late = DetectionFrame::default();
        self.detect_field(rgb, width, height, 0, camera, &[], &mut early);
        self.detect_field(rgb, width, height, 1, camera, &[], &mut late);
        (early, late)
    }

    #[allow(clippy::too_many_arguments)]
    fn detect_in(
        &mut self,
        img: &[u8],
        width: u32,
        height: u32,
        camera: &dyn Projection,
        predictions: &[Prediction],
        out: &mut DetectionFrame,
        row_scale: f64,
        row_offset: f64,
    ) {
        if !predictions.is_empty() {
            self.last = predictions.to_vec();
        }
        let forced = self.forced > 0;
        self.forced = self.forced.saturating_sub(1);
        let incremental =
            self.cfg.incremental && !forced && !self.last.is_empty() && row_scale == 1.0;
        if incremental {
            let wins = self.windows(camera, width, height);
            self.segment(img, width, height, Some(&wins));
            // A blob cut by a window edge has a wrong centroid: look at the whole image instead.
            let cut = self.blobs.iter().any(|b| {
                wins.iter().any(|w| {
                    let inside = b.min_x >= w.x
                        && b.max_x < w.x + w.w
                        && b.min_y >= w.y
                        && b.max_y < w.y + w.h;
                    inside
                        && ((b.min_x == w.x && w.x > 0)
                            || (b.max_x + 1 == w.x + w.w && w.x + w.w < width)
                            || (b.min_y == w.y && w.y > 0)
                            || (b.max_y + 1 == w.y + w.h && w.y + w.h < height))
                })
            });
            self.apply_region(camera, row_scale, row_offset);
            let dup = self.objects(camera, out, row_scale, row_offset);
            let found = out.balls.len().min(1) + out.robots_home.len() + out.robots_away.len();
            if !cut && found >= self.last.len() {
                self.duplicate_ids += dup;
                self.remember(out);
                self.adapt(img, width, height);
                return;
            }
            out.balls.clear();
            out.robots_home.clear();
            out.robots_away.clear();
        }
        // Full tracking: start-up, lost object, or incremental tracking off.
        let processed = if incremental {
            self.pixels_processed
        } else {
            0
        };
        self.segment(img, width, height, None);
        self.pixels_processed += processed;
        self.full_scans += 1;
        self.apply_region(camera, row_scale, row_offset);
        self.duplicate_ids += self.objects(camera, out, row_scale, row_offset);
        self.remember(out);
        self.adapt(img, width, height);
    }

    /// Keeps this frame's detections as the centres of the next frame's windows.
    fn remember(&mut self, out: &DetectionFrame) {
        let mut next: Vec<Prediction> = Vec::new();
        if let Some(b) = out.balls.first() {
            next.push(Prediction {
                robot: None,
                pos: Vec2::new(b.x, b.y),
                speed: 0.0,
            });
        }
        for (side, list) in [
            (Side::Home, &out.robots_home),
            (Side::Away, &out.robots_away),
        ] {
            for r in list {
                let speed = self
                    .last
                    .iter()
                    .find(|p| p.robot == r.robot_id.map(|i| (side, i)))
                    .map_or(0.0, |p| p.speed);
                next.push(Prediction {
                    robot: r.robot_id.map(|i| (side, i)),
                    pos: Vec2::new(r.x, r.y),
                    speed,
                });
            }
        }
        self.last = next;
    }
}

impl Vision for CameraVision {
    fn name(&self) -> &str {
        "camera"
    }

    fn colour_thresholds(&self) -> Vec<ClassThresholds> {
        self.thresholds().to_vec()
    }

    fn set_colour_thresholds(&mut self, t: &[ClassThresholds]) -> Result<(), Error> {
        if t.len() != self.thresholds().len()
            || t.iter()
                .zip(self.thresholds())
                .any(|(a, b)| a.name != b.name)
        {
            return Err(Error::ClassesChangedLive);
        }
        if let Some(c) = t.iter().find(|c| (0..3).any(|k| c.min[k] > c.max[k])) {
            return Err(Error::InvertedThresholds {
                class: c.name.clone(),
            });
        }
        self.set_thresholds(t)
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
                self.detect(
                    img.as_raw(),
                    w,
                    h,
                    input.camera,
                    input.predictions,
                    &mut out,
                );
            }
        }
        out.pixels_processed = self.pixels_processed;
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::test_support::{colours, WIDE};

    const CAM: PinholeCamera = PinholeCamera {
        width: 64,
        height: 48,
        focal_px: 40.0,
        cx: 31.5,
        cy: 23.5,
        height_m: 2.0,
        k1: 0.0,
        x0: 0.0,
    };

    /// A dark frame with an orange disc at brightness `b`.
    fn frame(b: f64) -> Vec<u8> {
        let mut img = vec![20u8; 64 * 48 * 3];
        for y in 0..48 {
            for x in 0..64 {
                if ((x as f64 - 20.0).powi(2) + (y as f64 - 20.0).powi(2)).sqrt() < 5.0 {
                    let i = (y * 64 + x) * 3;
                    for (k, c) in [255.0, 125.0, 15.0].iter().enumerate() {
                        img[i + k] = (c * b).round() as u8;
                    }
                }
            }
        }
        img
    }

    /// A dark 320 × 240 frame with rectangles `(x0, y0, w, h, colour)` painted on it.
    fn painted(rects: &[(usize, usize, usize, usize, [u8; 3])]) -> Vec<u8> {
        let mut img = vec![20u8; 320 * 240 * 3];
        for &(x0, y0, w, h, c) in rects {
            for y in y0..y0 + h {
                for x in x0..x0 + w {
                    img[(y * 320 + x) * 3..(y * 320 + x) * 3 + 3].copy_from_slice(&c);
                }
            }
        }
        img
    }

    /// A jacket (team patch and id patch side by side) with its team patch at `(x, y)`.
    fn jacket(x: usize, y: usize) -> [(usize, usize, usize, usize, [u8; 3]); 2] {
        let c = colours();
        [(x, y, 3, 7, c.home_team), (x + 4, y, 3, 7, c.ids[0])]
    }

    fn wide_vision(cfg: CameraVisionConfig) -> CameraVision {
        let c = colours();
        let cfg = CameraVisionConfig {
            incremental: false,
            thresholds: Some(c.derive_thresholds_for(System::YuvPrime, 0.15, 0.8, 1.25)),
            ..cfg
        };
        CameraVision::new(cfg, c).unwrap()
    }

    /// Issue 17's ghosts: a jacket-coloured pattern outside the field (lime clutter beyond the
    /// walls in a real recording) is a robot until a region of interest keeps objects to the
    /// field and its margin; the blobs it drops are kept for annotation.
    #[test]
    fn nothing_outside_the_field_region_becomes_an_object() {
        let field = robosoc_geom::FieldPreset::Vsss3v3.geometry();
        let mut rects = jacket(150, 115).to_vec();
        rects.extend(jacket(100, 10)); // 1 m beyond the side wall
        let img = painted(&rects);
        let mut v = wide_vision(CameraVisionConfig::default());
        let mut out = DetectionFrame::default();
        v.detect(&img, 320, 240, &WIDE, &[], &mut out);
        assert_eq!(out.robots_home.len(), 2, "{out:?}");
        v.set_region(Some(Region::field(field.clone(), 0.03)));
        let mut out = DetectionFrame::default();
        v.detect(&img, 320, 240, &WIDE, &[], &mut out);
        assert_eq!(out.robots_home.len(), 1, "{out:?}");
        let r = &out.robots_home[0];
        assert!(r.x.abs() < 0.1 && r.y.abs() < 0.1, "{r:?}");
        assert_eq!(r.robot_id, Some(0));
        assert_eq!(v.rejected().len(), 2);
    }

    /// Two jackets of one team wearing one id (issue 17: two robots whose id colours fell into
    /// one class both came out as `away1`): the better fit keeps the id, the other is reported
    /// without one and counted.
    #[test]
    fn a_duplicate_id_goes_to_the_better_fit_and_the_other_loses_it() {
        let c = colours();
        let mut rects = jacket(150, 115).to_vec();
        // A smaller, worse-fitting jacket with the same colours 60 cm away.
        rects.push((210, 115, 3, 4, c.home_team));
        rects.push((214, 115, 3, 4, c.ids[0]));
        let img = painted(&rects);
        let mut v = wide_vision(CameraVisionConfig::default());
        let mut out = DetectionFrame::default();
        v.detect(&img, 320, 240, &WIDE, &[], &mut out);
        assert_eq!(out.robots_home.len(), 2, "{out:?}");
        let with_id: Vec<_> = out
            .robots_home
            .iter()
            .filter(|r| r.robot_id.is_some())
            .collect();
        assert_eq!(with_id.len(), 1);
        assert!(
            with_id[0].x.abs() < 0.1,
            "the full-size jacket keeps id 0: {:?}",
            with_id[0]
        );
        assert_eq!(v.duplicate_ids, 1);
    }

    /// Area limits per class drop a blob too large for its class (a field line in an id
    /// colour), and `require_id` drops a team patch with no id patch instead of reporting a
    /// robot without identity.
    #[test]
    fn area_limits_and_the_id_requirement_drop_what_cannot_be_a_jacket() {
        let c = colours();
        let mut rects = jacket(150, 115).to_vec();
        rects.push((200, 150, 3, 7, c.home_team)); // a team patch alone
        rects.push((60, 60, 40, 3, c.ids[0])); // a line in the id colour
        let img = painted(&rects);
        let run = |cfg: CameraVisionConfig| {
            let mut v = wide_vision(cfg);
            let mut out = DetectionFrame::default();
            v.detect(&img, 320, 240, &WIDE, &[], &mut out);
            (out, v.rejected().len())
        };
        let (out, rejected) = run(CameraVisionConfig::default());
        assert_eq!(out.robots_home.len(), 2, "{out:?}");
        assert_eq!(out.robots_home[0].robot_id, None);
        assert_eq!(rejected, 0);
        // Class order: ball, home, away, id0.
        let (out, rejected) = run(CameraVisionConfig {
            area_limits: vec![[0, u32::MAX], [0, u32::MAX], [0, u32::MAX], [10, 60]],
            require_id: true,
            ..Default::default()
        });
        assert_eq!(out.robots_home.len(), 1, "{out:?}");
        assert_eq!(out.robots_home[0].robot_id, Some(0));
        assert_eq!(rejected, 1, "the 120 px line");
    }

    fn run(adaptive: bool) -> Vec<bool> {
        let c = colours();
        let cfg = CameraVisionConfig {
            incremental: false,
            thresholds: Some(c.derive_thresholds_for(System::YuvPrime, 0.15, 0.8, 1.25)),
            adaptive: adaptive.then(AdaptiveThresholds::default),
            ..Default::default()
        };
        let mut v = CameraVision::new(cfg, c).unwrap();
        (0..120)
            .map(|k| {
                let b = 1.0 - 0.6 * k as f64 / 119.0; // 100 % → 40 % over 2 s
                let mut out = DetectionFrame::default();
                v.detect(&frame(b), 64, 48, &CAM, &[], &mut out);
                !out.balls.is_empty()
            })
            .collect()
    }

    #[test]
    fn adaptive_thresholds_follow_a_lighting_ramp() {
        let fixed = run(false);
        let adaptive = run(true);
        assert!(
            fixed[0] && !fixed[119],
            "fixed thresholds lose the dimmed ball"
        );
        assert!(
            adaptive.iter().all(|&f| f),
            "adaptive thresholds keep it: {adaptive:?}"
        );
    }

    #[test]
    fn adaptation_never_moves_a_class_onto_another() {
        let c = colours();
        let cfg = CameraVisionConfig {
            incremental: false,
            adaptive: Some(AdaptiveThresholds {
                rate: 1.0,
                max_drift: 10.0,
            }),
            ..Default::default()
        };
        let mut v = CameraVision::new(cfg, c).unwrap();
        for k in 0..200 {
            let mut out = DetectionFrame::default();
            v.detect(&frame(1.0 - 0.004 * k as f64), 64, 48, &CAM, &[], &mut out);
        }
        let t = v.thresholds();
        for i in 0..t.len() {
            for j in i + 1..t.len() {
                let overlap =
                    (0..3).all(|ch| t[i].min[ch] <= t[j].max[ch] && t[j].min[ch] <= t[i].max[ch]);
                assert!(!overlap, "{} drifted onto {}", t[i].name, t[j].name);
            }
        }
    }
}

#[cfg(test)]
mod field_tests {
    use super::*;
    use crate::test_support::colours;

    /// An interlaced frame of a moving ball: even rows show it at x = 20, odd rows at x = 30.
    #[test]
    fn both_fields_are_two_samples_in_frame_coordinates() {
        let mut img = vec![20u8; 64 * 48 * 3];
        for y in 0..48usize {
            let cx = if y % 2 == 0 { 20.0 } else { 30.0 };
            for x in 0..64usize {
                if ((x as f64 - cx).powi(2) + (y as f64 - 24.0).powi(2)).sqrt() < 5.0 {
                    let i = (y * 64 + x) * 3;
                    img[i..i + 3].copy_from_slice(&[255, 125, 15]);
                }
            }
        }
        let cam = PinholeCamera {
            width: 64,
            height: 48,
            focal_px: 40.0,
            cx: 31.5,
            cy: 23.5,
            height_m: 2.0,
            k1: 0.0,
            x0: 0.0,
        };
        let colours = colours();
        let cfg = CameraVisionConfig {
            incremental: false,
            min_area: 4,
            ..Default::default()
        };
        let mut v = CameraVision::new(cfg, colours).unwrap();
        let (early, late) = v.detect_fields(&img, 64, 48, &cam);
        let (e, l) = (early.balls[0], late.balls[0]);
        assert!((e.pixel_x - 20.0).abs() < 0.01 && (l.pixel_x - 30.0).abs() < 0.01);
        // Rows are mapped back to frame rows: both fields centre on row 24 (±1 field offset).
        assert!(
            (e.pixel_y - 24.0).abs() <= 1.0 && (l.pixel_y - 24.0).abs() <= 1.0,
            "{} {}",
            e.pixel_y,
            l.pixel_y
        );
        assert!(e.area < 60, "a field holds half the rows");
    }
}

#[cfg(test)]
mod pattern_tests {
    use super::*;
    use crate::pattern::{Patch, Preset, Shape};

    /// A 640 × 480 camera 2 m up with about 520 px per metre at the tags' height.
    const CLOSE: PinholeCamera = PinholeCamera {
        width: 640,
        height: 480,
        focal_px: 1000.0,
        cx: 319.5,
        cy: 239.5,
        height_m: 2.0,
        k1: 0.0,
        x0: 0.0,
    };
    const BLUE: [u8; 3] = [30, 80, 235];
    const YELLOW: [u8; 3] = [245, 220, 30];
    const RED: [u8; 3] = [220, 30, 30];
    const GREEN: [u8; 3] = [30, 200, 40];
    const CYAN: [u8; 3] = [20, 190, 220];
    const MAGENTA: [u8; 3] = [220, 30, 220];

    fn inside(p: &Patch, q: Vec2) -> bool {
        let d = q - p.centre();
        match p.shape {
            Shape::Rect => d.x.abs() <= p.size[0] / 2.0 && d.y.abs() <= p.size[1] / 2.0,
            Shape::Circle => d.norm() <= p.size[0] / 2.0,
        }
    }

    /// A robot to paint: x, y, heading, team colour, patch colours in slot order.
    type Robot = (f64, f64, f64, [u8; 3], Vec<[u8; 3]>);

    /// Paints robots wearing `pattern` at their poses with team and patch colours.
    fn paint(pattern: &Pattern, robots: &[Robot]) -> Vec<u8> {
        let mut img = vec![20u8; 640 * 480 * 3];
        for py in 0..480 {
            for px in 0..640 {
                let q = CLOSE.pixel_to_plane([px as f64, py as f64], 0.075);
                for (x, y, th, team, slots) in robots {
                    let local = (q - Vec2::new(*x, *y)).rotated(-th);
                    let colour = if inside(&pattern.team, local) {
                        Some(*team)
                    } else {
                        pattern
                            .patches
                            .iter()
                            .zip(slots)
                            .find(|(p, _)| inside(p, local))
                            .map(|(_, c)| *c)
                    };
                    if let Some(c) = colour {
                        let i = (py * 640 + px) * 3;
                        img[i..i + 3].copy_from_slice(&c);
                    }
                }
            }
        }
        img
    }

    fn vision(patterns: &[Preset]) -> CameraVision {
        let colours = JacketColours {
            home_team: BLUE,
            away_team: YELLOW,
            ids: vec![RED, GREEN, CYAN, MAGENTA],
            ball: [255, 125, 15],
            patch_area: 0.002,
            heading_offset: 0.0,
            patch_separation: 0.035,
        };
        let mut t = colours.derive_thresholds_for(System::YuvPrime, 0.15, 0.8, 1.25);
        for (c, name) in t[3..].iter_mut().zip(["red", "green", "cyan", "magenta"]) {
            c.name = name.into();
        }
        let cfg = CameraVisionConfig {
            incremental: false,
            thresholds: Some(t),
            robot_height: 0.075,
            patterns: patterns
                .iter()
                .map(|p| PatternSpec {
                    preset: Some(*p),
                    ..Default::default()
                })
                .collect(),
            ..Default::default()
        };
        CameraVision::new(cfg, colours).unwrap()
    }

    fn run(v: &mut CameraVision, img: &[u8]) -> DetectionFrame {
        let mut det = DetectionFrame::default();
        v.detect(img, 640, 480, &CLOSE, &[], &mut det);
        det
    }

    /// Two-patch league tags, turned and touching: each robot's id is its colour pair in slot
    /// order, its heading the tag's, its position the tag's centre; the mirror pair is the other
    /// id; the fit scores near 1 because the configured geometry is the painted one.
    #[test]
    fn league_tags_are_read_by_colour_pair_and_order() {
        let p = Preset::LeagueTwoPatch.pattern();
        let robots = vec![
            (0.0, 0.0, 0.5, BLUE, vec![RED, GREEN]),
            (0.08, 0.0, -2.0, BLUE, vec![GREEN, RED]),
            (-0.1, 0.1, 3.0, YELLOW, vec![MAGENTA, CYAN]),
            (0.1, -0.12, 1.2, YELLOW, vec![CYAN, MAGENTA]),
        ];
        let mut v = vision(&[Preset::LeagueTwoPatch]);
        let det = run(&mut v, &paint(&p, &robots));
        let ids = |l: &[DetectionRobot]| l.iter().map(|r| r.robot_id).collect::<Vec<_>>();
        assert_eq!(ids(&det.robots_home), [Some(0), Some(2)]);
        assert_eq!(ids(&det.robots_away), [Some(7), Some(9)]);
        let found =
            |side: &[DetectionRobot], id| *side.iter().find(|r| r.robot_id == Some(id)).unwrap();
        for (r, (x, y, th)) in [
            (found(&det.robots_home, 0), (0.0, 0.0, 0.5)),
            (found(&det.robots_home, 2), (0.08, 0.0, -2.0)),
            (found(&det.robots_away, 9), (-0.1, 0.1, 3.0)),
            (found(&det.robots_away, 7), (0.1, -0.12, 1.2)),
        ] {
            assert!(Vec2::new(r.x - x, r.y - y).norm() < 0.002, "{r:?}");
            let err = normalize_angle(r.orientation.unwrap() - th);
            assert!(err.abs() < 0.05, "{r:?} vs {th}");
            assert!(r.confidence > 0.8, "{r:?}");
        }
        assert_eq!(v.fits().len(), 4);
    }

    /// Circle tags score against circles: the configured geometry, not a hard-coded rectangle,
    /// is the yardstick (issue 17: circle tags used to score 0.00–0.25).
    #[test]
    fn circle_tags_score_against_their_own_geometry() {
        let p = Preset::OneIdCircle.pattern();
        let img = paint(&p, &[(0.05, 0.02, 1.0, BLUE, vec![GREEN])]);
        let mut t = vision(&[Preset::OneIdCircle]);
        let det = run(&mut t, &img);
        assert_eq!(det.robots_home.len(), 1);
        let r = det.robots_home[0];
        assert!(r.robot_id.is_none(), "no class is named id<k>: {r:?}");
        // With the id classes named by number the green circle is robot 1.
        let mut v = vision(&[Preset::OneIdCircle]);
        let mut th = v.thresholds().to_vec();
        for (c, k) in th[3..].iter_mut().zip(0..) {
            c.name = format!("id{k}");
        }
        v.set_thresholds(&th).unwrap();
        let det = run(&mut v, &img);
        let r = det.robots_home[0];
        assert_eq!(r.robot_id, Some(1));
        assert!(r.confidence > 0.8, "{r:?}");
        assert!((r.orientation.unwrap() - 1.0).abs() < 0.05, "{r:?}");
    }

    /// A field with one-id jackets and two-patch tags: each robot is read with its own
    /// pattern, the two-patch tag not as a one-id jacket of one of its patches.
    #[test]
    fn mixed_patterns_each_robot_is_read_with_its_own() {
        let two = Preset::LeagueTwoPatch.pattern();
        let mut one = Preset::Thesis.pattern();
        one.ids = crate::pattern::IdTable::Table(vec![vec!["cyan".into()], vec!["red".into()]]);
        let mut img = paint(&two, &[(0.0, 0.0, 0.3, BLUE, vec![GREEN, CYAN])]);
        let other = paint(&one, &[(0.15, 0.1, -1.0, BLUE, vec![RED])]);
        for (a, b) in img.iter_mut().zip(&other) {
            if *b != 20 {
                *a = *b;
            }
        }
        let mut v = vision(&[Preset::LeagueTwoPatch]);
        v.cfg.patterns.push(PatternSpec {
            preset: Some(Preset::Thesis),
            ids: Some(vec![vec!["cyan".into()], vec!["red".into()]]),
            ..Default::default()
        });
        let th = v.thresholds().to_vec();
        v.set_thresholds(&th).unwrap();
        let det = run(&mut v, &img);
        let mut got: Vec<_> = v.fits().iter().map(|f| (f.pattern, f.robot_id)).collect();
        got.sort();
        // Pattern 0 (two-patch) reads green+cyan = id 3; pattern 1 (one-id) reads red = id 1.
        assert_eq!(got, [(0, 3), (1, 1)]);
        assert_eq!(det.robots_home.len(), 2);
    }
}
