//! `robosoc filter sweep`: the thesis's filter experiments [§5.6, Tables 5.1–5.4 and 5.9,
//! Figs 5.6–5.16 and 5.20–5.33]. A stationary ball (or robot) is watched through the full
//! camera + vision pipeline; every (g, h) pair of the 9 × 11 grid filters its own recording and
//! the frame-to-frame variation [eq 5.14, 5.16] and the lag |actual − filtered| are tabulated
//! beside the thesis's numbers, with the thesis's selection rule (crossing of the two curves).

use robosoc_analysis::{panels_svg, Panel, Series};
use robosoc_geom::{normalize_angle, Pose, RobotId, Side, Vec2, FRAME_DT};
use robosoc_sim::{Camera, CameraConfig, Simulator};
use robosoc_track::{AngleFilter, GhFilter};
use robosoc_vision::{CameraVision, DetectionFrame, Projection};
use serde::Serialize;
use std::path::{Path, PathBuf};

use robosoc_runtime::camera::default_calibration;
use robosoc_runtime::config::MatchConfig;
use robosoc_vision::files::{load_calibration, ThresholdsFile};

/// What is measured.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Target {
    /// Position of a stationary ball (Tables 5.1, 5.2, 5.9).
    BallPosition,
    /// Heading of a stationary robot (Tables 5.3, 5.4).
    RobotAngle,
}

impl Target {
    /// The names the command line uses, in order.
    pub const NAMES: [&'static str; 2] = ["ball-position", "robot-angle"];

    /// The value called `name` (one of [`Target::NAMES`]).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "ball-position" => Some(Target::BallPosition),
            "robot-angle" => Some(Target::RobotAngle),
            _ => None,
        }
    }
}

/// How interlaced frames are processed [§5.6.6].
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scan {
    /// Odd and even fields as separate samples (the thesis's 60 Hz mode).
    Fields,
    /// Whole frames.
    Frames,
}

impl Scan {
    /// The names the command line uses, in order.
    pub const NAMES: [&'static str; 2] = ["fields", "frames"];

    /// The value called `name` (one of [`Scan::NAMES`]).
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "fields" => Some(Scan::Fields),
            "frames" => Some(Scan::Frames),
            _ => None,
        }
    }
}

/// Where the recordings come from.
#[derive(Debug, Clone)]
pub enum Source {
    /// The synthetic camera (interlaced) on the thesis field; one recording per (g, h) pair, as
    /// in the thesis, unless `shared`.
    Sim {
        /// Base seed (pair k uses seed + k).
        seed: u64,
        /// One recording for every pair instead of one each.
        shared: bool,
    },
    /// A video file with its thresholds (every pair filters the same recording).
    Video {
        /// The file.
        path: PathBuf,
        /// Colour thresholds (boxed: a file is many times the size of the other variant).
        thresholds: Box<ThresholdsFile>,
        /// Landmarks file for the calibration (else the preset's field fills the image).
        landmarks: Option<PathBuf>,
        /// Field preset for the default calibration.
        preset: String,
        /// Object to follow (`ball`, `home0`, `away1`, …).
        object: String,
    },
}

/// A recording: one measurement (x, y in m, θ in rad) per sample; `None` when not detected.
#[derive(Debug, Clone)]
pub struct Recording {
    /// Samples.
    pub samples: Vec<Option<[f64; 3]>>,
    /// Sample time (s).
    pub dt: f64,
    /// Leading samples the filter runs over before the statistics start.
    pub warmup: usize,
}

/// Samples a filter runs before its statistics count: the thesis's filters ran continuously in
/// the control loop, so its recordings hold no start-up transient (our filter starts on the
/// first measurement; its second output still jumps by g·r).
pub const WARMUP: usize = 30;

/// Variation and lag statistics of one channel [eq 5.14, §9.1], in mm or degrees.
#[derive(Debug, Clone, Copy, Serialize, Default)]
pub struct ChannelStats {
    /// Max |d| of the raw series.
    pub max_raw: f64,
    /// Max |d| of the filtered series.
    pub max_filtered: f64,
    /// Mean |d| raw.
    pub avg_raw: f64,
    /// Mean |d| filtered.
    pub avg_filtered: f64,
    /// Max |raw − filtered|.
    pub max_diff: f64,
    /// Mean |raw − filtered|.
    pub avg_diff: f64,
}

/// One (g, h) pair's result.
#[derive(Debug, Clone, Serialize)]
pub struct PairResult {
    /// Position gain.
    pub g: f64,
    /// Velocity gain.
    pub h: f64,
    /// Fraction of samples in which the object was detected.
    pub detected: f64,
    /// x (mm).
    pub x: ChannelStats,
    /// y (mm).
    pub y: ChannelStats,
    /// θ (degrees); robot target only.
    pub theta: Option<ChannelStats>,
}

/// Table 5.9: max |dy| by scan mode.
#[derive(Debug, Clone, Serialize)]
pub struct ScanRow {
    /// Gains.
    pub g: f64,
    /// Gains.
    pub h: f64,
    /// Odd/even fields: non-filtered, filtered, improvement %.
    pub fields: [f64; 3],
    /// Full frames: non-filtered, filtered, improvement %.
    pub frames: [f64; 3],
}

/// The crossing of the mean filtered variation and mean lag curves over the anti-diagonal
/// filters #1 (g = 0.9) … #9 (g = 0.1).
#[derive(Debug, Clone, Serialize)]
pub struct Crossing {
    /// Channel name.
    pub channel: String,
    /// Interpolated filter index (1-based), `None` when the curves do not cross.
    pub index: Option<f64>,
    /// The filter nearest the crossing.
    pub chosen: Option<(f64, f64)>,
}

/// Everything the sweep measured.
#[derive(Debug, Clone, Serialize)]
pub struct SweepReport {
    /// Target.
    pub target: Target,
    /// Scan mode.
    pub scan: Scan,
    /// Source description.
    pub source: String,
    /// Samples per recording that the statistics count.
    pub samples: usize,
    /// Samples the filter ran over before them.
    pub warmup: usize,
    /// All 99 pairs, g-major.
    pub pairs: Vec<PairResult>,
    /// Table 5.9 (ball target only).
    pub scan_modes: Vec<ScanRow>,
    /// Selection rule results.
    pub crossings: Vec<Crossing>,
}

/// The thesis's Table 5.1 (x, mm), rows #1 (g=0.9) to #9 (g=0.1).
pub const THESIS_5_1: [[f64; 6]; 9] = [
    [2.32, 1.91, 0.47, 0.40, 0.23, 0.05],
    [1.93, 1.48, 0.45, 0.33, 0.43, 0.09],
    [1.85, 1.20, 0.44, 0.27, 0.55, 0.14],
    [2.15, 1.23, 0.49, 0.25, 1.10, 0.22],
    [2.60, 1.20, 0.44, 0.21, 1.44, 0.26],
    [1.70, 0.8, 0.47, 0.22, 1.36, 0.33],
    [1.85, 1.61, 0.46, 0.29, 2.11, 0.43],
    [2.15, 1.47, 0.62, 0.44, 2.35, 0.59],
    [1.84, 2.33, 0.59, 0.73, 2.97, 0.83],
];
/// Table 5.2 (y, mm).
pub const THESIS_5_2: [[f64; 6]; 9] = [
    [5.56, 4.69, 3.09, 2.50, 0.55, 0.29],
    [5.73, 3.97, 3.17, 2.02, 1.13, 0.58],
    [5.50, 3.02, 3.21, 1.54, 1.60, 0.84],
    [5.67, 2.42, 3.17, 1.06, 2.21, 1.06],
    [5.26, 1.60, 3.17, 0.64, 2.46, 1.27],
    [5.56, 1.28, 3.21, 0.35, 3.36, 1.49],
    [5.73, 1.43, 3.42, 0.37, 4.22, 1.78],
    [5.10, 2.27, 2.92, 0.66, 4.50, 1.70],
    [5.38, 3.57, 3.00, 1.02, 5.41, 1.92],
];
/// Table 5.3 (θ, degrees).
pub const THESIS_5_3: [[f64; 6]; 9] = [
    [7.01, 5.76, 1.71, 1.47, 0.70, 0.17],
    [7.07, 5.20, 1.78, 1.34, 1.46, 0.37],
    [7.02, 3.91, 1.80, 1.11, 2.10, 0.58],
    [7.01, 3.34, 1.81, 0.92, 3.67, 0.79],
    [7.03, 3.13, 1.80, 0.80, 3.70, 1.03],
    [7.04, 3.09, 1.95, 0.89, 4.84, 1.40],
    [6.98, 4.90, 1.76, 1.25, 6.73, 1.74],
    [7.00, 5.05, 1.72, 1.55, 7.55, 2.04],
    [7.01, 8.95, 1.80, 2.28, 9.66, 2.81],
];
/// Table 5.4 (θ, degrees), g = 0.6, h = 0.0 … 1.0.
#[allow(clippy::approx_constant)] // the thesis's numbers, not π or τ
pub const THESIS_5_4: [[f64; 6]; 11] = [
    [6.72, 3.73, 1.79, 0.98, 2.48, 0.657],
    [6.67, 3.26, 1.84, 0.96, 2.36, 0.696],
    [6.64, 3.12, 1.82, 0.95, 2.44, 0.724],
    [6.14, 2.98, 1.80, 0.96, 2.33, 0.765],
    [7.01, 3.34, 1.81, 0.92, 3.67, 0.787],
    [5.96, 2.86, 1.73, 0.91, 2.55, 0.809],
    [5.75, 3.08, 1.78, 1.02, 3.14, 0.886],
    [8.02, 3.81, 1.82, 1.11, 3.38, 0.970],
    [6.92, 3.97, 1.74, 1.17, 3.61, 0.983],
    [6.28, 3.97, 1.80, 1.25, 3.47, 1.052],
    [6.03, 4.93, 1.85, 1.42, 4.37, 1.163],
];
/// Table 5.9: (g, h, fields NF, F, %, frames NF, F, %).
pub const THESIS_5_9: [[f64; 8]; 2] = [
    [0.8, 0.2, 5.73, 3.97, 30.71, 2.4, 1.7, 29.17],
    [0.6, 0.4, 5.67, 2.42, 57.32, 2.3, 1.2, 47.83],
];

/// g of grid index 1..=9 and h of 0..=10, exact to one decimal.
fn grid(gi: u32, hi: u32) -> (f64, f64) {
    (gi as f64 / 10.0, hi as f64 / 10.0)
}

/// Where the stationary objects stand in the simulated experiments (thesis field, metres).
const SIM_BALL: Vec2 = Vec2 { x: 0.23, y: 0.17 };
const SIM_ROBOT: Pose = Pose {
    x: -0.21,
    y: 0.12,
    theta: std::f64::consts::FRAC_PI_6,
};

fn sim_setup(seed: u64) -> crate::Result<(MatchConfig, Camera, CameraVision)> {
    let mut cfg = MatchConfig {
        seed,
        field_preset: "thesis".into(),
        robots_per_team: Some(1),
        camera: CameraConfig {
            interlaced: true,
            ..CameraConfig::default()
        },
        ..MatchConfig::default()
    };
    cfg.vision.camera.incremental = false;
    let camera = robosoc_runtime::camera::camera(&cfg)?;
    let vision = robosoc_runtime::camera::camera_vision(&cfg)?;
    Ok((cfg, camera, vision))
}

fn measure(det: &DetectionFrame, object: &str) -> Option<[f64; 3]> {
    if object == "ball" {
        return det.balls.first().map(|b| [b.x, b.y, 0.0]);
    }
    let (side, n) = if let Some(n) = object.strip_prefix("home") {
        (Side::Home, n)
    } else {
        (Side::Away, object.strip_prefix("away")?)
    };
    let n: u32 = n.parse().ok()?;
    det.robots(side)
        .iter()
        .find(|r| r.robot_id == Some(n))
        .map(|r| [r.x, r.y, r.orientation.unwrap_or(f64::NAN)])
}

/// Records `samples` measurements of the stationary object through the simulated camera.
pub fn sim_recording(
    target: Target,
    scan: Scan,
    samples: usize,
    seed: u64,
) -> crate::Result<Recording> {
    let (cfg, mut camera, mut vision) = sim_setup(seed)?;
    let mut sim = Simulator::new(
        cfg.field_geometry()?,
        cfg.physics.clone(),
        &[RobotId::new(Side::Home, 0)],
    );
    // The robot stands clear of the ball in the ball experiment, and the ball clear of the
    // robot in the heading experiment.
    match target {
        Target::BallPosition => {
            sim.place_ball(SIM_BALL, Vec2::ZERO);
            sim.place_robot(RobotId::new(Side::Home, 0), Pose::new(-0.5, -0.4, 0.0));
        }
        Target::RobotAngle => {
            sim.place_ball(Vec2::new(0.5, -0.4), Vec2::ZERO);
            sim.place_robot(RobotId::new(Side::Home, 0), SIM_ROBOT);
        }
    }
    let mut state = sim.state();
    let model = *camera.model();
    let object = match target {
        Target::BallPosition => "ball",
        Target::RobotAngle => "home0",
    };
    let mut img = image::RgbImage::new(cfg.camera.width, cfg.camera.height);
    let (w, h) = (cfg.camera.width, cfg.camera.height);
    let total = samples + WARMUP;
    let mut out = Vec::with_capacity(total);
    let mut k = 0u64;
    while out.len() < total {
        state.frame = k;
        state.time = k as f64 * FRAME_DT;
        camera.render_into(&state, Some(&state), &mut img);
        match scan {
            Scan::Fields => {
                let (a, b) = vision.detect_fields(img.as_raw(), w, h, &model);
                out.push(measure(&a, object));
                if out.len() < total {
                    out.push(measure(&b, object));
                }
            }
            Scan::Frames => {
                let mut det = DetectionFrame::default();
                vision.detect(img.as_raw(), w, h, &model, &[], &mut det);
                out.push(measure(&det, object));
            }
        }
        k += 1;
    }
    Ok(Recording {
        samples: out,
        dt: match scan {
            Scan::Fields => FRAME_DT,
            Scan::Frames => 2.0 * FRAME_DT,
        },
        warmup: WARMUP,
    })
}

/// Records up to `samples` measurements of `object` from a video.
pub fn video_recording(
    path: &Path,
    thresholds: &ThresholdsFile,
    landmarks: Option<&Path>,
    preset: &str,
    object: &str,
    scan: Scan,
    samples: usize,
) -> crate::Result<Recording> {
    let mut src = robosoc_capture::open(path)?;
    let (w, h) = src.size();
    let fps = src.fps().unwrap_or(25.0);
    let cal = match landmarks {
        Some(p) => load_calibration(p, w, h)?,
        None => default_calibration(w, h, preset)?,
    };
    let mut vision = thresholds.vision(false)?;
    let cam: &dyn Projection = &cal;
    let total = samples + WARMUP;
    let mut out = Vec::new();
    while out.len() < total {
        let Some(img) = src.next_frame()? else { break };
        match scan {
            Scan::Fields => {
                let (a, b) = vision.detect_fields(img.as_raw(), w, h, cam);
                out.push(measure(&a, object));
                if out.len() < total {
                    out.push(measure(&b, object));
                }
            }
            Scan::Frames => {
                let mut det = DetectionFrame::default();
                vision.detect(img.as_raw(), w, h, cam, &[], &mut det);
                out.push(measure(&det, object));
            }
        }
    }
    if out.iter().all(|s| s.is_none()) {
        return Err(format!(
            "'{object}' was not found in any frame of {} (check the thresholds)",
            path.display()
        )
        .into());
    }
    // A short recording still warms up, at most a tenth of it.
    let warmup = if out.len() >= total {
        WARMUP
    } else {
        WARMUP.min(out.len() / 10)
    };
    Ok(Recording {
        samples: out,
        dt: match scan {
            Scan::Fields => 0.5 / fps,
            Scan::Frames => 1.0 / fps,
        },
        warmup,
    })
}

/// One channel's raw and filtered series (mm or degrees; NaN where not detected).
#[derive(Debug, Clone)]
pub struct Filtered {
    /// Raw measurements.
    pub raw: Vec<f64>,
    /// Filter output.
    pub filtered: Vec<f64>,
}

/// Runs the g-h filter (angle variant for channel 2) over one channel of a recording.
pub fn filter_channel(rec: &Recording, channel: usize, g: f64, h: f64) -> Filtered {
    let scale = if channel == 2 {
        180.0 / std::f64::consts::PI
    } else {
        1000.0
    };
    let mut raw = Vec::with_capacity(rec.samples.len());
    let mut filtered = Vec::with_capacity(rec.samples.len());
    if channel == 2 {
        let mut f = AngleFilter::new(g, h, rec.dt);
        for s in &rec.samples {
            match s.map(|v| v[2]).filter(|v| v.is_finite()) {
                Some(m) => {
                    raw.push(m * scale);
                    filtered.push(f.update(m) * scale);
                }
                None => {
                    f.coast();
                    raw.push(f64::NAN);
                    filtered.push(if f.is_initialised() {
                        f.value() * scale
                    } else {
                        f64::NAN
                    });
                }
            }
        }
    } else {
        let mut f = GhFilter::new(g, h, rec.dt);
        for s in &rec.samples {
            match s {
                Some(v) => {
                    raw.push(v[channel] * scale);
                    filtered.push(f.update(v[channel]) * scale);
                }
                None => {
                    f.coast();
                    raw.push(f64::NAN);
                    filtered.push(if f.is_initialised() {
                        f.value() * scale
                    } else {
                        f64::NAN
                    });
                }
            }
        }
    }
    Filtered { raw, filtered }
}

fn diff(a: f64, b: f64, angle: bool) -> f64 {
    if angle {
        normalize_angle((a - b).to_radians()).to_degrees()
    } else {
        a - b
    }
}

/// The statistics of eq 5.14 / 5.16 and the lag, over samples from `from` on where the object
/// was seen.
pub fn channel_stats(f: &Filtered, angle: bool, from: usize) -> ChannelStats {
    let mut s = ChannelStats::default();
    let (mut n_d, mut n_e) = (0usize, 0usize);
    for i in from.min(f.raw.len())..f.raw.len() {
        let (r, q) = (f.raw[i], f.filtered[i]);
        if r.is_finite() && q.is_finite() {
            let e = diff(r, q, angle).abs();
            s.max_diff = s.max_diff.max(e);
            s.avg_diff += e;
            n_e += 1;
        }
        if i > 0 && r.is_finite() && f.raw[i - 1].is_finite() {
            let dr = diff(r, f.raw[i - 1], angle).abs();
            let df = diff(q, f.filtered[i - 1], angle).abs();
            s.max_raw = s.max_raw.max(dr);
            s.max_filtered = s.max_filtered.max(df);
            s.avg_raw += dr;
            s.avg_filtered += df;
            n_d += 1;
        }
    }
    if n_d > 0 {
        s.avg_raw /= n_d as f64;
        s.avg_filtered /= n_d as f64;
    }
    if n_e > 0 {
        s.avg_diff /= n_e as f64;
    }
    s
}

fn pair_result(rec: &Recording, target: Target, g: f64, h: f64) -> PairResult {
    let detected =
        rec.samples.iter().filter(|s| s.is_some()).count() as f64 / rec.samples.len().max(1) as f64;
    PairResult {
        g,
        h,
        detected,
        x: channel_stats(&filter_channel(rec, 0, g, h), false, rec.warmup),
        y: channel_stats(&filter_channel(rec, 1, g, h), false, rec.warmup),
        theta: (target == Target::RobotAngle)
            .then(|| channel_stats(&filter_channel(rec, 2, g, h), true, rec.warmup)),
    }
}

fn record(
    source: &Source,
    target: Target,
    scan: Scan,
    samples: usize,
    k: u64,
) -> crate::Result<Recording> {
    match source {
        Source::Sim { seed, shared } => {
            let s = if *shared { *seed } else { seed.wrapping_add(k) };
            sim_recording(target, scan, samples, s)
        }
        Source::Video {
            path,
            thresholds,
            landmarks,
            preset,
            object,
        } => video_recording(
            path,
            thresholds,
            landmarks.as_deref(),
            preset,
            object,
            scan,
            samples,
        ),
    }
}

/// The crossing of mean filtered variation and mean lag over the anti-diagonal rows.
pub fn crossing(channel: &str, rows: &[ChannelStats], filters: &[(f64, f64)]) -> Crossing {
    let d: Vec<f64> = rows.iter().map(|r| r.avg_filtered - r.avg_diff).collect();
    let mut index = None;
    for i in 0..d.len().saturating_sub(1) {
        if d[i] == 0.0 {
            index = Some((i + 1) as f64);
            break;
        }
        if d[i] > 0.0 && d[i + 1] <= 0.0 {
            index = Some((i + 1) as f64 + d[i] / (d[i] - d[i + 1]));
            break;
        }
    }
    let chosen = index.map(|x| filters[((x.round() as usize).clamp(1, filters.len())) - 1]);
    Crossing {
        channel: channel.into(),
        index,
        chosen,
    }
}

/// Rows #1..#9 of the thesis tables: g = 0.9 … 0.1 with h = 1 − g.
pub fn anti_diagonal(pairs: &[PairResult]) -> Vec<&PairResult> {
    (1..=9u32)
        .rev()
        .filter_map(|gi| {
            let (g, h) = grid(gi, 10 - gi);
            pairs
                .iter()
                .find(|p| (p.g - g).abs() < 1e-9 && (p.h - h).abs() < 1e-9)
        })
        .collect()
}

/// Runs the sweep; `progress` is told each finished pair.
pub fn sweep(
    source: &Source,
    target: Target,
    scan: Scan,
    samples: usize,
    plots: Option<&Path>,
    mut progress: impl FnMut(usize, usize),
) -> crate::Result<SweepReport> {
    if samples < 10 {
        return Err(format!("--samples must be at least 10, got {samples}").into());
    }
    let shared_rec = match source {
        Source::Video { .. } | Source::Sim { shared: true, .. } => {
            Some(record(source, target, scan, samples, 0)?)
        }
        Source::Sim { .. } => None,
    };
    let mut pairs = Vec::with_capacity(99);
    let mut kept: Vec<(f64, f64, Recording)> = Vec::new();
    let figure_pairs: &[(f64, f64)] = match target {
        Target::BallPosition => &[(0.8, 0.2), (0.6, 0.4), (0.1, 0.9)],
        Target::RobotAngle => &[(0.8, 0.2), (0.7, 0.3), (0.6, 0.4), (0.1, 0.9)],
    };
    let mut k = 0u64;
    let mut n_samples = 0;
    let mut n_warmup = 0;
    for gi in 1..=9u32 {
        for hi in 0..=10u32 {
            let (g, h) = grid(gi, hi);
            let own;
            let rec = match &shared_rec {
                Some(r) => r,
                None => {
                    own = record(source, target, scan, samples, k)?;
                    &own
                }
            };
            n_samples = rec.samples.len() - rec.warmup;
            n_warmup = rec.warmup;
            pairs.push(pair_result(rec, target, g, h));
            if plots.is_some()
                && figure_pairs
                    .iter()
                    .any(|(a, b)| (a - g).abs() < 1e-9 && (b - h).abs() < 1e-9)
            {
                kept.push((g, h, rec.clone()));
            }
            k += 1;
            progress(k as usize, 99);
        }
    }
    let diag = anti_diagonal(&pairs);
    let filters: Vec<(f64, f64)> = diag.iter().map(|p| (p.g, p.h)).collect();
    let mut crossings = Vec::new();
    match target {
        Target::BallPosition => {
            crossings.push(crossing(
                "x",
                &diag.iter().map(|p| p.x).collect::<Vec<_>>(),
                &filters,
            ));
            crossings.push(crossing(
                "y",
                &diag.iter().map(|p| p.y).collect::<Vec<_>>(),
                &filters,
            ));
        }
        Target::RobotAngle => crossings.push(crossing(
            "theta",
            &diag.iter().filter_map(|p| p.theta).collect::<Vec<_>>(),
            &filters,
        )),
    }
    // Table 5.9: the two filters in both scan modes.
    let mut scan_modes = Vec::new();
    if target == Target::BallPosition {
        for (j, (g, h)) in [(0.8, 0.2), (0.6, 0.4)].into_iter().enumerate() {
            let mut row = ScanRow {
                g,
                h,
                fields: [0.0; 3],
                frames: [0.0; 3],
            };
            for mode in [Scan::Fields, Scan::Frames] {
                let stats = if mode == scan {
                    pairs
                        .iter()
                        .find(|p| (p.g - g).abs() < 1e-9 && (p.h - h).abs() < 1e-9)
                        .map(|p| p.y)
                        .unwrap_or_default()
                } else {
                    let rec = record(source, target, mode, samples, 1000 + j as u64)?;
                    channel_stats(&filter_channel(&rec, 1, g, h), false, rec.warmup)
                };
                let cell = [
                    stats.max_raw,
                    stats.max_filtered,
                    100.0 * (stats.max_raw - stats.max_filtered) / stats.max_raw,
                ];
                match mode {
                    Scan::Fields => row.fields = cell,
                    Scan::Frames => row.frames = cell,
                }
            }
            scan_modes.push(row);
        }
    }
    if let Some(dir) = plots {
        write_plots(dir, target, &kept, &pairs)?;
    }
    let source_text = match source {
        Source::Sim { seed, shared } => format!(
            "simulated interlaced camera 640×480, thesis field, seed {seed}{}",
            if *shared {
                ", one recording for all pairs"
            } else {
                ", one recording per pair"
            }
        ),
        Source::Video { path, object, .. } => {
            format!("{} ({object}), one recording for all pairs", path.display())
        }
    };
    Ok(SweepReport {
        target,
        scan,
        source: source_text,
        samples: n_samples,
        warmup: n_warmup,
        pairs,
        scan_modes,
        crossings,
    })
}

fn write_plots(
    dir: &Path,
    target: Target,
    kept: &[(f64, f64, Recording)],
    pairs: &[PairResult],
) -> crate::Result<()> {
    std::fs::create_dir_all(dir).map_err(|e| format!("cannot create {}: {e}", dir.display()))?;
    let channels: &[(usize, &str, &str)] = match target {
        Target::BallPosition => &[(0, "x", "mm"), (1, "y", "mm")],
        Target::RobotAngle => &[(2, "theta", "degrees")],
    };
    for (g, h, rec) in kept {
        for &(c, name, unit) in channels {
            let f = filter_channel(rec, c, *g, *h);
            let angle = c == 2;
            let n = f.raw.len();
            // The segment around the largest raw variation, as in the thesis's figures.
            let (mut at, mut best) = (rec.warmup.max(1), -1.0);
            for i in rec.warmup.max(1)..n {
                let d = diff(f.raw[i], f.raw[i - 1], angle).abs();
                if d.is_finite() && d > best {
                    best = d;
                    at = i;
                }
            }
            let lo = at.saturating_sub(40).max(rec.warmup);
            let hi = (at + 40).min(n);
            let var = |s: &[f64]| -> Vec<f64> {
                (lo..hi)
                    .map(|i| {
                        if i == 0 {
                            f64::NAN
                        } else {
                            diff(s[i], s[i - 1], angle)
                        }
                    })
                    .collect()
            };
            let panels = [
                Panel {
                    title: format!("Variation d{name} [eq 5.14], g={g}, h={h}"),
                    y_label: unit.into(),
                    series: vec![
                        Series::indexed("non-filtered", lo as f64, &var(&f.raw)),
                        Series::indexed("filtered", lo as f64, &var(&f.filtered)),
                    ],
                },
                Panel {
                    title: format!("Measured and filtered {name}"),
                    y_label: unit.into(),
                    series: vec![
                        Series::indexed("measured", lo as f64, &f.raw[lo..hi]),
                        Series::indexed("filtered", lo as f64, &f.filtered[lo..hi]),
                    ],
                },
                Panel {
                    title: format!("Difference measured − filtered {name}"),
                    y_label: unit.into(),
                    series: vec![Series::indexed(
                        "difference",
                        lo as f64,
                        &(lo..hi)
                            .map(|i| diff(f.raw[i], f.filtered[i], angle))
                            .collect::<Vec<_>>(),
                    )],
                },
            ];
            let file = dir.join(format!("{name}_g{g:.1}_h{h:.1}.svg"));
            panels_svg(&file, "sample", &panels)?;
        }
    }
    // The selection curves [Figs 5.15, 5.16, 5.32] and, for headings, the g = 0.6 sweep
    // [Fig 5.33].
    let diag = anti_diagonal(pairs);
    for &(c, name, unit) in channels {
        let pick = |p: &PairResult| match c {
            0 => p.x,
            1 => p.y,
            _ => p.theta.unwrap_or_default(),
        };
        let var: Vec<f64> = diag.iter().map(|p| pick(p).avg_filtered).collect();
        let lag: Vec<f64> = diag.iter().map(|p| pick(p).avg_diff).collect();
        panels_svg(
            &dir.join(format!("selection_{name}.svg")),
            "filter # (1: g=0.9, h=0.1 … 9: g=0.1, h=0.9)",
            &[Panel {
                title: format!("Average filtered variation and average difference, {name}"),
                y_label: unit.into(),
                series: vec![
                    Series::indexed("avg |d| filtered", 1.0, &var),
                    Series::indexed("avg |actual − filtered|", 1.0, &lag),
                ],
            }],
        )?;
        if c == 2 {
            let row: Vec<&PairResult> = pairs.iter().filter(|p| (p.g - 0.6).abs() < 1e-9).collect();
            panels_svg(
                &dir.join("selection_theta_g0.6.svg"),
                "h × 10 (g = 0.6)",
                &[Panel {
                    title: "g = 0.6, h = 0.0 … 1.0 [Fig 5.33]".into(),
                    y_label: unit.into(),
                    series: vec![
                        Series::indexed(
                            "avg |dθ| filtered",
                            0.0,
                            &row.iter().map(|p| pick(p).avg_filtered).collect::<Vec<_>>(),
                        ),
                        Series::indexed(
                            "avg |actual − filtered|",
                            0.0,
                            &row.iter().map(|p| pick(p).avg_diff).collect::<Vec<_>>(),
                        ),
                    ],
                }],
            )?;
        }
    }
    Ok(())
}

fn cells(ours: &ChannelStats, thesis: &[f64; 6]) -> String {
    let o = [
        ours.max_raw,
        ours.max_filtered,
        ours.avg_raw,
        ours.avg_filtered,
        ours.max_diff,
        ours.avg_diff,
    ];
    o.iter()
        .zip(thesis)
        .map(|(a, t)| format!("{a:.2} ({t})"))
        .collect::<Vec<_>>()
        .join(" | ")
}

const HEAD: &str = "| # | Filter | Max NF | Max F | Avg NF | Avg F | Actual−filtered max | Actual−filtered avg |\n|---|---|---|---|---|---|---|---|\n";

impl SweepReport {
    /// The thesis's tables with ours beside them: each cell is `ours (thesis)`.
    pub fn markdown(&self) -> String {
        let mut s = format!(
            "Filter sweep: {:?}, {:?} scan, {} samples per recording (after {} the filter runs \
             over first), {}.\nEach cell: ours (thesis). NF = non-filtered, F = filtered.\n\n",
            self.target, self.scan, self.samples, self.warmup, self.source
        );
        let diag = anti_diagonal(&self.pairs);
        let detected = crate::filter_sweep::mean_detected(&self.pairs);
        s.push_str(&format!(
            "Object detected in {:.1} % of samples.\n\n",
            100.0 * detected
        ));
        let table =
            |title: &str, pick: &dyn Fn(&PairResult) -> ChannelStats, thesis: &[[f64; 6]]| {
                let mut t = format!("{title}\n\n{HEAD}");
                for (i, (p, th)) in diag.iter().zip(thesis).enumerate() {
                    t.push_str(&format!(
                        "| {} | g={:.1}, h={:.1} | {} |\n",
                        i + 1,
                        p.g,
                        p.h,
                        cells(&pick(p), th)
                    ));
                }
                t.push('\n');
                t
            };
        match self.target {
            Target::BallPosition => {
                s.push_str(&table(
                    "Table 5.1 — ball position, X (mm)",
                    &|p| p.x,
                    &THESIS_5_1,
                ));
                s.push_str(&table(
                    "Table 5.2 — ball position, Y (mm)",
                    &|p| p.y,
                    &THESIS_5_2,
                ));
            }
            Target::RobotAngle => {
                s.push_str(&table(
                    "Table 5.3 — robot heading (degrees)",
                    &|p| p.theta.unwrap_or_default(),
                    &THESIS_5_3,
                ));
                let mut t = format!(
                    "Table 5.4 — robot heading, g = 0.6, h = 0.0 … 1.0 (degrees)\n\n{HEAD}"
                );
                let row: Vec<&PairResult> = self
                    .pairs
                    .iter()
                    .filter(|p| (p.g - 0.6).abs() < 1e-9)
                    .collect();
                for (i, (p, th)) in row.iter().zip(&THESIS_5_4).enumerate() {
                    t.push_str(&format!(
                        "| {i} | g=0.6, h={:.1} | {} |\n",
                        p.h,
                        cells(&p.theta.unwrap_or_default(), th)
                    ));
                }
                let best = row
                    .iter()
                    .min_by(|a, b| {
                        a.theta
                            .unwrap_or_default()
                            .avg_filtered
                            .total_cmp(&b.theta.unwrap_or_default().avg_filtered)
                    })
                    .map(|p| p.h);
                if let Some(h) = best {
                    t.push_str(&format!(
                        "\nLowest average filtered dθ at g=0.6: h={h:.1} (thesis: h=0.5).\n"
                    ));
                }
                s.push_str(&t);
                s.push('\n');
            }
        }
        for c in &self.crossings {
            match (c.index, c.chosen) {
                (Some(i), Some((g, h))) => s.push_str(&format!(
                    "Selection rule, {}: the curves cross at filter #{i:.2} → g={g:.1}, h={h:.1} (thesis: {}).\n",
                    c.channel,
                    match c.channel.as_str() {
                        "x" => "#4.375 → g=0.6, h=0.4",
                        "y" => "#4 → g=0.6, h=0.4",
                        _ => "#4.36 → g=0.6, h=0.4",
                    }
                )),
                _ => s.push_str(&format!(
                    "Selection rule, {}: the curves do not cross over filters #1–#9.\n",
                    c.channel
                )),
            }
        }
        if !self.scan_modes.is_empty() {
            s.push_str("\nTable 5.9 — maximum |dy| (mm) by scan mode, ours (thesis)\n\n| Filter | Odd-even NF | Odd-even F | Odd-even % | Full NF | Full F | Full % |\n|---|---|---|---|---|---|---|\n");
            for (r, t) in self.scan_modes.iter().zip(&THESIS_5_9) {
                s.push_str(&format!(
                    "| g={:.1}, h={:.1} | {:.2} ({}) | {:.2} ({}) | {:.1} ({}) | {:.2} ({}) | {:.2} ({}) | {:.1} ({}) |\n",
                    r.g, r.h, r.fields[0], t[2], r.fields[1], t[3], r.fields[2], t[4],
                    r.frames[0], t[5], r.frames[1], t[6], r.frames[2], t[7]
                ));
            }
        }
        s
    }
}

/// Mean detection rate over the pairs.
pub fn mean_detected(pairs: &[PairResult]) -> f64 {
    pairs.iter().map(|p| p.detected).sum::<f64>() / pairs.len().max(1) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn statistics_of_a_known_series() {
        // Raw alternates ±1 mm around 0 (odd/even quantisation): |d| = 2 every step.
        let raw: Vec<f64> = (0..10)
            .map(|i| if i % 2 == 0 { 1.0 } else { -1.0 })
            .collect();
        let f = Filtered {
            filtered: vec![0.0; 10],
            raw: raw.clone(),
        };
        let s = channel_stats(&f, false, 0);
        assert_eq!((s.max_raw, s.avg_raw, s.max_filtered), (2.0, 2.0, 0.0));
        assert_eq!((s.max_diff, s.avg_diff), (1.0, 1.0));
        // Angles: 179° → −179° is a 2° step.
        let a = Filtered {
            raw: vec![179.0, -179.0],
            filtered: vec![179.0, -179.5],
        };
        let s = channel_stats(&a, true, 0);
        assert!((s.max_raw - 2.0).abs() < 1e-9 && (s.max_filtered - 1.5).abs() < 1e-9);
    }

    #[test]
    fn pure_field_alternation_is_reduced_by_the_filters_nyquist_gain() {
        // A still object seen ±0.5 mm apart in odd and even fields (what the real recording
        // shows): in steady state the g-h filter passes the alternation with gain
        // |H(−1)| = (2g − h)/(4 − 2g − h), so g = 0.6, h = 0.4 removes two thirds.
        let samples: Vec<Option<[f64; 3]>> = (0..300)
            .map(|i| Some([0.1, if i % 2 == 0 { 0.2005 } else { 0.1995 }, 0.0]))
            .collect();
        let rec = Recording {
            samples,
            dt: FRAME_DT,
            warmup: WARMUP,
        };
        for (g, h) in [(0.8, 0.2), (0.6, 0.4), (0.5, 0.5)] {
            let p = pair_result(&rec, Target::BallPosition, g, h);
            let gain = (2.0 * g - h) / (4.0 - 2.0 * g - h);
            assert!((p.y.avg_raw - 1.0).abs() < 1e-6);
            assert!((p.y.avg_filtered - gain).abs() < 1e-3, "{g} {h}: {:?}", p.y);
            assert!((p.y.max_filtered - gain).abs() < 1e-3);
            assert!(p.x.max_raw < 1e-9);
        }
    }

    #[test]
    fn crossing_interpolates_like_the_thesis() {
        // Table 5.1's avg-filtered and avg-difference columns cross at #4.375.
        let rows: Vec<ChannelStats> = THESIS_5_1
            .iter()
            .map(|r| ChannelStats {
                avg_filtered: r[3],
                avg_diff: r[5],
                ..Default::default()
            })
            .collect();
        let filters: Vec<(f64, f64)> = (1..=9u32).rev().map(|g| grid(g, 10 - g)).collect();
        let c = crossing("x", &rows, &filters);
        assert!((c.index.unwrap() - 4.375).abs() < 1e-9);
        assert_eq!(c.chosen, Some((0.6, 0.4)));
        // Table 5.2 crosses exactly at #4 (1.06 = 1.06).
        let rows: Vec<ChannelStats> = THESIS_5_2
            .iter()
            .map(|r| ChannelStats {
                avg_filtered: r[3],
                avg_diff: r[5],
                ..Default::default()
            })
            .collect();
        let c = crossing("y", &rows, &filters);
        assert!((c.index.unwrap() - 4.0).abs() < 1e-9);
    }

    #[test]
    fn simulated_stationary_ball_shows_field_quantisation_and_filtering_helps() {
        let rec = sim_recording(Target::BallPosition, Scan::Fields, 120, 3).unwrap();
        assert!(rec.samples.iter().all(|s| s.is_some()));
        let p = pair_result(&rec, Target::BallPosition, 0.6, 0.4);
        // Fields are 2 frame rows apart in y: y varies much more than x, and the g=0.6, h=0.4
        // filter reduces the mean variation of both.
        assert!(p.y.avg_raw > 2.0 * p.x.avg_raw, "{:?} {:?}", p.x, p.y);
        assert!(p.y.avg_filtered < 0.7 * p.y.avg_raw);
        assert!(p.x.avg_filtered < p.x.avg_raw);
        // Seen around where it was placed (mm accuracy).
        let m = rec.samples[0].unwrap();
        assert!((Vec2::new(m[0], m[1]) - SIM_BALL).norm() < 0.005);
    }
}
